//! Table geometry and the DOF matrices H_h, H_f, H_if (paper eqs 40-42, derived from geometry).
//!
//! ## Layout (top view, paper Fig. 1b; DOF origin at the table centre, in the plane of the
//! horizontal actuators' table hinges)
//!
//! ```text
//!                     Y2 (x = -D1/2, pushes -y)
//!                ┌──────────────┴──────────────┐
//!     X1 ──────► │  Z3(-b,+b)        Z4(+b,+b) │   X1 at y = +D1/2, pushes +x
//!                │             +y              │
//!                │             ▲               │
//!                │             └──► +x         │
//!                │  Z2(-b,-b)        Z1(+b,-b) │ ◄────── X2 at y = -D1/2, pushes -x
//!                └──────────────┬──────────────┘
//!                     Y1 (x = +D1/2, pushes +y)             b = D2/2
//! ```
//!
//! ## Derivation
//! For a small pose `q = [p; θ]` (translation p, rotation vector θ), actuator i with unit line
//! vector `u_i` (from base hinge to table hinge) and table hinge `r_i` lengthens by
//! `δl_i = u_i·(p + θ × r_i) = u_i·p + θ·(r_i × u_i)`. Stacking the eight rows
//! `J_i = [u_iᵀ, (r_i × u_i)ᵀ]` gives the 8x6 Jacobian `δl = J q`. Then
//!
//! - `H_f = J` (DOF to actuator, "decomposition"),
//! - `H_h = pinv(J) = (JᵀJ)⁻¹Jᵀ` (actuator to DOF, "synthesis"; least squares over 8 legs),
//! - `H_if = I - H_f H_h` (eq 42): the orthogonal projector onto the 2-D null space of `Jᵀ`, the
//!   actuator-force patterns that cause no table motion (inner forces).
//!
//! With the layout above this gives the consistent reading of eq 40:
//! `x = (l1 - l3)/2`, `y = (l2 - l4)/2`, `z = mean(Z1..Z4)`, `rx = [-1 -1 1 1]·Z/(4 b)`,
//! `ry = [-1 1 1 -1]·Z/(4 b)`, `rz = [-1 1 -1 1]·(X1,Y1,X2,Y2)/(2 D1)`. The printed eq 40 misses the
//! Z4 column and prints 0.11 for about 0.0112 (mm/deg units); eq 42's vertical block is wrong
//! (docs/paper-errata.md, "Eqs 40-42", has the derivation). D3 does not enter the DOF matrices;
//! we use it as the hinge-to-hinge length of the actuators (it only matters for the exact,
//! nonlinear leg lengths).

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::types::{ActActMat, ActDofMat, ActVec, DofActMat, DofVec, N_ACT};

/// Geometry of one table: hinge points of the eight actuators at the home pose, in metres, in
/// the DOF frame (origin at the table centre in the plane of the horizontal hinges, z up).
#[derive(Debug, Clone, PartialEq)]
pub struct TableGeometry {
    /// Hinge on the table of each actuator (moves with the table).
    pub table_hinge: [Vector3<f64>; N_ACT],
    /// Hinge on the base or reaction wall of each actuator (fixed).
    pub base_hinge: [Vector3<f64>; N_ACT],
}

/// The three parameters of Table 1 that fix the layout.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LayoutParams {
    /// D1: distance between the lines of action of the two X (and the two Y) actuators, m.
    pub d1: f64,
    /// D2: side of the square of the four vertical actuators, m.
    pub d2: f64,
    /// D3: hinge-to-hinge length of each actuator at mid stroke, m (our reading, see module doc).
    pub d3: f64,
    /// Half width of the platform, m (where the horizontal actuators attach).
    pub half_width: f64,
}

impl Default for LayoutParams {
    /// Table 1: D1/D2/D3 = 2.547/1.55/2.7 m, platform 2.5 m x 2.5 m.
    fn default() -> Self {
        Self {
            d1: 2.547,
            d2: 1.55,
            d3: 2.7,
            half_width: 1.25,
        }
    }
}

impl TableGeometry {
    /// Build the layout of the module diagram from Table 1's dimensions.
    pub fn from_layout(p: &LayoutParams) -> Self {
        let a = p.d1 / 2.0;
        let b = p.d2 / 2.0;
        let w = p.half_width;
        let l = p.d3;
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        // (table hinge, unit vector from base to table hinge)
        let lines: [(Vector3<f64>, Vector3<f64>); N_ACT] = [
            (v(-w, a, 0.0), v(1.0, 0.0, 0.0)),  // X1 pushes +x at y = +a
            (v(a, -w, 0.0), v(0.0, 1.0, 0.0)),  // Y1 pushes +y at x = +a
            (v(w, -a, 0.0), v(-1.0, 0.0, 0.0)), // X2 pushes -x at y = -a
            (v(-a, w, 0.0), v(0.0, -1.0, 0.0)), // Y2 pushes -y at x = -a
            (v(b, -b, 0.0), v(0.0, 0.0, 1.0)),  // Z1
            (v(-b, -b, 0.0), v(0.0, 0.0, 1.0)), // Z2
            (v(-b, b, 0.0), v(0.0, 0.0, 1.0)),  // Z3
            (v(b, b, 0.0), v(0.0, 0.0, 1.0)),   // Z4
        ];
        let table_hinge = lines.map(|(r, _)| r);
        let base_hinge = lines.map(|(r, u)| r - u * l);
        Self {
            table_hinge,
            base_hinge,
        }
    }

    /// Table hinge positions in the fixed frame for a pose `q = [x, y, z, rx, ry, rz]`
    /// (rotation `Rz(rz) Ry(ry) Rx(rx)` about the DOF origin, then translation).
    pub fn moved_table_hinges(&self, q: &DofVec) -> [Vector3<f64>; N_ACT] {
        let rot = pose_rotation(q);
        let p = Vector3::new(q[0], q[1], q[2]);
        self.table_hinge.map(|r| rot * r + p)
    }

    /// Exact hinge-to-hinge length change of each actuator from home at pose `q`, m.
    pub fn leg_extensions(&self, q: &DofVec) -> ActVec {
        let moved = self.moved_table_hinges(q);
        ActVec::from_fn(|i, _| {
            (moved[i] - self.base_hinge[i]).norm() - (self.table_hinge[i] - self.base_hinge[i]).norm()
        })
    }

    /// Unit vector of each actuator line (base to table hinge) at the home pose.
    pub fn line_directions(&self) -> [Vector3<f64>; N_ACT] {
        std::array::from_fn(|i| (self.table_hinge[i] - self.base_hinge[i]).normalize())
    }

    /// The 8x6 Jacobian `J` of leg extensions with respect to the pose at home: row i is
    /// `[u_iᵀ, (r_i × u_i)ᵀ]`.
    pub fn jacobian(&self) -> ActDofMat {
        let dirs = self.line_directions();
        let mut j = ActDofMat::zeros();
        for i in 0..N_ACT {
            let u = dirs[i];
            let m = self.table_hinge[i].cross(&u);
            for k in 0..3 {
                j[(i, k)] = u[k];
                j[(i, 3 + k)] = m[k];
            }
        }
        j
    }
}

impl Default for TableGeometry {
    fn default() -> Self {
        Self::from_layout(&LayoutParams::default())
    }
}

/// Rotation matrix of a pose, `Rz(rz) Ry(ry) Rx(rx)`.
pub fn pose_rotation(q: &DofVec) -> Matrix3<f64> {
    Rotation3::from_euler_angles(q[3], q[4], q[5]).into_inner()
}

/// The DOF matrices of one table (paper Fig. 8 and eqs 40-42).
#[derive(Debug, Clone, PartialEq)]
pub struct DofMatrices {
    /// Synthesis matrix H_h (6x8): actuator displacements to DOF, eq 40.
    pub h_h: DofActMat,
    /// Decomposition matrix H_f (8x6): DOF to actuator displacements, eq 41.
    pub h_f: ActDofMat,
    /// Inner-force projector H_if = I - H_f H_h (8x8, symmetric, rank 2), eq 42.
    pub h_if: ActActMat,
}

impl DofMatrices {
    /// Derive the matrices from the geometry (see the module documentation).
    pub fn from_geometry(g: &TableGeometry) -> Self {
        let h_f = g.jacobian();
        // J has full column rank 6 for any sane layout, so (JᵀJ)⁻¹Jᵀ is the pseudo-inverse.
        let jtj = h_f.transpose() * h_f;
        let inv = jtj.try_inverse().unwrap_or_else(nalgebra::Matrix6::<f64>::zeros);
        let h_h = inv * h_f.transpose();
        let h_if = ActActMat::identity() - h_f * h_h;
        Self { h_h, h_f, h_if }
    }

    /// DOF vector from actuator values (`H_h l`).
    pub fn to_dof(&self, act: &ActVec) -> DofVec {
        self.h_h * act
    }

    /// Actuator values from a DOF vector (`H_f q`).
    pub fn to_actuators(&self, dof: &DofVec) -> ActVec {
        self.h_f * dof
    }

    /// Inner part of an actuator-space vector (`H_if f`), e.g. inner forces from actuator forces.
    pub fn inner(&self, act: &ActVec) -> ActVec {
        self.h_if * act
    }
}

impl Default for DofMatrices {
    fn default() -> Self {
        Self::from_geometry(&TableGeometry::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn paper() -> DofMatrices {
        DofMatrices::default()
    }

    #[test]
    fn synthesis_times_decomposition_is_identity() {
        let m = paper();
        assert_relative_eq!(m.h_h * m.h_f, nalgebra::Matrix6::identity(), epsilon = 1e-12);
    }

    #[test]
    fn synthesis_rows_match_the_consistent_reading_of_eq_40() {
        // Hand-derived rows (docs/paper-errata.md, "Eqs 40-42"): cv = 1/(4 * D2/2), ch = 1/(4 * D1/2).
        let m = paper();
        let cv = 1.0 / (4.0 * 0.775);
        let ch = 1.0 / (4.0 * 1.2735);
        let expected = DofActMat::from_row_slice(&[
            0.5, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0, //
            0.0, 0.5, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 0.0, 0.25, 0.25, 0.25, 0.25, //
            0.0, 0.0, 0.0, 0.0, -cv, -cv, cv, cv, //
            0.0, 0.0, 0.0, 0.0, -cv, cv, cv, -cv, //
            -ch, ch, -ch, ch, 0.0, 0.0, 0.0, 0.0,
        ]);
        assert_relative_eq!(m.h_h, expected, epsilon = 1e-12);
    }

    #[test]
    fn inner_force_projector_is_symmetric_idempotent_rank_two() {
        let m = paper();
        let p = m.h_if;
        assert_relative_eq!(p, p.transpose(), epsilon = 1e-12);
        assert_relative_eq!(p * p, p, epsilon = 1e-12);
        let sv = p.singular_values();
        let rank = sv.iter().filter(|s| **s > 1e-9).count();
        assert_eq!(rank, 2);
        assert_relative_eq!(p.trace(), 2.0, epsilon = 1e-12);
    }

    #[test]
    fn inner_force_modes_are_horizontal_push_and_vertical_twist() {
        let m = paper();
        let horizontal = ActVec::from_row_slice(&[0.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0]);
        let twist = ActVec::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 0.5, -0.5, 0.5, -0.5]);
        // Both modes are fixed points of the projector and produce no DOF motion.
        for mode in [horizontal, twist] {
            assert_relative_eq!(m.inner(&mode), mode, epsilon = 1e-12);
            assert_relative_eq!(m.to_dof(&mode), DofVec::zeros(), epsilon = 1e-12);
        }
        // H_if = h hᵀ + t tᵀ for the two orthonormal modes.
        let expected = horizontal * horizontal.transpose() + twist * twist.transpose();
        assert_relative_eq!(m.h_if, expected, epsilon = 1e-12);
    }

    #[test]
    fn exact_leg_extensions_agree_with_jacobian_for_small_poses() {
        let g = TableGeometry::default();
        let j = g.jacobian();
        let q = DofVec::from_row_slice(&[1e-5, -2e-5, 3e-5, 1e-5, -1e-5, 2e-5]);
        let exact = g.leg_extensions(&q);
        let linear = j * q;
        // Second-order terms are O(|q|^2 * L) ~ 1e-9 m here.
        assert_relative_eq!(exact, linear, epsilon = 1e-8);
    }

    #[test]
    fn a_pure_translation_extends_the_legs_along_their_lines() {
        let g = TableGeometry::default();
        let q = DofVec::from_row_slice(&[0.0, 0.0, 0.01, 0.0, 0.0, 0.0]);
        let ext = g.leg_extensions(&q);
        for i in 4..8 {
            assert_relative_eq!(ext[i], 0.01, epsilon = 1e-12);
        }
        // Horizontal legs of length D3 see a second-order shortening-free stretch sqrt(L^2+dz^2)-L.
        let expected = (2.7f64.powi(2) + 0.01f64.powi(2)).sqrt() - 2.7;
        assert_relative_eq!(ext[0], expected, epsilon = 1e-12);
    }
}
