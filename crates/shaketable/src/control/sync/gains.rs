//! The synchronization gains as a scenario or a parameter file writes them: the law and its
//! constants, each checked when the TOML is read.

use crate::validate::Rule;
use serde::{Deserialize, Deserializer, Serialize};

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

impl SyncLaw {
    /// True for `none` (no synchronization control).
    pub fn is_none(&self) -> bool {
        *self == SyncLaw::None
    }
}

/// Reaching-law gains of one law (eq 19), the one gain type of the project: a scenario's inline
/// `sync = { law, k, beta, ... }` and the parameter file's `[sync.smc]` / `[sync.asmc]` are read
/// straight into it (unknown keys refused, every value checked as it is read, the error naming
/// the key), and the variant's resolution turns it into the law's [`super::SyncParams`] in one
/// step ([`crate::experiment::variant::resolve_sync`]). The same value applies to every
/// synchronized DOF.
///
/// Units (σ is the normalised surface in mm, the correction in units of 0.1 mm; module doc of
/// `control::sync`): `k` is 0.1 mm of correction per mm of surface (Table 4's 8.6 = 0.86 mm/mm;
/// tuned values on this plant are ~0.04), `beta` the switching amplitude in 0.1 mm, `eps`
/// dimensionless (0 = classical SMC), `tau` dimensionless in [0, 1), `lambda` rad/s,
/// `boundary_layer` in mm of surface, `filter_hz` and `integral_hz` Hz. k, beta (and eps, tau
/// for ASMC) have no default: they come from `tune-sync` or the scenario. lambda,
/// boundary_layer and filter_hz default to the library's values (`DEFAULT_LAMBDA`,
/// `DEFAULT_BOUNDARY_LAYER`, `DEFAULT_FILTER_CORNER_HZ`).
///
/// `law` is a variant's choice (default `none`); in a parameter file the table's name is the
/// law (`law`, when written there, must agree with it) and tuned gains leave it out.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncGains {
    #[serde(default, skip_serializing_if = "SyncLaw::is_none")]
    pub law: SyncLaw,
    /// k_s, >= 0.
    #[serde(default, deserialize_with = "k")]
    pub k: Option<f64>,
    /// beta_s, >= 0.
    #[serde(default, deserialize_with = "beta")]
    pub beta: Option<f64>,
    /// eps (= c), >= 0 (0: the classical law).
    #[serde(default, deserialize_with = "eps")]
    pub eps: Option<f64>,
    /// tau (= gamma), in [0, 1) (above 0 when eps > 0, checked with the law).
    #[serde(default, deserialize_with = "tau")]
    pub tau: Option<f64>,
    /// lambda of eq 16, rad/s, > 0.
    #[serde(default, deserialize_with = "lambda")]
    pub lambda: Option<f64>,
    /// Boundary-layer width, units of σ, > 0.
    #[serde(default, deserialize_with = "boundary_layer")]
    pub boundary_layer: Option<f64>,
    /// Corner of the surface low-pass, Hz, > 0 (`control::sync::SurfaceFilter`).
    #[serde(default, deserialize_with = "filter_hz")]
    pub filter_hz: Option<f64>,
    /// Crossover of the integral action on the sync position error, Hz, >= 0 (`control::sync`,
    /// "Integral action"; absent or 0: none).
    #[serde(default, deserialize_with = "integral_hz")]
    pub integral_hz: Option<f64>,
}

/// Read the optional number of key `key` and check it with `ok`, the error naming the key and
/// saying what it `must` be.
fn checked<'de, D: Deserializer<'de>>(
    d: D,
    key: &str,
    ok: fn(f64) -> bool,
    must: &str,
) -> Result<Option<f64>, D::Error> {
    let v = Option::<f64>::deserialize(d)?;
    match v {
        Some(x) if !ok(x) => Err(serde::de::Error::custom(format!(
            "sync.{key} must be {must} (got {x})"
        ))),
        _ => Ok(v),
    }
}

fn non_negative(x: f64) -> bool {
    Rule::NonNegative.holds(x)
}

fn positive(x: f64) -> bool {
    Rule::Positive.holds(x)
}

/// One checked reader per key (serde's `deserialize_with` does not pass the key).
macro_rules! checked_key {
    ($($key:ident: $ok:ident, $must:literal;)*) => {
        $(
            fn $key<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
                checked(d, stringify!($key), $ok, $must)
            }
        )*
    };
}

fn unit_interval(x: f64) -> bool {
    (0.0..1.0).contains(&x)
}

checked_key! {
    k: non_negative, "a finite number >= 0";
    beta: non_negative, "a finite number >= 0";
    eps: non_negative, "a finite number >= 0";
    tau: unit_interval, "a number in [0, 1)";
    lambda: positive, "a positive finite number";
    boundary_layer: positive, "a positive finite number";
    filter_hz: positive, "a positive finite number";
    integral_hz: non_negative, "a finite number >= 0";
}

impl SyncGains {
    /// No law, no gain set.
    pub const EMPTY: SyncGains = SyncGains {
        law: SyncLaw::None,
        k: None,
        beta: None,
        eps: None,
        tau: None,
        lambda: None,
        boundary_layer: None,
        filter_hz: None,
        integral_hz: None,
    };

    /// Field by field: `self`'s value where it has one, else `fallback`'s (the law too, `none`
    /// counting as unset).
    pub fn or(self, fallback: SyncGains) -> SyncGains {
        SyncGains {
            law: if self.law.is_none() {
                fallback.law
            } else {
                self.law
            },
            k: self.k.or(fallback.k),
            beta: self.beta.or(fallback.beta),
            eps: self.eps.or(fallback.eps),
            tau: self.tau.or(fallback.tau),
            lambda: self.lambda.or(fallback.lambda),
            boundary_layer: self.boundary_layer.or(fallback.boundary_layer),
            filter_hz: self.filter_hz.or(fallback.filter_hz),
            integral_hz: self.integral_hz.or(fallback.integral_hz),
        }
    }

    /// The tuned gains of `law` in a parameter file's `[sync.<law>]` (read as [`SyncGains`]; a
    /// `law` written there must be `law`), refused naming the key otherwise.
    pub fn deserialize_for<'de, D: Deserializer<'de>>(
        d: D,
        law: SyncLaw,
    ) -> Result<Option<SyncGains>, D::Error> {
        let g = Option::<SyncGains>::deserialize(d)?;
        match g {
            Some(g) if !g.law.is_none() && g.law != law => Err(serde::de::Error::custom(format!(
                "law: the table of the {law:?} gains says law = {:?}",
                g.law
            ))),
            _ => Ok(g),
        }
    }
}
