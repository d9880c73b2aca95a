//! Reading and writing numeric CSV tables with errors that name the file, row and column.
//!
//! Rows are numbered as lines of the file (the header is line 1), so an error can be found
//! with any editor.

use std::path::Path;

use anyhow::{Context, bail};

/// A numeric table read from CSV: column names and column-major data.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names from the header row.
    pub headers: Vec<String>,
    /// One vector per column, all of the same length.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Parse CSV text with a header row. Every cell must be a finite number.
    /// `source` names the file in errors.
    pub fn parse(text: &str, source: &str) -> anyhow::Result<Self> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(text.as_bytes());
        let headers: Vec<String> = reader
            .headers()
            .with_context(|| format!("{source}: cannot read the header row"))?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.is_empty() || headers.iter().all(String::is_empty) {
            bail!("{source}: the header row is empty");
        }
        let mut columns = vec![Vec::new(); headers.len()];
        for record in reader.records() {
            let record = record.with_context(|| format!("{source}: malformed CSV"))?;
            let line = record.position().map_or(0, |p| p.line());
            if record.len() != headers.len() {
                bail!(
                    "{source}: line {line}: {} cells, but the header has {} columns",
                    record.len(),
                    headers.len()
                );
            }
            for (col, cell) in record.iter().enumerate() {
                let name = &headers[col];
                let value: f64 = cell.parse().map_err(|_| {
                    anyhow::anyhow!("{source}: line {line}, column '{name}': '{cell}' is not a number")
                })?;
                if !value.is_finite() {
                    bail!("{source}: line {line}, column '{name}': value {cell} is not finite");
                }
                columns[col].push(value);
            }
        }
        if columns[0].is_empty() {
            bail!("{source}: no data rows after the header");
        }
        Ok(Self { headers, columns })
    }

    /// Read and parse a CSV file.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns[0].len()
    }

    /// The column with this name, or an error listing the available names.
    pub fn column(&self, name: &str) -> anyhow::Result<&[f64]> {
        match self.headers.iter().position(|h| h == name) {
            Some(i) => Ok(&self.columns[i]),
            None => bail!(
                "no column named '{name}'; the columns are: {}",
                self.headers.join(", ")
            ),
        }
    }

    /// Check that a time column is uniformly sampled (within 1e-6 relative) and return its step.
    /// The error names the first line whose step departs.
    pub fn uniform_step(&self, time_column: &str) -> anyhow::Result<f64> {
        let t = self.column(time_column)?;
        if t.len() < 2 {
            bail!("column '{time_column}': need at least two samples to know the sampling step");
        }
        let dt = t[1] - t[0];
        if dt <= 0.0 {
            bail!("column '{time_column}': line 3: time does not increase");
        }
        for (k, w) in t.windows(2).enumerate() {
            let step = w[1] - w[0];
            if (step - dt).abs() > 1e-6 * dt.max(1e-12) + 1e-9 {
                bail!(
                    "column '{time_column}': line {}: uneven sampling (step {step} s, expected {dt} s)",
                    k + 3
                );
            }
        }
        Ok(dt)
    }
}

/// Write named columns of equal length as CSV.
pub fn write_columns(path: &Path, headers: &[&str], columns: &[&[f64]]) -> anyhow::Result<()> {
    if headers.len() != columns.len() {
        bail!(
            "internal: {} headers for {} columns",
            headers.len(),
            columns.len()
        );
    }
    let rows = columns.first().map_or(0, |c| c.len());
    let mut writer =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    writer.write_record(headers)?;
    let mut row = Vec::with_capacity(columns.len());
    for r in 0..rows {
        row.clear();
        for c in columns {
            row.push(format!("{:.9e}", c[r]));
        }
        writer.write_record(&row)?;
    }
    writer
        .flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_named_columns() {
        let t = Table::parse("t,u,y\n0,1,2\n0.001,3,4\n", "x.csv").unwrap();
        assert_eq!(t.rows(), 2);
        assert_eq!(t.column("y").unwrap(), &[2.0, 4.0]);
        assert!((t.uniform_step("t").unwrap() - 0.001).abs() < 1e-15);
    }

    #[test]
    fn missing_column_lists_the_available_ones() {
        let t = Table::parse("t,u\n0,1\n", "x.csv").unwrap();
        let err = t.column("y").unwrap_err().to_string();
        assert!(err.contains("'y'") && err.contains("t, u"), "{err}");
    }

    #[test]
    fn non_numeric_cell_names_line_and_column() {
        let err = Table::parse("t,u\n0,1\n1,abc\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert!(err.contains("x.csv: line 3, column 'u'"), "{err}");
    }

    #[test]
    fn nan_cell_is_rejected() {
        let err = Table::parse("t,u\n0,NaN\n", "x.csv").unwrap_err().to_string();
        assert!(
            err.contains("line 2, column 'u'") && err.contains("not finite"),
            "{err}"
        );
    }

    #[test]
    fn uneven_sampling_names_the_line() {
        let t = Table::parse("t,u\n0,1\n1,1\n2,1\n3.5,1\n", "x.csv").unwrap();
        let err = t.uniform_step("t").unwrap_err().to_string();
        assert!(err.contains("line 5"), "{err}");
    }

    #[test]
    fn short_row_is_rejected() {
        let err = Table::parse("t,u\n0,1\n1\n", "x.csv").unwrap_err().to_string();
        assert!(err.contains("line 3"), "{err}");
    }
}
