//! Object outlines (`[object.shape]` of SCENARIO.md): circle, ellipse, rectangle, polygon (both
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
//! runs of the internal pieces above, so listing them changes no number of [`Outline::at`].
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

mod curve;
mod piece;
mod quadrature;
mod simple;
mod svg;

use crate::geometry::{cross, Vec2};
use curve::{Curve, Param};
use piece::{outward, Piece};
use std::f64::consts::{PI, TAU};
use thiserror::Error;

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

/// Why a shape is rejected. Edge `i` runs from `vertices[i]` to `vertices[i+1]` (cyclically);
/// a rectangle's edges are right, top, left, bottom. [`ShapeError::key`] names the key of
/// `[object.shape]` that is wrong (with its index), for the scenario error's field path.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ShapeError {
    /// A size that must be finite and positive is not.
    #[error("must be finite and > 0 (got {value})")]
    NonPositive {
        /// The key, e.g. `radius` or `semi_axes[1]`.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A length outside [[`MIN_LENGTH`], [`MAX_LENGTH`]].
    #[error("{} m is outside the lengths an outline may have, {MIN_LENGTH:e} to {MAX_LENGTH:e} m{}: beyond them its area, perimeter, polar moment (∝ length⁴) and the squared distances of the collision test overflow or underflow", num(*value), if *field == "corner_radius" { " (or 0 for sharp corners)" } else { "" })]
    Magnitude {
        /// The key, e.g. `size[0]`.
        field: &'static str,
        /// Its value (m).
        value: f64,
    },
    /// `corner_radius` is negative or not finite.
    #[error("must be finite and ≥ 0 (got {value})")]
    NegativeCornerRadius {
        /// The value of `corner_radius`.
        value: f64,
    },
    /// A vertex coordinate is not finite or beyond ±[`MAX_LENGTH`].
    #[error("[{}, {}]: coordinates must be finite and within ±{MAX_LENGTH:e} m (beyond, the polar moment ∝ length⁴ and squared distances overflow)", num(*x), num(*y))]
    NonFiniteVertex {
        /// The index of the vertex.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
    },
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices (got {count})")]
    TooFewVertices {
        /// The number of vertices given.
        count: usize,
    },
    /// Two consecutive vertices coincide, or are closer than [`MIN_LENGTH`].
    #[error("edge {edge} (vertices[{edge}] → its successor) has length {} m (at least {MIN_LENGTH:e} m)", num(*length))]
    ZeroLengthEdge {
        /// The edge (from `vertices[edge]`).
        edge: usize,
        /// Its length (m).
        length: f64,
    },
    /// Two edges cross, touch or overlap.
    #[error("the polygon is not simple: edge {first} and edge {second} cross or touch at ({}, {})", num(point[0]), num(point[1]))]
    SelfIntersecting {
        /// The lower-numbered edge.
        first: usize,
        /// The other edge.
        second: usize,
        /// A point they share (the first found, sweeping from the smallest x).
        point: [f64; 2],
    },
    /// The outline with its fillets crosses or touches itself (the vertices alone do not).
    #[error("corner_radius {corner_radius}: with its fillets the outline crosses or touches itself at ({}, {})", num(point[0]), num(point[1]))]
    FilletCrossing {
        /// The value of `corner_radius` (m).
        corner_radius: f64,
        /// A point of the outline where it does.
        point: [f64; 2],
    },
    /// An edge is too short for the fillets at its two ends.
    #[error("corner_radius {corner_radius} is too large: edge {edge} has length {length:.6e} but its two fillets need {needed:.6e}")]
    FilletTooLarge {
        /// The edge.
        edge: usize,
        /// The value of `corner_radius` (m).
        corner_radius: f64,
        /// The edge's length (m).
        length: f64,
        /// The length its two fillets take (m).
        needed: f64,
    },
    /// The middle of edge 0 (the start point) lies on a fillet.
    #[error("corner_radius {corner_radius}: the start point, the middle of edge 0 (half length {half_length:.6e}), lies on a fillet that takes {setback:.6e} of the edge")]
    StartOnFillet {
        /// The value of `corner_radius` (m).
        corner_radius: f64,
        /// Half the length of edge 0 (m).
        half_length: f64,
        /// The length of edge 0 that a fillet takes (m).
        setback: f64,
    },
    /// The SVG path data does not parse.
    #[error("syntax error at character {position} (counted from 0; the text there: \"{near}\"): {message}")]
    SvgSyntax {
        /// The character position of the error in the path data, counted from 0.
        position: usize,
        /// What is wrong there.
        message: String,
        /// The path data from `position` on (at most 12 characters).
        near: String,
    },
    /// A coordinate or radius of the path beyond ±[`MAX_LENGTH`].
    #[error("segment {segment} (counted from 0) reaches {} m: coordinates and radii must be finite and within ±{MAX_LENGTH:e} m (beyond, the polar moment ∝ length⁴ and squared distances overflow)", num(*value))]
    SvgMagnitude {
        /// The segment (counted from 0 in the order of the data).
        segment: usize,
        /// The offending coordinate or radius (m).
        value: f64,
    },
    /// The subpath does not end with `Z` and does not return to its first point.
    #[error(
        "the path is open (no Z, and its end is {gap:.3e} m from its first point; allowed 1e-12)"
    )]
    OpenPath {
        /// The distance from the end to the first point (m).
        gap: f64,
    },
    /// A second subpath.
    #[error("only one closed subpath is allowed; a second one starts at character {position} (counted from 0)")]
    MultiPart {
        /// The character position where the second subpath starts.
        position: usize,
    },
    /// No segments (or only zero-length ones).
    #[error("the path has no segments of non-zero length")]
    EmptyPath,
    /// The closed path encloses (almost) no area.
    #[error("the path encloses no region: its signed area {} m² is at most 1e-12 of the square of its longest segment ({} m), as for a path that goes out and back along itself", num(*area), num(*scale))]
    ZeroArea {
        /// The signed area (m²).
        area: f64,
        /// The length of its longest segment (m).
        scale: f64,
    },
    /// The path crosses, touches or retraces itself.
    #[error("the path is not simple: it crosses or touches itself at ({}, {}), where segment {first} meets segment {second} (counted from 0 in the order of the data)", num(point[0]), num(point[1]))]
    PathNotSimple {
        /// The lower-numbered segment.
        first: usize,
        /// The other one (equal to `first` where a curve crosses itself).
        second: usize,
        /// The point (the first found, sweeping from the smallest x).
        point: [f64; 2],
    },
    /// A piece whose arc-length table cannot be built to 1e-12 of its length within a bounded
    /// number of panels (an ellipse or an SVG curve of extreme proportions).
    #[error("{what} is too extreme to tabulate its arc length to 1e-12 of the perimeter within {} panels{}", curve::MAX_PANELS, if *panels > 0 { format!(" (it needed more than {panels})") } else { " (its length is not a finite number)".to_owned() })]
    Untabulable {
        /// The key (`semi_axes`, `svg`).
        field: &'static str,
        /// What it is, for the message (`the ellipse [a, b]`, `segment 4`).
        what: String,
        /// The panels it needed (0: its length is not finite).
        panels: usize,
    },
    /// A derived quantity of the outline is not a finite positive number (a safety net behind
    /// the range checks above).
    #[error("the outline's {quantity} is {value:e}, not a finite positive number: the shape's lengths are too extreme to represent")]
    Degenerate {
        /// `area`, `perimeter` or `polar moment`.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
}

impl ShapeError {
    /// The key of `[object.shape]` that is wrong, with its index where it has one
    /// (`radius`, `semi_axes[1]`, `vertices[3]`, `corner_radius`, `svg`); `None` where the
    /// shape as a whole is (the field is then `object.shape`).
    pub fn key(&self) -> Option<String> {
        use ShapeError::*;
        Some(match self {
            NonPositive { field, .. } | Magnitude { field, .. } | Untabulable { field, .. } => {
                (*field).to_owned()
            }
            NegativeCornerRadius { .. }
            | FilletTooLarge { .. }
            | StartOnFillet { .. }
            | FilletCrossing { .. } => "corner_radius".to_owned(),
            NonFiniteVertex { vertex, .. } => format!("vertices[{vertex}]"),
            ZeroLengthEdge { edge, .. } => format!("vertices[{edge}]"),
            TooFewVertices { .. } | SelfIntersecting { .. } => "vertices".to_owned(),
            SvgSyntax { .. }
            | SvgMagnitude { .. }
            | OpenPath { .. }
            | MultiPart { .. }
            | EmptyPath
            | ZeroArea { .. }
            | PathNotSimple { .. } => "svg".to_owned(),
            Degenerate { .. } => return None,
        })
    }

    /// The field path of the key without an index (`object.shape.semi_axes`,
    /// `object.shape.vertices`, `object.shape`), for a grid point's `invalid_input`.
    pub fn field(&self) -> &'static str {
        match self
            .key()
            .as_deref()
            .map(|k| k.split('[').next().unwrap_or(k))
        {
            Some("radius") => "object.shape.radius",
            Some("semi_axes") => "object.shape.semi_axes",
            Some("size") => "object.shape.size",
            Some("vertices") => "object.shape.vertices",
            Some("corner_radius") => "object.shape.corner_radius",
            Some("svg") => "object.shape.svg",
            Some("corner_angle") => "object.shape.corner_angle",
            Some("scale") => "object.shape.scale",
            _ => "object.shape",
        }
    }
}

/// A number for a message: as Rust prints it between 1e-4 and 1e6 (`0.02`, `-1.5`), else in
/// scientific notation (`1e308`, not 309 digits; `1.4e-200`).
fn num(x: f64) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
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

/// How an outline is read, beside its shape values (`[object.shape]` of SCENARIO.md).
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

/// What a listed piece of an outline is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PieceKind {
    /// A straight piece (an edge of a polygon or a rectangle, an SVG `L`/`H`/`V`/`Z`).
    Line,
    /// A circular arc (a whole circle, or an SVG `A` with equal radii).
    Arc,
    /// The fillet of a rectangle's or polygon's corner (possibly of length 0).
    Fillet,
    /// An elliptical arc (a whole ellipse, or an SVG `A` with unequal radii).
    Ellipse,
    /// An SVG cubic Bézier (`C`/`S`).
    Cubic,
    /// An SVG quadratic Bézier (`Q`/`T`).
    Quadratic,
}

impl PieceKind {
    /// The name in `outline`'s output: `line`, `arc`, `fillet`, `ellipse`, `cubic`,
    /// `quadratic`.
    pub fn as_str(self) -> &'static str {
        match self {
            PieceKind::Line => "line",
            PieceKind::Arc => "arc",
            PieceKind::Fillet => "fillet",
            PieceKind::Ellipse => "ellipse",
            PieceKind::Cubic => "cubic",
            PieceKind::Quadratic => "quadratic",
        }
    }
}

/// One piece of an outline as `graspopt outline` lists it and `at = { piece = K, t }` names
/// it: a polygon's or rectangle's edge (the straight part between its fillets) or fillet, one
/// segment of SVG data, or the whole circle or ellipse. Σo, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PieceInfo {
    /// What it is.
    pub kind: PieceKind,
    /// Arc length (m) from `s = 0` to its start, in [0, perimeter).
    pub sigma: f64,
    /// Its length (m; 0 for a fillet of radius 0).
    pub length: f64,
    /// `s` at its start and end, in [0, 1]; the start is larger for the piece that wraps
    /// through `s = 0` (a polygon's edge 0); a piece that ends at the start point ends at 1.
    pub s: [f64; 2],
    /// Its first point (counter-clockwise).
    pub start: Vec2,
    /// Its last point.
    pub end: Vec2,
}

impl PieceInfo {
    /// The one piece of a circle or an ellipse, from `s = 0` at `start` all the way round.
    fn whole(kind: PieceKind, length: f64, start: Vec2) -> PieceInfo {
        PieceInfo {
            kind,
            sigma: 0.0,
            length,
            s: [0.0, 1.0],
            start,
            end: start,
        }
    }
}

/// A run of `count` internal pieces from `first` (cyclically) that is one listed piece; with
/// `count = 0` a piece of length 0 at the start of piece `first` (at the end where `first` is
/// past the last).
#[derive(Clone, Copy, Debug)]
struct Span {
    kind: PieceKind,
    first: usize,
    count: usize,
}

impl Span {
    fn info(&self, pieces: &[Piece], starts: &[f64], perimeter: f64) -> PieceInfo {
        let n = pieces.len();
        let sigma = starts.get(self.first).copied().unwrap_or(perimeter);
        let (start, end) = if self.count == 0 {
            let p = match pieces.get(self.first) {
                Some(p) => p.ends().0,
                None => pieces.last().map_or(Vec2::zeros(), |p| p.ends().1),
            };
            (p, p)
        } else {
            let last = (self.first + self.count - 1) % n;
            (pieces[self.first % n].ends().0, pieces[last].ends().1)
        };
        let length: f64 = (0..self.count)
            .map(|i| pieces[(self.first + i) % n].len())
            .sum();
        let s0 = sigma / perimeter;
        let end_sigma = sigma + length;
        let s1 = if end_sigma > perimeter {
            (end_sigma - perimeter) / perimeter
        } else {
            end_sigma / perimeter
        };
        PieceInfo {
            kind: self.kind,
            sigma: if s0 >= 1.0 { 0.0 } else { sigma },
            length,
            s: [if s0 >= 1.0 { 0.0 } else { s0 }, s1],
            start,
            end,
        }
    }
}

/// A piece or an edge named by `at = { piece = K, t }` or `at = { edge = K, t }`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PieceRef {
    /// Listed piece `K` ([`Outline::pieces`]).
    Piece(usize),
    /// Edge `K` of a rectangle (0 right, 1 top, 2 left, 3 bottom) or a polygon
    /// (`vertices[K] → vertices[K+1]`): the straight part between its fillets.
    Edge(usize),
}

/// Why `at = { piece | edge, t }` names no place on an outline.
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum PieceRefError {
    /// `piece = K` beyond the outline's pieces.
    #[error("piece {piece} does not exist: the outline has {count} pieces, 0 to {}", count.saturating_sub(1))]
    NoPiece {
        /// The piece named.
        piece: usize,
        /// How many there are.
        count: usize,
    },
    /// `edge = K` beyond the edges, or on a shape without edges.
    #[error("{}", if *count == 0 { format!("edge {edge}: only a rectangle or a polygon has edges (name a piece of `graspopt outline` with `piece`)") } else { format!("edge {edge} does not exist: the shape has {count} edges, 0 to {}", count - 1) })]
    NoEdge {
        /// The edge named.
        edge: usize,
        /// How many there are (0 for a circle, an ellipse or a path).
        count: usize,
    },
    /// `t` outside [0, 1].
    #[error("t = {t} is outside [0, 1] (the fraction of the piece's length)")]
    Outside {
        /// The value.
        t: f64,
    },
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
        /// [`BVH_MIN_PIECES`] pieces (fewer are scanned in order).
        bvh: Option<Bvh>,
    },
}

/// Outlines with more pieces than this get a [`Bvh`] for their signed distance.
const BVH_MIN_PIECES: usize = 64;

/// A bounding-volume hierarchy over the pieces' boxes: nodes split at the median of the longer
/// side of their box, leaves of at most 4 pieces. A signed-distance query visits the nearer
/// child first and skips every node whose box is farther than the best distance so far, so it
/// costs O(log n) pieces for a query near an outline of n pieces (instead of n box tests).
#[derive(Clone, Debug, PartialEq)]
struct Bvh {
    /// `(lo, hi, first, count)`: a leaf holds `order[first..first + count]`; an inner node
    /// (`count == 0`) has its children at `first` and `first + 1`.
    nodes: Vec<(Vec2, Vec2, u32, u32)>,
    /// Piece indices, grouped by leaf.
    order: Vec<u32>,
}

impl Bvh {
    fn new(boxes: &[(Vec2, Vec2)]) -> Bvh {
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
fn box_gap2(lo: Vec2, hi: Vec2, p: Vec2) -> f64 {
    (lo - p).sup(&(p - hi)).sup(&Vec2::zeros()).norm_squared()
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

/// Tangent turn (rad) above which a junction is a sharp corner (SCENARIO.md: `corner_angle`,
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

/// A length that must be positive and within [[`MIN_LENGTH`], [`MAX_LENGTH`]].
fn positive(field: &'static str, value: f64) -> Result<f64, ShapeError> {
    if !(value.is_finite() && value > 0.0) {
        Err(ShapeError::NonPositive { field, value })
    } else if !(MIN_LENGTH..=MAX_LENGTH).contains(&value) {
        Err(ShapeError::Magnitude { field, value })
    } else {
        Ok(value)
    }
}

/// A `corner_radius`: 0, or a length within [[`MIN_LENGTH`], [`MAX_LENGTH`]].
fn fillet_radius(value: f64) -> Result<f64, ShapeError> {
    if !(value.is_finite() && value >= 0.0) {
        Err(ShapeError::NegativeCornerRadius { value })
    } else if value != 0.0 && !(MIN_LENGTH..=MAX_LENGTH).contains(&value) {
        Err(ShapeError::Magnitude {
            field: "corner_radius",
            value,
        })
    } else {
        Ok(value)
    }
}

/// The table of an ellipse or a curve, its failure named by `field` and `what`.
fn table(
    param: Param,
    min_panels: usize,
    field: &'static str,
    what: impl FnOnce() -> String,
) -> Result<Curve, ShapeError> {
    Curve::new(param, min_panels).map_err(|e| ShapeError::Untabulable {
        field,
        what: what(),
        panels: match e {
            curve::TableError::NotFinite => 0,
            curve::TableError::TooExtreme { panels } => panels,
        },
    })
}

impl Outline {
    /// Validates `spec` and precomputes its tables.
    pub fn new(spec: &ShapeSpec) -> Result<Outline, ShapeError> {
        Outline::with_options(spec, &OutlineOptions::default())
    }

    /// [`Outline::new`] read with `options` (`[object.shape] corner_angle`, `scale`,
    /// `flip_y`, and whether fillets of zero length stay pieces).
    pub fn with_options(spec: &ShapeSpec, options: &OutlineOptions) -> Result<Outline, ShapeError> {
        let o = options;
        for (field, value) in [("corner_angle", o.corner_angle), ("scale", o.scale)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ShapeError::NonPositive { field, value });
            }
        }
        match spec {
            ShapeSpec::Circle { radius } => {
                let r = positive("radius", *radius)?;
                Outline::guarded(Outline {
                    form: Form::Circle { r },
                    perimeter: TAU * r,
                    corners: Vec::new(),
                    corner_turns: Vec::new(),
                    listed: vec![PieceInfo::whole(PieceKind::Arc, TAU * r, Vec2::new(r, 0.0))],
                    edges: Vec::new(),
                    mass: MassProperties {
                        area: PI * r * r,
                        centroid: Vec2::zeros(),
                        polar_inertia: 0.5 * PI * r.powi(4),
                    },
                    lo: Vec2::new(-r, -r),
                    hi: Vec2::new(r, r),
                    convex: true,
                })
            }
            ShapeSpec::Ellipse { semi_axes } => {
                let a = positive("semi_axes[0]", semi_axes[0])?;
                let b = positive("semi_axes[1]", semi_axes[1])?;
                // 0.02 rad panels, halved towards the ends of the major axis where the
                // integrand is nearly singular (`curve.rs`): O(log(a/b)) panels, not O(a/b).
                let curve = table(Param::Ellipse { a, b }, 64, "semi_axes", || {
                    format!(
                        "the ellipse [{a:e}, {b:e}] (aspect ratio {:.3e})",
                        a.max(b) / a.min(b)
                    )
                })?;
                Outline::guarded(Outline {
                    perimeter: curve.length(),
                    listed: vec![PieceInfo::whole(
                        PieceKind::Ellipse,
                        curve.length(),
                        Vec2::new(a, 0.0),
                    )],
                    form: Form::Ellipse {
                        a,
                        b,
                        curve: Box::new(curve),
                    },
                    corners: Vec::new(),
                    corner_turns: Vec::new(),
                    edges: Vec::new(),
                    mass: MassProperties {
                        area: PI * a * b,
                        centroid: Vec2::zeros(),
                        polar_inertia: 0.25 * PI * a * b * (a * a + b * b),
                    },
                    lo: Vec2::new(-a, -b),
                    hi: Vec2::new(a, b),
                    convex: true,
                })
            }
            ShapeSpec::Rectangle {
                size,
                corner_radius,
            } => {
                let w = positive("size[0]", size[0])?;
                let h = positive("size[1]", size[1])?;
                let (x, y) = (0.5 * w, 0.5 * h);
                let v = [[x, -y], [x, y], [-x, y], [-x, -y]];
                Outline::polygon(&v, *corner_radius, o)
            }
            ShapeSpec::Polygon {
                vertices,
                corner_radius,
            } => Outline::polygon(vertices, *corner_radius, o),
            ShapeSpec::Path { svg } => {
                let units = svg::Units {
                    scale: o.scale,
                    flip_y: o.flip_y,
                };
                let svg::Parsed {
                    segs,
                    numbers,
                    quadratic,
                } = svg::parse(svg, units)?;
                // Signed area and size from the raw segments (no arc-length tables yet).
                let area: f64 = segs
                    .iter()
                    .map(|s| match *s {
                        svg::Seg::Line(a, b) => piece::line_moments(a, b)[0],
                        svg::Seg::Cubic(p) => {
                            piece::param_moments(&Param::Cubic { p }, Vec2::zeros())[0]
                        }
                        svg::Seg::Arc { c, r, a0, sweep } => {
                            Piece::arc(c, r, a0, sweep).moments_about(Vec2::zeros())[0]
                        }
                        svg::Seg::EllipseArc { .. } => {
                            piece::param_moments(&ellipse_arc_param(s), Vec2::zeros())[0]
                        }
                    })
                    .sum();
                let scale = segs
                    .iter()
                    .map(|s| match *s {
                        svg::Seg::Line(a, b) => (b - a).norm(),
                        svg::Seg::Cubic(p) => Param::Cubic { p }.scale(),
                        svg::Seg::Arc { r, .. } => 2.0 * r,
                        svg::Seg::EllipseArc { rx, ry, .. } => 2.0 * rx.max(ry),
                    })
                    .fold(0.0, f64::max);
                if area.is_nan() || area.abs() <= 1e-12 * scale * scale {
                    return Err(ShapeError::ZeroArea { area, scale });
                }
                // Simple outlines only (the fixture designer's contract), before any table.
                simple::check_path(&segs).map_err(|(i, j, point)| {
                    let (a, b) = (numbers[i], numbers[j]);
                    ShapeError::PathNotSimple {
                        first: a.min(b),
                        second: a.max(b),
                        point: [point.x, point.y],
                    }
                })?;
                // A cusp inside a cubic (its derivative vanishes: the tangent turns by π) becomes
                // a junction of two cubics, so that it is a corner like any other.
                let mut numbered: Vec<(svg::Seg, usize)> = Vec::with_capacity(segs.len());
                for (seg, k) in segs.into_iter().zip(numbers) {
                    match seg {
                        svg::Seg::Cubic(p) => match cubic_cusp(&p) {
                            Some(t) => {
                                let (a, b) = split_cubic(&p, t);
                                numbered.push((svg::Seg::Cubic(a), k));
                                numbered.push((svg::Seg::Cubic(b), k));
                            }
                            None => numbered.push((seg, k)),
                        },
                        _ => numbered.push((seg, k)),
                    }
                }
                if area < 0.0 {
                    numbered.reverse();
                    numbered.iter_mut().for_each(|(s, _)| *s = s.reversed());
                }
                let pieces = numbered
                    .iter()
                    .map(|(s, k)| seg_piece(s, *k))
                    .collect::<Result<Vec<_>, _>>()?;
                // One listed piece per segment of the data (an arc split into quarter turns,
                // a cubic split at its cusp: still one), in traversal order.
                let mut spans: Vec<Span> = Vec::new();
                for (i, (seg, k)) in numbered.iter().enumerate() {
                    match spans.last_mut() {
                        Some(last) if numbered[last.first].1 == *k => last.count += 1,
                        _ => spans.push(Span {
                            kind: match seg {
                                svg::Seg::Line(..) => PieceKind::Line,
                                svg::Seg::Arc { .. } => PieceKind::Arc,
                                svg::Seg::EllipseArc { .. } => PieceKind::Ellipse,
                                svg::Seg::Cubic(_) if quadratic.get(*k) == Some(&true) => {
                                    PieceKind::Quadratic
                                }
                                svg::Seg::Cubic(_) => PieceKind::Cubic,
                            },
                            first: i,
                            count: 1,
                        }),
                    }
                }
                Outline::guarded(Outline::from_pieces(pieces, &spans, o.corner_angle))
            }
        }
    }

    fn polygon(
        vertices: &[[f64; 2]],
        corner_radius: f64,
        options: &OutlineOptions,
    ) -> Result<Outline, ShapeError> {
        let n = vertices.len();
        if n < 3 {
            return Err(ShapeError::TooFewVertices { count: n });
        }
        for (i, v) in vertices.iter().enumerate() {
            if !(v[0].abs() <= MAX_LENGTH && v[1].abs() <= MAX_LENGTH) {
                return Err(ShapeError::NonFiniteVertex {
                    vertex: i,
                    x: v[0],
                    y: v[1],
                });
            }
        }
        let corner_radius = fillet_radius(corner_radius)?;
        let v: Vec<Vec2> = vertices.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        for i in 0..n {
            let d = v[(i + 1) % n] - v[i];
            // `hypot`: the length of a 1e-200 m edge is not 0 (its square would be).
            let length = d.x.hypot(d.y);
            if length.is_nan() || length < MIN_LENGTH {
                return Err(ShapeError::ZeroLengthEdge { edge: i, length });
            }
        }
        // Simple polygons only: an O(n log n) sweep (`simple.rs`).
        if let Err((i, j, point)) = simple::check_polygon(&v) {
            return Err(ShapeError::SelfIntersecting {
                first: i.min(j),
                second: i.max(j),
                point: [point.x, point.y],
            });
        }
        // Turn at vertex i (from edge i−1 to edge i), as given; its magnitude fixes the fillet.
        let turn = |i: usize| {
            let d0 = v[i] - v[(i + n - 1) % n];
            let d1 = v[(i + 1) % n] - v[i];
            cross(d0, d1).atan2(d0.dot(&d1))
        };
        let setback: Vec<f64> = (0..n)
            .map(|i| corner_radius * (0.5 * turn(i).abs()).tan())
            .collect();
        for i in 0..n {
            let length = (v[(i + 1) % n] - v[i]).norm();
            let needed = setback[i] + setback[(i + 1) % n];
            if needed > length * (1.0 + 1e-12) {
                return Err(ShapeError::FilletTooLarge {
                    edge: i,
                    corner_radius,
                    length,
                    needed,
                });
            }
        }
        let half = 0.5 * (v[1] - v[0]).norm();
        let worst = setback[0].max(setback[1]);
        if worst > half * (1.0 + 1e-12) {
            return Err(ShapeError::StartOnFillet {
                corner_radius,
                half_length: half,
                setback: worst,
            });
        }
        // Counter-clockwise order with edge 0 first: as given, or v1, v0, v_{n−1}, …, v2.
        let signed: f64 = (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum();
        let order: Vec<usize> = if signed > 0.0 {
            (0..n).collect()
        } else {
            (0..n).map(|k| (n + 1 - k) % n).collect()
        };
        let w: Vec<Vec2> = order.iter().map(|&i| v[i]).collect();
        let d: Vec<f64> = order.iter().map(|&i| setback[i]).collect();
        let scale = (0..n)
            .map(|i| (w[(i + 1) % n] - w[i]).norm())
            .fold(0.0, f64::max);
        let tiny = 1e-14 * scale;
        let mut pieces = Vec::with_capacity(2 * n + 1);
        // The listed pieces: edge k's line (counter-clockwise edge k), then the fillet at its
        // end (where fillets are pieces: a non-zero corner_radius, or a swept one).
        let fillets = corner_radius > 0.0 || options.keep_fillets;
        let mut spans: Vec<Span> = Vec::with_capacity(2 * n);
        let mid = 0.5 * (w[0] + w[1]);
        let push_line = |pieces: &mut Vec<Piece>, a: Vec2, b: Vec2| {
            if (b - a).norm() > tiny {
                pieces.push(Piece::line(a, b));
            }
        };
        let span = |pieces: &Vec<Piece>, kind: PieceKind, before: usize| Span {
            kind,
            first: before,
            count: pieces.len() - before,
        };
        for k in 0..n {
            let (a, b) = (w[k], w[(k + 1) % n]);
            let u = (b - a).normalize();
            let from = if k == 0 { mid } else { a + u * d[k] };
            let t1 = b - u * d[(k + 1) % n];
            let before = pieces.len();
            push_line(&mut pieces, from, t1);
            spans.push(span(&pieces, PieceKind::Line, before));
            // The fillet at b.
            let j = (k + 1) % n;
            let next = (w[(j + 1) % n] - b).normalize();
            let delta = cross(u, next).atan2(u.dot(&next));
            let before = pieces.len();
            if corner_radius > 0.0 && delta.abs() > 0.0 && d[j] > 0.0 {
                let left = Vec2::new(-u.y, u.x);
                let c = t1 + left * (corner_radius * delta.signum());
                let e = t1 - c;
                pieces.push(Piece::arc(c, corner_radius, e.y.atan2(e.x), delta));
            }
            if fillets {
                spans.push(span(&pieces, PieceKind::Fillet, before));
            }
        }
        let before = pieces.len();
        push_line(&mut pieces, w[0] + (w[1] - w[0]).normalize() * d[0], mid);
        // Edge 0 is one listed piece that wraps through s = 0: its last part, then its first.
        let tail = pieces.len() - before;
        if tail > 0 {
            spans[0] = Span {
                kind: PieceKind::Line,
                first: before,
                count: spans[0].count + tail,
            };
        }
        if corner_radius > 0.0 {
            // The fillets replace the corners: the outline they make must still be simple.
            let segs: Vec<svg::Seg> = pieces.iter().filter_map(Piece::as_seg).collect();
            if let Err((_, _, point)) = simple::check_path(&segs) {
                return Err(ShapeError::FilletCrossing {
                    corner_radius,
                    point: [point.x, point.y],
                });
            }
        }
        let mut outline = Outline::from_pieces(pieces, &spans, options.corner_angle);
        // Edge K of the data is counter-clockwise edge K, or (n − K) mod n for a clockwise list.
        let per_edge = if fillets { 2 } else { 1 };
        outline.edges = (0..n)
            .map(|k| per_edge * if signed > 0.0 { k } else { (n - k) % n })
            .collect();
        Outline::guarded(outline)
    }

    /// The outline if its derived quantities are finite and positive (a safety net behind the
    /// range checks of the shape values).
    fn guarded(o: Outline) -> Result<Outline, ShapeError> {
        let m = o.mass;
        for (quantity, value) in [
            ("perimeter", o.perimeter),
            ("area", m.area),
            ("polar moment", m.polar_inertia),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ShapeError::Degenerate { quantity, value });
            }
        }
        for (quantity, value) in [
            ("centroid", m.centroid.x),
            ("centroid", m.centroid.y),
            ("bounds", o.lo.x),
            ("bounds", o.lo.y),
            ("bounds", o.hi.x),
            ("bounds", o.hi.y),
        ] {
            if !value.is_finite() {
                return Err(ShapeError::Degenerate { quantity, value });
            }
        }
        Ok(o)
    }

    /// The outline of `pieces` (counter-clockwise, starting at `s = 0`), listed as `spans`
    /// (runs of pieces, cyclically; the first contains `s = 0`), with the sharp corners where
    /// the tangent turns by more than `corner_angle`.
    fn from_pieces(pieces: Vec<Piece>, spans: &[Span], corner_angle: f64) -> Outline {
        let n = pieces.len();
        let mut starts = Vec::with_capacity(n);
        let mut acc = 0.0;
        for p in &pieces {
            starts.push(acc);
            acc += p.len();
        }
        let perimeter = acc;
        let mut pseudo = Vec::with_capacity(n);
        let mut corners = Vec::new();
        let mut corner_turns = Vec::new();
        for k in 0..n {
            let (t_in, _) = pieces[k].end_tangents();
            let (_, t_prev) = pieces[(k + n - 1) % n].end_tangents();
            let sum = outward(t_prev) + outward(t_in);
            pseudo.push(if sum.norm() > 0.0 {
                sum.normalize()
            } else {
                outward(t_in)
            });
            let turn = cross(t_prev, t_in).atan2(t_prev.dot(&t_in));
            if turn.abs() > corner_angle {
                corners.push(starts[k] / perimeter);
                corner_turns.push(turn);
            }
        }
        let moments_about = |o: Vec2| {
            let mut m = [0.0; 4];
            for p in &pieces {
                let pm = p.moments_about(o);
                (0..4).for_each(|i| m[i] += pm[i]);
            }
            m
        };
        let mut m = moments_about(Vec2::zeros());
        let mut lo = Vec2::repeat(f64::INFINITY);
        let mut hi = Vec2::repeat(f64::NEG_INFINITY);
        for p in &pieces {
            let (l, h) = p.bounds();
            lo = lo.inf(&l);
            hi = hi.sup(&h);
        }
        let mut centroid = Vec2::new(m[1] / m[0], m[2] / m[0]);
        let mut polar = m[3] - m[0] * centroid.norm_squared();
        // Far from Σo's origin (relative to its size) the polar moment about the centroid is a
        // small difference of large numbers: take the moments about the centroid found.
        let lost = m[0] * centroid.norm_squared();
        if (lost.is_nan() || polar.is_nan() || lost > 1e3 * polar)
            && centroid.x.is_finite()
            && centroid.y.is_finite()
        {
            let o = centroid;
            m = moments_about(o);
            let local = Vec2::new(m[1] / m[0], m[2] / m[0]);
            centroid = o + local;
            polar = m[3] - m[0] * local.norm_squared();
        }
        let boxes: Vec<(Vec2, Vec2)> = pieces.iter().map(|p| p.bounds()).collect();
        let bvh = (pieces.len() > BVH_MIN_PIECES).then(|| Bvh::new(&boxes));
        // Convex: no curves, no reflex fillet, every junction turning left (or straight).
        let convex = pieces.iter().all(|p| match p {
            Piece::Line { .. } => true,
            Piece::Arc { sweep, .. } => *sweep > 0.0,
            Piece::Curve(_) => false,
        }) && (0..n).all(|k| {
            let (_, t_prev) = pieces[(k + n - 1) % n].end_tangents();
            let (t_in, _) = pieces[k].end_tangents();
            cross(t_prev, t_in) >= -1e-15
        });
        let listed = spans
            .iter()
            .map(|sp| sp.info(&pieces, &starts, perimeter))
            .collect();
        Outline {
            form: Form::Pieces {
                pieces,
                starts,
                pseudo,
                boxes,
                bvh,
            },
            perimeter,
            corners,
            corner_turns,
            listed,
            edges: Vec::new(),
            mass: MassProperties {
                area: m[0],
                centroid,
                polar_inertia: polar,
            },
            lo,
            hi,
            convex,
        }
    }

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

/// The piece of a raw SVG segment (`number`: its number in the data, for an error).
fn seg_piece(s: &svg::Seg, number: usize) -> Result<Piece, ShapeError> {
    let what = || format!("segment {number} (counted from 0)");
    Ok(match *s {
        svg::Seg::Line(a, b) => Piece::line(a, b),
        svg::Seg::Cubic(p) => Piece::Curve(Box::new(table(Param::Cubic { p }, 8, "svg", what)?)),
        svg::Seg::Arc { c, r, a0, sweep } => Piece::arc(c, r, a0, sweep),
        svg::Seg::EllipseArc { dtheta, .. } => {
            let panels = ((dtheta.abs() / 0.05).ceil() as usize).max(4);
            Piece::Curve(Box::new(table(ellipse_arc_param(s), panels, "svg", what)?))
        }
    })
}

/// The parameter in (1e-9, 1 − 1e-9) where the cubic `p` has a cusp: its derivative
/// `3 [(1−t)² d0 + 2(1−t)t d1 + t² d2]` vanishes (to 1e-9 of `|d0| + |d1| + |d2|`). Candidates
/// are the roots of either component's quadratic.
fn cubic_cusp(p: &[Vec2; 4]) -> Option<f64> {
    let (d0, d1, d2) = (p[1] - p[0], p[2] - p[1], p[3] - p[2]);
    let scale = d0.norm() + d1.norm() + d2.norm();
    let a = d0 - d1 * 2.0 + d2;
    let b = (d1 - d0) * 2.0;
    let speed = |t: f64| (a * (t * t) + b * t + d0).norm();
    let mut best: Option<(f64, f64)> = None;
    for k in 0..2 {
        let (qa, qb, qc) = (a[k], b[k], d0[k]);
        let roots: [Option<f64>; 2] = if qa.abs() <= 1e-12 * scale {
            [(qb.abs() > 1e-12 * scale).then(|| -qc / qb), None]
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                [None, None]
            } else {
                let r = disc.sqrt();
                [Some((-qb - r) / (2.0 * qa)), Some((-qb + r) / (2.0 * qa))]
            }
        };
        for t in roots.into_iter().flatten() {
            if t > 1e-9 && t < 1.0 - 1e-9 {
                let v = speed(t);
                if v <= 1e-9 * scale && best.is_none_or(|(_, w)| v < w) {
                    best = Some((t, v));
                }
            }
        }
    }
    best.map(|(t, _)| t)
}

/// The cubic `p` split at `t` (de Casteljau): the pieces before and after.
fn split_cubic(p: &[Vec2; 4], t: f64) -> ([Vec2; 4], [Vec2; 4]) {
    let lerp = |a: Vec2, b: Vec2| a + (b - a) * t;
    let (q0, q1, q2) = (lerp(p[0], p[1]), lerp(p[1], p[2]), lerp(p[2], p[3]));
    let (r0, r1) = (lerp(q0, q1), lerp(q1, q2));
    let m = lerp(r0, r1);
    ([p[0], q0, r0, m], [m, r1, q2, p[3]])
}

/// The [`Param::EllipseArc`] of an elliptical SVG arc (any other segment gives a dummy).
fn ellipse_arc_param(s: &svg::Seg) -> Param {
    match *s {
        svg::Seg::EllipseArc {
            c,
            rx,
            ry,
            phi,
            theta0,
            dtheta,
        } => Param::EllipseArc {
            c,
            rx,
            ry,
            rot: phi.sin_cos(),
            theta0,
            dir: if dtheta < 0.0 { -1.0 } else { 1.0 },
            span: dtheta.abs(),
        },
        _ => Param::Cubic {
            p: [Vec2::zeros(); 4],
        },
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
