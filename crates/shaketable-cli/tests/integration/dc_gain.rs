//! The fixed DC gain of the ARX fits: `commission` holds both fits to `B(1)/A(1) = 1` by default
//! (`--dc-gain free` keeps the free fits, `--dc-gain G` another gain), `identify` fits freely
//! unless given `--dc-gain G`; the JSON reports the gain held to and the free fit's gain.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn record() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaketable/tests/data/tracking_gd_random.csv")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-dcgain-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn commission(out: &Path, extra: &[&str]) -> Value {
    json(
        &Command::new(BIN)
            .args(["commission", "--no-verify", "--format", "json", "--out"])
            .arg(out)
            .arg(example("paper-tracking-random.toml"))
            .args(extra)
            .output()
            .unwrap(),
    )
}

#[test]
fn commission_fixes_the_dc_gain_at_one_by_default_and_free_keeps_the_free_fit() {
    let dir = tmp("commission");
    let fixed = commission(&dir.join("fixed"), &[]);
    let free = commission(&dir.join("free"), &["--dc-gain", "free"]);
    let other = commission(&dir.join("other"), &["--dc-gain", "0.95"]);
    assert_eq!(f(&fixed["dc_gain"]), 1.0);
    assert!(free["dc_gain"].is_null(), "{}", free["dc_gain"]);
    let (mf, mfree, mo) = (
        fixed["models"].as_array().unwrap(),
        free["models"].as_array().unwrap(),
        other["models"].as_array().unwrap(),
    );
    assert_eq!(mf.len(), 2);
    for ((a, b), c) in mf.iter().zip(mfree).zip(mo) {
        assert_eq!(f(&a["dc_gain_fixed"]), 1.0);
        assert!(b["dc_gain_fixed"].is_null());
        for fit in ["rls", "batch"] {
            assert!(
                (f(&a[fit]["dc_gain"]) - 1.0).abs() < 1e-9,
                "{fit}: {}",
                a[fit]["dc_gain"]
            );
            assert!(
                (f(&c[fit]["dc_gain"]) - 0.95).abs() < 1e-9,
                "{fit}: {}",
                c[fit]["dc_gain"]
            );
            // The free fit of the same record is reported beside the fixed one.
            assert_eq!(f(&a[fit]["free_dc_gain"]), f(&b[fit]["dc_gain"]));
            assert_eq!(f(&b[fit]["free_dc_gain"]), f(&b[fit]["dc_gain"]));
        }
    }
    let md = std::fs::read_to_string(dir.join("fixed").join("commission.md")).unwrap();
    assert!(md.contains("DC gain of the free fit"), "{md}");
    let installed = |d: &str| std::fs::read_to_string(dir.join(d).join("params.toml")).unwrap();
    assert_ne!(installed("fixed"), installed("free"));
}

#[test]
fn identify_fits_freely_by_default_and_holds_a_given_dc_gain() {
    let identify = |extra: &[&str]| {
        json(
            &Command::new(BIN)
                .arg("identify")
                .arg(record())
                .args([
                    "--input", "ref_mm", "--output", "disp_mm", "--na", "6", "--nb", "7", "--time", "t",
                    "--format", "json",
                ])
                .args(extra)
                .output()
                .unwrap(),
        )
    };
    let free = identify(&[]);
    let fixed = identify(&["--dc-gain", "1"]);
    assert!(free["dc_gain_fixed"].is_null());
    assert_eq!(f(&fixed["dc_gain_fixed"]), 1.0);
    for fit in ["rls", "batch"] {
        assert_eq!(f(&free[fit]["free_dc_gain"]), f(&free[fit]["dc_gain"]));
        assert!(
            (f(&fixed[fit]["dc_gain"]) - 1.0).abs() < 1e-9,
            "{}",
            fixed[fit]["dc_gain"]
        );
        assert_eq!(f(&fixed[fit]["free_dc_gain"]), f(&free[fit]["dc_gain"]));
    }
    let text = Command::new(BIN)
        .arg("identify")
        .arg(record())
        .args([
            "--input",
            "ref_mm",
            "--output",
            "disp_mm",
            "--na",
            "2",
            "--nb",
            "2",
            "--dt",
            "0.001",
            "--dc-gain",
            "1",
        ])
        .output()
        .unwrap();
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("DC gain fixed"));
}

#[test]
fn a_dc_gain_that_is_neither_a_number_nor_free_is_a_usage_error() {
    for (cmd, bad) in [("identify", "one"), ("commission", "1e9"), ("commission", "nan")] {
        let mut c = Command::new(BIN);
        c.arg(cmd);
        if cmd == "identify" {
            c.arg(record()).args([
                "--input", "ref_mm", "--output", "disp_mm", "--na", "2", "--nb", "2", "--dt", "0.001",
            ]);
        } else {
            c.arg(example("paper-tracking-random.toml"))
                .args(["--out"])
                .arg(tmp("bad"));
        }
        let o = c.args(["--dc-gain", bad]).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd} --dc-gain {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--dc-gain") && err.contains("free"), "{err}");
    }
}
