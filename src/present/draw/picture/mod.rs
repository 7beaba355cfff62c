//! The picture model: a pure function from an evaluated grasp to drawing primitives in model
//! coordinates (the base frame Σb, metres), independent of any output format.
//!
//! Every size in the picture (joint circles, arrow heads, the length of the longest force
//! arrow, the curvature arcs, the displacement amplitude) is a fixed fraction of the grasp's
//! size `L`: the diameter of the set of the object origin, the centre of gravity, the
//! contacts, the finger bases and joints and the fingertip circles (a diameter, so that a
//! grasp and the same grasp turned get the same sizes). The picture therefore
//! looks the same for a 1 mm and a 1 m grasp.
//!
//! **Displacement amplitude.** The object is displaced along eigenvector K by `ε = A·v_K`
//! (Eq. 10: `^bA_o(ε) = ^bA_o · A_trans([x, y]) · A_rot(ζ)`, v_K in the initial object frame),
//! with `A` chosen so that the point of the outline (or the contact) that moves most moves by
//! [`DISPLACEMENT`]`·L`. The picture shows the shape of the mode, not a physical magnitude.
//!
//! **Object outline.** Without a shape the object is drawn as a short arc of the local
//! curvature κo at each contact (Eq. 13's arc, half-length [`ARC`]`·L`, at most 1.2 rad of
//! turn). The outline is built in Σo by [`object_outline`]; an object shape's closed boundary
//! polyline takes the place of the arcs there, and everything downstream (the nominal and the
//! displaced outline) works on it unchanged.
//!
//! Forces are drawn **on the object**: `c_i = −f_i` (`docs/scenario.md#forces`), from the contact
//! into the object, the largest [`FORCE`]`·L` long, and the weight `m g` at the centre of
//! gravity on the same scale. The friction cone `|γ| ≤ μ λ` of a rolling
//! contact is drawn where μ is given (a rolling contact without `friction` has no cone to draw).
//!
//! **Failed fingers** ([`Failure`]) are drawn in the warning colour: with their chain where it
//! exists (`joint_limit`, `collision`, a failed check of their own), else as their fixed base,
//! their contact and the fingertip circle they were asked to reach. **Centre of rotation**
//! ([`centre_of_rotation`]): the point of the object whose first-order motion under the mode
//! drawn is zero, marked where it lies in the view. The **contact table** ([`Table`]) gives
//! per finger `s`, the contact point in Σb (mm), the normal force λ = f·n (N) and its state.
//! Labels are placed last, in picture coordinates ([`super::labels`]).
//!
//! **Nothing non-finite.** A primitive with a non-finite coordinate (what an overflow upstream
//! would leave) is left out of the picture and a caption line names what was left out; caption
//! numbers that are not finite read "not finite". So no SVG holds a NaN or an infinity.

mod caption;
mod compose;
mod fingers;

use super::labels::{self, Wish};
use crate::analysis::{Analysis, Invalid};
use crate::math::geometry::{arc_offset, perp, unit, Pose, Vec2, Vec3};
use crate::mechanics::chain::JointType;
use crate::mechanics::contact::ContactMode;
use crate::model::status::Status;
use crate::model::{BasePlacement, Finger, Grasp};
use crate::present::report::mode_name;
pub use caption::sci;
use caption::*;
pub use compose::picture_with_shape;
pub use fingers::failures;
use fingers::*;

/// Largest displacement of the displaced outline, as a fraction of the grasp size.
pub const DISPLACEMENT: f64 = 0.07;
/// Half-length of a curvature arc at a contact, as a fraction of the grasp size.
pub const ARC: f64 = 0.12;
/// Length of the largest force arrow, as a fraction of the grasp size.
pub const FORCE: f64 = 0.12;
/// Length of the edges of a friction cone, as a fraction of the grasp size.
pub const CONE: f64 = 0.08;
/// Radius of a revolute-joint circle, as a fraction of the grasp size.
pub const JOINT: f64 = 0.012;
/// Smallest sweep of the rotation arrow (rad), so that a small rotation still shows its sense.
pub const MIN_ROTATION_SWEEP: f64 = 40.0 * std::f64::consts::PI / 180.0;

/// What a primitive shows; the writer gives each role its colour and stroke.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// The object's outline (or its curvature arcs).
    Object,
    /// The object displaced along the chosen eigenvector (dashed).
    Displaced,
    /// The arrows of the object frame Σo and their labels.
    ObjectFrame,
    /// The centre of gravity.
    Com,
    /// A finger's links.
    Link,
    /// A finger's base block.
    Base,
    /// A revolute joint (circle).
    Joint,
    /// A prismatic joint (slider sleeve).
    Slider,
    /// The fingertip circle.
    Tip,
    /// The friction cone of a rolling contact.
    Cone,
    /// A contact force on the object.
    Force,
    /// The contact point.
    Contact,
    /// The arrows of the displacement (rotation arc, translation of the origin).
    Motion,
    /// A text label (finger names, axis names).
    Label,
    /// The base and links of a finger that failed (warning colour), and the contact it was
    /// to touch where it has no chain.
    Failed,
    /// The fingertip circle a finger without a chain was asked to reach (dashed, warning
    /// colour), and the line from its base to it.
    Target,
    /// The centre of rotation of the mode drawn (the point that does not move).
    Centre,
    /// The stretch of outline a contact may move over under `[select] robust`'s tolerances
    /// (a broad translucent band along the outline).
    Tolerance,
}

/// A geometric primitive in model coordinates (Σb, m).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An open or closed polyline (a closed one may be filled).
    Polyline {
        /// The vertices.
        points: Vec<Vec2>,
        /// Whether the last vertex joins the first.
        closed: bool,
    },
    /// A circle.
    Circle {
        /// Centre.
        centre: Vec2,
        /// Radius (m).
        radius: f64,
    },
    /// A polyline ending in an arrow head at its last vertex.
    Arrow {
        /// The vertices, tail first.
        points: Vec<Vec2>,
        /// Length of the head (m).
        head: f64,
    },
    /// A text anchored (centred) at a point.
    Text {
        /// Anchor.
        at: Vec2,
        /// The text.
        text: String,
    },
}

/// One primitive with its role.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// What it shows.
    pub role: Role,
    /// Where it is.
    pub shape: Shape,
}

impl Item {
    /// The item moved rigidly by `pose` (points mapped, radii and head lengths kept).
    pub fn transformed(&self, pose: &Pose) -> Item {
        let map = |v: &[Vec2]| v.iter().map(|p| pose.apply(*p)).collect::<Vec<_>>();
        let shape = match &self.shape {
            Shape::Polyline { points, closed } => Shape::Polyline {
                points: map(points),
                closed: *closed,
            },
            Shape::Circle { centre, radius } => Shape::Circle {
                centre: pose.apply(*centre),
                radius: *radius,
            },
            Shape::Arrow { points, head } => Shape::Arrow {
                points: map(points),
                head: *head,
            },
            Shape::Text { at, text } => Shape::Text {
                at: pose.apply(*at),
                text: text.clone(),
            },
        };
        Item {
            role: self.role,
            shape,
        }
    }

    /// Whether every number of the item (points, radius, head length) is finite.
    pub fn is_finite(&self) -> bool {
        let all = |v: &[Vec2]| v.iter().all(|p| p.x.is_finite() && p.y.is_finite());
        match &self.shape {
            Shape::Polyline { points, .. } => all(points),
            Shape::Arrow { points, head } => all(points) && head.is_finite(),
            Shape::Circle { centre, radius } => all(&[*centre]) && radius.is_finite(),
            Shape::Text { at, .. } => all(&[*at]),
        }
    }

    /// The model points that bound the item (a circle by its four extremes). Text labels
    /// and the centre-of-rotation marker add none: the view is fitted to the drawing alone,
    /// labels are then placed in it ([`super::labels`]), and the centre is drawn only where
    /// it lies in that view.
    pub(crate) fn extent(&self, out: &mut Vec<Vec2>) {
        if self.role == Role::Centre {
            return;
        }
        match &self.shape {
            Shape::Polyline { points, .. } | Shape::Arrow { points, .. } => {
                out.extend_from_slice(points)
            }
            Shape::Circle { centre, radius } => {
                for d in [
                    Vec2::new(1.0, 0.0),
                    Vec2::new(-1.0, 0.0),
                    Vec2::new(0.0, 1.0),
                    Vec2::new(0.0, -1.0),
                ] {
                    out.push(centre + d * *radius);
                }
            }
            Shape::Text { .. } => {}
        }
    }
}

/// The object's outline in Σo: the pieces to draw (curvature arcs, or one closed boundary).
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    /// Polylines in Σo.
    pub pieces: Vec<Vec<Vec2>>,
    /// Whether each piece is closed.
    pub closed: bool,
}

/// Which eigenvector the displaced outline follows: K in 1..=3 (1 = the smallest eigenvalue).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModeIndex(u8);

/// A mode index outside 1..=3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--mode {given} is outside 1..3 (1 is the eigenvector of the smallest eigenvalue)")]
pub struct ModeIndexError {
    /// The value given.
    pub given: u64,
}

impl ModeIndex {
    /// The weakest mode, K = 1.
    pub const WEAKEST: ModeIndex = ModeIndex(1);

    /// Mode `k` (1-based), checked to lie in 1..=3.
    pub fn new(k: u64) -> Result<Self, ModeIndexError> {
        match k {
            1..=3 => Ok(ModeIndex(k as u8)),
            _ => Err(ModeIndexError { given: k }),
        }
    }

    /// K (1-based).
    pub fn get(self) -> usize {
        self.0 as usize
    }
}

/// What the caption needs besides the analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct PointInfo {
    /// Scenario name.
    pub name: String,
    /// Grid index (for `--set`, the grid point whose other values were used).
    pub index: u64,
    /// How the caption names the point: `grid point N`, `best-list rank R (from grid point N)`,
    /// `point set by --set`.
    pub place: String,
    /// `(variable, value)` of the grid point, in declaration order.
    pub values: Vec<(String, String)>,
    /// Finger names, in scenario order.
    pub fingers: Vec<String>,
    /// Whether the scenario ranks points (`[select]`): the caption then gives the weighted
    /// λ_min that the ranking uses.
    pub ranked: bool,
    /// Each finger's contact location `s` on the outline (`at`, as a fraction of the
    /// perimeter in [0, 1)), where the contact is placed by `at`; empty or `None` otherwise.
    pub s: Vec<Option<f64>>,
    /// What the point evaluator knows of each finger's failure (see [`Failure`]); empty or
    /// `None` for a finger that no planning check failed. The picture adds what the analysis
    /// itself says (a fixed base that misses its contact, a finger's own failed check).
    pub failures: Vec<Option<Failure>>,
}

/// Why a finger is drawn in the warning colour, and whether it has a chain to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// Its contact lies on a sharp corner of the outline: no normal, nothing built.
    Corner,
    /// A fixed hand's inverse kinematics found no joint values: the target tip-circle
    /// centre is `distance` (m) from the finger's first joint.
    Unreachable {
        /// Distance from the first joint to the target tip-circle centre (m).
        distance: f64,
    },
    /// A fixed hand's inverse kinematics has a continuum of solutions: nothing built.
    IkSingular,
    /// A fixed hand whose joint values were not solved, because the point stopped at an
    /// earlier check (another finger's `corner`): nothing built, through no fault of its own.
    NotSolved,
    /// The joint values are not known at this point (a fixed hand's inverse kinematics
    /// was not solved; what the analysis alone can tell).
    NoJointValues,
    /// Its fixed base does not put the fingertip on the contact (`invalid_input`).
    BaseMiss {
        /// How far the fingertip-circle centre is from where it must be (m).
        distance: f64,
    },
    /// A joint value, given or solved, is outside its `limits`; the chain is built.
    JointLimit,
    /// Its chain or tip circle collides ([`crate::mechanics::collision::check`]); the chain is built.
    Collision(crate::mechanics::collision::Collision),
    /// Its own check of the analysis failed (status `singular`, `finger_unstable`,
    /// `invalid_curvature`, `force_not_normal`, `outside_friction_cone`); the chain is built.
    Check(Status),
}

impl Failure {
    /// Whether the finger's chain exists (is drawn) at this failure.
    pub fn built(&self) -> bool {
        matches!(
            self,
            Failure::JointLimit | Failure::Collision(_) | Failure::Check(_)
        )
    }

    /// The status word of the failure (the table's last column).
    pub fn word(&self) -> &'static str {
        match self {
            Failure::Corner => "corner",
            Failure::Unreachable { .. } => "unreachable",
            Failure::IkSingular => "singular",
            Failure::NotSolved | Failure::NoJointValues => "not built",
            Failure::BaseMiss { .. } => "invalid_input",
            Failure::JointLimit => "joint_limit",
            Failure::Collision(_) => "collision",
            Failure::Check(s) => s.as_str(),
        }
    }

    /// Why, in words, for the caption (`names`: the finger names, for a collision of two).
    pub fn describe(&self, names: &[String]) -> String {
        let name = |i: usize| {
            names
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("finger[{i}]"))
        };
        match self {
            Failure::Corner => {
                "its contact is on a sharp corner of the outline (no normal); nothing built"
                    .to_owned()
            }
            Failure::Unreachable { distance } => format!(
                "unreachable: no joint values put its tip circle on the target (dashed), {} from its first joint",
                mm(*distance)
            ),
            Failure::IkSingular => {
                "singular: the inverse kinematics has a continuum of solutions; nothing built"
                    .to_owned()
            }
            Failure::NotSolved => {
                "not built: its joint values were not solved (the point stopped at an earlier check)"
                    .to_owned()
            }
            Failure::NoJointValues => "not built: its joint values are not known here".to_owned(),
            Failure::BaseMiss { distance } => format!(
                "invalid_input: its fixed base misses the target (dashed) by {}",
                mm(*distance)
            ),
            Failure::JointLimit => "joint_limit: a joint value is outside its `limits`".to_owned(),
            Failure::Collision(c) => match *c {
                // Segment k ≥ 1 runs from joint k to joint k + 1 (the tip centre after the
                // last): link k. Segment 0 is the base's offset to joint 1.
                crate::mechanics::collision::Collision::Link { segment, depth, .. } => {
                    let what = match segment {
                        0 => "the offset from its base to joint 1".to_owned(),
                        k => format!("its link {k}"),
                    };
                    format!("collision: {what} enters the object by {}", mm(depth))
                }
                crate::mechanics::collision::Collision::Tip { overlap, .. } => format!(
                    "collision: its tip circle overlaps the object by {} away from the contact",
                    mm(overlap)
                ),
                crate::mechanics::collision::Collision::Tips {
                    first,
                    second,
                    overlap,
                } => format!(
                    "collision: the tip circles of {} and {} overlap by {}",
                    name(first),
                    name(second),
                    mm(overlap)
                ),
            },
            Failure::Check(s) => format!("{s}: its own check failed"),
        }
    }
}

/// The centre of rotation of the mode drawn: the point of the object that does not move
/// under the small displacement ε = t·v, v = [x, y, ζ] (first order, so independent of t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Centre {
    /// The point (Σb, m), and whether it lies inside the drawing's box (then it is marked).
    Point {
        /// Where it is (Σb, m).
        at: Vec2,
        /// Whether it is inside the view (and drawn).
        in_view: bool,
    },
    /// ζ = 0, or the centre lies more than [`FAR_CENTRE`] grasp sizes away: a translation
    /// of the object along `direction` (Σb, rad).
    Translation {
        /// The direction of the motion (Σb, rad).
        direction: f64,
    },
}

/// Beyond this many grasp sizes from the object origin a centre of rotation is reported as a
/// translation (its position is then dominated by rounding in ζ).
pub const FAR_CENTRE: f64 = 1e6;

/// The centre of rotation of mode `v` (see [`Centre`]) for an object at `object`: with the
/// displacement of Eq. (10), a point q of Σo moves (to first order) by `[x, y] + ζ Ω q`
/// (in the initial object frame), which is zero at `q = (−y, x)/ζ`; that point in Σb is
/// `object · q`. `None` where v is not finite; `size` is the grasp size L.
pub fn centre_of_rotation(object: &Pose, v: Vec3, size: f64) -> Option<Centre> {
    if !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()) {
        return None;
    }
    let shift = Vec2::new(v.x, v.y);
    if v.z == 0.0 || shift.norm() > FAR_CENTRE * size * v.z.abs() {
        let d = object.apply_dir(shift);
        return (d.norm() > 0.0).then(|| Centre::Translation {
            direction: d.y.atan2(d.x),
        });
    }
    let q = Vec2::new(-v.y, v.x) / v.z;
    let at = object.apply(q);
    (at.x.is_finite() && at.y.is_finite()).then_some(Centre::Point { at, in_view: false })
}

/// The contact table of the caption: a header and one row per finger.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// The column names.
    pub header: Vec<String>,
    /// The rows, in finger order.
    pub rows: Vec<TableRow>,
}

impl Table {
    /// The caption lines it takes (its header and rows; none when empty).
    pub fn lines(&self) -> usize {
        if self.header.is_empty() {
            0
        } else {
            1 + self.rows.len()
        }
    }
}

/// One finger's row of the contact table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TableRow {
    /// The cells, as the header names them.
    pub cells: Vec<String>,
    /// Whether the finger failed (the row is in the warning colour).
    pub failed: bool,
}

/// The displacement shown by the dashed outline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Displacement {
    /// K.
    pub mode: ModeIndex,
    /// λ_K.
    pub eigenvalue: f64,
    /// The unit eigenvector v_K over `[x, y, ζ]` (sign rule of [`crate::analysis`]).
    pub vector: Vec3,
    /// The amplitude A: the object is drawn at `ε = A·v_K`.
    pub amplitude: f64,
}

/// The picture of one grasp: primitives in Σb, drawn in order, and the caption lines.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    /// The primitives, back to front.
    pub items: Vec<Item>,
    /// Caption lines, top to bottom.
    pub caption: Vec<String>,
    /// The grasp size L (m) that every picture size derives from.
    pub size: f64,
    /// Force per metre of arrow (N/m), when a force is drawn.
    pub force_scale: Option<f64>,
    /// The displacement drawn, when H has eigenvectors.
    pub displacement: Option<Displacement>,
    /// The centre of rotation of the displacement drawn, where it is defined.
    pub centre: Option<Centre>,
    /// The contact table below the caption.
    pub table: Table,
}

impl Picture {
    /// The model points that bound the picture.
    pub fn extent(&self) -> Vec<Vec2> {
        let mut out = Vec::new();
        for item in &self.items {
            item.extent(&mut out);
        }
        out
    }

    /// The items of one role.
    pub fn of_role(&self, role: Role) -> impl Iterator<Item = &Item> {
        self.items.iter().filter(move |i| i.role == role)
    }
}

/// A finger's drawn geometry in Σb.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerGeometry {
    /// The base pose.
    pub base: Pose,
    /// Each joint's frame before its motion (a revolute joint's centre, a slider's sleeve),
    /// n entries.
    pub joints: Vec<(JointType, Pose)>,
    /// The link polyline: base, then per joint its frame and its moved frame, then the tip
    /// centre.
    pub links: Vec<Vec2>,
    /// Centre of the fingertip circle Σkf.
    pub tip_centre: Vec2,
    /// Fingertip radius.
    pub tip_radius: f64,
    /// Contact point.
    pub contact: Vec2,
    /// The object's outward normal at the contact.
    pub normal: Vec2,
    /// A locator: drawn as a pin (its tip circle and a fixed-ground mark behind it), without
    /// base, links or joints (`joints` is empty, `links` the tip centre alone).
    pub pin: bool,
}

/// The geometry of `finger` (any number of joints) placed at the grasp (`None` when a fixed
/// base misses its contact).
pub fn finger_geometry(finger: &Finger, object: &Pose) -> Option<FingerGeometry> {
    let contact = finger.contact_frame(object);
    if finger.is_locator() {
        let tip_centre = contact.p_kf();
        return Some(FingerGeometry {
            base: Pose::with_axis(tip_centre, contact.theta, contact.n),
            joints: Vec::new(),
            links: vec![tip_centre],
            tip_centre,
            tip_radius: finger.tip_radius,
            contact: contact.p,
            normal: contact.n,
            pin: true,
        });
    }
    let kin = finger.place(&contact).ok()?;
    let n = kin.len();
    let mut links = Vec::with_capacity(2 * n + 2);
    links.push(kin.base.p);
    for (j, frame) in kin.frames.iter().enumerate() {
        links.push(frame.p);
        links.push(kin.moved_frame(j).p);
    }
    links.push(kin.p_kf);
    Some(FingerGeometry {
        base: kin.base,
        joints: kin
            .kinds
            .iter()
            .copied()
            .zip(kin.frames.iter().copied())
            .collect(),
        links,
        tip_centre: kin.p_kf,
        tip_radius: finger.tip_radius,
        contact: contact.p,
        normal: contact.n,
        pin: false,
    })
}

/// The fingertip circle of a finger or a locator.
fn tip_circle(g: &FingerGeometry) -> Item {
    Item {
        role: Role::Tip,
        shape: Shape::Circle {
            centre: g.tip_centre,
            radius: g.tip_radius,
        },
    }
}

/// A locator as a pin: a stem from its tip centre away from the object to a ground line across
/// the normal with three hatch strokes, its label beyond, and its tip circle.
fn pin(items: &mut Vec<Item>, g: &FingerGeometry, size: f64) -> (Vec2, Vec2) {
    let push = |items: &mut Vec<Item>, role, shape| items.push(Item { role, shape });
    let (n, t) = (g.normal, perp(g.normal));
    let ground = g.tip_centre + n * (g.tip_radius + 0.03 * size);
    let half = 0.03 * size;
    push(
        items,
        Role::Base,
        Shape::Polyline {
            points: vec![g.tip_centre + n * g.tip_radius, ground],
            closed: false,
        },
    );
    push(
        items,
        Role::Base,
        Shape::Polyline {
            points: vec![ground - t * half, ground + t * half],
            closed: false,
        },
    );
    for k in [-1.0, 0.0, 1.0] {
        let from = ground + t * (k * 0.8 * half);
        push(
            items,
            Role::Base,
            Shape::Polyline {
                points: vec![from, from + (n - t) * (0.35 * half)],
                closed: false,
            },
        );
    }
    items.push(tip_circle(g));
    // The label's wish: it names the tip, beside the ground mark.
    (g.tip_centre, ground + n * (0.03 * size) + t * half)
}

/// The grasp size L: the diameter (largest distance between two points) of the object origin,
/// the centre of gravity, and each finger's base, joints, contact and fingertip circle.
pub fn grasp_size(grasp: &Grasp, fingers: &[Option<FingerGeometry>]) -> f64 {
    let mut pts = vec![grasp.object.pose.p, grasp.object.com_b()];
    for (finger, g) in grasp.fingers.iter().zip(fingers) {
        match g {
            Some(g) => {
                pts.extend_from_slice(&g.links);
                pts.push(g.contact);
                for d in [Vec2::new(1.0, 1.0), Vec2::new(-1.0, -1.0)] {
                    pts.push(g.tip_centre + d * g.tip_radius);
                }
            }
            None => {
                // The contact, the target tip circle and a fixed base (see `draw_unbuilt`).
                let c = finger.contact_frame(&grasp.object.pose);
                pts.push(c.p);
                if c.p_kf().x.is_finite() && c.p_kf().y.is_finite() {
                    for d in [Vec2::new(1.0, 1.0), Vec2::new(-1.0, -1.0)] {
                        pts.push(c.p_kf() + d * finger.tip_radius);
                    }
                }
                if let Some(BasePlacement::Fixed(b)) = finger.base() {
                    pts.push(b.p);
                }
            }
        }
    }
    // The diameter of the point set: unlike a box, it does not change when the grasp turns.
    let mut d = 0.0f64;
    for (i, a) in pts.iter().enumerate() {
        for b in &pts[i + 1..] {
            d = d.max((a - b).norm());
        }
    }
    if d > 0.0 && d.is_finite() {
        d
    } else {
        1e-3
    }
}

/// The smallest box around `pts`.
pub fn bounds(pts: &[Vec2]) -> (Vec2, Vec2) {
    let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
    let mut hi = -lo;
    for p in pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// The object's outline in Σo: without a shape, an arc of the local curvature at each contact
/// (see the module header).
pub fn object_outline(grasp: &Grasp, size: f64) -> Outline {
    const N: usize = 32;
    let pieces = grasp
        .fingers
        .iter()
        .map(|f| {
            let c = &f.contact;
            let k = c.kappa_o;
            let mut half = ARC * size;
            if k != 0.0 {
                half = half.min(1.2 / k.abs());
            }
            let frame = Pose::oriented(c.point, c.normal);
            (0..=N)
                .map(|i| {
                    let s = -half + 2.0 * half * i as f64 / N as f64;
                    frame.apply(arc_offset(k, s))
                })
                .collect()
        })
        .collect();
    Outline {
        pieces,
        closed: false,
    }
}

/// The displaced object pose `^bA_o · A_trans([x, y]) · A_rot(ζ)` at `ε` (Eq. 10).
pub fn displaced_pose(object: &Pose, eps: Vec3) -> Pose {
    object
        .compose(&Pose::trans(Vec2::new(eps.x, eps.y)))
        .compose(&Pose::rot(eps.z))
}

/// Builds the picture of an evaluated grasp: `analysis` is the result for `grasp` (its forces
/// are the forces drawn), `mode` the eigenvector of the displaced outline. The object is drawn
/// as arcs at its contacts; [`picture_with_shape`] draws an `[object.shape]` instead.
pub fn picture(grasp: &Grasp, analysis: &Analysis, info: &PointInfo, mode: ModeIndex) -> Picture {
    picture_with_shape(grasp, analysis, info, mode, None)
}

/// Number of `s` samples of a shape's boundary polyline (plus every junction of its pieces).
pub const SHAPE_SAMPLES: usize = 256;

#[cfg(test)]
mod tests;
