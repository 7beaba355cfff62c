//! Building an [`Outline`] from its [`ShapeSpec`]: the range checks of every length, the
//! pieces of each kind of shape (fillets, SVG segments split at cusps, elliptical arcs), the
//! simplicity test, the arc-length tables and the mass properties, computed once. Σo, metres
//! and radians, the boundary counter-clockwise (see the module header of `shape`).

use super::bvh::BVH_MIN_PIECES;
use super::*;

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
                // Simple outlines only (the fixture designer's contract), before any table;
                // first, so that a figure eight whose lobes cancel is named by its crossing.
                simple::check_path(&segs).map_err(|(i, j, point)| {
                    let (a, b) = (numbers[i], numbers[j]);
                    ShapeError::PathNotSimple {
                        first: a.min(b),
                        second: a.max(b),
                        point: [point.x, point.y],
                    }
                })?;
                if area.is_nan() || area.abs() <= 1e-12 * scale * scale {
                    return Err(ShapeError::ZeroArea { area, scale });
                }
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
