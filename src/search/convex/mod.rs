//! The convex side of SMC (paper §IV-B): for a horizon L and a set of true
//! guard literals, the linear program over the robots' states and inputs, its
//! solution by clarabel, and — when it is infeasible — a small infeasibility
//! certificate (a subset of the guards whose constraints cannot hold together).
//!
//! The unguarded part is the same for every proposal: dynamics, the initial
//! state and the state and input bounds (IV.1). Each [`Guard`] adds rows:
//! a robot inside a cell (IV.2), a loop closure x_L = x_{k−1} (IV.2), one
//! separating half-plane between two robots (IV.3, kept one sample beyond
//! its step and with [`SEPARATION_SLACK`] beyond ε), or a passage between two
//! cells (not in the paper: it keeps the motion between two samples inside
//! the cells, so that executed plans do not cut obstacle corners).
//!
//! The files follow a program's way through the module:
//! - `guards`: the guard vocabulary ([`Guard`]) and what a guard means in
//!   the world's geometry (separations, passage strips, axis bounds);
//! - `rows`: a program's variable layout and the rows of the dynamics,
//!   the bounds and each guard;
//! - `program`: [`solve`], which builds a [`Query`]'s rows and solves
//!   them block by block;
//! - `block_solver`: the program split into independent blocks, and one
//!   block solved by clarabel, reusing a solver set up for the same rows;
//! - `recent`: recent blocks' solutions, which answer a feasibility block
//!   without solving it;
//! - `certificates`: the search for a small infeasible subset of a
//!   proposal's guards, and the tests that make one hold at every time
//!   shift or every later horizon;
//! - `purpose`: the search stage each program is solved for, for the
//!   statistics.

mod block_solver;
mod certificates;
mod guards;
mod program;
mod purpose;
mod recent;
mod rows;
#[cfg(test)]
mod tests;

pub use certificates::{
    certificate, farkas_robots, guards_confirmed_infeasible, guards_infeasible,
    loop_pattern_confirmed, loop_pattern_holds, run_in_steps, shift_invariant_pattern,
    shift_invariant_pattern_confirmed, starts_at_rest, Certificate, RUN_IN_SAMPLES,
};
pub use guards::{
    bounds_of, guards_among, loop_closure, metres_of, nanometres, planned_separation, Guard,
    SEPARATION_SLACK,
};
pub use program::{solve, solve_soft_separations};
pub use purpose::{ProgramsFor, Purpose};
pub use rows::separations_kept;

use block_solver::SolverCache;
use recent::RecentSolutions;
use std::time::Duration;

/// A solved trajectory: per robot, states x_0..x_T and inputs u_0..u_{T−1},
/// with T = L · dwell samples.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// `states[i][t]` is robot i's state at step t.
    pub states: Vec<Vec<Vec<f64>>>,
    /// `inputs[i][t]` is robot i's input over step t.
    pub inputs: Vec<Vec<Vec<f64>>>,
}

/// What one LP solve said.
#[derive(Debug, Clone)]
pub enum LpOutcome {
    /// Feasible, with the solution (for the robots asked about; others empty).
    Feasible(Trajectory),
    /// Infeasible; `weights[g]` is the Farkas weight of guard g (largest |z| over its rows).
    Infeasible {
        /// Per-guard weight, same order as the guards passed in.
        weights: Vec<f64>,
    },
    /// The solver gave no usable answer (numerical trouble); treated as infeasible
    /// by the caller only after confirmation.
    Failed(String),
}

/// One LP to solve: which robots, over which steps, with which guards.
#[derive(Debug, Clone, Copy)]
pub struct Query<'a> {
    /// Steps 0..=horizon; rows of guards beyond it are skipped.
    pub horizon: usize,
    /// The robots whose variables are in the program; guards of other robots are skipped.
    pub robots: &'a [usize],
    /// The guards whose constraints are imposed.
    pub guards: &'a [Guard],
    /// Minimise Σ‖u‖₁ (the paper's control effort) instead of deciding feasibility.
    pub objective: bool,
    /// Leave x_0 free within the bounds instead of fixing it to the start state:
    /// infeasible then means infeasible from any state, at any time shift.
    pub free_start: bool,
}

/// Counters for the convex side, for the solver statistics, and the recent
/// solutions that spare programs (keep one per search).
#[derive(Debug, Default)]
pub struct ConvexStats {
    /// Number of LP solves.
    pub solves: usize,
    /// Time spent in them.
    pub time: Duration,
    /// Time of the last feasible solve with objective (the final plan's LP).
    pub final_lp_time: Duration,
    /// The stage the next programs are solved for; set by the caller.
    pub purpose: Purpose,
    /// Programs and seconds per purpose, in the order first met.
    pub by_purpose: Vec<ProgramsFor>,
    /// Solutions of recent blocks, tried on a block before it is solved (see [`RecentSolutions`]).
    recent: RecentSolutions,
    /// Clarabel solvers set up for recent blocks' rows (see [`block_solver`]).
    solvers: SolverCache,
}

impl ConvexStats {
    /// Counts one program of `elapsed` under the current purpose.
    fn count(&mut self, elapsed: Duration) {
        self.solves += 1;
        self.time += elapsed;
        let purpose = self.purpose;
        let seconds = elapsed.as_secs_f64();
        match self.by_purpose.iter_mut().find(|p| p.purpose == purpose) {
            Some(p) => {
                p.programs += 1;
                p.seconds += seconds;
            }
            None => self.by_purpose.push(ProgramsFor {
                purpose,
                programs: 1,
                seconds,
            }),
        }
    }
}
