//! Input limits of the command line: the memory a request may use, and the range checks of
//! numeric flags.
//!
//! Every command estimates, before it allocates, the memory its request needs (a run's
//! recording, a drive's samples, a design's flow series, ...) and refuses a request above the
//! limit with the estimate and how to raise it. The limit is `--max-memory-mb` (any
//! subcommand), else the environment variable [`ENV_MAX_MEMORY_MB`], else
//! [`DEFAULT_MAX_MEMORY_MB`]. Numeric flags are parsed by [`float_in`], [`positive_up_to`] and
//! [`int_in`], whose errors are clap's usage errors (exit status 2) naming the flag.

use std::sync::OnceLock;

use anyhow::bail;
use shaketable::limits::{clip, num};

/// Memory limit when neither the flag nor the environment sets one, MB.
pub const DEFAULT_MAX_MEMORY_MB: u64 = 2048;

/// Environment variable that sets the memory limit, MB.
pub const ENV_MAX_MEMORY_MB: &str = "SHAKETABLE_MAX_MEMORY_MB";

/// Largest memory limit that can be set, MB (16 TB).
pub const MAX_MEMORY_MB: u64 = 16 * 1024 * 1024;

static LIMIT_MB: OnceLock<u64> = OnceLock::new();

/// Set the memory limit for this process (once, from `main`).
pub fn set_max_memory_mb(mb: u64) {
    let _ = LIMIT_MB.set(mb);
}

/// The memory limit, MB.
pub fn max_memory_mb() -> u64 {
    *LIMIT_MB.get().unwrap_or(&DEFAULT_MAX_MEMORY_MB)
}

/// Refuse a request whose estimated memory `bytes` is above the limit. `what` names the request
/// (e.g. "the drive of elcentro.dat"), `how` says how to make it smaller; the error adds the
/// estimate, the limit and how to raise it.
pub fn check_memory(what: &str, bytes: f64, how: &str) -> anyhow::Result<()> {
    let limit_mb = max_memory_mb();
    let mb = bytes / (1024.0 * 1024.0);
    if !(mb.is_finite() && mb <= limit_mb as f64) {
        bail!(
            "{what} would need about {} of memory, more than the limit of {limit_mb} MB; {how}, or raise the limit with --max-memory-mb MB (or {ENV_MAX_MEMORY_MB})",
            human_mb(mb)
        );
    }
    Ok(())
}

/// `1.5e+03 MB`-style text for any size, however large.
fn human_mb(mb: f64) -> String {
    if !mb.is_finite() {
        "an unbounded amount".to_string()
    } else if mb < 100.0 {
        format!("{mb:.1} MB")
    } else if mb < 1e5 {
        format!("{mb:.0} MB")
    } else {
        format!("{mb:.2e} MB")
    }
}

/// Bytes of one supervised run of `samples` controller periods of `period` s on `tables`
/// tables: the recording of every channel (twice, for the copy the report takes, plus the 2 s
/// ramp-down after a trip) and the reference (the estimate `tune-sync` and `commission` use).
pub fn run_bytes(samples: f64, period: f64, tables: usize) -> f64 {
    runs_bytes(samples, period, tables, 1, 1)
}

/// Bytes of `runs` supervised runs sharing one reference of `samples` periods, each recording
/// every `record_every`-th sample (`run`'s estimate; [`run_bytes`] is one run recording all).
pub fn runs_bytes(samples: f64, period: f64, tables: usize, record_every: usize, runs: usize) -> f64 {
    let per_sample = shaketable::experiment::recording::bytes_per_sample(tables) as f64;
    let recorded = samples / record_every.max(1) as f64 + 2.0 / period + 2.0;
    let reference = std::mem::size_of::<shaketable::control::dof_state::DofState>() as f64;
    2.0 * runs.max(1) as f64 * recorded * per_sample + samples * reference
}

/// A float flag in `[lo, hi]` (`unit` for the message, e.g. "s"): the value parser of a clap
/// argument, so an out-of-range value is a usage error naming the flag.
pub fn float_in(
    lo: f64,
    hi: f64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |text: &str| {
        let v = parse_float(text)?;
        if v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(format!("must be from {} to {}{}", num(lo), num(hi), space(unit)))
        }
    }
}

/// A float flag in `(0, hi]`.
pub fn positive_up_to(
    hi: f64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |text: &str| {
        let v = parse_float(text)?;
        if v > 0.0 && v <= hi {
            Ok(v)
        } else {
            Err(format!("must be above 0 and at most {}{}", num(hi), space(unit)))
        }
    }
}

/// The fixed DC gain of an ARX fit, or `free` (no constraint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcGainArg(pub Option<f64>);

/// `--dc-gain G|free`: a finite gain at most [`shaketable::ident::MAX_DC_GAIN`] in magnitude,
/// or `free`.
pub fn dc_gain(text: &str) -> Result<DcGainArg, String> {
    if text.trim().eq_ignore_ascii_case("free") {
        return Ok(DcGainArg(None));
    }
    let v = parse_float(text).map_err(|_| format!("`{}` is neither a number nor `free`", clip(text)))?;
    let max = shaketable::ident::MAX_DC_GAIN;
    if v.abs() <= max {
        Ok(DcGainArg(Some(v)))
    } else {
        Err(format!(
            "must be `free` or a gain from -{} to {}",
            num(max),
            num(max)
        ))
    }
}

/// A whole-number flag in `[lo, hi]`.
pub fn int_in(
    lo: usize,
    hi: usize,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |text: &str| {
        let v: usize = text
            .trim()
            .parse()
            .map_err(|_| format!("`{}` is not a whole number from {lo} to {hi}", clip(text)))?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(format!("must be from {lo} to {hi}"))
        }
    }
}

fn parse_float(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{}` is not a number", clip(text)))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err("must be a finite number".to_string())
    }
}

fn space(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsers_accept_the_range_and_name_it_otherwise() {
        let p = float_in(0.0, 3600.0, "s");
        assert_eq!(p("5").unwrap(), 5.0);
        assert!(p("1e30").unwrap_err().contains("0 to 3600 s"));
        assert!(p("nan").is_err() && p("x").is_err());
        let q = positive_up_to(10.0, "Hz");
        assert!(q("0").is_err() && q("10").is_ok());
        let n = int_in(2, 10);
        assert_eq!(n("3").unwrap(), 3);
        assert!(n("18446744073709551616").unwrap_err().contains("whole number"));
        assert!(n("1").is_err());
    }

    #[test]
    fn the_memory_check_says_the_estimate_and_how_to_raise_the_limit() {
        assert!(check_memory("x", 1e3, "use less").is_ok());
        let e = check_memory("the drive", 1e15, "use a shorter --pad")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("the drive")
                && e.contains("MB")
                && e.contains("--max-memory-mb")
                && e.contains(ENV_MAX_MEMORY_MB),
            "{e}"
        );
        assert!(check_memory("y", f64::INFINITY, "no").is_err());
    }
}
