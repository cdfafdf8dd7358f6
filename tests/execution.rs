//! Execution in physics and the verdict: shipped worlds planned, executed and
//! checked again from their logs; disturbances and an inter-sample corner cut
//! reported with robot and time; plans that do not fit a world refused.

mod common;

use common::worlds::{shipped, shipped_dir, Corner};
use smcplan::log::{write_run, Log, Run};
use smcplan::plan::RobotPlan;
use smcplan::sim::Violated;
use smcplan::{execute, verdict, Plan, PlanOptions, SimError, SimOptions, World};

/// Without a plan (unsat).
const SKIPPED: &[&str] = &["unsat-walled"];

fn shipped_world(name: &str) -> World {
    World::from_file(shipped(&format!("{name}.toml"))).expect("shipped worlds load")
}

fn plan_of(world: &World) -> Plan {
    smcplan::plan(world, &PlanOptions::default())
        .expect("planning works")
        .expect_sat()
        .expect("shipped worlds are sat")
}

#[test]
fn shipped_worlds_execute_and_their_logs_agree() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut names: Vec<String> = std::fs::read_dir(shipped_dir())
        .expect("worlds/ is there")
        .filter_map(|e| {
            let p = e.ok()?.path();
            if p.extension()? != "toml" {
                return None;
            }
            Some(p.file_stem()?.to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut ran = 0;
    for name in &names {
        if SKIPPED.contains(&name.as_str()) {
            continue;
        }
        let world = shipped_world(name);
        let plan = plan_of(&world);
        let execution = execute(&world, &plan, &SimOptions::default()).expect("the plan fits");
        let v = verdict(&world, &execution);
        println!("{v}");
        assert!(v.satisfied(), "{name} must be satisfied:\n{v}");
        // Tracking is on: the executed samples stay close to the plan until
        // something (a contact) stops a robot.
        if v.violations.is_empty() {
            for r in &v.robots {
                assert!(r.max_tracking_error.value < 0.01, "{name}: {r:?}");
            }
        }
        let path = dir.path().join(format!("{name}.mcap"));
        let run = Run {
            world: &world,
            plan: &plan,
            execution: &execution,
            verdict: &v,
            stats: None,
        };
        write_run(&run, Some(&path), None).expect("the log is written");
        let log = Log::open(&path).expect("the log reads back");
        assert_eq!(log.recorded_verdict.as_ref(), Some(&v), "{name}");
        assert_eq!(log.verdict().expect("the log is complete"), v, "{name}");
        ran += 1;
    }
    assert!(ran >= 5, "only {ran} shipped worlds ran");
}

/// The corner world with its one robot, which must reach the goal.
fn corner() -> String {
    Corner {
        home: false,
        r2: false,
        mission: r#"formula = "F (r1 in goal)""#,
    }
    .text()
}

/// A first-order plan through `points` (one per sample), then at rest:
/// the last point is repeated and the loop is that last, still step.
fn first_order_plan(world: &World, points: &[[f64; 2]]) -> Plan {
    let robot = common::robot_plan(world, 0, points);
    Plan {
        horizon: robot.states.len() - 1,
        loop_start: Some(robot.states.len() - 1),
        dt: world.robots[0].dt,
        robots: vec![robot],
    }
}

#[test]
fn a_corner_cut_between_samples_is_a_violation_between_those_samples() {
    let world = World::from_toml_str(&corner(), "<corner>", "corner").expect("world loads");
    // Sample 1 is 0.15 m west of the block, sample 2 0.25 m above it; the
    // straight segment between them (t = 0.5 … 1.0 s) clips the block's
    // corner (1, 2) with the footprint for t in (0.65, 0.69) s.
    let plan = first_order_plan(&world, &[[0.5, 1.5], [0.8, 1.9], [1.3, 2.3], [2.25, 2.75]]);
    smcplan::plan::verify(&world, &plan).expect("every sample is fine: the re-check passes");
    let execution = execute(&world, &plan, &SimOptions::default()).expect("the plan fits");
    let v = verdict(&world, &execution);
    println!("{v}");
    assert!(!v.satisfied());
    let cut = v
        .violations
        .iter()
        .find(|x| {
            x.what
                == Violated::Obstacle {
                    obstacle: "block".into(),
                }
        })
        .expect("the corner cut is reported");
    assert_eq!(cut.robot, "r1");
    assert!(cut.between_samples, "{cut:?}");
    assert_eq!(cut.after_sample, 1, "{cut:?}");
    assert!(cut.start > 0.5 && cut.end < 1.0, "{cut:?}");
    assert!(cut.start <= cut.worst_time && cut.worst_time <= cut.end);
    let text = v.to_string();
    assert!(text.contains("r1: contact with obstacle block"), "{text}");
    assert!(text.contains("between samples 1 and 2"), "{text}");
}

#[test]
fn a_safe_hand_made_plan_is_satisfied_and_tracked() {
    let world = World::from_toml_str(&corner(), "<corner>", "corner").expect("world loads");
    let plan = first_order_plan(&world, &[[0.5, 1.5], [0.5, 2.3], [1.5, 2.6], [2.4, 2.75]]);
    smcplan::plan::verify(&world, &plan).expect("a valid plan");
    let execution = execute(&world, &plan, &SimOptions::default()).expect("the plan fits");
    let v = verdict(&world, &execution);
    assert!(v.satisfied(), "{v}");
    assert!(v.robots[0].max_tracking_error.value < 0.01, "{v}");
    let clearance = v.robots[0]
        .min_obstacle_clearance
        .as_ref()
        .expect("an obstacle");
    assert!(clearance.value > 0.2, "{clearance:?}");
    assert!(v.to_string().contains("SATISFIED"));
}

#[test]
fn strong_noise_is_reported_with_robot_and_time() {
    let world = shipped_world("fig1-visit-1");
    let plan = plan_of(&world);
    let options = SimOptions {
        noise_sigma: 3.0,
        seed: 7,
        ..SimOptions::default()
    };
    let execution = execute(&world, &plan, &options).expect("the plan fits");
    let v = verdict(&world, &execution);
    println!("{v}");
    assert!(!v.satisfied());
    assert!(!v.violations.is_empty(), "{v}");
    for x in &v.violations {
        assert_eq!(x.robot, "r1");
        assert!(0.0 <= x.start && x.start <= x.worst_time && x.worst_time <= x.end);
        assert!(x.end <= v.duration + 1e-9);
    }
    assert!(v.to_string().contains("r1: "));
    // The same seed gives the same run.
    let again = verdict(&world, &execute(&world, &plan, &options).expect("fits"));
    assert_eq!(again, v);
    // Without noise the same plan is satisfied.
    let calm = verdict(
        &world,
        &execute(&world, &plan, &SimOptions::default()).expect("fits"),
    );
    assert!(calm.satisfied(), "{calm}");
}

#[test]
fn the_loop_is_executed_again_and_closes() {
    let world = shipped_world("fig1-visit-1");
    let plan = plan_of(&world);
    let k = plan.loop_start.expect("fig1-visit-1 plans a loop");
    let l = plan.horizon;
    let options = SimOptions {
        loops: 3,
        ..SimOptions::default()
    };
    let execution = execute(&world, &plan, &options).expect("fits");
    assert_eq!(execution.samples(), l + 1 + 3 * (l - k + 1));
    let v = verdict(&world, &execution);
    assert!(v.satisfied(), "{v}");
    let closure = v.robots[0].loop_closure_error.expect("a loop");
    assert!(closure < 0.01, "loop-closure error {closure}");
    let none = execute(
        &world,
        &plan,
        &SimOptions {
            loops: 0,
            ..SimOptions::default()
        },
    )
    .expect("fits");
    assert_eq!(none.samples(), l + 1);
}

#[test]
fn plans_that_do_not_fit_the_world_are_refused() {
    let world = World::from_toml_str(&corner(), "<corner>", "corner").expect("world loads");
    let plan = first_order_plan(&world, &[[0.5, 1.5], [0.5, 2.3]]);
    let mut renamed = plan.clone();
    renamed.robots[0].name = "r9".into();
    let mut wider = plan.clone();
    for x in &mut wider.robots[0].states {
        x.extend([0.0, 0.0]);
    }
    let mut two = plan.clone();
    two.robots.push(plan.robots[0].clone());
    let mut slower = plan.clone();
    slower.dt = 1.0;
    for bad in [renamed, wider, two, slower] {
        match execute(&world, &bad, &SimOptions::default()) {
            Err(SimError::PlanMismatch(m)) => println!("refused: {m}"),
            other => panic!("expected a mismatch, got {other:?}"),
        }
    }
    let bad_rate = SimOptions {
        rate: 0.0,
        ..SimOptions::default()
    };
    assert!(matches!(
        execute(&world, &plan, &bad_rate),
        Err(SimError::BadOptions(_))
    ));
}

#[test]
fn a_chain_of_three_integrators_is_tracked_through_its_actuator() {
    let text = corner()
        .replace("integrators = 1", "integrators = 3")
        .replace("F (r1 in goal)", "G !(r1 in block)")
        .replace("start = [0.5, 1.5]", "start = [0.5, 2.5]");
    let world = World::from_toml_str(&text, "<corner-3>", "corner-3").expect("world loads");
    let robot = &world.robots[0];
    assert_eq!(robot.state_dim(), 6);
    // Jerk up, down, down, up: the robot speeds up along x and comes to rest;
    // then a still step that closes the loop.
    let jerks = [0.4, -0.4, -0.4, 0.4, 0.0];
    let mut states = vec![robot.x0.iter().copied().collect::<Vec<f64>>()];
    let mut inputs = vec![];
    for j in jerks {
        let x = states.last().expect("a state").clone();
        let u = vec![j, 0.5 * j];
        let next: Vec<f64> = (0..6)
            .map(|r| {
                (0..6).map(|c| robot.a[(r, c)] * x[c]).sum::<f64>()
                    + (0..2).map(|c| robot.b[(r, c)] * u[c]).sum::<f64>()
            })
            .collect();
        inputs.push(u);
        states.push(next);
    }
    let positions: Vec<[f64; 2]> = states.iter().map(|x| [x[0], x[1]]).collect();
    let plan = Plan {
        horizon: jerks.len(),
        loop_start: Some(jerks.len()),
        dt: robot.dt,
        robots: vec![RobotPlan {
            name: "r1".into(),
            cells: positions
                .iter()
                .map(|&p| world.cell_at(p).expect("free space"))
                .collect(),
            labels: positions.iter().map(|_| vec![]).collect(),
            states,
            inputs,
            positions,
        }],
    };
    smcplan::plan::verify(&world, &plan).expect("a valid plan");
    let execution = execute(&world, &plan, &SimOptions::default()).expect("fits");
    assert_eq!(execution.robots[0].frames[0].state.len(), 6);
    let v = verdict(&world, &execution);
    assert!(v.satisfied(), "{v}");
    assert!(v.robots[0].max_tracking_error.value < 1e-3, "{v}");
}
