//! Scenario files: which plant, which reference, which controller variants to compare.
//!
//! A scenario is TOML (parsed by the CLI, validated here). Units at this edge: references in mm
//! (translations) and mrad (rotations), frequencies in Hz, times in s. Everything is converted to
//! SI when the run is built.
//!
//! ```toml
//! name = "paper-sync-sine-12hz"
//! duration_s = 10.0
//! seed = 1
//!
//! [reference.z]
//! signal = "sine"
//! amplitude = 2.0      # mm
//! freq_hz = 12.0
//!
//! [[variant]]
//! name = "ASMC"
//! sync = { law = "asmc" }
//! ```

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::control::interlock::InterlockParams;
use crate::plant::PlantParams;
use crate::types::{Dof, DofVec};

/// Errors in a scenario, naming the field.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    #[error("field `{field}`: {reason}")]
    Invalid { field: String, reason: String },
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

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

/// Synchronization law of a variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SyncLaw {
    /// No synchronization control.
    #[default]
    None,
    /// Classical exponential reaching law (eq 17).
    Smc,
    /// Adaptive reaching law (eqs 18-19).
    Asmc,
}

/// Synchronization settings of a variant: the law and its gains. Gains absent here come from
/// the parameter file (`tune-sync`); with neither, the variant is refused
/// ([`crate::experiment::variant::resolve_sync`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "SyncTable", into = "SyncTable")]
pub struct SyncSpec {
    pub law: SyncLaw,
    pub gains: super::params_file::SyncGains,
}

/// A scenario's `sync = { law, k, beta, ... }` as written (flat, unknown keys refused).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SyncTable {
    #[serde(default)]
    law: SyncLaw,
    k: Option<f64>,
    beta: Option<f64>,
    eps: Option<f64>,
    tau: Option<f64>,
    lambda: Option<f64>,
    boundary_layer: Option<f64>,
    /// Corner of the surface low-pass, Hz.
    filter_hz: Option<f64>,
    /// Crossover of the integral action, Hz.
    integral_hz: Option<f64>,
}

impl From<SyncTable> for SyncSpec {
    fn from(t: SyncTable) -> Self {
        Self {
            law: t.law,
            gains: super::params_file::SyncGains {
                k: t.k,
                beta: t.beta,
                eps: t.eps,
                tau: t.tau,
                lambda: t.lambda,
                boundary_layer: t.boundary_layer,
                filter_hz: t.filter_hz,
                integral_hz: t.integral_hz,
            },
        }
    }
}

impl From<SyncSpec> for SyncTable {
    fn from(s: SyncSpec) -> Self {
        let g = s.gains;
        Self {
            law: s.law,
            k: g.k,
            beta: g.beta,
            eps: g.eps,
            tau: g.tau,
            lambda: g.lambda,
            boundary_layer: g.boundary_layer,
            filter_hz: g.filter_hz,
            integral_hz: g.integral_hz,
        }
    }
}

pub use crate::control::closed_loop::FeedForward;

/// Tracking settings of a variant (needs identified models from `commission`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingSpec {
    #[serde(default)]
    pub feedforward: FeedForward,
    /// Disturbance observer on (eq 37, Fig. 12).
    #[serde(default)]
    pub dob: bool,
    /// Q-filter frequency f_q of eq 37, Hz (default 48).
    pub f_q_hz: Option<f64>,
    /// Zero-phase low-pass of the drive before the inverse, Hz (default none): a record's
    /// content above the table's passband is not reproducible and the inverse would amplify it.
    pub band_limit_hz: Option<f64>,
}

/// Base-loop settings of a variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// `dof` (TVC in DOF space, Fig. 8) or `actuator-p` (plain proportional loop per actuator).
    #[serde(default)]
    pub mode: BaseMode,
    /// Inner-force suppression on.
    #[serde(default = "yes")]
    pub ifs: bool,
    /// Gravity-balance control on.
    #[serde(default = "yes")]
    pub gbc: bool,
    /// Zero the DOF feedback at installation (the first 0.1 s), as a lab does with the
    /// specimen bolted on (`control::base` module doc). `false`: the sensors' own zero.
    #[serde(default = "yes")]
    pub zero: bool,
}

fn yes() -> bool {
    true
}

impl Default for BaseSpec {
    fn default() -> Self {
        Self {
            mode: BaseMode::Dof,
            ifs: true,
            gbc: true,
            zero: true,
        }
    }
}

/// Which base loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BaseMode {
    #[default]
    Dof,
    ActuatorP,
}

/// One controller variant compared on the scenario's reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    pub name: String,
    #[serde(default)]
    pub base: BaseSpec,
    #[serde(default)]
    pub sync: SyncSpec,
    #[serde(default)]
    pub tracking: TrackingSpec,
}

/// A scenario as written in the TOML file (before SI conversion).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub duration_s: f64,
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Start-up time left out of the metrics, s.
    #[serde(default)]
    pub settle_s: f64,
    /// Time window `[t0, t1]` of the response plots, s (default: the last second).
    #[serde(default)]
    pub plot_window_s: Option<[f64; 2]>,
    /// Reference per DOF (`x`, `y`, `z`, `rx`, `ry`, `rz`); DOFs not named stay at zero.
    #[serde(default)]
    pub reference: BTreeMap<String, SignalSpec>,
    /// Plant overrides (a `[plant]` table), passed to the plant parameters.
    #[serde(default)]
    pub plant: Option<toml::Table>,
    /// Parameter file (tuned sync gains, identified models), relative to the scenario.
    #[serde(default)]
    pub params: Option<String>,
    /// Interlock limits of this test (an `[interlock]` table), over the paper's defaults.
    #[serde(default)]
    pub interlock: InterlockSpec,
    #[serde(default, rename = "variant")]
    pub variants: Vec<VariantSpec>,
}

/// Per-test interlock limits (an `[interlock]` table), in the units a test engineer sets them:
/// g, m/s, mm, MPa. Every field is optional; unset fields keep
/// [`InterlockParams::paper_defaults`] (Table 1's ratings plus 10 %).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterlockSpec {
    /// Platform acceleration limit, g, along every actuator line and for the translational DOFs
    /// (rotational DOF limits scale by the same factor). Default 2.2 g.
    pub acceleration_g: Option<f64>,
    /// Piston and translational DOF velocity limit, m/s (rotations scale alike). Default 0.55.
    pub velocity_ms: Option<f64>,
    /// Largest admissible synchronization error between the tables, mm (mrad). Default 2.
    pub sync_error_mm: Option<f64>,
    /// Response time of the tables to a trip for the predictive sync check, s (0 to 1; 0: the
    /// measured sync error only). Default
    /// [`crate::control::interlock::DEFAULT_SYNC_RESPONSE_TIME_S`].
    pub sync_response_time_s: Option<f64>,
    /// Lowest admissible gravity-balance pressure, MPa. Default: the eq-8 gas pre-charge.
    pub balance_pressure_min_mpa: Option<f64>,
}

impl InterlockSpec {
    /// The interlock parameters at controller period `period_s`: the paper's defaults with this
    /// spec's limits applied, SI.
    pub fn params(&self, period_s: f64) -> InterlockParams {
        let mut p = InterlockParams::paper_defaults(period_s);
        if let Some(g) = self.acceleration_g {
            let scale = g * crate::units::G / p.actuator_acceleration_ms2[0];
            p.actuator_acceleration_ms2 *= scale;
            p.dof_acceleration *= scale;
        }
        if let Some(v) = self.velocity_ms {
            let scale = v / p.actuator_velocity_ms[0];
            p.actuator_velocity_ms *= scale;
            p.dof_velocity *= scale;
        }
        if let Some(e) = self.sync_error_mm {
            p.sync_error = DofVec::repeat(e * 1e-3);
        }
        if let Some(t) = self.sync_response_time_s {
            p.sync_response_time_s = t;
        }
        if let Some(b) = self.balance_pressure_min_mpa {
            p.balance_pressure_min_pa = b * 1e6;
        }
        p
    }

    fn validate(&self) -> Result<(), ScenarioError> {
        let fields = [
            ("interlock.acceleration_g", self.acceleration_g),
            ("interlock.velocity_ms", self.velocity_ms),
            ("interlock.sync_error_mm", self.sync_error_mm),
            (
                "interlock.balance_pressure_min_mpa",
                self.balance_pressure_min_mpa,
            ),
        ];
        for (name, value) in fields {
            if let Some(v) = value
                && !(v.is_finite() && v > 0.0)
            {
                return Err(invalid(name, "must be a positive number"));
            }
        }
        if let Some(t) = self.sync_response_time_s
            && !(t.is_finite() && (0.0..=crate::control::interlock::MAX_SYNC_RESPONSE_TIME_S).contains(&t))
        {
            return Err(invalid(
                "interlock.sync_response_time_s",
                "must be a number of seconds from 0 to 1",
            ));
        }
        Ok(())
    }
}

fn default_seed() -> u64 {
    1
}

/// Longest scenario, s (about 28 h; the memory of a run is limited by the caller).
pub const MAX_DURATION_S: f64 = 1e5;

/// Longest scenario or variant name, characters.
pub const MAX_NAME_CHARS: usize = 100;

/// Refuse a name that is empty, too long, or that could leave a directory when used in a path
/// (`/`, `\`, `..`, control characters).
fn check_name(field: &str, name: &str) -> Result<(), ScenarioError> {
    if name.trim().is_empty() {
        return Err(invalid(field, "must not be empty"));
    }
    if name.chars().count() > MAX_NAME_CHARS {
        return Err(invalid(
            field,
            format!("is longer than {MAX_NAME_CHARS} characters"),
        ));
    }
    if name.contains(['/', '\\'])
        || name.trim() == "."
        || name.contains("..")
        || name.chars().any(char::is_control)
    {
        return Err(invalid(
            field,
            format!(
                "`{}` may not contain `/`, `\\`, `..` or control characters (it names files and directories)",
                crate::limits::clip(name)
            ),
        ));
    }
    Ok(())
}

impl ScenarioSpec {
    /// Parse TOML text; `source` names the file in errors.
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// The plant this scenario runs on — the one place a scenario's plant is resolved (`run`,
    /// `commission`, `tune-sync`, `control`, `plant-server`, `describe`): the defaults, then the
    /// `[plant]` table, then the seed. Seed precedence: a `--seed` flag (already written into
    /// `self.seed`, `seed_overridden` true) over `[plant].seed` over the scenario's `seed`.
    /// Validated; a bad field is named.
    pub fn plant_params(&self, seed_overridden: bool) -> Result<PlantParams, ScenarioError> {
        let mut plant: PlantParams = match &self.plant {
            Some(table) => table.clone().try_into().map_err(|e: toml::de::Error| {
                invalid(
                    "[plant]",
                    crate::limits::clip_to(e.message().trim(), crate::limits::MESSAGE_CHARS),
                )
            })?,
            None => PlantParams::default(),
        };
        if seed_overridden || self.plant.as_ref().is_none_or(|t| !t.contains_key("seed")) {
            plant.seed = self.seed;
        }
        plant.validate().map_err(|e| invalid("[plant]", e.to_string()))?;
        Ok(plant)
    }

    /// Check the values, naming the first bad field: `duration_s` in (0, [`MAX_DURATION_S`]] s,
    /// `settle_s` in [0, duration_s), names of 1 to [`MAX_NAME_CHARS`] characters usable in a
    /// path, variant names distinct, every reference signal's parameters.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_name("name", &self.name)?;
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(invalid("duration_s", "must be a positive number of seconds"));
        }
        if self.duration_s > MAX_DURATION_S {
            return Err(invalid(
                "duration_s",
                format!("{} s is longer than {MAX_DURATION_S} s", self.duration_s),
            ));
        }
        if let Some([t0, t1]) = self.plot_window_s
            && !(t0.is_finite() && t1.is_finite() && t0 < t1)
        {
            return Err(invalid("plot_window_s", "must be [t0, t1] with t0 < t1"));
        }
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0 && self.settle_s < self.duration_s) {
            return Err(invalid("settle_s", "must be >= 0 and shorter than duration_s"));
        }
        self.interlock.validate()?;
        if self.variants.is_empty() {
            return Err(invalid("variant", "at least one [[variant]] is needed"));
        }
        for (k, v) in self.variants.iter().enumerate() {
            check_name(&format!("variant[{k}].name"), &v.name)?;
            if let Some(j) = self.variants[..k].iter().position(|w| w.name == v.name) {
                return Err(invalid(
                    format!("variant[{k}].name"),
                    format!(
                        "`{}` is also the name of variant[{j}]: each variant needs its own",
                        crate::limits::clip(&v.name)
                    ),
                ));
            }
            if let Some(f) = v.tracking.f_q_hz
                && !(f.is_finite() && f > 0.0)
            {
                return Err(invalid(
                    format!("variant[{k}].tracking.f_q_hz"),
                    "must be positive",
                ));
            }
            if let Some(f) = v.tracking.band_limit_hz
                && !(f.is_finite() && f > 0.0)
            {
                return Err(invalid(
                    format!("variant[{k}].tracking.band_limit_hz"),
                    "must be positive",
                ));
            }
        }
        for (dof, signal) in &self.reference {
            if Dof::parse(dof).is_none() {
                return Err(invalid(
                    format!("reference.{dof}"),
                    "unknown DOF (use x, y, z, rx, ry, rz)",
                ));
            }
            validate_signal(&format!("reference.{dof}"), signal)?;
        }
        Ok(())
    }

    /// The references as (DOF, signal) pairs, in DOF order.
    pub fn references(&self) -> Vec<(Dof, SignalSpec)> {
        let mut refs: Vec<(Dof, SignalSpec)> = self
            .reference
            .iter()
            .filter_map(|(k, v)| Dof::parse(k).map(|d| (d, v.clone())))
            .collect();
        refs.sort_by_key(|(d, _)| d.index());
        refs
    }
}

fn positive(field: &str, name: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            format!("{field}.{name}"),
            format!("must be positive (got {v})"),
        ))
    }
}

fn finite(field: &str, name: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(format!("{field}.{name}"), "must be finite"))
    }
}

fn validate_signal(field: &str, s: &SignalSpec) -> Result<(), ScenarioError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    const SINE: &str = r#"
name = "t"
duration_s = 2.0
[reference.z]
signal = "sine"
amplitude = 2.0
freq_hz = 12.0
[[variant]]
name = "none"
[[variant]]
name = "ASMC"
sync = { law = "asmc", k = 8.6 }
tracking = { feedforward = "preview", dob = true }
"#;

    #[test]
    fn interlock_table_sets_the_tests_limits_in_si() {
        let text = format!(
            "{SINE}[interlock]\nacceleration_g = 3.0\nsync_error_mm = 1.5\nsync_response_time_s = 0.004\nbalance_pressure_min_mpa = 0.8\n"
        );
        let spec = ScenarioSpec::from_toml(&text).unwrap();
        spec.validate().unwrap();
        let p = spec.interlock.params(1e-3);
        let d = InterlockParams::paper_defaults(1e-3);
        // 3 g with g = 9.8 m/s^2 (units::G), on every actuator line.
        assert!((p.actuator_acceleration_ms2[5] - 29.4).abs() < 1e-12);
        // Rotational DOF limits scale with the translational ones: 3 g / 2.2 g.
        assert!((p.dof_acceleration[3] / d.dof_acceleration[3] - 3.0 / 2.2).abs() < 1e-12);
        assert_eq!(p.sync_error[2], 1.5e-3);
        assert_eq!(p.sync_response_time_s, 0.004);
        assert_eq!(p.balance_pressure_min_pa, 0.8e6);
        // Unset fields keep the defaults.
        assert_eq!(p.actuator_velocity_ms, d.actuator_velocity_ms);
        // No table at all: the defaults.
        let plain = ScenarioSpec::from_toml(SINE).unwrap();
        assert_eq!(plain.interlock.params(1e-3).dof_acceleration, d.dof_acceleration);
    }

    #[test]
    fn bad_interlock_limit_names_its_field() {
        let text = format!("{SINE}[interlock]\nvelocity_ms = 0.0\n");
        let err = ScenarioSpec::from_toml(&text).unwrap().validate().unwrap_err();
        assert!(err.to_string().contains("interlock.velocity_ms"), "{err}");
        // The response time may be 0 (prediction off), not negative nor over 1 s.
        let off = format!("{SINE}[interlock]\nsync_response_time_s = 0.0\n");
        ScenarioSpec::from_toml(&off).unwrap().validate().unwrap();
        for bad in ["-0.001", "1.5", "nan"] {
            let text = format!("{SINE}[interlock]\nsync_response_time_s = {bad}\n");
            let err = ScenarioSpec::from_toml(&text).unwrap().validate().unwrap_err();
            assert!(
                err.to_string().contains("interlock.sync_response_time_s"),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn parses_references_and_variants() {
        let s = ScenarioSpec::from_toml(SINE).unwrap();
        s.validate().unwrap();
        assert_eq!(s.variants.len(), 2);
        assert_eq!(s.variants[1].sync.law, SyncLaw::Asmc);
        assert_eq!(s.variants[1].sync.gains.k, Some(8.6));
        assert_eq!(s.variants[1].tracking.feedforward, FeedForward::Preview);
        assert!(s.variants[0].base.ifs && s.variants[0].base.gbc);
        let refs = s.references();
        assert_eq!(refs.len(), 1);
        assert_eq!(refs[0].0, Dof::Z);
    }

    #[test]
    fn unknown_field_is_an_error_naming_it() {
        let text = SINE.replace("freq_hz = 12.0", "freq_hz = 12.0\nfrequency = 3");
        let err = ScenarioSpec::from_toml(&text).unwrap_err().to_string();
        assert!(err.contains("frequency"), "{err}");
    }

    #[test]
    fn bad_values_name_the_field() {
        let s = ScenarioSpec::from_toml(&SINE.replace("duration_s = 2.0", "duration_s = -1")).unwrap();
        assert_eq!(
            s.validate().unwrap_err(),
            invalid("duration_s", "must be a positive number of seconds")
        );
        let s = ScenarioSpec::from_toml(&SINE.replace("freq_hz = 12.0", "freq_hz = 0.0")).unwrap();
        let err = s.validate().unwrap_err().to_string();
        assert!(err.contains("reference.z.freq_hz"), "{err}");
        let s = ScenarioSpec::from_toml(&SINE.replace("[reference.z]", "[reference.w]")).unwrap();
        assert!(s.validate().unwrap_err().to_string().contains("reference.w"));
    }

    #[test]
    fn names_that_leave_a_directory_or_repeat_are_refused() {
        for (from, to, field) in [
            ("name = \"t\"", "name = \"../../x\"", "name"),
            ("name = \"t\"", "name = \"\"", "name"),
            ("name = \"ASMC\"", "name = \"none\"", "variant[1].name"),
            ("name = \"ASMC\"", "name = \"a/b\"", "variant[1].name"),
            ("duration_s = 2.0", "duration_s = 1e20", "duration_s"),
        ] {
            let s = ScenarioSpec::from_toml(&SINE.replacen(from, to, 1)).unwrap();
            let e = s.validate().unwrap_err().to_string();
            assert!(e.contains(&format!("`{field}`")), "{to}: {e}");
        }
    }

    mod properties {
        use proptest::prelude::*;

        use super::super::*;
        use crate::test_support::{mutate, mutation};

        const EXAMPLES: [&str; 5] = [
            include_str!("../../../../examples/paper-sync-sine-12hz.toml"),
            include_str!("../../../../examples/paper-tracking-random.toml"),
            include_str!("../../../../examples/plant-step.toml"),
            include_str!("../../../../examples/paper-compound-elcentro.toml"),
            include_str!("../../../../examples/record-fit-elcentro.toml"),
        ];

        /// Parse, validate and, for a valid scenario, build a short piece of every reference
        /// that needs no file: nothing may panic.
        fn exercise(text: &str) {
            let Ok(spec) = ScenarioSpec::from_toml(text) else {
                return;
            };
            if spec.validate().is_err() {
                return;
            }
            let _ = spec.interlock.params(1e-3);
            let dt = 1e-3;
            let n = crate::limits::sample_count(spec.duration_s, dt)
                .unwrap_or(0)
                .clamp(2, 2000);
            // Files are stood in for by a short record and a short drive, so the record and
            // drive options (window, pads, taper, resampling) meet mutated values too; pads
            // past 10 s are left out to keep each case short.
            let record = crate::signals::record::Record::try_new(
                "r",
                0.02,
                (0..60).map(|k| 0.1 * (k as f64 * 0.7).sin()).collect(),
            )
            .ok()
            .map(crate::experiment::reference::SignalSource::Record);
            let drive = crate::experiment::reference::SignalSource::Drive(
                crate::signals::trajectory::Trajectory::from_position(
                    (0..50).map(|k| 1e-3 * (k as f64 * 0.3).sin()).collect(),
                    0.01,
                ),
            );
            for (dof, signal) in spec.references() {
                let source = match &signal {
                    SignalSpec::Record { pad_s, .. } if *pad_s > 10.0 => continue,
                    SignalSpec::Record { .. } => record.as_ref(),
                    SignalSpec::Drive { .. } => Some(&drive),
                    _ => None,
                };
                let _ =
                    crate::experiment::reference::signal_trajectory(dof, &signal, n, dt, spec.seed, source);
            }
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(1024))]

            #[test]
            fn arbitrary_text_never_panics(text in "(?s).{0,300}") {
                exercise(&text);
            }

            #[test]
            fn mutated_scenarios_never_panic(
                which in 0usize..EXAMPLES.len(),
                edits in prop::collection::vec(mutation(), 1..6),
            ) {
                exercise(&mutate(EXAMPLES[which], &edits));
            }
        }
    }
}
