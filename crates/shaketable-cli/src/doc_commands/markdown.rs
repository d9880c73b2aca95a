//! Reading markdown as the doc checks need it: command lines, code spans, link targets, heading
//! anchors, and command lines split as a shell splits them.

use std::collections::{BTreeMap, BTreeSet};

/// A piece of a markdown page the checks read.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Piece {
    /// A command line (from a fenced block or an inline span); `fails` when the block shows it
    /// failing (the line after it starts with `error`).
    Command { line: usize, text: String, fails: bool },
    /// An inline code span (not inside a fenced block), with the text since the span before it
    /// in its paragraph.
    Span {
        line: usize,
        text: String,
        before: String,
    },
    /// A markdown link or image target.
    Link { line: usize, target: String },
}

/// The pieces of a markdown page.
pub(super) fn pieces(markdown: &str) -> Vec<Piece> {
    let mut out = Vec::new();
    let mut fence: Option<String> = None;
    let mut pending: Option<(usize, String)> = None;
    // The paragraph being read outside fenced blocks: its first line number and its lines.
    let mut paragraph: Option<(usize, String)> = None;
    for (i, raw) in markdown.lines().enumerate() {
        let line_no = i + 1;
        let trimmed = raw.trim_start();
        if let Some(lang) = &fence {
            if trimmed.starts_with("```") {
                fence = None;
                pending = None;
                continue;
            }
            fenced_line(lang, trimmed, line_no, &mut pending, &mut out);
            continue;
        }
        let ends_paragraph = trimmed.is_empty() || trimmed.starts_with("```") || trimmed.starts_with('#');
        if ends_paragraph && let Some((first, text)) = paragraph.take() {
            inline_pieces(&text, first, &mut out);
        }
        if let Some(lang) = trimmed.strip_prefix("```") {
            fence = Some(lang.trim().to_lowercase());
        } else if trimmed.starts_with('#') {
            inline_pieces(raw, line_no, &mut out);
        } else if !trimmed.is_empty() {
            match &mut paragraph {
                Some((_, text)) => {
                    text.push('\n');
                    text.push_str(raw);
                }
                None => paragraph = Some((line_no, raw.to_string())),
            }
        }
    }
    if let Some((first, text)) = paragraph {
        inline_pieces(&text, first, &mut out);
    }
    out
}

/// One line of a fenced block of language `lang`: a command line (a trailing `\` continues it
/// in `pending`), or an `error` line that marks the command just before it as failing.
fn fenced_line(
    lang: &str,
    trimmed: &str,
    line_no: usize,
    pending: &mut Option<(usize, String)>,
    out: &mut Vec<Piece>,
) {
    let text_block = lang == "text";
    if !matches!(lang, "" | "sh" | "bash" | "shell" | "console" | "text") {
        return;
    }
    if pending.is_none() && trimmed.starts_with("error") {
        if let Some(Piece::Command { fails, line, .. }) = out.last_mut()
            && *line + 1 == line_no
        {
            *fails = true;
        }
        return;
    }
    let (start, mut body) = match pending.take() {
        Some((start, so_far)) => (start, format!("{so_far} {trimmed}")),
        None => {
            let prompted = trimmed.strip_prefix("$ ");
            if text_block && prompted.is_none() {
                return;
            }
            (line_no, prompted.unwrap_or(trimmed).to_string())
        }
    };
    if body.ends_with('\\') {
        body.pop();
        *pending = Some((start, body));
        return;
    }
    if is_command(&body) {
        out.push(Piece::Command {
            line: start,
            text: body,
            fails: false,
        });
    }
}

/// Whether a line (after its prompt) is a command this module checks.
pub(super) fn is_command(line: &str) -> bool {
    let rest = strip_env(line);
    [
        "shaketable ",
        "cargo ",
        "./target/release/shaketable ",
        "target/release/shaketable ",
    ]
    .iter()
    .any(|p| rest.starts_with(p))
}

/// The line without leading `VAR=value ` assignments.
pub(super) fn strip_env(line: &str) -> &str {
    let mut rest = line.trim();
    while let Some((word, tail)) = rest.split_once(' ') {
        let is_assignment = word.split_once('=').is_some_and(|(name, _)| {
            !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_uppercase() || c == '_' || c.is_ascii_digit())
        });
        if !is_assignment {
            break;
        }
        rest = tail.trim_start();
    }
    rest
}

/// Inline code spans and link targets of a paragraph outside fenced blocks (its lines joined by
/// `\n`; `first_line` is the number of its first line): a span may run over a line break, and
/// its `before` is the text since the span before it in the paragraph.
fn inline_pieces(text: &str, first_line: usize, out: &mut Vec<Piece>) {
    let line_at = |pos: usize| first_line + text[..pos].matches('\n').count();
    let mut pos = 0;
    while let Some(found) = text[pos..].find('`') {
        let open = pos + found;
        let ticks = text[open..].chars().take_while(|&c| c == '`').count();
        let delimiter = "`".repeat(ticks);
        let Some(close) = text[open + ticks..].find(&delimiter).map(|c| open + ticks + c) else {
            break;
        };
        links(&text[pos..open], line_at(pos), out);
        let span = text[open + ticks..close].replace('\n', " ").trim().to_string();
        let before = text[pos..open].replace('\n', " ");
        let line = line_at(open);
        if is_command(&span) && (span.starts_with("shaketable ") || span.starts_with("cargo ")) {
            out.push(Piece::Command {
                line,
                text: span.clone(),
                fails: false,
            });
        }
        out.push(Piece::Span {
            line,
            text: span,
            before,
        });
        pos = close + ticks;
    }
    links(&text[pos..], line_at(pos), out);
}

/// Markdown link targets `](target)` in a piece of text outside code spans that starts on line
/// `line_no`.
fn links(text: &str, line_no: usize, out: &mut Vec<Piece>) {
    let mut from = 0;
    while let Some(i) = text[from..].find("](") {
        let start = from + i + 2;
        let Some(end) = text[start..].find(')').map(|e| start + e) else {
            break;
        };
        let target = text[start..end]
            .split_whitespace()
            .next()
            .unwrap_or("")
            .to_string();
        if !target.is_empty() {
            out.push(Piece::Link {
                line: line_no + text[..start].matches('\n').count(),
                target,
            });
        }
        from = end;
    }
}

/// Split a command line as a shell would, up to the first `|`, `>`, `&&`, `;`, `&` or comment.
pub(super) fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                in_word = true;
                for q in chars.by_ref() {
                    if q == '\'' {
                        break;
                    }
                    word.push(q);
                }
            }
            '"' => {
                in_word = true;
                while let Some(q) = chars.next() {
                    match q {
                        '"' => break,
                        '\\' => word.extend(chars.next()),
                        _ => word.push(q),
                    }
                }
            }
            '\\' => {
                in_word = true;
                word.extend(chars.next());
            }
            '|' | '>' | ';' | '&' if !in_word || c != '|' => break,
            '#' if !in_word => break,
            c if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            c => {
                // `text|json` inside a word is a synopsis's alternation, kept in the word.
                in_word = true;
                word.push(c);
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
}

/// Whether a word is a usage placeholder: capitals (and digits, `_`, `:`, `=`, `,`), with an
/// optional lower-case extension (`DIR`, `N`, `SCENARIO.toml`, `HOST:PORT`, `NAME=LO:HI`).
pub(super) fn is_placeholder(word: &str) -> bool {
    let stem = match word.rsplit_once('.') {
        Some((stem, ext)) if ext.chars().all(|c| c.is_ascii_lowercase()) && !ext.is_empty() => stem,
        _ => word,
    };
    stem.chars().any(|c| c.is_ascii_uppercase())
        && stem
            .chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || "_:=,-".contains(c))
}

/// A value for a placeholder, of its kind, for the parser.
pub(super) fn placeholder_value(word: &str) -> String {
    if word.contains("HOST") || word.contains("ADDR") {
        "127.0.0.1:9000".into()
    } else if word.contains('=') {
        // `--param NAME=LO:HI`, `--grid NAME=V1,V2`: a parameter `sweep` knows.
        "specimen_mass_scale=0.8:1.2".into()
    } else if let Some((_, ext)) = word.rsplit_once('.') {
        format!("placeholder.{ext}")
    } else {
        "1".into()
    }
}

/// Whether a command line is a usage synopsis rather than a runnable line.
pub(super) fn is_synopsis(words: &[String]) -> bool {
    words.iter().any(|w| {
        w.contains('[') || w.contains(']') || w.contains("...") || w.contains('|') || w.starts_with('(')
    })
}

/// A GitHub heading anchor: lower case, punctuation dropped, spaces to `-`.
pub(super) fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a markdown page's headings (fenced blocks left out; repeats get `-1`, ...).
pub(super) fn anchors(markdown: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut fenced = false;
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let base = slug(line.trim_start_matches('#'));
        let n = seen.entry(base.clone()).or_default();
        out.insert(if *n == 0 {
            base.clone()
        } else {
            format!("{base}-{n}")
        });
        *n += 1;
    }
    out
}
