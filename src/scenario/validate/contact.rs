//! `[finger.contact]`: the contact point, normal, curvature and mode, by hand or placed on
//! the outline (`at = s`, `at = { piece | edge, t }`), and the check that every piece or edge
//! named exists.

use super::*;

/// `at = { piece = K, t = u }` or `{ edge = K, t = u }`: K a constant integer ≥ 0 (checked
/// against the outline in [`check_piece_refs`]), u a number in [0, 1] where constant.
pub(super) fn at_on_piece(
    table: &RawAtTable,
    p: &str,
    names: &Names<'_>,
    has_shape: bool,
) -> Result<ContactGeometry, ScenarioError> {
    let (key, k, on): (&str, &RawNum, fn(usize) -> PieceRef) = match (&table.piece, &table.edge) {
        (Some(k), None) => ("piece", k, PieceRef::Piece),
        (None, Some(k)) => ("edge", k, PieceRef::Edge),
        (Some(_), Some(_)) => {
            return Err(ScenarioError::Conflict {
                path: format!("{p}.at"),
                message: "give `piece` or `edge`, not both".to_owned(),
            })
        }
        (None, None) => {
            return Err(ScenarioError::Conflict {
                path: format!("{p}.at"),
                message: "missing `piece = K` or `edge = K` (with `t`)".to_owned(),
            })
        }
    };
    let kp = format!("{p}.at.{key}");
    let param = names.param(k, &kp).map_err(|e| match k {
        // `edge = "bottom"`: pieces and edges are numbered, not named.
        RawNum::Expr(text)
            if !text.is_empty() && text.chars().all(|c| c.is_alphanumeric() || c == '_') =>
        {
            ScenarioError::value(
                kp.clone(),
                format!("\"{text}\""),
                format!(
                    "must be a constant integer ≥ 0: {key}s are numbered, not named (`graspopt \
                     outline` lists them with their numbers)"
                ),
            )
        }
        _ => e,
    })?;
    let index = match param {
        Param::Const(v) if v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64 => v as usize,
        Param::Const(v) => {
            return Err(ScenarioError::value(
                kp,
                Shortest(v),
                "must be an integer ≥ 0 (a number of `graspopt outline`'s list)",
            ))
        }
        expr @ Param::Expr(_) => {
            return Err(ScenarioError::value(
                kp,
                expr,
                "must be a constant integer (it may not depend on a sweep variable; sweep `t`)",
            ))
        }
    };
    let tp = format!("{p}.at.t");
    let t = names.param(&table.t, &tp)?;
    if let Param::Const(v) = t {
        if !(0.0..=1.0).contains(&v) {
            return Err(ScenarioError::value(
                tp,
                Shortest(v),
                format!("must lie in [0, 1] (the fraction of the {key}'s length)"),
            ));
        }
    }
    if !has_shape {
        return Err(ScenarioError::value(
            format!("{p}.at"),
            format!("{{ {key} = {index}, t = {t} }}"),
            "`at` needs an [object.shape] to place the contact on",
        ));
    }
    Ok(ContactGeometry::OnPiece { on: on(index), t })
}

/// Every `at = { piece | edge = K, t }` names a piece or an edge of the outline (that of the
/// scenario's shape, or with a swept shape of its first valid point: the numbering is the same
/// at every point).
pub(super) fn check_piece_refs(
    fingers: &[FingerSpec],
    object: &ObjectSpec,
) -> Result<(), ScenarioError> {
    let Some(shape) = &object.shape else {
        return Ok(());
    };
    for (i, f) in fingers.iter().enumerate() {
        if let ContactGeometry::OnPiece { on, .. } = f.contact.geometry {
            if let Err(e) = shape.outline.s_of(on, 0.0) {
                let (key, k) = match on {
                    PieceRef::Piece(k) => ("piece", k),
                    PieceRef::Edge(k) => ("edge", k),
                };
                let what = match &shape.spec {
                    ShapeSpec::Circle { .. } => "the circle: ",
                    ShapeSpec::Ellipse { .. } => "the ellipse: ",
                    ShapeSpec::Rectangle { .. } => "the rectangle: ",
                    ShapeSpec::Polygon { .. } => "the polygon: ",
                    ShapeSpec::Path { .. } => "the path: ",
                };
                return Err(ScenarioError::value(
                    format!("finger[{i}].contact.at.{key}"),
                    k,
                    format!("{what}{e}"),
                ));
            }
        }
    }
    Ok(())
}

pub(super) fn contact_spec(
    raw: &RawContact,
    p: &str,
    names: &Names<'_>,
    has_shape: bool,
) -> Result<ContactSpec, ScenarioError> {
    let geometry = match &raw.at {
        Some(at) => {
            let given = [
                ("point", raw.point.is_some()),
                ("normal", raw.normal.is_some()),
                ("curvature", raw.curvature.is_some()),
                ("radius", raw.radius.is_some()),
            ];
            if let Some((key, _)) = given.iter().find(|(_, present)| *present) {
                return Err(ScenarioError::Conflict {
                    path: format!("{p}.{key}"),
                    message: format!(
                        "`at` places the contact on the shape (point, normal and curvature); \
                         give `at` or `{key}`, not both"
                    ),
                });
            }
            match at {
                RawAt::Fraction(at) => {
                    let at = names.param(at, &format!("{p}.at"))?;
                    if !has_shape {
                        return Err(ScenarioError::value(
                            format!("{p}.at"),
                            at,
                            "`at` needs an [object.shape] to place the contact on",
                        ));
                    }
                    ContactGeometry::At(at)
                }
                RawAt::Table(table) => at_on_piece(table, p, names, has_shape)?,
            }
        }
        None => {
            let curvature = match (&raw.curvature, &raw.radius) {
                (Some(_), Some(_)) => {
                    return Err(ScenarioError::Conflict {
                        path: p.to_owned(),
                        message: "give `curvature` or `radius`, not both".to_owned(),
                    })
                }
                (Some(k), None) => {
                    CurvatureSpec::Curvature(names.param(k, &format!("{p}.curvature"))?)
                }
                (None, Some(r)) => CurvatureSpec::Radius(names.param(r, &format!("{p}.radius"))?),
                (None, None) => {
                    return Err(ScenarioError::Conflict {
                        path: p.to_owned(),
                        message: "missing `curvature` (κo, 1/m) or `radius` (1/κo, m)".to_owned(),
                    })
                }
            };
            let missing = |key: &str| ScenarioError::Conflict {
                path: p.to_owned(),
                message: format!(
                    "missing key `{key}` (or place the contact on the shape with `at`)"
                ),
            };
            let point = raw.point.as_ref().ok_or_else(|| missing("point"))?;
            let normal = raw.normal.as_ref().ok_or_else(|| missing("normal"))?;
            ContactGeometry::Given {
                point: names.array(point, &format!("{p}.point"), "2")?,
                normal: names.param(normal, &format!("{p}.normal"))?,
                curvature,
            }
        }
    };
    let mode = match ContactMode::from_name(&raw.mode) {
        Some(m) => ModeSpec::Fixed(m),
        None => match names.names.iter().position(|n| *n == raw.mode) {
            Some(k) if names.modes[k] => ModeSpec::Var(k),
            Some(k) => {
                return Err(ScenarioError::value(
                    format!("{p}.mode"),
                    format!("\"{}\"", raw.mode),
                    if names.branches[k].is_some() {
                        "this sweep variable holds branches, not contact modes"
                    } else {
                        "this sweep variable holds numbers, not contact modes"
                    },
                ))
            }
            None => {
                let mut options = vec!["sliding", "rolling"];
                options.extend(
                    names
                        .names
                        .iter()
                        .zip(&names.modes)
                        .filter(|(_, m)| **m)
                        .map(|(n, _)| *n),
                );
                return Err(ScenarioError::value(
                    format!("{p}.mode"),
                    format!("\"{}\"", raw.mode),
                    format!(
                        "must be \"sliding\", \"rolling\" or a string sweep variable{}",
                        did_you_mean(&raw.mode, options.iter().copied())
                    ),
                ));
            }
        },
    };
    let opt = |v: &Option<RawNum>, key: &str| {
        v.as_ref()
            .map(|v| names.param(v, &format!("{p}.{key}")))
            .transpose()
    };
    Ok(ContactSpec {
        geometry,
        mode,
        friction: opt(&raw.friction, "friction")?,
        grip: opt(&raw.grip, "grip")?,
        limit: opt(&raw.limit, "limit")?,
        push: opt(&raw.push, "push")?,
    })
}
