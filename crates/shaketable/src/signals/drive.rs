//! Drive generation: an acceleration record -> a displacement drive the table can play.
//!
//! ```text
//!  a_g (m/s^2) ─► scale ─► baseline: subtract LS polynomial (order p) ─► zero pads (rest)
//!  ─► double integration
//!     (central difference: d_{i+1} = 2 d_i - d_{i-1} + dt^2 a_i, from rest)
//!  ─► zero-phase Butterworth high-pass on d (order n, forward-backward) ─► cosine taper on d
//!  ─► v, a re-derived from d by central differences ─► limit check (stroke, velocity, accel)
//!     ─► refuse (error naming the limit and the excess) or scale down (`fit`)
//! ```
//!
//! The central-difference double integration is the exact inverse of the second difference used
//! to re-derive the acceleration, and the high-pass is linear and time-invariant, so away from the
//! tapers the drive's acceleration is the high-passed record itself (no loss near Nyquist).
//! Filtering the displacement rather than the acceleration removes the drift that any residual
//! baseline error integrates into.
//!
//! The report gives requested and achieved PGA/PGV/PGD (requested: the scaled record with the
//! mean removed, trapezoidal integration) and the response-spectrum error the processing costs
//! (PSA at 5 % damping over 0.03-3 s, achieved / requested).

use thiserror::Error;

use super::trajectory::{Trajectory, apply_cosine_taper};
use crate::analysis::metrics::{GroundMotionPeaks, ground_motion_peaks, motion_peaks};
use crate::analysis::spectrum::{log_spaced, response_spectrum};
use crate::dsp::filter::{BandType, Butterworth, sosfiltfilt};
use crate::units::G;

/// Table axis, for the default limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Horizontal X.
    X,
    /// Horizontal Y.
    Y,
    /// Vertical Z.
    Z,
}

/// Motion limits of one table axis (SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TableLimits {
    /// Half stroke (max |displacement|) in m.
    pub stroke_m: f64,
    /// Max |velocity| in m/s.
    pub velocity_m_s: f64,
    /// Max |acceleration| in m/s^2.
    pub accel_m_s2: f64,
}

impl TableLimits {
    /// The paper's Table 1: +-125 mm (X, Y) or +-100 mm (Z), 0.5 m/s, 2 g.
    pub fn paper(axis: Axis) -> Self {
        Self {
            stroke_m: if axis == Axis::Z { 0.100 } else { 0.125 },
            velocity_m_s: 0.5,
            accel_m_s2: 2.0 * G,
        }
    }
}

/// Longest pad (and taper) accepted, s.
pub const MAX_PAD_S: f64 = 3600.0;

/// Samples of the drive made from `record_len` samples at `dt` with pads of `pad_s`:
/// `record_len + 2 round(pad_s / dt)`, or `None` when that is not a finite count of at most
/// [`crate::limits::MAX_SAMPLES`] (what [`generate_drive`] refuses).
pub fn drive_samples(record_len: usize, dt: f64, pad_s: f64) -> Option<usize> {
    let pad = crate::limits::sample_count(pad_s, dt)?;
    let n = pad.checked_mul(2)?.checked_add(record_len)?;
    (n <= crate::limits::MAX_SAMPLES).then_some(n)
}

/// How the record is scaled before processing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// Multiply by a factor.
    Factor(f64),
    /// Scale so the record's PGA becomes this value in m/s^2.
    TargetPga(f64),
}

/// Drive generation parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DriveParams {
    /// Scaling of the record.
    pub scaling: Scaling,
    /// Order of the least-squares polynomial removed from the acceleration (0: mean, 1: linear).
    pub baseline_order: usize,
    /// High-pass corner in Hz (zero-phase Butterworth on the displacement).
    pub highpass_hz: f64,
    /// Butterworth order per pass (the zero-phase filter has twice this roll-off).
    pub highpass_order: usize,
    /// Cosine taper at both ends of the displacement, in s.
    pub taper_s: f64,
    /// Zero padding (rest) added before and after the record, in s, 0 to [`MAX_PAD_S`]: the
    /// high-pass's transients and the taper then fall in the pads instead of on the record. The
    /// drive is `2 pad_s` longer than the record and the record starts at `t = pad_s`.
    pub pad_s: f64,
    /// Table limits.
    pub limits: TableLimits,
    /// Scale the drive down to fit the limits instead of refusing.
    pub fit: bool,
    /// Damping for the spectrum-error report.
    pub spectrum_damping: f64,
}

impl DriveParams {
    /// Defaults: scale 1, linear baseline, 0.1 Hz 4th-order high-pass, 1 s taper, the paper's X
    /// limits, refuse when over, 5 % damping.
    pub fn paper_defaults(axis: Axis) -> Self {
        Self {
            scaling: Scaling::Factor(1.0),
            baseline_order: 1,
            highpass_hz: 0.1,
            highpass_order: 4,
            taper_s: 1.0,
            pad_s: 5.0,
            limits: TableLimits::paper(axis),
            fit: false,
            spectrum_damping: 0.05,
        }
    }

    /// Check every field (the error names it).
    pub fn validate(&self) -> Result<(), DriveError> {
        let bad = |field: &'static str, reason: String| Err(DriveError::InvalidParameter { field, reason });
        match self.scaling {
            Scaling::Factor(k) if !(k.is_finite() && k > 0.0) => {
                return bad("scale", format!("{k} is not a positive factor"));
            }
            Scaling::TargetPga(a) if !(a.is_finite() && a > 0.0) => {
                return bad("target_pga", format!("{a} m/s^2 is not positive"));
            }
            _ => {}
        }
        if self.baseline_order > 6 {
            return bad("baseline_order", format!("{} is above 6", self.baseline_order));
        }
        if !(self.highpass_hz.is_finite() && self.highpass_hz > 0.0) {
            return bad("highpass_hz", format!("{} Hz is not positive", self.highpass_hz));
        }
        if !(1..=8).contains(&self.highpass_order) {
            return bad(
                "highpass_order",
                format!("{} is not in 1..=8", self.highpass_order),
            );
        }
        if !(self.taper_s.is_finite() && (0.0..=MAX_PAD_S).contains(&self.taper_s)) {
            return bad(
                "taper_s",
                format!("{} s is outside 0 to {MAX_PAD_S} s", self.taper_s),
            );
        }
        if !(self.pad_s.is_finite() && (0.0..=MAX_PAD_S).contains(&self.pad_s)) {
            return bad("pad_s", format!("{} s is outside 0 to {MAX_PAD_S} s", self.pad_s));
        }
        let l = self.limits;
        for (field, v) in [
            ("limits.stroke_m", l.stroke_m),
            ("limits.velocity_m_s", l.velocity_m_s),
            ("limits.accel_m_s2", l.accel_m_s2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("{v} is not positive"));
            }
        }
        if !(self.spectrum_damping.is_finite() && (0.0..1.0).contains(&self.spectrum_damping)) {
            return bad(
                "spectrum_damping",
                format!("{} is not in [0, 1)", self.spectrum_damping),
            );
        }
        Ok(())
    }
}

/// Errors from drive generation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DriveError {
    /// A parameter is out of range.
    #[error("drive parameter `{field}` is invalid: {reason}")]
    InvalidParameter {
        /// Field name.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The record is unusable (too short, non-finite, zero).
    #[error("record is unusable: {0}")]
    BadRecord(String),
    /// The drive exceeds a table limit and `fit` was not asked.
    #[error(
        "the drive exceeds the table's {limit} limit: needs {required:.4} {unit}, the table allows {allowed:.4} {unit} ({excess_percent:.1} % over); a scale of {max_scale:.3} or less fits"
    )]
    LimitExceeded {
        /// "stroke", "velocity" or "acceleration".
        limit: &'static str,
        /// Peak the drive needs.
        required: f64,
        /// What the table allows.
        allowed: f64,
        /// Unit of both.
        unit: &'static str,
        /// `100 (required / allowed - 1)`.
        excess_percent: f64,
        /// Largest extra factor that fits all limits.
        max_scale: f64,
    },
}

/// Use of each limit, as a fraction (1 = at the limit).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LimitUse {
    /// Peak |d| / stroke.
    pub stroke: f64,
    /// Peak |v| / velocity limit.
    pub velocity: f64,
    /// Peak |a| / acceleration limit.
    pub acceleration: f64,
}

/// PSA error of the drive against the scaled record.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SpectrumError {
    /// Damping ratio used.
    pub damping: f64,
    /// Number of periods (log-spaced 0.03-3 s).
    pub periods: usize,
    /// Largest |PSA_drive / PSA_record - 1|.
    pub max_abs_rel: f64,
    /// Period of that largest error, s.
    pub max_at_period_s: f64,
    /// RMS over periods of (PSA_drive / PSA_record - 1).
    pub rms_rel: f64,
}

/// What drive generation did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DriveReport {
    /// Scale applied to the record before processing (factor or from the target PGA).
    pub scale: f64,
    /// Extra factor applied to fit the limits (1 when none).
    pub fit_scale: f64,
    /// Peaks of the scaled record (times `fit_scale`, without pads), mean removed, trapezoidal
    /// integration.
    pub requested: GroundMotionPeaks,
    /// Peaks of the drive.
    pub achieved: GroundMotionPeaks,
    /// Use of each table limit by the drive.
    pub limit_use: LimitUse,
    /// Response-spectrum cost of the processing.
    pub spectrum_error: SpectrumError,
}

/// A drive and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// Displacement, velocity and acceleration to play (SI).
    pub trajectory: Trajectory,
    /// The report.
    pub report: DriveReport,
}

/// Subtract the least-squares polynomial of `order` in t (normalised to [-1, 1]).
fn remove_polynomial(x: &mut [f64], order: usize) {
    let n = x.len();
    let m = order + 1;
    let tau = |i: usize| {
        if n > 1 {
            2.0 * i as f64 / (n - 1) as f64 - 1.0
        } else {
            0.0
        }
    };
    let mut ata = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut atb = nalgebra::DVector::<f64>::zeros(m);
    let mut row = vec![0.0; m];
    let fill = |row: &mut [f64], t: f64| {
        let mut p = 1.0;
        for r in row.iter_mut() {
            *r = p;
            p *= t;
        }
    };
    for (i, &v) in x.iter().enumerate() {
        fill(&mut row, tau(i));
        for r in 0..m {
            atb[r] += row[r] * v;
            for c in 0..m {
                ata[(r, c)] += row[r] * row[c];
            }
        }
    }
    if let Some(ch) = ata.cholesky() {
        let coef = ch.solve(&atb);
        for (i, v) in x.iter_mut().enumerate() {
            fill(&mut row, tau(i));
            *v -= row.iter().zip(coef.iter()).map(|(a, b)| a * b).sum::<f64>();
        }
    }
}

/// Double integration from rest by central differences: `d_0 = 0`, `d_1 = dt^2 a_0 / 2`,
/// `d_{i+1} = 2 d_i - d_{i-1} + dt^2 a_i`; the second difference of d gives back a exactly.
fn double_integrate_central(a: &[f64], dt: f64) -> Vec<f64> {
    let n = a.len();
    let mut d = vec![0.0; n];
    if n > 1 {
        d[1] = 0.5 * dt * dt * a[0];
    }
    for i in 1..n.saturating_sub(1) {
        d[i + 1] = 2.0 * d[i] - d[i - 1] + dt * dt * a[i];
    }
    d
}

/// Turn `accel` (m/s^2 at step `dt`) into a displacement drive; see the module docs.
pub fn generate_drive(accel: &[f64], dt: f64, params: &DriveParams) -> Result<Drive, DriveError> {
    params.validate()?;
    if !crate::limits::dt_in_range(dt) {
        return Err(DriveError::InvalidParameter {
            field: "dt",
            reason: format!(
                "{} s is outside {} to {} s",
                crate::limits::num(dt),
                crate::limits::num(crate::limits::MIN_DT_S),
                crate::limits::num(crate::limits::MAX_DT_S)
            ),
        });
    }
    if accel.len() < 2 {
        return Err(DriveError::BadRecord(format!(
            "{} sample(s): at least 2 are needed",
            accel.len()
        )));
    }
    let Some(total) = drive_samples(accel.len(), dt, params.pad_s) else {
        return Err(DriveError::InvalidParameter {
            field: "pad_s",
            reason: format!(
                "{} s of pads at {dt} s make more than {} samples",
                params.pad_s,
                crate::limits::MAX_SAMPLES
            ),
        });
    };
    if let Some(i) = accel.iter().position(|v| !v.is_finite()) {
        return Err(DriveError::BadRecord(format!("sample {i} is not finite")));
    }
    let fs = 1.0 / dt;
    if params.highpass_hz >= 0.5 * fs {
        return Err(DriveError::InvalidParameter {
            field: "highpass_hz",
            reason: format!(
                "{} Hz is not below the Nyquist frequency {} Hz",
                params.highpass_hz,
                0.5 * fs
            ),
        });
    }
    let duration = (total.max(1) - 1) as f64 * dt;
    if 2.0 * params.taper_s >= duration {
        return Err(DriveError::InvalidParameter {
            field: "taper_s",
            reason: format!(
                "2 x {} s is not shorter than the record ({duration} s)",
                params.taper_s
            ),
        });
    }
    let pga0 = accel.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if pga0 == 0.0 {
        return Err(DriveError::BadRecord("the record is all zeros".into()));
    }
    let scale = match params.scaling {
        Scaling::Factor(k) => k,
        Scaling::TargetPga(a) => a / pga0,
    };
    let pad = (total - accel.len()) / 2;
    let mut base: Vec<f64> = accel.iter().map(|a| a * scale).collect();
    remove_polynomial(&mut base, params.baseline_order);
    let mut padded = vec![0.0; accel.len() + 2 * pad];
    padded[pad..pad + accel.len()].copy_from_slice(&base);
    let scaled: Vec<f64> = {
        let mut s = vec![0.0; padded.len()];
        for (o, a) in s[pad..pad + accel.len()].iter_mut().zip(accel) {
            *o = a * scale;
        }
        s
    };
    let raw_disp = double_integrate_central(&padded, dt);
    let hp = Butterworth::design(
        params.highpass_order,
        BandType::HighPass {
            cutoff_hz: params.highpass_hz,
        },
        fs,
    )
    .map_err(|e| DriveError::InvalidParameter {
        field: "highpass_hz",
        reason: e.to_string(),
    })?;
    let mut disp = sosfiltfilt(&hp.sections, &raw_disp).map_err(|e| DriveError::BadRecord(e.to_string()))?;
    apply_cosine_taper(&mut disp, dt, params.taper_s);
    let mut traj = Trajectory::from_position(disp, dt);
    let peaks = motion_peaks(&traj.acc, &traj.vel, &traj.pos);
    let l = params.limits;
    let use0 = LimitUse {
        stroke: peaks.pgd / l.stroke_m,
        velocity: peaks.pgv / l.velocity_m_s,
        acceleration: peaks.pga / l.accel_m_s2,
    };
    let worst = use0.stroke.max(use0.velocity).max(use0.acceleration);
    let fit_scale = if worst > 1.0 {
        if !params.fit {
            let (limit, required, allowed, unit, ratio) = if use0.stroke == worst {
                ("stroke", peaks.pgd, l.stroke_m, "m", use0.stroke)
            } else if use0.velocity == worst {
                ("velocity", peaks.pgv, l.velocity_m_s, "m/s", use0.velocity)
            } else {
                (
                    "acceleration",
                    peaks.pga,
                    l.accel_m_s2,
                    "m/s^2",
                    use0.acceleration,
                )
            };
            return Err(DriveError::LimitExceeded {
                limit,
                required,
                allowed,
                unit,
                excess_percent: 100.0 * (ratio - 1.0),
                max_scale: 1.0 / worst,
            });
        }
        1.0 / worst
    } else {
        1.0
    };
    traj.scale(fit_scale);
    let requested_accel: Vec<f64> = scaled.iter().map(|a| a * fit_scale).collect();
    // Peaks of the record itself (without the pads, whose zeros would shift its mean).
    let requested = ground_motion_peaks(&requested_accel[pad..pad + accel.len()], dt)
        .map_err(|e| DriveError::BadRecord(e.to_string()))?;
    let achieved = motion_peaks(&traj.acc, &traj.vel, &traj.pos);
    let periods = log_spaced(0.03, 3.0, 60);
    let z = params.spectrum_damping;
    let spec_err = |e: crate::analysis::AnalysisError| DriveError::BadRecord(e.to_string());
    let rrs = response_spectrum(&requested_accel, dt, &periods, z).map_err(spec_err)?;
    let trs = response_spectrum(&traj.acc, dt, &periods, z).map_err(spec_err)?;
    let (mut max_abs_rel, mut max_at, mut sse) = (0.0_f64, periods[0], 0.0);
    for (t, r) in trs.points.iter().zip(&rrs.points) {
        let e = t.psa / r.psa - 1.0;
        if e.abs() > max_abs_rel {
            max_abs_rel = e.abs();
            max_at = r.period_s;
        }
        sse += e * e;
    }
    Ok(Drive {
        report: DriveReport {
            scale,
            fit_scale,
            requested,
            achieved,
            limit_use: LimitUse {
                stroke: achieved.pgd / l.stroke_m,
                velocity: achieved.pgv / l.velocity_m_s,
                acceleration: achieved.pga / l.accel_m_s2,
            },
            spectrum_error: SpectrumError {
                damping: z,
                periods: periods.len(),
                max_abs_rel,
                max_at_period_s: max_at,
                rms_rel: (sse / periods.len() as f64).sqrt(),
            },
        },
        trajectory: traj,
    })
}

/// Why a drive CSV could not be read; every variant names the file, and the line when one is at
/// fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DriveFileError {
    /// A line that is not what [`parse_drive_csv`] expects.
    #[error("{file}: line {line}: {reason}")]
    Line {
        /// The file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Too few rows or no header.
    #[error("{file}: {reason}")]
    File {
        /// The file.
        file: String,
        /// What is wrong.
        reason: String,
    },
}

/// Read a drive CSV as `shaketable drive --out` writes it: the header `t,pos,vel,acc`, then rows
/// of four finite numbers (SI: s, m, m/s, m/s^2) with a uniform time step in
/// [[`crate::limits::MIN_DT_S`], [`crate::limits::MAX_DT_S`]] (each step within 1e-6 of the mean
/// step, relative), at least 3 rows. The columns are played as they are: the trajectory holds
/// the file's position, velocity and acceleration, its step is the mean time step. Empty lines
/// are skipped; a token is quoted in errors at most [`crate::limits::ECHO_CHARS`] characters long.
pub fn parse_drive_csv(text: &str, source: &str) -> Result<Trajectory, DriveFileError> {
    let line_err = |line: usize, reason: String| DriveFileError::Line {
        file: source.to_string(),
        line,
        reason,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r').trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((header_line, header)) = lines.next() else {
        return Err(DriveFileError::File {
            file: source.to_string(),
            reason: "empty: a drive CSV starts with the header `t,pos,vel,acc`".into(),
        });
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    if names != ["t", "pos", "vel", "acc"] {
        return Err(line_err(
            header_line,
            format!(
                "header `{}`: a drive CSV has the columns `t,pos,vel,acc` (as `shaketable drive --out` writes)",
                crate::limits::clip(header)
            ),
        ));
    }
    let (mut t, mut pos, mut vel, mut acc) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut line_of = Vec::new();
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        if cells.len() != 4 {
            return Err(line_err(
                line,
                format!("{} values where t, pos, vel, acc are 4", cells.len()),
            ));
        }
        let mut v = [0.0; 4];
        for (k, cell) in cells.iter().enumerate() {
            let x: f64 = cell.parse().map_err(|_| {
                line_err(
                    line,
                    format!(
                        "`{}` in column {} is not a number",
                        crate::limits::clip(cell),
                        names[k]
                    ),
                )
            })?;
            if !x.is_finite() {
                return Err(line_err(
                    line,
                    format!(
                        "`{}` in column {} is not finite",
                        crate::limits::clip(cell),
                        names[k]
                    ),
                ));
            }
            v[k] = x;
        }
        if t.len() >= crate::limits::MAX_SAMPLES {
            return Err(line_err(
                line,
                format!("more than {} rows", crate::limits::MAX_SAMPLES),
            ));
        }
        t.push(v[0]);
        pos.push(v[1]);
        vel.push(v[2]);
        acc.push(v[3]);
        line_of.push(line);
    }
    let n = t.len();
    if n < 3 {
        return Err(DriveFileError::File {
            file: source.to_string(),
            reason: format!("{n} row(s) of data: a drive needs at least 3"),
        });
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    if !crate::limits::dt_in_range(dt) {
        return Err(line_err(
            line_of[n - 1],
            format!(
                "the time column's mean step {} s is outside {} to {} s",
                crate::limits::num(dt),
                crate::limits::num(crate::limits::MIN_DT_S),
                crate::limits::num(crate::limits::MAX_DT_S)
            ),
        ));
    }
    for k in 1..n {
        let step = t[k] - t[k - 1];
        if (step - dt).abs() > 1e-6 * dt {
            return Err(line_err(
                line_of[k],
                format!(
                    "uneven time step: {} s where the file's mean step is {} s",
                    crate::limits::num(step),
                    crate::limits::num(dt)
                ),
            ));
        }
    }
    Ok(Trajectory { dt, pos, vel, acc })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drive_csv_reads_back_exactly_and_bad_lines_are_named() {
        let text = "t,pos,vel,acc\n0,0,0,0\n0.001,1e-6,0.001,1\n0.002,4e-6,0.003,2\n0.003,9e-6,0.005,2\n";
        let tr = parse_drive_csv(text, "d.csv").unwrap();
        assert_eq!(tr.pos, vec![0.0, 1e-6, 4e-6, 9e-6]);
        assert_eq!(tr.acc, vec![0.0, 1.0, 2.0, 2.0]);
        assert!((tr.dt - 0.001).abs() < 1e-15);
        for (bad, words) in [
            ("", "empty"),
            ("time,x\n0,1\n", "line 1: header `time,x`"),
            (
                "t,pos,vel,acc\n0,0,0,0\n0.001,NaN,0,0\n0.002,0,0,0\n",
                "line 3: `NaN` in column pos is not finite",
            ),
            (
                "t,pos,vel,acc\n0,0,0,0\n0.001,x,0,0\n",
                "line 3: `x` in column pos is not a number",
            ),
            ("t,pos,vel,acc\n0,0,0,0\n0.001,0,0\n", "line 3: 3 values"),
            ("t,pos,vel,acc\n0,0,0,0\n0.001,0,0,0\n", "2 row(s)"),
            (
                "t,pos,vel,acc\n0,0,0,0\n0.001,0,0,0\n0.003,0,0,0\n0.004,0,0,0\n",
                "line 3: uneven time step",
            ),
            ("t,pos,vel,acc\n0,0,0,0\n0,0,0,0\n0,0,0,0\n", "mean step 0 s"),
        ] {
            let e = parse_drive_csv(bad, "d.csv").unwrap_err().to_string();
            assert!(e.starts_with("d.csv: ") && e.contains(words), "{bad:?}: {e}");
        }
    }

    #[test]
    fn pads_are_bounded_and_counted_without_overflow() {
        assert_eq!(drive_samples(100, 0.01, 1.0), Some(300));
        assert_eq!(drive_samples(100, 1e-300, 5.0), None);
        let mut p = DriveParams::paper_defaults(Axis::X);
        p.pad_s = 1e30;
        assert!(matches!(
            p.validate(),
            Err(DriveError::InvalidParameter { field: "pad_s", .. })
        ));
        let accel = vec![0.0, 1.0, -1.0, 0.5];
        let e = generate_drive(&accel, 1e-300, &DriveParams::paper_defaults(Axis::X)).unwrap_err();
        assert!(e.to_string().contains("1e-300"), "{e}");
    }

    fn elcentro() -> (Vec<f64>, f64) {
        let text = include_str!("../../tests/data/analysis_elcentro.dat");
        let rec = crate::signals::record::parse_record(text, "analysis_elcentro.dat", None).unwrap();
        (rec.accel_ms2(), rec.dt)
    }

    #[test]
    fn central_double_integration_is_exact_for_constant_acceleration() {
        // Closed form: d = a t^2 / 2 for constant a from rest (exact for central differences).
        let d = double_integrate_central(&[2.0; 11], 0.1);
        assert!((d[10] - 0.5 * 2.0 * 1.0).abs() < 1e-12, "{}", d[10]);
    }

    #[test]
    fn polynomial_baseline_is_removed_exactly() {
        // Closed form: a pure quadratic is removed to zero by an order-2 fit.
        let mut x: Vec<f64> = (0..100)
            .map(|i| 1.0 + 0.1 * i as f64 - 0.003 * (i * i) as f64)
            .collect();
        remove_polynomial(&mut x, 2);
        assert!(x.iter().all(|v| v.abs() < 1e-9));
    }

    #[test]
    fn elcentro_at_paper_scale_is_refused_on_stroke() {
        // Independent source: tests/data/README.md gives PGD 0.214 m for elcentro.dat
        // unfiltered; with a 0.1 Hz high-pass the drive still needs more than the 0.125 m stroke
        // at scale 1.0 (checked loosely: the error names the stroke).
        let (a, dt) = elcentro();
        let p = DriveParams::paper_defaults(Axis::X);
        let e = generate_drive(&a, dt, &p).unwrap_err();
        match &e {
            DriveError::LimitExceeded { limit, max_scale, .. } => {
                assert_eq!(*limit, "stroke", "{e}");
                assert!(*max_scale < 1.0);
            }
            other => panic!("unexpected {other}"),
        }
        assert!(e.to_string().contains("stroke") && e.to_string().contains("% over"));
    }

    #[test]
    fn fitted_drive_respects_all_limits_and_is_consistent() {
        let (a, dt) = elcentro();
        let p = DriveParams {
            fit: true,
            ..DriveParams::paper_defaults(Axis::X)
        };
        let d = generate_drive(&a, dt, &p).unwrap();
        let r = &d.report;
        assert!(r.fit_scale < 1.0);
        // Independent source: tests/data/README.md, PGV 0.361 m/s and PGD 0.214 m at scale 1.
        assert!((r.requested.pgv / r.fit_scale - 0.361).abs() < 0.0015, "{r:?}");
        assert!((r.requested.pgd / r.fit_scale - 0.214).abs() < 0.0015, "{r:?}");
        let u = r.limit_use;
        assert!(u.stroke <= 1.0 + 1e-9 && u.velocity <= 1.0 + 1e-9 && u.acceleration <= 1.0 + 1e-9);
        assert!((u.stroke.max(u.velocity).max(u.acceleration) - 1.0).abs() < 1e-9);
        // Starts and ends at rest at zero.
        let tr = &d.trajectory;
        assert_eq!(tr.pos[0], 0.0);
        assert!(tr.pos[tr.len() - 1].abs() < 1e-12);
        // Velocity and acceleration are the central differences of the displacement.
        let again = Trajectory::from_position(tr.pos.clone(), dt);
        let worst = again
            .acc
            .iter()
            .zip(&tr.acc)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "acceleration differs from d'' by {worst}");
        // The high-pass at 0.1 Hz barely touches PGA and the 0.03-3 s spectrum (measured:
        // RMS 0.36 %, max 1.7 % with the default 5 s pads; 3 % / 9 % without pads).
        assert!((r.achieved.pga / r.requested.pga - 1.0).abs() < 0.01, "{r:?}");
        assert!(r.spectrum_error.rms_rel < 0.01, "{:?}", r.spectrum_error);
        assert!(r.spectrum_error.max_abs_rel < 0.03, "{:?}", r.spectrum_error);
        assert_eq!(tr.len(), a.len() + 2 * 250);
    }

    #[test]
    fn target_pga_sets_the_scale() {
        // Hand-computed: scale = target / PGA(record).
        let (a, dt) = elcentro();
        let pga = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let p = DriveParams {
            scaling: Scaling::TargetPga(0.1 * G),
            ..DriveParams::paper_defaults(Axis::Z)
        };
        let d = generate_drive(&a, dt, &p).unwrap();
        assert!((d.report.scale - 0.1 * G / pga).abs() < 1e-12);
        assert_eq!(d.report.fit_scale, 1.0);
        let bad = DriveParams {
            highpass_hz: -1.0,
            ..p
        };
        assert!(
            generate_drive(&a, dt, &bad)
                .unwrap_err()
                .to_string()
                .contains("highpass_hz")
        );
    }
}
