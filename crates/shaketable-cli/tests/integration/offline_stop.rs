//! SIGINT on a long offline command is an operator stop, as on `control`: every running
//! variant trips `operator_stop`, ramps down and is reported in full; the run exits with 3.

use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

/// SIGINT to `child` after `delay` (the operator's Ctrl-C), then its output once it has ended.
fn interrupt_after(child: std::process::Child, delay: Duration) -> std::process::Output {
    std::thread::sleep(delay);
    // SAFETY: plain kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) }, 0);
    child.wait_with_output().unwrap()
}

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
    let done = interrupt_after(child, Duration::from_millis(3000));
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

/// `run --sequential --format json` of paper-sync-random (none, SMC, ASMC one after the other on
/// one plant) for `duration` simulated seconds, started.
fn sequential_run(duration: f64, out: &std::path::Path) -> std::process::Child {
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper-sync-random.toml");
    Command::new(BIN)
        .args([
            "run",
            "--sequential",
            "--no-csv",
            "-q",
            "--format",
            "json",
            "--duration",
        ])
        .arg(format!("{duration}"))
        .arg("--out")
        .arg(out)
        .arg(&scenario)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Wall time of one variant per simulated second on this machine and build, now: the largest
/// of the three `wall_time_s` of a 100 s sequential run.
fn wall_per_simulated_second(out: &std::path::Path) -> f64 {
    let calibration = sequential_run(100.0, out).wait_with_output().unwrap();
    assert_eq!(calibration.status.code(), Some(0));
    let doc: Value = serde_json::from_slice(&calibration.stdout).unwrap();
    doc["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["wall_time_s"].as_f64().unwrap())
        .fold(0.0, f64::max)
        / 100.0
}

#[test]
fn sigint_on_a_sequential_run_keeps_the_completed_variants_and_lists_those_not_run() {
    let out = std::env::temp_dir().join(format!("shaketable-seq-stop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // The signal is meant for the middle of the second variant; the load of the machine (other
    // tests) may shift it into the first or the third, so a few attempts, each calibrated anew.
    // Whatever the landing, the report holds the variants completed, then the one stopped, and
    // lists the rest as not run.
    for attempt in 0..4 {
        let per_second = wall_per_simulated_second(&out);
        // Variants of 2 s wall each; the signal at 3 s lands in the second one as long as a
        // variant takes between 1.5 s and 3 s.
        let duration = (2.0 / per_second).clamp(100.0, 20_000.0);
        let variant_wall = duration * per_second;
        let child = sequential_run(duration, &out);
        let done = interrupt_after(child, Duration::from_secs_f64(1.5 * variant_wall));
        let stderr = String::from_utf8_lossy(&done.stderr);
        let doc: Value = serde_json::from_slice(&done.stdout).unwrap_or_else(|e| panic!("{e}: {stderr}"));
        let variants = doc["variants"].as_array().unwrap();
        let not_run = doc["not_run"].as_array().unwrap();
        assert_eq!(variants.len() + not_run.len(), 3, "{doc}");
        let stopped = variants
            .iter()
            .position(|v| v["trip"]["cause"] == "operator_stop");
        // Completed variants (no trip) first, the stopped one last, nothing after a stop.
        for (i, v) in variants.iter().enumerate() {
            if Some(i) != stopped {
                assert!(v["trip"].is_null(), "{}", v);
            }
        }
        if let Some(i) = stopped {
            assert_eq!(i, variants.len() - 1, "{doc}");
        }
        let ended_early = stopped.is_some() || !not_run.is_empty();
        assert_eq!(
            done.status.code(),
            Some(if ended_early { 3 } else { 0 }),
            "{stderr}"
        );
        let names: Vec<&str> = variants.iter().map(|v| v["name"].as_str().unwrap()).collect();
        if names != ["none", "SMC"] || stopped != Some(1) {
            eprintln!(
                "attempt {attempt}: the signal at {:.2} s landed elsewhere: ran {names:?}, not run {not_run:?}",
                1.5 * variant_wall
            );
            continue;
        }
        // Variant 1 completed: metrics over the whole run.
        assert!(variants[0]["sync"]["rms"]["z"].as_f64().unwrap() > 0.0);
        // Variant 2 stopped mid-run: operator_stop, ramped down to rest, metrics up to the stop.
        let trip = &variants[1]["trip"];
        let (t0, rest) = (
            trip["time_s"].as_f64().unwrap(),
            trip["rest_time_s"].as_f64().unwrap(),
        );
        assert!(
            t0 > 0.0 && t0 < duration && rest > t0,
            "stop at {t0} s, rest at {rest} s"
        );
        assert!(variants[1]["sync"]["rms"]["z"].as_f64().unwrap() > 0.0);
        // Variant 3 never started.
        assert_eq!(not_run.len(), 1, "{doc}");
        assert_eq!(not_run[0]["name"], "ASMC", "{doc}");
        assert_eq!(not_run[0]["reason"], "stopped_by_operator");
        assert!(
            stderr.contains("not run (stopped by the operator): ASMC"),
            "{stderr}"
        );
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(report.contains("NOT RUN: stopped by the operator"), "{report}");
        return;
    }
    panic!("in 4 attempts the signal never landed in the second variant");
}

#[test]
fn sigint_on_tune_valves_keeps_the_valves_tuned_and_starts_no_other_test() {
    let out = std::env::temp_dir().join(format!("shaketable-tune-stop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // One valve at a time: 16 valves take seconds, the signal comes among them.
    let child = Command::new(BIN)
        .args([
            "tune-valves",
            "--quiet",
            "--jobs",
            "1",
            "--format",
            "json",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let done = interrupt_after(child, Duration::from_millis(700));
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("stopped by the operator"), "{stderr}");
    let doc: Value = serde_json::from_slice(&done.stdout).unwrap();
    assert_eq!(doc["stopped_by_operator"], true);
    let (tuned, not_tuned) = (
        doc["valves"].as_array().unwrap().len(),
        doc["not_tuned"].as_array().unwrap().len(),
    );
    assert_eq!(tuned + not_tuned, 16, "every valve tuned or listed: {doc}");
    assert!(not_tuned >= 1, "the stop came before the last valve: {doc}");
    let toml = std::fs::read_to_string(out.join("valve-tuning.toml")).unwrap();
    assert_eq!(toml.matches("[[valve]]").count(), tuned, "{toml}");
    assert!(
        !out.join("valve-steps-table0.svg").exists(),
        "no plot replays tests after a stop"
    );
    let _ = std::fs::remove_dir_all(&out);
}
