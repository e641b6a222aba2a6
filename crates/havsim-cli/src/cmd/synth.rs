//! `havsim synth`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use havsim::signal::write::write_source;
use havsim::synth::{Profile, ProfileParams, Synth};

/// Generate a synthetic tool signal (32-bit float WAV in m/s², or CSV). The same seed gives
/// byte-identical output.
#[derive(clap::Args, Debug)]
#[command(after_help = "EXAMPLES:
  havsim synth grinder --rpm 9000 --ahv 4 --duration 60 --fs 20000 -o grinder.wav
  havsim synth hammer-drill --duration 10 --fs 10000 -o drill.csv
  havsim synth iso10819-m --duration 30 -o m.wav

More: havsim docs signals")]
pub struct Args {
    /// drill, hammer-drill, grinder, sander, chainsaw, iso10819-m or iso10819-h.
    profile: String,
    /// Duration, s. Default: 10.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Sample rate, Hz. Default: 20000.
    #[arg(long = "fs", value_name = "HZ")]
    sample_rate_hz: Option<f64>,
    /// Seed of the random parts. Default: 1.
    #[arg(long)]
    seed: Option<u64>,
    /// Scale the output so its W_h-weighted r.m.s. is A m/s². Default: the profile's typical
    /// level.
    #[arg(long, value_name = "A")]
    ahv: Option<f64>,
    /// Rotation speed, rev/min (grinder: 9000 rpm → a 150 Hz line). Default: the profile's.
    #[arg(long, value_name = "R")]
    rpm: Option<f64>,
    /// Other profile parameters, KEY=VALUE (repeatable): blows_per_min, harmonics,
    /// resonance_hz, damping_ratio, broadband, f_lo_hz, f_hi_hz, rms, settle_s.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output file, .wav or .csv.
    #[arg(short, long, value_name = "FILE.wav|FILE.csv")]
    output: PathBuf,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let profile: Profile = a.profile.parse()?;
    let mut p = ProfileParams::new(profile);
    // --set first, so that the named flags (--duration, --fs, --seed, --ahv, --rpm) win.
    for kv in &a.set {
        let (k, v) = kv.split_once('=').ok_or_else(|| {
            anyhow::anyhow!("--set '{kv}': write KEY=VALUE, e.g. --set harmonics=4")
        })?;
        p.set(k, v)?;
    }
    if let Some(d) = a.duration {
        p.duration_s = d;
    }
    if let Some(fs) = a.sample_rate_hz {
        p.sample_rate_hz = fs;
    }
    if let Some(s) = a.seed {
        p.seed = s;
    }
    if a.ahv.is_some() {
        p.ahv = a.ahv;
    }
    if let Some(r) = a.rpm {
        p.rpm = r;
    }
    let format = super::output_format(&a.output)?;
    havsim::signal::write::check_writable(&a.output)?;
    if format == havsim::signal::write::Format::Wav {
        // Before the measuring pass, which alone takes minutes for such lengths.
        havsim::signal::write::check_wav_fits(&a.output, p.frames(), 1)?;
    }
    let mut synth = Synth::new(profile, p)?;
    let report = write_source(&mut synth, &a.output, format)?;
    for w in &report.warnings {
        eprintln!("havsim: warning: {w}");
    }
    eprintln!(
        "havsim: wrote {} ({} s at {} Hz, {})",
        a.output.display(),
        report.duration_s,
        synth.params().sample_rate_hz,
        profile.name()
    );
    Ok(ExitCode::SUCCESS)
}
