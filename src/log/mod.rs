//! Run logs: one self-contained MCAP file per run.
//!
//! A log embeds the world file (attachment [`WORLD_ATTACHMENT`]), the plan
//! (attachment [`PLAN_ATTACHMENT`], JSON), the run's options (metadata
//! [`RUN_METADATA`]) and the verdict (metadata [`VERDICT_METADATA`]), and has
//! one channel per robot, `/robots/<name>/state`, with its executed state at
//! every physics step (JSON messages, schema encoding `jsonschema`, schema
//! [`record::state_schema`]). Log time is simulation time in nanoseconds.
//!
//! - [`writer`]: an MCAP writer that writes to a temporary file and renames
//!   it into place when complete;
//! - [`record`]: what a run writes, in one place ([`record::recorders`] lists
//!   the channel groups);
//! - `read`: [`Log`], which reads a log back and recomputes its verdict from
//!   the file alone.

mod read;
pub mod record;
pub mod writer;

pub use read::{ChannelInfo, Log};
pub use record::{write_run, Run};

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
/// Version of the log layout, in the run metadata.
pub const FORMAT_VERSION: &str = "1";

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
}
