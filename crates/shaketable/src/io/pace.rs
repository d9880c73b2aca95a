//! The pace of a controller's periods: who calls the tick, and when. A procedure's rig calls
//! its controller through a [`Pacer`]: as fast as the plant answers ([`Unpaced`]: in-process,
//! or a simulated plant server in lockstep), or on the real-time loop of `shaketable-rt`.

use std::ops::ControlFlow;

use super::TimingFlags;

/// Calls `tick` once per controller period, with the loop's timing health, until it breaks.
pub trait Pacer: Send {
    /// Run the loop. An error is the pacer's own (e.g. the real-time loop could not start).
    fn pace(&mut self, tick: &mut dyn FnMut(TimingFlags) -> ControlFlow<()>) -> Result<(), String>;
}

/// No pace: each period starts when the plant answered the previous one.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unpaced;

impl Pacer for Unpaced {
    fn pace(&mut self, tick: &mut dyn FnMut(TimingFlags) -> ControlFlow<()>) -> Result<(), String> {
        while tick(TimingFlags::default()).is_continue() {}
        Ok(())
    }
}
