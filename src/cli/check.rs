//! `smcplan check`: the verdict of a recorded run, recomputed from its MCAP
//! log alone.

use crate::common::{verdict_exit, EXIT_BAD_INPUT};
use smcplan::Log;
use std::path::PathBuf;

/// Arguments of `smcplan check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// The log (an MCAP file written by `smcplan run`).
    pub log: PathBuf,
    /// Print one JSON object (the verdict) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `smcplan check`.
pub fn run(args: &CheckArgs) -> u8 {
    let log = match Log::open(&args.log) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let verdict = match log.verdict() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let agrees = log.recorded_verdict.as_ref() == Some(&verdict);
    if args.json {
        let out = serde_json::json!({
            "log": args.log.display().to_string(),
            "satisfied": verdict.satisfied(),
            "robustness": verdict.robustness.value,
            "agrees_with_recorded": agrees,
            "verdict": verdict,
        });
        println!("{out:#}");
    } else {
        print!("{verdict}");
        match &log.recorded_verdict {
            Some(_) if agrees => println!("  (the same verdict as recorded in the log)"),
            Some(v) => println!(
                "  note: the log recorded a different verdict ({}); the one above is recomputed from the recorded states",
                if v.satisfied() { "satisfied" } else { "violated" }
            ),
            None => println!("  note: the log holds no readable recorded verdict"),
        }
    }
    verdict_exit(&verdict)
}
