//! End-to-end tests of `shaketable frf`, `shaketable spectrum` and `shaketable drive`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shaketable"))
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shaketable/tests/data")
        .join(name)
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-analysis-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cmd: &mut Command) -> (bool, String, String) {
    let Output {
        status,
        stdout,
        stderr,
    } = cmd.output().unwrap();
    (
        status.success(),
        String::from_utf8_lossy(&stdout).into_owned(),
        String::from_utf8_lossy(&stderr).into_owned(),
    )
}

/// A CSV `t,u,y` of xorshift white noise `u` through y[n] = 0.5 u[n] + 0.5 y[n-1] (first-order
/// low-pass, exact response 0.5 / (1 - 0.5 z^-1)), at 1 kHz.
fn frf_csv(dir: &Path) -> PathBuf {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut text = String::from("t,u,y\n");
    let mut y = 0.0;
    for i in 0..20_000 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        y = 0.5 * u + 0.5 * y;
        text.push_str(&format!("{},{u},{y}\n", i as f64 * 1e-3));
    }
    let p = dir.join("frf.csv");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn frf_json_matches_the_exact_first_order_response() {
    // Independent source: the difference equation's own transfer function at z = e^{jw}.
    let dir = temp_dir("frf");
    let csv = frf_csv(&dir);
    let (ok, out, err) = run(bin().args(["frf"]).arg(&csv).args([
        "--input",
        "u",
        "--output",
        "y",
        "--time",
        "t",
        "--nperseg",
        "512",
        "--format",
        "json",
    ]));
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["fs_hz"].as_f64().unwrap().round(), 1000.0);
    let pts = v["points"].as_array().unwrap();
    let mut checked = 0;
    for p in pts {
        let f = p["freq_hz"].as_f64().unwrap();
        let coh = p["coherence"].as_f64().unwrap();
        if coh <= 0.99 {
            continue;
        }
        let w = 2.0 * std::f64::consts::PI * f / 1000.0;
        let exact = 0.5 / ((1.0 - 0.5 * w.cos()).powi(2) + (0.5 * w.sin()).powi(2)).sqrt();
        let db = p["magnitude_db"].as_f64().unwrap();
        assert!((db - 20.0 * exact.log10()).abs() < 0.5, "{f} Hz");
        checked += 1;
    }
    assert!(checked > 200, "{checked}");
}

#[test]
fn frf_bad_csv_errors_name_line_and_column() {
    let dir = temp_dir("frfbad");
    let cases = [
        ("missing.csv", "t,u\n0,1\n0.001,2\n", "no column named 'y'"),
        ("text.csv", "t,u,y\n0,1,2\n0.001,x,2\n", "line 3, column 'u'"),
        ("nan.csv", "t,u,y\n0,1,2\n0.001,1,NaN\n", "line 3, column 'y'"),
        (
            "uneven.csv",
            "t,u,y\n0,1,2\n0.001,1,2\n0.002,1,2\n0.0035,1,2\n",
            "line 5",
        ),
    ];
    for (name, text, want) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let (ok, _, err) = run(bin()
            .arg("frf")
            .arg(&p)
            .args(["--input", "u", "--output", "y", "--time", "t"]));
        assert!(!ok, "{name} should fail");
        assert!(err.contains(want) && err.contains(name), "{name}: {err}");
    }
    let (ok, _, err) = run(bin()
        .arg("frf")
        .arg(dir.join("missing.csv"))
        .args(["--input", "u", "--output", "u"]));
    assert!(!ok && err.contains("--fs"), "{err}");
}

#[test]
fn spectrum_json_matches_the_lsim_golden_data() {
    // Independent source: tools/golden/analysis_spectrum.py (scipy lsim), same 40 log-spaced
    // periods 0.03-3 s, 5 % damping.
    let (ok, out, err) = run(bin().arg("spectrum").arg(data("analysis_elcentro.dat")).args([
        "--periods",
        "0.03:3:40",
        "--damping",
        "0.05",
        "--format",
        "json",
    ]));
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["damping"].as_f64(), Some(0.05));
    let pts = v["points"].as_array().unwrap();
    let golden = std::fs::read_to_string(data("analysis_spectrum_golden.txt")).unwrap();
    let rows: Vec<Vec<f64>> = golden
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .filter(|r: &Vec<f64>| r[0] == 0.05)
        .collect();
    assert_eq!(pts.len(), rows.len());
    for (p, r) in pts.iter().zip(&rows) {
        assert!((p["period_s"].as_f64().unwrap() / r[1] - 1.0).abs() < 1e-9);
        assert!((p["psa_g"].as_f64().unwrap() / r[2] - 1.0).abs() < 1e-9);
        assert!((p["sa_g"].as_f64().unwrap() / r[3] - 1.0).abs() < 1e-9);
        assert!((p["sd_m"].as_f64().unwrap() / r[4] - 1.0).abs() < 1e-9);
    }
}

#[test]
fn spectrum_compare_of_a_record_with_itself_is_all_inside() {
    let rec = data("analysis_elcentro.dat");
    let (ok, out, err) = run(bin().arg("spectrum").arg(&rec).arg("--compare").arg(&rec).args([
        "--periods",
        "0.1,1,2",
        "--band",
        "-10,30",
        "--format",
        "json",
    ]));
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["comparison"]["fraction_outside"].as_f64(), Some(0.0));
    let (ok, _, err) = run(bin().arg("spectrum").arg(&rec).args(["--periods", "0.1,abc"]));
    assert!(!ok && err.contains("periods"), "{err}");
}

#[test]
fn drive_refuses_over_stroke_and_fits_when_asked() {
    let dir = temp_dir("drive");
    let out = dir.join("drive.csv");
    let rec = data("analysis_elcentro.dat");
    let (ok, _, err) = run(bin().arg("drive").arg(&rec).arg("--out").arg(&out));
    assert!(!ok && err.contains("stroke") && err.contains("--fit"), "{err}");
    let (ok, stdout, err) = run(bin()
        .arg("drive")
        .arg(&rec)
        .arg("--fit")
        .arg("--out")
        .arg(&out)
        .args(["--format", "json"]));
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!((v["limit_use"]["stroke"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    let csv = std::fs::read_to_string(&out).unwrap();
    assert!(csv.starts_with("t,pos,vel,acc\n"));
    assert_eq!(csv.lines().count(), 1 + v["samples"].as_u64().unwrap() as usize);
}

#[test]
fn frf_refuses_constant_columns_naming_them() {
    let dir = temp_dir("frfconst");
    let noise = |i: usize| ((i * 7919) % 1013) as f64 / 1013.0 - 0.5;
    let table = |rows: usize, u: &dyn Fn(usize) -> f64, y: &dyn Fn(usize) -> f64| {
        let mut s = String::from("t,u,y\n");
        for i in 0..rows {
            s.push_str(&format!("{},{},{}\n", i as f64 * 1e-3, u(i), y(i)));
        }
        s
    };
    let cases = [
        (
            "zero_u.csv",
            table(4096, &|_| 0.0, &noise),
            "column 'u' (the input) is constant (0 on every row)",
        ),
        (
            "const_y.csv",
            table(4096, &noise, &|_| 1.5),
            "column 'y' (the output) is constant (1.5 on every row)",
        ),
        // Moves only after row 1024, which the single segment does not reach.
        (
            "tail_u.csv",
            table(1500, &|i| if i < 1024 { 2.0 } else { noise(i) }, &noise),
            "column 'u' (the input) has no power in any frequency bin: it is constant over the first 1024 rows",
        ),
    ];
    for (name, text, want) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let (ok, out, err) = run(bin()
            .arg("frf")
            .arg(&p)
            .args(["--input", "u", "--output", "y", "--fs", "1000"]));
        assert!(!ok, "{name} should fail: {out}");
        assert!(err.contains(want) && err.contains(name), "{name}: {err}");
        assert!(!out.contains("NaN"), "{name}: {out}");
    }
}
