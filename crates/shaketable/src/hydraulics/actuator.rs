//! One valve-controlled cylinder: [`ValveParams`] + [`CylinderParams`], state
//! `[x_p, x_m, c_f, p_a, p_b]`.
//!
//! Valve flows (critically lapped metering lands plus laminar null leakage per land, opening
//! `x_v ∈ [-1, 1]`, A-port land gain `K_a`, B-port `K_b`, see [`super::regularised_sqrt`]):
//!
//! `Q_a = K_a (x_v⁺ √(p_s - p_a) - x_v⁻ √(p_a - p_r)) + C_n (p_s - p_a) - C_n (p_a - p_r)`
//! `Q_b = K_b (x_v⁻ √(p_s - p_b) - x_v⁺ √(p_b - p_r)) + C_n k (p_s - p_b) - C_n k (p_b - p_r)`
//!
//! For the asymmetric horizontal valve the B-port null leakage is split `k/(1+k)`-style so the
//! null pressures balance the piston (`p_a A_a = p_b A_b`, the point of "asymmetric to match the
//! asymmetric cylinder"): the A port leaks `C_n r_a` from supply and `C_n` to return with
//! `r_a = A_b/A_a`, the B port `C_n` from supply and `C_n r_a` to return. For the symmetric valve
//! `r_a = 1` and both null pressures are `(p_s + p_r)/2`.

use super::cylinder::CylinderParams;
use super::oil::SupplyParams;
use super::orifice::regularised_sqrt;
use super::valve::{VALVE_STATES, ValveKernel, ValveParams};
use crate::validate::param::ParamError;

/// Number of continuous states of one actuator.
pub const ACTUATOR_STATES: usize = VALVE_STATES + 2;

/// Valve + cylinder of one actuator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorParams {
    /// The servo valve.
    pub valve: ValveParams,
    /// The cylinder.
    pub cylinder: CylinderParams,
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Self::horizontal()
    }
}

impl ActuatorParams {
    /// Horizontal actuator (400 L/min asymmetric valve, 140/100 mm single-rod cylinder).
    pub fn horizontal() -> Self {
        Self {
            valve: ValveParams::horizontal(),
            cylinder: CylinderParams::horizontal(),
        }
    }

    /// Vertical actuator (250 L/min symmetric valve, 140/100 mm double-rod cylinder).
    pub fn vertical() -> Self {
        Self {
            valve: ValveParams::vertical(),
            cylinder: CylinderParams::vertical(),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.valve.validate().map_err(|e| e.within("valve"))?;
        self.cylinder.validate().map_err(|e| e.within("cylinder"))
    }

    /// Null-leakage ratio `r_a = A_b/A_a` (1 for a symmetric cylinder), module documentation.
    #[inline]
    pub fn null_ratio(&self) -> f64 {
        self.cylinder.area_b / self.cylinder.area_a
    }

    /// Chamber pressures at valve null, at rest, without cylinder leakage:
    /// `p_a = p_r + (p_s - p_r) r_a/(1 + r_a)`, `p_b = p_r + (p_s - p_r)/(1 + r_a)`.
    pub fn null_pressures(&self, supply: &SupplyParams) -> (f64, f64) {
        let r = self.null_ratio();
        let span = supply.supply_pressure - supply.return_pressure;
        (
            supply.return_pressure + span * r / (1.0 + r),
            supply.return_pressure + span / (1.0 + r),
        )
    }

    /// Valve flows `(Q_a, Q_b)` into the chambers at opening `xv` (m^3/s); see
    /// [`ActuatorKernel::valve_flows`].
    pub fn valve_flows(&self, xv: f64, pa: f64, pb: f64, ps: f64, pr: f64) -> (f64, f64) {
        ActuatorKernel::new(self).valve_flows(xv, pa, pb, ps, pr)
    }
}

/// Derivatives of one actuator and the forces it produces.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorRates {
    /// d/dt of `[x_p, x_m, c_f, p_a, p_b]`.
    pub d_state: [f64; ACTUATOR_STATES],
    /// Pressure force `p_a A_a - p_b A_b`, N.
    pub pressure_force: f64,
    /// Force delivered along the actuator line: pressure force - friction + end stop, N.
    pub output_force: f64,
    /// Valve flow into chamber A, m^3/s.
    pub flow_a: f64,
    /// Valve flow into chamber B, m^3/s.
    pub flow_b: f64,
}

impl ActuatorParams {
    /// Right-hand side at piston `motion = [x, v]` (position from mid stroke, velocity; m, m/s)
    /// and valve command `command`; see [`ActuatorKernel::rates`] (built on every call here:
    /// loops keep an [`ActuatorKernel`]).
    pub fn rates(
        &self,
        state: &[f64; ACTUATOR_STATES],
        command: f64,
        motion: [f64; 2],
        supply: &SupplyParams,
        bulk_modulus: f64,
        stuck_opening: Option<f64>,
    ) -> ActuatorRates {
        ActuatorKernel::new(self).rates(state, command, motion, supply, bulk_modulus, stuck_opening)
    }

    /// Clamp the states to their physical ranges after an integration step.
    #[inline]
    pub fn clamp_state(&self, state: &mut [f64], supply: &SupplyParams) {
        state[1] = state[1].clamp(-1.0, 1.0);
        state[3] = state[3].clamp(supply.cavitation_pressure, supply.relief_pressure);
        state[4] = state[4].clamp(supply.cavitation_pressure, supply.relief_pressure);
    }

    /// Rest state: spool centred, chambers at the null pressures.
    pub fn rest_state(&self, supply: &SupplyParams) -> [f64; ACTUATOR_STATES] {
        let (pa, pb) = self.null_pressures(supply);
        [0.0, 0.0, 0.0, pa, pb]
    }
}

/// The actuator right-hand side with its constants precomputed from [`ActuatorParams`]
/// (land gains `K_a`, `K_b`, null ratio, the valve's [`ValveKernel`]): no square root or division
/// that does not depend on the state is left in [`Self::rates`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorKernel {
    valve: ValveKernel,
    gain_a: f64,
    gain_b: f64,
    null_ratio: f64,
    null_leakage: f64,
    laminar_transition: f64,
    /// `max(K_a, K_b)/sqrt(p_t)`, for [`Self::chamber_pole_within`].
    peak_land_slope_gain: f64,
    /// `C_n (1 + r_a) + C_i + C_e`, the chamber's linear leakage coefficient.
    linear_leakage: f64,
    cylinder: CylinderParams,
}

impl ActuatorKernel {
    /// Precompute from (validated) parameters.
    pub fn new(p: &ActuatorParams) -> Self {
        Self {
            valve: ValveKernel::new(&p.valve),
            gain_a: p.valve.gain_a(),
            gain_b: p.valve.gain_b(),
            null_ratio: p.null_ratio(),
            null_leakage: p.valve.null_leakage,
            laminar_transition: p.valve.laminar_transition,
            peak_land_slope_gain: p.valve.gain_a().max(p.valve.gain_b()) / p.valve.laminar_transition.sqrt(),
            linear_leakage: p.valve.null_leakage * (1.0 + p.null_ratio())
                + p.cylinder.internal_leakage
                + p.cylinder.external_leakage,
            cylinder: p.cylinder,
        }
    }

    /// Number of `f64` constants of the kernel ([`Self::fields`], [`Self::from_fields`]).
    pub const FIELDS: usize = ValveKernel::FIELDS + 7 + CylinderParams::FIELDS;

    /// The constants as a flat array (for a structure-of-arrays [`super::ActuatorBank`]).
    pub fn fields(&self) -> [f64; Self::FIELDS] {
        let mut f = [0.0; Self::FIELDS];
        let v = ValveKernel::FIELDS;
        f[..v].copy_from_slice(&self.valve.fields());
        f[v..v + 7].copy_from_slice(&[
            self.gain_a,
            self.gain_b,
            self.null_ratio,
            self.null_leakage,
            self.laminar_transition,
            self.peak_land_slope_gain,
            self.linear_leakage,
        ]);
        f[v + 7..].copy_from_slice(&self.cylinder.fields());
        f
    }

    /// Inverse of [`Self::fields`]: field `f` is `get(f)`.
    #[inline(always)]
    pub fn from_fields(get: impl Fn(usize) -> f64) -> Self {
        let v = ValveKernel::FIELDS;
        Self {
            valve: ValveKernel::from_fields(&get),
            gain_a: get(v),
            gain_b: get(v + 1),
            null_ratio: get(v + 2),
            null_leakage: get(v + 3),
            laminar_transition: get(v + 4),
            peak_land_slope_gain: get(v + 5),
            linear_leakage: get(v + 6),
            cylinder: CylinderParams::from_fields(|f| get(v + 7 + f)),
        }
    }

    /// Valve flows `(Q_a, Q_b)` into the chambers at opening `xv` (m^3/s), module documentation.
    #[inline(always)]
    pub fn valve_flows(&self, xv: f64, pa: f64, pb: f64, ps: f64, pr: f64) -> (f64, f64) {
        let pt = self.laminar_transition;
        let (ka, kb) = (self.gain_a, self.gain_b);
        let r = self.null_ratio;
        let cn = self.null_leakage;
        let leak_a = cn * (r * (ps - pa) - (pa - pr));
        let leak_b = cn * ((ps - pb) - r * (pb - pr));
        // Only the lands that are open carry orifice flow (critically lapped spool): x_v > 0
        // meters supply -> A and B -> return, x_v < 0 A -> return and supply -> B. Both chosen by
        // selects, not branches (the plant evaluates its actuators in SIMD lanes).
        let extending = xv > 0.0;
        let land_a = if extending { ps - pa } else { pa - pr };
        let land_b = if extending { pb - pr } else { ps - pb };
        let qa = ka * xv * regularised_sqrt(land_a, pt);
        let qb = -kb * xv * regularised_sqrt(land_b, pt);
        let (qa, qb) = if xv != 0.0 { (qa, qb) } else { (0.0, 0.0) };
        (qa + leak_a, qb + leak_b)
    }

    /// The larger of the two chamber-pressure poles `λ = β/V (∂Q/∂p)` at piston position `x`
    /// (1/s, positive): `∂Q/∂p` is the open land's `K |x_v| d/dΔp[Δp/sqrt(|Δp| + p_t)]
    /// = K |x_v| (|Δp|/2 + p_t)/(|Δp| + p_t)^{3/2}` plus the null, internal and external
    /// leakage coefficients. It is largest (`β K/(sqrt(p_t) V)`, ≈ 9e3 1/s for the horizontal
    /// actuator at the end of stroke) when an open land's drop vanishes, e.g. a chamber driven
    /// to supply against a stop; the integrator refines its step from it (docs/plant.md).
    #[inline]
    pub fn chamber_pole(
        &self,
        state: &[f64; ACTUATOR_STATES],
        x: f64,
        supply: &SupplyParams,
        bulk_modulus: f64,
        stuck_opening: Option<f64>,
    ) -> f64 {
        let xv = match stuck_opening {
            Some(o) => o.clamp(-1.0, 1.0),
            None => self.valve.opening(&[state[0], state[1], state[2]]),
        };
        let (pa, pb) = (state[3], state[4]);
        let (ps, pr) = (supply.supply_pressure, supply.return_pressure);
        let c = &self.cylinder;
        let linear = self.linear_leakage;
        let (land_a, land_b) = if xv >= 0.0 {
            (ps - pa, pb - pr)
        } else {
            (pa - pr, ps - pb)
        };
        let pt = self.laminar_transition;
        let slope = |dp: f64| {
            let d = dp.abs() + pt;
            (0.5 * dp.abs() + pt) / (d * d.sqrt())
        };
        let (va, vb) = c.volumes(x);
        let open = xv.abs();
        let qa = self.gain_a * open * slope(land_a) + linear;
        let qb = self.gain_b * open * slope(land_b) + linear;
        bulk_modulus * (qa / va).max(qb / vb)
    }

    /// The valve part of [`Self::rates`] alone: d/dt of `[x_p, x_m, c_f]`
    /// ([`ValveKernel::derivatives`], the same operations, so bitwise the same values). Only
    /// `ẋ_p` and `ċ_f` depend on the command.
    #[inline(always)]
    pub fn valve_derivatives(&self, valve_state: &[f64; VALVE_STATES], command: f64) -> [f64; VALVE_STATES] {
        self.valve.derivatives(valve_state, command)
    }

    /// Cheap test that [`Self::chamber_pole`] is at most `limit` (1/s), with no square root or
    /// division: the land slope `(|Δp|/2 + p_t)/(|Δp| + p_t)^{3/2}` is largest, `1/sqrt(p_t)`, at
    /// `Δp = 0`, so `λ <= β (max(K_a, K_b) |x_v|/sqrt(p_t) + C) / min(V_a, V_b)` (C the linear
    /// leakage coefficient). `true` guarantees the bound (with a 1e-9 relative margin for
    /// rounding); `false` only means the exact pole must be computed.
    #[inline]
    pub fn chamber_pole_within(
        &self,
        state: &[f64; ACTUATOR_STATES],
        x: f64,
        bulk_modulus: f64,
        stuck_opening: Option<f64>,
        limit: f64,
    ) -> bool {
        let xv = match stuck_opening {
            Some(o) => o.clamp(-1.0, 1.0),
            None => self.valve.opening(&[state[0], state[1], state[2]]),
        };
        let (va, vb) = self.cylinder.volumes(x);
        let bound_times_volume = bulk_modulus * (self.peak_land_slope_gain * xv.abs() + self.linear_leakage);
        bound_times_volume * (1.0 + 1e-9) <= limit * va.min(vb)
    }

    /// Right-hand side at piston `motion = [x, v]` (position from mid stroke, velocity; m, m/s)
    /// and valve command `command`: valve states ([`ValveKernel::derivatives`]), chamber
    /// continuity ([`CylinderParams`], Merritt eq. 6-4), pressure force, friction, end stop.
    /// `stuck_opening`: when `Some`, the valve is stuck at that opening (fault injection).
    /// Always inlined: called out of line, the freshly stored `state`/`motion` arguments are
    /// reloaded as 16-byte pairs that miss store-to-load forwarding (measured with `perf`).
    #[inline(always)]
    pub fn rates(
        &self,
        state: &[f64; ACTUATOR_STATES],
        command: f64,
        motion: [f64; 2],
        supply: &SupplyParams,
        bulk_modulus: f64,
        stuck_opening: Option<f64>,
    ) -> ActuatorRates {
        let [x, v] = motion;
        let valve_state = [state[0], state[1], state[2]];
        let dv = self.valve.derivatives(&valve_state, command);
        let xv = match stuck_opening {
            Some(o) => o.clamp(-1.0, 1.0),
            None => self.valve.opening(&valve_state),
        };
        let (pa, pb) = (state[3], state[4]);
        let ps = supply.supply_pressure;
        let pr = supply.return_pressure;
        let (qa, qb) = self.valve_flows(xv, pa, pb, ps, pr);
        let c = &self.cylinder;
        let (va, vb) = c.volumes(x);
        // β/V_a = β V_b/(V_a V_b): one division for both chambers.
        let beta_over_vavb = bulk_modulus / (va * vb);
        let leak_i = c.internal_leakage * (pa - pb);
        let mut dpa = beta_over_vavb * vb * (qa - c.area_a * v - leak_i - c.external_leakage * pa);
        let mut dpb = beta_over_vavb * va * (qb + c.area_b * v + leak_i - c.external_leakage * pb);
        // Pressures live between cavitation and relief: at a bound, only inward rates survive.
        // (`&`/`|` on the comparisons: selects, not branches.)
        let (cav, relief) = (supply.cavitation_pressure, supply.relief_pressure);
        if ((pa <= cav) & (dpa < 0.0)) | ((pa >= relief) & (dpa > 0.0)) {
            dpa = 0.0;
        }
        if ((pb <= cav) & (dpb < 0.0)) | ((pb >= relief) & (dpb > 0.0)) {
            dpb = 0.0;
        }
        let pressure_force = c.pressure_force(pa, pb);
        ActuatorRates {
            d_state: [dv[0], dv[1], dv[2], dpa, dpb],
            pressure_force,
            output_force: pressure_force - c.friction(v) + c.end_stop(x, v),
            flow_a: qa,
            flow_b: qb,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_pressures_balance_the_asymmetric_piston() {
        // Module doc: with r_a = A_b/A_a the null pressures give p_a A_a = p_b A_b.
        let a = ActuatorParams::horizontal();
        let s = SupplyParams::default();
        let (pa, pb) = a.null_pressures(&s);
        // the flows at null vanish exactly at these pressures
        let (qa, qb) = a.valve_flows(0.0, pa, pb, s.supply_pressure, s.return_pressure);
        assert!(qa.abs() < 1e-15 && qb.abs() < 1e-15);
        let f = a.cylinder.pressure_force(pa, pb);
        // F = p_r (A_a - A_b) + span (r A_a - A_b)/(1+r) = p_r (A_a - A_b): only the return
        // pressure acting on the rod area remains.
        let expected = s.return_pressure * (a.cylinder.area_a - a.cylinder.area_b);
        assert!((f - expected).abs() < 1e-6 * pa * a.cylinder.area_a);
    }

    #[test]
    fn rated_opening_passes_rated_flow_at_rated_drop() {
        // Paper section 2.3: 400 L/min at the rated 7 MPa (3.5 MPa per land).
        let a = ActuatorParams::horizontal();
        let (qa, _) = a.valve_flows(1.0, 21.5e6, 3.5e6, 25e6, 0.0);
        let cn = a.valve.null_leakage * (a.null_ratio() * 3.5e6 - 21.5e6);
        let q_orifice = qa - cn;
        // regularisation: sqrt(3.5e6) vs 3.5e6/sqrt(3.8e6)
        let expected = 400e-3 / 60.0 * (3.5e6 / (3.5e6 + 0.3e6)) / (3.5e6f64 / (3.5e6 + 0.3e6)).sqrt() / 1.0;
        assert!((q_orifice - expected).abs() < 1e-9, "{q_orifice} vs {expected}");
    }

    #[test]
    fn division_free_guard_bound_never_understates_the_exact_chamber_pole() {
        // Independent source: the exact pole `chamber_pole` (land-slope formula). Whenever the
        // pole exceeds a limit, `chamber_pole_within` must answer false; with the limit at the
        // bound's closed form `β (max K |x_v|/sqrt(p_t) + C)/min V` (slope at Δp = 0) plus 1 %,
        // it must answer true.
        let supply = SupplyParams::default();
        let beta = 1.4e9;
        for p in [ActuatorParams::horizontal(), ActuatorParams::vertical()] {
            let k = ActuatorKernel::new(&p);
            let (ps, pr) = (supply.supply_pressure, supply.return_pressure);
            for &xm in &[-1.0, -0.5, -0.01, 0.0, 0.02, 0.3, 1.0] {
                for &pa in &[pr, 0.5 * ps, ps] {
                    for &pb in &[pr, 0.3 * ps, ps] {
                        for &x in &[-1.0, -0.05, 0.0, 0.1, 1.0] {
                            let st = [0.0, xm, 0.0, pa, pb];
                            let pole = k.chamber_pole(&st, x, &supply, beta, None);
                            assert!(!k.chamber_pole_within(&st, x, beta, None, pole * (1.0 - 1e-6)));
                            let xv = (xm + p.valve.main_null_bias).clamp(-1.0, 1.0);
                            let (va, vb) = p.cylinder.volumes(x);
                            let slope = 1.0 / p.valve.laminar_transition.sqrt();
                            let linear = p.valve.null_leakage * (1.0 + p.null_ratio())
                                + p.cylinder.internal_leakage
                                + p.cylinder.external_leakage;
                            let bound = beta
                                * (p.valve.gain_a().max(p.valve.gain_b()) * xv.abs() * slope + linear)
                                / va.min(vb);
                            assert!(pole <= bound * (1.0 + 1e-9));
                            assert!(k.chamber_pole_within(&st, x, beta, None, bound * 1.01));
                        }
                    }
                }
            }
        }
    }
}
