//! Digital signal processing core: polynomials and roots, discrete transfer functions,
//! continuous-to-discrete conversion, and filters.

pub mod c2d;
pub mod filter;
pub mod nelder_mead;
pub mod poly;
pub mod resample;
pub mod tf;

pub use c2d::ContinuousTf;
pub use poly::Poly;
pub use tf::{DiscreteTf, TfError, TfFilter, Zpk};
