//! Reference signals (sine, band-limited random, step, chirp) and earthquake records.

pub mod chirp;
pub mod random;
pub mod record;
pub mod sine;
pub mod step;
