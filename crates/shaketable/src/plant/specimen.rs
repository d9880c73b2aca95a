//! The specimen: a rigid body spanning two tables, attached to each by a stiff 6-DOF
//! spring-damper (paper section 2.1: 7.5 m x 2.5 m x 0.3 m welded steel plates, 6 t, with a
//! 300 kg, 2 m diameter, 0.2 m high cylinder welded on top).
//!
//! Link j joins point `r_t` of table j (table frame) to point `r_s` of the specimen (from its
//! centre of mass). With small rotations the relative displacement is
//! `d = (p_s + θ_s × r_s) - (p_t + θ_t × r_t)`, and the force on the specimen is
//! `F = F_0 - k_t d - c_t ḋ`, the moment `r_s × F - k_r (θ_s - θ_t) - c_r (θ̇_s - θ̇_t) + τ_0`;
//! the table receives the opposite. `F_0`, `τ_0` are the static preloads (the specimen's weight
//! shared by lever rule), so the home pose is an equilibrium.

use nalgebra::Vector3;

use super::body::RigidMass;
use crate::hydraulics::ParamError;
use crate::validate::param::{non_negative, positive};

/// One specimen.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpecimenParams {
    /// Index of the first table (0-based).
    pub table_a: usize,
    /// Index of the second table.
    pub table_b: usize,
    /// Plates: mass, kg. Default 5700 (6 t total minus the 300 kg cylinder).
    pub plate_mass: f64,
    /// Plates: size (length along the tables' line, width, thickness), m. 7.5 x 2.5 x 0.3.
    pub plate_size: Vector3<f64>,
    /// Top cylinder: mass, kg (300), diameter (2 m), height (0.2 m).
    pub cylinder_mass: f64,
    /// Top cylinder diameter, m.
    pub cylinder_diameter: f64,
    /// Top cylinder height, m.
    pub cylinder_height: f64,
    /// Offset of the specimen's centre of mass from the span centre, m: sets the mass split
    /// between the tables. Default (-0.25, 0.05, 0) with tables 5 m apart: table a (at -x)
    /// carries 55 % (our choice, for the paper's "possible eccentricity of the load mass").
    pub eccentricity: Vector3<f64>,
    /// Translational link stiffness, N/m per axis. Default 5e8 (bolted stiff specimen: first
    /// specimen-on-links mode ≈ 65 Hz, above the 50 Hz band; our choice).
    pub link_stiffness: f64,
    /// Translational link damping, N·s/m. Default 5e4 (≈ 2 % of critical).
    pub link_damping: f64,
    /// Rotational link stiffness, N·m/rad per axis. Default 1e8.
    pub link_rotational_stiffness: f64,
    /// Rotational link damping, N·m·s/rad. Default 1e4.
    pub link_rotational_damping: f64,
}

impl Default for SpecimenParams {
    fn default() -> Self {
        Self {
            table_a: 0,
            table_b: 1,
            plate_mass: 5700.0,
            plate_size: Vector3::new(7.5, 2.5, 0.3),
            cylinder_mass: 300.0,
            cylinder_diameter: 2.0,
            cylinder_height: 0.2,
            eccentricity: Vector3::new(-0.25, 0.05, 0.0),
            link_stiffness: 5e8,
            link_damping: 5e4,
            link_rotational_stiffness: 1e8,
            link_rotational_damping: 1e4,
        }
    }
}

impl SpecimenParams {
    /// Check every field (table indices against `num_tables`).
    pub fn validate(&self, num_tables: usize) -> Result<(), ParamError> {
        let bad_index = |field: &str, v: usize| ParamError {
            field: field.to_string(),
            value: v as f64,
            reason: "must name an existing, different table",
        };
        if self.table_a >= num_tables {
            return Err(bad_index("table_a", self.table_a));
        }
        if self.table_b >= num_tables || self.table_b == self.table_a {
            return Err(bad_index("table_b", self.table_b));
        }
        positive("plate_mass", self.plate_mass)?;
        for k in 0..3 {
            positive("plate_size", self.plate_size[k])?;
        }
        non_negative("cylinder_mass", self.cylinder_mass)?;
        non_negative("cylinder_diameter", self.cylinder_diameter)?;
        non_negative("cylinder_height", self.cylinder_height)?;
        positive("link_stiffness", self.link_stiffness)?;
        non_negative("link_damping", self.link_damping)?;
        positive("link_rotational_stiffness", self.link_rotational_stiffness)?;
        non_negative("link_rotational_damping", self.link_rotational_damping)
    }

    /// The specimen as a rigid mass about the centre of its plates' base: plates + cylinder on
    /// top, both shifted by `eccentricity`.
    pub fn body_about_plate_base(&self) -> RigidMass {
        let t = self.plate_size.z;
        let plates = RigidMass::box_shape(
            self.plate_mass,
            self.plate_size,
            self.eccentricity + Vector3::new(0.0, 0.0, t / 2.0),
        );
        let r2 = (self.cylinder_diameter / 2.0).powi(2);
        let h2 = self.cylinder_height.powi(2);
        let m = self.cylinder_mass;
        let cylinder = RigidMass {
            mass: m,
            com: self.eccentricity + Vector3::new(0.0, 0.0, t + self.cylinder_height / 2.0),
            inertia: Vector3::new(
                m * (3.0 * r2 + h2) / 12.0,
                m * (3.0 * r2 + h2) / 12.0,
                m * r2 / 2.0,
            ),
        };
        plates.combine(&cylinder)
    }
}
