//! Learning from a certificate: the blocking clauses, patterns and loop
//! patterns one set of guards found infeasible together becomes, and the
//! certificates found without a search of their own (by analogy with a
//! recent one, by the cells' geometry, longer loops through a failed
//! lasso's end).
//!
//! How a certificate is learnt follows from what it was found to depend on:
//! one infeasible from any start state holds at every time shift and for
//! every like robot ([`crate::search::encode::Encoding::add_pattern`]); one
//! about a lasso's end holds at every later horizon; one that depends on the
//! start holds at its own steps and, for robots that start at rest, at
//! every earlier copy.

use super::analogy;
use super::convex::{self, Guard, Purpose};
use super::state::Search;
use super::Learnt;
use crate::world::LoopEnd;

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
    pub(super) fn learn_geometric(&mut self, l: usize, guards: &[Guard], set: Vec<usize>) {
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
    pub(super) fn learn(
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
        // In a team, only one robot's lasso's ends are templates: its other
        // certificates' variants seldom held and cost the larger teams time.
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
    pub(super) fn learnt_by_analogy(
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

    /// After one robot's lasso's end in a team fails as a loop pattern with
    /// loop start k, the same end with the loop starting at k − 1, k − 2, …,
    /// each tried on the loop pattern's own short program (from a free
    /// start after the run-in) and learnt while it fails, up to
    /// [`LONGER_LOOPS_TRIED`]. The SAT solver is asked for the shortest
    /// loop first, so it would propose these next, one iteration each. Each
    /// one learnt is counted as a certificate (`Learnt::from_proposal`
    /// false). A lone robot does without them: moving a failed lasso's end
    /// to the loop start a proposal has ([`crate::search::analogy`]) solves
    /// fewer programs.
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
/// before its own programs ([`Search::learnt_by_analogy`]): the count
/// that solved the fewest programs in all on the paper's tables, fewer
/// missing certificates and more costing programs of their own.
const VARIANTS_TRIED: usize = 8;

/// The kind of certificate [`Search::learnt_by_analogy`] learns, in traces.
const BY_ANALOGY: &str = "analogy";

/// The kind of certificate [`Search::learn_longer_loops`] learns, in traces.
const LONGER_LOOP: &str = "longer-loop";

/// How many longer loops through a failed lasso's end are tried
/// ([`Search::learn_longer_loops`]); each costs one short program, and the
/// first that is feasible ends the run. Not tuned.
const LONGER_LOOPS_TRIED: usize = 8;
