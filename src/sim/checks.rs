//! The safety checks run at every physics step of an execution (and again,
//! from the recorded states alone, when a log is checked): robot footprints
//! against every obstacle and the workspace boundary with parry2d, pairwise
//! ∞-norm separation and footprint overlap, state and input bounds, tracking
//! error against the plan's continuous-time reference, region labels.
//!
//! A contact is a fault whether parry measures it (clearance ≤ 0) or the
//! physics resolved it: each frame lists what the solver pushed the robot
//! away from during the step ([`Frame::contacts`]), since rapier stops a fast
//! body short of the surface and its sampled clearance may stay positive.
//!
//! Consecutive physics steps with the same fault are merged into one
//! [`Violation`] with its start, end and worst moment; a violation that
//! contains no sample time of the plan is flagged as *between samples*: a
//! corner cut or a collision that the plan's samples cannot show.

use super::reference::chain_order;
use super::{Frame, WORKSPACE};
use crate::plan::TOLERANCE;
use crate::world::boundary::in_region_within;
use crate::world::World;
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::SharedShape;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What a [`Violation`] violated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Violated {
    /// The robot's footprint touched or penetrated an obstacle.
    Obstacle {
        /// The obstacle's name.
        obstacle: String,
    },
    /// The robot's footprint touched or crossed the workspace boundary.
    Workspace,
    /// Two robots closer than ε in the ∞-norm (centre to centre).
    Separation {
        /// The other robot.
        other: String,
    },
    /// Two robots' footprints touched or overlapped.
    Overlap {
        /// The other robot.
        other: String,
    },
    /// A non-position state component beyond the ∞-norm bound x̄.
    StateBound {
        /// Index of the component in the state vector.
        component: usize,
    },
    /// An input component beyond the ∞-norm bound ū.
    InputBound {
        /// Index of the component in the input vector.
        component: usize,
    },
}

/// A safety fault over an interval of physics steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// The robot at fault (the first of a pair).
    pub robot: String,
    /// What was violated.
    pub what: Violated,
    /// Time (s) of the first physics step with the fault.
    pub start: f64,
    /// Time (s) of the last physics step with the fault.
    pub end: f64,
    /// Time (s) of the worst moment.
    pub worst_time: f64,
    /// The worst value: the signed clearance in metres (≤ 0; minus the
    /// penetration depth) for obstacle, workspace and overlap faults, the
    /// ∞-norm distance for separation, |value| for bounds.
    pub worst: f64,
    /// The limit it was held against: 0 for clearances, ε for separation,
    /// x̄ or ū for bounds.
    pub limit: f64,
    /// The last executed sample at or before `start` (sample s is at s·dt).
    pub after_sample: usize,
    /// Whether no sample time of the plan lies in [`start`, `end`]: a fault
    /// strictly between samples, which the plan's own check cannot see.
    pub between_samples: bool,
    /// For obstacle, workspace and overlap faults: whether the physics
    /// resolved a contact (the solver pushed the bodies apart) at some step of
    /// it. A fast body is stopped short of the surface, so the sampled
    /// clearance of a real collision can stay slightly positive.
    pub physical_contact: bool,
}

impl Violation {
    /// What was violated, in words ("contact with obstacle o1", "closer than
    /// ε = 0.2 to r2 (∞-norm)"): the one text the verdict and the log's
    /// messages both use.
    pub fn what_in_words(&self) -> String {
        match &self.what {
            Violated::Obstacle { obstacle } => format!("contact with obstacle {obstacle}"),
            Violated::Workspace => "contact with the workspace boundary".into(),
            Violated::Separation { other } => {
                format!("closer than ε = {} to {other} (∞-norm)", self.limit)
            }
            Violated::Overlap { other } => format!("footprint touches {other}'s"),
            Violated::StateBound { component } => {
                format!("state x[{component}] beyond the bound x̄ = {}", self.limit)
            }
            Violated::InputBound { component } => {
                format!("input u[{component}] beyond the bound ū = {}", self.limit)
            }
        }
    }
}

/// An extreme value of a checked quantity and where it happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    /// The value (metres).
    pub value: f64,
    /// When (s).
    pub time: f64,
    /// What it was measured against: an obstacle's or a robot's name,
    /// `workspace`, or empty.
    pub against: String,
}

/// Per-robot figures of an execution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotFacts {
    /// The robot's name.
    pub name: String,
    /// Smallest signed clearance between its footprint and any obstacle
    /// (negative: penetration depth); `None` in a world without obstacles.
    pub min_obstacle_clearance: Option<Extreme>,
    /// Smallest signed clearance between its footprint and the workspace boundary.
    pub min_workspace_clearance: Extreme,
    /// Largest ∞-norm distance between the executed and the reference position.
    pub max_tracking_error: Extreme,
    /// Largest ∞-norm tracking error at the plan's sample times.
    pub max_sample_tracking_error: f64,
    /// Largest ∞-norm difference between the executed state at the end of a
    /// loop pass (the prefix or a repetition) and at the loop's entry
    /// (sample k−1); `None` without a loop.
    pub loop_closure_error: Option<f64>,
}

/// A change of the set of regions containing a robot's position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelChange {
    /// The robot.
    pub robot: String,
    /// When (s).
    pub time: f64,
    /// The names of the regions containing it from then on.
    pub labels: Vec<String>,
}

/// Everything the checks found over an execution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SafetyReport {
    /// Every fault, ordered by start time.
    pub violations: Vec<Violation>,
    /// Figures per robot, in world order.
    pub robots: Vec<RobotFacts>,
    /// Smallest ∞-norm centre distance between two robots (`against` names
    /// both, `r1–r2`); `None` with a single robot.
    pub min_separation: Option<Extreme>,
    /// The region timeline: every change of a robot's labels (including the
    /// labels at time 0).
    pub label_changes: Vec<LabelChange>,
    /// Physics frames checked (the initial state and one per physics step).
    pub frames: usize,
}

/// A fault seen at one frame: what, its value, the limit, whether lower is
/// worse, and whether the bodies touched.
type Fault = (Key, f64, f64, bool, bool);

/// Which fault an open episode is about, for merging consecutive steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    Obstacle(usize, usize),
    Workspace(usize),
    Separation(usize, usize),
    Overlap(usize, usize),
    State(usize, usize),
    Input(usize, usize),
}

#[derive(Debug, Clone)]
struct Episode {
    start: f64,
    end: f64,
    worst_time: f64,
    worst: f64,
    limit: f64,
    after_sample: usize,
    hits_sample: bool,
    /// Whether a smaller value is worse (clearances, distances) or a larger one (bounds).
    lower_is_worse: bool,
    seen: usize,
    physical: bool,
}

/// The incremental checker: feed it every frame in time order with
/// [`Monitor::observe`], then take the [`SafetyReport`].
pub struct Monitor<'w> {
    world: &'w World,
    footprints: Vec<SharedShape>,
    obstacles: Vec<SharedShape>,
    /// The obstacles' bounding boxes: a distance between boxes bounds the
    /// distance between shapes from below, which lets most exact queries be skipped.
    obstacle_boxes: Vec<Aabb>,
    walls: Vec<(Pose, SharedShape)>,
    /// The walls' bounding boxes.
    wall_boxes: Vec<Aabb>,
    steps_per_sample: usize,
    pass_ends: Vec<usize>,
    loop_entry: Option<usize>,
    open: BTreeMap<Key, Episode>,
    closed: Vec<(Key, Episode)>,
    facts: Vec<RobotFacts>,
    /// Per robot, the smallest obstacle clearance so far as (value, time,
    /// obstacle): names are looked up once, in [`Monitor::finish`].
    min_obstacle: Vec<Option<(f64, f64, usize)>>,
    /// The smallest pairwise separation so far as (value, time, a, b).
    min_separation: Option<(f64, f64, usize, usize)>,
    /// Scratch buffers of [`Monitor::observe`], kept to spare an allocation
    /// per physics step: the robots' poses and footprint boxes, the faults.
    poses: Vec<Pose>,
    bodies: Vec<Aabb>,
    faults: Vec<(Key, f64, f64, bool, bool)>,
    /// The regions' bounding boxes, for the label test of every step.
    region_boxes: Vec<[f64; 4]>,
    labels: Vec<Option<Vec<usize>>>,
    label_changes: Vec<LabelChange>,
    entry_states: Vec<Option<Vec<f64>>>,
    /// Per robot, whether its frames hold the model's state (a chain) and
    /// so its bound x̄ applies; other dynamics' frames hold the body's
    /// position and velocity, which are not model states.
    model_states: Vec<bool>,
    frames: usize,
}

impl<'w> Monitor<'w> {
    /// A checker for `world`, with `steps_per_sample` physics steps per
    /// plan sample, and the loop passes of the schedule (for the
    /// loop-closure error: executed samples that end a pass, and the
    /// executed sample of the loop's entry).
    pub fn new(
        world: &'w World,
        steps_per_sample: usize,
        pass_ends: &[usize],
        loop_entry: Option<usize>,
    ) -> Monitor<'w> {
        let footprints = footprint_shapes(world);
        let obstacles = obstacle_shapes(world);
        let walls = walls(world.workspace);
        let obstacle_boxes = obstacles.iter().map(|o| o.compute_local_aabb()).collect();
        let wall_boxes = walls.iter().map(|(pose, w)| w.compute_aabb(pose)).collect();
        let facts = world
            .robots
            .iter()
            .map(|r| RobotFacts {
                name: r.name.clone(),
                min_obstacle_clearance: None,
                min_workspace_clearance: Extreme {
                    value: f64::INFINITY,
                    time: 0.0,
                    against: WORKSPACE.into(),
                },
                max_tracking_error: Extreme {
                    value: 0.0,
                    time: 0.0,
                    against: String::new(),
                },
                max_sample_tracking_error: 0.0,
                loop_closure_error: None,
            })
            .collect();
        Monitor {
            world,
            footprints,
            obstacles,
            obstacle_boxes,
            walls,
            wall_boxes,
            steps_per_sample: steps_per_sample.max(1),
            pass_ends: pass_ends.to_vec(),
            loop_entry,
            open: BTreeMap::new(),
            closed: vec![],
            facts,
            min_obstacle: vec![None; world.robots.len()],
            min_separation: None,
            poses: vec![],
            bodies: vec![],
            faults: vec![],
            region_boxes: world.regions.iter().map(|r| r.polygon.bbox()).collect(),
            labels: vec![None; world.robots.len()],
            label_changes: vec![],
            entry_states: vec![None; world.robots.len()],
            model_states: world
                .robots
                .iter()
                .map(|r| chain_order(r).is_some())
                .collect(),
            frames: 0,
        }
    }

    /// Checks physics frame number `f` (0 is the initial state): one frame
    /// per robot, in world order, all at the same time.
    pub fn observe(&mut self, f: usize, frames: &[&Frame]) {
        self.frames += 1;
        let Some(t) = frames.first().map(|fr| fr.t) else {
            return;
        };
        let at_sample = f.is_multiple_of(self.steps_per_sample);
        let sample = f / self.steps_per_sample;
        let mut faults = std::mem::take(&mut self.faults);
        faults.clear();
        self.poses.clear();
        self.poses.extend(
            frames
                .iter()
                .map(|fr| Pose::translation(fr.state[0], fr.state[1])),
        );
        self.bodies.clear();
        self.bodies.extend(
            self.footprints
                .iter()
                .zip(&self.poses)
                .map(|(shape, pose)| shape.compute_aabb(pose)),
        );
        for (i, fr) in frames.iter().enumerate() {
            self.observe_robot(i, fr, t, at_sample, sample, &mut faults);
        }
        self.observe_pairs(frames, t, &mut faults);
        self.merge_faults(&faults, t, sample, at_sample);
        self.faults = faults;
    }

    /// One robot's checks at this frame: obstacles, the workspace boundary,
    /// the bounds, tracking, loop closure and labels.
    fn observe_robot(
        &mut self,
        i: usize,
        fr: &Frame,
        t: f64,
        at_sample: bool,
        sample: usize,
        faults: &mut Vec<Fault>,
    ) {
        let robot = &self.world.robots[i];
        let p = [fr.state[0], fr.state[1]];
        let body = self.bodies[i];
        // Obstacles. The exact clearance matters only where it could be a
        // fault (≤ 0) or a new smallest clearance; the boxes' distance
        // rules the others out.
        for (o, shape) in self.obstacles.iter().enumerate() {
            let name = &self.world.obstacles[o].name;
            let smallest = self.min_obstacle[i].map_or(f64::INFINITY, |(value, _, _)| value);
            let bound = box_distance(&body, &self.obstacle_boxes[o]);
            if bound > 0.0 && bound >= smallest && !fr.contacts.iter().any(|n| n == name) {
                continue;
            }
            let c = clearance(
                &self.poses[i],
                &*self.footprints[i],
                &Pose::IDENTITY,
                &**shape,
            );
            if c < smallest || self.min_obstacle[i].is_none() {
                self.min_obstacle[i] = Some((c, t, o));
            }
            let touched = fr.contacts.iter().any(|n| n == name);
            if c <= 0.0 || touched {
                faults.push((Key::Obstacle(i, o), c, 0.0, true, touched));
            }
        }
        // Workspace boundary, pruned as the obstacles are.
        let touched = fr.contacts.iter().any(|n| n == WORKSPACE);
        let smallest = self.facts[i].min_workspace_clearance.value;
        let c = self
            .walls
            .iter()
            .zip(&self.wall_boxes)
            .filter(|(_, b)| {
                touched || {
                    let bound = box_distance(&body, b);
                    bound <= 0.0 || bound < smallest
                }
            })
            .map(|((pose, wall), _)| clearance(&self.poses[i], &*self.footprints[i], pose, &**wall))
            .fold(f64::INFINITY, f64::min);
        if c < self.facts[i].min_workspace_clearance.value {
            self.facts[i].min_workspace_clearance.value = c;
            self.facts[i].min_workspace_clearance.time = t;
        }
        if c <= 0.0 || touched {
            faults.push((Key::Workspace(i), c, 0.0, true, touched));
        }
        // Bounds: every non-position state component, every input component.
        let states = if self.model_states[i] {
            &fr.state[..]
        } else {
            &[]
        };
        for (k, v) in states.iter().enumerate() {
            if !robot.position_index.contains(&k) && v.abs() > robot.x_max + TOLERANCE {
                faults.push((Key::State(i, k), v.abs(), robot.x_max, false, false));
            }
        }
        for (k, v) in fr.input.iter().enumerate() {
            if v.abs() > robot.u_max + TOLERANCE {
                faults.push((Key::Input(i, k), v.abs(), robot.u_max, false, false));
            }
        }
        // Tracking.
        let e = f64::max(
            (p[0] - fr.reference[0]).abs(),
            (p[1] - fr.reference[1]).abs(),
        );
        let fact = &mut self.facts[i];
        if e > fact.max_tracking_error.value {
            fact.max_tracking_error.value = e;
            fact.max_tracking_error.time = t;
        }
        if at_sample && e > fact.max_sample_tracking_error {
            fact.max_sample_tracking_error = e;
        }
        // Loop closure: the state at the loop's entry against the end of each pass.
        if at_sample {
            if self.loop_entry == Some(sample) {
                self.entry_states[i] = Some(fr.state.clone());
            }
            if self.pass_ends.contains(&sample) {
                if let Some(entry) = &self.entry_states[i] {
                    let gap = entry
                        .iter()
                        .zip(&fr.state)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    let old = fact.loop_closure_error.unwrap_or(0.0);
                    fact.loop_closure_error = Some(old.max(gap));
                }
            }
        }
        // Labels: compared in place, copied only when they change.
        let unchanged = self.labels[i].as_ref().is_some_and(|old| {
            // The same test as `World::regions_at`, with the boxes kept.
            let regions = &self.world.regions;
            let here = (0..regions.len())
                .filter(|&k| in_region_within(&regions[k].polygon, p, self.region_boxes[k]));
            old.iter().copied().eq(here)
        });
        if !unchanged {
            let labels = self.world.labels_at(p);
            self.label_changes.push(LabelChange {
                robot: robot.name.clone(),
                time: t,
                labels: labels
                    .iter()
                    .map(|&r| self.world.regions[r].name.clone())
                    .collect(),
            });
            self.labels[i] = Some(labels);
        }
    }

    /// Every pair's separation and footprint overlap at this frame.
    fn observe_pairs(&mut self, frames: &[&Frame], t: f64, faults: &mut Vec<Fault>) {
        for a in 0..frames.len() {
            for b in a + 1..frames.len() {
                let (pa, pb) = (&frames[a].state, &frames[b].state);
                let d = f64::max((pa[0] - pb[0]).abs(), (pa[1] - pb[1]).abs());
                if self.min_separation.is_none_or(|(value, ..)| d < value) {
                    self.min_separation = Some((d, t, a, b));
                }
                if d < self.world.epsilon - TOLERANCE {
                    faults.push((Key::Separation(a, b), d, self.world.epsilon, true, false));
                }
                let (na, nb) = (&self.world.robots[a].name, &self.world.robots[b].name);
                let touched = frames[a].contacts.contains(nb) || frames[b].contacts.contains(na);
                // Footprints apart by their boxes cannot overlap.
                let boxes_apart = box_distance(&self.bodies[a], &self.bodies[b]) > 0.0;
                if boxes_apart && !touched {
                    continue;
                }
                let c = clearance(
                    &self.poses[a],
                    &*self.footprints[a],
                    &self.poses[b],
                    &*self.footprints[b],
                );
                if c <= 0.0 || touched {
                    faults.push((Key::Overlap(a, b), c, 0.0, true, touched));
                }
            }
        }
    }

    /// This frame's faults merged into episodes: a fault seen again extends
    /// its open episode; an open episode not seen this frame is closed.
    fn merge_faults(&mut self, faults: &[Fault], t: f64, sample: usize, at_sample: bool) {
        let mut still_open: Vec<Key> = vec![];
        for &(key, value, limit, lower_is_worse, touched) in faults {
            still_open.push(key);
            let ep = self.open.entry(key).or_insert(Episode {
                start: t,
                end: t,
                worst_time: t,
                worst: value,
                limit,
                after_sample: sample,
                hits_sample: false,
                lower_is_worse,
                seen: 0,
                physical: false,
            });
            ep.physical |= touched;
            ep.end = t;
            ep.hits_sample |= at_sample;
            let worse = if ep.lower_is_worse {
                value < ep.worst
            } else {
                value > ep.worst
            };
            if worse || ep.seen == 0 {
                ep.worst = value;
                ep.worst_time = t;
            }
            ep.seen += 1;
        }
        let ended: Vec<Key> = self
            .open
            .keys()
            .filter(|k| !still_open.contains(k))
            .copied()
            .collect();
        for key in ended {
            if let Some(ep) = self.open.remove(&key) {
                self.closed.push((key, ep));
            }
        }
    }

    /// Closes the open faults and returns the report.
    pub fn finish(mut self) -> SafetyReport {
        let open = std::mem::take(&mut self.open);
        self.closed.extend(open);
        for (fact, smallest) in self.facts.iter_mut().zip(&self.min_obstacle) {
            fact.min_obstacle_clearance = smallest.map(|(value, time, o)| Extreme {
                value,
                time,
                against: self.world.obstacles[o].name.clone(),
            });
        }
        let robot = |i: usize| &self.world.robots[i].name;
        let min_separation = self.min_separation.map(|(value, time, a, b)| Extreme {
            value,
            time,
            against: format!("{}–{}", robot(a), robot(b)),
        });
        let name = |i: usize| self.world.robots[i].name.clone();
        let mut violations: Vec<Violation> = self
            .closed
            .iter()
            .map(|(key, ep)| {
                let (robot, what) = match *key {
                    Key::Obstacle(i, o) => (
                        name(i),
                        Violated::Obstacle {
                            obstacle: self.world.obstacles[o].name.clone(),
                        },
                    ),
                    Key::Workspace(i) => (name(i), Violated::Workspace),
                    Key::Separation(a, b) => (name(a), Violated::Separation { other: name(b) }),
                    Key::Overlap(a, b) => (name(a), Violated::Overlap { other: name(b) }),
                    Key::State(i, k) => (name(i), Violated::StateBound { component: k }),
                    Key::Input(i, k) => (name(i), Violated::InputBound { component: k }),
                };
                Violation {
                    robot,
                    what,
                    start: ep.start,
                    end: ep.end,
                    worst_time: ep.worst_time,
                    worst: ep.worst,
                    limit: ep.limit,
                    after_sample: ep.after_sample,
                    between_samples: !ep.hits_sample,
                    physical_contact: ep.physical,
                }
            })
            .collect();
        violations.sort_by(|a, b| {
            a.start
                .total_cmp(&b.start)
                .then_with(|| a.robot.cmp(&b.robot))
        });
        SafetyReport {
            violations,
            robots: self.facts,
            min_separation,
            label_changes: self.label_changes,
            frames: self.frames,
        }
    }
}

/// The distance between two boxes (0 when they meet): a lower bound on the
/// distance between any shapes inside them.
fn box_distance(a: &Aabb, b: &Aabb) -> f64 {
    Aabb::new(a.mins - b.maxs, a.maxs - b.mins).distance_to_origin()
}

/// Signed clearance between two shapes: their distance when apart, minus the
/// penetration depth when they overlap, 0 when they just touch.
pub fn clearance(
    pose1: &Pose,
    shape1: &dyn parry2d_f64::shape::Shape,
    pose2: &Pose,
    shape2: &dyn parry2d_f64::shape::Shape,
) -> f64 {
    // parry supports distance and contact queries between any two convex
    // shapes (cuboids and convex polygons are all this module uses).
    let d = query::distance(pose1, shape1, pose2, shape2)
        .expect("parry supports convex–convex distance")
        .distance;
    if d > 0.0 {
        return d;
    }
    match query::contact(pose1, shape1, pose2, shape2, 0.0)
        .expect("parry supports convex–convex contact")
    {
        Some(c) => c.dist.min(0.0),
        None => 0.0,
    }
}

/// The robots' footprints as parry shapes (square, half-extent
/// `footprint`), in world order.
pub fn footprint_shapes(world: &World) -> Vec<SharedShape> {
    world
        .robots
        .iter()
        .map(|r| SharedShape::cuboid(r.footprint, r.footprint))
        .collect()
}

/// The obstacles as parry shapes, in world order.
pub fn obstacle_shapes(world: &World) -> Vec<SharedShape> {
    world
        .obstacles
        .iter()
        .map(|o| {
            let points = o
                .polygon
                .vertices
                .iter()
                .map(|v| Vector::new(v[0], v[1]))
                .collect();
            // A loaded world's obstacles are convex polygons of positive area.
            SharedShape::convex_polyline(points).expect("obstacle polygons are convex")
        })
        .collect()
}

/// The workspace walls: four static boxes just outside the bounds, as
/// (pose, shape). Each is as thick as the workspace is wide or tall, so a
/// robot cannot pass through one within a physics step.
pub fn walls(bounds: [f64; 4]) -> Vec<(Pose, SharedShape)> {
    let [x0, x1, y0, y1] = bounds;
    let (w, h) = (x1 - x0, y1 - y0);
    let t = w.max(h).max(1.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let hx = w / 2.0 + t;
    let hy = h / 2.0 + t;
    vec![
        // West and east: full height plus the corners.
        (
            Pose::translation(x0 - t / 2.0, cy),
            SharedShape::cuboid(t / 2.0, hy),
        ),
        (
            Pose::translation(x1 + t / 2.0, cy),
            SharedShape::cuboid(t / 2.0, hy),
        ),
        // South and north.
        (
            Pose::translation(cx, y0 - t / 2.0),
            SharedShape::cuboid(hx, t / 2.0),
        ),
        (
            Pose::translation(cx, y1 + t / 2.0),
            SharedShape::cuboid(hx, t / 2.0),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clearance_is_signed() {
        let a = SharedShape::cuboid(0.05, 0.05);
        let b = SharedShape::cuboid(1.0, 1.0);
        let pb = Pose::translation(0.0, 0.0);
        let apart = clearance(&Pose::translation(1.15, 0.0), &*a, &pb, &*b);
        assert!((apart - 0.1).abs() < 1e-9, "{apart}");
        let touching = clearance(&Pose::translation(1.05, 0.0), &*a, &pb, &*b);
        assert!(touching.abs() < 1e-9, "{touching}");
        let inside = clearance(&Pose::translation(1.02, 0.0), &*a, &pb, &*b);
        assert!((inside + 0.03).abs() < 1e-9, "{inside}");
    }

    #[test]
    fn walls_enclose_the_workspace() {
        let w = walls([0.0, 6.0, 0.0, 3.0]);
        let robot = SharedShape::cuboid(0.05, 0.05);
        let c = w
            .iter()
            .map(|(p, s)| clearance(&Pose::translation(0.5, 2.9), &*robot, p, &**s))
            .fold(f64::INFINITY, f64::min);
        assert!((c - 0.05).abs() < 1e-9, "{c}");
        let out = w
            .iter()
            .map(|(p, s)| clearance(&Pose::translation(6.01, 1.0), &*robot, p, &**s))
            .fold(f64::INFINITY, f64::min);
        assert!((out + 0.06).abs() < 1e-9, "{out}");
    }
}
