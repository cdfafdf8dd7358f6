//! The shipped world files load, and their cell decompositions (and those of
//! random worlds) satisfy the invariants the planner relies on.
//!
//! `SMCPLAN_BLESS=1 cargo test --test world_files` rewrites the generated
//! files in `worlds/` from `smcplan::world::variants`.

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use smcplan::world::cells::decompose;
use smcplan::world::dynamics::integrator_chain;
use smcplan::world::{variants, Cell, Polygon, World, LABEL_GAP};
use std::path::PathBuf;

fn worlds_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds")
}

/// The shipped files that `variants` generates, with their generators.
fn generated() -> Vec<(&'static str, String)> {
    vec![
        ("fig1-reach-avoid.toml", variants::fig1_reach_avoid(2)),
        ("fig1-visit-1.toml", variants::fig1_visit(1, 2)),
        ("fig1-visit-2.toml", variants::fig1_visit(2, 2)),
        ("fig1-visit-3.toml", variants::fig1_visit(3, 2)),
        ("fig1-team-4.toml", variants::fig1_team(4, 2)),
        ("cross-2.toml", variants::cross(2, 2)),
        ("cross-4.toml", variants::cross(4, 2)),
    ]
}

fn world_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(worlds_dir())
        .expect("worlds/ exists")
        .map(|e| e.expect("a readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn load(file: &str) -> World {
    World::from_file(worlds_dir().join(file)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn generated_files_are_current() {
    let bless = std::env::var_os("SMCPLAN_BLESS").is_some();
    for (file, text) in generated() {
        let path = worlds_dir().join(file);
        if bless {
            std::fs::write(&path, &text).expect("worlds/ is writable");
        }
        let shipped = std::fs::read_to_string(&path).unwrap_or_default();
        assert_eq!(
            shipped, text,
            "{file} differs from its generator; run SMCPLAN_BLESS=1 cargo test --test world_files"
        );
    }
}

#[test]
fn shipped_worlds_are_all_there() {
    let names: Vec<String> = world_files()
        .iter()
        .map(|p| {
            p.file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    for expected in generated().iter().map(|(f, _)| *f).chain([
        "unsat-walled.toml",
        "triangle-reach.toml",
        "drag-reach.toml",
        "corridor-repair.toml",
    ]) {
        assert!(names.iter().any(|n| n == expected), "{expected} missing");
    }
}

#[test]
fn every_world_loads_with_valid_cells() {
    for path in world_files() {
        let world = World::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let label = path.display().to_string();
        assert!(
            world.source.starts_with('#'),
            "{label} should start with a comment"
        );
        assert!(world.warnings.is_empty(), "{label}: {:?}", world.warnings);
        let obstacles: Vec<Polygon> = world.obstacles.iter().map(|a| a.polygon.clone()).collect();
        let regions: Vec<Polygon> = world.regions.iter().map(|a| a.polygon.clone()).collect();
        check_cells(
            &label,
            &world.cells,
            world.workspace,
            &obstacles,
            &regions,
            world.planner.margin,
        );
        // Labels agree with the region polygons; no centroid in an obstacle.
        for c in &world.cells {
            let centroid = c.polygon.centroid();
            assert_eq!(
                world.labels_at(centroid),
                c.labels,
                "{label}: cell {}",
                c.id
            );
            assert_eq!(world.in_obstacle(centroid), None, "{label}: cell {}", c.id);
        }
        // Shipped obstacles are interior-disjoint: the areas add up exactly.
        let free: f64 = (world.workspace[1] - world.workspace[0])
            * (world.workspace[3] - world.workspace[2])
            - obstacles.iter().map(Polygon::area).sum::<f64>();
        let covered: f64 = world.cells.iter().map(|c| c.polygon.area()).sum();
        assert!(
            (free - covered).abs() < 1e-9,
            "{label}: {covered} vs {free}"
        );
        for i in 0..world.robots.len() {
            let start = world.robots[i].position(world.robots[i].x0.as_slice());
            let cell = &world.cells[world.start_cell(i)];
            assert!(cell.polygon.contains(start, 1e-9), "{label}: robot {i}");
        }
    }
}

#[test]
fn box_worlds_have_rectangular_cells() {
    for (file, _) in generated()
        .into_iter()
        .chain([("unsat-walled.toml", String::new())])
    {
        let world = load(file);
        for c in &world.cells {
            assert!(
                c.polygon.is_axis_aligned_rectangle(),
                "{file}: cell {} is {:?}",
                c.id,
                c.polygon.vertices
            );
        }
    }
}

#[test]
fn walled_goal_is_an_island() {
    let world = load("unsat-walled.toml");
    let goal = world.region_index("goal").expect("a goal region");
    let inside: Vec<&Cell> = world
        .cells
        .iter()
        .filter(|c| c.labels.contains(&goal))
        .collect();
    assert_eq!(inside.len(), 1);
    assert_eq!(inside[0].neighbours, vec![inside[0].id]);
    assert_eq!(world.planner.max_horizon, 20);
}

#[test]
fn fig1_and_cross_contents() {
    let w = load("fig1-team-4.toml");
    assert_eq!(w.robots.len(), 4);
    assert_eq!(w.robots[3].position(w.robots[3].x0.as_slice()), [0.7, 0.7]);
    assert_eq!(w.regions[3].name, "goal");
    assert_eq!(
        w.regions[3].polygon,
        Polygon::from_box([5.0, 6.0, 1.5, 2.5])
    );
    assert_eq!(w.robots[0].integrators, Some(2));
    assert_eq!(w.robots[0].footprint, 0.05);
    let c = load("cross-4.toml");
    assert_eq!(
        c.formula_text,
        "F (r1 in east) & F (r2 in west) & F (r3 in north) & F (r4 in south)"
    );
    assert_eq!(c.obstacles.len(), 4);
    for n in [2, 4, 6, 8] {
        let w = World::from_toml_str(&variants::fig1_team(n, 3), "<fig1_team>", "t")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w.robots.len(), n);
        assert!(w.warnings.is_empty(), "{:?}", w.warnings);
    }
    for n in 1..=8 {
        let w = World::from_toml_str(&variants::cross(n, 1), "<cross>", "c")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w.robots.len(), n);
    }
    for k in 1..=3 {
        for integrators in [1, 5, 10] {
            let w = World::from_toml_str(&variants::fig1_visit(k, integrators), "<visit>", "v")
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(w.robots[0].state_dim(), 2 * integrators);
        }
    }
    let w = World::from_toml_str(&variants::fig1_reach_avoid(4), "<ra>", "ra")
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.robots[0].integrators, Some(4));
}

/// The warehouse family: every size loads without warnings, half the robots
/// start in each bay and each must reach the other one, and the starts keep
/// ε apart (so the team's problem is the crossing, not the start).
#[test]
fn warehouse_family() {
    for n in (2..=16).step_by(2) {
        let w = World::from_toml_str(&variants::warehouse(n, 2), "<warehouse>", "w")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w.robots.len(), n);
        assert!(w.warnings.is_empty(), "{n}: {:?}", w.warnings);
        let starts: Vec<[f64; 2]> = w
            .robots
            .iter()
            .map(|r| r.position(r.x0.as_slice()))
            .collect();
        let west = starts.iter().filter(|p| p[0] < 1.0).count();
        assert_eq!(west, n / 2, "{starts:?}");
        for (i, a) in starts.iter().enumerate() {
            let goal = if a[0] < 1.0 { "east" } else { "west" };
            assert!(
                w.formula_text
                    .contains(&format!("F (r{} in {goal})", i + 1)),
                "{}",
                w.formula_text
            );
            for b in &starts[i + 1..] {
                let gap = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
                assert!(gap >= w.epsilon, "starts {a:?} and {b:?} closer than ε");
            }
        }
    }
}

/// Simulates the continuous chain ẋ_i = x_{i+1}, ẋ_{K−1} = u by explicit
/// Euler with a tiny step, against one step of the discrete (A, B).
#[test]
fn integrator_discretisation_matches_euler() {
    for k in 1..=4 {
        let dt = 0.5;
        let (a, b) = integrator_chain(k, dt);
        let n = 2 * k;
        let x0 = DVector::from_fn(n, |i, _| 0.3 * i as f64 - 0.7);
        let u = DVector::from_vec(vec![0.2, -0.15]);
        let steps = 100_000;
        let h = dt / steps as f64;
        let mut x = x0.clone();
        for _ in 0..steps {
            let mut xdot = DVector::zeros(n);
            for i in 0..n {
                xdot[i] = if i + 2 < n { x[i + 2] } else { u[i % 2] };
            }
            x += h * xdot;
        }
        let exact = &a * &x0 + &b * &u;
        assert!((x - exact).amax() < 1e-4, "k = {k}");
    }
}

#[test]
fn with_integrators_rebuilds_the_chain() {
    let world = load("fig1-reach-avoid.toml");
    let cells = world.cells.len();
    let w3 = world
        .clone()
        .with_integrators(3)
        .unwrap_or_else(|e| panic!("{e}"));
    let r = &w3.robots[0];
    assert_eq!(r.integrators, Some(3));
    assert_eq!(r.state_dim(), 6);
    assert_eq!(r.x0, DVector::from_vec(vec![0.5, 0.5, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.a, integrator_chain(3, 0.5).0);
    assert_eq!(r.b, integrator_chain(3, 0.5).1);
    assert_eq!(w3.cells.len(), cells);
    assert!(w3.source.contains("with_integrators"));
    let w1 = w3.with_integrators(1).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w1.robots[0].x0, DVector::from_vec(vec![0.5, 0.5]));
    assert_eq!(w1.robots[0].a, DMatrix::identity(2, 2));
    let err = world
        .clone()
        .with_integrators(0)
        .expect_err("0 integrators");
    assert!(err.message.contains("between 1 and"), "{err}");

    let explicit = r#"
[workspace]
bounds = [0, 2, 0, 2]
[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { A = [[1, 0], [0, 1]], B = [[0.5, 0], [0, 0.5]], position = [0, 1], dt = 0.5 }
u_max = 0.2
x_max = 1.0
[mission]
epsilon = 0.2
formula = "true"
"#;
    let w =
        World::from_toml_str(explicit, "<string>", "explicit").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.robots[0].integrators, None);
    let err = w.with_integrators(2).expect_err("explicit dynamics");
    assert_eq!(err.place, "robot[0].dynamics");
}

/// The decomposition invariants, for any world.
fn check_cells(
    label: &str,
    cells: &[Cell],
    ws: [f64; 4],
    obstacles: &[Polygon],
    regions: &[Polygon],
    margin: f64,
) {
    assert!(!cells.is_empty(), "{label}: no cells");
    for (i, c) in cells.iter().enumerate() {
        assert_eq!(c.id, i, "{label}");
        // Convex, counter-clockwise, without redundant vertices.
        let again = Polygon::convex(&c.polygon.vertices)
            .unwrap_or_else(|e| panic!("{label}: cell {i} {e}"));
        assert_eq!(
            again.vertices.len(),
            c.polygon.vertices.len(),
            "{label}: cell {i}"
        );
        assert_eq!(
            again.vertices[0], c.polygon.vertices[0],
            "{label}: cell {i} orientation"
        );
        assert!(c.polygon.area() > 1e-12, "{label}: cell {i}");
        // Inside the workspace.
        for v in &c.polygon.vertices {
            assert!(
                v[0] >= ws[0] - 1e-9
                    && v[0] <= ws[1] + 1e-9
                    && v[1] >= ws[2] - 1e-9
                    && v[1] <= ws[3] + 1e-9,
                "{label}: cell {i} leaves the workspace"
            );
        }
        // Entirely inside or outside every region; outside every obstacle.
        for (r, region) in regions.iter().enumerate() {
            if c.labels.contains(&r) {
                assert!(
                    c.polygon.vertices.iter().all(|&v| region.contains(v, 1e-7)),
                    "{label}: cell {i} labelled {r} is not inside it"
                );
            } else {
                assert!(
                    c.polygon.overlap_area(region) < 1e-9,
                    "{label}: cell {i} overlaps region {r} without its label"
                );
            }
        }
        for (o, obstacle) in obstacles.iter().enumerate() {
            assert!(
                c.polygon.overlap_area(obstacle) < 1e-9,
                "{label}: cell {i} overlaps obstacle {o}"
            );
        }
        // Adj: reflexive, sorted, symmetric, exactly the cells sharing an edge.
        assert!(
            c.neighbours.contains(&i),
            "{label}: cell {i} not its own neighbour"
        );
        assert!(
            c.neighbours.windows(2).all(|w| w[0] < w[1]),
            "{label}: cell {i}"
        );
        for (j, d) in cells.iter().enumerate() {
            if i == j {
                continue;
            }
            let shares = c.polygon.shared_boundary_length(&d.polygon) > 1e-9;
            assert_eq!(c.neighbours.contains(&j), shares, "{label}: cells {i}, {j}");
            assert_eq!(d.neighbours.contains(&i), shares, "{label}: cells {j}, {i}");
            if j > i {
                assert!(
                    c.polygon.overlap_area(&d.polygon) < 1e-9,
                    "{label}: cells {i} and {j} overlap"
                );
            }
        }
        // Inner half-planes: one per edge, the edge's own or moved in by the
        // margin, or moved further in by a cut that keeps a nearby area
        // clear (`smcplan::world::boundary::keep_clear`, whose property is
        // checked in tests/margins.rs), followed by the other cuts, each
        // across no edge's direction (those move the edge instead).
        let edges = c.polygon.halfplanes();
        let near = |area: &Polygon| c.polygon.distance_inf(area) < margin.max(LABEL_GAP);
        let cut = obstacles.iter().any(near)
            || regions
                .iter()
                .enumerate()
                .any(|(r, region)| !c.labels.contains(&r) && near(region));
        assert!(c.inner.len() >= edges.len(), "{label}: cell {i}");
        for (h, e) in c.inner.iter().zip(&edges) {
            assert_eq!(h.normal, e.normal, "{label}: cell {i}");
            let moved = e.offset - h.offset;
            assert!(
                moved.abs() < 1e-12 || (moved - margin).abs() < 1e-12 || (moved > 0.0 && cut),
                "{label}: cell {i} edge moved by {moved}"
            );
        }
        for cut in &c.inner[edges.len()..] {
            assert!(
                edges.iter().all(|e| e.normal != cut.normal),
                "{label}: cell {i}: a cut along an edge"
            );
        }
    }
    // Point sampling: a free point is in exactly one cell's interior or on
    // the boundary of some cells; a point inside an obstacle is in none.
    let (nx, ny) = (97, 89);
    for a in 0..nx {
        for b in 0..ny {
            let p = [
                ws[0] + (ws[1] - ws[0]) * (a as f64 + 0.5123) / nx as f64,
                ws[2] + (ws[3] - ws[2]) * (b as f64 + 0.4871) / ny as f64,
            ];
            let blocked = obstacles.iter().any(|o| o.interior_contains(p, 1e-9));
            let interior = cells
                .iter()
                .filter(|c| c.polygon.interior_contains(p, 1e-9))
                .count();
            let closed = cells.iter().filter(|c| c.polygon.contains(p, 1e-9)).count();
            if blocked {
                assert_eq!(closed, 0, "{label}: {p:?} is in an obstacle and a cell");
            } else {
                assert!(
                    interior == 1 || (interior == 0 && closed >= 1),
                    "{label}: free point {p:?} is in {interior} cell interiors, {closed} closed cells"
                );
            }
        }
    }
}

/// An axis-aligned box on a 0.25 grid inside [0, 4] × [0, 3], so that
/// random boxes often share edge lines.
fn grid_box() -> impl Strategy<Value = Polygon> {
    (0u32..16, 1u32..8, 0u32..12, 1u32..6).prop_map(|(x, w, y, h)| {
        let x0 = x as f64 * 0.25;
        let y0 = y as f64 * 0.25;
        Polygon::from_box([
            x0,
            (x0 + w as f64 * 0.25).min(4.0),
            y0,
            (y0 + h as f64 * 0.25).min(3.0),
        ])
    })
}

/// The convex hull of a few random points in a random disc inside the workspace.
fn random_convex() -> impl Strategy<Value = Option<Polygon>> {
    (
        0.5f64..3.5,
        0.5f64..2.5,
        prop::collection::vec((0.0f64..std::f64::consts::TAU, 0.1f64..0.5), 3..7),
    )
        .prop_map(|(cx, cy, pts)| {
            let points: Vec<[f64; 2]> = pts
                .iter()
                .map(|&(a, r)| [cx + r * a.cos(), cy + r * a.sin()])
                .collect();
            Polygon::convex_hull(&points).filter(|p| p.area() > 1e-3)
        })
}

fn shape() -> impl Strategy<Value = Option<Polygon>> {
    prop_oneof![grid_box().prop_map(Some), random_convex()]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_worlds_decompose_validly(
        obstacles in prop::collection::vec(shape(), 0..4),
        regions in prop::collection::vec(shape(), 0..4),
        margin in 0.0f64..0.1,
    ) {
        let ws = [0.0, 4.0, 0.0, 3.0];
        let obstacles: Vec<Polygon> = obstacles.into_iter().flatten().collect();
        let regions: Vec<Polygon> = regions.into_iter().flatten().collect();
        let cells = decompose(ws, &obstacles, &regions, margin);
        check_cells("random world", &cells, ws, &obstacles, &regions, margin);
        let disjoint = (0..obstacles.len())
            .all(|i| (i + 1..obstacles.len()).all(|j| obstacles[i].overlap_area(&obstacles[j]) == 0.0));
        if disjoint {
            let free = 12.0 - obstacles.iter().map(Polygon::area).sum::<f64>();
            let covered: f64 = cells.iter().map(|c| c.polygon.area()).sum();
            prop_assert!((free - covered).abs() < 1e-8, "{} vs {}", covered, free);
        }
        let boxes_only = obstacles.iter().chain(&regions).all(Polygon::is_axis_aligned_rectangle);
        if boxes_only {
            prop_assert!(cells.iter().all(|c| c.polygon.is_axis_aligned_rectangle()));
        }
    }
}

#[test]
fn documented_example_loads() {
    let doc = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/world-format.md"),
    )
    .expect("docs/world-format.md exists");
    let example = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("a TOML example in docs/world-format.md");
    let w = World::from_toml_str(example, "docs/world-format.md", "example")
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(w.warnings.is_empty(), "{:?}", w.warnings);
    assert_eq!(w.robots.len(), 2);
    assert_eq!(w.robots[1].integrators, None);
    assert_eq!(w.robots[1].a, integrator_chain(2, 0.5).0);
    assert_eq!(w.propositions.len(), 1);
}
