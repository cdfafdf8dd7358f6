//! Refutations that hold at every horizon, from the cell graph alone.
//!
//! Every plan the search can return is a walk in Adj from each robot's
//! start cell, and at every step a robot's atoms are its cell's labels. So
//! a region that no cell reachable in Adj carries can never be entered
//! ([`Reach::unreachable`]), and ψ has no plan at any horizon when ψ is
//! false on every such walk for reasons that do not depend on its length.
//! [`Reach::refutes`] proves that in two sound, incomplete ways:
//!
//! 1. atoms fixed by reachability (`r1 in goal` with goal unreachable is
//!    false at every step) are replaced by constants and ψ simplified: a
//!    result `false` is a proof (`F (r1 in goal)` becomes `F false`);
//! 2. ψ's invariants (the parts of its top-level `G φ`) hold at every step,
//!    so also at step 0 together with ψ itself, and at the step where each
//!    eventuality (`F χ`, `a U χ`, also under `G`) comes true. If for every
//!    combination of reachable cells (the start cells for step 0) that
//!    conjunction is false in three-valued logic, with everything about
//!    later steps unknown, no walk can meet ψ (`F a & G !a`).

use crate::ltl::{AreaRef, Atom, Formula};
use crate::world::World;

/// Cell combinations examined at most; past it nothing is claimed.
const MAX_COMBINATIONS: usize = 4096;

/// Which cells each robot can be in at some step: those reachable in Adj
/// from its start cell.
pub(super) struct Reach<'w> {
    world: &'w World,
    /// `reachable[i][j]`: robot i can be in cell j.
    reachable: Vec<Vec<bool>>,
}

impl<'w> Reach<'w> {
    /// The reachable cells of every robot of `world` (one search of Adj each).
    pub(super) fn new(world: &'w World) -> Self {
        let reachable = (0..world.robots.len())
            .map(|i| {
                let mut seen = vec![false; world.cells.len()];
                let start = world.start_cell(i);
                seen[start] = true;
                let mut stack = vec![start];
                while let Some(c) = stack.pop() {
                    for &n in &world.cells[c].neighbours {
                        if !seen[n] {
                            seen[n] = true;
                            stack.push(n);
                        }
                    }
                }
                seen
            })
            .collect();
        Reach { world, reachable }
    }

    /// Whether robot `robot` can ever be in region `region`.
    fn can_enter(&self, robot: usize, region: usize) -> bool {
        self.cells_of(robot)
            .any(|c| self.world.cells[c].labels.contains(&region))
    }

    /// Whether robot `robot` is in region `region` wherever it can be.
    fn always_in(&self, robot: usize, region: usize) -> bool {
        self.cells_of(robot)
            .all(|c| self.world.cells[c].labels.contains(&region))
    }

    fn cells_of(&self, robot: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.world.cells.len()).filter(move |&c| self.reachable[robot][c])
    }

    /// The (robot, region) pairs that `formula` names and the robot can
    /// never enter, in order of robot, then region.
    pub(super) fn unreachable(&self, formula: &Formula) -> Vec<(usize, usize)> {
        let mut pairs = vec![];
        mentioned(formula, &mut pairs);
        pairs.sort_unstable();
        pairs.dedup();
        pairs.retain(|&(r, g)| !self.can_enter(r, g));
        pairs
    }

    /// Whether `formula` is proven to have no plan at any horizon (see the
    /// module documentation); false says only that no proof was found.
    pub(super) fn refutes(&self, formula: &Formula) -> bool {
        let fixed = self.fix_atoms(formula);
        if fixed == Formula::False {
            return true;
        }
        let mut tops = vec![];
        and_parts(&fixed, &mut tops);
        let mut invariants = vec![];
        for &t in &tops {
            if let Formula::Release(a, b) = t {
                if **a == Formula::False {
                    invariants_of(b, &mut invariants);
                }
            }
        }
        let mut eventual = vec![];
        for &f in tops.iter().chain(&invariants) {
            if let Formula::Until(_, b) = f {
                eventual.push(&**b);
            }
        }
        let Some(all) = self.combinations(&fixed, false) else {
            return false;
        };
        let Some(start) = self.combinations(&fixed, true) else {
            return false;
        };
        let at_start = start
            .iter()
            .all(|cells| self.false_everywhere(tops.iter().chain(&invariants).copied(), cells));
        at_start
            || eventual.iter().any(|chi| {
                all.iter().all(|cells| {
                    self.false_everywhere(invariants.iter().copied().chain([*chi]), cells)
                })
            })
    }

    /// Whether the conjunction of `parts` is false (three-valued) with the
    /// robots in `cells` (`None` for robots the formula does not name).
    fn false_everywhere<'f>(
        &self,
        mut parts: impl Iterator<Item = &'f Formula>,
        cells: &[Option<usize>],
    ) -> bool {
        parts.any(|f| self.now(f, cells) == Some(false))
    }

    /// The value of `f` at a step where robot i is in `cells[i]`: `None`
    /// when it depends on other steps. `a U b` is `b | (a & ?)` and
    /// `a R b` is `b & (a | ?)` at the step itself.
    fn now(&self, f: &Formula, cells: &[Option<usize>]) -> Option<bool> {
        let inside = |robot: usize, area: AreaRef| match (area, cells[robot]) {
            (AreaRef::Region(g), Some(c)) => Some(self.world.cells[c].labels.contains(&g)),
            (AreaRef::Obstacle(_), _) => Some(false),
            (AreaRef::Region(_), None) => None,
        };
        match f {
            Formula::True => Some(true),
            Formula::False => Some(false),
            Formula::Atom(Atom::In { robot, area }) => inside(*robot, *area),
            Formula::Atom(Atom::Count {
                robots,
                area,
                cmp,
                bound,
            }) => {
                let known: Option<Vec<bool>> = robots.iter().map(|&r| inside(r, *area)).collect();
                Some(cmp.holds(known?.iter().filter(|&&v| v).count(), *bound))
            }
            Formula::Not(a) => self.now(a, cells).map(|v| !v),
            Formula::And(a, b) => and3(self.now(a, cells), self.now(b, cells)),
            Formula::Or(a, b) => or3(self.now(a, cells), self.now(b, cells)),
            Formula::Next(_) => None,
            Formula::Until(a, b) => or3(self.now(b, cells), and3(self.now(a, cells), None)),
            Formula::Release(a, b) => and3(self.now(b, cells), or3(self.now(a, cells), None)),
        }
    }

    /// Every combination of cells for the robots `formula` names (one cell
    /// per distinct set of named labels), from their reachable cells, or
    /// from their start cells when `at_start`; `None` past
    /// [`MAX_COMBINATIONS`].
    fn combinations(&self, formula: &Formula, at_start: bool) -> Option<Vec<Vec<Option<usize>>>> {
        let mut pairs = vec![];
        mentioned(formula, &mut pairs);
        let n = self.world.robots.len();
        let mut combos: Vec<Vec<Option<usize>>> = vec![vec![None; n]];
        for robot in 0..n {
            let named: Vec<usize> = pairs.iter().filter(|p| p.0 == robot).map(|p| p.1).collect();
            if named.is_empty() {
                continue;
            }
            let choices: Vec<usize> = if at_start {
                vec![self.world.start_cell(robot)]
            } else {
                let mut seen: Vec<Vec<usize>> = vec![];
                let mut choices = vec![];
                for c in self.cells_of(robot) {
                    let mut sig: Vec<usize> = self.world.cells[c]
                        .labels
                        .iter()
                        .copied()
                        .filter(|g| named.contains(g))
                        .collect();
                    sig.sort_unstable();
                    if !seen.contains(&sig) {
                        seen.push(sig);
                        choices.push(c);
                    }
                }
                choices
            };
            if combos.len() * choices.len() > MAX_COMBINATIONS {
                return None;
            }
            combos = combos
                .iter()
                .flat_map(|combo| {
                    choices.iter().map(move |&c| {
                        let mut next = combo.clone();
                        next[robot] = Some(c);
                        next
                    })
                })
                .collect();
        }
        Some(combos)
    }

    /// `f` with the atoms reachability decides replaced by constants, simplified.
    fn fix_atoms(&self, f: &Formula) -> Formula {
        let fix = |a: &Formula| self.fix_atoms(a);
        match f {
            Formula::True | Formula::False => f.clone(),
            Formula::Atom(atom) => self.fixed_atom(atom).map_or_else(
                || f.clone(),
                |v| if v { Formula::True } else { Formula::False },
            ),
            Formula::Not(a) => match fix(a) {
                Formula::True => Formula::False,
                Formula::False => Formula::True,
                a => Formula::Not(Box::new(a)),
            },
            Formula::And(a, b) => match (fix(a), fix(b)) {
                (Formula::False, _) | (_, Formula::False) => Formula::False,
                (Formula::True, x) | (x, Formula::True) => x,
                (a, b) => Formula::And(Box::new(a), Box::new(b)),
            },
            Formula::Or(a, b) => match (fix(a), fix(b)) {
                (Formula::True, _) | (_, Formula::True) => Formula::True,
                (Formula::False, x) | (x, Formula::False) => x,
                (a, b) => Formula::Or(Box::new(a), Box::new(b)),
            },
            Formula::Next(a) => match fix(a) {
                c @ (Formula::True | Formula::False) => c,
                a => Formula::Next(Box::new(a)),
            },
            Formula::Until(a, b) => match (fix(a), fix(b)) {
                (_, c @ (Formula::True | Formula::False)) => c,
                (Formula::False, b) => b,
                (a, b) => Formula::Until(Box::new(a), Box::new(b)),
            },
            Formula::Release(a, b) => match (fix(a), fix(b)) {
                (_, c @ (Formula::True | Formula::False)) => c,
                (Formula::True, b) => b,
                (a, b) => Formula::Release(Box::new(a), Box::new(b)),
            },
        }
    }

    /// The value of `atom` at every step of every walk, when reachability fixes it.
    fn fixed_atom(&self, atom: &Atom) -> Option<bool> {
        let can = |r: usize, area: AreaRef| match area {
            AreaRef::Region(g) => self.can_enter(r, g),
            AreaRef::Obstacle(_) => false,
        };
        let must = |r: usize, area: AreaRef| match area {
            AreaRef::Region(g) => self.always_in(r, g),
            AreaRef::Obstacle(_) => false,
        };
        match atom {
            Atom::In { robot, area } if !can(*robot, *area) => Some(false),
            Atom::In { robot, area } if must(*robot, *area) => Some(true),
            Atom::In { .. } => None,
            Atom::Count {
                robots,
                area,
                cmp,
                bound,
            } => {
                let least = robots.iter().filter(|&&r| must(r, *area)).count();
                let most = robots.iter().filter(|&&r| can(r, *area)).count();
                let values: Vec<bool> = (least..=most).map(|n| cmp.holds(n, *bound)).collect();
                if values.iter().all(|&v| v) {
                    Some(true)
                } else if values.iter().all(|&v| !v) {
                    Some(false)
                } else {
                    None
                }
            }
        }
    }
}

fn and3(a: Option<bool>, b: Option<bool>) -> Option<bool> {
    match (a, b) {
        (Some(false), _) | (_, Some(false)) => Some(false),
        (Some(true), Some(true)) => Some(true),
        _ => None,
    }
}

fn or3(a: Option<bool>, b: Option<bool>) -> Option<bool> {
    match (a, b) {
        (Some(true), _) | (_, Some(true)) => Some(true),
        (Some(false), Some(false)) => Some(false),
        _ => None,
    }
}

/// The parts of `f`'s top-level conjunction.
fn and_parts<'f>(f: &'f Formula, out: &mut Vec<&'f Formula>) {
    match f {
        Formula::And(a, b) => {
            and_parts(a, out);
            and_parts(b, out);
        }
        other => out.push(other),
    }
}

/// The formulas `G φ` makes hold at every step: φ's conjuncts, and those of
/// every `G` among them.
fn invariants_of<'f>(f: &'f Formula, out: &mut Vec<&'f Formula>) {
    let mut parts = vec![];
    and_parts(f, &mut parts);
    for p in parts {
        out.push(p);
        if let Formula::Release(a, b) = p {
            if **a == Formula::False {
                invariants_of(b, out);
            }
        }
    }
}

/// Appends the (robot, region) pairs that the atoms of `f` name.
fn mentioned(f: &Formula, out: &mut Vec<(usize, usize)>) {
    match f {
        Formula::True | Formula::False => {}
        Formula::Atom(Atom::In {
            robot,
            area: AreaRef::Region(g),
        }) => out.push((*robot, *g)),
        Formula::Atom(Atom::Count {
            robots,
            area: AreaRef::Region(g),
            ..
        }) => out.extend(robots.iter().map(|&r| (r, *g))),
        Formula::Atom(_) => {}
        Formula::Not(a) | Formula::Next(a) => mentioned(a, out),
        Formula::And(a, b) | Formula::Or(a, b) | Formula::Until(a, b) | Formula::Release(a, b) => {
            mentioned(a, out);
            mentioned(b, out);
        }
    }
}
