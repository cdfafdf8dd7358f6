//! The independent re-check stays independent: `src/plan.rs`, `src/verdict.rs`
//! and `src/sim/` never reach the search (`src/search/`), neither directly nor
//! through another module of the crate they use, so that a bug in the search
//! cannot hide in the code that judges its plans.
//!
//! The source files are read as text: comments and string literals are
//! dropped, then every path that starts at `crate::`, `smcplan::` or
//! `super::` is followed to the top-level module it names. Each module the
//! checked files use is checked in turn (`src/world/` and `src/ltl/` always
//! are); a name taken from the crate root is followed through `src/lib.rs`'s
//! `pub use` to the module it comes from.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

/// The modules the re-check is made of, and those it always relies on.
const ROOTS: &[&str] = &["plan", "verdict", "sim", "world", "ltl"];

/// The search's module, and the names its parts had at the crate root
/// before they moved under it.
const SEARCH: &[&str] = &[
    "search", "smc", "convex", "encode", "relax", "analogy", "chains", "symmetry",
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

// ---------------------------------------------------------------- lexing

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    PathSep,
    Open,
    Close,
    Comma,
    Star,
    Other,
}

/// The tokens of Rust source `text` with their 1-based lines; comments,
/// string and character literals and lifetimes are left out.
fn lex(text: &str) -> Vec<(Tok, usize)> {
    let c: Vec<char> = text.chars().collect();
    let mut out = vec![];
    let (mut i, mut line) = (0, 1);
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            loop {
                if i >= c.len() {
                    break;
                }
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += usize::from(c[i] == '\n');
                    i += 1;
                }
            }
        } else if ch == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                line += usize::from(at(i) == '\n');
                i += 1;
            }
            i += 1;
        } else if ch == '\'' {
            if at(i + 1) == '\\' {
                // An escaped character literal (`'\''`, `'\u{e9}'`): past
                // the escaped character, up to the closing quote.
                i += 3;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if at(i + 2) == '\'' {
                i += 3;
            } else {
                // A lifetime or label: its name is lexed as an identifier.
                i += 1;
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let hashes = c[i..].iter().take_while(|&&h| h == '#').count();
            if (word == "r" || word == "br") && at(i + hashes) == '"' {
                // A raw string: up to `"` and as many `#`.
                i += hashes + 1;
                loop {
                    if i >= c.len() {
                        break;
                    }
                    if c[i] == '"' && c[i + 1..].iter().take_while(|&&h| h == '#').count() >= hashes
                    {
                        i += 1 + hashes;
                        break;
                    }
                    line += usize::from(c[i] == '\n');
                    i += 1;
                }
            } else if word == "r" && hashes == 1 && (at(i + 1).is_alphabetic() || at(i + 1) == '_')
            {
                // A raw identifier, `r#name`: the name follows.
                i += 1;
            } else {
                out.push((Tok::Ident(word), line));
            }
        } else if ch == ':' && at(i + 1) == ':' {
            out.push((Tok::PathSep, line));
            i += 2;
        } else {
            let tok = match ch {
                '{' => Tok::Open,
                '}' => Tok::Close,
                ',' => Tok::Comma,
                '*' => Tok::Star,
                _ => Tok::Other,
            };
            out.push((tok, line));
            i += 1;
        }
    }
    out
}

// ---------------------------------------------------------------- paths

/// What a path from the crate root names first: a name in the root, and
/// whether the path goes on into it (`crate::world::World`) or stops
/// (`crate::World`, a name `src/lib.rs` re-exports).
#[derive(Debug, Clone, PartialEq)]
enum RootName {
    Name {
        name: String,
        goes_on: bool,
    },
    /// `crate::*`: everything in the root.
    Glob,
}

/// The first names of the path tree starting at token `i`: one for
/// `a::b`, one per item for `{a::b, c}`.
fn first_names(toks: &[(Tok, usize)], i: usize) -> Vec<RootName> {
    let goes_on = |j: usize| toks.get(j).is_some_and(|(t, _)| *t == Tok::PathSep);
    match toks.get(i) {
        Some((Tok::Ident(name), _)) => vec![RootName::Name {
            name: name.clone(),
            goes_on: goes_on(i + 1),
        }],
        Some((Tok::Star, _)) => vec![RootName::Glob],
        Some((Tok::Open, _)) => {
            let mut names = vec![];
            let (mut j, mut depth, mut item_start) = (i + 1, 1, true);
            while j < toks.len() && depth > 0 {
                match &toks[j].0 {
                    Tok::Open => depth += 1,
                    Tok::Close => depth -= 1,
                    Tok::Comma if depth == 1 => {
                        item_start = true;
                        j += 1;
                        continue;
                    }
                    Tok::Ident(name) if depth == 1 && item_start => names.push(RootName::Name {
                        name: name.clone(),
                        goes_on: goes_on(j + 1),
                    }),
                    Tok::Star if depth == 1 && item_start => names.push(RootName::Glob),
                    _ => {}
                }
                item_start = false;
                j += 1;
            }
            names
        }
        _ => vec![],
    }
}

/// A path in one file that leaves for another part of the crate.
#[derive(Debug, Clone, PartialEq)]
struct Reference {
    line: usize,
    /// The top-level module reached, or the name the crate root gives.
    target: RootName,
}

/// The paths of `text` (the file of module `module`, e.g. `["sim",
/// "checks"]`) that start at the crate root: `crate::…`, `smcplan::…`, and
/// `super::…` where its `super`s climb to the root. A `super::` that stays
/// inside the file's own top-level module is not a reference: that module is
/// checked as a whole.
fn references(text: &str, module: &[String]) -> Vec<Reference> {
    let toks = lex(text);
    let mut found = vec![];
    // Inline modules open here (`mod tests { … }`): their names and the
    // brace depth each was opened at.
    let mut inline: Vec<(String, usize)> = vec![];
    let mut depth = 0;
    let mut i = 0;
    while i < toks.len() {
        match &toks[i].0 {
            Tok::Open => {
                depth += 1;
                if i >= 2 {
                    if let (Tok::Ident(m), Tok::Ident(name)) = (&toks[i - 2].0, &toks[i - 1].0) {
                        if m == "mod" {
                            inline.push((name.clone(), depth));
                        }
                    }
                }
            }
            Tok::Close => {
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
            }
            Tok::Ident(word) if toks.get(i + 1).is_some_and(|(t, _)| *t == Tok::PathSep) => {
                // The `::` after `word` is not the second half of a path.
                let starts = i == 0 || toks[i - 1].0 != Tok::PathSep;
                let line = toks[i].1;
                if starts && (word == "crate" || word == "smcplan") {
                    for target in first_names(&toks, i + 2) {
                        found.push(Reference { line, target });
                    }
                } else if starts && word == "super" {
                    let mut here: Vec<String> = module.to_vec();
                    here.extend(inline.iter().map(|(n, _)| n.clone()));
                    let mut j = i;
                    while matches!(&toks.get(j), Some((Tok::Ident(w), _)) if w == "super")
                        && toks.get(j + 1).is_some_and(|(t, _)| *t == Tok::PathSep)
                    {
                        here.pop();
                        j += 2;
                    }
                    if here.is_empty() {
                        for target in first_names(&toks, j) {
                            found.push(Reference { line, target });
                        }
                    }
                    i = j;
                    continue;
                }
            }
            _ => {}
        }
        i += 1;
    }
    found
}

/// The names `src/lib.rs` re-exports (`pub use world::{World, …}`), each
/// with the top-level module it comes from.
fn root_reexports(lib: &str) -> BTreeMap<String, String> {
    let toks = lex(lib);
    let mut names = BTreeMap::new();
    for i in 0..toks.len() {
        let word = |j: usize| match toks.get(j) {
            Some((Tok::Ident(w), _)) => Some(w.as_str()),
            _ => None,
        };
        if word(i) != Some("pub") || word(i + 1) != Some("use") {
            continue;
        }
        let Some(module) = word(i + 2) else { continue };
        // The last name of each item (after `as` if renamed).
        let mut j = i + 3;
        let mut last = None;
        while j < toks.len() && toks[j].0 != Tok::Other {
            match &toks[j].0 {
                Tok::Ident(w) if w != "as" && w != "self" => last = Some(w.clone()),
                Tok::Comma | Tok::Close => {
                    if let Some(n) = last.take() {
                        names.insert(n, module.to_string());
                    }
                }
                _ => {}
            }
            j += 1;
        }
        if let Some(n) = last {
            names.insert(n, module.to_string());
        }
    }
    names
}

// ---------------------------------------------------------------- the crate

/// The `.rs` files of top-level module `name` (`src/NAME.rs`, or every
/// file under `src/NAME/`), each with its module path.
fn module_files(name: &str) -> Vec<(PathBuf, Vec<String>)> {
    let file = src().join(format!("{name}.rs"));
    let dir = src().join(name);
    let mut files = vec![];
    if file.is_file() {
        files.push((file, vec![name.to_string()]));
    }
    if dir.is_dir() {
        let mut stack = vec![(dir, vec![name.to_string()])];
        while let Some((d, path)) = stack.pop() {
            let mut entries: Vec<PathBuf> = std::fs::read_dir(&d)
                .unwrap_or_else(|e| panic!("{}: {e}", d.display()))
                .map(|e| e.expect("a readable directory entry").path())
                .collect();
            entries.sort();
            for p in entries {
                let stem = p
                    .file_stem()
                    .expect("a named entry")
                    .to_string_lossy()
                    .into_owned();
                if p.is_dir() {
                    let mut sub = path.clone();
                    sub.push(stem);
                    stack.push((p, sub));
                } else if p.extension().is_some_and(|x| x == "rs") {
                    let mut m = path.clone();
                    if stem != "mod" {
                        m.push(stem);
                    }
                    files.push((p, m));
                }
            }
        }
    }
    files
}

/// One way the re-check reaches the search: where, and how that file came to
/// be checked.
struct Breach {
    file: PathBuf,
    line: usize,
    what: String,
    via: Vec<String>,
}

/// Follows the modules reached from [`ROOTS`] and returns every path into
/// the search, and the modules checked.
fn breaches() -> (Vec<Breach>, BTreeSet<String>) {
    let lib = std::fs::read_to_string(src().join("lib.rs")).expect("src/lib.rs reads");
    let reexports = root_reexports(&lib);
    let mut breaches = vec![];
    let mut checked = BTreeSet::new();
    let mut queue: VecDeque<(String, Vec<String>)> = ROOTS
        .iter()
        .map(|m| (m.to_string(), vec![m.to_string()]))
        .collect();
    while let Some((module, via)) = queue.pop_front() {
        if !checked.insert(module.clone()) {
            continue;
        }
        let files = module_files(&module);
        assert!(
            !files.is_empty(),
            "no src/{module}.rs or src/{module}/ (reached by {})",
            via.join(" → ")
        );
        for (file, path) in files {
            let text = std::fs::read_to_string(&file)
                .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            for r in references(&text, &path) {
                let mut breach = |what: String| {
                    breaches.push(Breach {
                        file: file.clone(),
                        line: r.line,
                        what,
                        via: via.clone(),
                    })
                };
                let mut reached = vec![];
                match &r.target {
                    RootName::Glob => breach("a glob import of the crate root".into()),
                    // The search's names count whether or not a module of
                    // that name exists today.
                    RootName::Name { name, .. } if SEARCH.contains(&name.as_str()) => {
                        breach(format!("`{name}`"))
                    }
                    RootName::Name { name, goes_on } => {
                        let is_module = !module_files(name).is_empty();
                        if is_module && (*goes_on || !reexports.contains_key(name)) {
                            reached.push((name.clone(), format!("`{name}`")));
                        } else if let Some(from) = reexports.get(name) {
                            // `crate::plan` names both the module and the
                            // search's `plan` re-exported at the root.
                            if is_module {
                                reached.push((name.clone(), format!("`{name}`")));
                            }
                            reached.push((
                                from.clone(),
                                format!("`{name}`, re-exported from `{from}` by src/lib.rs"),
                            ));
                        }
                    }
                }
                for (target, how) in reached {
                    if SEARCH.contains(&target.as_str()) {
                        breach(how);
                    } else if !checked.contains(&target) {
                        let mut next = via.clone();
                        next.push(target.clone());
                        queue.push_back((target, next));
                    }
                }
            }
        }
    }
    (breaches, checked)
}

// ---------------------------------------------------------------- tests

#[test]
fn the_recheck_never_reaches_the_search() {
    for file in ["plan.rs", "verdict.rs", "sim/mod.rs"] {
        assert!(
            src().join(file).is_file(),
            "src/{file} is gone: update this test's roots"
        );
    }
    let (breaches, checked) = breaches();
    for m in ["plan", "verdict", "sim", "world", "ltl"] {
        assert!(checked.contains(m), "{m} was not checked: {checked:?}");
    }
    let report: Vec<String> = breaches
        .iter()
        .map(|b| {
            format!(
                "{}:{}: reaches the search through {} (checked because of {})",
                b.file
                    .strip_prefix(env!("CARGO_MANIFEST_DIR"))
                    .unwrap_or(&b.file)
                    .display(),
                b.line,
                b.what,
                b.via.join(" → ")
            )
        })
        .collect();
    assert!(
        report.is_empty(),
        "the independent re-check must not use the search:\n{}",
        report.join("\n")
    );
}

#[test]
fn the_scanner_finds_what_the_recheck_uses() {
    // verdict.rs uses the simulation, the mission language and the world: a
    // scanner that found nothing would let anything through.
    let text = std::fs::read_to_string(src().join("verdict.rs")).expect("verdict.rs reads");
    let names: BTreeSet<String> = references(&text, &["verdict".into()])
        .into_iter()
        .filter_map(|r| match r.target {
            RootName::Name { name, .. } => Some(name),
            RootName::Glob => None,
        })
        .collect();
    for m in ["sim", "ltl", "world"] {
        assert!(names.contains(m), "verdict.rs uses {m}: found {names:?}");
    }
}

#[test]
fn the_scanner_reads_paths_not_comments_or_strings() {
    let text = r##"
// use crate::search::Stats;
/* crate::smc::plan /* nested */ crate::convex */
//! [`crate::search::encode`]
const A: &str = "crate::search";
const B: &str = r#"smcplan::search "quoted""#;
const C: char = '"';
const D: [char; 2] = ['\'', '\u{22}'];
fn f<'a>(x: &'a str) -> &'a str { x }
use crate::{world::World, search::{Stats, Outcome}};
use smcplan::encode::Encoding;
fn g() { let _ = crate::plan(); let _ = crate::ltl::parse; }
mod tests {
    use super::*;
    use super::super::relax;
}
use super::analogy;
"##;
    let found: Vec<(usize, RootName)> = references(text, &["verdict".into()])
        .into_iter()
        .map(|r| (r.line, r.target))
        .collect();
    let name = |n: &str, goes_on: bool| RootName::Name {
        name: n.into(),
        goes_on,
    };
    assert_eq!(
        found,
        vec![
            (10, name("world", true)),
            (10, name("search", true)),
            (11, name("encode", true)),
            (12, name("plan", false)),
            (12, name("ltl", true)),
            (15, name("relax", false)),
            (17, name("analogy", false)),
        ]
    );
    // Inside `src/sim/checks.rs`, `super::` is the simulation itself.
    let inner = references(
        "use super::{Frame, WORKSPACE};",
        &["sim".into(), "checks".into()],
    );
    assert!(inner.is_empty(), "{inner:?}");
}

#[test]
fn names_the_root_reexports_come_from() {
    let lib = "pub mod search;\n// pub use x::Y;\npub use plan::Plan;\npub use search::{plan, Outcome as O, Stats};\n";
    let names = root_reexports(lib);
    assert_eq!(names.get("Plan").map(String::as_str), Some("plan"));
    assert_eq!(names.get("plan").map(String::as_str), Some("search"));
    assert_eq!(names.get("O").map(String::as_str), Some("search"));
    assert_eq!(names.get("Stats").map(String::as_str), Some("search"));
    assert!(!names.contains_key("Y") && !names.contains_key("Outcome"));
}
