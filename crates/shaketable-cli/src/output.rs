//! Output formats shared by the subcommands.

use std::path::Path;

use anyhow::Context;

/// How a subcommand prints its result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// Human-readable text.
    #[default]
    Text,
    /// Machine-readable JSON (SI units), one document on stdout.
    Json,
    /// Markdown.
    Md,
    /// Comma-separated values.
    Csv,
}

/// Print a value as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Create a directory (and parents), with the path in the error.
pub fn ensure_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create directory {}", dir.display()))
}

/// Create `dir` and check that files can be written in it, before any long computation whose
/// results would otherwise be lost at the end (a probe file is created and removed).
pub fn ensure_writable_dir(dir: &Path) -> anyhow::Result<()> {
    ensure_dir(dir)?;
    let probe = dir.join(format!(".shaketable-write-check-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .with_context(|| format!("cannot write in the output directory {}", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// A run that completed with its report written, but in which some controller variants were
/// stopped by the safety interlocks: the command exits with [`EXIT_TRIPPED`], not 0.
#[derive(Debug)]
pub struct VariantsTripped {
    /// Variants that tripped.
    pub tripped: usize,
    /// Variants run.
    pub variants: usize,
    /// Their names, comma-separated.
    pub names: String,
    /// Variants not run because the operator stopped the run before they started, by name.
    pub not_run: Vec<String>,
}

impl std::fmt::Display for VariantsTripped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of {} variant(s) tripped the safety interlocks (report complete): {}",
            self.tripped, self.variants, self.names
        )?;
        if !self.not_run.is_empty() {
            write!(
                f,
                "; not run (stopped by the operator): {}",
                self.not_run.join(", ")
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for VariantsTripped {}

impl VariantsTripped {
    /// `Err(VariantsTripped)` when any of `(name, tripped)` tripped, else `Ok(())`.
    pub fn check<'a>(runs: impl IntoIterator<Item = (&'a str, bool)>) -> anyhow::Result<()> {
        Self::check_with_not_run(runs, &[])
    }

    /// As [`VariantsTripped::check`], with the variants an operator's stop kept from starting
    /// (`not_run`, counted among the variants): any of them also makes it an `Err`.
    pub fn check_with_not_run<'a>(
        runs: impl IntoIterator<Item = (&'a str, bool)>,
        not_run: &[String],
    ) -> anyhow::Result<()> {
        let mut variants = not_run.len();
        let mut names = Vec::new();
        for (name, tripped) in runs {
            variants += 1;
            if tripped {
                names.push(name);
            }
        }
        if names.is_empty() && not_run.is_empty() {
            return Ok(());
        }
        Err(VariantsTripped {
            tripped: names.len(),
            variants,
            names: names.join(", "),
            not_run: not_run.to_vec(),
        }
        .into())
    }
}

/// A procedure the operator stopped (SIGINT/SIGTERM) with its report written for the work done
/// by then: the command exits with [`EXIT_TRIPPED`], as after a trip.
#[derive(Debug)]
pub struct StoppedByOperator {
    /// What the stop kept from being done ("tuned", ...).
    pub what: &'static str,
    /// The items not done, by name.
    pub not_done: Vec<String>,
}

impl std::fmt::Display for StoppedByOperator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "stopped by the operator (report complete for the work done)")?;
        if !self.not_done.is_empty() {
            write!(f, "; not {}: {}", self.what, self.not_done.join(", "))?;
        }
        Ok(())
    }
}

impl std::error::Error for StoppedByOperator {}

impl StoppedByOperator {
    /// `Err(StoppedByOperator)` when the operator `stopped` the procedure, else `Ok(())`.
    pub fn check(stopped: bool, what: &'static str, not_done: &[String]) -> anyhow::Result<()> {
        if !stopped {
            return Ok(());
        }
        Err(StoppedByOperator {
            what,
            not_done: not_done.to_vec(),
        }
        .into())
    }
}

/// Exit status of a completed run in which a variant tripped (documented in `--help`).
pub const EXIT_TRIPPED: u8 = 3;

/// Write a text file, with the path in the error.
pub fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// Read a text file, with the path in the error. A file larger than the memory limit
/// (`--max-memory-mb`) is refused before it is read.
pub fn read_text(path: &Path) -> anyhow::Result<String> {
    if let Ok(meta) = std::fs::metadata(path)
        && meta.is_file()
    {
        crate::limits::check_memory(
            &format!("reading {}", path.display()),
            meta.len() as f64,
            "use a smaller file",
        )?;
    }
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}
