//! SVG path data → the raw segments of one closed subpath, with kurbo's parser
//! (`BezPath::from_svg`, every SVG path command).
//!
//! Rules (SCENARIO.md, "Settled details (planning)"): the data is read literally in Σo (metres,
//! y up, unlike an SVG viewer); one subpath only (a second `M`, or drawing on after `Z`, is an
//! error); it must end with `Z` or return to its first point within 1e-12 m; segments of zero
//! length (every point within 1e-12 m of the first) are dropped; quadratics are degree-elevated
//! to cubics (exactly). Orientation is handled by the caller.
//!
//! kurbo's parser turns an elliptical-arc command `A` into cubic Béziers (its own 0.1-unit
//! tolerance); the outline then follows those cubics exactly, not the true arc. kurbo's error
//! carries no position, so the position of a syntax error is recovered by re-parsing prefixes:
//! it is the length of the longest prefix that still parses (or only ends early).

use super::ShapeError;
use crate::geometry::Vec2;
use kurbo::{BezPath, PathEl, SvgParseError};

/// A raw segment before arc-length tables are built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Seg {
    Line(Vec2, Vec2),
    Cubic([Vec2; 4]),
}

impl Seg {
    pub(crate) fn start(&self) -> Vec2 {
        match self {
            Seg::Line(a, _) => *a,
            Seg::Cubic(p) => p[0],
        }
    }

    pub(crate) fn reversed(&self) -> Seg {
        match *self {
            Seg::Line(a, b) => Seg::Line(b, a),
            Seg::Cubic(p) => Seg::Cubic([p[3], p[2], p[1], p[0]]),
        }
    }
}

/// Absolute tolerance (m) of the closing gap and of zero-length segments.
pub(crate) const CLOSE_TOL: f64 = 1e-12;

fn v(p: kurbo::Point) -> Vec2 {
    Vec2::new(p.x, p.y)
}

/// The position of a syntax error in `data`: the longest prefix that parses or merely ends
/// early (kurbo reports `UnexpectedEof` then).
fn error_position(data: &str) -> usize {
    let fine = |i: usize| {
        matches!(
            BezPath::from_svg(&data[..i]),
            Ok(_) | Err(SvgParseError::UnexpectedEof)
        )
    };
    (0..data.len())
        .rev()
        .find(|&i| data.is_char_boundary(i) && fine(i))
        .unwrap_or(0)
}

/// Parses `data` into the segments of one closed subpath, starting at its first point.
pub(crate) fn parse(data: &str) -> Result<Vec<Seg>, ShapeError> {
    let path = BezPath::from_svg(data).map_err(|e| {
        let position = error_position(data);
        let near: String = data[position..].chars().take(12).collect();
        ShapeError::SvgSyntax {
            position,
            message: e.to_string(),
            near,
        }
    })?;
    // A second explicit moveto (kurbo merges consecutive ones, so look at the text).
    if let Some(position) = data
        .char_indices()
        .filter(|(_, c)| *c == 'M' || *c == 'm')
        .nth(1)
        .map(|(i, _)| i)
    {
        return Err(ShapeError::MultiPart { position });
    }
    let mut segs = Vec::new();
    let mut first = None;
    let mut cur = Vec2::zeros();
    let mut closed = false;
    for el in path.elements() {
        if closed {
            // Drawing on after `Z` starts a second subpath at the first point.
            let position = data.rfind(['Z', 'z']).unwrap_or(0);
            return Err(ShapeError::MultiPart { position });
        }
        let seg = match *el {
            PathEl::MoveTo(p) => {
                first = Some(v(p));
                cur = v(p);
                continue;
            }
            PathEl::LineTo(p) => Seg::Line(cur, v(p)),
            PathEl::QuadTo(q, p) => {
                let (q, p) = (v(q), v(p));
                Seg::Cubic([
                    cur,
                    cur + (q - cur) * (2.0 / 3.0),
                    p + (q - p) * (2.0 / 3.0),
                    p,
                ])
            }
            PathEl::CurveTo(a, b, p) => Seg::Cubic([cur, v(a), v(b), v(p)]),
            PathEl::ClosePath => {
                closed = true;
                let f = first.expect("kurbo starts every path with a moveto");
                Seg::Line(cur, f)
            }
        };
        cur = match seg {
            Seg::Line(_, b) => b,
            Seg::Cubic(p) => p[3],
        };
        let s = seg.start();
        let zero = match seg {
            Seg::Line(_, b) => (b - s).norm() <= CLOSE_TOL,
            Seg::Cubic(p) => p.iter().all(|q| (q - s).norm() <= CLOSE_TOL),
        };
        if !zero {
            segs.push(seg);
        }
    }
    let Some(f) = first else {
        return Err(ShapeError::EmptyPath);
    };
    if !closed {
        let gap = (cur - f).norm();
        if gap > CLOSE_TOL {
            return Err(ShapeError::OpenPath { gap });
        }
    }
    // Snap the end of the last segment onto the first point (a gap ≤ 1e-12 counts as closed).
    match segs.last_mut() {
        Some(Seg::Line(_, b)) => *b = f,
        Some(Seg::Cubic(p)) => p[3] = f,
        None => return Err(ShapeError::EmptyPath),
    }
    Ok(segs)
}
