//! Streams a synthetic recording through bare + two gloves (four sites each where available),
//! in blocks of 4096, and prints the throughput. Memory does not grow with the length.
//! `cargo run --release -p havsim-sim --example stream -- 600` (seconds at 10 kHz)
use havsim_model::{Model, Site};
use havsim_sim::MultiSimulator;
use std::time::Instant;

fn main() {
    let secs: f64 = std::env::args()
        .nth(1)
        .map_or(600.0, |s| s.parse().unwrap());
    let fs = 10_000.0;
    let models: Vec<Model> = ["bare", "air-bladder", "gel-filled"]
        .iter()
        .map(|g| Model::for_glove(g).unwrap())
        .collect();
    let four = [Site::FINGERS, Site::PALM, Site::FOREARM, Site::GLOVE_PALM];
    let three = [Site::FINGERS, Site::PALM, Site::FOREARM];
    let one = [Site::PALM];
    let few = std::env::args().nth(2).is_some_and(|a| a == "one");
    let spec: Vec<(&Model, &[Site])> = if few {
        vec![
            (&models[0], &one[..]),
            (&models[1], &one[..]),
            (&models[2], &one[..]),
        ]
    } else {
        vec![
            (&models[0], &three[..]),
            (&models[1], &four[..]),
            (&models[2], &four[..]),
        ]
    };
    let t0 = Instant::now();
    let mut sim = MultiSimulator::new(&spec, fs).unwrap();
    let plan_s = t0.elapsed().as_secs_f64();
    let block = 4096;
    let rows = sim.outputs().len();
    let mut input = vec![0.0; block];
    let mut out = vec![0.0; rows * block];
    let total = (secs * fs) as usize;
    let mut done = 0usize;
    let mut checksum = 0.0;
    let t1 = Instant::now();
    while done < total {
        let len = block.min(total - done);
        if done == 0 {
            // One block of synthetic input, replayed: the timing is the simulator's.
            for (i, v) in input.iter_mut().enumerate() {
                let k = i as f64;
                *v = (k * 0.0785).sin() + 0.5 * (k * 0.31).sin();
            }
        }
        sim.process(&input[..len], &mut out[..rows * len]);
        checksum += out[rows * len - 1];
        done += len;
    }
    let dt = t1.elapsed().as_secs_f64();
    println!(
        "planned in {plan_s:.3} s; {total} samples × 3 models in {dt:.3} s: {:.1} M glove-samples/s (checksum {checksum:.6})",
        3.0 * total as f64 / dt / 1e6
    );
}
