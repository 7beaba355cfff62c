//! Two-joint finger chains: forward kinematics, Jacobians and the force Hessian `S_X`.
//!
//! A chain is `^bA_kf(q) = A_i0 · O_1 M_1(q_1) · O_2 M_2(q_2) · A_trans(tip)` (Eqs. 5–7), where
//! `O_j` is joint j's fixed offset pose and `M_j = A_rot(q_j)` for a revolute joint or
//! `A_trans(q_j u1)` for a prismatic one. The chain ends at the **centre of the fingertip
//! circle** Σkf (`docs/conventions.md#finger-kinematics`). The shorthand
//! `links = [l1, l2]` is `O_1 = I`, `O_2 = A_trans([l1, 0])`, `tip = [l2, 0]`, so q_2 is
//! relative to link 1.
//!
//! All outputs are in the base frame Σb; lengths in m, angles in rad.

use crate::geometry::{perp, Angle, Mat2, Pose, Vec2};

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

/// A finger of exactly two joints with its fingertip-circle centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain {
    /// The two joints, base first.
    pub joints: [Joint; 2],
    /// Position of the fingertip-circle centre Σkf in joint 2's moved frame.
    pub tip: Vec2,
}

/// The chain evaluated at some joint values, placed at a base pose (all in Σb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// Joint kinds, base first.
    pub kinds: [JointType; 2],
    /// Frame of joint j before its own motion: its origin is the rotation centre of a
    /// revolute joint, its x axis the direction of a prismatic one.
    pub frames: [Pose; 2],
    /// Joint 2's moved frame (the frame the fingertip is fixed in).
    pub last: Pose,
    /// Centre of the fingertip circle, Σkf.
    pub p_kf: Vec2,
}

impl Chain {
    /// The `links`/`angles`/`types` shorthand of `docs/scenario.md#finger`.
    pub fn shorthand(links: [f64; 2], angles: [f64; 2], kinds: [JointType; 2]) -> Chain {
        Chain {
            joints: [
                Joint {
                    kind: kinds[0],
                    offset: Pose::IDENTITY,
                    q: angles[0],
                },
                Joint {
                    kind: kinds[1],
                    offset: Pose::trans(Vec2::new(links[0], 0.0)),
                    q: angles[1],
                },
            ],
            tip: Vec2::new(links[1], 0.0),
        }
    }

    /// The initial joint values.
    pub fn q(&self) -> [f64; 2] {
        [self.joints[0].q, self.joints[1].q]
    }

    /// `c_q` of Eq. (15): 1 for a revolute joint, 0 for a prismatic one.
    pub fn c_q(&self) -> Vec2 {
        let c = |k: JointType| if k == JointType::Revolute { 1.0 } else { 0.0 };
        Vec2::new(c(self.joints[0].kind), c(self.joints[1].kind))
    }

    /// Forward kinematics at joint values `q` with the finger base at `base`.
    #[inline]
    pub fn forward(&self, base: &Pose, q: [f64; 2]) -> Kinematics {
        let mut frame = *base;
        let mut frames = [Pose::IDENTITY; 2];
        for (j, joint) in self.joints.iter().enumerate() {
            frame = frame.compose(&joint.offset);
            frames[j] = frame;
            frame = match joint.kind {
                JointType::Revolute => frame.compose(&Pose::rot(q[j])),
                JointType::Prismatic => frame.compose(&Pose::trans(Vec2::new(q[j], 0.0))),
            };
        }
        Kinematics {
            kinds: [self.joints[0].kind, self.joints[1].kind],
            frames,
            last: frame,
            p_kf: frame.apply(self.tip),
        }
    }

    /// The base pose with orientation `base_angle` that puts the fingertip-circle centre at
    /// `p_kf` (`docs/conventions.md#finger-kinematics`: the base position is derived from the
    /// contact), and the chain's kinematics there.
    pub fn place(&self, base_angle: Angle, p_kf: Vec2) -> (Pose, Kinematics) {
        let orientation = Pose::oriented(Vec2::zeros(), base_angle);
        let at_origin = self.forward(&orientation, self.q());
        let shift = p_kf - at_origin.p_kf;
        (orientation.moved_to(shift), at_origin.translated(shift))
    }

    /// The base pose of [`Chain::place`] alone.
    pub fn base_for(&self, base_angle: Angle, p_kf: Vec2) -> Pose {
        self.place(base_angle, p_kf).0
    }
}

impl Kinematics {
    /// The same chain moved by `shift`.
    #[inline]
    pub fn translated(&self, shift: Vec2) -> Kinematics {
        let mv = |f: &Pose| f.moved_to(f.p + shift);
        Kinematics {
            kinds: self.kinds,
            frames: [mv(&self.frames[0]), mv(&self.frames[1])],
            last: mv(&self.last),
            p_kf: self.p_kf + shift,
        }
    }

    /// `J_X = ∂p_X/∂q` for a point X fixed to the last link (Eqs. 25, 47, 131–132): a revolute
    /// column is `Ω (p_X − o_j)`, a prismatic column the joint's axis.
    #[inline]
    pub fn jacobian(&self, x: Vec2) -> Mat2 {
        let col = |j: usize| match self.kinds[j] {
            JointType::Revolute => perp(x - self.frames[j].p),
            JointType::Prismatic => self.frames[j].x_axis(),
        };
        let (a, b) = (col(0), col(1));
        Mat2::new(a.x, b.x, a.y, b.y)
    }

    /// `S_X = ∂²(fᵀ p_X)/∂q∂qᵀ` for the Jacobian `j = J_X` (Eqs. 25, 47, 131–132 in the
    /// corrected form of `docs/errata.md#eq-25-the-force-hessian-s_kf`): `S_ab = S_ba = fᵀ Ω J_b`
    /// for a ≤ b when joint a is revolute, else 0.
    #[inline]
    pub fn force_hessian(&self, j: &Mat2, f: Vec2) -> Mat2 {
        let fo = Vec2::new(f.y, -f.x); // fᵀ Ω = (Ωᵀ f)ᵀ
        let col = |b: usize| Vec2::new(j[(0, b)], j[(1, b)]);
        let rev = |a: usize| self.kinds[a] == JointType::Revolute;
        let s11 = if rev(0) { fo.dot(&col(0)) } else { 0.0 };
        let s12 = if rev(0) { fo.dot(&col(1)) } else { 0.0 };
        let s22 = if rev(1) { fo.dot(&col(1)) } else { 0.0 };
        Mat2::new(s11, s12, s12, s22)
    }
}

/// `σ_min / σ_max` of a 2×2 matrix (0 for the zero matrix).
#[inline]
pub fn condition_ratio(m: &Mat2) -> f64 {
    let fro2 = m.norm_squared();
    if fro2 == 0.0 || !fro2.is_finite() {
        return 0.0;
    }
    let det = m.determinant().abs();
    // σ1² + σ2² = ‖M‖², σ1 σ2 = |det|.
    let disc = (fro2 * fro2 - 4.0 * det * det).max(0.0).sqrt();
    let s_max2 = 0.5 * (fro2 + disc);
    let s_min = det / s_max2.sqrt();
    s_min / s_max2.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn fd_jacobian(chain: &Chain, base: &Pose, x_in_last: Vec2) -> Mat2 {
        let h = 1e-6;
        let q = chain.q();
        let mut m = Mat2::zeros();
        for j in 0..2 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += h;
            qm[j] -= h;
            let d = (chain.forward(base, qp).last.apply(x_in_last)
                - chain.forward(base, qm).last.apply(x_in_last))
                / (2.0 * h);
            m[(0, j)] = d.x;
            m[(1, j)] = d.y;
        }
        m
    }

    #[test]
    fn example_one_base_and_jacobian() {
        let chain = Chain::shorthand([0.03, 0.03], [PI / 4.0, PI / 2.0], [JointType::Revolute; 2]);
        let base = chain.base_for(Angle::ZERO, Vec2::new(0.025, 0.0));
        assert_relative_eq!(
            base.p,
            Vec2::new(0.025, -0.03 * 2f64.sqrt()),
            epsilon = 1e-15
        );
        let kin = chain.forward(&base, chain.q());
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
        for kinds in [
            [JointType::Revolute, JointType::Prismatic],
            [JointType::Prismatic, JointType::Revolute],
            [JointType::Prismatic, JointType::Prismatic],
        ] {
            let chain = Chain {
                joints: [
                    Joint {
                        kind: kinds[0],
                        offset: Pose::new(0.01, 0.0, 0.3),
                        q: 0.4,
                    },
                    Joint {
                        kind: kinds[1],
                        offset: Pose::new(0.02, 0.01, 1.2),
                        q: 0.01,
                    },
                ],
                tip: Vec2::new(0.015, -0.004),
            };
            let base = Pose::new(0.1, -0.2, 0.5);
            let kin = chain.forward(&base, chain.q());
            let x = kin.p_kf + Vec2::new(0.003, 0.001);
            let x_last = kin.last.inverse().apply(x);
            assert_relative_eq!(
                kin.jacobian(x),
                fd_jacobian(&chain, &base, x_last),
                epsilon = 1e-8
            );
        }
    }

    #[test]
    fn condition_ratio_detects_straight_finger() {
        let chain = Chain::shorthand([0.03, 0.03], [0.3, 0.0], [JointType::Revolute; 2]);
        let kin = chain.forward(&Pose::IDENTITY, chain.q());
        assert!(condition_ratio(&kin.jacobian(kin.p_kf)) < 1e-12);
        assert_relative_eq!(condition_ratio(&Mat2::identity()), 1.0);
        assert_eq!(condition_ratio(&Mat2::zeros()), 0.0);
    }
}
