//! Step 5 of commissioning: the observer's stability check on the measured loop matrix (in-phase
//! and anti-phase runs), the margin scan of its Q-filter frequency and the tuning runs that choose
//! it.

use super::*;

/// The measured loop matrix `P(w)` of one DOF (see [`ObserverCheckParams`]): `p[i][j][k]` is
/// table j's tracked reference to table i's measured DOF (as the observer reads it one tick
/// later) at `freq_hz[k]`, with the minimum coherence of the runs at that bin.
#[derive(Debug, Clone)]
pub struct LoopMatrix {
    pub freq_hz: Vec<f64>,
    pub p: Vec<Vec<Vec<Complex<f64>>>>,
    pub coherence: Vec<f64>,
}

/// One run of the check: the excitation times `signs[i]` on table i (sync law on, no
/// feed-forward), fed straight to each table's reference generator; returns the input and the
/// measured DOF per table (mm), the settle time left out.
fn signed_run(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    dof: Dof,
    signs: &[f64],
) -> Result<(Vec<f64>, Vec<Vec<f64>>), CommissionError> {
    let dt = target.rig.period();
    let e = &params.excitation;
    let n = (check.duration_s / dt).round() as usize;
    let skip = crate::limits::periods_in(e.settle_s, dt);
    if n <= skip + 4 * params.frf_segment {
        return Err(param(
            "observer_check.duration_s",
            "leaves fewer than 4 FRF segments",
        ));
    }
    let traj = e
        .signal(check.band_hz, 1)
        .trajectory(n, dt)
        .map_err(|err| step_err(5, err))?;
    let j = dof.index();
    let setup = ClosedLoopSetup {
        base: target.base.to_vec(),
        sync: target.sync,
        tracking: TrackingSetup::default(),
        period_s: dt,
    };
    // The common reference on DOF `dof`, played with each table's sign.
    let reference: ReferenceSamples = traj
        .pos
        .iter()
        .take(n)
        .map(|&x| {
            let mut state = DofState::default();
            state.pos[j] = x;
            state
        })
        .collect();
    let run = target.rig.play(RigTest {
        table_signs: Some(signs),
        ..RigTest::new(&setup, &reference, 0)
    })?;
    if let Some(trip) = run.trip {
        return Err(CommissionError::Run(RunError::Tripped(Box::new(trip))));
    }
    let outputs: Vec<Vec<f64>> = run
        .recording
        .tables
        .iter()
        .map(|t| t.measured.iter().map(|q| q[j]).collect())
        .collect();
    let centred = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter().map(|x| (x - mean) * 1e3).collect::<Vec<f64>>()
    };
    let input = centred(&traj.pos[skip..n]);
    Ok((input, outputs.iter().map(|o| centred(&o[skip..])).collect()))
}

/// Measure the loop matrix of `dof` ([`ObserverCheckParams`]): in-phase and, for two tables,
/// anti-phase runs (more tables: the in-phase run only, each table's own loop taken as
/// `H_c`, the coupling left out).
pub fn measure_loop_matrix(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    dof: Dof,
) -> Result<LoopMatrix, CommissionError> {
    let nt = target.rig.num_tables();
    let fs = 1.0 / target.rig.period();
    let welch = |u: &[f64], y: &[f64]| welch_h1(u, y, fs, params.frf_segment).map_err(|e| step_err(5, e));
    // The in-phase and anti-phase runs are independent: both at once.
    let (in_phase, anti_phase) = join_tests(
        target.rig,
        || signed_run(target, params, check, dof, &vec![1.0; nt]),
        || (nt == 2).then(|| signed_run(target, params, check, dof, &[1.0, -1.0])),
    );
    let (u, yc) = in_phase?;
    let hc = yc.iter().map(|y| welch(&u, y)).collect::<Result<Vec<_>, _>>()?;
    let ha = match anti_phase {
        Some(run) => {
            let (u, ya) = run?;
            // y_i / r with table 2 driven by -r: H_a,i = P_i1 - P_i2.
            Some(ya.iter().map(|y| welch(&u, y)).collect::<Result<Vec<_>, _>>()?)
        }
        None => None,
    };
    let keep: Vec<usize> = (0..hc[0].freq_hz.len())
        .filter(|&k| hc[0].freq_hz[k] > 0.0 && hc[0].freq_hz[k] <= check.band_hz)
        .collect();
    let c = |e: &FrfEstimate, k: usize| Complex::new(e.h[k].re, e.h[k].im);
    let mut p = vec![vec![Vec::with_capacity(keep.len()); nt]; nt];
    let mut coherence = Vec::with_capacity(keep.len());
    for &k in &keep {
        let mut coh = f64::INFINITY;
        for i in 0..nt {
            coh = coh.min(hc[i].coherence[k]);
            match &ha {
                Some(ha) => {
                    coh = coh.min(ha[i].coherence[k]);
                    let (s, d) = (c(&hc[i], k), c(&ha[i], k));
                    p[i][0].push((s + d) * 0.5);
                    p[i][1].push((s - d) * 0.5);
                }
                None => {
                    for (j, pij) in p[i].iter_mut().enumerate() {
                        pij.push(if i == j {
                            c(&hc[i], k)
                        } else {
                            Complex::new(0.0, 0.0)
                        });
                    }
                }
            }
        }
        coherence.push(coh);
    }
    Ok(LoopMatrix {
        freq_hz: keep.iter().map(|&k| hc[0].freq_hz[k]).collect(),
        p,
        coherence,
    })
}

/// Frequency response of an installed inverse's causal filter and its lag, samples.
type InverseResponse = (Box<dyn Fn(f64) -> Complex<f64>>, usize);

/// The installed inverse of one table as the observer sees it: its causal filter's response and
/// its lag (samples), for the causal form or the gain-compensated preview form.
fn inverse_response(model: &DiscreteTf, form: FeedForward) -> Result<InverseResponse, CommissionError> {
    let z = Zpetc::design(model).map_err(|e| step_err(3, e))?;
    let dt = model.dt;
    let lag = z.preview_samples();
    match form {
        FeedForward::Preview => {
            let c = z
                .gain_compensation(&GainCompensationParams::tracking_defaults())
                .map_err(|e| step_err(3, e))?;
            let m = c.half_length();
            Ok((
                Box::new(move |f| {
                    let delay = Complex::from_polar(1.0, -2.0 * std::f64::consts::PI * f * dt * m as f64);
                    z.inverse_tf().freq_response(f) * delay * c.response(f)
                }),
                lag + m,
            ))
        }
        _ => Ok((Box::new(move |f| z.inverse_tf().freq_response(f)), lag)),
    }
}

/// The check of one candidate f_q for one feed-forward form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObserverCandidate {
    pub f_q_hz: f64,
    /// `min_w sigma_min(I + L(w))` over the check band.
    pub min_return_difference: f64,
    /// Where the minimum is, Hz.
    pub at_hz: f64,
    /// Meets the required margin.
    pub ok: bool,
    /// RMS tracking error of the tuning run with this f_q (mean over tables, m); None when
    /// not run (margin not met, or `choose_by_tracking` off).
    pub tuning_rms: Option<f64>,
}

/// The check of one feed-forward form (causal or preview) for one DOF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObserverFormCheck {
    pub dof: Dof,
    pub feedforward: FeedForward,
    /// Candidates from the lowest up, until the first failure (included).
    pub candidates: Vec<ObserverCandidate>,
    /// The chosen f_q (None: none meets the margin; the observer is left out).
    pub chosen_f_q_hz: Option<f64>,
    /// The same measure at the chosen f_q with the identified models in place of the measured
    /// P (each table alone, no coupling): what the model alone would predict. None when no f_q
    /// is chosen.
    pub model_min_return_difference: Option<f64>,
    /// RMS tracking error of the tuning run with the inverse alone (no observer), m; None when
    /// no tuning run was made. Beside the candidates' `tuning_rms` it shows what the observer
    /// buys.
    pub tuning_rms_without_observer: Option<f64>,
}

/// The whole check (report of step 5).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObserverCheckReport {
    pub params: ObserverCheckParams,
    pub forms: Vec<ObserverFormCheck>,
}

/// `min_w sigma_min(I + L(w))` and its frequency for the loop matrix `p` (or the models, when
/// `p` is None) with the inverses `inv` and the Q filter of `f_q`.
fn min_return_difference(
    lm: &LoopMatrix,
    models: &[DiscreteTf],
    use_models: bool,
    inv: &[InverseResponse],
    q: &DiscreteTf,
    dt: f64,
) -> (f64, f64) {
    let nt = inv.len();
    let (mut best, mut at) = (f64::INFINITY, 0.0);
    for (k, &f) in lm.freq_hz.iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * f * dt;
        // The tick(s) by which the state the observer reads lags the reference it feeds.
        let read_lag = Complex::from_polar(1.0, -w * OBSERVER_MEASUREMENT_LAG as f64);
        let qf = q.freq_response(f);
        let m = nalgebra::DMatrix::<Complex<f64>>::from_fn(nt, nt, |i, j| {
            let pij = if use_models {
                if i == j {
                    models[i].freq_response(f) * read_lag
                } else {
                    Complex::new(0.0, 0.0)
                }
            } else {
                lm.p[i][j][k] * read_lag
            };
            let nominal = if i == j {
                Complex::from_polar(1.0, -w * (inv[i].1 + OBSERVER_MEASUREMENT_LAG) as f64)
            } else {
                Complex::new(0.0, 0.0)
            };
            let eye = if i == j { 1.0 } else { 0.0 };
            Complex::new(eye, 0.0) + qf * (pij * (inv[j].0)(f) - nominal)
        });
        let s = m.singular_values().min();
        if s < best {
            (best, at) = (s, f);
        }
    }
    (best, at)
}

/// Step 5's automatic choice of f_q: for each form, scan the candidates from the lowest up and
/// keep the highest one before the first that misses the margin on the measured loop.
///
/// The DOFs are checked at once, and for each DOF the tuning runs of both forms (every
/// candidate that meets the margin, and the inverse alone) run at once; the report and the
/// first error are those of checking one form and one candidate after the other.
pub fn check_observer(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    models: &[[Option<DiscreteTf>; N_DOF]],
    dofs: &[Dof],
) -> Result<ObserverCheckReport, CommissionError> {
    let mut candidates = check.candidates_hz.clone();
    candidates.sort_by(f64::total_cmp);
    let per_dof = map_tests(target.rig, dofs, |&dof| {
        check_observer_dof(target, params, check, models, dof, &candidates)
    });
    let mut forms = Vec::new();
    for checked in per_dof {
        forms.extend(checked?);
    }
    Ok(ObserverCheckReport {
        params: check.clone(),
        forms,
    })
}

/// The margin scan of one form: the candidates checked (up to the first failure, included) and
/// the highest that meets the margin.
struct FormScan {
    candidates: Vec<ObserverCandidate>,
    chosen: Option<f64>,
    /// The form's inverses as the observer sees them.
    inverses: Vec<InverseResponse>,
}

/// The Q filter of eq 37 at `f_q`, discretized.
fn q_filter(f_q: f64, dt: f64) -> Result<DiscreteTf, CommissionError> {
    DobParams::try_new(f_q, QFilterKind::Eq37, dt, 0)
        .map_err(|e| param("observer_check.candidates_hz", e))?
        .q_discrete()
        .map_err(|e| step_err(5, e))
}

/// [`check_observer`] for one DOF, `candidates` sorted ascending: one check per form
/// (causal, then preview).
fn check_observer_dof(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    models: &[[Option<DiscreteTf>; N_DOF]],
    dof: Dof,
    candidates: &[f64],
) -> Result<Vec<ObserverFormCheck>, CommissionError> {
    const FORMS: [FeedForward; 2] = [FeedForward::Causal, FeedForward::Preview];
    let dt = target.rig.period();
    let lm = measure_loop_matrix(target, params, check, dof)?;
    let table_models: Vec<DiscreteTf> = models
        .iter()
        .enumerate()
        .map(|(t, m)| {
            m[dof.index()]
                .clone()
                .ok_or_else(|| step_err(5, format!("no model of table {} {}", t + 1, dof.name())))
        })
        .collect::<Result<_, _>>()?;
    // The margin scans (no simulation). An error is kept in its place and raised when the
    // form's turn comes, after the earlier forms' own errors.
    let scans: Vec<Result<FormScan, CommissionError>> = FORMS
        .iter()
        .map(|&form| {
            let inverses = table_models
                .iter()
                .map(|m| inverse_response(m, form))
                .collect::<Result<Vec<_>, _>>()?;
            let mut out = Vec::new();
            let mut chosen = None;
            for &f_q in candidates {
                let q = q_filter(f_q, dt)?;
                let (s, at) = min_return_difference(&lm, &table_models, false, &inverses, &q, dt);
                let ok = s >= check.min_return_difference;
                out.push(ObserverCandidate {
                    f_q_hz: f_q,
                    min_return_difference: s,
                    at_hz: at,
                    ok,
                    tuning_rms: None,
                });
                if !ok {
                    break;
                }
                chosen = Some(f_q);
            }
            Ok(FormScan {
                candidates: out,
                chosen,
                inverses,
            })
        })
        .collect();
    // The tuning runs of every form that has a candidate: each candidate that meets the
    // margin, then the inverse alone (None), in the order a form-by-form check makes them.
    let tasks: Vec<(usize, Option<f64>)> = scans
        .iter()
        .enumerate()
        .filter_map(|(i, scan)| scan.as_ref().ok().map(|scan| (i, scan)))
        .filter(|(_, scan)| check.choose_by_tracking && scan.chosen.is_some())
        .flat_map(|(i, scan)| {
            scan.candidates
                .iter()
                .filter(|c| c.ok)
                .map(move |c| (i, Some(c.f_q_hz)))
                .chain(std::iter::once((i, None)))
        })
        .collect();
    let runs: Vec<Result<f64, CommissionError>> = map_tests(target.rig, &tasks, |&(i, f_q)| {
        ObserverTuning {
            target,
            params,
            check,
            models,
            dof,
            form: FORMS[i],
        }
        .tracking_rms(f_q)
    });
    let mut runs = tasks.iter().zip(runs);
    let mut forms = Vec::new();
    for (i, scan) in scans.into_iter().enumerate() {
        let FormScan {
            candidates: mut out,
            mut chosen,
            inverses,
        } = scan?;
        let mut without = None;
        if check.choose_by_tracking && chosen.is_some() {
            let mut best = f64::INFINITY;
            for c in out.iter_mut().filter(|c| c.ok) {
                let rms = next_run(&mut runs, i, Some(c.f_q_hz))?;
                c.tuning_rms = Some(rms);
                best = best.min(rms);
            }
            // The candidates are in ascending f_q: the last within the slack.
            chosen = out
                .iter()
                .filter(|c| {
                    c.tuning_rms
                        .is_some_and(|r| r <= best * (1.0 + check.tuning_tolerance))
                })
                .map(|c| c.f_q_hz)
                .next_back()
                .or(chosen);
            without = Some(next_run(&mut runs, i, None)?);
        }
        let model_min = match chosen {
            Some(f_q) => {
                let q = q_filter(f_q, dt)?;
                Some(min_return_difference(&lm, &table_models, true, &inverses, &q, dt).0)
            }
            None => None,
        };
        forms.push(ObserverFormCheck {
            dof,
            feedforward: FORMS[i],
            candidates: out,
            chosen_f_q_hz: chosen,
            model_min_return_difference: model_min,
            tuning_rms_without_observer: without,
        });
    }
    Ok(forms)
}

/// The next tuning run's result, which must be the one of form `form` at `f_q`.
fn next_run<'a>(
    runs: &mut impl Iterator<Item = (&'a (usize, Option<f64>), Result<f64, CommissionError>)>,
    form: usize,
    f_q: Option<f64>,
) -> Result<f64, CommissionError> {
    match runs.next() {
        Some((&(i, f), run)) if i == form && f == f_q => run,
        _ => Err(step_err(5, "the observer tuning runs are out of order")),
    }
}

/// The tuning run of step 5: one inverse form with or without its observer, on a random
/// reference of the identification's peak over `f1 .. tuning_band_hz` (its own seed) on one DOF.
struct ObserverTuning<'a> {
    target: &'a CommissionTarget<'a>,
    params: &'a CommissionParams,
    check: &'a ObserverCheckParams,
    models: &'a [[Option<DiscreteTf>; N_DOF]],
    dof: Dof,
    form: FeedForward,
}

impl ObserverTuning<'_> {
    /// Mean over tables of the RMS tracking error (this DOF, m) with the observer at `f_q`
    /// (None: the inverse alone).
    fn tracking_rms(&self, f_q: Option<f64>) -> Result<f64, CommissionError> {
        let dt = self.target.rig.period();
        let e = &self.params.excitation;
        let n = (self.check.tuning_duration_s / dt).round() as usize;
        let skip = crate::limits::periods_in(e.settle_s, dt);
        if n <= skip + 1 {
            return Err(param(
                "observer_check.tuning_duration_s",
                "must exceed the excitation's settle_s",
            ));
        }
        let traj = e
            .signal(self.check.tuning_band_hz, 2)
            .trajectory(n, dt)
            .map_err(|err| step_err(5, err))?;
        let j = self.dof.index();
        let reference: Vec<DofState> = traj
            .pos
            .iter()
            .map(|&x| {
                let mut s = DofState::default();
                s.pos[j] = x;
                s
            })
            .collect();
        let mut tracked = [false; N_DOF];
        tracked[j] = true;
        let variant = TrackingVariant {
            name: "observer tuning",
            feedforward: self.form,
            dob: f_q.is_some(),
            observer_model: ObserverModel::DelayMatched,
            gain_compensation: self.form == FeedForward::Preview,
        };
        let observer = DobParams {
            f_q_hz: f_q.unwrap_or(self.params.f_q_hz),
            ..self.params.observer(dt)?
        };
        let setup = variant_setup(self.target, self.models, tracked, &variant, observer);
        let (_, metrics) = play(self.target.rig, &setup, reference, skip)?;
        let tables = metrics.tracking.len().max(1) as f64;
        Ok(metrics.tracking.iter().map(|t| t.rms.get(j)).sum::<f64>() / tables)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `0.2 / (z - 0.8)`: unit DC gain, no zeros, so ZPETC inverts it exactly up to its lag.
    fn first_order() -> DiscreteTf {
        DiscreteTf::from_coeffs(vec![0.2], vec![1.0, -0.8], 1e-3).unwrap()
    }

    fn freqs() -> Vec<f64> {
        (1..=400).map(|k| k as f64).collect()
    }

    /// Loop matrix `P = [[a G, c G], [c G, a G]]` at `freqs()` (`min_return_difference`
    /// applies the observer's read lag `z^-OBSERVER_MEASUREMENT_LAG` itself).
    fn loop_matrix(g: &DiscreteTf, a: f64, c: f64) -> LoopMatrix {
        let f = freqs();
        let entry = |s: f64| f.iter().map(|&fk| g.freq_response(fk) * s).collect::<Vec<_>>();
        LoopMatrix {
            freq_hz: f.clone(),
            p: vec![vec![entry(a), entry(c)], vec![entry(c), entry(a)]],
            coherence: vec![1.0; f.len()],
        }
    }

    fn q(f_q: f64) -> DiscreteTf {
        DobParams::try_new(f_q, QFilterKind::Eq37, 1e-3, 0)
            .unwrap()
            .q_discrete()
            .unwrap()
    }

    fn inverses(g: &DiscreteTf, form: FeedForward) -> Vec<InverseResponse> {
        vec![
            inverse_response(g, form).unwrap(),
            inverse_response(g, form).unwrap(),
        ]
    }

    #[test]
    fn near_circle_zeros_are_flagged_with_their_frequency() {
        // z = 1.006 e^{j 0.4 pi}: 0.6 % off the circle, at 0.4 pi / (2 pi 1 ms) = 200 Hz (closed
        // form); 0.9 (10 % inside) and 1.02 are not flagged.
        let on = Complex::from_polar(1.006, 0.4 * std::f64::consts::PI);
        let zs = [on, Complex::new(0.9, 0.0), Complex::from_polar(1.02, 1.0)];
        let flagged = near_circle_zeros(zs.iter(), 1e-3);
        assert_eq!(flagged.len(), 1);
        assert!((flagged[0][2] - 200.0).abs() < 1e-9, "{:?}", flagged);
        assert!((flagged[0][0] - on.re).abs() < 1e-15 && (flagged[0][1] - on.im).abs() < 1e-15);
    }

    #[test]
    fn an_exact_model_leaves_the_return_difference_at_one() {
        // P = G and G G^-1 = z^-lag exactly: L = Q (z^-(lag+L_m) - z^-(lag+L_m)) = 0, so
        // sigma_min(I + L) = 1 at every frequency (closed form).
        let g = first_order();
        let lm = loop_matrix(&g, 1.0, 0.0);
        let inv = inverses(&g, FeedForward::Causal);
        let (s, _) = min_return_difference(&lm, &[g.clone(), g.clone()], false, &inv, &q(48.0), 1e-3);
        assert!((s - 1.0).abs() < 1e-9, "{s}");
    }

    #[test]
    fn coupling_matches_the_eigenvalues_of_the_symmetric_loop() {
        // P = [[(1+d) G, c G], [c G, (1+d) G]]: I + L = I + Q z^-(lag+L_m) [[d, c], [c, d]], a
        // normal matrix whose singular values are |1 + Q z^-(lag+L_m) (d ± c)| (closed form,
        // evaluated here bin by bin without any matrix algebra).
        let (d, c) = (0.3, 0.5);
        let g = first_order();
        let lm = loop_matrix(&g, 1.0 + d, c);
        let inv = inverses(&g, FeedForward::Causal);
        let lag = inv[0].1;
        let qf = q(30.0);
        let (s, at) = min_return_difference(&lm, &[g.clone(), g.clone()], false, &inv, &qf, 1e-3);
        let (mut expected, mut expected_at) = (f64::INFINITY, 0.0);
        for f in freqs() {
            let w = 2.0 * std::f64::consts::PI * f * 1e-3;
            let delay = Complex::from_polar(1.0, -w * (lag + OBSERVER_MEASUREMENT_LAG) as f64);
            for e in [d + c, d - c] {
                let m = (Complex::new(1.0, 0.0) + qf.freq_response(f) * delay * e).norm();
                if m < expected {
                    (expected, expected_at) = (m, f);
                }
            }
        }
        assert!((s - expected).abs() < 1e-9, "{s} vs {expected}");
        assert_eq!(at, expected_at);
        // The identified models alone (no coupling, no gain error) predict a perfect loop.
        let (s_model, _) = min_return_difference(&lm, &[g.clone(), g.clone()], true, &inv, &qf, 1e-3);
        assert!((s_model - 1.0).abs() < 1e-9, "{s_model}");
    }
}
