//! The search: SMC.Solve and the horizon search (paper Algorithm 1), behind
//! [`plan`], with its options ([`PlanOptions`]), its answer ([`Solved`],
//! [`Outcome`]) and what it did ([`Stats`], [`HorizonProgress`],
//! [`Learnt`]).
//!
//! For each horizon L the SAT solver proposes a region plan from the
//! incremental encoding of the world and ψ ([`encode`]); the convex program
//! of its true guard literals ([`convex`]) is solved; if it is infeasible, a
//! certificate ([`convex::certificate`]) becomes a blocking clause and the
//! SAT solver is asked again, keeping what it learnt. UNSAT at L moves on to
//! L + 1 in the same instance (`horizon.rs`). Proposals whose lasso closes
//! on the last step (the robots hold still at the end) are asked for first,
//! while there are any at the horizon.
//!
//! Before a step's literals are used, each robot's earliest arrival in each
//! cell is tested alone (one small LP per cell and step until it is
//! reached): every "robot i cannot be in cell j at step t" found this way is
//! a sound one-literal certificate, learnt up front instead of one SMC
//! iteration each, and the same for the separation directions of pairs in
//! the first steps (`reach.rs`).
//!
//! A lone robot's proposal is solved first with the steps ψ does not need
//! relaxed to their cells' hulls ([`relax`]; `lone.rs`). A team's is checked
//! on small programs first (`team.rs`): each robot alone, then, with the
//! separation directions the robots' own solutions suggest, pairs and the
//! team. Before the team's program, the proposal's separations are checked
//! by arithmetic ([`chains`]): chains too long for their cells are learnt
//! with no program solved. When the team fails, its closest trajectory with
//! the separations softened ([`convex::solve_soft_separations`]) suggests
//! other directions for the same cells, for a few rounds at dwell 1
//! (`repair.rs`).
//!
//! Certificates that do not depend on the start state are blocked at every
//! time shift and for every robot of the same dynamics
//! ([`encode::Encoding::add_pattern`], [`symmetry`]), and variants of recent
//! ones are tried before a proposal's own programs ([`analogy`]; `learn.rs`).
//! Every stage works on one search state (`state.rs`).
//!
//! After an unsat (or unknown) answer, [`explain`] says why: a minimal set
//! of ψ's conjuncts with no plan, the regions no robot can enter, and
//! whether that holds at every horizon.

pub mod analogy;
pub mod chains;
pub mod convex;
pub mod encode;
pub mod explain;
pub mod relax;
pub mod symmetry;

mod horizon;
mod learn;
mod lone;
mod reach;
mod repair;
mod state;
mod team;
#[cfg(test)]
mod tests;

pub use explain::{explain, Explanation};
pub use horizon::plan;

use crate::plan::Plan;
use convex::Guard;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How to run the planner; `None` fields take the world's `[planner]` values.
#[derive(Debug, Clone, Default)]
pub struct PlanOptions {
    /// Wall-clock budget; the search answers `unknown` when it runs out.
    pub timeout: Option<Duration>,
    /// When the budget started counting (default: when [`plan`] is
    /// called): the command line gives its own start, so that reading the
    /// world and its cell decomposition count against `--timeout` too.
    pub budget_start: Option<Instant>,
    /// Largest horizon tried.
    pub max_horizon: Option<usize>,
    /// Set from elsewhere (Ctrl-C) to stop the search with `unknown`.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Skip the earliest-arrival cuts (for measuring what they buy).
    pub no_reachability_cuts: bool,
    /// Learn patterns without their images under the world's symmetries
    /// (for measuring what they buy, and for tests).
    pub no_symmetry: bool,
    /// Keep every learnt certificate in [`Solved::learnt`] (for tests and audits).
    pub record_certificates: bool,
    /// Solve every proposal of a lone robot with its cells at every step,
    /// without relaxing those ψ does not need ([`crate::search::relax`]; for
    /// measuring what that buys, and for tests).
    pub no_relax: bool,
}

/// A certificate the search learnt: guards infeasible together.
#[derive(Debug, Clone)]
pub struct Learnt {
    /// The guards, at the steps where they were found.
    pub guards: Vec<Guard>,
    /// Whether it was found infeasible from any start state, and so blocked at every time shift.
    pub shift_invariant: bool,
    /// Whether it was taken apart from a failed proposal; false for one
    /// derived from another certificate and tested alone (a longer loop
    /// through a failed lasso's end), which the SAT solver never proposed.
    pub from_proposal: bool,
    /// Whether it is an earlier certificate with one guard moved to another
    /// step, confirmed on its own program without a certificate's search
    /// ([`crate::search::analogy`]).
    pub by_analogy: bool,
}

/// What the search found.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// A plan, already re-checked.
    Sat(Plan),
    /// No plan up to the horizon limit.
    Unsat,
    /// The search stopped before an answer.
    Unknown {
        /// Why: timeout, interrupt, or numerical trouble.
        reason: String,
    },
}

/// Effort and size figures of one search.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Stats {
    /// The last Boolean horizon tried (the plan's L when sat; the plan has L · dwell samples).
    pub horizon: usize,
    /// Samples per Boolean step ([`crate::world::PlannerConfig::dwell`]).
    pub dwell: usize,
    /// SMC iterations: SAT proposals checked by a convex program.
    pub iterations: usize,
    /// Blocking clauses learnt from certificates.
    pub certificates: usize,
    /// Certificates found infeasible from any start state, blocked at every time shift.
    pub shift_invariant_certificates: usize,
    /// Mean certificate size as a fraction of the true guard literals of its proposal.
    pub mean_certificate_fraction: f64,
    /// Mean number of guard literals in a certificate.
    pub mean_certificate_size: f64,
    /// One-literal cuts from the earliest-arrival tests.
    pub reachability_cuts: usize,
    /// Earlier copies of start-dependent certificates blocked without an LP
    /// (robots that start at rest could wait and meet the certificate).
    pub earlier_copies: usize,
    /// Proposals of a lone robot solved first with the steps ψ does not
    /// need relaxed to their cells' hulls ([`crate::search::relax`]).
    pub relaxed_proposals: usize,
    /// Of those, the ones whose relaxed program was feasible but whose
    /// trajectory made no plan, so the proposal's own program was solved.
    pub relaxed_refused: usize,
    /// Seconds in the SAT solver.
    pub sat_seconds: f64,
    /// Seconds in convex programs (proposals, certificates and cuts).
    pub convex_seconds: f64,
    /// Seconds of the final convex program alone.
    pub final_lp_seconds: f64,
    /// Total wall-clock seconds.
    pub total_seconds: f64,
    /// Number of LP solves.
    pub lp_solves: usize,
    /// Boolean variables in the SAT instance at the end.
    pub boolean_variables: usize,
    /// Clauses in the SAT instance at the end.
    pub clauses: usize,
    /// Real variables of the final convex program (states, inputs, |u| bounds).
    pub real_variables: usize,
    /// One record per horizon tried, in order: the solver's progress, for logs.
    #[serde(skip)]
    pub progress: Vec<HorizonProgress>,
    /// The programs and their seconds by the stage that asked for them.
    pub programs_by_purpose: Vec<convex::ProgramsFor>,
}

/// What the search did at one horizon; logs replay these as progress lines.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonProgress {
    /// The Boolean horizon L.
    pub horizon: usize,
    /// SMC iterations (proposals checked) at this horizon.
    pub iterations: usize,
    /// Certificates learnt at this horizon.
    pub certificates: usize,
    /// Wall-clock seconds since the search started, when this horizon ended.
    pub elapsed_seconds: f64,
    /// How the horizon ended: `"no region plan"`, `"plan found"` or `"stopped"`.
    pub ended: &'static str,
}

/// The answer of [`plan`] with its statistics.
#[derive(Debug, Clone)]
pub struct Solved {
    /// Sat, unsat or unknown.
    pub outcome: Outcome,
    /// Effort figures.
    pub stats: Stats,
    /// The certificates learnt, when [`PlanOptions::record_certificates`] was set.
    pub learnt: Vec<Learnt>,
}

/// Why planning itself failed (as opposed to finding no plan).
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlanError {
    /// The solver produced a plan that failed the independent re-check, or a solver broke: a bug.
    #[error("internal error: {0}")]
    Internal(String),
    /// `expect_sat` on an outcome that is not sat.
    #[error("no plan: {0}")]
    NoPlan(String),
}

impl Solved {
    /// The plan, or an error saying why there is none.
    pub fn expect_sat(self) -> Result<Plan, PlanError> {
        match self.outcome {
            Outcome::Sat(plan) => Ok(plan),
            Outcome::Unsat => Err(PlanError::NoPlan(format!(
                "unsat: no plan up to horizon {}",
                self.stats.horizon
            ))),
            Outcome::Unknown { reason } => Err(PlanError::NoPlan(format!("unknown: {reason}"))),
        }
    }
}
