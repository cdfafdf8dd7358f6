//! The serde shapes of a world file: one `Raw*` struct per TOML table, with
//! unknown keys refused so that a misspelt key is an error rather than a
//! silently ignored setting. Nothing here is checked yet; the sibling modules
//! turn these shapes into the [`World`](crate::world::World)'s parts.

use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWorld {
    pub(super) workspace: RawWorkspace,
    #[serde(default)]
    pub(super) obstacle: Vec<RawArea>,
    #[serde(default)]
    pub(super) region: Vec<RawArea>,
    #[serde(default)]
    pub(super) robot: Vec<RawRobot>,
    pub(super) mission: RawMission,
    #[serde(default)]
    pub(super) planner: RawPlanner,
    /// What `smcplan test` expects of this world (checked there, not here:
    /// planning ignores it, so that the same file also plans and runs).
    #[serde(default)]
    #[allow(dead_code)]
    pub(super) expect: Option<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWorkspace {
    pub(super) bounds: [f64; 4],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawArea {
    pub(super) name: String,
    #[serde(rename = "box")]
    pub(super) rect: Option<[f64; 4]>,
    pub(super) polygon: Option<Vec<[f64; 2]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobot {
    pub(super) name: String,
    pub(super) start: Option<[f64; 2]>,
    pub(super) start_state: Option<Vec<f64>>,
    pub(super) dynamics: RawDynamics,
    pub(super) u_max: f64,
    pub(super) x_max: f64,
    pub(super) footprint: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDynamics {
    pub(super) integrators: Option<i64>,
    #[serde(rename = "A")]
    pub(super) a: Option<Vec<Vec<f64>>>,
    #[serde(rename = "B")]
    pub(super) b: Option<Vec<Vec<f64>>>,
    pub(super) position: Option<[i64; 2]>,
    pub(super) dt: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMission {
    pub(super) epsilon: f64,
    pub(super) formula: String,
    #[serde(default)]
    pub(super) propositions: BTreeMap<String, String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlanner {
    pub(super) max_horizon: Option<i64>,
    pub(super) timeout_s: Option<f64>,
    pub(super) margin: Option<f64>,
    pub(super) dwell: Option<i64>,
    #[serde(rename = "loop")]
    pub(super) loop_end: Option<String>,
}
