//! Filter design (Butterworth) and zero-phase offline filtering.
//!
//! Design: the analog Butterworth prototype (poles `p_k = exp(j pi (2k + n - 1) / (2n))`,
//! k = 1..n, on the unit circle of the left half plane) is scaled to the pre-warped cut-off
//! `W = 2 fs tan(pi f_c / fs)` (low-pass `s = W p`, high-pass `s = W / p`, band-pass
//! `s^2 + W0^2 = B s p` with `W0^2 = W1 W2`, `B = W2 - W1`), then mapped to z by the bilinear
//! transform `z = (2 fs + s) / (2 fs - s)`. Because of the pre-warp the digital magnitude is
//! exactly `|H| = 1 / sqrt(1 + (w_a / W)^(2n))` with `w_a = 2 fs tan(w / 2)` (low-pass), which is
//! what the tests check.
//!
//! The result is kept as second-order sections ([`Sos`], `b0 + b1 z^-1 + b2 z^-2` over
//! `1 + a1 z^-1 + a2 z^-2`), each scaled to unit gain at the pass-band reference (DC for low-pass,
//! Nyquist for high-pass, the centre `W0` for band-pass), the same layout as
//! `scipy.signal.butter(..., output='sos')`.
//!
//! Filtering: [`sosfilt`] (causal, transposed direct form II), [`sosfiltfilt`] (zero phase:
//! forward and backward with odd extension and steady-state initial conditions, as scipy's
//! `sosfiltfilt`), and [`BiquadCascade`], a real-time [`Block`] that never allocates.

use std::f64::consts::PI;

use thiserror::Error;

use crate::Block;

/// Errors from filter design or filtering.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FilterError {
    /// A design parameter is out of range; names the field.
    #[error("filter parameter `{field}` is invalid: {reason}")]
    InvalidParameter {
        /// Field name.
        field: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// The signal is too short for zero-phase filtering with this filter.
    #[error("signal of {len} samples is too short for zero-phase filtering (need more than {needed})")]
    SignalTooShort {
        /// Signal length.
        len: usize,
        /// Padding length the filter needs.
        needed: usize,
    },
}

/// One second-order section `(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sos {
    /// Numerator `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator `[a1, a2]` (a0 = 1).
    pub a: [f64; 2],
}

impl Sos {
    /// Complex frequency response at normalised angular frequency `w` (rad/sample), as (re, im).
    pub fn response(&self, w: f64) -> (f64, f64) {
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        let nr = self.b[0] + self.b[1] * c1 + self.b[2] * c2;
        let ni = self.b[1] * s1 + self.b[2] * s2;
        let dr = 1.0 + self.a[0] * c1 + self.a[1] * c2;
        let di = self.a[0] * s1 + self.a[1] * s2;
        let den = dr * dr + di * di;
        ((nr * dr + ni * di) / den, (ni * dr - nr * di) / den)
    }

    /// Steady-state gain for a constant input (z = 1).
    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// Steady-state transposed-direct-form-II state for a unit constant input.
    fn unit_step_state(&self) -> [f64; 2] {
        let g = self.dc_gain();
        [g - self.b[0], self.b[2] - self.a[1] * g]
    }

    /// One sample through the section in transposed direct form II.
    #[inline]
    pub fn step(&self, state: &mut [f64; 2], x: f64) -> f64 {
        let y = self.b[0] * x + state[0];
        state[0] = self.b[1] * x - self.a[0] * y + state[1];
        state[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

/// Pass-band shape of a Butterworth design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BandType {
    /// Pass below `cutoff_hz`.
    LowPass {
        /// -3 dB frequency in Hz.
        cutoff_hz: f64,
    },
    /// Pass above `cutoff_hz`.
    HighPass {
        /// -3 dB frequency in Hz.
        cutoff_hz: f64,
    },
    /// Pass between `low_hz` and `high_hz` (order doubles: 2n poles).
    BandPass {
        /// Lower -3 dB frequency in Hz.
        low_hz: f64,
        /// Upper -3 dB frequency in Hz.
        high_hz: f64,
    },
}

/// A Butterworth filter as a cascade of second-order sections.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    /// The sections, applied in order.
    pub sections: Vec<Sos>,
    /// Sample rate in Hz.
    pub fs: f64,
    /// Prototype order n.
    pub order: usize,
    /// Band.
    pub band: BandType,
}

#[derive(Clone, Copy, Debug)]
struct C64 {
    re: f64,
    im: f64,
}

impl C64 {
    fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)
    }
    fn scale(self, k: f64) -> Self {
        Self::new(self.re * k, self.im * k)
    }
    fn div(self, o: Self) -> Self {
        let d = o.re * o.re + o.im * o.im;
        Self::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
    fn sqrt(self) -> Self {
        let r = (self.re * self.re + self.im * self.im).sqrt();
        let re = ((r + self.re) / 2.0).max(0.0).sqrt();
        let im = ((r - self.re) / 2.0).max(0.0).sqrt().copysign(self.im);
        Self::new(re, im)
    }
}

impl Butterworth {
    /// Design an order-`order` Butterworth filter at sample rate `fs` (Hz).
    ///
    /// Errors name the field: `order` must be 1..=20, `fs` positive and finite, cut-offs strictly
    /// between 0 and fs/2 (and `low_hz < high_hz`).
    pub fn design(order: usize, band: BandType, fs: f64) -> Result<Self, FilterError> {
        let invalid = |field: &'static str, reason: String| FilterError::InvalidParameter { field, reason };
        if !(1..=20).contains(&order) {
            return Err(invalid("order", format!("{order} is not in 1..=20")));
        }
        if !(fs.is_finite() && fs > 0.0) {
            return Err(invalid("fs", format!("{fs} Hz is not a positive sample rate")));
        }
        let nyq = fs / 2.0;
        let check = |field: &'static str, f: f64| {
            if f.is_finite() && f > 0.0 && f < nyq {
                Ok(())
            } else {
                Err(invalid(
                    field,
                    format!("{f} Hz is not strictly between 0 and fs/2 = {nyq} Hz"),
                ))
            }
        };
        let warp = |f: f64| 2.0 * fs * (PI * f / fs).tan();
        let proto: Vec<C64> = (1..=order)
            .map(|k| {
                let th = PI * (2 * k + order - 1) as f64 / (2 * order) as f64;
                C64::new(th.cos(), th.sin())
            })
            .collect();
        // Analog poles (upper half plane and real only; conjugates implied), zeros of each
        // section in z, and the reference frequency (rad/sample) for unit gain.
        let (analog_poles, zeros_z, w_ref): (Vec<C64>, (f64, f64), f64) = match band {
            BandType::LowPass { cutoff_hz } => {
                check("cutoff_hz", cutoff_hz)?;
                let w = warp(cutoff_hz);
                (proto.iter().map(|p| p.scale(w)).collect(), (-1.0, -1.0), 0.0)
            }
            BandType::HighPass { cutoff_hz } => {
                check("cutoff_hz", cutoff_hz)?;
                let w = warp(cutoff_hz);
                (
                    proto.iter().map(|p| C64::new(w, 0.0).div(*p)).collect(),
                    (1.0, 1.0),
                    PI,
                )
            }
            BandType::BandPass { low_hz, high_hz } => {
                check("low_hz", low_hz)?;
                check("high_hz", high_hz)?;
                if low_hz >= high_hz {
                    return Err(invalid(
                        "low_hz",
                        format!("{low_hz} Hz is not below high_hz = {high_hz} Hz"),
                    ));
                }
                let (w1, w2) = (warp(low_hz), warp(high_hz));
                let w0sq = w1 * w2;
                let bw = w2 - w1;
                let mut poles = Vec::with_capacity(2 * order);
                for p in &proto {
                    let pb = p.scale(bw);
                    let disc = pb.mul(pb).sub(C64::new(4.0 * w0sq, 0.0)).sqrt();
                    poles.push(pb.add(disc).scale(0.5));
                    poles.push(pb.sub(disc).scale(0.5));
                }
                let w_center = 2.0 * (w0sq.sqrt() / (2.0 * fs)).atan();
                (poles, (1.0, -1.0), w_center)
            }
        };
        let k2 = 2.0 * fs;
        let to_z = |s: C64| C64::new(k2, 0.0).add(s).div(C64::new(k2, 0.0).sub(s));
        let mut z_poles: Vec<C64> = analog_poles.into_iter().map(to_z).collect();
        // Keep one of each conjugate pair (im > 0) and the real poles.
        let tol = 1e-12;
        let mut complex: Vec<C64> = z_poles.iter().copied().filter(|p| p.im > tol).collect();
        let mut real: Vec<f64> = z_poles
            .iter()
            .filter(|p| p.im.abs() <= tol)
            .map(|p| p.re)
            .collect();
        z_poles.clear();
        // Order sections from the pole farthest from the unit circle to the nearest (as scipy).
        complex.sort_by(|a, b| {
            let ra = a.re * a.re + a.im * a.im;
            let rb = b.re * b.re + b.im * b.im;
            ra.total_cmp(&rb)
        });
        real.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
        let mut sections = Vec::new();
        let mut real_iter = real.chunks(2);
        for chunk in real_iter.by_ref() {
            let (b, a) = if chunk.len() == 2 {
                (
                    [1.0, -(zeros_z.0 + zeros_z.1), zeros_z.0 * zeros_z.1],
                    [-(chunk[0] + chunk[1]), chunk[0] * chunk[1]],
                )
            } else {
                ([1.0, -zeros_z.0, 0.0], [-chunk[0], 0.0])
            };
            sections.push(Sos { b, a });
        }
        for p in complex {
            sections.push(Sos {
                b: [1.0, -(zeros_z.0 + zeros_z.1), zeros_z.0 * zeros_z.1],
                a: [-2.0 * p.re, p.re * p.re + p.im * p.im],
            });
        }
        for s in &mut sections {
            let (re, im) = s.response(w_ref);
            let g = (re * re + im * im).sqrt();
            for b in &mut s.b {
                *b /= g;
            }
        }
        Ok(Self {
            sections,
            fs,
            order,
            band,
        })
    }

    /// Magnitude of the cascade at `f_hz`.
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz / self.fs;
        self.sections
            .iter()
            .map(|s| {
                let (re, im) = s.response(w);
                (re * re + im * im).sqrt()
            })
            .product()
    }
}

/// Causal filtering through a cascade of sections from zero initial state (scipy `sosfilt`).
pub fn sosfilt(sections: &[Sos], x: &[f64]) -> Vec<f64> {
    let mut y = x.to_vec();
    let mut states = vec![[0.0; 2]; sections.len()];
    filter_in_place(sections, &mut states, &mut y);
    y
}

fn filter_in_place(sections: &[Sos], states: &mut [[f64; 2]], y: &mut [f64]) {
    for (s, st) in sections.iter().zip(states.iter_mut()) {
        for v in y.iter_mut() {
            *v = s.step(st, *v);
        }
    }
}

/// Steady-state initial state of a cascade for a unit constant input (scipy `sosfilt_zi`).
fn cascade_unit_step_state(sections: &[Sos]) -> Vec<[f64; 2]> {
    let mut gain = 1.0;
    sections
        .iter()
        .map(|s| {
            let zi = s.unit_step_state();
            let out = [zi[0] * gain, zi[1] * gain];
            gain *= s.dc_gain();
            out
        })
        .collect()
}

/// Padding length scipy's `sosfiltfilt` uses by default: `3 * (2 * n_sections + 1 - k)`, where k
/// is the smaller of the number of sections with `b2 == 0` and with `a2 == 0`.
pub fn default_padlen(sections: &[Sos]) -> usize {
    let nb = sections.iter().filter(|s| s.b[2] == 0.0).count();
    let na = sections.iter().filter(|s| s.a[1] == 0.0).count();
    3 * (2 * sections.len() + 1 - nb.min(na))
}

/// Zero-phase filtering: forward then backward through the cascade (squared magnitude, zero
/// phase), with odd extension of [`default_padlen`] samples at both ends and steady-state initial
/// conditions scaled to the first sample of each pass; the same algorithm as scipy's
/// `sosfiltfilt(sos, x)` with default `padtype='odd'`.
pub fn sosfiltfilt(sections: &[Sos], x: &[f64]) -> Result<Vec<f64>, FilterError> {
    let pad = default_padlen(sections);
    if x.len() <= pad {
        return Err(FilterError::SignalTooShort {
            len: x.len(),
            needed: pad,
        });
    }
    let n = x.len();
    let mut ext = Vec::with_capacity(n + 2 * pad);
    let (first, last) = (x[0], x[n - 1]);
    ext.extend((1..=pad).rev().map(|i| 2.0 * first - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|i| 2.0 * last - x[n - 1 - i]));
    let zi = cascade_unit_step_state(sections);
    let scaled = |v: f64| zi.iter().map(|z| [z[0] * v, z[1] * v]).collect::<Vec<_>>();
    let mut st = scaled(ext[0]);
    filter_in_place(sections, &mut st, &mut ext);
    ext.reverse();
    let mut st = scaled(ext[0]);
    filter_in_place(sections, &mut st, &mut ext);
    ext.reverse();
    Ok(ext[pad..pad + n].to_vec())
}

/// Real-time cascade of biquads: a [`Block`] with state pre-allocated at construction.
///
/// Difference equation per section (transposed direct form II):
/// `y = b0 x + s1; s1 = b1 x - a1 y + s2; s2 = b2 x - a2 y`.
#[derive(Debug, Clone)]
pub struct BiquadCascade {
    sections: Vec<Sos>,
    states: Vec<[f64; 2]>,
}

impl BiquadCascade {
    /// A cascade from sections, state zero.
    pub fn new(sections: Vec<Sos>) -> Self {
        let states = vec![[0.0; 2]; sections.len()];
        Self { sections, states }
    }

    /// The sections.
    pub fn sections(&self) -> &[Sos] {
        &self.sections
    }
}

impl From<&Butterworth> for BiquadCascade {
    fn from(b: &Butterworth) -> Self {
        Self::new(b.sections.clone())
    }
}

impl Block for BiquadCascade {
    type Input = f64;
    type Output = f64;

    fn step(&mut self, u: f64) -> f64 {
        let mut v = u;
        for (s, st) in self.sections.iter().zip(self.states.iter_mut()) {
            v = s.step(st, v);
        }
        v
    }

    fn reset(&mut self) {
        for st in &mut self.states {
            *st = [0.0; 2];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FS: f64 = 1000.0;

    /// Closed-form Butterworth magnitude after the pre-warped bilinear transform.
    fn closed_form(band: BandType, order: usize, f: f64) -> f64 {
        let warp = |f: f64| 2.0 * FS * (PI * f / FS).tan();
        let wa = warp(f);
        let n2 = 2 * order as i32;
        let r: f64 = match band {
            BandType::LowPass { cutoff_hz } => wa / warp(cutoff_hz),
            BandType::HighPass { cutoff_hz } => warp(cutoff_hz) / wa,
            BandType::BandPass { low_hz, high_hz } => {
                let (w1, w2) = (warp(low_hz), warp(high_hz));
                (wa * wa - w1 * w2) / ((w2 - w1) * wa)
            }
        };
        1.0 / (1.0 + r.powi(n2)).sqrt()
    }

    #[test]
    fn magnitude_matches_closed_form_butterworth() {
        // Independent source: the closed form |H| = 1/sqrt(1 + (w_a/W)^2n), pre-warped frequencies
        // (1e-6 relative: a 0.1 Hz high-pass at 1 kHz has poles within 1e-3 of z = 1).
        let bands = [
            BandType::LowPass { cutoff_hz: 30.0 },
            BandType::HighPass { cutoff_hz: 0.1 },
            BandType::HighPass { cutoff_hz: 50.0 },
            BandType::BandPass {
                low_hz: 10.0,
                high_hz: 80.0,
            },
        ];
        for band in bands {
            for order in 1..=6 {
                let f = Butterworth::design(order, band, FS).unwrap();
                for k in 1..200 {
                    let hz = 0.02 * 1.04_f64.powi(k);
                    if hz >= FS / 2.0 {
                        break;
                    }
                    let got = f.magnitude(hz);
                    let want = closed_form(band, order, hz);
                    assert!(
                        (got - want).abs() < 1e-6 * want.max(1e-6) + 1e-12,
                        "{band:?} n={order} f={hz}: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn design_rejects_bad_fields_by_name() {
        let e = Butterworth::design(0, BandType::LowPass { cutoff_hz: 1.0 }, FS).unwrap_err();
        assert!(e.to_string().contains("order"));
        let e = Butterworth::design(2, BandType::LowPass { cutoff_hz: 600.0 }, FS).unwrap_err();
        assert!(e.to_string().contains("cutoff_hz"));
        let e = Butterworth::design(2, BandType::LowPass { cutoff_hz: 10.0 }, -1.0).unwrap_err();
        assert!(e.to_string().contains("fs"));
        let bp = BandType::BandPass {
            low_hz: 50.0,
            high_hz: 10.0,
        };
        assert!(
            Butterworth::design(2, bp, FS)
                .unwrap_err()
                .to_string()
                .contains("low_hz")
        );
    }

    #[test]
    fn block_cascade_equals_offline_sosfilt() {
        let f = Butterworth::design(4, BandType::LowPass { cutoff_hz: 40.0 }, FS).unwrap();
        let x: Vec<f64> = (0..500).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
        let offline = sosfilt(&f.sections, &x);
        let mut block = BiquadCascade::from(&f);
        for (xi, yi) in x.iter().zip(&offline) {
            assert!((block.step(*xi) - yi).abs() < 1e-12);
        }
        block.reset();
        assert!((block.step(x[0]) - offline[0]).abs() < 1e-15);
    }

    #[test]
    fn filtfilt_keeps_a_passband_sine_in_phase() {
        // Zero phase: a 2 Hz sine through a 30 Hz low-pass comes out with |H|^2 gain and no lag.
        let f = Butterworth::design(4, BandType::LowPass { cutoff_hz: 30.0 }, FS).unwrap();
        let x: Vec<f64> = (0..4000)
            .map(|i| (2.0 * PI * 2.0 * i as f64 / FS).sin())
            .collect();
        let y = sosfiltfilt(&f.sections, &x).unwrap();
        let g = f.magnitude(2.0).powi(2);
        for i in 500..3500 {
            assert!((y[i] - g * x[i]).abs() < 1e-6, "i={i}");
        }
    }

    #[test]
    fn filtfilt_rejects_short_signals() {
        let f = Butterworth::design(4, BandType::LowPass { cutoff_hz: 30.0 }, FS).unwrap();
        assert!(matches!(
            sosfiltfilt(&f.sections, &[1.0; 10]),
            Err(FilterError::SignalTooShort { .. })
        ));
    }

    /// Parsed case of `tests/data/analysis_filter_golden.txt`.
    struct GoldenCase {
        name: String,
        sections: Vec<Sos>,
        y: Vec<f64>,
    }

    fn golden_cases() -> Vec<GoldenCase> {
        let text = include_str!("../../tests/data/analysis_filter_golden.txt");
        let mut cases: Vec<GoldenCase> = Vec::new();
        for line in text.lines().filter(|l| !l.starts_with('#')) {
            let mut it = line.split_whitespace();
            let tag = it.next().unwrap_or("");
            let nums: Vec<f64> = it.clone().filter_map(|v| v.parse().ok()).collect();
            match tag {
                "case" => cases.push(GoldenCase {
                    name: it.next().unwrap().to_string(),
                    sections: Vec::new(),
                    y: Vec::new(),
                }),
                "sos" => cases.last_mut().unwrap().sections.push(Sos {
                    b: [nums[0], nums[1], nums[2]],
                    a: [nums[4] / nums[3], nums[5] / nums[3]],
                }),
                "y" => cases.last_mut().unwrap().y = nums,
                _ => {}
            }
        }
        cases
    }

    #[test]
    fn design_and_filtfilt_match_scipy_golden_data() {
        // Independent source: scipy.signal.butter(output='sos') and sosfiltfilt, generated by
        // tools/golden/analysis_filter.py. scipy groups poles and gains into sections differently,
        // so the overall response is compared, and sosfiltfilt's output sample by sample.
        let n = 600;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / FS;
                (2.0 * PI * 3.0 * t).sin() + 0.5 * (2.0 * PI * 120.0 * t).sin() + 0.2 * t
            })
            .collect();
        let designs = [
            ("lowpass4_30", 4, BandType::LowPass { cutoff_hz: 30.0 }),
            ("highpass3_20", 3, BandType::HighPass { cutoff_hz: 20.0 }),
            (
                "bandpass2_5_80",
                2,
                BandType::BandPass {
                    low_hz: 5.0,
                    high_hz: 80.0,
                },
            ),
            ("lowpass5_100", 5, BandType::LowPass { cutoff_hz: 100.0 }),
        ];
        let cases = golden_cases();
        assert_eq!(cases.len(), designs.len());
        for (case, (name, order, band)) in cases.iter().zip(designs) {
            assert_eq!(case.name, name);
            let ours = Butterworth::design(order, band, FS).unwrap();
            let theirs = Butterworth {
                sections: case.sections.clone(),
                ..ours.clone()
            };
            for k in 1..100 {
                let f = 4.99 * k as f64;
                let (a, b) = (ours.magnitude(f), theirs.magnitude(f));
                assert!((a - b).abs() < 1e-9 * b.max(1e-3), "{name} {f} Hz: {a} vs {b}");
            }
            let y = sosfiltfilt(&ours.sections, &x).unwrap();
            assert_eq!(y.len(), case.y.len());
            for (i, (a, b)) in y.iter().zip(&case.y).enumerate() {
                assert!((a - b).abs() < 1e-9, "{name} sample {i}: {a} vs {b}");
            }
        }
    }
}
