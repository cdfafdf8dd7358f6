//! The rows of one program: its variables' layout ([`Layout`]), the
//! unguarded rows every proposal shares (dynamics, the start state, the
//! state, input and workspace bounds) and each guard's rows. Rows are
//! built as plain (terms, right-hand side, guard) triples so that the
//! program can be split into blocks and its Farkas ray read back per guard.

use super::guards::{metres_of, passage_strip, planned_separation, Guard};
use super::Trajectory;
use crate::world::World;

/// Variable layout of one LP: per robot, x_0..x_T then u_0..u_{T−1}, then (with
/// the objective) s_0..s_{T−1} with |u| ≤ s.
pub(super) struct Layout {
    /// Fine steps: the Boolean horizon times the dwell.
    pub(super) horizon: usize,
    /// The Boolean horizon (guards beyond it are skipped).
    pub(super) steps: usize,
    pub(super) dwell: usize,
    pub(super) robots: Vec<usize>,
    pub(super) offset: Vec<usize>,
    pub(super) n_vars: usize,
    pub(super) with_objective: bool,
    /// Slack variables of softened separations (empty unless softened), each
    /// with cost 1 in the objective.
    pub(super) slacks: std::ops::Range<usize>,
}

impl Layout {
    pub(super) fn new(
        world: &World,
        steps: usize,
        robots: &[usize],
        with_objective: bool,
    ) -> Layout {
        let dwell = world.planner.dwell;
        let horizon = steps * dwell;
        let mut offset = vec![usize::MAX; world.robots.len()];
        let mut n_vars = 0;
        for &i in robots {
            let r = &world.robots[i];
            offset[i] = n_vars;
            n_vars += (horizon + 1) * r.state_dim() + horizon * r.input_dim();
            if with_objective {
                n_vars += horizon * r.input_dim();
            }
        }
        Layout {
            horizon,
            steps,
            dwell,
            robots: robots.to_vec(),
            offset,
            n_vars,
            with_objective,
            slacks: n_vars..n_vars,
        }
    }
    pub(super) fn x(&self, world: &World, i: usize, t: usize, k: usize) -> usize {
        self.offset[i] + t * world.robots[i].state_dim() + k
    }
    pub(super) fn u(&self, world: &World, i: usize, t: usize, k: usize) -> usize {
        let r = &world.robots[i];
        self.offset[i] + (self.horizon + 1) * r.state_dim() + t * r.input_dim() + k
    }
    pub(super) fn s(&self, world: &World, i: usize, t: usize, k: usize) -> usize {
        let r = &world.robots[i];
        self.offset[i] + (self.horizon + 1) * r.state_dim() + (self.horizon + t) * r.input_dim() + k
    }
    /// What variable `v` is; `None` for the objective's |u| bounds and the
    /// slacks, which mean something in this program only.
    pub(super) fn key(&self, world: &World, v: usize) -> Option<VarKey> {
        let &robot = self
            .robots
            .iter()
            .filter(|&&i| self.offset[i] <= v)
            .max_by_key(|&&i| self.offset[i])?;
        let r = &world.robots[robot];
        let (n, m) = (r.state_dim(), r.input_dim());
        let local = v - self.offset[robot];
        let states = (self.horizon + 1) * n;
        if local < states {
            return Some(VarKey {
                robot,
                input: false,
                t: local / n,
                k: local % n,
            });
        }
        let local = local - states;
        (local < self.horizon * m).then(|| VarKey {
            robot,
            input: true,
            t: local / m,
            k: local % m,
        })
    }
    pub(super) fn pos(&self, world: &World, i: usize, t: usize, axis: usize) -> usize {
        self.x(world, i, t, world.robots[i].position_index[axis])
    }
    /// The fine samples of Boolean step t ≥ 1: the `dwell` samples ending at t·dwell.
    pub(super) fn samples(&self, t: usize) -> std::ops::RangeInclusive<usize> {
        (t - 1) * self.dwell + 1..=t * self.dwell
    }
}

/// What a variable of a program is, whatever the program's horizon and
/// robots: so that a solution of one program can be tried on another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct VarKey {
    pub(super) robot: usize,
    /// An input u_t rather than a state x_t.
    pub(super) input: bool,
    /// The sample.
    pub(super) t: usize,
    /// The component of the state or input.
    pub(super) k: usize,
}

/// One row: (variable, coefficient) terms, right-hand side, and the guard it belongs to.
pub(super) type Row = (Vec<(usize, f64)>, f64, Option<usize>);

/// Rows of `Ax + s = b`: equalities first (zero cone), then `a·x ≤ b` rows.
#[derive(Default)]
pub(super) struct Rows {
    pub(super) eq: Vec<Row>,
    pub(super) le: Vec<Row>,
}

impl Rows {
    pub(super) fn eq(&mut self, terms: Vec<(usize, f64)>, rhs: f64, guard: Option<usize>) {
        self.eq.push((terms, rhs, guard));
    }
    pub(super) fn le(&mut self, terms: Vec<(usize, f64)>, rhs: f64, guard: Option<usize>) {
        self.le.push((terms, rhs, guard));
    }
}

/// The samples a [`Guard::Bound`] at step `t` holds: the step's, or the
/// start's at step 0 (a passage's first sample, at dwell 1).
fn bound_samples(layout: &Layout, t: usize) -> std::ops::RangeInclusive<usize> {
    if t == 0 {
        0..=0
    } else {
        layout.samples(t)
    }
}

/// Per robot and sample (at [`held_index`]), whether a guard keeps the
/// robot's position in a cell or a hull there. Every cell and hull lies in
/// the workspace (and a [`Guard::Bound`] is a side of one), so their rows
/// imply the workspace's, which are left out there: the same feasible
/// set with fewer rows, so each program is cheaper. The Farkas rays change
/// with the rows, and with them the search's path.
///
/// Per side, in the workspace rows' order (x ≤, x ≥, y ≤, y ≥): a
/// [`Guard::Bound`] holds one side, a cell or hull all four.
pub(super) fn held_in_place(world: &World, layout: &Layout, guards: &[Guard]) -> Vec<[bool; 4]> {
    let mut held = vec![[false; 4]; world.robots.len() * (layout.horizon + 1)];
    for guard in guards {
        // A bound holds its step's samples, or sample 0 at step 0 (a
        // passage's first sample, at dwell 1).
        let (robot, t, samples, sides) = match *guard {
            Guard::InCell { robot, t, .. } | Guard::InHull { robot, t, .. } => {
                (robot, t, layout.samples(t), [true; 4])
            }
            Guard::Bound {
                robot,
                t,
                axis,
                upper,
                ..
            } => {
                let mut sides = [false; 4];
                sides[2 * axis + usize::from(!upper)] = true;
                (robot, t, bound_samples(layout, t), sides)
            }
            _ => continue,
        };
        if t > layout.steps || layout.offset[robot] == usize::MAX {
            continue;
        }
        for s in samples {
            let h = &mut held[held_index(layout, robot, s)];
            for (h, side) in h.iter_mut().zip(sides) {
                *h |= side;
            }
        }
    }
    held
}

/// Where robot `i`'s sample `s` is in [`held_in_place`]'s answer.
fn held_index(layout: &Layout, i: usize, s: usize) -> usize {
    i * (layout.horizon + 1) + s
}

/// Dynamics (II.1), initial state and bounds (IV.1), and the ℓ1 epigraph;
/// the workspace's bounds on a position except where `held` (from
/// [`held_in_place`], or empty) says a guard keeps it in a cell or hull.
pub(super) fn base_rows(
    world: &World,
    layout: &Layout,
    free_start: bool,
    held: &[[bool; 4]],
    rows: &mut Rows,
) {
    for &i in &layout.robots {
        let r = &world.robots[i];
        let (n, m) = (r.state_dim(), r.input_dim());
        if !free_start {
            for k in 0..n {
                rows.eq(vec![(layout.x(world, i, 0, k), 1.0)], r.x0[k], None);
            }
        }
        for t in 0..layout.horizon {
            // x_{t+1} − A x_t − B u_t = 0
            for k in 0..n {
                let mut terms = vec![(layout.x(world, i, t + 1, k), 1.0)];
                for c in 0..n {
                    let a = r.a[(k, c)];
                    if a != 0.0 {
                        terms.push((layout.x(world, i, t, c), -a));
                    }
                }
                for c in 0..m {
                    let b = r.b[(k, c)];
                    if b != 0.0 {
                        terms.push((layout.u(world, i, t, c), -b));
                    }
                }
                rows.eq(terms, 0.0, None);
            }
            for c in 0..m {
                let u = layout.u(world, i, t, c);
                if layout.with_objective {
                    let s = layout.s(world, i, t, c);
                    rows.le(vec![(u, 1.0), (s, -1.0)], 0.0, None);
                    rows.le(vec![(u, -1.0), (s, -1.0)], 0.0, None);
                    rows.le(vec![(s, 1.0)], r.u_max, None);
                } else {
                    rows.le(vec![(u, 1.0)], r.u_max, None);
                    rows.le(vec![(u, -1.0)], r.u_max, None);
                }
            }
        }
        let first_bounded = if free_start { 0 } else { 1 };
        for t in first_bounded..=layout.horizon {
            for k in 0..n {
                if r.position_index.contains(&k) {
                    continue;
                }
                let x = layout.x(world, i, t, k);
                rows.le(vec![(x, 1.0)], r.x_max, None);
                rows.le(vec![(x, -1.0)], r.x_max, None);
            }
            // Positions stay in the workspace whatever the cells say; this keeps
            // every LP bounded and prefix LPs meaningful. Where a cell or hull
            // holds the robot, its rows do it.
            let held = held
                .get(held_index(layout, i, t))
                .copied()
                .unwrap_or([false; 4]);
            let [xmin, xmax, ymin, ymax] = world.workspace;
            let (px, py) = (layout.pos(world, i, t, 0), layout.pos(world, i, t, 1));
            let sides = [
                (px, 1.0, xmax),
                (px, -1.0, -xmin),
                (py, 1.0, ymax),
                (py, -1.0, -ymin),
            ];
            for ((v, sign, bound), held) in sides.into_iter().zip(held) {
                if !held {
                    rows.le(vec![(v, sign)], bound, None);
                }
            }
        }
    }
}

pub(super) fn guard_rows(world: &World, layout: &Layout, guard: &Guard, g: usize, rows: &mut Rows) {
    if guard.time() > layout.steps {
        return;
    }
    let included = |i: usize| layout.offset[i] != usize::MAX;
    match *guard {
        Guard::InCell { robot, t, cell } => {
            if !included(robot) {
                return;
            }
            for s in layout.samples(t) {
                let (px, py) = (
                    layout.pos(world, robot, s, 0),
                    layout.pos(world, robot, s, 1),
                );
                for h in &world.cells[cell].inner {
                    rows.le(
                        vec![(px, h.normal[0]), (py, h.normal[1])],
                        h.offset,
                        Some(g),
                    );
                }
            }
        }
        Guard::InHull { robot, t, hull } => {
            if !included(robot) {
                return;
            }
            let hull = &world.hulls[hull];
            for s in layout.samples(t) {
                let (px, py) = (
                    layout.pos(world, robot, s, 0),
                    layout.pos(world, robot, s, 1),
                );
                for h in &hull.inner {
                    rows.le(
                        vec![(px, h.normal[0]), (py, h.normal[1])],
                        h.offset,
                        Some(g),
                    );
                }
            }
        }
        Guard::Passage { robot, t, from, to } => {
            if !included(robot) {
                return;
            }
            let Some(strip) = passage_strip(world, from, to) else {
                return;
            };
            for s in [(t - 1) * layout.dwell, (t - 1) * layout.dwell + 1] {
                let (px, py) = (
                    layout.pos(world, robot, s, 0),
                    layout.pos(world, robot, s, 1),
                );
                for (normal, offset) in strip {
                    rows.le(vec![(px, normal[0]), (py, normal[1])], offset, Some(g));
                }
            }
        }
        Guard::Bound {
            robot,
            t,
            axis,
            upper,
            at,
        } => {
            if !included(robot) {
                return;
            }
            let value = metres_of(at);
            for s in bound_samples(layout, t) {
                let p = layout.pos(world, robot, s, axis);
                if upper {
                    rows.le(vec![(p, 1.0)], value, Some(g));
                } else {
                    rows.le(vec![(p, -1.0)], -value, Some(g));
                }
            }
        }
        Guard::LoopClosure { horizon, k } => {
            for &i in &layout.robots {
                for c in 0..world.robots[i].state_dim() {
                    let terms = vec![
                        (layout.x(world, i, horizon * layout.dwell, c), 1.0),
                        (layout.x(world, i, (k - 1) * layout.dwell, c), -1.0),
                    ];
                    rows.eq(terms, 0.0, Some(g));
                }
            }
        }
        Guard::Separation {
            a,
            b,
            t,
            axis,
            positive,
        } => {
            if !included(a) || !included(b) {
                return;
            }
            // sign (p_a − p_b) ≥ ε  ⇔  −sign p_a + sign p_b ≤ −ε
            let sign = if positive { 1.0 } else { -1.0 };
            // One sample beyond the step on both sides: every pair of
            // consecutive samples then shares a separating direction, so the
            // robots cannot pass through each other between samples.
            let first = (t - 1) * layout.dwell;
            let last = (t * layout.dwell + 1).min(layout.horizon);
            for s in first..=last {
                let terms = vec![
                    (layout.pos(world, a, s, axis), -sign),
                    (layout.pos(world, b, s, axis), sign),
                ];
                rows.le(terms, -planned_separation(world), Some(g));
            }
        }
    }
}

/// Whether the robots' own solutions (`alone[i]`, each feasible for robot
/// i's own guards from the plan's start, over the same samples) keep every
/// separation of `guards` between two of `robots`, at every sample its
/// rows hold: then together they are a feasible point of the program over
/// those robots, and it need not be solved. False when one of `robots`
/// has no solution.
pub fn separations_kept(
    world: &World,
    guards: &[Guard],
    robots: &[usize],
    alone: &[Option<&Trajectory>],
) -> bool {
    if !robots
        .iter()
        .all(|&i| matches!(alone.get(i), Some(Some(_))))
    {
        return false;
    }
    let needed = planned_separation(world);
    let dwell = world.planner.dwell;
    guards.iter().all(|g| {
        let Guard::Separation {
            a,
            b,
            t,
            axis,
            positive,
        } = *g
        else {
            return true;
        };
        if !robots.contains(&a) || !robots.contains(&b) {
            return true;
        }
        let (Some(Some(ta)), Some(Some(tb))) = (alone.get(a), alone.get(b)) else {
            return false;
        };
        let (sa, sb) = (&ta.states[a], &tb.states[b]);
        let horizon = sa.len().min(sb.len()).saturating_sub(1);
        let sign = if positive { 1.0 } else { -1.0 };
        // The samples of the separation's rows (see `guard_rows`).
        let (first, last) = ((t - 1) * dwell, (t * dwell + 1).min(horizon));
        first <= last
            && (first..=last).all(|s| {
                let pa = world.robots[a].position(&sa[s]);
                let pb = world.robots[b].position(&sb[s]);
                sign * (pa[axis] - pb[axis]) >= needed
            })
    })
}
