//! What a run's log holds, in one place: the embedded world, plan, options
//! and verdict, and the channel groups ([`Recorder`]s) listed by
//! [`recorders`]. A new group of channels is one more `Recorder` in that
//! list; [`record`] plays every group into a [`Sink`] (the file, or the live
//! view), frame by frame in time order.

use super::writer::{ChannelId, ChannelSpec, LogWriter, Sink};
use super::{
    events, log_time, plot, scene, LogError, Recorder, Run, FORMAT_VERSION, PLAN_ATTACHMENT,
    RUN_METADATA, STATE_SCHEMA_NAME, VERDICT_METADATA, WORLD_ATTACHMENT,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The channel groups every run log has: the robot states, the Foxglove
/// scene and transforms ([`scene`]), the `/log` messages ([`events`]) and
/// the plot channels ([`plot`]).
pub fn recorders() -> Vec<Box<dyn Recorder>> {
    vec![
        Box::new(RobotStates::default()),
        Box::new(scene::SceneRecorder::default()),
        Box::new(events::Events::default()),
        Box::new(plot::Plots::default()),
    ]
}

/// Plays every channel group of `run` into `out`, frame by frame; stops with
/// [`LogError::Interrupted`] when `interrupt` is raised.
pub fn record(
    run: &Run,
    out: &mut dyn Sink,
    interrupt: Option<&AtomicBool>,
) -> Result<(), LogError> {
    let mut groups = recorders();
    for g in &mut groups {
        g.start(out, run)?;
    }
    for f in 0..run.frames() {
        if interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
            return Err(LogError::Interrupted);
        }
        for g in &mut groups {
            g.frame(out, run, f)?;
        }
    }
    Ok(())
}

/// The topic of a robot's executed states.
pub fn state_topic(robot: &str) -> String {
    format!("/robots/{robot}/state")
}

/// The JSON Schema of the messages on [`state_topic`]: a
/// [`crate::sim::Frame`].
pub fn state_schema() -> serde_json::Value {
    let numbers = |description: &str| {
        serde_json::json!({
            "type": "array",
            "items": { "type": "number" },
            "description": description
        })
    };
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": STATE_SCHEMA_NAME,
        "description": "A robot's executed state at one physics step of an smcplan run",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "simulation time (s)" },
            "state": numbers("executed state in the order of the dynamics: [x, y] or [x, y, x', y', …] (m, m/s, …)"),
            "input": numbers("input applied until the next step (the K-th derivative)"),
            "reference": {
                "type": "array", "items": { "type": "number" }, "minItems": 2, "maxItems": 2,
                "description": "the plan's reference position (m)"
            },
            "contacts": {
                "type": "array", "items": { "type": "string" },
                "description": "what the physics pushed the robot away from during the step that ended here"
            }
        },
        "required": ["t", "state", "input", "reference"]
    })
}

/// `/robots/<name>/state`: every robot's executed state at every physics step.
#[derive(Debug, Default)]
struct RobotStates {
    channels: Vec<ChannelId>,
}

impl Recorder for RobotStates {
    fn start(&mut self, out: &mut dyn Sink, run: &Run) -> Result<(), LogError> {
        let schema = serde_json::to_vec_pretty(&state_schema())
            // A JSON value always serialises.
            .expect("JSON values serialise");
        for trace in &run.execution.robots {
            let spec = ChannelSpec {
                topic: state_topic(&trace.name),
                schema_name: STATE_SCHEMA_NAME.into(),
                schema_encoding: "jsonschema".into(),
                schema: schema.clone(),
                message_encoding: "json".into(),
                latched: false,
            };
            self.channels.push(out.channel(&spec)?);
        }
        Ok(())
    }

    fn frame(&mut self, out: &mut dyn Sink, run: &Run, f: usize) -> Result<(), LogError> {
        for (trace, &channel) in run.execution.robots.iter().zip(&self.channels) {
            let frame = &trace.frames[f];
            // A frame of numbers and strings always serialises.
            let data = serde_json::to_vec(frame).expect("frames serialise");
            out.write(channel, log_time(frame.t), &data)?;
        }
        Ok(())
    }
}

/// Writes the log of `run` to `path` (replacing it), or when `path` is
/// `None` to a fresh `logs/<world>-<UTC time>.mcap`; returns the path.
/// Nothing is left under the final name unless the file is complete; when
/// `interrupt` is raised the file is abandoned with [`LogError::Interrupted`].
/// The messages are written chunk by chunk to the temporary file as they
/// are made (see [`super::writer`]).
pub fn write_run(
    run: &Run,
    path: Option<&Path>,
    interrupt: Option<&AtomicBool>,
) -> Result<PathBuf, LogError> {
    let mut log = match path {
        Some(p) => LogWriter::create(p)?,
        None => LogWriter::create_fresh(&default_path(&run.world.name))?,
    };
    log.attach(
        WORLD_ATTACHMENT,
        "application/toml",
        run.world.source.as_bytes(),
    )?;
    // Plain data always serialises.
    let plan = serde_json::to_vec_pretty(run.plan).expect("plans serialise");
    log.attach(PLAN_ATTACHMENT, "application/json", &plan)?;
    let options = serde_json::to_string(&run.execution.options).expect("options serialise");
    log.metadata(
        RUN_METADATA,
        BTreeMap::from([
            ("format".to_string(), FORMAT_VERSION.to_string()),
            ("smcplan".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("world".to_string(), run.world.name.clone()),
            ("options".to_string(), options),
        ]),
    )?;
    record(run, &mut log, interrupt)?;
    let verdict = serde_json::to_string(run.verdict).expect("verdicts serialise");
    log.metadata(
        VERDICT_METADATA,
        BTreeMap::from([
            ("satisfied".to_string(), run.verdict.satisfied().to_string()),
            (
                "robustness".to_string(),
                run.verdict.robustness.value.to_string(),
            ),
            ("verdict".to_string(), verdict),
        ]),
    )?;
    log.finish()
}

/// `logs/<world>-<YYYYmmdd-HHMMSS>.mcap` at the current UTC time.
pub fn default_path(world: &str) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    let (y, m, d) = civil_from_days(days);
    let (hh, mm, ss) = (rem / 3600, rem % 3600 / 60, rem % 60);
    PathBuf::from("logs").join(format!(
        "{world}-{y:04}{m:02}{d:02}-{hh:02}{mm:02}{ss:02}.mcap"
    ))
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (Howard
/// Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_454), (2026, 1, 1));
    }
}
