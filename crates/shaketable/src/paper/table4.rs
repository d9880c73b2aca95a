//! Table 4: the reaching-law gains of the paper's synchronization controllers, as printed
//! (symbol mapping to eq 19 in `control::sync` and docs/paper-errata.md, "Eqs 17-19").

use crate::control::sync::{SyncGains, SyncLaw, SyncParams};

/// Table 4, traditional SMC: (k_s, beta_s, c, gamma).
pub const PAPER_SMC: SyncGains = SyncGains {
    law: SyncLaw::Smc,
    k: Some(6.4),
    beta: Some(0.95),
    eps: Some(0.0),
    tau: Some(0.0),
    ..SyncGains::EMPTY
};
/// Table 4, ASMC: (k_s, beta_s, c, gamma).
pub const PAPER_ASMC: SyncGains = SyncGains {
    law: SyncLaw::Asmc,
    k: Some(8.6),
    beta: Some(1.2),
    eps: Some(4.0),
    tau: Some(0.6),
    ..SyncGains::EMPTY
};

/// The law's parameters with a row of Table 4 on every DOF, our defaults for the rest.
fn table_4(row: &SyncGains) -> SyncParams {
    let v = |x: Option<f64>| x.unwrap_or(0.0);
    SyncParams::from_reaching(v(row.k), v(row.beta), v(row.eps), v(row.tau))
}

impl SyncParams {
    /// Table 4's traditional SMC ([`PAPER_SMC`]).
    pub fn paper_smc() -> Self {
        table_4(&PAPER_SMC)
    }

    /// Table 4's ASMC ([`PAPER_ASMC`]).
    pub fn paper_asmc() -> Self {
        table_4(&PAPER_ASMC)
    }
}
