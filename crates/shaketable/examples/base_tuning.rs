//! Base-loop tuning bench on the default dual-table plant: step overshoot per DOF and the Z FRF
//! (reference -> true pose, Welch H1) against the paper's G_d (eq 43).
//!
//! `cargo run --release -p shaketable --features examples --example base_tuning -- [pair_hz] [damping] [delta_p]`
use shaketable::Plant;
use shaketable::analysis::frf::welch_h1;
use shaketable::control::base::BaseLoopParams;
use shaketable::control::base_design::{BaseDesign, TablePhysics};
use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
use shaketable::control::dof_state::DofState;
use shaketable::experiment::runner::run;
use shaketable::paper::models::g_d;
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::signals::random::BandLimitedRandom;
use shaketable::types::{DOF_NAMES, DofVec};

fn setup(plant: &MultiTablePlant, design: &BaseDesign) -> ClosedLoopSetup {
    let base = (0..plant.num_tables())
        .map(|t| BaseLoopParams::designed(&plant.describe_table(t).unwrap(), design).unwrap())
        .collect();
    ClosedLoopSetup {
        base,
        sync: None,
        tracking: TrackingSetup::default(),
        period_s: plant.period(),
    }
}

fn main() {
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let mut design = BaseDesign::default();
    if let Some(f) = args.first() {
        design.pair_hz = DofVec::repeat(*f);
    }
    if let Some(z) = args.get(1) {
        for d in 0..3 {
            design.pair_damping[d] = *z;
        }
    }
    if let Some(f) = args.get(4) {
        for d in 3..6 {
            design.pair_hz[d] = *f;
        }
    }
    if let Some(z) = args.get(5) {
        for d in 3..6 {
            design.pair_damping[d] = *z;
        }
    }
    if let Some(a) = args.get(2) {
        design.feedforward_fraction = *a;
    }
    if let Ok(v) = std::env::var("KA_SCALE") {
        design.acceleration_scale = v.parse().unwrap();
    }
    if let Some(dp) = args.get(3) {
        design.delta_p_gain = *dp;
    }
    let mut params = PlantParams::default();
    if std::env::var("NOSPEC").is_ok() {
        params.specimens.clear();
    }
    if std::env::var("IDEAL").is_ok() {
        params = params.ideal();
    }
    let dt = params.period;
    let mut plant = MultiTablePlant::try_new(params).unwrap();
    for t in 0..2 {
        let ph = TablePhysics::of(&plant.describe_table(t).unwrap()).unwrap();
        println!("table {t}: Kq {:.3?}", ph.dof_velocity_gain.as_slice());
        println!(
            "  w_h Hz {:.1?}",
            ph.oil_column_rad_s.map(|w| w / std::f64::consts::TAU).as_slice()
        );
        println!(
            "  mass {:.0?} load {:.0}",
            ph.dof_mass.as_slice(),
            ph.static_load_n
        );
    }
    if std::env::var("SPREADS").is_ok() {
        spreads(&plant);
    }
    let s = setup(&plant, &design);
    println!(
        "Kp {:.2?}\nKv_ff {:.4?}\nKa {:.5?}",
        s.base[0].tvc.kp.as_slice(),
        s.base[0].tvc.kv_ff.as_slice(),
        s.base[0].tvc.ka.as_slice()
    );
    // Steps per DOF: 1 mm / 1 mrad at 0.2 s, held 0.8 s.
    for d in 0..6 {
        let n = 2000;
        let amp = 1e-3;
        let reference: Vec<DofState> = (0..n)
            .map(|k| {
                let mut p = DofVec::zeros();
                if k >= 200 {
                    p[d] = amp;
                }
                DofState::at_rest(p)
            })
            .collect();
        plant.reset();
        let mut ctl = ClosedLoop::try_new(&s, vec![DofState::default(); n]).unwrap();
        let (baseline, _) = run(&mut plant, &mut ctl, None, 0, &mut |_| {}).unwrap();
        plant.reset();
        let mut ctl = ClosedLoop::try_new(&s, reference).unwrap();
        let (rec, m) = run(&mut plant, &mut ctl, None, 0, &mut |_| {}).unwrap();
        for t in 0..2 {
            // Incremental response: the same seeded run without the step removes the offsets and
            // the slow wander of the two tables fighting through the specimen.
            let y: Vec<f64> = rec.tables[t].pose[200..]
                .iter()
                .zip(&baseline.tables[t].pose[200..])
                .map(|(q, b)| (q[d] - b[d]) / amp)
                .collect();
            // Damping: peak within 150 ms of the step (the slow wander of the tables through the
            // specimen is not overshoot).
            let peak = y[..150].iter().cloned().fold(f64::MIN, f64::max);
            let rise = y.iter().position(|v| *v > 0.9).unwrap_or(9999);
            println!(
                "step {:>2} table {t}: overshoot {:5.1} %, 90 % rise {rise} ms, pre {:.3} at 0.1 s {:.3} 0.4 s {:.3} final {:.3}, vout {:.0} N",
                DOF_NAMES[d],
                (peak - 1.0) * 100.0,
                baseline.tables[t].pose[199][d] / amp,
                y[100],
                y[400],
                y[y.len() - 1],
                m.forces.vertical_output_max_n
            );
        }
    }
    // Random z: +-1 mm, 0.1-100 Hz, 16 s.
    let n = 16384 + 1000;
    let r = BandLimitedRandom {
        f1: 0.1,
        f2: 100.0,
        peak: 1e-3,
        seed: 4,
        fade_s: 0.2,
    }
    .samples(n, dt)
    .unwrap();
    let reference: Vec<DofState> = r
        .iter()
        .map(|z| DofState::at_rest(DofVec::from_row_slice(&[0.0, 0.0, *z, 0.0, 0.0, 0.0])))
        .collect();
    plant.reset();
    let mut ctl = ClosedLoop::try_new(&s, reference).unwrap();
    let (rec, _) = run(&mut plant, &mut ctl, None, 0, &mut |_| {}).unwrap();
    let gd = g_d();
    for t in 0..2 {
        let y: Vec<f64> = rec.tables[t].pose.iter().map(|q| q[2]).collect();
        let est = welch_h1(&r[500..], &y[500..], 1.0 / dt, 1024).unwrap();
        let (mut worst_db, mut worst_deg) = (0.0f64, 0.0f64);
        for f in [
            1.0, 2.0, 5.0, 8.0, 10.0, 12.0, 15.0, 18.0, 20.0, 22.0, 25.0, 30.0, 40.0,
        ] {
            let k = (f * 1024.0 * dt).round() as usize;
            let g = gd.freq_response(est.freq_hz[k]);
            let (mdb, ph) = (est.magnitude_db(k), est.phase_deg(k));
            let (gdb, gph) = (20.0 * g.norm().log10(), g.arg().to_degrees());
            let dph = (ph - gph + 540.0) % 360.0 - 180.0;
            if est.freq_hz[k] <= 30.0 {
                worst_db = worst_db.max((mdb - gdb).abs());
                worst_deg = worst_deg.max(dph.abs());
            }
            println!(
                "table {t} {:5.1} Hz: ours {mdb:6.2} dB {ph:7.1} deg | G_d {gdb:6.2} dB {gph:7.1} deg | coh {:.3}",
                est.freq_hz[k], est.coherence[k]
            );
        }
        println!("table {t}: worst over 0.1-30 Hz {worst_db:.2} dB, {worst_deg:.1} deg");
    }
}

#[allow(dead_code)]
fn spreads(plant: &MultiTablePlant) {
    for t in 0..2 {
        for i in 0..8 {
            let a = plant.actuator(t, i).unwrap();
            println!(
                "t{t} a{i}: Q_r {:.1} L/min, tau_p {:.2} ms, rate {:.0}, tuning {:?}",
                a.valve.rated_flow * 60000.0,
                a.valve.pilot_time_constant * 1e3,
                a.valve.main_spool_rate,
                a.valve.tuning
            );
        }
    }
}
