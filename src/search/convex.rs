//! The convex side of SMC (paper §IV-B): for a horizon L and a set of true
//! guard literals, the linear program over the robots' states and inputs, its
//! solution by clarabel, and — when it is infeasible — a small infeasibility
//! certificate (a subset of the guards whose constraints cannot hold together).
//!
//! The unguarded part is the same for every proposal: dynamics, the initial
//! state and the state and input bounds (IV.1). Each [`Guard`] adds rows:
//! a robot inside a cell (IV.2), a loop closure x_L = x_{k−1} (IV.2), one
//! separating half-plane between two robots (IV.3, kept one sample beyond
//! its step and with [`SEPARATION_SLACK`] beyond ε), or a passage between two
//! cells (not in the paper: it keeps the motion between two samples inside
//! the cells, so that executed plans do not cut obstacle corners).
//!
//! Certificates: the Farkas ray clarabel returns for an infeasible LP is dense
//! (an interior-point method), so rows are picked by relative weight, the pick
//! is confirmed by re-solving it alone, and a deletion filter shrinks it to an
//! irreducible set (in a world of one robot, the shortest infeasible run of
//! rows ranked by weight instead; see `shrink`). Before that, the problem is
//! cut down cheaply: each robot alone first (decomposition), then the
//! shortest infeasible prefix of time (the dynamics are causal, so later
//! constraints cannot matter to it).

mod block_solver;

use crate::world::World;
use block_solver::{BlockOutcome, BlockProgram, SolverCache};
use std::time::{Duration, Instant};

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

/// A solved trajectory: per robot, states x_0..x_T and inputs u_0..u_{T−1},
/// with T = L · dwell samples.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// `states[i][t]` is robot i's state at step t.
    pub states: Vec<Vec<Vec<f64>>>,
    /// `inputs[i][t]` is robot i's input over step t.
    pub inputs: Vec<Vec<Vec<f64>>>,
}

/// What one LP solve said.
#[derive(Debug, Clone)]
pub enum LpOutcome {
    /// Feasible, with the solution (for the robots asked about; others empty).
    Feasible(Trajectory),
    /// Infeasible; `weights[g]` is the Farkas weight of guard g (largest |z| over its rows).
    Infeasible {
        /// Per-guard weight, same order as the guards passed in.
        weights: Vec<f64>,
    },
    /// The solver gave no usable answer (numerical trouble); treated as infeasible
    /// by the caller only after confirmation.
    Failed(String),
}

/// What a program was solved for: the stage of the search that asked for
/// it, so that a run's programs and convex seconds can be told apart
/// (`examples/progress` prints them) before a stage is tuned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Purpose {
    /// Anything not named below (tests, direct callers).
    #[default]
    Other,
    /// The earliest-arrival cuts.
    ReachabilityCut,
    /// A lone robot's proposal (relaxed or not), all but its last step first.
    Proposal,
    /// A lone robot's proposal without its steps after ψ is decided.
    PsiDecided,
    /// A team's proposal: each robot alone, pairs, chains, the team, and
    /// the softened separations.
    Team,
    /// A certificate's shortest infeasible prefix.
    CertificatePrefix,
    /// A certificate's lasso end from a free start.
    CertificateFreeLoop,
    /// A certificate's windows from a free start.
    CertificateFreeWindow,
    /// A certificate window's first step.
    CertificateWindowStart,
    /// Cutting a window down: Farkas weights, ranked run, deletion filter.
    CertificateShrink,
    /// The free-start test that makes a certificate shift-invariant.
    CertificateShiftTest,
    /// Loop patterns at every later horizon.
    LoopPattern,
    /// A remembered certificate's variant, tested before a lone robot's
    /// proposal is solved ([`crate::search::analogy`]).
    Analogy,
}

impl Purpose {
    /// A short name, for tables.
    pub fn name(self) -> &'static str {
        match self {
            Purpose::Other => "other",
            Purpose::ReachabilityCut => "reachability cut",
            Purpose::Proposal => "proposal",
            Purpose::PsiDecided => "psi decided",
            Purpose::Team => "team",
            Purpose::CertificatePrefix => "cert: prefix",
            Purpose::CertificateFreeLoop => "cert: free loop",
            Purpose::CertificateFreeWindow => "cert: free window",
            Purpose::CertificateWindowStart => "cert: window start",
            Purpose::CertificateShrink => "cert: shrink",
            Purpose::CertificateShiftTest => "cert: shift test",
            Purpose::LoopPattern => "loop pattern",
            Purpose::Analogy => "analogy",
        }
    }
}

impl serde::Serialize for Purpose {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// Programs solved for one [`Purpose`], and their seconds.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProgramsFor {
    /// The stage that asked for them.
    pub purpose: Purpose,
    /// How many.
    pub programs: usize,
    /// Their wall-clock seconds, building the rows included.
    pub seconds: f64,
}

/// Counters for the convex side, for the solver statistics, and the recent
/// solutions that spare programs (keep one per search).
#[derive(Debug, Default)]
pub struct ConvexStats {
    /// Number of LP solves.
    pub solves: usize,
    /// Time spent in them.
    pub time: Duration,
    /// Time of the last feasible solve with objective (the final plan's LP).
    pub final_lp_time: Duration,
    /// The stage the next programs are solved for; set by the caller.
    pub purpose: Purpose,
    /// Programs and seconds per purpose, in the order first met.
    pub by_purpose: Vec<ProgramsFor>,
    /// Solutions of recent blocks, tried on a block before it is solved (see [`RecentSolutions`]).
    recent: RecentSolutions,
    /// Clarabel solvers set up for recent blocks' rows (see [`block_solver`]).
    solvers: SolverCache,
}

/// What a variable of a program is, whatever the program's horizon and
/// robots: so that a solution of one program can be tried on another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct VarKey {
    robot: usize,
    /// An input u_t rather than a state x_t.
    input: bool,
    /// The sample.
    t: usize,
    /// The component of the state or input.
    k: usize,
}

/// The feasible solutions of recent blocks, by [`VarKey`], most recently
/// useful first. A feasibility program's block is checked against them
/// before it is solved: one that satisfies every row of the block answers
/// it. The deletion filter and the Farkas support test subsets of one set,
/// consecutive proposals share most of their cells, and a prefix of a
/// longer program's solution satisfies the shorter program; so the block of
/// the axis that is not in conflict, or of the robot whose cells did not
/// change, is rarely solved twice. A solution checked this way can only
/// claim "feasible", which is never what a certificate rests on, and a plan
/// is re-checked independently.
#[derive(Debug, Clone, Default)]
struct RecentSolutions {
    entries: std::collections::VecDeque<KnownSolution>,
}

/// One block's solution: keys sorted, values in the same order.
#[derive(Debug, Clone)]
struct KnownSolution {
    keys: Vec<VarKey>,
    values: Vec<f64>,
}

impl KnownSolution {
    fn value(&self, key: &VarKey) -> Option<f64> {
        self.keys.binary_search(key).ok().map(|i| self.values[i])
    }
}

/// Solutions [`RecentSolutions`] keeps (the least recently useful go first).
/// fig1-reach-avoid at 10 integrators, dwell 4, the same 2077 LPs each:
/// 15.6 s with 16, 14.1 s with 64, 13.8 s with 128, 13.2 s with 256; with
/// the guarded rows tried first, 13.3 s with 128, 12.6 s with 256 and
/// 1024. The teams (fig1-team N = 2 and 4, cross N = 8) are within 3 %
/// from 64 to 1024 (fig1-team N = 2 also at 16).
const RECENT_SOLUTIONS_KEPT: usize = 256;

/// How far a known solution may miss a row, relative to the row's scale:
/// above clarabel's own accuracy (1e-8), far below any margin of the plan.
const REUSE_TOLERANCE: f64 = 1e-6;

impl ConvexStats {
    /// Counts one program of `elapsed` under the current purpose.
    fn count(&mut self, elapsed: Duration) {
        self.solves += 1;
        self.time += elapsed;
        let purpose = self.purpose;
        let seconds = elapsed.as_secs_f64();
        match self.by_purpose.iter_mut().find(|p| p.purpose == purpose) {
            Some(p) => {
                p.programs += 1;
                p.seconds += seconds;
            }
            None => self.by_purpose.push(ProgramsFor {
                purpose,
                programs: 1,
                seconds,
            }),
        }
    }
}

impl RecentSolutions {
    fn remember(&mut self, mut pairs: Vec<(VarKey, f64)>) {
        if pairs.is_empty() {
            return;
        }
        pairs.sort_unstable_by_key(|a| a.0);
        if self.entries.len() == RECENT_SOLUTIONS_KEPT {
            self.entries.pop_back();
        }
        self.entries.push_front(KnownSolution {
            keys: pairs.iter().map(|p| p.0).collect(),
            values: pairs.iter().map(|p| p.1).collect(),
        });
    }

    /// Values (in `block.vars`' order, `keys` being their keys) of a known
    /// solution that satisfies every row of the block; the guarded rows,
    /// where programs differ, are checked first.
    fn satisfying(
        &mut self,
        keys: &[Option<VarKey>],
        block: &Block,
        rows: &[&Row],
        n_eq: usize,
    ) -> Option<Vec<f64>> {
        if self.entries.is_empty() {
            return None;
        }
        let keys: Option<Vec<VarKey>> = keys.iter().copied().collect();
        let keys = keys?;
        let (&first, &last) = (keys.iter().min()?, keys.iter().max()?);
        // The block's rows over the positions of its variables, the guarded
        // rows (where programs differ) first, flattened once for all tries.
        let mut order: Vec<usize> = block
            .rows
            .iter()
            .copied()
            .filter(|&r| rows[r].2.is_some())
            .collect();
        let n_guarded = order.len();
        order.extend(block.rows.iter().copied().filter(|&r| rows[r].2.is_none()));
        let mut terms: Vec<(usize, f64)> = vec![];
        let mut ends: Vec<(usize, f64, bool)> = vec![];
        for &r in &order {
            let (row_terms, rhs, _) = rows[r];
            for &(v, a) in row_terms.iter().filter(|t| t.1 != 0.0) {
                terms.push((block.vars.binary_search(&v).ok()?, a));
            }
            ends.push((terms.len(), *rhs, r < n_eq));
        }
        // Rows `ends[range]`, with the value of the block's j-th variable from `x`.
        let hold = |range: std::ops::Range<usize>, x: &dyn Fn(usize) -> Option<f64>| -> bool {
            let mut from = if range.start == 0 {
                0
            } else {
                ends[range.start - 1].0
            };
            ends[range].iter().all(|&(to, rhs, eq)| {
                let mut lhs = 0.0;
                let mut scale = rhs.abs().max(1.0);
                for &(j, a) in &terms[from..to] {
                    let Some(x) = x(j) else {
                        return false;
                    };
                    lhs += a * x;
                    scale = scale.max((a * x).abs());
                }
                from = to;
                let miss = if eq { (lhs - rhs).abs() } else { lhs - rhs };
                miss <= REUSE_TOLERANCE * scale
            })
        };
        let mut found = None;
        for (e, known) in self.entries.iter().enumerate() {
            let covers = known.keys.first().is_some_and(|k| *k <= first)
                && known.keys.last().is_some_and(|k| *k >= last);
            if !covers {
                continue;
            }
            // The guarded rows first, looking up only their variables.
            if !hold(0..n_guarded, &|j| known.value(&keys[j])) {
                continue;
            }
            let values: Option<Vec<f64>> = keys.iter().map(|k| known.value(k)).collect();
            if let Some(values) = values.filter(|x| hold(n_guarded..ends.len(), &|j| Some(x[j]))) {
                found = Some((e, values));
                break;
            }
        }
        let (e, values) = found?;
        if let Some(known) = self.entries.remove(e) {
            self.entries.push_front(known);
        }
        Some(values)
    }
}

/// Variable layout of one LP: per robot, x_0..x_T then u_0..u_{T−1}, then (with
/// the objective) s_0..s_{T−1} with |u| ≤ s.
struct Layout {
    /// Fine steps: the Boolean horizon times the dwell.
    horizon: usize,
    /// The Boolean horizon (guards beyond it are skipped).
    steps: usize,
    dwell: usize,
    robots: Vec<usize>,
    offset: Vec<usize>,
    n_vars: usize,
    with_objective: bool,
    /// Slack variables of softened separations (empty unless softened), each
    /// with cost 1 in the objective.
    slacks: std::ops::Range<usize>,
}

impl Layout {
    fn new(world: &World, steps: usize, robots: &[usize], with_objective: bool) -> Layout {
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
    fn x(&self, world: &World, i: usize, t: usize, k: usize) -> usize {
        self.offset[i] + t * world.robots[i].state_dim() + k
    }
    fn u(&self, world: &World, i: usize, t: usize, k: usize) -> usize {
        let r = &world.robots[i];
        self.offset[i] + (self.horizon + 1) * r.state_dim() + t * r.input_dim() + k
    }
    fn s(&self, world: &World, i: usize, t: usize, k: usize) -> usize {
        let r = &world.robots[i];
        self.offset[i] + (self.horizon + 1) * r.state_dim() + (self.horizon + t) * r.input_dim() + k
    }
    /// What variable `v` is; `None` for the objective's |u| bounds and the
    /// slacks, which mean something in this program only.
    fn key(&self, world: &World, v: usize) -> Option<VarKey> {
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
    fn pos(&self, world: &World, i: usize, t: usize, axis: usize) -> usize {
        self.x(world, i, t, world.robots[i].position_index[axis])
    }
    /// The fine samples of Boolean step t ≥ 1: the `dwell` samples ending at t·dwell.
    fn samples(&self, t: usize) -> std::ops::RangeInclusive<usize> {
        (t - 1) * self.dwell + 1..=t * self.dwell
    }
}

/// One row: (variable, coefficient) terms, right-hand side, and the guard it belongs to.
type Row = (Vec<(usize, f64)>, f64, Option<usize>);

/// Rows of `Ax + s = b`: equalities first (zero cone), then `a·x ≤ b` rows.
#[derive(Default)]
struct Rows {
    eq: Vec<Row>,
    le: Vec<Row>,
}

impl Rows {
    fn eq(&mut self, terms: Vec<(usize, f64)>, rhs: f64, guard: Option<usize>) {
        self.eq.push((terms, rhs, guard));
    }
    fn le(&mut self, terms: Vec<(usize, f64)>, rhs: f64, guard: Option<usize>) {
        self.le.push((terms, rhs, guard));
    }
}

/// One LP to solve: which robots, over which steps, with which guards.
#[derive(Debug, Clone, Copy)]
pub struct Query<'a> {
    /// Steps 0..=horizon; rows of guards beyond it are skipped.
    pub horizon: usize,
    /// The robots whose variables are in the program; guards of other robots are skipped.
    pub robots: &'a [usize],
    /// The guards whose constraints are imposed.
    pub guards: &'a [Guard],
    /// Minimise Σ‖u‖₁ (the paper's control effort) instead of deciding feasibility.
    pub objective: bool,
    /// Leave x_0 free within the bounds instead of fixing it to the start state:
    /// infeasible then means infeasible from any state, at any time shift.
    pub free_start: bool,
}

/// Builds and solves the LP of a query.
pub fn solve(world: &World, query: &Query, stats: &mut ConvexStats) -> LpOutcome {
    let start = Instant::now();
    let layout = Layout::new(world, query.horizon, query.robots, query.objective);
    let mut rows = Rows::default();
    let held = held_in_place(world, &layout, query.guards);
    base_rows(world, &layout, query.free_start, &held, &mut rows);
    for (g, guard) in query.guards.iter().enumerate() {
        guard_rows(world, &layout, guard, g, &mut rows);
    }
    let reuse = !query.objective;
    let outcome = run_clarabel(world, &layout, &rows, query.guards.len(), stats, reuse);
    let elapsed = start.elapsed();
    stats.count(elapsed);
    if query.objective && matches!(outcome, LpOutcome::Feasible(_)) {
        stats.final_lp_time = elapsed;
    }
    outcome
}

/// The team's trajectory closest to the separations asked for: every guard
/// imposed, except that each separation may fall short by a slack, and the
/// total slack is minimised. Where the slack stays positive the direction
/// asked for is the obstacle; the gaps of this solution suggest better ones.
/// `None` when even the softened program has no answer (the robots' own
/// guards are infeasible, or numerical trouble).
pub fn solve_soft_separations(
    world: &World,
    horizon: usize,
    guards: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Trajectory> {
    let start = Instant::now();
    let robots: Vec<usize> = (0..world.robots.len()).collect();
    let mut layout = Layout::new(world, horizon, &robots, false);
    let mut rows = Rows::default();
    base_rows(world, &layout, false, &[], &mut rows);
    let first_slack = layout.n_vars;
    for (g, guard) in guards.iter().enumerate() {
        match *guard {
            Guard::Separation {
                a,
                b,
                t,
                axis,
                positive,
            } if t <= layout.steps => {
                let slack = layout.n_vars;
                layout.n_vars += 1;
                let sign = if positive { 1.0 } else { -1.0 };
                let first = (t - 1) * layout.dwell;
                let last = (t * layout.dwell + 1).min(layout.horizon);
                for s in first..=last {
                    let terms = vec![
                        (layout.pos(world, a, s, axis), -sign),
                        (layout.pos(world, b, s, axis), sign),
                        (slack, -1.0),
                    ];
                    rows.le(terms, -planned_separation(world), Some(g));
                }
                rows.le(vec![(slack, -1.0)], 0.0, None);
            }
            _ => guard_rows(world, &layout, guard, g, &mut rows),
        }
    }
    layout.slacks = first_slack..layout.n_vars;
    let outcome = run_clarabel(world, &layout, &rows, guards.len(), stats, false);
    stats.count(start.elapsed());
    match outcome {
        LpOutcome::Feasible(traj) => Some(traj),
        _ => None,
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
/// set with fewer rows. Each program got 5–12 % faster (Table I at dwell 1 with `--loop last`, medians of three runs,
/// every row but k = 8; Table II 11–15 %); the Farkas rays change with the
/// rows, and with them the search's path (k = 8: 292 → 493 iterations,
/// 6.1 → 11.0 s; Table I with any loop k = 2..7 20.9 → 17.5 s, and k = 8
/// solved in 58 s where it timed out). Table III and dwell 4: no change
/// beyond the noise.
///
/// Per side, in the workspace rows' order (x ≤, x ≥, y ≤, y ≥): a
/// [`Guard::Bound`] holds one side, a cell or hull all four.
fn held_in_place(world: &World, layout: &Layout, guards: &[Guard]) -> Vec<[bool; 4]> {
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
fn base_rows(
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

fn guard_rows(world: &World, layout: &Layout, guard: &Guard, g: usize, rows: &mut Rows) {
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

/// The two half-planes `(normal, offset)`, `normal · p ≤ offset`, of the
/// strip across cells `from` and `to`'s shared edge, moved in by the
/// margin at both ends, in which a [`Guard::Passage`] keeps the samples on
/// both sides of the crossing; `None` when the cells share no edge.
fn passage_strip(world: &World, from: usize, to: usize) -> Option<[([f64; 2], f64); 2]> {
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

/// Solves the rows block by block. Every block solved feasible is
/// remembered in `stats`' recent solutions; with `reuse` (a feasibility
/// program, where any feasible point will do), a block that a remembered
/// solution satisfies is not solved.
fn run_clarabel(
    world: &World,
    layout: &Layout,
    rows: &Rows,
    n_guards: usize,
    stats: &mut ConvexStats,
    reuse: bool,
) -> LpOutcome {
    let ConvexStats {
        recent, solvers, ..
    } = stats;
    let n = layout.n_vars;
    let mut q = vec![0.0; n];
    if layout.with_objective {
        for &i in &layout.robots {
            for t in 0..layout.horizon {
                for c in 0..world.robots[i].input_dim() {
                    q[layout.s(world, i, t, c)] = 1.0;
                }
            }
        }
    }
    for v in layout.slacks.clone() {
        q[v] = 1.0;
    }
    let all: Vec<&Row> = rows.eq.iter().chain(rows.le.iter()).collect();
    let n_eq = rows.eq.len();
    let mut x = vec![0.0; n];
    // The objective is linear and separable, so each block of variables
    // linked by rows is a program of its own: on axis-aligned cells the x
    // and y axes of every robot fall apart, and an infeasible program is
    // often decided by its first block at a fraction of the cost.
    let blocks = independent_blocks(n, &all);
    // A lone robot's guards are bounds, often several on one side of its
    // position at a step (a cell's and a hull's): kept once, its programs
    // share their rows far more often (see `block_solver`). In a team the
    // repeated rows are separations, and the Farkas ray that orders the
    // pairs and hints moves with them (cross N = 8: 3517 → 4188 programs),
    // so they stay.
    let merge_repeats = world.robots.len() == 1;
    for block in blocks {
        // A variable no row constrains, at no cost: any value will do.
        if block.rows.is_empty() && block.vars.iter().all(|&v| q[v] == 0.0) {
            continue;
        }
        let keys: Vec<Option<VarKey>> = block.vars.iter().map(|&v| layout.key(world, v)).collect();
        if reuse {
            if let Some(values) = recent.satisfying(&keys, &block, &all, n_eq) {
                for (v, value) in block.vars.iter().zip(values) {
                    x[*v] = value;
                }
                continue;
            }
        }
        let q_block: Vec<f64> = block.vars.iter().map(|&v| q[v]).collect();
        let local = solvers.solve(&BlockProgram {
            rows: &all,
            n_eq,
            vars: &block.vars,
            block_rows: &block.rows,
            q: &q_block,
            merge_repeats,
        });
        match local {
            BlockOutcome::Solved(values) => {
                let known = keys
                    .iter()
                    .zip(&values)
                    .filter_map(|(k, &x)| Some(((*k)?, x)));
                recent.remember(known.collect());
                for (v, value) in block.vars.iter().zip(values) {
                    x[*v] = value;
                }
            }
            BlockOutcome::Infeasible(z) => {
                let mut weights = vec![0.0; n_guards];
                for (r, z) in z {
                    if let Some(g) = all[r].2 {
                        weights[g] = f64::max(weights[g], z.abs());
                    }
                }
                return LpOutcome::Infeasible { weights };
            }
            BlockOutcome::Failed(e) => return LpOutcome::Failed(e),
        }
    }
    let mut traj = Trajectory {
        states: vec![vec![]; world.robots.len()],
        inputs: vec![vec![]; world.robots.len()],
    };
    for &i in &layout.robots {
        let r = &world.robots[i];
        traj.states[i] = (0..=layout.horizon)
            .map(|t| {
                (0..r.state_dim())
                    .map(|k| x[layout.x(world, i, t, k)])
                    .collect()
            })
            .collect();
        traj.inputs[i] = (0..layout.horizon)
            .map(|t| {
                (0..r.input_dim())
                    .map(|k| x[layout.u(world, i, t, k)])
                    .collect()
            })
            .collect();
    }
    LpOutcome::Feasible(traj)
}

/// Variables linked by rows (sorted), and those rows (indices into the equalities
/// followed by the inequalities, in order, so equalities come first).
struct Block {
    vars: Vec<usize>,
    rows: Vec<usize>,
}

/// The connected components of the variables under "appear in one row",
/// with their rows; in order of their first variable.
fn independent_blocks(n: usize, rows: &[&Row]) -> Vec<Block> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut v: usize) -> usize {
        while parent[v] != v {
            parent[v] = parent[parent[v]];
            v = parent[v];
        }
        v
    }
    for (terms, _, _) in rows {
        let mut vars = linked(terms);
        if let Some(first) = vars.next() {
            let a = root(&mut parent, first);
            for v in vars {
                let b = root(&mut parent, v);
                if a != b {
                    parent[b] = a;
                }
            }
        }
    }
    let mut index_of_root = vec![usize::MAX; n];
    let mut blocks: Vec<Block> = vec![];
    for v in 0..n {
        let r = root(&mut parent, v);
        if index_of_root[r] == usize::MAX {
            index_of_root[r] = blocks.len();
            blocks.push(Block {
                vars: vec![],
                rows: vec![],
            });
        }
        blocks[index_of_root[r]].vars.push(v);
    }
    for (r, (terms, _, _)) in rows.iter().enumerate() {
        // A row without terms constrains nothing the solver can move; it is
        // kept in the first block, where clarabel judges `0 = b` or `0 ≤ b`.
        let b = linked(terms)
            .next()
            .map_or(0, |v| index_of_root[root(&mut parent, v)]);
        blocks[b].rows.push(r);
    }
    blocks
}

/// The variables of a row that it links: a zero coefficient (the y term of a
/// vertical edge's half-plane) links nothing.
fn linked(terms: &[(usize, f64)]) -> impl Iterator<Item = usize> + '_ {
    terms.iter().filter(|&&(_, c)| c != 0.0).map(|&(v, _)| v)
}

/// Whether these guards are infeasible together, over the robots they involve
/// and the steps they reach; with `free_start`, from any start state. This is
/// how a certificate is confirmed on its own.
pub fn guards_infeasible(
    world: &World,
    chosen: &[Guard],
    free_start: bool,
    stats: &mut ConvexStats,
) -> bool {
    infeasible_weights(world, chosen, free_start, stats).is_some()
}

/// [`guards_infeasible`] from the robots' own start, counting numerical
/// trouble as feasible: for a certificate learnt on this test alone.
pub fn guards_confirmed_infeasible(
    world: &World,
    chosen: &[Guard],
    stats: &mut ConvexStats,
) -> bool {
    infeasible_weights(world, chosen, false, stats).is_some_and(|w| !w.is_empty())
}

/// The robots whose programs are solved to test `chosen`: those a guard
/// other than a loop closure involves (all robots when only loop closures
/// are chosen). A robot held only by a loop closure is uncoupled from the
/// others, and can rest wherever it is when it starts at rest or free; left
/// out, its program could only make the whole feasible when it is not, never
/// the reverse, so an infeasibility found on the rest stays true.
/// (Certificates about one robot's lasso end are then one robot's programs,
/// however many robots the world has.)
fn robots_constrained(world: &World, chosen: &[Guard]) -> Vec<usize> {
    let held = |i: usize| {
        chosen
            .iter()
            .any(|g| !matches!(g, Guard::LoopClosure { .. }) && g.involves(i))
    };
    let robots: Vec<usize> = (0..world.robots.len()).filter(|&i| held(i)).collect();
    if robots.is_empty() {
        (0..world.robots.len())
            .filter(|&i| chosen.iter().any(|g| g.involves(i)))
            .collect()
    } else {
        robots
    }
}

/// [`guards_infeasible`] with the evidence: `None` when feasible (or when no
/// robot is involved), else the Farkas weight of each guard in `chosen`
/// (empty when the solver failed, which counts as infeasible).
fn infeasible_weights(
    world: &World,
    chosen: &[Guard],
    free_start: bool,
    stats: &mut ConvexStats,
) -> Option<Vec<f64>> {
    let horizon = chosen.iter().map(Guard::time).max().unwrap_or(0);
    let robots = robots_constrained(world, chosen);
    if robots.is_empty() {
        return None;
    }
    let query = Query {
        horizon,
        robots: &robots,
        guards: chosen,
        objective: false,
        free_start,
    };
    match solve(world, &query, stats) {
        LpOutcome::Feasible(_) => None,
        LpOutcome::Infeasible { weights } => Some(weights),
        LpOutcome::Failed(_) => Some(vec![]),
    }
}

/// The fractions of a Farkas ray's largest weight above which a guard is
/// taken to carry the ray, tried in turn until one's support is confirmed.
const SUPPORT_THRESHOLDS: [f64; 2] = [1e-2, 1e-4];

/// The largest of a Farkas ray's weights (one per guard of `set`, in its
/// order), when there is one per guard and some guard carries weight; a
/// failed solve's empty ray has none, and then no guard can be picked by it.
fn largest_weight(set: &[usize], weights: &[f64]) -> Option<f64> {
    let max = weights.iter().cloned().fold(0.0, f64::max);
    (weights.len() == set.len() && max > 0.0).then_some(max)
}

/// The guards of `set` that carry Farkas weight (`weights` in `set`'s
/// order), at the first of two thresholds whose support `still_infeasible`
/// confirms; `set` itself when neither is smaller and confirmed. `keep`
/// stays in the support whatever its weight. One program per threshold
/// tried, against one per guard for the deletion filter that follows.
fn farkas_support(
    set: &[usize],
    weights: &[f64],
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    let Some(max) = largest_weight(set, weights) else {
        return set.to_vec();
    };
    for threshold in SUPPORT_THRESHOLDS {
        let support: Vec<usize> = set
            .iter()
            .zip(weights)
            .filter(|(&g, &w)| w >= threshold * max || Some(g) == keep)
            .map(|(&g, _)| g)
            .collect();
        if support.len() < set.len() && !support.is_empty() && still_infeasible(&support) {
            return support;
        }
    }
    set.to_vec()
}

/// The shortest run of `set`'s guards, heaviest Farkas weight first
/// (`weights` in `set`'s order, `keep` first whatever its weight), that
/// `still_infeasible` confirms, sorted; `set` itself when there are no
/// weights. The run starts as long as the guards with at least 1 % of the
/// largest weight and doubles until it is infeasible (the whole set is
/// known to be), then is bisected: runs grow, so infeasibility grows with
/// them. When those heavy guards are infeasible, the run one shorter is
/// tried first: in a trace of Table I k = 8 at dwell 1 the heavy guards
/// were the run in 109 of 155 certificates, and then two programs settle
/// it instead of a bisection's log₂ n. A guard of an interior-point ray
/// can carry little weight and still be needed, so where one threshold's
/// support is feasible the next threshold's is often most of the set; the
/// run finds the few guards in about log₂ n programs, where a deletion
/// filter over that support takes one per guard.
fn ranked_support(
    set: &[usize],
    weights: &[f64],
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    let Some(max) = largest_weight(set, weights) else {
        return set.to_vec();
    };
    let weight = |i: usize| {
        if Some(set[i]) == keep {
            f64::INFINITY
        } else {
            weights[i]
        }
    };
    let mut order: Vec<usize> = (0..set.len()).collect();
    order.sort_by(|&a, &b| weight(b).total_cmp(&weight(a)));
    let run = |n: usize| -> Vec<usize> {
        let mut run: Vec<usize> = order[..n].iter().map(|&i| set[i]).collect();
        run.sort_unstable();
        run
    };
    let heavy = order
        .iter()
        .filter(|&&i| weight(i) >= SUPPORT_THRESHOLDS[0] * max)
        .count();
    // The run of `infeasible` guards is infeasible, that of `feasible` is
    // not (or is empty).
    let (mut feasible, mut infeasible) = (0, set.len());
    let mut n = heavy.max(1);
    while n < infeasible {
        if still_infeasible(&run(n)) {
            infeasible = n;
        } else {
            feasible = n;
            n *= 2;
        }
    }
    // Most often the heavy guards are the run: one program confirms that
    // none of them can go, where the bisection would take log₂ of their
    // number.
    if infeasible == heavy && feasible + 1 < infeasible {
        if still_infeasible(&run(infeasible - 1)) {
            infeasible -= 1;
        } else {
            feasible = infeasible - 1;
        }
    }
    while feasible + 1 < infeasible {
        let mid = (feasible + infeasible) / 2;
        if still_infeasible(&run(mid)) {
            infeasible = mid;
        } else {
            feasible = mid;
        }
    }
    run(infeasible)
}

/// Cuts `set`, infeasible with Farkas weights `weights` (in its order),
/// down to a certificate under `still_infeasible`, keeping `keep`.
///
/// In a world of one robot, the shortest infeasible run of its guards
/// ranked by weight ([`ranked_support`]), with no deletion filter: most
/// of the filter's programs would only confirm that a guard is needed,
/// and without it the search takes fewer programs in all, if sometimes
/// more iterations (Table I at dwell 4: 4963 → 4082 programs over
/// k = 2..10; at dwell 1, k = 2..5: 21421 → 18372; Table II at dwell 1:
/// 12023 → 10629). In a team, the Farkas support and a deletion filter,
/// so that the set is irreducible: a team's certificates are renamed for
/// every like robot, and there the smallest pays for its programs (in
/// teams, over three robot orders, the ranked run alone took fig1-team at
/// dwell 6 108.8 → 164.7 s and cross at dwell 4 18.0 → 23.5 s; the ranked
/// run before the deletion filter 125.1 → 131.5 s and 17.7 → 21.4 s).
fn shrink(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    weights: &[f64],
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    if world.robots.len() == 1 {
        return ranked_support(set, weights, keep, still_infeasible);
    }
    let support = farkas_support(set, weights, keep, &mut still_infeasible);
    deletion_filter(guards, support, keep, still_infeasible)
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

/// The robots that carry the Farkas ray of an infeasible program over
/// `robots` (the guards `set`, indices into `guards`, with their Farkas
/// `weights` in `set`'s order; steps 0..=`horizon` from the plan's start),
/// with their guards among `set`: the robots of the guards weighing at
/// least 1 % of the largest (else 0.01 %, the thresholds of a
/// certificate's Farkas support), at the first threshold whose robots are
/// fewer, at least three, and infeasible on their own program. `None`
/// when there are none (pairs are tried on their own before). One program
/// per threshold tried.
pub fn farkas_robots(
    world: &World,
    horizon: usize,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    weights: &[f64],
    stats: &mut ConvexStats,
) -> Option<(Vec<usize>, Vec<usize>)> {
    let max = weights.iter().cloned().fold(0.0, f64::max);
    if robots.len() <= 3 || weights.len() != set.len() || max <= 0.0 {
        return None;
    }
    for threshold in SUPPORT_THRESHOLDS {
        let mut carrying: Vec<usize> = vec![];
        for (&g, &w) in set.iter().zip(weights) {
            if w < threshold * max {
                continue;
            }
            match guards[g] {
                Guard::Separation { a, b, .. } => carrying.extend([a, b]),
                Guard::InCell { robot, .. }
                | Guard::InHull { robot, .. }
                | Guard::Bound { robot, .. }
                | Guard::Passage { robot, .. } => carrying.push(robot),
                // A loop closure holds every robot: it names none in particular.
                Guard::LoopClosure { .. } => {}
            }
        }
        carrying.sort_unstable();
        carrying.dedup();
        if carrying.len() < 3 || carrying.len() >= robots.len() {
            continue;
        }
        let theirs: Vec<usize> = guards_among(guards, &carrying)
            .into_iter()
            .filter(|g| set.contains(g))
            .collect();
        if infeasible_on(world, guards, &theirs, &carrying, horizon, stats) {
            return Some((theirs, carrying));
        }
    }
    None
}

/// The deletion filter: drops each guard of `set` whose removal keeps
/// `still_infeasible` true, latest steps first (early constraints are
/// usually the cause), never `keep` nor the last guard; the result, sorted,
/// is irreducible under the test.
fn deletion_filter(
    guards: &[Guard],
    mut set: Vec<usize>,
    keep: Option<usize>,
    mut still_infeasible: impl FnMut(&[usize]) -> bool,
) -> Vec<usize> {
    set.sort_by_key(|&g| std::cmp::Reverse(guards[g].time()));
    let mut i = 0;
    while i < set.len() && set.len() > 1 {
        if Some(set[i]) == keep {
            i += 1;
            continue;
        }
        let mut trial = set.clone();
        trial.remove(i);
        if still_infeasible(&trial) {
            set = trial;
        } else {
            i += 1;
        }
    }
    set.sort_unstable();
    set
}

/// The shortest window that `infeasible` finds infeasible, with its Farkas
/// weights: sizes of 2, 4, 8, … steps up to `widest`, then a bisection
/// between the last feasible size and the first infeasible one, so that the
/// programs stay about as long as the answer. `window(s)` must grow with `s`
/// (and infeasibility with it); a size that adds no guard to the last
/// feasible one, or none to the smallest infeasible one so far, needs no
/// program.
fn shortest_window(
    window: impl Fn(usize) -> Vec<usize>,
    widest: usize,
    mut infeasible: impl FnMut(&[usize]) -> Option<Vec<f64>>,
) -> Option<(Vec<usize>, Vec<f64>)> {
    let (mut feasible, mut found) = (0usize, None);
    // A window of one step is next to never infeasible (the window sizes
    // found on Table I k = 5 at dwell 1 and k = 10 at dwell 4, fig1-team
    // N = 2 and cross N = 2 k = 5 at dwell 4 are 2 to 24 steps, not once 1),
    // so the sizes start at 2; a size of 1 is still tried by the bisection.
    let mut steps = 2.min(widest);
    loop {
        let w = window(steps);
        if w.len() > window(feasible).len() {
            if let Some(weights) = infeasible(&w) {
                found = Some((steps, weights));
                break;
            }
            feasible = steps;
        }
        if steps >= widest {
            break;
        }
        steps = (steps * 2).min(widest);
    }
    let (mut hi, mut weights) = found?;
    while feasible + 1 < hi {
        let mid = (feasible + hi) / 2;
        let w = window(mid);
        // The windows grow, so one as long as another is the same set: as
        // long as the last feasible one, it is feasible; as long as the
        // infeasible one, it is that program, with its weights.
        if w.len() == window(hi).len() {
            hi = mid;
            continue;
        }
        let result = (w.len() > window(feasible).len())
            .then(|| infeasible(&w))
            .flatten();
        match result {
            Some(found) => (hi, weights) = (mid, found),
            None => feasible = mid,
        }
    }
    Some((window(hi), weights))
}

/// The fraction of a Farkas ray's largest weight above which a guard is
/// taken to mark where the ray lies in time, for the guess of a window's
/// first step. Of 0.01 / 0.03 / 0.1 / 0.3, 0.1 took the fewest programs
/// on Table I k = 4 / 5 at dwell 1 (3201 / 3156 / 3064 / 3044 and 11438 /
/// 11316 / 11160 / 11179).
const HEAVY_FRACTION: f64 = 0.1;

/// The first step of the guards of `set` that carry at least
/// [`HEAVY_FRACTION`] of the ray's largest weight (`weights` in `set`'s
/// order); `None` without weights.
fn first_heavy_step(guards: &[Guard], set: &[usize], weights: &[f64]) -> Option<usize> {
    heavy_steps(guards, set, weights, HEAVY_FRACTION)?.min()
}

/// The last step of the guards of `set` that carry at least
/// [`PREFIX_HEAVY_FRACTION`] of the ray's largest weight (`weights` in
/// `set`'s order); `None` without weights.
fn last_heavy_step(guards: &[Guard], set: &[usize], weights: &[f64]) -> Option<usize> {
    heavy_steps(guards, set, weights, PREFIX_HEAVY_FRACTION)?.max()
}

/// The steps of the guards of `set` that carry at least `fraction` of the
/// ray's largest weight (`weights` in `set`'s order); `None` without
/// weights.
fn heavy_steps<'a>(
    guards: &'a [Guard],
    set: &'a [usize],
    weights: &'a [f64],
    fraction: f64,
) -> Option<impl Iterator<Item = usize> + 'a> {
    let max = largest_weight(set, weights)?;
    Some(
        set.iter()
            .zip(weights)
            .filter(move |(_, &w)| w >= fraction * max)
            .map(|(&g, _)| guards[g].time()),
    )
}

/// The fraction of a Farkas ray's largest weight above which a guard is
/// taken to mark where the shortest infeasible prefix ends.
const PREFIX_HEAVY_FRACTION: f64 = 0.3;

/// The least step n ≤ `hi` at which `infeasible(n)` holds, given that it
/// holds at `hi` and, once it holds, at every later step (a prefix of the
/// guards only grows). `guess` (the last step the Farkas ray weighs
/// heavily) is tried first. Earlier steps have usually been learnt
/// already, so the cause is most often at or just before the end: all
/// but the last step is tried next, and with `gallop` the search goes on
/// down from the end, two steps, four, eight, and bisects only the last
/// gap, where without it the bisection starts from step 0. For a lone
/// robot, galloping took Table I k = 8 at dwell 1 from 4206 to 4118
/// programs (k = 2 671 → 645); in teams it cost (cross N = 2 k = 5 at
/// dwell 1 2678 → 2740), and the guess alone paid a little (2682 →
/// 2678).
fn least_infeasible_step(
    hi: usize,
    guess: Option<usize>,
    gallop: bool,
    mut infeasible: impl FnMut(usize) -> bool,
) -> usize {
    let (mut lo, mut hi) = (0usize, hi);
    if let Some(g) = guess.filter(|&g| g < hi) {
        if infeasible(g) {
            hi = g;
        } else {
            lo = g + 1;
        }
    }
    let mut stride = 1;
    while lo < hi {
        let probe = hi.saturating_sub(stride).max(lo);
        if infeasible(probe) {
            hi = probe;
            if !gallop {
                break;
            }
            stride *= 2;
        } else {
            lo = probe + 1;
            break;
        }
    }
    while lo < hi {
        let mid = (lo + hi) / 2;
        if infeasible(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    hi
}

/// The greatest start n ≤ `last` at which `infeasible(n)` holds (the
/// window from n to `last`), given that it holds at 0 and, where it holds,
/// at every earlier start (a window only grows). `guess` is tried first,
/// then the start after it, which settles the answer when the guess is
/// right; a bisection finds the rest.
fn greatest_infeasible_start(
    last: usize,
    guess: Option<usize>,
    mut infeasible: impl FnMut(usize) -> bool,
) -> usize {
    let (mut lo, mut hi) = (0usize, last);
    if let Some(g) = guess.filter(|&g| g > lo && g <= hi) {
        if infeasible(g) {
            lo = g;
            if lo < hi {
                if infeasible(g + 1) {
                    lo = g + 1;
                } else {
                    hi = g;
                }
            }
        } else {
            hi = g - 1;
        }
    }
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if infeasible(mid) {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

/// The program of the guards in `set` (Farkas weights in its order) for
/// `robots` over steps 0..=`horizon`, from the plan's start.
fn solve_set(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    horizon: usize,
    stats: &mut ConvexStats,
) -> LpOutcome {
    let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
    let query = Query {
        horizon,
        robots,
        guards: &chosen,
        objective: false,
        free_start: false,
    };
    solve(world, &query, stats)
}

/// Whether the guards in `set` are infeasible for `robots` over steps 0..=`horizon`.
fn infeasible_on(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robots: &[usize],
    horizon: usize,
    stats: &mut ConvexStats,
) -> bool {
    !matches!(
        solve_set(world, guards, set, robots, horizon, stats),
        LpOutcome::Feasible(_)
    )
}

/// A certificate: guards infeasible together, small enough to block many plans.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// The guards (indices into the proposal's guards), sorted.
    pub set: Vec<usize>,
    /// When the set was found infeasible from any state reachable after the
    /// run-in: the set shifted to start at step 0, blockable at every time
    /// shift (see [`shift_invariant_pattern`]).
    pub pattern: Option<Vec<Guard>>,
    /// When the set has a loop closure and was found infeasible as the
    /// lasso's end from any state reachable after the run-in: it holds at
    /// every later horizon too (see [`loop_pattern_holds`]).
    pub loop_pattern: bool,
}

/// Given guards `set` (indices into `guards`) that are infeasible together
/// over `robots`, returns a small subset that is still infeasible, found
/// by the shortest infeasible window of time and then `shrink` (the
/// Farkas ray's support and a deletion filter, irreducible; for one robot
/// the ray's shortest infeasible ranked run). (The caller decomposes by
/// robot first: a robot's own guards, over that robot alone.) `None` when
/// no subset could be confirmed infeasible on its own (numerical trouble).
///
/// For one robot, when the set has a loop closure, the lasso's end is first
/// tried from a free start after the run-in (`free_loop_window`). When the
/// run-in is at most half the infeasible prefix,
/// windows are then tried from a free start after the run-in: such a
/// window is a shift-invariant certificate at once, and its programs span
/// the window and the run-in rather than the whole prefix. Only when no
/// window ending at the prefix's last step is infeasible from a free start
/// is the window searched from the plan's own start.
pub fn certificate(
    world: &World,
    guards: &[Guard],
    set: Vec<usize>,
    robots: Vec<usize>,
    weights: Option<&[f64]>,
    stats: &mut ConvexStats,
) -> Option<Certificate> {
    let horizon_of = |set: &[usize]| set.iter().map(|&g| guards[g].time()).max().unwrap_or(0);
    // 2. The shortest infeasible window of steps: first the last step kept
    // (infeasibility grows with it: a longer prefix only adds rows), then the
    // first (it shrinks as earlier guards are dropped), both by bisection.
    let within = |set: &[usize], from: usize, to: usize| -> Vec<usize> {
        set.iter()
            .copied()
            .filter(|&g| (from..=to).contains(&guards[g].time()))
            .collect()
    };
    // The Farkas weights of the shortest infeasible prefix, for the guess
    // of the window's first step below.
    let mut prefix_weights: Option<(usize, Vec<f64>)> = weights
        .filter(|w| w.len() == set.len())
        .map(|w| (horizon_of(&set), w.to_vec()));
    stats.purpose = Purpose::CertificatePrefix;
    let guess = prefix_weights
        .as_ref()
        .and_then(|(_, w)| last_heavy_step(guards, &set, w));
    let gallop = world.robots.len() == 1;
    let last = least_infeasible_step(horizon_of(&set), guess, gallop, |n| {
        let p = within(&set, 0, n);
        if p.is_empty() {
            return false;
        }
        match solve_set(world, guards, &p, &robots, n, stats) {
            LpOutcome::Feasible(_) => false,
            LpOutcome::Infeasible { weights } => {
                prefix_weights = Some((n, weights));
                true
            }
            LpOutcome::Failed(_) => true,
        }
    });
    let prefix_weights = prefix_weights
        .filter(|(n, _)| *n == last)
        .map(|(_, weights)| weights);
    // A lasso's end that fails from a free start: found on short programs,
    // and it holds at every later horizon. Unlike the windows below this pays
    // at dwell 1 too (Table I k = 2 / 3 at dwell 1: 2.9 → 2.4 s, 5.6 → 5.1 s):
    // a lasso's end is short, however long the run-in.
    stats.purpose = Purpose::CertificateFreeLoop;
    if robots.len() == 1 {
        let found = free_loop_window(world, guards, &within(&set, 0, last), robots[0], stats);
        if let Some(found) = found {
            return Some(Certificate {
                set: found,
                pattern: None,
                loop_pattern: true,
            });
        }
    }
    // Free-start windows pay where the run-in is short against the prefix
    // (a dwell of several samples) and for one robot. At dwell 1 the run-in
    // (20 steps) is at least half of nearly every prefix, and where it is
    // not the windows rarely hold from a free start: on Table I k = 10 with
    // `--loop last`, 989 programs found 6 certificates, and without them
    // the row took 10273 → 7829 programs (Table I with `--loop last` 24953
    // → 22377, with any loop 18132 → 18252 on the rows solved). For pairs
    // they steered the search into more iterations (cross N = 4, dwell 4:
    // 53 → 58).
    let free_pays = robots.len() == 1 && world.planner.dwell > 1 && 2 * run_in_steps(world) <= last;
    stats.purpose = Purpose::CertificateFreeWindow;
    if free_pays {
        if let Some(found) = free_window(world, guards, &within(&set, 0, last), last, stats) {
            return Some(found);
        }
    }
    // The window's own program is solved in the bisection when its start is
    // tested; its Farkas weights are kept for step 3 instead of solving it again.
    // The prefix ray's heavy guards start where the shortest window most
    // often does: that start is tried first.
    let prefix = within(&set, 0, last);
    let guess = prefix_weights
        .as_deref()
        .and_then(|w| first_heavy_step(guards, &prefix, w));
    let mut window_weights: Option<(Vec<usize>, Vec<f64>)> =
        prefix_weights.map(|weights| (prefix, weights));
    stats.purpose = Purpose::CertificateWindowStart;
    let lo = greatest_infeasible_start(last, guess, |from| {
        let p = within(&set, from, last);
        if p.is_empty() {
            return false;
        }
        match solve_set(world, guards, &p, &robots, last, stats) {
            LpOutcome::Feasible(_) => false,
            LpOutcome::Infeasible { weights } => {
                // Only a program over exactly the window's steps is reusable.
                if horizon_of(&p) == last {
                    window_weights = Some((p, weights));
                }
                true
            }
            LpOutcome::Failed(_) => true,
        }
    });
    let set = within(&set, lo, last);
    // 3. Farkas support of the window problem, confirmed by a re-solve.
    stats.purpose = Purpose::CertificateShrink;
    let reused = window_weights
        .filter(|(window, _)| *window == set)
        .map(|(_, weights)| weights);
    let weights = match reused {
        Some(weights) => Some(weights),
        None => match solve_set(world, guards, &set, &robots, horizon_of(&set), stats) {
            LpOutcome::Infeasible { weights } => Some(weights),
            _ => None,
        },
    };
    // Whether the current set has been seen infeasible on its own.
    let mut confirmed = false;
    let set = match weights {
        Some(weights) => {
            confirmed = true;
            shrink(world, guards, &set, &weights, None, |trial| {
                infeasible_on(world, guards, trial, &robots, horizon_of(trial), stats)
            })
        }
        // 4. Without weights, the deletion filter alone, which confirms
        // the set when one of its trials is infeasible.
        None => deletion_filter(guards, set, None, |trial| {
            let infeasible = infeasible_on(world, guards, trial, &robots, horizon_of(trial), stats);
            confirmed |= infeasible;
            infeasible
        }),
    };
    if !confirmed {
        return None;
    }
    let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
    stats.purpose = Purpose::CertificateShiftTest;
    let pattern = shift_invariant_pattern(world, &chosen, stats);
    Some(Certificate {
        set,
        pattern,
        loop_pattern: false,
    })
}

/// The shortest window of `prefix` (guards up to step `last`, infeasible
/// together) that ends at `last` and is infeasible from a free start after
/// the run-in, cut down by `shrink` under the same test; `None` when
/// even the whole prefix needs the plan's own start. Windows grow 1, 2, 4, …
/// steps back from `last`, and the shortest is then bisected: the programs
/// stay as short as the certificate.
fn free_window(
    world: &World,
    guards: &[Guard],
    prefix: &[usize],
    last: usize,
    stats: &mut ConvexStats,
) -> Option<Certificate> {
    if prefix
        .iter()
        .any(|&g| matches!(guards[g], Guard::LoopClosure { .. }))
    {
        return None;
    }
    let window = |steps: usize| -> Vec<usize> {
        let from = (last + 1).saturating_sub(steps);
        prefix
            .iter()
            .copied()
            .filter(|&g| guards[g].time() >= from)
            .collect()
    };
    let free = |set: &[usize], stats: &mut ConvexStats| -> Option<Vec<f64>> {
        if set.is_empty() {
            return None;
        }
        let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
        free_start_weights(world, &chosen, stats)
    };
    let (shortest, weights) = shortest_window(window, last + 1, |w| free(w, stats))?;
    // Cut down under the free-start test.
    let set = shrink(world, guards, &shortest, &weights, None, |w| {
        free(w, stats).is_some()
    });
    let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
    let first = chosen.iter().map(Guard::time).min()?;
    let pattern = chosen.iter().map(|g| g.shifted_back(first)).collect();
    Some(Certificate {
        set,
        pattern: Some(pattern),
        loop_pattern: false,
    })
}

/// The shortest end of the lasso in `set` (guards infeasible together, with
/// a loop closure) that is infeasible from a free start after the run-in,
/// cut down by `shrink` under the same test; `None` when there is
/// none. Windows grow 1, 2, 4, … steps back from the horizon, then the
/// shortest is bisected, as in [`free_window`]: the programs span the
/// window, the loop and the run-in, not the whole horizon. The window must
/// start where the robot's state may be any reachable one: anywhere when it
/// starts at rest (it can wait), else after the run-in.
fn free_loop_window(
    world: &World,
    guards: &[Guard],
    set: &[usize],
    robot: usize,
    stats: &mut ConvexStats,
) -> Option<Vec<usize>> {
    let closure = set
        .iter()
        .copied()
        .find(|&g| matches!(guards[g], Guard::LoopClosure { .. }))?;
    let Guard::LoopClosure { horizon, k } = guards[closure] else {
        return None;
    };
    let earliest = if starts_at_rest(world, robot) {
        0
    } else {
        run_in_steps(world)
    };
    // The loop closure reads the state at k - 1: it must lie in the window's range.
    if k - 1 < earliest {
        return None;
    }
    let window = |steps: usize| -> Vec<usize> {
        let from = (horizon + 1).saturating_sub(steps).max(earliest);
        set.iter()
            .copied()
            .filter(|&g| g == closure || guards[g].time() >= from)
            .collect()
    };
    let holds = |w: &[usize], stats: &mut ConvexStats| -> Option<Vec<f64>> {
        let chosen: Vec<Guard> = w.iter().map(|&g| guards[g]).collect();
        loop_pattern_weights(world, &chosen, stats)
    };
    let (shortest, weights) = shortest_window(window, horizon + 1 - earliest, |w| holds(w, stats))?;
    // Cut down under the same test; the loop closure stays (without it
    // this is not a lasso's end).
    Some(shrink(
        world,
        guards,
        &shortest,
        &weights,
        Some(closure),
        |w| holds(w, stats).is_some(),
    ))
}

/// Extra separation the plan keeps beyond ε, in metres: between two samples
/// the motion bends away from the chord (by at most ū·dt²/8 per robot for a
/// double integrator, 0.006 m at the shipped bounds) and tracking adds its
/// error, so a plan exactly ε apart at its samples comes closer in between.
pub const SEPARATION_SLACK: f64 = 0.02;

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

/// The ∞-norm separation the planner asks of robots in nearby cells.
pub fn planned_separation(world: &World) -> f64 {
    world.epsilon + SEPARATION_SLACK
}

/// Steps of free run-in before a shift-invariant pattern: the pattern's first
/// state must be reachable within the workspace, not any bounded state (a
/// robot cannot be at full speed towards a wall it is touching).
pub const RUN_IN_SAMPLES: usize = 20;

/// The run-in in Boolean steps, for the world's dwell.
pub fn run_in_steps(world: &World) -> usize {
    RUN_IN_SAMPLES.div_ceil(world.planner.dwell)
}

/// If the certificate does not depend on the start state — it is infeasible
/// from any state reachable by [`RUN_IN_SAMPLES`] samples inside the workspace —
/// returns it shifted to start at step 0: a pattern that is infeasible at
/// every time shift of at least the run-in (the dynamics are time-invariant),
/// and at every shift when the robots start at rest (A x₀ = x₀, so that
/// staying at x₀ is a valid run-in). Loop closures are not shifted.
pub fn shift_invariant_pattern(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Vec<Guard>> {
    if certificate
        .iter()
        .any(|g| matches!(g, Guard::LoopClosure { .. }))
    {
        return None;
    }
    free_start_weights(world, certificate, stats)?;
    let first = certificate.iter().map(Guard::time).min()?;
    Some(certificate.iter().map(|g| g.shifted_back(first)).collect())
}

/// Whether [`shift_invariant_pattern`] holds, counting numerical trouble
/// as "does not hold": for a certificate learnt on this test alone, with
/// no proposal's program behind it.
pub fn shift_invariant_pattern_confirmed(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> bool {
    let has_loop = certificate
        .iter()
        .any(|g| matches!(g, Guard::LoopClosure { .. }));
    !has_loop && free_start_weights(world, certificate, stats).is_some_and(|w| !w.is_empty())
}

/// The test of [`shift_invariant_pattern`] with its evidence: `None` when
/// the guards (without a loop closure) are feasible from some state reachable
/// after the run-in, else their Farkas weights (see [`infeasible_weights`]).
fn free_start_weights(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Vec<f64>> {
    let first = certificate.iter().map(Guard::time).min()?;
    let run_in = run_in_steps(world);
    let with_run_in: Vec<Guard> = certificate
        .iter()
        .map(|g| g.shifted_back(first).shifted_forward(run_in))
        .collect();
    infeasible_weights(world, &with_run_in, true, stats)
}

/// If a certificate with a loop closure is infeasible from any state reachable
/// by [`RUN_IN_SAMPLES`] samples inside the workspace, it holds for the lasso's
/// end at every later horizon: the same cells at the same distances from the
/// end, the same loop length. Returns whether that is so.
pub fn loop_pattern_holds(world: &World, certificate: &[Guard], stats: &mut ConvexStats) -> bool {
    loop_pattern_weights(world, certificate, stats).is_some()
}

/// [`loop_pattern_holds`], counting numerical trouble as "does not hold":
/// for a pattern learnt on this test alone, with no proposal behind it.
pub fn loop_pattern_confirmed(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> bool {
    loop_pattern_weights(world, certificate, stats).is_some_and(|w| !w.is_empty())
}

/// The test of [`loop_pattern_holds`] with its evidence: `None` when it does
/// not hold, else the Farkas weights (see [`infeasible_weights`]).
fn loop_pattern_weights(
    world: &World,
    certificate: &[Guard],
    stats: &mut ConvexStats,
) -> Option<Vec<f64>> {
    if !certificate
        .iter()
        .any(|g| matches!(g, Guard::LoopClosure { .. }))
    {
        return None;
    }
    // The earliest step whose state the certificate touches.
    let first = certificate
        .iter()
        .map(|g| match *g {
            Guard::LoopClosure { k, .. } => k - 1,
            other => other.time(),
        })
        .min()
        .unwrap_or(0);
    let by = run_in_steps(world) as isize - first as isize;
    let shifted: Option<Vec<Guard>> = certificate
        .iter()
        .map(|g| g.shifted_with_loop(by))
        .collect();
    let pattern = shifted?;
    infeasible_weights(world, &pattern, true, stats)
}

/// Whether robot `i` starts at an equilibrium of its dynamics (A x₀ = x₀),
/// so that any history of staying put leads to its start state.
pub fn starts_at_rest(world: &World, i: usize) -> bool {
    let r = &world.robots[i];
    let ax = &r.a * &r.x0;
    (ax - &r.x0).amax() <= 1e-12
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A layout with `n` free variables and no robots, for hand-made programs.
    fn bare_layout(world: &World, n: usize) -> Layout {
        let mut layout = Layout::new(world, 1, &[], false);
        layout.n_vars = n;
        layout.slacks = n..n;
        layout
    }

    /// The program of `guards` for robot 0 over `steps`, with the
    /// workspace's rows left out where a guard holds the robot (`trust`)
    /// or kept everywhere; and its number of rows.
    fn program_of(world: &World, steps: usize, guards: &[Guard], trust: bool) -> (bool, usize) {
        let layout = Layout::new(world, steps, &[0], false);
        let held = if trust {
            held_in_place(world, &layout, guards)
        } else {
            vec![]
        };
        let mut rows = Rows::default();
        base_rows(world, &layout, false, &held, &mut rows);
        for (g, guard) in guards.iter().enumerate() {
            guard_rows(world, &layout, guard, g, &mut rows);
        }
        let n_rows = rows.eq.len() + rows.le.len();
        let outcome = run_clarabel(
            world,
            &layout,
            &rows,
            guards.len(),
            &mut ConvexStats::default(),
            false,
        );
        (matches!(outcome, LpOutcome::Feasible(_)), n_rows)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// Leaving out the workspace's rows where a cell holds the robot
        /// keeps the feasible set: a walk on the cell graph, its cells
        /// guarded at some of its steps, is feasible with them exactly when
        /// it is without them, and the program has four rows fewer per
        /// guarded step.
        #[test]
        fn cells_stand_in_for_the_workspace(
            moves in proptest::collection::vec((0usize..8, proptest::bool::ANY), 4..30),
        ) {
            let world = World::from_file("worlds/fig1-reach-avoid.toml")
                .expect("shipped world loads");
            let mut cell = world.start_cell(0);
            let mut guards = vec![];
            for (t, &(pick, guarded)) in moves.iter().enumerate() {
                let neighbours = &world.cells[cell].neighbours;
                if pick < neighbours.len() {
                    cell = neighbours[pick];
                }
                if guarded {
                    guards.push(Guard::InCell { robot: 0, t: t + 1, cell });
                }
            }
            let steps = moves.len();
            let (kept, kept_rows) = program_of(&world, steps, &guards, false);
            let (trusted, trusted_rows) = program_of(&world, steps, &guards, true);
            proptest::prop_assert_eq!(kept, trusted, "{:?}", guards);
            proptest::prop_assert_eq!(kept_rows, trusted_rows + 4 * guards.len());
        }
    }

    #[test]
    fn zero_coefficients_do_not_link_blocks() {
        let rows = [
            (vec![(0, 1.0), (1, 2.0)], 1.0, None),
            (vec![(2, 1.0), (1, 0.0), (3, -1.0)], 0.0, None),
            (vec![(4, 0.0)], 0.0, None),
        ];
        let refs: Vec<&Row> = rows.iter().collect();
        let blocks = independent_blocks(5, &refs);
        let vars: Vec<Vec<usize>> = blocks.iter().map(|b| b.vars.clone()).collect();
        assert_eq!(vars, vec![vec![0, 1], vec![2, 3], vec![4]]);
        let owned: Vec<Vec<usize>> = blocks.iter().map(|b| b.rows.clone()).collect();
        // The term-less row stays with the first block.
        assert_eq!(owned, vec![vec![0, 2], vec![1], vec![]]);
    }

    proptest::proptest! {
        /// The ranked support is the shortest run of the guards, heaviest
        /// weight first (`keep` before all), that holds every guard the
        /// test needs, whatever their weights; the whole set without
        /// weights; and it costs at most about 2 log₂ n programs, two
        /// when the heavy guards are the run.
        #[test]
        fn the_ranked_support_is_the_shortest_infeasible_run(
            weights in proptest::collection::vec(0.0f64..1.0, 1..40),
            needed_mask in proptest::collection::vec(proptest::bool::ANY, 40),
            keep_first in proptest::bool::ANY,
        ) {
            let n = weights.len();
            // Guard indices 10.. so that indices and positions differ.
            let set: Vec<usize> = (10..10 + n).collect();
            let keep = keep_first.then_some(10);
            let needed: Vec<usize> =
                set.iter().copied().filter(|&g| needed_mask[g - 10]).collect();
            let mut programs = 0;
            let found = ranked_support(&set, &weights, keep, |trial| {
                programs += 1;
                needed.iter().all(|g| trial.contains(g))
            });
            // The expected run: guards by weight, `keep` first, up to the
            // last needed one (or the first guard, when none is needed).
            let mut order: Vec<usize> = (0..n).collect();
            let rank = |i: usize| if Some(set[i]) == keep { f64::INFINITY } else { weights[i] };
            order.sort_by(|&a, &b| rank(b).total_cmp(&rank(a)));
            let max = weights.iter().cloned().fold(0.0, f64::max);
            let last_needed = order.iter().rposition(|&i| needed.contains(&set[i]));
            let expected_len = if max <= 0.0 {
                n
            } else {
                last_needed.map_or(1, |p| p + 1)
            };
            let mut expected: Vec<usize> = order[..expected_len].iter().map(|&i| set[i]).collect();
            expected.sort_unstable();
            proptest::prop_assert_eq!(&found, &expected);
            proptest::prop_assert!(needed.iter().all(|g| found.contains(g)));
            if let Some(k) = keep {
                proptest::prop_assert!(found.contains(&k));
            }
            let bound = 2 * (usize::BITS - n.leading_zeros()) as usize + 2;
            proptest::prop_assert!(programs <= bound, "{programs} programs for {n} guards");
            // When the guards of at least 1 % of the largest weight are
            // the run, two programs find it (one when it is one guard).
            let heavy = order
                .iter()
                .filter(|&&i| rank(i) >= SUPPORT_THRESHOLDS[0] * max)
                .count();
            if max > 0.0 && heavy == expected_len {
                proptest::prop_assert!(programs <= 2, "{programs} programs for the heavy run");
            }
        }
    }

    proptest::proptest! {
        /// The searches of a window's last and first step find the step
        /// where a monotone test turns, whatever the guess (right, wrong,
        /// out of range or none), in about log₂ n programs; a right guess
        /// of either step takes at most two, and without a guess a prefix
        /// infeasible only at its end takes one.
        #[test]
        fn the_window_searches_find_the_turning_step(
            hi in 0usize..60,
            turn in 0usize..60,
            // The guess's distance from the turning step: near it, it is
            // right or off by a few, and so out of range at the ends.
            offset in proptest::option::of(-3i64..=3),
        ) {
            let turn = turn.min(hi);
            let guess = offset.map(|d| (turn as i64 + d).max(0) as usize);
            let bound = 2 * (usize::BITS - hi.leading_zeros()) as usize + 3;
            // Prefixes up to n: infeasible from `turn` on.
            for (prefix_guess, gallop) in [(None, false), (None, true), (guess, false), (guess, true)] {
                let mut programs = 0;
                let last = least_infeasible_step(hi, prefix_guess, gallop, |n| {
                    programs += 1;
                    n >= turn
                });
                proptest::prop_assert_eq!(last, turn);
                proptest::prop_assert!(programs <= bound, "{programs} programs up to {hi}");
                if prefix_guess.is_some_and(|g| g == turn) && turn < hi {
                    proptest::prop_assert!(programs <= 2, "{programs} programs for a right guess");
                }
                if prefix_guess.is_none() && turn == hi && hi > 0 {
                    proptest::prop_assert_eq!(programs, 1);
                }
            }
            // Windows from n to `hi`: infeasible up to `turn`.
            let mut programs = 0;
            let first = greatest_infeasible_start(hi, guess, |n| {
                programs += 1;
                n <= turn
            });
            proptest::prop_assert_eq!(first, turn);
            proptest::prop_assert!(programs <= bound, "{programs} programs up to {hi}");
            if guess == Some(turn) && turn > 0 {
                proptest::prop_assert!(programs <= 2, "{programs} programs for a right guess");
            }
        }
    }

    proptest::proptest! {
        /// The window search finds the shortest infeasible size, whatever
        /// it is (1 included, though the doubling starts at 2), with the
        /// weights of that size's own program, and never runs one set of
        /// guards twice.
        #[test]
        fn the_shortest_window_is_the_smallest_infeasible_size(
            widest in 1usize..40,
            threshold in 1usize..45,
            // Steps without a guard: windows over them add nothing.
            empty in proptest::collection::vec(proptest::bool::ANY, 40),
        ) {
            // Guard g sits at step g + 1 unless that step is empty; a window
            // of s steps holds the guards at steps 1..=s.
            let window = |s: usize| -> Vec<usize> {
                (0..s).filter(|&g| !empty[g]).collect()
            };
            let mut sizes_run = vec![];
            let found = shortest_window(window, widest, |w| {
                let size = w.last().map_or(0, |&g| g + 1);
                sizes_run.push(w.len());
                (size >= threshold).then(|| vec![size as f64])
            });
            // Infeasible exactly when the window reaches the first guard at or after the threshold.
            let first_infeasible = (threshold..=widest).find(|&s| !empty[s - 1]);
            match first_infeasible {
                Some(s) => {
                    let (w, weights) = found.expect("an infeasible size exists");
                    proptest::prop_assert_eq!(&w, &window(s));
                    proptest::prop_assert_eq!(weights, vec![s as f64]);
                }
                None => proptest::prop_assert!(found.is_none()),
            }
            // No program twice for the same set of guards.
            let mut distinct = sizes_run.clone();
            distinct.sort_unstable();
            distinct.dedup();
            proptest::prop_assert_eq!(distinct.len(), sizes_run.len());
        }
    }

    #[test]
    fn a_variable_has_the_same_key_at_every_horizon() {
        let world = World::from_file("worlds/cross-2.toml").expect("shipped world loads");
        let short = Layout::new(&world, 2, &[0, 1], false);
        let long = Layout::new(&world, 3, &[0, 1], true);
        for (i, t, k) in [(0, 0, 0), (0, 1, 3), (1, 1, 2)] {
            let key = short.key(&world, short.x(&world, i, t, k));
            assert_eq!(key, long.key(&world, long.x(&world, i, t, k)));
            assert_eq!(key.map(|k| (k.robot, k.input, k.t)), Some((i, false, t)));
            let input = short.key(&world, short.u(&world, i, t, 1));
            assert_eq!(input, long.key(&world, long.u(&world, i, t, 1)));
            assert_eq!(input.map(|k| (k.robot, k.input, k.k)), Some((i, true, 1)));
        }
        // The objective's |u| bounds mean nothing outside their program.
        assert_eq!(long.key(&world, long.s(&world, 1, 0, 0)), None);
    }

    #[test]
    fn a_known_solution_answers_only_the_blocks_it_satisfies() {
        let key = |t| VarKey {
            robot: 0,
            input: false,
            t,
            k: 0,
        };
        let mut recent = RecentSolutions::default();
        recent.remember(vec![(key(1), 1.5), (key(0), 0.5), (key(2), 3.0)]);
        let block = Block {
            vars: vec![4, 7],
            rows: vec![0, 1],
        };
        let keys = [Some(key(0)), Some(key(1))];
        // x4 + x7 = 2 and x4 ≤ 1: the known 0.5, 1.5 satisfy it.
        let fits = [
            (vec![(4, 1.0), (7, 1.0)], 2.0, None),
            (vec![(4, 1.0)], 1.0, Some(0)),
        ];
        let fits: Vec<&Row> = fits.iter().collect();
        assert_eq!(
            recent.satisfying(&keys, &block, &fits, 1),
            Some(vec![0.5, 1.5])
        );
        // x4 ≥ 0.6 (a guard's row) is missed by more than the tolerance.
        let misses = [
            (vec![(4, 1.0), (7, 1.0)], 2.0, None),
            (vec![(4, -1.0)], -0.6, Some(0)),
        ];
        let misses: Vec<&Row> = misses.iter().collect();
        assert_eq!(recent.satisfying(&keys, &block, &misses, 1), None);
        // A miss within the tolerance is clarabel's own accuracy, and fits.
        let close = [
            (vec![(4, 1.0), (7, 1.0)], 2.0 + 1e-9, None),
            (vec![(4, 1.0)], 1.0, Some(0)),
        ];
        let close: Vec<&Row> = close.iter().collect();
        assert!(recent.satisfying(&keys, &block, &close, 1).is_some());
        // A variable the solution does not know (a later sample) is no answer.
        let unknown = [Some(key(0)), Some(key(5))];
        assert_eq!(recent.satisfying(&unknown, &block, &fits, 1), None);
    }

    #[test]
    fn an_infeasible_block_alone_carries_the_farkas_weights() {
        let world = World::from_file("worlds/cross-2.toml").expect("shipped world loads");
        // Variable 3 is in no row: a block of its own that needs no solve.
        let layout = bare_layout(&world, 4);
        // Block {0, 1}: x0 + x1 = 1, x0, x1 ≥ 0 (guard 0), feasible.
        // Block {2}: x2 ≤ −1 (guard 1) and x2 ≥ 0 (guard 2), infeasible.
        let mut rows = Rows::default();
        rows.eq(vec![(0, 1.0), (1, 1.0)], 1.0, Some(0));
        rows.le(vec![(0, -1.0)], 0.0, Some(0));
        rows.le(vec![(1, -1.0)], 0.0, Some(0));
        rows.le(vec![(2, 1.0)], -1.0, Some(1));
        rows.le(vec![(2, -1.0)], 0.0, Some(2));
        match run_clarabel(
            &world,
            &layout,
            &rows,
            3,
            &mut ConvexStats::default(),
            false,
        ) {
            LpOutcome::Infeasible { weights } => {
                assert_eq!(
                    weights[0], 0.0,
                    "the feasible block has no weight: {weights:?}"
                );
                assert!(weights[1] > 0.0 && weights[2] > 0.0, "{weights:?}");
            }
            other => panic!("expected infeasible, got {other:?}"),
        }
        // Without guard 2 both blocks are feasible, and so is the program.
        rows.le.pop();
        assert!(matches!(
            run_clarabel(
                &world,
                &layout,
                &rows,
                3,
                &mut ConvexStats::default(),
                false
            ),
            LpOutcome::Feasible(_)
        ));
    }
}
