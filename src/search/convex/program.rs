//! One program from a [`Query`] to its answer: the rows built for the
//! layout, then solved block by block — each block of variables linked by
//! rows is a program of its own, answered by a recent solution when one
//! satisfies it, else by clarabel — and the Farkas ray of an infeasible
//! block read back as one weight per guard.

use super::block_solver::{independent_blocks, BlockOutcome, BlockProgram};
use super::guards::{planned_separation, Guard};
use super::rows::{base_rows, guard_rows, held_in_place, Layout, Row, Rows, VarKey};
use super::{ConvexStats, LpOutcome, Query, Trajectory};
use crate::world::World;
use std::time::Instant;

/// Builds and solves the LP of a query.
pub fn solve(world: &World, query: &Query, stats: &mut ConvexStats) -> LpOutcome {
    let start = Instant::now();
    let layout = Layout::new(world, query.horizon, query.robots, query.objective);
    let mut rows = Rows::default();
    let held = held_in_place(world, &layout, query.guards);
    base_rows(world, &layout, query.free_start, &held, &mut rows);
    for (g, guard) in query.guards.iter().enumerate() {
        guard_rows(world, &layout, guard, g, &mut rows);
    }
    let reuse = !query.objective;
    let outcome = run_clarabel(world, &layout, &rows, query.guards.len(), stats, reuse);
    let elapsed = start.elapsed();
    stats.count(elapsed);
    if query.objective && matches!(outcome, LpOutcome::Feasible(_)) {
        stats.final_lp_time = elapsed;
    }
    outcome
}

/// The team's trajectory closest to the separations asked for: every guard
/// imposed, except that each separation may fall short by a slack, and the
/// total slack is minimised. Where the slack stays positive the direction
/// asked for is the obstacle; the gaps of this solution suggest better ones.
/// `None` when even the softened program has no answer (the robots' own
/// guards are infeasible, or numerical trouble).
pub fn solve_soft_separations(
    world: &World,
    horizon: usize,
    guards: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Trajectory> {
    let start = Instant::now();
    let robots: Vec<usize> = (0..world.robots.len()).collect();
    let mut layout = Layout::new(world, horizon, &robots, false);
    let mut rows = Rows::default();
    base_rows(world, &layout, false, &[], &mut rows);
    let first_slack = layout.n_vars;
    for (g, guard) in guards.iter().enumerate() {
        match *guard {
            Guard::Separation {
                a,
                b,
                t,
                axis,
                positive,
            } if t <= layout.steps => {
                let slack = layout.n_vars;
                layout.n_vars += 1;
                let sign = if positive { 1.0 } else { -1.0 };
                let first = (t - 1) * layout.dwell;
                let last = (t * layout.dwell + 1).min(layout.horizon);
                for s in first..=last {
                    let terms = vec![
                        (layout.pos(world, a, s, axis), -sign),
                        (layout.pos(world, b, s, axis), sign),
                        (slack, -1.0),
                    ];
                    rows.le(terms, -planned_separation(world), Some(g));
                }
                rows.le(vec![(slack, -1.0)], 0.0, None);
            }
            _ => guard_rows(world, &layout, guard, g, &mut rows),
        }
    }
    layout.slacks = first_slack..layout.n_vars;
    let outcome = run_clarabel(world, &layout, &rows, guards.len(), stats, false);
    stats.count(start.elapsed());
    match outcome {
        LpOutcome::Feasible(traj) => Some(traj),
        _ => None,
    }
}

/// Solves the rows block by block. Every block solved feasible is
/// remembered in `stats`' recent solutions; with `reuse` (a feasibility
/// program, where any feasible point will do), a block that a remembered
/// solution satisfies is not solved.
pub(super) fn run_clarabel(
    world: &World,
    layout: &Layout,
    rows: &Rows,
    n_guards: usize,
    stats: &mut ConvexStats,
    reuse: bool,
) -> LpOutcome {
    let ConvexStats {
        recent, solvers, ..
    } = stats;
    let n = layout.n_vars;
    let mut q = vec![0.0; n];
    if layout.with_objective {
        for &i in &layout.robots {
            for t in 0..layout.horizon {
                for c in 0..world.robots[i].input_dim() {
                    q[layout.s(world, i, t, c)] = 1.0;
                }
            }
        }
    }
    for v in layout.slacks.clone() {
        q[v] = 1.0;
    }
    let all: Vec<&Row> = rows.eq.iter().chain(rows.le.iter()).collect();
    let n_eq = rows.eq.len();
    let mut x = vec![0.0; n];
    // The objective is linear and separable, so each block of variables
    // linked by rows is a program of its own: on axis-aligned cells the x
    // and y axes of every robot fall apart, and an infeasible program is
    // often decided by its first block at a fraction of the cost.
    let blocks = independent_blocks(n, &all);
    // A lone robot's guards are bounds, often several on one side of its
    // position at a step (a cell's and a hull's): kept once, its programs
    // share their rows far more often (see `block_solver`). In a team the
    // repeated rows are separations, and the Farkas ray that orders the
    // pairs and hints moves with them, so they stay.
    let merge_repeats = world.robots.len() == 1;
    for block in blocks {
        // A variable no row constrains, at no cost: any value will do.
        if block.rows.is_empty() && block.vars.iter().all(|&v| q[v] == 0.0) {
            continue;
        }
        let keys: Vec<Option<VarKey>> = block.vars.iter().map(|&v| layout.key(world, v)).collect();
        if reuse {
            if let Some(values) = recent.satisfying(&keys, &block, &all, n_eq) {
                for (v, value) in block.vars.iter().zip(values) {
                    x[*v] = value;
                }
                continue;
            }
        }
        let q_block: Vec<f64> = block.vars.iter().map(|&v| q[v]).collect();
        let local = solvers.solve(&BlockProgram {
            rows: &all,
            n_eq,
            vars: &block.vars,
            block_rows: &block.rows,
            q: &q_block,
            merge_repeats,
        });
        match local {
            BlockOutcome::Solved(values) => {
                let known = keys
                    .iter()
                    .zip(&values)
                    .filter_map(|(k, &x)| Some(((*k)?, x)));
                recent.remember(known.collect());
                for (v, value) in block.vars.iter().zip(values) {
                    x[*v] = value;
                }
            }
            BlockOutcome::Infeasible(z) => {
                let mut weights = vec![0.0; n_guards];
                for (r, z) in z {
                    if let Some(g) = all[r].2 {
                        weights[g] = f64::max(weights[g], z.abs());
                    }
                }
                return LpOutcome::Infeasible { weights };
            }
            BlockOutcome::Failed(e) => return LpOutcome::Failed(e),
        }
    }
    let mut traj = Trajectory {
        states: vec![vec![]; world.robots.len()],
        inputs: vec![vec![]; world.robots.len()],
    };
    for &i in &layout.robots {
        let r = &world.robots[i];
        traj.states[i] = (0..=layout.horizon)
            .map(|t| {
                (0..r.state_dim())
                    .map(|k| x[layout.x(world, i, t, k)])
                    .collect()
            })
            .collect();
        traj.inputs[i] = (0..layout.horizon)
            .map(|t| {
                (0..r.input_dim())
                    .map(|k| x[layout.u(world, i, t, k)])
                    .collect()
            })
            .collect();
    }
    LpOutcome::Feasible(traj)
}
