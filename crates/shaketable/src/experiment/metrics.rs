//! Run metrics: tracking and synchronization errors per DOF, actuator output and inner forces.
//!
//! These are the numbers of the paper's Tables 2, 3, 5 and 6 (maximum and RMS).

use serde::Serialize;

use crate::types::{ActVec, DofVec, HORIZONTAL_ACTS, N_DOF, VERTICAL_ACTS};

/// One value per DOF, serialized as `{"x": .., "y": .., "z": .., "rx": .., "ry": .., "rz": ..}`
/// (metres for translations, radians for rotations).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct DofValues {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub rx: f64,
    pub ry: f64,
    pub rz: f64,
}

impl From<DofVec> for DofValues {
    fn from(v: DofVec) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
            rx: v[3],
            ry: v[4],
            rz: v[5],
        }
    }
}

impl From<DofValues> for DofVec {
    fn from(v: DofValues) -> Self {
        DofVec::from_row_slice(&[v.x, v.y, v.z, v.rx, v.ry, v.rz])
    }
}

impl DofValues {
    /// Value of DOF `i` (0 = x .. 5 = rz).
    pub fn get(&self, i: usize) -> f64 {
        DofVec::from(*self)[i]
    }
}

/// Maximum absolute value and RMS of a DOF-vector signal.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DofErrorStats {
    pub rms: DofValues,
    pub max: DofValues,
}

impl DofErrorStats {
    /// Statistics of `signal` over the samples with index >= `skip` (to leave out a start-up).
    pub fn of(signal: &[DofVec], skip: usize) -> Self {
        let mut acc = DofErrorAccumulator::default();
        for v in &signal[skip.min(signal.len())..] {
            acc.push(v);
        }
        acc.stats()
    }

    /// Per DOF, the larger RMS and the larger maximum of `self` and `other`.
    pub fn worst(&self, other: &DofErrorStats) -> DofErrorStats {
        let pick = |x: DofValues, y: DofValues| DofVec::from(x).zip_map(&DofVec::from(y), f64::max);
        DofErrorStats {
            rms: pick(self.rms, other.rms).into(),
            max: pick(self.max, other.max).into(),
        }
    }
}

/// RMS and maximum of a DOF-vector signal accumulated sample by sample, so a run needs no
/// recording to be scored. [`DofErrorStats::of`] is this accumulator over a slice.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DofErrorAccumulator {
    sum_sq: DofVec,
    max: DofVec,
    samples: usize,
}

impl DofErrorAccumulator {
    /// Fold one sample in.
    #[inline]
    pub fn push(&mut self, v: &DofVec) {
        for i in 0..N_DOF {
            self.sum_sq[i] += v[i] * v[i];
            self.max[i] = self.max[i].max(v[i].abs());
        }
        self.samples += 1;
    }

    /// Samples folded in.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// RMS and maximum of the samples so far (zeros before the first).
    pub fn stats(&self) -> DofErrorStats {
        let n = self.samples.max(1) as f64;
        let rms = self.sum_sq.map(|s| (s / n).sqrt());
        DofErrorStats {
            rms: rms.into(),
            max: self.max.into(),
        }
    }
}

/// Tracking error statistics of one table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableTracking {
    /// Table number, from 1.
    pub table: usize,
    pub rms: DofValues,
    pub max: DofValues,
}

/// Maximum actuator output and inner forces over a run, N (paper Tables 2-3).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ForceMaxima {
    pub horizontal_output_max_n: f64,
    pub horizontal_inner_max_n: f64,
    pub vertical_output_max_n: f64,
    pub vertical_inner_max_n: f64,
}

impl ForceMaxima {
    /// Fold one sample of actuator output forces and inner forces (`H_if F`) into the maxima.
    pub fn update(&mut self, output: &ActVec, inner: &ActVec) {
        for &i in &HORIZONTAL_ACTS {
            self.horizontal_output_max_n = self.horizontal_output_max_n.max(output[i].abs());
            self.horizontal_inner_max_n = self.horizontal_inner_max_n.max(inner[i].abs());
        }
        for &i in &VERTICAL_ACTS {
            self.vertical_output_max_n = self.vertical_output_max_n.max(output[i].abs());
            self.vertical_inner_max_n = self.vertical_inner_max_n.max(inner[i].abs());
        }
    }

    /// Element-wise maximum of two sets of maxima.
    pub fn merge(&self, other: &ForceMaxima) -> ForceMaxima {
        ForceMaxima {
            horizontal_output_max_n: self.horizontal_output_max_n.max(other.horizontal_output_max_n),
            horizontal_inner_max_n: self.horizontal_inner_max_n.max(other.horizontal_inner_max_n),
            vertical_output_max_n: self.vertical_output_max_n.max(other.vertical_output_max_n),
            vertical_inner_max_n: self.vertical_inner_max_n.max(other.vertical_inner_max_n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_accumulator_folds_samples_as_the_batch_statistics() {
        // Independent reference: the RMS and max written out per DOF with iterators.
        let signal: Vec<DofVec> = (0..257)
            .map(|k| DofVec::from_fn(|i, _| ((k * (i + 3)) as f64 * 0.37).sin() * 1e-3))
            .collect();
        let stats = DofErrorStats::of(&signal, 7);
        for i in 0..N_DOF {
            let tail: Vec<f64> = signal[7..].iter().map(|v| v[i]).collect();
            let rms = (tail.iter().map(|x| x * x).sum::<f64>() / tail.len() as f64).sqrt();
            let max = tail.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!((stats.rms.get(i) - rms).abs() <= 1e-15 * rms, "dof {i}");
            assert_eq!(stats.max.get(i), max, "dof {i}");
        }
    }

    #[test]
    fn rms_and_max_of_a_square_wave_are_its_amplitude() {
        // A +-a square wave has RMS a and max a (closed form).
        let a = 2e-3;
        let signal: Vec<DofVec> = (0..1000)
            .map(|k| DofVec::repeat(if k % 2 == 0 { a } else { -a }))
            .collect();
        let stats = DofErrorStats::of(&signal, 0);
        assert!((stats.rms.z - a).abs() < 1e-15);
        assert!((stats.max.rz - a).abs() < 1e-15);
    }

    #[test]
    fn rms_of_a_sine_is_amplitude_over_root_two() {
        let n = 10_000;
        let signal: Vec<DofVec> = (0..n)
            .map(|k| {
                let mut v = DofVec::zeros();
                v[2] = (2.0 * std::f64::consts::PI * 10.0 * k as f64 / n as f64).sin();
                v
            })
            .collect();
        let stats = DofErrorStats::of(&signal, 0);
        assert!((stats.rms.z - 1.0 / 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(stats.rms.x, 0.0);
    }

    #[test]
    fn skipping_leaves_out_the_start() {
        let mut signal = vec![DofVec::zeros(); 10];
        signal[0][0] = 5.0;
        assert_eq!(DofErrorStats::of(&signal, 1).max.x, 0.0);
        assert_eq!(DofErrorStats::of(&signal, 0).max.x, 5.0);
    }

    #[test]
    fn force_maxima_split_horizontal_and_vertical() {
        let mut f = ForceMaxima::default();
        let out = ActVec::from_row_slice(&[1.0, -7.0, 2.0, 0.0, 3.0, -9.0, 0.0, 1.0]);
        let inner = ActVec::from_row_slice(&[0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 0.0]);
        f.update(&out, &inner);
        assert_eq!(f.horizontal_output_max_n, 7.0);
        assert_eq!(f.vertical_output_max_n, 9.0);
        assert_eq!(f.horizontal_inner_max_n, 0.5);
        assert_eq!(f.vertical_inner_max_n, 4.0);
    }
}
