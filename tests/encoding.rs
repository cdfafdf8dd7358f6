//! The SAT encoding of ψ against direct LTL semantics: on random formulas and
//! random region lassos, the encoding restricted to the lasso is satisfiable
//! exactly when the lasso satisfies the formula (both directions).

use proptest::prelude::*;
use smcplan::encode::Encoding;
use smcplan::ltl::{holds_on_lasso, AreaRef, Atom, Cmp, Formula};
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

fn semantics(world: &World, f: &Formula, cells: &[Vec<usize>], loop_start: Option<usize>) -> bool {
    let inside = |i: usize, t: usize, area: AreaRef| match area {
        AreaRef::Region(r) => world.cells[cells[i][t]].labels.contains(&r),
        AreaRef::Obstacle(_) => false,
    };
    let mut atom = |t: usize, a: &Atom| match a {
        Atom::In { robot, area } => inside(*robot, t, *area),
        Atom::Count {
            robots,
            area,
            cmp,
            bound,
        } => cmp.holds(
            robots.iter().filter(|&&i| inside(i, t, *area)).count(),
            *bound,
        ),
    };
    holds_on_lasso(f, cells[0].len(), loop_start, &mut atom)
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
