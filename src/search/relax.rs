//! A lone robot's proposal relaxed where its mission does not care.
//!
//! A region plan fixes the robot's cell at every step, but ψ often depends
//! on a few of them: in reach-avoid only on the step that reaches the goal
//! (the obstacles lie outside the cell graph), and in a visit mission on
//! one step per region. The SAT solver still proposes one cell per step,
//! and at dwell 1 most of its proposals differ from the last only in where
//! the robot waits or wanders, each refuted by its own program.
//!
//! [`relax`] finds, from the last step back, the steps at which ψ holds
//! whatever the robot's cell among the members of a hull holding the
//! proposed cell and the cells before and after it
//! ([`crate::world::CellHull`], a convex piece of free space), by the
//! direct semantics with those atoms unknown
//! ([`crate::ltl::holds_for_every_completion`]), and relaxes "in the
//! cell" to "in the hull" there ([`Guard::InHull`]), dropping the
//! passages into and out of those steps. Every member's planning polygon
//! lies in the hull, so the relaxed program is a relaxation of the
//! proposal's: infeasible, its certificate is sound for the proposal, and
//! for every proposal with the robot in any of the hull's members at those
//! steps (the hull's literal, implied by each member's). Feasible, its
//! trajectory's own cells, read from its positions, make the plan
//! ([`plan_cells`]) when they are adjacent step to step and the motion
//! between two samples stays inside one hull or cell; otherwise the
//! proposal's own program decides.

use crate::ltl::{holds_for_every_completion, Atom};
use crate::search::convex::Guard;
use crate::search::encode::Encoding;
use crate::world::World;
use varisat::Lit;

/// A lone robot's proposal with the steps ψ does not need relaxed.
pub struct Relaxed {
    /// The proposal's guards, with the cells of the relaxed steps made
    /// hulls and the passages into and out of them dropped.
    pub guard_lits: Vec<(Lit, Guard)>,
    /// `hulls[t]`: the hull step t was relaxed to, if it was (t = 0..=L).
    pub hulls: Vec<Option<usize>>,
}

/// The proposal `guard_lits` of a one-robot world (dwell 1), with the
/// robot in cell `cells[t]` at step t = 0..=L, with every step ψ does not
/// need relaxed; `None` when no step can be.
pub fn relax(
    world: &World,
    enc: &Encoding,
    guard_lits: &[(Lit, Guard)],
    cells: &[usize],
) -> Option<Relaxed> {
    let horizon = cells.len() - 1;
    let (_, loop_start) = crate::search::convex::loop_closure(guard_lits.iter().map(|(_, g)| g))?;
    // Step 0 is the start state and step 1 is entered from it, which need
    // not lie in any planning polygon: neither is relaxed.
    let mut relaxed: Vec<Option<usize>> = vec![None; horizon + 1];
    for t in (2..=horizon).rev() {
        let Some(hull) = hull_for(world, cells, t) else {
            continue;
        };
        relaxed[t] = Some(hull);
        let holds = holds_for_every_completion(
            &world.formula,
            horizon + 1,
            Some(loop_start),
            &mut |s, atom| atom_value(world, cells[s], relaxed[s], atom),
        );
        if !holds {
            relaxed[t] = None;
        }
    }
    if relaxed.iter().all(Option::is_none) {
        return None;
    }
    let lits = guard_lits
        .iter()
        .filter_map(|&(lit, g)| match g {
            Guard::InCell { robot, t, .. } if relaxed[t].is_some() => {
                let hull = Guard::InHull {
                    robot,
                    t,
                    hull: relaxed[t]?,
                };
                Some((enc.guard_literal(&hull).unwrap_or(lit), hull))
            }
            Guard::Passage { t, .. } if relaxed[t].is_some() || relaxed[t - 1].is_some() => None,
            _ => Some((lit, g)),
        })
        .collect();
    Some(Relaxed {
        guard_lits: lits,
        hulls: relaxed,
    })
}

/// The first step t after which ψ holds wherever the robot goes, with
/// the robot in `cells[s]` at steps s ≤ t, on the lasso looping back to
/// `loop_start`: past it only the dynamics, the bounds and the free space
/// constrain the proposal. `None` when ψ needs every step.
pub fn decided_at(world: &World, cells: &[usize], loop_start: usize) -> Option<usize> {
    let horizon = cells.len() - 1;
    (0..horizon).find(|&t| {
        holds_for_every_completion(
            &world.formula,
            horizon + 1,
            Some(loop_start),
            &mut |s, atom| {
                if s <= t {
                    atom_value(world, cells[s], None, atom)
                } else {
                    atom_anywhere(world, atom)
                }
            },
        )
    })
}

/// The hull with the most members that holds the proposal's cells at steps
/// t − 1, t and t + 1 (the neighbours a kept step's passage would have
/// kept the motion in), if any.
fn hull_for(world: &World, cells: &[usize], t: usize) -> Option<usize> {
    let around = &cells[t - 1..(t + 2).min(cells.len())];
    (0..world.hulls.len())
        .filter(|&h| around.iter().all(|c| world.hulls[h].members.contains(c)))
        .max_by_key(|&h| (world.hulls[h].members.len(), std::cmp::Reverse(h)))
}

/// The atom's truth with the robot in `cell`, or, where relaxed to a
/// hull, anywhere in it: known where all its members agree.
fn atom_value(world: &World, cell: usize, relaxed: Option<usize>, atom: &Atom) -> Option<bool> {
    // A lone robot: it is robot 0, and the atom's area is judged by the
    // cell's labels.
    let value = |c: usize| atom.holds(|i, area| i == 0 && world.cells[c].in_area(area));
    let Some(hull) = relaxed.map(|h| &world.hulls[h]) else {
        return Some(value(cell));
    };
    let first = value(hull.members[0]);
    hull.members
        .iter()
        .all(|&c| value(c) == first)
        .then_some(first)
}

/// The atom's truth wherever the robot is, when every cell agrees (an
/// obstacle's atom is false in all of them).
fn atom_anywhere(world: &World, atom: &Atom) -> Option<bool> {
    let first = atom_value(world, 0, None, atom)?;
    (1..world.cells.len())
        .all(|c| atom_value(world, c, None, atom) == Some(first))
        .then_some(first)
}

/// How far outside a cell or hull a solved position may be and still count
/// as inside (the programs are solved to about 1e-8; the plan's re-check
/// allows 1e-6).
const INSIDE: f64 = 1e-7;

/// The cells of a relaxed program's trajectory, `positions[t]` at step t:
/// the proposal's cell `proposal[t]` where the step was kept, and where it
/// was relaxed (`hulls[t]`) a member of its hull holding the position,
/// adjacent to the cell before; `None` when some relaxed step has none,
/// or when two consecutive relaxed samples in different cells do not lie
/// in one of their hulls (the motion between them could leave the free
/// space).
pub fn plan_cells(
    world: &World,
    proposal: &[usize],
    hulls: &[Option<usize>],
    positions: &[[f64; 2]],
) -> Option<Vec<usize>> {
    let mut cells: Vec<usize> = Vec::with_capacity(proposal.len());
    for (t, &p) in positions.iter().enumerate() {
        let cell = match hulls[t] {
            Some(h) => {
                let before = cells.last().copied();
                *world.hulls[h].members.iter().find(|&&c| {
                    world.cells[c].polygon.contains(p, INSIDE)
                        && before.is_none_or(|b| world.cells[b].neighbours.contains(&c))
                })?
            }
            None => proposal[t],
        };
        if let Some(&before) = cells.last() {
            if !world.cells[before].neighbours.contains(&cell) {
                return None;
            }
            if before != cell && hulls[t].is_some() && hulls[t - 1].is_some() {
                let q = positions[t - 1];
                let in_hull = |hull: Option<usize>| {
                    hull.is_some_and(|hull| {
                        world.hulls[hull]
                            .inner
                            .iter()
                            .all(|side| side.contains(p, INSIDE) && side.contains(q, INSIDE))
                    })
                };
                if !in_hull(hulls[t - 1]) && !in_hull(hulls[t]) {
                    return None;
                }
            }
        }
        cells.push(cell);
    }
    Some(cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fig. 1's reach-avoid world, and the id of the cell holding `p`.
    fn fig1() -> World {
        // The shipped world file: its geometry is the paper's.
        World::from_file("worlds/fig1-reach-avoid.toml").expect("the shipped world loads")
    }

    fn cell_at(world: &World, p: [f64; 2]) -> usize {
        world
            .cells
            .iter()
            .position(|c| c.polygon.interior_contains(p, 0.0))
            .expect("a free point")
    }

    /// The route below o1 and o2 to the goal, by points in its cells, the
    /// robot held in the goal from `GOAL_STEP` on: `(cells, guard_lits)`.
    const GOAL_STEP: usize = 13;
    fn route(world: &World, enc: &mut Encoding) -> (Vec<usize>, Vec<(Lit, Guard)>) {
        let points = [
            [0.5, 0.5],
            [0.5, 0.5],
            [0.5, 1.5],
            [0.5, 2.5],
            [0.5, 2.5],
            [1.5, 2.7],
            [2.5, 2.0],
            [2.5, 1.5],
            [2.5, 0.5],
            [3.5, 0.3],
            [4.5, 0.3],
            [4.5, 0.9],
            [4.5, 1.3],
            [5.5, 2.0],
            [5.5, 2.0],
            [5.5, 2.0],
        ];
        let cells: Vec<usize> = points.iter().map(|&p| cell_at(world, p)).collect();
        let l = cells.len() - 1;
        enc.add_horizon(l);
        let mut lits = vec![];
        for t in 1..=l {
            let cell = Guard::InCell {
                robot: 0,
                t,
                cell: cells[t],
            };
            lits.push((
                enc.guard_literal(&cell).expect("a step of the horizon"),
                cell,
            ));
            if cells[t] != cells[t - 1] {
                let passage = Guard::Passage {
                    robot: 0,
                    t,
                    from: cells[t - 1],
                    to: cells[t],
                };
                lits.push((
                    enc.guard_literal(&passage).expect("adjacent cells"),
                    passage,
                ));
            }
        }
        let closure = Guard::LoopClosure { horizon: l, k: l };
        lits.push((
            enc.guard_literal(&closure).expect("a loop literal"),
            closure,
        ));
        (cells, lits)
    }

    /// In reach-avoid, every step with a hull holding its cell and the cells
    /// before and after it is relaxed but the one that reaches the goal
    /// (and steps 0 and 1), the middle of the route under o1 among them;
    /// the passages into and out of relaxed steps are dropped, and a
    /// relaxed step's literal is its hull's, not its cell's.
    #[test]
    fn reach_avoid_keeps_only_the_step_reaching_the_goal() {
        let world = fig1();
        let mut enc = Encoding::new(&world);
        let (cells, lits) = route(&world, &mut enc);
        let relaxed = relax(&world, &enc, &lits, &cells).expect("steps to relax");
        let want: Vec<Option<usize>> = (0..cells.len())
            .map(|t| {
                (t >= 2 && t != GOAL_STEP)
                    .then(|| hull_for(&world, &cells, t))
                    .flatten()
            })
            .collect();
        assert_eq!(relaxed.hulls, want);
        // The start's cell, the middle of the route right of o1 (cell 4
        // then cell 1 below it) and the goal.
        for t in [2, 3, 7, GOAL_STEP + 1] {
            assert!(want[t].is_some(), "step {t} (cell {}) has a hull", cells[t]);
        }
        for (t, h) in want.iter().enumerate() {
            if let Some(h) = *h {
                let members = &world.hulls[h].members;
                let around = &cells[t - 1..(t + 2).min(cells.len())];
                assert!(around.iter().all(|c| members.contains(c)), "step {t}");
            }
        }
        for &(lit, g) in &relaxed.guard_lits {
            match g {
                Guard::InCell { t, .. } => assert!(want[t].is_none(), "step {t} kept"),
                Guard::InHull { t, hull, .. } => {
                    assert_eq!(want[t], Some(hull));
                    assert_ne!(Some(lit), enc.cell_literal(0, t, cells[t]));
                }
                Guard::Passage { t, .. } => assert!(want[t].is_none() && want[t - 1].is_none()),
                Guard::LoopClosure { .. } => {}
                Guard::Separation { .. } => panic!("one robot"),
                Guard::Bound { .. } => panic!("relaxing keeps cells, hulls and passages"),
            }
        }
    }

    /// The cells of a relaxed trajectory are read from its positions; a
    /// relaxed sample in a cell not adjacent to the one before is refused.
    #[test]
    fn plan_cells_follow_the_positions_and_refuse_jumps() {
        let world = fig1();
        let mut enc = Encoding::new(&world);
        let (cells, lits) = route(&world, &mut enc);
        let relaxed = relax(&world, &enc, &lits, &cells).expect("steps to relax");
        let centre = |c: usize| world.cells[c].polygon.centroid();
        let mut positions: Vec<[f64; 2]> = cells.iter().map(|&c| centre(c)).collect();
        assert_eq!(
            plan_cells(&world, &cells, &relaxed.hulls, &positions),
            Some(cells.clone())
        );
        // Below the goal, then above p3's left half: the two cells share
        // no edge, though both lie in the goal's hull.
        let below = cell_at(&world, [5.0, 1.3]);
        let above = cell_at(&world, [4.5, 2.5]);
        assert!(!world.cells[below].neighbours.contains(&above));
        let last = cells.len() - 1;
        positions[last - 1] = centre(below);
        let mut moved = cells.clone();
        moved[last - 1] = below;
        positions[last] = centre(above);
        assert_eq!(plan_cells(&world, &cells, &relaxed.hulls, &positions), None);
        positions[last] = centre(cells[last]);
        moved[last] = cells[last];
        assert_eq!(
            plan_cells(&world, &cells, &relaxed.hulls, &positions),
            Some(moved)
        );
    }

    /// ψ is decided at the step reaching the goal in reach-avoid, and at the
    /// later of the two visits in fig1-visit-2, whose "never in an
    /// obstacle" holds wherever the robot goes; a route that never visits
    /// p2 is decided nowhere.
    #[test]
    fn psi_is_decided_at_its_last_needed_step() {
        let world = fig1();
        let mut enc = Encoding::new(&world);
        let (cells, _) = route(&world, &mut enc);
        let l = cells.len() - 1;
        assert_eq!(decided_at(&world, &cells, l), Some(GOAL_STEP));
        let visit = World::from_file("worlds/fig1-visit-2.toml").expect("the shipped world loads");
        let (cells, _) = route(&visit, &mut Encoding::new(&visit));
        let (p1, p2) = (cell_at(&visit, [0.5, 2.5]), cell_at(&visit, [2.5, 0.5]));
        assert_eq!(cells.iter().position(|&c| c == p1), Some(3));
        assert_eq!(cells.iter().position(|&c| c == p2), Some(8));
        assert_eq!(decided_at(&visit, &cells, l), Some(8));
        let without_p2: Vec<usize> = cells
            .iter()
            .map(|&c| if c == p2 { cells[7] } else { c })
            .collect();
        assert_eq!(decided_at(&visit, &without_p2, l), None);
    }
}
