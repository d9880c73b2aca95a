//! SIGINT on a long offline command is an operator stop, as on `control`: every running
//! variant trips `operator_stop`, ramps down and is reported in full; the run exits with 3.

use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

#[test]
fn sigint_on_run_stops_every_variant_with_a_ramp_and_writes_the_report() {
    let out = std::env::temp_dir().join(format!("shaketable-offline-stop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper-sync-random.toml");
    // 3000 s of reference: far longer than the signal's delay on any machine.
    let child = Command::new(BIN)
        .args([
            "run",
            "--duration",
            "3000",
            "--no-csv",
            "-q",
            "--format",
            "json",
            "--out",
        ])
        .arg(&out)
        .arg(&scenario)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(3000));
    // SAFETY: plain kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) }, 0);
    let done = child.wait_with_output().unwrap();
    assert_eq!(
        done.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let doc: Value = serde_json::from_slice(&done.stdout).unwrap();
    let variants = doc["variants"].as_array().unwrap();
    assert_eq!(variants.len(), 3);
    let mut ran = 0;
    for v in variants {
        let trip = &v["trip"];
        assert_eq!(trip["cause"], "operator_stop", "{}: {trip}", v["name"]);
        let (t0, rest) = (
            trip["time_s"].as_f64().unwrap(),
            trip["rest_time_s"].as_f64().unwrap(),
        );
        assert!(
            t0 < 3000.0 && rest > t0,
            "{}: stop at {t0} s, rest at {rest} s",
            v["name"]
        );
        // A variant that had not started when the signal came trips at its first tick (the
        // simulated rig holds still through the ramp); the others have metrics up to the stop.
        if t0 > 5.0 {
            ran += 1;
            assert!(
                v["sync"]["rms"]["z"].as_f64().unwrap() > 0.0,
                "metrics up to the stop: {v}"
            );
        }
    }
    assert!(
        ran >= 1,
        "the variants running at the signal were stopped mid-run"
    );
    assert!(out.join("report.md").exists());
}
