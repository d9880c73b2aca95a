//! System identification: ARX models (eq 20), recursive least squares (eqs 21-23), batch least squares.
//!
//! Reading of the paper (docs/paper-errata.md, "Eqs 20-23"): the regressor of eq 21 is
//! `phi(t) = [-y(t-1), ..., -y(t-na), u(t-d), ..., u(t-d-nb+1)]` (the minus printed on the last
//! input term is spurious), and eq 21 is `y(t) = phi(t)^T theta + xi(t)` (the transpose is missing).
//! `nb` counts the b coefficients (`m + 1` in the paper's notation, MATLAB's `nb`).
//!
//! Both estimators can fix the model's DC gain `B(1) / A(1) = g` (a closed position loop with
//! integral action settles where it is told: g = 1): exactly, as an equality-constrained least
//! squares ([`batch_least_squares_dc`], [`Rls::model_with_dc_gain`]).

pub mod arx;
pub mod batch;
pub mod fit;
pub mod rls;

pub use arx::{ArxError, ArxModel, ArxOrders};
pub use batch::{MAX_DC_GAIN, batch_least_squares, batch_least_squares_dc, dc_gain_constraint};
pub use fit::{fit_percent, rms};
pub use rls::{CovarianceReset, Rls, RlsParams};
