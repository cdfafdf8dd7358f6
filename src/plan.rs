//! A plan (a lasso of states, inputs and cells for every robot) and its
//! independent re-check.
//!
//! [`verify`] shares nothing with the encoder: it re-simulates the dynamics,
//! checks bounds, cells, obstacles and separations from the numbers alone, and
//! evaluates ψ by direct LTL semantics ([`crate::ltl::holds_on_lasso`]) on
//! region labels computed from the positions and the region polygons. A plan
//! that fails it is a bug in the planner, never an output.

use crate::ltl::{holds_on_lasso, Atom};
use crate::world::{LoopEnd, Robot, World};
use serde::{Deserialize, Serialize};

/// One robot's part of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotPlan {
    /// Robot name, as in the world file.
    pub name: String,
    /// States x_0..x_L.
    pub states: Vec<Vec<f64>>,
    /// Inputs u_0..u_{L−1}, held over each dt.
    pub inputs: Vec<Vec<f64>>,
    /// Positions (x, y) at each step, in metres.
    pub positions: Vec<[f64; 2]>,
    /// Cell id at each step (ids of the world's decomposition).
    pub cells: Vec<usize>,
    /// Names of the regions containing the robot at each step.
    pub labels: Vec<Vec<String>>,
}

/// A lasso plan for the whole team: steps 0..=L, and when `loop_start` is
/// `Some(k)` the behaviour repeats steps k..=L forever (x_L = x_{k−1}).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The horizon L.
    pub horizon: usize,
    /// The loop start k (1 ≤ k ≤ L), or none for a plan whose every extension satisfies ψ.
    pub loop_start: Option<usize>,
    /// Sampling time in seconds of the plan's steps.
    pub dt: f64,
    /// One entry per robot, in world order.
    pub robots: Vec<RobotPlan>,
}

/// Tolerance of the re-check on equalities and bounds (the LP is solved by an
/// interior-point method to about 1e-8).
pub const TOLERANCE: f64 = 1e-6;

/// Re-checks a plan from scratch against the world; returns every problem found.
pub fn verify(world: &World, plan: &Plan) -> Result<(), Vec<String>> {
    let mut problems = vec![];
    let l = plan.horizon;
    if plan.robots.len() != world.robots.len() {
        return Err(vec![format!(
            "the plan has {} robots, the world {}",
            plan.robots.len(),
            world.robots.len()
        )]);
    }
    match plan.loop_start {
        Some(k) if k == 0 || k > l => problems.push(format!("loop start {k} is outside 1..={l}")),
        Some(k) if world.planner.loop_end == LoopEnd::LastStep
            && k + world.planner.dwell != l + 1 =>
        {
            problems.push(format!(
                "the loop starts at sample {k}, but planner.loop = \"last\" allows only the last plan step's (sample {})",
                (l + 1).saturating_sub(world.planner.dwell)
            ))
        }
        Some(_) => {}
        None => problems.push("the plan is not a lasso: it has no loop, so the robots' behaviour after its end is undefined".into()),
    }
    for (i, (robot, rp)) in world.robots.iter().zip(&plan.robots).enumerate() {
        verify_robot(world, plan, i, robot, rp, &mut problems);
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    for t in 0..=l {
        for a in 0..plan.robots.len() {
            for b in a + 1..plan.robots.len() {
                let (pa, pb) = (plan.robots[a].positions[t], plan.robots[b].positions[t]);
                let d = f64::max((pa[0] - pb[0]).abs(), (pa[1] - pb[1]).abs());
                if d < world.epsilon - TOLERANCE {
                    problems.push(format!(
                        "{} and {} are {d:.3} apart at step {t}, less than ε = {}",
                        plan.robots[a].name, plan.robots[b].name, world.epsilon
                    ));
                }
            }
        }
    }
    if !formula_holds(world, plan) {
        problems.push("the mission ψ does not hold on the plan's lasso of region labels".into());
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems)
    }
}

/// One robot's part of [`verify`]: names and sizes, the start state, the
/// dynamics, the bounds, the cells and the loop closure.
fn verify_robot(
    world: &World,
    plan: &Plan,
    i: usize,
    robot: &Robot,
    rp: &RobotPlan,
    problems: &mut Vec<String>,
) {
    let l = plan.horizon;
    let name = &robot.name;
    if rp.name != *name {
        problems.push(format!(
            "robot {i} is named {} in the plan, {name} in the world",
            rp.name
        ));
    }
    let (n, m) = (robot.state_dim(), robot.input_dim());
    if rp.states.len() != l + 1
        || rp.inputs.len() != l
        || rp.cells.len() != l + 1
        || rp.positions.len() != l + 1
        || rp.states.iter().any(|x| x.len() != n)
        || rp.inputs.iter().any(|u| u.len() != m)
    {
        problems.push(format!(
            "{name}: the plan's arrays do not have the sizes of horizon {l}"
        ));
        return;
    }
    let dist0 = (0..n)
        .map(|k| (rp.states[0][k] - robot.x0[k]).abs())
        .fold(0.0, f64::max);
    if dist0 > TOLERANCE {
        problems.push(format!(
            "{name}: x_0 differs from the start state by {dist0:.2e}"
        ));
    }
    for t in 0..l {
        for k in 0..n {
            let mut next = 0.0;
            for c in 0..n {
                next += robot.a[(k, c)] * rp.states[t][c];
            }
            for c in 0..m {
                next += robot.b[(k, c)] * rp.inputs[t][c];
            }
            let residual = (next - rp.states[t + 1][k]).abs();
            if residual > TOLERANCE {
                problems.push(format!(
                    "{name}: dynamics residual {residual:.2e} at step {} (state {k})",
                    t + 1
                ));
            }
        }
        for (c, u) in rp.inputs[t].iter().enumerate() {
            if u.abs() > robot.u_max + TOLERANCE {
                problems.push(format!(
                    "{name}: |u[{c}]| = {:.4} > u_max at step {t}",
                    u.abs()
                ));
            }
        }
    }
    for (t, x) in rp.states.iter().enumerate() {
        for (k, v) in x.iter().enumerate() {
            if !robot.position_index.contains(&k) && v.abs() > robot.x_max + TOLERANCE {
                problems.push(format!(
                    "{name}: |x[{k}]| = {:.4} > x_max at step {t}",
                    v.abs()
                ));
            }
        }
        let p = robot.position(x);
        let listed = rp.positions[t];
        if (p[0] - listed[0]).abs() > TOLERANCE || (p[1] - listed[1]).abs() > TOLERANCE {
            problems.push(format!(
                "{name}: listed position differs from the state at step {t}"
            ));
        }
        let Some(cell) = world.cells.get(rp.cells[t]) else {
            problems.push(format!("{name}: unknown cell {} at step {t}", rp.cells[t]));
            continue;
        };
        if !cell.polygon.contains(p, TOLERANCE) {
            problems.push(format!(
                "{name}: position ({:.3}, {:.3}) at step {t} is outside its cell {}",
                p[0], p[1], cell.id
            ));
        }
        if let Some(o) = world.in_obstacle(p) {
            problems.push(format!(
                "{name}: position at step {t} is inside obstacle {}",
                world.obstacles[o].name
            ));
        }
        if t > 0
            && !world.cells[rp.cells[t - 1]]
                .neighbours
                .contains(&rp.cells[t])
        {
            problems.push(format!(
                "{name}: cells at steps {} and {t} are not adjacent",
                t - 1
            ));
        }
    }
    if let Some(k) = plan.loop_start.filter(|&k| k >= 1 && k <= l) {
        let gap = (0..n)
            .map(|c| (rp.states[l][c] - rp.states[k - 1][c]).abs())
            .fold(0.0, f64::max);
        if gap > TOLERANCE {
            problems.push(format!(
                "{name}: the loop does not close: |x_L − x_(k−1)| = {gap:.2e}"
            ));
        }
    }
}

/// ψ by direct semantics on the plan's lasso, labelled from the positions.
pub fn formula_holds(world: &World, plan: &Plan) -> bool {
    let mut atom =
        |t: usize, a: &Atom| a.holds(|i, area| world.in_area(area, plan.robots[i].positions[t]));
    holds_on_lasso(&world.formula, plan.horizon + 1, plan.loop_start, &mut atom)
}
