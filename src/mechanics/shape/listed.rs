//! The pieces of an outline as a user names them: what `graspopt outline` lists and
//! `at = { piece | edge = K, t }` refers to ([`PieceInfo`], [`PieceRef`] and its errors).
//! A listed piece is a run of internal pieces ([`Piece`], `piece.rs`), described by a
//! [`Span`] at construction (`build.rs`). Σo, metres; `s` as a fraction of the perimeter.

use super::piece::Piece;
use crate::math::geometry::Vec2;
use thiserror::Error;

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
    pub(super) fn whole(kind: PieceKind, length: f64, start: Vec2) -> PieceInfo {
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
pub(super) struct Span {
    pub(super) kind: PieceKind,
    pub(super) first: usize,
    pub(super) count: usize,
}

impl Span {
    pub(super) fn info(&self, pieces: &[Piece], starts: &[f64], perimeter: f64) -> PieceInfo {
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
        // Whether it wraps is which pieces it holds, not its summed length: the last piece of a
        // path ends at `s = 1` however the rounding of the lengths falls (it ended at 1.3e-16,
        // listed as if it wrapped).
        let s1 = if self.first + self.count > n {
            ((end_sigma - perimeter) / perimeter).clamp(0.0, 1.0)
        } else {
            (end_sigma / perimeter).min(1.0)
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
    /// Listed piece `K` ([`Outline::pieces`](super::Outline::pieces)).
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
