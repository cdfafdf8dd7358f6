//! The Boolean side of SMC (paper §IV-A and the Boolean half of §IV-B), in one
//! incremental varisat instance that grows with the horizon.
//!
//! Step variables are shared by every horizon: `π[i][t][j]` (robot i in cell j
//! at step t), exactly one cell per robot and step, Adj between steps, the
//! region and count atoms, and the collision literals (IV.3) — only for pairs
//! of cells closer than ε, since robots in cells ε apart cannot collide.
//! What depends on the horizon L — the loop selectors l_k, InLoop, the LTL
//! encoding of Biere et al. — is added once per L behind an activation
//! literal that is assumed while solving at L. Blocking clauses from
//! certificates stay valid at every later horizon: they speak of constraints
//! whose meaning does not depend on L, and a longer horizon only adds
//! constraints.
//!
//! This file holds the [`Encoding`] itself, its horizons and solving; the
//! parts it is built from are its children:
//! - `steps`: cells, Adj, passages and hulls per step, and the loop selectors;
//! - `ltl`: the atoms and the bounded LTL encoding on the lasso;
//! - `separation`: the separation literals, the directions the cells'
//!   geometry rules out, and the order encoding ([`SeparationHints`]);
//! - `bounds`: a lone robot's bound literals;
//! - `patterns`: certificates blocked at every shift, horizon and renaming.

mod bounds;
mod ltl;
mod patterns;
mod separation;
mod steps;
#[cfg(test)]
mod tests;

pub use patterns::{MOST_RENAMINGS, RENAMED_ROBOTS};
pub use separation::SeparationHints;

use crate::search::convex::Guard;
use crate::world::{LoopEnd, World};
use bounds::Bounds;
use ltl::Nnf;
use patterns::Patterns;
use separation::Separations;
use std::collections::HashMap;
use varisat::{ExtendFormula, Lit, Solver};

/// Size of the Boolean side, for the statistics.
#[derive(Debug, Clone, Copy, Default)]
pub struct EncodingSize {
    /// Boolean variables created.
    pub variables: usize,
    /// Clauses added (including blocking clauses).
    pub clauses: usize,
}

/// The per-horizon part: activation literal and loop selectors.
struct HorizonPart {
    active: Lit,
    /// Assumed by [`Encoding::solve`]: the plan is a lasso (a loop exists).
    /// Kept apart so that [`Encoding::accepts_lasso`] can also judge loop-free words.
    must_loop: Lit,
    /// `loops[k]` for k in 1..=L (index 0 unused): the loop starts at k, x_L = x_{k−1}.
    loops: Vec<Option<Lit>>,
}

/// The growing SAT instance and the meaning of its guard literals.
pub struct Encoding<'w> {
    world: &'w World,
    solver: Solver<'static>,
    /// The formula in negation normal form.
    nnf: Nnf,
    true_lit: Lit,
    /// `pi[i][t][j]`.
    pi: Vec<Vec<Vec<Lit>>>,
    /// `atom_lits[t][a]`: atom a of the formula at step t.
    atom_lits: Vec<Vec<Lit>>,
    /// Passage literals per (robot, t, from, to): true when the robot moves
    /// from cell `from` at t−1 to the adjacent cell `to` at t.
    passage: HashMap<(usize, usize, usize, usize), Lit>,
    /// Hull literals per (robot, t, hull), in one-robot worlds: implied by
    /// the robot being in any member of the hull at t, so that a
    /// certificate about the hull ([`Guard::InHull`]) blocks every member.
    hull: HashMap<(usize, usize, usize), Lit>,
    /// Bounding box [x_min, x_max, y_min, y_max] of each cell's planning
    /// polygon (the cell moved in by the margin; the cell's own box where
    /// that is empty), for the separations the cells' geometry rules out.
    inner_boxes: Vec<[f64; 4]>,
    /// The separation literals and the geometry's cuts of them.
    separations: Separations,
    /// A lone robot's bound literals.
    bounds: Bounds,
    /// The learnt patterns.
    patterns: Patterns,
    /// The per-horizon parts, by horizon.
    horizons: HashMap<usize, HorizonPart>,
    /// The guard each cell, passage, separation, bound and loop literal stands for.
    guard_of: HashMap<Lit, Guard>,
    size: EncodingSize,
    /// The literal sets blocked since [`Self::clear_blocked`], to tell which
    /// parts of a proposal the clauses learnt on it already rule out.
    blocked_since: Vec<Vec<Lit>>,
}

impl<'w> Encoding<'w> {
    /// Starts an instance with step 0: every robot in its start cell.
    pub fn new(world: &'w World) -> Encoding<'w> {
        let inner_boxes: Vec<[f64; 4]> = world
            .cells
            .iter()
            .map(crate::search::chains::inner_box)
            .collect();
        let mut enc = Encoding {
            world,
            solver: Solver::new(),
            nnf: Nnf::new(&world.formula),
            true_lit: Lit::from_index(0, true),
            pi: vec![vec![]; world.robots.len()],
            atom_lits: vec![],
            passage: HashMap::new(),
            hull: HashMap::new(),
            separations: Separations::new(world, &inner_boxes),
            bounds: Bounds::new(world, &inner_boxes),
            patterns: Patterns::new(world),
            inner_boxes,
            horizons: HashMap::new(),
            guard_of: HashMap::new(),
            size: EncodingSize::default(),
            blocked_since: vec![],
        };
        enc.true_lit = enc.new_lit();
        enc.clause(&[enc.true_lit]);
        enc.add_step();
        for i in 0..world.robots.len() {
            let start = world.start_cell(i);
            let lit = enc.pi[i][0][start];
            enc.clause(&[lit]);
        }
        enc
    }

    fn new_lit(&mut self) -> Lit {
        self.size.variables += 1;
        self.solver.new_lit()
    }

    fn clause(&mut self, lits: &[Lit]) {
        self.size.clauses += 1;
        self.solver.add_clause(lits);
    }

    /// Number of steps built so far (steps 0..steps).
    fn steps(&self) -> usize {
        self.atom_lits.len()
    }

    /// The cells' boxes the geometric tests use (see [`crate::search::chains::inner_box`]).
    pub fn inner_boxes(&self) -> &[[f64; 4]] {
        &self.inner_boxes
    }

    /// Adds the horizon-L part (loop selectors and the LTL encoding) behind a
    /// fresh activation literal. Steps up to L are built first.
    pub fn add_horizon(&mut self, horizon: usize) {
        while self.steps() <= horizon {
            self.add_step();
        }
        if self.horizons.contains_key(&horizon) {
            return;
        }
        let act = self.new_lit();
        let off = !act;
        let l = horizon;
        let (loops, in_loop) = self.add_loop_selectors(off, l);
        let loop_exists = in_loop[l];
        self.add_ltl(off, l, &loops, &in_loop);
        // A robot goes on existing after the plan ends: every plan is a lasso.
        let must_loop = self.new_lit();
        self.clause(&[!must_loop, loop_exists]);
        if self.world.planner.loop_end == LoopEnd::LastStep {
            let last = loops[l].expect("loop literal exists for 1..=L");
            self.clause(&[!must_loop, last]);
        }
        self.horizons.insert(
            horizon,
            HorizonPart {
                active: act,
                must_loop,
                loops,
            },
        );
        self.block_loop_patterns_at(horizon);
    }

    /// The literal of a guard, if its step exists.
    pub fn guard_literal(&self, guard: &Guard) -> Option<Lit> {
        match *guard {
            Guard::InCell { robot, t, cell } => self.cell_literal(robot, t, cell),
            Guard::InHull { robot, t, hull } => self.hull.get(&(robot, t, hull)).copied(),
            Guard::Separation {
                a,
                b,
                t,
                axis,
                positive,
            } => {
                let lits = self.separations.lits.get(&(a, b, t))?;
                Some(lits[2 * axis + usize::from(!positive)])
            }
            Guard::Passage { robot, t, from, to } => {
                self.passage.get(&(robot, t, from, to)).copied()
            }
            Guard::Bound {
                robot,
                t,
                axis,
                upper,
                at,
            } => self.bounds.lits.get(&(robot, t, axis, upper, at)).copied(),
            Guard::LoopClosure { horizon, k } => {
                self.horizons.get(&horizon)?.loops.get(k).copied().flatten()
            }
        }
    }

    /// Solves at horizon L (which must have been added). `Ok(Some(guards))`
    /// gives the guard literals true in the model, with their meaning.
    ///
    /// `assumptions` are held true for this call. `hints` scores the four
    /// separation literals of a pair (a, b) at step t ([x+, x−, y+, y−]): of
    /// the true ones, the best scored is imposed; without a hint the cells'
    /// centroids decide.
    pub fn solve(
        &mut self,
        horizon: usize,
        assumptions: &[Lit],
        hints: &SeparationHints,
    ) -> Result<Option<Vec<(Lit, Guard)>>, String> {
        let part = &self.horizons[&horizon];
        let mut assumed = vec![part.active, part.must_loop];
        assumed.extend_from_slice(assumptions);
        self.solver.assume(&assumed);
        let sat = self.solver.solve().map_err(|e| format!("varisat: {e}"))?;
        if !sat {
            return Ok(None);
        }
        // A satisfiable answer always has a model.
        let model = self.solver.model().ok_or("varisat returned no model")?;
        let mut truth = vec![false; model.len()];
        for lit in &model {
            truth[lit.index()] = lit.is_positive();
        }
        let is_true = |lit: Lit| truth[lit.index()] == lit.is_positive();
        let mut guards = vec![];
        for i in 0..self.world.robots.len() {
            let mut previous = self.world.start_cell(i);
            for t in 1..=horizon {
                let mut here = previous;
                for (j, &lit) in self.pi[i][t].iter().enumerate() {
                    if is_true(lit) {
                        guards.push((lit, self.guard_of[&lit]));
                        here = j;
                    }
                }
                // Only the passage actually taken: the others may be true
                // spuriously and can be flipped to false.
                if here != previous {
                    if let Some(&tau) = self.passage.get(&(i, t, previous, here)) {
                        guards.push((tau, self.guard_of[&tau]));
                    }
                }
                previous = here;
            }
        }
        self.model_separations(horizon, is_true, hints, &mut guards);
        for lit in part_loops(&self.horizons[&horizon]) {
            if is_true(lit) {
                guards.push((lit, self.guard_of[&lit]));
            }
        }
        Ok(Some(guards))
    }

    /// The cell of every robot at every step 0..=L in the last model.
    pub fn cells_in_model(&self, guards: &[(Lit, Guard)], horizon: usize) -> Vec<Vec<usize>> {
        let mut cells: Vec<Vec<usize>> = (0..self.world.robots.len())
            .map(|i| {
                let mut v = vec![usize::MAX; horizon + 1];
                v[0] = self.world.start_cell(i);
                v
            })
            .collect();
        for (_, g) in guards {
            if let Guard::InCell { robot, t, cell } = *g {
                cells[robot][t] = cell;
            }
        }
        cells
    }

    /// Whether the Boolean part at horizon L (= `cells[i].len() − 1`) accepts
    /// exactly this region lasso: robot i in cell `cells[i][t]` at step t and
    /// the loop starting at `loop_start` (or no loop). This is the encoding
    /// restricted to one lasso, which tests compare with direct semantics.
    pub fn accepts_lasso(
        &mut self,
        cells: &[Vec<usize>],
        loop_start: Option<usize>,
    ) -> Result<bool, String> {
        let horizon = cells.first().map_or(0, |c| c.len().saturating_sub(1));
        if horizon == 0 || cells.len() != self.world.robots.len() {
            return Err("a lasso needs one cell sequence of length ≥ 2 per robot".into());
        }
        self.add_horizon(horizon);
        let part = &self.horizons[&horizon];
        let mut assumptions = vec![part.active];
        for (k, lit) in part.loops.iter().enumerate() {
            if let Some(lit) = lit {
                assumptions.push(if Some(k) == loop_start { *lit } else { !*lit });
            }
        }
        for (i, seq) in cells.iter().enumerate() {
            for (t, &c) in seq.iter().enumerate() {
                assumptions.push(self.pi[i][t][c]);
            }
        }
        self.solver.assume(&assumptions);
        let sat = self.solver.solve().map_err(|e| format!("varisat: {e}"))?;
        Ok(sat)
    }

    /// After [`Self::solve`] found no model: a subset of its assumptions
    /// that together with the clauses has none (not necessarily minimal),
    /// so that a caller can drop the preferences among them that clash.
    /// Empty when the last solve had a model.
    pub fn failed_assumptions(&self) -> Vec<Lit> {
        self.solver
            .failed_core()
            .map(<[Lit]>::to_vec)
            .unwrap_or_default()
    }

    /// Adds a blocking clause: not all of these guard literals together.
    pub fn block(&mut self, lits: &[Lit]) {
        let clause: Vec<Lit> = lits.iter().map(|&l| !l).collect();
        self.clause(&clause);
        self.blocked_since.push(lits.to_vec());
    }

    /// Forgets the literal sets blocked so far (see [`Self::blocked_within`]).
    pub fn clear_blocked(&mut self) {
        self.blocked_since.clear();
    }

    /// Whether a literal set blocked since [`Self::clear_blocked`] lies
    /// within `lits`: then a proposal making them all true is ruled out
    /// already, and no program need say so.
    pub fn blocked_within(&self, lits: &[Lit]) -> bool {
        let set: std::collections::HashSet<Lit> = lits.iter().copied().collect();
        self.blocked_since
            .iter()
            .any(|b| b.iter().all(|l| set.contains(l)))
    }

    /// The literal meaning "robot i is in cell j at step t", if step t exists.
    pub fn cell_literal(&self, i: usize, t: usize, j: usize) -> Option<Lit> {
        self.pi.get(i)?.get(t).map(|cells| cells[j])
    }

    /// The world this instance encodes.
    pub fn world(&self) -> &'w World {
        self.world
    }

    /// Current size of the instance.
    pub fn size(&self) -> EncodingSize {
        self.size
    }
}

fn part_loops(part: &HorizonPart) -> impl Iterator<Item = Lit> + '_ {
    part.loops.iter().flatten().copied()
}
