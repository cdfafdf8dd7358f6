//! `smcplan bench`: the paper's Tables I–III, or world files, timed row by row.
//!
//! Without world files it generates the instances of the paper's tables
//! ([`tables`]) with [`smcplan::world::variants`], runs the planner on each
//! `--repeat` times within `--timeout`, re-checks every plan with
//! [`smcplan::plan::verify`] and prints one [`row::Row`] per instance (text,
//! or JSON lines with `--json`, and CSV with `--csv`) with the paper's time
//! beside it, then a one-line summary per table. With world files it times
//! those instead, in the same form.
//!
//! A benchmark, not a test: it prints figures and asserts nothing about
//! time. A row whose plan fails the re-check is a failure (status `failed`,
//! no time), and makes the exit code 1.

mod progress;
mod row;
mod sim;
mod tables;

use crate::common::{write_output, EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK};
use indicatif::ProgressBar;
use row::Row;
use smcplan::shard::Shard;
use smcplan::{LoopEnd, PlanOptions, World};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;
use tables::{Family, Paper};

/// Options of `smcplan bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// World files to time instead of the paper's tables.
    worlds: Vec<PathBuf>,
    /// Only this table of the paper: 1, 2 or 3 (default: all three).
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u8).range(1..=3), conflicts_with = "worlds")]
    table: Option<u8>,
    /// Only instances whose name contains this text (e.g. `cross/N=2/`, `k=2`).
    #[arg(long, value_name = "NAME")]
    filter: Option<String>,
    /// Budget per instance and run, in seconds; a run out of time makes the row `unknown`.
    #[arg(long, default_value_t = 120.0, value_name = "SECONDS")]
    timeout: f64,
    /// Runs per instance; the median run is reported.
    #[arg(long, default_value_t = 3, value_name = "R")]
    repeat: usize,
    /// Robot orders per instance: the world's own, then shuffles of its robots
    /// (fixed seeds), each run `--repeat` times; the median run over all is
    /// reported. Team searches are chaotic in the robots' order, which
    /// changes nothing in the problem: one order is one draw.
    #[arg(long, default_value_t = 1, value_name = "O")]
    orders: usize,
    /// Dynamics steps per plan step for every instance (default: each world's own;
    /// 1 for the generated worlds except fig1-team, 6).
    #[arg(long, value_name = "D", value_parser = clap::value_parser!(u16).range(1..=50))]
    dwell: Option<u16>,
    /// Which lassos a plan may be, for every instance (default: each world's
    /// own, `any` for the generated worlds): `any` loop start, as in the
    /// paper, or `last`, only the last plan step repeating (see `plan --help`).
    #[arg(long = "loop", value_name = "LOOP", value_parser = crate::common::loop_end_parser())]
    loop_end: Option<LoopEnd>,
    /// Solve a lone robot's every proposal with its cell at every step, instead
    /// of first relaxing the steps the mission does not need to a convex piece
    /// of free space made of the cell and some of its neighbours (the default;
    /// it often finds shorter plans).
    #[arg(long)]
    no_relax: bool,
    /// Print the rows as JSON lines instead of a table (the summaries go to stderr).
    #[arg(long)]
    json: bool,
    /// Also write the rows as CSV to FILE (atomically, rewritten after every row).
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Print the names of the instances that would run, and stop.
    #[arg(long)]
    list: bool,
    /// Time execution and log writing instead of planning: the shipped worlds
    /// (`worlds/*.toml`) and lanes-8 (eight robots), or the world files named.
    #[arg(long, conflicts_with_all = ["table", "filter", "list", "csv", "dwell", "loop_end", "orders", "no_relax"])]
    sim: bool,
    /// Only shard I of N (e.g. `2/3`) of the rows that would run, for a
    /// sweep split over several machines: the rows whose position in
    /// `--list`, counted from 0, is I−1 modulo N. Give each shard its own
    /// `--csv` file; the N files together hold every row once.
    #[arg(long, value_name = "I/N", conflicts_with = "sim")]
    shard: Option<Shard>,
}

/// Where a job's world comes from.
enum Source {
    /// A generated instance of the paper's tables.
    Generated(Family),
    /// A world file.
    File(PathBuf),
}

/// One instance to time.
struct Job {
    name: String,
    table: Option<u8>,
    paper: Paper,
    source: Source,
}

/// The jobs the arguments select, in order.
fn jobs(args: &BenchArgs) -> Vec<Job> {
    let keep = |name: &str| {
        args.filter
            .as_ref()
            .is_none_or(|f| name.contains(f.as_str()))
    };
    if args.worlds.is_empty() {
        tables::all()
            .into_iter()
            .filter(|i| args.table.is_none_or(|t| t == i.table) && keep(&i.name))
            .map(|i| Job {
                name: i.name,
                table: Some(i.table),
                paper: i.paper,
                source: Source::Generated(i.family),
            })
            .collect()
    } else {
        args.worlds
            .iter()
            .map(|path| Job {
                // The name `World::from_file` gives the world.
                name: path.file_stem().map_or_else(
                    || path.display().to_string(),
                    |s| s.to_string_lossy().into_owned(),
                ),
                table: None,
                paper: Paper::Absent,
                source: Source::File(path.clone()),
            })
            .filter(|j| keep(&j.name))
            .collect()
    }
}

/// The job's world in each of `orders` robot orders (the first its own),
/// with the `--dwell` and `--loop` overrides.
fn load(
    job: &Job,
    dwell: Option<u16>,
    loop_end: Option<LoopEnd>,
    orders: usize,
) -> Result<Vec<World>, String> {
    let mut worlds = vec![];
    for order in 0..orders.max(1) {
        let world = match &job.source {
            Source::Generated(family) => {
                let text = family.world_text();
                let text = if order == 0 {
                    text
                } else {
                    shuffled_robots(&text, order as u64)
                        .map_err(|e| format!("{}: {e}", job.name))?
                };
                World::from_toml_str(&text, &job.name, &job.name)
            }
            Source::File(path) if order == 0 => World::from_file(path),
            Source::File(path) => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                let text = shuffled_robots(&text, order as u64)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                World::from_toml_str(&text, &path.display().to_string(), &job.name)
            }
        };
        let mut world = world.map_err(|e| e.to_string())?;
        if let Some(d) = dwell {
            world = world.with_dwell(d.into()).map_err(|e| e.to_string())?;
        }
        if let Some(l) = loop_end {
            world = world.with_loop_end(l);
        }
        worlds.push(world);
    }
    Ok(worlds)
}

/// The world file's text with its `[[robot]]` entries in a shuffled order
/// (Fisher–Yates, seeded by `seed`): the same problem, another search.
fn shuffled_robots(text: &str, seed: u64) -> Result<String, String> {
    use rand_chacha::rand_core::{Rng, SeedableRng};
    let mut table: toml::Table = text.parse().map_err(|e| format!("{e}"))?;
    if let Some(toml::Value::Array(robots)) = table.get_mut("robot") {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for i in (1..robots.len()).rev() {
            let j = (rng.next_u64() % (i as u64 + 1)) as usize;
            robots.swap(i, j);
        }
    }
    toml::to_string(&table).map_err(|e| format!("{e}"))
}

/// The title printed above a table's rows.
fn title(table: Option<u8>) -> &'static str {
    match table {
        Some(1) => {
            "Table I: fig1-reach-avoid, one robot, k = 2..10 integrators per axis (4..20 states)"
        }
        Some(2) => {
            "Table II: fig1-visit-i, one robot visits i = 1..3 regions, k = 2..4 integrators"
        }
        Some(3) => "Table III: cross reach-avoid with N robots, and fig1-team psi_3 (dwell 6)",
        _ => "World files",
    }
}

/// The per-table summary line: rows solved within 60 s, rows ≥ 10× faster than the paper.
fn summary(table: Option<u8>, rows: &[Row]) -> String {
    let label = table.map_or_else(|| "worlds".to_string(), |t| format!("table {t}"));
    let within = rows
        .iter()
        .filter(|r| r.solved() && r.total_seconds.is_some_and(|t| t <= 60.0))
        .count();
    let mut line = format!("{label}: {within}/{} rows solved within 60 s", rows.len());
    let timed = rows.iter().filter(|r| r.paper_seconds.is_some()).count();
    if timed > 0 {
        let fast = rows
            .iter()
            .filter(|r| r.solved() && r.speedup_vs_paper.is_some_and(|x| x >= 10.0))
            .count();
        line.push_str(&format!(
            "; {fast}/{timed} rows at least 10x faster than the paper's time"
        ));
    }
    let timeouts: Vec<&Row> = rows.iter().filter(|r| r.paper_timeout).collect();
    if !timeouts.is_empty() {
        let solved = timeouts.iter().filter(|r| r.solved()).count();
        line.push_str(&format!(
            "; {solved}/{} rows the paper timed out on solved",
            timeouts.len()
        ));
    }
    line
}

/// Runs the benchmark; returns the exit code: 0 when every row went through
/// (sat, unsat or unknown), 1 if a row failed (planner error or a plan that
/// failed its re-check) or the sweep was interrupted, 2 for bad input.
pub fn run(args: &BenchArgs) -> u8 {
    if !(args.timeout.is_finite() && args.timeout > 0.0) || args.repeat == 0 || args.orders == 0 {
        eprintln!(
            "error: --timeout must be a positive number of seconds, --repeat and --orders at least 1"
        );
        return EXIT_BAD_INPUT;
    }
    if args.sim {
        return run_sim(args);
    }
    let jobs = jobs(args);
    let all = jobs.len();
    let jobs = args.shard.unwrap_or(Shard::WHOLE).select(jobs);
    if all > 0 && jobs.is_empty() {
        // More shards than rows: this shard's part is empty, which is no error.
        eprintln!(
            "note: shard {} holds none of the {all} rows",
            args.shard.unwrap_or(Shard::WHOLE)
        );
        return EXIT_OK;
    }
    if args.list {
        for j in &jobs {
            println!("{}", j.name);
        }
        return EXIT_OK;
    }
    if jobs.is_empty() {
        eprintln!("error: no instance matches; `smcplan bench --list` names them");
        return EXIT_BAD_INPUT;
    }
    // Every world is loaded (and its cells computed) before any timing, so
    // that bad input stops the sweep before it starts.
    let worlds = match jobs
        .iter()
        .map(|j| load(j, args.dwell, args.loop_end, args.orders))
        .collect::<Result<Vec<Vec<World>>, String>>()
    {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let interrupt = crate::common::interrupt_flag();
    let options = PlanOptions {
        timeout: Some(Duration::from_secs_f64(args.timeout)),
        interrupt: Some(interrupt.clone()),
        no_relax: args.no_relax,
        ..PlanOptions::default()
    };

    let mut csv = row::csv_header();
    if let Some(path) = &args.csv {
        // The header alone, so that an unwritable path stops the sweep before it starts.
        if !write_output(path, csv.as_bytes()) {
            return EXIT_BAD_INPUT;
        }
    }
    let progress = progress::progress(jobs.len() as u64);
    let mut failed = false;
    // Rows of the table being printed, for its summary.
    let mut group: Vec<Row> = vec![];
    let end_group = |group: &mut Vec<Row>, progress: &ProgressBar| {
        if let Some(first) = group.first() {
            let line = summary(first.table, group);
            progress.suspend(|| {
                if args.json {
                    eprintln!("{line}");
                } else {
                    println!("{line}");
                }
            });
        }
        group.clear();
    };
    for (job, world) in jobs.iter().zip(&worlds) {
        progress.set_message(job.name.clone());
        if group.first().is_some_and(|r| r.table != job.table) {
            end_group(&mut group, &progress);
        }
        if group.is_empty() && !args.json {
            progress.suspend(|| {
                println!("\n{}\n{}", title(job.table), row::text_header());
            });
        }
        let runs = args.repeat * world.len();
        let row = row::measure(
            &job.name,
            job.table,
            job.paper,
            world,
            &options,
            args.repeat,
            |r| {
                if runs > 1 {
                    progress.set_message(format!("{} run {r}/{runs}", job.name));
                }
            },
        );
        progress.inc(1);
        failed |= row.status == row::Status::Failed;
        progress.suspend(|| {
            if args.json {
                // A row is plain data, which always serialises.
                println!("{}", serde_json::to_string(&row).expect("row serialises"));
            } else {
                println!("{}", row::text_line(&row));
            }
        });
        if let Some(path) = &args.csv {
            csv.push_str(&row::csv_line(&row));
            if !write_output(path, csv.as_bytes()) {
                progress.finish_and_clear();
                return EXIT_BAD_INPUT;
            }
        }
        group.push(row);
        if interrupt.load(Ordering::Relaxed) {
            end_group(&mut group, &progress);
            progress.finish_and_clear();
            eprintln!("interrupted: the sweep stopped after {}", job.name);
            return EXIT_FAILED;
        }
    }
    end_group(&mut group, &progress);
    progress.finish_and_clear();
    if failed {
        EXIT_FAILED
    } else {
        EXIT_OK
    }
}

/// `bench --sim`: one row per world, text or JSON lines.
fn run_sim(args: &BenchArgs) -> u8 {
    let worlds = if args.worlds.is_empty() {
        sim::default_worlds()
    } else {
        args.worlds
            .iter()
            .map(|f| World::from_file(f).map_err(|e| e.to_string()))
            .collect()
    };
    let worlds = match worlds {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let progress = progress::progress(worlds.len() as u64);
    if !args.json {
        println!(
            "Execution and logging, median of {} runs\n{}",
            args.repeat,
            sim::text_header()
        );
    }
    let mut failed = false;
    for world in &worlds {
        progress.set_message(world.name.clone());
        let row = sim::measure(world, Duration::from_secs_f64(args.timeout), args.repeat);
        progress.inc(1);
        progress.suspend(|| match &row {
            // A row is plain data, which always serialises.
            Ok(r) if args.json => println!("{}", serde_json::to_string(r).expect("row serialises")),
            Ok(r) => println!("{}", sim::text_line(r)),
            Err(e) => {
                failed |= !e.starts_with("no plan");
                eprintln!("{}: skipped: {e}", world.name);
            }
        });
    }
    progress.finish_and_clear();
    if failed {
        EXIT_FAILED
    } else {
        EXIT_OK
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A shuffle keeps every robot entry and the mission, and the world
    /// loads; some seed changes the order.
    #[test]
    fn shuffled_robots_are_the_same_robots() {
        let text = smcplan::world::variants::cross(8, 2);
        let names = |world: &World| -> Vec<String> {
            world.robots.iter().map(|r| r.name.clone()).collect()
        };
        let own = World::from_toml_str(&text, "cross", "cross").expect("the cross loads");
        let mut moved = false;
        for seed in 1..4 {
            let shuffled = shuffled_robots(&text, seed).expect("a shuffle");
            let world = World::from_toml_str(&shuffled, "cross", "cross").expect("it loads");
            let (mut a, mut b) = (names(&own), names(&world));
            moved |= a != b;
            a.sort();
            b.sort();
            assert_eq!(a, b, "seed {seed}");
            assert_eq!(world.formula_text, own.formula_text, "the same mission");
        }
        assert!(moved, "no seed changed the order");
    }
}
