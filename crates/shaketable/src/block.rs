//! Core traits: discrete-time blocks and plants.
//!
//! ```text
//!   u ──► [ Block: state x_k, parameters fixed at build ] ──► y
//!   cmd ─► [ Plant: continuous model, fixed-step sub-steps in one period ] ─► measurement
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

/// A plant advanced by one controller period per call.
///
/// The simulated plant and the network plant (hardware in the loop, `shaketable-rt`) expose the
/// same interface, so one controller drives either. Commands and measurements are passed as
/// slices of per-table values (one element per table) so the caller owns the buffers and no
/// allocation happens per step.
pub trait Plant {
    /// Commands to one table for one period.
    type Command;
    /// What one table's sensors report at the end of one period.
    type Measurement;
    /// Error from a step (a network plant can lose its link; a simulated one reports NaN state).
    type Error: std::error::Error + Send + Sync + 'static;

    /// Number of tables.
    fn num_tables(&self) -> usize;
    /// Controller period in seconds.
    fn period(&self) -> f64;
    /// Apply `commands` (one per table) for one period and write the measurements (one per table).
    fn step(
        &mut self,
        commands: &[Self::Command],
        measurements: &mut [Self::Measurement],
    ) -> Result<(), Self::Error>;
}
