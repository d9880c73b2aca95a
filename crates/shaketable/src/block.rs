//! The discrete-time block trait (the plant's side of the I/O contract is [`crate::io::Plant`]).
//!
//! ```text
//!   u ──► [ Block: state x_k, parameters fixed at build ] ──► y
//! ```

/// Discrete-time block at a sample period fixed when it is built.
///
/// `step` must never panic and never allocate; `reset` returns the state to its initial value
/// and keeps the parameters.
pub trait Block {
    type Input;
    type Output;
    /// Advance one sample.
    fn step(&mut self, u: Self::Input) -> Self::Output;
    /// State back to initial, parameters kept.
    fn reset(&mut self);
}
