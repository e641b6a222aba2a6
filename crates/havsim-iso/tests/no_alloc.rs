//! The hot loops allocate nothing (counted with a global allocator).

use havsim_iso::WeightingFilter;
use havsim_iso::metrics::{MeterBank, SiteMeter};
use havsim_iso::weightings::W_H;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator, which upholds the
// `GlobalAlloc` contract; counting has no effect on the memory handed out.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's guarantees for `alloc` are passed on as they are.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: `p` came from `System.alloc` with layout `l` (via `alloc` above).
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn process_does_not_allocate() {
    let fs = 10_000.0;
    let x: Vec<f64> = (0..300_000)
        .map(|i| ((i % 97) as f64 - 48.0) / 10.0)
        .collect();
    let mut y = x.clone();
    let mut filt = WeightingFilter::new(&W_H, fs).unwrap();
    let mut with_bands = SiteMeter::new(&W_H, fs, 1.0).unwrap();
    let mut plain = SiteMeter::without_bands(&W_H, fs, 1.0).unwrap();
    let mut bank = MeterBank::new(&W_H, 5, fs, 1.0, true).unwrap();
    let mut plain_bank = MeterBank::new(&W_H, 12, fs, 1.0, false).unwrap();
    let planar5: Vec<&[f64]> = vec![&x; 5];
    let planar12: Vec<&[f64]> = vec![&x; 12];
    let frames: Vec<f64> = x.iter().flat_map(|&v| [v; 5]).collect();
    // Everything is built; from here on nothing may allocate (several Welch segments pass).
    let before = ALLOCS.load(Ordering::SeqCst);
    for c in y.chunks_mut(1000) {
        filt.process(c);
    }
    for c in x.chunks(777) {
        with_bands.process(c);
        plain.process(c);
    }
    for i in (0..x.len()).step_by(1001) {
        let end = (i + 1001).min(x.len());
        let b5: [&[f64]; 5] = std::array::from_fn(|c| &planar5[c][i..end]);
        bank.process(&b5);
        let b12: [&[f64]; 12] = std::array::from_fn(|c| &planar12[c][i..end]);
        plain_bank.process(&b12);
    }
    for f in frames.chunks(5 * 999) {
        bank.process_interleaved(f);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(
        after,
        before,
        "process() allocated {} times",
        after - before
    );
    assert!(with_bands.finish().bands.len() == 24);
    assert_eq!(bank.finish()[4].bands.len(), 24);
    assert_eq!(plain_bank.finish().len(), 12);
}
