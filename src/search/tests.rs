//! Unit tests of the search's inner steps that the worlds in `tests/` do
//! not reach one at a time: the separation hints, asking with them, the
//! memory of a pair's feasible program, and the bound literals a lone
//! robot's certificates are learnt over.

use super::convex::{self, ConvexStats, Guard};
use super::encode::{Encoding, SeparationHints};
use super::repair::{ask_with_hints, separation_hints};
use super::team::{FeasibleSets, FewerRobots};
use crate::world::World;

/// Two robots side by side in one open room: every step needs a
/// separation literal between them.
const ROOM: &str = r#"
[workspace]
bounds = [0, 2, 0, 1]
[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[[robot]]
name = "r2"
start = [1.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[mission]
epsilon = 0.2
formula = "true"
"#;

/// The SAT solver's first proposal at horizon `l`, the horizons up to
/// it added.
fn first_proposal(enc: &mut Encoding, l: usize) -> Vec<(varisat::Lit, Guard)> {
    for h in 1..=l {
        enc.add_horizon(h);
    }
    enc.solve(l, &[], &SeparationHints::new())
        .expect("the solver answers")
        .expect("the room has a plan")
}

/// Robot `i`'s solution alone at these positions (one integrator: the
/// state is the position).
fn trajectory(i: usize, positions: &[[f64; 2]]) -> convex::Trajectory {
    let mut states = vec![vec![]; i + 1];
    states[i] = positions.iter().map(|p| p.to_vec()).collect();
    convex::Trajectory {
        states,
        inputs: vec![vec![]; i + 1],
    }
}

/// A pair's program found feasible is remembered at its horizon: asked
/// again for the same guards, no program is solved; a pair whose
/// guards differ is solved.
#[test]
fn a_feasible_pair_is_solved_once() {
    let world = World::from_toml_str(ROOM, "room.toml", "room").expect("the room is valid");
    let mut enc = Encoding::new(&world);
    let l = 2;
    let first = first_proposal(&mut enc, l);
    // The same cells with r1 left of r2 throughout, where they start.
    let r1 = trajectory(0, &[[0.5, 0.5]; 3]);
    let r2 = trajectory(1, &[[1.5, 0.5]; 3]);
    let hints = separation_hints(&enc, &first, &[Some(&r1), Some(&r2)], l, 1, false);
    let proposal = ask_with_hints(&mut enc, l, &first, &hints)
        .expect("the solver answers")
        .expect("the room has a plan");
    let guards: Vec<Guard> = proposal.iter().map(|&(_, g)| g).collect();
    let (mut convex, mut known) = (ConvexStats::default(), FeasibleSets::new());
    let alone = [None, None];
    let mut ask = |guards: &[Guard], convex: &mut ConvexStats| {
        let before = convex.solves;
        let conflict = FewerRobots {
            world: &world,
            l,
            guards,
            alone: &alone,
            convex,
            known: &mut known,
        }
        .infeasible_together(&[0, 1]);
        (conflict.is_some(), convex.solves - before)
    };
    assert_eq!(
        ask(&guards, &mut convex),
        (false, 1),
        "the room's proposal is feasible"
    );
    assert_eq!(ask(&guards, &mut convex), (false, 0), "remembered");
    // Without its loop closure the pair's program is another one.
    let open: Vec<Guard> = guards
        .iter()
        .copied()
        .filter(|g| !matches!(g, Guard::LoopClosure { .. }))
        .collect();
    assert_ne!(open.len(), guards.len());
    assert_eq!(ask(&open, &mut convex), (false, 1));
}

/// Only a direction the robots' own solutions keep at every sample of
/// the step is hinted with `only_kept`; without, every close pair is.
#[test]
fn only_kept_directions_are_hinted() {
    let world = World::from_toml_str(ROOM, "room.toml", "room").expect("the room is valid");
    let mut enc = Encoding::new(&world);
    let l = 2;
    let proposal = first_proposal(&mut enc, l);
    // r1 stays put on the left; r2 comes from the right and meets it
    // at step 2, where no direction is kept.
    let r1 = trajectory(0, &[[0.5, 0.5], [0.5, 0.5], [0.5, 0.5]]);
    let r2 = trajectory(1, &[[1.5, 0.5], [1.5, 0.5], [0.5, 0.5]]);
    let alone = [Some(&r1), Some(&r2)];
    let kept = separation_hints(&enc, &proposal, &alone, l, 1, true);
    let every = separation_hints(&enc, &proposal, &alone, l, 1, false);
    assert_eq!(kept.keys().collect::<Vec<_>>(), vec![&(0, 1, 1)]);
    assert_eq!(
        every.keys().collect::<Vec<_>>(),
        vec![&(0, 1, 1), &(0, 1, 2)]
    );
    // r1 is to the left: a.x − b.x is the lowest score.
    let scores = kept[&(0, 1, 1)];
    assert!(scores[1] > scores[0], "{scores:?}");
}

/// A hinted direction the learnt clauses forbid costs only itself: the
/// other steps keep theirs.
#[test]
fn a_clashing_hint_is_given_up_alone() {
    let world = World::from_toml_str(ROOM, "room.toml", "room").expect("the room is valid");
    let mut enc = Encoding::new(&world);
    let l = 3;
    let proposal = first_proposal(&mut enc, l);
    // r1 to the left of r2 at every step: a.x − b.x ≤ −margin.
    let mut hints = SeparationHints::new();
    for t in 1..=l {
        hints.insert((0, 1, t), [-1.0, 1.0, 0.0, 0.0]);
    }
    let left = |t| Guard::Separation {
        a: 0,
        b: 1,
        t,
        axis: 0,
        positive: false,
    };
    let forbidden = enc.guard_literal(&left(2)).expect("step 2 has separations");
    enc.block(&[forbidden]);
    let model = ask_with_hints(&mut enc, l, &proposal, &hints)
        .expect("the solver answers")
        .expect("the other directions are still allowed");
    let guards: Vec<Guard> = model.iter().map(|&(_, g)| g).collect();
    assert!(guards.contains(&left(1)), "{guards:?}");
    assert!(guards.contains(&left(3)), "{guards:?}");
    assert!(!guards.contains(&left(2)), "{guards:?}");
}

/// A 3 × 3 world around a central obstacle whose only ways into region c
/// cross two cells narrower than twice the margin (cell 3, y in
/// [1.0, 1.2], and cell 6, y in [1.8, 2.0]): their planning polygons are
/// segments (y = 1.1 and y = 1.9), too thin to clip. `FORMULA` is replaced
/// by each test's mission.
const NARROW: &str = r#"
[workspace]
bounds = [0.0, 3.0, 0.0, 3.0]
[[obstacle]]
name = "o"
box = [1.2, 1.8, 1.2, 1.8]
[[region]]
name = "a"
box = [0.0, 1.0, 0.0, 1.0]
[[region]]
name = "b"
box = [2.0, 3.0, 0.0, 1.0]
[[region]]
name = "c"
box = [0.0, 1.0, 2.0, 3.0]
[[region]]
name = "d"
box = [2.0, 3.0, 2.0, 3.0]
[[robot]]
name = "r1"
start = [1.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[mission]
epsilon = 0.2
formula = "FORMULA"
[planner]
max_horizon = 14
"#;

fn narrow(formula: &str) -> World {
    let text = NARROW.replace("FORMULA", formula);
    World::from_toml_str(&text, "narrow.toml", "narrow").expect("the narrow world is valid")
}

/// Every cell's literal implies the bound literals that stand for it in a
/// lone robot's programs ([`Encoding::as_bounds`]), the narrow cells'
/// included: a certificate over those bounds must block the proposal it
/// was learnt from, or the SAT solver proposes it again.
#[test]
fn a_cell_implies_the_bounds_that_stand_for_it() {
    let world = narrow("true");
    let mut enc = Encoding::new(&world);
    let l = 6;
    for h in 1..=l {
        enc.add_horizon(h);
    }
    let hints = SeparationHints::new();
    let mut narrow_bounds = 0;
    for t in 1..=l {
        for cell in 0..world.cells.len() {
            let guard = Guard::InCell { robot: 0, t, cell };
            let lit = enc.guard_literal(&guard).expect("a step of the horizon");
            let reachable = enc.solve(l, &[lit], &hints).expect("the solver answers");
            if reachable.is_none() {
                continue;
            }
            for (bound, b) in enc.as_bounds(&[(lit, guard)]) {
                assert!(matches!(b, Guard::Bound { .. }), "{guard:?}: {b:?}");
                let without = enc.solve(l, &[lit, !bound], &hints);
                assert!(
                    without.expect("the solver answers").is_none(),
                    "{guard:?} does not imply {b:?}"
                );
                narrow_bounds += usize::from(cell == 3 || cell == 6);
            }
        }
    }
    assert!(narrow_bounds > 0, "the narrow cells are reachable");
}

/// Persistence in c, and missions that amount to it or to reaching c,
/// are planned at the shortest horizon (as an independent MILP of the
/// same semantics finds) in a few iterations, relaxed or not; each plan
/// passes the re-check and ψ holds on its lasso by direct semantics. They
/// once proposed one lasso forever: its certificate named the narrow
/// cell's planning side, a bound its cell's literal did not imply.
#[test]
fn persistence_behind_narrow_cells_is_planned() {
    for (formula, horizon) in [
        ("F G (r1 in c)", 6),
        ("X F G (r1 in c)", 6),
        ("F (((r1 in d) & (r1 in c)) U F (r1 in c))", 6),
        ("G F (r1 in c)", 6),
        (
            "F G !(r1 in a | r1 in b | r1 in c | r1 in d) & F (r1 in c)",
            7,
        ),
    ] {
        let world = narrow(formula);
        for no_relax in [false, true] {
            let options = crate::PlanOptions {
                timeout: Some(std::time::Duration::from_secs(10)),
                no_relax,
                ..crate::PlanOptions::default()
            };
            let solved = crate::plan(&world, &options).expect("the search runs");
            let crate::Outcome::Sat(plan) = &solved.outcome else {
                panic!("{formula} (no_relax {no_relax}): {:?}", solved.outcome);
            };
            assert_eq!(plan.horizon, horizon, "{formula} (no_relax {no_relax})");
            assert!(
                solved.stats.iterations <= 10,
                "{formula} (no_relax {no_relax}): {} iterations",
                solved.stats.iterations
            );
            if let Err(problems) = crate::plan::verify(&world, plan) {
                panic!("{formula}: the plan fails the re-check: {problems:?}");
            }
            assert!(crate::plan::formula_holds(&world, plan), "{formula}");
        }
    }
}
