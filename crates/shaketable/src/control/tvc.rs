//! Three-variable control (TVC) in DOF space (paper Fig. 8, after Tagawa [19]): displacement,
//! velocity and acceleration feedback with feed-forward of the reference's velocity and
//! acceleration, optional differential-pressure (delta-P) stabilisation, then H_f to actuators.
//!
//! ```text
//!   u_dof = Kp (r - x) + Kv_ff v_r - Kv v + Ka_ff a_r - Ka a           (per DOF, diagonal gains)
//!   u_act = H_f u_dof + u_dp,      u_dp = -P (K_dp ∘ HP[p_L])           (actuator space)
//! ```
//!
//! `x, v, a` come from [`DofEstimator`] (velocity synthesised from LVDT and accelerometer),
//! `r, v_r, a_r` from the reference (or [`ReferenceGenerator`]). `p_L,i = F_i / A_a,i` is the load
//! pressure, high-passed so the static load (gravity) does not bias the command; `P` is the
//! identity (per actuator) or `H_f H_h = I - H_if` (projected onto DOF motion, so delta-P does
//! not act on the inner-force modes that IFS controls).
//!
//! ## Units and default gains
//! The command is the valve opening normalised to [-1, 1]. Kp is in command per metre (per
//! radian for rotations), Kv in command per m/s, Ka in command per m/s^2. A valve of rated flow
//! Q_r on a piston of area A makes the actuator an integrator with velocity gain
//! `Kq = Q_r / A` (m/s per unit command). Because `H_h H_f = I`, a DOF sees the same integrator:
//! `v_dof = Kq u_dof`, so the displacement loop crosses over at `w_c = Kq Kp`, i.e.
//!
//! ```text
//!   Kp = 2 pi f_c / Kq        Kq_h = (400 L/min) / 153.94 cm^2 = 0.433 m/s
//!                             Kq_v = (250 L/min) /  75.40 cm^2 = 0.553 m/s
//! ```
//!
//! (x, y, rz are driven by the horizontal valves, z, rx, ry by the vertical ones). The default
//! f_c = [`DEFAULT_CROSSOVER_HZ`] gives Kp = 217.7 /m (horizontal) and 170.6 /m (vertical); an
//! integrator loop closed at f_c is -3 dB at f_c, and the valve and oil-column lags bring the
//! phase towards the paper's G_d (-3 dB near 20 Hz, -120 deg at 20 Hz). Acceleration feedback
//! adds oil-column damping: for a plant `Kq / (s (s^2/w_h^2 + 2 zeta s/w_h + 1))`,
//! `u = -Ka s^2 x` raises zeta by `Ka Kq w_h / 2`, so the default `Ka = 2 dzeta / (w_h Kq)` with
//! dzeta = 0.15 at an assumed w_h = 2 pi 30 Hz. Delta-P adds damping the same way a flow-pressure
//! coefficient does: `u = -K_dp p_L` adds `K_ce = Q_r K_dp`, i.e.
//! `dzeta = (Q_r K_dp / A) sqrt(beta m / V_t)`; the default K_dp = 1e-8 /Pa (1 % command per
//! MPa) is about dzeta = 0.2 on a vertical actuator, projected with `H_f H_h` and high-passed at
//! 2 Hz. These two values were chosen on the simulated plant (`tests/base_loop_on_plant.rs`):
//! at f_c = 15 Hz, without delta-P, or with dzeta = 0.3, the
//! tables limit-cycle at rest with piston forces at the cylinders' limit; with the defaults they
//! hold within 0.04 mm with 4.4 kN peak piston force and 0.15 kN inner force. Velocity feedback
//! and both feed-forwards default to zero: the paper's experiments run the TVC "in the
//! displacement control" (section 4). Full velocity feed-forward would be `Kv_ff = 1/Kq`.
//!
//! [`DofEstimator`]: crate::control::dof_state::DofEstimator
//! [`ReferenceGenerator`]: crate::control::dof_state::ReferenceGenerator

use crate::control::actuator_force::{annulus_area, full_bore_area};
use crate::control::dof_state::DofState;
use crate::control::first_order::FirstOrderSection;
use crate::control::param_error::{
    ControlParamError, check_corner_frequency, check_non_negative_all, check_positive,
};
use crate::kinematics::DofMatrices;
use crate::types::{ActActMat, ActVec, DofVec, N_ACT};
use crate::units::lpm_to_m3s;

/// Default displacement-loop crossover, Hz.
pub const DEFAULT_CROSSOVER_HZ: f64 = 15.0;
/// Rated flow of the horizontal servo valves (section 2.3), L/min.
pub const HORIZONTAL_RATED_FLOW_LPM: f64 = 400.0;
/// Rated flow of the vertical servo valves (section 2.3), L/min.
pub const VERTICAL_RATED_FLOW_LPM: f64 = 250.0;
/// Oil-column frequency assumed for the default acceleration gain, Hz.
pub const ASSUMED_OIL_COLUMN_HZ: f64 = 30.0;
/// Damping added by the default acceleration feedback.
pub const DEFAULT_ADDED_DAMPING: f64 = 0.15;
/// Default delta-P gain, command per Pa of load pressure (all actuators).
pub const DEFAULT_DELTA_P_GAIN: f64 = 1e-8;
/// Default high-pass corner of the delta-P term, Hz.
pub const DEFAULT_DELTA_P_HIGH_PASS_HZ: f64 = 2.0;
/// Default anti-windup clamp of the integral term, valve command: 2 % of full opening, ten
/// times the largest null bias of the default plant (0.2 % pilot, 0.1 % main, 0.1 % D/A).
pub const DEFAULT_INTEGRAL_LIMIT: f64 = 0.02;

/// Velocity gain Kq = Q_r / A of a valve-cylinder pair, m/s per unit command.
pub fn velocity_gain(rated_flow_lpm: f64, area_m2: f64) -> f64 {
    lpm_to_m3s(rated_flow_lpm) / area_m2
}

/// Displacement gain for a crossover `crossover_hz` on an integrator of gain `kq`: Kp = 2 pi f_c / Kq.
pub fn displacement_gain_for_crossover(crossover_hz: f64, kq: f64) -> f64 {
    std::f64::consts::TAU * crossover_hz / kq
}

/// Per-DOF velocity gain of the paper's valves: horizontal for x, y, rz, vertical for z, rx, ry.
pub fn paper_dof_velocity_gains() -> DofVec {
    let h = velocity_gain(HORIZONTAL_RATED_FLOW_LPM, full_bore_area());
    let v = velocity_gain(VERTICAL_RATED_FLOW_LPM, annulus_area());
    DofVec::from_row_slice(&[h, h, v, v, v, h])
}

/// How the delta-P term is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeltaPMode {
    /// Each actuator's own load pressure feeds back to its own valve.
    PerActuator,
    /// Projected with `H_f H_h`: only the part that moves the table (leaves inner forces to IFS).
    DofProjected,
}

/// Parameters of [`Tvc`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TvcParams {
    /// Sample period, s.
    #[serde(rename = "ts")]
    pub period_s: f64,
    /// Displacement gain per DOF, command per m (per rad).
    pub kp: DofVec,
    /// Reference-velocity feed-forward per DOF, command per m/s (per rad/s).
    pub kv_ff: DofVec,
    /// Velocity feedback per DOF, command per m/s.
    pub kv: DofVec,
    /// Reference-acceleration feed-forward per DOF, command per m/s^2.
    pub ka_ff: DofVec,
    /// Acceleration feedback per DOF, command per m/s^2.
    pub ka: DofVec,
    /// Delta-P gain per actuator, command per Pa of load pressure (zero disables it).
    pub delta_p_gain: ActVec,
    /// High-pass corner of the delta-P term, Hz.
    pub delta_p_high_pass_hz: f64,
    /// How the delta-P term is applied.
    pub delta_p_mode: DeltaPMode,
    /// Corner of the integral action on the displacement error per DOF, Hz: the displacement
    /// term becomes `Kp (1 + w_i / s) (r - x)` (zero: the paper's proportional TVC). Not in
    /// the paper: it removes the static error a valve null bias leaves in a proportional loop,
    /// which is what makes two specimen-coupled tables fight at rest (docs/base-results.md).
    pub integral_corner_hz: DofVec,
    /// Largest |integral term| per DOF, valve command (anti-windup clamp).
    pub integral_limit: f64,
}

impl TvcParams {
    /// The documented defaults (module doc) for the paper's valves and cylinders at period `ts`.
    pub fn paper_defaults(ts: f64) -> Self {
        let kq = paper_dof_velocity_gains();
        let w_h = std::f64::consts::TAU * ASSUMED_OIL_COLUMN_HZ;
        Self {
            period_s: ts,
            kp: kq.map(|k| displacement_gain_for_crossover(DEFAULT_CROSSOVER_HZ, k)),
            kv_ff: DofVec::zeros(),
            kv: DofVec::zeros(),
            ka_ff: DofVec::zeros(),
            ka: kq.map(|k| 2.0 * DEFAULT_ADDED_DAMPING / (w_h * k)),
            delta_p_gain: ActVec::repeat(DEFAULT_DELTA_P_GAIN),
            delta_p_high_pass_hz: DEFAULT_DELTA_P_HIGH_PASS_HZ,
            delta_p_mode: DeltaPMode::DofProjected,
            integral_corner_hz: DofVec::zeros(),
            integral_limit: DEFAULT_INTEGRAL_LIMIT,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        check_positive("ts", self.period_s)?;
        check_non_negative_all("kp", self.kp.as_slice())?;
        check_non_negative_all("kv_ff", self.kv_ff.as_slice())?;
        check_non_negative_all("kv", self.kv.as_slice())?;
        check_non_negative_all("ka_ff", self.ka_ff.as_slice())?;
        check_non_negative_all("ka", self.ka.as_slice())?;
        check_non_negative_all("delta_p_gain", self.delta_p_gain.as_slice())?;
        check_non_negative_all("integral_corner_hz", self.integral_corner_hz.as_slice())?;
        check_non_negative_all("integral_limit", &[self.integral_limit])?;
        check_corner_frequency("delta_p_high_pass_hz", self.delta_p_high_pass_hz, self.period_s)
    }
}

/// What each TVC term contributed on the last step (for logging).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TvcStatus {
    /// Kp (r - x), DOF space.
    pub displacement: DofVec,
    /// Kp w_i ∫(r - x) dt (clamped), DOF space.
    pub integral: DofVec,
    /// Kv_ff v_r.
    pub velocity_feedforward: DofVec,
    /// -Kv v.
    pub velocity_feedback: DofVec,
    /// Ka_ff a_r.
    pub acceleration_feedforward: DofVec,
    /// -Ka a.
    pub acceleration_feedback: DofVec,
    /// Sum of the five DOF terms, u_dof.
    pub dof_command: DofVec,
    /// Delta-P term, actuator space.
    pub delta_p: ActVec,
    /// H_f u_dof + delta-P, actuator space, before saturation.
    pub actuator_command: ActVec,
}

/// The TVC of one table (see the module doc).
#[derive(Debug, Clone)]
pub struct Tvc {
    params: TvcParams,
    delta_p_projection: ActActMat,
    delta_p_high_pass: FirstOrderSection<N_ACT>,
    /// Per-tick gain of the integral, `Kp w_i T` per DOF (from the parameters).
    integral_gain: DofVec,
    /// The clamped integral term, DOF space (the TVC's only state besides the delta-P filter).
    integral: DofVec,
    status: TvcStatus,
}

impl Tvc {
    /// Build from validated parameters and the table's DOF matrices.
    pub fn try_new(params: TvcParams, matrices: &DofMatrices) -> Result<Self, ControlParamError> {
        params.validate()?;
        let delta_p_projection = match params.delta_p_mode {
            DeltaPMode::PerActuator => ActActMat::identity(),
            DeltaPMode::DofProjected => matrices.h_f * matrices.h_h,
        };
        Ok(Self {
            params,
            delta_p_projection,
            delta_p_high_pass: FirstOrderSection::high_pass(params.delta_p_high_pass_hz, params.period_s),
            integral_gain: params
                .kp
                .component_mul(&params.integral_corner_hz)
                .map(|g| g * std::f64::consts::TAU * params.period_s),
            integral: DofVec::zeros(),
            status: TvcStatus::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &TvcParams {
        &self.params
    }

    /// One step: actuator-space valve command before saturation.
    ///
    /// `reference` and `estimate` are in DOF space; `load_pressure` is `F_i / A_a,i` per
    /// actuator (see [`CylinderAreas::load_pressures`](crate::control::actuator_force::CylinderAreas::load_pressures)).
    pub fn step(
        &mut self,
        matrices: &DofMatrices,
        reference: &DofState,
        estimate: &DofState,
        load_pressure: &ActVec,
    ) -> ActVec {
        let p = &self.params;
        let s = &mut self.status;
        let error = reference.pos - estimate.pos;
        s.displacement = p.kp.component_mul(&error);
        let limit = p.integral_limit;
        self.integral =
            (self.integral + self.integral_gain.component_mul(&error)).map(|v| v.clamp(-limit, limit));
        s.integral = self.integral;
        s.velocity_feedforward = p.kv_ff.component_mul(&reference.vel);
        s.velocity_feedback = -p.kv.component_mul(&estimate.vel);
        s.acceleration_feedforward = p.ka_ff.component_mul(&reference.acc);
        s.acceleration_feedback = -p.ka.component_mul(&estimate.acc);
        s.dof_command = s.displacement
            + s.integral
            + s.velocity_feedforward
            + s.velocity_feedback
            + s.acceleration_feedforward
            + s.acceleration_feedback;
        let high_passed = self.delta_p_high_pass.step(load_pressure);
        s.delta_p = -(self.delta_p_projection * p.delta_p_gain.component_mul(&high_passed));
        s.actuator_command = matrices.to_actuators(&s.dof_command) + s.delta_p;
        s.actuator_command
    }

    /// Per-term contributions of the last step.
    pub fn status(&self) -> &TvcStatus {
        &self.status
    }

    /// State back to initial.
    pub fn reset(&mut self) {
        self.delta_p_high_pass.reset();
        self.integral = DofVec::zeros();
        self.status = TvcStatus::default();
    }
}

/// Clamp each valve command to [-1, 1]; returns the flags of the channels that were clipped.
/// A NaN command becomes 0 and is flagged.
pub fn saturate_valve_commands<const N: usize>(
    cmd: &nalgebra::SVector<f64, N>,
) -> (nalgebra::SVector<f64, N>, [bool; N]) {
    let mut flags = [false; N];
    let out = nalgebra::SVector::<f64, N>::from_fn(|i, _| {
        let c = cmd[i];
        if c.is_nan() {
            flags[i] = true;
            0.0
        } else {
            flags[i] = c.abs() > 1.0;
            c.clamp(-1.0, 1.0)
        }
    });
    (out, flags)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const TS: f64 = 1e-3;

    fn tvc(params: TvcParams) -> (Tvc, DofMatrices) {
        let m = DofMatrices::default();
        (Tvc::try_new(params, &m).unwrap(), m)
    }

    fn zero_gains() -> TvcParams {
        let mut p = TvcParams::paper_defaults(TS);
        p.kp = DofVec::zeros();
        p.ka = DofVec::zeros();
        p
    }

    #[test]
    fn default_displacement_gains_follow_the_crossover_formula() {
        // Hand values: Kq_h = (400/60000 m^3/s)/(0.0153938 m^2) = 0.43308 m/s,
        // Kp_h = 2 pi 15 / 0.43308 = 217.63 /m; Kq_v = 0.0041667/0.0075398 = 0.55262, Kp_v = 170.55.
        let p = TvcParams::paper_defaults(TS);
        assert_relative_eq!(p.kp[0], 217.63, epsilon = 0.05);
        assert_relative_eq!(p.kp[2], 170.55, epsilon = 0.05);
        assert_eq!(p.kp[5], p.kp[0]);
        assert_eq!(p.kp[3], p.kp[2]);
    }

    #[test]
    fn integral_term_accumulates_and_clamps_as_hand_computed() {
        // Kp = 100 /m, corner 1 Hz, constant error 1e-3 m: each tick adds
        // Kp w_i T e = 100 * 2 pi * 1e-3 * 1e-3 = 6.2832e-4; after 10 ticks 6.2832e-3.
        let mut p = zero_gains();
        p.kp = DofVec::repeat(100.0);
        p.integral_corner_hz = DofVec::repeat(1.0);
        p.integral_limit = 0.02;
        let (mut c, m) = tvc(p);
        let r = DofState::at_rest(DofVec::repeat(1e-3));
        let x = DofState::default();
        for _ in 0..10 {
            c.step(&m, &r, &x, &ActVec::zeros());
        }
        let per_tick = 100.0 * std::f64::consts::TAU * 1e-3 * 1e-3;
        assert_relative_eq!(c.status().integral[2], 10.0 * per_tick, epsilon = 1e-15);
        // Kp e + integral, DOF space.
        assert_relative_eq!(c.status().dof_command[2], 0.1 + 10.0 * per_tick, epsilon = 1e-12);
        // Anti-windup: 0.02 / 6.2832e-4 = 31.8 ticks; after 100 it sits at the clamp.
        for _ in 0..90 {
            c.step(&m, &r, &x, &ActVec::zeros());
        }
        assert_eq!(c.status().integral[2], 0.02);
        // Zero corner (the paper's proportional TVC): no integral at all.
        let (mut c0, m0) = tvc(TvcParams {
            kp: DofVec::repeat(100.0),
            ..zero_gains()
        });
        c0.step(&m0, &r, &x, &ActVec::zeros());
        assert_eq!(c0.status().integral, DofVec::zeros());
    }

    #[test]
    fn each_term_matches_a_hand_computed_step() {
        let mut p = zero_gains();
        p.kp = DofVec::repeat(100.0);
        p.kv_ff = DofVec::repeat(2.0);
        p.kv = DofVec::repeat(0.5);
        p.ka_ff = DofVec::repeat(0.01);
        p.ka = DofVec::repeat(0.02);
        let (mut c, m) = tvc(p);
        let r = DofState::new(DofVec::repeat(1e-3), DofVec::repeat(0.1), DofVec::repeat(3.0));
        let x = DofState::new(DofVec::repeat(0.4e-3), DofVec::repeat(0.2), DofVec::repeat(1.0));
        let u_act = c.step(&m, &r, &x, &ActVec::zeros());
        // 100*0.6e-3 + 2*0.1 - 0.5*0.2 + 0.01*3 - 0.02*1 = 0.06 + 0.2 - 0.1 + 0.03 - 0.02 = 0.17
        let s = c.status();
        assert_relative_eq!(s.dof_command, DofVec::repeat(0.17), epsilon = 1e-12);
        assert_relative_eq!(s.displacement[0], 0.06, epsilon = 1e-12);
        assert_relative_eq!(u_act, m.h_f * DofVec::repeat(0.17), epsilon = 1e-12);
    }

    #[test]
    fn a_z_error_opens_the_four_vertical_valves_equally() {
        let mut p = zero_gains();
        p.kp[2] = 200.0;
        let (mut c, m) = tvc(p);
        let r = DofState::at_rest(DofVec::from_row_slice(&[0.0, 0.0, 1e-3, 0.0, 0.0, 0.0]));
        let u = c.step(&m, &r, &DofState::default(), &ActVec::zeros());
        for i in 0..4 {
            assert!(u[i].abs() < 1e-15);
        }
        for i in 4..8 {
            assert_relative_eq!(u[i], 0.2, epsilon = 1e-12);
        }
    }

    #[test]
    fn delta_p_opposes_a_pressure_step_and_ignores_static_load() {
        let mut p = zero_gains();
        p.delta_p_gain = ActVec::repeat(1e-8);
        p.delta_p_mode = DeltaPMode::PerActuator;
        let (mut c, m) = tvc(p);
        let rest = DofState::default();
        // Static 2 MPa load: the high pass removes it from the first sample.
        let u = c.step(&m, &rest, &rest, &ActVec::repeat(2e6));
        assert!(u.amax() < 1e-15);
        // Step of +1 MPa: first output -K * h * 1e6 with h = c/(c + w) (first_order.rs).
        let u = c.step(&m, &rest, &rest, &ActVec::repeat(3e6));
        let (cc, w) = (2.0 / TS, std::f64::consts::TAU * DEFAULT_DELTA_P_HIGH_PASS_HZ);
        assert_relative_eq!(u[3], -1e-8 * 1e6 * cc / (cc + w), epsilon = 1e-12);
    }

    #[test]
    fn projected_delta_p_leaves_the_inner_force_modes_alone() {
        let mut p = zero_gains();
        p.delta_p_gain = ActVec::repeat(1e-8);
        let (mut c, m) = tvc(p);
        let rest = DofState::default();
        c.step(&m, &rest, &rest, &ActVec::zeros());
        // A pure inner-force pattern (horizontal squeeze) must give no delta-P command.
        let squeeze = ActVec::from_row_slice(&[1e6, 1e6, 1e6, 1e6, 0.0, 0.0, 0.0, 0.0]);
        let u = c.step(&m, &rest, &rest, &squeeze);
        assert!(u.amax() < 1e-12, "{u}");
    }

    #[test]
    fn saturation_clips_and_flags() {
        let cmd = ActVec::from_row_slice(&[0.5, 1.5, -2.0, f64::NAN, 0.0, 1.0, -1.0, 0.99]);
        let (out, flags) = saturate_valve_commands(&cmd);
        assert_eq!(out[1], 1.0);
        assert_eq!(out[2], -1.0);
        assert_eq!(out[3], 0.0);
        assert_eq!(flags, [false, true, true, true, false, false, false, false]);
    }

    #[test]
    fn negative_gain_is_rejected_with_its_field_and_index() {
        let mut p = TvcParams::paper_defaults(TS);
        p.kv[4] = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!((e.field, e.index), ("kv", Some(4)));
    }
}
