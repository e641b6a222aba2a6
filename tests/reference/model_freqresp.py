#!/usr/bin/env python3
"""Independent reference for havsim's frequency response.

The bare and gloved matrices are typed in by hand from the seed paper's equations (1) and (5)
(Sabu et al. 2022), minus signs restored, with the errata of docs/model.md: row z_p of eq. (1)
uses k2/c2 (not k1/c1), and the z_ua-theta_b coupling is k_s*h (as eq. (5) prints it; eq. (1)'s
extraction shows k_e*h). Parameters are typed from the paper's Tables 1 and 2 and model.md's
defaults for J_ua, h, J_b. Nothing here reads havsim's files.

Run: python3 tests/reference/model_freqresp.py > tests/reference/transmissibility.csv
"""
import numpy as np

P = dict(m_f=0.019, m_tf=0.003, m_tp=0.004, m_p=0.466, m_fa=1.09, m_ua=1.15,
         J_ua=0.0050, J_b=3.4, l_us=0.1156, l_ue=0.0894, h=0.50,
         k1=9216, k2=41261, k3=6478, kw=13480, ke=4123, ks=4467, kre=128, krs=1210.5, krb=2530.16,
         c1=23.85, c2=6.39, c3=2.09, cw=109.35, ce=50.31, cs=32.11, cre=2.24, crs=2.65, crb=97.47)
GLOVES = {
    "air-bladder": dict(m1=0, m4=0.0673, m5=0, m6=0.0107, c4=57, c5=86, c6=0, c7=0,
                        k4=327301, k5=177385, k6=2116, k7=923),
    "gel-filled": dict(m1=0, m4=0.0651, m5=0, m6=0.0674, c4=75, c5=163, c6=0, c7=1,
                       k4=454779, k5=286537, k6=0, k7=2417),
}


def arm_block(k, e, s, re, rs, rb, lue, lus, h):
    """Rows z_fa, z_ua, theta_ua, theta_b of eq. (1)/(5) without the wrist term."""
    return np.array([
        [e, -e, e * lue, 0],
        [-e, e + s, s * lus - e * lue, -s * h],
        [e * lue, s * lus - e * lue, re + rs + s * lus**2 + e * lue**2, -rs - s * h * lus],
        [0, -s * h, -rs - s * h * lus, rs + rb + s * h**2],
    ], dtype=float)


def bare(p, t):  # t = 'k' or 'c'
    g = lambda n: p[t + n]
    M = np.diag([p["m_f"], p["m_p"], p["m_fa"], p["m_ua"], p["J_ua"], p["J_b"]])
    X = np.zeros((6, 6))
    X[0, 0] = g("1") + g("3"); X[0, 1] = X[1, 0] = -g("3")
    X[1, 1] = g("2") + g("3") + g("w"); X[1, 2] = X[2, 1] = -g("w")
    X[2:, 2:] = arm_block(None, g("e"), g("s"), g("re"), g("rs"), g("rb"), p["l_ue"], p["l_us"], p["h"])
    X[2, 2] += g("w")
    f = np.zeros(6); f[0] = g("1"); f[1] = g("2")
    return M, X, f


def gloved(p, q, t):
    g = lambda n: p.get(t + n, q.get(t + n))
    M = np.diag([p["m_f"] + q["m5"], p["m_p"] + q["m6"], p["m_tf"] + q["m1"], p["m_tp"] + q["m4"],
                 p["m_fa"], p["m_ua"], p["J_ua"], p["J_b"]])
    X = np.zeros((8, 8))
    X[0, 0] = g("1") + g("3") + g("7"); X[0, 1] = X[1, 0] = -g("3") - g("7"); X[0, 2] = X[2, 0] = -g("1")
    X[1, 1] = g("2") + g("3") + g("7") + g("w"); X[1, 3] = X[3, 1] = -g("2"); X[1, 4] = X[4, 1] = -g("w")
    X[2, 2] = g("1") + g("4") + g("6"); X[2, 3] = X[3, 2] = -g("6")
    X[3, 3] = g("2") + g("5") + g("6")
    X[4:, 4:] = arm_block(None, g("e"), g("s"), g("re"), g("rs"), g("rb"), p["l_ue"], p["l_us"], p["h"])
    X[4, 4] += g("w")
    f = np.zeros(8); f[2] = g("4"); f[3] = g("5")
    return M, X, f


def response(M, K, C, kin, cin, freq):
    w = 2 * np.pi * freq
    return np.linalg.solve(K - w * w * M + 1j * w * C, kin + 1j * w * cin)


def main():
    freqs = [4.0, 12.0, 31.5, 57.0, 145.0, 400.0, 1000.0, 1250.0, 2000.0]
    print("glove,site,freq_hz,magnitude,phase_deg")
    rows = []
    M, K, kin = bare(P, "k"); _, C, cin = bare(P, "c")
    rows.append(("bare", M, K, C, kin, cin, {"fingers": 0, "palm": 1, "forearm": 2}))
    for name, q in GLOVES.items():
        M, K, kin = gloved(P, q, "k"); _, C, cin = gloved(P, q, "c")
        rows.append((name, M, K, C, kin, cin,
                     {"fingers": 0, "palm": 1, "forearm": 4, "glove-fingers": 2, "glove-palm": 3}))
    for name, M, K, C, kin, cin, sites in rows:
        for site, i in sites.items():
            for f in freqs:
                t = response(M, K, C, kin, cin, f)[i]
                print(f"{name},{site},{f},{abs(t):.10e},{np.degrees(np.angle(t)):.8f}")


if __name__ == "__main__":
    main()
