"""Largest relative difference of the identified models' frequency responses of two parameter
files (as `shaketable commission` writes them), 0.1-30 Hz: |H_a - H_b| / |H_b| per table and DOF.

    python3 tools/compare_models.py A/params.toml B/params.toml [f_lo f_hi]
"""
import cmath
import math
import sys
import tomllib


def response(model, f):
    z = cmath.exp(2j * math.pi * f * model["dt"])
    num = sum(c * z ** (-k) for k, c in enumerate(model["num"]))
    den = sum(c * z ** (-k) for k, c in enumerate(model["den"]))
    return num / den


def main():
    a, b = (tomllib.load(open(p, "rb")) for p in sys.argv[1:3])
    lo, hi = (float(x) for x in sys.argv[3:5]) if len(sys.argv) > 4 else (0.1, 30.0)
    freqs = [lo * (hi / lo) ** (k / 400) for k in range(401)]
    worst = 0.0
    for ma in a.get("model", []):
        mb = next(m for m in b["model"] if m["table"] == ma["table"] and m["dof"] == ma["dof"])
        d = max(abs(response(ma, f) - response(mb, f)) / abs(response(mb, f)) for f in freqs)
        print(f"table {ma['table']} {ma['dof']}: max |H_a - H_b| / |H_b| = {100 * d:.3f} % ({lo}-{hi} Hz)")
        worst = max(worst, d)
    print(f"worst: {100 * worst:.3f} %")


main()
