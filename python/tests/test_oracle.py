"""The package against computations that share none of its code: the analog W_h of ISO 8041-1
applied by FFT, the ISO 5349-1 table, and the model's frequency response on a steady sine."""

import numpy as np
import pytest

import havsim
from conftest import multisine

# short records and offsets on purpose: their warnings are compared, not shown
pytestmark = pytest.mark.filterwarnings("ignore::havsim.HavsimWarning")

# ISO 8041-1 Table 3, exact parameters (docs/iso.md)
F1, F2, F3, F4 = 10**0.8, 10**3.1, 100 / (2 * np.pi), 100 / (2 * np.pi)
Q1 = Q2 = 1 / np.sqrt(2)
Q4 = 0.64


def w_h(f):
    """|W_h(f)| = |H_h·H_l·H_t| at s = j2πf (the analog weighting, no discretisation)."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w3, w4 = (2 * np.pi * F for F in (F1, F2, F3, F4))
    with np.errstate(divide="ignore", invalid="ignore"):
        hh = 1 / (1 + w1 / (Q1 * s) + (w1 / s) ** 2)
        hl = 1 / (1 + s / (Q2 * w2) + (s / w2) ** 2)
        ht = (1 + s / w3) / (1 + s / (Q4 * w4) + (s / w4) ** 2)
    return np.nan_to_num(np.abs(hh * hl * ht))


def fft_weighted_rms(x):
    """The r.m.s. of x weighted by the analog W_h in the frequency domain (x periodic)."""
    n = len(x)
    spectrum = np.fft.rfft(x) * w_h(np.fft.rfftfreq(n, 1 / FS_ORACLE))
    return np.sqrt(np.mean(np.fft.irfft(spectrum, n) ** 2))


FS_ORACLE = 20_000.0
# whole numbers of cycles in every second: the 1 s settled away leaves a periodic record
TONES = [(8, 2.0, 0.1), (16, 3.0, 0.7), (31, 4.0, 1.3), (63, 5.0, 2.1), (125, 3.0, 0.4),
         (250, 2.0, 2.9), (500, 1.5, 1.7), (1000, 1.0, 0.2)]


def test_the_oracle_is_iso_8041s_weighting():
    # reference point 500 rad/s and a few ISO 5349-1 Table A.2 factors
    assert w_h(79.577) == pytest.approx(0.2020, abs=5e-5)
    for f, want in [(6.3, 0.727), (12.5, 0.958), (100, 0.160), (1000, 0.0135)]:
        assert w_h(f) == pytest.approx(want, rel=5e-3)


@pytest.mark.parametrize("fs", [10_000.0, 20_000.0])
def test_weighted_rms_agrees_with_the_analog_weighting_by_fft(fs):
    # ISO 8041-1 allows the realised W_h +12 %/-11 % (10-794 Hz); docs/iso.md promises 0.1 %
    # at every rate >= 10 kHz. Tones up to 1 kHz, where the digital filter is closest, measure
    # 1e-6 (10 kHz) and 1e-7 (20 kHz) from the FFT oracle (exact for this periodic record): the
    # test holds 1e-5, so a regression far below the promise still shows.
    global FS_ORACLE
    FS_ORACLE = fs
    x = multisine(fs, 10.0, TONES)
    want = fft_weighted_rms(x)
    analytic = np.sqrt(sum((a * w_h(f)) ** 2 / 2 for f, a, _ in TONES))
    assert want == pytest.approx(analytic, rel=1e-9)  # the oracle is self-consistent
    got = havsim.weighted_rms(x, fs, settle=1.0)
    assert got == pytest.approx(want, rel=1e-5)
    # three axes: each column its own a_hw
    xyz = np.column_stack([0.5 * x, x[::-1].copy(), 2 * x])
    got3 = havsim.weighted_rms(xyz, fs, settle=1.0)
    assert got3.shape == (3,)
    # (time reversal keeps the magnitude spectrum, so the middle axis has the same a_hw)
    np.testing.assert_allclose(got3, [0.5 * want, want, 2 * want], rtol=1e-5)


@pytest.mark.parametrize("f", [31.5, 80.0, 250.0])
def test_replay_on_a_sine_gives_the_transmissibility_magnitude(f):
    # At one frequency the W_h weighting scales handle and site alike, so a_w,site / a_w,handle
    # = |T(f)|: the time-domain model (exact first-order-hold stepping) against the frequency
    # response's second-order solve, after 1 s of settling; measured <= 4.4e-5, held to 2e-4.
    fs = 20_000.0
    x = multisine(fs, 5.0, [(f, 10.0, 0.0)])
    r = havsim.replay(x, fs, gloves=["bare", "gel-filled"], sites=["fingers", "palm"], settle=1.0)
    rows = [row for row in r["results"] if row["site"] != "handle"]
    assert len(rows) == 4
    for row in rows:
        t = havsim.transmissibility([f], glove=row["glove"], site=row["site"])[0]
        assert row["transmissibility"] == pytest.approx(abs(t), rel=2e-4), row
    # and the handle's a_w is the sine's A/√2·|W_h(f)|
    assert r["results"][0]["a_w_rms"] == pytest.approx(10 / np.sqrt(2) * w_h(f), rel=1e-5)


def test_simulate_on_a_sine_has_the_transmissibility_amplitude_and_phase():
    fs, f = 20_000.0, 80.0
    x = multisine(fs, 2.0, [(f, 1.0, 0.0)])
    y = havsim.simulate(x, fs, glove="gel-filled", sites=["fingers", "palm"])
    t = np.arange(len(x)) / fs
    steady = t >= 1.0
    for j, site in enumerate(["fingers", "palm"]):
        want = havsim.transmissibility([f], glove="gel-filled", site=site)[0]
        # least-squares fit of a·sin + b·cos over the steady second: T = a + jb
        basis = np.column_stack([np.sin(2 * np.pi * f * t[steady]), np.cos(2 * np.pi * f * t[steady])])
        (a, b), *_ = np.linalg.lstsq(basis, y[steady, j], rcond=None)
        assert abs(complex(a, b) / want - 1) < 2e-4, site
