//! The names and the mission: every robot, region, obstacle and proposition
//! name must be writable in a formula (the rule is [`ltl::is_identifier`],
//! the lexer's own) and unique across all four kinds, and the named
//! propositions are parsed in dependency order so that each may use the ones
//! before it.

use super::ctx::Ctx;
use super::raw::RawWorld;
use crate::ltl::{self, Vocabulary};
use crate::world::{Proposition, WorldError};
use std::collections::{BTreeMap, BTreeSet};

/// Checks every name: formula syntax, then uniqueness across every kind.
pub(super) fn names(ctx: &Ctx, raw: &RawWorld) -> Result<(), WorldError> {
    let mut seen: BTreeMap<&str, String> = BTreeMap::new();
    let named = raw
        .obstacle
        .iter()
        .enumerate()
        .map(|(i, a)| {
            (
                a.name.as_str(),
                format!("obstacle[{i}]"),
                format!("obstacle[{i}].name"),
            )
        })
        .chain(raw.region.iter().enumerate().map(|(i, a)| {
            (
                a.name.as_str(),
                format!("region[{i}]"),
                format!("region[{i}].name"),
            )
        }))
        .chain(raw.robot.iter().enumerate().map(|(i, r)| {
            (
                r.name.as_str(),
                format!("robot[{i}]"),
                format!("robot[{i}].name"),
            )
        }))
        .chain(raw.mission.propositions.keys().map(|k| {
            (
                k.as_str(),
                format!("proposition `{k}`"),
                format!("mission.propositions.{k}"),
            )
        }));
    for (n, entry, place) in named {
        if !ltl::is_identifier(n) {
            return Err(ctx.err(
                place,
                format!(
                    "`{n}` cannot be used as a name in formulas: start with a letter or `_`, \
                     continue with letters, digits, `_`, `.` or `-`, and avoid the keywords {}",
                    ltl::KEYWORDS.join(" ")
                ),
            ));
        }
        if let Some(first) = seen.get(n) {
            return Err(ctx.err(
                place,
                format!(
                    "name `{n}` is used by both {first} and {entry}; robots, regions, obstacles \
                     and propositions share one name space: rename one of them"
                ),
            ));
        }
        seen.insert(n, entry);
    }
    Ok(())
}

/// The identifiers appearing in a formula text (a superset of the names it uses).
fn identifiers(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let chars: Vec<char> = text.chars().collect();
    let mut k = 0;
    while k < chars.len() {
        let c = chars[k];
        if ltl::is_ident_start(c) {
            let start = k;
            while k < chars.len() && !ltl::ends_ident(chars[k], chars.get(k + 1).copied()) {
                k += 1;
            }
            out.insert(chars[start..k].iter().collect());
        } else {
            k += 1;
        }
    }
    out
}

/// Parses the named propositions in dependency order (TOML tables do not
/// keep their order), adding each to the vocabulary.
pub(super) fn propositions(
    ctx: &Ctx,
    raw: &BTreeMap<String, String>,
    vocabulary: &mut Vocabulary,
) -> Result<Vec<Proposition>, WorldError> {
    let deps: BTreeMap<&str, BTreeSet<String>> = raw
        .iter()
        .map(|(k, text)| {
            let ids = identifiers(text)
                .into_iter()
                .filter(|id| raw.contains_key(id))
                .collect();
            (k.as_str(), ids)
        })
        .collect();
    if let Some((k, _)) = deps.iter().find(|(k, d)| d.contains(**k)) {
        return Err(ctx.err(
            format!("mission.propositions.{k}"),
            format!("proposition `{k}` refers to itself; define it from regions, robots and other propositions"),
        ));
    }
    let mut out: Vec<Proposition> = Vec::with_capacity(raw.len());
    let mut done: BTreeSet<&str> = BTreeSet::new();
    while done.len() < raw.len() {
        let ready: Vec<&str> = deps
            .iter()
            .filter(|(k, d)| !done.contains(**k) && d.iter().all(|x| done.contains(x.as_str())))
            .map(|(k, _)| *k)
            .collect();
        if ready.is_empty() {
            let cycle: Vec<String> = deps
                .keys()
                .filter(|k| !done.contains(**k))
                .map(|k| format!("`{k}`"))
                .collect();
            let first = deps
                .keys()
                .find(|k| !done.contains(**k))
                .copied()
                .unwrap_or("");
            return Err(ctx.err(
                format!("mission.propositions.{first}"),
                format!(
                    "the propositions {} refer to each other in a cycle; define one of them without the others",
                    cycle.join(", ")
                ),
            ));
        }
        for k in ready {
            let text = &raw[k];
            let formula = ltl::parse(text, vocabulary).map_err(|e| {
                ctx.err(
                    format!("mission.propositions.{k}, column {}", e.column),
                    e.message.clone(),
                )
            })?;
            vocabulary
                .propositions
                .push((k.to_string(), formula.clone()));
            out.push(Proposition {
                name: k.to_string(),
                text: text.clone(),
                formula,
            });
            done.insert(k);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifier_scan() {
        let ids = identifiers("count(r1, r-2 in p.1) >= 2 -> near|a->b");
        let expected: BTreeSet<String> = ["count", "r1", "r-2", "in", "p.1", "near", "a", "b"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(ids, expected);
    }

    #[test]
    fn a_keyword_name_is_refused_with_the_whole_rule() {
        let text = r#"
[workspace]
bounds = [0, 1, 0, 1]
[[region]]
name = "in"
box = [0.5, 1, 0.5, 1]
[[robot]]
name = "r1"
start = [0.1, 0.1]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1
x_max = 1
[mission]
epsilon = 0.1
formula = "true"
"#;
        let e = super::super::load(text, "t.toml", "t").expect_err("`in` is a keyword");
        assert_eq!(e.place, "region[0].name");
        assert_eq!(
            e.message,
            "`in` cannot be used as a name in formulas: start with a letter or `_`, \
             continue with letters, digits, `_`, `.` or `-`, and avoid the keywords \
             true false X F G U R in count all"
        );
    }
}
