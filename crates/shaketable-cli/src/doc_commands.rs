//! The docs cannot name what does not exist: every command line of README.md and docs/*.md is
//! parsed (and a few cheap ones run), every repository path they write exists, every Rust item
//! they name in `module::Item` form and every test they name is declared in the sources.
//!
//! What is read as a command: in a fenced block of shell (`sh`, `bash`, `console` or no
//! language) every line that starts with `shaketable`, `cargo` or `./target/release/shaketable`
//! (after an optional `$ ` prompt and `VAR=value` assignments; a trailing `\` joins the next
//! line); in a `text` block only the lines after a `$ ` prompt (the rest is output); and every
//! inline code span that starts with `shaketable ` or `cargo `. A line is cut at `|`, `>`,
//! `&&`, `;`, `&` and `#`, and split as a shell would (quotes, backslashes).
//!
//! - `shaketable ...`, `cargo run [-p shaketable-cli] -- ...`: a usage synopsis (`[`, `]`,
//!   `...`, `a|b`) has its subcommand and every `--flag` checked against the clap [`Cli`];
//!   any other line is parsed by `Cli::try_parse_from`, its capitalised placeholders (`DIR`,
//!   `SCENARIO.toml`, `HOST:PORT`) replaced by a value of their kind. Arguments that name a
//!   repository file must exist.
//! - `cargo ...`: `-p`, `--test`, `--bench`, `--example`, `--features`, `--lib` and `--bin` are
//!   checked against the manifests (`crates/*/Cargo.toml`, the `tests/` folders) and a target's
//!   `required-features`; a test filter's names must be declared in the package's sources.
//!
//! The failures name the file, the line and what is missing.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use clap::{CommandFactory, Parser};

use crate::Cli;

mod markdown;
mod workspace;

use markdown::{
    Piece, anchors, is_placeholder, is_synopsis, pieces, placeholder_value, shell_words, slug, strip_env,
};
use workspace::{Package, Workspace, identifier};

/// One finding: where and what.
#[derive(Debug, Clone, PartialEq)]
struct Finding {
    file: String,
    line: usize,
    message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.line, self.message)
    }
}

/// Paths the docs write as the repository's: these prefixes, relative to the root.
const REPO_PREFIXES: [&str; 6] = ["crates/", "examples/", "docs/", "tools/", "assets/", ".ci/"];

/// Check a path written in `file` (repository-relative, or relative to the crate for `tests/`
/// and `src/`); `None` when it exists.
fn missing_path(ws: &Workspace, path: &str) -> Option<String> {
    // `tests/x.rs::a_test`: the file, then the name declared in it.
    if let Some((file, name)) = path.split_once("::") {
        if let Some(missing) = missing_path(ws, file) {
            return Some(missing);
        }
        let full = std::iter::once(ws.root.join(file))
            .chain(ws.packages.values().map(|p| p.dir.join(file)))
            .find(|f| f.exists())
            .unwrap_or_default();
        let text = std::fs::read_to_string(full).unwrap_or_default();
        let mut names = BTreeSet::new();
        workspace::declared_names(&text, &mut names);
        return name
            .split("::")
            .find(|n| !names.contains(*n))
            .map(|n| format!("`{n}` is not declared in `{file}`"));
    }
    let path = path.trim_end_matches([',', '.', ':', ';']);
    let path = match path.rsplit_once(':') {
        Some((p, n)) if n.chars().all(|c| c.is_ascii_digit()) => p,
        _ => path,
    };
    if path.contains(['*', '<', '>', '$']) || path.split('/').any(is_placeholder) {
        return None;
    }
    // `docs/img/fig17-frf.{png,svg}`: each alternative.
    if let (Some(open), Some(close)) = (path.find('{'), path.find('}')) {
        return path[open + 1..close]
            .split(',')
            .find_map(|alt| missing_path(ws, &format!("{}{alt}{}", &path[..open], &path[close + 1..])));
    }
    if REPO_PREFIXES.iter().any(|p| path.starts_with(p)) {
        return (!ws.root.join(path).exists()).then(|| format!("no such path `{path}`"));
    }
    if path.starts_with("tests/") || path.starts_with("src/") || path.starts_with("benches/") {
        let found = ws.packages.values().any(|p| p.dir.join(path).exists());
        return (!found).then(|| format!("no crate has the path `{path}`"));
    }
    None
}

/// Whether a code span looks like a repository path the docs point at.
fn looks_like_path(span: &str) -> bool {
    !span.contains(char::is_whitespace)
        && (REPO_PREFIXES.iter().any(|p| span.starts_with(p))
            || (["tests/", "src/", "benches/"].iter().any(|p| span.starts_with(p)) && span.contains('.')))
}

/// Check one `shaketable ...` command line (its words after the program name).
fn check_cli(ws: &Workspace, words: &[String]) -> Vec<String> {
    let mut problems = Vec::new();
    for w in words {
        let value = w.split_once('=').map_or(w.as_str(), |(_, v)| v);
        if looks_like_path(value)
            && let Some(p) = missing_path(ws, value)
        {
            problems.push(p);
        }
    }
    // `shaketable run` alone names the subcommand; it is not a command line.
    if words.len() == 1 && !words[0].starts_with('-') {
        if Cli::command().find_subcommand(&words[0]).is_none() {
            problems.push(format!("`shaketable {}`: no such subcommand", words[0]));
        }
        return problems;
    }
    if is_synopsis(words) {
        let cli = Cli::command();
        let Some(name) = words.first() else {
            return problems;
        };
        let Some(sub) = cli.find_subcommand(name) else {
            problems.push(format!("`shaketable {name}`: no such subcommand"));
            return problems;
        };
        let known: BTreeSet<String> = sub
            .get_arguments()
            .chain(cli.get_arguments())
            .filter_map(|a| a.get_long().map(String::from))
            .chain(["help".to_string()])
            .collect();
        for w in words {
            for alt in w.split('|') {
                let flag = alt.trim_matches(['[', ']', '(', ')']);
                if let Some(long) = flag.strip_prefix("--") {
                    let long = long.split('=').next().unwrap();
                    if !long.is_empty() && !known.contains(long) {
                        problems.push(format!("`shaketable {name}` has no flag `--{long}`"));
                    }
                }
            }
        }
        return problems;
    }
    let args: Vec<String> = std::iter::once("shaketable".to_string())
        .chain(words.iter().map(|w| {
            if is_placeholder(w) {
                placeholder_value(w)
            } else {
                w.clone()
            }
        }))
        .collect();
    if let Err(e) = Cli::try_parse_from(&args) {
        let first = e.to_string().lines().next().unwrap_or_default().to_string();
        problems.push(format!(
            "`shaketable {}` does not parse: {first}",
            words.join(" ")
        ));
    }
    problems
}

/// Check one `cargo ...` command line (its words after `cargo`).
fn check_cargo(ws: &Workspace, words: &[String]) -> Vec<String> {
    let mut problems = Vec::new();
    let Some(sub) = words.first() else {
        return problems;
    };
    if !["build", "check", "test", "bench", "run", "clippy", "fmt", "doc"].contains(&sub.as_str()) {
        problems.push(format!("`cargo {sub}`: not a cargo command the docs use"));
        return problems;
    }
    let split = words.iter().position(|w| w == "--").unwrap_or(words.len());
    let (own, after) = (&words[1..split], words.get(split + 1..).unwrap_or(&[]));
    let mut package: Option<String> = None;
    let mut tests = Vec::new();
    let mut benches = Vec::new();
    let mut examples = Vec::new();
    let mut features = Vec::new();
    let mut filters = Vec::new();
    let (mut lib, mut bins) = (false, Vec::new());
    let mut i = 0;
    while i < own.len() {
        let w = own[i].as_str();
        let mut value = || {
            i += 1;
            own.get(i).cloned().unwrap_or_default()
        };
        match w {
            "-p" | "--package" => package = Some(value()),
            "--test" => tests.push(value()),
            "--bench" => benches.push(value()),
            "--example" => examples.push(value()),
            "--bin" => bins.push(value()),
            "--features" | "-F" => features.extend(value().split([',', ' ']).map(String::from)),
            "--lib" => lib = true,
            "--release"
            | "--workspace"
            | "--all"
            | "--all-targets"
            | "--all-features"
            | "--no-run"
            | "--timings"
            | "--doc"
            | "--check"
            | "--quiet"
            | "-q"
            | "--offline"
            | "--locked"
            | "--tests"
            | "--benches"
            | "--examples"
            | "--open"
            | "--no-deps"
            | "--document-private-items" => {}
            _ if w.starts_with('-') => problems.push(format!("`cargo {sub}`: unknown option `{w}`")),
            _ => filters.push(w.to_string()),
        }
        i += 1;
    }
    let selected: Vec<(&String, &Package)> = match &package {
        Some(name) => match ws.packages.get_key_value(name) {
            Some(p) => vec![p],
            None => {
                problems.push(format!("`cargo {sub} -p {name}`: no such package"));
                return problems;
            }
        },
        None => ws.packages.iter().collect(),
    };
    let in_some = |what: &str, found: &dyn Fn(&Package) -> bool| -> Option<String> {
        (!selected.iter().any(|(_, p)| found(p))).then(|| {
            let names: Vec<&str> = selected.iter().map(|(n, _)| n.as_str()).collect();
            format!("`cargo {sub}`: {what} not in {}", names.join(", "))
        })
    };
    let enabled = |required: &[String]| required.iter().all(|f| features.contains(f));
    problems.extend(
        tests
            .iter()
            .filter_map(|t| in_some(&format!("test target `{t}`"), &|p| p.tests.contains(t))),
    );
    problems.extend(
        bins.iter()
            .filter_map(|b| in_some(&format!("binary `{b}`"), &|p| p.bins.contains(b))),
    );
    for (kind, list, targets) in [
        (
            "bench",
            &benches,
            (|p: &Package| &p.benches) as fn(&Package) -> &BTreeMap<String, Vec<String>>,
        ),
        ("example", &examples, |p: &Package| &p.examples),
    ] {
        for t in list {
            problems.extend(in_some(&format!("{kind} `{t}`"), &|p| targets(p).contains_key(t)));
            for (_, p) in &selected {
                if let Some(required) = targets(p).get(t)
                    && !enabled(required)
                {
                    problems.push(format!(
                        "`cargo {sub}`: {kind} `{t}` needs `--features {}`",
                        required.join(",")
                    ));
                }
            }
        }
    }
    problems.extend(
        features
            .iter()
            .filter(|f| !f.is_empty())
            .filter_map(|f| in_some(&format!("feature `{f}`"), &|p| p.features.contains(f))),
    );
    if lib {
        problems.extend(in_some("a library target", &|p| p.has_lib));
    }
    match sub.as_str() {
        "test" | "bench" => {
            let mut rest = after.iter();
            while let Some(w) = rest.next() {
                match w.as_str() {
                    "--skip" => {
                        rest.next();
                    }
                    "--ignored" | "--include-ignored" | "--nocapture" | "--exact" | "--list"
                    | "--show-output" | "--bench" => {}
                    _ if w.starts_with("--test-threads=") => {}
                    _ if w.starts_with('-') => {
                        problems.push(format!("`cargo {sub}`: unknown test option `{w}`"))
                    }
                    _ => filters.push(w.clone()),
                }
            }
            for filter in &filters {
                if is_placeholder(filter) || filter == "nomatch" {
                    continue;
                }
                for part in filter.split("::").filter(|s| !s.is_empty()) {
                    if !selected.iter().any(|(_, p)| p.names.contains(part)) {
                        problems.push(format!("`cargo {sub}`: the filter `{filter}` names `{part}`, declared nowhere in the package"));
                    }
                }
            }
        }
        "run" if examples.is_empty() => {
            if let Some(p) = package.as_deref().filter(|p| *p != "shaketable-cli") {
                problems.push(format!("`cargo run -p {p}`: the binary is shaketable-cli's"));
            }
            problems.extend(check_cli(ws, after));
        }
        _ => {
            for w in after {
                if looks_like_path(w)
                    && let Some(p) = missing_path(ws, w)
                {
                    problems.push(p);
                }
            }
        }
    }
    problems
}

/// Rust paths and first segments that are not this workspace's (the standard library, the
/// primitive types, dependencies).
const FOREIGN: [&str; 16] = [
    "std", "core", "alloc", "u8", "u16", "u32", "u64", "usize", "i32", "i64", "f32", "f64", "serde", "clap",
    "rayon", "nalgebra",
];

/// Whether a code span is a Rust path (`module::Item`, `Type::method`, `Type::method()`).
fn rust_path(span: &str) -> Option<Vec<&str>> {
    let span = span.strip_suffix("()").unwrap_or(span);
    let parts: Vec<&str> = span.split("::").collect();
    let ok = parts.len() >= 2 && parts.iter().all(|p| identifier(p) == Some(p));
    ok.then_some(parts)
}

/// What a Rust path written in the docs names that the sources do not declare. The longest
/// leading run of segments that is a module (`experiment::runner`, or relative to any module,
/// `runner`) must hold the next segment (declared in it or its submodules, or re-exported);
/// the segments after it (methods, fields, variants) must be declared somewhere. A path that
/// starts with no module (`ClosedLoop::continue_from`) has every segment declared somewhere.
fn missing_in_rust_path(ws: &Workspace, parts: &[&str]) -> Vec<String> {
    let parts: Vec<&str> = parts
        .iter()
        .copied()
        .skip_while(|p| ["crate", "shaketable", "shaketable_rt", "shaketable_cli"].contains(p))
        .collect();
    if parts.is_empty() || FOREIGN.contains(&parts[0]) {
        return Vec::new();
    }
    let anywhere = |rest: &[&str]| -> Vec<String> {
        rest.iter()
            .filter(|p| !ws.names.contains(**p))
            .map(|p| format!("`{p}` is declared nowhere in crates/"))
            .collect()
    };
    for i in (1..parts.len()).rev() {
        let modules = ws.modules_ending_with(&parts[..i]);
        if modules.is_empty() {
            continue;
        }
        let item = parts[i];
        let mut problems = Vec::new();
        if !modules.iter().any(|m| m.names.contains(item)) {
            problems.push(format!(
                "`{item}` is not declared in module `{}`",
                parts[..i].join("::")
            ));
        }
        problems.extend(anywhere(&parts[i + 1..]));
        return problems;
    }
    anywhere(&parts)
}

/// Whether the text before a code span introduces a test or test module by name.
fn names_a_test(before: &str) -> bool {
    let t = before
        .trim_end()
        .trim_end_matches(['(', ':'])
        .trim_end()
        .to_lowercase();
    ["test", "tests", "unit test", "module", "modules", "test function"]
        .iter()
        .any(|w| t.ends_with(&format!(" {w}")) || t == *w || t.ends_with(&format!("({w}")))
}

/// Check one markdown page (`name` is its path from the repository root).
fn check_page(ws: &Workspace, name: &str, markdown: &str, pages: &BTreeMap<String, String>) -> Vec<Finding> {
    let mut findings = Vec::new();
    let dir = Path::new(name).parent().unwrap_or(Path::new(""));
    let mut push = |line: usize, message: String| {
        findings.push(Finding {
            file: name.to_string(),
            line,
            message,
        })
    };
    let mut previous_was_test: Option<usize> = None;
    for piece in pieces(markdown) {
        match piece {
            Piece::Command { line, text, .. } => {
                let words = shell_words(strip_env(&text));
                let (program, args) = words.split_first().expect("a command has a program");
                let problems = if program.ends_with("shaketable") {
                    check_cli(ws, args)
                } else {
                    check_cargo(ws, args)
                };
                for p in problems {
                    push(line, p);
                }
            }
            Piece::Span { line, text, before } => {
                let was_test = previous_was_test.take();
                if looks_like_path(&text) {
                    if let Some(p) = missing_path(ws, &text) {
                        push(line, p);
                    }
                } else if let Some(parts) = rust_path(&text) {
                    for problem in missing_in_rust_path(ws, &parts) {
                        push(line, format!("`{text}`: {problem}"));
                    }
                } else if identifier(&text) == Some(text.as_str())
                    && text.contains('_')
                    && text.chars().all(|c| !c.is_ascii_uppercase())
                {
                    let introduced = names_a_test(&before) || was_test.is_some() && list_continues(&before);
                    if introduced {
                        if !ws.names.contains(&text) {
                            push(line, format!("the test `{text}` is declared nowhere in crates/"));
                        }
                        previous_was_test = Some(line);
                    }
                }
            }
            Piece::Link { line, target } => {
                if target.starts_with("http") || target.starts_with("mailto:") {
                    continue;
                }
                let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
                let page = if file.is_empty() {
                    name.to_string()
                } else {
                    normalise(&dir.join(file))
                };
                if !file.is_empty() && !ws.root.join(&page).exists() {
                    push(
                        line,
                        format!("the link `{target}` points at `{page}`, which does not exist"),
                    );
                    continue;
                }
                if !anchor.is_empty() {
                    let text = if file.is_empty() {
                        Some(markdown.to_string())
                    } else {
                        pages
                            .get(&page)
                            .cloned()
                            .or_else(|| std::fs::read_to_string(ws.root.join(&page)).ok())
                    };
                    if !text.is_some_and(|t| anchors(&t).contains(anchor)) {
                        push(
                            line,
                            format!("the link `{target}`: `{page}` has no heading `#{anchor}`"),
                        );
                    }
                }
            }
        }
    }
    findings
}

/// Whether the text before a span continues a list of names (`a`, `b` and `c`).
fn list_continues(before: &str) -> bool {
    [",", "and", ", and", "or", ", or"].contains(&before.trim())
}

/// `a/b/../c` as `a/c`, with `/` separators.
fn normalise(path: &Path) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in path.components() {
        match c {
            std::path::Component::ParentDir => {
                parts.pop();
            }
            std::path::Component::Normal(s) => parts.push(s.to_string_lossy().into_owned()),
            _ => {}
        }
    }
    parts.join("/")
}

/// The `shaketable` arguments of a command line: after the program name, or after `--` of a
/// `cargo run` of the binary; `None` for any other command.
fn cli_words(line: &str) -> Option<Vec<String>> {
    let words = shell_words(strip_env(line));
    let (program, args) = words.split_first()?;
    if program.ends_with("shaketable") {
        return Some(args.to_vec());
    }
    let is_run = args.first().is_some_and(|s| s == "run") && !args.iter().any(|w| w == "--example");
    let split = args.iter().position(|w| w == "--")?;
    is_run.then(|| args[split + 1..].to_vec())
}

mod tests;
