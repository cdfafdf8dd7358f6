//! `smcplan render`: the figure of a recorded run, from its MCAP log.

use crate::common::{EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_OK};
use smcplan::log::LogError;
use smcplan::render::{render_log, Format, RenderError, RenderOptions};
use smcplan::Log;
use std::path::PathBuf;

/// Arguments of `smcplan render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// The log (an MCAP file written by `smcplan run`).
    log: PathBuf,
    /// The figure to write: `.svg` or `.png`, by extension [default: the
    /// log's path with `.svg`].
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// One panel per robot, each with only that robot's trajectories (as the
    /// paper's Fig. 3), instead of every robot in one panel.
    #[arg(long)]
    per_robot: bool,
    /// Width in pixels [default: 800, or 380 per panel column with --per-robot].
    #[arg(long, value_name = "PX")]
    width: Option<u32>,
    /// Height in pixels [default: what gives both axes the same scale].
    #[arg(long, value_name = "PX")]
    height: Option<u32>,
    /// Also outline the convex cells the planner used.
    #[arg(long)]
    cells: bool,
    /// Replace the title (default: the world's name and the recorded verdict).
    #[arg(long, value_name = "TEXT")]
    title: Option<String>,
    /// Print one JSON object (output path, format, size, robots, panels) instead of text.
    #[arg(long)]
    json: bool,
}

/// `smcplan render`.
pub fn run(args: &RenderArgs) -> u8 {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| args.log.with_extension("svg"));
    // The output name first: a wrong extension is reported before the log is read.
    if let Err(e) = Format::from_path(&output) {
        eprintln!("error: {e}");
        return EXIT_BAD_INPUT;
    }
    let log = match Log::open(&args.log) {
        Ok(l) => l,
        Err(LogError::Io { path, message }) => {
            eprintln!(
                "error: {}: cannot read the log ({message}); check the path: give an MCAP log written by `smcplan run`",
                path.display()
            );
            return EXIT_BAD_INPUT;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let options = RenderOptions {
        per_robot: args.per_robot,
        width: args.width,
        height: args.height,
        cells: args.cells,
        title: args.title.clone(),
    };
    match render_log(&log, &options, &output) {
        Ok(figure) => {
            if args.json {
                // Serialising plain data cannot fail.
                let json = serde_json::to_string_pretty(&figure).expect("figure serialises");
                println!("{json}");
            } else {
                println!(
                    "figure: {} ({} × {} px, {} robot{}, {} panel{})",
                    figure.output.display(),
                    figure.width,
                    figure.height,
                    figure.robots,
                    if figure.robots == 1 { "" } else { "s" },
                    figure.panels,
                    if figure.panels == 1 { "" } else { "s" },
                );
            }
            EXIT_OK
        }
        Err(e @ RenderError::Draw(_)) => {
            eprintln!("error: {e}");
            EXIT_INTERNAL
        }
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_BAD_INPUT
        }
    }
}
