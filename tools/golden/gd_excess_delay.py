"""Non-minimum-phase lag of the paper's identified closed loop G_d (eq 43), for docs/sync-results.md.

G_d has relative degree 0 and four zeros outside the unit circle; its excess phase over the
minimum-phase function with the same magnitude is the phase of the all-pass factor
prod (z - q) / (1 - conj(q) z) over those zeros q (unit DC gain for conjugate pairs). Expressed
as a delay (phase lag / omega) it is what no feedback law acting through the loop can remove:
the synchronization correction of Fig. 9 enters exactly there.

Run: python tools/golden/gd_excess_delay.py   (numpy)
"""
import numpy as np

DT = 1e-3
UNSTABLE = [[1, -1.126, 1.366], [1, -3.972, 7.417]]  # eq 43's N-(z) factors


def main():
    zeros = np.concatenate([np.roots(u) for u in UNSTABLE])
    print("unstable zeros of G_d:", ", ".join(f"{q.real:.3f}{q.imag:+.3f}j" for q in zeros))
    print("| f (Hz) | excess phase (deg) | as a delay (ms) |")
    print("|---:|---:|---:|")
    for f in (5, 10, 15, 20, 25, 30, 40, 60):
        z = np.exp(1j * 2 * np.pi * f * DT)
        allpass = np.prod([(z - q) / (1 - np.conj(q) * z) for q in zeros])
        lag = -np.angle(allpass)
        print(f"| {f} | {np.degrees(lag):.1f} | {lag / (2 * np.pi * f) * 1e3:.2f} |")


if __name__ == "__main__":
    main()
