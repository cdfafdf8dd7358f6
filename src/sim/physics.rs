//! The rapier2d world of an execution and the tracking law of each robot.
//!
//! Chains of K ≥ 2 integrators and robots with interpolated references are
//! driven by force, one integrator by velocity; see the parent module for
//! the laws.

use super::reference::{chain_state, Reference};
use super::uncertainty::{generator, stream, RobotDraw};
use super::{checks, Frame, SimOptions, ROBOT_MASS, WORKSPACE};
use crate::plan::Plan;
use crate::world::World;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier2d_f64::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, Vector,
};
use std::collections::{HashMap, VecDeque};

/// What a collider is, for naming contacts.
#[derive(Debug, Clone, Copy)]
enum Solid {
    Obstacle(usize),
    Wall,
    Robot(usize),
}

/// What one robot is told to do over the next physics step.
#[derive(Debug, Clone, Copy, Default)]
struct Command {
    /// Commanded acceleration (K ≥ 2, interpolated references) or velocity (K = 1).
    value: [f64; 2],
}

struct Body {
    handle: RigidBodyHandle,
    /// The chain order K, `None` for a robot tracking an interpolated reference.
    order: Option<usize>,
    u_max: f64,
    /// Derivatives 2..K−1 of the actuator, `[x'', y'', x''', y''', …]` (empty for K ≤ 2).
    actuator: Vec<f64>,
    command: Command,
    /// The actuator gain the body's command is multiplied by.
    gain: f64,
    /// Commands decided but not yet applied (the input delay).
    pending: VecDeque<[f64; 2]>,
}

/// The physics of one execution.
pub(super) struct Sim {
    world: PhysicsWorld,
    bodies: Vec<Body>,
    solids: HashMap<ColliderHandle, Solid>,
    /// Per robot, the names of what it touched during the last physics step.
    contacts: Vec<Vec<String>>,
    names: Vec<String>,
    obstacle_names: Vec<String>,
    h: f64,
    open_loop: bool,
    kp: f64,
    kd: f64,
    k1: f64,
    sigma: f64,
    noise_every: usize,
    noise: Vec<[f64; 2]>,
    rng: ChaCha8Rng,
    /// Standard deviation of the sensed position's noise (m).
    sensor_sigma: f64,
    sensor_rng: ChaCha8Rng,
    /// Physics steps between a command and its effect.
    delay: usize,
}

impl Sim {
    /// The rapier world of `world` with the robots at the plan's initial
    /// states (position and the reference's velocity), stepping `h` seconds
    /// at a time.
    pub(super) fn new(
        world: &World,
        plan: &Plan,
        references: &[Reference],
        h: f64,
        options: &SimOptions,
        draws: &[RobotDraw],
    ) -> Sim {
        let mut pw = PhysicsWorld::new();
        let mut solids = HashMap::new();
        pw.gravity = Vector::ZERO;
        pw.integration_parameters.dt = h;
        for (k, o) in world.obstacles.iter().enumerate() {
            let points: Vec<Vector> = o
                .polygon
                .vertices
                .iter()
                .map(|v| Vector::new(v[0], v[1]))
                .collect();
            // A loaded world's obstacles are convex polygons of positive area.
            let collider = ColliderBuilder::convex_polyline(points)
                .expect("obstacle polygons are convex")
                .friction(0.0)
                .restitution(0.0);
            solids.insert(pw.insert_collider(collider, None), Solid::Obstacle(k));
        }
        for (pose, shape) in checks::walls(world.workspace) {
            let collider = ColliderBuilder::new(shape)
                .translation(pose.translation)
                .friction(0.0)
                .restitution(0.0);
            solids.insert(pw.insert_collider(collider, None), Solid::Wall);
        }
        let mut bodies = vec![];
        for (i, robot) in world.robots.iter().enumerate() {
            let order = references[i].order();
            let x0 = &plan.robots[i].states[0];
            let (p0, v0) = references[i].position_velocity(0, 0.0);
            let offset = draws[i].start_offset;
            let velocity = if order == Some(1) {
                Vector::ZERO
            } else {
                Vector::new(v0[0], v0[1])
            };
            let body = RigidBodyBuilder::dynamic()
                .translation(Vector::new(p0[0] + offset[0], p0[1] + offset[1]))
                .linvel(velocity)
                .lock_rotations()
                .can_sleep(false)
                .linear_damping(0.0);
            let collider = ColliderBuilder::cuboid(robot.footprint, robot.footprint)
                .mass(draws[i].mass)
                .friction(0.0)
                .restitution(0.0);
            let (handle, collider) = pw.insert(body, collider);
            solids.insert(collider, Solid::Robot(i));
            bodies.push(Body {
                handle,
                order,
                u_max: robot.u_max,
                actuator: match order {
                    Some(k) if k >= 3 => x0[4..].to_vec(),
                    _ => vec![],
                },
                command: Command::default(),
                gain: draws[i].gain,
                pending: VecDeque::new(),
            });
        }
        let noise_every = ((options.noise_hold / h).round() as usize).max(1);
        Sim {
            world: pw,
            h,
            open_loop: options.open_loop,
            kp: options.position_gain,
            kd: options.velocity_gain,
            k1: options.first_order_gain,
            sigma: options.noise_sigma,
            noise_every,
            noise: vec![[0.0; 2]; bodies.len()],
            contacts: vec![vec![]; bodies.len()],
            solids,
            names: world.robots.iter().map(|r| r.name.clone()).collect(),
            obstacle_names: world.obstacles.iter().map(|o| o.name.clone()).collect(),
            rng: ChaCha8Rng::seed_from_u64(options.seed),
            sensor_sigma: options.sensor_noise,
            sensor_rng: generator(options.seed, stream::SENSOR),
            delay: options.delay,
            bodies,
        }
    }

    /// Reads every body at physics frame `f` (time `t`, `tau` into executed
    /// step `s`), decides its command for the next step and returns the frames.
    pub(super) fn command(
        &mut self,
        f: usize,
        t: f64,
        s: usize,
        tau: f64,
        references: &[Reference],
    ) -> Vec<Frame> {
        if self.sigma > 0.0 && f.is_multiple_of(self.noise_every) {
            for n in &mut self.noise {
                for v in n.iter_mut() {
                    let z: f64 = StandardNormal.sample(&mut self.rng);
                    *v = self.sigma * z;
                }
            }
        }
        let h = self.h;
        let mut frames = Vec::with_capacity(self.bodies.len());
        for (i, (b, reference)) in self.bodies.iter_mut().zip(references).enumerate() {
            let body = &self.world.bodies[b.handle];
            let p = body.translation();
            let v = body.linvel();
            let (p, v) = ([p.x, p.y], [v.x, v.y]);
            // What the feedback sees: the position with sensor noise.
            let mut sensed = p;
            if self.sensor_sigma > 0.0 {
                for s in &mut sensed {
                    let z: f64 = StandardNormal.sample(&mut self.sensor_rng);
                    *s += self.sensor_sigma * z;
                }
            }
            let (pr, vr) = reference.position_velocity(s, tau);
            let u = reference.input(s);
            let feedback = !self.open_loop;
            let (state, input);
            if b.order == Some(1) {
                let mut cmd = [0.0; 2];
                for a in 0..2 {
                    let fb = if feedback {
                        self.k1 * (pr[a] - sensed[a])
                    } else {
                        0.0
                    };
                    cmd[a] = (u[a] + fb).clamp(-b.u_max, b.u_max);
                }
                let cmd = delayed(&mut b.pending, cmd, self.delay);
                b.command.value = cmd;
                state = p.to_vec();
                input = cmd.to_vec();
            } else {
                // Feed-forward: the mean acceleration over the next physics step.
                let ff: [f64; 2] = match b.order {
                    Some(2) => [u[0], u[1]],
                    Some(k) => mean_acceleration(k, &b.actuator, u, h),
                    None => reference.mean_acceleration(s, tau, h),
                };
                let mut cmd = [0.0; 2];
                let mut fb = [0.0; 2];
                for a in 0..2 {
                    if feedback {
                        fb[a] = self.kp * (pr[a] - sensed[a]) + self.kd * (vr[a] - v[a]);
                    }
                    cmd[a] = ff[a] + fb[a];
                    // An interpolated reference's input is the model's, not
                    // the body's acceleration: nothing to saturate against.
                    if b.order == Some(2) {
                        cmd[a] = cmd[a].clamp(-b.u_max, b.u_max);
                    }
                }
                let cmd = delayed(&mut b.pending, cmd, self.delay);
                b.command.value = cmd;
                let mut st = vec![p[0], p[1], v[0], v[1]];
                if b.order.is_some_and(|k| k >= 3) {
                    st.push(b.actuator[0] + fb[0]);
                    st.push(b.actuator[1] + fb[1]);
                    st.extend_from_slice(&b.actuator[2..]);
                }
                input = if b.order == Some(2) {
                    cmd.to_vec()
                } else {
                    u.to_vec()
                };
                state = st;
            }
            frames.push(Frame {
                t,
                state,
                input,
                reference: pr,
                contacts: std::mem::take(&mut self.contacts[i]),
            });
        }
        frames
    }

    /// Applies the commands decided by [`Sim::command`] and the disturbances
    /// for one physics step of executed step `s`, and advances the actuators.
    pub(super) fn step(&mut self, references: &[Reference], s: usize) {
        for (i, b) in self.bodies.iter_mut().enumerate() {
            let body = &mut self.world.bodies[b.handle];
            body.reset_forces(true);
            let noise = Vector::new(self.noise[i][0], self.noise[i][1]);
            let c = b.command.value.map(|x| x * b.gain);
            if b.order == Some(1) {
                body.set_linvel(Vector::new(c[0], c[1]), true);
                body.add_force(noise, true);
            } else {
                body.add_force(Vector::new(c[0], c[1]) * ROBOT_MASS + noise, true);
            }
            if let Some(k) = b.order.filter(|&k| k >= 3) {
                b.actuator = chain_state(k - 2, &b.actuator, references[i].input(s), self.h);
            }
        }
        self.world.step();
        self.collect_contacts();
    }

    /// Records, for every robot, what pushed on it during the last step: every
    /// contact pair to which the solver applied an impulse.
    fn collect_contacts(&mut self) {
        for c in &mut self.contacts {
            c.clear();
        }
        for pair in self.world.narrow_phase.contact_pairs() {
            if pair.total_impulse_magnitude() <= 0.0 {
                continue;
            }
            let (Some(&a), Some(&b)) = (
                self.solids.get(&pair.collider1),
                self.solids.get(&pair.collider2),
            ) else {
                continue;
            };
            for (me, other) in [(a, b), (b, a)] {
                let Solid::Robot(i) = me else { continue };
                let name = match other {
                    Solid::Obstacle(k) => self.obstacle_names[k].clone(),
                    Solid::Wall => WORKSPACE.to_string(),
                    Solid::Robot(j) => self.names[j].clone(),
                };
                if !self.contacts[i].contains(&name) {
                    self.contacts[i].push(name);
                }
            }
        }
        for c in &mut self.contacts {
            c.sort();
        }
    }
}

/// The command to apply now when `cmd` was just decided and commands take
/// `delay` physics steps to act: the one decided `delay` steps ago, zero
/// before the first of them arrives.
fn delayed(pending: &mut VecDeque<[f64; 2]>, cmd: [f64; 2], delay: usize) -> [f64; 2] {
    pending.push_back(cmd);
    if pending.len() > delay {
        pending.pop_front().unwrap_or(cmd)
    } else {
        [0.0; 2]
    }
}

/// Mean over `[0, h]` of the acceleration of an actuator holding the
/// derivatives 2..K−1 (`act`) driven by the K-th derivative `u`:
/// `Σ_{m=0}^{K−3} act[2m+a] h^m/(m+1)! + u[a] h^(K−2)/(K−1)!`.
fn mean_acceleration(order: usize, act: &[f64], u: &[f64], h: f64) -> [f64; 2] {
    let mut out = [0.0; 2];
    // c[m] = h^m / (m+1)!
    let mut c = 1.0;
    for m in 0..order - 1 {
        if m > 0 {
            c *= h / (m + 1) as f64;
        }
        for (a, o) in out.iter_mut().enumerate() {
            *o += if m < order - 2 {
                act[2 * m + a] * c
            } else {
                u[a] * c
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_acceleration_integrates_the_actuator() {
        // Three integrators: acceleration a + u τ, mean over h = a + u h / 2.
        let m = mean_acceleration(3, &[0.3, -0.2], &[0.4, 0.1], 0.01);
        assert!((m[0] - (0.3 + 0.4 * 0.005)).abs() < 1e-15);
        assert!((m[1] - (-0.2 + 0.1 * 0.005)).abs() < 1e-15);
        // Four: a + j τ + u τ²/2, mean a + j h/2 + u h²/6.
        let m = mean_acceleration(4, &[0.3, 0.0, 0.5, 0.0], &[0.6, 0.0], 0.1);
        assert!((m[0] - (0.3 + 0.5 * 0.05 + 0.6 * 0.01 / 6.0)).abs() < 1e-15);
    }
}
