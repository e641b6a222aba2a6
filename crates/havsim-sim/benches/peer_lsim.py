"""Peer baseline: scipy.signal.lsim (first-order hold) on the same state space.

    for g in bare air-bladder gel-filled; do
      cargo run -q --release -p havsim-sim --example dump_ss -- $g > target/ss_$g.json; done
    python3 crates/havsim-sim/benches/peer_lsim.py

Prints samples/s per model for 10 s of input at 10 kHz (interp=True is FOH, the same
discretisation as havsim's uncorrected exact step).
"""
import json, time
import numpy as np
from scipy import signal

fs, secs = 10_000.0, 10.0
n = int(fs * secs)
t = np.arange(n) / fs
u = np.sin(2 * np.pi * 125.0 * t) + 0.3 * np.sin(7.0 * np.arange(n))
for g in ["bare", "air-bladder", "gel-filled"]:
    d = json.load(open(f"target/ss_{g}.json"))
    sys = signal.StateSpace(np.array(d["a"]), np.array(d["b"])[:, None], np.array(d["c"]),
                            np.zeros((len(d["c"]), 1)))
    t0 = time.perf_counter()
    _, y, _ = signal.lsim(sys, u, t, interp=True)
    dt = time.perf_counter() - t0
    print(f"{g}: {n / dt / 1e6:.3f} M samples/s ({len(d['c'])} sites, {dt:.2f} s for {secs:.0f} s of input)")
