//! The five-step commissioning procedure of section 3, on a rig ([`super::rig`]: the simulated
//! plant, or a real one over the link).
//!
//! 1. **Synchronization gains**: taken from the controller parameter file (written by
//!    `tune-sync`) or the library defaults (Table 4's ASMC, [`SyncParams::paper_asmc`]); the
//!    caller passes the resulting [`SyncParams`].
//! 2. **Identify each table's closed loop** with the sync control on: the reference `r` of one DOF
//!    (others held at zero) is a band-limited random signal (+-1 mm, 0.1-100 Hz by default), and an
//!    ARX model (eq 20) from `r` to the *measured* DOF pose (what the controller sees, `H_h` times
//!    the LVDTs) is fitted by recursive least squares (eq 23) with batch least squares beside it.
//!    Default orders as the paper's eq 43: `na = 6`, `nb = 7`, delay 0 (6 zeros, 6 poles). Both
//!    fits are held to the DC gain `B(1)/A(1) = 1` by default ([`CommissionParams::dc_gain`]):
//!    the position loop settles where it is told.
//! 3. **Design the ZPETC inverses** (eqs 24-28) of the installed models.
//! 4. **Install them** into the parameter file ([`ControllerParamsFile::set_model`]).
//! 5. **Add the disturbance observer** (eq 37 with f_q = 48 Hz by default, Fig. 12).
//!
//! Identification works in mm on both sides (the model is dimensionless), after removing each
//! record's mean over the identification window (the ARX model of eq 20 has no constant term, and
//! the measured pose carries sensor offsets). The procedure identifies whatever loop it is given,
//! so it adapts to retuned base or sync loops.
//!
//! Beside the ARX fit, the report compares each model's frequency response with an independent
//! Welch H1 estimate ([`crate::analysis::frf`]) of the same record, and a verification run plays a
//! reference with the variants of [`tracking_variants`].
//!
//! On a rig that plays tests concurrently (identical simulated rigs), independent runs go at
//! once on the current rayon pool (the caller sizes it with `ThreadPool::install`): the
//! identification runs of the DOFs, the observer check's in-phase and anti-phase runs, the f_q
//! tuning runs and the verification variants. Every run is on its own rig and its signal from
//! its own seed, and the results are taken in the sequential order, so the report is the same
//! for any number of threads. On one rig (a real table) the same runs are played one after the
//! other in that order.
//!
//! Files: `params` (the parameters), `error`, `target` (the loop commissioned and how a test is
//! played), `identification` (steps 2-3), `observer_check` (step 5's check and choice of f_q),
//! `verification` (the tracking variants), `report`; the procedure here.

use nalgebra::Complex;
use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::frf::{FrfEstimate, welch_h1};
use crate::analysis::phase::wrap_deg;
use crate::control::dob::{DobParams, QFilterKind};
use crate::control::dof_state::DofState;
use crate::control::zpetc::{GainCompensationParams, Zpetc};
use crate::dsp::filter::{BandType, Butterworth, sosfilt};
use crate::dsp::tf::DiscreteTf;
use crate::ident::{
    ArxModel, CovarianceReset, Rls, RlsParams, batch_least_squares, batch_least_squares_dc, fit_percent, rms,
};
use crate::types::{Dof, DofVec, N_DOF};

use super::params_file::ControllerParamsFile;
use super::rig::{RigTest, join_tests, map_tests};
use super::runner::RunError;
use super::scenario::FeedForward;
use crate::control::closed_loop::{ClosedLoopSetup, OBSERVER_MEASUREMENT_LAG, ObserverModel, TrackingSetup};
use crate::control::reference_samples::ReferenceSamples;

mod error;
mod identification;
mod observer_check;
mod params;
mod report;
mod target;
mod verification;

pub use error::CommissionError;
use error::{param, step_err};
pub use identification::*;
pub use observer_check::*;
pub use params::*;
pub use report::*;
pub use target::*;
pub use verification::*;

/// The five steps. Models are written into `file` (replacing earlier ones for the same table
/// and DOF); `verification` (reference, samples left out of the metrics) is played with the
/// tracking variants of [`tracking_variants`] when given.
pub fn commission(
    target: &CommissionTarget,
    params: &CommissionParams,
    file: &mut ControllerParamsFile,
    verification: Option<(&ReferenceSamples, usize)>,
) -> Result<(CommissionReport, Vec<IdentificationRecord>), CommissionError> {
    let dt = target.rig.period();
    params.validate(dt)?;
    if target.base.len() != target.rig.num_tables() {
        return Err(param(
            "base",
            format!(
                "{} base loops for {} tables",
                target.base.len(),
                target.rig.num_tables()
            ),
        ));
    }
    // Step 1: the sync law is the caller's (params file or Table 4).
    if let Some(s) = &target.sync {
        s.validate().map_err(|e| step_err(1, e))?;
    }
    let z = Dof::Z.index();
    let gains = target.sync.map(|s| (s.k[z], s.beta[z], s.eps[z], s.tau[z]));
    let mut models_out = Vec::new();
    let mut records = Vec::new();
    let mut table: Vec<[Option<DiscreteTf>; N_DOF]> =
        (0..target.rig.num_tables()).map(|_| Default::default()).collect();
    let mut tracked = [false; N_DOF];
    // Step 2: one identification run per DOF with sync on (independent runs, all at once).
    let runs = map_tests(target.rig, &params.dofs, |&dof| {
        identification_run(target, params, dof)
    });
    for (&dof, record) in params.dofs.iter().zip(runs) {
        let record = record?;
        // Steps 2-3: fit and inverse design of each table's record (independent, all at once);
        // step 4: install, in table order.
        let fits: Vec<_> = (0..table.len())
            .into_par_iter()
            .map(|t| identify(&record, t, params))
            .collect();
        for (t, (row, fit)) in table.iter_mut().zip(fits).enumerate() {
            let (model, tf) = fit?;
            file.set_model(t + 1, dof, &tf, Some(model_fit(&model)));
            row[dof.index()] = Some(tf);
            models_out.push(model);
        }
        tracked[dof.index()] = true;
        records.push(record);
    }
    // Step 5: the observer (its parameters go with the variant; verification uses them).
    let observer = params.observer(dt)?;
    let dofs: Vec<Dof> = params.dofs.clone();
    let observer_check = match &params.observer_check {
        Some(c) => Some(check_observer(target, params, c, &table, &dofs)?),
        None => None,
    };
    // Per form, the lowest f_q chosen over the DOFs (None if any DOF has none).
    let chosen = |form: FeedForward| -> Option<DobParams> {
        let Some(rep) = &observer_check else {
            return Some(observer);
        };
        let mut f_q = f64::INFINITY;
        for f in rep.forms.iter().filter(|f| f.feedforward == form) {
            f_q = f_q.min(f.chosen_f_q_hz?);
        }
        Some(DobParams {
            f_q_hz: f_q.min(params.f_q_hz),
            ..observer
        })
    };
    let observers = [chosen(FeedForward::Causal), chosen(FeedForward::Preview)];
    // Saved so that `run` uses the checked f_q (scenario `f_q_hz` absent).
    file.observer = crate::experiment::params_file::ObserverSection {
        checked: observer_check.is_some(),
        causal_f_q_hz: observers[0].map(|o| o.f_q_hz),
        preview_f_q_hz: observers[1].map(|o| o.f_q_hz),
    };
    let verification = match verification {
        Some((reference, skip)) => {
            verify_with_observers(target, &table, tracked, observers, reference, skip)?
        }
        None => Vec::new(),
    };
    let report = CommissionReport {
        sync: SyncUsed {
            source: target.sync_source.clone(),
            on: gains.is_some(),
            k: gains.map_or(0.0, |g| g.0),
            beta: gains.map_or(0.0, |g| g.1),
            eps: gains.map_or(0.0, |g| g.2),
            tau: gains.map_or(0.0, |g| g.3),
        },
        excitation: params.excitation,
        na: params.orders.na,
        nb: params.orders.nb,
        delay: params.orders.delay,
        forgetting: params.forgetting,
        p0: params.p0,
        dc_gain: params.dc_gain,
        models: models_out,
        f_q_hz: params.f_q_hz,
        observer_check,
        verification,
    };
    Ok((report, records))
}

fn model_fit(m: &IdentifiedModel) -> f64 {
    match m.installed {
        ModelSource::Rls => m.rls.fit_percent,
        ModelSource::Batch => m.batch.fit_percent,
    }
}
