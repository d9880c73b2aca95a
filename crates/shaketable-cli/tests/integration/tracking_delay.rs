//! `run` reports a causal-inverse variant's delay-compensated tracking error `z^-p r - y`.
//! Reference: the same error computed here from the run's own CSV (columns `ref_z` and
//! `t<N>_pose_z`, every sample) with the lag the JSON states; and the lag itself must be the
//! one of the commissioned models: examples/tracking-params.toml's table 1 model has p = 2
//! zeros outside the unit circle (1.3999 ± 0.6068j), table 2's p = 4 (as eq 44's G_d), as
//! `commission` reports them.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

#[test]
fn the_delay_compensated_error_is_the_reference_delayed_by_the_inverse_lag_minus_the_pose() {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper-tracking-sine-20hz.toml");
    let out = std::env::temp_dir().join(format!("shaketable-delay-{}", std::process::id()));
    let run = Command::new(BIN)
        .args(["run", "--format", "json", "-q", "--duration", "2", "--out"])
        .arg(&out)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let doc: Value = serde_json::from_slice(&run.stdout).unwrap();
    let variants = doc["variants"].as_array().unwrap();
    // Only the causal feed-forward variants carry it.
    let with: Vec<&Value> = variants
        .iter()
        .filter(|v| !v["tracking_delay_compensated"].is_null())
        .collect();
    let names: Vec<&str> = with.iter().map(|v| v["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["feed-forward", "feed-forward + DOB (proposed)"]);
    let v = with[0];
    let d = &v["tracking_delay_compensated"];
    let csv = std::fs::read_to_string(out.join("feed-forward.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    let skip = 1000; // settle_s = 1 s at 1 kHz
    for (table, unstable_zeros) in [(1usize, 2usize), (2, 4)] {
        let p = d["lag_samples"][table - 1][2].as_u64().unwrap() as usize;
        assert_eq!(p, unstable_zeros, "table {table}");
        let (r, y) = (col("ref_z"), col(&format!("t{table}_pose_z")));
        let e: Vec<f64> = (skip.max(p)..rows.len())
            .map(|k| rows[k - p][r] - rows[k][y])
            .collect();
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        let max = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let json = &d["tracking"][table - 1];
        let (j_rms, j_max) = (
            json["rms"]["z"].as_f64().unwrap(),
            json["max"]["z"].as_f64().unwrap(),
        );
        // The CSV holds 17 significant digits (ryu, round trip): agreement to rounding.
        assert!(
            (j_rms - rms).abs() <= 1e-9 * rms,
            "table {table}: rms {j_rms} vs {rms}"
        );
        assert!(
            (j_max - max).abs() <= 1e-9 * max,
            "table {table}: max {j_max} vs {max}"
        );
        // The lag is most of the causal variant's error on a 20 Hz sine: without it the error
        // is smaller than the plain tracking error.
        let plain = v["tracking"][table - 1]["rms"]["z"].as_f64().unwrap();
        assert!(j_rms < plain, "table {table}: {j_rms} vs plain {plain}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
