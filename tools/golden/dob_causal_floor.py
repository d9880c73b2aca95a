"""Tracking-error floor of the causal ZPETC + disturbance observer (docs/tracking-results.md).

The causal inverse of eq 25 leaves G G^-1 = z^-P eq30; at its best (eq 30 = 1, an exact model)
the loop behind the inverse is a pure delay z^-P. Around it, eq 39 without disturbance gives

  printed observer (Fig. 12, nominal model 1):  e/r = (1 - Q)(1 - z^-P) / (1 - Q + z^-P Q)
  delay-matched observer (nominal z^-P):        e/r = 1 - z^-P   (the feed-forward's own)

with Q the eq 37 filter 1/(tau s + 1)^2, tau = 1/(2 pi f_q), Tustin at 1 ms. The table prints
|e/r| on a 20 Hz sine (Fig. 24) and the RMS of |e/r| over a flat 0.1-30 Hz band (Table 6's
random signal), and whether the printed observer's loop is stable (roots of the characteristic
polynomial (1 - Q) + z^-P Q inside the unit circle). P = 4 is G_d's (eq 43) lag, 5 one tick more.

Last, the same floor as a ratio to the traditional loop's error on the paper's own identified
closed loop G_d (eq 43, p = 4): traditional |1 - G_d|, floor |1 - z^-4|, over the flat band
and at 20 Hz (the paper's printed FF + DOB ratios are 0.19 / 0.20 and 0.136 / 0.097).

Run: python tools/golden/dob_causal_floor.py   (numpy, scipy)
"""
import numpy as np
from scipy import signal

DT = 1e-3


def q_filter(f_q):
    tau = 1.0 / (2.0 * np.pi * f_q)
    b, a = signal.bilinear([1.0], np.polymul([tau, 1.0], [tau, 1.0]), 1.0 / DT)
    return b, a


def response(b, a, f):
    zi = np.exp(-1j * 2.0 * np.pi * np.asarray(f) * DT)  # z^-1
    return np.polyval(b[::-1], zi) / np.polyval(a[::-1], zi)


def printed_stable(p, b, a):
    n = max(len(a), len(b) + p)
    ch = np.zeros(n)
    ch[: len(a)] += a
    ch[: len(b)] -= b
    ch[p : p + len(b)] += b
    return np.max(np.abs(np.roots(ch))) < 1.0


def main():
    band = np.linspace(0.1, 30.0, 600)
    print("| P | f_q (Hz) | printed loop | 20 Hz printed | 20 Hz FF floor | band RMS printed | band RMS FF floor |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for p in (4, 5):
        for f_q in (4, 8, 16, 24, 32, 48):
            b, a = q_filter(f_q)
            rows = []
            for f in (np.array([20.0]), band):
                q = response(b, a, f)
                zp = np.exp(-1j * 2.0 * np.pi * f * DT * p)
                printed = np.abs((1 - q) * (1 - zp) / (1 - q + zp * q))
                floor = np.abs(1 - zp)
                rows.append((np.sqrt(np.mean(printed**2)), np.sqrt(np.mean(floor**2))))
            stable = "stable" if printed_stable(p, b, a) else "UNSTABLE"
            print(
                f"| {p} | {f_q} | {stable} | {rows[0][0]:.3f} | {rows[0][1]:.3f} | {rows[1][0]:.3f} | {rows[1][1]:.3f} |"
            )


def paper_gd_floor():
    def expand(factors):
        p = np.array([1.0])
        for f in factors:
            p = np.polymul(p, np.array(f, dtype=float))
        return p

    num = 1.3052e-3 * np.polymul(
        expand([[1, -0.8966, 0.3641]]), expand([[1, -1.126, 1.366], [1, -3.972, 7.417]])
    )
    den = expand([[1, 0.7426], [1, -0.7161], [1, -1.856, 0.8684], [1, -1.076, 0.6268]])
    for label, f in (("flat 0.1-30 Hz", np.linspace(0.1, 30.0, 3000)), ("20 Hz", np.array([20.0]))):
        z = np.exp(1j * 2.0 * np.pi * f * DT)
        g = np.polyval(num, z) / np.polyval(den, z)
        trad = np.sqrt(np.mean(np.abs(1 - g) ** 2))
        floor = np.sqrt(np.mean(np.abs(1 - z**-4) ** 2))
        print(f"G_d, {label}: traditional |1 - G_d| {trad:.3f}, causal floor |1 - z^-4| {floor:.3f}, ratio {floor / trad:.3f}")


if __name__ == "__main__":
    main()
    paper_gd_floor()
