//! Explanations of unsat answers (`plan --json`'s `explanation`), checked
//! from the outside:
//!
//! - `worlds/unsat-walled.toml` names r1 and goal, at every horizon;
//! - a conflict of two conjuncts among others names exactly those two, as
//!   written;
//! - random conjunctions on a small strip world: the core alone has no plan
//!   up to the horizon, dropping any one of its conjuncts gives one, and a
//!   core said to hold at every horizon has no plan at a longer one either.

mod common;

use common::run::smcplan;
use common::worlds::shipped;
use proptest::prelude::*;
use serde_json::Value;
use smcplan::search::{explain, Explanation};
use smcplan::{Outcome, PlanOptions, World};
use std::time::Duration;

/// A strip of three unit squares a | free | b, one single-integrator robot
/// starting in the middle; the mission is appended.
const STRIP: &str = r#"
[workspace]
bounds = [0.0, 3.0, 0.0, 1.0]
[[region]]
name = "a"
box = [0.0, 1.0, 0.0, 1.0]
[[region]]
name = "b"
box = [2.0, 3.0, 0.0, 1.0]
[[robot]]
name = "r1"
start = [1.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[planner]
max_horizon = 5
[mission]
epsilon = 0.2
"#;

fn strip(formula: &str) -> World {
    let text = format!("{STRIP}formula = \"{formula}\"\n");
    World::from_toml_str(&text, "<strip>", "strip").unwrap_or_else(|e| panic!("{formula}: {e}"))
}

fn plan_json(world: &std::path::Path) -> Value {
    let run = smcplan([
        "plan".as_ref(),
        world.as_os_str(),
        "--json".as_ref(),
        "--timeout".as_ref(),
        "60".as_ref(),
    ]);
    assert_eq!(run.code, Some(1), "stderr: {}", run.stderr);
    serde_json::from_str(&run.stdout).expect("stdout is JSON")
}

#[test]
fn the_walled_goal_is_unreachable_at_every_horizon() {
    let report = plan_json(&shipped("unsat-walled.toml"));
    assert_eq!(report["status"], "unsat");
    let e = &report["explanation"];
    assert_eq!(
        e["unreachable"],
        serde_json::json!([{ "robot": "r1", "region": "goal" }])
    );
    assert_eq!(e["core"], serde_json::json!(["F (r1 in goal)"]));
    assert_eq!(e["all_horizons"], true);
    assert_eq!(e["core_minimal"], true);

    let run = smcplan(["plan".as_ref(), shipped("unsat-walled.toml").as_os_str()]);
    assert!(
        run.stdout.contains("r1 can never reach goal"),
        "{}",
        run.stdout
    );
}

#[test]
fn a_conflict_of_two_conjuncts_names_exactly_those_two() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("conflict.toml");
    let mission = "F (r1 in b) & F (r1 in a) & G !(r1 in a) & G F (r1 in b)";
    // Long enough for the other conjuncts: a, then b forever, by L = 6.
    let text = STRIP.replace("max_horizon = 5", "max_horizon = 10");
    std::fs::write(&path, format!("{text}formula = \"{mission}\"\n")).expect("written");
    let report = plan_json(&path);
    assert_eq!(report["status"], "unsat");
    let e = &report["explanation"];
    assert_eq!(
        e["core"],
        serde_json::json!(["F (r1 in a)", "G !(r1 in a)"])
    );
    assert_eq!(e["unreachable"], serde_json::json!([]));
    assert_eq!(e["all_horizons"], true);
    assert_eq!(e["core_minimal"], true);

    let run = smcplan(["plan".as_ref(), path.as_os_str()]);
    assert!(
        run.stdout
            .contains("these two conjuncts conflict at any horizon: `F (r1 in a)`, `G !(r1 in a)`"),
        "{}",
        run.stdout
    );
}

/// A state conjunct false at the start is refuted at every horizon; a
/// conflict that only the horizon limit makes (a and b both visited, 1.2 m
/// apart at 0.5 m per step) is not claimed for every horizon, and a longer
/// horizon indeed has a plan.
#[test]
fn only_proven_conflicts_hold_at_every_horizon() {
    let world = strip("r1 in b & F (r1 in a)");
    let solved = smcplan::plan(&world, &PlanOptions::default()).expect("no internal error");
    assert!(matches!(solved.outcome, Outcome::Unsat));
    let e = explained(&world, &solved, 5);
    assert_eq!(e.core, Some(vec!["r1 in b".to_string()]));
    assert!(e.all_horizons, "the start is not in b");

    let mission = "F (r1 in a) & G !(r1 in a & r1 in b) & F (r1 in b)";
    let world = strip(mission);
    let options = PlanOptions {
        max_horizon: Some(3),
        ..PlanOptions::default()
    };
    let solved = smcplan::plan(&world, &options).expect("no internal error");
    assert!(matches!(solved.outcome, Outcome::Unsat));
    let e = explained(&world, &solved, 3);
    assert_eq!(
        e.core,
        Some(vec!["F (r1 in a)".to_string(), "F (r1 in b)".to_string()])
    );
    assert!(e.core_minimal);
    assert!(!e.all_horizons);
    assert!(sat(mission, 12), "a longer horizon has a plan");
    assert_eq!(
        e.sentences(),
        ["these two conjuncts conflict up to horizon 3: `F (r1 in a)`, `F (r1 in b)`"]
    );
}

fn explained(world: &World, solved: &smcplan::Solved, horizon: usize) -> Explanation {
    let options = PlanOptions {
        max_horizon: Some(horizon),
        ..PlanOptions::default()
    };
    explain(world, solved, &options, Duration::from_secs(60)).expect("an unsat answer is explained")
}

/// Whether `formula` has a plan on the strip up to `horizon`.
fn sat(formula: &str, horizon: usize) -> bool {
    let world = strip(formula);
    let options = PlanOptions {
        max_horizon: Some(horizon),
        ..PlanOptions::default()
    };
    match smcplan::plan(&world, &options)
        .expect("no internal error")
        .outcome
    {
        Outcome::Sat(_) => true,
        Outcome::Unsat => false,
        Outcome::Unknown { reason } => panic!("{formula}: unknown ({reason})"),
    }
}

fn conjunct() -> impl Strategy<Value = String> {
    let literal = prop_oneof![
        Just("r1 in a".to_string()),
        Just("r1 in b".to_string()),
        Just("!(r1 in a)".to_string()),
        Just("!(r1 in b)".to_string()),
    ];
    (0..6usize, literal.clone(), literal).prop_map(|(shape, p, q)| match shape {
        0 => format!("F ({p})"),
        1 => format!("G ({p})"),
        2 => format!("G F ({p})"),
        3 => format!("X ({p})"),
        4 => format!("({p}) U ({q})"),
        _ => p,
    })
}

fn join(parts: &[String]) -> String {
    if parts.is_empty() {
        return "true".into();
    }
    parts
        .iter()
        .map(|p| format!("({p})"))
        .collect::<Vec<_>>()
        .join(" & ")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn a_core_is_unsat_and_minimal(parts in prop::collection::vec(conjunct(), 2..5)) {
        let mission = parts.join(" & ");
        let world = strip(&mission);
        let solved = smcplan::plan(&world, &PlanOptions::default()).expect("no internal error");
        let horizon = solved.stats.horizon;
        let e = explain(&world, &solved, &PlanOptions::default(), Duration::from_secs(60));
        match solved.outcome {
            Outcome::Sat(_) => prop_assert!(e.is_none()),
            Outcome::Unknown { reason } => panic!("{mission}: unknown ({reason})"),
            Outcome::Unsat => {
                let e = e.expect("an unsat answer is explained");
                let core = e.core.clone().expect("an unsat answer has a core");
                prop_assert!(e.core_minimal);
                prop_assert_eq!(e.horizon, horizon);
                for c in &core {
                    prop_assert!(parts.contains(c), "{} is not a conjunct of {}", c, mission);
                }
                prop_assert!(!sat(&join(&core), horizon), "the core {:?} has a plan", core);
                for k in 0..core.len() {
                    let mut fewer = core.clone();
                    fewer.remove(k);
                    prop_assert!(sat(&join(&fewer), horizon), "{:?} is not minimal", core);
                }
                if e.all_horizons {
                    prop_assert!(!sat(&join(&core), 3 * horizon), "{:?} has a longer plan", core);
                }
            }
        }
    }
}
