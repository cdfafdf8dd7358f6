//! The uncertainty model of an execution: what differs between the plan's
//! model and the robot that executes it, drawn from the run's seed.
//!
//! Besides the disturbance forces ([`SimOptions::noise_sigma`]) an execution
//! can have, per robot, a mass off by a factor in [1 − R, 1 + R]
//! ([`SimOptions::mass_error`]; the controller still assumes
//! [`super::ROBOT_MASS`]), an actuator gain in [1 − R, 1 + R]
//! ([`SimOptions::gain_error`]: the command the body receives is the commanded
//! one times the gain), an initial position off by up to D on each axis
//! ([`SimOptions::start_error`]), Gaussian noise on the position the feedback
//! sees ([`SimOptions::sensor_noise`]) and an input delay of N physics steps
//! ([`SimOptions::delay`]).
//!
//! Why drawn here, from the seed: a campaign's trial is replayed alone by
//! `smcplan run --seed S …`, so every draw must be a function of the options
//! only. Each kind of draw has its own ChaCha8 stream of the seed, so that
//! turning one option on does not change the draws of another (the
//! disturbance forces keep stream 0, as before any of these existed).

use super::checks::{clearance, footprint_shapes, walls};
use super::{SimError, SimOptions};
use crate::plan::Plan;
use crate::world::geometry::Polygon;
use crate::world::World;
use parry2d_f64::math::Pose;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardUniform};
use serde::{Deserialize, Serialize};

/// The ChaCha8 streams of a seed, one per kind of draw.
pub(super) mod stream {
    /// The robots' mass factors.
    pub const MASS: u64 = 1;
    /// The actuator gains.
    pub const GAIN: u64 = 2;
    /// The initial position errors.
    pub const START: u64 = 3;
    /// The sensor noise, drawn at every physics step.
    pub const SENSOR: u64 = 4;
}

/// How many offsets are tried before a robot keeps its planned start.
const START_TRIES: usize = 1000;

/// The generator of `seed`'s `stream`.
pub fn generator(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// A number uniform in [−r, r].
fn symmetric(rng: &mut ChaCha8Rng, r: f64) -> f64 {
    let u: f64 = StandardUniform.sample(rng);
    r * (2.0 * u - 1.0)
}

/// What one robot of an execution drew.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotDraw {
    /// The robot's name.
    pub name: String,
    /// Its body's mass in kg ([`super::ROBOT_MASS`] without a mass error).
    pub mass: f64,
    /// Its actuator gain (1 without a gain error).
    pub gain: f64,
    /// Its initial position minus the plan's (m).
    pub start_offset: [f64; 2],
}

/// Whether robot `i` starting `offset` from the plan's start is in free
/// space: its footprint clear of the obstacles and the walls, and ε (∞-norm)
/// from the starts of the robots `earlier` (robots 0..i, with their offsets).
pub fn start_is_free(
    world: &World,
    plan: &Plan,
    i: usize,
    offset: [f64; 2],
    earlier: &[RobotDraw],
) -> bool {
    let planned = &plan.robots[i].states[0];
    let p = [planned[0] + offset[0], planned[1] + offset[1]];
    let f = world.robots[i].footprint;
    let body = Polygon::from_box([p[0] - f, p[0] + f, p[1] - f, p[1] + f]);
    let pose = Pose::translation(p[0], p[1]);
    let shape = &footprint_shapes(world)[i];
    world
        .obstacles
        .iter()
        .all(|o| body.distance_inf(&o.polygon) > 0.0)
        && walls(world.workspace)
            .iter()
            .all(|(wp, wall)| clearance(&pose, &**shape, wp, &**wall) > 0.0)
        && earlier.iter().enumerate().all(|(j, other)| {
            let q = &plan.robots[j].states[0];
            let q = [q[0] + other.start_offset[0], q[1] + other.start_offset[1]];
            (p[0] - q[0]).abs().max((p[1] - q[1]).abs()) >= world.epsilon
        })
}

/// Checks [`SimOptions::draws`], when given, against the world: one per
/// robot, in order, with positive finite masses and gains and finite offsets.
pub fn check_given(world: &World, options: &SimOptions) -> Result<(), SimError> {
    let Some(given) = &options.draws else {
        return Ok(());
    };
    let bad = |m: String| Err(SimError::BadOptions(m));
    if given.len() != world.robots.len() {
        return bad(format!(
            "{} draws given for {} robots",
            given.len(),
            world.robots.len()
        ));
    }
    for (d, r) in given.iter().zip(&world.robots) {
        if d.name != r.name {
            return bad(format!("a draw for `{}` where `{}` is", d.name, r.name));
        }
        let offsets_finite = d.start_offset.iter().all(|v| v.is_finite());
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(positive(d.mass) && positive(d.gain) && offsets_finite) {
            return bad(format!(
                "`{}`: masses and gains must be positive numbers, offsets finite",
                d.name
            ));
        }
    }
    Ok(())
}

/// The parameters of an execution, per robot in world order: the given ones
/// ([`SimOptions::draws`]) or drawn from the seed.
pub fn draw(world: &World, plan: &Plan, options: &SimOptions) -> Vec<RobotDraw> {
    if let Some(given) = &options.draws {
        return given.clone();
    }
    let mut masses = generator(options.seed, stream::MASS);
    let mut gains = generator(options.seed, stream::GAIN);
    let mut starts = generator(options.seed, stream::START);
    let mut out: Vec<RobotDraw> = vec![];
    for (i, robot) in world.robots.iter().enumerate() {
        let mass = super::ROBOT_MASS * (1.0 + symmetric(&mut masses, options.mass_error));
        let gain = 1.0 + symmetric(&mut gains, options.gain_error);
        let mut start_offset = [0.0, 0.0];
        if options.start_error > 0.0 {
            for _ in 0..START_TRIES {
                let d = [
                    symmetric(&mut starts, options.start_error),
                    symmetric(&mut starts, options.start_error),
                ];
                if start_is_free(world, plan, i, d, &out) {
                    start_offset = d;
                    break;
                }
            }
        }
        out.push(RobotDraw {
            name: robot.name.clone(),
            mass,
            gain,
            start_offset,
        });
    }
    out
}
