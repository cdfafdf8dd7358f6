//! What every subcommand shares: the exit codes, the Ctrl-C flag and how an
//! output file is written.

use smcplan::{LoopEnd, World};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Exit code: the answer is yes (a plan was found; the run satisfies the
/// mission; every world met its expectation or every bench row went
/// through; the figure was written).
pub const EXIT_OK: u8 = 0;
/// Exit code of `plan`: no plan (unsat or unknown).
pub const EXIT_NO_PLAN: u8 = 1;
/// Exit code of `run` and `check`: the run violates the mission or a safety
/// check (or, for `run`, there is no plan to execute).
pub const EXIT_VIOLATED: u8 = 1;
/// Exit code of `test` and `bench`: some world failed its expectation, or
/// some row did not go through.
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad input (a world file, a log, an option); nothing was written.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: an internal error (a plan failed the independent re-check).
pub const EXIT_INTERNAL: u8 = 3;

/// The process's Ctrl-C flag: set when the user presses Ctrl-C, so that a
/// search, a run or a sweep stops at its next check and reports what it has.
/// The handler is installed once per process (a second one cannot be); if it
/// cannot be installed, Ctrl-C ends the process at once, which is acceptable.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        let _ = ctrlc::set_handler(move || set.store(true, Ordering::Relaxed));
        flag
    })
    .clone()
}

/// Writes an output file atomically ([`smcplan::output`]), or says on stderr
/// why it could not; returns whether it was written.
pub fn write_output(path: &Path, bytes: &[u8]) -> bool {
    match smcplan::output::write_atomically(path, bytes) {
        Ok(()) => true,
        Err(e) => {
            eprintln!("error: cannot write {}: {e}", path.display());
            false
        }
    }
}

/// `--loop any|last`, for `plan` and `bench`: clap lists the two names in
/// its errors, and the value arrives as a [`LoopEnd`].
pub fn loop_end_parser() -> impl clap::builder::TypedValueParser<Value = LoopEnd> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new([LoopEnd::Any.name(), LoopEnd::LastStep.name()])
        // Only those two names get through, each a `LoopEnd`'s own.
        .map(|name| LoopEnd::from_name(&name).expect("a LoopEnd's own name"))
}

/// Loads a world with the command-line overrides, or prints why not.
pub fn load_world(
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

/// The exit code of a judged run (`run`, `check`).
pub fn verdict_exit(verdict: &smcplan::Verdict) -> u8 {
    if verdict.satisfied() {
        EXIT_OK
    } else {
        EXIT_VIOLATED
    }
}
