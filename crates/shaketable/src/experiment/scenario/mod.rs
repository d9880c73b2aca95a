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

use crate::plant::PlantParams;
use crate::types::Dof;

mod error;
mod interlock;
mod resolved;
mod signal;
pub mod variant;

pub use error::ScenarioError;
use error::invalid;
pub use interlock::InterlockSpec;
pub use resolved::{ResolveError, ResolvedScenario, ResolvedVariant, ScenarioInputs};
use signal::validate_signal;
pub use signal::{Resample, SignalSpec};

pub use crate::control::closed_loop::FeedForward;
pub use crate::control::sync::{SyncGains, SyncLaw};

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
    /// The synchronization law and its gains (`sync = { law, k, beta, ... }`); gains absent
    /// here come from the parameter file (`tune-sync`); with neither, the variant is refused
    /// ([`crate::experiment::variant::resolve_sync`]).
    #[serde(default)]
    pub sync: SyncGains,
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

#[cfg(test)]
mod tests;
