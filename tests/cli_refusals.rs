//! The `smcplan` binary on bad input: every kind the issue lists is refused
//! with exit code 2, one message `error: FILE: PLACE: MESSAGE` naming the
//! file, the place (a key path, or `line L, column C`) and the fix, and
//! nothing written, not even a temporary file beside `--out`. Each case edits
//! one line of [`GOOD`].

mod common;

use common::files_in;
use common::run::smcplan;
use common::worlds::{edit, shipped, GOOD};
use smcplan::World;
use std::ffi::OsStr;

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"));
    text[..at].matches('\n').count() + 1
}

/// Writes `text` as a world file, runs `smcplan plan WORLD --out OUT.json`
/// and checks the refusal: exit code 2, `error: WORLD: PLACE: ` and every
/// one of `parts` on stderr, nothing on stdout and no file written.
fn refused(text: &str, place: &str, parts: &[&str]) -> String {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let world = dir.path().join("bad.toml");
    std::fs::write(&world, text).expect("the world file is written");
    let out = dir.path().join("out.json");
    let run = smcplan([
        OsStr::new("plan"),
        world.as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert_eq!(
        run.code,
        Some(2),
        "expected exit code 2 for an error at {place}; stderr: {}",
        run.stderr
    );
    let prefix = format!("error: {}: {place}: ", world.display());
    assert!(
        run.stderr.starts_with(&prefix),
        "expected stderr to start with `{prefix}`, got: {}",
        run.stderr
    );
    for part in parts {
        assert!(
            run.stderr.contains(part),
            "`{part}` not in the message: {}",
            run.stderr
        );
    }
    assert_eq!(
        run.stderr.lines().count(),
        1,
        "one message expected: {}",
        run.stderr
    );
    assert!(
        run.stdout.is_empty(),
        "nothing on stdout expected: {}",
        run.stdout
    );
    assert!(
        !out.exists(),
        "{} was written for a bad input",
        out.display()
    );
    assert_eq!(
        files_in(dir.path()),
        ["bad.toml"],
        "a file was left beside --out"
    );
    run.stderr
}

#[test]
fn the_base_world_is_good() {
    let world = World::from_toml_str(GOOD, "good.toml", "good").unwrap_or_else(|e| panic!("{e}"));
    assert!(world.warnings.is_empty(), "{:?}", world.warnings);
    assert_eq!(world.robots.len(), 2);
}

#[test]
fn malformed_toml() {
    let text = edit("epsilon = 0.2", "epsilon == 0.2");
    refused(
        &text,
        &format!("line {}, column 10", line_of(&text, "epsilon ==")),
        &["extra `=`", "fix the TOML syntax here"],
    );
    let text = edit("name = \"o1\"", "name = \"o1");
    refused(
        &text,
        &format!("line {}, column 11", line_of(&text, "name = \"o1")),
        &["invalid basic string", "fix the TOML syntax here"],
    );
}

#[test]
fn wrong_type() {
    let text = edit("u_max = 0.2", "u_max = \"fast\"");
    refused(
        &text,
        &format!("line {}, column 9", line_of(&text, "u_max = \"fast\"")),
        &["invalid type", "expected f64", "docs/world-format.md"],
    );
}

#[test]
fn unknown_keys() {
    let text = edit("x_max = 1.0", "x_max = 1.0\nspeed = 2");
    refused(
        &text,
        &format!("line {}, column 1", line_of(&text, "speed = 2")),
        &[
            "unknown field `speed`",
            "expected one of `name`, `start`",
            "remove the key or fix its spelling",
        ],
    );
    let text = edit("max_horizon = 30", "max_horizn = 30");
    refused(
        &text,
        &format!("line {}, column 1", line_of(&text, "max_horizn")),
        &[
            "unknown field `max_horizn`",
            "`max_horizon`",
            "remove the key",
        ],
    );
    let text = edit("[planner]", "[planer]");
    refused(
        &text,
        &format!("line {}, column 2", line_of(&text, "[planer]")),
        &["unknown field `planer`", "`planner`", "remove the key"],
    );
}

#[test]
fn missing_keys() {
    // The place of a missing key is the table it is missing from.
    let text = edit("epsilon = 0.2\n", "");
    refused(
        &text,
        &format!("line {}, column 1", line_of(&text, "[mission]")),
        &["missing field `epsilon`", "add it"],
    );
    let text = edit("u_max = 0.2\n", "");
    refused(
        &text,
        &format!("line {}, column 1", line_of(&text, "[[robot]]")),
        &["missing field `u_max`", "add it"],
    );
    let text = edit("[workspace]\nbounds = [0, 6, 0, 3]\n", "");
    refused(
        &text,
        "line 1, column 1",
        &["missing field `workspace`", "add it"],
    );
}

const GOAL: &str = "[[5, 1.5], [6, 1.5], [6, 2.5], [5, 2.5]]";

#[test]
fn non_convex_polygon() {
    refused(
        &edit(GOAL, "[[5, 1.5], [6, 1.5], [5.5, 1.8], [6, 2.5], [5, 2.5]]"),
        "region[1].polygon",
        &[
            "region `goal`",
            "not convex",
            "at vertex 2 ([5.5, 1.8]",
            "give a convex polygon",
        ],
    );
}

#[test]
fn self_intersecting_polygon() {
    refused(
        &edit(
            GOAL,
            "[[6, 2], [5.1, 2.6], [5.4, 1.5], [5.4, 2.5], [5.1, 1.4]]",
        ),
        "region[1].polygon",
        &[
            "region `goal`",
            "self-intersecting",
            "list the vertices in order around the boundary",
        ],
    );
}

#[test]
fn areas_outside_the_workspace() {
    refused(
        &edit("box = [0, 1, 2, 3]", "box = [0, 1, 2, 3.5]"),
        "region[0].box",
        &[
            "region `p1` reaches outside the workspace [0, 6, 0, 3] at (1, 3.5)",
            "move it inside or enlarge workspace.bounds",
        ],
    );
    refused(
        &edit(GOAL, "[[5, 1.5], [6.5, 1.5], [6.5, 2.5], [5, 2.5]]"),
        "region[1].polygon",
        &["region `goal` reaches outside the workspace"],
    );
    refused(
        &edit("box = [1, 2, 0, 2.4]", "box = [1, 2, -1, 2.4]"),
        "obstacle[0].box",
        &["obstacle `o1` reaches outside the workspace"],
    );
}

#[test]
fn start_inside_an_obstacle() {
    refused(
        &edit("start = [0.5, 0.5]", "start = [1.5, 0.5]"),
        "robot[0].start",
        &[
            "robot `r1` starts at (1.5, 0.5) inside obstacle `o1`",
            "move the start into free space",
        ],
    );
}

#[test]
fn start_outside_the_workspace() {
    refused(
        &edit("start = [0.5, 0.5]", "start = [6.5, 0.5]"),
        "robot[0].start",
        &[
            "robot `r1` starts at (6.5, 0.5) outside the workspace",
            "move the start inside",
        ],
    );
}

#[test]
fn starts_closer_than_epsilon() {
    refused(
        &edit("start = [0.5, 1.0]", "start = [0.6, 0.65]"),
        "robot[1].start",
        &[
            "robot `r2` starts",
            "from robot `r1`, closer than epsilon = 0.2",
            "move the starts at least epsilon apart or lower mission.epsilon",
        ],
    );
}

#[test]
fn start_state_outside_the_robots_bounds() {
    refused(
        &edit("start = [0.5, 0.5]", "start_state = [0.5, 0.5, 1.5, 0]"),
        "robot[0].start_state",
        &[
            "start_state[2] = 1.5 exceeds the state bound x_max = 1",
            "lower it or raise x_max",
        ],
    );
    refused(
        &edit("start = [0.5, 0.5]", "start_state = [0.5, 0.5, 0, -1.01]"),
        "robot[0].start_state",
        &["start_state[3] = -1.01 exceeds the state bound x_max = 1"],
    );
}

#[test]
fn mismatched_a_and_b() {
    let r1 = "dynamics = { integrators = 2, dt = 0.5 }";
    let explicit = |a: &str, b: &str| {
        edit(
            r1,
            &format!("dynamics = {{ A = {a}, B = {b}, position = [0, 1], dt = 0.5 }}"),
        )
    };
    let a3 = "[[1, 0, 0.5], [0, 1, 0], [0, 0, 1]]";
    let b3 = "[[0, 0.1], [0.5, 0], [1, 0]]";
    // The explicit form itself is accepted when the sizes match.
    World::from_toml_str(&explicit(a3, b3), "ok.toml", "ok").unwrap_or_else(|e| panic!("{e}"));
    refused(
        &explicit(a3, "[[0, 0.1], [0.5, 0]]"),
        "robot[0].dynamics.B",
        &[
            "B has 2 rows but A is 3 × 3",
            "give B one row per state (3 rows)",
        ],
    );
    refused(
        &explicit("[[1, 0, 0.5], [0, 1, 0]]", b3),
        "robot[0].dynamics.A",
        &["A must be square", "give 2 entries per row"],
    );
    refused(
        &explicit(a3, "[[0, 0.1], [0.5], [1, 0]]"),
        "robot[0].dynamics.B",
        &[
            "B's rows differ in length",
            "give every row the same number of inputs",
        ],
    );
}

#[test]
fn numbers_that_are_not_positive_and_finite() {
    // (key as written in GOOD, its place, the name in the message)
    let keys = [
        ("dt = 0.5 }", "robot[0].dynamics.dt", "dt"),
        ("u_max = 0.2", "robot[0].u_max", "u_max"),
        ("x_max = 1.0", "robot[0].x_max", "x_max"),
        ("epsilon = 0.2", "mission.epsilon", "epsilon"),
    ];
    // (as written in TOML, as printed)
    let values = [
        ("0", "0"),
        ("0.0", "0"),
        ("-0.5", "-0.5"),
        ("nan", "NaN"),
        ("inf", "inf"),
        ("-inf", "-inf"),
    ];
    for (written, place, name) in keys {
        let (key, rest) = written.split_once(" = ").expect("`key = value`");
        let tail = rest.split_once(' ').map_or("", |(_, t)| t);
        for (value, shown) in values {
            let replaced = if tail.is_empty() {
                format!("{key} = {value}")
            } else {
                format!("{key} = {value} {tail}")
            };
            refused(
                &edit(written, &replaced),
                place,
                &[
                    &format!("{name} must be a positive finite number, not {shown}"),
                    "give a value > 0",
                ],
            );
        }
    }
}

#[test]
fn duplicate_names() {
    refused(
        &edit("name = \"r2\"", "name = \"r1\""),
        "robot[1].name",
        &[
            "`r1` is used by both robot[0] and robot[1]",
            "rename one of them",
        ],
    );
    refused(
        &edit("name = \"goal\"", "name = \"o1\""),
        "region[1].name",
        &[
            "`o1` is used by both obstacle[0] and region[1]",
            "rename one of them",
        ],
    );
}

const FORMULA: &str = "formula = \"F (r1 in goal) & G !(r1 in o1)\"";

fn with_formula(formula: &str) -> String {
    edit(FORMULA, &format!("formula = \"{formula}\""))
}

#[test]
fn formula_syntax_errors_show_the_column() {
    refused(
        &with_formula("F (r1 in goal) & G !(r1 in o1"),
        "mission.formula, column 30",
        &["the `(` at column 21 is never closed", "add a `)`"],
    );
    refused(
        &with_formula("F (r1 in goal) &"),
        "mission.formula, column 17",
        &["expected a formula after `&`"],
    );
    refused(
        &with_formula("F r1 in goal)"),
        "mission.formula, column 13",
        &["this `)` has no matching `(`"],
    );
}

#[test]
fn formula_names_an_unknown_robot() {
    refused(
        &with_formula("F (r3 in goal)"),
        "mission.formula, column 4",
        &["unknown robot `r3`", "known robots: r1, r2"],
    );
}

#[test]
fn formula_names_an_unknown_region() {
    refused(
        &with_formula("F (r1 in gaol)"),
        "mission.formula, column 10",
        &[
            "unknown region or obstacle `gaol`",
            "known regions: p1, goal",
            "known obstacles: o1",
        ],
    );
}

#[test]
fn a_count_that_can_never_hold_is_a_warning() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let world = dir.path().join("count.toml");
    // Satisfiable (by staying put), but the count inside can never be true.
    std::fs::write(&world, with_formula("G !(count(all in p1) >= 5)")).expect("written");
    let out = dir.path().join("out.json");
    let run = smcplan([
        OsStr::new("plan"),
        world.as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert_eq!(run.code, Some(0), "stderr: {}", run.stderr);
    let warning = format!(
        "warning: {}: `count(all in p1) >= 5` can never hold: it counts 2 robots",
        world.display()
    );
    assert!(run.stderr.contains(&warning), "stderr: {}", run.stderr);
    assert!(!run.stderr.contains("error"), "stderr: {}", run.stderr);
    let text = std::fs::read_to_string(&out).expect("the answer is written");
    let report: serde_json::Value = serde_json::from_str(&text).expect("the answer is JSON");
    assert_eq!(report["status"], "sat");
    let warnings = report["warnings"].as_array().expect("warnings is a list");
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().is_some_and(|w| w.contains("can never hold"))),
        "{warnings:?}"
    );
}

#[test]
fn missing_world_file() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let world = dir.path().join("no-such-world.toml");
    let out = dir.path().join("out.json");
    let run = smcplan([
        OsStr::new("plan"),
        world.as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert_eq!(run.code, Some(2), "stderr: {}", run.stderr);
    let prefix = format!(
        "error: {}: file: cannot read the world file",
        world.display()
    );
    assert!(run.stderr.starts_with(&prefix), "stderr: {}", run.stderr);
    assert!(
        run.stderr.contains("check the path"),
        "stderr: {}",
        run.stderr
    );
    assert!(!out.exists());
}

/// Runs `plan worlds/cross-2.toml --out OUT.json` with `extra` options, expecting a refusal.
fn refused_option(extra: &[&str], part: &str) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let out = dir.path().join("out.json");
    let mut args = vec![
        OsStr::new("plan").to_os_string(),
        shipped("cross-2.toml").into_os_string(),
        OsStr::new("--out").to_os_string(),
        out.clone().into_os_string(),
    ];
    args.extend(extra.iter().map(|a| OsStr::new(a).to_os_string()));
    let run = smcplan(&args);
    assert_eq!(run.code, Some(2), "{extra:?}: stderr: {}", run.stderr);
    assert!(
        run.stderr.contains(part),
        "{extra:?}: `{part}` not in: {}",
        run.stderr
    );
    assert!(run.stdout.is_empty(), "{extra:?}: stdout: {}", run.stdout);
    assert!(!out.exists(), "{extra:?}: the answer was written");
    assert!(
        files_in(dir.path()).is_empty(),
        "{extra:?}: a file was left"
    );
}

#[test]
fn bad_timeout_and_horizon_options() {
    for t in ["0", "-1", "nan", "inf"] {
        let arg = format!("--timeout={t}");
        refused_option(&[&arg], "give a positive number of seconds");
    }
    refused_option(&["--timeout", "0"], "--timeout 0");
    refused_option(
        &["--max-horizon", "0"],
        "--max-horizon 0: give a horizon of at least 1",
    );
    refused_option(&["--integrators", "0"], "choose between 1 and 32");
    refused_option(&["--loop", "rest"], "[possible values: any, last]");
}
