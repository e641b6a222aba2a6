//! Property tests: the readers never panic, whatever the bytes. Any crash found is kept as a
//! regular test in `regressions` below.

use havsim_signal::{ReadOptions, SignalError, open_reader, read_all};
use proptest::prelude::*;

/// Reads `bytes` named `name` (the extension matters, as for a file) from memory.
fn read_bytes(bytes: &[u8], name: &str, opts: &ReadOptions) -> Result<usize, SignalError> {
    let mut s = open_reader(name, std::io::Cursor::new(bytes.to_vec()), opts)?;
    let sig = read_all(&mut s)?;
    Ok(sig.data.len())
}

fn opts() -> ReadOptions {
    ReadOptions {
        scale: Some(10.0),
        sample_rate_hz: None,
        ..ReadOptions::default()
    }
}

fn valid_wav(bits: u16, channels: u16) -> Vec<u8> {
    let mut cur = std::io::Cursor::new(Vec::new());
    {
        let spec = hound::WavSpec {
            channels,
            sample_rate: 20_000,
            bits_per_sample: bits,
            sample_format: if bits == 33 {
                hound::SampleFormat::Float
            } else {
                hound::SampleFormat::Int
            },
        };
        let spec = if bits == 33 {
            hound::WavSpec {
                bits_per_sample: 32,
                ..spec
            }
        } else {
            spec
        };
        let mut w = hound::WavWriter::new(&mut cur, spec).unwrap();
        for i in 0..60i32 {
            match bits {
                8 => w.write_sample((i - 32) as i8).unwrap(),
                16 => w.write_sample((i * 500) as i16).unwrap(),
                33 => w.write_sample(i as f32 * 0.1).unwrap(),
                _ => w.write_sample(i * 1000).unwrap(),
            }
        }
        w.finalize().unwrap();
    }
    cur.into_inner()
}

const VALID_CSV: &str = "# sample_rate_hz = 20000\ntime_s,x,y,z\n0,1,2,3\n0.00005,1.5,2.5,-3\n0.0001,0,0,0\n0.00015,1e-3,2E2,-0.5\n";

fn check(bytes: &[u8], name: &str) {
    // Must return, Ok or Err; a panic fails the property.
    let _ = read_bytes(bytes, name, &opts());
    let _ = read_bytes(
        bytes,
        name,
        &ReadOptions {
            sample_rate_hz: Some(10_000.0),
            channel: Some("2".into()),
            ..opts()
        },
    );
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Truncate(usize),
    Insert(usize, u8),
    Delete(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
    ]
}

fn apply(mut v: Vec<u8>, ms: &[Mutation]) -> Vec<u8> {
    for m in ms {
        let n = v.len().max(1);
        match *m {
            Mutation::Flip(i, b) if !v.is_empty() => v[i % n] ^= b,
            Mutation::Truncate(i) => v.truncate(i % n),
            Mutation::Insert(i, b) => v.insert(i % (v.len() + 1), b),
            Mutation::Delete(i) if !v.is_empty() => {
                v.remove(i % n);
            }
            _ => {}
        }
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        check(&bytes, "x.wav");
        check(&bytes, "x.csv");
        check(&bytes, "x.dat");
    }

    #[test]
    fn arbitrary_riff_never_panics(tail in proptest::collection::vec(any::<u8>(), 0..200)) {
        let mut v = b"RIFF\x00\x10\x00\x00WAVEfmt ".to_vec();
        v.extend_from_slice(&tail);
        check(&v, "r.wav");
    }

    #[test]
    fn mutated_wav_never_panics(
        kind in prop_oneof![Just(8u16), Just(16), Just(24), Just(32), Just(33)],
        channels in 1u16..4,
        ms in proptest::collection::vec(mutation(), 1..6),
    ) {
        let v = apply(valid_wav(kind, channels), &ms);
        check(&v, "m.wav");
    }

    #[test]
    fn mutated_csv_never_panics(ms in proptest::collection::vec(mutation(), 1..8)) {
        let v = apply(VALID_CSV.as_bytes().to_vec(), &ms);
        check(&v, "m.csv");
    }

    #[test]
    fn random_text_csv_never_panics(s in "[0-9a-z,;#\\.\\-e \\n\"\\t]{0,300}") {
        check(s.as_bytes(), "t.csv");
    }
}

/// Inputs proptest found or that are known hard cases, kept as plain tests.
mod regressions {
    use super::*;

    #[test]
    fn riff_header_with_zero_channels() {
        let mut v = valid_wav(16, 1);
        v[22] = 0; // nChannels = 0
        v[23] = 0;
        check(&v, "zero.wav");
    }

    #[test]
    fn fmt_chunk_length_huge() {
        let mut v = valid_wav(16, 1);
        v[16..20].copy_from_slice(&u32::MAX.to_le_bytes());
        check(&v, "huge.wav");
    }

    #[test]
    fn data_chunk_longer_than_file() {
        let mut v = valid_wav(16, 2);
        let n = v.len();
        v[n - 120 - 4..n - 120].copy_from_slice(&u32::MAX.to_le_bytes());
        check(&v, "long.wav");
    }

    #[test]
    fn csv_of_quotes_and_delimiters() {
        for s in [
            "\"",
            ",,,\n,,,\n",
            "time\n\"",
            "a;b\n1;\"2\n",
            "t,z\n0,1\n\"0.1\",\"2\"\n",
            "\u{feff}",
            "#\n#\n",
        ] {
            check(s.as_bytes(), "q.csv");
        }
    }
}
