//! Hydraulic oil and the supply/return pressures it works between.

use crate::validate::param::{ParamError, finite, positive};

/// Properties of the hydraulic oil.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OilParams {
    /// Effective bulk modulus β, Pa. Default 1.4e9 Pa: mineral oil is 1.5-1.8 GPa, entrained
    /// air and hose/manifold compliance bring the effective value to 0.7-1.4 GPa (Merritt,
    /// *Hydraulic Control Systems*, 1967, ch. 2); we take the stiff end for hard-piped actuators.
    pub bulk_modulus: f64,
    /// Density, kg/m^3 (ISO VG 46 mineral oil, 870 kg/m^3). Informational: orifice gains are
    /// set from the rated flow, which already contains sqrt(2/ρ).
    pub density: f64,
}

impl Default for OilParams {
    fn default() -> Self {
        Self {
            bulk_modulus: 1.4e9,
            density: 870.0,
        }
    }
}

impl OilParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("bulk_modulus", self.bulk_modulus)?;
        positive("density", self.density)
    }
}

/// Pressures of one table's hydraulic supply (gauge pressures, Pa).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupplyParams {
    /// Supply pressure p_s, Pa. Paper section 2.2: 25 MPa.
    pub supply_pressure: f64,
    /// Return-line back pressure p_r, Pa. Default 0.2 MPa (typical return filter + cooler drop).
    pub return_pressure: f64,
    /// Lowest chamber pressure (cavitation, vapour pressure of oil in gauge), Pa. Default -0.09 MPa.
    pub cavitation_pressure: f64,
    /// Cross-port relief setting, Pa. Default 28 MPa (112 % of supply, usual relief margin).
    pub relief_pressure: f64,
}

impl Default for SupplyParams {
    fn default() -> Self {
        Self {
            supply_pressure: 25e6,
            return_pressure: 0.2e6,
            cavitation_pressure: -0.09e6,
            relief_pressure: 28e6,
        }
    }
}

impl SupplyParams {
    /// Check every field and their order (cavitation < return < supply <= relief).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("supply_pressure", self.supply_pressure)?;
        finite("return_pressure", self.return_pressure)?;
        finite("cavitation_pressure", self.cavitation_pressure)?;
        if self.return_pressure >= self.supply_pressure {
            return Err(ParamError {
                field: "return_pressure".into(),
                value: self.return_pressure,
                reason: "must be below supply_pressure",
            });
        }
        if self.cavitation_pressure >= self.return_pressure {
            return Err(ParamError {
                field: "cavitation_pressure".into(),
                value: self.cavitation_pressure,
                reason: "must be below return_pressure",
            });
        }
        if self.relief_pressure.is_nan() || self.relief_pressure < self.supply_pressure {
            return Err(ParamError {
                field: "relief_pressure".into(),
                value: self.relief_pressure,
                reason: "must be >= supply_pressure",
            });
        }
        Ok(())
    }
}
