//! From a placed grasp to a verdict: per-finger stiffness, the sums of Eqs. (61)–(62), the
//! equilibrium residual, the symmetric eigen-decomposition and the stability rule.
//!
//! Eigenvalues come out ascending; each eigenvector is a unit vector over `[x, y, ζ]` whose
//! largest-magnitude component is positive. A grasp is `stable` when its status is `ok` and
//! `λ_min > 1e-9·max|λ|` (a zero mode, as for a disk, is not stable). The weighted matrix
//! `D·H·D` (D = diag of the user's units) ranks poses (Sec. 9.5). Units are SI: H in N/m,
//! N and N·m/rad. The per-point path reuses the buffers of [`Analysis`] and never allocates
//! once they have grown to the number of fingers.

use crate::contact::ContactFrame;
use crate::contact::ContactMode;
use crate::finger::{Chain, Kinematics};
use crate::geometry::Pose;
use crate::geometry::{Mat2, Mat3, Vec2, Vec3};
use crate::model::{BaseMiss, BasePlacement, Finger, Grasp, Stiffness};
use crate::status::Status;
use crate::stiffness::{finger_stiffness, gravity, FingerStiffness};

/// Relative zero-mode threshold of the stability rule.
pub const ZERO_MODE: f64 = 1e-9;

/// Eigenvalues (ascending) and unit eigenvectors (columns, sign rule applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eigen {
    /// λ₁ ≤ λ₂ ≤ λ₃.
    pub values: Vec3,
    /// Column k is the eigenvector of `values[k]`.
    pub vectors: Mat3,
}

impl Eigen {
    /// Eigenvector k.
    pub fn vector(&self, k: usize) -> Vec3 {
        self.vectors.column(k).into_owned()
    }
}

/// Flips `v` so that its largest-magnitude component (the first, on a tie) is positive.
#[inline]
pub fn sign_rule(v: Vec3) -> Vec3 {
    let mut k = 0;
    for i in 1..3 {
        if v[i].abs() > v[k].abs() {
            k = i;
        }
    }
    if v[k] < 0.0 {
        -v
    } else {
        v
    }
}

/// Cyclic Jacobi rotations on a symmetric 3×3 matrix: returns the diagonalised matrix and,
/// when `vectors` is given, accumulates the rotations into it (columns = eigenvectors).
/// Jacobi's method is accurate in the small eigenvalues too (relative to the matrix's
/// scale), which matters here: a rotational stiffness of 0.1 N·m/rad sits beside
/// translational ones of 10³ N/m.
#[inline]
fn jacobi(h: &Mat3, mut vectors: Option<&mut [[f64; 3]; 3]>) -> [f64; 3] {
    // Plain arrays: the index pattern is fixed, so no bounds checks survive.
    let mut a = [
        [h[(0, 0)], h[(0, 1)], h[(0, 2)]],
        [h[(1, 0)], h[(1, 1)], h[(1, 2)]],
        [h[(2, 0)], h[(2, 1)], h[(2, 2)]],
    ];
    const PAIRS: [(usize, usize, usize); 3] = [(0, 1, 2), (0, 2, 1), (1, 2, 0)];
    for sweep in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off == 0.0 || !off.is_finite() {
            break;
        }
        for (p, q, r) in PAIRS {
            let apq = a[p][q];
            if apq == 0.0 {
                continue;
            }
            let (app, aqq) = (a[p][p], a[q][q]);
            let g = 100.0 * apq.abs();
            // Past the first sweep an element below the rounding of both diagonal entries is zero.
            if sweep > 0 && app.abs() + g == app.abs() && aqq.abs() + g == aqq.abs() {
                a[p][q] = 0.0;
                a[q][p] = 0.0;
                continue;
            }
            let diff = aqq - app;
            let t = if diff.abs() + g == diff.abs() {
                apq / diff
            } else {
                let theta = 0.5 * diff / apq;
                let t = 1.0 / (theta.abs() + (theta * theta + 1.0).sqrt());
                if theta < 0.0 {
                    -t
                } else {
                    t
                }
            };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let tau = s / (1.0 + c);
            a[p][p] = app - t * apq;
            a[q][q] = aqq + t * apq;
            a[p][q] = 0.0;
            a[q][p] = 0.0;
            let (arp, arq) = (a[r][p], a[r][q]);
            let new_rp = arp - s * (arq + tau * arp);
            let new_rq = arq + s * (arp - tau * arq);
            a[r][p] = new_rp;
            a[p][r] = new_rp;
            a[r][q] = new_rq;
            a[q][r] = new_rq;
            if let Some(v) = vectors.as_deref_mut() {
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = vkp - s * (vkq + tau * vkp);
                    row[q] = vkq + s * (vkp - tau * vkq);
                }
            }
        }
    }
    [a[0][0], a[1][1], a[2][2]]
}

/// The symmetric eigen-decomposition of a 3×3 matrix, sorted ascending (Jacobi's method).
pub fn eigen_sym(h: &Mat3) -> Eigen {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let d = jacobi(h, Some(&mut v));
    // Sort three values with three compare-and-swaps.
    let mut idx = [0usize, 1, 2];
    if d[idx[1]] < d[idx[0]] {
        idx.swap(0, 1);
    }
    if d[idx[2]] < d[idx[1]] {
        idx.swap(1, 2);
    }
    if d[idx[1]] < d[idx[0]] {
        idx.swap(0, 1);
    }
    let mut values = Vec3::zeros();
    let mut vectors = Mat3::zeros();
    for (k, &i) in idx.iter().enumerate() {
        values[k] = d[i];
        // Products of plane rotations: the columns are orthonormal to rounding already.
        vectors.set_column(k, &sign_rule(Vec3::new(v[0][i], v[1][i], v[2][i])));
    }
    Eigen { values, vectors }
}

/// The smallest eigenvalue of a symmetric 3×3 matrix.
#[inline]
pub fn min_eigenvalue(h: &Mat3) -> f64 {
    let d = jacobi(h, None);
    d[0].min(d[1]).min(d[2])
}

/// The smallest eigenvalue of the symmetric matrix `D·H·D`, `D = diag(scale)`.
pub fn weighted_lambda_min(h: &Mat3, scale: &Vec3) -> f64 {
    let d = Mat3::from_diagonal(scale);
    min_eigenvalue(&(d * h * d))
}

/// The stability rule of SCENARIO.md.
pub fn is_stable(status: Status, values: &Vec3) -> bool {
    status == Status::Ok && values[0] > ZERO_MODE * values.amax()
}

/// A plain-words name of a displacement direction, e.g. "mainly y translation".
pub fn mode_name(v: &Vec3) -> String {
    const AXES: [&str; 3] = ["x translation", "y translation", "rotation"];
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    let (first, second) = (order[0], order[1]);
    let share = v[first] * v[first] / v.norm_squared();
    if share >= 1.0 - 1e-12 {
        format!("pure {}", AXES[first])
    } else if share >= 0.5 {
        format!("mainly {}", AXES[first])
    } else {
        format!("mixed {} and {}", AXES[first], AXES[second])
    }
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
    /// Per-finger results, in scenario order.
    pub fingers: Vec<FingerOutcome>,
    /// The last placement of each finger, reused while its geometry does not change.
    placements: Vec<Option<Placement>>,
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
            fingers: Vec::new(),
            placements: Vec::new(),
        }
    }
}

impl Analysis {
    /// An empty result with room for `fingers` fingers.
    pub fn with_capacity(fingers: usize) -> Self {
        Analysis {
            fingers: Vec::with_capacity(fingers),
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
        self.fingers.clear();
    }

    /// The smallest eigenvalue, if H is defined.
    pub fn lambda_min(&self) -> Option<f64> {
        self.eigen.map(|e| e.values[0])
    }
}

/// The equilibrium tolerance `1e-9·max(1, Σ|f_i| + m|g|)` of SCENARIO.md.
pub fn equilibrium_tolerance(grasp: &Grasp) -> f64 {
    let total: f64 =
        grasp.fingers.iter().map(|f| f.force.norm()).sum::<f64>() + grasp.object.weight().norm();
    1e-9 * total.max(1.0)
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
    for (i, finger) in grasp.fingers.iter().enumerate() {
        let contact = finger.contact_frame(&object);
        let Ok((_, kin)) = place_cached(&mut out.placements[i], finger, &contact) else {
            out.reset(Status::InvalidInput);
            return;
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
    fn sign_rule_makes_largest_positive() {
        assert_eq!(
            sign_rule(Vec3::new(0.1, -0.9, 0.2)),
            Vec3::new(-0.1, 0.9, -0.2)
        );
        assert_eq!(
            sign_rule(Vec3::new(0.0, 1.0, 0.0)),
            Vec3::new(0.0, 1.0, 0.0)
        );
    }

    #[test]
    fn eigen_sorted_and_unit() {
        let h = Mat3::new(2.0, 0.5, 0.0, 0.5, -1.0, 0.3, 0.0, 0.3, 4.0);
        let e = eigen_sym(&h);
        assert!(e.values[0] <= e.values[1] && e.values[1] <= e.values[2]);
        for k in 0..3 {
            let v = e.vector(k);
            assert!((v.norm() - 1.0).abs() < 1e-14);
            assert!(((h * v) - e.values[k] * v).amax() < 1e-12);
        }
    }

    #[test]
    fn jacobi_matches_nalgebra_and_keeps_small_eigenvalues_accurate() {
        let mut seed: u64 = 12345;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let mut h = Mat3::zeros();
            for i in 0..3 {
                for j in i..3 {
                    let v = rnd() * 10f64.powf(3.0 * rnd());
                    h[(i, j)] = v;
                    h[(j, i)] = v;
                }
            }
            let e = eigen_sym(&h);
            let n = nalgebra::SymmetricEigen::new(h);
            let mut nv = [n.eigenvalues[0], n.eigenvalues[1], n.eigenvalues[2]];
            nv.sort_by(f64::total_cmp);
            let scale = h.amax();
            for k in 0..3 {
                assert!(
                    (e.values[k] - nv[k]).abs() <= 1e-13 * scale,
                    "{} vs {}",
                    e.values[k],
                    nv[k]
                );
                let v = e.vector(k);
                assert!(((h * v) - e.values[k] * v).amax() <= 1e-13 * scale);
            }
            assert!((e.vectors.transpose() * e.vectors - Mat3::identity()).amax() < 1e-13);
            assert_eq!(min_eigenvalue(&h), e.values[0]);
        }
        // Example 1, sliding: the rotational eigenvalue is 1e-4 of the largest.
        let h = Mat3::new(
            806.8107180969449,
            0.0,
            0.9717924315634434,
            0.0,
            -431.03448275862,
            0.0,
            0.9717924315634434,
            0.0,
            -0.10310344827586282,
        );
        let e = eigen_sym(&h);
        // Reference from 40-digit arithmetic; Jacobi keeps it to a few units in the last place.
        assert!(
            (e.values[1] - -0.104_273_807_656_365_74).abs() < 1e-16,
            "{}",
            e.values[1]
        );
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

    #[test]
    fn mode_names() {
        assert_eq!(mode_name(&Vec3::new(0.0, 1.0, 0.0)), "pure y translation");
        assert_eq!(
            mode_name(&Vec3::new(0.9999, 0.0, 0.0012)),
            "mainly x translation"
        );
        assert_eq!(mode_name(&Vec3::new(0.6, 0.0, 0.8)), "mainly rotation");
        assert_eq!(
            mode_name(&Vec3::new(0.6, 0.56, 0.57)),
            "mixed x translation and rotation"
        );
    }
}
