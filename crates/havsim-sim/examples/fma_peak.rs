//! The machine's FMA throughput: the peak the time-domain engine is measured against.
//!
//! Twelve independent chains of 256-bit (AVX2, 4 × f64) or 512-bit (AVX-512, 8 × f64) fused
//! multiply-adds per thread, enough to cover the FMA latency (4 cycles) on two FMA ports;
//! run on 1 thread and on every core. One FMA counts as 2 flops per lane.
//!
//! `cargo run --release -p havsim-sim --example fma_peak [seconds per run, default 1]`

use std::time::Instant;

/// Independent accumulator chains per thread.
const CHAINS: usize = 12;

/// Fused multiply-adds per chain per call of the inner loop.
const STEPS: u64 = 1 << 20;

/// A measuring kernel: (FMA steps per chain, seed) → a value to keep.
type Kernel = fn(u64, f64) -> f64;

/// Flops per FMA instruction: lanes × 2.
fn flops_per_fma(lanes: usize) -> f64 {
    2.0 * lanes as f64
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn chains_avx2(steps: u64, seed: f64) -> f64 {
    use std::arch::x86_64::*;
    // A contraction just below 1 keeps every chain finite for any number of steps.
    let a = _mm256_set1_pd(0.999_999_9);
    let b = _mm256_set1_pd(1e-9);
    let mut acc = [_mm256_set1_pd(seed); CHAINS];
    for (i, x) in acc.iter_mut().enumerate() {
        *x = _mm256_add_pd(*x, _mm256_set1_pd(i as f64));
    }
    for _ in 0..steps {
        for x in acc.iter_mut() {
            *x = _mm256_fmadd_pd(*x, a, b);
        }
    }
    let mut s = _mm256_setzero_pd();
    for x in acc {
        s = _mm256_add_pd(s, x);
    }
    let mut out = [0.0; 4];
    // SAFETY: `out` holds 4 f64, what an unaligned 256-bit store writes.
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), s) };
    out.iter().sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn chains_avx512(steps: u64, seed: f64) -> f64 {
    use std::arch::x86_64::*;
    let a = _mm512_set1_pd(0.999_999_9);
    let b = _mm512_set1_pd(1e-9);
    let mut acc = [_mm512_set1_pd(seed); CHAINS];
    for (i, x) in acc.iter_mut().enumerate() {
        *x = _mm512_add_pd(*x, _mm512_set1_pd(i as f64));
    }
    for _ in 0..steps {
        for x in acc.iter_mut() {
            *x = _mm512_fmadd_pd(*x, a, b);
        }
    }
    let mut s = _mm512_setzero_pd();
    for x in acc {
        s = _mm512_add_pd(s, x);
    }
    _mm512_reduce_add_pd(s)
}

/// GFlop/s of `threads` threads running `kernel` for about `seconds`.
fn measure(threads: usize, seconds: f64, lanes: usize, kernel: Kernel) -> f64 {
    // Calibrate the calls per thread on one short run.
    let t = Instant::now();
    std::hint::black_box(kernel(STEPS, 1.0));
    let calls = ((seconds / t.elapsed().as_secs_f64()).ceil() as u64).max(1);
    let t = Instant::now();
    std::thread::scope(|s| {
        for i in 0..threads {
            s.spawn(move || {
                let mut x = 0.0;
                for _ in 0..calls {
                    x += kernel(STEPS, 1.0 + i as f64);
                }
                std::hint::black_box(x)
            });
        }
    });
    let secs = t.elapsed().as_secs_f64();
    let fmas = (threads as u64 * calls * STEPS * CHAINS as u64) as f64;
    fmas * flops_per_fma(lanes) / secs / 1e9
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut kernels: Vec<(&str, usize, Kernel)> = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features were just detected.
            kernels.push(("avx2", 4, |n, s| unsafe { chains_avx2(n, s) }));
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the feature was just detected.
            kernels.push(("avx512", 8, |n, s| unsafe { chains_avx512(n, s) }));
        }
    }
    if kernels.is_empty() {
        println!("no AVX2/FMA on this CPU: nothing to measure");
        return;
    }
    println!("isa     threads  GFlop/s (f64, FMA = 2 flops per lane)");
    for (name, lanes, kernel) in kernels {
        for threads in [1, cores] {
            let g = measure(threads, seconds, lanes, kernel);
            println!("{name:<7} {threads:>7}  {g:.1}");
        }
    }
}
