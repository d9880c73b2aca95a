//! From a scenario's variant specification (plus the controller parameter file) to the
//! [`ClosedLoopSetup`] that `run`, `tune-sync`, `commission` and `control` all build the same way.
//!
//! Precedence of every synchronization gain: the variant's own value in the scenario, then the
//! tuned value in the parameter file ([`resolve_sync`]); the reaching gains have no default.

use crate::control::base::{BaseLoopParams, BaseMode as LoopMode};
use crate::control::base_design::{BaseDesign, TableDescription};
use crate::control::dob::{DobParams, QFilterKind};
use crate::control::sync::{SurfaceFilter, Switching, SyncParams};
use crate::types::{DofVec, N_DOF};

use super::super::params_file::{ControllerParamsFile, ObserverChoice, ObserverSection, ParamsFileError};
use super::{BaseMode, FeedForward, SyncLaw, VariantSpec};
use crate::control::closed_loop::{ClosedLoopSetup, TrackingSetup};

/// Default f_q of the disturbance observer, Hz (paper section 4.4: "f_q ... is 48 Hz").
pub const DEFAULT_F_Q_HZ: f64 = 48.0;
/// Gain of the per-actuator proportional smoke-test loop, valve command per metre of error.
/// A P loop on a valve-cylinder has no damping of its own: it is stable only while
/// Kq K < 2 zeta w_h of the oil column (zeta ~ 0.1 or less), so the gain is low: crossover
/// Kq K / (2 pi) = 0.9 Hz with the vertical Kq of 0.55 m/s. Measured on the loaded dual table
/// (`examples/plant-step.toml`, `run --no-interlocks`): K = 20 grows a 29 Hz horizontal
/// oscillation after the step (X1 valve command rms 0.0004 -> 0.019 over 10 s, the interlock
/// trips at 2.2 g after 4.6 s); K = 10 settles (rms 2e-5 after 1 s).
pub const ACTUATOR_P_GAIN: f64 = 10.0;

/// Errors building a variant, naming the variant and the field.
#[derive(Debug, Clone, thiserror::Error)]
pub enum VariantError {
    #[error("variant `{variant}`: {reason}")]
    Invalid { variant: String, reason: String },
    #[error("variant `{variant}`: parameter file: {source}")]
    Params {
        variant: String,
        #[source]
        source: ParamsFileError,
    },
}

/// The synchronization parameters of a variant (None for `law = "none"`), resolved and
/// validated in one step: every gain from the variant's inline `sync = { ... }`, else from the
/// parameter file's tuned `[sync.<law>]`; lambda, the boundary layer and the surface filter
/// default to the library's values; `period_s` and the DOFs the law acts on (`active`: the DOFs
/// with a reference, or the translations when none has one) are set before validation, and
/// nothing changes the parameters after it. k and beta (and eps, tau for ASMC) have no default:
/// without them the variant is refused with a message naming `tune-sync` (Table 4's own gains
/// are worse than no sync on this plant, docs/sync-results.md).
pub fn resolve_sync(
    spec: &VariantSpec,
    params: &ControllerParamsFile,
    period_s: f64,
    tracked: [bool; N_DOF],
) -> Result<Option<SyncParams>, VariantError> {
    let invalid = |reason: String| VariantError::Invalid {
        variant: spec.name.clone(),
        reason,
    };
    let (tuned, name) = match spec.sync.law {
        SyncLaw::None => return Ok(None),
        SyncLaw::Smc => (params.sync.smc, "smc"),
        SyncLaw::Asmc => (params.sync.asmc, "asmc"),
    };
    let g = spec.sync.or(tuned.unwrap_or_default());
    let classical = spec.sync.law == SyncLaw::Smc;
    // Eq 17 has no eps, tau (c = gamma = 0 means eq 17: docs/paper-errata.md, "Eqs 17-19").
    let adaptive = if classical {
        Some((0.0, 0.0))
    } else {
        g.eps.zip(g.tau)
    };
    let (Some(k), Some(beta), Some((eps, tau))) = (g.k, g.beta, adaptive) else {
        let required: &[(&str, Option<f64>)] = if classical {
            &[("k", g.k), ("beta", g.beta)]
        } else {
            &[("k", g.k), ("beta", g.beta), ("eps", g.eps), ("tau", g.tau)]
        };
        let missing: Vec<&str> = required
            .iter()
            .filter(|(_, v)| v.is_none())
            .map(|(n, _)| *n)
            .collect();
        return Err(invalid(format!(
            "no tuned {} gains ({} missing): tune them with `shaketable tune-sync SCENARIO.toml --out PARAMS.toml` and name that file in the scenario's `params`, or set them in the variant's `sync = {{ ... }}`",
            name.to_uppercase(),
            missing.join(", ")
        )));
    };
    let defaults = SyncParams::from_reaching(k, beta, eps, tau);
    let p = SyncParams {
        lambda: g.lambda.map_or(defaults.lambda, DofVec::repeat),
        switching: g
            .boundary_layer
            .map_or(defaults.switching, |width| Switching::BoundaryLayer { width }),
        filter: match g.filter_hz {
            Some(corner_hz) => Some(SurfaceFilter {
                corner_hz,
                ..defaults.filter.unwrap_or_default()
            }),
            None => defaults.filter,
        },
        period_s,
        integral_hz: g.integral_hz.map_or(defaults.integral_hz, DofVec::repeat),
        active: if tracked.iter().any(|&t| t) {
            tracked
        } else {
            defaults.active
        },
        ..defaults
    };
    p.validate().map_err(|e| invalid(format!("sync: {e}")))?;
    Ok(Some(p))
}

/// The observer a variant runs with (None: the variant has no DOB): the scenario's `f_q_hz`,
/// else the f_q commissioning chose for the variant's inverse form (`[observer]` of the
/// parameter file; left out when the check found none), else the paper's 48 Hz. A DOB without
/// inverse is not covered by the check and uses the scenario's value or 48 Hz.
pub fn observer_choice(spec: &VariantSpec, params: &ControllerParamsFile) -> Option<ObserverChoice> {
    if !spec.tracking.dob {
        return None;
    }
    let form = spec.tracking.feedforward;
    // Without an inverse no check applies: an unchecked, empty section gives scenario or default.
    let section = match form {
        FeedForward::None => ObserverSection::default(),
        _ => params.observer,
    };
    Some(section.choose(form == FeedForward::Preview, spec.tracking.f_q_hz, DEFAULT_F_Q_HZ))
}

/// Build the closed-loop setup of one variant for a rig described by `tables` (one
/// [`TableDescription`] per table: what a lab knows or measures of its tables, written by the
/// simulated plant's [`crate::plant::describe_tables`] or read from a rig file); `tracked` marks
/// the DOFs that have a reference (they get the tracking chain when the variant asks for one).
pub fn setup_for(
    spec: &VariantSpec,
    params: &ControllerParamsFile,
    tables: &[TableDescription],
    tracked: [bool; N_DOF],
) -> Result<ClosedLoopSetup, VariantError> {
    let invalid = |reason: String| VariantError::Invalid {
        variant: spec.name.clone(),
        reason,
    };
    let Some(first) = tables.first() else {
        return Err(invalid("the rig describes no table".into()));
    };
    let ts = first.period_s;
    if let Some((t, d)) = tables.iter().enumerate().find(|(_, d)| d.period_s != ts) {
        return Err(invalid(format!(
            "table {} runs at {} s per period, table 1 at {ts} s",
            t + 1,
            d.period_s
        )));
    }
    // Gains designed for each table (masses, payload share, real valve flow gains:
    // `control::base_design`, from the table's description), then the variant's switches.
    let mut base = Vec::with_capacity(tables.len());
    for (t, description) in tables.iter().enumerate() {
        let mut b = BaseLoopParams::designed(description, &BaseDesign::default())
            .map_err(|e| invalid(format!("base loop of table {}: {e}", t + 1)))?;
        b.ifs_enabled = spec.base.ifs;
        b.gbc_enabled = spec.base.gbc;
        if !spec.base.zero {
            b.feedback_zero_samples = 0;
        }
        b.mode = match spec.base.mode {
            BaseMode::Dof => LoopMode::Dof,
            BaseMode::ActuatorP => LoopMode::ActuatorP {
                gain: ACTUATOR_P_GAIN,
            },
        };
        b.validate().map_err(|e| invalid(e.to_string()))?;
        base.push(b);
    }
    let sync = resolve_sync(spec, params, ts, tracked)?;
    let observer = match observer_choice(spec, params) {
        Some(ObserverChoice::FQ(f_q, _)) => Some(
            DobParams::try_new(f_q, QFilterKind::Eq37, ts, 0)
                .map_err(|e| invalid(format!("tracking: {e}")))?,
        ),
        Some(ObserverChoice::LeftOut) | None => None,
    };
    let models = params
        .model_table(tables.len(), ts)
        .map_err(|source| VariantError::Params {
            variant: spec.name.clone(),
            source,
        })?;
    Ok(ClosedLoopSetup {
        base,
        sync,
        tracking: TrackingSetup {
            feedforward: spec.tracking.feedforward,
            observer,
            models,
            tracked,
            band_limit_hz: spec.tracking.band_limit_hz,
            ..Default::default()
        },
        period_s: ts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::params_file::SyncGains;
    use crate::experiment::scenario::ScenarioSpec;
    use crate::plant::PlantParams;

    fn variant(text: &str) -> VariantSpec {
        let s = format!("name = \"t\"\nduration_s = 1.0\n[[variant]]\nname = \"v\"\n{text}");
        ScenarioSpec::from_toml(&s).unwrap().variants.remove(0)
    }

    const NONE_TRACKED: [bool; N_DOF] = [false; N_DOF];

    #[test]
    fn sync_gains_take_the_variant_then_the_file() {
        let mut file = ControllerParamsFile::default();
        file.sync.asmc = Some(SyncGains {
            k: Some(3.0),
            beta: Some(0.5),
            eps: Some(0.2),
            tau: Some(0.4),
            ..Default::default()
        });
        let v = variant("sync = { law = \"asmc\", beta = 0.7 }");
        let p = resolve_sync(&v, &file, 1e-3, NONE_TRACKED).unwrap().unwrap();
        assert_eq!(p.k[2], 3.0); // from the file
        assert_eq!(p.beta[2], 0.7); // from the variant
        assert_eq!((p.eps[2], p.tau[2]), (0.2, 0.4));
        assert_eq!(
            p.active,
            [true, true, true, false, false, false],
            "no reference: translations"
        );
    }

    #[test]
    fn without_tuned_gains_the_variant_is_refused_naming_tune_sync() {
        let v = variant("sync = { law = \"asmc\" }");
        let e = resolve_sync(&v, &ControllerParamsFile::default(), 1e-3, NONE_TRACKED).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("tune-sync") && text.contains("k, beta, eps, tau"),
            "{text}"
        );
        // SMC needs only k and beta.
        let v = variant("sync = { law = \"smc\", k = 1.0 }");
        let text = resolve_sync(&v, &ControllerParamsFile::default(), 1e-3, NONE_TRACKED)
            .unwrap_err()
            .to_string();
        assert!(text.contains("(beta missing)"), "{text}");
    }

    #[test]
    fn smc_is_the_classical_law_and_none_has_no_parameters() {
        let v = variant("sync = { law = \"smc\", k = 6.4, beta = 0.95, eps = 3.0 }");
        let mut tracked = NONE_TRACKED;
        tracked[2] = true;
        let p = resolve_sync(&v, &ControllerParamsFile::default(), 1e-3, tracked)
            .unwrap()
            .unwrap();
        assert_eq!((p.k[0], p.beta[0], p.eps[0], p.tau[0]), (6.4, 0.95, 0.0, 0.0));
        assert_eq!(p.active, tracked);
        assert!(
            resolve_sync(&variant(""), &ControllerParamsFile::default(), 1e-3, tracked)
                .unwrap()
                .is_none()
        );
    }

    #[test]
    fn feed_forward_without_a_model_is_refused_when_the_loop_is_built() {
        let v = variant("tracking = { feedforward = \"causal\" }");
        let tables = crate::plant::describe_tables(&PlantParams::default()).unwrap();
        let mut tracked = [false; N_DOF];
        tracked[2] = true;
        let setup = setup_for(&v, &ControllerParamsFile::default(), &tables, tracked).unwrap();
        let reference = vec![crate::control::dof_state::DofState::default(); 10];
        let err = crate::control::closed_loop::ClosedLoop::try_new(&setup, reference).unwrap_err();
        assert!(err.to_string().contains("commission"), "{err}");
    }
}
