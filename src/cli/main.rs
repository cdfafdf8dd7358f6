//! The `smcplan` command line: argument parsing and output only; the work is
//! in the library.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod bench;
mod check;
mod common;
mod merge;
mod plan;
mod render;
mod repair;
mod run;
mod test;
mod validate;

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
    Plan(plan::PlanArgs),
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
    Check(check::CheckArgs),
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
    /// Validate a plan by a campaign of seeded trials under an uncertainty
    /// model: the satisfaction rate with its Wilson 95 % interval, the
    /// robustness ρ (m) of every trial, and the worst trials with the `run`
    /// arguments that replay them.
    ///
    /// Exit codes: 0 done (with `--require P`: the interval's lower bound is
    /// at least P), 1 the requirement is not met (or there is no plan), 2 bad
    /// input, 3 internal error.
    Validate(validate::ValidateArgs),
    /// Combine the shard files of a campaign (`validate --shard I/N --out FILE`)
    /// into the file the unsharded campaign writes: the same records, the same
    /// summary, byte for byte.
    ///
    /// Exit codes: 0 merged (and `--require`, if the campaign had it, met),
    /// 1 the requirement is not met, 2 bad input (a missing, damaged or
    /// mismatched shard file; nothing is written), 3 internal error.
    Merge(merge::MergeArgs),
}

fn main() -> ExitCode {
    quiet_broken_pipe();
    let cli = Cli::parse();
    match cli.command {
        Command::Plan(args) => ExitCode::from(plan::run(&args)),
        Command::Bench(args) => ExitCode::from(bench::run(&args)),
        Command::Run(args) => ExitCode::from(run::run(&args)),
        Command::Check(args) => ExitCode::from(check::run(&args)),
        Command::Test(args) => ExitCode::from(test::run(&args)),
        Command::Render(args) => ExitCode::from(render::run(&args)),
        Command::Validate(args) => ExitCode::from(validate::run(&args)),
        Command::Merge(args) => ExitCode::from(merge::run(&args)),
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
