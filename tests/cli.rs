//! The `smcplan` binary end to end on good input: the JSON answer of
//! `--json` and `--out` (for sat, unsat and unknown), the human summary, the
//! help texts, the README's examples and a closed pipe. Bad input is in
//! `tests/cli_refusals.rs`.

mod common;

use common::files_in;
use common::run::smcplan;
use common::worlds::shipped;
use serde_json::Value;
use smcplan::report::PlanReport;
use smcplan::World;
use std::ffi::OsStr;
use std::path::Path;

/// `plan --loop last`: the plan loops at its last step, at rest.
#[test]
fn a_plan_that_ends_at_rest() {
    let run = smcplan([
        OsStr::new("plan"),
        shipped("triangle-reach.toml").as_os_str(),
        OsStr::new("--loop"),
        OsStr::new("last"),
        OsStr::new("--json"),
    ]);
    assert_eq!(run.code, Some(0), "stderr: {}", run.stderr);
    let report: Value = serde_json::from_str(&run.stdout).expect("one JSON object");
    let l = as_usize(&report["horizon"], "horizon");
    assert_eq!(as_usize(&report["loop_start"], "loop_start"), l, "{report}");
    let states = list(&report["robots"][0]["states"], "states");
    let (end, before) = (numbers(&states[l], "x_L"), numbers(&states[l - 1], "x_L-1"));
    let moved = end
        .iter()
        .zip(&before)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-6, "x_L = {end:?} after x_L-1 = {before:?}");
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}: {text}", path.display()))
}

fn as_usize(v: &Value, what: &str) -> usize {
    v.as_u64()
        .unwrap_or_else(|| panic!("{what} is not a count: {v}")) as usize
}

fn numbers(v: &Value, what: &str) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{what} is not a list: {v}"))
        .iter()
        .map(|x| {
            x.as_f64()
                .unwrap_or_else(|| panic!("{what}: {x} is not a number"))
        })
        .collect()
}

fn list<'v>(v: &'v Value, what: &str) -> &'v Vec<Value> {
    v.as_array()
        .unwrap_or_else(|| panic!("{what} is not a list: {v}"))
}

fn strings(v: &Value, what: &str) -> Vec<String> {
    list(v, what)
        .iter()
        .map(|s| {
            s.as_str()
                .unwrap_or_else(|| panic!("{what}: {s} is not a string"))
                .to_string()
        })
        .collect()
}

/// The keys of `stats`, as documented in the README.
const STATS_KEYS: [&str; 15] = [
    "horizon",
    "iterations",
    "certificates",
    "shift_invariant_certificates",
    "mean_certificate_fraction",
    "mean_certificate_size",
    "reachability_cuts",
    "sat_seconds",
    "convex_seconds",
    "final_lp_seconds",
    "total_seconds",
    "lp_solves",
    "boolean_variables",
    "clauses",
    "real_variables",
];

/// The parts of a report that do not depend on the status.
fn check_common(report: &Value, world: &World) {
    let keys: Vec<&str> = report
        .as_object()
        .expect("the answer is a JSON object")
        .keys()
        .map(String::as_str)
        .collect();
    for key in [
        "world",
        "status",
        "reason",
        "horizon",
        "loop_start",
        "dt",
        "robots",
        "cells",
        "stats",
        "warnings",
    ] {
        assert!(keys.contains(&key), "no `{key}` in the answer: {keys:?}");
    }
    assert_eq!(report["world"], world.name.as_str());
    assert_eq!(report["dt"].as_f64(), Some(world.robots[0].dt));
    let stats = report["stats"].as_object().expect("stats is an object");
    for key in STATS_KEYS {
        assert!(
            stats.get(key).is_some_and(Value::is_number),
            "stats.{key} missing or not a number: {stats:?}"
        );
    }
    // The programs by purpose add up to all of them.
    let by_purpose = list(&stats["programs_by_purpose"], "stats.programs_by_purpose");
    let programs: usize = by_purpose
        .iter()
        .map(|p| {
            assert!(p["purpose"].is_string(), "{p}");
            assert!(p["seconds"].as_f64().is_some_and(|s| s >= 0.0), "{p}");
            as_usize(&p["programs"], "programs of a purpose")
        })
        .sum();
    assert_eq!(programs, as_usize(&stats["lp_solves"], "stats.lp_solves"));
    assert_eq!(
        list(&report["warnings"], "warnings").len(),
        world.warnings.len()
    );

    // The cell decomposition.
    let cells = list(&report["cells"], "cells");
    assert_eq!(cells.len(), world.cells.len());
    let region_names: Vec<&str> = world.regions.iter().map(|r| r.name.as_str()).collect();
    for (id, cell) in cells.iter().enumerate() {
        assert_eq!(as_usize(&cell["id"], "cell id"), id);
        let polygon = list(&cell["polygon"], "cell polygon");
        assert!(
            polygon.len() >= 3,
            "cell {id} has {} vertices",
            polygon.len()
        );
        for v in polygon {
            assert_eq!(numbers(v, "a vertex").len(), 2, "cell {id}: vertex {v}");
        }
        for label in strings(&cell["labels"], "cell labels") {
            assert!(
                region_names.contains(&label.as_str()),
                "cell {id}: label {label}"
            );
        }
        let neighbours: Vec<usize> = list(&cell["neighbours"], "neighbours")
            .iter()
            .map(|n| as_usize(n, "a neighbour"))
            .collect();
        assert!(
            neighbours.contains(&id),
            "cell {id} is not its own neighbour"
        );
        for &n in &neighbours {
            assert!(n < cells.len(), "cell {id}: neighbour {n} does not exist");
            let back = list(&cells[n]["neighbours"], "neighbours");
            assert!(
                back.iter().any(|b| b.as_u64() == Some(id as u64)),
                "Adj is not symmetric between cells {id} and {n}"
            );
        }
    }
}

/// Checks a sat answer against the world: sizes, consistency and the
/// independent re-check of the plan it contains.
fn check_sat(report: &Value, world: &World) {
    check_common(report, world);
    assert_eq!(report["status"], "sat");
    assert!(report["reason"].is_null());
    let l = as_usize(&report["horizon"], "horizon");
    assert!(l >= 1);
    // stats.horizon counts Boolean steps, each `dwell` dynamics steps long.
    let dwell = report["stats"]["dwell"].as_u64().map_or(1, |d| d as usize);
    assert_eq!(
        as_usize(&report["stats"]["horizon"], "stats.horizon") * dwell,
        l
    );
    if !report["loop_start"].is_null() {
        let k = as_usize(&report["loop_start"], "loop_start");
        assert!((1..=l).contains(&k), "loop start {k} outside 1..={l}");
    }
    let cells = list(&report["cells"], "cells");
    let robots = list(&report["robots"], "robots");
    assert_eq!(robots.len(), world.robots.len());
    for (robot, rp) in world.robots.iter().zip(robots) {
        let name = &robot.name;
        assert_eq!(rp["name"], name.as_str());
        let states = list(&rp["states"], "states");
        let inputs = list(&rp["inputs"], "inputs");
        let positions = list(&rp["positions"], "positions");
        let cell_ids = list(&rp["cells"], "cells");
        let labels = list(&rp["labels"], "labels");
        assert_eq!(states.len(), l + 1, "{name}: states");
        assert_eq!(inputs.len(), l, "{name}: inputs");
        assert_eq!(positions.len(), l + 1, "{name}: positions");
        assert_eq!(cell_ids.len(), l + 1, "{name}: cells");
        assert_eq!(labels.len(), l + 1, "{name}: labels");
        for u in inputs {
            assert_eq!(
                numbers(u, "an input").len(),
                robot.input_dim(),
                "{name}: {u}"
            );
        }
        for t in 0..=l {
            let x = numbers(&states[t], "a state");
            assert_eq!(x.len(), robot.state_dim(), "{name}: state at {t}");
            if t == 0 {
                for (a, b) in x.iter().zip(robot.x0.iter()) {
                    assert!(
                        (a - b).abs() <= 1e-6,
                        "{name}: x_0 = {x:?}, start {}",
                        robot.x0
                    );
                }
            }
            let p = numbers(&positions[t], "a position");
            assert_eq!(p, robot.position(&x), "{name}: position at {t}");
            let c = as_usize(&cell_ids[t], "a cell id");
            assert!(c < cells.len(), "{name}: cell {c} at {t}");
            assert_eq!(
                strings(&labels[t], "labels"),
                strings(&cells[c]["labels"], "cell labels"),
                "{name}: labels at {t} are not those of its cell {c}"
            );
        }
    }
    // The numbers as printed pass the planner's independent re-check.
    let parsed: PlanReport = serde_json::from_value(report.clone()).expect("the answer parses");
    let plan = parsed.plan().expect("a sat answer holds a plan");
    if let Err(problems) = smcplan::plan::verify(world, &plan) {
        panic!("the printed plan fails the re-check: {problems:?}");
    }
}

#[test]
fn json_of_a_sat_plan_printed_and_written() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let out = dir.path().join("plan.json");
    let world_file = shipped("cross-2.toml");
    let run = smcplan([
        OsStr::new("plan"),
        world_file.as_os_str(),
        OsStr::new("--json"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert_eq!(run.code, Some(0), "stderr: {}", run.stderr);
    let printed: Value = serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("stdout is not one JSON object ({e}): {}", run.stdout));
    let world = World::from_file(&world_file).unwrap_or_else(|e| panic!("{e}"));
    check_sat(&printed, &world);
    let robots = list(&printed["robots"], "robots");
    let names: Vec<&str> = robots.iter().filter_map(|r| r["name"].as_str()).collect();
    assert_eq!(names, ["r1", "r2"]);
    // The file holds exactly what was printed, and nothing else is left behind.
    let written = std::fs::read_to_string(&out).expect("--out wrote the file");
    assert_eq!(written.trim_end(), run.stdout.trim_end());
    assert_eq!(read_json(&out), printed);
    assert_eq!(files_in(dir.path()), ["plan.json"]);
}

#[test]
fn json_of_unsat_is_written_too() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let out = dir.path().join("f.json");
    std::fs::write(&out, "stale").expect("written");
    let world_file = shipped("unsat-walled.toml");
    let run = smcplan([
        OsStr::new("plan"),
        world_file.as_os_str(),
        OsStr::new("--json"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert_eq!(run.code, Some(1), "stderr: {}", run.stderr);
    let printed: Value = serde_json::from_str(&run.stdout).expect("stdout is JSON");
    let world = World::from_file(&world_file).unwrap_or_else(|e| panic!("{e}"));
    check_common(&printed, &world);
    assert_eq!(printed["status"], "unsat");
    assert!(printed["reason"].is_null());
    assert!(printed["loop_start"].is_null());
    assert_eq!(
        as_usize(&printed["horizon"], "horizon"),
        world.planner.max_horizon
    );
    assert!(list(&printed["robots"], "robots").is_empty());
    assert_eq!(read_json(&out), printed, "the stale file was not replaced");
    assert_eq!(files_in(dir.path()), ["f.json"]);
}

#[test]
fn json_of_unknown_when_the_time_runs_out() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let out = dir.path().join("unknown.json");
    let world_file = shipped("fig1-reach-avoid.toml");
    let run = smcplan([
        OsStr::new("plan"),
        world_file.as_os_str(),
        OsStr::new("--timeout"),
        OsStr::new("0.001"),
        OsStr::new("--json"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert_eq!(run.code, Some(1), "stderr: {}", run.stderr);
    let printed: Value = serde_json::from_str(&run.stdout).expect("stdout is JSON");
    let world = World::from_file(&world_file).unwrap_or_else(|e| panic!("{e}"));
    check_common(&printed, &world);
    assert_eq!(printed["status"], "unknown");
    let reason = printed["reason"]
        .as_str()
        .expect("an unknown answer says why");
    assert!(reason.contains("time budget"), "reason: {reason}");
    assert!(list(&printed["robots"], "robots").is_empty());
    assert_eq!(read_json(&out), printed);
}

#[test]
fn human_summary() {
    let run = smcplan([OsStr::new("plan"), shipped("cross-2.toml").as_os_str()]);
    assert_eq!(run.code, Some(0), "stderr: {}", run.stderr);
    let first = run.stdout.lines().next().unwrap_or_default();
    assert!(
        first.starts_with("cross-2: sat, horizon L = "),
        "first line: {first}"
    );
    assert!(first.contains("loop start k = "), "first line: {first}");
    for needle in [
        "SMC iterations",
        "certificates learnt",
        "Boolean variables",
        "real variables",
    ] {
        assert!(
            run.stdout.contains(needle),
            "`{needle}` not in: {}",
            run.stdout
        );
    }
    for robot in ["r1", "r2"] {
        assert!(
            run.stdout
                .lines()
                .any(|line| line.starts_with(&format!("  {robot}: "))),
            "no line for {robot}: {}",
            run.stdout
        );
    }
    assert!(!run.stdout.contains('{'), "the summary is not JSON");
}

#[test]
fn help() {
    let run = smcplan(["--help"]);
    assert_eq!(run.code, Some(0), "stderr: {}", run.stderr);
    for needle in ["plan", "bench", "--help", "--version"] {
        assert!(
            run.stdout.contains(needle),
            "`{needle}` not in: {}",
            run.stdout
        );
    }
    let run = smcplan(["plan", "--help"]);
    assert_eq!(run.code, Some(0), "stderr: {}", run.stderr);
    for needle in [
        "<WORLD>",
        "--json",
        "--out",
        "--timeout",
        "--max-horizon",
        "--integrators",
        "Exit codes",
    ] {
        assert!(
            run.stdout.contains(needle),
            "`{needle}` not in: {}",
            run.stdout
        );
    }
}

// ---------------------------------------------------------------------------
// The README's world example and JSON documentation.

const README: &str = include_str!("../README.md");

/// The README's section headed `## {title}`, up to the next `## ` heading.
fn readme_section(title: &str) -> &'static str {
    let heading = format!("\n## {title}\n");
    let start = README
        .find(&heading)
        .unwrap_or_else(|| panic!("no `## {title}` in the README"))
        + 1;
    let rest = &README[start..];
    let end = rest[3..].find("\n## ").map_or(rest.len(), |e| e + 3);
    &rest[..end]
}

/// The first fenced block of language `lang` in `text`.
fn fenced(text: &'static str, lang: &str) -> &'static str {
    let open = format!("```{lang}\n");
    let start = text
        .find(&open)
        .unwrap_or_else(|| panic!("no ```{lang} block"))
        + open.len();
    let len = text[start..].find("```").expect("the block is closed");
    &text[start..start + len]
}

#[test]
fn readme_world_example_is_a_valid_world() {
    let text = fenced(readme_section("World files"), "toml");
    let world =
        World::from_toml_str(text, "README.md", "example").unwrap_or_else(|e| panic!("{e}"));
    assert!(world.warnings.is_empty(), "{:?}", world.warnings);
    assert_eq!(world.robots.len(), 2);
    assert_eq!(world.robots[1].state_dim(), 4);
}

fn keys(v: &Value) -> Vec<String> {
    let mut k: Vec<String> = v
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"))
        .keys()
        .cloned()
        .collect();
    k.sort();
    k
}

const STRIP: &str = r#"[workspace]
bounds = [0, 3, 0, 1]

[[region]]
name = "a"
box = [0, 1, 0, 1]

[[region]]
name = "b"
box = [1, 2, 0, 1]

[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1
x_max = 1

[mission]
epsilon = 0.2
formula = "F (r1 in b)"
"#;

#[test]
fn readme_documents_every_json_field() {
    let section = readme_section("JSON output");
    let example: Value =
        serde_json::from_str(fenced(section, "json")).expect("the README's example is JSON");
    let _: PlanReport =
        serde_json::from_value(example.clone()).expect("the README's example is a PlanReport");

    // The example is the answer for the world it describes, up to the numbers.
    let dir = tempfile::tempdir().expect("a temporary directory");
    let world = dir.path().join("strip.toml");
    std::fs::write(&world, STRIP).expect("written");
    let run = smcplan([OsStr::new("plan"), world.as_os_str(), OsStr::new("--json")]);
    assert_eq!(run.code, Some(0), "stderr: {}", run.stderr);
    let real: Value = serde_json::from_str(&run.stdout).expect("stdout is JSON");
    for key in ["status", "horizon", "loop_start", "cells"] {
        let (a, b) = (&example[key], &real[key]);
        assert_eq!(
            a, b,
            "`{key}` of the README's example differs from a real answer"
        );
    }
    for key in ["cells", "labels"] {
        assert_eq!(
            example["robots"][0][key], real["robots"][0][key],
            "robots[0].{key}"
        );
    }

    // Same fields as a real answer, and every one of them documented.
    let parts = [
        ("", &example, &real),
        ("robots[].", &example["robots"][0], &real["robots"][0]),
        ("cells[].", &example["cells"][0], &real["cells"][0]),
        ("", &example["stats"], &real["stats"]),
    ];
    for (prefix, ex, re) in parts {
        assert_eq!(
            keys(ex),
            keys(re),
            "the README's example has other `{prefix}` fields than a real answer"
        );
        for key in keys(re) {
            let row = format!("| `{prefix}{key}` |");
            assert!(
                section.contains(&row),
                "the README's JSON section has no row `{row}`"
            );
        }
    }
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::process::Stdio;
    let world = shipped("fig1-visit-1.toml");
    let mut child = common::run::command()
        .arg("plan")
        .arg(&world)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the smcplan binary runs");
    // The reader goes away while the planner is still working (about 1 s).
    drop(child.stdout.take());
    let output = child.wait_with_output().expect("smcplan ends");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!output.status.success());
}
