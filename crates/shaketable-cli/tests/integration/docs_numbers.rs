//! The results pages cannot drift from the code: every result the README and the docs quote from
//! the demo, or from a `run` of an example, is compared here with what the program prints now, at
//! the precision the page writes it (a page's "0.0492" must be a value in [0.04915, 0.04925]).
//!
//! Sources: `shaketable demo --format json` (the paper's tables with ours beside them) and
//! `shaketable run EXAMPLE --format json`. The README's "What the demo shows" block is read
//! row by row; the other quotations (the README's reading of the demo, docs/results.md,
//! docs/commands.md and the results pages) are listed in [`CLAIMS`], each an exact fragment of
//! the page and the values its numbers stand for, in order. A page edited so that a fragment
//! does not appear fails too: the list names what to update.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn json_of(args: &[&str]) -> Value {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success() || out.status.code() == Some(3),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn demo() -> &'static Value {
    static DEMO: OnceLock<Value> = OnceLock::new();
    DEMO.get_or_init(|| {
        let out = std::env::temp_dir().join(format!("shaketable-docs-demo-{}", std::process::id()));
        let v = json_of(&[
            "demo",
            "--format",
            "json",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        let _ = std::fs::remove_dir_all(&out);
        v
    })
}

fn run(example: &str) -> Value {
    static RUNS: OnceLock<std::sync::Mutex<HashMap<String, Value>>> = OnceLock::new();
    let runs = RUNS.get_or_init(Default::default);
    if let Some(v) = runs.lock().unwrap().get(example) {
        return v.clone();
    }
    let out = std::env::temp_dir().join(format!("shaketable-docs-run-{}", std::process::id()));
    let scenario = repo().join("examples").join(example);
    let v = json_of(&[
        "run",
        scenario.to_str().unwrap(),
        "--no-csv",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let _ = std::fs::remove_dir_all(&out);
    runs.lock().unwrap().insert(example.to_string(), v.clone());
    v
}

/// Where a quoted number comes from.
#[derive(Debug, Clone, Copy)]
enum Src {
    /// The demo table whose title starts with the string: its row, its "ours" column.
    Demo(&'static str, usize, usize),
    /// `run examples/<file>`: the JSON pointer in the document, times the factor (1e3: m -> mm).
    Run(&'static str, &'static str, f64),
    /// `run examples/<file>`: the number at the first JSON pointer over the one at the second
    /// (a ratio to the traditional variant).
    RunRatio(&'static str, &'static str, &'static str),
    /// The paper's own number, quoted beside ours (not checked here).
    Paper,
    /// A number of the test's description (an amplitude, a frequency), not a result.
    Given,
}

fn value(src: Src) -> Option<f64> {
    Some(match src {
        Src::Paper | Src::Given => return None,
        Src::Demo(title, row, col) => {
            let table = demo()
                .as_array()
                .unwrap()
                .iter()
                .find(|t| t["title"].as_str().unwrap().starts_with(title))
                .unwrap_or_else(|| panic!("no demo table `{title}`"));
            table["rows"][row]["ours"][col]
                .as_f64()
                .unwrap_or_else(|| panic!("demo `{title}` row {row} column {col}"))
        }
        Src::Run(example, pointer, factor) => {
            run(example)
                .pointer(pointer)
                .and_then(Value::as_f64)
                .unwrap_or_else(|| panic!("run {example}: no number at {pointer}"))
                * factor
        }
        Src::RunRatio(example, over, under) => {
            value(Src::Run(example, over, 1.0))? / value(Src::Run(example, under, 1.0))?
        }
    })
}

/// The numbers written in `text`, each with half a unit of its last written digit.
fn numbers(text: &str) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit() && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric()));
        if !starts {
            i += 1;
            continue;
        }
        let start = i;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        let mut decimals = 0i32;
        if i + 1 < bytes.len() && bytes[i] == b'.' && bytes[i + 1].is_ascii_digit() {
            i += 1;
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
                decimals += 1;
            }
        }
        let mantissa_end = i;
        let mut exponent = 0i32;
        if i + 1 < bytes.len() && bytes[i] == b'e' && (bytes[i + 1].is_ascii_digit() || bytes[i + 1] == b'-')
        {
            let e_start = i + 1;
            i += 2;
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            exponent = text[e_start..i].parse().unwrap();
        }
        let mantissa: f64 = text[start..mantissa_end].parse().unwrap();
        let scale = 10f64.powi(exponent);
        out.push((mantissa * scale, 0.5 * 10f64.powi(-decimals) * scale));
    }
    out
}

fn check(place: &str, written: &str, sources: &[Src], failures: &mut Vec<String>) {
    let nums = numbers(written);
    if nums.len() != sources.len() {
        failures.push(format!(
            "{place}: `{written}` holds {} numbers, {} sources listed",
            nums.len(),
            sources.len()
        ));
        return;
    }
    for ((n, half), src) in nums.iter().zip(sources) {
        let Some(v) = value(*src) else { continue };
        if (v - n).abs() > half * (1.0 + 1e-9) {
            failures.push(format!(
                "{place}: `{written}` says {n}, the program gives {v} ({src:?})"
            ));
        }
    }
}

/// Quotations of results outside the README's demo block: (file, exact fragment, the values
/// of its numbers in order).
const CLAIMS: &[(&str, &str, &[Src])] = &[
    (
        "README.md",
        "maximum 0.85 -> 0.32 mm (paper 1.30 -> 0.30 mm)",
        &[
            Src::Demo("Fig. 18", 0, 0),
            Src::Demo("Fig. 18", 0, 1),
            Src::Paper,
            Src::Paper,
        ],
    ),
    (
        "README.md",
        "falls further than the paper's (71 vs 2000 N)",
        &[Src::Demo("Table 2", 3, 1), Src::Paper],
    ),
    (
        "crates/shaketable/src/plant/spreads.rs",
        "error of 0.850 mm (paper 1.301 mm) and a random (±1 mm, 0.1-30 Hz) one of 0.0492 mm RMS,\n/// 0.1782 mm max",
        &[
            Src::Demo("Fig. 18", 0, 0),
            Src::Paper,
            Src::Given,
            Src::Given,
            Src::Given,
            Src::Demo("Table 5", 1, 0),
            Src::Demo("Table 5", 0, 0),
        ],
    ),
    (
        "docs/results.md",
        "Without sync control a 2 mm 12 Hz sine then gives 0.850 mm",
        &[Src::Given, Src::Given, Src::Demo("Fig. 18", 0, 0)],
    ),
    (
        "docs/results.md",
        "the ±1 mm random test 0.0492 mm RMS / 0.1782 mm max",
        &[Src::Given, Src::Demo("Table 5", 1, 0), Src::Demo("Table 5", 0, 0)],
    ),
    (
        "docs/results.md",
        "| random, RMS [mm] | 0.0854 / 0.056 / 0.0089 | 0.0492 / 0.0229 / 0.0222 |",
        &[
            // The paper's three, then ours.
            Src::Paper,
            Src::Paper,
            Src::Paper,
            Src::Demo("Table 5", 1, 0),
            Src::Demo("Table 5", 1, 1),
            Src::Demo("Table 5", 1, 2),
        ],
    ),
    (
        "docs/results.md",
        "horizontal output 8.66e4 -> 771 -> 755 N",
        &[
            Src::Demo("Table 2", 0, 0),
            Src::Demo("Table 2", 0, 1),
            Src::Demo("Table 2", 0, 2),
        ],
    ),
    (
        "docs/plant.md",
        "| 12 Hz 2 mm sine, max sync error, no sync | 1.301 mm | **0.850 mm**",
        &[Src::Given, Src::Given, Src::Paper, Src::Demo("Fig. 18", 0, 0)],
    ),
    (
        "docs/plant.md",
        "| 0.2888 / 0.0854 mm | 0.1782 / 0.0492 mm |",
        &[
            Src::Paper,
            Src::Paper,
            Src::Demo("Table 5", 0, 0),
            Src::Demo("Table 5", 1, 0),
        ],
    ),
    (
        "docs/sync-results.md",
        "| random, none | 0.2888 | 0.0854 | 0.1782 | 0.0492 |",
        &[
            Src::Paper,
            Src::Paper,
            Src::Run("paper-sync-random.toml", "/variants/0/sync/max/z", 1e3),
            Src::Run("paper-sync-random.toml", "/variants/0/sync/rms/z", 1e3),
        ],
    ),
    (
        "docs/sync-results.md",
        "| random, SMC | 0.1994 | 0.056 | 0.0763 | 0.0229 |",
        &[
            Src::Paper,
            Src::Paper,
            Src::Run("paper-sync-random.toml", "/variants/1/sync/max/z", 1e3),
            Src::Run("paper-sync-random.toml", "/variants/1/sync/rms/z", 1e3),
        ],
    ),
    (
        "docs/sync-results.md",
        "| random, ASMC | 0.0306 | 0.0089 | 0.0782 | 0.0222 |",
        &[
            Src::Paper,
            Src::Paper,
            Src::Run("paper-sync-random.toml", "/variants/2/sync/max/z", 1e3),
            Src::Run("paper-sync-random.toml", "/variants/2/sync/rms/z", 1e3),
        ],
    ),
    (
        "docs/sync-results.md",
        "| 12 Hz sine, none | 1.301 | | 0.8503 | 0.5584 |",
        &[
            Src::Given,
            Src::Paper,
            Src::Run("paper-sync-sine-12hz.toml", "/variants/0/sync/max/z", 1e3),
            Src::Run("paper-sync-sine-12hz.toml", "/variants/0/sync/rms/z", 1e3),
        ],
    ),
    (
        "docs/base-results.md",
        "| horizontal output | 2.8e4 | 500 | 500 | 8.66e4 | 771 | 755 |",
        &[
            Src::Paper,
            Src::Paper,
            Src::Paper,
            Src::Run(
                "paper-ifs-gbc-static.toml",
                "/variants/0/forces/horizontal_output_max_n",
                1.0,
            ),
            Src::Run(
                "paper-ifs-gbc-static.toml",
                "/variants/1/forces/horizontal_output_max_n",
                1.0,
            ),
            Src::Run(
                "paper-ifs-gbc-static.toml",
                "/variants/2/forces/horizontal_output_max_n",
                1.0,
            ),
        ],
    ),
    (
        "docs/commands.md",
        "random RMS 0.0513 / 0.0406 mm delay-compensated",
        &[
            Src::Run(
                "paper-tracking-random.toml",
                "/variants/2/tracking_delay_compensated/tracking/0/rms/z",
                1e3,
            ),
            Src::Run(
                "paper-tracking-random.toml",
                "/variants/2/tracking_delay_compensated/tracking/1/rms/z",
                1e3,
            ),
        ],
    ),
    (
        "docs/commands.md",
        "against 0.0311 / 0.1294 mm plain",
        &[
            Src::Run("paper-tracking-random.toml", "/variants/2/tracking/0/rms/z", 1e3),
            Src::Run("paper-tracking-random.toml", "/variants/2/tracking/1/rms/z", 1e3),
        ],
    ),
    (
        "docs/tracking-results.md",
        "| traditional | 0.3641 / 0.3708 | | 2.1161 / 2.1407 | |",
        &[
            Src::Run("paper-tracking-random.toml", "/variants/0/tracking/0/rms/z", 1e3),
            Src::Run("paper-tracking-random.toml", "/variants/0/tracking/1/rms/z", 1e3),
            Src::Run(
                "paper-tracking-sine-20hz.toml",
                "/variants/0/tracking/0/max/z",
                1e3,
            ),
            Src::Run(
                "paper-tracking-sine-20hz.toml",
                "/variants/0/tracking/1/max/z",
                1e3,
            ),
        ],
    ),
    (
        "docs/tracking-results.md",
        "| **preview + DOB (ours, 8 Hz commissioned)** | **0.0525 / 0.0370** | **0.144 / 0.100** | **0.1804 / 0.1585** | **0.085 / 0.074** |",
        &[
            Src::Run("paper-tracking-random.toml", "/variants/3/observer/f_q_hz", 1.0),
            Src::Run("paper-tracking-random.toml", "/variants/3/tracking/0/rms/z", 1e3),
            Src::Run("paper-tracking-random.toml", "/variants/3/tracking/1/rms/z", 1e3),
            Src::RunRatio(
                "paper-tracking-random.toml",
                "/variants/3/tracking/0/rms/z",
                "/variants/0/tracking/0/rms/z",
            ),
            Src::RunRatio(
                "paper-tracking-random.toml",
                "/variants/3/tracking/1/rms/z",
                "/variants/0/tracking/1/rms/z",
            ),
            Src::Run(
                "paper-tracking-sine-20hz.toml",
                "/variants/3/tracking/0/max/z",
                1e3,
            ),
            Src::Run(
                "paper-tracking-sine-20hz.toml",
                "/variants/3/tracking/1/max/z",
                1e3,
            ),
            Src::RunRatio(
                "paper-tracking-sine-20hz.toml",
                "/variants/3/tracking/0/max/z",
                "/variants/0/tracking/0/max/z",
            ),
            Src::RunRatio(
                "paper-tracking-sine-20hz.toml",
                "/variants/3/tracking/1/max/z",
                "/variants/0/tracking/1/max/z",
            ),
        ],
    ),
    (
        "docs/tracking-results.md",
        "| FF + DOB (proposed, 6 Hz commissioned) | 0.0311 / 0.1294 |",
        &[
            Src::Run("paper-tracking-random.toml", "/variants/2/observer/f_q_hz", 1.0),
            Src::Run("paper-tracking-random.toml", "/variants/2/tracking/0/rms/z", 1e3),
            Src::Run("paper-tracking-random.toml", "/variants/2/tracking/1/rms/z", 1e3),
        ],
    ),
];

#[test]
fn the_results_pages_quote_what_the_program_prints() {
    let mut failures = Vec::new();
    // The README's demo block: every "ours" number of every row of the paper's tables.
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let start = readme
        .find("## What the demo shows")
        .expect("README demo section");
    let block_start = start + readme[start..].find("```text").unwrap();
    let block_end = block_start + 7 + readme[block_start + 7..].find("```").unwrap();
    let mut table: Option<&str> = None;
    let mut row = 0;
    let mut rows_checked = 0;
    for line in readme[block_start + 7..block_end].lines() {
        if let Some(title) = ["Table 2", "Table 3", "Fig. 18", "Table 5", "Fig. 24", "Table 6"]
            .into_iter()
            .find(|t| line.starts_with(t))
        {
            table = Some(title);
            row = 0;
            continue;
        }
        let (Some(title), true) = (table, line.starts_with("  ")) else {
            continue;
        };
        // label, paper, ours: columns separated by runs of spaces.
        let cells: Vec<&str> = line
            .split("   ")
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .collect();
        let ours = cells.last().unwrap();
        let n = numbers(ours).len();
        let sources: Vec<Src> = (0..n).map(|c| Src::Demo(title, row, c)).collect();
        check(
            &format!("README.md demo block, {title} row {row}"),
            ours,
            &sources,
            &mut failures,
        );
        row += 1;
        rows_checked += 1;
    }
    assert!(rows_checked >= 14, "the demo block has {rows_checked} rows");
    for (file, fragment, sources) in CLAIMS {
        let text = std::fs::read_to_string(repo().join(file)).unwrap();
        if !text.contains(fragment) {
            failures.push(format!("{file}: the fragment `{fragment}` is no longer there"));
            continue;
        }
        check(file, fragment, sources, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn numbers_are_read_with_the_precision_they_are_written_at() {
    // Hand values: each number and half a unit of its last digit.
    let n = numbers("0.0492 / 8.66e4 -> 788, 1.0e-3 x1 t2");
    assert_eq!(n.len(), 4);
    assert!((n[0].0 - 0.0492).abs() < 1e-15 && (n[0].1 - 0.00005).abs() < 1e-15);
    assert!((n[1].0 - 86600.0).abs() < 1e-9 && (n[1].1 - 50.0).abs() < 1e-9);
    assert!((n[2].0 - 788.0).abs() < 1e-12 && (n[2].1 - 0.5).abs() < 1e-12);
    assert!((n[3].0 - 1e-3).abs() < 1e-15 && (n[3].1 - 0.5e-4).abs() < 1e-15);
}
