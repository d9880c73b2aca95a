//! Inner-force suppression (IFS, paper Fig. 8, after Plummer [18] and Wei [20]).
//!
//! Eight actuators drive six DOFs, so two actuator-force patterns move nothing and only load
//! the table: the inner forces. With the actuator forces `F_i = p_a,i A_a,i - p_b,i A_b,i`
//! (section 2.2 areas, [`CylinderAreas`]) the inner force is `f_in = H_if F` (eq 42,
//! `H_if = I - H_f H_h`, a rank-2 projector) and the correction is
//!
//! ```text
//!   u_ifs = -H_if ( K_if ∘ f_in + K_i ∘ ∫ f_in dt )          (actuator space)
//! ```
//!
//! The brief's law is the proportional term; the integral term (zero disables it) is our
//! addition: a proportional loop leaves a steady inner force `du / K_if` for a valve null offset
//! `du`, which with any gain a 1 kHz loop can carry is kN, while the paper reports 200-2000 N.
//! The outer `H_if` makes `H_h u_ifs = 0` exactly (since `H_h H_if = H_h - H_h H_f H_h = 0`),
//! even with different gains per actuator: IFS cannot move the table.
//!
//! ## Default gains
//! For blocked actuators (an inner mode cannot move) the force rate is
//! `dF/dt = K_h Kq u` with hydraulic stiffness `K_h = 4 beta A^2 / V_t` and `Kq = Q_r / A`.
//! With beta = 700 MPa and V_t from the strokes this is `G = K_h Kq ≈ 5e7 N/s` per unit command,
//! so a proportional bandwidth f_if needs `K_if = 2 pi f_if / G`: the default
//! [`DEFAULT_IFS_PROPORTIONAL_GAIN`] = 6e-7 /N is f_if ≈ 5 Hz, and the integral gain puts the PI
//! corner at 1 Hz. The integral is limited to [`DEFAULT_IFS_INTEGRAL_LIMIT`] of command (a few
//! per cent covers valve null offsets) by scaling the whole vector, which keeps it in the range
//! of H_if.

use crate::control::actuator_force::CylinderAreas;
use crate::control::param_error::{
    ControlParamError, check_non_negative, check_non_negative_all, check_positive,
};
use crate::kinematics::DofMatrices;
use crate::types::ActVec;

/// Default proportional IFS gain, command per N of inner force.
pub const DEFAULT_IFS_PROPORTIONAL_GAIN: f64 = 6e-7;
/// Default integral IFS gain, command per N s (PI corner 1 Hz).
pub const DEFAULT_IFS_INTEGRAL_GAIN: f64 = DEFAULT_IFS_PROPORTIONAL_GAIN * std::f64::consts::TAU;
/// Default limit of the integral term, command (largest element).
pub const DEFAULT_IFS_INTEGRAL_LIMIT: f64 = 0.05;

/// Parameters of [`InnerForceSuppression`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IfsParams {
    /// Sample period, s.
    #[serde(rename = "ts")]
    pub period_s: f64,
    /// Piston areas used to turn chamber pressures into forces.
    pub areas: CylinderAreas,
    /// Proportional gain per actuator K_if, command per N.
    pub proportional_gain: ActVec,
    /// Integral gain per actuator K_i, command per N s (zero: the brief's pure P law).
    pub integral_gain: ActVec,
    /// Largest element of the integral term, command.
    pub integral_limit: f64,
}

impl IfsParams {
    /// Documented defaults (module doc) for the paper's cylinders at period `ts`.
    pub fn paper_defaults(ts: f64) -> Self {
        Self {
            period_s: ts,
            areas: CylinderAreas::default(),
            proportional_gain: ActVec::repeat(DEFAULT_IFS_PROPORTIONAL_GAIN),
            integral_gain: ActVec::repeat(DEFAULT_IFS_INTEGRAL_GAIN),
            integral_limit: DEFAULT_IFS_INTEGRAL_LIMIT,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        check_positive("ts", self.period_s)?;
        self.areas.validate()?;
        check_non_negative_all("proportional_gain", self.proportional_gain.as_slice())?;
        check_non_negative_all("integral_gain", self.integral_gain.as_slice())?;
        check_non_negative("integral_limit", self.integral_limit)
    }
}

/// What IFS saw and did on the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IfsStatus {
    /// Actuator output forces F, N.
    pub forces: ActVec,
    /// Inner forces f_in = H_if F, N.
    pub inner_forces: ActVec,
    /// -H_if (K_if ∘ f_in).
    pub proportional: ActVec,
    /// -H_if (K_i ∘ ∫ f_in).
    pub integral: ActVec,
    /// True when the integral term hit its limit.
    pub integral_limited: bool,
    /// The correction u_ifs (sum of the two terms).
    pub command: ActVec,
}

/// Inner-force suppression for one table (see the module doc).
#[derive(Debug, Clone)]
pub struct InnerForceSuppression {
    params: IfsParams,
    /// K_i ∘ ∫ f_in, projected with H_if (command units).
    integral: ActVec,
    status: IfsStatus,
}

impl InnerForceSuppression {
    /// Build from validated parameters.
    pub fn try_new(params: IfsParams) -> Result<Self, ControlParamError> {
        params.validate()?;
        Ok(Self {
            params,
            integral: ActVec::zeros(),
            status: IfsStatus::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &IfsParams {
        &self.params
    }

    /// One step from chamber pressures; returns the actuator-space correction u_ifs.
    pub fn step(&mut self, matrices: &DofMatrices, pressure_a: &ActVec, pressure_b: &ActVec) -> ActVec {
        let p = &self.params;
        let forces = p.areas.forces(pressure_a, pressure_b);
        let inner = matrices.inner(&forces);
        let proportional = -matrices.inner(&p.proportional_gain.component_mul(&inner));
        self.integral = matrices.inner(&(self.integral + p.integral_gain.component_mul(&inner) * p.period_s));
        let largest = self.integral.amax();
        let integral_limited = largest > p.integral_limit;
        if integral_limited {
            // Uniform scaling keeps the integral in the range of H_if.
            self.integral *= p.integral_limit / largest;
        }
        let integral = -self.integral;
        let command = proportional + integral;
        self.status = IfsStatus {
            forces,
            inner_forces: inner,
            proportional,
            integral,
            integral_limited,
            command,
        };
        command
    }

    /// What the last step saw and did.
    pub fn status(&self) -> &IfsStatus {
        &self.status
    }

    /// Integral back to zero.
    pub fn reset(&mut self) {
        self.integral = ActVec::zeros();
        self.status = IfsStatus::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const TS: f64 = 1e-3;

    fn pressures_for_forces(areas: &CylinderAreas, forces: &ActVec) -> (ActVec, ActVec) {
        // p_b = 10 MPa, p_a chosen so that p_a A_a - p_b A_b = F.
        let pb = ActVec::repeat(10e6);
        let pa = (forces + pb.component_mul(&areas.b)).component_div(&areas.a);
        (pa, pb)
    }

    #[test]
    fn ifs_correction_produces_no_dof_motion() {
        // H_h u_ifs = 0 for arbitrary forces, uneven gains, over many steps (integral included).
        let m = DofMatrices::default();
        let mut p = IfsParams::paper_defaults(TS);
        p.proportional_gain = ActVec::from_row_slice(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]) * 1e-7;
        let mut ifs = InnerForceSuppression::try_new(p).unwrap();
        for k in 0..200 {
            let f = ActVec::from_fn(|i, _| 1e4 * ((k * (i + 1)) as f64 * 0.37).sin());
            let (pa, pb) = pressures_for_forces(&p.areas, &f);
            let u = ifs.step(&m, &pa, &pb);
            assert!((m.h_h * u).amax() < 1e-18, "step {k}: {}", m.h_h * u);
        }
        assert!(
            ifs.status().command.amax() > 1e-4,
            "the test must exercise a non-zero command"
        );
    }

    #[test]
    fn a_horizontal_squeeze_is_fed_back_with_the_proportional_gain() {
        // Hand-computed: F = 1e4 N on X1, Y1, X2, Y2 is exactly the horizontal inner mode,
        // so f_in = F and u = -K F = -6e-3 on each horizontal valve (first step, integral tiny).
        let m = DofMatrices::default();
        let mut p = IfsParams::paper_defaults(TS);
        p.integral_gain = ActVec::zeros();
        let mut ifs = InnerForceSuppression::try_new(p).unwrap();
        let f = ActVec::from_row_slice(&[1e4, 1e4, 1e4, 1e4, 0.0, 0.0, 0.0, 0.0]);
        let (pa, pb) = pressures_for_forces(&p.areas, &f);
        let u = ifs.step(&m, &pa, &pb);
        assert_relative_eq!(ifs.status().inner_forces, f, epsilon = 1e-6);
        for i in 0..4 {
            assert_relative_eq!(u[i], -6e-3, epsilon = 1e-12);
        }
        for i in 4..8 {
            assert!(u[i].abs() < 1e-15);
        }
    }

    #[test]
    fn forces_that_move_the_table_have_no_inner_part() {
        // The weight on four equal vertical legs (pure z force) is not an inner force.
        let m = DofMatrices::default();
        let p = IfsParams::paper_defaults(TS);
        let mut ifs = InnerForceSuppression::try_new(p).unwrap();
        let f = ActVec::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 2e4, 2e4, 2e4, 2e4]);
        let (pa, pb) = pressures_for_forces(&p.areas, &f);
        let u = ifs.step(&m, &pa, &pb);
        assert!(u.amax() < 1e-12);
    }

    #[test]
    fn integral_grows_at_k_i_times_force_and_stops_at_its_limit() {
        let m = DofMatrices::default();
        let mut p = IfsParams::paper_defaults(TS);
        p.proportional_gain = ActVec::zeros();
        let mut ifs = InnerForceSuppression::try_new(p).unwrap();
        // Vertical twist of 1000 N per leg: after n steps the integral is -K_i 1000 n ts.
        let f = ActVec::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 1e3, -1e3, 1e3, -1e3]);
        let (pa, pb) = pressures_for_forces(&p.areas, &f);
        for _ in 0..10 {
            ifs.step(&m, &pa, &pb);
        }
        assert_relative_eq!(
            ifs.status().integral[4],
            -DEFAULT_IFS_INTEGRAL_GAIN * 1e3 * 10.0 * TS,
            epsilon = 1e-12
        );
        for _ in 0..100_000 {
            ifs.step(&m, &pa, &pb);
        }
        assert!(ifs.status().integral_limited);
        assert_relative_eq!(
            ifs.status().integral.amax(),
            DEFAULT_IFS_INTEGRAL_LIMIT,
            epsilon = 1e-12
        );
    }

    /// Blocked inner modes under valve null offsets: `F_{k+1} = F_k + T G H_if (u_k + offset)`
    /// with the module doc's force-rate gain G = 5e7 N/s. Returns the final inner force.
    fn settle_with_offsets(params: IfsParams, offset: &ActVec, steps: usize) -> ActVec {
        let m = DofMatrices::default();
        let g = 5e7;
        let mut ifs = InnerForceSuppression::try_new(params).unwrap();
        let mut f = ActVec::zeros();
        for _ in 0..steps {
            let (pa, pb) = pressures_for_forces(&params.areas, &f);
            let u = ifs.step(&m, &pa, &pb);
            f += m.inner(&(u + offset)) * (g * TS);
        }
        m.inner(&f)
    }

    #[test]
    fn proportional_ifs_leaves_offset_over_gain_and_pi_removes_it() {
        // Offsets of +-1 % on the horizontal valves (inner part 0.5 % along the squeeze mode).
        let offset = ActVec::from_row_slice(&[0.01, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let inner_offset = DofMatrices::default().inner(&offset);
        let mut p = IfsParams::paper_defaults(TS);
        p.integral_gain = ActVec::zeros();
        // Closed form of the P loop's steady state: K f = H_if offset -> f = inner_offset / K.
        let f = settle_with_offsets(p, &offset, 2000);
        assert_relative_eq!(f, inner_offset / DEFAULT_IFS_PROPORTIONAL_GAIN, epsilon = 1e-3);
        assert!(f.amax() > 4000.0, "P-only leaves kN: {f}");
        // With the integral term the inner force goes to zero (5 s of PI at a 1 Hz corner).
        let f = settle_with_offsets(IfsParams::paper_defaults(TS), &offset, 5000);
        assert!(f.amax() < 50.0, "PI leaves {f}");
    }
}
