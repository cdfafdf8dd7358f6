//! SMC.Solve and the horizon search (paper Algorithm 1).
//!
//! For each horizon L the SAT solver proposes a region plan; the convex
//! program of its true guard literals is solved; if it is infeasible, a
//! certificate ([`crate::search::convex::certificate`]) becomes a blocking clause and
//! the SAT solver is asked again, keeping what it learnt. UNSAT at L moves on
//! to L+1 in the same incremental instance ([`crate::search::encode`]).
//!
//! Before a step's literals are used, each robot's earliest arrival in each
//! cell is tested alone (one small LP per cell and step until it is reached):
//! every "robot i cannot be in cell j at step t" found this way is a sound
//! one-literal certificate, learnt up front instead of one SMC iteration each
//! (and the same for the separation directions of pairs in the first steps).
//!
//! Proposals whose lasso closes on the last step (the robots hold still at
//! the end) are asked for first, while there are any at the horizon.
//!
//! A proposal is checked on small programs first: each robot alone, then —
//! with the separation directions the robots' own solutions suggest — the
//! team. When the team fails, its closest trajectory with the separations
//! softened ([`convex::solve_soft_separations`]) suggests other directions
//! for the same cells, tried for up to three rounds; then each
//! pair is checked before the whole team for a certificate. Before the
//! team's program, the proposal's separations are checked by arithmetic
//! ([`crate::search::chains`]): chains too long for their cells are learnt with no
//! program solved. Certificates
//! that do not depend on the start state are blocked at every time shift
//! and for every robot of the same dynamics ([`Encoding::add_pattern`]).

pub mod analogy;
pub mod chains;
pub mod convex;
pub mod encode;
pub mod relax;
pub mod symmetry;

use crate::plan::{verify, Plan, RobotPlan};
use crate::search::encode::{Encoding, SeparationHints};
use crate::world::{LoopEnd, World};
use analogy::Analogies;
use convex::{ConvexStats, Guard, LpOutcome, Purpose};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How to run the planner; `None` fields take the world's `[planner]` values.
#[derive(Debug, Clone, Default)]
pub struct PlanOptions {
    /// Wall-clock budget; the search answers `unknown` when it runs out.
    pub timeout: Option<Duration>,
    /// Largest horizon tried.
    pub max_horizon: Option<usize>,
    /// Set from elsewhere (Ctrl-C) to stop the search with `unknown`.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Skip the earliest-arrival cuts (for measuring what they buy).
    pub no_reachability_cuts: bool,
    /// Learn patterns without their images under the world's symmetries
    /// (for measuring what they buy, and for tests).
    pub no_symmetry: bool,
    /// Keep every learnt certificate in [`Solved::learnt`] (for tests and audits).
    pub record_certificates: bool,
    /// Solve every proposal of a lone robot with its cells at every step,
    /// without relaxing those ψ does not need ([`crate::search::relax`]; for
    /// measuring what that buys, and for tests).
    pub no_relax: bool,
}

/// A certificate the search learnt: guards infeasible together.
#[derive(Debug, Clone)]
pub struct Learnt {
    /// The guards, at the steps where they were found.
    pub guards: Vec<Guard>,
    /// Whether it was found infeasible from any start state, and so blocked at every time shift.
    pub shift_invariant: bool,
    /// Whether it was taken apart from a failed proposal; false for one
    /// derived from another certificate and tested alone (a longer loop
    /// through a failed lasso's end), which the SAT solver never proposed.
    pub from_proposal: bool,
    /// Whether it is an earlier certificate with one guard moved to another
    /// step, confirmed on its own program without a certificate's search
    /// ([`crate::search::analogy`]).
    pub by_analogy: bool,
}

/// What the search found.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// A plan, already re-checked.
    Sat(Plan),
    /// No plan up to the horizon limit.
    Unsat,
    /// The search stopped before an answer.
    Unknown {
        /// Why: timeout, interrupt, or numerical trouble.
        reason: String,
    },
}

/// Effort and size figures of one search.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Stats {
    /// The last Boolean horizon tried (the plan's L when sat; the plan has L · dwell samples).
    pub horizon: usize,
    /// Samples per Boolean step ([`crate::world::PlannerConfig::dwell`]).
    pub dwell: usize,
    /// SMC iterations: SAT proposals checked by a convex program.
    pub iterations: usize,
    /// Blocking clauses learnt from certificates.
    pub certificates: usize,
    /// Certificates found infeasible from any start state, blocked at every time shift.
    pub shift_invariant_certificates: usize,
    /// Mean certificate size as a fraction of the true guard literals of its proposal.
    pub mean_certificate_fraction: f64,
    /// Mean number of guard literals in a certificate.
    pub mean_certificate_size: f64,
    /// One-literal cuts from the earliest-arrival tests.
    pub reachability_cuts: usize,
    /// Earlier copies of start-dependent certificates blocked without an LP
    /// (robots that start at rest could wait and meet the certificate).
    pub earlier_copies: usize,
    /// Proposals of a lone robot solved first with the steps ψ does not
    /// need relaxed to their cells' hulls ([`crate::search::relax`]).
    pub relaxed_proposals: usize,
    /// Of those, the ones whose relaxed program was feasible but whose
    /// trajectory made no plan, so the proposal's own program was solved.
    pub relaxed_refused: usize,
    /// Seconds in the SAT solver.
    pub sat_seconds: f64,
    /// Seconds in convex programs (proposals, certificates and cuts).
    pub convex_seconds: f64,
    /// Seconds of the final convex program alone.
    pub final_lp_seconds: f64,
    /// Total wall-clock seconds.
    pub total_seconds: f64,
    /// Number of LP solves.
    pub lp_solves: usize,
    /// Boolean variables in the SAT instance at the end.
    pub boolean_variables: usize,
    /// Clauses in the SAT instance at the end.
    pub clauses: usize,
    /// Real variables of the final convex program (states, inputs, |u| bounds).
    pub real_variables: usize,
    /// One record per horizon tried, in order: the solver's progress, for logs.
    #[serde(skip)]
    pub progress: Vec<HorizonProgress>,
    /// The programs and their seconds by the stage that asked for them.
    pub programs_by_purpose: Vec<convex::ProgramsFor>,
}

/// What the search did at one horizon; logs replay these as progress lines.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonProgress {
    /// The Boolean horizon L.
    pub horizon: usize,
    /// SMC iterations (proposals checked) at this horizon.
    pub iterations: usize,
    /// Certificates learnt at this horizon.
    pub certificates: usize,
    /// Wall-clock seconds since the search started, when this horizon ended.
    pub elapsed_seconds: f64,
    /// How the horizon ended: `"no region plan"`, `"plan found"` or `"stopped"`.
    pub ended: &'static str,
}

/// The answer of [`plan`] with its statistics.
#[derive(Debug, Clone)]
pub struct Solved {
    /// Sat, unsat or unknown.
    pub outcome: Outcome,
    /// Effort figures.
    pub stats: Stats,
    /// The certificates learnt, when [`PlanOptions::record_certificates`] was set.
    pub learnt: Vec<Learnt>,
}

/// Why planning itself failed (as opposed to finding no plan).
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlanError {
    /// The solver produced a plan that failed the independent re-check, or a solver broke: a bug.
    #[error("internal error: {0}")]
    Internal(String),
    /// `expect_sat` on an outcome that is not sat.
    #[error("no plan: {0}")]
    NoPlan(String),
}

impl Solved {
    /// The plan, or an error saying why there is none.
    pub fn expect_sat(self) -> Result<Plan, PlanError> {
        match self.outcome {
            Outcome::Sat(plan) => Ok(plan),
            Outcome::Unsat => Err(PlanError::NoPlan(format!(
                "unsat: no plan up to horizon {}",
                self.stats.horizon
            ))),
            Outcome::Unknown { reason } => Err(PlanError::NoPlan(format!("unknown: {reason}"))),
        }
    }
}

/// Appends the progress record of horizon `l`, counting what happened since the previous record.
fn record_horizon(stats: &mut Stats, l: usize, ended: &'static str, start: Instant) {
    let (iterations, certificates) = stats
        .progress
        .iter()
        .fold((0, 0), |(i, c), p| (i + p.iterations, c + p.certificates));
    stats.progress.push(HorizonProgress {
        horizon: l,
        iterations: stats.iterations - iterations,
        certificates: stats.certificates - certificates,
        elapsed_seconds: start.elapsed().as_secs_f64(),
        ended,
    });
}

/// Finds a plan for `world` by SMC (Algorithm 1), re-checks it, and returns it
/// with statistics; or says there is none up to the horizon limit.
pub fn plan(world: &World, options: &PlanOptions) -> Result<Solved, PlanError> {
    let start = Instant::now();
    let timeout = options
        .timeout
        .unwrap_or_else(|| Duration::from_secs_f64(world.planner.timeout_s));
    let max_horizon = options.max_horizon.unwrap_or(world.planner.max_horizon);
    let mut search = Search {
        world,
        options,
        enc: Encoding::new(world),
        stats: Stats {
            dwell: world.planner.dwell,
            ..Stats::default()
        },
        convex: ConvexStats::default(),
        incomplete: false,
        learnt: vec![],
        fraction_sum: 0.0,
        size_sum: 0,
        analogies: Analogies::default(),
    };
    if options.no_symmetry {
        search.enc.forget_symmetries();
    }
    let mut cuts = ReachabilityCuts::new(world, !options.no_reachability_cuts);
    let mut sat_time = Duration::ZERO;

    let stopped = |stats: &Stats| -> Option<String> {
        if options
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            return Some(format!("interrupted at horizon {}", stats.horizon));
        }
        if start.elapsed() > timeout {
            return Some(format!(
                "time budget of {:.1} s ran out at horizon {}",
                timeout.as_secs_f64(),
                stats.horizon
            ));
        }
        None
    };

    let all: Vec<usize> = (0..world.robots.len()).collect();
    let mut outcome = Outcome::Unsat;
    'horizons: for l in 1..=max_horizon {
        if l > 1 {
            record_horizon(&mut search.stats, l - 1, "no region plan", start);
        }
        search.stats.horizon = l;
        search.enc.add_horizon(l);
        search.convex.purpose = Purpose::ReachabilityCut;
        cuts.extend_to(l, &mut search.enc, &mut search.convex, &mut search.stats);
        // Clauses added before a proposal hold in it: only those learnt on
        // it are looked for in it.
        search.enc.clear_blocked();
        // Each robot's own guards already found feasible at this horizon,
        // with the solution: consecutive proposals often change another
        // robot's cells or only the separations, and the program is the same.
        let mut feasible_alone: HashMap<(usize, Vec<Guard>), convex::Trajectory> = HashMap::new();
        // The same for sets of robots with the separations between them
        // (pairs and chains): their programs recur as often.
        let mut feasible_together = FeasibleSets::new();
        // Shortest loop first: while the SAT solver can close the lasso on
        // its last step (the robots hold still, or circle within one step),
        // it is asked for such a plan, which the dynamics meet far more often
        // than a long cycle through several cells. Only the order of
        // proposals changes, not the answer.
        let mut short_loop = search
            .enc
            .guard_literal(&Guard::LoopClosure { horizon: l, k: l });
        loop {
            if let Some(reason) = stopped(&search.stats) {
                outcome = Outcome::Unknown { reason };
                record_horizon(&mut search.stats, l, "stopped", start);
                break 'horizons;
            }
            let t0 = Instant::now();
            let mut proposal = None;
            if let Some(lit) = short_loop {
                proposal = search
                    .enc
                    .solve(l, &[lit], &SeparationHints::new())
                    .map_err(PlanError::Internal)?;
                if proposal.is_none() {
                    short_loop = None;
                }
            }
            if proposal.is_none() {
                proposal = search
                    .enc
                    .solve(l, &[], &SeparationHints::new())
                    .map_err(PlanError::Internal)?;
            }
            sat_time += t0.elapsed();
            let Some(mut guard_lits) = proposal else {
                continue 'horizons;
            };
            search.stats.iterations += 1;
            search.enc.clear_blocked();
            let mut guards: Vec<Guard> = guard_lits.iter().map(|&(_, g)| g).collect();
            // Each robot alone first: small programs, and one certificate per
            // robot that cannot follow its own part of the proposal.
            let mut blocked = false;
            let mut alone: Vec<Option<convex::Trajectory>> = vec![None; world.robots.len()];
            // The guards each robot's own solution was found for.
            let mut own_guards: Vec<Vec<Guard>> = vec![vec![]; world.robots.len()];
            search.convex.purpose = Purpose::Team;
            if world.robots.len() > 1 {
                for (i, solution) in alone.iter_mut().enumerate() {
                    let own = own_guard_indices(&guards, i);
                    let chosen: Vec<Guard> = own.iter().map(|&g| guards[g]).collect();
                    own_guards[i].clone_from(&chosen);
                    // A pattern learnt on another robot of this proposal may
                    // hold for this one too (a like robot, a symmetric cell).
                    let own_lits: Vec<varisat::Lit> =
                        own.iter().map(|&g| guard_lits[g].0).collect();
                    if search.enc.blocked_within(&own_lits) {
                        blocked = true;
                        continue;
                    }
                    let key = (i, chosen);
                    if let Some(traj) = feasible_alone.get(&key) {
                        *solution = Some(traj.clone());
                        continue;
                    }
                    // This robot's recent lasso's ends moved onto its part
                    // of the proposal ([`Search::learnt_by_analogy`]).
                    if search.learnt_by_analogy(l, &guard_lits, &own) {
                        blocked = true;
                        continue;
                    }
                    let query = convex::Query {
                        horizon: l,
                        robots: &[i],
                        guards: &key.1,
                        objective: false,
                        free_start: false,
                    };
                    match convex::solve(world, &query, &mut search.convex) {
                        LpOutcome::Feasible(traj) => {
                            feasible_alone.insert(key, traj.clone());
                            *solution = Some(traj);
                        }
                        outcome => {
                            let weights = match &outcome {
                                LpOutcome::Infeasible { weights } => Some(weights.as_slice()),
                                _ => None,
                            };
                            search.learn(l, &guard_lits, &guards, own, vec![i], weights);
                            blocked = true;
                        }
                    }
                }
            }
            if blocked {
                continue;
            }
            // Separation directions: where the robots alone already are apart.
            // Ask the SAT solver for the same cells with those directions; if
            // the learnt clauses forbid it, keep its own choice.
            if world.robots.len() > 1 {
                let alone: Vec<Option<&convex::Trajectory>> =
                    alone.iter().map(Option::as_ref).collect();
                let hints = separation_hints(
                    &search.enc,
                    &guard_lits,
                    &alone,
                    l,
                    world.planner.dwell,
                    world.planner.dwell > 1,
                );
                let t0 = Instant::now();
                let hinted = ask_with_hints(&mut search.enc, l, &guard_lits, &hints)?;
                sat_time += t0.elapsed();
                if let Some(g) = hinted {
                    guard_lits = g;
                    guards = guard_lits.iter().map(|&(_, g)| g).collect();
                }
            }
            // Separation chains the cells cannot hold, found by arithmetic:
            // learnt all at once, and the team's program is not needed.
            if world.robots.len() > 2 {
                let chains = crate::search::chains::infeasible_chains(
                    world,
                    search.enc.inner_boxes(),
                    l,
                    &guards,
                );
                if !chains.is_empty() {
                    for set in chains {
                        search.learn_geometric(l, &guards, set);
                    }
                    continue;
                }
            }
            if world.robots.len() == 1 {
                let Some(plan) = search.plan_alone(l, &guard_lits)? else {
                    continue;
                };
                search.stats.real_variables = real_variables(world, l * world.planner.dwell);
                outcome = Outcome::Sat(plan);
                record_horizon(&mut search.stats, l, "plan found", start);
                break 'horizons;
            }
            // At dwell > 1 pairs and chains come before the team's program
            // (there their order takes nothing from its Farkas ray, and no
            // repair needs it): most failing proposals fail on a few
            // robots, and then the team's program, the largest, is not
            // needed. At dwell 1 the ray orders the pairs (see
            // `FewerRobots::pair_in_conflict`), so the team's program comes
            // first.
            let few_first = world.planner.dwell > 1 && world.robots.len() > 2;
            if few_first {
                let own = still_own(&guards, &alone, &own_guards);
                let few = FewerRobots {
                    world,
                    l,
                    guards: &guards,
                    alone: &own,
                    convex: &mut search.convex,
                    known: &mut feasible_together,
                }
                .in_conflict(None);
                if let Some((set, robots)) = few {
                    search.learn(l, &guard_lits, &guards, set, robots, None);
                    continue;
                }
            }
            let mut outcome_team = solve_team(world, l, &guards, &mut search.convex);
            // Repair before learning: where the team cannot keep the
            // directions asked for, the team's closest trajectory (the
            // separations softened) shows which way the robots can pass;
            // the same cells with those directions are proposed again.
            let mut rounds = 0;
            while world.robots.len() > 1
                && rounds < repair_rounds(world)
                && !matches!(outcome_team, LpOutcome::Feasible(_))
            {
                rounds += 1;
                let Some(soft) =
                    convex::solve_soft_separations(world, l, &guards, &mut search.convex)
                else {
                    break;
                };
                let closest: Vec<Option<&convex::Trajectory>> =
                    vec![Some(&soft); world.robots.len()];
                let hints = separation_hints(
                    &search.enc,
                    &guard_lits,
                    &closest,
                    l,
                    world.planner.dwell,
                    false,
                );
                let t0 = Instant::now();
                let repaired = ask_with_hints(&mut search.enc, l, &guard_lits, &hints)?;
                sat_time += t0.elapsed();
                let Some(repaired) = repaired else {
                    break;
                };
                let new_guards: Vec<Guard> = repaired.iter().map(|&(_, g)| g).collect();
                if new_guards == guards {
                    break;
                }
                search.stats.iterations += 1;
                guard_lits = repaired;
                guards = new_guards;
                outcome_team = solve_team(world, l, &guards, &mut search.convex);
            }
            match outcome_team {
                LpOutcome::Feasible(traj) => {
                    let cells = search.enc.cells_in_model(&guard_lits, l);
                    let loop_start = convex::loop_closure(&guards).map(|(_, k)| k);
                    let plan = build_plan(world, loop_start, traj, cells);
                    if let Err(problems) = verify(world, &plan) {
                        return Err(PlanError::Internal(format!(
                            "the plan at horizon {l} failed the independent re-check: {}",
                            problems.join("; ")
                        )));
                    }
                    search.stats.real_variables = real_variables(world, l * world.planner.dwell);
                    outcome = Outcome::Sat(plan);
                    record_horizon(&mut search.stats, l, "plan found", start);
                    break 'horizons;
                }
                LpOutcome::Infeasible { .. } | LpOutcome::Failed(_) => {
                    // Pairs before learning from the whole team: a conflict
                    // between two robots is found on a program half the
                    // size or less. At dwell 1 the pairs the team's Farkas
                    // ray weighs most are tried first (see
                    // `FewerRobots::pair_in_conflict`); beyond, they were
                    // tried above.
                    let weights = match &outcome_team {
                        LpOutcome::Infeasible { weights } if world.planner.dwell == 1 => {
                            Some(weights.as_slice())
                        }
                        _ => None,
                    };
                    let few = if few_first {
                        None
                    } else {
                        let own = still_own(&guards, &alone, &own_guards);
                        FewerRobots {
                            world,
                            l,
                            guards: &guards,
                            alone: &own,
                            convex: &mut search.convex,
                            known: &mut feasible_together,
                        }
                        .in_conflict(weights)
                    };
                    // The team's ray is for the whole proposal only.
                    let (set, robots, weights) = match few {
                        Some((set, robots)) => (set, robots, None),
                        None => {
                            let weights = match &outcome_team {
                                LpOutcome::Infeasible { weights } => Some(weights.as_slice()),
                                _ => None,
                            };
                            ((0..guards.len()).collect(), all.clone(), weights)
                        }
                    };
                    search.learn(l, &guard_lits, &guards, set, robots, weights);
                }
            }
        }
    }
    if matches!(outcome, Outcome::Unsat) && search.stats.horizon > 0 {
        let last = search.stats.horizon;
        record_horizon(&mut search.stats, last, "no region plan", start);
    }
    let Search {
        enc,
        mut stats,
        convex,
        incomplete,
        learnt,
        fraction_sum,
        size_sum,
        ..
    } = search;
    if matches!(outcome, Outcome::Unsat) && incomplete {
        outcome = Outcome::Unknown {
            reason: "numerical trouble in the convex solver: some proposals were blocked without a confirmed certificate"
                .into(),
        };
    }
    if stats.certificates > 0 {
        stats.mean_certificate_fraction = fraction_sum / stats.certificates as f64;
        stats.mean_certificate_size = size_sum as f64 / stats.certificates as f64;
    }
    let size = enc.size();
    stats.boolean_variables = size.variables;
    stats.clauses = size.clauses;
    stats.sat_seconds = sat_time.as_secs_f64();
    stats.convex_seconds = convex.time.as_secs_f64();
    stats.final_lp_seconds = convex.final_lp_time.as_secs_f64();
    stats.lp_solves = convex.solves;
    stats.programs_by_purpose.clone_from(&convex.by_purpose);
    stats.total_seconds = start.elapsed().as_secs_f64();
    Ok(Solved {
        outcome,
        stats,
        learnt,
    })
}

/// The state of one search that learning touches.
struct Search<'w, 'o> {
    world: &'w World,
    options: &'o PlanOptions,
    enc: Encoding<'w>,
    stats: Stats,
    convex: ConvexStats,
    /// Whether a proposal was blocked without a confirmed certificate; then
    /// "unsat" is not a proof and is reported as unknown.
    incomplete: bool,
    learnt: Vec<Learnt>,
    fraction_sum: f64,
    size_sum: usize,
    /// One robot's recent certificates (in a team, its lasso's ends),
    /// whose variants are tried before its proposals (or its part of a
    /// team's) are solved.
    analogies: Analogies,
}

impl Search<'_, '_> {
    /// Blocks every earlier copy of a start-dependent certificate, when the
    /// robots it involves start at rest: a plan that met the copy `s` steps
    /// earlier would, by waiting `s` steps at the start, meet the
    /// certificate itself, which is infeasible. No LP is needed. Returns how
    /// many copies were blocked.
    fn block_earlier_copies(&mut self, cert: &[Guard]) -> usize {
        let world = self.world;
        let at_rest = (0..world.robots.len())
            .filter(|&i| cert.iter().any(|g| g.involves(i)))
            .all(|i| convex::starts_at_rest(world, i));
        let has_loop = cert.iter().any(|g| matches!(g, Guard::LoopClosure { .. }));
        if !at_rest || has_loop {
            return 0;
        }
        let first = cert.iter().map(Guard::time).min().unwrap_or(0);
        let mut blocked = 0;
        for s in 1..=first {
            let lits: Option<Vec<varisat::Lit>> = cert
                .iter()
                .map(|g| self.enc.guard_literal(&g.shifted_back(s)))
                .collect();
            // A guard without a literal at that time cannot be proposed there.
            if let Some(lits) = lits {
                self.enc.block(&lits);
                blocked += 1;
            }
        }
        self.stats.earlier_copies += blocked;
        blocked
    }

    /// Learns a certificate the cells' geometry proves ([`crate::search::chains`]),
    /// with no program solved: blocked at every time shift.
    fn learn_geometric(&mut self, l: usize, guards: &[Guard], set: Vec<usize>) {
        let cert_guards: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
        let Some(first) = cert_guards.iter().map(Guard::time).min() else {
            return;
        };
        let pattern = cert_guards.iter().map(|g| g.shifted_back(first)).collect();
        self.enc.add_geometric_pattern(pattern);
        self.stats.shift_invariant_certificates += 1;
        self.count_certificate(l, "geometric", cert_guards, true, guards.len());
    }

    /// The statistics, trace and record of one learnt certificate, out of a
    /// proposal of `proposal_len` guards.
    fn count_certificate(
        &mut self,
        l: usize,
        kind: &str,
        cert_guards: Vec<Guard>,
        shift_invariant: bool,
        proposal_len: usize,
    ) {
        if std::env::var_os("SMCPLAN_TRACE").is_some() {
            eprintln!("L={l} {kind} shift-invariant {shift_invariant} cert {cert_guards:?}");
        }
        let size = cert_guards.len();
        if self.options.record_certificates {
            self.learnt.push(Learnt {
                guards: cert_guards,
                shift_invariant,
                from_proposal: kind != LONGER_LOOP,
                by_analogy: kind == BY_ANALOGY,
            });
        }
        self.stats.certificates += 1;
        self.size_sum += size;
        self.fraction_sum += size as f64 / proposal_len.max(1) as f64;
    }

    /// Learns why the guards `set` (indices into `guards`), over `robots`, are
    /// infeasible: a certificate, blocked at every time shift and for every
    /// like robot when it does not depend on the start state. `weights`:
    /// the Farkas ray of `set`'s program, in its order, when one was solved.
    fn learn(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
        guards: &[Guard],
        set: Vec<usize>,
        robots: Vec<usize>,
        weights: Option<&[f64]>,
    ) {
        let world = self.world;
        let one_robot = robots.len() == 1;
        let purpose = self.convex.purpose;
        let cert = convex::certificate(world, guards, set, robots, weights, &mut self.convex);
        self.convex.purpose = Purpose::LoopPattern;
        let Some(cert) = cert else {
            // Numerical trouble: block the whole proposal, and stop claiming completeness.
            self.incomplete = true;
            let lits: Vec<_> = guard_lits.iter().map(|&(lit, _)| lit).collect();
            self.enc.block(&lits);
            self.convex.purpose = purpose;
            return;
        };
        let kind = if cert.pattern.is_some() {
            analogy::Kind::AnyShift
        } else if cert.loop_pattern
            || convex::loop_pattern_holds(world, &guards_of(guards, &cert.set), &mut self.convex)
        {
            analogy::Kind::LoopEnd
        } else {
            analogy::Kind::FromStart
        };
        self.learn_confirmed(l, guard_lits, &cert.set, kind, "convex", one_robot);
        self.convex.purpose = purpose;
    }

    /// Learns the guards `set` (indices into the proposal `guard_lits`),
    /// confirmed infeasible as `kind` says: as a pattern at every shift, as
    /// a lasso's end at every later horizon (with longer loops, for
    /// `one_robot` in a team), or at its own steps and the earlier copies
    /// [`Search::block_earlier_copies`] allows. `trace` names where it came
    /// from in traces.
    fn learn_confirmed(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
        set: &[usize],
        kind: analogy::Kind,
        trace: &str,
        one_robot: bool,
    ) {
        let world = self.world;
        let cert_guards: Vec<Guard> = set.iter().map(|&g| guard_lits[g].1).collect();
        let shift_invariant = kind != analogy::Kind::FromStart;
        if kind == analogy::Kind::AnyShift {
            let first = cert_guards.iter().map(Guard::time).min().unwrap_or(0);
            self.enc
                .add_pattern(cert_guards.iter().map(|g| g.shifted_back(first)).collect());
        } else {
            let lits: Vec<_> = set.iter().map(|&g| guard_lits[g].0).collect();
            self.enc.block(&lits);
            self.block_earlier_copies(&cert_guards);
            if kind == analogy::Kind::LoopEnd {
                self.enc.add_loop_pattern(cert_guards.clone());
            }
        }
        if shift_invariant {
            self.stats.shift_invariant_certificates += 1;
        }
        // In a team, only one robot's lasso's ends are templates. All of a
        // robot's certificates learnt nothing at dwell 4 and cost the larger
        // teams time at dwell 1 (see "Certificates by analogy" in the
        // README); its lasso's ends alone took cross at dwell 1 from 180.4
        // to 164.9 s (see "Loop starts by analogy").
        if one_robot && (world.robots.len() == 1 || kind == analogy::Kind::LoopEnd) {
            self.analogies.remember(cert_guards.clone(), l, kind);
        }
        self.count_certificate(
            l,
            trace,
            cert_guards.clone(),
            shift_invariant,
            guard_lits.len(),
        );
        // Only the last step may loop under `LoopEnd::LastStep`: longer
        // loops are never proposed, so learning them buys nothing. A lone
        // robot's other loop starts are learnt by analogy, when proposed.
        if kind == analogy::Kind::LoopEnd
            && one_robot
            && world.robots.len() > 1
            && world.planner.dwell == 1
            && world.planner.loop_end == LoopEnd::Any
        {
            self.learn_longer_loops(l, &cert_guards, guard_lits.len());
        }
    }

    /// Tries variants of one robot's recent certificates within the guards
    /// `own` (indices into the proposal `guard_lits`: all of a lone robot's,
    /// or one robot's own in a team's; [`crate::search::analogy`]), each on the one
    /// program its kind needs; learns the first that holds, and says
    /// whether one did.
    fn learnt_by_analogy(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
        own: &[usize],
    ) -> bool {
        let world = self.world;
        let guards: Vec<Guard> = own.iter().map(|&g| guard_lits[g].1).collect();
        let purpose = self.convex.purpose;
        let mut learnt = false;
        for (set, kind) in self.analogies.variants(&guards, l, VARIANTS_TRIED) {
            self.convex.purpose = Purpose::Analogy;
            let chosen = guards_of(&guards, &set);
            let holds = match kind {
                analogy::Kind::LoopEnd => {
                    convex::loop_pattern_confirmed(world, &chosen, &mut self.convex)
                }
                analogy::Kind::AnyShift => {
                    convex::shift_invariant_pattern_confirmed(world, &chosen, &mut self.convex)
                }
                analogy::Kind::FromStart => {
                    convex::guards_confirmed_infeasible(world, &chosen, &mut self.convex)
                }
            };
            if !holds {
                self.analogies.feasible(kind, chosen);
                continue;
            }
            self.convex.purpose = Purpose::LoopPattern;
            let in_proposal: Vec<usize> = set.iter().map(|&g| own[g]).collect();
            self.learn_confirmed(l, guard_lits, &in_proposal, kind, BY_ANALOGY, true);
            learnt = true;
            break;
        }
        self.convex.purpose = purpose;
        learnt
    }

    /// A lone robot's proposal: the plan when its program is feasible,
    /// `None` when a certificate was learnt. At dwell 1 the proposal
    /// relaxed where ψ does not care is solved first ([`crate::search::relax`]);
    /// its trajectory is the plan when its own cells make one, and
    /// otherwise the proposal's own program decides.
    fn plan_alone(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
    ) -> Result<Option<Plan>, PlanError> {
        let world = self.world;
        let loop_start = convex::loop_closure(guard_lits.iter().map(|(_, g)| g)).map(|(_, k)| k);
        let proposal = self.enc.cells_in_model(guard_lits, l);
        let relaxed = (world.planner.dwell == 1 && !self.options.no_relax)
            .then(|| crate::search::relax::relax(world, &self.enc, guard_lits, &proposal[0]))
            .flatten();
        if let Some(crate::search::relax::Relaxed {
            guard_lits: relaxed_lits,
            hulls,
        }) = relaxed
        {
            self.stats.relaxed_proposals += 1;
            self.convex.purpose = Purpose::Proposal;
            let relaxed_lits = self.enc.as_bounds(&relaxed_lits);
            if self.refuted_before_the_end(l, &relaxed_lits, &proposal[0], loop_start) {
                return Ok(None);
            }
            let Some(traj) = self.solve_alone(l, &relaxed_lits) else {
                return Ok(None);
            };
            let robot = &world.robots[0];
            let positions: Vec<[f64; 2]> =
                traj.states[0].iter().map(|x| robot.position(x)).collect();
            if let Some(cells) =
                crate::search::relax::plan_cells(world, &proposal[0], &hulls, &positions)
            {
                let plan = build_plan(world, loop_start, traj, vec![cells]);
                if verify(world, &plan).is_ok() {
                    return Ok(Some(plan));
                }
            }
            self.stats.relaxed_refused += 1;
        }
        self.convex.purpose = Purpose::Proposal;
        let guard_lits = &self.enc.as_bounds(guard_lits);
        if self.refuted_before_the_end(l, guard_lits, &proposal[0], loop_start) {
            return Ok(None);
        }
        let Some(traj) = self.solve_alone(l, guard_lits) else {
            return Ok(None);
        };
        let plan = build_plan(world, loop_start, traj, proposal);
        if let Err(problems) = verify(world, &plan) {
            return Err(PlanError::Internal(format!(
                "the plan at horizon {l} failed the independent re-check: {}",
                problems.join("; ")
            )));
        }
        Ok(Some(plan))
    }

    /// Under [`LoopEnd::LastStep`], whether the proposal `guard_lits`
    /// (relaxed where it could be; the robot in `cells`) is infeasible
    /// without its cells after the step at which ψ is decided
    /// ([`crate::search::relax::decided_at`]), the loop closure kept. Its
    /// certificate, learnt from that program, then holds whatever the
    /// robot does between ψ's decision and coming to rest. Without it the
    /// certificates of Table I at dwell 1 often named where the robot
    /// wandered after the goal (74 of the 325 at horizon 52 of k = 10 went
    /// back below o2), one proposal each.
    ///
    /// Programs with `--loop last`, Table I at dwell 1, k = 2..10: 972 /
    /// 575 / 1063 / 1636 / 1781 / 1785 / 6698 / 5386 / 15456 → 973 / 571 /
    /// 1032 / 1363 / 1675 / 1481 / 4027 / 3558 / 10273 (207 of the 208 such
    /// programs on k = 8 were infeasible). At dwell 4, where nothing is
    /// relaxed, Table I 1358 → 1131 (k = 10 461 → 207, the other rows 0 to
    /// 16 % more) and Table II 468 → 477. With any loop it loses (Table I
    /// k = 5 at dwell 1: 2159 → 5234): there the certificates about the
    /// lasso's end are learnt as patterns for every later horizon and for
    /// longer loops, which this one is not.
    fn refuted_before_the_end(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
        cells: &[usize],
        loop_start: Option<usize>,
    ) -> bool {
        let world = self.world;
        if world.planner.loop_end != LoopEnd::LastStep {
            return false;
        }
        let Some(decided) =
            loop_start.and_then(|k| crate::search::relax::decided_at(world, cells, k))
        else {
            return false;
        };
        if decided + 1 >= l {
            return false;
        }
        let kept: Vec<(varisat::Lit, Guard)> = guard_lits
            .iter()
            .copied()
            .filter(|(_, g)| matches!(g, Guard::LoopClosure { .. }) || g.time() <= decided)
            .collect();
        self.convex.purpose = Purpose::PsiDecided;
        let refuted = self.solve_alone(l, &kept).is_none();
        self.convex.purpose = Purpose::Proposal;
        refuted
    }

    /// A lone robot's program for `guard_lits`: the trajectory when
    /// feasible, `None` when a certificate was learnt. All but the last
    /// step first: most proposals fail before their last step, and then
    /// the whole proposal's program (the longest) is not needed, the
    /// certificate's search starting from this one. The same certificates
    /// with fewer programs: Table I at dwell 4 4051 → 3857, k = 5 at dwell
    /// 1 11157 → 10481, Table II at dwell 1 10164 → 9564. Before either,
    /// variants of recent certificates are tried on their own programs
    /// ([`Search::learnt_by_analogy`]).
    fn solve_alone(
        &mut self,
        l: usize,
        guard_lits: &[(varisat::Lit, Guard)],
    ) -> Option<convex::Trajectory> {
        let world = self.world;
        let all: Vec<usize> = (0..guard_lits.len()).collect();
        if self.learnt_by_analogy(l, guard_lits, &all) {
            return None;
        }
        let guards: Vec<Guard> = guard_lits.iter().map(|&(_, g)| g).collect();
        let robot = vec![0];
        if l > 1 {
            let set: Vec<usize> = (0..guards.len())
                .filter(|&g| guards[g].time() < l)
                .collect();
            let prefix: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
            let query = convex::Query {
                horizon: l - 1,
                robots: &robot,
                guards: &prefix,
                objective: false,
                free_start: false,
            };
            if let LpOutcome::Infeasible { weights } =
                convex::solve(world, &query, &mut self.convex)
            {
                self.learn(l, guard_lits, &guards, set, robot, Some(&weights));
                return None;
            }
        }
        match solve_team(world, l, &guards, &mut self.convex) {
            LpOutcome::Feasible(traj) => Some(traj),
            outcome => {
                let weights = match &outcome {
                    LpOutcome::Infeasible { weights } => Some(weights.as_slice()),
                    _ => None,
                };
                let set = (0..guards.len()).collect();
                self.learn(l, guard_lits, &guards, set, robot, weights);
                None
            }
        }
    }

    /// After one robot's lasso's end in a team fails as a loop pattern with
    /// loop start k, the same end with the loop starting at k − 1, k − 2, …,
    /// each tried on the loop pattern's own short program (from a free
    /// start after the run-in) and learnt while it fails, up to
    /// [`LONGER_LOOPS_TRIED`]. The SAT solver is asked for the shortest
    /// loop first, so it proposes these next, one iteration each: in a
    /// trace of Table I k = 5 at dwell 1, 176 of the 261 loop certificates
    /// repeated another's end with another loop start. Each one learnt is
    /// counted as a certificate (`Learnt::from_proposal` false). For a lone
    /// robot, moving a failed lasso's end to the loop start a proposal has
    /// ([`crate::search::analogy`]) solves fewer programs (Table I at dwell 1,
    /// k = 2..8: 19842 → 14381). In teams, before the analogies were used
    /// there, dropping these cost cross at dwell 1 175.9 → 208.8 s over
    /// three robot orders; beside the analogies, dropping them was a wash
    /// (all runs 127.1 → 124.9 s, the rows' medians 38.4 → 40.7 s; see
    /// "Prefixes galloped from the end" in the README).
    fn learn_longer_loops(&mut self, l: usize, cert: &[Guard], proposal_len: usize) {
        let Some((_, k)) = convex::loop_closure(cert) else {
            return;
        };
        for earlier in (1..k).rev().take(LONGER_LOOPS_TRIED) {
            let longer: Vec<Guard> = cert
                .iter()
                .map(|g| match *g {
                    Guard::LoopClosure { horizon, .. } => Guard::LoopClosure {
                        horizon,
                        k: earlier,
                    },
                    other => other,
                })
                .collect();
            if !convex::loop_pattern_confirmed(self.world, &longer, &mut self.convex) {
                return;
            }
            self.stats.shift_invariant_certificates += 1;
            self.enc.add_free_loop_pattern(longer.clone());
            self.count_certificate(l, LONGER_LOOP, longer, true, proposal_len);
        }
    }
}

/// The guards `set` (indices into `guards`) picks.
fn guards_of(guards: &[Guard], set: &[usize]) -> Vec<Guard> {
    set.iter().map(|&g| guards[g]).collect()
}

/// How many variants of recent certificates are tried on one proposal
/// before its own programs ([`Search::learnt_by_analogy`]). Programs on
/// Table I k = 2..7 at dwell 1, all six rows, before loop closures were
/// moved: 17122 without, 12558 with 2, 11308 with 3, 10638 with 4, 11422
/// with 5, 11253 with 6, 12239 with 8. With loop closures moved, on k =
/// 2..8: 14845 with 2, 14810 with 3, 14381 with 4, 13697 with 6, 13287
/// with 8, 13568 with 12 or 16 (k = 9: 8948 → 8488 from 4 to 8; Table I
/// at dwell 4 the same 2588, Table II 5161 → 5168 at dwell 1 and 605 →
/// 606 at dwell 4).
const VARIANTS_TRIED: usize = 8;

/// The kind of certificate [`Search::learnt_by_analogy`] learns, in traces.
const BY_ANALOGY: &str = "analogy";

/// The kind of certificate [`Search::learn_longer_loops`] learns, in traces.
const LONGER_LOOP: &str = "longer-loop";

/// Sets of robots with their guards, own and between them, whose
/// program was found feasible at the current horizon.
type FeasibleSets = std::collections::HashSet<(Vec<usize>, Vec<Guard>)>;

/// The robots' own solutions (`alone`, found for `own_guards`) where they
/// still hold: a robot's own solution holds where its own guards in
/// `guards` are those it was found for (the hints and repairs change
/// separations, but the model is a new one).
fn still_own<'a>(
    guards: &[Guard],
    alone: &'a [Option<convex::Trajectory>],
    own_guards: &[Vec<Guard>],
) -> Vec<Option<&'a convex::Trajectory>> {
    (0..alone.len())
        .map(|i| {
            let own: Vec<Guard> = own_guard_indices(guards, i)
                .iter()
                .map(|&g| guards[g])
                .collect();
            alone[i].as_ref().filter(|_| own == own_guards[i])
        })
        .collect()
}

/// The checks of a failing team proposal over fewer robots than the team
/// (a pair, the robots of a separation chain): the proposal, the robots'
/// own solutions, and the sets already found feasible at its horizon.
struct FewerRobots<'a, 'c> {
    world: &'a World,
    /// The horizon.
    l: usize,
    /// The proposal's guards.
    guards: &'a [Guard],
    /// The robots' own solutions where they still hold ([`still_own`]).
    alone: &'a [Option<&'a convex::Trajectory>],
    convex: &'c mut ConvexStats,
    known: &'c mut FeasibleSets,
}

impl FewerRobots<'_, '_> {
    /// The guards (indices) and robots of fewer robots than the team that
    /// cannot keep their part of the proposal together: a pair (see
    /// [`Self::pair_in_conflict`]; `weights`, the team program's Farkas
    /// ray, orders them), else the robots of one of the proposal's longest
    /// separation chains.
    fn in_conflict(&mut self, weights: Option<&[f64]>) -> Option<(Vec<usize>, Vec<usize>)> {
        if let Some(pair) = self.pair_in_conflict(weights) {
            return Some(pair);
        }
        // No pair: the robots of the proposal's longest separation chains,
        // before the whole team.
        crate::search::chains::chain_robot_sets(self.world, self.l, self.guards)
            .into_iter()
            .take(CHAIN_SETS_TRIED)
            .find_map(|robots| self.infeasible_together(&robots))
    }

    /// The guards (indices) and robots of the first pair of robots whose own
    /// guards and mutual separations are infeasible together, if any. The
    /// pairs are tried in index order, or with the team program's Farkas
    /// weights (per guard) heaviest first by their separations' largest
    /// weight. That order pays at dwell 1 and not beyond, in one pair of runs
    /// against index order: cross N = 5 / 7 / 8 at dwell 1 took 5.7 / 9.5 /
    /// 12.9 s instead of 9.0 / 16.8 / 18.6 s (N = 4 k = 6 28.4 s instead of
    /// 25.4 s, the other cross rows within 2 %); at dwell 6 fig1-team N = 6
    /// took 34.7 s instead of 10.6 s, and at dwell 4 cross N = 8 8.0 s
    /// instead of 2.9 s.
    fn pair_in_conflict(&mut self, weights: Option<&[f64]>) -> Option<(Vec<usize>, Vec<usize>)> {
        let n = self.world.robots.len();
        if n == 2 {
            return None;
        }
        // The pairs with a separation between them, in index order, each with
        // its separations' largest weight.
        let mut heaviest: std::collections::BTreeMap<(usize, usize), f64> = Default::default();
        for (g, guard) in self.guards.iter().enumerate() {
            if let Guard::Separation { a, b, .. } = *guard {
                let w = weights.and_then(|w| w.get(g).copied()).unwrap_or(0.0);
                let m = heaviest.entry((a, b)).or_insert(w);
                *m = m.max(w);
            }
        }
        let mut pairs: Vec<(usize, usize, f64)> =
            heaviest.into_iter().map(|((a, b), w)| (a, b, w)).collect();
        // Heaviest first; the sort is stable, so without weights the order is
        // (0, 1), (0, 2), …
        pairs.sort_by(|x, y| y.2.total_cmp(&x.2));
        for (a, b, _) in pairs {
            if let Some(found) = self.infeasible_together(&[a, b]) {
                return Some(found);
            }
        }
        None
    }

    /// The guards (indices) and robots of `robots`, if their guards are
    /// infeasible on their own (a program over those robots only). No program
    /// is solved when the robots' own solutions of this proposal (`self.alone`)
    /// keep every separation between them ([`convex::separations_kept`]): they
    /// are a feasible point. The search is the same; cross N = 8 at dwell 4
    /// solved 1804 programs instead of 2030 (1.80 → 1.72 s, alternating runs
    /// alone), the fig1-team rows the same programs. Nor is one solved when
    /// the same robots with the same guards were found feasible before at
    /// this horizon (`self.known`, where a feasible answer is kept); that
    /// one changes which recent solutions answer later programs, and with
    /// them the search (see "Pairs before the team's program" in the README).
    ///
    /// At dwell > 1 the answer is narrowed to the robots that carry the
    /// program's Farkas ray, when they are fewer and confirmed
    /// ([`convex::farkas_robots`]): the certificate is then taken apart on
    /// programs over those robots only. A chain's robot set is often the
    /// larger part of the team while its certificate names three to five. In
    /// alternating runs alone, fig1-team N = 8 at dwell 6 took 36.7 / 36.9 s
    /// instead of 40.3 / 41.3 s (6508 programs instead of 6804, 190 iterations
    /// instead of 195); cross at dwell 4 kept its iterations on every row. At
    /// dwell 1 the narrowed certificates steered the search into more
    /// iterations (a first version, in one pair of runs: cross N = 6 / 7
    /// 127 → 253 and 132 → 269, N = 8 274 → out of 60 s).
    fn infeasible_together(&mut self, robots: &[usize]) -> Option<(Vec<usize>, Vec<usize>)> {
        let (world, l, guards) = (self.world, self.l, self.guards);
        if convex::separations_kept(world, guards, robots, self.alone) {
            return None;
        }
        let set = convex::guards_among(guards, robots);
        let chosen: Vec<Guard> = set.iter().map(|&g| guards[g]).collect();
        let key = (robots.to_vec(), chosen);
        if self.known.contains(&key) {
            return None;
        }
        let query = convex::Query {
            horizon: l,
            robots,
            guards: &key.1,
            objective: false,
            free_start: false,
        };
        match convex::solve(world, &query, self.convex) {
            LpOutcome::Feasible(_) => {
                self.known.insert(key);
                None
            }
            LpOutcome::Infeasible { weights } if world.planner.dwell > 1 => Some(
                convex::farkas_robots(world, l, guards, &set, robots, &weights, self.convex)
                    .unwrap_or((set, robots.to_vec())),
            ),
            _ => Some((set, robots.to_vec())),
        }
    }
}

/// The guards (indices) that constrain robot `i` alone: its cells,
/// passages and the loop closure, not its separations.
fn own_guard_indices(guards: &[Guard], i: usize) -> Vec<usize> {
    (0..guards.len())
        .filter(|&g| !matches!(guards[g], Guard::Separation { .. }) && guards[g].involves(i))
        .collect()
}

/// How many longer loops through a failed lasso's end are tried
/// ([`Search::learn_longer_loops`]); each costs one short program, and the
/// first that is feasible ends the run. Not tuned.
const LONGER_LOOPS_TRIED: usize = 8;

/// How many of a failed team proposal's longest separation chains
/// ([`crate::search::chains::chain_robot_sets`]) are tried as the robots in
/// conflict, when no pair is: each costs one program over its robots, and
/// the longest are the likeliest. Not tuned.
const CHAIN_SETS_TRIED: usize = 4;

/// For every pair of robots in close cells at a step, the scores of the four
/// separation directions: the mean signed gap along each over the step's
/// samples, in the robots' independent solutions. With `only_kept`, a pair
/// and step is hinted only where those solutions keep the best-scored
/// direction at every sample of the step: elsewhere they cross, and the
/// hint is a guess no better than the cells' centroids. That pays at
/// dwell > 1 and not at 1, once the hints are kept where they do not clash
/// ([`ask_with_hints`]); over five robot orders, fig1-team N = 6 and 8 at
/// dwell 6 took 124.7 s in all against 208.1 s with every pair hinted,
/// cross N = 5..8 at dwell 4 18.2 s against 14.9 s (median of cross N = 8
/// 1.66 against 1.11 s), and cross N = 3..8 at dwell 1 (three orders)
/// 115.9 s against 82.8 s.
fn separation_hints(
    enc: &Encoding,
    guard_lits: &[(varisat::Lit, Guard)],
    alone: &[Option<&convex::Trajectory>],
    l: usize,
    dwell: usize,
    only_kept: bool,
) -> SeparationHints {
    let cells = enc.cells_in_model(guard_lits, l);
    let world = enc.world();
    let needed = crate::search::convex::planned_separation(world);
    let mut hints = SeparationHints::new();
    let position = |i: usize, s: usize| -> Option<[f64; 2]> {
        let traj = alone[i]?;
        Some(world.robots[i].position(&traj.states[i][s]))
    };
    for a in 0..world.robots.len() {
        for b in a + 1..world.robots.len() {
            let steps = cells[a]
                .iter()
                .zip(&cells[b])
                .enumerate()
                .take(l + 1)
                .skip(1);
            for (t, (&ca, &cb)) in steps {
                if !enc.cells_close(ca, cb) {
                    continue;
                }
                let mut gap = [0.0f64; 2];
                let mut least = [f64::INFINITY; 4];
                for s in (t - 1) * dwell + 1..=t * dwell {
                    if let (Some(pa), Some(pb)) = (position(a, s), position(b, s)) {
                        let d = [pa[0] - pb[0], pa[1] - pb[1]];
                        gap[0] += d[0];
                        gap[1] += d[1];
                        for k in 0..4 {
                            let signed = if k % 2 == 0 { d[k / 2] } else { -d[k / 2] };
                            least[k] = least[k].min(signed);
                        }
                    }
                }
                let scores = [gap[0], -gap[0], gap[1], -gap[1]];
                if only_kept && least[best_direction(&scores)] < needed {
                    continue;
                }
                hints.insert((a, b, t), scores);
            }
        }
    }
    hints
}

/// Rounds of repair by the team's closest trajectory before a failed
/// proposal is learnt from, at dwell 1. When it was added, at dwell 4 (one
/// sweep each), 3 rounds solved cross N = 8 in 15 s (no plan within 60 s
/// without) and took fig1-team N = 4 from 43 to 69 s.
const REPAIR_ROUNDS: usize = 3;

/// The rounds of repair for this world: none at dwell > 1. There the
/// directions of the closest trajectory, held over a whole step, rarely
/// meet the learnt clauses (fig1-team N = 6 at dwell 4: no new proposal
/// from 201 repairs, which took 21 of its 60 s), and without the repair,
/// in one pair of runs: cross N = 6 / 7 at dwell 4 2.15 → 1.21 s and 5.5 →
/// 3.0 s, fig1-team N = 4 at dwell 4 18.3 → 14.0 s, N = 6 at dwell 6
/// 35.7 → 20.2 s; fig1-team N = 2 at dwell 4 2.24 → 2.50 s. At dwell 1 the
/// repair pays: cross N = 6 4.7 s against 33.9 s without, N = 8 33 s
/// against no plan within 60 s.
fn repair_rounds(world: &World) -> usize {
    if world.planner.dwell == 1 {
        REPAIR_ROUNDS
    } else {
        0
    }
}

/// The whole team's program with the effort objective: the plan's own LP.
/// Its feasibility is decided first, without the objective: the blocks the
/// recent solutions satisfy are not solved and the |u| variables are not
/// there, and every proposal but the last is infeasible. The answer and the
/// search are the same (one more LP per plan); in one pair of runs
/// fig1-team N = 4 / 6 at dwell 6 took 5.45 / 10.52 s instead of 5.68 /
/// 10.70 s and cross N = 7 at dwell 4 2.12 s instead of 2.34 s.
fn solve_team(world: &World, l: usize, guards: &[Guard], convex: &mut ConvexStats) -> LpOutcome {
    let all: Vec<usize> = (0..world.robots.len()).collect();
    let mut query = convex::Query {
        horizon: l,
        robots: &all,
        guards,
        objective: false,
        free_start: false,
    };
    // Numerical trouble in the feasibility program is no answer: the
    // objective's program decides then.
    if let infeasible @ LpOutcome::Infeasible { .. } = convex::solve(world, &query, convex) {
        return infeasible;
    }
    query.objective = true;
    convex::solve(world, &query, convex)
}

/// The SAT solver's proposal with the cells, passages and loop of
/// `guard_lits` and, where it can, the separation directions `hints` favour;
/// `None` when the learnt clauses forbid those cells. When the hinted
/// directions clash with the learnt clauses, those in the solver's failed
/// core are given up and the rest asked for again, up to
/// [`HINT_ROUNDS`] times, rather than all dropped at once.
fn ask_with_hints(
    enc: &mut Encoding,
    l: usize,
    guard_lits: &[(varisat::Lit, Guard)],
    hints: &SeparationHints,
) -> Result<Option<Vec<(varisat::Lit, Guard)>>, PlanError> {
    let kept: Vec<varisat::Lit> = guard_lits
        .iter()
        .filter(|(_, g)| !matches!(g, Guard::Separation { .. }))
        .map(|&(lit, _)| lit)
        .collect();
    let mut hinted = hinted_directions(enc, hints);
    for _ in 0..HINT_ROUNDS {
        let mut assumptions = kept.clone();
        assumptions.extend_from_slice(&hinted);
        if let Some(model) = enc
            .solve(l, &assumptions, hints)
            .map_err(PlanError::Internal)?
        {
            return Ok(Some(model));
        }
        let core: std::collections::HashSet<varisat::Lit> =
            enc.failed_assumptions().into_iter().collect();
        let before = hinted.len();
        hinted.retain(|lit| !core.contains(lit));
        // The cells themselves clash (no hint in the core), or nothing is
        // left to give up.
        if hinted.len() == before || hinted.is_empty() {
            break;
        }
    }
    Ok(None)
}

/// Rounds of [`ask_with_hints`] that give up the hinted directions in the
/// solver's failed core. Not tuned.
const HINT_ROUNDS: usize = 8;

/// The literal of the best-scored separation direction of every hinted
/// pair and step.
fn hinted_directions(enc: &Encoding, hints: &SeparationHints) -> Vec<varisat::Lit> {
    let mut lits = vec![];
    for (&(a, b, t), scores) in hints {
        let k = best_direction(scores);
        let guard = Guard::Separation {
            a,
            b,
            t,
            axis: k / 2,
            positive: k.is_multiple_of(2),
        };
        if let Some(lit) = enc.guard_literal(&guard) {
            lits.push(lit);
        }
    }
    lits
}

/// The direction (0: +x, 1: −x, 2: +y, 3: −y, as in [`Guard::Separation`])
/// a hint's scores favour.
fn best_direction(scores: &[f64; 4]) -> usize {
    (0..4)
        .max_by(|&x, &y| scores[x].total_cmp(&scores[y]))
        .unwrap_or(0)
}

fn real_variables(world: &World, l: usize) -> usize {
    world
        .robots
        .iter()
        .map(|r| (l + 1) * r.state_dim() + 2 * l * r.input_dim())
        .sum()
}

/// The plan in samples: Boolean step t ≥ 1 covers samples (t−1)·d+1 ..= t·d,
/// so a loop to Boolean step k starts again at sample (k−1)·d+1.
fn build_plan(
    world: &World,
    loop_start: Option<usize>,
    traj: convex::Trajectory,
    step_cells: Vec<Vec<usize>>,
) -> Plan {
    let d = world.planner.dwell;
    let horizon = traj.inputs.first().map_or(0, Vec::len);
    let cells: Vec<Vec<usize>> = step_cells
        .iter()
        .map(|c| (0..=horizon).map(|s| c[s.div_ceil(d)]).collect())
        .collect();
    let loop_start = loop_start.map(|k| (k - 1) * d + 1);
    let robots = world
        .robots
        .iter()
        .enumerate()
        .map(|(i, robot)| {
            let states = traj.states[i].clone();
            let positions: Vec<[f64; 2]> = states.iter().map(|x| robot.position(x)).collect();
            let labels = cells[i]
                .iter()
                .map(|&c| {
                    world.cells[c]
                        .labels
                        .iter()
                        .map(|&r| world.regions[r].name.clone())
                        .collect()
                })
                .collect();
            RobotPlan {
                name: robot.name.clone(),
                states,
                inputs: traj.inputs[i].clone(),
                positions,
                cells: cells[i].clone(),
                labels,
            }
        })
        .collect();
    Plan {
        horizon,
        loop_start,
        dt: world.robots.first().map_or(0.0, |r| r.dt),
        robots,
    }
}

/// Earliest-arrival cuts: for each robot and cell, the steps at which the
/// robot alone cannot be in the cell, found one LP at a time until it can.
struct ReachabilityCuts {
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
    fn new(world: &World, enabled: bool) -> Self {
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

    fn extend_to(
        &mut self,
        l: usize,
        enc: &mut Encoding,
        convex: &mut ConvexStats,
        stats: &mut Stats,
    ) {
        if !self.enabled {
            return;
        }
        let world = enc.world();
        while self.done < l {
            let t = self.done + 1;
            for i in 0..world.robots.len() {
                for j in 0..world.cells.len() {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two robots side by side in one open room: every step needs a
    /// separation literal between them.
    const ROOM: &str = r#"
[workspace]
bounds = [0, 2, 0, 1]
[[robot]]
name = "r1"
start = [0.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[[robot]]
name = "r2"
start = [1.5, 0.5]
dynamics = { integrators = 1, dt = 0.5 }
u_max = 1.0
x_max = 1.0
[mission]
epsilon = 0.2
formula = "true"
"#;

    /// The SAT solver's first proposal at horizon `l`, the horizons up to
    /// it added.
    fn first_proposal(enc: &mut Encoding, l: usize) -> Vec<(varisat::Lit, Guard)> {
        for h in 1..=l {
            enc.add_horizon(h);
        }
        enc.solve(l, &[], &SeparationHints::new())
            .expect("the solver answers")
            .expect("the room has a plan")
    }

    /// Robot `i`'s solution alone at these positions (one integrator: the
    /// state is the position).
    fn trajectory(i: usize, positions: &[[f64; 2]]) -> convex::Trajectory {
        let mut states = vec![vec![]; i + 1];
        states[i] = positions.iter().map(|p| p.to_vec()).collect();
        convex::Trajectory {
            states,
            inputs: vec![vec![]; i + 1],
        }
    }

    /// A pair's program found feasible is remembered at its horizon: asked
    /// again for the same guards, no program is solved; a pair whose
    /// guards differ is solved.
    #[test]
    fn a_feasible_pair_is_solved_once() {
        let world = World::from_toml_str(ROOM, "room.toml", "room").expect("the room is valid");
        let mut enc = Encoding::new(&world);
        let l = 2;
        let first = first_proposal(&mut enc, l);
        // The same cells with r1 left of r2 throughout, where they start.
        let r1 = trajectory(0, &[[0.5, 0.5]; 3]);
        let r2 = trajectory(1, &[[1.5, 0.5]; 3]);
        let hints = separation_hints(&enc, &first, &[Some(&r1), Some(&r2)], l, 1, false);
        let proposal = ask_with_hints(&mut enc, l, &first, &hints)
            .expect("the solver answers")
            .expect("the room has a plan");
        let guards: Vec<Guard> = proposal.iter().map(|&(_, g)| g).collect();
        let (mut convex, mut known) = (ConvexStats::default(), FeasibleSets::new());
        let alone = [None, None];
        let mut ask = |guards: &[Guard], convex: &mut ConvexStats| {
            let before = convex.solves;
            let conflict = FewerRobots {
                world: &world,
                l,
                guards,
                alone: &alone,
                convex,
                known: &mut known,
            }
            .infeasible_together(&[0, 1]);
            (conflict.is_some(), convex.solves - before)
        };
        assert_eq!(
            ask(&guards, &mut convex),
            (false, 1),
            "the room's proposal is feasible"
        );
        assert_eq!(ask(&guards, &mut convex), (false, 0), "remembered");
        // Without its loop closure the pair's program is another one.
        let open: Vec<Guard> = guards
            .iter()
            .copied()
            .filter(|g| !matches!(g, Guard::LoopClosure { .. }))
            .collect();
        assert_ne!(open.len(), guards.len());
        assert_eq!(ask(&open, &mut convex), (false, 1));
    }

    /// Only a direction the robots' own solutions keep at every sample of
    /// the step is hinted with `only_kept`; without, every close pair is.
    #[test]
    fn only_kept_directions_are_hinted() {
        let world = World::from_toml_str(ROOM, "room.toml", "room").expect("the room is valid");
        let mut enc = Encoding::new(&world);
        let l = 2;
        let proposal = first_proposal(&mut enc, l);
        // r1 stays put on the left; r2 comes from the right and meets it
        // at step 2, where no direction is kept.
        let r1 = trajectory(0, &[[0.5, 0.5], [0.5, 0.5], [0.5, 0.5]]);
        let r2 = trajectory(1, &[[1.5, 0.5], [1.5, 0.5], [0.5, 0.5]]);
        let alone = [Some(&r1), Some(&r2)];
        let kept = separation_hints(&enc, &proposal, &alone, l, 1, true);
        let every = separation_hints(&enc, &proposal, &alone, l, 1, false);
        assert_eq!(kept.keys().collect::<Vec<_>>(), vec![&(0, 1, 1)]);
        assert_eq!(
            every.keys().collect::<Vec<_>>(),
            vec![&(0, 1, 1), &(0, 1, 2)]
        );
        // r1 is to the left: a.x − b.x is the lowest score.
        let scores = kept[&(0, 1, 1)];
        assert!(scores[1] > scores[0], "{scores:?}");
    }

    /// A hinted direction the learnt clauses forbid costs only itself: the
    /// other steps keep theirs (all were dropped at once before, and the
    /// hints were then lost whenever one clashed).
    #[test]
    fn a_clashing_hint_is_given_up_alone() {
        let world = World::from_toml_str(ROOM, "room.toml", "room").expect("the room is valid");
        let mut enc = Encoding::new(&world);
        let l = 3;
        let proposal = first_proposal(&mut enc, l);
        // r1 to the left of r2 at every step: a.x − b.x ≤ −margin.
        let mut hints = SeparationHints::new();
        for t in 1..=l {
            hints.insert((0, 1, t), [-1.0, 1.0, 0.0, 0.0]);
        }
        let left = |t| Guard::Separation {
            a: 0,
            b: 1,
            t,
            axis: 0,
            positive: false,
        };
        let forbidden = enc.guard_literal(&left(2)).expect("step 2 has separations");
        enc.block(&[forbidden]);
        let model = ask_with_hints(&mut enc, l, &proposal, &hints)
            .expect("the solver answers")
            .expect("the other directions are still allowed");
        let guards: Vec<Guard> = model.iter().map(|&(_, g)| g).collect();
        assert!(guards.contains(&left(1)), "{guards:?}");
        assert!(guards.contains(&left(3)), "{guards:?}");
        assert!(!guards.contains(&left(2)), "{guards:?}");
    }
}
