#!/usr/bin/env python3
"""Golden data for shaketable::dsp::filter: scipy.signal.butter(..., output='sos') and sosfiltfilt.

Run: python3 tools/golden/analysis_filter.py > crates/shaketable/tests/data/analysis_filter_golden.txt
(numpy, scipy)
Input signal (reproduced in the Rust test): x[i] = sin(2 pi 3 t) + 0.5 sin(2 pi 120 t) + 0.2 t,
t = i / fs, fs = 1000 Hz, 600 samples.
Format: lines 'case NAME', 'sos b0 b1 b2 a0 a1 a2' (one per section), 'y v0 v1 ...' (sosfiltfilt).
"""
import numpy as np
import scipy
from scipy import signal

fs = 1000.0
n = 600
t = np.arange(n) / fs
x = np.sin(2 * np.pi * 3 * t) + 0.5 * np.sin(2 * np.pi * 120 * t) + 0.2 * t
cases = [
    ("lowpass4_30", signal.butter(4, 30.0, "lowpass", fs=fs, output="sos")),
    ("highpass3_20", signal.butter(3, 20.0, "highpass", fs=fs, output="sos")),
    ("bandpass2_5_80", signal.butter(2, [5.0, 80.0], "bandpass", fs=fs, output="sos")),
    ("lowpass5_100", signal.butter(5, 100.0, "lowpass", fs=fs, output="sos")),
]
print(f"# scipy {scipy.__version__}, numpy {np.__version__}")
for name, sos in cases:
    print(f"case {name}")
    for row in sos:
        print("sos " + " ".join(repr(float(v)) for v in row))
    y = signal.sosfiltfilt(sos, x)
    print("y " + " ".join(repr(float(v)) for v in y))
