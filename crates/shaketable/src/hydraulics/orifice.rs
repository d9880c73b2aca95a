//! Square-root (turbulent) orifice flow, regularised near zero pressure drop.

/// `Δp / sqrt(|Δp| + p_t)`: equals `sign(Δp) sqrt(|Δp|)` for `|Δp| >> p_t` and is linear
/// (laminar) with slope `1/sqrt(p_t)` near zero.
///
/// Orifice flow `Q = K x sqrt(Δp)` has an infinite slope `dQ/dΔp` at `Δp = 0`, which makes the
/// chamber-pressure equation arbitrarily stiff when a chamber approaches supply or return at full
/// opening. Real orifices turn laminar at small drops; `p_t` is that transition (see
/// `docs/plant.md` for the value and how it bounds the stiffest eigenvalue).
#[inline]
pub fn regularised_sqrt(dp: f64, p_transition: f64) -> f64 {
    dp / (dp.abs() + p_transition).sqrt()
}

/// Per-land orifice gain `K` (m^3/s per unit opening per sqrt(Pa)) from the rated flow at the
/// rated valve pressure drop. The rated drop is the total over the two metering lands
/// (ISO 10770-1), so one land sees half of it: `Q_r = K sqrt(Δp_r / 2)`.
pub fn land_gain(rated_flow: f64, rated_pressure_drop: f64) -> f64 {
    rated_flow / (0.5 * rated_pressure_drop).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regularised_sqrt_approaches_the_square_root_law_far_from_zero() {
        // For Δp = 1e4 p_t the relative deviation is ~ p_t/(2Δp) = 5e-5.
        let v = regularised_sqrt(1e7, 1e3);
        assert!((v / 1e7f64.sqrt() - 1.0).abs() < 1e-4);
        assert!((regularised_sqrt(-1e7, 1e3) + v).abs() < 1e-12);
    }

    #[test]
    fn land_gain_passes_rated_flow_at_half_the_rated_drop() {
        let k = land_gain(400e-3 / 60.0, 7e6);
        assert!((k * 3.5e6f64.sqrt() - 400e-3 / 60.0).abs() < 1e-15);
    }
}
