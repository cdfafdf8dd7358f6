//! Patterns: certificates learnt once and blocked wherever they hold again.
//!
//! A certificate whose program does not depend on the start is blocked at
//! every time shift, at the steps built so far and at every step added
//! later; one about the lasso's end at every later horizon. Since such a
//! certificate holds from any start state, it holds as well for every robot
//! with the same dynamics and bounds, so it is learnt with its renamings
//! onto like robots ([`like_robot_maps`]) and, for one robot, with its
//! images under the world's symmetries.

use super::Encoding;
use crate::search::convex::Guard;
use crate::world::World;
use std::collections::HashSet;
use varisat::Lit;

/// The learnt patterns and what renaming them needs.
pub(super) struct Patterns {
    /// Shift-invariant certificates, relative to step 0, with the first shift they hold at.
    shift_invariant: Vec<(Vec<Guard>, usize)>,
    /// Certificates about the lasso's end that hold at every later horizon
    /// (see [`crate::search::convex::loop_pattern_holds`]), with the first step they may touch.
    loop_end: Vec<(Vec<Guard>, usize)>,
    /// Robots with identical dynamics and bounds share a class (the lowest index among them).
    robot_class: Vec<usize>,
    /// Whether each robot starts at an equilibrium (see [`crate::search::convex::starts_at_rest`]).
    at_rest: Vec<bool>,
    /// The world's symmetries: every pattern is learnt with its images.
    symmetries: Vec<crate::search::symmetry::Symmetry>,
}

impl Patterns {
    /// None learnt yet; the robot classes, starts and symmetries of `world`.
    pub(super) fn new(world: &World) -> Patterns {
        Patterns {
            shift_invariant: vec![],
            loop_end: vec![],
            robot_class: robot_classes(world),
            at_rest: (0..world.robots.len())
                .map(|i| crate::search::convex::starts_at_rest(world, i))
                .collect(),
            symmetries: crate::search::symmetry::world_symmetries(world),
        }
    }
}

impl Encoding<'_> {
    /// Blocks the shift-invariant certificates that fit step t now, ending there.
    pub(super) fn block_patterns_ending_at(&mut self, t: usize) {
        for p in 0..self.patterns.shift_invariant.len() {
            let (pattern, first_shift) = &self.patterns.shift_invariant[p];
            let span = pattern.iter().map(Guard::time).max().unwrap_or(0);
            if t >= span + first_shift {
                self.block_shifted(p, t - span);
            }
        }
    }

    /// Blocks pattern `p` shifted to start at step `shift` (≥ 1: the start step is fixed, not a guard).
    fn block_shifted(&mut self, p: usize, shift: usize) {
        let lits: Option<Vec<Lit>> = self.patterns.shift_invariant[p]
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
            let at_rest = variant.iter().all(|g| {
                (0..self.world.robots.len()).all(|i| !g.involves(i) || self.patterns.at_rest[i])
            });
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
        self.patterns.shift_invariant.push((variant, first_shift));
        let p = self.patterns.shift_invariant.len() - 1;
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

    /// The pattern with its robots replaced by every like robot, pair, … (see
    /// [`Self::renamed`]); for a pattern of one robot, each of those
    /// under every symmetry of the world too (see [`crate::search::symmetry`]). The
    /// pattern itself comes first.
    ///
    /// Images of patterns of two robots or more are sound as well, but they
    /// cost more iterations than they save.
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
            for symmetry in &self.patterns.symmetries {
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
        // Pairs' only at dwell > 1, and never more robots': otherwise the
        // renamings cost more iterations and programs than they save.
        let most = match (has_loop, self.world.planner.dwell > 1) {
            (false, _) => RENAMED_ROBOTS,
            (true, true) => 2,
            (true, false) => 1,
        };
        // Past two robots the renamings multiply (each blocked at every
        // shift), so a pattern of more is renamed only where they are few.
        let too_many =
            involved.len() > 2 && renamings(&involved, &self.patterns.robot_class) > MOST_RENAMINGS;
        if involved.len() > most || too_many {
            return vec![pattern.to_vec()];
        }
        let maps = like_robot_maps(&involved, &self.patterns.robot_class);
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
        let from = self.patterns.loop_end.len();
        let horizon = crate::search::convex::loop_closure(&pattern).map(|(h, _)| h);
        for variant in self.robot_variants(&pattern) {
            let at_rest = variant.iter().all(|g| {
                (0..self.world.robots.len()).all(|i| !g.involves(i) || self.patterns.at_rest[i])
            });
            let first_step = if at_rest {
                1
            } else {
                crate::search::convex::run_in_steps(self.world)
            };
            self.patterns.loop_end.push((variant, first_step));
        }
        // The images hold at this horizon too (the pattern itself was
        // learnt on a proposal of it).
        if let Some(horizon) = horizon {
            for p in from + 1..self.patterns.loop_end.len() {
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
        let from = self.patterns.loop_end.len();
        self.add_loop_pattern(pattern);
        // Its images are blocked at this horizon already; the pattern itself
        // is not, having been learnt on no proposal.
        if from < self.patterns.loop_end.len() {
            self.block_loop_pattern(from, horizon);
        }
    }

    /// Blocks every loop pattern at a new horizon, where it fits.
    pub(super) fn block_loop_patterns_at(&mut self, horizon: usize) {
        for p in 0..self.patterns.loop_end.len() {
            self.block_loop_pattern(p, horizon);
        }
    }

    /// Blocks loop pattern `p` moved to end at `horizon` (at or after its
    /// own), if it fits there.
    fn block_loop_pattern(&mut self, p: usize, horizon: usize) {
        let (pattern, first_step) = &self.patterns.loop_end[p];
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

    /// Learns patterns without their images under the world's symmetries
    /// from now on (for measuring what the images buy).
    pub fn forget_symmetries(&mut self) {
        self.patterns.symmetries.clear();
    }
}

/// Robots with the same A, B, bounds and position coordinates get the same class.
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
/// (mostly a robot held back by the robots ahead of it) pays for the
/// clauses on teams of like robots.
pub const RENAMED_ROBOTS: usize = 4;

/// The most renamings a pattern of three or four robots is learnt with: the
/// 1680 of four robots among eight like ones, not the 116280 among twenty,
/// whose clauses would swamp the SAT instance.
pub const MOST_RENAMINGS: usize = 2000;

/// How many maps [`like_robot_maps`] gives for `robots`: for each class,
/// s!/(s − m)! for its s robots of which the pattern names m (saturating).
pub(super) fn renamings(robots: &[usize], class: &[usize]) -> usize {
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
pub(super) fn like_robot_maps(robots: &[usize], class: &[usize]) -> Vec<Vec<usize>> {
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
