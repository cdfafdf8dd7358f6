//! The `smcplan` command line: argument parsing and output only; the work is
//! in the library.

use clap::{Parser, Subcommand};
use smcplan::report::PlanReport;
use smcplan::{LoopEnd, Outcome, PlanOptions, World};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

mod bench;
mod render;
mod run;
mod test;

/// Exit code: a plan was found (or, for `bench`, every row went through).
const EXIT_OK: u8 = 0;
/// Exit code: no plan (unsat or unknown).
const EXIT_NO_PLAN: u8 = 1;
/// Exit code: bad input (world file, options).
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: an internal error (a plan failed the independent re-check).
const EXIT_INTERNAL: u8 = 3;

#[derive(Parser)]
#[command(
    name = "smcplan",
    version,
    about = "Plan collision-free trajectories for teams of robots from LTL missions, by satisfiability modulo convex programming.",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Find a plan for a world file's mission, re-check it independently and print it.
    ///
    /// Exit codes: 0 plan found, 1 no plan (unsat or unknown), 2 bad input,
    /// 3 internal error.
    Plan(PlanArgs),
    /// Time the planner on the paper's Tables I–III (generated), or on world files, in release mode.
    Bench(bench::BenchArgs),
    /// Plan (or load a plan), execute it in rigid-body physics, check every physics
    /// step, write an MCAP log and print the verdict.
    ///
    /// Exit codes: 0 the executed run satisfies the mission and every safety check,
    /// 1 it does not (or there is no plan), 2 bad input, 3 internal error.
    Run(run::RunArgs),
    /// Recompute the verdict of a recorded run from its MCAP log alone.
    ///
    /// Exit codes: 0 satisfied, 1 violated, 2 not a complete run log.
    Check(run::CheckArgs),
    /// Plan, execute and judge every world file given (a folder: every `*.toml` in it,
    /// recursively), each against its `[expect]` table; print one line per world.
    ///
    /// Exit codes: 0 every world met its expectation, 1 some world failed, 2 bad arguments.
    Test(test::TestArgs),
    /// Draw the figure of a recorded run from its MCAP log, as in the paper's Figs. 1–3:
    /// workspace, obstacles, labelled regions, and per robot the planned samples
    /// (dots) and the executed trajectory (a line). SVG or PNG, by the output's extension.
    ///
    /// Exit codes: 0 written, 2 bad input (not a complete run log, unknown
    /// extension, bad size; nothing is written), 3 internal error.
    Render(render::RenderArgs),
}

#[derive(clap::Args)]
struct PlanArgs {
    /// The world file (TOML; see the README for the format).
    world: PathBuf,
    /// Print the answer as one JSON object instead of a human summary.
    #[arg(long)]
    json: bool,
    /// Also write the JSON answer to this file (atomically; for sat, unsat and unknown alike).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Wall-clock budget in seconds (default: the world's `planner.timeout_s`).
    #[arg(long, value_name = "SECONDS")]
    timeout: Option<f64>,
    /// Largest horizon tried (default: the world's `planner.max_horizon`).
    #[arg(long, value_name = "L")]
    max_horizon: Option<usize>,
    /// Replace every integrator-chain robot's dynamics by K integrators per axis.
    #[arg(long, value_name = "K")]
    integrators: Option<usize>,
    /// Dynamics steps per plan step (default: the world's `planner.dwell`, else 1):
    /// the SAT horizon then counts cell visits; X-free missions only.
    #[arg(long, value_name = "D")]
    dwell: Option<usize>,
    /// Which lassos a plan may be (default: the world's `planner.loop`, else
    /// `any`): `any` loop start, as in the paper, or `last`: only the last plan
    /// step repeats, so the robots end at rest. `last` searches far fewer
    /// loops but can lengthen the plan, and no mission that needs perpetual
    /// motion can be met with it.
    #[arg(long = "loop", value_name = "LOOP", value_parser = loop_end_parser())]
    loop_end: Option<LoopEnd>,
    /// Solve a lone robot's every proposal with its cell at every step, instead
    /// of first relaxing the steps the mission does not need to a convex piece
    /// of free space made of the cell and some of its neighbours (the default;
    /// it often finds shorter plans).
    #[arg(long)]
    no_relax: bool,
}

fn main() -> ExitCode {
    quiet_broken_pipe();
    let cli = Cli::parse();
    match cli.command {
        Command::Plan(args) => ExitCode::from(run_plan(&args)),
        Command::Bench(args) => ExitCode::from(bench::run(&args)),
        Command::Run(args) => ExitCode::from(run::run(&args)),
        Command::Check(args) => ExitCode::from(run::check(&args)),
        Command::Test(args) => ExitCode::from(test::run(&args)),
        Command::Render(args) => ExitCode::from(render::run(&args)),
    }
}

/// Lets a closed pipe end the process quietly, as it does `cat` or `grep`:
/// Rust ignores SIGPIPE, so that `smcplan plan … | head` would otherwise
/// panic on its next line of output.
fn quiet_broken_pipe() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to the default is
    // async-signal-safe and done before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// `--loop any|last`, for `plan` and `bench`: clap lists the two names in
/// its errors, and the value arrives as a [`LoopEnd`].
pub(crate) fn loop_end_parser() -> impl clap::builder::TypedValueParser<Value = LoopEnd> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new([LoopEnd::Any.name(), LoopEnd::LastStep.name()])
        // Only those two names get through, each a `LoopEnd`'s own.
        .map(|name| LoopEnd::from_name(&name).expect("a LoopEnd's own name"))
}

/// Loads a world with the command-line overrides, or prints why not.
pub(crate) fn load_world(
    path: &Path,
    integrators: Option<usize>,
    dwell: Option<usize>,
) -> Result<World, String> {
    let mut world = World::from_file(path).map_err(|e| e.to_string())?;
    if let Some(k) = integrators {
        world = world.with_integrators(k).map_err(|e| e.to_string())?;
    }
    if let Some(d) = dwell {
        world = world.with_dwell(d).map_err(|e| e.to_string())?;
    }
    Ok(world)
}

fn run_plan(args: &PlanArgs) -> u8 {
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
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second handler cannot be installed in this process; planning still works without one.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    let options = PlanOptions {
        timeout: args.timeout.map(Duration::from_secs_f64),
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
    let report = PlanReport::new(&world, &solved);
    // Serialising plain data cannot fail.
    let json = serde_json::to_string_pretty(&report).expect("report serialises");
    if let Some(out) = &args.out {
        if let Err(e) = write_atomically(out, json.as_bytes()) {
            eprintln!("error: cannot write {}: {e}", out.display());
            return EXIT_BAD_INPUT;
        }
    }
    if args.json {
        println!("{json}");
    } else {
        print_summary(&world, &solved);
    }
    match solved.outcome {
        Outcome::Sat(_) => EXIT_OK,
        _ => EXIT_NO_PLAN,
    }
}

/// Writes `bytes` to a temporary file beside `path` and renames it into
/// place, so that readers see the old file or the whole new one.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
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
