#!/usr/bin/env python3
"""Speed check of `shaketable frf` against scipy's Welch H1 + coherence on the same data.

Writes a seeded 60 000-row CSV `t,u,y` (1 kHz; white noise u through the 2nd-order IIR of
analysis_frf_example.py, plus 1 % output noise; every value in full round-trip precision), then
times scipy's compute in-process (csd once, welch twice, Hann window, nperseg 1024, 50 % overlap,
constant detrend; best of 5). Reading the file into numpy is not counted for scipy.

With --bin it also times the whole `shaketable frf FILE --input u --output y --fs 1000` process
(best of 5) and checks that its H1 and coherence agree with scipy's.

Run: /work/venv-csv/bin/python tools/golden/frf_speed.py [--csv /tmp/frf_speed.csv]
         [--bin target/release/shaketable]
"""
import argparse
import json
import subprocess
import time

import numpy as np
from scipy import signal

FS = 1000.0
ROWS = 60_000
NPERSEG = 1024


def make_data():
    r, th = 0.97, 2 * np.pi * 50 / FS
    a = [1.0, -2 * r * np.cos(th), r * r]
    b = [0.2, 0.1, -0.05]
    rng = np.random.default_rng(2024)
    u = rng.standard_normal(ROWS)
    y = signal.lfilter(b, a, u)
    y += 0.01 * np.std(y) * rng.standard_normal(ROWS)
    t = np.arange(ROWS) / FS
    return t, u, y


def write_csv(path, t, u, y):
    with open(path, "w") as f:
        f.write("t,u,y\n")
        f.writelines(f"{ti!r},{ui!r},{yi!r}\n" for ti, ui, yi in zip(t.tolist(), u.tolist(), y.tolist()))


def scipy_h1(u, y):
    kw = dict(fs=FS, window="hann", nperseg=NPERSEG, noverlap=NPERSEG // 2, detrend="constant")
    f, pxy = signal.csd(u, y, **kw)
    _, pxx = signal.welch(u, **kw)
    _, pyy = signal.welch(y, **kw)
    h = pxy / pxx
    coh = np.abs(pxy) ** 2 / (pxx * pyy)
    return f, h, coh


def best_of(n, fn):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--csv", default="/tmp/frf_speed.csv", help="where to write the data")
    ap.add_argument("--bin", help="shaketable binary to time on the same file")
    args = ap.parse_args()

    t, u, y = make_data()
    write_csv(args.csv, t, u, y)
    scipy_h1(u, y)  # warm up imports and caches
    t_scipy = best_of(5, lambda: scipy_h1(u, y))
    print(f"data: {args.csv} ({ROWS} rows, 3 columns)")
    print(f"scipy csd + 2 welch + H1 + coherence, in-process, best of 5: {t_scipy * 1e3:.2f} ms")

    if args.bin:
        cmd = [args.bin, "frf", args.csv, "--input", "u", "--output", "y", "--fs", "1000"]
        subprocess.run(cmd, check=True, capture_output=True)  # warm the page cache
        t_bin = best_of(5, lambda: subprocess.run(cmd, check=True, capture_output=True))
        print(f"shaketable frf, whole process, best of 5: {t_bin * 1e3:.2f} ms")
        out = subprocess.run(cmd + ["--format", "json"], check=True, capture_output=True).stdout
        pts = json.loads(out)["points"]
        f, h, coh = scipy_h1(u, y)
        ours_h = np.array([p["re"] + 1j * p["im"] for p in pts])
        ours_coh = np.array([p["coherence"] for p in pts])
        dh = np.max(np.abs(ours_h - h[1:]) / np.abs(h[1:]))
        dc = np.max(np.abs(ours_coh - coh[1:]))
        print(f"agreement with scipy: max relative |dH| {dh:.2e}, max |d coherence| {dc:.2e}")


if __name__ == "__main__":
    main()
