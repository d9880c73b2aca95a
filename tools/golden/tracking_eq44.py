"""Golden data for the ZPETC inverse of eq 43 -> eq 44 (Zhang et al. 2016), by numpy.polymul.

Expands the PRINTED factors of eq 44 (no root finding), in descending powers of z:

    G^-1(z) = M(z) * N-(z^-1) / (K * N+(z) * N-(1)^2 * z^p)

with N-(z^-1) z^p written as the reversed polynomial of N-(z), so the causal inverse is

    inverse_num = M(z) * rev(N-)(z) / (K * N-(1)^2),   inverse_den = z^(2p) * N+(z)

(den monic). For G_d2 the printed gain 1.8497e-4 is negated (the factor (z - 10.9) makes the
printed DC gain negative; docs/paper-errata.md, "Eq 43"), so its inverse numerator is the
negative of the printed one.

Run:  python3 tools/golden/tracking_eq44.py > crates/shaketable/tests/data/tracking_eq44.json   (numpy)
"""
import json
import numpy as np


def expand(factors):
    p = np.array([1.0])
    for f in factors:
        p = np.polymul(p, np.array(f, dtype=float))
    return p


def inverse(gain, stable, unstable, poles):
    m = expand(poles)
    nminus = expand(unstable)
    nplus = expand(stable)
    p = len(nminus) - 1
    num = np.polymul(m, nminus[::-1]) / (gain * np.polyval(nminus, 1.0) ** 2)
    den = np.polymul(np.r_[1.0, np.zeros(2 * p)], nplus)
    return p, num, den, np.polymul(nplus, nminus) * gain, m


models = {
    "paper-gd": dict(
        gain=1.3052e-3,
        stable=[[1, -0.8966, 0.3641]],
        unstable=[[1, -1.126, 1.366], [1, -3.972, 7.417]],
        poles=[[1, 0.7426], [1, -0.7161], [1, -1.856, 0.8684], [1, -1.076, 0.6268]],
    ),
    "paper-gd2": dict(
        gain=-1.8497e-4,
        stable=[[1, 0.5198], [1, -1.265, 0.5542]],
        unstable=[[1, -10.9], [1, 1.681, 1.98]],
        poles=[[1, 0.7768], [1, -0.7411], [1, -1.859, 0.8713], [1, -1.079, 0.725]],
    ),
}
out = {}
for name, m in models.items():
    p, num, den, g_num, g_den = inverse(**m)
    out[name] = {
        "p": p,
        "model_num": g_num.tolist(),
        "model_den": g_den.tolist(),
        "inverse_num": num.tolist(),
        "inverse_den": den.tolist(),
        "dc_gain": float(np.polyval(g_num, 1.0) / np.polyval(g_den, 1.0)),
    }
print(json.dumps(out, indent=1))
