//! Symmetries of a world's convex programs: reflections and quarter turns
//! of the plane about the workspace's centre that map the workspace, every
//! cell (its polygon and its planning half-planes) and every robot's
//! dynamics and bounds onto themselves.
//!
//! A program proven infeasible from a free start (a shift-invariant
//! pattern, a lasso's end after the run-in, a chain the cells' geometry
//! rules out) stays infeasible under such a map: the map takes its feasible
//! points one to one onto those of the image program (positions move with
//! the plane, velocities and inputs turn with it). So a pattern learnt in
//! one arm of the paper's cross holds in the other three, and the SAT
//! solver need not propose them one by one. Start states are not mapped: a
//! certificate that depends on them has no image. The encoding learns the
//! images of one-robot patterns only: those of pairs cost the search more
//! iterations than they saved.

use crate::search::convex::{self, Guard};
use crate::world::geometry::HalfPlane;
use crate::world::World;
use std::collections::HashMap;

/// One map of the plane `p ↦ R (p − c) + c`, with `R` a signed
/// permutation of the axes and `c` the workspace's centre, under which
/// the world's programs are the same; with what it does to cells and axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Symmetry {
    /// `cells[j]`: the cell that cell j maps onto (a permutation).
    cells: Vec<usize>,
    /// `hulls[h]`: the hull ([`World::hulls`]) that hull h maps onto.
    hulls: Vec<usize>,
    /// `axes[k] = (k', flip)`: the plane's axis k maps onto axis k',
    /// reversed when `flip`.
    axes: [(usize, bool); 2],
    /// The workspace's centre, which the map keeps.
    centre: [f64; 2],
}

/// How far two mapped numbers (coordinates, normals, matrix entries) may
/// differ and still count as equal: rounding of the maps' arithmetic, far
/// below any margin or separation.
const SAME: f64 = 1e-9;

impl Symmetry {
    /// The guard's image: its cells and separation axes mapped; the robots,
    /// steps and loop closure are unchanged.
    pub fn apply(&self, guard: &Guard) -> Guard {
        match *guard {
            Guard::InCell { robot, t, cell } => Guard::InCell {
                robot,
                t,
                cell: self.cells[cell],
            },
            Guard::InHull { robot, t, hull } => Guard::InHull {
                robot,
                t,
                hull: self.hulls[hull],
            },
            Guard::Passage { robot, t, from, to } => Guard::Passage {
                robot,
                t,
                from: self.cells[from],
                to: self.cells[to],
            },
            Guard::Separation {
                a,
                b,
                t,
                axis,
                positive,
            } => {
                let (image, flip) = self.axes[axis];
                Guard::Separation {
                    a,
                    b,
                    t,
                    axis: image,
                    positive: positive != flip,
                }
            }
            Guard::Bound {
                robot,
                t,
                axis,
                upper,
                at,
            } => {
                let (image, flip) = self.axes[axis];
                let d = convex::metres_of(at) - self.centre[axis];
                let value = self.centre[image] + if flip { -d } else { d };
                // The image of a cell's side is the image cell's side, to
                // rounding: the same nanometre unless a bound lies half way
                // between two, and then the image has no literal and is
                // not learnt.
                Guard::Bound {
                    robot,
                    t,
                    axis: image,
                    upper: upper != flip,
                    at: convex::nanometres(value),
                }
            }
            closure @ Guard::LoopClosure { .. } => closure,
        }
    }

    /// The map of a point.
    fn point(&self, centre: [f64; 2], p: [f64; 2]) -> [f64; 2] {
        let mut image = [0.0; 2];
        for (k, &(to, flip)) in self.axes.iter().enumerate() {
            let d = p[k] - centre[k];
            image[to] = centre[to] + if flip { -d } else { d };
        }
        image
    }

    /// The map of a direction (a normal, a velocity).
    fn direction(&self, v: [f64; 2]) -> [f64; 2] {
        let mut image = [0.0; 2];
        for (k, &(to, flip)) in self.axes.iter().enumerate() {
            image[to] = if flip { -v[k] } else { v[k] };
        }
        image
    }
}

/// Every symmetry of the world's programs other than the identity (none
/// when a robot's dynamics are not of the form these maps preserve).
pub fn world_symmetries(world: &World) -> Vec<Symmetry> {
    let [xmin, xmax, ymin, ymax] = world.workspace;
    let centre = [(xmin + xmax) / 2.0, (ymin + ymax) / 2.0];
    let square = ((xmax - xmin) - (ymax - ymin)).abs() <= SAME;
    let mut found = vec![];
    for swap in [false, true] {
        if swap && !square {
            continue;
        }
        for flip_x in [false, true] {
            for flip_y in [false, true] {
                if !swap && !flip_x && !flip_y {
                    continue;
                }
                let axes = if swap {
                    [(1, flip_x), (0, flip_y)]
                } else {
                    [(0, flip_x), (1, flip_y)]
                };
                let mut symmetry = Symmetry {
                    cells: vec![],
                    hulls: vec![],
                    axes,
                    centre,
                };
                if !world
                    .robots
                    .iter()
                    .all(|r| dynamics_preserved(r, &symmetry))
                {
                    continue;
                }
                let Some(cells) = cell_map(world, &symmetry, centre) else {
                    continue;
                };
                symmetry.cells = cells;
                let Some(hulls) = hull_map(world, &symmetry, centre) else {
                    continue;
                };
                symmetry.hulls = hulls;
                found.push(symmetry);
            }
        }
    }
    found
}

/// The cell each cell maps onto, if every cell's polygon and planning
/// half-planes map onto one cell's, one to one.
fn cell_map(world: &World, symmetry: &Symmetry, centre: [f64; 2]) -> Option<Vec<usize>> {
    // Cells by the bucket of their vertices' mean: an image is looked for
    // among the cells of its bucket and the eight around it only, the
    // first by index as a scan of every cell would find it.
    let mut buckets: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (j, other) in world.cells.iter().enumerate() {
        buckets
            .entry(bucket_of(&other.polygon.vertices))
            .or_default()
            .push(j);
    }
    let mut map = Vec::with_capacity(world.cells.len());
    for cell in &world.cells {
        let vertices: Vec<[f64; 2]> = cell
            .polygon
            .vertices
            .iter()
            .map(|&p| symmetry.point(centre, p))
            .collect();
        let (bx, by) = bucket_of(&vertices);
        let mut candidates: Vec<usize> = (-1..=1)
            .flat_map(|dx| (-1..=1).map(move |dy| (bx + dx, by + dy)))
            .filter_map(|b| buckets.get(&b))
            .flatten()
            .copied()
            .collect();
        candidates.sort_unstable();
        let image = candidates.into_iter().find(|&j| {
            let other = &world.cells[j];
            same_set(&vertices, &other.polygon.vertices, |a, b| {
                close(a[0], b[0]) && close(a[1], b[1])
            }) && same_halfplanes(symmetry, centre, &cell.inner, &other.inner)
        })?;
        map.push(image);
    }
    let mut seen = vec![false; map.len()];
    for &m in &map {
        if std::mem::replace(&mut seen[m], true) {
            return None;
        }
    }
    Some(map)
}

/// The hull each hull maps onto: the one of the image cells, with the
/// image half-planes (`symmetry.cells` already set).
fn hull_map(world: &World, symmetry: &Symmetry, centre: [f64; 2]) -> Option<Vec<usize>> {
    // Hulls by their members, in index order: the first match is the one
    // a scan of every hull would find.
    let mut by_members: HashMap<&[usize], Vec<usize>> = HashMap::new();
    for (k, other) in world.hulls.iter().enumerate() {
        by_members.entry(&other.members).or_default().push(k);
    }
    world
        .hulls
        .iter()
        .map(|hull| {
            let mut members: Vec<usize> = hull.members.iter().map(|&c| symmetry.cells[c]).collect();
            members.sort_unstable();
            by_members
                .get(members.as_slice())?
                .iter()
                .copied()
                .find(|&k| same_halfplanes(symmetry, centre, &hull.inner, &world.hulls[k].inner))
        })
        .collect()
}

/// Side in metres of the buckets [`cell_map`] files cells in: far above
/// the tolerance of [`close`] at any workspace size, so a cell whose
/// vertices match an image's lies in its bucket or a neighbouring one.
const BUCKET: f64 = 1e-3;

/// The bucket of the mean of `vertices`.
fn bucket_of(vertices: &[[f64; 2]]) -> (i64, i64) {
    let n = vertices.len().max(1) as f64;
    let (sx, sy) = vertices
        .iter()
        .fold((0.0, 0.0), |(x, y), v| (x + v[0], y + v[1]));
    // Saturating casts: a coordinate beyond i64 is no real workspace.
    (
        (sx / n / BUCKET).floor() as i64,
        (sy / n / BUCKET).floor() as i64,
    )
}

/// Whether the half-planes `from` map onto `to`, as a set.
fn same_halfplanes(
    symmetry: &Symmetry,
    centre: [f64; 2],
    from: &[HalfPlane],
    to: &[HalfPlane],
) -> bool {
    // n·p ≤ o maps onto (R n)·p' ≤ o − n·c + (R n)·c.
    let mapped: Vec<([f64; 2], f64)> = from
        .iter()
        .map(|h| {
            let n = symmetry.direction(h.normal);
            let o = h.offset - dot(h.normal, centre) + dot(n, centre);
            (n, o)
        })
        .collect();
    same_set(
        &mapped,
        &to.iter().map(|h| (h.normal, h.offset)).collect::<Vec<_>>(),
        |a, b| close(a.0[0], b.0[0]) && close(a.0[1], b.0[1]) && close(a.1, b.1),
    )
}

/// Whether the robot's programs are the same under the map: positions at
/// state indices 0 and 1, the state interleaved by axis (x, y, ẋ, ẏ, …)
/// and two inputs, and the dynamics commute with the map on every
/// derivative (`A S = S A`, `S B = B R`); the positions must feed only
/// themselves in A, so that the map's shift by the centre passes through.
/// The bounds are ∞-norm bounds, the same under any signed permutation.
fn dynamics_preserved(robot: &crate::world::Robot, symmetry: &Symmetry) -> bool {
    let (n, m) = (robot.state_dim(), robot.input_dim());
    if robot.position_index != [0, 1] || n % 2 != 0 || m != 2 {
        return false;
    }
    // S and R as (index, sign) per index: where each component goes.
    let image = |i: usize| -> (usize, f64) {
        let (to, flip) = symmetry.axes[i % 2];
        (i - i % 2 + to, if flip { -1.0 } else { 1.0 })
    };
    let (a, b) = (&robot.a, &robot.b);
    // (S A)[image(r), c] = sign(r)·A[r, c] must equal (A S)[image(r), c] =
    // A[image(r), image(c)]·sign(c), i.e. A[image(r), image(c)] =
    // sign(r)·sign(c)·A[r, c]; the same for B with R on the inputs.
    for r in 0..n {
        let (ir, sr) = image(r);
        for c in 0..n {
            let (ic, sc) = image(c);
            if !close(a[(ir, ic)], sr * sc * a[(r, c)]) {
                return false;
            }
        }
        for c in 0..m {
            let (ic, sc) = image(c);
            if !close(b[(ir, ic)], sr * sc * b[(r, c)]) {
                return false;
            }
        }
    }
    (0..2).all(|p| (0..n).all(|r| close(a[(r, p)], if r == p { 1.0 } else { 0.0 })))
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME * a.abs().max(b.abs()).max(1.0)
}

/// Whether every item of `a` matches one of `b` and they are as many
/// (the items of a cell are distinct, so this is set equality).
fn same_set<T>(a: &[T], b: &[T], same: impl Fn(&T, &T) -> bool) -> bool {
    a.len() == b.len() && a.iter().all(|x| b.iter().any(|y| same(x, y)))
}
