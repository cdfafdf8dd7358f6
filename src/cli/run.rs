//! `smcplan run` (plan or load a plan, execute it in physics, log it, judge
//! it) and `smcplan check` (judge a recorded run again from its log alone).

use crate::common::{verdict_exit, UncertaintyArgs, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_VIOLATED};
use smcplan::log::{write_run, LogError, Run};
use smcplan::render::RenderOptions;
use smcplan::report::PlanReport;
use smcplan::{LoopEnd, Outcome, Plan, PlanOptions, SimError, SimOptions, Stats, World};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Arguments of `smcplan run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The world file (TOML; the format is in docs/world-format.md).
    world: PathBuf,
    /// Execute this plan (the JSON of `smcplan plan --json`/`--out`, or a bare
    /// plan) instead of planning; it must belong to the world and pass the
    /// independent re-check.
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// Write the log here instead of `logs/<world>-<UTC time>.mcap`.
    #[arg(long, value_name = "FILE")]
    log: Option<PathBuf>,
    /// Extra passes of the plan's loop after the prefix.
    #[arg(long, value_name = "N", default_value_t = 1)]
    loops: usize,
    /// Feed-forward only: no feedback on the tracking error.
    #[arg(long)]
    open_loop: bool,
    /// The uncertainty model (all off by default).
    #[command(flatten)]
    uncertainty: UncertaintyArgs,
    /// Seed of the disturbance forces and of every draw of the uncertainty model.
    #[arg(long, value_name = "S", default_value_t = 0)]
    seed: u64,
    /// Each robot's mass, gain and start offset as JSON (the `draws` of a
    /// `validate` record), instead of drawn from the seed.
    #[arg(long, value_name = "JSON")]
    draws: Option<String>,
    /// Physics rate in Hz (the step is dt / ⌈dt · rate⌉).
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    rate: f64,
    /// Also draw the run's figure (as `smcplan render` does) next to the log:
    /// the same path with `.svg`.
    #[arg(long)]
    svg: bool,
    /// Print one JSON object (the verdict and the log's path) instead of text.
    #[arg(long)]
    json: bool,
    /// After writing the log, serve the run over the Foxglove WebSocket
    /// protocol, paced to real time (needs a build with `--features live`).
    #[arg(long)]
    live: bool,
    /// Where `--live` listens (HOST:PORT; port 0 picks a free one).
    #[arg(long, value_name = "HOST:PORT", default_value = "127.0.0.1:8765")]
    live_addr: String,
    /// How long `--live` waits for a viewer to connect before it plays anyway.
    #[arg(long, value_name = "SECONDS", default_value_t = 30.0)]
    live_wait: f64,
}

/// Reads `--plan`: a `PlanReport` (status sat) or a bare plan.
pub fn read_plan(path: &Path) -> Result<Plan, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read the plan ({e})", path.display()))?;
    if let Ok(report) = serde_json::from_str::<PlanReport>(&text) {
        return report.plan().ok_or_else(|| {
            format!(
                "{}: the plan file says `{}`, not `sat`: there is no plan in it",
                path.display(),
                report.status
            )
        });
    }
    serde_json::from_str::<Plan>(&text).map_err(|e| {
        format!(
            "{}: not a plan (neither the JSON of `smcplan plan --json` nor a bare plan): {e}",
            path.display()
        )
    })
}

/// The plan to execute: read from `--plan` and re-checked against the
/// world, or planned; `Err` is the exit code, with the reason printed.
pub fn obtain_plan(
    world: &World,
    world_path: &Path,
    plan_path: Option<&Path>,
    interrupt: &Arc<AtomicBool>,
) -> Result<(Plan, Option<Stats>), u8> {
    match plan_path {
        Some(path) => {
            let plan = match read_plan(path) {
                Ok(p) => p,
                Err(m) => {
                    eprintln!("error: {m}");
                    return Err(EXIT_BAD_INPUT);
                }
            };
            if let Err(e) = smcplan::sim::check_plan(world, &plan) {
                eprintln!("error: {}: {e}", path.display());
                return Err(EXIT_BAD_INPUT);
            }
            if let Err(problems) = smcplan::plan::verify(world, &plan) {
                eprintln!(
                    "error: {}: the plan fails the independent re-check against {}:",
                    path.display(),
                    world_path.display()
                );
                for p in problems {
                    eprintln!("  {p}");
                }
                return Err(EXIT_BAD_INPUT);
            }
            Ok((plan, None))
        }
        None => {
            let plan_options = PlanOptions {
                interrupt: Some(interrupt.clone()),
                ..PlanOptions::default()
            };
            let solved = match smcplan::plan(world, &plan_options) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {}: {e}", world_path.display());
                    return Err(EXIT_INTERNAL);
                }
            };
            match solved.outcome {
                Outcome::Sat(plan) => Ok((plan, Some(solved.stats))),
                Outcome::Unsat => {
                    eprintln!(
                        "{}: unsat: no plan up to horizon {}; nothing to run",
                        world.name, solved.stats.horizon
                    );
                    if world.planner.loop_end == LoopEnd::LastStep {
                        eprintln!("  (planner.loop = \"last\": only plans that end at rest were searched; a mission that needs perpetual motion has none)");
                    }
                    Err(EXIT_VIOLATED)
                }
                Outcome::Unknown { reason } => {
                    eprintln!("{}: unknown ({reason}); nothing to run", world.name);
                    Err(EXIT_VIOLATED)
                }
            }
        }
    }
}

/// `smcplan run`.
pub fn run(args: &RunArgs) -> u8 {
    let world = match crate::common::open_world(&args.world) {
        Ok(w) => w,
        Err(code) => return code,
    };
    let interrupt = crate::common::interrupt_flag();
    let draws = match args.draws.as_deref().map(serde_json::from_str) {
        None => None,
        Some(Ok(d)) => Some(d),
        Some(Err(e)) => {
            eprintln!(
                "error: --draws: not a list of draws ({e}); give the `draws` of a `smcplan validate` record"
            );
            return EXIT_BAD_INPUT;
        }
    };
    let options = args.uncertainty.apply(SimOptions {
        draws,
        rate: args.rate,
        loops: args.loops,
        open_loop: args.open_loop,
        seed: args.seed,
        interrupt: Some(interrupt.clone()),
        ..SimOptions::default()
    });
    if let Err(e) = options.validate() {
        eprintln!("error: {e}");
        return EXIT_BAD_INPUT;
    }
    if args.live && !cfg!(feature = "live") {
        eprintln!(
            "error: --live needs the Foxglove WebSocket server, which this build leaves out; \
             rebuild with `cargo build --release --features live` (or `cargo run --release --features live -- run … --live`)"
        );
        return EXIT_BAD_INPUT;
    }
    if !(args.live_wait.is_finite() && args.live_wait >= 0.0) {
        eprintln!("error: --live-wait must be a number of seconds ≥ 0");
        return EXIT_BAD_INPUT;
    }
    let (plan, stats) = match obtain_plan(&world, &args.world, args.plan.as_deref(), &interrupt) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let execution = match smcplan::execute(&world, &plan, &options) {
        Ok(x) => x,
        Err(SimError::Interrupted) => {
            eprintln!("interrupted; no log written");
            return EXIT_VIOLATED;
        }
        Err(e) => {
            eprintln!("error: {}: {e}", args.world.display());
            return EXIT_BAD_INPUT;
        }
    };
    let verdict = smcplan::verdict(&world, &execution);
    let summary = stats.as_ref().map(smcplan::report::solver_summary);
    let run = Run {
        world: &world,
        plan: &plan,
        execution: &execution,
        verdict: &verdict,
        stats: summary.as_ref(),
    };
    let path = match write_run(&run, args.log.as_deref(), Some(&interrupt)) {
        Ok(p) => p,
        Err(LogError::Interrupted) => {
            eprintln!("interrupted; no log written");
            return EXIT_VIOLATED;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let figure = if args.svg {
        let out = path.with_extension("svg");
        match smcplan::render::render_run(&run, &RenderOptions::default(), &out) {
            Ok(f) => Some(f.output),
            Err(e) => {
                eprintln!(
                    "error: the log is written ({}), but not its figure: {e}",
                    path.display()
                );
                return EXIT_INTERNAL;
            }
        }
    } else {
        None
    };
    let speed = if execution.wall_seconds > 0.0 {
        execution.duration() / execution.wall_seconds
    } else {
        f64::INFINITY
    };
    if args.json {
        let mut out = serde_json::json!({
            "world": world.name,
            "satisfied": verdict.satisfied(),
            "robustness": verdict.robustness.value,
            "log": path.display().to_string(),
            "verdict": verdict,
            "sim_wall_seconds": execution.wall_seconds,
            "draws": execution.draws,
        });
        if let Some(f) = &figure {
            out["figure"] = serde_json::json!(f.display().to_string());
        }
        println!("{out:#}");
    } else {
        print!("{verdict}");
        println!(
            "  simulated {:.2} s in {:.3} s of wall time ({:.0}× real time)",
            execution.duration(),
            execution.wall_seconds,
            speed
        );
        println!("log: {}", path.display());
        if let Some(f) = &figure {
            println!("figure: {}", f.display());
        }
    }
    if args.live {
        if let Err(e) = live(&run, args, &interrupt) {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    }
    verdict_exit(&verdict)
}

/// `--live`: serve the run to a Foxglove viewer, paced to real time. The
/// log is already written, so Ctrl-C here only ends the stream.
#[cfg(feature = "live")]
fn live(run: &Run, args: &RunArgs, interrupt: &AtomicBool) -> Result<(), LogError> {
    use smcplan::log::live::Live;
    let server = Live::start(&args.live_addr)?;
    let url = server.url();
    eprintln!("live: serving {url} (Foxglove: Open connection → Foxglove WebSocket → {url})");
    let wait = std::time::Duration::from_secs_f64(args.live_wait);
    if !server.wait_for_client(wait, Some(interrupt))
        && !interrupt.load(std::sync::atomic::Ordering::Relaxed)
    {
        eprintln!(
            "live: no viewer connected within {} s; playing anyway",
            args.live_wait
        );
    }
    eprintln!(
        "live: playing {:.2} s of simulation in real time",
        run.execution.duration()
    );
    match server.play(run, Some(interrupt)) {
        Ok(()) => eprintln!("live: done"),
        Err(LogError::Interrupted) => eprintln!("live: stopped (the log is complete)"),
        Err(e) => return Err(e),
    }
    server.stop();
    Ok(())
}

/// Without the `live` feature `run` refuses `--live` before doing anything.
#[cfg(not(feature = "live"))]
fn live(_: &Run, _: &RunArgs, _: &AtomicBool) -> Result<(), LogError> {
    unreachable!("--live is refused up front in builds without the `live` feature")
}
