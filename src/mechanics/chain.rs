//! Finger chains of any number n ≥ 2 of joints: forward kinematics of the fingertip-circle
//! centre Σkf and of points fixed to the last link, and their 2×n Jacobian.
//!
//! A chain is `^bA_last(q) = A_i0 · O_1 M_1(q_1) · … · O_n M_n(q_n)` and `p_kf = ^bA_last · tip`
//! (Eqs. 5–7 with n factors), where `O_j` is joint j's fixed offset pose (the `joints` form of
//! `docs/scenario.md#finger`) and `M_j = A_rot(q_j)` for a revolute or `A_trans(q_j u1)` for a
//! prismatic joint. The chain ends at the **centre of the fingertip circle** Σkf
//! (`docs/conventions.md#finger-kinematics`). The shorthand `links = [l_1, …, l_n]` is
//! `O_1 = I`, `O_{j+1} = A_trans([l_j, 0])`, `tip = [l_n, 0]`, so each joint value is relative
//! to the link before it.
//!
//! **One type for every joint count.** A [`Chain`] holds its joints with their initial values
//! q0, and [`Kinematics`] is the chain evaluated and placed at a base pose, kept in reusable
//! buffers. It is one general type rather than an enum of a two-joint and an n-joint form
//! because everything but the paper's closed-form stiffness is the same computation for every
//! n: placing a finger, its collision body, its picture, the exact route, the scenario's slots
//! and joint limits. The closed forms of Eqs. 22–62 read the two joint frames of a two-joint
//! chain's kinematics (`stiffness::JointFrames`): a fast path inside the one stiffness entry
//! point, not a second model. The joints live in a `Vec`; the per-point path still allocates
//! nothing, since every buffer is refilled in place (`Chain::clone_from`,
//! [`Chain::forward_into`]).
//!
//! Everything is in the base frame Σb; lengths in m, angles in rad.

use crate::math::geometry::{bits_differ, perp, Angle, Mat2, Pose, Vec2};
use nalgebra::{Dim, Matrix, Matrix2xX, Storage, U2};
use thiserror::Error;

/// The kind of a finger joint (Eqs. 6–7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    /// Rotates by `q` about the origin of its frame.
    Revolute,
    /// Translates by `q` along the x axis of its frame.
    Prismatic,
}

impl JointType {
    /// The name used in scenario files.
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Prismatic => "prismatic",
        }
    }
}

/// One joint: its kind, the pose of its frame before it moves (in the previous joint's
/// moved frame, the first in the finger base frame) and its initial value `q`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// Revolute or prismatic.
    pub kind: JointType,
    /// Pose of the joint frame before its motion, in the previous moved frame.
    pub offset: Pose,
    /// Joint value (rad or m) in the initial grasp.
    pub q: f64,
}

/// Why a chain could not be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ChainError {
    /// Fewer than two joints.
    #[error("a finger needs at least 2 joints, got {count}")]
    TooFewJoints {
        /// The number of joints given.
        count: usize,
    },
    /// The shorthand's `links`, `angles` and `types` differ in length.
    #[error("`links` has {links} entries, `angles` {angles} and `types` {types}")]
    LengthMismatch {
        /// Entries of `links`.
        links: usize,
        /// Entries of `angles`.
        angles: usize,
        /// Entries of `types`.
        types: usize,
    },
}

/// A finger chain of n ≥ 2 joints with its fingertip-circle centre and its initial joint
/// values.
#[derive(Debug, PartialEq)]
pub struct Chain {
    joints: Vec<Joint>,
    tip: Vec2,
}

impl Default for Chain {
    /// Two revolute joints at the origin, every number zero (a blank to fill in place).
    fn default() -> Self {
        let joint = Joint {
            kind: JointType::Revolute,
            offset: Pose::IDENTITY,
            q: 0.0,
        };
        Chain {
            joints: vec![joint; 2],
            tip: Vec2::zeros(),
        }
    }
}

impl Clone for Chain {
    fn clone(&self) -> Self {
        Chain {
            joints: self.joints.clone(),
            tip: self.tip,
        }
    }

    /// Reuses the joints' buffer (no allocation when it has room).
    fn clone_from(&mut self, source: &Self) {
        self.joints.clone_from(&source.joints);
        self.tip = source.tip;
    }
}

/// The chain evaluated at its joint values and placed at a base pose (all in Σb). Its buffers
/// are reused by [`Chain::forward_into`] and [`Chain::place_into`].
#[derive(Clone, Debug, PartialEq)]
pub struct Kinematics {
    /// The finger base pose (the frame before joint 1's offset).
    pub base: Pose,
    /// Joint kinds, base first.
    pub kinds: Vec<JointType>,
    /// The joint values the chain was evaluated at (rad or m), base first.
    pub q: Vec<f64>,
    /// Frame of joint j before its own motion: its origin is the rotation centre of a
    /// revolute joint, its x axis the direction of a prismatic one.
    pub frames: Vec<Pose>,
    /// The last joint's moved frame (the frame the fingertip is fixed in).
    pub last: Pose,
    /// Centre of the fingertip circle, Σkf.
    pub p_kf: Vec2,
}

impl Default for Kinematics {
    /// No joints, every frame at the origin (a buffer to fill).
    fn default() -> Self {
        Kinematics {
            base: Pose::IDENTITY,
            kinds: Vec::new(),
            q: Vec::new(),
            frames: Vec::new(),
            last: Pose::IDENTITY,
            p_kf: Vec2::zeros(),
        }
    }
}

/// `frame · M_j(q)`: the frame moved by a joint of kind `kind` by `q`.
#[inline]
fn moved(frame: &Pose, kind: JointType, q: f64) -> Pose {
    match kind {
        JointType::Revolute => frame.compose(&Pose::rot(q)),
        JointType::Prismatic => frame.compose(&Pose::trans(Vec2::new(q, 0.0))),
    }
}

impl Chain {
    /// A chain from its joints (base first) and the tip-circle centre in the last joint's
    /// moved frame.
    pub fn new(joints: Vec<Joint>, tip: Vec2) -> Result<Chain, ChainError> {
        if joints.len() < 2 {
            return Err(ChainError::TooFewJoints {
                count: joints.len(),
            });
        }
        Ok(Chain { joints, tip })
    }

    /// The `links`/`angles`/`types` shorthand of `docs/scenario.md#finger` (`links[j]` places
    /// joint j + 2, the last one the tip-circle centre).
    pub fn shorthand(
        links: &[f64],
        angles: &[f64],
        kinds: &[JointType],
    ) -> Result<Chain, ChainError> {
        if links.len() != kinds.len() || angles.len() != kinds.len() {
            return Err(ChainError::LengthMismatch {
                links: links.len(),
                angles: angles.len(),
                types: kinds.len(),
            });
        }
        let joints = kinds
            .iter()
            .zip(angles)
            .enumerate()
            .map(|(j, (&kind, &q))| Joint {
                kind,
                offset: if j == 0 {
                    Pose::IDENTITY
                } else {
                    Pose::trans(Vec2::new(links[j - 1], 0.0))
                },
                q,
            })
            .collect();
        Chain::new(joints, Vec2::new(links.last().copied().unwrap_or(0.0), 0.0))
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
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The joints, to fill in place (the scenario layer writes offsets and values per point;
    /// the count stays fixed).
    #[inline]
    pub fn joints_mut(&mut self) -> &mut [Joint] {
        &mut self.joints
    }

    /// The bits in which `self` and `other` differ, OR-ed together: 0 where they are the
    /// same chain bit for bit, joint kinds, offsets, values and tip (see
    /// [`crate::math::geometry::bits_differ`]).
    #[inline]
    pub fn bits_differ(&self, other: &Chain) -> u64 {
        let count = u64::from(self.joints.len() != other.joints.len());
        let tip = bits_differ(self.tip.as_slice(), other.tip.as_slice());
        self.joints
            .iter()
            .zip(&other.joints)
            .fold(count | tip, |acc, (a, b)| {
                acc | u64::from(a.kind != b.kind)
                    | a.offset.bits_differ(&b.offset)
                    | (a.q.to_bits() ^ b.q.to_bits())
            })
    }

    /// The tip-circle centre in the last joint's moved frame.
    #[inline]
    pub fn tip(&self) -> Vec2 {
        self.tip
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

    /// The initial joint values q0, base first.
    #[inline]
    pub fn q(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.joints.iter().map(|j| j.q)
    }

    /// Forward kinematics at the initial joint values with the finger base at `base`.
    pub fn forward(&self, base: &Pose) -> Kinematics {
        let mut out = Kinematics::default();
        self.forward_into(base, &mut out);
        out
    }

    /// [`Chain::forward`] into `out`, reusing its buffers.
    #[inline]
    pub fn forward_into(&self, base: &Pose, out: &mut Kinematics) {
        self.evaluate(base, self.q(), out);
    }

    /// Forward kinematics at other joint values `q` (one per joint) with the base at `base`.
    pub fn forward_at(&self, base: &Pose, q: &[f64]) -> Kinematics {
        let mut out = Kinematics::default();
        self.forward_at_into(base, q, &mut out);
        out
    }

    /// [`Chain::forward_at`] into `out`, reusing its buffers.
    #[inline]
    pub fn forward_at_into(&self, base: &Pose, q: &[f64], out: &mut Kinematics) {
        self.evaluate(base, q.iter().copied(), out);
    }

    /// The chain at joint values `q` with the base at `base`, into `out`.
    #[inline]
    fn evaluate(&self, base: &Pose, q: impl Iterator<Item = f64>, out: &mut Kinematics) {
        let mut frame = *base;
        out.base = *base;
        out.frames.clear();
        out.kinds.clear();
        out.q.clear();
        for (joint, qj) in self.joints.iter().zip(q) {
            frame = frame.compose(&joint.offset);
            out.frames.push(frame);
            out.kinds.push(joint.kind);
            out.q.push(qj);
            frame = moved(&frame, joint.kind, qj);
        }
        out.last = frame;
        out.p_kf = frame.apply(self.tip);
    }

    /// The tip-circle centre Σkf at the initial joint values with the base at `base` (the
    /// `p_kf` of [`Chain::forward`], without keeping the frames).
    pub fn tip_at(&self, base: &Pose) -> Vec2 {
        let mut frame = *base;
        for joint in &self.joints {
            frame = moved(&frame.compose(&joint.offset), joint.kind, joint.q);
        }
        frame.apply(self.tip)
    }

    /// The base pose with orientation `base_angle` that puts the tip-circle centre at `p_kf`
    /// (`docs/conventions.md#finger-kinematics`: the base position is derived from the
    /// contact).
    pub fn base_for(&self, base_angle: Angle, p_kf: Vec2) -> Pose {
        let orientation = Pose::oriented(Vec2::zeros(), base_angle);
        orientation.moved_to(p_kf - self.tip_at(&orientation))
    }

    /// The chain placed by [`Chain::base_for`], into `out` (its `base` is that pose). The
    /// chain is first evaluated with the base at the origin. A two-joint chain is then
    /// translated into place, frame by frame: the kinematics the closed forms of the paper have
    /// always been evaluated on, kept so that their results stay the same to the last bit. A
    /// longer one is evaluated again from the base pose, as the general route always has been.
    /// The two differ by rounding only.
    pub fn place_into(&self, base_angle: Angle, p_kf: Vec2, out: &mut Kinematics) {
        let orientation = Pose::oriented(Vec2::zeros(), base_angle);
        self.forward_into(&orientation, out);
        let shift = p_kf - out.p_kf;
        let base = orientation.moved_to(shift);
        if self.len() == 2 {
            let mv = |f: &mut Pose| *f = f.moved_to(f.p + shift);
            out.frames.iter_mut().for_each(mv);
            mv(&mut out.last);
            out.base = base;
            out.p_kf += shift;
        } else {
            self.forward_into(&base, out);
        }
    }
}

impl Kinematics {
    /// The number of joints.
    #[inline]
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// Whether no joint has been evaluated (an empty buffer).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// Column j of `J_X = ∂p_X/∂q` for a point X (given in Σb) fixed to the last link (Eqs.
    /// 25, 47, 131–132): `Ω (p_X − o_j)` for a revolute joint, the joint's axis for a
    /// prismatic one.
    #[inline]
    pub fn jacobian_column(&self, x: Vec2, j: usize) -> Vec2 {
        match self.kinds[j] {
            JointType::Revolute => perp(x - self.frames[j].p),
            JointType::Prismatic => self.frames[j].x_axis(),
        }
    }

    /// `J_X` (2×n) for a point X (given in Σb) fixed to the last link; see
    /// [`Kinematics::jacobian_column`].
    pub fn jacobian(&self, x: Vec2) -> Matrix2xX<f64> {
        let mut out = Matrix2xX::zeros(self.len());
        self.jacobian_into(x, &mut out);
        out
    }

    /// [`Kinematics::jacobian`] into `out`, reusing its buffer when it has n columns.
    pub fn jacobian_into(&self, x: Vec2, out: &mut Matrix2xX<f64>) {
        let n = self.len();
        if out.ncols() != n {
            *out = Matrix2xX::zeros(n);
        }
        for j in 0..n {
            let col = self.jacobian_column(x, j);
            out[(0, j)] = col.x;
            out[(1, j)] = col.y;
        }
    }

    /// Joint j's point of the link polyline (a revolute joint's rotation centre, a prismatic
    /// joint's frame after it moves by its value).
    #[inline]
    pub fn joint_point(&self, j: usize) -> Vec2 {
        let frame = &self.frames[j];
        match self.kinds[j] {
            JointType::Revolute => frame.p,
            JointType::Prismatic => frame.p + frame.x_axis() * self.q[j],
        }
    }

    /// Joint j's frame after its own motion (the last one is [`Kinematics::last`]).
    #[inline]
    pub fn moved_frame(&self, j: usize) -> Pose {
        if j + 1 == self.len() {
            self.last
        } else {
            moved(&self.frames[j], self.kinds[j], self.q[j])
        }
    }
}

/// The factorisation `J = L Q` of a 2×n matrix (n ≥ 2), L lower triangular 2×2 and Q with
/// orthonormal rows, by Gram–Schmidt with one re-orthogonalisation, without forming Q: L
/// (which has the singular values of J) and the coefficient `c` with `Q`'s second row
/// `(b − (c/r11) a)/r22` (a, b the rows of J); `None` when the first row is zero.
fn lq_factor<C: Dim, S: Storage<f64, U2, C>>(j: &Matrix<f64, U2, C, S>) -> Option<(Mat2, f64)> {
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
/// with `J = L Q` (Gram–Schmidt, as `lq_factor`), without allocating; `None` when J has rank
/// < 2 (or τ is not n long).
pub fn lq_solve(j: &Matrix2xX<f64>, tau: &[f64]) -> Option<Vec2> {
    let n = j.ncols();
    if tau.len() != n {
        return None;
    }
    let (l, c) = lq_factor(j)?;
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

/// `σ_min / σ_max` of a 2×n matrix (0 for the zero matrix). For two columns in closed form
/// from `σ1² + σ2² = ‖M‖²` and `σ1 σ2 = |det M|`; for more, that of the factor L of `J = L Q`
/// (Gram–Schmidt), which has the same singular values and keeps ratios far below 1e-8 accurate
/// (forming `J Jᵀ` would not).
#[inline]
pub fn condition_ratio<C: Dim, S: Storage<f64, U2, C>>(j: &Matrix<f64, U2, C, S>) -> f64 {
    if j.ncols() != 2 {
        return lq_factor(j).map_or(0.0, |(l, _)| condition_ratio(&l));
    }
    let m = Mat2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
    let fro2 = m.norm_squared();
    if fro2 == 0.0 || !fro2.is_finite() {
        return 0.0;
    }
    let det = m.determinant().abs();
    let disc = (fro2 * fro2 - 4.0 * det * det).max(0.0).sqrt();
    let s_max2 = 0.5 * (fro2 + disc);
    let s_min = det / s_max2.sqrt();
    s_min / s_max2.sqrt()
}

/// Whether `condition_ratio(j) < ratio` for a 2×2 matrix (`ratio > 0`), without the two
/// square roots and two divisions of [`condition_ratio`] where the answer is clear from
/// bounds: `σ_min/σ_max = |det J|/σ_max²` with `‖J‖²/2 ≤ σ_max² ≤ ‖J‖²`, so a ratio from
/// `|det J|/‖J‖²` to twice that. Only between the bounds (with a margin far above the few
/// roundings of either route) does it compute [`condition_ratio`]; the same `|det J|` and
/// `‖J‖²` enter both, so the answer is [`condition_ratio`]'s at every matrix. Outside
/// `1e-100 ≤ ‖J‖² ≤ 1e100` (where `ratio ‖J‖²` could underflow, or `‖J‖⁴` overflow inside
/// [`condition_ratio`]) it is [`condition_ratio`] too. Every point of a sweep inverts a
/// Jacobian per finger by this rule: on `benches/ex1_rolling_1e6.toml` the condition ratio
/// took ~6 % of the Parquet sweep's CPU samples.
#[inline]
pub fn condition_below(j: &Mat2, ratio: f64) -> bool {
    const MARGIN: f64 = 1.0 + 1e-9;
    let fro2 = j.norm_squared();
    if (1e-100..=1e100).contains(&fro2) {
        let det = j.determinant().abs();
        if det >= ratio * fro2 * MARGIN {
            return false;
        }
        if 2.0 * det * MARGIN < ratio * fro2 {
            return true;
        }
    }
    condition_ratio(j) < ratio
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    const R: JointType = JointType::Revolute;
    const P: JointType = JointType::Prismatic;

    /// `J_X` by central differences of the forward kinematics, X at `x_in_last` in the last
    /// moved frame.
    fn fd_jacobian(chain: &Chain, base: &Pose, x_in_last: Vec2) -> Matrix2xX<f64> {
        let h = 1e-6;
        let q: Vec<f64> = chain.q().collect();
        Matrix2xX::from_fn(chain.len(), |r, j| {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[j] += h;
            qm[j] -= h;
            let d = (chain.forward_at(base, &qp).last.apply(x_in_last)
                - chain.forward_at(base, &qm).last.apply(x_in_last))
                / (2.0 * h);
            d[r]
        })
    }

    #[test]
    fn example_one_base_and_jacobian() {
        let chain = Chain::shorthand(&[0.03, 0.03], &[PI / 4.0, PI / 2.0], &[R, R]).unwrap();
        let base = chain.base_for(Angle::ZERO, Vec2::new(0.025, 0.0));
        assert_relative_eq!(
            base.p,
            Vec2::new(0.025, -0.03 * 2f64.sqrt()),
            epsilon = 1e-15
        );
        let kin = chain.forward(&base);
        let x = Vec2::new(0.02, 0.0);
        let x_last = kin.last.inverse().apply(x);
        assert_relative_eq!(
            kin.jacobian(x),
            fd_jacobian(&chain, &base, x_last),
            epsilon = 1e-9
        );
    }

    #[test]
    fn mixed_chains_match_finite_differences() {
        for kinds in [[R, P, R, R], [P, R, P, R], [P, P, R, P], [R, R, R, R]] {
            for n in [2, 3, 4] {
                let joints = (0..n)
                    .map(|j| Joint {
                        kind: kinds[j],
                        offset: Pose::new(0.01 + 0.01 * j as f64, 0.01 * j as f64, 0.3 + j as f64),
                        q: if kinds[j] == R {
                            0.4 - 0.3 * j as f64
                        } else {
                            0.01
                        },
                    })
                    .collect();
                let chain = Chain::new(joints, Vec2::new(0.015, -0.004)).unwrap();
                let base = Pose::new(0.1, -0.2, 0.5);
                let kin = chain.forward(&base);
                let x = kin.p_kf + Vec2::new(0.003, 0.001);
                let x_last = kin.last.inverse().apply(x);
                assert_relative_eq!(
                    kin.jacobian(x),
                    fd_jacobian(&chain, &base, x_last),
                    epsilon = 1e-8
                );
            }
        }
    }

    #[test]
    fn placing_puts_the_tip_circle_centre_on_its_place() {
        for n in [2, 3, 4] {
            let links = vec![0.03; n];
            let angles: Vec<f64> = (0..n).map(|j| 0.4 + 0.2 * j as f64).collect();
            let chain = Chain::shorthand(&links, &angles, &vec![R; n]).unwrap();
            let p_kf = Vec2::new(0.02, -0.01);
            let mut kin = Kinematics::default();
            chain.place_into(Angle::new(0.3), p_kf, &mut kin);
            assert_eq!(kin.base, chain.base_for(Angle::new(0.3), p_kf));
            assert!((kin.p_kf - p_kf).amax() < 1e-16, "n = {n}");
            let again = chain.forward(&kin.base);
            assert!((again.p_kf - kin.p_kf).amax() < 1e-16, "n = {n}");
            assert_eq!(chain.tip_at(&kin.base), again.p_kf);
        }
    }

    #[test]
    fn too_few_joints_or_mismatched_lists_are_errors() {
        assert_eq!(
            Chain::shorthand(&[0.03], &[0.1], &[R]),
            Err(ChainError::TooFewJoints { count: 1 })
        );
        assert!(matches!(
            Chain::shorthand(&[0.03, 0.03], &[0.1], &[R, R]),
            Err(ChainError::LengthMismatch { angles: 1, .. })
        ));
    }

    #[test]
    fn condition_ratio_of_two_and_more_columns() {
        let chain = Chain::shorthand(&[0.03, 0.03], &[0.3, 0.0], &[R, R]).unwrap();
        let kin = chain.forward(&Pose::IDENTITY);
        assert!(
            condition_ratio(&kin.jacobian(kin.p_kf)) < 1e-12,
            "a straight finger"
        );
        assert_relative_eq!(condition_ratio(&Mat2::identity()), 1.0);
        assert_eq!(condition_ratio(&Mat2::zeros()), 0.0);
        // Rank one: every column parallel.
        let rank1 = Matrix2xX::from_column_slice(&[1.0, 2.0, -0.5, -1.0, 3.0, 6.0]);
        assert!(condition_ratio(&rank1) < 1e-12);
        // Orthonormal rows: ratio 1.
        let good = Matrix2xX::from_column_slice(&[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        assert!((condition_ratio(&good) - 1.0).abs() < 1e-15);
        // A known ratio of 1e-10, far below what forming J Jᵀ can resolve.
        let tiny = Matrix2xX::from_column_slice(&[1.0, 0.0, 0.0, 1e-10, 0.0, 0.0]);
        assert!((condition_ratio(&tiny) / 1e-10 - 1.0).abs() < 1e-6);
        assert_eq!(condition_ratio(&Matrix2xX::zeros(4)), 0.0);
        // Two columns of a dynamic matrix: the closed form, as for a fixed 2×2 one.
        let m = Mat2::new(0.3, -1.2, 0.7, 0.05);
        let d = Matrix2xX::from_column_slice(&[0.3, 0.7, -1.2, 0.05]);
        assert_eq!(condition_ratio(&m), condition_ratio(&d));
    }

    /// A 2×2 matrix of singular values `1` and `r` times `scale`, rotated by `a` and `b`.
    fn with_ratio(r: f64, scale: f64, a: f64, b: f64) -> Mat2 {
        let rot = |t: f64| Mat2::new(t.cos(), -t.sin(), t.sin(), t.cos());
        rot(a) * Mat2::new(scale, 0.0, 0.0, r * scale) * rot(b)
    }

    proptest::proptest! {
        /// `condition_below` gives `condition_ratio`'s answer: on matrices of any scale and
        /// on matrices whose ratio is the threshold to within a few roundings.
        #[test]
        fn condition_below_is_the_condition_ratio_rule(
            e in proptest::array::uniform4(-1e3f64..1e3),
            exp in -200i32..200,
            r_exp in -14.0f64..0.0,
            rel in -1e-6f64..1e-6,
            a in -3.2f64..3.2,
            b in -3.2f64..3.2,
        ) {
            let scale = 2f64.powi(exp);
            let m = Mat2::new(e[0], e[1], e[2], e[3]) * scale;
            for ratio in [1e-12, 1e-2, 10f64.powf(r_exp)] {
                proptest::prop_assert_eq!(condition_below(&m, ratio), condition_ratio(&m) < ratio);
                // Singular values 1 and ratio·(1 + rel): the bounds cannot decide it.
                let near = with_ratio(ratio * (1.0 + rel), scale, a, b);
                proptest::prop_assert_eq!(
                    condition_below(&near, ratio),
                    condition_ratio(&near) < ratio
                );
                // Ratios at the edges of the bounds: |det|/‖J‖² at the threshold, and twice it.
                for f in [1.0, 2.0] {
                    let edge = with_ratio(ratio * f * (1.0 + rel), scale, a, b);
                    proptest::prop_assert_eq!(
                        condition_below(&edge, ratio),
                        condition_ratio(&edge) < ratio
                    );
                }
            }
        }
    }

    #[test]
    fn condition_below_at_the_special_matrices() {
        for m in [
            Mat2::zeros(),
            Mat2::identity(),
            Mat2::new(1.0, 2.0, 2.0, 4.0),
            Mat2::repeat(f64::NAN),
            Mat2::new(f64::INFINITY, 0.0, 0.0, 1.0),
            Mat2::identity() * 1e80,
            Mat2::identity() * 1e-80,
            Mat2::new(1e-160, 0.0, 0.0, 1e-160),
        ] {
            for ratio in [1e-12, 1e-2] {
                assert_eq!(
                    condition_below(&m, ratio),
                    condition_ratio(&m) < ratio,
                    "{m}"
                );
            }
        }
        assert!(!condition_below(&Mat2::identity(), 1e-12));
        assert!(condition_below(&Mat2::new(1.0, 2.0, 2.0, 4.0), 1e-12));
        assert!(condition_below(&with_ratio(1e-3, 1.0, 0.4, -1.1), 1e-2));
        assert!(!condition_below(&with_ratio(1e-1, 1.0, 0.4, -1.1), 1e-2));
    }

    #[test]
    fn least_squares_multipliers() {
        let j = Matrix2xX::from_column_slice(&[1.0, 0.5, -0.3, 2.0, 0.7, -0.2]);
        let lambda = Vec2::new(0.4, -1.1);
        let tau: Vec<f64> = (0..3).map(|k| j.column(k).dot(&lambda)).collect();
        let got = lq_solve(&j, &tau).unwrap();
        assert!((got - lambda).amax() < 1e-14);
        assert_eq!(lq_solve(&j, &tau[..2]), None);
    }
}
