//! The machine-readable answer of `smcplan plan --json` (schema documented in
//! the README), shared by the command line and by tests that read it back.

use crate::log::{HorizonSummary, SolverSummary};
use crate::plan::{Plan, RobotPlan};
use crate::search::{Explanation, Outcome, Solved, Stats};
use crate::world::World;
use serde::{Deserialize, Serialize};

/// One cell of the decomposition, as reported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellReport {
    /// Cell id (index).
    pub id: usize,
    /// Vertices, counter-clockwise.
    pub polygon: Vec<[f64; 2]>,
    /// Names of the regions containing the cell.
    pub labels: Vec<String>,
    /// Adjacent cell ids, the cell itself included.
    pub neighbours: Vec<usize>,
}

/// The whole answer: status, the plan when there is one, the cells and the statistics.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanReport {
    /// The world's name.
    pub world: String,
    /// `"sat"`, `"unsat"` or `"unknown"`.
    pub status: String,
    /// Why the answer is unknown, when it is.
    pub reason: Option<String>,
    /// Horizon of the plan in samples (or of the last one tried): Boolean steps × dwell.
    pub horizon: usize,
    /// Loop start k, or null.
    pub loop_start: Option<usize>,
    /// Seconds between steps.
    pub dt: f64,
    /// Per-robot plan, in world order (empty unless sat).
    pub robots: Vec<RobotPlan>,
    /// The cell decomposition used.
    pub cells: Vec<CellReport>,
    /// Effort figures.
    pub stats: serde_json::Value,
    /// Non-fatal findings about the world file.
    pub warnings: Vec<String>,
    /// Why there is no plan, for unsat and unknown answers (null for sat,
    /// or when not computed).
    #[serde(default)]
    pub explanation: Option<Explanation>,
}

impl PlanReport {
    /// Builds the report of a search on `world`.
    pub fn new(world: &World, solved: &Solved) -> PlanReport {
        let (status, reason, plan) = match &solved.outcome {
            Outcome::Sat(plan) => ("sat", None, Some(plan)),
            Outcome::Unsat => ("unsat", None, None),
            Outcome::Unknown { reason } => ("unknown", Some(reason.clone()), None),
        };
        PlanReport {
            world: world.name.clone(),
            status: status.into(),
            reason,
            horizon: plan.map_or(solved.stats.horizon * solved.stats.dwell, |p| p.horizon),
            loop_start: plan.and_then(|p| p.loop_start),
            dt: world.robots.first().map_or(0.0, |r| r.dt),
            robots: plan.map(|p| p.robots.clone()).unwrap_or_default(),
            cells: cells(world),
            stats: stats_json(&solved.stats),
            warnings: world.warnings.clone(),
            explanation: None,
        }
    }

    /// The report with `explanation` ([`crate::search::explain`]).
    pub fn with_explanation(mut self, explanation: Option<Explanation>) -> PlanReport {
        self.explanation = explanation;
        self
    }

    /// The plan inside a sat report.
    pub fn plan(&self) -> Option<Plan> {
        (self.status == "sat").then(|| Plan {
            horizon: self.horizon,
            loop_start: self.loop_start,
            dt: self.dt,
            robots: self.robots.clone(),
        })
    }
}

fn stats_json(stats: &Stats) -> serde_json::Value {
    // Serialising a plain struct of numbers cannot fail.
    serde_json::to_value(stats).expect("stats serialise")
}

/// The decomposition of `world` as reported.
pub fn cells(world: &World) -> Vec<CellReport> {
    world
        .cells
        .iter()
        .map(|c| CellReport {
            id: c.id,
            polygon: c.polygon.vertices.clone(),
            labels: c
                .labels
                .iter()
                .map(|&r| world.regions[r].name.clone())
                .collect(),
            neighbours: c.neighbours.clone(),
        })
        .collect()
}

/// The figures of a search that a run log replays on `/log`.
pub fn solver_summary(stats: &Stats) -> SolverSummary {
    SolverSummary {
        horizons: stats
            .progress
            .iter()
            .map(|p| HorizonSummary {
                horizon: p.horizon,
                iterations: p.iterations,
                certificates: p.certificates,
                elapsed_seconds: p.elapsed_seconds,
                ended: p.ended.to_string(),
            })
            .collect(),
        horizon: stats.horizon,
        dwell: stats.dwell,
        iterations: stats.iterations,
        certificates: stats.certificates,
        lp_solves: stats.lp_solves,
        total_seconds: stats.total_seconds,
    }
}
