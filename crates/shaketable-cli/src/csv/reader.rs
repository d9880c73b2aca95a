//! The reader: a state machine over the bytes, a block at a time, into numeric columns.

use std::borrow::Cow;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use anyhow::{Context, anyhow, bail};

use super::{clip, ends_cell, is_blank, trim};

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
