//! Records and drives played as labs play them: `shaketable drive REC --out d.csv` then a
//! scenario with `signal = "drive"` runs it; three axes play a drive and two records at once
//! (one fitted to the table); a drive over a table limit is refused before anything moves,
//! naming the limit, the axis, the time and the file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");

fn lib_data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shaketable/tests/data")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "shaketable-drive-scenarios-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn shaketable(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn drive(dir: &Path, out: &str, extra: &[&str]) {
    let rec = lib_data("elcentro.dat");
    let out = dir.join(out);
    let mut args = vec!["drive", rec.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = shaketable(&args);
    assert!(
        o.status.success(),
        "drive: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A scenario of `seconds` (base loop only) with `references` as its reference tables.
fn scenario(dir: &Path, seconds: f64, references: &str) -> PathBuf {
    let text = format!(
        "name = \"drives\"\nduration_s = {seconds}\nseed = 1\n{references}\n[[variant]]\nname = \"base\"\n\
         [plant.balance]\ninitial_charge = \"static_load\"\n"
    );
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(dir: &Path, scenario: &Path) -> Output {
    let out = dir.join("out");
    shaketable(&[
        "run",
        "--format",
        "json",
        "--no-csv",
        "-q",
        "--out",
        out.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ])
}

#[test]
fn a_drive_written_by_drive_plays_in_a_scenario_with_records_on_the_other_axes() {
    let dir = tmp("play");
    // The drive command's CSV at the record's 20 ms step, resampled to the 1 ms period.
    drive(&dir, "x.csv", &["--target-pga", "0.1", "--axis", "x"]);
    // Paths in the scenario are relative to it: the records are two folders up from `dir`'s
    // copy, so copy them beside it.
    std::fs::copy(lib_data("elcentro.dat"), dir.join("elcentro.dat")).unwrap();
    std::fs::copy(lib_data("RSN6_IMPVALL.I_I-ELC180.AT2"), dir.join("rsn6.at2")).unwrap();
    let s = scenario(
        &dir,
        3.0,
        "[reference.x]\nsignal = \"drive\"\nfile = \"x.csv\"\n\
         [reference.y]\nsignal = \"record\"\nfile = \"rsn6.at2\"\ntarget_pga_g = 0.05\npad_s = 1.0\ntaper_s = 0.5\nstart_s = 2.0\nend_s = 12.0\n\
         [reference.z]\nsignal = \"record\"\nfile = \"elcentro.dat\"\nscale = 3.0\nfit = true\nstart_s = 1.5\nend_s = 3.0\npad_s = 0.5\ntaper_s = 0.25\nhighpass_hz = 0.2\n",
    );
    let o = run(&dir, &s);
    let stderr = String::from_utf8_lossy(&o.stderr);
    // 0, or 3 when the interlock stopped the variant (the fitted z plays at a table limit).
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{stderr}");
    // The fit is reported with its scale and the binding limit.
    assert!(
        stderr.contains("note: reference.z (file elcentro.dat): fit = true: the drive is scaled by")
            && stderr.contains(" limit"),
        "{stderr}"
    );
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    let v = &doc["variants"][0];
    assert_eq!(v["name"], "base", "{doc}");
}

#[test]
fn a_drive_over_a_limit_is_refused_before_anything_moves() {
    let dir = tmp("refuse");
    // Made for a 0.15 m stroke and fitted to it: too long for the 0.1 m stroke of z.
    drive(&dir, "z.csv", &["--axis", "z", "--stroke", "0.15", "--fit"]);
    // The whole drive (31 s and its 5 s pads) is played and checked.
    let s = scenario(
        &dir,
        42.0,
        "[reference.z]\nsignal = \"drive\"\nfile = \"z.csv\"\n",
    );
    let o = run(&dir, &s);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    for words in [
        "reference.z (file z.csv)",
        "the drive exceeds the table's stroke limit on z at t = ",
        "the table allows 0.1000 m",
    ] {
        assert!(stderr.contains(words), "{words}: {stderr}");
    }
    // Refused while the scenario is read: no run started, nothing written.
    assert!(!dir.join("out").exists(), "{stderr}");
    assert!(o.stdout.is_empty());
}
