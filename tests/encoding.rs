//! The SAT encoding of ψ against the tests' own LTL oracle: on random
//! formulas and random region lassos, the encoding restricted to the lasso is
//! satisfiable exactly when the lasso satisfies the formula (both
//! directions).

mod common;

use common::oracle::formula_holds;
use common::worlds::load_shipped as shipped;
use proptest::prelude::*;
use smcplan::ltl::{AreaRef, Atom, Cmp, Formula};
use smcplan::search::convex::{self, ConvexStats, Guard};
use smcplan::search::encode::{Encoding, SeparationHints};
use smcplan::World;

/// Three cells in a row: [0,1] labelled a, [1,2] labelled b and c, [2,3] labelled b.
const STRIP: &str = r#"
[workspace]
bounds = [0, 3, 0, 1]
[[region]]
name = "a"
box = [0, 1, 0, 1]
[[region]]
name = "b"
box = [1, 3, 0, 1]
[[region]]
name = "c"
box = [1, 2, 0, 1]
[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[[robot]]
name = "r2"
start = [2.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[mission]
epsilon = 0.2
formula = "true"
"#;

fn strip() -> World {
    World::from_toml_str(STRIP, "strip.toml", "strip").expect("the strip world is valid")
}

fn atom() -> impl Strategy<Value = Formula> {
    let area = prop_oneof![
        (0usize..3).prop_map(AreaRef::Region),
        Just(AreaRef::Region(0)),
    ];
    let cmp = prop_oneof![
        Just(Cmp::Ge),
        Just(Cmp::Le),
        Just(Cmp::Eq),
        Just(Cmp::Gt),
        Just(Cmp::Lt),
        Just(Cmp::Ne)
    ];
    prop_oneof![
        3 => ((0usize..2), area.clone()).prop_map(|(robot, area)| Formula::Atom(Atom::In { robot, area })),
        1 => (area, cmp, 0usize..3).prop_map(|(area, cmp, bound)| Formula::Atom(Atom::Count {
            robots: vec![0, 1],
            area,
            cmp,
            bound
        })),
        1 => Just(Formula::True),
        1 => Just(Formula::False),
    ]
}

fn formula() -> impl Strategy<Value = Formula> {
    atom().prop_recursive(4, 24, 2, |inner| {
        let b = |f: Formula| Box::new(f);
        prop_oneof![
            inner.clone().prop_map(move |f| Formula::Not(b(f))),
            inner.clone().prop_map(move |f| Formula::Next(b(f))),
            (inner.clone(), inner.clone()).prop_map(move |(f, g)| Formula::And(b(f), b(g))),
            (inner.clone(), inner.clone()).prop_map(move |(f, g)| Formula::Or(b(f), b(g))),
            (inner.clone(), inner.clone()).prop_map(move |(f, g)| Formula::Until(b(f), b(g))),
            (inner.clone(), inner.clone()).prop_map(move |(f, g)| Formula::Release(b(f), b(g))),
        ]
    })
}

/// A random walk on the strip's cell graph from each robot's start cell, and a
/// loop start chosen among the steps where every robot's cell repeats.
fn lasso(
    world: &World,
    steps: &[Vec<usize>],
    loop_pick: usize,
) -> (Vec<Vec<usize>>, Option<usize>) {
    let cells: Vec<Vec<usize>> = (0..world.robots.len())
        .map(|i| {
            let mut c = vec![world.start_cell(i)];
            for s in &steps[i] {
                let n = &world.cells[*c.last().expect("starts non-empty")].neighbours;
                c.push(n[s % n.len()]);
            }
            c
        })
        .collect();
    let l = cells[0].len() - 1;
    let candidates: Vec<usize> = (1..=l)
        .filter(|&k| cells.iter().all(|c| c[k - 1] == c[l]))
        .collect();
    let loop_start = if candidates.is_empty() || loop_pick == 0 {
        None
    } else {
        Some(candidates[loop_pick % candidates.len()])
    };
    (cells, loop_start)
}

/// ψ on the lasso of cells, by the tests' own oracle, with labels from the
/// cells.
fn semantics(world: &World, f: &Formula, cells: &[Vec<usize>], loop_start: Option<usize>) -> bool {
    formula_holds(f, cells[0].len(), loop_start, |i, t, area| match area {
        AreaRef::Region(r) => world.cells[cells[i][t]].labels.contains(&r),
        AreaRef::Obstacle(_) => false,
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn encoding_agrees_with_direct_semantics(
        f in formula(),
        steps in (1usize..7).prop_flat_map(|l| proptest::collection::vec(proptest::collection::vec(0usize..8, l), 2)),
        loop_pick in 0usize..4,
    ) {
        let mut world = strip();
        world.formula = f.clone();
        let (cells, loop_start) = lasso(&world, &steps, loop_pick);
        let expected = semantics(&world, &f, &cells, loop_start);
        let mut enc = Encoding::new(&world);
        let got = enc.accepts_lasso(&cells, loop_start).expect("solver runs");
        prop_assert_eq!(got, expected, "formula {:?} lasso {:?} loop {:?}", f, cells, loop_start);
    }
}

#[test]
fn the_strip_has_three_cells_in_a_row() {
    let world = strip();
    assert_eq!(world.cells.len(), 3);
    let degrees: Vec<usize> = world.cells.iter().map(|c| c.neighbours.len()).collect();
    let mut sorted = degrees.clone();
    sorted.sort();
    assert_eq!(
        sorted,
        vec![2, 2, 3],
        "a row of three cells, each adjacent to itself"
    );
}

fn separation(a: usize, b: usize, t: usize, dir: usize) -> Guard {
    Guard::Separation {
        a,
        b,
        t,
        axis: dir / 2,
        positive: dir.is_multiple_of(2),
    }
}

/// Every separation the encoding rules out by the cells' geometry, at each
/// placement it is blocked at (the cells at the separation's step, at the
/// step before, and at the step after), is an infeasible program from any
/// start; and the SAT side refuses each combination.
#[test]
fn geometrically_impossible_separations_are_infeasible_programs() {
    for file in ["cross-2.toml", "cross-4.toml", "fig1-team-4.toml"] {
        let world = shipped(file);
        let mut enc = Encoding::new(&world);
        enc.add_horizon(4);
        let cuts = enc.geometric_separation_cuts();
        assert!(
            !cuts.is_empty(),
            "{file}: no separation is ruled out by geometry"
        );
        let mut stats = ConvexStats::default();
        for &(j, k, dir) in &cuts {
            for (cells_at, sep_at) in [(2, 2), (2, 3), (3, 2)] {
                let guards = [
                    Guard::InCell {
                        robot: 0,
                        t: cells_at,
                        cell: j,
                    },
                    Guard::InCell {
                        robot: 1,
                        t: cells_at,
                        cell: k,
                    },
                    separation(0, 1, sep_at, dir),
                ];
                assert!(
                    convex::guards_infeasible(&world, &guards, true, &mut stats),
                    "{file}: cells {j}, {k}, direction {dir} at steps {cells_at}/{sep_at} is feasible"
                );
                let lits: Vec<_> = guards
                    .iter()
                    .map(|g| enc.guard_literal(g).expect("the guard has a literal"))
                    .collect();
                let answer = enc
                    .solve(4, &lits, &SeparationHints::new())
                    .expect("the SAT solver answers");
                assert!(answer.is_none(), "{file}: the SAT side allows {guards:?}");
            }
        }
    }
}

/// Opposite directions of one pair at the lasso's last step and at a step
/// holding the loop's first sample are refused by the SAT side and
/// infeasible as a program from any start; so is, with the loop back to the
/// start, a direction at the last step the starts do not keep.
#[test]
fn separations_the_loop_closure_rules_out_are_infeasible_programs() {
    let l = 6;
    let file = "cross-4 without its mission";
    let world = cross4_without_mission();
    let mut enc = Encoding::new(&world);
    enc.add_horizon(l);
    let mut stats = ConvexStats::default();
    let mut allowed_without_loop = 0;
    let ask = |enc: &mut Encoding, guards: &[Guard]| {
        let lits: Vec<_> = guards
            .iter()
            .map(|g| enc.guard_literal(g).expect("the guard has a literal"))
            .collect();
        enc.solve(l, &lits, &SeparationHints::new())
            .expect("the SAT solver answers")
    };
    // Infeasible as a program (from any start, or the plan's own) and
    // refused by the SAT side.
    let ruled_out =
        |enc: &mut Encoding, stats: &mut ConvexStats, guards: &[Guard], free_start: bool| {
            assert!(
                convex::guards_infeasible(&world, guards, free_start, stats),
                "{file}: {guards:?} is feasible"
            );
            assert!(
                ask(enc, guards).is_none(),
                "{file}: the SAT side allows {guards:?}"
            );
        };
    for (a, b) in [(0, 1), (1, 3)] {
        for k in 2..=4 {
            for s in [k - 1, k] {
                for dir in 0..4 {
                    let guards = [
                        Guard::LoopClosure { horizon: l, k },
                        separation(a, b, l, dir),
                        separation(a, b, s, dir ^ 1),
                    ];
                    ruled_out(&mut enc, &mut stats, &guards, true);
                    // Without the loop assumed (another loop is free).
                    if ask(&mut enc, &guards[1..]).is_some() {
                        allowed_without_loop += 1;
                    }
                }
            }
        }
        let (ra, rb) = (&world.robots[a], &world.robots[b]);
        let (pa, pb) = (ra.position(ra.x0.as_slice()), rb.position(rb.x0.as_slice()));
        let mut refused = 0;
        for dir in 0..4 {
            let sign = if dir % 2 == 0 { 1.0 } else { -1.0 };
            if sign * (pa[dir / 2] - pb[dir / 2]) >= convex::planned_separation(&world) {
                continue;
            }
            let guards = [
                Guard::LoopClosure { horizon: l, k: 1 },
                separation(a, b, l, dir),
            ];
            ruled_out(&mut enc, &mut stats, &guards, false);
            refused += 1;
        }
        // A direction and its opposite cannot both be kept.
        assert!(
            refused >= 2,
            "{file}: the starts keep {} directions",
            4 - refused
        );
    }
    // It is the loop that refuses them: 2 pairs × 3 loops × 2 steps × 4
    // directions, most of them possible with another loop (the others
    // are too soon for robots to swap sides).
    assert!(
        allowed_without_loop >= 24,
        "{file}: only {allowed_without_loop} of 48 allowed without the loop"
    );
}

/// Three robots each ahead of the next along one axis, around a cycle, is
/// refused by the SAT side (at one step or mixing two consecutive steps,
/// which share samples) and infeasible as a program; the same three
/// separations as a chain (no cycle) are allowed.
#[test]
fn cycles_of_separations_are_refused() {
    let world = shipped("cross-4.toml");
    let mut enc = Encoding::new(&world);
    enc.add_horizon(6);
    let mut stats = ConvexStats::default();
    // dir 0: a ahead of b along x (a < b); dir 1: b ahead of a.
    for (t1, t2, t3) in [(4, 4, 4), (4, 5, 4), (5, 4, 4), (4, 4, 5)] {
        // 0 ahead of 1, 1 ahead of 2, 2 ahead of 0.
        let cycle = [
            separation(0, 1, t1, 0),
            separation(1, 2, t2, 0),
            separation(0, 2, t3, 1),
        ];
        assert!(convex::guards_infeasible(&world, &cycle, true, &mut stats));
        let lits: Vec<_> = cycle
            .iter()
            .map(|g| enc.guard_literal(g).unwrap())
            .collect();
        let answer = enc.solve(6, &lits, &SeparationHints::new()).unwrap();
        assert!(answer.is_none(), "the SAT side allows the cycle {cycle:?}");
    }
    // The same three as a chain (no cycle) are allowed, where the mission
    // does not decide (with cross-4's own mission the robots' trips forbid
    // this order at those steps).
    let free = cross4_without_mission();
    let mut enc = Encoding::new(&free);
    enc.add_horizon(8);
    let chain = [
        separation(0, 1, 4, 0),
        separation(1, 2, 4, 0),
        separation(0, 2, 4, 0),
    ];
    let lits: Vec<_> = chain
        .iter()
        .map(|g| enc.guard_literal(g).unwrap())
        .collect();
    let answer = enc.solve(8, &lits, &SeparationHints::new()).unwrap();
    assert!(answer.is_some(), "the SAT side refuses the chain {chain:?}");
}

/// Four robots at step 2 of cross-4, each in `cells[i]`, with the separations
/// `seps` ((ahead, behind) along x) at step 2.
fn chain_proposal(cells: [usize; 4], seps: &[(usize, usize)]) -> Vec<Guard> {
    let mut guards: Vec<Guard> = (0..4)
        .map(|i| Guard::InCell {
            robot: i,
            t: 2,
            cell: cells[i],
        })
        .collect();
    for &(ahead, behind) in seps {
        let (a, b, positive) = if ahead < behind {
            (ahead, behind, true)
        } else {
            (behind, ahead, false)
        };
        guards.push(Guard::Separation {
            a,
            b,
            t: 2,
            axis: 0,
            positive,
        });
    }
    guards
}

/// The chains [`smcplan::search::chains`] reports are infeasible programs, and are
/// the shortest reason: three robots ahead of each other by ε (0.44 of x)
/// fit in the west cell (0.6 wide), four (0.66) do not; a cycle never fits.
#[test]
fn separation_chains_found_by_arithmetic_are_infeasible_programs() {
    let world = shipped("cross-4.toml");
    let enc = Encoding::new(&world);
    let boxes = enc.inner_boxes();
    let west = 2;
    let centre = 4;
    let mut stats = ConvexStats::default();

    let fits = chain_proposal([west; 4], &[(0, 1), (1, 2)]);
    assert!(smcplan::search::chains::infeasible_chains(&world, boxes, 2, &fits).is_empty());
    assert!(!convex::guards_infeasible(&world, &fits, true, &mut stats));

    let too_long = chain_proposal([west; 4], &[(0, 1), (1, 2), (2, 3)]);
    let found = smcplan::search::chains::infeasible_chains(&world, boxes, 2, &too_long);
    assert_eq!(
        found.len(),
        1,
        "one chain at the one sample and axis: {found:?}"
    );
    // The three separations and the cells of the chain's ends, robots 0 and 3.
    assert_eq!(found[0], vec![0, 3, 4, 5, 6]);

    let cycle = chain_proposal([centre; 4], &[(0, 1), (1, 2), (2, 3), (3, 0)]);
    let found_cycle = smcplan::search::chains::infeasible_chains(&world, boxes, 2, &cycle);
    assert_eq!(
        found_cycle,
        vec![vec![4, 5, 6, 7]],
        "the cycle's four separations"
    );

    for (guards, set) in [(&too_long, &found[0]), (&cycle, &found_cycle[0])] {
        let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
        assert!(
            convex::guards_infeasible(&world, &chosen, true, &mut stats),
            "{chosen:?} is feasible"
        );
    }
}

/// cross-4 with no mission, so that only the cells and separations decide.
fn cross4_without_mission() -> World {
    let text = std::fs::read_to_string(common::worlds::shipped("cross-4.toml"))
        .expect("cross-4 is shipped");
    let text = text.replace(
        r#"formula = "F (r1 in east) & F (r2 in west) & F (r3 in north) & F (r4 in south)""#,
        r#"formula = "true""#,
    );
    assert!(text.contains(r#"formula = "true""#));
    World::from_toml_str(&text, "cross-4-free.toml", "cross-4-free").unwrap()
}

/// The robots of the longest separation chain at a sample, which a failed
/// team proposal's conflict is first looked for among: three of cross-4's
/// four robots in a row give that row; a row of two gives nothing (pairs are
/// tried on their own), nor does a row of the whole team (that is the
/// team's own program); of two rows at one sample the longer is taken.
#[test]
fn the_longest_separation_chains_name_their_robots() {
    let world = shipped("cross-4.toml");
    let centre = 4;
    let sets = |seps: &[(usize, usize)]| {
        smcplan::search::chains::chain_robot_sets(&world, 2, &chain_proposal([centre; 4], seps))
    };
    assert_eq!(sets(&[(2, 0), (3, 2)]), vec![vec![0, 2, 3]]);
    assert_eq!(sets(&[(1, 0), (3, 2)]), Vec::<Vec<usize>>::new());
    assert_eq!(sets(&[(1, 0), (2, 1), (3, 2)]), Vec::<Vec<usize>>::new());
    // 0 → 1 → 3 and 2 → 3: the longer row.
    assert_eq!(sets(&[(1, 0), (3, 1), (3, 2)]), vec![vec![0, 1, 3]]);
}

/// A corridor 0.8 wide along x (0.6 for positions, with the margin), one
/// cell, five robots one above the other, no mission.
const CORRIDOR: &str = r#"
[workspace]
bounds = [0, 0.8, 0, 4]
[[robot]]
name = "r1"
start = [0.4, 0.4]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[[robot]]
name = "r2"
start = [0.4, 1.2]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[[robot]]
name = "r3"
start = [0.4, 2.0]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[[robot]]
name = "r4"
start = [0.4, 2.8]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[[robot]]
name = "r5"
start = [0.4, 3.6]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[mission]
epsilon = 0.2
formula = "true"
"#;

/// The SAT side's order encoding refuses a chain of separations too long for
/// the cell before any program: four robots each ahead of the next by
/// ε = 0.22 along x need 0.66 in a corridor with 0.6 of room (an infeasible
/// program), though every pair fits and there is no cycle; three fit. The
/// encoding counts whole levels of ε laid on the corridor's edge, so here it
/// is exact (elsewhere it may let one robot too many through, which
/// [`smcplan::search::chains`] catches after the fact, never one too few).
#[test]
fn the_order_encoding_refuses_chains_too_long_for_their_cells() {
    let world = World::from_toml_str(CORRIDOR, "corridor.toml", "corridor").unwrap();
    assert_eq!(world.cells.len(), 1);
    let t = 3;
    let row = |robots: usize| -> Vec<Guard> {
        (0..robots - 1)
            .map(|i| separation(i, i + 1, t, 0))
            .collect()
    };
    let ask = |guards: &[Guard]| sat_allows(&world, t, guards);
    let mut stats = ConvexStats::default();
    assert!(ask(&row(3)), "three in a row fit");
    assert!(!convex::guards_infeasible(
        &world,
        &row(3),
        false,
        &mut stats
    ));
    assert!(!ask(&row(4)), "four are refused");
    // As a program with the robots in their (only) cell, as in a proposal.
    let mut in_corridor = row(4);
    in_corridor.extend((0..5).map(|i| Guard::InCell {
        robot: i,
        t,
        cell: 0,
    }));
    assert!(convex::guards_infeasible(
        &world,
        &in_corridor,
        true,
        &mut stats
    ));
}

/// The robots carrying an infeasible program's Farkas ray: in the corridor,
/// four robots in a row along x (0.66 of room needed, 0.6 there) and the
/// fifth kept above the fourth along y (as they start) make an infeasible
/// program over all five, which is narrowed to the four of the row, with
/// their own guards and separations only; those are infeasible on their
/// own. Over the four alone there is nothing to narrow: all carry the ray.
#[test]
fn an_infeasible_program_narrows_to_the_robots_of_its_farkas_ray() {
    let world = World::from_toml_str(CORRIDOR, "corridor.toml", "corridor").unwrap();
    let t = 3;
    let mut guards: Vec<Guard> = (0..3).map(|i| separation(i, i + 1, t, 0)).collect();
    // Robot 3 below robot 4 by ε, as they start (0.8 apart).
    guards.push(separation(3, 4, t, 3));
    guards.extend((0..5).map(|i| Guard::InCell {
        robot: i,
        t,
        cell: 0,
    }));
    let mut stats = ConvexStats::default();
    let weights_over = |robots: &[usize], set: &[usize], stats: &mut ConvexStats| {
        let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
        let query = convex::Query {
            horizon: t,
            robots,
            guards: &chosen,
            objective: false,
            free_start: false,
        };
        match convex::solve(&world, &query, stats) {
            convex::LpOutcome::Infeasible { weights } => weights,
            other => panic!("the program over {robots:?} is not infeasible: {other:?}"),
        }
    };
    let team: Vec<usize> = (0..5).collect();
    let all: Vec<usize> = (0..guards.len()).collect();
    let weights = weights_over(&team, &all, &mut stats);
    let (theirs, carrying) =
        convex::farkas_robots(&world, t, &guards, &all, &team, &weights, &mut stats)
            .expect("the row's robots carry the ray");
    assert_eq!(carrying, vec![0, 1, 2, 3]);
    let chosen: Vec<Guard> = theirs.iter().map(|&g| guards[g]).collect();
    assert!(
        chosen.iter().all(|g| !g.involves(4)),
        "robot 4's guards are left out: {chosen:?}"
    );
    assert_eq!(chosen.len(), 3 + 4, "the row's separations and cells");
    assert!(convex::guards_infeasible(
        &world, &chosen, false, &mut stats
    ));

    let row: Vec<usize> = (0..4).collect();
    let among = convex::guards_among(&guards, &row);
    let weights = weights_over(&row, &among, &mut stats);
    assert_eq!(
        convex::farkas_robots(&world, t, &guards, &among, &row, &weights, &mut stats),
        None
    );
}

/// Two robots' own solutions witness a program over both when they keep
/// its separations at every sample of their rows: in the corridor, robot 0
/// held at y = 0.4 and robot 1 at y = 1.2 keep "1 above 0" (0.8 apart, ε =
/// 0.2) and not "0 above 1", nor "1 above 0" at ε = 0.79, where the planned
/// separation (ε and `SEPARATION_SLACK`, 0.81) exceeds their gap; a
/// program with a robot that has no solution is not witnessed, and a
/// separation with a robot left out of the program is not asked for.
#[test]
fn own_solutions_that_keep_the_separations_witness_a_feasible_program() {
    let world = World::from_toml_str(CORRIDOR, "corridor.toml", "corridor").unwrap();
    let held = |i: usize, y: f64| convex::Trajectory {
        states: (0..5)
            .map(|r| {
                if r == i {
                    vec![vec![0.4, y]; 4]
                } else {
                    vec![]
                }
            })
            .collect(),
        inputs: (0..5)
            .map(|r| {
                if r == i {
                    vec![vec![0.0, 0.0]; 3]
                } else {
                    vec![]
                }
            })
            .collect(),
    };
    let (low, high) = (held(0, 0.4), held(1, 1.2));
    let alone = [Some(&low), Some(&high), None, None, None];
    let pair = [0, 1];
    // separation(a, b, t, dir): dir 2 is a above b along y, dir 3 below.
    let kept = |g: Guard, robots: &[usize]| convex::separations_kept(&world, &[g], robots, &alone);
    assert!(kept(separation(0, 1, 2, 3), &pair));
    assert!(!kept(separation(0, 1, 2, 2), &pair));
    assert!(kept(separation(0, 1, 3, 3), &pair), "the last step's rows");
    assert!(
        !kept(separation(1, 2, 2, 2), &[1, 2]),
        "robot 2 has no solution"
    );
    assert!(
        !kept(separation(0, 1, 2, 3), &[0, 1, 2]),
        "nothing witnesses robot 2's own guards"
    );
    assert!(
        kept(separation(1, 2, 2, 2), &pair),
        "robot 2 is not in the program"
    );
    let far = World::from_toml_str(
        &CORRIDOR.replace("epsilon = 0.2", "epsilon = 0.79"),
        "corridor.toml",
        "corridor",
    )
    .unwrap();
    assert!(!convex::separations_kept(
        &far,
        &[separation(0, 1, 2, 3)],
        &pair,
        &alone
    ));
}

/// Whether a fresh SAT instance of `world` up to `horizon` has a model with
/// every one of `guards`.
fn sat_allows(world: &World, horizon: usize, guards: &[Guard]) -> bool {
    let mut enc = Encoding::new(world);
    enc.add_horizon(horizon);
    let lits: Vec<_> = guards
        .iter()
        .map(|g| enc.guard_literal(g).unwrap())
        .collect();
    enc.solve(horizon, &lits, &SeparationHints::new())
        .unwrap()
        .is_some()
}

/// `text` (a world file) with its mission replaced by `true`, so that only
/// the cells and separations asked for decide.
fn without_mission(text: &str, name: &str) -> World {
    let text: String = text
        .lines()
        .map(|line| {
            if line.starts_with("formula = ") {
                "formula = \"true\"\n".to_string()
            } else {
                format!("{line}\n")
            }
        })
        .collect();
    assert!(text.contains("formula = \"true\""));
    World::from_toml_str(&text, name, name).unwrap()
}

/// In the cells of the regions its mission gathers robots in, fig1-team
/// with 8 robots has the order encoding count rows exactly along each axis:
/// the longest row that fits the cell's room (ε = 0.22 apart) is allowed,
/// one more robot is refused before any program, and that longer row is an
/// infeasible program. One grid of levels cannot fall on every cell's edge
/// (fig1-team's goal cell misses along x), so the grid is laid where the
/// cells of regions need it. Until the grid's place was judged on the grid
/// as extended below it, five robots in a column in p1 (0.8 of room, where
/// four separations need 0.88) got through, and with them hundreds of
/// chains that [`smcplan::search::chains`] had to catch one proposal at a time.
#[test]
fn the_order_encoding_counts_rows_exactly_in_the_missions_regions() {
    let world = without_mission(&smcplan::world::variants::fig1_team(8, 2), "fig1-team-8");
    let n = world.robots.len();
    // Late enough for five robots to reach any region.
    let (t, horizon) = (14, 16);
    let sep = convex::planned_separation(&world);
    let enc = Encoding::new(&world);
    let mut stats = ConvexStats::default();
    let mut checked = vec![];
    for (j, cell) in world.cells.iter().enumerate() {
        let in_mission = cell
            .labels
            .iter()
            .any(|&r| ["p1", "p2", "p3"].contains(&world.regions[r].name.as_str()));
        if !in_mission {
            continue;
        }
        let b = enc.inner_boxes()[j];
        for axis in 0..2 {
            let room = b[2 * axis + 1] - b[2 * axis];
            let fits = ((room + 1e-9) / sep).floor() as usize;
            assert!(fits + 2 <= n, "cell {j} holds a row of all the robots");
            // Robots 0..=k in cell j, each ahead of the one before.
            let row = |k: usize| -> Vec<Guard> {
                let mut guards: Vec<Guard> = (0..=k)
                    .map(|i| Guard::InCell {
                        robot: i,
                        t,
                        cell: j,
                    })
                    .collect();
                guards.extend((0..k).map(|i| separation(i, i + 1, t, 2 * axis + 1)));
                guards
            };
            let ask = |guards: &[Guard]| sat_allows(&world, horizon, guards);
            let place = format!("cell {j}, axis {axis}, room {room:.2}");
            assert!(ask(&row(fits)), "{place}: {fits} separations are refused");
            assert!(
                !ask(&row(fits + 1)),
                "{place}: {} separations are allowed",
                fits + 1
            );
            assert!(convex::guards_infeasible(
                &world,
                &row(fits + 1),
                true,
                &mut stats
            ));
            checked.push(j);
        }
    }
    checked.dedup();
    assert_eq!(checked.len(), 3, "p1, p2 and p3 are one cell each");
}

/// A lone robot's proposals are solved as bounds on one coordinate each
/// (`Encoding::as_bounds`): on the SAT solver's own proposals for
/// fig1-reach-avoid, from its start and from any start, every prefix is
/// infeasible as bounds exactly when it is infeasible as cells and
/// passages (the same rows); and each bound literal is implied by exactly
/// the cells whose planning box lies on its side, so that a certificate
/// of bounds blocks every such cell.
#[test]
fn bounds_are_the_cells_programs_and_block_every_cell_on_their_side() {
    let world = shipped("fig1-reach-avoid.toml");
    let l = 12;
    let mut enc = Encoding::new(&world);
    enc.add_horizon(l);
    let mut stats = ConvexStats::default();
    let (mut compared, mut infeasible) = (0, 0);
    for _ in 0..12 {
        let Some(proposal) = enc
            .solve(l, &[], &SeparationHints::new())
            .expect("the SAT solver answers")
        else {
            break;
        };
        let bounds = enc.as_bounds(&proposal);
        assert!(
            bounds.iter().any(|(_, g)| matches!(g, Guard::Bound { .. })),
            "no bounds in {bounds:?}"
        );
        for end in 1..=l {
            let prefix: Vec<_> = proposal
                .iter()
                .copied()
                .filter(|(_, g)| g.time() <= end && !matches!(g, Guard::LoopClosure { .. }))
                .collect();
            let cells: Vec<Guard> = prefix.iter().map(|&(_, g)| g).collect();
            let sides: Vec<Guard> = enc.as_bounds(&prefix).iter().map(|&(_, g)| g).collect();
            for free_start in [false, true] {
                let a = convex::guards_infeasible(&world, &cells, free_start, &mut stats);
                let b = convex::guards_infeasible(&world, &sides, free_start, &mut stats);
                assert_eq!(a, b, "{cells:?} against {sides:?}, free start {free_start}");
                compared += 1;
                infeasible += usize::from(a);
            }
        }
        let lits: Vec<_> = proposal.iter().map(|&(lit, _)| lit).collect();
        enc.block(&lits);
    }
    assert!(compared > 100 && infeasible > 0 && infeasible < compared);

    // The robot stays in the cell from t − 1 to t + 1, so that no passage
    // bounds it at t (a passage's strip bounds both its samples).
    let l = 30;
    let mut enc = Encoding::new(&world);
    enc.add_horizon(l);
    let boxes = enc.inner_boxes().to_vec();
    let t = 8;
    let mut implied = 0;
    let mut checked = std::collections::HashSet::new();
    for (j, bj) in boxes.iter().enumerate() {
        let stay: Vec<_> = (t - 1..=t + 1)
            .map(|s| enc.cell_literal(0, s, j).expect("the step exists"))
            .collect();
        for bk in &boxes {
            let sides = [(0, false, 0), (0, true, 1), (1, false, 2), (1, true, 3)];
            for (axis, upper, side) in sides {
                let bound = Guard::Bound {
                    robot: 0,
                    t,
                    axis,
                    upper,
                    at: convex::nanometres(bk[side]),
                };
                let lit = enc
                    .guard_literal(&bound)
                    .expect("every cell's side is a level");
                let within = if upper {
                    bj[side] <= bk[side] + 1e-9
                } else {
                    bj[side] >= bk[side] - 1e-9
                };
                let mut assumed = stay.clone();
                assumed.push(!lit);
                let possible = enc
                    .solve(l, &assumed, &SeparationHints::new())
                    .expect("the SAT solver answers")
                    .is_some();
                // A stay the start or the mission rules out is refused either way.
                let reachable = enc
                    .solve(l, &stay, &SeparationHints::new())
                    .expect("the SAT solver answers")
                    .is_some();
                if reachable {
                    assert_eq!(possible, !within, "cell {j} {bj:?} against {bound:?}");
                    implied += usize::from(within);
                    checked.insert(j);
                }
            }
        }
    }
    assert!(implied > 0);
    assert!(
        checked.len() >= 4,
        "only cells {checked:?} can be held at step {t}"
    );
}
