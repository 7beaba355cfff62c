//! The status of one grid point: `ok` or the first check it failed.
//!
//! A physical outcome is data, not an error: an unstable, infeasible or singular grasp is
//! reported with its status, and one bad point never aborts a sweep. The order of the
//! variants is the precedence of `docs/scenario.md#statuses` (the first failed check, over all
//! fingers, wins); `invalid_input` and `solver_failed` are this implementation's additions; the
//! planning statuses `corner`, `unreachable`, `joint_limit` and `collision` follow
//! `invalid_input` (`docs/scenario.md#planning`).

use serde::Serialize;

/// Outcome of the checks of one grasp. The declaration order is the precedence (the derived
/// `Ord`: a point takes the first status whose check fails, `Ok` last) and [`Status::ALL`]
/// lists it; nowhere else states it. New statuses may be added in later versions.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// A swept value broke a rule of the scenario format at this point (a non-finite
    /// expression, a stiffness that is not positive definite, a fixed base that misses its
    /// contact, …). Rules that fail everywhere are scenario errors instead.
    InvalidInput,
    /// A contact placed `at` a sharp corner of the outline: it has no normal.
    Corner,
    /// A fixed hand's fingertip-circle centre is out of its chain's reach.
    Unreachable,
    /// A joint value, given or solved, is outside its `limits`.
    JointLimit,
    /// A finger's chain or tip circle enters the object, or two tip circles overlap.
    Collision,
    /// Force assignment found no forces that satisfy the constraints.
    Infeasible,
    /// The force-assignment solver failed numerically.
    SolverFailed,
    /// A finger Jacobian is not invertible (σ_min/σ_max < 1e-12), or an n-joint finger that
    /// passes its other checks has a KKT matrix singular to working precision.
    Singular,
    /// κo + κf ≤ 0 at a contact.
    InvalidCurvature,
    /// A sliding finger fails Eq. (28): U_αα ≤ 0.
    FingerUnstable,
    /// A sliding contact force has a tangential part (U_α ≠ 0).
    ForceNotNormal,
    /// A rolling contact force is outside its friction cone (or pulls).
    OutsideFrictionCone,
    /// The wrench G of Eq. (61) is not zero.
    NotInEquilibrium,
    /// Every check passed.
    Ok,
}

impl Status {
    /// All statuses, in precedence order.
    pub const ALL: [Status; 14] = [
        Status::InvalidInput,
        Status::Corner,
        Status::Unreachable,
        Status::JointLimit,
        Status::Collision,
        Status::Infeasible,
        Status::SolverFailed,
        Status::Singular,
        Status::InvalidCurvature,
        Status::FingerUnstable,
        Status::ForceNotNormal,
        Status::OutsideFrictionCone,
        Status::NotInEquilibrium,
        Status::Ok,
    ];

    /// The name written to CSV and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::InvalidInput => "invalid_input",
            Status::Corner => "corner",
            Status::Unreachable => "unreachable",
            Status::JointLimit => "joint_limit",
            Status::Collision => "collision",
            Status::Infeasible => "infeasible",
            Status::SolverFailed => "solver_failed",
            Status::Singular => "singular",
            Status::InvalidCurvature => "invalid_curvature",
            Status::FingerUnstable => "finger_unstable",
            Status::ForceNotNormal => "force_not_normal",
            Status::OutsideFrictionCone => "outside_friction_cone",
            Status::NotInEquilibrium => "not_in_equilibrium",
            Status::Ok => "ok",
        }
    }

    /// Position in [`Status::ALL`].
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The more severe of two statuses (the one that comes first in the order).
    #[inline]
    pub fn worst(self, other: Status) -> Status {
        self.min(other)
    }

    /// Whether a point of this status (`has_h`: with a stiffness matrix) has an equilibrium
    /// wrench G and its residual to report: not where no grasp is built (`invalid_input`,
    /// `corner`, `unreachable`, `singular`, `solver_failed`, and `infeasible` without H), where
    /// G would read as a zero, an equilibrium (SCENARIO.md, "Where no grasp is built"). The one
    /// rule of the JSON, the text and the table (through the analysis' `residual_computed`).
    pub fn has_equilibrium(self, has_h: bool) -> bool {
        match self {
            Status::InvalidInput
            | Status::Corner
            | Status::Unreachable
            | Status::Singular
            | Status::SolverFailed => false,
            Status::Infeasible => has_h,
            _ => true,
        }
    }

    /// Whether H and the values derived from it mean anything at this status (they do at
    /// `joint_limit` and `collision`: the grasp exists, it is just not allowed).
    pub fn has_stiffness(self) -> bool {
        !matches!(
            self,
            Status::InvalidInput
                | Status::Corner
                | Status::Unreachable
                | Status::Infeasible
                | Status::SolverFailed
                | Status::Singular
                | Status::InvalidCurvature
                | Status::ForceNotNormal
        )
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
