//! Validation: the raw file ([`super::raw`]) becomes a [`Scenario`], or the first broken
//! rule becomes a [`ScenarioError`] naming the field and its value.
//!
//! In order: the name; the grid (expressions elsewhere refer to its variables); `[forces]`
//! (whether a finger needs a `force`); the object; the fingers (chain, base, stiffness,
//! force, contact); `[select]`. Every number becomes a [`Param`], constant expressions
//! folded. Last, the rules of `rules.rs` whose inputs are all constant are run on the grasp
//! those constants make, by the same code that checks a swept value at a grid point
//! (`Scenario::check_constant_rules`); no placeholder values are involved.
//!
//! The sections have files of their own: `sweep.rs`, `object.rs`, `finger.rs` and
//! `contact.rs`; this file holds the order of the whole ([`Scenario`]'s `TryFrom`), the names
//! expressions may use, and the checks over several sections.

mod contact;
mod finger;
mod object;
mod robust;
mod sweep;

use super::errors::ScenarioError;
use super::errors::{FieldPath, PointProblem, Shortest};
use super::grid::{Grid, SweepValues, SweepVar, MAX_GRID_POINTS};
use super::program::{fill, is_swept};
use super::raw::{
    RawAt, RawAtTable, RawContact, RawFinger, RawNum, RawObject, RawScenario, RawShape,
    RawStiffness, RawSweepVar, RawValue,
};
use super::rules::{Rule, Violation};
use super::slots::{has_finite_square, TOO_LARGE};
use super::slots::{Field, ForceBounds, Slot};
use super::spec::{
    BaseSpec, ContactGeometry, ContactSpec, CurvatureSpec, FingerSpec, ForceMethod, ForceSpec,
    FromOutline, Inertia, JointSpec, ModeSpec, ObjectSpec, Objective, Param, Scenario, Select,
    ShapeInfo, StiffnessSpec, ASSIGN_METHODS,
};
use crate::forces::equilibrium::AssignMethod;
use crate::math::geometry::Vec3;
use crate::mechanics::chain::JointType;
use crate::mechanics::contact::ContactMode;
use crate::mechanics::ik::{check_range, Branch, LimitsError, MAX_REVOLUTE_REACH};
use crate::mechanics::shape::{Outline, OutlineOptions, PieceRef, ShapeSpec, CORNER_TURN};
use crate::scenario::expr::{is_identifier, is_reserved, Expr};
use crate::scenario::suggest::did_you_mean;
use contact::*;
use finger::*;
use object::*;
use robust::robust_spec;
use std::cell::RefCell;
use std::sync::Arc;
use sweep::*;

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
                from_outline: FromOutline::default(),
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
                    robust: s
                        .robust
                        .as_ref()
                        .map(|r| robust_spec(r, &grid))
                        .transpose()?,
                })
            }
        };

        check_names_apart(&grid, &fingers)?;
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
        // Where a swept shape's area gives the mass, its density tells (the mass field is 0).
        let (field, value) = match (&self.density, self.from_outline.mass) {
            (Some(d), true) => ("object.density", d.constant()),
            _ => ("object.mass", self.mass.constant()),
        };
        match value {
            Some(m) if m <= 0.0 => Err(ScenarioError::value(
                field,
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
            // The contact's own bound and the shared one it breaks the rule against.
            Rule::ContactBounds(i) => match rule.field_slot(self) {
                Slot::ContactLimit(_) => format!(
                    "{}, with forces.grip = {}",
                    show(Slot::ContactLimit(i)),
                    show(Slot::Grip)
                ),
                _ => format!(
                    "{}, with forces.limit = {}",
                    show(Slot::ContactGrip(i)),
                    show(Slot::Limit)
                ),
            },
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
mod tests;
