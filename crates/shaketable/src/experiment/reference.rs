//! Building a scenario's reference (one [`DofState`] per controller period) from its signal
//! specifications. Units are converted here: mm and mrad in, m and rad out.

use crate::control::dof_state::DofState;
use crate::control::reference_samples::{ReferenceSamples, ReferenceSamplesError};
use crate::dsp::resample::resample_band_limited;
use crate::signals::chirp::Chirp;
use crate::signals::drive::{Axis, DriveParams, Scaling, TableLimits, generate_drive};
use crate::signals::random::BandLimitedRandom;
use crate::signals::record::Record;
use crate::signals::sine::Sine;
use crate::signals::step::Step;
use crate::signals::trajectory::Trajectory;
use crate::types::{Dof, DofVec};

use super::drive_check::{self, DriveLimitError, DriveLimits, Limit};
use super::scenario::{Resample, ScenarioSpec, SignalSpec};

/// Errors building a reference, naming the DOF and the reason.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error("reference.{dof}: {reason}")]
    Signal { dof: &'static str, reason: String },
    #[error("reference: {0}")]
    Samples(#[from] ReferenceSamplesError),
    /// A drive over a table limit, refused before anything moves.
    #[error("{fields}: {error}: {hint}")]
    Limit {
        /// The reference fields (and their files) playing on the axis over the limit.
        fields: String,
        error: Box<DriveLimitError>,
        /// What to change.
        hint: String,
    },
}

fn err(dof: Dof, reason: impl ToString) -> ReferenceError {
    ReferenceError::Signal {
        dof: dof.name(),
        reason: reason.to_string(),
    }
}

/// A file a `signal = "record"` or `signal = "drive"` reference plays, as read.
#[derive(Debug, Clone, PartialEq)]
pub enum SignalSource {
    /// An acceleration record.
    Record(Record),
    /// A drive CSV (t, pos, vel, acc), its step the file's.
    Drive(Trajectory),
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

/// Resample by `how`: [`resample`] (linear) or [`resample_band_limited`].
pub fn resample_with(values: &[f64], from_dt: f64, dt: f64, how: Resample) -> Vec<f64> {
    match how {
        Resample::Linear => resample(values, from_dt, dt),
        Resample::BandLimited => resample_band_limited(values, from_dt, dt),
    }
}

/// The part of `record` from `start_s` to `end_s` (record time, s; the nearest samples:
/// `i0 = round(start_s / dt)`, `i1 = round(end_s / dt)`, both kept, so the window holds
/// `i1 - i0 + 1` samples and lasts `(i1 - i0) dt`). `None` keeps that end. A window outside the
/// record, or of fewer than 2 samples, is an error naming the field.
pub fn record_window(record: &Record, start_s: Option<f64>, end_s: Option<f64>) -> Result<Record, String> {
    let last = record.len().saturating_sub(1);
    let index = |t: f64| (t / record.dt).round();
    let i0 = start_s.map_or(0.0, index);
    let i1 = end_s.map_or(last as f64, index);
    if start_s.is_some() && i0 >= last as f64 {
        return Err(format!(
            "start_s = {} s is not before the record's end ({} s)",
            crate::limits::num(start_s.unwrap_or(0.0)),
            crate::limits::num(record.duration())
        ));
    }
    if end_s.is_some() && i1 > last as f64 {
        return Err(format!(
            "end_s = {} s is after the record's end ({} s)",
            crate::limits::num(end_s.unwrap_or(0.0)),
            crate::limits::num(record.duration())
        ));
    }
    if i1 < i0 + 1.0 {
        return Err(format!(
            "the window start_s..end_s holds {} sample(s) of the record: at least 2 are needed",
            (i1 - i0 + 1.0).max(0.0)
        ));
    }
    let (i0, i1) = (i0 as usize, i1 as usize);
    Ok(Record {
        name: record.name.clone(),
        dt: record.dt,
        accel_g: record.accel_g[i0..=i1].to_vec(),
    })
}

/// Samples of the drive of a `signal = "record"` at controller period `dt` (the window
/// resampled, plus the pads), for memory checks before it is made; `None` when not a finite
/// count.
pub fn record_drive_samples(record: &Record, spec: &SignalSpec, dt: f64) -> Option<f64> {
    let SignalSpec::Record {
        pad_s,
        start_s,
        end_s,
        ..
    } = spec
    else {
        return None;
    };
    let t0 = start_s.unwrap_or(0.0).max(0.0);
    let t1 = end_s.unwrap_or(record.duration()).min(record.duration());
    let n = ((t1 - t0).max(0.0) + 2.0 * pad_s) / dt + 1.0;
    n.is_finite().then_some(n)
}

/// The displacement drive of a record for one DOF at step `dt`, the `drive` command's
/// processing ([`generate_drive`]) with the scenario's options; a record that would make more
/// than [`crate::limits::MAX_SAMPLES`] samples at `dt` is refused. No limit is checked here
/// ([`build_reference`] checks the assembled reference); returns the drive and the scale applied
/// to the record (from `scale` or `target_pga_g`).
pub fn record_drive(
    dof: Dof,
    record: &Record,
    spec: &SignalSpec,
    dt: f64,
) -> Result<(Trajectory, f64), ReferenceError> {
    let SignalSpec::Record {
        scale,
        target_pga_g,
        highpass_hz,
        pad_s,
        taper_s,
        start_s,
        end_s,
        resample: how,
        ..
    } = *spec
    else {
        return Err(err(dof, "not a record signal"));
    };
    let axis = match dof {
        Dof::X => Axis::X,
        Dof::Y => Axis::Y,
        Dof::Z => Axis::Z,
        _ => return Err(err(dof, "records drive translations only (x, y, z)")),
    };
    let windowed = record_window(record, start_s, end_s).map_err(|e| err(dof, e))?;
    let record = &windowed;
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
    let accel = resample_with(&record.accel_ms2(), record.dt, dt, how);
    let mut params = DriveParams::paper_defaults(axis);
    params.highpass_hz = highpass_hz;
    params.pad_s = pad_s;
    params.taper_s = taper_s;
    // The limits are checked on the whole reference (drive_check), with the scenario's plant.
    params.limits = TableLimits {
        stroke_m: f64::MAX,
        velocity_m_s: f64::MAX,
        accel_m_s2: f64::MAX,
    };
    params.scaling = match (scale, target_pga_g) {
        (_, Some(g)) => Scaling::TargetPga(crate::units::g_to_ms2(g)),
        (Some(k), None) => Scaling::Factor(k),
        (None, None) => Scaling::Factor(1.0),
    };
    let drive = generate_drive(&accel, dt, &params).map_err(|e| err(dof, e))?;
    Ok((drive.trajectory, drive.report.scale))
}

/// A drive CSV's trajectory at step `dt`: as read when its step is `dt` (to 1e-9), else its
/// position, velocity and acceleration each resampled by `how`.
pub fn drive_at(drive: &Trajectory, dt: f64, how: Resample) -> Trajectory {
    if (drive.dt - dt).abs() <= 1e-9 * dt {
        return Trajectory { dt, ..drive.clone() };
    }
    Trajectory {
        dt,
        pos: resample_with(&drive.pos, drive.dt, dt, how),
        vel: resample_with(&drive.vel, drive.dt, dt, how),
        acc: resample_with(&drive.acc, drive.dt, dt, how),
    }
}

/// One DOF's trajectory of `n` samples at `dt` for a signal (amplitudes in mm or mrad; drives
/// in m). `source` supplies the loaded file of a `signal = "record"` or `"drive"` entry. No
/// table limit is checked here (see [`build_reference`]).
pub fn signal_trajectory(
    dof: Dof,
    spec: &SignalSpec,
    n: usize,
    dt: f64,
    default_seed: u64,
    source: Option<&SignalSource>,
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
        SignalSpec::Record { .. } => {
            let Some(SignalSource::Record(record)) = source else {
                return Err(err(dof, "record not loaded"));
            };
            record_drive(dof, record, spec, dt)?.0
        }
        SignalSpec::Drive { resample: how, .. } => {
            if dof.index() >= 3 {
                return Err(err(dof, "drives play translations only (x, y, z)"));
            }
            let Some(SignalSource::Drive(drive)) = source else {
                return Err(err(dof, "drive not loaded"));
            };
            // Only what the run plays, and the resampling kernel's reach beyond it.
            let reach = crate::dsp::resample::HALF_WIDTH as f64 * (dt / drive.dt).max(1.0) + 2.0;
            let keep = (((n.saturating_sub(1)) as f64 * dt / drive.dt).ceil() + reach).min(drive.len() as f64)
                as usize;
            let cut = Trajectory {
                dt: drive.dt,
                pos: drive.pos[..keep].to_vec(),
                vel: drive.vel[..keep].to_vec(),
                acc: drive.acc[..keep].to_vec(),
            };
            drive_at(&cut, dt, how)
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

/// The factor a record's `scale` or `target_pga_g` applies to its acceleration (that of
/// [`generate_drive`]: `target / PGA` of the played window, in m/s^2).
fn record_scale(record: &Record, spec: &SignalSpec) -> f64 {
    let SignalSpec::Record {
        scale,
        target_pga_g,
        start_s,
        end_s,
        ..
    } = *spec
    else {
        return 1.0;
    };
    match (scale, target_pga_g) {
        (_, Some(g)) => record_window(record, start_s, end_s)
            .map(|w| g / w.pga_g())
            .unwrap_or(1.0),
        (Some(k), None) => k,
        (None, None) => 1.0,
    }
}

/// A scenario's reference, checked against the table.
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltReference {
    /// One DOF state a controller period, stored by driven DOF.
    pub reference: ReferenceSamples,
    /// The scale `fit = true` applied to each fitted record (1 when it fitted as it was), by DOF.
    pub fit_scales: Vec<(Dof, f64)>,
    /// What was done to fit, for the user (one line each).
    pub notes: Vec<String>,
}

fn field_of(dof: Dof, spec: &SignalSpec) -> String {
    match spec {
        SignalSpec::Record { file, .. } | SignalSpec::Drive { file, .. } => {
            format!("reference.{} (file {})", dof.name(), crate::limits::clip(file))
        }
        _ => format!("reference.{}", dof.name()),
    }
}

fn hint_of(spec: &SignalSpec) -> &'static str {
    match spec {
        SignalSpec::Record { .. } => {
            "lower the record's `scale` or `target_pga_g`, or set `fit = true` to scale it down to the limit"
        }
        SignalSpec::Drive { .. } => {
            "make the drive within the table's limits (`shaketable drive --fit`, with --axis and the limits of this table)"
        }
        _ => "lower the signal's amplitude",
    }
}

/// The reference of a scenario: `n` samples at `dt`, each DOF's signal built by
/// [`signal_trajectory`] (`sources` holds the files of record and drive references, by DOF).
/// A record with `fit = true` is scaled down, alone, to the binding limit among `limits`
/// ([`drive_check::fit_scale`]). When any reference plays a record or a drive, the translations
/// are then checked together against `limits` ([`drive_check::check`]: stroke, velocity,
/// acceleration, valve flow, pump and accumulator): a drive over a limit is refused here,
/// before anything moves, naming the limit, the axis, the time, the field and its file.
pub fn build_reference(
    spec: &ScenarioSpec,
    n: usize,
    dt: f64,
    sources: &[(Dof, SignalSource)],
    limits: &DriveLimits,
) -> Result<BuiltReference, ReferenceError> {
    let mut trajectories = Vec::new();
    let mut fit_scales = Vec::new();
    let mut notes = Vec::new();
    let refs = spec.references();
    for (dof, signal) in &refs {
        let source = sources.iter().find(|(d, _)| d == dof).map(|(_, s)| s);
        let mut t = signal_trajectory(*dof, signal, n, dt, spec.seed, source)?;
        let record_scale = match (signal, source) {
            (SignalSpec::Record { fit: true, .. }, Some(SignalSource::Record(r))) => record_scale(r, signal),
            _ => 1.0,
        };
        if let SignalSpec::Record {
            fit: true,
            fit_fraction,
            ..
        } = *signal
            && dof.index() < 3
        {
            // Fit to fit_fraction f of the limits: if k fits the drive t / f exactly to a
            // limit (k t / f at it), k t is at f times it. The supply is not linear in the
            // scale (the pump's flow is subtracted): it is fitted to at most its volume.
            let mut probe = t.clone();
            probe.scale(1.0 / fit_fraction);
            let (k, binding) = drive_check::fit_scale(&[(dof.index(), &probe)], limits);
            if let Some(limit) = binding {
                t.scale(k);
                notes.push(format!(
                    "{}: fit = true: the drive is scaled by {:.6} to {} % of the table's {limit} limit (the record by {:.6} x {:.6} = {:.6}){}",
                    field_of(*dof, signal),
                    k,
                    100.0 * fit_fraction,
                    record_scale,
                    k,
                    record_scale * k,
                    if limit == Limit::Accumulator {
                        " (this axis alone)"
                    } else {
                        ""
                    }
                ));
            }
            fit_scales.push((*dof, k));
        }
        trajectories.push((*dof, t));
    }
    let plays_files = refs
        .iter()
        .any(|(_, s)| matches!(s, SignalSpec::Record { .. } | SignalSpec::Drive { .. }));
    if plays_files {
        let axes: Vec<(usize, &Trajectory)> = trajectories
            .iter()
            .filter(|(d, _)| d.index() < 3)
            .map(|(d, t)| (d.index(), t))
            .collect();
        if let Err(error) = drive_check::check(&axes, limits) {
            let DriveLimitError::Exceeded(x) = &error;
            let on: Vec<&(Dof, SignalSpec)> = refs
                .iter()
                .filter(|(d, _)| d.index() < 3 && (x.limit == Limit::Accumulator || d.name() == x.axis))
                .collect();
            let fields: Vec<String> = on.iter().map(|(d, s)| field_of(*d, s)).collect();
            let hint = on
                .iter()
                .map(|(_, s)| hint_of(s))
                .find(|h| !h.starts_with("lower the signal"))
                .unwrap_or("lower the signal's amplitude");
            return Err(ReferenceError::Limit {
                fields: fields.join(", "),
                error: Box::new(error),
                hint: hint.to_string(),
            });
        }
    }
    // The trajectories are the driven DOFs' columns: moved in, never assembled into states.
    let reference = ReferenceSamples::from_columns(
        n,
        trajectories
            .into_iter()
            .map(|(dof, t)| (dof.index(), t.pos, t.vel, t.acc)),
    )?;
    Ok(BuiltReference {
        reference,
        fit_scales,
        notes,
    })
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

    /// A `signal = "record"` with the defaults, edited by `edit`.
    fn record_spec(edit: impl FnOnce(&mut SignalSpec)) -> SignalSpec {
        let mut s: SignalSpec = toml::from_str("signal = \"record\"\nfile = \"r\"\n").unwrap();
        edit(&mut s);
        s
    }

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
        let spec = record_spec(|_| {});
        let src = SignalSource::Record(rec);
        let e = signal_trajectory(Dof::Rx, &spec, 10, 1e-3, 1, Some(&src)).unwrap_err();
        assert!(e.to_string().contains("reference.rx"), "{e}");
    }

    fn elcentro() -> Record {
        crate::signals::record::parse_record(
            include_str!("../../tests/data/elcentro.dat"),
            "elcentro.dat",
            None,
        )
        .unwrap()
    }

    /// A 4 s record at 10 ms: a 2 Hz sine of 0.05 g (the shape of a real record does not
    /// matter for the lengths and envelopes tested).
    fn burst() -> Record {
        let a = (0..401)
            .map(|k| 0.05 * (2.0 * std::f64::consts::PI * 2.0 * k as f64 * 0.01).sin())
            .collect();
        Record::try_new("burst", 0.01, a).unwrap()
    }

    fn drive_of(rec: &Record, edit: impl FnOnce(&mut SignalSpec)) -> Trajectory {
        record_drive(Dof::Z, rec, &record_spec(edit), 1e-3).unwrap().0
    }

    fn set(s: &mut SignalSpec, pad: f64, taper: f64, window: (Option<f64>, Option<f64>)) {
        if let SignalSpec::Record {
            pad_s,
            taper_s,
            start_s,
            end_s,
            ..
        } = s
        {
            *pad_s = pad;
            *taper_s = taper;
            *start_s = window.0;
            *end_s = window.1;
        }
    }

    #[test]
    fn a_padded_record_is_longer_by_its_pads_and_rests_on_them() {
        // Closed form: 4 s at 10 ms resampled to 1 ms is 4001 samples; pads of 2 s add
        // 2 x 2000, and the record's motion starts at t = pad_s. The pads are exact zeros of
        // acceleration before the processing; after it they carry only the zero-phase
        // high-pass's transients (which is why the pads are kept, Boore 2005): for a burst that
        // ends at rest, within 1 % of the drive's peak, and the drive starts
        // and ends at exactly 0.
        let hann: Vec<f64> = (0..401)
            .map(|k| {
                let t = k as f64 * 0.01;
                let env = (std::f64::consts::PI * t / 4.0).sin().powi(2);
                0.05 * env * (2.0 * std::f64::consts::PI * 2.0 * t).sin()
            })
            .collect();
        let rec = Record::try_new("hann burst", 0.01, hann).unwrap();
        let bare = drive_of(&rec, |s| set(s, 0.0, 0.0, (None, None)));
        assert_eq!(bare.len(), 4001);
        let padded = drive_of(&rec, |s| set(s, 2.0, 1.0, (None, None)));
        assert_eq!(padded.len(), 4001 + 2 * 2000);
        assert_eq!(padded.pos[0], 0.0);
        assert!(padded.pos[padded.len() - 1].abs() < 1e-15);
        let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let all = peak(&padded.pos);
        let leading = peak(&padded.pos[..2000]);
        let trailing = peak(&padded.pos[6001..]);
        assert!(
            leading < 0.01 * all && trailing < 0.01 * all,
            "{leading} {trailing} vs {all}"
        );
        assert_eq!(peak(&padded.pos[2000..=6000]), all);
    }

    #[test]
    fn a_taper_has_the_cosine_shape() {
        // Closed form: with no pads, the tapered drive is the untapered one times
        // (1 - cos(pi t / T)) / 2 over the first T = 0.5 s and mirrored over the last.
        let rec = burst();
        let plain = drive_of(&rec, |s| set(s, 0.0, 0.0, (None, None)));
        let tapered = drive_of(&rec, |s| set(s, 0.0, 0.5, (None, None)));
        let last = plain.len() - 1;
        for k in (0..=500).step_by(25) {
            let w = 0.5 * (1.0 - (std::f64::consts::PI * k as f64 * 1e-3 / 0.5).cos());
            assert!((tapered.pos[k] - w * plain.pos[k]).abs() < 1e-15, "k {k}");
            assert!(
                (tapered.pos[last - k] - w * plain.pos[last - k]).abs() < 1e-15,
                "k {k}"
            );
        }
        assert_eq!(tapered.pos[1000], plain.pos[1000]);
    }

    #[test]
    fn a_window_has_its_length() {
        // Closed form: start_s = 1, end_s = 3 of a 10 ms record keeps samples 100..=300
        // (201, 2 s), 2001 samples at 1 ms; with 1 s pads 2001 + 2000.
        let rec = burst();
        let w = record_window(&rec, Some(1.0), Some(3.0)).unwrap();
        assert_eq!(w.len(), 201);
        assert_eq!(w.accel_g[0], rec.accel_g[100]);
        assert_eq!(*w.accel_g.last().unwrap(), rec.accel_g[300]);
        let d = drive_of(&rec, |s| set(s, 1.0, 0.5, (Some(1.0), Some(3.0))));
        assert_eq!(d.len(), 2001 + 2000);
        // Windows outside the record name the field.
        assert!(
            record_window(&rec, Some(4.0), None)
                .unwrap_err()
                .contains("start_s")
        );
        assert!(
            record_window(&rec, None, Some(4.5))
                .unwrap_err()
                .contains("end_s")
        );
        assert!(
            record_window(&rec, Some(1.0), Some(1.004))
                .unwrap_err()
                .contains("1 sample")
        );
    }

    fn scenario(reference: &str) -> ScenarioSpec {
        let text = format!("name = \"t\"\nduration_s = 42.0\n{reference}\n[[variant]]\nname = \"a\"\n");
        let s = ScenarioSpec::from_toml(&text).unwrap();
        s.validate().unwrap();
        s
    }

    fn paper_limits() -> DriveLimits {
        DriveLimits::new(
            &crate::plant::PlantParams::default(),
            &crate::control::interlock::InterlockParams::paper_defaults(1e-3),
        )
    }

    #[test]
    fn a_record_over_a_limit_is_refused_and_fit_lands_on_it() {
        // El Centro at scale 1 on z needs more than the 0.1 m stroke (tests/data/README.md: PGD
        // 0.214 m unfiltered).
        let sources = [(Dof::Z, SignalSource::Record(elcentro()))];
        let limits = paper_limits();
        let over = scenario("[reference.z]\nsignal = \"record\"\nfile = \"elcentro.dat\"\n");
        let e = build_reference(&over, 42_000, 1e-3, &sources, &limits)
            .unwrap_err()
            .to_string();
        for words in [
            "reference.z (file elcentro.dat)",
            "stroke limit on z at t = ",
            "the table allows 0.1000 m",
            "fit = true",
        ] {
            assert!(e.contains(words), "{words}: {e}");
        }
        assert!(!e.contains("--fit") && !e.contains("--scale"), "{e}");
        let fit = scenario("[reference.z]\nsignal = \"record\"\nfile = \"elcentro.dat\"\nfit = true\n");
        let built = build_reference(&fit, 42_000, 1e-3, &sources, &limits).unwrap();
        // fit_fraction = 0.85: 85 % of the stroke.
        let part = scenario(
            "[reference.z]\nsignal = \"record\"\nfile = \"elcentro.dat\"\nfit = true\nfit_fraction = 0.85\n",
        );
        let b = build_reference(&part, 42_000, 1e-3, &sources, &limits).unwrap();
        let peak85 = b
            .reference
            .to_states()
            .iter()
            .fold(0.0f64, |m, s| m.max(s.pos[2].abs()));
        assert!((peak85 / 0.085 - 1.0).abs() < 1e-12, "{peak85}");
        assert!((b.fit_scales[0].1 / built.fit_scales[0].1 - 0.85).abs() < 1e-12);
        // Linear resampling too (the fitted drive lands on the limit to rounding, and passes).
        let linear = scenario(
            "[reference.z]\nsignal = \"record\"\nfile = \"elcentro.dat\"\nfit = true\nresample = \"linear\"\n",
        );
        assert!(build_reference(&linear, 42_000, 1e-3, &sources, &limits).is_ok());
        let (dof, k) = built.fit_scales[0];
        assert_eq!(dof, Dof::Z);
        assert!(k < 1.0 && k > 0.1, "{k}");
        assert!(built.notes[0].contains("stroke limit"), "{:?}", built.notes);
        // Exactly at the binding limit: the peak displacement is the 0.1 m stroke.
        let peak = built
            .reference
            .to_states()
            .iter()
            .fold(0.0f64, |m, s| m.max(s.pos[2].abs()));
        assert!((peak / 0.1 - 1.0).abs() < 1e-12, "{peak}");
        let t: Vec<f64> = built.reference.to_states().iter().map(|s| s.vel[2]).collect();
        assert!(t.iter().all(|v| v.abs() <= 0.5));
    }

    #[test]
    fn a_drive_plays_as_read_and_resampled_when_its_step_differs() {
        let w = 2.0 * std::f64::consts::PI * 1.5;
        let make = |dt: f64, n: usize| Trajectory {
            dt,
            pos: (0..n).map(|k| 0.01 * (w * k as f64 * dt).sin()).collect(),
            vel: (0..n).map(|k| 0.01 * w * (w * k as f64 * dt).cos()).collect(),
            acc: (0..n)
                .map(|k| -0.01 * w * w * (w * k as f64 * dt).sin())
                .collect(),
        };
        let spec: SignalSpec = toml::from_str("signal = \"drive\"\nfile = \"d.csv\"\n").unwrap();
        let same = make(1e-3, 3000);
        let src = SignalSource::Drive(same.clone());
        let t = signal_trajectory(Dof::X, &spec, 3000, 1e-3, 1, Some(&src)).unwrap();
        assert_eq!((t.pos, t.vel, t.acc), (same.pos, same.vel, same.acc));
        // At 10 ms, played at 1 ms: the sine within 1e-3 of its amplitude, away from the ends.
        let src = SignalSource::Drive(make(0.01, 300));
        let t = signal_trajectory(Dof::Y, &spec, 2991, 1e-3, 1, Some(&src)).unwrap();
        let fine = make(1e-3, 2991);
        for k in 700..2300 {
            assert!((t.pos[k] - fine.pos[k]).abs() < 1e-5, "{k}");
            assert!((t.vel[k] - fine.vel[k]).abs() < 1e-3 * 0.01 * w, "{k}");
        }
        assert!(signal_trajectory(Dof::Rz, &spec, 10, 1e-3, 1, Some(&src)).is_err());
    }
}
