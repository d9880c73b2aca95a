//! The shutdown after a trip keeps the tables together: the Loma Prieta z case
//! (tests/data/loma-prieta-z.toml), whose preview + DOB variant runs into the 2 mm sync limit
//! while the tables move at ~0.45 m/s, completes with exit status 3 and every tripped variant's
//! ramp-down holds the sync error within the specimen's limit **from the trip on**.
//!
//! The bound is the interlock's sync limit itself (`InterlockParams::paper_defaults`, 2 mm /
//! 2 mrad) on the true poses the run records. The tables keep separating for the few ticks the
//! valves need to answer a trip, so a trip on the measured sync error alone lets them pass the
//! limit (2.19 mm on this case, checked below with the prediction switched off); the predictive
//! sync trip (`InterlockParams::sync_response_time_s`) trips one response time ahead and the
//! ramp-down never passes the limit.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;
use shaketable::control::interlock::InterlockParams;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");
const DOFS: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// `run --format json` of `scenario`: the exit code, the document and the z sync-error plot (SVG).
fn run_json(scenario: &Path, tag: &str) -> (Option<i32>, Value, String) {
    let out_dir = std::env::temp_dir().join(format!("shaketable-shutdown-{}-{tag}", std::process::id()));
    let out = Command::new(BIN)
        .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
        .arg(&out_dir)
        .arg(scenario)
        .output()
        .unwrap();
    let sync_plot = std::fs::read_to_string(out_dir.join("sync-error-z.svg")).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&out_dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: stderr: {stderr}"));
    (out.status.code(), doc, sync_plot)
}

fn preview(doc: &Value) -> &Value {
    doc["variants"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"].as_str().unwrap().starts_with("preview"))
        .unwrap()
}

#[test]
fn loma_prieta_z_trips_and_the_ramp_down_keeps_the_tables_within_the_sync_limit() {
    let (code, doc, sync_plot) = run_json(&data_dir().join("loma-prieta-z.toml"), "default");
    // Exit status 3: the run completed with its report, and a variant tripped.
    assert_eq!(code, Some(3), "{doc}");
    let limit = InterlockParams::paper_defaults(1e-3).sync_error;
    let variants = doc["variants"].as_array().unwrap();
    let mut tripped = 0;
    for v in variants {
        let name = v["name"].as_str().unwrap();
        let trip = &v["trip"];
        if trip.is_null() {
            continue;
        }
        tripped += 1;
        // The sync-error plot marks the trip with the variant's name (and the cause).
        assert!(
            sync_plot.contains(&format!("trip {name} (")),
            "{name}: no trip marker in sync-error-z.svg"
        );
        // Within the limit at the trip already, so back within it after 0 s.
        assert_eq!(trip["sync_recovery_time_s"], 0.0, "{name}: {trip}");
        for (j, dof) in DOFS.iter().enumerate() {
            let at_trip = trip["trip_sync_error"][dof].as_f64().unwrap();
            let max = trip["ramp_sync_error_max"][dof].as_f64().unwrap();
            let within = trip["ramp_sync_error_max_within_limit"][dof].as_f64().unwrap();
            assert!(
                at_trip <= limit[j],
                "{name}: {dof} sync error {at_trip} at the trip, over the {} limit",
                limit[j]
            );
            assert!(
                max <= limit[j],
                "{name}: {dof} sync error {max} in the ramp-down, over the {} limit",
                limit[j]
            );
            // From the trip on, "once back within the limit" is the whole ramp.
            assert_eq!(within, max, "{name}: {dof}");
        }
    }
    // The case of the README: preview + DOB trips on the predicted z sync error, with the
    // measured one still within the limit and the prediction at or over it.
    let trip = &preview(&doc)["trip"];
    assert_eq!(trip["cause"], "sync_error_predicted", "{trip}");
    assert_eq!(trip["channel_name"], "dof.z");
    let measured = trip["sync_error_measured"].as_f64().unwrap();
    let predicted = trip["value"].as_f64().unwrap();
    assert!(measured.abs() <= limit[2], "{trip}");
    assert!(predicted.abs() > limit[2], "{trip}");
    // The prediction is e + de/dt t_response with the default response time.
    let rate = trip["sync_error_rate"].as_f64().unwrap();
    let tau = InterlockParams::paper_defaults(1e-3).sync_response_time_s;
    assert!((predicted - (measured + rate * tau)).abs() < 1e-12, "{trip}");
    assert!(tripped >= 1);
}

/// The same run with the prediction switched off (`sync_response_time_s = 0`, the plain
/// threshold): the trip comes at the limit and the ramp-down passes it. This is what the
/// predictive trip is for; if it ever stays within the limit here, the case no longer tests
/// the prediction.
#[test]
fn without_the_prediction_the_loma_prieta_ramp_down_passes_the_sync_limit() {
    let dir = data_dir();
    let text = std::fs::read_to_string(dir.join("loma-prieta-z.toml")).unwrap();
    // Paths in the scenario are relative to it: make them absolute for the copy.
    let text = text.replace("= \"../", &format!("= \"{}/../", dir.display()));
    let copy = std::env::temp_dir().join(format!("shaketable-shutdown-{}-plain.toml", std::process::id()));
    std::fs::write(
        &copy,
        format!("{text}\n[interlock]\nsync_response_time_s = 0.0\n"),
    )
    .unwrap();
    let (code, doc, _) = run_json(&copy, "plain");
    let _ = std::fs::remove_file(&copy);
    assert_eq!(code, Some(3), "{doc}");
    let trip = &preview(&doc)["trip"];
    assert_eq!(trip["cause"], "sync_error", "{trip}");
    let limit = InterlockParams::paper_defaults(1e-3).sync_error[2];
    let max = trip["ramp_sync_error_max"]["z"].as_f64().unwrap();
    assert!(
        max > limit,
        "ramp sync max z {max} within the {limit} limit: {trip}"
    );
}
