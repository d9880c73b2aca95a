//! Servo-valve sizing, eq. (4), and the load-matching check of Fig. 5.
//!
//! Eq. (4): Q = A v_max, the flow at maximum velocity (462 L/min horizontally with the full bore).
//! The rated flow is the Renard R5 value (ISO 3: ..., 160, 250, 400, 630, ... L/min) nearest to
//! Q on a log scale (462 -> 400, 226 -> 250, the paper's choices), stepped up to the next R5
//! value while the load-matching check fails.
//!
//! Load matching: at rated opening the valve passes Q_v(p) = Q_r sqrt((Ps - p) / dp_r) to a load
//! whose driving pressure is p (dp_r: the valve drop at which Q_r is rated). A sine at a corner of
//! the capability curve gives the load locus x = X sin wt: v = V cos wt, F = -m_eff A sin wt with
//! m_eff = F_max / a_max, an ellipse in (p = F / A_side, Q = A_side v). Extending, A_side is the push
//! area and the valve passes Q_r; retracting, the pull area, and the matched asymmetric valve
//! (port gains in the area ratio phi) passes Q_r / phi. The check passes when every point of
//! the locus lies inside the valve curve; the margin is min over the locus of Q_v / |Q_load|.

use std::f64::consts::PI;

use serde::Serialize;

use super::capability::CapabilityCurve;
use super::cylinder::CylinderDesign;
use super::spec::DesignSpec;
use super::standard::{r5_nearest, r5_next};

/// Points on a load locus (one sine period).
pub const LOCUS_POINTS: usize = 720;

/// One turning point's load-matching check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadMatch {
    /// Frequency of the sine [Hz] (a corner of the capability curve).
    pub frequency_hz: f64,
    /// Velocity amplitude [m/s].
    pub velocity_amplitude_m_s: f64,
    /// Acceleration amplitude [m/s^2].
    pub acceleration_amplitude_m_s2: f64,
    /// Force amplitude m_eff a [N].
    pub force_amplitude_n: f64,
    /// Min over the locus of valve flow / load flow (>= 1 passes).
    pub flow_margin: f64,
    /// Ps minus the largest driving load pressure on the locus [Pa] (> 0 passes).
    pub pressure_margin_pa: f64,
    /// Largest driving load pressure on the locus [Pa].
    pub max_load_pressure_pa: f64,
    /// Largest load flow on the locus [m^3/s].
    pub max_load_flow_m3_s: f64,
    /// Valve flow / load flow at the rectangle's corner (max force and max velocity at once):
    /// the paper's rectangle, which the valve need not enclose.
    pub corner_flow_ratio: f64,
    /// Whether the valve curve encloses the locus.
    pub passes: bool,
    /// Load locus for the plot: pressure [Pa] and flow [m^3/s] (signed).
    #[serde(skip)]
    pub locus: Vec<(f64, f64)>,
}

/// A sized valve and its two load-matching checks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValveDesign {
    /// Eq. (4): push area times maximum velocity [m^3/s].
    pub max_flow_m3_s: f64,
    /// The chosen rated flow [m^3/s].
    pub rated_flow_m3_s: f64,
    /// The R5 value nearest to `max_flow_m3_s`, before any step-up [m^3/s].
    pub nearest_standard_flow_m3_s: f64,
    /// True when the rated flow was fixed by the spec.
    pub rated_flow_from_spec: bool,
    /// Pressure drop at which the rated flow is specified [Pa].
    pub rated_pressure_drop_pa: f64,
    /// Checks at the first and second turning points of the capability curve.
    pub load_matching: [LoadMatch; 2],
}

impl ValveDesign {
    /// Smallest flow margin of the two turning points.
    pub fn min_flow_margin(&self) -> f64 {
        self.load_matching[0]
            .flow_margin
            .min(self.load_matching[1].flow_margin)
    }
}

/// Valve flow at rated opening into a load of driving pressure `p` [Pa], `q_rated` [m^3/s].
pub fn valve_flow(q_rated: f64, supply_pa: f64, p: f64, rated_drop_pa: f64) -> f64 {
    q_rated * ((supply_pa - p).max(0.0) / rated_drop_pa).sqrt()
}

/// Check a valve of rated flow `q_rated` against the sine load of a turning point.
pub fn load_match(
    spec: &DesignSpec,
    cylinder: &CylinderDesign,
    q_rated: f64,
    frequency_hz: f64,
    velocity_amplitude: f64,
) -> LoadMatch {
    let w = 2.0 * PI * frequency_hz;
    let accel = w * velocity_amplitude;
    let m_eff = cylinder.max_dynamic_force_n / spec.max_acceleration_m_s2;
    let force = m_eff * accel;
    let (a_push, a_pull, phi) = (
        cylinder.push_area_m2(),
        cylinder.pull_area_m2(),
        cylinder.area_ratio,
    );
    let ps = spec.supply_pressure_pa;
    let dp = spec.valve_rated_pressure_drop_pa;
    let mut locus = Vec::with_capacity(LOCUS_POINTS);
    let mut margin = f64::INFINITY;
    let mut max_p = f64::NEG_INFINITY;
    let mut max_q = 0.0f64;
    for k in 0..LOCUS_POINTS {
        let theta = 2.0 * PI * k as f64 / LOCUS_POINTS as f64;
        let v = velocity_amplitude * theta.cos();
        let f = -force * theta.sin();
        let extending = v >= 0.0;
        let (area, q_valve_rated) = if extending {
            (a_push, q_rated)
        } else {
            (a_pull, q_rated / phi)
        };
        let p = f / area;
        let q = area * v;
        // Driving pressure: positive when the cylinder pushes along its motion.
        let p_drive = if extending { p } else { -p };
        locus.push((p, q));
        max_p = max_p.max(p_drive);
        max_q = max_q.max(q.abs());
        if q.abs() > 1e-9 * area * velocity_amplitude {
            margin = margin.min(valve_flow(q_valve_rated, ps, p_drive, dp) / q.abs());
        }
    }
    // Rectangle corner: full force and full velocity together, on the push side and the pull side.
    let corner_push = valve_flow(q_rated, ps, force / a_push, dp) / (a_push * velocity_amplitude);
    let corner_pull = valve_flow(q_rated / phi, ps, force / a_pull, dp) / (a_pull * velocity_amplitude);
    LoadMatch {
        frequency_hz,
        velocity_amplitude_m_s: velocity_amplitude,
        acceleration_amplitude_m_s2: accel,
        force_amplitude_n: force,
        flow_margin: margin,
        pressure_margin_pa: ps - max_p,
        max_load_pressure_pa: max_p,
        max_load_flow_m3_s: max_q,
        corner_flow_ratio: corner_push.min(corner_pull),
        passes: margin >= 1.0 && max_p < ps,
        locus,
    }
}

/// The valve curve for plotting: (p, Q) from -Ps to Ps on both strokes, [Pa] and [m^3/s].
pub fn valve_curve(spec: &DesignSpec, cylinder: &CylinderDesign, q_rated: f64, n: usize) -> Vec<(f64, f64)> {
    let ps = spec.supply_pressure_pa;
    let dp = spec.valve_rated_pressure_drop_pa;
    let n = n.max(2);
    let mut out = Vec::with_capacity(2 * n + 1);
    for k in 0..n {
        let p = -ps + 2.0 * ps * k as f64 / (n - 1) as f64;
        out.push((p, valve_flow(q_rated, ps, p, dp)));
    }
    for k in (0..n).rev() {
        let p = -ps + 2.0 * ps * k as f64 / (n - 1) as f64;
        out.push((p, -valve_flow(q_rated / cylinder.area_ratio, ps, -p, dp)));
    }
    out.push(out[0]);
    out
}

/// Eq. (4) and the rated-flow choice for one cylinder, with the load checks at its two corners.
pub fn design_valve(spec: &DesignSpec, cylinder: &CylinderDesign, curve: &CapabilityCurve) -> ValveDesign {
    let max_flow = cylinder.push_area_m2() * spec.max_velocity_m_s;
    let fixed = match cylinder.kind {
        super::cylinder::CylinderKind::HorizontalSingleRod => spec.horizontal_rated_flow_m3_s,
        super::cylinder::CylinderKind::VerticalDoubleRod => spec.vertical_rated_flow_m3_s,
    };
    // Work in L/min for the R5 series.
    let nearest = crate::units::lpm_to_m3s(r5_nearest(crate::units::m3s_to_lpm(max_flow)));
    let check = |q: f64| {
        [
            load_match(spec, cylinder, q, curve.first_corner_hz, spec.max_velocity_m_s),
            load_match(spec, cylinder, q, curve.second_corner_hz, spec.max_velocity_m_s),
        ]
    };
    let mut rated = fixed.unwrap_or(nearest);
    let mut checks = check(rated);
    if fixed.is_none() {
        // At most a few steps: the flow margin grows with Q_r; stop if pressure is the limit.
        for _ in 0..8 {
            if checks.iter().all(|c| c.passes) || checks.iter().any(|c| c.pressure_margin_pa <= 0.0) {
                break;
            }
            rated = crate::units::lpm_to_m3s(r5_next(crate::units::m3s_to_lpm(rated)));
            checks = check(rated);
        }
    }
    ValveDesign {
        max_flow_m3_s: max_flow,
        rated_flow_m3_s: rated,
        nearest_standard_flow_m3_s: nearest,
        rated_flow_from_spec: fixed.is_some(),
        rated_pressure_drop_pa: spec.valve_rated_pressure_drop_pa,
        load_matching: checks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::cylinder::{CylinderKind, design_cylinder};
    use crate::units::{G, m3s_to_lpm};

    fn paper_h() -> (DesignSpec, CylinderDesign, CapabilityCurve) {
        let spec = DesignSpec::paper();
        let cyl = design_cylinder(&spec, CylinderKind::HorizontalSingleRod).unwrap();
        let curve = CapabilityCurve::new(0.125, 0.5, 2.0 * G);
        (spec, cyl, curve)
    }

    #[test]
    fn eq_4_and_the_papers_rated_flows() {
        let (spec, cyl, curve) = paper_h();
        let v = design_valve(&spec, &cyl, &curve);
        // Eq. (4): pi/4 0.14^2 * 0.5 m/s = 7.697e-3 m^3/s = 461.8 L/min (paper 462).
        assert!((m3s_to_lpm(v.max_flow_m3_s) - 461.8).abs() < 0.1);
        assert!((m3s_to_lpm(v.rated_flow_m3_s) - 400.0).abs() < 1e-9);
        let cz = design_cylinder(&spec, CylinderKind::VerticalDoubleRod).unwrap();
        let vz = design_valve(&spec, &cz, &CapabilityCurve::new(0.1, 0.5, 2.0 * G));
        // Annulus 75.40 cm^2 * 0.5 m/s = 226.2 L/min -> 250 L/min (paper).
        assert!((m3s_to_lpm(vz.max_flow_m3_s) - 226.2).abs() < 0.1);
        assert!((m3s_to_lpm(vz.rated_flow_m3_s) - 250.0).abs() < 1e-9);
        assert!(v.load_matching.iter().chain(&vz.load_matching).all(|c| c.passes));
    }

    #[test]
    fn margin_at_zero_force_point_is_the_closed_form() {
        // At the first turning point the force is small; at the velocity peak (F = 0) the margin
        // is sqrt(Ps / dp_r) Q_r / (A v) = sqrt(25/7) * 400 / 461.8, a closed form bound the
        // locus minimum cannot exceed.
        let (spec, cyl, curve) = paper_h();
        let m = load_match(
            &spec,
            &cyl,
            crate::units::lpm_to_m3s(400.0),
            curve.first_corner_hz,
            0.5,
        );
        let at_peak = (25.0f64 / 7.0).sqrt() * 400.0 / 461.81;
        assert!(m.flow_margin <= at_peak + 1e-9);
        assert!(m.flow_margin > 0.9 * at_peak);
        // Force amplitude m_eff w v = 7500 kg * 2 pi 0.6366 Hz * 0.5 m/s = 15 000 N.
        assert!((m.force_amplitude_n - 15_000.0).abs() < 1.0);
    }

    #[test]
    fn a_valve_too_small_fails_and_the_choice_steps_up() {
        let (mut spec, cyl, curve) = paper_h();
        // 100 L/min at 7 MPa gives at most 189 L/min at no load: below 462 L/min.
        let m = load_match(
            &spec,
            &cyl,
            crate::units::lpm_to_m3s(100.0),
            curve.second_corner_hz,
            0.5,
        );
        assert!(!m.passes && m.flow_margin < 1.0);
        // With the rating at 25 MPa the 400 L/min valve passes less than 462: it steps up to 630.
        spec.valve_rated_pressure_drop_pa = 25e6;
        let v = design_valve(&spec, &cyl, &curve);
        assert!((m3s_to_lpm(v.rated_flow_m3_s) - 630.0).abs() < 1e-9);
        assert!(v.load_matching.iter().all(|c| c.passes));
    }

    #[test]
    fn valve_curve_is_closed_and_passes_through_rated_points() {
        let (spec, cyl, _) = paper_h();
        let q = crate::units::lpm_to_m3s(400.0);
        let c = valve_curve(&spec, &cyl, q, 101);
        assert_eq!(c.first(), c.last());
        // At p = Ps - dp_r the valve passes exactly Q_r.
        assert!((valve_flow(q, 25e6, 18e6, 7e6) - q).abs() < 1e-15);
    }
}
