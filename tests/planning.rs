//! Planning through the library, checked from the outside.
//!
//! - Random missions on a small strip world: a sat plan is re-simulated and
//!   its formula evaluated on the lasso of region labels by an evaluator
//!   written here (not `smcplan::ltl::holds_on_lasso`); an unsat answer must
//!   not contradict any of a few lassos that are known to be feasible.
//! - Every shipped world plans (or is unsat, for `unsat-walled`), and its plan
//!   passes `smcplan::plan::verify` and this file's evaluator.
//! - Certificates are sound: every learnt certificate is infeasible when
//!   re-solved alone, and a shift-invariant one at the other time shifts and
//!   for the other robots it is blocked for as well; one learnt by analogy
//!   is an earlier one with one guard (or its loop start) moved; in a
//!   team, a failed lasso's end is learnt with longer loops through it.

use nalgebra::DVector;
use proptest::prelude::*;
use smcplan::ltl::{AreaRef, Atom, Cmp, Formula};
use smcplan::search::convex::{guards_infeasible, Guard, Purpose};
use smcplan::{LoopEnd, Outcome, Plan, PlanOptions, Solved, World};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// An LTL evaluator of this file's own, on lassos.

/// An LTL formula over atoms numbered 0, 1, …
#[derive(Debug, Clone)]
enum Ltl {
    True,
    False,
    Atom(usize),
    Not(Box<Ltl>),
    And(Box<Ltl>, Box<Ltl>),
    Or(Box<Ltl>, Box<Ltl>),
    Next(Box<Ltl>),
    Eventually(Box<Ltl>),
    Always(Box<Ltl>),
    Until(Box<Ltl>, Box<Ltl>),
    Release(Box<Ltl>, Box<Ltl>),
}

/// Negation normal form: negations on atoms only.
enum Nnf {
    Const(bool),
    Literal(usize, bool),
    And(Box<Nnf>, Box<Nnf>),
    Or(Box<Nnf>, Box<Nnf>),
    Next(Box<Nnf>),
    Until(Box<Nnf>, Box<Nnf>),
    Release(Box<Nnf>, Box<Nnf>),
}

fn nnf(f: &Ltl, negated: bool) -> Nnf {
    let pair = |a: &Ltl, b: &Ltl| (Box::new(nnf(a, negated)), Box::new(nnf(b, negated)));
    match f {
        Ltl::True => Nnf::Const(!negated),
        Ltl::False => Nnf::Const(negated),
        Ltl::Atom(i) => Nnf::Literal(*i, !negated),
        Ltl::Not(a) => nnf(a, !negated),
        Ltl::And(a, b) | Ltl::Or(a, b) => {
            let (a, b) = pair(a, b);
            if matches!(f, Ltl::And(..)) != negated {
                Nnf::And(a, b)
            } else {
                Nnf::Or(a, b)
            }
        }
        Ltl::Next(a) => Nnf::Next(Box::new(nnf(a, negated))),
        // F a = true U a, and !F a = false R !a.
        Ltl::Eventually(a) => {
            let a = Box::new(nnf(a, negated));
            if negated {
                Nnf::Release(Box::new(Nnf::Const(false)), a)
            } else {
                Nnf::Until(Box::new(Nnf::Const(true)), a)
            }
        }
        // G a = false R a, and !G a = true U !a.
        Ltl::Always(a) => {
            let a = Box::new(nnf(a, negated));
            if negated {
                Nnf::Until(Box::new(Nnf::Const(true)), a)
            } else {
                Nnf::Release(Box::new(Nnf::Const(false)), a)
            }
        }
        Ltl::Until(a, b) | Ltl::Release(a, b) => {
            let (a, b) = pair(a, b);
            if matches!(f, Ltl::Until(..)) != negated {
                Nnf::Until(a, b)
            } else {
                Nnf::Release(a, b)
            }
        }
    }
}

/// The truth of `f` at every position of the word `atoms[t][i]` (atom i at
/// position t). With `loop_start = Some(k)` the successor of the last position
/// is k; without, the bounded pessimistic semantics: nothing holds past the
/// end, so `X` fails at the end, `U` needs its witness in the word and `R`
/// (so `G`) is never established.
fn eval(f: &Nnf, atoms: &[Vec<bool>], loop_start: Option<usize>) -> Vec<bool> {
    let n = atoms.len();
    let after = |v: &[bool], t: usize| -> bool {
        if t + 1 < n {
            v[t + 1]
        } else {
            loop_start.is_some_and(|k| v[k])
        }
    };
    match f {
        Nnf::Const(c) => vec![*c; n],
        Nnf::Literal(i, positive) => atoms.iter().map(|a| a[*i] == *positive).collect(),
        Nnf::And(a, b) | Nnf::Or(a, b) => {
            let (a, b) = (eval(a, atoms, loop_start), eval(b, atoms, loop_start));
            let and = matches!(f, Nnf::And(..));
            (0..n)
                .map(|t| if and { a[t] && b[t] } else { a[t] || b[t] })
                .collect()
        }
        Nnf::Next(a) => {
            let a = eval(a, atoms, loop_start);
            (0..n).map(|t| after(&a, t)).collect()
        }
        Nnf::Until(a, b) | Nnf::Release(a, b) => {
            let (a, b) = (eval(a, atoms, loop_start), eval(b, atoms, loop_start));
            let until = matches!(f, Nnf::Until(..));
            // Least (U) or greatest (R) fixpoint of the expansion law, by
            // iterating from all-false or all-true until nothing changes.
            let mut v = vec![!until; n];
            loop {
                let mut changed = false;
                for t in (0..n).rev() {
                    let next = after(&v, t);
                    let value = if until {
                        b[t] || (a[t] && next)
                    } else {
                        b[t] && (a[t] || next)
                    };
                    changed |= value != v[t];
                    v[t] = value;
                }
                if !changed {
                    break v;
                }
            }
        }
    }
}

fn holds(f: &Ltl, atoms: &[Vec<bool>], loop_start: Option<usize>) -> bool {
    eval(&nnf(f, false), atoms, loop_start)[0]
}

#[test]
fn the_evaluator_itself() {
    let a = || Box::new(Ltl::Atom(0));
    let word = |on: &[bool]| on.iter().map(|&x| vec![x]).collect::<Vec<_>>();
    let fa = Ltl::Eventually(a());
    let ga = Ltl::Always(a());
    let gfa = Ltl::Always(Box::new(Ltl::Eventually(a())));
    assert!(holds(&fa, &word(&[false, true]), None));
    assert!(!holds(&fa, &word(&[false, false]), Some(0)));
    assert!(!holds(&ga, &word(&[true, true]), None), "G needs a loop");
    assert!(holds(&ga, &word(&[true, true]), Some(1)));
    assert!(!holds(&ga, &word(&[false, true]), Some(1)));
    assert!(holds(&gfa, &word(&[false, true, false]), Some(1)));
    assert!(!holds(&gfa, &word(&[true, false, false]), Some(1)));
    let xa = Ltl::Next(a());
    assert!(!holds(&xa, &word(&[true]), None), "X fails at the end");
    assert!(!holds(
        &Ltl::Not(Box::new(xa.clone())),
        &word(&[true]),
        None
    ));
    assert!(holds(&xa, &word(&[true]), Some(0)));
    let not_f = Ltl::Not(Box::new(fa));
    assert!(holds(&not_f, &word(&[false, false]), Some(1)));
    assert!(!holds(&not_f, &word(&[false, false]), None));
    // a U b and !a R !b
    let b = || Box::new(Ltl::Atom(1));
    let u = Ltl::Until(a(), b());
    let two = |w: &[(bool, bool)]| w.iter().map(|&(x, y)| vec![x, y]).collect::<Vec<_>>();
    assert!(holds(&u, &two(&[(true, false), (false, true)]), None));
    assert!(!holds(&u, &two(&[(true, false), (false, false)]), Some(0)));
    assert!(!holds(&u, &two(&[(true, false), (true, false)]), Some(1)));
    let r = Ltl::Release(a(), b());
    assert!(holds(&r, &two(&[(false, true), (false, true)]), Some(1)));
    assert!(holds(&r, &two(&[(false, true), (true, true)]), None));
    assert!(!holds(&r, &two(&[(false, true), (false, true)]), None));
}

// ---------------------------------------------------------------------------
// Random missions on a strip of three unit squares a | b | c.

const REGIONS: [&str; 3] = ["a", "b", "c"];
const DT: f64 = 0.5;
const U_MAX: f64 = 1.0;
const MAX_HORIZON: usize = 8;
/// The default planning margin δ (docs/world-format.md).
const MARGIN: f64 = 0.05;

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
            let inside = (0..3).any(|i| x > i as f64 + MARGIN && x < i as f64 + 1.0 - MARGIN);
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

fn worlds_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds")
}

fn load(file: &str) -> World {
    World::from_file(worlds_dir().join(file)).unwrap_or_else(|e| panic!("{e}"))
}

/// A world's mission as an [`Ltl`] over a table of its atoms.
fn convert(f: &Formula, atoms: &mut Vec<Atom>) -> Ltl {
    let b = |f: Ltl| Box::new(f);
    match f {
        Formula::True => Ltl::True,
        Formula::False => Ltl::False,
        Formula::Atom(a) => {
            let i = atoms.iter().position(|x| x == a).unwrap_or_else(|| {
                atoms.push(a.clone());
                atoms.len() - 1
            });
            Ltl::Atom(i)
        }
        Formula::Not(a) => Ltl::Not(b(convert(a, atoms))),
        Formula::And(x, y) => Ltl::And(b(convert(x, atoms)), b(convert(y, atoms))),
        Formula::Or(x, y) => Ltl::Or(b(convert(x, atoms)), b(convert(y, atoms))),
        Formula::Next(a) => Ltl::Next(b(convert(a, atoms))),
        Formula::Until(x, y) => Ltl::Until(b(convert(x, atoms)), b(convert(y, atoms))),
        Formula::Release(x, y) => Ltl::Release(b(convert(x, atoms)), b(convert(y, atoms))),
    }
}

/// ψ on the plan's lasso, with labels from the positions and the area polygons.
fn mission_holds(world: &World, plan: &Plan) -> bool {
    let mut atoms = vec![];
    let f = convert(&world.formula, &mut atoms);
    let inside = |i: usize, t: usize, area: AreaRef| {
        let p = plan.robots[i].positions[t];
        match area {
            AreaRef::Region(r) => world.regions[r].polygon.contains(p, 1e-9),
            AreaRef::Obstacle(o) => world.obstacles[o].polygon.interior_contains(p, 0.0),
        }
    };
    let word: Vec<Vec<bool>> = (0..=plan.horizon)
        .map(|t| {
            atoms
                .iter()
                .map(|a| match a {
                    Atom::In { robot, area } => inside(*robot, t, *area),
                    Atom::Count {
                        robots,
                        area,
                        cmp,
                        bound,
                    } => {
                        let n = robots.iter().filter(|&&i| inside(i, t, *area)).count();
                        match cmp {
                            Cmp::Ge => n >= *bound,
                            Cmp::Le => n <= *bound,
                            Cmp::Eq => n == *bound,
                            Cmp::Gt => n > *bound,
                            Cmp::Lt => n < *bound,
                            Cmp::Ne => n != *bound,
                        }
                    }
                })
                .collect()
        })
        .collect();
    holds(&f, &word, plan.loop_start)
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
                "{file}: ψ does not hold on the plan by this file's evaluator"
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
}

#[test]
fn every_shipped_world_is_planned_here() {
    let mut files: Vec<String> = std::fs::read_dir(worlds_dir())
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

// ---------------------------------------------------------------------------
// Certificates.

fn guard_time(g: &Guard) -> usize {
    match *g {
        Guard::InCell { t, .. }
        | Guard::InHull { t, .. }
        | Guard::Separation { t, .. }
        | Guard::Bound { t, .. }
        | Guard::Passage { t, .. } => t,
        Guard::LoopClosure { horizon, .. } => horizon,
    }
}

/// `g` with its step moved from `t` to `t − from + to`, and its robots renamed by `map`.
fn moved(g: &Guard, from: usize, to: usize, map: &[usize]) -> Guard {
    match *g {
        Guard::InCell { robot, t, cell } => Guard::InCell {
            robot: map[robot],
            t: t - from + to,
            cell,
        },
        Guard::InHull { robot, t, hull } => Guard::InHull {
            robot: map[robot],
            t: t - from + to,
            hull,
        },
        Guard::Passage {
            robot,
            t,
            from: a,
            to: b,
        } => Guard::Passage {
            robot: map[robot],
            t: t - from + to,
            from: a,
            to: b,
        },
        Guard::Separation {
            a,
            b,
            t,
            axis,
            positive,
        } => {
            // sign · (p_a − p_b) ≥ ε with a < b: swapping the robots flips the sign.
            let (a, b, positive) = if map[a] < map[b] {
                (map[a], map[b], positive)
            } else {
                (map[b], map[a], !positive)
            };
            Guard::Separation {
                a,
                b,
                t: t - from + to,
                axis,
                positive,
            }
        }
        Guard::Bound {
            robot,
            t,
            axis,
            upper,
            at,
        } => Guard::Bound {
            robot: map[robot],
            t: t - from + to,
            axis,
            upper,
            at,
        },
        Guard::LoopClosure { .. } => panic!("a loop closure in a shift-invariant certificate"),
    }
}

/// `g` `shift` steps later; a loop closure's horizon and loop start move too.
fn later(g: &Guard, shift: usize) -> Guard {
    match *g {
        Guard::LoopClosure { horizon, k } => Guard::LoopClosure {
            horizon: horizon + shift,
            k: k + shift,
        },
        other => at_step(&other, guard_time(&other) + shift),
    }
}

/// `g` at step `to` (a loop closure unchanged).
fn at_step(g: &Guard, to: usize) -> Guard {
    let mut g = *g;
    match &mut g {
        Guard::InCell { t, .. }
        | Guard::InHull { t, .. }
        | Guard::Separation { t, .. }
        | Guard::Bound { t, .. }
        | Guard::Passage { t, .. } => *t = to,
        Guard::LoopClosure { .. } => {}
    }
    g
}

/// The guard of `a` that `b` moves and where to, when `b` is `a` with
/// exactly one guard moved to another step, or its loop closure to another
/// loop start; a lasso's end (both with a loop closure) may first move
/// along with the horizon, as a whole.
fn moved_guard(a: &[Guard], b: &[Guard]) -> Option<(Guard, Guard)> {
    if a.len() != b.len() {
        return None;
    }
    let closure = |c: &[Guard]| {
        c.iter().find_map(|g| match *g {
            Guard::LoopClosure { horizon, .. } => Some(horizon),
            _ => None,
        })
    };
    let aligned: Vec<Guard> = match (closure(a), closure(b)) {
        (Some(ha), Some(hb)) if hb >= ha => a.iter().map(|g| later(g, hb - ha)).collect(),
        (Some(_), Some(_)) => return None,
        _ => a.to_vec(),
    };
    let gone: Vec<&Guard> = aligned.iter().filter(|g| !b.contains(g)).collect();
    let new: Vec<&Guard> = b.iter().filter(|g| !aligned.contains(g)).collect();
    let (&[&g], &[&n]) = (gone.as_slice(), new.as_slice()) else {
        return None;
    };
    let moved = match (g, n) {
        (Guard::LoopClosure { horizon: hg, k: kg }, Guard::LoopClosure { horizon: hn, k: kn }) => {
            hg == hn && kg != kn
        }
        (Guard::LoopClosure { .. }, _) | (_, Guard::LoopClosure { .. }) => false,
        _ => guard_time(&g) != guard_time(&n) && at_step(&g, 0) == at_step(&n, 0),
    };
    moved.then_some((g, n))
}

/// Robot renamings onto robots with the same dynamics and bounds.
fn renamings(world: &World, guards: &[Guard]) -> Vec<Vec<usize>> {
    let n = world.robots.len();
    let same = |x: usize, y: usize| {
        let (p, q) = (&world.robots[x], &world.robots[y]);
        p.a == q.a && p.b == q.b && p.u_max == q.u_max && p.x_max == q.x_max
    };
    let mut involved: Vec<usize> = vec![];
    for g in guards {
        match *g {
            Guard::InCell { robot, .. }
            | Guard::InHull { robot, .. }
            | Guard::Bound { robot, .. }
            | Guard::Passage { robot, .. } => involved.push(robot),
            Guard::Separation { a, b, .. } => involved.extend([a, b]),
            Guard::LoopClosure { .. } => {}
        }
    }
    involved.sort_unstable();
    involved.dedup();
    let mut maps = vec![];
    match involved[..] {
        [r] => {
            for x in (0..n).filter(|&x| same(x, r)) {
                let mut map: Vec<usize> = (0..n).collect();
                map.swap(r, x);
                maps.push(map);
            }
        }
        [r, s] => {
            for x in 0..n {
                for y in (0..n).filter(|&y| y != x) {
                    if same(x, r) && same(y, s) {
                        let mut map: Vec<usize> = (0..n).collect();
                        map[r] = x;
                        map[s] = y;
                        maps.push(map);
                    }
                }
            }
        }
        _ => maps.push((0..n).collect()),
    }
    maps
}

/// Plans `world` (`file` names it in messages) recording certificates and
/// checks each one; returns the plan, with its certificates.
fn certificates_of_world_are_sound(file: &str, world: World) -> Solved {
    let options = PlanOptions {
        record_certificates: true,
        ..Default::default()
    };
    let solved: Solved = smcplan::plan(&world, &options).unwrap_or_else(|e| panic!("{file}: {e}"));
    assert!(
        matches!(solved.outcome, Outcome::Sat(_)),
        "{file}: {:?}",
        solved.outcome
    );
    assert!(
        !solved.learnt.is_empty(),
        "{file}: no certificate was learnt"
    );
    assert_eq!(solved.learnt.len(), solved.stats.certificates, "{file}");
    // Every robot starts at rest (A x0 = x0), so a shift-invariant pattern
    // is blocked from shift 1 on.
    for r in &world.robots {
        let ax: DVector<f64> = &r.a * &r.x0;
        assert!(
            (ax - &r.x0).amax() <= 1e-12,
            "{file}: {} is not at rest",
            r.name
        );
    }
    let mut shifted_checks = 0;
    for (n, learnt) in solved.learnt.iter().enumerate() {
        let guards = &learnt.guards;
        assert!(!guards.is_empty(), "{file}: certificate {n} is empty");
        assert!(
            guards_infeasible(&world, guards, false, &mut Default::default()),
            "{file}: certificate {n} is feasible on its own: {guards:?}"
        );
        let with_loop = guards
            .iter()
            .any(|g| matches!(g, Guard::LoopClosure { .. }));
        if !learnt.shift_invariant {
            // The planner also blocks every earlier copy of a start-dependent
            // certificate (the robots start at rest, so they could wait):
            // each copy must be infeasible too.
            if !with_loop {
                let first = guards.iter().map(guard_time).min().unwrap_or(0);
                let same: Vec<usize> = (0..world.robots.len()).collect();
                for to in 0..first {
                    let copy: Vec<Guard> =
                        guards.iter().map(|g| moved(g, first, to, &same)).collect();
                    // A passage into step 0 does not exist; the planner skips such copies.
                    if copy
                        .iter()
                        .any(|g| matches!(g, Guard::Passage { t: 0, .. }))
                    {
                        continue;
                    }
                    assert!(
                        guards_infeasible(&world, &copy, false, &mut Default::default()),
                        "{file}: start-dependent certificate {n} {guards:?} is feasible earlier, as {copy:?}"
                    );
                    shifted_checks += 1;
                }
            }
            continue;
        }
        if guards
            .iter()
            .any(|g| matches!(g, Guard::LoopClosure { .. }))
        {
            // About the lasso's end: it must hold at later horizons, with
            // every step and the loop moved along.
            for shift in 1..=3 {
                let variant: Vec<Guard> = guards.iter().map(|g| later(g, shift)).collect();
                assert!(
                    guards_infeasible(&world, &variant, false, &mut Default::default()),
                    "{file}: end-anchored certificate {n} {guards:?} is feasible as {variant:?}"
                );
                shifted_checks += 1;
            }
            continue;
        }
        let first = guards.iter().map(guard_time).min().unwrap_or(0);
        // Early starts, and later ones: with more steps before it the
        // pattern has more room to be met, so later shifts are the harder test.
        let run_in = smcplan::search::convex::run_in_steps(&world);
        let shifts = [1, 2, 3, first + 1, first + run_in + 3];
        for map in renamings(&world, guards) {
            for shift in shifts {
                let variant: Vec<Guard> = guards
                    .iter()
                    .map(|g| moved(g, first, shift, &map))
                    .collect();
                assert!(
                    guards_infeasible(&world, &variant, false, &mut Default::default()),
                    "{file}: shift-invariant certificate {n} {guards:?} is feasible as {variant:?}"
                );
                shifted_checks += 1;
            }
        }
    }
    eprintln!(
        "{file}: {} certificates, {shifted_checks} shifted variants checked",
        solved.learnt.len()
    );
    solved
}

/// Also: the certificates learnt by analogy, some of them with the loop
/// start moved, are each an earlier one with one guard moved; a lone
/// robot learns no longer loops (its loop starts move by analogy).
#[test]
fn certificates_are_sound_fig1_reach_avoid() {
    let solved =
        certificates_of_world_are_sound("fig1-reach-avoid.toml", load("fig1-reach-avoid.toml"));
    let (by_analogy, loop_moved) = analogies_move_one_guard(&solved);
    assert!(by_analogy > 0, "no certificate was learnt by analogy");
    assert!(
        loop_moved > 0,
        "no certificate by analogy moved a loop start"
    );
    assert_eq!(longer_loops_extend_failed_ends(&solved), 0);
    // Its certificates are over bounds, and some keep one side of a box
    // alone: such a clause blocks every cell on that side.
    let one_sided = solved.learnt.iter().any(|learnt| {
        learnt.guards.iter().any(|g| match *g {
            Guard::Bound {
                t, axis, upper, ..
            } => !learnt.guards.iter().any(|h| {
                matches!(*h, Guard::Bound { t: u, axis: a, upper: v, .. } if u == t && a == axis && v != upper)
                    || matches!(*h, Guard::InCell { t: u, .. } if u == t)
            }),
            _ => false,
        })
    });
    assert!(one_sided, "no certificate keeps one side of a box alone");
}

/// How many certificates `solved` learnt by analogy, and how many of them
/// moved a loop start, checking that each is one learnt before it with one
/// guard moved to another step, or its loop start moved (each is checked
/// sound like the others by `certificates_of_world_are_sound`).
fn analogies_move_one_guard(solved: &Solved) -> (usize, usize) {
    let (mut by_analogy, mut loop_moved) = (0, 0);
    for (n, learnt) in solved.learnt.iter().enumerate() {
        if !learnt.by_analogy {
            continue;
        }
        let moves: Vec<(Guard, Guard)> = solved.learnt[..n]
            .iter()
            .filter_map(|o| moved_guard(&o.guards, &learnt.guards))
            .collect();
        assert!(
            !moves.is_empty(),
            "certificate {n} by analogy, {:?}, moves no earlier one's guard",
            learnt.guards
        );
        by_analogy += 1;
        if moves
            .iter()
            .any(|(g, _)| matches!(g, Guard::LoopClosure { .. }))
        {
            loop_moved += 1;
        }
    }
    (by_analogy, loop_moved)
}

/// A lone robot's proposals are relaxed where ψ does not need their cells
/// (`smcplan::search::relax`). The relaxed search is used; its plan passes the
/// re-check; and it is never longer than the plan of whole cell plans,
/// which no relaxed certificate can block (each is a relaxation of the
/// proposal's program). Its certificates, hulls among their guards, are
/// checked like the others in `certificates_are_sound_fig1_reach_avoid`.
#[test]
fn relaxed_plans_are_no_longer_than_cell_plans() {
    for file in [
        "fig1-reach-avoid.toml",
        "fig1-visit-1.toml",
        "fig1-visit-2.toml",
    ] {
        let world = load(file);
        let relaxed = smcplan::plan(&world, &PlanOptions::default()).expect(file);
        let plain = PlanOptions {
            no_relax: true,
            ..Default::default()
        };
        let plain = smcplan::plan(&world, &plain).expect(file);
        let (Outcome::Sat(a), Outcome::Sat(b)) = (&relaxed.outcome, &plain.outcome) else {
            panic!("{file}: {:?} / {:?}", relaxed.outcome, plain.outcome);
        };
        assert!(
            relaxed.stats.relaxed_proposals > 0,
            "{file}: nothing relaxed"
        );
        assert_eq!(plain.stats.relaxed_proposals, 0, "{file}");
        assert!(
            a.horizon <= b.horizon,
            "{file}: relaxed plan of {} samples, cell plan of {}",
            a.horizon,
            b.horizon
        );
        if let Err(problems) = smcplan::plan::verify(&world, a) {
            panic!("{file}: {problems:?}");
        }
        eprintln!(
            "{file}: relaxed L = {} ({} iterations), cells L = {} ({} iterations)",
            a.horizon, relaxed.stats.iterations, b.horizon, plain.stats.iterations
        );
    }
}

/// At dwell 4 with 3 integrators per axis, one robot's certificates are
/// searched as free-start windows first (`convex::certificate`), the
/// lasso's end among them; these are checked at their shifts like the others.
#[test]
fn certificates_are_sound_fig1_reach_avoid_dwell_4() {
    let world = load("fig1-reach-avoid.toml")
        .with_integrators(3)
        .and_then(|w| w.with_dwell(4))
        .expect("fig1-reach-avoid takes 3 integrators and dwell 4");
    let solved = certificates_of_world_are_sound("fig1-reach-avoid.toml (k = 3, dwell 4)", world);
    let end_anchored = solved
        .learnt
        .iter()
        .filter(|l| {
            l.shift_invariant
                && l.guards
                    .iter()
                    .any(|g| matches!(g, Guard::LoopClosure { .. }))
        })
        .count();
    assert!(
        end_anchored > 0,
        "no certificate about the lasso's end was learnt: the free loop windows go unchecked"
    );
}

/// Also: in a team at dwell 1, one robot's lasso's end that failed is
/// learnt with longer loops through it (the same guards, the loop starting
/// earlier), and moved by analogy onto later proposals; those are checked
/// like every other certificate.
#[test]
fn certificates_are_sound_cross_2() {
    let world = load("cross-2.toml");
    let robots_in_world = world.robots.len();
    let solved = certificates_of_world_are_sound("cross-2.toml", world);
    assert!(
        longer_loops_extend_failed_ends(&solved) > 0,
        "no lasso's end was learnt with longer loops"
    );
    // One robot's lasso's ends are moved by analogy in a team too.
    let (by_analogy, _) = analogies_move_one_guard(&solved);
    assert!(by_analogy > 0, "no certificate was learnt by analogy");
    for learnt in solved.learnt.iter().filter(|l| l.by_analogy) {
        let robots: Vec<usize> = (0..robots_in_world)
            .filter(|&i| {
                learnt
                    .guards
                    .iter()
                    .any(|g| !matches!(g, Guard::LoopClosure { .. }) && g.involves(i))
            })
            .collect();
        assert_eq!(
            robots.len(),
            1,
            "by analogy over robots {robots:?}: {learnt:?}"
        );
        assert!(
            learnt
                .guards
                .iter()
                .any(|g| matches!(g, Guard::LoopClosure { .. })),
            "by analogy in a team without a loop closure: {learnt:?}"
        );
    }
}

/// How many longer loops `solved` learnt, checking that each extends a run
/// of loop starts down from a lasso's end that a proposal failed on: the
/// same guards, a later loop start.
fn longer_loops_extend_failed_ends(solved: &Solved) -> usize {
    let mut longer = 0;
    for learnt in solved.learnt.iter().filter(|l| !l.from_proposal) {
        let loop_start = |guards: &[Guard]| {
            guards.iter().find_map(|g| match *g {
                Guard::LoopClosure { horizon, k } => Some((horizon, k)),
                _ => None,
            })
        };
        let Some((horizon, k)) = loop_start(&learnt.guards) else {
            panic!("a certificate not from a proposal without a loop: {learnt:?}");
        };
        let same_end = |other: &[Guard]| {
            other.len() == learnt.guards.len()
                && other
                    .iter()
                    .zip(&learnt.guards)
                    .all(|(a, b)| matches!(a, Guard::LoopClosure { .. }) || a == b)
        };
        let origin = solved.learnt.iter().any(|o| {
            o.from_proposal
                && same_end(&o.guards)
                && loop_start(&o.guards).is_some_and(|(h, ko)| h == horizon && ko > k)
        });
        assert!(
            origin,
            "longer loop {learnt:?} has no failed lasso's end it extends"
        );
        longer += 1;
    }
    longer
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
