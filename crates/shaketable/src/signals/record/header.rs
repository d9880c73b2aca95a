//! The header of a record: `NPTS=`, `DT=`, "N points", "spacing of X sec", the name and the
//! quantity it declares.

use crate::limits::clip;

use super::{MAX_NAME_CHARS, RecordError};

/// What the header told us.
#[derive(Debug, Default)]
pub(super) struct Header {
    pub(super) name: Option<String>,
    pub(super) npts: Option<(usize, usize)>,
    pub(super) dt: Option<(f64, usize)>,
    /// The first header problem met (a bad count, another quantity): reported once the data
    /// is known to follow.
    pub(super) problem: Option<RecordError>,
}

/// Read `NPTS=`, `DT=`, "N points" and "spacing of X sec" from one header line, and keep the
/// first descriptive line as the record's name; a count that is not a whole number or a
/// quantity other than acceleration in g is kept as the header's problem.
pub(super) fn read_header_line(line: &str, line_no: usize, header: &mut Header, source: &str) {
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
pub(super) fn value_after(upper: &str, key: &str) -> Option<String> {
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
