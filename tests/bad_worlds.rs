//! Every kind of bad world file is refused with the place and the fix; the
//! non-fatal findings become warnings. Each test edits one valid world.

mod common;

use common::worlds::{edit, GOOD};
use smcplan::world::{LoopEnd, World, WorldError};

fn load(text: &str) -> Result<World, WorldError> {
    World::from_toml_str(text, "bad.toml", "bad")
}

/// Loads `text`, expecting an error at `place` whose message contains `part`.
fn refused(text: &str, place: &str, part: &str) -> WorldError {
    let err = match load(text) {
        Ok(_) => panic!("accepted, but expected an error at {place} about `{part}`"),
        Err(e) => e,
    };
    assert_eq!(err.file, "bad.toml");
    assert_eq!(err.place, place, "{err}");
    assert!(err.message.contains(part), "`{part}` not in: {err}");
    err
}

fn warned(text: &str, part: &str) {
    let world = load(text).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        world.warnings.iter().any(|w| w.contains(part)),
        "no warning containing `{part}`: {:?}",
        world.warnings
    );
}

#[test]
fn the_base_world_is_good() {
    let w = load(GOOD).unwrap_or_else(|e| panic!("{e}"));
    assert!(w.warnings.is_empty(), "{:?}", w.warnings);
    assert_eq!(w.source, GOOD);
    assert_eq!(w.name, "bad");
}

#[test]
fn malformed_toml() {
    refused(
        &edit("bounds = [0, 6, 0, 3]", "bounds = [0, 6, 0, 3"),
        "line 5, column 1",
        "fix the TOML syntax",
    );
}

#[test]
fn unknown_key() {
    let err = refused(
        &edit(
            "u_max = 0.2\nx_max = 1.0\n\n[[robot]]",
            "u_max = 0.2\nx_max = 1.0\ncolour = \"red\"\n\n[[robot]]",
        ),
        "line 23, column 1",
        "unknown field `colour`",
    );
    assert!(err.message.contains("remove the key"), "{err}");
    refused(
        &edit("max_horizon = 30", "max_horizon = 30\nhorizon = 4"),
        "line 37, column 1",
        "unknown field `horizon`",
    );
    refused(
        &edit("integrators = 2, dt = 0.5 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]\nname = \"r2\"", "integrators = 2, dt = 0.5, order = 3 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]\nname = \"r2\""),
        "line 20, column 41",
        "unknown field `order`",
    );
}

#[test]
fn missing_key() {
    let err = load(&edit(
        "u_max = 0.2\nx_max = 1.0\n\n[[robot]]",
        "x_max = 1.0\n\n[[robot]]",
    ))
    .expect_err("u_max is required");
    assert_eq!(err.place, "line 17, column 1", "{err}");
    assert!(err.message.contains("missing field `u_max`"), "{err}");
    assert!(err.message.contains("add it"), "{err}");
    let err = load(&edit("epsilon = 0.2\n", "")).expect_err("epsilon is required");
    assert!(err.message.contains("missing field `epsilon`"), "{err}");
}

#[test]
fn wrong_types_and_lengths() {
    refused(
        &edit("start = [0.5, 0.5]", "start = [0.5]"),
        "line 19, column 9",
        "expected an array of length 2",
    );
    refused(
        &edit(
            "u_max = 0.2\nx_max = 1.0\n\n[[robot]]",
            "u_max = \"fast\"\nx_max = 1.0\n\n[[robot]]",
        ),
        "line 21, column 9",
        "invalid type",
    );
}

#[test]
fn no_robot() {
    let text = GOOD
        .split("[[robot]]")
        .next()
        .unwrap_or_default()
        .to_string()
        + "[mission]\nepsilon = 0.2\nformula = \"true\"\n";
    refused(&text, "robot", "add at least one [[robot]]");
}

#[test]
fn non_finite_numbers() {
    refused(
        &edit("bounds = [0, 6, 0, 3]", "bounds = [0, inf, 0, 3]"),
        "workspace.bounds",
        "not a finite number",
    );
    refused(
        &edit("box = [1, 2, 0, 2.4]", "box = [1, 2, nan, 2.4]"),
        "obstacle[0].box",
        "not a finite number",
    );
    refused(
        &edit("[[5, 1.5], [6, 1.5]", "[[5, 1.5], [inf, 1.5]"),
        "region[1].polygon",
        "not a finite number",
    );
    refused(
        &edit("start = [0.5, 0.5]", "start = [0.5, -inf]"),
        "robot[0].start",
        "not a finite number",
    );
    refused(
        &edit("epsilon = 0.2", "epsilon = nan"),
        "mission.epsilon",
        "positive finite number",
    );
}

#[test]
fn empty_bounds() {
    refused(
        &edit("bounds = [0, 6, 0, 3]", "bounds = [6, 0, 0, 3]"),
        "workspace.bounds",
        "xmin < xmax",
    );
    refused(
        &edit("bounds = [0, 6, 0, 3]", "bounds = [0, 6, 3, 3]"),
        "workspace.bounds",
        "ymin < ymax",
    );
    refused(
        &edit("box = [1, 2, 0, 2.4]", "box = [2, 1, 0, 2.4]"),
        "obstacle[0].box",
        "xmin < xmax",
    );
}

#[test]
fn bad_polygons() {
    let at = "region[1].polygon";
    let goal = "[[5, 1.5], [6, 1.5], [6, 2.5], [5, 2.5]]";
    refused(
        &edit(goal, "[[5, 1.5], [6, 1.5], [5.5, 1.8], [6, 2.5], [5, 2.5]]"),
        at,
        "not convex: the boundary turns the other way at vertex 2",
    );
    refused(
        &edit(goal, "[[5, 1.5], [6, 2.5], [6, 1.5], [5, 2.4]]"),
        at,
        "not convex",
    );
    refused(
        &edit(
            goal,
            "[[6, 2], [5.1, 2.6], [5.4, 1.5], [5.4, 2.5], [5.1, 1.4]]",
        ),
        at,
        "self-intersecting",
    );
    refused(&edit(goal, "[[5, 1.5], [6, 1.5]]"), at, "at least 3");
    refused(
        &edit(goal, "[[5, 1.5], [5.5, 2], [6, 2.5]]"),
        at,
        "zero area",
    );
}

#[test]
fn area_outside_the_workspace() {
    refused(
        &edit("box = [0, 1, 2, 3]", "box = [0, 1, 2, 3.5]"),
        "region[0].box",
        "reaches outside the workspace",
    );
    refused(
        &edit("box = [1, 2, 0, 2.4]", "box = [-1, 2, 0, 2.4]"),
        "obstacle[0].box",
        "reaches outside the workspace",
    );
}

#[test]
fn shapes_given_twice_or_not_at_all() {
    refused(
        &edit(
            "box = [0, 1, 2, 3]",
            "box = [0, 1, 2, 3]\npolygon = [[0, 2], [1, 2], [1, 3]]",
        ),
        "region[0]",
        "keep exactly one",
    );
    refused(
        &edit("box = [0, 1, 2, 3]\n", ""),
        "region[0]",
        "has no shape",
    );
}

#[test]
fn bad_starts() {
    refused(
        &edit("start = [0.5, 0.5]", "start = [1.5, 0.5]"),
        "robot[0].start",
        "inside obstacle `o1`",
    );
    refused(
        &edit("start = [0.5, 0.5]", "start = [6.5, 0.5]"),
        "robot[0].start",
        "outside the workspace",
    );
    refused(
        &edit("start = [0.5, 1.0]", "start = [0.6, 0.65]"),
        "robot[1].start",
        "closer than epsilon",
    );
    refused(
        &edit("start = [0.5, 0.5]", "start_state = [0.5, 0.5, 1.5, 0]"),
        "robot[0].start_state",
        "exceeds the state bound x_max = 1",
    );
    refused(
        &edit("start = [0.5, 0.5]", "start_state = [0.5, 0.5, 0]"),
        "robot[0].start_state",
        "has 3 entries but the state has dimension 4",
    );
    refused(
        &edit(
            "start = [0.5, 0.5]",
            "start = [0.5, 0.5]\nstart_state = [0.5, 0.5, 0, 0]",
        ),
        "robot[0]",
        "keep one of them",
    );
    refused(
        &edit("start = [0.5, 0.5]\n", ""),
        "robot[0]",
        "has no start",
    );
    // On an obstacle's edge is free space; where two obstacles meet is not.
    assert!(load(&edit("start = [0.5, 0.5]", "start = [1, 0.5]")).is_ok());
    let two = edit(
        "[[region]]\nname = \"p1\"",
        "[[obstacle]]\nname = \"o2\"\nbox = [0, 1, 0, 1]\n\n[[region]]\nname = \"p1\"",
    )
    .replace("start = [0.5, 0.5]", "start = [1, 0.5]");
    refused(&two, "robot[0].start", "not free space");
}

#[test]
fn start_state_accepted_when_in_bounds() {
    let w = load(&edit(
        "start = [0.5, 0.5]",
        "start_state = [0.5, 0.5, 0.1, -1]",
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.robots[0].x0.as_slice(), &[0.5, 0.5, 0.1, -1.0]);
}

const EXPLICIT: &str = "dynamics = { A = [[1, 0, 0.5], [0, 1, 0], [0, 0, 1]], B = [[0, 0.1], [0.5, 0], [1, 0]], position = [0, 1], dt = 0.5 }";

#[test]
fn explicit_dynamics() {
    let d = "dynamics = { integrators = 2, dt = 0.5 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]\nname = \"r2\"";
    let with = |dynamics: &str| {
        edit(
            d,
            &d.replacen("dynamics = { integrators = 2, dt = 0.5 }", dynamics, 1),
        )
    };
    let w = load(&with(EXPLICIT)).unwrap_or_else(|e| panic!("{e}"));
    let r = &w.robots[0];
    assert_eq!((r.state_dim(), r.input_dim()), (3, 2));
    assert_eq!(r.x0.as_slice(), &[0.5, 0.5, 0.0]);
    assert_eq!(r.integrators, None);
    let at = "robot[0].dynamics.";
    refused(
        &with(&EXPLICIT.replace("[0, 0, 1]]", "[0, 0]]")),
        &format!("{at}A"),
        "A must be square",
    );
    refused(
        &with(&EXPLICIT.replace(", [1, 0]]", "]")),
        &format!("{at}B"),
        "B has 2 rows but A is 3 × 3",
    );
    refused(
        &with(&EXPLICIT.replace("[0.5, 0], [1, 0]]", "[0.5], [1, 0]]")),
        &format!("{at}B"),
        "rows differ in length",
    );
    refused(
        &with(&EXPLICIT.replace("position = [0, 1]", "position = [0, 3]")),
        &format!("{at}position"),
        "two different state indices in 0..3",
    );
    refused(
        &with(&EXPLICIT.replace("position = [0, 1]", "position = [1, 1]")),
        &format!("{at}position"),
        "two different state indices",
    );
    refused(
        &with(&EXPLICIT.replace("position = [0, 1], ", "")),
        &format!("{at}position"),
        "need `position = [ix, iy]`",
    );
    refused(
        &with(&EXPLICIT.replace("B = [[0, 0.1], [0.5, 0], [1, 0]], ", "")),
        "robot[0].dynamics",
        "`A` is given without `B`",
    );
    refused(
        &with("dynamics = { integrators = 2, A = [[1]], B = [[1]], dt = 0.5 }"),
        "robot[0].dynamics",
        "not both",
    );
    refused(
        &with("dynamics = { dt = 0.5 }"),
        "robot[0].dynamics",
        "has no dynamics",
    );
    refused(
        &with("dynamics = { integrators = 2, position = [0, 1], dt = 0.5 }"),
        &format!("{at}position"),
        "remove `position`",
    );
}

#[test]
fn non_positive_numbers() {
    let cases = [
        (
            "dt = 0.5 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]",
            "dt = 0 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]",
            "robot[0].dynamics.dt",
            "dt must be a positive",
        ),
        (
            "u_max = 0.2\nx_max = 1.0\n\n[[robot]]",
            "u_max = -0.2\nx_max = 1.0\n\n[[robot]]",
            "robot[0].u_max",
            "u_max must be a positive",
        ),
        (
            "x_max = 1.0\n\n[[robot]]",
            "x_max = 0.0\n\n[[robot]]",
            "robot[0].x_max",
            "x_max must be a positive",
        ),
        (
            "x_max = 1.0\n\n[[robot]]",
            "x_max = 1.0\nfootprint = 0\n\n[[robot]]",
            "robot[0].footprint",
            "footprint must be a positive",
        ),
        (
            "epsilon = 0.2",
            "epsilon = -1",
            "mission.epsilon",
            "epsilon must be a positive",
        ),
    ];
    for (from, to, place, part) in cases {
        refused(&edit(from, to), place, part);
    }
}

#[test]
fn too_few_integrators() {
    refused(
        &edit(
            "integrators = 2, dt = 0.5 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]",
            "integrators = 0, dt = 0.5 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]",
        ),
        "robot[0].dynamics.integrators",
        "at least 1 integrator",
    );
    refused(
        &edit(
            "integrators = 2, dt = 0.5 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]",
            "integrators = 1000, dt = 0.5 }\nu_max = 0.2\nx_max = 1.0\n\n[[robot]]",
        ),
        "robot[0].dynamics.integrators",
        "more than the 32 supported",
    );
}

#[test]
fn duplicate_names() {
    refused(
        &edit("name = \"r2\"", "name = \"r1\""),
        "robot[1].name",
        "`r1` is used by both robot[0] and robot[1]",
    );
    refused(
        &edit("name = \"goal\"", "name = \"o1\""),
        "region[1].name",
        "`o1` is used by both obstacle[0] and region[1]",
    );
    refused(
        &edit("name = \"r2\"", "name = \"p1\""),
        "robot[1].name",
        "`p1` is used by both region[0] and robot[1]",
    );
    refused(
        &edit(
            "[planner]",
            "[mission.propositions]\ngoal = \"r1 in p1\"\n\n[planner]",
        ),
        "mission.propositions.goal",
        "`goal` is used by both region[1] and proposition `goal`",
    );
}

#[test]
fn names_that_formulas_cannot_use() {
    refused(
        &edit("name = \"goal\"", "name = \"in\""),
        "region[1].name",
        "cannot be used as a name",
    );
    refused(
        &edit("name = \"goal\"", "name = \"my goal\""),
        "region[1].name",
        "cannot be used as a name",
    );
}

#[test]
fn formula_errors() {
    refused(
        &edit(
            "formula = \"F (r1 in goal) & G !(r1 in o1)\"",
            "formula = \"F (r1 in goal) & G !(r1 in o1\"",
        ),
        "mission.formula, column 30",
        "never closed",
    );
    refused(
        &edit(
            "formula = \"F (r1 in goal) & G !(r1 in o1)\"",
            "formula = \"F (r1 in gaol)\"",
        ),
        "mission.formula, column 10",
        "unknown region or obstacle `gaol`",
    );
    refused(
        &edit(
            "formula = \"F (r1 in goal) & G !(r1 in o1)\"",
            "formula = \"F (r3 in goal)\"",
        ),
        "mission.formula, column 4",
        "r3",
    );
}

#[test]
fn propositions() {
    // Any order, names usable in later propositions and in the formula.
    let text = edit(
        "formula = \"F (r1 in goal) & G !(r1 in o1)\"",
        "formula = \"G F both & G F near\"\n\n[mission.propositions]\nboth = \"near & r2 in goal\"\nnear = \"r1 in p1 | r2 in p1\"",
    );
    let w = load(&text).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<&str> = w.propositions.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["near", "both"]);
    assert_eq!(w.propositions[1].text, "near & r2 in goal");

    let with_props = |props: &str| {
        edit(
            "formula = \"F (r1 in goal) & G !(r1 in o1)\"",
            &format!("formula = \"F a\"\n\n[mission.propositions]\n{props}"),
        )
    };
    refused(
        &with_props("a = \"r1 in p1 |\""),
        "mission.propositions.a, column 11",
        "expected a formula",
    );
    refused(
        &with_props("a = \"r1 in p1 | r2 in nowhere\""),
        "mission.propositions.a, column 18",
        "unknown region or obstacle `nowhere`",
    );
    refused(
        &with_props("a = \"b\"\nb = \"c & r1 in p1\"\nc = \"a\""),
        "mission.propositions.a",
        "`a`, `b`, `c` refer to each other in a cycle",
    );
    refused(
        &with_props("a = \"F a\""),
        "mission.propositions.a",
        "refers to itself",
    );
}

#[test]
fn planner_settings() {
    refused(
        &edit("max_horizon = 30", "max_horizon = 0"),
        "planner.max_horizon",
        "at least 1",
    );
    refused(
        &edit("max_horizon = 30", "timeout_s = 0"),
        "planner.timeout_s",
        "timeout_s must be a positive",
    );
    refused(
        &edit("max_horizon = 30", "margin = -0.01"),
        "planner.margin",
        "finite number ≥ 0",
    );
    let w = load(&edit("max_horizon = 30", "timeout_s = 5\nmargin = 0"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.planner.max_horizon, 60);
    assert_eq!(w.planner.timeout_s, 5.0);
    assert_eq!(w.planner.margin, 0.0);
    assert_eq!(w.planner.loop_end, LoopEnd::Any);
    refused(
        &edit("max_horizon = 30", "loop = \"rest\""),
        "planner.loop",
        "write \"any\"",
    );
    let w = load(&edit("max_horizon = 30", "loop = \"last\"")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.planner.loop_end, LoopEnd::LastStep);
}

#[test]
fn obstacles_covering_everything() {
    let text = edit("box = [1, 2, 0, 2.4]", "box = [0, 6, 0, 3]");
    refused(&text, "obstacle", "no free space is left");
}

#[test]
fn warnings_for_counts_that_are_constant() {
    let f = "formula = \"F (r1 in goal) & G !(r1 in o1)\"";
    warned(
        &edit(f, "formula = \"F (count(all in p1) >= 3)\""),
        "`count(all in p1) >= 3` can never hold: it counts 2 robots",
    );
    warned(
        &edit(f, "formula = \"F (count(r1 in p1) <= 1)\""),
        "`count(r1 in p1) <= 1` always holds",
    );
    warned(
        &edit(f, "formula = \"F (count(all in o1) >= 1)\""),
        "can never hold: no robot is ever inside an obstacle",
    );
    // Counts inside propositions are checked too.
    warned(
        &edit(
            f,
            "formula = \"F x\"\n[mission.propositions]\nx = \"count(r1, r2 in goal) > 2\"",
        ),
        "can never hold",
    );
    let fine =
        load(&edit(f, "formula = \"F (count(all in p1) == 2)\"")).unwrap_or_else(|e| panic!("{e}"));
    assert!(fine.warnings.is_empty(), "{:?}", fine.warnings);
}

#[test]
fn warning_for_obstacle_over_region() {
    warned(
        &edit("box = [1, 2, 0, 2.4]", "box = [0.8, 2, 2.2, 2.6]"),
        "obstacle `o1` overlaps region `p1`",
    );
    warned(
        &edit("box = [1, 2, 0, 2.4]", "box = [0, 1, 2, 3]"),
        "region `p1` lies entirely inside obstacles",
    );
}

#[test]
fn warnings_for_margins_and_footprints() {
    warned(
        &edit("start = [0.5, 0.5]", "start = [0.5, 0.02]"),
        "robot `r1` starts 0.080 m closer to an edge",
    );
    warned(
        &edit(
            "x_max = 1.0\n\n[[robot]]",
            "x_max = 1.0\nfootprint = 0.15\n\n[[robot]]",
        ),
        "raise mission.epsilon",
    );
    warned(
        &edit("max_horizon = 30", "margin = 0.02"),
        "raise planner.margin",
    );
}

#[test]
fn unreadable_file() {
    let err = World::from_file("/nonexistent/world.toml").expect_err("no such file");
    assert_eq!(err.place, "file");
    assert!(err.message.contains("cannot read"), "{err}");
}
