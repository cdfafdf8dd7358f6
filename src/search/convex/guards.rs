//! The guard vocabulary: what each guard literal of the Boolean encoding
//! asks of the robots' motion ([`Guard`]), and the few facts of the world's
//! geometry that fix its rows — the separation kept between robots, the
//! strip a passage crosses, and a box's sides as bounds on one coordinate.
//! The encoding, the analogies and the symmetry all speak this vocabulary,
//! so it stands apart from the programs built from it.

use crate::world::World;

/// The convex meaning of one guard literal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Guard {
    /// Robot `robot`'s position at step `t` lies in the planning polygon of `cell`.
    InCell {
        /// Robot index.
        robot: usize,
        /// Step.
        t: usize,
        /// Cell id.
        cell: usize,
    },
    /// Robot `robot`'s position at step `t` lies in hull `hull`
    /// ([`crate::world::World::hulls`]): "in a cell" relaxed at a step
    /// whose cell the mission does not care about (see [`crate::search::relax`]).
    /// Its literal is implied by each member's: every member's planning
    /// polygon lies in the hull, so a certificate naming it is sound for
    /// them all.
    InHull {
        /// Robot index.
        robot: usize,
        /// Step.
        t: usize,
        /// Index into [`crate::world::World::hulls`].
        hull: usize,
    },
    /// Robot `robot` crosses from cell `from` at step t−1 to cell `to` at
    /// step t: the last sample of step t−1 and the first of step t both lie
    /// in the strip across the cells' shared edge (moved in by the margin),
    /// so that the motion between them stays in the two cells and cannot cut
    /// an obstacle's corner.
    Passage {
        /// Robot index.
        robot: usize,
        /// The step entered.
        t: usize,
        /// Cell left.
        from: usize,
        /// Cell entered.
        to: usize,
    },
    /// Robot `robot`'s coordinate `axis` at step `t` is at most (`upper`)
    /// or at least `at` nanometres at every sample of the step: one side
    /// of a cell's, hull's or passage strip's box, for a lone robot (see
    /// [`bounds_of`]). A certificate of such bounds holds for every cell
    /// on the same side of that line, not only the proposal's cell, so one
    /// clause blocks a robot that was as far behind or further: its literal
    /// is implied by every cell, hull and passage that keeps the robot
    /// there. The value is kept in whole nanometres so that the guard can
    /// be hashed; every bound of the world lies on that grid to within
    /// half a nanometre, far below the solver's tolerances and the
    /// re-check's 1e-6.
    Bound {
        /// Robot index.
        robot: usize,
        /// Step.
        t: usize,
        /// 0 for x, 1 for y.
        axis: usize,
        /// `true`: coordinate ≤ value; `false`: coordinate ≥ value.
        upper: bool,
        /// The value, in nanometres.
        at: i64,
    },
    /// The lasso closes: x_L = x_{k−1} for every robot, with L = `horizon`.
    LoopClosure {
        /// The horizon L this loop literal belongs to.
        horizon: usize,
        /// The loop start k (1 ≤ k ≤ L).
        k: usize,
    },
    /// `sign · (p_a[axis] − p_b[axis]) ≥ ε` at step `t` (one of the 2w literals of IV.3).
    Separation {
        /// First robot (a < b).
        a: usize,
        /// Second robot.
        b: usize,
        /// Step.
        t: usize,
        /// 0 for x, 1 for y.
        axis: usize,
        /// +1 or −1.
        positive: bool,
    },
}

/// The loop closure among `guards`, as (horizon, loop start k): a
/// proposal or a lasso's end has at most one.
pub fn loop_closure<'a>(guards: impl IntoIterator<Item = &'a Guard>) -> Option<(usize, usize)> {
    guards.into_iter().find_map(|g| match *g {
        Guard::LoopClosure { horizon, k } => Some((horizon, k)),
        _ => None,
    })
}

impl Guard {
    /// The last step whose variables the guard's rows touch.
    pub fn time(&self) -> usize {
        match *self {
            Guard::InCell { t, .. }
            | Guard::InHull { t, .. }
            | Guard::Separation { t, .. }
            | Guard::Bound { t, .. }
            | Guard::Passage { t, .. } => t,
            Guard::LoopClosure { horizon, .. } => horizon,
        }
    }

    /// The same constraint `by` steps earlier (loop closures are returned unchanged).
    pub fn shifted_back(&self, by: usize) -> Guard {
        let mut g = *self;
        match &mut g {
            Guard::InCell { t, .. }
            | Guard::InHull { t, .. }
            | Guard::Separation { t, .. }
            | Guard::Bound { t, .. }
            | Guard::Passage { t, .. } => *t -= by,
            Guard::LoopClosure { .. } => {}
        }
        g
    }

    /// The same constraint `by` steps later (loop closures are returned unchanged).
    pub fn shifted_forward(&self, by: usize) -> Guard {
        let mut g = *self;
        match &mut g {
            Guard::InCell { t, .. }
            | Guard::InHull { t, .. }
            | Guard::Separation { t, .. }
            | Guard::Bound { t, .. }
            | Guard::Passage { t, .. } => *t += by,
            Guard::LoopClosure { .. } => {}
        }
        g
    }

    /// The same constraint `by` steps later, a loop closure included (its
    /// horizon and loop start both move): the lasso's end shifted in time.
    pub fn shifted_with_loop(&self, by: isize) -> Option<Guard> {
        let move_by = |t: usize| usize::try_from(t as isize + by).ok();
        let mut g = *self;
        match &mut g {
            Guard::InCell { t, .. }
            | Guard::InHull { t, .. }
            | Guard::Separation { t, .. }
            | Guard::Bound { t, .. }
            | Guard::Passage { t, .. } => *t = move_by(*t)?,
            Guard::LoopClosure { horizon, k } => {
                *horizon = move_by(*horizon)?;
                *k = move_by(*k).filter(|&k| k >= 1)?;
            }
        }
        Some(g)
    }

    /// The same constraint with robot r renamed `map[r]` (a separation keeps a < b
    /// by swapping its robots and flipping its sign).
    pub fn with_robots(&self, map: &[usize]) -> Guard {
        match *self {
            Guard::InCell { robot, t, cell } => Guard::InCell {
                robot: map[robot],
                t,
                cell,
            },
            Guard::InHull { robot, t, hull } => Guard::InHull {
                robot: map[robot],
                t,
                hull,
            },
            Guard::Passage { robot, t, from, to } => Guard::Passage {
                robot: map[robot],
                t,
                from,
                to,
            },
            Guard::Bound {
                robot,
                t,
                axis,
                upper,
                at,
            } => Guard::Bound {
                robot: map[robot],
                t,
                axis,
                upper,
                at,
            },
            Guard::LoopClosure { .. } => *self,
            Guard::Separation {
                a,
                b,
                t,
                axis,
                positive,
            } => {
                let (a, b) = (map[a], map[b]);
                if a < b {
                    Guard::Separation {
                        a,
                        b,
                        t,
                        axis,
                        positive,
                    }
                } else {
                    Guard::Separation {
                        a: b,
                        b: a,
                        t,
                        axis,
                        positive: !positive,
                    }
                }
            }
        }
    }

    /// Whether the guard constrains robot `i`.
    pub fn involves(&self, i: usize) -> bool {
        match *self {
            Guard::InCell { robot, .. }
            | Guard::InHull { robot, .. }
            | Guard::Bound { robot, .. }
            | Guard::Passage { robot, .. } => robot == i,
            Guard::LoopClosure { .. } => true,
            Guard::Separation { a, b, .. } => a == i || b == i,
        }
    }
}

/// The guards (indices) of `robots`: their own, the loop closure and the
/// separations between two of them.
pub fn guards_among(guards: &[Guard], robots: &[usize]) -> Vec<usize> {
    (0..guards.len())
        .filter(|&g| match guards[g] {
            Guard::Separation { a, b, .. } => robots.contains(&a) && robots.contains(&b),
            other => robots.iter().any(|&i| other.involves(i)),
        })
        .collect()
}

/// Extra separation the plan keeps beyond ε, in metres: between two samples
/// the motion bends away from the chord (by at most ū·dt²/8 per robot for a
/// double integrator, 0.006 m at the shipped bounds) and tracking adds its
/// error, so a plan exactly ε apart at its samples comes closer in between.
pub const SEPARATION_SLACK: f64 = 0.02;

/// The ∞-norm separation the planner asks of robots in nearby cells.
pub fn planned_separation(world: &World) -> f64 {
    world.epsilon + SEPARATION_SLACK
}

/// The two half-planes `(normal, offset)`, `normal · p ≤ offset`, of the
/// strip across cells `from` and `to`'s shared edge, moved in by the
/// margin at both ends, in which a [`Guard::Passage`] keeps the samples on
/// both sides of the crossing; `None` when the cells share no edge.
pub(super) fn passage_strip(world: &World, from: usize, to: usize) -> Option<[([f64; 2], f64); 2]> {
    let (e1, e2) = world.cells[from]
        .polygon
        .shared_segment(&world.cells[to].polygon)?;
    let len = ((e2[0] - e1[0]).powi(2) + (e2[1] - e1[1]).powi(2)).sqrt();
    let u = [(e2[0] - e1[0]) / len, (e2[1] - e1[1]) / len];
    let m = world.planner.margin;
    // (p − e1)·u ≥ m and (e2 − p)·u ≥ m, i.e. −u·p ≤ −(u·e1 + m) and u·p ≤ u·e2 − m.
    let (u1, u2) = (u[0] * e1[0] + u[1] * e1[1], u[0] * e2[0] + u[1] * e2[1]);
    Some([([-u[0], -u[1]], -(u1 + m)), (u, u2 - m)])
}

/// A length in whole nanometres, as [`Guard::Bound`] keeps it.
pub fn nanometres(value: f64) -> i64 {
    (value * 1e9).round() as i64
}

/// The length in metres of one kept in whole nanometres ([`nanometres`]).
pub fn metres_of(nanometres: i64) -> f64 {
    nanometres as f64 * 1e-9
}

/// The [`Guard::Bound`]s of one half-plane `normal · p ≤ offset` of robot
/// `robot` at step `t`, when it bounds one axis alone.
fn bound_of(robot: usize, t: usize, normal: [f64; 2], offset: f64) -> Option<Guard> {
    let axis = match (normal[0] != 0.0, normal[1] != 0.0) {
        (true, false) => 0,
        (false, true) => 1,
        _ => return None,
    };
    let n = normal[axis];
    Some(Guard::Bound {
        robot,
        t,
        axis,
        upper: n > 0.0,
        at: nanometres(offset / n),
    })
}

/// The guard as bounds on one coordinate each ([`Guard::Bound`]), when
/// every row it adds is one: a cell or hull that is an axis-aligned box,
/// or the strip of a passage across an axis-aligned edge at dwell 1
/// (where its two samples are two steps'). The program is the same, row
/// for row; but a certificate's search can then keep one side of a box
/// and drop the other, and its clause holds for every cell on that side.
/// `None` for any other guard.
pub fn bounds_of(world: &World, guard: &Guard) -> Option<Vec<Guard>> {
    let planes = |robot: usize, t: usize, planes: &[crate::world::HalfPlane]| {
        planes
            .iter()
            .map(|h| bound_of(robot, t, h.normal, h.offset))
            .collect::<Option<Vec<Guard>>>()
    };
    match *guard {
        Guard::InCell { robot, t, cell } => planes(robot, t, &world.cells[cell].inner),
        Guard::InHull { robot, t, hull } => planes(robot, t, &world.hulls[hull].inner),
        Guard::Passage { robot, t, from, to } if world.planner.dwell == 1 => {
            let strip = passage_strip(world, from, to)?;
            [t - 1, t]
                .into_iter()
                .flat_map(|s| strip.map(|(normal, offset)| bound_of(robot, s, normal, offset)))
                .collect()
        }
        _ => None,
    }
}
