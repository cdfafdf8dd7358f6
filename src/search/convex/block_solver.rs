//! A program split into independent blocks ([`independent_blocks`]: the
//! variables linked by its rows), and one block solved by clarabel with its
//! rows in a canonical order, reusing a solver already set up for the same
//! rows.
//!
//! A search solves thousands of small programs, and most share their rows
//! with one solved shortly before, but for the right-hand sides: a lone
//! robot's guards are bounds on its position (a side of a box), which take
//! the place of the workspace's rows at their step and keep their terms,
//! and the dynamics and the state and input bounds are the same at every
//! horizon. Setting a clarabel solver up (equilibration, the KKT matrix's
//! ordering and symbolic factorisation) is a large part of a small
//! program's cost. So a block's rows are sorted into a canonical order (for
//! a lone robot, an inequality repeated with the same terms kept once at
//! its tightest right-hand side), and a solver set up for the same terms
//! and objective is given the new right-hand side alone (`update_b`).
//! Clarabel starts every solve from its default point, so the answer is
//! the one a new solver gives for the same canonical rows; the cache only
//! saves the set-up.

use super::rows::Row;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use std::collections::VecDeque;
use std::hash::{Hash, Hasher};

/// What clarabel said about one block.
pub(super) enum BlockOutcome {
    /// The block's variable values, in the order of its variables.
    Solved(Vec<f64>),
    /// The Farkas ray's entries, each with the row (an index into the
    /// program's rows) it belongs to; a row dropped for a tighter one with
    /// the same terms has none, and rows as tight share their row's.
    Infeasible(Vec<(usize, f64)>),
    Failed(String),
}

/// How many set-up solvers [`SolverCache`] keeps, the least recently used
/// going first: nearly nine blocks in ten have the terms of one of the
/// last 64, and keeping more adds few.
pub(super) const SOLVERS_KEPT: usize = 64;

/// The most words (`u64`) the kept solvers' shapes may hold together, a
/// bound on the cache's memory, which grows with a block's size (the
/// solver's KKT matrix and factors, about 140 bytes per word). A lone
/// robot's blocks are at most about 17000 words, so it keeps about its
/// [`SOLVERS_KEPT`]; a large team's reach about 70000, and there the bound
/// holds the cache to about 140 MB.
pub(super) const WORDS_KEPT: usize = 1_000_000;

/// Set-up clarabel solvers by their rows' terms and objective, most
/// recently used first.
#[derive(Default)]
pub(super) struct SolverCache {
    entries: VecDeque<CachedSolver>,
    /// The kept solvers' shapes' lengths, summed (see [`WORDS_KEPT`]).
    words: usize,
    /// Blocks answered by a kept solver, and blocks set up anew.
    pub(super) hits: usize,
    pub(super) misses: usize,
}

impl std::fmt::Debug for SolverCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SolverCache")
            .field("kept", &self.entries.len())
            .field("hits", &self.hits)
            .field("misses", &self.misses)
            .finish()
    }
}

/// A set-up solver and the shape of the rows it was set up for.
struct CachedSolver {
    hash: u64,
    shape: Vec<u64>,
    solver: DefaultSolver<f64>,
}

/// A block's rows in canonical order: the equalities, then the
/// inequalities, each sorted by their terms (with `merge_repeats`, an
/// inequality whose terms repeat kept once).
struct Canonical {
    /// The block's size, objective and every row's terms, flattened: what
    /// a kept solver must match.
    shape: Vec<u64>,
    hash: u64,
    /// Each canonical row's program row.
    origin: Vec<usize>,
    /// Program rows dropped as the same inequality as a canonical row
    /// (the same terms and right-hand side), with that row's index: the
    /// Farkas ray's weight on that row is shared out between them.
    ties: Vec<(usize, usize)>,
    /// Each canonical row's right-hand side.
    b: Vec<f64>,
    n_eq: usize,
    /// Every row's terms over the block's variables (local indices), one
    /// after the other, and where each canonical row's terms end.
    terms: Vec<(usize, f64)>,
    ends: Vec<usize>,
}

/// One row while it is sorted: whether it is an inequality, its terms
/// (`start..end` of the flattened terms), right-hand side and program row.
#[derive(Clone, Copy)]
struct Span {
    inequality: bool,
    start: usize,
    end: usize,
    rhs: f64,
    row: usize,
    guarded: bool,
}

/// One block of a program, as [`SolverCache::solve`] takes it.
pub(super) struct BlockProgram<'a> {
    /// The program's rows, of which the first `n_eq` are equalities.
    pub rows: &'a [&'a Row],
    pub n_eq: usize,
    /// The block's variables (sorted) and rows (indices into `rows`).
    pub vars: &'a [usize],
    pub block_rows: &'a [usize],
    /// The objective over the block's variables, in their order.
    pub q: &'a [f64],
    /// An inequality whose terms repeat is one row at its tightest: the
    /// same feasible set, but another Farkas ray (an interior point's
    /// barrier counts a repeated row twice).
    pub merge_repeats: bool,
}

/// The block's rows in canonical order.
fn canonical(block: &BlockProgram) -> Result<Canonical, String> {
    let BlockProgram {
        rows,
        n_eq,
        vars,
        block_rows,
        q,
        merge_repeats,
    } = *block;
    let mut flat: Vec<(usize, f64)> = vec![];
    let mut spans: Vec<Span> = Vec::with_capacity(block_rows.len());
    for &r in block_rows {
        let (terms, rhs, guard) = rows[r];
        let start = flat.len();
        for &(c, v) in terms.iter().filter(|&&(_, v)| v != 0.0) {
            // Every variable a row links is in the row's block, whose
            // variables are sorted.
            let Ok(j) = vars.binary_search(&c) else {
                return Err(format!("variable {c} outside its row's block"));
            };
            flat.push((j, v));
        }
        flat[start..].sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        spans.push(Span {
            inequality: r >= n_eq,
            start,
            end: flat.len(),
            rhs: *rhs,
            row: r,
            guarded: guard.is_some(),
        });
    }
    let terms_of = |s: &Span| &flat[s.start..s.end];
    // Equalities first (clarabel's zero cone), then by terms; among
    // inequalities with the same terms the tightest first, and on a tie
    // the one a guard imposes (so that the Farkas ray names it).
    spans.sort_unstable_by(|a, b| {
        a.inequality
            .cmp(&b.inequality)
            .then_with(|| cmp_terms(terms_of(a), terms_of(b)))
            .then_with(|| {
                if a.inequality {
                    a.rhs.total_cmp(&b.rhs)
                } else {
                    std::cmp::Ordering::Equal
                }
            })
            .then_with(|| b.guarded.cmp(&a.guarded))
            .then_with(|| a.row.cmp(&b.row))
    });
    // An inequality with the terms of the one before it is dropped; if it
    // is as tight, it stands in the same row (`ties`).
    let mut kept: Vec<Span> = Vec::with_capacity(spans.len());
    let mut ties: Vec<(usize, usize)> = vec![];
    for span in spans {
        match kept.last() {
            Some(last)
                if merge_repeats
                    && span.inequality
                    && last.inequality
                    && terms_of(&span) == terms_of(last) =>
            {
                if span.rhs == last.rhs {
                    ties.push((kept.len() - 1, span.row));
                }
            }
            _ => kept.push(span),
        }
    }
    let spans = kept;
    let n_eq = spans.iter().take_while(|s| !s.inequality).count();
    let mut shape = Vec::with_capacity(3 + q.len() + spans.len() + 2 * flat.len());
    shape.extend([vars.len() as u64, spans.len() as u64, n_eq as u64]);
    shape.extend(q.iter().map(|x| x.to_bits()));
    let mut terms = Vec::with_capacity(flat.len());
    let mut ends = Vec::with_capacity(spans.len());
    for s in &spans {
        shape.push((s.end - s.start) as u64);
        for &(j, v) in terms_of(s) {
            shape.push(j as u64);
            shape.push(v.to_bits());
        }
        terms.extend_from_slice(terms_of(s));
        ends.push(terms.len());
    }
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    shape.hash(&mut hasher);
    Ok(Canonical {
        hash: hasher.finish(),
        shape,
        origin: spans.iter().map(|s| s.row).collect(),
        ties,
        b: spans.iter().map(|s| s.rhs).collect(),
        n_eq,
        terms,
        ends,
    })
}

fn cmp_terms(a: &[(usize, f64)], b: &[(usize, f64)]) -> std::cmp::Ordering {
    for (x, y) in a.iter().zip(b) {
        let order = x.0.cmp(&y.0).then(x.1.total_cmp(&y.1));
        if order.is_ne() {
            return order;
        }
    }
    a.len().cmp(&b.len())
}

impl SolverCache {
    /// Solves the block, minimising its objective.
    pub(super) fn solve(&mut self, block: &BlockProgram) -> BlockOutcome {
        let canonical = match canonical(block) {
            Ok(c) => c,
            Err(e) => return BlockOutcome::Failed(e),
        };
        let kept = self
            .entries
            .iter()
            .position(|e| e.hash == canonical.hash && e.shape == canonical.shape);
        let mut entry = match kept.and_then(|i| self.entries.remove(i)) {
            Some(mut entry) => {
                self.words -= entry.shape.len();
                if let Err(e) = entry.solver.update_b(&canonical.b) {
                    return BlockOutcome::Failed(format!("clarabel update: {e}"));
                }
                self.hits += 1;
                entry
            }
            None => {
                let solver = match new_solver(&canonical, block.vars.len(), block.q) {
                    Ok(s) => s,
                    Err(e) => return BlockOutcome::Failed(e),
                };
                self.misses += 1;
                CachedSolver {
                    hash: canonical.hash,
                    shape: canonical.shape,
                    solver,
                }
            }
        };
        entry.solver.solve();
        let solution = &entry.solver.solution;
        let outcome = match solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                BlockOutcome::Solved(solution.x.clone())
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                // A row that stands for repeated rows of the program: an
                // interior-point ray would share its weight evenly between
                // the copies.
                let mut copies = vec![1.0; canonical.origin.len()];
                for &(i, _) in &canonical.ties {
                    copies[i] += 1.0;
                }
                let z: Vec<f64> = solution.z.iter().zip(&copies).map(|(z, c)| z / c).collect();
                let rows = canonical.origin.iter().copied().zip(z.iter().copied());
                let tied = canonical.ties.iter().map(|&(i, row)| (row, z[i]));
                BlockOutcome::Infeasible(rows.chain(tied).collect())
            }
            other => BlockOutcome::Failed(format!("clarabel status {other:?}")),
        };
        // A block too large to keep alone is not kept at the others' cost.
        if entry.shape.len() > WORDS_KEPT {
            return outcome;
        }
        self.words += entry.shape.len();
        self.entries.push_front(entry);
        while self.entries.len() > SOLVERS_KEPT || self.words > WORDS_KEPT {
            let Some(oldest) = self.entries.pop_back() else {
                break;
            };
            self.words -= oldest.shape.len();
        }
        debug_assert_eq!(
            self.words,
            self.entries.iter().map(|e| e.shape.len()).sum::<usize>()
        );
        outcome
    }
}

/// A clarabel solver set up for the canonical rows.
fn new_solver(canonical: &Canonical, n: usize, q: &[f64]) -> Result<DefaultSolver<f64>, String> {
    let m = canonical.ends.len();
    let (mut ri, mut ci, mut vals) = (vec![], vec![], vec![]);
    let mut start = 0;
    for (k, &end) in canonical.ends.iter().enumerate() {
        for &(j, v) in &canonical.terms[start..end] {
            ri.push(k);
            ci.push(j);
            vals.push(v);
        }
        start = end;
    }
    let a = CscMatrix::new_from_triplets(m, n, ri, ci, vals);
    let p = CscMatrix::<f64>::zeros((n, n));
    let cones = [
        SupportedConeT::ZeroConeT(canonical.n_eq),
        SupportedConeT::NonnegativeConeT(m - canonical.n_eq),
    ];
    // Settings are valid by construction (defaults with verbosity off), so
    // `build` cannot fail. Iterative refinement of the KKT solves is off: it
    // cost about a third of the time with the same answers, a plan is
    // re-checked independently anyway, and a certificate is confirmed by
    // re-solving it. Presolve is off, and clarabel keeps structural zeros by
    // default, so the right-hand side may be updated.
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .iterative_refinement_enable(false)
        .build()
        .expect("default clarabel settings are valid");
    DefaultSolver::new(&p, q, &a, &canonical.b, &cones, settings)
        .map_err(|e| format!("clarabel setup: {e}"))
}

/// Variables linked by rows (sorted), and those rows (indices into the equalities
/// followed by the inequalities, in order, so equalities come first).
pub(super) struct Block {
    pub(super) vars: Vec<usize>,
    pub(super) rows: Vec<usize>,
}

/// The connected components of the variables under "appear in one row",
/// with their rows; in order of their first variable.
pub(super) fn independent_blocks(n: usize, rows: &[&Row]) -> Vec<Block> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut v: usize) -> usize {
        while parent[v] != v {
            parent[v] = parent[parent[v]];
            v = parent[v];
        }
        v
    }
    for (terms, _, _) in rows {
        let mut vars = linked(terms);
        if let Some(first) = vars.next() {
            let a = root(&mut parent, first);
            for v in vars {
                let b = root(&mut parent, v);
                if a != b {
                    parent[b] = a;
                }
            }
        }
    }
    let mut index_of_root = vec![usize::MAX; n];
    let mut blocks: Vec<Block> = vec![];
    for v in 0..n {
        let r = root(&mut parent, v);
        if index_of_root[r] == usize::MAX {
            index_of_root[r] = blocks.len();
            blocks.push(Block {
                vars: vec![],
                rows: vec![],
            });
        }
        blocks[index_of_root[r]].vars.push(v);
    }
    for (r, (terms, _, _)) in rows.iter().enumerate() {
        // A row without terms constrains nothing the solver can move; it is
        // kept in the first block, where clarabel judges `0 = b` or `0 ≤ b`.
        let b = linked(terms)
            .next()
            .map_or(0, |v| index_of_root[root(&mut parent, v)]);
        blocks[b].rows.push(r);
    }
    blocks
}

/// The variables of a row that it links: a zero coefficient (the y term of a
/// vertical edge's half-plane) links nothing.
fn linked(terms: &[(usize, f64)]) -> impl Iterator<Item = usize> + '_ {
    terms.iter().filter(|&&(_, c)| c != 0.0).map(|&(v, _)| v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_coefficients_do_not_link_blocks() {
        let rows = [
            (vec![(0, 1.0), (1, 2.0)], 1.0, None),
            (vec![(2, 1.0), (1, 0.0), (3, -1.0)], 0.0, None),
            (vec![(4, 0.0)], 0.0, None),
        ];
        let refs: Vec<&Row> = rows.iter().collect();
        let blocks = independent_blocks(5, &refs);
        let vars: Vec<Vec<usize>> = blocks.iter().map(|b| b.vars.clone()).collect();
        assert_eq!(vars, vec![vec![0, 1], vec![2, 3], vec![4]]);
        let owned: Vec<Vec<usize>> = blocks.iter().map(|b| b.rows.clone()).collect();
        // The term-less row stays with the first block.
        assert_eq!(owned, vec![vec![0, 2], vec![1], vec![]]);
    }

    /// The rows of a small program over variables 0..3: x₀ + x₁ = 1,
    /// x₁ − x₂ = 0, then `x₂ ≤ upper` (guard 0), `x₂ ≥ lower` (guard 1),
    /// `x₀ ≤ 5` twice (the second with guard 2), and x₀, x₁ ≥ −3.
    fn program(upper: f64, lower: f64) -> Vec<Row> {
        vec![
            (vec![(0, 1.0), (1, 1.0)], 1.0, None),
            (vec![(2, -1.0), (1, 1.0)], 0.0, None),
            (vec![(2, 1.0)], upper, Some(0)),
            (vec![(2, -1.0)], -lower, Some(1)),
            (vec![(0, 1.0)], 5.0, None),
            (vec![(0, 1.0)], 5.0, Some(2)),
            (vec![(0, -1.0)], 3.0, None),
            (vec![(1, -1.0)], 3.0, None),
        ]
    }

    fn solve_with(cache: &mut SolverCache, rows: &[Row]) -> BlockOutcome {
        solve_merging(cache, rows, true)
    }

    fn solve_merging(cache: &mut SolverCache, rows: &[Row], merge_repeats: bool) -> BlockOutcome {
        let refs: Vec<&Row> = rows.iter().collect();
        let all: Vec<usize> = (0..rows.len()).collect();
        cache.solve(&BlockProgram {
            rows: &refs,
            n_eq: 2,
            vars: &[0, 1, 2],
            block_rows: &all,
            q: &[0.0, 0.0, 0.0],
            merge_repeats,
        })
    }

    #[test]
    fn a_kept_solver_takes_a_new_right_hand_side() {
        let mut cache = SolverCache::default();
        let BlockOutcome::Solved(x) = solve_with(&mut cache, &program(0.8, 0.2)) else {
            panic!("0.2 ≤ x₂ ≤ 0.8 is feasible");
        };
        assert!((0.2 - 1e-6..=0.8 + 1e-6).contains(&x[2]), "{x:?}");
        assert!((x[0] + x[1] - 1.0).abs() < 1e-6, "{x:?}");
        // The same terms, another right-hand side: an infeasible program,
        // answered by the solver already set up.
        let BlockOutcome::Infeasible(ray) = solve_with(&mut cache, &program(0.2, 0.8)) else {
            panic!("0.8 ≤ x₂ ≤ 0.2 is infeasible");
        };
        assert_eq!((cache.hits, cache.misses), (1, 1));
        let weight = |row: usize| ray.iter().find(|(r, _)| *r == row).map(|(_, z)| z.abs());
        assert!(weight(2).is_some_and(|z| z > 1e-6), "{ray:?}");
        assert!(weight(3).is_some_and(|z| z > 1e-6), "{ray:?}");
    }

    #[test]
    fn the_kept_words_are_the_kept_shapes() {
        let mut cache = SolverCache::default();
        solve_with(&mut cache, &program(0.8, 0.2));
        let one = cache.words;
        assert!(one > 0 && cache.entries.len() == 1);
        // A hit keeps the one solver, a new shape adds its own.
        solve_with(&mut cache, &program(0.7, 0.1));
        assert_eq!((cache.words, cache.entries.len()), (one, 1));
        solve_merging(&mut cache, &program(0.8, 0.2), false);
        assert_eq!(cache.entries.len(), 2);
        let total: usize = cache.entries.iter().map(|e| e.shape.len()).sum();
        assert_eq!(cache.words, total);
        assert!(cache.words <= WORDS_KEPT);
    }

    #[test]
    fn a_repeated_inequality_is_one_row_weighed_for_both() {
        let mut cache = SolverCache::default();
        let rows = program(0.2, 0.8);
        let BlockOutcome::Infeasible(ray) = solve_with(&mut cache, &rows) else {
            panic!("infeasible");
        };
        // x₀ ≤ 5 appears twice with the same right-hand side: one row of
        // the program stands for both, and its weight is shared equally.
        let weight = |row: usize| ray.iter().find(|(r, _)| *r == row).map(|(_, z)| *z);
        assert!(weight(4).is_some() && weight(4) == weight(5), "{ray:?}");
        assert_eq!(ray.len(), rows.len());
    }

    #[test]
    fn unmerged_repeats_are_rows_of_their_own() {
        let mut rows = program(0.2, 0.8);
        rows[5].1 = 4.0;
        let mut cache = SolverCache::default();
        let BlockOutcome::Infeasible(ray) = solve_merging(&mut cache, &rows, false) else {
            panic!("infeasible");
        };
        let mut named: Vec<usize> = ray.iter().map(|&(r, _)| r).collect();
        named.sort_unstable();
        assert_eq!(named, (0..rows.len()).collect::<Vec<_>>());
        // Another right-hand side for the looser copy: the same rows, so
        // the same solver.
        rows[4].1 = 6.0;
        assert!(matches!(
            solve_merging(&mut cache, &rows, false),
            BlockOutcome::Infeasible(_)
        ));
        assert_eq!((cache.hits, cache.misses), (1, 1));
    }

    #[test]
    fn a_tighter_repeat_replaces_the_looser() {
        let mut rows = program(0.8, 0.2);
        // x₀ ≤ −4 with the terms of x₀ ≤ 5: only the tighter row is kept,
        // and with x₀ ≥ −3 the program is infeasible.
        rows[5].1 = -4.0;
        let mut cache = SolverCache::default();
        let BlockOutcome::Infeasible(ray) = solve_with(&mut cache, &rows) else {
            panic!("x₀ ≤ −4 and x₀ ≥ −3 are infeasible");
        };
        assert!(!ray.iter().any(|(r, _)| *r == 4), "{ray:?}");
        let weight = |row: usize| {
            ray.iter()
                .find(|(r, _)| *r == row)
                .map_or(0.0, |(_, z)| z.abs())
        };
        assert!(weight(5) > 1e-6 && weight(6) > 1e-6, "{ray:?}");
    }

    /// The answer as bits, to compare a kept solver's with a new one's.
    fn bits(outcome: &BlockOutcome) -> (u8, Vec<u64>) {
        match outcome {
            BlockOutcome::Solved(x) => (0, x.iter().map(|v| v.to_bits()).collect()),
            BlockOutcome::Infeasible(z) => (
                1,
                z.iter()
                    .flat_map(|&(r, v)| [r as u64, v.to_bits()])
                    .collect(),
            ),
            BlockOutcome::Failed(_) => (2, vec![]),
        }
    }

    proptest::proptest! {
        /// A kept solver gives the very answer a new one gives, whatever the
        /// programs before it: the cache saves the set-up and nothing else.
        #[test]
        fn a_kept_solver_answers_as_a_new_one(
            bounds in proptest::collection::vec((-2.0f64..2.0, -2.0f64..2.0), 1..8),
        ) {
            let mut kept = SolverCache::default();
            for &(upper, lower) in &bounds {
                let rows = program(upper, lower);
                let with_kept = solve_with(&mut kept, &rows);
                let fresh = solve_with(&mut SolverCache::default(), &rows);
                proptest::prop_assert_eq!(bits(&with_kept), bits(&fresh));
                let feasible = lower <= upper;
                proptest::prop_assert_eq!(matches!(fresh, BlockOutcome::Solved(_)), feasible);
            }
            proptest::prop_assert_eq!(kept.misses, 1);
        }
    }
}
