//! The state one search carries through its horizons ([`Search`]), and the
//! steps its stages share: the whole team's program ([`solve_team`]), the
//! plan in samples ([`build_plan`]) and its independent re-check
//! ([`verified`]).
//!
//! This is the leaf the other stages build on, so that none of them needs
//! another's file for these: learning (`learn.rs`), a lone robot's proposals
//! (`lone.rs`), a team's (`team.rs`), the separation repair (`repair.rs`)
//! and the horizon loop (`horizon.rs`) all work on one [`Search`].

use super::analogy::Analogies;
use super::convex::{self, ConvexStats, Guard, LpOutcome};
use super::encode::Encoding;
use super::{HorizonProgress, Learnt, Outcome, PlanError, PlanOptions, Solved, Stats};
use crate::plan::{verify, Plan, RobotPlan};
use crate::world::World;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// The state of one search that its stages touch.
pub(super) struct Search<'w, 'o> {
    pub(super) world: &'w World,
    pub(super) options: &'o PlanOptions,
    pub(super) enc: Encoding<'w>,
    pub(super) stats: Stats,
    pub(super) convex: ConvexStats,
    /// Whether a proposal was blocked without a confirmed certificate; then
    /// "unsat" is not a proof and is reported as unknown.
    pub(super) incomplete: bool,
    pub(super) learnt: Vec<Learnt>,
    pub(super) fraction_sum: f64,
    pub(super) size_sum: usize,
    /// One robot's recent certificates (in a team, its lasso's ends),
    /// whose variants are tried before its proposals (or its part of a
    /// team's) are solved.
    pub(super) analogies: Analogies,
    /// Time in the SAT solver so far.
    pub(super) sat_time: Duration,
    /// When the search started: the progress records count from here.
    start: Instant,
    /// When the time budget started ([`PlanOptions::budget_start`]).
    budget_start: Instant,
    /// The wall-clock budget.
    timeout: Duration,
}

impl<'w, 'o> Search<'w, 'o> {
    /// A search of `world` with nothing learnt yet; its clock starts now.
    pub(super) fn new(world: &'w World, options: &'o PlanOptions) -> Self {
        let start = Instant::now();
        let timeout = options
            .timeout
            .unwrap_or_else(|| Duration::from_secs_f64(world.planner.timeout_s));
        let mut search = Search {
            world,
            options,
            enc: Encoding::new(world),
            stats: Stats {
                dwell: world.planner.dwell,
                ..Stats::default()
            },
            convex: ConvexStats::default(),
            incomplete: false,
            learnt: vec![],
            fraction_sum: 0.0,
            size_sum: 0,
            analogies: Analogies::default(),
            sat_time: Duration::ZERO,
            start,
            budget_start: options.budget_start.unwrap_or(start),
            timeout,
        };
        if options.no_symmetry {
            search.enc.forget_symmetries();
        }
        search
    }

    /// Why the search must stop now (an interrupt, or the time budget ran
    /// out), if it must.
    pub(super) fn stopped(&self) -> Option<String> {
        if self
            .options
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            return Some(format!("interrupted at horizon {}", self.stats.horizon));
        }
        if self.budget_start.elapsed() >= self.timeout {
            return Some(format!(
                "time budget of {:.1} s ran out at horizon {}",
                self.timeout.as_secs_f64(),
                self.stats.horizon
            ));
        }
        None
    }

    /// When the time budget runs out.
    pub(super) fn deadline(&self) -> Instant {
        self.budget_start + self.timeout
    }

    /// Appends the progress record of horizon `l`, counting what happened since the previous record.
    pub(super) fn record_horizon(&mut self, l: usize, ended: &'static str) {
        let stats = &mut self.stats;
        let (iterations, certificates) = stats
            .progress
            .iter()
            .fold((0, 0), |(i, c), p| (i + p.iterations, c + p.certificates));
        stats.progress.push(HorizonProgress {
            horizon: l,
            iterations: stats.iterations - iterations,
            certificates: stats.certificates - certificates,
            elapsed_seconds: self.start.elapsed().as_secs_f64(),
            ended,
        });
    }

    /// The answer with its statistics, once the horizon loop ended with
    /// `outcome`: an unsat answer becomes unknown when a proposal was
    /// blocked without a confirmed certificate.
    pub(super) fn finish(mut self, mut outcome: Outcome) -> Solved {
        if matches!(outcome, Outcome::Unsat) && self.stats.horizon > 0 {
            let last = self.stats.horizon;
            self.record_horizon(last, "no region plan");
        }
        let Search {
            enc,
            mut stats,
            convex,
            incomplete,
            learnt,
            fraction_sum,
            size_sum,
            sat_time,
            start,
            ..
        } = self;
        if matches!(outcome, Outcome::Unsat) && incomplete {
            outcome = Outcome::Unknown {
                reason: "numerical trouble in the convex solver: some proposals were blocked without a confirmed certificate"
                    .into(),
            };
        }
        if stats.certificates > 0 {
            stats.mean_certificate_fraction = fraction_sum / stats.certificates as f64;
            stats.mean_certificate_size = size_sum as f64 / stats.certificates as f64;
        }
        let size = enc.size();
        stats.boolean_variables = size.variables;
        stats.clauses = size.clauses;
        stats.sat_seconds = sat_time.as_secs_f64();
        stats.convex_seconds = convex.time.as_secs_f64();
        stats.final_lp_seconds = convex.final_lp_time.as_secs_f64();
        stats.lp_solves = convex.solves;
        stats.programs_by_purpose.clone_from(&convex.by_purpose);
        stats.total_seconds = start.elapsed().as_secs_f64();
        Solved {
            outcome,
            stats,
            learnt,
        }
    }
}

/// The whole team's program with the effort objective: the plan's own LP.
/// Its feasibility is decided first, without the objective: the blocks the
/// recent solutions satisfy are not solved and the |u| variables are not
/// there, and every proposal but the last is infeasible. The answer and the
/// search are the same, for one more LP per plan.
pub(super) fn solve_team(
    world: &World,
    l: usize,
    guards: &[Guard],
    convex: &mut ConvexStats,
) -> LpOutcome {
    let all: Vec<usize> = (0..world.robots.len()).collect();
    let mut query = convex::Query {
        horizon: l,
        robots: &all,
        guards,
        objective: false,
        free_start: false,
    };
    // Numerical trouble in the feasibility program is no answer: the
    // objective's program decides then.
    if let infeasible @ LpOutcome::Infeasible { .. } = convex::solve(world, &query, convex) {
        return infeasible;
    }
    query.objective = true;
    convex::solve(world, &query, convex)
}

/// Real variables of the plan's convex program over `l` samples: states,
/// inputs and their |u| bounds.
pub(super) fn real_variables(world: &World, l: usize) -> usize {
    world
        .robots
        .iter()
        .map(|r| (l + 1) * r.state_dim() + 2 * l * r.input_dim())
        .sum()
}

/// The plan in samples: Boolean step t ≥ 1 covers samples (t−1)·d+1 ..= t·d,
/// so a loop to Boolean step k starts again at sample (k−1)·d+1.
pub(super) fn build_plan(
    world: &World,
    loop_start: Option<usize>,
    traj: convex::Trajectory,
    step_cells: Vec<Vec<usize>>,
) -> Plan {
    let d = world.planner.dwell;
    let horizon = traj.inputs.first().map_or(0, Vec::len);
    let cells: Vec<Vec<usize>> = step_cells
        .iter()
        .map(|c| (0..=horizon).map(|s| c[s.div_ceil(d)]).collect())
        .collect();
    let loop_start = loop_start.map(|k| (k - 1) * d + 1);
    let robots = world
        .robots
        .iter()
        .enumerate()
        .map(|(i, robot)| {
            let states = traj.states[i].clone();
            let positions: Vec<[f64; 2]> = states.iter().map(|x| robot.position(x)).collect();
            let labels = cells[i]
                .iter()
                .map(|&c| {
                    world.cells[c]
                        .labels
                        .iter()
                        .map(|&r| world.regions[r].name.clone())
                        .collect()
                })
                .collect();
            RobotPlan {
                name: robot.name.clone(),
                states,
                inputs: traj.inputs[i].clone(),
                positions,
                cells: cells[i].clone(),
                labels,
            }
        })
        .collect();
    Plan {
        horizon,
        loop_start,
        dt: world.robots.first().map_or(0.0, |r| r.dt),
        robots,
    }
}

/// `plan`, found at horizon `l`, when it passes the independent re-check
/// ([`verify`]); a plan that fails it is a bug in the search.
pub(super) fn verified(world: &World, l: usize, plan: Plan) -> Result<Plan, PlanError> {
    if let Err(problems) = verify(world, &plan) {
        return Err(PlanError::Internal(format!(
            "the plan at horizon {l} failed the independent re-check: {}",
            problems.join("; ")
        )));
    }
    Ok(plan)
}
