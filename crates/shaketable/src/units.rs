//! Unit conversions, used only at the edges (files, reports, CLI flags). Inside: SI.

/// Standard gravity used throughout the paper (g = 9.8 m/s^2, see docs/paper-errata.md, "Conventions").
pub const G: f64 = 9.8;

/// Millimetres to metres.
pub fn mm_to_m(mm: f64) -> f64 {
    mm * 1e-3
}
/// Metres to millimetres.
pub fn m_to_mm(m: f64) -> f64 {
    m * 1e3
}
/// Litres per minute to cubic metres per second.
pub fn lpm_to_m3s(lpm: f64) -> f64 {
    lpm * 1e-3 / 60.0
}
/// Cubic metres per second to litres per minute.
pub fn m3s_to_lpm(q: f64) -> f64 {
    q * 60.0 * 1e3
}
/// Megapascal to pascal.
pub fn mpa_to_pa(mpa: f64) -> f64 {
    mpa * 1e6
}
/// Pascal to megapascal.
pub fn pa_to_mpa(pa: f64) -> f64 {
    pa * 1e-6
}
/// Litres to cubic metres.
pub fn l_to_m3(l: f64) -> f64 {
    l * 1e-3
}
/// Cubic metres to litres.
pub fn m3_to_l(v: f64) -> f64 {
    v * 1e3
}
/// Acceleration in g to m/s^2 (with [`G`] = 9.8 m/s^2).
pub fn g_to_ms2(a: f64) -> f64 {
    a * G
}
/// Acceleration in m/s^2 to g.
pub fn ms2_to_g(a: f64) -> f64 {
    a / G
}
/// Degrees to radians.
pub fn deg_to_rad(d: f64) -> f64 {
    d.to_radians()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flow_conversion_matches_hand_value() {
        // 60 L/min is exactly one litre per second.
        assert!((lpm_to_m3s(60.0) - 1e-3).abs() < 1e-15);
        assert!((m3s_to_lpm(1e-3) - 60.0).abs() < 1e-12);
    }

    #[test]
    fn round_trips_are_identities() {
        for v in [0.0, 1.5, -3.25, 1e6] {
            assert!((m_to_mm(mm_to_m(v)) - v).abs() <= 1e-9 * v.abs().max(1.0));
            assert!((pa_to_mpa(mpa_to_pa(v)) - v).abs() <= 1e-9 * v.abs().max(1.0));
            assert!((m3_to_l(l_to_m3(v)) - v).abs() <= 1e-9 * v.abs().max(1.0));
            assert!((ms2_to_g(g_to_ms2(v)) - v).abs() <= 1e-9 * v.abs().max(1.0));
        }
    }
}
