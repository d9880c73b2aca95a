//! The verification of commissioning: the tracking variants of the paper's comparison, each
//! played on the verification reference.

use super::*;
use crate::experiment::runner::RunMetrics;

/// One variant of the verification run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantResult {
    pub name: String,
    pub feedforward: FeedForward,
    pub dob: bool,
    /// Q-filter frequency of the observer, Hz (None without observer).
    pub f_q_hz: Option<f64>,
    pub metrics: RunMetrics,
}

/// One tracking variant of the comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingVariant {
    pub name: &'static str,
    pub feedforward: FeedForward,
    pub dob: bool,
    /// Nominal model of the observer (when `dob`).
    pub observer_model: ObserverModel,
    /// Extended-bandwidth gain compensation of the preview form.
    pub gain_compensation: bool,
}

const fn tv(
    name: &'static str,
    feedforward: FeedForward,
    dob: bool,
    observer_model: ObserverModel,
    gain_compensation: bool,
) -> TrackingVariant {
    TrackingVariant {
        name,
        feedforward,
        dob,
        observer_model,
        gain_compensation,
    }
}

/// The tracking variants of the paper's comparison (all with the sync law on): traditional;
/// feed-forward (causal ZPETC, as the paper); feed-forward + DOB (the paper's proposed control,
/// the observer's nominal model the inverse's own lag, `z^-p`); the same with the observer of
/// Fig. 12 as printed (nominal model 1), to show what the causal lag does to it; preview
/// (Tomizuka) with the extended-bandwidth gain compensation (ours, without observer: what the
/// DOB adds is the difference to the last); preview + DOB (ours).
pub fn tracking_variants() -> [TrackingVariant; 6] {
    use FeedForward::{Causal, None as Off, Preview};
    use ObserverModel::{AsPrinted, DelayMatched};
    [
        tv("traditional", Off, false, DelayMatched, false),
        tv("feed-forward", Causal, false, DelayMatched, false),
        tv("feed-forward + DOB", Causal, true, DelayMatched, false),
        tv(
            "feed-forward + DOB as printed (L = 0)",
            Causal,
            true,
            AsPrinted,
            false,
        ),
        tv("preview", Preview, false, DelayMatched, true),
        tv("preview + DOB", Preview, true, DelayMatched, true),
    ]
}

/// The closed-loop setup of one tracking variant.
pub fn variant_setup(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    variant: &TrackingVariant,
    observer: DobParams,
) -> ClosedLoopSetup {
    ClosedLoopSetup {
        base: target.base.to_vec(),
        sync: target.sync,
        tracking: TrackingSetup {
            feedforward: variant.feedforward,
            observer: variant.dob.then_some(observer),
            models: models.to_vec(),
            tracked,
            observer_model: variant.observer_model,
            gain_compensation: variant
                .gain_compensation
                .then(GainCompensationParams::tracking_defaults),
            band_limit_hz: None,
        },
        period_s: target.rig.period(),
    }
}

/// Play `reference` with every variant of [`tracking_variants`]; metrics leave out `skip` samples.
pub fn verify(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    observer: DobParams,
    reference: &ReferenceSamples,
    skip: usize,
) -> Result<Vec<VariantResult>, CommissionError> {
    verify_with_observers(target, models, tracked, [Some(observer); 2], reference, skip)
}

/// As [`verify`] with the observer of the causal (`observers[0]`) and the preview
/// (`observers[1]`) variants given apart; None runs that form's DOB variants without observer
/// (no f_q met the margin of the check).
pub fn verify_with_observers(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    observers: [Option<DobParams>; 2],
    reference: &ReferenceSamples,
    skip: usize,
) -> Result<Vec<VariantResult>, CommissionError> {
    // The variants' runs are independent: all at once, the results (and the first error) in
    // the variants' order.
    let runs = map_tests(target.rig, &tracking_variants(), |v| {
        let observer = observers[usize::from(v.feedforward == FeedForward::Preview)];
        let mut v = *v;
        v.dob &= observer.is_some();
        let fallback = observers.iter().flatten().next().copied();
        let Some(observer) = observer.or(fallback) else {
            v.dob = false;
            return play_variant(target, models, tracked, &v, None, reference, skip);
        };
        play_variant(target, models, tracked, &v, Some(observer), reference, skip)
    });
    runs.into_iter().collect()
}

fn play_variant(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    v: &TrackingVariant,
    observer: Option<DobParams>,
    reference: &ReferenceSamples,
    skip: usize,
) -> Result<VariantResult, CommissionError> {
    let mut setup = variant_setup(
        target,
        models,
        tracked,
        v,
        observer.unwrap_or(DobParams {
            f_q_hz: 48.0,
            kind: QFilterKind::Eq37,
            period_s: target.rig.period(),
            nominal_delay: 0,
        }),
    );
    if observer.is_none() {
        setup.tracking.observer = None;
    }
    let (_, metrics) = play(target.rig, &setup, reference, skip)?;
    Ok(VariantResult {
        name: v.name.to_string(),
        feedforward: v.feedforward,
        dob: v.dob,
        f_q_hz: if v.dob { observer.map(|o| o.f_q_hz) } else { None },
        metrics,
    })
}
