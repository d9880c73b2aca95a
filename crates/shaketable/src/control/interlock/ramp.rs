//! The synchronized ramp-down after a trip.

use crate::types::DofVec;

use super::*;

/// Gradual, synchronized shutdown: every table's reference goes from where it was at the trip to
/// rest along the same cosine shape over `duration_s`,
///
/// ```text
///   r_j(t) = q_j(t0) * s(t),   s(t) = (1 + cos(pi (t - t0) / T_r)) / 2  for t0 <= t < t0 + T_r,
///   s = 0 afterwards.
/// ```
///
/// Because the shape `s(t)` is common to all tables, the reference sync error
/// `r_j - r_0 = (q_j(t0) - q_0(t0)) s(t)` only shrinks during the ramp (the ramp never adds a
/// sync error of its own), and the sync controller is left on. The peak ramp velocity is
/// `|q_j(t0)| pi / (2 T_r)` and the peak acceleration `|q_j(t0)| pi^2 / (2 T_r^2)`: choose T_r so
/// these stay within the limits (e.g. 0.125 m over 2 s gives 0.098 m/s and 0.15 m/s^2).
#[derive(Debug, Clone)]
pub struct RampDown {
    duration_s: f64,
    start: Vec<DofVec>,
    start_time_s: Option<f64>,
}

impl RampDown {
    /// A ramp of `duration_s` (> 0) for `num_tables` tables; allocates here only.
    pub fn new(duration_s: f64, num_tables: usize) -> Result<Self, InterlockError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(InterlockError::InvalidParam {
                field: "ramp_duration_s",
                reason: "must be finite and > 0",
            });
        }
        if num_tables == 0 {
            return Err(InterlockError::InvalidParam {
                field: "num_tables",
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            duration_s,
            start: vec![DofVec::zeros(); num_tables],
            start_time_s: None,
        })
    }

    /// Start the ramp at `time_s` from `from` (one DOF reference per table, normally the reference
    /// in force at the trip). A second call while active is ignored (the first trip wins).
    pub fn start(&mut self, time_s: f64, from: &[DofVec]) -> Result<(), InterlockError> {
        if from.len() != self.start.len() {
            return Err(InterlockError::TableCount {
                field: "from",
                got: from.len(),
                expected: self.start.len(),
            });
        }
        if self.start_time_s.is_none() {
            self.start.copy_from_slice(from);
            self.start_time_s = Some(time_s);
        }
        Ok(())
    }

    /// True once started.
    pub fn is_active(&self) -> bool {
        self.start_time_s.is_some()
    }

    /// True when started and the ramp has reached rest at `time_s`.
    pub fn is_done(&self, time_s: f64) -> bool {
        self.start_time_s.is_some_and(|t0| time_s - t0 >= self.duration_s)
    }

    /// Ramp duration T_r, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The common shape s(t) in [0, 1] (1 before the start).
    pub fn shape(&self, time_s: f64) -> f64 {
        match self.start_time_s {
            None => 1.0,
            Some(t0) => {
                let tau = ((time_s - t0) / self.duration_s).clamp(0.0, 1.0);
                0.5 * (1.0 + (std::f64::consts::PI * tau).cos())
            }
        }
    }

    /// Write the ramp reference of every table at `time_s` into `out` (one per table).
    /// Before [`RampDown::start`] it leaves `out` unchanged. Allocation-free.
    pub fn reference(&self, time_s: f64, out: &mut [DofVec]) -> Result<(), InterlockError> {
        if out.len() != self.start.len() {
            return Err(InterlockError::TableCount {
                field: "out",
                got: out.len(),
                expected: self.start.len(),
            });
        }
        if self.start_time_s.is_none() {
            return Ok(());
        }
        let s = self.shape(time_s);
        for (o, q0) in out.iter_mut().zip(&self.start) {
            *o = q0 * s;
        }
        Ok(())
    }
}
