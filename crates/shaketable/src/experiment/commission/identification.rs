//! Steps 2-3 of commissioning: the identification run of each DOF, the ARX fit (RLS and batch)
//! of each table's record, its checks against a Welch H1 estimate, and the ZPETC inverse.

use super::*;

/// A recorded identification run of one DOF: reference and measured pose per table, mm,
/// mean removed, the settle time left out.
#[derive(Debug, Clone)]
pub struct IdentificationRecord {
    pub dof: Dof,
    pub dt: f64,
    /// Reference, mm (or mrad).
    pub input: Vec<f64>,
    /// Measured pose per table, mm (or mrad).
    pub outputs: Vec<Vec<f64>>,
}

/// Step 2's experiment: play the excitation on `dof` with the sync loop on, no feed-forward.
pub fn identification_run(
    target: &CommissionTarget,
    params: &CommissionParams,
    dof: Dof,
) -> Result<IdentificationRecord, CommissionError> {
    let dt = target.rig.period();
    params.validate(dt)?;
    let e = &params.excitation;
    let n = (e.duration_s / dt).round() as usize;
    let skip = crate::limits::periods_in(e.settle_s, dt);
    let traj = e
        .signal(e.f2_hz, 0)
        .trajectory(n, dt)
        .map_err(|err| step_err(2, err))?;
    let j = dof.index();
    let reference: Vec<DofState> = (0..n)
        .map(|k| {
            let mut s = DofState::at_rest(DofVec::zeros());
            s.pos[j] = traj.pos[k];
            s.vel[j] = traj.vel[k];
            s.acc[j] = traj.acc[k];
            s
        })
        .collect();
    let setup = ClosedLoopSetup {
        base: target.base.to_vec(),
        sync: target.sync,
        tracking: TrackingSetup::default(),
        period_s: dt,
    };
    let (rec, _) = play(target.rig, &setup, reference, 0)?;
    let scale = 1e3; // m -> mm, rad -> mrad
    let centred = |v: Vec<f64>| {
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.into_iter().map(|x| (x - mean) * scale).collect::<Vec<f64>>()
    };
    let input = centred(rec.reference[skip..].iter().map(|r| r[j]).collect());
    let outputs = rec
        .tables
        .iter()
        .map(|t| centred(t.measured[skip..].iter().map(|q| q[j]).collect()))
        .collect();
    Ok(IdentificationRecord {
        dof,
        dt,
        input,
        outputs,
    })
}

/// Relative distance `||z| - 1|` below which a model zero counts as on the unit circle.
pub const NEAR_CIRCLE_TOLERANCE: f64 = 0.01;

/// The zeros with `||z| - 1| < NEAR_CIRCLE_TOLERANCE`, as `[re, im, f_hz]` (f = arg z / (2 pi dt)).
pub(super) fn near_circle_zeros<'a>(zeros: impl Iterator<Item = &'a Complex<f64>>, dt: f64) -> Vec<[f64; 3]> {
    zeros
        .filter(|z| (z.norm() - 1.0).abs() < NEAR_CIRCLE_TOLERANCE)
        .map(|z| [z.re, z.im, z.arg().abs() / (2.0 * std::f64::consts::PI * dt)])
        .collect()
}

fn roots(v: &[Complex<f64>]) -> Vec<[f64; 2]> {
    v.iter().map(|z| [z.re, z.im]).collect()
}

fn summarize(
    model: &ArxModel,
    u: &[f64],
    y: &[f64],
    dt: f64,
) -> Result<(ModelSummary, DiscreteTf), CommissionError> {
    let tf = model.to_tf(dt).map_err(|e| step_err(2, e))?;
    let sim = model.simulate(u);
    let pred = model.predict(u, y);
    let start = model.orders().start();
    let resid: Vec<f64> = y[start..]
        .iter()
        .zip(&pred[start..])
        .map(|(a, b)| a - b)
        .collect();
    let poles = tf.poles();
    let summary = ModelSummary {
        a: model.a.clone(),
        b: model.b.clone(),
        num: tf.num.coeffs().to_vec(),
        den: tf.den.coeffs().to_vec(),
        stable: poles.iter().all(|p| p.norm() < 1.0),
        poles: roots(&poles),
        zeros: roots(&tf.zeros()),
        dc_gain: tf.dc_gain(),
        free_dc_gain: tf.dc_gain(),
        fit_percent: fit_percent(y, &sim),
        residual_rms: rms(&resid),
    };
    Ok((summary, tf))
}

/// DC gain of the free (unconstrained) fit, for the report beside the installed one.
fn free_dc_gain(model: &ArxModel, dt: f64) -> Result<f64, CommissionError> {
    Ok(model.to_tf(dt).map_err(|e| step_err(2, e))?.dc_gain())
}

/// Compare a model with a Welch H1 estimate: the points up to `max_hz` and the largest relative
/// magnitude error and phase error (deg) over `0 < f <= check_hz`.
pub fn compare_frf(
    model: &DiscreteTf,
    est: &FrfEstimate,
    max_hz: f64,
    check_hz: f64,
) -> (Vec<FrfPoint>, f64, f64) {
    let mut points = Vec::new();
    let (mut rel, mut phase) = (0.0_f64, 0.0_f64);
    for (k, &f) in est.freq_hz.iter().enumerate() {
        if f <= 0.0 || f > max_hz {
            continue;
        }
        let g = model.freq_response(f);
        let h = Complex::new(est.h[k].re, est.h[k].im);
        if f <= check_hz {
            rel = rel.max((g - h).norm() / h.norm());
            phase = phase.max(wrap_deg((g / h).arg().to_degrees()).abs());
        }
        points.push(FrfPoint {
            f_hz: f,
            measured_mag: h.norm(),
            measured_phase_deg: h.arg().to_degrees(),
            coherence: est.coherence[k],
            model_mag: g.norm(),
            model_phase_deg: g.arg().to_degrees(),
        });
    }
    (points, rel, phase)
}

/// Steps 2-3 for one table's record: RLS and batch fits, inverse design, FRF check.
pub fn identify(
    record: &IdentificationRecord,
    table: usize,
    params: &CommissionParams,
) -> Result<(IdentifiedModel, DiscreteTf), CommissionError> {
    let raw_y = record
        .outputs
        .get(table)
        .ok_or_else(|| step_err(2, format!("no record of table {}", table + 1)))?;
    let (u, y) = match params.prefilter_hz {
        None => (record.input.clone(), raw_y.clone()),
        Some(f) => {
            let lp = Butterworth::design(4, BandType::LowPass { cutoff_hz: f }, 1.0 / record.dt)
                .map_err(|e| param("prefilter_hz", e))?;
            (sosfilt(&lp.sections, &record.input), sosfilt(&lp.sections, raw_y))
        }
    };
    let (u, y) = (&u[..], &y[..]);
    let rls_params = RlsParams::try_new(
        params.orders,
        params.forgetting,
        params.p0,
        CovarianceReset::Never,
    )
    .map_err(|e| param("rls", e))?;
    let mut rls_run = Rls::new(rls_params);
    for (&yk, &uk) in y.iter().zip(u) {
        rls_run.update(yk, uk);
    }
    let rls_free = rls_run.model();
    let batch_free = batch_least_squares(params.orders, u, y).map_err(|e| step_err(2, e))?;
    // The installed fits: with the DC gain fixed (the position loop settles where it is told),
    // or the free ones.
    let (rls_model, batch_model) = match params.dc_gain {
        None => (rls_free.clone(), batch_free.clone()),
        Some(g) => (
            rls_run.model_with_dc_gain(g).map_err(|e| param("dc_gain", e))?,
            batch_least_squares_dc(params.orders, u, y, Some(g)).map_err(|e| step_err(2, e))?,
        ),
    };
    let (mut rls, rls_tf) = summarize(&rls_model, u, y, record.dt)?;
    let (mut batch, batch_tf) = summarize(&batch_model, u, y, record.dt)?;
    rls.free_dc_gain = free_dc_gain(&rls_free, record.dt)?;
    batch.free_dc_gain = free_dc_gain(&batch_free, record.dt)?;
    let tf = match params.install {
        ModelSource::Rls => rls_tf,
        ModelSource::Batch => batch_tf,
    };
    let z = Zpetc::design(&tf)
        .map_err(|e| step_err(3, format!("table {} {}: {e}", table + 1, record.dof.name())))?;
    // The check uses the raw record: Welch H1 needs no prefilter (noise on y averages out).
    let est =
        welch_h1(&record.input, raw_y, 1.0 / record.dt, params.frf_segment).map_err(|e| step_err(2, e))?;
    let (frf, rel, phase) = compare_frf(&tf, &est, params.frf_max_hz, params.frf_check_hz);
    let model = IdentifiedModel {
        table: table + 1,
        dof: record.dof,
        samples: u.len(),
        rls,
        batch,
        installed: params.install,
        dc_gain_fixed: params.dc_gain,
        unstable_zeros: roots(z.unstable_zeros()),
        near_circle_zeros: near_circle_zeros(z.stable_zeros().iter().chain(z.unstable_zeros()), tf.dt),
        unstable_count: z.unstable_count(),
        preview_samples: z.preview_samples(),
        frf,
        frf_max_relative_error: rel,
        frf_max_phase_error_deg: phase,
        frf_check_hz: params.frf_check_hz,
    };
    Ok((model, tf))
}
