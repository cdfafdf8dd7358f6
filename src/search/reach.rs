//! Earliest-arrival cuts: before a step's literals are used, each robot's
//! earliest arrival in each cell is tested alone, one small LP per cell and
//! step until it is reached.
//!
//! Every "robot i cannot be in cell j at step t" found this way is a sound
//! one-literal certificate, learnt up front instead of one SMC iteration
//! each; the same holds for the separation directions of pairs in the first
//! steps, where the start state still decides which side a robot is on.

use super::convex::{self, ConvexStats, Guard, LpOutcome};
use super::encode::Encoding;
use super::Stats;
use crate::world::World;
use std::time::Instant;

/// Earliest-arrival cuts: for each robot and cell, the steps at which the
/// robot alone cannot be in the cell, found one LP at a time until it can.
pub(super) struct ReachabilityCuts {
    enabled: bool,
    /// `reached[i][j]`: robot i was found able to be in cell j at some step.
    reached: Vec<Vec<bool>>,
    /// `separated[a][b][k]`: robots a < b were found able to be apart along direction k.
    separated: Vec<Vec<[bool; 4]>>,
    /// Cell-graph distance from each robot's start cell.
    hops: Vec<Vec<usize>>,
    /// Steps already examined.
    done: usize,
}

impl ReachabilityCuts {
    /// Nothing examined yet: only each robot's start cell is reached. With
    /// `enabled` false no cut is ever learnt.
    pub(super) fn new(world: &World, enabled: bool) -> Self {
        let n_cells = world.cells.len();
        let hops = (0..world.robots.len())
            .map(|i| {
                let mut d = vec![usize::MAX; n_cells];
                let s = world.start_cell(i);
                d[s] = 0;
                let mut queue = std::collections::VecDeque::from([s]);
                while let Some(c) = queue.pop_front() {
                    for &n in &world.cells[c].neighbours {
                        if d[n] == usize::MAX {
                            d[n] = d[c] + 1;
                            queue.push_back(n);
                        }
                    }
                }
                d
            })
            .collect();
        let mut reached = vec![vec![false; n_cells]; world.robots.len()];
        for (i, r) in reached.iter_mut().enumerate() {
            r[world.start_cell(i)] = true;
        }
        let n = world.robots.len();
        ReachabilityCuts {
            enabled,
            reached,
            separated: vec![vec![[false; 4]; n]; n],
            hops,
            done: 0,
        }
    }

    /// Learns the cuts of the steps up to `l` not examined yet, stopping
    /// (with the current step unexamined) at `deadline`.
    pub(super) fn extend_to(
        &mut self,
        l: usize,
        enc: &mut Encoding,
        convex: &mut ConvexStats,
        stats: &mut Stats,
        deadline: Instant,
    ) {
        if !self.enabled {
            return;
        }
        let world = enc.world();
        while self.done < l {
            let t = self.done + 1;
            for i in 0..world.robots.len() {
                for j in 0..world.cells.len() {
                    // Past the deadline the step stays unexamined: the
                    // cuts it would learn are only a speed-up.
                    if Instant::now() > deadline {
                        return;
                    }
                    // Cells too far in the graph are excluded by Adj already.
                    if self.reached[i][j] || self.hops[i][j] > t {
                        continue;
                    }
                    let guard = [Guard::InCell {
                        robot: i,
                        t,
                        cell: j,
                    }];
                    let query = convex::Query {
                        horizon: t,
                        robots: &[i],
                        guards: &guard,
                        objective: false,
                        free_start: false,
                    };
                    match convex::solve(world, &query, convex) {
                        LpOutcome::Feasible(_) => self.reached[i][j] = true,
                        LpOutcome::Infeasible { .. } => {
                            if let Some(lit) = enc.cell_literal(i, t, j) {
                                enc.block(&[lit]);
                                stats.reachability_cuts += 1;
                            }
                        }
                        // No confirmed answer: learn nothing.
                        LpOutcome::Failed(_) => {}
                    }
                }
            }
            // Separations early on: robots that start side by side cannot
            // swap sides in a few steps. Only within the run-in, where the
            // start state still matters.
            if t <= convex::run_in_steps(world) {
                for a in 0..world.robots.len() {
                    for b in a + 1..world.robots.len() {
                        for k in 0..4 {
                            if self.separated[a][b][k] {
                                continue;
                            }
                            let guard = [Guard::Separation {
                                a,
                                b,
                                t,
                                axis: k / 2,
                                positive: k % 2 == 0,
                            }];
                            let query = convex::Query {
                                horizon: t,
                                robots: &[a, b],
                                guards: &guard,
                                objective: false,
                                free_start: false,
                            };
                            match convex::solve(world, &query, convex) {
                                LpOutcome::Feasible(_) => self.separated[a][b][k] = true,
                                LpOutcome::Infeasible { .. } => {
                                    if let Some(lit) = enc.guard_literal(&guard[0]) {
                                        enc.block(&[lit]);
                                        stats.reachability_cuts += 1;
                                    }
                                }
                                LpOutcome::Failed(_) => {}
                            }
                        }
                    }
                }
            }
            self.done = t;
        }
    }
}
