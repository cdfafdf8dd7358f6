//! The one way the tests run the built `smcplan` binary, so that every test
//! sees its exit code and output the same way.

use std::ffi::OsStr;
use std::path::Path;
use std::process::Command;

/// What a run of the binary did (its output decoded as UTF-8, lossily).
pub struct Run {
    /// The exit code; `None` when a signal ended the process.
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// The built binary, for a test that spawns it or pipes its streams itself.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_smcplan"))
}

/// Runs `smcplan ARGS` from the crate's root (where `worlds/` and
/// `tests/worlds/` are) and waits for it.
pub fn smcplan<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    smcplan_in(args, env!("CARGO_MANIFEST_DIR"))
}

/// Runs `smcplan ARGS` from the folder `cwd` (relative output paths such as
/// the default `logs/` land there) and waits for it.
pub fn smcplan_in<I, S>(args: I, cwd: impl AsRef<Path>) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let output = command()
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the smcplan binary runs");
    Run {
        code: output.status.code(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}
