//! `smcplan validate`: the campaign's answer (summary and records), that the
//! lowest-ρ trial replays alone with `smcplan run` and its `run_args` to the
//! same ρ (and `check` of its log too), that `--jobs` does not change the
//! answer, `--keep-worst`, `--require` and bad input.

mod common;

use common::run::{smcplan, Run};
use common::worlds::shipped;
use serde_json::Value;
use std::path::Path;

fn json(run: &Run) -> Value {
    serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}\n{}", run.stdout, run.stderr))
}

fn rho(v: &Value) -> f64 {
    v["robustness"].as_f64().expect("a robustness")
}

#[test]
fn a_campaign_records_every_trial_and_its_worst_replays_alone() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let (out, plot) = (dir.path().join("v.json"), dir.path().join("rho.svg"));
    let trials = 6;
    let run = smcplan([
        "validate",
        "worlds/cross-4.toml",
        "--trials",
        &trials.to_string(),
        "--noise",
        "0.5",
        "--mass-error",
        "0.2",
        "--seed",
        "1",
        "--json",
        "--out",
        out.to_str().expect("a UTF-8 path"),
        "--plot",
        plot.to_str().expect("a UTF-8 path"),
    ]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let answer = json(&run);
    let written: Value =
        serde_json::from_slice(&std::fs::read(&out).expect("--out is written")).expect("JSON");
    assert_eq!(written, answer, "--out holds what --json prints");
    let records = answer["records"].as_array().expect("records");
    assert_eq!(records.len(), trials);
    for (i, r) in records.iter().enumerate() {
        assert_eq!(r["index"], i);
        assert_eq!(r["seed"], 1 + i);
        assert_eq!(r["draws"].as_array().expect("draws").len(), 4);
        let mass = r["draws"][0]["mass"].as_f64().expect("a mass");
        assert!((0.8..=1.2).contains(&mass) && mass != 1.0, "{mass}");
        assert_eq!(r["satisfied"].as_bool(), Some(rho(r) > 0.0), "{r}");
        assert_eq!(r["first_violation"].is_null(), rho(r) > 0.0, "{r}");
    }
    let summary = &answer["summary"];
    let satisfied = records.iter().filter(|r| rho(r) > 0.0).count();
    assert_eq!(summary["trials"], trials);
    assert_eq!(summary["satisfied"], satisfied);
    assert_eq!(summary["interval"]["method"], "wilson");
    let min = records.iter().map(rho).fold(f64::INFINITY, f64::min);
    assert_eq!(summary["robustness"]["min"].as_f64(), Some(min));
    let worst = &records[summary["worst"][0]["index"].as_u64().expect("an index") as usize];
    assert_eq!(rho(worst), min);
    let svg = std::fs::read_to_string(&plot).expect("--plot is written");
    roxmltree::Document::parse(&svg).expect("the figure is SVG");
    assert!(svg.contains("ρ = 0"), "the threshold is marked");

    // The worst trial alone: `smcplan run` with its arguments, and its log.
    let mut args: Vec<String> = vec!["run".into()];
    args.extend(
        worst["run_args"]
            .as_array()
            .expect("run_args")
            .iter()
            .map(|a| a.as_str().expect("a string").to_string()),
    );
    assert_eq!(args[1], "worlds/cross-4.toml", "the world path first");
    let log = dir.path().join("worst.mcap");
    args.extend(["--json".into(), "--log".into(), log.display().to_string()]);
    let replay = smcplan(&args);
    let replayed = json(&replay);
    assert!(
        (rho(&replayed) - min).abs() <= 1e-9,
        "{} vs {min}",
        rho(&replayed)
    );
    assert_eq!(replayed["satisfied"], worst["satisfied"]);
    let check = smcplan(["check", log.to_str().expect("a UTF-8 path"), "--json"]);
    assert!((rho(&json(&check)) - min).abs() <= 1e-9);
}

#[test]
fn jobs_do_not_change_the_answer_and_the_worst_logs_are_kept() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let plan = dir.path().join("plan.json");
    let planned = smcplan([
        "plan",
        shipped("cross-2.toml").to_str().expect("a UTF-8 path"),
        "--out",
        plan.to_str().expect("a UTF-8 path"),
    ]);
    assert_eq!(planned.code, Some(0), "{}", planned.stderr);
    let campaign = |jobs: &str, extra: &[&str]| {
        let mut args = vec![
            "validate",
            "worlds/cross-2.toml",
            "--plan",
            plan.to_str().expect("a UTF-8 path"),
            "--trials",
            "5",
            "--seed",
            "7",
            "--gain-error",
            "0.3",
            "--sensor-noise",
            "0.02",
            "--delay",
            "3",
            "--start-error",
            "0.1",
            "--jobs",
            jobs,
            "--json",
        ];
        args.extend_from_slice(extra);
        smcplan(&args)
    };
    let one = campaign("1", &[]);
    let keep = dir.path().join("kept");
    std::fs::create_dir(&keep).expect("a folder");
    let two = campaign(
        "2",
        &[
            "--keep-worst",
            "1",
            "--keep-dir",
            keep.to_str().expect("a UTF-8 path"),
        ],
    );
    assert_eq!(one.code, Some(0), "{}", one.stderr);
    assert_eq!(two.code, Some(0), "{}", two.stderr);
    let (a, mut b) = (json(&one), json(&two));
    let kept = b["kept_logs"].as_array().expect("kept logs").clone();
    assert_eq!(kept.len(), 1);
    // `--keep-worst` is a setting of the campaign, and the checksum covers it.
    b["kept_logs"] = a["kept_logs"].clone();
    b["campaign"]["keep_worst"] = a["campaign"]["keep_worst"].clone();
    b["crc32"] = a["crc32"].clone();
    assert_eq!(a, b, "the same campaign on 1 and 2 threads");
    // The start offsets keep within ±0.1 m and differ between trials.
    let offsets: Vec<f64> = a["records"]
        .as_array()
        .expect("records")
        .iter()
        .map(|r| {
            r["draws"][0]["start_offset"][0]
                .as_f64()
                .expect("an offset")
        })
        .collect();
    assert!(offsets.iter().all(|d| d.abs() <= 0.1) && offsets[0] != offsets[1]);
    // The replay arguments name the plan file.
    let args = a["records"][0]["run_args"].as_array().expect("run_args");
    assert_eq!(args[1], "--plan");
    // The kept log is the worst trial's, and `check` agrees with it.
    let log = kept[0]["log"].as_str().expect("a path");
    assert!(Path::new(log).starts_with(&keep));
    let check = smcplan(["check", log, "--json"]);
    let worst = &a["summary"]["worst"][0];
    assert!((rho(&json(&check)) - worst["robustness"].as_f64().expect("ρ")).abs() <= 1e-9);
    assert_eq!(kept[0]["index"], worst["index"]);
}

#[test]
fn require_gates_on_the_lower_bound_and_bad_input_is_refused() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let plan = dir.path().join("plan.json");
    let world = "tests/worlds/expect/reach-strip.toml";
    assert_eq!(
        smcplan(["plan", world, "--out", plan.to_str().expect("a UTF-8 path")]).code,
        Some(0)
    );
    let with = |extra: &[&str]| {
        let mut args = vec![
            "validate",
            world,
            "--plan",
            plan.to_str().expect("a UTF-8 path"),
        ];
        args.extend_from_slice(extra);
        smcplan(&args)
    };
    // 3 of 3: Wilson's lower bound is 3 / (3 + z²) ≈ 0.44.
    let met = with(&["--trials", "3", "--require", "0.4"]);
    assert_eq!(met.code, Some(0), "{}{}", met.stdout, met.stderr);
    assert!(
        met.stdout.contains("3 of 3 trials satisfied"),
        "{}",
        met.stdout
    );
    assert_eq!(with(&["--trials", "3", "--require", "0.5"]).code, Some(1));
    for bad in [
        &["--require", "1.5"][..],
        &["--trials", "0"],
        &["--mass-error", "1.5"],
        &["--plot", "rho.txt"],
        &["--jobs", "0"],
        &["--delay", "20000"],
    ] {
        let r = with(bad);
        assert_eq!(r.code, Some(2), "{bad:?}: {}", r.stderr);
        assert!(r.stderr.starts_with("error: "), "{bad:?}: {}", r.stderr);
    }
}

#[test]
fn falsification_finds_a_lower_rho_than_random_trials_with_the_same_budget() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let plan = dir.path().join("plan.json");
    let planned = smcplan([
        "plan",
        "worlds/cross-2.toml",
        "--out",
        plan.to_str().expect("a UTF-8 path"),
    ]);
    assert_eq!(planned.code, Some(0), "{}", planned.stderr);
    let campaign = |extra: &[&str]| {
        let mut args = vec![
            "validate",
            "worlds/cross-2.toml",
            "--plan",
            plan.to_str().expect("a UTF-8 path"),
            "--trials",
            "40",
            "--seed",
            "1",
            "--gain-error",
            "0.1",
            "--keep-dir",
            dir.path().to_str().expect("a UTF-8 path"),
            "--json",
        ];
        args.extend_from_slice(extra);
        let run = smcplan(&args);
        assert_eq!(run.code, Some(0), "{}", run.stderr);
        json(&run)
    };
    let random = campaign(&[]);
    assert_eq!(
        random["summary"]["satisfied"], 40,
        "the plan passes 40 random trials"
    );
    let random_min = random["summary"]["robustness"]["min"].as_f64().expect("ρ");
    let search = campaign(&["--falsify"]);
    let lowest = &search["falsification"]["lowest"];
    assert_eq!(search["records"].as_array().expect("records").len(), 40);
    assert!(
        rho(lowest) < random_min,
        "falsification {} vs random {random_min}",
        rho(lowest)
    );
    // The lowest evaluation replays alone with its --draws, to the same ρ.
    let mut args: Vec<String> = vec!["run".into()];
    args.extend(
        lowest["run_args"]
            .as_array()
            .expect("run_args")
            .iter()
            .map(|a| a.as_str().expect("a string").to_string()),
    );
    assert!(args.iter().any(|a| a == "--draws"));
    let log = dir.path().join("lowest.mcap");
    args.extend(["--json".into(), "--log".into(), log.display().to_string()]);
    let replay = smcplan(&args);
    assert!(
        (rho(&json(&replay)) - rho(lowest)).abs() <= 1e-9,
        "{}",
        replay.stderr
    );
    // Its log was kept.
    let kept = search["kept_logs"].as_array().expect("kept logs");
    assert_eq!(kept[0]["index"], lowest["index"]);
}
