//! `shaketable run` takes a DOB variant's f_q from the parameter file's `[observer]` section
//! (written by `commission`'s observer-loop check) unless the scenario sets `f_q_hz`, and leaves
//! the observer out when the check found no f_q for that inverse form (JSON `observer`).

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-run-observer-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn run_uses_the_commissioned_f_q_and_leaves_a_rejected_observer_out() {
    let dir = tmp("choice");
    // The committed commissioning result: models of both tables and the check's `[observer]`
    // (preview 48 Hz, causal none: docs/tracking-results.md).
    let params = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/tracking-params.toml"
    ))
    .unwrap();
    let file: toml::Value = toml::from_str(&params).unwrap();
    assert_eq!(file["observer"]["checked"].as_bool(), Some(true));
    std::fs::write(dir.join("params.toml"), &params).unwrap();
    let scenario = r#"name = "observer-choice"
duration_s = 0.3
seed = 1
params = "params.toml"
[reference.z]
signal = "sine"
amplitude = 1.0
freq_hz = 5.0
fade_s = 0.1
[[variant]]
name = "causal + DOB"
sync = { law = "asmc" }
tracking = { feedforward = "causal", dob = true }
[[variant]]
name = "preview + DOB"
sync = { law = "asmc" }
tracking = { feedforward = "preview", dob = true }
[[variant]]
name = "preview + DOB at 20 Hz"
sync = { law = "asmc" }
tracking = { feedforward = "preview", dob = true, f_q_hz = 20.0 }
[plant.balance]
initial_charge = "static_load"
"#;
    let scn = dir.join("scenario.toml");
    std::fs::write(&scn, scenario).unwrap();
    let out = Command::new(BIN)
        .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
        .arg(dir.join("out"))
        .arg(&scn)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    let observer = |i: usize| json["variants"][i]["observer"].clone();
    let causal = file["observer"].get("causal_f_q_hz").and_then(|v| v.as_float());
    match causal {
        None => {
            assert_eq!(observer(0)["source"], "left_out");
            assert!(observer(0)["f_q_hz"].is_null());
            assert!(stderr.contains("observer left out"), "{stderr}");
        }
        Some(f) => assert_eq!(observer(0)["f_q_hz"].as_f64(), Some(f)),
    }
    assert_eq!(observer(1)["source"], "commissioned");
    assert_eq!(
        observer(1)["f_q_hz"].as_f64(),
        file["observer"]["preview_f_q_hz"].as_float()
    );
    assert_eq!(observer(2)["source"], "scenario");
    assert_eq!(observer(2)["f_q_hz"].as_f64(), Some(20.0));
}
