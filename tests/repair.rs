//! `validate --repair`: on `worlds/corridor-repair.toml` under strong
//! disturbances the plan as given fails `--require 0.9`; repair raises the
//! margin round by round until a plan passes, writes that world, and its
//! trials replay with `smcplan run` and their `run_args` to the same ρ.

mod common;

use common::run::smcplan;

#[test]
fn repair_turns_a_failing_plan_into_a_passing_one() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let repaired = dir.path().join("repaired.toml");
    let run = smcplan([
        "validate",
        "worlds/corridor-repair.toml",
        "--trials",
        "40",
        "--noise",
        "60",
        "--seed",
        "1",
        "--require",
        "0.9",
        "--repair",
        repaired.to_str().expect("a UTF-8 path"),
        "--json",
    ]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    let rounds = v["repair"].as_array().expect("repair rounds");
    assert!(rounds.len() >= 2, "{rounds:?}");
    assert_eq!(
        rounds[0]["passed"], false,
        "the plan as given must fail: {rounds:?}"
    );
    assert!(rounds[0]["rate_low"].as_f64().expect("a rate") < 0.9);
    let last = rounds.last().expect("a round");
    assert_eq!(last["passed"], true, "{rounds:?}");
    assert!(rounds.iter().rev().skip(1).all(|r| r["passed"] == false));
    let margins: Vec<f64> = rounds
        .iter()
        .map(|r| r["margin"].as_f64().expect("δ"))
        .collect();
    assert!(margins.windows(2).all(|w| w[1] > w[0]), "{margins:?}");
    assert_eq!(v["passed"], true);
    assert!(v["summary"]["interval"]["low"].as_f64().expect("low") >= 0.9);
    // The repaired world is a world file with the last round's margin.
    let world = smcplan::World::from_file(&repaired).expect("the repaired world loads");
    assert!((world.planner.margin - margins[margins.len() - 1]).abs() < 1e-12);
    assert_eq!(v["world_file"], repaired.display().to_string());
    // Its lowest-ρ trial replays alone.
    let worst = &v["summary"]["worst"][0];
    let index = worst["index"].as_u64().expect("an index") as usize;
    let record = &v["records"][index];
    let mut args: Vec<String> = vec!["run".into()];
    args.extend(
        record["run_args"]
            .as_array()
            .expect("run_args")
            .iter()
            .map(|a| a.as_str().expect("a string").to_string()),
    );
    let log = dir.path().join("replay.mcap");
    args.extend(["--json".into(), "--log".into(), log.display().to_string()]);
    let replay = smcplan(&args);
    let r: serde_json::Value = serde_json::from_str(&replay.stdout).expect("run --json");
    let rho = r["robustness"]["value"]
        .as_f64()
        .or_else(|| r["robustness"].as_f64())
        .expect("ρ");
    assert!((rho - worst["robustness"].as_f64().expect("ρ")).abs() < 1e-9);
}
