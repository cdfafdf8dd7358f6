//! Planning at any margin, margin 0 included, by the boundary rule
//! (`smcplan::world::boundary`, docs/world-format.md "Boundaries"): regions
//! closed, obstacles open, and every planning polygon clear of the regions
//! its cell is not in.
//!
//! - The geometry: on random box worlds at random margins, every planning
//!   polygon lies in its cell's regions, keeps the label gap from every
//!   other region and the margin from every obstacle, and every hull keeps
//!   the gap from the regions none of its members is in.
//! - Planning: at margin 0, Fig. 1's reach-avoid with two integrators and
//!   visit-2 have the exact minimal horizons (36 and 25; an independent
//!   MILP proves every smaller one infeasible); at random margins in
//!   [0, 0.2] small worlds never give an internal error, and every plan
//!   passes the re-check.

mod common;

use common::worlds::{shipped, Corner};
use proptest::prelude::*;
use smcplan::plan::verify;
use smcplan::world::cells::{decompose, hulls};
use smcplan::world::{HalfPlane, Polygon, LABEL_GAP, REGION_TOLERANCE};
use smcplan::{Outcome, PlanOptions, World};

/// The shipped world `file` with `[planner] margin = MARGIN` appended.
fn shipped_at_margin(file: &str, margin: f64) -> World {
    let path = shipped(file);
    let text = std::fs::read_to_string(&path).expect("a shipped world");
    let text = format!("{text}\n[planner]\nmargin = {margin:?}\n");
    World::from_toml_str(&text, &path.display().to_string(), file).expect("loads")
}

/// Plans `world` and re-checks a plan; panics on an internal error.
fn planned(world: &World) -> Outcome {
    let solved = smcplan::plan(world, &PlanOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", world.name));
    if let Outcome::Sat(plan) = &solved.outcome {
        verify(world, plan).unwrap_or_else(|p| panic!("{}: {p:?}", world.name));
    }
    solved.outcome
}

#[test]
fn fig1_reach_avoid_at_margin_zero_has_the_exact_horizon() {
    let world = shipped_at_margin("fig1-reach-avoid.toml", 0.0);
    match planned(&world) {
        Outcome::Sat(plan) => assert_eq!(plan.horizon, 36),
        other => panic!("{other:?}"),
    }
}

/// 25, the exact horizon: HiGHS on the MILP without margins or strips
/// (`milp_highs.py --spec visit --k 2 --semantics lasso`) proves 24
/// infeasible.
#[test]
fn fig1_visit_2_at_margin_zero_has_the_exact_horizon() {
    let world = shipped_at_margin("fig1-visit-2.toml", 0.0);
    match planned(&world) {
        Outcome::Sat(plan) => assert_eq!(plan.horizon, 25),
        other => panic!("{other:?}"),
    }
}

/// The planning polygon of a cell: the cell clipped by its half-planes.
fn clipped(polygon: &Polygon, inner: &[HalfPlane]) -> Option<Polygon> {
    inner.iter().try_fold(polygon.clone(), |p, h| p.clip(h))
}

/// A box on the half-metre grid of the 4 × 4 workspace, at least 0.5 wide.
fn grid_box() -> impl Strategy<Value = [f64; 4]> {
    (0..8u8, 1..5u8, 0..8u8, 1..5u8).prop_map(|(x, w, y, h)| {
        let (x0, y0) = (f64::from(x) / 2.0, f64::from(y) / 2.0);
        [
            x0,
            (x0 + f64::from(w) / 2.0).min(4.0),
            y0,
            (y0 + f64::from(h) / 2.0).min(4.0),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Boxes on a grid touch along edges and at corners; each planning
    /// polygon lies in its regions (so that positions the programs may
    /// choose carry its labels), and keeps (∞-norm) at least half of
    /// max(margin, the gap) from every other region and half the margin
    /// from every obstacle: the margin where an edge was moved, a cut of
    /// the whole where the polygon touched the area.
    #[test]
    fn planning_polygons_carry_their_cells_labels(
        obstacles in proptest::collection::vec(grid_box(), 0..3),
        regions in proptest::collection::vec(grid_box(), 1..4),
        margin in prop_oneof![Just(0.0), 0.0..0.2f64],
    ) {
        let obstacles: Vec<Polygon> = obstacles.into_iter().map(Polygon::from_box).collect();
        let regions: Vec<Polygon> = regions.into_iter().map(Polygon::from_box).collect();
        let cells = decompose([0.0, 4.0, 0.0, 4.0], &obstacles, &regions, margin);
        for cell in &cells {
            let Some(p) = clipped(&cell.polygon, &cell.inner) else { continue };
            for (r, region) in regions.iter().enumerate() {
                if cell.labels.contains(&r) {
                    prop_assert!(p.vertices.iter().all(|&v| region.contains(v, REGION_TOLERANCE)));
                } else {
                    let kept = margin.max(LABEL_GAP) / 2.0;
                    prop_assert!(
                        p.distance_inf(region) >= kept * (1.0 - 1e-9),
                        "cell {} {:?} comes {} from region {r}",
                        cell.id, p.vertices, p.distance_inf(region)
                    );
                }
            }
            for o in &obstacles {
                let kept = margin / 2.0;
                prop_assert!(p.distance_inf(o) >= kept * (1.0 - 1e-9), "cell {}", cell.id);
            }
        }
        for hull in hulls(&cells, &obstacles, &regions, margin) {
            let p = clipped(&Polygon::from_box([0.0, 4.0, 0.0, 4.0]), &hull.inner);
            let Some(p) = p else { continue };
            for (r, region) in regions.iter().enumerate() {
                if hull.members.iter().all(|&j| !cells[j].labels.contains(&r)) {
                    // The hull's own rounding, far below the tolerance.
                    prop_assert!(p.distance_inf(region) >= LABEL_GAP / 2.0 * (1.0 - 1e-6));
                }
            }
        }
    }
}

/// The small corner world (tests/common/worlds.rs) with `mission` and a
/// `[planner]` table of its margin and a short horizon.
fn corner(mission: &str, home: bool, r2: bool, margin: f64) -> World {
    let mut text = Corner { home, r2, mission }.text();
    text.push_str(&format!(
        "\n[planner]\nmargin = {margin:?}\nmax_horizon = 12\n"
    ));
    World::from_toml_str(&text, "<corner>", "corner").expect("the corner world loads")
}

/// Missions on the corner world: (formula lines, with home, with r2).
const MISSIONS: [(&str, bool, bool); 6] = [
    ("formula = \"F (r1 in goal)\"", false, false),
    ("formula = \"!(r1 in block) U (r1 in goal)\"", true, false),
    (
        "formula = \"F (r1 in goal) & G !(r1 in block)\"",
        true,
        false,
    ),
    (
        "formula = \"G F (r1 in goal) & G F (r1 in home)\"",
        true,
        false,
    ),
    (
        "formula = \"F ((r1 in goal) & X !(r1 in goal))\"",
        false,
        false,
    ),
    (
        "formula = \"F (r1 in goal) & F (r2 in home) & G !(r2 in goal)\"",
        true,
        true,
    ),
];

/// A world where the shortest plan hugs a region from outside: r1 must go
/// round `lava` (a region, not an obstacle) to the goal beside it.
fn lava(margin: f64) -> World {
    let text = format!(
        r#"[workspace]
bounds = [0, 3, 0, 3]

[[region]]
name = "lava"
box = [1, 2, 0, 2]

[[region]]
name = "goal"
box = [2, 3, 0, 1]

[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = {{ integrators = 1, dt = 0.5 }}
u_max = 1.0
x_max = 1.0

[mission]
epsilon = 0.2
formula = "G !(r1 in lava) & F (r1 in goal)"

[planner]
margin = {margin:?}
max_horizon = 12
"#
    );
    World::from_toml_str(&text, "<lava>", "lava").expect("the lava world loads")
}

/// At margin 0 the plan runs along lava's edges, a gap of 1 µm outside it
/// (the corners of the way round are within it of the region).
#[test]
fn a_plan_round_a_region_at_margin_zero_stays_out_of_it() {
    let world = lava(0.0);
    let Outcome::Sat(plan) = planned(&world) else {
        panic!("the way round lava is open")
    };
    let lava = &world.regions[0].polygon;
    let closest = plan.robots[0]
        .positions
        .iter()
        .map(|&p| {
            let q = Polygon::from_box([p[0] - 1e-12, p[0] + 1e-12, p[1] - 1e-12, p[1] + 1e-12]);
            q.distance_inf(lava)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest < 1e-3,
        "the shortest plan passes close to lava: {closest}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The lava world at any margin: never an internal error.
    #[test]
    fn round_lava_at_any_margin(margin in prop_oneof![Just(0.0), 0.0..0.2f64]) {
        let world = lava(margin);
        let solved = smcplan::plan(&world, &PlanOptions::default());
        prop_assert!(solved.is_ok(), "margin {margin}: {:?}", solved.err());
        if let Some(Outcome::Sat(plan)) = solved.ok().map(|s| s.outcome) {
            prop_assert!(verify(&world, &plan).is_ok());
        }
    }

    /// Any margin from 0 to 0.2: a plan that passes the re-check, or an
    /// honest unsat or unknown; never an internal error.
    #[test]
    fn any_margin_plans_or_answers(
        mission in 0..MISSIONS.len(),
        margin in prop_oneof![Just(0.0), 0.0..0.2f64],
    ) {
        let (formula, home, r2) = MISSIONS[mission];
        let world = corner(formula, home, r2, margin);
        let solved = smcplan::plan(&world, &PlanOptions::default());
        prop_assert!(solved.is_ok(), "margin {margin}, {formula}: {:?}", solved.err());
        if let Some(Outcome::Sat(plan)) = solved.ok().map(|s| s.outcome) {
            prop_assert!(verify(&world, &plan).is_ok());
        }
    }
}
