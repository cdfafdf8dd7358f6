//! Direct LTL semantics on lassos, written independently of the SAT encoding
//! in [`crate::search::encode`]: the referee that plans are checked against.
//!
//! The formula is first put into negation normal form (negations on atoms
//! only). Each subformula is then evaluated, bottom-up, into its truth value
//! at every position of the word:
//!
//! - with a loop, the word is the infinite ultimately periodic word
//!   `w_0 … w_{k-1} (w_k … w_{len-1})^ω` and the semantics is the standard
//!   one; `U` is the least and `R` the greatest fixpoint of its expansion law
//!   over the positions, reached by two backward passes (see `fixpoint`);
//! - without a loop, the bounded semantics of Biere, Heljanko, Junttila,
//!   Latvala and Schuppan ("Linear encodings of bounded LTL model checking",
//!   LMCS 2006) on the negation normal form: past the last position nothing
//!   holds, so `X f` fails at the last position, `f U g` needs its `g` within
//!   the word, and `f R g` needs its `f` within the word (`G` is never
//!   established without a loop). A formula that holds this way holds on every
//!   infinite extension of the word.
//!
//! The cost is O(|formula| · len) atom evaluations and steps.

use super::{Atom, Formula};

/// A formula in negation normal form, borrowing the original atoms (shared
/// with the quantitative semantics in [`super::robustness`]).
pub(super) enum Nnf<'f> {
    Const(bool),
    /// An atom, and whether it appears positively.
    Atom(&'f Atom, bool),
    And(Box<Nnf<'f>>, Box<Nnf<'f>>),
    Or(Box<Nnf<'f>>, Box<Nnf<'f>>),
    Next(Box<Nnf<'f>>),
    Until(Box<Nnf<'f>>, Box<Nnf<'f>>),
    Release(Box<Nnf<'f>>, Box<Nnf<'f>>),
}

/// Negation normal form of `formula` (negated when `negate`): ¬X a = X ¬a,
/// ¬(a U b) = ¬a R ¬b, ¬(a R b) = ¬a U ¬b, De Morgan for `&` and `|`.
pub(super) fn nnf(formula: &Formula, negate: bool) -> Nnf<'_> {
    fn both<'f>(a: &'f Formula, b: &'f Formula, negate: bool) -> (Box<Nnf<'f>>, Box<Nnf<'f>>) {
        (Box::new(nnf(a, negate)), Box::new(nnf(b, negate)))
    }
    match formula {
        Formula::True => Nnf::Const(!negate),
        Formula::False => Nnf::Const(negate),
        Formula::Atom(atom) => Nnf::Atom(atom, !negate),
        Formula::Not(f) => nnf(f, !negate),
        Formula::Next(f) => Nnf::Next(Box::new(nnf(f, negate))),
        Formula::And(a, b) => {
            let (a, b) = both(a, b, negate);
            if negate {
                Nnf::Or(a, b)
            } else {
                Nnf::And(a, b)
            }
        }
        Formula::Or(a, b) => {
            let (a, b) = both(a, b, negate);
            if negate {
                Nnf::And(a, b)
            } else {
                Nnf::Or(a, b)
            }
        }
        Formula::Until(a, b) => {
            let (a, b) = both(a, b, negate);
            if negate {
                Nnf::Release(a, b)
            } else {
                Nnf::Until(a, b)
            }
        }
        Formula::Release(a, b) => {
            let (a, b) = both(a, b, negate);
            if negate {
                Nnf::Until(a, b)
            } else {
                Nnf::Release(a, b)
            }
        }
    }
}

/// Whether `formula` holds at position 0 of the word with positions
/// `0..len` and successor `t+1`, except that the successor of `len-1` is
/// `loop_start` when there is a loop. Without a loop, the bounded
/// (pessimistic) semantics of Biere et al. is used: the formula must hold on
/// every infinite extension.
///
/// `atom(t, a)` is the truth of atom `a` at position `t` (it is called for
/// `t < len` only, at most once per atom occurrence and position).
///
/// # Panics
///
/// If `len == 0` or `loop_start` is not below `len`.
pub fn holds_on_lasso(
    formula: &Formula,
    len: usize,
    loop_start: Option<usize>,
    atom: &mut dyn FnMut(usize, &Atom) -> bool,
) -> bool {
    holds_for_every_completion(formula, len, loop_start, &mut |t, a| Some(atom(t, a)))
}

/// Whether `formula` holds on every word that agrees with `atom` where it
/// is `Some` and takes any truth value where it is `None` (unknown), as
/// [`holds_on_lasso`] otherwise. Decided conservatively by evaluating with
/// every unknown atom occurrence false in its polarity: the negation normal
/// form is monotone in its literals, so what holds so holds for every
/// completion. The planner uses it to find the steps whose cells the
/// mission does not care about (see `crate::search::relax`).
///
/// # Panics
///
/// If `len == 0` or `loop_start` is not below `len`.
pub fn holds_for_every_completion(
    formula: &Formula,
    len: usize,
    loop_start: Option<usize>,
    atom: &mut dyn FnMut(usize, &Atom) -> Option<bool>,
) -> bool {
    assert!(len >= 1, "holds_on_lasso: a word has at least one position");
    if let Some(k) = loop_start {
        assert!(
            k < len,
            "holds_on_lasso: loop start {k} is not a position of a word of length {len}"
        );
    }
    let mut word = Word {
        len,
        loop_start,
        atom,
    };
    word.eval(&nnf(formula, false))[0]
}

struct Word<'a> {
    len: usize,
    loop_start: Option<usize>,
    atom: &'a mut dyn FnMut(usize, &Atom) -> Option<bool>,
}

impl Word<'_> {
    /// The truth of `f` at every position.
    fn eval(&mut self, f: &Nnf) -> Vec<bool> {
        let len = self.len;
        match f {
            Nnf::Const(value) => vec![*value; len],
            Nnf::Atom(a, positive) => (0..len)
                .map(|t| (self.atom)(t, a).is_some_and(|v| v == *positive))
                .collect(),
            Nnf::And(a, b) => {
                let a = self.eval(a);
                let b = self.eval(b);
                a.iter().zip(&b).map(|(x, y)| *x && *y).collect()
            }
            Nnf::Or(a, b) => {
                let a = self.eval(a);
                let b = self.eval(b);
                a.iter().zip(&b).map(|(x, y)| *x || *y).collect()
            }
            Nnf::Next(a) => {
                let a = self.eval(a);
                // Past the end without a loop nothing holds (bounded semantics).
                let after_end = self.loop_start.is_some_and(|k| a[k]);
                (0..len)
                    .map(|t| if t + 1 < len { a[t + 1] } else { after_end })
                    .collect()
            }
            // f U g = g | (f & X (f U g)), least fixpoint.
            Nnf::Until(f, g) => {
                let f = self.eval(f);
                let g = self.eval(g);
                fixpoint(&f, &g, self.loop_start, false, false, |f, g, next| {
                    g || (f && next)
                })
            }
            // f R g = g & (f | X (f R g)), greatest fixpoint.
            Nnf::Release(f, g) => {
                let f = self.eval(f);
                let g = self.eval(g);
                fixpoint(&f, &g, self.loop_start, true, false, |f, g, next| {
                    g && (f || next)
                })
            }
        }
    }
}

/// Solves `v[t] = step(f[t], g[t], v[succ(t)])` over the positions, for
/// truth values and for robustness scores alike (`ltl::robustness`).
///
/// Without a loop the value past the end is `past_end` (`false`: bounded
/// semantics) and one backward pass is exact. With a loop at `k`, the values start at
/// `start` (`false` for the least fixpoint of `U`, `true` for the greatest of
/// `R`) and two backward passes reach the fixpoint: the first pass is exact at
/// `k` already, because from `k` the word visits every loop position in
/// `k..len` before it wraps, so the first occurrence that decides `U` or `R`
/// at `k` lies within `k..len` and is seen without wrapping (the guess
/// `start` at the wrap only matters when there is no such occurrence, and
/// then it is the right answer); the second pass then starts from the exact
/// value at `k` and is exact everywhere.
pub(super) fn fixpoint<T: Copy>(
    f: &[T],
    g: &[T],
    loop_start: Option<usize>,
    start: T,
    past_end: T,
    step: impl Fn(T, T, T) -> T,
) -> Vec<T> {
    let len = f.len();
    let mut v = vec![start; len];
    let passes = if loop_start.is_some() { 2 } else { 1 };
    for _ in 0..passes {
        for t in (0..len).rev() {
            let next = if t + 1 < len {
                v[t + 1]
            } else {
                loop_start.map_or(past_end, |k| v[k])
            };
            v[t] = step(f[t], g[t], next);
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::AreaRef;

    fn p(i: usize) -> Formula {
        Formula::Atom(Atom::In {
            robot: 0,
            area: AreaRef::Region(i),
        })
    }

    fn b(f: Formula) -> Box<Formula> {
        Box::new(f)
    }

    /// Holds on the word where `p0` is true exactly at the positions in `on`.
    fn holds(f: &Formula, on: &[usize], len: usize, loop_start: Option<usize>) -> bool {
        holds_on_lasso(f, len, loop_start, &mut |t, a| match a {
            Atom::In {
                area: AreaRef::Region(0),
                ..
            } => on.contains(&t),
            _ => false,
        })
    }

    #[test]
    fn eventually_and_always() {
        let f = Formula::Until(b(Formula::True), b(p(0)));
        let g = Formula::Release(b(Formula::False), b(p(0)));
        assert!(holds(&f, &[2], 3, None));
        assert!(!holds(&f, &[], 3, None));
        // Reached only inside the loop, after wrapping from the end.
        // G F p: p recurs in the loop (seen after wrapping from the end), or
        // only in the prefix.
        let gf = Formula::Release(b(Formula::False), b(f.clone()));
        assert!(holds(&gf, &[1], 3, Some(1)));
        assert!(holds(&gf, &[2], 3, Some(0)));
        assert!(!holds(&gf, &[0], 3, Some(1)));
        assert!(!holds(&gf, &[2], 3, None));
        assert!(!holds(&g, &[0, 1, 2], 3, None), "G needs a loop");
        assert!(holds(&g, &[0, 1, 2], 3, Some(2)));
        assert!(!holds(&g, &[0, 1], 3, Some(2)));
    }

    #[test]
    fn next_at_the_end() {
        let f = Formula::Next(b(p(0)));
        assert!(!holds(&f, &[0], 1, None));
        assert!(holds(&f, &[0], 1, Some(0)));
        let nf = Formula::Not(b(f));
        assert!(
            !holds(&nf, &[], 1, None),
            "neither X p nor !X p without loop"
        );
    }

    #[test]
    #[should_panic(expected = "loop start")]
    fn loop_start_out_of_range() {
        holds(&Formula::True, &[], 2, Some(2));
    }
}
