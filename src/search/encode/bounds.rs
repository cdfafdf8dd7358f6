//! A lone robot's bound literals ([`Guard::Bound`]): "the robot is on this
//! side of this line at step t", for the lines the cells' boxes and the
//! passages' strips lie on.
//!
//! A certificate about a lone robot is searched over bounds rather than
//! cells, so that it names sides of boxes: each bound literal is implied by
//! every cell and passage that keeps the robot on its side, and one
//! certificate then blocks every proposal whose cells keep the robot there.

use super::Encoding;
use crate::search::convex::Guard;
use crate::world::World;
use std::collections::{HashMap, HashSet};
use varisat::Lit;

/// The bound literals and the values they take.
pub(super) struct Bounds {
    /// Bound literals per (robot, t, axis, upper, nanometres), for a lone
    /// robot ([`Guard::Bound`]): implied by every cell and
    /// passage that keeps the robot on that side of the line, and by the
    /// tighter bounds on the same side, so that a certificate of bounds
    /// blocks every proposal whose cells keep the robot there.
    pub(super) lits: HashMap<(usize, usize, usize, bool, i64), Lit>,
    /// The values those literals take, per axis and side (index
    /// `usize::from(upper)`), ascending; empty where there are none.
    levels: [[Vec<i64>; 2]; 2],
}

impl Bounds {
    /// No literals yet; the levels of `world` with planning boxes `boxes`.
    pub(super) fn new(world: &World, boxes: &[[f64; 4]]) -> Bounds {
        Bounds {
            lits: HashMap::new(),
            levels: bound_levels(world, boxes),
        }
    }
}

impl Encoding<'_> {
    /// Robot i's bound literals at step t (when the world has
    /// [`Bounds::levels`]): each tighter one implies the next on its
    /// side, each cell its own box's four and the bounds that stand for it
    /// in [`Self::as_bounds`], and each passage into step t its strip's at
    /// steps t − 1 and t.
    pub(super) fn add_bounds(&mut self, i: usize, t: usize) {
        let world = self.world;
        if self
            .bounds
            .levels
            .iter()
            .all(|sides| sides.iter().all(Vec::is_empty))
        {
            return;
        }
        for axis in 0..2 {
            for upper in [false, true] {
                let values = self.bounds.levels[axis][usize::from(upper)].clone();
                let lits: Vec<Lit> = values.iter().map(|_| self.new_lit()).collect();
                for (&at, &lit) in values.iter().zip(&lits) {
                    self.bounds.lits.insert((i, t, axis, upper, at), lit);
                    let guard = Guard::Bound {
                        robot: i,
                        t,
                        axis,
                        upper,
                        at,
                    };
                    self.guard_of.insert(lit, guard);
                }
                // "≤ v" implies "≤ w" for w > v; "≥ w" implies "≥ v".
                for pair in lits.windows(2) {
                    if upper {
                        self.clause(&[!pair[0], pair[1]]);
                    } else {
                        self.clause(&[!pair[1], pair[0]]);
                    }
                }
            }
        }
        for j in 0..self.inner_boxes.len() {
            let (cell, b) = (self.pi[i][t][j], self.inner_boxes[j]);
            let mut keys: Vec<(usize, usize, usize, bool, i64)> = [
                (0, false, b[0]),
                (0, true, b[1]),
                (1, false, b[2]),
                (1, true, b[3]),
            ]
            .into_iter()
            .map(|(axis, upper, value)| {
                (i, t, axis, upper, crate::search::convex::nanometres(value))
            })
            .collect();
            // The bounds [`Self::as_bounds`] puts in the cell's place, so
            // that a certificate of them blocks the proposal it came from.
            // Where the planning polygon is a box, they are its box's sides;
            // where it is too thin to clip (a cell narrower than twice the
            // margin), the box falls back to the cell's own and only these
            // name the rows its program has.
            let guard = Guard::InCell {
                robot: i,
                t,
                cell: j,
            };
            for bound in crate::search::convex::bounds_of(world, &guard).unwrap_or_default() {
                if let Guard::Bound {
                    axis, upper, at, ..
                } = bound
                {
                    if !keys.contains(&(i, t, axis, upper, at)) {
                        keys.push((i, t, axis, upper, at));
                    }
                }
            }
            for key in keys {
                if let Some(&lit) = self.bounds.lits.get(&key) {
                    self.clause(&[!cell, lit]);
                }
            }
        }
        if t == 0 {
            return;
        }
        // In the cells' order, so that the clauses' order (and the
        // solver's path) does not depend on hashing.
        let passages: Vec<((usize, usize), Lit)> = world
            .cells
            .iter()
            .enumerate()
            .flat_map(|(from, cell)| cell.neighbours.iter().map(move |&to| (from, to)))
            .filter_map(|(from, to)| Some(((from, to), *self.passage.get(&(i, t, from, to))?)))
            .collect();
        for ((from, to), tau) in passages {
            let guard = Guard::Passage {
                robot: i,
                t,
                from,
                to,
            };
            for bound in crate::search::convex::bounds_of(world, &guard).unwrap_or_default() {
                if let Some(lit) = self.guard_literal(&bound) {
                    self.clause(&[!tau, lit]);
                }
            }
        }
    }

    /// A lone robot's proposal (or part of one) with each guard that is an
    /// axis-aligned box replaced by its bounds ([`crate::search::convex::bounds_of`]),
    /// each once, in the proposal's order; other guards are kept. The same
    /// program, row for row, but its certificates name sides of boxes: one
    /// of them blocks every cell on that side. Unchanged where the world
    /// has no bound literals.
    pub fn as_bounds(&self, guard_lits: &[(Lit, Guard)]) -> Vec<(Lit, Guard)> {
        if self.bounds.lits.is_empty() {
            return guard_lits.to_vec();
        }
        let mut seen: HashSet<Guard> = HashSet::new();
        let mut out = Vec::with_capacity(4 * guard_lits.len());
        for &(lit, guard) in guard_lits {
            let bounds = crate::search::convex::bounds_of(self.world, &guard).and_then(|bounds| {
                bounds
                    .into_iter()
                    .map(|b| Some((self.guard_literal(&b)?, b)))
                    .collect::<Option<Vec<_>>>()
            });
            match bounds {
                Some(bounds) => {
                    for (lit, b) in bounds {
                        if seen.insert(b) {
                            out.push((lit, b));
                        }
                    }
                }
                None => out.push((lit, guard)),
            }
        }
        out
    }
}

/// The values of [`Guard::Bound`] literals, per axis and side, ascending:
/// the sides of every cell's box (`boxes`, its planning polygon's) and of
/// the bounds every cell, hull and passage gives ([`crate::search::convex::bounds_of`]).
/// Only a lone robot has them: its certificates are searched over bounds
/// (see `Search::plan_alone`). Teams keep cells: few of a team's
/// certificates would be blocked by the bounds of an earlier one.
fn bound_levels(world: &World, boxes: &[[f64; 4]]) -> [[Vec<i64>; 2]; 2] {
    let mut levels: [[Vec<i64>; 2]; 2] = Default::default();
    if world.robots.len() != 1 {
        return levels;
    }
    let nm = crate::search::convex::nanometres;
    for b in boxes {
        levels[0][0].push(nm(b[0]));
        levels[0][1].push(nm(b[1]));
        levels[1][0].push(nm(b[2]));
        levels[1][1].push(nm(b[3]));
    }
    let mut guards: Vec<Guard> = vec![];
    for (j, cell) in world.cells.iter().enumerate() {
        guards.push(Guard::InCell {
            robot: 0,
            t: 1,
            cell: j,
        });
        for &k in cell.neighbours.iter().filter(|&&k| k != j) {
            guards.push(Guard::Passage {
                robot: 0,
                t: 1,
                from: j,
                to: k,
            });
        }
    }
    for hull in 0..world.hulls.len() {
        guards.push(Guard::InHull {
            robot: 0,
            t: 1,
            hull,
        });
    }
    for guard in &guards {
        for bound in crate::search::convex::bounds_of(world, guard).unwrap_or_default() {
            if let Guard::Bound {
                axis, upper, at, ..
            } = bound
            {
                levels[axis][usize::from(upper)].push(at);
            }
        }
    }
    for sides in &mut levels {
        for values in sides {
            values.sort_unstable();
            values.dedup();
        }
    }
    levels
}
