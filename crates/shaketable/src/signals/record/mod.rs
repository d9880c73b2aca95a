//! Earthquake records: PEER NGA `.AT2` and plain one/two-column text readers.
//!
//! [`parse_record`] reads the text of a strong-motion acceleration record and detects its layout:
//!
//! | layout | how it is recognised | sample interval from |
//! |---|---|---|
//! | PEER NGA-West2 `.AT2` | a header line `NPTS=   5372, DT=   .0100 SEC,` | the `DT=` field |
//! | old PEER (CRLF, 5 a line) | `NPTS=  7807, DT= .00500 SEC` | the `DT=` field |
//! | one value a line | `NPTS=  8000, DT= .0050` (no `SEC`) | the `DT=` field |
//! | free-text header + `NPTS`/`DT` line + `*** End Data ***` | as above, header of any length | the `DT=` field |
//! | `elcentro.dat` | `#` comment header (`1559 points at equal spacing of 0.02 sec`), 8F10.5 | "spacing of ... sec" |
//! | plain one column | numeric lines only | `dt_override` (required) |
//! | plain two columns | every data line holds `time accel` | the time column (checked uniform) |
//!
//! Values are acceleration in g, as stored in the files. Lines starting with `#` are comments
//! anywhere; a line containing `End Data` ends the data. When the header declares a point count
//! (`NPTS=` or `N points`), the count is checked; surplus values are accepted only when they are
//! all exactly zero (the padding of a fixed-format last line, as `elcentro.dat` carries one extra
//! `0.00000`), and are dropped.
//!
//! Limits: the sample interval must lie in [1e-6, 10] s ([`crate::limits::MIN_DT_S`],
//! [`crate::limits::MAX_DT_S`]), whether from the header, the time column or `dt_override`; a
//! declared count must be a whole number (`NPTS= -5` or a 23-digit count is an error, not a
//! skipped check); a header that declares another quantity (`VELOCITY TIME SERIES`, PEER's
//! `.VT2`, or `DISPLACEMENT`) or another unit than g (`UNITS OF CM/S/S`) is refused. Errors
//! quote at most [`crate::limits::ECHO_CHARS`] characters of a token or a header line, and a
//! record's name is cut at [`MAX_NAME_CHARS`] characters.

mod header;
mod parse;

#[cfg(test)]
mod tests;

pub use parse::parse_record;

use thiserror::Error;

use crate::limits::{MAX_DT_S, MIN_DT_S, dt_in_range, num};
use crate::units::G;

/// Longest record name kept from a header line, in characters.
pub const MAX_NAME_CHARS: usize = 200;

/// An acceleration record sampled at a uniform interval.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Record {
    /// Description taken from the header (or the source name when there is none).
    pub name: String,
    /// Sample interval [s].
    pub dt: f64,
    /// Ground acceleration in g, as stored in the file.
    pub accel_g: Vec<f64>,
}

/// Why a record could not be read. Every variant names the source; those tied to a place name
/// the 1-based line number.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RecordError {
    /// A data token that is not a number.
    #[error("{file}: line {line}: non-numeric value `{token}`")]
    NonNumeric {
        file: String,
        line: usize,
        token: String,
    },
    /// A data value that is NaN or infinite.
    #[error("{file}: line {line}: non-finite value `{token}`")]
    NonFinite {
        file: String,
        line: usize,
        token: String,
    },
    /// The header's declared point count differs from the number of values.
    #[error("{file}: line {line}: header declares NPTS = {declared} but the file holds {found} values")]
    NptsMismatch {
        file: String,
        line: usize,
        declared: usize,
        found: usize,
    },
    /// No sample interval in the header, and none given.
    #[error(
        "{file}: line {line}: no sample interval: the header has no `DT=` (or \"spacing of ... sec\") and none was given"
    )]
    MissingDt { file: String, line: usize },
    /// A sample interval in the file outside [1e-6, 10] s.
    #[error("{file}: line {line}: sample interval {} s is outside {} to {} s", num(*value), num(MIN_DT_S), num(MAX_DT_S))]
    InvalidDt { file: String, line: usize, value: f64 },
    /// A sample interval given by the caller (`--dt`) outside [1e-6, 10] s.
    #[error("{file}: the given sample interval {} s is outside {} to {} s", num(*value), num(MIN_DT_S), num(MAX_DT_S))]
    InvalidGivenDt { file: String, value: f64 },
    /// A declared point count that is not a whole number of samples.
    #[error("{file}: line {line}: the declared point count `{text}` is not a whole number of samples")]
    InvalidNpts { file: String, line: usize, text: String },
    /// A header that declares another quantity or unit than acceleration in g.
    #[error("{file}: line {line}: the header says `{header}`: an acceleration record in g is needed")]
    NotAcceleration {
        file: String,
        line: usize,
        header: String,
    },
    /// A sample given to [`Record::try_new`] that is NaN or infinite.
    #[error("{file}: sample {index} is not finite")]
    NonFiniteSample { file: String, index: usize },
    /// A two-column record whose time column is not uniformly sampled.
    #[error("{file}: line {line}: uneven time step: {found} s where the record's mean step is {expected} s")]
    UnevenTime {
        file: String,
        line: usize,
        expected: f64,
        found: f64,
    },
    /// A two-column record whose time step disagrees with the given sample interval.
    #[error("{file}: line {line}: time column steps {from_file} s but dt = {given} s was given")]
    DtConflict {
        file: String,
        line: usize,
        from_file: f64,
        given: f64,
    },
    /// No data at all.
    #[error("{file}: no acceleration values found")]
    Empty { file: String },
}

impl Record {
    /// A record from its parts, checking the interval and the values.
    pub fn try_new(name: impl Into<String>, dt: f64, accel_g: Vec<f64>) -> Result<Self, RecordError> {
        let name = name.into();
        if !dt_in_range(dt) {
            return Err(RecordError::InvalidGivenDt {
                file: name,
                value: dt,
            });
        }
        if accel_g.is_empty() {
            return Err(RecordError::Empty { file: name });
        }
        if let Some(index) = accel_g.iter().position(|a| !a.is_finite()) {
            return Err(RecordError::NonFiniteSample { file: name, index });
        }
        Ok(Self { name, dt, accel_g })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.accel_g.len()
    }

    /// True when the record holds no sample (never, for a parsed record).
    pub fn is_empty(&self) -> bool {
        self.accel_g.is_empty()
    }

    /// Acceleration in m/s^2 (a_g * g, g = 9.8 m/s^2 from [`crate::units::G`]).
    pub fn accel_ms2(&self) -> Vec<f64> {
        self.accel_g.iter().map(|a| a * G).collect()
    }

    /// Sample times t_k = k dt [s].
    pub fn times(&self) -> Vec<f64> {
        (0..self.accel_g.len()).map(|k| k as f64 * self.dt).collect()
    }

    /// Duration (N - 1) dt [s]: the time of the last sample.
    pub fn duration(&self) -> f64 {
        self.accel_g.len().saturating_sub(1) as f64 * self.dt
    }

    /// Peak ground acceleration max |a| [g].
    pub fn pga_g(&self) -> f64 {
        self.accel_g.iter().fold(0.0, |m, a| m.max(a.abs()))
    }
}
