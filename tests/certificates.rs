//! Certificates are sound: every learnt certificate is infeasible when
//! re-solved alone, and a shift-invariant one at the other time shifts and
//! for the other robots it is blocked for as well; one learnt by analogy is
//! an earlier one with one guard (or its loop start) moved; in a team, a
//! failed lasso's end is learnt with longer loops through it. Relaxed plans
//! are no longer than plans over cells.

mod common;

use common::worlds::load_shipped as load;
use nalgebra::DVector;
use smcplan::search::convex::{guards_infeasible, Guard};
use smcplan::{Outcome, PlanOptions, Solved, World};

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
