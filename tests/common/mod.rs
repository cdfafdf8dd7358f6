//! Helpers shared by the integration tests (each test file that needs them
//! says `mod common;`): running the binary ([`run`]), the world texts more
//! than one file writes ([`worlds`]), the tests' own LTL oracle
//! ([`oracle`]), hand-made plans and folder listings.

// Each test file is its own crate and uses only part of these helpers, so
// what one file leaves unused is not dead.
#![allow(dead_code)]

pub mod oracle;
pub mod run;
pub mod worlds;

use smcplan::plan::RobotPlan;
use smcplan::World;
use std::path::Path;

/// A hand-made plan for robot `robot` of a single-integrator world: straight
/// moves through `points` (one per sample), then at rest at the last point
/// (the loop); cells and labels computed from the world.
pub fn robot_plan(world: &World, robot: usize, points: &[[f64; 2]]) -> RobotPlan {
    let dt = world.robots[robot].dt;
    let mut points = points.to_vec();
    points.push(*points.last().expect("a point"));
    RobotPlan {
        name: world.robots[robot].name.clone(),
        states: points.iter().map(|p| p.to_vec()).collect(),
        inputs: points
            .windows(2)
            .map(|w| vec![(w[1][0] - w[0][0]) / dt, (w[1][1] - w[0][1]) / dt])
            .collect(),
        positions: points.clone(),
        cells: points
            .iter()
            .map(|&p| world.cell_at(p).expect("free space"))
            .collect(),
        labels: points
            .iter()
            .map(|&p| {
                world
                    .labels_at(p)
                    .iter()
                    .map(|&r| world.regions[r].name.clone())
                    .collect()
            })
            .collect(),
    }
}

/// The names of the files in `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("the directory is readable")
        .map(|e| {
            e.expect("a readable directory entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}
