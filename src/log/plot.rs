//! Numeric channels for Foxglove's Plot panel (JSON messages with a JSON
//! Schema), one message per display frame:
//!
//! - [`metrics_topic`] `/robots/<name>/metrics` ([`METRICS_SCHEMA_NAME`]): the
//!   robot's region label (`region`: 1 + the index of the first region
//!   containing it in world order, 0 in none; `regions`: their names), its
//!   tracking error (∞-norm distance to the plan's reference, m), and its
//!   signed clearance to the nearest obstacle (`null` in a world without
//!   obstacles) and to the workspace boundary (m);
//! - [`pair_topic`] `/pairs/<a>/<b>` ([`PAIR_SCHEMA_NAME`]): the ∞-norm
//!   centre distance of two robots, ε, and the signed clearance of their
//!   footprints (m);
//! - [`PROPOSITIONS_TOPIC`] `/mission/propositions`
//!   ([`PROPOSITIONS_SCHEMA_NAME`]): every atomic proposition of the mission
//!   (in order of first appearance in ψ), then every named proposition of
//!   `[mission.propositions]`, each with its truth value (1 or 0) at the
//!   robots' executed positions; a Plot path is
//!   `/mission/propositions.values[0].value`;
//! - [`ROBUSTNESS_TOPIC`] `/mission/robustness` ([`ROBUSTNESS_SCHEMA_NAME`]):
//!   the robustness of ψ on the executed lasso from the latest sample at or
//!   before t (`mission`, m; its value at t = 0 is the run's mission ρ) and the
//!   safety margin at this frame (`safety`: the smallest footprint clearance
//!   and ∞-norm separation minus ε, m), see [`crate::robustness`].

use super::writer::{ChannelId, ChannelSpec, Sink};
use super::LogError;
use super::{log_time, Recorder, Run};
use crate::ltl::{Atom, Formula, Vocabulary};
use crate::sim::checks::{clearance, footprint_shapes, obstacle_shapes, walls};
use crate::world::World;
use parry2d_f64::math::Pose;
use parry2d_f64::shape::SharedShape;
use serde_json::{json, Value};

/// Schema name of the per-robot metrics.
pub const METRICS_SCHEMA_NAME: &str = "smcplan.RobotMetrics";
/// Schema name of the per-pair separation.
pub const PAIR_SCHEMA_NAME: &str = "smcplan.PairSeparation";
/// Schema name of the propositions' truth values.
pub const PROPOSITIONS_SCHEMA_NAME: &str = "smcplan.Propositions";
/// The topic of the propositions' truth values.
pub const PROPOSITIONS_TOPIC: &str = "/mission/propositions";
/// Schema name of the robustness over time.
pub const ROBUSTNESS_SCHEMA_NAME: &str = "smcplan.Robustness";
/// The topic of the robustness over time.
pub const ROBUSTNESS_TOPIC: &str = "/mission/robustness";

/// The topic of robot `name`'s metrics.
pub fn metrics_topic(name: &str) -> String {
    format!("/robots/{name}/metrics")
}

/// The topic of the separation of robots `a` and `b` (in world order).
pub fn pair_topic(a: &str, b: &str) -> String {
    format!("/pairs/{a}/{b}")
}

fn schema_header(title: &str, description: &str) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    m.insert(
        "$schema".into(),
        json!("https://json-schema.org/draft/2020-12/schema"),
    );
    m.insert("title".into(), json!(title));
    m.insert("description".into(), json!(description));
    m.insert("type".into(), json!("object"));
    m
}

fn with(mut m: serde_json::Map<String, Value>, properties: Value, required: &[&str]) -> Value {
    m.insert("properties".into(), properties);
    m.insert("required".into(), json!(required));
    m.insert("additionalProperties".into(), json!(false));
    Value::Object(m)
}

/// The JSON Schema of [`metrics_topic`] messages.
pub fn metrics_schema() -> Value {
    with(
        schema_header(
            METRICS_SCHEMA_NAME,
            "A robot's region label, tracking error and clearances at one display frame of an smcplan run",
        ),
        json!({
            "t": { "type": "number", "description": "simulation time (s)" },
            "region": { "type": "integer", "minimum": 0,
                "description": "1 + index (world order) of the first region containing the robot; 0 in none" },
            "regions": { "type": "array", "items": { "type": "string" },
                "description": "names of the regions containing the robot" },
            "tracking_error": { "type": "number", "minimum": 0,
                "description": "∞-norm distance between the executed and the planned reference position (m)" },
            "obstacle_clearance": { "type": ["number", "null"],
                "description": "signed clearance of the footprint to the nearest obstacle (m; negative: penetration); null without obstacles" },
            "workspace_clearance": { "type": "number",
                "description": "signed clearance of the footprint to the workspace boundary (m)" }
        }),
        &[
            "t",
            "region",
            "regions",
            "tracking_error",
            "obstacle_clearance",
            "workspace_clearance",
        ],
    )
}

/// The JSON Schema of [`pair_topic`] messages.
pub fn pair_schema() -> Value {
    with(
        schema_header(
            PAIR_SCHEMA_NAME,
            "The separation of two robots at one display frame of an smcplan run",
        ),
        json!({
            "t": { "type": "number", "description": "simulation time (s)" },
            "distance": { "type": "number", "minimum": 0,
                "description": "∞-norm distance between the robots' centres (m)" },
            "epsilon": { "type": "number", "description": "the collision margin ε it must stay above (m)" },
            "clearance": { "type": "number",
                "description": "signed clearance between the two footprints (m; negative: overlap)" }
        }),
        &["t", "distance", "epsilon", "clearance"],
    )
}

/// The JSON Schema of [`PROPOSITIONS_TOPIC`] messages.
pub fn propositions_schema() -> Value {
    with(
        schema_header(
            PROPOSITIONS_SCHEMA_NAME,
            "The truth value of every atomic and named proposition of the mission at one display frame of an smcplan run",
        ),
        json!({
            "t": { "type": "number", "description": "simulation time (s)" },
            "values": {
                "type": "array",
                "description": "the atoms of ψ in order of first appearance, then the named propositions",
                "items": {
                    "type": "object",
                    "properties": {
                        "name": { "type": "string", "description": "the proposition as written (`r1 in goal`) or its name" },
                        "value": { "type": "integer", "enum": [0, 1], "description": "1 when it holds" }
                    },
                    "required": ["name", "value"],
                    "additionalProperties": false
                }
            }
        }),
        &["t", "values"],
    )
}

/// The JSON Schema of [`ROBUSTNESS_TOPIC`] messages.
pub fn robustness_schema() -> Value {
    with(
        schema_header(
            ROBUSTNESS_SCHEMA_NAME,
            "The mission's robustness from the latest sample on, and the safety margin, at one display frame of an smcplan run",
        ),
        json!({
            "t": { "type": "number", "description": "simulation time (s)" },
            "mission": { "type": "number",
                "description": "robustness of ψ on the executed lasso from the latest sample at or before t (m; > 0: ψ holds from there)" },
            "safety": { "type": "number",
                "description": "smallest footprint clearance (obstacles, workspace) and ∞-norm separation minus ε at this frame (m)" }
        }),
        &["t", "mission", "safety"],
    )
}

fn json_channel(topic: String, name: &str, schema: &Value) -> ChannelSpec {
    ChannelSpec {
        topic,
        schema_name: name.to_string(),
        schema_encoding: "jsonschema".into(),
        // A JSON value always serialises.
        schema: serde_json::to_vec_pretty(schema).expect("JSON values serialise"),
        message_encoding: "json".into(),
        latched: false,
    }
}

/// The distinct atoms of `f`, in order of first appearance.
fn atoms<'f>(f: &'f Formula, out: &mut Vec<&'f Atom>) {
    match f {
        Formula::True | Formula::False => {}
        Formula::Atom(a) => {
            if !out.contains(&a) {
                out.push(a);
            }
        }
        Formula::Not(a) | Formula::Next(a) => atoms(a, out),
        Formula::And(a, b) | Formula::Or(a, b) | Formula::Until(a, b) | Formula::Release(a, b) => {
            atoms(a, out);
            atoms(b, out);
        }
    }
}

/// `f` at one instant; `None` when it has a temporal operator.
fn now(f: &Formula, atom: &dyn Fn(&Atom) -> bool) -> Option<bool> {
    Some(match f {
        Formula::True => true,
        Formula::False => false,
        Formula::Atom(a) => atom(a),
        Formula::Not(a) => !now(a, atom)?,
        Formula::And(a, b) => now(a, atom)? && now(b, atom)?,
        Formula::Or(a, b) => now(a, atom)? || now(b, atom)?,
        Formula::Next(_) | Formula::Until(..) | Formula::Release(..) => return None,
    })
}

/// Whether atom `a` holds with the robots at `positions`.
fn atom_holds(world: &World, positions: &[[f64; 2]], a: &Atom) -> bool {
    a.holds(|i, area| world.in_area(area, positions[i]))
}

/// Writes the plot channels.
#[derive(Default)]
pub struct Plots {
    metrics: Vec<ChannelId>,
    pairs: Vec<(usize, usize, ChannelId)>,
    propositions: Option<ChannelId>,
    robustness: Option<ChannelId>,
    /// The mission's robustness from each executed sample on.
    profile: Vec<f64>,
    footprints: Vec<SharedShape>,
    obstacles: Vec<SharedShape>,
    walls: Vec<(Pose, SharedShape)>,
    /// Names of the atoms and named propositions, in message order.
    names: Vec<String>,
}

impl Recorder for Plots {
    fn start(&mut self, out: &mut dyn Sink, run: &Run) -> Result<(), LogError> {
        let world = run.world;
        let schema = metrics_schema();
        for r in &world.robots {
            let spec = json_channel(metrics_topic(&r.name), METRICS_SCHEMA_NAME, &schema);
            self.metrics.push(out.channel(&spec)?);
        }
        let schema = pair_schema();
        for a in 0..world.robots.len() {
            for b in a + 1..world.robots.len() {
                let topic = pair_topic(&world.robots[a].name, &world.robots[b].name);
                let id = out.channel(&json_channel(topic, PAIR_SCHEMA_NAME, &schema))?;
                self.pairs.push((a, b, id));
            }
        }
        let spec = json_channel(
            PROPOSITIONS_TOPIC.into(),
            PROPOSITIONS_SCHEMA_NAME,
            &propositions_schema(),
        );
        self.propositions = Some(out.channel(&spec)?);
        let spec = json_channel(
            ROBUSTNESS_TOPIC.into(),
            ROBUSTNESS_SCHEMA_NAME,
            &robustness_schema(),
        );
        self.robustness = Some(out.channel(&spec)?);
        self.profile = crate::robustness::mission_profile(world, run.execution);
        self.footprints = footprint_shapes(world);
        self.obstacles = obstacle_shapes(world);
        self.walls = walls(world.workspace);
        let vocabulary = Vocabulary {
            robots: world.robots.iter().map(|r| r.name.clone()).collect(),
            regions: world.regions.iter().map(|r| r.name.clone()).collect(),
            obstacles: world.obstacles.iter().map(|o| o.name.clone()).collect(),
            propositions: vec![],
        };
        let mut list = vec![];
        atoms(&world.formula, &mut list);
        self.names = list
            .iter()
            .map(|a| Formula::Atom((*a).clone()).to_text(&vocabulary))
            .collect();
        self.names.extend(
            world
                .propositions
                .iter()
                .filter(|p| now(&p.formula, &|_| true).is_some())
                .map(|p| p.name.clone()),
        );
        Ok(())
    }

    fn frame(&mut self, out: &mut dyn Sink, run: &Run, f: usize) -> Result<(), LogError> {
        if !run.is_display_frame(f) {
            return Ok(());
        }
        let world = run.world;
        let t = run.time(f);
        let ns = log_time(t);
        let frames: Vec<_> = run.execution.robots.iter().map(|r| &r.frames[f]).collect();
        let positions: Vec<[f64; 2]> = frames.iter().map(|fr| [fr.state[0], fr.state[1]]).collect();
        let poses: Vec<Pose> = positions
            .iter()
            .map(|p| Pose::translation(p[0], p[1]))
            .collect();
        // The safety margin at this frame, over every robot and pair.
        let mut margin = f64::INFINITY;
        for (i, &channel) in self.metrics.iter().enumerate() {
            let p = positions[i];
            let labels = world.labels_at(p);
            let footprint = &*self.footprints[i];
            let obstacle = self
                .obstacles
                .iter()
                .map(|o| clearance(&poses[i], footprint, &Pose::IDENTITY, &**o))
                .reduce(f64::min);
            let workspace = self
                .walls
                .iter()
                .map(|(pose, wall)| clearance(&poses[i], footprint, pose, &**wall))
                .fold(f64::INFINITY, f64::min);
            margin = margin.min(workspace).min(obstacle.unwrap_or(f64::INFINITY));
            let reference = frames[i].reference;
            let error = (p[0] - reference[0]).abs().max((p[1] - reference[1]).abs());
            let message = json!({
                "t": t,
                "region": labels.first().map_or(0, |&k| k + 1),
                "regions": labels.iter().map(|&k| world.regions[k].name.as_str()).collect::<Vec<_>>(),
                "tracking_error": error,
                "obstacle_clearance": obstacle,
                "workspace_clearance": workspace,
            });
            out.write(channel, ns, message.to_string().as_bytes())?;
        }
        for &(a, b, channel) in &self.pairs {
            let (pa, pb) = (positions[a], positions[b]);
            let distance = (pa[0] - pb[0]).abs().max((pa[1] - pb[1]).abs());
            let c = clearance(
                &poses[a],
                &*self.footprints[a],
                &poses[b],
                &*self.footprints[b],
            );
            margin = margin.min(distance - world.epsilon);
            let message = json!({
                "t": t,
                "distance": distance,
                "epsilon": world.epsilon,
                "clearance": c,
            });
            out.write(channel, ns, message.to_string().as_bytes())?;
        }
        if let Some(channel) = self.propositions {
            let holds = |a: &Atom| atom_holds(world, &positions, a);
            let mut list = vec![];
            atoms(&world.formula, &mut list);
            let mut values: Vec<Value> = list
                .iter()
                .zip(&self.names)
                .map(|(a, name)| json!({ "name": name, "value": u8::from(holds(a)) }))
                .collect();
            for p in &world.propositions {
                if let Some(v) = now(&p.formula, &holds) {
                    values.push(json!({ "name": p.name, "value": u8::from(v) }));
                }
            }
            let message = json!({ "t": t, "values": values });
            out.write(channel, ns, message.to_string().as_bytes())?;
        }
        if let Some(channel) = self.robustness {
            let sample = (f / run.execution.steps_per_sample).min(self.profile.len() - 1);
            let message = json!({ "t": t, "mission": self.profile[sample], "safety": margin });
            out.write(channel, ns, message.to_string().as_bytes())?;
        }
        Ok(())
    }
}
