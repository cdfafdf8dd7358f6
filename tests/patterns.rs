//! The specification patterns of Dwyer, Avrunin & Corbett (ICSE 1999) as
//! missions: absence, universality, existence, bounded existence, response,
//! precedence, their chains, persistence `F G`, recurrence `G F`, stability
//! and `U`/`R` nestings, for one, two and three robots with one to three
//! integrators per axis.
//!
//! Users write these shapes; the paper's benchmark families cover few of
//! them. Every plan is checked from the outside: its dynamics re-simulated
//! from the world's matrices (bounds, loop closure, obstacles, separation),
//! and the mission evaluated on its lasso of region labels by the tests'
//! oracle (`common::oracle`). Every unsat answer is checked on a strip of
//! three cells small enough to enumerate every lasso of cells up to the
//! horizon limit: no lasso of the cell graph may satisfy the mission, which
//! makes the answer right under any dynamics.

mod common;

use common::oracle::formula_holds;
use smcplan::ltl::AreaRef;
use smcplan::{Outcome, Plan, PlanOptions, World};

/// Robot starts in the square world: between a and b, between c and d,
/// left of the obstacle.
const SQUARE_STARTS: [[f64; 2]; 3] = [[1.5, 0.5], [1.5, 2.5], [0.5, 1.5]];

/// The world of issue 36: a 3 m square, a central obstacle, regions in the
/// four corners (a south-west, b south-east, c north-west, d north-east),
/// behind cells too narrow for the margin on some sides. The horizon limit
/// grows with the integrators (a chain of three needs 19 steps for b, a,
/// then d).
fn square(robots: usize, integrators: usize, formula: &str) -> World {
    let mut text = String::from(
        "[workspace]\nbounds = [0.0, 3.0, 0.0, 3.0]\n\
         [[obstacle]]\nname = \"o\"\nbox = [1.2, 1.8, 1.2, 1.8]\n",
    );
    for (name, b) in [
        ("a", "[0.0, 1.0, 0.0, 1.0]"),
        ("b", "[2.0, 3.0, 0.0, 1.0]"),
        ("c", "[0.0, 1.0, 2.0, 3.0]"),
        ("d", "[2.0, 3.0, 2.0, 3.0]"),
    ] {
        text.push_str(&format!("[[region]]\nname = \"{name}\"\nbox = {b}\n"));
    }
    robots_text(&mut text, &SQUARE_STARTS[..robots], integrators);
    text.push_str(&format!(
        "[mission]\nepsilon = 0.2\nformula = \"{formula}\"\n[planner]\nmax_horizon = {}\n",
        10 * integrators + 4
    ));
    World::from_toml_str(&text, "square", "square").unwrap_or_else(|e| panic!("{formula}: {e}"))
}

/// Three unit squares a | b | c; robots start in a and in c.
fn strip(robots: usize, integrators: usize, formula: &str, max_horizon: usize) -> World {
    let mut text = String::from("[workspace]\nbounds = [0.0, 3.0, 0.0, 1.0]\n");
    for (i, name) in ["a", "b", "c"].iter().enumerate() {
        text.push_str(&format!(
            "[[region]]\nname = \"{name}\"\nbox = [{i}.0, {}.0, 0.0, 1.0]\n",
            i + 1
        ));
    }
    robots_text(&mut text, &[[0.5, 0.5], [2.5, 0.5]][..robots], integrators);
    text.push_str(&format!(
        "[mission]\nepsilon = 0.2\nformula = \"{formula}\"\n[planner]\nmax_horizon = {max_horizon}\n"
    ));
    World::from_toml_str(&text, "strip", "strip").unwrap_or_else(|e| panic!("{formula}: {e}"))
}

fn robots_text(text: &mut String, starts: &[[f64; 2]], integrators: usize) {
    for (i, [x, y]) in starts.iter().enumerate() {
        text.push_str(&format!(
            "[[robot]]\nname = \"r{}\"\nstart = [{x}, {y}]\n\
             dynamics = {{ integrators = {integrators}, dt = 0.5 }}\nu_max = 1.0\nx_max = 1.0\n",
            i + 1
        ));
    }
}

/// Re-simulates every robot's plan from the world's own matrices and checks
/// the start, the input and state bounds, the loop closure, the workspace,
/// the obstacles and the pairwise separation at every sample.
fn resimulate(world: &World, plan: &Plan) {
    let tol = 1e-6;
    let l = plan.horizon;
    for (robot, rp) in world.robots.iter().zip(&plan.robots) {
        assert_eq!(
            (rp.states.len(), rp.inputs.len()),
            (l + 1, l),
            "{}",
            rp.name
        );
        for (x, want) in rp.states[0].iter().zip(robot.x0.iter()) {
            assert!(
                (x - want).abs() <= tol,
                "{}: x_0 = {:?}",
                rp.name,
                rp.states[0]
            );
        }
        for t in 0..l {
            let x = nalgebra::DVector::from_column_slice(&rp.states[t]);
            let u = nalgebra::DVector::from_column_slice(&rp.inputs[t]);
            assert!(u.amax() <= robot.u_max + tol, "{}: |u| at {t}", rp.name);
            let next = &robot.a * &x + &robot.b * &u;
            for (c, want) in next.iter().enumerate() {
                let residual = (rp.states[t + 1][c] - want).abs();
                assert!(residual <= tol, "{}: residual {residual} at {t}", rp.name);
            }
        }
        for (t, x) in rp.states.iter().enumerate() {
            let p = robot.position(x);
            assert_eq!(rp.positions[t], p, "{}: position at {t}", rp.name);
            for (c, v) in x.iter().enumerate() {
                if !robot.position_index.contains(&c) {
                    assert!(v.abs() <= robot.x_max + tol, "{}: x_max at {t}", rp.name);
                }
            }
            let [x0, x1, y0, y1] = world.workspace;
            assert!(x0 - tol <= p[0] && p[0] <= x1 + tol && y0 - tol <= p[1] && p[1] <= y1 + tol);
            for o in &world.obstacles {
                assert!(
                    !o.polygon.interior_contains(p, tol),
                    "{}: in {} at {t}",
                    rp.name,
                    o.name
                );
            }
        }
        if let Some(k) = plan.loop_start {
            assert!((1..=l).contains(&k), "loop start {k}");
            for (a, b) in rp.states[l].iter().zip(&rp.states[k - 1]) {
                assert!((a - b).abs() <= tol, "{}: the loop does not close", rp.name);
            }
        }
    }
    for t in 0..=l {
        for (i, a) in plan.robots.iter().enumerate() {
            for b in &plan.robots[i + 1..] {
                let (p, q) = (a.positions[t], b.positions[t]);
                let d = (p[0] - q[0]).abs().max((p[1] - q[1]).abs());
                assert!(
                    d >= world.epsilon - tol,
                    "{} and {} at {t}: {d}",
                    a.name,
                    b.name
                );
            }
        }
    }
}

/// Plans `world`, which must be sat; re-simulates the plan and evaluates
/// the mission on its lasso of labels (from positions and region polygons).
fn assert_sat(world: &World) -> Plan {
    let solved = smcplan::plan(world, &PlanOptions::default())
        .unwrap_or_else(|e| panic!("`{}`: {e}", world.formula_text));
    let Outcome::Sat(plan) = solved.outcome else {
        panic!("`{}`: {:?}", world.formula_text, solved.outcome)
    };
    resimulate(world, &plan);
    let holds = formula_holds(
        &world.formula,
        plan.horizon + 1,
        plan.loop_start,
        |i, t, area| {
            let p = plan.robots[i].positions[t];
            match area {
                AreaRef::Region(r) => world.regions[r].polygon.contains(p, 1e-9),
                AreaRef::Obstacle(o) => world.obstacles[o].polygon.interior_contains(p, 0.0),
            }
        },
    );
    assert!(
        holds,
        "`{}` does not hold on the plan's lasso",
        world.formula_text
    );
    plan
}

/// The cell containing `p` (the start's cell).
fn cell_of(world: &World, p: [f64; 2]) -> usize {
    let cell = world.cells.iter().position(|c| c.polygon.contains(p, 0.0));
    cell.unwrap_or_else(|| panic!("no cell holds {p:?}"))
}

/// Every walk of `len` cells from `start` in the cell graph (staying put
/// allowed).
fn walks(world: &World, start: usize, len: usize) -> Vec<Vec<usize>> {
    let mut walks = vec![vec![start]];
    for _ in 1..len {
        walks = walks
            .into_iter()
            .flat_map(|w| {
                let last = w[w.len() - 1];
                let next = std::iter::once(last).chain(world.cells[last].neighbours.clone());
                next.map(move |c| [w.clone(), vec![c]].concat())
            })
            .collect();
    }
    walks
}

/// Whether some lasso of cells (every robot on a walk from its start's
/// cell, positions 0..=L with L up to the horizon limit, the last position
/// repeating position k − 1) satisfies the mission; separation is ignored,
/// which only adds lassos.
fn some_cell_lasso_satisfies(world: &World) -> bool {
    let starts: Vec<usize> = world
        .robots
        .iter()
        .map(|r| cell_of(world, r.position(r.x0.as_slice())))
        .collect();
    for l in 1..=world.planner.max_horizon {
        let each: Vec<Vec<Vec<usize>>> = starts.iter().map(|&s| walks(world, s, l + 1)).collect();
        let mut choice = vec![0; each.len()];
        loop {
            let team: Vec<&Vec<usize>> = choice.iter().zip(&each).map(|(&c, w)| &w[c]).collect();
            for k in 1..=l {
                if team.iter().all(|w| w[l] == w[k - 1])
                    && formula_holds(&world.formula, l + 1, Some(k), |i, t, area| match area {
                        AreaRef::Region(r) => world.cells[team[i][t]].labels.contains(&r),
                        AreaRef::Obstacle(_) => false,
                    })
                {
                    return true;
                }
            }
            // The next team of walks, as an odometer.
            let mut r = 0;
            while r < choice.len() && choice[r] + 1 == each[r].len() {
                choice[r] = 0;
                r += 1;
            }
            if r == choice.len() {
                break;
            }
            choice[r] += 1;
        }
    }
    false
}

/// Plans `world`, which must be unsat, and checks that no lasso of cells
/// satisfies its mission.
fn assert_unsat(world: &World) {
    let solved = smcplan::plan(world, &PlanOptions::default())
        .unwrap_or_else(|e| panic!("`{}`: {e}", world.formula_text));
    assert!(
        matches!(solved.outcome, Outcome::Unsat),
        "`{}`: {:?}",
        world.formula_text,
        solved.outcome
    );
    assert!(
        !some_cell_lasso_satisfies(world),
        "unsat claimed for `{}`, but a lasso of cells satisfies it",
        world.formula_text
    );
}

/// The patterns for one robot r1 in the square world, each with the
/// integrators per axis of its run beyond one (two for the longest plans).
const ONE_ROBOT: &[(&str, usize)] = &[
    // Absence (avoid c) with existence.
    ("G !(r1 in c) & F (r1 in d)", 3),
    // Universality after the first step.
    ("X G !(r1 in a | r1 in c)", 3),
    // Existence.
    ("F (r1 in c)", 2),
    // Bounded existence: b in at most one stretch, and at least once.
    (
        "F (r1 in b) & G ((r1 in b) -> ((r1 in b) U G !(r1 in b)))",
        3,
    ),
    // Response.
    ("F (r1 in a) & G ((r1 in a) -> F (r1 in d))", 2),
    // Precedence: d only after b.
    ("F (r1 in d) & (!(r1 in d) U (r1 in b))", 3),
    // Chain precedence: d only after b, then a.
    (
        "F (r1 in d) & (!(r1 in d) U ((r1 in b) & (!(r1 in d) U (r1 in a))))",
        2,
    ),
    // Chain response: every a is followed by b and then d.
    (
        "F (r1 in a) & G ((r1 in a) -> F ((r1 in b) & F (r1 in d)))",
        2,
    ),
    // Persistence (issue 36), also behind an X and written with U.
    ("F G (r1 in c)", 3),
    ("X F G (r1 in c)", 3),
    ("F (((r1 in d) & (r1 in c)) U F (r1 in c))", 3),
    // Recurrence.
    ("G F (r1 in a) & G F (r1 in d)", 2),
    // Stability: once in d, always in d.
    ("F (r1 in d) & G ((r1 in d) -> G (r1 in d))", 3),
    // U/R nestings.
    ("X (F ((r1 in a) R (r1 in c)))", 3),
    ("((!(r1 in c)) U (r1 in b)) U (r1 in d)", 2),
    ("(r1 in d) R (!(r1 in c) & F (r1 in b))", 3),
    (
        "F G !(r1 in a | r1 in b | r1 in c | r1 in d) & F (r1 in c)",
        3,
    ),
];

#[test]
fn one_robot_patterns_one_integrator() {
    for (formula, _) in ONE_ROBOT {
        assert_sat(&square(1, 1, formula));
    }
}

#[test]
fn one_robot_patterns_two_and_three_integrators() {
    for &(formula, integrators) in ONE_ROBOT {
        assert_sat(&square(1, integrators, formula));
    }
}

#[test]
fn team_patterns() {
    let cases: &[(usize, usize, &str)] = &[
        (2, 1, "F (r1 in d) & F (r2 in a)"),
        (2, 2, "G F (r1 in a) & G F (r2 in b)"),
        (2, 1, "F G (r1 in c) & F G (r2 in b)"),
        // Precedence between robots.
        (2, 1, "F (r2 in c) & (!(r2 in c) U (r1 in c))"),
        // Mutual exclusion with existence.
        (2, 2, "G !(r1 in a & r2 in a) & F (r1 in a) & F (r2 in a)"),
        (2, 3, "F (r1 in b) & G ((r1 in b) -> F (r2 in d))"),
        (3, 1, "F (r1 in c) & F (r2 in b) & F (r3 in d)"),
        (3, 1, "G F (r1 in b) & F G (r2 in c) & G !(r3 in a)"),
        (3, 2, "F (count(all in d) >= 2)"),
        (3, 1, "(r3 in c) R !(r1 in b) & F (r1 in b)"),
    ];
    for &(robots, integrators, formula) in cases {
        assert_sat(&square(robots, integrators, formula));
    }
}

#[test]
fn unsat_patterns_have_no_lasso_of_cells() {
    let cases: &[(usize, usize, &str)] = &[
        // Absence against existence: c is behind b.
        (1, 1, "G !(r1 in b) & F (r1 in c)"),
        // Existence against universality.
        (1, 2, "F (r1 in c) & G (r1 in a)"),
        // Bounded existence of b against recurrence on both sides of it.
        (
            1,
            1,
            "G ((r1 in b) -> ((r1 in b) U G !(r1 in b))) & G F (r1 in a) & G F (r1 in c)",
        ),
        // Response that cannot be answered.
        (1, 3, "G ((r1 in a) -> F (r1 in c)) & G !(r1 in b)"),
        // Persistence in two disjoint places.
        (1, 1, "F G (r1 in a) & F G (r1 in c)"),
        // Stability against recurrence.
        (
            1,
            2,
            "G ((r1 in b) -> G (r1 in b)) & F (r1 in b) & G F (r1 in a)",
        ),
        // Precedence between robots that cannot hold: r2 never reaches a.
        (
            2,
            1,
            "F (r1 in c) & (!(r1 in c) U (r2 in a)) & G !(r2 in b)",
        ),
        (2, 2, "G F (r2 in a) & G !(r2 in b)"),
        // U/R nesting: a must hold until c, which is two cells away.
        (1, 1, "(r1 in a) U (r1 in c)"),
        (2, 1, "(r2 in b) R (r1 in a) & F !(r1 in a) & G !(r2 in b)"),
    ];
    for &(robots, integrators, formula) in cases {
        let max_horizon = if robots == 1 { 6 } else { 4 };
        assert_unsat(&strip(robots, integrators, formula, max_horizon));
    }
}

/// The enumeration finds lassos where there are: it is not vacuous.
#[test]
fn the_enumeration_finds_satisfiable_missions() {
    for (robots, formula) in [
        (1, "F G (r1 in c)"),
        (1, "G F (r1 in a) & G F (r1 in c)"),
        (2, "F (r1 in c) & F (r2 in a)"),
    ] {
        // A round trip a → c → a takes at least eight steps of 0.5 m.
        let world = strip(robots, 1, formula, 10);
        assert!(some_cell_lasso_satisfies(&world), "`{formula}`");
        assert_sat(&world);
    }
}
