//! The horizon loop (paper Algorithm 1): for each horizon L, the
//! earliest-arrival cuts of its new step (`reach.rs`), then proposals from
//! the SAT solver, each checked on convex programs until one makes a plan
//! or the SAT solver has none left at L; then L + 1, in the same
//! incremental instance.
//!
//! A lone robot's proposals and a team's are checked differently
//! (`lone.rs`, `team.rs`); both learn what they refute (`learn.rs`), so
//! each proposal is asked for under everything learnt before it.

use super::convex::{Guard, Purpose};
use super::encode::SeparationHints;
use super::reach::ReachabilityCuts;
use super::state::{real_variables, Search};
use super::team::Known;
use super::{Outcome, PlanError, PlanOptions, Solved};
use crate::plan::Plan;
use crate::world::World;
use std::time::Instant;

/// Finds a plan for `world` by SMC (Algorithm 1), re-checks it, and returns it
/// with statistics; or says there is none up to the horizon limit.
pub fn plan(world: &World, options: &PlanOptions) -> Result<Solved, PlanError> {
    let mut search = Search::new(world, options);
    let max_horizon = options.max_horizon.unwrap_or(world.planner.max_horizon);
    let mut cuts = ReachabilityCuts::new(world, !options.no_reachability_cuts);
    let mut outcome = Outcome::Unsat;
    for l in 1..=max_horizon {
        if l > 1 {
            search.record_horizon(l - 1, "no region plan");
        }
        search.stats.horizon = l;
        // Before each horizon's encoding and cuts, so that a budget spent
        // before the search (or on a huge world's encoding) is honoured.
        if let Some(reason) = search.stopped() {
            search.record_horizon(l, "stopped");
            outcome = Outcome::Unknown { reason };
            break;
        }
        search.enc.add_horizon(l);
        search.convex.purpose = Purpose::ReachabilityCut;
        let deadline = search.deadline();
        cuts.extend_to(
            l,
            &mut search.enc,
            &mut search.convex,
            &mut search.stats,
            deadline,
        );
        // Clauses added before a proposal hold in it: only those learnt on
        // it are looked for in it.
        search.enc.clear_blocked();
        if let Some(ended) = search.at_horizon(l)? {
            outcome = ended;
            break;
        }
    }
    Ok(search.finish(outcome))
}

impl Search<'_, '_> {
    /// The proposals at horizon `l`, each checked until one makes a plan
    /// (sat) or the search must stop (unknown); `None` when the SAT solver
    /// has no region plan left at `l`.
    fn at_horizon(&mut self, l: usize) -> Result<Option<Outcome>, PlanError> {
        let world = self.world;
        let mut known = Known::new();
        // Shortest loop first: while the SAT solver can close the lasso on
        // its last step (the robots hold still, or circle within one step),
        // it is asked for such a plan, which the dynamics meet far more often
        // than a long cycle through several cells. Only the order of
        // proposals changes, not the answer.
        let mut short_loop = self
            .enc
            .guard_literal(&Guard::LoopClosure { horizon: l, k: l });
        loop {
            if let Some(reason) = self.stopped() {
                self.record_horizon(l, "stopped");
                return Ok(Some(Outcome::Unknown { reason }));
            }
            let Some(guard_lits) = self.propose(l, &mut short_loop)? else {
                return Ok(None);
            };
            if let Some(plan) = self.check_proposal(l, guard_lits, &mut known)? {
                self.stats.real_variables = real_variables(world, l * world.planner.dwell);
                self.record_horizon(l, "plan found");
                return Ok(Some(Outcome::Sat(plan)));
            }
        }
    }

    /// The SAT solver's next proposal at horizon `l`: one whose lasso
    /// closes on the last step while `short_loop` is set and there is one
    /// (then it is cleared), else any; `None` when there is none.
    fn propose(
        &mut self,
        l: usize,
        short_loop: &mut Option<varisat::Lit>,
    ) -> Result<Option<Vec<(varisat::Lit, Guard)>>, PlanError> {
        let t0 = Instant::now();
        let mut proposal = None;
        if let Some(lit) = *short_loop {
            proposal = self
                .enc
                .solve(l, &[lit], &SeparationHints::new())
                .map_err(PlanError::Internal)?;
            if proposal.is_none() {
                *short_loop = None;
            }
        }
        if proposal.is_none() {
            proposal = self
                .enc
                .solve(l, &[], &SeparationHints::new())
                .map_err(PlanError::Internal)?;
        }
        self.sat_time += t0.elapsed();
        Ok(proposal)
    }

    /// One SMC iteration on the proposal `guard_lits`: the re-checked plan
    /// when its program is feasible, `None` when something was learnt
    /// from it.
    fn check_proposal(
        &mut self,
        l: usize,
        guard_lits: Vec<(varisat::Lit, Guard)>,
        known: &mut Known,
    ) -> Result<Option<Plan>, PlanError> {
        self.stats.iterations += 1;
        self.enc.clear_blocked();
        self.convex.purpose = Purpose::Team;
        if self.world.robots.len() == 1 {
            return self.plan_alone(l, &guard_lits);
        }
        self.plan_team(l, guard_lits, known)
    }
}
