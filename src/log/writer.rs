//! A small MCAP writer that never leaves a partial file under its final name:
//! it writes through [`crate::output::AtomicFile`] (a hidden temporary file
//! beside the target, e.g. `logs/.cross-4-20261213-120000.mcap.Xa3k9Q.part`,
//! renamed into place when the file is complete). Dropping a [`LogWriter`]
//! without [`LogWriter::finish`] (an error, a panic, Ctrl-C) deletes the
//! temporary file.
//!
//! Messages go into zstd-compressed chunks, and a chunk is closed and handed
//! to the operating system after [`CHUNK_SECONDS`] of log time or
//! [`CHUNK_BYTES`] of messages, whichever comes first. So a process that is
//! killed outright (SIGKILL, SIGTERM, a power cut short of the disk) leaves
//! its temporary file behind with every completed chunk readable by a
//! streaming MCAP reader; only the summary section, written by `finish`,
//! is missing. The summary (chunk, attachment and metadata indexes, message
//! statistics) lets Foxglove seek in a finished file.
//!
//! [`Sink`] is what the channel groups write to: a [`LogWriter`], or the live
//! view's server (module `live`, with the `live` feature).

use super::LogError;
use crate::output::AtomicFile;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Log time after which the open chunk is closed and written out, so that
/// Foxglove can seek at this granularity and a killed run loses at most this
/// much of its messages (nanoseconds: 1 s of simulation time).
pub const CHUNK_SECONDS: u64 = 1_000_000_000;
/// Uncompressed message bytes after which the open chunk is closed (the mcap
/// crate's target chunk size).
pub const CHUNK_BYTES: u64 = 1024 * 1024;

/// A channel registered with [`Sink::channel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelId {
    id: u16,
}

impl ChannelId {
    /// A channel id of a [`Sink`] that numbers its channels itself (the
    /// live view; a test double).
    pub fn new(id: u16) -> ChannelId {
        ChannelId { id }
    }

    /// The number the sink gave the channel.
    pub fn index(self) -> u16 {
        self.id
    }
}

/// Where a run's channels go: the MCAP file, or a live view. Channel groups
/// ([`super::record::Recorder`]) write through this trait so that the same
/// code produces the file and the live stream.
pub trait Sink {
    /// Registers a channel (and its schema) and returns its id.
    fn channel(&mut self, spec: &ChannelSpec) -> Result<ChannelId, LogError>;
    /// Writes one message on `channel` at `log_time` (nanoseconds of
    /// simulation time); messages come in time order.
    fn write(&mut self, channel: ChannelId, log_time: u64, data: &[u8]) -> Result<(), LogError>;
}

/// What a channel carries: the topic, the schema (name, encoding, text) and
/// the message encoding.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    /// The topic (`/robots/r1/state`).
    pub topic: String,
    /// The schema's name (`smcplan.RobotState`).
    pub schema_name: String,
    /// The schema encoding (`jsonschema`, `protobuf`, …).
    pub schema_encoding: String,
    /// The schema itself.
    pub schema: Vec<u8>,
    /// The message encoding (`json`, `protobuf`, …).
    pub message_encoding: String,
    /// Whether each message states something that holds until the next one
    /// (the world, the plan): a live view repeats the last one for viewers
    /// that connect late. The file does not need it, since a viewer reads
    /// it from the start.
    pub latched: bool,
}

/// Where the finished file goes.
#[derive(Debug, Clone)]
enum Target {
    /// Exactly this path, replacing a file already there.
    Replace(PathBuf),
    /// This path, or with `-2`, `-3`, … before the extension if it exists.
    Fresh(PathBuf),
}

/// An MCAP file being written (see the module documentation).
pub struct LogWriter {
    writer: Option<Writer<BufWriter<AtomicFile>>>,
    target: Target,
    sequences: BTreeMap<u16, u32>,
    /// Log time of the first message of the open chunk.
    chunk_start: Option<u64>,
}

impl LogWriter {
    /// Starts a log that will replace `path` when finished.
    pub fn create(path: &Path) -> Result<LogWriter, LogError> {
        LogWriter::start(Target::Replace(path.to_path_buf()))
    }

    /// Starts a log that will be written at `path`, or beside it with a
    /// numeric suffix if a file of that name exists by then.
    pub fn create_fresh(path: &Path) -> Result<LogWriter, LogError> {
        LogWriter::start(Target::Fresh(path.to_path_buf()))
    }

    fn start(target: Target) -> Result<LogWriter, LogError> {
        let path = match &target {
            Target::Replace(p) | Target::Fresh(p) => p.clone(),
        };
        let io = |e: std::io::Error| LogError::Io {
            path: path.clone(),
            message: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let tmp = AtomicFile::create(&path).map_err(io)?;
        let options = WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            // One thread: the machine's cores are better spent elsewhere,
            // and the output does not depend on how many there are.
            .compression_threads(0)
            // zstd level 1 rather than the crate's default: a run's log is
            // written once and read a few times, so speed beats the last few
            // per cent of size.
            .compression_level(1)
            .profile("")
            .library(concat!("smcplan/", env!("CARGO_PKG_VERSION")));
        let writer = options
            .create(BufWriter::new(tmp))
            .map_err(|e| LogError::Mcap {
                path: path.clone(),
                message: e.to_string(),
            })?;
        Ok(LogWriter {
            writer: Some(writer),
            target,
            sequences: BTreeMap::new(),
            chunk_start: None,
        })
    }

    fn path(&self) -> &Path {
        match &self.target {
            Target::Replace(p) | Target::Fresh(p) => p,
        }
    }

    fn mcap_error(&self, e: mcap::McapError) -> LogError {
        LogError::Mcap {
            path: self.path().to_path_buf(),
            message: e.to_string(),
        }
    }

    fn inner(&mut self) -> &mut Writer<BufWriter<AtomicFile>> {
        // `writer` is only taken by `finish`, which consumes `self`.
        self.writer
            .as_mut()
            .expect("the writer is open until finish")
    }

    /// Embeds a file as an attachment.
    pub fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<(), LogError> {
        let attachment = Attachment {
            log_time: 0,
            create_time: 0,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data: Cow::Borrowed(data),
        };
        let r = self.inner().attach(&attachment);
        r.map_err(|e| self.mcap_error(e))
    }

    /// Writes a metadata record: a name and string pairs.
    pub fn metadata(
        &mut self,
        name: &str,
        pairs: BTreeMap<String, String>,
    ) -> Result<(), LogError> {
        let metadata = Metadata {
            name: name.to_string(),
            metadata: pairs,
        };
        let r = self.inner().write_metadata(&metadata);
        r.map_err(|e| self.mcap_error(e))
    }

    /// Completes the file (summary, footer), syncs it and renames it into
    /// place; returns the final path.
    pub fn finish(mut self) -> Result<PathBuf, LogError> {
        let path = self.path().to_path_buf();
        let io = |e: std::io::Error| LogError::Io {
            path: path.clone(),
            message: e.to_string(),
        };
        let mut writer = self.writer.take().expect("the writer is open until finish");
        writer.finish().map_err(|e| LogError::Mcap {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let tmp = writer
            .into_inner()
            .into_inner()
            .map_err(|e| io(e.into_error()))?;
        match &self.target {
            Target::Replace(_) => tmp.commit(),
            Target::Fresh(_) => tmp.commit_fresh(),
        }
        .map_err(io)
    }
}

impl Sink for LogWriter {
    fn channel(&mut self, spec: &ChannelSpec) -> Result<ChannelId, LogError> {
        let w = self.inner();
        let schema = w.add_schema(&spec.schema_name, &spec.schema_encoding, &spec.schema);
        let result = schema.and_then(|schema| {
            w.add_channel(
                schema,
                &spec.topic,
                &spec.message_encoding,
                &BTreeMap::new(),
            )
        });
        match result {
            Ok(id) => Ok(ChannelId { id }),
            Err(e) => Err(self.mcap_error(e)),
        }
    }

    fn write(&mut self, channel: ChannelId, log_time: u64, data: &[u8]) -> Result<(), LogError> {
        // Close the chunk after CHUNK_SECONDS of log time: it goes to disk,
        // where a killed process leaves it readable.
        match self.chunk_start {
            Some(start) if log_time >= start.saturating_add(CHUNK_SECONDS) => {
                let r = self.inner().flush();
                r.map_err(|e| self.mcap_error(e))?;
                self.chunk_start = Some(log_time);
            }
            Some(_) => {}
            None => self.chunk_start = Some(log_time),
        }
        let seq = self.sequences.entry(channel.id).or_insert(0);
        *seq += 1;
        let header = MessageHeader {
            channel_id: channel.id,
            sequence: *seq,
            log_time,
            publish_time: log_time,
        };
        let r = self.inner().write_to_known_channel(&header, data);
        r.map_err(|e| self.mcap_error(e))
    }
}
