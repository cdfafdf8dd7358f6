//! Why a mission has no plan: the [`Explanation`] of an `unsat` answer
//! (and of an `unknown` one, as far as it is known), built by [`explain`].
//!
//! "No plan up to horizon L" leaves a user to guess which part of ψ is to
//! blame. The explanation names it three ways:
//!
//! - a **core**: a set of ψ's top-level conjuncts, quoted as written
//!   ([`crate::ltl::conjuncts`]), that has no plan on its own up to the
//!   same horizon, made minimal by deletion as an irreducible infeasible
//!   subsystem is found: drop one conjunct, search again, keep it dropped
//!   while the rest still has no plan. The searches share what is left of
//!   the caller's time budget; when it runs out (or a search is unknown)
//!   the core is still unsatisfiable but [`Explanation::core_minimal`] is
//!   false;
//! - the **unreachable** regions: (robot, region) pairs named in ψ where
//!   no walk in the cell graph Adj from the robot's start cell enters a
//!   cell of the region, so no horizon helps;
//! - **all_horizons**: whether the core is proven to have no plan at any
//!   horizon, by the cell-graph refutations of `proof.rs` (reachability,
//!   invariants against eventualities); false unless proven.
//!
//! A subset the cell-graph refutation already proves needs no search, so
//! conflicts such as `F a & G !a` cost no solver time.

mod proof;

use super::{plan, Outcome, PlanOptions, Solved};
use crate::ltl::{conjuncts, Formula, Vocabulary};
use crate::world::World;
use proof::Reach;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Why there is no plan, as far as known.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Explanation {
    /// Top-level conjuncts of ψ, as written, with no plan together up to
    /// [`Explanation::horizon`]; empty when even `true` has none (the
    /// dynamics admit no lasso); `None` when no such set is known (an
    /// unknown answer that the cell graph does not refute).
    pub core: Option<Vec<String>>,
    /// Whether dropping any one conjunct of the core was shown to give a
    /// plan within the horizon (false when the time budget ran out first).
    pub core_minimal: bool,
    /// Regions named in ψ that a robot can never enter.
    pub unreachable: Vec<Unreachable>,
    /// Whether the core is proven to have no plan at any horizon.
    pub all_horizons: bool,
    /// The Boolean horizon up to which the core was searched.
    pub horizon: usize,
}

/// A region a robot can never enter: every path into it crosses an obstacle.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Unreachable {
    /// The robot's name.
    pub robot: String,
    /// The region's name.
    pub region: String,
}

/// Whether a set of conjuncts has a plan up to the horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    Plan,
    NoPlan,
    Unknown,
}

/// The explanation of `solved` (the answer of [`plan`] on `world` with
/// `options`), or `None` for a sat answer. The core's searches stop by
/// `budget` from now (and on the options' interrupt).
pub fn explain(
    world: &World,
    solved: &Solved,
    options: &PlanOptions,
    budget: Duration,
) -> Option<Explanation> {
    let searched = match solved.outcome {
        Outcome::Sat(_) => return None,
        Outcome::Unsat => true,
        Outcome::Unknown { .. } => false,
    };
    let deadline = Instant::now() + budget;
    let reach = Reach::new(world);
    let unreachable = reach
        .unreachable(&world.formula)
        .into_iter()
        .map(|(r, g)| Unreachable {
            robot: world.robots[r].name.clone(),
            region: world.regions[g].name.clone(),
        })
        .collect();
    let parts: Vec<(String, Formula)> = match conjuncts(&world.formula_text, &vocabulary(world)) {
        Ok(parts) => parts.into_iter().map(|c| (c.text, c.formula)).collect(),
        // The loader parsed the same text with the same names.
        Err(_) => vec![(world.formula_text.clone(), world.formula.clone())],
    };
    let horizon = solved.stats.horizon;
    let refuted = |set: &[usize]| reach.refutes(&conjunction(&parts, set));
    let all: Vec<usize> = (0..parts.len()).collect();
    let mut core = None;
    let mut minimal = false;
    if searched || refuted(&all) {
        let mut kept = all;
        minimal = searched;
        let mut i = 0;
        while i < kept.len() {
            let mut candidate = kept.clone();
            candidate.remove(i);
            let verdict = if refuted(&candidate) {
                Verdict::NoPlan
            } else if searched && Instant::now() < deadline {
                search(world, &parts, &candidate, options, horizon, deadline)
            } else {
                Verdict::Unknown
            };
            match verdict {
                Verdict::NoPlan => kept = candidate,
                Verdict::Plan => i += 1,
                Verdict::Unknown => {
                    minimal = false;
                    i += 1;
                }
            }
        }
        core = Some(kept);
    }
    let all_horizons = core.as_deref().is_some_and(refuted);
    Some(Explanation {
        core: core.map(|set| set.iter().map(|&k| parts[k].0.clone()).collect()),
        core_minimal: minimal,
        unreachable,
        all_horizons,
        horizon,
    })
}

/// The conjunction of the parts `set` (`true` when empty).
fn conjunction(parts: &[(String, Formula)], set: &[usize]) -> Formula {
    set.iter()
        .map(|&k| parts[k].1.clone())
        .reduce(|a, b| Formula::And(Box::new(a), Box::new(b)))
        .unwrap_or(Formula::True)
}

/// Whether the conjuncts `set` alone have a plan up to `horizon`, searched
/// until `deadline`.
fn search(
    world: &World,
    parts: &[(String, Formula)],
    set: &[usize],
    options: &PlanOptions,
    horizon: usize,
    deadline: Instant,
) -> Verdict {
    let mut sub = world.clone();
    sub.formula = conjunction(parts, set);
    sub.formula_text = set
        .iter()
        .map(|&k| format!("({})", parts[k].0))
        .collect::<Vec<_>>()
        .join(" & ");
    let options = PlanOptions {
        timeout: Some(deadline.saturating_duration_since(Instant::now())),
        budget_start: None,
        max_horizon: Some(horizon),
        record_certificates: false,
        ..options.clone()
    };
    match plan(&sub, &options).map(|s| s.outcome) {
        Ok(Outcome::Sat(_)) => Verdict::Plan,
        Ok(Outcome::Unsat) => Verdict::NoPlan,
        Ok(Outcome::Unknown { .. }) | Err(_) => Verdict::Unknown,
    }
}

/// The names of `world`, for splitting its mission.
fn vocabulary(world: &World) -> Vocabulary {
    Vocabulary {
        robots: world.robots.iter().map(|r| r.name.clone()).collect(),
        regions: world.regions.iter().map(|r| r.name.clone()).collect(),
        obstacles: world.obstacles.iter().map(|o| o.name.clone()).collect(),
        propositions: world
            .propositions
            .iter()
            .map(|p| (p.name.clone(), p.formula.clone()))
            .collect(),
    }
}

impl Explanation {
    /// The explanation in sentences, for people.
    pub fn sentences(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .unreachable
            .iter()
            .map(|u| {
                format!(
                    "{} can never reach {}: every path into it crosses an obstacle",
                    u.robot, u.region
                )
            })
            .collect();
        let scope = if self.all_horizons {
            "at any horizon".to_string()
        } else {
            format!("up to horizon {}", self.horizon)
        };
        let quoted = |c: &[String]| {
            c.iter()
                .map(|t| format!("`{t}`"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut sentence = match self.core.as_deref() {
            None => return out,
            Some([]) => format!("no plan exists even for the mission `true` {scope}: the robots cannot make any lasso"),
            Some([one]) => format!("the conjunct `{one}` alone has no plan {scope}"),
            Some(core) => format!(
                "these {} conjuncts conflict {scope}: {}",
                count_word(core.len()),
                quoted(core)
            ),
        };
        if !self.core_minimal {
            sentence.push_str(
                " (not shown minimal: the time budget ran out, or the search did not finish)",
            );
        }
        out.push(sentence);
        out
    }
}

fn count_word(n: usize) -> String {
    match n {
        2 => "two".into(),
        3 => "three".into(),
        4 => "four".into(),
        n => n.to_string(),
    }
}
