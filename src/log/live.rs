//! The live view (cargo feature `live`): a run's channels served over the
//! Foxglove WebSocket protocol by the `foxglove` crate's server, paced to
//! real time, for `smcplan run --live`.
//!
//! The simulation is computed first (it runs far faster than real time) and
//! its log written; then [`Live::play`] streams exactly the messages of the
//! log — the same [`super::record::recorders`] played into a [`Sink`] that
//! publishes instead of writing — each at its simulation time after the
//! start of the stream. Message times are simulation times, as in the file.
//! Channels that hold until replaced (the world and the plan, see
//! [`ChannelSpec::latched`]) are published again every second, so a viewer
//! that connects late still sees them.

use super::record::record;
use super::writer::{ChannelId, ChannelSpec, Sink};
use super::LogError;
use super::Run;
use foxglove::{
    ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The default address of the live view: loopback only, Foxglove's port.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// How often (s of simulation time) latched channels are published again.
const REPEAT_NS: u64 = 1_000_000_000;

/// A running live-view server.
pub struct Live {
    context: Arc<Context>,
    handle: WebSocketServerHandle,
    host: String,
    port: u16,
}

impl Live {
    /// Starts serving on `addr` (`host:port`; port 0 picks a free one).
    pub fn start(addr: &str) -> Result<Live, LogError> {
        let bad = |message: String| LogError::Live {
            addr: addr.to_string(),
            message,
        };
        let (host, port) = addr
            .rsplit_once(':')
            .ok_or_else(|| bad("give the address as HOST:PORT, e.g. 127.0.0.1:8765".into()))?;
        let host = host.trim_start_matches('[').trim_end_matches(']');
        let port: u16 = port
            .parse()
            .map_err(|_| bad(format!("`{port}` is not a port number (0 to 65535)")))?;
        let context = Context::new();
        let handle = WebSocketServer::new()
            .name(concat!("smcplan ", env!("CARGO_PKG_VERSION")))
            .bind(host, port)
            .context(&context)
            .start_blocking()
            .map_err(|e| bad(e.to_string()))?;
        let port = handle.port();
        Ok(Live {
            context,
            handle,
            host: host.to_string(),
            port,
        })
    }

    /// The address to give Foxglove: `ws://host:port`.
    pub fn url(&self) -> String {
        if self.host.contains(':') {
            format!("ws://[{}]:{}", self.host, self.port)
        } else {
            format!("ws://{}:{}", self.host, self.port)
        }
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Waits until a viewer has connected, at most `timeout`; whether one has.
    pub fn wait_for_client(&self, timeout: Duration, interrupt: Option<&AtomicBool>) -> bool {
        let until = Instant::now() + timeout;
        while self.handle.client_count() == 0 {
            if Instant::now() >= until || interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        true
    }

    /// Streams every channel of `run`, paced to real time; stops early with
    /// [`LogError::Interrupted`] when `interrupt` is raised.
    pub fn play(&self, run: &Run, interrupt: Option<&AtomicBool>) -> Result<(), LogError> {
        let mut sink = LiveSink {
            context: self.context.clone(),
            addr: self.url(),
            channels: vec![],
            started: Instant::now(),
            last_repeat: 0,
            interrupt,
        };
        record(run, &mut sink, interrupt)?;
        // Let the server's queues drain to the viewers before it stops.
        std::thread::sleep(Duration::from_millis(500));
        Ok(())
    }

    /// Stops the server.
    pub fn stop(self) {
        self.handle.stop().wait_blocking();
    }
}

struct LiveChannel {
    raw: Arc<RawChannel>,
    latched: bool,
    last: Option<Vec<u8>>,
}

/// Publishes what the recorders write, each message at its time.
struct LiveSink<'a> {
    context: Arc<Context>,
    addr: String,
    channels: Vec<LiveChannel>,
    started: Instant,
    last_repeat: u64,
    interrupt: Option<&'a AtomicBool>,
}

impl LiveSink<'_> {
    /// Sleeps until `log_time` after the start, waking up to check `interrupt`.
    fn pace(&self, log_time: u64) -> Result<(), LogError> {
        let due = self.started + Duration::from_nanos(log_time);
        loop {
            if self.interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
                return Err(LogError::Interrupted);
            }
            let now = Instant::now();
            if now >= due {
                return Ok(());
            }
            std::thread::sleep((due - now).min(Duration::from_millis(50)));
        }
    }
}

impl Sink for LiveSink<'_> {
    fn channel(&mut self, spec: &ChannelSpec) -> Result<ChannelId, LogError> {
        let raw = ChannelBuilder::new(&spec.topic)
            .context(&self.context)
            .message_encoding(&spec.message_encoding)
            .schema(Schema::new(
                &spec.schema_name,
                &spec.schema_encoding,
                spec.schema.clone(),
            ))
            .build_raw()
            .map_err(|e| LogError::Live {
                addr: self.addr.clone(),
                message: format!("channel {}: {e}", spec.topic),
            })?;
        let id = u16::try_from(self.channels.len()).map_err(|_| LogError::Live {
            addr: self.addr.clone(),
            message: "more than 65536 channels".into(),
        })?;
        self.channels.push(LiveChannel {
            raw,
            latched: spec.latched,
            last: None,
        });
        Ok(ChannelId::new(id))
    }

    fn write(&mut self, channel: ChannelId, log_time: u64, data: &[u8]) -> Result<(), LogError> {
        self.pace(log_time)?;
        if log_time >= self.last_repeat + REPEAT_NS {
            self.last_repeat = log_time;
            for c in &self.channels {
                if let Some(last) = &c.last {
                    c.raw
                        .log_with_meta(last, PartialMetadata::with_log_time(log_time));
                }
            }
        }
        let Some(c) = self.channels.get_mut(usize::from(channel.index())) else {
            return Ok(());
        };
        c.raw
            .log_with_meta(data, PartialMetadata::with_log_time(log_time));
        if c.latched {
            c.last = Some(data.to_vec());
        }
        Ok(())
    }
}
