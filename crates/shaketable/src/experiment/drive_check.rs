//! A scenario's drives checked against the table before anything moves: stroke, velocity and
//! acceleration per axis, servo-valve flow, and the pump + accumulator supply of a table.
//!
//! Limits (SI), per translation axis j (x, y, z):
//!
//! * stroke: the cylinder's half stroke S (`[plant]`, 0.125 m X/Y, 0.1 m Z), capped by the
//!   interlock's DOF position limit;
//! * velocity and acceleration: Table 1's 0.5 m/s and 2 g ([`crate::design::DesignSpec::paper`]),
//!   capped by the interlock's DOF limits (`[interlock]` may lower them);
//! * servo-valve flow: at full opening a valve passes `Q_v = Q_r sqrt((p_s - p_r) / dp_r)` into
//!   an unloaded cylinder ([`crate::design::valve::valve_flow`] with the return pressure as the
//!   load side); the extending cylinder of a pair draws `A_a |v|` through the A port, the
//!   retracting one `A_b |v|` through the B port whose gain is `port_b_ratio Q_v`, so the valve
//!   limits `|v| <= min(Q_v / A_a, port_b_ratio Q_v / A_b)`;
//! * supply (one table, all axes together): the flow the cylinders draw, as in
//!   [`crate::design::power_supply`]: a horizontal axis has a pair of cylinders on opposite sides,
//!   one extends while the other retracts, `q = (A_a + A_b) |v|`; a vertical double-rod cylinder
//!   draws `A |v|`, four of them. With the valves' pilot flow `Q_p` and the pump `Q_B`, the
//!   accumulator delivers `V_w(t) = int_0^t (q + Q_p - Q_B) dt` (eq. 11, meaningful form); it starts
//!   full and is refilled by the pump, so what it has delivered at t is
//!   `D(t) = V_w(t) - min_{s <= t} V_w(s)`, which must stay within its working volume
//!   `V_wc = V / f` (eq. 13 inverted, `f` its adiabatic factor). The paper's supply: 500 L/min and
//!   500 L per table ([`SupplyLimits::paper`]).
//!
//! Rotations are not checked here (records and drives play translations; the interlock watches
//! every DOF while the table moves).

use thiserror::Error;

use crate::control::interlock::InterlockParams;
use crate::design::DesignSpec;
use crate::design::power_supply::{adiabatic_factor, cumulative_trapezoid};
use crate::plant::PlantParams;
use crate::signals::trajectory::Trajectory;

/// Relative slack before a limit counts as exceeded: a drive fitted to a limit (scaled by
/// `1 / ratio`) lands on it to rounding, and must pass.
pub const TOLERANCE: f64 = 1e-9;

/// Axis names of the translation DOFs, in order.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// Which limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Limit {
    /// Half stroke.
    Stroke,
    /// Velocity.
    Velocity,
    /// Acceleration.
    Acceleration,
    /// Servo-valve flow at full opening.
    ValveFlow,
    /// The accumulator's working volume with the pump's flow.
    Accumulator,
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Stroke => "stroke",
            Self::Velocity => "velocity",
            Self::Acceleration => "acceleration",
            Self::ValveFlow => "servo-valve flow",
            Self::Accumulator => "pump and accumulator flow",
        })
    }
}

/// Limits of one translation axis (SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AxisLimits {
    /// Largest |position|, m.
    pub stroke_m: f64,
    /// Largest |velocity|, m/s.
    pub velocity_m_s: f64,
    /// Largest |acceleration|, m/s^2.
    pub accel_m_s2: f64,
    /// Largest |velocity| the valves' full-opening flow allows, m/s.
    pub valve_velocity_m_s: f64,
    /// Supply flow per unit |velocity| of this axis's cylinders, m^3/s per m/s (m^2).
    pub flow_area_m2: f64,
}

/// The hydraulic supply of one table.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SupplyLimits {
    /// Pump flow Q_B, m^3/s.
    pub pump_flow_m3_s: f64,
    /// Pilot flow of all valves of the table, m^3/s.
    pub pilot_flow_m3_s: f64,
    /// Accumulator working volume V_wc, m^3.
    pub accumulator_working_volume_m3: f64,
}

impl SupplyLimits {
    /// The paper's supply per table: a 500 L/min pump and 500 L of accumulator (1000 L for the
    /// two tables), pilot flow of 8 valves, working volume `500 L / f` (eq. 13, f = 7.96: 62.8 L).
    pub fn paper() -> Self {
        let spec = DesignSpec::paper();
        let valves = 2 * spec.horizontal_cylinders_per_direction + spec.vertical_cylinders;
        Self {
            pump_flow_m3_s: crate::units::lpm_to_m3s(500.0),
            pilot_flow_m3_s: spec.pilot_flow_per_valve_m3_s * valves as f64,
            accumulator_working_volume_m3: 0.5 / adiabatic_factor(&spec),
        }
    }
}

/// Everything a drive is checked against.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DriveLimits {
    /// x, y, z.
    pub axes: [AxisLimits; 3],
    /// One table's supply.
    pub supply: SupplyLimits,
}

impl DriveLimits {
    /// The limits of `plant` under `interlock` (module doc), with the paper's supply.
    pub fn new(plant: &PlantParams, interlock: &InterlockParams) -> Self {
        let spec = DesignSpec::paper();
        let axis = |j: usize| {
            let act = if j < 2 { &plant.horizontal } else { &plant.vertical };
            let c = &act.cylinder;
            let v = &act.valve;
            let q_v = crate::design::valve::valve_flow(
                v.rated_flow,
                plant.supply.supply_pressure,
                plant.supply.return_pressure,
                v.rated_pressure_drop,
            );
            let flow_area = if j < 2 {
                c.area_a + c.area_b
            } else {
                spec.vertical_cylinders as f64 * c.area_a.max(c.area_b)
            };
            AxisLimits {
                stroke_m: c.half_stroke.min(interlock.dof_position[j]),
                velocity_m_s: spec.max_velocity_m_s.min(interlock.dof_velocity[j]),
                accel_m_s2: spec.max_acceleration_m_s2.min(interlock.dof_acceleration[j]),
                valve_velocity_m_s: (q_v / c.area_a).min(v.port_b_ratio * q_v / c.area_b),
                flow_area_m2: flow_area,
            }
        };
        Self {
            axes: [axis(0), axis(1), axis(2)],
            supply: SupplyLimits::paper(),
        }
    }
}

/// A limit a drive goes over.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Exceedance {
    /// The limit.
    pub limit: Limit,
    /// `x`, `y`, `z`, or the axes drawing on the supply (`x+y+z`).
    pub axis: String,
    /// When: the peak (for the accumulator, when it first runs dry), s from the start.
    pub time_s: f64,
    /// What the drive needs.
    pub required: f64,
    /// What the table allows.
    pub allowed: f64,
    /// Unit of both.
    pub unit: &'static str,
    /// Largest factor on the drive(s) that fits every limit.
    pub max_scale: f64,
}

/// A drive over a limit.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DriveLimitError {
    /// See [`Exceedance`].
    #[error(
        "the drive exceeds the table's {} limit on {} at t = {:.3} s: needs {:.4} {}, the table allows {:.4} {} ({:.1} % over); a scale of {:.4} or less fits",
        .0.limit, .0.axis, .0.time_s, .0.required, .0.unit, .0.allowed, .0.unit,
        100.0 * (.0.required / .0.allowed - 1.0), .0.max_scale
    )]
    Exceeded(Exceedance),
}

/// The use (peak / limit) of one linear limit on one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitUse {
    /// The limit.
    pub limit: Limit,
    /// Axis index (0 x, 1 y, 2 z).
    pub axis: usize,
    /// Peak / limit.
    pub ratio: f64,
    /// Time of the peak, s.
    pub time_s: f64,
    /// The peak, SI.
    pub peak: f64,
    /// The limit, SI.
    pub allowed: f64,
}

fn peak_at(x: &[f64]) -> (f64, usize) {
    x.iter().enumerate().fold(
        (0.0, 0),
        |(m, i), (k, v)| if v.abs() > m { (v.abs(), k) } else { (m, i) },
    )
}

/// Stroke, velocity, acceleration and valve-flow use of axis `axis`'s trajectory.
pub fn axis_use(axis: usize, tr: &Trajectory, limits: &DriveLimits) -> [LimitUse; 4] {
    let l = &limits.axes[axis];
    let make = |limit, x: &[f64], allowed: f64| {
        let (peak, k) = peak_at(x);
        LimitUse {
            limit,
            axis,
            ratio: peak / allowed,
            time_s: k as f64 * tr.dt,
            peak,
            allowed,
        }
    };
    [
        make(Limit::Stroke, &tr.pos, l.stroke_m),
        make(Limit::Velocity, &tr.vel, l.velocity_m_s),
        make(Limit::Acceleration, &tr.acc, l.accel_m_s2),
        make(Limit::ValveFlow, &tr.vel, l.valve_velocity_m_s),
    ]
}

/// The accumulator's largest delivered volume `max_t D(t)` (module doc) with the drives scaled by
/// `scale`, and the first time D exceeds the working volume (None when it never does).
pub fn accumulator_use(
    axes: &[(usize, &Trajectory)],
    limits: &DriveLimits,
    scale: f64,
) -> (f64, Option<f64>) {
    let Some(n) = axes.iter().map(|(_, t)| t.len()).max() else {
        return (0.0, None);
    };
    let dt = axes[0].1.dt;
    let s = limits.supply;
    let net: Vec<f64> = (0..n)
        .map(|k| {
            let q: f64 = axes
                .iter()
                .map(|(j, t)| limits.axes[*j].flow_area_m2 * t.vel.get(k).map_or(0.0, |v| (scale * v).abs()))
                .sum();
            q + s.pilot_flow_m3_s - s.pump_flow_m3_s
        })
        .collect();
    let vw = cumulative_trapezoid(&net, dt);
    let (mut lowest, mut worst, mut first) = (0.0f64, 0.0f64, None);
    for (k, v) in vw.iter().enumerate() {
        lowest = lowest.min(*v);
        let delivered = v - lowest;
        worst = worst.max(delivered);
        if first.is_none() && delivered > s.accumulator_working_volume_m3 * (1.0 + TOLERANCE) {
            first = Some(k as f64 * dt);
        }
    }
    (worst, first)
}

/// The largest factor `s <= 1` on the drives that keeps the accumulator within its working
/// volume (bisection to 1e-12: D grows with s, the cylinders' flow being `s |v|`).
fn accumulator_scale(axes: &[(usize, &Trajectory)], limits: &DriveLimits) -> f64 {
    if accumulator_use(axes, limits, 1.0).1.is_none() {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if accumulator_use(axes, limits, mid).1.is_none() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The largest factor `s <= 1` on the drives that fits every limit, and the limit that binds
/// (None when the drives fit as they are). Scaling the trajectories by it lands the binding
/// limit's use at 1 (to rounding; to 1e-12 for the accumulator).
pub fn fit_scale(axes: &[(usize, &Trajectory)], limits: &DriveLimits) -> (f64, Option<Limit>) {
    let mut best = (1.0, None);
    for (j, tr) in axes {
        for u in axis_use(*j, tr, limits) {
            if u.ratio > 1.0 + TOLERANCE && 1.0 / u.ratio < best.0 {
                best = (1.0 / u.ratio, Some(u.limit));
            }
        }
    }
    let s = accumulator_scale(axes, limits);
    if s < best.0 {
        best = (s, Some(Limit::Accumulator));
    }
    best
}

/// Check the drives of `axes` (axis index, trajectory at one step) against every limit; the
/// error names the worst-used linear limit, its axis and the time of its peak, or the supply and
/// the time the accumulator would run dry.
pub fn check(axes: &[(usize, &Trajectory)], limits: &DriveLimits) -> Result<(), DriveLimitError> {
    let (max_scale, _) = fit_scale(axes, limits);
    let worst = axes
        .iter()
        .flat_map(|(j, tr)| axis_use(*j, tr, limits))
        .filter(|u| u.ratio > 1.0 + TOLERANCE)
        .max_by(|a, b| a.ratio.total_cmp(&b.ratio));
    if let Some(u) = worst {
        let unit = match u.limit {
            Limit::Stroke => "m",
            Limit::Velocity | Limit::ValveFlow => "m/s",
            _ => "m/s^2",
        };
        return Err(DriveLimitError::Exceeded(Exceedance {
            limit: u.limit,
            axis: AXES[u.axis].to_string(),
            time_s: u.time_s,
            required: u.peak,
            allowed: u.allowed,
            unit,
            max_scale,
        }));
    }
    let (needed, first) = accumulator_use(axes, limits, 1.0);
    if let Some(t) = first {
        let names: Vec<&str> = axes.iter().map(|(j, _)| AXES[*j]).collect();
        return Err(DriveLimitError::Exceeded(Exceedance {
            limit: Limit::Accumulator,
            axis: format!("{} (the table's supply)", names.join("+")),
            time_s: t,
            required: needed * 1e3,
            allowed: limits.supply.accumulator_working_volume_m3 * 1e3,
            unit: "L",
            max_scale,
        }));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    fn limits() -> DriveLimits {
        DriveLimits::new(&PlantParams::default(), &InterlockParams::paper_defaults(1e-3))
    }

    fn sine(amplitude: f64, f: f64, seconds: f64) -> Trajectory {
        let dt = 1e-3;
        let n = (seconds / dt) as usize + 1;
        let w = 2.0 * PI * f;
        let t = |k: usize| k as f64 * dt;
        Trajectory {
            dt,
            pos: (0..n).map(|k| amplitude * (w * t(k)).sin()).collect(),
            vel: (0..n).map(|k| amplitude * w * (w * t(k)).cos()).collect(),
            acc: (0..n).map(|k| -amplitude * w * w * (w * t(k)).sin()).collect(),
        }
    }

    #[test]
    fn the_paper_table_limits_and_supply() {
        let l = limits();
        // Table 1 and the plant's cylinders.
        assert_eq!(l.axes[0].stroke_m, 0.125);
        assert_eq!(l.axes[2].stroke_m, 0.1);
        assert_eq!(l.axes[1].velocity_m_s, 0.5);
        assert!((l.axes[2].accel_m_s2 - 2.0 * 9.8).abs() < 1e-12);
        // 400 L/min at 7 MPa into 24.8 MPa: 752.9 L/min; over A_a = 153.94 cm^2: 0.815 m/s.
        assert!(
            (l.axes[0].valve_velocity_m_s - 0.8152).abs() < 1e-3,
            "{:?}",
            l.axes[0]
        );
        // Eq 13 inverted: 500 L / 7.96 = 62.8 L.
        assert!(
            (l.supply.accumulator_working_volume_m3 - 0.0628).abs() < 2e-4,
            "{:?}",
            l.supply
        );
    }

    #[test]
    fn each_limit_is_named_with_its_axis_and_time() {
        let l = limits();
        // Stroke: 0.11 m on z (0.1 m allowed), peak at a quarter period of 0.5 Hz: 0.5 s.
        let e = check(&[(2, &sine(0.11, 0.5, 2.0))], &l).unwrap_err();
        let DriveLimitError::Exceeded(x) = &e;
        assert_eq!((x.limit, x.axis.as_str()), (Limit::Stroke, "z"));
        assert!((x.time_s - 0.5).abs() < 1e-9, "{e}");
        assert!((x.max_scale - 0.1 / 0.11).abs() < 1e-9, "{e}");
        assert!(e.to_string().contains("stroke limit on z at t = 0.500 s"), "{e}");
        // Velocity: 0.1 m at 1 Hz on x is 0.628 m/s.
        let e = check(&[(0, &sine(0.1, 1.0, 2.0))], &l).unwrap_err();
        assert!(e.to_string().contains("velocity limit on x"), "{e}");
        // Acceleration: 5 mm at 12 Hz is 28.4 m/s^2 > 19.6.
        let e = check(&[(1, &sine(0.005, 12.0, 1.0))], &l).unwrap_err();
        assert!(e.to_string().contains("acceleration limit on y"), "{e}");
        // Supply: 1 Hz at 0.45 m/s on x, y and z for 20 s draws 21.8 L/s on average against a
        // 8.3 L/s pump: the 62.8 L run out after a few seconds.
        let s = sine(0.45 / (2.0 * PI), 1.0, 20.0);
        let e = check(&[(0, &s), (1, &s), (2, &s)], &l).unwrap_err();
        let DriveLimitError::Exceeded(x) = &e;
        assert_eq!(x.limit, Limit::Accumulator, "{e}");
        assert!(x.time_s > 1.0 && x.time_s < 10.0, "{e}");
        assert!(
            e.to_string().contains("pump and accumulator flow limit on x+y+z"),
            "{e}"
        );
        // One axis alone fits.
        assert!(check(&[(0, &s)], &l).is_ok());
    }

    #[test]
    fn the_fit_scale_lands_on_the_binding_limit() {
        let l = limits();
        let tr = sine(0.11, 0.5, 2.0);
        let (k, which) = fit_scale(&[(2, &tr)], &l);
        assert_eq!(which, Some(Limit::Stroke));
        let mut fitted = tr.clone();
        fitted.scale(k);
        let u = axis_use(2, &fitted, &l);
        assert!((u[0].ratio - 1.0).abs() < 1e-12, "{:?}", u[0]);
        assert!(check(&[(2, &fitted)], &l).is_ok());
        // The supply: bisection to the working volume.
        let s = sine(0.45 / (2.0 * PI), 1.0, 20.0);
        let (k, which) = fit_scale(&[(0, &s), (1, &s), (2, &s)], &l);
        assert_eq!(which, Some(Limit::Accumulator));
        let (used, _) = accumulator_use(&[(0, &s), (1, &s), (2, &s)], &l, k);
        assert!(
            (used / l.supply.accumulator_working_volume_m3 - 1.0).abs() < 1e-9,
            "{used}"
        );
    }
}
