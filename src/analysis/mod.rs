//! From a placed grasp to a verdict: per-finger stiffness, the sums of Eqs. (61)–(62), the
//! equilibrium residual, the eigen-decomposition of H and the stability rule.
//!
//! The decomposition is [`crate::math::eigen`]'s (re-exported here): eigenvalues ascending, each
//! eigenvector a unit vector over `[x, y, ζ]` whose largest-magnitude component is positive.
//! A grasp is `stable` when its status is `ok` and `λ_min > 1e-9·max|λ|` (a zero mode, as for
//! a disk, is not stable). The weighted matrix `D·H·D` (D = diag of the user's units) ranks
//! poses (Sec. 9.5). Units are SI: H in N/m, N and N·m/rad. Every finger, whatever its number
//! of joints, goes through the one entry point [`finger_stiffness`] and has one
//! [`FingerOutcome`] with its n joint torques, pre-compressions and joint stiffness.
//!
//! The per-point path reuses the buffers of [`Analysis`] and never allocates once they have
//! grown to the number of fingers (and their joint counts): the per-finger results and
//! planning outputs are kept in place from point to point, so they are read through
//! [`Analysis::fingers`] and [`Analysis::plan`]. Naming the modes in words is a presentation
//! concern (`present::report::mode_name`).

pub mod detail;
pub mod modal;

pub use crate::math::eigen::{eigen_sym, min_eigenvalue, sign_rule, Eigen};
use crate::math::geometry::{bits_differ, Mat2, Mat3, Pose, Vec2, Vec3};
use crate::mechanics::chain::Kinematics;
use crate::mechanics::contact::{ContactFrame, ContactMode};
use crate::model::status::Status;
use crate::model::{BaseMiss, Body, Finger, Grasp, Stiffness};
use crate::stiffness::design::joint_stiffness_for;
use crate::stiffness::{
    finger_stiffness, gravity, FingerInput, FingerInputError, FingerState, FingerStiffness, Scratch,
};
use nalgebra::DMatrix;

pub use crate::model::tolerances::ZERO_MODE;

/// The smallest eigenvalue of the symmetric matrix `D·H·D`, `D = diag(scale)`.
pub fn weighted_lambda_min(h: &Mat3, scale: &Vec3) -> f64 {
    let d = Mat3::from_diagonal(scale);
    min_eigenvalue(&(d * h * d))
}

/// The stability rule of `docs/scenario.md#statuses`.
pub fn is_stable(status: Status, values: &Vec3) -> bool {
    status == Status::Ok && values[0] > ZERO_MODE * values.amax()
}

/// The result for one finger, as reported.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerOutcome {
    /// The stiffness and its checks, with the n entries of τ, q_c and q̄.
    pub stiffness: FingerStiffness,
    /// The contact force on the finger, Σb.
    pub force: Vec2,
    /// The joint stiffness S that was used (n×n: given, or by design from Eqs. 35/49).
    pub joint_stiffness: DMatrix<f64>,
    /// The contact mode.
    pub mode: ContactMode,
}

impl Default for FingerOutcome {
    /// Nothing computed yet (a buffer to fill).
    fn default() -> Self {
        FingerOutcome {
            stiffness: FingerStiffness::default(),
            force: Vec2::zeros(),
            joint_stiffness: DMatrix::zeros(0, 0),
            mode: ContactMode::Sliding,
        }
    }
}

/// The planning outputs of one finger at a point (`docs/scenario.md#csv-columns`), set by the
/// point evaluator (module `point`); `None` where the value does not exist there.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FingerPlan {
    /// The joint values used (given or solved), n entries; empty where a fixed hand's inverse
    /// kinematics was not solved (see [`FingerPlan::q`]).
    q: Vec<f64>,
    /// `[x, y, angle]` of the finger base used, Σb (m, rad): for a `joints` chain the frame
    /// before joint 1's offset; `None` where it cannot be placed.
    pub base: Option<[f64; 3]>,
    /// The contact point, Σb (m).
    pub point: Vec2,
    /// The angle of the outward object normal, Σb, wrapped into (−π, π]; `None` at a corner.
    pub normal: Option<f64>,
    /// The object curvature κo there (1/m); `None` at a corner.
    pub kappa_o: Option<f64>,
}

impl FingerPlan {
    /// The joint values used (n entries, rad or m); `None` where a fixed hand's inverse
    /// kinematics was not solved.
    pub fn q(&self) -> Option<&[f64]> {
        (!self.q.is_empty()).then_some(&self.q[..])
    }

    /// Sets the joint values (`None`: not known at this point), reusing the buffer.
    pub fn set_q(&mut self, q: Option<impl Iterator<Item = f64>>) {
        self.q.clear();
        if let Some(q) = q {
            self.q.extend(q);
        }
    }
}

/// Entries that keep their buffers from point to point: the first `len` are the current ones.
#[derive(Clone, Debug)]
struct Reused<T> {
    items: Vec<T>,
    len: usize,
}

impl<T: Default> Reused<T> {
    fn with_capacity(n: usize) -> Self {
        Reused {
            items: Vec::with_capacity(n),
            len: 0,
        }
    }

    fn as_slice(&self) -> &[T] {
        &self.items[..self.len]
    }

    fn clear(&mut self) {
        self.len = 0;
    }

    /// The next entry (its buffers as the last point left them), now current.
    fn push(&mut self) -> &mut T {
        if self.items.len() == self.len {
            self.items.push(T::default());
        }
        self.len += 1;
        &mut self.items[self.len - 1]
    }
}

impl<T: Default> Default for Reused<T> {
    fn default() -> Self {
        Reused::with_capacity(0)
    }
}

/// Compares the current entries only.
impl<T: Default + PartialEq> PartialEq for Reused<T> {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

/// Everything computed for one grasp.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// `ok` or the first failed check.
    pub status: Status,
    /// The wrench G of Eq. (61) (zero in equilibrium).
    pub g: Vec3,
    /// The stiffness H of Eq. (62), where it means something.
    pub h: Option<Mat3>,
    /// Eigen-decomposition of H.
    pub eigen: Option<Eigen>,
    /// Smallest eigenvalue of D·H·D.
    pub weighted_lambda_min: Option<f64>,
    /// `max |G_k|`.
    pub residual: f64,
    /// The stability verdict.
    pub stable: bool,
    /// The optimal value of the force assignment, when forces were assigned.
    pub force_objective: Option<f64>,
    /// With `assign = "max_stability"`: a certified upper bound on the objective minus
    /// [`Analysis::force_objective`] (the objective's units), where one is certified.
    pub force_gap: Option<f64>,
    /// With `assign = "max_stability"`: whether the forces attain the global or a local
    /// optimum of the objective; set by the point evaluator.
    pub force_optimum: Option<ForceOptimum>,
    /// The smallest μ of `H v = μ M v` (1/s², module `modal`), where H exists and the
    /// object has a mass matrix (mass > 0 and an inertia); set by the point evaluator.
    pub modal_lambda_min: Option<f64>,
    /// `√μ₁/(2π)` (Hz) where `μ₁ > 1e-9·max|μ|`, with [`Analysis::modal_lambda_min`].
    pub natural_freq_min: Option<f64>,
    /// Per-finger results, in scenario order ([`Analysis::fingers`]).
    fingers: Reused<FingerOutcome>,
    /// Per-finger planning outputs, in scenario order ([`Analysis::plan`]).
    plan: Reused<FingerPlan>,
    /// Why the status is `invalid_input`, where the analysis or the final check of the
    /// outputs decided it (`None` otherwise, and for a rule of the scenario broken at this
    /// point, which the point evaluator keeps).
    pub invalid: Option<Invalid>,
    /// The robust measure of the point (only with `[select] robust`, computed by the point
    /// evaluator).
    pub robust: Option<RobustOutcome>,
    /// The last placement of each finger, reused while its geometry does not change.
    placements: Vec<Placement>,
    /// Buffers of the stiffness routes.
    scratch: Scratch,
}

/// Why the analysis, or the final check of a point's outputs, gave the point status
/// `invalid_input` (a rule of the scenario broken by a swept value is the scenario layer's
/// `PointError`, kept by the point evaluator).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Invalid {
    /// Finger `finger`'s fixed base does not put its fingertip on its contact.
    BaseMiss {
        /// The finger (0-based).
        finger: usize,
        /// How far off it is.
        miss: BaseMiss,
    },
    /// Finger `finger` cannot be set up for the stiffness routes (its fingertip curvature
    /// 1/tip_radius is not positive and finite, its joint stiffness does not fit its chain).
    /// A validated scenario never gets here.
    FingerInput {
        /// The finger (0-based).
        finger: usize,
        /// Why.
        error: FingerInputError,
    },
    /// A computed output is not finite (an overflow of the model's products at this point):
    /// which one (`"H"`, `"G"`, `"tau"`, …), and the finger it belongs to.
    NonFinite {
        /// The output's name, as in the JSON report.
        what: &'static str,
        /// The finger (0-based), for a finger's output.
        finger: Option<usize>,
    },
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Invalid::BaseMiss { finger, miss } => write!(
                f,
                "finger[{finger}].base: the fingertip misses its contact by {:.3e} m (normal \
                 off by {:.3e} rad); allowed 1e-9",
                miss.distance, miss.angle
            ),
            Invalid::FingerInput { finger, error } => {
                let field = match error {
                    FingerInputError::TipCurvature { .. } => "tip_radius",
                    _ => "stiffness",
                };
                write!(f, "finger[{finger}].{field}: {error}")
            }
            Invalid::NonFinite {
                what,
                finger: Some(i),
            } => write!(
                f,
                "finger[{i}] {what} is not finite at this point (a product of the model's \
                 values overflows)"
            ),
            Invalid::NonFinite { what, finger: None } => write!(
                f,
                "{what} is not finite at this point (a product of the model's values overflows)"
            ),
        }
    }
}

/// The first output of `a` that is not finite, where its status says it has outputs: its
/// name (as in the JSON report) and its finger. [`Analysis::plan`] is included where it is
/// filled. Allocation-free; where every output is finite (the common case) one branch-free
/// pass over them decides it.
pub fn first_non_finite(a: &Analysis) -> Option<(&'static str, Option<usize>)> {
    first_non_finite_of(a, Outputs::All)
}

/// [`first_non_finite`] of the outputs that completing a point adds to an analysis whose
/// other outputs are finite (the modal outputs where `modal`, and [`Analysis::plan`]): the
/// same answer as [`first_non_finite`] there, without a second pass over the rest.
pub fn first_non_finite_added(a: &Analysis, modal: bool) -> Option<(&'static str, Option<usize>)> {
    first_non_finite_of(a, Outputs::Added { modal })
}

/// The outputs a search for a non-finite value looks at.
#[derive(Clone, Copy)]
enum Outputs {
    /// All of them.
    All,
    /// The planning outputs, and the modal ones where `modal`.
    Added { modal: bool },
}

fn first_non_finite_of(a: &Analysis, scope: Outputs) -> Option<(&'static str, Option<usize>)> {
    if a.status == Status::InvalidInput {
        return None;
    }
    // The exponent field of a finite double is not all ones: adding its lowest bit to it
    // carries into the sign bit only for ±∞ and NaN. Integer OR and add: no dependency on a
    // floating-point latency, and no branch.
    const EXPONENT: u64 = 0x7FF0_0000_0000_0000;
    const LOWEST: u64 = 0x0010_0000_0000_0000;
    let mut poison = 0u64;
    visit_outputs(a, scope, |_, _, v| {
        poison |= v.iter().fold(0, |acc, x| {
            acc | (x.to_bits() & EXPONENT).wrapping_add(LOWEST)
        });
        true
    });
    if poison >> 63 == 0 {
        return None;
    }
    let mut found = None;
    visit_outputs(a, scope, |what, finger, v| {
        let finite = v.iter().all(|x| x.is_finite());
        if !finite {
            found = Some((what, finger));
        }
        finite
    });
    found
}

/// Every output of `a` in `scope` in the order [`first_non_finite`] names them, as (name,
/// finger, values), until `visit` returns `false`: the top-level values (G and the residual
/// where the analysis ran), then each finger's analysis values, each finger's q̄, then each
/// finger's planning outputs.
///
/// One call of `visit` per output, written out rather than drawn from arrays of (name, values):
/// inlined into [`first_non_finite_of`], the first pass (which ignores the names) then keeps
/// no names and no slices on the stack. It runs at every point of a sweep.
#[inline(always)]
fn visit_outputs(
    a: &Analysis,
    scope: Outputs,
    mut visit: impl FnMut(&'static str, Option<usize>, &[f64]) -> bool,
) {
    let one = std::slice::from_ref;
    let empty: &[f64] = &[];
    #[inline(always)]
    fn modal(
        a: &Analysis,
        visit: &mut impl FnMut(&'static str, Option<usize>, &[f64]) -> bool,
    ) -> bool {
        visit("modal_lambda_min", None, a.modal_lambda_min.as_slice())
            && visit("natural_freq_min", None, a.natural_freq_min.as_slice())
    }
    let complete = match scope {
        Outputs::Added { modal: false } => true,
        Outputs::Added { modal: true } => modal(a, &mut visit),
        Outputs::All => {
            let analysed = !a.fingers().is_empty();
            let (values, vectors) = a.eigen.as_ref().map_or((empty, empty), |e| {
                (e.values.as_slice(), e.vectors.as_slice())
            });
            let top = visit("G", None, if analysed { a.g.as_slice() } else { empty })
                && visit(
                    "residual",
                    None,
                    if analysed { one(&a.residual) } else { empty },
                )
                && visit("H", None, a.h.as_ref().map_or(empty, |h| h.as_slice()))
                && visit("eigenvalues", None, values)
                && visit("eigenvalues", None, vectors)
                && visit(
                    "weighted_lambda_min",
                    None,
                    a.weighted_lambda_min.as_slice(),
                )
                && modal(a, &mut visit)
                && visit("force_objective", None, a.force_objective.as_slice())
                && visit("force_gap", None, a.force_gap.as_slice());
            top && a.fingers().iter().enumerate().all(|(i, fo)| {
                let st = &fo.stiffness;
                let i = Some(i);
                visit("force", i, fo.force.as_slice())
                    && visit("tau", i, &st.tau)
                    && visit("q_c", i, &st.q_c)
                    && visit("G", i, st.g.as_slice())
                    && visit("H", i, st.h.as_ref().map_or(empty, |h| h.as_slice()))
                    && visit("u_alpha_alpha", i, st.u_alpha_alpha.as_slice())
            }) && a
                .fingers()
                .iter()
                .enumerate()
                .all(|(i, fo)| visit("q_rest", Some(i), &fo.stiffness.q_rest))
        }
    };
    if !complete {
        return;
    }
    for (i, p) in a.plan().iter().enumerate() {
        let i = Some(i);
        let complete = visit("q", i, p.q().unwrap_or(empty))
            && visit("base", i, p.base.as_ref().map_or(empty, |b| &b[..]))
            && visit("contact.point", i, p.point.as_slice())
            && visit("contact", i, p.normal.as_slice())
            && visit("contact", i, p.kappa_o.as_slice());
        if !complete {
            return;
        }
    }
}

/// What kind of optimum the forces of `assign = "max_stability"` attain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ForceOptimum {
    /// All contacts roll: H is affine in the forces, the objective concave, and the forces
    /// are optimal to the certified [`Analysis::force_gap`].
    Global,
    /// A contact slides: H is not affine, and the forces are the end of a local ascent.
    Local,
}

impl ForceOptimum {
    /// `"global"` or `"local"`, as `analyze` says it.
    pub fn as_str(self) -> &'static str {
        match self {
            ForceOptimum::Global => "global",
            ForceOptimum::Local => "local",
        }
    }
}

/// A finger's placement and what it was computed from (`body` is `None` until the first
/// placement; `frame` is [`ContactFrame::placement_key`] of the contact).
#[derive(Clone, Debug, Default, PartialEq)]
struct Placement {
    body: Option<Body>,
    frame: [f64; 6],
    result: Option<BaseMiss>,
    kin: Kinematics,
}

impl Placement {
    /// Whether the placement was made from `finger` at `contact`: the same body and the
    /// same contact values bit for bit (the identity of a cache key, branch-free: it runs
    /// twice per finger at every point of a sweep).
    #[inline]
    fn matches(&self, finger: &Finger, contact: &ContactFrame) -> bool {
        bits_differ(&self.frame, &contact.placement_key()) == 0
            && self
                .body
                .as_ref()
                .is_some_and(|b| b.same_bits(&finger.body))
    }
}

impl Analysis {
    /// The base pose of finger `i` placed at `contact` (as [`Finger::base_pose`] does),
    /// from the placement the analysis made of that finger when the inputs are the same (no
    /// second forward-kinematics pass), else computed and cached.
    pub(crate) fn placed_base(
        &mut self,
        i: usize,
        finger: &Finger,
        contact: &ContactFrame,
    ) -> Option<Pose> {
        self.placed(i, finger, contact).ok().map(|kin| kin.base)
    }

    /// Finger `i` placed at `contact` (base pose and kinematics, as
    /// [`Finger::place_into`]), from the same placement cache as [`Analysis::placed_base`].
    pub(crate) fn placed(
        &mut self,
        i: usize,
        finger: &Finger,
        contact: &ContactFrame,
    ) -> Result<&Kinematics, BaseMiss> {
        if self.placements.len() <= i {
            self.placements.resize_with(i + 1, Placement::default);
        }
        place_cached(&mut self.placements[i], finger, contact)
    }

    /// Finger `i`'s placement as the last analysis made it, where `finger` at `contact` is
    /// what it was made from (`None` otherwise): its kinematics, or how its fixed base misses.
    pub(crate) fn placement(
        &self,
        i: usize,
        finger: &Finger,
        contact: &ContactFrame,
    ) -> Option<Result<&Kinematics, BaseMiss>> {
        let p = self
            .placements
            .get(i)
            .filter(|p| p.matches(finger, contact))?;
        Some(match p.result {
            Some(miss) => Err(miss),
            None => Ok(&p.kin),
        })
    }

    /// The per-finger results of the last analysis, in scenario order (empty where the
    /// analysis did not run, e.g. at `invalid_input` or where no forces were found).
    pub fn fingers(&self) -> &[FingerOutcome] {
        self.fingers.as_slice()
    }

    /// The per-finger planning outputs of the last point, in scenario order (every finger,
    /// also where nothing is built); empty where the analysis did not come from the point
    /// evaluator, and at `invalid_input`.
    pub fn plan(&self) -> &[FingerPlan] {
        self.plan.as_slice()
    }

    /// Empties [`Analysis::plan`] (its buffers are kept).
    pub(crate) fn clear_plan(&mut self) {
        self.plan.clear();
    }

    /// The next entry of [`Analysis::plan`], to fill.
    pub(crate) fn push_plan(&mut self) -> &mut FingerPlan {
        self.plan.push()
    }
}

/// Places a finger, reusing the cached placement when the inputs are the same.
fn place_cached<'c>(
    cache: &'c mut Placement,
    finger: &Finger,
    contact: &ContactFrame,
) -> Result<&'c Kinematics, BaseMiss> {
    if !cache.matches(finger, contact) {
        cache.result = finger.place_into(contact, &mut cache.kin).err();
        match &mut cache.body {
            Some(body) => body.clone_from(&finger.body),
            none => *none = Some(finger.body.clone()),
        }
        cache.frame = contact.placement_key();
    }
    match cache.result {
        Some(miss) => Err(miss),
        None => Ok(&cache.kin),
    }
}

/// The robust measure of one point (`[select] robust`, computed by the robust module and the
/// point evaluator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustOutcome {
    /// `robust_objective`: the measure of the o_j (−∞ where it takes a point that is not `ok`).
    pub objective: f64,
    /// `robust_ok_fraction`: the fraction of the samples + 1 points that are `ok` and stable.
    pub ok_fraction: f64,
    /// Number of points that are `ok` and stable.
    pub ok_stable: usize,
    /// The perturbation of the smallest o_j (the first on a tie).
    pub worst: usize,
    /// Its status.
    pub worst_status: Status,
}

impl Default for Analysis {
    fn default() -> Self {
        Analysis {
            status: Status::Ok,
            g: Vec3::zeros(),
            h: None,
            eigen: None,
            weighted_lambda_min: None,
            residual: f64::NAN,
            stable: false,
            force_objective: None,
            force_gap: None,
            force_optimum: None,
            modal_lambda_min: None,
            natural_freq_min: None,
            fingers: Reused::default(),
            plan: Reused::default(),
            invalid: None,
            robust: None,
            placements: Vec::new(),
            scratch: Scratch::default(),
        }
    }
}

impl Analysis {
    /// An empty result with room for `fingers` fingers.
    pub fn with_capacity(fingers: usize) -> Self {
        Analysis {
            fingers: Reused::with_capacity(fingers),
            plan: Reused::with_capacity(fingers),
            placements: Vec::with_capacity(fingers),
            ..Analysis::default()
        }
    }

    /// Resets to an empty result with status `status` (buffers are kept; the planning
    /// outputs are left to the point evaluator).
    pub fn reset(&mut self, status: Status) {
        self.status = status;
        self.g = Vec3::zeros();
        self.h = None;
        self.eigen = None;
        self.weighted_lambda_min = None;
        self.residual = f64::NAN;
        self.stable = false;
        self.force_objective = None;
        self.force_gap = None;
        self.force_optimum = None;
        self.modal_lambda_min = None;
        self.natural_freq_min = None;
        self.invalid = None;
        self.robust = None;
        self.fingers.clear();
    }

    /// The equilibrium residual max|G_k| where an equilibrium was computed
    /// ([`Status::has_equilibrium`]), `None` elsewhere: where no grasp is built, and at a built
    /// grasp whose forces were never assigned (a collision point where no forces exist, its
    /// residual not finite), whose G of zero forces would read as an equilibrium. What the
    /// JSON, the text and the table report as `residual` (G with it).
    pub fn residual_computed(&self) -> Option<f64> {
        (self.status.has_equilibrium(self.h.is_some()) && self.residual.is_finite())
            .then_some(self.residual)
    }

    /// The smallest eigenvalue, if H is defined.
    pub fn lambda_min(&self) -> Option<f64> {
        self.eigen.map(|e| e.values[0])
    }
}

/// The equilibrium tolerance `1e-9·max(1, Σ|f_i| + m|g|)` of `docs/scenario.md#tolerances`.
pub fn equilibrium_tolerance(grasp: &Grasp) -> f64 {
    let total: f64 =
        grasp.fingers.iter().map(|f| f.force.norm()).sum::<f64>() + grasp.object.weight().norm();
    crate::model::tolerances::EQUILIBRIUM_TOL * total.max(1.0)
}

/// Why a finger could not be analysed (before its own checks): `invalid_input` for the
/// reason, or a `singular` Jacobian of stiffness by design.
enum Unanalysed {
    Invalid(Invalid),
    Singular,
}

/// Finger `i` of `grasp` placed (through the placement cache) and through
/// [`finger_stiffness`] into `out`.
fn analyze_finger(
    placement: &mut Placement,
    scratch: &mut Scratch,
    i: usize,
    finger: &Finger,
    object: Pose,
    out: &mut FingerOutcome,
) -> Result<(), Unanalysed> {
    let contact = finger.contact_frame(&object);
    let kin = place_cached(placement, finger, &contact)
        .map_err(|miss| Unanalysed::Invalid(Invalid::BaseMiss { finger: i, miss }))?;
    let s = &mut out.joint_stiffness;
    match &finger.stiffness {
        Stiffness::Joint(given) => {
            if s.shape() == given.shape() {
                s.as_mut_slice().copy_from_slice(given.as_slice());
            } else {
                s.clone_from(given);
            }
        }
        // A locator's virtual prismatic joints are its springs: S = diag(s_n, s_t).
        Stiffness::AtContact(sp) if finger.is_locator() => {
            if s.shape() != (2, 2) {
                *s = DMatrix::zeros(2, 2);
            }
            s.fill(0.0);
            s[(0, 0)] = sp[0];
            s[(1, 1)] = sp[1];
        }
        Stiffness::AtContact(sp) => {
            let design = FingerState::new(finger, contact, kin, Mat2::identity(), finger.force)
                .ok_or(Unanalysed::Invalid(Invalid::FingerInput {
                    finger: i,
                    error: FingerInputError::Design {
                        joints: finger.joint_count(),
                    },
                }))?;
            let joint = joint_stiffness_for(&design, *sp).ok_or(Unanalysed::Singular)?;
            if s.shape() != (2, 2) {
                *s = DMatrix::zeros(2, 2);
            }
            s.as_mut_slice().copy_from_slice(joint.as_slice());
        }
    }
    let input = FingerInput::with_contact(finger, kin, &out.joint_stiffness, object, contact)
        .map_err(|error| Unanalysed::Invalid(Invalid::FingerInput { finger: i, error }))?;
    finger_stiffness(&input, scratch, &mut out.stiffness);
    out.force = finger.force;
    out.mode = finger.contact.mode;
    Ok(())
}

/// Analyses a grasp whose forces are set, writing into `out` (whose status may already
/// carry a force-assignment outcome such as `infeasible`, which is kept).
pub fn analyze_into(grasp: &Grasp, scale: &Vec3, out: &mut Analysis) {
    let object = grasp.object.pose;
    let mut status = out.status;
    out.fingers.clear();
    let mut g = Vec3::zeros();
    let mut h = Some(Mat3::zeros());
    if out.placements.len() < grasp.fingers.len() {
        out.placements
            .resize_with(grasp.fingers.len(), Placement::default);
    }
    for (i, finger) in grasp.fingers.iter().enumerate() {
        let fo = out.fingers.push();
        match analyze_finger(
            &mut out.placements[i],
            &mut out.scratch,
            i,
            finger,
            object,
            fo,
        ) {
            Ok(()) => {}
            Err(Unanalysed::Invalid(invalid)) => {
                out.reset(Status::InvalidInput);
                out.invalid = Some(invalid);
                return;
            }
            Err(Unanalysed::Singular) => {
                out.reset(Status::Singular);
                return;
            }
        }
        let fs = &out.fingers.as_slice()[i].stiffness;
        status = status.worst(fs.status);
        g += fs.g;
        h = match (h, fs.h) {
            (Some(a), Some(b)) => Some(a + b),
            _ => None,
        };
    }
    let (gg, hg) = gravity(&object, grasp.object.com_b(), grasp.object.weight());
    g += gg;
    let residual = g.amax();
    if residual > equilibrium_tolerance(grasp) {
        status = status.worst(Status::NotInEquilibrium);
    }
    out.g = g;
    out.residual = residual;
    out.status = status;
    out.h = if status.has_stiffness() {
        h.map(|h| h + hg)
    } else {
        None
    };
    out.eigen = out.h.as_ref().map(eigen_sym);
    out.weighted_lambda_min = match (&out.h, &out.eigen) {
        (Some(_), Some(e)) if *scale == Vec3::repeat(1.0) => Some(e.values[0]),
        (Some(h), _) => Some(weighted_lambda_min(h, scale)),
        _ => None,
    };
    out.stable = out.eigen.is_some_and(|e| is_stable(status, &e.values));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::geometry::Angle;
    use crate::mechanics::chain::{Chain, JointType};
    use crate::model::{BasePlacement, Body, Contact, ContactBounds};

    fn finger(q: [f64; 2], base: BasePlacement) -> Finger {
        Finger {
            body: Body::Chain {
                chain: Chain::shorthand(&[0.03, 0.03], &q, &[JointType::Revolute; 2]).unwrap(),
                base,
            },
            tip_radius: 0.005,
            stiffness: Stiffness::Joint(DMatrix::identity(2, 2)),
            force: Vec2::new(1.0, 0.0),
            contact: Contact {
                point: Vec2::new(0.02, 0.0),
                normal: Angle::ZERO,
                kappa_o: 0.0,
                mode: ContactMode::Rolling,
                friction: None,
                bounds: ContactBounds::default(),
            },
        }
    }

    #[test]
    fn the_placement_cache_answers_as_a_fresh_placement_whatever_changes() {
        let derived = |a| BasePlacement::Derived {
            angle: Angle::new(a),
        };
        let f = finger([0.7, 1.5], derived(0.0));
        let c = f.contact_frame(&Pose::IDENTITY);
        let fixed = BasePlacement::Fixed(f.base_pose(&c).unwrap());
        let mut moved = c;
        moved.p.y += 1e-3;
        let mut tip = c;
        tip.kappa_f = 150.0;
        // The same fingertip centre and angle, another normal: a locator's frames follow it.
        let mut normal = c;
        normal.n = Vec2::new(0.6, 0.8);
        let mut curved = c;
        curved.kappa_o = 40.0;
        let locator = Finger {
            body: Body::Locator,
            ..finger([0.0, 0.0], derived(0.0))
        };
        let cases = [
            (f.clone(), c),
            (f.clone(), c),
            (finger([0.7, 1.5 + 1e-12], derived(0.0)), c),
            (finger([0.7, 1.5], derived(0.1)), c),
            (finger([0.7, 1.5], fixed), c),
            (finger([0.7, 1.5], fixed), moved),
            (finger([0.7, 1.5], fixed), c),
            (f.clone(), tip),
            (f.clone(), curved),
            (locator.clone(), c),
            (locator, normal),
            (f, c),
        ];
        let mut a = Analysis::default();
        for (k, (finger, contact)) in cases.iter().enumerate() {
            let fresh = finger.place(contact);
            let cached = a.placed(0, finger, contact).cloned();
            assert_eq!(cached, fresh, "case {k}");
            assert_eq!(
                a.placement(0, finger, contact).map(|p| p.cloned()),
                Some(fresh)
            );
        }
    }

    #[test]
    fn zero_mode_is_not_stable() {
        assert!(!is_stable(Status::Ok, &Vec3::new(1e-12, 1.0, 2.0)));
        assert!(is_stable(Status::Ok, &Vec3::new(1e-6, 1.0, 2.0)));
        assert!(!is_stable(
            Status::NotInEquilibrium,
            &Vec3::new(1.0, 1.0, 2.0)
        ));
    }
}
