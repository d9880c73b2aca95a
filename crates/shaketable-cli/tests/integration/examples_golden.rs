//! Every example scenario's `run --format json` metrics against the committed golden file
//! `tests/data/examples-golden.json`, to 1e-9 relative: a restructuring of the code must not change
//! what a scenario measures. A change that is meant to change the numbers re-blesses the file
//! (`SHAKETABLE_BLESS_GOLDEN=1 cargo test -p shaketable-cli examples_golden`) and states why in
//! its commit.
//!
//! Compared: every key of every variant except `wall_time_s` (the tracking, sync and force
//! metrics, the trip record and the observer choice).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{Map, Value};

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");
const RELATIVE_TOLERANCE: f64 = 1e-9;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/examples-golden.json")
}

/// Example files that are scenarios (the others are a design spec and parameter files).
fn example_scenarios() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| {
            let text = std::fs::read_to_string(p).unwrap();
            text.contains("[[variant]]")
        })
        .collect();
    files.sort();
    files
}

/// The metrics of one scenario's run, without the wall times.
fn metrics_of(scenario: &Path) -> Value {
    let out_dir = std::env::temp_dir().join(format!(
        "shaketable-golden-{}-{}",
        std::process::id(),
        scenario.file_stem().unwrap().to_string_lossy()
    ));
    let out = Command::new(BIN)
        .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
        .arg(&out_dir)
        .arg(scenario)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&out_dir);
    let code = out.status.code();
    assert!(
        matches!(code, Some(0) | Some(3)),
        "{}: exit {code:?}: {}",
        scenario.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let mut doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let variants = doc["variants"].as_array_mut().unwrap();
    for v in variants.iter_mut() {
        v.as_object_mut().unwrap().remove("wall_time_s");
    }
    doc["variants"].take()
}

fn compare(path: &str, want: &Value, got: &Value, failures: &mut Vec<String>) {
    match (want, got) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            let scale = a.abs().max(b.abs());
            if (a - b).abs() > RELATIVE_TOLERANCE * scale {
                failures.push(format!("{path}: golden {a:e}, now {b:e}"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                match b.get(k) {
                    Some(vb) => compare(&format!("{path}.{k}"), va, vb, failures),
                    None => failures.push(format!("{path}.{k}: missing")),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                failures.push(format!("{path}: {} entries, now {}", a.len(), b.len()));
            }
            for (i, (va, vb)) in a.iter().zip(b).enumerate() {
                compare(&format!("{path}[{i}]"), va, vb, failures);
            }
        }
        _ => {
            if want != got {
                failures.push(format!("{path}: golden {want}, now {got}"));
            }
        }
    }
}

#[test]
fn every_example_scenario_measures_what_the_golden_file_holds() {
    let scenarios = example_scenarios();
    assert!(scenarios.len() >= 8, "example scenarios found: {scenarios:?}");
    let mut now = Map::new();
    for s in &scenarios {
        let name = s.file_name().unwrap().to_string_lossy().into_owned();
        now.insert(name, metrics_of(s));
    }
    let now = Value::Object(now);
    if std::env::var_os("SHAKETABLE_BLESS_GOLDEN").is_some() {
        std::fs::write(golden_path(), serde_json::to_string_pretty(&now).unwrap() + "\n").unwrap();
        return;
    }
    let golden: Value = serde_json::from_str(&std::fs::read_to_string(golden_path()).unwrap()).unwrap();
    let mut failures = Vec::new();
    for (name, want) in golden.as_object().unwrap() {
        match now.get(name) {
            Some(got) => compare(name, want, got, &mut failures),
            None => failures.push(format!("{name}: no longer an example scenario")),
        }
    }
    for name in now.as_object().unwrap().keys() {
        if golden.get(name).is_none() {
            failures.push(format!("{name}: not in the golden file (bless it)"));
        }
    }
    assert!(failures.is_empty(), "metrics changed:\n{}", failures.join("\n"));
}
