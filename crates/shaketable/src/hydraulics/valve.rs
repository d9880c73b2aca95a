//! Three-stage electro-hydraulic servo valve with its built-in spool-position loop
//! (paper section 2.3, Fig. 3c, and the tuning procedure of section 4.1).
//!
//! ```text
//!            main_offset                      pilot_offset + pilot null bias
//!                │                                   │
//!  c ──►(+)──►(+)─► K_d ─►(+)──►(+)──► sat ±1 ──► 1/(τ_p s + 1) ──► x_p ──► ω_i/s ──► x_m (LVDT)
//!        │           ▲     ▲ -K_v ẋ_m                  pilot + 2nd stage      main spool │
//!        │           └─────┼──────────────── - x_m ◄──────────────────────────────────────┘
//!        └─► K_ff s/(τ_f s + 1) (feed-forward of the command rate)
//!                                                   opening x_v = sat(x_m + main null bias)
//! ```
//!
//! The pilot (torque motor, first and second stage) is lumped into one lag `τ_p` whose output
//! `x_p ∈ [-1, 1]` drives the main spool at `ẋ_m = ω_i x_p` (pilot flow over spool end area, in
//! units of full opening per second). The valve controller closes the loop on the main-spool LVDT
//! with displacement gain `K_d`, velocity gain `K_v` and a feed-forward `K_ff` of the command rate.
//! With `K_ff = 0` and no saturation the closed loop is exactly second order:
//!
//! `x_m / c = ω_n² / (s² + 2 ζ ω_n s + ω_n²)`, `ω_n² = ω_i K_d / τ_p`, `2 ζ ω_n = (1 + ω_i K_v) / τ_p`
//!
//! and with feed-forward `x_m/c = ω_i (K_d + K_ff s/(τ_f s + 1)) / (τ_p s² + (1 + ω_i K_v) s + ω_i K_d)`.
//! Saturation of the pilot (`|u| <= 1`) limits the main-spool velocity to `ω_i`; the main spool
//! stops at `|x_m| = 1`.

use nalgebra::Complex;

use crate::io::ValveTuning;
use crate::validate::param::{ParamError, in_range, non_negative, positive};

/// Number of continuous states of one valve: pilot opening, main spool, command filter.
pub const VALVE_STATES: usize = 3;

// The valve tuning (the I/O contract's type) designed from this valve model.
impl ValveTuning {
    /// Gains that place the (feed-forward-free) closed loop at `wn` (rad/s) and `zeta` for the
    /// valve `p` (inverse of [`ValveParams::designed_second_order`]). Offsets are zero.
    pub fn from_second_order(p: &ValveParams, wn: f64, zeta: f64, feedforward_gain: f64) -> Self {
        Self {
            pilot_offset: 0.0,
            main_offset: 0.0,
            displacement_gain: wn * wn * p.pilot_time_constant / p.main_spool_rate,
            velocity_gain: (2.0 * zeta * wn * p.pilot_time_constant - 1.0) / p.main_spool_rate,
            feedforward_gain,
        }
    }
}

/// Physical parameters of one three-stage servo valve (plus its controller tuning).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValveParams {
    /// Rated flow through the A port at full opening and the rated drop, m^3/s.
    /// Horizontal default 400 L/min (paper section 2.3); vertical 250 L/min.
    pub rated_flow: f64,
    /// Rated valve pressure drop (both lands), Pa. 7 MPa (ISO 10770-1 convention).
    pub rated_pressure_drop: f64,
    /// Gain of the B-port lands relative to the A-port lands. 75.40/153.94 = 0.49 for the
    /// horizontal valve "designed as asymmetric to match the asymmetric cylinder"; 1 vertical.
    pub port_b_ratio: f64,
    /// Pilot (first + second stage) lag τ_p, s. Default 1 ms (pilot stage ~160 Hz, usual for
    /// the pilot of a large three-stage valve, e.g. Moog D791 pilot data).
    pub pilot_time_constant: f64,
    /// Main-spool speed at full pilot opening ω_i, full openings per second. Default 600 1/s
    /// (full stroke in 1.7 ms, a 400 L/min three-stage valve's large-signal limit).
    pub main_spool_rate: f64,
    /// Time constant τ_f of the command-rate filter feeding K_ff, s. Default 0.5 ms.
    pub command_filter_time_constant: f64,
    /// Laminar null leakage per metering land, m^3/(s·Pa). Default 2e-12 (≈ 3 L/min total
    /// internal leakage at 25 MPa, typical for a 400 L/min servo valve).
    pub null_leakage: f64,
    /// Pressure drop below which orifice flow is laminar (see [`super::regularised_sqrt`]), Pa.
    /// Default 0.3 MPa; bounds the stiffest chamber eigenvalue (docs/plant.md).
    pub laminar_transition: f64,
    /// Physical null bias of the pilot stage (added to the pilot command), normalised.
    pub pilot_null_bias: f64,
    /// Physical null bias of the main spool (hydraulic null vs LVDT zero), normalised.
    pub main_null_bias: f64,
    /// Valve-controller tuning.
    pub tuning: ValveTuning,
}

impl Default for ValveParams {
    fn default() -> Self {
        Self::horizontal()
    }
}

impl ValveParams {
    /// Horizontal (X/Y) valve: 400 L/min, asymmetric lands 0.49 (paper section 2.3).
    pub fn horizontal() -> Self {
        Self {
            rated_flow: crate::units::lpm_to_m3s(400.0),
            rated_pressure_drop: 7e6,
            port_b_ratio: 75.398 / 153.938,
            pilot_time_constant: 1e-3,
            main_spool_rate: 600.0,
            command_filter_time_constant: 0.5e-3,
            null_leakage: 2e-12,
            laminar_transition: 0.3e6,
            pilot_null_bias: 0.0,
            main_null_bias: 0.0,
            tuning: ValveTuning::tuned(),
        }
    }

    /// Vertical (Z) valve: 250 L/min, symmetric (paper section 2.3).
    pub fn vertical() -> Self {
        Self {
            rated_flow: crate::units::lpm_to_m3s(250.0),
            port_b_ratio: 1.0,
            ..Self::horizontal()
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("rated_flow", self.rated_flow)?;
        positive("rated_pressure_drop", self.rated_pressure_drop)?;
        positive("port_b_ratio", self.port_b_ratio)?;
        positive("pilot_time_constant", self.pilot_time_constant)?;
        positive("main_spool_rate", self.main_spool_rate)?;
        positive("command_filter_time_constant", self.command_filter_time_constant)?;
        non_negative("null_leakage", self.null_leakage)?;
        positive("laminar_transition", self.laminar_transition)?;
        in_range("pilot_null_bias", self.pilot_null_bias, -1.0, 1.0)?;
        in_range("main_null_bias", self.main_null_bias, -1.0, 1.0)?;
        self.tuning.validate().map_err(|e| e.within("tuning"))
    }

    /// Per-land orifice gain of the A port, m^3/s/sqrt(Pa).
    pub fn gain_a(&self) -> f64 {
        super::orifice::land_gain(self.rated_flow, self.rated_pressure_drop)
    }

    /// Per-land orifice gain of the B port.
    pub fn gain_b(&self) -> f64 {
        self.gain_a() * self.port_b_ratio
    }

    /// Designed `(ω_n [rad/s], ζ)` of the small-signal spool loop without feed-forward
    /// (module documentation).
    pub fn designed_second_order(&self) -> (f64, f64) {
        let t = &self.tuning;
        let wn = (self.main_spool_rate * t.displacement_gain / self.pilot_time_constant).sqrt();
        let zeta = (1.0 + self.main_spool_rate * t.velocity_gain) / (2.0 * wn * self.pilot_time_constant);
        (wn, zeta)
    }

    /// Small-signal spool response `x_m/c` at `w` rad/s (module documentation), feed-forward included.
    pub fn frequency_response(&self, w: f64) -> Complex<f64> {
        let t = &self.tuning;
        let s = Complex::new(0.0, w);
        let wi = self.main_spool_rate;
        let ff = s * t.feedforward_gain / (s * self.command_filter_time_constant + 1.0);
        let num = (ff + t.displacement_gain) * wi;
        let den =
            s * s * self.pilot_time_constant + s * (1.0 + wi * t.velocity_gain) + wi * t.displacement_gain;
        num / den
    }

    /// -3 dB bandwidth of [`Self::frequency_response`] in Hz (first crossing, scanned in 0.1 Hz
    /// steps up to 2 kHz).
    pub fn bandwidth_hz(&self) -> f64 {
        let limit = std::f64::consts::FRAC_1_SQRT_2;
        let mut f = 0.1;
        while f < 2000.0 {
            if self.frequency_response(2.0 * std::f64::consts::PI * f).norm() < limit {
                return f;
            }
            f += 0.1;
        }
        f
    }

    /// Right-hand side of the valve states `[x_p, x_m, c_f]` for command `c`; returns the
    /// derivatives. Saturations: pilot command `|u| <= 1`, main spool `|x_m| <= 1`.
    /// (Builds a [`ValveKernel`]; hot loops keep the kernel instead.)
    pub fn derivatives(&self, state: &[f64; VALVE_STATES], command: f64) -> [f64; VALVE_STATES] {
        ValveKernel::new(self).derivatives(state, command)
    }

    /// Hydraulic opening of the metering lands from the states, in [-1, 1].
    #[inline]
    pub fn opening(&self, state: &[f64; VALVE_STATES]) -> f64 {
        (state[1] + self.main_null_bias).clamp(-1.0, 1.0)
    }
}

/// The valve right-hand side with every constant precomputed from [`ValveParams`] (reciprocal
/// time constants, the velocity gain times ω_i, the offsets and null bias folded into one pilot
/// bias), so the integrator's inner loop has no division.
///
/// `u = K_d (c - x_m) + b - K_v ω_i x_p + K_ff (c - c_f)/τ_f`, `b = K_d o_main + o_pilot + b_pilot`,
/// `ẋ_p = (sat(u) - x_p)/τ_p`, `ẋ_m = ω_i x_p` (zero into a stop), `ċ_f = (c - c_f)/τ_f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveKernel {
    displacement_gain: f64,
    velocity_feedback: f64,
    feedforward_gain: f64,
    pilot_bias: f64,
    inv_pilot_time_constant: f64,
    inv_filter_time_constant: f64,
    main_spool_rate: f64,
    main_null_bias: f64,
}

impl ValveKernel {
    /// Precompute from (validated) parameters.
    pub fn new(p: &ValveParams) -> Self {
        let t = &p.tuning;
        Self {
            displacement_gain: t.displacement_gain,
            velocity_feedback: t.velocity_gain * p.main_spool_rate,
            feedforward_gain: t.feedforward_gain,
            pilot_bias: t.displacement_gain * t.main_offset + t.pilot_offset + p.pilot_null_bias,
            inv_pilot_time_constant: 1.0 / p.pilot_time_constant,
            inv_filter_time_constant: 1.0 / p.command_filter_time_constant,
            main_spool_rate: p.main_spool_rate,
            main_null_bias: p.main_null_bias,
        }
    }

    /// Derivatives of `[x_p, x_m, c_f]` for command `c` (see the type documentation).
    #[inline]
    pub fn derivatives(&self, state: &[f64; VALVE_STATES], command: f64) -> [f64; VALVE_STATES] {
        let [xp, xm, cf] = *state;
        let c_rate = (command - cf) * self.inv_filter_time_constant;
        let spool_velocity = self.main_spool_rate * xp;
        let u = self.displacement_gain * (command - xm) + self.pilot_bias - self.velocity_feedback * xp
            + self.feedforward_gain * c_rate;
        let dxp = (u.clamp(-1.0, 1.0) - xp) * self.inv_pilot_time_constant;
        let dxm = if (xm >= 1.0 && spool_velocity > 0.0) || (xm <= -1.0 && spool_velocity < 0.0) {
            0.0
        } else {
            spool_velocity
        };
        [dxp, dxm, c_rate]
    }

    /// Hydraulic opening of the metering lands, in [-1, 1].
    #[inline]
    pub fn opening(&self, state: &[f64; VALVE_STATES]) -> f64 {
        (state[1] + self.main_null_bias).clamp(-1.0, 1.0)
    }

    /// Number of `f64` constants of the kernel ([`Self::fields`], [`Self::from_fields`]).
    pub const FIELDS: usize = 8;

    /// The constants as a flat array (for a structure-of-arrays bank of kernels).
    pub fn fields(&self) -> [f64; Self::FIELDS] {
        [
            self.displacement_gain,
            self.velocity_feedback,
            self.feedforward_gain,
            self.pilot_bias,
            self.inv_pilot_time_constant,
            self.inv_filter_time_constant,
            self.main_spool_rate,
            self.main_null_bias,
        ]
    }

    /// Inverse of [`Self::fields`]: field `f` is `get(f)`.
    #[inline(always)]
    pub fn from_fields(get: impl Fn(usize) -> f64) -> Self {
        Self {
            displacement_gain: get(0),
            velocity_feedback: get(1),
            feedforward_gain: get(2),
            pilot_bias: get(3),
            inv_pilot_time_constant: get(4),
            inv_filter_time_constant: get(5),
            main_spool_rate: get(6),
            main_null_bias: get(7),
        }
    }
}

/// A standalone valve a tuner can step (fixed-step RK4, sub-stepped inside `dt`).
#[derive(Debug, Clone)]
pub struct ThreeStageValve {
    params: ValveParams,
    kernel: ValveKernel,
    state: [f64; VALVE_STATES],
    substep: f64,
}

impl ThreeStageValve {
    /// Build a valve; `substep` is the RK4 step (s), e.g. 5e-5.
    pub fn try_new(params: ValveParams, substep: f64) -> Result<Self, ParamError> {
        params.validate()?;
        positive("substep", substep)?;
        Ok(Self {
            params,
            kernel: ValveKernel::new(&params),
            state: [0.0; VALVE_STATES],
            substep,
        })
    }

    /// Parameters (including the tuning).
    pub fn params(&self) -> &ValveParams {
        &self.params
    }

    /// Change the tuning; state is kept.
    pub fn set_tuning(&mut self, tuning: ValveTuning) -> Result<(), ParamError> {
        tuning.validate().map_err(|e| e.within("tuning"))?;
        self.params.tuning = tuning;
        self.kernel = ValveKernel::new(&self.params);
        Ok(())
    }

    /// Main-spool position (LVDT of the valve), normalised.
    pub fn spool(&self) -> f64 {
        self.state[1]
    }

    /// Hydraulic opening, normalised.
    pub fn opening(&self) -> f64 {
        self.params.opening(&self.state)
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.state = [0.0; VALVE_STATES];
    }

    /// Hold `command` for `dt` seconds; returns the spool position at the end.
    pub fn step(&mut self, command: f64, dt: f64) -> f64 {
        let n = (dt / self.substep).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            self.state = rk4_step(&self.kernel, &self.state, command, h);
        }
        self.state[1]
    }
}

fn rk4_step(p: &ValveKernel, y: &[f64; VALVE_STATES], c: f64, h: f64) -> [f64; VALVE_STATES] {
    let add = |a: &[f64; 3], k: &[f64; 3], s: f64| [a[0] + s * k[0], a[1] + s * k[1], a[2] + s * k[2]];
    let k1 = p.derivatives(y, c);
    let k2 = p.derivatives(&add(y, &k1, 0.5 * h), c);
    let k3 = p.derivatives(&add(y, &k2, 0.5 * h), c);
    let k4 = p.derivatives(&add(y, &k3, h), c);
    let mut out = [0.0; 3];
    for i in 0..3 {
        out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out[1] = out[1].clamp(-1.0, 1.0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Closed-form unit-step response of `ω_n²/(s² + 2ζω_n s + ω_n²)` for ζ < 1.
    fn second_order_step(wn: f64, zeta: f64, t: f64) -> f64 {
        let root = (1.0 - zeta * zeta).sqrt();
        1.0 - (-zeta * wn * t).exp() / root * (wn * root * t + zeta.acos()).sin()
    }

    #[test]
    fn small_step_follows_the_designed_second_order_response() {
        // Source: closed-form step response of a second-order system with the valve's designed
        // (ω_n, ζ); feed-forward off so the designed loop is exactly second order. A 5 % step keeps
        // the pilot out of saturation (|u| = K_d * 0.05 < 1).
        let mut p = ValveParams::horizontal();
        p.tuning.feedforward_gain = 0.0;
        let (wn, zeta) = p.designed_second_order();
        assert!(zeta < 1.0);
        let mut v = ThreeStageValve::try_new(p, 1e-5).unwrap();
        let amp = 0.05;
        let dt = 1e-4;
        let mut worst: f64 = 0.0;
        for k in 1..=200 {
            let x = v.step(amp, dt);
            let expected = amp * second_order_step(wn, zeta, k as f64 * dt);
            worst = worst.max((x - expected).abs());
        }
        assert!(worst < 1e-3 * amp, "worst deviation {worst}");
    }

    #[test]
    fn untuned_valve_is_near_60_hz_and_tuned_above_100_hz() {
        // Paper section 4.1 / Fig. 14: < 60 Hz minimum before tuning, > 100 Hz after.
        let mut p = ValveParams::horizontal();
        p.tuning = ValveTuning::untuned();
        let bw_untuned = p.bandwidth_hz();
        assert!((50.0..75.0).contains(&bw_untuned), "untuned {bw_untuned}");
        p.tuning = ValveTuning::tuned();
        let bw_tuned = p.bandwidth_hz();
        assert!(bw_tuned > 100.0, "tuned {bw_tuned}");
    }

    #[test]
    fn simulated_frequency_response_matches_the_analytic_transfer_function() {
        // Source: the analytic x_m/c of the module documentation (with feed-forward), against a
        // sine fitted by least squares to the simulated spool position over whole periods.
        let p = ValveParams::horizontal();
        for f in [10.0, 60.0, 120.0] {
            let mut v = ThreeStageValve::try_new(p, 1e-5).unwrap();
            let amp = 0.02;
            let dt = 2e-5;
            let w = 2.0 * PI * f;
            let settle = (0.05 / dt) as usize;
            let n = ((5.0 / f) / dt).round() as usize;
            let (mut sc, mut ss, mut cc, mut cs, mut sn) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for k in 0..settle + n {
                let t = k as f64 * dt;
                let x = v.step(amp * (w * (t + 0.5 * dt)).sin(), dt);
                if k >= settle {
                    let te = t + dt;
                    sn += (w * te).sin() * x;
                    sc += (w * te).cos() * x;
                    ss += (w * te).sin().powi(2);
                    cc += (w * te).cos().powi(2);
                    cs += (w * te).sin() * (w * te).cos();
                }
            }
            let _ = cs;
            let re = sn / ss / amp;
            let im = sc / cc / amp;
            let measured = Complex::new(re, im);
            // ZOH of the command at dt/2 offset: the midpoint sampling has no net delay.
            let expected = p.frequency_response(w);
            assert!(
                (measured - expected).norm() < 0.01 * expected.norm().max(0.1),
                "f {f}: {measured} vs {expected}"
            );
        }
    }

    #[test]
    fn pilot_saturation_limits_the_spool_rate_and_the_spool_stops_at_full_opening() {
        // Physics: |u| <= 1 means |ẋ_m| <= ω_i; a full step cannot beat 1/ω_i.
        let p = ValveParams::horizontal();
        let mut v = ThreeStageValve::try_new(p, 1e-5).unwrap();
        let x = v.step(1.0, 1.0 / p.main_spool_rate * 0.5);
        assert!(x <= 0.5 + 1e-9, "x {x}");
        let x = v.step(5.0, 0.05);
        assert!((x - 1.0).abs() < 1e-12);
    }

    #[test]
    fn offsets_cancel_the_null_biases() {
        // Steady state: x_v = c + main_offset + main_null_bias + (pilot_offset + pilot_null_bias)/K_d.
        let mut p = ValveParams::horizontal();
        p.pilot_null_bias = 0.01;
        p.main_null_bias = -0.004;
        let mut v = ThreeStageValve::try_new(p, 1e-5).unwrap();
        v.step(0.0, 0.1);
        let expected = -0.004 + 0.01 / p.tuning.displacement_gain;
        assert!((v.opening() - expected).abs() < 1e-9);
        let mut t = p.tuning;
        t.pilot_offset = -0.01;
        t.main_offset = 0.004;
        v.set_tuning(t).unwrap();
        v.step(0.0, 0.1);
        assert!(v.opening().abs() < 1e-9);
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut p = ValveParams::vertical();
        p.tuning.displacement_gain = -1.0;
        assert_eq!(p.validate().unwrap_err().field, "tuning.displacement_gain");
        p = ValveParams::vertical();
        p.rated_flow = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "rated_flow");
    }
}
