//! `smcplan run --live`: with the `live` feature, a WebSocket client on
//! loopback subscribes to `/tf` and receives robot transforms while the
//! run still writes its log; without it, `--live` is refused with a message
//! saying how to rebuild. Every wait is bounded.

mod common;
use common::robot_plan;
use std::path::Path;

/// A one-robot world whose plan takes 2 s.
const WORLD: &str = r#"[workspace]
bounds = [0, 3, 0, 3]

[[region]]
name = "goal"
box = [2, 3, 2, 3]

[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 2.0
x_max = 1.0

[mission]
epsilon = 0.2
formula = "F (r1 in goal)"
"#;

/// A bare plan for [`WORLD`]: diagonally into the goal, then rest.
fn write_plan(dir: &Path) -> std::path::PathBuf {
    let points = [[0.5, 0.5], [1.0, 1.0], [1.6, 1.6], [2.5, 2.5], [2.5, 2.5]];
    let world = smcplan::World::from_toml_str(WORLD, "<live>", "live").expect("world");
    let plan = smcplan::Plan {
        horizon: 4,
        loop_start: Some(4),
        dt: 0.5,
        // robot_plan adds the resting last sample (the loop) itself.
        robots: vec![robot_plan(&world, 0, &points[..4])],
    };
    smcplan::plan::verify(&world, &plan).expect("a valid plan");
    let path = dir.join("plan.json");
    std::fs::write(&path, serde_json::to_string(&plan).expect("json")).expect("write");
    path
}

#[cfg(not(feature = "live"))]
#[test]
fn live_without_the_feature_says_how_to_rebuild() {
    use std::ffi::OsStr;
    let dir = tempfile::tempdir().expect("dir");
    let world = dir.path().join("live.toml");
    std::fs::write(&world, WORLD).expect("write");
    let plan = write_plan(dir.path());
    let log = dir.path().join("live.mcap");
    let out = common::run::smcplan([
        OsStr::new("run"),
        world.as_os_str(),
        OsStr::new("--plan"),
        plan.as_os_str(),
        OsStr::new("--log"),
        log.as_os_str(),
        OsStr::new("--live"),
    ]);
    let stderr = &out.stderr;
    assert_eq!(out.code, Some(2), "{stderr}");
    assert!(stderr.contains("--features live"), "{stderr}");
    assert!(!log.exists(), "nothing is written");
}

#[cfg(feature = "live")]
#[test]
fn a_client_on_loopback_receives_the_robot_transforms() {
    use foxglove::schemas::FrameTransform;
    use prost::Message as _;
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    use tungstenite::client::IntoClientRequest;
    use tungstenite::http::HeaderValue;
    use tungstenite::stream::MaybeTlsStream;

    let dir = tempfile::tempdir().expect("dir");
    let world = dir.path().join("live.toml");
    std::fs::write(&world, WORLD).expect("write");
    let plan = write_plan(dir.path());
    let log = dir.path().join("live.mcap");
    let mut child = common::run::command()
        .args(["run", world.to_str().expect("utf-8"), "--plan"])
        .arg(&plan)
        .arg("--log")
        .arg(&log)
        .args(["--live", "--live-addr", "127.0.0.1:0", "--live-wait", "20"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("smcplan starts");
    // The server's address, from the `live: serving ws://…` line.
    let (tx, rx) = std::sync::mpsc::channel();
    let stderr = child.stderr.take().expect("piped");
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut lines = vec![];
    let url = loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let Ok(line) = rx.recv_timeout(left) else {
            let _ = child.kill();
            panic!("no `live: serving` line within 60 s: {lines:?}");
        };
        if let Some(rest) = line.strip_prefix("live: serving ") {
            break rest.split_whitespace().next().expect("a URL").to_string();
        }
        lines.push(line);
    };
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");

    let mut request = url.as_str().into_client_request().expect("a request");
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        HeaderValue::from_static("foxglove.sdk.v1"),
    );
    let (mut socket, _) = tungstenite::connect(request).expect("the server accepts");
    if let MaybeTlsStream::Plain(tcp) = socket.get_mut() {
        tcp.set_read_timeout(Some(Duration::from_secs(5)))
            .expect("timeout");
    }
    let mut subscribed = false;
    let mut transforms = vec![];
    while transforms.len() < 5 {
        assert!(Instant::now() < deadline, "no /tf messages within 60 s");
        let message = match socket.read() {
            Ok(m) => m,
            Err(e) => {
                let _ = child.kill();
                panic!(
                    "reading from the server: {e} ({} transforms)",
                    transforms.len()
                );
            }
        };
        match message {
            tungstenite::Message::Text(text) => {
                let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
                // Channels are advertised as the run creates them.
                let channels = v["channels"].as_array();
                let tf = channels.and_then(|c| c.iter().find(|c| c["topic"] == "/tf"));
                if let (Some(tf), "advertise", false) =
                    (tf, v["op"].as_str().unwrap_or(""), subscribed)
                {
                    assert_eq!(tf["schemaName"], "foxglove.FrameTransform");
                    assert_eq!(tf["encoding"], "protobuf");
                    let subscribe = serde_json::json!({
                        "op": "subscribe",
                        "subscriptions": [{ "id": 1, "channelId": tf["id"] }]
                    });
                    socket
                        .send(tungstenite::Message::Text(subscribe.to_string().into()))
                        .expect("subscribe");
                    subscribed = true;
                }
            }
            tungstenite::Message::Binary(data) => {
                // Message data: opcode 1, subscription id (u32), log time (u64), payload.
                assert_eq!(data[0], 1, "message data");
                let subscription = u32::from_le_bytes(data[1..5].try_into().expect("4 bytes"));
                assert_eq!(subscription, 1);
                let time = u64::from_le_bytes(data[5..13].try_into().expect("8 bytes"));
                let tf = FrameTransform::decode(&data[13..]).expect("a FrameTransform");
                assert_eq!(tf.parent_frame_id, "world");
                assert_eq!(tf.child_frame_id, "robot/r1");
                transforms.push((time, tf));
            }
            _ => {}
        }
    }
    drop(socket);
    // Simulation times, in order.
    assert!(transforms.windows(2).all(|w| w[0].0 < w[1].0));
    // The run ends by itself (2.5 s of simulation) and the log is complete.
    let until = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if Instant::now() > until {
            let _ = child.kill();
            panic!("the live run did not end within 30 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(0));
    let recorded = smcplan::log::Log::open(&log).expect("the log is complete");
    assert!(recorded.verdict().expect("verdict").satisfied());
}
