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

/// Exit code, JSON document and stderr of `run`.
fn run_json(scenario: &std::path::Path, extra: &[&str]) -> (Option<i32>, Value, String) {
    let out = Command::new(BIN)
        .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
        .arg(scenario.parent().unwrap().join("out"))
        .args(extra)
        .arg(scenario)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let json = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (out.status.code(), json, stderr)
}

#[test]
fn a_limit_below_the_reference_trips_and_no_interlocks_does_not() {
    // The reference peaks at (2 pi 5)^2 x 2 mm = 1.97 m/s^2 = 0.20 g: a 0.05 g limit must trip on
    // an acceleration channel before the run ends; the default 2.2 g must not.
    let dir = tmp("trip");
    let scn = scenario(&dir, "acceleration_g = 0.05");
    let (code, json, err) = run_json(&scn, &[]);
    // Exit status 3: the run completed with its report, but a variant tripped.
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("tripped the safety interlocks"), "{err}");
    let trip = &json["variants"][0]["trip"];
    let cause = trip["cause"].as_str().unwrap_or_default().to_string();
    assert!(cause.contains("acceleration"), "trip {trip}");
    assert!(trip["time_s"].as_f64().unwrap() < 1.0, "trip {trip}");
    assert!(trip["value"].as_f64().unwrap().abs() > 0.05 * 9.8, "trip {trip}");

    let (code, json, err) = run_json(&scn, &["--no-interlocks"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(json["variants"][0]["trip"], Value::Null);

    let scn = scenario(&dir, "");
    let (code, json, err) = run_json(&scn, &[]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(json["variants"][0]["trip"], Value::Null, "default limits tripped");
}

#[test]
fn a_bad_interlock_field_is_named() {
    let dir = tmp("bad");
    let scn = scenario(&dir, "acceleration_g = -1.0");
    let (code, _, err) = run_json(&scn, &[]);
    assert_eq!(code, Some(1));
    assert!(err.contains("interlock.acceleration_g"), "{err}");
    let scn = scenario(&dir, "accel_g = 2.0");
    let (code, _, err) = run_json(&scn, &[]);
    assert_eq!(code, Some(1));
    assert!(err.contains("accel_g"), "{err}");
}

#[test]
fn an_unwritable_output_directory_is_refused_before_the_run() {
    let dir = tmp("unwritable");
    let scn = scenario(&dir, "");
    // A file where the output directory should be: creating the directory must fail at once.
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, b"").unwrap();
    let started = std::time::Instant::now();
    let out = Command::new(BIN)
        .args(["run", "--no-csv", "-q", "--out"])
        .arg(blocker.join("out"))
        .arg(&scn)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot create directory"), "{err}");
    assert!(out.stdout.is_empty(), "no metrics: nothing ran");
    assert!(started.elapsed().as_secs_f64() < 30.0);
}

#[test]
fn a_decimated_recording_keeps_every_sample_in_the_metrics() {
    // The metrics are folded in while the run runs: recording every 10th sample changes the CSV
    // (101 rows instead of 1001 after the header) and nothing of the metrics.
    let dir = tmp("decimated");
    let scn = scenario(&dir, "");
    let run = |every: &str, out: &str| {
        let out_dir = dir.join(out);
        let o = Command::new(BIN)
            .args(["run", "--format", "json", "-q", "--record-every", every, "--out"])
            .arg(&out_dir)
            .arg(&scn)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let mut doc: Value = serde_json::from_slice(&o.stdout).unwrap();
        let csv = std::fs::read_dir(&out_dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.extension().is_some_and(|x| x == "csv"))
            .unwrap();
        let rows = std::fs::read_to_string(csv).unwrap().lines().count() - 1;
        for v in doc["variants"].as_array_mut().unwrap() {
            v.as_object_mut().unwrap().remove("wall_time_s");
        }
        (doc["variants"].clone(), rows)
    };
    let (all, rows_all) = run("1", "every-1");
    let (tenth, rows_tenth) = run("10", "every-10");
    assert_eq!(
        all, tenth,
        "metrics must not depend on the recording's decimation"
    );
    assert_eq!(rows_all, 1000);
    assert_eq!(rows_tenth, 100);
    // 0 is out of range (clap usage error).
    let o = Command::new(BIN)
        .args(["run", "--record-every", "0"])
        .arg(&scn)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
