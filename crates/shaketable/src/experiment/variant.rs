//! From a scenario's variant specification (plus the controller parameter file) to the
//! [`ClosedLoopSetup`] that `run`, `tune-sync`, `commission` and `control` all build the same way.
//!
//! Precedence of every synchronization gain: the variant's own value in the scenario, then the
//! tuned value in the parameter file, then the library default (the paper's Table 4).

use crate::control::base::{BaseLoopParams, BaseMode as LoopMode};
use crate::control::base_design::BaseDesign;
use crate::control::dob::{DobParams, QFilterKind};
use crate::control::sync::{SurfaceFilter, Switching, SyncParams};
use crate::plant::PlantParams;
use crate::types::{DofVec, N_DOF};

use super::params_file::{ControllerParamsFile, ObserverChoice, ObserverSection, ParamsFileError, SyncGains};
use super::scenario::{BaseMode, FeedForward, SyncLaw, SyncSpec, VariantSpec};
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
#[derive(Debug, thiserror::Error)]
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

fn overlay(base: &mut SyncParams, g: &SyncGains) {
    if let Some(k) = g.k {
        base.k = DofVec::repeat(k);
    }
    if let Some(b) = g.beta {
        base.beta = DofVec::repeat(b);
    }
    if let Some(e) = g.eps {
        base.eps = DofVec::repeat(e);
    }
    if let Some(t) = g.tau {
        base.tau = DofVec::repeat(t);
    }
    if let Some(l) = g.lambda {
        base.lambda = DofVec::repeat(l);
    }
    if let Some(w) = g.boundary_layer {
        base.switching = Switching::BoundaryLayer { width: w };
    }
    if let Some(f) = g.filter_hz {
        base.filter = Some(SurfaceFilter {
            corner_hz: f,
            ..base.filter.unwrap_or_default()
        });
    }
}

/// The synchronization parameters of a variant (None: no sync control).
pub fn sync_params(spec: &SyncSpec, params: &ControllerParamsFile) -> Option<SyncParams> {
    let (mut p, tuned) = match spec.law {
        SyncLaw::None => return None,
        SyncLaw::Smc => (SyncParams::paper_smc(), params.sync.smc),
        SyncLaw::Asmc => (SyncParams::paper_asmc(), params.sync.asmc),
    };
    if let Some(t) = tuned {
        overlay(&mut p, &t);
    }
    overlay(&mut p, &spec.gains());
    if spec.law == SyncLaw::Smc {
        // The classical law of eq 17 (c = gamma = 0 means eq 17: docs/paper-errata.md, "Eqs 17-19").
        p.eps = DofVec::zeros();
        p.tau = DofVec::zeros();
    }
    Some(p)
}

/// The synchronization parameters of a variant (None for `law = "none"`), validated.
pub fn sync_params_for(
    spec: &VariantSpec,
    params: &ControllerParamsFile,
) -> Result<Option<SyncParams>, VariantError> {
    let p = sync_params(&spec.sync, params);
    if let Some(s) = &p {
        s.validate().map_err(|e| VariantError::Invalid {
            variant: spec.name.clone(),
            reason: format!("sync: {e}"),
        })?;
    }
    Ok(p)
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

/// Build the closed-loop setup of one variant for a plant; `tracked` marks the DOFs that have
/// a reference (they get the tracking chain when the variant asks for one).
pub fn setup_for(
    spec: &VariantSpec,
    params: &ControllerParamsFile,
    plant: &PlantParams,
    tracked: [bool; N_DOF],
) -> Result<ClosedLoopSetup, VariantError> {
    let ts = plant.period;
    let invalid = |reason: String| VariantError::Invalid {
        variant: spec.name.clone(),
        reason,
    };
    // Gains designed for this plant, per table (masses, payload share, real valve flow gains:
    // `control::base_design`, from the plant's own description), then the variant's switches.
    let mut base = Vec::with_capacity(plant.num_tables);
    let built =
        crate::plant::MultiTablePlant::try_new(plant.clone()).map_err(|e| invalid(format!("plant: {e}")))?;
    for t in 0..plant.num_tables {
        let description = built
            .describe_table(t)
            .map_err(|e| invalid(format!("plant: {e}")))?;
        let mut b = BaseLoopParams::designed(&description, &BaseDesign::default())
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
    let mut sync = sync_params_for(spec, params)?;
    if let Some(s) = &mut sync {
        // The law acts on the DOFs that have a reference (all translations when none has).
        s.period = ts;
        if tracked.iter().any(|&t| t) {
            s.active = tracked;
        }
    }
    let observer = match observer_choice(spec, params) {
        Some(ObserverChoice::FQ(f_q, _)) => Some(
            DobParams::try_new(f_q, QFilterKind::Eq37, ts, 0)
                .map_err(|e| invalid(format!("tracking: {e}")))?,
        ),
        Some(ObserverChoice::LeftOut) | None => None,
    };
    let models = params
        .model_table(plant.num_tables)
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
        ts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::scenario::ScenarioSpec;

    fn variant(text: &str) -> VariantSpec {
        let s = format!("name = \"t\"\nduration_s = 1.0\n[[variant]]\nname = \"v\"\n{text}");
        ScenarioSpec::from_toml(&s).unwrap().variants.remove(0)
    }

    #[test]
    fn sync_gains_take_the_variant_then_the_file_then_table_4() {
        let mut file = ControllerParamsFile::default();
        file.sync.asmc = Some(SyncGains {
            k: Some(3.0),
            beta: Some(0.5),
            ..Default::default()
        });
        let v = variant("sync = { law = \"asmc\", beta = 0.7 }");
        let p = sync_params(&v.sync, &file).unwrap();
        assert_eq!(p.k[2], 3.0); // from the file
        assert_eq!(p.beta[2], 0.7); // from the variant
        assert_eq!(p.eps[2], 4.0); // Table 4
        assert_eq!(p.tau[2], 0.6);
    }

    #[test]
    fn smc_is_the_classical_law() {
        let v = variant("sync = { law = \"smc\" }");
        let p = sync_params(&v.sync, &ControllerParamsFile::default()).unwrap();
        assert_eq!((p.k[0], p.beta[0], p.eps[0]), (6.4, 0.95, 0.0));
        assert!(sync_params(&variant("").sync, &ControllerParamsFile::default()).is_none());
    }

    #[test]
    fn feed_forward_without_a_model_is_refused_when_the_loop_is_built() {
        let v = variant("tracking = { feedforward = \"causal\" }");
        let plant = PlantParams::default();
        let mut tracked = [false; N_DOF];
        tracked[2] = true;
        let setup = setup_for(&v, &ControllerParamsFile::default(), &plant, tracked).unwrap();
        let reference = vec![crate::control::dof_state::DofState::default(); 10];
        let err = crate::control::closed_loop::ClosedLoop::try_new(&setup, reference).unwrap_err();
        assert!(err.to_string().contains("commission"), "{err}");
    }
}
