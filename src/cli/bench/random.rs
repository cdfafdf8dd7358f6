//! `bench --random N --seed S`: missions drawn by
//! [`smcplan::world::random`], timed like the tables, and their summary.
//!
//! The tables time three families of mission; users write any operator
//! nested in any way. Random missions over all operators on small worlds
//! find the shapes the search answers slowly or wrongly, and `--emit DIR`
//! writes each drawn world file so that a bad one can be rerun with `plan`
//! and given to other planners.

use super::row::{Row, Status};
use crate::common::write_output;
use smcplan::world::random::{world_text, Draw};
use std::path::Path;

/// The instance name of mission `index` of `seed`.
pub fn name(seed: u64, index: usize) -> String {
    format!("random/s={seed}/{index}")
}

/// The file name `--emit` gives an instance: its name with `/` and `=`
/// replaced, `random-s7-3.toml`.
fn file_name(instance: &str) -> String {
    format!("{}.toml", instance.replace('/', "-").replace("s=", "s"))
}

/// The world texts of missions `0..count` of `seed`, with their names.
pub fn missions(
    count: usize,
    seed: u64,
    robots: Option<usize>,
    depth: usize,
) -> Vec<(String, String)> {
    (0..count)
        .map(|i| {
            let name = name(seed, i);
            let text = world_text(seed, i as u64, &name, Draw { robots, depth });
            (name, text)
        })
        .collect()
}

/// Writes each mission's world file into `dir` (created if missing);
/// false, after saying why, when one cannot be written.
pub fn emit(dir: &Path, missions: &[(String, String)]) -> bool {
    if let Err(e) = std::fs::create_dir_all(dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return false;
    }
    missions
        .iter()
        .all(|(name, text)| write_output(&dir.join(file_name(name)), text.as_bytes()))
}

/// The title above the rows.
pub fn title(count: usize, seed: u64, robots: Option<usize>, depth: usize) -> String {
    let robots = robots.map_or_else(|| "1-3".to_string(), |r| r.to_string());
    format!("Random missions: {count} of seed {seed}, {robots} robots, depth {depth}")
}

/// The summary line: missions answered (sat and re-checked, or unsat) within
/// `budget_s` seconds, the median and worst time over every row that has
/// one, and the count of each status.
pub fn summary(rows: &[Row], budget_s: f64) -> String {
    let answered = rows
        .iter()
        .filter(|r| {
            (r.solved() || r.status == Status::Unsat)
                && r.total_seconds.is_some_and(|t| t <= budget_s)
        })
        .count();
    let mut times: Vec<f64> = rows.iter().filter_map(|r| r.total_seconds).collect();
    times.sort_by(f64::total_cmp);
    let count = |s: Status| rows.iter().filter(|r| r.status == s).count();
    let seconds = |t: Option<&f64>| t.map_or_else(|| "-".to_string(), |t| format!("{t:.3} s"));
    format!(
        "random: {answered}/{} answered within {budget_s} s; median {}, worst {}; {} sat, {} unsat, {} unknown, {} failed",
        rows.len(),
        seconds(times.get(times.len().saturating_sub(1) / 2)),
        seconds(times.last()),
        count(Status::Sat),
        count(Status::Unsat),
        count(Status::Unknown),
        count(Status::Failed),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emitted_names_are_plain_file_names() {
        assert_eq!(file_name(&name(7, 3)), "random-s7-3.toml");
    }
}
