//! Bounds on what the readers and generators accept, checked before anything is allocated, and
//! the one way errors quote user text.
//!
//! Every count a user can type (samples, periods, orders, tables) is bounded here, so a cast from
//! a float never saturates and no size computation overflows. These bounds are generous (far
//! above any real test); the memory a request needs is estimated and limited by the caller (the
//! command line's `--max-memory-mb`), since only the caller knows how much it may use.

/// Most samples one signal may hold (a 1 kHz record of about 23 days, 16 GB of `f64`): above
/// it a request is refused before any allocation, whatever the memory limit.
pub const MAX_SAMPLES: usize = 2_000_000_000;

/// Shortest sample interval accepted anywhere, s (1 MHz).
pub const MIN_DT_S: f64 = 1e-6;

/// Longest sample interval accepted anywhere, s.
pub const MAX_DT_S: f64 = 10.0;

/// Longest part of a user's text that an error message quotes, in characters.
pub const ECHO_CHARS: usize = 60;

/// At most [`ECHO_CHARS`] characters of `text` for an error message, control characters
/// replaced by U+FFFD; a longer text is cut and ends in `...` and its size in bytes.
pub fn clip(text: &str) -> String {
    clip_bytes(text.as_bytes())
}

/// [`clip`] for bytes that may not be UTF-8 (invalid sequences become U+FFFD).
pub fn clip_bytes(bytes: &[u8]) -> String {
    clip_bytes_to(bytes, ECHO_CHARS)
}

/// Longest message of a parser (e.g. TOML's "unknown field ..., expected one of ...") that an
/// error repeats, in characters.
pub const MESSAGE_CHARS: usize = 400;

/// [`clip`] to `max` characters (at least 4).
pub fn clip_to(text: &str, max: usize) -> String {
    clip_bytes_to(text.as_bytes(), max)
}

fn clip_bytes_to(bytes: &[u8], max: usize) -> String {
    let max = max.max(4);
    let head = &bytes[..bytes.len().min(4 * max)];
    let mut chars: Vec<char> = String::from_utf8_lossy(head).chars().collect();
    let cut = chars.len() > max || head.len() < bytes.len();
    chars.truncate(if cut { max - 3 } else { max });
    let mut out: String = chars
        .into_iter()
        .map(|c| if c.is_control() { '\u{fffd}' } else { c })
        .collect();
    if cut {
        out.push_str(&format!("... ({} bytes)", bytes.len()));
    }
    out
}

/// A TOML error in `text` in a few words: `line L, column C: message: `excerpt``, the message
/// cut at [`MESSAGE_CHARS`] and the excerpt of the line at [`ECHO_CHARS`] characters (from the
/// line's start, or from the error's column when that is far in; TOML's own rendering repeats
/// the whole line, however long).
pub fn toml_error_text(text: &str, err: &toml::de::Error) -> String {
    let message = clip_to(err.message().trim(), MESSAGE_CHARS);
    let Some(span) = err.span() else {
        return message;
    };
    let start = span.start.min(text.len());
    // A span may not fall on a character boundary in text it was not made from.
    let start = (0..=start).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
    let before = &text[..start];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    // The line from its start when the error is near it (the key shows), else from the error.
    let from = if column <= 40 { line_start } else { start };
    let excerpt = text[from..].split(['\n', '\r']).next().unwrap_or("");
    if excerpt.trim().is_empty() {
        format!("line {line}, column {column}: {message}")
    } else {
        format!(
            "line {line}, column {column}: {message}: `{}`",
            clip(excerpt.trim_end())
        )
    }
}

/// A number as an error message shows it: plain decimals for ordinary magnitudes, the
/// exponent form below 1e-4 or from 1e6 on (`1e-300`, not 300 zeros).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Whether `dt` is a sample interval the library accepts: finite, in
/// [[`MIN_DT_S`], [`MAX_DT_S`]].
pub fn dt_in_range(dt: f64) -> bool {
    dt.is_finite() && (MIN_DT_S..=MAX_DT_S).contains(&dt)
}

/// The number of samples `round(duration_s / dt)` when it is finite and at most
/// [`MAX_SAMPLES`], else `None` (the caller names the fields in its error).
pub fn sample_count(duration_s: f64, dt: f64) -> Option<usize> {
    let n = (duration_s / dt).round();
    (n.is_finite() && n >= 0.0 && n <= MAX_SAMPLES as f64).then_some(n as usize)
}

/// The whole number of periods `round(seconds / period_s)` in a span such as a settle time
/// (the samples left out of a run's metrics, the periods of a bench test's settle): the one
/// place a settle time becomes samples. A span that is not finite or not positive has none.
pub fn periods_in(seconds: f64, period_s: f64) -> usize {
    let n = (seconds / period_s).round();
    if n.is_finite() && n > 0.0 {
        n.min(MAX_SAMPLES as f64) as usize
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_keeps_short_text_and_cuts_long_text_with_its_size() {
        assert_eq!(clip("abc"), "abc");
        let long = "x".repeat(1000);
        let c = clip(&long);
        assert!(c.starts_with("xxx") && c.ends_with("... (1000 bytes)"), "{c}");
        assert!(c.chars().count() < ECHO_CHARS + 20);
        assert_eq!(clip("a\u{7}b"), "a\u{fffd}b");
        // Multi-byte characters are never split.
        let wide = "é".repeat(500);
        assert!(clip(&wide).contains("(1000 bytes)"));
    }

    #[test]
    fn toml_errors_are_short_and_point_at_the_place() {
        let text = format!("a = 1\nb = \"x\"\n{} = 3\n", "k".repeat(10_000));
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct T {
            a: i64,
            b: String,
        }
        let e = toml::from_str::<T>(&text).unwrap_err();
        let msg = toml_error_text(&text, &e);
        assert!(msg.starts_with("line 3, column 1:"), "{msg}");
        assert!(msg.len() < 2 * MESSAGE_CHARS, "{}", msg.len());
    }

    #[test]
    fn sample_counts_refuse_what_does_not_fit() {
        assert_eq!(sample_count(1.0, 1e-3), Some(1000));
        assert_eq!(sample_count(1e20, 1e-3), None);
        assert_eq!(sample_count(f64::NAN, 1e-3), None);
        assert_eq!(sample_count(1.0, 0.0), None);
        assert!(dt_in_range(0.02) && !dt_in_range(1e-300) && !dt_in_range(f64::INFINITY));
        assert_eq!(num(1e-300), "1e-300");
        assert_eq!(num(0.02), "0.02");
        assert_eq!(num(1e30), "1e30");
    }

    #[test]
    fn a_settle_time_is_its_rounded_number_of_periods() {
        assert_eq!(periods_in(0.5, 1e-3), 500);
        assert_eq!(periods_in(0.0015, 1e-3), 2);
        assert_eq!(periods_in(0.0, 1e-3), 0);
        assert_eq!(periods_in(f64::NAN, 1e-3), 0);
        assert_eq!(periods_in(-1.0, 1e-3), 0);
    }
}
