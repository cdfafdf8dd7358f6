//! World texts that more than one test file needs, and the folder a test
//! writes one into with a plan beside it; one copy each, so a change to the
//! format is made once.

use super::robot_plan;
use super::run::{smcplan_in, Run};
use smcplan::{Plan, World};
use std::path::{Path, PathBuf};

/// The folder of the shipped worlds, `worlds/`.
pub fn shipped_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds")
}

/// A shipped world file, `worlds/FILE`.
pub fn shipped(file: &str) -> PathBuf {
    shipped_dir().join(file)
}

/// A shipped world, loaded.
pub fn load_shipped(file: &str) -> World {
    World::from_file(shipped(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// A small valid world that the bad-input tests edit one line of. The two
/// robots differ in their bounds and in the order of their dynamics keys so
/// that every line of robot `r1` is unique.
pub const GOOD: &str = r#"# a small valid world that the bad-input cases edit
[workspace]
bounds = [0, 6, 0, 3]

[[obstacle]]
name = "o1"
box = [1, 2, 0, 2.4]

[[region]]
name = "p1"
box = [0, 1, 2, 3]

[[region]]
name = "goal"
polygon = [[5, 1.5], [6, 1.5], [6, 2.5], [5, 2.5]]

[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { integrators = 2, dt = 0.5 }
u_max = 0.2
x_max = 1.0

[[robot]]
name = "r2"
start = [0.5, 1.0]
dynamics = { dt = 0.5, integrators = 2 }
u_max = 0.3
x_max = 1.5

[mission]
epsilon = 0.2
formula = "F (r1 in goal) & G !(r1 in o1)"

[planner]
max_horizon = 30
"#;

/// [`GOOD`] with the single occurrence of `from` replaced by `to`.
pub fn edit(from: &str, to: &str) -> String {
    assert_eq!(
        GOOD.matches(from).count(),
        1,
        "`{from}` must occur once in GOOD"
    );
    GOOD.replacen(from, to, 1)
}

/// The corner world: a block in the south-west corner of a 3 × 3 workspace,
/// a goal in the north-east, and `r1`, velocity-driven (one integrator),
/// west of the block; the tests that use it vary what else it holds.
pub struct Corner<'a> {
    /// A region `home` west of the block, after the goal.
    pub home: bool,
    /// A second robot, `r2`, velocity-driven, in the south-east.
    pub r2: bool,
    /// The `[mission]` table's lines after `epsilon`: the formula and any
    /// propositions.
    pub mission: &'a str,
}

impl Corner<'_> {
    pub fn text(&self) -> String {
        let mut text = String::from(
            r#"[workspace]
bounds = [0, 3, 0, 3]

[[obstacle]]
name = "block"
box = [1, 2, 0, 2]

[[region]]
name = "goal"
box = [2, 3, 2.5, 3]
"#,
        );
        if self.home {
            text.push_str(
                r#"
[[region]]
name = "home"
box = [0, 1, 1, 2]
"#,
            );
        }
        text.push_str(
            r#"
[[robot]]
name = "r1"
start = [0.5, 1.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 2.0
x_max = 1.0
"#,
        );
        if self.r2 {
            text.push_str(
                r#"
[[robot]]
name = "r2"
start = [2.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 2.0
x_max = 1.0
"#,
            );
        }
        text.push_str("\n[mission]\nepsilon = 0.2\n");
        text.push_str(self.mission);
        text.push('\n');
        text
    }
}

/// A safe plan for a two-robot [`Corner`]: r1 goes up, then east into the
/// goal; r2 waits.
pub fn corner_plan(world: &World) -> Plan {
    let r1 = robot_plan(world, 0, &[[0.5, 1.5], [0.5, 2.3], [1.5, 2.6], [2.4, 2.75]]);
    let r2 = robot_plan(world, 1, &[[2.5, 0.5]; 4]);
    Plan {
        horizon: 4,
        loop_start: Some(4),
        dt: 0.5,
        robots: vec![r1, r2],
    }
}

/// A temporary folder holding a world file and a checked plan for it.
pub struct Setup {
    pub dir: tempfile::TempDir,
    pub world: PathBuf,
    pub plan: PathBuf,
}

/// Writes `text`, a two-robot [`Corner`], as `corner.toml` and its
/// [`corner_plan`] (verified first) as `plan.json` into a new folder.
pub fn corner_setup(text: &str) -> Setup {
    let dir = tempfile::tempdir().expect("temporary directory");
    let world_path = dir.path().join("corner.toml");
    std::fs::write(&world_path, text).expect("write world");
    let world = World::from_file(&world_path).expect("world loads");
    let plan = corner_plan(&world);
    smcplan::plan::verify(&world, &plan).expect("a valid plan");
    let plan_path = dir.path().join("plan.json");
    std::fs::write(&plan_path, serde_json::to_string(&plan).expect("json")).expect("write plan");
    Setup {
        dir,
        world: world_path,
        plan: plan_path,
    }
}

impl Setup {
    /// `smcplan run WORLD --plan PLAN --log NAME EXTRA…` in the folder: the
    /// run and the log's path.
    pub fn run_logged(&self, name: &str, extra: &[&str]) -> (Run, PathBuf) {
        let log = self.dir.path().join(name);
        let mut args = vec![
            "run",
            self.world.to_str().expect("utf-8 path"),
            "--plan",
            self.plan.to_str().expect("utf-8 path"),
            "--log",
            log.to_str().expect("utf-8 path"),
        ];
        args.extend_from_slice(extra);
        (smcplan_in(args, self.dir.path()), log)
    }
}
