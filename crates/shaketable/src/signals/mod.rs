//! Reference signals (sine, band-limited random, step, chirp), earthquake records, and drive
//! generation (record -> playable table displacement).

pub mod chirp;
pub mod drive;
pub mod random;
pub mod record;
pub mod sine;
pub mod step;
pub mod trajectory;

pub use trajectory::{SignalError, Trajectory};
