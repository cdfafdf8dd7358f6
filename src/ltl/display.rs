//! Printing formulas back to parseable text.

use super::ident::is_identifier;
use super::parse::Vocabulary;
use super::{AreaRef, Atom, Cmp, Formula};
use std::fmt::Write;

impl Cmp {
    /// The comparison as written in formulas: `>=`, `<=`, `==`, `>`, `<`, `!=`.
    pub fn symbol(self) -> &'static str {
        match self {
            Cmp::Ge => ">=",
            Cmp::Le => "<=",
            Cmp::Eq => "==",
            Cmp::Gt => ">",
            Cmp::Lt => "<",
            Cmp::Ne => "!=",
        }
    }
}

impl Formula {
    /// The formula as fully parenthesised text over the core operators
    /// (`! & | X U R`, so `F a` prints as `(true U a)`), with atoms by name:
    /// `parse(&f.to_text(v), v) == Ok(f)` for every formula over `v`'s names.
    ///
    /// Every binary operator is wrapped in parentheses and an atom under a
    /// prefix operator is parenthesised: `!(r1 in a)`, `(X (r1 in a) & true)`.
    /// A count over every robot prints as `count(all in AREA)`; a count over
    /// no robot at all (which cannot be written when robots exist) prints as
    /// the constant it equals. An index with no name in `vocabulary`, or a
    /// name that is not an identifier or is a keyword, prints as `<robot 7>` /
    /// `<region 2>` / `<obstacle 0>` / `<name>`, which does not parse.
    pub fn to_text(&self, vocabulary: &Vocabulary) -> String {
        let mut out = String::new();
        write_formula(&mut out, self, vocabulary);
        out
    }
}

fn write_formula(out: &mut String, formula: &Formula, v: &Vocabulary) {
    match formula {
        Formula::True => out.push_str("true"),
        Formula::False => out.push_str("false"),
        Formula::Atom(atom) => write_atom(out, atom, v),
        Formula::Not(f) => {
            out.push('!');
            write_operand(out, f, v);
        }
        Formula::Next(f) => {
            out.push_str("X ");
            write_operand(out, f, v);
        }
        Formula::And(a, b) => write_binary(out, a, "&", b, v),
        Formula::Or(a, b) => write_binary(out, a, "|", b, v),
        Formula::Until(a, b) => write_binary(out, a, "U", b, v),
        Formula::Release(a, b) => write_binary(out, a, "R", b, v),
    }
}

/// The operand of a prefix operator: atoms get parentheses so that the text
/// reads unambiguously (`!(r1 in a)`), everything else is already closed.
fn write_operand(out: &mut String, formula: &Formula, v: &Vocabulary) {
    if let Formula::Atom(atom) = formula {
        if as_constant(atom, v).is_none() {
            out.push('(');
            write_atom(out, atom, v);
            out.push(')');
            return;
        }
    }
    write_formula(out, formula, v);
}

fn write_binary(out: &mut String, a: &Formula, op: &str, b: &Formula, v: &Vocabulary) {
    out.push('(');
    write_formula(out, a, v);
    out.push(' ');
    out.push_str(op);
    out.push(' ');
    write_formula(out, b, v);
    out.push(')');
}

/// A count over no robot while robots exist is a constant.
fn as_constant(atom: &Atom, v: &Vocabulary) -> Option<bool> {
    match atom {
        Atom::Count {
            robots, cmp, bound, ..
        } if robots.is_empty() && !v.robots.is_empty() => Some(cmp.holds(0, *bound)),
        _ => None,
    }
}

fn write_atom(out: &mut String, atom: &Atom, v: &Vocabulary) {
    if let Some(value) = as_constant(atom, v) {
        out.push_str(if value { "true" } else { "false" });
        return;
    }
    match atom {
        Atom::In { robot, area } => {
            write_name(out, v.robots.get(*robot), "robot", *robot);
            out.push_str(" in ");
            write_area(out, *area, v);
        }
        Atom::Count {
            robots,
            area,
            cmp,
            bound,
        } => {
            out.push_str("count(");
            if robots.iter().copied().eq(0..v.robots.len()) {
                out.push_str("all");
            } else {
                for (i, robot) in robots.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    write_name(out, v.robots.get(*robot), "robot", *robot);
                }
            }
            out.push_str(" in ");
            write_area(out, *area, v);
            // Writing to a String cannot fail.
            let _ = write!(out, ") {} {bound}", cmp.symbol());
        }
    }
}

fn write_area(out: &mut String, area: AreaRef, v: &Vocabulary) {
    match area {
        AreaRef::Region(i) => write_name(out, v.regions.get(i), "region", i),
        AreaRef::Obstacle(i) => write_name(out, v.obstacles.get(i), "obstacle", i),
    }
}

fn write_name(out: &mut String, name: Option<&String>, kind: &str, index: usize) {
    match name {
        Some(name) if is_identifier(name) => out.push_str(name),
        Some(name) => {
            let _ = write!(out, "<{name}>");
        }
        None => {
            let _ = write!(out, "<{kind} {index}>");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;

    fn vocabulary() -> Vocabulary {
        Vocabulary {
            robots: vec!["r1".into(), "r2".into()],
            regions: vec!["a".into(), "b".into()],
            obstacles: vec!["o1".into()],
            propositions: Vec::new(),
        }
    }

    #[test]
    fn prints_core_operators_fully_parenthesised() {
        let v = vocabulary();
        let f = parse("F r1 in a & !X r2 in o1 | G count(r2, r1 in b) >= 1", &v)
            .expect("valid formula");
        let text = f.to_text(&v);
        assert_eq!(
            text,
            "(((true U r1 in a) & !X (r2 in o1)) | (false R count(all in b) >= 1))"
        );
        assert_eq!(parse(&text, &v), Ok(f));
    }

    #[test]
    fn counts_and_unnamed_indices() {
        let v = vocabulary();
        let some = Formula::Atom(Atom::Count {
            robots: vec![1],
            area: AreaRef::Region(0),
            cmp: Cmp::Lt,
            bound: 1,
        });
        assert_eq!(some.to_text(&v), "count(r2 in a) < 1");
        let none = Formula::Not(Box::new(Formula::Atom(Atom::Count {
            robots: vec![],
            area: AreaRef::Region(0),
            cmp: Cmp::Eq,
            bound: 0,
        })));
        assert_eq!(none.to_text(&v), "!true");
        let unnamed = Formula::Atom(Atom::In {
            robot: 5,
            area: AreaRef::Obstacle(3),
        });
        assert_eq!(unnamed.to_text(&v), "<robot 5> in <obstacle 3>");
        assert!(parse(&unnamed.to_text(&v), &v).is_err());
    }
}
