//! A batch's output folder: checked and locked before any computing, written as one set.
//!
//! - [`OutputDir::prepare`] creates the folder, refuses one that holds files havsim did not
//!   write, and takes an exclusive lock file (`.havsim.lock`, created with `O_EXCL`, holding the
//!   process id): a second batch writing the same folder is refused with a clear error instead
//!   of interleaving its files. Writing the lock is also the probe that the folder is writable,
//!   so an unwritable folder is reported before the computation, not after it.
//! - [`OutputDir::put`] writes each file into a private staging folder inside it.
//! - [`OutputDir::commit`] then removes the files of the previous set (listed in the manifest
//!   `.havsim-outputs`) and renames the new files in. A failure while writing leaves the
//!   previous set whole; the new set never mixes with files of an older run.
//!
//! The lock, the staging folder and their contents are removed on drop and, through
//! [`havsim::signal::write::register_pending`], on SIGINT/SIGTERM.

use std::collections::HashSet;
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use havsim::signal::write::{random_suffix, register_pending, unregister_pending};

const LOCK: &str = ".havsim.lock";
const MANIFEST: &str = ".havsim-outputs";

/// An output folder being written by this process.
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    lock: PathBuf,
    staging: PathBuf,
    /// Names written into the staging folder, in order.
    names: Vec<String>,
}

/// Whether `name` is one of the files a batch writes (for folders written before manifests).
fn is_havsim_output(name: &str) -> bool {
    matches!(
        name,
        "results.csv"
            | "results.json"
            | "day.csv"
            | "report.md"
            | "report.html"
            | "transmissibility.svg"
            | havsim::shard::PARTIAL_FILE
            | MANIFEST
    ) || ((name.starts_with("spectra-") || name.starts_with("bars-")) && name.ends_with(".svg"))
}

/// A plain file name (no separators, not `.`/`..`), as the manifest may list.
fn is_plain_name(name: &str) -> bool {
    !name.is_empty() && name != "." && name != ".." && !name.contains(['/', '\\', '\0'])
}

fn pid_alive(pid: u32) -> bool {
    // Linux: /proc/PID exists while the process does. Elsewhere assume it is alive.
    if Path::new("/proc/self").exists() {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        true
    }
}

impl OutputDir {
    /// Creates (if needed), checks and locks `dir` for this run.
    pub fn prepare(dir: &Path) -> Result<OutputDir> {
        if let Ok(m) = fs::metadata(dir)
            && !m.is_dir()
        {
            bail!(
                "the output folder {} is a file, not a folder: choose another --out",
                dir.display()
            );
        }
        fs::create_dir_all(dir).with_context(|| {
            format!(
                "cannot create the output folder {}: choose a writable folder with --out",
                dir.display()
            )
        })?;
        let lock = take_lock(dir)?;
        let staging = dir.join(format!(".havsim-staging.{}", random_suffix()));
        let out = OutputDir {
            dir: dir.to_path_buf(),
            lock,
            staging: staging.clone(),
            names: Vec::new(),
        };
        // Checked after locking, so a concurrent run cannot slip in between.
        out.refuse_foreign_files()?;
        fs::create_dir(&staging).with_context(|| {
            format!(
                "cannot write into the output folder {}: choose a writable folder with --out",
                dir.display()
            )
        })?;
        register_pending(&staging);
        Ok(out)
    }

    /// A folder holding files havsim did not write is not ours to write into: refuse it rather
    /// than overwrite, say, someone's own report.md.
    fn refuse_foreign_files(&self) -> Result<()> {
        if self.dir.join(MANIFEST).exists() {
            return Ok(());
        }
        let entries = fs::read_dir(&self.dir)
            .with_context(|| format!("cannot list the output folder {}", self.dir.display()))?;
        let mut foreign = Vec::new();
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name == LOCK || name.starts_with(".havsim-staging.") || is_havsim_output(&name) {
                continue;
            }
            foreign.push(name);
        }
        if !foreign.is_empty() {
            foreign.sort();
            let shown: Vec<String> = foreign
                .iter()
                .take(3)
                .map(|n| havsim::signal::excerpt_chars(n, 40))
                .collect();
            bail!(
                "the output folder {} already holds files havsim did not write ({}{}): choose a new or empty folder with --out",
                self.dir.display(),
                shown.join(", "),
                if foreign.len() > 3 { ", …" } else { "" }
            );
        }
        Ok(())
    }

    /// Writes one file of the set (into the staging folder). Names come from
    /// `havsim::report::outputs`, unique in the set.
    pub fn put(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        if !is_plain_name(name) || name == LOCK || name == MANIFEST {
            bail!("internal: output name {name:?} is not a plain file name");
        }
        if self
            .names
            .iter()
            .any(|n| n.to_lowercase() == name.to_lowercase())
        {
            bail!("internal: output {name} written twice");
        }
        let p = self.staging.join(name);
        let mut f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&p)
            .with_context(|| format!("cannot create {}", self.dir.join(name).display()))?;
        f.write_all(bytes)
            .and_then(|_| f.sync_all())
            .with_context(|| format!("cannot write {}", self.dir.join(name).display()))?;
        self.names.push(name.to_string());
        Ok(())
    }

    /// Replaces the previous set with this one; returns the paths written.
    pub fn commit(self) -> Result<Vec<PathBuf>> {
        let new: HashSet<&str> = self.names.iter().map(String::as_str).collect();
        // The previous set: the manifest's names, or (folders from before manifests) every
        // file with a batch output's name.
        let old: Vec<String> = match fs::read_to_string(self.dir.join(MANIFEST)) {
            Ok(text) => text.lines().map(str::to_string).collect(),
            Err(_) => fs::read_dir(&self.dir)
                .map(|rd| {
                    rd.flatten()
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .filter(|n| is_havsim_output(n) && n != MANIFEST)
                        .collect()
                })
                .unwrap_or_default(),
        };
        let mut manifest = self.names.join("\n");
        manifest.push('\n');
        let mpath = self.staging.join(MANIFEST);
        fs::write(&mpath, manifest)
            .with_context(|| format!("cannot write {}", self.dir.join(MANIFEST).display()))?;
        for name in old
            .iter()
            .filter(|n| is_plain_name(n) && !new.contains(n.as_str()))
        {
            let p = self.dir.join(name);
            if fs::symlink_metadata(&p).is_ok_and(|m| !m.is_dir()) {
                fs::remove_file(&p)
                    .with_context(|| format!("cannot remove the stale output {}", p.display()))?;
            }
        }
        let mut written = Vec::new();
        for name in self.names.iter().map(String::as_str).chain([MANIFEST]) {
            let to = self.dir.join(name);
            fs::rename(self.staging.join(name), &to)
                .with_context(|| format!("cannot move the result into {}", to.display()))?;
            if name != MANIFEST {
                written.push(to);
            }
        }
        Ok(written)
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.staging);
        unregister_pending(&self.staging);
        let _ = fs::remove_file(&self.lock);
        unregister_pending(&self.lock);
    }
}

/// Creates `DIR/.havsim.lock` exclusively; a lock left by a process that no longer runs is
/// taken over.
fn take_lock(dir: &Path) -> Result<PathBuf> {
    let lock = dir.join(LOCK);
    for _ in 0..2 {
        match OpenOptions::new().write(true).create_new(true).open(&lock) {
            Ok(mut f) => {
                register_pending(&lock);
                f.write_all(format!("{}\n", std::process::id()).as_bytes())
                    .and_then(|_| f.sync_all())
                    .with_context(|| {
                        format!(
                            "cannot write into the output folder {} (is the disk full or read-only?): choose another --out",
                            dir.display()
                        )
                    })?;
                return Ok(lock);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let pid = fs::read_to_string(&lock)
                    .ok()
                    .and_then(|s| s.trim().parse::<u32>().ok());
                match pid {
                    Some(p) if p != std::process::id() && !pid_alive(p) => {
                        // Stale: its process is gone.
                        let _ = fs::remove_file(&lock);
                        continue;
                    }
                    _ => bail!(
                        "another havsim run{} is writing {}: wait for it to finish or choose another --out (if no havsim runs, delete {})",
                        pid.map(|p| format!(" (process {p})")).unwrap_or_default(),
                        dir.display(),
                        lock.display()
                    ),
                }
            }
            Err(e) => {
                return Err(e).with_context(|| {
                    format!(
                        "cannot write into the output folder {}: choose a writable folder with --out",
                        dir.display()
                    )
                });
            }
        }
    }
    bail!("cannot take the lock {}", lock.display())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn regression_two_batches_share_an_output_folder() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        let first = OutputDir::prepare(&out).unwrap();
        let e = OutputDir::prepare(&out).unwrap_err().to_string();
        assert!(e.contains("another havsim run"), "{e}");
        drop(first);
        // Released: the next run may write.
        OutputDir::prepare(&out).unwrap();
        // A lock left behind by a process that no longer runs is taken over.
        fs::write(out.join(LOCK), "4000000000\n").unwrap();
        OutputDir::prepare(&out).unwrap();
    }

    #[test]
    fn regression_output_folder_checked_before_computing() {
        let d = tempfile::tempdir().unwrap();
        let file = d.path().join("afile");
        fs::write(&file, "x").unwrap();
        let e = OutputDir::prepare(&file).unwrap_err().to_string();
        assert!(e.contains("is a file"), "{e}");
        let e = OutputDir::prepare(&file.join("sub"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot create the output folder"), "{e}");
        let e = OutputDir::prepare(Path::new("/proc/havsim-out"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--out"), "{e}");
    }

    #[test]
    fn regression_failed_write_leaves_previous_set_whole() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        let mut o = OutputDir::prepare(&out).unwrap();
        o.put("results.csv", b"old results").unwrap();
        o.put("report.md", b"old report").unwrap();
        o.put("spectra-old-tool.svg", b"<svg/>").unwrap();
        o.commit().unwrap();
        // A run that fails part-way: nothing of it is visible.
        let mut o = OutputDir::prepare(&out).unwrap();
        o.put("results.csv", b"new results").unwrap();
        assert!(o.put("results.csv", b"again").is_err());
        drop(o);
        assert_eq!(fs::read(out.join("results.csv")).unwrap(), b"old results");
        assert_eq!(fs::read(out.join("report.md")).unwrap(), b"old report");
        // A complete run replaces the whole set, stale plots included.
        let mut o = OutputDir::prepare(&out).unwrap();
        o.put("results.csv", b"new results").unwrap();
        o.put("report.md", b"new report").unwrap();
        let w = o.commit().unwrap();
        assert_eq!(w.len(), 2);
        assert_eq!(names(&out), vec![MANIFEST, "report.md", "results.csv"]);
        assert_eq!(fs::read(out.join("report.md")).unwrap(), b"new report");
    }

    #[test]
    fn regression_output_folder_with_foreign_files_is_refused() {
        let d = tempfile::tempdir().unwrap();
        fs::write(d.path().join("thesis.docx"), "mine").unwrap();
        fs::write(d.path().join("report.md"), "my own report").unwrap();
        let e = OutputDir::prepare(d.path()).unwrap_err().to_string();
        assert!(
            e.contains("thesis.docx") && e.contains("did not write"),
            "{e}"
        );
        assert_eq!(
            fs::read(d.path().join("report.md")).unwrap(),
            b"my own report"
        );
        assert!(!d.path().join(LOCK).exists());
    }
}
