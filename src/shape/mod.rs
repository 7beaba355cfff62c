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
//!
//! **Accuracy.** Circles, lines and fillet arcs are evaluated in closed form. An ellipse and a
//! Bézier are parametric curves whose arc length is tabulated once (adaptive Gauss–Legendre
//! panels, see `curve.rs`) and inverted by Newton's method on Gauss–Legendre quadrature, to
//! about 1e-15 of the perimeter; per panel that inverse is also fitted once by a Chebyshev
//! interpolant, kept only where it agrees with Newton to 1e-14 of the length, so that a call
//! usually costs one polynomial evaluation (Newton is the fallback). Area, centroid and inertia are exact for
//! circles, ellipses, polygons and fillets, and by Green's theorem with an (exact) 8-point rule
//! for cubics.
//!
//! **Where pieces meet.** With a continuous tangent, the piece that starts there gives the
//! curvature. Where the tangent turns by more than 1e-9 rad the junction is a sharp corner and
//! every `s` within 1e-9 of it is [`Location::Corner`].
//!
//! **Cost.** Construction is the expensive part (an ellipse ≈ 300 panels, each fitted with
//! ~25 Newton solves: a fraction of a millisecond), so build once per scenario; a shape value
//! that depends on a sweep variable rebuilds per point. `at`, `signed_distance` allocate nothing.
//!
//! Not covered: cusps inside a single Bézier segment are not detected as corners;
//! self-intersection is checked for polygons (and rectangles) only, not for SVG paths. An SVG
//! arc `A` with equal radii is an exact circular arc; one with unequal radii is followed as
//! cubic Béziers within 1e-15 of its larger radius (see `svg.rs`).

mod curve;
mod piece;
mod quadrature;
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

/// Why a shape is rejected. Edge `i` runs from `vertices[i]` to `vertices[i+1]` (cyclically);
/// a rectangle's edges are right, top, left, bottom.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ShapeError {
    /// A size that must be finite and positive is not.
    #[error("{field} must be finite and > 0 (got {value})")]
    NonPositive {
        /// The key, e.g. `radius`.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// `corner_radius` is negative or not finite.
    #[error("corner_radius must be finite and ≥ 0 (got {value})")]
    NegativeCornerRadius {
        /// The value of `corner_radius`.
        value: f64,
    },
    /// A vertex coordinate is not finite.
    #[error("vertices[{vertex}] is not finite (got [{x}, {y}])")]
    NonFiniteVertex {
        /// The index of the vertex.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
    },
    /// Fewer than three vertices.
    #[error("vertices: a polygon needs at least 3 vertices (got {count})")]
    TooFewVertices {
        /// The number of vertices given.
        count: usize,
    },
    /// Two consecutive vertices coincide.
    #[error("vertices: edge {edge} (vertices[{edge}] → its successor) has zero length")]
    ZeroLengthEdge {
        /// The edge (from `vertices[edge]`).
        edge: usize,
    },
    /// Two edges cross, touch or overlap.
    #[error("vertices: the polygon is not simple: edge {first} and edge {second} intersect")]
    SelfIntersecting {
        /// The lower-numbered edge.
        first: usize,
        /// The other edge.
        second: usize,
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
    /// kurbo could not parse the SVG path data.
    #[error("svg: syntax error at character {position} (near \"{near}\"): {message}")]
    SvgSyntax {
        /// The character position of the error in the path data.
        position: usize,
        /// kurbo's message.
        message: String,
        /// The path data around `position`.
        near: String,
    },
    /// The subpath does not end with `Z` and does not return to its first point.
    #[error("svg: the path is open (no Z, and its end is {gap:.3e} m from its first point; allowed 1e-12)")]
    OpenPath {
        /// The distance from the end to the first point (m).
        gap: f64,
    },
    /// A second subpath.
    #[error(
        "svg: only one closed subpath is allowed; a second one starts at character {position}"
    )]
    MultiPart {
        /// The character position where the second subpath starts.
        position: usize,
    },
    /// No segments (or only zero-length ones).
    #[error("svg: the path has no segments of non-zero length")]
    EmptyPath,
    /// The closed path encloses no area.
    #[error("svg: the path encloses no area (signed area {area:e} m²)")]
    ZeroArea {
        /// The signed area (m²).
        area: f64,
    },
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
    },
}

/// A validated outline with everything precomputed (see the module header).
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    form: Form,
    perimeter: f64,
    /// `s` of every sharp corner, ascending in [0, 1).
    corners: Vec<f64>,
    mass: MassProperties,
    lo: Vec2,
    hi: Vec2,
    convex: bool,
}

/// Tangent turn (rad) above which a junction is a sharp corner.
pub const CORNER_TURN: f64 = 1e-9;
/// Distance in `s` from a sharp corner within which a point is a corner.
pub const CORNER_S: f64 = 1e-9;

fn positive(field: &'static str, value: f64) -> Result<f64, ShapeError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ShapeError::NonPositive { field, value })
    }
}

impl Outline {
    /// Validates `spec` and precomputes its tables.
    pub fn new(spec: &ShapeSpec) -> Result<Outline, ShapeError> {
        match spec {
            ShapeSpec::Circle { radius } => {
                let r = positive("radius", *radius)?;
                Ok(Outline {
                    form: Form::Circle { r },
                    perimeter: TAU * r,
                    corners: Vec::new(),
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
                let a = positive("semi_axes", semi_axes[0])?;
                let b = positive("semi_axes", semi_axes[1])?;
                // Panels no wider than a quarter of the distance of the integrand's nearest
                // complex singularity (≈ min/max for a slender ellipse).
                let ratio = a.max(b) / a.min(b);
                let panels = ((4.0 * TAU * ratio).ceil() as usize).max(64);
                let curve = Curve::new(Param::Ellipse { a, b }, panels);
                Ok(Outline {
                    perimeter: curve.length(),
                    form: Form::Ellipse {
                        a,
                        b,
                        curve: Box::new(curve),
                    },
                    corners: Vec::new(),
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
                let w = positive("size", size[0])?;
                let h = positive("size", size[1])?;
                let (x, y) = (0.5 * w, 0.5 * h);
                let v = [[x, -y], [x, y], [-x, y], [-x, -y]];
                Outline::polygon(&v, *corner_radius)
            }
            ShapeSpec::Polygon {
                vertices,
                corner_radius,
            } => Outline::polygon(vertices, *corner_radius),
            ShapeSpec::Path { svg } => {
                let mut segs = svg::parse(svg)?;
                // Signed area and size from the raw segments (no arc-length tables yet).
                let area: f64 = segs
                    .iter()
                    .map(|s| match *s {
                        svg::Seg::Line(a, b) => piece::line_moments(a, b)[0],
                        svg::Seg::Cubic(p) => piece::param_moments(&Param::Cubic { p })[0],
                        svg::Seg::Arc { c, r, a0, sweep } => {
                            Piece::arc(c, r, a0, sweep).moments()[0]
                        }
                    })
                    .sum();
                let scale = segs
                    .iter()
                    .map(|s| match *s {
                        svg::Seg::Line(a, b) => (b - a).norm(),
                        svg::Seg::Cubic(p) => Param::Cubic { p }.scale(),
                        svg::Seg::Arc { r, .. } => 2.0 * r,
                    })
                    .fold(0.0, f64::max);
                if area.is_nan() || area.abs() <= 1e-12 * scale * scale {
                    return Err(ShapeError::ZeroArea { area });
                }
                if area < 0.0 {
                    segs.reverse();
                    segs.iter_mut().for_each(|s| *s = s.reversed());
                }
                Ok(Outline::from_pieces(segs.iter().map(seg_piece).collect()))
            }
        }
    }

    fn polygon(vertices: &[[f64; 2]], corner_radius: f64) -> Result<Outline, ShapeError> {
        let n = vertices.len();
        if n < 3 {
            return Err(ShapeError::TooFewVertices { count: n });
        }
        for (i, v) in vertices.iter().enumerate() {
            if !(v[0].is_finite() && v[1].is_finite()) {
                return Err(ShapeError::NonFiniteVertex {
                    vertex: i,
                    x: v[0],
                    y: v[1],
                });
            }
        }
        if !(corner_radius.is_finite() && corner_radius >= 0.0) {
            return Err(ShapeError::NegativeCornerRadius {
                value: corner_radius,
            });
        }
        let v: Vec<Vec2> = vertices.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let edge = |i: usize| (v[i], v[(i + 1) % n]);
        for i in 0..n {
            let (a, b) = edge(i);
            if a == b {
                return Err(ShapeError::ZeroLengthEdge { edge: i });
            }
        }
        check_simple(&v)?;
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
        let mid = 0.5 * (w[0] + w[1]);
        let push_line = |pieces: &mut Vec<Piece>, a: Vec2, b: Vec2| {
            if (b - a).norm() > tiny {
                pieces.push(Piece::line(a, b));
            }
        };
        for k in 0..n {
            let (a, b) = (w[k], w[(k + 1) % n]);
            let u = (b - a).normalize();
            let from = if k == 0 { mid } else { a + u * d[k] };
            let t1 = b - u * d[(k + 1) % n];
            push_line(&mut pieces, from, t1);
            // The fillet at b.
            let j = (k + 1) % n;
            let next = (w[(j + 1) % n] - b).normalize();
            let delta = cross(u, next).atan2(u.dot(&next));
            if corner_radius > 0.0 && delta.abs() > 0.0 && d[j] > 0.0 {
                let left = Vec2::new(-u.y, u.x);
                let c = t1 + left * (corner_radius * delta.signum());
                let e = t1 - c;
                pieces.push(Piece::arc(c, corner_radius, e.y.atan2(e.x), delta));
            }
        }
        push_line(&mut pieces, w[0] + (w[1] - w[0]).normalize() * d[0], mid);
        Ok(Outline::from_pieces(pieces))
    }

    fn from_pieces(pieces: Vec<Piece>) -> Outline {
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
            if turn.abs() > CORNER_TURN {
                corners.push(starts[k] / perimeter);
            }
        }
        let mut m = [0.0; 4];
        let mut lo = Vec2::repeat(f64::INFINITY);
        let mut hi = Vec2::repeat(f64::NEG_INFINITY);
        for p in &pieces {
            let pm = p.moments();
            (0..4).for_each(|i| m[i] += pm[i]);
            let (l, h) = p.bounds();
            lo = lo.inf(&l);
            hi = hi.sup(&h);
        }
        let centroid = Vec2::new(m[1] / m[0], m[2] / m[0]);
        let boxes = pieces.iter().map(|p| p.bounds()).collect();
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
        Outline {
            form: Form::Pieces {
                pieces,
                starts,
                pseudo,
                boxes,
            },
            perimeter,
            corners,
            mass: MassProperties {
                area: m[0],
                centroid,
                polar_inertia: m[3] - m[0] * centroid.norm_squared(),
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
                ..
            } => {
                let n = pieces.len();
                let mut best = f64::INFINITY;
                let mut sign = 1.0;
                for (k, piece) in pieces.iter().enumerate() {
                    let (lo, hi) = boxes[k];
                    let gap = (lo - p).sup(&(p - hi)).sup(&Vec2::zeros());
                    if gap.norm_squared() >= best * best {
                        continue;
                    }
                    let f = piece.nearest(p);
                    if f.dist < best {
                        best = f.dist;
                        let normal = match f.end {
                            None => f.normal,
                            Some(0) => pseudo[k],
                            Some(_) => pseudo[(k + 1) % n],
                        };
                        sign = if (p - f.foot).dot(&normal) < 0.0 {
                            -1.0
                        } else {
                            1.0
                        };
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

fn seg_piece(s: &svg::Seg) -> Piece {
    match *s {
        svg::Seg::Line(a, b) => Piece::line(a, b),
        svg::Seg::Cubic(p) => Piece::Curve(Box::new(Curve::new(Param::Cubic { p }, 8))),
        svg::Seg::Arc { c, r, a0, sweep } => Piece::arc(c, r, a0, sweep),
    }
}

/// Whether the closed segments `a–b` and `c–d` share a point.
fn segments_meet(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let o = |p: Vec2, q: Vec2, r: Vec2| cross(q - p, r - p);
    let on = |p: Vec2, q: Vec2, r: Vec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// Rejects a polygon whose edges cross, touch (other than consecutive edges at their shared
/// vertex) or fold back onto each other.
fn check_simple(v: &[Vec2]) -> Result<(), ShapeError> {
    let n = v.len();
    let e = |i: usize| (v[i], v[(i + 1) % n]);
    for i in 0..n {
        // Consecutive edges i and i+1 overlap when they fold back (turn of π).
        let j = (i + 1) % n;
        let (a, b) = e(i);
        let (_, c) = e(j);
        if cross(b - a, c - b) == 0.0 && (b - a).dot(&(c - b)) < 0.0 {
            return Err(ShapeError::SelfIntersecting {
                first: i.min(j),
                second: i.max(j),
            });
        }
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through vertex 0
            }
            let (c, d) = e(j);
            if segments_meet(a, b, c, d) {
                return Err(ShapeError::SelfIntersecting {
                    first: i,
                    second: j,
                });
            }
        }
    }
    Ok(())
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
