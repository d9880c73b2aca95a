//! Cylinder sizing, eqs (1)-(3): maximum dynamic force, required effective area, the chosen
//! standard bore/rod (ISO 3320/3321) and the resulting static and dynamic forces.

use serde::Serialize;

use super::error::DesignError;
use super::spec::DesignSpec;
use super::standard::{ISO_3320_BORES_MM, ISO_3321_RODS_MM};
use crate::units::mm_to_m;

/// Which cylinder: horizontal single-rod (asymmetric) or vertical double-rod (symmetric).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CylinderKind {
    /// Horizontal, single rod: pushes with the full bore, pulls with the annulus.
    HorizontalSingleRod,
    /// Vertical, double rod: annulus both ways.
    VerticalDoubleRod,
}

/// A sized cylinder: eqs (1)-(3) and the forces of the chosen standard bore/rod.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CylinderDesign {
    /// Horizontal or vertical.
    pub kind: CylinderKind,
    /// Maximum dynamic force per cylinder [N], eq. (1) or (3).
    pub max_dynamic_force_n: f64,
    /// Effective area needed so the dynamic force is the given fraction of the static force,
    /// A = F / (fraction * Ps) [m^2], eq. (2).
    pub required_area_m2: f64,
    /// Chosen bore [m].
    pub bore_m: f64,
    /// Chosen rod [m].
    pub rod_m: f64,
    /// Full bore area pi/4 D^2 [m^2].
    pub bore_area_m2: f64,
    /// Annulus area pi/4 (D^2 - d^2) [m^2].
    pub annulus_area_m2: f64,
    /// Area ratio phi of the extend and retract chambers (1 for the double-rod cylinder).
    pub area_ratio: f64,
    /// Ps times the push area [N].
    pub static_push_n: f64,
    /// Ps times the pull area [N].
    pub static_pull_n: f64,
    /// Dynamic fraction of the static push [N].
    pub dynamic_push_n: f64,
    /// Dynamic fraction of the static pull [N].
    pub dynamic_pull_n: f64,
    /// True when bore and rod came from the spec rather than from the series.
    pub bore_rod_from_spec: bool,
}

impl CylinderDesign {
    /// Push-side (extend) area [m^2].
    pub fn push_area_m2(&self) -> f64 {
        match self.kind {
            CylinderKind::HorizontalSingleRod => self.bore_area_m2,
            CylinderKind::VerticalDoubleRod => self.annulus_area_m2,
        }
    }
    /// Pull-side (retract) area [m^2].
    pub fn pull_area_m2(&self) -> f64 {
        self.annulus_area_m2
    }
    /// The smaller of the two areas, the one the required area is checked against [m^2].
    pub fn effective_area_m2(&self) -> f64 {
        self.push_area_m2().min(self.pull_area_m2())
    }
}

/// Eq. (1): F_xy = (m0/n + m/n) a with n horizontal cylinders per direction (n = 2).
pub fn horizontal_max_force(spec: &DesignSpec) -> f64 {
    let n = spec.horizontal_cylinders_per_direction as f64;
    (spec.table_mass_kg / n + spec.max_load_mass_kg / n) * spec.max_acceleration_m_s2
}

/// Eq. (3), with the lever arm read as D2/2: F_z = (m0/4 + m/4) a + M / (2 D2).
///
/// As printed, M/(4 D2) gives 0.977e5 N, not the printed 1.22e5 N. Four actuators at +-D2/2 carry
/// an overturning moment M with two pairs, each pair at lever arm D2: each actuator takes
/// M / (2 D2), which gives 73 500 + 48 387 = 121 887 N, the printed value (docs/paper-errata.md,
/// "Eq 3"). Gravity is excluded: the gravity-balance chambers carry it.
pub fn vertical_max_force(spec: &DesignSpec) -> f64 {
    let n = spec.vertical_cylinders as f64;
    let inertial = (spec.table_mass_kg / n + spec.max_load_mass_kg / n) * spec.max_acceleration_m_s2;
    // Moment shared by n/2 pairs of actuators, each pair at lever arm D2: M / ((n/2) D2).
    inertial + spec.overturning_moment_nm / (n / 2.0 * spec.vertical_actuator_spacing_m)
}

/// Eq. (2): A = F / (fraction * Ps), i.e. 5F/(4 Ps) at 80 %.
pub fn required_area(force_n: f64, spec: &DesignSpec) -> f64 {
    force_n / (spec.dynamic_force_fraction * spec.supply_pressure_pa)
}

fn circle_area(d: f64) -> f64 {
    std::f64::consts::PI / 4.0 * d * d
}

/// The smallest ISO 3320 bore whose ISO 3321 rod closest (in log) to the target area ratio
/// phi = A_bore / A_annulus leaves an annulus of at least `required_area_m2`. With phi = 2 this
/// gives the paper's 140/100 mm for both cylinders (125/90 mm leaves only 59.1 cm^2).
pub fn choose_bore_rod(required_area_m2: f64, target_area_ratio: f64) -> Option<(f64, f64)> {
    for bore_mm in ISO_3320_BORES_MM {
        let bore = mm_to_m(bore_mm);
        let rod = ISO_3321_RODS_MM
            .iter()
            .map(|&r| mm_to_m(r))
            .filter(|&r| r < bore)
            .min_by(|&a, &b| {
                let da = (area_ratio(bore, a) / target_area_ratio).ln().abs();
                let db = (area_ratio(bore, b) / target_area_ratio).ln().abs();
                da.total_cmp(&db)
            })?;
        if circle_area(bore) - circle_area(rod) >= required_area_m2 {
            return Some((bore, rod));
        }
    }
    None
}

fn area_ratio(bore: f64, rod: f64) -> f64 {
    circle_area(bore) / (circle_area(bore) - circle_area(rod))
}

/// Size one cylinder: eqs (1)/(3) and (2), then the standard bore/rod and its forces.
pub fn design_cylinder(spec: &DesignSpec, kind: CylinderKind) -> Result<CylinderDesign, DesignError> {
    let (force, fixed, field) = match kind {
        CylinderKind::HorizontalSingleRod => (
            horizontal_max_force(spec),
            spec.horizontal_bore_rod_m,
            "cylinders.horizontal_bore_mm",
        ),
        CylinderKind::VerticalDoubleRod => (
            vertical_max_force(spec),
            spec.vertical_bore_rod_m,
            "cylinders.vertical_bore_mm",
        ),
    };
    let required = required_area(force, spec);
    let (bore, rod) = match fixed {
        Some(pair) => pair,
        None => choose_bore_rod(required, spec.target_area_ratio).ok_or_else(|| DesignError::InvalidField {
            field: field.to_string(),
            reason: format!(
                "no ISO 3320 bore up to 500 mm gives the required {:.1} cm^2: raise cylinders.supply_pressure_mpa or add cylinders",
                required * 1e4
            ),
        })?,
    };
    let bore_area = circle_area(bore);
    let annulus = bore_area - circle_area(rod);
    let (push_area, pull_area, ratio) = match kind {
        CylinderKind::HorizontalSingleRod => (bore_area, annulus, bore_area / annulus),
        CylinderKind::VerticalDoubleRod => (annulus, annulus, 1.0),
    };
    let effective = push_area.min(pull_area);
    if force >= spec.supply_pressure_pa * effective {
        return Err(DesignError::InvalidField {
            field: "cylinders.supply_pressure_mpa".to_string(),
            reason: format!(
                "the load pressure {:.2} MPa of {:.0} N on {:.1} cm^2 reaches the supply pressure",
                force / effective * 1e-6,
                force,
                effective * 1e4
            ),
        });
    }
    let static_push = spec.supply_pressure_pa * push_area;
    let static_pull = spec.supply_pressure_pa * pull_area;
    Ok(CylinderDesign {
        kind,
        max_dynamic_force_n: force,
        required_area_m2: required,
        bore_m: bore,
        rod_m: rod,
        bore_area_m2: bore_area,
        annulus_area_m2: annulus,
        area_ratio: ratio,
        static_push_n: static_push,
        static_pull_n: static_pull,
        dynamic_push_n: spec.dynamic_force_fraction * static_push,
        dynamic_pull_n: spec.dynamic_force_fraction * static_pull,
        bore_rod_from_spec: fixed.is_some(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn horizontal_cylinder_reproduces_eqs_1_2_and_the_papers_forces() {
        let c = design_cylinder(&DesignSpec::paper(), CylinderKind::HorizontalSingleRod).unwrap();
        // Eq. (1): (2.5 t + 5 t) * 2 * 9.8 = 147 000 N (paper 1.47e5 N).
        assert!(rel(c.max_dynamic_force_n, 147_000.0) < 1e-12);
        // Eq. (2): 5 F / (4 * 25 MPa) = 73.5 cm^2.
        assert!(rel(c.required_area_m2, 73.5e-4) < 1e-12);
        // Section 2.2: 140/100 mm; areas 153.94 / 75.40 cm^2 (pi/4 D^2 by hand).
        assert_eq!((c.bore_m, c.rod_m), (0.14, 0.1));
        assert!(rel(c.bore_area_m2, 153.94e-4) < 1e-4);
        assert!(rel(c.annulus_area_m2, 75.40e-4) < 1e-4);
        // Paper: 384 kN / 188.5 kN static, 307 kN / 150.8 kN dynamic (within 1 %).
        assert!(rel(c.static_push_n, 384e3) < 0.01, "{}", c.static_push_n);
        assert!(rel(c.static_pull_n, 188.5e3) < 0.01);
        assert!(rel(c.dynamic_push_n, 307e3) < 0.01);
        assert!(rel(c.dynamic_pull_n, 150.8e3) < 0.01);
    }

    #[test]
    fn vertical_cylinder_uses_the_d2_over_2_lever_arm_of_the_printed_value() {
        let c = design_cylinder(&DesignSpec::paper(), CylinderKind::VerticalDoubleRod).unwrap();
        // Eq. (3) with M/(2 D2): 73 500 + 150 000 / 3.1 = 121 887 N (paper 1.22e5 N, docs/paper-errata.md).
        assert!(rel(c.max_dynamic_force_n, 121_887.1) < 1e-5);
        // The printed M/(4 D2) would give 73 500 + 24 194 = 97 694 N, not 1.22e5.
        assert!(rel(c.max_dynamic_force_n, 97_694.0) > 0.2);
        assert_eq!((c.bore_m, c.rod_m), (0.14, 0.1));
        // Paper: 188.5 kN static, 150.8 kN dynamic, both directions.
        assert!(rel(c.static_push_n, 188.5e3) < 0.01 && rel(c.static_pull_n, 188.5e3) < 0.01);
        assert!(rel(c.dynamic_push_n, 150.8e3) < 0.01);
    }

    #[test]
    fn series_choice_skips_bores_whose_annulus_is_too_small() {
        // 125/90 leaves pi/4 (0.125^2 - 0.09^2) = 59.10 cm^2: enough for 59 cm^2, not for 60.
        assert_eq!(choose_bore_rod(59.0e-4, 2.0), Some((0.125, 0.09)));
        assert_eq!(choose_bore_rod(60.0e-4, 2.0), Some((0.14, 0.1)));
        assert_eq!(choose_bore_rod(10.0, 2.0), None);
    }

    #[test]
    fn a_fixed_bore_too_small_for_the_load_is_an_error_naming_the_pressure() {
        let mut spec = DesignSpec::paper();
        spec.horizontal_bore_rod_m = Some((0.063, 0.045));
        let err = design_cylinder(&spec, CylinderKind::HorizontalSingleRod).unwrap_err();
        assert!(err.to_string().contains("cylinders.supply_pressure_mpa"), "{err}");
    }
}
