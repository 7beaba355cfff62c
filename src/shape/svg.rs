//! SVG path data → the raw segments of one closed subpath. Every SVG path command is accepted.
//!
//! Rules (SCENARIO.md, "Settled details (planning)" and "Outlines: where things are on them"):
//! the data is read in Σo, by default literally (metres, y up, unlike an SVG viewer); with
//! `[object.shape] scale` every length of the data (coordinates and arc radii) is multiplied by
//! it, and with `flip_y` y is negated after scaling (the data in an SVG viewer's y-down
//! convention: the whole path, arcs included, is mirrored; see [`Units`]); one subpath only (a second `M`, or drawing on after `Z`, is an
//! error); it must end with `Z` or return to its first point within 1e-12 m; segments of zero
//! length (every point within 1e-12 m of the first) are dropped; quadratics are degree-elevated
//! to cubics (exactly). Orientation is handled by the caller. Every coordinate (after relative
//! commands are added up) and every arc radius must lie within ±[`MAX_LENGTH`] m.
//!
//! **Parsing.** svgtypes' tokenizer (`PathParser`, the raw commands of the SVG grammar) reads
//! the data once, front to back; a syntax error stops it and carries its own position, so the
//! error's position costs one pass over the data (linear time, whatever the length). The
//! message is this module's (one position, stated once: the character counted from 0, with the
//! text there). The tokens are turned into absolute segments here (relative coordinates,
//! `H`/`V`, and the reflected control points of `S`/`T`, as the SVG specification defines
//! them). This is done here rather than by kurbo or svgtypes' simplifying parser because both
//! turn an elliptical arc `A` into cubic Béziers at a fixed tolerance of 0.1 units, which is
//! 0.1 m here.
//!
//! **Arcs.** An `A` command is put in centre form here, by the SVG specification's
//! implementation notes (F.6.5, with the radii scaled up as F.6.6 asks where they are too small
//! to reach the end point; a zero radius is a straight line, equal end points draw nothing).
//! kurbo's `Arc::from_svg_arc` is not used: it takes every radius up to 1e-5 for a straight
//! line, which is 10 µm here. A circular arc (equal radii within 1e-12) becomes exact
//! circular-arc segments of at most a quarter turn each (closed-form point, normal and
//! curvature, like fillets); an elliptical arc (unequal radii) is one exact elliptical piece,
//! [`Seg::EllipseArc`], with its own arc-length table (as the whole ellipse has).
use super::{ShapeError, MAX_LENGTH};
use crate::geometry::Vec2;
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
    /// An arc of the ellipse with centre `c`, semi-axes `rx`, `ry` along its own axes, which
    /// are turned by `phi` (rad) from Σo's: the points `c + Rot(phi) (rx cos θ, ry sin θ)` for
    /// the eccentric anomaly θ from `theta0` through the signed `dtheta`.
    EllipseArc {
        c: Vec2,
        rx: f64,
        ry: f64,
        phi: f64,
        theta0: f64,
        dtheta: f64,
    },
}

/// The point `c + Rot(phi) (rx cos θ, ry sin θ)` of an ellipse.
#[inline]
pub(crate) fn ellipse_point(c: Vec2, rx: f64, ry: f64, phi: f64, theta: f64) -> Vec2 {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (u, v) = (rx * ct, ry * st);
    c + Vec2::new(cp * u - sp * v, sp * u + cp * v)
}

impl Seg {
    pub(crate) fn start(&self) -> Vec2 {
        match *self {
            Seg::Line(a, _) => a,
            Seg::Cubic(p) => p[0],
            Seg::Arc { c, r, a0, .. } => c + Vec2::new(a0.cos(), a0.sin()) * r,
            Seg::EllipseArc {
                c,
                rx,
                ry,
                phi,
                theta0,
                ..
            } => ellipse_point(c, rx, ry, phi, theta0),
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
            Seg::EllipseArc {
                c,
                rx,
                ry,
                phi,
                theta0,
                dtheta,
            } => ellipse_point(c, rx, ry, phi, theta0 + dtheta),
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
            Seg::EllipseArc {
                c,
                rx,
                ry,
                phi,
                theta0,
                dtheta,
            } => Seg::EllipseArc {
                c,
                rx,
                ry,
                phi,
                theta0: theta0 + dtheta,
                dtheta: -dtheta,
            },
        }
    }
}

/// Absolute tolerance (m) of the closing gap and of zero-length segments.
pub(crate) const CLOSE_TOL: f64 = 1e-12;

/// The character position (counted from 0) and the message of a syntax error of svgtypes'
/// tokenizer, whose positions count characters from 1 (`chars` is the data's length in
/// characters, where the data ends too early).
fn syntax_error(e: &svgtypes::Error, chars: usize) -> (usize, &'static str) {
    use svgtypes::Error as E;
    match e {
        E::UnexpectedEndOfStream => (chars, "the data ends inside a command (a number is missing)"),
        E::UnexpectedData(p) => (
            p.saturating_sub(1),
            "unexpected text: a command letter (M L H V C S Q T A Z, or lowercase), a number or a flag was expected",
        ),
        E::InvalidNumber(p) => (
            p.saturating_sub(1),
            "not a number (a finite decimal such as 0.02, -1.5e-3 was expected)",
        ),
        E::InvalidChar(_, p) | E::InvalidString(_, p) => (p.saturating_sub(1), "unexpected character"),
        E::InvalidValue | E::InvalidIdent => (chars, "the data is not SVG path data"),
    }
}

/// Parses `data` into the segments of one closed subpath, starting at its first point, with
/// each segment's number in the data (segments counted from 0 in the order the data draws
/// them, the closing `Z` included; an arc split into quarter turns keeps its number).
///
/// `units` maps the data's coordinates into Σo (`[object.shape] scale` and `flip_y`); the
/// numbers are mapped as they are read, so every check here (ranges, closing gap, zero length)
/// is in metres. Also returns, per segment number, whether the data drew it as a quadratic
/// (`Q`/`T`; stored degree-elevated) for the outline's piece kinds.
pub(crate) fn parse(data: &str, units: Units) -> Result<Parsed, ShapeError> {
    // A second subpath: a second `M`/`m` in the text (one pass; its position in characters).
    let mut segs = Vec::new();
    let mut numbers = Vec::new();
    let mut first = None;
    let mut cur = Vec2::zeros();
    let mut closed = false;
    let (elements, quadratic) = elements(data, units)?;
    if let Some(position) = data
        .char_indices()
        .filter(|(_, c)| *c == 'M' || *c == 'm')
        .nth(1)
        .map(|(i, _)| data[..i].chars().count())
    {
        return Err(ShapeError::MultiPart { position });
    }
    for (el, number) in elements {
        if closed {
            // Drawing on after `Z` starts a second subpath at the first point.
            let position = data
                .rfind(['Z', 'z'])
                .map_or(0, |i| data[..i].chars().count());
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
            Seg::EllipseArc { rx, ry, dtheta, .. } => rx.max(ry) * dtheta.abs() <= CLOSE_TOL,
        };
        if !zero {
            segs.push(seg);
            numbers.push(number);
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
        Some(Seg::Arc { .. } | Seg::EllipseArc { .. }) => {}
        None => return Err(ShapeError::EmptyPath),
    }
    Ok(Parsed {
        segs,
        numbers,
        quadratic,
    })
}

/// The segments of a path (see [`parse`]).
pub(crate) struct Parsed {
    /// The segments in the order of the data.
    pub(crate) segs: Vec<Seg>,
    /// Each segment's number in the data.
    pub(crate) numbers: Vec<usize>,
    /// Per segment number, whether the data drew it as a quadratic.
    pub(crate) quadratic: Vec<bool>,
}

/// How the data's coordinates become Σo's: `(x, y) ↦ scale·(x, ±y)`, the sign negative with
/// `flip_y` (SVG's y-down data; a mirror, so the sweep flag of an arc and its x-axis rotation
/// change sign too). With `scale = 1` and no flip every number is kept bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Units {
    /// Metres per unit of the data, > 0.
    pub(crate) scale: f64,
    /// Negate y after scaling.
    pub(crate) flip_y: bool,
}

impl Units {
    #[inline]
    fn x(self, x: f64) -> f64 {
        x * self.scale
    }

    #[inline]
    fn y(self, y: f64) -> f64 {
        if self.flip_y {
            -(y * self.scale)
        } else {
            y * self.scale
        }
    }
}

/// A path element in absolute coordinates.
#[derive(Clone, Copy, Debug)]
enum El {
    Move(Vec2),
    Seg(Seg),
    Close,
}

/// Every point of a segment lies within ±[`MAX_LENGTH`] (else the error names the segment).
fn in_range(points: &[Vec2], number: usize) -> Result<(), ShapeError> {
    for p in points {
        for value in [p.x, p.y] {
            if value.is_nan() || value.abs() > MAX_LENGTH {
                return Err(ShapeError::SvgMagnitude {
                    segment: number,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// The elements with their segment numbers, and per segment number whether it is a quadratic.
type Elements = (Vec<(El, usize)>, Vec<bool>);

/// The elements of `data` (one pass of svgtypes' tokenizer), absolute, with `S`/`T`
/// reflections resolved and arcs as in the module header, each with its segment number.
fn elements(data: &str, units: Units) -> Result<Elements, ShapeError> {
    let mut out = Vec::new();
    let mut drawn_quadratic = Vec::new();
    let (mut cur, mut start) = (Vec2::zeros(), Vec2::zeros());
    // The last cubic and quadratic control points, for `S` and `T`.
    let (mut last_c, mut last_q): (Option<Vec2>, Option<Vec2>) = (None, None);
    let mut number = 0usize;
    for seg in svgtypes::PathParser::from(data) {
        let seg = seg.map_err(|e| {
            let (position, message) = syntax_error(&e, data.chars().count());
            let near: String = data.chars().skip(position).take(12).collect();
            ShapeError::SvgSyntax {
                position,
                message: message.to_owned(),
                near,
            }
        })?;
        let at = |abs: bool, x: f64, y: f64| {
            let (x, y) = (units.x(x), units.y(y));
            if abs {
                Vec2::new(x, y)
            } else {
                cur + Vec2::new(x, y)
            }
        };
        let (mut next_c, mut next_q) = (None, None);
        let before = out.len();
        match seg {
            PathSegment::MoveTo { abs, x, y } => {
                cur = at(abs, x, y);
                start = cur;
                in_range(&[cur], number)?;
                out.push((El::Move(cur), number));
            }
            PathSegment::LineTo { abs, x, y } => {
                let p = at(abs, x, y);
                out.push((El::Seg(Seg::Line(cur, p)), number));
                cur = p;
            }
            PathSegment::HorizontalLineTo { abs, x } => {
                let x = units.x(x);
                let p = Vec2::new(if abs { x } else { cur.x + x }, cur.y);
                out.push((El::Seg(Seg::Line(cur, p)), number));
                cur = p;
            }
            PathSegment::VerticalLineTo { abs, y } => {
                let y = units.y(y);
                let p = Vec2::new(cur.x, if abs { y } else { cur.y + y });
                out.push((El::Seg(Seg::Line(cur, p)), number));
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
                out.push((El::Seg(Seg::Cubic([cur, a, b, p])), number));
                (cur, next_c) = (p, Some(b));
            }
            PathSegment::SmoothCurveTo { abs, x2, y2, x, y } => {
                let a = last_c.map_or(cur, |c| cur * 2.0 - c);
                let (b, p) = (at(abs, x2, y2), at(abs, x, y));
                out.push((El::Seg(Seg::Cubic([cur, a, b, p])), number));
                (cur, next_c) = (p, Some(b));
            }
            PathSegment::Quadratic { abs, x1, y1, x, y } => {
                let (q, p) = (at(abs, x1, y1), at(abs, x, y));
                in_range(&[q], number)?;
                out.push((El::Seg(quadratic(cur, q, p)), number));
                (cur, next_q) = (p, Some(q));
            }
            PathSegment::SmoothQuadratic { abs, x, y } => {
                let q = last_q.map_or(cur, |c| cur * 2.0 - c);
                let p = at(abs, x, y);
                in_range(&[q], number)?;
                out.push((El::Seg(quadratic(cur, q, p)), number));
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
                let (rx, ry) = (units.x(rx), units.x(ry));
                in_range(&[p, Vec2::new(rx, ry)], number)?;
                // A mirror reverses the sense of rotation: the sweep flag and the axis angle.
                let (rotation, sweep) = if units.flip_y {
                    (-x_axis_rotation, !sweep)
                } else {
                    (x_axis_rotation, sweep)
                };
                for seg in arc(cur, p, [rx, ry], rotation, large_arc, sweep) {
                    out.push((El::Seg(seg), number));
                }
                cur = p;
            }
            PathSegment::ClosePath { .. } => {
                out.push((El::Close, number));
                cur = start;
            }
        }
        for (el, _) in &out[before..] {
            match el {
                El::Seg(Seg::Line(a, b)) => in_range(&[*a, *b], number)?,
                El::Seg(Seg::Cubic(p)) => in_range(p, number)?,
                El::Seg(Seg::Arc { c, .. } | Seg::EllipseArc { c, .. }) => in_range(&[*c], number)?,
                El::Move(_) | El::Close => {}
            }
        }
        if !matches!(seg, PathSegment::MoveTo { .. }) {
            drawn_quadratic.push(matches!(
                seg,
                PathSegment::Quadratic { .. } | PathSegment::SmoothQuadratic { .. }
            ));
            number += 1;
        }
        (last_c, last_q) = (next_c, next_q);
    }
    Ok((out, drawn_quadratic))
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

/// The SVG arc from `from` to `to` (radii, x-axis rotation in degrees, flags) as segments
/// (module header): none where the end points coincide, a line where a radius is zero, exact
/// circular arcs of at most a quarter turn for equal radii, else one elliptical arc.
fn arc(
    from: Vec2,
    to: Vec2,
    radii: [f64; 2],
    rotation_deg: f64,
    large_arc: bool,
    sweep: bool,
) -> Vec<Seg> {
    use std::f64::consts::{FRAC_PI_2, TAU};
    if from == to {
        return Vec::new();
    }
    let (mut rx, mut ry) = (radii[0].abs(), radii[1].abs());
    if rx == 0.0 || ry == 0.0 {
        return vec![Seg::Line(from, to)];
    }
    let phi = (rotation_deg % 360.0).to_radians();
    let (sp, cp) = phi.sin_cos();
    // F.6.5.1: the half chord in the ellipse's own axes.
    let (hx, hy) = (0.5 * (from.x - to.x), 0.5 * (from.y - to.y));
    let (x1, y1) = (cp * hx + sp * hy, -sp * hx + cp * hy);
    // F.6.6.2: radii too small to reach are scaled up (the centre is then the midpoint).
    let lambda = (x1 / rx).powi(2) + (y1 / ry).powi(2);
    if lambda > 1.0 {
        let k = lambda.sqrt();
        rx *= k;
        ry *= k;
    }
    // F.6.5.2: the centre in the ellipse's axes (both quotients scaled by rx² ry²).
    let (a, b) = (rx * y1, ry * x1);
    let den = a * a + b * b;
    let num = (rx * ry).powi(2) - den;
    let mut coef = if num > 0.0 && den > 0.0 {
        (num / den).sqrt()
    } else {
        0.0
    };
    if large_arc == sweep {
        coef = -coef;
    }
    let (cx1, cy1) = (coef * rx * y1 / ry, -coef * ry * x1 / rx);
    // F.6.5.3.
    let mid = 0.5 * (from + to);
    let c = Vec2::new(cp * cx1 - sp * cy1, sp * cx1 + cp * cy1) + mid;
    // F.6.5.5–6: start angle and sweep of the eccentric anomaly.
    let (ux, uy) = ((x1 - cx1) / rx, (y1 - cy1) / ry);
    let (vx, vy) = ((-x1 - cx1) / rx, (-y1 - cy1) / ry);
    let theta0 = uy.atan2(ux);
    let mut dtheta = (ux * vy - uy * vx).atan2(ux * vx + uy * vy);
    if !sweep && dtheta > 0.0 {
        dtheta -= TAU;
    } else if sweep && dtheta < 0.0 {
        dtheta += TAU;
    }
    if (rx - ry).abs() <= 1e-12 * rx.max(ry) {
        let r = 0.5 * (rx + ry);
        let n = (dtheta.abs() / FRAC_PI_2).ceil().max(1.0);
        let step = dtheta / n;
        let a0 = theta0 + phi;
        return (0..n as usize)
            .map(|k| Seg::Arc {
                c,
                r,
                a0: a0 + step * k as f64,
                sweep: step,
            })
            .collect();
    }
    vec![Seg::EllipseArc {
        c,
        rx,
        ry,
        phi,
        theta0,
        dtheta,
    }]
}
