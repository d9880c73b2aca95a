#!/usr/bin/env python3
"""Golden response spectra of El Centro 1940 NS (tests/data/analysis_elcentro.dat, the Peknold
version, a copy of tests/data/elcentro.dat from the public repository satish-annigeri/Notebooks, CC0),
computed by algorithms different from shaketable's Nigam-Jennings recurrence:

* `lsim`: scipy.signal.lsim of the state-space SDOF x' = [[0, 1], [-w^2, -2 z w]] x + [0, -1] a_g,
  (matrix exponential with the input linearly interpolated between samples), record followed by
  zeros for one natural period, peaks taken at the samples: same model, different algorithm.
* `pyrotd`: pyrotd.calc_spec_accels (frequency domain), record zero-padded to 4x its length
  (pyrotd needs padding, else FFT wrap-around at long periods). It returns PSA only.

Units: acceleration in g; g = 9.8 m/s^2 (shaketable::units::G) for SD in m.
Run: python3 tools/golden/analysis_spectrum.py > crates/shaketable/tests/data/analysis_spectrum_golden.txt
(numpy, scipy, pyrotd)
Columns: damping period_s psa_g_lsim sa_g_lsim sd_m_lsim psa_g_pyrotd
"""
import pathlib

import numpy as np
import pyrotd
import scipy
from scipy import signal

G = 9.8
here = pathlib.Path(__file__).resolve().parents[2]
text = (here / "crates/shaketable/tests/data/analysis_elcentro.dat").read_text()
vals = [float(v) for line in text.splitlines() if not line.startswith("#") for v in line.split()]
acc_g = np.array(vals[:1559])
dt = 0.02
periods = np.geomspace(0.03, 3.0, 40)

print(f"# scipy {scipy.__version__}, pyrotd {pyrotd.__version__}, numpy {np.__version__}")
print("# damping period_s psa_g_lsim sa_g_lsim sd_m_lsim psa_g_pyrotd")
for z in (0.02, 0.05):
    pad = np.concatenate([acc_g, np.zeros(3 * len(acc_g))])
    rotd = pyrotd.calc_spec_accels(dt, pad, 1.0 / periods, z)
    for T, psa_rotd in zip(periods, rotd["spec_accel"]):
        w = 2 * np.pi / T
        tail = int(np.ceil(T / dt))
        a = np.concatenate([acc_g, np.zeros(tail)]) * G
        t = np.arange(len(a)) * dt
        sys = signal.StateSpace([[0, 1], [-w * w, -2 * z * w]], [[0], [-1]], [[1, 0], [-w * w, -2 * z * w]], [[0], [0]])
        _, y, _ = signal.lsim(sys, a, t)
        sd = np.max(np.abs(y[:, 0]))
        sa = np.max(np.abs(y[:, 1])) / G
        print(f"{z} {float(T)!r} {float(w * w * sd / G)!r} {float(sa)!r} {float(sd)!r} {float(psa_rotd)!r}")
