//! One benchmark row: run the planner R times on a world, re-check every
//! plan, keep the median run; and the row's text, JSON and CSV forms.

use super::tables::Paper;
use smcplan::{LoopEnd, Outcome, PlanOptions, Stats, World};
use std::fmt::Write;

/// A row's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// A plan, and it passed [`smcplan::plan::verify`].
    Sat,
    /// No plan up to the world's horizon limit.
    Unsat,
    /// The search stopped first (the time budget, Ctrl-C, numerical trouble).
    Unknown,
    /// The planner reported an internal error or its plan failed the re-check:
    /// a failure, not a time.
    Failed,
}

impl Status {
    fn as_str(self) -> &'static str {
        match self {
            Status::Sat => "sat",
            Status::Unsat => "unsat",
            Status::Unknown => "unknown",
            Status::Failed => "failed",
        }
    }
}

/// One line of the benchmark; the JSON form is documented in
/// docs/benchmarks.md ("Columns"), and every field is always present (null
/// where it does not apply).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    /// `table1/fig1-reach-avoid/k=3`, or a world file's name.
    pub instance: String,
    /// The paper's table (1–3), or null for a world file.
    pub table: Option<u8>,
    /// `sat`, `unsat`, `unknown` or `failed`.
    pub status: Status,
    /// Whether the plan passed `smcplan::plan::verify` (every run's plan is
    /// checked); null when there is no plan.
    pub recheck: Option<bool>,
    /// Why the row is unknown or failed; null otherwise.
    pub message: Option<String>,
    /// Samples L of the plan (Boolean steps × dwell), or of the last horizon tried.
    pub horizon: usize,
    /// Loop start k in samples; null for a plan without a loop or no plan.
    pub loop_start: Option<usize>,
    /// Samples per Boolean step.
    pub dwell: usize,
    /// Which lassos a plan could be: "any" loop start or only the "last" step
    /// ([`smcplan::LoopEnd`]).
    #[serde(rename = "loop")]
    pub loop_end: &'static str,
    /// Robot orders run (`--orders`: the world's own, then shuffles).
    pub orders: usize,
    /// Runs made, over all orders (fewer than orders × `--repeat` when a run
    /// did not answer sat: that order's repeats stop there).
    pub runs: usize,
    /// Wall-clock seconds of the median run; null for a failed row.
    pub total_seconds: Option<f64>,
    /// Every run's wall-clock seconds, in the order run.
    pub run_seconds: Vec<f64>,
    /// Seconds in the SAT solver (median run).
    pub sat_seconds: f64,
    /// Seconds in convex programs (median run).
    pub convex_seconds: f64,
    /// Seconds of the final convex program alone (median run).
    pub final_lp_seconds: f64,
    /// `total_seconds / final_lp_seconds`: how far from a perfect SAT oracle.
    pub ratio_total_final_lp: Option<f64>,
    /// SMC iterations: SAT proposals checked by a convex program.
    pub iterations: usize,
    /// Certificates learnt (blocking clauses).
    pub certificates: usize,
    /// Of those, blocked at every time shift.
    pub shift_invariant_certificates: usize,
    /// Mean guard literals per certificate.
    pub mean_certificate_size: f64,
    /// Mean certificate size as a fraction of its proposal's true guard literals.
    pub mean_certificate_fraction: f64,
    /// One-literal earliest-arrival cuts.
    pub reachability_cuts: usize,
    /// Convex programs solved.
    pub lp_solves: usize,
    /// Variables of the SAT instance at the end.
    pub boolean_variables: usize,
    /// Clauses of the SAT instance at the end.
    pub clauses: usize,
    /// Real variables of the final convex program (0 unless sat).
    pub real_variables: usize,
    /// The paper's reported time in seconds; null if it timed out or has no such row.
    pub paper_seconds: Option<f64>,
    /// Whether the paper reports a timeout for this row.
    pub paper_timeout: bool,
    /// `paper_seconds / total_seconds`, for a sat row with a paper time.
    pub speedup_vs_paper: Option<f64>,
}

impl Row {
    /// Sat, re-checked.
    pub fn solved(&self) -> bool {
        self.status == Status::Sat && self.recheck == Some(true)
    }
}

/// What one run gave.
struct Run {
    status: Status,
    recheck: Option<bool>,
    message: Option<String>,
    horizon: usize,
    loop_start: Option<usize>,
    stats: Stats,
}

/// Plans once and re-checks the plan independently of the planner's own check.
fn run_once(world: &World, options: &PlanOptions) -> Run {
    let solved = match smcplan::plan(world, options) {
        Ok(s) => s,
        Err(e) => {
            return Run {
                status: Status::Failed,
                recheck: None,
                message: Some(e.to_string()),
                horizon: 0,
                loop_start: None,
                stats: Stats::default(),
            }
        }
    };
    let s = solved.stats;
    let searched = s.horizon * s.dwell;
    match solved.outcome {
        Outcome::Sat(plan) => {
            let check = smcplan::plan::verify(world, &plan);
            Run {
                status: if check.is_ok() {
                    Status::Sat
                } else {
                    Status::Failed
                },
                recheck: Some(check.is_ok()),
                message: check
                    .err()
                    .map(|problems| format!("plan failed the re-check: {}", problems.join("; "))),
                horizon: plan.horizon,
                loop_start: plan.loop_start,
                stats: s,
            }
        }
        Outcome::Unsat => Run {
            status: Status::Unsat,
            recheck: None,
            message: None,
            horizon: searched,
            loop_start: None,
            stats: s,
        },
        Outcome::Unknown { reason } => Run {
            status: Status::Unknown,
            recheck: None,
            message: Some(reason),
            horizon: searched,
            loop_start: None,
            stats: s,
        },
    }
}

/// Runs the planner up to `repeat` times (at least once) on each of
/// `worlds` (one problem in several robot orders) and makes the row of the
/// median run by total time (the upper median for an even count), a run
/// that did not answer sat counting as slower than every sat one. An
/// order's repeats stop at its first run that is not sat; a failure (a plan
/// that fails the re-check, a planner error) stops all and fails the row.
/// `on_run(r)` is called before run r (from 1, over all orders).
pub fn measure(
    instance: &str,
    table: Option<u8>,
    paper: Paper,
    worlds: &[World],
    options: &PlanOptions,
    repeat: usize,
    mut on_run: impl FnMut(usize),
) -> Row {
    let mut runs: Vec<Run> = vec![];
    'orders: for world in worlds {
        for _ in 1..=repeat.max(1) {
            on_run(runs.len() + 1);
            let run = run_once(world, options);
            let status = run.status;
            runs.push(run);
            match status {
                Status::Sat => {}
                Status::Failed => break 'orders,
                _ => break,
            }
        }
    }
    let run_seconds: Vec<f64> = runs.iter().map(|r| r.stats.total_seconds).collect();
    let n = runs.len();
    let median = if let Some(f) = runs.iter().position(|r| r.status == Status::Failed) {
        f
    } else {
        let rank = |r: &Run| (r.status != Status::Sat, r.stats.total_seconds);
        runs.sort_by(|a, b| {
            let (a, b) = (rank(a), rank(b));
            a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
        });
        n / 2
    };
    let run = &runs[median];
    let s = &run.stats;
    let total = (run.status != Status::Failed).then_some(s.total_seconds);
    Row {
        instance: instance.to_string(),
        table,
        status: run.status,
        recheck: run.recheck,
        message: run.message.clone(),
        horizon: run.horizon,
        loop_start: run.loop_start,
        dwell: worlds.first().map_or(1, |w| w.planner.dwell),
        loop_end: worlds
            .first()
            .map_or(LoopEnd::Any, |w| w.planner.loop_end)
            .name(),
        orders: worlds.len(),
        runs: n,
        total_seconds: total,
        run_seconds,
        sat_seconds: s.sat_seconds,
        convex_seconds: s.convex_seconds,
        final_lp_seconds: s.final_lp_seconds,
        ratio_total_final_lp: (s.final_lp_seconds > 0.0)
            .then(|| s.total_seconds / s.final_lp_seconds),
        iterations: s.iterations,
        certificates: s.certificates,
        shift_invariant_certificates: s.shift_invariant_certificates,
        mean_certificate_size: s.mean_certificate_size,
        mean_certificate_fraction: s.mean_certificate_fraction,
        reachability_cuts: s.reachability_cuts,
        lp_solves: s.lp_solves,
        boolean_variables: s.boolean_variables,
        clauses: s.clauses,
        real_variables: s.real_variables,
        paper_seconds: paper.seconds(),
        paper_timeout: paper == Paper::Timeout,
        speedup_vs_paper: match (run.status, total, paper.seconds()) {
            (Status::Sat, Some(t), Some(p)) if t > 0.0 => Some(p / t),
            _ => None,
        },
    }
}

/// The text table's header line.
pub fn text_header() -> String {
    format!(
        "{:<28} {:>7} {:>2} {:>4} {:>4} {:>9} {:>8} {:>8} {:>5} {:>5} {:>6} {:>10} {:>6} {:>6} {:>6} {:>9} {:>7}",
        "instance",
        "status",
        "d",
        "L",
        "k",
        "total[s]",
        "SAT[s]",
        "LP[s]",
        "iter",
        "certs",
        "size%",
        "finalLP[s]",
        "ratio",
        "bools",
        "reals",
        "paper[s]",
        "speedup"
    )
}

/// The row as a line of the text table.
pub fn text_line(row: &Row) -> String {
    let dash = || "-".to_string();
    let mut line = format!(
        "{:<28} {:>7} {:>2} {:>4} {:>4} {:>9} {:>8.3} {:>8.3} {:>5} {:>5} {:>6.1} {:>10.4} {:>6} {:>6} {:>6} {:>9} {:>7}",
        row.instance,
        row.status.as_str(),
        row.dwell,
        row.horizon,
        row.loop_start.map_or_else(dash, |k| k.to_string()),
        row.total_seconds.map_or_else(dash, |t| format!("{t:.3}")),
        row.sat_seconds,
        row.convex_seconds,
        row.iterations,
        row.certificates,
        100.0 * row.mean_certificate_fraction,
        row.final_lp_seconds,
        row.ratio_total_final_lp.map_or_else(dash, |r| format!("{r:.0}")),
        row.boolean_variables,
        row.real_variables,
        match (row.paper_seconds, row.paper_timeout) {
            (Some(p), _) => format!("{p:.3}"),
            (None, true) => "timeout".into(),
            (None, false) => dash(),
        },
        row.speedup_vs_paper.map_or_else(dash, |x| format!("{x:.1}x"))
    );
    if let Some(m) = &row.message {
        // Writing to a String cannot fail.
        let _ = write!(line, "  ({m})");
    }
    line
}

/// The CSV columns, in order: the JSON fields less `run_seconds`, which is
/// written as one `;`-separated field.
const CSV_COLUMNS: &[&str] = &[
    "instance",
    "table",
    "status",
    "recheck",
    "message",
    "horizon",
    "loop_start",
    "dwell",
    "loop",
    "orders",
    "runs",
    "total_seconds",
    "run_seconds",
    "sat_seconds",
    "convex_seconds",
    "final_lp_seconds",
    "ratio_total_final_lp",
    "iterations",
    "certificates",
    "shift_invariant_certificates",
    "mean_certificate_size",
    "mean_certificate_fraction",
    "reachability_cuts",
    "lp_solves",
    "boolean_variables",
    "clauses",
    "real_variables",
    "paper_seconds",
    "paper_timeout",
    "speedup_vs_paper",
];

/// The CSV header line (with its newline).
pub fn csv_header() -> String {
    format!("{}\n", CSV_COLUMNS.join(","))
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The row as a CSV line (with its newline), fields in [`csv_header`]'s order;
/// a null is an empty field.
pub fn csv_line(row: &Row) -> String {
    let opt = |v: Option<String>| v.unwrap_or_default();
    let runs: Vec<String> = row.run_seconds.iter().map(|t| t.to_string()).collect();
    let fields = [
        row.instance.clone(),
        opt(row.table.map(|t| t.to_string())),
        row.status.as_str().to_string(),
        opt(row.recheck.map(|b| b.to_string())),
        opt(row.message.clone()),
        row.horizon.to_string(),
        opt(row.loop_start.map(|k| k.to_string())),
        row.dwell.to_string(),
        row.loop_end.to_string(),
        row.orders.to_string(),
        row.runs.to_string(),
        opt(row.total_seconds.map(|t| t.to_string())),
        runs.join(";"),
        row.sat_seconds.to_string(),
        row.convex_seconds.to_string(),
        row.final_lp_seconds.to_string(),
        opt(row.ratio_total_final_lp.map(|r| r.to_string())),
        row.iterations.to_string(),
        row.certificates.to_string(),
        row.shift_invariant_certificates.to_string(),
        row.mean_certificate_size.to_string(),
        row.mean_certificate_fraction.to_string(),
        row.reachability_cuts.to_string(),
        row.lp_solves.to_string(),
        row.boolean_variables.to_string(),
        row.clauses.to_string(),
        row.real_variables.to_string(),
        opt(row.paper_seconds.map(|p| p.to_string())),
        row.paper_timeout.to_string(),
        opt(row.speedup_vs_paper.map(|x| x.to_string())),
    ];
    let fields: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
    format!("{}\n", fields.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The README's strip: one robot, one integrator, three unit squares.
    const STRIP: &str = r#"
[workspace]
bounds = [0, 3, 0, 1]

[[region]]
name = "a"
box = [0, 1, 0, 1]

[[region]]
name = "b"
box = [1, 2, 0, 1]

[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0

[mission]
epsilon = 0.2
formula = "F (r1 in b)"
"#;

    fn row() -> Row {
        let world = World::from_toml_str(STRIP, "strip", "strip").expect("the strip loads");
        let options = PlanOptions::default();
        measure("t", Some(3), Paper::Timeout, &[world], &options, 1, |_| {})
    }

    #[test]
    fn csv_columns_are_the_json_fields() {
        let row = row();
        assert_eq!(row.status, Status::Sat);
        let json = serde_json::to_value(&row).expect("a row serialises");
        let keys: Vec<&String> = json.as_object().expect("an object").keys().collect();
        let mut columns: Vec<&str> = CSV_COLUMNS.to_vec();
        columns.sort_unstable();
        let mut keys: Vec<&str> = keys.iter().map(|k| k.as_str()).collect();
        keys.sort_unstable();
        assert_eq!(columns, keys);
        let line = csv_line(&row);
        assert_eq!(line.split(',').count(), CSV_COLUMNS.len(), "{line}");
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(csv_field("plain"), "plain");
    }
}
