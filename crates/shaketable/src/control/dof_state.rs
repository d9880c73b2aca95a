//! The DOF state of one table (position, velocity, acceleration) estimated from its sensors, and
//! the reference generator that gives the reference the same three components.
//!
//! ## Estimation from a measurement (paper section 3: "the velocity signal is synthesized using
//! the acceleration and displacement")
//!
//! ```text
//!   lvdt (8) ──► H_h ──► x ──────────────────────────────► pos
//!   accel (8) ─► H_h ──► a ──────────────────────────────► acc
//!                        x ──► w s/(s + w) ──┐ (+)
//!                        a ──► 1/(s + w) ────┴──────────► vel
//! ```
//!
//! The velocity is a complementary filter with crossover `w = 2 pi f_c`:
//! `V = F(s) (s X) + (1 - F(s)) (A / s)` with `F = w/(s + w)`, i.e. `V = (w s X + A)/(s + w)`:
//! the derivative of the LVDT position, low-passed, below `f_c`, and the integral of the
//! acceleration, high-passed, above it. The two weights sum to one, so when position and
//! acceleration agree the estimate is exact at every frequency; LVDT noise is not differentiated
//! at high frequency and accelerometer bias `b` leaves only a bounded velocity error `b / w`
//! (no integrator drift). Default crossover: [`DEFAULT_VELOCITY_CROSSOVER_HZ`].

use crate::control::first_order::FirstOrderSection;
use crate::control::param_error::{ControlParamError, check_corner_frequency, check_positive};
use crate::io::TableMeasurement;
use crate::kinematics::DofMatrices;
use crate::types::DofVec;

/// Default complementary-filter crossover, Hz. Below a few Hz the LVDT derivative is clean and
/// accelerometers drift (bias, tilt); above, LVDT quantisation noise differentiated grows as `f`
/// while the accelerometer is clean. 5 Hz sits under the 0.1-50 Hz working band's upper half.
pub const DEFAULT_VELOCITY_CROSSOVER_HZ: f64 = 5.0;
/// Default corner of the reference generator's band-limited differentiators, Hz (twice the
/// table's 50 Hz working band of Table 1).
pub const DEFAULT_REFERENCE_DERIVATIVE_HZ: f64 = 100.0;

/// Position, velocity and acceleration of a table (or of its reference) in DOF space:
/// m, m/s, m/s^2 for x, y, z; rad, rad/s, rad/s^2 for rx, ry, rz.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DofState {
    pub pos: DofVec,
    pub vel: DofVec,
    pub acc: DofVec,
}

impl DofState {
    /// A state from its three components.
    pub fn new(pos: DofVec, vel: DofVec, acc: DofVec) -> Self {
        Self { pos, vel, acc }
    }

    /// A state at rest at `pos`.
    pub fn at_rest(pos: DofVec) -> Self {
        Self {
            pos,
            ..Self::default()
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.pos
            .iter()
            .chain(self.vel.iter())
            .chain(self.acc.iter())
            .all(|v| v.is_finite())
    }
}

/// Parameters of [`DofEstimator`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DofEstimatorParams {
    /// Controller sample period, s.
    #[serde(rename = "ts")]
    pub period_s: f64,
    /// Complementary-filter crossover between LVDT derivative and accelerometer integral, Hz.
    pub velocity_crossover_hz: f64,
}

impl DofEstimatorParams {
    /// Defaults at period `ts`.
    pub fn new(ts: f64) -> Self {
        Self {
            period_s: ts,
            velocity_crossover_hz: DEFAULT_VELOCITY_CROSSOVER_HZ,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        check_positive("ts", self.period_s)?;
        check_corner_frequency("velocity_crossover_hz", self.velocity_crossover_hz, self.period_s)
    }
}

/// Estimates a table's [`DofState`] from its LVDTs and accelerometers (see the module doc).
#[derive(Debug, Clone)]
pub struct DofEstimator {
    params: DofEstimatorParams,
    crossover_rad_s: f64,
    position_derivative: FirstOrderSection<6>,
    acceleration_low_pass: FirstOrderSection<6>,
    state: DofState,
}

impl DofEstimator {
    /// Build from validated parameters.
    pub fn try_new(params: DofEstimatorParams) -> Result<Self, ControlParamError> {
        params.validate()?;
        let fc = params.velocity_crossover_hz;
        Ok(Self {
            params,
            crossover_rad_s: std::f64::consts::TAU * fc,
            position_derivative: FirstOrderSection::filtered_derivative(fc, params.period_s),
            acceleration_low_pass: FirstOrderSection::low_pass(fc, params.period_s),
            state: DofState::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &DofEstimatorParams {
        &self.params
    }

    /// Update from DOF-space position and acceleration (already synthesised with H_h).
    pub fn step_dof(&mut self, pos: &DofVec, acc: &DofVec) -> DofState {
        // V = w s X/(s + w) + A/(s + w) = FD_w(X) + LP_w(A)/w.
        let vel =
            self.position_derivative.step(pos) + self.acceleration_low_pass.step(acc) / self.crossover_rad_s;
        self.state = DofState::new(*pos, vel, *acc);
        self.state
    }

    /// Update from one table measurement: `pos = H_h lvdt`, `acc = H_h accel` (eq 40).
    pub fn step(&mut self, matrices: &DofMatrices, meas: &TableMeasurement) -> DofState {
        let pos = matrices.to_dof(&meas.lvdt);
        let acc = matrices.to_dof(&meas.accel);
        self.step_dof(&pos, &acc)
    }

    /// The last estimate.
    pub fn state(&self) -> &DofState {
        &self.state
    }

    /// State back to initial.
    pub fn reset(&mut self) {
        self.position_derivative.reset();
        self.acceleration_low_pass.reset();
        self.state = DofState::default();
    }
}

/// Reference generator: gives a position-only reference its velocity and acceleration for the
/// TVC feed-forward terms, by two cascaded band-limited differentiators `w s/(s + w)` with
/// corner [`ReferenceGeneratorParams::derivative_corner_hz`]. The position passes unchanged (no
/// lag on the displacement reference). When the reference is known as pos/vel/acc (e.g. a
/// drive file with analytic derivatives) pass a [`DofState`] straight to the base loop instead.
#[derive(Debug, Clone)]
pub struct ReferenceGenerator {
    params: ReferenceGeneratorParams,
    velocity: FirstOrderSection<6>,
    acceleration: FirstOrderSection<6>,
}

/// Parameters of [`ReferenceGenerator`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceGeneratorParams {
    /// Sample period, s.
    #[serde(rename = "ts")]
    pub period_s: f64,
    /// Corner of each differentiator, Hz.
    pub derivative_corner_hz: f64,
}

impl ReferenceGeneratorParams {
    /// Defaults at period `ts`.
    pub fn new(ts: f64) -> Self {
        Self {
            period_s: ts,
            derivative_corner_hz: DEFAULT_REFERENCE_DERIVATIVE_HZ,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        check_positive("ts", self.period_s)?;
        check_corner_frequency("derivative_corner_hz", self.derivative_corner_hz, self.period_s)
    }
}

impl ReferenceGenerator {
    /// Build from validated parameters.
    pub fn try_new(params: ReferenceGeneratorParams) -> Result<Self, ControlParamError> {
        params.validate()?;
        let (fc, ts) = (params.derivative_corner_hz, params.period_s);
        Ok(Self {
            params,
            velocity: FirstOrderSection::filtered_derivative(fc, ts),
            acceleration: FirstOrderSection::filtered_derivative(fc, ts),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ReferenceGeneratorParams {
        &self.params
    }

    /// Next reference sample: position as given, velocity and acceleration derived.
    pub fn step(&mut self, pos: &DofVec) -> DofState {
        let vel = self.velocity.step(pos);
        let acc = self.acceleration.step(&vel);
        DofState::new(*pos, vel, acc)
    }

    /// State back to initial.
    pub fn reset(&mut self) {
        self.velocity.reset();
        self.acceleration.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    const TS: f64 = 1e-3;

    fn estimator() -> DofEstimator {
        DofEstimator::try_new(DofEstimatorParams::new(TS)).unwrap()
    }

    #[test]
    fn consistent_position_and_acceleration_give_the_exact_velocity() {
        // x = A sin(w t), a = -A w^2 sin(w t): the complementary weights sum to one, so the
        // estimate is A w cos(w t) (closed form) up to the bilinear transform's small error.
        let (amp, f) = (1e-3, 12.0);
        let w = TAU * f;
        let mut est = estimator();
        let mut worst: f64 = 0.0;
        for k in 0..3000 {
            let t = k as f64 * TS;
            let pos = DofVec::repeat(amp * (w * t).sin());
            let acc = DofVec::repeat(-amp * w * w * (w * t).sin());
            let s = est.step_dof(&pos, &acc);
            if k > 1000 {
                worst = worst.max((s.vel[2] - amp * w * (w * t).cos()).abs());
            }
        }
        // Peak velocity 0.075 m/s; the discretisation error is well under 1 %.
        assert!(worst < 0.01 * amp * w, "worst velocity error {worst}");
    }

    #[test]
    fn accelerometer_bias_leaves_a_bounded_velocity_error_bias_over_crossover() {
        // Closed form: V = A/(s + w) for a constant bias b settles at b / w, no drift.
        let bias = 0.05;
        let mut est = estimator();
        let mut s = DofState::default();
        for _ in 0..5000 {
            s = est.step_dof(&DofVec::zeros(), &DofVec::repeat(bias));
        }
        let expected = bias / (TAU * DEFAULT_VELOCITY_CROSSOVER_HZ);
        assert!((s.vel[0] - expected).abs() < 1e-9 * expected.max(1.0));
    }

    #[test]
    fn a_position_ramp_without_acceleration_reads_its_slope() {
        let mut est = estimator();
        let mut s = DofState::default();
        for k in 0..5000 {
            s = est.step_dof(&DofVec::repeat(0.02 * k as f64 * TS), &DofVec::zeros());
        }
        assert!((s.vel[4] - 0.02).abs() < 1e-9);
    }

    #[test]
    fn measurement_is_synthesised_with_h_h() {
        let m = DofMatrices::default();
        let mut meas = TableMeasurement::default();
        // All four vertical LVDTs at +2 mm: z = 2 mm (z row of H_h is the mean of Z1..Z4).
        for i in 4..8 {
            meas.lvdt[i] = 2e-3;
            meas.accel[i] = 0.3;
        }
        let s = estimator().step(&m, &meas);
        assert!((s.pos[2] - 2e-3).abs() < 1e-15);
        assert!((s.acc[2] - 0.3).abs() < 1e-15);
        assert!(s.pos[3].abs() < 1e-15 && s.pos[0].abs() < 1e-15);
    }

    #[test]
    fn reference_generator_differentiates_a_parabola() {
        // r = 0.5 c t^2 -> v = c t (lagging by 1/w), a = c.
        let c = 0.4;
        let mut generator = ReferenceGenerator::try_new(ReferenceGeneratorParams::new(TS)).unwrap();
        let mut s = DofState::default();
        for k in 0..2000 {
            let t = k as f64 * TS;
            s = generator.step(&DofVec::repeat(0.5 * c * t * t));
        }
        let t = 1999.0 * TS;
        let lag = 1.0 / (TAU * DEFAULT_REFERENCE_DERIVATIVE_HZ);
        assert!((s.acc[1] - c).abs() < 1e-6);
        assert!((s.vel[1] - c * (t - lag)).abs() < 1e-6);
        assert_eq!(s.pos[1], 0.5 * c * t * t);
    }

    #[test]
    fn invalid_parameters_name_their_field() {
        let mut p = DofEstimatorParams::new(TS);
        p.velocity_crossover_hz = 600.0;
        assert_eq!(p.validate().unwrap_err().field, "velocity_crossover_hz");
        let p = ReferenceGeneratorParams::new(-1.0);
        assert_eq!(p.validate().unwrap_err().field, "ts");
    }
}
