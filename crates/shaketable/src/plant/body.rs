//! Rigid-body inertia about a table's DOF origin (small rotations).
//!
//! For a body of mass m, centre of mass c (from the DOF origin) and inertia I_c about its centre
//! of mass, the generalised mass for `q̈ = [p̈; θ̈]` about the origin is
//!
//! `M = [ m I        -m [c]× ;  m [c]×   I_c - m [c]×[c]× ]`
//!
//! (kinetic energy of `v_c = ṗ - [c]× θ̇`). With c above the origin a horizontal force at the
//! origin also produces rocking: the coupling "translations rock the table" of section 2.4.
//! Velocity-product (gyroscopic) terms are dropped: table rotations are < 1 deg.

use nalgebra::{Matrix3, Matrix6, Vector3};

use crate::hydraulics::ParamError;
use crate::validate::param::{finite, non_negative};

/// A rigid mass: mass, centre of mass and principal inertia about the centre of mass.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigidMass {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass from the reference point (DOF origin), m.
    pub com: Vector3<f64>,
    /// Principal moments of inertia about the centre of mass (x, y, z axes), kg m^2.
    pub inertia: Vector3<f64>,
}

impl Default for RigidMass {
    fn default() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Vector3::zeros(),
        }
    }
}

impl RigidMass {
    /// A solid box of mass m and side lengths (lx, ly, lz), centred at `com`.
    pub fn box_shape(mass: f64, size: Vector3<f64>, com: Vector3<f64>) -> Self {
        let (x2, y2, z2) = (size.x * size.x, size.y * size.y, size.z * size.z);
        Self {
            mass,
            com,
            inertia: Vector3::new(y2 + z2, x2 + z2, x2 + y2) * (mass / 12.0),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("mass", self.mass)?;
        for k in 0..3 {
            finite("com", self.com[k])?;
            non_negative("inertia", self.inertia[k])?;
        }
        Ok(())
    }

    /// Generalised 6x6 mass matrix about the reference point (module documentation).
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        let m = self.mass;
        let c = self.com.cross_matrix();
        let ic = Matrix3::from_diagonal(&self.inertia);
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-c * m));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(c * m));
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&(ic - c * c * m));
        out
    }

    /// Combine two masses about the same reference point (mass-weighted centre of mass,
    /// parallel-axis inertia about the combined centre, principal axes assumed aligned).
    pub fn combine(&self, other: &RigidMass) -> RigidMass {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return RigidMass::default();
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |b: &RigidMass| {
            let d = b.com - com;
            Vector3::new(
                d.y * d.y + d.z * d.z,
                d.x * d.x + d.z * d.z,
                d.x * d.x + d.y * d.y,
            ) * b.mass
                + b.inertia
        };
        RigidMass {
            mass: m,
            com,
            inertia: shift(self) + shift(other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn mass_matrix_of_offset_body_matches_the_sum_of_its_combined_parts() {
        // Independent check: a combined body's matrix equals the sum of the parts' matrices
        // only if the off-diagonal diagonal-inertia products vanish, which holds for parts on one axis.
        let a = RigidMass::box_shape(5000.0, Vector3::new(2.5, 2.5, 0.6), Vector3::new(0.0, 0.0, 0.15));
        let b = RigidMass::box_shape(1000.0, Vector3::new(1.0, 1.0, 1.0), Vector3::new(0.0, 0.0, 1.0));
        let sum = a.mass_matrix() + b.mass_matrix();
        assert_relative_eq!(a.combine(&b).mass_matrix(), sum, epsilon = 1e-6);
    }

    #[test]
    fn box_inertia_is_the_textbook_formula() {
        // I_xx = m (b^2 + c^2)/12.
        let a = RigidMass::box_shape(12.0, Vector3::new(1.0, 2.0, 3.0), Vector3::zeros());
        assert_relative_eq!(a.inertia, Vector3::new(13.0, 10.0, 5.0), epsilon = 1e-12);
    }
}
