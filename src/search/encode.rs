//! The Boolean side of SMC (paper §IV-A and the Boolean half of §IV-B), in one
//! incremental varisat instance that grows with the horizon.
//!
//! Step variables are shared by every horizon: `π[i][t][j]` (robot i in cell j
//! at step t), exactly one cell per robot and step, Adj between steps, the
//! region and count atoms, and the collision literals (IV.3) — only for pairs
//! of cells closer than ε, since robots in cells ε apart cannot collide.
//! Separations the cells' geometry rules out are excluded up front, with no
//! LP: a direction two cells' boxes cannot meet, opposite directions of a
//! pair on consecutive steps (which share samples) or on the lasso's last
//! step and a step holding its loop's first sample, and cycles of three
//! robots each ahead of the next.
//! What depends on the horizon L — the loop selectors l_k, InLoop, the LTL
//! encoding of Biere et al. (linear, with eventualities) — is added once per L
//! behind an activation literal that is assumed while solving at L. Blocking
//! clauses from certificates stay valid at every later horizon: they speak of
//! constraints whose meaning does not depend on L, and a longer horizon only
//! adds constraints.
//!
//! The LTL part is in negation normal form with one-directional definitions
//! (`[[φ]]_t ⇒` its expansion), which is enough: the formula is asserted
//! positively, and every literal can take its true semantic value.

use crate::ltl::{AreaRef, Atom, Cmp, Formula};
use crate::search::convex::Guard;
use crate::world::{LoopEnd, World};
use std::collections::{HashMap, HashSet};
use varisat::{ExtendFormula, Lit, Solver};

/// A formula in negation normal form, nodes hash-consed by index.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum Node {
    True,
    False,
    Atom(usize, bool), // atom index, positive?
    And(usize, usize),
    Or(usize, usize),
    Next(usize),
    Until(usize, usize),
    Release(usize, usize),
}

/// The formula, flattened in NNF; children come before parents.
struct Nnf {
    nodes: Vec<Node>,
    index: HashMap<Node, usize>,
    atoms: Vec<Atom>,
    root: usize,
}

impl Nnf {
    fn new(f: &Formula) -> Nnf {
        let mut nnf = Nnf {
            nodes: vec![],
            index: HashMap::new(),
            atoms: vec![],
            root: 0,
        };
        nnf.root = nnf.build(f, true);
        nnf
    }
    fn add(&mut self, node: Node) -> usize {
        if let Some(&i) = self.index.get(&node) {
            return i;
        }
        self.nodes.push(node.clone());
        self.index.insert(node, self.nodes.len() - 1);
        self.nodes.len() - 1
    }
    fn build(&mut self, f: &Formula, positive: bool) -> usize {
        let node = match (f, positive) {
            (Formula::True, true) | (Formula::False, false) => Node::True,
            (Formula::False, true) | (Formula::True, false) => Node::False,
            (Formula::Atom(a), p) => {
                let idx = match self.atoms.iter().position(|x| x == a) {
                    Some(i) => i,
                    None => {
                        self.atoms.push(a.clone());
                        self.atoms.len() - 1
                    }
                };
                Node::Atom(idx, p)
            }
            (Formula::Not(g), p) => return self.build(g, !p),
            (Formula::And(a, b), true) | (Formula::Or(a, b), false) => {
                Node::And(self.build(a, positive), self.build(b, positive))
            }
            (Formula::Or(a, b), true) | (Formula::And(a, b), false) => {
                Node::Or(self.build(a, positive), self.build(b, positive))
            }
            (Formula::Next(a), p) => Node::Next(self.build(a, p)),
            (Formula::Until(a, b), true) | (Formula::Release(a, b), false) => {
                Node::Until(self.build(a, positive), self.build(b, positive))
            }
            (Formula::Release(a, b), true) | (Formula::Until(a, b), false) => {
                Node::Release(self.build(a, positive), self.build(b, positive))
            }
        };
        self.add(node)
    }
}

/// Size of the Boolean side, for the statistics.
#[derive(Debug, Clone, Copy, Default)]
pub struct EncodingSize {
    /// Boolean variables created.
    pub variables: usize,
    /// Clauses added (including blocking clauses).
    pub clauses: usize,
}

/// Scores of the four separation literals [x+, x−, y+, y−] of a pair of robots
/// (a < b) at a step, keyed by (a, b, t): higher is preferred.
///
/// Ordered, so that the assumptions built from it, and with them the search,
/// are the same on every run (a `HashMap`'s order changes from process to
/// process, and cross-4 took 142 to 214 iterations depending on it).
pub type SeparationHints = std::collections::BTreeMap<(usize, usize, usize), [f64; 4]>;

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
    nnf: Nnf,
    true_lit: Lit,
    /// `pi[i][t][j]`.
    pi: Vec<Vec<Vec<Lit>>>,
    /// `atom_lits[t][a]`: atom a of the formula at step t.
    atom_lits: Vec<Vec<Lit>>,
    /// Passage literals per (robot, t, from, to): true when the robot moves
    /// from cell `from` at t−1 to the adjacent cell `to` at t.
    passage: HashMap<(usize, usize, usize, usize), Lit>,
    /// Collision literals per (a, b, t): [x+, x−, y+, y−].
    separation: HashMap<(usize, usize, usize), [Lit; 4]>,
    /// Hull literals per (robot, t, hull), in one-robot worlds: implied by
    /// the robot being in any member of the hull at t, so that a
    /// certificate about the hull ([`Guard::InHull`]) blocks every member.
    hull: HashMap<(usize, usize, usize), Lit>,
    /// Bound literals per (robot, t, axis, upper, nanometres), for a lone
    /// robot ([`Guard::Bound`]): implied by every cell and
    /// passage that keeps the robot on that side of the line, and by the
    /// tighter bounds on the same side, so that a certificate of bounds
    /// blocks every proposal whose cells keep the robot there.
    bound: HashMap<(usize, usize, usize, bool, i64), Lit>,
    /// The values those literals take, per axis and side (index
    /// `usize::from(upper)`), ascending; empty where there are none.
    levels: [[Vec<i64>; 2]; 2],
    /// Pairs of cells closer than ε (by id), including (j, j).
    close_cells: Vec<(usize, usize)>,
    /// The same pairs, for lookup.
    close: std::collections::HashSet<(usize, usize)>,
    /// Bounding box [x_min, x_max, y_min, y_max] of each cell's planning
    /// polygon (the cell moved in by the margin; the cell's own box where
    /// that is empty), for the separations the cells' geometry rules out.
    inner_boxes: Vec<[f64; 4]>,
    /// (cell of a, cell of b, direction) among close cells whose separation
    /// those boxes rule out (see [`separation_fits`]).
    separation_cuts: Vec<(usize, usize, usize)>,
    /// The order literals of the last step's last sample (see
    /// [`Encoding::add_order_anchors`]), which the next step's separations
    /// still constrain. `None` for fewer than three robots.
    order_last: Option<OrderAnchor>,
    /// Level 0 of the order encoding along x and y, at or below the
    /// workspace's edge (see [`order_origin`]).
    order_origin: [f64; 2],
    horizons: HashMap<usize, HorizonPart>,
    guard_of: HashMap<Lit, Guard>,
    /// Shift-invariant certificates, relative to step 0, with the first shift they hold at.
    patterns: Vec<(Vec<Guard>, usize)>,
    /// Certificates about the lasso's end that hold at every later horizon
    /// (see [`crate::search::convex::loop_pattern_holds`]), with the first step they may touch.
    loop_patterns: Vec<(Vec<Guard>, usize)>,
    /// Robots with identical dynamics and bounds share a class (the lowest index among them).
    robot_class: Vec<usize>,
    /// Whether each robot starts at an equilibrium (see [`crate::search::convex::starts_at_rest`]).
    at_rest: Vec<bool>,
    /// The world's symmetries: every pattern is learnt with its images.
    symmetries: Vec<crate::search::symmetry::Symmetry>,
    size: EncodingSize,
    /// The literal sets blocked since [`Self::clear_blocked`], to tell which
    /// parts of a proposal the clauses learnt on it already rule out.
    blocked_since: Vec<Vec<Lit>>,
}

impl<'w> Encoding<'w> {
    /// Starts an instance with step 0: every robot in its start cell.
    pub fn new(world: &'w World) -> Encoding<'w> {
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
        let inner_boxes: Vec<[f64; 4]> = world
            .cells
            .iter()
            .map(crate::search::chains::inner_box)
            .collect();
        let eps = crate::search::convex::planned_separation(world);
        let separation_cuts = close_cells
            .iter()
            .flat_map(|&(j, k)| (0..4).map(move |dir| (j, k, dir)))
            .filter(|&(j, k, dir)| !separation_fits(&inner_boxes[j], &inner_boxes[k], dir, eps))
            .collect();
        let levels = bound_levels(world, &inner_boxes);
        let mut enc = Encoding {
            world,
            solver: Solver::new(),
            nnf: Nnf::new(&world.formula),
            true_lit: Lit::from_index(0, true),
            pi: vec![vec![]; world.robots.len()],
            atom_lits: vec![],
            separation: HashMap::new(),
            passage: HashMap::new(),
            close: close_cells.iter().copied().collect(),
            close_cells,
            order_last: None,
            order_origin: [0, 1].map(|axis| order_origin(world, &inner_boxes, axis)),
            separation_cuts,
            inner_boxes,
            horizons: HashMap::new(),
            guard_of: HashMap::new(),
            hull: HashMap::new(),
            bound: HashMap::new(),
            levels,
            patterns: vec![],
            loop_patterns: vec![],
            robot_class: robot_classes(world),
            at_rest: (0..world.robots.len())
                .map(|i| crate::search::convex::starts_at_rest(world, i))
                .collect(),
            symmetries: crate::search::symmetry::world_symmetries(world),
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

    /// Adds step t = steps(): cell literals, exactly-one, Adj from t−1, atoms, collisions.
    fn add_step(&mut self) {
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
        let atoms: Vec<Atom> = self.nnf.atoms.clone();
        let lits: Vec<Lit> = atoms.iter().map(|a| self.atom_literal(a, t)).collect();
        self.atom_lits.push(lits);
        if t > 0 {
            self.add_collisions(t);
        }
        // Shift-invariant certificates that now fit, ending at this step.
        for p in 0..self.patterns.len() {
            let (pattern, first_shift) = &self.patterns[p];
            let span = pattern.iter().map(Guard::time).max().unwrap_or(0);
            if t >= span + first_shift {
                self.block_shifted(p, t - span);
            }
        }
    }

    /// Robot i's bound literals at step t (when the world has
    /// [`Encoding::levels`]): each tighter one implies the next on its
    /// side, each cell its own box's four, and each passage into step t
    /// its strip's at steps t − 1 and t.
    fn add_bounds(&mut self, i: usize, t: usize) {
        let world = self.world;
        if self
            .levels
            .iter()
            .all(|sides| sides.iter().all(Vec::is_empty))
        {
            return;
        }
        for axis in 0..2 {
            for upper in [false, true] {
                let values = self.levels[axis][usize::from(upper)].clone();
                let lits: Vec<Lit> = values.iter().map(|_| self.new_lit()).collect();
                for (&at, &lit) in values.iter().zip(&lits) {
                    self.bound.insert((i, t, axis, upper, at), lit);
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
            let sides = [
                (0, false, b[0]),
                (0, true, b[1]),
                (1, false, b[2]),
                (1, true, b[3]),
            ];
            for (axis, upper, value) in sides {
                let key = (i, t, axis, upper, crate::search::convex::nanometres(value));
                if let Some(&lit) = self.bound.get(&key) {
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

    /// Blocks pattern `p` shifted to start at step `shift` (≥ 1: the start step is fixed, not a guard).
    fn block_shifted(&mut self, p: usize, shift: usize) {
        let lits: Option<Vec<Lit>> = self.patterns[p]
            .0
            .iter()
            .map(|g| self.guard_literal(&g.shifted_forward(shift)))
            .collect();
        if let Some(lits) = lits {
            self.block(&lits);
        }
    }

    /// Learns a certificate that holds at every time shift (see
    /// [`crate::search::convex::shift_invariant_pattern`]), blocking it at every step
    /// built so far and at every step added later. Since it holds from any
    /// start state, it holds as well for every robot with the same dynamics
    /// and bounds: it is learnt for each of them at once (patterns of up to
    /// [`RENAMED_ROBOTS`] robots).
    pub fn add_pattern(&mut self, pattern: Vec<Guard>) {
        let span = pattern.iter().map(Guard::time).max().unwrap_or(0);
        for variant in self.robot_variants(&pattern) {
            // Shifts below the run-in need a start at rest as the history.
            let at_rest = variant
                .iter()
                .all(|g| (0..self.world.robots.len()).all(|i| !g.involves(i) || self.at_rest[i]));
            let first_shift = if at_rest {
                1
            } else {
                crate::search::convex::run_in_steps(self.world)
            };
            self.push_pattern(variant, span, first_shift);
        }
    }

    /// Keeps a pattern for the steps still to come and blocks it at every
    /// shift from `first_shift` that fits the steps built so far.
    fn push_pattern(&mut self, variant: Vec<Guard>, span: usize, first_shift: usize) {
        self.patterns.push((variant, first_shift));
        let p = self.patterns.len() - 1;
        for shift in first_shift..self.steps().saturating_sub(span) {
            self.block_shifted(p, shift);
        }
    }

    /// Learns a certificate that the cells' geometry proves (see
    /// [`crate::search::chains`]): it holds at every step, whatever the dynamics, so
    /// it is blocked at every shift from the first step on.
    pub fn add_geometric_pattern(&mut self, pattern: Vec<Guard>) {
        let span = pattern.iter().map(Guard::time).max().unwrap_or(0);
        for variant in self.robot_variants(&pattern) {
            self.push_pattern(variant, span, 1);
        }
    }

    /// The cells' boxes the geometric tests use (see [`crate::search::chains::inner_box`]).
    pub fn inner_boxes(&self) -> &[[f64; 4]] {
        &self.inner_boxes
    }

    /// The pattern with its robots replaced by every like robot, pair, … (see
    /// [`Self::renamed`]); for a pattern of one robot, each of those
    /// under every symmetry of the world too (see [`crate::search::symmetry`]). The
    /// pattern itself comes first.
    ///
    /// Images of patterns of two robots or more are sound as well, but they
    /// cost more iterations than they saved (cross N = 8 at dwell 4: 39
    /// iterations with the images of one-robot patterns, 71 with those of
    /// pairs too, 45 with none).
    fn robot_variants(&self, pattern: &[Guard]) -> Vec<Vec<Guard>> {
        let mut variants = self.renamed(pattern);
        let robots = (0..self.world.robots.len())
            .filter(|&i| {
                pattern
                    .iter()
                    .any(|g| !matches!(g, Guard::LoopClosure { .. }) && g.involves(i))
            })
            .count();
        if robots != 1 {
            return variants;
        }
        for v in 0..variants.len() {
            for symmetry in &self.symmetries {
                let image: Vec<Guard> = variants[v].iter().map(|g| symmetry.apply(g)).collect();
                if !variants.contains(&image) {
                    variants.push(image);
                }
            }
        }
        variants
    }

    /// The pattern with its robots replaced by every choice of distinct
    /// robots of the same dynamics classes (see [`like_robot_maps`]); the
    /// pattern itself comes first. Patterns of up to [`RENAMED_ROBOTS`]
    /// robots are renamed. A pattern with a loop closure is renamed when it
    /// is about the lasso's end of one robot, or of a pair at dwell > 1:
    /// the robots the closure alone holds are left out of its program (see
    /// `convex::robots_constrained`), so it is that robot's or pair's
    /// program from a free start, the same for every like robot or pair.
    /// (fig1-team N = 6 at dwell 4: 328 → 184 iterations at horizon 28, most
    /// of its certificates being a pair's lasso end.)
    fn renamed(&self, pattern: &[Guard]) -> Vec<Vec<Guard>> {
        let mut involved: Vec<usize> = vec![];
        let mut has_loop = false;
        for g in pattern {
            match *g {
                Guard::InCell { robot, .. }
                | Guard::InHull { robot, .. }
                | Guard::Bound { robot, .. }
                | Guard::Passage { robot, .. } => involved.push(robot),
                Guard::Separation { a, b, .. } => involved.extend([a, b]),
                Guard::LoopClosure { .. } => has_loop = true,
            }
        }
        involved.sort_unstable();
        involved.dedup();
        // A loop closure holds every robot, but one that only it holds can
        // rest apart (see `convex::robots_constrained`): a lasso's end of
        // one robot or a pair is that robot's or pair's program alone.
        // Pairs' only at dwell > 1: at dwell 1 they cost cross N = 7 / 8
        // more iterations (medians over three robot orders 309 → 503 and
        // 383 → 749); and never more robots' (fig1-team N = 6 at dwell 4:
        // 12586 → 18255 programs with those of three robots).
        let most = match (has_loop, self.world.planner.dwell > 1) {
            (false, _) => RENAMED_ROBOTS,
            (true, true) => 2,
            (true, false) => 1,
        };
        // Past two robots the renamings multiply (each blocked at every
        // shift), so a pattern of more is renamed only where they are few.
        let too_many =
            involved.len() > 2 && renamings(&involved, &self.robot_class) > MOST_RENAMINGS;
        if involved.len() > most || too_many {
            return vec![pattern.to_vec()];
        }
        let maps = like_robot_maps(&involved, &self.robot_class);
        let mut variants = vec![pattern.to_vec()];
        let mut seen: HashSet<Vec<Guard>> = variants.iter().cloned().collect();
        for map in maps {
            let v: Vec<Guard> = pattern.iter().map(|g| g.with_robots(&map)).collect();
            if seen.insert(v.clone()) {
                variants.push(v);
            }
        }
        variants
    }

    /// Learns a certificate about the lasso's end that holds at every later
    /// horizon, for every robot of the same dynamics class; its images (other
    /// robots, symmetric cells) are blocked at the current horizon as well,
    /// so that a proposal that meets one of them needs no program of its own
    /// (see [`Self::blocked_within`]).
    pub fn add_loop_pattern(&mut self, pattern: Vec<Guard>) {
        let from = self.loop_patterns.len();
        let horizon = crate::search::convex::loop_closure(&pattern).map(|(h, _)| h);
        for variant in self.robot_variants(&pattern) {
            let at_rest = variant
                .iter()
                .all(|g| (0..self.world.robots.len()).all(|i| !g.involves(i) || self.at_rest[i]));
            let first_step = if at_rest {
                1
            } else {
                crate::search::convex::run_in_steps(self.world)
            };
            self.loop_patterns.push((variant, first_step));
        }
        // The images hold at this horizon too (the pattern itself was
        // learnt on a proposal of it).
        if let Some(horizon) = horizon {
            for p in from + 1..self.loop_patterns.len() {
                self.block_loop_pattern(p, horizon);
            }
        }
    }

    /// As [`Self::add_loop_pattern`], and blocked at its own horizon too
    /// where it fits there: for a pattern proven only from a free start
    /// after the run-in, not on a proposal of this horizon.
    pub fn add_free_loop_pattern(&mut self, pattern: Vec<Guard>) {
        let Some((horizon, _)) = crate::search::convex::loop_closure(&pattern) else {
            return;
        };
        let from = self.loop_patterns.len();
        self.add_loop_pattern(pattern);
        // Its images are blocked at this horizon already; the pattern itself
        // is not, having been learnt on no proposal.
        if from < self.loop_patterns.len() {
            self.block_loop_pattern(from, horizon);
        }
    }

    /// Blocks loop pattern `p` moved to end at `horizon` (at or after its
    /// own), if it fits there.
    fn block_loop_pattern(&mut self, p: usize, horizon: usize) {
        let (pattern, first_step) = &self.loop_patterns[p];
        let Some((at, _)) = crate::search::convex::loop_closure(pattern) else {
            return;
        };
        if horizon < at {
            return;
        }
        let by = (horizon - at) as isize;
        let moved: Option<Vec<Guard>> = pattern.iter().map(|g| g.shifted_with_loop(by)).collect();
        let Some(moved) = moved else { return };
        let fits = moved.iter().all(|g| match *g {
            Guard::LoopClosure { k, .. } => k >= *first_step,
            other => other.time() >= *first_step,
        });
        if !fits {
            return;
        }
        let lits: Option<Vec<Lit>> = moved.iter().map(|g| self.guard_literal(g)).collect();
        if let Some(lits) = lits {
            self.block(&lits);
        }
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
                let lits = self.separation.get(&(a, b, t))?;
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
            } => self.bound.get(&(robot, t, axis, upper, at)).copied(),
            Guard::LoopClosure { horizon, k } => {
                self.horizons.get(&horizon)?.loops.get(k).copied().flatten()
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
        if self.bound.is_empty() {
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

    /// A literal equivalent to "robot i is in area" at step t.
    fn in_area(&mut self, i: usize, area: AreaRef, t: usize) -> Lit {
        let AreaRef::Region(r) = area else {
            return !self.true_lit; // obstacles are outside the cell graph
        };
        let cells: Vec<Lit> = (0..self.world.cells.len())
            .filter(|&j| self.world.cells[j].labels.contains(&r))
            .map(|j| self.pi[i][t][j])
            .collect();
        self.or_equiv(&cells)
    }

    /// A fresh literal o with o ⇔ OR(lits).
    fn or_equiv(&mut self, lits: &[Lit]) -> Lit {
        match lits {
            [] => !self.true_lit,
            [one] => *one,
            _ => {
                let o = self.new_lit();
                let mut c = vec![!o];
                c.extend_from_slice(lits);
                self.clause(&c);
                for &l in lits {
                    self.clause(&[!l, o]);
                }
                o
            }
        }
    }

    /// A fresh literal o with o ⇔ AND(lits).
    fn and_equiv(&mut self, lits: &[Lit]) -> Lit {
        let negated: Vec<Lit> = lits.iter().map(|&l| !l).collect();
        !self.or_equiv(&negated)
    }

    fn atom_literal(&mut self, atom: &Atom, t: usize) -> Lit {
        match atom {
            Atom::In { robot, area } => self.in_area(*robot, *area, t),
            Atom::Count {
                robots,
                area,
                cmp,
                bound,
            } => {
                let xs: Vec<Lit> = robots.iter().map(|&i| self.in_area(i, *area, t)).collect();
                let at_least = self.sequential_counter(&xs);
                // at_least[m] ⇔ count ≥ m, for m = 0..=n+1.
                let ge = |m: usize| at_least[m.min(xs.len() + 1)];
                let k = *bound;
                match cmp {
                    Cmp::Ge => ge(k),
                    Cmp::Gt => ge(k + 1),
                    Cmp::Le => !ge(k + 1),
                    Cmp::Lt => {
                        if k == 0 {
                            !self.true_lit
                        } else {
                            !ge(k)
                        }
                    }
                    Cmp::Eq => {
                        let (a, b) = (ge(k), !ge(k + 1));
                        self.and_equiv(&[a, b])
                    }
                    Cmp::Ne => {
                        let (a, b) = (ge(k), !ge(k + 1));
                        !self.and_equiv(&[a, b])
                    }
                }
            }
        }
    }

    /// Sequential counter (Sinz), both directions: returns o[0..=n+1] with
    /// o[m] ⇔ at least m of `xs` are true.
    fn sequential_counter(&mut self, xs: &[Lit]) -> Vec<Lit> {
        let n = xs.len();
        let (t, f) = (self.true_lit, !self.true_lit);
        // prev[m] for m in 0..=n+1: at least m among the first i inputs.
        let mut prev: Vec<Lit> = (0..=n + 1).map(|m| if m == 0 { t } else { f }).collect();
        for (i, &x) in xs.iter().enumerate() {
            let mut next = vec![t];
            for m in 1..=n + 1 {
                if m > i + 1 {
                    next.push(f);
                    continue;
                }
                // s ⇔ prev[m] ∨ (x ∧ prev[m−1])
                let both = self.and_equiv(&[x, prev[m - 1]]);
                let s = self.or_equiv(&[prev[m], both]);
                next.push(s);
            }
            prev = next;
        }
        prev
    }

    /// Collision literals at step t for every pair of robots (IV.3), required
    /// only when their cells are closer than ε.
    fn add_collisions(&mut self, t: usize) {
        let n = self.world.robots.len();
        let pairs = self.close_cells.clone();
        let cuts = self.separation_cuts.clone();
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
                    if let Some(&before) = self.separation.get(&(a, b, t - 1)) {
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
                self.separation.insert((a, b, t), lits);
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
        let before = self.order_last.take();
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
        self.order_last = Some(at_end);
    }

    /// Fresh order literals for one sample, tied to the cells of `cells_step`.
    fn new_order_anchor(&mut self, cells_step: usize) -> OrderAnchor {
        let world = self.world;
        let step = order_step(world);
        let n = world.robots.len();
        let mut levels = vec![[vec![], vec![]]; n];
        for (i, robot_levels) in levels.iter_mut().enumerate() {
            for (axis, axis_levels) in robot_levels.iter_mut().enumerate() {
                let (origin, end) = (self.order_origin[axis], world.workspace[2 * axis + 1]);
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
                let Some(&lits) = self.separation.get(&(a, b, sep_step)) else {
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
            self.separation[&(x, y, t)][2 * axis]
        } else {
            self.separation[&(y, x, t)][2 * axis + 1]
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

    /// The (cell of a, cell of b, direction) triples among close cells whose
    /// separation the geometry rules out, blocked at every step (for tests
    /// and audits: each must be an infeasible program).
    pub fn geometric_separation_cuts(&self) -> Vec<(usize, usize, usize)> {
        self.separation_cuts.clone()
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
        // Loop selectors and InLoop, exactly as in Biere et al.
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
        let loop_exists = in_loop[l];
        // [[φ]]_t for t in 0..=L+1 (L+1 stands for the loop successor).
        let n_nodes = self.nnf.nodes.len();
        let mut v: Vec<Vec<Lit>> = Vec::with_capacity(n_nodes);
        for node in 0..n_nodes {
            let mut lits: Vec<Lit> = match self.nnf.nodes[node] {
                Node::True => vec![self.true_lit; l + 1],
                Node::False => vec![!self.true_lit; l + 1],
                Node::Atom(a, p) => (0..=l)
                    .map(|t| {
                        let lit = self.atom_lits[t][a];
                        if p {
                            lit
                        } else {
                            !lit
                        }
                    })
                    .collect(),
                _ => (0..=l).map(|_| self.new_lit()).collect(),
            };
            // The successor copy: true only with a loop, and then it implies
            // the value at the loop start.
            let succ = self.new_lit();
            self.clause(&[off, !succ, loop_exists]);
            for (k, lk) in loops.iter().enumerate().skip(1) {
                let lk = lk.expect("loop literal exists for 1..=L");
                self.clause(&[off, !lk, !succ, lits[k]]);
            }
            lits.push(succ);
            v.push(lits);
        }
        for node in 0..n_nodes {
            let me = v[node].clone();
            match self.nnf.nodes[node].clone() {
                Node::True | Node::False | Node::Atom(..) => {}
                Node::And(a, b) => {
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[a][t]]);
                        self.clause(&[off, !me[t], v[b][t]]);
                    }
                }
                Node::Or(a, b) => {
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[a][t], v[b][t]]);
                    }
                }
                Node::Next(a) => {
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[a][t + 1]]);
                    }
                }
                Node::Until(a, b) => {
                    // [[aUb]]_t ⇒ [[b]]_t ∨ ([[a]]_t ∧ [[aUb]]_{t+1})
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[b][t], v[a][t]]);
                        self.clause(&[off, !me[t], v[b][t], me[t + 1]]);
                    }
                    // Eventuality: claimed at the loop successor ⇒ b somewhere in the loop.
                    let mut ev = !self.true_lit; // ⟨⟨F b⟩⟩_0
                    for t in 1..=l {
                        let here = self.new_lit();
                        self.clause(&[off, !here, in_loop[t]]);
                        self.clause(&[off, !here, v[b][t]]);
                        let next = self.new_lit();
                        self.clause(&[off, !next, ev, here]);
                        ev = next;
                    }
                    self.clause(&[off, !me[l + 1], ev]);
                }
                Node::Release(a, b) => {
                    // [[aRb]]_t ⇒ [[b]]_t ∧ ([[a]]_t ∨ [[aRb]]_{t+1})
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[b][t]]);
                        self.clause(&[off, !me[t], v[a][t], me[t + 1]]);
                    }
                }
            }
        }
        let root = v[self.nnf.root][0];
        self.clause(&[off, root]);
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
        for p in 0..self.loop_patterns.len() {
            self.block_loop_pattern(p, horizon);
        }
    }

    /// Separations the loop closure l_k of horizon L rules out, without an
    /// LP. The closure makes the last sample, L·d, the sample (k−1)·d, which
    /// the separations of steps k−1 and k both hold at (and those of step L
    /// at L·d): there, opposite directions of one pair contradict. With
    /// k = 1 that sample is the start, where a direction the starts do not
    /// already keep is refused at step L. Consecutive steps (k ≥ L − 1) are
    /// covered by the clauses of [`Self::add_collisions`].
    fn add_loop_separation_clauses(&mut self, off: Lit, lk: Lit, l: usize, k: usize) {
        let n = self.world.robots.len();
        let eps = crate::search::convex::planned_separation(self.world);
        for a in 0..n {
            for b in a + 1..n {
                let Some(&at_end) = self.separation.get(&(a, b, l)) else {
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
                    let Some(&there) = self.separation.get(&(a, b, s)) else {
                        continue;
                    };
                    for dir in 0..4 {
                        self.clause(&[off, !lk, !at_end[dir], !there[dir ^ 1]]);
                    }
                }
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
        // Separations: only where the robots' cells are closer than ε, and
        // only one of the true literals per pair and step. The others can be
        // flipped to false without breaking a clause (they occur positively
        // only in the at-least-one clauses), so imposing them would only make
        // the convex program needlessly infeasible.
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
                    if !self.close.contains(&(ca, cb)) {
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
                    let best = self.separation[&(a, b, t)]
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

    /// Learns patterns without their images under the world's symmetries
    /// from now on (for measuring what the images buy).
    pub fn forget_symmetries(&mut self) {
        self.symmetries.clear();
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

    /// Whether robots in cells j and k may be closer than ε (so that a
    /// separation literal is required between them).
    pub fn cells_close(&self, j: usize, k: usize) -> bool {
        self.close.contains(&(j, k))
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

/// Robots with the same A, B, bounds and position coordinates get the same class.
/// The values of [`Guard::Bound`] literals, per axis and side, ascending:
/// the sides of every cell's box (`boxes`, its planning polygon's) and of
/// the bounds every cell, hull and passage gives ([`crate::search::convex::bounds_of`]).
/// Only a lone robot has them: its certificates are searched over bounds
/// (see `Search::plan_alone`). Teams keep cells: in a trace of cross
/// N = 2 k = 5 at dwell 1, only 14 of 391 certificates would have been
/// blocked by the bounds of an earlier one (against 304 of 2223 on Table
/// I k = 8, counted the same way).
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

fn robot_classes(world: &World) -> Vec<usize> {
    let same = |a: &crate::world::Robot, b: &crate::world::Robot| {
        a.a == b.a
            && a.b == b.b
            && a.u_max == b.u_max
            && a.x_max == b.x_max
            && a.position_index == b.position_index
    };
    (0..world.robots.len())
        .map(|i| {
            (0..=i)
                .find(|&j| same(&world.robots[i], &world.robots[j]))
                .unwrap_or(i)
        })
        .collect()
}

/// The most robots a learnt pattern is renamed for: a pattern of k robots
/// has n!/(n−k)! renamings among n like robots (1680 of four among eight),
/// each blocked at every shift. Renaming those of three and four robots too
/// (mostly a robot held back by the robots ahead of it) paid: over three
/// robot orders each, fig1-team at dwell 6 took 149.8 → 106.9 s in all its
/// runs and cross N = 5..8 at dwell 1 187 → 140 s.
pub const RENAMED_ROBOTS: usize = 4;

/// The most renamings a pattern of three or four robots is learnt with: the
/// 1680 of four robots among eight like ones, not the 116280 among twenty,
/// whose clauses would swamp the SAT instance.
pub const MOST_RENAMINGS: usize = 2000;

/// How many maps [`like_robot_maps`] gives for `robots`: for each class,
/// s!/(s − m)! for its s robots of which the pattern names m (saturating).
fn renamings(robots: &[usize], class: &[usize]) -> usize {
    let mut count = 1usize;
    let mut classes: Vec<usize> = robots.iter().map(|&r| class[r]).collect();
    classes.sort_unstable();
    classes.dedup();
    for c in classes {
        let size = class.iter().filter(|&&k| k == c).count();
        let named = robots.iter().filter(|&&r| class[r] == c).count();
        for i in 0..named {
            count = count.saturating_mul(size - i);
        }
    }
    count
}

/// Every renaming of `robots` (sorted, distinct) onto distinct robots of the
/// same classes (`class[i]` is robot i's), as maps over all robots (the
/// others fixed), in lexicographic order of the images: the identity is
/// among them.
fn like_robot_maps(robots: &[usize], class: &[usize]) -> Vec<Vec<usize>> {
    fn extend(
        robots: &[usize],
        class: &[usize],
        chosen: &mut Vec<usize>,
        maps: &mut Vec<Vec<usize>>,
    ) {
        let Some(&next) = robots.get(chosen.len()) else {
            let pairs: Vec<(usize, usize)> =
                robots.iter().copied().zip(chosen.iter().copied()).collect();
            maps.push(map_of(class.len(), &pairs));
            return;
        };
        for x in 0..class.len() {
            if class[x] == class[next] && !chosen.contains(&x) {
                chosen.push(x);
                extend(robots, class, chosen, maps);
                chosen.pop();
            }
        }
    }
    let mut maps = vec![];
    extend(robots, class, &mut vec![], &mut maps);
    maps
}

/// A robot renaming: identity except for the given pairs.
fn map_of(n: usize, pairs: &[(usize, usize)]) -> Vec<usize> {
    let mut map: Vec<usize> = (0..n).collect();
    for &(from, to) in pairs {
        map[from] = to;
    }
    map
}

fn part_loops(part: &HorizonPart) -> impl Iterator<Item = Lit> + '_ {
    part.loops.iter().flatten().copied()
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

#[cfg(test)]
mod tests {
    use super::{like_robot_maps, renamings};

    /// The count that decides whether a pattern is renamed is the number of
    /// renamings made, over robots of two classes; each map is injective,
    /// keeps classes, and the identity is among them.
    #[test]
    fn renamings_count_the_like_robot_maps() {
        // Robots 0, 1, 3, 4 of class 0; robots 2, 5 of class 2.
        let class = [0, 0, 2, 0, 0, 2];
        for robots in [
            vec![0],
            vec![0, 1],
            vec![0, 2],
            vec![0, 1, 2],
            vec![0, 1, 3, 5],
        ] {
            let maps = like_robot_maps(&robots, &class);
            assert_eq!(maps.len(), renamings(&robots, &class), "{robots:?}");
            let identity: Vec<usize> = (0..class.len()).collect();
            assert!(maps.contains(&identity), "{robots:?}");
            for map in &maps {
                let mut images: Vec<usize> = robots.iter().map(|&r| map[r]).collect();
                assert!(robots.iter().all(|&r| class[map[r]] == class[r]));
                images.sort_unstable();
                images.dedup();
                assert_eq!(images.len(), robots.len(), "{map:?}");
            }
        }
        // 4·3·2 for three of class 0 and 2 for one of class 2.
        assert_eq!(renamings(&[0, 1, 3, 5], &class), 48);
        // Four of twenty like robots: far past the cap.
        assert_eq!(renamings(&[0, 1, 2, 3], &[0; 20]), 20 * 19 * 18 * 17);
    }
}
