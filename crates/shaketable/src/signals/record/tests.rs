//! Unit tests of the record readers, over the shared records of tests/data and made-up texts.

use super::*;

// Expected NPTS, DT and PGA of every real file: the table in tests/data/README.md (values
// obtained independently of this reader).
const FILES: [(&str, &str, usize, f64, f64); 8] = [
    (
        "elcentro.dat",
        include_str!("../../../tests/data/elcentro.dat"),
        1559,
        0.02,
        0.3188,
    ),
    (
        "elCentro.at2",
        include_str!("../../../tests/data/elCentro.at2"),
        1559,
        0.02,
        0.3188,
    ),
    (
        "RSN6_IMPVALL.I_I-ELC180.AT2",
        include_str!("../../../tests/data/RSN6_IMPVALL.I_I-ELC180.AT2"),
        5372,
        0.01,
        0.2808,
    ),
    (
        "H-E01140.AT2",
        include_str!("../../../tests/data/H-E01140.AT2"),
        7807,
        0.005,
        0.1395,
    ),
    (
        "H-E12140.AT2",
        include_str!("../../../tests/data/H-E12140.AT2"),
        7802,
        0.005,
        0.1433,
    ),
    (
        "GM11.AT2",
        include_str!("../../../tests/data/GM11.AT2"),
        8000,
        0.005,
        0.1634,
    ),
    (
        "GM12.AT2",
        include_str!("../../../tests/data/GM12.AT2"),
        4430,
        0.01,
        0.0597,
    ),
    (
        "RSN753_LOMAP_CLS000.AT2",
        include_str!("../../../tests/data/RSN753_LOMAP_CLS000.AT2"),
        7995,
        0.005,
        0.6447,
    ),
];

#[test]
fn every_shared_record_reads_with_its_documented_npts_dt_and_pga() {
    for (name, text, npts, dt, pga) in FILES {
        let r = parse_record(text, name, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.len(), npts, "{name}: NPTS");
        assert!((r.dt - dt).abs() < 1e-12, "{name}: DT {}", r.dt);
        // README gives PGA to 4 digits.
        assert!(
            (r.pga_g() - pga).abs() <= 0.00005 + 1e-9,
            "{name}: PGA {}",
            r.pga_g()
        );
    }
}

#[test]
fn the_two_peknold_files_hold_the_same_samples() {
    // Same data in two layouts (README): `#` header + padding 0.0, and NPTS + End Data.
    let a = parse_record(FILES[0].1, "elcentro.dat", None).unwrap();
    let b = parse_record(FILES[1].1, "elCentro.at2", None).unwrap();
    assert_eq!(a.accel_g, b.accel_g);
    assert_eq!(
        a.name,
        "Data for El Centro 1940 North South Component (Peknold Version)"
    );
    // First and last values as printed in the file.
    assert_eq!(a.accel_g[0], 0.00630);
    assert_eq!(*a.accel_g.last().unwrap(), 0.0);
    assert!((a.accel_g[1557] - -0.00006).abs() < 1e-15);
}

#[test]
fn peer_name_is_the_event_line_and_duration_is_last_sample_time() {
    let r = parse_record(FILES[2].1, "RSN6", None).unwrap();
    assert_eq!(r.name, "Imperial Valley-02, 5/19/1940, El Centro Array #9, 180");
    // (5372 - 1) * 0.01 s.
    assert!((r.duration() - 53.71).abs() < 1e-9);
    assert!((r.accel_ms2()[0] - 0.9984852e-3 * 9.8).abs() < 1e-15);
}

#[test]
fn crlf_old_peer_first_values_match_the_file() {
    let r = parse_record(FILES[3].1, "H-E01140.AT2", None).unwrap();
    assert_eq!(r.accel_g[0], 0.2118690e-02);
    assert_eq!(r.accel_g[4], -0.1362879e-03);
    assert_eq!(*r.accel_g.last().unwrap(), 0.8600895e-04);
}

#[test]
fn plain_one_column_needs_dt_and_uses_the_given_one() {
    let text = "0.0\n0.1\n-0.2\n0.05\n";
    let err = parse_record(text, "plain.txt", None).unwrap_err();
    assert!(matches!(err, RecordError::MissingDt { line: 1, .. }), "{err}");
    assert!(err.to_string().contains("plain.txt"));
    let r = parse_record(text, "plain.txt", Some(0.01)).unwrap();
    assert_eq!(r.accel_g, vec![0.0, 0.1, -0.2, 0.05]);
    assert_eq!(r.dt, 0.01);
    assert_eq!(r.name, "plain.txt");
    assert!((r.pga_g() - 0.2).abs() < 1e-15);
}

#[test]
fn plain_two_column_takes_dt_from_the_time_column() {
    let text = "time accel\n0.00 0.0\n0.02, 0.1\n0.04 -0.3\n0.06 0.2\n";
    let r = parse_record(text, "two.csv", None).unwrap();
    assert!((r.dt - 0.02).abs() < 1e-15);
    assert_eq!(r.accel_g, vec![0.0, 0.1, -0.3, 0.2]);
    assert_eq!(r.name, "time accel");
    let err = parse_record(text, "two.csv", Some(0.01)).unwrap_err();
    assert!(matches!(err, RecordError::DtConflict { .. }), "{err}");
}

#[test]
fn uneven_time_is_reported_at_its_line() {
    let text = "0.00 0.0\n0.02 0.1\n0.05 -0.3\n0.06 0.2\n";
    let err = parse_record(text, "uneven.txt", None).unwrap_err();
    assert!(matches!(err, RecordError::UnevenTime { line: 3, .. }), "{err}");
    assert!(err.to_string().starts_with("uneven.txt: line 3:"));
}

#[test]
fn non_numeric_value_names_line_and_token() {
    let text = "NPTS=  4, DT= .0100 SEC\n0.1 0.2\n0.3 x0.4\n";
    let err = parse_record(text, "bad.AT2", None).unwrap_err();
    assert_eq!(
        err,
        RecordError::NonNumeric {
            file: "bad.AT2".into(),
            line: 3,
            token: "x0.4".into()
        }
    );
}

#[test]
fn non_finite_value_is_rejected() {
    let text = "DT= 0.01\n0.1\nNaN\n0.2\n";
    let err = parse_record(text, "nan.txt", None).unwrap_err();
    assert!(matches!(err, RecordError::NonFinite { line: 3, .. }), "{err}");
    let text = "DT= 0.01\n0.1\n1e999\n";
    let err = parse_record(text, "inf.txt", None).unwrap_err();
    assert!(matches!(err, RecordError::NonFinite { line: 3, .. }), "{err}");
}

#[test]
fn npts_mismatch_is_reported_at_the_header_line() {
    let text = "PEER\nevent\nACCELERATION\nNPTS=  5, DT= .0100 SEC\n0.1 0.2 0.3\n";
    let err = parse_record(text, "short.AT2", None).unwrap_err();
    assert_eq!(
        err,
        RecordError::NptsMismatch {
            file: "short.AT2".into(),
            line: 4,
            declared: 5,
            found: 3
        }
    );
    // Surplus non-zero values are a mismatch too; surplus zeros are padding.
    let text = "NPTS=  2, DT= .0100 SEC\n0.1 0.2 0.3\n";
    assert!(matches!(
        parse_record(text, "long.AT2", None),
        Err(RecordError::NptsMismatch { found: 3, .. })
    ));
    let text = "NPTS=  2, DT= .0100 SEC\n0.1 0.2 0.0\n";
    assert_eq!(
        parse_record(text, "pad.AT2", None).unwrap().accel_g,
        vec![0.1, 0.2]
    );
}

#[test]
fn npts_without_dt_is_missing_dt_and_override_supplies_it() {
    let text = "NPTS=  3\n0.1 0.2 0.3\n";
    assert!(matches!(
        parse_record(text, "nodt.AT2", None),
        Err(RecordError::MissingDt { .. })
    ));
    assert_eq!(parse_record(text, "nodt.AT2", Some(0.005)).unwrap().dt, 0.005);
}

#[test]
fn bad_dt_values_are_rejected() {
    assert!(matches!(
        parse_record("DT= 0.0\n0.1\n", "zero.txt", None),
        Err(RecordError::InvalidDt { line: 1, .. })
    ));
    assert!(matches!(
        parse_record("0.1\n", "neg.txt", Some(-1.0)),
        Err(RecordError::InvalidGivenDt { .. })
    ));
    // A given interval's error names no line (it is not in the file).
    let e = parse_record("0.1\n", "g.txt", Some(0.0)).unwrap_err().to_string();
    assert!(!e.contains("line"), "{e}");
    assert!(matches!(
        parse_record("NPTS= 3, DT= 1e-300 SEC\n0.1 0.2 0.3\n", "tiny.AT2", None),
        Err(RecordError::InvalidDt { line: 1, .. })
    ));
}

#[test]
fn a_count_that_is_not_a_whole_number_is_an_error_not_a_skipped_check() {
    for npts in ["-5", "12345678901234567890123"] {
        let text = format!("NPTS= {npts}, DT= 0.01 SEC\n0.1 0.2 0.3\n");
        let e = parse_record(&text, "n.AT2", None).unwrap_err();
        assert!(matches!(e, RecordError::InvalidNpts { line: 1, .. }), "{e}");
    }
}

#[test]
fn velocity_displacement_and_other_units_are_refused() {
    let velocity = "PEER NGA STRONG MOTION DATABASE RECORD\nevent\n\
                    VELOCITY TIME SERIES IN UNITS OF CM/S\nNPTS= 2, DT= .0100 SEC\n0.1 0.2\n";
    let e = parse_record(velocity, "v.VT2", None).unwrap_err();
    assert!(matches!(e, RecordError::NotAcceleration { line: 3, .. }), "{e}");
    assert!(e.to_string().contains("VELOCITY"), "{e}");
    let cm = velocity.replace(
        "VELOCITY TIME SERIES IN UNITS OF CM/S",
        "ACCELERATION TIME SERIES IN UNITS OF CM/S/S",
    );
    assert!(matches!(
        parse_record(&cm, "cm.AT2", None),
        Err(RecordError::NotAcceleration { .. })
    ));
    let disp = velocity.replace("VELOCITY", "DISPLACEMENT");
    assert!(parse_record(&disp, "d.DT2", None).is_err());
}

#[test]
fn a_huge_token_is_quoted_short() {
    let text = format!("DT= 0.01\n0.1\n0.2 {}\n", "x".repeat(100_000));
    let e = parse_record(&text, "big.txt", None).unwrap_err().to_string();
    assert!(e.len() < 200, "{}", e.len());
    assert!(e.contains("100000 bytes"), "{e}");
}

#[test]
fn empty_and_header_only_inputs_are_errors() {
    assert!(matches!(
        parse_record("", "e", None),
        Err(RecordError::Empty { .. })
    ));
    assert!(matches!(
        parse_record("PEER\nNPTS= 0, DT= 0.01\n*** End Data ***\n", "h", None),
        Err(RecordError::Empty { .. })
    ));
}

#[test]
fn fortran_d_exponent_and_long_free_text_header_are_accepted() {
    let text = "line one\nline two\nline three\nline four\nline five\nline six\nline seven\n\
                NPTS= 2 DT= 0.02 SEC\n 1.0D-01 -2.5D-02\n*** End Data ***\ntrailing text\n";
    let r = parse_record(text, "f.AT2", None).unwrap();
    assert_eq!(r.accel_g, vec![0.1, -0.025]);
    assert_eq!(r.name, "line one");
}

#[test]
fn try_new_validates() {
    assert!(Record::try_new("r", 0.01, vec![0.1]).is_ok());
    assert!(Record::try_new("r", f64::NAN, vec![0.1]).is_err());
    assert!(Record::try_new("r", 0.01, vec![]).is_err());
    assert!(Record::try_new("r", 0.01, vec![f64::INFINITY]).is_err());
}

mod properties {
    use proptest::prelude::*;

    use super::super::*;
    use crate::test_support::{mutate, mutation};

    const PEER: &str = "PEER NGA STRONG MOTION DATABASE RECORD\nImperial Valley-02, 5/19/1940, El Centro Array #9, 180\n\
                        ACCELERATION TIME SERIES IN UNITS OF G\nNPTS=    8, DT=   .0100 SEC,\n\
                        0.1000000E-02 0.2000000E-02 -0.1000000E-02 0.5000000E-03\n\
                        0.1D-02 0.2E-02 -0.1E-02 0.0\n";
    const PLAIN: &str = "# 5 points at equal spacing of 0.02 sec\n0.1\n0.2\n-0.3\n0.0\n0.05\n";
    const TWO: &str = "time accel\n0.00 0.0\n0.02, 0.1\n0.04 -0.3\n0.06 0.2\n";

    /// What a parsed record must be: a dt in range, finite samples, at least one.
    fn check(text: &str, dt: Option<f64>) {
        if let Ok(r) = parse_record(text, "p", dt) {
            assert!(crate::limits::dt_in_range(r.dt), "{}", r.dt);
            assert!(!r.accel_g.is_empty() && r.accel_g.iter().all(|a| a.is_finite()));
            assert!(r.name.chars().count() <= MAX_NAME_CHARS.max(1));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2048))]

        #[test]
        fn arbitrary_text_never_panics(text in "(?s).{0,400}", dt in prop::option::of(-1.0f64..1.0)) {
            check(&text, dt);
        }

        #[test]
        fn mutated_records_never_panic(
            which in 0usize..3,
            edits in prop::collection::vec(mutation(), 1..6),
            dt in prop::option::of(prop_oneof![Just(0.01), Just(1e-300), Just(-1.0), Just(f64::NAN)]),
        ) {
            let base = [PEER, PLAIN, TWO][which];
            check(&mutate(base, &edits), dt);
        }
    }

    #[test]
    fn errors_quote_short_tokens_and_lines() {
        let long = "y".repeat(10_000);
        for text in [
            format!("DT= 0.01\n0.1 {long}\n"),
            format!("NPTS= {}, DT= 0.01\n0.1\n", "9".repeat(10_000)),
            format!("VELOCITY TIME SERIES {long}\nNPTS= 1, DT= 0.01\n0.1\n"),
        ] {
            let e = parse_record(&text, "f", None).unwrap_err().to_string();
            assert!(e.len() < 300, "{}", e.len());
        }
    }
}
