use super::*;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// README.md and every docs/*.md, by path from the repository root.
fn pages(root: &Path) -> BTreeMap<String, String> {
    let mut names = vec!["README.md".to_string()];
    for entry in std::fs::read_dir(root.join("docs")).unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") {
            names.push(format!("docs/{name}"));
        }
    }
    names
        .into_iter()
        .map(|n| {
            let text = std::fs::read_to_string(root.join(&n)).unwrap();
            (n, text)
        })
        .collect()
}

#[test]
fn the_docs_name_only_commands_paths_and_items_that_exist() {
    let root = root();
    let ws = Workspace::load(&root);
    let pages = pages(&root);
    let mut findings = Vec::new();
    let mut commands = 0;
    for (name, text) in &pages {
        commands += pieces(text)
            .iter()
            .filter(|p| matches!(p, Piece::Command { .. }))
            .count();
        findings.extend(check_page(&ws, name, text, &pages));
    }
    assert!(commands > 50, "only {commands} command lines found in the docs");
    let list: Vec<String> = findings.iter().map(Finding::to_string).collect();
    assert!(
        findings.is_empty(),
        "{} problems in the docs (fix the doc, or the name it points at):\n{}",
        findings.len(),
        list.join("\n")
    );
}

/// A made-up page with one of each mistake, and the same page without them.
#[test]
fn the_checker_catches_a_missing_path_a_missing_name_and_a_bad_flag() {
    let ws = Workspace::load(&root());
    let bad = "\
# Title
Run `shaketable run examples/no-such.toml --no-csv` and
`shaketable run examples/plant-step.toml --no-such-flag`.
```sh
shaketable tune-sync examples/paper-sync-random.toml --duration 4 --out out/p.toml
cargo test -p shaketable --test plant_regression
cargo bench -p shaketable --bench plant
cargo test -p shaketable-cli --test integration no_such_module
```
```text
$ shaketable frobnicate --now
output lines are not commands: shaketable frobnicate
```
Usage `shaketable run SCENARIO.toml [--no-csv] [--sparkle]`.
See `crates/shaketable/src/nowhere.rs`, `experiment::runner::no_such_fn` and the test
`no_such_test_function_here`; [a page](docs/missing.md), [a heading](#no-such-heading).
";
    let findings = check_page(&ws, "README.md", bad, &BTreeMap::new());
    let at = |line: usize, needle: &str| {
        assert!(
            findings
                .iter()
                .any(|f| f.line == line && f.message.contains(needle)),
            "no finding on line {line} with `{needle}` in:\n{}",
            findings
                .iter()
                .map(Finding::to_string)
                .collect::<Vec<_>>()
                .join("\n")
        )
    };
    at(2, "examples/no-such.toml");
    at(3, "--no-such-flag");
    at(6, "test target `plant_regression`");
    at(7, "needs `--features bench`");
    at(8, "no_such_module");
    at(11, "frobnicate");
    at(14, "--sparkle");
    at(15, "crates/shaketable/src/nowhere.rs");
    at(15, "no_such_fn");
    at(16, "no_such_test_function_here");
    at(16, "docs/missing.md");
    at(16, "#no-such-heading");
    assert_eq!(findings.len(), 12, "{findings:?}");

    let good = "\
# Title
Run `shaketable run examples/plant-step.toml --no-csv` and see
`crates/shaketable/src/experiment/runner.rs`, `experiment::runner::run`, the test
`feed_forward_without_a_model_is_refused_when_the_loop_is_built`, [the title](#title).
```sh
cargo test -p shaketable-cli --test integration docs_numbers
cargo bench -p shaketable --features bench --bench plant
cargo run --release -- inverse --model paper-gd --freqs 1,20 | head -3   # a comment
```
Usage: `shaketable run SCENARIO.toml [--no-csv] [--out DIR]`.
";
    let findings = check_page(&ws, "README.md", good, &BTreeMap::new());
    assert!(findings.is_empty(), "{findings:?}");
}

#[test]
fn command_lines_are_split_as_a_shell_splits_them() {
    assert_eq!(
        shell_words(r#"shaketable inverse --num "0.1, -0.25" --den '1 -0.9' | head # x"#),
        ["shaketable", "inverse", "--num", "0.1, -0.25", "--den", "1 -0.9"]
    );
    assert_eq!(shell_words("a b > c && d"), ["a", "b"]);
    assert_eq!(
        shell_words("a --format text|json"),
        ["a", "--format", "text|json"]
    );
    assert_eq!(strip_env("SHAKETABLE_BLESS_GOLDEN=1 cargo test"), "cargo test");
    assert!(is_placeholder("SCENARIO.toml") && is_placeholder("HOST:PORT") && is_placeholder("N"));
    assert!(!is_placeholder("paper-gd") && !is_placeholder("0.1,1") && !is_placeholder("--out"));
    assert_eq!(
        slug("Synchronization (Table 5, Fig. 18) — partly reproduced"),
        "synchronization-table-5-fig-18--partly-reproduced"
    );
    assert_eq!(slug("`shaketable run`"), "shaketable-run");
}

/// The cheap commands of the docs (inverse, spectrum, design without `--out`) run to the end
/// through the binary's own code.
#[test]
fn the_cheap_doc_commands_run() {
    let root = root();
    let mut ran = Vec::new();
    for (name, text) in pages(&root) {
        for piece in pieces(&text) {
            let Piece::Command { line, text, fails } = piece else {
                continue;
            };
            let Some(words) = cli_words(&text) else {
                continue;
            };
            let cheap = words
                .first()
                .is_some_and(|s| ["inverse", "spectrum", "design"].contains(&s.as_str()));
            let placeholders = words.iter().any(|w| is_placeholder(w) || w == "--out");
            if !cheap || words.len() < 2 || is_synopsis(&words) || placeholders {
                continue;
            }
            let args: Vec<String> = std::iter::once("shaketable".to_string())
                .chain(words.iter().map(|w| {
                    if REPO_PREFIXES.iter().any(|p| w.starts_with(p)) {
                        root.join(w).to_string_lossy().into_owned()
                    } else {
                        w.clone()
                    }
                }))
                .collect();
            let result = Cli::try_parse_from(&args)
                .map_err(anyhow::Error::from)
                .and_then(|cli| match cli.command {
                    crate::Command::Inverse(a) => crate::cmd::inverse::run(a),
                    crate::Command::Spectrum(a) => crate::cmd::spectrum::run(a),
                    crate::Command::Design(a) => crate::cmd::design::run(a),
                    _ => unreachable!(),
                });
            match (result, fails) {
                (Err(e), false) => panic!("{name}:{line}: `{text}` failed: {e:#}"),
                (Ok(()), true) => panic!("{name}:{line}: `{text}` succeeded; the doc shows it failing"),
                _ => {}
            }
            ran.push(format!("{name}:{line}"));
        }
    }
    assert!(ran.len() >= 3, "only {} doc commands ran: {ran:?}", ran.len());
}
