//! The module trees of the workspace's crates, read from their sources through `mod`
//! declarations, and name resolution over them: a path (as a `use` or a piece of code writes
//! it) goes to the file that defines the item it names, through every re-export on the way
//! (`pub use`, globs), so a folder's `mod.rs` that only re-exports is no step of its own.

use std::collections::{BTreeMap, BTreeSet, HashSet};
use std::path::{Path, PathBuf};

use super::lexer::lex;
use super::scan::{Binding, CodePath, scan};

/// One module: the file it lives in and what it holds.
#[derive(Debug)]
pub struct Module {
    /// Index of its file in [`Crate::files`].
    pub file: usize,
    /// Module path from the crate root.
    pub path: Vec<String>,
    /// Parent module, `None` for the root.
    pub parent: Option<usize>,
    /// Child modules by name.
    pub children: BTreeMap<String, usize>,
    /// Names of the items defined here.
    pub items: BTreeSet<String>,
    /// Names bound here by `use`.
    pub bindings: Vec<Binding>,
    /// Rooted paths written in code here.
    pub code_paths: Vec<CodePath>,
    /// Identifiers its code writes (outside `use`).
    pub idents: BTreeSet<String>,
    /// Test code: declared under `#[cfg(test)]`, or inside such a module.
    pub is_test: bool,
}

/// One crate: its files (paths relative to the workspace root) and modules (0 is the root).
#[derive(Debug)]
pub struct Crate {
    /// The name code uses for it (`shaketable`, `shaketable_rt`, ...).
    pub name: String,
    pub files: Vec<PathBuf>,
    pub modules: Vec<Module>,
}

/// Where a path leads: the crate and file of the item (or module) it names. `definite` is false
/// when the last module on the way does not know the name (an enum variant, a derived or macro
/// item): the path then leads to that module's file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Found {
    pub krate: usize,
    pub file: usize,
    pub definite: bool,
}

/// The crates of a workspace.
#[derive(Debug)]
pub struct Workspace {
    pub crates: Vec<Crate>,
}

/// The steps (crate, module, path left) one resolution has taken.
type Seen = HashSet<(usize, usize, Vec<String>)>;

impl Workspace {
    /// Read the crates whose root files (`crates/x/src/lib.rs` or `main.rs`, relative to the
    /// workspace root) are given with their names, through `read`.
    pub fn load(roots: &[(&str, &str)], read: &dyn Fn(&Path) -> Option<String>) -> Result<Self, String> {
        let names: Vec<&str> = roots.iter().map(|(name, _)| *name).collect();
        let mut crates = Vec::new();
        for (name, root) in roots {
            let mut krate = Crate {
                name: name.to_string(),
                files: Vec::new(),
                modules: Vec::new(),
            };
            let others: Vec<&str> = names.iter().copied().filter(|n| n != name).collect();
            load_file(
                &mut krate,
                Path::new(root),
                (Vec::new(), None, false),
                &others,
                read,
            )?;
            crates.push(krate);
        }
        Ok(Self { crates })
    }

    /// The crate named `name` in code.
    pub fn crate_named(&self, name: &str) -> Option<usize> {
        self.crates.iter().position(|c| c.name == name)
    }

    /// The path `segs` as written in module `module` of crate `krate`, made absolute: its crate
    /// and its segments from that crate's root. `None` for a path into a crate outside the
    /// workspace.
    pub fn absolute(&self, krate: usize, module: usize, segs: &[String]) -> Option<(usize, Vec<String>)> {
        let c = &self.crates[krate];
        let first = segs.first()?;
        match first.as_str() {
            "crate" | "$crate" => Some((krate, segs[1..].to_vec())),
            "self" => Some((krate, [&c.modules[module].path[..], &segs[1..]].concat())),
            "super" => {
                let mut m = module;
                let mut rest = segs;
                while rest.first().is_some_and(|s| s == "super") {
                    m = c.modules[m].parent?;
                    rest = &rest[1..];
                }
                Some((krate, [&c.modules[m].path[..], rest].concat()))
            }
            name => {
                if let Some(k) = self.crate_named(name) {
                    return Some((k, segs[1..].to_vec()));
                }
                let here = &c.modules[module];
                (here.children.contains_key(name) || here.items.contains(name))
                    .then(|| (krate, [&here.path[..], segs].concat()))
            }
        }
    }

    /// Where the path `segs`, written in module `module` of crate `krate`, leads; `None` for a
    /// path outside the workspace.
    pub fn resolve(&self, krate: usize, module: usize, segs: &[String]) -> Option<Found> {
        self.resolve_seen(krate, module, segs, &mut HashSet::new())
    }

    fn resolve_seen(&self, krate: usize, module: usize, segs: &[String], seen: &mut Seen) -> Option<Found> {
        let (k, abs) = self.absolute(krate, module, segs)?;
        self.walk(k, 0, &abs, seen)
    }

    /// Follow `segs` down from module `m` of crate `k`; `seen` holds the steps taken so far in
    /// this resolution (a step taken twice is a loop of re-exports or globs: it leads nowhere).
    fn walk(&self, k: usize, m: usize, segs: &[String], seen: &mut Seen) -> Option<Found> {
        let module = &self.crates[k].modules[m];
        let here = |definite| {
            Some(Found {
                krate: k,
                file: module.file,
                definite,
            })
        };
        let Some(name) = segs.first() else {
            return here(true);
        };
        if !seen.insert((k, m, segs.to_vec())) {
            return here(false);
        }
        if let Some(&child) = module.children.get(name) {
            return self.walk(k, child, &segs[1..], seen);
        }
        if module.items.contains(name) {
            return here(true);
        }
        if let Some(b) = module.bindings.iter().find(|b| b.name.as_ref() == Some(name)) {
            let path = [&b.path[..], &segs[1..]].concat();
            // A binding of a name from outside the workspace (`use std::fmt`) leads nowhere.
            return self.resolve_seen(k, m, &path, seen);
        }
        for b in module.bindings.iter().filter(|b| b.name.is_none()) {
            let path = [&b.path[..], segs].concat();
            if let Some(found) = self.resolve_seen(k, m, &path, seen)
                && found.definite
            {
                return Some(found);
            }
        }
        here(false)
    }
}

/// Where a file's module sits: its module path, its parent module, whether it is test code.
type Place = (Vec<String>, Option<usize>, bool);

/// Read the file `path` as the module of `krate` at `place`, and the files of its `mod x;`
/// children.
fn load_file(
    krate: &mut Crate,
    path: &Path,
    (module_path, parent, is_test): Place,
    roots: &[&str],
    read: &dyn Fn(&Path) -> Option<String>,
) -> Result<usize, String> {
    let text = read(path).ok_or_else(|| format!("cannot read {}", path.display()))?;
    let file = krate.files.len();
    krate.files.push(path.to_path_buf());
    let sources = scan(&lex(&text), roots);
    // The folder of the file's child modules: beside a `mod.rs`/`lib.rs`/`main.rs`, else in the
    // folder named after the file.
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    let folder = match stem {
        "mod" | "lib" | "main" => path.parent().unwrap_or(Path::new("")).to_path_buf(),
        _ => path.with_extension(""),
    };
    let first = krate.modules.len();
    for src in &sources {
        let inline_parent = if src.inline.is_empty() {
            parent
        } else {
            // The inline module's parent was pushed before it (scan lists outer modules first).
            let outer = &src.inline[..src.inline.len() - 1];
            (first..krate.modules.len())
                .find(|&m| krate.modules[m].path == [&module_path[..], outer].concat())
        };
        let index = krate.modules.len();
        let name = src.inline.last().cloned().unwrap_or_default();
        let is_test = match inline_parent {
            // An inline module's parent is a module of this file, listed before it.
            Some(p) if !src.inline.is_empty() => {
                krate.modules[p].is_test || sources[p - first].test_children.contains(&name)
            }
            _ => is_test,
        };
        krate.modules.push(Module {
            file,
            path: [&module_path[..], &src.inline[..]].concat(),
            parent: inline_parent,
            children: BTreeMap::new(),
            items: src.items.clone(),
            bindings: src.bindings.clone(),
            code_paths: src.code_paths.clone(),
            idents: src.idents.clone(),
            is_test,
        });
        if !src.inline.is_empty()
            && let Some(p) = inline_parent
        {
            krate.modules[p].children.insert(name, index);
        }
    }
    for (offset, src) in sources.iter().enumerate() {
        let module = first + offset;
        let dir = src.inline.iter().fold(folder.clone(), |d, s| d.join(s));
        for child in &src.file_children {
            let flat = dir.join(format!("{child}.rs"));
            let nested = dir.join(child).join("mod.rs");
            let child_path = [&krate.modules[module].path[..], &[child.clone()][..]].concat();
            let child_file = match (read(&flat), read(&nested)) {
                (Some(_), _) => flat,
                (None, Some(_)) => nested,
                (None, None) => return Err(format!("{}: `mod {child};` has no file", path.display())),
            };
            let is_test = krate.modules[module].is_test || src.test_children.contains(child);
            let index = load_file(
                krate,
                &child_file,
                (child_path, Some(module), is_test),
                roots,
                read,
            )?;
            krate.modules[module].children.insert(child.clone(), index);
        }
    }
    Ok(first)
}
