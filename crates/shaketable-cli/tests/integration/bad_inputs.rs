//! Bad inputs, end to end: every case runs the `shaketable` binary on one bad input (a file
//! of `tests/data/bad-inputs/`, a flag out of its range, a request too large for the memory
//! limit) and checks that it is refused the way a user can act on: exit status 1 (2 for a
//! usage error, from the argument parser), never a panic (101) or an abort (134), within a
//! few seconds, with stderr naming the flag, file, line or field and holding the expected
//! words (a word `1x WORD` must appear exactly once: no error repeats its cause), and short
//! (no input is echoed whole).
//!
//! Placeholders in the arguments: `{bad}` the corpus directory, `{lib}` the library's test
//! data, `{ex}` `examples/`, `{tmp}` a fresh directory of the case (also its working
//! directory), `{big}` a 2.3 MB record, `{token}` a record with a 20 MB token on one line,
//! `{busy}` a UDP address already bound, `{coeffs300}` 300 comma-separated coefficients.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// One bad input and what its refusal must look like.
struct Case {
    /// What the case checks.
    name: &'static str,
    /// Command-line arguments (with the placeholders of the module doc).
    args: &'static [&'static str],
    /// Expected exit status: 1 (error) or 2 (usage error).
    code: i32,
    /// Words stderr must hold (`1x ` prefix: exactly once).
    words: &'static [&'static str],
    /// An environment variable to set.
    env: Option<(&'static str, &'static str)>,
}

/// Longest a case may take (they all fail before any real work: a few milliseconds each).
const CASE_TIMEOUT: Duration = Duration::from_secs(10);

/// Longest stderr a refusal may print, bytes.
const MAX_STDERR: usize = 2000;

const CASES: &[Case] = &[
    Case {
        name: "rig file with a negative mass",
        args: &[
            "run",
            "{bad}/s_ok.toml",
            "--plant",
            "127.0.0.1:9",
            "--rig",
            "{bad}/rig_negative_mass.toml",
        ],
        code: 1,
        words: &["rig_negative_mass.toml", "[[table]] 1", "dof_mass"],
        env: None,
    },
    Case {
        name: "rig file with no table",
        args: &[
            "commission",
            "{bad}/s_ok.toml",
            "--out",
            "{tmp}/c",
            "--plant",
            "127.0.0.1:9",
            "--rig",
            "{bad}/rig_empty.toml",
        ],
        code: 1,
        words: &["rig_empty.toml", "table"],
        env: None,
    },
    Case {
        name: "spectrum periods count u64 max",
        args: &[
            "spectrum",
            "{lib}/elcentro.dat",
            "--periods",
            "0.1:3:18446744073709551615",
        ],
        code: 1,
        words: &["--periods", "count", "10000"],
        env: None,
    },
    Case {
        name: "drive pad 1e30",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--pad",
            "1e30",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--pad", "0 to 3600 s"],
        env: None,
    },
    Case {
        name: "drive record DT 1e-300",
        args: &["drive", "{bad}/r_dt_tiny.at2", "--out", "{tmp}/d.csv"],
        code: 1,
        words: &["r_dt_tiny.at2", "line 1", "1e-300 s"],
        env: None,
    },
    Case {
        name: "identify delay u64 max",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
            "--dt",
            "0.001",
            "--delay",
            "18446744073709551615",
        ],
        code: 2,
        words: &["--delay", "0 to 10000"],
        env: None,
    },
    Case {
        name: "identify na u64 max",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "18446744073709551615",
            "--nb",
            "2",
            "--dt",
            "0.001",
        ],
        code: 2,
        words: &["--na", "0 to 100"],
        env: None,
    },
    Case {
        name: "commission delay u64 max",
        args: &[
            "commission",
            "{ex}/paper-tracking-random.toml",
            "--out",
            "{tmp}/c",
            "--delay",
            "18446744073709551615",
        ],
        code: 2,
        words: &["--delay", "0 to 10000"],
        env: None,
    },
    Case {
        name: "plant-server idle timeout 1e30",
        args: &["plant-server", "--bind", "127.0.0.1:0", "--idle-timeout", "1e30"],
        code: 2,
        words: &["--idle-timeout", "86400 s"],
        env: None,
    },
    Case {
        name: "scenario duration 1e20",
        args: &["run", "{bad}/s_duration_1e20.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["s_duration_1e20.toml", "duration_s", "100000 s"],
        env: None,
    },
    Case {
        name: "spectrum periods count 1e10",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "0.1:3:10000000000"],
        code: 1,
        words: &["--periods", "count 10000000000"],
        env: None,
    },
    Case {
        name: "drive pad 1e9",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--pad",
            "1e9",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--pad", "0 to 3600 s"],
        env: None,
    },
    Case {
        name: "drive dt 1e-9",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--dt",
            "1e-9",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--dt", "1e-6 to 10 s"],
        env: None,
    },
    Case {
        name: "design 99999999999 vertical cylinders",
        args: &["design", "{bad}/d_cyl_huge.toml"],
        code: 1,
        words: &["d_cyl_huge.toml", "cylinders.vertical_cylinders", "1 to 64"],
        env: None,
    },
    Case {
        name: "identify na 100000",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "100000",
            "--nb",
            "2",
            "--dt",
            "0.001",
        ],
        code: 2,
        words: &["--na", "0 to 100"],
        env: None,
    },
    Case {
        name: "control duration 1e12",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--duration",
            "1e12",
        ],
        code: 2,
        words: &["--duration", "100000 s"],
        env: None,
    },
    Case {
        name: "tune-sync duration 1e9",
        args: &["tune-sync", "{bad}/s_ok.toml", "--duration", "1e9"],
        code: 2,
        words: &["--duration", "3600 s"],
        env: None,
    },
    Case {
        name: "run duration 1e7",
        args: &["run", "{bad}/s_duration_1e7.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["duration_s", "longer than 100000 s"],
        env: None,
    },
    Case {
        name: "run 100000000 tables",
        args: &["run", "{bad}/s_num_tables_huge.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["num_tables", "at most 64"],
        env: None,
    },
    Case {
        name: "frf nperseg 1e9",
        args: &[
            "frf",
            "{lib}/analysis_frf_example.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--fs",
            "1000",
            "--nperseg",
            "1000000000",
        ],
        code: 2,
        words: &["--nperseg", "8 to 16777216"],
        env: None,
    },
    Case {
        name: "frf nperseg above the rows",
        args: &[
            "frf",
            "{lib}/analysis_frf_example.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--fs",
            "1000",
            "--nperseg",
            "10000000",
        ],
        code: 1,
        words: &["--nperseg 10000000", "8192 rows"],
        env: None,
    },
    Case {
        name: "plant period 1e-7",
        args: &["run", "{bad}/s_period_tiny.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["[plant]", "period", "1e-5 to 0.1 s"],
        env: None,
    },
    Case {
        name: "drive pad 1e6",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--pad",
            "1e6",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--pad", "0 to 3600 s"],
        env: None,
    },
    Case {
        name: "drive memory estimate",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--pad",
            "3600",
            "--dt",
            "1e-5",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &[
            "would need about",
            "MB of memory",
            "--max-memory-mb",
            "SHAKETABLE_MAX_MEMORY_MB",
            "--pad",
        ],
        env: None,
    },
    Case {
        name: "spectrum periods count 1e8",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "0.1:3:100000000"],
        code: 1,
        words: &["--periods", "count 100000000"],
        env: None,
    },
    Case {
        name: "control rate 1e-9",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--rate",
            "1e-9",
        ],
        code: 2,
        words: &["--rate", "1 to 100000 Hz"],
        env: None,
    },
    Case {
        name: "run memory estimate",
        args: &["run", "{bad}/s_memory.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &[
            "s_memory.toml",
            "would need about",
            "--max-memory-mb",
            "duration_s",
        ],
        env: None,
    },
    Case {
        name: "max-memory-mb flag applies",
        args: &[
            "--max-memory-mb",
            "1",
            "drive",
            "{lib}/elcentro.dat",
            "--pad",
            "100",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &["limit of 1 MB"],
        env: None,
    },
    Case {
        name: "max-memory env var applies",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--pad",
            "100",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &["limit of 1 MB"],
        env: Some(("SHAKETABLE_MAX_MEMORY_MB", "1")),
    },
    Case {
        name: "max-memory-mb zero",
        args: &["--max-memory-mb", "0", "design"],
        code: 2,
        words: &["--max-memory-mb"],
        env: None,
    },
    Case {
        name: "max-memory env not a number",
        args: &["design"],
        code: 2,
        words: &["max-memory-mb"],
        env: Some(("SHAKETABLE_MAX_MEMORY_MB", "lots")),
    },
    Case {
        name: "file larger than the memory limit",
        args: &["--max-memory-mb", "1", "spectrum", "{big}", "--dt", "0.01"],
        code: 1,
        words: &["reading", "big.txt", "limit of 1 MB"],
        env: None,
    },
    Case {
        name: "identify segment 0",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
            "--dt",
            "0.001",
            "--segment",
            "0",
        ],
        code: 2,
        words: &["--segment", "8 to 10000000"],
        env: None,
    },
    Case {
        name: "design record of one point",
        args: &["design", "--record", "{bad}/r_one_point.txt"],
        code: 1,
        words: &["r_one_point.txt", "at least 2 samples"],
        env: None,
    },
    Case {
        name: "design record of zeros",
        args: &["design", "--record", "{bad}/r_zeros.txt"],
        code: 1,
        words: &["r_zeros.txt", "peak velocity is 0"],
        env: None,
    },
    Case {
        name: "spectrum periods 1e-300:1e300",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "1e-300:1e300:5"],
        code: 1,
        words: &["--periods", "1e-300 s", "0.001 to 1000 s"],
        env: None,
    },
    Case {
        name: "spectrum compare zero record",
        args: &[
            "spectrum",
            "{lib}/elcentro.dat",
            "--compare",
            "{bad}/r_zeros.txt",
            "--periods",
            "0.1,1",
        ],
        code: 1,
        words: &["--compare", "r_zeros.txt", "all zeros"],
        env: None,
    },
    Case {
        name: "params model dt 0.01 in a 1 ms loop",
        args: &["run", "{bad}/s_params_dt.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["model[0]", "dt = 0.01 s", "0.001 s"],
        env: None,
    },
    Case {
        name: "inverse model with another dt",
        args: &["inverse", "--model", "paper-gd", "--dt", "0.01"],
        code: 1,
        words: &["--dt 0.01", "0.001 s"],
        env: None,
    },
    Case {
        name: "inverse empty coefficient",
        args: &["inverse", "--num", "1,,2", "--den", "1,-0.5"],
        code: 1,
        words: &["--num", "item 2", "empty"],
        env: None,
    },
    Case {
        name: "inverse empty den coefficient",
        args: &["inverse", "--num", "1", "--den", "1,-0.5,"],
        code: 1,
        words: &["--den", "item 3", "empty"],
        env: None,
    },
    Case {
        name: "tune-valves design spec",
        args: &["tune-valves", "{ex}/design-paper.toml"],
        code: 1,
        words: &["design-paper.toml", "unknown key `cylinders`"],
        env: None,
    },
    Case {
        name: "tune-valves misspelled plant key",
        args: &["tune-valves", "{bad}/pl_misspelled.toml"],
        code: 1,
        words: &["pl_misspelled.toml", "num_tabels"],
        env: None,
    },
    Case {
        name: "tune-valves misspelled table",
        args: &["tune-valves", "{bad}/pl_top_misspelled.toml"],
        code: 1,
        words: &["pl_top_misspelled.toml", "unknown key `plnt`"],
        env: None,
    },
    Case {
        name: "demo csv",
        args: &["demo", "--format", "csv", "--out", "{tmp}/demo"],
        code: 1,
        words: &["--format csv", "demo"],
        env: None,
    },
    Case {
        name: "record NPTS negative",
        args: &["spectrum", "{bad}/r_npts_negative.at2"],
        code: 1,
        words: &["r_npts_negative.at2", "line 1", "`-5`", "whole number"],
        env: None,
    },
    Case {
        name: "record NPTS of 23 digits",
        args: &["spectrum", "{bad}/r_npts_huge.at2"],
        code: 1,
        words: &["r_npts_huge.at2", "12345678901234567890123", "whole number"],
        env: None,
    },
    Case {
        name: "record VELOCITY header",
        args: &["spectrum", "{bad}/r_velocity.vt2"],
        code: 1,
        words: &[
            "r_velocity.vt2",
            "line 3",
            "VELOCITY TIME SERIES",
            "acceleration record in g",
        ],
        env: None,
    },
    Case {
        name: "record DISPLACEMENT header",
        args: &["drive", "{bad}/r_displacement.dt2", "--out", "{tmp}/d.csv"],
        code: 1,
        words: &["DISPLACEMENT", "acceleration record in g"],
        env: None,
    },
    Case {
        name: "record in cm/s/s",
        args: &["design", "--record", "{bad}/r_cms2.at2"],
        code: 1,
        words: &["CM/S/S", "acceleration record in g"],
        env: None,
    },
    Case {
        name: "duplicate variant names",
        args: &["run", "{bad}/s_dup_variants.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["variant[1].name", "also the name of variant[0]"],
        env: None,
    },
    Case {
        name: "variant names with one slug",
        args: &["run", "{bad}/s_slug_collision.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["variant[1].name", "variant[0].name", "base-loop.csv"],
        env: None,
    },
    Case {
        name: "scenario name leaves the directory",
        args: &["run", "{bad}/s_name_traversal.toml"],
        code: 1,
        words: &["field `name`", "../../x", "`/`"],
        env: None,
    },
    Case {
        name: "tune-sync scenario name leaves the directory",
        args: &["tune-sync", "{bad}/s_name_traversal.toml"],
        code: 1,
        words: &["field `name`"],
        env: None,
    },
    Case {
        name: "control scenario name leaves the directory",
        args: &["control", "--plant", "127.0.0.1:9", "{bad}/s_name_traversal.toml"],
        code: 1,
        words: &["field `name`"],
        env: None,
    },
    Case {
        name: "model not finite said once",
        args: &["run", "{bad}/s_params_nan.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["1x not finite"],
        env: None,
    },
    Case {
        name: "record --dt 0 names the flag, not line 0",
        args: &["spectrum", "{bad}/r_no_dt.txt", "--dt", "0"],
        code: 2,
        words: &["--dt"],
        env: None,
    },
    Case {
        name: "band upper below lower in percent",
        args: &[
            "spectrum",
            "{lib}/elcentro.dat",
            "--compare",
            "{lib}/elcentro.dat",
            "--band",
            "30,-10",
            "--periods",
            "0.1",
        ],
        code: 1,
        words: &["--band", "30 %"],
        env: None,
    },
    Case {
        name: "band upper negative in percent",
        args: &[
            "spectrum",
            "{lib}/elcentro.dat",
            "--compare",
            "{lib}/elcentro.dat",
            "--band",
            "-10,-30",
            "--periods",
            "0.1",
        ],
        code: 1,
        words: &["--band", "-30 %"],
        env: None,
    },
    Case {
        name: "long token quoted short",
        args: &["spectrum", "{token}"],
        code: 1,
        words: &["token.txt", "line 3", "non-numeric", "bytes)"],
        env: None,
    },
    Case {
        name: "record DT 0",
        args: &["spectrum", "{bad}/r_dt_zero.at2"],
        code: 1,
        words: &["r_dt_zero.at2", "line 1", "sample interval 0 s"],
        env: None,
    },
    Case {
        name: "record DT 1e6",
        args: &["spectrum", "{bad}/r_dt_huge.at2"],
        code: 1,
        words: &["r_dt_huge.at2", "1e6 s"],
        env: None,
    },
    Case {
        name: "record NPTS mismatch",
        args: &["spectrum", "{bad}/r_npts_mismatch.at2"],
        code: 1,
        words: &["NPTS = 10", "3 values"],
        env: None,
    },
    Case {
        name: "record non-numeric",
        args: &["spectrum", "{bad}/r_nonnumeric.txt"],
        code: 1,
        words: &["r_nonnumeric.txt", "line 3", "`abc`"],
        env: None,
    },
    Case {
        name: "record NaN",
        args: &["drive", "{bad}/r_nan.txt", "--out", "{tmp}/d.csv"],
        code: 1,
        words: &["r_nan.txt", "line 3", "non-finite"],
        env: None,
    },
    Case {
        name: "record infinite",
        args: &["design", "--record", "{bad}/r_inf.txt"],
        code: 1,
        words: &["r_inf.txt", "line 3", "non-finite"],
        env: None,
    },
    Case {
        name: "record empty",
        args: &["spectrum", "{bad}/r_empty.txt", "--dt", "0.01"],
        code: 1,
        words: &["r_empty.txt", "no acceleration values"],
        env: None,
    },
    Case {
        name: "record header only",
        args: &["spectrum", "{bad}/r_header_only.at2"],
        code: 1,
        words: &["r_header_only.at2", "no acceleration values"],
        env: None,
    },
    Case {
        name: "record without dt",
        args: &["spectrum", "{bad}/r_no_dt.txt"],
        code: 1,
        words: &["r_no_dt.txt", "no sample interval"],
        env: None,
    },
    Case {
        name: "record uneven time",
        args: &["spectrum", "{bad}/r_uneven.txt"],
        code: 1,
        words: &["r_uneven.txt", "line 3", "uneven time step"],
        env: None,
    },
    Case {
        name: "record two-column dt 1e-9",
        args: &["spectrum", "{bad}/r_two_col_tiny_dt.txt"],
        code: 1,
        words: &["r_two_col_tiny_dt.txt", "outside 1e-6 to 10 s"],
        env: None,
    },
    Case {
        name: "record time backwards",
        args: &["spectrum", "{bad}/r_two_col_backwards.txt"],
        code: 1,
        words: &["r_two_col_backwards.txt", "uneven time step"],
        env: None,
    },
    Case {
        name: "record missing",
        args: &["spectrum", "{bad}/no-such.at2"],
        code: 1,
        words: &["cannot read", "no-such.at2"],
        env: None,
    },
    Case {
        name: "record dt conflict",
        args: &["spectrum", "{bad}/r_uneven.txt", "--dt", "0.5"],
        code: 1,
        words: &["r_uneven.txt"],
        env: None,
    },
    Case {
        name: "spectrum of a valid record against a zero one",
        args: &[
            "spectrum",
            "{bad}/r_ok.at2",
            "--compare",
            "{bad}/r_zeros.txt",
            "--periods",
            "0.1,0.5",
        ],
        code: 1,
        words: &["--compare", "r_zeros.txt", "all zeros"],
        env: None,
    },
    Case {
        name: "drive of a valid record with a high-pass above its Nyquist frequency",
        args: &[
            "drive",
            "{bad}/r_ok.at2",
            "--highpass",
            "80",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &["r_ok.at2", "highpass_hz", "Nyquist frequency 50 Hz"],
        env: None,
    },
    Case {
        name: "run format csv",
        args: &["run", "{bad}/s_ok.toml", "--format", "csv", "--out", "{tmp}/o"],
        code: 1,
        words: &["--format", "text or json"],
        env: None,
    },
    Case {
        name: "control format md",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--format",
            "md",
        ],
        code: 1,
        words: &["--format", "text or json"],
        env: None,
    },
    Case {
        name: "plant-server format csv",
        args: &["plant-server", "--bind", "127.0.0.1:0", "--format", "csv"],
        code: 1,
        words: &["--format", "text or json"],
        env: None,
    },
    Case {
        name: "drive format csv",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--format",
            "csv",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &["--format csv", "--out"],
        env: None,
    },
    Case {
        name: "a long record at a short period is a memory refusal",
        args: &["run", "{bad}/s_record_long.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["r_long_dt.txt", "would need about", "--max-memory-mb"],
        env: None,
    },
    Case {
        name: "tune-sync of a long record at a short period is a memory refusal",
        args: &["tune-sync", "{bad}/s_record_long.toml", "--duration", "1"],
        code: 1,
        words: &["would need about", "shorter record"],
        env: None,
    },
    Case {
        name: "drive one point",
        args: &["drive", "{bad}/r_one_point.txt", "--out", "{tmp}/d.csv"],
        code: 1,
        words: &["at least 2"],
        env: None,
    },
    Case {
        name: "drive all zeros",
        args: &["drive", "{bad}/r_zeros.txt", "--out", "{tmp}/d.csv"],
        code: 1,
        words: &["all zeros"],
        env: None,
    },
    Case {
        name: "spectrum damping 1",
        args: &["spectrum", "{lib}/elcentro.dat", "--damping", "1"],
        code: 2,
        words: &["--damping", "0 to 0.99"],
        env: None,
    },
    Case {
        name: "spectrum damping nan",
        args: &["spectrum", "{lib}/elcentro.dat", "--damping", "nan"],
        code: 2,
        words: &["--damping", "finite"],
        env: None,
    },
    Case {
        name: "spectrum periods list item bad",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "0.1,x,0.3"],
        code: 1,
        words: &["--periods", "item 2", "'x'"],
        env: None,
    },
    Case {
        name: "spectrum periods zero count",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "0.1:3:0"],
        code: 1,
        words: &["--periods", "count 0"],
        env: None,
    },
    Case {
        name: "spectrum periods start above stop",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "3:0.1:5"],
        code: 1,
        words: &["--periods", "start 3 is not below stop 0.1"],
        env: None,
    },
    Case {
        name: "spectrum periods four parts",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "0.1:3:5:7"],
        code: 1,
        words: &["--periods", "start:stop:count"],
        env: None,
    },
    Case {
        name: "spectrum period 1e300",
        args: &["spectrum", "{lib}/elcentro.dat", "--periods", "1e300"],
        code: 1,
        words: &["--periods", "1e300 s"],
        env: None,
    },
    Case {
        name: "spectrum band one number",
        args: &[
            "spectrum",
            "{lib}/elcentro.dat",
            "--band",
            "10",
            "--compare",
            "{lib}/elcentro.dat",
            "--periods",
            "0.1",
        ],
        code: 1,
        words: &["--band", "LOWER,UPPER"],
        env: None,
    },
    Case {
        name: "spectrum band not a number",
        args: &[
            "spectrum",
            "{lib}/elcentro.dat",
            "--band",
            "a,b",
            "--compare",
            "{lib}/elcentro.dat",
            "--periods",
            "0.1",
        ],
        code: 1,
        words: &["--band", "'a'"],
        env: None,
    },
    Case {
        name: "spectrum dt negative",
        args: &["spectrum", "{lib}/elcentro.dat", "--dt=-1"],
        code: 2,
        words: &["--dt"],
        env: None,
    },
    Case {
        name: "spectrum compare missing file",
        args: &[
            "spectrum",
            "{lib}/elcentro.dat",
            "--compare",
            "{bad}/nope.at2",
            "--periods",
            "0.1",
        ],
        code: 1,
        words: &["cannot read", "nope.at2"],
        env: None,
    },
    Case {
        name: "drive scale 0",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--scale",
            "0",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--scale", "above 0"],
        env: None,
    },
    Case {
        name: "drive target pga 1e9",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--target-pga",
            "1e9",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--target-pga", "100 g"],
        env: None,
    },
    Case {
        name: "drive highpass order 0",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--highpass-order",
            "0",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--highpass-order", "1 to 8"],
        env: None,
    },
    Case {
        name: "drive baseline order 99",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--baseline-order",
            "99",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--baseline-order", "0 to 6"],
        env: None,
    },
    Case {
        name: "drive highpass above Nyquist",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--highpass",
            "40",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &["highpass_hz", "Nyquist"],
        env: None,
    },
    Case {
        name: "drive taper negative",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--taper=-1",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--taper"],
        env: None,
    },
    Case {
        name: "drive taper longer than the drive",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--taper",
            "3000",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &["taper_s"],
        env: None,
    },
    Case {
        name: "drive stroke 0",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--stroke",
            "0",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--stroke"],
        env: None,
    },
    Case {
        name: "drive scale and target pga",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--scale",
            "2",
            "--target-pga",
            "0.3",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 2,
        words: &["--scale", "--target-pga"],
        env: None,
    },
    Case {
        name: "drive over the stroke",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--scale",
            "50",
            "--out",
            "{tmp}/d.csv",
        ],
        code: 1,
        words: &["exceeds the table's", "--fit"],
        env: None,
    },
    Case {
        name: "drive out unwritable",
        args: &[
            "drive",
            "{lib}/elcentro.dat",
            "--fit",
            "--out",
            "/proc/nope/d.csv",
        ],
        code: 1,
        words: &["/proc/nope"],
        env: None,
    },
    Case {
        name: "design zero horizontal cylinders",
        args: &["design", "{bad}/d_cyl_zero.toml"],
        code: 1,
        words: &["horizontal_cylinders_per_direction", "1 to 64"],
        env: None,
    },
    Case {
        name: "design 1000 tables",
        args: &["design", "{bad}/d_tables_huge.toml"],
        code: 1,
        words: &["power_supply.number_of_tables"],
        env: None,
    },
    Case {
        name: "design unknown key",
        args: &["design", "{bad}/d_unknown_key.toml"],
        code: 1,
        words: &["d_unknown_key.toml", "table_mass"],
        env: None,
    },
    Case {
        name: "design unknown section",
        args: &["design", "{bad}/d_unknown_section.toml"],
        code: 1,
        words: &["d_unknown_section.toml", "tabel"],
        env: None,
    },
    Case {
        name: "design negative mass",
        args: &["design", "{bad}/d_negative_mass.toml"],
        code: 1,
        words: &["table.table_mass_t"],
        env: None,
    },
    Case {
        name: "design fraction above 1",
        args: &["design", "{bad}/d_fraction.toml"],
        code: 1,
        words: &["cylinders.dynamic_force_fraction", "1.5"],
        env: None,
    },
    Case {
        name: "design rod thicker than bore",
        args: &["design", "{bad}/d_rod_thicker.toml"],
        code: 1,
        words: &["cylinders.horizontal_rod_mm", "thinner"],
        env: None,
    },
    Case {
        name: "design band reversed",
        args: &["design", "{bad}/d_band.toml"],
        code: 1,
        words: &["table.max_frequency_hz"],
        env: None,
    },
    Case {
        name: "design not toml",
        args: &["design", "{bad}/d_not_toml.toml"],
        code: 1,
        words: &["d_not_toml.toml"],
        env: None,
    },
    Case {
        name: "design wrong type",
        args: &["design", "{bad}/d_wrong_type.toml"],
        code: 1,
        words: &["d_wrong_type.toml", "table_mass_t"],
        env: None,
    },
    Case {
        name: "design dt 1e-9",
        args: &["design", "--record", "{bad}/r_no_dt.txt", "--dt", "1e-9"],
        code: 2,
        words: &["--dt"],
        env: None,
    },
    Case {
        name: "design record velocity",
        args: &["design", "--record", "{bad}/r_velocity.vt2"],
        code: 1,
        words: &["VELOCITY"],
        env: None,
    },
    Case {
        name: "design spec missing",
        args: &["design", "{bad}/no-such-spec.toml"],
        code: 1,
        words: &["cannot read", "no-such-spec.toml"],
        env: None,
    },
    Case {
        name: "scenario negative duration",
        args: &["run", "{bad}/s_duration_negative.toml"],
        code: 1,
        words: &["duration_s", "positive"],
        env: None,
    },
    Case {
        name: "scenario NaN duration",
        args: &["run", "{bad}/s_duration_nan.toml"],
        code: 1,
        words: &["duration_s"],
        env: None,
    },
    Case {
        name: "scenario duration a string",
        args: &["run", "{bad}/s_duration_string.toml"],
        code: 1,
        words: &["s_duration_string.toml", "duration_s"],
        env: None,
    },
    Case {
        name: "scenario settle longer than the run",
        args: &["run", "{bad}/s_settle_too_long.toml"],
        code: 1,
        words: &["settle_s"],
        env: None,
    },
    Case {
        name: "scenario zero tables",
        args: &["run", "{bad}/s_num_tables_zero.toml"],
        code: 1,
        words: &["num_tables", "at least one table"],
        env: None,
    },
    Case {
        name: "scenario period 5 s",
        args: &["run", "{bad}/s_period_huge.toml"],
        code: 1,
        words: &["period", "1e-5 to 0.1 s"],
        env: None,
    },
    Case {
        name: "scenario plant unknown field",
        args: &["run", "{bad}/s_plant_unknown.toml"],
        code: 1,
        words: &["[plant]", "periode"],
        env: None,
    },
    Case {
        name: "scenario empty name",
        args: &["run", "{bad}/s_name_empty.toml"],
        code: 1,
        words: &["field `name`", "empty"],
        env: None,
    },
    Case {
        name: "scenario long name",
        args: &["run", "{bad}/s_name_long.toml"],
        code: 1,
        words: &["field `name`", "100 characters"],
        env: None,
    },
    Case {
        name: "variant name with a slash",
        args: &["run", "{bad}/s_variant_name_slash.toml"],
        code: 1,
        words: &["variant[0].name", "`/`"],
        env: None,
    },
    Case {
        name: "variant name without letters",
        args: &["run", "{bad}/s_slug_empty.toml"],
        code: 1,
        words: &["variant[0].name", "no letter or digit"],
        env: None,
    },
    Case {
        name: "variant unknown key",
        args: &["run", "{bad}/s_variant_unknown_key.toml"],
        code: 1,
        words: &["s_variant_unknown_key.toml", "colour"],
        env: None,
    },
    Case {
        name: "scenario unknown top-level key",
        args: &["run", "{bad}/s_unknown_top_key.toml"],
        code: 1,
        words: &["duraton_s"],
        env: None,
    },
    Case {
        name: "scenario unknown DOF",
        args: &["run", "{bad}/s_unknown_dof.toml"],
        code: 1,
        words: &["reference.w", "unknown DOF"],
        env: None,
    },
    Case {
        name: "scenario sine at 0 Hz",
        args: &["run", "{bad}/s_freq_zero.toml"],
        code: 1,
        words: &["reference.z.freq_hz"],
        env: None,
    },
    Case {
        name: "scenario random band reversed",
        args: &["run", "{bad}/s_random_band.toml"],
        code: 1,
        words: &["reference.z.f2_hz", "above f1_hz"],
        env: None,
    },
    Case {
        name: "scenario record missing",
        args: &["run", "{bad}/s_record_missing.toml"],
        code: 1,
        words: &["no-such-record.at2"],
        env: None,
    },
    Case {
        name: "scenario record negative pad",
        args: &["run", "{bad}/s_record_pad_negative.toml"],
        code: 1,
        words: &["reference.z.pad_s", "0 to 3600 s"],
        env: None,
    },
    Case {
        name: "scenario record nan taper",
        args: &["run", "{bad}/s_record_taper_nan.toml"],
        code: 1,
        words: &["reference.z.taper_s", "0 to 3600 s", "NaN"],
        env: None,
    },
    Case {
        name: "scenario record window after its end",
        args: &["run", "{bad}/s_record_window_late.toml"],
        code: 1,
        words: &["reference.z", "start_s = 1 s", "record's end (0.07 s)"],
        env: None,
    },
    Case {
        name: "scenario record window reversed",
        args: &["run", "{bad}/s_record_window_reversed.toml"],
        code: 1,
        words: &["reference.z.end_s", "after start_s (0.05 s)"],
        env: None,
    },
    Case {
        name: "scenario record unknown resampling",
        args: &["run", "{bad}/s_record_resample.toml"],
        code: 1,
        words: &["s_record_resample.toml", "cubic", "band-limited", "linear"],
        env: None,
    },
    Case {
        name: "scenario record fit not a boolean",
        args: &["run", "{bad}/s_record_fit_string.toml"],
        code: 1,
        words: &["s_record_fit_string.toml", "fit", "bool"],
        env: None,
    },
    Case {
        name: "scenario record fit fraction above one",
        args: &["run", "{bad}/s_record_fit_fraction.toml"],
        code: 1,
        words: &["reference.z.fit_fraction", "(0, 1]", "1.5"],
        env: None,
    },
    Case {
        name: "scenario drive missing",
        args: &["run", "{bad}/s_drive_missing.toml"],
        code: 1,
        words: &["reference.z.file", "no-such-drive.csv"],
        env: None,
    },
    Case {
        name: "scenario drive holds nan",
        args: &["run", "{bad}/s_drive_nan.toml"],
        code: 1,
        words: &[
            "reference.z.file",
            "c_drive_nan.csv: line 4",
            "column pos is not finite",
        ],
        env: None,
    },
    Case {
        name: "scenario drive with other columns",
        args: &["run", "{bad}/s_drive_header.toml"],
        code: 1,
        words: &["c_drive_header.csv: line 1", "t,pos,vel,acc"],
        env: None,
    },
    Case {
        name: "scenario drive over the stroke",
        args: &["run", "{bad}/s_drive_over.toml"],
        code: 1,
        words: &[
            "reference.z (file c_drive_over.csv)",
            "stroke limit on z at t = 0.49",
            "needs 0.1200 m",
            "allows 0.1000 m",
            "drive --fit",
        ],
        env: None,
    },
    Case {
        name: "scenario drive on a rotation",
        args: &["run", "{bad}/s_drive_rotation.toml"],
        code: 1,
        words: &["reference.rx", "translations only"],
        env: None,
    },
    Case {
        name: "scenario record is a velocity",
        args: &["run", "{bad}/s_record_velocity.toml"],
        code: 1,
        words: &["r_velocity.vt2", "VELOCITY"],
        env: None,
    },
    Case {
        name: "scenario without variants",
        args: &["run", "{bad}/s_no_variant.toml"],
        code: 1,
        words: &["[[variant]]"],
        env: None,
    },
    Case {
        name: "scenario not TOML",
        args: &["run", "{bad}/s_not_toml.toml"],
        code: 1,
        words: &["s_not_toml.toml", "invalid scenario"],
        env: None,
    },
    Case {
        name: "scenario interlock limit 0",
        args: &["run", "{bad}/s_interlock_zero.toml"],
        code: 1,
        words: &["interlock.velocity_ms"],
        env: None,
    },
    Case {
        name: "scenario plot window reversed",
        args: &["run", "{bad}/s_plot_window.toml"],
        code: 1,
        words: &["plot_window_s"],
        env: None,
    },
    Case {
        name: "scenario negative f_q",
        args: &["run", "{bad}/s_f_q_negative.toml"],
        code: 1,
        words: &["variant[0].tracking.f_q_hz"],
        env: None,
    },
    Case {
        name: "scenario params file missing",
        args: &["run", "{bad}/s_params_missing.toml"],
        code: 1,
        words: &["cannot read", "no-such-params.toml"],
        env: None,
    },
    Case {
        name: "scenario params unknown key",
        args: &["run", "{bad}/s_params_unknown.toml"],
        code: 1,
        words: &["p_unknown.toml", "beat"],
        env: None,
    },
    Case {
        name: "scenario sync without gains",
        args: &["run", "{bad}/s_sync_no_gains.toml", "--out", "{tmp}/o"],
        code: 1,
        words: &["tune-sync"],
        env: None,
    },
    Case {
        name: "scenario missing",
        args: &["run", "{bad}/no-such-scenario.toml"],
        code: 1,
        words: &["cannot read", "no-such-scenario.toml"],
        env: None,
    },
    Case {
        name: "run duration 0",
        args: &["run", "{bad}/s_ok.toml", "--duration", "0"],
        code: 2,
        words: &["--duration", "above 0"],
        env: None,
    },
    Case {
        name: "run duration shorter than two periods",
        args: &[
            "run",
            "{bad}/s_ok.toml",
            "--duration",
            "0.0005",
            "--out",
            "{tmp}/o",
        ],
        code: 1,
        words: &["shorter than two controller periods"],
        env: None,
    },
    Case {
        name: "run params override missing",
        args: &["run", "{bad}/s_ok.toml", "--params", "{bad}/nope.toml"],
        code: 1,
        words: &["cannot read", "nope.toml"],
        env: None,
    },
    Case {
        name: "run seed not a number",
        args: &["run", "{bad}/s_ok.toml", "--seed=-1"],
        code: 2,
        words: &["--seed"],
        env: None,
    },
    Case {
        name: "run format unknown",
        args: &["run", "{bad}/s_ok.toml", "--format", "xml"],
        code: 2,
        words: &["--format"],
        env: None,
    },
    Case {
        name: "run out unwritable",
        args: &["run", "{bad}/s_ok.toml", "--out", "/proc/nope"],
        code: 1,
        words: &["/proc/nope"],
        env: None,
    },
    Case {
        name: "control bad scenario",
        args: &["control", "--plant", "127.0.0.1:9", "{bad}/s_period_tiny.toml"],
        code: 1,
        words: &["period"],
        env: None,
    },
    Case {
        name: "control rate 0",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--rate",
            "0",
        ],
        code: 2,
        words: &["--rate"],
        env: None,
    },
    Case {
        name: "control priority 1000",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--rt-priority",
            "1000",
        ],
        code: 2,
        words: &["--rt-priority"],
        env: None,
    },
    Case {
        name: "control ramp 1e9",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--ramp",
            "1e9",
        ],
        code: 2,
        words: &["--ramp", "60 s"],
        env: None,
    },
    Case {
        name: "control reply timeout 0",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--reply-timeout-us",
            "0",
        ],
        code: 2,
        words: &["--reply-timeout-us"],
        env: None,
    },
    Case {
        name: "control unknown variant",
        args: &[
            "control",
            "--plant",
            "127.0.0.1:9",
            "{bad}/s_ok.toml",
            "--variant",
            "nope",
        ],
        code: 1,
        words: &["no variant named `nope`"],
        env: None,
    },
    Case {
        name: "control duplicate variants",
        args: &["control", "--plant", "127.0.0.1:9", "{bad}/s_dup_variants.toml"],
        code: 1,
        words: &["variant[1].name"],
        env: None,
    },
    Case {
        name: "plant-server idle timeout 0",
        args: &["plant-server", "--idle-timeout", "0"],
        code: 2,
        words: &["--idle-timeout"],
        env: None,
    },
    Case {
        name: "plant-server bad scenario",
        args: &[
            "plant-server",
            "--bind",
            "127.0.0.1:0",
            "{bad}/s_num_tables_huge.toml",
        ],
        code: 1,
        words: &["num_tables"],
        env: None,
    },
    Case {
        name: "plant-server plant period 0",
        args: &["plant-server", "--bind", "127.0.0.1:0", "{bad}/pl_period.toml"],
        code: 1,
        words: &["pl_period.toml", "period"],
        env: None,
    },
    Case {
        name: "plant-server 1000 tables",
        args: &["plant-server", "--bind", "127.0.0.1:0", "{bad}/pl_tables.toml"],
        code: 1,
        words: &["num_tables"],
        env: None,
    },
    Case {
        name: "plant-server bad address",
        args: &["plant-server", "--bind", "not-an-address"],
        code: 1,
        words: &["not-an-address"],
        env: None,
    },
    Case {
        name: "plant-server address in use said once",
        args: &["plant-server", "--bind", "{busy}"],
        code: 1,
        words: &["1x os error 98", "Address already in use"],
        env: None,
    },
    Case {
        name: "tune-sync max evaluations 0",
        args: &["tune-sync", "{bad}/s_ok.toml", "--max-evaluations", "0"],
        code: 2,
        words: &["--max-evaluations"],
        env: None,
    },
    Case {
        name: "tune-sync single table",
        args: &["tune-sync", "{bad}/s_single_table_sync.toml", "--duration", "0.5"],
        code: 1,
        words: &["table"],
        env: None,
    },
    Case {
        name: "tune-sync bad out file",
        args: &["tune-sync", "{bad}/s_ok.toml", "--out", "{bad}/d_not_toml.toml"],
        code: 1,
        words: &["d_not_toml.toml"],
        env: None,
    },
    Case {
        name: "tune-sync format md",
        args: &["tune-sync", "{bad}/s_ok.toml", "--format", "md"],
        code: 1,
        words: &["--format"],
        env: None,
    },
    Case {
        name: "tune-sync unknown scenario key",
        args: &["tune-sync", "{bad}/s_unknown_top_key.toml"],
        code: 1,
        words: &["duraton_s"],
        env: None,
    },
    Case {
        name: "commission na 1000",
        args: &[
            "commission",
            "{bad}/s_ok.toml",
            "--out",
            "{tmp}/c",
            "--na",
            "1000",
        ],
        code: 2,
        words: &["--na", "0 to 100"],
        env: None,
    },
    Case {
        name: "commission nb 0",
        args: &["commission", "{bad}/s_ok.toml", "--out", "{tmp}/c", "--nb", "0"],
        code: 2,
        words: &["--nb", "1 to 100"],
        env: None,
    },
    Case {
        name: "commission ident duration 1e9",
        args: &[
            "commission",
            "{bad}/s_ok.toml",
            "--out",
            "{tmp}/c",
            "--ident-duration",
            "1e9",
        ],
        code: 2,
        words: &["--ident-duration", "600 s"],
        env: None,
    },
    Case {
        name: "commission f_q 0",
        args: &["commission", "{bad}/s_ok.toml", "--out", "{tmp}/c", "--f-q", "0"],
        code: 2,
        words: &["--f-q"],
        env: None,
    },
    Case {
        name: "commission ident f2 above Nyquist",
        args: &[
            "commission",
            "{ex}/paper-tracking-random.toml",
            "--out",
            "{tmp}/c",
            "--ident-f2",
            "5000",
        ],
        code: 1,
        words: &["f2_hz", "Nyquist"],
        env: None,
    },
    Case {
        name: "commission bad scenario",
        args: &["commission", "{bad}/s_dup_variants.toml", "--out", "{tmp}/c"],
        code: 1,
        words: &["variant[1].name"],
        env: None,
    },
    Case {
        name: "sweep unknown parameter",
        args: &[
            "sweep",
            "{bad}/s_ok.toml",
            "--out",
            "{tmp}/s",
            "--param",
            "nope=1:2",
        ],
        code: 2,
        words: &["nope"],
        env: None,
    },
    Case {
        name: "sweep bad scenario",
        args: &["sweep", "{bad}/s_period_tiny.toml", "--out", "{tmp}/s"],
        code: 1,
        words: &["period"],
        env: None,
    },
    Case {
        name: "sweep duration 1e12",
        args: &[
            "sweep",
            "{bad}/s_ok.toml",
            "--out",
            "{tmp}/s",
            "--duration",
            "1e12",
        ],
        code: 1,
        words: &["duration"],
        env: None,
    },
    Case {
        name: "identify no dt",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
        ],
        code: 1,
        words: &["--dt"],
        env: None,
    },
    Case {
        name: "identify missing column",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "nope",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
            "--dt",
            "0.001",
        ],
        code: 1,
        words: &["--input", "'nope'"],
        env: None,
    },
    Case {
        name: "identify nb 0",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "0",
            "--dt",
            "0.001",
        ],
        code: 2,
        words: &["--nb", "1 to 100"],
        env: None,
    },
    Case {
        name: "identify forgetting 2",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
            "--dt",
            "0.001",
            "--forgetting",
            "2",
        ],
        code: 2,
        words: &["--forgetting"],
        env: None,
    },
    Case {
        name: "identify too few samples",
        args: &[
            "identify",
            "{bad}/c_short.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "4",
            "--nb",
            "4",
            "--dt",
            "0.001",
        ],
        code: 1,
        words: &["c_short.csv", "too few"],
        env: None,
    },
    Case {
        name: "identify delay longer than the data",
        args: &[
            "identify",
            "{bad}/c_short.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "1",
            "--nb",
            "1",
            "--delay",
            "5000",
            "--dt",
            "0.001",
        ],
        code: 1,
        words: &["too few"],
        env: None,
    },
    Case {
        name: "identify freq above Nyquist",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
            "--dt",
            "0.001",
            "--freqs",
            "600",
        ],
        code: 1,
        words: &["--freqs", "600 Hz"],
        env: None,
    },
    Case {
        name: "identify non-numeric cell",
        args: &[
            "identify",
            "{bad}/c_nonnumeric.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "1",
            "--nb",
            "1",
            "--dt",
            "0.001",
        ],
        code: 1,
        words: &["c_nonnumeric.csv", "line 3", "abc"],
        env: None,
    },
    Case {
        name: "identify ragged row",
        args: &[
            "identify",
            "{bad}/c_ragged.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "1",
            "--nb",
            "1",
            "--dt",
            "0.001",
        ],
        code: 1,
        words: &["c_ragged.csv", "line 3"],
        env: None,
    },
    Case {
        name: "identify header only",
        args: &[
            "identify",
            "{bad}/c_header_only.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "1",
            "--nb",
            "1",
            "--dt",
            "0.001",
        ],
        code: 1,
        words: &["no data rows"],
        env: None,
    },
    Case {
        name: "identify uneven time",
        args: &[
            "identify",
            "{bad}/c_uneven_time.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--na",
            "1",
            "--nb",
            "1",
            "--time",
            "t",
        ],
        code: 1,
        words: &["uneven sampling"],
        env: None,
    },
    Case {
        name: "identify format csv",
        args: &[
            "identify",
            "{lib}/tracking_gd_random.csv",
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
            "--dt",
            "0.001",
            "--format",
            "csv",
        ],
        code: 1,
        words: &["--format csv"],
        env: None,
    },
    Case {
        name: "frf no rate",
        args: &[
            "frf",
            "{lib}/analysis_frf_example.csv",
            "--input",
            "u",
            "--output",
            "y",
        ],
        code: 1,
        words: &["--fs"],
        env: None,
    },
    Case {
        name: "frf fs 0",
        args: &[
            "frf",
            "{lib}/analysis_frf_example.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--fs",
            "0",
        ],
        code: 2,
        words: &["--fs"],
        env: None,
    },
    Case {
        name: "frf nperseg 4",
        args: &[
            "frf",
            "{lib}/analysis_frf_example.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--fs",
            "1000",
            "--nperseg",
            "4",
        ],
        code: 2,
        words: &["--nperseg"],
        env: None,
    },
    Case {
        name: "frf constant input",
        args: &[
            "frf",
            "{bad}/c_constant.csv",
            "--input",
            "u",
            "--output",
            "y",
            "--fs",
            "1000",
            "--nperseg",
            "16",
        ],
        code: 1,
        words: &["c_constant.csv", "constant"],
        env: None,
    },
    Case {
        name: "frf missing column",
        args: &[
            "frf",
            "{lib}/analysis_frf_example.csv",
            "--input",
            "nope",
            "--output",
            "y",
            "--fs",
            "1000",
        ],
        code: 1,
        words: &["'nope'"],
        env: None,
    },
    Case {
        name: "frf fs disagrees with time",
        args: &[
            "frf",
            "{bad}/c_constant.csv",
            "--input",
            "y",
            "--output",
            "y",
            "--time",
            "t",
            "--fs",
            "5",
        ],
        code: 1,
        words: &["--fs 5"],
        env: None,
    },
    Case {
        name: "inverse num not a number",
        args: &["inverse", "--num", "1,x", "--den", "1"],
        code: 1,
        words: &["--num", "coefficient 2", "'x'"],
        env: None,
    },
    Case {
        name: "inverse num infinite",
        args: &["inverse", "--num", "1,inf", "--den", "1"],
        code: 1,
        words: &["--num", "not finite"],
        env: None,
    },
    Case {
        name: "inverse 300 coefficients",
        args: &["inverse", "--num", "{coeffs300}", "--den", "1"],
        code: 1,
        words: &["--num", "more than 200"],
        env: None,
    },
    Case {
        name: "inverse den zero",
        args: &["inverse", "--num", "1", "--den", "0"],
        code: 1,
        words: &["invalid model"],
        env: None,
    },
    Case {
        name: "inverse dt 0",
        args: &["inverse", "--num", "1", "--den", "1", "--dt", "0"],
        code: 2,
        words: &["--dt"],
        env: None,
    },
    Case {
        name: "inverse freq above Nyquist",
        args: &["inverse", "--model", "paper-gd", "--freqs", "1000"],
        code: 1,
        words: &["--freqs", "1000 Hz"],
        env: None,
    },
    Case {
        name: "inverse no model",
        args: &["inverse"],
        code: 2,
        words: &["--num"],
        env: None,
    },
    Case {
        name: "tune-valves target 0 Hz",
        args: &["tune-valves", "--target-hz", "0"],
        code: 2,
        words: &["--target-hz"],
        env: None,
    },
    Case {
        name: "tune-valves table out of range",
        args: &["tune-valves", "--table", "7"],
        code: 1,
        words: &["--table 7"],
        env: None,
    },
    Case {
        name: "tune-valves scenario with a bad key",
        args: &["tune-valves", "{bad}/s_variant_unknown_key.toml"],
        code: 1,
        words: &["colour"],
        env: None,
    },
    Case {
        name: "tune-valves scenario bad plant",
        args: &["tune-valves", "{bad}/s_num_tables_huge.toml"],
        code: 1,
        words: &["num_tables"],
        env: None,
    },
    Case {
        name: "unknown subcommand",
        args: &["shake"],
        code: 2,
        words: &["shake"],
        env: None,
    },
    Case {
        name: "unknown flag",
        args: &["design", "--bogus"],
        code: 2,
        words: &["--bogus"],
        env: None,
    },
];

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Files the placeholders `{big}` and `{token}` name, written once.
fn generated_files(root: &Path) -> (PathBuf, PathBuf) {
    let big = root.join("big.txt");
    let mut text = String::from("DT= 0.01\n");
    for _ in 0..600_000 {
        text.push_str("0.1\n");
    }
    std::fs::write(&big, text).unwrap();
    let token = root.join("token.txt");
    let mut text = String::from("DT= 0.01\n0.1\n0.2 ");
    text.push_str(&"x".repeat(20_000_000));
    text.push('\n');
    std::fs::write(&token, text).unwrap();
    (big, token)
}

/// Run one case; `Err` says what went wrong.
fn run_case(case: &Case, root: &Path, subst: &[(&str, String)], k: usize) -> Result<(), String> {
    let tmp = root.join(format!("case-{k}"));
    std::fs::create_dir_all(&tmp).unwrap();
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| {
            let mut a = a.replace("{tmp}", &tmp.display().to_string());
            for (key, value) in subst {
                a = a.replace(key, value);
            }
            a
        })
        .collect();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_shaketable"));
    cmd.args(&args)
        .current_dir(&tmp)
        .env_remove("SHAKETABLE_MAX_MEMORY_MB")
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some((key, value)) = case.env {
        cmd.env(key, value);
    }
    let start = Instant::now();
    let mut child = cmd.spawn().map_err(|e| format!("cannot start: {e}"))?;
    let mut pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut buf = Vec::new();
        let _ = pipe.read_to_end(&mut buf);
        buf
    });
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > CASE_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("still running after {CASE_TIMEOUT:?}: {args:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = String::from_utf8_lossy(&reader.join().unwrap()).into_owned();
    let shown = stderr.chars().take(600).collect::<String>();
    match status.code() {
        Some(code) if code == case.code => {}
        other => {
            return Err(format!(
                "exit status {other:?}, expected {} ({args:?}); stderr: {shown}",
                case.code
            ));
        }
    }
    if stderr.len() > MAX_STDERR {
        return Err(format!("stderr of {} bytes: {shown}", stderr.len()));
    }
    if stderr.contains("panicked") {
        return Err(format!("panicked: {shown}"));
    }
    for word in case.words {
        let ok = match word.strip_prefix("1x ") {
            Some(once) => stderr.matches(once).count() == 1,
            None => stderr.contains(word),
        };
        if !ok {
            return Err(format!("stderr lacks `{word}`: {shown}"));
        }
    }
    Ok(())
}

#[test]
fn every_bad_input_is_refused_with_a_clear_error() {
    let root = std::env::temp_dir().join(format!("shaketable-bad-inputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let (big, token) = generated_files(&root);
    let busy = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let ws = workspace();
    let subst = vec![
        (
            "{bad}",
            ws.join("crates/shaketable-cli/tests/data/bad-inputs")
                .display()
                .to_string(),
        ),
        (
            "{lib}",
            ws.join("crates/shaketable/tests/data").display().to_string(),
        ),
        ("{ex}", ws.join("examples").display().to_string()),
        ("{big}", big.display().to_string()),
        ("{token}", token.display().to_string()),
        ("{busy}", busy.local_addr().unwrap().to_string()),
        ("{coeffs300}", vec!["0.1"; 300].join(",")),
    ];
    assert!(CASES.len() >= 100, "{} cases", CASES.len());
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = CASES.get(k) else { break };
                    if let Err(e) = run_case(case, &root, &subst, k) {
                        failures.lock().unwrap().push(format!("{}: {e}", case.name));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    let _ = std::fs::remove_dir_all(&root);
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n")
    );
    assert!(start.elapsed() < Duration::from_secs(60), "{:?}", start.elapsed());
}

#[test]
fn case_names_are_distinct_and_every_corpus_file_is_used() {
    let mut names: Vec<&str> = CASES.iter().map(|c| c.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), CASES.len(), "two cases share a name");
    let dir = workspace().join("crates/shaketable-cli/tests/data/bad-inputs");
    let used: String = CASES
        .iter()
        .flat_map(|c| c.args.iter().copied())
        .collect::<Vec<_>>()
        .join(" ");
    // Files named only by other corpus files (a scenario's record or parameter file).
    let indirect = [
        "r_velocity.vt2",
        "r_long_dt.txt",
        "p_dt.toml",
        "p_nan.toml",
        "p_unknown.toml",
        "c_drive_over.csv",
        "c_drive_nan.csv",
        "c_drive_header.csv",
        "README.md",
    ];
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            used.contains(&format!("{{bad}}/{name}")) || indirect.contains(&name.as_str()),
            "{name} is in the corpus but no case uses it"
        );
    }
}
