//! Helpers of the property tests of the text readers: arbitrary strings and mutated valid files.

use proptest::prelude::*;

/// Numbers that break naive readers: zeros, negatives, extremes, non-finite, huge counts.
pub const NASTY_NUMBERS: &[&str] = &[
    "0",
    "-1",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "99999999999",
    "12345678901234567890123",
    "1e20",
    "0.5",
    "\"x\"",
    "[]",
    "{}",
];

/// One edit of a text.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// Replace the `k`-th number-looking token with a nasty one.
    Number { k: usize, nasty: usize },
    /// Delete `len` bytes at `at` (a fraction of the text's length, per mille).
    Delete { at: u16, len: u16 },
    /// Insert `text` at `at` (per mille).
    Insert { at: u16, text: String },
    /// Duplicate the line at `at` (per mille).
    DuplicateLine { at: u16 },
    /// Keep only the first `at` per mille.
    Truncate { at: u16 },
}

/// A strategy for one mutation.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (0usize..200, 0usize..NASTY_NUMBERS.len()).prop_map(|(k, nasty)| Mutation::Number { k, nasty }),
        1 => (0u16..1000, 0u16..40).prop_map(|(at, len)| Mutation::Delete { at, len }),
        2 => (0u16..1000, "[ -~\\n]{0,12}").prop_map(|(at, text)| Mutation::Insert { at, text }),
        1 => (0u16..1000).prop_map(|at| Mutation::DuplicateLine { at }),
        1 => (0u16..1000).prop_map(|at| Mutation::Truncate { at }),
    ]
}

/// The byte offset `per_mille` of the way into `text`, moved back to a character boundary.
fn offset(text: &str, per_mille: u16) -> usize {
    let mut i = text.len() * usize::from(per_mille.min(1000)) / 1000;
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// `text` with the mutations applied in turn.
pub fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut s = text.to_string();
    for m in mutations {
        match m {
            Mutation::Number { k, nasty } => {
                let spans: Vec<(usize, usize)> = number_spans(&s);
                if !spans.is_empty() {
                    let (a, b) = spans[k % spans.len()];
                    s.replace_range(a..b, NASTY_NUMBERS[*nasty]);
                }
            }
            Mutation::Delete { at, len } => {
                let a = offset(&s, *at);
                let mut b = (a + usize::from(*len)).min(s.len());
                while !s.is_char_boundary(b) {
                    b -= 1;
                }
                s.replace_range(a..b, "");
            }
            Mutation::Insert { at, text } => {
                let a = offset(&s, *at);
                s.insert_str(a, text);
            }
            Mutation::DuplicateLine { at } => {
                let a = offset(&s, *at);
                let start = s[..a].rfind('\n').map_or(0, |i| i + 1);
                let end = s[a..].find('\n').map_or(s.len(), |i| a + i);
                let line = format!("{}\n", &s[start..end]);
                s.insert_str(start, &line);
            }
            Mutation::Truncate { at } => {
                let a = offset(&s, *at);
                s.truncate(a);
            }
        }
    }
    s
}

/// Byte ranges of the tokens that look like numbers (digits, sign, point, exponent).
fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let bytes = s.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit()
            || ((bytes[i] == b'-' || bytes[i] == b'.') && bytes.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        if starts && !after_word {
            let a = i;
            i += 1;
            while i < bytes.len()
                && (bytes[i].is_ascii_digit() || matches!(bytes[i], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                i += 1;
            }
            spans.push((a, i));
        } else {
            i += 1;
        }
    }
    spans
}
