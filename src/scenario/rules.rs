//! The rules of the format that a number can break, each written once (the format's side:
//! `docs/scenario.md#rules-that-depend-on-swept-values`).
//!
//! A [`Rule`] reads some [`Slot`]s of a filled-in grasp ([`Rule::reads`]) and checks them
//! ([`Rule::check`]). The same check serves both cases:
//!
//! * every input constant: it runs once at validation, on the template grasp in which the
//!   constants are filled in; a failure rejects the file (a
//!   [`ScenarioError`](super::ScenarioError), exit 2, with the field path and the value);
//! * some input swept: it runs at each grid point where it decides the point's status.
//!   The rules of the format proper ([`Rule::at_point`] = [`AtPoint::Program`]) are run by
//!   the per-point program and give `invalid_input`; the two geometric ones are the
//!   analysis's own checks and give its statuses (`invalid_curvature` for κo + κf ≤ 0,
//!   `invalid_input` for a fixed base that misses its contact), so the program leaves them
//!   to it.
//!
//! A new rule is a variant here with its inputs, its check and its place in [`Rule::all`].

use super::slots::{ForceBounds, Slot};
use super::spec::{BaseSpec, ContactGeometry, CurvatureSpec, ForceSpec, Scenario, StiffnessSpec};
use crate::model::status::Status;
use crate::model::tolerances::SYMMETRY_TOL;
use crate::model::{BaseMiss, BasePlacement, Grasp, Stiffness};
use nalgebra::DMatrix;

/// A rule of the format, for one finger where it concerns one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Rule {
    /// `object.mass ≥ 0`.
    Mass,
    /// The weight m·g has a finite square (|m·g|² is formed for the equilibrium tolerance).
    Weight,
    /// `tip_radius > 0`.
    TipRadius(usize),
    /// The joint stiffness is symmetric positive definite.
    JointStiffness(usize),
    /// Both prismatic stiffnesses are > 0.
    PrismaticStiffness(usize),
    /// `friction ≥ 0`.
    Friction(usize),
    /// A given force has a finite |f|² (formed for its norm, the tolerances and H).
    ForceSize(usize),
    /// `forces.grip > 0`.
    Grip,
    /// `forces.limit ≥ forces.grip`.
    Limit,
    /// A contact's own `grip > 0`.
    ContactGrip(usize),
    /// A contact's own `limit ≥` its own `grip` (where both are given).
    ContactLimit(usize),
    /// A contact with one own bound and no `push`: its own `limit ≥ forces.grip`, or its own
    /// `grip ≤ forces.limit` (the other bound is the shared one).
    ContactBounds(usize),
    /// A contact's `push > 0`.
    Push(usize),
    /// κo + κf > 0: the surfaces touch at one point (Sec. 3.3).
    Touch(usize),
    /// A fixed base puts the fingertip on its contact (within [`crate::model::TOUCH_TOL`]).
    BaseMeets(usize),
}

/// Who checks a rule whose inputs are swept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AtPoint {
    /// The per-point program (status `invalid_input`).
    Program,
    /// The analysis, which reports this status.
    Analysis(Status),
}

/// How a rule failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Violation {
    /// The rule's message.
    Rule(&'static str),
    /// κo + κf ≤ 0.
    Curvature {
        /// κo (1/m).
        kappa_o: f64,
        /// κf = 1/tip_radius (1/m).
        kappa_f: f64,
    },
    /// The fingertip misses its contact.
    BaseMiss(BaseMiss),
}

/// Symmetric (to rounding) and positive definite: for 2×2 by `s11 > 0` and `det > 0`, for
/// n×n by Cholesky.
pub(crate) fn is_spd(m: &DMatrix<f64>) -> bool {
    let scale = m.amax();
    let n = m.nrows();
    if n != m.ncols() {
        return false;
    }
    let symmetric =
        (0..n).all(|r| (0..r).all(|c| (m[(r, c)] - m[(c, r)]).abs() <= SYMMETRY_TOL * scale));
    if n == 2 {
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        return symmetric && m[(0, 0)] > 0.0 && det > 0.0;
    }
    symmetric && m.clone().cholesky().is_some()
}

impl Rule {
    /// The rules of `scenario`, in the order they are reported: the object, each finger's
    /// values, the force bounds, then each finger's geometry.
    pub fn all(scenario: &Scenario) -> impl Iterator<Item = Rule> + '_ {
        let fingers = scenario.fingers.iter().enumerate();
        let values = fingers.clone().flat_map(|(i, f)| {
            let stiffness = match f.stiffness {
                StiffnessSpec::Joint(_) => Rule::JointStiffness(i),
                StiffnessSpec::Prismatic(_) => Rule::PrismaticStiffness(i),
            };
            let c = &f.contact;
            let friction = c.friction.is_some().then_some(Rule::Friction(i));
            let force = f.force.is_some().then_some(Rule::ForceSize(i));
            let grip = c.grip.is_some().then_some(Rule::ContactGrip(i));
            let limit = (c.grip.is_some() && c.limit.is_some()).then_some(Rule::ContactLimit(i));
            let push = c.push.is_some().then_some(Rule::Push(i));
            [
                Some(Rule::TipRadius(i)),
                Some(stiffness),
                friction,
                force,
                grip,
                limit,
                push,
            ]
        });
        let (forces, shared) = match &scenario.forces {
            ForceSpec::Assign { grip, limit, .. } => (
                [
                    grip.is_some().then_some(Rule::Grip),
                    (grip.is_some() && limit.is_some()).then_some(Rule::Limit),
                ],
                (grip.is_some(), limit.is_some()),
            ),
            _ => ([None, None], (false, false)),
        };
        // A contact's own bound against the shared one it is paired with (after the shared
        // bounds' own rules, so that `forces.limit ≥ forces.grip` is reported first).
        let against_shared = scenario
            .fingers
            .iter()
            .enumerate()
            .filter_map(move |(i, f)| {
                let c = &f.contact;
                let mixed = match (&c.grip, &c.limit) {
                    (None, Some(_)) => shared.0,
                    (Some(_), None) => shared.1,
                    _ => false,
                };
                (c.push.is_none() && mixed).then_some(Rule::ContactBounds(i))
            });
        let geometry = fingers.flat_map(|(i, f)| {
            // A fixed base with given joint values must meet its contact; one whose joint
            // values are solved meets it by construction.
            let fixed = matches!(f.base, BaseSpec::Fixed(_)) && f.solve.is_none();
            [Some(Rule::Touch(i)), fixed.then_some(Rule::BaseMeets(i))]
        });
        [Some(Rule::Mass), Some(Rule::Weight)]
            .into_iter()
            .chain(values)
            .chain(forces)
            .flatten()
            .chain(against_shared)
            .chain(geometry.flatten())
    }

    /// Whether the rule reads the value in `slot`.
    pub fn reads(self, slot: Slot) -> bool {
        use Slot as S;
        match self {
            Rule::Mass => slot == S::Mass,
            Rule::Weight => matches!(slot, S::Mass | S::Gravity(_)),
            Rule::ForceSize(i) => matches!(slot, S::Force(f, _) if f == i),
            Rule::TipRadius(i) => slot == S::TipRadius(i),
            Rule::JointStiffness(i) => matches!(slot, S::Stiffness(f, _) if f == i),
            Rule::PrismaticStiffness(i) => matches!(slot, S::Prismatic(f, _) if f == i),
            Rule::Friction(i) => slot == S::Friction(i),
            Rule::ContactGrip(i) => slot == S::ContactGrip(i),
            Rule::ContactLimit(i) => {
                matches!(slot, S::ContactGrip(f) | S::ContactLimit(f) if f == i)
            }
            Rule::ContactBounds(i) => {
                matches!(slot, S::ContactGrip(f) | S::ContactLimit(f) if f == i)
                    || matches!(slot, S::Grip | S::Limit)
            }
            Rule::Push(i) => slot == S::Push(i),
            Rule::Grip => slot == S::Grip,
            Rule::Limit => matches!(slot, S::Grip | S::Limit),
            Rule::Touch(i) => {
                matches!(slot, S::TipRadius(f) | S::Curvature(f) | S::Radius(f) | S::At(f) if f == i)
            }
            // What `Finger::place` reads: the object pose, the chain, the tip circle, the
            // base and the contact's point and normal (not its curvature).
            Rule::BaseMeets(i) => match slot {
                S::ObjectPose(_) => true,
                S::Offset(f, ..) | S::Q(f, _) | S::Tip(f, _) | S::Base(f, _) | S::Point(f, _) => {
                    f == i
                }
                S::TipRadius(f) | S::Normal(f) | S::At(f) => f == i,
                _ => false,
            },
        }
    }

    /// Whether the rule concerns the force bounds rather than the grasp.
    pub fn on_forces(self) -> bool {
        matches!(self, Rule::Grip | Rule::Limit)
    }

    /// Who checks the rule at a grid point where an input is swept. A contact's own bound
    /// against the shared one is checked where the point's forces are assigned (its inputs are
    /// written in two places, the grasp and the force bounds: `PointEvaluator`).
    pub fn at_point(self) -> AtPoint {
        match self {
            Rule::Touch(_) => AtPoint::Analysis(Status::InvalidCurvature),
            Rule::BaseMeets(_) | Rule::ContactBounds(_) => AtPoint::Analysis(Status::InvalidInput),
            _ => AtPoint::Program,
        }
    }

    /// The slot whose field names the rule in messages.
    pub fn field_slot(self, scenario: &Scenario) -> Slot {
        match self {
            Rule::Mass | Rule::Weight => Slot::Mass,
            Rule::ForceSize(i) => Slot::Force(i, 0),
            Rule::TipRadius(i) => Slot::TipRadius(i),
            Rule::JointStiffness(i) => Slot::Stiffness(i, 0),
            Rule::PrismaticStiffness(i) => Slot::Prismatic(i, 0),
            Rule::Friction(i) => Slot::Friction(i),
            Rule::ContactGrip(i) => Slot::ContactGrip(i),
            Rule::ContactLimit(i) => Slot::ContactLimit(i),
            // The contact's own bound.
            Rule::ContactBounds(i) => match scenario.fingers.get(i).map(|f| &f.contact.limit) {
                Some(Some(_)) => Slot::ContactLimit(i),
                _ => Slot::ContactGrip(i),
            },
            Rule::Push(i) => Slot::Push(i),
            Rule::Grip => Slot::Grip,
            Rule::Limit => Slot::Limit,
            Rule::Touch(i) => match scenario.fingers.get(i).map(|f| &f.contact.geometry) {
                Some(ContactGeometry::At(_) | ContactGeometry::OnPiece { .. }) => Slot::At(i),
                Some(ContactGeometry::Given {
                    curvature: CurvatureSpec::Radius(_),
                    ..
                }) => Slot::Radius(i),
                _ => Slot::Curvature(i),
            },
            Rule::BaseMeets(i) => Slot::Base(i, 0),
        }
    }

    /// Checks the rule on a filled-in grasp and its force bounds. A finger the grasp does
    /// not have fails the rule.
    pub fn check(self, grasp: &Grasp, bounds: &ForceBounds) -> Result<(), Violation> {
        let fail = |msg| Err(Violation::Rule(msg));
        let finger = |i: usize| {
            grasp
                .fingers
                .get(i)
                .ok_or(Violation::Rule("has no finger in this grasp"))
        };
        match self {
            Rule::Mass if grasp.object.mass < 0.0 => fail("must be ≥ 0"),
            Rule::Weight if !grasp.object.weight().norm_squared().is_finite() => fail(
                "is too large: the weight m·g (with object.gravity) has a square that overflows",
            ),
            Rule::TipRadius(i) if finger(i)?.tip_radius <= 0.0 => fail("must be > 0"),
            Rule::TipRadius(i) if !(1.0 / finger(i)?.tip_radius).powi(2).is_finite() => {
                fail("is too small: the curvature 1/tip_radius is too large (its square overflows)")
            }
            Rule::ForceSize(i) if !finger(i)?.force.norm_squared().is_finite() => {
                fail("is too large: |force|² overflows")
            }
            Rule::JointStiffness(i) => match &finger(i)?.stiffness {
                Stiffness::Joint(m) if !is_spd(m) => fail("must be symmetric positive definite"),
                _ => Ok(()),
            },
            Rule::PrismaticStiffness(i) => match &finger(i)?.stiffness {
                Stiffness::AtContact(s) if s[0] <= 0.0 || s[1] <= 0.0 => fail("must be > 0"),
                _ => Ok(()),
            },
            Rule::Friction(i) if finger(i)?.contact.friction.is_some_and(|mu| mu < 0.0) => {
                fail("must be ≥ 0")
            }
            Rule::ContactGrip(i) if finger(i)?.contact.bounds.grip.is_some_and(|g| g <= 0.0) => {
                fail("must be > 0")
            }
            Rule::ContactLimit(i) => {
                let b = finger(i)?.contact.bounds;
                match (b.grip, b.limit) {
                    // A `push` overrides both, so they need not agree.
                    (Some(g), Some(l)) if l < g && b.push.is_none() => {
                        fail("must be ≥ this contact's grip")
                    }
                    _ => Ok(()),
                }
            }
            Rule::ContactBounds(i) => match finger(i)?
                .contact
                .bounds
                .against_shared(bounds.grip, bounds.limit)
            {
                Some(problem) => fail(problem),
                None => Ok(()),
            },
            Rule::Push(i) if finger(i)?.contact.bounds.push.is_some_and(|p| p <= 0.0) => {
                fail("must be > 0 (a clamp's set normal push, N)")
            }
            Rule::Grip if bounds.grip <= 0.0 => fail("must be > 0"),
            Rule::Limit if bounds.limit.is_some_and(|l| l < bounds.grip) => fail("must be ≥ grip"),
            Rule::Touch(i) => {
                let f = finger(i)?;
                let contact = f.contact_frame(&grasp.object.pose);
                if contact.curvature_ok() {
                    Ok(())
                } else {
                    Err(Violation::Curvature {
                        kappa_o: contact.kappa_o,
                        kappa_f: contact.kappa_f,
                    })
                }
            }
            Rule::BaseMeets(i) => {
                let f = finger(i)?;
                if !matches!(f.base(), Some(BasePlacement::Fixed(_))) {
                    return Ok(());
                }
                let contact = f.contact_frame(&grasp.object.pose);
                f.base_pose(&contact)
                    .map(|_| ())
                    .map_err(Violation::BaseMiss)
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn example(stiffness: &str, extra: &str) -> Scenario {
        let text = format!(
            r#"name = "t"
{extra}
[[finger]]
name = "a"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = "r"
stiffness = {stiffness}
force = [1, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = 100
mode = "rolling"
friction = 0.5
[sweep]
r = {{ values = [0.005, -0.005, 0.001] }}
"#
        );
        Scenario::from_toml(&text).unwrap()
    }

    #[test]
    fn the_list_follows_the_scenario() {
        let s = example("[1, 1]", "");
        assert_eq!(
            Rule::all(&s).collect::<Vec<_>>(),
            vec![
                Rule::Mass,
                Rule::Weight,
                Rule::TipRadius(0),
                Rule::JointStiffness(0),
                Rule::Friction(0),
                Rule::ForceSize(0),
                Rule::Touch(0)
            ]
        );
    }

    #[test]
    fn inputs() {
        assert!(Rule::Touch(0).reads(Slot::TipRadius(0)));
        assert!(Rule::Touch(0).reads(Slot::Radius(0)));
        assert!(!Rule::Touch(0).reads(Slot::Radius(1)));
        assert!(Rule::BaseMeets(1).reads(Slot::ObjectPose(2)));
        assert!(!Rule::BaseMeets(1).reads(Slot::Curvature(1)));
        assert!(Rule::Limit.reads(Slot::Grip));
        assert!(Rule::Limit.on_forces() && !Rule::Mass.on_forces());
        assert_eq!(
            Rule::Touch(0).at_point(),
            AtPoint::Analysis(Status::InvalidCurvature)
        );
        assert_eq!(Rule::Mass.at_point(), AtPoint::Program);
    }

    #[test]
    fn checks_on_a_grasp() {
        let s = example("[1, 1]", "");
        let mut g = s.empty_grasp();
        let mut vars = [0.005];
        s.instantiate(Some(&vars), &mut g).unwrap();
        let b = ForceBounds::default();
        for rule in Rule::all(&s) {
            assert_eq!(rule.check(&g, &b), Ok(()), "{rule:?}");
        }
        vars[0] = -0.005;
        s.instantiate(Some(&vars), &mut g).unwrap_err();
        assert_eq!(
            Rule::TipRadius(0).check(&g, &b),
            Err(Violation::Rule("must be > 0"))
        );
        // κf = 1/0.001 = 1000 with κo = 100: they touch; with κo = -2000 they do not.
        vars[0] = 0.001;
        s.instantiate(Some(&vars), &mut g).unwrap();
        g.fingers[0].contact.kappa_o = -2000.0;
        assert_eq!(
            Rule::Touch(0).check(&g, &b),
            Err(Violation::Curvature {
                kappa_o: -2000.0,
                kappa_f: 1000.0
            })
        );
        g.fingers[0].stiffness =
            Stiffness::Joint(DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.2, 1.0]));
        assert!(
            Rule::JointStiffness(0).check(&g, &b).is_err(),
            "not symmetric"
        );
        assert!(Rule::Friction(3).check(&g, &b).is_err(), "no such finger");
        let bounds = ForceBounds {
            grip: 2.0,
            limit: Some(1.0),
        };
        assert!(Rule::Limit.check(&g, &bounds).is_err());
        assert!(Rule::Grip.check(&g, &bounds).is_ok());
    }

    /// A rule's declared inputs are complete: changing any value it does not read leaves
    /// its outcome alone (for the two geometric rules, whose inputs are the subtle ones).
    #[test]
    fn values_a_rule_does_not_read_do_not_change_it() {
        let text = r#"name = "t"
[object]
pose = ["0.001*b", 0, 0]
[sweep]
b = { values = [0] }
[[finger]]
name = "a"
joints = [{ q = "pi/4" }, { q = "pi/2", offset = [0.03, 0, 0] }]
tip = [0.03, 0]
base = ["b", 0, 0]
tip_radius = 0.005
stiffness = [1, 1]
force = [3, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = 100
mode = "rolling"
friction = 0.5
"#;
        let s = Scenario::from_toml(text).unwrap();
        let mut g = s.empty_grasp();
        s.instantiate(Some(&[0.0]), &mut g).unwrap();
        // Move the fixed base to where the derived one would be: then it meets its contact.
        let f = g.fingers[0].clone();
        let contact = f.contact_frame(&g.object.pose);
        let chain = f.chain().unwrap().clone();
        let derived = crate::model::Finger {
            body: crate::model::Body::Chain {
                chain: chain.clone(),
                base: BasePlacement::Derived {
                    angle: crate::math::geometry::Angle::ZERO,
                },
            },
            ..f
        };
        g.fingers[0].body = crate::model::Body::Chain {
            chain,
            base: BasePlacement::Fixed(derived.base_pose(&contact).unwrap()),
        };
        let b = ForceBounds::default();
        let mut slots = Vec::new();
        s.fields(|field| {
            if let crate::scenario::Field::Num(slot, _) = field {
                slots.push(slot);
            }
        });
        for rule in [Rule::BaseMeets(0), Rule::Touch(0)] {
            let before = rule.check(&g, &b);
            assert_eq!(before, Ok(()), "{rule:?}");
            let mut changed_by_an_input = false;
            for &slot in &slots {
                let mut g2 = g.clone();
                let mut b2 = b;
                slot.write(&mut g2, &mut b2, -1000.0).unwrap();
                let after = rule.check(&g2, &b2);
                if rule.reads(slot) {
                    changed_by_an_input |= after != before;
                } else {
                    assert_eq!(after, before, "{rule:?} changed by {slot:?}");
                }
            }
            assert!(changed_by_an_input, "{rule:?} reads something");
        }
    }

    #[test]
    fn spd() {
        let m = |n: usize, v: &[f64]| DMatrix::from_row_slice(n, n, v);
        assert!(is_spd(&m(2, &[2.0, 0.5, 0.5, 1.0])));
        assert!(!is_spd(&m(2, &[1.0, 2.0, 2.0, 1.0])));
        assert!(!is_spd(&m(2, &[-1.0, 0.0, 0.0, 1.0])));
        assert!(!is_spd(&DMatrix::zeros(2, 2)));
        assert!(is_spd(&m(
            3,
            &[2.0, 0.5, 0.0, 0.5, 1.0, 0.1, 0.0, 0.1, 1.0]
        )));
        assert!(!is_spd(&m(
            3,
            &[1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        )));
        assert!(!is_spd(&DMatrix::zeros(2, 3)));
    }
}
