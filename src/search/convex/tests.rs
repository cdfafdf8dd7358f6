//! Unit tests of the program side: rows, blocks, recent solutions.

use super::block_solver::Block;
use super::guards::Guard;
use super::program::run_clarabel;
use super::recent::RecentSolutions;
use super::rows::{base_rows, guard_rows, held_in_place, Layout, Row, Rows, VarKey};
use super::{ConvexStats, LpOutcome};
use crate::world::World;

/// A layout with `n` free variables and no robots, for hand-made programs.
fn bare_layout(world: &World, n: usize) -> Layout {
    let mut layout = Layout::new(world, 1, &[], false);
    layout.n_vars = n;
    layout.slacks = n..n;
    layout
}

/// The program of `guards` for robot 0 over `steps`, with the
/// workspace's rows left out where a guard holds the robot (`trust`)
/// or kept everywhere; and its number of rows.
fn program_of(world: &World, steps: usize, guards: &[Guard], trust: bool) -> (bool, usize) {
    let layout = Layout::new(world, steps, &[0], false);
    let held = if trust {
        held_in_place(world, &layout, guards)
    } else {
        vec![]
    };
    let mut rows = Rows::default();
    base_rows(world, &layout, false, &held, &mut rows);
    for (g, guard) in guards.iter().enumerate() {
        guard_rows(world, &layout, guard, g, &mut rows);
    }
    let n_rows = rows.eq.len() + rows.le.len();
    let outcome = run_clarabel(
        world,
        &layout,
        &rows,
        guards.len(),
        &mut ConvexStats::default(),
        false,
    );
    (matches!(outcome, LpOutcome::Feasible(_)), n_rows)
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
    /// Leaving out the workspace's rows where a cell holds the robot
    /// keeps the feasible set: a walk on the cell graph, its cells
    /// guarded at some of its steps, is feasible with them exactly when
    /// it is without them, and the program has four rows fewer per
    /// guarded step.
    #[test]
    fn cells_stand_in_for_the_workspace(
        moves in proptest::collection::vec((0usize..8, proptest::bool::ANY), 4..30),
    ) {
        let world = World::from_file("worlds/fig1-reach-avoid.toml")
            .expect("shipped world loads");
        let mut cell = world.start_cell(0);
        let mut guards = vec![];
        for (t, &(pick, guarded)) in moves.iter().enumerate() {
            let neighbours = &world.cells[cell].neighbours;
            if pick < neighbours.len() {
                cell = neighbours[pick];
            }
            if guarded {
                guards.push(Guard::InCell { robot: 0, t: t + 1, cell });
            }
        }
        let steps = moves.len();
        let (kept, kept_rows) = program_of(&world, steps, &guards, false);
        let (trusted, trusted_rows) = program_of(&world, steps, &guards, true);
        proptest::prop_assert_eq!(kept, trusted, "{:?}", guards);
        proptest::prop_assert_eq!(kept_rows, trusted_rows + 4 * guards.len());
    }
}

#[test]
fn a_variable_has_the_same_key_at_every_horizon() {
    let world = World::from_file("worlds/cross-2.toml").expect("shipped world loads");
    let short = Layout::new(&world, 2, &[0, 1], false);
    let long = Layout::new(&world, 3, &[0, 1], true);
    for (i, t, k) in [(0, 0, 0), (0, 1, 3), (1, 1, 2)] {
        let key = short.key(&world, short.x(&world, i, t, k));
        assert_eq!(key, long.key(&world, long.x(&world, i, t, k)));
        assert_eq!(key.map(|k| (k.robot, k.input, k.t)), Some((i, false, t)));
        let input = short.key(&world, short.u(&world, i, t, 1));
        assert_eq!(input, long.key(&world, long.u(&world, i, t, 1)));
        assert_eq!(input.map(|k| (k.robot, k.input, k.k)), Some((i, true, 1)));
    }
    // The objective's |u| bounds mean nothing outside their program.
    assert_eq!(long.key(&world, long.s(&world, 1, 0, 0)), None);
}

#[test]
fn a_known_solution_answers_only_the_blocks_it_satisfies() {
    let key = |t| VarKey {
        robot: 0,
        input: false,
        t,
        k: 0,
    };
    let mut recent = RecentSolutions::default();
    recent.remember(vec![(key(1), 1.5), (key(0), 0.5), (key(2), 3.0)]);
    let block = Block {
        vars: vec![4, 7],
        rows: vec![0, 1],
    };
    let keys = [Some(key(0)), Some(key(1))];
    // x4 + x7 = 2 and x4 ≤ 1: the known 0.5, 1.5 satisfy it.
    let fits = [
        (vec![(4, 1.0), (7, 1.0)], 2.0, None),
        (vec![(4, 1.0)], 1.0, Some(0)),
    ];
    let fits: Vec<&Row> = fits.iter().collect();
    assert_eq!(
        recent.satisfying(&keys, &block, &fits, 1),
        Some(vec![0.5, 1.5])
    );
    // x4 ≥ 0.6 (a guard's row) is missed by more than the tolerance.
    let misses = [
        (vec![(4, 1.0), (7, 1.0)], 2.0, None),
        (vec![(4, -1.0)], -0.6, Some(0)),
    ];
    let misses: Vec<&Row> = misses.iter().collect();
    assert_eq!(recent.satisfying(&keys, &block, &misses, 1), None);
    // A miss within the tolerance is clarabel's own accuracy, and fits.
    let close = [
        (vec![(4, 1.0), (7, 1.0)], 2.0 + 1e-9, None),
        (vec![(4, 1.0)], 1.0, Some(0)),
    ];
    let close: Vec<&Row> = close.iter().collect();
    assert!(recent.satisfying(&keys, &block, &close, 1).is_some());
    // A variable the solution does not know (a later sample) is no answer.
    let unknown = [Some(key(0)), Some(key(5))];
    assert_eq!(recent.satisfying(&unknown, &block, &fits, 1), None);
}

#[test]
fn an_infeasible_block_alone_carries_the_farkas_weights() {
    let world = World::from_file("worlds/cross-2.toml").expect("shipped world loads");
    // Variable 3 is in no row: a block of its own that needs no solve.
    let layout = bare_layout(&world, 4);
    // Block {0, 1}: x0 + x1 = 1, x0, x1 ≥ 0 (guard 0), feasible.
    // Block {2}: x2 ≤ −1 (guard 1) and x2 ≥ 0 (guard 2), infeasible.
    let mut rows = Rows::default();
    rows.eq(vec![(0, 1.0), (1, 1.0)], 1.0, Some(0));
    rows.le(vec![(0, -1.0)], 0.0, Some(0));
    rows.le(vec![(1, -1.0)], 0.0, Some(0));
    rows.le(vec![(2, 1.0)], -1.0, Some(1));
    rows.le(vec![(2, -1.0)], 0.0, Some(2));
    match run_clarabel(
        &world,
        &layout,
        &rows,
        3,
        &mut ConvexStats::default(),
        false,
    ) {
        LpOutcome::Infeasible { weights } => {
            assert_eq!(
                weights[0], 0.0,
                "the feasible block has no weight: {weights:?}"
            );
            assert!(weights[1] > 0.0 && weights[2] > 0.0, "{weights:?}");
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
    // Without guard 2 both blocks are feasible, and so is the program.
    rows.le.pop();
    assert!(matches!(
        run_clarabel(
            &world,
            &layout,
            &rows,
            3,
            &mut ConvexStats::default(),
            false
        ),
        LpOutcome::Feasible(_)
    ));
}
