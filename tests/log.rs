//! Run logs: what `smcplan run` writes (read back with the `mcap` crate),
//! and `smcplan check` on good, altered, damaged and foreign files.

mod common;
use common::run::smcplan_in;
use common::worlds::{corner_plan, corner_setup, Corner, Setup};
use smcplan::log::{Log, PLAN_ATTACHMENT, RUN_METADATA, VERDICT_METADATA, WORLD_ATTACHMENT};
use smcplan::sim::Frame;
use smcplan::{Plan, World};
use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The corner world with a second robot that must keep out of the goal.
fn corner() -> String {
    Corner {
        home: false,
        r2: true,
        mission: r#"formula = "F (r1 in goal) & G !(r2 in goal)""#,
    }
    .text()
}

fn setup() -> Setup {
    corner_setup(&corner())
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn run_and_check_agree_and_the_file_has_what_the_run_wrote() {
    let s = setup();
    let (out, log) = s.run_logged("safe.mcap", &[]);
    let stdout = &out.stdout;
    assert_eq!(out.code, Some(0), "{stdout}{}", out.stderr);
    assert!(stdout.contains("SATISFIED"), "{stdout}");
    assert!(
        stdout.contains(&format!("log: {}", log.display())),
        "{stdout}"
    );
    let check = smcplan_in(["check", log.to_str().expect("utf-8")], s.dir.path());
    let check_out = &check.stdout;
    assert_eq!(check.code, Some(0), "{check_out}{}", check.stderr);
    assert!(
        check_out.contains("the same verdict as recorded"),
        "{check_out}"
    );
    // The verdict lines are the same.
    let verdict_lines = |t: &str| {
        t.lines()
            .take_while(|l| !l.starts_with("  simulated") && !l.starts_with("  (the same"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(verdict_lines(stdout), verdict_lines(check_out));

    // Read it with the mcap crate alone.
    let bytes = std::fs::read(&log).expect("the log");
    let summary = mcap::Summary::read(&bytes)
        .expect("a valid MCAP")
        .expect("with a summary");
    // The robot state channels (the scene and plot channels are checked in tests/scene.rs).
    let mut topics = BTreeMap::new();
    for ch in summary.channels.values() {
        if !ch.topic.ends_with("/state") {
            continue;
        }
        let schema = ch.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(schema.name, "smcplan.RobotState");
        assert_eq!(ch.message_encoding, "json");
        let parsed: serde_json::Value =
            serde_json::from_slice(&schema.data).expect("the schema is JSON");
        assert_eq!(parsed["type"], "object");
        topics.insert(ch.topic.clone(), ch.id);
    }
    assert_eq!(
        topics.keys().cloned().collect::<Vec<_>>(),
        vec![
            "/robots/r1/state".to_string(),
            "/robots/r2/state".to_string()
        ]
    );
    // 4 plan steps of 0.5 s plus the loop once more, 50 physics steps each, and the initial frame.
    let frames = 5 * 50 + 1;
    let stats = summary.stats.as_ref().expect("statistics");
    for id in topics.values() {
        assert_eq!(stats.channel_message_counts[id], frames as u64);
    }
    assert_eq!(
        stats.message_end_time, 2_500_000_000,
        "log time is simulation time"
    );
    let names: BTreeSet<_> = summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.clone())
        .collect();
    assert_eq!(
        names,
        BTreeSet::from([WORLD_ATTACHMENT.to_string(), PLAN_ATTACHMENT.to_string()])
    );
    let world_index = summary
        .attachment_indexes
        .iter()
        .find(|a| a.name == WORLD_ATTACHMENT)
        .expect("world attachment");
    let world = mcap::read::attachment(&bytes, world_index).expect("attachment reads");
    assert_eq!(text(&world.data), corner());
    let meta: BTreeSet<_> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.clone())
        .collect();
    assert_eq!(
        meta,
        BTreeSet::from([RUN_METADATA.to_string(), VERDICT_METADATA.to_string()])
    );
    // Messages carry the frames, in time order per robot.
    let mut last = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("messages") {
        let m = m.expect("a message");
        if !m.channel.topic.ends_with("/state") {
            continue;
        }
        let frame: Frame = serde_json::from_slice(&m.data).expect("a frame");
        assert_eq!(m.log_time, (frame.t * 1e9).round() as u64);
        let prev = last.insert(m.channel.topic.clone(), m.log_time);
        assert!(prev.is_none_or(|p| p < m.log_time));
    }
    // No temporary file is left beside the log.
    let leftovers: Vec<_> = std::fs::read_dir(s.dir.path())
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".part"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn run_writes_under_logs_by_default_and_json_names_the_file() {
    let s = setup();
    let out = smcplan_in(
        [
            "run",
            s.world.to_str().expect("utf-8"),
            "--plan",
            s.plan.to_str().expect("utf-8"),
            "--json",
        ],
        s.dir.path(),
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).expect("one JSON object");
    assert_eq!(v["satisfied"], true);
    let log = v["log"].as_str().expect("the log's path");
    assert!(
        log.starts_with("logs/corner-") && log.ends_with(".mcap"),
        "{log}"
    );
    assert!(s.dir.path().join(log).is_file());
    assert_eq!(v["verdict"]["world"], "corner");
}

#[test]
fn noise_is_reported_and_the_log_agrees() {
    let s = setup();
    let (out, log) = s.run_logged("noisy.mcap", &["--noise", "1000", "--seed", "3"]);
    let stdout = &out.stdout;
    assert_eq!(out.code, Some(1), "{stdout}{}", out.stderr);
    assert!(stdout.contains("VIOLATED"), "{stdout}");
    let check = smcplan_in(["check", log.to_str().expect("utf-8")], s.dir.path());
    assert_eq!(check.code, Some(1));
    assert!(check.stdout.contains("the same verdict as recorded"));
}

/// Rewrites a log with the mcap crate: `keep_attachment` filters the
/// attachments, `alter` may change each robot state message; the other
/// channels are copied as they are.
fn rewrite(
    from: &Path,
    to: &Path,
    keep_attachment: &dyn Fn(&str) -> bool,
    alter: &dyn Fn(&str, &mut Frame),
) {
    let bytes = std::fs::read(from).expect("the log");
    let summary = mcap::Summary::read(&bytes)
        .expect("valid")
        .expect("summary");
    let file = std::fs::File::create(to).expect("create");
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .create(std::io::BufWriter::new(file))
        .expect("writer");
    for index in &summary.attachment_indexes {
        let a = mcap::read::attachment(&bytes, index).expect("attachment");
        if keep_attachment(&a.name) {
            w.attach(&a).expect("attach");
        }
    }
    for index in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, index).expect("metadata");
        w.write_metadata(&m).expect("metadata");
    }
    for m in mcap::MessageStream::new(&bytes).expect("messages") {
        let m = m.expect("message");
        if !m.channel.topic.ends_with("/state") {
            w.write(&m).expect("write");
            continue;
        }
        let mut frame: Frame = serde_json::from_slice(&m.data).expect("frame");
        alter(&m.channel.topic, &mut frame);
        let data = serde_json::to_vec(&frame).expect("json");
        w.write(&mcap::Message {
            data: Cow::Owned(data),
            ..m
        })
        .expect("write");
    }
    w.finish().expect("finish");
}

#[test]
fn check_rejects_a_log_whose_states_were_altered() {
    let s = setup();
    let (out, log) = s.run_logged("safe.mcap", &[]);
    assert_eq!(out.code, Some(0));
    // Keep r1 out of the goal after t = 1 s: 0.5 m further south.
    let altered = s.dir.path().join("altered.mcap");
    rewrite(&log, &altered, &|_| true, &|topic, frame| {
        if topic == "/robots/r1/state" && frame.t > 1.0 {
            frame.state[1] -= 0.5;
        }
    });
    let check = smcplan_in(["check", altered.to_str().expect("utf-8")], s.dir.path());
    let stdout = &check.stdout;
    assert_eq!(check.code, Some(1), "{stdout}{}", check.stderr);
    assert!(stdout.contains("`F (r1 in goal)`, fails"), "{stdout}");
    assert!(
        stdout.contains("the log recorded a different verdict (satisfied)"),
        "{stdout}"
    );
    // The library says the same.
    let v = Log::open(&altered)
        .expect("complete")
        .verdict()
        .expect("verdict");
    assert!(!v.satisfied() && !v.mission_holds);
    assert_eq!(v.failed_conjunct().map(|c| c.index), Some(1));
}

#[test]
fn check_refuses_what_is_not_a_complete_run_log() {
    let s = setup();
    let (out, log) = s.run_logged("safe.mcap", &[]);
    assert_eq!(out.code, Some(0));
    let dir = s.dir.path();
    let bytes = std::fs::read(&log).expect("the log");

    let garbage = dir.join("garbage.mcap");
    std::fs::write(&garbage, b"this is not an MCAP file at all\n").expect("write");
    let truncated = dir.join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).expect("write");
    let cut_end = dir.join("cut-end.mcap");
    std::fs::write(&cut_end, &bytes[..bytes.len() - 3]).expect("write");
    let no_world = dir.join("no-world.mcap");
    rewrite(
        &log,
        &no_world,
        &|name| name != WORLD_ATTACHMENT,
        &|_, _| {},
    );
    let no_plan = dir.join("no-plan.mcap");
    rewrite(&log, &no_plan, &|name| name != PLAN_ATTACHMENT, &|_, _| {});
    let missing = dir.join("missing.mcap");

    for (file, expected) in [
        (&garbage, "not an MCAP file"),
        (&truncated, "truncated"),
        (&cut_end, "truncated"),
        (&no_world, "no embedded world"),
        (&no_plan, "no embedded plan"),
        (&missing, "missing.mcap"),
    ] {
        let check = smcplan_in(["check", file.to_str().expect("utf-8")], dir);
        let stderr = &check.stderr;
        assert_eq!(check.code, Some(2), "{}: {stderr}", file.display());
        assert!(stderr.contains(expected), "{}: {stderr}", file.display());
        assert!(check.stdout.is_empty());
    }
}

#[test]
fn run_refuses_a_plan_of_another_world_and_writes_nothing() {
    let s = setup();
    let world = World::from_file(&s.world).expect("world");
    let good = corner_plan(&world);
    let dir = s.dir.path();
    let mut cases: Vec<(&str, Plan, &str)> = vec![];
    let mut one_robot = good.clone();
    one_robot.robots.pop();
    cases.push((
        "one-robot.json",
        one_robot,
        "the plan has 1 robots, the world 2",
    ));
    let mut renamed = good.clone();
    renamed.robots[1].name = "r7".into();
    cases.push(("renamed.json", renamed, "`r7`"));
    let mut wider = good.clone();
    for x in &mut wider.robots[0].states {
        x.push(0.0);
    }
    cases.push(("wider.json", wider, "2 states"));
    let mut off = good.clone();
    off.robots[0].inputs[0][0] += 0.1;
    cases.push(("off.json", off, "fails the independent re-check"));
    for (name, plan, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, serde_json::to_string(&plan).expect("json")).expect("write");
        let log = dir.join(format!("{name}.mcap"));
        let out = smcplan_in(
            [
                "run",
                s.world.to_str().expect("utf-8"),
                "--plan",
                path.to_str().expect("utf-8"),
                "--log",
                log.to_str().expect("utf-8"),
            ],
            dir,
        );
        let stderr = &out.stderr;
        assert_eq!(out.code, Some(2), "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        assert!(!log.exists(), "{name}: a log was written");
    }
    assert!(!dir.join("logs").exists(), "nothing under logs/");
}

#[test]
fn run_takes_the_json_of_plan_out() {
    let s = setup();
    let dir = s.dir.path();
    let report = dir.join("report.json");
    let world = s.world.to_str().expect("utf-8");
    let planned = smcplan_in(
        ["plan", world, "--out", report.to_str().expect("utf-8")],
        dir,
    );
    assert_eq!(planned.code, Some(0), "{}", planned.stderr);
    let log = dir.join("planned.mcap");
    let out = smcplan_in(
        [
            "run",
            world,
            "--plan",
            report.to_str().expect("utf-8"),
            "--log",
            log.to_str().expect("utf-8"),
        ],
        dir,
    );
    let code = out.code;
    assert!(code == Some(0) || code == Some(1), "{}", out.stderr);
    let check = smcplan_in(["check", log.to_str().expect("utf-8")], dir);
    assert_eq!(check.code, code);
    assert!(check.stdout.contains("the same verdict as recorded"));
}
