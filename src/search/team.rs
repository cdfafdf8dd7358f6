//! A team's proposal: each robot alone first, then the separation
//! directions their own solutions suggest, chains of separations the cells
//! cannot hold, pairs and chains of robots, and the whole team's program,
//! with the separation repair (`repair.rs`) before a failure is learnt.
//!
//! Most failing proposals fail on one robot or a few, so the small programs
//! come first: a certificate found on them is smaller, and the team's
//! program, the largest, is often not needed.

use super::convex::{self, ConvexStats, Guard, LpOutcome};
use super::state::{build_plan, solve_team, verified, Search};
use super::PlanError;
use crate::plan::Plan;
use crate::world::World;
use std::collections::HashMap;

/// What a team's programs found feasible at the current horizon, so that
/// a program that recurs is not solved again.
pub(super) struct Known {
    /// Each robot's own guards already found feasible at this horizon,
    /// with the solution: consecutive proposals often change another
    /// robot's cells or only the separations, and the program is the same.
    alone: HashMap<(usize, Vec<Guard>), convex::Trajectory>,
    /// The same for sets of robots with the separations between them
    /// (pairs and chains): their programs recur as often.
    together: FeasibleSets,
}

impl Known {
    /// Nothing known: a new horizon.
    pub(super) fn new() -> Self {
        Known {
            alone: HashMap::new(),
            together: FeasibleSets::new(),
        }
    }
}

impl Search<'_, '_> {
    /// A team's proposal `guard_lits` at horizon `l`: the plan when the
    /// team's program (after repair) is feasible and the plan passes the
    /// re-check, `None` when something was learnt from it.
    pub(super) fn plan_team(
        &mut self,
        l: usize,
        mut guard_lits: Vec<(varisat::Lit, Guard)>,
        known: &mut Known,
    ) -> Result<Option<Plan>, PlanError> {
        let world = self.world;
        let mut guards: Vec<Guard> = guard_lits.iter().map(|&(_, g)| g).collect();
        let Some((alone, own_guards)) = self.robots_alone(l, &guard_lits, &guards, known) else {
            return Ok(None);
        };
        self.with_own_directions(l, &mut guard_lits, &mut guards, &alone)?;
        // Separation chains the cells cannot hold, found by arithmetic:
        // learnt all at once, and the team's program is not needed.
        if world.robots.len() > 2 {
            let chains =
                crate::search::chains::infeasible_chains(world, self.enc.inner_boxes(), l, &guards);
            if !chains.is_empty() {
                for set in chains {
                    self.learn_geometric(l, &guards, set);
                }
                return Ok(None);
            }
        }
        // At dwell > 1 pairs and chains come before the team's program
        // (there their order takes nothing from its Farkas ray, and no
        // repair needs it): most failing proposals fail on a few
        // robots, and then the team's program, the largest, is not
        // needed. At dwell 1 the ray orders the pairs (see
        // `FewerRobots::pair_in_conflict`), so the team's program comes
        // first.
        let few_first = world.planner.dwell > 1 && world.robots.len() > 2;
        if few_first {
            let own = still_own(&guards, &alone, &own_guards);
            let few = FewerRobots {
                world,
                l,
                guards: &guards,
                alone: &own,
                convex: &mut self.convex,
                known: &mut known.together,
            }
            .in_conflict(None);
            if let Some((set, robots)) = few {
                self.learn(l, &guard_lits, &guards, set, robots, None);
                return Ok(None);
            }
        }
        let outcome_team = solve_team(world, l, &guards, &mut self.convex);
        let outcome_team = self.repair(l, &mut guard_lits, &mut guards, outcome_team)?;
        match outcome_team {
            LpOutcome::Feasible(traj) => {
                let cells = self.enc.cells_in_model(&guard_lits, l);
                let loop_start = convex::loop_closure(&guards).map(|(_, k)| k);
                let plan = build_plan(world, loop_start, traj, cells);
                return verified(world, l, plan).map(Some);
            }
            LpOutcome::Infeasible { .. } | LpOutcome::Failed(_) => {
                // Pairs before learning from the whole team: a conflict
                // between two robots is found on a program half the
                // size or less. At dwell 1 the pairs the team's Farkas
                // ray weighs most are tried first (see
                // `FewerRobots::pair_in_conflict`); beyond, they were
                // tried above.
                let weights = match &outcome_team {
                    LpOutcome::Infeasible { weights } if world.planner.dwell == 1 => {
                        Some(weights.as_slice())
                    }
                    _ => None,
                };
                let few = if few_first {
                    None
                } else {
                    let own = still_own(&guards, &alone, &own_guards);
                    FewerRobots {
                        world,
                        l,
                        guards: &guards,
                        alone: &own,
                        convex: &mut self.convex,
                        known: &mut known.together,
                    }
                    .in_conflict(weights)
                };
                // The team's ray is for the whole proposal only.
                let (set, robots, weights) = match few {
                    Some((set, robots)) => (set, robots, None),
                    None => {
                        let weights = match &outcome_team {
                            LpOutcome::Infeasible { weights } => Some(weights.as_slice()),
                            _ => None,
                        };
                        let all: Vec<usize> = (0..world.robots.len()).collect();
                        ((0..guards.len()).collect(), all, weights)
                    }
                };
                self.learn(l, &guard_lits, &guards, set, robots, weights);
            }
        }
        Ok(None)
    }

    /// Each robot alone on its own part of the proposal (its cells,
    /// passages and loop, not its separations): small programs, and one
    /// certificate per robot that cannot follow its part. The robots'
    /// solutions and the guards each was found for, or `None` when
    /// something was learnt (every robot is still tried, so that each
    /// robot that fails gives its certificate).
    fn robots_alone(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
        guards: &[Guard],
        known: &mut Known,
    ) -> Option<OwnSolutions> {
        let world = self.world;
        let mut blocked = false;
        let mut alone: Vec<Option<convex::Trajectory>> = vec![None; world.robots.len()];
        // The guards each robot's own solution was found for.
        let mut own_guards: Vec<Vec<Guard>> = vec![vec![]; world.robots.len()];
        for (i, solution) in alone.iter_mut().enumerate() {
            let own = own_guard_indices(guards, i);
            let chosen: Vec<Guard> = own.iter().map(|&g| guards[g]).collect();
            own_guards[i].clone_from(&chosen);
            // A pattern learnt on another robot of this proposal may
            // hold for this one too (a like robot, a symmetric cell).
            let own_lits: Vec<varisat::Lit> = own.iter().map(|&g| guard_lits[g].0).collect();
            if self.enc.blocked_within(&own_lits) {
                blocked = true;
                continue;
            }
            let key = (i, chosen);
            if let Some(traj) = known.alone.get(&key) {
                *solution = Some(traj.clone());
                continue;
            }
            // This robot's recent lasso's ends moved onto its part
            // of the proposal ([`Search::learnt_by_analogy`]).
            if self.learnt_by_analogy(l, guard_lits, &own) {
                blocked = true;
                continue;
            }
            let query = convex::Query {
                horizon: l,
                robots: &[i],
                guards: &key.1,
                objective: false,
                free_start: false,
            };
            match convex::solve(world, &query, &mut self.convex) {
                LpOutcome::Feasible(traj) => {
                    known.alone.insert(key, traj.clone());
                    *solution = Some(traj);
                }
                outcome => {
                    let weights = match &outcome {
                        LpOutcome::Infeasible { weights } => Some(weights.as_slice()),
                        _ => None,
                    };
                    self.learn(l, guard_lits, guards, own, vec![i], weights);
                    blocked = true;
                }
            }
        }
        if blocked {
            return None;
        }
        Some((alone, own_guards))
    }
}

/// Each robot's solution of its own part of a proposal (see
/// [`Search::robots_alone`]), and the guards it was found for.
type OwnSolutions = (Vec<Option<convex::Trajectory>>, Vec<Vec<Guard>>);

/// Sets of robots with their guards, own and between them, whose
/// program was found feasible at the current horizon.
pub(super) type FeasibleSets = std::collections::HashSet<(Vec<usize>, Vec<Guard>)>;

/// The robots' own solutions (`alone`, found for `own_guards`) where they
/// still hold: a robot's own solution holds where its own guards in
/// `guards` are those it was found for (the hints and repairs change
/// separations, but the model is a new one).
fn still_own<'a>(
    guards: &[Guard],
    alone: &'a [Option<convex::Trajectory>],
    own_guards: &[Vec<Guard>],
) -> Vec<Option<&'a convex::Trajectory>> {
    (0..alone.len())
        .map(|i| {
            let own: Vec<Guard> = own_guard_indices(guards, i)
                .iter()
                .map(|&g| guards[g])
                .collect();
            alone[i].as_ref().filter(|_| own == own_guards[i])
        })
        .collect()
}

/// The checks of a failing team proposal over fewer robots than the team
/// (a pair, the robots of a separation chain): the proposal, the robots'
/// own solutions, and the sets already found feasible at its horizon.
pub(super) struct FewerRobots<'a, 'c> {
    pub(super) world: &'a World,
    /// The horizon.
    pub(super) l: usize,
    /// The proposal's guards.
    pub(super) guards: &'a [Guard],
    /// The robots' own solutions where they still hold ([`still_own`]).
    pub(super) alone: &'a [Option<&'a convex::Trajectory>],
    pub(super) convex: &'c mut ConvexStats,
    pub(super) known: &'c mut FeasibleSets,
}

impl FewerRobots<'_, '_> {
    /// The guards (indices) and robots of fewer robots than the team that
    /// cannot keep their part of the proposal together: a pair (see
    /// [`Self::pair_in_conflict`]; `weights`, the team program's Farkas
    /// ray, orders them), else the robots of one of the proposal's longest
    /// separation chains.
    fn in_conflict(&mut self, weights: Option<&[f64]>) -> Option<(Vec<usize>, Vec<usize>)> {
        if let Some(pair) = self.pair_in_conflict(weights) {
            return Some(pair);
        }
        // No pair: the robots of the proposal's longest separation chains,
        // before the whole team.
        crate::search::chains::chain_robot_sets(self.world, self.l, self.guards)
            .into_iter()
            .take(CHAIN_SETS_TRIED)
            .find_map(|robots| self.infeasible_together(&robots))
    }

    /// The guards (indices) and robots of the first pair of robots whose own
    /// guards and mutual separations are infeasible together, if any. The
    /// pairs are tried in index order, or with the team program's Farkas
    /// weights (per guard) heaviest first by their separations' largest
    /// weight. The weights are given at dwell 1 only, where that order pays;
    /// beyond, index order is faster.
    fn pair_in_conflict(&mut self, weights: Option<&[f64]>) -> Option<(Vec<usize>, Vec<usize>)> {
        let n = self.world.robots.len();
        if n == 2 {
            return None;
        }
        // The pairs with a separation between them, in index order, each with
        // its separations' largest weight.
        let mut heaviest: std::collections::BTreeMap<(usize, usize), f64> = Default::default();
        for (g, guard) in self.guards.iter().enumerate() {
            if let Guard::Separation { a, b, .. } = *guard {
                let w = weights.and_then(|w| w.get(g).copied()).unwrap_or(0.0);
                let m = heaviest.entry((a, b)).or_insert(w);
                *m = m.max(w);
            }
        }
        let mut pairs: Vec<(usize, usize, f64)> =
            heaviest.into_iter().map(|((a, b), w)| (a, b, w)).collect();
        // Heaviest first; the sort is stable, so without weights the order is
        // (0, 1), (0, 2), …
        pairs.sort_by(|x, y| y.2.total_cmp(&x.2));
        for (a, b, _) in pairs {
            if let Some(found) = self.infeasible_together(&[a, b]) {
                return Some(found);
            }
        }
        None
    }

    /// The guards (indices) and robots of `robots`, if their guards are
    /// infeasible on their own (a program over those robots only). No program
    /// is solved when the robots' own solutions of this proposal (`self.alone`)
    /// keep every separation between them ([`convex::separations_kept`]): they
    /// are a feasible point, and the search is the same with fewer programs.
    /// Nor is one solved when the same robots with the same guards were
    /// found feasible before at this horizon (`self.known`, where a feasible
    /// answer is kept); that one changes which recent solutions answer later
    /// programs, and with them the search.
    ///
    /// At dwell > 1 the answer is narrowed to the robots that carry the
    /// program's Farkas ray, when they are fewer and confirmed
    /// ([`convex::farkas_robots`]): the certificate is then taken apart on
    /// programs over those robots only. A chain's robot set is often the
    /// larger part of the team while its certificate names three to five. At
    /// dwell 1 the narrowed certificates steered the search into more
    /// iterations, so it is not narrowed there.
    pub(super) fn infeasible_together(
        &mut self,
        robots: &[usize],
    ) -> Option<(Vec<usize>, Vec<usize>)> {
        let (world, l, guards) = (self.world, self.l, self.guards);
        if convex::separations_kept(world, guards, robots, self.alone) {
            return None;
        }
        let set = convex::guards_among(guards, robots);
        let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
        let key = (robots.to_vec(), chosen);
        if self.known.contains(&key) {
            return None;
        }
        let query = convex::Query {
            horizon: l,
            robots,
            guards: &key.1,
            objective: false,
            free_start: false,
        };
        match convex::solve(world, &query, self.convex) {
            LpOutcome::Feasible(_) => {
                self.known.insert(key);
                None
            }
            LpOutcome::Infeasible { weights } if world.planner.dwell > 1 => Some(
                convex::farkas_robots(world, l, guards, &set, robots, &weights, self.convex)
                    .unwrap_or((set, robots.to_vec())),
            ),
            _ => Some((set, robots.to_vec())),
        }
    }
}

/// The guards (indices) that constrain robot `i` alone: its cells,
/// passages and the loop closure, not its separations.
fn own_guard_indices(guards: &[Guard], i: usize) -> Vec<usize> {
    (0..guards.len())
        .filter(|&g| !matches!(guards[g], Guard::Separation { .. }) && guards[g].involves(i))
        .collect()
}

/// How many of a failed team proposal's longest separation chains
/// ([`crate::search::chains::chain_robot_sets`]) are tried as the robots in
/// conflict, when no pair is: each costs one program over its robots, and
/// the longest are the likeliest. Not tuned.
const CHAIN_SETS_TRIED: usize = 4;
