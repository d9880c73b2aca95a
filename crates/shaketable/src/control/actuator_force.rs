//! Actuator output forces from chamber pressures: `F_i = p_a,i A_a,i - p_b,i A_b,i`.
//!
//! Chamber A extends the piston, chamber B retracts it (see [`TableMeasurement`]). Areas from
//! section 2.2: piston 140 mm, rod 100 mm. The horizontal cylinders are asymmetric (single rod):
//! A_a = pi/4 0.14^2 = 153.94 cm^2 (full bore), A_b = pi/4 (0.14^2 - 0.10^2) = 75.40 cm^2
//! (annulus). The vertical cylinders are symmetric (double rod), 75.40 / 75.40 cm^2.
//!
//! [`TableMeasurement`]: crate::io::TableMeasurement

use crate::control::param_error::{ControlParamError, check_positive};
use crate::types::{ActVec, HORIZONTAL_ACTS, N_ACT, VERTICAL_ACTS};

/// Piston diameter of every actuator (section 2.2), m.
pub const PISTON_DIAMETER: f64 = 0.140;
/// Rod diameter of every actuator (section 2.2), m.
pub const ROD_DIAMETER: f64 = 0.100;

/// Full-bore area pi/4 D^2 = 153.94 cm^2.
pub fn full_bore_area() -> f64 {
    std::f64::consts::FRAC_PI_4 * PISTON_DIAMETER * PISTON_DIAMETER
}

/// Annulus area pi/4 (D^2 - d^2) = 75.40 cm^2.
pub fn annulus_area() -> f64 {
    std::f64::consts::FRAC_PI_4 * (PISTON_DIAMETER * PISTON_DIAMETER - ROD_DIAMETER * ROD_DIAMETER)
}

/// Effective piston areas of the eight actuators, m^2.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CylinderAreas {
    /// Area on which chamber A's pressure extends the piston.
    pub a: ActVec,
    /// Area on which chamber B's pressure retracts the piston.
    pub b: ActVec,
}

impl Default for CylinderAreas {
    /// The paper's cylinders: horizontal 153.94 / 75.40 cm^2, vertical 75.40 / 75.40 cm^2.
    fn default() -> Self {
        let mut a = ActVec::zeros();
        let mut b = ActVec::zeros();
        for i in HORIZONTAL_ACTS {
            a[i] = full_bore_area();
            b[i] = annulus_area();
        }
        for i in VERTICAL_ACTS {
            a[i] = annulus_area();
            b[i] = annulus_area();
        }
        Self { a, b }
    }
}

impl CylinderAreas {
    /// Every area must be finite and positive.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        for i in 0..N_ACT {
            check_positive("areas.a", self.a[i]).map_err(|e| ControlParamError { index: Some(i), ..e })?;
            check_positive("areas.b", self.b[i]).map_err(|e| ControlParamError { index: Some(i), ..e })?;
        }
        Ok(())
    }

    /// Output force of each actuator, N (positive extends).
    pub fn forces(&self, pressure_a: &ActVec, pressure_b: &ActVec) -> ActVec {
        pressure_a.component_mul(&self.a) - pressure_b.component_mul(&self.b)
    }

    /// Load pressure of each actuator, `F_i / A_a,i` (Pa): equals p_a - p_b for the symmetric
    /// vertical cylinders; for the asymmetric ones it is the force expressed on the full bore.
    pub fn load_pressures(&self, pressure_a: &ActVec, pressure_b: &ActVec) -> ActVec {
        self.forces(pressure_a, pressure_b).component_div(&self.a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_areas_match_section_2_2() {
        // Section 2.2: full bore 153.94 cm^2, annulus 75.40 cm^2 (140/100 mm, pi/4 D^2 by hand).
        let areas = CylinderAreas::default();
        assert!((areas.a[0] * 1e4 - 153.94).abs() < 0.01);
        assert!((areas.b[0] * 1e4 - 75.40).abs() < 0.01);
        assert_eq!(areas.a[5], areas.b[5]);
    }

    #[test]
    fn balanced_asymmetric_cylinder_has_zero_force() {
        // p_a A_a = p_b A_b: hand value with p_b = 10 MPa.
        let areas = CylinderAreas::default();
        let pb = ActVec::repeat(10e6);
        let pa = pb.component_mul(&areas.b).component_div(&areas.a);
        let f = areas.forces(&pa, &pb);
        assert!(f.amax() < 1e-6);
        // Vertical: 1 MPa difference on 75.40 cm^2 is 7540 N.
        let f = areas.forces(&ActVec::repeat(11e6), &ActVec::repeat(10e6));
        assert!((f[6] - 7539.8).abs() < 0.1);
    }

    #[test]
    fn a_non_positive_area_is_named_with_its_index() {
        let mut areas = CylinderAreas::default();
        areas.b[3] = 0.0;
        let e = areas.validate().unwrap_err();
        assert_eq!((e.field, e.index), ("areas.b", Some(3)));
    }
}
