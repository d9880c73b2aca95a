//! Unit tests of the scenario spec.

use super::*;
use crate::control::interlock::InterlockParams;

const SINE: &str = r#"
name = "t"
duration_s = 2.0
[reference.z]
signal = "sine"
amplitude = 2.0
freq_hz = 12.0
[[variant]]
name = "none"
[[variant]]
name = "ASMC"
sync = { law = "asmc", k = 8.6 }
tracking = { feedforward = "preview", dob = true }
"#;

#[test]
fn interlock_table_sets_the_tests_limits_in_si() {
    let text = format!(
        "{SINE}[interlock]\nacceleration_g = 3.0\nsync_error_mm = 1.5\nsync_response_time_s = 0.004\nbalance_pressure_min_mpa = 0.8\n"
    );
    let spec = ScenarioSpec::from_toml(&text).unwrap();
    spec.validate().unwrap();
    let p = spec.interlock.params(1e-3);
    let d = InterlockParams::paper_defaults(1e-3);
    // 3 g with g = 9.8 m/s^2 (units::G), on every actuator line.
    assert!((p.actuator_acceleration_ms2[5] - 29.4).abs() < 1e-12);
    // Rotational DOF limits scale with the translational ones: 3 g / 2.2 g.
    assert!((p.dof_acceleration[3] / d.dof_acceleration[3] - 3.0 / 2.2).abs() < 1e-12);
    assert_eq!(p.sync_error[2], 1.5e-3);
    assert_eq!(p.sync_response_time_s, 0.004);
    assert_eq!(p.balance_pressure_min_pa, 0.8e6);
    // Unset fields keep the defaults.
    assert_eq!(p.actuator_velocity_ms, d.actuator_velocity_ms);
    // No table at all: the defaults.
    let plain = ScenarioSpec::from_toml(SINE).unwrap();
    assert_eq!(plain.interlock.params(1e-3).dof_acceleration, d.dof_acceleration);
}

#[test]
fn bad_interlock_limit_names_its_field() {
    let text = format!("{SINE}[interlock]\nvelocity_ms = 0.0\n");
    let err = ScenarioSpec::from_toml(&text).unwrap().validate().unwrap_err();
    assert!(err.to_string().contains("interlock.velocity_ms"), "{err}");
    // The response time may be 0 (prediction off), not negative nor over 1 s.
    let off = format!("{SINE}[interlock]\nsync_response_time_s = 0.0\n");
    ScenarioSpec::from_toml(&off).unwrap().validate().unwrap();
    for bad in ["-0.001", "1.5", "nan"] {
        let text = format!("{SINE}[interlock]\nsync_response_time_s = {bad}\n");
        let err = ScenarioSpec::from_toml(&text).unwrap().validate().unwrap_err();
        assert!(
            err.to_string().contains("interlock.sync_response_time_s"),
            "{bad}: {err}"
        );
    }
}

#[test]
fn parses_references_and_variants() {
    let s = ScenarioSpec::from_toml(SINE).unwrap();
    s.validate().unwrap();
    assert_eq!(s.variants.len(), 2);
    assert_eq!(s.variants[1].sync.law, SyncLaw::Asmc);
    assert_eq!(s.variants[1].sync.k, Some(8.6));
    assert_eq!(s.variants[1].tracking.feedforward, FeedForward::Preview);
    assert!(s.variants[0].base.ifs && s.variants[0].base.gbc);
    let refs = s.references();
    assert_eq!(refs.len(), 1);
    assert_eq!(refs[0].0, Dof::Z);
}

#[test]
fn unknown_field_is_an_error_naming_it() {
    let text = SINE.replace("freq_hz = 12.0", "freq_hz = 12.0\nfrequency = 3");
    let err = ScenarioSpec::from_toml(&text).unwrap_err().to_string();
    assert!(err.contains("frequency"), "{err}");
}

#[test]
fn bad_values_name_the_field() {
    let s = ScenarioSpec::from_toml(&SINE.replace("duration_s = 2.0", "duration_s = -1")).unwrap();
    assert_eq!(
        s.validate().unwrap_err(),
        invalid("duration_s", "must be a positive number of seconds")
    );
    let s = ScenarioSpec::from_toml(&SINE.replace("freq_hz = 12.0", "freq_hz = 0.0")).unwrap();
    let err = s.validate().unwrap_err().to_string();
    assert!(err.contains("reference.z.freq_hz"), "{err}");
    let s = ScenarioSpec::from_toml(&SINE.replace("[reference.z]", "[reference.w]")).unwrap();
    assert!(s.validate().unwrap_err().to_string().contains("reference.w"));
}

#[test]
fn names_that_leave_a_directory_or_repeat_are_refused() {
    for (from, to, field) in [
        ("name = \"t\"", "name = \"../../x\"", "name"),
        ("name = \"t\"", "name = \"\"", "name"),
        ("name = \"ASMC\"", "name = \"none\"", "variant[1].name"),
        ("name = \"ASMC\"", "name = \"a/b\"", "variant[1].name"),
        ("duration_s = 2.0", "duration_s = 1e20", "duration_s"),
    ] {
        let s = ScenarioSpec::from_toml(&SINE.replacen(from, to, 1)).unwrap();
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("`{field}`")), "{to}: {e}");
    }
}

mod properties {
    use proptest::prelude::*;

    use super::super::*;
    use crate::test_support::{mutate, mutation};

    const EXAMPLES: [&str; 5] = [
        include_str!("../../../../../examples/paper-sync-sine-12hz.toml"),
        include_str!("../../../../../examples/paper-tracking-random.toml"),
        include_str!("../../../../../examples/plant-step.toml"),
        include_str!("../../../../../examples/paper-compound-elcentro.toml"),
        include_str!("../../../../../examples/record-fit-elcentro.toml"),
    ];

    /// Parse, validate and, for a valid scenario, build a short piece of every reference
    /// that needs no file: nothing may panic.
    fn exercise(text: &str) {
        let Ok(spec) = ScenarioSpec::from_toml(text) else {
            return;
        };
        if spec.validate().is_err() {
            return;
        }
        let _ = spec.interlock.params(1e-3);
        let dt = 1e-3;
        let n = crate::limits::sample_count(spec.duration_s, dt)
            .unwrap_or(0)
            .clamp(2, 2000);
        // Files are stood in for by a short record and a short drive, so the record and
        // drive options (window, pads, taper, resampling) meet mutated values too; pads
        // past 10 s are left out to keep each case short.
        let record = crate::signals::record::Record::try_new(
            "r",
            0.02,
            (0..60).map(|k| 0.1 * (k as f64 * 0.7).sin()).collect(),
        )
        .ok()
        .map(crate::experiment::reference::SignalSource::Record);
        let drive = crate::experiment::reference::SignalSource::Drive(
            crate::signals::trajectory::Trajectory::from_position(
                (0..50).map(|k| 1e-3 * (k as f64 * 0.3).sin()).collect(),
                0.01,
            ),
        );
        for (dof, signal) in spec.references() {
            let source = match &signal {
                SignalSpec::Record { pad_s, .. } if *pad_s > 10.0 => continue,
                SignalSpec::Record { .. } => record.as_ref(),
                SignalSpec::Drive { .. } => Some(&drive),
                _ => None,
            };
            let _ = crate::experiment::reference::signal_trajectory(dof, &signal, n, dt, spec.seed, source);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1024))]

        #[test]
        fn arbitrary_text_never_panics(text in "(?s).{0,300}") {
            exercise(&text);
        }

        #[test]
        fn mutated_scenarios_never_panic(
            which in 0usize..EXAMPLES.len(),
            edits in prop::collection::vec(mutation(), 1..6),
        ) {
            exercise(&mutate(EXAMPLES[which], &edits));
        }
    }
}
