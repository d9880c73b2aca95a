//! The reaching law of eq 19 (eq 17's form when eps = 0) and its switching function.

/// Switching function of the reaching law.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Switching {
    /// `sign(σ)` as printed (sign(0) = 0).
    Sign,
    /// `sat(σ / width)`, width in units of σ.
    BoundaryLayer { width: f64 },
}

impl Switching {
    fn apply(self, sigma: f64) -> f64 {
        match self {
            Switching::Sign => {
                if sigma > 0.0 {
                    1.0
                } else if sigma < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Switching::BoundaryLayer { width } => (sigma / width).clamp(-1.0, 1.0),
        }
    }
}

/// The two parts of the reaching law's value for one σ (before the `-output_unit` factor).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReachingTerms {
    /// k (1 + eps |σ|^(1/tau)) σ  (or k σ).
    pub exponential: f64,
    /// beta (1 + |σ|^tau / eps) sw(σ)  (or beta sw(σ)).
    pub switching: f64,
}

/// Eq 19 (eps > 0) or eq 17's form (eps = 0) at σ with the constants (k, beta, eps, tau) of one
/// DOF (Table 4's columns k_s, beta_s, c, gamma), returning the terms; the control is
/// `-(exponential + switching)`.
pub fn reaching_terms(
    k: f64,
    beta: f64,
    eps: f64,
    tau: f64,
    switching: Switching,
    sigma: f64,
) -> ReachingTerms {
    let a = sigma.abs();
    let sw = switching.apply(sigma);
    if eps > 0.0 {
        ReachingTerms {
            exponential: k * (1.0 + eps * a.powf(1.0 / tau)) * sigma,
            switching: beta * (1.0 + a.powf(tau) / eps) * sw,
        }
    } else {
        ReachingTerms {
            exponential: k * sigma,
            switching: beta * sw,
        }
    }
}
