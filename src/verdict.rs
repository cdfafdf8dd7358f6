//! The verdict on an execution: the mission ψ evaluated by direct LTL
//! semantics ([`crate::ltl::holds_on_lasso`]) on the executed trajectory —
//! labelled from the executed positions at the plan's sample times, with the
//! plan's loop — together with the safety facts of every physics step
//! ([`crate::sim::checks`]).
//!
//! The executed lasso is the prefix, the `loops` extra passes of the loop,
//! and then the last pass again forever. When ψ fails, each top-level
//! conjunct of ψ is evaluated alone, and the failing ones are named with the
//! moment that explains them (when a `G φ` first broke, that an `F φ` never
//! happened, that a `G F φ` does not recur in the loop).

use crate::ltl::{holds_on_lasso, Atom, Formula, Vocabulary};
use crate::robustness::{robustness, Robustness};
use crate::sim::{Execution, Extreme, RobotFacts, Violated, Violation};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::fmt;

/// One top-level conjunct of ψ on the executed lasso.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Conjunct {
    /// Its position among the top-level conjuncts, from 1.
    pub index: usize,
    /// The conjunct as text (`F (r1 in goal)`).
    pub text: String,
    /// Whether it holds on the executed lasso.
    pub holds: bool,
    /// When it fails: why, in words.
    pub detail: Option<String>,
    /// When it fails: the moment that explains it (s), if there is one.
    pub time: Option<f64>,
}

/// The verdict on one execution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// The world's name.
    pub world: String,
    /// The mission ψ as written in the world file.
    pub mission: String,
    /// Whether ψ holds on the executed lasso.
    pub mission_holds: bool,
    /// Every top-level conjunct of ψ and whether it holds.
    pub conjuncts: Vec<Conjunct>,
    /// Every safety fault over the whole execution, by start time.
    pub violations: Vec<Violation>,
    /// Per-robot figures: clearances, tracking error, loop-closure error.
    pub robots: Vec<RobotFacts>,
    /// Smallest ∞-norm distance between two robots.
    pub min_separation: Option<Extreme>,
    /// Samples of the executed lasso.
    pub samples: usize,
    /// The executed sample the lasso loops back to, if it has a loop.
    pub loop_sample: Option<usize>,
    /// Extra passes of the loop executed.
    pub loops: usize,
    /// Seconds between samples.
    pub dt: f64,
    /// Seconds per physics step.
    pub physics_step: f64,
    /// Simulated seconds.
    pub duration: f64,
    /// How far the run is from failing, in metres: > 0 exactly when
    /// [`Verdict::satisfied`] (see [`crate::robustness`]). Zero when read from
    /// a log written before it was recorded.
    #[serde(default)]
    pub robustness: Robustness,
}

impl Verdict {
    /// Whether ψ holds on the executed lasso and no safety fact was violated.
    pub fn satisfied(&self) -> bool {
        self.mission_holds && self.violations.is_empty()
    }

    /// The first failing conjunct of ψ, if any.
    pub fn failed_conjunct(&self) -> Option<&Conjunct> {
        self.conjuncts.iter().find(|c| !c.holds)
    }
}

/// The verdict on `execution` of a plan for `world`.
pub fn verdict(world: &World, execution: &Execution) -> Verdict {
    let word = ExecutedWord::new(world, execution);
    let vocabulary = vocabulary(world);
    let mut parts = vec![];
    conjuncts(&world.formula, &mut parts);
    let mission_holds = word.holds_from(&world.formula, 0);
    let conjuncts = parts
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let holds = word.holds_from(f, 0);
            let (detail, time) = if holds {
                (None, None)
            } else {
                let (d, t) = word.explain(f, &vocabulary);
                (Some(d), t)
            };
            Conjunct {
                index: i + 1,
                text: show(f, &vocabulary),
                holds,
                detail,
                time,
            }
        })
        .collect();
    Verdict {
        world: world.name.clone(),
        mission: world.formula_text.clone(),
        mission_holds,
        conjuncts,
        violations: execution.safety.violations.clone(),
        robots: execution.safety.robots.clone(),
        min_separation: execution.safety.min_separation.clone(),
        samples: execution.samples(),
        loop_sample: execution.schedule.loop_position,
        loops: execution.options.loops,
        dt: execution.dt,
        physics_step: execution.step,
        duration: execution.duration(),
        robustness: robustness(world, execution),
    }
}

/// The names of a world, for printing formulas.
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

/// The top-level conjuncts of `f`, left to right.
fn conjuncts<'f>(f: &'f Formula, out: &mut Vec<&'f Formula>) {
    match f {
        Formula::And(a, b) => {
            conjuncts(a, out);
            conjuncts(b, out);
        }
        other => out.push(other),
    }
}

/// The executed lasso of region labels.
struct ExecutedWord<'w> {
    world: &'w World,
    /// Executed positions per robot per sample.
    positions: Vec<Vec<[f64; 2]>>,
    len: usize,
    loop_start: Option<usize>,
    dt: f64,
}

impl<'w> ExecutedWord<'w> {
    fn new(world: &'w World, execution: &Execution) -> Self {
        let len = execution.samples();
        let positions: Vec<Vec<[f64; 2]>> = (0..world.robots.len())
            .map(|i| (0..len).map(|s| execution.sample_position(i, s)).collect())
            .collect();
        ExecutedWord {
            world,
            positions,
            len,
            loop_start: execution.schedule.loop_position,
            dt: execution.dt,
        }
    }

    fn atom(&self, t: usize, a: &Atom) -> bool {
        a.holds(|i, area| self.world.in_area(area, self.positions[i][t]))
    }

    /// Whether `f` holds at position `t` of the lasso: on the suffix from
    /// `t`, itself a lasso (rotated when `t` lies inside the loop).
    fn holds_from(&self, f: &Formula, t: usize) -> bool {
        let n = self.len;
        // The suffix from t, as (length, loop start, where its positions wrap
        // back to: position i ≥ n − t is old position k + i − (n − t)).
        let (len, loop_start, wrap) = match self.loop_start {
            // t, …, n−1, k, …, t−1, then back to t.
            Some(k) if t > k => (n - k, Some(0), k),
            Some(k) => (n - t, Some(k - t), 0),
            None => (n - t, None, 0),
        };
        let map = |i: usize| if i < n - t { t + i } else { wrap + i - (n - t) };
        holds_on_lasso(f, len, loop_start, &mut |i, a| self.atom(map(i), a))
    }

    /// Why a conjunct that fails at 0 fails, and when.
    fn explain(&self, f: &Formula, v: &Vocabulary) -> (String, Option<f64>) {
        let time = |t: usize| t as f64 * self.dt;
        let loop_range = |k: usize| {
            format!(
                "samples {k}–{} (t = {:.2}–{:.2} s)",
                self.len - 1,
                time(k),
                time(self.len - 1)
            )
        };
        match f {
            // G φ
            Formula::Release(a, body) if **a == Formula::False => {
                if let Formula::Until(b, inner) = &**body {
                    if **b == Formula::True {
                        // G F φ
                        let text = show(inner, v);
                        let Some(k) = self.loop_start else {
                            return (
                                format!("`{text}` cannot recur forever on a run without a loop"),
                                None,
                            );
                        };
                        let last = (0..self.len).rev().find(|&t| self.holds_from(inner, t));
                        return match last {
                            Some(t) => (
                                format!(
                                    "`{text}` never holds in the loop, {}; it last held at sample {t} (t = {:.2} s)",
                                    loop_range(k),
                                    time(t)
                                ),
                                Some(time(t)),
                            ),
                            None => (format!("`{text}` holds at no executed sample"), None),
                        };
                    }
                }
                let text = show(body, v);
                match (0..self.len).find(|&t| !self.holds_from(body, t)) {
                    Some(0) => (
                        format!("`{text}` fails at the start (t = 0)"),
                        Some(0.0),
                    ),
                    Some(t) => (
                        format!(
                            "`{text}` first fails at sample {t} (t = {:.2} s); it held until t = {:.2} s",
                            time(t),
                            time(t - 1)
                        ),
                        Some(time(t)),
                    ),
                    None => (
                        format!("`{text}` held at every sample, but a run without a loop cannot show it holds forever"),
                        None,
                    ),
                }
            }
            // F φ
            Formula::Until(a, body) if **a == Formula::True => (
                format!("`{}` holds at no executed sample", show(body, v)),
                None,
            ),
            // φ U ψ
            Formula::Until(a, b) => {
                let (ta, tb) = (show(a, v), show(b, v));
                match (0..self.len).find(|&t| self.holds_from(b, t)) {
                    None => (format!("`{tb}` holds at no executed sample"), None),
                    Some(tb_at) => match (0..tb_at).find(|&t| !self.holds_from(a, t)) {
                        Some(t) => (
                            format!(
                                "`{ta}` fails at sample {t} (t = {:.2} s), before `{tb}` first holds at sample {tb_at}",
                                time(t)
                            ),
                            Some(time(t)),
                        ),
                        None => ("it does not hold at the start (t = 0)".into(), Some(0.0)),
                    },
                }
            }
            _ => ("it does not hold at the start (t = 0)".into(), Some(0.0)),
        }
    }
}

/// A formula as text, with `F` and `G` for `true U` and `false R`, and the
/// atoms as in world files.
fn show(f: &Formula, v: &Vocabulary) -> String {
    match f {
        Formula::True => "true".into(),
        Formula::False => "false".into(),
        Formula::Atom(_) => f.to_text(v),
        Formula::Not(a) => format!("!{}", operand(a, v)),
        Formula::Next(a) => format!("X {}", operand(a, v)),
        Formula::Until(a, b) if **a == Formula::True => format!("F {}", operand(b, v)),
        Formula::Release(a, b) if **a == Formula::False => format!("G {}", operand(b, v)),
        Formula::And(a, b) => format!("{} & {}", chain(a, v, true), chain(b, v, true)),
        Formula::Or(a, b) => format!("{} | {}", chain(a, v, false), chain(b, v, false)),
        Formula::Until(a, b) => format!("{} U {}", operand(a, v), operand(b, v)),
        Formula::Release(a, b) => format!("{} R {}", operand(a, v), operand(b, v)),
    }
}

/// An operand of `&` (`and`) or `|`: a chain of the same operator needs no
/// parentheses.
fn chain(f: &Formula, v: &Vocabulary, and: bool) -> String {
    match (f, and) {
        (Formula::And(..), true) | (Formula::Or(..), false) => show(f, v),
        _ => operand(f, v),
    }
}

/// `show` of an operand, parenthesised unless it is a constant or a prefix
/// operator over one.
fn operand(f: &Formula, v: &Vocabulary) -> String {
    let prefix = match f {
        Formula::True | Formula::False | Formula::Not(_) | Formula::Next(_) => true,
        Formula::Until(a, _) => **a == Formula::True,
        Formula::Release(a, _) => **a == Formula::False,
        _ => false,
    };
    if prefix {
        show(f, v)
    } else {
        format!("({})", show(f, v))
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.satisfied() {
            writeln!(
                f,
                "{}: SATISFIED: the mission holds on the executed run and every safety check passed",
                self.world
            )?;
        } else {
            let mut what = vec![];
            if !self.mission_holds {
                what.push("the mission fails on the executed run".to_string());
            }
            if !self.violations.is_empty() {
                what.push(format!(
                    "{} safety violation{}",
                    self.violations.len(),
                    if self.violations.len() == 1 { "" } else { "s" }
                ));
            }
            writeln!(f, "{}: VIOLATED: {}", self.world, what.join("; "))?;
        }
        writeln!(
            f,
            "  mission `{}`: {}",
            self.mission,
            if self.mission_holds { "holds" } else { "fails" }
        )?;
        let n = self.conjuncts.len();
        for c in self.conjuncts.iter().filter(|c| !c.holds) {
            write!(f, "    conjunct {} of {n}, `{}`, fails", c.index, c.text)?;
            match &c.detail {
                Some(d) => writeln!(f, ": {d}")?,
                None => writeln!(f)?,
            }
        }
        for v in &self.violations {
            writeln!(f, "  {}", describe(v, self.dt))?;
        }
        let r = &self.robustness;
        writeln!(
            f,
            "  robustness ρ = {} m, set by {} (mission {} m, safety {} m)",
            signed_metres(r.value),
            r.limited_by,
            signed_metres(r.mission),
            signed_metres(r.safety)
        )?;
        let loop_text = match self.loop_sample {
            Some(k) => format!(
                "looping back to sample {k}, after {} extra pass{} of the loop",
                self.loops,
                if self.loops == 1 { "" } else { "es" }
            ),
            None => "without a loop".into(),
        };
        writeln!(
            f,
            "  run: {} samples {} s apart, {loop_text}; {:.2} s simulated in physics steps of {} s",
            self.samples, self.dt, self.duration, self.physics_step
        )?;
        for r in &self.robots {
            let obstacle = match &r.min_obstacle_clearance {
                Some(e) => format!(
                    "min clearance {} m to obstacle {} at t = {:.2} s",
                    metres(e.value),
                    e.against,
                    e.time
                ),
                None => "no obstacles".into(),
            };
            let closure = match r.loop_closure_error {
                Some(e) => format!(", loop-closure error {e:.2e}"),
                None => String::new(),
            };
            writeln!(
                f,
                "  {}: {obstacle}, {} m to the workspace boundary at t = {:.2} s; max tracking error {:.2e} m at t = {:.2} s (at samples {:.2e} m){closure}",
                r.name,
                metres(r.min_workspace_clearance.value),
                r.min_workspace_clearance.time,
                r.max_tracking_error.value,
                r.max_tracking_error.time,
                r.max_sample_tracking_error,
            )?;
        }
        if let Some(e) = &self.min_separation {
            writeln!(
                f,
                "  min separation {:.4} m (∞-norm, {} at t = {:.2} s)",
                e.value, e.against, e.time
            )?;
        }
        Ok(())
    }
}

/// A length for people: 4 decimals, or 3 significant digits when tiny.
fn metres(v: f64) -> String {
    if v == 0.0 || v.abs() >= 1e-3 {
        format!("{v:.4}")
    } else {
        format!("{v:.2e}")
    }
}

/// A signed length for people: [`metres`] with its sign always shown.
fn signed_metres(v: f64) -> String {
    let text = metres(v);
    if v >= 0.0 {
        format!("+{text}")
    } else {
        text
    }
}

/// One violation in words: robot, what, when, how bad.
fn describe(v: &Violation, dt: f64) -> String {
    let what = v.what_in_words();
    let when = if v.start == v.end {
        format!("at t = {:.3} s", v.start)
    } else {
        format!("from t = {:.3} s to {:.3} s", v.start, v.end)
    };
    let samples = if v.between_samples {
        let s = v.after_sample;
        format!(
            ", between samples {s} and {} (t = {:.2}–{:.2} s)",
            s + 1,
            s as f64 * dt,
            (s + 1) as f64 * dt
        )
    } else {
        String::new()
    };
    let worst = match &v.what {
        Violated::Obstacle { .. } | Violated::Workspace | Violated::Overlap { .. } => {
            if v.worst < 0.0 {
                format!(
                    "; deepest penetration {:.2e} m at t = {:.3} s",
                    -v.worst, v.worst_time
                )
            } else if v.physical_contact {
                format!(
                    "; the physics stopped it {:.2e} m short at t = {:.3} s",
                    v.worst, v.worst_time
                )
            } else {
                format!("; touching at t = {:.3} s", v.worst_time)
            }
        }
        Violated::Separation { .. } => {
            format!("; closest {:.4} m at t = {:.3} s", v.worst, v.worst_time)
        }
        Violated::StateBound { .. } | Violated::InputBound { .. } => {
            format!(
                "; largest |value| {:.4} at t = {:.3} s",
                v.worst, v.worst_time
            )
        }
    };
    format!("{}: {what} {when}{samples}{worst}", v.robot)
}
