//! Plan repair (`validate --repair`): when a campaign fails its requirement,
//! the plan is made again with a larger planning margin δ — wide enough for
//! the tracking error the campaign measured — and, for teams, a larger
//! separation ε, and validated again, for a bounded number of rounds.
//!
//! The margin keeps the planned positions δ inside their cells, so a body
//! that strays by at most e from its plan stays clear when δ ≥ footprint + e;
//! two robots that each stray by e need ε + 2e between their plans. Each
//! round moves δ (and ε) toward that, by at most [`GROWTH`] a round. The
//! campaign's 95 % quantile of the per-trial tracking error stands for e: the
//! requirement is a rate, not a guarantee for every trial. Each round raises
//! δ (and ε) by at least [`MIN_STEP`], so repair ends: either a plan passes,
//! or the cells become too narrow for the margin and no plan is found.

use super::TrialRecord;
use crate::world::{World, WorldError};
use serde::{Deserialize, Serialize};

/// The least increase of δ and ε per round (m).
pub const MIN_STEP: f64 = 0.02;

/// The most δ and ε grow per round, as a factor.
pub const GROWTH: f64 = 1.5;

/// One round of repair: the margins it planned with and what it found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Round {
    /// 0 for the plan as given, then 1, 2, …
    pub round: usize,
    /// The planning margin δ (m).
    pub margin: f64,
    /// The separation ε (m).
    pub epsilon: f64,
    /// The planner's answer: `sat`, `unsat` or `unknown`.
    pub status: String,
    /// The plan's horizon, when one was found.
    pub horizon: Option<usize>,
    /// The satisfaction rate of the round's campaign.
    pub rate: Option<f64>,
    /// The lower bound of its 95 % interval.
    pub rate_low: Option<f64>,
    /// The lowest ρ of its trials (m).
    pub rho_min: Option<f64>,
    /// The 95 % quantile of its trials' tracking errors (m).
    pub tracking_q95: Option<f64>,
    /// Whether it met the requirement.
    pub passed: bool,
}

/// The 95 % quantile of the records' tracking errors (m); 0 without records.
pub fn tracking_q95(records: &[TrialRecord]) -> f64 {
    let mut e: Vec<f64> = records.iter().map(|r| r.tracking_error).collect();
    if e.is_empty() {
        return 0.0;
    }
    e.sort_by(f64::total_cmp);
    super::quantile(&e, 0.95)
}

/// The next round's (δ, ε) after a round that planned with (`margin`,
/// `epsilon`) and measured tracking error `tracking` (m); `epsilon0` is the
/// world's own ε, `footprint` the largest robot footprint, and ε grows only
/// for teams.
pub fn next_margins(
    margin: f64,
    epsilon: f64,
    epsilon0: f64,
    footprint: f64,
    tracking: f64,
    team: bool,
) -> (f64, f64) {
    // Toward what the tracking error asks for, but by at most GROWTH per
    // round: the largest errors are often far from any wall, and a margin
    // that jumps past the cells' width leaves no plan to validate.
    let margin = (footprint + tracking)
        .min(GROWTH * margin)
        .max(margin + MIN_STEP);
    let epsilon = if team {
        (epsilon0 + 2.0 * tracking)
            .min(GROWTH * epsilon)
            .max(epsilon + MIN_STEP)
    } else {
        epsilon
    };
    (margin, epsilon)
}

/// The world file `text` with `[planner] margin` and `[mission] epsilon`
/// replaced, as TOML: the repaired world, which a user can plan, run and
/// validate like any other.
pub fn with_margins(text: &str, margin: f64, epsilon: f64) -> Result<String, String> {
    let mut doc: toml::Table = text
        .parse()
        .map_err(|e| format!("the world file does not parse as TOML ({e})"))?;
    let table = |doc: &mut toml::Table, name: &str| -> Result<(), String> {
        let entry = doc
            .entry(name.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        entry
            .as_table_mut()
            .map(|_| ())
            .ok_or_else(|| format!("`{name}` is not a table"))
    };
    table(&mut doc, "planner")?;
    table(&mut doc, "mission")?;
    // Both were made tables just above.
    doc["planner"]
        .as_table_mut()
        .expect("planner is a table")
        .insert("margin".into(), toml::Value::Float(round_mm(margin)));
    doc["mission"]
        .as_table_mut()
        .expect("mission is a table")
        .insert("epsilon".into(), toml::Value::Float(round_mm(epsilon)));
    toml::to_string(&doc).map_err(|e| format!("cannot write the repaired world ({e})"))
}

/// Metres to a tenth of a millimetre, so the repaired file reads plainly.
fn round_mm(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

/// Loads a repaired world text (named like the original).
pub fn load(text: &str, world: &World) -> Result<World, WorldError> {
    let label = world
        .path
        .as_ref()
        .map_or_else(|| world.name.clone(), |p| p.display().to_string());
    World::from_toml_str(text, &format!("{label} (repaired)"), &world.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_grow_at_least_by_the_step_and_cover_the_tracking_error() {
        let (m, e) = next_margins(0.1, 0.2, 0.2, 0.05, 0.01, true);
        assert!((m - 0.12).abs() < 1e-12 && (e - 0.22).abs() < 1e-12);
        let (m, e) = next_margins(0.1, 0.2, 0.2, 0.05, 0.07, true);
        assert!((m - 0.12).abs() < 1e-12 && (e - 0.3).abs() < 1e-12);
        // By at most GROWTH.
        let (m, e) = next_margins(0.1, 0.2, 0.2, 0.05, 0.5, true);
        assert!((m - 0.15).abs() < 1e-12 && (e - 0.3).abs() < 1e-12);
        let (_, e) = next_margins(0.1, 0.2, 0.2, 0.05, 0.2, false);
        assert_eq!(e, 0.2);
    }

    #[test]
    fn repaired_text_sets_both_and_keeps_the_rest() {
        let text = "[workspace]\nbounds = [0, 1, 0, 1]\n[mission]\nepsilon = 0.2\nformula = \"F (r1 in a)\"\n";
        let out = with_margins(text, 0.123_45, 0.3).unwrap();
        let doc: toml::Table = out.parse().unwrap();
        assert_eq!(doc["planner"]["margin"].as_float(), Some(0.1235));
        assert_eq!(doc["mission"]["epsilon"].as_float(), Some(0.3));
        assert_eq!(doc["mission"]["formula"].as_str(), Some("F (r1 in a)"));
        assert!(with_margins("planner = 3\n", 0.1, 0.2).is_err());
    }
}
