//! Health flags of the I/O link and of the real-time loop, read by the interlock every tick
//! (all zero for a plant in the same process run offline).

/// Health of the I/O link this tick (from the network plant; all zero offline).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkFlags {
    /// Number of consecutive ticks whose measurement did not arrive in time (0 when fresh).
    pub consecutive_stale: u32,
    /// Total number of measurement frames that arrived after their deadline, since the start.
    pub late_frames: u64,
}

/// Health of the real-time loop this tick (all zero offline).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TimingFlags {
    /// Number of consecutive ticks whose computation ran past the next deadline.
    pub consecutive_overruns: u32,
}
