//! The paper's manual tuning procedure, automated (module doc of [`super`]).

use super::super::params_file::SyncGains;
use super::super::scenario::SyncLaw;
use super::knobs::{Knob, TuningSettings, first_value, get, knobs, resolved_gains, set};
use super::{SyncEvaluation, SyncExperiment, SyncTuningError, SyncTuningResult};

/// The paper's manual procedure, automated: all gains from zero (tau from 0.5, the middle of its
/// range, and lambda from the default 2 pi 20 Hz, since neither can be zero), each raised in turn
/// by `raise_factor` while the cost keeps falling. Tau and lambda are also tried downwards
/// (dividing) when the first raise does not help. `progress` gets the evaluation count.
pub fn tune_manual(
    exp: &SyncExperiment,
    law: SyncLaw,
    baseline: &SyncEvaluation,
    settings: &TuningSettings,
    progress: &mut dyn FnMut(usize),
) -> Result<SyncTuningResult, SyncTuningError> {
    if law == SyncLaw::None {
        return Err(SyncTuningError::NothingToTune);
    }
    let mut gains = SyncGains {
        law: SyncLaw::None,
        k: Some(0.0),
        beta: Some(0.0),
        eps: Some(0.0),
        tau: Some(first_value(Knob::Tau)),
        lambda: Some(first_value(Knob::Lambda)),
        boundary_layer: None,
        filter_hz: Some(first_value(Knob::FilterHz)),
        integral_hz: None,
    };
    let mut evaluations = 0;
    let mut eval = |g: &SyncGains, n: &mut usize| -> Result<SyncEvaluation, SyncTuningError> {
        *n += 1;
        progress(*n);
        exp.evaluate(law, g, Some(baseline))
    };
    // With all gains zero the law is off: the baseline is the starting point.
    let mut best = eval(&gains, &mut evaluations)?;
    for &knob in knobs(law) {
        let bounded = knob == Knob::Tau;
        let directions: &[f64] = match knob {
            Knob::Tau | Knob::Lambda | Knob::FilterHz => &[1.0, -1.0],
            _ => &[1.0],
        };
        for &dir in directions {
            let mut improved_any = false;
            for _ in 0..settings.max_raises {
                let current = get(&gains, knob);
                let mut next = if current == 0.0 {
                    first_value(knob)
                } else if dir > 0.0 {
                    current * settings.raise_factor
                } else {
                    current / settings.raise_factor
                };
                if bounded {
                    // tau stays inside (0, 1): raise towards 1 by halving the gap.
                    next = if dir > 0.0 {
                        current + 0.5 * (1.0 - current)
                    } else {
                        0.5 * current
                    };
                }
                let mut trial = gains;
                set(&mut trial, knob, next);
                let e = eval(&trial, &mut evaluations)?;
                if e.cost < best.cost {
                    best = e;
                    gains = trial;
                    improved_any = true;
                } else {
                    break;
                }
            }
            if improved_any {
                break;
            }
        }
    }
    Ok(SyncTuningResult {
        law,
        gains: resolved_gains(law, &gains)?,
        tuned: best,
        evaluations,
    })
}
