//! Errors of the real-time crate.

use crate::protocol::FrameError;

/// Error from the loop, the link, the plant server or the network plant.
#[derive(Debug, thiserror::Error)]
pub enum RtError {
    /// A configuration field is invalid.
    #[error("invalid configuration `{field}`: {reason}")]
    Config { field: &'static str, reason: String },
    /// A socket operation failed.
    #[error("{context}: {source}")]
    Io {
        context: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A frame could not be encoded (decode errors are counted, not returned).
    #[error("frame: {0}")]
    Frame(#[from] FrameError),
    /// Slices or a peer disagree on the number of tables.
    #[error("{what} has {got} tables, expected {expected}")]
    TableCount {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    /// No answer to `Hello` within the handshake timeout.
    #[error("no plant server answered at {addr} within {timeout_ms} ms")]
    HandshakeTimeout { addr: String, timeout_ms: u128 },
    /// Too many consecutive steps without a fresh measurement.
    #[error("link lost: {consecutive_stale} consecutive measurements missing")]
    LinkLost { consecutive_stale: u32 },
    /// The remote plant reported an error on this step (status bit PLANT_ERROR).
    #[error("remote plant failed on step {sequence}")]
    RemotePlant { sequence: u64 },
}

impl RtError {
    /// Wrap an I/O error with what was being done.
    pub fn io(context: &'static str) -> impl FnOnce(std::io::Error) -> Self {
        move |source| Self::Io { context, source }
    }
}
