//! `smcplan merge`: the shard files of a campaign (`validate --shard I/N`,
//! run anywhere) combined into the file the unsharded campaign writes, byte
//! for byte. The files are untrusted (they come back from other machines):
//! a damaged or mismatched one is bad input, named, and nothing is written.

use crate::common::{write_output, EXIT_BAD_INPUT, EXIT_INTERNAL};
use crate::validate::{campaign_exit, campaign_text, print_campaign};
use smcplan::campaign;
use smcplan::campaign::file::{self, ShardFile};
use std::path::PathBuf;

/// Arguments of `smcplan merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shard files (`validate --shard I/N --out FILE`), one per shard, in any order.
    #[arg(required = true, value_name = "FILES")]
    files: Vec<PathBuf>,
    /// Print the merged campaign as JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Also write the merged campaign to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Draw the distribution of ρ over all trials to FILE (`.svg` or `.png`).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// `smcplan merge`.
pub fn run(args: &MergeArgs) -> u8 {
    if let Some(plot) = &args.plot {
        if let Err(e) = smcplan::render::Format::from_path(plot) {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    }
    let mut shards = vec![];
    for path in &args.files {
        let name = path.display().to_string();
        let parsed = std::fs::read(path)
            .map_err(|e| format!("cannot read it ({e}); check the path"))
            .and_then(|bytes| file::parse(&bytes));
        match parsed {
            Ok(file) => shards.push(ShardFile { name, file }),
            Err(e) => {
                eprintln!("error: {name}: {e}");
                return EXIT_BAD_INPUT;
            }
        }
    }
    let mut merged = match file::merge(&shards) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    if let Some(path) = &args.plot {
        if let Err(e) =
            campaign::figure::write(&merged.world, &merged.records, &merged.summary, path)
        {
            eprintln!("error: {e}");
            return EXIT_INTERNAL;
        }
        merged.plot = Some(path.display().to_string());
        merged = merged.sealed();
    }
    let text = campaign_text(&merged);
    if let Some(out) = &args.out {
        if !write_output(out, text.as_bytes()) {
            return EXIT_BAD_INPUT;
        }
    }
    if args.json {
        print!("{text}");
    } else {
        print_campaign(&merged, None);
    }
    campaign_exit(&merged)
}
