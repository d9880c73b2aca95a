//! The simulated plant describes its tables as a lab would describe a rig
//! ([`TableDescription`]): the base-loop gain design reads nothing else of the simulation.

use nalgebra::{Matrix6, Vector3};

use crate::control::base_design::TableDescription;
use crate::hydraulics::{ActuatorParams, SupplyParams};
use crate::types::N_ACT;
use crate::units::G;

use super::{MultiTablePlant, PlantError, RigidMass};

/// Flow gain at null of one actuator: rated velocity scaled by the root of the land drop at the
/// null pressures over the rated drop per land, extending and retracting averaged.
pub fn null_velocity_gain(actuator: &ActuatorParams, supply: &SupplyParams) -> f64 {
    let v = &actuator.valve;
    let (pa, _) = actuator.null_pressures(supply);
    let per_land = v.rated_pressure_drop / 2.0;
    let rated_velocity = v.rated_flow / actuator.cylinder.area_a;
    let extend = ((supply.supply_pressure - pa) / per_land).sqrt();
    // Retracting: the A land meters out to return (the B side follows with its own ratio).
    let retract = ((pa - supply.return_pressure) / per_land).sqrt();
    rated_velocity * 0.5 * (extend + retract)
}

/// Mass matrix of a point mass `m` at `r` about the DOF origin.
fn point_mass(m: f64, r: Vector3<f64>) -> Matrix6<f64> {
    RigidMass {
        mass: m,
        com: r,
        inertia: Vector3::zeros(),
    }
    .mass_matrix()
}

/// Every table of the plant built from `params`, as [`MultiTablePlant::describe_table`] gives
/// it: the description the controller's gain design reads when the plant is simulated.
pub fn describe_tables(params: &super::PlantParams) -> Result<Vec<TableDescription>, PlantError> {
    let plant = MultiTablePlant::try_new(params.clone())?;
    (0..params.num_tables).map(|t| plant.describe_table(t)).collect()
}

impl MultiTablePlant {
    /// Table `table` as a [`TableDescription`] from the nominal parameters: valve flow gains at
    /// null, oil-column stiffness at mid stroke, areas, the layout, and the mass per DOF of the
    /// table plus its share of the specimen. The share is the static vertical load the plant
    /// computes for the table (lever rule, [`MultiTablePlant::static_vertical_load`]) minus the
    /// table's own weight, a point mass at the specimen's mid-height above the table top (it adds
    /// `m_s` to every translation and `m_s h²` to rx and ry; the stiff links make the specimen
    /// move with the tables in translation).
    pub fn describe_table(&self, table: usize) -> Result<TableDescription, PlantError> {
        let params = self.params();
        if table >= params.num_tables {
            return Err(PlantError::NoSuchTable {
                table,
                tables: params.num_tables,
            });
        }
        let beta = params.oil.bulk_modulus;
        let mut velocity_gain_at_null = [0.0; N_ACT];
        let mut oil_column_stiffness = [0.0; N_ACT];
        let mut area_a = [0.0; N_ACT];
        let mut area_b = [0.0; N_ACT];
        for i in 0..N_ACT {
            let a = if i < 4 {
                &params.horizontal
            } else {
                &params.vertical
            };
            velocity_gain_at_null[i] = null_velocity_gain(a, &params.supply);
            oil_column_stiffness[i] = a.cylinder.oil_column_stiffness(beta, 0.0);
            area_a[i] = a.cylinder.area_a;
            area_b[i] = a.cylinder.area_b;
        }
        let body = params.table.body();
        let static_vertical_load_n = self.static_vertical_load(table);
        let share = (static_vertical_load_n / G - body.mass).max(0.0);
        let share_height = params.table.top_height
            + params
                .specimens
                .iter()
                .find(|s| s.table_a == table || s.table_b == table)
                .map_or(0.0, |s| s.plate_size.z / 2.0);
        let m = body.mass_matrix() + point_mass(share, Vector3::new(0.0, 0.0, share_height));
        Ok(TableDescription {
            period_s: params.period,
            layout: params.table.layout,
            dof_mass: std::array::from_fn(|d| m[(d, d)]),
            static_vertical_load_n,
            velocity_gain_at_null,
            oil_column_stiffness,
            area_a,
            area_b,
            balance_chamber_area: params.balance.area,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::base::BaseLoopParams;
    use crate::control::base_design::{
        BaseDesign, DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ, TablePhysics, capped_acceleration_gain,
        place_poles,
    };
    use crate::plant::PlantParams;
    use crate::types::N_DOF;

    #[test]
    fn capped_acceleration_gain_limits_the_crossover() {
        // Hand computation: Kq = 1 m/s, w_h = 2π·50 rad/s, cap 40 Hz:
        // Ka_max = 2π·40 / (2π·50)² = 40 / (2π·2500) = 2.546e-3 s².
        let w_h = std::f64::consts::TAU * 50.0;
        let ka_max = 40.0 / (std::f64::consts::TAU * 2500.0);
        assert!((capped_acceleration_gain(1.0, 1.0, w_h, 40.0) - ka_max).abs() < 1e-12);
        // Below the cap the gain is kept.
        assert_eq!(capped_acceleration_gain(1e-3, 1.0, w_h, 40.0), 1e-3);
    }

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
}
