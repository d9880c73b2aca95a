//! Phase angles in degrees: wrapping one angle to (-180, 180], unwrapping a sequence.

/// `d` wrapped to (-180, 180] degrees.
pub fn wrap_deg(d: f64) -> f64 {
    let w = (d + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

/// A phase sequence in degrees with its 360-degree jumps removed (each step taken as the
/// nearest multiple of 360 away from the previous value), for plots and phase comparisons.
pub fn unwrap_deg(phases: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for p in phases {
        let v = match out.last() {
            Some(&prev) => p - 360.0 * ((p - prev) / 360.0).round(),
            None => p,
        };
        out.push(v);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_lands_in_the_half_open_interval() {
        // Hand values: 190 = -170 + 360, -180 and 540 = 180 (the interval is closed at +180).
        assert_eq!(wrap_deg(190.0), -170.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
        assert_eq!(wrap_deg(540.0), 180.0);
        assert_eq!(wrap_deg(-45.0), -45.0);
    }

    #[test]
    fn unwrapping_removes_the_jumps() {
        // A phase falling through -180 and rising through +180 (hand values).
        assert_eq!(unwrap_deg([-170.0, 170.0, 150.0]), vec![-170.0, -190.0, -210.0]);
        assert_eq!(unwrap_deg([170.0, -170.0, -150.0]), vec![170.0, 190.0, 210.0]);
        assert!(unwrap_deg(std::iter::empty()).is_empty());
    }
}
