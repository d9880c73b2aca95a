//! The base loop (Fig. 8) with its documented defaults on the simulated dual-table plant
//! (`plant` module, default spreads and offsets). Smoke test: the loop must hold both tables at
//! rest and follow a small z step without going unstable. Run with `--nocapture` for the numbers;
//! `--ignored` adds a sweep of the TVC gains.
use shaketable::Plant;
use shaketable::control::base::{BaseLoop, BaseLoopParams};
use shaketable::control::dof_state::DofState;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::types::DofVec;

/// Runs `steps` periods with reference z = `z_ref(k)`; returns the true z pose of table 0 per step
/// and the largest |valve command|.
fn run(steps: usize, z_ref: impl Fn(usize) -> f64, params: BaseLoopParams) -> (Vec<[f64; 2]>, f64) {
    let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
    let mut loops = [
        BaseLoop::try_new(params.clone()).unwrap(),
        BaseLoop::try_new(params).unwrap(),
    ];
    let mut commands = [TableCommand::default(); 2];
    let mut meas = [TableMeasurement::default(); 2];
    plant.step(&commands, &mut meas).unwrap();
    let mut z = Vec::with_capacity(steps);
    let mut peak: f64 = 0.0;
    for k in 0..steps {
        let mut r = DofState::default();
        r.pos[2] = z_ref(k);
        for t in 0..2 {
            commands[t] = loops[t].step(&r, &DofVec::zeros(), &meas[t]);
            peak = peak.max(commands[t].valve.amax());
        }
        plant.step(&commands, &mut meas).unwrap();
        z.push([plant.truth(0).pose[2], plant.truth(1).pose[2]]);
    }
    (z, peak)
}

#[test]
fn default_base_loop_holds_and_steps_both_tables() {
    let step = 1e-3;
    let (z, peak) = run(
        1500,
        |k| if k >= 500 { step } else { 0.0 },
        BaseLoopParams::paper_defaults(1e-3),
    );
    let at_rest = z[499];
    let settled = z[1499];
    println!("z before step {at_rest:?}, after 1 s {settled:?}, peak |u| {peak:.3}");
    for t in 0..2 {
        assert!(at_rest[t].abs() < 2e-4, "table {t} drifts at rest: {at_rest:?}");
        assert!(
            (settled[t] - step).abs() < 0.1 * step,
            "table {t} does not follow: {settled:?}"
        );
    }
    let after: Vec<f64> = z[500..].iter().map(|p| p[0]).collect();
    let overshoot = after.iter().cloned().fold(f64::MIN, f64::max) / step - 1.0;
    println!("overshoot {:.1} %", overshoot * 100.0);
    // Measured 63.7 % on the default plant (table 1's vertical valves carry the Fig. 17 flow
    // gain, plant::spreads): the rated-flow paper defaults are underdamped on this plant
    // (docs/control.md; `BaseLoopParams::designed` is the tuned design), and with no delta-P and dzeta 0.3 the
    // loop limit-cycles instead. Smoke bound: stable, < 70 %.
    assert!(overshoot < 0.7, "lightly damped: {overshoot}");
}

#[test]
#[ignore = "prints a sweep of TVC gains on the plant; run with --ignored --nocapture"]
fn sweep_of_crossover_acceleration_and_delta_p_gains() {
    let step = 1e-3;
    for fc in [10.0, 12.0, 15.0] {
        for ka_scale in [0.5, 1.0] {
            for dp in [1e-8, 2e-8] {
                let mut p = BaseLoopParams::paper_defaults(1e-3);
                p.tvc.kp *= fc / 15.0;
                p.tvc.ka *= ka_scale;
                p.tvc.delta_p_gain = shaketable::types::ActVec::repeat(dp);
                let (z, peak) = run(1500, |k| if k >= 500 { step } else { 0.0 }, p);
                let after: Vec<f64> = z[500..].iter().map(|p| p[0]).collect();
                let overshoot = after.iter().cloned().fold(f64::MIN, f64::max) / step - 1.0;
                let rise = after.iter().position(|v| *v > 0.9 * step).unwrap_or(usize::MAX);
                println!(
                    "fc {fc:>4} Hz, Ka x{ka_scale}, K_dp {dp:e}: rest {:.4} mm, final {:.4} mm, 90 % rise {rise} ms, overshoot {:.1} %, peak |u| {peak:.2}",
                    z[499][0] * 1e3,
                    z[1499][0] * 1e3,
                    overshoot * 100.0
                );
            }
        }
    }
}

/// Both tables under the base loop `run` builds for `params` (gains designed from the plant),
/// no sync, no tracking control.
fn base_only_setup(params: &PlantParams) -> shaketable::control::closed_loop::ClosedLoopSetup {
    use shaketable::control::base_design::BaseDesign;
    use shaketable::control::closed_loop::{ClosedLoopSetup, TrackingSetup};
    let described = MultiTablePlant::try_new(params.clone()).unwrap();
    ClosedLoopSetup {
        base: (0..params.num_tables)
            .map(|t| {
                BaseLoopParams::designed(&described.describe_table(t).unwrap(), &BaseDesign::default())
                    .unwrap()
            })
            .collect(),
        sync: None,
        tracking: TrackingSetup::default(),
        period_s: params.period,
    }
}

/// Play the z reference `z` (m, one sample per controller period) on a fresh plant built from
/// `params` under the base loop alone; the whole recording.
fn play_z(params: &PlantParams, z: &[f64]) -> shaketable::experiment::recording::Recording {
    use shaketable::control::closed_loop::ClosedLoop;
    let mut plant = MultiTablePlant::try_new(params.clone()).unwrap();
    let setup = base_only_setup(params);
    let reference: Vec<_> = z
        .iter()
        .map(|v| DofState::at_rest(DofVec::from_row_slice(&[0.0, 0.0, *v, 0.0, 0.0, 0.0])))
        .collect();
    let mut ctl = ClosedLoop::try_new(&setup, reference).unwrap();
    shaketable::experiment::runner::run(&mut plant, &mut ctl, None, 0, &mut |_| {})
        .unwrap()
        .0
}

/// The tuned loop of `BaseLoopParams::designed`: Z FRF (reference -> true pose, Welch H1) of a
/// +-1 mm 0.1-100 Hz random test against the paper's G_d (eq 43, evaluated exactly at each bin).
#[test]
fn tuned_z_frf_has_the_shape_of_the_papers_g_d() {
    use shaketable::analysis::frf::welch_h1;
    use shaketable::paper::models::g_d;
    use shaketable::signals::random::BandLimitedRandom;
    let params = PlantParams::default();
    let n = 8192 + 500;
    let z = BandLimitedRandom {
        f1: 0.1,
        f2: 100.0,
        peak: 1e-3,
        seed: 4,
        fade_s: 0.2,
    }
    .samples(n, 1e-3)
    .unwrap();
    let rec = play_z(&params, &z);
    let gd = g_d();
    for t in 0..2 {
        let y: Vec<f64> = rec.tables[t].pose.iter().map(|q| q[2]).collect();
        let est = welch_h1(&z[500..], &y[500..], 1000.0, 1024).unwrap();
        let (mut worst_db, mut worst_deg) = (0.0f64, 0.0f64);
        for k in 1..est.freq_hz.len() {
            let f = est.freq_hz[k];
            if f > 30.0 {
                break;
            }
            let g = gd.freq_response(f);
            let db = est.magnitude_db(k) - 20.0 * g.norm().log10();
            let deg = (est.phase_deg(k) - g.arg().to_degrees() + 540.0) % 360.0 - 180.0;
            worst_db = worst_db.max(db.abs());
            worst_deg = worst_deg.max(deg.abs());
        }
        let k20 = 20;
        println!(
            "table {t}: worst over 1-30 Hz {worst_db:.2} dB {worst_deg:.1} deg; at {:.1} Hz {:.2} dB {:.1} deg",
            est.freq_hz[k20],
            est.magnitude_db(k20),
            est.phase_deg(k20)
        );
        // Requirement: the Z closed loop within +-3 dB and +-20 deg of eq 43's G_d over 1-30 Hz
        // (every bin from the first, 0.98 Hz, to 30 Hz), with the Fig. 17 table differences
        // (docs/base-results.md has the measured figures).
        assert!(worst_db < 3.0, "table {t}: {worst_db} dB");
        assert!(worst_deg < 20.0, "table {t}: {worst_deg} deg");
        // Near 20 Hz G_d is -2.9 dB; the two tables straddle it (-1.0 / -4.5 dB, Fig. 17).
        assert!(
            (est.magnitude_db(k20) + 3.0).abs() < 2.5,
            "about -3 dB near 20 Hz"
        );
        assert!(
            (est.phase_deg(k20) + 120.0).abs() < 20.0,
            "about -120 deg at 20 Hz"
        );
    }
}

/// Every DOF of the tuned loop is well damped: incremental 1 mm / 1 mrad step (minus the same
/// seeded run without the step) overshoots less than 10 % (z: 15 %, see the bound below).
#[test]
fn tuned_loop_steps_every_dof_well_damped() {
    use shaketable::control::closed_loop::ClosedLoop;
    let params = PlantParams::default();
    let mut plant = MultiTablePlant::try_new(params.clone()).unwrap();
    let setup = base_only_setup(&params);
    let n = 400;
    let mut ctl = ClosedLoop::try_new(&setup, vec![DofState::default(); n]).unwrap();
    let (baseline, _) =
        shaketable::experiment::runner::run(&mut plant, &mut ctl, None, 0, &mut |_| {}).unwrap();
    for d in 0..6 {
        let reference: Vec<_> = (0..n)
            .map(|k| {
                let mut p = DofVec::zeros();
                if k >= 100 {
                    p[d] = 1e-3;
                }
                DofState::at_rest(p)
            })
            .collect();
        plant.reset();
        let mut ctl = ClosedLoop::try_new(&setup, reference).unwrap();
        let (rec, _) =
            shaketable::experiment::runner::run(&mut plant, &mut ctl, None, 0, &mut |_| {}).unwrap();
        for t in 0..2 {
            let peak = (100..250)
                .map(|k| (rec.tables[t].pose[k][d] - baseline.tables[t].pose[k][d]) / 1e-3)
                .fold(f64::MIN, f64::max);
            println!("dof {d} table {t}: peak {peak:.3}");
            // 10 % everywhere but z: the Fig. 17 table differences (plant::spreads) put table 1's
            // z response above G_d (eq 43), whose own unit step peaks at 1.077 (scipy dlsim of
            // eq 43); measured 1.124 on table 1, so z is allowed 15 %.
            let limit = if d == 2 { 1.15 } else { 1.10 };
            assert!(peak < limit, "dof {d} table {t}: overshoot {peak}");
            assert!(peak > 0.6, "dof {d} table {t}: does not follow {peak}");
        }
    }
}

/// Fig. 17 / Fig. 18: without synchronization control the two default tables differ at 12 Hz.
/// Independent source: the paper's 1.301 mm maximum sync error on a 2 mm 12 Hz sine
/// (section 5.2), i.e. |T1 - T2| ≈ 1.301 / 2 = 0.65. We require at least 60 % of it (0.39):
/// measured 0.46 with `cargo run --release -p shaketable-cli --features examples --example fig17` (docs/plant.md).
#[test]
fn default_tables_differ_at_12_hz_like_the_papers_unsynchronised_pair() {
    use shaketable::plant::InitialBalanceCharge;
    // The sync scenario's plant (examples/paper-sync-sine-12hz.toml: seed 1, balanced start).
    let mut params = PlantParams {
        seed: 1,
        ..PlantParams::default()
    };
    params.balance.initial_charge = InitialBalanceCharge::StaticLoad;
    let (amplitude, f, n, skip) = (2e-3, 12.0, 1500, 500);
    let w = std::f64::consts::TAU * f;
    let r: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            amplitude * (t / 0.3).min(1.0) * (w * t).sin()
        })
        .collect();
    let rec = play_z(&params, &r);
    // Single-bin DFT over the last 12 whole periods (1000 samples).
    let response = |t: usize| {
        let (mut re, mut im, mut rr, mut ri) = (0.0, 0.0, 0.0, 0.0);
        for (k, rk) in r.iter().enumerate().take(n).skip(skip) {
            let (s, c) = (w * k as f64 * 1e-3).sin_cos();
            let y = rec.tables[t].pose[k][2];
            re += y * c;
            im -= y * s;
            rr += rk * c;
            ri -= rk * s;
        }
        let d = rr * rr + ri * ri;
        ((re * rr + im * ri) / d, (im * rr - re * ri) / d)
    };
    let (a, b) = (response(0), response(1));
    let diff = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    println!("T1(12 Hz) = {a:?}, T2(12 Hz) = {b:?}, |T1 - T2| = {diff:.3}");
    assert!(diff > 0.39, "tables too alike at 12 Hz: {diff}");
    assert!(
        diff < 0.85,
        "tables differ more than the paper's 0.65 + 30 %: {diff}"
    );
}
