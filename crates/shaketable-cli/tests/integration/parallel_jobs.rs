//! `--jobs`: `run`, `tune-sync`, `commission` and `tune-valves` give the same results on one
//! thread as on two (every run seeded by itself, results taken in the sequential order), and
//! refuse a thread count of 0 or above the limit with a message naming the flag.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-jobs-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn shaketable(args: &[&str], paths: &[&Path]) -> Output {
    Command::new(BIN).args(args).args(paths).output().unwrap()
}

/// The JSON on stdout of a successful command.
fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn run_gives_the_same_metrics_on_one_and_two_threads() {
    let dir = tmp("run");
    let run = |jobs: &str| {
        let out = dir.join(jobs);
        let mut doc = json(&shaketable(
            &[
                "run",
                "--format",
                "json",
                "--no-csv",
                "-q",
                "--duration",
                "2",
                "--jobs",
                jobs,
                "--out",
            ],
            &[&out, &example("paper-sync-random.toml")],
        ));
        // The speed keys from their definition: the variants' wall times summed (the cores'
        // busy time) over the run's wall time, and all simulated seconds over that busy time.
        let variants = doc["variants"].as_array().unwrap();
        let busy: f64 = variants.iter().map(|v| v["wall_time_s"].as_f64().unwrap()).sum();
        let (wall, simulated) = (
            doc["wall_time_s"].as_f64().unwrap(),
            doc["simulated_time_s"].as_f64().unwrap(),
        );
        let cores = doc["cores_busy"].as_f64().unwrap();
        assert!(
            (cores - busy / wall).abs() < 1e-9 * cores,
            "cores_busy {cores} vs {}",
            busy / wall
        );
        assert!(
            cores <= jobs.parse::<f64>().unwrap() * 1.01,
            "{cores} cores busy on {jobs} threads"
        );
        let per_core = doc["real_time_per_core"].as_f64().unwrap();
        let want = variants.len() as f64 * simulated / busy;
        assert!(
            (per_core - want).abs() < 1e-9 * want,
            "real_time_per_core {per_core} vs {want}"
        );
        for v in doc["variants"].as_array_mut().unwrap() {
            v.as_object_mut().unwrap().remove("wall_time_s");
        }
        doc["variants"].take()
    };
    let one = run("1");
    assert_eq!(one.as_array().map(Vec::len), Some(3), "{one}");
    assert_eq!(one, run("2"));
}

#[test]
fn tune_sync_gives_the_same_gains_and_costs_on_one_and_two_threads() {
    let dir = tmp("tune-sync");
    let tune = |jobs: &str| {
        let out = dir.join(format!("params-{jobs}.toml"));
        let mut doc = json(&shaketable(
            &[
                "tune-sync",
                "--law",
                "both",
                "--duration",
                "1.5",
                "--max-evaluations",
                "6",
                "--format",
                "json",
                "--quiet",
                "--jobs",
                jobs,
                "--out",
            ],
            &[&out, &example("paper-sync-random.toml")],
        ));
        doc.as_object_mut().unwrap().remove("out");
        (doc, std::fs::read_to_string(&out).unwrap())
    };
    let (one, file_one) = tune("1");
    let laws = one["laws"].as_array().unwrap();
    assert_eq!(laws.len(), 2, "{one}");
    assert!(laws.iter().all(|l| l["result"]["evaluations"].as_u64() > Some(0)));
    let (two, file_two) = tune("2");
    assert_eq!(one, two);
    assert_eq!(file_one, file_two);
}

#[test]
fn commission_gives_the_same_models_and_verification_on_one_and_two_threads() {
    let dir = tmp("commission");
    let commission = |jobs: &str| {
        let out = dir.join(jobs);
        let doc = json(&shaketable(
            &[
                "commission",
                "--ident-duration",
                "6",
                "--format",
                "json",
                "--jobs",
                jobs,
                "--out",
            ],
            &[&out, &example("paper-tracking-random.toml")],
        ));
        (doc, std::fs::read_to_string(out.join("params.toml")).unwrap())
    };
    let (one, file_one) = commission("1");
    assert_eq!(one["verification"].as_array().map(Vec::len), Some(6), "{one}");
    assert!(
        one["observer_check"]["forms"]
            .as_array()
            .is_some_and(|f| f.len() == 2)
    );
    let (two, file_two) = commission("2");
    assert_eq!(one, two);
    assert_eq!(file_one, file_two);
}

#[test]
fn tune_valves_gives_the_same_tuning_on_one_and_two_threads() {
    let tune = |jobs: &str| {
        json(&shaketable(
            &[
                "tune-valves",
                "--table",
                "0",
                "--format",
                "json",
                "--quiet",
                "--jobs",
                jobs,
            ],
            &[],
        ))
    };
    let one = tune("1");
    assert!(one["valves"].as_array().is_some_and(|v| v.len() > 1), "{one}");
    assert_eq!(one, tune("2"));
}

#[test]
fn a_thread_count_of_zero_or_above_the_limit_is_refused() {
    let dir = tmp("bad");
    let scenario = example("paper-sync-random.toml");
    for (command, jobs, message) in [
        ("run", "0", "--jobs must be at least 1"),
        ("tune-sync", "0", "--jobs must be at least 1"),
        ("commission", "2000", "--jobs 2000 is above the limit of 1024"),
        ("demo", "1025", "--jobs 1025 is above the limit of 1024"),
    ] {
        let mut cmd = Command::new(BIN);
        cmd.args([command, "--jobs", jobs, "--out"])
            .arg(dir.join(command));
        if command != "demo" {
            cmd.arg(&scenario);
        }
        let o = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{command} --jobs {jobs} ran");
        assert!(err.contains(message), "{command} --jobs {jobs}: {err}");
    }
}
