//! One scenario variant (`[[variant]]`) plus the controller parameter file turned into the
//! [`ClosedLoopSetup`] that `run` and `tune-sync` both build the closed loop from.
//!
//! Precedence of the synchronization gains, per field: the variant's `sync = { .. }` value, then
//! the parameter file's `[sync.smc]` / `[sync.asmc]` (written by `tune-sync`), then Table 4
//! ([`SyncParams::paper_smc`] / [`SyncParams::paper_asmc`]). A gain given as a scalar applies to
//! every DOF (the diagonals of eq 17's 6x6 matrices are equal).
//!
//! Gravity-balance targets come from the plant's masses: `(m_platform + m_payload +
//! half of every specimen resting on the table) g / 4` per chamber (section 2.4).

use crate::control::base::{BaseLoopParams, BaseMode as LoopMode};
use crate::control::dob::{DobParams, QFilterKind};
use crate::control::gbc::GbcParams;
use crate::control::sync::{Switching, SyncParams};
use crate::plant::PlantParams;
use crate::types::{DofVec, N_DOF};

use super::closed_loop::{ClosedLoopSetup, TrackingSetup};
use super::params_file::{ControllerParamsFile, SyncGains};
use super::scenario::{BaseMode, FeedForward, SyncLaw, SyncSpec, VariantSpec};

/// Default Q-filter frequency of the disturbance observer, Hz (paper section 4.3: 48 Hz).
pub const DEFAULT_F_Q_HZ: f64 = 48.0;
/// Proportional gain of the `actuator-p` base mode, command per m of actuator error.
pub const DEFAULT_ACTUATOR_P_GAIN: f64 = 100.0;

/// Errors turning a variant into a controller setup, naming the variant's field.
#[derive(Debug, thiserror::Error)]
pub enum VariantError {
    #[error("variant `{variant}`, field `{field}`: {reason}")]
    Invalid {
        variant: String,
        field: String,
        reason: String,
    },
}

fn invalid(spec: &VariantSpec, field: &str, reason: impl ToString) -> VariantError {
    VariantError::Invalid {
        variant: spec.name.clone(),
        field: field.to_string(),
        reason: reason.to_string(),
    }
}

/// The sync parameters of a law with the gains of `gains` (absent fields keep `base`'s).
pub fn apply_gains(mut base: SyncParams, gains: &SyncGains) -> SyncParams {
    let set = |v: &mut DofVec, x: Option<f64>| {
        if let Some(x) = x {
            *v = DofVec::repeat(x);
        }
    };
    set(&mut base.k, gains.k);
    set(&mut base.beta, gains.beta);
    set(&mut base.eps, gains.eps);
    set(&mut base.tau, gains.tau);
    set(&mut base.lambda, gains.lambda);
    if let Some(w) = gains.boundary_layer {
        base.switching = Switching::BoundaryLayer { width: w };
    }
    base
}

/// The gains a [`SyncSpec`] writes inline.
fn inline_gains(spec: &SyncSpec) -> SyncGains {
    SyncGains {
        k: spec.k,
        beta: spec.beta,
        eps: spec.eps,
        tau: spec.tau,
        lambda: spec.lambda,
        boundary_layer: spec.boundary_layer,
    }
}

/// The synchronization parameters of a variant (None for `law = "none"`), validated.
pub fn sync_params_for(
    spec: &VariantSpec,
    params: &ControllerParamsFile,
) -> Result<Option<SyncParams>, VariantError> {
    let (defaults, tuned) = match spec.sync.law {
        SyncLaw::None => return Ok(None),
        SyncLaw::Smc => (SyncParams::paper_smc(), params.sync.smc),
        SyncLaw::Asmc => (SyncParams::paper_asmc(), params.sync.asmc),
    };
    let mut p = defaults;
    if let Some(t) = tuned {
        p = apply_gains(p, &t);
    }
    p = apply_gains(p, &inline_gains(&spec.sync));
    if spec.sync.law == SyncLaw::Smc {
        // Classical SMC is eq 17's form: eps = 0 selects it whatever a file says.
        p.eps = DofVec::zeros();
    }
    p.validate()
        .map_err(|e| invalid(spec, &format!("sync.{}", e.field), e))?;
    Ok(Some(p))
}

/// Payload mass resting on table `t`: its own payload plus half of every specimen linking it.
pub fn payload_mass(plant: &PlantParams, t: usize) -> f64 {
    let specimens: f64 = plant
        .specimens
        .iter()
        .filter(|s| s.table_a == t || s.table_b == t)
        .map(|s| 0.5 * (s.plate_mass + s.cylinder_mass))
        .sum();
    plant.table.payload.mass + specimens
}

/// The controller setup of one variant on `plant`, with the parameter file's tuned gains and
/// identified models. `tracked` marks the DOFs that get the tracking chain (those with a
/// reference).
pub fn setup_for(
    spec: &VariantSpec,
    params: &ControllerParamsFile,
    plant: &PlantParams,
    tracked: [bool; N_DOF],
) -> Result<ClosedLoopSetup, VariantError> {
    let ts = plant.period;
    let base = (0..plant.num_tables)
        .map(|t| {
            let mut b = BaseLoopParams::paper_defaults(ts);
            b.ifs_enabled = spec.base.ifs;
            b.gbc_enabled = spec.base.gbc;
            b.gbc = GbcParams::from_masses(plant.table.platform.mass, payload_mass(plant, t));
            b.mode = match spec.base.mode {
                BaseMode::Dof => LoopMode::Dof,
                BaseMode::ActuatorP => LoopMode::ActuatorP {
                    gain: DEFAULT_ACTUATOR_P_GAIN,
                },
            };
            b.validate()
                .map_err(|e| invalid(spec, &format!("base.{}", e.field), e))?;
            Ok(b)
        })
        .collect::<Result<Vec<_>, VariantError>>()?;
    let sync = sync_params_for(spec, params)?;
    let tr = &spec.tracking;
    let observer = if tr.dob {
        let f_q = tr.f_q_hz.unwrap_or(DEFAULT_F_Q_HZ);
        Some(
            DobParams::try_new(f_q, QFilterKind::Eq37, ts, 0)
                .map_err(|e| invalid(spec, "tracking.f_q_hz", e))?,
        )
    } else {
        None
    };
    let needs_models = tr.feedforward != FeedForward::None;
    let models = if needs_models {
        params
            .model_table(plant.num_tables)
            .map_err(|e| invalid(spec, "tracking.feedforward", format!("parameter file: {e}")))?
    } else {
        Vec::new()
    };
    Ok(ClosedLoopSetup {
        base,
        sync,
        tracking: TrackingSetup {
            feedforward: tr.feedforward,
            observer,
            models,
            tracked,
        },
        ts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::scenario::{ScenarioSpec, TrackingSpec};

    fn variant(law: SyncLaw, k: Option<f64>) -> VariantSpec {
        VariantSpec {
            name: "v".into(),
            base: Default::default(),
            sync: SyncSpec {
                law,
                k,
                ..Default::default()
            },
            tracking: TrackingSpec::default(),
        }
    }

    #[test]
    fn inline_gains_override_the_file_which_overrides_table_4() {
        let mut file = ControllerParamsFile::default();
        file.sync.asmc = Some(SyncGains {
            k: Some(3.0),
            beta: Some(0.5),
            ..Default::default()
        });
        let p = sync_params_for(&variant(SyncLaw::Asmc, Some(7.0)), &file)
            .unwrap()
            .unwrap();
        assert_eq!(p.k, DofVec::repeat(7.0)); // inline
        assert_eq!(p.beta, DofVec::repeat(0.5)); // file
        assert_eq!(p.eps, DofVec::repeat(4.0)); // Table 4 ASMC c
        assert!(
            sync_params_for(&variant(SyncLaw::None, None), &file)
                .unwrap()
                .is_none()
        );
        // SMC stays the classical law even if a file sets eps.
        file.sync.smc = Some(SyncGains {
            eps: Some(2.0),
            ..Default::default()
        });
        let p = sync_params_for(&variant(SyncLaw::Smc, None), &file)
            .unwrap()
            .unwrap();
        assert_eq!(p.eps, DofVec::zeros());
        assert_eq!(p.k, DofVec::repeat(6.4)); // Table 4 SMC k_s
    }

    #[test]
    fn a_bad_gain_names_the_variant_and_field() {
        let mut v = variant(SyncLaw::Asmc, None);
        v.sync.tau = Some(1.5);
        let e = setup_for(
            &v,
            &ControllerParamsFile::default(),
            &PlantParams::default(),
            [false; N_DOF],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("variant `v`") && e.contains("sync.tau"), "{e}");
    }

    #[test]
    fn gbc_targets_carry_table_and_half_the_specimen() {
        // Default plant: 5 t platform, 6 t specimen (5.7 t plates + 0.3 t cylinder) on two tables:
        // (5000 + 3000) * 9.8 / 4 = 19600 N per chamber (units::G = 9.8).
        let s = ScenarioSpec::from_toml("name='t'\nduration_s=1\n[[variant]]\nname='a'").unwrap();
        let setup = setup_for(
            &s.variants[0],
            &ControllerParamsFile::default(),
            &PlantParams::default(),
            [false; N_DOF],
        )
        .unwrap();
        assert_eq!(setup.base.len(), 2);
        let f = setup.base[1].gbc.target_force[0];
        assert!((f - 19600.0).abs() < 1e-6, "{f}");
        assert!(setup.sync.is_none());
    }
}
