//! Scenario files: the raw TOML layer ([`raw`]) and the validated model built from it.
//!
//! Parsing happens in two layers. [`raw::parse_raw`] checks syntax, keys and types; then
//! [`Scenario::try_from`] checks every rule of SCENARIO.md and builds the domain model, in
//! which each number is a [`Param`]: a constant or a compiled expression over the sweep
//! variables. After that boundary nothing is validated again except what a swept value can
//! break at one grid point, which [`Scenario::instantiate`] reports as a [`PointError`]
//! (status `invalid_input`) instead of an error. A rule that fails for values that depend
//! on no sweep variable is a [`ScenarioError`]: it is found by instantiating the scenario
//! with every swept value unknown (NaN), so that only constant rules can fail.
//!
//! Units are SI (m, rad, N, N·m/rad, N/m, kg, m/s²); frames as in CONVENTIONS.md.

pub mod raw;

use crate::contact::ContactMode;
use crate::equilibrium::AssignMethod;
use crate::expr::{is_identifier, is_reserved, EvalError, Expr, ExprError};
use crate::finger::{Chain, Joint, JointType};
use crate::geometry::{Angle, Mat2, Pose, Vec2, Vec3};
use crate::model::{BasePlacement, Contact, Finger, Grasp, Object, Stiffness, TOUCH_TOL};
use crate::suggest::did_you_mean;
use raw::{
    RawContact, RawError, RawFinger, RawNum, RawScenario, RawStiffness, RawSweepVar, RawValue,
};
use std::fmt;
use thiserror::Error;

/// The largest grid this version accepts (points).
pub const MAX_GRID_POINTS: u64 = 1_000_000_000_000;

/// Why a scenario was rejected. Each variant names the field as a path
/// (`finger[1].contact.curvature`) and, where there is one, the offending value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// Syntax, unknown keys, missing keys and wrong types.
    #[error("{0}")]
    Raw(#[from] RawError),
    /// An expression that does not parse or names an unknown variable.
    #[error("{path}: {source}")]
    Expression {
        /// The field.
        path: String,
        /// What is wrong with it.
        source: ExprError,
    },
    /// A constant expression that has no finite value.
    #[error("{path}: expression \"{expr}\" has no finite value: {source}")]
    Evaluation {
        /// The field.
        path: String,
        /// The expression.
        expr: String,
        /// The evaluation failure.
        source: EvalError,
    },
    /// A value that breaks a rule of the format.
    #[error("{path}: {problem} (got {value})")]
    Value {
        /// The field.
        path: String,
        /// The value as written or computed.
        value: String,
        /// The rule it breaks.
        problem: String,
    },
    /// An array of the wrong length.
    #[error("{path}: expected {expected} values, found {found}")]
    Length {
        /// The field.
        path: String,
        /// Required length.
        expected: &'static str,
        /// Actual length.
        found: usize,
    },
    /// A finger with other than two joints.
    #[error("{path}: this version handles fingers of exactly two joints, found {found}")]
    JointCount {
        /// The field that sets the count.
        path: String,
        /// How many joints it has.
        found: usize,
    },
    /// Keys that exclude each other, or one that needs another.
    #[error("{path}: {message}")]
    Conflict {
        /// The table.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Two fingers with the same name.
    #[error("{path}: duplicate finger name `{name}` (also used by finger[{first}])")]
    DuplicateName {
        /// The field.
        path: String,
        /// The name.
        name: String,
        /// Index of the first finger with this name.
        first: usize,
    },
    /// A fixed base that does not put the fingertip on its contact.
    #[error("{path}: the fingertip misses its contact by {distance:.3e} m (normal off by {angle:.3e} rad); allowed 1e-9")]
    BaseMiss {
        /// The field.
        path: String,
        /// Distance between the fingertip-circle centre and where it must be (m).
        distance: f64,
        /// Normal misalignment (rad).
        angle: f64,
    },
}

impl ScenarioError {
    fn value(
        path: impl Into<String>,
        value: impl fmt::Display,
        problem: impl Into<String>,
    ) -> Self {
        ScenarioError::Value {
            path: path.into(),
            value: value.to_string(),
            problem: problem.into(),
        }
    }
}

/// A number of the scenario: a constant, or an expression over the sweep variables.
#[derive(Clone, Debug, PartialEq)]
pub enum Param {
    /// A value known when the file is read.
    Const(f64),
    /// An expression that uses at least one sweep variable.
    Expr(Box<Expr>),
}

impl Param {
    /// Zero.
    pub const ZERO: Param = Param::Const(0.0);

    /// The value at a grid point, or NaN for a swept value when `vars` is `None`
    /// (validation of the constant rules).
    #[inline]
    pub fn value(&self, vars: Option<&[f64]>) -> Result<f64, EvalError> {
        match (self, vars) {
            (Param::Const(v), _) => Ok(*v),
            (Param::Expr(e), Some(vars)) => e.eval(vars),
            (Param::Expr(_), None) => Ok(f64::NAN),
        }
    }

    /// Whether the value depends on no sweep variable.
    pub fn is_constant(&self) -> bool {
        matches!(self, Param::Const(_))
    }

    /// Whether the value depends on sweep variable `index`.
    pub fn uses(&self, index: usize) -> bool {
        match self {
            Param::Const(_) => false,
            Param::Expr(e) => e.uses_var(index),
        }
    }
}

/// The values of one sweep variable.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepValues {
    /// `steps` points from `from` to `to`, both included.
    Range {
        /// First value.
        from: f64,
        /// Last value (exactly).
        to: f64,
        /// Number of points, ≥ 1.
        steps: u64,
    },
    /// An explicit list of numbers.
    Numbers(Vec<f64>),
    /// An explicit list of contact modes (a string variable).
    Modes(Vec<ContactMode>),
}

impl SweepValues {
    /// Number of values.
    pub fn len(&self) -> u64 {
        match self {
            SweepValues::Range { steps, .. } => *steps,
            SweepValues::Numbers(v) => v.len() as u64,
            SweepValues::Modes(v) => v.len() as u64,
        }
    }

    /// Never empty after validation.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` as a number (a mode variable stores the index into its list).
    #[inline]
    pub fn value(&self, i: u64) -> f64 {
        match self {
            SweepValues::Range { from, to, steps } => {
                if i + 1 == *steps {
                    if *steps == 1 {
                        *from
                    } else {
                        *to
                    }
                } else {
                    from + (to - from) * (i as f64) / ((steps - 1) as f64)
                }
            }
            SweepValues::Numbers(v) => v[i as usize],
            SweepValues::Modes(_) => i as f64,
        }
    }

    /// The mode of value `i`, for a mode variable.
    pub fn mode(&self, i: u64) -> Option<ContactMode> {
        match self {
            SweepValues::Modes(m) => Some(m[i as usize]),
            _ => None,
        }
    }
}

/// One sweep variable.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepVar {
    /// Its name (an identifier that is no constant or function name).
    pub name: String,
    /// Its values.
    pub values: SweepValues,
}

/// The grid: the Cartesian product of the variables in declaration order, the last fastest.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Grid {
    /// The variables.
    pub vars: Vec<SweepVar>,
}

impl Grid {
    /// Number of points (1 without variables).
    pub fn len(&self) -> u64 {
        self.vars.iter().map(|v| v.values.len()).product()
    }

    /// A grid always has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The variable values of point `index` (mixed radix, the last variable fastest).
    #[inline]
    pub fn point(&self, mut index: u64, out: &mut [f64]) {
        for (k, var) in self.vars.iter().enumerate().rev() {
            let n = var.values.len();
            out[k] = var.values.value(index % n);
            index /= n;
        }
    }
}

/// Walks a grid in index order without divisions: the per-variable digits of the current
/// point are kept, and stepping to the next index updates only the variables that change.
#[derive(Clone, Debug, Default)]
pub struct GridCursor {
    index: Option<u64>,
    digits: Vec<u64>,
}

impl GridCursor {
    /// Sets `vars` to the values of point `index`, stepping from the previous point when
    /// `index` follows it (the same values as [`Grid::point`]).
    #[inline]
    pub fn seek(&mut self, grid: &Grid, index: u64, vars: &mut [f64]) {
        if self.index.is_some_and(|i| i + 1 == index) && self.digits.len() == grid.vars.len() {
            for k in (0..grid.vars.len()).rev() {
                let values = &grid.vars[k].values;
                self.digits[k] += 1;
                if self.digits[k] < values.len() {
                    vars[k] = values.value(self.digits[k]);
                    break;
                }
                self.digits[k] = 0;
                vars[k] = values.value(0);
            }
        } else {
            self.digits.resize(grid.vars.len(), 0);
            let mut rest = index;
            for (k, var) in grid.vars.iter().enumerate().rev() {
                let n = var.values.len();
                self.digits[k] = rest % n;
                vars[k] = var.values.value(rest % n);
                rest /= n;
            }
        }
        self.index = Some(index);
    }
}

/// How a joint is given.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Revolute or prismatic.
    pub kind: JointType,
    /// `[x, y, angle]` of the joint frame before it moves.
    pub offset: [Param; 3],
    /// Initial joint value.
    pub q: Param,
}

/// How the finger base is given.
#[derive(Clone, Debug, PartialEq)]
pub enum BaseSpec {
    /// Orientation given; position derived from the contact.
    Derived(Param),
    /// A fixed pose `[x, y, angle]`, checked against the contact.
    Fixed([Param; 3]),
}

/// How the stiffness is given.
#[derive(Clone, Debug, PartialEq)]
pub enum StiffnessSpec {
    /// `[[s11, s12], [s21, s22]]` (a diagonal `[s1, s2]` has zero off-diagonal terms).
    Joint([Param; 4]),
    /// `{ prismatic = [sx, sy] }`: the stiffness required at the contact.
    Prismatic([Param; 2]),
}

/// How the object's curvature is given.
#[derive(Clone, Debug, PartialEq)]
pub enum CurvatureSpec {
    /// κo itself.
    Curvature(Param),
    /// The signed radius 1/κo.
    Radius(Param),
}

/// The contact mode, fixed or swept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeSpec {
    /// The same at every point.
    Fixed(ContactMode),
    /// The value of the string sweep variable with this index.
    Var(usize),
}

/// A contact as given.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSpec {
    /// Point in Σo.
    pub point: [Param; 2],
    /// Outward normal angle in Σo.
    pub normal: Param,
    /// κo or its radius.
    pub curvature: CurvatureSpec,
    /// Sliding or rolling.
    pub mode: ModeSpec,
    /// μ, when given.
    pub friction: Option<Param>,
}

/// A finger as given.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerSpec {
    /// Unique name; CSV columns are prefixed with it.
    pub name: String,
    /// The two joints.
    pub joints: [JointSpec; 2],
    /// Fingertip-circle centre in joint 2's moved frame.
    pub tip: [Param; 2],
    /// Fingertip radius.
    pub tip_radius: Param,
    /// Base placement.
    pub base: BaseSpec,
    /// Stiffness.
    pub stiffness: StiffnessSpec,
    /// Force on the finger (Σb), unless forces are assigned.
    pub force: Option<[Param; 2]>,
    /// The contact.
    pub contact: ContactSpec,
}

/// The object as given.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSpec {
    /// `[x, y, angle]` of Σo in Σb.
    pub pose: [Param; 3],
    /// Mass (kg).
    pub mass: Param,
    /// Centre of gravity in Σo.
    pub com: [Param; 2],
    /// Gravitational acceleration in Σb.
    pub gravity: [Param; 2],
}

/// Pose selection (`[select]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Select {
    /// Diagonal of D (units of x, y, ζ).
    pub scale: Vec3,
    /// Length of the best list.
    pub top: usize,
}

/// How contact forces are obtained (`[forces]`).
#[derive(Clone, Debug, PartialEq)]
pub enum ForceSpec {
    /// Each finger's `force`.
    Given,
    /// Equilibrium force assignment.
    Assign {
        /// Objective.
        method: AssignMethod,
        /// Minimum normal push (N).
        grip: Param,
        /// Maximum normal push (N).
        limit: Option<Param>,
    },
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name; default output names derive from it.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The object.
    pub object: ObjectSpec,
    /// The fingers.
    pub fingers: Vec<FingerSpec>,
    /// The grid.
    pub grid: Grid,
    /// `[select]`, when present.
    pub select: Option<Select>,
    /// `[forces]`.
    pub forces: ForceSpec,
    /// `[output] detail`.
    pub detail: bool,
    /// Non-fatal remarks (such as an unused sweep variable).
    pub warnings: Vec<String>,
}

/// A rule broken by a swept value at one grid point (status `invalid_input`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointError {
    /// Finger index, if the field belongs to a finger.
    pub finger: Option<usize>,
    /// The field within the finger or the scenario.
    pub field: &'static str,
    /// What went wrong.
    pub problem: PointProblem,
}

/// What went wrong at a grid point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PointProblem {
    /// An expression has no finite value.
    Eval(EvalError),
    /// A value breaks a rule.
    Rule(&'static str),
}

impl fmt::Display for PointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(i) = self.finger {
            write!(f, "finger[{i}].")?;
        }
        match self.problem {
            PointProblem::Eval(e) => write!(f, "{}: {e}", self.field),
            PointProblem::Rule(r) => write!(f, "{}: {r}", self.field),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Instantiation: scenario + variable values → concrete grasp.

struct Eval<'a> {
    vars: Option<&'a [f64]>,
    finger: Option<usize>,
}

impl Eval<'_> {
    #[inline]
    fn get(&self, p: &Param, field: &'static str) -> Result<f64, PointError> {
        p.value(self.vars).map_err(|e| PointError {
            finger: self.finger,
            field,
            problem: PointProblem::Eval(e),
        })
    }

    #[inline]
    fn fail(&self, field: &'static str, rule: &'static str) -> PointError {
        PointError {
            finger: self.finger,
            field,
            problem: PointProblem::Rule(rule),
        }
    }
}

impl Scenario {
    /// Reads a scenario from TOML text.
    pub fn from_toml(src: &str) -> Result<Scenario, ScenarioError> {
        Scenario::try_from(raw::parse_raw(src)?)
    }

    /// Number of grid points.
    pub fn len(&self) -> u64 {
        self.grid.len()
    }

    /// Always false: a scenario has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The D of `[select]` (ones without it).
    pub fn scale(&self) -> Vec3 {
        self.select.as_ref().map_or(Vec3::repeat(1.0), |s| s.scale)
    }

    /// A grasp with the right number of fingers, to be filled by [`Scenario::instantiate`].
    pub fn empty_grasp(&self) -> Grasp {
        let chain = Chain::shorthand([0.0; 2], [0.0; 2], [JointType::Revolute; 2]);
        let finger = Finger {
            chain,
            tip_radius: 1.0,
            base: BasePlacement::Derived { angle: Angle::ZERO },
            stiffness: Stiffness::Joint(Mat2::identity()),
            force: Vec2::zeros(),
            contact: Contact {
                point: Vec2::zeros(),
                normal: Angle::ZERO,
                kappa_o: 0.0,
                mode: ContactMode::Sliding,
                friction: None,
            },
        };
        Grasp {
            object: Object {
                pose: Pose::IDENTITY,
                mass: 0.0,
                com: Vec2::zeros(),
                gravity: Vec2::zeros(),
            },
            fingers: vec![finger; self.fingers.len()],
        }
    }

    /// Fills `out` with the grasp at the grid point whose variable values are `vars`
    /// (see [`Grid::point`]). With `vars = None` swept values are NaN and only constant
    /// rules can fail. Allocation-free. Forces are left at zero when they are assigned.
    pub fn instantiate(&self, vars: Option<&[f64]>, out: &mut Grasp) -> Result<(), PointError> {
        let mut ev = Eval { vars, finger: None };
        let o = &self.object;
        let pose = Pose::new(
            ev.get(&o.pose[0], "object.pose")?,
            ev.get(&o.pose[1], "object.pose")?,
            ev.get(&o.pose[2], "object.pose")?,
        );
        let mass = ev.get(&o.mass, "object.mass")?;
        if mass < 0.0 {
            return Err(ev.fail("object.mass", "must be ≥ 0"));
        }
        out.object = Object {
            pose,
            mass,
            com: Vec2::new(
                ev.get(&o.com[0], "object.com")?,
                ev.get(&o.com[1], "object.com")?,
            ),
            gravity: Vec2::new(
                ev.get(&o.gravity[0], "object.gravity")?,
                ev.get(&o.gravity[1], "object.gravity")?,
            ),
        };
        for (i, (spec, finger)) in self.fingers.iter().zip(out.fingers.iter_mut()).enumerate() {
            ev.finger = Some(i);
            let mut joints = [Joint {
                kind: JointType::Revolute,
                offset: Pose::IDENTITY,
                q: 0.0,
            }; 2];
            for (j, js) in spec.joints.iter().enumerate() {
                const F: [&str; 2] = ["joints[0]", "joints[1]"];
                joints[j] = Joint {
                    kind: js.kind,
                    offset: Pose::new(
                        ev.get(&js.offset[0], F[j])?,
                        ev.get(&js.offset[1], F[j])?,
                        ev.get(&js.offset[2], F[j])?,
                    ),
                    q: ev.get(&js.q, F[j])?,
                };
            }
            let chain = Chain {
                joints,
                tip: Vec2::new(ev.get(&spec.tip[0], "tip")?, ev.get(&spec.tip[1], "tip")?),
            };
            let tip_radius = ev.get(&spec.tip_radius, "tip_radius")?;
            if tip_radius <= 0.0 {
                return Err(ev.fail("tip_radius", "must be > 0"));
            }
            let base = match &spec.base {
                BaseSpec::Derived(a) => BasePlacement::Derived {
                    angle: Angle::new(ev.get(a, "base_angle")?),
                },
                BaseSpec::Fixed(b) => BasePlacement::Fixed(Pose::new(
                    ev.get(&b[0], "base")?,
                    ev.get(&b[1], "base")?,
                    ev.get(&b[2], "base")?,
                )),
            };
            let stiffness = match &spec.stiffness {
                StiffnessSpec::Joint(s) => {
                    let m = Mat2::new(
                        ev.get(&s[0], "stiffness")?,
                        ev.get(&s[1], "stiffness")?,
                        ev.get(&s[2], "stiffness")?,
                        ev.get(&s[3], "stiffness")?,
                    );
                    if !is_spd(&m) && m.iter().all(|v| !v.is_nan()) {
                        return Err(ev.fail("stiffness", "must be symmetric positive definite"));
                    }
                    Stiffness::Joint(m)
                }
                StiffnessSpec::Prismatic(s) => {
                    let (sx, sy) = (
                        ev.get(&s[0], "stiffness.prismatic")?,
                        ev.get(&s[1], "stiffness.prismatic")?,
                    );
                    if sx <= 0.0 || sy <= 0.0 {
                        return Err(ev.fail("stiffness.prismatic", "must be > 0"));
                    }
                    Stiffness::AtContact([sx, sy])
                }
            };
            let force = match &spec.force {
                Some(f) => Vec2::new(ev.get(&f[0], "force")?, ev.get(&f[1], "force")?),
                None => Vec2::zeros(),
            };
            let c = &spec.contact;
            let kappa_o = match &c.curvature {
                CurvatureSpec::Curvature(k) => ev.get(k, "contact.curvature")?,
                CurvatureSpec::Radius(r) => {
                    let r = ev.get(r, "contact.radius")?;
                    if r == 0.0 {
                        return Err(ev.fail(
                            "contact.radius",
                            "must not be 0 (use curvature = 0 for a flat surface)",
                        ));
                    }
                    1.0 / r
                }
            };
            let mode = match c.mode {
                ModeSpec::Fixed(m) => m,
                ModeSpec::Var(k) => match vars {
                    Some(v) => self.grid.vars[k]
                        .values
                        .mode(v[k] as u64)
                        .unwrap_or(ContactMode::Sliding),
                    None => ContactMode::Sliding,
                },
            };
            let friction = match &c.friction {
                Some(mu) => {
                    let mu = ev.get(mu, "contact.friction")?;
                    if mu < 0.0 {
                        return Err(ev.fail("contact.friction", "must be ≥ 0"));
                    }
                    Some(mu)
                }
                None => None,
            };
            *finger = Finger {
                chain,
                tip_radius,
                base,
                stiffness,
                force,
                contact: Contact {
                    point: Vec2::new(
                        ev.get(&c.point[0], "contact.point")?,
                        ev.get(&c.point[1], "contact.point")?,
                    ),
                    normal: Angle::new(ev.get(&c.normal, "contact.normal")?),
                    kappa_o,
                    mode,
                    friction,
                },
            };
        }
        Ok(())
    }

    /// The force-assignment bounds at a grid point: `(grip, limit)`.
    pub fn force_bounds(
        &self,
        vars: Option<&[f64]>,
    ) -> Result<Option<(AssignMethod, f64, Option<f64>)>, PointError> {
        let ForceSpec::Assign {
            method,
            grip,
            limit,
        } = &self.forces
        else {
            return Ok(None);
        };
        let ev = Eval { vars, finger: None };
        let g = ev.get(grip, "forces.grip")?;
        if g <= 0.0 {
            return Err(ev.fail("forces.grip", "must be > 0"));
        }
        let l = match limit {
            Some(l) => {
                let l = ev.get(l, "forces.limit")?;
                if l < g {
                    return Err(ev.fail("forces.limit", "must be ≥ grip"));
                }
                Some(l)
            }
            None => None,
        };
        Ok(Some((*method, g, l)))
    }
}

/// Symmetric (to rounding) and positive definite.
fn is_spd(m: &Mat2) -> bool {
    let scale = m.amax();
    (m[(0, 1)] - m[(1, 0)]).abs() <= 1e-12 * scale && m[(0, 0)] > 0.0 && m.determinant() > 0.0
}

// ---------------------------------------------------------------------------------------
// Validation: raw → domain.

/// Names of the sweep variables, for compiling expressions.
struct Names<'a> {
    names: Vec<&'a str>,
    modes: Vec<bool>,
}

impl Names<'_> {
    fn param(&self, raw: &RawNum, path: &str) -> Result<Param, ScenarioError> {
        match raw {
            RawNum::Num(v) => {
                if v.is_finite() {
                    Ok(Param::Const(*v))
                } else {
                    Err(ScenarioError::value(path, v, "must be a finite number"))
                }
            }
            RawNum::Expr(src) => {
                let e =
                    Expr::parse(src, &self.names).map_err(|source| ScenarioError::Expression {
                        path: path.to_owned(),
                        source,
                    })?;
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
    };
    match names.param(raw, path)? {
        Param::Const(v) => Ok(v),
        Param::Expr(_) => unreachable!("an expression without variables is constant"),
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
            if values.iter().any(is_mode) {
                let mut modes = Vec::with_capacity(values.len());
                for (k, v) in values.iter().enumerate() {
                    match v {
                        RawValue::Str(s) if ContactMode::from_name(s).is_some() => {
                            modes.push(ContactMode::from_name(s).expect("checked"))
                        }
                        other => {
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
                    let raw = match v {
                        RawValue::Num(x) => RawNum::Num(*x),
                        RawValue::Str(s) => RawNum::Expr(s.clone()),
                    };
                    nums.push(constant(&raw, &format!("{path}.values[{k}]"))?);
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

fn finger_spec(
    i: usize,
    raw: &RawFinger,
    names: &Names<'_>,
    assigning: bool,
) -> Result<FingerSpec, ScenarioError> {
    let p = format!("finger[{i}]");
    if raw.name.is_empty() {
        return Err(ScenarioError::value(
            format!("{p}.name"),
            "\"\"",
            "must not be empty",
        ));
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
            if links.len() != 2 {
                return Err(ScenarioError::JointCount {
                    path: format!("{p}.links"),
                    found: links.len(),
                });
            }
            let Some(angles) = &raw.angles else {
                return Err(ScenarioError::Conflict {
                    path: p,
                    message: "`links` needs `angles`".to_owned(),
                });
            };
            if angles.len() != 2 {
                return Err(ScenarioError::JointCount {
                    path: format!("{p}.angles"),
                    found: angles.len(),
                });
            }
            if raw.tip.is_some() {
                return Err(ScenarioError::Conflict { path: format!("{p}.tip"), message: "`tip` goes with `joints`; with `links` the tip is at the end of the last link".to_owned() });
            }
            let kinds = match &raw.types {
                Some(t) if t.len() != 2 => {
                    return Err(ScenarioError::JointCount {
                        path: format!("{p}.types"),
                        found: t.len(),
                    })
                }
                Some(t) => [
                    joint_type(&t[0], &format!("{p}.types[0]"))?,
                    joint_type(&t[1], &format!("{p}.types[1]"))?,
                ],
                None => [JointType::Revolute; 2],
            };
            let links: [Param; 2] = names.array(links, &format!("{p}.links"), "2")?;
            let angles: [Param; 2] = names.array(angles, &format!("{p}.angles"), "2")?;
            let [l1, l2] = links;
            let [q1, q2] = angles;
            (
                [
                    JointSpec {
                        kind: kinds[0],
                        offset: zero(),
                        q: q1,
                    },
                    JointSpec {
                        kind: kinds[1],
                        offset: [l1, Param::ZERO, Param::ZERO],
                        q: q2,
                    },
                ],
                [l2, Param::ZERO],
            )
        }
        (None, Some(joints)) => {
            if joints.len() != 2 {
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
            let mut specs = Vec::with_capacity(2);
            for (j, rj) in joints.iter().enumerate() {
                let jp = format!("{p}.joints[{j}]");
                let kind = match &rj.kind {
                    Some(t) => joint_type(t, &format!("{jp}.type"))?,
                    None => JointType::Revolute,
                };
                specs.push(JointSpec {
                    kind,
                    offset: names.opt_array(&rj.offset, &format!("{jp}.offset"), "3", [0.0; 3])?,
                    q: names.param(&rj.q, &format!("{jp}.q"))?,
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
            let j1 = specs.pop().expect("two joints");
            let j0 = specs.pop().expect("two joints");
            ([j0, j1], tip)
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
    let sp = format!("{p}.stiffness");
    let stiffness = match &raw.stiffness {
        RawStiffness::Diagonal(d) => {
            let [s1, s2]: [Param; 2] =
                names.array(d, &sp, "2 (a diagonal [s1, s2]) or a 2×2 matrix")?;
            StiffnessSpec::Joint([s1, Param::ZERO, Param::ZERO, s2])
        }
        RawStiffness::Full(rows) => {
            if rows.len() != 2 {
                return Err(ScenarioError::Length {
                    path: sp,
                    expected: "2 rows",
                    found: rows.len(),
                });
            }
            let [a, b]: [Param; 2] = names.array(&rows[0], &format!("{sp}[0]"), "2")?;
            let [c, d]: [Param; 2] = names.array(&rows[1], &format!("{sp}[1]"), "2")?;
            StiffnessSpec::Joint([a, b, c, d])
        }
        RawStiffness::Prismatic(s) => {
            StiffnessSpec::Prismatic(names.array(s, &format!("{sp}.prismatic"), "2")?)
        }
    };
    let force = match &raw.force {
        Some(f) => Some(names.array(f, &format!("{p}.force"), "2")?),
        None if assigning => None,
        None => {
            return Err(ScenarioError::Conflict { path: p, message: "missing `force` (the force of the object on the finger, [fx, fy] in Σb); it is required unless [forces] assigns forces".to_owned() })
        }
    };
    let contact = contact_spec(&raw.contact, &format!("{p}.contact"), names)?;
    if assigning
        && contact.friction.is_none()
        && contact.mode != ModeSpec::Fixed(ContactMode::Sliding)
    {
        return Err(ScenarioError::Conflict {
            path: format!("{p}.contact"),
            message: "a rolling contact needs `friction` when [forces] assigns forces".to_owned(),
        });
    }
    let tip_radius = names.param(&raw.tip_radius, &format!("{p}.tip_radius"))?;
    Ok(FingerSpec {
        name: raw.name.clone(),
        joints,
        tip,
        tip_radius,
        base,
        stiffness,
        force,
        contact,
    })
}

fn contact_spec(
    raw: &RawContact,
    p: &str,
    names: &Names<'_>,
) -> Result<ContactSpec, ScenarioError> {
    let curvature = match (&raw.curvature, &raw.radius) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::Conflict {
                path: p.to_owned(),
                message: "give `curvature` or `radius`, not both".to_owned(),
            })
        }
        (Some(k), None) => CurvatureSpec::Curvature(names.param(k, &format!("{p}.curvature"))?),
        (None, Some(r)) => CurvatureSpec::Radius(names.param(r, &format!("{p}.radius"))?),
        (None, None) => {
            return Err(ScenarioError::Conflict {
                path: p.to_owned(),
                message: "missing `curvature` (κo, 1/m) or `radius` (1/κo, m)".to_owned(),
            })
        }
    };
    let mode = match ContactMode::from_name(&raw.mode) {
        Some(m) => ModeSpec::Fixed(m),
        None => match names.names.iter().position(|n| *n == raw.mode) {
            Some(k) if names.modes[k] => ModeSpec::Var(k),
            Some(_) => {
                return Err(ScenarioError::value(
                    format!("{p}.mode"),
                    format!("\"{}\"", raw.mode),
                    "this sweep variable holds numbers, not contact modes",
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
    Ok(ContactSpec {
        point: names.array(&raw.point, &format!("{p}.point"), "2")?,
        normal: names.param(&raw.normal, &format!("{p}.normal"))?,
        curvature,
        mode,
        friction: raw
            .friction
            .as_ref()
            .map(|f| names.param(f, &format!("{p}.friction")))
            .transpose()?,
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
        };

        let forces = match &raw.forces {
            None => ForceSpec::Given,
            Some(f) => {
                let method = match f.assign.as_deref().unwrap_or("given") {
                    "given" => None,
                    "min_norm" => Some(AssignMethod::MinNorm),
                    "min_max" => Some(AssignMethod::MinMax),
                    "max_margin" => Some(AssignMethod::MaxMargin),
                    other => {
                        let options = ["given", "min_norm", "min_max", "max_margin"];
                        return Err(ScenarioError::value("forces.assign", format!("\"{other}\""), format!("must be one of \"given\", \"min_norm\", \"min_max\", \"max_margin\"{}", did_you_mean(other, options))));
                    }
                };
                match method {
                    None => ForceSpec::Given,
                    Some(method) => {
                        let Some(grip) = &f.grip else {
                            return Err(ScenarioError::Conflict { path: "forces".to_owned(), message: "missing `grip` (the minimum normal push, N), required when forces are assigned".to_owned() });
                        };
                        let grip = names.param(grip, "forces.grip")?;
                        let limit = f
                            .limit
                            .as_ref()
                            .map(|l| names.param(l, "forces.limit"))
                            .transpose()?;
                        if method == AssignMethod::MaxMargin && limit.is_none() {
                            return Err(ScenarioError::Conflict {
                                path: "forces".to_owned(),
                                message: "`max_margin` needs a `limit`".to_owned(),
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
            Some(o) => ObjectSpec {
                pose: names.opt_array(&o.pose, "object.pose", "3", [0.0; 3])?,
                mass: o
                    .mass
                    .as_ref()
                    .map_or(Ok(Param::ZERO), |m| names.param(m, "object.mass"))?,
                com: names.opt_array(&o.com, "object.com", "2", [0.0; 2])?,
                gravity: names.opt_array(&o.gravity, "object.gravity", "2", [0.0, -9.81])?,
            },
            None => ObjectSpec {
                pose: [0.0; 3].map(Param::Const),
                mass: Param::ZERO,
                com: [0.0; 2].map(Param::Const),
                gravity: [0.0, -9.81].map(Param::Const),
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
            fingers.push(finger_spec(i, rf, &names, assigning)?);
        }
        if let ForceSpec::Assign {
            method: AssignMethod::MaxMargin,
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
                if let Some(obj) = &s.objective {
                    if obj != "lambda_min" {
                        return Err(ScenarioError::value(
                            "select.objective",
                            format!("\"{obj}\""),
                            "the only objective is \"lambda_min\"",
                        ));
                    }
                }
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
                            return Err(ScenarioError::value(path, v, "must be > 0"));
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
                Some(Select {
                    scale,
                    top: top as usize,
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

impl Scenario {
    /// Rules that hold or fail for the whole grid: evaluated with every swept value unknown.
    fn check_constant_rules(&self) -> Result<(), ScenarioError> {
        let mut grasp = self.empty_grasp();
        let to_error = |e: PointError| {
            let path = match e.finger {
                Some(i) => format!("finger[{i}].{}", e.field),
                None => e.field.to_owned(),
            };
            match e.problem {
                PointProblem::Eval(err) => {
                    ScenarioError::value(path, "expression", err.to_string())
                }
                PointProblem::Rule(rule) => {
                    ScenarioError::value(path.clone(), self.shown_value(&path), rule)
                }
            }
        };
        self.instantiate(None, &mut grasp).map_err(to_error)?;
        self.force_bounds(None).map_err(to_error)?;
        for (i, finger) in grasp.fingers.iter().enumerate() {
            let kappa_f = 1.0 / finger.tip_radius;
            if finger.contact.kappa_o + kappa_f <= 0.0 {
                let field = match self.fingers[i].contact.curvature {
                    CurvatureSpec::Curvature(_) => "curvature",
                    CurvatureSpec::Radius(_) => "radius",
                };
                return Err(ScenarioError::value(
                    format!("finger[{i}].contact.{field}"),
                    format!(
                        "κo = {}, κf = 1/tip_radius = {}",
                        finger.contact.kappa_o, kappa_f
                    ),
                    "κo + κf must be > 0 (the surfaces must touch at one point)",
                ));
            }
            if let BasePlacement::Fixed(_) = finger.base {
                let contact = finger.contact_frame(&grasp.object.pose);
                if let Err(miss) = finger.base_pose(&contact) {
                    // A swept base or chain gives NaN here: that is checked per point instead.
                    if miss.distance > TOUCH_TOL || miss.angle > TOUCH_TOL {
                        return Err(ScenarioError::BaseMiss {
                            path: format!("finger[{i}].base"),
                            distance: miss.distance,
                            angle: miss.angle,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The value of a field as written, for messages.
    fn shown_value(&self, path: &str) -> String {
        let show = |p: &Param| match p {
            Param::Const(v) => v.to_string(),
            Param::Expr(e) => format!("\"{}\"", e.source()),
        };
        let unknown = || "see the file".to_owned();
        if path == "object.mass" {
            return show(&self.object.mass);
        }
        let Some((idx, field)) = path
            .strip_prefix("finger[")
            .and_then(|rest| rest.split_once("]."))
        else {
            return unknown();
        };
        let Some(spec) = idx.parse::<usize>().ok().and_then(|i| self.fingers.get(i)) else {
            return unknown();
        };
        match (field, &spec.stiffness, &spec.contact.curvature) {
            ("tip_radius", _, _) => show(&spec.tip_radius),
            ("stiffness", StiffnessSpec::Joint(s), _) => format!(
                "[[{}, {}], [{}, {}]]",
                show(&s[0]),
                show(&s[1]),
                show(&s[2]),
                show(&s[3])
            ),
            ("stiffness.prismatic", StiffnessSpec::Prismatic(s), _) => {
                format!("[{}, {}]", show(&s[0]), show(&s[1]))
            }
            ("contact.friction", _, _) => spec.contact.friction.as_ref().map_or_else(unknown, show),
            ("contact.radius", _, CurvatureSpec::Radius(r)) => show(r),
            _ => unknown(),
        }
    }

    /// Warnings for sweep variables that nothing uses.
    fn unused_variables(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (k, var) in self.grid.vars.iter().enumerate() {
            if !self.uses_var(k) {
                out.push(format!(
                    "sweep variable `{}` is not used by any value",
                    var.name
                ));
            }
        }
        out
    }

    /// Whether anything depends on sweep variable `k`.
    pub fn uses_var(&self, k: usize) -> bool {
        let o = &self.object;
        let mut params: Vec<&Param> = Vec::new();
        params.extend(o.pose.iter());
        params.push(&o.mass);
        params.extend(o.com.iter());
        params.extend(o.gravity.iter());
        if let ForceSpec::Assign { grip, limit, .. } = &self.forces {
            params.push(grip);
            params.extend(limit.iter());
        }
        for f in &self.fingers {
            if f.contact.mode == ModeSpec::Var(k) {
                return true;
            }
            for j in &f.joints {
                params.extend(j.offset.iter());
                params.push(&j.q);
            }
            params.extend(f.tip.iter());
            params.push(&f.tip_radius);
            match &f.base {
                BaseSpec::Derived(a) => params.push(a),
                BaseSpec::Fixed(b) => params.extend(b.iter()),
            }
            match &f.stiffness {
                StiffnessSpec::Joint(s) => params.extend(s.iter()),
                StiffnessSpec::Prismatic(s) => params.extend(s.iter()),
            }
            if let Some(force) = &f.force {
                params.extend(force.iter());
            }
            params.extend(f.contact.point.iter());
            params.push(&f.contact.normal);
            match &f.contact.curvature {
                CurvatureSpec::Curvature(c) | CurvatureSpec::Radius(c) => params.push(c),
            }
            params.extend(f.contact.friction.iter());
        }
        params.iter().any(|p| p.uses(k))
    }
}

// ---------------------------------------------------------------------------------------
// The per-point fast path: a template grasp with every constant filled in once, and the
// list of swept values to write into it at each point.

/// Where a swept value goes in the concrete grasp.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Slot {
    ObjectPose(usize),
    Mass,
    Com(usize),
    Gravity(usize),
    Offset(usize, usize, usize),
    Q(usize, usize),
    Tip(usize, usize),
    TipRadius(usize),
    BaseAngle(usize),
    Base(usize, usize),
    Stiffness(usize, usize),
    Prismatic(usize, usize),
    Force(usize, usize),
    Point(usize, usize),
    Normal(usize),
    Curvature(usize),
    Radius(usize),
    Friction(usize),
}

/// One swept value and where it goes.
#[derive(Clone, Debug)]
struct Binding {
    slot: Slot,
    expr: Expr,
    finger: Option<usize>,
    field: &'static str,
}

/// A scenario compiled for fast per-point instantiation (see [`Scenario::compile`]).
#[derive(Clone, Debug)]
pub struct PointProgram {
    template: Grasp,
    bindings: Vec<Binding>,
    modes: Vec<(usize, usize)>,
    /// Whether a swept value feeds a rule that a point can break.
    checks_rules: bool,
}

fn set_pose(pose: &mut Pose, k: usize, v: f64) {
    match k {
        0 => pose.p.x = v,
        1 => pose.p.y = v,
        _ => *pose = Pose::at(pose.p, v),
    }
}

impl Scenario {
    /// Compiles the scenario: constants are resolved once into a template grasp, and each
    /// value that depends on a sweep variable becomes a binding evaluated per point.
    pub fn compile(&self) -> PointProgram {
        let mut template = self.empty_grasp();
        // Constant rules were checked at validation; swept values are NaN placeholders here.
        let _ = self.instantiate(None, &mut template);
        let mut bindings = Vec::new();
        let mut bind = |slot: Slot, p: &Param, finger: Option<usize>, field: &'static str| {
            if let Param::Expr(e) = p {
                bindings.push(Binding {
                    slot,
                    expr: (**e).clone(),
                    finger,
                    field,
                });
            }
        };
        let o = &self.object;
        for k in 0..3 {
            bind(Slot::ObjectPose(k), &o.pose[k], None, "object.pose");
        }
        bind(Slot::Mass, &o.mass, None, "object.mass");
        for k in 0..2 {
            bind(Slot::Com(k), &o.com[k], None, "object.com");
            bind(Slot::Gravity(k), &o.gravity[k], None, "object.gravity");
        }
        let mut modes = Vec::new();
        for (i, f) in self.fingers.iter().enumerate() {
            let fi = Some(i);
            for (j, js) in f.joints.iter().enumerate() {
                const F: [&str; 2] = ["joints[0]", "joints[1]"];
                for k in 0..3 {
                    bind(Slot::Offset(i, j, k), &js.offset[k], fi, F[j]);
                }
                bind(Slot::Q(i, j), &js.q, fi, F[j]);
            }
            for k in 0..2 {
                bind(Slot::Tip(i, k), &f.tip[k], fi, "tip");
            }
            bind(Slot::TipRadius(i), &f.tip_radius, fi, "tip_radius");
            match &f.base {
                BaseSpec::Derived(a) => bind(Slot::BaseAngle(i), a, fi, "base_angle"),
                BaseSpec::Fixed(b) => {
                    (0..3).for_each(|k| bind(Slot::Base(i, k), &b[k], fi, "base"))
                }
            }
            match &f.stiffness {
                StiffnessSpec::Joint(s) => {
                    (0..4).for_each(|k| bind(Slot::Stiffness(i, k), &s[k], fi, "stiffness"))
                }
                StiffnessSpec::Prismatic(s) => (0..2)
                    .for_each(|k| bind(Slot::Prismatic(i, k), &s[k], fi, "stiffness.prismatic")),
            }
            if let Some(force) = &f.force {
                (0..2).for_each(|k| bind(Slot::Force(i, k), &force[k], fi, "force"));
            }
            let c = &f.contact;
            (0..2).for_each(|k| bind(Slot::Point(i, k), &c.point[k], fi, "contact.point"));
            bind(Slot::Normal(i), &c.normal, fi, "contact.normal");
            match &c.curvature {
                CurvatureSpec::Curvature(k) => bind(Slot::Curvature(i), k, fi, "contact.curvature"),
                CurvatureSpec::Radius(r) => bind(Slot::Radius(i), r, fi, "contact.radius"),
            }
            if let Some(mu) = &c.friction {
                bind(Slot::Friction(i), mu, fi, "contact.friction");
            }
            if let ModeSpec::Var(k) = c.mode {
                modes.push((i, k));
            }
        }
        let checks_rules = bindings.iter().any(|b| {
            matches!(
                b.slot,
                Slot::Mass
                    | Slot::TipRadius(_)
                    | Slot::Stiffness(..)
                    | Slot::Prismatic(..)
                    | Slot::Friction(_)
            )
        });
        PointProgram {
            template,
            bindings,
            modes,
            checks_rules,
        }
    }
}

impl PointProgram {
    /// A grasp to instantiate into (a copy of the template).
    pub fn grasp(&self) -> Grasp {
        self.template.clone()
    }

    /// Writes the swept values of a point into `out`, which must come from
    /// [`PointProgram::grasp`] (constants are not rewritten). Same result as
    /// [`Scenario::instantiate`], without allocating and without recomputing constants.
    pub fn instantiate(
        &self,
        scenario: &Scenario,
        vars: &[f64],
        out: &mut Grasp,
    ) -> Result<(), PointError> {
        for b in &self.bindings {
            let v = b.expr.eval(vars).map_err(|e| PointError {
                finger: b.finger,
                field: b.field,
                problem: PointProblem::Eval(e),
            })?;
            let rule = |r: &'static str| PointError {
                finger: b.finger,
                field: b.field,
                problem: PointProblem::Rule(r),
            };
            match b.slot {
                Slot::ObjectPose(k) => set_pose(&mut out.object.pose, k, v),
                Slot::Mass => out.object.mass = v,
                Slot::Com(k) => out.object.com[k] = v,
                Slot::Gravity(k) => out.object.gravity[k] = v,
                Slot::Offset(i, j, k) => set_pose(&mut out.fingers[i].chain.joints[j].offset, k, v),
                Slot::Q(i, j) => out.fingers[i].chain.joints[j].q = v,
                Slot::Tip(i, k) => out.fingers[i].chain.tip[k] = v,
                Slot::TipRadius(i) => out.fingers[i].tip_radius = v,
                Slot::BaseAngle(i) => {
                    out.fingers[i].base = BasePlacement::Derived {
                        angle: Angle::new(v),
                    }
                }
                Slot::Base(i, k) => {
                    if let BasePlacement::Fixed(pose) = &mut out.fingers[i].base {
                        set_pose(pose, k, v);
                    }
                }
                Slot::Stiffness(i, k) => {
                    if let Stiffness::Joint(m) = &mut out.fingers[i].stiffness {
                        m[(k / 2, k % 2)] = v;
                    }
                }
                Slot::Prismatic(i, k) => {
                    if let Stiffness::AtContact(s) = &mut out.fingers[i].stiffness {
                        s[k] = v;
                    }
                }
                Slot::Force(i, k) => out.fingers[i].force[k] = v,
                Slot::Point(i, k) => out.fingers[i].contact.point[k] = v,
                Slot::Normal(i) => out.fingers[i].contact.normal = Angle::new(v),
                Slot::Curvature(i) => out.fingers[i].contact.kappa_o = v,
                Slot::Radius(i) => {
                    if v == 0.0 {
                        return Err(rule("must not be 0 (use curvature = 0 for a flat surface)"));
                    }
                    out.fingers[i].contact.kappa_o = 1.0 / v;
                }
                Slot::Friction(i) => out.fingers[i].contact.friction = Some(v),
            }
        }
        for &(i, k) in &self.modes {
            out.fingers[i].contact.mode = scenario.grid.vars[k]
                .values
                .mode(vars[k] as u64)
                .unwrap_or(ContactMode::Sliding);
        }
        if self.checks_rules {
            check_point_rules(out)
        } else {
            Ok(())
        }
    }
}

/// The rules a swept value can break at one point (constants were checked at validation).
fn check_point_rules(g: &Grasp) -> Result<(), PointError> {
    let fail = |finger: Option<usize>, field: &'static str, rule: &'static str| {
        Err(PointError {
            finger,
            field,
            problem: PointProblem::Rule(rule),
        })
    };
    if g.object.mass < 0.0 {
        return fail(None, "object.mass", "must be ≥ 0");
    }
    for (i, f) in g.fingers.iter().enumerate() {
        if f.tip_radius <= 0.0 {
            return fail(Some(i), "tip_radius", "must be > 0");
        }
        match &f.stiffness {
            Stiffness::Joint(m) if !is_spd(m) => {
                return fail(Some(i), "stiffness", "must be symmetric positive definite")
            }
            Stiffness::AtContact(s) if s[0] <= 0.0 || s[1] <= 0.0 => {
                return fail(Some(i), "stiffness.prismatic", "must be > 0")
            }
            _ => {}
        }
        if f.contact.friction.is_some_and(|mu| mu < 0.0) {
            return fail(Some(i), "contact.friction", "must be ≥ 0");
        }
    }
    Ok(())
}
