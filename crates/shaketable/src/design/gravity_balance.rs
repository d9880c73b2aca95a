//! Gravity balance, eqs (5)-(8): balance pressures, volume change and the stage accumulators.
//!
//! Eqs (5)-(6) print "F_bmin" but compute a pressure, p = m g / (4 A_b) = m g / (pi d^2); the
//! printed 1.56/4.68 MPa imply d = 100 mm, never stated (docs/paper-errata.md, "Eqs 5-6").
//! "Fluctuation less than 12 %" is read as +-12 % around the balance pressure (1.373 to
//! 1.747 MPa). Eq. (7)'s l = 200 mm is the
//! full vertical stroke (2 x 0.1 m). Eq. (8) is the isothermal accumulator formula.

use std::f64::consts::PI;

use serde::Serialize;

use super::spec::DesignSpec;
use super::standard::r5_ceil;
use crate::units::G;

/// One accumulator stage sized by eq. (8).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BalanceStage {
    /// Nominal balance pressure [Pa].
    pub pressure_pa: f64,
    /// Lowest working pressure P_min = p (1 - fluctuation) [Pa].
    pub min_pressure_pa: f64,
    /// Highest working pressure P_max = p (1 + fluctuation) [Pa].
    pub max_pressure_pa: f64,
    /// Pre-charge P_0 = ratio * P_min [Pa].
    pub precharge_pa: f64,
    /// Eq. (8): V = (P_min / P_0) (P_max / (P_max - P_min)) V_bmax [m^3].
    pub volume_m3: f64,
    /// The R5 accumulator size at or above `volume_m3` (standard sizes ..., 6.3, 10, 16 L) [m^3].
    pub chosen_volume_m3: f64,
}

/// Eqs (5)-(8).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GravityBalanceDesign {
    /// Effective area of one balance chamber A_b = pi d^2 / 4 [m^2].
    pub chamber_area_m2: f64,
    /// Eq. (5): m0 g / (4 A_b) [Pa] (table only, first stage).
    pub min_pressure_pa: f64,
    /// Eq. (6): (m0 + m) g / (4 A_b) [Pa] (table and maximum load, second stage).
    pub max_pressure_pa: f64,
    /// Eq. (7): A_b l [m^3].
    pub volume_change_m3: f64,
    /// Eq. (8) volume of the first (low-pressure) stage [m^3].
    pub stage1_accumulator_m3: f64,
    /// The same formula at the second-stage pressure [m^3] (scale-free in pressure: same volume).
    pub stage2_accumulator_m3: f64,
    /// First stage in full.
    pub stage1: BalanceStage,
    /// Second stage in full.
    pub stage2: BalanceStage,
}

fn stage(spec: &DesignSpec, pressure: f64, volume_change: f64) -> BalanceStage {
    let f = spec.balance_pressure_fluctuation;
    let p_min = pressure * (1.0 - f);
    let p_max = pressure * (1.0 + f);
    let p0 = spec.balance_precharge_ratio * p_min;
    let volume = (p_min / p0) * (p_max / (p_max - p_min)) * volume_change;
    BalanceStage {
        pressure_pa: pressure,
        min_pressure_pa: p_min,
        max_pressure_pa: p_max,
        precharge_pa: p0,
        volume_m3: volume,
        chosen_volume_m3: r5_ceil(volume * 1e3) * 1e-3,
    }
}

/// Eqs (5)-(8) for the spec.
pub fn design_gravity_balance(spec: &DesignSpec) -> GravityBalanceDesign {
    let area = PI / 4.0 * spec.balance_chamber_diameter_m.powi(2);
    let n = spec.vertical_cylinders as f64;
    let p_min = spec.table_mass_kg * G / (n * area);
    let p_max = (spec.table_mass_kg + spec.max_load_mass_kg) * G / (n * area);
    let dv = area * spec.vertical_stroke_m;
    let s1 = stage(spec, p_min, dv);
    let s2 = stage(spec, p_max, dv);
    GravityBalanceDesign {
        chamber_area_m2: area,
        min_pressure_pa: p_min,
        max_pressure_pa: p_max,
        volume_change_m3: dv,
        stage1_accumulator_m3: s1.volume_m3,
        stage2_accumulator_m3: s2.volume_m3,
        stage1: s1,
        stage2: s2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_eqs_5_to_8() {
        let g = design_gravity_balance(&DesignSpec::paper());
        // Eq. (5): 5000 * 9.8 / (pi 0.1^2) = 1.5597 MPa (paper 1.56).
        assert!((g.min_pressure_pa - 1.5597e6).abs() < 1e2);
        // Eq. (6): 15000 * 9.8 / (pi 0.01) = 4.679 MPa (paper 4.68).
        assert!((g.max_pressure_pa / 4.68e6 - 1.0).abs() < 0.01);
        // +-12 %: 1.373 / 1.747 MPa (paper).
        assert!((g.stage1.min_pressure_pa / 1.373e6 - 1.0).abs() < 0.001);
        assert!((g.stage1.max_pressure_pa / 1.747e6 - 1.0).abs() < 0.001);
        // Eq. (7): pi/4 0.1^2 * 0.2 = 1.5708 L (paper 1.57).
        assert!((g.volume_change_m3 - 1.5708e-3).abs() < 1e-7);
        // Eq. (8): (1/0.85)(1.12/0.24) 1.5708 L = 8.624 L (paper 8.63, within 1 %).
        assert!((g.stage1_accumulator_m3 / 8.63e-3 - 1.0).abs() < 0.01);
        assert!((g.stage1_accumulator_m3 - 1.0 / 0.85 * 1.12 / 0.24 * 1.5708e-3).abs() < 1e-7);
        // Chosen 10 L (paper V_b1t = 10 L).
        assert!((g.stage1.chosen_volume_m3 - 10e-3).abs() < 1e-12);
        // Eq. (8) is homogeneous in pressure: stage 2 gets the same volume (paper chose 6.3 L).
        assert!((g.stage2_accumulator_m3 - g.stage1_accumulator_m3).abs() < 1e-12);
    }
}
