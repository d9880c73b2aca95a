//! The import rules of the workspace, held by a test over its sources.
//!
//! Every `.rs` file of `crates/*/src` reached from a crate root through `mod` declarations is
//! read; each `use` (grouped trees, globs, `self`, `as`) and each rooted path in code
//! (`crate::a::b`, `super::x`, `shaketable::y`) is resolved to the file that defines what it
//! names (through re-exports). `mod x;` declarations are not imports. The rules:
//! - the I/O contract (`io`) is the library's root: it imports only the leaves ([`LEAVES`]),
//!   and the leaves only one another;
//! - the simulated plant (`plant`) imports nothing of the controller (`control`) nor of the
//!   procedures (`experiment`);
//! - `shaketable-rt` names the simulator (`plant`, `hydraulics`, `experiment`) only in the files
//!   that serve the simulated plant ([`SIMULATED_PLANT_SERVERS`]);
//! - no circle of files (a strongly connected component of more than one file) inside a crate,
//!   but for the [`KNOWN_CIRCLES`] allowance.
//!
//! A failure names the file and line of each offending import.

mod graph;
mod lexer;
mod scan;
mod workspace;

use std::path::{Path, PathBuf};

use workspace::{Found, Workspace};

/// The crates, by the name code gives them, and their root files.
const CRATES: &[(&str, &str)] = &[
    ("shaketable", "crates/shaketable/src/lib.rs"),
    ("shaketable_rt", "crates/shaketable-rt/src/lib.rs"),
    ("shaketable_cli", "crates/shaketable-cli/src/main.rs"),
];

/// The library's leaves: modules that import no other part of the library but one another
/// (types, units, geometry, bounds, parameter validation). The I/O contract builds on them only.
const LEAVES: &[&str] = &["types", "units", "kinematics", "limits", "validate"];

/// Files of `shaketable-rt` that may name the simulator: the plant server, which serves the
/// simulated plant behind the I/O link (it takes any `Plant`, so today it names none). The
/// client end (network plant, link, loop) and the plant faults (over any `Plant`) must not.
const SIMULATED_PLANT_SERVERS: &[&str] = &["crates/shaketable-rt/src/server.rs"];

/// Circles of files (outside test code) allowed while they are being broken: none. Any circle
/// not listed fails, and so does an entry that is no longer a circle.
const KNOWN_CIRCLES: &[&[&str]] = &[];

/// One import: a `use` binding or a rooted path in code, where it is and where it leads.
#[derive(Debug)]
struct Import {
    krate: usize,
    file: usize,
    line: usize,
    /// The path as written.
    written: String,
    /// Its crate and segments from that crate's root (`None` outside the workspace).
    absolute: Option<(usize, Vec<String>)>,
    /// The file it leads to.
    target: Option<Found>,
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load() -> Workspace {
    let root = workspace_root();
    Workspace::load(CRATES, &|p| std::fs::read_to_string(root.join(p)).ok()).unwrap()
}

/// Every import of every module of the workspace.
fn imports(ws: &Workspace) -> Vec<Import> {
    let mut out = Vec::new();
    for (k, c) in ws.crates.iter().enumerate() {
        for (m, module) in c.modules.iter().enumerate() {
            let bindings = module.bindings.iter().map(|b| (&b.path, b.line));
            let code = module.code_paths.iter().map(|p| (&p.path, p.line));
            for (path, line) in bindings.chain(code) {
                out.push(Import {
                    krate: k,
                    file: module.file,
                    line,
                    written: path.join("::"),
                    absolute: ws.absolute(k, m, path),
                    target: ws.resolve(k, m, path),
                });
            }
        }
    }
    out
}

/// The part of a crate a file belongs to: the first folder or file below `src` (`io` for
/// `src/io/plant.rs`, `types` for `src/types.rs`, empty for the root file).
fn area(file: &Path) -> String {
    let mut parts = file
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned());
    parts.find(|p| p == "src");
    let first = parts.next().unwrap_or_default();
    match first.strip_suffix(".rs") {
        Some("lib") | Some("main") => String::new(),
        Some(stem) => stem.to_string(),
        None => first,
    }
}

fn file_name(ws: &Workspace, krate: usize, file: usize) -> String {
    ws.crates[krate].files[file].display().to_string()
}

/// The parts of crate `to` an import reaches: the first segment of the path as written and the
/// part its target file belongs to.
fn reached(ws: &Workspace, import: &Import, to: usize) -> Vec<String> {
    let mut parts = Vec::new();
    if let Some((k, segs)) = &import.absolute
        && *k == to
        && let Some(first) = segs.first()
        && ws.crates[to].modules[0].children.contains_key(first)
    {
        parts.push(first.clone());
    }
    if let Some(t) = import.target
        && t.krate == to
    {
        parts.push(area(&ws.crates[to].files[t.file]));
    }
    parts.retain(|p| !p.is_empty());
    parts.dedup();
    parts
}

/// Imports from files of crate `from` (whose part satisfies `from_part`, and which `exempt`
/// does not name) that reach a part of crate `to` that `allowed` refuses, as `file:line` lines.
fn violations(
    ws: &Workspace,
    imports: &[Import],
    (from, to): (&str, &str),
    from_part: impl Fn(&str) -> bool,
    exempt: &[&str],
    allowed: impl Fn(&str) -> bool,
) -> Vec<String> {
    let (from, to) = (ws.crate_named(from).unwrap(), ws.crate_named(to).unwrap());
    let mut out = Vec::new();
    for i in imports.iter().filter(|i| i.krate == from) {
        let name = file_name(ws, from, i.file);
        if !from_part(&area(Path::new(&name))) || exempt.contains(&name.as_str()) {
            continue;
        }
        for part in reached(ws, i, to).into_iter().filter(|p| !allowed(p)) {
            let target = i
                .target
                .map(|t| file_name(ws, t.krate, t.file))
                .unwrap_or_default();
            out.push(format!(
                "{name}:{}: `{}` reaches `{part}` ({target})",
                i.line, i.written
            ));
        }
    }
    out
}

/// One file's use of what another file of its crate defines.
#[derive(Debug)]
struct Dependency {
    krate: usize,
    from: usize,
    to: usize,
    line: usize,
    written: String,
}

/// What each file's code takes from other files of its crate: every `use` but a re-export that
/// the file's own code does not use (a folder's `mod.rs` that re-exports its children depends
/// on none of them), the names a glob brings that the code writes, and the rooted paths in
/// code. Test code (`#[cfg(test)]` modules) counts only when `with_tests`.
fn dependencies(ws: &Workspace, with_tests: bool) -> Vec<Dependency> {
    let mut out = Vec::new();
    for (k, c) in ws.crates.iter().enumerate() {
        for (m, module) in c.modules.iter().enumerate() {
            if module.is_test && !with_tests {
                continue;
            }
            let mut push = |path: &[String], line: usize| {
                if let Some(t) = ws.resolve(k, m, path)
                    && t.krate == k
                    && t.file != module.file
                    && t.definite
                {
                    out.push(Dependency {
                        krate: k,
                        from: module.file,
                        to: t.file,
                        line,
                        written: path.join("::"),
                    });
                }
            };
            for b in &module.bindings {
                match &b.name {
                    Some(name) if b.is_pub && !module.idents.contains(name) => {}
                    Some(_) => push(&b.path, b.line),
                    None => {
                        let local = |n: &String| {
                            module.items.contains(n)
                                || module.bindings.iter().any(|o| o.name.as_ref() == Some(n))
                        };
                        for ident in module.idents.iter().filter(|n| !local(n)) {
                            push(&[&b.path[..], &[ident.clone()][..]].concat(), b.line);
                        }
                    }
                }
            }
            for p in &module.code_paths {
                push(&p.path, p.line);
            }
        }
    }
    out
}

/// The circles of files inside each crate, as sorted lists of file names.
fn file_circles(ws: &Workspace, deps: &[Dependency]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (k, c) in ws.crates.iter().enumerate() {
        let mut edges = vec![Vec::new(); c.files.len()];
        for d in deps.iter().filter(|d| d.krate == k) {
            edges[d.from].push(d.to);
        }
        for circle in graph::circles(c.files.len(), &edges) {
            let mut names: Vec<String> = circle.iter().map(|&f| file_name(ws, k, f)).collect();
            names.sort();
            out.push(names);
        }
    }
    out.sort();
    out
}

/// Panics naming every offending import found for `rule`.
fn assert_none(rule: &str, found: Vec<String>) {
    assert!(found.is_empty(), "{rule}:\n{}", found.join("\n"));
}

fn is_leaf(part: &str) -> bool {
    LEAVES.contains(&part)
}

#[test]
fn io_is_the_root_contract_and_imports_only_leaves() {
    let ws = load();
    let imports = imports(&ws);
    let lib = ("shaketable", "shaketable");
    let io = violations(
        &ws,
        &imports,
        lib,
        |p| p == "io",
        &[],
        |p| p == "io" || is_leaf(p),
    );
    assert_none("io imports only itself and the leaves", io);
    let leaves = violations(&ws, &imports, lib, is_leaf, &[], is_leaf);
    assert_none("the leaves import only one another", leaves);
}

#[test]
fn the_plant_imports_nothing_of_the_controller_or_the_procedures() {
    let ws = load();
    let imports = imports(&ws);
    let found = violations(
        &ws,
        &imports,
        ("shaketable", "shaketable"),
        |p| p == "plant",
        &[],
        |p| !matches!(p, "control" | "experiment"),
    );
    assert_none("plant imports no control and no experiment", found);
}

#[test]
fn rt_names_the_simulator_only_where_it_serves_the_simulated_plant() {
    let ws = load();
    let imports = imports(&ws);
    for file in SIMULATED_PLANT_SERVERS {
        assert!(
            workspace_root().join(file).is_file(),
            "{file} is listed but does not exist"
        );
    }
    let found = violations(
        &ws,
        &imports,
        ("shaketable_rt", "shaketable"),
        |_| true,
        SIMULATED_PLANT_SERVERS,
        |p| !matches!(p, "plant" | "hydraulics" | "experiment"),
    );
    assert_none(
        "shaketable-rt names plant, hydraulics or experiment only in the plant server",
        found,
    );
}

/// The imports inside `circle`, one `file:line path -> file` line each.
fn circle_edges(ws: &Workspace, deps: &[Dependency], circle: &[String]) -> String {
    let mut lines = Vec::new();
    for d in deps {
        let (from, to) = (file_name(ws, d.krate, d.from), file_name(ws, d.krate, d.to));
        if circle.contains(&from) && circle.contains(&to) {
            lines.push(format!("  {from}:{}: `{}` -> {to}", d.line, d.written));
        }
    }
    lines.join("\n")
}

#[test]
fn no_circle_of_files_but_the_known_ones() {
    let ws = load();
    let deps = dependencies(&ws, false);
    let circles = file_circles(&ws, &deps);
    let known: Vec<Vec<String>> = KNOWN_CIRCLES
        .iter()
        .map(|c| {
            let mut c: Vec<String> = c.iter().map(|f| f.to_string()).collect();
            c.sort();
            c
        })
        .collect();
    let new: Vec<String> = circles
        .iter()
        .filter(|c| !known.contains(c))
        .map(|c| format!("{c:?}\n{}", circle_edges(&ws, &deps, c)))
        .collect();
    assert_none("circles of files that import one another", new);
    let gone: Vec<String> = known
        .iter()
        .filter(|c| !circles.contains(c))
        .map(|c| format!("{c:?}"))
        .collect();
    assert_none(
        "KNOWN_CIRCLES entries that are no longer circles (remove them)",
        gone,
    );
}

/// A made-up workspace: a library with a plant that reaches the controller three ways, an io
/// that re-exports the plant, two files in a circle and a folder whose `mod.rs` only
/// re-exports; and a second crate that names the library's plant.
fn made_up() -> (Workspace, Vec<Import>) {
    let files: &[(&str, &str)] = &[
        (
            "lib/src/lib.rs",
            "pub mod control;\npub mod io;\npub mod plant;\npub mod types;\n",
        ),
        ("lib/src/types.rs", "pub type Vec3 = [f64; 3];\n"),
        ("lib/src/control/mod.rs", "mod law;\npub use law::{Gain, Law};\n"),
        (
            "lib/src/control/law.rs",
            "use super::super::types::Vec3;\npub struct Law;\npub struct Gain(Vec3);\n",
        ),
        (
            "lib/src/io.rs",
            "pub use crate::plant::Plant;\nuse crate::types::*;\n",
        ),
        (
            "lib/src/plant/mod.rs",
            "pub mod a;\npub mod b;\npub use a::Plant;\n",
        ),
        (
            "lib/src/plant/a.rs",
            "use crate::{io, control::{self, Law as L}};\n\
             pub struct Plant;\n\
             fn f() { let _ = crate::control::Gain; super::b::g(); }\n\
             #[cfg(test)]\nmod tests {\n    use super::*;\n    use crate::control::law::*;\n}\n",
        ),
        ("lib/src/plant/b.rs", "pub fn g() { super::a::Plant; }\n"),
        ("rt/src/lib.rs", "mod server;\nuse lib::plant::Plant;\n"),
        ("rt/src/server.rs", "use lib::plant::Plant;\n"),
    ];
    let read = |p: &Path| {
        files
            .iter()
            .find(|(f, _)| Path::new(f) == p)
            .map(|(_, t)| t.to_string())
    };
    let ws = Workspace::load(&[("lib", "lib/src/lib.rs"), ("rt", "rt/src/lib.rs")], &read).unwrap();
    let imports = imports(&ws);
    (ws, imports)
}

#[test]
fn the_checker_names_each_bad_import_of_a_made_up_workspace() {
    let (ws, imports) = made_up();
    let plant = violations(
        &ws,
        &imports,
        ("lib", "lib"),
        |p| p == "plant",
        &[],
        |p| p != "control",
    );
    let want = [
        "lib/src/plant/a.rs:1: `crate::control` reaches `control` (lib/src/control/mod.rs)",
        "lib/src/plant/a.rs:1: `crate::control::Law` reaches `control` (lib/src/control/law.rs)",
        "lib/src/plant/a.rs:3: `crate::control::Gain` reaches `control` (lib/src/control/law.rs)",
        "lib/src/plant/a.rs:7: `crate::control::law` reaches `control` (lib/src/control/law.rs)",
    ];
    assert_eq!(plant, want);
    // io re-exports the plant: a re-export is an import for the rules.
    let io = violations(
        &ws,
        &imports,
        ("lib", "lib"),
        |p| p == "io",
        &[],
        |p| p == "io" || p == "types",
    );
    assert_eq!(
        io,
        ["lib/src/io.rs:1: `crate::plant::Plant` reaches `plant` (lib/src/plant/a.rs)"]
    );
    // The second crate, but for its exempt file.
    let rt = violations(
        &ws,
        &imports,
        ("rt", "lib"),
        |_| true,
        &["rt/src/server.rs"],
        |p| p != "plant",
    );
    assert_eq!(
        rt,
        ["rt/src/lib.rs:2: `lib::plant::Plant` reaches `plant` (lib/src/plant/a.rs)"]
    );
}

#[test]
fn the_checker_finds_the_circle_of_a_made_up_workspace_and_no_other() {
    let (ws, _) = made_up();
    // a.rs and b.rs call each other; plant/mod.rs only re-exports a.rs (no step of its own) and
    // control/mod.rs only re-exports law.rs.
    let circles = file_circles(&ws, &dependencies(&ws, false));
    assert_eq!(circles, [["lib/src/plant/a.rs", "lib/src/plant/b.rs"]]);
}

#[test]
fn the_known_circles_are_found_in_the_sources() {
    // The checker sees the circles of today's sources it is told of (each one is a circle, with
    // the imports that make it).
    let ws = load();
    let deps = dependencies(&ws, false);
    let circles = file_circles(&ws, &deps);
    for known in KNOWN_CIRCLES {
        let mut known: Vec<String> = known.iter().map(|f| f.to_string()).collect();
        known.sort();
        if circles.contains(&known) {
            assert!(!circle_edges(&ws, &deps, &known).is_empty());
        }
    }
}
