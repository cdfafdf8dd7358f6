//! `smcplan plan`: find a plan for a world file's mission, re-check it
//! independently and print it (a summary, or JSON).

use crate::common::{
    interrupt_flag, load_world, loop_end_parser, write_output, EXIT_BAD_INPUT, EXIT_INTERNAL,
    EXIT_NO_PLAN, EXIT_OK,
};
use smcplan::report::PlanReport;
use smcplan::{LoopEnd, Outcome, PlanOptions, World};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Options of `smcplan plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// The world file (TOML; the format is in docs/world-format.md).
    pub world: PathBuf,
    /// Print the answer as one JSON object instead of a human summary.
    #[arg(long)]
    pub json: bool,
    /// Also write the JSON answer to this file (atomically; for sat, unsat and unknown alike).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Wall-clock budget in seconds (default: the world's `planner.timeout_s`).
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// Largest horizon tried (default: the world's `planner.max_horizon`).
    #[arg(long, value_name = "L")]
    pub max_horizon: Option<usize>,
    /// Replace every integrator-chain robot's dynamics by K integrators per axis.
    #[arg(long, value_name = "K")]
    pub integrators: Option<usize>,
    /// Dynamics steps per plan step (default: the world's `planner.dwell`, else 1):
    /// the SAT horizon then counts cell visits; X-free missions only.
    #[arg(long, value_name = "D")]
    pub dwell: Option<usize>,
    /// Which lassos a plan may be (default: the world's `planner.loop`, else
    /// `any`): `any` loop start, as in the paper, or `last`: only the last plan
    /// step repeats, so the robots end at rest. `last` searches far fewer
    /// loops but can lengthen the plan, and no mission that needs perpetual
    /// motion can be met with it.
    #[arg(long = "loop", value_name = "LOOP", value_parser = loop_end_parser())]
    pub loop_end: Option<LoopEnd>,
    /// Solve a lone robot's every proposal with its cell at every step, instead
    /// of first relaxing the steps the mission does not need to a convex piece
    /// of free space made of the cell and some of its neighbours (the default;
    /// it often finds shorter plans).
    #[arg(long)]
    pub no_relax: bool,
}

/// `smcplan plan`: the answer and its exit code.
pub fn run(args: &PlanArgs) -> u8 {
    let started = Instant::now();
    let world = match load_world(&args.world, args.integrators, args.dwell) {
        Ok(w) => match args.loop_end {
            Some(loop_end) => w.with_loop_end(loop_end),
            None => w,
        },
        Err(message) => {
            eprintln!("error: {message}");
            return EXIT_BAD_INPUT;
        }
    };
    if let Some(t) = args.timeout {
        if !(t.is_finite() && t > 0.0) {
            eprintln!("error: --timeout {t}: give a positive number of seconds");
            return EXIT_BAD_INPUT;
        }
    }
    if args.max_horizon == Some(0) {
        eprintln!("error: --max-horizon 0: give a horizon of at least 1");
        return EXIT_BAD_INPUT;
    }
    for w in &world.warnings {
        eprintln!("warning: {}: {w}", args.world.display());
    }
    let interrupt = interrupt_flag();
    let options = PlanOptions {
        timeout: args.timeout.map(Duration::from_secs_f64),
        budget_start: Some(started),
        max_horizon: args.max_horizon,
        interrupt: Some(interrupt),
        no_relax: args.no_relax,
        ..PlanOptions::default()
    };
    let solved = match smcplan::plan(&world, &options) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", args.world.display());
            return EXIT_INTERNAL;
        }
    };
    // The explanation's searches share what is left of the budget.
    let budget = options
        .timeout
        .unwrap_or_else(|| Duration::from_secs_f64(world.planner.timeout_s))
        .saturating_sub(started.elapsed());
    let explanation = smcplan::search::explain(&world, &solved, &options, budget);
    let report = PlanReport::new(&world, &solved).with_explanation(explanation.clone());
    // Serialising plain data cannot fail.
    let json = serde_json::to_string_pretty(&report).expect("report serialises");
    if let Some(out) = &args.out {
        if !write_output(out, json.as_bytes()) {
            return EXIT_BAD_INPUT;
        }
    }
    if args.json {
        println!("{json}");
    } else {
        print_summary(&world, &solved);
        for sentence in explanation.iter().flat_map(|e| e.sentences()) {
            println!("  {sentence}");
        }
    }
    match solved.outcome {
        Outcome::Sat(_) => EXIT_OK,
        _ => EXIT_NO_PLAN,
    }
}

fn print_summary(world: &World, solved: &smcplan::Solved) {
    let s = &solved.stats;
    match &solved.outcome {
        Outcome::Sat(plan) => {
            let k = plan
                .loop_start
                .map_or("none".to_string(), |k| k.to_string());
            let steps = if s.dwell > 1 {
                format!(" ({} plan steps × dwell {})", s.horizon, s.dwell)
            } else {
                String::new()
            };
            println!(
                "{}: sat, horizon L = {}{steps}, loop start k = {k}",
                world.name, plan.horizon
            );
        }
        Outcome::Unsat => {
            println!("{}: unsat, no plan up to horizon {}", world.name, s.horizon);
            if world.planner.loop_end == LoopEnd::LastStep {
                println!("  (only plans that end at rest were searched: a mission that needs perpetual motion has none; try --loop any)");
            }
        }
        Outcome::Unknown { reason } => println!("{}: unknown ({reason})", world.name),
    }
    println!(
        "  {} SMC iterations, {} certificates learnt (mean {:.1} literals, {:.1}% of the true guards), {} reachability cuts",
        s.iterations,
        s.certificates,
        s.mean_certificate_size,
        100.0 * s.mean_certificate_fraction,
        s.reachability_cuts
    );
    println!(
        "  time {:.3} s: SAT {:.3} s, convex {:.3} s ({} LPs; final LP {:.4} s)",
        s.total_seconds, s.sat_seconds, s.convex_seconds, s.lp_solves, s.final_lp_seconds
    );
    println!(
        "  {} Boolean variables, {} clauses, {} real variables",
        s.boolean_variables, s.clauses, s.real_variables
    );
    if let Outcome::Sat(plan) = &solved.outcome {
        for rp in &plan.robots {
            println!("  {}: {}", rp.name, describe_path(rp));
        }
    }
}

/// "c3 (p1) ×4 → c5 ×2 → …": the cell sequence with dwell counts and labels.
fn describe_path(rp: &smcplan::plan::RobotPlan) -> String {
    let mut parts: Vec<String> = vec![];
    let mut t = 0;
    while t < rp.cells.len() {
        let mut n = 1;
        while t + n < rp.cells.len() && rp.cells[t + n] == rp.cells[t] {
            n += 1;
        }
        let labels = if rp.labels[t].is_empty() {
            String::new()
        } else {
            format!(" ({})", rp.labels[t].join(","))
        };
        let dwell = if n > 1 {
            format!(" ×{n}")
        } else {
            String::new()
        };
        parts.push(format!("c{}{labels}{dwell}", rp.cells[t]));
        t += n;
    }
    let last = rp.positions.last().copied().unwrap_or([0.0, 0.0]);
    format!(
        "{}; ends at ({:.2}, {:.2})",
        parts.join(" → "),
        last[0],
        last[1]
    )
}
