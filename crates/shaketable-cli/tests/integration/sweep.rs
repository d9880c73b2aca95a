//! `shaketable sweep`: the JSON document's shape, results independent of the thread count,
//! reproducible from the seed, the nominal point equal to `run`, and clear errors.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper-sync-random.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-sweep-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `sweep --format json` on the sync scenario, 1.5 s; returns (success, JSON, stderr).
fn sweep(out: &Path, extra: &[&str]) -> (bool, Value, String) {
    let o = Command::new(BIN)
        .args(["sweep", "--format", "json", "-q", "--duration", "1.5", "--out"])
        .arg(out)
        .args(extra)
        .arg(scenario())
        .output()
        .unwrap();
    let json = serde_json::from_slice(&o.stdout).unwrap_or(Value::Null);
    (
        o.status.success(),
        json,
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

const RANDOM: [&str; 8] = [
    "--samples",
    "4",
    "--seed",
    "11",
    "--param",
    "specimen_mass_scale=0.8:1.2",
    "--param",
    "bulk_modulus_scale=0.8:1.2:log",
];

#[test]
fn the_document_has_its_shape_and_does_not_depend_on_the_jobs() {
    let dir = tmp("jobs");
    let (ok1, one, err1) = sweep(&dir.join("j1"), &[&RANDOM[..], &["--jobs", "1"]].concat());
    assert!(ok1, "{err1}");
    let (ok2, two, err2) = sweep(&dir.join("j2"), &[&RANDOM[..], &["--jobs", "2"]].concat());
    assert!(ok2, "{err2}");
    assert_eq!(one["rows"], two["rows"]);
    assert_eq!(one["summary"], two["summary"]);

    assert_eq!(one["scenario"], "paper-sync-random");
    assert_eq!(one["samples"], 4);
    assert_eq!(one["reference_variant"], "none");
    let params = one["parameters"].as_array().unwrap();
    assert_eq!(params.len(), 2);
    assert_eq!(params[0]["name"], "specimen_mass_scale");
    assert_eq!(
        (params[0]["lo"].as_f64(), params[0]["hi"].as_f64()),
        (Some(0.8), Some(1.2))
    );
    assert_eq!(params[0]["log"], false);
    assert_eq!(params[1]["log"], true);
    let rows = one["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row["sample"], i);
        // Sample i runs with plant seed S + i.
        assert_eq!(row["seed"], 11 + i as u64);
        let m = row["values"]["specimen_mass_scale"].as_f64().unwrap();
        assert!((0.8..=1.2).contains(&m), "{m}");
        let variants = row["variants"].as_array().unwrap();
        let names: Vec<&str> = variants.iter().map(|v| v["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["none", "SMC", "ASMC"]);
        for v in variants {
            assert!(v["tripped"].is_boolean());
            assert_eq!(v["tracking_rms_m"].as_array().unwrap().len(), 2);
            if v["tripped"] == false {
                let rms = v["sync_rms_m"].as_f64().unwrap();
                assert!(rms > 0.0 && rms < 1e-3, "{rms}");
                assert!(v["sync_max_m"].as_f64().unwrap() >= rms);
            }
        }
        if variants[0]["tripped"] == false {
            assert_eq!(variants[0]["sync_ratio"].as_f64(), Some(1.0));
        }
    }
    // The draws differ from sample to sample.
    assert_ne!(rows[0]["values"], rows[1]["values"]);
    for v in ["none", "SMC", "ASMC"] {
        let s = &one["summary"][v];
        let trips = s["trips"].as_u64().unwrap();
        assert!(trips <= 4);
        if s["completed"].as_u64().unwrap() > 0 {
            for key in ["min", "p5", "median", "p95", "max", "mean"] {
                assert!(s["sync_rms_m"][key].as_f64().is_some(), "{v} {key}");
            }
            let st = &s["sync_rms_m"];
            assert!(
                st["min"].as_f64() <= st["median"].as_f64() && st["median"].as_f64() <= st["max"].as_f64()
            );
        }
    }
    let out = dir.join("j1");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.starts_with("sample,seed,specimen_mass_scale,bulk_modulus_scale,none_sync_rms_m"));
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(file["rows"], one["rows"]);
    assert!(
        std::fs::read_to_string(out.join("sweep.md"))
            .unwrap()
            .contains("## Summary")
    );
    assert!(
        std::fs::read_to_string(out.join("sweep-sync-ratio.svg"))
            .unwrap()
            .contains("<svg")
    );
    assert!(std::fs::metadata(out.join("sweep-sync-ratio.png")).unwrap().len() > 1000);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_seed_makes_a_sweep_reproducible() {
    let dir = tmp("seed");
    let (_, a, ea) = sweep(&dir.join("a"), &RANDOM);
    let (_, b, eb) = sweep(&dir.join("b"), &RANDOM);
    assert!(a["rows"].is_array(), "{ea}");
    assert!(b["rows"].is_array(), "{eb}");
    assert_eq!(a["rows"], b["rows"]);
    let mut other = RANDOM;
    other[3] = "12";
    let (_, c, ec) = sweep(&dir.join("c"), &other);
    assert!(c["rows"].is_array(), "{ec}");
    assert_ne!(a["rows"][0]["values"], c["rows"][0]["values"]);
    assert_eq!(c["rows"][0]["seed"], 12);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_nominal_grid_point_is_the_scenario_as_run() {
    // Scales of 1 at the scenario's own plant seed edit nothing: the metrics are `run`'s.
    let dir = tmp("nominal");
    let (ok, doc, err) = sweep(
        &dir.join("sweep"),
        &["--grid", "specimen_mass_scale=1", "--grid", "sync_k_scale=1,2"],
    );
    assert!(ok, "{err}");
    assert_eq!(doc["samples"], 2);
    let o = Command::new(BIN)
        .args([
            "run",
            "--format",
            "json",
            "--no-csv",
            "-q",
            "--duration",
            "1.5",
            "--out",
        ])
        .arg(dir.join("run"))
        .arg(scenario())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run: Value = serde_json::from_slice(&o.stdout).unwrap();
    let nominal = &doc["rows"][0];
    assert_eq!(nominal["values"]["sync_k_scale"].as_f64(), Some(1.0));
    for (v, r) in nominal["variants"]
        .as_array()
        .unwrap()
        .iter()
        .zip(run["variants"].as_array().unwrap())
    {
        assert_eq!(v["name"], r["name"]);
        assert_eq!(v["sync_rms_m"], r["sync"]["rms"]["z"], "{}", v["name"]);
        assert_eq!(v["tracking_rms_m"][1], r["tracking"][1]["rms"]["z"]);
    }
    // Doubling k changes the sync variants only.
    let doubled = &doc["rows"][1]["variants"];
    assert_eq!(doubled[0]["sync_rms_m"], nominal["variants"][0]["sync_rms_m"]);
    assert_ne!(doubled[2]["sync_rms_m"], nominal["variants"][2]["sync_rms_m"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let dir = tmp("bad");
    let (ok, _, err) = sweep(&dir, &["--param", "bogus_gain=1:2"]);
    assert!(!ok);
    assert!(err.contains("bogus_gain"), "{err}");
    assert!(
        err.contains("specimen_mass_scale") && err.contains("plant_seed"),
        "{err}"
    );
    let (ok, _, err) = sweep(&dir, &["--param", "specimen_mass_scale=1.2:0.8"]);
    assert!(!ok);
    assert!(
        err.contains("specimen_mass_scale") && err.contains("above"),
        "{err}"
    );
    let (ok, _, err) = sweep(&dir, &["--grid", "valve_gain_spread=0.1,0.5"]);
    assert!(!ok);
    assert!(err.contains("valve_gain_spread"), "{err}");
    let (ok, _, err) = sweep(&dir, &["--samples", "1000000"]);
    assert!(!ok);
    assert!(err.contains("--samples"), "{err}");
    // Refused before the reference is built.
    let o = Command::new(BIN)
        .args(["sweep", "-q", "--duration", "100000", "--out"])
        .arg(&dir)
        .arg(scenario())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("GiB"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
