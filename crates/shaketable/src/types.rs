//! Fixed-size vector types: shapes in types, no heap in the control loop.

use nalgebra::{SMatrix, SVector};

/// Number of rigid-body degrees of freedom of one table: x, y, z, rx, ry, rz.
pub const N_DOF: usize = 6;
/// Number of actuators of one table, in the order X1, Y1, X2, Y2, Z1, Z2, Z3, Z4.
pub const N_ACT: usize = 8;
/// Number of gravity-balance chambers of one table (one in series with each vertical actuator).
pub const N_BALANCE: usize = 4;

/// A vector in DOF space `[x, y, z, rx, ry, rz]` (m, m, m, rad, rad, rad).
pub type DofVec = SVector<f64, N_DOF>;
/// A vector in actuator space, order `[X1, Y1, X2, Y2, Z1, Z2, Z3, Z4]`.
pub type ActVec = SVector<f64, N_ACT>;
/// A vector over the four gravity-balance chambers (one per vertical actuator Z1..Z4).
pub type BalanceVec = SVector<f64, N_BALANCE>;
/// DOF x actuator matrix (6 x 8), e.g. the synthesis matrix H_h.
pub type DofActMat = SMatrix<f64, N_DOF, N_ACT>;
/// Actuator x DOF matrix (8 x 6), e.g. the decomposition matrix H_f.
pub type ActDofMat = SMatrix<f64, N_ACT, N_DOF>;
/// Actuator x actuator matrix (8 x 8), e.g. the inner-force projector H_if.
pub type ActActMat = SMatrix<f64, N_ACT, N_ACT>;

/// Names of the DOFs, in vector order (used for CSV columns and JSON keys).
pub const DOF_NAMES: [&str; N_DOF] = ["x", "y", "z", "rx", "ry", "rz"];
/// Names of the actuators, in vector order.
pub const ACT_NAMES: [&str; N_ACT] = ["X1", "Y1", "X2", "Y2", "Z1", "Z2", "Z3", "Z4"];
/// Indices of the horizontal actuators in [`ActVec`].
pub const HORIZONTAL_ACTS: [usize; 4] = [0, 1, 2, 3];
/// Indices of the vertical actuators in [`ActVec`].
pub const VERTICAL_ACTS: [usize; 4] = [4, 5, 6, 7];

/// One degree of freedom of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    X,
    Y,
    Z,
    Rx,
    Ry,
    Rz,
}

impl Dof {
    /// All DOFs in vector order.
    pub const ALL: [Dof; N_DOF] = [Dof::X, Dof::Y, Dof::Z, Dof::Rx, Dof::Ry, Dof::Rz];

    /// Index of this DOF in a [`DofVec`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name, as in [`DOF_NAMES`].
    pub fn name(self) -> &'static str {
        DOF_NAMES[self.index()]
    }

    /// True for rotations (values in rad), false for translations (values in m).
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }

    /// Parse a DOF name (`x`, `y`, `z`, `rx`, `ry`, `rz`, case-insensitive).
    pub fn parse(name: &str) -> Option<Dof> {
        let lower = name.to_ascii_lowercase();
        Dof::ALL.into_iter().find(|d| d.name() == lower)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dof_names_round_trip_through_parse() {
        for dof in Dof::ALL {
            assert_eq!(Dof::parse(dof.name()), Some(dof));
            assert_eq!(Dof::parse(&dof.name().to_uppercase()), Some(dof));
        }
        assert_eq!(Dof::parse("w"), None);
    }
}
