//! `--shard I/N` of `test` and `bench`: the shards of a folder of worlds or
//! of the benchmark rows are disjoint and together are the unsharded list, in
//! its order; each shard of `test` writes its own JUnit file with its own
//! worlds; bad shards are refused with exit 2.

mod common;

use common::run::smcplan;
use std::path::Path;

/// The non-empty lines of `smcplan ARGS`'s stdout, after checking exit 0.
fn listed(args: &[&str]) -> Vec<String> {
    let run = smcplan(args);
    assert_eq!(run.code, Some(0), "{args:?}: {}", run.stderr);
    run.stdout
        .lines()
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect()
}

/// The shards `1/n ..= n/n` of `base` interleave back into the whole list:
/// item p of the whole is in shard p mod n + 1, in order.
fn assert_partition(base: &[&str], n: usize) {
    let whole = listed(base);
    assert!(!whole.is_empty(), "{base:?} lists nothing");
    let parts: Vec<Vec<String>> = (1..=n)
        .map(|i| {
            let shard = format!("{i}/{n}");
            let mut args = base.to_vec();
            args.extend(["--shard", &shard]);
            listed(&args)
        })
        .collect();
    let mut rebuilt = vec![];
    for p in 0..whole.len() {
        let part = &parts[p % n];
        rebuilt.push(part[p / n].clone());
    }
    assert_eq!(rebuilt, whole, "{base:?} in {n} shards");
    let total: usize = parts.iter().map(Vec::len).sum();
    assert_eq!(total, whole.len(), "{base:?}: shards hold extra items");
}

#[test]
fn test_shards_partition_the_shipped_worlds() {
    for n in [1, 2, 3] {
        assert_partition(&["test", "worlds", "--list"], n);
    }
    let whole = listed(&["test", "worlds", "--list"]);
    assert!(whole.iter().all(|w| w.ends_with(".toml")), "{whole:?}");
}

#[test]
fn bench_shards_partition_the_rows() {
    for n in [2, 5] {
        assert_partition(&["bench", "--list"], n);
    }
    // More shards than rows: the empty shards are no error.
    let run = smcplan([
        "bench",
        "--list",
        "--filter",
        "cross/N=2/k=2",
        "--shard",
        "2/3",
    ]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert!(run.stdout.trim().is_empty(), "{}", run.stdout);
    assert!(
        run.stderr.contains("shard 2/3 holds none"),
        "{}",
        run.stderr
    );
}

#[test]
fn each_test_shard_writes_its_own_junit_file() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let expect = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/worlds/expect");
    let expect = expect.to_str().expect("a UTF-8 path");
    let mut seen = vec![];
    for i in 1..=2 {
        let junit = dir.path().join(format!("junit-{i}.xml"));
        let shard = format!("{i}/2");
        let run = smcplan([
            "test",
            expect,
            "--shard",
            &shard,
            "--junit",
            junit.to_str().expect("a UTF-8 path"),
        ]);
        assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
        assert!(
            run.stdout.contains(&format!("(shard {shard})")),
            "{}",
            run.stdout
        );
        let xml = std::fs::read_to_string(&junit).expect("the shard's JUnit file");
        let doc = roxmltree::Document::parse(&xml).expect("well-formed JUnit XML");
        let files: Vec<String> = doc
            .descendants()
            .filter(|n| n.has_tag_name("testcase"))
            .map(|n| n.attribute("file").unwrap_or_default().to_string())
            .collect();
        assert_eq!(
            files,
            listed(&["test", expect, "--list", "--shard", &shard]),
            "{xml}"
        );
        seen.extend(files);
    }
    seen.sort();
    let mut all = listed(&["test", expect, "--list"]);
    all.sort();
    assert_eq!(seen, all);
}

#[test]
fn bad_shards_are_refused() {
    for bad in ["0/2", "3/2", "1/0", "x", "1-2"] {
        for cmd in [&["test", "worlds", "--list"][..], &["bench", "--list"][..]] {
            let mut args = cmd.to_vec();
            args.extend(["--shard", bad]);
            let run = smcplan(&args);
            assert_eq!(run.code, Some(2), "{args:?}: {}", run.stderr);
            assert!(run.stderr.contains("shard"), "{args:?}: {}", run.stderr);
        }
    }
}
