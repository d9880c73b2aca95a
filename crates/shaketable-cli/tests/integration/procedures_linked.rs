//! The procedures over the I/O link: `run`, `commission`, `tune-sync` and `tune-valves` with
//! `--plant HOST:PORT --lockstep` against `shaketable plant-server` give what the same
//! procedure gives offline on one simulated plant played as a rig (`--sequential`, the default
//! of `commission` and `tune-sync`): the same code drives both, the server steps the same plant
//! once per command frame, so the results are identical (the requirement is 1 %). Against the
//! identical fresh rigs (`--identical-rigs`) the identified models agree within 1 % from 0.1 to
//! 30 Hz (identification is the first test, from rest on both). A rig file written by
//! `describe` gives the gain design what the simulated plant's own description gives.
//! `tune-valves` runs its bench tests on the server's valve bench (the same plant's valves): the
//! gains and bandwidths agree with the offline tuning (requirement 1 %; they are identical).

use std::path::{Path, PathBuf};
use std::process::{Child, Command};

use serde_json::Value;
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::types::Dof;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-linked-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A plant server of `scenario` on a free loopback port: the child and its address.
fn serve(scenario: &Path) -> (Child, String) {
    crate::serve_plant(scenario, &[], &[])
}

fn ok(out: std::process::Output) -> Vec<u8> {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn shaketable(args: &[&str], extra: &[&str]) -> Vec<u8> {
    ok(Command::new(BIN).args(args).args(extra).output().unwrap())
}

fn params(dir: &Path) -> ControllerParamsFile {
    toml::from_str(&std::fs::read_to_string(dir.join("params.toml")).unwrap()).unwrap()
}

#[test]
fn commissioning_over_the_link_equals_the_offline_commissioning() {
    let scenario = example("paper-tracking-random.toml");
    let s = scenario.to_str().unwrap();
    let (mut server, addr) = serve(&scenario);
    let quick = ["--ident-duration", "6", "--no-verify"];
    let (a, b, c) = (
        tmp("commission-linked"),
        tmp("commission-offline"),
        tmp("commission-fresh"),
    );
    shaketable(
        &[
            "commission",
            s,
            "--plant",
            &addr,
            "--lockstep",
            "--out",
            a.to_str().unwrap(),
        ],
        &quick,
    );
    server.kill().ok();
    shaketable(&["commission", s, "--out", b.to_str().unwrap()], &quick);
    shaketable(
        &["commission", s, "--identical-rigs", "--out", c.to_str().unwrap()],
        &quick,
    );
    let linked = std::fs::read_to_string(a.join("params.toml")).unwrap();
    assert_eq!(linked, std::fs::read_to_string(b.join("params.toml")).unwrap());
    // The models' frequency responses against the fresh rigs' (evaluated from the files).
    let (pa, pc) = (params(&a), params(&c));
    let (ma, mc) = (pa.model_table(2, 1e-3).unwrap(), pc.model_table(2, 1e-3).unwrap());
    for t in 0..2 {
        let (ga, gc) = (
            ma[t][Dof::Z.index()].as_ref().unwrap(),
            mc[t][Dof::Z.index()].as_ref().unwrap(),
        );
        for k in 0..=200 {
            let f = 0.1 * 300f64.powf(k as f64 / 200.0);
            let (ha, hc) = (ga.freq_response(f), gc.freq_response(f));
            let rel = (ha - hc).norm() / hc.norm();
            assert!(rel < 0.01, "table {} at {f:.2} Hz: {:.3} %", t + 1, 100.0 * rel);
        }
    }
}

#[test]
fn sync_tuning_over_the_link_equals_the_offline_tuning() {
    let scenario = example("paper-sync-random.toml");
    let s = scenario.to_str().unwrap();
    let (mut server, addr) = serve(&scenario);
    let quick = [
        "--law",
        "smc",
        "--duration",
        "1.5",
        "--max-evaluations",
        "4",
        "--format",
        "json",
    ];
    let linked: Value = serde_json::from_slice(&shaketable(
        &["tune-sync", s, "--plant", &addr, "--lockstep"],
        &quick,
    ))
    .unwrap();
    server.kill().ok();
    let offline: Value = serde_json::from_slice(&shaketable(&["tune-sync", s], &quick)).unwrap();
    let gains = |doc: &Value| doc["laws"][0]["result"]["gains"].clone();
    assert!(gains(&linked)["k"].as_f64().unwrap() > 0.0, "{linked}");
    assert_eq!(gains(&linked), gains(&offline));
    assert_eq!(linked["baseline"], offline["baseline"]);
}

#[test]
fn a_run_over_the_link_equals_the_run_on_one_simulated_plant() {
    let scenario = example("paper-sync-random.toml");
    let s = scenario.to_str().unwrap();
    let (mut server, addr) = serve(&scenario);
    let common = ["--duration", "2", "--no-csv", "-q", "--format", "json"];
    let out = tmp("run-linked");
    let linked: Value = serde_json::from_slice(&shaketable(
        &[
            "run",
            s,
            "--plant",
            &addr,
            "--lockstep",
            "--out",
            out.to_str().unwrap(),
        ],
        &common,
    ))
    .unwrap();
    server.kill().ok();
    let out = tmp("run-sequential");
    let offline: Value = serde_json::from_slice(&shaketable(
        &["run", s, "--sequential", "--out", out.to_str().unwrap()],
        &common,
    ))
    .unwrap();
    let metrics = |doc: &Value| {
        doc["variants"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| {
                (
                    v["name"].clone(),
                    v["tracking"].clone(),
                    v["sync"].clone(),
                    v["forces"].clone(),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(metrics(&linked).len(), 3);
    assert_eq!(metrics(&linked), metrics(&offline));
}

#[test]
fn a_procedure_reaches_a_keyed_plant_server_with_the_same_key_only() {
    // A plant server with a link key answers only frames that carry its HMAC: `run --plant`
    // with the same key (here from an environment variable, as a lab keeps it off the command
    // line) gives the run of a loopback server without one (the previous test's reference, the
    // offline sequential run); without the key or with another one it cannot reach the plant.
    let scenario = example("paper-sync-random.toml");
    let s = scenario.to_str().unwrap();
    let key = "a-lab-link-key-of-32-characters!";
    let (mut server, addr) = crate::serve_plant(
        &scenario,
        &["--link-key-env", "SHAKETABLE_TEST_KEY"],
        &[("SHAKETABLE_TEST_KEY", key)],
    );
    let args = |out: &str| {
        vec![
            "run".to_string(),
            s.to_string(),
            "--plant".into(),
            addr.clone(),
            "--lockstep".into(),
            "--link-key-env".into(),
            "SHAKETABLE_TEST_KEY".into(),
            "--duration".into(),
            "2".into(),
            "--no-csv".into(),
            "-q".into(),
            "--format".into(),
            "json".into(),
            "--out".into(),
            tmp(out).to_str().unwrap().to_string(),
        ]
    };
    let wrong = Command::new(BIN)
        .args(args("run-keyed-wrong"))
        .env("SHAKETABLE_TEST_KEY", "another-key-of-32-characters-!!!")
        .output()
        .unwrap();
    assert_eq!(wrong.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("cannot reach the plant"));
    let linked: Value = serde_json::from_slice(&ok(Command::new(BIN)
        .args(args("run-keyed"))
        .env("SHAKETABLE_TEST_KEY", key)
        .output()
        .unwrap()))
    .unwrap();
    server.kill().ok();
    server.wait().ok();
    let out = tmp("run-keyed-offline");
    let offline: Value = serde_json::from_slice(&shaketable(
        &[
            "run",
            s,
            "--sequential",
            "--duration",
            "2",
            "--no-csv",
            "-q",
            "--format",
            "json",
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    ))
    .unwrap();
    for (a, b) in linked["variants"]
        .as_array()
        .unwrap()
        .iter()
        .zip(offline["variants"].as_array().unwrap())
    {
        assert_eq!(a["sync"], b["sync"]);
        assert_eq!(a["tracking"], b["tracking"]);
    }
}

#[test]
fn valve_tuning_over_the_link_equals_the_offline_tuning() {
    // The server's valve bench runs the valves of the scenario's plant (its seed's spreads and
    // null biases); the offline bench the same valves in-process.
    let scenario = example("paper-sync-random.toml");
    let s = scenario.to_str().unwrap();
    let (mut server, addr) = serve(&scenario);
    let (a, b) = (tmp("valves-linked"), tmp("valves-offline"));
    let common = ["--format", "json", "--quiet"];
    let linked: Value = serde_json::from_slice(&shaketable(
        &[
            "tune-valves",
            s,
            "--plant",
            &addr,
            "--lockstep",
            "--out",
            a.to_str().unwrap(),
        ],
        &common,
    ))
    .unwrap();
    // The installed tuning comes over the link too.
    let current: Value = serde_json::from_slice(&shaketable(
        &[
            "tune-valves",
            s,
            "--plant",
            &addr,
            "--from-current",
            "--table",
            "1",
        ],
        &common,
    ))
    .unwrap();
    server.kill().ok();
    let offline: Value = serde_json::from_slice(&shaketable(
        &["tune-valves", s, "--out", b.to_str().unwrap()],
        &common,
    ))
    .unwrap();
    assert_eq!(linked["plant"], addr.as_str());
    assert_eq!(offline["plant"], "simulation");
    let (lv, ov) = (
        linked["valves"].as_array().unwrap(),
        offline["valves"].as_array().unwrap(),
    );
    assert_eq!(lv.len(), 16);
    let close = |x: &Value, y: &Value, what: &str| {
        let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
        assert!(
            (x - y).abs() <= 0.01 * y.abs(),
            "{what}: {x} over the link, {y} offline"
        );
    };
    for (l, o) in lv.iter().zip(ov) {
        let name = format!("table {} valve {}", o["table"], o["actuator"]);
        for gain in ["displacement_gain", "velocity_gain", "feedforward_gain"] {
            close(&l["tuned"][gain], &o["tuned"][gain], &format!("{name} {gain}"));
        }
        for when in ["before", "after"] {
            close(
                &l[when]["bandwidth_hz"],
                &o[when]["bandwidth_hz"],
                &format!("{name} bandwidth {when}"),
            );
        }
    }
    // The same code on the same valves: the same numbers, the same files.
    assert_eq!(linked["valves"], offline["valves"]);
    assert_eq!(linked["tables"], offline["tables"]);
    for file in [
        "valve-tuning.toml",
        "valve-steps-table0.svg",
        "valve-steps-table1.svg",
    ] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
    let start = &current["valves"][0]["initial"];
    assert_eq!(start["displacement_gain"].as_f64(), Some(1.0), "{start}");
    assert_eq!(current["valves"].as_array().map(Vec::len), Some(8));
}
