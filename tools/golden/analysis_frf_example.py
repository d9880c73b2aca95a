#!/usr/bin/env python3
"""Example CSV for `shaketable frf` (docs/analysis.md): seeded white noise u through the 2nd-order
IIR y[n] = 0.2 u[n] + 0.1 u[n-1] - 0.05 u[n-2] - a1 y[n-1] - a2 y[n-2] (pole radius 0.97 at 50 Hz),
plus 1 % output noise, at 1 kHz for 8.192 s. The exact response is the polynomial ratio at e^{jw}.
Run: python3 tools/golden/analysis_frf_example.py > crates/shaketable/tests/data/analysis_frf_example.csv
(numpy, scipy)
"""
import numpy as np
from scipy import signal

fs = 1000.0
n = 8192
r, th = 0.97, 2 * np.pi * 50 / fs
a = [1.0, -2 * r * np.cos(th), r * r]
b = [0.2, 0.1, -0.05]
rng = np.random.default_rng(7)
u = rng.standard_normal(n)
y = signal.lfilter(b, a, u)
y += 0.01 * np.std(y) * rng.standard_normal(n)
print("t,u,y")
for i in range(n):
    print(f"{i / fs:.3f},{u[i]:.6g},{y[i]:.6g}")
