//! Prints the measured accuracy table of docs/simulation.md: worst magnitude and phase error
//! over the one-third-octave centres 6.3–1250 Hz and all sites, per model and sample rate, for
//! the corrected and the plain first-order-hold discretisation.
//! `cargo run --release -p havsim-sim --example accuracy_table`
use havsim_model::Model;
use havsim_sim::{Integrator, Options, Simulator};

fn main() {
    let rates = [
        2_500.0, 5_000.0, 8_000.0, 10_000.0, 12_800.0, 16_000.0, 20_000.0, 25_600.0, 48_000.0,
    ];
    println!(
        "| fs (Hz) | model | corrected: mag % / phase ° (worst at) | plain FOH: mag % / phase ° |"
    );
    println!("|---|---|---|---|");
    for fs in rates {
        for g in ["bare", "air-bladder", "gel-filled"] {
            let m = Model::for_glove(g).unwrap();
            let sites = m.sites();
            // the table shows errors above the 5 % refusal limit too
            let study = Options {
                max_magnitude_error: f64::INFINITY,
                ..Options::default()
            };
            let c = Simulator::with_options(&m, &sites, fs, Integrator::Exact, study)
                .unwrap()
                .accuracy();
            let opt = Options {
                band_correction: false,
                ..study
            };
            let p = Simulator::with_options(&m, &sites, fs, Integrator::Exact, opt)
                .unwrap()
                .accuracy();
            println!(
                "| {fs} | {g} | {:.3} / {:.3} ({} Hz, {}) | {:.2} / {:.2} |",
                100.0 * c.max_magnitude_error,
                c.max_phase_error_rad.to_degrees(),
                c.worst_freq_hz,
                c.worst_site,
                100.0 * p.max_magnitude_error,
                p.max_phase_error_rad.to_degrees()
            );
        }
    }
}
