//! The convex cell decomposition of the free space (the paper's W̄, §II-B)
//! and its adjacency relation Adj.
//!
//! [`decompose`] partitions the workspace minus the obstacle interiors into
//! convex cells, each entirely inside or entirely outside every region, so
//! that a cell's labels are a property of the cell and "robot in cell j" is a
//! convex constraint. The method is exact and simple rather than minimal:
//!
//! 1. start from the workspace rectangle;
//! 2. for each obstacle, cut every cell it straddles into the part inside
//!    and convex pieces outside (clipping successively by the obstacle's edge
//!    lines), and drop the parts inside;
//! 3. the same for each region, keeping every piece;
//! 4. label each cell with the regions containing its centroid;
//! 5. greedily merge adjacent cells with the same labels whose union is
//!    convex, largest union first, until no merge applies.
//!
//! For axis-aligned boxes every step keeps rectangles, so box worlds get a
//! rectangular decomposition.
//!
//! Each cell's planning polygon ([`Cell::inner`]) then keeps the margin
//! from the free space's edge and from cells with other labels, and, by
//! the boundary rule ([`super::boundary`]), at least [`LABEL_GAP`] from
//! every region the cell is not in.

use super::bins::{overlap, Bins};
use super::boundary::{closer_than, keep_clear, LABEL_GAP};
use super::geometry::{HalfPlane, Polygon, SLIVER_AREA};
use super::{Cell, CellHull};
use std::collections::{BTreeSet, HashMap, HashSet};
use std::time::Instant;

/// Shared boundaries shorter than this (m) do not make cells adjacent.
pub const MIN_SHARED_EDGE: f64 = 1e-9;

/// Cells a [`CellHull`] may cover at most: a hull is a few adjacent cells,
/// and one that grows past this (in open space among many small regions it
/// can grow to the whole workspace) is dropped, so that finding the hulls
/// costs time in proportion to the number of cells.
pub const MAX_HULL_MEMBERS: usize = 64;

/// A cell with more neighbours than this grows no hulls from pairs of
/// them: their number grows with the square of its degree (a long strip
/// of free space among many small regions borders hundreds of cells).
/// Fewer hulls relax fewer steps; the search stays complete.
pub const MAX_PAIRED_NEIGHBOURS: usize = 12;

/// Seconds each stage of [`decompose`] took, for measuring large worlds
/// (`examples/many_regions.rs`).
#[derive(Debug, Clone, Default)]
pub struct StageTimes {
    /// The stages in the order they ran, with their seconds.
    pub stages: Vec<(&'static str, f64)>,
}

impl StageTimes {
    fn lap(&mut self, name: &'static str, since: &mut Instant) {
        self.stages.push((name, since.elapsed().as_secs_f64()));
        *since = Instant::now();
    }
}

/// Decomposes `workspace` minus `obstacles` into labelled convex cells (see
/// the module documentation), with Adj and the margin-shrunk half-planes
/// [`Cell::inner`] (edges moved inwards by `margin` unless entirely shared
/// with cells of the same labels, and the cuts of [`keep_clear`]).
///
/// Cells are returned in a deterministic order (by the lower left corner of
/// their bounding box, bottom to top, then left to right) with `id` equal to
/// their index.
pub fn decompose(
    workspace: [f64; 4],
    obstacles: &[Polygon],
    regions: &[Polygon],
    margin: f64,
) -> Vec<Cell> {
    decompose_timed(workspace, obstacles, regions, margin).0
}

/// [`decompose`], with the seconds of each stage.
pub fn decompose_timed(
    workspace: [f64; 4],
    obstacles: &[Polygon],
    regions: &[Polygon],
    margin: f64,
) -> (Vec<Cell>, StageTimes) {
    let mut times = StageTimes::default();
    let mut lap = Instant::now();
    let mut pieces = vec![Polygon::from_box(workspace)];
    for obstacle in obstacles {
        let b = obstacle.bbox();
        pieces = pieces
            .into_iter()
            .flat_map(|c| split(c, obstacle))
            .filter(|c| !overlap(c.bbox(), b) || !obstacle.interior_contains(c.centroid(), 0.0))
            .collect();
    }
    times.lap("obstacles", &mut lap);
    for region in regions {
        pieces = pieces.into_iter().flat_map(|c| split(c, region)).collect();
    }
    times.lap("regions", &mut lap);
    let region_boxes: Vec<[f64; 4]> = regions.iter().map(Polygon::bbox).collect();
    let mut region_bins = Bins::new(workspace, regions.len());
    for (k, b) in region_boxes.iter().enumerate() {
        region_bins.insert(k, *b);
    }
    let mut cells: Vec<(Polygon, Vec<usize>)> = pieces
        .into_iter()
        .map(|p| {
            let labels = labels_of(&p, regions, &region_bins);
            (p, labels)
        })
        .collect();
    times.lap("labels", &mut lap);
    merge(&mut cells, workspace);
    times.lap("merge", &mut lap);
    for cell in &mut cells {
        cell.0 = std::mem::replace(
            &mut cell.0,
            Polygon {
                vertices: Vec::new(),
            },
        )
        .normalized();
    }
    cells.sort_by(|(a, _), (b, _)| {
        let (ba, bb) = (a.bbox(), b.bbox());
        let key = |x: f64| (x * 1e9).round();
        key(ba[2])
            .total_cmp(&key(bb[2]))
            .then(key(ba[0]).total_cmp(&key(bb[0])))
            .then(ba[3].total_cmp(&bb[3]))
            .then(ba[1].total_cmp(&bb[1]))
    });
    let n = cells.len();
    let boxes: Vec<[f64; 4]> = cells.iter().map(|c| c.0.bbox()).collect();
    let mut bins = Bins::new(workspace, n);
    for (i, b) in boxes.iter().enumerate() {
        bins.insert(i, *b);
    }
    let mut neighbours: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    for i in 0..n {
        for j in bins.near(boxes[i]) {
            if j > i && cells[i].0.shared_boundary_length(&cells[j].0) > MIN_SHARED_EDGE {
                neighbours[i].push(j);
                neighbours[j].push(i);
            }
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
    }
    times.lap("adjacency", &mut lap);
    let cells = (0..n)
        .map(|i| {
            let (polygon, labels) = &cells[i];
            let mut inner = inner_halfplanes(i, &cells, &neighbours[i], margin);
            for (r, region) in regions.iter().enumerate() {
                if !labels.contains(&r) {
                    keep_clear(polygon, &mut inner, region, margin.max(LABEL_GAP));
                }
            }
            if margin > 0.0 {
                for obstacle in obstacles {
                    keep_clear(polygon, &mut inner, obstacle, margin);
                }
            }
            Cell {
                id: i,
                polygon: polygon.clone(),
                labels: labels.clone(),
                neighbours: neighbours[i].clone(),
                inner,
            }
        })
        .collect();
    times.lap("margins", &mut lap);
    (cells, times)
}

/// The world's [`CellHull`]s, distinct by members, grown from every cell
/// with all its neighbours, with each one of them and (up to
/// [`MAX_PAIRED_NEIGHBOURS`] of them) with each two.
pub fn hulls(
    cells: &[Cell],
    obstacles: &[Polygon],
    regions: &[Polygon],
    margin: f64,
) -> Vec<CellHull> {
    let planning: Vec<Option<Polygon>> = cells
        .iter()
        .map(|c| c.inner.iter().try_fold(c.polygon.clone(), |p, h| p.clip(h)))
        .collect();
    let workspace = cells.iter().map(|c| c.polygon.bbox()).fold(
        [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ],
        |a, b| {
            [
                a[0].min(b[0]),
                a[1].max(b[1]),
                a[2].min(b[2]),
                a[3].max(b[3]),
            ]
        },
    );
    let mut bins = Bins::new(workspace, cells.len());
    for c in cells {
        bins.insert(c.id, c.polygon.bbox());
    }
    let mut found: Vec<CellHull> = vec![];
    let mut seen: HashSet<Vec<usize>> = HashSet::new();
    for cell in cells {
        let others: Vec<usize> = cell
            .neighbours
            .iter()
            .copied()
            .filter(|&n| n != cell.id)
            .collect();
        let mut seeds: Vec<Vec<usize>> = vec![cell.neighbours.clone()];
        for (k, &a) in others.iter().enumerate() {
            seeds.push(vec![cell.id, a]);
            if others.len() > MAX_PAIRED_NEIGHBOURS {
                continue;
            }
            for &b in &others[k + 1..] {
                seeds.push(vec![cell.id, a, b]);
            }
        }
        for seed in seeds {
            if let Some(hull) =
                grown_hull(seed, cells, &bins, &planning, obstacles, regions, margin)
            {
                if seen.insert(hull.members.clone()) {
                    found.push(hull);
                }
            }
        }
    }
    found
}

/// The hull grown from the cells `seed` (see [`CellHull`]): the convex
/// hull of their planning polygons, every cell it overlaps added, until no
/// cell is added; `None` past [`MAX_HULL_MEMBERS`] cells, and unless the
/// members cover it (so that it lies in free space), it keeps the margin
/// from every obstacle (a hull can cut closer to an obstacle's corner than
/// its members do) and, as a cell's planning polygon does, half of
/// max(margin, [`LABEL_GAP`]) from every region none of its members is in
/// (so that a position in it is in no region the relaxation took for absent).
fn grown_hull(
    seed: Vec<usize>,
    cells: &[Cell],
    bins: &Bins,
    planning: &[Option<Polygon>],
    obstacles: &[Polygon],
    regions: &[Polygon],
    margin: f64,
) -> Option<CellHull> {
    let mut members = seed;
    members.sort_unstable();
    members.dedup();
    if members.len() < 2 {
        return None;
    }
    let hull = loop {
        let mut points = vec![];
        for &j in &members {
            points.extend_from_slice(&planning[j].as_ref()?.vertices);
        }
        let hull = Polygon::convex_hull(&points)?;
        let added: Vec<usize> = bins
            .near(hull.bbox())
            .into_iter()
            .filter(|j| members.binary_search(j).is_err())
            .filter(|&j| cells[j].polygon.overlap_area(&hull) > SLIVER_AREA.max(1e-9 * hull.area()))
            .collect();
        if added.is_empty() {
            break hull;
        }
        members.extend(added);
        if members.len() > MAX_HULL_MEMBERS {
            return None;
        }
        members.sort_unstable();
    };
    let covered: f64 = members
        .iter()
        .map(|&j| cells[j].polygon.overlap_area(&hull))
        .sum();
    if covered < hull.area() * (1.0 - 1e-9) {
        return None;
    }
    // The ∞-norm distance is at most the Euclidean one, so this is safe.
    if obstacles
        .iter()
        .any(|o| hull.distance_inf(o) < margin * (1.0 - 1e-9))
    {
        return None;
    }
    let clearance = margin.max(LABEL_GAP) / 2.0;
    let near = |r: usize| {
        !members.iter().any(|&j| cells[j].labels.contains(&r))
            && closer_than(&hull, &regions[r], clearance)
    };
    if (0..regions.len()).any(near) {
        return None;
    }
    Some(CellHull {
        members,
        inner: hull.halfplanes(),
    })
}

/// The indices of the regions containing `cell` (tested at its centroid,
/// which is strictly inside the cell).
fn labels_of(cell: &Polygon, regions: &[Polygon], bins: &Bins) -> Vec<usize> {
    let c = cell.centroid();
    bins.near([c[0], c[0], c[1], c[1]])
        .into_iter()
        .filter(|&r| regions[r].interior_contains(c, 0.0))
        .collect()
}

/// Splits `cell` into pieces each inside or outside `area`: the cell itself
/// when it does not straddle the area, otherwise the convex pieces of
/// `cell − area` followed by `cell ∩ area`.
fn split(cell: Polygon, area: &Polygon) -> Vec<Polygon> {
    // Boxes without a common interior: no intersection with area.
    if !overlap(cell.bbox(), area.bbox()) {
        return vec![cell];
    }
    if cell.vertices.iter().all(|&v| area.contains(v, 1e-12)) {
        return vec![cell];
    }
    match cell.intersection(area) {
        None => vec![cell],
        Some(_) => {
            let mut pieces = Vec::new();
            let mut rest = cell;
            for h in area.halfplanes() {
                if let Some(outside) = rest.clip(&h.flipped()) {
                    pieces.push(outside);
                }
                match rest.clip(&h) {
                    Some(r) => rest = r,
                    // Only rounding can empty it, since the intersection has area.
                    None => return pieces,
                }
            }
            pieces.push(rest);
            pieces
        }
    }
}

/// Greedy merging: repeatedly joins the adjacent pair with equal labels and
/// a convex union of the largest total area (ties: the pair first in the
/// list, which changes as merged cells leave it by `swap_remove`).
///
/// Only pairs near each other ([`Bins`]) can have a convex union, and a
/// merge changes only the pairs of the cells it touches, so the candidate
/// pairs are kept in an ordered set and updated around each merge: the
/// result is the same as testing every pair before every merge.
fn merge(cells: &mut Vec<(Polygon, Vec<usize>)>, workspace: [f64; 4]) {
    let mut m = Merger::new(std::mem::take(cells), workspace);
    while let Some(key) = m.queue.pop_first() {
        let (a, b) = (m.order[key.i], m.order[key.j]);
        m.forget(a);
        m.forget(b);
        let (pa, pb) = (m.polygon(a).clone(), m.polygon(b).clone());
        let Some(union) = convex_union(&pa, &pb) else {
            unreachable!("a queued pair has a convex union")
        };
        m.bins.remove(a, pa.bbox());
        m.bins.remove(b, pb.bbox());
        m.bins.insert(a, union.bbox());
        if let Some(c) = m.cells[a].as_mut() {
            c.0 = union;
        }
        m.cells[b] = None;
        let last = m.order.len() - 1;
        m.order.swap_remove(key.j);
        if key.j != last {
            let moved = m.order[key.j];
            m.index_of[moved] = key.j;
            m.rekey(moved);
        }
        m.pair_with_near(a);
    }
    *cells = m
        .order
        .iter()
        .map(|&id| {
            m.cells[id]
                .take()
                .unwrap_or_else(|| unreachable!("listed cells are present"))
        })
        .collect();
}

/// A candidate merge: the pair at list positions `i < j`, ordered by the
/// largest total area first, then by position, as the pairwise scan met them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MergeKey {
    area: f64,
    i: usize,
    j: usize,
}

impl Eq for MergeKey {}

impl Ord for MergeKey {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other
            .area
            .total_cmp(&self.area)
            .then(self.i.cmp(&other.i))
            .then(self.j.cmp(&other.j))
    }
}

impl PartialOrd for MergeKey {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// The state of [`merge`]: cells by a stable id, the list order the
/// pairwise greedy would have (`order`, positions by `index_of`), and the
/// candidate pairs by id with their keys.
struct Merger {
    cells: Vec<Option<(Polygon, Vec<usize>)>>,
    order: Vec<usize>,
    index_of: Vec<usize>,
    bins: Bins,
    queue: BTreeSet<MergeKey>,
    /// The key of each candidate pair of ids (smaller id first).
    keys: HashMap<(usize, usize), MergeKey>,
    /// The ids each id is in a candidate pair with.
    partners: Vec<HashSet<usize>>,
}

impl Merger {
    fn new(cells: Vec<(Polygon, Vec<usize>)>, workspace: [f64; 4]) -> Merger {
        let n = cells.len();
        let mut bins = Bins::new(workspace, n);
        for (id, c) in cells.iter().enumerate() {
            bins.insert(id, c.0.bbox());
        }
        let mut m = Merger {
            cells: cells.into_iter().map(Some).collect(),
            order: (0..n).collect(),
            index_of: (0..n).collect(),
            bins,
            queue: BTreeSet::new(),
            keys: HashMap::new(),
            partners: vec![HashSet::new(); n],
        };
        for id in 0..n {
            m.pair_with_near(id);
        }
        m
    }

    fn polygon(&self, id: usize) -> &Polygon {
        match &self.cells[id] {
            Some(c) => &c.0,
            None => unreachable!("only present cells are asked for"),
        }
    }

    /// Queues every pair of `id` with a present cell near it that has its
    /// labels and a convex union.
    fn pair_with_near(&mut self, id: usize) {
        let Some((p, labels)) = &self.cells[id] else {
            return;
        };
        let found: Vec<usize> = self
            .bins
            .near(p.bbox())
            .into_iter()
            .filter(|&other| {
                other != id && !self.keys.contains_key(&(id.min(other), id.max(other)))
            })
            .filter(|&other| {
                self.cells[other]
                    .as_ref()
                    .is_some_and(|(q, l)| l == labels && convex_union(p, q).is_some())
            })
            .collect();
        for other in found {
            self.add(id, other);
        }
    }

    fn key_of(&self, a: usize, b: usize) -> MergeKey {
        let (ia, ib) = (self.index_of[a], self.index_of[b]);
        let (first, second) = if ia < ib { (a, b) } else { (b, a) };
        MergeKey {
            area: self.polygon(first).area() + self.polygon(second).area(),
            i: ia.min(ib),
            j: ia.max(ib),
        }
    }

    fn add(&mut self, a: usize, b: usize) {
        let key = self.key_of(a, b);
        self.queue.insert(key);
        self.keys.insert((a.min(b), a.max(b)), key);
        self.partners[a].insert(b);
        self.partners[b].insert(a);
    }

    /// Drops every candidate pair of `id`.
    fn forget(&mut self, id: usize) {
        for other in std::mem::take(&mut self.partners[id]) {
            if let Some(key) = self.keys.remove(&(id.min(other), id.max(other))) {
                self.queue.remove(&key);
            }
            self.partners[other].remove(&id);
        }
    }

    /// Re-keys the pairs of `id`, whose list position changed.
    fn rekey(&mut self, id: usize) {
        let partners: Vec<usize> = self.partners[id].iter().copied().collect();
        for other in partners {
            let pair = (id.min(other), id.max(other));
            if let Some(key) = self.keys.remove(&pair) {
                self.queue.remove(&key);
            }
            let key = self.key_of(id, other);
            self.queue.insert(key);
            self.keys.insert(pair, key);
        }
    }
}

/// The union of two interior-disjoint convex polygons when they share an
/// edge and the union is convex (the hull's area equals the sum of areas).
pub fn convex_union(a: &Polygon, b: &Polygon) -> Option<Polygon> {
    if a.shared_boundary_length(b) <= MIN_SHARED_EDGE {
        return None;
    }
    let points: Vec<[f64; 2]> = a.vertices.iter().chain(&b.vertices).copied().collect();
    let hull = Polygon::convex_hull(&points)?;
    let sum = a.area() + b.area();
    ((hull.area() - sum).abs() <= 1e-9 * sum.max(SLIVER_AREA)).then_some(hull)
}

/// The cell's half-planes, each edge moved inwards by `margin` unless the
/// edge is entirely shared with cells of the same labels.
fn inner_halfplanes(
    i: usize,
    cells: &[(Polygon, Vec<usize>)],
    neighbours: &[usize],
    margin: f64,
) -> Vec<HalfPlane> {
    let (polygon, labels) = &cells[i];
    (0..polygon.vertices.len())
        .filter_map(|k| {
            let (a, b) = polygon.edge(k);
            let h = HalfPlane::left_of(a, b)?;
            let length = (b[0] - a[0]).hypot(b[1] - a[1]);
            let shared: f64 = neighbours
                .iter()
                .filter(|&&j| j != i && cells[j].1 == *labels)
                .map(|&j| cells[j].0.shared_length_with_segment(a, b))
                .sum();
            Some(if shared >= length - MIN_SHARED_EDGE {
                h
            } else {
                h.shrunk(margin)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The greedy merge tested pairwise, every pair before every merge: the
    /// reference [`merge`] must agree with.
    fn merge_pairwise(cells: &mut Vec<(Polygon, Vec<usize>)>) {
        loop {
            let mut best: Option<(f64, usize, usize, Polygon)> = None;
            for i in 0..cells.len() {
                for j in i + 1..cells.len() {
                    if cells[i].1 != cells[j].1 {
                        continue;
                    }
                    let sum = cells[i].0.area() + cells[j].0.area();
                    if best.as_ref().is_some_and(|b| b.0 >= sum) {
                        continue;
                    }
                    if let Some(union) = convex_union(&cells[i].0, &cells[j].0) {
                        best = Some((sum, i, j, union));
                    }
                }
            }
            let Some((_, i, j, union)) = best else {
                return;
            };
            cells[i].0 = union;
            cells.swap_remove(j);
        }
    }

    use proptest::prelude::*;

    /// The labelled pieces [`decompose`] merges, for random boxes.
    fn pieces(
        ws: [f64; 4],
        obstacles: &[Polygon],
        regions: &[Polygon],
    ) -> Vec<(Polygon, Vec<usize>)> {
        let mut pieces = vec![Polygon::from_box(ws)];
        for o in obstacles {
            pieces = pieces
                .into_iter()
                .flat_map(|c| split(c, o))
                .filter(|c| !o.interior_contains(c.centroid(), 0.0))
                .collect();
        }
        for r in regions {
            pieces = pieces.into_iter().flat_map(|c| split(c, r)).collect();
        }
        let mut bins = Bins::new(ws, regions.len());
        for (k, r) in regions.iter().enumerate() {
            bins.insert(k, r.bbox());
        }
        pieces
            .into_iter()
            .map(|p| {
                let labels = labels_of(&p, regions, &bins);
                (p, labels)
            })
            .collect()
    }

    fn boxes(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<Polygon>> {
        // Corners on a 0.5 m grid of [0, 6] × [0, 4]: many equal areas, so ties decide.
        prop::collection::vec((0..12u8, 1..5u8, 0..8u8, 1..5u8), n).prop_map(|v| {
            v.into_iter()
                .map(|(x, w, y, h)| {
                    let (x, y) = (f64::from(x) * 0.5, f64::from(y) * 0.5);
                    let (w, h) = (f64::from(w) * 0.5, f64::from(h) * 0.5);
                    Polygon::from_box([x, (x + w).min(6.0), y, (y + h).min(4.0)])
                })
                .filter(|p| p.area() > 0.0)
                .collect()
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// The indexed merge makes the same cells, in the same order, as
        /// testing every pair before every merge.
        #[test]
        fn indexed_merge_is_the_pairwise_greedy(obstacles in boxes(0..3), regions in boxes(0..6)) {
            let ws = [0.0, 6.0, 0.0, 4.0];
            let mut fast = pieces(ws, &obstacles, &regions);
            let mut slow = fast.clone();
            merge(&mut fast, ws);
            merge_pairwise(&mut slow);
            prop_assert_eq!(fast, slow);
        }
    }

    #[test]
    fn square_hole_gives_a_ring_of_four() {
        let ws = [0.0, 3.0, 0.0, 3.0];
        let hole = Polygon::from_box([1.0, 2.0, 1.0, 2.0]);
        let cells = decompose(ws, &[hole], &[], 0.1);
        assert_eq!(cells.len(), 4);
        let area: f64 = cells.iter().map(|c| c.polygon.area()).sum();
        assert!((area - 8.0).abs() < 1e-12);
        for c in &cells {
            assert!(c.polygon.is_axis_aligned_rectangle());
            // Each ring piece touches two others along an edge.
            assert_eq!(c.neighbours.len(), 3, "{:?}", c.neighbours);
            assert!(c.labels.is_empty());
        }
    }

    #[test]
    fn region_splits_and_labels() {
        let ws = [0.0, 4.0, 0.0, 2.0];
        let region = Polygon::from_box([3.0, 4.0, 0.0, 2.0]);
        let cells = decompose(ws, &[], std::slice::from_ref(&region), 0.1);
        assert_eq!(cells.len(), 2);
        assert_eq!(cells[0].polygon, Polygon::from_box([0.0, 3.0, 0.0, 2.0]));
        assert_eq!(cells[0].labels, Vec::<usize>::new());
        assert_eq!(cells[1].polygon, region);
        assert_eq!(cells[1].labels, vec![0]);
        assert_eq!(cells[0].neighbours, vec![0, 1]);
        // Every edge borders the workspace edge or the other label: all shrink.
        let offsets: Vec<f64> = cells[1].inner.iter().map(|h| h.offset).collect();
        assert_eq!(offsets, vec![-0.1, 3.9, 1.9, -3.1]);
    }

    #[test]
    fn same_label_edges_are_not_shrunk() {
        // An obstacle notch makes the free space an L: two cells, same labels,
        // whose union is not convex; their common edge keeps its position.
        let ws = [0.0, 2.0, 0.0, 2.0];
        let notch = Polygon::from_box([1.0, 2.0, 1.0, 2.0]);
        let cells = decompose(ws, &[notch], &[], 0.25);
        assert_eq!(cells.len(), 2);
        let shared: Vec<usize> = cells
            .iter()
            .map(|c| {
                let plain = c.polygon.halfplanes();
                c.inner
                    .iter()
                    .zip(&plain)
                    .filter(|(h, p)| h.offset == p.offset)
                    .count()
            })
            .collect();
        // The L is cut either way; the cut edge is entirely shared by one
        // cell (the smaller one), only partly by the other.
        assert_eq!(shared.iter().sum::<usize>(), 1, "{cells:?}");
    }

    #[test]
    fn triangle_obstacle() {
        let ws = [0.0, 2.0, 0.0, 2.0];
        let tri = Polygon::convex(&[[0.5, 0.0], [1.5, 0.0], [1.0, 1.0]]).expect("a triangle");
        let cells = decompose(ws, &[tri], &[], 0.0);
        let area: f64 = cells.iter().map(|c| c.polygon.area()).sum();
        assert!((area - 3.5).abs() < 1e-12, "{area}");
        assert!(cells.len() <= 3, "{cells:?}");
    }
    /// Fig. 1's layout: the goal's neighbours fill the box right of o2 and
    /// above o3, so the goal's hull is that box less the margin; the cell
    /// above o1 is in no hull (any with a neighbour would cut o1), and the
    /// two cells right of o1 make one.
    #[test]
    fn hulls_of_the_fig1_layout() {
        let ws = [0.0, 6.0, 0.0, 3.0];
        let obstacles = [
            Polygon::from_box([1.0, 2.0, 0.0, 2.4]),
            Polygon::from_box([3.0, 4.0, 0.6, 3.0]),
            Polygon::from_box([4.8, 6.0, 0.0, 1.2]),
        ];
        let regions = [
            Polygon::from_box([0.0, 1.0, 2.0, 3.0]),
            Polygon::from_box([2.0, 3.0, 0.0, 1.0]),
            Polygon::from_box([4.0, 5.0, 2.0, 3.0]),
            Polygon::from_box([5.0, 6.0, 1.5, 2.5]),
        ];
        let m = 0.05;
        let cells = decompose(ws, &obstacles, &regions, m);
        let found = hulls(&cells, &obstacles, &regions, m);
        let goal = cells.iter().position(|c| c.labels == vec![3]).unwrap();
        let around_goal: Vec<usize> = cells[goal].neighbours.clone();
        let hull = found
            .iter()
            .find(|h| around_goal.iter().all(|n| h.members.contains(n)))
            .expect("the goal and its neighbours have a hull");
        let p = hull
            .inner
            .iter()
            .try_fold(Polygon::from_box(ws), |p, h| p.clip(h))
            .unwrap();
        let b = p.bbox();
        for (got, want) in b.iter().zip([4.0 + m, 6.0 - m, 1.2 + m, 3.0 - m]) {
            assert!((got - want).abs() < 1e-9, "{b:?}");
        }
        assert!((p.area() - (2.0 - 2.0 * m) * (1.8 - 2.0 * m)).abs() < 1e-9);
        let above_o1 = cells
            .iter()
            .position(|c| c.polygon.bbox() == [1.0, 2.0, 2.4, 3.0])
            .unwrap();
        assert!(
            found.iter().all(|h| !h.members.contains(&above_o1)),
            "every hull with the cell above o1 would cut o1"
        );
        // The cell right of o1 and the one below it make a box.
        let right = cells
            .iter()
            .position(|c| c.polygon.bbox() == [2.0, 3.0, 1.0, 3.0]);
        let below = cells
            .iter()
            .position(|c| c.polygon.bbox() == [2.0, 3.0, 0.0, 1.0]);
        let pair: Vec<usize> = vec![below.unwrap(), right.unwrap()];
        assert!(found.iter().any(|h| h.members == pair));
    }
}
