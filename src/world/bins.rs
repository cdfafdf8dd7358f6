//! A uniform grid of bins over the workspace that holds bounding boxes by
//! id, so that the decomposition ([`crate::world::cells`]) finds the few
//! polygons near one without testing every pair: a world of thousands of
//! small regions has tens of thousands of pieces, and pairwise tests
//! (adjacency, merging, hull growth) would cost their square.
//!
//! Boxes are `[xmin, xmax, ymin, ymax]` in metres. A box is entered in
//! every bin it meets, widened by [`REACH`], so two boxes that touch or
//! overlap share a bin and [`Bins::near`] never misses a neighbour.

/// How far (m) a box is widened when binned: touching boxes must meet.
const REACH: f64 = 1e-6;

/// Polygons' bounding boxes by id, binned on a uniform grid.
pub(crate) struct Bins {
    origin: [f64; 2],
    /// Side of a bin along x and y (m).
    size: [f64; 2],
    nx: usize,
    ny: usize,
    bins: Vec<Vec<usize>>,
}

impl Bins {
    /// Empty bins over `workspace`, about `expected` of them (one per
    /// expected polygon), square-ish.
    pub(crate) fn new(workspace: [f64; 4], expected: usize) -> Bins {
        let (w, h) = (
            (workspace[1] - workspace[0]).max(1e-9),
            (workspace[3] - workspace[2]).max(1e-9),
        );
        let total = expected.clamp(1, 1 << 20) as f64;
        let nx = ((total * w / h).sqrt().ceil() as usize).clamp(1, 2048);
        let ny = ((total / nx as f64).ceil() as usize).clamp(1, 2048);
        Bins {
            origin: [workspace[0], workspace[2]],
            size: [w / nx as f64, h / ny as f64],
            nx,
            ny,
            bins: vec![Vec::new(); nx * ny],
        }
    }

    /// The bins `bbox` (widened by [`REACH`]) meets, as index ranges.
    fn span(&self, bbox: [f64; 4]) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let index = |v: f64, o: f64, s: f64, n: usize| -> usize {
            let k = ((v - o) / s).floor();
            if k.is_nan() || k < 0.0 {
                0
            } else {
                (k as usize).min(n - 1)
            }
        };
        let x0 = index(bbox[0] - REACH, self.origin[0], self.size[0], self.nx);
        let x1 = index(bbox[1] + REACH, self.origin[0], self.size[0], self.nx);
        let y0 = index(bbox[2] - REACH, self.origin[1], self.size[1], self.ny);
        let y1 = index(bbox[3] + REACH, self.origin[1], self.size[1], self.ny);
        (x0..x1 + 1, y0..y1 + 1)
    }

    /// Enters `id` with bounding box `bbox`.
    pub(crate) fn insert(&mut self, id: usize, bbox: [f64; 4]) {
        let (xs, ys) = self.span(bbox);
        for y in ys {
            for x in xs.clone() {
                self.bins[y * self.nx + x].push(id);
            }
        }
    }

    /// Removes `id`, entered with bounding box `bbox`.
    pub(crate) fn remove(&mut self, id: usize, bbox: [f64; 4]) {
        let (xs, ys) = self.span(bbox);
        for y in ys {
            for x in xs.clone() {
                self.bins[y * self.nx + x].retain(|&k| k != id);
            }
        }
    }

    /// The ids sharing a bin with `bbox`, sorted, each once: a superset of
    /// those whose boxes touch or overlap it.
    pub(crate) fn near(&self, bbox: [f64; 4]) -> Vec<usize> {
        let (xs, ys) = self.span(bbox);
        let mut out = vec![];
        for y in ys {
            for x in xs.clone() {
                out.extend_from_slice(&self.bins[y * self.nx + x]);
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// Whether two boxes overlap with positive area.
pub(crate) fn overlap(a: [f64; 4], b: [f64; 4]) -> bool {
    a[0] < b[1] && b[0] < a[1] && a[2] < b[3] && b[2] < a[3]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_and_overlapping_boxes_are_near() {
        let mut bins = Bins::new([0.0, 10.0, 0.0, 5.0], 50);
        bins.insert(0, [0.0, 1.0, 0.0, 1.0]);
        bins.insert(1, [1.0, 2.0, 0.0, 1.0]);
        bins.insert(2, [8.0, 9.0, 4.0, 5.0]);
        bins.insert(3, [0.0, 10.0, 2.0, 2.5]);
        assert!(bins.near([1.0, 2.0, 0.0, 1.0]).contains(&0));
        assert!(!bins.near([0.0, 1.0, 0.0, 1.0]).contains(&2));
        assert!(bins.near([8.5, 8.6, 2.4, 2.45]).contains(&3));
        bins.remove(3, [0.0, 10.0, 2.0, 2.5]);
        assert!(!bins.near([8.5, 8.6, 2.4, 2.45]).contains(&3));
        assert!(overlap([0.0, 1.0, 0.0, 1.0], [0.5, 2.0, 0.5, 2.0]));
        assert!(!overlap([0.0, 1.0, 0.0, 1.0], [1.0, 2.0, 0.0, 1.0]));
    }
}
