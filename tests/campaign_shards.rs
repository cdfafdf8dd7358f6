//! A campaign split into shards (`validate --shard I/N`, each a separate
//! process) and put back together with `merge` is the unsharded campaign,
//! byte for byte; shard files are untrusted: missing, repeated, mismatched
//! or damaged ones give exit 2 naming the file and write nothing, and as a
//! property, no damage makes `merge` crash or accept a changed campaign.

mod common;

use common::run::smcplan;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const WORLD: &str = "tests/worlds/expect/two-robots-swap.toml";
const TRIALS: &str = "7";

fn validate(dir: &Path, out: &str, extra: &[&str]) {
    let out = dir.join(out);
    let mut args = vec![
        "validate",
        WORLD,
        "--trials",
        TRIALS,
        "--seed",
        "11",
        "--noise",
        "0.4",
        "--mass-error",
        "0.2",
        "--keep-worst",
        "2",
        "--out",
        out.to_str().expect("a UTF-8 path"),
    ];
    let keep = dir.join("kept");
    args.extend(["--keep-dir", keep.to_str().expect("a UTF-8 path")]);
    args.extend(extra);
    let run = smcplan(&args);
    assert!(matches!(run.code, Some(0 | 1)), "{args:?}: {}", run.stderr);
}

/// The unsharded campaign and its three shards, made once: (folder, the
/// whole file's bytes, the shard files).
fn campaign() -> &'static (tempfile::TempDir, Vec<u8>, Vec<PathBuf>) {
    static MADE: OnceLock<(tempfile::TempDir, Vec<u8>, Vec<PathBuf>)> = OnceLock::new();
    MADE.get_or_init(|| {
        let dir = tempfile::tempdir().expect("a temporary folder");
        validate(dir.path(), "whole.json", &["--jobs", "2"]);
        let shards: Vec<PathBuf> = (1..=3)
            .map(|i| {
                let name = format!("shard-{i}.json");
                let shard = format!("{i}/3");
                validate(dir.path(), &name, &["--shard", &shard, "--jobs", "1"]);
                dir.path().join(name)
            })
            .collect();
        let whole = std::fs::read(dir.path().join("whole.json")).expect("the whole campaign");
        (dir, whole, shards)
    })
}

fn merge(files: &[&Path], out: &Path) -> common::run::Run {
    let mut args: Vec<String> = vec!["merge".into()];
    args.extend(files.iter().map(|f| f.display().to_string()));
    args.extend(["--out".into(), out.display().to_string()]);
    smcplan(&args)
}

#[test]
fn merged_shards_equal_the_unsharded_campaign() {
    let (dir, whole, shards) = campaign();
    let out = dir.path().join("merged.json");
    // In any order.
    let run = merge(&[&shards[2], &shards[0], &shards[1]], &out);
    assert!(matches!(run.code, Some(0 | 1)), "{}", run.stderr);
    let merged = std::fs::read(&out).expect("the merged file");
    assert_eq!(
        String::from_utf8_lossy(&merged),
        String::from_utf8_lossy(whole),
        "merge of 3 shards differs from the unsharded campaign"
    );
    // Each shard holds its own trials, and they differ from shard to shard.
    let trials: Vec<Vec<u64>> = shards
        .iter()
        .map(|s| {
            let v: serde_json::Value =
                serde_json::from_slice(&std::fs::read(s).expect("a shard")).expect("JSON");
            v["records"]
                .as_array()
                .expect("records")
                .iter()
                .map(|r| r["index"].as_u64().expect("an index"))
                .collect()
        })
        .collect();
    assert_eq!(trials, vec![vec![0, 3, 6], vec![1, 4], vec![2, 5]]);
}

#[test]
fn missing_repeated_and_foreign_shards_are_refused() {
    let (dir, _, shards) = campaign();
    let out = dir.path().join("refused.json");
    let run = merge(&[&shards[0], &shards[1]], &out);
    assert_eq!(run.code, Some(2));
    assert!(run.stderr.contains("shard 3/3 missing"), "{}", run.stderr);
    let run = merge(&[&shards[0], &shards[0], &shards[1], &shards[2]], &out);
    assert_eq!(run.code, Some(2));
    assert!(
        run.stderr.contains("give each shard once"),
        "{}",
        run.stderr
    );
    // A shard of another campaign (another uncertainty model).
    validate(
        dir.path(),
        "other-2.json",
        &["--shard", "2/3", "--gain-error", "0.1"],
    );
    let other = dir.path().join("other-2.json");
    let run = merge(&[&shards[0], &other, &shards[2]], &out);
    assert_eq!(run.code, Some(2));
    assert!(run.stderr.contains("other-2.json"), "{}", run.stderr);
    let run = merge(&[Path::new("no-such-shard.json")], &out);
    assert_eq!(run.code, Some(2));
    assert!(run.stderr.contains("no-such-shard.json"), "{}", run.stderr);
    assert!(!out.exists(), "a refused merge wrote its output");
}

/// Ways a file can be damaged on its way back from a cluster.
#[derive(Debug, Clone)]
enum Damage {
    Flip { at: usize, bit: u8 },
    Truncate { at: usize },
    CutOut { at: usize, len: usize },
    Insert { at: usize, bytes: Vec<u8> },
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Damage::Flip { at, bit }),
        any::<usize>().prop_map(|at| Damage::Truncate { at }),
        (any::<usize>(), 1usize..64).prop_map(|(at, len)| Damage::CutOut { at, len }),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..16)
        )
            .prop_map(|(at, bytes)| Damage::Insert { at, bytes }),
    ]
}

fn apply(d: &Damage, mut bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len();
    match d {
        Damage::Flip { at, bit } => bytes[at % n] ^= 1 << bit,
        Damage::Truncate { at } => bytes.truncate(at % n),
        Damage::CutOut { at, len } => {
            let at = at % n;
            bytes.drain(at..(at + len).min(n));
        }
        Damage::Insert { at, bytes: b } => {
            let at = at % (n + 1);
            bytes.splice(at..at, b.iter().copied());
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Damage to one shard file: `merge` exits 0, 1 or 2, never by a signal;
    /// on 2 it names the damaged file and writes nothing; when it accepts
    /// the files, the merge is still exactly the unsharded campaign.
    #[test]
    fn damaged_shards_are_refused_or_harmless(which in 0usize..3, d in damage()) {
        let (dir, whole, shards) = campaign();
        let scratch = tempfile::tempdir_in(dir.path()).expect("a temporary folder");
        let damaged = scratch.path().join("damaged.json");
        let bytes = std::fs::read(&shards[which]).expect("a shard");
        std::fs::write(&damaged, apply(&d, bytes)).expect("the damaged copy");
        let mut files: Vec<&Path> = shards.iter().map(PathBuf::as_path).collect();
        files[which] = &damaged;
        let out = scratch.path().join("merged.json");
        let run = merge(&files, &out);
        prop_assert!(matches!(run.code, Some(0..=2)), "{:?}: {}", run.code, run.stderr);
        if run.code == Some(2) {
            prop_assert!(run.stderr.contains("damaged.json"), "{}", run.stderr);
            prop_assert!(!out.exists());
        } else {
            let merged = std::fs::read(&out).expect("the merged file");
            prop_assert!(&merged == whole, "a damaged shard changed the campaign: {d:?}");
        }
    }
}
