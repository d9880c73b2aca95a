//! The paper's identified closed-loop models (eqs 43-44): G_d of table 1 and G_d2 of table 2,
//! expanded from their printed factors (sampled at 1 ms).

use crate::dsp::poly::Poly;
use crate::dsp::tf::DiscreteTf;

fn expand(gain: f64, factors: &[&[f64]]) -> Poly {
    factors
        .iter()
        .fold(Poly::constant(gain), |acc, f| acc.mul(&Poly::new(f.to_vec())))
}

/// G_d of eq 43 (table 1), DC gain 0.995, p = 4.
pub fn g_d() -> DiscreteTf {
    let num = expand(
        1.3052e-3,
        &[
            &[1.0, -0.8966, 0.3641],
            &[1.0, -1.126, 1.366],
            &[1.0, -3.972, 7.417],
        ],
    );
    let den = expand(
        1.0,
        &[
            &[1.0, 0.7426],
            &[1.0, -0.7161],
            &[1.0, -1.856, 0.8684],
            &[1.0, -1.076, 0.6268],
        ],
    );
    DiscreteTf::try_new(num, den, 1e-3).expect("finite printed coefficients")
}

/// G_d2 of eq 43 (table 2) with the printed gain 1.8497e-4 NEGATED: as printed the factor
/// (z - 10.9) makes its DC gain -1.026 (docs/paper-errata.md, "Eq 43"); negated it is +1.026
/// and agrees with G_d below about 30 Hz. p = 3.
pub fn g_d2() -> DiscreteTf {
    let num = expand(
        -1.8497e-4,
        &[
            &[1.0, -10.9],
            &[1.0, 0.5198],
            &[1.0, -1.265, 0.5542],
            &[1.0, 1.681, 1.98],
        ],
    );
    let den = expand(
        1.0,
        &[
            &[1.0, 0.7768],
            &[1.0, -0.7411],
            &[1.0, -1.859, 0.8713],
            &[1.0, -1.079, 0.725],
        ],
    );
    DiscreteTf::try_new(num, den, 1e-3).expect("finite printed coefficients")
}
