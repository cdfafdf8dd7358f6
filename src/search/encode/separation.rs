//! Separation and order literals: the collision constraints of paper IV.3
//! between pairs of robots, and what the cells' geometry says about them
//! before any LP.
//!
//! Each pair of robots at each step gets four separation literals
//! [x+, x−, y+, y−], required only for pairs of cells closer than ε, since
//! robots in cells ε apart cannot collide. Separations the geometry rules
//! out are excluded up front: a direction two cells' boxes cannot meet,
//! opposite directions of a pair on consecutive steps (which share samples)
//! or on the lasso's last step and a step holding its loop's first sample,
//! cycles of three robots each ahead of the next, and (through an order
//! encoding of the robots' coordinates on a grid of ε) chains of
//! separations too long for the robots' cells. A model's proposal imposes
//! one true separation literal per close pair and step, chosen by
//! [`SeparationHints`].

use super::Encoding;
use crate::search::convex::Guard;
use crate::world::World;
use std::collections::{HashMap, HashSet};
use varisat::Lit;

/// Scores of the four separation literals [x+, x−, y+, y−] of a pair of robots
/// (a < b) at a step, keyed by (a, b, t): higher is preferred.
///
/// Ordered, so that the assumptions built from it, and with them the search,
/// are the same on every run (a `HashMap`'s order changes from process to
/// process, and the search with it).
pub type SeparationHints = std::collections::BTreeMap<(usize, usize, usize), [f64; 4]>;

/// The separation literals and the geometry that constrains them.
pub(super) struct Separations {
    /// Collision literals per (a, b, t): [x+, x−, y+, y−].
    pub(super) lits: HashMap<(usize, usize, usize), [Lit; 4]>,
    /// Pairs of cells closer than ε (by id), including (j, j).
    close_cells: Vec<(usize, usize)>,
    /// The same pairs, for lookup.
    close: HashSet<(usize, usize)>,
    /// (cell of a, cell of b, direction) among close cells whose separation
    /// the cells' planning boxes rule out (see [`separation_fits`]).
    cuts: Vec<(usize, usize, usize)>,
    /// The order literals of the last step's last sample (see
    /// [`Encoding::add_order_anchors`]), which the next step's separations
    /// still constrain. `None` for fewer than three robots.
    order_last: Option<OrderAnchor>,
    /// Level 0 of the order encoding along x and y, at or below the
    /// workspace's edge (see [`order_origin`]).
    order_origin: [f64; 2],
}

impl Separations {
    /// No literals yet; the close cells, cuts and order origin of `world`
    /// whose cells have the planning boxes `inner_boxes`.
    pub(super) fn new(world: &World, inner_boxes: &[[f64; 4]]) -> Separations {
        let mut close_cells = vec![];
        for (j, cj) in world.cells.iter().enumerate() {
            for (k, ck) in world.cells.iter().enumerate() {
                if cj.polygon.distance_inf(&ck.polygon)
                    < crate::search::convex::planned_separation(world)
                {
                    close_cells.push((j, k));
                }
            }
        }
        let eps = crate::search::convex::planned_separation(world);
        let separation_cuts = close_cells
            .iter()
            .flat_map(|&(j, k)| (0..4).map(move |dir| (j, k, dir)))
            .filter(|&(j, k, dir)| !separation_fits(&inner_boxes[j], &inner_boxes[k], dir, eps))
            .collect();
        Separations {
            lits: HashMap::new(),
            close: close_cells.iter().copied().collect(),
            close_cells,
            cuts: separation_cuts,
            order_last: None,
            order_origin: [0, 1].map(|axis| order_origin(world, inner_boxes, axis)),
        }
    }
}

impl Encoding<'_> {
    /// Collision literals at step t for every pair of robots (IV.3), required
    /// only when their cells are closer than ε.
    pub(super) fn add_collisions(&mut self, t: usize) {
        let n = self.world.robots.len();
        let pairs = self.separations.close_cells.clone();
        let cuts = self.separations.cuts.clone();
        for a in 0..n {
            for b in a + 1..n {
                let lits = [
                    self.new_lit(),
                    self.new_lit(),
                    self.new_lit(),
                    self.new_lit(),
                ];
                for (k, &lit) in lits.iter().enumerate() {
                    let guard = Guard::Separation {
                        a,
                        b,
                        t,
                        axis: k / 2,
                        positive: k % 2 == 0,
                    };
                    self.guard_of.insert(lit, guard);
                }
                for &(j, k) in &pairs {
                    let mut c = vec![!self.pi[a][t][j], !self.pi[b][t][k]];
                    c.extend_from_slice(&lits);
                    self.clause(&c);
                }
                // Directions the cells' geometry rules out, without an LP: a
                // separation at step t constrains the samples of step t and
                // one sample on each side, the last of step t−1 and the first
                // of step t+1, where the cells of those steps hold too. Step
                // t+1's cells are linked when they are built (below, for the
                // separations of step t−1).
                for &(j, k, dir) in &cuts {
                    let lit = lits[dir];
                    let (in_a, in_b) = (self.pi[a][t][j], self.pi[b][t][k]);
                    self.clause(&[!in_a, !in_b, !lit]);
                    if t >= 2 {
                        let (in_a, in_b) = (self.pi[a][t - 1][j], self.pi[b][t - 1][k]);
                        self.clause(&[!in_a, !in_b, !lit]);
                    }
                }
                if t >= 2 {
                    if let Some(&before) = self.separations.lits.get(&(a, b, t - 1)) {
                        // Consecutive steps share two samples, where
                        // opposite directions on one axis contradict.
                        for dir in 0..4 {
                            self.clause(&[!before[dir], !lits[dir ^ 1]]);
                        }
                        for &(j, k, dir) in &cuts {
                            let (in_a, in_b) = (self.pi[a][t][j], self.pi[b][t][k]);
                            self.clause(&[!in_a, !in_b, !before[dir]]);
                        }
                    }
                }
                self.separations.lits.insert((a, b, t), lits);
            }
        }
        self.add_separation_cycles(t);
        if n >= 3 {
            self.add_order_anchors(t);
        }
    }

    /// The order encoding of the robots' positions at the samples where the
    /// separations of consecutive steps meet, so that the SAT solver itself
    /// refuses chains of separations too long for the robots' cells
    /// ([`crate::search::chains`] finds them after the fact, one proposal at a time).
    /// Level m of robot i along an axis means "coordinate ≥ origin + m·ε";
    /// a cell fixes the levels its box allows, and "a ahead of b" lifts a's
    /// level above b's. Every real trajectory gives the levels a value that
    /// meets these clauses, so no plan is lost. Built at step t: the sample
    /// t·d (cells of step t, separations of t and, later, t+1) and t·d−d+1
    /// (cells of step t, separations of t−1 and t).
    fn add_order_anchors(&mut self, t: usize) {
        let before = self.separations.order_last.take();
        let at_end = self.new_order_anchor(t);
        self.link_separations(&at_end, t);
        if t >= 2 {
            if let Some(before) = before {
                self.link_separations(&before, t);
            }
            let after_end = self.new_order_anchor(t);
            self.link_separations(&after_end, t - 1);
            self.link_separations(&after_end, t);
        }
        self.separations.order_last = Some(at_end);
    }

    /// Fresh order literals for one sample, tied to the cells of `cells_step`.
    fn new_order_anchor(&mut self, cells_step: usize) -> OrderAnchor {
        let world = self.world;
        let step = order_step(world);
        let n = world.robots.len();
        let mut levels = vec![[vec![], vec![]]; n];
        for (i, robot_levels) in levels.iter_mut().enumerate() {
            for (axis, axis_levels) in robot_levels.iter_mut().enumerate() {
                let (origin, end) = (
                    self.separations.order_origin[axis],
                    world.workspace[2 * axis + 1],
                );
                let top = ((end - origin + ORDER_SLACK) / step).floor() as usize;
                let lits: Vec<Lit> = (0..top).map(|_| self.new_lit()).collect();
                // Level m+1 implies level m.
                for m in 1..lits.len() {
                    self.clause(&[!lits[m], lits[m - 1]]);
                }
                for j in 0..world.cells.len() {
                    let b = self.inner_boxes[j];
                    let (lo, hi) = (b[2 * axis], b[2 * axis + 1]);
                    let in_cell = self.pi[i][cells_step][j];
                    // The highest level the cell's lowest coordinate reaches…
                    let reached = ((lo - origin - ORDER_SLACK) / step).floor();
                    if reached >= 1.0 {
                        let m = (reached as usize).min(lits.len());
                        if m >= 1 {
                            self.clause(&[!in_cell, lits[m - 1]]);
                        }
                    }
                    // …and the lowest its highest coordinate cannot.
                    let beyond = ((hi - origin + ORDER_SLACK) / step).floor() as usize + 1;
                    if beyond <= lits.len() {
                        self.clause(&[!in_cell, !lits[beyond - 1]]);
                    }
                }
                *axis_levels = lits;
            }
        }
        OrderAnchor { levels }
    }

    /// "a ahead of b by ε" at `sep_step` lifts a's level above b's at the anchor.
    fn link_separations(&mut self, anchor: &OrderAnchor, sep_step: usize) {
        let n = self.world.robots.len();
        for a in 0..n {
            for b in a + 1..n {
                let Some(&lits) = self.separations.lits.get(&(a, b, sep_step)) else {
                    continue;
                };
                for (dir, &sep) in lits.iter().enumerate() {
                    let axis = dir / 2;
                    let (ahead, behind) = if dir.is_multiple_of(2) {
                        (a, b)
                    } else {
                        (b, a)
                    };
                    let up = &anchor.levels[ahead][axis];
                    let low = &anchor.levels[behind][axis];
                    // Level 0 (always true) of b lifts a to level 1, …
                    match up.first() {
                        Some(&first) => self.clause(&[!sep, first]),
                        None => self.clause(&[!sep]),
                    }
                    for m in 1..=low.len() {
                        let b_at = low[m - 1];
                        match up.get(m) {
                            Some(&a_at) => self.clause(&[!sep, !b_at, a_at]),
                            None => self.clause(&[!sep, !b_at]),
                        }
                    }
                }
            }
        }
    }

    /// Robot x ahead of robot y along `axis` by the separation at step t
    /// ("x+" of the pair when x < y, "x−" of the pair (y, x) otherwise).
    fn ahead(&self, x: usize, y: usize, t: usize, axis: usize) -> Lit {
        if x < y {
            self.separations.lits[&(x, y, t)][2 * axis]
        } else {
            self.separations.lits[&(y, x, t)][2 * axis + 1]
        }
    }

    /// No cycle of three robots each ahead of the next along one axis: the
    /// gaps would add up to 3ε around a loop that sums to zero. The
    /// separations of steps t−1 and t share two samples, so any mix of the
    /// two steps is a contradiction too; each mix is added once, at its
    /// later step.
    fn add_separation_cycles(&mut self, t: usize) {
        let n = self.world.robots.len();
        let steps: &[usize] = if t >= 2 { &[t - 1, t] } else { &[t] };
        for a in 0..n {
            for b in a + 1..n {
                for c in b + 1..n {
                    for axis in 0..2 {
                        // Both orientations of the cycle a → b → c → a.
                        for (x, y, z) in [(a, b, c), (a, c, b)] {
                            for &t1 in steps {
                                for &t2 in steps {
                                    for &t3 in steps {
                                        if t1.max(t2).max(t3) != t {
                                            continue;
                                        }
                                        let clause = [
                                            !self.ahead(x, y, t1, axis),
                                            !self.ahead(y, z, t2, axis),
                                            !self.ahead(z, x, t3, axis),
                                        ];
                                        self.clause(&clause);
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// Whether robots in cells j and k may be closer than ε (so that a
    /// separation literal is required between them).
    pub fn cells_close(&self, j: usize, k: usize) -> bool {
        self.separations.close.contains(&(j, k))
    }

    /// The (cell of a, cell of b, direction) triples among close cells whose
    /// separation the geometry rules out, blocked at every step (for tests
    /// and audits: each must be an infeasible program).
    pub fn geometric_separation_cuts(&self) -> Vec<(usize, usize, usize)> {
        self.separations.cuts.clone()
    }

    /// Separations the loop closure l_k of horizon L rules out, without an
    /// LP. The closure makes the last sample, L·d, the sample (k−1)·d, which
    /// the separations of steps k−1 and k both hold at (and those of step L
    /// at L·d): there, opposite directions of one pair contradict. With
    /// k = 1 that sample is the start, where a direction the starts do not
    /// already keep is refused at step L. Consecutive steps (k ≥ L − 1) are
    /// covered by the clauses of [`Self::add_collisions`].
    pub(super) fn add_loop_separation_clauses(&mut self, off: Lit, lk: Lit, l: usize, k: usize) {
        let n = self.world.robots.len();
        let eps = crate::search::convex::planned_separation(self.world);
        for a in 0..n {
            for b in a + 1..n {
                let Some(&at_end) = self.separations.lits.get(&(a, b, l)) else {
                    continue;
                };
                if k == 1 {
                    let (ra, rb) = (&self.world.robots[a], &self.world.robots[b]);
                    let (pa, pb) = (ra.position(ra.x0.as_slice()), rb.position(rb.x0.as_slice()));
                    for (dir, &lit) in at_end.iter().enumerate() {
                        let sign = if dir.is_multiple_of(2) { 1.0 } else { -1.0 };
                        // Only where the program certainly fails.
                        if sign * (pa[dir / 2] - pb[dir / 2]) < eps - 1e-9 {
                            self.clause(&[off, !lk, !lit]);
                        }
                    }
                    continue;
                }
                for s in [k - 1, k] {
                    if s + 1 >= l {
                        continue;
                    }
                    let Some(&there) = self.separations.lits.get(&(a, b, s)) else {
                        continue;
                    };
                    for dir in 0..4 {
                        self.clause(&[off, !lk, !at_end[dir], !there[dir ^ 1]]);
                    }
                }
            }
        }
    }

    /// Appends to `guards` the separation literals the model (`is_true`) at
    /// `horizon` imposes, scored by `hints`.
    ///
    /// Only where the robots' cells are closer than ε, and only one of the
    /// true literals per pair and step. The others can be flipped to false
    /// without breaking a clause (they occur positively only in the
    /// at-least-one clauses), so imposing them would only make the convex
    /// program needlessly infeasible.
    pub(super) fn model_separations(
        &self,
        horizon: usize,
        is_true: impl Fn(Lit) -> bool,
        hints: &SeparationHints,
        guards: &mut Vec<(Lit, Guard)>,
    ) {
        let n = self.world.robots.len();
        // cell_at[t][i]: robot i's cell at step t in this model.
        let cell_at: Vec<Vec<usize>> = (0..=horizon)
            .map(|t| {
                (0..n)
                    .map(|i| {
                        (0..self.world.cells.len())
                            .find(|&j| is_true(self.pi[i][t][j]))
                            .unwrap_or(0)
                    })
                    .collect()
            })
            .collect();
        for (t, cells) in cell_at.iter().enumerate().skip(1) {
            for a in 0..n {
                for b in a + 1..n {
                    let (ca, cb) = (cells[a], cells[b]);
                    if !self.separations.close.contains(&(ca, cb)) {
                        continue;
                    }
                    let (pa, pb) = (
                        self.world.cells[ca].polygon.centroid(),
                        self.world.cells[cb].polygon.centroid(),
                    );
                    // The true literal whose direction the hint, or else the
                    // cells' centroids, favour most.
                    let hint = hints.get(&(a, b, t));
                    let lead = |k: usize| match hint {
                        Some(scores) => scores[k],
                        None => {
                            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
                            sign * (pa[k / 2] - pb[k / 2])
                        }
                    };
                    let best = self.separations.lits[&(a, b, t)]
                        .iter()
                        .enumerate()
                        .filter(|(_, &lit)| is_true(lit))
                        .max_by(|(k1, _), (k2, _)| lead(*k1).total_cmp(&lead(*k2)))
                        .map(|(_, &lit)| lit);
                    if let Some(lit) = best {
                        guards.push((lit, self.guard_of[&lit]));
                    }
                }
            }
        }
    }
}

/// Slack of the geometric separation test, so that only directions that
/// clearly cannot be met are ruled out (the convex solver's own tolerance
/// is about 1e-8).
const GEOMETRY_TOLERANCE: f64 = 1e-6;

/// Whether robot a in a cell with planning box `bj` and robot b in one with
/// `bk` can be separated in direction `dir` ([x+, x−, y+, y−], a relative
/// to b) by `eps`: the boxes contain the planning polygons, so a direction is
/// only ruled out when no positions can meet it.
fn separation_fits(bj: &[f64; 4], bk: &[f64; 4], dir: usize, eps: f64) -> bool {
    let axis = dir / 2;
    let (lo, hi) = (2 * axis, 2 * axis + 1);
    let widest = if dir.is_multiple_of(2) {
        bj[hi] - bk[lo]
    } else {
        bk[hi] - bj[lo]
    };
    widest >= eps - GEOMETRY_TOLERANCE
}

/// Level 0 of the order encoding along `axis`: the levels count whole
/// separations, so a cell holds as many levels as robots in a row only when
/// its edge lies on a level. The grid is laid on the low edge of one cell's
/// planning box, the one that makes the most cells exact, cells in regions
/// first (ties: the narrowest), then moved down by whole levels to the workspace's edge or
/// below, so that level 0 always holds.
fn order_origin(world: &World, boxes: &[[f64; 4]], axis: usize) -> f64 {
    let step = order_step(world);
    let lo_edge = world.workspace[2 * axis];
    // Levels a cell's box holds with the grid at `origin` (as the cell
    // clauses of `new_order_anchor` bound them), and at most. The grid goes
    // on below `origin` (it is moved down by whole levels at the end), so a
    // cell below it is counted on the same grid, not cut off at level 0.
    let levels_in = |b: &[f64; 4], origin: f64| -> i64 {
        let first = ((b[2 * axis] - origin - ORDER_SLACK) / step).floor() as i64;
        let last = ((b[2 * axis + 1] - origin + ORDER_SLACK) / step).floor() as i64;
        last - first + 1
    };
    let most =
        |b: &[f64; 4]| ((b[2 * axis + 1] - b[2 * axis] + ORDER_SLACK) / step).floor() as i64 + 1;
    let mut best = (usize::MAX, f64::INFINITY, lo_edge);
    for candidate in boxes {
        // Just below the edge, so that the edge's level survives the slack.
        let origin = candidate[2 * axis] - 2.0 * ORDER_SLACK;
        // Cells inside regions count most: missions gather robots there.
        let misses: usize = boxes
            .iter()
            .zip(&world.cells)
            .filter(|(b, _)| levels_in(b, origin) > most(b))
            .map(|(_, c)| {
                if c.labels.is_empty() {
                    1
                } else {
                    world.cells.len()
                }
            })
            .sum();
        let width = candidate[2 * axis + 1] - candidate[2 * axis];
        if (misses, width) < (best.0, best.1) {
            best = (misses, width, origin);
        }
    }
    let aligned = best.2;
    aligned - ((aligned - lo_edge) / step).ceil().max(0.0) * step
}

/// The spacing of the order encoding's levels: a hair under the planned
/// separation, so that a separation met within the convex solver's
/// tolerance still lifts a robot by a whole level.
fn order_step(world: &World) -> f64 {
    crate::search::convex::planned_separation(world) - GEOMETRY_TOLERANCE
}

/// Slack of the order encoding's cell bounds (the convex solver meets a
/// constraint to about 1e-8).
const ORDER_SLACK: f64 = 1e-8;

/// The order literals of one sample: `levels[i][axis][m − 1]` is "robot i's
/// coordinate along `axis` is at least the order origin plus m levels" (see
/// [`order_origin`] and [`order_step`]).
#[derive(Debug, Clone)]
struct OrderAnchor {
    levels: Vec<[Vec<Lit>; 2]>,
}
