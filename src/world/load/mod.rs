//! Reading a world file: the TOML schema (`Raw*`, unknown keys refused) and
//! the validation that turns it into a [`World`] or a [`WorldError`] naming
//! the file, the place and the fix. The format is documented in
//! `docs/world-format.md`.
//!
//! [`load`] is the pipeline, its steps in the order they run; the checks it
//! calls live beside it:
//!
//! - `raw`: the serde shapes of the file;
//! - `ctx`: how errors are built (file, place, message) and TOML errors placed;
//! - `areas`: workspace bounds, obstacle and region shapes, start positions;
//! - `robot`: one robot's numbers, dynamics and start state;
//! - `mission`: names (one rule with the LTL lexer) and named propositions;
//! - `planner`: the `[planner]` settings;
//! - `warnings`: the non-fatal findings.

mod areas;
mod ctx;
mod mission;
mod planner;
mod raw;
mod robot;
mod warnings;

pub use robot::DEFAULT_FOOTPRINT;

use super::cells::decompose;
use super::geometry::Polygon;
use super::{World, WorldError};
use crate::ltl::{self, Vocabulary};
use ctx::{toml_error, Ctx};
use raw::RawWorld;

/// Parses and validates a world file's text.
pub(crate) fn load(text: &str, file: &str, name: &str) -> Result<World, WorldError> {
    let ctx = Ctx { file };
    let raw: RawWorld = toml::from_str(text).map_err(|e| toml_error(&ctx, text, &e))?;

    // Workspace.
    let ws = areas::workspace(&ctx, raw.workspace.bounds)?;

    // Obstacles and regions.
    let obstacles = areas::areas(&ctx, &raw.obstacle, "obstacle", ws)?;
    let regions = areas::areas(&ctx, &raw.region, "region", ws)?;

    // Robots (dynamics and start state; positions are checked against the
    // geometry once the cells exist).
    if raw.robot.is_empty() {
        return Err(ctx.err(
            "robot",
            "the world has no robot; add at least one [[robot]] table",
        ));
    }
    let mut robots = Vec::with_capacity(raw.robot.len());
    for (i, r) in raw.robot.iter().enumerate() {
        robots.push(robot::robot(&ctx, i, r)?);
    }

    // Names: formula syntax, then uniqueness across every kind.
    mission::names(&ctx, &raw)?;

    // Mission.
    let epsilon = ctx.positive(raw.mission.epsilon, "mission.epsilon", "epsilon")?;
    let mut vocabulary = Vocabulary {
        robots: raw.robot.iter().map(|r| r.name.clone()).collect(),
        regions: raw.region.iter().map(|a| a.name.clone()).collect(),
        obstacles: raw.obstacle.iter().map(|a| a.name.clone()).collect(),
        propositions: Vec::new(),
    };
    let propositions = mission::propositions(&ctx, &raw.mission.propositions, &mut vocabulary)?;
    let formula_text = raw.mission.formula.clone();
    let formula = ltl::parse(&formula_text, &vocabulary).map_err(|e| {
        ctx.err(
            format!("mission.formula, column {}", e.column),
            e.message.clone(),
        )
    })?;

    // Planner settings.
    let planner = planner::planner(&ctx, &raw.planner)?;
    if planner.dwell > 1 && formula.mentions_next() {
        return Err(ctx.err(
            "planner.dwell",
            format!(
                "dwell = {} holds each plan step for several samples, which changes the meaning of X (next); \
                 use dwell = 1 or write the mission without X",
                planner.dwell
            ),
        ));
    }

    // Cells.
    let obstacle_polygons: Vec<Polygon> = obstacles.iter().map(|a| a.polygon.clone()).collect();
    let region_polygons: Vec<Polygon> = regions.iter().map(|a| a.polygon.clone()).collect();
    let cells = decompose(ws, &obstacle_polygons, &region_polygons, planner.margin);
    if cells.is_empty() {
        return Err(ctx.err(
            "obstacle",
            "the obstacles cover the whole workspace, so no free space is left; remove or shrink obstacles",
        ));
    }

    // Only a lone robot's proposals are relaxed (`crate::search::relax`).
    let hulls = if robots.len() == 1 {
        super::cells::hulls(&cells, &obstacle_polygons, &region_polygons, planner.margin)
    } else {
        vec![]
    };
    let mut world = World {
        name: name.to_string(),
        path: None,
        source: text.to_string(),
        workspace: ws,
        obstacles,
        regions,
        robots,
        epsilon,
        formula,
        formula_text,
        propositions,
        planner,
        cells,
        hulls,
        warnings: Vec::new(),
    };

    areas::check_starts(&ctx, &world, &raw.robot)?;
    world.warnings = warnings::warnings(&world, &vocabulary);
    Ok(world)
}
