//! The base-loop gain design (`control::base_design`) on the simulated plant's description of
//! its tables (`MultiTablePlant::describe_table`): the acceleration-loop cap and the design's
//! refusals, with the default plant.
use shaketable::control::base::BaseLoopParams;
use shaketable::control::base_design::{
    BaseDesign, DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ, TablePhysics, place_poles,
};
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::types::N_DOF;

#[test]
fn default_design_keeps_every_acceleration_loop_below_the_cap_and_caps_only_yaw() {
    // Crossover Kq Ka w_h² from the design's own physics: the halved placement gives
    // x 26.5 Hz, rz 88 Hz (module doc of DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ).
    let params = PlantParams::default();
    let plant = MultiTablePlant::try_new(params.clone()).unwrap();
    let desc = plant.describe_table(0).unwrap();
    let physics = TablePhysics::of(&desc).unwrap();
    let design = BaseDesign::default();
    let b = BaseLoopParams::designed(&desc, &design).unwrap();
    for d in 0..N_DOF {
        let w_h = physics.oil_column_rad_s[d];
        let crossover_hz = physics.dof_velocity_gain[d] * b.tvc.ka[d] * w_h * w_h / std::f64::consts::TAU;
        let (_, _, placed) = place_poles(
            physics.dof_velocity_gain[d],
            w_h,
            std::f64::consts::TAU * design.pair_hz[d],
            design.pair_damping[d],
        )
        .unwrap();
        let capped = b.tvc.ka[d] < 0.999 * placed * design.acceleration_scale;
        assert!(
            crossover_hz <= DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ + 1e-9,
            "dof {d}: {crossover_hz}"
        );
        assert_eq!(capped, d == 5, "dof {d}: crossover {crossover_hz} Hz");
    }
}

#[test]
fn non_positive_crossover_cap_is_rejected() {
    let plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
    let design = BaseDesign {
        acceleration_crossover_max_hz: 0.0,
        ..BaseDesign::default()
    };
    let e = BaseLoopParams::designed(&plant.describe_table(0).unwrap(), &design).unwrap_err();
    assert!(e.to_string().contains("acceleration_crossover_max_hz"), "{e}");
}
