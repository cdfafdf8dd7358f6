//! `smcplan test` end to end, on the small worlds of `tests/worlds/expect/`
//! (one expected to pass, one expected `unsat`, one expected `violated`):
//! the folder passes; flipping an expectation fails that world with a message
//! naming it and the unmet expectation; the JUnit report is well-formed XML
//! with the right counts; bad arguments give exit code 2; one world's
//! timeout is that world's failure only.

mod common;

use common::run::smcplan;
use common::worlds::shipped;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const EXPECT_DIR: &str = "tests/worlds/expect";

fn world_text(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(EXPECT_DIR)
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `text` with its `[expect]` table replaced by `expect` (TOML lines).
fn with_expect(text: &str, expect: &str) -> String {
    let mut table: toml::Table = toml::from_str(text).expect("the world is TOML");
    table.remove("expect");
    let mut out = toml::to_string(&table).expect("serialises");
    out.push_str("\n[expect]\n");
    out.push_str(expect);
    out.push('\n');
    out
}

/// A temporary folder holding `files` (name, text).
fn folder(files: &[(&str, String)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, text) in files {
        std::fs::write(dir.path().join(name), text).expect("write world");
    }
    dir
}

/// The line `smcplan test` printed for world file `name`.
fn line_for<'a>(stdout: &'a str, name: &str) -> &'a str {
    stdout
        .lines()
        .find(|l| l.contains(name))
        .unwrap_or_else(|| panic!("no line for {name} in:\n{stdout}"))
}

#[test]
fn the_expect_folder_passes() {
    let run = smcplan(["test", EXPECT_DIR]);
    assert_eq!(run.code, Some(0), "{}\n{}", run.stdout, run.stderr);
    for name in [
        "reach-strip.toml",
        "walled-goal.toml",
        "body-hits-obstacle.toml",
    ] {
        assert!(
            line_for(&run.stdout, name).starts_with("PASS "),
            "{}",
            run.stdout
        );
    }
    assert!(line_for(&run.stdout, "walled-goal").contains("unsat"));
    assert!(line_for(&run.stdout, "body-hits-obstacle").contains("violated as expected"));
    let summary = run.stdout.lines().last().expect("a summary");
    assert!(
        summary.starts_with("ok: 4 worlds, 4 passed, 0 failed"),
        "{summary}"
    );
    // The same with one job: the lines come in file order either way.
    let one = smcplan(["test", EXPECT_DIR, "--jobs", "1"]);
    assert_eq!(one.code, Some(0), "{}", one.stdout);
    let names = |s: &str| -> Vec<String> {
        s.lines()
            .filter_map(|l| l.split_whitespace().nth(1).map(str::to_string))
            .collect()
    };
    assert_eq!(names(&one.stdout), names(&run.stdout));
}

#[test]
fn flipped_expectations_fail_with_the_world_and_the_expectation() {
    let dir = folder(&[
        (
            "reach-strip.toml",
            with_expect(&world_text("reach-strip.toml"), "status = \"unsat\""),
        ),
        (
            "walled-goal.toml",
            with_expect(&world_text("walled-goal.toml"), "status = \"sat\""),
        ),
        (
            "body-hits-obstacle.toml",
            with_expect(
                &world_text("body-hits-obstacle.toml"),
                "verdict = \"satisfied\"",
            ),
        ),
        // Unchanged: still passes next to the failures.
        ("two-robots-swap.toml", world_text("two-robots-swap.toml")),
    ]);
    let run = smcplan([Path::new("test"), dir.path()]);
    assert_eq!(run.code, Some(1), "{}\n{}", run.stdout, run.stderr);
    let line = line_for(&run.stdout, "reach-strip.toml");
    assert!(line.starts_with("FAIL "), "{line}");
    assert!(line.contains("expected unsat, got sat at L = "), "{line}");
    let line = line_for(&run.stdout, "walled-goal.toml");
    assert!(line.starts_with("FAIL "), "{line}");
    assert!(
        line.contains("expected sat, got unsat up to L = 8"),
        "{line}"
    );
    let line = line_for(&run.stdout, "body-hits-obstacle.toml");
    assert!(line.starts_with("FAIL "), "{line}");
    assert!(
        line.contains("expected verdict satisfied, got violated"),
        "{line}"
    );
    assert!(
        line.contains("F (r1 in goal)"),
        "the first violation: {line}"
    );
    assert!(line_for(&run.stdout, "two-robots-swap.toml").starts_with("PASS "));
    let summary = run.stdout.lines().last().expect("a summary");
    assert!(
        summary.starts_with("FAILED: 4 worlds, 1 passed, 3 failed"),
        "{summary}"
    );
}

#[test]
fn files_can_be_named_one_by_one_and_bad_expectations_are_failures() {
    let dir = folder(&[(
        "typo.toml",
        with_expect(&world_text("reach-strip.toml"), "verdit = \"violated\""),
    )]);
    let run = smcplan([
        PathBuf::from("test"),
        Path::new(EXPECT_DIR).join("reach-strip.toml"),
        dir.path().join("typo.toml"),
    ]);
    assert_eq!(run.code, Some(1), "{}", run.stdout);
    assert!(line_for(&run.stdout, "reach-strip.toml").starts_with("PASS "));
    let line = line_for(&run.stdout, "typo.toml");
    assert!(line.starts_with("FAIL "), "{line}");
    assert!(line.contains("expect.verdit: unknown key"), "{line}");
}

#[test]
fn a_timeout_is_that_worlds_failure_only() {
    // fig1-team-4 cannot be solved in 50 ms; its own planner.timeout_s stops it.
    let path = shipped("fig1-team-4.toml");
    let mut table: toml::Table = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let planner = table
        .entry("planner")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .expect("planner is a table");
    planner.insert("timeout_s".into(), toml::Value::Float(0.05));
    let dir = folder(&[
        ("slow.toml", toml::to_string(&table).unwrap()),
        ("reach-strip.toml", world_text("reach-strip.toml")),
    ]);
    let run = smcplan([Path::new("test"), dir.path()]);
    assert_eq!(run.code, Some(1), "{}\n{}", run.stdout, run.stderr);
    let line = line_for(&run.stdout, "slow.toml");
    assert!(line.starts_with("FAIL "), "{line}");
    assert!(line.contains("expected sat, got unknown"), "{line}");
    assert!(line_for(&run.stdout, "reach-strip.toml").starts_with("PASS "));
}

#[test]
fn bad_arguments_exit_2() {
    let run = smcplan(["test", "tests/worlds/no-such-folder"]);
    assert_eq!(run.code, Some(2), "{}", run.stdout);
    assert!(run.stderr.contains("no-such-folder"), "{}", run.stderr);
    let empty = tempfile::tempdir().unwrap();
    let run = smcplan([Path::new("test"), empty.path()]);
    assert_eq!(run.code, Some(2), "{}", run.stdout);
    assert!(run.stderr.contains("no world files"), "{}", run.stderr);
    let run = smcplan(["test", EXPECT_DIR, "--jobs", "0"]);
    assert_eq!(run.code, Some(2), "{}", run.stdout);
    let run = smcplan(["test"]);
    assert_eq!(run.code, Some(2), "{}", run.stdout);
}

#[test]
fn the_junit_report_is_well_formed_with_the_right_counts() {
    let dir = folder(&[
        (
            "walled-goal.toml",
            with_expect(&world_text("walled-goal.toml"), "status = \"sat\""),
        ),
        (
            "body-hits-obstacle.toml",
            with_expect(
                &world_text("body-hits-obstacle.toml"),
                "verdict = \"satisfied\"",
            ),
        ),
        ("reach-strip.toml", world_text("reach-strip.toml")),
    ]);
    let report = dir.path().join("out/report.xml");
    std::fs::create_dir(dir.path().join("out")).unwrap();
    let run = smcplan([Path::new("test"), dir.path(), Path::new("--junit"), &report]);
    assert_eq!(run.code, Some(1), "{}\n{}", run.stdout, run.stderr);
    let xml = std::fs::read_to_string(&report).expect("the report is written");
    let elements = parse_xml(&xml).unwrap_or_else(|e| panic!("not well-formed: {e}\n{xml}"));
    let suites: Vec<_> = elements.iter().filter(|e| e.name == "testsuite").collect();
    assert_eq!(suites.len(), 1);
    assert_eq!(suites[0].attrs["name"], "smcplan");
    assert_eq!(suites[0].attrs["tests"], "3");
    assert_eq!(suites[0].attrs["failures"], "2");
    assert!(suites[0].attrs["time"].parse::<f64>().is_ok());
    let cases: Vec<_> = elements.iter().filter(|e| e.name == "testcase").collect();
    let names: Vec<&str> = cases.iter().map(|c| c.attrs["name"].as_str()).collect();
    assert_eq!(names, ["body-hits-obstacle", "reach-strip", "walled-goal"]);
    assert!(cases.iter().all(|c| c.attrs["classname"] == "smcplan"));
    let failures: Vec<_> = elements.iter().filter(|e| e.name == "failure").collect();
    assert_eq!(failures.len(), 2);
    // Failure messages and the full verdict report (with its backquotes,
    // quotes and newlines) survive the escaping.
    let body = failures
        .iter()
        .find(|f| f.attrs["message"].contains("expected verdict satisfied, got violated"))
        .expect("the verdict failure");
    assert!(body.text.contains("VIOLATED"), "{}", body.text);
    assert!(body.text.contains("`F (r1 in goal)`"), "{}", body.text);
    assert!(body.text.lines().count() > 3, "{}", body.text);
    assert!(failures
        .iter()
        .any(|f| f.attrs["message"].contains("expected sat, got unsat")));

    // A passing folder: no failures, and no temporary file left beside the report.
    let run = smcplan([
        Path::new("test"),
        Path::new(EXPECT_DIR),
        Path::new("--junit"),
        &report,
    ]);
    assert_eq!(run.code, Some(0), "{}", run.stdout);
    let xml = std::fs::read_to_string(&report).unwrap();
    let elements = parse_xml(&xml).unwrap_or_else(|e| panic!("not well-formed: {e}\n{xml}"));
    let suite = elements.iter().find(|e| e.name == "testsuite").unwrap();
    assert_eq!(suite.attrs["tests"], "4");
    assert_eq!(suite.attrs["failures"], "0");
    assert!(!elements.iter().any(|e| e.name == "failure"));
    let left: Vec<_> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["report.xml"]);
}

/// One element of a parsed XML document: its name, attributes (unescaped)
/// and the text directly inside it (unescaped).
#[derive(Debug)]
struct Element {
    name: String,
    attrs: BTreeMap<String, String>,
    text: String,
}

/// A small well-formedness checker: an optional `<?xml …?>` prolog, then
/// exactly one root element; tags balanced and properly nested; attributes
/// `name="value"` without duplicates; no raw `<` in text or values; every `&`
/// a known entity or character reference. Returns the elements in document
/// order.
fn parse_xml(xml: &str) -> Result<Vec<Element>, String> {
    let mut rest = xml;
    if let Some(r) = rest.strip_prefix("<?xml") {
        let end = r.find("?>").ok_or("unterminated prolog")?;
        rest = &r[end + 2..];
    }
    let mut elements: Vec<Element> = vec![];
    let mut stack: Vec<usize> = vec![];
    let mut roots = 0;
    while !rest.is_empty() {
        let lt = rest.find('<').unwrap_or(rest.len());
        let text = unescape(&rest[..lt])?;
        match stack.last() {
            Some(&i) => elements[i].text.push_str(&text),
            None if text.trim().is_empty() => {}
            None => return Err(format!("text outside the root element: {text:?}")),
        }
        rest = &rest[lt..];
        if rest.is_empty() {
            break;
        }
        if let Some(r) = rest.strip_prefix("</") {
            let gt = r.find('>').ok_or("unterminated end tag")?;
            let name = r[..gt].trim();
            let open = stack
                .pop()
                .ok_or(format!("end tag </{name}> without a start"))?;
            if elements[open].name != name {
                return Err(format!("</{name}> closes <{}>", elements[open].name));
            }
            rest = &r[gt + 1..];
            continue;
        }
        // A start tag: name, attributes, `>` or `/>`.
        let mut r = &rest[1..];
        let name_end = r
            .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
            .ok_or("unterminated start tag")?;
        let name = &r[..name_end];
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_alphanumeric() || "_-.:".contains(c))
        {
            return Err(format!("bad element name {name:?}"));
        }
        r = &r[name_end..];
        let mut attrs = BTreeMap::new();
        let self_closing = loop {
            r = r.trim_start();
            if let Some(after) = r.strip_prefix("/>") {
                r = after;
                break true;
            }
            if let Some(after) = r.strip_prefix('>') {
                r = after;
                break false;
            }
            let eq = r
                .find('=')
                .ok_or(format!("attribute without value in <{name}>"))?;
            let key = r[..eq].trim().to_string();
            r = r[eq + 1..].trim_start();
            let value = r
                .strip_prefix('"')
                .ok_or(format!("unquoted value of {key} in <{name}>"))?;
            let close = value.find('"').ok_or("unterminated attribute value")?;
            let raw = &value[..close];
            if raw.contains('<') {
                return Err(format!("raw < in attribute {key}"));
            }
            if attrs.insert(key.clone(), unescape(raw)?).is_some() {
                return Err(format!("duplicate attribute {key} in <{name}>"));
            }
            r = &value[close + 1..];
        };
        if stack.is_empty() {
            roots += 1;
        }
        elements.push(Element {
            name: name.to_string(),
            attrs,
            text: String::new(),
        });
        if !self_closing {
            stack.push(elements.len() - 1);
        }
        rest = r;
    }
    if let Some(&open) = stack.last() {
        return Err(format!("<{}> is never closed", elements[open].name));
    }
    if roots != 1 {
        return Err(format!("{roots} root elements"));
    }
    Ok(elements)
}

fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let semi = rest[amp..].find(';').ok_or("& without ;")? + amp;
        let entity = &rest[amp + 1..semi];
        let c = match entity {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            e if e.starts_with("#x") => u32::from_str_radix(&e[2..], 16)
                .ok()
                .and_then(char::from_u32)
                .ok_or(format!("bad reference &{e};"))?,
            e if e.starts_with('#') => e[1..]
                .parse::<u32>()
                .ok()
                .and_then(char::from_u32)
                .ok_or(format!("bad reference &{e};"))?,
            e => return Err(format!("unknown entity &{e};")),
        };
        out.push(c);
        rest = &rest[semi + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

#[test]
fn the_shipped_worlds_pass() {
    // Every shipped world plans, runs and meets its expectation (unsat-walled
    // expects unsat through its `[expect]` table; the others the default).
    let run = smcplan(["test", "worlds"]);
    assert_eq!(run.code, Some(0), "{}\n{}", run.stdout, run.stderr);
    let summary = run.stdout.lines().last().expect("a summary");
    assert!(
        summary.starts_with("ok: 11 worlds, 11 passed, 0 failed"),
        "{summary}"
    );
    assert!(
        line_for(&run.stdout, "unsat-walled").contains("unsat"),
        "{}",
        run.stdout
    );
}
