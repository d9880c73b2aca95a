//! `shaketable run` is supervised by the interlocks by default: a limit crossed stops the
//! variant (trip in the JSON, metrics before it), `--no-interlocks` runs the bare loop, and a
//! scenario's `[interlock]` table sets the test's limits.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-run-interlocks-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 2 mm 5 Hz z sine, 1 s, base loop only; `interlock` is the scenario's `[interlock]` body.
fn scenario(dir: &std::path::Path, interlock: &str) -> PathBuf {
    let text = format!(
        r#"name = "interlock-check"
duration_s = 1.0
seed = 1
[reference.z]
signal = "sine"
amplitude = 2.0
freq_hz = 5.0
fade_s = 0.1
[[variant]]
name = "base"
[plant.balance]
initial_charge = "static_load"
[interlock]
{interlock}
"#
    );
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_json(scenario: &std::path::Path, extra: &[&str]) -> (bool, Value, String) {
    let out = Command::new(BIN)
        .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
        .arg(scenario.parent().unwrap().join("out"))
        .args(extra)
        .arg(scenario)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let json = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (out.status.success(), json, stderr)
}

#[test]
fn a_limit_below_the_reference_trips_and_no_interlocks_does_not() {
    // The reference peaks at (2 pi 5)^2 x 2 mm = 1.97 m/s^2 = 0.20 g: a 0.05 g limit must trip on
    // an acceleration channel before the run ends; the default 2.2 g must not.
    let dir = tmp("trip");
    let scn = scenario(&dir, "acceleration_g = 0.05");
    let (ok, json, err) = run_json(&scn, &[]);
    assert!(ok, "{err}");
    let trip = &json["variants"][0]["trip"];
    let cause = trip["cause"].as_str().unwrap_or_default().to_string();
    assert!(cause.contains("acceleration"), "trip {trip}");
    assert!(trip["time_s"].as_f64().unwrap() < 1.0, "trip {trip}");
    assert!(trip["value"].as_f64().unwrap().abs() > 0.05 * 9.8, "trip {trip}");

    let (ok, json, err) = run_json(&scn, &["--no-interlocks"]);
    assert!(ok, "{err}");
    assert_eq!(json["variants"][0]["trip"], Value::Null);

    let scn = scenario(&dir, "");
    let (ok, json, err) = run_json(&scn, &[]);
    assert!(ok, "{err}");
    assert_eq!(json["variants"][0]["trip"], Value::Null, "default limits tripped");
}

#[test]
fn a_bad_interlock_field_is_named() {
    let dir = tmp("bad");
    let scn = scenario(&dir, "acceleration_g = -1.0");
    let (ok, _, err) = run_json(&scn, &[]);
    assert!(!ok);
    assert!(err.contains("interlock.acceleration_g"), "{err}");
    let scn = scenario(&dir, "accel_g = 2.0");
    let (ok, _, err) = run_json(&scn, &[]);
    assert!(!ok);
    assert!(err.contains("accel_g"), "{err}");
}
