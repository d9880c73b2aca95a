//! Reading and writing numeric CSV tables with errors that name the file, row and column.
//!
//! Rows are numbered as lines of the file (the header is line 1 unless comments or blank lines
//! come first), so an error can be found with any editor.
//!
//! The reader makes one pass over the bytes and allocates nothing per cell: numbers are parsed
//! in place (`fast-float2`, exact to the last bit) and pushed into their columns. The rules:
//!
//! - the first line that is neither blank nor a comment is the header row, one name per column;
//! - lines whose first character is `#` are comments, blank lines are skipped;
//! - cells are separated by commas and trimmed of the spaces and tabs around them; a cell may be
//!   double-quoted (`"force, N"`, with `""` for a quote inside);
//! - every data row has one cell per header column, and every cell is a finite number;
//! - lines end with `\n`, `\r\n` or `\r`; a UTF-8 byte-order mark before the header is skipped.
//!
//! Errors echo at most [`shaketable::limits::ECHO_CHARS`] characters of a cell or a name,
//! whatever the input holds.
//!
//! The writer formats every value in its shortest form that reads back to the same `f64`
//! (`ryu`), a row at a time into a buffered file.

use std::borrow::Cow;
use std::fs::File;
use std::io::{self, BufWriter, Read, Write};
use std::path::Path;

use anyhow::{Context, anyhow, bail};

/// Bytes read from a file at a time by [`Table::read`].
const READ_BLOCK: usize = 1 << 18;

/// The UTF-8 byte-order mark, skipped before the header.
const BOM: &[u8] = b"\xEF\xBB\xBF";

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
    #[allow(dead_code)] // the commands read files (`read`); tests and the parse bench use text
    pub fn parse(text: &str, source: &str) -> anyhow::Result<Self> {
        Self::parse_bytes(text.as_bytes(), source)
    }

    /// Parse CSV bytes with a header row (the header must be UTF-8; the data cells are numbers,
    /// so anything else in them is reported as a cell that is not a number).
    /// `source` names the file in errors.
    pub fn parse_bytes(bytes: &[u8], source: &str) -> anyhow::Result<Self> {
        let mut builder = Builder::new(source);
        builder.feed(bytes.strip_prefix(BOM).unwrap_or(bytes), true)?;
        builder.finish()
    }

    /// Read and parse a CSV file, a block at a time: memory holds the columns and one block
    /// (a little more only while a quoted cell or a line runs past a block).
    ///
    /// The columns take about as many bytes as the file (a number of 8 characters or more per
    /// cell): a file larger than the memory limit (`--max-memory-mb`) is refused before it is
    /// read.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let file = File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        if let Ok(meta) = file.metadata() {
            crate::limits::check_memory(
                &format!("reading {}", path.display()),
                meta.len() as f64,
                "use a smaller file",
            )?;
        }
        Self::read_from(file, &path.display().to_string(), READ_BLOCK)
    }

    /// Parse CSV from a reader in blocks of `block` bytes (as [`Table::read`] does with a file).
    /// Errors are those of [`Table::parse_bytes`], or "cannot read `source`" with the I/O error.
    pub fn read_from(mut input: impl Read, source: &str, block: usize) -> anyhow::Result<Self> {
        let block = block.max(1);
        let mut builder = Builder::new(source);
        let mut buf: Vec<u8> = Vec::new();
        let mut start = 0; // first byte not parsed yet
        let mut want = block.max(BOM.len());
        let mut first = true;
        loop {
            buf.drain(..start);
            start = 0;
            let got = input
                .by_ref()
                .take(want as u64)
                .read_to_end(&mut buf)
                .with_context(|| format!("cannot read {source}"))?;
            let last = got < want;
            if first && (buf.len() >= BOM.len() || last) {
                first = false;
                if buf.starts_with(BOM) {
                    start = BOM.len();
                }
            }
            // Parse up to the last line feed (records never end inside a `\r\n` that way).
            let text = &buf[start..];
            let cut = if last {
                Some(text.len())
            } else {
                text.iter().rposition(|&b| b == b'\n').map(|i| i + 1)
            };
            let used = match cut {
                Some(cut) if !first => builder.feed(&text[..cut], last)?,
                _ => 0,
            };
            if last {
                return builder.finish();
            }
            start += used;
            // No progress (a line or quoted cell longer than what is held): read as much again
            // as is held, so a long record costs linear time.
            want = if used == 0 { buf.len().max(block) } else { block };
        }
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns[0].len()
    }

    /// The column with this name, or an error listing the available names.
    pub fn column(&self, name: &str) -> anyhow::Result<&[f64]> {
        match self.headers.iter().position(|h| h == name) {
            Some(i) => Ok(&self.columns[i]),
            None => {
                let names: Vec<String> = self.headers.iter().map(|h| clip(h.as_bytes())).collect();
                bail!(
                    "no column named '{}'; the columns are: {}",
                    clip(name.as_bytes()),
                    names.join(", ")
                )
            }
        }
    }

    /// Check that a time column is uniformly sampled (within 1e-6 relative) and return its step.
    /// The error names the first line whose step departs.
    pub fn uniform_step(&self, time_column: &str) -> anyhow::Result<f64> {
        let t = self.column(time_column)?;
        let time_column = clip(time_column.as_bytes());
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

/// At most [`shaketable::limits::ECHO_CHARS`] characters of `bytes` for an error message (the library's rule).
fn clip(bytes: &[u8]) -> String {
    shaketable::limits::clip_bytes(bytes)
}

/// Spaces, tabs and form feeds: trimmed around cells, and what a blank line is made of.
#[inline]
fn is_blank(b: u8) -> bool {
    b == b' ' || b == b'\t' || b == 0x0c
}

/// A cell ends at a comma or a line end.
#[inline]
fn ends_cell(b: u8) -> bool {
    b == b',' || b == b'\n' || b == b'\r'
}

fn trim(mut s: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = s
        && is_blank(*first)
    {
        s = rest;
    }
    while let [rest @ .., last] = s
        && is_blank(*last)
    {
        s = rest;
    }
    s
}

/// Lines that `bytes` (inside a quoted cell) ends: `\n`, `\r\n` and `\r` count one each.
fn line_ends(bytes: &[u8]) -> usize {
    bytes
        .iter()
        .enumerate()
        .filter(|&(i, &b)| b == b'\n' || (b == b'\r' && bytes.get(i + 1) != Some(&b'\n')))
        .count()
}

/// A quoted cell that opens on this line does not close in the text at hand.
#[derive(Debug)]
struct Unclosed {
    line: usize,
}

impl Unclosed {
    fn error(&self, source: &str) -> anyhow::Error {
        anyhow!(
            "{source}: line {}: a quoted cell opens here and is never closed",
            self.line
        )
    }
}

/// Why a record did not parse: a quoted cell that runs past the text at hand (which more input
/// may close), or an error in the record.
enum Stop {
    Unclosed(Unclosed),
    Error(anyhow::Error),
}

impl From<Unclosed> for Stop {
    fn from(u: Unclosed) -> Self {
        Self::Unclosed(u)
    }
}

impl From<anyhow::Error> for Stop {
    fn from(e: anyhow::Error) -> Self {
        Self::Error(e)
    }
}

/// The table as it is being read: the header once it is known, the columns so far, and the
/// line the next text starts on.
struct Builder<'s> {
    source: &'s str,
    headers: Option<Vec<String>>,
    columns: Vec<Vec<f64>>,
    line: usize,
}

impl<'s> Builder<'s> {
    fn new(source: &'s str) -> Self {
        Self {
            source,
            headers: None,
            columns: Vec::new(),
            line: 1,
        }
    }

    /// Parse the records of `text`, which starts where a record may start and ends at a line
    /// end (or, with `last`, at the end of the input). Returns the bytes used: all of them, or
    /// up to the start of a record whose quoted cell runs past the end (unless `last`, where
    /// that is an error).
    fn feed(&mut self, text: &[u8], last: bool) -> anyhow::Result<usize> {
        let source = self.source;
        let mut scan = Scan {
            buf: text,
            pos: 0,
            line: self.line,
        };
        while scan.next_record() {
            let at = scan;
            let rows = self.columns.first().map_or(0, Vec::len);
            let done = match &self.headers {
                None => header_row(&mut scan, source).map(|h| {
                    self.columns = vec![Vec::new(); h.len()];
                    self.headers = Some(h);
                }),
                Some(headers) => data_row(&mut scan, headers, &mut self.columns, source),
            };
            match done {
                Ok(()) => {}
                Err(Stop::Unclosed(_)) if !last => {
                    // Try this record again with more text.
                    for c in &mut self.columns {
                        c.truncate(rows);
                    }
                    self.line = at.line;
                    return Ok(at.pos);
                }
                Err(Stop::Unclosed(u)) => return Err(u.error(source)),
                Err(Stop::Error(e)) => return Err(e),
            }
        }
        self.line = scan.line;
        Ok(scan.pos)
    }

    fn finish(self) -> anyhow::Result<Table> {
        let source = self.source;
        let Some(headers) = self.headers else {
            bail!("{source}: the header row is empty");
        };
        if self.columns[0].is_empty() {
            bail!("{source}: no data rows after the header");
        }
        Ok(Table {
            headers,
            columns: self.columns,
        })
    }
}

/// A position in the input, with the number of the line it is on.
#[derive(Clone, Copy)]
struct Scan<'a> {
    buf: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Scan<'a> {
    #[inline]
    fn peek(&self) -> Option<u8> {
        self.buf.get(self.pos).copied()
    }

    #[inline]
    fn skip_blanks(&mut self) {
        while self.peek().is_some_and(is_blank) {
            self.pos += 1;
        }
    }

    /// Step over a line end (`\n`, `\r\n` or `\r`) and count it; false if there is none here.
    #[inline]
    fn end_line(&mut self) -> bool {
        match self.peek() {
            Some(b'\n') => self.pos += 1,
            Some(b'\r') => {
                self.pos += 1;
                if self.peek() == Some(b'\n') {
                    self.pos += 1;
                }
            }
            _ => return false,
        }
        self.line += 1;
        true
    }

    /// Skip blank and comment lines; true when a record starts here, false at the end.
    fn next_record(&mut self) -> bool {
        loop {
            match self.peek() {
                None => return false,
                Some(b'#') => {
                    let rest = &self.buf[self.pos..];
                    match rest.iter().position(|&b| b == b'\n' || b == b'\r') {
                        Some(n) => {
                            self.pos += n;
                            self.end_line();
                        }
                        None => {
                            self.pos = self.buf.len();
                            return false;
                        }
                    }
                }
                Some(_) => {
                    let start = self.pos;
                    self.skip_blanks();
                    if self.peek().is_none() {
                        return false;
                    }
                    if !self.end_line() {
                        self.pos = start;
                        return true;
                    }
                }
            }
        }
    }

    /// The fast path: a plain number filling the cell here (blanks around it allowed). On success
    /// the position is left on the comma or line end after it; otherwise it does not move.
    #[inline]
    fn number(&mut self) -> Option<f64> {
        let start = self.pos;
        self.skip_blanks();
        if let Ok((value, n)) = fast_float2::parse_partial::<f64, _>(&self.buf[self.pos..]) {
            self.pos += n;
            self.skip_blanks();
            if self.peek().is_none_or(ends_cell) {
                return Some(value);
            }
        }
        self.pos = start;
        None
    }

    /// One cell, trimmed and unquoted; the position is left on the comma or line end after it.
    fn cell(&mut self) -> Result<Cow<'a, [u8]>, Unclosed> {
        self.skip_blanks();
        if self.peek() != Some(b'"') {
            return Ok(Cow::Borrowed(trim(self.rest_of_cell())));
        }
        let opened = self.line;
        self.pos += 1;
        let mut text = Vec::new();
        loop {
            let rest = &self.buf[self.pos..];
            let Some(n) = rest.iter().position(|&b| b == b'"') else {
                return Err(Unclosed { line: opened });
            };
            self.line += line_ends(&rest[..n]);
            text.extend_from_slice(&rest[..n]);
            self.pos += n + 1;
            if self.peek() == Some(b'"') {
                text.push(b'"');
                self.pos += 1;
            } else {
                break;
            }
        }
        // Anything between the closing quote and the comma is kept as written.
        text.extend_from_slice(self.rest_of_cell());
        Ok(Cow::Owned(trim(&text).to_vec()))
    }

    fn rest_of_cell(&mut self) -> &'a [u8] {
        let rest = &self.buf[self.pos..];
        let n = rest.iter().position(|&b| ends_cell(b)).unwrap_or(rest.len());
        self.pos += n;
        &rest[..n]
    }

    /// Count the cells of the record starting here (which must be the start of a record).
    fn count_cells(mut self) -> Result<usize, Unclosed> {
        let mut n = 0;
        loop {
            self.cell()?;
            n += 1;
            if self.peek() != Some(b',') {
                return Ok(n);
            }
            self.pos += 1;
        }
    }
}

fn header_row(scan: &mut Scan<'_>, source: &str) -> Result<Vec<String>, Stop> {
    let line = scan.line;
    let mut headers = Vec::new();
    loop {
        let cell = scan.cell()?;
        let name = String::from_utf8(cell.into_owned())
            .map_err(|_| anyhow!("{source}: line {line}: the header row is not UTF-8 text"))?;
        headers.push(name);
        if scan.peek() != Some(b',') {
            break;
        }
        scan.pos += 1;
    }
    scan.end_line();
    if headers.iter().all(String::is_empty) {
        return Err(anyhow!("{source}: the header row is empty").into());
    }
    Ok(headers)
}

/// Parse the record starting at `scan` into one value per column.
fn data_row(
    scan: &mut Scan<'_>,
    headers: &[String],
    columns: &mut [Vec<f64>],
    source: &str,
) -> Result<(), Stop> {
    let line = scan.line;
    let row = *scan;
    // A row with the wrong number of cells is reported as such, before any cell in it.
    let wrong_count = || -> Option<Stop> {
        match row.count_cells() {
            Ok(n) if n == headers.len() => None,
            Ok(n) => Some(
                anyhow!(
                    "{source}: line {line}: {n} cells, but the header has {} columns",
                    headers.len()
                )
                .into(),
            ),
            Err(u) => Some(u.into()),
        }
    };
    let count_error =
        || wrong_count().unwrap_or_else(|| anyhow!("{source}: line {line}: malformed row").into());
    for (col, column) in columns.iter_mut().enumerate() {
        if col > 0 {
            if scan.peek() != Some(b',') {
                return Err(count_error());
            }
            scan.pos += 1;
        }
        let start = scan.pos;
        let value = match scan.number() {
            Some(value) => value,
            None => {
                let cell = scan.cell()?;
                match fast_float2::parse::<f64, _>(&*cell) {
                    Ok(value) => value,
                    Err(_) => {
                        if let Some(stop) = wrong_count() {
                            return Err(stop);
                        }
                        return Err(anyhow!(
                            "{source}: line {line}, column '{}': '{}' is not a number",
                            clip(headers[col].as_bytes()),
                            clip(&cell)
                        )
                        .into());
                    }
                }
            }
        };
        if !value.is_finite() {
            if let Some(stop) = wrong_count() {
                return Err(stop);
            }
            scan.pos = start;
            let cell = scan.cell()?;
            return Err(anyhow!(
                "{source}: line {line}, column '{}': value {} is not finite",
                clip(headers[col].as_bytes()),
                clip(&cell)
            )
            .into());
        }
        column.push(value);
    }
    if !scan.end_line() && scan.peek().is_some() {
        return Err(count_error());
    }
    Ok(())
}

/// A numeric CSV writer: the header row once, then rows of numbers in their shortest form that
/// reads back to the same `f64`, through a buffer, with no allocation per cell.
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

impl<W: Write> CsvWriter<W> {
    /// Write the header row to `out` (names with a comma, quote, line end or surrounding
    /// blanks are quoted).
    pub fn new(mut out: W, headers: &[&str]) -> io::Result<Self> {
        let mut line = Vec::new();
        for (i, name) in headers.iter().enumerate() {
            if i > 0 {
                line.push(b',');
            }
            let b = name.as_bytes();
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
        line.push(b'\n');
        out.write_all(&line)?;
        Ok(Self {
            out,
            line,
            digits: ryu::Buffer::new(),
            columns: headers.len(),
        })
    }

    /// Write one row; it must hold one value per header column.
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
    let mut writer = CsvWriter::create(path, headers)?;
    (|| {
        for r in 0..rows {
            writer.row(columns.iter().map(|c| c[r]))?;
        }
        writer.finish()
    })()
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

    /// xorshift64: a seeded source for the generated cases.
    fn xorshift(s: &mut u64) -> u64 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        *s
    }

    fn temp_file(tag: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("shaketable-csv-{tag}-{}.csv", std::process::id()))
    }

    #[test]
    fn quoted_header_names_are_unquoted_and_trimmed() {
        let t = Table::parse(
            "\"t\", \"force, N\" ,\"say \"\"hi\"\"\",  plain \n0,1,2,3\n",
            "x.csv",
        )
        .unwrap();
        assert_eq!(t.headers, ["t", "force, N", "say \"hi\"", "plain"]);
        assert_eq!(t.column("force, N").unwrap(), &[1.0]);
        // Quoted numbers read too.
        let t = Table::parse("a,b\n\"1.5\", \" -2 \"\n", "x.csv").unwrap();
        assert_eq!(t.columns, [vec![1.5], vec![-2.0]]);
    }

    #[test]
    fn comments_blank_lines_and_line_ends_keep_line_numbers() {
        let text = "# exported 2024\nt,u\n\n0,1\n   \n# note\n1,abc\n";
        let err = Table::parse(text, "x.csv").unwrap_err().to_string();
        assert!(
            err.contains("x.csv: line 7, column 'u': 'abc' is not a number"),
            "{err}"
        );
        for text in ["t,u\r\n0,1\r\n1,x\r\n", "t,u\r0,1\r1,x\r"] {
            let err = Table::parse(text, "x.csv").unwrap_err().to_string();
            assert!(err.contains("line 3, column 'u': 'x'"), "{text:?}: {err}");
        }
        let t = Table::parse("\u{feff}t,u\r\n 0 ,\t1\r\n1,2", "x.csv").unwrap();
        assert_eq!(t.headers, ["t", "u"]);
        assert_eq!(t.columns, [vec![0.0, 1.0], vec![1.0, 2.0]]);
    }

    #[test]
    fn wrong_cell_counts_name_the_line_and_both_counts() {
        let err = Table::parse("t,u\n0,1\n0,1,2\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("x.csv: line 3: 3 cells, but the header has 2 columns"),
            "{err}"
        );
        let err = Table::parse("t,u,y\n0,1,2\n1\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("line 3: 1 cells, but the header has 3 columns"),
            "{err}"
        );
        // The count is reported before a bad cell of the same row.
        let err = Table::parse("t,u,y\n0,x\n", "x.csv").unwrap_err().to_string();
        assert!(
            err.contains("line 2: 2 cells, but the header has 3 columns"),
            "{err}"
        );
        let err = Table::parse("t,u\n0,\n", "x.csv").unwrap_err().to_string();
        assert!(err.contains("line 2, column 'u': '' is not a number"), "{err}");
    }

    #[test]
    fn infinities_are_refused_naming_line_and_column() {
        for cell in ["inf", "-Infinity", "1e400"] {
            let err = Table::parse(&format!("t,u\n0,1\n1,{cell}\n"), "x.csv")
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(&format!("line 3, column 'u': value {cell} is not finite")),
                "{err}"
            );
        }
    }

    #[test]
    fn empty_header_only_and_unclosed_inputs_are_errors() {
        let cases: [(&str, &str); 7] = [
            ("", "the header row is empty"),
            ("\n\n  \n# only a comment\n", "the header row is empty"),
            (",,\n1,2,3\n", "the header row is empty"),
            ("t,u\n", "no data rows after the header"),
            ("t,u\n# nothing\n\n", "no data rows after the header"),
            (
                "t,\"u\n0,1\n",
                "line 1: a quoted cell opens here and is never closed",
            ),
            (
                "t,u\n0,\"1\n",
                "line 2: a quoted cell opens here and is never closed",
            ),
        ];
        for (text, want) in cases {
            let err = Table::parse(text, "x.csv").unwrap_err().to_string();
            assert!(
                err.starts_with("x.csv: ") && err.contains(want),
                "{text:?}: {err}"
            );
        }
        let err = Table::parse_bytes(b"t,\xff\xfe\n1,2\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 1: the header row is not UTF-8 text"), "{err}");
    }

    #[test]
    fn long_cells_and_names_are_clipped_in_errors() {
        let long = "7".repeat(50) + &"z".repeat(2_000_000);
        let err = Table::parse(&format!("t,u\n0,{long}\n"), "x.csv")
            .unwrap_err()
            .to_string();
        assert!(err.len() < 160 && err.contains("(2000050 bytes)"), "{err}");
        let name = "n".repeat(10_000);
        let t = Table::parse(&format!("t,{name}\n0,1\n"), "x.csv").unwrap();
        let err = t.column(&name[1..]).unwrap_err().to_string();
        assert!(err.len() < 250, "{err}");
        let err = Table::parse(&format!("t,{name}\n0,x\n"), "x.csv")
            .unwrap_err()
            .to_string();
        assert!(err.len() < 160, "{err}");
    }

    #[test]
    fn binary_junk_is_an_error_not_a_panic() {
        let mut s = 0x2545_F491_4F6C_DD1D;
        for len in [1, 2, 7, 64, 1000, 100_000] {
            for _ in 0..20 {
                let mut junk: Vec<u8> = (0..len).map(|_| xorshift(&mut s) as u8).collect();
                if let Ok(t) = Table::parse_bytes(&junk, "junk.bin") {
                    assert!(t.columns.iter().all(|c| c.len() == t.rows()));
                }
                // Junk under a valid header.
                junk.splice(0..0, b"t,u\n".iter().copied());
                if let Err(e) = Table::parse_bytes(&junk, "junk.bin") {
                    assert!(e.to_string().len() < 250, "{e}");
                }
            }
        }
    }

    #[test]
    fn cells_read_as_the_standard_library_reads_them() {
        let cells = [
            "1",
            "-1",
            "+1",
            ".5",
            "5.",
            "-.5e-3",
            "1e5",
            "1E-5",
            "1e+5",
            "007",
            "0.1",
            "-0",
            "0x10",
            "1_0",
            "e5",
            ".",
            "-",
            "+",
            "1e",
            "1e+",
            "1.2.3",
            "--1",
            "1 2",
            "nan",
            "NaN",
            "inf",
            "+inf",
            "-inf",
            "infinity",
            "1.7976931348623157e308",
            "1.7976931348623159e308",
            "4.9e-324",
            "2e-324",
            "2.2250738585072011e-308",
            "123456789012345678901234567890",
            "0.000000000000000000000000000000000000000000001",
            "3.14159265358979323846264338327950288419716939937510",
        ];
        for cell in cells {
            let got = Table::parse(&format!("a\n{cell}\n"), "x.csv");
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => {
                    let t = got.unwrap_or_else(|e| panic!("{cell}: {e}"));
                    assert_eq!(t.columns[0][0].to_bits(), v.to_bits(), "{cell}");
                }
                Ok(_) => assert!(got.unwrap_err().to_string().contains("not finite"), "{cell}"),
                Err(_) => assert!(got.unwrap_err().to_string().contains("not a number"), "{cell}"),
            }
        }
        // Random finite doubles in the usual spellings.
        let mut s = 0x9E37_79B9_7F4A_7C15;
        let mut text = String::from("a,b,c,d\n");
        let mut want = Vec::new();
        while want.len() < 20_000 {
            let v = f64::from_bits(xorshift(&mut s));
            if v.is_finite() {
                text.push_str(&format!("{v},{v:e},{v:.17e},{:.6}\n", v * 1e-300));
                want.push(v);
            }
        }
        let t = Table::parse(&text, "x.csv").unwrap();
        for (i, v) in want.iter().enumerate() {
            for c in 0..3 {
                assert_eq!(t.columns[c][i].to_bits(), v.to_bits(), "row {i} column {c}");
            }
            let d: f64 = format!("{:.6}", v * 1e-300).parse().unwrap();
            assert_eq!(t.columns[3][i].to_bits(), d.to_bits(), "row {i}");
        }
    }

    #[test]
    fn written_columns_read_back_bit_for_bit() {
        let mut s = 0x1234_5678_9ABC_DEF1;
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            -2.5e-310,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            0.1,
            1.0 / 3.0,
            1e21,
            1e-7,
            123456789.0,
        ];
        let headers = ["t_s", "ref_x", "t1_pose_x", "t1_force_n_X1", "t1_valve_Z4"];
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); headers.len()];
        for r in 0..5_000 {
            columns[0].push(r as f64 * 1e-3);
            for col in &mut columns[1..] {
                let v = f64::from_bits(xorshift(&mut s));
                col.push(if r < specials.len() {
                    specials[r]
                } else if v.is_finite() {
                    v
                } else {
                    (xorshift(&mut s) as f64 / u64::MAX as f64 - 0.5) * 1e5
                });
            }
        }
        let path = temp_file("roundtrip");
        let cols: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
        write_columns(&path, &headers, &cols).unwrap();
        let t = Table::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(t.headers, headers);
        for (got, want) in t.columns.iter().zip(&columns) {
            let got: Vec<u64> = got.iter().map(|v| v.to_bits()).collect();
            let want: Vec<u64> = want.iter().map(|v| v.to_bits()).collect();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn writer_quotes_awkward_names_and_refuses_ragged_input() {
        let mut w = CsvWriter::new(Vec::new(), &["a", "b, c", "say \"hi\""]).unwrap();
        w.row([1.0, -0.5, 1e-9]).unwrap();
        assert!(w.row([1.0]).is_err());
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert_eq!(text, "a,\"b, c\",\"say \"\"hi\"\"\"\n1.0,-0.5,1e-9\n");
        let t = Table::parse(&text, "x.csv").unwrap();
        assert_eq!(t.headers, ["a", "b, c", "say \"hi\""]);
        let path = temp_file("ragged");
        let err = write_columns(&path, &["a", "b"], &[&[1.0, 2.0], &[1.0]]).unwrap_err();
        assert!(err.to_string().contains("'b' has 1 rows"), "{err}");
    }

    #[test]
    fn block_reading_matches_whole_text_parsing() {
        let mut inputs: Vec<Vec<u8>> = [
            "t,u\n0,1\n1,abc\n",
            "# exported\nt,u\n\n0,1\n   \n# note\n1,2\n",
            "\u{feff}t,u\r\n 0 ,\t1\r\n1,2",
            "t,u\r0,1\r1,x\r",
            "\"t\", \"force,\nN\" \n0,\"1\"\n\"2\",\"3\n\"\n",
            "t,u\n0,\"1\n",
            "t,\"u\n0,1\n",
            "t,u,y\n0,1,2\n1\n",
            "t,u\n0,1,2\n",
            "t,u\n0,inf\n",
            "",
            "t,u\n",
            "\u{feff}",
            "\u{feff}a",
        ]
        .iter()
        .map(|s| s.as_bytes().to_vec())
        .collect();
        let mut s = 0x51ED_2701_F00D_CAFE;
        let alphabet = b"0123456789.,,,\"\n\n\r# e-+x";
        for len in [3, 10, 40, 200, 2000] {
            for _ in 0..30 {
                let mut text = b"a,b,c\n".to_vec();
                text.extend((0..len).map(|_| alphabet[xorshift(&mut s) as usize % alphabet.len()]));
                inputs.push(text);
            }
        }
        let mut text = String::from("t,u,y\n");
        for i in 0..3000 {
            text.push_str(&format!("{},{},{}\n", i as f64 * 1e-3, (i as f64).sin(), i % 7));
        }
        inputs.push(text.into_bytes());
        for input in &inputs {
            let whole = Table::parse_bytes(input, "x.csv").map_err(|e| e.to_string());
            for block in [1, 2, 3, 5, 7, 16, 64, 4096] {
                let blocks = Table::read_from(input.as_slice(), "x.csv", block).map_err(|e| e.to_string());
                assert_eq!(
                    blocks,
                    whole,
                    "block {block}: {:?}",
                    String::from_utf8_lossy(input)
                );
            }
        }
    }

    #[test]
    fn a_long_line_is_read_in_linear_time() {
        // 20 MB without a line end, read in 4 kB blocks: quadratic re-scanning would take minutes.
        let mut text = b"t,u\n0,".to_vec();
        text.extend(std::iter::repeat_n(b'7', 20_000_000));
        text.extend_from_slice(b"x\n");
        let err = Table::read_from(text.as_slice(), "x.csv", 4096)
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 2, column 'u'") && err.len() < 160, "{err}");
    }
}
