//! Unit tests of the CSV reader and writer: errors that name the line and column, exact
//! numbers, block reading, quoting.

use super::writer::CsvWriter;
use super::*;

#[test]
fn reads_named_columns() {
    let t = Table::parse("t,u,y\n0,1,2\n0.001,3,4\n", "x.csv").unwrap();
    assert_eq!(t.rows(), 2);
    assert_eq!(t.column("y").unwrap(), &[2.0, 4.0]);
    assert!((t.uniform_step("t").unwrap() - 0.001).abs() < 1e-15);
}

#[test]
fn missing_column_lists_the_available_ones() {
    let t = Table::parse("t,u\n0,1\n", "x.csv").unwrap();
    let err = t.column("y").unwrap_err().to_string();
    assert!(err.contains("'y'") && err.contains("t, u"), "{err}");
}

#[test]
fn non_numeric_cell_names_line_and_column() {
    let err = Table::parse("t,u\n0,1\n1,abc\n", "x.csv")
        .unwrap_err()
        .to_string();
    assert!(err.contains("x.csv: line 3, column 'u'"), "{err}");
}

#[test]
fn nan_cell_is_rejected() {
    let err = Table::parse("t,u\n0,NaN\n", "x.csv").unwrap_err().to_string();
    assert!(
        err.contains("line 2, column 'u'") && err.contains("not finite"),
        "{err}"
    );
}

#[test]
fn uneven_sampling_names_the_line() {
    let t = Table::parse("t,u\n0,1\n1,1\n2,1\n3.5,1\n", "x.csv").unwrap();
    let err = t.uniform_step("t").unwrap_err().to_string();
    assert!(err.contains("line 5"), "{err}");
}

#[test]
fn short_row_is_rejected() {
    let err = Table::parse("t,u\n0,1\n1\n", "x.csv").unwrap_err().to_string();
    assert!(err.contains("line 3"), "{err}");
}

/// xorshift64: a seeded source for the generated cases.
fn xorshift(s: &mut u64) -> u64 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    *s
}

fn temp_file(tag: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("shaketable-csv-{tag}-{}.csv", std::process::id()))
}

#[test]
fn quoted_header_names_are_unquoted_and_trimmed() {
    let t = Table::parse(
        "\"t\", \"force, N\" ,\"say \"\"hi\"\"\",  plain \n0,1,2,3\n",
        "x.csv",
    )
    .unwrap();
    assert_eq!(t.headers, ["t", "force, N", "say \"hi\"", "plain"]);
    assert_eq!(t.column("force, N").unwrap(), &[1.0]);
    // Quoted numbers read too.
    let t = Table::parse("a,b\n\"1.5\", \" -2 \"\n", "x.csv").unwrap();
    assert_eq!(t.columns, [vec![1.5], vec![-2.0]]);
}

#[test]
fn comments_blank_lines_and_line_ends_keep_line_numbers() {
    let text = "# exported 2024\nt,u\n\n0,1\n   \n# note\n1,abc\n";
    let err = Table::parse(text, "x.csv").unwrap_err().to_string();
    assert!(
        err.contains("x.csv: line 7, column 'u': 'abc' is not a number"),
        "{err}"
    );
    for text in ["t,u\r\n0,1\r\n1,x\r\n", "t,u\r0,1\r1,x\r"] {
        let err = Table::parse(text, "x.csv").unwrap_err().to_string();
        assert!(err.contains("line 3, column 'u': 'x'"), "{text:?}: {err}");
    }
    let t = Table::parse("\u{feff}t,u\r\n 0 ,\t1\r\n1,2", "x.csv").unwrap();
    assert_eq!(t.headers, ["t", "u"]);
    assert_eq!(t.columns, [vec![0.0, 1.0], vec![1.0, 2.0]]);
}

#[test]
fn wrong_cell_counts_name_the_line_and_both_counts() {
    let err = Table::parse("t,u\n0,1\n0,1,2\n", "x.csv")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("x.csv: line 3: 3 cells, but the header has 2 columns"),
        "{err}"
    );
    let err = Table::parse("t,u,y\n0,1,2\n1\n", "x.csv")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("line 3: 1 cells, but the header has 3 columns"),
        "{err}"
    );
    // The count is reported before a bad cell of the same row.
    let err = Table::parse("t,u,y\n0,x\n", "x.csv").unwrap_err().to_string();
    assert!(
        err.contains("line 2: 2 cells, but the header has 3 columns"),
        "{err}"
    );
    let err = Table::parse("t,u\n0,\n", "x.csv").unwrap_err().to_string();
    assert!(err.contains("line 2, column 'u': '' is not a number"), "{err}");
}

#[test]
fn infinities_are_refused_naming_line_and_column() {
    for cell in ["inf", "-Infinity", "1e400"] {
        let err = Table::parse(&format!("t,u\n0,1\n1,{cell}\n"), "x.csv")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("line 3, column 'u': value {cell} is not finite")),
            "{err}"
        );
    }
}

#[test]
fn empty_header_only_and_unclosed_inputs_are_errors() {
    let cases: [(&str, &str); 7] = [
        ("", "the header row is empty"),
        ("\n\n  \n# only a comment\n", "the header row is empty"),
        (",,\n1,2,3\n", "the header row is empty"),
        ("t,u\n", "no data rows after the header"),
        ("t,u\n# nothing\n\n", "no data rows after the header"),
        (
            "t,\"u\n0,1\n",
            "line 1: a quoted cell opens here and is never closed",
        ),
        (
            "t,u\n0,\"1\n",
            "line 2: a quoted cell opens here and is never closed",
        ),
    ];
    for (text, want) in cases {
        let err = Table::parse(text, "x.csv").unwrap_err().to_string();
        assert!(
            err.starts_with("x.csv: ") && err.contains(want),
            "{text:?}: {err}"
        );
    }
    let err = Table::parse_bytes(b"t,\xff\xfe\n1,2\n", "x.csv")
        .unwrap_err()
        .to_string();
    assert!(err.contains("line 1: the header row is not UTF-8 text"), "{err}");
}

#[test]
fn long_cells_and_names_are_clipped_in_errors() {
    let long = "7".repeat(50) + &"z".repeat(2_000_000);
    let err = Table::parse(&format!("t,u\n0,{long}\n"), "x.csv")
        .unwrap_err()
        .to_string();
    assert!(err.len() < 160 && err.contains("(2000050 bytes)"), "{err}");
    let name = "n".repeat(10_000);
    let t = Table::parse(&format!("t,{name}\n0,1\n"), "x.csv").unwrap();
    let err = t.column(&name[1..]).unwrap_err().to_string();
    assert!(err.len() < 250, "{err}");
    let err = Table::parse(&format!("t,{name}\n0,x\n"), "x.csv")
        .unwrap_err()
        .to_string();
    assert!(err.len() < 160, "{err}");
}

#[test]
fn binary_junk_is_an_error_not_a_panic() {
    let mut s = 0x2545_F491_4F6C_DD1D;
    for len in [1, 2, 7, 64, 1000, 100_000] {
        for _ in 0..20 {
            let mut junk: Vec<u8> = (0..len).map(|_| xorshift(&mut s) as u8).collect();
            if let Ok(t) = Table::parse_bytes(&junk, "junk.bin") {
                assert!(t.columns.iter().all(|c| c.len() == t.rows()));
            }
            // Junk under a valid header.
            junk.splice(0..0, b"t,u\n".iter().copied());
            if let Err(e) = Table::parse_bytes(&junk, "junk.bin") {
                assert!(e.to_string().len() < 250, "{e}");
            }
        }
    }
}

#[test]
fn cells_read_as_the_standard_library_reads_them() {
    let cells = [
        "1",
        "-1",
        "+1",
        ".5",
        "5.",
        "-.5e-3",
        "1e5",
        "1E-5",
        "1e+5",
        "007",
        "0.1",
        "-0",
        "0x10",
        "1_0",
        "e5",
        ".",
        "-",
        "+",
        "1e",
        "1e+",
        "1.2.3",
        "--1",
        "1 2",
        "nan",
        "NaN",
        "inf",
        "+inf",
        "-inf",
        "infinity",
        "1.7976931348623157e308",
        "1.7976931348623159e308",
        "4.9e-324",
        "2e-324",
        "2.2250738585072011e-308",
        "123456789012345678901234567890",
        "0.000000000000000000000000000000000000000000001",
        "3.14159265358979323846264338327950288419716939937510",
    ];
    for cell in cells {
        let got = Table::parse(&format!("a\n{cell}\n"), "x.csv");
        match cell.parse::<f64>() {
            Ok(v) if v.is_finite() => {
                let t = got.unwrap_or_else(|e| panic!("{cell}: {e}"));
                assert_eq!(t.columns[0][0].to_bits(), v.to_bits(), "{cell}");
            }
            Ok(_) => assert!(got.unwrap_err().to_string().contains("not finite"), "{cell}"),
            Err(_) => assert!(got.unwrap_err().to_string().contains("not a number"), "{cell}"),
        }
    }
    // Random finite doubles in the usual spellings.
    let mut s = 0x9E37_79B9_7F4A_7C15;
    let mut text = String::from("a,b,c,d\n");
    let mut want = Vec::new();
    while want.len() < 20_000 {
        let v = f64::from_bits(xorshift(&mut s));
        if v.is_finite() {
            text.push_str(&format!("{v},{v:e},{v:.17e},{:.6}\n", v * 1e-300));
            want.push(v);
        }
    }
    let t = Table::parse(&text, "x.csv").unwrap();
    for (i, v) in want.iter().enumerate() {
        for c in 0..3 {
            assert_eq!(t.columns[c][i].to_bits(), v.to_bits(), "row {i} column {c}");
        }
        let d: f64 = format!("{:.6}", v * 1e-300).parse().unwrap();
        assert_eq!(t.columns[3][i].to_bits(), d.to_bits(), "row {i}");
    }
}

#[test]
fn written_columns_read_back_bit_for_bit() {
    let mut s = 0x1234_5678_9ABC_DEF1;
    let specials = [
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        5e-324,
        -2.5e-310,
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        0.1,
        1.0 / 3.0,
        1e21,
        1e-7,
        123456789.0,
    ];
    let headers = ["t_s", "ref_x", "t1_pose_x", "t1_force_n_X1", "t1_valve_Z4"];
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); headers.len()];
    for r in 0..5_000 {
        columns[0].push(r as f64 * 1e-3);
        for col in &mut columns[1..] {
            let v = f64::from_bits(xorshift(&mut s));
            col.push(if r < specials.len() {
                specials[r]
            } else if v.is_finite() {
                v
            } else {
                (xorshift(&mut s) as f64 / u64::MAX as f64 - 0.5) * 1e5
            });
        }
    }
    let path = temp_file("roundtrip");
    let cols: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    write_columns(&path, &headers, &cols).unwrap();
    let t = Table::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(t.headers, headers);
    for (got, want) in t.columns.iter().zip(&columns) {
        let got: Vec<u64> = got.iter().map(|v| v.to_bits()).collect();
        let want: Vec<u64> = want.iter().map(|v| v.to_bits()).collect();
        assert_eq!(got, want);
    }
}

#[test]
fn writer_quotes_awkward_names_and_refuses_ragged_input() {
    let mut w = CsvWriter::new(Vec::new(), &["a", "b, c", "say \"hi\""]).unwrap();
    w.row([1.0, -0.5, 1e-9]).unwrap();
    assert!(w.row([1.0]).is_err());
    let text = String::from_utf8(w.finish().unwrap()).unwrap();
    assert_eq!(text, "a,\"b, c\",\"say \"\"hi\"\"\"\n1.0,-0.5,1e-9\n");
    let t = Table::parse(&text, "x.csv").unwrap();
    assert_eq!(t.headers, ["a", "b, c", "say \"hi\""]);
    let path = temp_file("ragged");
    let err = write_columns(&path, &["a", "b"], &[&[1.0, 2.0], &[1.0]]).unwrap_err();
    assert!(err.to_string().contains("'b' has 1 rows"), "{err}");
}

#[test]
fn text_cells_are_quoted_as_names_are_and_empty_cells_stay_bare() {
    let text = text_table(
        &["section", "quantity", "ours"],
        [["2.5", "pump flow, all tables", "1600"], ["2.2", " padded", ""]],
    )
    .unwrap();
    assert_eq!(
        text,
        "section,quantity,ours\n2.5,\"pump flow, all tables\",1600\n2.2,\" padded\",\n"
    );
    let mut w = CsvWriter::new(Vec::new(), &["a", "b"]).unwrap();
    assert!(w.text_row(["1"]).is_err());
}

#[test]
fn block_reading_matches_whole_text_parsing() {
    let mut inputs: Vec<Vec<u8>> = [
        "t,u\n0,1\n1,abc\n",
        "# exported\nt,u\n\n0,1\n   \n# note\n1,2\n",
        "\u{feff}t,u\r\n 0 ,\t1\r\n1,2",
        "t,u\r0,1\r1,x\r",
        "\"t\", \"force,\nN\" \n0,\"1\"\n\"2\",\"3\n\"\n",
        "t,u\n0,\"1\n",
        "t,\"u\n0,1\n",
        "t,u,y\n0,1,2\n1\n",
        "t,u\n0,1,2\n",
        "t,u\n0,inf\n",
        "",
        "t,u\n",
        "\u{feff}",
        "\u{feff}a",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect();
    let mut s = 0x51ED_2701_F00D_CAFE;
    let alphabet = b"0123456789.,,,\"\n\n\r# e-+x";
    for len in [3, 10, 40, 200, 2000] {
        for _ in 0..30 {
            let mut text = b"a,b,c\n".to_vec();
            text.extend((0..len).map(|_| alphabet[xorshift(&mut s) as usize % alphabet.len()]));
            inputs.push(text);
        }
    }
    let mut text = String::from("t,u,y\n");
    for i in 0..3000 {
        text.push_str(&format!("{},{},{}\n", i as f64 * 1e-3, (i as f64).sin(), i % 7));
    }
    inputs.push(text.into_bytes());
    for input in &inputs {
        let whole = Table::parse_bytes(input, "x.csv").map_err(|e| e.to_string());
        for block in [1, 2, 3, 5, 7, 16, 64, 4096] {
            let blocks = Table::read_from(input.as_slice(), "x.csv", block).map_err(|e| e.to_string());
            assert_eq!(
                blocks,
                whole,
                "block {block}: {:?}",
                String::from_utf8_lossy(input)
            );
        }
    }
}

#[test]
fn a_long_line_is_read_in_linear_time() {
    // 20 MB without a line end, read in 4 kB blocks: quadratic re-scanning would take minutes.
    let mut text = b"t,u\n0,".to_vec();
    text.extend(std::iter::repeat_n(b'7', 20_000_000));
    text.extend_from_slice(b"x\n");
    let err = Table::read_from(text.as_slice(), "x.csv", 4096)
        .unwrap_err()
        .to_string();
    assert!(err.contains("line 2, column 'u'") && err.len() < 160, "{err}");
}
