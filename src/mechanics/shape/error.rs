//! Why an outline is refused: [`ShapeError`], one variant per rule of `[object.shape]`, each
//! naming its key ([`ShapeError::key`]) and the offending value, in metres.

use super::{curve, MAX_LENGTH, MIN_LENGTH};
use thiserror::Error;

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
pub(super) fn num(x: f64) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
