//! The tests that make a certificate hold beyond the proposal it was found
//! on: infeasible from any state reachable after a run-in, it holds at
//! every time shift (a shift-invariant pattern), or, with a loop closure,
//! for the lasso's end at every later horizon (a loop pattern).

use super::infeasible::infeasible_weights;
use crate::search::convex::{ConvexStats, Guard};
use crate::world::World;

/// Steps of free run-in before a shift-invariant pattern: the pattern's first
/// state must be reachable within the workspace, not any bounded state (a
/// robot cannot be at full speed towards a wall it is touching).
pub const RUN_IN_SAMPLES: usize = 20;

/// The run-in in Boolean steps, for the world's dwell.
pub fn run_in_steps(world: &World) -> usize {
    RUN_IN_SAMPLES.div_ceil(world.planner.dwell)
}

/// Whether robot `i` starts at an equilibrium of its dynamics (A x₀ = x₀),
/// so that any history of staying put leads to its start state.
pub fn starts_at_rest(world: &World, i: usize) -> bool {
    let r = &world.robots[i];
    let ax = &r.a * &r.x0;
    (ax - &r.x0).amax() <= 1e-12
}

/// If the certificate does not depend on the start state — it is infeasible
/// from any state reachable by [`RUN_IN_SAMPLES`] samples inside the workspace —
/// returns it shifted to start at step 0: a pattern that is infeasible at
/// every time shift of at least the run-in (the dynamics are time-invariant),
/// and at every shift when the robots start at rest (A x₀ = x₀, so that
/// staying at x₀ is a valid run-in). Loop closures are not shifted.
pub fn shift_invariant_pattern(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Vec<Guard>> {
    if certificate
        .iter()
        .any(|g| matches!(g, Guard::LoopClosure { .. }))
    {
        return None;
    }
    free_start_weights(world, certificate, stats)?;
    let first = certificate.iter().map(Guard::time).min()?;
    Some(certificate.iter().map(|g| g.shifted_back(first)).collect())
}

/// Whether [`shift_invariant_pattern`] holds, counting numerical trouble
/// as "does not hold": for a certificate learnt on this test alone, with
/// no proposal's program behind it.
pub fn shift_invariant_pattern_confirmed(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> bool {
    let has_loop = certificate
        .iter()
        .any(|g| matches!(g, Guard::LoopClosure { .. }));
    !has_loop && free_start_weights(world, certificate, stats).is_some_and(|w| !w.is_empty())
}

/// The test of [`shift_invariant_pattern`] with its evidence: `None` when
/// the guards (without a loop closure) are feasible from some state reachable
/// after the run-in, else their Farkas weights (see [`infeasible_weights`]).
pub(super) fn free_start_weights(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Vec<f64>> {
    let first = certificate.iter().map(Guard::time).min()?;
    let run_in = run_in_steps(world);
    let with_run_in: Vec<Guard> = certificate
        .iter()
        .map(|g| g.shifted_back(first).shifted_forward(run_in))
        .collect();
    infeasible_weights(world, &with_run_in, true, stats)
}

/// If a certificate with a loop closure is infeasible from any state reachable
/// by [`RUN_IN_SAMPLES`] samples inside the workspace, it holds for the lasso's
/// end at every later horizon: the same cells at the same distances from the
/// end, the same loop length. Returns whether that is so.
pub fn loop_pattern_holds(world: &World, certificate: &[Guard], stats: &mut ConvexStats) -> bool {
    loop_pattern_weights(world, certificate, stats).is_some()
}

/// [`loop_pattern_holds`], counting numerical trouble as "does not hold":
/// for a pattern learnt on this test alone, with no proposal behind it.
pub fn loop_pattern_confirmed(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> bool {
    loop_pattern_weights(world, certificate, stats).is_some_and(|w| !w.is_empty())
}

/// The test of [`loop_pattern_holds`] with its evidence: `None` when it does
/// not hold, else the Farkas weights (see [`infeasible_weights`]).
pub(super) fn loop_pattern_weights(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Vec<f64>> {
    if !certificate
        .iter()
        .any(|g| matches!(g, Guard::LoopClosure { .. }))
    {
        return None;
    }
    // The earliest step whose state the certificate touches.
    let first = certificate
        .iter()
        .map(|g| match *g {
            Guard::LoopClosure { k, .. } => k - 1,
            other => other.time(),
        })
        .min()
        .unwrap_or(0);
    let by = run_in_steps(world) as isize - first as isize;
    let shifted: Option<Vec<Guard>> = certificate
        .iter()
        .map(|g| g.shifted_with_loop(by))
        .collect();
    let pattern = shifted?;
    infeasible_weights(world, &pattern, true, stats)
}
