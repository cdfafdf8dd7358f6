//! Separation chains that the cells' geometry rules out, found without a
//! convex program.
//!
//! A team proposal orders the robots along each axis at every step by its
//! separation literals: "a ahead of b by ε". The separations of steps t and
//! t+1 both hold at samples t·d and t·d+1 (each reaches one sample beyond its
//! step), where every robot is also in its cell of step t (at t·d) or t+1 (at
//! t·d+1). So at each such sample the chosen separations along an axis are a
//! system of difference constraints x_v − x_u ≥ ε over positions bounded by
//! the cells' boxes. It is infeasible exactly when it has a cycle, or a chain
//! u → … → v of k separations with k·ε more than the room between u's cell's
//! lowest and v's cell's highest coordinate. Such a chain, with the two cells,
//! is a certificate that needs no LP and holds at every time shift; with many
//! robots it is the commonest reason a team proposal fails (cross with 8
//! robots: 87 of its 200 certificates were chains of 4 to 7 robots).

use crate::search::convex::{planned_separation, Guard};
use crate::world::World;

/// Slack of the chain test: only chains that clearly cannot fit are reported.
const CHAIN_TOLERANCE: f64 = 1e-6;

/// The bounding box [x_min, x_max, y_min, y_max] of a cell's planning
/// polygon: its polygon clipped by the half-planes of
/// [`crate::world::Cell::inner`], or the polygon's own box where that leaves
/// nothing (a box that contains the planning polygon is all a geometric test
/// needs to stay sound).
pub fn inner_box(cell: &crate::world::Cell) -> [f64; 4] {
    let mut p = Some(cell.polygon.clone());
    for h in &cell.inner {
        p = p.and_then(|p| p.clip(h));
    }
    p.unwrap_or_else(|| cell.polygon.clone()).bbox()
}

/// Every infeasible chain or cycle of separations in a team proposal, each as
/// indices into `guards` (the separations and, for a chain, its two ends'
/// cells), at most one per sample and axis: the shortest violated chain
/// there. `boxes` are [`inner_box`] of the world's cells.
pub fn infeasible_chains(
    world: &World,
    boxes: &[[f64; 4]],
    horizon: usize,
    guards: &[Guard],
) -> Vec<Vec<usize>> {
    let n = world.robots.len();
    if n < 3 {
        return vec![];
    }
    // cell_guard[i][t]: the index of robot i's InCell guard at step t.
    let mut cell_guard = vec![vec![None; horizon + 1]; n];
    for (g, guard) in guards.iter().enumerate() {
        if let Guard::InCell { robot, t, .. } = *guard {
            if t <= horizon {
                cell_guard[robot][t] = Some(g);
            }
        }
    }
    let eps = planned_separation(world);
    let mut found: Vec<Vec<usize>> = vec![];
    for t in 1..=horizon {
        let edges_by_axis = [0, 1].map(|axis| separation_edges(guards, t, axis));
        // Sample t·d with the cells of step t; sample t·d+1 with those of
        // step t+1 (only where both separations' steps reach it).
        for cells_step in [t, t + 1] {
            if cells_step > horizon {
                continue;
            }
            let cells: Option<Vec<usize>> = (0..n).map(|i| cell_guard[i][cells_step]).collect();
            let Some(cells) = cells else { continue };
            for (axis, edges) in edges_by_axis.iter().enumerate() {
                if edges.len() < 2 {
                    continue;
                }
                let room = |u: usize, v: usize| -> f64 {
                    let cell_of = |i: usize| match guards[cells[i]] {
                        Guard::InCell { cell, .. } => cell,
                        _ => unreachable!("cell_guard holds InCell guards only"),
                    };
                    let (bu, bv) = (boxes[cell_of(u)], boxes[cell_of(v)]);
                    bv[2 * axis + 1] - bu[2 * axis]
                };
                if let Some(violation) = shortest_violation(n, edges, eps, room) {
                    let mut set = violation.separations;
                    // A chain's ends' cells are part of the reason.
                    if let Some((u, v)) = violation.ends {
                        set.push(cells[u]);
                        set.push(cells[v]);
                    }
                    set.sort_unstable();
                    set.dedup();
                    if !found.contains(&set) {
                        found.push(set);
                    }
                }
            }
        }
    }
    found
}

/// The robots of the longest chain of separations along each axis at each
/// sample where consecutive steps' separations meet (as in
/// [`infeasible_chains`]), for chains of at least three robots and fewer
/// than the team. Where a team proposal fails with no pair in conflict,
/// the reason in the traces of fig1-team with 8 robots was such a chain
/// pinning one robot's position against its own dynamics, and a program
/// over the chain's robots is far smaller than the team's. Longest first,
/// each set once, sorted.
pub fn chain_robot_sets(world: &World, horizon: usize, guards: &[Guard]) -> Vec<Vec<usize>> {
    let n = world.robots.len();
    let mut sets: Vec<Vec<usize>> = vec![];
    if n < 4 {
        return sets;
    }
    for t in 1..=horizon {
        for axis in 0..2 {
            let edges = separation_edges(guards, t, axis);
            if edges.len() < 2 {
                continue;
            }
            let out = out_edges(n, &edges);
            let Ok(order) = topological_order(n, &edges, &out) else {
                continue;
            };
            // longest[v]: the most robots on a chain ending at v; parent[v]
            // the robot before v on it.
            let mut longest = vec![1usize; n];
            let mut parent: Vec<Option<usize>> = vec![None; n];
            for &x in &order {
                for &e in &out[x] {
                    let to = edges[e].1;
                    if longest[x] + 1 > longest[to] {
                        longest[to] = longest[x] + 1;
                        parent[to] = Some(x);
                    }
                }
            }
            let Some(end) = (0..n).max_by_key(|&v| (longest[v], std::cmp::Reverse(v))) else {
                continue;
            };
            if longest[end] < 3 || longest[end] == n {
                continue;
            }
            let mut set = vec![end];
            let mut y = end;
            while let Some(p) = parent[y] {
                set.push(p);
                y = p;
            }
            set.sort_unstable();
            if !sets.contains(&set) {
                sets.push(set);
            }
        }
    }
    sets.sort_by_key(|s| std::cmp::Reverse(s.len()));
    sets
}

/// The separations of steps t and t+1 along `axis` (they meet at the
/// samples t·d and t·d+1), each as (behind, ahead, guard index).
fn separation_edges(guards: &[Guard], t: usize, axis: usize) -> Vec<(usize, usize, usize)> {
    guards
        .iter()
        .enumerate()
        .filter_map(|(g, guard)| match *guard {
            Guard::Separation {
                a,
                b,
                t: s,
                axis: x,
                positive,
            } if (s == t || s == t + 1) && x == axis => {
                Some(if positive { (b, a, g) } else { (a, b, g) })
            }
            _ => None,
        })
        .collect()
}

/// Per robot, the indices of the edges that leave it.
fn out_edges(n: usize, edges: &[(usize, usize, usize)]) -> Vec<Vec<usize>> {
    (0..n)
        .map(|x| (0..edges.len()).filter(|&e| edges[e].0 == x).collect())
        .collect()
}

/// Why the separations along one axis at one sample cannot hold.
struct Violation {
    /// The guards of the separations in the cycle or chain.
    separations: Vec<usize>,
    /// The chain's first and last robot; `None` for a cycle.
    ends: Option<(usize, usize)>,
}

/// A cycle of separations, or else the chain u → … → v of fewest
/// separations among those whose longest chain from u to v needs more room
/// than the cells give: (separations) · ε > room(u, v). Edges are
/// (behind, ahead, guard); `None` when the constraints fit.
fn shortest_violation(
    n: usize,
    edges: &[(usize, usize, usize)],
    eps: f64,
    room: impl Fn(usize, usize) -> f64,
) -> Option<Violation> {
    let out = out_edges(n, edges);
    let order = match topological_order(n, edges, &out) {
        Ok(order) => order,
        Err(cycle) => {
            return Some(Violation {
                separations: cycle.iter().map(|&e| edges[e].2).collect(),
                ends: None,
            })
        }
    };
    let mut best: Option<(usize, usize, usize, Vec<Option<usize>>)> = None;
    for u in 0..n {
        // longest[v]: the most separations on a chain from u to v; parent[v]
        // the last edge of such a chain.
        let mut longest: Vec<Option<usize>> = vec![None; n];
        let mut parent: Vec<Option<usize>> = vec![None; n];
        longest[u] = Some(0);
        for &x in &order {
            let Some(k) = longest[x] else { continue };
            for &e in &out[x] {
                let to = edges[e].1;
                if longest[to].is_none_or(|m| m < k + 1) {
                    longest[to] = Some(k + 1);
                    parent[to] = Some(e);
                }
            }
        }
        for (v, k) in longest.iter().enumerate() {
            let Some(k) = k.filter(|&k| k > 0) else {
                continue;
            };
            let violated = k as f64 * eps > room(u, v) + CHAIN_TOLERANCE;
            if violated && best.as_ref().is_none_or(|b| k < b.2) {
                best = Some((u, v, k, parent.clone()));
            }
        }
    }
    let (u, v, _, parent) = best?;
    let mut separations = vec![];
    let mut y = v;
    while y != u {
        // Every robot on a chain from u but u itself has a parent edge.
        let e = parent[y].expect("a robot reached from u has a parent edge");
        separations.push(edges[e].2);
        y = edges[e].0;
    }
    Some(Violation {
        separations,
        ends: Some((u, v)),
    })
}

/// The robots in an order where every edge goes forward, or the edges of a
/// cycle (depth-first search).
fn topological_order(
    n: usize,
    edges: &[(usize, usize, usize)],
    out: &[Vec<usize>],
) -> Result<Vec<usize>, Vec<usize>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    let mut mark = vec![Mark::New; n];
    let mut order = Vec::with_capacity(n);
    // The edge by which each open robot was entered, to read a cycle back.
    let mut entered: Vec<Option<usize>> = vec![None; n];
    for root in 0..n {
        if mark[root] != Mark::New {
            continue;
        }
        // Stack of (robot, next out-edge position).
        let mut stack = vec![(root, 0usize)];
        mark[root] = Mark::Open;
        while let Some(&mut (x, ref mut next)) = stack.last_mut() {
            if *next < out[x].len() {
                let e = out[x][*next];
                *next += 1;
                let to = edges[e].1;
                match mark[to] {
                    Mark::New => {
                        mark[to] = Mark::Open;
                        entered[to] = Some(e);
                        stack.push((to, 0));
                    }
                    Mark::Open => {
                        // A cycle: e back to `to`, then the entering edges
                        // from x back to `to`.
                        let mut cycle = vec![e];
                        let mut y = x;
                        while y != to {
                            let f = entered[y].expect("an open robot below the root was entered");
                            cycle.push(f);
                            y = edges[f].0;
                        }
                        return Err(cycle);
                    }
                    Mark::Done => {}
                }
            } else {
                mark[x] = Mark::Done;
                order.push(x);
                stack.pop();
            }
        }
    }
    order.reverse();
    Ok(order)
}
