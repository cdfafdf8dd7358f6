//! The tests' own LTL evaluator on lassos: the oracle that the library's
//! semantics (`smcplan::ltl::holds_on_lasso`), the SAT encoding and the
//! planner's plans are checked against.
//!
//! It shares nothing with `src/ltl/semantics.rs` but the formula type: the
//! library puts the formula into negation normal form and computes fixpoints,
//! while this follows the textbook definitions by recursion on the formula
//! (a polarity instead of an NNF, a bounded search instead of a fixpoint), so
//! that a mistake in one is unlikely to be repeated in the other. Answers are
//! memoised per subformula and position, which keeps plans of a few dozen
//! steps cheap.

use smcplan::ltl::{AreaRef, Atom, Cmp, Formula};
use std::collections::HashMap;

/// An LTL formula over atoms numbered 0, 1, …; `F` and `G` are its own
/// operators so that a test can write a mission as a user would.
#[derive(Debug, Clone)]
pub enum Ltl {
    True,
    False,
    Atom(usize),
    Not(Box<Ltl>),
    And(Box<Ltl>, Box<Ltl>),
    Or(Box<Ltl>, Box<Ltl>),
    Next(Box<Ltl>),
    Eventually(Box<Ltl>),
    Always(Box<Ltl>),
    Until(Box<Ltl>, Box<Ltl>),
    Release(Box<Ltl>, Box<Ltl>),
}

impl Ltl {
    /// `f` over a table of its atoms: an atom's number is its place in
    /// `atoms`, where it is added when first seen.
    pub fn from_formula(f: &Formula, atoms: &mut Vec<Atom>) -> Ltl {
        let mut sub = |f: &Formula| Box::new(Ltl::from_formula(f, atoms));
        match f {
            Formula::True => Ltl::True,
            Formula::False => Ltl::False,
            Formula::Atom(a) => {
                let i = atoms.iter().position(|x| x == a).unwrap_or_else(|| {
                    atoms.push(a.clone());
                    atoms.len() - 1
                });
                Ltl::Atom(i)
            }
            Formula::Not(a) => Ltl::Not(sub(a)),
            Formula::And(x, y) => Ltl::And(sub(x), sub(y)),
            Formula::Or(x, y) => Ltl::Or(sub(x), sub(y)),
            Formula::Next(a) => Ltl::Next(sub(a)),
            Formula::Until(x, y) => Ltl::Until(sub(x), sub(y)),
            Formula::Release(x, y) => Ltl::Release(sub(x), sub(y)),
        }
    }
}

/// `n cmp bound`, written out here rather than taken from `Cmp::holds`.
pub fn compare(cmp: Cmp, n: usize, bound: usize) -> bool {
    match cmp {
        Cmp::Ge => n >= bound,
        Cmp::Le => n <= bound,
        Cmp::Eq => n == bound,
        Cmp::Gt => n > bound,
        Cmp::Lt => n < bound,
        Cmp::Ne => n != bound,
    }
}

/// Whether `f` holds at the first position of the word `word[t][i]` (atom
/// `i` at position `t`).
///
/// With `loop_start = Some(k)` the successor of the last position is `k`:
/// the word is `w_0 … w_{k-1} (w_k … w_{len-1})^ω` and the semantics is the
/// standard one. Without, it is the bounded semantics of Biere et al.
/// (pessimistic): nothing holds past the end, so `X` fails at the end, `U`
/// needs its witness in the word and `R` (so `G`) is never established.
pub fn holds(f: &Ltl, word: &[Vec<bool>], loop_start: Option<usize>) -> bool {
    assert!(!word.is_empty(), "a lasso has at least one position");
    if let Some(k) = loop_start {
        assert!(k < word.len(), "loop start {k} past the word");
    }
    let mut eval = Eval {
        word,
        loop_start,
        memo: HashMap::new(),
    };
    match loop_start {
        Some(_) => eval.on_loop(f, 0),
        None => eval.bounded(f, 0, true),
    }
}

/// Whether `formula` holds on a lasso of `len` positions on which
/// `inside(robot, t, area)` says whether `robot` is in `area` at position
/// `t`; the atoms, counts included, are evaluated here.
pub fn formula_holds(
    formula: &Formula,
    len: usize,
    loop_start: Option<usize>,
    inside: impl Fn(usize, usize, AreaRef) -> bool,
) -> bool {
    let mut atoms = vec![];
    let f = Ltl::from_formula(formula, &mut atoms);
    let word: Vec<Vec<bool>> = (0..len)
        .map(|t| {
            atoms
                .iter()
                .map(|a| match a {
                    Atom::In { robot, area } => inside(*robot, t, *area),
                    Atom::Count {
                        robots,
                        area,
                        cmp,
                        bound,
                    } => {
                        let n = robots.iter().filter(|&&r| inside(r, t, *area)).count();
                        compare(*cmp, n, *bound)
                    }
                })
                .collect()
        })
        .collect();
    holds(&f, &word, loop_start)
}

/// One evaluation: the word, its loop and the answers found so far, keyed by
/// the subformula's address (every node of the one formula tree borrowed for
/// the whole evaluation has its own), the position and the polarity.
struct Eval<'w> {
    word: &'w [Vec<bool>],
    loop_start: Option<usize>,
    memo: HashMap<(*const Ltl, usize, bool), bool>,
}

impl Eval<'_> {
    fn len(&self) -> usize {
        self.word.len()
    }

    /// The successor of position `t` on the lasso with a loop.
    fn succ(&self, t: usize) -> usize {
        if t + 1 < self.len() {
            t + 1
        } else {
            self.loop_start
                .expect("a loop: every position has a successor")
        }
    }

    /// Standard LTL semantics on the infinite word, at (the class of)
    /// position `t`. A subformula's truth depends only on the class of a
    /// position, and within `len` steps from `t` the path visits every class
    /// it will ever visit, so the first witness for `U` or `F` (or
    /// counterexample for `R` or `G`), if there is any, lies within `len`
    /// steps.
    fn on_loop(&mut self, f: &Ltl, t: usize) -> bool {
        let key = (f as *const Ltl, t, true);
        if let Some(&known) = self.memo.get(&key) {
            return known;
        }
        let value = match f {
            Ltl::True => true,
            Ltl::False => false,
            Ltl::Atom(i) => self.word[t][*i],
            Ltl::Not(x) => !self.on_loop(x, t),
            Ltl::And(x, y) => self.on_loop(x, t) && self.on_loop(y, t),
            Ltl::Or(x, y) => self.on_loop(x, t) || self.on_loop(y, t),
            Ltl::Next(x) => {
                let next = self.succ(t);
                self.on_loop(x, next)
            }
            Ltl::Eventually(x) => self.ahead(t).iter().any(|&j| self.on_loop(x, j)),
            Ltl::Always(x) => self.ahead(t).iter().all(|&j| self.on_loop(x, j)),
            Ltl::Until(x, y) => {
                let mut verdict = false;
                for j in self.ahead(t) {
                    if self.on_loop(y, j) {
                        verdict = true;
                        break;
                    }
                    if !self.on_loop(x, j) {
                        break;
                    }
                }
                verdict
            }
            Ltl::Release(x, y) => {
                let mut verdict = true;
                for j in self.ahead(t) {
                    if !self.on_loop(y, j) {
                        verdict = false;
                        break;
                    }
                    if self.on_loop(x, j) {
                        break;
                    }
                }
                verdict
            }
        };
        self.memo.insert(key, value);
        value
    }

    /// The `len` positions from `t` on, following the loop.
    fn ahead(&self, t: usize) -> Vec<usize> {
        let mut positions = Vec::with_capacity(self.len());
        let mut j = t;
        for _ in 0..self.len() {
            positions.push(j);
            j = self.succ(j);
        }
        positions
    }

    /// Bounded semantics without a loop (Biere et al.), written on the
    /// formula with a polarity instead of an NNF: `positive == false` means
    /// the negation of `f`, whose NNF swaps `&`/`|`, `U`/`R` and `F`/`G`.
    fn bounded(&mut self, f: &Ltl, t: usize, positive: bool) -> bool {
        let key = (f as *const Ltl, t, positive);
        if let Some(&known) = self.memo.get(&key) {
            return known;
        }
        let len = self.len();
        let value = match f {
            Ltl::True => positive,
            Ltl::False => !positive,
            Ltl::Atom(i) => self.word[t][*i] == positive,
            Ltl::Not(x) => self.bounded(x, t, !positive),
            Ltl::And(x, y) | Ltl::Or(x, y) => {
                let conjunction = matches!(f, Ltl::And(..)) == positive;
                let (x, y) = (self.bounded(x, t, positive), self.bounded(y, t, positive));
                if conjunction {
                    x && y
                } else {
                    x || y
                }
            }
            Ltl::Next(x) => t + 1 < len && self.bounded(x, t + 1, positive),
            // F x = true U x: some j in t..len with x at j. G x = false R x
            // needs `false` somewhere, so it never holds.
            Ltl::Eventually(x) | Ltl::Always(x) => {
                matches!(f, Ltl::Eventually(..)) == positive
                    && (t..len).any(|j| self.bounded(x, j, positive))
            }
            Ltl::Until(x, y) | Ltl::Release(x, y) => {
                if matches!(f, Ltl::Until(..)) == positive {
                    // x U y at t: some j in t..len with y at j, x on t..j.
                    (t..len).any(|j| {
                        self.bounded(y, j, positive) && (t..j).all(|n| self.bounded(x, n, positive))
                    })
                } else {
                    // x R y at t: some j in t..len with x at j, y on t..=j.
                    (t..len).any(|j| {
                        self.bounded(x, j, positive)
                            && (t..=j).all(|n| self.bounded(y, n, positive))
                    })
                }
            }
        };
        self.memo.insert(key, value);
        value
    }
}
