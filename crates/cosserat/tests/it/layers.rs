//! The dependency rule: in both crates a module uses only modules of lower layers, and no files
//! import each other in a circle.
//!
//! The rule is written in `ARCHITECTURE.md` (repository root), one fenced block per crate:
//!
//! ````text
//! ```layers cosserat
//! math ids simd
//! mesh
//! geometry
//! ```
//! ````
//!
//! Each line is one layer, the bottom layer first. A module may use the modules on earlier lines
//! (lower layers) and nothing else: not a module on a later line (a back-arrow) and not a peer
//! on its own line (peers may not import each other, in either direction). The crate
//! root (`lib.rs`, `main.rs`) sits above every layer and may use everything. Every top-level
//! module of the crate (`src/X.rs` or `src/X/`) must be listed exactly once; `#` starts a
//! comment to the end of the line.
//!
//! What is checked, from the source text alone (no compiler, std only):
//!
//! 1. every `crate::`, `super::` and `self::` path in every `.rs` file under `src/` (in `use`
//!    statements, grouped `use crate::{a::X, b::{Y, Z}}` forms spanning lines, and inline paths
//!    in code, `#[cfg(test)]` modules included; comments, doc links and string literals are not
//!    code and are skipped) is resolved to the module it names, through the crate root's
//!    `pub use` re-exports (`crate::Mesh` is `mesh::Mesh`). A path into a later layer (a
//!    back-arrow), into a peer, to an item the root itself defines, or to nothing found fails;
//! 2. the same paths form a graph between files (`crate::geometry::estimator::X` points at
//!    `geometry/estimator.rs`, `crate::geometry::X` at `geometry/mod.rs`). Edges from a module's
//!    file to the files of modules declared inside it are not dependencies (`mod` and `pub use`
//!    are how Rust builds a module) and are left out; every other circle of two or more files is
//!    reported with its edges, each with a `file:line` witness.
//!
//! Bare paths (`estimator::X` in `geometry/mod.rs`) can only name a child module, an imported
//! name (already counted at its `use`) or another crate, so they add nothing and are not followed.
//! `src/bin/` would hold other crates and is not scanned. All violations are listed at once.
//!
//! Why a small lexer of its own rather than `syn`: the rule needs only the `crate::`/`super::`/
//! `self::` paths and their line numbers, and it must also see the paths inside macro bodies
//! (`macro_rules!` definitions and invocations, which `syn` leaves as unparsed token streams), so
//! a token scan that skips comments and literals is the whole job; `syn` would add its `full` and
//! `visit` features and `proc-macro2`'s `span-locations` and still need a token walk for macros.
//! The lexer's corner cases (nested block comments, raw strings, lifetimes against char
//! literals, grouped multi-line `use`) are pinned by the self-tests below.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The workspace crates the rule applies to: (crate name in the block header, `src/` directory
/// relative to the repository root).
const CRATES: [(&str, &str); 2] = [
    ("cosserat", "crates/cosserat/src"),
    ("cosserat-cli", "crates/cosserat-cli/src"),
];

/// The real tree: `ARCHITECTURE.md`'s ```` ```layers ```` blocks hold for both crates.
#[test]
fn dependency_rule_holds_in_both_crates() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let arch = std::fs::read_to_string(root.join("ARCHITECTURE.md"))
        .expect("ARCHITECTURE.md at the repository root");
    let violations = check_repo(&root, &arch);
    assert!(
        violations.is_empty(),
        "{} violation(s) of the dependency rule written in ARCHITECTURE.md \
         (```layers <crate>``` blocks, bottom layer first; a module uses only \
         earlier lines):\n\n{}\n",
        violations.len(),
        violations.join("\n\n")
    );
}

/// Checks every crate in [`CRATES`] below `root` against `arch` (the text of ARCHITECTURE.md);
/// returns every violation, in a deterministic order.
pub(crate) fn check_repo(root: &Path, arch: &str) -> Vec<String> {
    CRATES
        .iter()
        .flat_map(|&(name, src_dir)| {
            let files = read_sources(&root.join(src_dir));
            check_crate(arch, name, src_dir, &files)
        })
        .collect()
}

/// Every `.rs` file under `dir` (recursively, `bin/` at the top skipped) as (path relative to
/// `dir` with `/` separators, contents), sorted by path.
fn read_sources(dir: &Path) -> Vec<(String, String)> {
    fn walk(dir: &Path, rel: &str, out: &mut Vec<(String, String)>) {
        let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let mut paths: Vec<PathBuf> = entries.map(|e| e.expect("dir entry").path()).collect();
        paths.sort();
        for p in paths {
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .expect("UTF-8 file name");
            let rel_name = if rel.is_empty() {
                name.to_string()
            } else {
                format!("{rel}/{name}")
            };
            if p.is_dir() {
                if rel_name != "bin" {
                    walk(&p, &rel_name, out);
                }
            } else if name.ends_with(".rs") {
                let text =
                    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                out.push((rel_name, text));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out);
    out
}

// ---------------------------------------------------------------------------------------------
// The layers block.

/// A crate's ```` ```layers ```` block: each listed module's layer index (0 = bottom) and the
/// ARCHITECTURE.md line it is listed on.
struct Layers {
    layer_of: BTreeMap<String, (usize, usize)>,
}

/// Parses the ```` ```layers {crate_name} ```` block of `arch`. Problems with the block itself
/// (missing, unterminated, given twice, a module listed twice) are pushed to `errors`; `None`
/// when there is no usable block.
fn parse_layers(arch: &str, crate_name: &str, errors: &mut Vec<String>) -> Option<Layers> {
    let header = |l: &str| {
        let w: Vec<&str> = l.split_whitespace().collect();
        w.len() == 2 && w[0] == "```layers" && w[1] == crate_name
    };
    let lines: Vec<&str> = arch.lines().collect();
    let starts: Vec<usize> = (0..lines.len()).filter(|&i| header(lines[i])).collect();
    let Some(&start) = starts.first() else {
        errors.push(format!(
            "ARCHITECTURE.md has no ```layers {crate_name}``` block: add one (a fenced block \
             whose first line is ```layers {crate_name}```, then one line per layer, bottom \
             first, the modules of a layer separated by spaces) listing every top-level module \
             of the crate"
        ));
        return None;
    };
    if starts.len() > 1 {
        let at: Vec<String> = starts.iter().map(|i| (i + 1).to_string()).collect();
        errors.push(format!(
            "ARCHITECTURE.md has {} ```layers {crate_name}``` blocks (lines {}): keep one",
            starts.len(),
            at.join(", ")
        ));
    }
    let mut layer_of = BTreeMap::new();
    let mut layer = 0;
    for (i, line) in lines.iter().enumerate().skip(start + 1) {
        let line_no = i + 1;
        if line.trim_start().starts_with("```") {
            return Some(Layers { layer_of });
        }
        let code = line.split('#').next().unwrap_or("");
        let names: Vec<&str> = code.split_whitespace().collect();
        if names.is_empty() {
            continue;
        }
        for name in names {
            if let Some(&(_, first)) = layer_of.get(name) {
                errors.push(format!(
                    "ARCHITECTURE.md:{line_no}: the ```layers {crate_name}``` block lists \
                     `{name}` twice (lines {first} and {line_no}): keep it on one line only"
                ));
            } else {
                layer_of.insert(name.to_string(), (layer, line_no));
            }
        }
        layer += 1;
    }
    errors.push(format!(
        "ARCHITECTURE.md:{}: the ```layers {crate_name}``` block is not closed: end it with a \
         line ```",
        start + 1
    ));
    None
}

// ---------------------------------------------------------------------------------------------
// Lexing: identifiers, `::` and punctuation, with comments and literals dropped.

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    /// `::`
    PathSep,
    Punct(char),
    /// A number (kept so that neighbouring tokens do not look adjacent).
    Number,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    line: usize,
}

fn is_ident_start(c: char) -> bool {
    c == '_' || c.is_alphabetic()
}

fn is_ident_continue(c: char) -> bool {
    c == '_' || c.is_alphanumeric()
}

/// Splits Rust source into tokens, dropping whitespace, comments (`//…`, `/* … */` nested, so
/// doc comments and doc links too) and string, byte-string, raw-string and char literals.
fn lex(src: &str) -> Vec<Token> {
    let c: Vec<char> = src.chars().collect();
    let at = |i: usize| c.get(i).copied();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == Some('*') {
            let mut depth = 1;
            i += 2;
            while i < c.len() && depth > 0 {
                if c[i] == '\n' {
                    line += 1;
                }
                if c[i] == '/' && at(i + 1) == Some('*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == Some('/') {
                    depth -= 1;
                    i += 2;
                } else {
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_quoted(&c, i, '"', &mut line);
        } else if ch == '\'' {
            i = skip_char_or_lifetime(&c, i, &mut line);
        } else if ch == ':' && at(i + 1) == Some(':') {
            out.push(Token {
                tok: Tok::PathSep,
                line,
            });
            i += 2;
        } else if ch.is_ascii_digit() {
            while i < c.len() && is_ident_continue(c[i]) {
                i += 1;
            }
            out.push(Token {
                tok: Tok::Number,
                line,
            });
        } else if is_ident_start(ch) {
            let start = i;
            while i < c.len() && is_ident_continue(c[i]) {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let mut hashes = 0;
            while at(i + hashes) == Some('#') {
                hashes += 1;
            }
            match (word.as_str(), at(i)) {
                ("b" | "c", Some('"')) => i = skip_quoted(&c, i, '"', &mut line),
                ("b", Some('\'')) => i = skip_quoted(&c, i, '\'', &mut line),
                ("r" | "br" | "cr", _) if at(i + hashes) == Some('"') => {
                    i = skip_raw(&c, i + hashes + 1, hashes, &mut line);
                }
                ("r", Some('#')) if hashes == 1 && at(i + 1).is_some_and(is_ident_start) => {
                    // A raw identifier, `r#type`.
                    let start = i + 1;
                    i = start;
                    while i < c.len() && is_ident_continue(c[i]) {
                        i += 1;
                    }
                    let word = c[start..i].iter().collect();
                    out.push(Token {
                        tok: Tok::Ident(word),
                        line,
                    });
                }
                _ => out.push(Token {
                    tok: Tok::Ident(word),
                    line,
                }),
            }
        } else {
            out.push(Token {
                tok: Tok::Punct(ch),
                line,
            });
            i += 1;
        }
    }
    out
}

/// Skips a literal opened by `quote` at `c[i]` (backslash escapes honoured); returns the index
/// after its closing quote.
fn skip_quoted(c: &[char], mut i: usize, quote: char, line: &mut usize) -> usize {
    i += 1;
    while i < c.len() {
        match c[i] {
            '\\' => {
                if c.get(i + 1) == Some(&'\n') {
                    *line += 1;
                }
                i += 2;
            }
            '\n' => {
                *line += 1;
                i += 1;
            }
            q if q == quote => return i + 1,
            _ => i += 1,
        }
    }
    i
}

/// Skips a raw string body starting at `c[i]` (just after the opening quote) up to `"` followed
/// by `hashes` `#`s; returns the index after it.
fn skip_raw(c: &[char], mut i: usize, hashes: usize, line: &mut usize) -> usize {
    while i < c.len() {
        if c[i] == '\n' {
            *line += 1;
        }
        if c[i] == '"' && (1..=hashes).all(|k| c.get(i + k) == Some(&'#')) {
            return i + 1 + hashes;
        }
        i += 1;
    }
    i
}

/// At a `'`: skips a char literal (`'x'`, `'\n'`, `'\u{..}'`); a lifetime or label (`'a`) only
/// loses its quote (the name that follows is lexed as an identifier and is harmless).
fn skip_char_or_lifetime(c: &[char], i: usize, line: &mut usize) -> usize {
    if c.get(i + 1) == Some(&'\\') {
        skip_quoted(c, i, '\'', line)
    } else if c.get(i + 2) == Some(&'\'') {
        i + 3
    } else {
        i + 1
    }
}

// ---------------------------------------------------------------------------------------------
// Scanning a file: inline modules, `use` trees and inline paths.

/// One path as written, e.g. `["super", "curvature", "Mixed"]`.
#[derive(Clone, Debug)]
struct PathRef {
    line: usize,
    /// The inline modules (`mod tests { … }`) the path sits in, outermost first.
    inline: Vec<String>,
    segs: Vec<String>,
    /// Written in a `use` (where a bare first segment may name a child module).
    in_use: bool,
}

#[derive(Default)]
struct Scan {
    refs: Vec<PathRef>,
    /// Inline modules declared in the file, as paths below the file's own module.
    inline_mods: Vec<Vec<String>>,
    /// Names bound by `use` at the file's top level: (name, path as written).
    top_uses: Vec<(String, Vec<String>)>,
    /// Items defined at the file's top level (`fn`, `struct`, …, `macro_rules!` names).
    top_items: Vec<String>,
}

/// A leaf of a `use` tree: its full path, the line of its first own token, the name it binds
/// (`None` for a glob).
struct UseLeaf {
    segs: Vec<String>,
    line: usize,
    name: Option<String>,
}

fn ident(toks: &[Token], i: usize) -> Option<&str> {
    match toks.get(i).map(|t| &t.tok) {
        Some(Tok::Ident(w)) => Some(w),
        _ => None,
    }
}

fn is(toks: &[Token], i: usize, tok: &Tok) -> bool {
    toks.get(i).map(|t| &t.tok) == Some(tok)
}

/// Parses one `use` tree at `toks[*pos]` under `prefix`, pushing its leaves.
fn parse_use_tree(toks: &[Token], pos: &mut usize, prefix: &[String], out: &mut Vec<UseLeaf>) {
    let mut segs = prefix.to_vec();
    let mut line = None;
    if is(toks, *pos, &Tok::PathSep) {
        // `use ::other_crate::…`: a marker that can name no module of this crate.
        segs.push("::".to_string());
        line = Some(toks[*pos].line);
        *pos += 1;
    }
    loop {
        let Some(t) = toks.get(*pos) else { return };
        let line = *line.get_or_insert(t.line);
        match &t.tok {
            Tok::Ident(w) => {
                segs.push(w.clone());
                *pos += 1;
                if is(toks, *pos, &Tok::PathSep) {
                    *pos += 1;
                    continue;
                }
                let mut name = match w.as_str() {
                    "self" if segs.len() >= 2 => segs[segs.len() - 2].clone(),
                    _ => w.clone(),
                };
                if ident(toks, *pos) == Some("as") {
                    if let Some(alias) = ident(toks, *pos + 1) {
                        name = alias.to_string();
                    }
                    *pos += 2;
                }
                out.push(UseLeaf {
                    segs,
                    line,
                    name: Some(name),
                });
                return;
            }
            Tok::Punct('*') => {
                *pos += 1;
                out.push(UseLeaf {
                    segs,
                    line,
                    name: None,
                });
                return;
            }
            Tok::Punct('{') => {
                *pos += 1;
                loop {
                    match toks.get(*pos).map(|t| &t.tok) {
                        None | Some(Tok::Punct(';')) => return,
                        Some(Tok::Punct('}')) => {
                            *pos += 1;
                            return;
                        }
                        Some(Tok::Punct(',')) => *pos += 1,
                        _ => {
                            let before = *pos;
                            parse_use_tree(toks, pos, &segs, out);
                            if *pos == before {
                                *pos += 1; // not a use tree: step over it
                            }
                        }
                    }
                }
            }
            _ => return,
        }
    }
}

/// Whether `toks[i]` starts a `crate::`, `super::` or `self::` path outside a `use` (not the
/// middle of a longer path, and not a `pub(in crate::a)` visibility).
fn starts_path(toks: &[Token], i: usize) -> bool {
    let in_visibility =
        i > 1 && ident(toks, i - 1) == Some("in") && is(toks, i - 2, &Tok::Punct('('));
    matches!(ident(toks, i), Some("crate" | "super" | "self"))
        && is(toks, i + 1, &Tok::PathSep)
        && !(i > 0 && is(toks, i - 1, &Tok::PathSep))
        && !in_visibility
}

/// Finds every `crate::`/`super::`/`self::` path, `use` leaf and inline module of a file.
fn scan(src: &str) -> Scan {
    let toks = lex(src);
    let mut s = Scan::default();
    let mut depth = 0usize;
    // Open inline modules: (name, brace depth outside its `{`).
    let mut open: Vec<(String, usize)> = Vec::new();
    let names = |open: &[(String, usize)]| open.iter().map(|m| m.0.clone()).collect::<Vec<_>>();
    let mut i = 0;
    while i < toks.len() {
        match &toks[i].tok {
            Tok::Punct('{') => depth += 1,
            Tok::Punct('}') => {
                depth = depth.saturating_sub(1);
                if open.last().is_some_and(|m| m.1 == depth) {
                    open.pop();
                }
            }
            Tok::Ident(w)
                if open.is_empty()
                    && depth == 0
                    && matches!(
                        w.as_str(),
                        "fn" | "struct" | "enum" | "union" | "trait" | "type" | "const" | "static"
                    ) =>
            {
                if let Some(name) = ident(&toks, i + 1) {
                    s.top_items.push(name.to_string());
                }
            }
            Tok::Ident(w) if w == "macro_rules" && is(&toks, i + 1, &Tok::Punct('!')) => {
                if let Some(name) = ident(&toks, i + 2) {
                    s.top_items.push(name.to_string());
                }
            }
            Tok::Ident(w) if w == "mod" => {
                if let (Some(name), true) =
                    (ident(&toks, i + 1), is(&toks, i + 2, &Tok::Punct('{')))
                {
                    open.push((name.to_string(), depth));
                    s.inline_mods.push(names(&open));
                    i += 2;
                    continue;
                }
            }
            Tok::Ident(w) if w == "use" => {
                let mut pos = i + 1;
                let mut leaves = Vec::new();
                parse_use_tree(&toks, &mut pos, &[], &mut leaves);
                for leaf in leaves {
                    if open.is_empty() && depth == 0 {
                        if let Some(name) = &leaf.name {
                            s.top_uses.push((name.clone(), leaf.segs.clone()));
                        }
                    }
                    s.refs.push(PathRef {
                        line: leaf.line,
                        inline: names(&open),
                        segs: leaf.segs,
                        in_use: true,
                    });
                }
                i = pos.max(i + 1);
                continue;
            }
            Tok::Ident(w) if starts_path(&toks, i) => {
                let mut segs = vec![w.clone()];
                let mut j = i + 1;
                while is(&toks, j, &Tok::PathSep) {
                    let Some(next) = ident(&toks, j + 1) else {
                        break;
                    };
                    segs.push(next.to_string());
                    j += 2;
                }
                s.refs.push(PathRef {
                    line: toks[i].line,
                    inline: names(&open),
                    segs,
                    in_use: false,
                });
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Resolution and the checks.

/// The module a file defines: `lib.rs`/`main.rs` → `[]`, `a/b.rs` and `a/b/mod.rs` → `[a, b]`.
fn file_module(rel: &str) -> Vec<String> {
    let stem = rel.strip_suffix(".rs").unwrap_or(rel);
    let mut segs: Vec<String> = stem.split('/').map(str::to_string).collect();
    if segs.last().is_some_and(|s| s == "mod") {
        segs.pop();
    }
    if segs.len() == 1 && (segs[0] == "lib" || segs[0] == "main") {
        segs.clear();
    }
    segs
}

/// The crate's modules (file and inline) and the crate root's re-exports.
struct Crate {
    /// Module path → index of the file holding it.
    module_file: HashMap<Vec<String>, usize>,
    /// Names the root binds with `use` (`Mesh` → `mesh::Mesh`).
    root_uses: HashMap<String, Vec<String>>,
    root_file: usize,
}

impl Crate {
    /// The file a path written in module `cur` points into (the deepest module it names,
    /// through the root's re-exports); `None` for another crate's path (or one that climbs
    /// above the root).
    fn resolve(
        &self,
        cur: &[String],
        segs: &[String],
        in_use: bool,
    ) -> Option<(usize, Vec<String>)> {
        self.resolve_depth(cur, segs, in_use, 0)
    }

    fn resolve_depth(
        &self,
        cur: &[String],
        segs: &[String],
        in_use: bool,
        depth: usize,
    ) -> Option<(usize, Vec<String>)> {
        let first = segs.first()?;
        let (mut abs, rest) = match first.as_str() {
            "crate" => (Vec::new(), &segs[1..]),
            "self" => (cur.to_vec(), &segs[1..]),
            "super" => {
                let mut base = cur.to_vec();
                let mut k = 0;
                while segs.get(k).is_some_and(|s| s == "super") {
                    base.pop()?;
                    k += 1;
                }
                (base, &segs[k..])
            }
            _ => {
                let mut child = cur.to_vec();
                child.push(first.clone());
                if !in_use || !self.module_file.contains_key(&child) {
                    return None;
                }
                (cur.to_vec(), segs)
            }
        };
        abs.extend(rest.iter().filter(|s| *s != "self").cloned());
        let n = (0..=abs.len())
            .rev()
            .find(|&n| self.module_file.contains_key(&abs[..n]))
            .unwrap_or(0);
        if n == 0 && !abs.is_empty() && depth < 8 {
            if let Some(target) = self.root_uses.get(&abs[0]) {
                let mut full = target.clone();
                full.extend(abs[1..].iter().cloned());
                if let Some(f) = self.resolve_depth(&[], &full, true, depth + 1) {
                    return Some(f);
                }
            }
        }
        let file = self
            .module_file
            .get(&abs[..n])
            .copied()
            .unwrap_or(self.root_file);
        Some((file, abs))
    }
}

/// One resolved reference: from file, to file, where, the path as written, and whether it names
/// something the root itself defines or nothing found at all (`crate::X` with no module `X`).
struct Edge {
    from: usize,
    to: usize,
    line: usize,
    path: String,
    root: RootRef,
}

/// The paths on one line of a file that point up or sideways into one module.
struct Upward<'a> {
    from: String,
    from_layer: usize,
    to_layer: usize,
    paths: Vec<&'a str>,
}

/// What a path into the crate root file names.
#[derive(Clone, Copy, PartialEq)]
enum RootRef {
    /// Not the root: a module.
    No,
    /// An item the root defines.
    Item,
    /// Neither a module nor an item of the root (a stale path, or a root glob re-export).
    Unknown,
}

/// Checks one crate: `files` are (path relative to its `src/`, contents); `src_dir` is how
/// messages name that directory. Returns every violation, deterministically ordered.
fn check_crate(
    arch: &str,
    crate_name: &str,
    src_dir: &str,
    files: &[(String, String)],
) -> Vec<String> {
    let mut errors = Vec::new();
    let layers = parse_layers(arch, crate_name, &mut errors);
    let block = format!("```layers {crate_name}```");
    let shown = |f: usize| format!("{src_dir}/{}", files[f].0);

    let modules: Vec<Vec<String>> = files.iter().map(|(rel, _)| file_module(rel)).collect();
    let scans: Vec<Scan> = files.iter().map(|(_, text)| scan(text)).collect();
    let root_file = modules.iter().position(Vec::is_empty);
    let Some(root_file) = root_file else {
        errors.push(format!("{src_dir}: no lib.rs or main.rs (the crate root)"));
        return errors;
    };
    let mut module_file = HashMap::new();
    for (f, m) in modules.iter().enumerate() {
        module_file.insert(m.clone(), f);
    }
    for (f, s) in scans.iter().enumerate() {
        for inline in &s.inline_mods {
            let mut m = modules[f].clone();
            m.extend(inline.iter().cloned());
            module_file.entry(m).or_insert(f);
        }
    }
    let krate = Crate {
        module_file,
        root_uses: scans[root_file].top_uses.iter().cloned().collect(),
        root_file,
    };
    let top = |f: usize| modules[f].first().cloned();

    // Every top-level module listed exactly once, and nothing else listed.
    let tops: BTreeMap<String, usize> = (0..files.len())
        .rev()
        .filter_map(|f| top(f).map(|t| (t, f)))
        .collect();
    if let Some(layers) = &layers {
        for (name, &f) in &tops {
            if !layers.layer_of.contains_key(name) {
                errors.push(format!(
                    "{}: module `{name}` is in no layer: add `{name}` to the {block} block in \
                     ARCHITECTURE.md, on a line below every module that uses it and above every \
                     module it uses",
                    shown(f)
                ));
            }
        }
        for (name, &(_, line)) in &layers.layer_of {
            if !tops.contains_key(name) {
                errors.push(format!(
                    "ARCHITECTURE.md:{line}: the {block} block lists `{name}`, but {src_dir} has \
                     no {name}.rs or {name}/: remove it from the block (or fix the spelling)"
                ));
            }
        }
    }

    // Resolve every path.
    let mut edges = Vec::new();
    for (f, s) in scans.iter().enumerate() {
        for r in &s.refs {
            let mut cur = modules[f].clone();
            cur.extend(r.inline.iter().cloned());
            if let Some((to, abs)) = krate.resolve(&cur, &r.segs, r.in_use) {
                let root = match abs.first() {
                    _ if to != root_file => RootRef::No,
                    None => RootRef::No,
                    Some(name) if scans[root_file].top_items.contains(name) => RootRef::Item,
                    Some(_) => RootRef::Unknown,
                };
                edges.push(Edge {
                    from: f,
                    to,
                    line: r.line,
                    path: r.segs.join("::"),
                    root,
                });
            }
        }
    }

    // Back-arrows and peer imports.
    let layer = |m: &str| layers.as_ref().and_then(|l| l.layer_of.get(m)).map(|x| x.0);
    let mut back_arrows = BTreeSet::new();
    // Keyed by (file, line, used module): one message per line, however many names a grouped
    // `use` pulls in on it.
    let mut upward: BTreeMap<(usize, usize, String), Upward> = BTreeMap::new();
    for e in &edges {
        let (Some(from), to) = (top(e.from), top(e.to)) else {
            continue; // the crate root may use everything
        };
        let Some(to) = to else {
            if e.root == RootRef::Item {
                errors.push(format!(
                    "{}:{}: `{}` names an item of the crate root {} (above every layer): move \
                     it into the layer module it belongs to and import it from there",
                    shown(e.from),
                    e.line,
                    e.path,
                    files[e.to].0
                ));
                back_arrows.insert((e.from, e.to));
            } else if e.root == RootRef::Unknown {
                errors.push(format!(
                    "{}:{}: `{}` names no module of this crate and nothing {} defines or \
                     re-exports by name (a stale path, or a glob re-export in the root): name \
                     the module that defines it",
                    shown(e.from),
                    e.line,
                    e.path,
                    files[e.to].0
                ));
            }
            continue;
        };
        let (Some(lf), Some(lt)) = (layer(&from), layer(&to)) else {
            continue; // unlisted: reported above
        };
        if from == to || lt < lf {
            continue;
        }
        back_arrows.insert((e.from, e.to));
        upward
            .entry((e.from, e.line, to))
            .or_insert_with(|| Upward {
                from,
                from_layer: lf,
                to_layer: lt,
                paths: Vec::new(),
            })
            .paths
            .push(&e.path);
    }
    for ((f, line, to), up) in upward {
        let (from, lf, lt) = (up.from, up.from_layer, up.to_layer);
        let paths = up.paths.join("`, `");
        errors.push(if lt == lf {
            format!(
                "{}:{line}: peer import `{paths}`: `{from}` uses `{to}`, and both are on layer \
                 {} of the {block} block in ARCHITECTURE.md (peers may not import each other). \
                 Fix: move what they share into a lower layer, or, if `{to}` does not use \
                 `{from}`, list `{to}` on an earlier line than `{from}`",
                shown(f),
                lf + 1
            )
        } else {
            format!(
                "{}:{line}: back-arrow `{paths}`: `{from}` (layer {}) uses `{to}` (layer {}), a \
                 higher layer (the {block} block in ARCHITECTURE.md lists the layers bottom \
                 first; a module may use only the lines before its own). Fix: move what \
                 `{from}` needs from `{to}` into `{from}` or a lower layer, or, if `{to}` does \
                 not use `{from}`, list `{from}` on a later line than `{to}`",
                shown(f),
                lf + 1,
                lt + 1
            )
        });
    }

    // Circles between files.
    let mut graph: BTreeMap<usize, BTreeMap<usize, &Edge>> = BTreeMap::new();
    for e in &edges {
        let into_own_child = modules[e.to].len() > modules[e.from].len()
            && modules[e.to].starts_with(&modules[e.from]);
        if e.from != e.to && !into_own_child && e.root != RootRef::Unknown {
            graph.entry(e.from).or_default().entry(e.to).or_insert(e);
        }
    }
    for scc in strongly_connected(files.len(), &graph) {
        let mut msg = format!(
            "import circle of {} files in {src_dir}: {}\n  its edges (break the circle by \
             removing one; the back-arrows are reported above too):",
            scc.len(),
            scc.iter()
                .map(|&f| files[f].0.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        for &a in &scc {
            for (&b, e) in graph.get(&a).into_iter().flatten() {
                if scc.contains(&b) {
                    let mark = if back_arrows.contains(&(a, b)) {
                        " (back-arrow)"
                    } else {
                        ""
                    };
                    write!(
                        msg,
                        "\n    {} -> {}  at {}:{} `{}`{mark}",
                        files[a].0,
                        files[b].0,
                        shown(a),
                        e.line,
                        e.path
                    )
                    .expect("write to String");
                }
            }
        }
        errors.push(msg);
    }
    errors
}

/// The strongly connected components with two or more nodes (Tarjan), each sorted, in order of
/// their smallest node.
fn strongly_connected(
    n: usize,
    graph: &BTreeMap<usize, BTreeMap<usize, &Edge>>,
) -> Vec<Vec<usize>> {
    struct Tarjan<'g, 'e> {
        graph: &'g BTreeMap<usize, BTreeMap<usize, &'e Edge>>,
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    impl Tarjan<'_, '_> {
        fn visit(&mut self, v: usize) {
            self.index[v] = Some(self.next);
            self.low[v] = self.next;
            self.next += 1;
            self.stack.push(v);
            self.on_stack[v] = true;
            let succ: Vec<usize> = self
                .graph
                .get(&v)
                .into_iter()
                .flatten()
                .map(|(&w, _)| w)
                .collect();
            for w in succ {
                match self.index[w] {
                    None => {
                        self.visit(w);
                        self.low[v] = self.low[v].min(self.low[w]);
                    }
                    Some(iw) if self.on_stack[w] => self.low[v] = self.low[v].min(iw),
                    Some(_) => {}
                }
            }
            if Some(self.low[v]) == self.index[v] {
                let mut scc = Vec::new();
                loop {
                    let w = self.stack.pop().expect("v is on the stack");
                    self.on_stack[w] = false;
                    scc.push(w);
                    if w == v {
                        break;
                    }
                }
                if scc.len() >= 2 {
                    scc.sort_unstable();
                    self.out.push(scc);
                }
            }
        }
    }
    let mut t = Tarjan {
        graph,
        index: vec![None; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if t.index[v].is_none() {
            t.visit(v);
        }
    }
    t.out.sort();
    t.out
}

// ---------------------------------------------------------------------------------------------
// The checker checked, on small in-memory crates.

mod checker {
    use super::check_crate;

    /// Checks crate `t` (sources under `src`) against `layers` (the block's body).
    fn check(layers: &str, files: &[(&str, &str)]) -> Vec<String> {
        let arch = format!("# Architecture\n\n```layers t\n{layers}\n```\n");
        let files: Vec<(String, String)> = files
            .iter()
            .map(|(p, t)| (p.to_string(), t.to_string()))
            .collect();
        check_crate(&arch, "t", "src", &files)
    }

    fn assert_one(v: &[String], needles: &[&str]) {
        assert_each(v, &[needles]);
    }

    /// Exactly `expected.len()` violations, the k-th containing every needle of `expected[k]`.
    fn assert_each(v: &[String], expected: &[&[&str]]) {
        assert_eq!(v.len(), expected.len(), "{v:#?}");
        for (got, needles) in v.iter().zip(expected) {
            for n in *needles {
                assert!(got.contains(n), "`{n}` not in {got:?}");
            }
        }
    }

    const LIB: &str = "mod a;\nmod b;\n";

    #[test]
    fn clean_crate_passes() {
        let v = check(
            "b\na",
            &[
                ("lib.rs", "pub mod a;\npub mod b;\npub use a::A;\n"),
                ("a.rs", "use crate::b::B;\npub fn f() { crate::b::g(); }\n"),
                (
                    "b.rs",
                    "pub struct B;\npub fn g() {}\n#[cfg(test)]\nmod tests { use super::*; }\n",
                ),
            ],
        );
        assert!(v.is_empty(), "{v:#?}");
    }

    #[test]
    fn back_arrow_is_reported_with_file_line_and_layers() {
        let v = check(
            "a\nb",
            &[
                ("lib.rs", LIB),
                ("a.rs", "\n\nuse crate::b::B;\n"),
                ("b.rs", ""),
            ],
        );
        assert_one(
            &v,
            &[
                "src/a.rs:3",
                "crate::b::B",
                "`b` (layer 2)",
                "`a` (layer 1)",
            ],
        );
    }

    #[test]
    fn peer_import_is_reported() {
        let v = check(
            "a b",
            &[
                ("lib.rs", LIB),
                ("a.rs", "fn f() { crate::b::g() }"),
                ("b.rs", ""),
            ],
        );
        assert_one(
            &v,
            &[
                "src/a.rs:1",
                "peer import `crate::b::g`",
                "both are on layer 1",
            ],
        );
    }

    #[test]
    fn inline_path_in_test_module_counts() {
        let a = "pub fn f() {}\n#[cfg(test)]\nmod tests {\n    #[test]\n    fn t() {\n        \
                 let _ = crate::b::G;\n    }\n}\n";
        let v = check("a\nb", &[("lib.rs", LIB), ("a.rs", a), ("b.rs", "")]);
        assert_one(&v, &["src/a.rs:6", "crate::b::G"]);
    }

    #[test]
    fn grouped_multi_line_use_reports_the_leaf_line() {
        let a = "use crate::{\n    c::C,\n    d::{\n        self,\n        D as E,\n    },\n    \
                 b::*,\n};\n";
        let lib = "mod a;\nmod b;\nmod c;\nmod d;\n";
        let v = check(
            "c\na\nb d",
            &[
                ("lib.rs", lib),
                ("a.rs", a),
                ("b.rs", ""),
                ("c.rs", ""),
                ("d.rs", ""),
            ],
        );
        assert_each(
            &v,
            &[
                &["src/a.rs:4", "crate::d::self"],
                &["src/a.rs:5", "crate::d::D"],
                &["src/a.rs:7", "crate::b"],
            ],
        );
    }

    #[test]
    fn comments_and_doc_links_are_ignored() {
        let a = "//! See [`crate::b::B`].\n/// Uses [crate::b::B]\n// crate::b::B\n\
                 /* crate::b::B /* nested crate::b */ crate::b::B */\nfn f() {} // crate::b\n\
                 pub(in crate::b) struct S;\n";
        let v = check("a\nb", &[("lib.rs", LIB), ("a.rs", a), ("b.rs", "")]);
        assert!(v.is_empty(), "{v:#?}");
    }

    #[test]
    fn string_and_char_literals_are_ignored_lifetimes_are_not_literals() {
        let a =
            "fn f<'a>(x: &'a str) -> &'a str {\n    let _ = \"crate::b::X \\\" crate::b\";\n    \
                 let _ = r#\"crate::b \" crate::b\"#;\n    let _ = b\"crate::b\";\n    \
                 let _ = ('\"', '\\'', b'\"');\n    x\n}\nfn g() { crate::b::h() }\n";
        let v = check("a\nb", &[("lib.rs", LIB), ("a.rs", a), ("b.rs", "")]);
        assert_one(&v, &["src/a.rs:8", "crate::b::h"]);
    }

    #[test]
    fn super_resolves_to_the_named_module() {
        // g/e.rs uses its sibling g/c.rs through `super::`: one top-level module, fine; and b.rs
        // reaching g through `super::` is a back-arrow like `crate::g`.
        let v = check(
            "b\ng",
            &[
                ("lib.rs", "mod b;\nmod g;\n"),
                ("g/mod.rs", "mod c;\nmod e;\npub use e::E;\n"),
                ("g/c.rs", "pub struct C;\n"),
                (
                    "g/e.rs",
                    "use super::c::C;\npub struct E;\nmod tests { use super::*; }\n",
                ),
                ("b.rs", "use super::g::E;\n"),
            ],
        );
        assert_one(&v, &["src/b.rs:1", "super::g::E", "`g` (layer 2)"]);
    }

    #[test]
    fn root_re_exports_are_followed() {
        let v = check(
            "a\nb",
            &[
                ("lib.rs", "mod a;\nmod b;\npub use b::Thing;\n"),
                ("a.rs", "use crate::Thing;\n"),
                ("b.rs", ""),
            ],
        );
        assert_one(&v, &["src/a.rs:1", "crate::Thing", "`b` (layer 2)"]);
    }

    #[test]
    fn file_circle_is_reported_with_its_edges() {
        // No back-arrow (one top-level module), but x.rs and y.rs import each other; m/mod.rs
        // re-exporting both is not part of the circle.
        let v = check(
            "m",
            &[
                ("lib.rs", "mod m;\n"),
                ("m/mod.rs", "mod x;\nmod y;\npub use x::X;\npub use y::Y;\n"),
                ("m/x.rs", "use super::y::Y;\npub struct X;\n"),
                (
                    "m/y.rs",
                    "pub struct Y;\nfn f() { let _ = crate::m::x::X; }\n",
                ),
            ],
        );
        assert_one(
            &v,
            &[
                "import circle of 2 files in src: m/x.rs, m/y.rs",
                "m/x.rs -> m/y.rs  at src/m/x.rs:1 `super::y::Y`",
                "m/y.rs -> m/x.rs  at src/m/y.rs:2 `crate::m::x::X`",
            ],
        );
    }

    #[test]
    fn parent_and_child_using_each_other_is_no_circle() {
        // x.rs uses its parent's item; mod.rs calls into its child x.rs, which is how a module is
        // built, not a dependency.
        let v = check(
            "m",
            &[
                ("lib.rs", "mod m;\n"),
                (
                    "m/mod.rs",
                    "mod x;\npub struct P;\npub fn f() { self::x::g() }\n",
                ),
                ("m/x.rs", "use super::P;\npub fn g() {}\n"),
            ],
        );
        assert!(v.is_empty(), "{v:#?}");
    }

    #[test]
    fn unlisted_and_unknown_modules_are_reported() {
        let v = check(
            "a\nzz",
            &[
                ("lib.rs", "mod a;\nmod c;\n"),
                ("a.rs", ""),
                ("c/mod.rs", ""),
            ],
        );
        assert_each(
            &v,
            &[
                &["src/c/mod.rs", "add `c` to the ```layers t``` block"],
                &["ARCHITECTURE.md:5", "`zz`"],
            ],
        );
    }

    #[test]
    fn duplicate_listing_is_reported() {
        let v = check("a\nb a", &[("lib.rs", LIB), ("a.rs", ""), ("b.rs", "")]);
        assert_one(&v, &["lists `a` twice"]);
    }

    #[test]
    fn missing_block_is_reported() {
        let files = vec![("lib.rs".to_string(), String::new())];
        let v = check_crate(
            "# Architecture\n```layers other\nx\n```\n",
            "t",
            "src",
            &files,
        );
        assert_one(&v, &["ARCHITECTURE.md has no ```layers t``` block"]);
    }

    #[test]
    fn root_item_used_by_a_module_is_reported() {
        let v = check(
            "a",
            &[
                ("lib.rs", "mod a;\npub struct R;\n"),
                ("a.rs", "use crate::R;\n"),
            ],
        );
        assert_one(&v, &["src/a.rs:1", "crate::R", "crate root lib.rs"]);
    }

    #[test]
    fn path_to_no_module_is_reported() {
        let v = check(
            "a",
            &[("lib.rs", "mod a;\n"), ("a.rs", "use crate::gone::X;\n")],
        );
        assert_one(&v, &["src/a.rs:1", "crate::gone::X", "names no module"]);
    }
}
