//! Steps and cells: which robot is in which cell at each step (exactly one
//! cell per robot and step, Adj between steps), the passage and hull
//! literals certificates name, and the loop selectors of a horizon.
//!
//! Step variables are shared by every horizon, so a step is built once, when
//! a horizon first reaches it; the loop selectors depend on the horizon and
//! sit behind its activation literal.

use super::Encoding;
use crate::search::convex::Guard;
use varisat::Lit;

impl Encoding<'_> {
    /// Adds step t = steps(): cell literals, exactly-one, Adj from t−1, atoms, collisions.
    pub(super) fn add_step(&mut self) {
        let world = self.world;
        let t = self.steps();
        let n_cells = world.cells.len();
        for i in 0..world.robots.len() {
            let lits: Vec<Lit> = (0..n_cells).map(|_| self.new_lit()).collect();
            self.clause(&lits);
            for a in 0..n_cells {
                for b in a + 1..n_cells {
                    self.clause(&[!lits[a], !lits[b]]);
                }
            }
            if t > 0 {
                for (j, cell) in world.cells.iter().enumerate() {
                    let mut c = vec![!self.pi[i][t - 1][j]];
                    c.extend(cell.neighbours.iter().map(|&k| lits[k]));
                    self.clause(&c);
                }
                for (j, &lit) in lits.iter().enumerate() {
                    self.guard_of.insert(
                        lit,
                        Guard::InCell {
                            robot: i,
                            t,
                            cell: j,
                        },
                    );
                }
                // Passages: moving from j to a neighbour k forces the passage literal.
                for (j, cell) in world.cells.iter().enumerate() {
                    for &k in cell.neighbours.iter().filter(|&&k| k != j) {
                        let tau = self.new_lit();
                        self.clause(&[tau, !self.pi[i][t - 1][j], !lits[k]]);
                        let guard = Guard::Passage {
                            robot: i,
                            t,
                            from: j,
                            to: k,
                        };
                        self.guard_of.insert(tau, guard);
                        self.passage.insert((i, t, j, k), tau);
                    }
                }
            }
            if t > 0 && world.robots.len() == 1 {
                for (k, hull) in world.hulls.iter().enumerate() {
                    let h = self.new_lit();
                    for &m in &hull.members {
                        self.clause(&[!lits[m], h]);
                    }
                    self.hull.insert((i, t, k), h);
                }
            }
            self.pi[i].push(lits);
            self.add_bounds(i, t);
        }
        self.add_atoms(t);
        if t > 0 {
            self.add_collisions(t);
        }
        self.block_patterns_ending_at(t);
    }

    /// The loop selectors l_k (k in 1..=L, index 0 unused) and InLoop_k
    /// (index 0 false) of horizon L behind `off`, exactly as in Biere et al.
    pub(super) fn add_loop_selectors(
        &mut self,
        off: Lit,
        l: usize,
    ) -> (Vec<Option<Lit>>, Vec<Lit>) {
        let mut loops = vec![None];
        let mut in_loop = vec![!self.true_lit];
        for k in 1..=l {
            let lk = self.new_lit();
            let il = self.new_lit();
            let prev = in_loop[k - 1];
            // InLoop_k ⇔ InLoop_{k−1} ∨ l_k, and at most one loop.
            self.clause(&[off, !il, prev, lk]);
            self.clause(&[off, !prev, il]);
            self.clause(&[off, !lk, il]);
            self.clause(&[off, !prev, !lk]);
            // l_k ⇒ λ_L = λ_{k−1} for every robot (the discrete state repeats).
            for i in 0..self.world.robots.len() {
                for j in 0..self.world.cells.len() {
                    let (at_l, before) = (self.pi[i][l][j], self.pi[i][k - 1][j]);
                    self.clause(&[off, !lk, !at_l, before]);
                    self.clause(&[off, !lk, at_l, !before]);
                }
            }
            self.guard_of
                .insert(lk, Guard::LoopClosure { horizon: l, k });
            self.add_loop_separation_clauses(off, lk, l, k);
            loops.push(Some(lk));
            in_loop.push(il);
        }
        (loops, in_loop)
    }
}
