"""Shared helpers: the havsim binary (HAVSIM_BIN, set by .ci/run) and signal files written with
numpy, so the package and the CLI see the same samples."""

import json
import os
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest


@pytest.fixture(scope="session")
def cli():
    """Runs the `havsim` binary; returns (exit code, stdout, stderr)."""
    binary = os.environ.get("HAVSIM_BIN")
    if not binary or not Path(binary).is_file():
        pytest.skip(
            "HAVSIM_BIN is not set to the havsim binary: build it (cargo build --release --bin "
            "havsim) and set HAVSIM_BIN=target/release/havsim to compare with the CLI "
            "(.ci/run does)"
        )

    def run(*args):
        p = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """Runs the binary with --format json and returns the parsed output (it must succeed)."""

    def run(*args):
        code, out, err = cli(*args, "--format", "json")
        assert code == 0, err
        return json.loads(out)

    return run


def write_csv(path, x, names):
    """A CSV with one column per axis; repr() writes the shortest text that reads back as the
    same float64, so the CLI reads exactly the samples the package is given."""
    x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in x:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    return path


def write_float_wav(path, x, fs):
    """A 32-bit float WAV (format 3), one channel per column."""
    x = np.asarray(x, dtype="<f4").reshape(len(x), -1)
    channels = x.shape[1]
    data = x.tobytes()
    fmt = struct.pack("<HHIIHH", 3, channels, int(fs), int(fs) * 4 * channels, 4 * channels, 32)
    with open(path, "wb") as f:
        f.write(b"RIFF" + struct.pack("<I", 4 + 8 + len(fmt) + 8 + len(data)) + b"WAVE")
        f.write(b"fmt " + struct.pack("<I", len(fmt)) + fmt)
        f.write(b"data" + struct.pack("<I", len(data)) + data)
    return path


def multisine(fs, duration_s, tones, dc=0.0):
    """Σ A·sin(2πft + φ) + dc, tones as (f Hz, A m/s², φ rad)."""
    t = np.arange(int(round(fs * duration_s))) / fs
    x = np.full_like(t, dc)
    for f, a, phi in tones:
        x += a * np.sin(2 * np.pi * f * t + phi)
    return x
