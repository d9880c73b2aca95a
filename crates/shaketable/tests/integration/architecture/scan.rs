//! What one source file says about modules and imports: the modules it holds (its own and the
//! inline `mod x { ... }` ones), the items each defines, the `mod x;` files each declares, the
//! names each `use` binds (grouped `{...}` trees, `self`, `as`, globs) and the paths written in
//! code that start at a crate root or a parent (`crate::a::b`, `super::x`, `shaketable::y`).

use std::collections::BTreeSet;

use super::lexer::{Tok, Token};

/// One name a `use` declaration binds (or a glob it opens).
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    /// The name bound (`as` alias or the last segment); `None` for a glob `path::*`.
    pub name: Option<String>,
    /// The path as written (it may start with `crate`, `super`, `self` or a name in scope).
    pub path: Vec<String>,
    /// Line of the bound name.
    pub line: usize,
    /// A re-export (`pub use`, `pub(crate) use`, ...).
    pub is_pub: bool,
}

/// A path written in code (outside `use`) that starts at a root: `crate`, `super`, `self` or a
/// crate of the workspace.
#[derive(Debug, Clone, PartialEq)]
pub struct CodePath {
    pub path: Vec<String>,
    pub line: usize,
}

/// One module of a file: the file's own (`inline` empty) or an inline `mod` inside it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModuleSrc {
    /// Path of the inline module below the file's module (empty for the file's own).
    pub inline: Vec<String>,
    /// Items defined here (types, traits, functions, constants, statics, macros).
    pub items: BTreeSet<String>,
    /// Inline child modules.
    pub inline_children: Vec<String>,
    /// Child modules in files of their own (`mod x;`).
    pub file_children: Vec<String>,
    /// Names bound by `use` here (in function bodies too).
    pub bindings: Vec<Binding>,
    /// Rooted paths written in code here.
    pub code_paths: Vec<CodePath>,
    /// Every identifier its code (outside `use`) writes: the names a glob or a re-export may
    /// serve.
    pub idents: BTreeSet<String>,
    /// Children (inline or in files) declared under `#[cfg(test)]`.
    pub test_children: BTreeSet<String>,
}

/// The modules of one file (index 0 is the file's own module). `roots` are the first segments
/// a code path may start with besides `crate`, `super` and `self` (the workspace's crates).
pub fn scan(tokens: &[Token], roots: &[&str]) -> Vec<ModuleSrc> {
    let mut modules = vec![ModuleSrc::default()];
    // One entry per open brace: the module it opens, if it opens one.
    let mut braces: Vec<Option<usize>> = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let current = braces.iter().rev().find_map(|b| *b).unwrap_or(0);
        let at_module_level = braces.last().is_none_or(|b| b.is_some());
        let t = &tokens[i];
        let after_sep = i > 0 && tokens[i - 1].tok == Tok::PathSep;
        let next_ident = tokens.get(i + 1).and_then(Token::ident);
        if t.is("use") && !after_sep {
            let is_pub = visibility_start(tokens, i) < i;
            let first = modules[current].bindings.len();
            i = use_tree(tokens, i + 1, &[], &mut modules[current].bindings);
            for b in &mut modules[current].bindings[first..] {
                b.is_pub = is_pub;
            }
            continue;
        }
        if let Some(w) = t.ident() {
            modules[current].idents.insert(w.to_string());
        }
        if at_module_level
            && t.is("mod")
            && let Some(name) = next_ident
        {
            if under_cfg_test(tokens, i) {
                modules[current].test_children.insert(name.to_string());
            }
            match tokens.get(i + 2) {
                Some(s) if s.is_punct(';') => {
                    modules[current].file_children.push(name.to_string());
                    i += 3;
                    continue;
                }
                Some(b) if b.is_punct('{') => {
                    let mut inline = modules[current].inline.clone();
                    inline.push(name.to_string());
                    modules[current].inline_children.push(name.to_string());
                    modules.push(ModuleSrc {
                        inline,
                        ..ModuleSrc::default()
                    });
                    braces.push(Some(modules.len() - 1));
                    i += 3;
                    continue;
                }
                _ => {}
            }
        }
        if at_module_level && let Some(name) = defined_name(tokens, i) {
            modules[current].items.insert(name);
        }
        match &t.tok {
            Tok::Punct('{') => braces.push(None),
            Tok::Punct('}') => {
                braces.pop();
            }
            Tok::Ident(w) if !after_sep && tokens.get(i + 1).is_some_and(|n| n.tok == Tok::PathSep) => {
                let root = matches!(w.as_str(), "crate" | "super" | "self") || roots.contains(&w.as_str());
                if root {
                    let mut path = vec![w.clone()];
                    let mut j = i + 1;
                    while tokens.get(j).is_some_and(|n| n.tok == Tok::PathSep)
                        && let Some(seg) = tokens.get(j + 1).and_then(Token::ident)
                    {
                        path.push(seg.to_string());
                        j += 2;
                    }
                    modules[current].code_paths.push(CodePath { path, line: t.line });
                    i = j;
                    continue;
                }
            }
            _ => {}
        }
        i += 1;
    }
    modules
}

/// Index of the visibility (`pub`, `pub(crate)`, `pub(in path)`) before the keyword at `i`, or
/// `i` when there is none.
fn visibility_start(tokens: &[Token], i: usize) -> usize {
    match i.checked_sub(1).map(|j| &tokens[j]) {
        Some(t) if t.is("pub") => i - 1,
        Some(t) if t.is_punct(')') => {
            let open = (0..i - 1).rev().find(|&j| tokens[j].is_punct('('));
            match open {
                Some(o) if o > 0 && tokens[o - 1].is("pub") => o - 1,
                _ => i,
            }
        }
        _ => i,
    }
}

/// True when the item whose keyword is at `i` carries `#[cfg(test)]` among its attributes.
fn under_cfg_test(tokens: &[Token], i: usize) -> bool {
    let mut j = visibility_start(tokens, i);
    while j > 0 && tokens[j - 1].is_punct(']') {
        let mut depth = 0usize;
        let mut open = None;
        for k in (0..j).rev() {
            if tokens[k].is_punct(']') {
                depth += 1;
            } else if tokens[k].is_punct('[') {
                depth -= 1;
                if depth == 0 {
                    open = Some(k);
                    break;
                }
            }
        }
        let Some(o) = open.filter(|&o| o > 0 && tokens[o - 1].is_punct('#')) else {
            return false;
        };
        let inner = &tokens[o + 1..j - 1];
        if inner.len() == 4
            && inner[0].is("cfg")
            && inner[1].is_punct('(')
            && inner[2].is("test")
            && inner[3].is_punct(')')
        {
            return true;
        }
        j = o - 1;
    }
    false
}

/// Keywords that cannot name an item (what may follow `const`/`static`/`fn` when the token
/// after is not the item's name).
const NOT_A_NAME: &[&str] = &["fn", "unsafe", "async", "extern", "mut", "_", "const"];

/// The name of the item whose keyword is at `i`, if one is defined there.
fn defined_name(tokens: &[Token], i: usize) -> Option<String> {
    let keyword = tokens[i].ident()?;
    let mut j = i + 1;
    if matches!(keyword, "static") && tokens.get(j).is_some_and(|t| t.is("mut")) {
        j += 1;
    }
    let name = tokens.get(j)?.ident()?;
    let defines = match keyword {
        "struct" | "enum" | "trait" | "type" | "fn" | "const" | "static" => true,
        // `union` is a keyword only before a name and a body or generics.
        "union" => tokens
            .get(j + 1)
            .is_some_and(|t| t.is_punct('{') || t.is_punct('<')),
        "macro_rules" => {
            return tokens
                .get(j)
                .filter(|t| t.is_punct('!'))
                .and(tokens.get(j + 1)?.ident().map(String::from));
        }
        _ => false,
    };
    (defines && !NOT_A_NAME.contains(&name)).then(|| name.to_string())
}

/// Read the use tree starting at `i` (after `use`, or inside a group) with the segments of the
/// enclosing groups in `prefix`; push its bindings; return the index after the tree (after the
/// `;` at the top level).
fn use_tree(tokens: &[Token], mut i: usize, prefix: &[String], out: &mut Vec<Binding>) -> usize {
    let top = prefix.is_empty();
    let mut path = prefix.to_vec();
    if tokens.get(i).is_some_and(|t| t.tok == Tok::PathSep) {
        i += 1;
    }
    loop {
        let Some(t) = tokens.get(i) else { return i };
        match &t.tok {
            Tok::Ident(name) if tokens.get(i + 1).is_some_and(|n| n.tok == Tok::PathSep) => {
                path.push(name.clone());
                i += 2;
            }
            Tok::Ident(name) => {
                let mut bound = name.clone();
                if name != "self" {
                    path.push(name.clone());
                } else if let Some(last) = path.last() {
                    bound = last.clone();
                }
                i += 1;
                if tokens.get(i).is_some_and(|a| a.is("as"))
                    && let Some(alias) = tokens.get(i + 1).and_then(Token::ident)
                {
                    bound = alias.to_string();
                    i += 2;
                }
                out.push(Binding {
                    name: Some(bound),
                    path,
                    line: t.line,
                    is_pub: false,
                });
                break;
            }
            Tok::Punct('*') => {
                out.push(Binding {
                    name: None,
                    path,
                    line: t.line,
                    is_pub: false,
                });
                i += 1;
                break;
            }
            Tok::Punct('{') => {
                i += 1;
                while let Some(t) = tokens.get(i) {
                    if t.is_punct('}') {
                        i += 1;
                        break;
                    } else if t.is_punct(',') {
                        i += 1;
                    } else {
                        i = use_tree(tokens, i, &path, out);
                    }
                }
                break;
            }
            _ => break,
        }
    }
    if top {
        // Past the closing `;` (anything left before it is not a path: skip it).
        while tokens.get(i).is_some_and(|t| !t.is_punct(';')) {
            i += 1;
        }
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::super::lexer::lex;
    use super::*;

    fn bindings(text: &str) -> Vec<(Option<String>, String)> {
        scan(&lex(text), &[])[0]
            .bindings
            .iter()
            .map(|b| (b.name.clone(), b.path.join("::")))
            .collect()
    }

    #[test]
    fn use_trees_bind_each_name_with_its_full_path() {
        let text = "pub(crate) use crate::a::{self, b::{C, D as E}, f::*};\nuse ::std::io;";
        let got = bindings(text);
        let public: Vec<bool> = scan(&lex(text), &[])[0]
            .bindings
            .iter()
            .map(|b| b.is_pub)
            .collect();
        assert_eq!(public, [true, true, true, true, false]);
        let want = [
            (Some("a"), "crate::a"),
            (Some("C"), "crate::a::b::C"),
            (Some("E"), "crate::a::b::D"),
            (None, "crate::a::f"),
            (Some("io"), "std::io"),
        ];
        let want: Vec<_> = want
            .iter()
            .map(|(n, p)| (n.map(String::from), p.to_string()))
            .collect();
        assert_eq!(got, want);
    }

    #[test]
    fn items_inline_modules_and_code_paths_are_found_where_they_are() {
        let text = "mod a;\npub struct S<'a>(&'a str);\nconst fn k() {}\nimpl S<'_> { fn m() {} type T = u8; }\n\
                    #[cfg(test)]\nmod tests {\n    use super::*;\n    fn t() { crate::x::y::<u8>(); super::S::m(); }\n}\n\
                    fn g() { let v = shaketable::io::Plant; Self::m(); }";
        let m = scan(&lex(text), &["shaketable"]);
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].file_children, ["a"]);
        assert!(m[0].test_children.contains("tests") && !m[0].test_children.contains("a"));
        assert!(m[1].idents.contains("t") && !m[0].idents.contains("crate"));
        assert_eq!(m[0].inline_children, ["tests"]);
        let items: Vec<&str> = m[0].items.iter().map(String::as_str).collect();
        assert_eq!(items, ["S", "g", "k"]);
        let paths =
            |m: &ModuleSrc| -> Vec<String> { m.code_paths.iter().map(|p| p.path.join("::")).collect() };
        assert_eq!(paths(&m[1]), ["crate::x::y", "super::S::m"]);
        assert_eq!(m[1].inline, ["tests"]);
        assert_eq!(m[1].code_paths[0].line, 8);
        assert_eq!(paths(&m[0]), ["shaketable::io::Plant"]);
    }
}
