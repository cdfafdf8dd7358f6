//! Robots with explicit discrete-time `A`, `B` that are not an integrator
//! chain are planned, executed, logged, checked and drawn like chains: the
//! shipped drag world end to end through the binary, its executed samples
//! against the plan, and random stable drag models planned and run.

mod common;

use common::run::smcplan;
use common::worlds::shipped;
use proptest::prelude::*;
use serde_json::Value;
use smcplan::{execute, verdict, Outcome, Plan, PlanOptions, SimOptions, World};

/// How far (m, ∞-norm) an executed sample may be from the planned position.
/// Without disturbances the only error is the physics' integration: rapier's
/// semi-implicit Euler step moves the body by h·v(t + h) instead of the
/// integral of the velocity, a bias of about h/2 · |acceleration| per unit
/// time (h = 0.01 s, accelerations below 0.5 m/s² here) that the PD feedback
/// holds to well under a millimetre. 2 mm is far below the planner's margin
/// δ = 0.05 m, so a sample this close keeps the plan's labels and clearances.
const SAMPLE_TOLERANCE: f64 = 2e-3;

/// The largest distance between the executed and the planned positions at
/// the executed samples, over every robot.
fn sample_error(world: &World, plan: &Plan, options: &SimOptions) -> f64 {
    let execution = execute(world, plan, options).expect("the plan fits its world");
    let mut worst: f64 = 0.0;
    for (i, rp) in plan.robots.iter().enumerate() {
        for (s, &j) in execution.schedule.samples.iter().enumerate() {
            let (p, q) = (execution.sample_position(i, s), rp.positions[j]);
            worst = worst.max((p[0] - q[0]).abs()).max((p[1] - q[1]).abs());
        }
    }
    worst
}

#[test]
fn the_drag_world_runs_and_its_log_checks_and_draws() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let log = dir.path().join("drag.mcap");
    let world = shipped("drag-reach.toml");
    let run = smcplan([
        "run",
        world.to_str().expect("a UTF-8 path"),
        "--log",
        log.to_str().expect("a UTF-8 path"),
        "--json",
    ]);
    assert_eq!(run.code, Some(0), "{}\n{}", run.stdout, run.stderr);
    let ran: Value = serde_json::from_str(&run.stdout).expect("one JSON object");
    assert_eq!(ran["satisfied"], true, "{ran}");
    let check = smcplan(["check", log.to_str().expect("a UTF-8 path"), "--json"]);
    assert_eq!(check.code, Some(0), "{}\n{}", check.stdout, check.stderr);
    let checked: Value = serde_json::from_str(&check.stdout).expect("one JSON object");
    assert_eq!(checked["satisfied"], true, "{checked}");
    assert_eq!(checked["agrees_with_recorded"], true, "{checked}");
    assert_eq!(checked["verdict"], ran["verdict"], "the same verdict");
    let figure = dir.path().join("drag.svg");
    let render = smcplan([
        "render",
        log.to_str().expect("a UTF-8 path"),
        "-o",
        figure.to_str().expect("a UTF-8 path"),
    ]);
    assert_eq!(render.code, Some(0), "{}\n{}", render.stdout, render.stderr);
    let svg = std::fs::read_to_string(&figure).expect("the figure is written");
    assert!(svg.contains("<svg"), "not an SVG");
}

#[test]
fn the_drag_world_is_tracked_at_its_samples() {
    let world = World::from_file(shipped("drag-reach.toml")).expect("the shipped world loads");
    let plan = smcplan::plan(&world, &PlanOptions::default())
        .expect("planning works")
        .expect_sat()
        .expect("the drag world has a plan");
    let options = SimOptions::default();
    let execution = execute(&world, &plan, &options).expect("the plan fits");
    let v = verdict(&world, &execution);
    assert!(v.satisfied(), "{v}");
    assert_eq!(execution.robots[0].order, None, "not a chain");
    let error = sample_error(&world, &plan, &options);
    println!("drag-reach: largest sample tracking error {error:.3e} m");
    assert!(error < SAMPLE_TOLERANCE, "{error} m");
    // The figure the verdict reports is the same quantity, against the
    // reference, which passes through the planned samples.
    assert!((v.robots[0].max_sample_tracking_error - error).abs() < 1e-12);
    // Open loop, the integration bias is not corrected: the samples drift
    // further, so the feedback is what holds them.
    let open = SimOptions {
        open_loop: true,
        ..SimOptions::default()
    };
    assert!(sample_error(&world, &plan, &open) > error);
}

/// A world around a block with one robot of drag dynamics per axis a:
/// p⁺ = p + c_a v + e_a u, v⁺ = g_a v + b_a u, the state in either order.
fn drag_world(axes: [[f64; 4]; 2], u_max: f64, velocity_first: bool) -> String {
    // Rows of A and B for the state [x, y, vx, vy].
    let [[c0, e0, g0, b0], [c1, e1, g1, b1]] = axes;
    let mut a = [
        [1.0, 0.0, c0, 0.0],
        [0.0, 1.0, 0.0, c1],
        [0.0, 0.0, g0, 0.0],
        [0.0, 0.0, 0.0, g1],
    ];
    let mut b = [[e0, 0.0], [0.0, e1], [b0, 0.0], [0.0, b1]];
    let mut position = [0, 1];
    if velocity_first {
        // State [vx, vy, x, y]: swap the halves of rows and columns.
        let perm = [2, 3, 0, 1];
        let old = a;
        for r in 0..4 {
            for c in 0..4 {
                a[r][c] = old[perm[r]][perm[c]];
            }
        }
        let old = b;
        for r in 0..4 {
            b[r] = old[perm[r]];
        }
        position = [2, 3];
    }
    let rows = |m: &[[f64; 4]]| {
        m.iter()
            .map(|r| format!("[{}, {}, {}, {}]", r[0], r[1], r[2], r[3]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let b_rows = b
        .iter()
        .map(|r| format!("[{}, {}]", r[0], r[1]))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        r#"# random drag dynamics
[workspace]
bounds = [0, 3, 0, 2]

[[obstacle]]
name = "block"
box = [1.2, 1.8, 0, 1.2]

[[region]]
name = "goal"
box = [2.2, 3, 0, 0.8]

[[robot]]
name = "r1"
start = [0.4, 0.4]
dynamics = {{ A = [{}], B = [{b_rows}], position = [{}, {}], dt = 0.5 }}
u_max = {u_max}
x_max = 1.0

[mission]
epsilon = 0.2
formula = "!(r1 in block) U (r1 in goal)"

[planner]
max_horizon = 40
timeout_s = 30
"#,
        rows(&a),
        position[0],
        position[1]
    )
}

/// One axis: c (position per velocity and step), e (position per input),
/// g (velocity kept per step, the drag), b (velocity per input).
fn axis() -> impl Strategy<Value = [f64; 4]> {
    (0.3..0.6f64, 0.0..0.1f64, 0.5..0.95f64, 0.3..0.8f64).prop_map(|(c, e, g, b)| [c, e, g, b])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// Planning and then running a random stable drag model gives a
    /// satisfied run tracked within the tolerance, or the planner's own
    /// answer that there is no plan; never a panic or an execution error.
    #[test]
    fn random_drag_models_plan_and_run(
        x in axis(),
        y in axis(),
        u_max in 0.15..0.4f64,
        velocity_first in any::<bool>(),
    ) {
        let text = drag_world([x, y], u_max, velocity_first);
        let world = World::from_toml_str(&text, "<drag>", "drag").expect("the world loads");
        let solved = smcplan::plan(&world, &PlanOptions::default()).expect("planning works");
        match solved.outcome {
            Outcome::Sat(plan) => {
                let options = SimOptions::default();
                let execution = execute(&world, &plan, &options).expect("a planned plan fits");
                let v = verdict(&world, &execution);
                prop_assert!(v.satisfied(), "{}\n{v}", text);
                let error = sample_error(&world, &plan, &options);
                prop_assert!(error < SAMPLE_TOLERANCE, "{error} m\n{}", text);
                println!("sat at L = {}, sample error {error:.2e} m", plan.horizon);
            }
            Outcome::Unsat => println!("unsat: {text}"),
            Outcome::Unknown { reason } => prop_assert!(!reason.is_empty(), "an unknown says why"),
        }
    }
}

/// A campaign runs on the drag world as on a chain world: every trial is
/// executed and judged, and the trial of lowest ρ replays with `run`.
#[test]
fn the_drag_world_is_validated() {
    let world = shipped("drag-reach.toml");
    let world = world.to_str().expect("a UTF-8 path");
    let run = smcplan([
        "validate",
        world,
        "--trials",
        "3",
        "--noise",
        "0.2",
        "--mass-error",
        "0.1",
        "--seed",
        "4",
        "--json",
    ]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).expect("validate --json");
    let records = v["records"].as_array().expect("records");
    assert_eq!(records.len(), 3);
    assert_eq!(v["summary"]["trials"], 3);
    let worst = &v["summary"]["worst"][0];
    let record = &records[worst["index"].as_u64().expect("an index") as usize];
    let mut args: Vec<String> = vec!["run".into()];
    args.extend(
        record["run_args"]
            .as_array()
            .expect("run_args")
            .iter()
            .map(|a| a.as_str().expect("a string").to_string()),
    );
    let dir = tempfile::tempdir().expect("a temporary folder");
    args.extend([
        "--json".into(),
        "--log".into(),
        dir.path().join("d.mcap").display().to_string(),
    ]);
    let replay: Value = serde_json::from_str(&smcplan(&args).stdout).expect("run --json");
    let rho = replay["robustness"].as_f64().expect("ρ");
    assert!((rho - worst["robustness"].as_f64().expect("ρ")).abs() < 1e-9);
    assert_eq!(replay["satisfied"], record["satisfied"]);
}
