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
//! - `live` (cargo feature `live`): the same channels over the Foxglove
//!   WebSocket protocol, paced to real time.

pub mod events;
#[cfg(feature = "live")]
pub mod live;
pub mod plot;
mod read;
pub mod record;
pub mod scene;
pub mod writer;

pub use read::{ChannelInfo, Log};
pub use record::{write_run, Run};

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
];

use std::path::PathBuf;

/// Attachment holding the world file's text.
pub const WORLD_ATTACHMENT: &str = "world.toml";
/// Attachment holding the plan as JSON ([`crate::Plan`]).
pub const PLAN_ATTACHMENT: &str = "plan.json";
/// Metadata record of the run: `format`, `smcplan` (version), `world` (name),
/// `options` (JSON of [`crate::SimOptions`]).
pub const RUN_METADATA: &str = "smcplan.run";
/// Metadata record of the verdict: `satisfied` (`true`/`false`) and
/// `verdict` (JSON of [`crate::Verdict`]).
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
