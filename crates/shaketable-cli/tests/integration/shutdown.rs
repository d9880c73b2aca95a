//! The shutdown after a trip keeps the tables together: the full-scale Loma Prieta z case
//! (tests/data/loma-prieta-z.toml), whose preview + DOB variant trips on the 2 mm sync limit
//! while the tables move at ~0.45 m/s, completes with exit status 3 and every tripped variant's
//! ramp-down holds the sync error within the specimen's limit.
//!
//! The bound is the interlock's sync limit itself (`InterlockParams::paper_defaults`, 2 mm /
//! 2 mrad). A sync-error trip starts beyond it by definition (the tripping sample is over the
//! limit, and the tables keep separating for the ticks the valves need to respond), so the
//! bound applies from the first sample at which each DOF is back within the limit
//! (`ramp_sync_error_max_within_limit`), and that recovery must happen
//! (`sync_recovery_time_s` not null). DOFs within the limit at the trip are bounded from the
//! trip on (`ramp_sync_error_max`).

use std::path::Path;
use std::process::Command;

use serde_json::Value;
use shaketable::control::interlock::InterlockParams;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");
const DOFS: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

#[test]
fn loma_prieta_z_trips_and_the_ramp_down_keeps_the_tables_within_the_sync_limit() {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/loma-prieta-z.toml");
    let out_dir = std::env::temp_dir().join(format!("shaketable-shutdown-{}", std::process::id()));
    let out = Command::new(BIN)
        .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
        .arg(&out_dir)
        .arg(&scenario)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Exit status 3: the run completed with its report, and a variant tripped.
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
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
        assert!(
            trip["sync_recovery_time_s"].is_number(),
            "{name}: the sync error never came back within the limit: {trip}"
        );
        for (j, dof) in DOFS.iter().enumerate() {
            let within = trip["ramp_sync_error_max_within_limit"][dof].as_f64().unwrap();
            assert!(
                within <= limit[j],
                "{name}: {dof} sync error {within} once back within the {} limit",
                limit[j]
            );
            let at_trip = trip["trip_sync_error"][dof].as_f64().unwrap();
            let max = trip["ramp_sync_error_max"][dof].as_f64().unwrap();
            if at_trip <= limit[j] {
                assert!(max <= limit[j], "{name}: {dof} sync error {max} in the ramp-down");
            }
        }
    }
    // The case of the README: preview + DOB trips on the z sync error.
    let ours = variants
        .iter()
        .find(|v| v["name"].as_str().unwrap().starts_with("preview"))
        .unwrap();
    assert_eq!(ours["trip"]["cause"], "sync_error", "{}", ours["trip"]);
    assert_eq!(ours["trip"]["channel_name"], "dof.z");
    assert!(tripped >= 1);
}
