//! Robustness ρ of an executed run, in metres: how far the run is from
//! violating its mission and its safety facts, signed so that ρ > 0 exactly
//! when the verdict ([`crate::verdict`]) says satisfied.
//!
//! ρ is the minimum of two parts:
//!
//! - **the mission**: the quantitative semantics of ψ
//!   ([`crate::ltl::robustness_on_lasso`]) on the executed lasso the verdict
//!   judges (the same samples, loop and passes). Atom `r in A` scores the
//!   signed Euclidean distance of r's position to A's boundary, positive
//!   inside ([`signed_distance`]; obstacles are areas too); a count atom
//!   scores the k-th largest of its robots' scores (see [`atom_score`]);
//! - **the safety facts** of every physics step ([`crate::sim::checks`]):
//!   the smallest footprint clearance to the obstacles and to the workspace
//!   boundary, and the smallest ∞-norm separation minus ε.
//!
//! **Sign and ties.** The Boolean verdict decides, the numbers measure: a
//! score whose sign disagrees with its Boolean fact (a distance of exactly 0,
//! a point within [`crate::world::REGION_TOLERANCE`] outside a region, which
//! counts as inside) is moved to ±[`SIGN_FLOOR`]. So every atom score is
//! non-zero with the sign of [`Atom::holds`] (on [`World::in_area`]), the
//! mission's ρ has the sign of the verdict's `mission_holds` (see the
//! semantics' module), and ρ is never 0. Safety facts that are no distance —
//! a contact the physics resolved while parry still measures a positive
//! clearance, a state or input bound exceeded — count as violated by
//! [`SIGN_FLOOR`]: ρ ≤ −[`SIGN_FLOOR`] whenever the verdict lists a
//! violation, and ρ ≥ [`SIGN_FLOOR`] otherwise.
//!
//! `true`, `false` and "past the end of a run without a loop" score ±B, B
//! the workspace diagonal (no distance in the workspace is longer; atom
//! scores are clamped to it), so that ρ is always a finite number.

use crate::ltl::{robustness_on_lasso, AreaRef, Atom, Cmp};
use crate::sim::{Execution, Violated};
use crate::world::geometry::Polygon;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// The smallest magnitude of a score (m): a fact that holds scores at least
/// this, one that fails at most minus this, whatever its distance says.
pub const SIGN_FLOOR: f64 = 1e-12;

/// The robustness of one executed run (metres).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Robustness {
    /// ρ: the minimum of `mission` and `safety`; > 0 exactly when the run
    /// is satisfied.
    pub value: f64,
    /// The mission ψ's robustness on the executed lasso.
    pub mission: f64,
    /// The safety facts' robustness over every physics step.
    pub safety: f64,
    /// What sets ρ, in words (`the mission`, `r1's clearance to obstacle o1`).
    pub limited_by: String,
}

/// The robustness of `execution` on `world`; see the module documentation.
pub fn robustness(world: &World, execution: &Execution) -> Robustness {
    let mission = mission_profile(world, execution)[0];
    let (safety, what) = safety(world, execution);
    let (value, limited_by) = if mission <= safety {
        (mission, "the mission".to_string())
    } else {
        (safety, what)
    };
    Robustness {
        value,
        mission,
        safety,
        limited_by,
    }
}

/// The mission's robustness from every executed sample on (index s: on the
/// suffix of the executed lasso from sample s), in metres.
pub fn mission_profile(world: &World, execution: &Execution) -> Vec<f64> {
    let len = execution.samples();
    let positions: Vec<Vec<[f64; 2]>> = (0..len)
        .map(|s| {
            (0..world.robots.len())
                .map(|i| execution.sample_position(i, s))
                .collect()
        })
        .collect();
    let top = bound(world);
    robustness_on_lasso(
        &world.formula,
        len,
        execution.schedule.loop_position,
        top,
        &mut |t, a| atom_score(world, &positions[t], a),
    )
}

/// B: the workspace diagonal (m), the bound on every score.
pub fn bound(world: &World) -> f64 {
    let [x0, x1, y0, y1] = world.workspace;
    (x1 - x0).hypot(y1 - y0).max(1.0)
}

/// `s` moved to ±[`SIGN_FLOOR`] when its sign disagrees with `holds`.
fn signed_as(s: f64, holds: bool) -> f64 {
    if holds {
        s.max(SIGN_FLOOR)
    } else {
        s.min(-SIGN_FLOOR)
    }
}

/// Robot `i`'s score for being in `area`: the signed distance to its
/// boundary, clamped to ±B, with the sign of [`World::in_area`].
fn inside_score(world: &World, area: AreaRef, p: [f64; 2]) -> f64 {
    let polygon = match area {
        AreaRef::Region(r) => &world.regions[r].polygon,
        AreaRef::Obstacle(o) => &world.obstacles[o].polygon,
    };
    let top = bound(world);
    signed_as(
        signed_distance(polygon, p).clamp(-top, top),
        world.in_area(area, p),
    )
}

/// The score of atom `a` with the robots at `positions` (m).
///
/// `r in A` is r's [`signed_distance`] to A. `count(R in A) cmp k` ranks the
/// robots' scores s₁ ≥ s₂ ≥ … ≥ sₙ (s₀ = B, sₙ₊₁ = −B): at least k inside
/// is s_k > 0, at most k is −s_{k+1} > 0, so `>= k` scores s_k, `> k`
/// s_{k+1}, `<= k` −s_{k+1}, `< k` −s_k, `== k` the smaller of `>= k` and
/// `<= k`, `!= k` the larger of `< k` and `> k`. The result has the sign of
/// [`Atom::holds`].
pub fn atom_score(world: &World, positions: &[[f64; 2]], a: &Atom) -> f64 {
    let holds = a.holds(|i, area| world.in_area(area, positions[i]));
    let s = match a {
        Atom::In { robot, area } => inside_score(world, *area, positions[*robot]),
        Atom::Count {
            robots,
            area,
            cmp,
            bound: k,
        } => {
            let top = bound(world);
            let mut s: Vec<f64> = robots
                .iter()
                .map(|&i| inside_score(world, *area, positions[i]))
                .collect();
            s.sort_by(|x, y| y.total_cmp(x));
            let kth = |j: usize| match j {
                0 => top,
                j if j > s.len() => -top,
                j => s[j - 1],
            };
            let k = *k;
            match cmp {
                Cmp::Ge => kth(k),
                Cmp::Gt => kth(k + 1),
                Cmp::Le => -kth(k + 1),
                Cmp::Lt => -kth(k),
                Cmp::Eq => kth(k).min(-kth(k + 1)),
                Cmp::Ne => (-kth(k)).max(kth(k + 1)),
            }
        }
    };
    signed_as(s, holds)
}

/// The signed Euclidean distance of `p` to the boundary of the convex
/// `polygon` (m): positive inside, negative outside.
pub fn signed_distance(polygon: &Polygon, p: [f64; 2]) -> f64 {
    let depth = polygon.depth(p);
    if depth >= 0.0 {
        // Inside a convex polygon the nearest boundary point lies on the
        // nearest edge line.
        return depth;
    }
    let n = polygon.vertices.len();
    -(0..n)
        .map(|k| segment_distance(p, polygon.vertices[k], polygon.vertices[(k + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Euclidean distance of `p` to the segment `a`–`b`.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// The safety facts' robustness and the fact that sets it.
fn safety(world: &World, execution: &Execution) -> (f64, String) {
    let report = &execution.safety;
    let mut terms: Vec<(f64, String)> = vec![];
    for r in &report.robots {
        if let Some(e) = &r.min_obstacle_clearance {
            terms.push((
                e.value,
                format!("{}'s clearance to obstacle {}", r.name, e.against),
            ));
        }
        let e = &r.min_workspace_clearance;
        terms.push((
            e.value,
            format!("{}'s clearance to the workspace boundary", r.name),
        ));
    }
    if let Some(e) = &report.min_separation {
        terms.push((
            e.value - world.epsilon,
            format!("the separation of {} minus ε", e.against),
        ));
    }
    for v in &report.violations {
        // The violation's own measure where it is a distance; a contact at a
        // positive clearance and a bound are no distance: −SIGN_FLOOR.
        let margin = match &v.what {
            Violated::Obstacle { .. } | Violated::Workspace | Violated::Overlap { .. } => {
                v.worst.min(-SIGN_FLOOR)
            }
            Violated::Separation { .. } => (v.worst - v.limit).min(-SIGN_FLOOR),
            Violated::StateBound { .. } | Violated::InputBound { .. } => -SIGN_FLOOR,
        };
        terms.push((margin, format!("{}: {}", v.robot, v.what_in_words())));
    }
    let top = bound(world);
    let (value, what) = terms
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((top, "nothing".into()));
    (
        signed_as(value.clamp(-top, top), report.violations.is_empty()),
        what,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distance_of_a_square() {
        let sq = Polygon::from_box([0.0, 2.0, 0.0, 2.0]);
        assert!((signed_distance(&sq, [1.0, 0.5]) - 0.5).abs() < 1e-12);
        assert!((signed_distance(&sq, [3.0, 1.0]) + 1.0).abs() < 1e-12);
        // Off a corner: the Euclidean distance, not the largest edge violation.
        assert!((signed_distance(&sq, [3.0, 3.0]) + 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(signed_distance(&sq, [2.0, 1.0]), 0.0);
    }

    #[test]
    fn scores_take_the_sign_of_the_fact() {
        assert_eq!(signed_as(0.0, true), SIGN_FLOOR);
        assert_eq!(signed_as(0.0, false), -SIGN_FLOOR);
        assert_eq!(signed_as(-1e-10, true), SIGN_FLOOR);
        assert_eq!(signed_as(0.3, true), 0.3);
        assert_eq!(signed_as(-0.3, false), -0.3);
    }
}
