//! Planning a grid point: the fixed hands' joint values by inverse kinematics and their joint
//! `limits`, contacts placed `at` the object's outline (by `s`, or by piece or edge), and the
//! outputs a planned finger knows before its grasp is analysed. Σb, metres and radians; the
//! tables of `memo.rs` keep each result per value of the variable it depends on.

use super::errors::{FieldPath, PointError, PointProblem};
use super::memo::Placed;
use super::slots::{has_finite_square, Field, ForceBounds, Slot, TOO_LARGE};
use super::spec::{ContactGeometry, FingerSpec, Param, Scenario};
use crate::math::geometry::{Angle, Pose};
use crate::mechanics::chain::Chain;
use crate::mechanics::contact::ContactMode;
use crate::mechanics::ik::{check_joint, check_range, Branch, Ik, IkOutcome};
use crate::mechanics::shape::{Location, Outline, PieceRefError};
use crate::model::status::Status;
use crate::model::{BasePlacement, Finger, Grasp};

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
pub(super) fn bound(p: &Param, i: usize, vars: &[f64]) -> Result<f64, PointError> {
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
pub(super) fn range_at(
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
pub(super) struct Ranges<'a> {
    rows: &'a [[Param; 2]],
    i: usize,
    vars: &'a [f64],
}

impl<'a> Ranges<'a> {
    /// Finger `i`'s ranges at `vars` (joint kinds those of `chain`), every range's rule
    /// checked; `None` without limits. Allocation-free.
    #[inline]
    pub(super) fn at(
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

/// The joint-limit rule on a chain's values (given or solved), in place: every joint's value
/// is rewritten to the one to report, a revolute value inside its range 2kπ away shifted
/// there, a value outside its range wrapped into (−π, π] (a prismatic value as it is)
/// (SCENARIO.md: "a revolute value counts as inside when any value 2kπ away is; the reported
/// value is then that one"), whether or not another joint is outside; where one is, the status
/// is `joint_limit`. The ranges were checked by [`Ranges::at`]. Allocation-free.
#[inline]
pub(super) fn apply_limits(
    ranges: Ranges<'_>,
    chain: &mut Chain,
) -> Option<(Status, &'static str)> {
    let n = ranges.rows.len().min(chain.len());
    let mut violated = false;
    for j in 0..n {
        let revolute = chain.is_revolute(j);
        let q = chain.joints()[j].q;
        let checked = match ranges.range(j, revolute) {
            Ok([lo, hi]) => check_joint(lo, hi, revolute, q),
            // Checked by `Ranges::at`, so not reached: the value is left as it is.
            Err(_) => Ok(q),
        };
        chain.joints_mut()[j].q = match checked {
            Ok(v) => v,
            Err(v) => {
                violated = true;
                v
            }
        };
    }
    violated.then_some((Status::JointLimit, "limits"))
}

/// The worse of `worst` and finger `i`'s planning status `flag` (on a tie the earlier finger).
#[inline]
pub(super) fn worse(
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
pub(super) fn solve_finger(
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
/// (`crate::mechanics::shape`). At a sharp corner only the point is written and the point's status is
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
pub(super) fn locate(outline: &Outline, s: f64) -> Placed {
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
pub(super) fn write_placed(
    i: usize,
    placed: Option<Placed>,
    grasp: &mut Grasp,
) -> Result<(), PointError> {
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
pub(super) fn is_status(e: &PointError) -> bool {
    matches!(e.problem, PointProblem::Status(_))
}

/// Stores the value of `p` (constant, or evaluated at `vars`) in `slot`; a swept value
/// without `vars` is skipped.
#[inline]
pub(super) fn store(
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
pub(super) fn mode_of(scenario: &Scenario, k: usize, vars: &[f64]) -> ContactMode {
    match (scenario.grid.vars.get(k), vars.get(k)) {
        (Some(var), Some(&v)) => var.values.mode(v as u64).unwrap_or(ContactMode::Sliding),
        _ => ContactMode::Sliding,
    }
}
