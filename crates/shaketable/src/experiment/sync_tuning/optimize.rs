//! Nelder-Mead in log-gain space, and the adaptive law's fair starts from SMC's optimum.

use crate::dsp::nelder_mead::minimize_batched;

use super::super::params_file::SyncGains;
use super::super::rig::map_tests;
use super::super::scenario::SyncLaw;
use super::cost::REJECTED_COST;
use super::knobs::{Knob, MAX_FILTER_HZ, TuningSettings, first_value, get, knobs, resolved_gains, set};
use super::{SyncEvaluation, SyncExperiment, SyncTuningError, SyncTuningResult};

/// Tau of the adaptive starts built by [`asmc_start_from_smc`]: near 1, so both adaptive terms
/// of eq 19 grow only slightly faster than eq 17's away from the matching point.
pub const ASMC_START_TAU: f64 = 0.9;
/// Matching points |σ| tried by [`asmc_fair_start`] (σ in surface units, 1 mm; tuned SMCs
/// ran at |σ| rms 2.1 and 46 on the random scenario, depending on lambda).
pub const ASMC_START_SIGMAS: [f64; 5] = [10.0, 30.0, 100.0, 300.0, 1000.0];

/// SMC's gains mapped into eq 19 so that the adaptive law equals eq 17 at `|σ| = sigma0`, with
/// `tau` given: `eps = sigma0^(-1/tau)`, `k' = k / 2`, `beta' = beta / (1 + sigma0^tau / eps)`,
/// so that `k' (1 + eps sigma0^(1/tau)) = k` and `beta' (1 + sigma0^tau / eps) = beta` (lambda,
/// boundary layer and filter kept). Below sigma0 eq 19 is gentler than eq 17, above it stronger
/// (the adaptive law's purpose: faster reaching far from the surface).
///
/// The optimizer works in ln(eps), so it cannot leave eps = 0 (the classical law): this gives
/// it an adaptive start that behaves like SMC's optimum where the law operates.
pub fn asmc_start_from_smc(smc: &SyncGains, sigma0: f64, tau: f64) -> Result<SyncGains, SyncTuningError> {
    let g = resolved_gains(SyncLaw::Smc, smc)?;
    let eps = sigma0.powf(-1.0 / tau);
    Ok(SyncGains {
        k: g.k.map(|k| k / 2.0),
        beta: g.beta.map(|b| b / (1.0 + sigma0.powf(tau) / eps)),
        eps: Some(eps),
        tau: Some(tau),
        ..g
    })
}

/// The best adaptive (eps > 0) start: SMC's gains mapped by [`asmc_start_from_smc`] at each of
/// [`ASMC_START_SIGMAS`] (tau [`ASMC_START_TAU`]), each run once (all at once); the lowest
/// cost wins, the first in that order on a tie (`None` when every one was rejected).
pub fn asmc_fair_start(
    exp: &SyncExperiment,
    smc: &SyncGains,
    baseline: &SyncEvaluation,
) -> Result<Option<(SyncGains, SyncEvaluation)>, SyncTuningError> {
    let starts = ASMC_START_SIGMAS
        .iter()
        .map(|&sigma0| asmc_start_from_smc(smc, sigma0, ASMC_START_TAU))
        .collect::<Result<Vec<_>, _>>()?;
    // The runs are independent: all at once, then judged in the order of the matching points.
    let runs = map_tests(exp.rig(), &starts, |g| {
        exp.evaluate(SyncLaw::Asmc, g, Some(baseline))
    });
    let mut best: Option<(SyncGains, SyncEvaluation)> = None;
    for (g, e) in starts.into_iter().zip(runs) {
        let e = e?;
        if e.cost < REJECTED_COST && best.as_ref().is_none_or(|b| e.cost < b.1.cost) {
            best = Some((g, e));
        }
    }
    Ok(best)
}

/// Map between gains and the optimizer's unconstrained coordinates: ln of k, beta, eps, lambda;
/// logit of tau.
pub(super) fn to_coords(law: SyncLaw, g: &SyncGains) -> Vec<f64> {
    knobs(law)
        .iter()
        .map(|&knob| {
            let v = get(g, knob);
            match knob {
                Knob::Tau => (v / (1.0 - v)).ln(),
                // eps = 0 (the manual search left the adaptive law off) starts at 1, where eq 19
                // is close to the classical law for |σ| < 1 (a small eps would blow the switching
                // term beta |σ|^tau / eps up).
                Knob::Eps if v == 0.0 => 0.0,
                // A zero gain (switched off by the manual search) starts from a small value.
                _ => v.max(first_value(knob) * 0.1).ln(),
            }
        })
        .collect()
}

pub(super) fn from_coords(law: SyncLaw, base: &SyncGains, x: &[f64]) -> SyncGains {
    let mut g = *base;
    for (&knob, &c) in knobs(law).iter().zip(x) {
        let v = match knob {
            Knob::Tau => 1.0 / (1.0 + (-c).exp()),
            // The filter corner stays well below Nyquist (the filter validates it).
            Knob::FilterHz => c.exp().min(MAX_FILTER_HZ),
            _ => c.exp(),
        };
        set(&mut g, knob, v);
    }
    g
}

/// Nelder-Mead in log-gain space from `start` (e.g. the manual result), at most
/// `settings.max_evaluations` runs. Rejected gain sets cost [`REJECTED_COST`], so the simplex
/// moves away from unstable regions. The start, the initial simplex and each shrink step are
/// evaluated in parallel (module doc, "Parallel runs"); `progress` gets the evaluation count.
pub fn tune_optimize(
    exp: &SyncExperiment,
    law: SyncLaw,
    start: &SyncGains,
    baseline: &SyncEvaluation,
    settings: &TuningSettings,
    progress: &mut dyn FnMut(usize),
) -> Result<SyncTuningResult, SyncTuningError> {
    if law == SyncLaw::None {
        return Err(SyncTuningError::NothingToTune);
    }
    let start = resolved_gains(law, start)?;
    let x0 = to_coords(law, &start);
    let mut error = None;
    let mut evaluations = 0;
    let mut best: Option<(f64, SyncEvaluation, SyncGains)> = None;
    // The start itself is a candidate (the optimizer never returns worse than it was given):
    // it is evaluated first, with the initial simplex.
    let mut with_start = true;
    // Each batch of the optimizer (initial simplex, shrink step) is a set of independent runs:
    // they run at once and are then taken in the optimizer's order, so the accepted points,
    // the best one and the first error are those of a sequential evaluation.
    let mut f = |xs: &[Vec<f64>]| -> Vec<f64> {
        let mut candidates: Vec<SyncGains> = Vec::with_capacity(xs.len() + 1);
        let start_in_batch = std::mem::take(&mut with_start);
        if start_in_batch {
            candidates.push(start);
        }
        candidates.extend(xs.iter().map(|x| from_coords(law, &start, x)));
        let runs = map_tests(exp.rig(), &candidates, |g| exp.evaluate(law, g, Some(baseline)));
        let mut costs = Vec::with_capacity(xs.len());
        for (i, (g, run)) in candidates.into_iter().zip(runs).enumerate() {
            let is_start = start_in_batch && i == 0;
            if !is_start {
                progress(evaluations + 1);
            }
            evaluations += 1;
            let c = match run {
                Ok(e) => {
                    let c = e.cost;
                    if best.as_ref().is_none_or(|b| c < b.0) {
                        best = Some((c, e, g));
                    }
                    c
                }
                Err(err) => {
                    error.get_or_insert(err);
                    REJECTED_COST
                }
            };
            if !is_start {
                costs.push(c);
            }
        }
        costs
    };
    // Initial simplex: each gain x1.5 (tau: logit + 0.5).
    let step = vec![0.4; x0.len()];
    minimize_batched(&mut f, &x0, &step, settings.max_evaluations, 1e-4);
    if let Some(e) = error {
        return Err(e);
    }
    let (_, tuned, gains) = best.ok_or(SyncTuningError::NothingToTune)?;
    Ok(SyncTuningResult {
        law,
        gains: resolved_gains(law, &gains)?,
        tuned,
        evaluations,
    })
}
