//! Table 4: the reaching-law gains of the paper's synchronization controllers, as printed
//! (symbol mapping to eq 19 in `control::sync` and docs/paper-errata.md, "Eqs 17-19").

use crate::control::sync::ReachingGains;

/// Table 4, traditional SMC: (k_s, beta_s, c, gamma).
pub const PAPER_SMC: ReachingGains = ReachingGains {
    k: 6.4,
    beta: 0.95,
    eps: 0.0,
    tau: 0.0,
};
/// Table 4, ASMC: (k_s, beta_s, c, gamma).
pub const PAPER_ASMC: ReachingGains = ReachingGains {
    k: 8.6,
    beta: 1.2,
    eps: 4.0,
    tau: 0.6,
};
