//! Placing the picture's text labels so that they cover neither each other nor an arrow head.
//!
//! Labels are placed in picture coordinates (px, y down, through the [`View`] that the SVG
//! writer uses), since text has a size in pixels, not in metres; the chosen anchor is mapped
//! back into Σb (m) for the picture model. The view itself never depends on the labels
//! (`View::fit` leaves text out), so placing them cannot move anything else.
//!
//! **Text size.** A label is drawn centred on its anchor in a [`FONT`] px sans-serif font.
//! Its box is estimated, not measured (there is no font at hand): [`CHAR_WIDTH`] em per
//! character (Unicode scalar values, so `xₒ` is two) — an upper bound of the average advance
//! of DejaVu Sans and Helvetica for names, digits and lower-case text — and [`LINE_HEIGHT`] em
//! high. Boxes are kept [`GAP`] px apart.
//!
//! **Placement** is greedy and deterministic, in the order the labels are given (the finger
//! names first, then the axis names): each label tries its preferred anchor, then candidates
//! on rings around the point it names, [`RING_STEP`] px apart, [`DIRECTIONS`] directions per
//! ring starting from the preferred direction and alternating to either side of it. It takes
//! the first candidate whose box lies in the drawing box (the fitted view, widened by
//! [`BORDER`] px), overlaps no earlier label box and no marker (contact dots, the centre of
//! gravity, the centre of rotation), and meets no arrow head (triangles, tested exactly by
//! separating axes). Where no candidate is free (never on the shipped pictures; the tests
//! check it) the preferred anchor is kept.

use super::picture::{Item, Role, Shape};
use super::svg::View;
use crate::geometry::Vec2;

/// Font size of a label (px).
pub const FONT: f64 = 13.0;
/// Estimated advance of one character, in em.
pub const CHAR_WIDTH: f64 = 0.62;
/// Height of a label's box, in em.
pub const LINE_HEIGHT: f64 = 1.25;
/// Smallest distance between two label boxes (px).
pub const GAP: f64 = 2.0;
/// Distance between the rings of candidates (px).
pub const RING_STEP: f64 = 11.0;
/// Number of rings of candidates.
pub const RINGS: usize = 16;
/// Candidates per ring.
pub const DIRECTIONS: usize = 16;
/// How far (px) a label box may reach beyond the fitted view box.
pub const BORDER: f64 = 10.0;

/// An axis-aligned box in picture coordinates (px).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxPx {
    /// Smallest x and y.
    pub lo: Vec2,
    /// Largest x and y.
    pub hi: Vec2,
}

impl BoxPx {
    /// The box of half-size `half` around `centre`.
    pub fn around(centre: Vec2, half: Vec2) -> BoxPx {
        BoxPx {
            lo: centre - half,
            hi: centre + half,
        }
    }

    /// Whether the interiors of the two boxes meet (touching edges do not).
    pub fn overlaps(&self, other: &BoxPx) -> bool {
        self.lo.x < other.hi.x
            && other.lo.x < self.hi.x
            && self.lo.y < other.hi.y
            && other.lo.y < self.hi.y
    }

    /// Whether `inner` lies inside this box.
    pub fn contains(&self, inner: &BoxPx) -> bool {
        inner.lo.x >= self.lo.x
            && inner.lo.y >= self.lo.y
            && inner.hi.x <= self.hi.x
            && inner.hi.y <= self.hi.y
    }

    /// The box grown by `d` px on every side.
    pub fn grown(&self, d: f64) -> BoxPx {
        let d = Vec2::new(d, d);
        BoxPx {
            lo: self.lo - d,
            hi: self.hi + d,
        }
    }
}

/// The estimated box of `text` drawn centred at `centre` (px), in the label font.
pub fn text_box(centre: Vec2, text: &str) -> BoxPx {
    let chars = text.chars().count() as f64;
    BoxPx::around(
        centre,
        Vec2::new(0.5 * CHAR_WIDTH * FONT * chars, 0.5 * LINE_HEIGHT * FONT),
    )
}

/// The head of an arrow along `points` (model) with head length `head` (m), as the SVG
/// writer draws it: the triangle tip, back corners (px). `None` where the last segment has
/// no length in pixels or a coordinate is not finite.
pub fn arrow_head(view: &View, points: &[Vec2], head: f64) -> Option<[Vec2; 3]> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let tip = view.to_px(points[n - 1]);
    let dir = tip - view.to_px(points[n - 2]);
    let len = dir.norm();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let u = dir / len;
    let h = view.len_px(head).max(4.0);
    let back = tip - u * h;
    let side = Vec2::new(-u.y, u.x) * (0.45 * h);
    let tri = [tip, back + side, back - side];
    tri.iter()
        .all(|p| p.x.is_finite() && p.y.is_finite())
        .then_some(tri)
}

/// Whether a box and a triangle share a point (their interiors or boundaries), by the
/// separating-axis test: the two box axes and the triangle's three edge normals.
pub fn box_meets_triangle(b: &BoxPx, tri: &[Vec2; 3]) -> bool {
    let corners = [
        b.lo,
        Vec2::new(b.hi.x, b.lo.y),
        b.hi,
        Vec2::new(b.lo.x, b.hi.y),
    ];
    let separated = |axis: Vec2| {
        let span = |pts: &[Vec2]| {
            pts.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let d = p.dot(&axis);
                    (lo.min(d), hi.max(d))
                })
        };
        let (a0, a1) = span(&corners);
        let (b0, b1) = span(tri);
        a1 < b0 || b1 < a0
    };
    let normal = |k: usize| {
        let e = tri[(k + 1) % 3] - tri[k];
        Vec2::new(-e.y, e.x)
    };
    let axes = [
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 1.0),
        normal(0),
        normal(1),
        normal(2),
    ];
    !axes.into_iter().any(separated)
}

/// One label to place: its text, the model point it names, and its preferred anchor (model).
#[derive(Clone, Debug, PartialEq)]
pub struct Wish {
    /// The text.
    pub text: String,
    /// The point the label names (Σb, m).
    pub names: Vec2,
    /// Where the label would sit with nothing in the way (Σb, m).
    pub preferred: Vec2,
}

/// What labels must keep clear of in a picture (px): arrow heads and marker boxes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Obstacles {
    /// Arrow heads, as the writer draws them.
    pub heads: Vec<[Vec2; 3]>,
    /// Small markers (contact dots, the centre of gravity, the centre of rotation).
    pub markers: Vec<BoxPx>,
}

impl Obstacles {
    /// The obstacles among `items` under `view`.
    pub fn of(items: &[Item], view: &View) -> Obstacles {
        let mut out = Obstacles::default();
        for it in items {
            match (&it.shape, it.role) {
                (Shape::Arrow { points, head }, _) => {
                    out.heads.extend(arrow_head(view, points, *head));
                }
                (Shape::Circle { centre, radius }, Role::Contact | Role::Com | Role::Centre) => {
                    let c = view.to_px(*centre);
                    let r = view.len_px(*radius);
                    if c.x.is_finite() && c.y.is_finite() && r.is_finite() {
                        out.markers.push(BoxPx::around(c, Vec2::new(r, r)));
                    }
                }
                _ => {}
            }
        }
        out
    }
}

/// The box labels may use: the view's drawing box widened by [`BORDER`].
pub fn allowed_box(view: &View, lo: Vec2, hi: Vec2) -> BoxPx {
    let (a, b) = (view.to_px(lo), view.to_px(hi));
    BoxPx {
        lo: Vec2::new(a.x.min(b.x), a.y.min(b.y)),
        hi: Vec2::new(a.x.max(b.x), a.y.max(b.y)),
    }
    .grown(BORDER)
}

/// Places `wishes` in order (see the module header) and returns each label's anchor (px).
/// `allowed` is the box label boxes must stay in; `obstacles` what they must keep clear of.
pub fn place(view: &View, wishes: &[Wish], allowed: &BoxPx, obstacles: &Obstacles) -> Vec<Vec2> {
    let mut placed: Vec<BoxPx> = Vec::with_capacity(wishes.len());
    let mut anchors = Vec::with_capacity(wishes.len());
    for w in wishes {
        let target = view.to_px(w.names);
        let preferred = view.to_px(w.preferred);
        let free = |at: Vec2| {
            let b = text_box(at, &w.text);
            allowed.contains(&b)
                && !placed.iter().any(|p| p.grown(GAP).overlaps(&b))
                && !obstacles.markers.iter().any(|m| m.overlaps(&b))
                && !obstacles.heads.iter().any(|t| box_meets_triangle(&b, t))
        };
        let offset = preferred - target;
        let (r0, a0) = if offset.norm() > 1.0 && offset.norm().is_finite() {
            (offset.norm(), offset.y.atan2(offset.x))
        } else {
            (RING_STEP, -std::f64::consts::FRAC_PI_2)
        };
        let step = 2.0 * std::f64::consts::PI / DIRECTIONS as f64;
        let candidates = std::iter::once(preferred).chain((0..RINGS).flat_map(move |ring| {
            let r = r0 + RING_STEP * ring as f64;
            (0..DIRECTIONS).map(move |k| {
                // 0, +1, −1, +2, −2, … steps from the preferred direction.
                let j = k.div_ceil(2) as f64 * if k % 2 == 1 { 1.0 } else { -1.0 };
                let a = a0 + j * step;
                target + Vec2::new(a.cos(), a.sin()) * r
            })
        }));
        let at = candidates
            .filter(|p| p.x.is_finite() && p.y.is_finite())
            .find(|p| free(*p))
            .unwrap_or(preferred);
        placed.push(text_box(at, &w.text));
        anchors.push(at);
    }
    anchors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_and_triangles_meet_exactly_when_they_share_a_point() {
        let b = BoxPx {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(10.0, 4.0),
        };
        // A triangle inside, one crossing an edge, one beside its corner (the box's axes do not
        // separate them, an edge normal does), one far away.
        let inside = [
            Vec2::new(1.0, 1.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(1.5, 2.0),
        ];
        let crossing = [
            Vec2::new(8.0, 2.0),
            Vec2::new(14.0, 1.0),
            Vec2::new(14.0, 3.0),
        ];
        let beside_corner = [
            Vec2::new(10.5, 5.0),
            Vec2::new(13.0, 3.0),
            Vec2::new(12.0, 7.0),
        ];
        let far = [
            Vec2::new(30.0, 30.0),
            Vec2::new(31.0, 30.0),
            Vec2::new(30.0, 31.0),
        ];
        assert!(box_meets_triangle(&b, &inside));
        assert!(box_meets_triangle(&b, &crossing));
        assert!(!box_meets_triangle(&b, &beside_corner));
        assert!(!box_meets_triangle(&b, &far));
        assert!(b.overlaps(&b.grown(-1.0)));
        assert!(!b.overlaps(&BoxPx {
            lo: Vec2::new(10.0, 0.0),
            hi: Vec2::new(12.0, 4.0)
        }));
    }

    #[test]
    fn a_text_box_grows_with_its_characters() {
        let a = text_box(Vec2::new(100.0, 50.0), "f1");
        let b = text_box(Vec2::new(100.0, 50.0), "finger 1");
        assert!((a.hi.x - a.lo.x - 2.0 * CHAR_WIDTH * FONT).abs() < 1e-12);
        assert!(b.hi.x - b.lo.x > 3.0 * (a.hi.x - a.lo.x));
        assert_eq!(a.hi.y - a.lo.y, b.hi.y - b.lo.y);
        assert_eq!(text_box(Vec2::zeros(), "xₒ"), text_box(Vec2::zeros(), "xo"));
    }
}
