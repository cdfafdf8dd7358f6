//! `smcplan bench`: time the planner on world files and print one row each.
//! A benchmark, not a test: it prints figures and asserts nothing about time.

use smcplan::{Outcome, PlanOptions};
use std::path::PathBuf;
use std::time::Duration;

/// Options of `smcplan bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// World files to time (default: every `worlds/*.toml`).
    worlds: Vec<PathBuf>,
    /// Only worlds whose name contains this text.
    #[arg(long, value_name = "NAME")]
    filter: Option<String>,
    /// Budget per world and run, in seconds.
    #[arg(long, default_value_t = 120.0, value_name = "SECONDS")]
    timeout: f64,
    /// Runs per world; the median time is reported.
    #[arg(long, default_value_t = 3, value_name = "R")]
    repeat: usize,
    /// Dynamics steps per plan step for every world (default: each world's own).
    #[arg(long, value_name = "D")]
    dwell: Option<usize>,
    /// Print the rows as JSON lines instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(serde::Serialize)]
struct Row {
    world: String,
    status: String,
    /// Samples of the plan (Boolean steps × dwell), or of the last horizon tried.
    horizon: usize,
    loop_start: Option<usize>,
    median_total_seconds: f64,
    stats: smcplan::Stats,
    recheck: bool,
}

/// Runs the benchmark; returns the exit code (1 if a row failed or a plan failed its re-check).
pub fn run(args: &BenchArgs) -> u8 {
    let mut worlds = args.worlds.clone();
    if worlds.is_empty() {
        match std::fs::read_dir("worlds") {
            Ok(dir) => {
                worlds = dir
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                    .collect();
                worlds.sort();
            }
            Err(e) => {
                eprintln!("error: cannot list worlds/: {e}; run from the repository root or name world files");
                return super::EXIT_BAD_INPUT;
            }
        }
    }
    if !(args.timeout.is_finite() && args.timeout > 0.0) || args.repeat == 0 {
        eprintln!("error: --timeout must be positive and --repeat at least 1");
        return super::EXIT_BAD_INPUT;
    }
    let mut failed = false;
    if !args.json {
        println!(
            "{:<22} {:>7} {:>2} {:>4} {:>4} {:>9} {:>8} {:>8} {:>5} {:>5} {:>6} {:>9} {:>7} {:>7} {:>6}",
            "world",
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
            "reals"
        );
    }
    for path in &worlds {
        let world = match super::load_world(path, None, args.dwell) {
            Ok(w) => w,
            Err(e) => {
                eprintln!("error: {e}");
                return super::EXIT_BAD_INPUT;
            }
        };
        if args
            .filter
            .as_ref()
            .is_some_and(|f| !world.name.contains(f.as_str()))
        {
            continue;
        }
        let options = PlanOptions {
            timeout: Some(Duration::from_secs_f64(args.timeout)),
            ..PlanOptions::default()
        };
        let mut runs = vec![];
        for _ in 0..args.repeat {
            match smcplan::plan(&world, &options) {
                Ok(s) => runs.push(s),
                Err(e) => {
                    eprintln!("{}: {e}", world.name);
                    failed = true;
                    break;
                }
            }
        }
        if runs.is_empty() {
            continue;
        }
        runs.sort_by(|a, b| a.stats.total_seconds.total_cmp(&b.stats.total_seconds));
        let median = &runs[runs.len() / 2];
        let (status, loop_start, recheck) = match &median.outcome {
            Outcome::Sat(p) => (
                "sat",
                p.loop_start,
                smcplan::plan::verify(&world, p).is_ok(),
            ),
            Outcome::Unsat => ("unsat", None, true),
            Outcome::Unknown { .. } => ("unknown", None, true),
        };
        failed |= !recheck;
        let s = &median.stats;
        let row = Row {
            world: world.name.clone(),
            status: if recheck {
                status.into()
            } else {
                "RECHECK-FAILED".into()
            },
            horizon: s.horizon * s.dwell,
            loop_start,
            median_total_seconds: s.total_seconds,
            stats: s.clone(),
            recheck,
        };
        if args.json {
            // Plain data always serialises.
            println!("{}", serde_json::to_string(&row).expect("row serialises"));
        } else {
            let ratio = if s.final_lp_seconds > 0.0 {
                format!("{:.0}", s.total_seconds / s.final_lp_seconds)
            } else {
                "-".into()
            };
            println!(
                "{:<22} {:>7} {:>2} {:>4} {:>4} {:>9.3} {:>8.3} {:>8.3} {:>5} {:>5} {:>6.1} {:>9.4} {:>7} {:>7} {:>6}",
                row.world,
                row.status,
                s.dwell,
                row.horizon,
                loop_start.map_or("-".into(), |k| k.to_string()),
                s.total_seconds,
                s.sat_seconds,
                s.convex_seconds,
                s.iterations,
                s.certificates,
                100.0 * s.mean_certificate_fraction,
                s.final_lp_seconds,
                ratio,
                s.boolean_variables,
                s.real_variables
            );
        }
    }
    if failed {
        super::EXIT_NO_PLAN
    } else {
        super::EXIT_OK
    }
}
