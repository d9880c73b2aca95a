//! `shaketable iterate`: the JSON contract, the saved drive that `run` plays, and the same
//! iteration over the I/O link (plant server in lockstep) as offline on one simulated plant.
//! The convergence of the update at the rate a known linear FRF predicts is a unit test of
//! `shaketable::experiment::iteration`.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-iterate-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(args: &[&str]) -> Value {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn iterate(dir: &Path, extra: &[&str]) -> Value {
    let scenario = example("iterate-lomap-z.toml");
    let mut args = vec![
        "iterate",
        scenario.to_str().unwrap(),
        "--variant",
        "ASMC",
        "--out",
        dir.to_str().unwrap(),
        "--format",
        "json",
    ];
    args.extend_from_slice(extra);
    json(&args)
}

#[test]
fn iterate_json_holds_the_contract_keys_and_run_plays_the_saved_drive() {
    let dir = tmp("contract");
    let j = iterate(&dir, &["--iterations", "2"]);
    for key in [
        "scenario",
        "variant",
        "levels",
        "iterations",
        "accepted",
        "final",
        "drive_files",
    ] {
        assert!(j.get(key).is_some(), "missing `{key}` in {j}");
    }
    assert_eq!(j["levels"], serde_json::json!([0.5, 1.0]));
    let iterations = j["iterations"].as_array().unwrap();
    assert_eq!(iterations[0]["iteration"], 0);
    assert_eq!(iterations[0]["level"], 0.5);
    for it in iterations.iter().chain([&j["final"]]) {
        for key in ["iteration", "level", "tables", "sync"] {
            assert!(it.get(key).is_some(), "missing `{key}` in an iteration");
        }
        for key in ["rms_m", "max_m"] {
            assert!(it["sync"][key].as_f64().is_some());
        }
        let tables = it["tables"].as_array().unwrap();
        assert_eq!(tables.len(), 2, "both tables on z");
        for (t, entry) in tables.iter().enumerate() {
            assert_eq!(entry["table"], t + 1);
            assert_eq!(entry["axis"], "z");
            for key in [
                "psa_error_max_pct",
                "psa_error_rms_pct",
                "acc_rms_error_pct",
                "acc_peak_error_pct",
                "disp_rms_error_m",
            ] {
                assert!(entry[key].as_f64().is_some_and(f64::is_finite), "`{key}`");
            }
        }
    }
    assert_eq!(
        j["drive_files"],
        serde_json::json!(["drive-table1-z.csv", "drive-table2-z.csv"])
    );
    for f in [
        "drive-table1-z.csv",
        "drive-table2-z.csv",
        "iterated.toml",
        "params.toml",
        "iterate.md",
        "frf-z.csv",
        "iterate-trs.svg",
    ] {
        assert!(dir.join(f).exists(), "{f} not written");
    }
    let csv = std::fs::read_to_string(dir.join("drive-table1-z.csv")).unwrap();
    assert!(csv.starts_with("t,pos,vel,acc\n"));
    // The iteration lowers the sync error per unit level (the differential drive).
    let per_level = |it: &Value| it["sync"]["rms_m"].as_f64().unwrap() / it["level"].as_f64().unwrap();
    let (first, last) = (per_level(&iterations[0]), per_level(&j["final"]));
    assert!(last < 0.3 * first, "sync per unit level {first} -> {last}");
    // The sync floor: the test at rest, its RMS about the mean (at most its RMS) over iteration
    // 0's per unit level; the final drive cannot beat it (measured on z: floor 0.008 of
    // iteration 0's, final 0.026 after 2 + 2 updates).
    let floor = &j["sync_floor"];
    let random = floor["random_rms_m"].as_f64().unwrap();
    assert!(
        random > 0.0 && random <= floor["at_rest"]["rms_m"].as_f64().unwrap(),
        "{floor}"
    );
    let ratio = floor["ratio_at_full_level"].as_f64().unwrap();
    assert!((ratio - random / first).abs() < 1e-12 * ratio, "{floor}");
    assert!(ratio < last / first, "floor {ratio} vs final {}", last / first);
    // `run` plays the saved per-table drive (on a fresh rig: the same drive from rest, not
    // after the FRF tests): its sync error is the iterated one, not iteration 0's.
    let run = json(&[
        "run",
        dir.join("iterated.toml").to_str().unwrap(),
        "--out",
        dir.join("run").to_str().unwrap(),
        "--format",
        "json",
    ]);
    let sync_z = run["variants"][0]["sync"]["rms"]["z"].as_f64().unwrap();
    assert!(
        sync_z < 2.0 * last && sync_z < 0.3 * first,
        "run's sync RMS {sync_z} m vs iterated {last} m, iteration 0 {first} m per unit level"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn iteration_over_the_link_equals_the_offline_iteration() {
    let scenario = example("iterate-lomap-z.toml");
    let (mut server, addr) = crate::serve_plant(&scenario, &[], &[]);
    let quick = ["--iterations", "1", "--levels", "0.5"];
    let (a, b) = (tmp("linked"), tmp("offline"));
    let mut linked_args = quick.to_vec();
    linked_args.extend_from_slice(&["--plant", &addr, "--lockstep"]);
    let linked = iterate(&a, &linked_args);
    let offline = iterate(&b, &quick);
    let _ = server.kill();
    let _ = server.wait();
    assert_eq!(linked["iterations"], offline["iterations"]);
    assert_eq!(linked["iterations"].as_array().unwrap().len(), 2);
    assert_eq!(
        std::fs::read_to_string(a.join("drive-table2-z.csv")).unwrap(),
        std::fs::read_to_string(b.join("drive-table2-z.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn run_scores_every_variant_on_both_tables_as_iterate_scores_iteration_0() {
    // `run` of a record scenario gives each variant the acceptance `iterate` gives a drive. The
    // reference value: `iterate --levels 1 --iterations 0 --identical-rigs` plays the same
    // un-iterated drive from the same rest state (a fresh rig per test) and scores it with its
    // own target and skip; the two must agree to rounding.
    let scenario = example("record-fit-elcentro.toml");
    let dir = tmp("run-acceptance");
    let run = json(&[
        "run",
        scenario.to_str().unwrap(),
        "--no-csv",
        "--out",
        dir.join("run").to_str().unwrap(),
        "--format",
        "json",
    ]);
    let criteria = &run["acceptance_criteria"];
    let variants = run["variants"].as_array().unwrap();
    for v in variants {
        let a = &v["acceptance"];
        let tables = a["tables"]
            .as_array()
            .unwrap_or_else(|| panic!("no acceptance: {v}"));
        assert_eq!(tables.len(), 2, "both tables: {a}");
        for t in tables {
            let passed = t["psa_error_max_pct"].as_f64().unwrap()
                <= criteria["psa_error_max_pct"].as_f64().unwrap()
                && t["psa_error_rms_pct"].as_f64().unwrap()
                    <= criteria["psa_error_rms_pct"].as_f64().unwrap()
                && t["acc_rms_error_pct"].as_f64().unwrap() <= criteria["rms_error_pct"].as_f64().unwrap()
                && t["trs_outside_fraction"].as_f64().unwrap() == 0.0;
            assert_eq!(t["passed"].as_bool().unwrap(), passed, "{t}");
        }
    }
    let name = variants[0]["name"].as_str().unwrap();
    let it = json(&[
        "iterate",
        scenario.to_str().unwrap(),
        "--variant",
        name,
        "--levels",
        "1",
        "--iterations",
        "0",
        "--identical-rigs",
        "--out",
        dir.join("iterate").to_str().unwrap(),
        "--format",
        "json",
    ]);
    let ours = variants[0]["acceptance"]["tables"].as_array().unwrap();
    let theirs = it["iterations"][0]["tables"].as_array().unwrap();
    for (a, b) in ours.iter().zip(theirs) {
        for key in [
            "psa_error_max_pct",
            "psa_error_rms_pct",
            "acc_rms_error_pct",
            "disp_rms_error_m",
        ] {
            let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * y.abs().max(1e-12),
                "{key}: run {x} vs iterate {y}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
