//! The design specification: what the engineer asks for (Table 1 and the design choices of
//! section 2), in SI inside, read from TOML with units in the field names at the edge.

use serde::{Deserialize, Serialize};

use super::error::DesignError;
use crate::units::{G, mm_to_m, mpa_to_pa};
use crate::validate::{InvalidValue, Rule, fraction, non_negative, positive};

/// A validated design specification, SI units. Build it with [`DesignSpec::paper`] or
/// [`DesignSpec::from_toml_str`]; both go through [`DesignSpec::validate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSpec {
    /// Mass of the moving table m0 [kg] (paper: 5 t).
    pub table_mass_kg: f64,
    /// Maximum specimen mass m [kg] (Table 1: 10 t).
    pub max_load_mass_kg: f64,
    /// Horizontal displacement amplitude limit [m] (Table 1: 0.125 m).
    pub max_displacement_xy_m: f64,
    /// Vertical displacement amplitude limit [m] (Table 1: 0.1 m).
    pub max_displacement_z_m: f64,
    /// Velocity limit [m/s] (Table 1: 0.5 m/s).
    pub max_velocity_m_s: f64,
    /// Acceleration limit [m/s^2] (Table 1: 2 g).
    pub max_acceleration_m_s2: f64,
    /// Maximum overturning moment M [N m] (eq. 3: 150 kN m).
    pub overturning_moment_nm: f64,
    /// Spacing D2 of the vertical actuators [m] (Table 1: 1.55 m).
    pub vertical_actuator_spacing_m: f64,
    /// Frequency band of the capability curve [Hz] (Table 1: 0.1 to 50 Hz).
    pub frequency_band_hz: (f64, f64),

    /// Supply pressure Ps [Pa] (eq. 2: 25 MPa).
    pub supply_pressure_pa: f64,
    /// Maximum dynamic force as a fraction of the static force (eq. 2: 80 %).
    pub dynamic_force_fraction: f64,
    /// Horizontal cylinders per direction, 1 to [`MAX_COUNT`] (paper: 2 for X, 2 for Y).
    pub horizontal_cylinders_per_direction: usize,
    /// Vertical cylinders, 1 to [`MAX_COUNT`] (paper: 4).
    pub vertical_cylinders: usize,
    /// Target area ratio phi = A_bore / A_annulus for choosing the rod (ISO 7181 ratio 2).
    pub target_area_ratio: f64,
    /// Optional fixed horizontal bore and rod [m] instead of choosing from the series.
    pub horizontal_bore_rod_m: Option<(f64, f64)>,
    /// Optional fixed vertical bore and rod [m] (double-rod cylinder).
    pub vertical_bore_rod_m: Option<(f64, f64)>,

    /// Valve pressure drop at which the rated flow is specified [Pa] (7 MPa, the usual rating).
    pub valve_rated_pressure_drop_pa: f64,
    /// Optional fixed horizontal rated valve flow [m^3/s] instead of the R5 choice.
    pub horizontal_rated_flow_m3_s: Option<f64>,
    /// Optional fixed vertical rated valve flow [m^3/s].
    pub vertical_rated_flow_m3_s: Option<f64>,

    /// Diameter d of a gravity-balance chamber [m] (implied 100 mm by eqs 5-6, docs/paper-errata.md).
    pub balance_chamber_diameter_m: f64,
    /// Full vertical stroke l [m] (eq. 7: 200 mm).
    pub vertical_stroke_m: f64,
    /// Allowed balance-pressure fluctuation, +- fraction (section 2.4: 12 %).
    pub balance_pressure_fluctuation: f64,
    /// Pre-charge of the balance accumulators as a fraction of their minimum pressure (eq. 8: 0.85).
    pub balance_precharge_ratio: f64,

    /// Peak velocity the horizontal record is scaled to [m/s] (section 2.5: twice 0.5 m/s).
    pub horizontal_record_peak_velocity_m_s: f64,
    /// Peak velocity the vertical record is scaled to [m/s].
    pub vertical_record_peak_velocity_m_s: f64,
    /// Optional supply-flow areas of a horizontal cylinder (extend, retract) [m^2]; default the
    /// chosen cylinder's full bore and annulus.
    pub horizontal_flow_areas_m2: Option<(f64, f64)>,
    /// Optional supply-flow area of a vertical cylinder [m^2]; default the chosen annulus.
    pub vertical_flow_area_m2: Option<f64>,
    /// Pilot-stage flow of one three-stage valve [m^3/s], added to the pump's load.
    pub pilot_flow_per_valve_m3_s: f64,
    /// The pump flow is rounded up to a multiple of this [m^3/s] (50 L/min).
    pub pump_flow_step_m3_s: f64,
    /// Optional fixed pump flow per table [m^3/s] (paper: 500 L/min).
    pub pump_flow_m3_s: Option<f64>,
    /// Minimum/maximum working pressure ratio of the main accumulators, p_h1 / p_h2 (eq. 13: 0.8).
    pub accumulator_min_pressure_ratio: f64,
    /// Pre-charge over minimum working pressure, p_h0 / p_h1 (eq. 13: 0.8).
    pub accumulator_precharge_ratio: f64,
    /// Polytropic index n of the adiabatic accumulator formula (eq. 13: 1.4).
    pub polytropic_index: f64,
    /// The paper's working volume V_wc [m^3] (eq. 12: 63.6 L), to reproduce eq. 13's 506.2 L.
    pub paper_working_volume_m3: f64,
    /// Number of tables sharing the power supply, 1 to [`MAX_COUNT`] (2).
    pub number_of_tables: usize,
}

impl DesignSpec {
    /// The paper's system: Table 1 and the choices printed in section 2.
    pub fn paper() -> Self {
        Self {
            table_mass_kg: 5000.0,
            max_load_mass_kg: 10_000.0,
            max_displacement_xy_m: 0.125,
            max_displacement_z_m: 0.1,
            max_velocity_m_s: 0.5,
            max_acceleration_m_s2: 2.0 * G,
            overturning_moment_nm: 150e3,
            vertical_actuator_spacing_m: 1.55,
            frequency_band_hz: (0.1, 50.0),
            supply_pressure_pa: 25e6,
            dynamic_force_fraction: 0.8,
            horizontal_cylinders_per_direction: 2,
            vertical_cylinders: 4,
            target_area_ratio: 2.0,
            horizontal_bore_rod_m: None,
            vertical_bore_rod_m: None,
            valve_rated_pressure_drop_pa: 7e6,
            horizontal_rated_flow_m3_s: None,
            vertical_rated_flow_m3_s: None,
            balance_chamber_diameter_m: 0.1,
            vertical_stroke_m: 0.2,
            balance_pressure_fluctuation: 0.12,
            balance_precharge_ratio: 0.85,
            horizontal_record_peak_velocity_m_s: 1.0,
            vertical_record_peak_velocity_m_s: 1.0,
            horizontal_flow_areas_m2: None,
            vertical_flow_area_m2: None,
            pilot_flow_per_valve_m3_s: 5e-3 / 60.0,
            pump_flow_step_m3_s: 50e-3 / 60.0,
            pump_flow_m3_s: None,
            accumulator_min_pressure_ratio: 0.8,
            accumulator_precharge_ratio: 0.8,
            polytropic_index: 1.4,
            paper_working_volume_m3: 63.6e-3,
            number_of_tables: 2,
        }
    }

    /// Parse and validate a TOML spec. Every field is optional and defaults to the paper's value;
    /// unknown fields are errors.
    pub fn from_toml_str(text: &str) -> Result<Self, DesignError> {
        let raw: SpecToml =
            toml::from_str(text).map_err(|e| DesignError::Toml(crate::limits::toml_error_text(text, &e)))?;
        let spec = raw.into_spec();
        spec.validate()?;
        Ok(spec)
    }

    /// Check every field; the error names the TOML field (`section.name`).
    pub fn validate(&self) -> Result<(), DesignError> {
        positive("table.table_mass_t", self.table_mass_kg)?;
        non_negative("table.max_load_mass_t", self.max_load_mass_kg)?;
        positive("table.max_displacement_xy_mm", self.max_displacement_xy_m)?;
        positive("table.max_displacement_z_mm", self.max_displacement_z_m)?;
        positive("table.max_velocity_m_s", self.max_velocity_m_s)?;
        positive("table.max_acceleration_g", self.max_acceleration_m_s2)?;
        non_negative("table.overturning_moment_knm", self.overturning_moment_nm)?;
        positive(
            "table.vertical_actuator_spacing_m",
            self.vertical_actuator_spacing_m,
        )?;
        positive("table.min_frequency_hz", self.frequency_band_hz.0)?;
        positive("table.max_frequency_hz", self.frequency_band_hz.1)?;
        if self.frequency_band_hz.1 <= self.frequency_band_hz.0 {
            return Err(invalid(
                "table.max_frequency_hz",
                "must exceed table.min_frequency_hz",
            ));
        }
        positive("cylinders.supply_pressure_mpa", self.supply_pressure_pa)?;
        fraction("cylinders.dynamic_force_fraction", self.dynamic_force_fraction)?;
        count(
            "cylinders.horizontal_cylinders_per_direction",
            self.horizontal_cylinders_per_direction,
        )?;
        count("cylinders.vertical_cylinders", self.vertical_cylinders)?;
        if !(self.target_area_ratio.is_finite() && self.target_area_ratio > 1.0) {
            return Err(invalid("cylinders.target_area_ratio", "must be a number above 1"));
        }
        bore_rod("cylinders.horizontal_bore_mm", self.horizontal_bore_rod_m)?;
        bore_rod("cylinders.vertical_bore_mm", self.vertical_bore_rod_m)?;
        positive(
            "valves.rated_pressure_drop_mpa",
            self.valve_rated_pressure_drop_pa,
        )?;
        if let Some(q) = self.horizontal_rated_flow_m3_s {
            positive("valves.horizontal_rated_flow_lpm", q)?;
        }
        if let Some(q) = self.vertical_rated_flow_m3_s {
            positive("valves.vertical_rated_flow_lpm", q)?;
        }
        positive(
            "gravity_balance.chamber_diameter_mm",
            self.balance_chamber_diameter_m,
        )?;
        positive("gravity_balance.vertical_stroke_mm", self.vertical_stroke_m)?;
        fraction(
            "gravity_balance.pressure_fluctuation",
            self.balance_pressure_fluctuation,
        )?;
        fraction("gravity_balance.precharge_ratio", self.balance_precharge_ratio)?;
        positive(
            "power_supply.horizontal_peak_velocity_m_s",
            self.horizontal_record_peak_velocity_m_s,
        )?;
        positive(
            "power_supply.vertical_peak_velocity_m_s",
            self.vertical_record_peak_velocity_m_s,
        )?;
        if let Some((a, b)) = self.horizontal_flow_areas_m2 {
            positive("power_supply.horizontal_extend_area_cm2", a)?;
            positive("power_supply.horizontal_retract_area_cm2", b)?;
        }
        if let Some(a) = self.vertical_flow_area_m2 {
            positive("power_supply.vertical_area_cm2", a)?;
        }
        non_negative(
            "power_supply.pilot_flow_per_valve_lpm",
            self.pilot_flow_per_valve_m3_s,
        )?;
        positive("power_supply.pump_flow_step_lpm", self.pump_flow_step_m3_s)?;
        if let Some(q) = self.pump_flow_m3_s {
            positive("power_supply.pump_flow_lpm", q)?;
        }
        fraction(
            "power_supply.min_pressure_ratio",
            self.accumulator_min_pressure_ratio,
        )?;
        fraction("power_supply.precharge_ratio", self.accumulator_precharge_ratio)?;
        if !(self.polytropic_index.is_finite() && self.polytropic_index >= 1.0) {
            return Err(invalid(
                "power_supply.polytropic_index",
                "must be at least 1 (isothermal)",
            ));
        }
        positive(
            "power_supply.paper_working_volume_l",
            self.paper_working_volume_m3,
        )?;
        count("power_supply.number_of_tables", self.number_of_tables)?;
        // The balance chambers must hold table + load below the supply pressure.
        let area = std::f64::consts::PI / 4.0 * self.balance_chamber_diameter_m.powi(2);
        let p_max = (self.table_mass_kg + self.max_load_mass_kg) * G
            / (self.vertical_cylinders as f64 * area)
            * (1.0 + self.balance_pressure_fluctuation);
        if p_max >= self.supply_pressure_pa {
            return Err(invalid(
                "gravity_balance.chamber_diameter_mm",
                &format!(
                    "the balance pressure {:.2} MPa (with fluctuation) reaches the supply pressure {:.2} MPa: enlarge the chamber or raise cylinders.supply_pressure_mpa",
                    p_max * 1e-6,
                    self.supply_pressure_pa * 1e-6
                ),
            ));
        }
        Ok(())
    }
}

fn invalid(field: &str, reason: &str) -> DesignError {
    DesignError::InvalidField {
        field: field.to_string(),
        reason: reason.to_string(),
    }
}

impl From<InvalidValue<'_>> for DesignError {
    /// The field and the rule in the spec's wording.
    fn from(e: InvalidValue<'_>) -> Self {
        let reason = match e.rule {
            Rule::Positive => "must be positive and finite".to_string(),
            Rule::NonNegative => "must be zero or positive (and finite)".to_string(),
            Rule::Fraction => format!("must lie strictly between 0 and 1, got {}", e.value),
            _ => e.reason().to_string(),
        };
        invalid(e.field, &reason)
    }
}

/// Most cylinders per direction, vertical cylinders or tables a spec may ask for.
pub const MAX_COUNT: usize = 64;

fn count(field: &str, n: usize) -> Result<(), DesignError> {
    if (1..=MAX_COUNT).contains(&n) {
        Ok(())
    } else {
        Err(invalid(field, &format!("must be from 1 to {MAX_COUNT}, got {n}")))
    }
}

fn bore_rod(field: &str, pair: Option<(f64, f64)>) -> Result<(), DesignError> {
    if let Some((bore, rod)) = pair {
        positive(field, bore)?;
        let rod_field = field.replace("bore", "rod");
        positive(&rod_field, rod)?;
        if rod >= bore {
            return Err(invalid(&rod_field, "the rod must be thinner than the bore"));
        }
    }
    Ok(())
}

/// The TOML file as written: every field optional (default: the paper), units in the names.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecToml {
    #[serde(default)]
    table: TableToml,
    #[serde(default)]
    cylinders: CylindersToml,
    #[serde(default)]
    valves: ValvesToml,
    #[serde(default)]
    gravity_balance: GravityBalanceToml,
    #[serde(default)]
    power_supply: PowerSupplyToml,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableToml {
    table_mass_t: Option<f64>,
    max_load_mass_t: Option<f64>,
    max_displacement_xy_mm: Option<f64>,
    max_displacement_z_mm: Option<f64>,
    max_velocity_m_s: Option<f64>,
    max_acceleration_g: Option<f64>,
    overturning_moment_knm: Option<f64>,
    vertical_actuator_spacing_m: Option<f64>,
    min_frequency_hz: Option<f64>,
    max_frequency_hz: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CylindersToml {
    supply_pressure_mpa: Option<f64>,
    dynamic_force_fraction: Option<f64>,
    horizontal_cylinders_per_direction: Option<usize>,
    vertical_cylinders: Option<usize>,
    target_area_ratio: Option<f64>,
    horizontal_bore_mm: Option<f64>,
    horizontal_rod_mm: Option<f64>,
    vertical_bore_mm: Option<f64>,
    vertical_rod_mm: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ValvesToml {
    rated_pressure_drop_mpa: Option<f64>,
    horizontal_rated_flow_lpm: Option<f64>,
    vertical_rated_flow_lpm: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GravityBalanceToml {
    chamber_diameter_mm: Option<f64>,
    vertical_stroke_mm: Option<f64>,
    pressure_fluctuation: Option<f64>,
    precharge_ratio: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PowerSupplyToml {
    horizontal_peak_velocity_m_s: Option<f64>,
    vertical_peak_velocity_m_s: Option<f64>,
    horizontal_extend_area_cm2: Option<f64>,
    horizontal_retract_area_cm2: Option<f64>,
    vertical_area_cm2: Option<f64>,
    pilot_flow_per_valve_lpm: Option<f64>,
    pump_flow_step_lpm: Option<f64>,
    pump_flow_lpm: Option<f64>,
    min_pressure_ratio: Option<f64>,
    precharge_ratio: Option<f64>,
    polytropic_index: Option<f64>,
    paper_working_volume_l: Option<f64>,
    number_of_tables: Option<usize>,
}

fn pair(a: Option<f64>, b: Option<f64>, default_b: f64) -> Option<(f64, f64)> {
    // A bore given without its rod gets NaN, which validation reports under the rod's name.
    a.map(|a| (a, b.unwrap_or(default_b)))
}

impl SpecToml {
    fn into_spec(self) -> DesignSpec {
        let p = DesignSpec::paper();
        let t = self.table;
        let c = self.cylinders;
        let v = self.valves;
        let g = self.gravity_balance;
        let s = self.power_supply;
        let lpm = crate::units::lpm_to_m3s;
        let cm2 = |a: f64| a * 1e-4;
        DesignSpec {
            table_mass_kg: t.table_mass_t.map_or(p.table_mass_kg, |m| m * 1e3),
            max_load_mass_kg: t.max_load_mass_t.map_or(p.max_load_mass_kg, |m| m * 1e3),
            max_displacement_xy_m: t.max_displacement_xy_mm.map_or(p.max_displacement_xy_m, mm_to_m),
            max_displacement_z_m: t.max_displacement_z_mm.map_or(p.max_displacement_z_m, mm_to_m),
            max_velocity_m_s: t.max_velocity_m_s.unwrap_or(p.max_velocity_m_s),
            max_acceleration_m_s2: t.max_acceleration_g.map_or(p.max_acceleration_m_s2, |a| a * G),
            overturning_moment_nm: t
                .overturning_moment_knm
                .map_or(p.overturning_moment_nm, |m| m * 1e3),
            vertical_actuator_spacing_m: t
                .vertical_actuator_spacing_m
                .unwrap_or(p.vertical_actuator_spacing_m),
            frequency_band_hz: (
                t.min_frequency_hz.unwrap_or(p.frequency_band_hz.0),
                t.max_frequency_hz.unwrap_or(p.frequency_band_hz.1),
            ),
            supply_pressure_pa: c.supply_pressure_mpa.map_or(p.supply_pressure_pa, mpa_to_pa),
            dynamic_force_fraction: c.dynamic_force_fraction.unwrap_or(p.dynamic_force_fraction),
            horizontal_cylinders_per_direction: c
                .horizontal_cylinders_per_direction
                .unwrap_or(p.horizontal_cylinders_per_direction),
            vertical_cylinders: c.vertical_cylinders.unwrap_or(p.vertical_cylinders),
            target_area_ratio: c.target_area_ratio.unwrap_or(p.target_area_ratio),
            horizontal_bore_rod_m: pair(c.horizontal_bore_mm, c.horizontal_rod_mm, f64::NAN)
                .map(|(a, b)| (mm_to_m(a), mm_to_m(b))),
            vertical_bore_rod_m: pair(c.vertical_bore_mm, c.vertical_rod_mm, f64::NAN)
                .map(|(a, b)| (mm_to_m(a), mm_to_m(b))),
            valve_rated_pressure_drop_pa: v
                .rated_pressure_drop_mpa
                .map_or(p.valve_rated_pressure_drop_pa, mpa_to_pa),
            horizontal_rated_flow_m3_s: v.horizontal_rated_flow_lpm.map(lpm),
            vertical_rated_flow_m3_s: v.vertical_rated_flow_lpm.map(lpm),
            balance_chamber_diameter_m: g
                .chamber_diameter_mm
                .map_or(p.balance_chamber_diameter_m, mm_to_m),
            vertical_stroke_m: g.vertical_stroke_mm.map_or(p.vertical_stroke_m, mm_to_m),
            balance_pressure_fluctuation: g.pressure_fluctuation.unwrap_or(p.balance_pressure_fluctuation),
            balance_precharge_ratio: g.precharge_ratio.unwrap_or(p.balance_precharge_ratio),
            horizontal_record_peak_velocity_m_s: s
                .horizontal_peak_velocity_m_s
                .unwrap_or(p.horizontal_record_peak_velocity_m_s),
            vertical_record_peak_velocity_m_s: s
                .vertical_peak_velocity_m_s
                .unwrap_or(p.vertical_record_peak_velocity_m_s),
            horizontal_flow_areas_m2: match (s.horizontal_extend_area_cm2, s.horizontal_retract_area_cm2) {
                (None, None) => None,
                (a, b) => Some((cm2(a.unwrap_or(f64::NAN)), cm2(b.unwrap_or(f64::NAN)))),
            },
            vertical_flow_area_m2: s.vertical_area_cm2.map(cm2),
            pilot_flow_per_valve_m3_s: s
                .pilot_flow_per_valve_lpm
                .map_or(p.pilot_flow_per_valve_m3_s, lpm),
            pump_flow_step_m3_s: s.pump_flow_step_lpm.map_or(p.pump_flow_step_m3_s, lpm),
            pump_flow_m3_s: s.pump_flow_lpm.map(lpm),
            accumulator_min_pressure_ratio: s.min_pressure_ratio.unwrap_or(p.accumulator_min_pressure_ratio),
            accumulator_precharge_ratio: s.precharge_ratio.unwrap_or(p.accumulator_precharge_ratio),
            polytropic_index: s.polytropic_index.unwrap_or(p.polytropic_index),
            paper_working_volume_m3: s
                .paper_working_volume_l
                .map_or(p.paper_working_volume_m3, crate::units::l_to_m3),
            number_of_tables: s.number_of_tables.unwrap_or(p.number_of_tables),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(text: &str) -> String {
        match DesignSpec::from_toml_str(text) {
            Err(DesignError::InvalidField { field, .. }) => field,
            other => panic!("expected a field error, got {other:?}"),
        }
    }

    #[test]
    fn empty_toml_is_the_paper() {
        assert_eq!(DesignSpec::from_toml_str("").unwrap(), DesignSpec::paper());
    }

    #[test]
    fn shipped_example_is_the_paper() {
        let text = include_str!("../../../../examples/design-paper.toml");
        assert_eq!(DesignSpec::from_toml_str(text).unwrap(), DesignSpec::paper());
    }

    #[test]
    fn units_are_converted_at_the_edge() {
        let s = DesignSpec::from_toml_str(
            "[table]\ntable_mass_t = 4\nmax_displacement_xy_mm = 150\n[cylinders]\nsupply_pressure_mpa = 21\n\
             [power_supply]\npump_flow_lpm = 600\n",
        )
        .unwrap();
        assert_eq!(s.table_mass_kg, 4000.0);
        assert!((s.max_displacement_xy_m - 0.15).abs() < 1e-15);
        assert_eq!(s.supply_pressure_pa, 21e6);
        assert!((s.pump_flow_m3_s.unwrap() - 0.01).abs() < 1e-15);
    }

    #[test]
    fn bad_specs_name_the_field() {
        assert_eq!(field_of("[table]\ntable_mass_t = -5"), "table.table_mass_t");
        assert_eq!(
            field_of("[table]\nmax_velocity_m_s = 0"),
            "table.max_velocity_m_s"
        );
        assert_eq!(
            field_of("[gravity_balance]\nvertical_stroke_mm = 0"),
            "gravity_balance.vertical_stroke_mm"
        );
        assert_eq!(
            field_of("[cylinders]\nhorizontal_bore_mm = 140"),
            "cylinders.horizontal_rod_mm"
        );
        assert_eq!(
            field_of("[cylinders]\nvertical_bore_mm = 100\nvertical_rod_mm = 140"),
            "cylinders.vertical_rod_mm"
        );
        // Supply pressure below the gravity-balance load pressure (4.68 MPa * 1.12).
        assert_eq!(
            field_of("[cylinders]\nsupply_pressure_mpa = 5"),
            "gravity_balance.chamber_diameter_mm"
        );
        assert_eq!(
            field_of("[cylinders]\ndynamic_force_fraction = 1.5"),
            "cylinders.dynamic_force_fraction"
        );
        assert_eq!(
            field_of("[table]\nmin_frequency_hz = 60"),
            "table.max_frequency_hz"
        );
    }

    #[test]
    fn unknown_fields_and_wrong_types_are_toml_errors_naming_them() {
        match DesignSpec::from_toml_str("[table]\ntable_mass = 5") {
            Err(DesignError::Toml(msg)) => assert!(msg.contains("table_mass"), "{msg}"),
            other => panic!("{other:?}"),
        }
        match DesignSpec::from_toml_str("[tabel]\n") {
            Err(DesignError::Toml(msg)) => assert!(msg.contains("tabel"), "{msg}"),
            other => panic!("{other:?}"),
        }
        match DesignSpec::from_toml_str("[table]\ntable_mass_t = \"five\"") {
            Err(DesignError::Toml(msg)) => {
                assert!(msg.contains("table_mass_t") || msg.contains("line"), "{msg}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn counts_are_bounded() {
        for text in [
            "[cylinders]\nvertical_cylinders = 99999999999\n",
            "[power_supply]\nnumber_of_tables = 0\n",
        ] {
            let e = DesignSpec::from_toml_str(text).unwrap_err().to_string();
            assert!(e.contains("1 to 64"), "{e}");
        }
    }

    mod properties {
        use proptest::prelude::*;

        use super::super::*;
        use crate::test_support::{mutate, mutation};

        const PAPER: &str = include_str!("../../../../examples/design-paper.toml");

        /// Parse and, for a valid spec, compute the whole design on a short record.
        fn exercise(text: &str) {
            let Ok(spec) = DesignSpec::from_toml_str(text) else {
                return;
            };
            let record =
                crate::signals::record::Record::try_new("r", 0.01, vec![0.0, 0.1, -0.2, 0.05, 0.0]).unwrap();
            let _ = crate::design::DesignReport::compute(&spec, &record);
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(1024))]

            #[test]
            fn arbitrary_text_never_panics(text in "(?s).{0,300}") {
                exercise(&text);
            }

            #[test]
            fn mutated_specs_never_panic(edits in prop::collection::vec(mutation(), 1..6)) {
                exercise(&mutate(PAPER, &edits));
            }
        }
    }
}
