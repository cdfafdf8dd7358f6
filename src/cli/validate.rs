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
use smcplan::campaign::file::{CampaignFile, KeptLog};
use smcplan::campaign::{self, TrialRecord};
use smcplan::log::{write_run, Run};
use smcplan::shard::Shard;
use smcplan::{SimError, SimOptions, World};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `smcplan validate`.
#[derive(clap::Args)]
pub struct ValidateArgs {
    /// The world file (TOML; the format is in docs/world-format.md).
    pub world: PathBuf,
    /// Validate this plan (the JSON of `smcplan plan --out`) instead of
    /// planning once.
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// The uncertainty model (all off by default).
    #[command(flatten)]
    uncertainty: UncertaintyArgs,
    /// Number of trials.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub trials: usize,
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
    pub jobs: Option<usize>,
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
    pub require: Option<f64>,
    /// Search the uncertainty box for the lowest ρ (cross-entropy method,
    /// `--trials` executions) instead of sampling it; keeps the log of the
    /// lowest (at least one, `--keep-worst`).
    #[arg(long)]
    falsify: bool,
    /// Only shard I of N (e.g. `2/3`): the trials whose index is I−1 modulo
    /// N, with their own summary. `smcplan merge` combines the N shard files
    /// into exactly the unsharded campaign's file.
    #[arg(long, value_name = "I/N", conflicts_with_all = ["repair", "falsify"])]
    shard: Option<Shard>,
    /// When the campaign fails `--require`, plan again with a larger margin
    /// (and, for teams, a larger ε) from the tracking errors it measured,
    /// and validate again, up to `--repair-rounds` times; the first world
    /// that passes is written to WORLD_OUT (the trials' `run_args` replay
    /// it). Needs `--require`; not with `--plan`.
    #[arg(
        long,
        value_name = "WORLD_OUT",
        requires = "require",
        conflicts_with_all = ["plan", "falsify"]
    )]
    pub repair: Option<PathBuf>,
    /// The most repair rounds.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub repair_rounds: usize,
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
    pub fn run_args(&self, world: &std::path::Path, seed: u64) -> Vec<String> {
        let mut out = vec![world.display().to_string()];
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
    let world = match crate::common::open_world(&args.world) {
        Ok(w) => w,
        Err(code) => return code,
    };
    let interrupt = crate::common::interrupt_flag();
    let (plan, _) = match obtain_plan(&world, &args.world, args.plan.as_deref(), &interrupt) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let options = args.options();
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let indices = args.shard.unwrap_or(Shard::WHOLE).select(0..args.trials);
    let bar = progress(indices.len());
    let started = Instant::now();
    if args.falsify {
        let found = campaign::falsify::falsify(
            &world,
            &plan,
            &options,
            args.trials,
            jobs,
            &|seed, draws| {
                let mut a = args.run_args(&args.world, seed);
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
        &indices,
        jobs,
        &|seed| args.run_args(&args.world, seed),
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
    let mut summary = campaign::summarize(&records);
    let mut rounds = None;
    let mut world_file = args.world.clone();
    let (mut world, mut plan, mut records) = (world, plan, records);
    if let Some(world_out) = &args.repair {
        let first = (world, plan, records, summary);
        let repaired = match crate::repair::repair(args, world_out, first, &options, jobs) {
            Ok(r) => r,
            Err(code) => return code,
        };
        (world, plan, records, summary) = repaired.last;
        rounds = Some(repaired.rounds);
        world_file = repaired.world_file;
    }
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
    let answer = CampaignFile {
        world: world.name.clone(),
        world_file: world_file.display().to_string(),
        mission: world.formula_text.clone(),
        campaign: serde_json::json!({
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
            "keep_worst": args.keep_worst,
        }),
        shard: args.shard.map(|s| s.to_string()),
        summary,
        require: args.require,
        passed,
        crc32: 0,
        records,
        kept_logs: kept
            .iter()
            .map(|(index, p)| KeptLog {
                index: *index,
                log: p.display().to_string(),
            })
            .collect(),
        plot: args.plot.as_ref().map(|p| p.display().to_string()),
        repair: rounds,
    }
    .sealed();
    let text = campaign_text(&answer);
    if let Some(out) = &args.out {
        if !write_output(out, text.as_bytes()) {
            return EXIT_BAD_INPUT;
        }
    }
    if args.json {
        print!("{text}");
    } else {
        print_campaign(&answer, Some((seconds, jobs)));
    }
    campaign_exit(&answer)
}

/// A campaign file's text: pretty JSON and a newline, the same bytes for the
/// same campaign (`merge` writes its result through this too).
pub fn campaign_text(file: &CampaignFile) -> String {
    // A struct of numbers, strings and JSON values always serialises.
    let json = serde_json::to_string_pretty(file).expect("a campaign file serialises");
    format!("{json}\n")
}

/// The exit code of a campaign: 1 when `--require` was not met, else 0.
pub fn campaign_exit(file: &CampaignFile) -> u8 {
    match file.passed {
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

/// The campaign for people; `timing` is (seconds, threads) when it ran here.
pub fn print_campaign(file: &CampaignFile, timing: Option<(f64, usize)>) {
    let summary = &file.summary;
    let shard = file
        .shard
        .as_ref()
        .map_or(String::new(), |s| format!(" (shard {s})"));
    println!(
        "{}{shard}: {} of {} trials satisfied: rate {:.3}, 95 % Wilson interval [{:.3}, {:.3}]",
        file.world,
        summary.satisfied,
        summary.trials,
        summary.rate,
        summary.interval.low,
        summary.interval.high
    );
    println!("  uncertainty: {}", uncertainty_in_words(&file.campaign));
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
        let Some(record) = file.records.iter().find(|r| r.index == w.index) else {
            continue;
        };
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
    for r in file.repair.iter().flatten() {
        let found = match (r.horizon, r.rate, r.rate_low) {
            (Some(l), Some(rate), Some(low)) => format!(
                "L = {l}, rate {rate:.3} (lower bound {low:.3}), ρ min {:+.4} m, tracking error q95 {:.4} m",
                r.rho_min.unwrap_or(f64::NAN),
                r.tracking_q95.unwrap_or(f64::NAN)
            ),
            _ => r.status.clone(),
        };
        println!(
            "  repair round {}: margin {:.4} m, ε {:.4} m: {found}{}",
            r.round,
            r.margin,
            r.epsilon,
            if r.passed { ": passes" } else { "" }
        );
    }
    if file.repair.is_some() && !file.passed.unwrap_or(false) {
        println!("  repair: no round passed; the campaign above is of the world as given");
    }
    for k in &file.kept_logs {
        println!("  log of trial {}: {}", k.index, k.log);
    }
    if let Some(p) = &file.plot {
        println!("  figure: {p}");
    }
    if let (Some(p), Some(ok)) = (file.require, file.passed) {
        println!(
            "  requirement: lower bound {:.3} {} {p}: {}",
            summary.interval.low,
            if ok { "≥" } else { "<" },
            if ok { "met" } else { "NOT met" }
        );
    }
    if let Some((seconds, jobs)) = timing {
        println!(
            "  {} trials in {seconds:.2} s ({:.2} trials/s on {jobs} thread{})",
            summary.trials,
            summary.trials as f64 / seconds.max(1e-9),
            if jobs == 1 { "" } else { "s" }
        );
    }
}

/// The uncertainty model of a campaign's settings, as `run` options.
fn uncertainty_in_words(settings: &serde_json::Value) -> String {
    let on: Vec<String> = [
        "noise",
        "mass_error",
        "gain_error",
        "sensor_noise",
        "delay",
        "start_error",
    ]
    .iter()
    .filter_map(|key| {
        let v = settings.get(*key)?;
        (v.as_f64() != Some(0.0)).then(|| format!("--{} {v}", key.replace('_', "-")))
    })
    .collect();
    if on.is_empty() {
        "none".into()
    } else {
        on.join(" ")
    }
}
