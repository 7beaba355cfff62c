//! SVG path data → the raw segments of one closed subpath. Every SVG path command is accepted.
//!
//! Rules (SCENARIO.md, "Settled details (planning)"): the data is read literally in Σo (metres,
//! y up, unlike an SVG viewer); one subpath only (a second `M`, or drawing on after `Z`, is an
//! error); it must end with `Z` or return to its first point within 1e-12 m; segments of zero
//! length (every point within 1e-12 m of the first) are dropped; quadratics are degree-elevated
//! to cubics (exactly). Orientation is handled by the caller.
//!
//! **Parsing.** kurbo's parser (`BezPath::from_svg`) checks the syntax and gives the messages of
//! syntax errors; kurbo's error carries no position, so the position is recovered by re-parsing
//! prefixes: it is the length of the longest prefix that still parses (or only ends early). The
//! segments themselves come from svgtypes' tokenizer (`PathParser`, the raw commands), turned
//! into absolute segments here (relative coordinates, `H`/`V`, and the reflected control points
//! of `S`/`T`, as the SVG specification defines them). This is done here rather than by kurbo
//! or svgtypes' simplifying parser because both turn an elliptical arc `A` into cubic Béziers
//! at a fixed tolerance of 0.1 units, which is 0.1 m here.
//!
//! **Arcs.** An `A` command is put in centre form by kurbo (`Arc::from_svg_arc`, which also
//! scales radii that are too small, as SVG asks). A circular arc (equal radii) becomes exact
//! circular-arc segments of at most a quarter turn each (closed-form point, normal and
//! curvature, like fillets). An elliptical arc (unequal radii) becomes kurbo's cubic Béziers
//! at a tolerance of [`ARC_TOLERANCE`] times its larger radius; those cubics are followed
//! exactly (tests/plan_svg_arcs.rs measures the result against the true ellipse).
use super::ShapeError;
use crate::geometry::Vec2;
use kurbo::{BezPath, SvgParseError};
use svgtypes::PathSegment;

/// A raw segment before arc-length tables are built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Seg {
    Line(Vec2, Vec2),
    Cubic([Vec2; 4]),
    /// A circular arc: centre, radius, start angle and signed sweep (|sweep| ≤ π/2, > 0
    /// counter-clockwise).
    Arc {
        c: Vec2,
        r: f64,
        a0: f64,
        sweep: f64,
    },
}

impl Seg {
    pub(crate) fn start(&self) -> Vec2 {
        match *self {
            Seg::Line(a, _) => a,
            Seg::Cubic(p) => p[0],
            Seg::Arc { c, r, a0, .. } => c + Vec2::new(a0.cos(), a0.sin()) * r,
        }
    }

    pub(crate) fn end(&self) -> Vec2 {
        match *self {
            Seg::Line(_, b) => b,
            Seg::Cubic(p) => p[3],
            Seg::Arc { c, r, a0, sweep } => {
                let a1 = a0 + sweep;
                c + Vec2::new(a1.cos(), a1.sin()) * r
            }
        }
    }

    pub(crate) fn reversed(&self) -> Seg {
        match *self {
            Seg::Line(a, b) => Seg::Line(b, a),
            Seg::Cubic(p) => Seg::Cubic([p[3], p[2], p[1], p[0]]),
            Seg::Arc { c, r, a0, sweep } => Seg::Arc {
                c,
                r,
                a0: a0 + sweep,
                sweep: -sweep,
            },
        }
    }
}

/// The cubic tolerance of an elliptical arc, relative to its larger radius.
pub(crate) const ARC_TOLERANCE: f64 = 1e-15;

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
    // kurbo checks the syntax (and names a syntax error's position); the segments come from
    // `elements` (module header).
    BezPath::from_svg(data).map_err(|e| {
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
    for el in elements(data)? {
        if closed {
            // Drawing on after `Z` starts a second subpath at the first point.
            let position = data.rfind(['Z', 'z']).unwrap_or(0);
            return Err(ShapeError::MultiPart { position });
        }
        let seg = match el {
            El::Move(p) => {
                first = Some(p);
                cur = p;
                continue;
            }
            El::Seg(seg) => seg,
            El::Close => {
                closed = true;
                let f = first.unwrap_or(cur);
                Seg::Line(cur, f)
            }
        };
        cur = seg.end();
        let s = seg.start();
        let zero = match seg {
            Seg::Line(_, b) => (b - s).norm() <= CLOSE_TOL,
            Seg::Cubic(p) => p.iter().all(|q| (q - s).norm() <= CLOSE_TOL),
            Seg::Arc { r, sweep, .. } => r * sweep.abs() <= CLOSE_TOL,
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
    // Snap the end of the last segment onto the first point (a gap ≤ 1e-12 counts as closed;
    // an arc ends where its angle puts it, within rounding of the first point).
    match segs.last_mut() {
        Some(Seg::Line(_, b)) => *b = f,
        Some(Seg::Cubic(p)) => p[3] = f,
        Some(Seg::Arc { .. }) => {}
        None => return Err(ShapeError::EmptyPath),
    }
    Ok(segs)
}

/// A path element in absolute coordinates.
#[derive(Clone, Copy, Debug)]
enum El {
    Move(Vec2),
    Seg(Seg),
    Close,
}

/// The elements of `data` (already checked by kurbo's parser), absolute, with `S`/`T`
/// reflections resolved and arcs as in the module header.
fn elements(data: &str) -> Result<Vec<El>, ShapeError> {
    let mut out = Vec::new();
    let (mut cur, mut start) = (Vec2::zeros(), Vec2::zeros());
    // The last cubic and quadratic control points, for `S` and `T`.
    let (mut last_c, mut last_q): (Option<Vec2>, Option<Vec2>) = (None, None);
    for seg in svgtypes::PathParser::from(data) {
        let seg = seg.map_err(|e| ShapeError::SvgSyntax {
            position: error_position(data),
            message: e.to_string(),
            near: data[error_position(data)..].chars().take(12).collect(),
        })?;
        let at = |abs: bool, x: f64, y: f64| {
            if abs {
                Vec2::new(x, y)
            } else {
                cur + Vec2::new(x, y)
            }
        };
        let (mut next_c, mut next_q) = (None, None);
        match seg {
            PathSegment::MoveTo { abs, x, y } => {
                cur = at(abs, x, y);
                start = cur;
                out.push(El::Move(cur));
            }
            PathSegment::LineTo { abs, x, y } => {
                let p = at(abs, x, y);
                out.push(El::Seg(Seg::Line(cur, p)));
                cur = p;
            }
            PathSegment::HorizontalLineTo { abs, x } => {
                let p = Vec2::new(if abs { x } else { cur.x + x }, cur.y);
                out.push(El::Seg(Seg::Line(cur, p)));
                cur = p;
            }
            PathSegment::VerticalLineTo { abs, y } => {
                let p = Vec2::new(cur.x, if abs { y } else { cur.y + y });
                out.push(El::Seg(Seg::Line(cur, p)));
                cur = p;
            }
            PathSegment::CurveTo {
                abs,
                x1,
                y1,
                x2,
                y2,
                x,
                y,
            } => {
                let (a, b, p) = (at(abs, x1, y1), at(abs, x2, y2), at(abs, x, y));
                out.push(El::Seg(Seg::Cubic([cur, a, b, p])));
                (cur, next_c) = (p, Some(b));
            }
            PathSegment::SmoothCurveTo { abs, x2, y2, x, y } => {
                let a = last_c.map_or(cur, |c| cur * 2.0 - c);
                let (b, p) = (at(abs, x2, y2), at(abs, x, y));
                out.push(El::Seg(Seg::Cubic([cur, a, b, p])));
                (cur, next_c) = (p, Some(b));
            }
            PathSegment::Quadratic { abs, x1, y1, x, y } => {
                let (q, p) = (at(abs, x1, y1), at(abs, x, y));
                out.push(El::Seg(quadratic(cur, q, p)));
                (cur, next_q) = (p, Some(q));
            }
            PathSegment::SmoothQuadratic { abs, x, y } => {
                let q = last_q.map_or(cur, |c| cur * 2.0 - c);
                let p = at(abs, x, y);
                out.push(El::Seg(quadratic(cur, q, p)));
                (cur, next_q) = (p, Some(q));
            }
            PathSegment::EllipticalArc {
                abs,
                rx,
                ry,
                x_axis_rotation,
                large_arc,
                sweep,
                x,
                y,
            } => {
                let p = at(abs, x, y);
                arc(
                    cur,
                    p,
                    [rx, ry],
                    x_axis_rotation,
                    large_arc,
                    sweep,
                    &mut out,
                );
                cur = p;
            }
            PathSegment::ClosePath { .. } => {
                out.push(El::Close);
                cur = start;
            }
        }
        (last_c, last_q) = (next_c, next_q);
    }
    Ok(out)
}

/// A quadratic `p0, q, p` degree-elevated to a cubic (exactly).
fn quadratic(p0: Vec2, q: Vec2, p: Vec2) -> Seg {
    Seg::Cubic([
        p0,
        p0 + (q - p0) * (2.0 / 3.0),
        p + (q - p) * (2.0 / 3.0),
        p,
    ])
}

/// The SVG arc from `from` to `to` (radii, x-axis rotation in degrees, flags) as segments:
/// a line where SVG draws one (a zero radius), exact circular arcs of at most a quarter turn,
/// or the cubics of an elliptical arc (module header).
fn arc(
    from: Vec2,
    to: Vec2,
    radii: [f64; 2],
    rotation_deg: f64,
    large_arc: bool,
    sweep: bool,
    out: &mut Vec<El>,
) {
    let svg_arc = kurbo::SvgArc {
        from: kurbo::Point::new(from.x, from.y),
        to: kurbo::Point::new(to.x, to.y),
        radii: kurbo::Vec2::new(radii[0], radii[1]),
        x_rotation: rotation_deg.to_radians(),
        large_arc,
        sweep,
    };
    let Some(a) = kurbo::Arc::from_svg_arc(&svg_arc) else {
        // A straight line (a zero radius) or no arc at all (the same end points).
        out.push(El::Seg(Seg::Line(from, to)));
        return;
    };
    let (rx, ry) = (a.radii.x, a.radii.y);
    if (rx - ry).abs() <= 1e-12 * rx.max(ry) {
        let c = Vec2::new(a.center.x, a.center.y);
        let r = 0.5 * (rx + ry);
        let n = (a.sweep_angle.abs() / std::f64::consts::FRAC_PI_2)
            .ceil()
            .max(1.0);
        let step = a.sweep_angle / n;
        let a0 = a.start_angle + a.x_rotation;
        for k in 0..n as usize {
            out.push(El::Seg(Seg::Arc {
                c,
                r,
                a0: a0 + step * k as f64,
                sweep: step,
            }));
        }
        return;
    }
    let mut p0 = from;
    a.to_cubic_beziers(ARC_TOLERANCE * rx.max(ry), |p1, p2, p3| {
        let (p1, p2, p3) = (v(p1), v(p2), v(p3));
        out.push(El::Seg(Seg::Cubic([p0, p1, p2, p3])));
        p0 = p3;
    });
}
