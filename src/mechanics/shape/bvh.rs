//! The bounding-volume hierarchy of an outline's pieces, for the signed distance of outlines of
//! many pieces (Σo, metres). Written here rather than taken from a crate: it is 50 lines over
//! the pieces' own boxes, queried without allocation in the collision test's inner loop.

use crate::math::geometry::Vec2;

/// Outlines with more pieces than this get a [`Bvh`] for their signed distance.
pub(super) const BVH_MIN_PIECES: usize = 64;

/// A bounding-volume hierarchy over the pieces' boxes: nodes split at the median of the longer
/// side of their box, leaves of at most 4 pieces. A signed-distance query visits the nearer
/// child first and skips every node whose box is farther than the best distance so far, so it
/// costs O(log n) pieces for a query near an outline of n pieces (instead of n box tests).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Bvh {
    /// `(lo, hi, first, count)`: a leaf holds `order[first..first + count]`; an inner node
    /// (`count == 0`) has its children at `first` and `first + 1`.
    pub(super) nodes: Vec<(Vec2, Vec2, u32, u32)>,
    /// Piece indices, grouped by leaf.
    pub(super) order: Vec<u32>,
}

impl Bvh {
    pub(super) fn new(boxes: &[(Vec2, Vec2)]) -> Bvh {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = vec![(Vec2::zeros(), Vec2::zeros(), 0u32, 0u32)];
        // (node, range start, range end)
        let mut todo = vec![(0usize, 0usize, boxes.len())];
        while let Some((node, a, b)) = todo.pop() {
            let mut lo = Vec2::repeat(f64::INFINITY);
            let mut hi = Vec2::repeat(f64::NEG_INFINITY);
            for &k in &order[a..b] {
                lo = lo.inf(&boxes[k as usize].0);
                hi = hi.sup(&boxes[k as usize].1);
            }
            if b - a <= 4 {
                nodes[node] = (lo, hi, a as u32, (b - a) as u32);
                continue;
            }
            let axis = usize::from(hi.y - lo.y > hi.x - lo.x);
            let mid = (a + b) / 2;
            let centre = |k: &u32| {
                let (l, h) = boxes[*k as usize];
                l[axis] + h[axis]
            };
            order[a..b].select_nth_unstable_by(mid - a, |x, y| centre(x).total_cmp(&centre(y)));
            let first = nodes.len();
            nodes.push((Vec2::zeros(), Vec2::zeros(), 0, 0));
            nodes.push((Vec2::zeros(), Vec2::zeros(), 0, 0));
            nodes[node] = (lo, hi, first as u32, 0);
            todo.push((first, a, mid));
            todo.push((first + 1, mid, b));
        }
        Bvh { nodes, order }
    }
}

/// The squared distance from `p` to the box `lo`–`hi` (0 inside).
#[inline]
pub(super) fn box_gap2(lo: Vec2, hi: Vec2, p: Vec2) -> f64 {
    (lo - p).sup(&(p - hi)).sup(&Vec2::zeros()).norm_squared()
}
