//! The loop the synchronization controller closes: the differential mode of the two tables.
//!
//! 1. No-sync run of a scenario (base loop only): the sync error `e_d = q1 - q2` (true poses) and
//!    its spectrum.
//! 2. The same run with a differential correction `+c` on table 1 and `-c` on table 2 (the sync
//!    law's input point, Fig. 9) on one DOF: Welch H1 of `c -> q1 - q2` (true), and of `c` to the
//!    estimated position, velocity and acceleration differences the sync law reads.
//!    The difference to run 1 is used as the output (same seed, so the reference's own sync
//!    error cancels and only the injection's response is left).
//! 3. For the linearised law (inside the boundary layer) `c = -g F(z) z^-1 σ`,
//!    `σ = T_pos + 2 T_vel/λ + T_acc/λ²`, `L = g F z^-1 T_σ`: the sensitivity `|1/(1+L)|` and
//!    the predicted RMS ratio `sqrt(Σ |S|² P_ed / Σ P_ed)` for a grid of gains; the Nyquist
//!    winding of `1 + L` decides stability. The grid includes small lambda (σ dominated by the
//!    acceleration difference, where tune-sync's optimum sits).
//! 4. A bound for **any** causal linear feedback on the difference (not only eq 16-17's form,
//!    exact model, no sensor noise): `T_diff` is split into its minimum-phase part (phase from
//!    |T_diff| by the folded real cepstrum) and the excess phase, fitted as a delay `d` (plus
//!    the law's one-sample delay). Then `S = 1 - z^-d T_mp Q` and the best sync error is the
//!    d-step prediction error of the no-sync error (minimum-variance control): with the
//!    spectral factor `H` of `P_ed` (Kolmogorov, cepstrum) the ratio is
//!    `sqrt(Σ_{k<d} h_k² / Σ_k h_k²)`. That bound needs a predictor tuned to a noiseless
//!    band-limited spectrum (infinitely fragile); the realistic one is 5.
//! 5. The best **robust** linear feedback: internal-model control with the exact inverse of the
//!    measured minimum-phase part, `Q = T_mp^-1 F`, `F = 1/(1 + s/w_q)^n`, so
//!    `S = 1 - e^{j φ_excess} z^-1 F` from measured data; scan w_q and n under a sensitivity
//!    peak `max |S| <= 2` (6 dB, the margin of any lab loop).
//!
//! `cargo run --release -p shaketable --features examples --example sync_loop -- SCENARIO.toml [DOF=2] [--csv DIR]`
use std::f64::consts::{PI, TAU};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;
use shaketable::Plant;
use shaketable::analysis::frf::welch_h1;
use shaketable::analysis::psd::welch_psd;
use shaketable::control::base::BaseLoop;
use shaketable::control::dof_state::{ReferenceGenerator, ReferenceGeneratorParams};
use shaketable::control::sync::SurfaceFilter;
use shaketable::experiment::scenario::{ResolvedScenario, ScenarioSpec};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::plant::MultiTablePlant;
use shaketable::types::DofVec;

/// Differences of one DOF between the tables, per sample.
struct Diff {
    truth: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
}

fn simulate(
    scn: &ResolvedScenario,
    dof: usize,
    injection: &[f64],
) -> Result<Diff, Box<dyn std::error::Error>> {
    let dt = scn.period_s;
    let n = injection.len();
    let reference = scn.reference.to_states();
    let setup = scn.variants[0].setup()?;
    let mut plant = MultiTablePlant::try_new(scn.plant.clone())?;
    let mut base: Vec<BaseLoop> = setup
        .base
        .iter()
        .map(|p| BaseLoop::try_new(p.clone()))
        .collect::<Result<_, _>>()?;
    let mut generators: Vec<ReferenceGenerator> = (0..2)
        .map(|_| ReferenceGenerator::try_new(ReferenceGeneratorParams::new(dt)))
        .collect::<Result<_, _>>()?;
    let mut commands = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    plant.step(&commands, &mut meas)?;
    let mut d = Diff {
        truth: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        vel: Vec::with_capacity(n),
        acc: Vec::with_capacity(n),
    };
    for k in 0..n {
        for i in 0..2 {
            let mut corr = DofVec::zeros();
            corr[dof] = if i == 0 { injection[k] } else { -injection[k] };
            let r = generators[i].step(&reference[k].pos);
            commands[i] = base[i].step(&r, &corr, &meas[i]);
        }
        plant.step(&commands, &mut meas)?;
        let (a, b) = (base[0].dof_state(), base[1].dof_state());
        d.truth.push(plant.truth(0).pose[dof] - plant.truth(1).pose[dof]);
        d.pos.push(a.pos[dof] - b.pos[dof]);
        d.vel.push(a.vel[dof] - b.vel[dof]);
        d.acc.push(a.acc[dof] - b.acc[dof]);
    }
    Ok(d)
}

/// Folded real cepstrum of a log-magnitude given on the one-sided grid `0..=N/2` of an N-point
/// circle: the coefficients `c_0, 2 c_1, ..., 2 c_{N/2-1}, c_{N/2}` of the minimum-phase
/// function with that log-magnitude (`log H_mp(z) = Σ_n ĉ_n z^-n`).
fn folded_cepstrum(log_mag: &[f64]) -> Vec<f64> {
    let n = 2 * (log_mag.len() - 1);
    let mut planner = RealFftPlanner::<f64>::new();
    let inverse = planner.plan_fft_inverse(n);
    let mut spectrum: Vec<Complex64> = log_mag.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    let mut c = inverse.make_output_vec();
    // The input is real and even by construction, so the transform cannot fail.
    let _ = inverse.process(&mut spectrum, &mut c);
    let mut folded = vec![0.0; n / 2 + 1];
    for (k, f) in folded.iter_mut().enumerate() {
        let v = c[k] / n as f64;
        *f = if k == 0 || k == n / 2 { v } else { 2.0 * v };
    }
    folded
}

/// Phase (rad) of the minimum-phase function with the given log-magnitude, on the same grid.
fn minimum_phase(log_mag: &[f64]) -> Vec<f64> {
    let c = folded_cepstrum(log_mag);
    let n = 2 * (log_mag.len() - 1);
    (0..log_mag.len())
        .map(|k| {
            let w = TAU * k as f64 / n as f64;
            -c.iter()
                .enumerate()
                .map(|(m, cm)| cm * (w * m as f64).sin())
                .sum::<f64>()
        })
        .collect()
}

/// Impulse response `h_0..h_{len-1}` of the minimum-phase spectral factor of a one-sided PSD
/// (`|H|² = P`), by `h = exp(Σ ĉ_n z^-n)`: `h_0 = e^{ĉ_0}`, `h_n = Σ_{k=1..n} (k/n) ĉ_k h_{n-k}`.
fn spectral_factor(psd: &[f64], len: usize) -> Vec<f64> {
    let peak = psd.iter().cloned().fold(0.0, f64::max);
    // The Welch estimate removes each segment's mean: floor the DC bin (and any empty bin).
    let log_sqrt: Vec<f64> = psd.iter().map(|&p| 0.5 * p.max(1e-12 * peak).ln()).collect();
    let c = folded_cepstrum(&log_sqrt);
    let mut h = vec![0.0; len];
    h[0] = c[0].exp();
    for m in 1..len {
        h[m] = (1..=m.min(c.len() - 1))
            .map(|k| k as f64 / m as f64 * c[k] * h[m - k])
            .sum();
    }
    h
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

// Several spectra on one bin grid are indexed together by bin.
#[allow(clippy::needless_range_loop)]
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mut spec = ScenarioSpec::from_toml(&std::fs::read_to_string(&args[1])?)?;
    let dof: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(2);
    let csv_dir = args
        .iter()
        .position(|a| a == "--csv")
        .and_then(|i| args.get(i + 1));
    if let Some(d) = args
        .iter()
        .position(|a| a == "--duration")
        .and_then(|i| args.get(i + 1))
        .and_then(|a| a.parse().ok())
    {
        spec.duration_s = d;
    }
    let scn = ResolvedScenario::resolve(spec, Default::default())?;
    let dt = scn.period_s;
    let fs = 1.0 / dt;
    let n = scn.samples;
    let skip = scn.skip;
    // Injection: white Gaussian noise, first-order low-passed at 150 Hz, 20 µm rms.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let a = (-TAU * 150.0 * dt).exp();
    let mut y = 0.0;
    let mut c: Vec<f64> = (0..n)
        .map(|_| {
            let w: f64 = StandardNormal.sample(&mut rng);
            y = a * y + (1.0 - a) * w;
            y
        })
        .collect();
    let rms = (c.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    c.iter_mut().for_each(|v| *v *= 20e-6 / rms);

    let zero = vec![0.0; n];
    let none = simulate(&scn, dof, &zero)?;
    let inj = simulate(&scn, dof, &c)?;
    let nper = 1000;
    let ci = &c[skip..];
    let t_true = welch_h1(ci, &sub(&inj.truth, &none.truth)[skip..], fs, nper)?;
    let t_pos = welch_h1(ci, &sub(&inj.pos, &none.pos)[skip..], fs, nper)?;
    let t_vel = welch_h1(ci, &sub(&inj.vel, &none.vel)[skip..], fs, nper)?;
    let t_acc = welch_h1(ci, &sub(&inj.acc, &none.acc)[skip..], fs, nper)?;
    let p_ed = welch_psd(&none.truth[skip..], fs, nper)?;
    let ed_rms = (none.truth[skip..].iter().map(|v| v * v).sum::<f64>() / (n - skip) as f64).sqrt();
    println!("no-sync sync error (dof {dof}): rms {:.4} mm", ed_rms * 1e3);
    println!("f_hz |T_true| ph_deg |T_pos| |T_vel|/w |T_acc|/w^2 coh  sqrtP_ed(um/sqrtHz)");
    for k in [1, 2, 5, 10, 15, 20, 25, 30, 40, 50, 60, 80, 100, 150, 200] {
        let w = TAU * t_true.freq_hz[k];
        println!(
            "{:5.0} {:.3} {:7.1} {:.3} {:.3} {:.3} {:.3} {:.3}",
            t_true.freq_hz[k],
            t_true.h[k].norm(),
            t_true.phase_deg(k),
            t_pos.h[k].norm(),
            t_vel.h[k].norm() / w,
            t_acc.h[k].norm() / (w * w),
            t_true.coherence[k],
            p_ed.density[k].sqrt() * 1e6
        );
    }
    // Where the no-sync error's power sits.
    let mean = none.truth[skip..].iter().sum::<f64>() / (n - skip) as f64;
    let df = p_ed.freq_hz[1];
    let band = |lo: f64, hi: f64| {
        let p: f64 = (0..p_ed.freq_hz.len())
            .filter(|&k| p_ed.freq_hz[k] >= lo && p_ed.freq_hz[k] < hi)
            .map(|k| p_ed.density[k] * df)
            .sum();
        p.sqrt() * 1e3
    };
    let est_mean = none.pos[skip..].iter().sum::<f64>() / (n - skip) as f64;
    println!(
        "estimated (what the law reads) mean difference {:.4} mm",
        est_mean * 1e3
    );
    println!(
        "no-sync error: mean {:.4} mm; rms in bands (mm): 0-5 Hz {:.4}, 5-15 {:.4}, 15-25 {:.4}, 25-35 {:.4}, 35-60 {:.4}, 60-500 {:.4}",
        mean * 1e3,
        band(0.0, 5.0),
        band(5.0, 15.0),
        band(15.0, 25.0),
        band(25.0, 35.0),
        band(35.0, 60.0),
        band(60.0, 501.0)
    );
    if let Some(dir) = csv_dir {
        let mut s = String::from("f_hz,t_true_re,t_true_im,t_sigma_re,t_sigma_im,p_ed\n");
        for k in 0..t_true.freq_hz.len() {
            s += &format!(
                "{},{},{},{},{},{}\n",
                t_true.freq_hz[k],
                t_true.h[k].re,
                t_true.h[k].im,
                t_pos.h[k].re,
                t_pos.h[k].im,
                p_ed.density[k]
            );
        }
        std::fs::create_dir_all(dir)?;
        std::fs::write(format!("{dir}/diff_mode.csv"), s)?;
    }
    // Linearised law: gain g (m of correction per m of surface) with surface lambda and filter.
    let predict = |g: f64, lambda: f64, filter: Option<SurfaceFilter>| -> (f64, f64, i64) {
        let mut num = 0.0;
        let mut den = 0.0;
        let mut min_dist = f64::INFINITY;
        let mut phase_total = 0.0;
        let mut prev: Option<Complex64> = None;
        for k in 1..t_true.freq_hz.len() {
            let f = t_true.freq_hz[k];
            let w = TAU * f;
            let t_sigma = t_pos.h[k] + t_vel.h[k] * (2.0 / lambda) + t_acc.h[k] / (lambda * lambda);
            let delay = Complex64::from_polar(1.0, -w * dt);
            let filt = filter.map_or(Complex64::new(1.0, 0.0), |fl| fl.response(w, dt));
            let l = t_sigma * delay * filt * g;
            let one_plus = l + 1.0;
            min_dist = min_dist.min(one_plus.norm());
            if let Some(p) = prev {
                phase_total += (one_plus / p).arg();
            }
            prev = Some(one_plus);
            let s = 1.0 / one_plus;
            num += s.norm_sqr() * p_ed.density[k] * df;
            den += p_ed.density[k];
        }
        // Winding of 1+L around 0 over [0, Nyquist] (half the full contour): 0 for stable.
        let winding = (phase_total / PI).round() as i64;
        // The static offset: the law sees only the measured part `est_mean` (S(0) = 1 / (1 + 2 g),
        // T_pos(0) = 2); the rest (sensor offsets) stays in the true sync error.
        let s0 = 1.0 / (1.0 + 2.0 * g);
        let residual_mean = mean - est_mean + est_mean * s0;
        (
            ((num + residual_mean * residual_mean) / (den * df + mean * mean)).sqrt(),
            min_dist,
            winding,
        )
    };
    println!("linearised law: g (mm/mm), lambda, filter -> predicted rms ratio, min|1+L|, winding");
    let mut best = (f64::INFINITY, 0.0, 0.0, 0.0);
    for &lambda_hz in &[0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0, 1e3] {
        for &fc in &[0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0] {
            for i in 0..80 {
                let g = 1e-4 * 1.25f64.powi(i);
                let (r, m, wnd) = predict(
                    g,
                    TAU * lambda_hz,
                    Some(SurfaceFilter::new(fc, std::f64::consts::FRAC_1_SQRT_2)),
                );
                if wnd == 0 && m > 0.5 && r < best.0 {
                    best = (r, g, lambda_hz, fc);
                }
            }
        }
    }
    let floor = (mean - est_mean).abs() / ed_rms;
    println!(
        "floor: the true offset the sensors do not see, {:.4} mm = {:.3} of the no-sync rms",
        (mean - est_mean).abs() * 1e3,
        floor
    );
    println!(
        "best stable (min|1+L| > 0.5) predicted ratio {:.3} at g {:.3}, lambda 2pi {} Hz, filter {} Hz",
        best.0, best.1, best.2, best.3
    );
    // 4. The bound for any causal linear feedback: excess phase of T_diff -> delay d.
    let log_mag: Vec<f64> = t_true.h.iter().map(|h| h.norm().max(1e-9).ln()).collect();
    let phase_mp = minimum_phase(&log_mag);
    let (mut num_d, mut den_d) = (0.0, 0.0);
    let mut excess_prev = 0.0;
    let mut excess_unwrapped = Vec::new();
    println!("excess phase of T_diff (measured - minimum phase from |T_diff|):");
    for k in 1..t_true.freq_hz.len() {
        let f = t_true.freq_hz[k];
        if f > 60.0 {
            break;
        }
        let mut e = t_true.h[k].arg() - phase_mp[k];
        while e - excess_prev > PI {
            e -= TAU;
        }
        while e - excess_prev < -PI {
            e += TAU;
        }
        excess_prev = e;
        excess_unwrapped.push((f, e));
        if t_true.coherence[k] > 0.98 {
            let w = TAU * f;
            num_d += -e * w;
            den_d += w * w;
        }
    }
    for &(f, e) in excess_unwrapped
        .iter()
        .filter(|(f, _)| [5.0, 10.0, 20.0, 30.0, 40.0, 60.0].contains(f))
    {
        println!(
            "  {f:4.0} Hz: {:7.1} deg = {:.2} ms",
            e.to_degrees(),
            -e / (TAU * f) * 1e3
        );
    }
    let delay_s = num_d / den_d;
    // Plus the sample every sampled loop has: T_diff maps c[k] to the pose at t_(k+1), which the
    // law reads on the next tick (ClosedLoop::tick observes the measurement before the law runs,
    // so there is no further tick; a law reading the previous tick's estimate would add one
    // sample more than this bound assumes).
    let d_total = delay_s / dt + 1.0;
    let h = spectral_factor(&p_ed.density, p_ed.density.len());
    let total: f64 = h.iter().map(|v| v * v).sum();
    let prediction_ratio = |d: usize| (h[..d].iter().map(|v| v * v).sum::<f64>() / total).sqrt();
    println!(
        "T_diff excess delay (1-60 Hz fit, coherence > 0.98) {:.2} ms + the law's 1 sample = {:.2} samples",
        delay_s * 1e3,
        d_total
    );
    let d_lo = d_total.floor().max(1.0) as usize;
    println!(
        "minimum-variance bound (any causal LTI feedback on the difference, exact model, no noise): ratio {:.3} (d = {}), {:.3} (d = {}); d = 1: {:.3}, d = 2: {:.3}",
        prediction_ratio(d_lo),
        d_lo,
        prediction_ratio(d_lo + 1),
        d_lo + 1,
        prediction_ratio(1),
        prediction_ratio(2)
    );
    for target in [0.104f64, 0.2, 0.3, 0.45] {
        let d = (1..h.len())
            .find(|&d| prediction_ratio(d) > target)
            .unwrap_or(h.len());
        println!(
            "  ratio {target}: needs a loop delay below {} samples ({} ms)",
            d,
            d as f64 * dt * 1e3
        );
    }

    // 5. Robust IMC bound from the measured excess phase.
    let excess: Vec<Complex64> = (0..t_true.freq_hz.len())
        .map(|k| Complex64::from_polar(1.0, t_true.h[k].arg() - phase_mp[k]))
        .collect();
    let mean_residual = mean - est_mean;
    let imc = |fq: f64, order: i32| -> (f64, f64, f64) {
        let (mut num, mut den, mut peak, mut s_band) = (0.0, 0.0, 0.0f64, 0.0f64);
        for k in 1..t_true.freq_hz.len() {
            let w = TAU * t_true.freq_hz[k];
            let filt = Complex64::new(1.0, w / (TAU * fq)).powi(-order);
            let sens = Complex64::new(1.0, 0.0) - excess[k] * Complex64::from_polar(1.0, -w * dt) * filt;
            peak = peak.max(sens.norm());
            if (5.0..=25.0).contains(&t_true.freq_hz[k]) {
                s_band = s_band.max(sens.norm());
            }
            num += sens.norm_sqr() * p_ed.density[k] * df;
            den += p_ed.density[k] * df;
        }
        (
            ((num + mean_residual * mean_residual) / (den + mean * mean)).sqrt(),
            peak,
            s_band,
        )
    };
    println!(
        "robust IMC bound (exact minimum-phase inverse, measured excess phase + 1 sample): f_q, n -> ratio, max|S|, max|S| over 5-25 Hz"
    );
    let mut best_imc = (f64::INFINITY, 0.0, 0, 0.0, 0.0);
    for order in 1..=3 {
        let mut line = format!("  n = {order}:");
        for i in 0..80 {
            let fq = 2.0 * 1.08f64.powi(i);
            let (r, peak, band) = imc(fq, order);
            if peak <= 2.0 && r < best_imc.0 {
                best_imc = (r, fq, order, peak, band);
            }
            if i % 8 == 0 {
                line += &format!(" {fq:.0} Hz {r:.3}/{peak:.2}/{band:.2}");
            }
        }
        println!("{line}");
    }
    println!(
        "best robust (max|S| <= 2) linear ratio {:.3} (f_q {:.1} Hz, n {}, max|S| {:.2}, max|S| over 5-25 Hz {:.2})",
        best_imc.0, best_imc.1, best_imc.2, best_imc.3, best_imc.4
    );

    for &lambda in &[125.7, 250.0, 1e4] {
        for &fc in &[0.0, 40.0, 20.0] {
            let filter = (fc > 0.0).then(|| SurfaceFilter::new(fc, std::f64::consts::FRAC_1_SQRT_2));
            let mut line = format!("lambda {lambda:7.1} filter {fc:4.0} Hz:");
            for &g in &[0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0] {
                let (r, m, wnd) = predict(g, lambda, filter);
                line += &format!(" g{g}: {r:.3}/{m:.2}/{wnd}");
            }
            println!("{line}");
        }
    }
    Ok(())
}
