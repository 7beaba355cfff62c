//! Unit tests of the general route: its second derivatives against forward-mode automatic
//! differentiation with hyper-dual numbers (`num_dual::HyperDual64`) of the chain and of the
//! contact geometry written for any scalar.

use super::*;
use crate::math::geometry::Angle;
use crate::mechanics::chain::{Chain, Joint, Kinematics};
use crate::mechanics::contact::ContactFrame;
use crate::model::{BasePlacement, Contact, Finger, Stiffness};
use num_dual::{DualNum, HyperDual64};

#[inline]
fn hd(re: f64, e1: f64, e2: f64) -> HyperDual64 {
    HyperDual64::new(re, e1, e2, 0.0)
}

/// A planar frame with a generic scalar: origin `p`, and `c = cos θ`, `s = sin θ`.
#[derive(Clone, Copy)]
struct Frame<T> {
    p: [T; 2],
    c: T,
    s: T,
}

impl<T: DualNum<f64> + Copy> Frame<T> {
    fn constant(pose: &Pose) -> Self {
        let x = pose.x_axis();
        Frame {
            p: [T::from(pose.p.x), T::from(pose.p.y)],
            c: T::from(x.x),
            s: T::from(x.y),
        }
    }

    fn apply(&self, v: Vec2) -> [T; 2] {
        [
            self.p[0] + self.c * v.x - self.s * v.y,
            self.p[1] + self.s * v.x + self.c * v.y,
        ]
    }

    fn then(&self, o: &Pose) -> Self {
        let a = o.x_axis();
        Frame {
            p: self.apply(o.p),
            c: self.c * a.x - self.s * a.y,
            s: self.s * a.x + self.c * a.y,
        }
    }

    fn then_rot(&self, t: T) -> Self {
        let (st, ct) = t.sin_cos();
        Frame {
            p: self.p,
            c: self.c * ct - self.s * st,
            s: self.s * ct + self.c * st,
        }
    }

    fn then_slide(&self, t: T) -> Self {
        Frame {
            p: [self.p[0] + self.c * t, self.p[1] + self.s * t],
            c: self.c,
            s: self.s,
        }
    }
}

/// The point at `local` in the last moved frame at joint values `q0 + d`, for any scalar:
/// the forward kinematics written once more, generically (Eqs. 5–7).
fn chain_point<T: DualNum<f64> + Copy>(chain: &Chain, base: &Pose, d: &[T], local: Vec2) -> [T; 2] {
    let mut frame = Frame::<T>::constant(base);
    for (joint, &dj) in chain.joints().iter().zip(d) {
        frame = frame.then(&joint.offset);
        let q = dj + joint.q;
        frame = match joint.kind {
            JointType::Revolute => frame.then_rot(q),
            JointType::Prismatic => frame.then_slide(q),
        };
    }
    frame.apply(local)
}

/// `(Rot(κα) − I) u1 / κ` (Eq. 12) in the accurate form of Eq. (13), for any scalar.
fn arc_offset_t<T: DualNum<f64> + Copy>(kappa: f64, alpha: T) -> [T; 2] {
    if kappa == 0.0 {
        return [T::zero(), alpha];
    }
    let t = alpha * kappa;
    let h = (t * 0.5).sin();
    [h * h * (-2.0 / kappa), t.sin() * (1.0 / kappa)]
}

/// `R v` for a constant rotation given by its x axis `a`.
fn rotate<T: DualNum<f64> + Copy>(a: Vec2, v: [T; 2]) -> [T; 2] {
    [v[0] * a.x - v[1] * a.y, v[0] * a.y + v[1] * a.x]
}

/// `Rot(t) v` for a variable angle t.
fn rotate_by<T: DualNum<f64> + Copy>(t: T, v: [T; 2]) -> [T; 2] {
    let (s, c) = t.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The contact-geometry part `g(φ, ζ)` of the constraint (x = y = 0; see the module
/// header), for any scalar: differentiated by hyper-dual numbers, the check of the closed
/// forms of [`contact_derivatives`].
fn contact_part<T: DualNum<f64> + Copy>(input: &FingerInput<'_>, phi: T, zeta: T) -> [T; 2] {
    let c = input.contact();
    let obj = input.object();
    let lo = contact_in_object(input);
    // A point v given in Σlo, moved with the object by ζ: p_o + R_o Rot(ζ) (p_lo + R_lo v).
    let on_object = |v: [T; 2], zeta: T| -> [T; 2] {
        let w = rotate(lo.x_axis(), v);
        let w = [w[0] + lo.p.x, w[1] + lo.p.y];
        let w = rotate(obj.x_axis(), rotate_by(zeta, w));
        [w[0] + obj.p.x, w[1] + obj.p.y]
    };
    match input.finger().contact.mode {
        ContactMode::Rolling => {
            let alpha = (phi - zeta) * (1.0 / (c.kappa_o + c.kappa_f));
            let a_f = arc_offset_t(c.kappa_f, -alpha);
            let a_o = arc_offset_t(c.kappa_o, alpha);
            let lf = c.finger_frame();
            let finger = rotate(lf.x_axis(), rotate_by(phi, a_f));
            let object = on_object(a_o, zeta);
            [finger[0] - object[0], finger[1] - object[1]]
        }
        ContactMode::Sliding => {
            let a_o = arc_offset_t(c.kappa_o, phi);
            let (s, co) = (phi * c.kappa_o).sin_cos();
            let r_f = 1.0 / c.kappa_f;
            on_object([a_o[0] + co * r_f, a_o[1] + s * r_f], zeta)
        }
    }
}

/// [`ContactDerivatives`] by three hyper-dual evaluations of [`contact_part`].
fn contact_derivatives_hd(input: &FingerInput<'_>, lambda: Vec2) -> ContactDerivatives {
    let second = |a: [f64; 2], b: [f64; 2]| {
        let g = contact_part(input, hd(0.0, a[0], b[0]), hd(0.0, a[1], b[1]));
        (
            Vec2::new(g[0].eps1, g[1].eps1),
            lambda.x * g[0].eps1eps2 + lambda.y * g[1].eps1eps2,
        )
    };
    let (g_phi, l_pp) = second([1.0, 0.0], [1.0, 0.0]);
    let (_, l_pz) = second([1.0, 0.0], [0.0, 1.0]);
    let (g_zeta, l_zz) = second([0.0, 1.0], [0.0, 1.0]);
    ContactDerivatives {
        g_phi,
        g_zeta,
        l_pp,
        l_pz,
        l_zz,
    }
}

/// `J_X` (2×n) and `Λ = Σ_k λ_k ∂²p_X,k/∂q²` (n×n) for the point at `local` in the last
/// moved frame, by hyper-dual evaluation of [`chain_point`] (the check of
/// [`chain_hessian_into`]).
fn chain_derivatives(
    chain: &Chain,
    base: &Pose,
    local: Vec2,
    lambda: Vec2,
) -> (Matrix2xX<f64>, DMatrix<f64>) {
    let n = chain.len();
    let mut j = Matrix2xX::zeros(n);
    let mut lam = DMatrix::zeros(n, n);
    let mut d = vec![HyperDual64::from_re(0.0); n];
    for a in 0..n {
        for b in a..n {
            d[a] = hd(0.0, 1.0, if a == b { 1.0 } else { 0.0 });
            d[b] = hd(0.0, if a == b { 1.0 } else { 0.0 }, 1.0);
            let p = chain_point(chain, base, &d, local);
            if a == b {
                j[(0, a)] = p[0].eps1;
                j[(1, a)] = p[1].eps1;
            }
            let v = lambda.x * p[0].eps1eps2 + lambda.y * p[1].eps1eps2;
            lam[(a, b)] = v;
            lam[(b, a)] = v;
            d[a] = HyperDual64::from_re(0.0);
            d[b] = HyperDual64::from_re(0.0);
        }
    }
    (j, lam)
}

/// A finger of `chain` with its base derived (angle `base_angle`), touching at `point`
/// (normal angle `normal`, Σo) with curvature `kappa_o` and a 5 mm tip.
fn finger(chain: Chain, point: Vec2, normal: f64, kappa_o: f64, mode: ContactMode) -> Finger {
    Finger {
        body: crate::model::Body::Chain {
            chain,
            base: BasePlacement::Derived {
                angle: Angle::new(0.2),
            },
        },
        tip_radius: 0.005,
        stiffness: Stiffness::Joint(DMatrix::identity(1, 1)),
        force: Vec2::new(0.8, -0.3),
        contact: Contact {
            point,
            normal: Angle::new(normal),
            kappa_o,
            mode,
            friction: None,
            bounds: Default::default(),
        },
    }
}

fn placed(finger: &Finger, object: &Pose) -> (ContactFrame, Kinematics) {
    let contact = finger.contact_frame(object);
    let kin = finger.place(&contact).expect("a derived base");
    (contact, kin)
}

#[test]
fn the_closed_form_chain_hessian_equals_hyper_dual_differentiation() {
    let kinds = [
        JointType::Revolute,
        JointType::Prismatic,
        JointType::Revolute,
        JointType::Revolute,
        JointType::Prismatic,
    ];
    let q0 = [0.3, 0.01, -0.7, 1.1, -0.004];
    let joints = kinds
        .iter()
        .zip(q0)
        .enumerate()
        .map(|(j, (&kind, q))| Joint {
            kind,
            offset: Pose::new(
                0.01 + 0.003 * j as f64,
                -0.002 * j as f64,
                0.4 - 0.3 * j as f64,
            ),
            q,
        })
        .collect();
    let chain = Chain::new(joints, Vec2::new(0.012, 0.003)).unwrap();
    let base = Pose::new(0.02, -0.05, 0.2);
    let kin = chain.forward(&base);
    let x = kin.p_kf + Vec2::new(0.004, -0.003);
    let lambda = Vec2::new(-1.3, 0.7);
    let (j_ad, lam_ad) = chain_derivatives(&chain, &base, kin.last.inverse().apply(x), lambda);
    let j = kin.jacobian(x);
    assert!((&j - &j_ad).amax() <= 1e-15, "{j} vs {j_ad}");
    let mut lam = DMatrix::zeros(0, 0);
    chain_hessian_into(&kin.kinds, &j, lambda, &mut lam);
    assert!(
        (&lam - &lam_ad).amax() <= 1e-15 * lam.amax(),
        "{lam} vs {lam_ad}"
    );
    assert!(lam.amax() > 0.0);
}

#[test]
fn the_closed_form_contact_derivatives_equal_hyper_dual_differentiation() {
    let chain = Chain::shorthand(
        &[0.03, 0.03, 0.02],
        &[0.4, 0.7, 0.3],
        &[JointType::Revolute; 3],
    )
    .unwrap();
    let stiffness = DMatrix::identity(3, 3);
    for (mode, kappa_o) in [
        (ContactMode::Rolling, 80.0),
        (ContactMode::Rolling, -40.0),
        (ContactMode::Rolling, 0.0),
        (ContactMode::Sliding, 0.0),
        (ContactMode::Sliding, 120.0),
        (ContactMode::Sliding, -60.0),
    ] {
        let f = finger(chain.clone(), Vec2::new(0.02, 0.01), 0.3, kappa_o, mode);
        let object = Pose::new(0.01, -0.02, 0.7);
        let (_, kin) = placed(&f, &object);
        let input = FingerInput::new(&f, &kin, &stiffness, object).unwrap();
        let lambda = Vec2::new(1.1, -0.4);
        let a = contact_derivatives(&input, lambda);
        let b = contact_derivatives_hd(&input, lambda);
        let scale = [b.l_pp, b.l_pz, b.l_zz]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let close = |x: f64, y: f64, s: f64| (x - y).abs() <= 1e-13 * s;
        let gs = b.g_phi.amax().max(b.g_zeta.amax());
        assert!(
            (a.g_phi - b.g_phi).amax() <= 1e-13 * gs,
            "{mode:?} {kappa_o}"
        );
        assert!(
            (a.g_zeta - b.g_zeta).amax() <= 1e-13 * gs,
            "{mode:?} {kappa_o}"
        );
        assert!(
            close(a.l_pp, b.l_pp, scale)
                && close(a.l_pz, b.l_pz, scale)
                && close(a.l_zz, b.l_zz, scale),
            "{mode:?} {kappa_o}: {:?} vs {:?}",
            [a.l_pp, a.l_pz, a.l_zz],
            [b.l_pp, b.l_pz, b.l_zz]
        );
        assert!(scale > 0.0);
    }
}
