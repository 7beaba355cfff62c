//! The validated scenario: what the file says, every rule of the format checked.
//!
//! Each number is a [`Param`]: a constant, or a compiled expression over the sweep
//! variables. Structural choices (joint types, how the base, the stiffness and the
//! curvature are given) are enums. Nothing here is checked again: the types are only
//! built by [`Scenario::try_from`](crate::scenario::Scenario) (see `validate.rs`), and the
//! numbers are turned into a concrete [`Grasp`](crate::model::Grasp) by the slots of
//! `slots.rs`. Units are SI (m, rad, N, N·m/rad, N/m, kg, m/s²); frames as in the
//! project's conventions (object quantities in Σo, poses and forces in Σb).

use crate::forces::equilibrium::AssignMethod;
use crate::math::geometry::Vec3;
use crate::mechanics::chain::JointType;
use crate::mechanics::contact::ContactMode;
use crate::mechanics::ik::Branch;
use crate::mechanics::shape::{MassProperties, Outline, OutlineOptions, PieceRef, ShapeSpec};
use crate::scenario::expr::Expr;
use std::fmt;
use std::sync::Arc;

use super::errors::{FieldPath, PointError, PointProblem, Shortest};
use super::grid::Grid;

/// A number of the scenario: a constant, or an expression over the sweep variables.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Param {
    /// A value known when the file is read.
    Const(f64),
    /// An expression that uses at least one sweep variable.
    Expr(Box<Expr>),
}

impl Param {
    /// Zero.
    pub const ZERO: Param = Param::Const(0.0);

    /// The constant value, or `None` for a swept value.
    #[inline]
    pub fn constant(&self) -> Option<f64> {
        match self {
            Param::Const(v) => Some(*v),
            Param::Expr(_) => None,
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

/// As written, for messages: a number, or an expression in double quotes.
impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Param::Const(v) => write!(f, "{}", Shortest(*v)),
            Param::Expr(e) => write!(f, "\"{}\"", e.source()),
        }
    }
}

/// How a joint is given.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Revolute or prismatic.
    pub kind: JointType,
    /// `[x, y, angle]` of the joint frame before it moves.
    pub offset: [Param; 3],
    /// Joint value; `None` where inverse kinematics solves it ([`FingerSpec::solve`]).
    pub q: Option<Param>,
}

/// How the finger base is given.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum BaseSpec {
    /// Orientation given; position derived from the contact.
    Derived(Param),
    /// A fixed pose `[x, y, angle]`, checked against the contact.
    Fixed([Param; 3]),
}

/// How the stiffness is given.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum StiffnessSpec {
    /// The n×n joint stiffness of a finger of n joints, by rows (n² entries; a diagonal
    /// `[s1, …, sn]` has zero off-diagonal terms).
    Joint(Vec<Param>),
    /// `{ prismatic = [sx, sy] }` (two-joint fingers): the stiffness required at the contact.
    Prismatic([Param; 2]),
}

/// How the object's curvature is given.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CurvatureSpec {
    /// κo itself.
    Curvature(Param),
    /// The signed radius 1/κo.
    Radius(Param),
}

impl CurvatureSpec {
    /// The key it was given under (`curvature` or `radius`).
    pub fn key(&self) -> &'static str {
        match self {
            CurvatureSpec::Curvature(_) => "curvature",
            CurvatureSpec::Radius(_) => "radius",
        }
    }
}

/// The contact mode, fixed or swept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModeSpec {
    /// The same at every point.
    Fixed(ContactMode),
    /// The value of the string sweep variable with this index.
    Var(usize),
}

/// Where a contact is and how the surface is shaped there.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ContactGeometry {
    /// Written out: `point`, `normal` and `curvature` or `radius`.
    Given {
        /// Point in Σo.
        point: [Param; 2],
        /// Outward normal angle in Σo.
        normal: Param,
        /// κo or its radius.
        curvature: CurvatureSpec,
    },
    /// `at = s`: point, normal and curvature of `[object.shape]` at arc-length fraction s.
    At(Param),
    /// `at = { piece = K, t = u }` or `at = { edge = K, t = u }`: the same at the fraction
    /// `t` of piece or edge `K`'s length, counter-clockwise ([`Outline::s_of`]). `K` is a
    /// constant; `t` may be swept (outside [0, 1] it is `invalid_input` at that point).
    OnPiece {
        /// The piece or edge.
        on: PieceRef,
        /// The fraction of its length.
        t: Param,
    },
}

/// A contact as given.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSpec {
    /// Point, normal and curvature, or their location on the outline.
    pub geometry: ContactGeometry,
    /// Sliding or rolling.
    pub mode: ModeSpec,
    /// μ, when given.
    pub friction: Option<Param>,
    /// The contact's own minimum normal push (N), over `[forces] grip`.
    pub grip: Option<Param>,
    /// The contact's own maximum normal push (N), over `[forces] limit`.
    pub limit: Option<Param>,
    /// A set normal push (N, a clamp): grip = limit = push.
    pub push: Option<Param>,
}

/// A finger as given.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerSpec {
    /// Unique name; CSV columns are prefixed with it.
    pub name: String,
    /// `locator = true`: a fixed pin ([`crate::model::Body::Locator`]); then `joints` is empty,
    /// `tip` zero, `base` the default, `solve`, `branch_var` and `limits` `None`, and the
    /// stiffness [`StiffnessSpec::Prismatic`].
    pub locator: bool,
    /// The joints, base first: n ≥ 2 (the chain of the grasp's `Finger`).
    pub joints: Vec<JointSpec>,
    /// Fingertip-circle centre in the last joint's moved frame.
    pub tip: [Param; 2],
    /// Fingertip radius.
    pub tip_radius: Param,
    /// Base placement.
    pub base: BaseSpec,
    /// `Some(branch)`: a fixed base without joint values, which inverse kinematics solves
    /// at each point (`crate::mechanics::ik`) on this branch.
    pub solve: Option<Branch>,
    /// `branch` given as a string sweep variable (its index): each point's branch is that
    /// variable's value there ([`FingerSpec::branch_at`]); `solve` holds its first value.
    pub branch_var: Option<usize>,
    /// `limits` on the joint values (given or solved): one `[lo, hi]` per joint (the count
    /// validated), each bound a number or an expression of sweep variables. Constant rows
    /// keep their rule ([`check_range`](crate::mechanics::ik::check_range)) from validation on; a swept
    /// row is checked at each point (`invalid_input`), see `program.rs`.
    pub limits: Option<Vec<[Param; 2]>>,
    /// Stiffness.
    pub stiffness: StiffnessSpec,
    /// Force on the finger (Σb), unless forces are assigned.
    pub force: Option<[Param; 2]>,
    /// The contact.
    pub contact: ContactSpec,
}

impl FingerSpec {
    /// The number of joints reported (`_tau1 … _tau<n>`, `_q1 … _q<n>`): the chain's, or a
    /// locator's two springs.
    #[inline]
    pub fn joint_count(&self) -> usize {
        if self.locator {
            2
        } else {
            self.joints.len()
        }
    }

    /// The inverse-kinematics branch at a point whose variable values are `vars` (`None`
    /// where the joint values are given): [`FingerSpec::solve`], or with a branch variable
    /// its value there.
    #[inline]
    pub fn branch_at(&self, grid: &Grid, vars: &[f64]) -> Option<Branch> {
        let k = match (self.solve, self.branch_var) {
            (Some(_), Some(k)) => k,
            (solve, _) => return solve,
        };
        match (grid.vars.get(k), vars.get(k)) {
            (Some(var), Some(&v)) => var.values.branch(v as u64).or(self.solve),
            _ => self.solve,
        }
    }
}

/// The object's outline (`[object.shape]`): the shape as given and the [`Outline`] built
/// from it once, at validation; where a shape value depends on a sweep variable, the outline
/// of each point is built from [`ShapeInfo::swept`] (see `validate.rs` and `memo.rs`).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeInfo {
    /// The validated numbers of `[object.shape]` (with a swept value: those of the first
    /// grid point whose outline can be built).
    pub spec: ShapeSpec,
    /// The outline with its tables, shared by every grid point (with a swept value: that of
    /// [`ShapeInfo::spec`]; a point's own comes from [`ShapeInfo::outline_at`]).
    pub outline: Arc<Outline>,
    /// Where a shape value depends on a sweep variable: every value of the shape as a
    /// parameter, in the order of [`ShapeSpec::values`].
    pub swept: Option<Vec<Param>>,
    /// How the outline is read (`corner_angle`, `scale`, `flip_y`; fillets of length 0 kept
    /// as pieces where `corner_radius` is swept).
    pub options: OutlineOptions,
}

impl ShapeInfo {
    /// The shape at a point: the numbers of [`ShapeInfo::swept`] evaluated at `vars` into
    /// `values` (reused), or `None` for a constant shape.
    pub fn values_at(
        &self,
        vars: &[f64],
        values: &mut Vec<f64>,
    ) -> Option<Result<(), crate::scenario::expr::EvalError>> {
        let swept = self.swept.as_ref()?;
        values.clear();
        for p in swept {
            match p {
                Param::Const(v) => values.push(*v),
                Param::Expr(e) => match e.eval(vars) {
                    Ok(v) => values.push(v),
                    Err(err) => return Some(Err(err)),
                },
            }
        }
        Some(Ok(()))
    }

    /// The outline at a point (built anew for a swept shape: this allocates; the point
    /// evaluator keeps the outlines it built, see `memo.rs`).
    pub fn outline_at(&self, vars: &[f64]) -> Result<Arc<Outline>, PointError> {
        let mut values = Vec::new();
        match self.values_at(vars, &mut values) {
            None => Ok(self.outline.clone()),
            Some(Err(e)) => Err(PointError {
                field: FieldPath::top("object.shape"),
                problem: PointProblem::Eval(e),
            }),
            Some(Ok(())) => Outline::with_options(&self.spec.with_values(&values), &self.options)
                .map(Arc::new)
                .map_err(|e| PointError {
                    field: FieldPath::top(e.field()),
                    problem: PointProblem::Rule(SWEPT_SHAPE_INVALID),
                }),
        }
    }
}

/// The rule a swept shape breaks at a point where its outline cannot be built.
pub const SWEPT_SHAPE_INVALID: &str =
    "is not a valid outline at this point (as a constant it would be a scenario error)";

impl ShapeInfo {
    /// Area, centroid and polar inertia per unit areal density of the uniform shape.
    ///
    /// This is where the object's defaults from the shape come from: `com` (the centroid,
    /// applied at validation), the mass of a `density` (density × area) and, for modal
    /// outputs, the inertia about the centre of gravity (`polar_inertia × mass / area`).
    pub fn mass_properties(&self) -> MassProperties {
        self.outline.mass_properties()
    }
}

/// The object's moment of inertia about its centre of gravity (kg·m²).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Inertia {
    /// `[object] inertia`, a constant > 0.
    Given(f64),
    /// `[object] inertia`, an expression of sweep variables (> 0 at a point, else the point
    /// is `invalid_input`: [`Scenario::swept_inertia`]).
    Swept(Box<Expr>),
    /// The uniform shape's, per unit mass (J/A in m²: the polar moment of area about the
    /// centroid over the area); the inertia at a point is its mass times this.
    PerMass(f64),
    /// The uniform shape's at each point, where a shape value is swept: the point's mass
    /// times J/A of the point's own outline.
    PerMassOfOutline,
}

/// The object's defaults that a swept shape value changes from point to point: they come
/// from each point's outline (its area and centroid; its J/A is [`Inertia::PerMassOfOutline`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FromOutline {
    /// The mass is `density` × the point's area.
    pub mass: bool,
    /// The centre of gravity is the point's centroid (no `com` given).
    pub com: bool,
}

/// The object as given.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSpec {
    /// `[x, y, angle]` of Σo in Σb.
    pub pose: [Param; 3],
    /// Mass (kg): `mass` as given, or `density × area` of the shape (with a swept shape value
    /// 0 here: each point's is [`Scenario::mass_at`], see [`FromOutline`]).
    pub mass: Param,
    /// `density` (kg/m²) as given, when the mass comes from it.
    pub density: Option<Param>,
    /// Centre of gravity in Σo (defaults to the shape's centroid; with a swept shape value,
    /// to each point's, see [`FromOutline`]).
    pub com: [Param; 2],
    /// What each point takes from its own outline where a shape value is swept (nothing for
    /// a constant shape, whose defaults are resolved into the fields above).
    pub from_outline: FromOutline,
    /// Gravitational acceleration in Σb.
    pub gravity: [Param; 2],
    /// Moment of inertia about the centre of gravity, where the modal outputs need one:
    /// `inertia` as given, or that of the uniform shape (see [`Inertia`]).
    pub inertia: Option<Inertia>,
    /// `[object.shape]`, when given.
    pub shape: Option<ShapeInfo>,
}

/// What `[select]` ranks the grid points by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Objective {
    /// The smallest eigenvalue of D·H·D.
    #[default]
    LambdaMin,
    /// The smallest μ of `H v = μ M v` (`modal_lambda_min`, 1/s²): needs `mass > 0` and an
    /// `inertia`.
    NaturalFreq,
}

impl Objective {
    /// Every objective with its name in the file.
    pub const ALL: &'static [(&'static str, Objective)] = &[
        ("lambda_min", Objective::LambdaMin),
        ("natural_freq", Objective::NaturalFreq),
    ];

    /// The CSV column holding the score a point is ranked by.
    pub fn column(self) -> &'static str {
        match self {
            Objective::LambdaMin => "weighted_lambda_min",
            Objective::NaturalFreq => "modal_lambda_min",
        }
    }

    /// The score's name in messages.
    pub fn label(self) -> &'static str {
        match self {
            Objective::LambdaMin => "weighted λ_min",
            Objective::NaturalFreq => "modal λ_min [1/s²]",
        }
    }

    /// The score of an analysed point (greater is better), where it is defined.
    #[inline]
    pub fn score(self, a: &crate::analysis::Analysis) -> Option<f64> {
        match self {
            Objective::LambdaMin => a.weighted_lambda_min,
            Objective::NaturalFreq => a.modal_lambda_min,
        }
    }
}

/// Pose selection (`[select]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Select {
    /// What the best list is ranked by.
    pub objective: Objective,
    /// Diagonal of D (units of x, y, ζ).
    pub scale: Vec3,
    /// Length of the best list.
    pub top: usize,
    /// Refine the best list by a local optimisation over the numeric sweep variables
    /// (`refine`, default false; see `run::refine`).
    pub refine: bool,
    /// A point enters the best list only if it is more than this many grid steps from every
    /// better point in it (`distinct`, ≥ 0, default 0; see `run::select`).
    pub distinct: f64,
    /// Rank by the objective under perturbations of sweep variables (`robust`; see
    /// `run::robust`).
    pub robust: Option<Robust>,
}

/// `[select] robust`, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Robust {
    /// The varied variables in the sweep's declaration order.
    pub vary: Vec<Varied>,
    /// Number of perturbations (1..=4096); perturbation 0, the nominal point, comes in addition.
    pub samples: usize,
    /// How the samples + 1 objective values make one.
    pub measure: Measure,
}

/// One varied sweep variable of [`Robust`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Varied {
    /// Its position among the sweep variables.
    pub var: usize,
    /// Its tolerance t > 0 (the variable's units).
    pub tolerance: f64,
    /// The prime base of its Halton coordinate (2, 3, 5, … in the order of [`Robust::vary`]).
    pub prime: u64,
}

/// `[select] robust.measure`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measure {
    /// The smallest of the values.
    Worst,
    /// The q-quantile, 0 < q < 1: the k-th smallest, k = max(1, ⌈q·(samples + 1) − 1e-9⌉).
    Quantile(f64),
}

/// How contact forces are obtained (`[forces]`).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ForceSpec {
    /// Each finger's `force`.
    Given,
    /// Equilibrium force assignment.
    Assign {
        /// Objective.
        method: ForceMethod,
        /// Minimum normal push (N); `None` where every contact gives its own `grip` or
        /// `push`.
        grip: Option<Param>,
        /// Maximum normal push (N).
        limit: Option<Param>,
    },
}

/// What `[forces] assign` asks for, when forces are assigned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ForceMethod {
    /// One of the equilibrium programs (`min_norm`, `min_max`, `max_margin`; module
    /// `equilibrium`).
    Program(AssignMethod),
    /// `max_stability`: the admissible forces that maximise the `[select]` objective on H of
    /// those forces (module `stability_forces`). Needs a `limit`.
    MaxStability,
}

/// The names of `[forces] assign` and what they select (`None`: forces are given).
pub const ASSIGN_METHODS: &[(&str, Option<ForceMethod>)] = &[
    ("given", None),
    (
        "min_norm",
        Some(ForceMethod::Program(AssignMethod::MinNorm)),
    ),
    ("min_max", Some(ForceMethod::Program(AssignMethod::MinMax))),
    (
        "max_margin",
        Some(ForceMethod::Program(AssignMethod::MaxMargin)),
    ),
    ("max_stability", Some(ForceMethod::MaxStability)),
];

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

impl Scenario {
    /// Number of grid points.
    pub fn len(&self) -> u64 {
        self.grid.len()
    }

    /// Always false: a scenario has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The object's mass matrix at a point (`object` as the point's slots filled it, on the
    /// point's `outline`), where the modal outputs exist: an `inertia` is given and the mass
    /// is > 0.
    pub fn mass_matrix(
        &self,
        object: &crate::model::Object,
        outline: Option<&Outline>,
        vars: &[f64],
    ) -> Option<crate::analysis::modal::MassMatrix> {
        let inertia = self.inertia(object, outline, vars)?;
        crate::analysis::modal::MassMatrix::new(object.mass, object.com, inertia).ok()
    }

    /// The object's moment of inertia about its centre of gravity at the point `vars` (kg·m²),
    /// on the point's `outline` (needed where a shape value is swept), where the modal outputs
    /// exist (see [`Scenario::mass_matrix`]).
    pub fn inertia(
        &self,
        object: &crate::model::Object,
        outline: Option<&Outline>,
        vars: &[f64],
    ) -> Option<f64> {
        if object.mass <= 0.0 {
            return None;
        }
        Some(match self.object.inertia.as_ref()? {
            Inertia::Given(v) => *v,
            Inertia::Swept(_) => self.swept_inertia(vars)?.ok()?,
            Inertia::PerMass(k2) => object.mass * k2,
            Inertia::PerMassOfOutline => {
                let mp = outline?.mass_properties();
                object.mass * (mp.polar_inertia / mp.area)
            }
        })
    }

    /// A swept `[object] inertia` at the point `vars` (`None` where it is not swept): its
    /// value where it is > 0 (with a finite square), else the point's error.
    pub fn swept_inertia(&self, vars: &[f64]) -> Option<Result<f64, PointError>> {
        let Some(Inertia::Swept(e)) = &self.object.inertia else {
            return None;
        };
        let field = FieldPath::top("object.inertia");
        Some(match e.eval(vars) {
            Ok(v) if v > 0.0 && (v * v).is_finite() => Ok(v),
            Ok(_) => Err(PointError {
                field,
                problem: PointProblem::Rule("must be > 0 (with a square that does not overflow)"),
            }),
            Err(e) => Err(PointError {
                field,
                problem: PointProblem::Eval(e),
            }),
        })
    }

    /// The object's mass at the point `vars` whose outline is `outline`: `density` × its area
    /// where a swept shape gives the mass ([`FromOutline::mass`]), else `mass` (or the
    /// constant shape's `density` × area) there.
    pub fn mass_at(&self, vars: &[f64], outline: Option<&Outline>) -> Result<f64, PointError> {
        let eval = |p: &Param, field: &'static str| match p {
            Param::Const(v) => Ok(*v),
            Param::Expr(e) => e.eval(vars).map_err(|e| PointError {
                field: FieldPath::top(field),
                problem: PointProblem::Eval(e),
            }),
        };
        match (&self.object.density, outline) {
            (Some(d), Some(o)) if self.object.from_outline.mass => {
                Ok(eval(d, "object.density")? * o.mass_properties().area)
            }
            _ => eval(&self.object.mass, "object.mass"),
        }
    }

    /// Writes into `object` what the point `vars` takes from its own `outline` where a shape
    /// value is swept ([`FromOutline`]): the mass of a `density` and the centroid as the
    /// centre of gravity. Nothing for a constant shape.
    pub(crate) fn object_from_outline(
        &self,
        vars: &[f64],
        outline: &Outline,
        object: &mut crate::model::Object,
    ) -> Result<(), PointError> {
        let from = self.object.from_outline;
        if from.mass {
            object.mass = self.mass_at(vars, Some(outline))?;
        }
        if from.com {
            object.com = outline.mass_properties().centroid;
        }
        Ok(())
    }

    /// `[select] robust`, where given.
    pub fn robust(&self) -> Option<&Robust> {
        self.select.as_ref().and_then(|s| s.robust.as_ref())
    }

    /// The CSV column the best list is ranked by: `robust_objective` with `robust`, else the
    /// objective's column.
    pub fn rank_column(&self) -> &'static str {
        if self.robust().is_some() {
            "robust_objective"
        } else {
            self.objective().column()
        }
    }

    /// The score a point is ranked by (greater is better): its `robust_objective` with
    /// `robust`, else its objective; `None` where the point is not ranked (its own status is
    /// not `ok`, or the score is not finite).
    #[inline]
    pub fn rank_score(&self, a: &crate::analysis::Analysis) -> Option<f64> {
        if a.status != crate::model::status::Status::Ok {
            return None;
        }
        let s = match self.robust() {
            Some(_) => a.robust.map(|r| r.objective),
            None => self.objective().score(a),
        };
        s.filter(|v| v.is_finite())
    }

    /// What `[select]` ranks by (`lambda_min` without it).
    pub fn objective(&self) -> Objective {
        self.select
            .as_ref()
            .map_or(Objective::default(), |s| s.objective)
    }

    /// The D of `[select]` (ones without it).
    pub fn scale(&self) -> Vec3 {
        self.select.as_ref().map_or(Vec3::repeat(1.0), |s| s.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_show_as_written() {
        assert_eq!(Param::Const(-0.5).to_string(), "-0.5");
        let e = Expr::parse("2*x", &["x"]).unwrap();
        let p = Param::Expr(Box::new(e));
        assert_eq!(p.to_string(), "\"2*x\"");
        assert_eq!(p.constant(), None);
        assert!(p.uses(0) && !p.uses(1) && !p.is_constant());
        assert_eq!(Param::ZERO.constant(), Some(0.0));
        assert!(!Param::ZERO.uses(0));
    }

    #[test]
    fn names_are_unique() {
        let names: Vec<&str> = ASSIGN_METHODS.iter().map(|(n, _)| *n).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        assert_eq!(Objective::ALL[0].0, "lambda_min");
        assert_eq!(CurvatureSpec::Radius(Param::ZERO).key(), "radius");
    }
}
