//! Infeasibility certificates: given a proposal's guards that cannot hold
//! together, a small subset that still cannot, to be learnt as a clause.
//!
//! The Farkas ray clarabel returns for an infeasible LP is dense (an
//! interior-point method), so rows are picked by relative weight, the pick
//! is confirmed by re-solving it alone, and a deletion filter shrinks it to
//! an irreducible set (in a world of one robot, the shortest infeasible run
//! of rows ranked by weight instead; see `shrink`). Before that, the
//! problem is cut down cheaply: each robot alone first (decomposition, by
//! the caller), then the shortest infeasible prefix of time (the dynamics
//! are causal, so later constraints cannot matter to it), then the
//! shortest window ending there.
//!
//! - `infeasible`: whether a set of guards is infeasible, with its Farkas
//!   weights;
//! - `windows`: the searches over time — the shortest infeasible prefix,
//!   window and window start;
//! - `shrink`: a window cut down to a certificate (Farkas support, ranked
//!   run, deletion filter), and the robots that carry a team's ray;
//! - `patterns`: the tests that make a certificate hold at every time
//!   shift or at every later horizon.

mod infeasible;
mod patterns;
mod shrink;
#[cfg(test)]
mod tests;
mod windows;

pub use infeasible::{guards_confirmed_infeasible, guards_infeasible};
pub use patterns::{
    loop_pattern_confirmed, loop_pattern_holds, run_in_steps, shift_invariant_pattern,
    shift_invariant_pattern_confirmed, starts_at_rest, RUN_IN_SAMPLES,
};
pub use shrink::farkas_robots;

use super::{ConvexStats, Guard, LpOutcome, Purpose};
use crate::world::World;
use infeasible::{infeasible_on, solve_set};
use patterns::{free_start_weights, loop_pattern_weights};
use shrink::{deletion_filter, shrink};
use windows::{
    first_heavy_step, greatest_infeasible_start, last_heavy_step, least_infeasible_step,
    shortest_window,
};

/// A certificate: guards infeasible together, small enough to block many plans.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// The guards (indices into the proposal's guards), sorted.
    pub set: Vec<usize>,
    /// When the set was found infeasible from any state reachable after the
    /// run-in: the set shifted to start at step 0, blockable at every time
    /// shift (see [`shift_invariant_pattern`]).
    pub pattern: Option<Vec<Guard>>,
    /// When the set has a loop closure and was found infeasible as the
    /// lasso's end from any state reachable after the run-in: it holds at
    /// every later horizon too (see [`loop_pattern_holds`]).
    pub loop_pattern: bool,
}

/// Given guards `set` (indices into `guards`) that are infeasible together
/// over `robots`, returns a small subset that is still infeasible, found
/// by the shortest infeasible window of time and then `shrink` (the
/// Farkas ray's support and a deletion filter, irreducible; for one robot
/// the ray's shortest infeasible ranked run). (The caller decomposes by
/// robot first: a robot's own guards, over that robot alone.) `None` when
/// no subset could be confirmed infeasible on its own (numerical trouble).
///
/// For one robot, when the set has a loop closure, the lasso's end is first
/// tried from a free start after the run-in (`free_loop_window`). When the
/// run-in is at most half the infeasible prefix, windows are then tried
/// from a free start after the run-in: such a window is a shift-invariant
/// certificate at once, and its programs span the window and the run-in
/// rather than the whole prefix. Only when no window ending at the
/// prefix's last step is infeasible from a free start is the window
/// searched from the plan's own start.
pub fn certificate(
    world: &World,
    guards: &[Guard],
    set: Vec<usize>,
    robots: Vec<usize>,
    weights: Option<&[f64]>,
    stats: &mut ConvexStats,
) -> Option<Certificate> {
    // 2. The shortest infeasible window of steps: first the last step kept
    // (infeasibility grows with it: a longer prefix only adds rows), then the
    // first (it shrinks as earlier guards are dropped), both by bisection.
    let (last, prefix_weights) =
        shortest_infeasible_prefix(world, guards, &set, &robots, weights, stats);
    let prefix = within(guards, &set, 0, last);
    if let Some(found) = free_certificate(world, guards, &prefix, &robots, last, stats) {
        return Some(found);
    }
    let (set, weights) =
        shortest_infeasible_window(world, guards, &set, &robots, last, prefix_weights, stats);
    let set = shrunk_window(world, guards, set, &robots, weights, stats)?;
    let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
    stats.purpose = Purpose::CertificateShiftTest;
    let pattern = shift_invariant_pattern(world, &chosen, stats);
    Some(Certificate {
        set,
        pattern,
        loop_pattern: false,
    })
}

/// The last step a guard of `set` touches (0 for none).
fn horizon_of(guards: &[Guard], set: &[usize]) -> usize {
    set.iter().map(|&g| guards[g].time()).max().unwrap_or(0)
}

/// The guards of `set` at steps `from..=to`.
fn within(guards: &[Guard], set: &[usize], from: usize, to: usize) -> Vec<usize> {
    set.iter()
        .copied()
        .filter(|&g| (from..=to).contains(&guards[g].time()))
        .collect()
}

/// The last step of the shortest infeasible prefix of `set` from the
/// plan's start, with that prefix's Farkas weights when its program was
/// solved (or `weights`, those of the whole set, when it is the whole set).
fn shortest_infeasible_prefix(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    weights: Option<&[f64]>,
    stats: &mut ConvexStats,
) -> (usize, Option<Vec<f64>>) {
    // The Farkas weights of the shortest infeasible prefix, for the guess
    // of the window's first step below.
    let mut prefix_weights: Option<(usize, Vec<f64>)> = weights
        .filter(|w| w.len() == set.len())
        .map(|w| (horizon_of(guards, set), w.to_vec()));
    stats.purpose = Purpose::CertificatePrefix;
    let guess = prefix_weights
        .as_ref()
        .and_then(|(_, w)| last_heavy_step(guards, set, w));
    let gallop = world.robots.len() == 1;
    let last = least_infeasible_step(horizon_of(guards, set), guess, gallop, |n| {
        let p = within(guards, set, 0, n);
        if p.is_empty() {
            return false;
        }
        match solve_set(world, guards, &p, robots, n, stats) {
            LpOutcome::Feasible(_) => false,
            LpOutcome::Infeasible { weights } => {
                prefix_weights = Some((n, weights));
                true
            }
            LpOutcome::Failed(_) => true,
        }
    });
    let prefix_weights = prefix_weights
        .filter(|(n, _)| *n == last)
        .map(|(_, weights)| weights);
    (last, prefix_weights)
}

/// A certificate from a free start after the run-in, for one robot: the
/// lasso's end of `prefix` (the guards up to step `last`, infeasible
/// together), else, where the run-in is short against the prefix, a
/// window ending at `last`. `None` when neither is tried or found.
fn free_certificate(
    world: &World,
    guards: &[Guard],
    prefix: &[usize],
    robots: &[usize],
    last: usize,
    stats: &mut ConvexStats,
) -> Option<Certificate> {
    // A lasso's end that fails from a free start: found on short programs,
    // and it holds at every later horizon. Unlike the windows below this pays
    // at dwell 1 too: a lasso's end is short, however long the run-in.
    stats.purpose = Purpose::CertificateFreeLoop;
    if robots.len() == 1 {
        let found = free_loop_window(world, guards, prefix, robots[0], stats);
        if let Some(found) = found {
            return Some(Certificate {
                set: found,
                pattern: None,
                loop_pattern: true,
            });
        }
    }
    // Free-start windows pay where the run-in is short against the prefix
    // (a dwell of several samples) and for one robot. At dwell 1 the run-in
    // (20 steps) is at least half of nearly every prefix, and where it is
    // not the windows rarely hold from a free start; for pairs they steer
    // the search into more iterations.
    let free_pays = robots.len() == 1 && world.planner.dwell > 1 && 2 * run_in_steps(world) <= last;
    stats.purpose = Purpose::CertificateFreeWindow;
    if free_pays {
        if let Some(found) = free_window(world, guards, prefix, last, stats) {
            return Some(found);
        }
    }
    None
}

/// The shortest infeasible window of `set` that ends at step `last` (the
/// end of its shortest infeasible prefix, whose Farkas weights are
/// `prefix_weights`), with the window's own Farkas weights when its
/// program was solved on the way.
fn shortest_infeasible_window(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    last: usize,
    prefix_weights: Option<Vec<f64>>,
    stats: &mut ConvexStats,
) -> (Vec<usize>, Option<Vec<f64>>) {
    // The window's own program is solved in the bisection when its start is
    // tested; its Farkas weights are kept for step 3 instead of solving it again.
    // The prefix ray's heavy guards start where the shortest window most
    // often does: that start is tried first.
    let prefix = within(guards, set, 0, last);
    let guess = prefix_weights
        .as_deref()
        .and_then(|w| first_heavy_step(guards, &prefix, w));
    let mut window_weights: Option<(Vec<usize>, Vec<f64>)> =
        prefix_weights.map(|weights| (prefix, weights));
    stats.purpose = Purpose::CertificateWindowStart;
    let lo = greatest_infeasible_start(last, guess, |from| {
        let p = within(guards, set, from, last);
        if p.is_empty() {
            return false;
        }
        match solve_set(world, guards, &p, robots, last, stats) {
            LpOutcome::Feasible(_) => false,
            LpOutcome::Infeasible { weights } => {
                // Only a program over exactly the window's steps is reusable.
                if horizon_of(guards, &p) == last {
                    window_weights = Some((p, weights));
                }
                true
            }
            LpOutcome::Failed(_) => true,
        }
    });
    let set = within(guards, set, lo, last);
    let reused = window_weights
        .filter(|(window, _)| *window == set)
        .map(|(_, weights)| weights);
    (set, reused)
}

/// The window `set` cut down to a certificate over `robots` from the
/// plan's start (`reused`: its Farkas weights, when known); `None` when
/// no set on the way was confirmed infeasible on its own.
fn shrunk_window(
    world: &World,
    guards: &[Guard],
    set: Vec<usize>,
    robots: &[usize],
    reused: Option<Vec<f64>>,
    stats: &mut ConvexStats,
) -> Option<Vec<usize>> {
    // 3. Farkas support of the window problem, confirmed by a re-solve.
    stats.purpose = Purpose::CertificateShrink;
    let weights = match reused {
        Some(weights) => Some(weights),
        None => match solve_set(world, guards, &set, robots, horizon_of(guards, &set), stats) {
            LpOutcome::Infeasible { weights } => Some(weights),
            _ => None,
        },
    };
    // Whether the current set has been seen infeasible on its own.
    let mut confirmed = false;
    let set = match weights {
        Some(weights) => {
            confirmed = true;
            shrink(world, guards, &set, &weights, None, |trial| {
                infeasible_on(
                    world,
                    guards,
                    trial,
                    robots,
                    horizon_of(guards, trial),
                    stats,
                )
            })
        }
        // 4. Without weights, the deletion filter alone, which confirms
        // the set when one of its trials is infeasible.
        None => deletion_filter(guards, set, None, |trial| {
            let infeasible = infeasible_on(
                world,
                guards,
                trial,
                robots,
                horizon_of(guards, trial),
                stats,
            );
            confirmed |= infeasible;
            infeasible
        }),
    };
    confirmed.then_some(set)
}

/// The shortest window of `prefix` (guards up to step `last`, infeasible
/// together) that ends at `last` and is infeasible from a free start after
/// the run-in, cut down by `shrink` under the same test; `None` when
/// even the whole prefix needs the plan's own start. Windows grow 1, 2, 4, …
/// steps back from `last`, and the shortest is then bisected: the programs
/// stay as short as the certificate.
fn free_window(
    world: &World,
    guards: &[Guard],
    prefix: &[usize],
    last: usize,
    stats: &mut ConvexStats,
) -> Option<Certificate> {
    if prefix
        .iter()
        .any(|&g| matches!(guards[g], Guard::LoopClosure { .. }))
    {
        return None;
    }
    let window = |steps: usize| -> Vec<usize> {
        let from = (last + 1).saturating_sub(steps);
        prefix
            .iter()
            .copied()
            .filter(|&g| guards[g].time() >= from)
            .collect()
    };
    let free = |set: &[usize], stats: &mut ConvexStats| -> Option<Vec<f64>> {
        if set.is_empty() {
            return None;
        }
        let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
        free_start_weights(world, &chosen, stats)
    };
    let (shortest, weights) = shortest_window(window, last + 1, |w| free(w, stats))?;
    // Cut down under the free-start test.
    let set = shrink(world, guards, &shortest, &weights, None, |w| {
        free(w, stats).is_some()
    });
    let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
    let first = chosen.iter().map(Guard::time).min()?;
    let pattern = chosen.iter().map(|g| g.shifted_back(first)).collect();
    Some(Certificate {
        set,
        pattern: Some(pattern),
        loop_pattern: false,
    })
}

/// The shortest end of the lasso in `set` (guards infeasible together, with
/// a loop closure) that is infeasible from a free start after the run-in,
/// cut down by `shrink` under the same test; `None` when there is
/// none. Windows grow 1, 2, 4, … steps back from the horizon, then the
/// shortest is bisected, as in [`free_window`]: the programs span the
/// window, the loop and the run-in, not the whole horizon. The window must
/// start where the robot's state may be any reachable one: anywhere when it
/// starts at rest (it can wait), else after the run-in.
fn free_loop_window(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robot: usize,
    stats: &mut ConvexStats,
) -> Option<Vec<usize>> {
    let closure = set
        .iter()
        .copied()
        .find(|&g| matches!(guards[g], Guard::LoopClosure { .. }))?;
    let Guard::LoopClosure { horizon, k } = guards[closure] else {
        return None;
    };
    let earliest = if starts_at_rest(world, robot) {
        0
    } else {
        run_in_steps(world)
    };
    // The loop closure reads the state at k - 1: it must lie in the window's range.
    if k - 1 < earliest {
        return None;
    }
    let window = |steps: usize| -> Vec<usize> {
        let from = (horizon + 1).saturating_sub(steps).max(earliest);
        set.iter()
            .copied()
            .filter(|&g| g == closure || guards[g].time() >= from)
            .collect()
    };
    let holds = |w: &[usize], stats: &mut ConvexStats| -> Option<Vec<f64>> {
        let chosen: Vec<Guard> = w.iter().map(|&g| guards[g]).collect();
        loop_pattern_weights(world, &chosen, stats)
    };
    let (shortest, weights) = shortest_window(window, horizon + 1 - earliest, |w| holds(w, stats))?;
    // Cut down under the same test; the loop closure stays (without it
    // this is not a lasso's end).
    Some(shrink(
        world,
        guards,
        &shortest,
        &weights,
        Some(closure),
        |w| holds(w, stats).is_some(),
    ))
}
