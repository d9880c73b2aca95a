//! The base DOF loop of one table (paper Fig. 8): estimation, TVC in DOF space, H_f to
//! actuators, IFS, GBC, valve saturation.
//!
//! ```text
//!  reference ─(+)─► TVC ─► H_f ─(+)──(+)─► sat[-1,1] ─► 8 valve commands
//!  sync corr ─┘ ▲           delta-P ┘    ▲ u_ifs = -H_if K f_in   (IFS, if enabled)
//!               │ x, v, a (DofEstimator: H_h lvdt, H_h accel, complementary velocity)
//!  balance pressures ─► GBC (if enabled) ─► 4 balance-valve commands
//! ```
//!
//! The synchronization correction (eqs 14-19, [`crate::control::sync`]) is added to the
//! reference position, "to the reference input port of the fundamental close-loop control"
//! (section 3, Fig. 9). [`BaseMode::ActuatorP`] replaces TVC/IFS by a plain proportional
//! loop per actuator on `H_f r` for plant smoke tests.
//!
//! **Feedback zero at installation** ([`BaseLoopParams::feedback_zero_samples`]): a lab bolts the
//! specimen to the tables where they stand and zeroes the DOF feedback there, so the controller
//! holds the pose the specimen was mounted at instead of each table's own sensor zero. Without
//! it, two tables joined by a stiff specimen fight over the difference of their LVDT offsets
//! (10 µm each by default: ~6 kN of horizontal force at rest and a static sync error of
//! ~0.03 mm that no controller acting on the sensors can see). The zero is taken in DOF space
//! (the mean of `H_h lvdt` over the first samples), so the actuator offsets' inner-force part
//! (the null space of `H_h`) stays: IFS still has its job.
//!
//! The zero is taken **before the test starts** ([`BaseLoop::zero_pending`], [`BaseLoop::hold`],
//! driven by `ClosedLoop::hold` before the first sample): while it is averaged the loop holds the
//! table at the running mean with the reference at rest, the sync law stays off, and the
//! reference starts only once the zero is taken. (Holding the servo valves at null instead does
//! not keep a table still: a valve's null bias lets it drift by micrometres per millisecond. A
//! longer hold does not help either: switched on, the two tables part by ~40 µm over the first
//! 0.1 s under their loops and the specimen whatever the zero, and a zero averaged after 0.1 s
//! takes that parting in as the specimen's mounting pose, and the sync law then holds the
//! tables apart by it.)

use crate::control::dof_state::{DofEstimator, DofEstimatorParams, DofState};
use crate::control::gbc::{GbcParams, GbcStatus, GravityBalance};
use crate::control::ifs::{IfsParams, IfsStatus, InnerForceSuppression};
use crate::control::param_error::{ControlParamError, check_non_negative};
use crate::control::tvc::{Tvc, TvcParams, TvcStatus, saturate_valve_commands};
use crate::io::{TableCommand, TableMeasurement};
use crate::kinematics::DofMatrices;
use crate::types::{ActVec, BalanceVec, DofVec, N_ACT};

/// Which loop drives the actuator valves.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum BaseMode {
    /// Fig. 8: TVC in DOF space (+ IFS when enabled).
    Dof,
    /// Smoke-test mode: `u_i = gain (H_f r - lvdt)_i` per actuator, no TVC, no IFS.
    ActuatorP {
        /// Command per metre of actuator error.
        gain: f64,
    },
}

/// Parameters of [`BaseLoop`].
#[derive(Debug, Clone, PartialEq)]
pub struct BaseLoopParams {
    /// DOF matrices of the table (kinematics).
    pub matrices: DofMatrices,
    /// State estimation.
    pub estimator: DofEstimatorParams,
    /// Three-variable control.
    pub tvc: TvcParams,
    /// Inner-force suppression.
    pub ifs: IfsParams,
    /// Gravity-balance control.
    pub gbc: GbcParams,
    /// IFS on/off (paper Tables 2-3 phases).
    pub ifs_enabled: bool,
    /// GBC on/off; when off the balance valves get 0.
    pub gbc_enabled: bool,
    /// Which loop drives the valves.
    pub mode: BaseMode,
    /// Feedback zero at installation: the DOF pose estimate averaged over this many first
    /// samples becomes the origin of the loop's DOF coordinates (0: the sensors' own zero).
    /// DOF mode only. See the module doc.
    pub feedback_zero_samples: usize,
}

/// Default [`BaseLoopParams::feedback_zero_samples`] for a table in service: 10 samples
/// (10 ms at 1 kHz; LVDT noise of 2 µm RMS averages to ~0.6 µm of actuator origin, less in DOF
/// space where four LVDTs share a DOF).
pub const DEFAULT_FEEDBACK_ZERO_SAMPLES: usize = 10;

impl BaseLoopParams {
    /// The documented defaults of every part, IFS and GBC on, at period `ts`.
    pub fn paper_defaults(ts: f64) -> Self {
        Self {
            matrices: DofMatrices::default(),
            estimator: DofEstimatorParams::new(ts),
            tvc: TvcParams::paper_defaults(ts),
            ifs: IfsParams::paper_defaults(ts),
            gbc: GbcParams::default(),
            ifs_enabled: true,
            gbc_enabled: true,
            mode: BaseMode::Dof,
            feedback_zero_samples: 0,
        }
    }

    /// Check every part.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        self.estimator.validate()?;
        self.tvc.validate()?;
        self.ifs.validate()?;
        self.gbc.validate()?;
        if let BaseMode::ActuatorP { gain } = self.mode {
            check_non_negative("mode.gain", gain)?;
        }
        Ok(())
    }
}

/// Everything the base loop did on the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BaseLoopStatus {
    /// State estimate (same as [`BaseLoop::dof_state`]).
    pub estimate: DofState,
    /// Reference position after adding the sync correction.
    pub corrected_reference: DofVec,
    /// TVC terms (zero in `ActuatorP` mode).
    pub tvc: TvcStatus,
    /// IFS terms (zero when disabled).
    pub ifs: IfsStatus,
    /// GBC terms (zero when disabled).
    pub gbc: GbcStatus,
    /// Actuator command before saturation.
    pub unsaturated: ActVec,
    /// Valves clipped to [-1, 1] (or NaN replaced by 0).
    pub saturated: [bool; N_ACT],
    /// The measurement was not finite: the step sent zero commands and kept its state.
    pub measurement_fault: bool,
}

/// The base loop of one table.
#[derive(Debug, Clone)]
pub struct BaseLoop {
    params: BaseLoopParams,
    estimator: DofEstimator,
    tvc: Tvc,
    ifs: InnerForceSuppression,
    gbc: GravityBalance,
    status: BaseLoopStatus,
    /// DOF origin of the feedback zero (running mean while it is being taken).
    origin: DofVec,
    /// Samples averaged into `origin` so far.
    zero_samples_taken: usize,
    /// The estimate in the loop's coordinates (minus `origin`).
    state: DofState,
}

impl BaseLoop {
    /// Build from validated parameters.
    pub fn try_new(params: BaseLoopParams) -> Result<Self, ControlParamError> {
        params.validate()?;
        Ok(Self {
            estimator: DofEstimator::try_new(params.estimator)?,
            tvc: Tvc::try_new(params.tvc, &params.matrices)?,
            ifs: InnerForceSuppression::try_new(params.ifs)?,
            gbc: GravityBalance::try_new(params.gbc)?,
            status: BaseLoopStatus::default(),
            origin: DofVec::zeros(),
            zero_samples_taken: 0,
            state: DofState::default(),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &BaseLoopParams {
        &self.params
    }

    /// Take over from `previous`, the loop that held the same table until now (bumpless
    /// transfer between two tests on a rig): the feedback zero, the pose estimate and status,
    /// and the running state of every block whose parameters (and on/off switch) are the same
    /// in both loops. A block whose parameters differ starts from its initial state, as it
    /// would on a fresh start. With equal parameters the result is `previous` itself.
    pub fn continue_from(&mut self, previous: &BaseLoop) {
        if self.params == previous.params {
            *self = previous.clone();
            return;
        }
        let (now, before) = (&self.params, &previous.params);
        self.origin = previous.origin;
        self.zero_samples_taken = previous.zero_samples_taken;
        self.state = previous.state;
        self.status = previous.status;
        if now.estimator == before.estimator {
            self.estimator = previous.estimator.clone();
        }
        if now.tvc == before.tvc && now.matrices == before.matrices && now.mode == before.mode {
            self.tvc = previous.tvc.clone();
        }
        if now.ifs == before.ifs && now.ifs_enabled == before.ifs_enabled {
            self.ifs = previous.ifs.clone();
        }
        if now.gbc == before.gbc && now.gbc_enabled == before.gbc_enabled {
            self.gbc = previous.gbc.clone();
        }
    }

    /// Switch IFS (its integral restarts from zero when switched on).
    pub fn set_ifs_enabled(&mut self, on: bool) {
        if on && !self.params.ifs_enabled {
            self.ifs.reset();
        }
        self.params.ifs_enabled = on;
    }

    /// Switch GBC.
    pub fn set_gbc_enabled(&mut self, on: bool) {
        self.params.gbc_enabled = on;
    }

    /// One controller period: reference (pos/vel/acc), sync correction (added to the reference
    /// position), measurement in; valve and balance-valve commands out. The same as
    /// [`BaseLoop::observe`] followed by [`BaseLoop::command`].
    pub fn step(
        &mut self,
        reference: &DofState,
        sync_correction: &DofVec,
        meas: &TableMeasurement,
    ) -> TableCommand {
        self.observe(meas);
        self.command(reference, sync_correction, meas)
    }

    /// First half of a controller period: the DOF state estimate from this period's
    /// measurement ([`BaseLoop::dof_state`] is then the current sample, so the sync law and the
    /// tracking chain of the same period read it without a tick of delay). A non-finite
    /// measurement keeps the previous state and makes the following [`BaseLoop::command`] send
    /// zero commands.
    pub fn observe(&mut self, meas: &TableMeasurement) {
        if !meas.is_finite() {
            self.status.measurement_fault = true;
            return;
        }
        self.status.measurement_fault = false;
        let mut estimate = self.estimator.step(&self.params.matrices, meas);
        if self.params.mode == BaseMode::Dof {
            if self.zero_samples_taken < self.params.feedback_zero_samples {
                self.zero_samples_taken += 1;
                self.origin += (estimate.pos - self.origin) / self.zero_samples_taken as f64;
            }
            estimate.pos -= self.origin;
        }
        self.state = estimate;
    }

    /// Second half of a controller period, after [`BaseLoop::observe`] with the same
    /// measurement (which checked it: a non-finite one set the fault flag read here):
    /// reference and sync correction in, commands out.
    pub fn command(
        &mut self,
        reference: &DofState,
        sync_correction: &DofVec,
        meas: &TableMeasurement,
    ) -> TableCommand {
        let reference_ok = reference.is_finite() && sync_correction.iter().all(|v| v.is_finite());
        if self.status.measurement_fault || !reference_ok {
            self.status.measurement_fault = true;
            self.status.unsaturated = ActVec::zeros();
            self.status.saturated = [false; N_ACT];
            return TableCommand::default();
        }
        let m = &self.params.matrices;
        let estimate = self.state;
        let corrected = DofState {
            pos: reference.pos + sync_correction,
            ..*reference
        };
        let (unsaturated, tvc_status, ifs_status) = match self.params.mode {
            BaseMode::Dof => {
                let load = self
                    .params
                    .ifs
                    .areas
                    .load_pressures(&meas.pressure_a, &meas.pressure_b);
                let mut u = self.tvc.step(m, &corrected, &estimate, &load);
                let ifs_status = if self.params.ifs_enabled {
                    u += self.ifs.step(m, &meas.pressure_a, &meas.pressure_b);
                    *self.ifs.status()
                } else {
                    IfsStatus::default()
                };
                (u, *self.tvc.status(), ifs_status)
            }
            BaseMode::ActuatorP { gain } => (
                (m.to_actuators(&corrected.pos) - meas.lvdt) * gain,
                TvcStatus::default(),
                IfsStatus::default(),
            ),
        };
        let (valve, saturated) = saturate_valve_commands(&unsaturated);
        let (balance_valve, gbc_status) = if self.params.gbc_enabled {
            (self.gbc.step(&meas.balance_pressure), *self.gbc.status())
        } else {
            (BalanceVec::zeros(), GbcStatus::default())
        };
        self.status = BaseLoopStatus {
            estimate,
            corrected_reference: corrected.pos,
            tvc: tvc_status,
            ifs: ifs_status,
            gbc: gbc_status,
            unsaturated,
            saturated,
            measurement_fault: false,
        };
        TableCommand { valve, balance_valve }
    }

    /// The latest DOF state estimate in the loop's coordinates (after the feedback zero; input
    /// to the sync controller).
    pub fn dof_state(&self) -> &DofState {
        &self.state
    }

    /// True while samples of the feedback zero remain to be taken.
    pub fn zero_pending(&self) -> bool {
        self.params.mode == BaseMode::Dof && self.zero_samples_taken < self.params.feedback_zero_samples
    }

    /// The command of a loop holding the table where it stands while the feedback zero is taken:
    /// the loop closed on the running mean of the zero (the reference at rest, no sync
    /// correction), so the table stays at the pose it is zeroed at.
    pub fn hold(&mut self, meas: &TableMeasurement) -> TableCommand {
        self.command(&DofState::default(), &DofVec::zeros(), meas)
    }

    /// The DOF origin of the feedback zero (zero when it is off).
    pub fn feedback_origin(&self) -> &DofVec {
        &self.origin
    }

    /// Everything the last step did.
    pub fn status(&self) -> &BaseLoopStatus {
        &self.status
    }

    /// All states back to initial, parameters kept.
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.tvc.reset();
        self.ifs.reset();
        self.status = BaseLoopStatus::default();
        self.origin = DofVec::zeros();
        self.zero_samples_taken = 0;
        self.state = DofState::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::gbc::balance_chamber_area;
    use approx::assert_relative_eq;

    const TS: f64 = 1e-3;

    fn at_rest_with_weight() -> TableMeasurement {
        let mut meas = TableMeasurement::default();
        let areas = crate::control::actuator_force::CylinderAreas::default();
        // Horizontal actuators balanced (p_a A_a = p_b A_b), vertical equal pressures.
        for i in 0..8 {
            meas.pressure_b[i] = 12.5e6;
            meas.pressure_a[i] = 12.5e6 * areas.b[i] / areas.a[i];
        }
        meas.balance_pressure = BalanceVec::repeat(19600.0 / balance_chamber_area());
        meas
    }

    /// The four vertical LVDTs (Z1-Z4) of `meas` reading `z`: the table `z` up.
    fn set_vertical_lvdts(meas: &mut TableMeasurement, z: f64) {
        for i in 4..8 {
            meas.lvdt[i] = z;
        }
    }

    /// A DOF loop taking its feedback zero over 4 samples, and the table at rest `z` up.
    fn zeroing_loop_with_the_table_up(z: f64) -> (BaseLoop, TableMeasurement) {
        let mut params = BaseLoopParams::paper_defaults(TS);
        params.feedback_zero_samples = 4;
        let mut meas = at_rest_with_weight();
        set_vertical_lvdts(&mut meas, z);
        (BaseLoop::try_new(params).unwrap(), meas)
    }

    #[test]
    fn feedback_zero_averages_the_first_samples_and_holds_them_as_origin() {
        // LVDT readings that put the table 30 µm up (z) for the 4 averaged samples, then 50 µm:
        // the origin is their mean (30 µm), the loop then sees 20 µm.
        let (mut base, mut meas) = zeroing_loop_with_the_table_up(30e-6);
        for _ in 0..4 {
            base.step(&DofState::default(), &DofVec::zeros(), &meas);
        }
        assert_relative_eq!(base.feedback_origin()[2], 30e-6, epsilon = 1e-15);
        assert_relative_eq!(base.dof_state().pos[2], 0.0, epsilon = 1e-15);
        set_vertical_lvdts(&mut meas, 50e-6);
        base.step(&DofState::default(), &DofVec::zeros(), &meas);
        assert_relative_eq!(base.feedback_origin()[2], 30e-6, epsilon = 1e-15);
        assert_relative_eq!(base.dof_state().pos[2], 20e-6, epsilon = 1e-15);
        // Off (the paper's loop, 0 samples): the sensors' own zero.
        let mut raw = BaseLoop::try_new(BaseLoopParams::paper_defaults(TS)).unwrap();
        raw.step(&DofState::default(), &DofVec::zeros(), &meas);
        assert_relative_eq!(raw.dof_state().pos[2], 50e-6, epsilon = 1e-15);
        assert_eq!(raw.feedback_origin(), &DofVec::zeros());
    }

    #[test]
    fn while_the_zero_is_taken_the_loop_holds_the_table_at_the_running_mean() {
        // LVDTs reading 30 µm up (z): during the 4 zero samples the loop holds the table there
        // (no valve moves: the estimate equals the running mean), after it the origin is 30 µm.
        let (mut base, meas) = zeroing_loop_with_the_table_up(30e-6);
        for k in 0..4 {
            assert!(base.zero_pending(), "sample {k}");
            base.observe(&meas);
            let cmd = base.hold(&meas);
            assert!(cmd.valve.amax() < 1e-12, "sample {k}: {}", cmd.valve);
        }
        assert!(!base.zero_pending());
        assert_relative_eq!(base.feedback_origin()[2], 30e-6, epsilon = 1e-15);
    }

    #[test]
    fn at_rest_on_target_every_command_is_zero() {
        let mut base = BaseLoop::try_new(BaseLoopParams::paper_defaults(TS)).unwrap();
        let cmd = base.step(&DofState::default(), &DofVec::zeros(), &at_rest_with_weight());
        assert!(cmd.valve.amax() < 1e-12, "{}", cmd.valve);
        assert!(cmd.balance_valve.amax() < 1e-9, "{}", cmd.balance_valve);
    }

    #[test]
    fn sync_correction_acts_like_a_reference_offset() {
        // Same command from (r = 0, correction = c) as from (r = c, correction = 0).
        let c = DofVec::from_row_slice(&[1e-4, -2e-4, 3e-4, 1e-5, -1e-5, 2e-5]);
        let meas = at_rest_with_weight();
        let mut a = BaseLoop::try_new(BaseLoopParams::paper_defaults(TS)).unwrap();
        let mut b = a.clone();
        let ua = a.step(&DofState::default(), &c, &meas);
        let ub = b.step(&DofState::at_rest(c), &DofVec::zeros(), &meas);
        assert_relative_eq!(ua.valve, ub.valve, epsilon = 1e-15);
        // And the z part is Kp_z * 3e-4 on each vertical valve (hand value via H_f's z column = 1
        // plus the rx/ry lever-arm terms of the rotation corrections).
        let p = TvcParams::paper_defaults(TS);
        let expected = DofMatrices::default().h_f * p.kp.component_mul(&c);
        assert_relative_eq!(ua.valve, expected, epsilon = 1e-12);
    }

    #[test]
    fn ifs_switch_changes_only_the_inner_force_part() {
        let mut meas = at_rest_with_weight();
        // Horizontal squeeze of 5 kN per actuator added on chamber A.
        let areas = crate::control::actuator_force::CylinderAreas::default();
        for i in 0..4 {
            meas.pressure_a[i] += 5e3 / areas.a[i];
        }
        let mut params = BaseLoopParams::paper_defaults(TS);
        params.ifs_enabled = false;
        let mut off = BaseLoop::try_new(params.clone()).unwrap();
        params.ifs_enabled = true;
        let mut on = BaseLoop::try_new(params).unwrap();
        let r = DofState::at_rest(DofVec::from_row_slice(&[1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]));
        let u_off = off.step(&r, &DofVec::zeros(), &meas).valve;
        let u_on = on.step(&r, &DofVec::zeros(), &meas).valve;
        let m = DofMatrices::default();
        assert_relative_eq!(m.h_h * u_on, m.h_h * u_off, epsilon = 1e-15);
        assert!((u_on - u_off).amax() > 1e-3);
    }

    #[test]
    fn gbc_off_sends_zero_balance_commands() {
        let mut params = BaseLoopParams::paper_defaults(TS);
        params.gbc_enabled = false;
        let mut base = BaseLoop::try_new(params).unwrap();
        let mut meas = at_rest_with_weight();
        meas.balance_pressure = BalanceVec::zeros();
        assert_eq!(
            base.step(&DofState::default(), &DofVec::zeros(), &meas)
                .balance_valve,
            BalanceVec::zeros()
        );
        base.set_gbc_enabled(true);
        let u = base
            .step(&DofState::default(), &DofVec::zeros(), &meas)
            .balance_valve;
        // 19600 N short * 1e-5 /N = 0.196.
        assert_relative_eq!(u[0], 0.196, epsilon = 1e-12);
    }

    #[test]
    fn actuator_p_mode_is_a_per_actuator_proportional_loop() {
        let mut params = BaseLoopParams::paper_defaults(TS);
        params.mode = BaseMode::ActuatorP { gain: 100.0 };
        let mut base = BaseLoop::try_new(params).unwrap();
        let mut meas = at_rest_with_weight();
        meas.lvdt[4] = 1e-3;
        let r = DofState::at_rest(DofVec::from_row_slice(&[0.0, 0.0, 2e-3, 0.0, 0.0, 0.0]));
        let u = base.step(&r, &DofVec::zeros(), &meas).valve;
        assert_relative_eq!(u[4], 0.1, epsilon = 1e-12);
        assert_relative_eq!(u[5], 0.2, epsilon = 1e-12);
        assert!(u[0].abs() < 1e-15);
    }

    #[test]
    fn large_errors_saturate_and_are_flagged() {
        let mut base = BaseLoop::try_new(BaseLoopParams::paper_defaults(TS)).unwrap();
        let r = DofState::at_rest(DofVec::from_row_slice(&[0.0, 0.0, 0.05, 0.0, 0.0, 0.0]));
        let u = base.step(&r, &DofVec::zeros(), &at_rest_with_weight()).valve;
        assert_eq!(u[6], 1.0);
        assert_eq!(base.status().saturated[4..], [true; 4]);
        assert!(!base.status().saturated[0]);
    }

    #[test]
    fn a_nan_measurement_gives_zero_commands_and_a_fault_flag() {
        let mut base = BaseLoop::try_new(BaseLoopParams::paper_defaults(TS)).unwrap();
        let mut meas = at_rest_with_weight();
        meas.accel[2] = f64::NAN;
        let r = DofState::at_rest(DofVec::repeat(1e-3));
        assert_eq!(base.step(&r, &DofVec::zeros(), &meas), TableCommand::default());
        assert!(base.status().measurement_fault);
    }

    /// Per-actuator Kq = Q_r / A_a of the paper's valves on the cylinders `areas` (m/s per unit
    /// command).
    fn paper_velocity_gains(areas: &crate::control::actuator_force::CylinderAreas) -> ActVec {
        use crate::control::tvc::{HORIZONTAL_RATED_FLOW_LPM, VERTICAL_RATED_FLOW_LPM, velocity_gain};
        use crate::types::HORIZONTAL_ACTS;
        ActVec::from_fn(|i, _| {
            let q = if HORIZONTAL_ACTS.contains(&i) {
                HORIZONTAL_RATED_FLOW_LPM
            } else {
                VERTICAL_RATED_FLOW_LPM
            };
            velocity_gain(q, areas.a[i])
        })
    }

    /// Ideal valve-cylinder actuators (velocity = Kq u, no oil column) under the base loop.
    /// Returns the DOF position after `steps` periods tracking the reference `r`.
    fn run_on_integrator_actuators(params: BaseLoopParams, r: DofVec, steps: usize) -> Vec<DofVec> {
        let kq = paper_velocity_gains(&params.ifs.areas);
        let m = params.matrices.clone();
        let mut base = BaseLoop::try_new(params).unwrap();
        let mut meas = at_rest_with_weight();
        let mut vel = ActVec::zeros();
        let mut out = Vec::with_capacity(steps);
        let reference = DofState::at_rest(r);
        for _ in 0..steps {
            let cmd = base.step(&reference, &DofVec::zeros(), &meas);
            let new_vel = cmd.valve.component_mul(&kq);
            meas.accel = (new_vel - vel) / TS;
            vel = new_vel;
            meas.lvdt += vel * TS;
            out.push(m.to_dof(&meas.lvdt));
        }
        out
    }

    #[test]
    fn on_integrator_actuators_every_dof_closes_with_time_constant_one_over_kq_kp() {
        // Closed form: an integrator Kq under Kp closes as 1/(1 + s/(Kq Kp)), with time constant
        // tau = 1/(2 pi f_c) = 10.6 ms at f_c = 15 Hz, for translations and rotations alike
        // (H_h H_f = I). Sampled with the command held for one period (the integrator is then
        // exact forward Euler) the step response is x_k = 1 - (1 - T/tau)^k exactly.
        let mut params = BaseLoopParams::paper_defaults(TS);
        params.tvc.ka = DofVec::zeros();
        params.ifs_enabled = false;
        let tau = 1.0 / (std::f64::consts::TAU * crate::control::tvc::DEFAULT_CROSSOVER_HZ);
        for dof in 0..6 {
            let mut r = DofVec::zeros();
            r[dof] = 1e-4;
            let x = run_on_integrator_actuators(params.clone(), r, 200);
            for (k, xk) in x.iter().enumerate() {
                let expected = 1.0 - (1.0 - TS / tau).powi(k as i32 + 1);
                assert!((xk[dof] / 1e-4 - expected).abs() < 1e-9, "dof {dof} k {k}");
            }
            for other in (0..6).filter(|o| *o != dof) {
                assert!(x[199][other].abs() < 1e-12, "dof {dof} leaks into {other}");
            }
        }
    }
}
