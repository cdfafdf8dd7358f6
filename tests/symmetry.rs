//! The world's symmetries against the programs themselves: a pattern and
//! its image under a symmetry are infeasible from a free start together or
//! feasible together, on random patterns of the paper's cross (one robot's
//! cells, a pair's cells and separations, a lasso's end); a pair's lasso
//! end is learnt for every like pair, a pattern of three robots for every
//! like triple; a world whose cells or dynamics are not symmetric gets no
//! symmetry; and a search that learns the images finds a plan at the same
//! horizon as one that does not.

use proptest::prelude::*;
use smcplan::search::convex::{self, ConvexStats, Guard};
use smcplan::search::encode::Encoding;
use smcplan::search::symmetry::world_symmetries;
use smcplan::world::variants;
use smcplan::{PlanOptions, World};

fn cross(n: usize, k: usize) -> World {
    World::from_toml_str(&variants::cross(n, k), "<cross>", "cross")
        .unwrap_or_else(|e| panic!("{e}"))
}

fn in_cell(robot: usize, t: usize, cell: usize) -> Guard {
    Guard::InCell { robot, t, cell }
}

/// Robots a and b apart at step t along direction `dir`: +x, −x, +y, −y.
fn separation(a: usize, b: usize, t: usize, dir: usize) -> Guard {
    Guard::Separation {
        a,
        b,
        t,
        axis: dir / 2,
        positive: dir.is_multiple_of(2),
    }
}

#[test]
fn the_cross_has_the_eight_symmetries_of_its_square() {
    // Seven besides the identity: the quarter turns and the four reflections.
    assert_eq!(world_symmetries(&cross(2, 2)).len(), 7);
    assert_eq!(world_symmetries(&cross(8, 3)).len(), 7);
}

#[test]
fn asymmetric_worlds_have_no_symmetry() {
    let fig1 = World::from_toml_str(&variants::fig1_reach_avoid(2), "<fig1>", "fig1-reach-avoid")
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(world_symmetries(&fig1).is_empty());
    // The cross with a robot slower along y than along x: its cells are
    // symmetric, its dynamics only under the reflections that keep the axes.
    let text = variants::cross(2, 2).replacen(
        "dynamics = { integrators = 2, dt = 0.5 }",
        "dynamics = { A = [[1, 0, 0.5, 0], [0, 1, 0, 0.25], [0, 0, 1, 0], [0, 0, 0, 1]], B = [[0.125, 0], [0, 0.03125], [0.5, 0], [0, 0.25]], position = [0, 1], dt = 0.5 }",
        1,
    );
    assert_ne!(
        text,
        variants::cross(2, 2),
        "the dynamics line was replaced"
    );
    let uneven =
        World::from_toml_str(&text, "<uneven>", "uneven").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(world_symmetries(&uneven).len(), 3);
}

/// Whether the pattern is infeasible from a free start (a lasso's end
/// when it has a loop closure), as the search tests it before learning it.
fn pattern_infeasible(world: &World, pattern: &[Guard]) -> bool {
    let mut stats = ConvexStats::default();
    if pattern
        .iter()
        .any(|g| matches!(g, Guard::LoopClosure { .. }))
    {
        convex::loop_pattern_holds(world, pattern, &mut stats)
    } else {
        convex::shift_invariant_pattern(world, pattern, &mut stats).is_some()
    }
}

/// Random patterns over steps 1..=3: robot 0's cell at each step (any
/// cell, so that some patterns are too fast to follow and some are not),
/// optionally robot 1's cells and a separation between them, optionally a
/// loop closure at step 3.
fn pattern(n_cells: usize) -> impl Strategy<Value = Vec<Guard>> {
    (
        proptest::collection::vec(0..n_cells, 3),
        proptest::option::of((
            proptest::collection::vec(0..n_cells, 2),
            1..=3usize,
            0..4usize,
        )),
        proptest::option::of(1..=3usize),
    )
        .prop_map(|(cells, pair, loop_start)| {
            let mut guards: Vec<Guard> = cells
                .iter()
                .enumerate()
                .map(|(t, &c)| in_cell(0, t + 1, c))
                .collect();
            if let Some((other, t, dir)) = pair {
                guards.push(in_cell(1, 2, other[0]));
                guards.push(in_cell(1, 3, other[1]));
                guards.push(separation(0, 1, t, dir));
            }
            if let Some(k) = loop_start {
                guards.push(Guard::LoopClosure { horizon: 3, k });
            }
            guards
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn a_pattern_and_its_images_are_infeasible_together(guards in pattern(cross(2, 2).cells.len())) {
        let world = cross(2, 2);
        let infeasible = pattern_infeasible(&world, &guards);
        for symmetry in world_symmetries(&world) {
            let image: Vec<Guard> = guards.iter().map(|g| symmetry.apply(g)).collect();
            prop_assert_eq!(
                pattern_infeasible(&world, &image),
                infeasible,
                "{:?} and its image {:?}", guards, image
            );
        }
    }
}

/// Both answers occur among patterns like the random ones: the property
/// above is not about feasible patterns only.
#[test]
fn patterns_of_both_kinds_map_onto_their_kind() {
    let world = cross(2, 2);
    let start = world.start_cell(0);
    let far = (0..world.cells.len())
        .max_by(|&a, &b| {
            let d = |c: usize| {
                let v = &world.cells[c].polygon.vertices;
                let w = &world.cells[start].polygon.vertices;
                (v[0][0] - w[0][0]).abs() + (v[0][1] - w[0][1]).abs()
            };
            d(a).total_cmp(&d(b))
        })
        .expect("cells");
    let stays = vec![in_cell(0, 1, start), in_cell(0, 2, start)];
    let jumps = vec![in_cell(0, 1, start), in_cell(0, 2, far)];
    assert!(!pattern_infeasible(&world, &stays));
    assert!(pattern_infeasible(&world, &jumps));
    for symmetry in world_symmetries(&world) {
        for (p, infeasible) in [(&stays, false), (&jumps, true)] {
            let image: Vec<Guard> = p.iter().map(|g| symmetry.apply(g)).collect();
            assert_eq!(pattern_infeasible(&world, &image), infeasible, "{image:?}");
        }
    }
}

/// Separations turn with the plane: two robots in neighbouring cells at
/// one step, each direction between them, against every image. Some
/// directions are infeasible (the robots are on the wrong sides) and some
/// are not, so a map that kept a direction it should reverse fails here.
#[test]
fn separations_turn_with_the_plane() {
    let world = cross(2, 2);
    let symmetries = world_symmetries(&world);
    let mut stats = ConvexStats::default();
    let (mut infeasible, mut feasible) = (0, 0);
    for a in 0..world.cells.len() {
        for &b in world.cells[a].neighbours.iter().filter(|&&b| b != a) {
            for dir in 0..4 {
                let pattern = [in_cell(0, 2, a), in_cell(1, 2, b), separation(0, 1, 2, dir)];
                let answer = convex::guards_infeasible(&world, &pattern, true, &mut stats);
                if answer {
                    infeasible += 1;
                } else {
                    feasible += 1;
                }
                for symmetry in &symmetries {
                    let image: Vec<Guard> = pattern.iter().map(|g| symmetry.apply(g)).collect();
                    assert_eq!(
                        convex::guards_infeasible(&world, &image, true, &mut stats),
                        answer,
                        "{pattern:?} and its image {image:?}"
                    );
                }
            }
        }
    }
    assert!(
        infeasible > 0 && feasible > 0,
        "{infeasible} infeasible, {feasible} feasible"
    );
}

/// The literals of `guards` at the encoding's current horizons.
fn literals(enc: &Encoding, guards: &[Guard]) -> Vec<varisat::Lit> {
    guards
        .iter()
        .map(|g| enc.guard_literal(g).expect("the guard has a literal"))
        .collect()
}

/// An encoding at horizon 3 that has learnt `pattern` as the search learns a
/// lasso's end: the certificate itself blocked, then its loop pattern.
fn learnt_lasso_end<'w>(world: &'w World, pattern: &[Guard]) -> Encoding<'w> {
    let mut enc = Encoding::new(world);
    enc.add_horizon(3);
    enc.clear_blocked();
    let own = literals(&enc, pattern);
    enc.block(&own);
    enc.add_loop_pattern(pattern.to_vec());
    enc
}

/// A lasso's end learnt for one robot is blocked at once, at the horizon
/// it was learnt at, for the like robot and in the symmetric cells: a
/// proposal that meets one of those images is known to fail without a
/// program of its own.
#[test]
fn a_lasso_end_is_blocked_at_once_for_every_image() {
    let world = cross(2, 2);
    let mut stats = ConvexStats::default();
    // Entering a neighbouring cell and resting there at once: infeasible
    // where the two cells' planning polygons are apart.
    let pattern = (0..world.cells.len())
        .flat_map(|a| world.cells[a].neighbours.iter().map(move |&b| (a, b)))
        .filter(|&(a, b)| a != b)
        .map(|(a, b)| {
            vec![
                in_cell(0, 2, a),
                in_cell(0, 3, b),
                Guard::LoopClosure { horizon: 3, k: 3 },
            ]
        })
        .find(|p| convex::loop_pattern_holds(&world, p, &mut stats))
        .expect("a lasso's end that cannot rest at once");
    let enc = learnt_lasso_end(&world, &pattern);
    let lits = |p: &[Guard]| literals(&enc, p);
    let like: Vec<Guard> = pattern.iter().map(|g| g.with_robots(&[1, 0])).collect();
    assert!(enc.blocked_within(&lits(&like)), "the like robot: {like:?}");
    for symmetry in world_symmetries(&world) {
        for p in [&pattern, &like] {
            let image: Vec<Guard> = p.iter().map(|g| symmetry.apply(g)).collect();
            assert!(enc.blocked_within(&lits(&image)), "{image:?}");
            assert!(
                convex::loop_pattern_holds(&world, &image, &mut stats),
                "{image:?}"
            );
        }
    }
    // Robot 0 resting in its start cell is no image of it.
    let start = world.start_cell(0);
    let rest = [in_cell(0, 2, start), in_cell(0, 3, start)];
    assert!(!enc.blocked_within(&lits(&rest)));
}

/// A pair's lasso end is learnt for every like ordered pair (at dwell > 1,
/// where the search uses it): the robots the loop closure alone holds are
/// left out of its program, so it is the pair's program from a free start,
/// the same for any two like robots. Each renamed pattern is blocked at
/// once and is infeasible on its own.
#[test]
fn a_pairs_lasso_end_is_blocked_for_every_like_pair() {
    // Pairs' lasso ends are renamed at dwell > 1 only.
    let mut world = cross(3, 2);
    world.planner.dwell = 4;
    let mut stats = ConvexStats::default();
    let holds = |p: &[Guard], stats: &mut ConvexStats| convex::loop_pattern_holds(&world, p, stats);
    // Robot 0 entering a neighbouring cell at the end, robot 1 in some cell
    // a separation apart from it, the lasso closing at once: a pair's
    // pattern that holds while robot 0's part alone does not.
    let n_cells = world.cells.len();
    let pattern = (0..n_cells)
        .flat_map(|a| world.cells[a].neighbours.iter().map(move |&b| (a, b)))
        .flat_map(|(a, b)| (0..n_cells).flat_map(move |c| (0..4).map(move |dir| (a, b, c, dir))))
        .map(|(a, b, c, dir)| {
            vec![
                in_cell(0, 2, a),
                in_cell(0, 3, b),
                in_cell(1, 3, c),
                separation(0, 1, 3, dir),
                Guard::LoopClosure { horizon: 3, k: 3 },
            ]
        })
        .find(|p| {
            let alone = [p[0], p[1], p[4]];
            holds(p, &mut stats) && !holds(&alone, &mut stats)
        })
        .expect("a pair's lasso end that fails only with the pair");
    let enc = learnt_lasso_end(&world, &pattern);
    for map in [[1, 0, 2], [0, 2, 1], [2, 1, 0], [1, 2, 0], [2, 0, 1]] {
        let like: Vec<Guard> = pattern.iter().map(|g| g.with_robots(&map)).collect();
        assert!(enc.blocked_within(&literals(&enc, &like)), "{like:?}");
        assert!(holds(&like, &mut stats), "{like:?}");
    }
}

/// A pattern of three robots is learnt for every like ordered triple: from
/// a free start the robots' own starts do not matter, so the program of any
/// three like robots is the same. Each renamed pattern is blocked at once
/// and is infeasible on its own.
#[test]
fn a_pattern_of_three_robots_is_learnt_for_every_like_triple() {
    let world = cross(4, 2);
    let mut stats = ConvexStats::default();
    // Three robots each ahead of the next along x, in a cycle: infeasible
    // from any start (the gaps would add up to 3ε around a loop that sums to
    // zero), so a pattern at every shift.
    let certificate = vec![
        separation(0, 1, 1, 0),
        separation(1, 2, 1, 0),
        separation(0, 2, 1, 1),
    ];
    let pattern = convex::shift_invariant_pattern(&world, &certificate, &mut stats)
        .expect("infeasible from a free start");
    let mut enc = Encoding::new(&world);
    enc.add_horizon(3);
    enc.clear_blocked();
    enc.add_pattern(pattern);
    let mut triples = 0;
    for x in 0..4 {
        for y in (0..4).filter(|&y| y != x) {
            for z in (0..4).filter(|&z| z != x && z != y) {
                let mut map = vec![0; 4];
                (map[0], map[1], map[2]) = (x, y, z);
                let like: Vec<Guard> = certificate.iter().map(|g| g.with_robots(&map)).collect();
                assert!(enc.blocked_within(&literals(&enc, &like)), "{like:?}");
                assert!(
                    convex::shift_invariant_pattern(&world, &like, &mut stats).is_some(),
                    "{like:?}"
                );
                triples += 1;
            }
        }
    }
    assert_eq!(triples, 24);
}

/// The images are sound clauses: with and without them the search finds a
/// plan at the same (shortest) horizon, and that plan passes the re-check.
#[test]
fn learning_the_images_keeps_the_shortest_horizon() {
    for (n, k) in [(2, 4), (4, 2)] {
        let mut world = cross(n, k);
        world.planner.dwell = 4;
        let with = smcplan::plan(&world, &PlanOptions::default())
            .expect("no planner error")
            .expect_sat()
            .expect("a plan");
        let without = smcplan::plan(
            &world,
            &PlanOptions {
                no_symmetry: true,
                ..PlanOptions::default()
            },
        )
        .expect("no planner error")
        .expect_sat()
        .expect("a plan");
        assert_eq!(with.horizon, without.horizon, "cross N = {n} k = {k}");
    }
}
