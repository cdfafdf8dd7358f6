//! Whether a set of guards is infeasible on its own, with the Farkas
//! weights that say which guards carry the infeasibility: the one test
//! every step of a certificate's search repeats.

use crate::search::convex::{solve, ConvexStats, Guard, LpOutcome, Query};
use crate::world::World;

/// Whether these guards are infeasible together, over the robots they involve
/// and the steps they reach; with `free_start`, from any start state. This is
/// how a certificate is confirmed on its own.
pub fn guards_infeasible(
    world: &World,
    chosen: &[Guard],
    free_start: bool,
    stats: &mut ConvexStats,
) -> bool {
    infeasible_weights(world, chosen, free_start, stats).is_some()
}

/// [`guards_infeasible`] from the robots' own start, counting numerical
/// trouble as feasible: for a certificate learnt on this test alone.
pub fn guards_confirmed_infeasible(
    world: &World,
    chosen: &[Guard],
    stats: &mut ConvexStats,
) -> bool {
    infeasible_weights(world, chosen, false, stats).is_some_and(|w| !w.is_empty())
}

/// The robots whose programs are solved to test `chosen`: those a guard
/// other than a loop closure involves (all robots when only loop closures
/// are chosen). A robot held only by a loop closure is uncoupled from the
/// others, and can rest wherever it is when it starts at rest or free; left
/// out, its program could only make the whole feasible when it is not, never
/// the reverse, so an infeasibility found on the rest stays true.
/// (Certificates about one robot's lasso end are then one robot's programs,
/// however many robots the world has.)
fn robots_constrained(world: &World, chosen: &[Guard]) -> Vec<usize> {
    let held = |i: usize| {
        chosen
            .iter()
            .any(|g| !matches!(g, Guard::LoopClosure { .. }) && g.involves(i))
    };
    let robots: Vec<usize> = (0..world.robots.len()).filter(|&i| held(i)).collect();
    if robots.is_empty() {
        (0..world.robots.len())
            .filter(|&i| chosen.iter().any(|g| g.involves(i)))
            .collect()
    } else {
        robots
    }
}

/// [`guards_infeasible`] with the evidence: `None` when feasible (or when no
/// robot is involved), else the Farkas weight of each guard in `chosen`
/// (empty when the solver failed, which counts as infeasible).
pub(super) fn infeasible_weights(
    world: &World,
    chosen: &[Guard],
    free_start: bool,
    stats: &mut ConvexStats,
) -> Option<Vec<f64>> {
    let horizon = chosen.iter().map(Guard::time).max().unwrap_or(0);
    let robots = robots_constrained(world, chosen);
    if robots.is_empty() {
        return None;
    }
    let query = Query {
        horizon,
        robots: &robots,
        guards: chosen,
        objective: false,
        free_start,
    };
    match solve(world, &query, stats) {
        LpOutcome::Feasible(_) => None,
        LpOutcome::Infeasible { weights } => Some(weights),
        LpOutcome::Failed(_) => Some(vec![]),
    }
}

/// The program of the guards in `set` (Farkas weights in its order) for
/// `robots` over steps 0..=`horizon`, from the plan's start.
pub(super) fn solve_set(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    horizon: usize,
    stats: &mut ConvexStats,
) -> LpOutcome {
    let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
    let query = Query {
        horizon,
        robots,
        guards: &chosen,
        objective: false,
        free_start: false,
    };
    solve(world, &query, stats)
}

/// Whether the guards in `set` are infeasible for `robots` over steps 0..=`horizon`.
pub(super) fn infeasible_on(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    horizon: usize,
    stats: &mut ConvexStats,
) -> bool {
    !matches!(
        solve_set(world, guards, set, robots, horizon, stats),
        LpOutcome::Feasible(_)
    )
}
