//! World files of the paper's benchmark families, generated as TOML text so
//! that the benchmark can sweep their parameters (number of integrators,
//! regions to visit, robots) and log the exact text it ran.
//!
//! The shipped files `worlds/fig1-*.toml` and `worlds/cross-*.toml` are
//! exactly what these functions return for the shipped parameters (a test
//! in `tests/world_files.rs` compares them; regenerate the files with
//! `SMCPLAN_BLESS=1 cargo test --test world_files`).
//!
//! Every function panics on parameters outside its documented range: they
//! are called by code, not by users, and a wrong call is a bug.

use std::fmt::Write;

/// Obstacles of the paper's Fig. 1 workspace `[0, 6] × [0, 3]`.
const FIG1_OBSTACLES: [(&str, [f64; 4]); 3] = [
    ("o1", [1.0, 2.0, 0.0, 2.4]),
    ("o2", [3.0, 4.0, 0.6, 3.0]),
    ("o3", [4.8, 6.0, 0.0, 1.2]),
];

/// Regions of the paper's Fig. 1 workspace.
const FIG1_REGIONS: [(&str, [f64; 4]); 4] = [
    ("p1", [0.0, 1.0, 2.0, 3.0]),
    ("p2", [2.0, 3.0, 0.0, 1.0]),
    ("p3", [4.0, 5.0, 2.0, 3.0]),
    ("goal", [5.0, 6.0, 1.5, 2.5]),
];

/// Start grid of the Fig. 1 team missions, row by row.
const FIG1_TEAM_STARTS: [[f64; 2]; 8] = [
    [0.3, 0.3],
    [0.7, 0.3],
    [0.3, 0.7],
    [0.7, 0.7],
    [0.3, 1.1],
    [0.7, 1.1],
    [0.3, 1.5],
    [0.7, 1.5],
];

/// Starts and targets of the crossing missions (paper Fig. 2).
const CROSS_ROBOTS: [([f64; 2], &str); 8] = [
    ([0.4, 2.6], "east"),
    ([5.6, 2.6], "west"),
    ([2.6, 0.4], "north"),
    ([2.6, 5.6], "south"),
    ([0.4, 3.4], "east"),
    ([5.6, 3.4], "west"),
    ([3.4, 0.4], "north"),
    ([3.4, 5.6], "south"),
];

/// Everything a generated world file says.
struct Spec {
    header: Vec<String>,
    workspace: [f64; 4],
    obstacles: Vec<(String, [f64; 4])>,
    regions: Vec<(String, [f64; 4])>,
    robots: Vec<(String, [f64; 2])>,
    integrators: usize,
    formula: String,
    /// Lines of a `[planner]` table, if any.
    planner: Vec<String>,
}

impl Spec {
    fn fig1(
        header: Vec<String>,
        robots: Vec<(String, [f64; 2])>,
        integrators: usize,
        formula: String,
    ) -> Spec {
        Spec {
            header,
            workspace: [0.0, 6.0, 0.0, 3.0],
            obstacles: named(&FIG1_OBSTACLES),
            regions: named(&FIG1_REGIONS),
            robots,
            integrators,
            formula,
            planner: vec![],
        }
    }

    fn with_planner(mut self, lines: Vec<String>) -> Spec {
        self.planner = lines;
        self
    }

    fn render(&self) -> String {
        let mut s = String::new();
        // Writing to a String cannot fail, hence the ignored results below.
        for line in &self.header {
            let _ = writeln!(s, "# {line}");
        }
        let _ = writeln!(
            s,
            "\n[workspace]\nbounds = {}      # xmin, xmax, ymin, ymax",
            list(&self.workspace)
        );
        for (name, b) in &self.obstacles {
            let _ = writeln!(s, "\n[[obstacle]]\nname = \"{name}\"\nbox = {}", list(b));
        }
        for (name, b) in &self.regions {
            let _ = writeln!(s, "\n[[region]]\nname = \"{name}\"\nbox = {}", list(b));
        }
        for (name, p) in &self.robots {
            let _ = writeln!(
                s,
                "\n[[robot]]\nname = \"{name}\"\nstart = {}\ndynamics = {{ integrators = {}, dt = 0.5 }}\nu_max = 0.2\nx_max = 1.0",
                list(p),
                self.integrators
            );
        }
        let _ = writeln!(
            s,
            "\n[mission]\nepsilon = 0.2\nformula = \"{}\"",
            self.formula
        );
        if !self.planner.is_empty() {
            let _ = writeln!(s, "\n[planner]");
            for line in &self.planner {
                let _ = writeln!(s, "{line}");
            }
        }
        s
    }
}

fn named(list: &[(&str, [f64; 4])]) -> Vec<(String, [f64; 4])> {
    list.iter().map(|(n, b)| (n.to_string(), *b)).collect()
}

/// A TOML array of numbers, integers without a decimal point (`[0, 2.4]`).
fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
    format!("[{}]", items.join(", "))
}

fn dynamics_line(integrators: usize) -> String {
    format!(
        "Dynamics: {integrators} integrator{} per axis ({} states), dt = 0.5 s, u_max = 0.2.",
        if integrators == 1 { "" } else { "s" },
        2 * integrators
    )
}

fn check_integrators(integrators: usize) {
    assert!(
        (1..=super::dynamics::MAX_INTEGRATORS).contains(&integrators),
        "integrators must be in 1..={}, got {integrators}",
        super::dynamics::MAX_INTEGRATORS
    );
}

/// Paper Fig. 1 / Table I: one robot from (0.5, 0.5) must reach `goal`
/// without entering an obstacle, `ψ1 = (∧ⱼ ¬ηⱼ) U γ`.
///
/// # Panics
/// If `integrators` is not in `1..=MAX_INTEGRATORS`.
pub fn fig1_reach_avoid(integrators: usize) -> String {
    check_integrators(integrators);
    Spec::fig1(
        vec![
            "Paper Fig. 1 workspace, Sec. V-A and Table I: single-robot reach-avoid,".into(),
            "psi_1 = (AND_j !eta_j) U gamma: reach `goal` without entering an obstacle.".into(),
            dynamics_line(integrators),
            format!("Generated by smcplan::world::variants::fig1_reach_avoid({integrators})."),
        ],
        vec![("r1".into(), [0.5, 0.5])],
        integrators,
        "(!(r1 in o1) & !(r1 in o2) & !(r1 in o3)) U (r1 in goal)".into(),
    )
    .render()
}

/// Paper Fig. 1 / Table II: one robot visits the first `k_regions` of
/// `p1, p2, p3` in any order and never enters an obstacle,
/// `ψ2 = ∧ᵢ F πᵢ ∧ G ¬(∨ⱼ ηⱼ)`.
///
/// # Panics
/// If `k_regions` is not in `1..=3` or `integrators` not in `1..=MAX_INTEGRATORS`.
pub fn fig1_visit(k_regions: usize, integrators: usize) -> String {
    assert!(
        (1..=3).contains(&k_regions),
        "k_regions must be 1, 2 or 3, got {k_regions}"
    );
    check_integrators(integrators);
    let mut formula: Vec<String> = (1..=k_regions).map(|i| format!("F (r1 in p{i})")).collect();
    formula.push("G !(r1 in o1 | r1 in o2 | r1 in o3)".into());
    Spec::fig1(
        vec![
            "Paper Fig. 1 workspace, Sec. V-B and Table II: a single robot visits".into(),
            format!(
                "{k_regions} region{} in any order while avoiding the obstacles,",
                if k_regions == 1 { "" } else { "s" }
            ),
            "psi_2 = AND_i F pi_i & G !(OR_j eta_j).".into(),
            dynamics_line(integrators),
            format!(
                "Generated by smcplan::world::variants::fig1_visit({k_regions}, {integrators})."
            ),
        ],
        vec![("r1".into(), [0.5, 0.5])],
        integrators,
        formula.join(" & "),
    )
    .render()
}

/// Paper Table III, `ψ3 = G F σ1 ∧ G F σ2 ∧ G F σ3`, on the Fig. 1
/// workspace: `n_robots` robots start on a grid near the lower left corner;
/// infinitely often all of them are in `p1` together, the first half in
/// `p2` together, and the second half in `p3` together.
///
/// # Panics
/// If `n_robots` is not one of 2, 4, 6, 8 or `integrators` not in `1..=MAX_INTEGRATORS`.
pub fn fig1_team(n_robots: usize, integrators: usize) -> String {
    assert!(
        (2..=8).contains(&n_robots) && n_robots.is_multiple_of(2),
        "n_robots must be 2, 4, 6 or 8, got {n_robots}"
    );
    check_integrators(integrators);
    let half = n_robots / 2;
    let names = |range: std::ops::Range<usize>| {
        range
            .map(|i| format!("r{}", i + 1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let formula = format!(
        "G F (count(all in p1) == {n_robots}) & G F (count({} in p2) == {half}) & G F (count({} in p3) == {half})",
        names(0..half),
        names(half..n_robots)
    );
    let robots = (0..n_robots)
        .map(|i| (format!("r{}", i + 1), FIG1_TEAM_STARTS[i]))
        .collect();
    Spec::fig1(
        vec![
            "Paper Table III, psi_3 = G F sigma_1 & G F sigma_2 & G F sigma_3, on the Fig. 1"
                .into(),
            format!(
                "workspace with {n_robots} robots: again and again all of them are in p1 together,"
            ),
            "the first half in p2 together and the second half in p3 together.".into(),
            dynamics_line(integrators),
            format!("Generated by smcplan::world::variants::fig1_team({n_robots}, {integrators})."),
        ],
        robots,
        integrators,
        formula,
    )
    .with_planner(vec![
        "# The recurrence needs a long lasso: hold each plan step for 6 samples (3 s),".into(),
        "# so that the SAT horizon counts cell visits (see docs/world-format.md, \"dwell\")."
            .into(),
        "dwell = 6".into(),
        "timeout_s = 600".into(),
    ])
    .render()
}

/// Paper Fig. 2 / Table III (reach-avoid): a plus-shaped workspace
/// `[0, 6]²` with square obstacles in the corners; robot `ri` starts at the
/// end of one arm and must reach the opposite arm, so that the robots cross
/// each other in the `centre` square.
///
/// # Panics
/// If `n_robots` is not in `1..=8` or `integrators` not in `1..=MAX_INTEGRATORS`.
pub fn cross(n_robots: usize, integrators: usize) -> String {
    assert!(
        (1..=8).contains(&n_robots),
        "n_robots must be in 1..=8, got {n_robots}"
    );
    check_integrators(integrators);
    let formula: Vec<String> = (0..n_robots)
        .map(|i| format!("F (r{} in {})", i + 1, CROSS_ROBOTS[i].1))
        .collect();
    Spec {
        header: vec![
            "Paper Fig. 2 and Table III (reach-avoid): robots start at the ends of the".into(),
            "arms of a cross and must reach the opposite arm, so they cross each other".into(),
            format!(
                "in the centre square; {n_robots} robot{}.",
                if n_robots == 1 { "" } else { "s" }
            ),
            dynamics_line(integrators),
            format!("Generated by smcplan::world::variants::cross({n_robots}, {integrators})."),
        ],
        workspace: [0.0, 6.0, 0.0, 6.0],
        obstacles: named(&[
            ("sw", [0.0, 2.0, 0.0, 2.0]),
            ("se", [4.0, 6.0, 0.0, 2.0]),
            ("nw", [0.0, 2.0, 4.0, 6.0]),
            ("ne", [4.0, 6.0, 4.0, 6.0]),
        ]),
        regions: named(&[
            ("west", [0.0, 0.8, 2.0, 4.0]),
            ("east", [5.2, 6.0, 2.0, 4.0]),
            ("south", [2.0, 4.0, 0.0, 0.8]),
            ("north", [2.0, 4.0, 5.2, 6.0]),
            ("centre", [2.0, 4.0, 2.0, 4.0]),
        ]),
        robots: (0..n_robots)
            .map(|i| (format!("r{}", i + 1), CROSS_ROBOTS[i].0))
            .collect(),
        integrators,
        formula: formula.join(" & "),
        planner: vec![],
    }
    .render()
}

/// `n_robots` robots, each in its own straight lane walled off from the
/// others, each to reach the far end of its lane: a team whose plans do not
/// interact, for timing the executor and the log writer with many robots
/// (`smcplan bench --sim`). 1..=8 robots, double integrators.
pub fn lanes(n_robots: usize) -> String {
    assert!(
        (1..=8).contains(&n_robots),
        "n_robots must be in 1..=8, got {n_robots}"
    );
    let formula: Vec<String> = (0..n_robots)
        .map(|i| format!("F (r{} in end{})", i + 1, i + 1))
        .collect();
    Spec {
        header: vec![
            format!("{n_robots} robots in walled lanes, each to the far end of its own lane."),
            dynamics_line(2),
            format!("Generated by smcplan::world::variants::lanes({n_robots})."),
        ],
        workspace: [0.0, 4.0, 0.0, n_robots as f64],
        obstacles: (1..n_robots)
            .map(|i| {
                (
                    format!("wall{i}"),
                    [0.0, 4.0, i as f64 - 0.1, i as f64 + 0.1],
                )
            })
            .collect(),
        regions: (0..n_robots)
            .map(|i| {
                (
                    format!("end{}", i + 1),
                    [3.2, 4.0, i as f64 + 0.1, i as f64 + 0.9],
                )
            })
            .collect(),
        robots: (0..n_robots)
            .map(|i| (format!("r{}", i + 1), [0.4, i as f64 + 0.5]))
            .collect(),
        integrators: 2,
        formula: formula.join(" & "),
        planner: vec![],
    }
    .render()
}

/// Beyond the paper's eight robots: `n_robots` robots (even, 2..=16) swap
/// the sides of a warehouse `[0, 6] × [0, 6]`. Half start in the west bay
/// and must reach the east bay, half the other way, through four aisles
/// between three shelves (`[1.5, 4.5]` wide, 0.5 m deep), so the two
/// streams meet in the aisles as the cross's robots meet in its centre.
///
/// # Panics
/// If `n_robots` is odd or not in `2..=16`, or `integrators` not in `1..=MAX_INTEGRATORS`.
pub fn warehouse(n_robots: usize, integrators: usize) -> String {
    assert!(
        n_robots.is_multiple_of(2) && (2..=16).contains(&n_robots),
        "n_robots must be even and in 2..=16, got {n_robots}"
    );
    check_integrators(integrators);
    let per_side = n_robots / 2;
    let spacing = 6.0 / per_side as f64;
    // Robot 2j+1 starts west at row j, robot 2j+2 east at the mirrored row,
    // so that any first N robots are a balanced instance.
    let robots: Vec<(String, [f64; 2])> = (0..n_robots)
        .map(|i| {
            let row = (i / 2) as f64;
            let y = if i % 2 == 0 {
                spacing * (row + 0.5)
            } else {
                6.0 - spacing * (row + 0.5)
            };
            let x = if i % 2 == 0 { 0.4 } else { 5.6 };
            (format!("r{}", i + 1), [x, y])
        })
        .collect();
    let formula: Vec<String> = (0..n_robots)
        .map(|i| {
            format!(
                "F (r{} in {})",
                i + 1,
                if i % 2 == 0 { "east" } else { "west" }
            )
        })
        .collect();
    Spec {
        header: vec![
            format!("A warehouse: {n_robots} robots swap its west and east bays through four"),
            "aisles between three shelves, the two streams meeting in the aisles.".into(),
            dynamics_line(integrators),
            format!("Generated by smcplan::world::variants::warehouse({n_robots}, {integrators})."),
        ],
        workspace: [0.0, 6.0, 0.0, 6.0],
        obstacles: named(&[
            ("shelf1", [1.5, 4.5, 1.25, 1.75]),
            ("shelf2", [1.5, 4.5, 2.75, 3.25]),
            ("shelf3", [1.5, 4.5, 4.25, 4.75]),
        ]),
        regions: named(&[
            ("west", [0.0, 0.8, 0.0, 6.0]),
            ("east", [5.2, 6.0, 0.0, 6.0]),
        ]),
        robots,
        integrators,
        formula: formula.join(" & "),
        planner: vec![],
    }
    .render()
}
