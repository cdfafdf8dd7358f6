//! Time budgets hold on any input, checked by behaviour rather than by the
//! clock: a spent budget gives an honest `unknown` before any pre-search
//! work (the earliest-arrival programs, the proposals), a budget that began
//! before the search (while the world was read) counts, and the command
//! line answers a world of many small regions under a tiny budget without
//! a crash.

mod common;

use common::run::smcplan;
use serde_json::Value;
use smcplan::{Outcome, PlanOptions, World};
use std::fmt::Write;
use std::time::{Duration, Instant};

/// A world of `n` small square regions on a grid of unit squares, one
/// single-integrator robot, mission `F (r1 in g1)`.
fn many_regions(n: usize) -> String {
    let nx = ((n as f64).sqrt().ceil() as usize).max(2);
    let ny = n.div_ceil(nx);
    let mut t = format!("[workspace]\nbounds = [0.0, {nx}.0, 0.0, {ny}.0]\n");
    for k in 0..n {
        let (x, y) = ((k % nx) as f64, (k / nx) as f64);
        write!(
            t,
            "[[region]]\nname = \"g{k}\"\nbox = [{}, {}, {}, {}]\n",
            x + 0.3,
            x + 0.7,
            y + 0.3,
            y + 0.7
        )
        .expect("writing to a String cannot fail");
    }
    t.push_str(
        "[[robot]]\nname = \"r1\"\nstart = [0.1, 0.1]\ndynamics = { integrators = 1, dt = 0.5 }\n\
         u_max = 1.0\nx_max = 1.0\n[mission]\nepsilon = 0.2\nformula = \"F (r1 in g1)\"\n",
    );
    t
}

fn world(n: usize) -> World {
    World::from_toml_str(&many_regions(n), "<many>", "many").expect("a valid world")
}

fn assert_stopped_before_any_program(options: &PlanOptions, world: &World) {
    let solved = smcplan::plan(world, options).expect("no internal error");
    match &solved.outcome {
        Outcome::Unknown { reason } => assert!(reason.contains("time budget"), "{reason}"),
        other => panic!("a spent budget must give unknown, not {other:?}"),
    }
    assert_eq!(solved.stats.lp_solves, 0, "no program after the deadline");
    assert_eq!(solved.stats.iterations, 0, "no proposal after the deadline");
    assert_eq!(solved.stats.reachability_cuts, 0);
}

#[test]
fn a_zero_budget_is_unknown_before_any_work() {
    let w = world(200);
    let options = PlanOptions {
        timeout: Some(Duration::ZERO),
        ..PlanOptions::default()
    };
    assert_stopped_before_any_program(&options, &w);
}

#[test]
fn time_spent_before_the_search_counts() {
    let w = world(200);
    // The budget began a minute ago (as if reading the world took that
    // long) and was 30 s: it is spent before the search starts.
    let Some(started) = Instant::now().checked_sub(Duration::from_secs(60)) else {
        // A monotonic clock less than a minute old cannot say "a minute
        // ago"; the zero budget above covers the same path.
        return;
    };
    let options = PlanOptions {
        timeout: Some(Duration::from_secs(30)),
        budget_start: Some(started),
        ..PlanOptions::default()
    };
    assert_stopped_before_any_program(&options, &w);

    // The same budget from now answers.
    let options = PlanOptions {
        timeout: Some(Duration::from_secs(60)),
        ..PlanOptions::default()
    };
    let solved = smcplan::plan(&w, &options).expect("no internal error");
    assert!(matches!(solved.outcome, Outcome::Sat(_)));
}

#[test]
fn many_regions_under_a_tiny_budget_answer_without_a_crash() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("many.toml");
    std::fs::write(&path, many_regions(300)).expect("written");
    let run = smcplan([
        "plan".as_ref(),
        path.as_os_str(),
        "--json".as_ref(),
        "--timeout".as_ref(),
        "0.001".as_ref(),
    ]);
    assert!(!run.stderr.contains("panicked"), "{}", run.stderr);
    let report: Value = serde_json::from_str(&run.stdout).expect("stdout is JSON");
    match report["status"].as_str() {
        Some("unknown") => {
            assert_eq!(run.code, Some(1));
            let reason = report["reason"].as_str().expect("a reason");
            assert!(reason.contains("time budget"), "{reason}");
        }
        Some("sat") => assert_eq!(run.code, Some(0)),
        other => panic!("status {other:?}, stderr: {}", run.stderr),
    }
    assert!(report["cells"].as_array().map_or(0, Vec::len) > 300);
}
