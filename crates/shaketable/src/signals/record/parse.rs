//! Reading a record's text: the header lines, the data lines and the sample interval.

use crate::limits::{clip, dt_in_range};

use super::header::{Header, read_header_line, value_after};
use super::{Record, RecordError};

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
pub(super) fn parse_number(token: &str) -> Option<f64> {
    token
        .parse::<f64>()
        .ok()
        .or_else(|| token.replace(['D', 'd'], "E").parse::<f64>().ok())
}
