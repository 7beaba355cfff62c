//! Validation: the raw file ([`super::raw`]) becomes a [`Scenario`], or the first broken
//! rule becomes a [`ScenarioError`] naming the field and its value.
//!
//! In order: the name; the grid (expressions elsewhere refer to its variables); `[forces]`
//! (whether a finger needs a `force`); the object; the fingers (chain, base, stiffness,
//! force, contact); `[select]`. Every number becomes a [`Param`], constant expressions
//! folded. Last, the rules of `rules.rs` whose inputs are all constant are run on the grasp
//! those constants make, by the same code that checks a swept value at a grid point
//! (`Scenario::check_constant_rules`); no placeholder values are involved.

use super::errors::ScenarioError;
use super::errors::{FieldPath, PointProblem, Shortest};
use super::grid::{Grid, SweepValues, SweepVar, MAX_GRID_POINTS};
use super::program::{fill, is_swept};
use super::raw::RawRobust;
use super::raw::{
    RawAt, RawAtTable, RawContact, RawFinger, RawNum, RawObject, RawScenario, RawShape,
    RawStiffness, RawSweepVar, RawValue,
};
use super::rules::{Rule, Violation};
use super::slots::{has_finite_square, TOO_LARGE};
use super::slots::{Field, ForceBounds, Slot};
use super::spec::{
    BaseSpec, ContactGeometry, ContactSpec, CurvatureSpec, FingerSpec, ForceMethod, ForceSpec,
    Inertia, JointSpec, Measure, ModeSpec, ObjectSpec, Objective, Param, Robust, Scenario, Select,
    ShapeInfo, StiffnessSpec, Varied, ASSIGN_METHODS,
};
use crate::chain::JointType;
use crate::contact::ContactMode;
use crate::equilibrium::AssignMethod;
use crate::expr::{is_identifier, is_reserved, Expr};
use crate::geometry::Vec3;
use crate::ik::{check_range, Branch, LimitsError, MAX_REVOLUTE_REACH};
use crate::shape::{Outline, OutlineOptions, PieceRef, ShapeSpec, CORNER_TURN};
use crate::suggest::did_you_mean;
use std::cell::RefCell;
use std::sync::Arc;

/// Names of the sweep variables, for compiling expressions.
struct Names<'a> {
    names: Vec<&'a str>,
    modes: Vec<bool>,
    /// For each variable that holds inverse-kinematics branches (`branch`), its first value.
    branches: Vec<Option<Branch>>,
}

impl Names<'_> {
    fn param(&self, raw: &RawNum, path: &str) -> Result<Param, ScenarioError> {
        match raw {
            RawNum::Num(v) => {
                if !v.is_finite() {
                    Err(ScenarioError::value(
                        path,
                        Shortest(*v),
                        "must be a finite number",
                    ))
                } else if !has_finite_square(*v) {
                    Err(ScenarioError::value(path, Shortest(*v), TOO_LARGE))
                } else {
                    Ok(Param::Const(*v))
                }
            }
            RawNum::Expr(src) => {
                let e =
                    Expr::parse(src, &self.names).map_err(|source| ScenarioError::Expression {
                        path: path.to_owned(),
                        source,
                    })?;
                if let Some(k) =
                    (0..self.names.len()).find(|&k| self.branches[k].is_some() && e.uses_var(k))
                {
                    return Err(ScenarioError::value(
                        path,
                        format!("\"{src}\""),
                        format!(
                            "`{}` is a branch variable and has no numeric value",
                            self.names[k]
                        ),
                    ));
                }
                if let Some(k) = (0..self.names.len()).find(|&k| self.modes[k] && e.uses_var(k)) {
                    return Err(ScenarioError::value(
                        path,
                        format!("\"{src}\""),
                        format!(
                            "`{}` is a contact-mode variable and has no numeric value",
                            self.names[k]
                        ),
                    ));
                }
                if e.is_constant() {
                    let v = e.eval(&[]).map_err(|source| ScenarioError::Evaluation {
                        path: path.to_owned(),
                        expr: src.clone(),
                        source,
                    })?;
                    if !has_finite_square(v) {
                        return Err(ScenarioError::value(
                            path,
                            format!("\"{src}\" = {}", Shortest(v)),
                            TOO_LARGE,
                        ));
                    }
                    Ok(Param::Const(v))
                } else {
                    Ok(Param::Expr(Box::new(e)))
                }
            }
        }
    }

    fn array<const N: usize>(
        &self,
        raw: &[RawNum],
        path: &str,
        expected: &'static str,
    ) -> Result<[Param; N], ScenarioError> {
        if raw.len() != N {
            return Err(ScenarioError::Length {
                path: path.to_owned(),
                expected,
                found: raw.len(),
            });
        }
        let mut out: [Param; N] = std::array::from_fn(|_| Param::ZERO);
        for (k, r) in raw.iter().enumerate() {
            out[k] = self.param(r, &format!("{path}[{k}]"))?;
        }
        Ok(out)
    }

    /// Every entry of a list of any length, each as a [`Param`].
    fn list(&self, raw: &[RawNum], path: &str) -> Result<Vec<Param>, ScenarioError> {
        raw.iter()
            .enumerate()
            .map(|(k, r)| self.param(r, &format!("{path}[{k}]")))
            .collect()
    }

    fn opt_array<const N: usize>(
        &self,
        raw: &Option<Vec<RawNum>>,
        path: &str,
        expected: &'static str,
        default: [f64; N],
    ) -> Result<[Param; N], ScenarioError> {
        match raw {
            Some(r) => self.array(r, path, expected),
            None => Ok(default.map(Param::Const)),
        }
    }
}

/// A constant-only expression, as in `from`, `to`, `values` and `scale`.
/// The most perturbations `[select] robust.samples` may ask for.
pub const MAX_ROBUST_SAMPLES: i64 = 4096;

/// The `i`-th prime (0-based: 2, 3, 5, …), by trial division (a handful of variables).
fn nth_prime(i: usize) -> u64 {
    let mut found = 0;
    let mut n = 1u64;
    loop {
        n += 1;
        if (2..n)
            .take_while(|d| d * d <= n)
            .all(|d| !n.is_multiple_of(d))
        {
            if found == i {
                return n;
            }
            found += 1;
        }
    }
}

/// `[select] robust`, validated against the sweep variables (see [`super::super::robust`]).
fn robust(raw: &RawRobust, grid: &Grid) -> Result<Robust, ScenarioError> {
    let numeric: Vec<&str> = grid
        .vars
        .iter()
        .filter(|v| !v.values.is_strings())
        .map(|v| v.name.as_str())
        .collect();
    let vary = match &raw.vary {
        Some(v) if !v.is_empty() => v,
        given => {
            return Err(ScenarioError::value(
                "select.robust.vary",
                if given.is_some() { "{}" } else { "nothing" },
                "must map at least one numeric sweep variable to its tolerance                  (e.g. vary = { s1 = 0.002 })",
            ))
        }
    };
    let mut tolerances: Vec<Option<f64>> = vec![None; grid.vars.len()];
    for (name, t) in vary {
        let path = format!("select.robust.vary.{name}");
        let Some(k) = grid.vars.iter().position(|v| &v.name == name) else {
            return Err(ScenarioError::value(
                path,
                name,
                format!(
                    "is not a sweep variable (the numeric ones: {}){}",
                    numeric.join(", "),
                    did_you_mean(name, numeric.iter().copied())
                ),
            ));
        };
        if grid.vars[k].values.is_strings() {
            return Err(ScenarioError::value(
                path,
                name,
                "is a contact-mode or branch variable; only numeric sweep variables can be varied",
            ));
        }
        let v = constant(t, &path)?;
        if !(v > 0.0 && v.is_finite()) {
            return Err(ScenarioError::value(
                path,
                Shortest(v),
                "must be > 0 (a tolerance in the variable's units)",
            ));
        }
        tolerances[k] = Some(v);
    }
    let vary = tolerances
        .iter()
        .enumerate()
        .filter_map(|(var, t)| t.map(|t| (var, t)))
        .enumerate()
        .map(|(i, (var, tolerance))| Varied {
            var,
            tolerance,
            prime: nth_prime(i),
        })
        .collect();
    let samples = raw.samples.unwrap_or(16);
    if !(1..=MAX_ROBUST_SAMPLES).contains(&samples) {
        return Err(ScenarioError::value(
            "select.robust.samples",
            samples,
            format!("must be an integer in 1..={MAX_ROBUST_SAMPLES}"),
        ));
    }
    const MEASURE: &str = "must be \"worst\" or a quantile q with 0 < q < 1";
    let measure = match &raw.measure {
        None => Measure::Worst,
        Some(RawNum::Expr(s)) if s.trim() == "worst" => Measure::Worst,
        Some(r) => {
            let shown = match r {
                RawNum::Num(v) => Shortest(*v).to_string(),
                RawNum::Expr(s) => format!("\"{s}\""),
            };
            let hint = did_you_mean(shown.trim_matches('"'), ["worst"]);
            match constant(r, "select.robust.measure") {
                Ok(q) if q > 0.0 && q < 1.0 => Measure::Quantile(q),
                Ok(q) => {
                    return Err(ScenarioError::value(
                        "select.robust.measure",
                        Shortest(q),
                        MEASURE,
                    ))
                }
                Err(_) => {
                    return Err(ScenarioError::value(
                        "select.robust.measure",
                        shown,
                        format!("{MEASURE}{hint}"),
                    ))
                }
            }
        }
    };
    Ok(Robust {
        vary,
        samples: samples as usize,
        measure,
    })
}

fn constant(raw: &RawNum, path: &str) -> Result<f64, ScenarioError> {
    let names = Names {
        names: Vec::new(),
        modes: Vec::new(),
        branches: Vec::new(),
    };
    // Without variables an expression folds to a constant; `param` guarantees it.
    match names.param(raw, path)? {
        Param::Const(v) => Ok(v),
        Param::Expr(e) => Err(ScenarioError::value(
            path,
            format!("\"{}\"", e.source()),
            "must be a constant",
        )),
    }
}

/// A list of numbers as written, for messages: `[0.03, "pi/4"]`.
fn show_nums(raw: &[RawNum]) -> String {
    let items: Vec<String> = raw
        .iter()
        .map(|r| match r {
            RawNum::Num(v) => Shortest(*v).to_string(),
            RawNum::Expr(e) => format!("\"{e}\""),
        })
        .collect();
    format!("[{}]", items.join(", "))
}

/// A list of strings as written, for messages.
fn show_strs(raw: &[String]) -> String {
    let items: Vec<String> = raw.iter().map(|t| format!("\"{t}\"")).collect();
    format!("[{}]", items.join(", "))
}

/// A stiffness as written, for messages.
fn show_stiffness(raw: &RawStiffness) -> String {
    match raw {
        RawStiffness::Diagonal(d) => show_nums(d),
        RawStiffness::Full(rows) => {
            let rows: Vec<String> = rows.iter().map(|r| show_nums(r)).collect();
            format!("[{}]", rows.join(", "))
        }
        RawStiffness::Prismatic(s) => format!("{{ prismatic = {} }}", show_nums(s)),
    }
}

fn joint_type(s: &str, path: &str) -> Result<JointType, ScenarioError> {
    match s {
        "revolute" => Ok(JointType::Revolute),
        "prismatic" => Ok(JointType::Prismatic),
        _ => Err(ScenarioError::value(
            path,
            format!("\"{s}\""),
            format!(
                "must be \"revolute\" or \"prismatic\"{}",
                did_you_mean(s, ["revolute", "prismatic"])
            ),
        )),
    }
}

fn sweep_var(name: &str, raw: &RawSweepVar) -> Result<SweepValues, ScenarioError> {
    let path = format!("sweep.{name}");
    if !is_identifier(name) || is_reserved(name) {
        return Err(ScenarioError::value(
            &path,
            format!("`{name}`"),
            "a sweep variable must be an identifier that is no constant or function name",
        ));
    }
    match (&raw.from, &raw.to, raw.steps, &raw.values) {
        (Some(from), Some(to), Some(steps), None) => {
            if steps < 1 {
                return Err(ScenarioError::value(
                    format!("{path}.steps"),
                    steps,
                    "must be an integer ≥ 1",
                ));
            }
            Ok(SweepValues::Range {
                from: constant(from, &format!("{path}.from"))?,
                to: constant(to, &format!("{path}.to"))?,
                steps: steps as u64,
            })
        }
        (None, None, None, Some(values)) => {
            if values.is_empty() {
                return Err(ScenarioError::value(
                    format!("{path}.values"),
                    "[]",
                    "must not be empty",
                ));
            }
            let is_mode =
                |v: &RawValue| matches!(v, RawValue::Str(s) if ContactMode::from_name(s).is_some());
            let is_branch =
                |v: &RawValue| matches!(v, RawValue::Str(s) if Branch::from_name(s).is_some());
            if !values.iter().any(is_mode) && values.iter().any(is_branch) {
                let mut branches = Vec::with_capacity(values.len());
                for (k, v) in values.iter().enumerate() {
                    match v {
                        RawValue::Str(s) if Branch::from_name(s).is_some() => {
                            branches.extend(Branch::from_name(s))
                        }
                        other => {
                            let shown = match other {
                                RawValue::Num(x) => x.to_string(),
                                RawValue::Str(s) => format!("\"{s}\""),
                            };
                            return Err(ScenarioError::value(
                                format!("{path}.values[{k}]"),
                                shown,
                                "a list of branches must hold only \"high\" and \"low\" \
                                 (numbers, modes and branches are not mixed)",
                            ));
                        }
                    }
                }
                return Ok(SweepValues::Branches(branches));
            }
            if values.iter().any(is_mode) {
                let mut modes = Vec::with_capacity(values.len());
                for (k, v) in values.iter().enumerate() {
                    let mode = match v {
                        RawValue::Str(s) => ContactMode::from_name(s),
                        RawValue::Num(_) => None,
                    };
                    match mode {
                        Some(m) => modes.push(m),
                        None => {
                            let other = v;
                            let shown = match other {
                                RawValue::Num(x) => x.to_string(),
                                RawValue::Str(s) => format!("\"{s}\""),
                            };
                            return Err(ScenarioError::value(format!("{path}.values[{k}]"), shown, "a list of contact modes must hold only \"sliding\" and \"rolling\" (numbers and modes are not mixed)"));
                        }
                    }
                }
                Ok(SweepValues::Modes(modes))
            } else {
                let mut nums = Vec::with_capacity(values.len());
                for (k, v) in values.iter().enumerate() {
                    let vp = format!("{path}.values[{k}]");
                    let raw = match v {
                        RawValue::Num(x) => RawNum::Num(*x),
                        // A word that is no expression: a mistyped mode or branch.
                        RawValue::Str(s) if is_identifier(s) && !is_reserved(s) => {
                            const WORDS: [&str; 4] = ["sliding", "rolling", "high", "low"];
                            return Err(ScenarioError::value(
                                vp,
                                format!("\"{s}\""),
                                format!(
                                    "a string value is a contact mode (\"sliding\", \"rolling\"), \
                                     a branch (\"high\", \"low\") or a constant expression{}",
                                    did_you_mean(s, WORDS)
                                ),
                            ));
                        }
                        RawValue::Str(s) => RawNum::Expr(s.clone()),
                    };
                    nums.push(constant(&raw, &vp)?);
                }
                Ok(SweepValues::Numbers(nums))
            }
        }
        _ => Err(ScenarioError::Conflict {
            path,
            message: "a sweep variable is either { from, to, steps } or { values = [...] }"
                .to_owned(),
        }),
    }
}

/// The keys of `[object.shape]` and the shape types they belong to.
const SHAPE_KEYS: &[(&str, &[&str])] = &[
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
const SHAPE_TYPES: &[&str] = &["circle", "ellipse", "rectangle", "polygon", "path"];

/// A shape value: a constant, or an expression of sweep variables (recorded in `swept` with
/// its path; the constant returned is then a placeholder, see [`shape_info`]).
fn shape_number(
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
fn shape_value_index(spec: &ShapeSpec, path: &str) -> Option<usize> {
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

fn shape_pair(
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
/// [`Outline`] (whose [`ShapeError`](super::super::shape::ShapeError) names the key and value).
fn shape_info(raw: &RawShape, names: &Names<'_>, grid: &Grid) -> Result<ShapeInfo, ScenarioError> {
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
        // Piece numbers must not change from point to point (SCENARIO.md, fixture designer).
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
fn shape_option(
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
fn shape_error(p: &str, source: crate::shape::ShapeError) -> ScenarioError {
    ScenarioError::Shape {
        path: source
            .key()
            .map_or_else(|| p.to_owned(), |k| format!("{p}.{k}")),
        source,
    }
}

/// How many grid points a swept shape is tried at for a valid outline.
const SWEPT_SEARCH: u64 = 4096;

/// `[object]`: a shape first (its centroid is `com`'s default), then `mass` or `density`.
fn object_spec(o: &RawObject, names: &Names<'_>, grid: &Grid) -> Result<ObjectSpec, ScenarioError> {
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
        (_, Some(_), Some(_)) if swept_shape => {
            return Err(ScenarioError::Conflict {
                path: "object.density".to_owned(),
                message: "`density` needs a constant shape in this version (its area gives \
                          the mass); with a swept shape value give `mass`"
                    .to_owned(),
            })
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
    // A swept circle, ellipse or rectangle stays centred on the origin; a swept polygon's
    // centroid moves, so its `com` must be given.
    if swept_shape && o.com.is_none() && matches!(o.shape.as_ref(), Some(s) if s.kind == "polygon")
    {
        return Err(ScenarioError::Conflict {
            path: "object.com".to_owned(),
            message: "a polygon with a swept value needs `com` (its centroid moves)".to_owned(),
        });
    }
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
        Some(r) => {
            let v = match names.param(r, "object.inertia")? {
                Param::Const(v) => v,
                Param::Expr(e) => {
                    return Err(ScenarioError::value(
                        "object.inertia",
                        format!("\"{}\"", e.source()),
                        "must be a constant (no sweep variables)",
                    ))
                }
            };
            if v <= 0.0 {
                return Err(ScenarioError::value(
                    "object.inertia",
                    Shortest(v),
                    "must be > 0",
                ));
            }
            Some(Inertia::Given(v))
        }
        // The uniform shape's, unless the centre of gravity is given apart from the shape.
        // (Not for a swept shape: its inertia changes per point; give `inertia`.)
        None => match (&shape, &o.com) {
            (Some(s), None) if !swept_shape => {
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
        gravity: names.opt_array(&o.gravity, "object.gravity", "2", [0.0, -9.81])?,
        inertia,
        shape,
    })
}

/// The joint stiffness of a finger of n joints (path `sp`): a diagonal n-vector or an n×n
/// matrix, by rows (its symmetry and definiteness are [`Rule::JointStiffness`]'s), or for two
/// joints `{ prismatic = [sx, sy] }`. The messages for two joints name the lengths of the
/// two-joint form.
fn stiffness_spec(
    raw: &RawStiffness,
    n: usize,
    sp: &str,
    names: &Names<'_>,
) -> Result<StiffnessSpec, ScenarioError> {
    if n == 2 {
        return Ok(match raw {
            RawStiffness::Diagonal(d) => {
                let [s1, s2]: [Param; 2] =
                    names.array(d, sp, "2 (a diagonal [s1, s2]) or a 2×2 matrix")?;
                StiffnessSpec::Joint(vec![s1, Param::ZERO, Param::ZERO, s2])
            }
            RawStiffness::Full(rows) => {
                if rows.len() != 2 {
                    return Err(ScenarioError::Length {
                        path: sp.to_owned(),
                        expected: "2 rows",
                        found: rows.len(),
                    });
                }
                let [a, b]: [Param; 2] = names.array(&rows[0], &format!("{sp}[0]"), "2")?;
                let [c, d]: [Param; 2] = names.array(&rows[1], &format!("{sp}[1]"), "2")?;
                StiffnessSpec::Joint(vec![a, b, c, d])
            }
            RawStiffness::Prismatic(s) => {
                StiffnessSpec::Prismatic(names.array(s, &format!("{sp}.prismatic"), "2")?)
            }
        });
    }
    let mismatch = |what: String| {
        ScenarioError::value(
            sp,
            show_stiffness(raw),
            format!("{what}; this finger has {n} joints (give an {n}-vector or an {n}×{n} matrix)"),
        )
    };
    let mut entries = vec![Param::ZERO; n * n];
    match raw {
        RawStiffness::Diagonal(d) => {
            if d.len() != n {
                return Err(mismatch(format!("has {} entries", d.len())));
            }
            for (k, v) in names.list(d, sp)?.into_iter().enumerate() {
                entries[k * n + k] = v;
            }
        }
        RawStiffness::Full(rows) => {
            if let Some(r) = rows
                .iter()
                .position(|r| r.len() != n)
                .filter(|_| rows.len() == n)
            {
                return Err(mismatch(format!("row {r} has {} entries", rows[r].len())));
            }
            if rows.len() != n {
                return Err(mismatch(format!("has {} rows", rows.len())));
            }
            for (r, row) in rows.iter().enumerate() {
                for (c, v) in names
                    .list(row, &format!("{sp}[{r}]"))?
                    .into_iter()
                    .enumerate()
                {
                    entries[r * n + c] = v;
                }
            }
        }
        RawStiffness::Prismatic(_) => {
            return Err(ScenarioError::value(
                sp,
                show_stiffness(raw),
                format!(
                    "the stiffness at the contact (`prismatic`) is for two-joint fingers; \
                     this finger has {n} joints"
                ),
            ))
        }
    }
    Ok(StiffnessSpec::Joint(entries))
}

fn finger_spec(
    i: usize,
    raw: &RawFinger,
    names: &Names<'_>,
    assigning: bool,
    has_shape: bool,
) -> Result<FingerSpec, ScenarioError> {
    let p = format!("finger[{i}]");
    if raw.name.is_empty() {
        return Err(ScenarioError::value(
            format!("{p}.name"),
            "\"\"",
            "must not be empty",
        ));
    }
    if raw.locator == Some(true) {
        return locator_spec(&p, raw, names, assigning, has_shape);
    }
    let zero = || [Param::ZERO, Param::ZERO, Param::ZERO];
    let (joints, tip) = match (&raw.links, &raw.joints) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: "give either `links` (with `angles`) or `joints`, not both".to_owned(),
            })
        }
        (None, None) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: "missing the chain: give `links` and `angles`, or `joints` and `tip`"
                    .to_owned(),
            })
        }
        (Some(links), None) => {
            let n = links.len();
            if n < 2 {
                return Err(ScenarioError::JointCount {
                    path: format!("{p}.links"),
                    found: n,
                });
            }
            for (key, len, shown) in [
                (
                    "angles",
                    raw.angles.as_ref().map(Vec::len),
                    raw.angles.as_deref().map(show_nums),
                ),
                (
                    "types",
                    raw.types.as_ref().map(Vec::len),
                    raw.types.as_deref().map(show_strs),
                ),
            ] {
                if let (Some(len), Some(shown)) = (len, shown) {
                    if len != n {
                        return Err(ScenarioError::value(
                            format!("{p}.{key}"),
                            shown,
                            format!("has {len} entries but `links` has {n} (one per joint)"),
                        ));
                    }
                }
            }
            if raw.tip.is_some() {
                return Err(ScenarioError::Conflict { path: format!("{p}.tip"), message: "`tip` goes with `joints`; with `links` the tip is at the end of the last link".to_owned() });
            }
            let kinds = match &raw.types {
                Some(t) => t
                    .iter()
                    .enumerate()
                    .map(|(j, t)| joint_type(t, &format!("{p}.types[{j}]")))
                    .collect::<Result<Vec<_>, _>>()?,
                None => vec![JointType::Revolute; n],
            };
            let links = names.list(links, &format!("{p}.links"))?;
            let angles = match &raw.angles {
                Some(angles) => names
                    .list(angles, &format!("{p}.angles"))?
                    .into_iter()
                    .map(Some)
                    .collect(),
                None => vec![None; n],
            };
            let specs = kinds
                .iter()
                .zip(angles)
                .enumerate()
                .map(|(j, (&kind, q))| JointSpec {
                    kind,
                    offset: if j == 0 {
                        zero()
                    } else {
                        [links[j - 1].clone(), Param::ZERO, Param::ZERO]
                    },
                    q,
                })
                .collect();
            (specs, [links[n - 1].clone(), Param::ZERO])
        }
        (None, Some(joints)) => {
            if joints.len() < 2 {
                return Err(ScenarioError::JointCount {
                    path: format!("{p}.joints"),
                    found: joints.len(),
                });
            }
            for key in [
                ("angles", raw.angles.is_some()),
                ("types", raw.types.is_some()),
            ] {
                if key.1 {
                    return Err(ScenarioError::Conflict {
                        path: format!("{p}.{}", key.0),
                        message: format!("`{}` goes with `links`, not with `joints`", key.0),
                    });
                }
            }
            let mut specs = Vec::with_capacity(joints.len());
            for (j, rj) in joints.iter().enumerate() {
                let jp = format!("{p}.joints[{j}]");
                let kind = match &rj.kind {
                    Some(t) => joint_type(t, &format!("{jp}.type"))?,
                    None => JointType::Revolute,
                };
                specs.push(JointSpec {
                    kind,
                    offset: names.opt_array(&rj.offset, &format!("{jp}.offset"), "3", [0.0; 3])?,
                    q: rj
                        .q
                        .as_ref()
                        .map(|q| names.param(q, &format!("{jp}.q")))
                        .transpose()?,
                });
            }
            let Some(tip) = &raw.tip else {
                return Err(ScenarioError::Conflict { path: p, message: "`joints` needs `tip`, the fingertip-circle centre in the last joint's frame".to_owned() });
            };
            if tip.len() != 2 && tip.len() != 3 {
                return Err(ScenarioError::Length {
                    path: format!("{p}.tip"),
                    expected: "2 (or 3)",
                    found: tip.len(),
                });
            }
            let tip: [Param; 2] = names.array(&tip[..2], &format!("{p}.tip"), "2")?;
            (specs, tip)
        }
    };
    let base = match (&raw.base_angle, &raw.base) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: "give `base_angle` or a fixed `base`, not both".to_owned(),
            })
        }
        (Some(a), None) => BaseSpec::Derived(names.param(a, &format!("{p}.base_angle"))?),
        (None, Some(b)) => BaseSpec::Fixed(names.array(b, &format!("{p}.base"), "3")?),
        (None, None) => BaseSpec::Derived(Param::ZERO),
    };
    let given = joints.iter().filter(|j| j.q.is_some()).count();
    let n = joints.len();
    if n > 2 {
        // No inverse kinematics for n > 2 (`docs/scenario.md#fingers-of-more-than-two-joints`).
        if let Some(b) = &raw.branch {
            return Err(ScenarioError::value(
                format!("{p}.branch"),
                format!("\"{b}\""),
                format!("`branch` is for two-joint fingers; this finger has {n} joints"),
            ));
        }
        if given == 0 && matches!(base, BaseSpec::Fixed(_)) {
            return Err(ScenarioError::Conflict {
                path: p,
                message: format!(
                    "a fixed `base` with {n} joints needs the joint values (`angles`, or `q` \
                     in every joint): inverse kinematics is for two-joint fingers"
                ),
            });
        }
    }
    // A branch variable: its index, and the first value's branch as the constant one.
    let branch_var = match &raw.branch {
        Some(b) if Branch::from_name(b).is_none() => names
            .names
            .iter()
            .position(|n| n == b)
            .filter(|&k| names.branches[k].is_some()),
        _ => None,
    };
    let solve = match (given, &base, &raw.branch) {
        (0, BaseSpec::Fixed(_), branch) => Some(match (branch, branch_var) {
            (_, Some(k)) => names.branches[k].unwrap_or(Branch::High),
            (None, _) => Branch::High,
            (Some(b), None) => Branch::from_name(b).ok_or_else(|| {
                // A sweep variable of another kind, named as a branch.
                if let Some(k) = names.names.iter().position(|n| n == b) {
                    return ScenarioError::value(
                        format!("{p}.branch"),
                        format!("\"{b}\""),
                        if names.modes[k] {
                            "this sweep variable holds contact modes, not branches (\"high\", \"low\")"
                        } else {
                            "this sweep variable holds numbers, not branches (\"high\", \"low\")"
                        },
                    );
                }
                let mut options = vec!["high", "low"];
                options.extend(
                    names
                        .names
                        .iter()
                        .zip(&names.branches)
                        .filter(|(_, b)| b.is_some())
                        .map(|(n, _)| *n),
                );
                ScenarioError::value(
                    format!("{p}.branch"),
                    format!("\"{b}\""),
                    format!(
                        "must be \"high\", \"low\" or a branch sweep variable{}",
                        did_you_mean(b, options.iter().copied())
                    ),
                )
            })?,
        }),
        (0, _, _) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: if raw.links.is_some() {
                    "`links` needs `angles`, unless a fixed `base` lets inverse kinematics \
                     solve them"
                } else {
                    "every joint needs `q`, unless a fixed `base` lets inverse kinematics \
                     solve them"
                }
                .to_owned(),
            })
        }
        (_, _, Some(b)) if given == joints.len() => {
            return Err(ScenarioError::value(
                format!("{p}.branch"),
                format!("\"{b}\""),
                "`branch` chooses an inverse-kinematics solution; this finger's joint \
                 values are given",
            ))
        }
        (_, _, _) if given < joints.len() => {
            return Err(ScenarioError::Conflict {
                path: format!("{p}.joints"),
                message: format!(
                    "`q` is given for {given} of {} joints: give every joint value, or \
                     none (with a fixed `base`, to solve them)",
                    joints.len()
                ),
            })
        }
        _ => None,
    };
    let limits = raw
        .limits
        .as_ref()
        .map(|rows| limits_rows(rows, &joints, &format!("{p}.limits"), names))
        .transpose()?;
    let sp = format!("{p}.stiffness");
    let stiffness = stiffness_spec(&raw.stiffness, n, &sp, names)?;
    let force = match &raw.force {
        Some(f) => Some(names.array(f, &format!("{p}.force"), "2")?),
        None if assigning => None,
        None => {
            return Err(ScenarioError::Conflict { path: p, message: "missing `force` (the force of the object on the finger, [fx, fy] in Σb); it is required unless [forces] assigns forces".to_owned() })
        }
    };
    let contact = finger_contact(&p, raw, names, assigning, has_shape)?;
    let tip_radius = names.param(&raw.tip_radius, &format!("{p}.tip_radius"))?;
    Ok(FingerSpec {
        name: raw.name.clone(),
        locator: false,
        joints,
        tip,
        tip_radius,
        base,
        solve,
        branch_var,
        limits,
        stiffness,
        force,
        contact,
    })
}

/// A finger's `[finger.contact]` (path `{p}.contact`) with the rules that depend on how forces
/// are obtained: a rolling contact needs `friction` when they are assigned, and `push` sets an
/// assigned force (with `assign = "given"` it is an error).
fn finger_contact(
    p: &str,
    raw: &RawFinger,
    names: &Names<'_>,
    assigning: bool,
    has_shape: bool,
) -> Result<ContactSpec, ScenarioError> {
    let contact = contact_spec(&raw.contact, &format!("{p}.contact"), names, has_shape)?;
    if assigning
        && contact.friction.is_none()
        && contact.mode != ModeSpec::Fixed(ContactMode::Sliding)
    {
        return Err(ScenarioError::Conflict {
            path: format!("{p}.contact"),
            message: "a rolling contact needs `friction` when [forces] assigns forces".to_owned(),
        });
    }
    if let (false, Some(push)) = (assigning, &contact.push) {
        return Err(ScenarioError::value(
            format!("{p}.contact.push"),
            push,
            "`push` sets the normal force that [forces] assigns; with `assign = \"given\"` \
             give this finger's `force` instead",
        ));
    }
    Ok(contact)
}

/// A `locator = true` finger (path `p`): a fixed pin with `tip_radius`, `stiffness =
/// { prismatic = [s_normal, s_tangent] }` (N/m), a contact and, with given forces, `force`.
/// Every key of a chain is an error naming it.
fn locator_spec(
    p: &str,
    raw: &RawFinger,
    names: &Names<'_>,
    assigning: bool,
    has_shape: bool,
) -> Result<FingerSpec, ScenarioError> {
    let chain_keys = [
        ("links", raw.links.is_some()),
        ("joints", raw.joints.is_some()),
        ("angles", raw.angles.is_some()),
        ("types", raw.types.is_some()),
        ("tip", raw.tip.is_some()),
        ("base", raw.base.is_some()),
        ("base_angle", raw.base_angle.is_some()),
        ("branch", raw.branch.is_some()),
        ("limits", raw.limits.is_some()),
    ];
    if let Some((key, _)) = chain_keys.iter().find(|(_, given)| *given) {
        return Err(ScenarioError::Conflict {
            path: format!("{p}.{key}"),
            message: format!(
                "a locator (`locator = true`) is a fixed pin with no chain: `{key}` does not \
                 apply (give `tip_radius`, `stiffness = {{ prismatic = [s_normal, s_tangent] }}` \
                 and the contact)"
            ),
        });
    }
    let sp = format!("{p}.stiffness");
    let stiffness = match &raw.stiffness {
        RawStiffness::Prismatic(s) => {
            StiffnessSpec::Prismatic(names.array(s, &format!("{sp}.prismatic"), "2")?)
        }
        other => {
            return Err(ScenarioError::value(
                sp,
                show_stiffness(other),
                "a locator's stiffness is its two springs at the contact: write \
                 `{ prismatic = [s_normal, s_tangent] }` (N/m)",
            ))
        }
    };
    let force = match &raw.force {
        Some(f) => Some(names.array(f, &format!("{p}.force"), "2")?),
        None if assigning => None,
        None => {
            return Err(ScenarioError::Conflict { path: p.to_owned(), message: "missing `force` (the force of the object on the locator, [fx, fy] in Σb); it is required unless [forces] assigns forces".to_owned() })
        }
    };
    let contact = finger_contact(p, raw, names, assigning, has_shape)?;
    Ok(FingerSpec {
        name: raw.name.clone(),
        locator: true,
        joints: Vec::new(),
        tip: [Param::ZERO, Param::ZERO],
        tip_radius: names.param(&raw.tip_radius, &format!("{p}.tip_radius"))?,
        base: BaseSpec::Derived(Param::ZERO),
        solve: None,
        branch_var: None,
        limits: None,
        stiffness,
        force,
        contact,
    })
}

/// The `limits` of a finger (path `lp`): one row `[lo, hi]` per joint, each bound a number
/// or an expression of sweep variables; a row of constants is checked here by the rule of
/// [`check_range`] (a swept one at each point).
fn limits_rows(
    rows: &[Vec<RawNum>],
    joints: &[JointSpec],
    lp: &str,
    names: &Names<'_>,
) -> Result<Vec<[Param; 2]>, ScenarioError> {
    let n = joints.len();
    if rows.len() != n {
        return Err(ScenarioError::value(
            lp.to_owned(),
            format!("{} rows", rows.len()),
            format!("needs one [lo, hi] per joint: {n} rows for this finger of {n} joints"),
        ));
    }
    let shown = || {
        let rows: Vec<String> = rows.iter().map(|r| show_nums(r)).collect();
        format!("[{}]", rows.join(", "))
    };
    let mut out = Vec::with_capacity(n);
    for (j, (row, joint)) in rows.iter().zip(joints).enumerate() {
        if row.len() != 2 {
            return Err(ScenarioError::Length {
                path: format!("{lp}[{j}]"),
                expected: "2 ([lo, hi])",
                found: row.len(),
            });
        }
        let lo = names.param(&row[0], &format!("{lp}[{j}][0]"))?;
        let hi = names.param(&row[1], &format!("{lp}[{j}][1]"))?;
        if let (Some(l), Some(h)) = (lo.constant(), hi.constant()) {
            let revolute = joint.kind == JointType::Revolute;
            check_range(j, l, h, revolute)
                .map_err(|e| ScenarioError::value(lp.to_owned(), shown(), limits_message(&e)))?;
        }
        out.push([lo, hi]);
    }
    Ok(out)
}

/// A [`LimitsError`] with its numbers in the shortest form ([`Shortest`]).
fn limits_message(e: &LimitsError) -> String {
    match *e {
        LimitsError::Reversed { joint, lo, hi } => {
            format!("limits[{joint}]: lo {} > hi {}", Shortest(lo), Shortest(hi))
        }
        LimitsError::FarFromZero { joint, lo, hi } => format!(
            "limits[{joint}]: a revolute range must reach within {} rad of zero (a joint \
             value shifted by 2kπ into [{}, {}] would lose the precision the kinematics needs)",
            Shortest(MAX_REVOLUTE_REACH),
            Shortest(lo),
            Shortest(hi)
        ),
        _ => e.to_string(),
    }
}

/// `at = { piece = K, t = u }` or `{ edge = K, t = u }`: K a constant integer ≥ 0 (checked
/// against the outline in [`check_piece_refs`]), u a number in [0, 1] where constant.
fn at_on_piece(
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
    let index = match names.param(k, &kp)? {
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
fn check_piece_refs(fingers: &[FingerSpec], object: &ObjectSpec) -> Result<(), ScenarioError> {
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

fn contact_spec(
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

impl TryFrom<RawScenario> for Scenario {
    type Error = ScenarioError;

    fn try_from(raw: RawScenario) -> Result<Self, Self::Error> {
        if raw.name.is_empty()
            || !raw
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(ScenarioError::value(
                "name",
                format!("\"{}\"", raw.name),
                "must match [A-Za-z0-9_-]+",
            ));
        }
        // The grid first: expressions elsewhere refer to its variables.
        let mut grid = Grid::default();
        if let Some(sweep) = &raw.sweep {
            for (name, var) in &sweep.0 {
                grid.vars.push(SweepVar {
                    name: name.clone(),
                    values: sweep_var(name, var)?,
                });
            }
        }
        let mut total: u64 = 1;
        for v in &grid.vars {
            total = total.checked_mul(v.values.len()).filter(|t| *t <= MAX_GRID_POINTS).ok_or_else(|| {
                ScenarioError::value("sweep", format!("{} × …", v.values.len()), format!("the grid has more than {MAX_GRID_POINTS} points; split it or coarsen it"))
            })?;
        }
        let names = Names {
            names: grid.vars.iter().map(|v| v.name.as_str()).collect(),
            modes: grid
                .vars
                .iter()
                .map(|v| matches!(v.values, SweepValues::Modes(_)))
                .collect(),
            branches: grid.vars.iter().map(|v| v.values.branch(0)).collect(),
        };

        let forces = match &raw.forces {
            None => ForceSpec::Given,
            Some(f) => {
                let name = f.assign.as_deref().unwrap_or("given");
                let Some(&(_, method)) = ASSIGN_METHODS.iter().find(|(n, _)| *n == name) else {
                    let options = ASSIGN_METHODS.iter().map(|(n, _)| *n);
                    let listed: Vec<String> = options.clone().map(|n| format!("\"{n}\"")).collect();
                    return Err(ScenarioError::value(
                        "forces.assign",
                        format!("\"{name}\""),
                        format!(
                            "must be one of {}{}",
                            listed.join(", "),
                            did_you_mean(name, options)
                        ),
                    ));
                };
                match method {
                    None => ForceSpec::Given,
                    Some(method) => {
                        // A contact's own `grip` or `push` stands for `[forces] grip`, its own
                        // `limit` or `push` for `[forces] limit`.
                        let contacts = raw.finger.iter().map(|f| &f.contact);
                        let own_grips = contacts
                            .clone()
                            .all(|c| c.grip.is_some() || c.push.is_some());
                        let own_limits = contacts
                            .clone()
                            .all(|c| c.limit.is_some() || c.push.is_some());
                        let grip = match &f.grip {
                            Some(grip) => Some(names.param(grip, "forces.grip")?),
                            None if own_grips && !raw.finger.is_empty() => None,
                            None => {
                                return Err(ScenarioError::Conflict { path: "forces".to_owned(), message: "missing `grip` (the minimum normal push, N), required when forces are assigned unless every contact gives its own `grip` or `push`".to_owned() });
                            }
                        };
                        let limit = f
                            .limit
                            .as_ref()
                            .map(|l| names.param(l, "forces.limit"))
                            .transpose()?;
                        let has_limit = limit.is_some() || own_limits;
                        if method == ForceMethod::Program(AssignMethod::MaxMargin) && !has_limit {
                            return Err(ScenarioError::Conflict {
                                path: "forces".to_owned(),
                                message: "`max_margin` needs a `limit` (here, or a `limit` or \
                                          `push` at every contact)"
                                    .to_owned(),
                            });
                        }
                        if method == ForceMethod::MaxStability && !has_limit {
                            return Err(ScenarioError::Conflict {
                                path: "forces".to_owned(),
                                message:
                                    "`max_stability` needs a `limit` (the maximum normal push, N; \
                                     here, or a `limit` or `push` at every contact)"
                                        .to_owned(),
                            });
                        }
                        ForceSpec::Assign {
                            method,
                            grip,
                            limit,
                        }
                    }
                }
            }
        };
        let assigning = !matches!(forces, ForceSpec::Given);

        let object = match &raw.object {
            Some(o) => object_spec(o, &names, &grid)?,
            None => ObjectSpec {
                pose: [0.0; 3].map(Param::Const),
                mass: Param::ZERO,
                density: None,
                com: [0.0; 2].map(Param::Const),
                gravity: [0.0, -9.81].map(Param::Const),
                inertia: None,
                shape: None,
            },
        };

        if raw.finger.is_empty() {
            return Err(ScenarioError::Conflict {
                path: "finger".to_owned(),
                message: "a scenario needs at least one [[finger]]".to_owned(),
            });
        }
        let mut fingers: Vec<FingerSpec> = Vec::with_capacity(raw.finger.len());
        for (i, rf) in raw.finger.iter().enumerate() {
            if let Some(first) = fingers.iter().position(|f| f.name == rf.name) {
                return Err(ScenarioError::DuplicateName {
                    path: format!("finger[{i}].name"),
                    name: rf.name.clone(),
                    first,
                });
            }
            fingers.push(finger_spec(
                i,
                rf,
                &names,
                assigning,
                object.shape.is_some(),
            )?);
        }
        check_piece_refs(&fingers, &object)?;
        if let ForceSpec::Assign {
            method: ForceMethod::Program(AssignMethod::MaxMargin),
            ..
        } = forces
        {
            if fingers
                .iter()
                .all(|f| f.contact.mode == ModeSpec::Fixed(ContactMode::Sliding))
            {
                return Err(ScenarioError::Conflict {
                    path: "forces.assign".to_owned(),
                    message: "`max_margin` needs at least one rolling contact".to_owned(),
                });
            }
        }

        let select = match &raw.select {
            None => None,
            Some(s) => {
                let objective = match &s.objective {
                    None => Objective::default(),
                    Some(name) => match Objective::ALL.iter().find(|(n, _)| n == name) {
                        Some(&(_, o)) => o,
                        None => {
                            return Err(ScenarioError::value(
                                "select.objective",
                                format!("\"{name}\""),
                                "the objectives are \"lambda_min\" and \"natural_freq\"",
                            ))
                        }
                    },
                };
                let mut scale = Vec3::repeat(1.0);
                if let Some(sc) = &s.scale {
                    if sc.len() != 3 {
                        return Err(ScenarioError::Length {
                            path: "select.scale".to_owned(),
                            expected: "3",
                            found: sc.len(),
                        });
                    }
                    for (k, r) in sc.iter().enumerate() {
                        let path = format!("select.scale[{k}]");
                        let v = constant(r, &path)?;
                        if v <= 0.0 {
                            return Err(ScenarioError::value(path, Shortest(v), "must be > 0"));
                        }
                        scale[k] = v;
                    }
                }
                let top = s.top.unwrap_or(10);
                if top < 1 {
                    return Err(ScenarioError::value(
                        "select.top",
                        top,
                        "must be an integer ≥ 1",
                    ));
                }
                if objective == Objective::NaturalFreq {
                    object.check_modal("select.objective")?;
                }
                let distinct = match &s.distinct {
                    None => 0.0,
                    Some(r) => {
                        let v = constant(r, "select.distinct")?;
                        if v < 0.0 {
                            return Err(ScenarioError::value(
                                "select.distinct",
                                Shortest(v),
                                "must be ≥ 0 (a distance in grid steps)",
                            ));
                        }
                        v
                    }
                };
                Some(Select {
                    objective,
                    scale,
                    top: top as usize,
                    refine: s.refine.unwrap_or(false),
                    distinct,
                    robust: s.robust.as_ref().map(|r| robust(r, &grid)).transpose()?,
                })
            }
        };

        let mut scenario = Scenario {
            name: raw.name.clone(),
            description: raw.description.clone(),
            object,
            fingers,
            grid,
            select,
            forces,
            detail: raw.output.as_ref().and_then(|o| o.detail).unwrap_or(false),
            warnings: Vec::new(),
        };
        scenario.check_constant_rules()?;
        scenario.warnings = scenario.unused_variables();
        Ok(scenario)
    }
}

impl ObjectSpec {
    /// Checks that the modal outputs can exist, for a feature (`field`) that needs them:
    /// an `inertia` is given and `mass` is not a constant ≤ 0.
    fn check_modal(&self, field: &str) -> Result<(), ScenarioError> {
        if self.inertia.is_none() {
            return Err(ScenarioError::Conflict {
                path: field.to_owned(),
                message: "`natural_freq` needs `object.inertia` (and `object.mass` > 0)".to_owned(),
            });
        }
        match self.mass.constant() {
            Some(m) if m <= 0.0 => Err(ScenarioError::value(
                "object.mass",
                Shortest(m),
                "must be > 0 for `natural_freq`",
            )),
            _ => Ok(()),
        }
    }
}

impl Scenario {
    /// Runs every rule whose inputs are all constant on the grasp the constants make (the
    /// per-point rule functions themselves); a failure names the field and its value.
    fn check_constant_rules(&self) -> Result<(), ScenarioError> {
        let mut grasp = self.empty_grasp();
        let mut bounds = ForceBounds::default();
        // A planning status (a constant `at` on a corner) is a status at every point, not a
        // scenario error; the rules that read that contact are then left to the points.
        let mut status_at = None;
        if let Err(e) = fill(self, None, &mut grasp, &mut bounds) {
            let path = e.field.to_string();
            match e.problem {
                PointProblem::Status(_) => status_at = e.field.finger,
                PointProblem::Rule(rule) => {
                    return Err(ScenarioError::value(path, self.shown_field(e.field), rule))
                }
                // Constants are folded and checked to be finite when they are read, so this
                // is only reachable for a scenario built by hand.
                PointProblem::Eval(source) => {
                    return Err(ScenarioError::Evaluation {
                        path,
                        expr: self.shown_field(e.field),
                        source,
                    })
                }
            }
        }
        for rule in Rule::all(self) {
            if is_swept(self, rule) || status_at.is_some_and(|i| rule.reads(Slot::At(i))) {
                continue;
            }
            let Err(violation) = rule.check(&grasp, &bounds) else {
                continue;
            };
            let path = rule.field_slot(self).field().to_string();
            return Err(match violation {
                Violation::Rule(problem) => ScenarioError::value(path, self.shown(rule), problem),
                Violation::Curvature { kappa_o, kappa_f } => ScenarioError::value(
                    path,
                    format!(
                        "κo = {}, κf = 1/tip_radius = {}",
                        Shortest(kappa_o),
                        Shortest(kappa_f)
                    ),
                    "κo + κf must be > 0 (the surfaces must touch at one point)",
                ),
                Violation::BaseMiss(miss) => ScenarioError::BaseMiss {
                    path,
                    distance: miss.distance,
                    angle: miss.angle,
                },
            });
        }
        Ok(())
    }

    /// The value of the (first) number of `field`, as written, for messages.
    fn shown_field(&self, field: FieldPath) -> String {
        let mut shown = None;
        self.fields(|f| {
            if let Field::Num(slot, p) = f {
                if shown.is_none() && slot.field() == field {
                    shown = Some(p.to_string());
                }
            }
        });
        shown.unwrap_or_default()
    }

    /// The values a rule reads, as written, for messages.
    fn shown(&self, rule: Rule) -> String {
        let show = |slot: Slot| self.param(slot).map_or_else(String::new, Param::to_string);
        match rule {
            Rule::JointStiffness(i) => match self.fingers.get(i).map(|f| &f.stiffness) {
                Some(StiffnessSpec::Joint(e)) if self.fingers[i].joints.len() > 2 => {
                    let n = self.fingers[i].joints.len();
                    let rows: Vec<String> = e
                        .chunks(n.max(1))
                        .map(|r| {
                            let r: Vec<String> = r.iter().map(Param::to_string).collect();
                            format!("[{}]", r.join(", "))
                        })
                        .collect();
                    format!("[{}]", rows.join(", "))
                }
                _ => {
                    let s = |k| show(Slot::Stiffness(i, k));
                    format!("[[{}, {}], [{}, {}]]", s(0), s(1), s(2), s(3))
                }
            },
            Rule::PrismaticStiffness(i) => format!(
                "[{}, {}]",
                show(Slot::Prismatic(i, 0)),
                show(Slot::Prismatic(i, 1))
            ),
            Rule::ForceSize(i) => {
                format!("[{}, {}]", show(Slot::Force(i, 0)), show(Slot::Force(i, 1)))
            }
            Rule::Weight => format!(
                "mass {}, gravity [{}, {}]",
                show(Slot::Mass),
                show(Slot::Gravity(0)),
                show(Slot::Gravity(1))
            ),
            other => show(other.field_slot(self)),
        }
    }

    /// Warnings for sweep variables that nothing uses.
    fn unused_variables(&self) -> Vec<String> {
        (0..self.grid.vars.len())
            .filter(|&k| !self.uses_var(k))
            .map(|k| {
                format!(
                    "sweep variable `{}` is not used by any value",
                    self.grid.vars[k].name
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Example 1 of the paper, sliding (one file of `scenarios/`, inlined so that these
    /// tests do not depend on it).
    const EX1: &str = r#"name = "ex1"
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [3, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = 100
mode = "sliding"
[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-3, 0]
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = 100
mode = "sliding"
"#;

    fn edit(from: &str, to: &str) -> String {
        assert!(EX1.contains(from), "{from:?}");
        EX1.replacen(from, to, 1)
    }

    fn err(text: &str) -> String {
        Scenario::from_toml(text).unwrap_err().to_string()
    }

    #[test]
    fn constant_expressions_are_folded_and_swept_ones_kept() {
        let s = Scenario::from_toml(
            &(edit("tip_radius = 0.005", "tip_radius = \"0.01/2\"")
                + "[sweep]\nq = { values = [0.1] }\n"),
        )
        .unwrap();
        assert_eq!(s.fingers[0].tip_radius, Param::Const(0.005));
        let s = Scenario::from_toml(
            &(edit("angles = [\"pi/4\"", "angles = [\"q\"") + "[sweep]\nq = { values = [0.1] }\n"),
        )
        .unwrap();
        assert!(!s.fingers[0].joints[0].q.as_ref().unwrap().is_constant());
        assert!(s.warnings.is_empty());
        assert_eq!(s.fingers[0].joints.len(), 2);
        assert_eq!(s.fingers[0].tip, [Param::Const(0.03), Param::ZERO]);
    }

    #[test]
    fn a_constant_rule_is_a_scenario_error_with_path_and_value() {
        assert_eq!(
            err(&edit("tip_radius = 0.005", "tip_radius = \"-0.005\"")),
            "finger[0].tip_radius: must be > 0 (got -0.005)"
        );
        assert_eq!(
            err(&edit("stiffness = [1, 1]", "stiffness = [[1, 2], [2, 1]]")),
            "finger[0].stiffness: must be symmetric positive definite (got [[1, 2], [2, 1]])"
        );
        assert_eq!(
            err(&(EX1.to_owned() + "[forces]\nassign = \"min_max\"\ngrip = 2\nlimit = 1\n")),
            "forces.limit: must be ≥ grip (got 1)"
        );
        assert_eq!(
            err(&edit("curvature = 100", "radius = 0")),
            "finger[0].contact.radius: must not be 0 (use curvature = 0 for a flat surface) (got 0)"
        );
        let e = err(&edit("curvature = 100", "curvature = -300"));
        assert!(
            e.starts_with("finger[0].contact.curvature: κo + κf must be > 0"),
            "{e}"
        );
        assert!(e.contains("κo = -300, κf = 1/tip_radius = 200"), "{e}");
    }

    #[test]
    fn the_same_rule_with_a_swept_input_is_left_to_the_points() {
        let sweep = "[sweep]\ns = { values = [-1, 1] }\n";
        for (from, to) in [
            ("tip_radius = 0.005", "tip_radius = \"0.005*s\""),
            ("stiffness = [1, 1]", "stiffness = [[\"s\", 2], [2, 1]]"),
            ("curvature = 100", "curvature = \"-300*s\""),
            ("curvature = 100", "radius = \"0.01*(s + 1)\""),
            // A swept fixed base: once a NaN placeholder made this a scenario error.
            (
                "links = [0.03, 0.03]",
                "base = [\"0.025*s\", -0.04, 0]\nlinks = [0.03, 0.03]",
            ),
        ] {
            let text = edit(from, to) + sweep;
            assert!(
                Scenario::from_toml(&text).is_ok(),
                "{to}: {:?}",
                Scenario::from_toml(&text)
            );
        }
        // A constant base that misses is caught whatever else is swept.
        let text = edit(
            "links = [0.03, 0.03]",
            "base = [0.025, -0.04, 0]\nlinks = [0.03, 0.03]",
        )
        .replacen("curvature = 100", "curvature = \"100*s\"", 1)
            + sweep;
        assert!(matches!(
            Scenario::from_toml(&text),
            Err(ScenarioError::BaseMiss { ref path, .. }) if path == "finger[0].base"
        ));
    }

    #[test]
    fn choices_come_from_their_tables() {
        let rolling = edit("mode = \"sliding\"", "mode = \"rolling\"\nfriction = 0.5");
        let forces = |assign: &str| {
            Scenario::from_toml(&format!(
                "{rolling}[forces]\nassign = \"{assign}\"\ngrip = 1\nlimit = 5\n"
            ))
        };
        for (name, method) in ASSIGN_METHODS {
            let s = forces(name).unwrap();
            assert_eq!(s.assign_method(), *method, "{name}");
        }
        let e = forces("min_nrom").unwrap_err().to_string();
        assert!(e.contains("did you mean `min_norm`"), "{e}");
        let s =
            Scenario::from_toml(&format!("{EX1}[select]\nobjective = \"lambda_min\"\n")).unwrap();
        assert_eq!(s.select.map(|s| s.objective), Some(Objective::LambdaMin));
    }

    #[test]
    fn chains_in_both_forms_and_their_conflicts() {
        let general = edit(
            "links = [0.03, 0.03]\nangles = [\"pi/4\", \"pi/2\"]",
            "joints = [{ q = \"pi/4\" }, { q = \"pi/2\", offset = [0.03, 0, 0], type = \"prismatic\" }]\ntip = [0.03, 0]",
        );
        let s = Scenario::from_toml(&general).unwrap();
        assert_eq!(s.fingers[0].joints[1].kind, JointType::Prismatic);
        assert_eq!(s.fingers[0].joints[1].offset[0], Param::Const(0.03));
        let e = err(&edit(
            "links = [0.03, 0.03]",
            "links = [0.03, 0.03]\nbase = [0, 0, 0]\nbase_angle = 0",
        ));
        assert_eq!(
            e,
            "finger[0]: give `base_angle` or a fixed `base`, not both"
        );
        let e = err(&edit("links = [0.03, 0.03]", "links = [0.03, 0.03, 0.01]"));
        assert!(
            e.starts_with("finger[0].angles: has 2 entries but `links` has 3"),
            "{e}"
        );
        let e = err(&edit("links = [0.03, 0.03]", "links = [0.03]"));
        assert_eq!(
            e,
            "finger[0].links: a finger needs at least two joints, found 1"
        );
    }

    #[test]
    fn sweep_variables() {
        let names = Scenario::from_toml(
            &(EX1.to_owned()
                + "[sweep]\nb = { values = [1] }\na = { from = 0, to = 1, steps = 3 }\n"),
        )
        .unwrap();
        let order: Vec<&str> = names.grid.vars.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(order, ["b", "a"], "declaration order");
        assert_eq!(names.warnings.len(), 2);
        assert!(err(&(EX1.to_owned() + "[sweep]\nsin = { values = [1] }\n")).contains("identifier"));
        assert!(
            err(&(EX1.to_owned() + "[sweep]\na = { values = [] }\n")).contains("must not be empty")
        );
    }
}
