//! Reading a run's log back, and recomputing its verdict from the file alone.

use super::record::state_topic;
use super::scan::{scan, Item};
use super::{LogError, PLAN_ATTACHMENT, RUN_METADATA, VERDICT_METADATA, WORLD_ATTACHMENT};
use crate::plan::Plan;
use crate::sim::{Execution, Frame, RobotTrace, SimOptions};
use crate::verdict::{verdict, Verdict};
use crate::world::World;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One channel of a log, as found in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// The topic.
    pub topic: String,
    /// The schema's name (empty without a schema).
    pub schema_name: String,
    /// The schema encoding (empty without a schema).
    pub schema_encoding: String,
    /// The message encoding.
    pub message_encoding: String,
    /// Messages on it.
    pub messages: usize,
}

/// A run's log, read and checked for completeness.
#[derive(Debug, Clone)]
pub struct Log {
    /// The file.
    pub path: PathBuf,
    /// The world's name recorded in the run metadata.
    pub world_name: String,
    /// The embedded world file's text.
    pub world_text: String,
    /// The embedded plan.
    pub plan: Plan,
    /// The options the run used.
    pub options: SimOptions,
    /// The verdict the run recorded, if it is there and readable.
    pub recorded_verdict: Option<Verdict>,
    /// Every channel, by topic.
    pub channels: Vec<ChannelInfo>,
    /// The messages on the robot state channels, by robot name, in file order.
    states: BTreeMap<String, Vec<Frame>>,
}

impl Log {
    /// Reads a log: it must be a complete MCAP file (both magic bytes and a
    /// footer) with the embedded world, plan and run metadata.
    pub fn open(path: impl AsRef<Path>) -> Result<Log, LogError> {
        let path = path.as_ref().to_path_buf();
        let bytes = std::fs::read(&path).map_err(|e| LogError::Io {
            path: path.clone(),
            message: e.to_string(),
        })?;
        Log::from_bytes(&path, &bytes)
    }

    /// Reads a log from its bytes; `path` names it in errors. The bytes may
    /// come from another machine and be damaged anywhere: that is an error
    /// (see module `scan`), never a panic or an unbounded allocation.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Log, LogError> {
        let path = path.to_path_buf();
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(LogError::NotMcap { path });
        }
        if bytes.len() < 2 * mcap::MAGIC.len() + 29 || !bytes.ends_with(mcap::MAGIC) {
            return Err(LogError::Truncated { path });
        }
        let corrupt = |e: mcap::McapError| LogError::Corrupt {
            path: path.clone(),
            message: e.to_string(),
        };
        mcap::read::footer(bytes).map_err(corrupt)?;
        let mut attachments: BTreeMap<String, Vec<u8>> = BTreeMap::new();
        let mut metadata: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
        let mut channels: BTreeMap<String, ChannelInfo> = BTreeMap::new();
        let mut states: BTreeMap<String, Vec<Frame>> = BTreeMap::new();
        scan(&path, bytes, |item| {
            match item {
                Item::Attachment { name, data } => {
                    attachments.insert(name, data.to_vec());
                }
                Item::Metadata(m) => {
                    metadata.insert(m.name, m.metadata);
                }
                Item::Message {
                    channel: ch,
                    sequence,
                    data,
                } => {
                    let info = channels
                        .entry(ch.topic.clone())
                        .or_insert_with(|| ChannelInfo {
                            topic: ch.topic.clone(),
                            schema_name: ch
                                .schema
                                .as_ref()
                                .map_or(String::new(), |s| s.name.clone()),
                            schema_encoding: ch
                                .schema
                                .as_ref()
                                .map_or(String::new(), |s| s.encoding.clone()),
                            message_encoding: ch.message_encoding.clone(),
                            messages: 0,
                        });
                    info.messages += 1;
                    if let Some(robot) = ch
                        .topic
                        .strip_prefix("/robots/")
                        .and_then(|r| r.strip_suffix("/state"))
                    {
                        let frame: Frame =
                            serde_json::from_slice(data).map_err(|e| LogError::Corrupt {
                                path: path.clone(),
                                message: format!(
                                    "message {sequence} on {} is not a robot state: {e}",
                                    ch.topic
                                ),
                            })?;
                        states.entry(robot.to_string()).or_default().push(frame);
                    }
                }
            }
            Ok(())
        })?;
        let missing = |what: &str| LogError::Incomplete {
            path: path.clone(),
            message: what.to_string(),
        };
        let world_text = attachments.remove(WORLD_ATTACHMENT).ok_or_else(|| {
            missing(&format!(
                "no embedded world (attachment `{WORLD_ATTACHMENT}`)"
            ))
        })?;
        let world_text = String::from_utf8(world_text)
            .map_err(|_| missing("the embedded world is not UTF-8 text"))?;
        let plan = attachments.remove(PLAN_ATTACHMENT).ok_or_else(|| {
            missing(&format!(
                "no embedded plan (attachment `{PLAN_ATTACHMENT}`)"
            ))
        })?;
        let plan: Plan = serde_json::from_slice(&plan)
            .map_err(|e| missing(&format!("the embedded plan does not parse: {e}")))?;
        let run = metadata
            .get(RUN_METADATA)
            .ok_or_else(|| missing(&format!("no run metadata (`{RUN_METADATA}`)")))?;
        let world_name = run
            .get("world")
            .cloned()
            .ok_or_else(|| missing("the run metadata names no world"))?;
        let options: SimOptions = run
            .get("options")
            .and_then(|o| serde_json::from_str(o).ok())
            .ok_or_else(|| missing("the run metadata has no readable simulation options"))?;
        let recorded_verdict = metadata
            .get(VERDICT_METADATA)
            .and_then(|m| m.get("verdict"))
            .and_then(|v| serde_json::from_str(v).ok());
        Ok(Log {
            path,
            world_name,
            world_text,
            plan,
            options,
            recorded_verdict,
            channels: channels.into_values().collect(),
            states,
        })
    }

    /// The embedded world, parsed and checked again.
    pub fn world(&self) -> Result<World, LogError> {
        let label = format!("{} (embedded world)", self.path.display());
        World::from_toml_str(&self.world_text, &label, &self.world_name).map_err(|e| {
            LogError::Incomplete {
                path: self.path.clone(),
                message: format!("the embedded world does not load: {e}"),
            }
        })
    }

    /// The execution rebuilt from the state messages: references recomputed
    /// from the embedded plan, every check run again.
    pub fn execution(&self, world: &World) -> Result<Execution, LogError> {
        let mut traces = vec![];
        for robot in &world.robots {
            let frames = self
                .states
                .get(&robot.name)
                .ok_or_else(|| LogError::Incomplete {
                    path: self.path.clone(),
                    message: format!(
                        "no state messages for robot `{}` ({})",
                        robot.name,
                        state_topic(&robot.name)
                    ),
                })?;
            traces.push(RobotTrace {
                name: robot.name.clone(),
                order: None,
                frames: frames.clone(),
            });
        }
        Execution::from_traces(world, &self.plan, &self.options, traces).map_err(|e| {
            LogError::Incomplete {
                path: self.path.clone(),
                message: format!("the recorded run does not fit its world and plan: {e}"),
            }
        })
    }

    /// The verdict recomputed from the file alone: the embedded world and
    /// plan, and the recorded states.
    pub fn verdict(&self) -> Result<Verdict, LogError> {
        let world = self.world()?;
        let execution = self.execution(&world)?;
        Ok(verdict(&world, &execution))
    }
}
