//! The plan as a continuous-time reference: which plan step is executed when
//! (the prefix, then the loop again and again), and where the robot should be
//! between two samples.
//!
//! The reference is exact where the model says what happens between samples:
//! for an integrator chain it is the chain's zero-order-hold solution.
//! Explicit discrete-time `A`, `B` say nothing about the motion between
//! samples (many continuous models, or none, sample to the same matrices), so
//! for them the reference interpolates the planned positions along the
//! executed lasso ([`super::interpolate`], C¹ and monotone per axis on every
//! step).

use super::interpolate::{hermite, slopes};
use crate::plan::Plan;
use crate::world::dynamics::integrator_chain;
use crate::world::Robot;

/// The order of executed plan steps and samples of a lasso run.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// For every executed step s (of length dt), the plan step j whose input
    /// u_j is held and whose state x_j starts it.
    pub steps: Vec<usize>,
    /// For every executed sample s (time s·dt), the plan sample it should match.
    pub samples: Vec<usize>,
    /// The position in `samples` that follows the last one on the executed
    /// lasso (the start of the last loop pass), or `None` without a loop.
    pub loop_position: Option<usize>,
    /// For every loop pass p = 0 (the prefix) ..= loops, the executed sample
    /// that ends it (it should equal the state at the loop's entry, x_(k−1)).
    pub pass_ends: Vec<usize>,
    /// The executed sample of the loop's entry state x_(k−1), if there is a loop.
    pub loop_entry: Option<usize>,
}

impl Schedule {
    /// The schedule of a plan with horizon `horizon` and loop start
    /// `loop_start` (1 ≤ k ≤ L), executed with `loops` extra passes of the
    /// loop: steps 0..L, then `loops` times the steps k−1..L (the loop closes
    /// with x_L = x_(k−1)). Without a loop only the prefix is executed.
    pub fn new(horizon: usize, loop_start: Option<usize>, loops: usize) -> Schedule {
        let mut steps: Vec<usize> = (0..horizon).collect();
        let mut samples: Vec<usize> = (0..=horizon).collect();
        let mut pass_ends = vec![horizon];
        let (loop_position, loop_entry) = match loop_start {
            Some(k) if k >= 1 && k <= horizon => {
                let period = horizon - k + 1;
                for _ in 0..loops {
                    steps.extend(k - 1..horizon);
                    samples.extend(k..=horizon);
                    pass_ends.push(samples.len() - 1);
                }
                (Some(k + loops * period), Some(k - 1))
            }
            _ => (None, None),
        };
        if loop_position.is_none() {
            pass_ends.truncate(1);
        }
        Schedule {
            steps,
            samples,
            loop_position,
            pass_ends,
            loop_entry,
        }
    }
}

/// How a robot's reference between samples is known.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// A chain of K integrators per axis: the exact zero-order-hold solution.
    Chain(usize),
    /// Other dynamics: an interpolation of the positions, which sit at these
    /// indices of the model's state.
    Interpolated {
        /// The indices of x and y in the state.
        position: [usize; 2],
    },
}

impl Motion {
    /// The motion of `robot`'s reference: a chain when [`chain_order`]
    /// recognises one, an interpolation otherwise.
    pub fn of(robot: &Robot) -> Motion {
        match chain_order(robot) {
            Some(k) => Motion::Chain(k),
            None => Motion::Interpolated {
                position: robot.position_index,
            },
        }
    }

    /// The chain order K, if the dynamics are a chain.
    pub fn order(self) -> Option<usize> {
        match self {
            Motion::Chain(k) => Some(k),
            Motion::Interpolated { .. } => None,
        }
    }
}

/// The order K of a robot's integrator chain (state `[x, y, x', y', …]`,
/// input the K-th derivative): from the world file's `integrators`, or
/// recognised in explicit `A`, `B` matrices equal to a chain's. `None` for
/// other dynamics.
pub fn chain_order(robot: &Robot) -> Option<usize> {
    if let Some(k) = robot.integrators {
        return Some(k);
    }
    let n = robot.state_dim();
    if !n.is_multiple_of(2) || n == 0 || robot.input_dim() != 2 || robot.position_index != [0, 1] {
        return None;
    }
    let k = n / 2;
    let (a, b) = integrator_chain(k, robot.dt);
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + y.abs());
    let same = a.iter().zip(robot.a.iter()).all(|(x, y)| close(*y, *x))
        && b.iter().zip(robot.b.iter()).all(|(x, y)| close(*y, *x));
    same.then_some(k)
}

/// The state at time `tau` after a sample of a chain of `order` integrators
/// per axis, starting from `x` (length 2·order) with the input `u` (length 2)
/// held: derivative i of axis a is
/// `Σ_{m=i}^{K−1} x[2m+a] τ^(m−i)/(m−i)! + u[a] τ^(K−i)/(K−i)!`.
pub fn chain_state(order: usize, x: &[f64], u: &[f64], tau: f64) -> Vec<f64> {
    // coef[m] = τ^m / m!
    let mut coef = vec![1.0; order + 1];
    for m in 1..=order {
        coef[m] = coef[m - 1] * tau / m as f64;
    }
    let mut out = vec![0.0; 2 * order];
    for i in 0..order {
        for a in 0..2 {
            let mut v = u[a] * coef[order - i];
            for m in i..order {
                v += x[2 * m + a] * coef[m - i];
            }
            out[2 * i + a] = v;
        }
    }
    out
}

/// Position and velocity of the reference at `tau` into a step, for a chain
/// of `order` integrators (for order 1 the velocity is the input itself).
pub fn chain_position_velocity(
    order: usize,
    x: &[f64],
    u: &[f64],
    tau: f64,
) -> ([f64; 2], [f64; 2]) {
    let s = chain_state(order, x, u, tau);
    if order == 1 {
        ([s[0], s[1]], [u[0], u[1]])
    } else {
        ([s[0], s[1]], [s[2], s[3]])
    }
}

/// The reference of one robot of a plan along a schedule.
#[derive(Debug, Clone)]
pub struct Reference<'a> {
    dt: f64,
    inputs: &'a [Vec<f64>],
    steps: &'a [usize],
    path: Path<'a>,
}

/// The reference's position between samples.
#[derive(Debug, Clone)]
enum Path<'a> {
    /// The chain's solution from the plan's state at the step's start.
    Chain {
        order: usize,
        states: &'a [Vec<f64>],
    },
    /// Executed step s runs from `knots[s]` to `knots[s + 1]` (m) with
    /// `slopes` (m/s) at the knots.
    Interpolated {
        knots: Vec<[f64; 2]>,
        slopes: Vec<[f64; 2]>,
    },
}

impl<'a> Reference<'a> {
    /// The reference of robot `robot` of `plan`, whose dynamics are
    /// `motion`, executed along `schedule`.
    pub fn new(plan: &'a Plan, robot: usize, motion: Motion, schedule: &'a Schedule) -> Self {
        let rp = &plan.robots[robot];
        let path = match motion {
            Motion::Chain(order) => Path::Chain {
                order,
                states: &rp.states,
            },
            Motion::Interpolated { position } => {
                let at = |j: usize| [rp.states[j][position[0]], rp.states[j][position[1]]];
                let (knots, slopes) = knots_and_slopes(plan, schedule, at);
                Path::Interpolated { knots, slopes }
            }
        };
        Reference {
            dt: plan.dt,
            inputs: &rp.inputs,
            steps: &schedule.steps,
            path,
        }
    }

    /// The executed step `s` clamped to the last one.
    fn clamp(&self, s: usize) -> usize {
        s.min(self.steps.len().saturating_sub(1))
    }

    /// The plan step executed in executed step `s` (clamped to the last one).
    pub fn plan_step(&self, s: usize) -> usize {
        self.steps[self.clamp(s)]
    }

    /// The plan's input held during executed step `s`.
    pub fn input(&self, s: usize) -> &[f64] {
        &self.inputs[self.plan_step(s)]
    }

    /// Reference position (m) and velocity (m/s) `tau` seconds into executed
    /// step `s`.
    pub fn position_velocity(&self, s: usize, tau: f64) -> ([f64; 2], [f64; 2]) {
        match &self.path {
            Path::Chain { order, states } => {
                let j = self.plan_step(s);
                chain_position_velocity(*order, &states[j], &self.inputs[j], tau)
            }
            Path::Interpolated { knots, slopes } => {
                let s = self.clamp(s);
                let (p, v, _) = hermite(
                    [knots[s], knots[s + 1]],
                    [slopes[s], slopes[s + 1]],
                    self.dt,
                    tau,
                );
                (p, v)
            }
        }
    }

    /// The reference's mean acceleration (m/s²) over the `h` seconds from
    /// `tau` into executed step `s` (within the step): the feed-forward that
    /// carries a body's velocity exactly along the reference over one
    /// physics step.
    pub fn mean_acceleration(&self, s: usize, tau: f64, h: f64) -> [f64; 2] {
        let (_, v0) = self.position_velocity(s, tau);
        let (_, v1) = self.position_velocity(s, (tau + h).min(self.dt));
        let span = (tau + h).min(self.dt) - tau;
        if span <= 0.0 {
            return [0.0; 2];
        }
        [(v1[0] - v0[0]) / span, (v1[1] - v0[1]) / span]
    }

    /// The chain order K, `None` for an interpolated reference.
    pub fn order(&self) -> Option<usize> {
        match self.path {
            Path::Chain { order, .. } => Some(order),
            Path::Interpolated { .. } => None,
        }
    }

    /// Seconds between samples.
    pub fn dt(&self) -> f64 {
        self.dt
    }
}

/// The interpolation knots of an executed lasso, one per executed sample
/// (the position `at` plan sample j gives), and their slopes. Where the
/// lasso says where the robot comes from or goes next, that neighbour shapes
/// the slope at the end knot: after the last executed sample (x_L = x_(k−1))
/// the loop goes on with sample k; before the start, a loop from the first
/// step (k = 1, x_L = x_0) comes from sample L − 1. So the velocity at the end
/// of every loop pass is the one the loop continues with.
fn knots_and_slopes(
    plan: &Plan,
    schedule: &Schedule,
    at: impl Fn(usize) -> [f64; 2],
) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let knots: Vec<[f64; 2]> = schedule.samples.iter().map(|&j| at(j)).collect();
    let before = (plan.loop_start == Some(1) && plan.horizon >= 2).then(|| at(plan.horizon - 1));
    let after = plan.loop_start.map(&at);
    let mut extended = Vec::with_capacity(knots.len() + 2);
    extended.extend(before);
    extended.extend_from_slice(&knots);
    extended.extend(after);
    let all = slopes(&extended, plan.dt);
    let first = usize::from(before.is_some());
    let slopes = all[first..first + knots.len()].to_vec();
    (knots, slopes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_of_a_lasso() {
        // L = 4, k = 2: prefix 0..4, loop steps 1..4 (x_4 = x_1).
        let s = Schedule::new(4, Some(2), 2);
        assert_eq!(s.steps, vec![0, 1, 2, 3, 1, 2, 3, 1, 2, 3]);
        assert_eq!(s.samples, vec![0, 1, 2, 3, 4, 2, 3, 4, 2, 3, 4]);
        assert_eq!(s.loop_position, Some(8));
        assert_eq!(s.samples[8], 2);
        assert_eq!(s.pass_ends, vec![4, 7, 10]);
        assert_eq!(s.loop_entry, Some(1));
        let none = Schedule::new(3, None, 5);
        assert_eq!(none.steps, vec![0, 1, 2]);
        assert_eq!(none.loop_position, None);
        assert_eq!(none.pass_ends, vec![3]);
        let zero = Schedule::new(3, Some(3), 0);
        assert_eq!(zero.loop_position, Some(3));
    }

    #[test]
    fn chain_state_matches_the_discretisation() {
        for k in 1..=4 {
            let dt = 0.5;
            let (a, b) = integrator_chain(k, dt);
            let x: Vec<f64> = (0..2 * k).map(|i| 0.3 * i as f64 - 0.7).collect();
            let u = [0.2, -0.1];
            let next = chain_state(k, &x, &u, dt);
            for r in 0..2 * k {
                let mut v = 0.0;
                for c in 0..2 * k {
                    v += a[(r, c)] * x[c];
                }
                v += b[(r, 0)] * u[0] + b[(r, 1)] * u[1];
                assert!((v - next[r]).abs() < 1e-12, "k = {k}, row {r}");
            }
        }
    }

    /// A one-robot plan whose positions sit at indices 2 and 3 of a
    /// four-component state: x_4 = x_1, so the loop is samples 1..4.
    fn lasso_plan() -> Plan {
        let positions = [[0.0, 0.0], [0.5, 0.2], [1.0, 0.8], [0.6, 1.1], [0.5, 0.2]];
        Plan {
            horizon: 4,
            loop_start: Some(2),
            dt: 0.5,
            robots: vec![crate::plan::RobotPlan {
                name: "r1".into(),
                states: positions
                    .iter()
                    .map(|p| vec![9.0, -9.0, p[0], p[1]])
                    .collect(),
                inputs: vec![vec![0.1, 0.2]; 4],
                positions: positions.to_vec(),
                cells: vec![0; 5],
                labels: vec![vec![]; 5],
            }],
        }
    }

    #[test]
    fn an_interpolated_reference_follows_the_executed_lasso() {
        let plan = lasso_plan();
        let schedule = Schedule::new(4, Some(2), 2);
        let motion = Motion::Interpolated { position: [2, 3] };
        let r = Reference::new(&plan, 0, motion, &schedule);
        assert_eq!(r.order(), None);
        let dt = plan.dt;
        for s in 0..schedule.steps.len() {
            let (start, v_start) = r.position_velocity(s, 0.0);
            let (end, v_end) = r.position_velocity(s, dt);
            assert_eq!(
                start, plan.robots[0].positions[schedule.samples[s]],
                "step {s}"
            );
            assert_eq!(
                end,
                plan.robots[0].positions[schedule.samples[s + 1]],
                "step {s}"
            );
            assert_eq!(r.input(s), &plan.robots[0].inputs[schedule.steps[s]][..]);
            if s > 0 {
                // C¹ across samples: the velocity is continuous.
                let (_, v_before) = r.position_velocity(s - 1, dt);
                for a in 0..2 {
                    assert!((v_before[a] - v_start[a]).abs() < 1e-12, "step {s}");
                }
            }
            // The mean acceleration over a whole step is the velocity change.
            let m = r.mean_acceleration(s, 0.0, dt);
            for a in 0..2 {
                assert!((m[a] * dt - (v_end[a] - v_start[a])).abs() < 1e-12);
            }
        }
        // Every loop pass ends with the velocity the loop goes on with, the
        // last one too (the lasso continues with sample k beyond the run).
        let velocity_at = |sample: usize| r.position_velocity(sample - 1, dt).1;
        let ends: Vec<[f64; 2]> = schedule.pass_ends.iter().map(|&e| velocity_at(e)).collect();
        for e in &ends[1..] {
            assert_eq!(*e, ends[0]);
        }
    }
}
