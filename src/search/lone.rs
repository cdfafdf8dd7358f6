//! A lone robot's proposals: solved relaxed first where ψ does not care
//! which cell the robot is in ([`crate::search::relax`]), refuted where it
//! can be on shorter programs (all but the last step, or up to the step at
//! which ψ is decided), and only then on the proposal's own program.
//!
//! A lone robot has no separations, hints or pairs; what it fails on is its
//! own dynamics within its cells, which shorter programs show as well as
//! the whole one.

use super::convex::{self, Guard, LpOutcome, Purpose};
use super::state::{build_plan, solve_team, verified, Search};
use super::PlanError;
use crate::plan::{verify, Plan};
use crate::world::LoopEnd;

impl Search<'_, '_> {
    /// A lone robot's proposal: the plan when its program is feasible,
    /// `None` when a certificate was learnt. At dwell 1 the proposal
    /// relaxed where ψ does not care is solved first ([`crate::search::relax`]);
    /// its trajectory is the plan when its own cells make one, and
    /// otherwise the proposal's own program decides.
    pub(super) fn plan_alone(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
    ) -> Result<Option<Plan>, PlanError> {
        let world = self.world;
        let loop_start = convex::loop_closure(guard_lits.iter().map(|(_, g)| g)).map(|(_, k)| k);
        let proposal = self.enc.cells_in_model(guard_lits, l);
        let relaxed = (world.planner.dwell == 1 && !self.options.no_relax)
            .then(|| crate::search::relax::relax(world, &self.enc, guard_lits, &proposal[0]))
            .flatten();
        if let Some(crate::search::relax::Relaxed {
            guard_lits: relaxed_lits,
            hulls,
        }) = relaxed
        {
            self.stats.relaxed_proposals += 1;
            self.convex.purpose = Purpose::Proposal;
            let relaxed_lits = self.enc.as_bounds(&relaxed_lits);
            if self.refuted_before_the_end(l, &relaxed_lits, &proposal[0], loop_start) {
                return Ok(None);
            }
            let Some(traj) = self.solve_alone(l, &relaxed_lits) else {
                return Ok(None);
            };
            let robot = &world.robots[0];
            let positions: Vec<[f64; 2]> =
                traj.states[0].iter().map(|x| robot.position(x)).collect();
            if let Some(cells) =
                crate::search::relax::plan_cells(world, &proposal[0], &hulls, &positions)
            {
                let plan = build_plan(world, loop_start, traj, vec![cells]);
                if verify(world, &plan).is_ok() {
                    return Ok(Some(plan));
                }
            }
            self.stats.relaxed_refused += 1;
        }
        self.convex.purpose = Purpose::Proposal;
        let guard_lits = &self.enc.as_bounds(guard_lits);
        if self.refuted_before_the_end(l, guard_lits, &proposal[0], loop_start) {
            return Ok(None);
        }
        let Some(traj) = self.solve_alone(l, guard_lits) else {
            return Ok(None);
        };
        let plan = build_plan(world, loop_start, traj, proposal);
        verified(world, l, plan).map(Some)
    }

    /// Under [`LoopEnd::LastStep`], whether the proposal `guard_lits`
    /// (relaxed where it could be; the robot in `cells`) is infeasible
    /// without its cells after the step at which ψ is decided
    /// ([`crate::search::relax::decided_at`]), the loop closure kept. Its
    /// certificate, learnt from that program, then holds whatever the
    /// robot does between ψ's decision and coming to rest. Without it the
    /// certificates often named where the robot wandered after the goal,
    /// one proposal each. With any loop it is not tried: there the
    /// certificates about the lasso's end are learnt as patterns for every
    /// later horizon and for longer loops, which this one is not.
    fn refuted_before_the_end(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
        cells: &[usize],
        loop_start: Option<usize>,
    ) -> bool {
        let world = self.world;
        if world.planner.loop_end != LoopEnd::LastStep {
            return false;
        }
        let Some(decided) =
            loop_start.and_then(|k| crate::search::relax::decided_at(world, cells, k))
        else {
            return false;
        };
        if decided + 1 >= l {
            return false;
        }
        let kept: Vec<(varisat::Lit, Guard)> = guard_lits
            .iter()
            .copied()
            .filter(|(_, g)| matches!(g, Guard::LoopClosure { .. }) || g.time() <= decided)
            .collect();
        self.convex.purpose = Purpose::PsiDecided;
        let refuted = self.solve_alone(l, &kept).is_none();
        self.convex.purpose = Purpose::Proposal;
        refuted
    }

    /// A lone robot's program for `guard_lits`: the trajectory when
    /// feasible, `None` when a certificate was learnt. All but the last
    /// step first: most proposals fail before their last step, and then
    /// the whole proposal's program (the longest) is not needed, the
    /// certificate's search starting from this one: the same certificates
    /// with fewer programs. Before either,
    /// variants of recent certificates are tried on their own programs
    /// ([`Search::learnt_by_analogy`]).
    fn solve_alone(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
    ) -> Option<convex::Trajectory> {
        let world = self.world;
        let all: Vec<usize> = (0..guard_lits.len()).collect();
        if self.learnt_by_analogy(l, guard_lits, &all) {
            return None;
        }
        let guards: Vec<Guard> = guard_lits.iter().map(|&(_, g)| g).collect();
        let robot = vec![0];
        if l > 1 {
            let set: Vec<usize> = (0..guards.len())
                .filter(|&g| guards[g].time() < l)
                .collect();
            let prefix: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
            let query = convex::Query {
                horizon: l - 1,
                robots: &robot,
                guards: &prefix,
                objective: false,
                free_start: false,
            };
            if let LpOutcome::Infeasible { weights } =
                convex::solve(world, &query, &mut self.convex)
            {
                self.learn(l, guard_lits, &guards, set, robot, Some(&weights));
                return None;
            }
        }
        match solve_team(world, l, &guards, &mut self.convex) {
            LpOutcome::Feasible(traj) => Some(traj),
            outcome => {
                let weights = match &outcome {
                    LpOutcome::Infeasible { weights } => Some(weights.as_slice()),
                    _ => None,
                };
                let set = (0..guards.len()).collect();
                self.learn(l, guard_lits, &guards, set, robot, weights);
                None
            }
        }
    }
}
