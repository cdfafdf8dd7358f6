//! Unit tests of the search's inner steps that the worlds in `tests/` do
//! not reach one at a time: the separation hints, asking with them, and the
//! memory of a pair's feasible program.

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
