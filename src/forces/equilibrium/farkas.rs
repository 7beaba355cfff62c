//! Infeasibility certificates: a separating functional on the object's wrench space, learnt from
//! one infeasible problem's Clarabel solve, transported to the next problem and checked exactly
//! there, so that a worker proves most infeasible grid points in a few dozen flops instead of an
//! interior-point solve.
//!
//! # The proof
//! In the scaled units of [`super::problem`] the equalities read `Σ_i (λ̂_i a_i + γ̂_i t_i) = b`:
//! `a_i` and `t_i` are the scaled wrenches (force, moment about the contact centroid) of a unit
//! normal push and a unit tangential force at contact `i`, `b` balances the weight. The
//! inequalities confine each contact to `X_i = {g ≤ λ̂_i ≤ L, |γ̂_i| ≤ μ_i λ̂_i}` (`γ̂_i = 0` when
//! it slides, no `L` without a limit). The problem is feasible exactly when `b` lies in the
//! Minkowski sum of the sets `{λ̂ a_i + γ̂ t_i : (λ̂, γ̂) ∈ X_i}`, so a wrench functional `y ∈ R³`
//! with `min_X y·(Σ λ̂_i a_i + γ̂_i t_i) > y·b` proves it infeasible (Farkas' lemma in the form of
//! a separating hyperplane). The minimum splits per contact: with `c_i = y·a_i − μ_i |y·t_i|`
//! (the smaller of `y` on the two edges of the friction cone) it is `Σ_i min(g c_i, L c_i)`, or
//! `−∞` without a limit when some `c_i < 0`.
//!
//! The certificate must also agree with the cold solve's verdict, which calls a problem
//! infeasible when the phase-1 LP's least worst violation `t*` exceeds 1e-8 (scaled; see
//! [`super::solver`]). Relaxing every row of that LP by `t` (a friction row is divided by
//! `d_i = max(1, μ_i)`, so it allows `|γ̂_i| ≤ μ_i λ̂_i + d_i t`) bounds it from below:
//! `t* ≥ (m(y) − y·b) / (‖y‖₁ + Σ_i (|c_i| + d_i |y·t_i|))` with `m(y)` the minimum above, so a
//! certificate is accepted only where that bound exceeds [`CERTIFICATE_MARGIN`] = 1e-6, a
//! hundred times the cold solve's threshold (and far beyond the 1e-11 tolerances of a polished
//! answer), less a bound on the rounding of the check itself. Such a problem has no polished
//! solution, and its phase-1 optimum is above 1e-8, so every path of the cold solve ends in
//! [`super::ForceStatus::Infeasible`]: the verdict is the same whichever points the worker saw
//! before. Where the remembered functional does not prove that, the full solve runs unchanged.
//!
//! # Transport
//! The scaled frame (contact centroid `c`, force scale `s`, length `ℓ`) differs between
//! problems, so the functional is kept in Σb: `Y_F·F + Y_M M_0` on forces and moments about the
//! base origin, related to the scaled one by `y_F = s (Y_F + Y_M (−c_y, c_x))`, `y_M = s ℓ Y_M`
//! (positive factors are irrelevant: the proof is homogeneous in `y`). Transporting only decides
//! which functional is tried; the check is always made at the problem itself.
//!
//! Written here rather than with a crate: the check is a closed form over a handful of contacts,
//! and no LP crate offers a reusable, exactly checked Farkas ray.

use super::problem::{friction_row_scale, ScaledProblem};
use super::Vec2;

/// Least lower bound on the phase-1 optimum (scaled units) that a certificate must prove.
pub(super) const CERTIFICATE_MARGIN: f64 = 1e-6;

/// Relative rounding allowance of the check (on the sum of the magnitudes of its terms).
const ROUNDING: f64 = 1e-13;

/// A wrench functional in Σb: `force · F + moment · M_0` (moments about the base origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Certificate {
    force: Vec2,
    moment: f64,
}

impl Certificate {
    /// The functional whose scaled form on `scaled` is `y` (forces over `s`, moments about the
    /// contact centroid over `s ℓ`), normalised to a largest component of 1; `None` for a zero
    /// or non-finite `y`.
    pub(super) fn from_scaled(scaled: &ScaledProblem, y: [f64; 3]) -> Option<Self> {
        let moment = y[2] / scaled.length;
        let c = scaled.centroid;
        let force = Vec2::new(y[0] + moment * c.y, y[1] - moment * c.x);
        let size = force.x.abs().max(force.y.abs()).max(moment.abs());
        (size > 0.0 && size.is_finite()).then(|| Self {
            force: force / size,
            moment: moment / size,
        })
    }

    /// The functional in `scaled`'s units (up to the positive factor `s`).
    fn to_scaled(self, scaled: &ScaledProblem) -> [f64; 3] {
        let c = scaled.centroid;
        [
            self.force.x - self.moment * c.y,
            self.force.y + self.moment * c.x,
            self.moment * scaled.length,
        ]
    }

    /// Whether this functional proves `scaled` infeasible, with the phase-1 bound of the module
    /// documentation above [`CERTIFICATE_MARGIN`].
    pub(super) fn proves(self, scaled: &ScaledProblem) -> bool {
        proves_infeasible(scaled, self.to_scaled(scaled))
    }
}

/// Whether the scaled functional `y` proves `scaled` infeasible by more than
/// [`CERTIFICATE_MARGIN`] (see the module documentation); false on non-finite numbers.
pub(super) fn proves_infeasible(scaled: &ScaledProblem, y: [f64; 3]) -> bool {
    let dot = |v: &[f64; 3]| y[0] * v[0] + y[1] * v[1] + y[2] * v[2];
    let rhs = dot(&scaled.eq_rhs);
    // The minimum of y over the contacts' sets, the weights of the phase-1 relaxation and the
    // size of the terms (for the rounding allowance).
    let (mut minimum, mut weights, mut size) = (0.0, 0.0, rhs.abs());
    let mut rolling = scaled.rolling_contacts.iter().peekable();
    for (i, column) in scaled.normal_columns.iter().enumerate() {
        let along = dot(column);
        let (edge, across) = match rolling.next_if(|rc| rc.0 == i) {
            Some(&(_, mu, ref tangent)) => {
                let across = dot(tangent).abs();
                // The phase-1 LP relaxes the friction rows divided by `d`, so `|γ̂| ≤ μ λ̂ + d t`.
                (along - mu * across, friction_row_scale(mu) * across)
            }
            None => (along, 0.0),
        };
        let (lower, upper) = scaled.normal_bounds(i);
        let term = if edge >= 0.0 {
            edge * lower
        } else {
            match upper {
                Some(upper) => edge * upper,
                None => return false,
            }
        };
        minimum += term;
        weights += edge.abs() + across;
        size += term.abs();
    }
    let norm = y[0].abs() + y[1].abs() + y[2].abs();
    let gap = minimum - rhs - ROUNDING * size;
    // Written so that NaN fails.
    gap > CERTIFICATE_MARGIN * (norm + weights)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::equilibrium::fixtures::{held, squeeze};
    use crate::forces::equilibrium::{AssignMethod, ForceAssigner, ForceProblem, ForceStatus};

    /// Two opposed contacts of μ = 0.5 at x = ±0.02 m, pushing at most 5 N, hold at most
    /// 2·μ·5 = 5 N of weight (the friction of both contacts at the limit): 6 N is infeasible,
    /// and the vertical force functional proves it.
    #[test]
    fn vertical_functional_proves_an_overweight_squeeze() {
        let contacts = squeeze(Some(0.5));
        let heavy = ForceProblem {
            weight: Vec2::new(0.0, -6.0),
            ..held(&contacts)
        };
        let mut scaled = ScaledProblem::default();
        scaled.load(&heavy);
        // Scaled row 1 is F_y / s; the contacts must supply +6 N upward, at most 5 N exist: the
        // functional −F_y has minimum −5/s over the contacts against −6/s required.
        let y = [0.0, -1.0, 0.0];
        assert!(proves_infeasible(&scaled, y));
        // 4.9 N is feasible: no functional may prove it infeasible, this one in particular.
        let light = ForceProblem {
            weight: Vec2::new(0.0, -4.9),
            ..held(&contacts)
        };
        scaled.load(&light);
        assert!(!proves_infeasible(&scaled, y));
        assert!(!proves_infeasible(&scaled, [0.0, 1.0, 0.0]));
        // Without a limit every weight can be held (λ grows): the proof needs the limit.
        let unlimited = ForceProblem {
            limit: None,
            ..heavy
        };
        scaled.load(&unlimited);
        assert!(!proves_infeasible(&scaled, y));
    }

    /// Just beyond the boundary (infeasible by less than the margin) the proof is refused, so
    /// the full solve decides.
    #[test]
    fn a_marginal_infeasibility_is_left_to_the_solver() {
        let contacts = squeeze(Some(0.5));
        let problem = ForceProblem {
            weight: Vec2::new(0.0, -5.0 * (1.0 + 1e-9)),
            ..held(&contacts)
        };
        let mut scaled = ScaledProblem::default();
        scaled.load(&problem);
        assert!(!proves_infeasible(&scaled, [0.0, -1.0, 0.0]));
    }

    /// The functional kept in Σb is the same functional in every scaled frame: transported to a
    /// problem whose contacts moved (another centroid and spread) it still proves what the
    /// scaled functional of that frame proves, and a round trip returns it.
    #[test]
    fn transport_keeps_the_functional() {
        let contacts = squeeze(Some(0.5));
        let mut moved = contacts.clone();
        for c in &mut moved {
            c.point += Vec2::new(0.3, -0.1);
        }
        moved[0].point.x += 0.01;
        let a = ForceProblem {
            weight: Vec2::new(0.0, -6.0),
            ..held(&contacts)
        };
        let b = ForceProblem {
            contacts: &moved,
            com: Vec2::new(0.3, -0.1),
            ..a
        };
        let (mut sa, mut sb) = (ScaledProblem::default(), ScaledProblem::default());
        sa.load(&a);
        sb.load(&b);
        let y = [0.2, -1.0, 0.7];
        let cert = Certificate::from_scaled(&sa, y).unwrap();
        let back = cert.to_scaled(&sa);
        let ratio = back[1] / y[1];
        for k in 0..3 {
            assert!((back[k] - ratio * y[k]).abs() < 1e-12, "{back:?} vs {y:?}");
        }
        // The same physical functional (vertical force plus a moment about Σb's origin) in
        // both frames: F_y's coefficient and M_0's are frame-independent.
        let other = Certificate::from_scaled(&sb, cert.to_scaled(&sb)).unwrap();
        assert!(
            (other.force - cert.force).norm() < 1e-12 && (other.moment - cert.moment).abs() < 1e-12
        );
        let vertical = Certificate::from_scaled(&sa, [0.0, -1.0, 0.0]).unwrap();
        assert!(vertical.proves(&sa) && vertical.proves(&sb));
    }

    /// A walk of problems through the feasibility boundary and back (the weight grows past what
    /// friction can hold while the contacts turn and move), solved in order by one assigner and
    /// each by a fresh one, for every method: the same statuses and the same bits, while the
    /// reused certificate proves most infeasible steps before any solve.
    #[test]
    fn a_reused_certificate_changes_the_cost_not_the_answer() {
        let mut proved = 0;
        let mut infeasible = 0;
        for method in [
            AssignMethod::MinNorm,
            AssignMethod::MinMax,
            AssignMethod::MaxMargin,
        ] {
            let mut warm = ForceAssigner::new();
            for step in 0..200 {
                let t = f64::from(step) / 199.0;
                // 0 → 9 N → 0 of weight; at most 5 N can be held.
                let weight = 9.0 * (std::f64::consts::PI * t).sin();
                let mut contacts = squeeze(Some(0.5));
                contacts[0].normal = Vec2::new((0.2 * t).cos(), (0.2 * t).sin());
                contacts[1].point.y += 0.01 * t;
                let problem = ForceProblem {
                    weight: Vec2::new(0.1 * t, -weight),
                    method,
                    ..held(&contacts)
                };
                let mut scaled = ScaledProblem::default();
                scaled.load(&problem);
                let known = warm.certificate.is_some_and(|c| c.proves(&scaled));
                let (mut fw, mut fc) = ([Vec2::zeros(); 2], [Vec2::zeros(); 2]);
                let a = warm.assign(&problem, &mut fw);
                let b = ForceAssigner::new().assign(&problem, &mut fc);
                assert_eq!(a.status, b.status, "{method:?} step {step}");
                let bits = |f: &[Vec2]| {
                    f.iter()
                        .map(|v| (v.x.to_bits(), v.y.to_bits()))
                        .collect::<Vec<_>>()
                };
                assert_eq!(bits(&fw), bits(&fc), "{method:?} step {step}");
                assert_eq!(a.objective.to_bits(), b.objective.to_bits());
                if known {
                    assert_eq!(a.status, ForceStatus::Infeasible);
                    proved += 1;
                }
                infeasible += usize::from(a.status == ForceStatus::Infeasible);
            }
        }
        assert!(infeasible >= 150, "{infeasible}");
        assert!(proved + 30 >= infeasible, "{proved} of {infeasible} proved");
    }
}
