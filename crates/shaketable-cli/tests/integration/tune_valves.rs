//! `shaketable tune-valves` end to end on the default plant's table 0 (paper 4.1: the valves
//! start below ~70 Hz and must all end above 100 Hz with one common step response).

use std::process::Command;

#[test]
fn tune_valves_json_reports_bandwidths_before_and_after() {
    let out = Command::new(env!("CARGO_BIN_EXE_shaketable"))
        .args(["tune-valves", "--table", "0", "--format", "json", "--quiet"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let valves = v["valves"].as_array().unwrap();
    assert_eq!(valves.len(), 8);
    for valve in valves {
        let before = valve["before"]["bandwidth_hz"].as_f64().unwrap();
        let after = valve["after"]["bandwidth_hz"].as_f64().unwrap();
        assert!(before < 75.0 && after > 100.0, "{valve}");
        assert!(valve["after"]["static_offset"].as_f64().unwrap().abs() < 1e-5);
    }
    let t = &v["tables"][0];
    let spread =
        t["bandwidth_after_hz"]["max"].as_f64().unwrap() - t["bandwidth_after_hz"]["min"].as_f64().unwrap();
    assert!(
        spread < 2.0,
        "after tuning the valves share one response: spread {spread} Hz"
    );
}

#[test]
fn tune_valves_names_a_bad_table_index() {
    let out = Command::new(env!("CARGO_BIN_EXE_shaketable"))
        .args(["tune-valves", "--table", "7", "--quiet"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--table 7"));
}

#[test]
fn tune_valves_names_the_plant_file_it_cannot_parse() {
    let dir = std::env::temp_dir().join(format!("tune-valves-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[plant]\nnum_tables = \"two\"\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_shaketable"))
        .args(["tune-valves", path.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("num_tables"), "{err}");
}
