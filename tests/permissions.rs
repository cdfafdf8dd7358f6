//! Every file smcplan writes gets the permissions a shell redirect would
//! give it: 0666 less the umask (0644 under umask 022), not a temporary
//! file's private 0600. One world goes through `plan --out`, `run --log`,
//! `render -o`, `test --junit` and `bench --csv`, each under umask 022.
#![cfg(unix)]

use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::Command;

const WORLD: &str = "tests/worlds/expect/reach-strip.toml";

/// Runs `smcplan ARGS` under umask 022 and asserts it succeeded.
fn smcplan_under_umask_022(args: &[&str]) {
    let bin = env!("CARGO_BIN_EXE_smcplan");
    let output = Command::new("sh")
        .arg("-c")
        .arg("umask 022 && exec \"$0\" \"$@\"")
        .arg(bin)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sh runs");
    assert!(
        output.status.success(),
        "smcplan {args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path)
        .unwrap_or_else(|e| panic!("{} exists: {e}", path.display()))
        .permissions()
        .mode()
        & 0o777
}

#[test]
fn every_output_is_0644_under_umask_022() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let (plan, log, svg, junit, csv) = (
        out("plan.json"),
        out("run.mcap"),
        out("run.svg"),
        out("junit.xml"),
        out("bench.csv"),
    );
    smcplan_under_umask_022(&["plan", WORLD, "--out", &plan]);
    smcplan_under_umask_022(&["run", WORLD, "--plan", &plan, "--log", &log]);
    smcplan_under_umask_022(&["render", &log, "-o", &svg]);
    smcplan_under_umask_022(&["test", WORLD, "--junit", &junit]);
    smcplan_under_umask_022(&["bench", WORLD, "--repeat", "1", "--csv", &csv]);
    for file in [&plan, &log, &svg, &junit, &csv] {
        assert_eq!(mode(Path::new(file)), 0o644, "{file}");
    }
    // Only the five outputs: no temporary file is left beside them.
    assert_eq!(std::fs::read_dir(dir.path()).expect("list").count(), 5);
}
