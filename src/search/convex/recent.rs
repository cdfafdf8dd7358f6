//! Recent blocks' feasible solutions, kept by what each variable is
//! ([`VarKey`]) rather than by its index, so that a solution of one program
//! can answer a block of another: certificate searches and consecutive
//! proposals solve many programs that share most of their blocks.

use super::block_solver::Block;
use super::rows::{Row, VarKey};

/// The feasible solutions of recent blocks, by [`VarKey`], most recently
/// useful first. A feasibility program's block is checked against them
/// before it is solved: one that satisfies every row of the block answers
/// it. The deletion filter and the Farkas support test subsets of one set,
/// consecutive proposals share most of their cells, and a prefix of a
/// longer program's solution satisfies the shorter program; so the block of
/// the axis that is not in conflict, or of the robot whose cells did not
/// change, is rarely solved twice. A solution checked this way can only
/// claim "feasible", which is never what a certificate rests on, and a plan
/// is re-checked independently.
#[derive(Debug, Clone, Default)]
pub(super) struct RecentSolutions {
    entries: std::collections::VecDeque<KnownSolution>,
}

/// One block's solution: keys sorted, values in the same order.
#[derive(Debug, Clone)]
struct KnownSolution {
    keys: Vec<VarKey>,
    values: Vec<f64>,
}

impl KnownSolution {
    fn value(&self, key: &VarKey) -> Option<f64> {
        self.keys.binary_search(key).ok().map(|i| self.values[i])
    }
}

/// Solutions [`RecentSolutions`] keeps (the least recently useful go
/// first); keeping more no longer pays.
const RECENT_SOLUTIONS_KEPT: usize = 256;

/// How far a known solution may miss a row, relative to the row's scale:
/// above clarabel's own accuracy (1e-8), far below any margin of the plan.
const REUSE_TOLERANCE: f64 = 1e-6;

impl RecentSolutions {
    pub(super) fn remember(&mut self, mut pairs: Vec<(VarKey, f64)>) {
        if pairs.is_empty() {
            return;
        }
        pairs.sort_unstable_by_key(|a| a.0);
        if self.entries.len() == RECENT_SOLUTIONS_KEPT {
            self.entries.pop_back();
        }
        self.entries.push_front(KnownSolution {
            keys: pairs.iter().map(|p| p.0).collect(),
            values: pairs.iter().map(|p| p.1).collect(),
        });
    }

    /// Values (in `block.vars`' order, `keys` being their keys) of a known
    /// solution that satisfies every row of the block; the guarded rows,
    /// where programs differ, are checked first.
    pub(super) fn satisfying(
        &mut self,
        keys: &[Option<VarKey>],
        block: &Block,
        rows: &[&Row],
        n_eq: usize,
    ) -> Option<Vec<f64>> {
        if self.entries.is_empty() {
            return None;
        }
        let keys: Option<Vec<VarKey>> = keys.iter().copied().collect();
        let keys = keys?;
        let (&first, &last) = (keys.iter().min()?, keys.iter().max()?);
        // The block's rows over the positions of its variables, the guarded
        // rows (where programs differ) first, flattened once for all tries.
        let mut order: Vec<usize> = block
            .rows
            .iter()
            .copied()
            .filter(|&r| rows[r].2.is_some())
            .collect();
        let n_guarded = order.len();
        order.extend(block.rows.iter().copied().filter(|&r| rows[r].2.is_none()));
        let mut terms: Vec<(usize, f64)> = vec![];
        let mut ends: Vec<(usize, f64, bool)> = vec![];
        for &r in &order {
            let (row_terms, rhs, _) = rows[r];
            for &(v, a) in row_terms.iter().filter(|t| t.1 != 0.0) {
                terms.push((block.vars.binary_search(&v).ok()?, a));
            }
            ends.push((terms.len(), *rhs, r < n_eq));
        }
        // Rows `ends[range]`, with the value of the block's j-th variable from `x`.
        let hold = |range: std::ops::Range<usize>, x: &dyn Fn(usize) -> Option<f64>| -> bool {
            let mut from = if range.start == 0 {
                0
            } else {
                ends[range.start - 1].0
            };
            ends[range].iter().all(|&(to, rhs, eq)| {
                let mut lhs = 0.0;
                let mut scale = rhs.abs().max(1.0);
                for &(j, a) in &terms[from..to] {
                    let Some(x) = x(j) else {
                        return false;
                    };
                    lhs += a * x;
                    scale = scale.max((a * x).abs());
                }
                from = to;
                let miss = if eq { (lhs - rhs).abs() } else { lhs - rhs };
                miss <= REUSE_TOLERANCE * scale
            })
        };
        let mut found = None;
        for (e, known) in self.entries.iter().enumerate() {
            let covers = known.keys.first().is_some_and(|k| *k <= first)
                && known.keys.last().is_some_and(|k| *k >= last);
            if !covers {
                continue;
            }
            // The guarded rows first, looking up only their variables.
            if !hold(0..n_guarded, &|j| known.value(&keys[j])) {
                continue;
            }
            let values: Option<Vec<f64>> = keys.iter().map(|k| known.value(k)).collect();
            if let Some(values) = values.filter(|x| hold(n_guarded..ends.len(), &|j| Some(x[j]))) {
                found = Some((e, values));
                break;
            }
        }
        let (e, values) = found?;
        if let Some(known) = self.entries.remove(e) {
            self.entries.push_front(known);
        }
        Some(values)
    }
}
