//! Standard series the design picks from: cylinder bores (ISO 3320), piston rods (ISO 3321),
//! servo-valve rated flows and accumulator sizes (Renard R5 preferred numbers, ISO 3).

/// ISO 3320 cylinder bores [mm].
pub const ISO_3320_BORES_MM: [f64; 25] = [
    8.0, 10.0, 12.0, 16.0, 20.0, 25.0, 32.0, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 140.0, 160.0, 180.0,
    200.0, 220.0, 250.0, 280.0, 320.0, 360.0, 400.0, 450.0, 500.0,
];

/// ISO 3321 piston-rod diameters [mm].
pub const ISO_3321_RODS_MM: [f64; 35] = [
    4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 25.0, 28.0, 32.0, 36.0, 40.0, 45.0, 50.0,
    56.0, 63.0, 70.0, 80.0, 90.0, 100.0, 110.0, 125.0, 140.0, 160.0, 180.0, 200.0, 220.0, 250.0, 280.0,
    320.0, 360.0,
];

/// Renard R5 mantissas (ISO 3 preferred numbers, rounded): 1, 1.6, 2.5, 4, 6.3.
pub const R5_MANTISSAS: [f64; 5] = [1.0, 1.6, 2.5, 4.0, 6.3];

/// The R5 value nearest to `x > 0` on a logarithmic scale (e.g. 462 -> 400, 226 -> 250).
pub fn r5_nearest(x: f64) -> f64 {
    let candidates = r5_bracket(x);
    if (x / candidates.0).ln().abs() <= (candidates.1 / x).ln().abs() {
        candidates.0
    } else {
        candidates.1
    }
}

/// The smallest R5 value at or above `x > 0` (e.g. 8.63 -> 10).
pub fn r5_ceil(x: f64) -> f64 {
    let (lo, hi) = r5_bracket(x);
    if (lo - x).abs() <= 1e-9 * x { lo } else { hi }
}

/// The R5 value after `x` (x itself an R5 value, e.g. 400 -> 630).
pub fn r5_next(x: f64) -> f64 {
    r5_ceil(x * 1.0001 * 1.25)
}

/// The R5 values `lo <= x < hi` bracketing `x`.
fn r5_bracket(x: f64) -> (f64, f64) {
    let decade = 10f64.powf(x.log10().floor());
    let mut values: Vec<f64> = Vec::with_capacity(11);
    for scale in [decade / 10.0, decade, decade * 10.0] {
        values.extend(R5_MANTISSAS.iter().map(|m| m * scale));
    }
    let mut lo = values[0];
    let mut hi = values[values.len() - 1];
    for pair in values.windows(2) {
        if pair[0] <= x * (1.0 + 1e-12) && x < pair[1] {
            lo = pair[0];
            hi = pair[1];
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r5_rounding_picks_the_papers_valves_and_accumulator() {
        // Paper section 2.3: 462 L/min -> 400 L/min valve; vertical 226 L/min -> 250 L/min.
        assert_eq!(r5_nearest(462.0), 400.0);
        assert_eq!(r5_nearest(226.2), 250.0);
        // Section 2.4: 8.63 L -> the 10 L accumulator chosen.
        assert_eq!(r5_ceil(8.63), 10.0);
        assert_eq!(r5_ceil(400.0), 400.0);
        assert_eq!(r5_next(400.0), 630.0);
        assert_eq!(r5_next(630.0), 1000.0);
        assert!((r5_ceil(0.05) - 0.063).abs() < 1e-12);
    }
}
