//! Building a scenario's reference (one [`DofState`] per controller period) from its signal
//! specifications. Units are converted here: mm and mrad in, m and rad out.

use crate::control::dof_state::DofState;
use crate::signals::chirp::Chirp;
use crate::signals::drive::{Axis, DriveParams, Scaling, generate_drive};
use crate::signals::random::BandLimitedRandom;
use crate::signals::record::Record;
use crate::signals::sine::Sine;
use crate::signals::step::Step;
use crate::signals::trajectory::Trajectory;
use crate::types::{Dof, DofVec};

use super::scenario::SignalSpec;

/// Errors building a reference, naming the DOF and the reason.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error("reference.{dof}: {reason}")]
    Signal { dof: &'static str, reason: String },
}

fn err(dof: Dof, reason: impl ToString) -> ReferenceError {
    ReferenceError::Signal {
        dof: dof.name(),
        reason: reason.to_string(),
    }
}

/// Upsample a record to step `dt` by linear interpolation (records come at 5-20 ms, the
/// controller runs at 1 ms).
pub fn resample(values: &[f64], from_dt: f64, dt: f64) -> Vec<f64> {
    if values.is_empty() {
        return Vec::new();
    }
    let duration = (values.len() - 1) as f64 * from_dt;
    let n = (duration / dt).floor() as usize + 1;
    (0..n)
        .map(|k| {
            let x = k as f64 * dt / from_dt;
            let i = (x.floor() as usize).min(values.len() - 1);
            let frac = x - i as f64;
            let next = values[(i + 1).min(values.len() - 1)];
            values[i] + frac * (next - values[i])
        })
        .collect()
}

/// The displacement drive of a record for one DOF at step `dt` (see [`generate_drive`]); a
/// record that would make more than [`crate::limits::MAX_SAMPLES`] samples at `dt` is refused.
/// The drive covers the whole record (and its pads), whatever the run's length.
pub fn record_drive(
    dof: Dof,
    record: &Record,
    scale: Option<f64>,
    target_pga_g: Option<f64>,
    highpass_hz: f64,
    dt: f64,
) -> Result<Trajectory, ReferenceError> {
    let axis = match dof {
        Dof::X => Axis::X,
        Dof::Y => Axis::Y,
        Dof::Z => Axis::Z,
        _ => return Err(err(dof, "records drive translations only (x, y, z)")),
    };
    let duration = record.duration();
    if crate::limits::sample_count(duration, dt).is_none_or(|n| n >= crate::limits::MAX_SAMPLES) {
        return Err(err(
            dof,
            format!(
                "the record's {} s at {} s per period make more than {} samples",
                crate::limits::num(duration),
                crate::limits::num(dt),
                crate::limits::MAX_SAMPLES
            ),
        ));
    }
    let accel = resample(&record.accel_ms2(), record.dt, dt);
    let mut params = DriveParams::paper_defaults(axis);
    params.highpass_hz = highpass_hz;
    params.scaling = match (scale, target_pga_g) {
        (_, Some(g)) => Scaling::TargetPga(crate::units::g_to_ms2(g)),
        (Some(k), None) => Scaling::Factor(k),
        (None, None) => Scaling::Factor(1.0),
    };
    let drive = generate_drive(&accel, dt, &params).map_err(|e| err(dof, e))?;
    Ok(drive.trajectory)
}

/// One DOF's trajectory of `n` samples at `dt` for a signal (amplitudes in mm or mrad).
/// `record` supplies the loaded record of a `signal = "record"` entry.
pub fn signal_trajectory(
    dof: Dof,
    spec: &SignalSpec,
    n: usize,
    dt: f64,
    default_seed: u64,
    record: Option<&Record>,
) -> Result<Trajectory, ReferenceError> {
    let unit = 1e-3; // mm -> m, mrad -> rad
    let mut traj = match *spec {
        SignalSpec::Sine {
            amplitude,
            freq_hz,
            phase_deg,
            fade_s,
        } => Sine {
            amplitude: amplitude * unit,
            freq_hz,
            phase: phase_deg.to_radians(),
            offset: 0.0,
            fade_s,
        }
        .trajectory(n, dt)
        .map_err(|e| err(dof, e))?,
        SignalSpec::Random {
            peak,
            f1_hz,
            f2_hz,
            seed,
            fade_s,
        } => BandLimitedRandom {
            f1: f1_hz,
            f2: f2_hz,
            peak: peak * unit,
            seed: seed.unwrap_or(default_seed),
            fade_s,
        }
        .trajectory(n, dt)
        .map_err(|e| err(dof, e))?,
        SignalSpec::Step {
            amplitude,
            t0_s,
            ramp_s,
        } => Step {
            amplitude: amplitude * unit,
            t0: t0_s,
            ramp_s,
        }
        .trajectory(n, dt)
        .map_err(|e| err(dof, e))?,
        SignalSpec::Chirp {
            amplitude,
            f0_hz,
            f1_hz,
            log,
        } => Chirp {
            f0: f0_hz,
            f1: f1_hz,
            duration: (n - 1) as f64 * dt,
            amplitude: amplitude * unit,
            log,
        }
        .trajectory(n, dt)
        .map_err(|e| err(dof, e))?,
        SignalSpec::Record {
            scale,
            target_pga_g,
            highpass_hz,
            ..
        } => {
            let record = record.ok_or_else(|| err(dof, "record not loaded"))?;
            record_drive(dof, record, scale, target_pga_g, highpass_hz, dt)?
        }
    };
    // Hold the last value (at rest) when a signal is shorter than the run; cut when longer.
    let last = |v: &Vec<f64>| v.last().copied().unwrap_or(0.0);
    let (p, _, _) = (last(&traj.pos), 0.0, 0.0);
    traj.pos.resize(n, p);
    traj.vel.resize(n, 0.0);
    traj.acc.resize(n, 0.0);
    Ok(traj)
}

/// Assemble per-DOF trajectories into one [`DofState`] per sample (DOFs not given stay at 0).
pub fn assemble(n: usize, trajectories: &[(Dof, Trajectory)]) -> Vec<DofState> {
    (0..n)
        .map(|k| {
            let mut s = DofState::at_rest(DofVec::zeros());
            for (dof, t) in trajectories {
                let j = dof.index();
                s.pos[j] = t.pos[k];
                s.vel[j] = t.vel[k];
                s.acc[j] = t.acc[k];
            }
            s
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_a_ramp_is_exact() {
        // Linear interpolation reproduces a linear function exactly.
        let v: Vec<f64> = (0..11).map(|i| i as f64 * 0.5).collect();
        let r = resample(&v, 0.02, 0.001);
        assert_eq!(r.len(), 201);
        for (k, x) in r.iter().enumerate() {
            assert!((x - k as f64 * 0.001 / 0.02 * 0.5).abs() < 1e-12);
        }
    }

    #[test]
    fn a_sine_in_mm_becomes_metres_with_analytic_derivatives() {
        let spec = SignalSpec::Sine {
            amplitude: 2.0,
            freq_hz: 12.0,
            phase_deg: 0.0,
            fade_s: 0.0,
        };
        let t = signal_trajectory(Dof::Z, &spec, 1000, 1e-3, 1, None).unwrap();
        let w = 2.0 * std::f64::consts::PI * 12.0;
        let k = 321;
        let time = k as f64 * 1e-3;
        assert!((t.pos[k] - 2e-3 * (w * time).sin()).abs() < 1e-12);
        assert!((t.vel[k] - 2e-3 * w * (w * time).cos()).abs() < 1e-9);
        let states = assemble(1000, &[(Dof::Z, t)]);
        assert_eq!(states[k].pos[0], 0.0);
        assert!((states[k].pos[2] - 2e-3 * (w * time).sin()).abs() < 1e-12);
    }

    #[test]
    fn a_rotation_cannot_play_a_record() {
        let rec = Record::try_new("r", 0.01, vec![0.0, 0.1, 0.0, -0.1, 0.0]).unwrap();
        let spec = SignalSpec::Record {
            file: "r".into(),
            scale: None,
            target_pga_g: None,
            highpass_hz: 0.1,
        };
        let e = signal_trajectory(Dof::Rx, &spec, 10, 1e-3, 1, Some(&rec)).unwrap_err();
        assert!(e.to_string().contains("reference.rx"), "{e}");
    }
}
