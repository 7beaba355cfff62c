//! From a validated scenario to the concrete grasp of a grid point.
//!
//! Two paths, both derived from the one field walk of `slots.rs` and the rules of
//! `rules.rs`, so they cannot drift apart:
//!
//! * [`Scenario::instantiate`], the general path: shape the grasp, write every field,
//!   check every per-point rule.
//! * [`PointProgram`], the fast path used by sweeps: [`Scenario::compile`] fills a template
//!   grasp with the constants once, and keeps one compiled binding per swept slot plus the
//!   rules that read a swept slot. Instantiating a point evaluates those bindings into a copy
//!   of the template and runs those rules; it allocates nothing and walks no tree.
//!
//! Force bounds of `[forces]` (N) are handled the same way ([`PointProgram::force_bounds`]).
//! Forces that are assigned are left at zero in the grasp.

use super::errors::{FieldPath, PointError, PointProblem};
use super::memo::{index_of, FingerTable, Placed, PlanMemo, Solved, MAX_VALUES};
use super::rules::{AtPoint, Rule, Violation};
use super::slots::{has_finite_square, Field, ForceBounds, Slot, TOO_LARGE};
use super::spec::{ContactGeometry, FingerSpec, ForceMethod, ModeSpec, Param, Scenario};
use crate::chain::Chain;
use crate::contact::ContactMode;
use crate::expr::Expr;
use crate::geometry::{Angle, Pose};
use crate::ik::{check_joint, check_range, Branch, Ik, IkOutcome};
use crate::model::{BasePlacement, Finger, Grasp};
use crate::shape::{Location, Outline, PieceRefError};
use crate::status::Status;

/// One swept value and where it goes.
#[derive(Clone, Debug)]
struct Binding {
    slot: Slot,
    expr: Expr,
}

impl Binding {
    #[inline]
    fn apply(
        &self,
        vars: &[f64],
        grasp: &mut Grasp,
        bounds: &mut ForceBounds,
    ) -> Result<(), PointError> {
        let v = self.expr.eval(vars).map_err(|e| PointError {
            field: self.slot.field(),
            problem: PointProblem::Eval(e),
        })?;
        self.slot.write(grasp, bounds, v).map_err(|r| PointError {
            field: self.slot.field(),
            problem: PointProblem::Rule(r),
        })
    }
}

/// A contact placed `at` a swept location: finger `finger`, the fraction `expr`.
#[derive(Clone, Debug)]
struct AtBinding {
    finger: usize,
    /// An expression, or (with a swept shape, where every contact is placed per point) a
    /// constant.
    at: Param,
}

/// A swept contact mode: finger `finger` takes the mode of variable `var`.
#[derive(Clone, Copy, Debug)]
struct ModeBinding {
    finger: usize,
    var: usize,
}

/// A rule's failure at a point, as a [`PointError`] naming the rule's field.
fn rule_error(rule: Rule, scenario: &Scenario, v: Violation) -> PointError {
    PointError {
        field: rule.field_slot(scenario).field(),
        problem: PointProblem::Rule(match v {
            Violation::Rule(msg) => msg,
            Violation::Curvature { .. } => "κo + κf must be > 0",
            Violation::BaseMiss(_) => "the fingertip misses its contact",
        }),
    }
}

/// Writes the constant fields of `scenario` into `grasp` and `bounds` (shaped first), and
/// with `vars` the swept ones too. Stops at the first value that cannot be stored.
pub(crate) fn fill(
    scenario: &Scenario,
    vars: Option<&[f64]>,
    grasp: &mut Grasp,
    bounds: &mut ForceBounds,
) -> Result<(), PointError> {
    scenario.shape_into(grasp);
    *bounds = ForceBounds::default();
    // The outline: the scenario's, or with a swept shape value the point's (built here; the
    // compiled program keeps the outlines it built). Without values a swept shape places no
    // contact.
    let shape = scenario.object.shape.as_ref();
    let swept = shape.is_some_and(|s| s.swept.is_some());
    let outline = match (shape, vars) {
        (Some(s), Some(vars)) if swept => Some(s.outline_at(vars)?),
        (Some(s), _) => Some(s.outline.clone()),
        (None, _) => None,
    };
    let mut result = Ok(());
    // The first planning status (a contact at a corner); the walk goes on so that every
    // other field, and every other contact, is still filled in.
    let mut status = None;
    scenario.fields(|field| {
        if result.is_err() {
            return;
        }
        match field {
            Field::Num(Slot::At(i), p) => {
                let s = match (p, vars) {
                    (Param::Const(v), _) => *v,
                    (Param::Expr(e), Some(vars)) => match e.eval(vars) {
                        Ok(v) => v,
                        Err(e) => {
                            result = Err(PointError {
                                field: Slot::At(i).field(),
                                problem: PointProblem::Eval(e),
                            });
                            return;
                        }
                    },
                    (Param::Expr(_), None) => return,
                };
                if swept && vars.is_none() {
                    return;
                }
                let s = match at_s(scenario, i, s, outline.as_deref()) {
                    Ok(s) => s,
                    Err(e) => {
                        result = Err(e);
                        return;
                    }
                };
                match place_at(outline.as_deref(), i, s, grasp) {
                    Err(e) if matches!(e.problem, PointProblem::Status(_)) => {
                        status = status.or(Some(e));
                    }
                    other => result = other,
                }
            }
            Field::Num(slot, p) => result = store(slot, p, vars, grasp, bounds),
            Field::Mode {
                finger,
                mode: ModeSpec::Var(k),
            } => {
                if let (Some(vars), Some(f)) = (vars, grasp.fingers.get_mut(finger)) {
                    f.contact.mode = mode_of(scenario, k, vars);
                }
            }
            Field::Mode { .. } => {}
        }
    });
    result?;
    if let (None, Some(vars)) = (status, vars) {
        status = solve_hands(scenario, vars, grasp);
    }
    status.map_or(Ok(()), Err)
}

/// Joint values of the fixed hands and the joint-limit rule, after every contact is placed:
/// for each finger with [`FingerSpec::solve`](super::FingerSpec) the joint values by
/// [`Ik::solve`] (tip-circle centre at `p + r_f·n` in Σb), then its `limits` on the values
/// given or solved. Returns the worst planning status over the fingers: `unreachable` or
/// `singular` (nothing built) or `joint_limit` (the grasp is complete and still analysed).
#[inline]
pub(crate) fn solve_hands(
    scenario: &Scenario,
    vars: &[f64],
    grasp: &mut Grasp,
) -> Option<PointError> {
    let pose = grasp.object.pose;
    let mut worst = None;
    for (i, (spec, finger)) in scenario.fingers.iter().zip(&mut grasp.fingers).enumerate() {
        // A locator has no joints: no inverse kinematics, no limits.
        let Some(chain) = finger.chain() else {
            continue;
        };
        let branch = spec.branch_at(&scenario.grid, vars);
        let limits = match Ranges::at(spec, i, chain, vars) {
            Ok(l) => l,
            Err(e) => return Some(e),
        };
        worst = worse(worst, i, solve_finger(branch, limits, None, finger, &pose));
    }
    worst
}

/// One bound of finger `i`'s `limits` at `vars` (a swept bound keeps the rule of every number,
/// [`has_finite_square`], here).
#[inline]
fn bound(p: &Param, i: usize, vars: &[f64]) -> Result<f64, PointError> {
    let field = FieldPath::finger(i, "limits");
    let v = match p {
        Param::Const(v) => return Ok(*v),
        Param::Expr(e) => e.eval(vars).map_err(|e| PointError {
            field,
            problem: PointProblem::Eval(e),
        })?,
    };
    if has_finite_square(v) {
        Ok(v)
    } else {
        Err(PointError {
            field,
            problem: PointProblem::Rule(TOO_LARGE),
        })
    }
}

/// Joint `j`'s range of finger `i` at `vars`, its rule ([`check_range`]) checked (a constant
/// range was checked at validation and passes; a swept one may break it here:
/// `invalid_input`).
#[inline]
fn range_at(
    row: &[Param; 2],
    i: usize,
    j: usize,
    revolute: bool,
    vars: &[f64],
) -> Result<[f64; 2], PointError> {
    let (lo, hi) = (bound(&row[0], i, vars)?, bound(&row[1], i, vars)?);
    check_range(j, lo, hi, revolute).map_err(|e| PointError {
        field: FieldPath::finger(i, "limits"),
        problem: PointProblem::Rule(e.rule()),
    })?;
    Ok([lo, hi])
}

/// Finger `i`'s joint ranges (`limits`, one row per joint) at a point, read on demand by
/// [`range_at`].
#[derive(Clone, Copy)]
struct Ranges<'a> {
    rows: &'a [[Param; 2]],
    i: usize,
    vars: &'a [f64],
}

impl<'a> Ranges<'a> {
    /// Finger `i`'s ranges at `vars` (joint kinds those of `chain`), every range's rule
    /// checked; `None` without limits. Allocation-free.
    #[inline]
    fn at(
        spec: &'a FingerSpec,
        i: usize,
        chain: &Chain,
        vars: &'a [f64],
    ) -> Result<Option<Ranges<'a>>, PointError> {
        let Some(rows) = spec.limits.as_deref() else {
            return Ok(None);
        };
        let ranges = Ranges { rows, i, vars };
        for j in 0..rows.len().min(chain.len()) {
            ranges.range(j, chain.is_revolute(j))?;
        }
        Ok(Some(ranges))
    }

    /// Joint `j`'s range.
    #[inline]
    fn range(&self, j: usize, revolute: bool) -> Result<[f64; 2], PointError> {
        range_at(&self.rows[j], self.i, j, revolute, self.vars)
    }
}

/// The joint-limit rule on a chain's values (given or solved), in place: where every joint
/// is inside its range the values to use are written (a revolute value shifted by 2kπ into
/// its range where it must be); else only the first joint outside is rewritten, with its value
/// wrapped into (−π, π] (a prismatic value as it is), and the status is `joint_limit`. The
/// ranges were checked by [`Ranges::at`]. Allocation-free.
#[inline]
fn apply_limits(ranges: Ranges<'_>, chain: &mut Chain) -> Option<(Status, &'static str)> {
    let n = ranges.rows.len().min(chain.len());
    let checked = |chain: &Chain, j: usize| {
        let revolute = chain.is_revolute(j);
        let q = chain.joints()[j].q;
        match ranges.range(j, revolute) {
            Ok([lo, hi]) => check_joint(lo, hi, revolute, q),
            // Checked by `Ranges::at`, so not reached: the value is left as it is.
            Err(_) => Ok(q),
        }
    };
    if let Some((j, value)) = (0..n).find_map(|j| checked(chain, j).err().map(|v| (j, v))) {
        chain.joints_mut()[j].q = value;
        return Some((Status::JointLimit, "limits"));
    }
    for j in 0..n {
        if let Ok(v) = checked(chain, j) {
            chain.joints_mut()[j].q = v;
        }
    }
    None
}

/// The worse of `worst` and finger `i`'s planning status `flag` (on a tie the earlier finger).
#[inline]
fn worse(
    worst: Option<PointError>,
    i: usize,
    flag: Option<(Status, &'static str)>,
) -> Option<PointError> {
    match flag {
        Some((status, name)) if worst.is_none_or(|w| status < w.status()) => Some(PointError {
            field: FieldPath::finger(i, name),
            problem: PointProblem::Status(status),
        }),
        _ => worst,
    }
}

/// One finger's step of [`solve_hands`]: writes its joint values (solved on `branch`, or
/// zero where nothing is built) and returns its planning status with the field it names.
/// `branch` is `None` where the joint values are given (and always for more than two
/// joints); `limits` the finger's ranges at this point ([`Ranges::at`]); `ik` is the finger's
/// [`Ik`] when it was built once for a constant chain.
#[inline]
fn solve_finger(
    branch: Option<Branch>,
    limits: Option<Ranges<'_>>,
    ik: Option<&Ik>,
    finger: &mut Finger,
    pose: &Pose,
) -> Option<(Status, &'static str)> {
    if let (Some(branch), Some(BasePlacement::Fixed(base))) = (branch, finger.base()) {
        let contact = finger.contact_frame(pose);
        let target = contact.p + finger.tip_radius * contact.n;
        let chain = finger.chain_mut()?;
        // A branch is only given to a two-joint finger (validation): another chain has no
        // inverse kinematics and is unreachable.
        let outcome = match ik {
            Some(ik) => ik.solve(&base, target, branch),
            None => {
                Ik::new(chain).map_or(IkOutcome::Unreachable, |ik| ik.solve(&base, target, branch))
            }
        };
        let joints = chain.joints_mut();
        match outcome {
            IkOutcome::Solved(q) => {
                joints[0].q = q[0];
                joints[1].q = q[1];
            }
            // Nothing is built: the joint values are reset to zero (the general path's
            // fresh grasp), so that no value of an earlier point is left behind.
            IkOutcome::Unreachable | IkOutcome::Singular => {
                joints.iter_mut().for_each(|j| j.q = 0.0);
                let status = match outcome {
                    IkOutcome::Unreachable => Status::Unreachable,
                    _ => Status::Singular,
                };
                return Some((status, "base"));
            }
        }
    }
    let chain = finger.chain_mut()?;
    limits.and_then(|ranges| apply_limits(ranges, chain))
}

/// Places finger `i`'s contact on the outline at arc-length fraction `s` (`s mod 1`): the
/// point, the outward normal and the curvature κo in Σo, from [`Outline::at`]
/// (`super::super::shape`). At a sharp corner only the point is written and the point's status is
/// `corner`.
#[inline]
pub(crate) fn place_at(
    outline: Option<&Outline>,
    i: usize,
    s: f64,
    grasp: &mut Grasp,
) -> Result<(), PointError> {
    let placed = outline.map(|o| locate(o, s));
    write_placed(i, placed, grasp)
}

/// The arc-length fraction of finger `i`'s contact for the value `v` of its `at`: `v` itself
/// for `at = s`, else the place at the fraction `v` of the piece or edge it names
/// ([`Outline::s_of`]); a `t` outside [0, 1] (or a piece the point's outline lacks) is that
/// point's `invalid_input`. Allocation-free.
#[inline]
pub(crate) fn at_s(
    scenario: &Scenario,
    i: usize,
    v: f64,
    outline: Option<&Outline>,
) -> Result<f64, PointError> {
    let on = match scenario.fingers.get(i).map(|f| &f.contact.geometry) {
        Some(ContactGeometry::OnPiece { on, .. }) => *on,
        _ => return Ok(v),
    };
    let Some(outline) = outline else {
        return Ok(v); // no shape: `place_at` says so
    };
    outline.s_of(on, v).map_err(|e| match e {
        PieceRefError::Outside { .. } => PointError {
            field: FieldPath::finger(i, "contact.at.t"),
            problem: PointProblem::Rule(T_OUTSIDE),
        },
        PieceRefError::NoPiece { .. } | PieceRefError::NoEdge { .. } => PointError {
            field: FieldPath::finger(i, "contact.at"),
            problem: PointProblem::Rule("names no piece or edge of the outline at this point"),
        },
    })
}

/// The rule of a swept `t` of `at = { piece | edge, t }`.
pub const T_OUTSIDE: &str = "must lie in [0, 1] (the fraction of the piece's length)";

/// The contact at arc-length fraction `s` of `outline` (see [`place_at`]).
#[inline]
fn locate(outline: &Outline, s: f64) -> Placed {
    match outline.at(s) {
        Location::Smooth(c) => Placed {
            point: c.point,
            normal: Angle::new(c.normal),
            kappa_o: c.curvature,
            corner: false,
        },
        // No normal or curvature here: zero, as in a fresh grasp, so that nothing of an
        // earlier point is left behind.
        Location::Corner { point } => Placed {
            point,
            normal: Angle::new(0.0),
            kappa_o: 0.0,
            corner: true,
        },
    }
}

/// Writes a placed contact into finger `i` (`None`: the scenario has no shape).
#[inline]
fn write_placed(i: usize, placed: Option<Placed>, grasp: &mut Grasp) -> Result<(), PointError> {
    let field = Slot::At(i).field();
    let (Some(p), Some(finger)) = (placed, grasp.fingers.get_mut(i)) else {
        return Err(PointError {
            field,
            problem: PointProblem::Rule("has no [object.shape] or finger to place it on"),
        });
    };
    finger.contact.point = p.point;
    finger.contact.normal = p.normal;
    finger.contact.kappa_o = p.kappa_o;
    if p.corner {
        Err(PointError {
            field,
            problem: PointProblem::Status(Status::Corner),
        })
    } else {
        Ok(())
    }
}

/// Which planning outputs of one finger exist at a point (`docs/scenario.md#csv-columns`):
/// the contact point always does; the normal and κo not at a sharp corner, the joint values
/// not where the inverse kinematics of a fixed hand was not solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FingerKnown {
    /// The joint values are the ones used (given, or solved).
    pub q: bool,
    /// The contact has a normal and a curvature.
    pub normal: bool,
}

/// Fills `out[i]` with what is known of finger `i` at a point of status `status` (`outline`:
/// the point's, where a shape value is swept; `None` for the scenario's), decided
/// from the status and by re-deriving the outcome (the corner test of `place_at`, the
/// inverse kinematics of `solve_hands`), never from the zero values those leave behind.
/// Allocation-free; the re-derivation runs only at `corner`, `unreachable` and `singular`.
pub fn known_outputs(
    scenario: &Scenario,
    vars: &[f64],
    grasp: &Grasp,
    outline: Option<&Outline>,
    status: Status,
    out: &mut [FingerKnown],
) {
    out.fill(FingerKnown {
        q: true,
        normal: true,
    });
    match status {
        Status::Corner => {
            // Nothing after the corner is built: the hands are not solved.
            for (k, spec) in out.iter_mut().zip(&scenario.fingers) {
                k.q = spec.solve.is_none();
            }
            // The point's outline (with a swept shape value), else the scenario's.
            let Some(outline) = outline.or(scenario.object.shape.as_ref().map(|s| &*s.outline))
            else {
                return;
            };
            scenario.fields(|field| {
                if let Field::Num(Slot::At(i), p) = field {
                    let s = match p {
                        Param::Const(v) => Some(*v),
                        Param::Expr(e) => e.eval(vars).ok(),
                    };
                    let s = s.and_then(|v| at_s(scenario, i, v, Some(outline)).ok());
                    if let (Some(s), Some(k)) = (s, out.get_mut(i)) {
                        if matches!(outline.at(s), Location::Corner { .. }) {
                            k.normal = false;
                        }
                    }
                }
            });
        }
        Status::Unreachable | Status::Singular => {
            let pose = grasp.object.pose;
            for ((k, spec), finger) in out.iter_mut().zip(&scenario.fingers).zip(&grasp.fingers) {
                let branch = spec.branch_at(&scenario.grid, vars);
                if let (Some(branch), Some(BasePlacement::Fixed(base)), Some(chain)) =
                    (branch, finger.base(), finger.chain())
                {
                    let contact = finger.contact_frame(&pose);
                    let target = contact.p + finger.tip_radius * contact.n;
                    k.q = Ik::new(chain).is_some_and(|ik| {
                        matches!(ik.solve(&base, target, branch), IkOutcome::Solved(_))
                    });
                }
            }
        }
        _ => {}
    }
}

/// Whether `e` is a planning status rather than a broken rule.
fn is_status(e: &PointError) -> bool {
    matches!(e.problem, PointProblem::Status(_))
}

/// Stores the value of `p` (constant, or evaluated at `vars`) in `slot`; a swept value
/// without `vars` is skipped.
#[inline]
fn store(
    slot: Slot,
    p: &Param,
    vars: Option<&[f64]>,
    grasp: &mut Grasp,
    bounds: &mut ForceBounds,
) -> Result<(), PointError> {
    let v = match (p, vars) {
        (Param::Const(v), _) => Ok(*v),
        (Param::Expr(e), Some(vars)) => e.eval(vars).map_err(PointProblem::Eval),
        (Param::Expr(_), None) => return Ok(()),
    };
    v.and_then(|v| slot.write(grasp, bounds, v).map_err(PointProblem::Rule))
        .map_err(|problem| PointError {
            field: slot.field(),
            problem,
        })
}

/// The mode that variable `k` has at a point.
#[inline]
fn mode_of(scenario: &Scenario, k: usize, vars: &[f64]) -> ContactMode {
    match (scenario.grid.vars.get(k), vars.get(k)) {
        (Some(var), Some(&v)) => var.values.mode(v as u64).unwrap_or(ContactMode::Sliding),
        _ => ContactMode::Sliding,
    }
}

/// A grasp without fingers, for the force slots (which never touch it).
fn scratch_grasp() -> Grasp {
    Grasp {
        object: crate::model::Object {
            pose: Pose::IDENTITY,
            mass: 0.0,
            com: crate::geometry::Vec2::zeros(),
            gravity: crate::geometry::Vec2::zeros(),
        },
        fingers: Vec::new(),
    }
}

/// Whether some input of `rule` is swept in `scenario`.
pub(crate) fn is_swept(scenario: &Scenario, rule: Rule) -> bool {
    let mut swept = false;
    scenario.fields(|field| {
        if let Field::Num(slot, p) = field {
            swept |= !p.is_constant() && rule.reads(slot);
        }
    });
    swept
}

impl Scenario {
    /// Fills `out` (from [`Scenario::empty_grasp`]) with the grasp at the grid point whose
    /// variable values are `vars` (see [`Grid::point`](super::Grid::point)), and checks the
    /// rules a point can break. With `vars = None` only the constants are written and only
    /// the rules that read no swept value are checked. Allocation-free when `out` has the
    /// right number of fingers.
    pub fn instantiate(&self, vars: Option<&[f64]>, out: &mut Grasp) -> Result<(), PointError> {
        let mut bounds = ForceBounds::default();
        let status = match fill(self, vars, out, &mut bounds) {
            Err(e) if is_status(&e) => Some(e),
            other => {
                other?;
                None
            }
        };
        // A broken rule (`invalid_input`) comes before a planning status.
        self.check_point_rules(vars.is_some(), |r| !r.on_forces(), out, &bounds)?;
        status.map_or(Ok(()), Err)
    }

    /// The force-assignment method and bounds `(method, grip, limit)` at a grid point, or
    /// `None` when forces are given. `vars = None` as in [`Scenario::instantiate`].
    pub fn force_bounds(
        &self,
        vars: Option<&[f64]>,
    ) -> Result<Option<(ForceMethod, f64, Option<f64>)>, PointError> {
        let Some(method) = self.assign_method() else {
            return Ok(None);
        };
        // Force slots never touch the grasp: an empty one is enough (and allocates nothing).
        let mut grasp = scratch_grasp();
        let mut bounds = ForceBounds::default();
        let mut result = Ok(());
        self.fields(|field| {
            if let (Field::Num(slot, p), Ok(())) = (field, &result) {
                if slot.is_force_bound() {
                    result = store(slot, p, vars, &mut grasp, &mut bounds);
                }
            }
        });
        result?;
        self.check_point_rules(vars.is_some(), Rule::on_forces, &grasp, &bounds)?;
        Ok(Some((method, bounds.grip, bounds.limit)))
    }

    /// Runs the program-checked rules selected by `which` (all, or with `all = false` only
    /// those that read no swept value).
    fn check_point_rules(
        &self,
        all: bool,
        which: impl Fn(Rule) -> bool,
        grasp: &Grasp,
        bounds: &ForceBounds,
    ) -> Result<(), PointError> {
        for rule in Rule::all(self) {
            if rule.at_point() == AtPoint::Program && which(rule) && (all || !is_swept(self, rule))
            {
                rule.check(grasp, bounds)
                    .map_err(|v| rule_error(rule, self, v))?;
            }
        }
        Ok(())
    }

    /// Per finger, its [`Ik`] built from the template's chain when no offset or tip of that
    /// chain is swept.
    fn constant_iks(&self, template: &Grasp) -> Vec<Option<Ik>> {
        let mut swept = vec![false; self.fingers.len()];
        self.fields(|field| {
            if let Field::Num(slot @ (Slot::Offset(..) | Slot::Tip(..)), p) = field {
                if let (false, Some(i)) = (p.is_constant(), slot.finger()) {
                    swept[i] = true;
                }
            }
        });
        template
            .fingers
            .iter()
            .zip(&swept)
            .map(|(f, &s)| if s { None } else { f.chain().and_then(Ik::new) })
            .collect()
    }

    /// Per finger, how it is tabled (see [`Table`] and `memo.rs`): an `at` reading exactly
    /// one numeric variable of at most [`MAX_VALUES`] values; its solve step too when no
    /// other input of it is swept (the object pose, the finger's chain, joint values, tip,
    /// tip radius and base, a branch variable).
    fn tables(&self, at_bindings: &[AtBinding]) -> Vec<Option<Table>> {
        let mut other_swept = vec![false; self.fingers.len()];
        let mut pose_swept = false;
        self.fields(|field| {
            if let Field::Num(slot, p) = field {
                if p.is_constant() {
                    return;
                }
                match slot {
                    Slot::ObjectPose(_) => pose_swept = true,
                    Slot::Offset(i, ..)
                    | Slot::Q(i, _)
                    | Slot::Tip(i, _)
                    | Slot::TipRadius(i)
                    | Slot::BaseAngle(i)
                    | Slot::Base(i, _)
                    | Slot::JointLimit(i, ..) => other_swept[i] = true,
                    _ => {}
                }
            }
        });
        for (swept, spec) in other_swept.iter_mut().zip(&self.fingers) {
            *swept |= spec.branch_var.is_some();
        }
        let mut tables = vec![None; self.fingers.len()];
        for b in at_bindings {
            if self
                .object
                .shape
                .as_ref()
                .is_some_and(|s| s.swept.is_some())
            {
                break; // the outline changes per point: nothing is tabled
            }
            let vars: Vec<usize> = (0..self.grid.vars.len())
                .filter(|&k| b.at.uses(k))
                .collect();
            let [var] = vars[..] else { continue };
            let values = &self.grid.vars[var].values;
            if values.is_strings() || values.len() > MAX_VALUES {
                continue;
            }
            if let Some(t) = tables.get_mut(b.finger) {
                *t = Some(Table {
                    var,
                    len: values.len(),
                    solve: !pose_swept && !other_swept[b.finger],
                });
            }
        }
        tables
    }

    /// Compiles the scenario for fast per-point instantiation: constants are resolved once
    /// into a template grasp, each swept value becomes a binding, and the rules that read a
    /// swept value are kept to be checked per point.
    pub fn compile(&self) -> PointProgram {
        let mut template = self.empty_grasp();
        let mut bounds = ForceBounds::default();
        // Constants were checked at validation; a scenario built by hand may still hold a
        // value that cannot be stored, and then every point reports it.
        let template_error = fill(self, None, &mut template, &mut bounds).err();
        let mut bindings = Vec::new();
        let mut force_bindings = Vec::new();
        let mut at_bindings = Vec::new();
        let swept_shape = self
            .object
            .shape
            .as_ref()
            .is_some_and(|s| s.swept.is_some());
        let mut modes = Vec::new();
        self.fields(|field| match field {
            Field::Num(Slot::At(finger), p) if !p.is_constant() || swept_shape => {
                at_bindings.push(AtBinding {
                    finger,
                    at: p.clone(),
                })
            }
            // Read by the hand solve at each point (`Ranges::at`).
            Field::Num(Slot::JointLimit(..), _) => {}
            Field::Num(slot, Param::Expr(e)) => {
                let b = Binding {
                    slot,
                    expr: (**e).clone(),
                };
                if slot.is_force_bound() {
                    force_bindings.push(b);
                } else {
                    bindings.push(b);
                }
            }
            Field::Mode {
                finger,
                mode: ModeSpec::Var(var),
            } => modes.push(ModeBinding { finger, var }),
            _ => {}
        });
        let (mut rules, mut force_rules) = (Vec::new(), Vec::new());
        for rule in Rule::all(self) {
            if rule.at_point() == AtPoint::Program && is_swept(self, rule) {
                if rule.on_forces() {
                    force_rules.push(rule);
                } else {
                    rules.push(rule);
                }
            }
        }
        let (template_error, template_status) = match template_error {
            Some(e) if is_status(&e) => (None, Some(e)),
            other => (other, None),
        };
        let iks = self.constant_iks(&template);
        let tables = self.tables(&at_bindings);
        PointProgram {
            needs: PlanNeeds::of(self),
            iks,
            tables,
            template,
            bounds,
            method: self.assign_method(),
            template_error,
            template_status,
            bindings,
            force_bindings,
            at_bindings,
            modes,
            rules,
            force_rules,
        }
    }
}

/// How a finger is tabled in a [`PlanMemo`]: its `at` reads only variable `var` (a numeric
/// variable of `len` ≤ [`MAX_VALUES`] values), and with `solve` its fixed-hand step depends
/// on nothing else that is swept.
#[derive(Clone, Copy, Debug)]
struct Table {
    var: usize,
    len: u64,
    solve: bool,
}

/// Which per-point planning and modal work a scenario can need, decided once at compile
/// time: a scenario with none of it (no `[object.shape]`, no fixed hand to solve or limit,
/// no `inertia`) takes the plain path of graspopt 0.1 plus the planning outputs, which are
/// then known at every point ([`known_outputs`] is all true).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanNeeds {
    /// `[object.shape]` is given: contacts `at` a location (status `corner`) and collision.
    pub shape: bool,
    /// Some finger's joint values are solved by inverse kinematics or checked against
    /// `limits` (the hand solve; statuses `unreachable`, `joint_limit`, `singular`).
    pub hands: bool,
    /// The object has an `inertia` (given or the shape's): the modal outputs may exist.
    pub modal: bool,
}

impl PlanNeeds {
    /// What `scenario` needs.
    pub fn of(scenario: &Scenario) -> Self {
        PlanNeeds {
            shape: scenario.object.shape.is_some(),
            hands: scenario
                .fingers
                .iter()
                .any(|f| f.solve.is_some() || f.limits.is_some()),
            modal: scenario.object.inertia.is_some(),
        }
    }

    /// Whether a planning status (`corner`, `unreachable`, `joint_limit`, `collision`, an
    /// inverse-kinematics `singular`) can occur at some point.
    pub fn planning(&self) -> bool {
        self.shape || self.hands
    }
}

/// A scenario compiled for fast per-point instantiation (see [`Scenario::compile`]).
#[derive(Clone, Debug)]
pub struct PointProgram {
    /// The planning and modal work the points need.
    pub needs: PlanNeeds,
    /// Per finger, its [`Ik`] when its chain is constant (built once, not per point).
    iks: Vec<Option<Ik>>,
    /// Per finger, how it is tabled in a [`PlanMemo`] (see [`Table`]).
    tables: Vec<Option<Table>>,
    template: Grasp,
    bounds: ForceBounds,
    method: Option<ForceMethod>,
    template_error: Option<PointError>,
    /// A planning status of the constants (a constant `at` on a corner): every point's.
    template_status: Option<PointError>,
    bindings: Vec<Binding>,
    force_bindings: Vec<Binding>,
    at_bindings: Vec<AtBinding>,
    modes: Vec<ModeBinding>,
    rules: Vec<Rule>,
    force_rules: Vec<Rule>,
}

impl PointProgram {
    /// A grasp to instantiate into (a copy of the template).
    pub fn grasp(&self) -> Grasp {
        self.template.clone()
    }

    /// Writes the swept values of a point into `out`, which must come from
    /// [`PointProgram::grasp`] (constants are not rewritten), and checks the rules they
    /// feed. Same result as [`Scenario::instantiate`], without allocating.
    pub fn instantiate(
        &self,
        scenario: &Scenario,
        vars: &[f64],
        out: &mut Grasp,
    ) -> Result<(), PointError> {
        self.instantiate_memo(scenario, vars, out, &mut PlanMemo::default())
    }

    /// Empty per-value tables for [`PointProgram::instantiate_memo`] (one per evaluator:
    /// this allocates, the points do not).
    pub fn memo(&self) -> PlanMemo {
        PlanMemo {
            fingers: self
                .tables
                .iter()
                .map(|t| t.map(|t| FingerTable::new(t.len, t.solve)))
                .collect(),
            ..PlanMemo::default()
        }
    }

    /// [`PointProgram::instantiate`] with the contacts `at` a location and their fixed
    /// hands looked up in (and filled into) `memo` from [`PointProgram::memo`]; the same
    /// result bit for bit (see `memo.rs`).
    pub fn instantiate_memo(
        &self,
        scenario: &Scenario,
        vars: &[f64],
        out: &mut Grasp,
        memo: &mut PlanMemo,
    ) -> Result<(), PointError> {
        if let Some(e) = self.template_error {
            return Err(e);
        }
        memo.shape_at(scenario, vars)?;
        let mut bounds = self.bounds;
        for b in &self.bindings {
            b.apply(vars, out, &mut bounds)?;
        }
        for m in &self.modes {
            if let Some(f) = out.fingers.get_mut(m.finger) {
                f.contact.mode = mode_of(scenario, m.var, vars);
            }
        }
        // Contacts placed `at` a swept location, after the slot writes (every contact is
        // placed, so that the points of all of them can be reported).
        let mut status = self.template_status;
        for b in &self.at_bindings {
            let s = match &b.at {
                Param::Const(v) => *v,
                Param::Expr(e) => e.eval(vars).map_err(|e| PointError {
                    field: Slot::At(b.finger).field(),
                    problem: PointProblem::Eval(e),
                })?,
            };
            let outline = match &memo.current {
                Some(o) => Some(&**o),
                None => scenario.object.shape.as_ref().map(|s| &*s.outline),
            };
            let s = at_s(scenario, b.finger, s, outline)?;
            let table = memo.fingers.get_mut(b.finger).and_then(Option::as_mut);
            let tabled = match (self.value_index(scenario, b.finger, vars), table, outline) {
                (Some(d), Some(t), Some(o)) => t.placed(d, || locate(o, s)),
                _ => None,
            };
            let placed = match tabled {
                Some(p) => write_placed(b.finger, Some(p), out),
                None => place_at(outline, b.finger, s, out),
            };
            match placed {
                Err(e) if is_status(&e) => status = status.or(Some(e)),
                other => other?,
            }
        }
        if status.is_none() && self.needs.hands {
            status = self.solve_hands_memo(scenario, vars, out, memo);
        }
        for &rule in &self.rules {
            rule.check(out, &bounds)
                .map_err(|v| rule_error(rule, scenario, v))?;
        }
        status.map_or(Ok(()), Err)
    }

    /// The index of the value finger `i`'s tabled variable has at `vars` (see `memo.rs`).
    #[inline]
    fn value_index(&self, scenario: &Scenario, i: usize, vars: &[f64]) -> Option<usize> {
        let t = self.tables.get(i).copied().flatten()?;
        index_of(&scenario.grid.vars.get(t.var)?.values, *vars.get(t.var)?)
    }

    /// [`solve_hands`] with each tabled finger's step looked up in `memo`.
    #[inline]
    fn solve_hands_memo(
        &self,
        scenario: &Scenario,
        vars: &[f64],
        grasp: &mut Grasp,
        memo: &mut PlanMemo,
    ) -> Option<PointError> {
        let pose = grasp.object.pose;
        let mut worst = None;
        for (i, (spec, finger)) in scenario.fingers.iter().zip(&mut grasp.fingers).enumerate() {
            let ik = self.iks.get(i).and_then(Option::as_ref);
            // A locator has no joints: no inverse kinematics, no limits.
            let Some(chain) = finger.chain() else {
                continue;
            };
            let branch = spec.branch_at(&scenario.grid, vars);
            let limits = match Ranges::at(spec, i, chain, vars) {
                Ok(l) => l,
                Err(e) => return Some(e),
            };
            // The table holds the two joint values of a two-joint finger's step.
            let two = chain.len() == 2;
            let table = memo
                .fingers
                .get_mut(i)
                .and_then(Option::as_mut)
                .filter(|_| two);
            let flag = match (self.value_index(scenario, i, vars), table) {
                (Some(d), Some(t)) => {
                    let mut computed = None;
                    let solved = t.solved(d, || {
                        let flag = solve_finger(branch, limits, ik, finger, &pose);
                        let q = finger.chain().map_or([0.0; 2], |c| {
                            let j = c.joints();
                            [j[0].q, j[1].q]
                        });
                        computed = Some(flag);
                        Solved { q, flag }
                    });
                    match (computed, solved) {
                        (Some(flag), _) => flag,
                        (None, Some(s)) => {
                            if let Some(chain) = finger.chain_mut() {
                                let joints = chain.joints_mut();
                                joints[0].q = s.q[0];
                                joints[1].q = s.q[1];
                            }
                            s.flag
                        }
                        (None, None) => solve_finger(branch, limits, ik, finger, &pose),
                    }
                }
                _ => solve_finger(branch, limits, ik, finger, &pose),
            };
            worst = worse(worst, i, flag);
        }
        worst
    }

    /// The force-assignment method and bounds at a point, as [`Scenario::force_bounds`].
    pub fn force_bounds(
        &self,
        scenario: &Scenario,
        vars: &[f64],
    ) -> Result<Option<(ForceMethod, f64, Option<f64>)>, PointError> {
        let Some(method) = self.method else {
            return Ok(None);
        };
        let mut bounds = self.bounds;
        if !self.force_bindings.is_empty() {
            let mut scratch = scratch_grasp();
            for b in &self.force_bindings {
                b.apply(vars, &mut scratch, &mut bounds)?;
            }
            for &rule in &self.force_rules {
                rule.check(&scratch, &bounds)
                    .map_err(|v| rule_error(rule, scenario, v))?;
            }
        }
        Ok(Some((method, bounds.grip, bounds.limit)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium::AssignMethod;

    const BASE: &str = r#"name = "t"
[object]
mass = "m"
[sweep]
m = { values = [1, -1] }
s = { values = [1, 0] }
k = { values = ["rolling", "sliding"] }
[forces]
assign = "min_max"
grip = 1
limit = "1 + m"
[[finger]]
name = "a"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [["s", 0], [0, 1]]
[finger.contact]
point = [0.02, 0]
normal = 0
radius = "0.01*s"
mode = "k"
friction = 0.5
"#;

    fn scenario() -> Scenario {
        Scenario::from_toml(BASE).unwrap()
    }

    #[test]
    fn the_program_equals_the_general_path_at_every_point() {
        let s = scenario();
        let program = s.compile();
        let mut fast = program.grasp();
        let mut slow = s.empty_grasp();
        let mut vars = vec![0.0; 3];
        for index in 0..s.len() {
            s.grid.point(index, &mut vars);
            let a = program.instantiate(&s, &vars, &mut fast);
            let b = s.instantiate(Some(&vars), &mut slow);
            assert_eq!(a.is_ok(), b.is_ok(), "point {index}");
            if a.is_ok() {
                assert_eq!(fast, slow, "point {index}");
            }
            assert_eq!(
                program.force_bounds(&s, &vars),
                s.force_bounds(Some(&vars)),
                "point {index}"
            );
        }
    }

    #[test]
    fn swept_rules_give_point_errors_naming_the_field() {
        let s = scenario();
        let program = s.compile();
        let mut g = program.grasp();
        // m = -1: the mass rule (limit 0 < grip too, but the grasp is checked first).
        let e = program
            .instantiate(&s, &[-1.0, 1.0, 0.0], &mut g)
            .unwrap_err();
        assert_eq!(e.field.to_string(), "object.mass");
        assert_eq!(e.problem, PointProblem::Rule("must be ≥ 0"));
        // s = 0: the radius 0 cannot be stored (before the stiffness rule is reached).
        let e = program
            .instantiate(&s, &[1.0, 0.0, 0.0], &mut g)
            .unwrap_err();
        assert_eq!(e.field.to_string(), "finger[0].contact.radius");
        let e = program.force_bounds(&s, &[-1.0, 1.0, 0.0]).unwrap_err();
        assert_eq!(e.to_string(), "forces.limit: must be ≥ grip");
        assert_eq!(
            program.force_bounds(&s, &[1.0, 1.0, 0.0]),
            Ok(Some((
                ForceMethod::Program(AssignMethod::MinMax),
                1.0,
                Some(2.0)
            )))
        );
        // The mode variable.
        program.instantiate(&s, &[1.0, 1.0, 1.0], &mut g).unwrap();
        assert_eq!(g.fingers[0].contact.mode, ContactMode::Sliding);
        program.instantiate(&s, &[1.0, 1.0, 0.0], &mut g).unwrap();
        assert_eq!(g.fingers[0].contact.mode, ContactMode::Rolling);
    }

    #[test]
    fn only_swept_rules_are_kept_per_point() {
        let s = scenario();
        let p = s.compile();
        assert_eq!(
            p.rules,
            vec![Rule::Mass, Rule::Weight, Rule::JointStiffness(0)]
        );
        assert_eq!(p.force_rules, vec![Rule::Limit]);
        assert_eq!(p.bindings.len(), 3, "mass, s11, radius");
        assert_eq!(p.force_bindings.len(), 1);
        let constant = Scenario::from_toml(
            &BASE
                .replace("\"0.01*s\"", "0.01")
                .replace("[\"s\", 0]", "[1, 0]")
                .replace("\"m\"", "1")
                .replace("\"1 + m\"", "2"),
        )
        .unwrap();
        let p = constant.compile();
        assert!(p.rules.is_empty() && p.force_rules.is_empty() && p.bindings.is_empty());
    }

    #[test]
    fn without_values_only_constants_are_written_and_checked() {
        let s = scenario();
        let mut g = s.empty_grasp();
        s.instantiate(None, &mut g).unwrap();
        assert_eq!(g.object.mass, 0.0, "swept: left at zero");
        assert_eq!(g.fingers[0].tip_radius, 0.005);
        assert_eq!(
            s.force_bounds(None),
            Ok(Some((
                ForceMethod::Program(AssignMethod::MinMax),
                1.0,
                None
            )))
        );
    }

    #[test]
    fn a_hand_built_scenario_with_a_bad_constant_fails_every_point() {
        let mut s = scenario();
        if let ContactGeometry::Given { curvature, .. } = &mut s.fingers[0].contact.geometry {
            *curvature = super::super::spec::CurvatureSpec::Radius(Param::ZERO);
        }
        let p = s.compile();
        let mut g = p.grasp();
        let e = p.instantiate(&s, &[1.0, 1.0, 0.0], &mut g).unwrap_err();
        assert_eq!(e.field.to_string(), "finger[0].contact.radius");
    }
}
