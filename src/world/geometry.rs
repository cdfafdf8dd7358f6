//! Convex polygons and half-planes: the geometry the world and the planner
//! share.
//!
//! A [`Polygon`] is always convex, counter-clockwise and free of repeated or
//! collinear vertices; user input goes through [`Polygon::convex`], which says
//! precisely what is wrong with a polygon it refuses. The operations here are
//! the few that the cell decomposition ([`super::cells`]) and the later stages
//! need: clipping by a [`HalfPlane`], intersection, convex hull, areas,
//! point tests and the ∞-norm distance between two polygons
//! ([`Polygon::distance_inf`]), which decides which cell pairs need
//! collision constraints.
//!
//! Tolerances are absolute and in metres; world coordinates are expected to
//! be of order 1–100, for which 1e-9 is far below any meaningful length.

use std::fmt;

/// Tolerance for "on the line" in clipping, in metres.
const CLIP_TOL: f64 = 1e-12;
/// Pieces with an area below this (m²) are slivers of rounding and dropped.
pub const SLIVER_AREA: f64 = 1e-12;
/// Sine of the smallest turn that counts as a corner; flatter vertices are dropped.
const COLLINEAR_SIN: f64 = 1e-10;

/// The closed half-plane `normal · p ≤ offset`, with `|normal| = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Outward unit normal.
    pub normal: [f64; 2],
    /// Offset: the signed distance of the boundary line from the origin.
    pub offset: f64,
}

impl HalfPlane {
    /// The half-plane `normal · p ≤ offset` with `normal` rescaled to unit
    /// length (and `offset` with it); `None` for a zero or non-finite normal.
    pub fn new(normal: [f64; 2], offset: f64) -> Option<HalfPlane> {
        let len = normal[0].hypot(normal[1]);
        if !(len.is_finite() && len > 0.0 && offset.is_finite()) {
            return None;
        }
        Some(HalfPlane {
            normal: [normal[0] / len, normal[1] / len],
            offset: offset / len,
        })
    }

    /// The half-plane to the left of the directed line `a → b` (the inside
    /// of a counter-clockwise edge); `None` when `a == b`.
    pub fn left_of(a: [f64; 2], b: [f64; 2]) -> Option<HalfPlane> {
        let d = sub(b, a);
        let mut h = HalfPlane::new([d[1], -d[0]], 0.0)?;
        h.offset = dot(h.normal, a);
        // Snap axis-aligned lines exactly, so that boxes stay exact boxes.
        if h.normal[1] == 0.0 {
            h.offset = a[0] * h.normal[0];
        } else if h.normal[0] == 0.0 {
            h.offset = a[1] * h.normal[1];
        }
        Some(h)
    }

    /// Signed distance of `p` from the boundary line: negative inside.
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        dot(self.normal, p) - self.offset
    }

    /// Whether `p` lies in the closed half-plane, allowing `tol` outside.
    pub fn contains(&self, p: [f64; 2], tol: f64) -> bool {
        self.signed_distance(p) <= tol
    }

    /// The complementary closed half-plane `normal · p ≥ offset`.
    pub fn flipped(&self) -> HalfPlane {
        HalfPlane {
            normal: [-self.normal[0], -self.normal[1]],
            offset: -self.offset,
        }
    }

    /// The same half-plane moved inwards by `d` (outwards for negative `d`).
    pub fn shrunk(&self, d: f64) -> HalfPlane {
        HalfPlane {
            normal: self.normal,
            offset: self.offset - d,
        }
    }
}

/// A convex polygon, vertices counter-clockwise, no repeated vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// Vertices, counter-clockwise.
    pub vertices: Vec<[f64; 2]>,
}

/// Why a list of points is not a convex polygon (see [`Polygon::convex`]).
#[derive(Debug, Clone, PartialEq)]
pub enum PolygonError {
    /// Fewer than three distinct vertices.
    TooFewVertices(usize),
    /// A coordinate is infinite or NaN.
    NotFinite,
    /// All vertices on one line.
    ZeroArea,
    /// The boundary turns the wrong way at this vertex (0-based, as given).
    NotConvex {
        /// Index of the offending vertex in the input list.
        vertex: usize,
        /// The vertex itself.
        point: [f64; 2],
    },
    /// Every turn has the same sense but the boundary winds more than once.
    SelfIntersecting {
        /// How many times the boundary winds around.
        windings: usize,
    },
}

impl fmt::Display for PolygonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PolygonError::TooFewVertices(n) => write!(
                f,
                "has {n} distinct vertices; a polygon needs at least 3, listed in order around its boundary"
            ),
            PolygonError::NotFinite => write!(f, "has a coordinate that is not a finite number; use finite numbers"),
            PolygonError::ZeroArea => write!(
                f,
                "has zero area (its vertices lie on one line); give the corners of a polygon with an inside"
            ),
            PolygonError::NotConvex { vertex, point } => write!(
                f,
                "is not convex: the boundary turns the other way at vertex {vertex} ([{}, {}], counting from 0); \
                 give a convex polygon, listing its vertices in order around it, or split it into convex pieces",
                point[0], point[1]
            ),
            PolygonError::SelfIntersecting { windings } => write!(
                f,
                "is self-intersecting: its boundary winds {windings} times around; list the vertices in order around the boundary, once"
            ),
        }
    }
}

impl std::error::Error for PolygonError {}

impl Polygon {
    /// Checks user input and returns it as a convex counter-clockwise polygon.
    ///
    /// Either orientation is accepted; repeated consecutive vertices and
    /// vertices in the middle of a straight edge are dropped. Refused: fewer
    /// than three distinct vertices, non-finite coordinates, zero area, a
    /// reflex vertex, and a star-shaped boundary that winds more than once.
    pub fn convex(points: &[[f64; 2]]) -> Result<Polygon, PolygonError> {
        if points.iter().flatten().any(|c| !c.is_finite()) {
            return Err(PolygonError::NotFinite);
        }
        // Drop repeated consecutive vertices, remembering original indices.
        let scale = points.iter().flatten().fold(1.0f64, |m, c| m.max(c.abs()));
        let same = |a: [f64; 2], b: [f64; 2]| norm_inf(sub(a, b)) <= 1e-12 * scale;
        let mut pts: Vec<(usize, [f64; 2])> = Vec::with_capacity(points.len());
        for (i, &p) in points.iter().enumerate() {
            if pts.last().is_none_or(|&(_, q)| !same(p, q)) {
                pts.push((i, p));
            }
        }
        while pts.len() > 1 && same(pts[0].1, pts[pts.len() - 1].1) {
            pts.pop();
        }
        if pts.len() < 3 {
            return Err(PolygonError::TooFewVertices(pts.len()));
        }
        let area = signed_area(&pts.iter().map(|&(_, p)| p).collect::<Vec<_>>());
        if area.abs() <= 1e-12 * scale * scale {
            return Err(PolygonError::ZeroArea);
        }
        if area < 0.0 {
            pts.reverse();
        }
        // Classify every vertex; collinear ones are dropped, reflex ones refused.
        let n = pts.len();
        let mut keep = Vec::with_capacity(n);
        let mut turning = 0.0;
        for k in 0..n {
            let prev = pts[(k + n - 1) % n].1;
            let (index, cur) = pts[k];
            let next = pts[(k + 1) % n].1;
            let a = sub(cur, prev);
            let b = sub(next, cur);
            let c = cross(a, b);
            let d = dot(a, b);
            let sin = c / (len(a) * len(b));
            if sin.abs() <= COLLINEAR_SIN {
                if d < 0.0 {
                    // The boundary doubles back on itself: a spike.
                    return Err(PolygonError::NotConvex {
                        vertex: index,
                        point: cur,
                    });
                }
                continue;
            }
            if c < 0.0 {
                return Err(PolygonError::NotConvex {
                    vertex: index,
                    point: cur,
                });
            }
            turning += c.atan2(d);
            keep.push(cur);
        }
        let windings = (turning / std::f64::consts::TAU).round() as usize;
        if windings != 1 {
            return Err(PolygonError::SelfIntersecting { windings });
        }
        if keep.len() < 3 {
            return Err(PolygonError::ZeroArea);
        }
        Ok(Polygon { vertices: keep }.normalized())
    }

    /// The same polygon with the vertices rotated so that the first is the
    /// lowest (then leftmost) one, as [`Polygon::from_box`] has it.
    pub fn normalized(mut self) -> Polygon {
        let first = (0..self.vertices.len())
            .min_by(|&i, &j| {
                let (a, b) = (self.vertices[i], self.vertices[j]);
                a[1].total_cmp(&b[1]).then(a[0].total_cmp(&b[0]))
            })
            .unwrap_or(0);
        self.vertices.rotate_left(first);
        self
    }

    /// The axis-aligned box `[xmin, xmax, ymin, ymax]` (assumed `xmin < xmax`,
    /// `ymin < ymax`), vertices counter-clockwise from the lower left corner.
    pub fn from_box(b: [f64; 4]) -> Polygon {
        let [x0, x1, y0, y1] = b;
        Polygon {
            vertices: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
        }
    }

    /// Convex hull of a point set, counter-clockwise, collinear points
    /// dropped; `None` when the points do not span an area.
    pub fn convex_hull(points: &[[f64; 2]]) -> Option<Polygon> {
        let mut pts: Vec<[f64; 2]> = points.to_vec();
        pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        pts.dedup();
        if pts.len() < 3 {
            return None;
        }
        // Andrew's monotone chain; pop on non-left turns (with a relative tolerance).
        let turn_ok = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
            let u = sub(a, o);
            let v = sub(b, a);
            cross(u, v) > COLLINEAR_SIN * len(u) * len(v)
        };
        let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
        for &p in &pts {
            while hull.len() >= 2 && !turn_ok(hull[hull.len() - 2], hull[hull.len() - 1], p) {
                hull.pop();
            }
            hull.push(p);
        }
        let lower = hull.len() + 1;
        for &p in pts.iter().rev().skip(1) {
            while hull.len() >= lower && !turn_ok(hull[hull.len() - 2], hull[hull.len() - 1], p) {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop(); // the first point, repeated at the end
        let poly = Polygon::cleaned(hull)?;
        Some(poly)
    }

    /// Builds a polygon from counter-clockwise points of a convex polygon,
    /// dropping repeated and collinear vertices; `None` if it has no area.
    fn cleaned(mut pts: Vec<[f64; 2]>) -> Option<Polygon> {
        loop {
            let n = pts.len();
            if n < 3 {
                return None;
            }
            let mut removed = false;
            for k in 0..n {
                let prev = pts[(k + n - 1) % n];
                let cur = pts[k];
                let next = pts[(k + 1) % n];
                let a = sub(cur, prev);
                let b = sub(next, cur);
                let la = len(a);
                let lb = len(b);
                if la <= CLIP_TOL || lb <= CLIP_TOL || cross(a, b) <= COLLINEAR_SIN * la * lb {
                    pts.remove(k);
                    removed = true;
                    break;
                }
            }
            if !removed {
                break;
            }
        }
        let poly = Polygon { vertices: pts };
        (poly.area() >= SLIVER_AREA).then_some(poly)
    }

    /// The half-planes whose intersection is the polygon, one per edge, in
    /// edge order (edge `k` runs from vertex `k` to vertex `k + 1`).
    pub fn halfplanes(&self) -> Vec<HalfPlane> {
        (0..self.vertices.len())
            .filter_map(|k| {
                let (a, b) = self.edge(k);
                HalfPlane::left_of(a, b)
            })
            .collect()
    }

    /// Edge `k`: from vertex `k` to vertex `k + 1` (cyclically).
    pub fn edge(&self, k: usize) -> ([f64; 2], [f64; 2]) {
        let n = self.vertices.len();
        (self.vertices[k % n], self.vertices[(k + 1) % n])
    }

    /// Whether `p` is in the closed polygon, allowing `tol` outside.
    pub fn contains(&self, p: [f64; 2], tol: f64) -> bool {
        self.contains_within(p, tol, self.bbox())
    }

    /// [`Polygon::contains`] given the polygon's [`Polygon::bbox`], for
    /// callers that test many points and keep the box.
    pub fn contains_within(&self, p: [f64; 2], tol: f64, bbox: [f64; 4]) -> bool {
        // The bounding box first: cheap, and it rules out most polygons.
        let [x0, x1, y0, y1] = bbox;
        let outside_box = p[0] < x0 - tol || p[0] > x1 + tol || p[1] < y0 - tol || p[1] > y1 + tol;
        !outside_box && self.depth(p) >= -tol
    }

    /// Whether `p` is strictly inside, by more than `tol` from every edge.
    pub fn interior_contains(&self, p: [f64; 2], tol: f64) -> bool {
        self.depth(p) > tol
    }

    /// How deep `p` lies inside: the smallest distance to an edge line,
    /// negative outside (then minus the largest violation of an edge line).
    pub fn depth(&self, p: [f64; 2]) -> f64 {
        // Edge by edge, without collecting `halfplanes()`: the executor asks
        // this for every robot, region and physics step.
        (0..self.vertices.len())
            .filter_map(|k| {
                let (a, b) = self.edge(k);
                HalfPlane::left_of(a, b)
            })
            .map(|h| -h.signed_distance(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// Area in m².
    pub fn area(&self) -> f64 {
        signed_area(&self.vertices).abs()
    }

    /// Centroid (centre of mass of the area).
    pub fn centroid(&self) -> [f64; 2] {
        let n = self.vertices.len();
        // Relative to the first vertex, for accuracy far from the origin.
        let o = self.vertices[0];
        let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let p = sub(self.vertices[k], o);
            let q = sub(self.vertices[(k + 1) % n], o);
            let c = cross(p, q);
            a2 += c;
            cx += (p[0] + q[0]) * c;
            cy += (p[1] + q[1]) * c;
        }
        if a2.abs() <= f64::MIN_POSITIVE {
            return o;
        }
        [o[0] + cx / (3.0 * a2), o[1] + cy / (3.0 * a2)]
    }

    /// Bounding box `[xmin, xmax, ymin, ymax]`.
    pub fn bbox(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for v in &self.vertices {
            b[0] = b[0].min(v[0]);
            b[1] = b[1].max(v[0]);
            b[2] = b[2].min(v[1]);
            b[3] = b[3].max(v[1]);
        }
        b
    }

    /// Whether the polygon is an axis-aligned rectangle (four vertices, each
    /// edge horizontal or vertical).
    pub fn is_axis_aligned_rectangle(&self) -> bool {
        self.vertices.len() == 4
            && (0..4).all(|k| {
                let (a, b) = self.edge(k);
                a[0] == b[0] || a[1] == b[1]
            })
    }

    /// The part of the polygon in the closed half-plane `h`; `None` when it
    /// is empty or a sliver of area below [`SLIVER_AREA`].
    pub fn clip(&self, h: &HalfPlane) -> Option<Polygon> {
        let d: Vec<f64> = self
            .vertices
            .iter()
            .map(|&v| h.signed_distance(v))
            .collect();
        if d.iter().all(|&x| x <= CLIP_TOL) {
            return Some(self.clone());
        }
        if d.iter().all(|&x| x >= -CLIP_TOL) {
            return None;
        }
        let n = self.vertices.len();
        let mut out = Vec::with_capacity(n + 1);
        for k in 0..n {
            let (cur, next) = self.edge(k);
            let (dc, dn) = (d[k], d[(k + 1) % n]);
            if dc <= CLIP_TOL {
                out.push(cur);
            }
            if (dc < -CLIP_TOL && dn > CLIP_TOL) || (dc > CLIP_TOL && dn < -CLIP_TOL) {
                let t = dc / (dc - dn);
                let mut p = [
                    cur[0] + t * (next[0] - cur[0]),
                    cur[1] + t * (next[1] - cur[1]),
                ];
                // Put the point exactly on an axis-aligned line.
                if h.normal[1] == 0.0 {
                    p[0] = h.offset / h.normal[0];
                } else if h.normal[0] == 0.0 {
                    p[1] = h.offset / h.normal[1];
                }
                out.push(p);
            }
        }
        Polygon::cleaned(out)
    }

    /// The intersection of two convex polygons; `None` when it has no area.
    pub fn intersection(&self, other: &Polygon) -> Option<Polygon> {
        let mut p = self.clone();
        for h in other.halfplanes() {
            p = p.clip(&h)?;
        }
        Some(p)
    }

    /// Area of the intersection (0 when they only touch or are apart).
    pub fn overlap_area(&self, other: &Polygon) -> f64 {
        self.intersection(other).map_or(0.0, |p| p.area())
    }

    /// Total length of the boundary the two polygons share (edges on the
    /// same line with opposite orientation, overlapping). For convex
    /// polygons with disjoint interiors this is the length of their common
    /// edge, 0 when they touch at a point or not at all.
    pub fn shared_boundary_length(&self, other: &Polygon) -> f64 {
        (0..self.vertices.len())
            .map(|k| {
                let (a, b) = self.edge(k);
                other.shared_length_with_segment(a, b)
            })
            .sum()
    }

    /// The longest boundary segment this polygon shares with `other` (an
    /// edge of each, running opposite ways), as its two end points; `None`
    /// when they share no segment of positive length.
    pub fn shared_segment(&self, other: &Polygon) -> Option<([f64; 2], [f64; 2])> {
        let mut best: Option<([f64; 2], [f64; 2], f64)> = None;
        for k in 0..self.vertices.len() {
            let (a, b) = self.edge(k);
            let Some(h) = HalfPlane::left_of(a, b) else {
                continue;
            };
            let dir = [-h.normal[1], h.normal[0]];
            let (sa, sb) = (dot(dir, a), dot(dir, b));
            for j in 0..other.vertices.len() {
                let (p, q) = other.edge(j);
                if h.signed_distance(p).abs() > 1e-9 || h.signed_distance(q).abs() > 1e-9 {
                    continue;
                }
                let (sp, sq) = (dot(dir, p), dot(dir, q));
                if sq >= sp {
                    continue;
                }
                let (from, to) = (sa.max(sq), sb.min(sp));
                if to - from > best.map_or(0.0, |b| b.2) {
                    let at = |s: f64| [a[0] + dir[0] * (s - sa), a[1] + dir[1] * (s - sa)];
                    best = Some((at(from), at(to), to - from));
                }
            }
        }
        best.map(|(p, q, _)| (p, q))
    }

    /// Length of the part of segment `a → b` (an edge of a polygon on the
    /// other side) that coincides with an edge of this polygon running the
    /// opposite way.
    pub fn shared_length_with_segment(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        let Some(h) = HalfPlane::left_of(a, b) else {
            return 0.0;
        };
        let dir = [-h.normal[1], h.normal[0]]; // unit vector along a → b
        let (sa, sb) = (dot(dir, a), dot(dir, b));
        let tol = 1e-9;
        let mut total = 0.0;
        for k in 0..self.vertices.len() {
            let (p, q) = self.edge(k);
            if h.signed_distance(p).abs() > tol || h.signed_distance(q).abs() > tol {
                continue;
            }
            let (sp, sq) = (dot(dir, p), dot(dir, q));
            if sq >= sp {
                continue; // same orientation: not the other side of the edge
            }
            let overlap = sb.min(sp) - sa.max(sq);
            if overlap > 0.0 {
                total += overlap;
            }
        }
        total
    }

    /// ∞-norm distance `min ‖a − b‖∞` over points `a` of this polygon and
    /// `b` of `other`; 0 when they touch or overlap.
    ///
    /// Method: the distance is the ∞-norm of the point of the Minkowski
    /// difference `D = self − other` nearest the origin. The ∞-norm is linear
    /// on each of the four quadrant wedges cut by the diagonals `y = ±x`, so
    /// on `D` its minimum is at the origin (if `D` contains it), at a vertex
    /// of `D`, or where an edge of `D` crosses a diagonal.
    pub fn distance_inf(&self, other: &Polygon) -> f64 {
        let diffs: Vec<[f64; 2]> = self
            .vertices
            .iter()
            .flat_map(|&a| other.vertices.iter().map(move |&b| sub(a, b)))
            .collect();
        let Some(d) = Polygon::convex_hull(&diffs) else {
            // Degenerate (cannot happen for polygons with area): fall back to vertices.
            return diffs
                .iter()
                .map(|&v| norm_inf(v))
                .fold(f64::INFINITY, f64::min);
        };
        if d.contains([0.0, 0.0], 0.0) {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for k in 0..d.vertices.len() {
            let (p, q) = d.edge(k);
            best = best.min(norm_inf(p));
            // Crossings of the edge with y = x (f = y − x) and y = −x (f = y + x).
            for f in [|v: [f64; 2]| v[1] - v[0], |v: [f64; 2]| v[1] + v[0]] {
                let (fp, fq) = (f(p), f(q));
                if (fp <= 0.0 && fq >= 0.0) || (fp >= 0.0 && fq <= 0.0) {
                    let t = if fp == fq { 0.0 } else { fp / (fp - fq) };
                    let x = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
                    best = best.min(norm_inf(x));
                }
            }
        }
        best
    }
}

/// Shoelace signed area (positive for counter-clockwise).
fn signed_area(pts: &[[f64; 2]]) -> f64 {
    if pts.is_empty() {
        return 0.0;
    }
    let o = pts[0];
    let n = pts.len();
    (0..n)
        .map(|k| cross(sub(pts[k], o), sub(pts[(k + 1) % n], o)))
        .sum::<f64>()
        / 2.0
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn len(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

/// ∞-norm of a vector.
pub fn norm_inf(a: [f64; 2]) -> f64 {
    a[0].abs().max(a[1].abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square() -> Polygon {
        Polygon::from_box([0.0, 1.0, 0.0, 1.0])
    }

    #[test]
    fn clip_square_by_vertical_line() {
        let h = HalfPlane::new([1.0, 0.0], 0.25).expect("a valid normal");
        let left = unit_square().clip(&h).expect("a non-empty piece");
        assert_eq!(left, Polygon::from_box([0.0, 0.25, 0.0, 1.0]));
        let right = unit_square().clip(&h.flipped()).expect("a non-empty piece");
        assert_eq!(right, Polygon::from_box([0.25, 1.0, 0.0, 1.0]));
        assert!((left.area() + right.area() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn clip_by_diagonal_gives_triangle() {
        // Keep x + y ≤ 1.
        let h = HalfPlane::new([1.0, 1.0], 1.0).expect("a valid normal");
        let tri = unit_square().clip(&h).expect("a non-empty piece");
        assert_eq!(tri.vertices.len(), 3);
        assert!((tri.area() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn clip_outside_and_touching() {
        let h = HalfPlane::new([1.0, 0.0], 0.0).expect("a valid normal");
        // Keep x ≤ 0: the square only touches the line.
        assert!(unit_square().clip(&h).is_none());
        // Keep x ≥ 0: everything.
        assert_eq!(unit_square().clip(&h.flipped()), Some(unit_square()));
    }

    #[test]
    fn convex_accepts_either_orientation_and_drops_collinear() {
        let cw = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.5], [1.0, 0.0]];
        let p = Polygon::convex(&cw).expect("a convex polygon");
        assert_eq!(p.vertices.len(), 4);
        assert!((p.area() - 1.0).abs() < 1e-15);
        assert!(signed_area(&p.vertices) > 0.0, "stored counter-clockwise");
        let dup = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
        assert_eq!(Polygon::convex(&dup).expect("a triangle").vertices.len(), 3);
    }

    #[test]
    fn convex_refuses_bad_polygons() {
        let arrow = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]];
        assert!(matches!(
            Polygon::convex(&arrow),
            Err(PolygonError::NotConvex { vertex: 2, .. })
        ));
        let bowtie = [[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 1.0]];
        assert!(matches!(
            Polygon::convex(&bowtie),
            Err(PolygonError::NotConvex { .. })
        ));
        // A pentagram turns left everywhere but winds twice.
        let star: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a = std::f64::consts::TAU * (2 * k) as f64 / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert_eq!(
            Polygon::convex(&star),
            Err(PolygonError::SelfIntersecting { windings: 2 })
        );
        assert_eq!(
            Polygon::convex(&[[0.0, 0.0], [1.0, 1.0]]),
            Err(PolygonError::TooFewVertices(2))
        );
        assert_eq!(
            Polygon::convex(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]),
            Err(PolygonError::ZeroArea)
        );
        assert_eq!(
            Polygon::convex(&[[0.0, 0.0], [1.0, f64::NAN], [2.0, 2.0]]),
            Err(PolygonError::NotFinite)
        );
    }

    #[test]
    fn point_tests_and_centroid() {
        let sq = unit_square();
        assert!(sq.contains([1.0, 0.5], 0.0));
        assert!(!sq.interior_contains([1.0, 0.5], 0.0));
        assert!(sq.interior_contains([0.5, 0.5], 0.4));
        assert!(!sq.interior_contains([0.5, 0.5], 0.5));
        assert!(!sq.contains([1.1, 0.5], 0.05));
        assert_eq!(sq.centroid(), [0.5, 0.5]);
        let tri = Polygon::convex(&[[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]]).expect("a triangle");
        let c = tri.centroid();
        assert!((c[0] - 1.0).abs() < 1e-12 && (c[1] - 1.0).abs() < 1e-12);
        assert!((tri.depth([1.0, 1.0]) - 1.0 / 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn hull_and_union() {
        let pts = [
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.0],
            [2.0, 1.0],
            [0.0, 1.0],
            [1.0, 0.5],
        ];
        let hull = Polygon::convex_hull(&pts).expect("a hull with area");
        assert_eq!(hull, Polygon::from_box([0.0, 2.0, 0.0, 1.0]));
        assert!(Polygon::convex_hull(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_none());
    }

    #[test]
    fn shared_boundary() {
        let a = Polygon::from_box([0.0, 1.0, 0.0, 1.0]);
        let b = Polygon::from_box([1.0, 2.0, 0.5, 3.0]);
        let c = Polygon::from_box([1.0, 2.0, 1.0, 3.0]);
        assert!((a.shared_boundary_length(&b) - 0.5).abs() < 1e-12);
        assert!((b.shared_boundary_length(&a) - 0.5).abs() < 1e-12);
        assert_eq!(a.shared_boundary_length(&c), 0.0, "corner contact only");
        assert_eq!(
            a.shared_boundary_length(&a.clone()),
            0.0,
            "same side, not shared"
        );
    }

    #[test]
    fn distance_inf_cases() {
        let a = unit_square();
        assert_eq!(
            a.distance_inf(&Polygon::from_box([2.0, 3.0, 0.0, 1.0])),
            1.0
        );
        assert_eq!(
            a.distance_inf(&Polygon::from_box([1.0, 3.0, 0.0, 1.0])),
            0.0
        );
        assert_eq!(
            a.distance_inf(&Polygon::from_box([0.5, 3.0, 0.5, 1.0])),
            0.0
        );
        // Diagonal offset: the corners are 2 apart in x and 3 in y.
        assert_eq!(
            a.distance_inf(&Polygon::from_box([3.0, 4.0, 4.0, 5.0])),
            3.0
        );
        // A diamond facing the square's corner: the nearest points are the
        // square's corner (1, 1) and a point on the diamond's edge.
        let diamond =
            Polygon::convex(&[[3.0, 2.0], [4.0, 3.0], [3.0, 4.0], [2.0, 3.0]]).expect("a diamond");
        let d = a.distance_inf(&diamond);
        assert!((d - brute_distance(&a, &diamond)).abs() < 1e-2, "{d}");
        assert!((d - 1.5).abs() < 1e-12, "{d}");
    }

    fn boundary_samples(p: &Polygon, per_edge: usize) -> Vec<[f64; 2]> {
        let mut out = Vec::new();
        for k in 0..p.vertices.len() {
            let (a, b) = p.edge(k);
            for s in 0..per_edge {
                let t = s as f64 / per_edge as f64;
                out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        out
    }

    /// Min over boundary samples; exact when the polygons are apart, up to
    /// the sampling step.
    fn brute_distance(a: &Polygon, b: &Polygon) -> f64 {
        let (sa, sb) = (boundary_samples(a, 200), boundary_samples(b, 200));
        let mut best = f64::INFINITY;
        for p in &sa {
            for q in &sb {
                best = best.min(norm_inf(sub(*p, *q)));
            }
        }
        best
    }

    #[test]
    fn distance_inf_matches_brute_force() {
        // Pseudo-random convex polygons from a fixed linear congruential sequence.
        let mut seed: u64 = 12345;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..30 {
            let mut polys = Vec::new();
            for _ in 0..2 {
                let (cx, cy) = (4.0 * next(), 4.0 * next());
                let pts: Vec<[f64; 2]> = (0..6)
                    .map(|_| [cx + next() - 0.5, cy + next() - 0.5])
                    .collect();
                if let Some(p) = Polygon::convex_hull(&pts) {
                    polys.push(p);
                }
            }
            if polys.len() < 2 {
                continue;
            }
            let d = polys[0].distance_inf(&polys[1]);
            assert!((d - polys[1].distance_inf(&polys[0])).abs() < 1e-12);
            if polys[0].overlap_area(&polys[1]) > 0.0 {
                assert_eq!(d, 0.0);
            } else {
                let brute = brute_distance(&polys[0], &polys[1]);
                // Boundary samples are ≤ 1/200 of an edge (< 0.008 m) apart.
                assert!(d <= brute + 1e-12 && brute - d < 0.01, "{d} vs {brute}");
            }
        }
    }
}
