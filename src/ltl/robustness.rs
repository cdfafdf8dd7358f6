//! The quantitative (robustness) semantics of LTL on lassos: the Boolean
//! semantics of [`super::semantics`] with `min` for "and" and `max` for
//! "or", evaluated on the same negation normal form and the same fixpoints.
//!
//! Atoms get a real score from the caller (in metres for the executed runs,
//! see `crate::robustness`); `!` on an atom negates its score, `&` and `|`
//! take the minimum and the maximum, `X` reads the successor, and `U` and `R`
//! are the least and greatest fixpoints of their expansion laws in the
//! (max, min) lattice, reached by the same two backward passes as the
//! Boolean ones (the argument of `semantics::fixpoint` holds in any
//! distributive lattice). Without a loop the bounded semantics is kept: past
//! the last position every formula scores `-top` (nothing holds there).
//!
//! `true` scores `top` and `false` `-top`: the caller's bound on every atom's
//! score, so that the result stays finite (JSON has no infinity) while
//! `true` and `false` still act as the neutral elements of `min` and `max`.
//!
//! **Sign and truth.** When every atom score is non-zero with the sign of the
//! atom's truth value (positive exactly when it holds), the result is
//! non-zero with the sign of [`super::holds_on_lasso`]'s answer: `min`,
//! `max` and negation commute with taking signs, and both evaluations run the
//! same passes. The caller makes the scores so (see `crate::robustness`).

use super::semantics::{fixpoint, nnf, Nnf};
use super::{Atom, Formula};

/// The robustness of `formula` at every position of the lasso with positions
/// `0..len` whose last position is followed by `loop_start` (when there is a
/// loop); index 0 is the value of the whole word.
///
/// `score(t, a)` is atom `a`'s score at position `t`, within `[-top, top]`;
/// it is called for `t < len` only. `top > 0` is the score of `true`.
///
/// # Panics
///
/// If `len == 0` or `loop_start` is not below `len`.
pub fn robustness_on_lasso(
    formula: &Formula,
    len: usize,
    loop_start: Option<usize>,
    top: f64,
    score: &mut dyn FnMut(usize, &Atom) -> f64,
) -> Vec<f64> {
    assert!(
        len >= 1,
        "robustness_on_lasso: a word has at least one position"
    );
    if let Some(k) = loop_start {
        assert!(
            k < len,
            "robustness_on_lasso: loop start {k} is not a position of a word of length {len}"
        );
    }
    let mut word = Scores {
        len,
        loop_start,
        top,
        score,
    };
    word.eval(&nnf(formula, false))
}

struct Scores<'a> {
    len: usize,
    loop_start: Option<usize>,
    top: f64,
    score: &'a mut dyn FnMut(usize, &Atom) -> f64,
}

impl Scores<'_> {
    /// The score of `f` at every position.
    fn eval(&mut self, f: &Nnf) -> Vec<f64> {
        let len = self.len;
        let top = self.top;
        match f {
            Nnf::Const(value) => vec![if *value { top } else { -top }; len],
            Nnf::Atom(a, positive) => (0..len)
                .map(|t| {
                    let s = (self.score)(t, a);
                    if *positive {
                        s
                    } else {
                        -s
                    }
                })
                .collect(),
            Nnf::And(a, b) => {
                let a = self.eval(a);
                let b = self.eval(b);
                a.iter().zip(&b).map(|(x, y)| x.min(*y)).collect()
            }
            Nnf::Or(a, b) => {
                let a = self.eval(a);
                let b = self.eval(b);
                a.iter().zip(&b).map(|(x, y)| x.max(*y)).collect()
            }
            Nnf::Next(a) => {
                let a = self.eval(a);
                let after_end = self.loop_start.map_or(-top, |k| a[k]);
                (0..len)
                    .map(|t| if t + 1 < len { a[t + 1] } else { after_end })
                    .collect()
            }
            // f U g = g | (f & X (f U g)), least fixpoint.
            Nnf::Until(f, g) => {
                let f = self.eval(f);
                let g = self.eval(g);
                // Past the end nothing holds: the bottom, -top, for U and R alike.
                fixpoint(&f, &g, self.loop_start, -top, -top, |f, g, next| {
                    g.max(f.min(next))
                })
            }
            // f R g = g & (f | X (f R g)), greatest fixpoint.
            Nnf::Release(f, g) => {
                let f = self.eval(f);
                let g = self.eval(g);
                fixpoint(&f, &g, self.loop_start, top, -top, |f, g, next| {
                    g.min(f.max(next))
                })
            }
        }
    }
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

    /// ρ at 0 with `p0` scoring `s[t]` at position t.
    fn rho(f: &Formula, s: &[f64], loop_start: Option<usize>) -> f64 {
        robustness_on_lasso(f, s.len(), loop_start, 100.0, &mut |t, _| s[t])[0]
    }

    #[test]
    fn eventually_always_and_recurrence() {
        let f = Formula::Until(b(Formula::True), b(p(0)));
        let g = Formula::Release(b(Formula::False), b(p(0)));
        let gf = Formula::Release(b(Formula::False), b(f.clone()));
        let s = [-3.0, 2.0, -1.0, 0.5];
        assert_eq!(rho(&f, &s, None), 2.0);
        assert_eq!(rho(&g, &s, Some(1)), -3.0);
        // The loop is positions 2, 3: p recurs with its best score there.
        assert_eq!(rho(&gf, &s, Some(2)), 0.5);
        assert_eq!(rho(&gf, &s, Some(1)), 2.0);
        // Without a loop G cannot be shown: the bottom, -top.
        assert_eq!(rho(&g, &[1.0, 1.0], None), -100.0);
        // F p missed by 1 m without a loop: the best miss, not the bottom.
        assert_eq!(rho(&f, &[-4.0, -1.0], None), -1.0);
    }

    #[test]
    fn next_and_negation() {
        let x = Formula::Next(b(p(0)));
        assert_eq!(rho(&x, &[1.0, -2.0], None), -2.0);
        assert_eq!(rho(&x, &[1.0], None), -100.0);
        assert_eq!(rho(&x, &[1.0], Some(0)), 1.0);
        let nx = Formula::Not(b(x));
        assert_eq!(rho(&nx, &[1.0, -2.0], None), 2.0);
        assert_eq!(rho(&nx, &[1.0], None), -100.0);
    }

    #[test]
    fn until_needs_its_left_side_until_the_right_one() {
        // (p0 U p1): p1 at 2 with score 3; p0 before it at least 0.5.
        let f = Formula::Until(b(p(0)), b(p(1)));
        let s0 = [1.0, 0.5, -9.0];
        let s1 = [-2.0, -1.0, 3.0];
        let r = robustness_on_lasso(&f, 3, None, 100.0, &mut |t, a| match a {
            Atom::In {
                area: AreaRef::Region(0),
                ..
            } => s0[t],
            _ => s1[t],
        });
        assert_eq!(r, vec![0.5, 0.5, 3.0]);
    }
}
