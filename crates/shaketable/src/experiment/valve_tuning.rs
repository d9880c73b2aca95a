//! Servo-valve tuning (paper section 4.1): tune each valve controller's offsets and gains so
//! that all valves of a table share the same step response, and measure each valve's -3 dB
//! bandwidth before and after (paper Fig. 14: below 60 Hz before, above 100 Hz after).
//!
//! The procedure follows the paper's order, on each valve alone, on a valve bench
//! ([`ValveBench`]: the amplifier's test function, one test from rest on one valve; the
//! simulated valves of [`SimulatedValveBench`], or a plant behind the I/O link). Every reading
//! below is one bench test: the rest reading after [`SETTLE_S`] at zero command, a step, or a
//! sine.
//!
//! 1. **Offsets** under a constant zero command: the pilot offset nulls the spool-loop error
//!    (`pilot_offset -= K_d (x_m - main_offset)`: in steady state the pilot integrator forces
//!    `K_d (main_offset - x_m) + pilot_offset + b_p = 0`, so one correction gives
//!    `pilot_offset = -b_p` exactly), then the main offset nulls the hydraulic opening
//!    (`main_offset -= opening`).
//! 2. **Gains** `(K_d, K_v, K_ff)` by Nelder-Mead on the RMS difference between the measured
//!    step response (opening, amplitude [`ValveTuningSettings::step_amplitude`]) and the target
//!    second-order response `w_n^2/(s^2 + 2 zeta w_n s + w_n^2)` (default 125 Hz, zeta = 0.7, as
//!    `ValveTuning::tuned` for the nominal valve). Starting point: the valve's current gains.
//! 3. Offsets again (they do not depend on the gains, this only confirms them).
//!
//! **Bandwidth** is measured, not computed: stepped sines of amplitude
//! [`ValveTuningSettings::sine_amplitude`] (small enough that neither the pilot nor the spool
//! rate saturates), gain from a single-bin DFT over whole periods after settling, relative to the
//! gain at [`REFERENCE_FREQUENCY_HZ`]; the first -3 dB crossing is bracketed on a 5 % grid and
//! refined by bisection.

use crate::control::param_error::{ControlParamError, check_positive};
use crate::hydraulics::{BENCH_SUBSTEP_S, ParamError, SimulatedValveBench, ValveParams, ValveTuning};
use crate::io::valve_bench::{BenchError, BenchRecord, BenchTest, BenchWaveform, ValveBench, ValveId};

/// Frequency at which the reference gain for the -3 dB point is taken, Hz.
pub const REFERENCE_FREQUENCY_HZ: f64 = 2.0;
/// Zero command from rest before the rest reading and the step response, s.
pub const SETTLE_S: f64 = 0.1;

/// Settings of the tuning procedure.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValveTuningSettings {
    /// Natural frequency of the common target step response, Hz.
    pub target_natural_frequency_hz: f64,
    /// Damping ratio of the target step response.
    pub target_damping: f64,
    /// Step amplitude, normalised opening (10 % of full span, as the paper's 10 % signals).
    pub step_amplitude: f64,
    /// Length of the recorded step response, s.
    pub step_duration: f64,
    /// Sampling period of the bench recordings, s.
    pub sample_period: f64,
    /// RK4 step of the simulated valve bench, s (offline; a bench behind the link integrates
    /// with its own).
    pub substep: f64,
    /// Amplitude of the stepped sines used for the bandwidth, normalised.
    pub sine_amplitude: f64,
    /// Cost evaluations allowed to Nelder-Mead.
    pub max_evaluations: usize,
}

impl Default for ValveTuningSettings {
    fn default() -> Self {
        Self {
            target_natural_frequency_hz: 125.0,
            target_damping: 0.7,
            step_amplitude: 0.1,
            step_duration: 0.03,
            sample_period: 1e-4,
            substep: BENCH_SUBSTEP_S,
            sine_amplitude: 0.05,
            max_evaluations: 300,
        }
    }
}

impl ValveTuningSettings {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        check_positive("target_natural_frequency_hz", self.target_natural_frequency_hz)?;
        check_positive("target_damping", self.target_damping)?;
        check_positive("step_amplitude", self.step_amplitude)?;
        check_positive("step_duration", self.step_duration)?;
        check_positive("sample_period", self.sample_period)?;
        check_positive("substep", self.substep)?;
        check_positive("sine_amplitude", self.sine_amplitude)?;
        if self.step_amplitude > 1.0 || self.sine_amplitude > 1.0 {
            return Err(ControlParamError::scalar(
                "step_amplitude",
                self.step_amplitude.max(self.sine_amplitude),
                "amplitudes must be <= 1 (full opening)",
            ));
        }
        if self.max_evaluations < 10 {
            return Err(ControlParamError::scalar(
                "max_evaluations",
                self.max_evaluations as f64,
                "must be >= 10",
            ));
        }
        Ok(())
    }
}

/// Errors of the tuning procedure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValveTuningError {
    /// The valve parameters or a candidate tuning were rejected by the valve model.
    #[error("valve parameters: {0}")]
    Valve(#[from] ParamError),
    /// The settings are invalid.
    #[error(transparent)]
    Settings(#[from] ControlParamError),
    /// The bench gave no result.
    #[error(transparent)]
    Bench(BenchError),
}

impl From<BenchError> for ValveTuningError {
    fn from(e: BenchError) -> Self {
        match e {
            BenchError::Tuning(p) => Self::Valve(p),
            other => Self::Bench(other),
        }
    }
}

/// What the bench measures on one valve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ValveMeasurement {
    /// Hydraulic opening under a zero command, normalised.
    pub static_offset: f64,
    /// First -3 dB frequency of the opening, Hz.
    pub bandwidth_hz: f64,
    /// 10-90 % rise time of the step response, s.
    pub rise_time: f64,
    /// Overshoot of the step response, fraction of the step.
    pub overshoot: f64,
    /// RMS difference to the target step response, fraction of the step.
    pub step_error: f64,
}

/// Result of tuning one valve.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ValveTuningReport {
    /// Bench measurement with the valve's starting tuning.
    pub before: ValveMeasurement,
    /// Bench measurement with the tuned settings.
    pub after: ValveMeasurement,
    /// The starting tuning.
    pub initial: ValveTuning,
    /// The tuned settings.
    pub tuned: ValveTuning,
    /// Nelder-Mead cost evaluations used.
    pub evaluations: usize,
}

/// Target step response `A (1 - e^{-zeta w t} (cos w_d t + zeta/sqrt(1-zeta^2) sin w_d t))`
/// (critically / over-damped forms for zeta >= 1) sampled at `k ts`, k = 1..=n.
pub fn target_step_response(settings: &ValveTuningSettings, n: usize) -> Vec<f64> {
    let w = std::f64::consts::TAU * settings.target_natural_frequency_hz;
    let z = settings.target_damping;
    let a = settings.step_amplitude;
    (1..=n)
        .map(|k| {
            let t = k as f64 * settings.sample_period;
            let y = if z < 1.0 {
                let wd = w * (1.0 - z * z).sqrt();
                1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
            } else if z == 1.0 {
                1.0 - (-w * t).exp() * (1.0 + w * t)
            } else {
                let r = (z * z - 1.0).sqrt();
                let (p1, p2) = (w * (z - r), w * (z + r));
                1.0 - (p2 * (-p1 * t).exp() - p1 * (-p2 * t).exp()) / (p2 - p1)
            };
            a * y
        })
        .collect()
}

/// Step samples of `settings`.
fn step_samples(settings: &ValveTuningSettings) -> usize {
    (settings.step_duration / settings.sample_period).round() as usize
}

/// One bench test of `valve` with `tuning`, settled for [`SETTLE_S`].
fn settled_test<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
    waveform: BenchWaveform,
    samples: usize,
) -> Result<BenchRecord, BenchError> {
    bench.run_test(&BenchTest {
        valve,
        tuning,
        sample_period: settings.sample_period,
        settle_s: SETTLE_S,
        waveform,
        samples,
    })
}

/// Static opening under zero command and the spool-loop error `x_m - main_offset`.
fn static_readings<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<(f64, f64), BenchError> {
    let r = settled_test(bench, valve, tuning, settings, BenchWaveform::Zero, 0)?;
    Ok((r.rest_opening, r.rest_loop_error))
}

/// Step response of the opening (relative to its rest value), `n` samples.
fn step_response<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
    n: usize,
) -> Result<Vec<f64>, BenchError> {
    let waveform = BenchWaveform::Step {
        amplitude: settings.step_amplitude,
    };
    let r = settled_test(bench, valve, tuning, settings, waveform, n)?;
    Ok(r.openings.iter().map(|o| o - r.rest_opening).collect())
}

/// Gain of the opening for a sine of `freq_hz` (single-bin DFT over whole periods, from rest:
/// 3 periods to settle, 4 measured).
fn sine_gain<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
    freq_hz: f64,
) -> Result<f64, BenchError> {
    let ts = settings.sample_period.min(1.0 / (40.0 * freq_hz));
    let per_period = (1.0 / (freq_hz * ts)).round().max(8.0) as usize;
    let ts = 1.0 / (freq_hz * per_period as f64);
    let settle = 3 * per_period;
    let measure = 4 * per_period;
    let record = bench.run_test(&BenchTest {
        valve,
        tuning,
        sample_period: ts,
        settle_s: 0.0,
        waveform: BenchWaveform::Sine {
            amplitude: settings.sine_amplitude,
            frequency_hz: freq_hz,
        },
        samples: settle + measure,
    })?;
    if record.openings.len() != settle + measure {
        return Err(BenchError::Link(format!(
            "a sine test of {} samples came back with {}",
            settle + measure,
            record.openings.len()
        )));
    }
    let w = std::f64::consts::TAU * freq_hz;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, o) in record.openings.iter().enumerate().skip(settle) {
        // Sample k is the opening at the end of the sample period, t = (k + 1) ts (the command
        // is held over each period at its mid-period value: no half-sample lag).
        let t = (k + 1) as f64 * ts;
        re += o * (w * t).cos();
        im += o * (w * t).sin();
    }
    Ok(2.0 * (re * re + im * im).sqrt() / measure as f64 / settings.sine_amplitude)
}

/// First -3 dB frequency of the opening of `valve` with `tuning`, Hz (measured with stepped
/// sines on the bench).
pub fn measure_bandwidth<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<f64, ValveTuningError> {
    let mut gain = |f: f64| sine_gain(bench, valve, tuning, settings, f);
    let g0 = gain(REFERENCE_FREQUENCY_HZ)?;
    let limit = g0 * std::f64::consts::FRAC_1_SQRT_2;
    let mut lo = 10.0;
    let mut hi = lo;
    while hi < 2000.0 {
        let next = hi * 1.05;
        if gain(next)? < limit {
            lo = hi;
            hi = next;
            break;
        }
        hi = next;
    }
    if hi >= 2000.0 {
        return Ok(hi);
    }
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        if gain(mid)? < limit {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

fn rise_and_overshoot(y: &[f64], amplitude: f64, ts: f64) -> (f64, f64) {
    let first = |level: f64| {
        y.iter()
            .position(|v| *v >= level * amplitude)
            .map(|k| (k + 1) as f64 * ts)
    };
    let rise = match (first(0.1), first(0.9)) {
        (Some(a), Some(b)) => b - a,
        _ => f64::INFINITY,
    };
    let peak = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (rise, (peak / amplitude - 1.0).max(0.0))
}

fn rms_difference(y: &[f64], target: &[f64], amplitude: f64) -> f64 {
    let s: f64 = y.iter().zip(target).map(|(a, b)| (a - b) * (a - b)).sum();
    (s / y.len() as f64).sqrt() / amplitude
}

/// Bench measurement of `valve` with `tuning`.
pub fn measure_valve_on<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<ValveMeasurement, ValveTuningError> {
    settings.validate()?;
    let (static_offset, _) = static_readings(bench, valve, tuning, settings)?;
    let n = step_samples(settings);
    let y = step_response(bench, valve, tuning, settings, n)?;
    let target = target_step_response(settings, n);
    let (rise_time, overshoot) = rise_and_overshoot(&y, settings.step_amplitude, settings.sample_period);
    Ok(ValveMeasurement {
        static_offset,
        bandwidth_hz: measure_bandwidth(bench, valve, tuning, settings)?,
        rise_time,
        overshoot,
        step_error: rms_difference(&y, &target, settings.step_amplitude),
    })
}

/// The bench's step response (opening minus its rest value) of `valve` with `tuning`, sampled
/// at `settings.sample_period` over `settings.step_duration` (for plots and reports).
pub fn recorded_step_response_on<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<Vec<f64>, ValveTuningError> {
    settings.validate()?;
    Ok(step_response(
        bench,
        valve,
        tuning,
        settings,
        step_samples(settings),
    )?)
}

/// Step 1 and 3 of the procedure: null the offsets of `tuning` on `valve`.
pub fn null_offsets_on<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    mut tuning: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<ValveTuning, ValveTuningError> {
    let (_, loop_error) = static_readings(bench, valve, tuning, settings)?;
    tuning.pilot_offset -= tuning.displacement_gain * loop_error;
    tuning.validate().map_err(|e| e.within("tuning"))?;
    let (opening, _) = static_readings(bench, valve, tuning, settings)?;
    tuning.main_offset -= opening;
    tuning.validate()?;
    Ok(tuning)
}

/// Gains are searched in scaled coordinates `[K_d, K_v / 1e-4 s, K_ff / 1e-4 s]`.
const GAIN_SCALE: [f64; 3] = [1.0, 1e-4, 1e-4];

fn with_gains(tuning: ValveTuning, x: &[f64; 3]) -> ValveTuning {
    ValveTuning {
        displacement_gain: x[0] * GAIN_SCALE[0],
        velocity_gain: x[1] * GAIN_SCALE[1],
        feedforward_gain: x[2] * GAIN_SCALE[2],
        ..tuning
    }
}

/// Tune `valve` on `bench` (all three steps) from the tuning `initial`.
pub fn tune_valve_on<B: ValveBench + ?Sized>(
    bench: &mut B,
    valve: ValveId,
    initial: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<ValveTuningReport, ValveTuningError> {
    settings.validate()?;
    initial.validate().map_err(|e| e.within("tuning"))?;
    bench.check_valve(valve)?;
    let before = measure_valve_on(bench, valve, initial, settings)?;
    let offsets = null_offsets_on(bench, valve, initial, settings)?;

    let n = step_samples(settings);
    let target = target_step_response(settings, n);
    // A candidate the valve rejects costs infinity; a bench that fails ends the search (the
    // remaining evaluations cost nothing) and the tuning with its error.
    let mut failure: Option<BenchError> = None;
    let mut cost = |x: &[f64; 3]| -> f64 {
        if failure.is_some() || x.iter().any(|v| !v.is_finite()) || x[0] <= 1e-3 {
            return f64::INFINITY;
        }
        let candidate = with_gains(offsets, x);
        if candidate.validate().is_err() {
            return f64::INFINITY;
        }
        match step_response(bench, valve, candidate, settings, n) {
            Ok(y) => rms_difference(&y, &target, settings.step_amplitude),
            Err(BenchError::Tuning(_)) => f64::INFINITY,
            Err(e) => {
                failure = Some(e);
                f64::INFINITY
            }
        }
    };
    let x0 = [
        initial.displacement_gain / GAIN_SCALE[0],
        initial.velocity_gain / GAIN_SCALE[1],
        initial.feedforward_gain / GAIN_SCALE[2],
    ];
    let mut cost_slice = |x: &[f64]| cost(&[x[0], x[1], x[2]]);
    let (best, evaluations) = crate::dsp::nelder_mead::minimize(
        &mut cost_slice,
        &x0,
        &[0.3, 0.5, 0.5],
        settings.max_evaluations,
        1e-9,
    );
    if let Some(e) = failure {
        return Err(e.into());
    }
    let best = [best[0], best[1], best[2]];
    let tuned = null_offsets_on(bench, valve, with_gains(offsets, &best), settings)?;
    let after = measure_valve_on(bench, valve, tuned, settings)?;
    Ok(ValveTuningReport {
        before,
        after,
        initial,
        tuned,
        evaluations,
    })
}

/// The valve `params` alone on a simulated bench (table 0, actuator 0).
fn one_valve_bench(params: &ValveParams, substep: f64) -> Result<(SimulatedValveBench, ValveId), ParamError> {
    params.validate()?;
    let bench = SimulatedValveBench::single(*params, substep)?;
    Ok((
        bench,
        ValveId {
            table: 0,
            actuator: 0,
        },
    ))
}

/// Bench measurement of the simulated valve `params` with the given tuning.
pub fn measure_valve(
    params: &ValveParams,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<ValveMeasurement, ValveTuningError> {
    let (mut bench, valve) = one_valve_bench(params, settings.substep)?;
    measure_valve_on(&mut bench, valve, tuning, settings)
}

/// [`recorded_step_response_on`] on the simulated valve `params`.
pub fn recorded_step_response(
    params: &ValveParams,
    tuning: ValveTuning,
    settings: &ValveTuningSettings,
) -> Result<Vec<f64>, ValveTuningError> {
    let (mut bench, valve) = one_valve_bench(params, settings.substep)?;
    recorded_step_response_on(&mut bench, valve, tuning, settings)
}

/// [`null_offsets_on`] on the simulated valve `params` (RK4 step `substep`, the default
/// settings' sample period).
pub fn null_offsets(
    params: &ValveParams,
    tuning: ValveTuning,
    substep: f64,
) -> Result<ValveTuning, ValveTuningError> {
    let settings = ValveTuningSettings {
        substep,
        ..ValveTuningSettings::default()
    };
    let (mut bench, valve) = one_valve_bench(params, substep)?;
    null_offsets_on(&mut bench, valve, tuning, &settings)
}

/// Tune the simulated valve `params` (all three steps) from its current tuning `params.tuning`.
pub fn tune_valve(
    params: &ValveParams,
    settings: &ValveTuningSettings,
) -> Result<ValveTuningReport, ValveTuningError> {
    settings.validate()?;
    let (mut bench, valve) = one_valve_bench(params, settings.substep)?;
    tune_valve_on(&mut bench, valve, params.tuning, settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> ValveTuningSettings {
        ValveTuningSettings::default()
    }

    #[test]
    fn measured_bandwidth_agrees_with_the_valve_transfer_function() {
        // Independent path: the valve module's closed-form small-signal response
        // (ValveParams::bandwidth_hz) vs our stepped-sine measurement on the simulated valve.
        for tuning in [ValveTuning::untuned(), ValveTuning::tuned()] {
            let mut p = ValveParams::vertical();
            p.tuning = tuning;
            let (mut bench, valve) = one_valve_bench(&p, 2.5e-5).unwrap();
            let measured = measure_bandwidth(&mut bench, valve, p.tuning, &settings()).unwrap();
            let analytic = p.bandwidth_hz();
            assert!(
                (measured - analytic).abs() < 0.02 * analytic,
                "{measured} vs {analytic}"
            );
        }
    }

    #[test]
    fn offsets_are_nulled_to_the_closed_form_values() {
        // Steady state: pilot_offset = -b_p, main_offset = -b_m (module doc).
        let mut p = ValveParams::horizontal();
        p.pilot_null_bias = 0.004;
        p.main_null_bias = -0.002;
        p.tuning = ValveTuning::untuned();
        let t = null_offsets(&p, p.tuning, 2.5e-5).unwrap();
        assert!((t.pilot_offset + 0.004).abs() < 1e-6, "{t:?}");
        assert!((t.main_offset - 0.002).abs() < 1e-6, "{t:?}");
        let m = measure_valve(&p, t, &settings()).unwrap();
        assert!(m.static_offset.abs() < 1e-6);
    }

    #[test]
    fn target_step_response_closed_form_values() {
        // zeta = 0.7: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 4.60 %, settles at A.
        let s = settings();
        let y = target_step_response(&s, 300);
        let peak = y.iter().cloned().fold(0.0, f64::max);
        assert!((peak / s.step_amplitude - 1.0460).abs() < 2e-3, "{peak}");
        assert!((y[299] / s.step_amplitude - 1.0).abs() < 1e-3);
    }

    #[test]
    fn two_different_valves_end_with_the_same_response_above_100_hz() {
        // Valves 10 % apart in pilot lag and 5 % in spool rate, with null biases, from the
        // factory tuning (about 60 Hz). After tuning both must match the target step (the
        // model is exactly second order without feed-forward, so the optimum is the closed form
        // ValveTuning::from_second_order with K_ff = 0).
        let mut fast = ValveParams::vertical();
        fast.pilot_time_constant = 0.9e-3;
        fast.main_spool_rate = 630.0;
        fast.pilot_null_bias = 0.003;
        fast.main_null_bias = 0.001;
        fast.tuning = ValveTuning::untuned();
        let mut slow = fast;
        slow.pilot_time_constant = 1.1e-3;
        slow.main_spool_rate = 570.0;
        slow.pilot_null_bias = -0.002;
        let s = settings();
        let mut bandwidths = vec![];
        for p in [fast, slow] {
            let r = tune_valve(&p, &s).unwrap();
            assert!(r.before.bandwidth_hz < 70.0, "before {:?}", r.before);
            assert!(r.after.bandwidth_hz > 100.0, "after {:?}", r.after);
            assert!(r.after.step_error < 0.01, "after {:?}", r.after);
            assert!(r.after.static_offset.abs() < 1e-5);
            let w = std::f64::consts::TAU * s.target_natural_frequency_hz;
            let exact = ValveTuning::from_second_order(&p, w, s.target_damping, 0.0);
            assert!(
                (r.tuned.displacement_gain / exact.displacement_gain - 1.0).abs() < 0.05,
                "{:?} vs {:?}",
                r.tuned,
                exact
            );
            bandwidths.push(r.after.bandwidth_hz);
        }
        assert!(
            (bandwidths[0] / bandwidths[1] - 1.0).abs() < 0.03,
            "{bandwidths:?}"
        );
    }
}
