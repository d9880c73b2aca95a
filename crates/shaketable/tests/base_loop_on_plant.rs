//! The base loop (Fig. 8) with its documented defaults on the simulated dual-table plant
//! (`plant` module, default spreads and offsets). Smoke test: the loop must hold both tables at
//! rest and follow a small z step without going unstable. Run with `--nocapture` for the numbers;
//! `--ignored` adds a sweep of the TVC gains.
use shaketable::Plant;
use shaketable::control::base::{BaseLoop, BaseLoopParams};
use shaketable::control::dof_state::DofState;
use shaketable::plant::{MultiTablePlant, PlantParams, TableCommand, TableMeasurement};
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
    // Measured 54.7 % with the defaults (plant commit 2dced54): underdamped, an open tuning item
    // (docs/control.md); the old defaults (no delta-P, dzeta 0.3) limit-cycled instead.
    assert!(overshoot < 0.6, "lightly damped: {overshoot}");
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
