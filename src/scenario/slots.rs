//! The one description of where each number of a scenario goes in a concrete grasp.
//!
//! [`Scenario::fields`] visits every field of the validated scenario once, as a
//! [`Field`]: a number ([`Param`]) with its [`Slot`] in the [`Grasp`] (or in the
//! [`ForceBounds`] of `[forces]`), or a finger's contact mode. Everything that has to
//! touch every field derives from this walk: whether a sweep variable is used
//! ([`Scenario::uses_var`]), the general instantiation ([`Scenario::instantiate`]) and the
//! compiled per-point program ([`Scenario::compile`]). [`Slot::write`] is the single place
//! a value is stored (and converted: a `radius` becomes κo = 1/radius), for constants and
//! swept values alike.
//!
//! Adding a numeric field means: a [`Slot`] variant, its arm in [`Slot::field`] and
//! [`Slot::write`], and one line in [`Scenario::fields`]. The structure a slot writes into
//! (which base, which stiffness form, the joint types) is set by [`Scenario::shape_into`].

use super::errors::FieldPath;
use super::spec::{
    BaseSpec, ContactGeometry, CurvatureSpec, ForceMethod, ForceSpec, Inertia, ModeSpec, Param,
    Scenario, StiffnessSpec,
};
use crate::math::geometry::{reduce_angle, Angle, Pose, Vec2};
use crate::mechanics::chain::{Chain, Joint};
use crate::mechanics::contact::ContactMode;
use crate::model::{BasePlacement, Body, Contact, ContactBounds, Finger, Grasp, Object, Stiffness};
use nalgebra::DMatrix;

/// The bounds of an equilibrium force assignment at one point (`[forces]`, N).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ForceBounds {
    /// Minimum normal push.
    pub grip: f64,
    /// Maximum normal push, when given.
    pub limit: Option<f64>,
}

/// Where a number of the scenario goes. Indices are finger `i`, joint `j` and the
/// component `k` of an array field (`[x, y, angle]`, a matrix by rows).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Slot {
    /// `object.pose[k]`.
    ObjectPose(usize),
    /// `object.mass`.
    Mass,
    /// `object.com[k]`.
    Com(usize),
    /// `object.gravity[k]`.
    Gravity(usize),
    /// Component `k` of joint `j`'s offset, finger `i`.
    Offset(usize, usize, usize),
    /// Joint `j`'s value, finger `i`.
    Q(usize, usize),
    /// `tip[k]`, finger `i`.
    Tip(usize, usize),
    /// `tip_radius`, finger `i`.
    TipRadius(usize),
    /// `base_angle`, finger `i`.
    BaseAngle(usize),
    /// `base[k]`, finger `i`.
    Base(usize, usize),
    /// Entry `k` (by rows, `k = r·n + c`) of the n×n joint stiffness, finger `i`.
    Stiffness(usize, usize),
    /// `stiffness.prismatic[k]`, finger `i`.
    Prismatic(usize, usize),
    /// `force[k]`, finger `i`.
    Force(usize, usize),
    /// `contact.point[k]`, finger `i`.
    Point(usize, usize),
    /// `contact.normal`, finger `i`.
    Normal(usize),
    /// `contact.curvature`, finger `i`.
    Curvature(usize),
    /// `contact.radius`, finger `i` (stored as κo = 1/radius).
    Radius(usize),
    /// `contact.friction`, finger `i`.
    Friction(usize),
    /// `contact.grip`, finger `i`: the contact's own minimum normal push.
    ContactGrip(usize),
    /// `contact.limit`, finger `i`: the contact's own maximum normal push.
    ContactLimit(usize),
    /// `contact.push`, finger `i`: the contact's set normal push (a clamp).
    Push(usize),
    /// `contact.at`, finger `i`: the arc-length fraction on the outline, or the fraction `t`
    /// of a piece's or an edge's length (`at = { piece | edge = K, t }`). Not stored by
    /// [`Slot::write`]: the program places the contact from it after the slot writes
    /// (`program.rs`, `place_at`).
    At(usize),
    /// Bound `k` (0 lo, 1 hi) of joint `j`'s range in `limits`, finger `i`. Not stored by
    /// [`Slot::write`]: the hand solve of the program reads it (`program.rs`).
    JointLimit(usize, usize, usize),
    /// `forces.grip`.
    Grip,
    /// `forces.limit`.
    Limit,
}

/// The rule every number of a scenario keeps, constant or swept: its square is finite
/// (|v| ≤ √f64::MAX ≈ 1.34e154). The model squares and multiplies its inputs (|f|², m·g, the
/// terms of H); a value past this bound makes an infinity that the checks then compare
/// against (a tolerance of `1e-9·|f|` is no tolerance when |f| is infinite).
pub(crate) fn has_finite_square(v: f64) -> bool {
    (v * v).is_finite()
}

/// The message of [`has_finite_square`].
pub(crate) const TOO_LARGE: &str =
    "is too large: its square overflows (the model squares its numbers; |value| must be ≤ 1.3e154)";

/// A radius whose curvature 1/radius breaks [`has_finite_square`].
const TOO_SMALL_RADIUS: &str =
    "is too small: the curvature 1/radius is too large (its square overflows)";

/// Why [`Slot::write`] could not store a value.
const NO_SUCH_FINGER: &str = "has no place in this grasp (a grasp from another scenario?)";

impl Slot {
    /// The finger the slot belongs to.
    pub fn finger(self) -> Option<usize> {
        use Slot::*;
        match self {
            ObjectPose(_) | Mass | Com(_) | Gravity(_) | Grip | Limit => None,
            Offset(i, ..)
            | Q(i, _)
            | Tip(i, _)
            | TipRadius(i)
            | BaseAngle(i)
            | Base(i, _)
            | Stiffness(i, _)
            | Prismatic(i, _)
            | Force(i, _)
            | Point(i, _)
            | Normal(i)
            | Curvature(i)
            | Radius(i)
            | Friction(i)
            | ContactGrip(i)
            | ContactLimit(i)
            | Push(i)
            | At(i)
            | JointLimit(i, ..) => Some(i),
        }
    }

    /// Whether the slot is one of `[forces]` (written into [`ForceBounds`]).
    pub fn is_force_bound(self) -> bool {
        matches!(self, Slot::Grip | Slot::Limit)
    }

    /// The field, for messages.
    pub fn field(self) -> FieldPath {
        use Slot::*;
        let top = FieldPath::top;
        let finger = FieldPath::finger;
        match self {
            ObjectPose(_) => top("object.pose"),
            Mass => top("object.mass"),
            Com(_) => top("object.com"),
            Gravity(_) => top("object.gravity"),
            Grip => top("forces.grip"),
            Limit => top("forces.limit"),
            Offset(i, j, _) => FieldPath::joint(i, j, "offset"),
            Q(i, j) => FieldPath::joint(i, j, "q"),
            Tip(i, _) => finger(i, "tip"),
            TipRadius(i) => finger(i, "tip_radius"),
            BaseAngle(i) => finger(i, "base_angle"),
            Base(i, _) => finger(i, "base"),
            Stiffness(i, _) => finger(i, "stiffness"),
            Prismatic(i, _) => finger(i, "stiffness.prismatic"),
            Force(i, _) => finger(i, "force"),
            Point(i, _) => finger(i, "contact.point"),
            Normal(i) => finger(i, "contact.normal"),
            Curvature(i) => finger(i, "contact.curvature"),
            Radius(i) => finger(i, "contact.radius"),
            Friction(i) => finger(i, "contact.friction"),
            ContactGrip(i) => finger(i, "contact.grip"),
            ContactLimit(i) => finger(i, "contact.limit"),
            Push(i) => finger(i, "contact.push"),
            At(i) => finger(i, "contact.at"),
            JointLimit(i, ..) => finger(i, "limits"),
        }
    }

    /// Stores `v` in its place in `grasp` or `bounds`, whose structure was set by
    /// [`Scenario::shape_into`]. The one conversion rule (a radius must not be 0) is
    /// checked here; every other rule is in `rules.rs`.
    #[inline]
    pub fn write(
        self,
        grasp: &mut Grasp,
        bounds: &mut ForceBounds,
        v: f64,
    ) -> Result<(), &'static str> {
        use Slot::*;
        if !has_finite_square(v) {
            return Err(TOO_LARGE);
        }
        let object = &mut grasp.object;
        let fingers = &mut grasp.fingers[..];
        match self {
            ObjectPose(k) => set_pose(&mut object.pose, k, v),
            Mass => object.mass = v,
            Com(k) => object.com[k.min(1)] = v,
            Gravity(k) => object.gravity[k.min(1)] = v,
            Grip => bounds.grip = v,
            Limit => bounds.limit = Some(v),
            Offset(i, j, k) => {
                let joint = chain(fingers, i)?
                    .joints_mut()
                    .get_mut(j)
                    .ok_or(NO_SUCH_FINGER)?;
                set_pose(&mut joint.offset, k, v)
            }
            Q(i, j) => {
                chain(fingers, i)?
                    .joints_mut()
                    .get_mut(j)
                    .ok_or(NO_SUCH_FINGER)?
                    .q = v
            }
            Tip(i, k) => chain(fingers, i)?.tip_mut()[k.min(1)] = v,
            TipRadius(i) => finger(fingers, i)?.tip_radius = v,
            BaseAngle(i) => {
                if let Body::Chain { base, .. } = &mut finger(fingers, i)?.body {
                    *base = BasePlacement::Derived {
                        angle: Angle::new(angle(v)),
                    };
                }
            }
            Base(i, k) => {
                if let Body::Chain {
                    base: BasePlacement::Fixed(pose),
                    ..
                } = &mut finger(fingers, i)?.body
                {
                    set_pose(pose, k, v);
                }
            }
            Stiffness(i, k) => {
                if let crate::model::Stiffness::Joint(m) = &mut finger(fingers, i)?.stiffness {
                    let n = m.nrows();
                    if k >= n * m.ncols() {
                        return Err(NO_SUCH_FINGER);
                    }
                    m[(k / n, k % n)] = v;
                }
            }
            Prismatic(i, k) => {
                if let crate::model::Stiffness::AtContact(s) = &mut finger(fingers, i)?.stiffness {
                    s[k.min(1)] = v;
                }
            }
            Force(i, k) => finger(fingers, i)?.force[k.min(1)] = v,
            Point(i, k) => finger(fingers, i)?.contact.point[k.min(1)] = v,
            // The angle used (its cosine and sine) and the one reported are the same: see
            // [`angle`].
            Normal(i) => finger(fingers, i)?.contact.normal = Angle::new(angle(v)),
            Curvature(i) => finger(fingers, i)?.contact.kappa_o = v,
            Radius(i) => {
                if v == 0.0 {
                    return Err("must not be 0 (use curvature = 0 for a flat surface)");
                }
                if !has_finite_square(1.0 / v) {
                    return Err(TOO_SMALL_RADIUS);
                }
                finger(fingers, i)?.contact.kappa_o = 1.0 / v;
            }
            Friction(i) => finger(fingers, i)?.contact.friction = Some(v),
            ContactGrip(i) => finger(fingers, i)?.contact.bounds.grip = Some(v),
            ContactLimit(i) => finger(fingers, i)?.contact.bounds.limit = Some(v),
            Push(i) => finger(fingers, i)?.contact.bounds.push = Some(v),
            At(i) | JointLimit(i, ..) => {
                finger(fingers, i)?;
            }
        }
        Ok(())
    }
}

/// Finger `i`, which a grasp from another scenario may not have.
#[inline]
fn finger(fingers: &mut [Finger], i: usize) -> Result<&mut Finger, &'static str> {
    fingers.get_mut(i).ok_or(NO_SUCH_FINGER)
}

/// Finger `i`'s chain (a locator has none).
#[inline]
fn chain(fingers: &mut [Finger], i: usize) -> Result<&mut Chain, &'static str> {
    finger(fingers, i)?.chain_mut().ok_or(NO_SUCH_FINGER)
}

/// An angle of the scenario as it is used and reported: one of more than two turns
/// (|v| > 4π) reduced exactly into (−π, π] ([`reduce_angle`]) once, here. (The outputs wrap
/// angles into (−π, π] by a `rem_euclid` with a rounded 2π, which is exact to a few ulps within
/// two turns but 4e-5 rad off at 1e12 rad, where the normal reported was not the one used.)
#[inline]
fn angle(v: f64) -> f64 {
    if v.abs() > 4.0 * std::f64::consts::PI {
        reduce_angle(v)
    } else {
        v
    }
}

/// Component `k` of a pose `[x, y, angle]` (the angle as [`angle`] says).
#[inline]
fn set_pose(pose: &mut Pose, k: usize, v: f64) {
    match k {
        0 => pose.p.x = v,
        1 => pose.p.y = v,
        _ => *pose = Pose::at(pose.p, angle(v)),
    }
}

/// One field of a scenario, as visited by [`Scenario::fields`].
#[derive(Clone, Copy, Debug)]
pub enum Field<'a> {
    /// A number and where it goes.
    Num(Slot, &'a Param),
    /// The contact mode of finger `finger`.
    Mode {
        /// The finger.
        finger: usize,
        /// Its mode.
        mode: ModeSpec,
    },
}

impl Scenario {
    /// Visits every field of the scenario once, in file order (object, fingers, forces).
    /// See the module documentation.
    pub fn fields<'a>(&'a self, mut visit: impl FnMut(Field<'a>)) {
        let mut num = |slot: Slot, p: &'a Param| visit(Field::Num(slot, p));
        let o = &self.object;
        (0..3).for_each(|k| num(Slot::ObjectPose(k), &o.pose[k]));
        num(Slot::Mass, &o.mass);
        (0..2).for_each(|k| num(Slot::Com(k), &o.com[k]));
        (0..2).for_each(|k| num(Slot::Gravity(k), &o.gravity[k]));
        for (i, f) in self.fingers.iter().enumerate() {
            for (j, js) in f.joints.iter().enumerate() {
                (0..3).for_each(|k| num(Slot::Offset(i, j, k), &js.offset[k]));
                if let Some(q) = &js.q {
                    num(Slot::Q(i, j), q);
                }
            }
            // A locator has no chain: no tip, no base.
            if !f.locator {
                (0..2).for_each(|k| num(Slot::Tip(i, k), &f.tip[k]));
            }
            num(Slot::TipRadius(i), &f.tip_radius);
            match &f.base {
                _ if f.locator => {}
                BaseSpec::Derived(a) => num(Slot::BaseAngle(i), a),
                BaseSpec::Fixed(b) => (0..3).for_each(|k| num(Slot::Base(i, k), &b[k])),
            }
            match &f.stiffness {
                StiffnessSpec::Joint(s) => s
                    .iter()
                    .enumerate()
                    .for_each(|(k, p)| num(Slot::Stiffness(i, k), p)),
                StiffnessSpec::Prismatic(s) => {
                    (0..2).for_each(|k| num(Slot::Prismatic(i, k), &s[k]))
                }
            }
            if let Some(force) = &f.force {
                (0..2).for_each(|k| num(Slot::Force(i, k), &force[k]));
            }
            let c = &f.contact;
            match &c.geometry {
                ContactGeometry::Given {
                    point,
                    normal,
                    curvature,
                } => {
                    (0..2).for_each(|k| num(Slot::Point(i, k), &point[k]));
                    num(Slot::Normal(i), normal);
                    match curvature {
                        CurvatureSpec::Curvature(k) => num(Slot::Curvature(i), k),
                        CurvatureSpec::Radius(r) => num(Slot::Radius(i), r),
                    }
                }
                ContactGeometry::At(s) => num(Slot::At(i), s),
                ContactGeometry::OnPiece { t, .. } => num(Slot::At(i), t),
            }
            if let Some(mu) = &c.friction {
                num(Slot::Friction(i), mu);
            }
            for (slot, v) in [
                (Slot::ContactGrip(i), &c.grip),
                (Slot::ContactLimit(i), &c.limit),
                (Slot::Push(i), &c.push),
            ] {
                if let Some(v) = v {
                    num(slot, v);
                }
            }
            for (j, row) in f.limits.iter().flatten().enumerate() {
                (0..2).for_each(|k| num(Slot::JointLimit(i, j, k), &row[k]));
            }
        }
        if let ForceSpec::Assign { grip, limit, .. } = &self.forces {
            if let Some(grip) = grip {
                num(Slot::Grip, grip);
            }
            if let Some(l) = limit {
                num(Slot::Limit, l);
            }
        }
        for (i, f) in self.fingers.iter().enumerate() {
            visit(Field::Mode {
                finger: i,
                mode: f.contact.mode,
            });
        }
    }

    /// Whether anything depends on sweep variable `k`.
    pub fn uses_var(&self, k: usize) -> bool {
        let mut used = false;
        self.fields(|field| {
            used |= match field {
                Field::Num(_, p) => p.uses(k),
                Field::Mode { mode, .. } => mode == ModeSpec::Var(k),
            }
        });
        let in_shape = self
            .object
            .shape
            .as_ref()
            .and_then(|s| s.swept.as_ref())
            .is_some_and(|values| values.iter().any(|p| p.uses(k)));
        let in_inertia = matches!(&self.object.inertia, Some(Inertia::Swept(e)) if e.uses_var(k));
        used || in_shape || in_inertia || self.fingers.iter().any(|f| f.branch_var == Some(k))
    }

    /// The parameter in `slot`, if the scenario has that field.
    pub fn param(&self, slot: Slot) -> Option<&Param> {
        let mut found = None;
        self.fields(|field| {
            if let Field::Num(s, p) = field {
                if s == slot {
                    found = Some(p);
                }
            }
        });
        found
    }

    /// The force-assignment method, when forces are assigned.
    pub fn assign_method(&self) -> Option<ForceMethod> {
        match &self.forces {
            ForceSpec::Given => None,
            ForceSpec::Assign { method, .. } => Some(*method),
        }
    }

    /// A grasp with this scenario's structure (finger count, joint types, base and
    /// stiffness forms, whether friction is given, fixed modes) and every number zero; see
    /// [`Scenario::instantiate`].
    pub fn empty_grasp(&self) -> Grasp {
        let mut g = Grasp {
            object: Object {
                pose: Pose::IDENTITY,
                mass: 0.0,
                com: Vec2::zeros(),
                gravity: Vec2::zeros(),
            },
            fingers: Vec::with_capacity(self.fingers.len()),
        };
        self.shape_into(&mut g);
        g
    }

    /// Gives `out` this scenario's structure (see [`Scenario::empty_grasp`]) in place,
    /// resetting every number a slot writes; allocates only where the structure differs (the
    /// finger count, a finger's joint count or stiffness form).
    pub fn shape_into(&self, out: &mut Grasp) {
        out.fingers.truncate(self.fingers.len());
        for (i, spec) in self.fingers.iter().enumerate() {
            let n = spec.joints.len();
            let stiffness = match spec.stiffness {
                StiffnessSpec::Joint(_) => Stiffness::Joint(DMatrix::zeros(n, n)),
                StiffnessSpec::Prismatic(_) => Stiffness::AtContact([0.0; 2]),
            };
            let base = match spec.base {
                BaseSpec::Derived(_) => BasePlacement::Derived { angle: Angle::ZERO },
                BaseSpec::Fixed(_) => BasePlacement::Fixed(Pose::IDENTITY),
            };
            let contact = Contact {
                point: Vec2::zeros(),
                normal: Angle::ZERO,
                kappa_o: 0.0,
                mode: match spec.contact.mode {
                    ModeSpec::Fixed(m) => m,
                    ModeSpec::Var(_) => ContactMode::Sliding,
                },
                friction: spec.contact.friction.as_ref().map(|_| 0.0),
                bounds: ContactBounds::default(),
            };
            let same_body = out.fingers.get(i).is_some_and(|f| match f.chain() {
                None => spec.locator,
                Some(chain) => {
                    !spec.locator
                        && chain.len() == n
                        && chain
                            .joints()
                            .iter()
                            .zip(&spec.joints)
                            .all(|(a, b)| a.kind == b.kind)
                }
            });
            if !same_body {
                let body = if spec.locator {
                    Body::Locator
                } else {
                    let joints = spec
                        .joints
                        .iter()
                        .map(|js| Joint {
                            kind: js.kind,
                            offset: Pose::IDENTITY,
                            q: 0.0,
                        })
                        .collect();
                    // A validated finger has n ≥ 2 joints; a hand-built spec of fewer gets two
                    // revolute ones (its slots then name what they cannot store).
                    let chain = Chain::new(joints, Vec2::zeros()).unwrap_or_default();
                    Body::Chain { chain, base }
                };
                let finger = Finger {
                    body,
                    tip_radius: 1.0,
                    stiffness: stiffness.clone(),
                    force: Vec2::zeros(),
                    contact,
                };
                match out.fingers.get_mut(i) {
                    Some(f) => *f = finger,
                    None => out.fingers.push(finger),
                }
            }
            let Some(f) = out.fingers.get_mut(i) else {
                continue;
            };
            if let Body::Chain { chain, base: b } = &mut f.body {
                chain.joints_mut().iter_mut().for_each(|j| {
                    j.offset = Pose::IDENTITY;
                    j.q = 0.0;
                });
                *chain.tip_mut() = Vec2::zeros();
                *b = base;
            }
            f.tip_radius = 1.0;
            match (&mut f.stiffness, &stiffness) {
                (Stiffness::Joint(m), Stiffness::Joint(z)) if m.shape() == z.shape() => m.fill(0.0),
                (s, _) => *s = stiffness,
            }
            f.force = Vec2::zeros();
            f.contact = contact;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    const TWO_FINGERS: &str = r#"
name = "t"
[object]
mass = "m"
[sweep]
m = { values = [0, 1] }
mode = { values = ["sliding", "rolling"] }
unused = { values = [1] }
[forces]
assign = "min_max"
grip = 1
limit = "3 + m"
[[finger]]
name = "a"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [[1, 0], [0, 2]]
[finger.contact]
point = [0.02, 0]
normal = 0
radius = 0.01
mode = "mode"
friction = 0.5
[[finger]]
name = "b"
joints = [{ q = 1, type = "prismatic" }, { q = 2, offset = [0.03, 0, 0] }]
tip = [0.03, 0]
tip_radius = 0.005
stiffness = { prismatic = [100, 200] }
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = 100
mode = "sliding"
"#;

    fn scenario() -> Scenario {
        Scenario::from_toml(TWO_FINGERS).unwrap()
    }

    #[test]
    fn every_slot_is_visited_once() {
        let s = scenario();
        let mut slots = Vec::new();
        let mut modes = 0;
        s.fields(|f| match f {
            Field::Num(slot, _) => slots.push(slot),
            Field::Mode { .. } => modes += 1,
        });
        // object 3 + 1 + 2 + 2; finger a: joints 2×4, tip 2, tip_radius, base_angle,
        // stiffness 4, force 0 (assigned), point 2, normal, radius, friction; finger b the
        // same with prismatic 2 and curvature, no friction; forces 2.
        assert_eq!(
            slots.len(),
            8 + (8 + 2 + 1 + 1 + 4 + 2 + 1 + 1 + 1) + (8 + 2 + 1 + 1 + 2 + 2 + 1 + 1) + 2
        );
        assert_eq!(modes, 2);
        let mut unique = slots.clone();
        unique.sort_by_key(|s| format!("{s:?}"));
        unique.dedup();
        assert_eq!(unique.len(), slots.len());
        assert!(slots.contains(&Slot::Radius(0)) && slots.contains(&Slot::Prismatic(1, 1)));
    }

    #[test]
    fn used_variables_follow_the_fields() {
        let s = scenario();
        assert!(s.uses_var(0), "mass and limit use m");
        assert!(s.uses_var(1), "a mode variable is used by its contact");
        assert!(!s.uses_var(2));
        assert_eq!(
            s.warnings,
            vec!["sweep variable `unused` is not used by any value"]
        );
        assert_eq!(s.param(Slot::Mass).map(Param::is_constant), Some(false));
        assert_eq!(s.param(Slot::Force(0, 0)), None);
    }

    #[test]
    fn slots_name_their_fields() {
        assert_eq!(Slot::Q(1, 0).field().to_string(), "finger[1].joints[0].q");
        assert_eq!(
            Slot::Radius(0).field().to_string(),
            "finger[0].contact.radius"
        );
        assert_eq!(Slot::Limit.field().to_string(), "forces.limit");
        assert!(Slot::Grip.is_force_bound() && !Slot::Mass.is_force_bound());
        assert_eq!(Slot::Stiffness(3, 2).finger(), Some(3));
    }

    #[test]
    fn writes_go_to_their_place_and_a_zero_radius_is_refused() {
        let s = scenario();
        let mut g = s.empty_grasp();
        let mut b = ForceBounds::default();
        Slot::Stiffness(0, 1).write(&mut g, &mut b, 0.5).unwrap();
        assert_eq!(
            g.fingers[0].stiffness,
            Stiffness::Joint(DMatrix::from_row_slice(2, 2, &[0.0, 0.5, 0.0, 0.0]))
        );
        Slot::Radius(0).write(&mut g, &mut b, 0.01).unwrap();
        assert_eq!(g.fingers[0].contact.kappa_o, 100.0);
        assert!(Slot::Radius(0).write(&mut g, &mut b, 0.0).is_err());
        Slot::ObjectPose(2).write(&mut g, &mut b, 0.5).unwrap();
        assert_eq!(g.object.pose, Pose::new(0.0, 0.0, 0.5));
        Slot::Limit.write(&mut g, &mut b, 4.0).unwrap();
        assert_eq!(b.limit, Some(4.0));
        assert!(
            Slot::Tip(7, 0).write(&mut g, &mut b, 1.0).is_err(),
            "no finger 7"
        );
    }

    #[test]
    fn the_shape_follows_the_spec() {
        let s = scenario();
        let g = s.empty_grasp();
        assert_eq!(g.fingers.len(), 2);
        assert_eq!(g.fingers[0].contact.friction, Some(0.0));
        assert_eq!(g.fingers[1].contact.friction, None);
        assert_eq!(
            g.fingers[1].chain().unwrap().joints()[0].kind,
            crate::mechanics::chain::JointType::Prismatic
        );
        assert!(matches!(g.fingers[1].stiffness, Stiffness::AtContact(_)));
    }
}
