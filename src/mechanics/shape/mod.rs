//! Object outlines (`[object.shape]` of `docs/scenario.md`): circle, ellipse, rectangle, polygon (both
//! with optional corner fillets) and SVG path data, validated once into an [`Outline`] that
//! answers, per grid point and without allocation, the contact at an arc-length fraction
//! ([`Outline::at`]) and signed distances ([`Outline::signed_distance`]) for collision checks.
//!
//! **Frame and units.** Everything is in the object frame Σo, in metres and radians; the
//! caller maps to Σb with the object pose. The boundary is traversed counter-clockwise
//! (interior on the left). The parameter `s ∈ [0, 1)` is the fraction of the perimeter from the
//! start point (`s mod 1`): circle `(r, 0)`; ellipse `(a, 0)`; rectangle `(width/2, 0)`; polygon
//! the middle of the edge `vertices[0] → vertices[1]` (which must lie on the straight part of
//! that edge); path its first point (clockwise data is traversed backwards from it).
//!
//! **What the next layer calls.**
//! 1. Build once per scenario (or per point when a shape value is swept):
//!    `Outline::new(&ShapeSpec::…)?` → `Result<Outline, ShapeError>`; map the error to a
//!    scenario error (it carries the field and the value).
//! 2. Per contact with `at = s`: `outline.at(s)` → [`Location::Smooth`] with the point, the
//!    outward normal (angle in (−π, π] and unit vector) and the signed curvature κo in Σo, or
//!    [`Location::Corner`] with the point (status `corner`, no normal). Map to Σb with
//!    `ContactFrame::on_object(point, normal, …)` as for a hand-written contact.
//! 3. Object defaults: [`Outline::mass_properties`] (area, centroid, polar inertia about the
//!    centroid per unit areal density: multiply by `density`, or scale by `mass / area`).
//! 4. Collision: `collision::check` (a module above this one) takes the outline and the object pose.
//! 5. Drawing: [`Outline::polyline`].
//! 6. Listing (`graspopt outline`, `at` by piece or edge): [`Outline::pieces`],
//!    [`Outline::corner_turns`], [`Outline::s_of`].
//!
//! **Accuracy.** Circles, lines and fillet arcs are evaluated in closed form. An ellipse, an
//! elliptical SVG arc and a Bézier are parametric curves whose arc length is tabulated once
//! (adaptive Gauss–Legendre panels, see `curve.rs`) and inverted by Newton's method on
//! Gauss–Legendre quadrature, to about 1e-15 of the perimeter; per panel that inverse is also
//! fitted once by a Chebyshev interpolant, kept only where it agrees with Newton to 1e-14 of the
//! length, so that a call usually costs one polynomial evaluation (Newton is the fallback).
//! Area, centroid and inertia are exact for circles, ellipses, polygons and fillets, by Green's
//! theorem with an (exact) 8-point rule for cubics and a 16-point rule on panels of π/8 for
//! elliptical arcs; they are taken about the centroid where the shape lies far from Σo's origin
//! (so the polar moment keeps its digits).
//!
//! **Where pieces meet.** With a continuous tangent, the piece that starts there gives the
//! curvature. Where the tangent turns by more than `corner_angle` ([`OutlineOptions`], default
//! [`CORNER_TURN`], 1e-6 rad) the junction is a sharp corner and every `s` within 1e-9 of it is
//! [`Location::Corner`].
//!
//! **Listed pieces.** [`Outline::pieces`] lists the boundary as `graspopt outline` shows it and
//! `at = { piece | edge = K, t }` names it ([`Outline::s_of`]): a polygon's or rectangle's edges
//! (the straight parts, edge 0 one piece wrapping through `s = 0`) and fillets, one piece per
//! SVG segment (an arc split into quarter turns or a cubic split at a cusp stays one), or the
//! whole circle or ellipse; each with its kind, range of `s`, length and end points. They are
//! runs of the internal pieces above, so listing them changes no number of [`Outline::at`]. Their types
//! are in `listed.rs`.
//!
//! **What is refused.** Every length (radius, semi-axis, size, edge, non-zero fillet radius)
//! and coordinate must lie within [`MIN_LENGTH`]…[`MAX_LENGTH`] (1e-30…1e30 m), so that the
//! area, the polar moment (∝ length⁴) and the squared distances of the collision test are
//! finite, normal numbers; the outline must be simple (polygons and paths alike, with fillets
//! too: an O(n log n) sweep, `simple.rs`); every table must converge within a bounded number of
//! panels. Each refusal is a [`ShapeError`] naming its key ([`ShapeError::key`]).
//!
//! **Cost.** Construction is the expensive part (an ellipse ≈ 315 panels, each fitted with
//! ~25 Newton solves: a fraction of a millisecond; a slender one a few panels more per halving of
//! b/a), so build once per scenario; a shape value that depends on a sweep variable rebuilds per
//! point. Validation is O(n log n) in the number of vertices or segments (a 100,000-vertex
//! polygon: about half a second). `at` allocates nothing and costs O(log n) (binary searches
//! over pieces and corners, a bounded panel lookup); `signed_distance` allocates nothing.
//!
//! A cusp inside an SVG cubic (its derivative vanishes, the tangent turns by π) splits it into
//! two cubics, so the cusp is a corner. An SVG arc `A` with equal radii is an exact circular
//! arc; one with unequal radii an exact elliptical piece with its own arc-length table (see
//! `svg.rs`).

mod build;
mod bvh;
mod curve;
mod error;
mod listed;
mod piece;
mod quadrature;
mod simple;
mod svg;

use crate::math::geometry::{cross, Vec2};
use bvh::{box_gap2, Bvh};
use curve::{Curve, Param};
pub use error::ShapeError;
use listed::Span;
pub use listed::{PieceInfo, PieceKind, PieceRef, PieceRefError};
use piece::{outward, Piece};
use std::f64::consts::{PI, TAU};

/// A shape as the scenario gives it (Σo, metres), before validation.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeSpec {
    /// `radius` > 0, centred on the origin.
    Circle {
        /// The radius (m).
        radius: f64,
    },
    /// `semi_axes = [a, b]` > 0 along x and y, centred on the origin.
    Ellipse {
        /// `[a, b]`, the semi-axes along x and y (m).
        semi_axes: [f64; 2],
    },
    /// `size = [width, height]` > 0, centred on the origin, fillet radius `corner_radius` ≥ 0.
    Rectangle {
        /// `[width, height]` (m).
        size: [f64; 2],
        /// The fillet radius of the four corners (m; 0 for sharp corners).
        corner_radius: f64,
    },
    /// A simple polygon in either orientation, fillet radius `corner_radius` ≥ 0.
    Polygon {
        /// The vertices in order (m).
        vertices: Vec<[f64; 2]>,
        /// The fillet radius of every corner (m; 0 for sharp corners).
        corner_radius: f64,
    },
    /// SVG path data of one closed subpath, in metres, read literally in Σo.
    Path {
        /// The SVG path data.
        svg: String,
    },
}

impl ShapeSpec {
    /// The numbers of the shape in one flat list: circle `[radius]`, ellipse `[a, b]`,
    /// rectangle `[width, height, corner_radius]`, polygon `[x0, y0, x1, y1, …,
    /// corner_radius]`, path `[]` (see [`ShapeSpec::with_values`]).
    pub fn values(&self) -> Vec<f64> {
        match self {
            ShapeSpec::Circle { radius } => vec![*radius],
            ShapeSpec::Ellipse { semi_axes } => semi_axes.to_vec(),
            ShapeSpec::Rectangle {
                size,
                corner_radius,
            } => vec![size[0], size[1], *corner_radius],
            ShapeSpec::Polygon {
                vertices,
                corner_radius,
            } => vertices
                .iter()
                .flatten()
                .copied()
                .chain([*corner_radius])
                .collect(),
            ShapeSpec::Path { .. } => Vec::new(),
        }
    }

    /// The same kind of shape with the numbers `v` (in the order of
    /// [`ShapeSpec::values`]); numbers missing from `v` are kept.
    pub fn with_values(&self, v: &[f64]) -> ShapeSpec {
        let mut spec = self.clone();
        let at = |k: usize, old: f64| v.get(k).copied().unwrap_or(old);
        match &mut spec {
            ShapeSpec::Circle { radius } => *radius = at(0, *radius),
            ShapeSpec::Ellipse { semi_axes } => {
                *semi_axes = [at(0, semi_axes[0]), at(1, semi_axes[1])];
            }
            ShapeSpec::Rectangle {
                size,
                corner_radius,
            } => {
                *size = [at(0, size[0]), at(1, size[1])];
                *corner_radius = at(2, *corner_radius);
            }
            ShapeSpec::Polygon {
                vertices,
                corner_radius,
            } => {
                let n = vertices.len();
                for (k, p) in vertices.iter_mut().enumerate() {
                    *p = [at(2 * k, p[0]), at(2 * k + 1, p[1])];
                }
                *corner_radius = at(2 * n, *corner_radius);
            }
            ShapeSpec::Path { .. } => {}
        }
        spec
    }
}

/// The boundary at some `s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Location {
    /// A smooth point.
    Smooth(Surface),
    /// Within 1e-9 (in `s`) of a sharp corner: no normal (status `corner`). `point` is the
    /// boundary point at `s` itself.
    Corner {
        /// The boundary point at `s` (Σo, m).
        point: Vec2,
    },
}

impl Location {
    /// The boundary point (also at a corner).
    pub fn point(&self) -> Vec2 {
        match self {
            Location::Smooth(c) => c.point,
            Location::Corner { point } => *point,
        }
    }
}

/// Point, outward normal and signed curvature of the boundary, in Σo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// The boundary point (m).
    pub point: Vec2,
    /// Direction angle of the outward normal, in (−π, π].
    pub normal: f64,
    /// The outward unit normal `(cos normal, sin normal)`.
    pub n: Vec2,
    /// Signed curvature κo (1/m): > 0 convex, 0 straight, < 0 concave.
    pub curvature: f64,
}

/// Area, centroid and polar moment of inertia of the uniform shape, per unit areal density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Area (m²); mass = density × area.
    pub area: f64,
    /// Centroid in Σo (m).
    pub centroid: Vec2,
    /// `∫(|x − centroid|²) dA` (m⁴); the inertia about the centroid is density × this.
    pub polar_inertia: f64,
}

/// How an outline is read, beside its shape values (`[object.shape]` of `docs/scenario.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutlineOptions {
    /// `corner_angle` (rad, > 0): a junction where the tangent turns by more than this is a
    /// sharp corner; below it the junction is smooth (default [`CORNER_TURN`]).
    pub corner_angle: f64,
    /// `scale` (> 0, paths): metres per unit of the SVG data, applied to every length
    /// (coordinates and arc radii; default 1).
    pub scale: f64,
    /// `flip_y` (paths): the data is in SVG's y-down convention; y is negated after scaling
    /// (the whole path mirrored, arcs included), and the traversal is still counter-clockwise.
    pub flip_y: bool,
    /// Rectangles and polygons: every vertex has a fillet piece even where it has length 0
    /// (a swept `corner_radius` that is not the constant 0), so piece numbers do not change
    /// from point to point. The geometry is the same either way.
    pub keep_fillets: bool,
}

impl Default for OutlineOptions {
    fn default() -> Self {
        OutlineOptions {
            corner_angle: CORNER_TURN,
            scale: 1.0,
            flip_y: false,
            keep_fillets: false,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Form {
    Circle {
        r: f64,
    },
    Ellipse {
        a: f64,
        b: f64,
        curve: Box<Curve>,
    },
    Pieces {
        pieces: Vec<Piece>,
        /// Arc length at the start of each piece.
        starts: Vec<f64>,
        /// Pseudo-normal at the start of each piece (the mean of the outward normals of the
        /// two pieces meeting there, normalised): decides the side of a point nearest to it.
        pseudo: Vec<Vec2>,
        /// Bounds of each piece (to skip pieces farther than the best distance so far).
        boxes: Vec<(Vec2, Vec2)>,
        /// A bounding-volume hierarchy over `boxes` where there are more than
        /// [`BVH_MIN_PIECES`](bvh::BVH_MIN_PIECES) pieces (fewer are scanned in order).
        bvh: Option<Bvh>,
    },
}

/// A validated outline with everything precomputed (see the module header).
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    form: Form,
    perimeter: f64,
    /// `s` of every sharp corner, ascending in [0, 1).
    corners: Vec<f64>,
    /// The signed turn of the tangent (rad) at each of `corners`.
    corner_turns: Vec<f64>,
    /// The pieces as `outline` lists them (see [`PieceInfo`]).
    listed: Vec<PieceInfo>,
    /// For a rectangle or polygon: the listed piece of edge `K` (`vertices[K] → vertices[K+1]`).
    edges: Vec<usize>,
    mass: MassProperties,
    lo: Vec2,
    hi: Vec2,
    convex: bool,
}

/// Tangent turn (rad) above which a junction is a sharp corner (`docs/scenario.md#objectshape`: `corner_angle`,
/// default 1e-6 rad: CAD data of 9 significant digits has kinks of about 1e-7 rad, which are
/// smooth junctions). It is the default of `[object.shape] corner_angle`
/// ([`OutlineOptions::corner_angle`]).
pub const CORNER_TURN: f64 = 1e-6;
/// Smallest length (m) of an outline: every radius, semi-axis, size, edge and non-zero
/// `corner_radius`. With lengths in [`MIN_LENGTH`], [`MAX_LENGTH`] the area (∝ L²), the
/// perimeter, the polar moment (∝ L⁴) and the squared distances of the collision test stay
/// normal, finite numbers with hundreds of orders of magnitude to spare for the density and
/// mass they are multiplied by; outside it they overflow or underflow (a 1e-200 m ellipse has
/// a NaN curvature, a 1e160 m square a NaN centroid).
pub const MIN_LENGTH: f64 = 1e-30;
/// Largest length or coordinate magnitude (m) of an outline (see [`MIN_LENGTH`]).
pub const MAX_LENGTH: f64 = 1e30;
/// Distance in `s` from a sharp corner within which a point is a corner.
pub const CORNER_S: f64 = 1e-9;

impl Outline {
    /// The perimeter (m).
    pub fn perimeter(&self) -> f64 {
        self.perimeter
    }

    /// Area, centroid and polar inertia per unit density.
    pub fn mass_properties(&self) -> MassProperties {
        self.mass
    }

    /// `s` (in [0, 1)) of every sharp corner, ascending.
    pub fn corners(&self) -> &[f64] {
        &self.corners
    }

    /// The signed turn of the tangent (rad, > 0 to the left: a convex corner) at each of
    /// [`Outline::corners`], in the same order.
    pub fn corner_turns(&self) -> &[f64] {
        &self.corner_turns
    }

    /// The pieces in traversal order, numbered from the one that contains `s = 0` (see
    /// [`PieceInfo`]): `at = { piece = K, t }` refers to these.
    pub fn pieces(&self) -> &[PieceInfo] {
        &self.listed
    }

    /// The number of edges `at = { edge = K, t }` may name: a rectangle's 4, a polygon's
    /// vertex count; 0 for other shapes.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The listed piece of edge `k` ([`PieceRef::Edge`]), where there is one.
    pub fn edge_piece(&self, k: usize) -> Option<usize> {
        self.edges.get(k).copied()
    }

    /// The arc-length fraction `s ∈ [0, 1)` at the fraction `t ∈ [0, 1]` of the length of a
    /// piece or an edge, counter-clockwise (the `s` that `at = { piece | edge, t }` stands
    /// for). Allocation-free.
    #[inline]
    pub fn s_of(&self, on: PieceRef, t: f64) -> Result<f64, PieceRefError> {
        let piece = match on {
            PieceRef::Piece(k) => self.listed.get(k).ok_or(PieceRefError::NoPiece {
                piece: k,
                count: self.listed.len(),
            })?,
            PieceRef::Edge(k) => {
                let i = *self.edges.get(k).ok_or(PieceRefError::NoEdge {
                    edge: k,
                    count: self.edges.len(),
                })?;
                self.listed.get(i).ok_or(PieceRefError::NoPiece {
                    piece: i,
                    count: self.listed.len(),
                })?
            }
        };
        if !(0.0..=1.0).contains(&t) {
            return Err(PieceRefError::Outside { t });
        }
        let s = (piece.sigma + t * piece.length) / self.perimeter;
        Ok(if s >= 1.0 { s - 1.0 } else { s })
    }

    /// `s` (in [0, 1)) where each piece of the boundary starts (every junction of lines, arcs
    /// and curves, smooth or not), ascending; empty for a circle or an ellipse.
    pub fn junctions(&self) -> Vec<f64> {
        match &self.form {
            Form::Pieces { starts, .. } => starts.iter().map(|x| x / self.perimeter).collect(),
            _ => Vec::new(),
        }
    }

    /// Axis-aligned bounds `(min, max)` in Σo.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        (self.lo, self.hi)
    }

    /// Whether the outline is a circle or an ellipse (convex, with analytic distances).
    pub fn is_conic(&self) -> bool {
        !matches!(self.form, Form::Pieces { .. })
    }

    /// Whether the shape is known to be convex: circles, ellipses, and outlines of lines and
    /// fillets that only turn left (a path with curves counts as not known to be).
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    /// The radius, for a circle.
    pub fn circle_radius(&self) -> Option<f64> {
        match self.form {
            Form::Circle { r } => Some(r),
            _ => None,
        }
    }

    /// The semi-axes `(a, b)`, for an ellipse.
    pub fn ellipse_axes(&self) -> Option<(f64, f64)> {
        match self.form {
            Form::Ellipse { a, b, .. } => Some((a, b)),
            _ => None,
        }
    }

    /// The boundary at arc-length fraction `s` (wrapped into [0, 1)). No allocation.
    #[inline]
    pub fn at(&self, s: f64) -> Location {
        let mut s = if (0.0..1.0).contains(&s) {
            s
        } else {
            s - s.floor()
        };
        if s.is_nan() || s >= 1.0 {
            s = 0.0; // a tiny negative s rounds to 1, and NaN stays out of the tables
        }
        let surface = match &self.form {
            Form::Circle { r } => {
                let ang = TAU * s;
                let (sa, ca) = ang.sin_cos();
                let n = Vec2::new(ca, sa);
                Surface {
                    point: n * *r,
                    normal: if ang > PI { ang - TAU } else { ang },
                    n,
                    curvature: 1.0 / r,
                }
            }
            Form::Ellipse { a, b, curve } => {
                let (t, k) = curve.param_at(s * self.perimeter);
                let (pt, _, _) = curve.eval_in(k, t);
                let (ct, st) = (pt.x / a, pt.y / b);
                let (nx, ny) = (b * ct, a * st);
                let q = a * a * st * st + b * b * ct * ct;
                let len = (nx * nx + ny * ny).sqrt();
                Surface {
                    point: pt,
                    normal: angle_of(nx, ny),
                    n: Vec2::new(nx / len, ny / len),
                    curvature: a * b / (q * q.sqrt()),
                }
            }
            Form::Pieces { pieces, starts, .. } => {
                if self.near_corner(s) {
                    return Location::Corner {
                        point: self.point_on_pieces(pieces, starts, s),
                    };
                }
                let sigma = s * self.perimeter;
                let k = piece_index(starts, sigma, self.perimeter);
                let local = pieces[k].local((sigma - starts[k]).clamp(0.0, pieces[k].len()));
                let n = outward(local.tangent);
                Surface {
                    point: local.point,
                    normal: angle_of(n.x, n.y),
                    n,
                    curvature: local.curvature,
                }
            }
        };
        Location::Smooth(surface)
    }

    fn point_on_pieces(&self, pieces: &[Piece], starts: &[f64], s: f64) -> Vec2 {
        let sigma = s * self.perimeter;
        let k = piece_index(starts, sigma, self.perimeter);
        pieces[k]
            .local((sigma - starts[k]).clamp(0.0, pieces[k].len()))
            .point
    }

    #[inline]
    fn near_corner(&self, s: f64) -> bool {
        if self.corners.is_empty() {
            return false;
        }
        let i = self.corners.partition_point(|&c| c < s);
        let n = self.corners.len();
        let after = self.corners[i % n];
        let before = self.corners[(i + n - 1) % n];
        let d = |c: f64| {
            let x = (s - c).rem_euclid(1.0);
            x.min(1.0 - x)
        };
        d(after) <= CORNER_S || d(before) <= CORNER_S
    }

    /// Signed distance from `p` (Σo) to the boundary: negative inside, positive outside.
    /// No allocation.
    #[inline]
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        match &self.form {
            Form::Circle { r } => p.norm() - r,
            Form::Ellipse { a, b, .. } => ellipse_signed_distance(*a, *b, p),
            Form::Pieces {
                pieces,
                pseudo,
                boxes,
                bvh,
                ..
            } => {
                let n = pieces.len();
                let mut best = f64::INFINITY;
                let mut sign = 1.0;
                let visit = |k: usize, best: &mut f64, sign: &mut f64| {
                    let (lo, hi) = boxes[k];
                    if box_gap2(lo, hi, p) >= *best * *best {
                        return;
                    }
                    let f = pieces[k].nearest(p);
                    if f.dist < *best {
                        *best = f.dist;
                        let normal = match f.end {
                            None => f.normal,
                            Some(0) => pseudo[k],
                            Some(_) => pseudo[(k + 1) % n],
                        };
                        *sign = if (p - f.foot).dot(&normal) < 0.0 {
                            -1.0
                        } else {
                            1.0
                        };
                    }
                };
                match bvh {
                    None => (0..n).for_each(|k| visit(k, &mut best, &mut sign)),
                    Some(t) => {
                        // Depth-first, nearer child first; a balanced tree of up to 2^32
                        // pieces is at most 32 levels deep, so 64 entries never overflow.
                        let mut stack = [0u32; 64];
                        let mut top = 1;
                        while top > 0 {
                            top -= 1;
                            let (lo, hi, first, count) = t.nodes[stack[top] as usize];
                            if box_gap2(lo, hi, p) >= best * best {
                                continue;
                            }
                            if count > 0 {
                                for &k in &t.order[first as usize..(first + count) as usize] {
                                    visit(k as usize, &mut best, &mut sign);
                                }
                                continue;
                            }
                            let (a, b) = (first, first + 1);
                            let ga = box_gap2(t.nodes[a as usize].0, t.nodes[a as usize].1, p);
                            let gb = box_gap2(t.nodes[b as usize].0, t.nodes[b as usize].1, p);
                            let (near, far) = if ga <= gb { (a, b) } else { (b, a) };
                            if top + 2 <= stack.len() {
                                stack[top] = far;
                                stack[top + 1] = near;
                                top += 2;
                            }
                        }
                    }
                }
                sign * best
            }
        }
    }

    /// Whether `p` (Σo) is strictly inside.
    pub fn contains(&self, p: Vec2) -> bool {
        self.signed_distance(p) < 0.0
    }

    /// Distance from `p` (Σo) to the boundary.
    pub fn distance_to_boundary(&self, p: Vec2) -> f64 {
        self.signed_distance(p).abs()
    }

    /// Boundary points for drawing: `n` equally spaced values of `s` plus every junction of
    /// pieces, in order of `s`, starting at `s = 0` (not repeated at the end).
    pub fn polyline(&self, n: usize) -> Vec<Vec2> {
        let mut ss: Vec<f64> = (0..n.max(3)).map(|i| i as f64 / n.max(3) as f64).collect();
        if let Form::Pieces { starts, .. } = &self.form {
            ss.extend(starts.iter().map(|x| x / self.perimeter));
            ss.sort_by(f64::total_cmp);
            ss.dedup();
        }
        ss.into_iter().map(|s| self.at(s).point()).collect()
    }
}

/// The piece that contains arc length `sigma`: the last one starting at or before it, where
/// "at" allows four rounding units of the perimeter (so that at a junction the piece that starts
/// there is taken, even when `s · perimeter` rounds just below its start).
#[inline]
fn piece_index(starts: &[f64], sigma: f64, perimeter: f64) -> usize {
    let slack = 4.0 * f64::EPSILON * perimeter;
    starts.partition_point(|&x| x <= sigma + slack).max(1) - 1
}

/// The direction angle of `(x, y)` in (−π, π] (`atan2` gives −π for `(−1, −0)`).
#[inline]
fn angle_of(x: f64, y: f64) -> f64 {
    let a = y.atan2(x);
    if a == -PI {
        PI
    } else {
        a
    }
}

/// Signed distance from `p` to the ellipse `(x/a)² + (y/b)² = 1`: the foot point by the
/// evolute iteration of C. Kerbyson ("0xfaded", robust for every point, inside or out), then
/// polished by Newton's method on the eccentric anomaly; no trigonometric calls.
#[inline]
pub(crate) fn ellipse_signed_distance(a: f64, b: f64, p: Vec2) -> f64 {
    let (px, py) = (p.x.abs(), p.y.abs());
    let (mut tx, mut ty) = (
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    );
    let ab2 = a * a - b * b;
    for _ in 0..3 {
        let (x, y) = (a * tx, b * ty);
        let ex = ab2 * tx * tx * tx / a;
        let ey = -ab2 * ty * ty * ty / b;
        let (rx, ry) = (x - ex, y - ey);
        let (qx, qy) = (px - ex, py - ey);
        let r = (rx * rx + ry * ry).sqrt();
        let q = (qx * qx + qy * qy).sqrt().max(1e-300);
        tx = ((qx * r / q + ex) / a).clamp(0.0, 1.0);
        ty = ((qy * r / q + ey) / b).clamp(0.0, 1.0);
        let t = (tx * tx + ty * ty).sqrt();
        tx /= t;
        ty /= t;
    }
    // Newton on g(θ) = a s px − b c py − (a² − b²) s c with c = tx, s = ty.
    let (mut c, mut s) = (tx, ty);
    for _ in 0..2 {
        let g = a * s * px - b * c * py - ab2 * s * c;
        let gp = a * c * px + b * s * py - ab2 * (c * c - s * s);
        if gp <= 0.0 {
            break;
        }
        let d = -g / gp;
        let (sd, cd) = if d.abs() < 1e-4 {
            (
                d - d * d * d / 6.0,
                1.0 - 0.5 * d * d + d * d * d * d / 24.0,
            )
        } else {
            d.sin_cos()
        };
        let (c2, s2) = (c * cd - s * sd, s * cd + c * sd);
        if !(c2 >= 0.0 && s2 >= 0.0) {
            break;
        }
        c = c2;
        s = s2;
    }
    let (dx, dy) = (px - a * c, py - b * s);
    let dist = (dx * dx + dy * dy).sqrt();
    let inside = (px / a).powi(2) + (py / b).powi(2) < 1.0;
    if inside {
        -dist
    } else {
        dist
    }
}
