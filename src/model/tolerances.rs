//! Every tolerance of a check that decides a point's status, in one place: the table of
//! `docs/scenario.md#tolerances`. Each is relative (a fraction of the size of what it compares)
//! except [`TOUCH_TOL`], in metres and radians.
//!
//! The geometric tolerances of the mechanics layer stay beside their geometry, since that layer
//! lies above this one: where the outline has a sharp corner (`mechanics::shape::CORNER_TURN`,
//! `CORNER_S`) and the collision clearance (`mechanics::collision::TOLERANCE`). The solvers of
//! `forces` have their own internal tolerances; what they return is judged by these.

/// `singular`: a finger Jacobian is singular below this `σ_min/σ_max`.
pub const SINGULAR_RATIO: f64 = 1e-12;

/// `force_not_normal` and `outside_friction_cone`: the force checks, relative to `|f|`.
pub const FORCE_TOL: f64 = 1e-9;

/// `finger_unstable` of a two-joint finger: `U_αα` counts as zero (Eq. 28 fails) below this
/// fraction of the size of its terms.
pub const U_AA_TOL: f64 = 1e-12;

/// `finger_unstable` of a finger of n > 2 joints: the reduced Hessian counts as not positive
/// definite below this fraction of the size of its terms (as [`U_AA_TOL`] of the closed form).
pub const INTERNAL_TOL: f64 = 1e-12;

/// `not_in_equilibrium`: `max|G_k|` above this times `max(1, Σ|f_i| + m|g|)`.
pub const EQUILIBRIUM_TOL: f64 = 1e-9;

/// A fixed base's fingertip must touch its contact within this distance (m) and normal
/// angle (rad).
pub const TOUCH_TOL: f64 = 1e-9;

/// A stiffness matrix counts as symmetric when `|s_rc − s_cr|` is at most this times its
/// largest entry.
pub const SYMMETRY_TOL: f64 = 1e-12;

/// The stability rule's zero mode: an eigenvalue of `D·H·D` counts as zero within this
/// fraction of the largest one's size.
pub const ZERO_MODE: f64 = 1e-9;
