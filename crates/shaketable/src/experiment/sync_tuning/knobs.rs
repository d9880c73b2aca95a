//! The tunable parameters of a law (the knobs), their first values and the optimizer's
//! coordinates, and the gains completed as the controller uses them.

use crate::control::sync::{DEFAULT_PERIOD, Switching, SyncParams};
use crate::paper::table4::{PAPER_ASMC, PAPER_SMC};
use crate::types::N_DOF;

use super::super::params_file::{ControllerParamsFile, SyncGains};
use super::super::scenario::{BaseSpec, SyncLaw, TrackingSpec, VariantSpec};
use super::super::variant::resolve_sync;
use super::SyncTuningError;

/// Highest surface-filter corner the tuner tries, Hz.
pub const MAX_FILTER_HZ: f64 = 200.0;

/// Every field of the gains of `law` as the controller would use them: `gains` where set, Table
/// 4's reaching gains where not (the paper's tuning starts from them), the library's lambda,
/// boundary layer and filter.
pub fn resolved_gains(law: SyncLaw, gains: &SyncGains) -> Result<SyncGains, SyncTuningError> {
    let table_4 = match law {
        SyncLaw::None => return Err(SyncTuningError::NothingToTune),
        SyncLaw::Smc => PAPER_SMC,
        SyncLaw::Asmc => PAPER_ASMC,
    };
    let spec = VariantSpec {
        name: "gains".into(),
        base: BaseSpec::default(),
        sync: SyncGains {
            law,
            ..gains.or(table_4)
        },
        tracking: TrackingSpec::default(),
    };
    let p: SyncParams = resolve_sync(
        &spec,
        &ControllerParamsFile::default(),
        DEFAULT_PERIOD,
        [false; N_DOF],
    )?
    .ok_or(SyncTuningError::NothingToTune)?;
    // The law is the caller's: tuned gains leave it out (a parameter file's table names it).
    Ok(SyncGains {
        law: SyncLaw::None,
        k: Some(p.k[0]),
        beta: Some(p.beta[0]),
        eps: Some(p.eps[0]),
        tau: Some(p.tau[0]),
        lambda: Some(p.lambda[0]),
        boundary_layer: match p.switching {
            Switching::BoundaryLayer { width } => Some(width),
            Switching::Sign => None,
        },
        filter_hz: p.filter.map(|f| f.corner_hz),
        integral_hz: (p.integral_hz[0] > 0.0).then_some(p.integral_hz[0]),
    })
}

/// The tunable parameters of a law, in the paper's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Knob {
    K,
    Beta,
    Eps,
    Tau,
    Lambda,
    FilterHz,
}

pub(super) fn knobs(law: SyncLaw) -> &'static [Knob] {
    match law {
        SyncLaw::Smc => &[Knob::K, Knob::Beta, Knob::Lambda, Knob::FilterHz],
        SyncLaw::Asmc => &[
            Knob::K,
            Knob::Beta,
            Knob::Eps,
            Knob::Tau,
            Knob::Lambda,
            Knob::FilterHz,
        ],
        SyncLaw::None => &[],
    }
}

pub(super) fn get(g: &SyncGains, knob: Knob) -> f64 {
    match knob {
        Knob::K => g.k,
        Knob::Beta => g.beta,
        Knob::Eps => g.eps,
        Knob::Tau => g.tau,
        Knob::Lambda => g.lambda,
        Knob::FilterHz => g.filter_hz,
    }
    .unwrap_or(0.0)
}

pub(super) fn set(g: &mut SyncGains, knob: Knob, v: f64) {
    let slot = match knob {
        Knob::K => &mut g.k,
        Knob::Beta => &mut g.beta,
        Knob::Eps => &mut g.eps,
        Knob::Tau => &mut g.tau,
        Knob::Lambda => &mut g.lambda,
        Knob::FilterHz => &mut g.filter_hz,
    };
    *slot = Some(v);
}

/// Settings of the tuning routines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TuningSettings {
    /// Factor each raise multiplies a gain by (manual procedure).
    pub raise_factor: f64,
    /// Raises tried per parameter at most (manual procedure).
    pub max_raises: usize,
    /// Closed-loop runs the optimizer may use.
    pub max_evaluations: usize,
}

impl Default for TuningSettings {
    fn default() -> Self {
        Self {
            raise_factor: 1.6,
            max_raises: 12,
            max_evaluations: 60,
        }
    }
}

/// First nonzero value tried when a gain is raised from zero.
pub(super) fn first_value(knob: Knob) -> f64 {
    match knob {
        Knob::K => 0.05,
        Knob::Beta => 0.01,
        Knob::Eps => 0.05,
        Knob::Tau => 0.5,
        Knob::Lambda => crate::control::sync::DEFAULT_LAMBDA,
        Knob::FilterHz => crate::control::sync::DEFAULT_FILTER_CORNER_HZ,
    }
}
