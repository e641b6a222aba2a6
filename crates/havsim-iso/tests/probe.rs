use havsim_iso::*;
#[test]
fn probe() {
    let centres: Vec<f64> = (8..=31).map(|n| 10f64.powf(n as f64 / 10.0)).collect();
    for fs in [
        2500.0, 5000.0, 10000.0, 12000.0, 16000.0, 20000.0, 25600.0, 44100.0, 48000.0, 51200.0,
    ] {
        for w in [Weighting::Wh, Weighting::WhBandLimited] {
            let f = WeightingFilter::new(w, fs).unwrap();
            let mut worst = (0.0f64, 0.0);
            for &c in &centres {
                if c >= fs / 2.0 {
                    continue;
                }
                let e = f.digital_magnitude(c) / analog_magnitude(w, c) - 1.0;
                if e.abs() > worst.0.abs() {
                    worst = (e, c);
                }
            }
            // dense
            let mut dw = (0.0f64, 0.0);
            let mut fr = 1.0;
            while fr < 2000.0f64.min(fs / 2.0) {
                let e = f.digital_magnitude(fr) / analog_magnitude(w, fr) - 1.0;
                if e.abs() > dw.0.abs() {
                    dw = (e, fr);
                }
                fr *= 1.01;
            }
            println!(
                "fs {fs} {w:?}: worst centre {:.4}% at {:.1}  dense1-2k {:.4}% at {:.1}",
                worst.0 * 100.0,
                worst.1,
                dw.0 * 100.0,
                dw.1
            );
        }
    }
}
