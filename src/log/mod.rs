//! Run logs: one self-contained MCAP file per run, which Foxglove opens as a
//! replay and `smcplan check` re-judges from the file alone.
//!
//! A log embeds the world file (attachment [`WORLD_ATTACHMENT`]), the plan
//! (attachment [`PLAN_ATTACHMENT`], JSON), the run's options (metadata
//! [`RUN_METADATA`]) and the verdict (metadata [`VERDICT_METADATA`]). Its
//! channels are listed in [`TOPICS`] (and in the README's table, which a
//! test holds to it): the executed state of every robot at every physics
//! step (`/robots/<name>/state`, what `check` reads), the Foxglove scene and
//! transforms ([`scene`]), the log messages ([`events`]) and the plot
//! channels ([`plot`]). Log time is simulation time in nanoseconds.
//!
//! - [`writer`]: an MCAP writer (zstd chunks, summary section) that writes to
//!   a temporary file and renames it into place when complete;
//! - [`record`]: what a run writes, in one place ([`record::recorders`] lists
//!   the channel groups);
//! - `read`: [`Log`], which reads a log back and recomputes its verdict from
//!   the file alone;
//! - `scan`: the one pass over a log's records that `read` makes, guarded
//!   against damaged files (lengths bounded by [`RECORD_LIMIT`], every CRC
//!   checked);
//! - `live` (cargo feature `live`): the same channels over the Foxglove
//!   WebSocket protocol, paced to real time.

pub mod events;
#[cfg(feature = "live")]
pub mod live;
pub mod plot;
mod read;
pub mod record;
mod scan;
pub mod scene;
pub mod writer;

pub use read::{ChannelInfo, Log};
pub use record::write_run;
pub use scan::RECORD_LIMIT;

/// One channel (or one family of channels) of a run log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicDoc {
    /// The topic; `<robot>`, `<a>`, `<b>` stand for robot names (`<a>`
    /// before `<b>` in world order).
    pub topic: &'static str,
    /// The schema's name.
    pub schema: &'static str,
    /// The message encoding (`protobuf` for Foxglove's schemas, whose schema
    /// encoding is `protobuf` too; `json` with schema encoding `jsonschema`).
    pub encoding: &'static str,
    /// Messages per channel: `1`, `F` (one per physics frame: the initial
    /// state and one per physics step), `D` (one per display frame, see
    /// [`record::display_stride`]), `R·D` (one per robot per display frame),
    /// `≥ 1`.
    pub count: &'static str,
}

/// Every channel of a run log: what the README's table lists.
pub const TOPICS: &[TopicDoc] = &[
    TopicDoc {
        topic: "/scene/world",
        schema: "foxglove.SceneUpdate",
        encoding: "protobuf",
        count: "1",
    },
    TopicDoc {
        topic: "/scene/plan",
        schema: "foxglove.SceneUpdate",
        encoding: "protobuf",
        count: "1",
    },
    TopicDoc {
        topic: "/scene/robots",
        schema: "foxglove.SceneUpdate",
        encoding: "protobuf",
        count: "D",
    },
    TopicDoc {
        topic: "/tf",
        schema: "foxglove.FrameTransform",
        encoding: "protobuf",
        count: "R·D",
    },
    TopicDoc {
        topic: "/log",
        schema: "foxglove.Log",
        encoding: "protobuf",
        count: "≥ 1",
    },
    TopicDoc {
        topic: "/robots/<robot>/state",
        schema: STATE_SCHEMA_NAME,
        encoding: "json",
        count: "F",
    },
    TopicDoc {
        topic: "/robots/<robot>/metrics",
        schema: plot::METRICS_SCHEMA_NAME,
        encoding: "json",
        count: "D",
    },
    TopicDoc {
        topic: "/pairs/<a>/<b>",
        schema: plot::PAIR_SCHEMA_NAME,
        encoding: "json",
        count: "D",
    },
    TopicDoc {
        topic: "/mission/propositions",
        schema: plot::PROPOSITIONS_SCHEMA_NAME,
        encoding: "json",
        count: "D",
    },
    TopicDoc {
        topic: "/mission/robustness",
        schema: plot::ROBUSTNESS_SCHEMA_NAME,
        encoding: "json",
        count: "D",
    },
];

use crate::plan::Plan;
use crate::sim::Execution;
use crate::verdict::Verdict;
use crate::world::World;
use std::path::PathBuf;
use writer::Sink;

/// Everything about one run that a log records.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// The world (its [`World::source`] is embedded).
    pub world: &'a World,
    /// The plan executed.
    pub plan: &'a Plan,
    /// The execution.
    pub execution: &'a Execution,
    /// The verdict on it.
    pub verdict: &'a Verdict,
    /// What the search that made the plan reported (the `/log` channel
    /// replays its progress); `None` for a plan read from a file.
    pub stats: Option<&'a SolverSummary>,
}

impl Run<'_> {
    /// Physics frames per robot (the initial state and one per physics step).
    pub fn frames(&self) -> usize {
        self.execution.robots.first().map_or(0, |r| r.frames.len())
    }

    /// Simulation time of physics frame `f` (s).
    pub fn time(&self, f: usize) -> f64 {
        self.execution.robots.first().map_or(0.0, |r| r.frames[f].t)
    }

    /// Whether frame `f` is a display frame (see [`display_stride`]).
    pub fn is_display_frame(&self, f: usize) -> bool {
        f.is_multiple_of(display_stride(self.execution.step)) || f + 1 == self.frames()
    }
}

/// The scene, the transforms and the plot channels are written at a display
/// rate of at least this many frames per second of simulation time
/// (Foxglove draws at screen rate; every physics step would only make the
/// file larger).
pub const DISPLAY_RATE: f64 = 30.0;

/// Physics frames per display frame for a physics step of `step` seconds:
/// the largest whole number that keeps the display rate at or above
/// [`DISPLAY_RATE`] (3 at the default 100 Hz physics: 33 frames per second).
/// The display frames are every `display_stride`-th physics frame from 0, and
/// the last frame.
pub fn display_stride(step: f64) -> usize {
    ((1.0 / (DISPLAY_RATE * step) + 1e-9).floor() as usize).max(1)
}

/// A group of channels of a run's log.
pub trait Recorder {
    /// Registers the group's channels.
    fn start(&mut self, out: &mut dyn Sink, run: &Run) -> Result<(), LogError>;
    /// Writes the group's messages for physics frame `f` (0 is the initial
    /// state; every robot has one frame per physics step), in time order.
    fn frame(&mut self, out: &mut dyn Sink, run: &Run, f: usize) -> Result<(), LogError>;
}

/// Simulation time in seconds as MCAP log time (nanoseconds).
pub fn log_time(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// The search's figures that a log replays on `/log`: plain numbers, so
/// that the log does not depend on the planner's own types (the conversion
/// from the planner's statistics is in [`crate::report`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SolverSummary {
    /// One entry per horizon searched, in order.
    pub horizons: Vec<HorizonSummary>,
    /// The Boolean horizon of the answer.
    pub horizon: usize,
    /// Dynamics steps per plan step.
    pub dwell: usize,
    /// SMC iterations in all.
    pub iterations: usize,
    /// Certificates learnt in all.
    pub certificates: usize,
    /// Convex programs solved in all.
    pub lp_solves: usize,
    /// Wall-clock seconds of the whole search.
    pub total_seconds: f64,
}

/// How one horizon of the search went.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonSummary {
    /// The Boolean horizon L.
    pub horizon: usize,
    /// Proposals checked at this horizon.
    pub iterations: usize,
    /// Certificates learnt at this horizon.
    pub certificates: usize,
    /// Wall-clock seconds since the search started, when this horizon ended.
    pub elapsed_seconds: f64,
    /// How the horizon ended (`no region plan`, `plan found`, `stopped`).
    pub ended: String,
}

/// Attachment holding the world file's text.
pub const WORLD_ATTACHMENT: &str = "world.toml";
/// Attachment holding the plan as JSON ([`crate::Plan`]).
pub const PLAN_ATTACHMENT: &str = "plan.json";
/// Metadata record of the run: `format`, `smcplan` (version), `world` (name),
/// `options` (JSON of [`crate::SimOptions`]).
pub const RUN_METADATA: &str = "smcplan.run";
/// Metadata record of the verdict: `satisfied` (`true`/`false`),
/// `robustness` (ρ in metres, [`crate::robustness`]) and `verdict` (JSON of
/// [`crate::Verdict`]).
pub const VERDICT_METADATA: &str = "smcplan.verdict";
/// The schema name of the robot state messages.
pub const STATE_SCHEMA_NAME: &str = "smcplan.RobotState";
/// Version of the log layout, in the run metadata (2: the Foxglove scene,
/// `/log`, the plot channels, zstd chunks).
pub const FORMAT_VERSION: &str = "2";

/// Why a log could not be written or read.
#[derive(Debug, Clone, thiserror::Error)]
pub enum LogError {
    /// The file could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's message.
        message: String,
    },
    /// The file does not start like an MCAP file.
    #[error("{}: not an MCAP file (it does not start with the MCAP magic bytes)", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// The file ends before the MCAP footer: cut off, or never finished.
    #[error("{}: truncated: the MCAP file ends before its footer (cut off or never finished)", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
    },
    /// The MCAP structure is damaged.
    #[error("{}: damaged MCAP file: {message}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What the reader found.
        message: String,
    },
    /// A complete MCAP file without what a run log needs.
    #[error("{}: not a complete smcplan run log: {message}", path.display())]
    Incomplete {
        /// The file.
        path: PathBuf,
        /// What is missing or does not fit.
        message: String,
    },
    /// Writing an MCAP record failed.
    #[error("{}: cannot write the MCAP log: {message}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The writer's message.
        message: String,
    },
    /// Writing was stopped from outside (Ctrl-C); nothing was left behind.
    #[error("interrupted; no log written")]
    Interrupted,
    /// The live view could not be served.
    #[error("live view on {addr}: {message}")]
    Live {
        /// The address it was to be served on.
        addr: String,
        /// What went wrong.
        message: String,
    },
}
