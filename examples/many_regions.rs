//! Where the time goes before the search on a world of many small regions:
//! generates a grid of N tiny square regions (one per unit square, 0.4 m
//! wide) with a one-robot mission `F (r1 in g1)`, then times loading (the
//! decomposition's stages, the lone robot's hulls), the encoding's first
//! horizon and a whole `plan` under a time budget.
//!
//! `cargo run --release --example many_regions -- [N [TIMEOUT_S]]`
//! (default N = 3000, TIMEOUT_S = 5).

use smcplan::search::encode::Encoding;
use smcplan::world::cells::{decompose_timed, hulls};
use smcplan::{PlanOptions, World};
use std::fmt::Write;
use std::time::{Duration, Instant};

/// The world text: `n` regions on a grid of unit squares about 6:5 wide.
fn world_text(n: usize) -> String {
    let nx = ((n as f64 * 1.2).sqrt().ceil() as usize).max(1);
    let ny = n.div_ceil(nx);
    let mut t = format!("[workspace]\nbounds = [0.0, {nx}.0, 0.0, {ny}.0]\n");
    for k in 0..n {
        let (x, y) = ((k % nx) as f64, (k / nx) as f64);
        // Writing to a String cannot fail.
        let _ = write!(
            t,
            "[[region]]\nname = \"g{k}\"\nbox = [{}, {}, {}, {}]\n",
            x + 0.3,
            x + 0.7,
            y + 0.3,
            y + 0.7
        );
    }
    t.push_str(
        "[[robot]]\nname = \"r1\"\nstart = [0.1, 0.1]\ndynamics = { integrators = 1, dt = 0.5 }\n\
         u_max = 1.0\nx_max = 1.0\n[mission]\nepsilon = 0.2\nformula = \"F (r1 in g1)\"\n\
         [planner]\nmax_horizon = 10\n",
    );
    t
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(3000);
    let timeout: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(5.0);
    let text = world_text(n);

    let t0 = Instant::now();
    let world = match World::from_toml_str(&text, "<generated>", "many-regions") {
        Ok(w) => w,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let load = t0.elapsed().as_secs_f64();
    println!(
        "{n} regions: {} cells, {} hulls; load {load:.3} s",
        world.cells.len(),
        world.hulls.len()
    );

    let obstacles: Vec<_> = world.obstacles.iter().map(|a| a.polygon.clone()).collect();
    let regions: Vec<_> = world.regions.iter().map(|a| a.polygon.clone()).collect();
    let (cells, times) =
        decompose_timed(world.workspace, &obstacles, &regions, world.planner.margin);
    for (stage, seconds) in &times.stages {
        println!("  decompose / {stage:<10} {seconds:.3} s");
    }
    let t = Instant::now();
    let _ = hulls(&cells, &obstacles, &regions, world.planner.margin);
    println!(
        "  hulls                  {:.3} s",
        t.elapsed().as_secs_f64()
    );

    let t = Instant::now();
    let mut enc = Encoding::new(&world);
    let new = t.elapsed().as_secs_f64();
    let t = Instant::now();
    enc.add_horizon(1);
    println!(
        "  encoding: new {new:.3} s, horizon 1 {:.3} s",
        t.elapsed().as_secs_f64()
    );

    let options = PlanOptions {
        timeout: Some(Duration::from_secs_f64(timeout)),
        ..PlanOptions::default()
    };
    let t = Instant::now();
    match smcplan::plan(&world, &options) {
        Ok(solved) => println!(
            "  plan with a {timeout} s budget: {} after {:.3} s (horizon {})",
            match solved.outcome {
                smcplan::Outcome::Sat(_) => "sat".to_string(),
                smcplan::Outcome::Unsat => "unsat".to_string(),
                smcplan::Outcome::Unknown { reason } => format!("unknown ({reason})"),
            },
            t.elapsed().as_secs_f64(),
            solved.stats.horizon
        ),
        Err(e) => println!("  plan: {e}"),
    }
}
