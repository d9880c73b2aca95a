//! Hydraulic design of section 2: cylinders (eqs 1-3), valves (eq 4, Fig. 5), capability curve
//! (Fig. 4), gravity balance (eqs 5-8), power supply (eqs 9-13).
//!
//! ```
//! use shaketable::design::{DesignReport, DesignSpec};
//! use shaketable::signals::record::parse_record;
//! # let text = "DT= 0.01\n0.0\n0.1\n-0.1\n0.05\n0.0\n";
//! let record = parse_record(text, "record", None).unwrap();
//! let report = DesignReport::compute(&DesignSpec::paper(), &record).unwrap();
//! assert!((report.horizontal.cylinder.max_dynamic_force_n - 147_000.0).abs() < 1e-6);
//! ```

pub mod capability;
pub mod cylinder;
pub mod error;
pub mod gravity_balance;
pub mod power_supply;
pub mod report;
pub mod spec;
pub mod standard;
pub mod valve;

use serde::Serialize;

pub use capability::{CapabilityCurve, CapabilityPoint};
pub use cylinder::{CylinderDesign, CylinderKind};
pub use error::DesignError;
pub use gravity_balance::GravityBalanceDesign;
pub use power_supply::{PowerSupplyDesign, PowerSupplySeries};
pub use report::ReportLine;
pub use spec::DesignSpec;
pub use valve::{LoadMatch, ValveDesign};

use crate::signals::record::Record;

/// The design of one direction: cylinder, valve, capability curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DirectionDesign {
    /// Cylinder sizing, eqs (1)-(3) (its fields appear at this level in JSON).
    #[serde(flatten)]
    pub cylinder: CylinderDesign,
    /// Eq. (4): flow at maximum velocity [m^3/s].
    pub max_flow_m3_s: f64,
    /// The chosen rated valve flow [m^3/s].
    pub rated_valve_flow_m3_s: f64,
    /// Valve sizing and the load-matching checks of Fig. 5.
    pub valve: ValveDesign,
    /// Capability curve of Fig. 4 for this direction.
    pub capability: CapabilityCurve,
}

/// Every number of section 2 for one spec and one record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignReport {
    /// The spec, SI.
    pub spec: DesignSpec,
    /// X/Y cylinders (single rod) and their valves.
    pub horizontal: DirectionDesign,
    /// Z cylinders (double rod) and their valves.
    pub vertical: DirectionDesign,
    /// Eqs (5)-(8).
    pub gravity_balance: GravityBalanceDesign,
    /// Eqs (9)-(13).
    pub power_supply: PowerSupplyDesign,
}

impl DesignReport {
    /// Compute the whole design. The spec is validated first.
    pub fn compute(spec: &DesignSpec, record: &Record) -> Result<Self, DesignError> {
        spec.validate()?;
        let h_cyl = cylinder::design_cylinder(spec, CylinderKind::HorizontalSingleRod)?;
        let v_cyl = cylinder::design_cylinder(spec, CylinderKind::VerticalDoubleRod)?;
        let h_curve = CapabilityCurve::new(
            spec.max_displacement_xy_m,
            spec.max_velocity_m_s,
            spec.max_acceleration_m_s2,
        );
        let v_curve = CapabilityCurve::new(
            spec.max_displacement_z_m,
            spec.max_velocity_m_s,
            spec.max_acceleration_m_s2,
        );
        let h_valve = valve::design_valve(spec, &h_cyl, &h_curve);
        let v_valve = valve::design_valve(spec, &v_cyl, &v_curve);
        let power = power_supply::design_power_supply(spec, &h_cyl, &v_cyl, record)?;
        Ok(Self {
            spec: spec.clone(),
            horizontal: DirectionDesign {
                max_flow_m3_s: h_valve.max_flow_m3_s,
                rated_valve_flow_m3_s: h_valve.rated_flow_m3_s,
                cylinder: h_cyl,
                valve: h_valve,
                capability: h_curve,
            },
            vertical: DirectionDesign {
                max_flow_m3_s: v_valve.max_flow_m3_s,
                rated_valve_flow_m3_s: v_valve.rated_flow_m3_s,
                cylinder: v_cyl,
                valve: v_valve,
                capability: v_curve,
            },
            gravity_balance: gravity_balance::design_gravity_balance(spec),
            power_supply: power,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::record::parse_record;

    fn paper_report() -> DesignReport {
        let rec = parse_record(
            include_str!("../../tests/data/elcentro.dat"),
            "elcentro.dat",
            None,
        )
        .unwrap();
        DesignReport::compute(&DesignSpec::paper(), &rec).unwrap()
    }

    #[test]
    fn json_has_the_contract_keys() {
        let json = serde_json_like(&paper_report());
        for key in [
            "horizontal.max_dynamic_force_n",
            "horizontal.required_area_m2",
            "horizontal.bore_m",
            "horizontal.rod_m",
            "horizontal.static_push_n",
            "horizontal.static_pull_n",
            "horizontal.max_flow_m3_s",
            "horizontal.rated_valve_flow_m3_s",
            "vertical.max_dynamic_force_n",
            "vertical.required_area_m2",
            "vertical.bore_m",
            "vertical.rod_m",
            "vertical.static_push_n",
            "vertical.static_pull_n",
            "vertical.max_flow_m3_s",
            "vertical.rated_valve_flow_m3_s",
            "gravity_balance.min_pressure_pa",
            "gravity_balance.max_pressure_pa",
            "gravity_balance.volume_change_m3",
            "gravity_balance.stage1_accumulator_m3",
            "power_supply.average_flow_m3_s",
            "power_supply.pump_flow_m3_s",
            "power_supply.accumulator_working_volume_m3",
            "power_supply.accumulator_volume_m3",
        ] {
            assert!(json.contains(&key.to_string()), "missing {key}");
        }
    }

    /// Dotted paths of every leaf of the serialised report.
    fn serde_json_like(report: &DesignReport) -> Vec<String> {
        let value = serde_json::to_value(report).expect("report serialises");
        let mut out = Vec::new();
        walk(&value, String::new(), &mut out);
        out
    }

    fn walk(v: &serde_json::Value, path: String, out: &mut Vec<String>) {
        if let serde_json::Value::Object(t) = v {
            for (k, child) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                walk(child, p, out);
            }
        } else {
            out.push(path);
        }
    }

    #[test]
    fn invalid_spec_is_rejected_by_compute() {
        let rec = Record::try_new("r", 0.01, vec![0.0, 0.1, 0.0]).unwrap();
        let mut spec = DesignSpec::paper();
        spec.table_mass_kg = -1.0;
        let err = DesignReport::compute(&spec, &rec).unwrap_err();
        assert!(err.to_string().contains("table.table_mass_t"), "{err}");
    }
}
