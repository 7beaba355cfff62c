//! From a placed grasp to a verdict: per-finger stiffness, the sums of Eqs. (61)–(62), the
//! equilibrium residual, the eigen-decomposition of H and the stability rule.
//!
//! The decomposition is [`super::eigen`]'s (re-exported here): eigenvalues ascending, each
//! eigenvector a unit vector over `[x, y, ζ]` whose largest-magnitude component is positive.
//! A grasp is `stable` when its status is `ok` and `λ_min > 1e-9·max|λ|` (a zero mode, as for
//! a disk, is not stable). The weighted matrix `D·H·D` (D = diag of the user's units) ranks
//! poses (Sec. 9.5). Units are SI: H in N/m, N and N·m/rad. The per-point path reuses the
//! buffers of [`Analysis`] and never allocates once they have grown to the number of fingers.
//! Naming the modes in words is a presentation concern ([`super::report::mode_name`]).

use crate::contact::{ContactFrame, ContactMode};
pub use crate::eigen::{eigen_sym, min_eigenvalue, sign_rule, Eigen};
use crate::finger::{Chain, Kinematics};
use crate::geometry::{Mat2, Mat3, Pose, Vec2, Vec3};
use crate::model::{BaseMiss, BasePlacement, Finger, Grasp, Stiffness};
use crate::status::Status;
use crate::stiffness::{finger_stiffness, gravity, FingerStiffness};
use crate::stiffness_n::{
    finger_stiffness_n_into, ContactN, FingerInput, FingerStiffnessN, ScratchN,
};

/// Relative zero-mode threshold of the stability rule.
pub const ZERO_MODE: f64 = 1e-9;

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerOutcome {
    /// The analytic stiffness and its checks.
    pub stiffness: FingerStiffness,
    /// The contact force on the finger, Σb.
    pub force: Vec2,
    /// The joint stiffness S that was used (given, or by design from Eqs. 35/49).
    pub joint_stiffness: Mat2,
    /// The contact mode.
    pub mode: ContactMode,
}

/// The planning outputs of one finger at a point (`docs/scenario.md#csv-columns`), set by the
/// point evaluator (module `point`); `None` where the value does not exist there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPlan {
    /// The joint values used (given or solved), rad or m; `None` where a fixed hand's
    /// inverse kinematics was not solved.
    pub q: Option<[f64; 2]>,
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

/// The outputs of a finger with n > 2 joints beside its [`FingerOutcome`] (whose `tau` and
/// `q_c` hold only the first two entries there).
#[derive(Clone, Debug, Default)]
pub struct FingerOutcomeN {
    /// The joint values used (n entries, rad or m); set by the point evaluator with the
    /// planning outputs, empty where those are not reported.
    pub q: Vec<f64>,
    /// The general route's result ([`finger_stiffness_n_into`]): n-entry `tau`, `q_c`,
    /// `q_rest`, internal stability; `None` where the finger was not analysed.
    pub stiffness: Option<FingerStiffnessN>,
    /// The last result's buffers while `stiffness` is `None`, reused by the next point.
    spare: Option<FingerStiffnessN>,
}

/// Compares the outputs (`q`, `stiffness`), not the spare buffers.
impl PartialEq for FingerOutcomeN {
    fn eq(&self, other: &Self) -> bool {
        self.q == other.q && self.stiffness == other.stiffness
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
    /// Per-finger results, in scenario order.
    pub fingers: Vec<FingerOutcome>,
    /// Per-finger planning outputs, in scenario order (every finger, also where nothing is
    /// built); empty where the analysis did not come from the point evaluator.
    pub plan: Vec<FingerPlan>,
    /// Per finger, what only fingers of n > 2 joints have (`None` for two-joint fingers);
    /// empty when the grasp has no such finger.
    pub fingers_n: Vec<Option<FingerOutcomeN>>,
    /// Why the status is `invalid_input`, where the analysis or the final check of the
    /// outputs decided it (`None` otherwise, and for a rule of the scenario broken at this
    /// point, which the point evaluator keeps).
    pub invalid: Option<Invalid>,
    /// The last placement of each finger, reused while its geometry does not change.
    placements: Vec<Option<Placement>>,
    /// Buffers of the general route (fingers of n > 2 joints).
    scratch_n: ScratchN,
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
    /// Finger `finger` (of n > 2 joints) cannot be set up for the general route (its
    /// fingertip curvature 1/tip_radius is not positive and finite).
    FingerInput {
        /// The finger (0-based).
        finger: usize,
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
            Invalid::FingerInput { finger } => write!(
                f,
                "finger[{finger}].tip_radius: the curvature 1/tip_radius is not positive and \
                 finite"
            ),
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
/// name (as in the JSON report) and its finger. `a.plan` is included where it is filled.
/// Allocation-free.
pub fn first_non_finite(a: &Analysis) -> Option<(&'static str, Option<usize>)> {
    if a.status == Status::InvalidInput {
        return None;
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let opt = |v: Option<f64>| v.is_none_or(f64::is_finite);
    // The top-level values; G and the residual exist where the analysis ran.
    let analysed = !a.fingers.is_empty();
    let checks: [(&'static str, bool); 9] = [
        ("G", !analysed || finite(a.g.as_slice())),
        ("residual", !analysed || a.residual.is_finite()),
        ("H", a.h.is_none_or(|h| finite(h.as_slice()))),
        (
            "eigenvalues",
            a.eigen
                .is_none_or(|e| finite(e.values.as_slice()) && finite(e.vectors.as_slice())),
        ),
        ("weighted_lambda_min", opt(a.weighted_lambda_min)),
        ("modal_lambda_min", opt(a.modal_lambda_min)),
        ("natural_freq_min", opt(a.natural_freq_min)),
        ("force_objective", opt(a.force_objective)),
        ("force_gap", opt(a.force_gap)),
    ];
    if let Some((what, _)) = checks.iter().find(|(_, ok)| !ok) {
        return Some((what, None));
    }
    for (i, fo) in a.fingers.iter().enumerate() {
        let st = &fo.stiffness;
        let checks: [(&'static str, bool); 6] = [
            ("force", finite(fo.force.as_slice())),
            ("tau", finite(st.tau.as_slice())),
            ("q_c", finite(st.q_c.as_slice())),
            ("G", finite(st.g.as_slice())),
            ("H", st.h.is_none_or(|h| finite(h.as_slice()))),
            ("u_alpha_alpha", opt(st.u_alpha_alpha)),
        ];
        if let Some((what, _)) = checks.iter().find(|(_, ok)| !ok) {
            return Some((what, Some(i)));
        }
    }
    for (i, n) in a.fingers_n.iter().enumerate() {
        let Some(n) = n else { continue };
        if !finite(&n.q) {
            return Some(("q", Some(i)));
        }
        if let Some(st) = &n.stiffness {
            let checks: [(&'static str, bool); 3] = [
                ("tau", finite(&st.tau)),
                ("q_c", finite(&st.q_c)),
                ("q_rest", finite(&st.q_rest)),
            ];
            if let Some((what, _)) = checks.iter().find(|(_, ok)| !ok) {
                return Some((what, Some(i)));
            }
        }
    }
    for (i, p) in a.plan.iter().enumerate() {
        let checks: [(&'static str, bool); 4] = [
            ("q", p.q.is_none_or(|q| finite(&q))),
            ("base", p.base.is_none_or(|b| finite(&b))),
            ("contact.point", finite(p.point.as_slice())),
            ("contact", opt(p.normal) && opt(p.kappa_o)),
        ];
        if let Some((what, _)) = checks.iter().find(|(_, ok)| !ok) {
            return Some((what, Some(i)));
        }
    }
    None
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

/// A finger's placement and what it was computed from.
#[derive(Clone, Debug, PartialEq)]
struct Placement {
    chain: Chain,
    base: BasePlacement,
    p_kf: Vec2,
    theta: f64,
    result: Result<(Pose, Kinematics), BaseMiss>,
}

impl Placement {
    fn matches(&self, finger: &Finger, contact: &ContactFrame) -> bool {
        self.chain == finger.chain
            && self.base == finger.base
            && self.p_kf == contact.p_kf()
            && self.theta == contact.theta
    }
}

impl Analysis {
    /// The base pose of finger `i` placed at `contact` (as `Finger::place` does),
    /// from the placement the analysis made of that finger when the inputs are the same (no
    /// second forward-kinematics pass), else computed and cached.
    pub(crate) fn placed_base(
        &mut self,
        i: usize,
        finger: &Finger,
        contact: &ContactFrame,
    ) -> Option<Pose> {
        self.placed(i, finger, contact).ok().map(|(base, _)| base)
    }

    /// Finger `i` placed at `contact` (base pose and kinematics, as `Finger::place`), from
    /// the same placement cache as [`Analysis::placed_base`].
    pub(crate) fn placed(
        &mut self,
        i: usize,
        finger: &Finger,
        contact: &ContactFrame,
    ) -> Result<(Pose, Kinematics), BaseMiss> {
        if self.placements.len() <= i {
            self.placements.resize(i + 1, None);
        }
        place_cached(&mut self.placements[i], finger, contact)
    }
}

/// Places a finger, reusing the cached placement when the inputs are the same.
fn place_cached(
    cache: &mut Option<Placement>,
    finger: &Finger,
    contact: &ContactFrame,
) -> Result<(Pose, Kinematics), BaseMiss> {
    match cache {
        Some(p) if p.matches(finger, contact) => p.result,
        _ => {
            let result = finger.place(contact);
            *cache = Some(Placement {
                chain: finger.chain,
                base: finger.base,
                p_kf: contact.p_kf(),
                theta: contact.theta,
                result,
            });
            result
        }
    }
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
            fingers: Vec::new(),
            plan: Vec::new(),
            fingers_n: Vec::new(),
            invalid: None,
            placements: Vec::new(),
            scratch_n: ScratchN::default(),
        }
    }
}

impl Analysis {
    /// An empty result with room for `fingers` fingers.
    pub fn with_capacity(fingers: usize) -> Self {
        Analysis {
            fingers: Vec::with_capacity(fingers),
            plan: Vec::with_capacity(fingers),
            placements: Vec::with_capacity(fingers),
            ..Analysis::default()
        }
    }

    /// Resets to an empty result with status `status` (buffers are kept).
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
        self.fingers.clear();
        for f in self.fingers_n.iter_mut().flatten() {
            if let Some(s) = f.stiffness.take() {
                f.spare = Some(s);
            }
        }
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
    1e-9 * total.max(1.0)
}

/// The general route ([`finger_stiffness_n_into`]) for a finger with n > 2 joints placed at
/// `contact`, into `out`; `false` when a fixed base misses its contact (`invalid_input`).
fn finger_n(
    finger: &Finger,
    fj: &crate::model::FingerJoints,
    object: &Pose,
    contact: &ContactFrame,
    scratch: &mut ScratchN,
    out: &mut FingerStiffnessN,
) -> bool {
    let Ok(base) = fj.base_pose(finger, contact) else {
        return false;
    };
    let input = FingerInput::new(
        &fj.chain,
        base,
        &fj.q,
        &fj.stiffness,
        finger.force,
        ContactN {
            pose: Pose::oriented(finger.contact.point, finger.contact.normal),
            kappa_o: finger.contact.kappa_o,
            kappa_f: 1.0 / finger.tip_radius,
            mode: finger.contact.mode,
            friction: finger.contact.friction,
        },
        *object,
    );
    match input {
        Ok(input) => {
            finger_stiffness_n_into(&input, scratch, out);
            true
        }
        Err(_) => false,
    }
}

/// Finger `i` of n > 2 joints through the general route: its [`FingerOutcome`] pushed (with
/// the first two entries of `tau`, `q_c` and S) and its n-joint result in
/// [`Analysis::fingers_n`]; returns its status, G_i and H_i, or `None` at `invalid_input`.
/// Kept out of line so that the two-joint loop of [`analyze_into`] stays as it was.
#[inline(never)]
fn push_finger_n(
    out: &mut Analysis,
    i: usize,
    finger: &Finger,
    fj: &crate::model::FingerJoints,
    object: &Pose,
    contact: &ContactFrame,
) -> Option<(Status, Vec3, Option<Mat3>)> {
    let slot = out.fingers_n[i].get_or_insert_with(FingerOutcomeN::default);
    let mut fs = slot
        .stiffness
        .take()
        .or_else(|| slot.spare.take())
        .unwrap_or_else(FingerStiffnessN::empty);
    if !finger_n(finger, fj, object, contact, &mut out.scratch_n, &mut fs) {
        return None;
    }
    let two = |v: &[f64]| Vec2::new(v[0], v[1]);
    let s = &fj.stiffness;
    out.fingers.push(FingerOutcome {
        stiffness: FingerStiffness {
            status: fs.status,
            tau: two(&fs.tau),
            q_c: two(&fs.q_c),
            g: fs.g,
            h: fs.h,
            u_alpha: fs.u_alpha,
            u_alpha_alpha: fs.u_alpha_alpha,
        },
        force: finger.force,
        joint_stiffness: Mat2::new(s[(0, 0)], s[(0, 1)], s[(1, 0)], s[(1, 1)]),
        mode: finger.contact.mode,
    });
    let result = (fs.status, fs.g, fs.h);
    if let Some(slot) = out.fingers_n[i].as_mut() {
        slot.stiffness = Some(fs);
    }
    Some(result)
}

/// Analyses a grasp whose forces are set, writing into `out` (whose status may already
/// carry a force-assignment outcome such as `infeasible`, which is kept).
pub fn analyze_into(grasp: &Grasp, scale: &Vec3, out: &mut Analysis) {
    let object = grasp.object.pose;
    let mut status = out.status;
    out.fingers.clear();
    let mut g = Vec3::zeros();
    let mut h = Some(Mat3::zeros());
    out.placements.resize(grasp.fingers.len(), None);
    if !grasp.joints_n.is_empty() {
        out.fingers_n.resize(grasp.fingers.len(), None);
    }
    for (i, finger) in grasp.fingers.iter().enumerate() {
        let contact = finger.contact_frame(&object);
        if let Some(fj) = grasp.finger_joints(i) {
            let Some((fs_status, fs_g, fs_h)) =
                push_finger_n(out, i, finger, fj, &object, &contact)
            else {
                out.reset(Status::InvalidInput);
                out.invalid = Some(match fj.base_pose(finger, &contact) {
                    Err(miss) => Invalid::BaseMiss { finger: i, miss },
                    Ok(_) => Invalid::FingerInput { finger: i },
                });
                return;
            };
            status = status.worst(fs_status);
            g += fs_g;
            h = match (h, fs_h) {
                (Some(a), Some(b)) => Some(a + b),
                _ => None,
            };
            continue;
        }
        let (_, kin) = match place_cached(&mut out.placements[i], finger, &contact) {
            Ok(placed) => placed,
            Err(miss) => {
                out.reset(Status::InvalidInput);
                out.invalid = Some(Invalid::BaseMiss { finger: i, miss });
                return;
            }
        };
        let mut state = finger.state(contact, kin, Mat2::identity(), finger.force);
        let joint = match finger.stiffness {
            Stiffness::Joint(s) => s,
            Stiffness::AtContact(sp) => match crate::design::joint_stiffness_for(&state, sp) {
                Some(s) => s,
                None => {
                    out.reset(Status::Singular);
                    return;
                }
            },
        };
        state.stiffness = joint;
        let fs = finger_stiffness(&state, &object);
        status = status.worst(fs.status);
        g += fs.g;
        h = match (h, fs.h) {
            (Some(a), Some(b)) => Some(a + b),
            _ => None,
        };
        out.fingers.push(FingerOutcome {
            stiffness: fs,
            force: finger.force,
            joint_stiffness: joint,
            mode: finger.contact.mode,
        });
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
