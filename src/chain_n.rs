//! Serial finger chains of any number n ≥ 2 of joints: forward kinematics of the
//! fingertip-circle centre Σkf and of the contact point, and the 2×n Jacobian.
//!
//! A chain is `^bA_last(q) = A_i0 · O_1 M_1(q_1) · … · O_n M_n(q_n)` and
//! `p_kf = ^bA_last · tip` (Eqs. 5–7 with n factors), where `O_j` is joint j's fixed offset
//! pose (the general `joints` form of SCENARIO.md) and `M_j = A_rot(q_j)` for a revolute or
//! `A_trans(q_j u1)` for a prismatic joint. The shorthand `links = [l_1, …, l_n]` is
//! `O_1 = I`, `O_{j+1} = A_trans([l_j, 0])`, `tip = [l_n, 0]`.
//!
//! [`ChainN::last_frame`] is generic over the scalar type ([`num_dual::DualNum`]), so the
//! same code is evaluated in `f64` and in hyper-dual numbers by [`super::stiffness_n`]. The
//! joint values passed to it are the deviations `d = q − q0` from the initial values, so that
//! a dual number seeded at `d_j = 0` differentiates with respect to joint j. The `f64`
//! [`ChainN::forward`] keeps every joint frame and gives the Jacobian of a point fixed to the
//! last link by the classical columns (revolute `Ω (p − o_j)`, prismatic the joint axis).
//!
//! Everything is in the base frame Σb; lengths in m, angles in rad.

use crate::finger::{condition_ratio, Chain, JointType};
use crate::geometry::{perp, Angle, Mat2, Pose, Vec2};
use nalgebra::Matrix2xX;
use num_dual::DualNum;
use thiserror::Error;

/// Why a chain could not be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ChainNError {
    /// Fewer than two joints.
    #[error("a finger needs at least 2 joints, got {count}")]
    TooFewJoints {
        /// The number of joints given.
        count: usize,
    },
    /// The shorthand's `links` and `types` differ in length.
    #[error("`links` has {links} entries but `types` has {types}")]
    LengthMismatch {
        /// Entries of `links`.
        links: usize,
        /// Entries of `types`.
        types: usize,
    },
}

/// One joint of an n-joint chain: its kind and the pose of its frame before it moves, in the
/// previous joint's moved frame (the first in the finger base frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointN {
    /// Revolute or prismatic.
    pub kind: JointType,
    /// Pose of the joint frame before its motion, in the previous moved frame.
    pub offset: Pose,
}

/// A finger chain of n ≥ 2 joints with its fingertip-circle centre (geometry only; the joint
/// values are passed to each evaluation).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainN {
    joints: Vec<JointN>,
    tip: Vec2,
}

/// A planar frame with a generic scalar: origin `p`, and `c = cos θ`, `s = sin θ` of its
/// orientation (in Σb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameT<T> {
    /// Origin.
    pub p: [T; 2],
    /// cos θ.
    pub c: T,
    /// sin θ.
    pub s: T,
}

impl<T: DualNum<f64> + Copy> FrameT<T> {
    /// A constant frame.
    #[inline]
    pub fn constant(pose: &Pose) -> Self {
        let x = pose.x_axis();
        FrameT {
            p: [T::from(pose.p.x), T::from(pose.p.y)],
            c: T::from(x.x),
            s: T::from(x.y),
        }
    }

    /// Maps a constant point given in this frame to the parent frame.
    #[inline]
    pub fn apply(&self, v: Vec2) -> [T; 2] {
        [
            self.p[0] + self.c * v.x - self.s * v.y,
            self.p[1] + self.s * v.x + self.c * v.y,
        ]
    }

    /// `self · o` for a constant pose `o`.
    #[inline]
    pub fn then_const(&self, o: &Pose) -> Self {
        let a = o.x_axis();
        FrameT {
            p: self.apply(o.p),
            c: self.c * a.x - self.s * a.y,
            s: self.s * a.x + self.c * a.y,
        }
    }

    /// `self · A_rot(t)`.
    #[inline]
    pub fn then_rot(&self, t: T) -> Self {
        let (st, ct) = t.sin_cos();
        FrameT {
            p: self.p,
            c: self.c * ct - self.s * st,
            s: self.s * ct + self.c * st,
        }
    }

    /// `self · A_trans([t, 0])`.
    #[inline]
    pub fn then_slide(&self, t: T) -> Self {
        FrameT {
            p: [self.p[0] + self.c * t, self.p[1] + self.s * t],
            c: self.c,
            s: self.s,
        }
    }
}

/// The chain evaluated in `f64` at some joint values, placed at a base pose (all in Σb).
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicsN {
    /// Joint kinds, base first.
    pub kinds: Vec<JointType>,
    /// Frame of joint j before its own motion: its origin is the rotation centre of a
    /// revolute joint, its x axis the direction of a prismatic one.
    pub frames: Vec<Pose>,
    /// The last joint's moved frame (the frame the fingertip is fixed in).
    pub last: Pose,
    /// Centre of the fingertip circle, Σkf.
    pub p_kf: Vec2,
}

impl ChainN {
    /// A chain from its joints (base first) and the tip-circle centre in the last joint's
    /// moved frame.
    pub fn new(joints: Vec<JointN>, tip: Vec2) -> Result<ChainN, ChainNError> {
        if joints.len() < 2 {
            return Err(ChainNError::TooFewJoints {
                count: joints.len(),
            });
        }
        Ok(ChainN { joints, tip })
    }

    /// The `links`/`types` shorthand of SCENARIO.md (`links[j]` places joint j+2, the last
    /// one the tip-circle centre).
    pub fn shorthand(links: &[f64], kinds: &[JointType]) -> Result<ChainN, ChainNError> {
        if links.len() != kinds.len() {
            return Err(ChainNError::LengthMismatch {
                links: links.len(),
                types: kinds.len(),
            });
        }
        let joints = kinds
            .iter()
            .enumerate()
            .map(|(j, &kind)| JointN {
                kind,
                offset: if j == 0 {
                    Pose::IDENTITY
                } else {
                    Pose::trans(Vec2::new(links[j - 1], 0.0))
                },
            })
            .collect();
        ChainN::new(joints, Vec2::new(links.last().copied().unwrap_or(0.0), 0.0))
    }

    /// The two-joint chain of [`super::finger`] and its initial joint values.
    pub fn from_chain(chain: &Chain) -> (ChainN, [f64; 2]) {
        let joints = chain
            .joints
            .iter()
            .map(|j| JointN {
                kind: j.kind,
                offset: j.offset,
            })
            .collect();
        (
            ChainN {
                joints,
                tip: chain.tip,
            },
            chain.q(),
        )
    }

    /// The number of joints n.
    #[inline]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false: a chain has at least two joints.
    #[inline]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The joints, base first.
    #[inline]
    pub fn joints(&self) -> &[JointN] {
        &self.joints
    }

    /// The tip-circle centre in the last joint's moved frame.
    #[inline]
    pub fn tip(&self) -> Vec2 {
        self.tip
    }

    /// The joints, to fill in place (the scenario layer writes offsets per point; the count
    /// stays fixed).
    #[inline]
    pub fn joints_mut(&mut self) -> &mut [JointN] {
        &mut self.joints
    }

    /// The tip-circle centre, to fill in place.
    #[inline]
    pub fn tip_mut(&mut self) -> &mut Vec2 {
        &mut self.tip
    }

    /// Whether joint j is revolute (the entries of `c_q` in Eq. 15: the orientation of the
    /// last link changes by `Σ_{revolute j} d_j`).
    #[inline]
    pub fn is_revolute(&self, j: usize) -> bool {
        self.joints[j].kind == JointType::Revolute
    }

    /// The last joint's moved frame at joint values `q0 + d`, for any scalar type: `d` are
    /// the deviations from `q0` (`q0.len() == d.len() == n`).
    #[inline]
    pub fn last_frame<T: DualNum<f64> + Copy>(
        &self,
        base: &Pose,
        q0: &[f64],
        d: &[T],
    ) -> FrameT<T> {
        let mut frame = FrameT::<T>::constant(base);
        for (j, joint) in self.joints.iter().enumerate() {
            frame = frame.then_const(&joint.offset);
            let q = d[j] + q0[j];
            frame = match joint.kind {
                JointType::Revolute => frame.then_rot(q),
                JointType::Prismatic => frame.then_slide(q),
            };
        }
        frame
    }

    /// The fingertip-circle centre at `q0 + d`, for any scalar type.
    #[inline]
    pub fn tip_centre<T: DualNum<f64> + Copy>(&self, base: &Pose, q0: &[f64], d: &[T]) -> [T; 2] {
        self.last_frame(base, q0, d).apply(self.tip)
    }

    /// The point fixed to the last link at `local` (its position in the last moved frame,
    /// e.g. the contact point Σlf) at `q0 + d`, for any scalar type.
    #[inline]
    pub fn point<T: DualNum<f64> + Copy>(
        &self,
        base: &Pose,
        q0: &[f64],
        d: &[T],
        local: Vec2,
    ) -> [T; 2] {
        self.last_frame(base, q0, d).apply(local)
    }

    /// Forward kinematics in `f64` at joint values `q`, keeping every joint frame.
    pub fn forward(&self, base: &Pose, q: &[f64]) -> KinematicsN {
        let mut frame = *base;
        let mut frames = Vec::with_capacity(self.len());
        for (j, joint) in self.joints.iter().enumerate() {
            frame = frame.compose(&joint.offset);
            frames.push(frame);
            frame = match joint.kind {
                JointType::Revolute => frame.compose(&Pose::rot(q[j])),
                JointType::Prismatic => frame.compose(&Pose::trans(Vec2::new(q[j], 0.0))),
            };
        }
        KinematicsN {
            kinds: self.joints.iter().map(|j| j.kind).collect(),
            frames,
            last: frame,
            p_kf: frame.apply(self.tip),
        }
    }

    /// [`ChainN::forward`] into `out`, reusing its buffers.
    pub fn forward_into(&self, base: &Pose, q: &[f64], out: &mut KinematicsN) {
        let mut frame = *base;
        out.frames.clear();
        out.kinds.clear();
        for (j, joint) in self.joints.iter().enumerate() {
            frame = frame.compose(&joint.offset);
            out.frames.push(frame);
            out.kinds.push(joint.kind);
            frame = match joint.kind {
                JointType::Revolute => frame.compose(&Pose::rot(q[j])),
                JointType::Prismatic => frame.compose(&Pose::trans(Vec2::new(q[j], 0.0))),
            };
        }
        out.last = frame;
        out.p_kf = frame.apply(self.tip);
    }

    /// The base pose with orientation `base_angle` that puts the tip-circle centre at `p_kf`
    /// at joint values `q` (CONVENTIONS §2: the base position is derived from the contact).
    pub fn base_for(&self, base_angle: Angle, q: &[f64], p_kf: Vec2) -> Pose {
        let orientation = Pose::oriented(Vec2::zeros(), base_angle);
        orientation.moved_to(p_kf - self.tip_at(&orientation, q))
    }

    /// The tip-circle centre Σkf at joint values `q` with the base at `base` (the `p_kf` of
    /// [`ChainN::forward`], without keeping the frames).
    pub fn tip_at(&self, base: &Pose, q: &[f64]) -> Vec2 {
        let mut frame = *base;
        for (j, joint) in self.joints.iter().enumerate() {
            frame = frame.compose(&joint.offset);
            frame = match joint.kind {
                JointType::Revolute => frame.compose(&Pose::rot(q[j])),
                JointType::Prismatic => frame.compose(&Pose::trans(Vec2::new(q[j], 0.0))),
            };
        }
        frame.apply(self.tip)
    }
}

impl KinematicsN {
    /// `J_X = ∂p_X/∂q` (2×n) for a point X (given in Σb) fixed to the last link (Eqs. 25, 47
    /// with n columns): a revolute column is `Ω (p_X − o_j)`, a prismatic column the axis.
    pub fn jacobian(&self, x: Vec2) -> Matrix2xX<f64> {
        Matrix2xX::from_fn(self.kinds.len(), |r, j| {
            let col = match self.kinds[j] {
                JointType::Revolute => perp(x - self.frames[j].p),
                JointType::Prismatic => self.frames[j].x_axis(),
            };
            col[r]
        })
    }
}

impl Default for KinematicsN {
    /// No joints, every frame at the origin (a buffer for [`ChainN::forward_into`]).
    fn default() -> Self {
        KinematicsN {
            kinds: Vec::new(),
            frames: Vec::new(),
            last: Pose::IDENTITY,
            p_kf: Vec2::zeros(),
        }
    }
}

impl KinematicsN {
    /// [`KinematicsN::jacobian`] into `out`, reusing its buffer when it has n columns.
    pub fn jacobian_into(&self, x: Vec2, out: &mut Matrix2xX<f64>) {
        let n = self.kinds.len();
        if out.ncols() != n {
            *out = Matrix2xX::zeros(n);
        }
        for j in 0..n {
            let col = match self.kinds[j] {
                JointType::Revolute => perp(x - self.frames[j].p),
                JointType::Prismatic => self.frames[j].x_axis(),
            };
            out[(0, j)] = col.x;
            out[(1, j)] = col.y;
        }
    }
}

/// The factorisation `J = L Q` of a 2×n matrix (n ≥ 2), L lower triangular 2×2 and Q with
/// orthonormal rows, by Gram–Schmidt with one re-orthogonalisation, without forming Q: L
/// (which has the singular values of J) and the coefficient `c` with `Q`'s second row
/// `(b − (c/r11) a)/r22` (a, b the rows of J); `None` when the first row is zero.
fn lq_factor_2xn(j: &Matrix2xX<f64>) -> Option<(Mat2, f64)> {
    let n = j.ncols();
    let (mut aa, mut ab) = (0.0, 0.0);
    for k in 0..n {
        aa += j[(0, k)] * j[(0, k)];
        ab += j[(0, k)] * j[(1, k)];
    }
    let r11 = aa.sqrt();
    if r11 == 0.0 || !r11.is_finite() {
        return None;
    }
    let mut r21 = ab / r11;
    // Re-orthogonalise: the part of b − r21 q1 still along q1.
    let mut again = 0.0;
    for k in 0..n {
        again += j[(0, k)] * (j[(1, k)] - r21 / r11 * j[(0, k)]);
    }
    r21 += again / r11;
    let mut r22 = 0.0;
    for k in 0..n {
        let v = j[(1, k)] - r21 / r11 * j[(0, k)];
        r22 += v * v;
    }
    Some((Mat2::new(r11, 0.0, r21, r22.sqrt()), r21))
}

/// The least-squares solution λ of `Jᵀ λ = τ` for a 2×n matrix J of rank 2, `λ = L⁻ᵀ Q τ`
/// with `J = L Q` (Gram–Schmidt, as `lq_factor_2xn`), without allocating; `None` when J has rank < 2 (or τ is not n
/// long).
pub fn lq_solve_2xn(j: &Matrix2xX<f64>, tau: &[f64]) -> Option<Vec2> {
    let n = j.ncols();
    if tau.len() != n {
        return None;
    }
    let (l, c) = lq_factor_2xn(j)?;
    let (r11, r22) = (l[(0, 0)], l[(1, 1)]);
    let (mut at, mut bt) = (0.0, 0.0);
    for k in 0..n {
        at += j[(0, k)] * tau[k];
        bt += (j[(1, k)] - c / r11 * j[(0, k)]) * tau[k];
    }
    if r22 == 0.0 || !r22.is_finite() {
        return None;
    }
    let qt = Vec2::new(at / r11, bt / r22);
    // Lᵀ λ = Q τ, Lᵀ upper triangular.
    let ly = qt.y / r22;
    Some(Vec2::new((qt.x - l[(1, 0)] * ly) / r11, ly))
}

/// `σ_min / σ_max` of a 2×n matrix (0 for the zero matrix): for n = 2 the rule of
/// [`condition_ratio`] itself; otherwise that of the factor L of `J = L Q` (Gram–Schmidt), which has the
/// same singular values and keeps ratios far below 1e-8 accurate (forming `J Jᵀ` would not).
pub fn condition_ratio_2xn(j: &Matrix2xX<f64>) -> f64 {
    if j.ncols() == 2 {
        return condition_ratio(&Mat2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]));
    }
    lq_factor_2xn(j).map_or(0.0, |(l, _)| condition_ratio(&l))
}
