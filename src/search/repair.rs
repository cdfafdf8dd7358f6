//! Separation directions for a team's proposal: the hints its robots' own
//! solutions (or the team's closest trajectory) give, the SAT solver asked
//! for the same cells with them, and the rounds of repair that ask again
//! when the team's program fails.
//!
//! The SAT solver picks a side for every close pair at every step with no
//! geometry behind it; a trajectory that nearly works shows which way the
//! robots can pass, and asking for those directions keeps the cells while
//! the learnt clauses still have the last word.

use super::convex::{self, Guard, LpOutcome};
use super::encode::{Encoding, SeparationHints};
use super::state::{solve_team, Search};
use super::PlanError;
use crate::world::World;
use std::time::Instant;

impl Search<'_, '_> {
    /// The proposal `guard_lits` (with its `guards`) with the separation
    /// directions where the robots alone (`alone`) already are apart: the
    /// SAT solver is asked for the same cells with those directions; if the
    /// learnt clauses forbid it, the proposal keeps its own choice.
    pub(super) fn with_own_directions(
        &mut self,
        l: usize,
        guard_lits: &mut Vec<(varisat::Lit, Guard)>,
        guards: &mut Vec<Guard>,
        alone: &[Option<convex::Trajectory>],
    ) -> Result<(), PlanError> {
        let world = self.world;
        let alone: Vec<Option<&convex::Trajectory>> = alone.iter().map(Option::as_ref).collect();
        let hints = separation_hints(
            &self.enc,
            guard_lits,
            &alone,
            l,
            world.planner.dwell,
            world.planner.dwell > 1,
        );
        let t0 = Instant::now();
        let hinted = ask_with_hints(&mut self.enc, l, guard_lits, &hints)?;
        self.sat_time += t0.elapsed();
        if let Some(g) = hinted {
            *guard_lits = g;
            *guards = guard_lits.iter().map(|&(_, g)| g).collect();
        }
        Ok(())
    }

    /// Repair before learning: where the team cannot keep the directions
    /// asked for (`outcome_team`, the team's program of `guards`), the
    /// team's closest trajectory (the separations softened) shows which way
    /// the robots can pass; the same cells with those directions are
    /// proposed again, for up to [`repair_rounds`] rounds. The proposal is
    /// replaced by each new one; the answer is the team's program of the
    /// last.
    pub(super) fn repair(
        &mut self,
        l: usize,
        guard_lits: &mut Vec<(varisat::Lit, Guard)>,
        guards: &mut Vec<Guard>,
        mut outcome_team: LpOutcome,
    ) -> Result<LpOutcome, PlanError> {
        let world = self.world;
        let mut rounds = 0;
        while world.robots.len() > 1
            && rounds < repair_rounds(world)
            && !matches!(outcome_team, LpOutcome::Feasible(_))
        {
            rounds += 1;
            let Some(soft) = convex::solve_soft_separations(world, l, guards, &mut self.convex)
            else {
                break;
            };
            let closest: Vec<Option<&convex::Trajectory>> = vec![Some(&soft); world.robots.len()];
            let hints = separation_hints(
                &self.enc,
                guard_lits,
                &closest,
                l,
                world.planner.dwell,
                false,
            );
            let t0 = Instant::now();
            let repaired = ask_with_hints(&mut self.enc, l, guard_lits, &hints)?;
            self.sat_time += t0.elapsed();
            let Some(repaired) = repaired else {
                break;
            };
            let new_guards: Vec<Guard> = repaired.iter().map(|&(_, g)| g).collect();
            if new_guards == *guards {
                break;
            }
            self.stats.iterations += 1;
            *guard_lits = repaired;
            *guards = new_guards;
            outcome_team = solve_team(world, l, guards, &mut self.convex);
        }
        Ok(outcome_team)
    }
}

/// For every pair of robots in close cells at a step, the scores of the four
/// separation directions: the mean signed gap along each over the step's
/// samples, in the robots' independent solutions. With `only_kept`, a pair
/// and step is hinted only where those solutions keep the best-scored
/// direction at every sample of the step: elsewhere they cross, and the
/// hint is a guess no better than the cells' centroids. That pays at
/// dwell > 1 and not at 1, once the hints are kept where they do not clash
/// ([`ask_with_hints`]).
pub(super) fn separation_hints(
    enc: &Encoding,
    guard_lits: &[(varisat::Lit, Guard)],
    alone: &[Option<&convex::Trajectory>],
    l: usize,
    dwell: usize,
    only_kept: bool,
) -> SeparationHints {
    let cells = enc.cells_in_model(guard_lits, l);
    let world = enc.world();
    let needed = crate::search::convex::planned_separation(world);
    let mut hints = SeparationHints::new();
    let position = |i: usize, s: usize| -> Option<[f64; 2]> {
        let traj = alone[i]?;
        Some(world.robots[i].position(&traj.states[i][s]))
    };
    for a in 0..world.robots.len() {
        for b in a + 1..world.robots.len() {
            let steps = cells[a]
                .iter()
                .zip(&cells[b])
                .enumerate()
                .take(l + 1)
                .skip(1);
            for (t, (&ca, &cb)) in steps {
                if !enc.cells_close(ca, cb) {
                    continue;
                }
                let mut gap = [0.0f64; 2];
                let mut least = [f64::INFINITY; 4];
                for s in (t - 1) * dwell + 1..=t * dwell {
                    if let (Some(pa), Some(pb)) = (position(a, s), position(b, s)) {
                        let d = [pa[0] - pb[0], pa[1] - pb[1]];
                        gap[0] += d[0];
                        gap[1] += d[1];
                        for k in 0..4 {
                            let signed = if k % 2 == 0 { d[k / 2] } else { -d[k / 2] };
                            least[k] = least[k].min(signed);
                        }
                    }
                }
                let scores = [gap[0], -gap[0], gap[1], -gap[1]];
                if only_kept && least[best_direction(&scores)] < needed {
                    continue;
                }
                hints.insert((a, b, t), scores);
            }
        }
    }
    hints
}

/// Rounds of repair by the team's closest trajectory before a failed
/// proposal is learnt from, at dwell 1: enough to plan the larger teams
/// that found no plan without, few enough that a proposal the repair cannot
/// save is soon learnt from.
const REPAIR_ROUNDS: usize = 3;

/// The rounds of repair for this world: none at dwell > 1, where the
/// directions of the closest trajectory, held over a whole step, rarely
/// meet the learnt clauses, so the repair costs programs and seldom gives
/// a new proposal; at dwell 1 it pays.
fn repair_rounds(world: &World) -> usize {
    if world.planner.dwell == 1 {
        REPAIR_ROUNDS
    } else {
        0
    }
}

/// The SAT solver's proposal with the cells, passages and loop of
/// `guard_lits` and, where it can, the separation directions `hints` favour;
/// `None` when the learnt clauses forbid those cells. When the hinted
/// directions clash with the learnt clauses, those in the solver's failed
/// core are given up and the rest asked for again, up to
/// [`HINT_ROUNDS`] times, rather than all dropped at once.
pub(super) fn ask_with_hints(
    enc: &mut Encoding,
    l: usize,
    guard_lits: &[(varisat::Lit, Guard)],
    hints: &SeparationHints,
) -> Result<Option<Vec<(varisat::Lit, Guard)>>, PlanError> {
    let kept: Vec<varisat::Lit> = guard_lits
        .iter()
        .filter(|(_, g)| !matches!(g, Guard::Separation { .. }))
        .map(|&(lit, _)| lit)
        .collect();
    let mut hinted = hinted_directions(enc, hints);
    for _ in 0..HINT_ROUNDS {
        let mut assumptions = kept.clone();
        assumptions.extend_from_slice(&hinted);
        if let Some(model) = enc
            .solve(l, &assumptions, hints)
            .map_err(PlanError::Internal)?
        {
            return Ok(Some(model));
        }
        let core: std::collections::HashSet<varisat::Lit> =
            enc.failed_assumptions().into_iter().collect();
        let before = hinted.len();
        hinted.retain(|lit| !core.contains(lit));
        // The cells themselves clash (no hint in the core), or nothing is
        // left to give up.
        if hinted.len() == before || hinted.is_empty() {
            break;
        }
    }
    Ok(None)
}

/// Rounds of [`ask_with_hints`] that give up the hinted directions in the
/// solver's failed core. Not tuned.
const HINT_ROUNDS: usize = 8;

/// The literal of the best-scored separation direction of every hinted
/// pair and step.
fn hinted_directions(enc: &Encoding, hints: &SeparationHints) -> Vec<varisat::Lit> {
    let mut lits = vec![];
    for (&(a, b, t), scores) in hints {
        let k = best_direction(scores);
        let guard = Guard::Separation {
            a,
            b,
            t,
            axis: k / 2,
            positive: k.is_multiple_of(2),
        };
        if let Some(lit) = enc.guard_literal(&guard) {
            lits.push(lit);
        }
    }
    lits
}

/// The direction (0: +x, 1: −x, 2: +y, 3: −y, as in [`Guard::Separation`])
/// a hint's scores favour.
fn best_direction(scores: &[f64; 4]) -> usize {
    (0..4)
        .max_by(|&x, &y| scores[x].total_cmp(&scores[y]))
        .unwrap_or(0)
}
