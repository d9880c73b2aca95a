//! The writer: a header row, then rows of numbers (or of text cells), through a buffer.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use anyhow::{Context, bail};

use super::{ends_cell, trim};

/// A CSV writer: the header row once, then rows of numbers in their shortest form that reads
/// back to the same `f64` (or rows of text cells), through a buffer, with no allocation per
/// cell.
pub struct CsvWriter<W: Write> {
    out: W,
    line: Vec<u8>,
    digits: ryu::Buffer,
    columns: usize,
}

impl CsvWriter<BufWriter<File>> {
    /// Create (or truncate) the file at `path` and write the header row to it.
    pub fn create(path: &Path, headers: &[&str]) -> anyhow::Result<Self> {
        let file = File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        Self::new(BufWriter::with_capacity(1 << 16, file), headers)
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// Append `cell` to `line`, double-quoted (with `""` for a quote inside) when it holds a comma,
/// a quote or a line end, or begins or ends with a blank.
fn push_cell(line: &mut Vec<u8>, cell: &str) {
    let b = cell.as_bytes();
    if b.iter().any(|&c| c == b'"' || ends_cell(c)) || trim(b).len() != b.len() {
        line.push(b'"');
        for &c in b {
            if c == b'"' {
                line.push(b'"');
            }
            line.push(c);
        }
        line.push(b'"');
    } else {
        line.extend_from_slice(b);
    }
}

impl<W: Write> CsvWriter<W> {
    /// Write the header row to `out` (names quoted as text cells are).
    pub fn new(mut out: W, headers: &[&str]) -> io::Result<Self> {
        let mut line = Vec::new();
        for (i, name) in headers.iter().enumerate() {
            if i > 0 {
                line.push(b',');
            }
            push_cell(&mut line, name);
        }
        line.push(b'\n');
        out.write_all(&line)?;
        Ok(Self {
            out,
            line,
            digits: ryu::Buffer::new(),
            columns: headers.len(),
        })
    }

    /// Write one row of numbers; it must hold one value per header column.
    pub fn row(&mut self, values: impl IntoIterator<Item = f64>) -> io::Result<()> {
        self.line.clear();
        let mut n = 0;
        for v in values {
            if n > 0 {
                self.line.push(b',');
            }
            self.line.extend_from_slice(self.digits.format(v).as_bytes());
            n += 1;
        }
        self.end_row(n)
    }

    /// Write one row of text cells (numbers formatted by the caller, names, empty cells); it
    /// must hold one cell per header column.
    pub fn text_row<S: AsRef<str>>(&mut self, cells: impl IntoIterator<Item = S>) -> io::Result<()> {
        self.line.clear();
        let mut n = 0;
        for cell in cells {
            if n > 0 {
                self.line.push(b',');
            }
            push_cell(&mut self.line, cell.as_ref());
            n += 1;
        }
        self.end_row(n)
    }

    /// Check the row held `n` cells, one per column, and write it out.
    fn end_row(&mut self, n: usize) -> io::Result<()> {
        if n != self.columns {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("a row of {n} values for {} columns", self.columns),
            ));
        }
        self.line.push(b'\n');
        self.out.write_all(&self.line)
    }

    /// Flush the buffer and hand back the destination.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Write the header row and then each of `rows` (one value per header column) as CSV to the
/// file at `path`.
pub fn write_rows<R: IntoIterator<Item = f64>>(
    path: &Path,
    headers: &[&str],
    rows: impl IntoIterator<Item = R>,
) -> anyhow::Result<()> {
    let mut writer = CsvWriter::create(path, headers)?;
    (|| {
        for row in rows {
            writer.row(row)?;
        }
        writer.finish()
    })()
    .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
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
    if let Some((i, c)) = columns.iter().enumerate().find(|(_, c)| c.len() != rows) {
        bail!(
            "internal: column '{}' has {} rows, the first has {rows}",
            headers[i],
            c.len()
        );
    }
    write_rows(
        path,
        headers,
        (0..rows).map(|r| columns.iter().map(move |c| c[r])),
    )
}

/// The CSV text of a header row and rows of text cells (one per header column).
pub fn text_table<R, S>(headers: &[&str], rows: impl IntoIterator<Item = R>) -> anyhow::Result<String>
where
    R: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let mut writer = CsvWriter::new(Vec::new(), headers)?;
    for row in rows {
        writer.text_row(row)?;
    }
    Ok(String::from_utf8(writer.finish()?)?)
}
