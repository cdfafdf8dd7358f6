//! Validation campaigns: one plan executed in many seeded trials under an
//! uncertainty model ([`crate::sim::uncertainty`]), each judged with its
//! robustness ρ ([`crate::robustness`]), and a summary of them all — what
//! `smcplan validate` prints.
//!
//! Trial i runs with seed S + i and draws everything from it, so any trial
//! replays alone (`smcplan run` with the record's `run_args`). Trials are
//! independent, so they run in parallel on any number of threads and the
//! records, kept in index order, do not depend on how many ran at once.
//!
//! The summary is a function of the records alone ([`summarize`]): a
//! campaign split into parts (by index) and put back together gives the same
//! summary as the whole. The satisfaction rate's 95 % confidence interval is
//! Wilson's score interval ([`wilson`]).
//!
//! [`figure`] draws the empirical distribution of ρ; [`file`] is the result
//! file and the merge of shard files.

pub mod falsify;
pub mod figure;
pub mod file;
pub mod repair;

use crate::plan::Plan;
use crate::sim::{execute, Execution, RobotDraw, SimError, SimOptions};
use crate::verdict::{verdict, Verdict};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// z for a two-sided 95 % interval: the 0.975 quantile of the standard normal.
pub const Z95: f64 = 1.959_963_984_540_054;

/// How many of the lowest-ρ trials the summary names.
pub const WORST: usize = 5;

/// The first thing that went wrong in a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirstViolation {
    /// What, in words (a safety fault or a failing conjunct of ψ).
    pub what: String,
    /// When (s), if a moment explains it.
    pub time: Option<f64>,
}

/// One trial of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Its index i, from 0.
    pub index: usize,
    /// Its seed, S + i.
    pub seed: u64,
    /// What each robot drew (mass, gain, start offset).
    pub draws: Vec<RobotDraw>,
    /// Whether the run satisfies the mission and every safety check.
    pub satisfied: bool,
    /// Its robustness ρ (m).
    pub robustness: f64,
    /// What sets ρ.
    pub limited_by: String,
    /// The largest ∞-norm distance (m) of any robot from its planned
    /// trajectory, at any physics step: what a repaired plan's margin must
    /// absorb (`validate --repair`).
    pub tracking_error: f64,
    /// The earliest fault or failing conjunct; `None` when satisfied.
    pub first_violation: Option<FirstViolation>,
    /// The arguments of `smcplan run` that replay it to the same result.
    pub run_args: Vec<String>,
}

/// A confidence interval of the satisfaction rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// How it is computed (`wilson`: Wilson's score interval).
    pub method: String,
    /// Its confidence level (0.95).
    pub level: f64,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

/// The distribution of ρ over the trials (m); quantiles interpolate
/// linearly between order statistics (Hyndman and Fan's type 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RhoSummary {
    /// The smallest ρ.
    pub min: f64,
    /// The 5 % quantile.
    pub q05: f64,
    /// The 25 % quantile.
    pub q25: f64,
    /// The median.
    pub median: f64,
    /// The 75 % quantile.
    pub q75: f64,
    /// The 95 % quantile.
    pub q95: f64,
    /// The largest ρ.
    pub max: f64,
    /// The mean.
    pub mean: f64,
}

/// A trial among the lowest ρ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// Its index.
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// Its ρ (m).
    pub robustness: f64,
    /// Whether it satisfied.
    pub satisfied: bool,
}

/// What a campaign found, from its records alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Trials run.
    pub trials: usize,
    /// Trials satisfied.
    pub satisfied: usize,
    /// satisfied / trials.
    pub rate: f64,
    /// The 95 % confidence interval of the rate.
    pub interval: Interval,
    /// ρ over the trials; `None` without trials.
    pub robustness: Option<RhoSummary>,
    /// Up to [`WORST`] trials of lowest ρ, lowest first (ties by index).
    pub worst: Vec<Worst>,
}

/// Wilson's score interval for `successes` of `n` at normal quantile `z`:
/// unlike the normal approximation it stays inside [0, 1] and is not empty
/// at 0 or n successes. `(0, 1)` for n = 0.
pub fn wilson(successes: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (successes as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The `q` quantile of sorted `v` (type 7).
fn quantile(v: &[f64], q: f64) -> f64 {
    let h = (v.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// The summary of `records` (in any order: it sorts what it needs).
pub fn summarize(records: &[TrialRecord]) -> Summary {
    let n = records.len();
    let satisfied = records.iter().filter(|r| r.satisfied).count();
    let (low, high) = wilson(satisfied, n, Z95);
    let mut rho: Vec<f64> = records.iter().map(|r| r.robustness).collect();
    rho.sort_by(f64::total_cmp);
    let robustness = (!rho.is_empty()).then(|| RhoSummary {
        min: rho[0],
        q05: quantile(&rho, 0.05),
        q25: quantile(&rho, 0.25),
        median: quantile(&rho, 0.5),
        q75: quantile(&rho, 0.75),
        q95: quantile(&rho, 0.95),
        max: rho[n - 1],
        mean: rho.iter().sum::<f64>() / n as f64,
    });
    Summary {
        trials: n,
        satisfied,
        rate: if n == 0 {
            0.0
        } else {
            satisfied as f64 / n as f64
        },
        interval: Interval {
            method: "wilson".into(),
            level: 0.95,
            low,
            high,
        },
        robustness,
        worst: lowest(records, WORST)
            .into_iter()
            .map(|r| Worst {
                index: r.index,
                seed: r.seed,
                robustness: r.robustness,
                satisfied: r.satisfied,
            })
            .collect(),
    }
}

/// The `k` records of lowest ρ, lowest first (ties by index).
pub fn lowest(records: &[TrialRecord], k: usize) -> Vec<&TrialRecord> {
    let mut sorted: Vec<&TrialRecord> = records.iter().collect();
    sorted.sort_by(|a, b| {
        a.robustness
            .total_cmp(&b.robustness)
            .then(a.index.cmp(&b.index))
    });
    sorted.truncate(k);
    sorted
}

/// The seed of trial `index` of a campaign seeded `seed`.
pub fn trial_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_add(index as u64)
}

/// Executes trial `index` (seed `trial_seed(base.seed, index)`) and judges it.
pub fn execute_trial(
    world: &World,
    plan: &Plan,
    base: &SimOptions,
    index: usize,
) -> Result<(Execution, Verdict), SimError> {
    let options = SimOptions {
        seed: trial_seed(base.seed, index),
        ..base.clone()
    };
    let execution = execute(world, plan, &options)?;
    let verdict = verdict(world, &execution);
    Ok((execution, verdict))
}

/// The record of a judged trial; `run_args` are the arguments that replay it.
pub fn record(
    index: usize,
    execution: &Execution,
    verdict: &Verdict,
    run_args: Vec<String>,
) -> TrialRecord {
    TrialRecord {
        index,
        seed: execution.options.seed,
        draws: execution.draws.clone(),
        satisfied: verdict.satisfied(),
        robustness: verdict.robustness.value,
        limited_by: verdict.robustness.limited_by.clone(),
        tracking_error: execution
            .safety
            .robots
            .iter()
            .map(|r| r.max_tracking_error.value)
            .fold(0.0, f64::max),
        first_violation: first_violation(verdict),
        run_args,
    }
}

/// The earliest safety fault or failing conjunct (one without a moment last).
fn first_violation(v: &Verdict) -> Option<FirstViolation> {
    let faults = v.violations.iter().map(|x| FirstViolation {
        what: format!("{}: {}", x.robot, x.what_in_words()),
        time: Some(x.start),
    });
    let conjuncts = v
        .conjuncts
        .iter()
        .filter(|c| !c.holds)
        .map(|c| FirstViolation {
            what: match &c.detail {
                Some(d) => format!("`{}` fails: {d}", c.text),
                None => format!("`{}` fails", c.text),
            },
            time: c.time,
        });
    faults
        .chain(conjuncts)
        .min_by(|a, b| {
            let key = |t: Option<f64>| t.unwrap_or(f64::INFINITY);
            key(a.time).total_cmp(&key(b.time))
        })
        .or_else(|| {
            (!v.mission_holds).then(|| FirstViolation {
                what: "the mission fails on the executed run".into(),
                time: None,
            })
        })
}

/// Runs the trials numbered `indices` (all of `0..trials`, or one shard's
/// part of them) on `jobs` threads and returns their records in the order
/// of `indices`; `run_args(seed)` gives a trial's replay arguments and
/// `done()` is called after each trial (for a progress bar). The first
/// error (an interrupt, a plan that does not fit) stops the campaign.
pub fn run(
    world: &World,
    plan: &Plan,
    base: &SimOptions,
    indices: &[usize],
    jobs: usize,
    run_args: &(dyn Fn(u64) -> Vec<String> + Sync),
    done: &(dyn Fn() + Sync),
) -> Result<Vec<TrialRecord>, SimError> {
    let trials = indices.len();
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<TrialRecord, SimError>>>> = Mutex::new(vec![None; trials]);
    let failed = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, trials.max(1)) {
            scope.spawn(|| loop {
                let slot = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = indices.get(slot) else { break };
                if failed.load(Ordering::Relaxed) {
                    break;
                }
                let result = execute_trial(world, plan, base, i)
                    .map(|(x, v)| record(i, &x, &v, run_args(x.options.seed)));
                if result.is_err() {
                    failed.store(true, Ordering::Relaxed);
                }
                // A worker that panicked poisons the lock; its panic ends
                // the scope anyway, so the slots are not read then.
                if let Ok(mut s) = slots.lock() {
                    s[slot] = Some(result);
                }
                done();
            });
        }
    });
    let slots = slots
        .into_inner()
        .map_err(|_| SimError::BadOptions("a trial's thread panicked".into()))?;
    let mut out = Vec::with_capacity(trials);
    for slot in slots {
        match slot {
            Some(Ok(r)) => out.push(r),
            Some(Err(e)) => return Err(e),
            // Left undone only after another trial failed.
            None => {}
        }
    }
    if out.len() < trials {
        return Err(SimError::Interrupted);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_known_values() {
        // 40 of 40: the lower bound is 40 / (40 + z²) ≈ 0.9124.
        let (lo, hi) = wilson(40, 40, Z95);
        assert!((lo - 40.0 / (40.0 + Z95 * Z95)).abs() < 1e-12 && hi == 1.0);
        // 5 of 10: centred on 0.5, [0.2366, 0.7634].
        let (lo, hi) = wilson(5, 10, Z95);
        assert!((lo - 0.236_593).abs() < 1e-5 && (hi - 0.763_407).abs() < 1e-5);
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.25), 2.0);
        assert!((quantile(&v, 0.05) - 1.2).abs() < 1e-12);
        assert_eq!(quantile(&[7.0], 0.95), 7.0);
    }
}
