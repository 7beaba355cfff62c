//! Checking: that a problem is well formed before it is solved ([`ForceProblem::validate`]), and
//! that an answer satisfies every constraint in SI units before it is returned as `Ok`
//! ([`verify`]): equilibrium residual, grip and limit, friction cones and normality of sliding
//! forces, each to [`VERIFY_TOL`] relative, far inside the caller's 1e-9 tolerances.

use super::{ForceProblem, VERIFY_TOL};
use crate::geometry::{cross, perp, Vec2};
use thiserror::Error;

/// Why a [`ForceProblem`] is malformed (as opposed to infeasible).
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum ForceInputError {
    /// The problem has no contact.
    #[error("a force assignment needs at least one contact")]
    NoContacts,
    /// A contact's point, normal or friction coefficient is NaN or infinite.
    #[error("contact {contact}: point, normal or friction is not finite")]
    NonFiniteContact {
        /// Index of the contact.
        contact: usize,
    },
    /// A contact normal is not a unit vector (to 1e-9).
    #[error("contact {contact}: the normal has length {length}, not 1")]
    NotUnitNormal {
        /// Index of the contact.
        contact: usize,
        /// Its length.
        length: f64,
    },
    /// A friction coefficient is negative.
    #[error("contact {contact}: friction coefficient {friction} is negative")]
    NegativeFriction {
        /// Index of the contact.
        contact: usize,
        /// The coefficient.
        friction: f64,
    },
    /// `origin`, `com`, `weight`, `grip` or `limit` is NaN or infinite.
    #[error("{field} is not finite")]
    NonFinite {
        /// Name of the field.
        field: &'static str,
    },
    /// `grip` is negative.
    #[error("grip {0} is negative")]
    NegativeGrip(f64),
}

impl ForceProblem<'_> {
    /// Checks that the data are well formed: at least one contact, finite numbers, unit normals,
    /// `μ ≥ 0` and `grip ≥ 0`. [`ForceAssigner::assign`](super::ForceAssigner::assign) answers
    /// a malformed problem with [`ForceStatus::NumericalFailure`](super::ForceStatus::NumericalFailure);
    /// call this first for a precise message.
    ///
    /// # Errors
    /// The first problem found, as a [`ForceInputError`].
    pub fn validate(&self) -> Result<(), ForceInputError> {
        if self.contacts.is_empty() {
            return Err(ForceInputError::NoContacts);
        }
        for (contact, c) in self.contacts.iter().enumerate() {
            let finite = c.point.iter().chain(c.normal.iter()).all(|v| v.is_finite())
                && c.friction.is_none_or(f64::is_finite)
                && c.grip.is_none_or(f64::is_finite)
                && c.limit.is_none_or(f64::is_finite);
            if !finite {
                return Err(ForceInputError::NonFiniteContact { contact });
            }
            let length = c.normal.norm();
            if (length - 1.0).abs() > 1e-9 {
                return Err(ForceInputError::NotUnitNormal { contact, length });
            }
            if let Some(friction) = c.friction.filter(|&mu| mu < 0.0) {
                return Err(ForceInputError::NegativeFriction { contact, friction });
            }
            if let Some(grip) = c.grip.filter(|&g| g < 0.0) {
                return Err(ForceInputError::NegativeGrip(grip));
            }
        }
        let vectors = [
            ("origin", self.origin),
            ("com", self.com),
            ("weight", self.weight),
        ];
        for (field, v) in vectors {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(ForceInputError::NonFinite { field });
            }
        }
        if !self.grip.is_finite() {
            return Err(ForceInputError::NonFinite { field: "grip" });
        }
        if self.grip < 0.0 {
            return Err(ForceInputError::NegativeGrip(self.grip));
        }
        if !self.limit.is_none_or(f64::is_finite) {
            return Err(ForceInputError::NonFinite { field: "limit" });
        }
        Ok(())
    }
}

/// Checks the SI-unit answer against the constraints with [`VERIFY_TOL`].
pub(super) fn verify(problem: &ForceProblem<'_>, lambda: &[f64], forces: &[Vec2]) -> bool {
    let weight = problem.weight;
    let mut net_force = -weight;
    let mut net_moment = -cross(problem.com - problem.origin, weight);
    let mut total = weight.norm();
    let mut force_scale = problem
        .contacts
        .iter()
        .fold(problem.grip, |m, c| m.max(c.grip_in(problem)))
        .max(weight.norm());
    for ((contact, f), &l) in problem.contacts.iter().zip(forces).zip(lambda) {
        if !(f.x.is_finite() && f.y.is_finite() && l.is_finite()) {
            return false;
        }
        net_force += f;
        net_moment += cross(contact.point - problem.origin, *f);
        total += f.norm();
        force_scale = force_scale.max(l);
    }
    let bound_tol = VERIFY_TOL * force_scale;
    let residual = net_force
        .x
        .abs()
        .max(net_force.y.abs())
        .max(net_moment.abs());
    if residual > VERIFY_TOL * total.max(1.0) {
        return false;
    }
    problem
        .contacts
        .iter()
        .zip(forces)
        .zip(lambda)
        .all(|((contact, f), &l)| {
            let tangent = perp(contact.normal);
            let (f_n, f_t, size) = (f.dot(&contact.normal), f.dot(&tangent), f.norm());
            let in_bounds = l >= contact.grip_in(problem) - bound_tol
                && contact
                    .limit_in(problem)
                    .is_none_or(|limit| l <= limit + bound_tol);
            let in_cone = match contact.friction {
                Some(mu) => f_t.abs() <= mu * f_n + VERIFY_TOL * size && f_n >= -VERIFY_TOL * size,
                None => f_t.abs() <= VERIFY_TOL * size,
            };
            in_bounds && in_cone
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium::fixtures::{held, lifted, squeeze};

    #[test]
    fn validate_names_the_problem() {
        let mut contacts = squeeze(Some(0.5));
        contacts[0].normal = Vec2::new(2.0, 0.0);
        let bad = held(&contacts).validate();
        assert_eq!(
            bad,
            Err(ForceInputError::NotUnitNormal {
                contact: 0,
                length: 2.0
            })
        );
        contacts[0].normal = Vec2::new(1.0, 0.0);
        contacts[1].friction = Some(-0.1);
        let bad = held(&contacts).validate();
        assert_eq!(
            bad,
            Err(ForceInputError::NegativeFriction {
                contact: 1,
                friction: -0.1
            })
        );
        let good = squeeze(Some(0.5));
        let p = held(&good);
        assert_eq!(
            ForceProblem { grip: -1.0, ..p }.validate(),
            Err(ForceInputError::NegativeGrip(-1.0))
        );
        let bad = ForceProblem {
            limit: Some(f64::NAN),
            ..p
        };
        assert_eq!(
            bad.validate(),
            Err(ForceInputError::NonFinite { field: "limit" })
        );
        assert_eq!(p.validate(), Ok(()));
    }

    /// The forces of [`lifted`] at λ = 2 N pass; an imbalance of 1e-9 N, a friction cone too
    /// narrow for them, λ below the grip or a NaN fail.
    #[test]
    fn verify_rejects_what_breaks_a_constraint() {
        let contacts = squeeze(Some(0.5));
        let p = lifted(&contacts);
        let lambda = [2.0, 2.0];
        let forces = [Vec2::new(2.0, -1.0), Vec2::new(-2.0, -1.0)];
        assert!(verify(&p, &lambda, &forces));
        let unbalanced = [Vec2::new(2.0, -1.0 + 1e-9), forces[1]];
        assert!(!verify(&p, &lambda, &unbalanced));
        let narrow = squeeze(Some(0.4));
        assert!(!verify(
            &ForceProblem {
                contacts: &narrow,
                ..p
            },
            &lambda,
            &forces
        ));
        assert!(!verify(&ForceProblem { grip: 2.5, ..p }, &lambda, &forces));
        assert!(!verify(&p, &[2.0, f64::NAN], &forces));
    }
}
