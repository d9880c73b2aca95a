//! Hydraulic power supply, eqs (9)-(13): average flow from an earthquake record, pump flow,
//! accumulator working volume and the adiabatic accumulator volume.
//!
//! Record processing (the paper states none): acceleration in m/s^2 with its mean removed,
//! integrated by the trapezoidal rule from v(0) = 0, then scaled so that max |v| equals the
//! spec's peak velocity (section 2.5: twice Table 1's 0.5 m/s). The same waveform drives X, Y and
//! Z at once (the worst case for the supply).
//!
//! Flows per cylinder: the two cylinders of a direction sit on opposite sides of the table
//! (x = (l1 - l3)/2, docs/paper-errata.md, "Eqs 40-42"), so while one extends (flow A_push v)
//! the other retracts (flow A_pull |v|). A vertical double-rod cylinder draws A |v|. The
//! supply-flow areas are explicit spec inputs, defaulting to the chosen cylinders'.
//!
//! Eq. (9): Q_i = (1/T) int_0^T q_i(t) dt per cylinder; eq. (10): Q_t = sum_i Q_i.
//! Pump: Q_B = the spec's value, or Q_t plus the valves' pilot flow rounded up to the step
//! (458 + 8 x 5 -> 500 L/min in the paper).
//! Eq. (11), meaningful form (docs/paper-errata.md, "Eqs 11-12"):
//! V_w(t) = int_0^t (sum_i q_i + Q_pilot - Q_B) dt, V_wc = max V_w - min V_w. As printed,
//! eq. (11) subtracts the whole pump flow from one cylinder's flow, which measures nothing.
//! Eq. (12) as printed, beside it: the sum over cylinders of each cylinder's own range, with the
//! pump shared in proportion to the cylinders' average flows (conservative: the maxima need not
//! coincide).
//! Eq. (13), adiabatic: V = V_wc (p_h1/p_h0)^(1/n) / (1 - (p_h1/p_h2)^(1/n)), p_h2 = Ps,
//! p_h1 = 0.8 p_h2, p_h0 = 0.8 p_h1, n = 1.4 (63.6 L -> 506.2 L).

use serde::Serialize;

use super::cylinder::CylinderDesign;
use super::error::DesignError;
use super::spec::DesignSpec;
use crate::signals::record::Record;

/// Time series behind the power-supply numbers (for plots).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PowerSupplySeries {
    /// Sample times [s].
    pub time_s: Vec<f64>,
    /// Scaled horizontal acceleration [m/s^2] (Fig. 7a).
    pub horizontal_accel_m_s2: Vec<f64>,
    /// Scaled horizontal velocity [m/s] (Fig. 7b).
    pub horizontal_velocity_m_s: Vec<f64>,
    /// Total flow of all cylinders plus pilot flow [m^3/s].
    pub total_flow_m3_s: Vec<f64>,
    /// Accumulator working volume V_w(t) of eq. (11), meaningful form [m^3].
    pub working_volume_m3: Vec<f64>,
}

/// Eqs (9)-(13).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PowerSupplyDesign {
    /// The record used.
    pub record_name: String,
    /// Its sample interval [s].
    pub record_dt_s: f64,
    /// Its duration T [s].
    pub record_duration_s: f64,
    /// Peak velocity of the unscaled record (mean removed, trapezoidal) [m/s].
    pub record_peak_velocity_m_s: f64,
    /// Factor applied to the horizontal waveform.
    pub horizontal_scale: f64,
    /// Factor applied to the vertical waveform.
    pub vertical_scale: f64,
    /// Peak acceleration of the scaled horizontal record [m/s^2].
    pub scaled_peak_acceleration_m_s2: f64,
    /// Peak displacement of the scaled horizontal record [m] (trapezoidal, from 0).
    pub scaled_peak_displacement_m: f64,
    /// Horizontal supply-flow areas used (extend, retract) [m^2].
    pub horizontal_flow_areas_m2: (f64, f64),
    /// Vertical supply-flow area used [m^2].
    pub vertical_flow_area_m2: f64,
    /// Eq. (9): mean over the horizontal cylinders of their average flow [m^3/s].
    pub horizontal_average_flow_per_cylinder_m3_s: f64,
    /// Eq. (9): average flow of one vertical cylinder [m^3/s].
    pub vertical_average_flow_per_cylinder_m3_s: f64,
    /// Eq. (10): total average flow of one table [m^3/s].
    pub average_flow_m3_s: f64,
    /// Pilot flow of all valves of one table [m^3/s].
    pub pilot_flow_m3_s: f64,
    /// Pump flow Q_B of one table [m^3/s].
    pub pump_flow_m3_s: f64,
    /// True when the pump flow came from the spec.
    pub pump_flow_from_spec: bool,
    /// Eq. (11), meaningful form: max V_w - min V_w [m^3].
    pub accumulator_working_volume_m3: f64,
    /// Largest drop from a previous high of V_w: the volume an accumulator that starts full and
    /// spills when full must deliver [m^3].
    pub accumulator_drawdown_m3: f64,
    /// Eq. (12) as printed: sum of per-cylinder ranges [m^3].
    pub accumulator_working_volume_eq12_m3: f64,
    /// Eq. (13) from our V_wc [m^3].
    pub accumulator_volume_m3: f64,
    /// Eq. (13) from the paper's V_wc (63.6 L -> 506.2 L) [m^3].
    pub accumulator_volume_from_paper_working_volume_m3: f64,
    /// Eq. (13)'s factor V / V_wc.
    pub adiabatic_factor: f64,
    /// Pump flow of all tables [m^3/s] (paper: 1000 L/min).
    pub all_tables_pump_flow_m3_s: f64,
    /// Accumulator volume of all tables from our V_wc [m^3] (paper: 2 x 506.2 L, rounded to 1000 L).
    pub all_tables_accumulator_volume_m3: f64,
    /// The time series (not serialised).
    #[serde(skip)]
    pub series: PowerSupplySeries,
}

/// Mean removed, then trapezoidal integration from 0.
pub fn integrate_baseline_corrected(x: &[f64], dt: f64) -> Vec<f64> {
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    cumulative_trapezoid(&x.iter().map(|a| a - mean).collect::<Vec<_>>(), dt)
}

/// Cumulative trapezoidal integral from 0.
pub fn cumulative_trapezoid(x: &[f64], dt: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(x.len());
    let mut acc = 0.0;
    for (k, v) in x.iter().enumerate() {
        if k > 0 {
            acc += 0.5 * dt * (x[k - 1] + v);
        }
        out.push(acc);
    }
    out
}

fn peak_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn range(x: &[f64]) -> f64 {
    let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    hi - lo
}

/// The largest fall of `x` below an earlier value.
fn max_drawdown_rise(x: &[f64]) -> f64 {
    // V_w rises when the accumulator delivers; the accumulator volume needed is the largest rise
    // of V_w above its running minimum.
    let mut lowest = f64::INFINITY;
    let mut worst = 0.0f64;
    for v in x {
        lowest = lowest.min(*v);
        worst = worst.max(v - lowest);
    }
    worst
}

/// Eq. (13)'s factor (p_h1/p_h0)^(1/n) / (1 - (p_h1/p_h2)^(1/n)).
pub fn adiabatic_factor(spec: &DesignSpec) -> f64 {
    let n = spec.polytropic_index;
    (1.0 / spec.accumulator_precharge_ratio).powf(1.0 / n)
        / (1.0 - spec.accumulator_min_pressure_ratio.powf(1.0 / n))
}

/// Eqs (9)-(13) for the spec, its chosen cylinders and a record. A record of fewer than two
/// samples, or whose velocity (mean removed) is zero everywhere, has no motion to size a pump
/// for: [`DesignError::Record`].
pub fn design_power_supply(
    spec: &DesignSpec,
    horizontal: &CylinderDesign,
    vertical: &CylinderDesign,
    record: &Record,
) -> Result<PowerSupplyDesign, DesignError> {
    let bad = |reason: String| DesignError::Record {
        name: crate::limits::clip(&record.name),
        reason,
    };
    if record.len() < 2 {
        return Err(bad(format!(
            "{} sample(s): the power supply needs a record of at least 2 samples",
            record.len()
        )));
    }
    let dt = record.dt;
    let t_total = record.duration().max(dt);
    let accel: Vec<f64> = record.accel_ms2();
    let mean = accel.iter().sum::<f64>() / accel.len() as f64;
    let velocity = integrate_baseline_corrected(&accel, dt);
    let pgv = peak_abs(&velocity);
    if !(pgv.is_finite() && pgv > 0.0) {
        return Err(bad(format!(
            "its peak velocity is {pgv} m/s (a record without motion, e.g. all zeros or constant): nothing to scale to the spec's peak velocity"
        )));
    }
    let sh = spec.horizontal_record_peak_velocity_m_s / pgv;
    let sv = spec.vertical_record_peak_velocity_m_s / pgv;
    let vh: Vec<f64> = velocity.iter().map(|v| sh * v).collect();
    let vz: Vec<f64> = velocity.iter().map(|v| sv * v).collect();
    let (a_ext, a_ret) = spec
        .horizontal_flow_areas_m2
        .unwrap_or((horizontal.push_area_m2(), horizontal.pull_area_m2()));
    let a_z = spec.vertical_flow_area_m2.unwrap_or(vertical.annulus_area_m2);

    // Per-cylinder flows: horizontal ones alternate sides, so even ones extend with +v.
    let n_h = 2 * spec.horizontal_cylinders_per_direction;
    let n_z = spec.vertical_cylinders;
    let side_flow = |v: f64, sign: f64| {
        let v = sign * v;
        if v >= 0.0 { a_ext * v } else { -a_ret * v }
    };
    let mut flows: Vec<Vec<f64>> = Vec::with_capacity(n_h + n_z);
    for k in 0..n_h {
        let sign = if (k % spec.horizontal_cylinders_per_direction).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        flows.push(vh.iter().map(|v| side_flow(*v, sign)).collect());
    }
    for _ in 0..n_z {
        flows.push(vz.iter().map(|v| a_z * v.abs()).collect());
    }
    let average = |q: &[f64]| cumulative_trapezoid(q, dt).last().copied().unwrap_or(0.0) / t_total;
    let averages: Vec<f64> = flows.iter().map(|q| average(q)).collect();
    let q_h = averages[..n_h].iter().sum::<f64>() / n_h as f64;
    let q_z = averages[n_h..].iter().sum::<f64>() / n_z as f64;
    let q_total: f64 = averages.iter().sum();
    let pilot = spec.pilot_flow_per_valve_m3_s * (n_h + n_z) as f64;
    let pump = spec
        .pump_flow_m3_s
        .unwrap_or(((q_total + pilot) / spec.pump_flow_step_m3_s).ceil() * spec.pump_flow_step_m3_s);

    let n = accel.len();
    let total_flow: Vec<f64> = (0..n)
        .map(|k| flows.iter().map(|q| q[k]).sum::<f64>() + pilot)
        .collect();
    let net: Vec<f64> = total_flow.iter().map(|q| q - pump).collect();
    let working = cumulative_trapezoid(&net, dt);
    let v_wc = range(&working);
    let drawdown = max_drawdown_rise(&working);

    let shared_pump = (pump - pilot).max(0.0);
    let v_wc12: f64 = flows
        .iter()
        .zip(&averages)
        .map(|(q, avg)| {
            let share = if q_total > 0.0 {
                shared_pump * avg / q_total
            } else {
                0.0
            };
            let net_i: Vec<f64> = q.iter().map(|v| v - share).collect();
            range(&cumulative_trapezoid(&net_i, dt))
        })
        .sum();

    let factor = adiabatic_factor(spec);
    let scaled_accel: Vec<f64> = accel.iter().map(|a| sh * (a - mean)).collect();
    let displacement = cumulative_trapezoid(&vh, dt);
    let tables = spec.number_of_tables as f64;
    Ok(PowerSupplyDesign {
        record_name: record.name.clone(),
        record_dt_s: dt,
        record_duration_s: record.duration(),
        record_peak_velocity_m_s: pgv,
        horizontal_scale: sh,
        vertical_scale: sv,
        scaled_peak_acceleration_m_s2: peak_abs(&scaled_accel),
        scaled_peak_displacement_m: peak_abs(&displacement),
        horizontal_flow_areas_m2: (a_ext, a_ret),
        vertical_flow_area_m2: a_z,
        horizontal_average_flow_per_cylinder_m3_s: q_h,
        vertical_average_flow_per_cylinder_m3_s: q_z,
        average_flow_m3_s: q_total,
        pilot_flow_m3_s: pilot,
        pump_flow_m3_s: pump,
        pump_flow_from_spec: spec.pump_flow_m3_s.is_some(),
        accumulator_working_volume_m3: v_wc,
        accumulator_drawdown_m3: drawdown,
        accumulator_working_volume_eq12_m3: v_wc12,
        accumulator_volume_m3: v_wc * factor,
        accumulator_volume_from_paper_working_volume_m3: spec.paper_working_volume_m3 * factor,
        adiabatic_factor: factor,
        all_tables_pump_flow_m3_s: tables * pump,
        all_tables_accumulator_volume_m3: tables * v_wc * factor,
        series: PowerSupplySeries {
            time_s: record.times(),
            horizontal_accel_m_s2: scaled_accel,
            horizontal_velocity_m_s: vh,
            total_flow_m3_s: total_flow,
            working_volume_m3: working,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::cylinder::{CylinderKind, design_cylinder};
    use crate::signals::record::parse_record;
    use crate::units::{lpm_to_m3s, m3s_to_lpm};

    fn elcentro() -> Record {
        parse_record(
            include_str!("../../tests/data/elcentro.dat"),
            "elcentro.dat",
            None,
        )
        .unwrap()
    }

    fn paper_design(spec: &DesignSpec, record: &Record) -> PowerSupplyDesign {
        let h = design_cylinder(spec, CylinderKind::HorizontalSingleRod).unwrap();
        let v = design_cylinder(spec, CylinderKind::VerticalDoubleRod).unwrap();
        design_power_supply(spec, &h, &v, record).unwrap()
    }

    #[test]
    fn eq_13_reproduces_506_l_from_the_papers_63_6_l() {
        // (1/0.8)^(1/1.4) / (1 - 0.8^(1/1.4)) * 63.6 L = 506.2 L (paper).
        let spec = DesignSpec::paper();
        let v = spec.paper_working_volume_m3 * adiabatic_factor(&spec);
        assert!((v / 506.2e-3 - 1.0).abs() < 0.001, "{v}");
    }

    #[test]
    fn elcentro_peak_velocity_matches_the_shared_readme() {
        // tests/data/README.md: PGV 0.361 m/s with mean removed and trapezoidal integration.
        let p = paper_design(&DesignSpec::paper(), &elcentro());
        assert!(
            (p.record_peak_velocity_m_s - 0.361).abs() < 0.0005,
            "{}",
            p.record_peak_velocity_m_s
        );
        assert!((p.horizontal_scale * p.record_peak_velocity_m_s - 1.0).abs() < 1e-12);
        assert!((peak_abs(&p.series.horizontal_velocity_m_s) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn average_flows_follow_from_the_mean_absolute_velocity() {
        // Independent check: a push/pull pair draws (A_push + A_pull)|v|, so the horizontal
        // average per cylinder is (A_push + A_pull)/2 * mean|v| (mean|v| by the trapezoid here
        // too, computed directly from the scaled velocity).
        let spec = DesignSpec::paper();
        let rec = elcentro();
        let p = paper_design(&spec, &rec);
        let v = &p.series.horizontal_velocity_m_s;
        let abs: Vec<f64> = v.iter().map(|x| x.abs()).collect();
        let mean_abs = cumulative_trapezoid(&abs, rec.dt).last().unwrap() / rec.duration();
        let (ae, ar) = p.horizontal_flow_areas_m2;
        assert!((p.horizontal_average_flow_per_cylinder_m3_s - 0.5 * (ae + ar) * mean_abs).abs() < 1e-12);
        assert!(
            (p.vertical_average_flow_per_cylinder_m3_s - p.vertical_flow_area_m2 * mean_abs).abs() < 1e-12
        );
        let total = 4.0 * p.horizontal_average_flow_per_cylinder_m3_s
            + 4.0 * p.vertical_average_flow_per_cylinder_m3_s;
        assert!((p.average_flow_m3_s - total).abs() < 1e-12);
        // Pump: total + 8 x 5 L/min, rounded up to 50 L/min.
        let expected = ((m3s_to_lpm(total) + 40.0) / 50.0).ceil() * 50.0;
        assert!((m3s_to_lpm(p.pump_flow_m3_s) - expected).abs() < 1e-9);
    }

    #[test]
    fn full_bore_flow_matches_the_notes_144_l_min_and_the_nga_record_the_papers_458() {
        // Independent (numpy): the 31 s record at 1.0 m/s peak gives 144 L/min average per
        // horizontal cylinder with the full-bore area; the 54 s NGA version 93 L/min
        // (docs/paper-errata.md, "Eqs 9-10").
        let mut spec = DesignSpec::paper();
        let bore = std::f64::consts::PI / 4.0 * 0.14f64.powi(2);
        spec.horizontal_flow_areas_m2 = Some((bore, bore));
        let p = paper_design(&spec, &elcentro());
        let q = m3s_to_lpm(p.horizontal_average_flow_per_cylinder_m3_s);
        assert!((q / 144.0 - 1.0).abs() < 0.01, "{q}");
        let nga = parse_record(
            include_str!("../../tests/data/RSN6_IMPVALL.I_I-ELC180.AT2"),
            "RSN6",
            None,
        )
        .unwrap();
        let p = paper_design(&spec, &nga);
        let q = m3s_to_lpm(p.horizontal_average_flow_per_cylinder_m3_s);
        assert!((q / 93.0 - 1.0).abs() < 0.01, "{q}");
    }

    #[test]
    fn working_volume_is_the_range_and_bounds_hold() {
        let mut spec = DesignSpec::paper();
        spec.pump_flow_m3_s = Some(lpm_to_m3s(500.0));
        let p = paper_design(&spec, &elcentro());
        let w = &p.series.working_volume_m3;
        assert!((p.accumulator_working_volume_m3 - range(w)).abs() < 1e-15);
        // The drawdown cannot exceed the full range; eq. (12)'s sum of ranges is at least... the
        // range of the sum (triangle inequality on per-cylinder integrals).
        assert!(p.accumulator_drawdown_m3 <= p.accumulator_working_volume_m3 + 1e-15);
        assert!(p.accumulator_working_volume_eq12_m3 >= p.accumulator_working_volume_m3 - 1e-12);
        assert!(
            (p.accumulator_volume_m3 - p.accumulator_working_volume_m3 * adiabatic_factor(&spec)).abs()
                < 1e-15
        );
    }

    #[test]
    fn constant_velocity_record_has_closed_form_flows() {
        // A triangular acceleration pulse whose velocity is known: a = +1 for 1 s, -1 for 1 s
        // (after mean removal it is already zero-mean), v peaks at 1 m/s at t = 1 s, mean |v|
        // = 0.5 m/s over T = 2 s. Scaled to 1 m/s peak: vertical average = A_z * 0.5.
        let dt = 0.001;
        let n = 2001;
        let accel_g: Vec<f64> = (0..n)
            .map(|k| {
                if k < 1000 {
                    1.0 / 9.8
                } else if k == 1000 {
                    0.0
                } else {
                    -1.0 / 9.8
                }
            })
            .collect();
        let rec = Record::try_new("pulse", dt, accel_g).unwrap();
        let p = paper_design(&DesignSpec::paper(), &rec);
        assert!((p.record_peak_velocity_m_s - 1.0).abs() < 2e-3);
        let expected = p.vertical_flow_area_m2 * 0.5;
        assert!((p.vertical_average_flow_per_cylinder_m3_s / expected - 1.0).abs() < 2e-3);
    }
}
