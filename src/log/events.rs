//! The `/log` channel (`foxglove.Log`): what a person reads in Foxglove's Log
//! panel beside the scene, each message at the simulation time it is about.
//!
//! At time 0: the run (world, mission), the solver's progress (one line per
//! horizon tried, with its proposals and certificates, from
//! [`super::SolverSummary`]) or, for a plan read from a file, that
//! there are no solver statistics. During the run: every change of a
//! robot's regions (INFO), every violation the checks found at the moment
//! it starts — ERROR for contact with an obstacle, the workspace boundary or
//! another robot, WARNING for a separation below ε or a state or input
//! beyond its bound — and every failing conjunct of the mission at the
//! moment that explains it (ERROR). At the end: the verdict (INFO when
//! satisfied, ERROR when not).

use super::scene::{encode, foxglove_channel, timestamp};
use super::writer::{ChannelId, Sink};
use super::LogError;
use super::{log_time, Recorder, Run};
use crate::sim::{Violated, Violation};
use foxglove::schemas::{log::Level, Log};

/// The topic of the log messages.
pub const LOG_TOPIC: &str = "/log";

/// One message of the `/log` channel before it is encoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Simulation time (ns).
    pub time: u64,
    /// Its level.
    pub level: Level,
    /// Who says it: `smcplan.solver`, `smcplan.regions`, `smcplan.check`,
    /// `smcplan.verdict`.
    pub name: &'static str,
    /// The text.
    pub message: String,
}

/// The level of a violation: contact is an error, a margin or a bound a warning.
pub fn violation_level(v: &Violation) -> Level {
    match v.what {
        Violated::Obstacle { .. } | Violated::Workspace | Violated::Overlap { .. } => Level::Error,
        Violated::Separation { .. } | Violated::StateBound { .. } | Violated::InputBound { .. } => {
            Level::Warning
        }
    }
}

/// One violation in words, for the Log panel.
fn violation_text(v: &Violation) -> String {
    let what = v.what_in_words();
    let between = if v.between_samples {
        format!(
            ", between samples {} and {}",
            v.after_sample,
            v.after_sample + 1
        )
    } else {
        String::new()
    };
    format!(
        "{}: {what} from t = {:.3} s to {:.3} s{between}; worst {:.4} at t = {:.3} s",
        v.robot, v.start, v.end, v.worst, v.worst_time
    )
}

/// Every message of a run's `/log` channel, in time order.
pub fn events(run: &Run) -> Vec<Event> {
    let mut out = vec![];
    let mut at = |time: u64, level: Level, name: &'static str, message: String| {
        out.push(Event {
            time,
            level,
            name,
            message,
        });
    };
    let world = run.world;
    at(
        0,
        Level::Info,
        "smcplan.run",
        format!(
            "smcplan {}: world `{}`, mission `{}`, {} robot(s), {} extra loop pass(es)",
            env!("CARGO_PKG_VERSION"),
            world.name,
            world.formula_text,
            world.robots.len(),
            run.execution.options.loops
        ),
    );
    match run.stats {
        Some(stats) => {
            for p in &stats.horizons {
                at(
                    0,
                    Level::Info,
                    "smcplan.solver",
                    format!(
                        "horizon {}: {} proposal(s) checked, {} certificate(s) learnt; {} ({:.2} s)",
                        p.horizon, p.iterations, p.certificates, p.ended, p.elapsed_seconds
                    ),
                );
            }
            at(
                0,
                Level::Info,
                "smcplan.solver",
                format!(
                    "plan: horizon {} (× dwell {}), {} iteration(s), {} certificate(s), {} LP solve(s), {:.2} s in all",
                    stats.horizon,
                    stats.dwell,
                    stats.iterations,
                    stats.certificates,
                    stats.lp_solves,
                    stats.total_seconds
                ),
            );
        }
        None => at(
            0,
            Level::Info,
            "smcplan.solver",
            "the plan was read from a file: no solver statistics".into(),
        ),
    }
    let safety = &run.execution.safety;
    let mut timed: Vec<Event> = vec![];
    let mut previous: Vec<Option<&Vec<String>>> = vec![None; world.robots.len()];
    for change in &safety.label_changes {
        let Some(i) = world.robot_index(&change.robot) else {
            continue;
        };
        let message = match previous[i] {
            None if change.labels.is_empty() => format!("{} starts in no region", change.robot),
            None => format!("{} starts in {}", change.robot, change.labels.join(", ")),
            Some(before) => {
                let entered: Vec<&str> = change
                    .labels
                    .iter()
                    .filter(|l| !before.contains(l))
                    .map(String::as_str)
                    .collect();
                let left: Vec<&str> = before
                    .iter()
                    .filter(|l| !change.labels.contains(l))
                    .map(String::as_str)
                    .collect();
                let mut parts = vec![];
                if !entered.is_empty() {
                    parts.push(format!("enters {}", entered.join(", ")));
                }
                if !left.is_empty() {
                    parts.push(format!("leaves {}", left.join(", ")));
                }
                format!("{} {}", change.robot, parts.join(" and "))
            }
        };
        previous[i] = Some(&change.labels);
        timed.push(Event {
            time: log_time(change.time),
            level: Level::Info,
            name: "smcplan.regions",
            message,
        });
    }
    for v in &safety.violations {
        timed.push(Event {
            time: log_time(v.start),
            level: violation_level(v),
            name: "smcplan.check",
            message: violation_text(v),
        });
    }
    let end = log_time(run.time(run.frames().saturating_sub(1)));
    for c in run.verdict.conjuncts.iter().filter(|c| !c.holds) {
        timed.push(Event {
            time: c.time.map_or(end, log_time).min(end),
            level: Level::Error,
            name: "smcplan.verdict",
            message: format!(
                "mission conjunct {} `{}` fails: {}",
                c.index,
                c.text,
                c.detail.as_deref().unwrap_or("")
            ),
        });
    }
    // Stable: at one time, region changes before violations before the mission.
    timed.sort_by_key(|e| e.time);
    out.extend(timed);
    let summary = format!("{}", run.verdict);
    out.push(Event {
        time: end,
        level: if run.verdict.satisfied() {
            Level::Info
        } else {
            Level::Error
        },
        name: "smcplan.verdict",
        message: summary.lines().next().unwrap_or("").to_string(),
    });
    out
}

/// Writes [`events`] on [`LOG_TOPIC`], each at the first physics frame at or
/// after its time.
#[derive(Debug, Default)]
pub struct Events {
    channel: Option<ChannelId>,
    pending: Vec<Event>,
    next: usize,
}

impl Recorder for Events {
    fn start(&mut self, out: &mut dyn Sink, run: &Run) -> Result<(), LogError> {
        self.channel = Some(out.channel(&foxglove_channel::<Log>(LOG_TOPIC, false))?);
        self.pending = events(run);
        self.next = 0;
        Ok(())
    }

    fn frame(&mut self, out: &mut dyn Sink, run: &Run, f: usize) -> Result<(), LogError> {
        let Some(channel) = self.channel else {
            return Ok(());
        };
        let last = f + 1 == run.frames();
        let now = log_time(run.time(f));
        while let Some(e) = self.pending.get(self.next) {
            if e.time > now && !last {
                break;
            }
            let message = Log {
                timestamp: timestamp(e.time),
                level: e.level as i32,
                message: e.message.clone(),
                name: e.name.to_string(),
                file: String::new(),
                line: 0,
            };
            out.write(channel, now, &encode(&message))?;
            self.next += 1;
        }
        Ok(())
    }
}
