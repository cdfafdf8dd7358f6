//! `smcplan bench` on its two smallest rows: the shape of its JSON lines and
//! the re-check of their plans. Not a timed test: no figure is compared with
//! a time.
//!
//! The rows run at `--dwell 4`, a coarser encoding than the paper's, so that
//! they stay well inside the `--timeout 20` given here even in a debug build;
//! the code path (generation, planning, re-check, output) is the same.

mod common;

use common::run::smcplan;
use common::worlds::shipped;
use serde_json::Value;

/// Every field of a row, as documented in docs/benchmarks.md ("Columns").
const FIELDS: [&str; 30] = [
    "instance",
    "table",
    "status",
    "recheck",
    "message",
    "horizon",
    "loop_start",
    "dwell",
    "loop",
    "orders",
    "runs",
    "total_seconds",
    "run_seconds",
    "sat_seconds",
    "convex_seconds",
    "final_lp_seconds",
    "ratio_total_final_lp",
    "iterations",
    "certificates",
    "shift_invariant_certificates",
    "mean_certificate_size",
    "mean_certificate_fraction",
    "reachability_cuts",
    "lp_solves",
    "boolean_variables",
    "clauses",
    "real_variables",
    "paper_seconds",
    "paper_timeout",
    "speedup_vs_paper",
];

#[test]
fn the_benchmarks_page_documents_every_field() {
    let page = include_str!("../docs/benchmarks.md");
    let start = page.find("## Columns").expect("a Columns section");
    let end = page[start + 3..]
        .find("\n## ")
        .map_or(page.len(), |e| start + 3 + e);
    let section = &page[start..end];
    for field in FIELDS {
        assert!(
            section.contains(&format!("`{field}`")),
            "docs/benchmarks.md's Columns do not name `{field}`"
        );
    }
}

/// Runs `smcplan bench ARGS --timeout 20 --repeat 1 --dwell 4 --json` and
/// returns its rows (stdout) and its stderr, which holds the summaries.
fn bench(args: &[&str]) -> (Vec<Value>, String) {
    let mut all = vec!["bench"];
    all.extend_from_slice(args);
    all.extend(["--timeout", "20", "--repeat", "1", "--dwell", "4", "--json"]);
    let run = smcplan(all);
    let (stdout, stderr) = (&run.stdout, &run.stderr);
    assert_eq!(
        run.code,
        Some(0),
        "bench {args:?} failed\nstdout:\n{stdout}\nstderr:\n{stderr}"
    );
    let rows = stdout
        .lines()
        .map(|line| {
            serde_json::from_str(line).unwrap_or_else(|e| panic!("not a JSON line ({e}): {line}"))
        })
        .collect();
    (rows, stderr.clone())
}

/// The one row of `args`, checked field by field.
fn check_single_row(args: &[&str], instance: &str, table: u64) {
    let (rows, stderr) = bench(args);
    assert_eq!(rows.len(), 1, "one row for {args:?}: {rows:?}");
    let summary = format!("table {table}: ");
    assert!(
        stderr.lines().any(|l| l.starts_with(&summary)
            && l.contains("/1 rows solved within 60 s")
            && l.contains("/1 rows at least 10x faster than the paper's time")),
        "the table's summary is on stderr: {stderr}"
    );
    let row = &rows[0];
    let object = row.as_object().expect("a row is a JSON object");
    for field in FIELDS {
        assert!(object.contains_key(field), "field `{field}` missing: {row}");
    }
    assert_eq!(object.len(), FIELDS.len(), "undocumented fields: {row}");
    assert_eq!(row["instance"], instance);
    assert_eq!(row["table"], table);
    assert_eq!(row["status"], "sat", "{row}");
    assert_eq!(row["recheck"], true, "the plan passed the re-check: {row}");
    assert!(row["message"].is_null(), "{row}");
    assert!(row["horizon"].as_u64().is_some_and(|l| l > 0), "{row}");
    assert_eq!(row["dwell"], 4);
    assert_eq!(row["loop"], "any");
    assert_eq!(row["orders"], 1);
    assert_eq!(row["runs"], 1);
    assert_eq!(row["run_seconds"].as_array().map(Vec::len), Some(1));
    for number in [
        "total_seconds",
        "sat_seconds",
        "convex_seconds",
        "final_lp_seconds",
        "ratio_total_final_lp",
        "mean_certificate_size",
        "mean_certificate_fraction",
        "paper_seconds",
        "speedup_vs_paper",
    ] {
        assert!(row[number].is_number(), "`{number}` is a number: {row}");
    }
    for count in [
        "iterations",
        "certificates",
        "boolean_variables",
        "real_variables",
    ] {
        assert!(
            row[count].as_u64().is_some_and(|n| n > 0),
            "`{count}` > 0: {row}"
        );
    }
    let fraction = row["mean_certificate_fraction"].as_f64().unwrap_or(-1.0);
    assert!((0.0..=1.0).contains(&fraction), "{row}");
    assert_eq!(row["paper_timeout"], false);
}

#[test]
fn table1_smallest_row() {
    check_single_row(
        &["--table", "1", "--filter", "k=2"],
        "table1/fig1-reach-avoid/k=2",
        1,
    );
}

/// Also writes the row as CSV: a header of the documented fields and one line.
#[test]
fn table3_smallest_cross_row() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let csv = dir.path().join("rows.csv");
    let csv_arg = csv.to_str().expect("a UTF-8 temporary path");
    check_single_row(
        &[
            "--table",
            "3",
            "--filter",
            "cross/N=2/k=2",
            "--csv",
            csv_arg,
        ],
        "table3/cross/N=2/k=2",
        3,
    );
    let text = std::fs::read_to_string(&csv).expect("the CSV file was written");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert_eq!(lines[0], FIELDS.join(","));
    assert!(
        lines[1].starts_with("table3/cross/N=2/k=2,3,sat,true,"),
        "{text}"
    );
    assert_eq!(lines[1].split(',').count(), FIELDS.len(), "{text}");
    let leftovers = std::fs::read_dir(dir.path()).map_or(0, |d| d.count());
    assert_eq!(leftovers, 1, "no temporary file is left beside the CSV");
}

/// `--orders 3`: the row is the median of three runs, one per robot order,
/// each re-checked.
#[test]
fn robot_orders_are_runs_of_one_row() {
    let (rows, _) = bench(&["--table", "3", "--filter", "cross/N=2/k=2", "--orders", "3"]);
    assert_eq!(rows.len(), 1, "{rows:?}");
    let row = &rows[0];
    assert_eq!(row["status"], "sat", "{row}");
    assert_eq!(row["recheck"], true, "{row}");
    assert_eq!(row["orders"], 3);
    assert_eq!(row["runs"], 3);
    assert_eq!(row["run_seconds"].as_array().map(Vec::len), Some(3));
}

#[test]
fn list_names_every_row_of_the_three_tables() {
    let run = smcplan(["bench", "--list"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let stdout = &run.stdout;
    let names: Vec<&str> = stdout.lines().collect();
    let count = |prefix: &str| names.iter().filter(|n| n.starts_with(prefix)).count();
    assert_eq!(
        (count("table1/"), count("table2/"), count("table3/")),
        (9, 9, 23)
    );
    assert!(names.contains(&"table3/fig1-team/N=8/k=2"));
}

#[test]
fn no_matching_instance_is_bad_input() {
    let run = smcplan(["bench", "--filter", "no-such-instance"]);
    assert_eq!(run.code, Some(2));
}

/// Runs `smcplan bench --sim --repeat 1 --json WORLD`: its rows and stderr.
fn bench_sim(world: &str) -> (Vec<Value>, String) {
    let run = smcplan(["bench", "--sim", "--repeat", "1", "--json", world]);
    let (stdout, stderr) = (&run.stdout, &run.stderr);
    assert_eq!(run.code, Some(0), "stdout:\n{stdout}\nstderr:\n{stderr}");
    let rows = stdout
        .lines()
        .map(|line| serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}")))
        .collect();
    (rows, stderr.clone())
}

#[test]
fn sim_rows_time_execution_and_logging() {
    let world = shipped("fig1-visit-1.toml");
    let world = world.to_str().expect("a UTF-8 path");
    let (rows, stderr) = bench_sim(world);
    assert_eq!(rows.len(), 1, "one row per world; stderr: {stderr}");
    let row = &rows[0];
    assert_eq!(row["world"], "fig1-visit-1");
    assert_eq!(row["robots"], 1);
    let number = |key: &str| {
        row[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} is a number in {row}"))
    };
    assert_eq!(number("physics_rate_hz"), 100.0);
    // The plan of fig1-visit-1 is 14 samples of 0.5 s (its prefix, then one loop).
    assert!(number("simulated_seconds") >= 7.0, "{row}");
    for key in ["execute_seconds", "write_seconds", "log_megabytes"] {
        assert!(number(key) > 0.0, "{key} in {row}");
    }
    let ratio = number("simulated_seconds") / number("execute_seconds");
    assert!(
        (number("times_real_time") / ratio - 1.0).abs() < 1e-9,
        "{row}"
    );
    let rate = number("log_megabytes") / number("write_seconds");
    assert!(
        (number("write_megabytes_per_second") / rate - 1.0).abs() < 1e-9,
        "{row}"
    );
}

#[test]
fn sim_of_an_unsat_world_skips_it() {
    let world = shipped("unsat-walled.toml");
    let world = world.to_str().expect("a UTF-8 path");
    let (rows, stderr) = bench_sim(world);
    assert!(rows.is_empty());
    assert!(
        stderr.contains("unsat-walled: skipped: no plan (unsat)"),
        "{stderr}"
    );
}

/// `--random`: a fixed seed's missions, every one answered (sat and
/// re-checked, or unsat), the summary counting them, and `--emit` writing
/// world files that `plan` reruns to the same answer.
#[test]
fn random_missions_are_answered_and_emitted() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let emit = dir.path().to_str().expect("a UTF-8 temporary path");
    let run = smcplan([
        "bench",
        "--random",
        "6",
        "--seed",
        "7",
        "--depth",
        "2",
        "--timeout",
        "60",
        "--json",
        "--emit",
        emit,
    ]);
    assert_eq!(run.code, Some(0), "{}\n{}", run.stdout, run.stderr);
    let rows: Vec<Value> = run
        .stdout
        .lines()
        .map(|line| serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}")))
        .collect();
    assert_eq!(rows.len(), 6, "{}", run.stdout);
    let (mut sat, mut unsat) = (0, 0);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row["instance"], format!("random/s=7/{i}"));
        assert!(row["table"].is_null(), "{row}");
        match row["status"].as_str() {
            Some("sat") => {
                assert_eq!(row["recheck"], true, "{row}");
                sat += 1;
            }
            Some("unsat") => unsat += 1,
            _ => panic!("not answered: {row}"),
        }
        let world = dir.path().join(format!("random-s7-{i}.toml"));
        let plan = smcplan([
            "plan".as_ref(),
            world.as_os_str(),
            "--json".as_ref(),
            "--timeout".as_ref(),
            "20".as_ref(),
        ]);
        let answer: Value = serde_json::from_str(&plan.stdout)
            .unwrap_or_else(|e| panic!("{e}: {}\n{}", plan.stdout, plan.stderr));
        assert_eq!(answer["status"], row["status"], "{}", world.display());
        assert_eq!(answer["horizon"], row["horizon"], "{}", world.display());
    }
    let line = run
        .stderr
        .lines()
        .find(|l| l.starts_with("random: "))
        .unwrap_or_else(|| panic!("no summary: {}", run.stderr));
    assert!(
        line.starts_with("random: 6/6 answered within 60 s; median ")
            && line.ends_with(&format!("; {sat} sat, {unsat} unsat, 0 unknown, 0 failed")),
        "{line}"
    );
    assert!(sat > 0 && unsat > 0, "seed 7 draws both answers: {line}");
}
