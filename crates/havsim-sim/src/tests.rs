//! Tests of the simulator against the model's frequency response, the Dopri5 reference, and the
//! streaming contract.

use super::*;
use nalgebra::{Complex, DMatrix};
use std::f64::consts::PI;

const GLOVES: [&str; 3] = ["bare", "air-bladder", "gel-filled"];
const RATES: [f64; 6] = [10_000.0, 12_800.0, 16_000.0, 20_000.0, 25_600.0, 48_000.0];

fn model(g: &str) -> Model {
    Model::for_glove(g).unwrap()
}

fn run(sim: &mut Simulator, input: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; sim.sites().len() * input.len()];
    sim.process(input, &mut out);
    out
}

/// A deterministic pseudo-random signal (xorshift), roughly uniform in [−1, 1].
pub(crate) fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

/// Every one-third-octave centre 6.3–1250 Hz at once, unit amplitude, spread phases.
fn multisine(fs: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let phases: Vec<f64> = (0..THIRD_OCTAVE_CENTRES_HZ.len())
        .map(|i| (i * i) as f64 * 0.7)
        .collect();
    let u = (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            THIRD_OCTAVE_CENTRES_HZ
                .iter()
                .zip(&phases)
                .map(|(f, p)| (2.0 * PI * f * t + p).sin())
                .sum()
        })
        .collect();
    (u, phases)
}

/// Least-squares fit of Σ a_i sin(ω_i t) + b_i cos(ω_i t) to y[start..] for every row of
/// `rows`; returns the complex amplitudes a_i + j b_i per row.
fn fit_sines(rows: &[&[f64]], fs: f64, start: usize, freqs: &[f64]) -> Vec<Vec<Complex<f64>>> {
    let m = 2 * freqs.len();
    let n = rows[0].len();
    let mut g = DMatrix::<f64>::zeros(m, m);
    let mut rhs = DMatrix::<f64>::zeros(m, rows.len());
    let mut phi = vec![0.0; m];
    for k in start..n {
        let t = k as f64 / fs;
        for (i, f) in freqs.iter().enumerate() {
            let (s, c) = (2.0 * PI * f * t).sin_cos();
            phi[2 * i] = s;
            phi[2 * i + 1] = c;
        }
        for i in 0..m {
            for j in i..m {
                g[(i, j)] += phi[i] * phi[j];
            }
            for (r, y) in rows.iter().enumerate() {
                rhs[(i, r)] += phi[i] * y[k];
            }
        }
    }
    for i in 0..m {
        for j in 0..i {
            g[(i, j)] = g[(j, i)];
        }
    }
    let sol = g.cholesky().expect("normal equations").solve(&rhs);
    (0..rows.len())
        .map(|r| {
            (0..freqs.len())
                .map(|i| Complex::new(sol[(2 * i, r)], sol[(2 * i + 1, r)]))
                .collect()
        })
        .collect()
}

#[test]
fn accuracy_analytic_full_grid() {
    // Discrete transfer function vs Model::transmissibility (via the state space), all sites,
    // all one-third-octave centres, bare and both gloves, every rate from 10 kHz.
    for g in GLOVES {
        let m = model(g);
        for fs in RATES {
            let sim = Simulator::new(&m, &m.sites(), fs, Integrator::Exact).unwrap();
            let a = sim.accuracy();
            assert!(
                a.max_magnitude_error < ACCURACY_TARGET && a.max_phase_error_rad < 0.005,
                "{g} at {fs} Hz: {a:?}"
            );
            assert!(sim.warnings().is_empty(), "{:?}", sim.warnings());
        }
    }
}

#[test]
fn steady_sines_time_domain_every_rate() {
    // One real time-domain run per sample rate (rotating through the models): all 24 centres
    // at once, 1 s to settle (slowest mode 4.5 Hz, ζ ≈ 0.5: τ ≈ 0.07 s), 1 s fitted. Each
    // site's complex amplitude at each centre is compared with T_site(jf) from the model.
    for (i, fs) in RATES.into_iter().chain([5_000.0]).enumerate() {
        let g = GLOVES[i % 3];
        let m = model(g);
        let sites = m.sites();
        let mut sim = Simulator::new(&m, &sites, fs, Integrator::Exact).unwrap();
        let n = (2.0 * fs) as usize;
        let (u, phases) = multisine(fs, n);
        let y = run(&mut sim, &u);
        let rows: Vec<&[f64]> = y.chunks(n).collect();
        let amps = fit_sines(&rows, fs, n / 2, &THIRD_OCTAVE_CENTRES_HZ);
        let mut worst: f64 = 0.0;
        for (s, site) in sites.iter().enumerate() {
            for (j, f) in THIRD_OCTAVE_CENTRES_HZ.iter().enumerate() {
                let want =
                    m.transmissibility(*site, *f).unwrap() * Complex::from_polar(1.0, phases[j]);
                worst = worst.max((amps[s][j] / want - 1.0).norm());
            }
        }
        let claimed = sim.accuracy();
        let bound = if fs >= FULL_ACCURACY_SAMPLE_RATE_HZ {
            ACCURACY_TARGET
        } else {
            // Below 10 kHz the warning's figures must be honest.
            claimed.max_magnitude_error + claimed.max_phase_error_rad + 1e-3
        };
        assert!(
            worst < bound,
            "{g} at {fs} Hz: time-domain error {worst} (claimed {claimed:?})"
        );
    }
}

#[test]
fn plain_foh_droops_like_sinc_squared() {
    // Without the correction the discretisation is plain FOH: ≈ −5 % at 1250 Hz at 10 kHz.
    let m = model("bare");
    let opt = Options {
        band_correction: false,
        // plain FOH is 5.2 % off at 10 kHz: above the refusal limit, studied here
        max_magnitude_error: f64::INFINITY,
    };
    let sim = Simulator::with_options(&m, &m.sites(), 10_000.0, Integrator::Exact, opt).unwrap();
    let a = sim.accuracy();
    assert!((0.04..0.06).contains(&a.max_magnitude_error), "{a:?}");
    assert_eq!(a.worst_freq_hz, 1250.0);
}

#[test]
fn dopri5_matches_exact() {
    // Both integrate the same continuous system (A, B′) with the same linear-in-interval input
    // and add the same feed-through FIR, so they differ only by integration error. Checked with
    // and without the band correction, on the stiff gloved model too.
    for (g, corr) in [("bare", true), ("gel-filled", true), ("air-bladder", false)] {
        let m = model(g);
        let sites = m.sites();
        let fs = 10_000.0;
        let n = 1500;
        let u: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 / fs;
                [12.5, 160.0, 1000.0, 2000.0]
                    .iter()
                    .map(|f| (2.0 * PI * f * t).sin())
                    .sum()
            })
            .collect();
        let opt = Options {
            band_correction: corr,
            // plain FOH (corr = false) is 5.2 % off at 10 kHz, above the refusal limit
            max_magnitude_error: f64::INFINITY,
        };
        let mut ex = Simulator::with_options(&m, &sites, fs, Integrator::Exact, opt).unwrap();
        let mut dp = Simulator::with_options(&m, &sites, fs, Integrator::Dopri5, opt).unwrap();
        let ye = run(&mut ex, &u);
        let yd = run(&mut dp, &u);
        for (s, (a, b)) in ye.chunks(n).zip(yd.chunks(n)).enumerate() {
            let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = a
                .iter()
                .zip(b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(diff < 1e-4 * peak, "{g} site {s}: {diff} vs peak {peak}");
            assert!(
                diff < 1e-7 * peak,
                "{g} site {s}: Dopri5 looser than expected: {diff}"
            );
        }
    }
}

#[test]
fn modal_equals_dense() {
    for g in GLOVES {
        let m = model(g);
        let sites = m.sites();
        for fs in [2_500.0, 20_000.0] {
            let u = noise(4000, 7);
            // 2.5 kHz is refused for results (> 5 % off); the kernels must still agree there
            let opt = Options {
                max_magnitude_error: f64::INFINITY,
                ..Options::default()
            };
            let mut a = Simulator::with_options(&m, &sites, fs, Integrator::Exact, opt).unwrap();
            let mut b =
                Simulator::with_options(&m, &sites, fs, Integrator::ExactDense, opt).unwrap();
            assert!(
                matches!(a.plan.kernel, Kernel::Modal(_)),
                "{g}: no modal form"
            );
            let ya = run(&mut a, &u);
            let yb = run(&mut b, &u);
            let peak = yb.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = ya
                .iter()
                .zip(&yb)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(diff < 2e-9 * peak, "{g} at {fs}: {diff} / {peak}");
        }
    }
}

fn in_blocks(sim: &mut Simulator, u: &[f64], sizes: &[usize]) -> Vec<f64> {
    let rows = sim.sites().len();
    let n = u.len();
    let mut out = vec![0.0; rows * n];
    let mut k = 0;
    let mut i = 0;
    let mut buf = Vec::new();
    while k < n {
        let len = sizes[i % sizes.len()].min(n - k);
        i += 1;
        buf.resize(rows * len, 0.0);
        sim.process(&u[k..k + len], &mut buf);
        for r in 0..rows {
            out[r * n + k..r * n + k + len].copy_from_slice(&buf[r * len..(r + 1) * len]);
        }
        k += len;
    }
    out
}

#[test]
fn streaming_blocks_are_bit_identical() {
    let m = model("gel-filled");
    let sites = m.sites();
    let u = noise(777, 3);
    for integ in [Integrator::Exact, Integrator::ExactDense] {
        let mut sim = Simulator::new(&m, &sites, 10_000.0, integ).unwrap();
        let whole = run(&mut sim, &u);
        for sizes in [&[1usize][..], &[2, 3, 0, 7], &[13, 1, 64, 5], &[776, 1]] {
            sim.reset();
            assert_eq!(in_blocks(&mut sim, &u, sizes), whole, "{integ} {sizes:?}");
        }
    }
    // Dopri5 too (short: it is slow).
    let mut sim = Simulator::new(&m, &sites, 10_000.0, Integrator::Dopri5).unwrap();
    let whole = run(&mut sim, &u[..60]);
    sim.reset();
    assert_eq!(in_blocks(&mut sim, &u[..60], &[1, 7, 3]), whole);
}

#[test]
fn multi_simulator_equals_single_and_streams() {
    let models: Vec<Model> = GLOVES.iter().map(|g| model(g)).collect();
    let site_lists: Vec<Vec<Site>> = models.iter().map(|m| m.sites()).collect();
    let spec: Vec<(&Model, &[Site])> = models
        .iter()
        .zip(&site_lists)
        .map(|(m, s)| (m, s.as_slice()))
        .collect();
    let fs = 12_800.0;
    let u = noise(1001, 11);
    let mut multi = MultiSimulator::new(&spec, fs).unwrap();
    let rows = multi.outputs().len();
    assert_eq!(rows, 3 + 5 + 5);
    let mut all = vec![0.0; rows * u.len()];
    multi.process(&u, &mut all);
    for (i, (m, sites)) in spec.iter().enumerate() {
        let mut sim = Simulator::new(m, sites, fs, Integrator::Exact).unwrap();
        let y = run(&mut sim, &u);
        for (s, site) in sites.iter().enumerate() {
            let r = multi.row(i, *site).unwrap();
            assert_eq!(
                &all[r * u.len()..(r + 1) * u.len()],
                &y[s * u.len()..(s + 1) * u.len()]
            );
        }
    }
    // In odd blocks.
    multi.reset();
    let mut k = 0;
    for len in [1usize, 3, 500, 497].iter().cycle() {
        if k >= u.len() {
            break;
        }
        let len = (*len).min(u.len() - k);
        let mut buf = vec![0.0; rows * len];
        multi.process(&u[k..k + len], &mut buf);
        for r in 0..rows {
            assert_eq!(
                &buf[r * len..(r + 1) * len],
                &all[r * u.len() + k..r * u.len() + k + len]
            );
        }
        k += len;
    }
}

#[test]
fn many_models_take_the_general_kernel() {
    // Five models = five SIMD groups: the general (state in memory) kernel, bit-identical to
    // the one-model kernels.
    let names = ["bare", "air-bladder", "gel-filled", "bare", "gel-filled"];
    let models: Vec<Model> = names.iter().map(|g| model(g)).collect();
    let sites = [Site::FINGERS, Site::FOREARM];
    let spec: Vec<(&Model, &[Site])> = models.iter().map(|m| (m, &sites[..])).collect();
    let u = noise(300, 5);
    let mut multi = MultiSimulator::new(&spec, 16_000.0).unwrap();
    let mut all = vec![0.0; multi.outputs().len() * u.len()];
    multi.process(&u, &mut all);
    for (i, m) in models.iter().enumerate() {
        let mut sim = Simulator::new(m, &sites, 16_000.0, Integrator::Exact).unwrap();
        let y = run(&mut sim, &u);
        let r = multi.row(i, Site::FINGERS).unwrap();
        assert_eq!(&all[r * u.len()..(r + 2) * u.len()], &y[..]);
    }
}

#[test]
fn zero_input_gives_zero_output() {
    for integ in [
        Integrator::Exact,
        Integrator::ExactDense,
        Integrator::Dopri5,
    ] {
        let m = model("air-bladder");
        let mut sim = Simulator::new(&m, &m.sites(), 10_000.0, integ).unwrap();
        let y = run(&mut sim, &[0.0; 300]);
        assert!(y.iter().all(|&v| v == 0.0), "{integ}");
    }
}

#[test]
fn step_settles_to_static_gain() {
    // Static gain of the coordinate = (K⁻¹·k_in)[site]. With plain FOH a unit step is a ramp
    // from 0 (before the stream) to 1 over the first sample; corrected, it rings slightly.
    for (g, corr) in [("bare", false), ("bare", true), ("gel-filled", true)] {
        let m = model(g);
        let sites = m.sites();
        let fs = 10_000.0;
        let opt = Options {
            band_correction: corr,
            // plain FOH (corr = false) is 5.2 % off at 10 kHz, above the refusal limit
            max_magnitude_error: f64::INFINITY,
        };
        let mut sim = Simulator::with_options(&m, &sites, fs, Integrator::Exact, opt).unwrap();
        let n = 30_000;
        let y = run(&mut sim, &vec![1.0; n]);
        let k = &m.matrices.k;
        let gain: DMatrix<f64> = k.clone().lu().solve(&m.matrices.k_in).unwrap();
        for (s, site) in sites.iter().enumerate() {
            let want = gain[m.coordinate_of(*site).unwrap()];
            let got = y[s * n + n - 1];
            assert!(
                (got - want).abs() < 1e-9 * want.abs().max(1.0),
                "{g} {site}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn sample_rate_limits() {
    let m = model("bare");
    let sites = m.sites();
    let err = Simulator::new(&m, &sites, 2_000.0, Integrator::Exact).unwrap_err();
    assert_eq!(
        err,
        SimError::SampleRateTooLow {
            sample_rate_hz: 2_000.0
        }
    );
    assert!(err.to_string().contains("1400 Hz"), "{err}");
    assert!(matches!(
        Simulator::new(&m, &sites, f64::NAN, Integrator::Exact),
        Err(SimError::InvalidSampleRate(_))
    ));
    let sim = Simulator::new(&m, &sites, 5_000.0, Integrator::Exact).unwrap();
    assert_eq!(sim.warnings().len(), 1);
    let w = &sim.warnings()[0];
    assert!(w.contains("below 10 kHz") && w.contains('%'), "{w}");
    assert!(sim.accuracy().max_magnitude_error > ACCURACY_TARGET);
    // 2.5 kHz is accepted as a rate, but the built-in models are ~47 % off there: refused
    let err = Simulator::new(&m, &sites, 2_500.0, Integrator::Exact).unwrap_err();
    assert!(
        matches!(err, SimError::Inaccurate { max_magnitude_error, .. } if max_magnitude_error > 0.3),
        "{err}"
    );
    assert!(err.to_string().contains("10 kHz"), "{err}");
    assert!(
        Simulator::new(&m, &sites, 10_000.0, Integrator::Exact)
            .unwrap()
            .warnings()
            .is_empty()
    );
}

#[test]
fn site_and_integrator_errors() {
    let m = model("bare");
    assert!(matches!(
        Simulator::new(&m, &[Site::GLOVE_PALM], 10_000.0, Integrator::Exact),
        Err(SimError::Site(_))
    ));
    assert_eq!(
        Simulator::new(&m, &[], 10_000.0, Integrator::Exact).unwrap_err(),
        SimError::NoSites
    );
    assert_eq!("dopri5".parse::<Integrator>().unwrap(), Integrator::Dopri5);
    assert_eq!("exact".parse::<Integrator>().unwrap(), Integrator::Exact);
    assert!("dop853".parse::<Integrator>().is_err());
}
