//! The reference signals of a scenario (`[reference.<dof>]` tables), as written (mm, mrad, Hz,
//! s), and their validation.

use serde::{Deserialize, Serialize};

use super::error::{ScenarioError, invalid};
use crate::validate::{self, Rule};

/// One reference signal for one DOF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "signal", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SignalSpec {
    /// `amplitude * sin(2 pi f t + phase)` with a cosine fade-in/out of `fade_s`.
    Sine {
        amplitude: f64,
        freq_hz: f64,
        #[serde(default)]
        phase_deg: f64,
        #[serde(default = "default_fade")]
        fade_s: f64,
    },
    /// Band-limited random, flat between `f1_hz` and `f2_hz`, scaled to `peak`.
    Random {
        peak: f64,
        f1_hz: f64,
        f2_hz: f64,
        /// Seed of this signal; the scenario's seed when absent.
        #[serde(default)]
        seed: Option<u64>,
        #[serde(default = "default_fade")]
        fade_s: f64,
    },
    /// A step of `amplitude` at `t0_s`, ramped over `ramp_s`.
    Step {
        amplitude: f64,
        #[serde(default)]
        t0_s: f64,
        #[serde(default)]
        ramp_s: f64,
    },
    /// A swept sine from `f0_hz` to `f1_hz` over the run.
    Chirp {
        amplitude: f64,
        f0_hz: f64,
        f1_hz: f64,
        #[serde(default)]
        log: bool,
    },
    /// An earthquake acceleration record turned into a displacement drive by the `drive`
    /// command's processing ([`crate::signals::drive::generate_drive`]): the window
    /// `start_s..end_s` of the record, resampled to the controller period, scaled, baseline
    /// removed, padded with `pad_s` of rest at both ends, integrated twice, high-passed at
    /// `highpass_hz` (zero-phase Butterworth on the displacement), tapered over `taper_s` at both
    /// ends; then checked against the table ([`crate::experiment::drive_check`]) or, with
    /// `fit = true`, scaled down to its binding limit.
    Record {
        /// Path of the record, relative to the scenario file.
        file: String,
        /// Scale factor on the record's acceleration.
        #[serde(default)]
        scale: Option<f64>,
        /// Scale the record to this peak ground acceleration, g.
        #[serde(default)]
        target_pga_g: Option<f64>,
        /// High-pass corner of the drive generation, Hz.
        #[serde(default = "default_highpass")]
        highpass_hz: f64,
        /// Scale the drive down to the table's binding limit instead of refusing it (the scale
        /// used is reported).
        #[serde(default)]
        fit: bool,
        /// With `fit`, the fraction of the binding limit the drive is fitted to, in (0, 1]
        /// (default 1: exactly at the limit; 0.85 leaves the tracking error room before the
        /// end stops and the interlock).
        #[serde(default = "default_fit_fraction")]
        fit_fraction: f64,
        /// Rest added before and after the record, s (0 to 3600; default 5): the record starts
        /// at `t = pad_s`.
        #[serde(default = "default_pad")]
        pad_s: f64,
        /// Cosine taper at both ends of the drive's displacement, s (0 to 3600; default 1).
        #[serde(default = "default_taper")]
        taper_s: f64,
        /// Play the record from this time of the record, s (default: its start).
        #[serde(default)]
        start_s: Option<f64>,
        /// Play the record up to this time of the record, s (default: its end).
        #[serde(default)]
        end_s: Option<f64>,
        /// How the record's step is brought to the controller period.
        #[serde(default)]
        resample: Resample,
    },
    /// A drive CSV as `shaketable drive --out` writes it (t, pos, vel, acc; SI: m, m/s,
    /// m/s^2), played as it is, resampled to the controller period when its step differs.
    Drive {
        /// Path of the drive CSV, relative to the scenario file.
        file: String,
        /// How the drive's step is brought to the controller period.
        #[serde(default)]
        resample: Resample,
        /// One drive CSV per table (an iterated drive, `shaketable iterate`): table i plays
        /// `tables[i]`; `file` is then the common part every table's tracking chain sees (the
        /// tables' mean), and each table's difference from it is added after the chain
        /// (`ClosedLoop::set_table_offsets`). Empty: every table plays `file`.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        tables: Vec<String>,
    },
}

/// How a record's or a drive's samples are brought to the controller period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Resample {
    /// Kaiser-windowed sinc interpolation, zero phase, anti-aliased
    /// ([`crate::dsp::resample`]).
    #[default]
    BandLimited,
    /// Linear interpolation between samples (images of the record's spectrum above its Nyquist
    /// frequency stay in the drive, attenuated by sinc^2).
    Linear,
}

fn default_fade() -> f64 {
    0.5
}
fn default_highpass() -> f64 {
    0.1
}
fn default_fit_fraction() -> f64 {
    1.0
}
fn default_pad() -> f64 {
    5.0
}
fn default_taper() -> f64 {
    1.0
}

/// `field.name` must be finite and > 0 ([`Rule::Positive`]).
fn positive(field: &str, name: &str, v: f64) -> Result<(), ScenarioError> {
    checked(field, name, v, Rule::Positive)
}

/// `field.name` must be finite ([`Rule::Finite`]).
fn finite(field: &str, name: &str, v: f64) -> Result<(), ScenarioError> {
    checked(field, name, v, Rule::Finite)
}

/// The scenario's wording of a broken [`Rule`] on `field.name`.
fn checked(field: &str, name: &str, v: f64, rule: Rule) -> Result<(), ScenarioError> {
    validate::check(name, v, rule).map_err(|e| {
        let reason = match e.rule {
            Rule::Positive => format!("must be positive (got {v})"),
            _ => "must be finite".to_string(),
        };
        invalid(format!("{field}.{name}"), reason)
    })
}

pub(super) fn validate_signal(field: &str, s: &SignalSpec) -> Result<(), ScenarioError> {
    match s {
        SignalSpec::Sine {
            amplitude,
            freq_hz,
            phase_deg,
            fade_s,
        } => {
            finite(field, "amplitude", *amplitude)?;
            positive(field, "freq_hz", *freq_hz)?;
            finite(field, "phase_deg", *phase_deg)?;
            finite(field, "fade_s", *fade_s)
        }
        SignalSpec::Random {
            peak,
            f1_hz,
            f2_hz,
            fade_s,
            ..
        } => {
            positive(field, "peak", *peak)?;
            positive(field, "f1_hz", *f1_hz)?;
            positive(field, "f2_hz", *f2_hz)?;
            finite(field, "fade_s", *fade_s)?;
            if f2_hz <= f1_hz {
                return Err(invalid(format!("{field}.f2_hz"), "must be above f1_hz"));
            }
            Ok(())
        }
        SignalSpec::Step {
            amplitude,
            t0_s,
            ramp_s,
        } => {
            finite(field, "amplitude", *amplitude)?;
            finite(field, "t0_s", *t0_s)?;
            finite(field, "ramp_s", *ramp_s)
        }
        SignalSpec::Chirp {
            amplitude,
            f0_hz,
            f1_hz,
            ..
        } => {
            finite(field, "amplitude", *amplitude)?;
            positive(field, "f0_hz", *f0_hz)?;
            positive(field, "f1_hz", *f1_hz)
        }
        SignalSpec::Record {
            file,
            scale,
            target_pga_g,
            highpass_hz,
            fit_fraction,
            pad_s,
            taper_s,
            start_s,
            end_s,
            ..
        } => {
            if file.trim().is_empty() {
                return Err(invalid(format!("{field}.file"), "must name a record file"));
            }
            if let Some(s) = scale {
                positive(field, "scale", *s)?;
            }
            if let Some(p) = target_pga_g {
                positive(field, "target_pga_g", *p)?;
            }
            if scale.is_some() && target_pga_g.is_some() {
                return Err(invalid(
                    format!("{field}.scale"),
                    "give scale or target_pga_g, not both",
                ));
            }
            positive(field, "highpass_hz", *highpass_hz)?;
            if !(fit_fraction.is_finite() && *fit_fraction > 0.0 && *fit_fraction <= 1.0) {
                return Err(invalid(
                    format!("{field}.fit_fraction"),
                    format!("must be in (0, 1] (got {fit_fraction})"),
                ));
            }
            let max = crate::signals::drive::MAX_PAD_S;
            for (name, v) in [("pad_s", *pad_s), ("taper_s", *taper_s)] {
                if !(v.is_finite() && (0.0..=max).contains(&v)) {
                    return Err(invalid(
                        format!("{field}.{name}"),
                        format!("must be 0 to {max} s (got {v})"),
                    ));
                }
            }
            if let Some(t) = start_s
                && !(t.is_finite() && *t >= 0.0)
            {
                return Err(invalid(
                    format!("{field}.start_s"),
                    format!("must be a time >= 0 s in the record (got {t})"),
                ));
            }
            if let Some(t) = end_s
                && !(t.is_finite() && *t > start_s.unwrap_or(0.0))
            {
                return Err(invalid(
                    format!("{field}.end_s"),
                    format!(
                        "must be a time after start_s ({} s) in the record (got {t})",
                        start_s.unwrap_or(0.0)
                    ),
                ));
            }
            Ok(())
        }
        SignalSpec::Drive { file, tables, .. } => {
            if file.trim().is_empty() {
                return Err(invalid(format!("{field}.file"), "must name a drive CSV file"));
            }
            if let Some(t) = tables.iter().position(|f| f.trim().is_empty()) {
                return Err(invalid(
                    format!("{field}.tables[{t}]"),
                    "must name a drive CSV file",
                ));
            }
            Ok(())
        }
    }
}
