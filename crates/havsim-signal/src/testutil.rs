//! Helpers for the unit tests: WAV and CSV files of every shape, written into temp dirs.

use std::path::{Path, PathBuf};

/// Writes integer PCM with hound (`bytes` = container size: 24-bit samples in 4 bytes with
/// `bits = 24, bytes = 4`). hound writes WAVE_FORMAT_EXTENSIBLE for > 2 channels or > 16 bits.
pub fn wav_int(path: &Path, bits: u16, bytes: u16, channels: u16, fs: u32, samples: &[i32]) {
    let spec = hound::WavSpec {
        channels,
        sample_rate: fs,
        bits_per_sample: bits,
        sample_format: hound::SampleFormat::Int,
    };
    let ex = hound::WavSpecEx {
        spec,
        bytes_per_sample: bytes,
    };
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = hound::WavWriter::new_with_spec_ex(f, ex).unwrap();
    for &s in samples {
        match bits {
            8 => w.write_sample(s as i8).unwrap(),
            16 => w.write_sample(s as i16).unwrap(),
            _ => w.write_sample(s).unwrap(),
        }
    }
    w.finalize().unwrap();
}

/// Writes 32-bit float (WAVE_FORMAT_EXTENSIBLE, as hound does).
pub fn wav_f32(path: &Path, channels: u16, fs: u32, samples: &[f32]) {
    let spec = hound::WavSpec {
        channels,
        sample_rate: fs,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    for &s in samples {
        w.write_sample(s).unwrap();
    }
    w.finalize().unwrap();
}

/// A hand-made WAV with a plain 16-byte fmt chunk: `tag` 1 = PCM, 3 = IEEE float.
pub fn raw_wav(tag: u16, channels: u16, fs: u32, bits: u16, data: &[u8]) -> Vec<u8> {
    let block = channels * bits.div_ceil(8);
    let mut v = Vec::new();
    v.extend_from_slice(b"RIFF");
    v.extend_from_slice(&(4 + 8 + 16 + 8 + data.len() as u32).to_le_bytes());
    v.extend_from_slice(b"WAVE");
    v.extend_from_slice(b"fmt ");
    v.extend_from_slice(&16u32.to_le_bytes());
    v.extend_from_slice(&tag.to_le_bytes());
    v.extend_from_slice(&channels.to_le_bytes());
    v.extend_from_slice(&fs.to_le_bytes());
    v.extend_from_slice(&(fs * block as u32).to_le_bytes());
    v.extend_from_slice(&block.to_le_bytes());
    v.extend_from_slice(&bits.to_le_bytes());
    v.extend_from_slice(b"data");
    v.extend_from_slice(&(data.len() as u32).to_le_bytes());
    v.extend_from_slice(data);
    v
}

/// Writes `content` to `dir/name`.
pub fn file(dir: &Path, name: &str, content: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, content).unwrap();
    p
}

/// A CSV body with a time column at `fs` and the given columns (values by closure).
pub fn csv_text(fs: f64, names: &[&str], rows: usize, f: impl Fn(usize, usize) -> f64) -> String {
    let mut s = format!("time_s,{}\n", names.join(","));
    for i in 0..rows {
        s.push_str(&format!("{}", i as f64 / fs));
        for c in 0..names.len() {
            s.push_str(&format!(",{}", f(i, c)));
        }
        s.push('\n');
    }
    s
}

/// A hand-made WAVE_FORMAT_EXTENSIBLE file: `sub` 1 = PCM, 3 = float; `container` bits per
/// sample and `valid` bits; `extra` chunks (id, body) go between fmt and data.
pub fn ext_wav(
    sub: u16,
    channels: u16,
    fs: u32,
    container: u16,
    valid: u16,
    extra: &[(&[u8; 4], &[u8])],
    data: &[u8],
) -> Vec<u8> {
    let block = channels * container / 8;
    let mut fmt = Vec::new();
    fmt.extend_from_slice(&0xFFFEu16.to_le_bytes());
    fmt.extend_from_slice(&channels.to_le_bytes());
    fmt.extend_from_slice(&fs.to_le_bytes());
    fmt.extend_from_slice(&(fs * block as u32).to_le_bytes());
    fmt.extend_from_slice(&block.to_le_bytes());
    fmt.extend_from_slice(&container.to_le_bytes());
    fmt.extend_from_slice(&22u16.to_le_bytes());
    fmt.extend_from_slice(&valid.to_le_bytes());
    fmt.extend_from_slice(&0u32.to_le_bytes());
    fmt.extend_from_slice(&sub.to_le_bytes());
    fmt.extend_from_slice(&[
        0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xAA, 0x00, 0x38, 0x9B, 0x71,
    ]);
    let mut body = Vec::new();
    body.extend_from_slice(b"WAVE");
    body.extend_from_slice(b"fmt ");
    body.extend_from_slice(&(fmt.len() as u32).to_le_bytes());
    body.extend_from_slice(&fmt);
    for (id, c) in extra {
        body.extend_from_slice(*id);
        body.extend_from_slice(&(c.len() as u32).to_le_bytes());
        body.extend_from_slice(c);
        if c.len() % 2 == 1 {
            body.push(0); // RIFF pad byte
        }
    }
    body.extend_from_slice(b"data");
    body.extend_from_slice(&(data.len() as u32).to_le_bytes());
    body.extend_from_slice(data);
    let mut v = Vec::new();
    v.extend_from_slice(b"RIFF");
    v.extend_from_slice(&(body.len() as u32).to_le_bytes());
    v.extend(body);
    v
}

/// The limits havsim passes (havsim_iso::bands; not a dependency of this crate).
pub fn iso_limits() -> crate::Limits {
    crate::Limits {
        min_sample_rate_hz: 2500.0,
        min_sample_rate_reason: "W_h extends to 1.26 kHz (band limit f2 = 1258.9 Hz)".into(),
        axis_factor: 1.0..=1.7,
        axis_factor_authority: "ISO 5349-2".into(),
    }
}

/// Default options with [`iso_limits`].
pub fn iso_opts() -> crate::ReadOptions {
    crate::ReadOptions {
        limits: iso_limits(),
        ..crate::ReadOptions::default()
    }
}
