//! A window's guards cut down to a certificate: the Farkas ray's support,
//! the shortest infeasible run of guards ranked by weight, and the deletion
//! filter that makes a set irreducible; and, for a team, the robots that
//! carry the ray.

use super::infeasible::infeasible_on;
use crate::search::convex::guards::guards_among;
use crate::search::convex::{ConvexStats, Guard};
use crate::world::World;

/// The fractions of a Farkas ray's largest weight above which a guard is
/// taken to carry the ray, tried in turn until one's support is confirmed.
pub(super) const SUPPORT_THRESHOLDS: [f64; 2] = [1e-2, 1e-4];

/// The largest of a Farkas ray's weights (one per guard of `set`, in its
/// order), when there is one per guard and some guard carries weight; a
/// failed solve's empty ray has none, and then no guard can be picked by it.
pub(super) fn largest_weight(set: &[usize], weights: &[f64]) -> Option<f64> {
    let max = weights.iter().cloned().fold(0.0, f64::max);
    (weights.len() == set.len() && max > 0.0).then_some(max)
}

/// Cuts `set`, infeasible with Farkas weights `weights` (in its order),
/// down to a certificate under `still_infeasible`, keeping `keep`.
///
/// In a world of one robot, the shortest infeasible run of its guards
/// ranked by weight ([`ranked_support`]), with no deletion filter: most
/// of the filter's programs would only confirm that a guard is needed,
/// and without it the search takes fewer programs in all, if sometimes
/// more iterations. In a team, the Farkas support and a deletion filter,
/// so that the set is irreducible: a team's certificates are renamed for
/// every like robot, and there the smallest pays for its programs.
pub(super) fn shrink(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    weights: &[f64],
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    if world.robots.len() == 1 {
        return ranked_support(set, weights, keep, still_infeasible);
    }
    let support = farkas_support(set, weights, keep, &mut still_infeasible);
    deletion_filter(guards, support, keep, still_infeasible)
}

/// The guards of `set` that carry Farkas weight (`weights` in `set`'s
/// order), at the first of two thresholds whose support `still_infeasible`
/// confirms; `set` itself when neither is smaller and confirmed. `keep`
/// stays in the support whatever its weight. One program per threshold
/// tried, against one per guard for the deletion filter that follows.
fn farkas_support(
    set: &[usize],
    weights: &[f64],
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    let Some(max) = largest_weight(set, weights) else {
        return set.to_vec();
    };
    for threshold in SUPPORT_THRESHOLDS {
        let support: Vec<usize> = set
            .iter()
            .zip(weights)
            .filter(|(&g, &w)| w >= threshold * max || Some(g) == keep)
            .map(|(&g, _)| g)
            .collect();
        if support.len() < set.len() && !support.is_empty() && still_infeasible(&support) {
            return support;
        }
    }
    set.to_vec()
}

/// The shortest run of `set`'s guards, heaviest Farkas weight first
/// (`weights` in `set`'s order, `keep` first whatever its weight), that
/// `still_infeasible` confirms, sorted; `set` itself when there are no
/// weights. The run starts as long as the guards with at least 1 % of the
/// largest weight and doubles until it is infeasible (the whole set is
/// known to be), then is bisected: runs grow, so infeasibility grows with
/// them. When those heavy guards are infeasible, the run one shorter is
/// tried first: the heavy guards are most often the run, and then two
/// programs settle it instead of a bisection's log₂ n. A guard of an interior-point ray
/// can carry little weight and still be needed, so where one threshold's
/// support is feasible the next threshold's is often most of the set; the
/// run finds the few guards in about log₂ n programs, where a deletion
/// filter over that support takes one per guard.
pub(super) fn ranked_support(
    set: &[usize],
    weights: &[f64],
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    let Some(max) = largest_weight(set, weights) else {
        return set.to_vec();
    };
    let weight = |i: usize| {
        if Some(set[i]) == keep {
            f64::INFINITY
        } else {
            weights[i]
        }
    };
    let mut order: Vec<usize> = (0..set.len()).collect();
    order.sort_by(|&a, &b| weight(b).total_cmp(&weight(a)));
    let run = |n: usize| -> Vec<usize> {
        let mut run: Vec<usize> = order[..n].iter().map(|&i| set[i]).collect();
        run.sort_unstable();
        run
    };
    let heavy = order
        .iter()
        .filter(|&&i| weight(i) >= SUPPORT_THRESHOLDS[0] * max)
        .count();
    // The run of `infeasible` guards is infeasible, that of `feasible` is
    // not (or is empty).
    let (mut feasible, mut infeasible) = (0, set.len());
    let mut n = heavy.max(1);
    while n < infeasible {
        if still_infeasible(&run(n)) {
            infeasible = n;
        } else {
            feasible = n;
            n *= 2;
        }
    }
    // Most often the heavy guards are the run: one program confirms that
    // none of them can go, where the bisection would take log₂ of their
    // number.
    if infeasible == heavy && feasible + 1 < infeasible {
        if still_infeasible(&run(infeasible - 1)) {
            infeasible -= 1;
        } else {
            feasible = infeasible - 1;
        }
    }
    while feasible + 1 < infeasible {
        let mid = (feasible + infeasible) / 2;
        if still_infeasible(&run(mid)) {
            infeasible = mid;
        } else {
            feasible = mid;
        }
    }
    run(infeasible)
}

/// The deletion filter: drops each guard of `set` whose removal keeps
/// `still_infeasible` true, latest steps first (early constraints are
/// usually the cause), never `keep` nor the last guard; the result, sorted,
/// is irreducible under the test.
pub(super) fn deletion_filter(
    guards: &[Guard],
    mut set: Vec<usize>,
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    set.sort_by_key(|&g| std::cmp::Reverse(guards[g].time()));
    let mut i = 0;
    while i < set.len() && set.len() > 1 {
        if Some(set[i]) == keep {
            i += 1;
            continue;
        }
        let mut trial = set.clone();
        trial.remove(i);
        if still_infeasible(&trial) {
            set = trial;
        } else {
            i += 1;
        }
    }
    set.sort_unstable();
    set
}

/// The robots that carry the Farkas ray of an infeasible program over
/// `robots` (the guards `set`, indices into `guards`, with their Farkas
/// `weights` in `set`'s order; steps 0..=`horizon` from the plan's start),
/// with their guards among `set`: the robots of the guards weighing at
/// least 1 % of the largest (else 0.01 %, the thresholds of a
/// certificate's Farkas support), at the first threshold whose robots are
/// fewer, at least three, and infeasible on their own program. `None`
/// when there are none (pairs are tried on their own before). One program
/// per threshold tried.
pub fn farkas_robots(
    world: &World,
    horizon: usize,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    weights: &[f64],
    stats: &mut ConvexStats,
) -> Option<(Vec<usize>, Vec<usize>)> {
    let max = weights.iter().cloned().fold(0.0, f64::max);
    if robots.len() <= 3 || weights.len() != set.len() || max <= 0.0 {
        return None;
    }
    for threshold in SUPPORT_THRESHOLDS {
        let mut carrying: Vec<usize> = vec![];
        for (&g, &w) in set.iter().zip(weights) {
            if w < threshold * max {
                continue;
            }
            match guards[g] {
                Guard::Separation { a, b, .. } => carrying.extend([a, b]),
                Guard::InCell { robot, .. }
                | Guard::InHull { robot, .. }
                | Guard::Bound { robot, .. }
                | Guard::Passage { robot, .. } => carrying.push(robot),
                // A loop closure holds every robot: it names none in particular.
                Guard::LoopClosure { .. } => {}
            }
        }
        carrying.sort_unstable();
        carrying.dedup();
        if carrying.len() < 3 || carrying.len() >= robots.len() {
            continue;
        }
        let theirs: Vec<usize> = guards_among(guards, &carrying)
            .into_iter()
            .filter(|g| set.contains(g))
            .collect();
        if infeasible_on(world, guards, &theirs, &carrying, horizon, stats) {
            return Some((theirs, carrying));
        }
    }
    None
}
