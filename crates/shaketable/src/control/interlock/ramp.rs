//! The common ramp-down trajectory after a trip: one trajectory for every table.

use crate::control::dof_state::DofState;
use crate::types::{DofVec, N_DOF};

use super::*;

/// The shutdown trajectory `p(t)` that every table follows after a trip: it starts from one
/// measured DOF state `(p0, v0)` (the mean of the tables', or the state of a table that has lost
/// authority, see [`super::SafetySupervisor`]), brakes to a stop, and returns to rest at 0.
///
/// ## Why one trajectory from the measured state
///
/// The sync error the specimen sees is `d = q_2 - q_1` of the *measured* poses. With both base
/// loops driven by the same reference `r(t)`, each loop's tracking error `e_j = r - q_j` obeys
/// the same loop dynamics, and `d = e_1 - e_2`: the reference itself adds nothing to `d`. A ramp
/// built per table from each table's own reference in force (`r_j(t) = q_ref,j(t0) s(t)`) keeps
/// the reference difference `q_ref,2(t0) - q_ref,1(t0)` alive for the whole ramp: with a preview
/// inverse in the loop the reference in force is the inverse's output, which differs between
/// two tables of different dynamics by several mm at high velocity, and the tables are then
/// driven apart by exactly that difference. Starting from the tables' measured mean
/// `p0 = (q_1 + q_2)/2` makes the reference difference zero from the first ramp tick, and the
/// initial tracking errors are `+-d(t0)/2`, which the loops and the sync law remove.
///
/// A ramp that starts at rest from a table moving at `v0` asks for a velocity step: both tables
/// stop under their own (different) loop dynamics, and the difference of their stopping
/// transients is a sync error of the order `|v0| (tau_2 - tau_1)`. The trajectory therefore
/// starts with the tables' velocity and brakes smoothly.
///
/// ## The trajectory (per DOF, `tau = t - t0`)
///
/// ```text
///   braking, 0 <= tau < T_b:
///     v(tau) = v0 (1 + cos(pi tau / T_b)) / 2
///     a(tau) = -v0 pi / (2 T_b) sin(pi tau / T_b)             |a| <= pi |v0| / (2 T_b)
///     p(tau) = p0 + v0 / 2 (tau + T_b / pi sin(pi tau / T_b))   p(T_b) = p_b = p0 + v0 T_b / 2
///   return, T_b <= tau < T_r   (sigma = (tau - T_b) / (T_r - T_b)):
///     p = p_b (1 + cos(pi sigma)) / 2,  v = -p_b pi / (2 (T_r - T_b)) sin(pi sigma)
///   rest, tau >= T_r:  p = v = a = 0
/// ```
///
/// Velocity is continuous everywhere (it equals the measured `v0` at the start and is 0 where
/// the phases join and at rest), so the ramp hands over without a velocity step. The braking
/// time is the shortest that keeps the deceleration within `a_b` on every DOF,
/// `T_b = max_j pi |v0_j| / (2 a_b,j)`, shortened where the stop `p_b` would pass the DOF
/// position limit (moving outwards: `T_b <= 2 (L_j - |p0_j|) / |v0_j|`), and at most `T_r / 2`.
/// With `v0 = 0` the trajectory is the plain cosine `p0 (1 + cos(pi tau / T_r)) / 2`. The peak
/// velocity of the return is `|p_b| pi / (2 (T_r - T_b))`, its peak acceleration
/// `|p_b| pi^2 / (2 (T_r - T_b)^2)` (e.g. 0.125 m over 2 s: 0.098 m/s and 0.15 m/s^2).
#[derive(Debug, Clone)]
pub struct RampDown {
    duration_s: f64,
    num_tables: usize,
    brake_acceleration: DofVec,
    position_limit: DofVec,
    start: DofState,
    brake_s: f64,
    stop: DofVec,
    start_time_s: Option<f64>,
}

impl RampDown {
    /// A ramp of `duration_s` (> 0) for `num_tables` tables that brakes at the paper's rated
    /// acceleration halved (1 g; Table 1: 2 g) and stops within the paper's DOF position limits
    /// ([`InterlockParams::paper_defaults`]); see [`RampDown::with_braking`].
    pub fn new(duration_s: f64, num_tables: usize) -> Result<Self, InterlockError> {
        let p = InterlockParams::paper_defaults(1e-3);
        Self::with_braking(duration_s, num_tables, p.dof_acceleration * 0.5, p.dof_position)
    }

    /// A ramp of `duration_s` (> 0) for `num_tables` tables braking at `brake_acceleration`
    /// (> 0 per DOF, m/s^2 and rad/s^2; infinite: stop at once) and stopping within
    /// `position_limit` (> 0 per DOF, m and rad). Allocation-free afterwards.
    pub fn with_braking(
        duration_s: f64,
        num_tables: usize,
        brake_acceleration: DofVec,
        position_limit: DofVec,
    ) -> Result<Self, InterlockError> {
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
        if brake_acceleration.iter().any(|a| a.is_nan() || *a <= 0.0) {
            return Err(InterlockError::InvalidParam {
                field: "brake_acceleration",
                reason: "every element must be > 0 (inf: stop at once)",
            });
        }
        if position_limit.iter().any(|l| l.is_nan() || *l <= 0.0) {
            return Err(InterlockError::InvalidParam {
                field: "position_limit",
                reason: "every element must be > 0 (use inf to disable)",
            });
        }
        Ok(Self {
            duration_s,
            num_tables,
            brake_acceleration,
            position_limit,
            start: DofState::default(),
            brake_s: 0.0,
            stop: DofVec::zeros(),
            start_time_s: None,
        })
    }

    /// Start the ramp at `time_s` from the measured state `from` (position and velocity; its
    /// acceleration is not used). Non-finite components count as 0. A second call while active
    /// is ignored (the first trip wins).
    pub fn start(&mut self, time_s: f64, from: &DofState) {
        if self.start_time_s.is_some() {
            return;
        }
        let clean = |v: &DofVec| v.map(|x| if x.is_finite() { x } else { 0.0 });
        let (p0, v0) = (clean(&from.pos), clean(&from.vel));
        let mut brake: f64 = 0.0;
        for j in 0..N_DOF {
            let a = self.brake_acceleration[j];
            if a.is_finite() {
                brake = brake.max(std::f64::consts::FRAC_PI_2 * v0[j].abs() / a);
            }
        }
        for j in 0..N_DOF {
            let (p, v, l) = (p0[j], v0[j], self.position_limit[j]);
            // Moving outwards: the stop p + v T_b / 2 must stay inside the limit.
            if v != 0.0 && p * v >= 0.0 && l.is_finite() {
                brake = brake.min((2.0 * (l - p.abs()) / v.abs()).max(0.0));
            }
        }
        self.brake_s = brake.min(0.5 * self.duration_s);
        self.stop = p0 + v0 * (0.5 * self.brake_s);
        self.start = DofState::new(p0, v0, DofVec::zeros());
        self.start_time_s = Some(time_s);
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

    /// Braking time T_b of the started ramp, s (0 before the start).
    pub fn brake_s(&self) -> f64 {
        self.brake_s
    }

    /// Where the braking stops, p_b (zero before the start).
    pub fn stop(&self) -> &DofVec {
        &self.stop
    }

    /// Number of tables the ramp serves.
    pub fn num_tables(&self) -> usize {
        self.num_tables
    }

    /// The cosine shape of the return phase, `(1 + cos(pi sigma)) / 2` in [0, 1] (1 before the
    /// start and during braking, 0 at rest).
    pub fn shape(&self, time_s: f64) -> f64 {
        match self.start_time_s {
            None => 1.0,
            Some(t0) => {
                let tau = time_s - t0 - self.brake_s;
                let sigma = (tau / (self.duration_s - self.brake_s)).clamp(0.0, 1.0);
                0.5 * (1.0 + (std::f64::consts::PI * sigma).cos())
            }
        }
    }

    /// The trajectory (position, velocity, acceleration) at `time_s`; None before the start.
    /// Allocation-free.
    pub fn state(&self, time_s: f64) -> Option<DofState> {
        use std::f64::consts::PI;
        let t0 = self.start_time_s?;
        let tau = (time_s - t0).max(0.0);
        let (p0, v0, tb) = (self.start.pos, self.start.vel, self.brake_s);
        if tau < tb {
            let w = PI / tb;
            let (s, c) = (w * tau).sin_cos();
            return Some(DofState::new(
                p0 + v0 * (0.5 * (tau + s / w)),
                v0 * (0.5 * (1.0 + c)),
                v0 * (-0.5 * w * s),
            ));
        }
        let back = self.duration_s - tb;
        let sigma = (tau - tb) / back;
        if sigma >= 1.0 {
            return Some(DofState::default());
        }
        let w = PI / back;
        let (s, c) = (PI * sigma).sin_cos();
        Some(DofState::new(
            self.stop * (0.5 * (1.0 + c)),
            self.stop * (-0.5 * w * s),
            self.stop * (-0.5 * w * w * c),
        ))
    }

    /// Write the ramp position of every table at `time_s` into `out` (one per table, all the
    /// same). Before [`RampDown::start`] it leaves `out` unchanged. Allocation-free.
    pub fn reference(&self, time_s: f64, out: &mut [DofVec]) -> Result<(), InterlockError> {
        if out.len() != self.num_tables {
            return Err(InterlockError::TableCount {
                field: "out",
                got: out.len(),
                expected: self.num_tables,
            });
        }
        if let Some(s) = self.state(time_s) {
            out.iter_mut().for_each(|o| *o = s.pos);
        }
        Ok(())
    }
}
