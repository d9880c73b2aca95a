//! The workspace as the doc checks see it: its packages, their targets and features (from the
//! manifests and the `tests/` folders) and every name the Rust sources declare.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The workspace as the checks see it: packages, their targets and features, declared names.
pub(super) struct Workspace {
    pub(super) root: PathBuf,
    pub(super) packages: BTreeMap<String, Package>,
    /// Every name declared in a `.rs` file (fn, struct, enum, variant, trait, mod, type,
    /// const, static, field, macro) or a `.rs` file stem / source folder.
    pub(super) names: BTreeSet<String>,
    /// Every module of the crates' `src/` trees (files and inline `mod name {`).
    pub(super) modules: Vec<Module>,
}

/// A module and the names declared (or re-exported) in it and in its submodules.
#[derive(Debug)]
pub(super) struct Module {
    /// Its path inside its crate (`["experiment", "runner"]`).
    pub(super) path: Vec<String>,
    pub(super) names: BTreeSet<String>,
}

#[derive(Debug, Default)]
pub(super) struct Package {
    pub(super) dir: PathBuf,
    pub(super) has_lib: bool,
    pub(super) bins: BTreeSet<String>,
    pub(super) tests: BTreeSet<String>,
    /// Bench and example targets with their required features.
    pub(super) benches: BTreeMap<String, Vec<String>>,
    pub(super) examples: BTreeMap<String, Vec<String>>,
    pub(super) features: BTreeSet<String>,
    /// Names declared in this package's sources.
    pub(super) names: BTreeSet<String>,
}

impl Workspace {
    pub(super) fn load(root: &Path) -> Self {
        let mut packages = BTreeMap::new();
        let mut names = BTreeSet::new();
        let mut modules = Vec::new();
        let crates = std::fs::read_dir(root.join("crates")).expect("crates/");
        for entry in crates.flatten() {
            let dir = entry.path();
            let Ok(text) = std::fs::read_to_string(dir.join("Cargo.toml")) else {
                continue;
            };
            let manifest: toml::Table = text.parse().expect("a crate manifest");
            let name = manifest["package"]["name"].as_str().unwrap().to_string();
            let mut p = Package {
                has_lib: dir.join("src/lib.rs").exists(),
                ..Default::default()
            };
            let targets = |key: &str| -> Vec<(String, Vec<String>)> {
                manifest
                    .get(key)
                    .and_then(|v| v.as_array())
                    .map(|a| {
                        a.iter()
                            .map(|t| {
                                let required = t
                                    .get("required-features")
                                    .and_then(|f| f.as_array())
                                    .map(|f| f.iter().filter_map(|s| s.as_str().map(String::from)).collect())
                                    .unwrap_or_default();
                                (t["name"].as_str().unwrap().to_string(), required)
                            })
                            .collect()
                    })
                    .unwrap_or_default()
            };
            p.bins = targets("bin").into_iter().map(|(n, _)| n).collect();
            if dir.join("src/main.rs").exists() && p.bins.is_empty() {
                p.bins.insert(name.clone());
            }
            p.benches = targets("bench").into_iter().collect();
            p.examples = targets("example").into_iter().collect();
            if let Ok(found) = std::fs::read_dir(dir.join("examples")) {
                for e in found.flatten() {
                    if let Some(stem) = e.path().file_stem().and_then(|s| s.to_str()) {
                        p.examples.entry(stem.to_string()).or_default();
                    }
                }
            }
            if let Ok(found) = std::fs::read_dir(dir.join("tests")) {
                for e in found.flatten() {
                    let path = e.path();
                    if path.is_dir() && path.join("main.rs").exists() {
                        p.tests.insert(e.file_name().to_string_lossy().into_owned());
                    } else if path.extension().is_some_and(|x| x == "rs") {
                        p.tests
                            .insert(path.file_stem().unwrap().to_string_lossy().into_owned());
                    }
                }
            }
            if let Some(features) = manifest.get("features").and_then(|f| f.as_table()) {
                p.features = features.keys().cloned().collect();
            }
            collect_names(&dir, &mut p.names);
            modules.extend(crate_modules(&dir.join("src")));
            names.extend(p.names.iter().cloned());
            p.dir = dir;
            packages.insert(name, p);
        }
        Workspace {
            root: root.to_path_buf(),
            packages,
            names,
            modules,
        }
    }

    /// The modules whose path ends with `path` (a path relative to any module: `variant` is
    /// `experiment::variant`).
    pub(super) fn modules_ending_with(&self, path: &[&str]) -> Vec<&Module> {
        self.modules
            .iter()
            .filter(|m| m.path.len() >= path.len() && m.path[m.path.len() - path.len()..] == *path)
            .collect()
    }
}

/// The modules of a crate's `src/` folder, each with the names of its file(s) and of its
/// submodules (so `plant::MultiTablePlant` finds a type declared in `plant/assembly/mod.rs`).
fn crate_modules(src: &Path) -> Vec<Module> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    // (module path, names of that file) for each file and each inline module.
    let mut own: Vec<(Vec<String>, BTreeSet<String>)> = Vec::new();
    for file in files {
        let rel = file.strip_prefix(src).unwrap().with_extension("");
        let mut path: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if path.last().is_some_and(|l| l == "mod")
            || path.len() == 1 && (path[0] == "lib" || path[0] == "main")
        {
            path.pop();
        }
        let text = std::fs::read_to_string(&file).unwrap_or_default();
        let mut names = BTreeSet::new();
        declared_names(&text, &mut names);
        for line in text.lines() {
            let t = line.trim_start();
            let t = t.strip_prefix("pub ").unwrap_or(t);
            if let Some(inline) = t.strip_prefix("mod ")
                && let Some(name) = identifier(inline)
                && inline[name.len()..].trim_start().starts_with('{')
            {
                let mut inner = path.clone();
                inner.push(name.to_string());
                own.push((inner, names.clone()));
            }
        }
        own.push((path, names));
    }
    let mut modules: Vec<Module> = Vec::new();
    for (path, _) in &own {
        let mut names = BTreeSet::new();
        for (other, other_names) in &own {
            if other.starts_with(path) {
                names.extend(other_names.iter().cloned());
                names.extend(other.get(path.len()).cloned());
            }
        }
        modules.push(Module {
            path: path.clone(),
            names,
        });
    }
    modules
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The names declared under `dir` (every `.rs` file below it, `target/` left out).
pub(super) fn collect_names(dir: &Path, names: &mut BTreeSet<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let file_name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if file_name != "target" && !file_name.starts_with('.') {
                names.insert(file_name);
                collect_names(&path, names);
            }
        } else if let Some(stem) = file_name.strip_suffix(".rs") {
            names.insert(stem.to_string());
            if let Ok(text) = std::fs::read_to_string(&path) {
                declared_names(&text, names);
            }
        }
    }
}

/// The names a Rust source declares (a line-by-line reading, not a parser: enough for names).
pub(super) fn declared_names(source: &str, names: &mut BTreeSet<String>) {
    const KEYWORDS: [&str; 10] = [
        "fn ",
        "struct ",
        "enum ",
        "trait ",
        "mod ",
        "type ",
        "const ",
        "static ",
        "union ",
        "macro_rules! ",
    ];
    for line in source.lines() {
        let t = line.trim_start();
        for kw in KEYWORDS {
            let mut from = 0;
            while let Some(i) = t[from..].find(kw) {
                let at = from + i;
                let boundary =
                    at == 0 || !t.as_bytes()[at - 1].is_ascii_alphanumeric() && t.as_bytes()[at - 1] != b'_';
                from = at + kw.len();
                if boundary && let Some(name) = identifier(&t[from..]) {
                    names.insert(name.to_string());
                }
            }
        }
        // Fields (`pub name: T`, `name: T,`) and enum variants (`Name,`, `Name(..)`, `Name {`).
        let unpub = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        if let Some(name) = identifier(unpub) {
            let after = unpub[name.len()..].trim_start();
            let field = after.starts_with(':') && !after.starts_with("::");
            let variant = name.starts_with(|c: char| c.is_ascii_uppercase())
                && (after.is_empty() || after.starts_with([',', '(', '{', '=']));
            if field || variant {
                names.insert(name.to_string());
            }
        }
        // Re-exports name what they export (`pub use a::b::{C, D}`).
        if let Some(used) = t
            .strip_prefix("pub use ")
            .or_else(|| t.strip_prefix("pub(crate) use "))
        {
            for word in used.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
                if identifier(word) == Some(word) {
                    names.insert(word.to_string());
                }
            }
        }
        // Serde renames are names too (JSON and TOML keys).
        if let Some(i) = t.find("rename = \"")
            && let Some(end) = t[i + 10..].find('"')
        {
            names.insert(t[i + 10..i + 10 + end].to_string());
        }
    }
}

/// The identifier at the start of `s`, if any.
pub(super) fn identifier(s: &str) -> Option<&str> {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    let id = &s[..end];
    (!id.is_empty() && !id.starts_with(|c: char| c.is_ascii_digit())).then_some(id)
}
