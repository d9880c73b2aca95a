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
    let head = &bytes[..bytes.len().min(4 * ECHO_CHARS)];
    let mut chars: Vec<char> = String::from_utf8_lossy(head).chars().collect();
    let cut = chars.len() > ECHO_CHARS || head.len() < bytes.len();
    chars.truncate(if cut { ECHO_CHARS - 3 } else { ECHO_CHARS });
    let mut out: String = chars
        .into_iter()
        .map(|c| if c.is_control() { '\u{fffd}' } else { c })
        .collect();
    if cut {
        out.push_str(&format!("... ({} bytes)", bytes.len()));
    }
    out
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
}
