"""Test record for `shaketable identify`: the paper's G_d of eq 43 (Zhang et al. 2016) driven by
band-limited random input, simulated with scipy.signal.lfilter (independent of our filters).

Input: white Gaussian noise (numpy default_rng seed 2016), low-passed by a 4th-order Butterworth
at 100 Hz (the paper identifies with +-1 mm random, 0.1-100 Hz), scaled to 1 mm peak. Output: G_d
applied to it plus white measurement noise of 1e-4 mm RMS. Units: mm. T = 1 ms, 3000 samples.

Run:  python3 tools/golden/tracking_identify_data.py \
        > crates/shaketable/tests/data/tracking_gd_random.csv   (numpy, scipy)
"""
import numpy as np
from scipy import signal

T = 1e-3
N = 3000
rng = np.random.default_rng(2016)
b, a = signal.butter(4, 100.0, fs=1.0 / T)
u = signal.lfilter(b, a, rng.standard_normal(N))
u *= 1.0 / np.max(np.abs(u))

num = 1.3052e-3 * np.polymul(np.polymul([1, -0.8966, 0.3641], [1, -1.126, 1.366]), [1, -3.972, 7.417])
den = np.polymul(np.polymul([1, 0.7426], [1, -0.7161]), np.polymul([1, -1.856, 0.8684], [1, -1.076, 0.6268]))
y = signal.lfilter(num, den, u) + 1e-4 * rng.standard_normal(N)

print("# G_d of eq 43 driven by 0-100 Hz random input; tools/golden/tracking_identify_data.py")
print("t,ref_mm,disp_mm")
for k in range(N):
    print(f"{k * T:.3f},{u[k]:.9e},{y[k]:.9e}")
