//! The design report as rows (quantity, equation, formula, inputs, ours, paper), in the units
//! the paper prints (kN, cm^2, L/min, MPa, L, Hz), for text and Markdown tables.

use serde::Serialize;

use super::DesignReport;
use crate::units::{m3_to_l, m3s_to_lpm, pa_to_mpa};

/// One row of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportLine {
    /// Section of the paper (2.2 ... 2.5).
    pub section: &'static str,
    /// What is computed.
    pub quantity: &'static str,
    /// Equation or figure of the paper.
    pub equation: &'static str,
    /// Formula as computed.
    pub formula: &'static str,
    /// Inputs with their values.
    pub inputs: String,
    /// Our value, in `unit`.
    pub ours: f64,
    /// The paper's printed value, in `unit`, where it prints one.
    pub paper: Option<f64>,
    /// Display unit.
    pub unit: &'static str,
    /// Reading taken or reason for a difference.
    pub note: &'static str,
}

impl ReportLine {
    /// Relative difference ours vs paper, where the paper prints a value.
    pub fn relative_difference(&self) -> Option<f64> {
        self.paper.map(|p| (self.ours - p) / p)
    }
}

fn cm2(a: f64) -> f64 {
    a * 1e4
}

impl DesignReport {
    /// Every section-2 number, paper beside ours.
    pub fn lines(&self) -> Vec<ReportLine> {
        let s = &self.spec;
        let h = &self.horizontal;
        let v = &self.vertical;
        let g = &self.gravity_balance;
        let p = &self.power_supply;
        let ps = pa_to_mpa(s.supply_pressure_pa);
        let masses = format!(
            "m0 = {:.1} t, m = {:.1} t, a = {:.2} m/s^2",
            s.table_mass_kg * 1e-3,
            s.max_load_mass_kg * 1e-3,
            s.max_acceleration_m_s2
        );
        let row =
            |section, quantity, equation, formula, inputs: String, ours, paper, unit, note| ReportLine {
                section,
                quantity,
                equation,
                formula,
                inputs,
                ours,
                paper,
                unit,
                note,
            };
        let mut out = vec![
            row(
                "2.2",
                "horizontal max dynamic force",
                "eq. 1",
                "(m0/2 + m/2) a",
                masses.clone(),
                h.cylinder.max_dynamic_force_n * 1e-3,
                Some(147.0),
                "kN",
                "",
            ),
            row(
                "2.2",
                "horizontal required area",
                "eq. 2",
                "F / (0.8 Ps) = 5F/(4Ps)",
                format!("Ps = {ps} MPa"),
                cm2(h.cylinder.required_area_m2),
                Some(73.5),
                "cm^2",
                "",
            ),
            row(
                "2.2",
                "horizontal bore",
                "ISO 3320",
                "smallest bore with annulus >= A at phi ~ 2",
                String::new(),
                h.cylinder.bore_m * 1e3,
                Some(140.0),
                "mm",
                "rod chosen from ISO 3321 closest to area ratio 2",
            ),
            row(
                "2.2",
                "horizontal rod",
                "ISO 3321",
                "rod giving A_bore/A_annulus closest to 2",
                String::new(),
                h.cylinder.rod_m * 1e3,
                Some(100.0),
                "mm",
                "",
            ),
            row(
                "2.2",
                "horizontal full-bore area",
                "",
                "pi/4 D^2",
                String::new(),
                cm2(h.cylinder.bore_area_m2),
                Some(153.94),
                "cm^2",
                "",
            ),
            row(
                "2.2",
                "horizontal annulus area",
                "",
                "pi/4 (D^2 - d^2)",
                String::new(),
                cm2(h.cylinder.annulus_area_m2),
                Some(75.40),
                "cm^2",
                "",
            ),
            row(
                "2.2",
                "horizontal static push",
                "",
                "Ps A_bore",
                String::new(),
                h.cylinder.static_push_n * 1e-3,
                Some(384.0),
                "kN",
                "",
            ),
            row(
                "2.2",
                "horizontal static pull",
                "",
                "Ps A_annulus",
                String::new(),
                h.cylinder.static_pull_n * 1e-3,
                Some(188.5),
                "kN",
                "",
            ),
            row(
                "2.2",
                "horizontal dynamic push",
                "",
                "0.8 Ps A_bore",
                String::new(),
                h.cylinder.dynamic_push_n * 1e-3,
                Some(307.0),
                "kN",
                "",
            ),
            row(
                "2.2",
                "horizontal dynamic pull",
                "",
                "0.8 Ps A_annulus",
                String::new(),
                h.cylinder.dynamic_pull_n * 1e-3,
                Some(150.8),
                "kN",
                "",
            ),
            row(
                "2.2",
                "vertical max dynamic force",
                "eq. 3",
                "(m0/4 + m/4) a + M/(2 D2)",
                format!(
                    "{masses}, M = {:.0} kN m, D2 = {} m",
                    s.overturning_moment_nm * 1e-3,
                    s.vertical_actuator_spacing_m
                ),
                v.cylinder.max_dynamic_force_n * 1e-3,
                Some(122.0),
                "kN",
                "printed M/(4 D2) gives 97.7 kN; the printed 122 kN needs lever arm D2/2 (four actuators, two pairs)",
            ),
            row(
                "2.2",
                "vertical required area",
                "eq. 2",
                "F / (0.8 Ps)",
                format!("Ps = {ps} MPa"),
                cm2(v.cylinder.required_area_m2),
                None,
                "cm^2",
                "not printed",
            ),
            row(
                "2.2",
                "vertical bore / rod",
                "ISO 3320/3321",
                "same rule",
                String::new(),
                v.cylinder.bore_m * 1e3,
                Some(140.0),
                "mm",
                "rod 100 mm as in the paper",
            ),
            row(
                "2.2",
                "vertical static force (both ways)",
                "",
                "Ps A_annulus",
                String::new(),
                v.cylinder.static_push_n * 1e-3,
                Some(188.5),
                "kN",
                "double-rod cylinder",
            ),
            row(
                "2.2",
                "vertical dynamic force",
                "",
                "0.8 Ps A_annulus",
                String::new(),
                v.cylinder.dynamic_push_n * 1e-3,
                Some(150.8),
                "kN",
                "",
            ),
            row(
                "2.3",
                "horizontal max valve flow",
                "eq. 4",
                "pi/4 D^2 v_max",
                format!("v_max = {} m/s", s.max_velocity_m_s),
                m3s_to_lpm(h.max_flow_m3_s),
                Some(462.0),
                "L/min",
                "",
            ),
            row(
                "2.3",
                "horizontal rated valve flow",
                "R5",
                "R5 value nearest eq. 4 (log), stepped up until Fig. 5 check passes",
                format!("dp_rated = {} MPa", pa_to_mpa(s.valve_rated_pressure_drop_pa)),
                m3s_to_lpm(h.rated_valve_flow_m3_s),
                Some(400.0),
                "L/min",
                "series 160/250/400/630 L/min",
            ),
            row(
                "2.3",
                "vertical max valve flow",
                "eq. 4",
                "A_annulus v_max",
                String::new(),
                m3s_to_lpm(v.max_flow_m3_s),
                None,
                "L/min",
                "not printed",
            ),
            row(
                "2.3",
                "vertical rated valve flow",
                "R5",
                "same rule",
                String::new(),
                m3s_to_lpm(v.rated_valve_flow_m3_s),
                Some(250.0),
                "L/min",
                "",
            ),
        ];
        let tp = [
            ("X/Y turning point 1 flow margin", &h.valve.load_matching[0]),
            ("X/Y turning point 2 flow margin", &h.valve.load_matching[1]),
            ("Z turning point 1 flow margin", &v.valve.load_matching[0]),
            ("Z turning point 2 flow margin", &v.valve.load_matching[1]),
        ];
        for (name, m) in tp {
            out.push(row(
                "2.3",
                name,
                "Fig. 5",
                "min over sine locus of Q_valve(p)/Q_load",
                format!(
                    "f = {:.3} Hz, v = {} m/s, F = {:.1} kN, p_max = {:.2} MPa",
                    m.frequency_hz,
                    m.velocity_amplitude_m_s,
                    m.force_amplitude_n * 1e-3,
                    pa_to_mpa(m.max_load_pressure_pa)
                ),
                m.flow_margin,
                None,
                "-",
                "paper shows curves only; >= 1 passes",
            ));
        }
        out.extend([
            row("2.3", "X/Y displacement/velocity corner", "Fig. 4", "v_max / (2 pi x_max)", String::new(),
                h.capability.first_corner_hz, Some(0.637), "Hz", "Table 1 limits, docs/paper-errata.md"),
            row("2.3", "Z displacement/velocity corner", "Fig. 4", "v_max / (2 pi z_max)", String::new(),
                v.capability.first_corner_hz, Some(0.796), "Hz", "Table 1 limits, docs/paper-errata.md"),
            row("2.3", "velocity/acceleration corner", "Fig. 4", "a_max / (2 pi v_max)", String::new(),
                h.capability.second_corner_hz, Some(6.24), "Hz", "Table 1 limits, docs/paper-errata.md"),
            row("2.4", "min balance pressure", "eq. 5", "m0 g / (pi d^2)", format!("d = {} mm", s.balance_chamber_diameter_m * 1e3),
                pa_to_mpa(g.min_pressure_pa), Some(1.56), "MPa", "d = 100 mm implied, never stated; printed F_bmin is a pressure"),
            row("2.4", "max balance pressure", "eq. 6", "(m0 + m) g / (pi d^2)", String::new(),
                pa_to_mpa(g.max_pressure_pa), Some(4.68), "MPa", ""),
            row("2.4", "stage 1 min pressure", "2.4", "p (1 - 0.12)", String::new(),
                pa_to_mpa(g.stage1.min_pressure_pa), Some(1.373), "MPa", "+-12 % read around 1.56 MPa"),
            row("2.4", "stage 1 max pressure", "2.4", "p (1 + 0.12)", String::new(),
                pa_to_mpa(g.stage1.max_pressure_pa), Some(1.747), "MPa", ""),
            row("2.4", "volume change", "eq. 7", "A_b l", format!("l = {} mm", s.vertical_stroke_m * 1e3),
                m3_to_l(g.volume_change_m3), Some(1.57), "L", "l = full stroke 2 x 100 mm"),
            row("2.4", "stage 1 accumulator", "eq. 8", "(P1min/P10)(P1max/(P1max-P1min)) V_bmax", "P10 = 0.85 P1min".into(),
                m3_to_l(g.stage1_accumulator_m3), Some(8.63), "L", ""),
            row("2.4", "stage 1 accumulator chosen", "", "R5 size >= eq. 8", String::new(),
                m3_to_l(g.stage1.chosen_volume_m3), Some(10.0), "L", ""),
            row("2.4", "stage 2 accumulator", "eq. 8", "same formula at 4.68 MPa", String::new(),
                m3_to_l(g.stage2_accumulator_m3), Some(6.3), "L",
                "eq. 8 is homogeneous in pressure, so the same rule gives the same 8.6 L; the paper's 6.3 L follows a rule it does not give"),
            row("2.5", "record peak velocity (raw)", "", "max |int (a - mean a) dt|", p.record_name.clone(),
                p.record_peak_velocity_m_s, None, "m/s", "mean removed, trapezoidal"),
            row("2.5", "horizontal average flow per cylinder", "eq. 9", "(1/T) int A |v| dt",
                format!("peak v = {} m/s, A = {:.2}/{:.2} cm^2 push/pull, T = {:.2} s",
                    s.horizontal_record_peak_velocity_m_s, cm2(p.horizontal_flow_areas_m2.0), cm2(p.horizontal_flow_areas_m2.1), p.record_duration_s),
                m3s_to_lpm(p.horizontal_average_flow_per_cylinder_m3_s), None, "L/min",
                "record, scaling and areas not stated in the paper"),
            row("2.5", "vertical average flow per cylinder", "eq. 9", "(1/T) int A |v| dt",
                format!("peak v = {} m/s, A = {:.2} cm^2", s.vertical_record_peak_velocity_m_s, cm2(p.vertical_flow_area_m2)),
                m3s_to_lpm(p.vertical_average_flow_per_cylinder_m3_s), None, "L/min", ""),
            row("2.5", "total average flow", "eq. 10", "2 Qx + 2 Qy + 4 Qz", String::new(),
                m3s_to_lpm(p.average_flow_m3_s), Some(458.0), "L/min",
                "depends on the record's processing (docs/paper-errata.md); not reproducible from the text"),
            row("2.5", "pump flow per table", "2.5", "ceil((Q_t + pilot) / 50 L/min) 50 L/min",
                format!("pilot {:.0} L/min", m3s_to_lpm(p.pilot_flow_m3_s)),
                m3s_to_lpm(p.pump_flow_m3_s), Some(500.0), "L/min", ""),
            row("2.5", "accumulator working volume", "eq. 11", "max V_w - min V_w, V_w = int (sum Q_i + Q_pilot - Q_B) dt", String::new(),
                m3_to_l(p.accumulator_working_volume_m3), Some(63.6), "L", "all flows summed first, docs/paper-errata.md"),
            row("2.5", "accumulator drawdown", "", "max rise of V_w above its running minimum", String::new(),
                m3_to_l(p.accumulator_drawdown_m3), None, "L", "accumulator full at start, spilling when full"),
            row("2.5", "working volume, eq. 12 as printed", "eq. 12", "sum over cylinders of each range", String::new(),
                m3_to_l(p.accumulator_working_volume_eq12_m3), Some(63.6), "L", "pump shared in proportion to average flows"),
            row("2.5", "accumulator volume from V_wc = 63.6 L", "eq. 13", "V_wc (ph1/ph0)^(1/n) / (1 - (ph1/ph2)^(1/n))",
                "ph2 = Ps, ph1 = 0.8 ph2, ph0 = 0.8 ph1, n = 1.4".into(),
                m3_to_l(p.accumulator_volume_from_paper_working_volume_m3), Some(506.2), "L", ""),
            row("2.5", "accumulator volume (ours)", "eq. 13", "same, our V_wc", String::new(),
                m3_to_l(p.accumulator_volume_m3), Some(506.2), "L", "differs through V_wc"),
            row("2.5", "pump flow, all tables", "2.5", "N Q_B", format!("N = {}", s.number_of_tables),
                m3s_to_lpm(p.all_tables_pump_flow_m3_s), Some(1000.0), "L/min", ""),
            row("2.5", "accumulator volume, all tables", "2.5", "N V", String::new(),
                m3_to_l(p.all_tables_accumulator_volume_m3), Some(1000.0), "L", "paper rounds 2 x 506.2 L to 1000 L"),
        ]);
        out
    }
}
