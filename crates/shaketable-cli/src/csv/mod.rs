//! Reading and writing CSV tables (numeric columns; text cells too on the writing side) with
//! errors that name the file, row and column.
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
//! The writer formats every number in its shortest form that reads back to the same `f64`
//! (`ryu`), a row at a time into a buffered file; rows of text cells (numbers formatted by the
//! caller, names) are written by the same writer. A name or a text cell is double-quoted when
//! it holds a comma, a quote or a line end, or begins or ends with a blank, so that the reader
//! gives it back as it was.

mod reader;
mod writer;

#[cfg(test)]
mod tests;

pub use reader::Table;
pub use writer::{text_table, write_columns, write_rows};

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
