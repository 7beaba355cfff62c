//! `[object]` and `[object.shape]`: the object's mass, pose and gravity, and its outline,
//! validated into an `ObjectSpec` (an outline whose values are swept is rebuilt per point).

use super::*;

/// The keys of `[object.shape]` and the shape types they belong to.
pub(super) const SHAPE_KEYS: &[(&str, &[&str])] = &[
    ("radius", &["circle"]),
    ("semi_axes", &["ellipse"]),
    ("size", &["rectangle"]),
    ("vertices", &["polygon"]),
    ("corner_radius", &["rectangle", "polygon"]),
    ("svg", &["path"]),
    ("scale", &["path"]),
    ("flip_y", &["path"]),
    ("corner_angle", &["rectangle", "polygon", "path"]),
];

/// The shape types of `[object.shape] type`.
pub(super) const SHAPE_TYPES: &[&str] = &["circle", "ellipse", "rectangle", "polygon", "path"];

/// A shape value: a constant, or an expression of sweep variables (recorded in `swept` with
/// its path; the constant returned is then a placeholder, see [`shape_info`]).
pub(super) fn shape_number(
    names: &Names<'_>,
    raw: &RawNum,
    path: &str,
    swept: &RefCell<Vec<(String, Param)>>,
) -> Result<f64, ScenarioError> {
    match names.param(raw, path)? {
        Param::Const(v) => Ok(v),
        p @ Param::Expr(_) => {
            swept.borrow_mut().push((path.to_owned(), p));
            Ok(0.0)
        }
    }
}

/// The index in [`ShapeSpec::values`] of the shape value at `path` (`object.shape.…`).
pub(super) fn shape_value_index(spec: &ShapeSpec, path: &str) -> Option<usize> {
    let key = path.strip_prefix("object.shape.")?;
    let index = |s: &str| s.trim_end_matches(']').parse::<usize>().ok();
    let last = spec.values().len().checked_sub(1)?;
    if key == "corner_radius" {
        return Some(last);
    }
    if key == "radius" {
        return Some(0);
    }
    if let Some(k) = key
        .strip_prefix("semi_axes[")
        .or_else(|| key.strip_prefix("size["))
    {
        return index(k);
    }
    let rest = key.strip_prefix("vertices[")?;
    let (k, c) = rest.split_once("][")?;
    Some(2 * k.parse::<usize>().ok()? + index(c)?)
}

pub(super) fn shape_pair(
    names: &Names<'_>,
    raw: &[RawNum],
    path: &str,
    swept: &RefCell<Vec<(String, Param)>>,
) -> Result<[f64; 2], ScenarioError> {
    if raw.len() != 2 {
        return Err(ScenarioError::Length {
            path: path.to_owned(),
            expected: "2",
            found: raw.len(),
        });
    }
    Ok([
        shape_number(names, &raw[0], &format!("{path}[0]"), swept)?,
        shape_number(names, &raw[1], &format!("{path}[1]"), swept)?,
    ])
}

/// `[object.shape]`: the keys of its `type` only, every value constant, then the
/// [`Outline`] (whose [`ShapeError`](crate::mechanics::shape::ShapeError) names the key and value).
pub(super) fn shape_info(
    raw: &RawShape,
    names: &Names<'_>,
    grid: &Grid,
) -> Result<ShapeInfo, ScenarioError> {
    let p = "object.shape";
    let swept = RefCell::new(Vec::new());
    let kind = raw.kind.as_str();
    if !SHAPE_TYPES.contains(&kind) {
        let listed: Vec<String> = SHAPE_TYPES.iter().map(|n| format!("\"{n}\"")).collect();
        return Err(ScenarioError::value(
            format!("{p}.type"),
            format!("\"{kind}\""),
            format!(
                "must be one of {}{}",
                listed.join(", "),
                did_you_mean(kind, SHAPE_TYPES.iter().copied())
            ),
        ));
    }
    let given = [
        raw.radius.is_some(),
        raw.semi_axes.is_some(),
        raw.size.is_some(),
        raw.vertices.is_some(),
        raw.corner_radius.is_some(),
        raw.svg.is_some(),
        raw.scale.is_some(),
        raw.flip_y.is_some(),
        raw.corner_angle.is_some(),
    ];
    for ((key, types), present) in SHAPE_KEYS.iter().zip(given) {
        if present && !types.contains(&kind) {
            return Err(ScenarioError::Conflict {
                path: format!("{p}.{key}"),
                message: format!(
                    "`{key}` belongs to a shape of type {}, not to a {kind}",
                    types
                        .iter()
                        .map(|t| format!("\"{t}\""))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            });
        }
    }
    let missing = |key: &str| ScenarioError::Conflict {
        path: p.to_owned(),
        message: format!("a {kind} needs `{key}`"),
    };
    let corner_radius = raw.corner_radius.as_ref().map_or(Ok(0.0), |r| {
        shape_number(names, r, &format!("{p}.corner_radius"), &swept)
    })?;
    let spec = match kind {
        "circle" => ShapeSpec::Circle {
            radius: shape_number(
                names,
                raw.radius.as_ref().ok_or_else(|| missing("radius"))?,
                &format!("{p}.radius"),
                &swept,
            )?,
        },
        "ellipse" => ShapeSpec::Ellipse {
            semi_axes: shape_pair(
                names,
                raw.semi_axes.as_ref().ok_or_else(|| missing("semi_axes"))?,
                &format!("{p}.semi_axes"),
                &swept,
            )?,
        },
        "rectangle" => ShapeSpec::Rectangle {
            size: shape_pair(
                names,
                raw.size.as_ref().ok_or_else(|| missing("size"))?,
                &format!("{p}.size"),
                &swept,
            )?,
            corner_radius,
        },
        "polygon" => {
            let raw_vertices = raw.vertices.as_ref().ok_or_else(|| missing("vertices"))?;
            let mut vertices = Vec::with_capacity(raw_vertices.len());
            for (k, v) in raw_vertices.iter().enumerate() {
                vertices.push(shape_pair(names, v, &format!("{p}.vertices[{k}]"), &swept)?);
            }
            ShapeSpec::Polygon {
                vertices,
                corner_radius,
            }
        }
        _ => ShapeSpec::Path {
            svg: raw.svg.clone().ok_or_else(|| missing("svg"))?,
        },
    };
    let swept = swept.into_inner();
    let options = OutlineOptions {
        corner_angle: shape_option(names, raw.corner_angle.as_ref(), p, "corner_angle")?
            .unwrap_or(CORNER_TURN),
        scale: shape_option(names, raw.scale.as_ref(), p, "scale")?.unwrap_or(1.0),
        flip_y: raw.flip_y.unwrap_or(false),
        // Piece numbers must not change from point to point (`docs/scenario.md`, contacts by piece or edge).
        keep_fillets: swept
            .iter()
            .any(|(path, _)| path == "object.shape.corner_radius"),
    };
    if swept.is_empty() {
        let outline =
            Outline::with_options(&spec, &options).map_err(|source| shape_error(p, source))?;
        return Ok(ShapeInfo {
            spec,
            outline: Arc::new(outline),
            swept: None,
            options,
        });
    }
    // A swept shape: every value as a parameter, and the outline of the first grid point
    // (of the first SWEPT_SEARCH) whose shape is valid; a point whose shape is invalid gets
    // `invalid_input`, and a scenario in which no searched point has a valid shape is an error.
    let mut params: Vec<Param> = spec.values().into_iter().map(Param::Const).collect();
    for (path, param) in swept {
        if let Some(slot) = shape_value_index(&spec, &path).and_then(|k| params.get_mut(k)) {
            *slot = param;
        }
    }
    let mut vars = vec![0.0; grid.vars.len()];
    let mut values = Vec::with_capacity(params.len());
    let mut first_error = None;
    for index in 0..grid.len().min(SWEPT_SEARCH) {
        grid.point(index, &mut vars);
        values.clear();
        let evaluated = params.iter().all(|p| match p {
            Param::Const(v) => {
                values.push(*v);
                true
            }
            Param::Expr(e) => e.eval(&vars).map(|v| values.push(v)).is_ok(),
        });
        if !evaluated {
            continue;
        }
        let at_point = spec.with_values(&values);
        match Outline::with_options(&at_point, &options) {
            Ok(outline) => {
                return Ok(ShapeInfo {
                    spec: at_point,
                    outline: Arc::new(outline),
                    swept: Some(params),
                    options,
                })
            }
            Err(source) => {
                first_error.get_or_insert(source);
            }
        }
    }
    Err(match first_error {
        Some(source) => shape_error(p, source),
        None => ScenarioError::value(
            p,
            "…",
            "its values cannot be evaluated at any of the first grid points",
        ),
    })
}

/// `corner_angle` or `scale` of `[object.shape]`: a constant, finite and > 0.
pub(super) fn shape_option(
    names: &Names<'_>,
    raw: Option<&RawNum>,
    p: &str,
    key: &str,
) -> Result<Option<f64>, ScenarioError> {
    let Some(raw) = raw else {
        return Ok(None);
    };
    let path = format!("{p}.{key}");
    match names.param(raw, &path)? {
        Param::Const(v) if v.is_finite() && v > 0.0 => Ok(Some(v)),
        Param::Const(v) => Err(ScenarioError::value(path, Shortest(v), "must be > 0")),
        expr @ Param::Expr(_) => Err(ScenarioError::value(
            path,
            expr,
            "must be a constant (it may not depend on a sweep variable)",
        )),
    }
}

/// The scenario error of a shape that is no valid outline, under the key it names
/// (`object.shape.semi_axes[1]`, `object.shape.vertices[3]`, `object.shape.svg`).
pub(super) fn shape_error(p: &str, source: crate::mechanics::shape::ShapeError) -> ScenarioError {
    ScenarioError::Shape {
        path: source
            .key()
            .map_or_else(|| p.to_owned(), |k| format!("{p}.{k}")),
        source,
    }
}

/// How many grid points a swept shape is tried at for a valid outline.
pub(super) const SWEPT_SEARCH: u64 = 4096;

/// `[object]`: a shape first (its centroid is `com`'s default), then `mass` or `density`.
pub(super) fn object_spec(
    o: &RawObject,
    names: &Names<'_>,
    grid: &Grid,
) -> Result<ObjectSpec, ScenarioError> {
    let shape = o
        .shape
        .as_ref()
        .map(|s| shape_info(s, names, grid))
        .transpose()?;
    let swept_shape = shape.as_ref().is_some_and(|s| s.swept.is_some());
    let (mass, density) = match (&o.mass, &o.density, &shape) {
        (Some(_), Some(_), _) => {
            return Err(ScenarioError::Conflict {
                path: "object.density".to_owned(),
                message: "give `mass` or `density` (mass = density × area), not both".to_owned(),
            })
        }
        (_, Some(d), None) => {
            return Err(ScenarioError::value(
                "object.density",
                names.param(d, "object.density")?,
                "`density` needs an [object.shape] (mass = density × area)",
            ))
        }
        // A swept shape's area changes per point: each point's mass is the density times its
        // own area (`Scenario::mass_at`); the mass field stays 0.
        (_, Some(d), Some(_)) if swept_shape => {
            let density = names.param(d, "object.density")?;
            if let Param::Const(v) = density {
                if v < 0.0 {
                    return Err(ScenarioError::value(
                        "object.density",
                        Shortest(v),
                        "must be ≥ 0",
                    ));
                }
            }
            (Param::ZERO, Some(density))
        }
        (_, Some(d), Some(shape)) => {
            let density = names.param(d, "object.density")?;
            let area = shape.mass_properties().area;
            let mass = match &density {
                Param::Const(v) if *v < 0.0 => {
                    return Err(ScenarioError::value(
                        "object.density",
                        Shortest(*v),
                        "must be ≥ 0",
                    ))
                }
                Param::Const(v) if !has_finite_square(v * area) => {
                    return Err(ScenarioError::value(
                        "object.density",
                        Shortest(*v),
                        format!(
                            "is too large for the outline's area {}: the mass density × area \
                             has a square that overflows",
                            Shortest(area)
                        ),
                    ))
                }
                Param::Const(v) => Param::Const(v * area),
                // mass = density × area at each point: the expression times the area
                // (`{:?}` prints the shortest decimal that reads back to the same f64).
                Param::Expr(e) => names.param(
                    &RawNum::Expr(format!("({}) * {area:?}", e.source())),
                    "object.density",
                )?,
            };
            (mass, Some(density))
        }
        (m, None, _) => (
            m.as_ref()
                .map_or(Ok(Param::ZERO), |m| names.param(m, "object.mass"))?,
            None,
        ),
    };
    // A swept shape's centroid, area and polar moment change per point: without a `com`, each
    // point takes its own (`Scenario::object_from_outline`, `Inertia::PerMassOfOutline`).
    let from_outline = FromOutline {
        mass: swept_shape && density.is_some(),
        com: swept_shape && o.com.is_none(),
    };
    let com_default = match &shape {
        Some(_) if swept_shape => [0.0; 2],
        Some(s) => {
            let c = s.mass_properties().centroid;
            // The default comes from the shape: a centroid out of range is the shape's fault.
            if o.com.is_none() && !(has_finite_square(c.x) && has_finite_square(c.y)) {
                return Err(ScenarioError::value(
                    "object.shape",
                    format!("centroid [{}, {}]", Shortest(c.x), Shortest(c.y)),
                    "the outline's centroid (the default of `object.com`) is not a finite \
                     point of a usable size: the outline is too small or too large to compute with",
                ));
            }
            [c.x, c.y]
        }
        None => [0.0; 2],
    };
    let inertia = match &o.inertia {
        Some(r) => match names.param(r, "object.inertia")? {
            Param::Const(v) if v <= 0.0 => {
                return Err(ScenarioError::value(
                    "object.inertia",
                    Shortest(v),
                    "must be > 0",
                ))
            }
            Param::Const(v) => Some(Inertia::Given(v)),
            // Checked (> 0) at each point: `Scenario::swept_inertia`.
            Param::Expr(e) => Some(Inertia::Swept(e)),
        },
        // The uniform shape's, unless the centre of gravity is given apart from the shape
        // (with a swept shape value, each point's own).
        None => match (&shape, &o.com) {
            (Some(_), None) if swept_shape => Some(Inertia::PerMassOfOutline),
            (Some(s), None) => {
                let mp = s.mass_properties();
                Some(Inertia::PerMass(mp.polar_inertia / mp.area))
            }
            _ => None,
        },
    };
    Ok(ObjectSpec {
        pose: names.opt_array(&o.pose, "object.pose", "3", [0.0; 3])?,
        mass,
        density,
        com: names.opt_array(&o.com, "object.com", "2", com_default)?,
        from_outline,
        gravity: names.opt_array(&o.gravity, "object.gravity", "2", [0.0, -9.81])?,
        inertia,
        shape,
    })
}
