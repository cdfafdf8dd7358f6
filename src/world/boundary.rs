//! The boundary rule: which areas a position on an area's edge is in, and
//! how the planning polygons keep every planned position where that rule
//! and the cell labels agree.
//!
//! **Regions are closed, obstacles are open**: a point on a region's
//! boundary carries the region's label, a point on an obstacle's boundary is
//! not in the obstacle. Both allow [`REGION_TOLERANCE`] for rounding. Why
//! this way round: a cell is a closed polygon that lies in each of its
//! regions and outside every obstacle's interior, so every point of a cell
//! — its boundary too — is in the cell's regions and in no obstacle. A
//! robot may then touch an obstacle or reach its goal's edge, as in the
//! exact problem, and at margin 0 a plan may use the whole of its cells
//! with nothing lost on that side.
//!
//! The one thing a cell cannot say by itself is that a point of it is *not*
//! in a region it borders: a region's boundary is shared with the cells
//! outside it, and "not in the region" is an open condition that a linear
//! program cannot state strictly. So a cell's planning polygon keeps
//! [`LABEL_GAP`] (or the margin, if larger) from every region the cell is
//! not in ([`keep_clear`]), which is a cut only where the margin has not
//! already moved an edge away. Every position a program may choose is then
//! labelled by [`in_region`] exactly as the cell's labels say, and the
//! independent re-check, the simulator's judgement and the encoder all use
//! this one rule. The only plans given up are those that need a position
//! within 1 µm of a region they must stay out of.

use super::geometry::{norm_inf, HalfPlane, Polygon};

/// How far outside a region a point still carries its label, and how deep
/// inside an obstacle a point may lie and still be outside it, in metres:
/// rounding, well above the programs' solution error (about 1e-8 m) so that
/// a position solved onto a cell's boundary keeps the cell's answer.
pub const REGION_TOLERANCE: f64 = 1e-7;

/// The least distance in metres that a cell's planning polygon keeps from
/// every region the cell is not in, at any margin: ten times
/// [`REGION_TOLERANCE`], so that a solved position in the polygon is never
/// within the tolerance of such a region.
pub const LABEL_GAP: f64 = 1e-6;

/// Whether a point at `p` is in the region with polygon `region` (closed:
/// its boundary counts, within [`REGION_TOLERANCE`]).
pub fn in_region(region: &Polygon, p: [f64; 2]) -> bool {
    region.contains(p, REGION_TOLERANCE)
}

/// [`in_region`] given the region's bounding box, for callers that test
/// every physics step and keep the boxes.
pub fn in_region_within(region: &Polygon, p: [f64; 2], bbox: [f64; 4]) -> bool {
    region.contains_within(p, REGION_TOLERANCE, bbox)
}

/// Whether a point at `p` is in the obstacle with polygon `obstacle`
/// (open: only deeper than [`REGION_TOLERANCE`] inside counts).
pub fn in_obstacle(obstacle: &Polygon, p: [f64; 2]) -> bool {
    obstacle.interior_contains(p, REGION_TOLERANCE)
}

/// Adds to `inner` (the planning half-planes of the cell `polygon`) the
/// cut that keeps the planning polygon `clearance` metres from `area`,
/// when it comes closer than half of that (∞-norm): a region the cell is
/// not in, where no edge was moved away from it (a corner or an edge that
/// only touches it, or any edge at margin 0), or an obstacle that touches
/// the cell only at a corner. The cut is the line through the contact
/// along the sum of the directions that separate the two polygons, moved
/// in by `clearance`; a cut parallel to a half-plane already there moves
/// that one instead of adding a row.
pub fn keep_clear(polygon: &Polygon, inner: &mut Vec<HalfPlane>, area: &Polygon, clearance: f64) {
    if !closer_than(polygon, area, clearance / 2.0) {
        return;
    }
    let Some(planning) = inner.iter().try_fold(polygon.clone(), |p, h| p.clip(h)) else {
        return;
    };
    if !closer_than(&planning, area, clearance / 2.0) {
        return;
    }
    let Some(normal) = separating_normal(&planning, area) else {
        // Only polygons whose interiors overlap have none, and a cell
        // overlaps no region it is not in and no obstacle.
        return;
    };
    let nearest = area
        .vertices
        .iter()
        .map(|&v| normal[0] * v[0] + normal[1] * v[1])
        .fold(f64::INFINITY, f64::min);
    let offset = nearest - clearance;
    match inner
        .iter_mut()
        .find(|h| norm_inf([h.normal[0] - normal[0], h.normal[1] - normal[1]]) < 1e-12)
    {
        Some(h) => h.offset = h.offset.min(offset),
        None => inner.push(HalfPlane { normal, offset }),
    }
}

/// Whether the ∞-norm distance between `a` and `b` is below `d` metres;
/// the bounding boxes first, as most pairs of a world are far apart.
pub fn closer_than(a: &Polygon, b: &Polygon, d: f64) -> bool {
    let (p, q) = (a.bbox(), b.bbox());
    let apart = [p[2] - q[3], q[2] - p[3], p[0] - q[1], q[0] - p[1]];
    apart.iter().all(|&gap| gap < d) && a.distance_inf(b) < d
}

/// A unit normal `n` with `n · p ≤ n · q` for every point p of `near` and
/// q of `area`: the sum of every edge normal of either polygon that
/// separates them (a sum of separating directions separates, and for two
/// convex polygons with disjoint interiors one of their edge normals does).
fn separating_normal(near: &Polygon, area: &Polygon) -> Option<[f64; 2]> {
    let extent = |poly: &Polygon, n: [f64; 2], f: fn(f64, f64) -> f64, start: f64| {
        poly.vertices
            .iter()
            .map(|&v| n[0] * v[0] + n[1] * v[1])
            .fold(start, f)
    };
    let outward = near.halfplanes().into_iter().map(|h| h.normal);
    let inward = area
        .halfplanes()
        .into_iter()
        .map(|h| [-h.normal[0], -h.normal[1]]);
    let mut sum = [0.0, 0.0];
    for n in outward.chain(inward) {
        let far = extent(near, n, f64::max, f64::NEG_INFINITY);
        let close = extent(area, n, f64::min, f64::INFINITY);
        if far <= close + 1e-9 {
            sum = [sum[0] + n[0], sum[1] + n[1]];
        }
    }
    HalfPlane::new(sum, 0.0).map(|h| h.normal)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(polygon: &Polygon, inner: &[HalfPlane]) -> Polygon {
        inner
            .iter()
            .try_fold(polygon.clone(), |p, h| p.clip(h))
            .expect("not empty")
    }

    /// A region touching a box cell at one corner only: the cut takes the
    /// corner off along the diagonal, and the polygon keeps the clearance.
    #[test]
    fn a_corner_contact_is_cut_along_the_diagonal() {
        let cell = Polygon::from_box([1.0, 2.0, 0.0, 1.0]);
        let region = Polygon::from_box([0.0, 1.0, 1.0, 2.0]);
        let mut inner = cell.halfplanes();
        keep_clear(&cell, &mut inner, &region, LABEL_GAP);
        assert_eq!(inner.len(), 5);
        let cut = inner[4];
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((cut.normal[0] + s).abs() < 1e-12 && (cut.normal[1] - s).abs() < 1e-12);
        let p = clip(&cell, &inner);
        assert!(p.distance_inf(&region) >= LABEL_GAP / 2.0);
        assert!(!p.vertices.iter().any(|&v| in_region(&region, v)));
        // Only the corner's triangle is gone.
        assert!((cell.area() - p.area()) < 1e-11);
    }

    /// A region along an edge at margin 0: the edge itself moves in by
    /// the gap, no row is added; the far side is left alone.
    #[test]
    fn an_edge_contact_moves_the_edge() {
        let cell = Polygon::from_box([0.0, 1.0, 0.0, 1.0]);
        let region = Polygon::from_box([1.0, 2.0, 0.0, 1.0]);
        let mut inner = cell.halfplanes();
        keep_clear(&cell, &mut inner, &region, LABEL_GAP);
        assert_eq!(inner.len(), 4);
        let b = clip(&cell, &inner).bbox();
        assert_eq!(b, [0.0, 1.0 - LABEL_GAP, 0.0, 1.0]);
    }

    /// Nothing changes where the polygon already keeps half the clearance.
    #[test]
    fn a_far_area_adds_nothing() {
        let cell = Polygon::from_box([0.0, 1.0, 0.0, 1.0]);
        let region = Polygon::from_box([1.0, 2.0, 0.0, 1.0]);
        let mut inner: Vec<HalfPlane> = cell.halfplanes().iter().map(|h| h.shrunk(0.1)).collect();
        let before = inner.clone();
        keep_clear(&cell, &mut inner, &region, 0.1);
        assert_eq!(inner, before);
    }

    /// Boundary points: in the closed region, not in the open obstacle.
    #[test]
    fn regions_are_closed_and_obstacles_open() {
        let square = Polygon::from_box([0.0, 1.0, 0.0, 1.0]);
        for p in [[1.0, 0.5], [0.0, 0.0], [1.0 + REGION_TOLERANCE / 2.0, 0.5]] {
            assert!(in_region(&square, p));
            assert!(!in_obstacle(&square, p));
        }
        assert!(!in_region(&square, [1.0 + LABEL_GAP, 0.5]));
        assert!(in_obstacle(&square, [1.0 - LABEL_GAP, 0.5]));
    }
}
