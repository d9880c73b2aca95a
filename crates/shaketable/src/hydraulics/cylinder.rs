//! Hydraulic cylinder: compressible chambers with dead volumes, leakage, clearance-seal friction,
//! end stops, and (vertical actuators) the gravity-balance chamber in series.
//!
//! Chamber continuity (Merritt 1967, eq. 6-4, per chamber):
//!
//! `ṗ_a = β / V_a(x) · (Q_a - A_a ẋ - C_i (p_a - p_b) - C_e p_a)`, `V_a = V_a0 + A_a (S + x)`
//! `ṗ_b = β / V_b(x) · (Q_b + A_b ẋ + C_i (p_a - p_b) - C_e p_b)`, `V_b = V_b0 + A_b (S - x)`
//!
//! with x the piston displacement from mid stroke (positive extends), S the half stroke.

use crate::validate::param::{ParamError, non_negative, positive};

/// Parameters of one cylinder.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CylinderParams {
    /// Area of chamber A (the extending side), m^2.
    pub area_a: f64,
    /// Area of chamber B (the retracting side), m^2.
    pub area_b: f64,
    /// Half stroke S (end stops at ±S), m. Table 1: 0.125 m X/Y, 0.1 m Z.
    pub half_stroke: f64,
    /// Dead volume of chamber A (manifold, valve ports, end clearance), m^3.
    pub dead_volume_a: f64,
    /// Dead volume of chamber B, m^3.
    pub dead_volume_b: f64,
    /// Internal (cross-piston) leakage C_i, m^3/(s·Pa). Clearance seals leak: default 5e-12
    /// (6 L/min at 20 MPa across the piston, typical clearance-seal figure).
    pub internal_leakage: f64,
    /// External leakage C_e per chamber, m^3/(s·Pa). Default 2e-13.
    pub external_leakage: f64,
    /// Viscous friction of the clearance seal, N·s/m. Default 2000 (a few hundred N at 0.1 m/s).
    pub viscous_friction: f64,
    /// Coulomb friction (hydrostatic bearing residue), N. Default 200.
    pub coulomb_friction: f64,
    /// Velocity over which the Coulomb term turns on (`F_c v / sqrt(v² + v_c²)`), m/s. Default 0.01.
    pub coulomb_velocity: f64,
    /// Stiffness of the end-stop cushion beyond ±S, N/m. Default 1e9 (steel stop + oil cushion).
    pub end_stop_stiffness: f64,
    /// Damping of the end-stop cushion while penetrated, N·s/m. Default 2e6.
    pub end_stop_damping: f64,
}

impl CylinderParams {
    /// Horizontal (X/Y) asymmetric cylinder: bore 140 mm, rod 100 mm (paper section 2.2):
    /// A = 153.94 cm^2, annulus 75.40 cm^2, stroke ±0.125 m. Dead volumes 1 L each (valve
    /// manifold on the cylinder; our estimate).
    pub fn horizontal() -> Self {
        let bore = std::f64::consts::PI / 4.0 * 0.14f64.powi(2);
        let annulus = bore - std::f64::consts::PI / 4.0 * 0.1f64.powi(2);
        Self {
            area_a: bore,
            area_b: annulus,
            half_stroke: 0.125,
            dead_volume_a: 1.0e-3,
            dead_volume_b: 1.0e-3,
            internal_leakage: 5e-12,
            external_leakage: 2e-13,
            viscous_friction: 2000.0,
            coulomb_friction: 200.0,
            coulomb_velocity: 0.01,
            end_stop_stiffness: 1e9,
            end_stop_damping: 2e6,
        }
    }

    /// Vertical (Z) symmetric double-rod cylinder, 140/100 mm: annulus 75.40 cm^2 both sides,
    /// stroke ±0.1 m (paper sections 2.2-2.3, Table 1). Dead volumes 0.8 L each.
    pub fn vertical() -> Self {
        let h = Self::horizontal();
        Self {
            area_a: h.area_b,
            area_b: h.area_b,
            half_stroke: 0.1,
            dead_volume_a: 0.8e-3,
            dead_volume_b: 0.8e-3,
            ..h
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("area_a", self.area_a)?;
        positive("area_b", self.area_b)?;
        positive("half_stroke", self.half_stroke)?;
        positive("dead_volume_a", self.dead_volume_a)?;
        positive("dead_volume_b", self.dead_volume_b)?;
        non_negative("internal_leakage", self.internal_leakage)?;
        non_negative("external_leakage", self.external_leakage)?;
        non_negative("viscous_friction", self.viscous_friction)?;
        non_negative("coulomb_friction", self.coulomb_friction)?;
        positive("coulomb_velocity", self.coulomb_velocity)?;
        non_negative("end_stop_stiffness", self.end_stop_stiffness)?;
        non_negative("end_stop_damping", self.end_stop_damping)
    }

    /// Chamber volumes `(V_a, V_b)` at piston position `x` (clamped to the stroke).
    #[inline]
    pub fn volumes(&self, x: f64) -> (f64, f64) {
        let s = self.half_stroke;
        let xc = clamp_select(x, -s, s);
        (
            self.dead_volume_a + self.area_a * (s + xc),
            self.dead_volume_b + self.area_b * (s - xc),
        )
    }

    /// Piston force from pressures, `p_a A_a - p_b A_b`, N (positive extends).
    #[inline]
    pub fn pressure_force(&self, pa: f64, pb: f64) -> f64 {
        pa * self.area_a - pb * self.area_b
    }

    /// Seal friction `b v + F_c v / sqrt(v² + v_c²)` opposing motion, N (returned as the force
    /// that resists, i.e. to be subtracted). The smooth sign (slope `F_c / v_c` at rest) costs one
    /// square root instead of a `tanh`.
    #[inline]
    pub fn friction(&self, v: f64) -> f64 {
        let vc = self.coulomb_velocity;
        self.viscous_friction * v + self.coulomb_friction * v / (v * v + vc * vc).sqrt()
    }

    /// End-stop force beyond ±S (spring + damper while penetrated), N, opposing penetration.
    #[inline]
    pub fn end_stop(&self, x: f64, v: f64) -> f64 {
        let s = self.half_stroke;
        // Both sides computed and selected (no branch: the plant evaluates actuators in SIMD lanes).
        let extended = -self.end_stop_stiffness * (x - s) - self.end_stop_damping * v.max(0.0);
        let retracted = self.end_stop_stiffness * (-s - x) - self.end_stop_damping * v.min(0.0);
        if x > s {
            extended
        } else if x < -s {
            retracted
        } else {
            0.0
        }
    }

    /// Number of `f64` fields ([`Self::fields`], [`Self::from_fields`]).
    pub const FIELDS: usize = 12;

    /// The fields as a flat array (for a structure-of-arrays bank of actuators).
    pub fn fields(&self) -> [f64; Self::FIELDS] {
        [
            self.area_a,
            self.area_b,
            self.half_stroke,
            self.dead_volume_a,
            self.dead_volume_b,
            self.internal_leakage,
            self.external_leakage,
            self.viscous_friction,
            self.coulomb_friction,
            self.coulomb_velocity,
            self.end_stop_stiffness,
            self.end_stop_damping,
        ]
    }

    /// Inverse of [`Self::fields`]: field `f` is `get(f)`.
    #[inline(always)]
    pub fn from_fields(get: impl Fn(usize) -> f64) -> Self {
        Self {
            area_a: get(0),
            area_b: get(1),
            half_stroke: get(2),
            dead_volume_a: get(3),
            dead_volume_b: get(4),
            internal_leakage: get(5),
            external_leakage: get(6),
            viscous_friction: get(7),
            coulomb_friction: get(8),
            coulomb_velocity: get(9),
            end_stop_stiffness: get(10),
            end_stop_damping: get(11),
        }
    }

    /// Oil-column stiffness `β (A_a²/V_a + A_b²/V_b)` at position x, N/m (Merritt eq. 6-39).
    pub fn oil_column_stiffness(&self, bulk_modulus: f64, x: f64) -> f64 {
        let (va, vb) = self.volumes(x);
        bulk_modulus * (self.area_a.powi(2) / va + self.area_b.powi(2) / vb)
    }
}

/// `x.clamp(lo, hi)` for `lo <= hi` as selects, without `f64::clamp`'s bounds assertion (which
/// keeps a loop over actuators with per-lane bounds from vectorising). Same result, NaN included.
#[inline(always)]
pub fn clamp_select(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if x < lo { lo } else { x };
    if x > hi { hi } else { x }
}

impl Default for CylinderParams {
    fn default() -> Self {
        Self::horizontal()
    }
}
