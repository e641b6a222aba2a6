#!/usr/bin/env python3
"""Independent reference for havsim's virtual glove test (TR_M, TR_H).

TR_s^2 = int |T(f)|^2 |W_h(f)|^2 S(f) df / int |W_h(f)|^2 S(f) df  (shared/spec/iso.md), with
S(f) = |H_hp(f) H_lp(f)|^2 (2nd-order Butterworth, M: 31.5-200 Hz, H: 200-1000 Hz), W_h with the
exact ISO 8041-1 parameters, and T from the hand-typed matrices of model_freqresp.py. The
integrals are done with scipy.integrate.quad over 0.1 Hz - 100 kHz in log f (adaptive), not on
havsim's grid.

Run: python3 tests/reference/glove_test_reference.py > tests/reference/glove_test.csv
"""
import numpy as np
from scipy.integrate import quad

from model_freqresp import P, GLOVES, gloved, response


def wh(f):
    s = 2j * np.pi * f
    w1, w2 = 2 * np.pi * 10**0.8, 2 * np.pi * 10**3.1
    w3 = w4 = 2 * np.pi * 100 / (2 * np.pi)
    q1 = q2 = 1 / np.sqrt(2)
    q4 = 0.64
    hh = 1 / (1 + w1 / (q1 * s) + (w1 / s) ** 2)
    hl = 1 / (1 + s / (q2 * w2) + (s / w2) ** 2)
    ht = (1 + s / w3) / (1 + s / (q4 * w4) + (s / w4) ** 2)
    return abs(hh * hl * ht)


def butter_bp(f, lo, hi):
    s = 2j * np.pi * f
    wl, wh_ = 2 * np.pi * lo, 2 * np.pi * hi
    q = 1 / np.sqrt(2)
    hp = 1 / (1 + wl / (q * s) + (wl / s) ** 2)
    lp = 1 / (1 + s / (q * wh_) + (s / wh_) ** 2)
    return abs(hp * lp) ** 2


def tr(tmag, lo, hi):
    g = lambda u: wh(np.exp(u)) ** 2 * butter_bp(np.exp(u), lo, hi) * np.exp(u)
    a, b = np.log(0.1), np.log(1e5)
    pts = list(np.log([lo, hi, 1000.0, 2000.0]))
    num = quad(lambda u: g(u) * tmag(np.exp(u)) ** 2, a, b, points=pts, limit=500, epsabs=0, epsrel=1e-10)[0]
    den = quad(g, a, b, points=pts, limit=500, epsabs=0, epsrel=1e-10)[0]
    return np.sqrt(num / den)


def main():
    print("glove,site,tr_m,tr_h")
    for name, q in GLOVES.items():
        M, K, kin = gloved(P, q, "k")
        _, C, cin = gloved(P, q, "c")
        for site, i in (("palm", 3), ("fingers", 2)):
            t = lambda f: abs(response(M, K, C, kin, cin, f)[i])
            print(f"{name},{site},{tr(t, 31.5, 200.0):.8f},{tr(t, 200.0, 1000.0):.8f}")


if __name__ == "__main__":
    main()
