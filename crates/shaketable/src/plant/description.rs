//! The simulated plant describes its tables as a lab would describe a rig
//! ([`TableDescription`]): the base-loop gain design reads nothing else of the simulation.

use nalgebra::{Matrix6, Vector3};

use crate::hydraulics::{ActuatorParams, SupplyParams};
use crate::io::TableDescription;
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
