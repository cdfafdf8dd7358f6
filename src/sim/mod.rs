//! Execution: a plan driven through rigid-body physics (rapier2d), checked at
//! every physics step (parry2d).
//!
//! The world's obstacles and the workspace walls are static colliders; each
//! robot is a dynamic body of mass [`ROBOT_MASS`] with a square footprint of
//! half-extent [`crate::world::Robot::footprint`], rotations locked (so the
//! footprint stays axis-aligned and ∞-norm separation is footprint distance).
//! There is no gravity, friction or restitution.
//!
//! The plan's inputs are held over each `dt` (zero-order hold). A robot
//! with a chain of K ≥ 2 integrators per axis is driven by a force: the
//! commanded acceleration is the feed-forward of the plan's continuous-time
//! reference (for K = 2 the input itself; for K ≥ 3 the mean over the physics
//! step of an actuator state that integrates the plan's input through the
//! derivatives 2..K−1) plus PD feedback on the position and velocity error
//! against the exact zero-order-hold trajectory between samples. A robot with
//! one integrator is driven by velocity: the input plus P feedback on
//! position. Commands beyond the input bound ū saturate (K ≤ 2), as an
//! actuator would. `open_loop` drops the feedback.
//!
//! Any other dynamics (explicit discrete-time `A`, `B` that are not a chain)
//! give no trajectory between samples and no state the body has besides its
//! position and velocity. Such a robot is driven by force along a smooth
//! interpolation of its planned positions ([`mod@interpolate`]): the
//! feed-forward is the interpolation's mean acceleration over the physics
//! step, plus the same PD feedback, unsaturated (the model's input is not the
//! body's acceleration). Its positions, clearances, separations and labels
//! are checked as for a chain; its frames hold the body's `[x, y, x', y']`
//! and the plan's input, and the model's other states are not executed, so
//! their bound x̄ is not checked.
//!
//! The lasso is executed: the prefix 0..L, then the loop (steps k−1..L)
//! `loops` more times. Seeded Gaussian disturbance forces can be added, and
//! the model errors of [`uncertainty`] (mass, actuator gain, start position,
//! sensor noise, input delay).
//!
//! [`checks`] holds the safety checks; [`mod@reference`] the schedule and the
//! continuous-time reference.

pub mod checks;
pub mod interpolate;
mod physics;
pub mod reference;
pub mod uncertainty;

pub use checks::{Extreme, LabelChange, RobotFacts, SafetyReport, Violated, Violation};
pub use reference::{Motion, Schedule};
pub use uncertainty::RobotDraw;

use crate::plan::Plan;
use crate::world::World;
use reference::Reference;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Mass of every robot body in kg: forces in N are accelerations in m/s².
pub const ROBOT_MASS: f64 = 1.0;

/// How to execute a plan. Missing fields take their defaults when read
/// back from a log.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct SimOptions {
    /// Physics rate in Hz (default 100). The physics step is
    /// dt / ⌈dt · rate⌉, so that the plan's samples fall on physics steps.
    pub rate: f64,
    /// How many more times the loop is executed after the prefix (default 1).
    pub loops: usize,
    /// Feed-forward only: no feedback on the tracking error.
    pub open_loop: bool,
    /// Proportional gain on the position error, 1/s², for force-driven
    /// robots (default 4).
    pub position_gain: f64,
    /// Derivative gain on the velocity error, 1/s, for force-driven robots
    /// (default 4; with the default `position_gain`, critically damped).
    pub velocity_gain: f64,
    /// Proportional gain on the position error, 1/s, for velocity-driven
    /// (first-order) robots (default 2).
    pub first_order_gain: f64,
    /// Standard deviation in N of the disturbance force on each axis of each
    /// robot (default 0: none).
    pub noise_sigma: f64,
    /// Seconds each disturbance force is held before a new one is drawn
    /// (default 0.1; at least one physics step).
    pub noise_hold: f64,
    /// Seed of the disturbance generator (ChaCha8) and of every draw of
    /// [`uncertainty`].
    pub seed: u64,
    /// Each robot's mass is drawn uniformly in [1 − R, 1 + R] times the
    /// nominal [`ROBOT_MASS`] (default 0; R < 1).
    pub mass_error: f64,
    /// Each robot's actuator gain is drawn uniformly in [1 − R, 1 + R]
    /// (default 0; R < 1).
    pub gain_error: f64,
    /// Standard deviation in m of the Gaussian noise on the position the
    /// feedback sees, per axis and physics step (default 0).
    pub sensor_noise: f64,
    /// Physics steps between a command and its effect (default 0).
    pub delay: usize,
    /// Each robot starts up to this far (m, per axis, uniform) from the
    /// plan's start, in free space (default 0).
    pub start_error: f64,
    /// Each robot's mass, gain and start offset as given, instead of drawn
    /// from the seed (what a falsification found; default none).
    pub draws: Option<Vec<RobotDraw>>,
    /// Set from elsewhere (Ctrl-C) to stop the execution with [`SimError::Interrupted`].
    #[serde(skip)]
    pub interrupt: Option<Arc<AtomicBool>>,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            rate: 100.0,
            loops: 1,
            open_loop: false,
            position_gain: 4.0,
            velocity_gain: 4.0,
            first_order_gain: 2.0,
            noise_sigma: 0.0,
            noise_hold: 0.1,
            seed: 0,
            mass_error: 0.0,
            gain_error: 0.0,
            sensor_noise: 0.0,
            delay: 0,
            start_error: 0.0,
            draws: None,
            interrupt: None,
        }
    }
}

impl SimOptions {
    /// Physics steps per plan sample for a plan step `dt`.
    pub fn steps_per_sample(&self, dt: f64) -> usize {
        ((dt * self.rate - 1e-9).ceil() as usize).max(1)
    }

    /// Checks that every option is in range.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str| Err(SimError::BadOptions(what.to_string()));
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return bad("the physics rate must be a positive number of Hz");
        }
        if self.rate > 100_000.0 {
            return bad("the physics rate must be at most 100000 Hz");
        }
        for (name, v) in [
            ("position gain", self.position_gain),
            ("velocity gain", self.velocity_gain),
            ("first-order gain", self.first_order_gain),
            ("noise sigma", self.noise_sigma),
            ("sensor noise", self.sensor_noise),
            ("start error", self.start_error),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(&format!("the {name} must be a finite number ≥ 0"));
            }
        }
        if !(self.noise_hold.is_finite() && self.noise_hold > 0.0) {
            return bad("the noise hold time must be a positive number of seconds");
        }
        for (name, r) in [("mass", self.mass_error), ("gain", self.gain_error)] {
            if !(r.is_finite() && (0.0..1.0).contains(&r)) {
                return bad(&format!(
                    "the {name} error must be a number in [0, 1) (a relative error)"
                ));
            }
        }
        if self.delay > 10_000 {
            return bad("the input delay must be at most 10000 physics steps");
        }
        if self.loops > 1000 {
            return bad("at most 1000 loop repetitions");
        }
        Ok(())
    }
}

/// Why a plan could not be executed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SimError {
    /// The plan does not belong to the world (robots, dimensions, sizes, dt).
    #[error("the plan does not belong to the world: {0}")]
    PlanMismatch(String),
    /// Options out of range.
    #[error("bad simulation options: {0}")]
    BadOptions(String),
    /// Stopped from outside (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
}

/// One robot's state at one physics frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Simulation time in seconds.
    pub t: f64,
    /// The executed state in the order of the dynamics: position and velocity
    /// of the body (`[x, y]` for a first-order robot, `[x, y, x', y']` for
    /// two integrators), then for K ≥ 3 the commanded acceleration
    /// (feed-forward plus feedback) and the actuator's higher derivatives.
    /// For dynamics that are not a chain, the body's `[x, y, x', y']` only
    /// (see [`executed_state_dim`]).
    pub state: Vec<f64>,
    /// The input applied from this frame to the next: the commanded velocity
    /// (K = 1), the commanded acceleration (K = 2, after saturation), or the
    /// plan's input fed to the actuator (K ≥ 3) or held while the body tracks
    /// an interpolated reference (other dynamics). The last frame repeats the
    /// last step's input.
    pub input: Vec<f64>,
    /// The reference position of the plan at this time.
    pub reference: [f64; 2],
    /// What the physics pushed the robot away from during the physics step
    /// that ended at this frame (a contact impulse): obstacle names,
    /// [`WORKSPACE`] for the walls, other robots' names; sorted.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<String>,
}

/// The name of the workspace walls in contacts and clearances (not a valid
/// world-file name, so it cannot clash with one).
pub const WORKSPACE: &str = "workspace boundary";

/// One robot's executed trace.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotTrace {
    /// The robot's name.
    pub name: String,
    /// Its integrator-chain order K; `None` for other dynamics, whose
    /// reference interpolates the planned positions.
    pub order: Option<usize>,
    /// One frame per physics step, and the initial one.
    pub frames: Vec<Frame>,
}

/// An executed plan: the trace of every robot and what the checks found.
#[derive(Debug, Clone)]
pub struct Execution {
    /// The world's name.
    pub world: String,
    /// The options it ran with.
    pub options: SimOptions,
    /// The plan's sampling time (s).
    pub dt: f64,
    /// The physics step (s).
    pub step: f64,
    /// Physics steps per plan step.
    pub steps_per_sample: usize,
    /// The plan's horizon L.
    pub horizon: usize,
    /// The plan's loop start k.
    pub loop_start: Option<usize>,
    /// Which plan step ran when, and the executed lasso's loop.
    pub schedule: Schedule,
    /// The traces, in world order.
    pub robots: Vec<RobotTrace>,
    /// The safety checks' findings over every physics frame.
    pub safety: SafetyReport,
    /// Wall-clock seconds of the execution and its checks (0 when rebuilt from a log).
    pub wall_seconds: f64,
    /// What each robot drew from the uncertainty model, in world order.
    pub draws: Vec<RobotDraw>,
}

impl Execution {
    /// Simulated seconds.
    pub fn duration(&self) -> f64 {
        self.schedule.steps.len() as f64 * self.dt
    }

    /// Number of executed samples (positions of the executed lasso).
    pub fn samples(&self) -> usize {
        self.schedule.samples.len()
    }

    /// The executed position of robot `robot` at executed sample `s` (time s·dt).
    pub fn sample_position(&self, robot: usize, s: usize) -> [f64; 2] {
        let st = &self.robots[robot].frames[s * self.steps_per_sample].state;
        [st[0], st[1]]
    }

    /// Rebuilds an execution from recorded traces (one frame per physics
    /// step and the initial one, for every robot of `world` in order): the
    /// references are recomputed from `plan` and every check is run again.
    pub fn from_traces(
        world: &World,
        plan: &Plan,
        options: &SimOptions,
        mut robots: Vec<RobotTrace>,
    ) -> Result<Execution, SimError> {
        options.validate()?;
        let motions = check_plan(world, plan)?;
        uncertainty::check_given(world, options)?;
        let schedule = Schedule::new(plan.horizon, plan.loop_start, options.loops);
        let n = options.steps_per_sample(plan.dt);
        let expected = schedule.steps.len() * n + 1;
        if robots.len() != world.robots.len() {
            return Err(SimError::PlanMismatch(format!(
                "{} traces for {} robots",
                robots.len(),
                world.robots.len()
            )));
        }
        for (i, tr) in robots.iter_mut().enumerate() {
            let robot = &world.robots[i];
            if tr.name != robot.name {
                return Err(SimError::PlanMismatch(format!(
                    "trace {i} is of `{}`, the world's robot {i} is `{}`",
                    tr.name, robot.name
                )));
            }
            if tr.frames.len() != expected {
                return Err(SimError::PlanMismatch(format!(
                    "`{}` has {} frames, the run has {expected}",
                    tr.name,
                    tr.frames.len()
                )));
            }
            let reference = Reference::new(plan, i, motions[i], &schedule);
            let dim = executed_state_dim(robot);
            for (f, fr) in tr.frames.iter_mut().enumerate() {
                if fr.state.len() != dim || fr.input.len() != robot.input_dim() {
                    return Err(SimError::PlanMismatch(format!(
                        "`{}` frame {f}: state or input of the wrong size",
                        tr.name
                    )));
                }
                let (s, tau) = frame_time(f, n, plan.dt, schedule.steps.len());
                let t = s as f64 * plan.dt + tau;
                if (fr.t - t).abs() > 1e-9 * (1.0 + t) {
                    return Err(SimError::PlanMismatch(format!(
                        "`{}` frame {f} is at t = {} s, the run's physics step puts it at {t} s",
                        tr.name, fr.t
                    )));
                }
                fr.reference = reference.position_velocity(s, tau).0;
            }
            tr.order = motions[i].order();
        }
        let mut monitor = checks::Monitor::new(world, n, &schedule.pass_ends, schedule.loop_entry);
        for f in 0..expected {
            let frames: Vec<&Frame> = robots.iter().map(|r| &r.frames[f]).collect();
            monitor.observe(f, &frames);
        }
        Ok(Execution {
            world: world.name.clone(),
            options: SimOptions {
                interrupt: None,
                ..options.clone()
            },
            dt: plan.dt,
            step: plan.dt / n as f64,
            steps_per_sample: n,
            horizon: plan.horizon,
            loop_start: plan.loop_start,
            schedule,
            robots,
            safety: monitor.finish(),
            wall_seconds: 0.0,
            draws: uncertainty::draw(world, plan, options),
        })
    }
}

/// The executed step and the time into it of physics frame `f`, with `n`
/// physics steps per plan step and `steps` executed steps: the last frame is
/// the end of the last step.
fn frame_time(f: usize, n: usize, dt: f64, steps: usize) -> (usize, f64) {
    if f >= steps * n && steps > 0 {
        (steps - 1, dt)
    } else {
        (f / n, (f % n) as f64 * dt / n as f64)
    }
}

/// The length of a robot's executed [`Frame::state`]: the model's state
/// dimension for a chain, whose states the execution reproduces; 4, the
/// body's `[x, y, x', y']`, for other dynamics, whose states it cannot.
pub fn executed_state_dim(robot: &crate::world::Robot) -> usize {
    match Motion::of(robot) {
        Motion::Chain(_) => robot.state_dim(),
        Motion::Interpolated { .. } => 4,
    }
}

/// Checks that `plan` fits `world` (robots by name and order, state and
/// input dimensions, array sizes, loop start, dt) and returns how every
/// robot's reference between samples is known.
pub fn check_plan(world: &World, plan: &Plan) -> Result<Vec<Motion>, SimError> {
    let mismatch = |m: String| Err(SimError::PlanMismatch(m));
    if plan.robots.len() != world.robots.len() {
        return mismatch(format!(
            "the plan has {} robots, the world {}",
            plan.robots.len(),
            world.robots.len()
        ));
    }
    let l = plan.horizon;
    if l == 0 {
        return mismatch("the plan has horizon 0".into());
    }
    if let Some(k) = plan.loop_start {
        if k == 0 || k > l {
            return mismatch(format!("loop start {k} is outside 1..={l}"));
        }
    }
    if !(plan.dt.is_finite() && plan.dt > 0.0) {
        return mismatch(format!("dt = {} is not a positive time", plan.dt));
    }
    let mut motions = vec![];
    for (i, (robot, rp)) in world.robots.iter().zip(&plan.robots).enumerate() {
        if rp.name != robot.name {
            return mismatch(format!(
                "robot {i} is `{}` in the plan and `{}` in the world",
                rp.name, robot.name
            ));
        }
        let (n, m) = (robot.state_dim(), robot.input_dim());
        if rp.states.len() != l + 1
            || rp.inputs.len() != l
            || rp.states.iter().any(|x| x.len() != n)
            || rp.inputs.iter().any(|u| u.len() != m)
        {
            return mismatch(format!(
                "`{}`: the world's robot has {n} states and {m} inputs; the plan's arrays do not fit that and horizon {l}",
                robot.name
            ));
        }
        if (robot.dt - plan.dt).abs() > 1e-12 * robot.dt.max(1.0) {
            return mismatch(format!(
                "`{}` has dt = {} in the world and {} in the plan",
                robot.name, robot.dt, plan.dt
            ));
        }
        if rp
            .states
            .iter()
            .chain(&rp.inputs)
            .flatten()
            .any(|v| !v.is_finite())
        {
            return mismatch(format!("`{}`: the plan has non-finite numbers", robot.name));
        }
        motions.push(Motion::of(robot));
    }
    Ok(motions)
}

/// Executes `plan` on `world` in rigid-body physics and checks every physics
/// step; see the module documentation for the model.
///
/// Errors when the plan does not fit the world (robot names, dimensions,
/// sizes, dt), an option is out of range, or `options.interrupt` is raised.
pub fn execute(world: &World, plan: &Plan, options: &SimOptions) -> Result<Execution, SimError> {
    options.validate()?;
    let started = Instant::now();
    let motions = check_plan(world, plan)?;
    uncertainty::check_given(world, options)?;
    let schedule = Schedule::new(plan.horizon, plan.loop_start, options.loops);
    let n = options.steps_per_sample(plan.dt);
    let h = plan.dt / n as f64;
    let steps = schedule.steps.len();
    let references: Vec<Reference> = (0..world.robots.len())
        .map(|i| Reference::new(plan, i, motions[i], &schedule))
        .collect();
    let draws = uncertainty::draw(world, plan, options);
    let mut sim = physics::Sim::new(world, plan, &references, h, options, &draws);
    let mut monitor = checks::Monitor::new(world, n, &schedule.pass_ends, schedule.loop_entry);
    let mut traces: Vec<RobotTrace> = world
        .robots
        .iter()
        .zip(&motions)
        .map(|(r, motion)| RobotTrace {
            name: r.name.clone(),
            order: motion.order(),
            frames: Vec::with_capacity(steps * n + 1),
        })
        .collect();
    let total = steps * n;
    for f in 0..=total {
        if let Some(flag) = &options.interrupt {
            if flag.load(Ordering::Relaxed) {
                return Err(SimError::Interrupted);
            }
        }
        let (s, tau) = frame_time(f, n, plan.dt, steps);
        let t = if f == total {
            steps as f64 * plan.dt
        } else {
            s as f64 * plan.dt + tau
        };
        let frames = sim.command(f, t, s, tau, &references);
        for (trace, frame) in traces.iter_mut().zip(frames) {
            trace.frames.push(frame);
        }
        let current: Vec<&Frame> = traces.iter().map(|tr| &tr.frames[f]).collect();
        monitor.observe(f, &current);
        if f < total {
            sim.step(&references, s);
        }
    }
    Ok(Execution {
        world: world.name.clone(),
        options: SimOptions {
            interrupt: None,
            ..options.clone()
        },
        dt: plan.dt,
        step: h,
        steps_per_sample: n,
        horizon: plan.horizon,
        loop_start: plan.loop_start,
        schedule,
        robots: traces,
        safety: monitor.finish(),
        wall_seconds: started.elapsed().as_secs_f64(),
        draws,
    })
}
