//! Robustness ρ of executed runs (`smcplan::robustness`): hand-made runs
//! whose ρ is worked out by hand, and the property that the sign of ρ is the
//! Boolean verdict on random runs.
//!
//! Runs are built from explicit positions with `Execution::from_traces`
//! (every check runs as on a real execution), at one physics step per plan
//! sample, so each executed sample is one chosen position.

use proptest::prelude::*;
use smcplan::ltl::{AreaRef, Atom, Cmp, Formula};
use smcplan::plan::RobotPlan;
use smcplan::robustness::SIGN_FLOOR;
use smcplan::sim::{Frame, RobotTrace};
use smcplan::{Execution, Plan, SimOptions, Verdict, World};

/// 8 m × 4 m; obstacle `o1` [3, 4] × [0, 2]; regions `a` [0, 1] × [0, 4],
/// `goal` [6, 8] × [1, 3]; two velocity-driven robots with footprint 0.1.
const WORLD: &str = r#"
[workspace]
bounds = [0, 8, 0, 4]

[[obstacle]]
name = "o1"
box = [3, 4, 0, 2]

[[region]]
name = "a"
box = [0, 1, 0, 4]

[[region]]
name = "goal"
box = [6, 8, 1, 3]

[[robot]]
name = "r1"
start = [0.5, 3.0]
dynamics = { integrators = 1, dt = 1.0 }
footprint = 0.1
u_max = 10.0
x_max = 10.0

[[robot]]
name = "r2"
start = [0.5, 1.0]
dynamics = { integrators = 1, dt = 1.0 }
footprint = 0.1
u_max = 10.0
x_max = 10.0

[mission]
epsilon = 0.5
formula = "F (r1 in goal)"
"#;

fn world(formula: &str) -> World {
    let text = WORLD.replace("F (r1 in goal)", formula);
    World::from_toml_str(&text, "<robustness>", "robustness").expect("the test world loads")
}

/// The verdict on the run through `points[robot][sample]` (one sample per
/// second, one physics step per sample), looping back to plan sample `k`.
fn judge(world: &World, points: &[Vec<[f64; 2]>], loop_start: Option<usize>) -> Verdict {
    let horizon = points[0].len() - 1;
    let robots = points
        .iter()
        .enumerate()
        .map(|(i, p)| RobotPlan {
            name: world.robots[i].name.clone(),
            states: p.iter().map(|q| q.to_vec()).collect(),
            inputs: vec![vec![0.0, 0.0]; horizon],
            positions: p.clone(),
            cells: vec![0; horizon + 1],
            labels: vec![vec![]; horizon + 1],
        })
        .collect();
    let plan = Plan {
        horizon,
        loop_start,
        dt: 1.0,
        robots,
    };
    let options = SimOptions {
        rate: 1.0,
        loops: 1,
        ..SimOptions::default()
    };
    let schedule = smcplan::sim::Schedule::new(horizon, loop_start, options.loops);
    let traces = points
        .iter()
        .enumerate()
        .map(|(i, p)| RobotTrace {
            name: world.robots[i].name.clone(),
            order: Some(1),
            frames: schedule
                .samples
                .iter()
                .enumerate()
                .map(|(s, &j)| Frame {
                    t: s as f64,
                    state: p[j].to_vec(),
                    input: vec![0.0, 0.0],
                    reference: p[j],
                    contacts: vec![],
                })
                .collect(),
        })
        .collect();
    let execution =
        Execution::from_traces(world, &plan, &options, traces).expect("the traces fit the plan");
    smcplan::verdict(world, &execution)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn reaching_scores_the_deepest_visit_and_the_safety_facts_cap_it() {
    let w = world("F (r1 in goal)");
    // r1 goes along y = 2.5 into goal; r2 waits in `a`.
    let r1 = vec![[0.5, 2.5], [2.5, 2.5], [6.5, 2.5]];
    let r2 = vec![[0.5, 1.0]; 3];
    let v = judge(&w, &[r1, r2], None);
    assert!(v.satisfied(), "{v}");
    // Deepest in `goal` at [6.5, 2.5]: 0.5 m from its edges x = 6 and y = 3.
    assert!(close(v.robustness.mission, 0.5), "{v}");
    // Safety: the footprints (half-extent 0.1) at x = 0.5 are 0.4 m from the
    // wall x = 0; r1's footprint at [2.5, 2.5] is √(0.4² + 0.4²) ≈ 0.57 m from
    // the obstacle's corner [3, 2]; the robots stay ≥ 1.5 m apart (ε = 0.5).
    assert!(close(v.robustness.safety, 0.4), "{v}");
    assert!(close(v.robustness.value, 0.4));
    assert!(v.robustness.limited_by.contains("workspace"), "{v}");
}

#[test]
fn a_missed_goal_scores_the_nearest_miss() {
    let w = world("F (r1 in goal)");
    // r1 stops 0.5 m short of goal's edge x = 6 (and inside its y range).
    let r1 = vec![[0.5, 2.5], [5.0, 2.5], [5.5, 2.0]];
    let r2 = vec![[0.5, 1.0]; 3];
    let v = judge(&w, &[r1, r2], None);
    assert!(!v.satisfied());
    assert!(close(v.robustness.mission, -0.5), "{v}");
    assert!(close(v.robustness.value, -0.5));
    assert_eq!(v.robustness.limited_by, "the mission");
}

#[test]
fn always_avoiding_scores_the_closest_approach_on_the_loop() {
    // G !(r1 in o1): r1's centre never inside the obstacle; the closest
    // sample is [3.5, 2.3], 0.3 m above its top edge. The loop repeats it.
    let w = world("G !(r1 in o1)");
    let r1 = vec![[1.5, 2.5], [3.5, 2.3], [5.0, 2.5], [1.5, 2.5]];
    let r2 = vec![[0.5, 1.0]; 4];
    let v = judge(&w, &[r1, r2], Some(1));
    assert!(close(v.robustness.mission, 0.3), "{v}");
    // The footprint there is 0.2 m above the obstacle: safety 0.2, ρ 0.2.
    assert!(close(v.robustness.safety, 0.2), "{v}");
    assert!(v.satisfied() && close(v.robustness.value, 0.2), "{v}");
}

#[test]
fn a_count_scores_the_kth_best_robot() {
    // count(r1, r2 in goal) >= 2 eventually: at the last sample r1 is 0.5 m
    // and r2 0.2 m deep; the second best is r2's 0.2.
    let w = world("F (count(r1, r2 in goal) >= 2)");
    let r1 = vec![[1.5, 2.5], [6.5, 2.0]];
    let r2 = vec![[1.5, 1.0], [7.0, 1.2]];
    let v = judge(&w, &[r1, r2], None);
    assert!(close(v.robustness.mission, 0.2), "{v}");
    // ≤ 1 in goal at the end: −(second best) = −0.2.
    let w = world("F (count(r1, r2 in goal) <= 1) & G true");
    let v2 = judge(&w, &[vec![[6.5, 2.0]; 2], vec![[7.0, 1.2]; 2]], Some(1));
    assert!(close(v2.robustness.mission, -0.2), "{v2}");
}

#[test]
fn separation_below_epsilon_is_a_negative_margin() {
    // ε = 0.5; the robots pass at ∞-norm distance 0.3 (their footprints
    // 0.1 m apart, no overlap): separation − ε = −0.2.
    let w = world("F (r1 in goal)");
    let r1 = vec![[2.0, 3.0], [6.5, 2.0]];
    let r2 = vec![[2.3, 3.2], [2.0, 3.0]];
    let v = judge(&w, &[r1, r2], None);
    assert!(v.robustness.mission > 0.0 && !v.satisfied(), "{v}");
    assert!(close(v.robustness.safety, -0.2), "{v}");
    assert!(close(v.robustness.value, -0.2));
}

#[test]
fn a_boundary_tie_follows_the_verdict() {
    // r1 ends exactly on goal's edge x = 6: the distance is 0 and the point
    // counts as inside (regions are closed), so ρ is +SIGN_FLOOR, not 0.
    let w = world("F (r1 in goal)");
    let v = judge(
        &w,
        &[vec![[1.5, 2.0], [6.0, 2.0]], vec![[0.5, 1.0]; 2]],
        None,
    );
    assert!(v.satisfied());
    assert_eq!(v.robustness.mission, SIGN_FLOOR);
    // …and `!` of it (G !(r1 in goal), shown on a loop) fails by the same floor.
    let w = world("F (r1 in goal) & !(F (r1 in goal))");
    let points = [vec![[1.5, 2.0], [6.0, 2.0]], vec![[0.5, 1.0]; 2]];
    let v = judge(&w, &points, Some(1));
    assert!(!v.satisfied());
    assert_eq!(v.robustness.value, -SIGN_FLOOR);
    // Without a loop no G is established: the bottom −B, B the diagonal √80.
    let v = judge(&w, &points, None);
    assert!(close(v.robustness.value, -80f64.sqrt()), "{v}");
}

// ---------------------------------------------------------------- property

fn arb_area() -> impl Strategy<Value = AreaRef> {
    prop_oneof![
        (0..2usize).prop_map(AreaRef::Region),
        Just(AreaRef::Obstacle(0))
    ]
}

fn arb_atom() -> impl Strategy<Value = Atom> {
    let cmp = prop_oneof![
        Just(Cmp::Ge),
        Just(Cmp::Le),
        Just(Cmp::Eq),
        Just(Cmp::Gt),
        Just(Cmp::Lt),
        Just(Cmp::Ne)
    ];
    prop_oneof![
        3 => (0..2usize, arb_area()).prop_map(|(robot, area)| Atom::In { robot, area }),
        1 => (prop_oneof![Just(vec![0]), Just(vec![0, 1])], arb_area(), cmp, 0..4usize)
            .prop_map(|(robots, area, cmp, bound)| Atom::Count { robots, area, cmp, bound }),
    ]
}

fn arb_formula() -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        1 => Just(Formula::True),
        1 => Just(Formula::False),
        6 => arb_atom().prop_map(Formula::Atom),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        let b = Box::new;
        prop_oneof![
            inner.clone().prop_map(move |x| Formula::Not(b(x))),
            inner.clone().prop_map(move |x| Formula::Next(b(x))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Formula::And(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Formula::Or(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Formula::Until(b(x), b(y))),
            (inner.clone(), inner).prop_map(move |(x, y)| Formula::Release(b(x), b(y))),
        ]
    })
}

/// A position anywhere in the workspace, often on a region's or the
/// obstacle's edge (where ties are decided).
fn arb_point() -> impl Strategy<Value = [f64; 2]> {
    let coordinate = |hi: f64, edges: Vec<f64>| {
        prop_oneof![
            3 => 0.05..hi - 0.05,
            1 => prop::sample::select(edges),
        ]
    };
    (
        coordinate(8.0, vec![1.0, 3.0, 4.0, 6.0]),
        coordinate(4.0, vec![1.0, 2.0, 3.0]),
    )
        .prop_map(|(x, y)| [x, y])
}

fn arb_run() -> impl Strategy<Value = (Vec<Vec<[f64; 2]>>, Option<usize>)> {
    (1..=5usize).prop_flat_map(|horizon| {
        (
            prop::collection::vec(prop::collection::vec(arb_point(), horizon + 1), 2),
            prop::option::of(1..=horizon),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// ρ > 0 exactly when the run is satisfied; the mission's and the
    /// safety's parts agree with theirs; ρ is never 0.
    #[test]
    fn the_sign_of_rho_is_the_verdict(formula in arb_formula(), (points, k) in arb_run()) {
        let mut w = world("F (r1 in goal)");
        w.formula = formula;
        let v = judge(&w, &points, k);
        let r = &v.robustness;
        prop_assert!(r.value.is_finite() && r.value.abs() >= SIGN_FLOOR, "{v}");
        prop_assert_eq!(r.value > 0.0, v.satisfied(), "{}", v);
        prop_assert_eq!(r.mission > 0.0, v.mission_holds, "{}", v);
        prop_assert_eq!(r.safety > 0.0, v.violations.is_empty(), "{}", v);
        prop_assert_eq!(r.value, r.mission.min(r.safety));
    }
}
