//! Base-loop gains designed from a plain physical description of a table
//! ([`TableDescription`]: what a lab knows or measures of its rig), [`BaseLoopParams::designed`].
//!
//! The TVC gains of [`TvcParams::paper_defaults`] assume the valves deliver their rated flow
//! (`Kq = Q_r / A`) and an oil column at 30 Hz. On a real (or simulated) table both depend on the
//! plant: the valve's flow gain at null is set by the supply pressure, and the oil-column
//! frequency by the cylinders, the oil and the mass each table carries (table + its share of
//! the specimen). This module derives them from a [`TableDescription`] (the simulated plant describes itself with
//! `MultiTablePlant::describe_table`; a real rig's comes from a plant file) and places the
//! closed-loop poles of every DOF.
//!
//! ## Plant model per DOF
//! ```text
//!   Kq,i   = (Q_r / A_a) sqrt(Δp_land / (Δp_r / 2))        flow gain at null, m/s per command
//!   k_i    = β (A_a²/V_a + A_b²/V_b)                        oil-column stiffness at mid stroke
//!   K      = Jᵀ diag(k) J,   M = M_table + M_share           6x6, about the DOF origin
//!   w_h,j  = sqrt(K_jj / M_jj),   Kq,j = (H_h diag(Kq) H_f)_jj
//! ```
//! `Δp_land` is the drop across the metering land at the null pressures of
//! `ActuatorParams::null_pressures` (extending and retracting averaged: the horizontal
//! cylinders are asymmetric); for the 25 MPa supply the vertical valves pass 1.88 x rated flow
//! (12.4 MPa per land against the rated 3.5 MPa), which is why the rated-flow defaults cross
//! over near twice their design frequency on the plant. `J` is the geometric Jacobian
//! ([`TableGeometry::jacobian`], `= H_f`). The specimen share is the static vertical load the
//! plant computes for the table (lever rule, `MultiTablePlant::static_vertical_load`) minus
//! the table's own weight, taken as a point mass at the specimen's mid-height above the table
//! top (it adds `m_s` to every translation and `m_s h²` to rx and ry; our approximation: the
//! stiff links make the specimen move with the tables in translation).
//!
//! ## Pole placement (three-variable control)
//! With the valve an integrator `Kq` and the oil column `w_h` (damping neglected), the DOF with
//! `u = Kp (r - x) + Kv_ff v_r - Kv v - Ka a` closes as
//! ```text
//!   x/r = Kq (Kp + Kv_ff s) / (s³/w_h² + Kq Ka s² + (1 + Kq Kv) s + Kq Kp)
//! ```
//! We ask for a complex pair `(w_n, ζ)` and a real pole `p`, with `Kv = 0` (the valve's own
//! integrator is the velocity term): matching coefficients of `(s + p)(s² + 2ζ w_n s + w_n²)/w_h²`
//! gives
//! ```text
//!   p     = (w_h² - w_n²) / (2 ζ w_n)
//!   Ka    = (p + 2 ζ w_n) / (w_h² Kq)
//!   Kp    = p w_n² / (w_h² Kq)
//!   Kv_ff = Kp / p            (the feed-forward zero cancels the real pole)
//! ```
//! so the reference sees the pair alone: `x/r = w_n²/(s² + 2ζ w_n s + w_n²)`, which with the
//! valve, the sample-and-hold and the estimator lags gives the shape of the paper's G_d (eq 43):
//! unity at low frequency, -3 dB near 20 Hz, about -120 deg at 20 Hz. `w_n < w_h` is required
//! (p > 0). Defaults: [`DEFAULT_PAIR_HZ`], [`DEFAULT_PAIR_DAMPING`] for every DOF (the
//! measurements behind them are in `docs/base-results.md`). The placed Ka is then scaled by
//! [`DEFAULT_ACCELERATION_SCALE`] and capped so that the acceleration loop's crossover
//! `Kq Ka w_h²` stays below [`DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ`] (only the stiff yaw column
//! needs it: placed at 88 Hz it limit-cycled at 104 Hz through the loop delay).
//!
//! ## Other parts
//! IFS: the blocked-actuator force rate `G = k_i Kq,i` sets `K_if = 2π f_if / G` (f_if =
//! [`DEFAULT_IFS_HZ`]) and the PI corner at 1 Hz. GBC: the target per chamber is the plant's
//! static vertical load of the table over the four chambers, on the plant's chamber area.
//!
//! [`TvcParams::paper_defaults`]: crate::control::tvc::TvcParams::paper_defaults
//! `ActuatorParams::null_pressures`: crate::hydraulics::ActuatorParams::null_pressures
//! [`TableGeometry::jacobian`]: crate::kinematics::TableGeometry::jacobian

use crate::control::actuator_force::CylinderAreas;
use crate::control::base::BaseLoopParams;
use crate::control::gbc::{DEFAULT_BALANCE_GAIN, GbcParams};
use crate::control::param_error::ControlParamError;
pub use crate::io::TableDescription;
use crate::kinematics::{DofMatrices, TableGeometry};
use crate::types::{ActActMat, ActVec, BalanceVec, DofVec, N_ACT, N_BALANCE, N_DOF};
use crate::validate::param::ParamError;

/// Default closed-loop pair frequency of every DOF, Hz.
pub const DEFAULT_PAIR_HZ: f64 = 16.0;
/// Default closed-loop pair damping of the translations x, y, z.
pub const DEFAULT_PAIR_DAMPING: f64 = 0.7;
/// Default closed-loop pair damping of the rotations rx, ry, rz (their oil columns sit higher
/// and the specimen loads them: 0.7 left 12-20 % overshoot on rx and rz, docs/base-results.md).
pub const DEFAULT_ROTATION_PAIR_DAMPING: f64 = 1.0;
/// Default scale on the placed acceleration gain.
pub const DEFAULT_ACCELERATION_SCALE: f64 = 0.5;
/// Default ceiling on the acceleration loop's crossover `Kq Ka w_h²`, Hz. Above the oil column
/// the acceleration loop alone is `Kq Ka w_h² / s`; with the ~3 ms of loop delay (hold, valve
/// spool, estimator) its phase margin at 40 Hz is ~45°, and gone near 100 Hz. The placement of
/// the stiff yaw column (rz, w_h ≈ 70 Hz) asks for 88 Hz even with Ka halved, and table 2 (whose
/// valves are slower by the spreads) limit-cycled at 104 Hz with the four horizontal cylinders
/// at ±33 kN (docs/base-results.md). The cap only touches rz (x, y, z, rx, ry cross at 27-40 Hz).
pub const DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ: f64 = 40.0;
/// Default fraction of the pole-cancelling velocity feed-forward.
pub const DEFAULT_FEEDFORWARD_FRACTION: f64 = 0.0;
/// Default proportional bandwidth of the inner-force loop, Hz.
pub const DEFAULT_IFS_HZ: f64 = 5.0;
/// PI corner of the inner-force loop, Hz.
pub const DEFAULT_IFS_PI_CORNER_HZ: f64 = 1.0;

/// Errors designing the base loop for a table.
#[derive(Debug, thiserror::Error)]
pub enum BaseDesignError {
    #[error("design field `{field}` = {value}: {reason}")]
    Design {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("{0}")]
    Param(#[from] ControlParamError),
    /// The table's description has a field that is not finite or not physical.
    #[error("{0}")]
    Description(#[from] ParamError),
}

/// Closed-loop targets of the pole placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseDesign {
    /// Complex-pair frequency per DOF, Hz (must stay below the DOF's oil-column frequency).
    pub pair_hz: DofVec,
    /// Complex-pair damping per DOF.
    pub pair_damping: DofVec,
    /// Scale on the placed acceleration gain Ka (1 = as placed). The loop delays (sample and
    /// hold, valve, about 3 ms) and the rocking coupling of the translations make the full gain
    /// ring at rest with the cylinders fighting (docs/base-results.md); default
    /// [`DEFAULT_ACCELERATION_SCALE`].
    pub acceleration_scale: f64,
    /// Ceiling on the acceleration loop's crossover `Kq Ka w_h²` per DOF, Hz (applied after
    /// `acceleration_scale`); default [`DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ`].
    pub acceleration_crossover_max_hz: f64,
    /// Fraction of the pole-cancelling velocity feed-forward `Kp / p` applied (0..1).
    pub feedforward_fraction: f64,
    /// Delta-P gain per actuator, command per Pa (0 by default: the acceleration term damps).
    pub delta_p_gain: f64,
    /// Proportional IFS bandwidth, Hz.
    pub ifs_hz: f64,
    /// Corner of the TVC's integral action on the displacement error, Hz (all DOFs; 0: the
    /// paper's proportional TVC). [`DEFAULT_INTEGRAL_CORNER_HZ`].
    pub integral_corner_hz: f64,
}

/// Default [`BaseDesign::integral_corner_hz`]: 0.1 Hz, 160x below the 16 Hz position pair, so the
/// loop's FRF and step barely change (the z step's overshoot grows by 1 %; a 0.5 Hz integral adds
/// 16 %) while a valve null bias leaves no static error (docs/base-results.md).
pub const DEFAULT_INTEGRAL_CORNER_HZ: f64 = 0.1;

impl Default for BaseDesign {
    fn default() -> Self {
        Self {
            pair_hz: DofVec::repeat(DEFAULT_PAIR_HZ),
            pair_damping: DofVec::from_row_slice(&[
                DEFAULT_PAIR_DAMPING,
                DEFAULT_PAIR_DAMPING,
                DEFAULT_PAIR_DAMPING,
                DEFAULT_ROTATION_PAIR_DAMPING,
                DEFAULT_ROTATION_PAIR_DAMPING,
                DEFAULT_ROTATION_PAIR_DAMPING,
            ]),
            acceleration_scale: DEFAULT_ACCELERATION_SCALE,
            acceleration_crossover_max_hz: DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ,
            feedforward_fraction: DEFAULT_FEEDFORWARD_FRACTION,
            delta_p_gain: 0.0,
            ifs_hz: DEFAULT_IFS_HZ,
            integral_corner_hz: DEFAULT_INTEGRAL_CORNER_HZ,
        }
    }
}

/// What the design saw of one table (all SI, per DOF / per actuator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TablePhysics {
    /// Flow gain at null per actuator, m/s per unit command.
    pub actuator_velocity_gain: ActVec,
    /// Oil-column stiffness per actuator at mid stroke, N/m.
    pub actuator_stiffness: ActVec,
    /// Flow gain per DOF, m/s (rad/s) per unit DOF command.
    pub dof_velocity_gain: DofVec,
    /// Oil-column frequency per DOF, rad/s.
    pub oil_column_rad_s: DofVec,
    /// Mass (inertia) per DOF used for it, kg (kg m²).
    pub dof_mass: DofVec,
    /// Static vertical load of the table (table + specimen share), N.
    pub static_load_n: f64,
}

impl TablePhysics {
    /// Physics of a described table: per-DOF flow gain `(H_h diag(Kq) H_f)_jj` and oil-column
    /// frequency `sqrt(K_jj / M_jj)` with `K = Jᵀ diag(k) J` (module doc).
    pub fn of(table: &TableDescription) -> Result<Self, BaseDesignError> {
        table.validate()?;
        let kq = ActVec::from_row_slice(&table.velocity_gain_at_null);
        let stiffness = ActVec::from_row_slice(&table.oil_column_stiffness);
        let geometry = TableGeometry::from_layout(&table.layout);
        let matrices = DofMatrices::from_geometry(&geometry);
        let j = geometry.jacobian();
        let k = j.transpose() * ActActMat::from_diagonal(&stiffness) * j;
        let kq_mat = matrices.h_h * ActActMat::from_diagonal(&kq) * matrices.h_f;
        let mut dof_velocity_gain = DofVec::zeros();
        let mut w_h = DofVec::zeros();
        let mut dof_mass = DofVec::zeros();
        for d in 0..N_DOF {
            dof_velocity_gain[d] = kq_mat[(d, d)];
            dof_mass[d] = table.dof_mass[d];
            w_h[d] = (k[(d, d)] / table.dof_mass[d]).sqrt();
        }
        Ok(Self {
            actuator_velocity_gain: kq,
            actuator_stiffness: stiffness,
            dof_velocity_gain,
            oil_column_rad_s: w_h,
            dof_mass,
            static_load_n: table.static_vertical_load_n,
        })
    }
}

/// TVC gains of one DOF from the pole placement of the module doc: `(Kp, Kv_ff, Ka)`.
pub fn place_poles(
    kq: f64,
    w_h: f64,
    pair_rad_s: f64,
    damping: f64,
) -> Result<(f64, f64, f64), BaseDesignError> {
    let bad = |field, value, reason| BaseDesignError::Design { field, value, reason };
    if !(kq.is_finite() && kq > 0.0) {
        return Err(bad("velocity_gain", kq, "must be finite and > 0"));
    }
    if !(damping.is_finite() && damping > 0.0) {
        return Err(bad("pair_damping", damping, "must be finite and > 0"));
    }
    if !(pair_rad_s.is_finite() && pair_rad_s > 0.0 && pair_rad_s < w_h) {
        return Err(bad(
            "pair_hz",
            pair_rad_s / std::f64::consts::TAU,
            "must be positive and below the oil-column frequency",
        ));
    }
    let (wn, wh2) = (pair_rad_s, w_h * w_h);
    let p = (wh2 - wn * wn) / (2.0 * damping * wn);
    let ka = (p + 2.0 * damping * wn) / (wh2 * kq);
    let kp = p * wn * wn / (wh2 * kq);
    Ok((kp, kp / p, ka))
}

/// `ka` limited so that the acceleration loop's crossover `Kq Ka w_h²` stays at or below
/// `max_hz` (module doc of [`DEFAULT_ACCELERATION_CROSSOVER_MAX_HZ`]).
pub fn capped_acceleration_gain(ka: f64, kq: f64, w_h: f64, max_hz: f64) -> f64 {
    ka.min(std::f64::consts::TAU * max_hz / (kq * w_h * w_h))
}

impl BaseLoopParams {
    /// Base-loop parameters for a described table with the design targets `design` (module
    /// doc): TVC gains by pole placement, IFS gains from the blocked-actuator force rate, GBC
    /// target from the static load.
    pub fn designed(table: &TableDescription, design: &BaseDesign) -> Result<Self, BaseDesignError> {
        let physics = TablePhysics::of(table)?;
        let max_hz = design.acceleration_crossover_max_hz;
        if !(max_hz.is_finite() && max_hz > 0.0) {
            return Err(BaseDesignError::Design {
                field: "acceleration_crossover_max_hz",
                value: max_hz,
                reason: "must be finite and > 0",
            });
        }
        let mut out = BaseLoopParams::paper_defaults(table.period_s);
        out.matrices = DofMatrices::from_geometry(&TableGeometry::from_layout(&table.layout));
        out.feedback_zero_samples = crate::control::base::DEFAULT_FEEDBACK_ZERO_SAMPLES;
        out.tvc.integral_corner_hz = DofVec::repeat(design.integral_corner_hz);
        let mut kp = DofVec::zeros();
        let mut kv_ff = DofVec::zeros();
        let mut ka = DofVec::zeros();
        for d in 0..N_DOF {
            let (p, v, a) = place_poles(
                physics.dof_velocity_gain[d],
                physics.oil_column_rad_s[d],
                std::f64::consts::TAU * design.pair_hz[d],
                design.pair_damping[d],
            )?;
            kp[d] = p;
            kv_ff[d] = v * design.feedforward_fraction;
            ka[d] = capped_acceleration_gain(
                a * design.acceleration_scale,
                physics.dof_velocity_gain[d],
                physics.oil_column_rad_s[d],
                design.acceleration_crossover_max_hz,
            );
        }
        out.tvc.kp = kp;
        out.tvc.kv_ff = kv_ff;
        out.tvc.kv = DofVec::zeros();
        out.tvc.ka_ff = DofVec::zeros();
        out.tvc.ka = ka;
        out.tvc.delta_p_gain = ActVec::repeat(design.delta_p_gain);
        let mut areas = CylinderAreas::default();
        for i in 0..N_ACT {
            areas.a[i] = table.area_a[i];
            areas.b[i] = table.area_b[i];
        }
        out.ifs.areas = areas;
        let force_rate = physics
            .actuator_stiffness
            .component_mul(&physics.actuator_velocity_gain);
        out.ifs.proportional_gain = force_rate.map(|g| std::f64::consts::TAU * design.ifs_hz / g);
        out.ifs.integral_gain =
            out.ifs.proportional_gain * (std::f64::consts::TAU * DEFAULT_IFS_PI_CORNER_HZ);
        out.gbc = GbcParams {
            gain: DEFAULT_BALANCE_GAIN,
            chamber_area: table.balance_chamber_area,
            target_force: BalanceVec::repeat(physics.static_load_n / N_BALANCE as f64),
        };
        out.validate()?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capped_acceleration_gain_limits_the_crossover() {
        // Hand computation: Kq = 1 m/s, w_h = 2π·50 rad/s, cap 40 Hz:
        // Ka_max = 2π·40 / (2π·50)² = 40 / (2π·2500) = 2.546e-3 s².
        let w_h = std::f64::consts::TAU * 50.0;
        let ka_max = 40.0 / (std::f64::consts::TAU * 2500.0);
        assert!((capped_acceleration_gain(1.0, 1.0, w_h, 40.0) - ka_max).abs() < 1e-12);
        // Below the cap the gain is kept.
        assert_eq!(capped_acceleration_gain(1e-3, 1.0, w_h, 40.0), 1e-3);
    }
}
