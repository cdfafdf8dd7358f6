//! The Foxglove scene of a run, in Foxglove's well-known schemas from the
//! `foxglove` crate, protobuf-encoded: what a person opening the log in
//! Foxglove's 3D panel sees.
//!
//! - [`WORLD_TOPIC`] (`foxglove.SceneUpdate`, once at time 0): the workspace
//!   outline, the obstacles (filled, named), the labelled regions
//!   (translucent, one colour each, with a text label) and the planner's cell
//!   decomposition (thin outlines);
//! - [`PLAN_TOPIC`] (`foxglove.SceneUpdate`, once at time 0): every robot's
//!   planned path through its samples, as a line strip with a sphere per
//!   sample, the loop part drawn again as a wide translucent band and
//!   labelled;
//! - [`ROBOTS_TOPIC`] (`foxglove.SceneUpdate`, every display frame): every
//!   robot's footprint, name, reference point and executed trail;
//! - [`TF_TOPIC`] (`foxglove.FrameTransform`, every display frame, one
//!   message per robot): `world` → `robot/<name>`, so that a 3D panel can
//!   follow one robot.
//!
//! Colours come from the figures' palette ([`crate::palette::robot_colour`],
//! [`crate::palette::region_colour`]): strong colours for robots, soft ones
//! for regions, and every channel (and the plot legend order) uses the same
//! indices.

use super::writer::{ChannelId, ChannelSpec, Sink};
use super::LogError;
use super::{log_time, Recorder, Run};
use crate::world::Polygon;
use foxglove::schemas::{
    line_primitive, Color, CubePrimitive, FrameTransform, LinePrimitive, Point3, Pose, Quaternion,
    SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, TriangleListPrimitive,
    Vector3,
};
use foxglove::Encode;

/// The static scene: workspace, obstacles, regions, cells.
pub const WORLD_TOPIC: &str = "/scene/world";
/// The planned paths.
pub const PLAN_TOPIC: &str = "/scene/plan";
/// The robots as executed: footprints and trails.
pub const ROBOTS_TOPIC: &str = "/scene/robots";
/// The robots' frames.
pub const TF_TOPIC: &str = "/tf";
/// The fixed frame every scene entity is drawn in.
pub const WORLD_FRAME: &str = "world";
/// An executed trail is simplified as it grows: it keeps a point only where
/// the path since the last kept point strays more than this (m) from the
/// straight segment, so the trail stays a faithful picture (within 5 mm) at a
/// fraction of the points — it is repeated in every message. The full-rate
/// positions are on `/robots/<name>/state`.
pub const TRAIL_TOLERANCE: f64 = 0.005;
/// At most this many display frames pass between two kept trail points.
const TRAIL_RUN: usize = 300;

/// The frame of robot `name` in `/tf`.
pub fn robot_frame(name: &str) -> String {
    format!("robot/{name}")
}

/// An RGB colour, components in 0..=1.
pub type Rgb = [f64; 3];

/// An sRGB byte triple as components in 0..=1.
fn unit(c: [u8; 3]) -> Rgb {
    c.map(|b| f64::from(b) / 255.0)
}

/// Robot `i`'s colour (index in world order): the figures' colour
/// ([`crate::palette::robot_colour`]), so that a robot looks the same in
/// Foxglove and in `smcplan render`.
pub fn robot_colour(i: usize) -> Rgb {
    unit(crate::palette::robot_colour(i))
}

/// Region `k`'s colour (index in world order): the figures' colour
/// ([`crate::palette::region_colour`]), never one of the robots'.
pub fn region_colour(k: usize) -> Rgb {
    unit(crate::palette::region_colour(k))
}

fn colour(rgb: Rgb, a: f64) -> Option<Color> {
    Some(Color {
        r: rgb[0],
        g: rgb[1],
        b: rgb[2],
        a,
    })
}

/// Darker obstacles, a neutral workspace outline and cell outlines.
const OBSTACLE: Rgb = [0.35, 0.35, 0.38];
const WORKSPACE: Rgb = [0.55, 0.55, 0.6];
const CELLS: Rgb = [0.6, 0.6, 0.6];

/// Heights (z, m) that keep coplanar layers apart when seen from above.
const Z_REGION: f64 = 0.0;
const Z_CELLS: f64 = 0.002;
const Z_OBSTACLE: f64 = 0.004;
const Z_TRAIL: f64 = 0.006;
const Z_PLAN: f64 = 0.01;
/// Height of a robot's footprint box.
const ROBOT_HEIGHT: f64 = 0.05;

/// Sim time (ns) as a Foxglove timestamp.
pub fn timestamp(ns: u64) -> Option<Timestamp> {
    // nsec < 1e9 cannot carry into the seconds, and simulated runs are far
    // shorter than the 136 years a u32 of seconds holds.
    Some(Timestamp::new(
        (ns / 1_000_000_000) as u32,
        (ns % 1_000_000_000) as u32,
    ))
}

fn point(p: [f64; 2], z: f64) -> Point3 {
    Point3 {
        x: p[0],
        y: p[1],
        z,
    }
}

fn pose_at(p: [f64; 2], z: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(Vector3 {
            x: p[0],
            y: p[1],
            z,
        }),
        orientation: Some(identity()),
    })
}

fn identity() -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    }
}

/// A line through `points` (closed with `LineLoop`), `thickness` in metres.
fn line(
    kind: line_primitive::Type,
    points: Vec<Point3>,
    thickness: f64,
    color: Option<Color>,
) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: pose_at([0.0, 0.0], 0.0),
        thickness,
        scale_invariant: false,
        points,
        color,
        colors: vec![],
        indices: vec![],
    }
}

fn outline(polygon: &Polygon, z: f64, thickness: f64, color: Option<Color>) -> LinePrimitive {
    let points = polygon.vertices.iter().map(|&v| point(v, z)).collect();
    line(line_primitive::Type::LineLoop, points, thickness, color)
}

/// A convex polygon as a triangle fan.
fn fill(polygon: &Polygon, z: f64, color: Option<Color>) -> TriangleListPrimitive {
    let v = &polygon.vertices;
    let mut points = vec![];
    for i in 1..v.len().saturating_sub(1) {
        points.extend([point(v[0], z), point(v[i], z), point(v[i + 1], z)]);
    }
    TriangleListPrimitive {
        pose: pose_at([0.0, 0.0], 0.0),
        points,
        color,
        colors: vec![],
        indices: vec![],
    }
}

/// A label that faces the camera and keeps its size on screen.
fn text(p: [f64; 2], z: f64, text: String, color: Option<Color>) -> TextPrimitive {
    TextPrimitive {
        pose: pose_at(p, z),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color,
        text,
    }
}

fn sphere(p: [f64; 2], z: f64, size: f64, color: Option<Color>) -> SpherePrimitive {
    SpherePrimitive {
        pose: pose_at(p, z),
        size: Some(Vector3 {
            x: size,
            y: size,
            z: size,
        }),
        color,
    }
}

fn entity(id: String, ns: u64) -> SceneEntity {
    SceneEntity {
        timestamp: timestamp(ns),
        frame_id: WORLD_FRAME.to_string(),
        id,
        ..SceneEntity::default()
    }
}

/// The channel of a well-known Foxglove message type.
pub fn foxglove_channel<T: Encode>(topic: &str, latched: bool) -> ChannelSpec {
    // Every well-known schema of the foxglove crate comes with its
    // protobuf descriptor.
    let schema = T::get_schema().expect("foxglove's well-known schemas have a schema");
    ChannelSpec {
        topic: topic.to_string(),
        schema_name: schema.name,
        schema_encoding: schema.encoding,
        schema: schema.data.into_owned(),
        message_encoding: T::get_message_encoding(),
        latched,
    }
}

/// A well-known Foxglove message as protobuf bytes.
pub fn encode<T: Encode>(message: &T) -> Vec<u8> {
    let mut buf = Vec::with_capacity(message.encoded_len().unwrap_or(256));
    // Encoding only fails when the buffer cannot grow; a Vec always can.
    if message.encode(&mut buf).is_err() {
        unreachable!("protobuf encoding into a Vec cannot run out of space");
    }
    buf
}

/// The world scene: workspace, regions, cells, obstacles.
pub fn world_scene(run: &Run) -> SceneUpdate {
    let world = run.world;
    let mut entities = vec![];
    let mut ws = entity("workspace".into(), 0);
    ws.lines.push(outline(
        &Polygon::from_box(world.workspace),
        Z_OBSTACLE,
        0.03,
        colour(WORKSPACE, 1.0),
    ));
    entities.push(ws);
    for (k, region) in world.regions.iter().enumerate() {
        let rgb = region_colour(k);
        let mut e = entity(format!("region/{}", region.name), 0);
        e.triangles
            .push(fill(&region.polygon, Z_REGION, colour(rgb, 0.3)));
        e.lines.push(outline(
            &region.polygon,
            Z_REGION + 0.001,
            0.02,
            colour(rgb, 0.9),
        ));
        e.texts.push(text(
            region.polygon.centroid(),
            Z_PLAN,
            region.name.clone(),
            colour(rgb, 1.0),
        ));
        entities.push(e);
    }
    let mut cells = entity("cells".into(), 0);
    let mut edges = vec![];
    for cell in &world.cells {
        let v = &cell.polygon.vertices;
        for i in 0..v.len() {
            edges.push(point(v[i], Z_CELLS));
            edges.push(point(v[(i + 1) % v.len()], Z_CELLS));
        }
    }
    cells.lines.push(line(
        line_primitive::Type::LineList,
        edges,
        0.005,
        colour(CELLS, 0.6),
    ));
    entities.push(cells);
    for obstacle in &world.obstacles {
        let mut e = entity(format!("obstacle/{}", obstacle.name), 0);
        e.triangles
            .push(fill(&obstacle.polygon, Z_OBSTACLE, colour(OBSTACLE, 1.0)));
        e.lines.push(outline(
            &obstacle.polygon,
            Z_OBSTACLE + 0.001,
            0.01,
            colour([0.2, 0.2, 0.22], 1.0),
        ));
        e.texts.push(text(
            obstacle.polygon.centroid(),
            Z_PLAN,
            obstacle.name.clone(),
            colour([0.85, 0.85, 0.85], 1.0),
        ));
        entities.push(e);
    }
    SceneUpdate {
        deletions: vec![],
        entities,
    }
}

/// The planned paths: per robot a line strip through its samples, a sphere
/// per sample, and the loop (samples k−1..L, where x_L = x_{k−1}) drawn
/// again as a wide translucent band with a label.
pub fn plan_scene(run: &Run) -> SceneUpdate {
    let mut entities = vec![];
    for (i, rp) in run.plan.robots.iter().enumerate() {
        let rgb = robot_colour(i);
        let mut e = entity(format!("plan/{}", rp.name), 0);
        let points: Vec<Point3> = rp.positions.iter().map(|&p| point(p, Z_PLAN)).collect();
        e.lines.push(line(
            line_primitive::Type::LineStrip,
            points.clone(),
            0.015,
            colour(rgb, 0.9),
        ));
        for &p in &rp.positions {
            e.spheres.push(sphere(p, Z_PLAN, 0.05, colour(rgb, 0.9)));
        }
        if let Some(first) = rp.positions.first() {
            e.texts.push(text(
                *first,
                Z_PLAN + 0.05,
                format!("{} start", rp.name),
                colour(rgb, 1.0),
            ));
        }
        if let Some(k) = run.plan.loop_start {
            let entry = k - 1;
            let lasso: Vec<Point3> = points[entry..].to_vec();
            e.lines.push(line(
                line_primitive::Type::LineStrip,
                lasso,
                0.06,
                colour(rgb, 0.3),
            ));
            e.texts.push(text(
                rp.positions[entry],
                Z_PLAN + 0.1,
                format!("{} loop: samples {entry}–{}", rp.name, run.plan.horizon),
                colour(rgb, 1.0),
            ));
        }
        entities.push(e);
    }
    SceneUpdate {
        deletions: vec![],
        entities,
    }
}

/// Writes the scene and the transforms.
#[derive(Debug, Default)]
pub struct SceneRecorder {
    world: Option<ChannelId>,
    plan: Option<ChannelId>,
    robots: Option<ChannelId>,
    tf: Option<ChannelId>,
    /// Each robot's executed trail.
    trails: Vec<Trail>,
}

/// An executed trail, simplified as it grows (see [`TRAIL_TOLERANCE`]).
#[derive(Debug, Default, Clone)]
struct Trail {
    kept: Vec<[f64; 2]>,
    /// The positions since the last kept point.
    since: Vec<[f64; 2]>,
}

/// Euclidean distance from `q` to the segment `a`–`b`.
fn segment_distance(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (q[0] - a[0] - s * dx).hypot(q[1] - a[1] - s * dy)
}

impl Trail {
    fn push(&mut self, p: [f64; 2]) {
        let Some(&from) = self.kept.last() else {
            self.kept.push(p);
            return;
        };
        let straight = self.since.len() < TRAIL_RUN
            && self
                .since
                .iter()
                .all(|&q| segment_distance(q, from, p) <= TRAIL_TOLERANCE);
        if !straight {
            if let Some(&corner) = self.since.last() {
                self.kept.push(corner);
            }
            self.since.clear();
        }
        self.since.push(p);
    }

    /// The trail's points up to the current position.
    fn points(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.kept.iter().chain(self.since.last()).copied()
    }
}

impl Recorder for SceneRecorder {
    fn start(&mut self, out: &mut dyn Sink, run: &Run) -> Result<(), LogError> {
        self.world = Some(out.channel(&foxglove_channel::<SceneUpdate>(WORLD_TOPIC, true))?);
        self.plan = Some(out.channel(&foxglove_channel::<SceneUpdate>(PLAN_TOPIC, true))?);
        self.robots = Some(out.channel(&foxglove_channel::<SceneUpdate>(ROBOTS_TOPIC, false))?);
        self.tf = Some(out.channel(&foxglove_channel::<FrameTransform>(TF_TOPIC, false))?);
        self.trails = vec![Trail::default(); run.execution.robots.len()];
        Ok(())
    }

    fn frame(&mut self, out: &mut dyn Sink, run: &Run, f: usize) -> Result<(), LogError> {
        let (Some(world), Some(plan), Some(robots), Some(tf)) =
            (self.world, self.plan, self.robots, self.tf)
        else {
            return Ok(());
        };
        if f == 0 {
            out.write(world, 0, &encode(&world_scene(run)))?;
            out.write(plan, 0, &encode(&plan_scene(run)))?;
        }
        if !run.is_display_frame(f) {
            return Ok(());
        }
        let ns = log_time(run.time(f));
        let mut entities = vec![];
        let mut transforms = vec![];
        for (i, trace) in run.execution.robots.iter().enumerate() {
            let frame = &trace.frames[f];
            let p = [frame.state[0], frame.state[1]];
            self.trails[i].push(p);
            // Flat points (z = 0 costs no bytes in protobuf), lifted by the pose.
            let points: Vec<Point3> = self.trails[i].points().map(|q| point(q, 0.0)).collect();
            let rgb = robot_colour(i);
            let half = run.world.robots[i].footprint;
            let mut e = entity(format!("robot/{}", trace.name), ns);
            e.cubes.push(CubePrimitive {
                pose: pose_at(p, ROBOT_HEIGHT / 2.0),
                size: Some(Vector3 {
                    x: 2.0 * half,
                    y: 2.0 * half,
                    z: ROBOT_HEIGHT,
                }),
                color: colour(rgb, 1.0),
            });
            let mut trail = line(
                line_primitive::Type::LineStrip,
                points,
                0.02,
                colour(rgb, 0.8),
            );
            trail.pose = pose_at([0.0, 0.0], Z_TRAIL);
            e.lines.push(trail);
            e.spheres.push(sphere(
                frame.reference,
                ROBOT_HEIGHT,
                0.03,
                colour([1.0, 1.0, 1.0], 0.8),
            ));
            e.texts.push(text(
                [p[0], p[1] + half + 0.05],
                ROBOT_HEIGHT + 0.05,
                trace.name.clone(),
                colour(rgb, 1.0),
            ));
            entities.push(e);
            transforms.push(FrameTransform {
                timestamp: timestamp(ns),
                parent_frame_id: WORLD_FRAME.to_string(),
                child_frame_id: robot_frame(&trace.name),
                translation: Some(Vector3 {
                    x: p[0],
                    y: p[1],
                    z: 0.0,
                }),
                rotation: Some(identity()),
            });
        }
        let update = SceneUpdate {
            deletions: vec![],
            entities,
        };
        out.write(robots, ns, &encode(&update))?;
        for t in &transforms {
            out.write(tf, ns, &encode(t))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trails_keep_the_corners_only() {
        let mut trail = Trail::default();
        for i in 0..=100 {
            trail.push([f64::from(i) * 0.01, 0.0]);
        }
        for i in 1..=100 {
            trail.push([1.0, f64::from(i) * 0.01]);
        }
        let points: Vec<[f64; 2]> = trail.points().collect();
        assert_eq!(points, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
    }

    #[test]
    fn robots_and_regions_take_different_colours() {
        let robots: Vec<Rgb> = (0..8).map(robot_colour).collect();
        let regions: Vec<Rgb> = (0..8).map(region_colour).collect();
        for r in &robots {
            assert!(!regions.contains(r), "{r:?}");
        }
        assert_eq!(robot_colour(1), unit(crate::palette::robot_colour(1)));
        assert_eq!(region_colour(8), region_colour(0));
    }
}
