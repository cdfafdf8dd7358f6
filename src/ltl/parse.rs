//! Parser for mission formulas: a hand-written lexer (module `lex`) and a
//! precedence-climbing parser.
//!
//! Grammar, operators from the loosest to the tightest binding:
//!
//! | operators              | associativity |
//! |------------------------|---------------|
//! | `<->`                  | left          |
//! | `->`                   | right         |
//! | `\|` (also `\|\|`)     | left          |
//! | `&` (also `&&`)        | left          |
//! | `U`, `R`               | right         |
//! | `!` (also `~`), `X`, `F`, `G` | prefix |
//!
//! Atoms are `ROBOT in AREA` (a region or an obstacle),
//! `count(R1, R2 in AREA) CMP K` or `count(all in AREA) CMP K` with `CMP` one
//! of `>= <= == = > < !=`, the name of a [`Vocabulary::propositions`] entry,
//! `true` and `false`. The derived operators are expanded on the spot:
//! `a -> b` = `!a | b`, `a <-> b` = `(!a | b) & (!b | a)`, `F a` = `true U a`,
//! `G a` = `false R a`.

use super::lex::{lex, Tok, Token};
use super::{AreaRef, Atom, Cmp, Formula};

/// Re-exported so that `ltl::parse::LtlError` names the parser's error type
/// beside [`parse`].
pub use super::LtlError;

/// The names a formula may use.
#[derive(Debug, Clone, Default)]
pub struct Vocabulary {
    /// Robot names, in world order.
    pub robots: Vec<String>,
    /// Region names, in world order.
    pub regions: Vec<String>,
    /// Obstacle names, in world order.
    pub obstacles: Vec<String>,
    /// Named propositions already parsed, usable as atoms by name.
    pub propositions: Vec<(String, Formula)>,
}

/// How a count is written, appended to the count's error messages.
const COUNT_SHAPE: &str = "write `count(r1, r2 in AREA) >= K` or `count(all in AREA) >= K`";

/// How deeply operators and parentheses may nest before the parser gives up
/// (keeps the recursive parser far from the end of the stack).
const MAX_DEPTH: usize = 200;

/// Parses `text` against the names in `vocabulary`.
///
/// Robots in a count are sorted and deduplicated (`count(all in a)` counts
/// every robot); a proposition name is replaced by its formula. On error the
/// column points at the offending token (at one past the last character for
/// an unexpected end of input).
///
/// ```
/// use smcplan::ltl::{parse, Formula, Vocabulary};
/// let v = Vocabulary {
///     robots: vec!["r1".into()],
///     regions: vec!["goal".into()],
///     ..Vocabulary::default()
/// };
/// let f = parse("F r1 in goal", &v).expect("a valid formula");
/// assert!(matches!(f, Formula::Until(..)));
/// let err = parse("F (r1 in goal", &v).expect_err("`(` is not closed");
/// assert_eq!(err.column, 14);
/// ```
pub fn parse(text: &str, vocabulary: &Vocabulary) -> Result<Formula, LtlError> {
    let tokens = lex(text)?;
    let mut parser = Parser {
        tokens,
        pos: 0,
        depth: 0,
        vocabulary,
    };
    if parser.peek().tok == Tok::Eof {
        return Err(LtlError {
            column: parser.peek().column,
            message: "empty formula: write a mission such as `F (r1 in goal)`".to_string(),
        });
    }
    let formula = parser.formula(0)?;
    let next = parser.peek();
    match &next.tok {
        Tok::Eof => Ok(formula),
        Tok::RParen => Err(LtlError {
            column: next.column,
            message: "unbalanced parentheses: this `)` has no matching `(`; remove it or add \
                      the missing `(`"
                .to_string(),
        }),
        other => Err(LtlError {
            column: next.column,
            message: format!(
                "unexpected {} after a complete formula; combine formulas with a binary \
                 operator such as `&`, `|`, `->`, `<->`, `U` or `R`",
                other.describe()
            ),
        }),
    }
}

/// A binary operator's binding power and associativity.
fn binary(tok: &Tok) -> Option<(usize, bool)> {
    // (precedence, right-associative)
    match tok {
        Tok::Iff => Some((1, false)),
        Tok::Implies => Some((2, true)),
        Tok::Or => Some((3, false)),
        Tok::And => Some((4, false)),
        Tok::Until | Tok::Release => Some((5, true)),
        _ => None,
    }
}

fn not(f: Formula) -> Formula {
    Formula::Not(Box::new(f))
}

fn or(a: Formula, b: Formula) -> Formula {
    Formula::Or(Box::new(a), Box::new(b))
}

fn and(a: Formula, b: Formula) -> Formula {
    Formula::And(Box::new(a), Box::new(b))
}

/// `names` as a readable list for error messages.
fn list(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".to_string()
    } else {
        names.join(", ")
    }
}

struct Parser<'v> {
    tokens: Vec<Token>,
    pos: usize,
    depth: usize,
    vocabulary: &'v Vocabulary,
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        // The token list always ends with Eof and `bump` never moves past it.
        &self.tokens[self.pos]
    }

    fn bump(&mut self) -> Token {
        let token = self.tokens[self.pos].clone();
        if token.tok != Tok::Eof {
            self.pos += 1;
        }
        token
    }

    /// The spelling of the token before the current one, for "after `&`".
    fn previous(&self) -> Option<&Tok> {
        self.pos.checked_sub(1).map(|p| &self.tokens[p].tok)
    }

    fn error<T>(&self, column: usize, message: String) -> Result<T, LtlError> {
        Err(LtlError { column, message })
    }

    fn enter(&mut self) -> Result<(), LtlError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return self.error(
                self.peek().column,
                format!(
                    "formula nested too deeply (more than {MAX_DEPTH} levels of operators \
                     and parentheses); split it into named propositions"
                ),
            );
        }
        Ok(())
    }

    /// Precedence climbing: a formula whose binary operators all bind at
    /// least as tightly as `min_prec`.
    fn formula(&mut self, min_prec: usize) -> Result<Formula, LtlError> {
        self.enter()?;
        let mut lhs = self.unary()?;
        while let Some((prec, right)) = binary(&self.peek().tok) {
            if prec < min_prec {
                break;
            }
            let op = self.bump().tok;
            let rhs = self.formula(if right { prec } else { prec + 1 })?;
            lhs = match op {
                Tok::Iff => and(or(not(lhs.clone()), rhs.clone()), or(not(rhs), lhs)),
                Tok::Implies => or(not(lhs), rhs),
                Tok::Or => or(lhs, rhs),
                Tok::And => and(lhs, rhs),
                Tok::Until => Formula::Until(Box::new(lhs), Box::new(rhs)),
                Tok::Release => Formula::Release(Box::new(lhs), Box::new(rhs)),
                _ => unreachable!("`binary` accepts only the operators above"),
            };
        }
        self.depth -= 1;
        Ok(lhs)
    }

    /// Prefix operators, then a primary formula.
    fn unary(&mut self) -> Result<Formula, LtlError> {
        let op = self.peek().tok.clone();
        let wrap: fn(Formula) -> Formula = match op {
            Tok::Not => not,
            Tok::Next => |f| Formula::Next(Box::new(f)),
            Tok::Eventually => |f| Formula::Until(Box::new(Formula::True), Box::new(f)),
            Tok::Always => |f| Formula::Release(Box::new(Formula::False), Box::new(f)),
            _ => return self.primary(),
        };
        self.bump();
        self.enter()?;
        let operand = self.unary()?;
        self.depth -= 1;
        Ok(wrap(operand))
    }

    fn primary(&mut self) -> Result<Formula, LtlError> {
        let token = self.peek().clone();
        match token.tok {
            Tok::True => {
                self.bump();
                Ok(Formula::True)
            }
            Tok::False => {
                self.bump();
                Ok(Formula::False)
            }
            Tok::LParen => {
                self.bump();
                let inner = self.formula(0)?;
                let close = self.peek().clone();
                match close.tok {
                    Tok::RParen => {
                        self.bump();
                        Ok(inner)
                    }
                    Tok::Eof => self.error(
                        close.column,
                        format!(
                            "unbalanced parentheses: the `(` at column {} is never closed; \
                             add a `)`",
                            token.column
                        ),
                    ),
                    other => self.error(
                        close.column,
                        format!(
                            "expected `)` to close the `(` at column {}, or a binary operator, \
                             found {}",
                            token.column,
                            other.describe()
                        ),
                    ),
                }
            }
            Tok::Count => self.count(),
            Tok::Ident(name) => self.named(&name, token.column),
            other => {
                let after = match self.previous() {
                    Some(prev) => format!(" after `{}`", prev.spelling()),
                    None => String::new(),
                };
                let found = if other == Tok::Eof {
                    "the formula ends here".to_string()
                } else {
                    format!("found {}", other.describe())
                };
                self.error(
                    token.column,
                    format!(
                        "expected a formula{after} (an atom such as `r1 in goal`, `true`, \
                         `false`, `(`, or a prefix operator ! X F G), but {found}"
                    ),
                )
            }
        }
    }

    /// `ROBOT in AREA`, or a proposition name.
    fn named(&mut self, name: &str, column: usize) -> Result<Formula, LtlError> {
        self.bump();
        let v = self.vocabulary;
        if self.peek().tok == Tok::In {
            let robot = self.robot(name, column)?;
            self.bump();
            let area = self.area("`in`")?;
            return Ok(Formula::Atom(Atom::In { robot, area }));
        }
        if let Some((_, formula)) = v.propositions.iter().find(|(p, _)| p == name) {
            return Ok(formula.clone());
        }
        let next = self.peek();
        if v.robots.iter().any(|r| r == name) {
            return self.error(
                next.column,
                format!(
                    "expected `in` after robot `{name}`, found {}; write `{name} in AREA`",
                    next.tok.describe()
                ),
            );
        }
        let hint = if v.regions.iter().any(|r| r == name) {
            format!("; `{name}` is a region: write `ROBOT in {name}`")
        } else if v.obstacles.iter().any(|o| o == name) {
            format!("; `{name}` is an obstacle: write `ROBOT in {name}`")
        } else {
            String::new()
        };
        let known: Vec<String> = v.propositions.iter().map(|(p, _)| p.clone()).collect();
        self.error(
            column,
            format!(
                "unknown proposition `{name}`{hint}; known propositions: {}; an atom is \
                 written `ROBOT in AREA` (robots: {})",
                list(&known),
                list(&v.robots)
            ),
        )
    }

    fn robot(&self, name: &str, column: usize) -> Result<usize, LtlError> {
        let v = self.vocabulary;
        match v.robots.iter().position(|r| r == name) {
            Some(index) => Ok(index),
            None => self.error(
                column,
                format!("unknown robot `{name}`; known robots: {}", list(&v.robots)),
            ),
        }
    }

    /// The area name after `after` (already consumed).
    fn area(&mut self, after: &str) -> Result<AreaRef, LtlError> {
        let v = self.vocabulary;
        let token = self.peek().clone();
        let Tok::Ident(name) = &token.tok else {
            return self.error(
                token.column,
                format!(
                    "expected a region or obstacle name after {after}, found {}; known \
                     regions: {}; known obstacles: {}",
                    token.tok.describe(),
                    list(&v.regions),
                    list(&v.obstacles)
                ),
            );
        };
        let area = if let Some(i) = v.regions.iter().position(|r| r == name) {
            AreaRef::Region(i)
        } else if let Some(i) = v.obstacles.iter().position(|o| o == name) {
            AreaRef::Obstacle(i)
        } else {
            return self.error(
                token.column,
                format!(
                    "unknown region or obstacle `{name}`; known regions: {}; known \
                     obstacles: {}",
                    list(&v.regions),
                    list(&v.obstacles)
                ),
            );
        };
        self.bump();
        Ok(area)
    }

    /// `count(R1, R2 in AREA) CMP K` or `count(all in AREA) CMP K`.
    fn count(&mut self) -> Result<Formula, LtlError> {
        self.bump();
        let open = self.peek().clone();
        if open.tok != Tok::LParen {
            return self.error(
                open.column,
                format!(
                    "expected `(` after `count`, found {}; {COUNT_SHAPE}",
                    open.tok.describe()
                ),
            );
        }
        self.bump();
        let mut robots = self.count_robots()?;
        self.bump(); // `in`
        let area = self.area("`in`")?;
        let close = self.peek().clone();
        match close.tok {
            Tok::RParen => {
                self.bump();
            }
            Tok::Eof => {
                return self.error(
                    close.column,
                    format!(
                        "unbalanced parentheses: the `(` of `count(` at column {} is never \
                         closed; add a `)`",
                        open.column
                    ),
                )
            }
            other => {
                return self.error(
                    close.column,
                    format!(
                        "expected `)` to close `count(` at column {}, found {}; {COUNT_SHAPE}",
                        open.column,
                        other.describe()
                    ),
                )
            }
        }
        let cmp_token = self.peek().clone();
        let Tok::Cmp(cmp) = cmp_token.tok else {
            return self.error(
                cmp_token.column,
                format!(
                    "expected a comparison (>= <= == = > < !=) after `count(...)`, found {}; \
                     {COUNT_SHAPE}",
                    cmp_token.tok.describe()
                ),
            );
        };
        self.bump();
        let bound = self.count_bound(cmp)?;
        self.bump();
        robots.sort_unstable();
        robots.dedup();
        Ok(Formula::Atom(Atom::Count {
            robots,
            area,
            cmp,
            bound,
        }))
    }

    /// The robots of a count, up to (not past) its `in`: `all`, or names
    /// separated by commas.
    fn count_robots(&mut self) -> Result<Vec<usize>, LtlError> {
        let mut robots = Vec::new();
        let first = self.peek().clone();
        if first.tok == Tok::All {
            self.bump();
            robots.extend(0..self.vocabulary.robots.len());
            let next = self.peek().clone();
            if next.tok != Tok::In {
                return self.error(
                    next.column,
                    format!(
                        "expected `in` after `all`, found {}; `all` stands for every robot \
                         and cannot be combined with robot names; {COUNT_SHAPE}",
                        next.tok.describe()
                    ),
                );
            }
        } else {
            loop {
                let token = self.peek().clone();
                let Tok::Ident(name) = &token.tok else {
                    let what = if robots.is_empty() {
                        "a robot name or `all`"
                    } else {
                        "a robot name"
                    };
                    return self.error(
                        token.column,
                        format!(
                            "expected {what} in `count(`, found {}; known robots: {}; {COUNT_SHAPE}",
                            token.tok.describe(),
                            list(&self.vocabulary.robots)
                        ),
                    );
                };
                robots.push(self.robot(name, token.column)?);
                self.bump();
                let next = self.peek().clone();
                match next.tok {
                    Tok::Comma => {
                        self.bump();
                    }
                    Tok::In => break,
                    other => {
                        return self.error(
                            next.column,
                            format!(
                                "expected `,` or `in` after robot `{name}` in `count(`, found \
                                 {}; {COUNT_SHAPE}",
                                other.describe()
                            ),
                        )
                    }
                }
            }
        }
        Ok(robots)
    }

    /// The bound K after a count's comparison `cmp`, not yet consumed.
    fn count_bound(&mut self, cmp: Cmp) -> Result<usize, LtlError> {
        let bound_token = self.peek().clone();
        let bound = match &bound_token.tok {
            Tok::Number(text) if text.chars().all(|c| c.is_ascii_digit()) => {
                match text.parse::<usize>() {
                    Ok(bound) => bound,
                    Err(_) => {
                        return self.error(
                            bound_token.column,
                            format!("count bound `{text}` is too large; use a smaller integer"),
                        )
                    }
                }
            }
            Tok::Number(text) => {
                return self.error(
                    bound_token.column,
                    format!(
                        "count bound `{text}` is not a non-negative integer; write a whole \
                         number such as 2"
                    ),
                )
            }
            other => {
                return self.error(
                    bound_token.column,
                    format!(
                        "expected a non-negative integer bound after `{}`, found {}; {COUNT_SHAPE}",
                        cmp.symbol(),
                        other.describe()
                    ),
                )
            }
        };
        Ok(bound)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::Cmp;

    fn vocabulary() -> Vocabulary {
        Vocabulary {
            robots: vec!["r1".into(), "r2".into(), "r3".into()],
            regions: vec!["a".into(), "b".into(), "goal".into()],
            obstacles: vec!["o1".into()],
            propositions: vec![(
                "home".into(),
                Formula::Atom(Atom::In {
                    robot: 0,
                    area: AreaRef::Region(0),
                }),
            )],
        }
    }

    fn p(text: &str) -> Formula {
        parse(text, &vocabulary()).unwrap_or_else(|e| panic!("`{text}`: {e}"))
    }

    fn err(text: &str) -> LtlError {
        match parse(text, &vocabulary()) {
            Ok(f) => panic!("`{text}` parsed as {f:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn atom_kinds() {
        assert_eq!(
            p("r2 in o1"),
            Formula::Atom(Atom::In {
                robot: 1,
                area: AreaRef::Obstacle(0)
            })
        );
        assert_eq!(
            p("count(r3, r1, r3 in b) != 0"),
            Formula::Atom(Atom::Count {
                robots: vec![0, 2],
                area: AreaRef::Region(1),
                cmp: Cmp::Ne,
                bound: 0
            })
        );
        assert_eq!(p("home"), p("r1 in a"));
    }

    #[test]
    fn grouping() {
        assert_eq!(p("(((home)))"), p("home"));
        assert_eq!(
            p("r1 in a -> r2 in a -> r3 in a"),
            p("r1 in a -> (r2 in a -> r3 in a)")
        );
        assert_eq!(
            p("r1 in a U r2 in a R r3 in a"),
            p("r1 in a U (r2 in a R r3 in a)")
        );
        assert_eq!(
            p("r1 in a | r2 in a | r3 in a"),
            p("(r1 in a | r2 in a) | r3 in a")
        );
    }

    #[test]
    fn depth_limit_is_an_error_not_a_crash() {
        let deep = format!("{}home{}", "(".repeat(1000), ")".repeat(1000));
        let e = err(&deep);
        assert!(e.message.contains("nested too deeply"), "{}", e.message);
        let nots = format!("{}home", "!".repeat(1000));
        assert!(err(&nots).message.contains("nested too deeply"));
        let chain = vec!["home"; 1000].join(" U ");
        assert!(err(&chain).message.contains("nested too deeply"));
        let fine = format!("{}home{}", "(".repeat(50), ")".repeat(50));
        assert_eq!(p(&fine), p("home"));
        let long_and = vec!["home"; 1000].join(" & ");
        p(&long_and);
    }
}
