//! `smcplan validate`: a campaign of seeded trials of one plan under an
//! uncertainty model ([`smcplan::campaign`]): the satisfaction rate with its
//! Wilson 95 % interval, the distribution of the robustness ρ, the worst
//! trials with the `smcplan run` arguments that replay each, and a gate for
//! CI (`--require P`).
//!
//! The JSON answer holds the campaign's settings, the summary and one record
//! per trial, keyed by index, and nothing that depends on the machine or on
//! `--jobs` (no times), so that the same campaign gives the same bytes.

use crate::common::{
    write_output, UncertaintyArgs, EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERNAL, EXIT_OK,
    EXIT_VIOLATED,
};
use crate::run::obtain_plan;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use smcplan::campaign::{self, Summary, TrialRecord};
use smcplan::log::{write_run, Run};
use smcplan::{SimError, SimOptions, World};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `smcplan validate`.
#[derive(clap::Args)]
pub struct ValidateArgs {
    /// The world file (TOML; the format is in docs/world-format.md).
    world: PathBuf,
    /// Validate this plan (the JSON of `smcplan plan --out`) instead of
    /// planning once.
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// The uncertainty model (all off by default).
    #[command(flatten)]
    uncertainty: UncertaintyArgs,
    /// Number of trials.
    #[arg(long, value_name = "N", default_value_t = 100)]
    trials: usize,
    /// Trial i runs with seed S + i.
    #[arg(long, value_name = "S", default_value_t = 0)]
    seed: u64,
    /// Extra passes of the plan's loop after the prefix, in every trial.
    #[arg(long, value_name = "N", default_value_t = 1)]
    loops: usize,
    /// Physics rate in Hz.
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    rate: f64,
    /// Feed-forward only: no feedback on the tracking error.
    #[arg(long)]
    open_loop: bool,
    /// Trials run in parallel (default: the machine's cores); the result
    /// does not depend on it.
    #[arg(long, value_name = "J")]
    jobs: Option<usize>,
    /// Print the campaign as one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Also write the JSON to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Draw the empirical distribution of ρ, with the threshold 0, to FILE
    /// (`.svg` or `.png`).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Write the run logs (MCAP) of the K trials of lowest ρ.
    #[arg(long, value_name = "K", default_value_t = 0)]
    keep_worst: usize,
    /// Where `--keep-worst` writes its logs.
    #[arg(long, value_name = "DIR", default_value = "logs")]
    keep_dir: PathBuf,
    /// Exit 0 only when the lower bound of the rate's 95 % interval is at
    /// least P (else 1).
    #[arg(long, value_name = "P")]
    require: Option<f64>,
    /// Search the uncertainty box for the lowest ρ (cross-entropy method,
    /// `--trials` executions) instead of sampling it; keeps the log of the
    /// lowest (at least one, `--keep-worst`).
    #[arg(long)]
    falsify: bool,
}

impl ValidateArgs {
    /// The simulation options every trial starts from (the seed is S).
    fn options(&self) -> SimOptions {
        self.uncertainty.apply(SimOptions {
            rate: self.rate,
            loops: self.loops,
            open_loop: self.open_loop,
            seed: self.seed,
            interrupt: Some(crate::common::interrupt_flag()),
            ..SimOptions::default()
        })
    }

    /// The arguments of `smcplan run` that replay the trial seeded `seed`.
    fn run_args(&self, seed: u64) -> Vec<String> {
        let mut out = vec![self.world.display().to_string()];
        if let Some(p) = &self.plan {
            out.extend(["--plan".to_string(), p.display().to_string()]);
        }
        out.extend(["--seed".to_string(), seed.to_string()]);
        out.extend(self.uncertainty.run_args());
        if self.loops != 1 {
            out.extend(["--loops".to_string(), self.loops.to_string()]);
        }
        if self.rate != 100.0 {
            out.extend(["--rate".to_string(), self.rate.to_string()]);
        }
        if self.open_loop {
            out.push("--open-loop".into());
        }
        out
    }

    /// Whether no dimension of the falsifier's box is on.
    fn mass_error_etc_off(&self) -> bool {
        let u = &self.uncertainty;
        u.mass_error == 0.0 && u.gain_error == 0.0 && u.start_error == 0.0
    }

    /// Bad input that can be told before anything runs.
    fn check(&self) -> Result<(), String> {
        if self.trials == 0 {
            return Err("--trials 0: give at least one trial".into());
        }
        if self.jobs == Some(0) {
            return Err("--jobs 0: give at least one thread".into());
        }
        if self.falsify && self.require.is_some() {
            return Err("--require with --falsify: a search's trials are not random, so they give no rate to gate on; drop one of them".into());
        }
        if self.falsify && self.mass_error_etc_off() {
            return Err(
                "--falsify needs a box to search: give --mass-error, --gain-error or --start-error"
                    .into(),
            );
        }
        if let Some(p) = self.require {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("--require {p}: give a rate from 0 to 1"));
            }
        }
        if let Some(plot) = &self.plot {
            smcplan::render::Format::from_path(plot).map_err(|e| e.to_string())?;
        }
        self.options().validate().map_err(|e| e.to_string())
    }
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
fn progress(total: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(total as u64);
    // The template is a constant known to parse; keep the default style if not.
    if let Ok(style) = ProgressStyle::with_template("[{pos}/{len}] {elapsed_precise} trials") {
        bar.set_style(style);
    }
    bar
}

/// `smcplan validate`.
pub fn run(args: &ValidateArgs) -> u8 {
    if let Err(m) = args.check() {
        eprintln!("error: {m}");
        return EXIT_BAD_INPUT;
    }
    let world = match World::from_file(&args.world) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    for w in &world.warnings {
        eprintln!("warning: {}: {w}", args.world.display());
    }
    let interrupt = crate::common::interrupt_flag();
    let (plan, _) = match obtain_plan(&world, &args.world, args.plan.as_deref(), &interrupt) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let options = args.options();
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let bar = progress(args.trials);
    let started = Instant::now();
    if args.falsify {
        let found = campaign::falsify::falsify(
            &world,
            &plan,
            &options,
            args.trials,
            jobs,
            &|seed, draws| {
                let mut a = args.run_args(seed);
                // Draws always serialise (plain numbers and names).
                a.extend([
                    "--draws".to_string(),
                    serde_json::to_string(draws).unwrap_or_default(),
                ]);
                a
            },
            &|| bar.inc(1),
        );
        bar.finish_and_clear();
        return match found {
            Ok(f) => report_falsification(args, &world, &plan, &options, f, started, jobs),
            Err(SimError::Interrupted) => {
                eprintln!("interrupted; nothing written");
                EXIT_VIOLATED
            }
            Err(e) => {
                eprintln!("error: {}: {e}", args.world.display());
                EXIT_BAD_INPUT
            }
        };
    }
    let records = campaign::run(
        &world,
        &plan,
        &options,
        args.trials,
        jobs,
        &|seed| args.run_args(seed),
        &|| bar.inc(1),
    );
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let records = match records {
        Ok(r) => r,
        Err(SimError::Interrupted) => {
            eprintln!("interrupted; nothing written");
            return EXIT_VIOLATED;
        }
        Err(e) => {
            eprintln!("error: {}: {e}", args.world.display());
            return EXIT_BAD_INPUT;
        }
    };
    let summary = campaign::summarize(&records);
    let kept = match keep_worst(args, &world, &plan, &options, &records, args.keep_worst) {
        Ok(k) => k,
        Err(code) => return code,
    };
    if let Some(path) = &args.plot {
        if let Err(e) = campaign::figure::write(&world.name, &records, &summary, path) {
            eprintln!("error: {e}");
            return EXIT_INTERNAL;
        }
    }
    let passed = args.require.map(|p| summary.interval.low >= p);
    let answer = serde_json::json!({
        "world": world.name,
        "world_file": args.world.display().to_string(),
        "mission": world.formula_text,
        "campaign": {
            "trials": args.trials,
            "seed": args.seed,
            "plan": args.plan.as_ref().map(|p| p.display().to_string()),
            "noise": args.uncertainty.noise,
            "mass_error": args.uncertainty.mass_error,
            "gain_error": args.uncertainty.gain_error,
            "sensor_noise": args.uncertainty.sensor_noise,
            "delay": args.uncertainty.delay,
            "start_error": args.uncertainty.start_error,
            "loops": args.loops,
            "rate": args.rate,
            "open_loop": args.open_loop,
        },
        "summary": summary,
        "require": args.require,
        "passed": passed,
        "records": records,
        "kept_logs": kept.iter().map(|(i, p)| serde_json::json!({ "index": i, "log": p.display().to_string() })).collect::<Vec<_>>(),
        "plot": args.plot.as_ref().map(|p| p.display().to_string()),
    });
    let text = format!("{answer:#}\n");
    if let Some(out) = &args.out {
        if !write_output(out, text.as_bytes()) {
            return EXIT_BAD_INPUT;
        }
    }
    if args.json {
        print!("{text}");
    } else {
        print_summary(args, &world, &summary, &records, &kept, seconds, jobs);
    }
    match passed {
        Some(false) => EXIT_FAILED,
        _ => EXIT_OK,
    }
}

/// `--keep-worst`: re-executes the K trials of lowest ρ and writes their
/// logs; returns (index, path) of each.
fn keep_worst(
    args: &ValidateArgs,
    world: &World,
    plan: &smcplan::Plan,
    options: &SimOptions,
    records: &[TrialRecord],
    k: usize,
) -> Result<Vec<(usize, PathBuf)>, u8> {
    let mut kept = vec![];
    for r in campaign::lowest(records, k) {
        // A falsification's evaluations ran with given draws and their seed.
        let replayed = if args.falsify {
            let options = SimOptions {
                seed: r.seed,
                draws: Some(r.draws.clone()),
                ..options.clone()
            };
            smcplan::execute(world, plan, &options).map(|x| {
                let v = smcplan::verdict(world, &x);
                (x, v)
            })
        } else {
            campaign::execute_trial(world, plan, options, r.index)
        };
        let (execution, verdict) = match replayed {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: trial {}: {e}", r.index);
                return Err(EXIT_VIOLATED);
            }
        };
        if verdict.robustness.value != r.robustness {
            eprintln!(
                "error: trial {} gave ρ = {} again, {} in the campaign",
                r.index, verdict.robustness.value, r.robustness
            );
            return Err(EXIT_INTERNAL);
        }
        let path = args.keep_dir.join(format!(
            "{}-trial{}-seed{}.mcap",
            world.name, r.index, r.seed
        ));
        let run = Run {
            world,
            plan,
            execution: &execution,
            verdict: &verdict,
            stats: None,
        };
        match write_run(&run, Some(&path), None) {
            Ok(p) => kept.push((r.index, p)),
            Err(e) => {
                eprintln!("error: {e}");
                return Err(EXIT_BAD_INPUT);
            }
        }
    }
    Ok(kept)
}

/// `--falsify`: prints (or writes) what the search found, keeps the log of
/// the lowest ρ; the exit code.
fn report_falsification(
    args: &ValidateArgs,
    world: &World,
    plan: &smcplan::Plan,
    options: &SimOptions,
    found: campaign::falsify::Falsification,
    started: Instant,
    jobs: usize,
) -> u8 {
    let seconds = started.elapsed().as_secs_f64();
    let records = &found.records;
    let kept = match keep_worst(args, world, plan, options, records, args.keep_worst.max(1)) {
        Ok(k) => k,
        Err(code) => return code,
    };
    let Some(best) = campaign::lowest(records, 1).into_iter().next() else {
        eprintln!("error: the search ran no evaluation");
        return EXIT_INTERNAL;
    };
    let answer = serde_json::json!({
        "world": world.name,
        "world_file": args.world.display().to_string(),
        "mission": world.formula_text,
        "falsification": {
            "method": "cross-entropy",
            "evaluations": records.len(),
            "population": found.population,
            "generations": found.generations,
            "dimensions": found.dimensions,
            "seed": args.seed,
            "lowest": best,
        },
        "records": records,
        "kept_logs": kept.iter().map(|(i, p)| serde_json::json!({ "index": i, "log": p.display().to_string() })).collect::<Vec<_>>(),
    });
    let text = format!("{answer:#}\n");
    if let Some(out) = &args.out {
        if !write_output(out, text.as_bytes()) {
            return EXIT_BAD_INPUT;
        }
    }
    if args.json {
        print!("{text}");
        return EXIT_OK;
    }
    println!(
        "{}: falsification, {} evaluations ({} generations of {}) over {}",
        world.name,
        records.len(),
        found.generations,
        found.population,
        found.dimensions.join(", ")
    );
    println!(
        "  lowest ρ = {} m at evaluation {} (seed {}), {}",
        signed(best.robustness),
        best.index,
        best.seed,
        match &best.first_violation {
            Some(v) => format!("violated: {}", v.what),
            None => "satisfied".into(),
        }
    );
    for d in &best.draws {
        println!(
            "    {}: mass {:.4} kg, gain {:.4}, start offset ({:+.4}, {:+.4}) m",
            d.name, d.mass, d.gain, d.start_offset[0], d.start_offset[1]
        );
    }
    println!("  replay: smcplan run {}", shell_words(&best.run_args));
    for (i, p) in &kept {
        println!("  log of evaluation {i}: {}", p.display());
    }
    println!(
        "  {} evaluations in {seconds:.2} s on {jobs} thread{}",
        records.len(),
        if jobs == 1 { "" } else { "s" }
    );
    EXIT_OK
}

/// Arguments for a POSIX shell: quoted where they hold more than plain characters.
fn shell_words(args: &[String]) -> String {
    args.iter()
        .map(|a| {
            if a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=:,".contains(c))
            {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A length in metres with its sign; tiny ones in exponent notation.
fn signed(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:+.2e}")
    } else {
        format!("{v:+.4}")
    }
}

/// The campaign for people.
fn print_summary(
    args: &ValidateArgs,
    world: &World,
    summary: &Summary,
    records: &[TrialRecord],
    kept: &[(usize, PathBuf)],
    seconds: f64,
    jobs: usize,
) {
    println!(
        "{}: {} of {} trials satisfied: rate {:.3}, 95 % Wilson interval [{:.3}, {:.3}]",
        world.name,
        summary.satisfied,
        summary.trials,
        summary.rate,
        summary.interval.low,
        summary.interval.high
    );
    let model = args.uncertainty.run_args();
    println!(
        "  uncertainty: {}",
        if model.is_empty() {
            "none".to_string()
        } else {
            model.join(" ")
        }
    );
    if let Some(r) = &summary.robustness {
        println!(
            "  robustness ρ (m): min {}, 5 % {}, median {}, mean {}, max {}",
            signed(r.min),
            signed(r.q05),
            signed(r.median),
            signed(r.mean),
            signed(r.max)
        );
    }
    println!("  lowest ρ:");
    for w in &summary.worst {
        let record = &records[w.index];
        let what = match &record.first_violation {
            Some(v) => format!("violated: {}", v.what),
            None => format!("satisfied, ρ set by {}", record.limited_by),
        };
        println!(
            "    trial {} (seed {}): ρ = {} m, {what}",
            w.index,
            w.seed,
            signed(w.robustness)
        );
        println!(
            "      replay: smcplan run {}",
            shell_words(&record.run_args)
        );
    }
    for (i, p) in kept {
        println!("  log of trial {i}: {}", p.display());
    }
    if let Some(p) = &args.plot {
        println!("  figure: {}", p.display());
    }
    if let Some(p) = args.require {
        let ok = summary.interval.low >= p;
        println!(
            "  requirement: lower bound {:.3} {} {p}: {}",
            summary.interval.low,
            if ok { "≥" } else { "<" },
            if ok { "met" } else { "NOT met" }
        );
    }
    println!(
        "  {} trials in {seconds:.2} s ({:.2} trials/s on {jobs} thread{})",
        summary.trials,
        summary.trials as f64 / seconds.max(1e-9),
        if jobs == 1 { "" } else { "s" }
    );
}
