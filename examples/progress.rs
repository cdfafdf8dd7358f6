//! Prints the search's per-horizon progress for a world file: where the
//! iterations and certificates of a run are spent, and the programs by the
//! stage that asked for them.
//!
//! `cargo run --release --example progress -- worlds/cross-2.toml [DWELL [TIMEOUT_S]] [--no-relax]`
fn main() {
    let all: Vec<String> = std::env::args().skip(1).collect();
    let no_relax = all.iter().any(|a| a == "--no-relax");
    let mut args = all.into_iter().filter(|a| a != "--no-relax");
    let Some(path) = args.next() else {
        eprintln!("usage: progress WORLD.toml [DWELL [TIMEOUT_S]] [--no-relax]");
        std::process::exit(2);
    };
    let mut world = match smcplan::World::from_file(&path) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Some(d) = args.next().and_then(|d| d.parse().ok()).filter(|&d| d > 0) {
        world = world.with_dwell(d).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(2);
        });
    }
    let options = smcplan::PlanOptions {
        timeout: args
            .next()
            .and_then(|s| s.parse().ok())
            .map(std::time::Duration::from_secs_f64),
        no_relax,
        ..smcplan::PlanOptions::default()
    };
    match smcplan::plan(&world, &options) {
        Ok(solved) => {
            println!("horizon  iterations  certificates  elapsed[s]  ended");
            for p in &solved.stats.progress {
                println!(
                    "{:>7}  {:>10}  {:>12}  {:>10.3}  {}",
                    p.horizon, p.iterations, p.certificates, p.elapsed_seconds, p.ended
                );
            }
            println!(
                "total {:.3} s, {} LPs, final LP {:.4} s",
                solved.stats.total_seconds, solved.stats.lp_solves, solved.stats.final_lp_seconds
            );
            println!("purpose              programs  seconds");
            for p in &solved.stats.programs_by_purpose {
                println!(
                    "{:<19}  {:>8}  {:>7.3}",
                    p.purpose.name(),
                    p.programs,
                    p.seconds
                );
            }
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(3);
        }
    }
}
