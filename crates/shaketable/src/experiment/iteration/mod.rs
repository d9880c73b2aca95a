//! Offline drive iteration: the tables are driven until they reproduce the target motion.
//!
//! A shaking table under its displacement loop does not reproduce its reference: the loop's
//! closed-loop frequency response `H(f)` (gain and lag rising with frequency, oil-column
//! resonance, specimen) shapes what the table does, and two tables of different real valve
//! flow gains do it differently (the sync error). The drive is therefore iterated offline:
//!
//! ```text
//!   d_{k+1} = d_k + alpha W(f) H_reg^-1(f) (r - y_k)          (per frequency, per axis)
//! ```
//!
//! with `r` the target (the reference's motion, the same on every table), `y_k` what the
//! tables did with the drive `d_k`, `alpha` the relaxation and `W` the coherence weight. Two
//! tables are iterated in common and differential coordinates, `c = (q_1 + q_2) / 2` and
//! `delta = (q_1 - q_2) / 2`, so that the tracking error (common) and the sync error
//! (differential) fall together: `H` is the 2 x 2 matrix from `(d_c, d_delta)` to
//! `(y_c, y_delta)` per frequency, measured with a common (both tables the same) and a
//! differential (opposite) excitation.
//!
//! **FRF** ([`measure_frf`]): a periodic multisine of `N` samples per period (lines `k / (N T)`
//! between `f_min` and `f_max`, amplitude `~ 1/f`, i.e. flat velocity, Schroeder phases
//! `phi_k = -pi k (k - 1) / K`), played faded in over one period, one period left for the
//! transient, `P` measured periods and a fade-out period, on one axis at a time. The measured
//! periods hold an integer number of periods of every line, so their DFT has no leakage:
//! `H(f_k) = mean_p Y_p(f_k) / U(f_k)` (rectangular window), and the coherence of each output,
//! with an input that is the same in every period, is
//! `gamma^2(f_k) = |sum_p Y_p|^2 / (P sum_p |Y_p|^2)` (1 without noise; the H1 coherence of
//! [`crate::analysis::frf`] with identical input segments). The excitation is at a reduced
//! level: its peak displacement and acceleration are at most `frf_level` times the target's; the
//! differential excitation is also held to a quarter of the interlock's sync-error limit.
//!
//! **Update** ([`drive_update`]): the error of each table on the axis is taken to common and
//! differential coordinates and transformed (real FFT, zero-padded to a power of two); at every
//! bin `H` is interpolated between the measured lines (the first line's value below it, no
//! update above the last line nor at DC) and inverted regularised:
//! `H_reg^-1 = (H^H H + mu I)^-1 H^H`, `mu = 1 / (4 g_max^2)`, whose gain along each singular
//! direction, `sigma / (sigma^2 + mu)`, is at most `g_max` (bounded where `|H|` is small) and
//! within `mu / sigma^2` of `1 / sigma` where it is not. `W = min_j gamma_j^2` where every
//! coherence is at least `min_coherence`, 0 elsewhere. For a linear plant whose `H` is measured
//! exactly the error at each bin falls by `|1 - alpha W sigma^2 / (sigma^2 + mu)|` per
//! iteration (tested).
//!
//! **Levels** ([`iterate`]): iteration 0 plays the target itself at the first level; the drive
//! is iterated at that level, scaled by the ratio of the levels, iterated again at the next,
//! until every table and axis passes the acceptance ([`Acceptance`]) or the iterations per
//! level are spent. Every drive is checked against the table's limits
//! ([`crate::experiment::drive_check`]) before it is played.

mod acceptance;
mod drive;
mod frf;
mod levels;
mod multisine;
mod update;

#[cfg(test)]
mod tests;

pub use acceptance::{
    Acceptance, AxisMetrics, AxisSpectra, IterationMetrics, SyncMetrics, TargetKind, acceleration_of, assess,
    assess_against,
};
pub use drive::{TableDrives, TableOffsets, play_drives};
pub use frf::{AxisFrf, measure_frf};
pub use levels::{IterateParams, IterationOutcome, PlayedDrive, SyncFloor, iterate};
pub use multisine::{Multisine, MultisineParams, periodic_frf};
pub use update::{UpdateParams, drive_update, regularised_inverse};

use crate::analysis::AnalysisError;

use super::drive_check::DriveLimitError;
use super::runner::RunError;

/// Errors of the drive iteration.
#[derive(Debug, thiserror::Error)]
pub enum IterationError {
    /// A parameter out of range, or a rig the iteration cannot drive.
    #[error("drive iteration: {0}")]
    Invalid(String),
    /// A test could not be played.
    #[error("{what}: {source}")]
    Run {
        what: String,
        #[source]
        source: RunError,
    },
    /// The interlock tripped during a test.
    #[error("{what}: the interlock tripped ({trip})")]
    Tripped { what: String, trip: String },
    /// A drive exceeds the table's limits.
    #[error("{what}: table {table}: {source}")]
    Limits {
        what: String,
        table: usize,
        #[source]
        source: DriveLimitError,
    },
    /// A metric could not be formed.
    #[error("acceptance: {0}")]
    Analysis(#[from] AnalysisError),
}

fn invalid(reason: impl Into<String>) -> IterationError {
    IterationError::Invalid(reason.into())
}
