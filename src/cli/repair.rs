//! `validate --repair WORLD_OUT`: the rounds of plan repair
//! ([`smcplan::campaign::repair`]) after a campaign that failed `--require`:
//! each round plans the world again with a larger margin (and, for teams, a
//! larger ε) and runs the same campaign; the first world that passes is
//! written to WORLD_OUT, which the passing trials' `run_args` name.

use crate::common::{write_output, EXIT_BAD_INPUT, EXIT_INTERNAL};
use crate::validate::ValidateArgs;
use smcplan::campaign::repair::{self, Round};
use smcplan::campaign::{self, Summary, TrialRecord};
use smcplan::{Outcome, Plan, PlanOptions, SimOptions, World};
use std::path::{Path, PathBuf};

/// One campaign: its world, plan, records and summary.
pub type Campaign = (World, Plan, Vec<TrialRecord>, Summary);

/// What repair did: every round, and the campaign the answer reports (the
/// passing round's, else the first's).
pub struct Repaired {
    /// Round 0 (the world as given) and each repair round.
    pub rounds: Vec<Round>,
    /// The campaign to report.
    pub last: Campaign,
    /// The world file its trials replay with.
    pub world_file: PathBuf,
}

fn passes(args: &ValidateArgs, summary: &Summary) -> bool {
    args.require.is_some_and(|p| summary.interval.low >= p)
}

fn round_of(
    round: usize,
    world: &World,
    plan: &Plan,
    records: &[TrialRecord],
    summary: &Summary,
    passed: bool,
) -> Round {
    Round {
        round,
        margin: world.planner.margin,
        epsilon: world.epsilon,
        status: "sat".into(),
        horizon: Some(plan.horizon),
        rate: Some(summary.rate),
        rate_low: Some(summary.interval.low),
        rho_min: summary.robustness.as_ref().map(|r| r.min),
        tracking_q95: Some(repair::tracking_q95(records)),
        passed,
    }
}

/// Runs the repair rounds after `first`, the campaign of the world as given.
pub fn repair(
    args: &ValidateArgs,
    world_out: &Path,
    first: Campaign,
    options: &SimOptions,
    jobs: usize,
) -> Result<Repaired, u8> {
    let source = std::fs::read_to_string(&args.world).map_err(|e| {
        eprintln!(
            "error: {}: cannot read it again for repair ({e})",
            args.world.display()
        );
        EXIT_BAD_INPUT
    })?;
    let (world0, plan0, records0, summary0) = &first;
    let passed0 = passes(args, summary0);
    let mut rounds = vec![round_of(0, world0, plan0, records0, summary0, passed0)];
    if passed0 {
        return Ok(Repaired {
            rounds,
            last: first,
            world_file: args.world.clone(),
        });
    }
    let footprint = world0
        .robots
        .iter()
        .map(|r| r.footprint)
        .fold(0.0, f64::max);
    let team = world0.robots.len() > 1;
    let (mut margin, mut epsilon) = (world0.planner.margin, world0.epsilon);
    let mut tracking = repair::tracking_q95(records0);
    let interrupt = crate::common::interrupt_flag();
    for round in 1..=args.repair_rounds {
        (margin, epsilon) =
            repair::next_margins(margin, epsilon, world0.epsilon, footprint, tracking, team);
        let text = repair::with_margins(&source, margin, epsilon).map_err(|e| {
            eprintln!("error: {}: {e}", args.world.display());
            EXIT_BAD_INPUT
        })?;
        let failed = move |status: String| Round {
            round,
            margin,
            epsilon,
            status,
            horizon: None,
            rate: None,
            rate_low: None,
            rho_min: None,
            tracking_q95: None,
            passed: false,
        };
        let world = match repair::load(&text, world0) {
            Ok(w) => w,
            Err(e) => {
                // A margin the world cannot take (cells too narrow) ends repair.
                rounds.push(failed(format!("refused: {}", e.message)));
                break;
            }
        };
        // The values as the repaired file writes them.
        (margin, epsilon) = (world.planner.margin, world.epsilon);
        let plan_options = PlanOptions {
            interrupt: Some(interrupt.clone()),
            ..PlanOptions::default()
        };
        let solved = smcplan::plan(&world, &plan_options).map_err(|e| {
            eprintln!(
                "error: {} (repair round {round}): {e}",
                args.world.display()
            );
            EXIT_INTERNAL
        })?;
        let plan = match solved.outcome {
            Outcome::Sat(plan) => plan,
            Outcome::Unsat => {
                rounds.push(failed(format!(
                    "unsat up to horizon {}",
                    solved.stats.horizon
                )));
                break;
            }
            Outcome::Unknown { reason } => {
                rounds.push(failed(format!("unknown ({reason})")));
                break;
            }
        };
        let indices: Vec<usize> = (0..args.trials).collect();
        let records = campaign::run(
            &world,
            &plan,
            options,
            &indices,
            jobs,
            &|seed| args.run_args(world_out, seed),
            &|| {},
        )
        .map_err(|e| {
            eprintln!(
                "error: {} (repair round {round}): {e}",
                args.world.display()
            );
            EXIT_BAD_INPUT
        })?;
        let summary = campaign::summarize(&records);
        let passed = passes(args, &summary);
        rounds.push(round_of(round, &world, &plan, &records, &summary, passed));
        eprintln!(
            "repair round {round}: margin {margin:.4} m, ε {epsilon:.4} m: L = {}, rate {:.3} (lower bound {:.3}){}",
            plan.horizon,
            summary.rate,
            summary.interval.low,
            if passed { ": passes" } else { "" }
        );
        if passed {
            if !write_output(world_out, text.as_bytes()) {
                return Err(EXIT_BAD_INPUT);
            }
            return Ok(Repaired {
                rounds,
                last: (world, plan, records, summary),
                world_file: world_out.to_path_buf(),
            });
        }
        tracking = repair::tracking_q95(&records);
    }
    Ok(Repaired {
        rounds,
        last: first,
        world_file: args.world.clone(),
    })
}
