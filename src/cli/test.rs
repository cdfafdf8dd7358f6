//! `smcplan test`: plan, execute and judge a folder of world files, each
//! against the expectation it states, in parallel; print one line per world
//! and a summary, and optionally write a JUnit XML report.
//!
//! A world file may carry an `[expect]` table, which the world loader does
//! not know: it is taken out here before the rest is loaded.
//!
//! ```toml
//! [expect]
//! status = "unsat"        # "sat" (default), "unsat" or "unknown"
//! verdict = "violated"    # "satisfied" (default when sat) or "violated"
//! ```

use crate::common::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK};
use smcplan::shard::Shard;
use smcplan::{Outcome, PlanOptions, SimError, SimOptions, World};
use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Arguments of `smcplan test`.
#[derive(clap::Args)]
pub struct TestArgs {
    /// World files, or folders: a folder means every `*.toml` in it, recursively, sorted.
    #[arg(required = true, value_name = "DIR_OR_FILE")]
    paths: Vec<PathBuf>,
    /// Also write a JUnit XML report here (atomically).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Worlds run in parallel (default: the number of cores).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Only shard I of N (e.g. `2/3`): the worlds whose position in the sorted
    /// list, counted from 0, is I−1 modulo N. The N shards partition the
    /// worlds; give each its own `--junit` file (CI systems read one per job).
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Print the world files that would run (after `--shard`), one per line, and stop.
    #[arg(long)]
    list: bool,
}

/// The planner's answer a world file expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Sat,
    Unsat,
    Unknown,
}

impl Status {
    fn parse(s: &str) -> Option<Status> {
        match s {
            "sat" => Some(Status::Sat),
            "unsat" => Some(Status::Unsat),
            "unknown" => Some(Status::Unknown),
            _ => None,
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Sat => "sat",
            Status::Unsat => "unsat",
            Status::Unknown => "unknown",
        })
    }
}

/// What a world file expects: a status, and when sat, a verdict
/// (`true`: satisfied).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Expectation {
    status: Status,
    satisfied: Option<bool>,
}

fn verdict_word(satisfied: bool) -> &'static str {
    if satisfied {
        "satisfied"
    } else {
        "violated"
    }
}

/// Reads a world file and its `[expect]` table (which the loader accepts and
/// ignores), loading the file's own text so that errors keep their lines.
fn load(path: &Path) -> Result<(World, Expectation), String> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{label}: cannot read the world file ({e}); check the path"))?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| label.clone());
    let world = World::from_toml_str(&text, &label, &name).map_err(|e| e.to_string())?;
    // The loader accepted the text, so it is TOML.
    let table: toml::Table = toml::from_str(&text).map_err(|e| format!("{label}: {e}"))?;
    let expect = match table.get("expect") {
        Some(value) => parse_expect(value).map_err(|m| format!("{label}: expect{m}"))?,
        None => Expectation {
            status: Status::Sat,
            satisfied: Some(true),
        },
    };
    Ok((world, expect))
}

/// Parses the `[expect]` table; an error is ".KEY: message" (after `expect`).
fn parse_expect(value: &toml::Value) -> Result<Expectation, String> {
    let table = value
        .as_table()
        .ok_or(": must be a table: `[expect]` with `status` and/or `verdict`".to_string())?;
    let mut status = None;
    let mut satisfied = None;
    for (key, v) in table {
        match key.as_str() {
            "status" => {
                let s = v
                    .as_str()
                    .and_then(Status::parse)
                    .ok_or(".status: must be \"sat\", \"unsat\" or \"unknown\"".to_string())?;
                status = Some(s);
            }
            "verdict" => {
                let b = match v.as_str() {
                    Some("satisfied") => true,
                    Some("violated") => false,
                    _ => return Err(".verdict: must be \"satisfied\" or \"violated\"".to_string()),
                };
                satisfied = Some(b);
            }
            other => {
                return Err(format!(
                    ".{other}: unknown key; `[expect]` takes `status` and `verdict`"
                ))
            }
        }
    }
    let status = status.unwrap_or(Status::Sat);
    if status != Status::Sat && satisfied.is_some() {
        return Err(format!(
            ".verdict: a verdict needs a plan to execute, but `status = \"{status}\"` expects none; drop one of the two"
        ));
    }
    if status == Status::Sat && satisfied.is_none() {
        satisfied = Some(true);
    }
    Ok(Expectation { status, satisfied })
}

/// The result of one world.
#[derive(Debug, Clone)]
struct WorldResult {
    /// The world's name (its file stem).
    name: String,
    /// The file.
    file: String,
    passed: bool,
    /// The plan's horizon (samples), or the last horizon tried.
    horizon: Option<usize>,
    seconds: f64,
    /// What happened, in one line (the first violation, or why it failed).
    summary: String,
    /// The full report for a failure (the verdict's report when there is one).
    report: String,
}

/// Plans, executes and judges one world file.
fn test_world(path: &Path, interrupt: &Arc<AtomicBool>) -> WorldResult {
    let started = Instant::now();
    let file = path.display().to_string();
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| file.clone());
    let mut result = WorldResult {
        name: stem,
        file,
        passed: false,
        horizon: None,
        seconds: 0.0,
        summary: String::new(),
        report: String::new(),
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| judge(path, interrupt, &mut result)));
    if let Err(payload) = outcome {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".to_string());
        result.passed = false;
        result.summary = format!("panicked: {message}");
        result.report = format!("{}: the test panicked: {message}", result.file);
    }
    result.seconds = started.elapsed().as_secs_f64();
    result
}

/// The body of [`test_world`]: fills in `result`.
fn judge(path: &Path, interrupt: &Arc<AtomicBool>, result: &mut WorldResult) {
    let fail = |result: &mut WorldResult, summary: String, report: String| {
        result.passed = false;
        result.summary = summary;
        result.report = report;
    };
    let (world, expect) = match load(path) {
        Ok(x) => x,
        Err(m) => return fail(result, format!("bad world file: {m}"), m),
    };
    result.name = world.name.clone();
    let options = PlanOptions {
        interrupt: Some(interrupt.clone()),
        ..PlanOptions::default()
    };
    let solved = match smcplan::plan(&world, &options) {
        Ok(s) => s,
        Err(e) => {
            let m = format!("{}: {e}", result.file);
            return fail(result, e.to_string(), m);
        }
    };
    let samples_tried = solved.stats.horizon * solved.stats.dwell;
    let (status, plan, what) = match solved.outcome {
        Outcome::Sat(plan) => {
            let l = plan.horizon;
            (Status::Sat, Some(plan), format!("sat at L = {l}"))
        }
        Outcome::Unsat => (
            Status::Unsat,
            None,
            format!("unsat up to L = {samples_tried}"),
        ),
        Outcome::Unknown { reason } => (Status::Unknown, None, format!("unknown ({reason})")),
    };
    result.horizon = Some(plan.as_ref().map_or(samples_tried, |p| p.horizon));
    if status != expect.status {
        let m = format!("expected {}, got {what}", expect.status);
        let report = format!("{}: {m}", result.file);
        return fail(result, m, report);
    }
    let (Some(plan), Some(want_satisfied)) = (plan, expect.satisfied) else {
        result.passed = true;
        result.summary = format!("{what}, as expected");
        return;
    };
    let sim = SimOptions {
        interrupt: Some(interrupt.clone()),
        ..SimOptions::default()
    };
    let execution = match smcplan::execute(&world, &plan, &sim) {
        Ok(x) => x,
        Err(SimError::Interrupted) => {
            let m = "interrupted during execution".to_string();
            let report = format!("{}: {m}", result.file);
            return fail(result, m, report);
        }
        Err(e) => {
            let m = format!("cannot execute the plan: {e}");
            let report = format!("{}: {m}", result.file);
            return fail(result, m, report);
        }
    };
    let verdict = smcplan::verdict(&world, &execution);
    let text = verdict.to_string();
    let first = first_violation(&text);
    let got = verdict_word(verdict.satisfied());
    if verdict.satisfied() == want_satisfied {
        result.passed = true;
        result.summary = match first {
            Some(v) if !verdict.satisfied() => format!("{what}, {got} as expected: {v}"),
            _ => format!("{what}, {got}"),
        };
        result.report = text;
    } else {
        let head = format!(
            "expected verdict {}, got {got} ({what})",
            verdict_word(want_satisfied)
        );
        let summary = match first {
            Some(v) => format!("{head}: {v}"),
            None => head.clone(),
        };
        fail(result, summary, format!("{head}\n{text}"));
    }
}

/// The first failing conjunct or safety violation of a verdict's report: the
/// report's third line, unless that is already the run summary.
fn first_violation(report: &str) -> Option<String> {
    let line = report.lines().nth(2)?;
    if line.trim_start().starts_with("run:") {
        None
    } else {
        Some(line.trim().to_string())
    }
}

/// The world files named by `paths`: files as given, folders searched
/// recursively for `*.toml`, sorted.
fn collect(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = vec![];
    for p in paths {
        let meta = std::fs::metadata(p)
            .map_err(|e| format!("{}: cannot read ({e}); check the path", p.display()))?;
        if meta.is_dir() {
            let mut found = vec![];
            walk(p, &mut found)?;
            found.sort();
            if found.is_empty() {
                return Err(format!(
                    "{}: no world files (*.toml) in this folder",
                    p.display()
                ));
            }
            files.extend(found);
        } else {
            files.push(p.clone());
        }
    }
    Ok(files)
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: cannot read the folder ({e})", dir.display()))?;
    for entry in entries {
        let entry =
            entry.map_err(|e| format!("{}: cannot read the folder ({e})", dir.display()))?;
        let path = entry.path();
        if path.is_dir() {
            walk(&path, out)?;
        } else if path.extension().is_some_and(|x| x == "toml") {
            out.push(path);
        }
    }
    Ok(())
}

fn print_line(r: &WorldResult) {
    let horizon = r
        .horizon
        .map_or("L = -".to_string(), |l| format!("L = {l}"));
    println!(
        "{} {}  {horizon}  {:.2} s  {}",
        if r.passed { "PASS" } else { "FAIL" },
        r.file,
        r.seconds,
        r.summary
    );
}

/// `smcplan test`.
pub fn run(args: &TestArgs) -> u8 {
    let files = match collect(&args.paths) {
        Ok(f) => args.shard.unwrap_or(Shard::WHOLE).select(f),
        Err(m) => {
            eprintln!("error: {m}");
            return EXIT_BAD_INPUT;
        }
    };
    if args.list {
        for f in &files {
            println!("{}", f.display());
        }
        return EXIT_OK;
    }
    let jobs = match args.jobs {
        Some(0) => {
            eprintln!("error: --jobs 0: give at least 1");
            return EXIT_BAD_INPUT;
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
    .min(files.len());
    let interrupt = crate::common::interrupt_flag();
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    // Results by index, and how many of them have been printed (in file order).
    let done: Mutex<(Vec<Option<WorldResult>>, usize)> = Mutex::new((vec![None; files.len()], 0));
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(path) = files.get(i) else { break };
                let result = test_world(path, &interrupt);
                let mut guard = done.lock().unwrap_or_else(|e| e.into_inner());
                let (results, printed) = &mut *guard;
                results[i] = Some(result);
                while let Some(Some(r)) = results.get(*printed) {
                    print_line(r);
                    *printed += 1;
                }
            });
        }
    });
    let total = started.elapsed().as_secs_f64();
    let (results, _) = done.into_inner().unwrap_or_else(|e| e.into_inner());
    let results: Vec<WorldResult> = results.into_iter().flatten().collect();
    let failures = results.iter().filter(|r| !r.passed).count();
    let shard = args
        .shard
        .map_or(String::new(), |s| format!(" (shard {s})"));
    println!(
        "{}: {} world{}{shard}, {} passed, {failures} failed, in {total:.2} s",
        if failures == 0 { "ok" } else { "FAILED" },
        results.len(),
        if results.len() == 1 { "" } else { "s" },
        results.len() - failures
    );
    if let Some(path) = &args.junit {
        let xml = junit(&results, total);
        if !crate::common::write_output(path, &xml.into_bytes()) {
            return EXIT_BAD_INPUT;
        }
    }
    if failures == 0 {
        EXIT_OK
    } else {
        EXIT_FAILED
    }
}

/// The JUnit XML report.
fn junit(results: &[WorldResult], total: f64) -> String {
    let failures = results.iter().filter(|r| !r.passed).count();
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str(&format!(
        "<testsuites tests=\"{}\" failures=\"{failures}\" errors=\"0\" time=\"{total:.3}\">\n",
        results.len()
    ));
    out.push_str(&format!(
        "  <testsuite name=\"smcplan\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" skipped=\"0\" time=\"{total:.3}\">\n",
        results.len()
    ));
    for r in results {
        let open = format!(
            "    <testcase name=\"{}\" classname=\"smcplan\" file=\"{}\" time=\"{:.3}\"",
            escape(&r.name),
            escape(&r.file),
            r.seconds
        );
        if r.passed {
            out.push_str(&format!("{open}/>\n"));
        } else {
            out.push_str(&format!(
                "{open}>\n      <failure message=\"{}\">{}</failure>\n    </testcase>\n",
                escape(&r.summary),
                escape(&r.report)
            ));
        }
    }
    out.push_str("  </testsuite>\n</testsuites>\n");
    out
}

/// Escapes text for XML content and attribute values; drops the characters
/// XML 1.0 cannot carry at all.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_covers_markup_and_control_characters() {
        assert_eq!(
            escape("a<b>&\"c\"'\n\u{1}"),
            "a&lt;b&gt;&amp;&quot;c&quot;&apos;&#10;"
        );
    }

    #[test]
    fn expectations_parse_and_refuse_contradictions() {
        let v: toml::Value = toml::from_str::<toml::Table>("status = \"unsat\"")
            .unwrap()
            .into();
        assert_eq!(
            parse_expect(&v).unwrap(),
            Expectation {
                status: Status::Unsat,
                satisfied: None
            }
        );
        let v: toml::Value = toml::from_str::<toml::Table>("verdict = \"violated\"")
            .unwrap()
            .into();
        assert_eq!(
            parse_expect(&v).unwrap(),
            Expectation {
                status: Status::Sat,
                satisfied: Some(false)
            }
        );
        let v: toml::Value =
            toml::from_str::<toml::Table>("status = \"unsat\"\nverdict = \"violated\"")
                .unwrap()
                .into();
        assert!(parse_expect(&v).unwrap_err().starts_with(".verdict"));
        let v: toml::Value = toml::from_str::<toml::Table>("stauts = \"sat\"")
            .unwrap()
            .into();
        assert!(parse_expect(&v).unwrap_err().starts_with(".stauts"));
    }
}
