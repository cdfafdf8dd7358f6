//! Certificates by analogy, for one robot: a lone robot's certificates,
//! and in a team each robot's own lasso's ends.
//!
//! A lone robot's failing proposals often differ from one already refuted
//! in the time of a single guard: the goal entered a step later, the same
//! passage a step sooner. In a trace of Table I k = 7 at dwell 1, 138 of
//! the 415 certificates learnt from proposals were such a variant of one
//! learnt before. So before a proposal's own programs are solved, each
//! recent certificate that the proposal meets in all guards but one is
//! moved onto the proposal: the missing guard is replaced by the
//! proposal's nearest like guard (same robot and cell, hull or passage, at
//! another step; or the proposal's own loop start for a loop closure).
//! That variant is tested on the one program that confirms
//! its kind of certificate ([`Kind`]); when it holds, it is learnt at once,
//! and neither the proposal's programs nor a certificate's search is
//! needed. When it does not, one program is lost (and the variant is not
//! tested again), and the search goes on as before. The answer cannot
//! change: every certificate learnt is confirmed infeasible by its own
//! program, as a searched one is; the search's path does change. It pays
//! because a lone robot's certificates come in families that differ by a
//! shift or a loop start, so one confirmed copy often saves a whole
//! certificate search; loop closures move too, and teams use it for one
//! robot's lasso's ends.

use crate::search::convex::Guard;
use std::collections::{HashMap, HashSet, VecDeque};

/// How a certificate was confirmed, which says how a variant of it is
/// tested and how it is learnt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// A lasso's end infeasible from any state after the run-in: it holds
    /// at every later horizon, its times counted from the horizon.
    LoopEnd,
    /// Infeasible from any state after the run-in, without a loop
    /// closure: it holds at every shift in time.
    AnyShift,
    /// Infeasible from the robot's own start, at its own steps.
    FromStart,
}

/// A certificate remembered as a template, at the horizon it was learnt.
#[derive(Debug, Clone)]
struct Template {
    guards: Vec<Guard>,
    horizon: usize,
    kind: Kind,
}

/// The most recent certificates of a search, as templates for variants.
#[derive(Debug, Default)]
pub struct Analogies {
    templates: VecDeque<Template>,
    /// Variants whose test found them feasible, with the kind tested. A
    /// test depends on these alone, so it is not repeated (a proposal
    /// relaxed and then not, or the next proposal, often meets the same
    /// variant). Kept for the whole search: one per failed test, a few
    /// thousand on the longest Table I rows.
    feasible: HashSet<(Kind, Vec<Guard>)>,
}

/// How many recent certificates are kept as templates: matching is a few
/// hash lookups per guard of each. Programs on Table I k = 2..8 at dwell
/// 1: 28430 with 64 kept, 20963 with 256, 19842 with 1024, 19837 with
/// 4096 (k = 8 learns about 1300 certificates from proposals).
pub const TEMPLATES_KEPT: usize = 1024;

impl Analogies {
    /// Keeps `guards`, a certificate of `kind` learnt at `horizon`, as a
    /// template; the oldest goes when there are more than [`TEMPLATES_KEPT`].
    pub fn remember(&mut self, guards: Vec<Guard>, horizon: usize, kind: Kind) {
        if self.templates.len() == TEMPLATES_KEPT {
            self.templates.pop_front();
        }
        self.templates.push_back(Template {
            guards,
            horizon,
            kind,
        });
    }

    /// Notes that the variant `guards` was tested as `kind` says and found feasible.
    pub fn feasible(&mut self, kind: Kind, guards: Vec<Guard>) {
        self.feasible.insert((kind, guards));
    }

    /// Up to `most` variants of remembered certificates that lie within
    /// `proposal` (a proposal's guards at horizon `l`), most recent
    /// template first: each as indices into `proposal` (sorted) with the
    /// kind its test must confirm. A template is used when the proposal
    /// holds all its guards but one, and that one has a like guard in the
    /// proposal at another step; the nearest such step is taken (the
    /// earlier on a tie), unless that variant was found feasible before.
    /// A loop closure moves to the proposal's loop start.
    pub fn variants(&self, proposal: &[Guard], l: usize, most: usize) -> Vec<(Vec<usize>, Kind)> {
        let index: HashMap<Guard, usize> =
            proposal.iter().enumerate().map(|(i, &g)| (g, i)).collect();
        let mut found: Vec<(Vec<usize>, Kind)> = vec![];
        for template in self.templates.iter().rev() {
            if found.len() == most {
                break;
            }
            let Some(guards) = at_horizon(template, l) else {
                continue;
            };
            let Some(set) = variant_within(&guards, proposal, &index) else {
                continue;
            };
            let known_feasible = || {
                let guards: Vec<Guard> = set.iter().map(|&i| proposal[i]).collect();
                self.feasible.contains(&(template.kind, guards))
            };
            if !found.iter().any(|(s, _)| *s == set) && !known_feasible() {
                found.push((set, template.kind));
            }
        }
        found
    }
}

/// A template's guards at horizon `l`: a lasso's end moves with the
/// horizon; other certificates keep their steps. `None` when a lasso's end
/// would start before step 0.
fn at_horizon(template: &Template, l: usize) -> Option<Vec<Guard>> {
    if template.kind != Kind::LoopEnd || template.horizon == l {
        return Some(template.guards.clone());
    }
    let by = l as isize - template.horizon as isize;
    template
        .guards
        .iter()
        .map(|g| g.shifted_with_loop(by))
        .collect()
}

/// `guards` with its one guard missing from the proposal moved to the
/// proposal's nearest like guard, as sorted indices into `proposal`
/// (looked up in `index`); `None` unless exactly one guard is missing and
/// it has a like guard that the variant does not already hold.
fn variant_within(
    guards: &[Guard],
    proposal: &[Guard],
    index: &HashMap<Guard, usize>,
) -> Option<Vec<usize>> {
    let mut set = Vec::with_capacity(guards.len());
    let mut missing = None;
    for g in guards {
        match index.get(g) {
            Some(&i) => set.push(i),
            None if missing.is_none() => missing = Some(*g),
            None => return None,
        }
    }
    let missing = missing?;
    let (nearest, _) = proposal
        .iter()
        .enumerate()
        .filter(|&(i, p)| like(p, &missing) && !set.contains(&i))
        .min_by_key(|&(_, p)| (p.time().abs_diff(missing.time()), p.time()))?;
    set.push(nearest);
    set.sort_unstable();
    Some(set)
}

/// Whether two guards are the same constraint at possibly different steps;
/// two loop closures of one horizon are, whatever their loop starts. A
/// failed lasso's end is often proposed again with another loop start:
/// a long horizon's certificates share few guard sets besides their loop
/// closures. Moving the loop start here, only where a proposal meets it,
/// replaces learning several longer loops up front with each failed
/// lasso's end of a lone robot (one program each, most never proposed).
fn like(a: &Guard, b: &Guard) -> bool {
    use Guard::*;
    match (*a, *b) {
        (
            InCell {
                robot: r1,
                cell: c1,
                ..
            },
            InCell {
                robot: r2,
                cell: c2,
                ..
            },
        ) => r1 == r2 && c1 == c2,
        (
            InHull {
                robot: r1,
                hull: h1,
                ..
            },
            InHull {
                robot: r2,
                hull: h2,
                ..
            },
        ) => r1 == r2 && h1 == h2,
        (
            Passage {
                robot: r1,
                from: f1,
                to: t1,
                ..
            },
            Passage {
                robot: r2,
                from: f2,
                to: t2,
                ..
            },
        ) => r1 == r2 && f1 == f2 && t1 == t2,
        (
            Bound {
                robot: r1,
                axis: a1,
                upper: u1,
                at: v1,
                ..
            },
            Bound {
                robot: r2,
                axis: a2,
                upper: u2,
                at: v2,
                ..
            },
        ) => r1 == r2 && a1 == a2 && u1 == u2 && v1 == v2,
        (LoopClosure { horizon: h1, .. }, LoopClosure { horizon: h2, .. }) => h1 == h2,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(t: usize, cell: usize) -> Guard {
        Guard::InCell { robot: 0, t, cell }
    }

    fn closure(horizon: usize) -> Guard {
        Guard::LoopClosure {
            horizon,
            k: horizon,
        }
    }

    #[test]
    fn one_guard_moves_to_the_nearest_like_step() {
        let mut a = Analogies::default();
        a.remember(vec![cell(3, 1), cell(8, 7), closure(10)], 10, Kind::LoopEnd);
        // The goal (cell 7) at steps 5, 6 and 9, not at 8.
        let proposal = [cell(3, 1), cell(5, 7), cell(6, 7), cell(9, 7), closure(10)];
        let found = a.variants(&proposal, 10, 4);
        // Step 9 is nearer to 8 than step 6 is.
        assert_eq!(found, vec![(vec![0, 3, 4], Kind::LoopEnd)]);
    }

    #[test]
    fn two_missing_guards_or_no_like_guard_give_nothing() {
        let mut a = Analogies::default();
        a.remember(vec![cell(3, 1), cell(8, 7)], 10, Kind::FromStart);
        // Both guards are missing.
        assert!(a.variants(&[cell(4, 1), cell(9, 7)], 10, 4).is_empty());
        // Cell 7 is missing and the proposal is never in it.
        assert!(a.variants(&[cell(3, 1), cell(8, 6)], 10, 4).is_empty());
        // Everything is there: the proposal would have been blocked, and
        // no variant is made of it.
        assert!(a.variants(&[cell(3, 1), cell(8, 7)], 10, 4).is_empty());
    }

    #[test]
    fn a_lasso_end_moves_with_the_horizon_and_others_do_not() {
        let mut a = Analogies::default();
        a.remember(vec![cell(8, 7), closure(10)], 10, Kind::LoopEnd);
        a.remember(vec![cell(2, 1), cell(4, 2)], 10, Kind::FromStart);
        // At horizon 12 the lasso's end is cell 7 at step 10 with the
        // closure at 12; the other certificate keeps its steps 2 and 4.
        let proposal = [cell(2, 1), cell(5, 2), cell(11, 7), closure(12)];
        let found = a.variants(&proposal, 12, 4);
        assert_eq!(
            found,
            vec![(vec![0, 1], Kind::FromStart), (vec![2, 3], Kind::LoopEnd)]
        );
        // `most` caps the variants, the most recent template first.
        assert_eq!(
            a.variants(&proposal, 12, 1),
            vec![(vec![0, 1], Kind::FromStart)]
        );
    }

    #[test]
    fn a_loop_closure_moves_to_the_proposals_loop_start() {
        let mut a = Analogies::default();
        a.remember(vec![cell(8, 7), closure(10)], 10, Kind::LoopEnd);
        let late_loop = Guard::LoopClosure { horizon: 10, k: 6 };
        let proposal = [cell(3, 1), cell(8, 7), late_loop];
        assert_eq!(
            a.variants(&proposal, 10, 4),
            vec![(vec![1, 2], Kind::LoopEnd)]
        );
        // At another horizon the template's end moves along first: cell 7
        // at step 10 with the closure at 12, then to the loop start 3.
        let at_12 = [cell(10, 7), Guard::LoopClosure { horizon: 12, k: 3 }];
        assert_eq!(a.variants(&at_12, 12, 4), vec![(vec![0, 1], Kind::LoopEnd)]);
    }

    #[test]
    fn a_variant_found_feasible_is_not_offered_again() {
        let mut a = Analogies::default();
        a.remember(vec![cell(3, 1), cell(8, 7)], 10, Kind::FromStart);
        let proposal = [cell(3, 1), cell(9, 7)];
        assert_eq!(a.variants(&proposal, 10, 4).len(), 1);
        // Found feasible as another kind, it is still offered.
        a.feasible(Kind::LoopEnd, vec![cell(3, 1), cell(9, 7)]);
        assert_eq!(a.variants(&proposal, 10, 4).len(), 1);
        a.feasible(Kind::FromStart, vec![cell(3, 1), cell(9, 7)]);
        assert!(a.variants(&proposal, 10, 4).is_empty());
    }

    #[test]
    fn only_the_most_recent_templates_are_kept() {
        let mut a = Analogies::default();
        // Template c: cell c at steps 0 and 5.
        for c in 0..=TEMPLATES_KEPT {
            a.remember(vec![cell(0, c), cell(5, c)], 10, Kind::FromStart);
        }
        // The first template (c = 0) is gone, the second is kept.
        assert!(a.variants(&[cell(0, 0), cell(6, 0)], 10, 4).is_empty());
        assert_eq!(a.variants(&[cell(0, 1), cell(6, 1)], 10, 4).len(), 1);
    }
}
