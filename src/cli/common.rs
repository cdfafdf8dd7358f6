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

/// Loads a world for `run` and `validate`: prints its warnings, or the
/// error and gives the exit code.
pub fn open_world(path: &Path) -> Result<World, u8> {
    let world = World::from_file(path).map_err(|e| {
        eprintln!("error: {e}");
        EXIT_BAD_INPUT
    })?;
    for w in &world.warnings {
        eprintln!("warning: {}: {w}", path.display());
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

/// The uncertainty model of an execution, as options of `run` and
/// `validate` (each of `validate`'s is one of `run`'s, so that a trial
/// replays alone); see `smcplan::sim::uncertainty`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct UncertaintyArgs {
    /// Standard deviation of random disturbance forces (N per axis; robots have mass 1 kg).
    #[arg(long, value_name = "SIGMA", default_value_t = 0.0)]
    pub noise: f64,
    /// Each robot's mass is drawn in [1 − R, 1 + R] kg; the controller assumes 1 kg.
    #[arg(long, value_name = "R", default_value_t = 0.0)]
    pub mass_error: f64,
    /// Each robot's actuator gain is drawn in [1 − R, 1 + R].
    #[arg(long, value_name = "R", default_value_t = 0.0)]
    pub gain_error: f64,
    /// Standard deviation of the noise on the position the feedback sees (m per axis).
    #[arg(long, value_name = "SIGMA", default_value_t = 0.0)]
    pub sensor_noise: f64,
    /// Input delay, in physics steps.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub delay: usize,
    /// Each robot starts up to D m (per axis) from the plan's start, in free space.
    #[arg(long, value_name = "D", default_value_t = 0.0)]
    pub start_error: f64,
}

impl UncertaintyArgs {
    /// `options` with this model.
    pub fn apply(&self, options: smcplan::SimOptions) -> smcplan::SimOptions {
        smcplan::SimOptions {
            noise_sigma: self.noise,
            mass_error: self.mass_error,
            gain_error: self.gain_error,
            sensor_noise: self.sensor_noise,
            delay: self.delay,
            start_error: self.start_error,
            ..options
        }
    }

    /// The options of `smcplan run` that give this model (those that are on).
    pub fn run_args(&self) -> Vec<String> {
        let mut out = vec![];
        let mut add = |name: &str, on: bool, value: String| {
            if on {
                out.push(name.to_string());
                out.push(value);
            }
        };
        add("--noise", self.noise != 0.0, self.noise.to_string());
        add(
            "--mass-error",
            self.mass_error != 0.0,
            self.mass_error.to_string(),
        );
        add(
            "--gain-error",
            self.gain_error != 0.0,
            self.gain_error.to_string(),
        );
        add(
            "--sensor-noise",
            self.sensor_noise != 0.0,
            self.sensor_noise.to_string(),
        );
        add("--delay", self.delay != 0, self.delay.to_string());
        add(
            "--start-error",
            self.start_error != 0.0,
            self.start_error.to_string(),
        );
        out
    }
}
