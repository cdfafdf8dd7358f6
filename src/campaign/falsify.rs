//! Falsification: a search of the uncertainty box for the trial of lowest
//! robustness ρ, by the cross-entropy method, within a budget of executions.
//!
//! The box is every robot's mass factor and actuator gain in [1 − R, 1 + R]
//! and start offset in [−D, D]² (the dimensions whose option is on). Each
//! generation draws a population from independent normal distributions per
//! dimension (clamped to the box; a start that is not in free space is pulled
//! towards the planned one until it is), executes it, and refits the
//! distributions to the lowest-ρ quarter (the elites). The distributions
//! start wide (σ = half the box's width), so that clamping puts many early
//! candidates on the box's faces and corners, where the extremes of ρ often
//! lie (a gain at its lowest, a mass at its highest). With disturbance
//! forces on, a candidate's forces come from its seed: half of each later
//! generation reuses the seed of the lowest ρ so far (the forces that hurt
//! most), the other half gets new seeds.
//!
//! Everything is drawn from the campaign's seed (its own stream), and the
//! candidates of a generation are executed in index order whatever the
//! number of threads, so a falsification is as reproducible as a campaign.
//! Each evaluation's record carries `run_args` with `--draws`, the drawn
//! parameters as JSON, so that `smcplan run` replays it alone.

use super::{record, trial_seed, TrialRecord};
use crate::plan::Plan;
use crate::sim::uncertainty::{generator, start_is_free};
use crate::sim::{execute, RobotDraw, SimError, SimOptions};
use crate::verdict::verdict;
use crate::world::World;
use rand_distr::{Distribution, StandardNormal};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The random stream of the falsifier's own draws.
const STREAM: u64 = 7;

/// One dimension of the box: robot, which parameter, range.
#[derive(Debug, Clone, Copy)]
struct Dimension {
    robot: usize,
    what: Parameter,
    low: f64,
    high: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Parameter {
    Mass,
    Gain,
    StartX,
    StartY,
}

/// The box of `options` for `world`.
fn dimensions(world: &World, options: &SimOptions) -> Vec<Dimension> {
    let mut out = vec![];
    for robot in 0..world.robots.len() {
        let mut add = |what, r: f64, centre: f64| {
            if r > 0.0 {
                out.push(Dimension {
                    robot,
                    what,
                    low: centre - r,
                    high: centre + r,
                });
            }
        };
        add(
            Parameter::Mass,
            options.mass_error * crate::sim::ROBOT_MASS,
            crate::sim::ROBOT_MASS,
        );
        add(Parameter::Gain, options.gain_error, 1.0);
        add(Parameter::StartX, options.start_error, 0.0);
        add(Parameter::StartY, options.start_error, 0.0);
    }
    out
}

/// The draws of point `x` of the box (nominal where a dimension is off),
/// with every start moved into free space.
fn draws_at(world: &World, plan: &Plan, dims: &[Dimension], x: &[f64]) -> Vec<RobotDraw> {
    let mut out: Vec<RobotDraw> = world
        .robots
        .iter()
        .map(|r| RobotDraw {
            name: r.name.clone(),
            mass: crate::sim::ROBOT_MASS,
            gain: 1.0,
            start_offset: [0.0, 0.0],
        })
        .collect();
    for (d, &v) in dims.iter().zip(x) {
        let draw = &mut out[d.robot];
        match d.what {
            Parameter::Mass => draw.mass = v,
            Parameter::Gain => draw.gain = v,
            Parameter::StartX => draw.start_offset[0] = v,
            Parameter::StartY => draw.start_offset[1] = v,
        }
    }
    for i in 0..out.len() {
        let mut offset = out[i].start_offset;
        let mut tries = 0;
        while !start_is_free(world, plan, i, offset, &out[..i]) && tries < 60 {
            offset = [offset[0] / 2.0, offset[1] / 2.0];
            tries += 1;
        }
        out[i].start_offset = if tries < 60 { offset } else { [0.0, 0.0] };
    }
    out
}

/// What a falsification found.
#[derive(Debug, Clone)]
pub struct Falsification {
    /// Every evaluation, by index.
    pub records: Vec<TrialRecord>,
    /// Candidates per generation.
    pub population: usize,
    /// Generations run.
    pub generations: usize,
    /// The searched dimensions, as `robot.parameter` names.
    pub dimensions: Vec<String>,
}

/// Searches the box of `base` for the lowest ρ within `budget` executions on
/// `jobs` threads; `run_args(seed, draws)` gives an evaluation's replay
/// arguments, `done()` is called after each.
pub fn falsify(
    world: &World,
    plan: &Plan,
    base: &SimOptions,
    budget: usize,
    jobs: usize,
    run_args: &(dyn Fn(u64, &[RobotDraw]) -> Vec<String> + Sync),
    done: &(dyn Fn() + Sync),
) -> Result<Falsification, SimError> {
    let dims = dimensions(world, base);
    let population = (budget / 5).clamp(4, 20).min(budget.max(1));
    let elites = population.div_ceil(4);
    let mut rng = generator(base.seed, STREAM);
    let mut mean: Vec<f64> = dims.iter().map(|d| (d.low + d.high) / 2.0).collect();
    let mut sigma: Vec<f64> = dims.iter().map(|d| (d.high - d.low) / 2.0).collect();
    let mut records: Vec<TrialRecord> = vec![];
    let mut generations = 0;
    while records.len() < budget {
        let start = records.len();
        let size = population.min(budget - start);
        let best_seed = records
            .iter()
            .min_by(|a, b| a.robustness.total_cmp(&b.robustness))
            .map(|r| r.seed);
        let mut candidates = vec![];
        for j in 0..size {
            let x: Vec<f64> = dims
                .iter()
                .enumerate()
                .map(|(k, d)| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    (mean[k] + sigma[k] * z).clamp(d.low, d.high)
                })
                .collect();
            let index = start + j;
            let seed = match best_seed {
                Some(s) if base.noise_sigma > 0.0 && j % 2 == 1 => s,
                _ => trial_seed(base.seed, index),
            };
            candidates.push((index, seed, x));
        }
        let mut evaluated = evaluate(world, plan, base, &dims, &candidates, jobs, run_args, done)?;
        generations += 1;
        // Refit to the elites of this generation.
        let mut order: Vec<usize> = (0..evaluated.len()).collect();
        order.sort_by(|&a, &b| {
            evaluated[a]
                .robustness
                .total_cmp(&evaluated[b].robustness)
                .then(a.cmp(&b))
        });
        let best: Vec<&Vec<f64>> = order
            .iter()
            .take(elites)
            .map(|&i| &candidates[i].2)
            .collect();
        for k in 0..dims.len() {
            let m = best.iter().map(|x| x[k]).sum::<f64>() / best.len() as f64;
            let var = best.iter().map(|x| (x[k] - m).powi(2)).sum::<f64>() / best.len() as f64;
            let floor = 1e-3 * (dims[k].high - dims[k].low);
            mean[k] = m;
            sigma[k] = (0.3 * sigma[k] + 0.7 * var.sqrt()).max(floor);
        }
        records.append(&mut evaluated);
    }
    let names = ["mass", "gain", "start_x", "start_y"];
    Ok(Falsification {
        records,
        population,
        generations,
        dimensions: dims
            .iter()
            .map(|d| {
                let what = match d.what {
                    Parameter::Mass => names[0],
                    Parameter::Gain => names[1],
                    Parameter::StartX => names[2],
                    Parameter::StartY => names[3],
                };
                format!("{}.{what}", world.robots[d.robot].name)
            })
            .collect(),
    })
}

/// Executes `candidates` (index, seed, point) on `jobs` threads; the records
/// in candidate order.
#[allow(clippy::too_many_arguments)]
fn evaluate(
    world: &World,
    plan: &Plan,
    base: &SimOptions,
    dims: &[Dimension],
    candidates: &[(usize, u64, Vec<f64>)],
    jobs: usize,
    run_args: &(dyn Fn(u64, &[RobotDraw]) -> Vec<String> + Sync),
    done: &(dyn Fn() + Sync),
) -> Result<Vec<TrialRecord>, SimError> {
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<TrialRecord, SimError>>>> =
        Mutex::new(vec![None; candidates.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, candidates.len().max(1)) {
            scope.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                let Some((index, seed, x)) = candidates.get(j) else {
                    break;
                };
                let draws = draws_at(world, plan, dims, x);
                let options = SimOptions {
                    seed: *seed,
                    draws: Some(draws.clone()),
                    ..base.clone()
                };
                let result = execute(world, plan, &options).map(|execution| {
                    let v = verdict(world, &execution);
                    record(*index, &execution, &v, run_args(*seed, &draws))
                });
                // A worker that panicked poisons the lock; its panic ends the
                // scope anyway, so the slots are not read then.
                if let Ok(mut s) = slots.lock() {
                    s[j] = Some(result);
                }
                done();
            });
        }
    });
    let slots = slots
        .into_inner()
        .map_err(|_| SimError::BadOptions("an evaluation's thread panicked".into()))?;
    slots
        .into_iter()
        .map(|s| s.unwrap_or(Err(SimError::Interrupted)))
        .collect()
}
