//! The plant as a controller sees it: one controller period per call, whatever is behind it (the
//! simulation in this process, or a table behind the UDP I/O link).
//!
//! ```text
//!   cmd ─► [ Plant: one controller period ] ─► measurement
//! ```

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
