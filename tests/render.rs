//! Figures: a shipped two-robot world planned, executed and logged, then drawn
//! by `smcplan render` and `smcplan::render`; the SVG is parsed and checked
//! for every region's name and one executed path per robot, the PNG for its
//! size; bad input writes nothing.

mod common;

use common::files_in;
use common::run::smcplan;
use common::worlds::shipped;
use smcplan::log::{write_run, Log, Run};
use smcplan::render::{render_log, robot_colour, RenderOptions};
use smcplan::{execute, verdict, PlanOptions, SimOptions, World};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The shipped two-robot crossing world (plans in a few seconds).
const WORLD: &str = "cross-2";

/// The log of a run of [`WORLD`], made once per test process (plan →
/// execute → write the log) and shared by the tests.
fn log_path() -> &'static Path {
    static LOG: OnceLock<PathBuf> = OnceLock::new();
    LOG.get_or_init(|| {
        let world =
            World::from_file(shipped(&format!("{WORLD}.toml"))).expect("the shipped world loads");
        let plan = smcplan::plan(&world, &PlanOptions::default())
            .expect("planning works")
            .expect_sat()
            .expect("the shipped world is sat");
        let execution = execute(&world, &plan, &SimOptions::default()).expect("the plan fits");
        let v = verdict(&world, &execution);
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render-tests");
        std::fs::create_dir_all(&dir).expect("a folder for the log");
        let path = dir.join(format!("{WORLD}.mcap"));
        let run = Run {
            world: &world,
            plan: &plan,
            execution: &execution,
            verdict: &v,
            stats: None,
        };
        write_run(&run, Some(&path), None).expect("the log is written");
        path
    })
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// What the tests look for in a parsed SVG figure.
struct SvgFacts {
    /// Every `<text>`'s content, trimmed.
    texts: Vec<String>,
    /// The stroke colour (lower-case `#rrggbb`) of every `<polyline>`.
    polyline_strokes: Vec<String>,
    /// Width and height attributes of the root.
    size: (u32, u32),
}

fn parse_svg(svg: &str) -> SvgFacts {
    let doc = roxmltree::Document::parse(svg).expect("the figure is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let dim = |a: &str| -> u32 {
        root.attribute(a)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("the svg element has a numeric {a}"))
    };
    let texts = root
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    let polyline_strokes = root
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter_map(|n| n.attribute("stroke"))
        .map(|s| s.to_ascii_lowercase())
        .collect();
    SvgFacts {
        texts,
        polyline_strokes,
        size: (dim("width"), dim("height")),
    }
}

fn count(strokes: &[String], colour: &str) -> usize {
    strokes.iter().filter(|s| *s == colour).count()
}

#[test]
fn the_svg_names_every_region_and_draws_one_executed_path_per_robot() {
    let log = log_path();
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("figure.svg");
    let o = smcplan([
        "render",
        log.to_str().expect("utf-8 path"),
        "-o",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(o.code == Some(0), "{}", o.stderr);
    assert!(o.stdout.contains("figure.svg"), "{}", o.stdout);
    let svg = std::fs::read_to_string(&out).expect("the figure is written");
    let facts = parse_svg(&svg);
    let world =
        World::from_file(shipped(&format!("{WORLD}.toml"))).expect("the shipped world loads");
    assert!(!world.regions.is_empty());
    for region in &world.regions {
        assert!(
            facts.texts.contains(&region.name),
            "region `{}` is not named in the figure; texts: {:?}",
            region.name,
            facts.texts
        );
    }
    assert!(
        facts.texts.iter().any(|t| t.contains(&world.name)),
        "the title names the world: {:?}",
        facts.texts
    );
    assert!(world.robots.len() >= 2, "a world with several robots");
    for (i, robot) in world.robots.iter().enumerate() {
        let colour = hex(robot_colour(i));
        assert_eq!(
            count(&facts.polyline_strokes, &colour),
            1,
            "robot {} ({colour}) has one executed path; strokes: {:?}",
            robot.name,
            facts.polyline_strokes
        );
    }
    // One chart.
    assert_eq!(facts.texts.iter().filter(|t| *t == "x (m)").count(), 1);
    // Nothing left beside the figure (the temporary file was renamed).
    let files: Vec<_> = std::fs::read_dir(dir.path())
        .expect("the folder lists")
        .collect();
    assert_eq!(files.len(), 1);
}

#[test]
fn per_robot_draws_one_panel_per_robot_with_its_own_path() {
    let log = Log::open(log_path()).expect("the log reads back");
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("small-multiples.svg");
    let options = RenderOptions {
        per_robot: true,
        ..RenderOptions::default()
    };
    let figure = render_log(&log, &options, &out).expect("the figure is drawn");
    let world = log.world().expect("the embedded world loads");
    let n = world.robots.len();
    assert_eq!((figure.robots, figure.panels), (n, n));
    let facts = parse_svg(&std::fs::read_to_string(&out).expect("the figure is written"));
    assert_eq!(facts.size, (figure.width, figure.height));
    // One x axis per panel, and a caption naming each panel's robot.
    assert_eq!(facts.texts.iter().filter(|t| *t == "x (m)").count(), n);
    for (i, robot) in world.robots.iter().enumerate() {
        let caption = format!("robot {}", robot.name);
        assert!(
            facts.texts.contains(&caption),
            "{caption}: {:?}",
            facts.texts
        );
        assert_eq!(count(&facts.polyline_strokes, &hex(robot_colour(i))), 1);
        // Every panel names every region.
        for region in &world.regions {
            assert_eq!(
                facts.texts.iter().filter(|t| **t == region.name).count(),
                n,
                "region {} once per panel",
                region.name
            );
        }
    }
}

#[test]
fn the_png_is_a_valid_png_of_the_requested_size() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("figure.png");
    let o = smcplan([
        "render",
        log_path().to_str().expect("utf-8 path"),
        "-o",
        out.to_str().expect("utf-8 path"),
        "--width",
        "640",
        "--height",
        "480",
        "--json",
    ]);
    assert!(o.code == Some(0), "{}", o.stderr);
    let json: serde_json::Value = serde_json::from_str(&o.stdout).expect("one JSON object");
    assert_eq!(json["format"], "png");
    assert_eq!(json["robots"], 2);
    assert_eq!(json["output"], out.to_str().expect("utf-8 path"));
    let bytes = std::fs::read(&out).expect("the figure is written");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "the PNG signature");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG header");
    let (w, h) = (reader.info().width, reader.info().height);
    assert_eq!((w, h), (640, 480));
    let mut pixels = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut pixels).expect("the image decodes");
    assert_eq!(frame.color_type, png::ColorType::Rgb);
    // Both robots' executed paths are drawn in their colours.
    for i in 0..2 {
        let c = robot_colour(i);
        assert!(
            pixels[..frame.buffer_size()].chunks(3).any(|p| p == c),
            "robot {i}'s colour appears in the image"
        );
    }
}

#[test]
fn run_svg_writes_the_figure_next_to_the_log() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let log = dir.path().join("visit.mcap");
    let o = smcplan([
        "run",
        shipped("fig1-visit-1.toml").to_str().expect("utf-8 path"),
        "--log",
        log.to_str().expect("utf-8 path"),
        "--svg",
        "--json",
    ]);
    assert!(o.code == Some(0), "{}", o.stderr);
    let figure = dir.path().join("visit.svg");
    let json: serde_json::Value = serde_json::from_str(&o.stdout).expect("one JSON object");
    assert_eq!(json["figure"], figure.to_str().expect("utf-8 path"));
    let facts = parse_svg(&std::fs::read_to_string(&figure).expect("the figure is written"));
    for name in ["p1", "p2", "p3", "goal"] {
        assert!(facts.texts.iter().any(|t| t == name), "{name}");
    }
    assert_eq!(count(&facts.polyline_strokes, &hex(robot_colour(0))), 1);
}

#[test]
fn an_unknown_extension_exits_2_names_the_fix_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("figure.jpg");
    let o = smcplan([
        "render",
        log_path().to_str().expect("utf-8 path"),
        "-o",
        out.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    let err = &o.stderr;
    assert!(
        err.contains("figure.jpg") && err.contains(".svg") && err.contains(".png"),
        "{err}"
    );
    assert!(files_in(dir.path()).is_empty());
}

#[test]
fn a_missing_or_foreign_log_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("figure.svg");
    let missing = dir.path().join("no-such-log.mcap");
    let o = smcplan([
        "render",
        missing.to_str().expect("utf-8 path"),
        "-o",
        out.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    assert!(o.stderr.contains("no-such-log.mcap"), "{}", o.stderr);
    let foreign = dir.path().join("notes.mcap");
    std::fs::write(&foreign, "not a log\n").expect("write a text file");
    let o = smcplan([
        "render",
        foreign.to_str().expect("utf-8 path"),
        "-o",
        out.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    let err = &o.stderr;
    assert!(
        err.contains("notes.mcap") && err.contains("not an MCAP file"),
        "{err}"
    );
    assert_eq!(files_in(dir.path()), vec!["notes.mcap".to_string()]);
}

#[test]
fn a_size_out_of_range_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("figure.png");
    let o = smcplan([
        "render",
        log_path().to_str().expect("utf-8 path"),
        "-o",
        out.to_str().expect("utf-8 path"),
        "--width",
        "20",
    ]);
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    assert!(o.stderr.contains("width 20"), "{}", o.stderr);
    assert!(files_in(dir.path()).is_empty());
}

#[test]
fn without_output_the_figure_goes_beside_the_log() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let log = dir.path().join("copy.mcap");
    std::fs::copy(log_path(), &log).expect("copy the log");
    let o = smcplan(["render", log.to_str().expect("utf-8 path"), "--cells"]);
    assert!(o.code == Some(0), "{}", o.stderr);
    assert_eq!(
        files_in(dir.path()),
        vec!["copy.mcap".to_string(), "copy.svg".to_string()]
    );
    let facts = parse_svg(&std::fs::read_to_string(dir.path().join("copy.svg")).expect("read"));
    assert_eq!(count(&facts.polyline_strokes, &hex(robot_colour(1))), 1);
}
