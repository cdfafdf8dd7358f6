//! Planning through the library, checked from the outside.
//!
//! - Random missions on a small strip world: a sat plan is re-simulated and
//!   its formula evaluated on the lasso of region labels by the tests' own
//!   oracle (`common::oracle`, not `smcplan::ltl::holds_on_lasso`); an unsat
//!   answer must not contradict any of a few lassos that are known to be
//!   feasible.
//! - Every shipped world plans (or is unsat, for `unsat-walled`), and its plan
//!   passes `smcplan::plan::verify` and the oracle.
//! - The search is deterministic, counts its programs by purpose, prefers
//!   (without imposing) the shortest loop and keeps softened separations
//!   where it can. Its certificates are checked in `tests/certificates.rs`.

mod common;

use common::oracle::{formula_holds, holds, Ltl};
use common::worlds::{load_shipped as load, shipped_dir};
use proptest::prelude::*;
use smcplan::ltl::AreaRef;
use smcplan::search::convex::{guards_infeasible, Guard, Purpose};
use smcplan::world::REGION_TOLERANCE;
use smcplan::{LoopEnd, Outcome, Plan, PlanOptions, Solved, World};

// ---------------------------------------------------------------------------
// Random missions on a strip of three unit squares a | b | c.

const REGIONS: [&str; 3] = ["a", "b", "c"];
const DT: f64 = 0.5;
const U_MAX: f64 = 1.0;
const MAX_HORIZON: usize = 8;
/// The default planning margin δ (docs/world-format.md).
const MARGIN: f64 = 0.1;

fn strip_world(formula: &str) -> World {
    let text = format!(
        r#"[workspace]
bounds = [0, 3, 0, 1]

[[region]]
name = "a"
box = [0, 1, 0, 1]

[[region]]
name = "b"
box = [1, 2, 0, 1]

[[region]]
name = "c"
box = [2, 3, 0, 1]

[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = {{ integrators = 1, dt = {DT} }}
u_max = {U_MAX}
x_max = 1

[mission]
epsilon = 0.2
formula = "{formula}"

[planner]
max_horizon = {MAX_HORIZON}
timeout_s = 10
"#
    );
    World::from_toml_str(&text, "strip.toml", "strip")
        .unwrap_or_else(|e| panic!("the strip world with `{formula}` is refused: {e}"))
}

/// The mission text, fully parenthesised.
fn strip_text(f: &Ltl) -> String {
    match f {
        Ltl::True => "true".into(),
        Ltl::False => "false".into(),
        Ltl::Atom(i) => format!("(r1 in {})", REGIONS[*i]),
        Ltl::Not(a) => format!("(!{})", strip_text(a)),
        Ltl::And(a, b) => format!("({} & {})", strip_text(a), strip_text(b)),
        Ltl::Or(a, b) => format!("({} | {})", strip_text(a), strip_text(b)),
        Ltl::Next(a) => format!("(X {})", strip_text(a)),
        Ltl::Eventually(a) => format!("(F {})", strip_text(a)),
        Ltl::Always(a) => format!("(G {})", strip_text(a)),
        Ltl::Until(a, b) => format!("({} U {})", strip_text(a), strip_text(b)),
        Ltl::Release(a, b) => format!("({} R {})", strip_text(a), strip_text(b)),
    }
}

/// Which of a, b, c contain the point (closed squares).
fn strip_labels(p: [f64; 2]) -> Vec<bool> {
    let tol = 1e-9;
    (0..3)
        .map(|i| {
            let x0 = i as f64;
            p[0] >= x0 - tol && p[0] <= x0 + 1.0 + tol && p[1] >= -tol && p[1] <= 1.0 + tol
        })
        .collect()
}

/// Re-simulates a strip plan (one integrator per axis: x⁺ = x + dt·u) and
/// checks its bounds, its labels and its loop, returning the label word.
fn check_strip_plan(plan: &Plan) -> Vec<Vec<bool>> {
    let tol = 1e-6;
    let l = plan.horizon;
    assert!((1..=MAX_HORIZON).contains(&l), "horizon {l}");
    assert_eq!(plan.robots.len(), 1);
    let rp = &plan.robots[0];
    assert_eq!(rp.name, "r1");
    assert_eq!((rp.states.len(), rp.inputs.len()), (l + 1, l));
    assert_eq!((rp.positions.len(), rp.labels.len()), (l + 1, l + 1));
    for (x, want) in rp.states[0].iter().zip([0.5, 0.5]) {
        assert!((x - want).abs() <= tol, "x_0 = {:?}", rp.states[0]);
    }
    for t in 0..l {
        let (x, u, next) = (&rp.states[t], &rp.inputs[t], &rp.states[t + 1]);
        assert_eq!((x.len(), u.len()), (2, 2));
        for c in 0..2 {
            assert!(u[c].abs() <= U_MAX + tol, "|u| = {} at step {t}", u[c]);
            let residual = (x[c] + DT * u[c] - next[c]).abs();
            assert!(residual <= tol, "dynamics residual {residual} at step {t}");
        }
    }
    if let Some(k) = plan.loop_start {
        assert!((1..=l).contains(&k), "loop start {k}");
        for c in 0..2 {
            let gap = (rp.states[l][c] - rp.states[k - 1][c]).abs();
            assert!(gap <= tol, "the loop does not close: gap {gap}");
        }
    }
    (0..=l)
        .map(|t| {
            let x = &rp.states[t];
            assert_eq!(rp.positions[t], [x[0], x[1]], "position at {t}");
            let labels = strip_labels(rp.positions[t]);
            let named: Vec<String> = (0..3)
                .filter(|&i| labels[i])
                .map(|i| REGIONS[i].to_string())
                .collect();
            assert_eq!(
                rp.labels[t], named,
                "labels at step {t} (position {:?})",
                rp.positions[t]
            );
            labels
        })
        .collect()
}

/// Lassos the robot can follow in the strip within the horizon limit, as
/// x coordinates (y stays 0.5) and the loop start k (x_L = x_{k−1}). Each
/// keeps every position at least the margin inside its square and moves
/// less than the most one step allows, so that each is strictly feasible.
fn feasible_lassos() -> Vec<(Vec<f64>, usize)> {
    vec![
        // a forever
        (vec![0.5, 0.5], 1),
        // a a b forever
        (vec![0.5, 0.9, 1.1, 1.1], 3),
        // a (a b) forever
        (vec![0.5, 0.9, 1.1, 0.9], 2),
        // a a b b b c forever
        (vec![0.5, 0.9, 1.2, 1.5, 1.8, 2.2, 2.2], 6),
        // a a b b b (c b) forever
        (vec![0.5, 0.9, 1.2, 1.5, 1.8, 2.2, 1.8], 5),
        // a (a b b c b b) forever
        (vec![0.5, 0.9, 1.3, 1.7, 2.1, 1.7, 1.3, 0.9], 2),
    ]
}

#[test]
fn the_feasible_lassos_are_feasible() {
    for (xs, k) in feasible_lassos() {
        let l = xs.len() - 1;
        assert!(l <= MAX_HORIZON && (1..=l).contains(&k));
        assert_eq!(xs[l], xs[k - 1], "the loop of {xs:?} does not close");
        assert_eq!(xs[0], 0.5);
        for w in xs.windows(2) {
            assert!((w[1] - w[0]).abs() < DT * U_MAX, "{xs:?}: step too long");
        }
        for &x in &xs {
            let inside = (0..3).any(|i| x >= i as f64 + MARGIN && x <= i as f64 + 1.0 - MARGIN);
            assert!(
                inside,
                "{xs:?}: {x} is within the margin of a square's edge"
            );
        }
    }
}

/// Plans `f` on the strip and checks the answer independently.
fn check_strip_mission(f: &Ltl) -> Outcome {
    check_strip_mission_ending(f, LoopEnd::Any)
}

/// Plans `f` on the strip with the lassos `loop_end` allows and checks the
/// answer independently: a plan's lasso satisfies `f` by the direct
/// semantics (and loops at its last step, at rest, under
/// [`LoopEnd::LastStep`]); an unsat answer is contradicted by no feasible
/// lasso of that kind.
fn check_strip_mission_ending(f: &Ltl, loop_end: LoopEnd) -> Outcome {
    let text = strip_text(f);
    let world = strip_world(&text).with_loop_end(loop_end);
    let solved = smcplan::plan(&world, &PlanOptions::default())
        .unwrap_or_else(|e| panic!("planning `{text}` failed: {e}"));
    match &solved.outcome {
        Outcome::Sat(plan) => {
            let word = check_strip_plan(plan);
            assert!(
                holds(f, &word, plan.loop_start),
                "`{text}` does not hold on the plan's lasso {word:?} (loop start {:?})",
                plan.loop_start
            );
            if loop_end == LoopEnd::LastStep {
                let l = plan.horizon;
                assert_eq!(plan.loop_start, Some(l), "`{text}`: {plan:?}");
                let (end, before) = (&plan.robots[0].states[l], &plan.robots[0].states[l - 1]);
                let moved = end
                    .iter()
                    .zip(before)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(
                    moved < 1e-6,
                    "`{text}`: the plan does not end at rest: {end:?} after {before:?}"
                );
            }
        }
        Outcome::Unsat => {
            for (xs, k) in feasible_lassos() {
                if loop_end == LoopEnd::LastStep && k + 1 != xs.len() {
                    continue;
                }
                let word: Vec<Vec<bool>> = xs.iter().map(|&x| strip_labels([x, 0.5])).collect();
                assert!(
                    !holds(f, &word, Some(k)),
                    "unsat claimed for `{text}`, but it holds on the feasible lasso {xs:?} (loop start {k})"
                );
            }
        }
        // Out of time: nothing to check.
        Outcome::Unknown { .. } => {}
    }
    solved.outcome
}

#[test]
fn strip_missions_with_known_answers() {
    let atom = |i| Box::new(Ltl::Atom(i));
    let (a, b, c) = (|| atom(0), || atom(1), || atom(2));
    let sat = [
        Ltl::Eventually(c()),
        Ltl::Next(Box::new(Ltl::Next(b()))),
        Ltl::And(
            Box::new(Ltl::Always(Box::new(Ltl::Eventually(a())))),
            Box::new(Ltl::Always(Box::new(Ltl::Eventually(c())))),
        ),
        Ltl::Until(a(), Box::new(Ltl::Always(b()))),
    ];
    let unsat = [
        // b cannot be reached in one step: 0.5 + dt·u_max = 1 < 1 + margin.
        Ltl::Next(b()),
        Ltl::And(
            Box::new(Ltl::Eventually(b())),
            Box::new(Ltl::Always(Box::new(Ltl::Not(b())))),
        ),
        Ltl::Eventually(Box::new(Ltl::And(a(), c()))),
    ];
    for f in &sat {
        let outcome = check_strip_mission(f);
        assert!(
            matches!(outcome, Outcome::Sat(_)),
            "`{}`: {outcome:?}",
            strip_text(f)
        );
    }
    for f in &unsat {
        let outcome = check_strip_mission(f);
        assert!(
            matches!(outcome, Outcome::Unsat),
            "`{}`: {outcome:?}",
            strip_text(f)
        );
    }
}

fn strip_formula() -> impl Strategy<Value = Ltl> {
    let leaf = (0..3usize).prop_map(Ltl::Atom);
    leaf.prop_recursive(3, 12, 2, |inner| {
        let b = |f: Ltl| Box::new(f);
        prop_oneof![
            inner.clone().prop_map(move |f| Ltl::Not(b(f))),
            (inner.clone(), inner.clone()).prop_map(move |(f, g)| Ltl::And(b(f), b(g))),
            (inner.clone(), inner.clone()).prop_map(move |(f, g)| Ltl::Or(b(f), b(g))),
            inner.clone().prop_map(move |f| Ltl::Next(b(f))),
            inner.clone().prop_map(move |f| Ltl::Eventually(b(f))),
            inner.clone().prop_map(move |f| Ltl::Always(b(f))),
            (inner.clone(), inner).prop_map(move |(f, g)| Ltl::Until(b(f), b(g))),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn random_missions_on_the_strip(f in strip_formula()) {
        check_strip_mission(&f);
    }

    /// Only the last step may loop: every answer checked as above, and a
    /// plan that ends at rest is never shorter than the shortest plan.
    #[test]
    fn random_missions_on_the_strip_ending_at_rest(f in strip_formula()) {
        let last = check_strip_mission_ending(&f, LoopEnd::LastStep);
        if let Outcome::Sat(at_rest) = &last {
            let any = check_strip_mission(&f);
            let Outcome::Sat(shortest) = &any else {
                panic!("`{}`: a plan ending at rest, but {any:?} with any loop", strip_text(&f));
            };
            prop_assert!(shortest.horizon <= at_rest.horizon);
        }
    }
}

// ---------------------------------------------------------------------------
// The shipped worlds.

/// ψ on the plan's lasso, by the oracle, with labels from the positions and
/// the area polygons.
fn mission_holds(world: &World, plan: &Plan) -> bool {
    formula_holds(
        &world.formula,
        plan.horizon + 1,
        plan.loop_start,
        |i, t, area| {
            let p = plan.robots[i].positions[t];
            match area {
                AreaRef::Region(r) => world.regions[r].polygon.contains(p, REGION_TOLERANCE),
                AreaRef::Obstacle(o) => world.obstacles[o]
                    .polygon
                    .interior_contains(p, REGION_TOLERANCE),
            }
        },
    )
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    Sat,
    Unsat,
}

fn plans_as_expected(file: &str, expect: Expect) {
    let world = load(file);
    let solved =
        smcplan::plan(&world, &PlanOptions::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
    progress_adds_up(file, &solved);
    match (expect, &solved.outcome) {
        (Expect::Sat, Outcome::Sat(plan)) => {
            assert!(plan.horizon <= world.planner.max_horizon * world.planner.dwell);
            assert_eq!(plan.robots.len(), world.robots.len());
            if let Err(problems) = smcplan::plan::verify(&world, plan) {
                panic!("{file}: the plan fails the re-check: {problems:?}");
            }
            assert!(
                mission_holds(&world, plan),
                "{file}: ψ does not hold on the plan by the oracle"
            );
        }
        (Expect::Unsat, Outcome::Unsat) => {
            assert_eq!(solved.stats.horizon, world.planner.max_horizon, "{file}");
        }
        (_, other) => panic!("{file}: expected {expect:?}, got {other:?}"),
    }
}

/// The per-horizon progress records cover horizons 1..=L once each, in
/// order, and their counts add up to the totals.
fn progress_adds_up(file: &str, solved: &Solved) {
    let progress = &solved.stats.progress;
    let horizons: Vec<usize> = progress.iter().map(|p| p.horizon).collect();
    let expected: Vec<usize> = (1..=solved.stats.horizon).collect();
    assert_eq!(horizons, expected, "{file}: progress horizons");
    let iterations: usize = progress.iter().map(|p| p.iterations).sum();
    let certificates: usize = progress.iter().map(|p| p.certificates).sum();
    assert_eq!(iterations, solved.stats.iterations, "{file}");
    assert_eq!(certificates, solved.stats.certificates, "{file}");
    assert!(progress
        .windows(2)
        .all(|w| w[0].elapsed_seconds <= w[1].elapsed_seconds));
    let last = progress.last().map(|p| p.ended);
    let wanted = match solved.outcome {
        Outcome::Sat(_) => "plan found",
        Outcome::Unsat => "no region plan",
        Outcome::Unknown { .. } => "stopped",
    };
    assert_eq!(last, Some(wanted), "{file}");
}

macro_rules! shipped_worlds {
    ($($test:ident: $file:literal => $expect:ident,)*) => {
        $(
            #[test]
            fn $test() {
                plans_as_expected($file, Expect::$expect);
            }
        )*
        /// The worlds planned by the tests above.
        const PLANNED: &[&str] = &[$($file),*];
    };
}

shipped_worlds! {
    cross_2: "cross-2.toml" => Sat,
    cross_4: "cross-4.toml" => Sat,
    fig1_reach_avoid: "fig1-reach-avoid.toml" => Sat,
    fig1_visit_1: "fig1-visit-1.toml" => Sat,
    fig1_visit_2: "fig1-visit-2.toml" => Sat,
    fig1_visit_3: "fig1-visit-3.toml" => Sat,
    triangle_reach: "triangle-reach.toml" => Sat,
    unsat_walled: "unsat-walled.toml" => Unsat,
    fig1_team_4: "fig1-team-4.toml" => Sat,
    drag_reach: "drag-reach.toml" => Sat,
    corridor_repair: "corridor-repair.toml" => Sat,
}

#[test]
fn every_shipped_world_is_planned_here() {
    let mut files: Vec<String> = std::fs::read_dir(shipped_dir())
        .expect("worlds/ exists")
        .map(|e| {
            e.expect("a readable directory entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|name| name.ends_with(".toml"))
        .collect();
    files.sort();
    let mut covered: Vec<String> = PLANNED.iter().map(|s| s.to_string()).collect();
    covered.sort();
    assert_eq!(files, covered, "add the new world to shipped_worlds! above");
}

/// The search is the same on every run: the same proposals, certificates and
/// plan (it once depended on a `HashMap`'s per-instance order).
#[test]
fn planning_is_deterministic() {
    let world = load("cross-2.toml");
    let run = || smcplan::plan(&world, &PlanOptions::default()).expect("cross-2 plans");
    let (first, second) = (run(), run());
    let effort = |s: &Solved| {
        (
            s.stats.iterations,
            s.stats.certificates,
            s.stats.lp_solves,
            s.stats.horizon,
        )
    };
    assert_eq!(effort(&first), effort(&second));
    match (&first.outcome, &second.outcome) {
        (Outcome::Sat(a), Outcome::Sat(b)) => assert_eq!(a.robots, b.robots),
        other => panic!("cross-2 is sat twice, got {other:?}"),
    }
}

/// Every program is counted once, under the stage that asked for it: the
/// breakdown adds up to the run's programs and convex seconds, every
/// program has a stage, and it names the stages a lone robot's and a team's
/// searches go through.
#[test]
fn programs_are_counted_by_purpose() {
    for (file, expected) in [
        (
            "fig1-reach-avoid.toml",
            &[
                Purpose::ReachabilityCut,
                Purpose::Proposal,
                Purpose::CertificatePrefix,
            ][..],
        ),
        (
            "cross-2.toml",
            &[Purpose::ReachabilityCut, Purpose::Team][..],
        ),
    ] {
        let solved = smcplan::plan(&load(file), &PlanOptions::default())
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        let by = &solved.stats.programs_by_purpose;
        let programs: usize = by.iter().map(|p| p.programs).sum();
        assert_eq!(programs, solved.stats.lp_solves, "{file}: {by:?}");
        let seconds: f64 = by.iter().map(|p| p.seconds).sum();
        assert!(
            (seconds - solved.stats.convex_seconds).abs() <= 1e-6 * (1.0 + seconds),
            "{file}: {seconds} s by purpose, {} s in all",
            solved.stats.convex_seconds
        );
        assert!(
            by.iter().all(|p| p.purpose != Purpose::Other),
            "{file}: a program without a stage: {by:?}"
        );
        for purpose in expected {
            assert!(
                by.iter().any(|p| p.purpose == *purpose && p.programs > 0),
                "{file}: no program for {purpose:?}: {by:?}"
            );
        }
        for (i, p) in by.iter().enumerate() {
            assert!(
                by[..i].iter().all(|q| q.purpose != p.purpose),
                "{file}: {:?} counted twice: {by:?}",
                p.purpose
            );
        }
    }
}

/// The search asks first for a lasso that closes on its last step (the robot
/// holds still at the end). That is an order of proposals, not a constraint:
/// a reach mission ends holding still, and a patrol, which needs a longer
/// cycle, still gets its plan (it would be unsat if the short loop were imposed).
#[test]
fn the_shortest_loop_is_preferred_not_imposed() {
    let reach = strip_world("F (r1 in c)");
    let solved = smcplan::plan(&reach, &PlanOptions::default()).expect("the strip plans");
    let Outcome::Sat(plan) = &solved.outcome else {
        panic!("`F (r1 in c)`: {:?}", solved.outcome)
    };
    // Dwell 1: the loop to the last step starts again at the last sample.
    assert_eq!(plan.loop_start, Some(plan.horizon), "{plan:?}");
    let patrol = strip_world("G F (r1 in a) & G F (r1 in c)");
    let solved = smcplan::plan(&patrol, &PlanOptions::default()).expect("the strip plans");
    let Outcome::Sat(plan) = &solved.outcome else {
        panic!("the patrol: {:?}", solved.outcome)
    };
    let k = plan.loop_start.expect("a patrol plan is a lasso");
    assert!(
        k + 1 < plan.horizon,
        "the patrol's loop {k}..{} is too short to visit a and c",
        plan.horizon
    );
}

/// `planner.loop = "last"`: a mission met at rest is planned to end at rest
/// in as many steps as with any loop here; a patrol cannot end at rest, and
/// the re-check refuses a patrol plan for a world that asks for it.
#[test]
fn a_loop_at_the_last_step_ends_at_rest() {
    let reach = strip_world("F (r1 in c)");
    let any = smcplan::plan(&reach, &PlanOptions::default()).expect("the strip plans");
    let reach = reach.with_loop_end(LoopEnd::LastStep);
    let last = smcplan::plan(&reach, &PlanOptions::default()).expect("the strip plans");
    let (Outcome::Sat(any), Outcome::Sat(last)) = (&any.outcome, &last.outcome) else {
        panic!("`F (r1 in c)`: {:?} / {:?}", any.outcome, last.outcome)
    };
    assert_eq!(last.loop_start, Some(last.horizon), "{last:?}");
    assert_eq!(last.horizon, any.horizon);
    let patrol = strip_world("G F (r1 in a) & G F (r1 in c)");
    let solved = smcplan::plan(&patrol, &PlanOptions::default()).expect("the strip plans");
    let Outcome::Sat(plan) = &solved.outcome else {
        panic!("the patrol: {:?}", solved.outcome)
    };
    let patrol = patrol.with_loop_end(LoopEnd::LastStep);
    let problems =
        smcplan::plan::verify(&patrol, plan).expect_err("the patrol loops before its last step");
    assert!(
        problems
            .iter()
            .any(|p| p.contains("planner.loop = \"last\"")),
        "{problems:?}"
    );
    let solved = smcplan::plan(&patrol, &PlanOptions::default()).expect("the strip plans");
    assert!(
        matches!(solved.outcome, Outcome::Unsat),
        "{:?}",
        solved.outcome
    );
}

/// The softened team program behind the repair step: a separation the team
/// cannot keep is missed by a positive slack rather than refused, and one it
/// can keep is kept.
#[test]
fn softened_separations_are_kept_where_possible() {
    let world = load("cross-2.toml");
    let eps = smcplan::search::convex::planned_separation(&world);
    // r1 starts at x = 0.4, r2 at x = 5.6: after one step r1 cannot be right of r2.
    let asked = |positive: bool| Guard::Separation {
        a: 0,
        b: 1,
        t: 1,
        axis: 0,
        positive,
    };
    let gaps = |positive: bool| -> Vec<f64> {
        let guards = [asked(positive)];
        let traj = smcplan::search::convex::solve_soft_separations(
            &world,
            1,
            &guards,
            &mut Default::default(),
        )
        .expect("a softened program always has a solution here");
        let sign = if positive { 1.0 } else { -1.0 };
        (0..=world.planner.dwell)
            .map(|s| {
                let pa = world.robots[0].position(&traj.states[0][s]);
                let pb = world.robots[1].position(&traj.states[1][s]);
                sign * (pa[0] - pb[0])
            })
            .collect()
    };
    assert!(
        guards_infeasible(&world, &[asked(true)], false, &mut Default::default()),
        "the test needs a separation that cannot be kept"
    );
    assert!(
        gaps(true).iter().all(|&g| g < eps - 1.0),
        "r1 cannot get right of r2 in one step: {:?}",
        gaps(true)
    );
    assert!(
        gaps(false).iter().all(|&g| g >= eps - 1e-6),
        "r1 left of r2 is kept: {:?}",
        gaps(false)
    );
}
