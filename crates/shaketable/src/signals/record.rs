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

use thiserror::Error;

use crate::limits::{MAX_DT_S, MIN_DT_S, clip, dt_in_range, num};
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

/// What the header told us.
#[derive(Debug, Default)]
struct Header {
    name: Option<String>,
    npts: Option<(usize, usize)>,
    dt: Option<(f64, usize)>,
    /// The first header problem met (a bad count, another quantity): reported once the data
    /// is known to follow.
    problem: Option<RecordError>,
}

/// A data line: its 1-based number and its values.
struct DataLine {
    line: usize,
    values: Vec<f64>,
}

/// Read an acceleration record (values in g) from `text`; `source` names it in errors and is the
/// fallback name. `dt_override` replaces the header's interval (and is required when the file
/// has none, e.g. a plain one-column file). See the module doc for the layouts recognised.
pub fn parse_record(text: &str, source: &str, dt_override: Option<f64>) -> Result<Record, RecordError> {
    let file = || source.to_string();
    if let Some(dt) = dt_override
        && !dt_in_range(dt)
    {
        return Err(RecordError::InvalidGivenDt {
            file: file(),
            value: dt,
        });
    }

    let mut header = Header::default();
    let mut data: Vec<DataLine> = Vec::new();
    // Once a `NPTS=` line is seen, everything after it is data (PEER layout).
    let mut data_started = false;

    for (idx, raw) in text.lines().enumerate() {
        let line_no = idx + 1;
        let line = raw.trim_end_matches('\r').trim();
        if line.is_empty() {
            continue;
        }
        if line.to_ascii_lowercase().contains("end data") {
            break;
        }
        if let Some(comment) = line.strip_prefix('#') {
            if data.is_empty() {
                read_header_line(comment.trim(), line_no, &mut header, source);
            }
            continue;
        }
        let tokens: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .collect();
        let parsed: Vec<Option<f64>> = tokens.iter().map(|t| parse_number(t)).collect();
        let all_numeric = parsed.iter().all(Option::is_some);
        if !data_started && !all_numeric {
            // Still in the free-text header.
            read_header_line(line, line_no, &mut header, source);
            data_started = value_after(&line.to_ascii_uppercase(), "NPTS").is_some();
            continue;
        }
        data_started = true;
        let mut values = Vec::with_capacity(tokens.len());
        for (token, value) in tokens.iter().zip(&parsed) {
            match value {
                None => {
                    return Err(RecordError::NonNumeric {
                        file: file(),
                        line: line_no,
                        token: clip(token),
                    });
                }
                Some(v) if !v.is_finite() => {
                    return Err(RecordError::NonFinite {
                        file: file(),
                        line: line_no,
                        token: clip(token),
                    });
                }
                Some(v) => values.push(*v),
            }
        }
        data.push(DataLine {
            line: line_no,
            values,
        });
    }

    if let Some(problem) = header.problem.take() {
        return Err(problem);
    }
    let Some(first) = data.first() else {
        return Err(RecordError::Empty { file: file() });
    };
    let first_line = first.line;
    let name = header.name.clone().unwrap_or_else(file);

    // Two-column (time, accel): no declared count, no header interval, every line two values.
    let two_column = header.npts.is_none() && header.dt.is_none() && data.iter().all(|d| d.values.len() == 2);
    if two_column && data.len() >= 2 {
        return two_column_record(name, source, &data, dt_override);
    }
    let dt = match (dt_override, header.dt) {
        (Some(dt), _) => dt,
        (None, Some((dt, line))) => {
            if !dt_in_range(dt) {
                return Err(RecordError::InvalidDt {
                    file: file(),
                    line,
                    value: dt,
                });
            }
            dt
        }
        (None, None) => {
            return Err(RecordError::MissingDt {
                file: file(),
                line: first_line,
            });
        }
    };

    let mut accel: Vec<f64> = data.iter().flat_map(|d| d.values.iter().copied()).collect();
    if let Some((declared, line)) = header.npts {
        let found = accel.len();
        let surplus_is_padding = found > declared && accel[declared..].iter().all(|v| *v == 0.0);
        if found < declared || (found > declared && !surplus_is_padding) {
            return Err(RecordError::NptsMismatch {
                file: file(),
                line,
                declared,
                found,
            });
        }
        accel.truncate(declared);
    }
    Record::try_new(name, dt, accel).map_err(|e| match e {
        RecordError::Empty { .. } => RecordError::Empty { file: file() },
        other => other,
    })
}

/// Build a record from `time accel` lines, checking the time column is uniform.
fn two_column_record(
    name: String,
    source: &str,
    data: &[DataLine],
    dt_override: Option<f64>,
) -> Result<Record, RecordError> {
    let n = data.len();
    let t0 = data[0].values[0];
    let t_end = data[n - 1].values[0];
    let dt = (t_end - t0) / (n - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(RecordError::UnevenTime {
            file: source.to_string(),
            line: data[n - 1].line,
            expected: dt,
            found: dt,
        });
    }
    // Printed time columns are rounded, so allow 1 % of a step between neighbours.
    for pair in data.windows(2) {
        let step = pair[1].values[0] - pair[0].values[0];
        if (step - dt).abs() > 0.01 * dt {
            return Err(RecordError::UnevenTime {
                file: source.to_string(),
                line: pair[1].line,
                expected: dt,
                found: step,
            });
        }
    }
    if let Some(given) = dt_override
        && (given - dt).abs() > 1e-3 * dt
    {
        return Err(RecordError::DtConflict {
            file: source.to_string(),
            line: data[0].line,
            from_file: dt,
            given,
        });
    }
    if !dt_in_range(dt) {
        return Err(RecordError::InvalidDt {
            file: source.to_string(),
            line: data[1].line,
            value: dt,
        });
    }
    let accel = data.iter().map(|d| d.values[1]).collect();
    Record::try_new(name, dt, accel)
}

/// Parse a number, accepting Fortran `D` exponents (`1.0D-03`).
fn parse_number(token: &str) -> Option<f64> {
    token
        .parse::<f64>()
        .ok()
        .or_else(|| token.replace(['D', 'd'], "E").parse::<f64>().ok())
}

/// Read `NPTS=`, `DT=`, "N points" and "spacing of X sec" from one header line, and keep the
/// first descriptive line as the record's name; a count that is not a whole number or a
/// quantity other than acceleration in g is kept as the header's problem.
fn read_header_line(line: &str, line_no: usize, header: &mut Header, source: &str) {
    let upper = line.to_ascii_uppercase();
    if header.npts.is_none()
        && let Some(text) = value_after(&upper, "NPTS")
    {
        match usize_of(&text) {
            Some(n) => header.npts = Some((n, line_no)),
            None => {
                header.problem.get_or_insert(RecordError::InvalidNpts {
                    file: source.to_string(),
                    line: line_no,
                    text: clip(&text),
                });
            }
        }
    }
    if header.problem.is_none() && !quantity_is_acceleration_in_g(&upper) {
        header.problem = Some(RecordError::NotAcceleration {
            file: source.to_string(),
            line: line_no,
            header: clip(line.trim()),
        });
    }
    if header.dt.is_none()
        && let Some(dt) = dt_field(&upper)
    {
        header.dt = Some((dt, line_no));
    }
    if header.dt.is_none()
        && let Some(dt) = spacing_phrase(&upper)
    {
        header.dt = Some((dt, line_no));
    }
    if header.npts.is_none()
        && let Some(n) = points_phrase(&upper)
    {
        header.npts = Some((n, line_no));
    }
    let descriptive = !upper.contains("PEER")
        && !upper.contains("NPTS")
        && !upper.starts_with("ACCELERATION")
        && line.chars().any(char::is_alphabetic);
    if header.name.is_none() && descriptive {
        header.name = Some(
            line.trim_end_matches([',', '$'])
                .trim()
                .chars()
                .take(MAX_NAME_CHARS)
                .collect(),
        );
    }
}

/// False for a header line that declares a velocity or displacement series (PEER `.VT2` /
/// `.DT2`: `VELOCITY TIME SERIES IN UNITS OF CM/S`) or acceleration in another unit than g.
fn quantity_is_acceleration_in_g(upper: &str) -> bool {
    let upper = upper.trim_start();
    for quantity in ["VELOCITY", "DISPLACEMENT"] {
        if let Some(rest) = upper.strip_prefix(quantity)
            && (rest.trim_start().starts_with("TIME") || rest.contains("UNITS OF"))
        {
            return false;
        }
    }
    if upper.starts_with("ACCELERATION")
        && let Some(pos) = upper.find("UNITS OF")
    {
        let unit = upper[pos + "UNITS OF".len()..]
            .split_whitespace()
            .next()
            .unwrap_or("")
            .trim_end_matches(['.', ',', ';']);
        return unit == "G";
    }
    true
}

/// The numeric text following `key` and an `=` (e.g. `NPTS=  5372,` -> `5372`).
fn value_after(upper: &str, key: &str) -> Option<String> {
    let mut search_from = 0;
    while let Some(pos) = upper[search_from..].find(key) {
        let start = search_from + pos;
        let before_ok = start == 0 || !upper.as_bytes()[start - 1].is_ascii_alphanumeric();
        let rest = upper[start + key.len()..].trim_start();
        if before_ok && let Some(rest) = rest.strip_prefix('=') {
            let rest = rest.trim_start();
            let number: String = rest
                .chars()
                .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'E'))
                .collect();
            if !number.is_empty() {
                return Some(number);
            }
        }
        search_from = start + key.len();
    }
    None
}

fn usize_of(text: &str) -> Option<usize> {
    text.parse::<usize>().ok()
}

/// `DT= .0050` or `DT=   .0100 SEC`.
fn dt_field(upper: &str) -> Option<f64> {
    value_after(upper, "DT").and_then(|v| v.parse::<f64>().ok())
}

/// "... at equal spacing of 0.02 sec" (the `elcentro.dat` header).
fn spacing_phrase(upper: &str) -> Option<f64> {
    let pos = upper.find("SPACING OF")?;
    let rest = upper[pos + "SPACING OF".len()..].trim_start();
    let number: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    let after = rest[number.len()..].trim_start();
    if after.starts_with("SEC") || after.starts_with('S') {
        number.parse().ok()
    } else {
        None
    }
}

/// "1559 points at ..." at the start of a header line.
fn points_phrase(upper: &str) -> Option<usize> {
    let mut words = upper.split_whitespace();
    let n = words.next()?.parse::<usize>().ok()?;
    (words.next()? == "POINTS").then_some(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected NPTS, DT and PGA of every real file: the table in tests/data/README.md (values
    // obtained independently of this reader).
    const FILES: [(&str, &str, usize, f64, f64); 8] = [
        (
            "elcentro.dat",
            include_str!("../../tests/data/elcentro.dat"),
            1559,
            0.02,
            0.3188,
        ),
        (
            "elCentro.at2",
            include_str!("../../tests/data/elCentro.at2"),
            1559,
            0.02,
            0.3188,
        ),
        (
            "RSN6_IMPVALL.I_I-ELC180.AT2",
            include_str!("../../tests/data/RSN6_IMPVALL.I_I-ELC180.AT2"),
            5372,
            0.01,
            0.2808,
        ),
        (
            "H-E01140.AT2",
            include_str!("../../tests/data/H-E01140.AT2"),
            7807,
            0.005,
            0.1395,
        ),
        (
            "H-E12140.AT2",
            include_str!("../../tests/data/H-E12140.AT2"),
            7802,
            0.005,
            0.1433,
        ),
        (
            "GM11.AT2",
            include_str!("../../tests/data/GM11.AT2"),
            8000,
            0.005,
            0.1634,
        ),
        (
            "GM12.AT2",
            include_str!("../../tests/data/GM12.AT2"),
            4430,
            0.01,
            0.0597,
        ),
        (
            "RSN753_LOMAP_CLS000.AT2",
            include_str!("../../tests/data/RSN753_LOMAP_CLS000.AT2"),
            7995,
            0.005,
            0.6447,
        ),
    ];

    #[test]
    fn every_shared_record_reads_with_its_documented_npts_dt_and_pga() {
        for (name, text, npts, dt, pga) in FILES {
            let r = parse_record(text, name, None).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(r.len(), npts, "{name}: NPTS");
            assert!((r.dt - dt).abs() < 1e-12, "{name}: DT {}", r.dt);
            // README gives PGA to 4 digits.
            assert!(
                (r.pga_g() - pga).abs() <= 0.00005 + 1e-9,
                "{name}: PGA {}",
                r.pga_g()
            );
        }
    }

    #[test]
    fn the_two_peknold_files_hold_the_same_samples() {
        // Same data in two layouts (README): `#` header + padding 0.0, and NPTS + End Data.
        let a = parse_record(FILES[0].1, "elcentro.dat", None).unwrap();
        let b = parse_record(FILES[1].1, "elCentro.at2", None).unwrap();
        assert_eq!(a.accel_g, b.accel_g);
        assert_eq!(
            a.name,
            "Data for El Centro 1940 North South Component (Peknold Version)"
        );
        // First and last values as printed in the file.
        assert_eq!(a.accel_g[0], 0.00630);
        assert_eq!(*a.accel_g.last().unwrap(), 0.0);
        assert!((a.accel_g[1557] - -0.00006).abs() < 1e-15);
    }

    #[test]
    fn peer_name_is_the_event_line_and_duration_is_last_sample_time() {
        let r = parse_record(FILES[2].1, "RSN6", None).unwrap();
        assert_eq!(r.name, "Imperial Valley-02, 5/19/1940, El Centro Array #9, 180");
        // (5372 - 1) * 0.01 s.
        assert!((r.duration() - 53.71).abs() < 1e-9);
        assert!((r.accel_ms2()[0] - 0.9984852e-3 * 9.8).abs() < 1e-15);
    }

    #[test]
    fn crlf_old_peer_first_values_match_the_file() {
        let r = parse_record(FILES[3].1, "H-E01140.AT2", None).unwrap();
        assert_eq!(r.accel_g[0], 0.2118690e-02);
        assert_eq!(r.accel_g[4], -0.1362879e-03);
        assert_eq!(*r.accel_g.last().unwrap(), 0.8600895e-04);
    }

    #[test]
    fn plain_one_column_needs_dt_and_uses_the_given_one() {
        let text = "0.0\n0.1\n-0.2\n0.05\n";
        let err = parse_record(text, "plain.txt", None).unwrap_err();
        assert!(matches!(err, RecordError::MissingDt { line: 1, .. }), "{err}");
        assert!(err.to_string().contains("plain.txt"));
        let r = parse_record(text, "plain.txt", Some(0.01)).unwrap();
        assert_eq!(r.accel_g, vec![0.0, 0.1, -0.2, 0.05]);
        assert_eq!(r.dt, 0.01);
        assert_eq!(r.name, "plain.txt");
        assert!((r.pga_g() - 0.2).abs() < 1e-15);
    }

    #[test]
    fn plain_two_column_takes_dt_from_the_time_column() {
        let text = "time accel\n0.00 0.0\n0.02, 0.1\n0.04 -0.3\n0.06 0.2\n";
        let r = parse_record(text, "two.csv", None).unwrap();
        assert!((r.dt - 0.02).abs() < 1e-15);
        assert_eq!(r.accel_g, vec![0.0, 0.1, -0.3, 0.2]);
        assert_eq!(r.name, "time accel");
        let err = parse_record(text, "two.csv", Some(0.01)).unwrap_err();
        assert!(matches!(err, RecordError::DtConflict { .. }), "{err}");
    }

    #[test]
    fn uneven_time_is_reported_at_its_line() {
        let text = "0.00 0.0\n0.02 0.1\n0.05 -0.3\n0.06 0.2\n";
        let err = parse_record(text, "uneven.txt", None).unwrap_err();
        assert!(matches!(err, RecordError::UnevenTime { line: 3, .. }), "{err}");
        assert!(err.to_string().starts_with("uneven.txt: line 3:"));
    }

    #[test]
    fn non_numeric_value_names_line_and_token() {
        let text = "NPTS=  4, DT= .0100 SEC\n0.1 0.2\n0.3 x0.4\n";
        let err = parse_record(text, "bad.AT2", None).unwrap_err();
        assert_eq!(
            err,
            RecordError::NonNumeric {
                file: "bad.AT2".into(),
                line: 3,
                token: "x0.4".into()
            }
        );
    }

    #[test]
    fn non_finite_value_is_rejected() {
        let text = "DT= 0.01\n0.1\nNaN\n0.2\n";
        let err = parse_record(text, "nan.txt", None).unwrap_err();
        assert!(matches!(err, RecordError::NonFinite { line: 3, .. }), "{err}");
        let text = "DT= 0.01\n0.1\n1e999\n";
        let err = parse_record(text, "inf.txt", None).unwrap_err();
        assert!(matches!(err, RecordError::NonFinite { line: 3, .. }), "{err}");
    }

    #[test]
    fn npts_mismatch_is_reported_at_the_header_line() {
        let text = "PEER\nevent\nACCELERATION\nNPTS=  5, DT= .0100 SEC\n0.1 0.2 0.3\n";
        let err = parse_record(text, "short.AT2", None).unwrap_err();
        assert_eq!(
            err,
            RecordError::NptsMismatch {
                file: "short.AT2".into(),
                line: 4,
                declared: 5,
                found: 3
            }
        );
        // Surplus non-zero values are a mismatch too; surplus zeros are padding.
        let text = "NPTS=  2, DT= .0100 SEC\n0.1 0.2 0.3\n";
        assert!(matches!(
            parse_record(text, "long.AT2", None),
            Err(RecordError::NptsMismatch { found: 3, .. })
        ));
        let text = "NPTS=  2, DT= .0100 SEC\n0.1 0.2 0.0\n";
        assert_eq!(
            parse_record(text, "pad.AT2", None).unwrap().accel_g,
            vec![0.1, 0.2]
        );
    }

    #[test]
    fn npts_without_dt_is_missing_dt_and_override_supplies_it() {
        let text = "NPTS=  3\n0.1 0.2 0.3\n";
        assert!(matches!(
            parse_record(text, "nodt.AT2", None),
            Err(RecordError::MissingDt { .. })
        ));
        assert_eq!(parse_record(text, "nodt.AT2", Some(0.005)).unwrap().dt, 0.005);
    }

    #[test]
    fn bad_dt_values_are_rejected() {
        assert!(matches!(
            parse_record("DT= 0.0\n0.1\n", "zero.txt", None),
            Err(RecordError::InvalidDt { line: 1, .. })
        ));
        assert!(matches!(
            parse_record("0.1\n", "neg.txt", Some(-1.0)),
            Err(RecordError::InvalidGivenDt { .. })
        ));
        // A given interval's error names no line (it is not in the file).
        let e = parse_record("0.1\n", "g.txt", Some(0.0)).unwrap_err().to_string();
        assert!(!e.contains("line"), "{e}");
        assert!(matches!(
            parse_record("NPTS= 3, DT= 1e-300 SEC\n0.1 0.2 0.3\n", "tiny.AT2", None),
            Err(RecordError::InvalidDt { line: 1, .. })
        ));
    }

    #[test]
    fn a_count_that_is_not_a_whole_number_is_an_error_not_a_skipped_check() {
        for npts in ["-5", "12345678901234567890123"] {
            let text = format!("NPTS= {npts}, DT= 0.01 SEC\n0.1 0.2 0.3\n");
            let e = parse_record(&text, "n.AT2", None).unwrap_err();
            assert!(matches!(e, RecordError::InvalidNpts { line: 1, .. }), "{e}");
        }
    }

    #[test]
    fn velocity_displacement_and_other_units_are_refused() {
        let velocity = "PEER NGA STRONG MOTION DATABASE RECORD\nevent\n\
                        VELOCITY TIME SERIES IN UNITS OF CM/S\nNPTS= 2, DT= .0100 SEC\n0.1 0.2\n";
        let e = parse_record(velocity, "v.VT2", None).unwrap_err();
        assert!(matches!(e, RecordError::NotAcceleration { line: 3, .. }), "{e}");
        assert!(e.to_string().contains("VELOCITY"), "{e}");
        let cm = velocity.replace(
            "VELOCITY TIME SERIES IN UNITS OF CM/S",
            "ACCELERATION TIME SERIES IN UNITS OF CM/S/S",
        );
        assert!(matches!(
            parse_record(&cm, "cm.AT2", None),
            Err(RecordError::NotAcceleration { .. })
        ));
        let disp = velocity.replace("VELOCITY", "DISPLACEMENT");
        assert!(parse_record(&disp, "d.DT2", None).is_err());
    }

    #[test]
    fn a_huge_token_is_quoted_short() {
        let text = format!("DT= 0.01\n0.1\n0.2 {}\n", "x".repeat(100_000));
        let e = parse_record(&text, "big.txt", None).unwrap_err().to_string();
        assert!(e.len() < 200, "{}", e.len());
        assert!(e.contains("100000 bytes"), "{e}");
    }

    #[test]
    fn empty_and_header_only_inputs_are_errors() {
        assert!(matches!(
            parse_record("", "e", None),
            Err(RecordError::Empty { .. })
        ));
        assert!(matches!(
            parse_record("PEER\nNPTS= 0, DT= 0.01\n*** End Data ***\n", "h", None),
            Err(RecordError::Empty { .. })
        ));
    }

    #[test]
    fn fortran_d_exponent_and_long_free_text_header_are_accepted() {
        let text = "line one\nline two\nline three\nline four\nline five\nline six\nline seven\n\
                    NPTS= 2 DT= 0.02 SEC\n 1.0D-01 -2.5D-02\n*** End Data ***\ntrailing text\n";
        let r = parse_record(text, "f.AT2", None).unwrap();
        assert_eq!(r.accel_g, vec![0.1, -0.025]);
        assert_eq!(r.name, "line one");
    }

    #[test]
    fn try_new_validates() {
        assert!(Record::try_new("r", 0.01, vec![0.1]).is_ok());
        assert!(Record::try_new("r", f64::NAN, vec![0.1]).is_err());
        assert!(Record::try_new("r", 0.01, vec![]).is_err());
        assert!(Record::try_new("r", 0.01, vec![f64::INFINITY]).is_err());
    }

    mod properties {
        use proptest::prelude::*;

        use super::super::*;
        use crate::test_support::{mutate, mutation};

        const PEER: &str = "PEER NGA STRONG MOTION DATABASE RECORD\nImperial Valley-02, 5/19/1940, El Centro Array #9, 180\n\
                            ACCELERATION TIME SERIES IN UNITS OF G\nNPTS=    8, DT=   .0100 SEC,\n\
                            0.1000000E-02 0.2000000E-02 -0.1000000E-02 0.5000000E-03\n\
                            0.1D-02 0.2E-02 -0.1E-02 0.0\n";
        const PLAIN: &str = "# 5 points at equal spacing of 0.02 sec\n0.1\n0.2\n-0.3\n0.0\n0.05\n";
        const TWO: &str = "time accel\n0.00 0.0\n0.02, 0.1\n0.04 -0.3\n0.06 0.2\n";

        /// What a parsed record must be: a dt in range, finite samples, at least one.
        fn check(text: &str, dt: Option<f64>) {
            if let Ok(r) = parse_record(text, "p", dt) {
                assert!(crate::limits::dt_in_range(r.dt), "{}", r.dt);
                assert!(!r.accel_g.is_empty() && r.accel_g.iter().all(|a| a.is_finite()));
                assert!(r.name.chars().count() <= MAX_NAME_CHARS.max(1));
            }
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(2048))]

            #[test]
            fn arbitrary_text_never_panics(text in "(?s).{0,400}", dt in prop::option::of(-1.0f64..1.0)) {
                check(&text, dt);
            }

            #[test]
            fn mutated_records_never_panic(
                which in 0usize..3,
                edits in prop::collection::vec(mutation(), 1..6),
                dt in prop::option::of(prop_oneof![Just(0.01), Just(1e-300), Just(-1.0), Just(f64::NAN)]),
            ) {
                let base = [PEER, PLAIN, TWO][which];
                check(&mutate(base, &edits), dt);
            }
        }

        #[test]
        fn errors_quote_short_tokens_and_lines() {
            let long = "y".repeat(10_000);
            for text in [
                format!("DT= 0.01\n0.1 {long}\n"),
                format!("NPTS= {}, DT= 0.01\n0.1\n", "9".repeat(10_000)),
                format!("VELOCITY TIME SERIES {long}\nNPTS= 1, DT= 0.01\n0.1\n"),
            ] {
                let e = parse_record(&text, "f", None).unwrap_err().to_string();
                assert!(e.len() < 300, "{}", e.len());
            }
        }
    }
}
