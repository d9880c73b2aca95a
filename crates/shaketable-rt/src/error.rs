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
    #[error(
        "no plant server answered at {addr} within {timeout_ms} ms (a server that requires a link key does not answer a controller without it)"
    )]
    HandshakeTimeout { addr: String, timeout_ms: u128 },
    /// The server answered, but with frames this end must refuse (another protocol version, or
    /// another key).
    #[error("the plant server at {addr} answered, but: {reason}")]
    HandshakeRefused {
        addr: String,
        #[source]
        reason: FrameError,
    },
    /// Too many consecutive steps without a fresh measurement.
    #[error("link lost: {consecutive_stale} consecutive measurements missing")]
    LinkLost { consecutive_stale: u32 },
    /// The operating system's random source failed (session ids come from it).
    #[error("the system random source failed: {0}")]
    Random(String),
    /// The link key could not be used.
    #[error("link key: {0}")]
    Key(#[from] crate::auth::KeyError),
    /// A valve-bench request got no reply.
    #[error("no answer to valve-bench request {request} after {attempts} attempts")]
    BenchLost { request: u64, attempts: u32 },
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
