//! Prints the search's per-horizon progress for a world file: where the
//! iterations and certificates of a run are spent, and the programs by the
//! stage that asked for them.
//!
//! With `--loop-families`, also the certificates that name a loop start,
//! per horizon, and how many route timings they come from: the same
//! guards once the loop start and the latest other guard (most often the
//! step the goal is entered) are left out.
//!
//! `cargo run --release --example progress -- worlds/cross-2.toml [DWELL [TIMEOUT_S]] [--no-relax] [--loop-families]`
use smcplan::search::convex::Guard;
use std::collections::{BTreeMap, HashSet};

fn main() {
    let all: Vec<String> = std::env::args().skip(1).collect();
    let no_relax = all.iter().any(|a| a == "--no-relax");
    let loop_families = all.iter().any(|a| a == "--loop-families");
    let mut args = all
        .into_iter()
        .filter(|a| a != "--no-relax" && a != "--loop-families");
    let Some(path) = args.next() else {
        eprintln!("usage: progress WORLD.toml [DWELL [TIMEOUT_S]] [--no-relax] [--loop-families]");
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
        record_certificates: loop_families,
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
            if loop_families {
                print_loop_families(&solved.learnt);
            }
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(3);
        }
    }
}

/// Per horizon, the certificates with a loop closure there, and their
/// route timings: the guards without the loop closure and without the
/// latest of the others.
fn print_loop_families(learnt: &[smcplan::search::Learnt]) {
    let mut by_horizon: BTreeMap<usize, (usize, HashSet<Vec<Guard>>)> = BTreeMap::new();
    for cert in learnt {
        let Some((horizon, _)) = smcplan::search::convex::loop_closure(&cert.guards) else {
            continue;
        };
        let mut route: Vec<Guard> = cert
            .guards
            .iter()
            .filter(|g| !matches!(g, Guard::LoopClosure { .. }))
            .copied()
            .collect();
        // Certificates list their guards in their proposals' orders, and a
        // guard has no order of its own: its step and its text give one,
        // so that of two guards at the latest step the same one goes.
        route.sort_by_key(|g| (g.time(), format!("{g:?}")));
        route.pop();
        let entry = by_horizon.entry(horizon).or_default();
        entry.0 += 1;
        entry.1.insert(route);
    }
    println!("horizon  loop certificates  route timings");
    for (horizon, (certificates, routes)) in by_horizon {
        println!("{horizon:>7}  {certificates:>17}  {:>13}", routes.len());
    }
}
