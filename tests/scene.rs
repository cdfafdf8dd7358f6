//! The Foxglove scene of a run log: every message of every channel decoded
//! (protobuf with the foxglove crate's types, JSON validated against the
//! channel's JSON Schema), the channels as the tables of the README and docs/logs.md and
//! `smcplan::log::TOPICS` say, and a log cut at half its length still
//! yielding its completed chunks.

mod common;
use common::run::smcplan_in;
use common::worlds::{corner_setup, Corner, Setup};
use foxglove::schemas::{log::Level, FrameTransform, Log as FoxLog, SceneUpdate};
use prost::Message as _;
use smcplan::log::display_stride;
use smcplan::log::writer::{ChannelSpec, LogWriter, Sink, CHUNK_SECONDS};
use smcplan::log::{Log, TopicDoc, TOPICS};
use smcplan::World;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The corner world with a second robot and a proposition over a second
/// region, `home`.
fn setup() -> Setup {
    corner_setup(
        &Corner {
            home: true,
            r2: true,
            mission: r#"formula = "F (r1 in goal) & G !(r2 in goal) & G (someone_home | !someone_home)"

[mission.propositions]
someone_home = "r1 in home | r2 in home""#,
        }
        .text(),
    )
}

/// `run --plan … --log NAME EXTRA…` in the setup's folder, which must end
/// with a verdict (exit code 0 or 1); the log's path.
fn run_logged(s: &Setup, name: &str, extra: &[&str]) -> PathBuf {
    let (out, log) = s.run_logged(name, extra);
    assert!(matches!(out.code, Some(0 | 1)), "{}", out.stderr);
    log
}

/// The channel table of a page: its rows that start with a topic.
fn channel_table(page: &str) -> Vec<TopicDoc> {
    let cell = |s: &str| s.trim().trim_matches('`').to_string();
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    page.lines()
        .filter(|l| l.starts_with("| `/"))
        .map(|l| {
            let cells: Vec<String> = l.trim_matches('|').split('|').map(cell).collect();
            assert_eq!(cells.len(), 4, "{l}");
            TopicDoc {
                topic: leak(cells[0].clone()),
                schema: leak(cells[1].clone()),
                encoding: leak(cells[2].clone()),
                count: leak(cells[3].clone()),
            }
        })
        .collect()
}

#[test]
fn the_readme_and_the_logs_page_list_the_channels_of_topics() {
    assert_eq!(
        channel_table(include_str!("../README.md")),
        TOPICS.to_vec(),
        "README.md"
    );
    assert_eq!(
        channel_table(include_str!("../docs/logs.md")),
        TOPICS.to_vec(),
        "docs/logs.md"
    );
}

/// Which documented row a topic belongs to.
fn row_of(topic: &str) -> &'static TopicDoc {
    let matches = |pattern: &str| {
        let p: Vec<&str> = pattern.split('/').collect();
        let t: Vec<&str> = topic.split('/').collect();
        p.len() == t.len()
            && p.iter()
                .zip(&t)
                .all(|(a, b)| a == b || (a.starts_with('<') && !b.is_empty()))
    };
    TOPICS
        .iter()
        .find(|d| matches(d.topic))
        .unwrap_or_else(|| panic!("{topic} is not documented"))
}

/// Every message of a log, decoded; returns messages per topic.
fn decode_all(bytes: &[u8]) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let mut out: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    let mut validators = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).expect("messages") {
        let m = m.expect("a message");
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        let row = row_of(&m.channel.topic);
        assert_eq!(schema.name, row.schema, "{}", m.channel.topic);
        assert_eq!(m.channel.message_encoding, row.encoding);
        match row.encoding {
            "protobuf" => {
                assert_eq!(schema.encoding, "protobuf");
                // The schema is the crate's FileDescriptorSet.
                let fds = prost_types::FileDescriptorSet::decode(&schema.data[..])
                    .expect("a FileDescriptorSet");
                assert!(!fds.file.is_empty());
                let ok = match schema.name.as_str() {
                    "foxglove.SceneUpdate" => SceneUpdate::decode(&m.data[..]).is_ok(),
                    "foxglove.FrameTransform" => FrameTransform::decode(&m.data[..]).is_ok(),
                    "foxglove.Log" => FoxLog::decode(&m.data[..]).is_ok(),
                    other => panic!("unexpected schema {other}"),
                };
                assert!(ok, "{} message does not decode", m.channel.topic);
            }
            "json" => {
                assert_eq!(schema.encoding, "jsonschema");
                let validator = validators.entry(schema.name.clone()).or_insert_with(|| {
                    let s: serde_json::Value =
                        serde_json::from_slice(&schema.data).expect("the schema is JSON");
                    jsonschema::validator_for(&s).expect("a valid JSON Schema")
                });
                let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
                if let Err(e) = validator.validate(&v) {
                    panic!("{}: {v} does not fit its schema: {e}", m.channel.topic);
                }
            }
            other => panic!("unexpected encoding {other}"),
        }
        out.entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.data.into_owned()));
    }
    out
}

#[test]
fn every_message_decodes_and_the_channels_are_as_documented() {
    let s = setup();
    let path = run_logged(&s, "safe.mcap", &[]);
    let bytes = std::fs::read(&path).expect("the log");
    let summary = mcap::Summary::read(&bytes)
        .expect("a valid MCAP")
        .expect("with a summary");
    assert!(summary.chunk_indexes.len() >= 2, "chunked by time");
    for c in &summary.chunk_indexes {
        assert_eq!(c.compression, "zstd");
    }
    let messages = decode_all(&bytes);

    // The counts of the table: 5 steps of 0.5 s at 100 Hz.
    let frames = 5 * 50 + 1;
    let stride = display_stride(0.01);
    assert!(0.01 * stride as f64 <= 1.0 / 30.0 + 1e-12);
    let display = (0..frames)
        .filter(|f| f % stride == 0 || f + 1 == frames)
        .count();
    let robots = 2;
    let mut seen = BTreeMap::new();
    for (topic, list) in &messages {
        let row = row_of(topic);
        *seen.entry(row.topic).or_insert(0) += 1;
        let expected = match row.count {
            "1" => 1,
            "F" => frames,
            "D" => display,
            "R·D" => robots * display,
            "≥ 1" => {
                assert!(!list.is_empty());
                list.len()
            }
            other => panic!("unknown count {other}"),
        };
        assert_eq!(list.len(), expected, "{topic}");
    }
    // Every documented family is there: one channel each, two robots, one pair.
    let families: BTreeMap<&str, usize> = TOPICS
        .iter()
        .map(|d| {
            let n = if d.topic.contains("<robot>") {
                robots
            } else {
                1
            };
            (d.topic, n)
        })
        .collect();
    assert_eq!(seen, families);

    // The world: regions with labels, the obstacle, the cells.
    let world = SceneUpdate::decode(&messages["/scene/world"][0].1[..]).expect("scene");
    let ids: Vec<&str> = world.entities.iter().map(|e| e.id.as_str()).collect();
    for id in [
        "workspace",
        "region/goal",
        "region/home",
        "obstacle/block",
        "cells",
    ] {
        assert!(ids.contains(&id), "{id} in {ids:?}");
    }
    let goal = world
        .entities
        .iter()
        .find(|e| e.id == "region/goal")
        .expect("goal");
    assert_eq!(goal.texts[0].text, "goal");
    let fill = goal.triangles[0].color.as_ref().expect("colour");
    assert!(fill.a < 1.0, "regions are translucent");
    let home = world
        .entities
        .iter()
        .find(|e| e.id == "region/home")
        .expect("home");
    assert_ne!(home.triangles[0].color, goal.triangles[0].color);
    let loaded = World::from_file(&s.world).expect("world");
    let cells = world
        .entities
        .iter()
        .find(|e| e.id == "cells")
        .expect("cells");
    let edges: usize = loaded.cells.iter().map(|c| c.polygon.vertices.len()).sum();
    assert_eq!(cells.lines[0].points.len(), 2 * edges);

    // The plan: one entity per robot, a sphere per sample, the loop marked.
    let plan = SceneUpdate::decode(&messages["/scene/plan"][0].1[..]).expect("plan");
    assert_eq!(plan.entities.len(), 2);
    assert_eq!(plan.entities[0].spheres.len(), 5);
    assert_eq!(plan.entities[0].lines.len(), 2, "the path and the loop");
    assert!(plan.entities[0]
        .texts
        .iter()
        .any(|t| t.text.contains("loop")));

    // The robots: the same colour as their plans; trails that grow.
    let first = SceneUpdate::decode(&messages["/scene/robots"][0].1[..]).expect("robots");
    let last = SceneUpdate::decode(&messages["/scene/robots"].last().expect("last").1[..])
        .expect("robots");
    assert_eq!(
        first.entities[0].cubes[0].color,
        plan.entities[0].lines[0]
            .color
            .map(|c| { foxglove::schemas::Color { a: 1.0, ..c } })
    );
    let trail = &last.entities[0].lines[0].points;
    assert!(trail.len() >= 3, "{trail:?}");
    assert!((trail[0].x - 0.5).abs() < 1e-9 && (trail[0].y - 1.5).abs() < 1e-9);
    let end = last.entities[0].cubes[0]
        .pose
        .as_ref()
        .and_then(|p| p.position.as_ref());
    let end = end.expect("a position");
    assert!((end.x - 2.4).abs() < 0.05 && (end.y - 2.75).abs() < 0.05);

    // /tf: world → robot/<name>, in time order.
    let mut children = BTreeMap::new();
    for (t, data) in &messages["/tf"] {
        let tf = FrameTransform::decode(&data[..]).expect("tf");
        assert_eq!(tf.parent_frame_id, "world");
        let stamp = tf.timestamp.expect("timestamp");
        assert_eq!(stamp.total_nanos(), *t);
        *children.entry(tf.child_frame_id).or_insert(0) += 1;
    }
    assert_eq!(
        children,
        BTreeMap::from([
            ("robot/r1".to_string(), display),
            ("robot/r2".to_string(), display)
        ])
    );

    // /log: the solver line (no statistics for a plan from a file), regions, the verdict.
    let logs: Vec<FoxLog> = messages["/log"]
        .iter()
        .map(|(_, d)| FoxLog::decode(&d[..]).expect("log"))
        .collect();
    assert!(logs
        .iter()
        .any(|l| l.message.contains("no solver statistics")));
    assert!(
        logs.iter().any(|l| l.message == "r1 enters goal"),
        "{logs:#?}"
    );
    let verdict = logs.last().expect("a verdict line");
    assert_eq!(verdict.level, Level::Info as i32);
    assert!(verdict.message.contains("SATISFIED"), "{}", verdict.message);

    // Plots: region labels, propositions by name.
    let metrics: Vec<serde_json::Value> = messages["/robots/r1/metrics"]
        .iter()
        .map(|(_, d)| serde_json::from_slice(d).expect("json"))
        .collect();
    assert_eq!(metrics[0]["regions"], serde_json::json!(["home"]));
    assert_eq!(metrics[0]["region"], 2);
    assert_eq!(
        metrics.last().expect("last")["regions"],
        serde_json::json!(["goal"])
    );
    let props: serde_json::Value =
        serde_json::from_slice(&messages["/mission/propositions"][0].1).expect("json");
    let names: Vec<&str> = props["values"]
        .as_array()
        .expect("values")
        .iter()
        .map(|v| v["name"].as_str().expect("name"))
        .collect();
    assert_eq!(
        names,
        vec![
            "r1 in goal",
            "r2 in goal",
            "r1 in home",
            "r2 in home",
            "someone_home"
        ]
    );
    assert_eq!(props["values"][4]["value"], 1);

    // And `check` still reads the file.
    let log = Log::open(&path).expect("complete");
    assert!(log.verdict().expect("verdict").satisfied());
}

#[test]
fn a_planned_run_logs_the_solver_progress() {
    let s = setup();
    let path = s.dir.path().join("planned.mcap");
    let out = smcplan_in(
        [
            "run",
            s.world.to_str().expect("utf-8"),
            "--log",
            path.to_str().expect("utf-8"),
        ],
        s.dir.path(),
    );
    assert!(matches!(out.code, Some(0 | 1)), "{}", out.stderr);
    let bytes = std::fs::read(&path).expect("the log");
    let messages = decode_all(&bytes);
    let solver: Vec<(u64, FoxLog)> = messages["/log"]
        .iter()
        .map(|(t, d)| (*t, FoxLog::decode(&d[..]).expect("log")))
        .filter(|(_, l)| l.name == "smcplan.solver")
        .collect();
    let horizons: Vec<&str> = solver
        .iter()
        .map(|(_, l)| l.message.as_str())
        .filter(|m| m.starts_with("horizon "))
        .collect();
    assert!(!horizons.is_empty(), "{solver:?}");
    assert!(horizons
        .iter()
        .all(|m| m.contains("proposal(s) checked") && m.contains("certificate(s) learnt")));
    assert!(
        horizons.last().is_some_and(|m| m.contains("plan found")),
        "{horizons:?}"
    );
    assert!(solver.iter().all(|(t, _)| *t == 0), "at time 0");
    assert!(solver
        .last()
        .is_some_and(|(_, l)| l.message.starts_with("plan: horizon")));
}

#[test]
fn violations_are_logged_when_they_happen() {
    let s = setup();
    let path = run_logged(&s, "noisy.mcap", &["--noise", "1000", "--seed", "3"]);
    let bytes = std::fs::read(&path).expect("the log");
    let messages = decode_all(&bytes);
    let recorded = Log::open(&path)
        .expect("complete")
        .recorded_verdict
        .expect("a verdict");
    assert!(!recorded.violations.is_empty());
    let logs: Vec<(u64, FoxLog)> = messages["/log"]
        .iter()
        .map(|(t, d)| (*t, FoxLog::decode(&d[..]).expect("log")))
        .collect();
    let checks: Vec<&(u64, FoxLog)> = logs
        .iter()
        .filter(|(_, l)| l.name == "smcplan.check")
        .collect();
    assert_eq!(checks.len(), recorded.violations.len());
    for ((t, l), v) in checks.iter().zip(&recorded.violations) {
        let at = (v.start * 1e9).round() as u64;
        assert_eq!(l.timestamp.expect("timestamp").total_nanos(), at);
        assert_eq!(*t, at, "written at the physics step where it starts");
        assert!(l.level == Level::Error as i32 || l.level == Level::Warning as i32);
        assert!(l.message.starts_with(&v.robot), "{}", l.message);
    }
    let verdict = &logs.last().expect("verdict").1;
    assert_eq!(verdict.level, Level::Error as i32);
    assert!(verdict.message.contains("VIOLATED"));
}

/// Messages of the completed chunks of a cut-off file, in file order.
fn completed(bytes: &[u8]) -> Vec<(String, u64, Vec<u8>)> {
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let mut out = vec![];
    for m in mcap::MessageStream::new_with_options(bytes, options).expect("starts like MCAP") {
        match m {
            Ok(m) => out.push((m.channel.topic.clone(), m.log_time, m.data.into_owned())),
            Err(_) => break,
        }
    }
    out
}

#[test]
fn a_log_cut_at_half_its_length_yields_its_completed_chunks() {
    let s = setup();
    let path = run_logged(&s, "safe.mcap", &[]);
    let bytes = std::fs::read(&path).expect("the log");
    let all = completed(&bytes);
    let cut = completed(&bytes[..bytes.len() / 2]);
    assert!(!cut.is_empty(), "no completed chunk in the first half");
    assert!(cut.len() < all.len());
    assert_eq!(cut[..], all[..cut.len()], "the same messages, in order");
}

#[test]
fn a_log_being_written_already_has_its_closed_chunks_on_disk() {
    let dir = tempfile::tempdir().expect("dir");
    let target = dir.path().join("run.mcap");
    let mut w = LogWriter::create(&target).expect("writer");
    let spec = ChannelSpec {
        topic: "/x".into(),
        schema_name: "x".into(),
        schema_encoding: "jsonschema".into(),
        schema: br#"{"type":"object"}"#.to_vec(),
        message_encoding: "json".into(),
        latched: false,
    };
    let ch = w.channel(&spec).expect("channel");
    // 3.5 s of messages at 100 Hz: three chunks closed, the fourth open.
    let step = CHUNK_SECONDS / 100;
    for i in 0..350u64 {
        let data = format!(r#"{{"i":{i}}}"#);
        w.write(ch, i * step, data.as_bytes()).expect("write");
    }
    // What a killed process would leave: the temporary file, as it is now.
    let part: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .expect("dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
            name.is_some_and(|n| n.starts_with(".run.mcap.") && n.ends_with(".part"))
        })
        .collect();
    assert_eq!(part.len(), 1, "{part:?}");
    assert!(!target.exists());
    let on_disk = std::fs::read(&part[0]).expect("the temporary file");
    let got = completed(&on_disk);
    assert_eq!(got.len(), 300, "the three closed chunks");
    assert_eq!(got.last().map(|m| m.1), Some(299 * step));
    w.finish().expect("finish");
    assert!(target.exists() && !part[0].exists());
}

#[test]
fn the_shipped_layout_is_wired_to_the_documented_topics() {
    let text = include_str!("../logs/foxglove-layout.json");
    let layout: serde_json::Value = serde_json::from_str(text).expect("the layout is JSON");
    let panels = layout["configById"].as_object().expect("panels");
    let kinds: Vec<&str> = panels
        .keys()
        .map(|k| k.split('!').next().expect("a kind"))
        .collect();
    for kind in ["3D", "Plot", "RosOut"] {
        assert!(kinds.contains(&kind), "a {kind} panel in {kinds:?}");
    }
    let schemas = [
        (
            "/robots/<robot>/metrics",
            smcplan::log::plot::metrics_schema(),
        ),
        ("/pairs/<a>/<b>", smcplan::log::plot::pair_schema()),
        (
            "/mission/propositions",
            smcplan::log::plot::propositions_schema(),
        ),
    ];
    for (id, panel) in panels {
        if id.starts_with("3D!") {
            let camera = &panel["cameraState"];
            assert_eq!(camera["phi"], 0, "seen from above");
            for topic in panel["topics"].as_object().expect("topics").keys() {
                assert_eq!(row_of(topic).schema, "foxglove.SceneUpdate", "{topic}");
            }
        } else if id.starts_with("RosOut!") {
            assert_eq!(panel["topicToRender"], "/log");
        } else if id.starts_with("Plot!") {
            for path in panel["paths"].as_array().expect("paths") {
                let value = path["value"].as_str().expect("a message path");
                let (topic, field) = value.split_once('.').expect("topic.field");
                let row = row_of(topic);
                let (_, schema) = schemas
                    .iter()
                    .find(|(t, _)| *t == row.topic)
                    .unwrap_or_else(|| panic!("{value} is not on a plot channel"));
                let first = field.split(['.', '[']).next().expect("a field");
                assert!(
                    schema["properties"].get(first).is_some(),
                    "{value}: no field {first}"
                );
                // A robot's series has the robot's colour, as in the scene and the figures.
                if let Some(name) = topic
                    .strip_prefix("/robots/")
                    .and_then(|t| t.split('/').next())
                {
                    let i: usize = name
                        .trim_start_matches('r')
                        .parse()
                        .expect("robots r1, r2, …");
                    let [r, g, b] = smcplan::render::robot_colour(i - 1);
                    assert_eq!(path["color"], format!("#{r:02x}{g:02x}{b:02x}"), "{value}");
                }
            }
        }
    }
}
