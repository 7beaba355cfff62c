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

use super::labels::{self, Wish};
use crate::analysis::{Analysis, Invalid};
use crate::math::geometry::{arc_offset, perp, unit, Pose, Vec2, Vec3};
use crate::mechanics::chain::JointType;
use crate::mechanics::contact::ContactMode;
use crate::model::status::Status;
use crate::model::{BasePlacement, Finger, Grasp};
use crate::present::report::mode_name;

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
                crate::mechanics::collision::Collision::Link { segment, depth, .. } => format!(
                    "collision: its link {} enters the object by {}",
                    segment + 1,
                    mm(depth)
                ),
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
    push(
        items,
        Role::Tip,
        Shape::Circle {
            centre: g.tip_centre,
            radius: g.tip_radius,
        },
    );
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

/// [`picture`], with the object drawn as the closed boundary of its outline where one is
/// given (`[object.shape]`, in Σo).
///
/// Drawing order, back to front: the object (filled where it is a closed outline), its frame
/// and centre of gravity; the fingers (a failed one in the warning colour, one without a
/// chain as its base and the target it was to reach); friction cones and forces; the
/// displaced outline and its motion arrows, over everything drawn so far; the centre of
/// rotation; the contact dots (where the hardware goes); the labels, placed last
/// ([`super::labels`]).
pub fn picture_with_shape(
    grasp: &Grasp,
    analysis: &Analysis,
    info: &PointInfo,
    mode: ModeIndex,
    shape: Option<&crate::mechanics::shape::Outline>,
) -> Picture {
    let object = grasp.object.pose;
    let failures = failures(grasp, analysis, info);
    let geometry: Vec<Option<FingerGeometry>> = grasp
        .fingers
        .iter()
        .zip(&failures)
        .map(|(f, failure)| match failure {
            Some(x) if !x.built() => None,
            _ => finger_geometry(f, &object),
        })
        .collect();
    let size = grasp_size(grasp, &geometry);
    let outline = match shape {
        Some(shape) => Outline {
            pieces: vec![shape.polyline(SHAPE_SAMPLES)],
            closed: true,
        },
        None => object_outline(grasp, size),
    };
    let mut items = Vec::new();
    let mut wishes = Vec::new();
    let push = |items: &mut Vec<Item>, role, shape| items.push(Item { role, shape });

    let displacement = analysis.eigen.and_then(|e| {
        let v = e.vector(mode.get() - 1);
        let reach = outline
            .pieces
            .iter()
            .flatten()
            .chain(std::iter::once(&grasp.object.com))
            .map(|q| (Vec2::new(v.x, v.y) + perp(*q) * v.z).norm())
            .fold(0.0f64, f64::max);
        (reach > 0.0 && reach.is_finite()).then(|| Displacement {
            mode,
            eigenvalue: e.values[mode.get() - 1],
            vector: v,
            amplitude: DISPLACEMENT * size / reach,
        })
    });

    // The object: outline, frame, centre of gravity.
    for piece in &outline.pieces {
        push(
            &mut items,
            Role::Object,
            Shape::Polyline {
                points: piece.iter().map(|q| object.apply(*q)).collect(),
                closed: outline.closed,
            },
        );
    }
    let axis = 0.08 * size;
    for (dir, name) in [(Vec2::new(1.0, 0.0), "xₒ"), (Vec2::new(0.0, 1.0), "yₒ")] {
        let tip = object.apply(dir * axis);
        push(
            &mut items,
            Role::ObjectFrame,
            Shape::Arrow {
                points: vec![object.p, tip],
                head: 0.025 * size,
            },
        );
        wishes.push(Wish {
            text: name.to_owned(),
            names: tip,
            preferred: object.apply(dir * axis + perp(dir) * (0.035 * size)),
        });
    }
    push(
        &mut items,
        Role::Com,
        Shape::Circle {
            centre: grasp.object.com_b(),
            radius: 0.012 * size,
        },
    );

    // The fingers: the finger labels are placed before the axis names.
    let mut finger_wishes = Vec::new();
    for (i, (finger, g)) in grasp.fingers.iter().zip(&geometry).enumerate() {
        let failed = failures[i].is_some();
        let wish = match g {
            Some(g) if g.pin => pin(&mut items, g, size),
            Some(g) => draw_chain(&mut items, g, failed, size),
            None => draw_unbuilt(&mut items, finger, &object, failures[i], size),
        };
        if let Some(name) = info.fingers.get(i) {
            finger_wishes.push(Wish {
                text: name.clone(),
                names: wish.0,
                preferred: wish.1,
            });
        }
    }
    finger_wishes.append(&mut wishes);
    let wishes = finger_wishes;

    // Forces on the object (where the analysis found them) and friction cones.
    let forces_known = analysis.fingers().len() == grasp.fingers.len();
    let weight = grasp.object.weight();
    let fmax = grasp
        .fingers
        .iter()
        .filter(|_| forces_known)
        .map(|f| f.force.norm())
        .fold(weight.norm(), f64::max);
    let force_scale = (fmax > 0.0 && fmax.is_finite()).then(|| fmax / (FORCE * size));
    for (finger, g) in grasp.fingers.iter().zip(&geometry) {
        let Some(g) = g else { continue };
        if let (ContactMode::Rolling, Some(mu)) = (finger.contact.mode, finger.contact.friction) {
            let half = mu.atan();
            let reach = CONE * size;
            let inward = (-g.normal.y).atan2(-g.normal.x);
            let mut pts = vec![g.contact];
            const N: usize = 16;
            for k in 0..=N {
                let a = inward - half + 2.0 * half * k as f64 / N as f64;
                pts.push(g.contact + unit(a) * reach);
            }
            push(
                &mut items,
                Role::Cone,
                Shape::Polyline {
                    points: pts,
                    closed: true,
                },
            );
        }
        if let (Some(scale), true) = (force_scale, forces_known) {
            let c = -finger.force / scale;
            if c.norm() > 1e-6 * size {
                push(
                    &mut items,
                    Role::Force,
                    Shape::Arrow {
                        points: vec![g.contact, g.contact + c],
                        head: (0.03 * size).min(0.5 * c.norm()),
                    },
                );
            }
        }
    }
    if let Some(scale) = force_scale {
        if weight.norm() > 0.0 {
            let com = grasp.object.com_b();
            let w = weight / scale;
            push(
                &mut items,
                Role::Force,
                Shape::Arrow {
                    points: vec![com, com + w],
                    head: (0.03 * size).min(0.5 * w.norm()),
                },
            );
        }
    }
    // The displaced object, over the object and the fingers, and its motion.
    let moved = displacement
        .as_ref()
        .map(|d| displaced_pose(&object, d.vector * d.amplitude));
    if let Some(moved) = &moved {
        for piece in &outline.pieces {
            push(
                &mut items,
                Role::Displaced,
                Shape::Polyline {
                    points: piece.iter().map(|q| moved.apply(*q)).collect(),
                    closed: outline.closed,
                },
            );
        }
    }
    if let (Some(d), Some(moved)) = (&displacement, &moved) {
        motion_arrows(&mut items, &object, moved, d, size);
    }
    // The contact dots over the displaced outline: they are where hardware goes.
    for g in geometry.iter().flatten() {
        push(
            &mut items,
            Role::Contact,
            Shape::Circle {
                centre: g.contact,
                radius: 0.008 * size,
            },
        );
    }

    // What cannot be drawn (a non-finite coordinate: an overflowing force, a NaN mode) is left
    // out, and the caption says so; no SVG ever holds a non-finite number.
    let mut left_out = LeftOut::default();
    items.retain(|it| left_out.keep(it));

    // The centre of rotation, marked where it lies inside the view (which it never widens).
    let (lo, hi) = super::svg::drawing_box(&items, size);
    let centre = displacement
        .as_ref()
        .and_then(|d| centre_of_rotation(&object, d.vector, size))
        .map(|c| match c {
            Centre::Point { at, .. } => Centre::Point {
                at,
                in_view: (lo.x..=hi.x).contains(&at.x) && (lo.y..=hi.y).contains(&at.y),
            },
            t => t,
        });
    if let Some(Centre::Point { at, in_view: true }) = centre {
        // Under the contact dots (a mode may turn about a contact), over the rest.
        let under = items
            .iter()
            .position(|it| it.role == Role::Contact)
            .unwrap_or(items.len());
        items.insert(
            under,
            Item {
                role: Role::Centre,
                shape: Shape::Circle {
                    centre: at,
                    radius: 0.016 * size,
                },
            },
        );
    }

    // The labels, placed in the view the SVG writer will use.
    let view = super::svg::View::fit_items(&items, size);
    let allowed = labels::allowed_box(&view, lo, hi);
    let obstacles = labels::Obstacles::of(&items, &view);
    let anchors = labels::place(&view, &wishes, &allowed, &obstacles);
    for (w, at) in wishes.into_iter().zip(anchors) {
        let label = Item {
            role: Role::Label,
            shape: Shape::Text {
                at: view.to_model(at),
                text: w.text,
            },
        };
        if left_out.keep(&label) {
            items.push(label);
        }
    }

    let mut caption = caption(
        info,
        analysis,
        displacement.as_ref(),
        centre.as_ref(),
        force_scale.map(|s| (s, weight.norm() > 0.0, forces_known)),
        mode,
        mm_decimals(size),
    );
    for (i, failure) in failures.iter().enumerate() {
        if let Some(f) = failure {
            let name = info
                .fingers
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("finger[{i}]"));
            caption.push(format!(
                "warning colour: {name}: {}",
                f.describe(&info.fingers)
            ));
        }
    }
    let table = contact_table(grasp, analysis, info, &failures, forces_known, size);
    if let Some(line) = left_out.line() {
        caption.push(line);
    }
    Picture {
        items,
        caption,
        size,
        force_scale,
        displacement,
        centre,
        table,
    }
}

/// The items left out of a picture because a coordinate is not finite, by role.
#[derive(Default)]
struct LeftOut {
    count: usize,
    roles: Vec<&'static str>,
}

impl LeftOut {
    /// Whether `item` is kept (every number finite); counts it otherwise.
    fn keep(&mut self, item: &Item) -> bool {
        let keep = item.is_finite();
        if !keep {
            self.count += 1;
            if !self.roles.contains(&role_name(item.role)) {
                self.roles.push(role_name(item.role));
            }
        }
        keep
    }

    /// The caption line that says what was left out, if anything was.
    fn line(&self) -> Option<String> {
        (self.count > 0).then(|| {
            format!(
                "left out: {} item(s) whose coordinates are not finite numbers ({})",
                self.count,
                self.roles.join(", ")
            )
        })
    }
}

/// What each finger's failure is: the point evaluator's (in `info`) where it gives one, else
/// what the analysis says (a fixed base that misses its contact; a contact without a normal
/// or joint values without values in the planning outputs; the finger's own failed check).
pub fn failures(grasp: &Grasp, analysis: &Analysis, info: &PointInfo) -> Vec<Option<Failure>> {
    (0..grasp.fingers.len())
        .map(|i| {
            if let Some(Some(f)) = info.failures.get(i) {
                return Some(*f);
            }
            if let Some(Invalid::BaseMiss { finger, miss }) = analysis.invalid {
                if finger == i {
                    return Some(Failure::BaseMiss {
                        distance: miss.distance,
                    });
                }
            }
            if let Some(p) = analysis.plan().get(i) {
                if p.normal.is_none() {
                    return Some(Failure::Corner);
                }
                // A locator has no joint values at all (`q` null): nothing is missing.
                let locator = grasp.fingers.get(i).is_some_and(|f| f.is_locator());
                if p.q().is_none() && !locator {
                    return Some(Failure::NoJointValues);
                }
            }
            analysis
                .fingers()
                .get(i)
                .map(|f| f.stiffness.status)
                .filter(|s| *s != Status::Ok)
                .map(Failure::Check)
        })
        .collect()
}

/// Draws a placed finger (base block, links, joints, tip circle; base and links in the
/// warning colour where it `failed`) and returns its label's (named point, preferred anchor):
/// beside the fingertip, square to the last link, on the side of the object's outward normal.
fn draw_chain(items: &mut Vec<Item>, g: &FingerGeometry, failed: bool, size: f64) -> (Vec2, Vec2) {
    let push = |items: &mut Vec<Item>, role, shape| items.push(Item { role, shape });
    let label_at = {
        // The last link: from the last chain point that is not the tip centre.
        let link = g
            .links
            .iter()
            .rev()
            .map(|p| p - g.tip_centre)
            .find(|d| d.norm() > 0.0);
        let link = link.map_or(g.normal, |d| d / d.norm());
        let across = perp(link);
        let away = if across.dot(&g.normal) >= 0.0 {
            across
        } else {
            -across
        };
        g.tip_centre + away * (g.tip_radius + 0.04 * size)
    };
    let b = 0.03 * size;
    let block = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|&(x, y)| g.base.apply(Vec2::new(x * b, y * b)))
        .collect();
    let (base_role, link_role) = if failed {
        (Role::Failed, Role::Failed)
    } else {
        (Role::Base, Role::Link)
    };
    push(
        items,
        base_role,
        Shape::Polyline {
            points: block,
            closed: true,
        },
    );
    push(
        items,
        link_role,
        Shape::Polyline {
            points: g.links.clone(),
            closed: false,
        },
    );
    for (kind, frame) in &g.joints {
        let shape = match kind {
            JointType::Revolute => Shape::Circle {
                centre: frame.p,
                radius: JOINT * size,
            },
            JointType::Prismatic => {
                let (h, w) = (0.05 * size, 0.018 * size);
                Shape::Polyline {
                    points: [(-h, -w), (h, -w), (h, w), (-h, w)]
                        .iter()
                        .map(|&(x, y)| frame.apply(Vec2::new(x, y)))
                        .collect(),
                    closed: true,
                }
            }
        };
        let role = match kind {
            JointType::Revolute => Role::Joint,
            JointType::Prismatic => Role::Slider,
        };
        push(items, role, shape);
    }
    push(
        items,
        Role::Tip,
        Shape::Circle {
            centre: g.tip_centre,
            radius: g.tip_radius,
        },
    );
    (g.tip_centre, label_at)
}

/// Draws a finger without a chain (see [`Failure::built`]) in the warning colour: its base
/// where it is fixed, the contact point it was to touch, and where the contact has a normal
/// the fingertip circle it was asked to reach (dashed), joined to the base by a dashed line.
/// Returns its label's (named point, preferred anchor).
fn draw_unbuilt(
    items: &mut Vec<Item>,
    finger: &Finger,
    object: &Pose,
    failure: Option<Failure>,
    size: f64,
) -> (Vec2, Vec2) {
    let push = |items: &mut Vec<Item>, role, shape| items.push(Item { role, shape });
    let contact = finger.contact_frame(object);
    let has_normal = failure != Some(Failure::Corner);
    let target = if has_normal {
        contact.p_kf()
    } else {
        contact.p
    };
    if let Some(BasePlacement::Fixed(base)) = finger.base() {
        let b = 0.03 * size;
        let block = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|&(x, y)| base.apply(Vec2::new(x * b, y * b)))
            .collect();
        push(
            items,
            Role::Failed,
            Shape::Polyline {
                points: block,
                closed: true,
            },
        );
        push(
            items,
            Role::Target,
            Shape::Polyline {
                points: vec![base.p, target],
                closed: false,
            },
        );
    }
    if has_normal {
        push(
            items,
            Role::Target,
            Shape::Circle {
                centre: target,
                radius: finger.tip_radius,
            },
        );
    }
    push(
        items,
        Role::Failed,
        Shape::Circle {
            centre: contact.p,
            radius: 0.008 * size,
        },
    );
    let out = if has_normal {
        contact.n
    } else {
        Vec2::new(0.0, 1.0)
    };
    let reach = if has_normal { finger.tip_radius } else { 0.0 };
    (target, target + out * (reach + 0.04 * size))
}

/// The contact table: per finger its name, `s`, contact point (Σb, mm), normal force
/// λ = f·n (N, where the analysis found the forces) and its state.
fn contact_table(
    grasp: &Grasp,
    analysis: &Analysis,
    info: &PointInfo,
    failures: &[Option<Failure>],
    forces_known: bool,
    size: f64,
) -> Table {
    let header = [
        "finger",
        "s",
        "contact x (mm)",
        "contact y (mm)",
        "normal force (N)",
        "state",
    ]
    .map(str::to_owned)
    .to_vec();
    let decimals = mm_decimals(size);
    let object = grasp.object.pose;
    let rows = grasp
        .fingers
        .iter()
        .enumerate()
        .map(|(i, finger)| {
            let contact = finger.contact_frame(&object);
            let name = info
                .fingers
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("finger[{i}]"));
            let s = match info.s.get(i).copied().flatten() {
                Some(s) if s.is_finite() => format!("{s:.5}"),
                Some(_) => "not finite".to_owned(),
                None => "–".to_owned(),
            };
            let force = if forces_known && failures[i] != Some(Failure::Corner) {
                sci(finger.force.dot(&contact.n))
            } else {
                "–".to_owned()
            };
            let mut cells = vec![
                name,
                s,
                fixed(contact.p.x * 1e3, decimals),
                fixed(contact.p.y * 1e3, decimals),
                force,
            ];
            let state = match failures[i] {
                Some(f) => f.word().to_owned(),
                None => match analysis.fingers().get(i) {
                    Some(f) => f.stiffness.status.to_string(),
                    None => "–".to_owned(),
                },
            };
            // Nothing says `ok` next to a number that is not finite.
            let state = if state == "ok" && cells.iter().any(|c| c == "not finite") {
                "not finite".to_owned()
            } else {
                state
            };
            cells.push(state);
            TableRow {
                cells,
                failed: failures[i].is_some(),
            }
        })
        .collect();
    Table { header, rows }
}

/// Decimals of a millimetre value in a picture of grasp size `size` (m): a resolution of
/// about 1e-4 of the grasp, between 0 and 6 decimals.
fn mm_decimals(size: f64) -> usize {
    let resolution = 1e-4 * size * 1e3;
    if resolution.is_finite() && resolution > 0.0 {
        (-resolution.log10()).ceil().clamp(0.0, 6.0) as usize
    } else {
        3
    }
}

/// `x` with `decimals` decimals, without a negative zero; "not finite" for NaN and ±∞.
fn fixed(x: f64, decimals: usize) -> String {
    if !x.is_finite() {
        return "not finite".to_owned();
    }
    let s = format!("{x:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_owned()
    } else {
        s
    }
}

/// A length in mm with 4 significant digits.
fn mm(x: f64) -> String {
    format!("{} mm", sci(x * 1e3))
}

/// A role as the caption names it.
fn role_name(role: Role) -> &'static str {
    match role {
        Role::Object => "object outline",
        Role::Displaced => "displaced outline",
        Role::ObjectFrame => "object frame",
        Role::Com => "centre of gravity",
        Role::Link => "links",
        Role::Base => "bases",
        Role::Joint => "joints",
        Role::Slider => "sliders",
        Role::Tip => "fingertips",
        Role::Cone => "friction cones",
        Role::Force => "forces",
        Role::Contact => "contacts",
        Role::Motion => "motion arrows",
        Role::Label => "labels",
        Role::Failed => "failed fingers",
        Role::Target => "targets",
        Role::Centre => "centre of rotation",
        Role::Tolerance => "tolerance marks",
    }
}

/// The rotation arc (about the displaced origin, in the sense of ζ) and the translation arrow
/// of the object origin.
fn motion_arrows(items: &mut Vec<Item>, object: &Pose, moved: &Pose, d: &Displacement, size: f64) {
    let zeta = d.vector.z * d.amplitude;
    if zeta.abs() > 1f64.to_radians() {
        let sweep = zeta.signum() * zeta.abs().max(MIN_ROTATION_SWEEP);
        let r = 0.16 * size;
        // Centred below the origin of the displaced frame.
        let start = moved.theta() - std::f64::consts::FRAC_PI_2 - 0.5 * sweep;
        const N: usize = 24;
        let points = (0..=N)
            .map(|k| moved.p + unit(start + sweep * k as f64 / N as f64) * r)
            .collect();
        items.push(Item {
            role: Role::Motion,
            shape: Shape::Arrow {
                points,
                head: 0.022 * size,
            },
        });
    }
    let shift = moved.p - object.p;
    if shift.norm() > 0.01 * size {
        items.push(Item {
            role: Role::Motion,
            shape: Shape::Arrow {
                points: vec![object.p, moved.p],
                head: (0.03 * size).min(0.5 * shift.norm()),
            },
        });
    }
}

/// The caption lines. Each line is a list of entries joined by " · ", so a new quantity is
/// one more entry.
fn caption(
    info: &PointInfo,
    analysis: &Analysis,
    displacement: Option<&Displacement>,
    centre: Option<&Centre>,
    force_scale: Option<(f64, bool, bool)>,
    mode: ModeIndex,
    decimals: usize,
) -> Vec<String> {
    let mut lines = Vec::new();
    let point = if info.values.is_empty() {
        info.place.clone()
    } else {
        let v: Vec<String> = info
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        format!("{}: {}", info.place, v.join(", "))
    };
    lines.push(vec![info.name.clone(), point]);

    let mut verdict = vec![format!(
        "status {}{}",
        analysis.status,
        match (analysis.status, analysis.stable) {
            (Status::Ok, true) => ", stable",
            (Status::Ok, false) => ", not stable",
            _ => "",
        }
    )];
    match analysis.lambda_min() {
        Some(l) => verdict.push(format!("λ_min = {}", sci(l))),
        None => verdict.push("λ_min undefined".to_owned()),
    }
    if let (true, Some(w)) = (info.ranked, analysis.weighted_lambda_min) {
        verdict.push(format!("weighted λ_min = {}", sci(w)));
    }
    if let Some(f) = analysis.natural_freq_min {
        verdict.push(format!("natural_freq_min = {} Hz", sci(f)));
    }
    lines.push(verdict);

    let mut shown = Vec::new();
    match displacement {
        Some(d) => {
            shown.push(format!(
                "dashed: the object at ε = {}·v{} (eigenvector {}: λ{} = {}, v = [{}, {}, {}], {})",
                sci(d.amplitude),
                d.mode.get(),
                d.mode.get(),
                d.mode.get(),
                sci(d.eigenvalue),
                fixed3(d.vector.x),
                fixed3(d.vector.y),
                fixed3(d.vector.z),
                mode_name(&d.vector),
            ));
        }
        None => shown.push(format!(
            "no displaced outline: eigenvector {} is undefined at status {}",
            mode.get(),
            analysis.status
        )),
    }
    lines.push(std::mem::take(&mut shown));
    if let (Some(d), Some(c)) = (displacement, centre) {
        let k = d.mode.get();
        lines.push(vec![match *c {
            Centre::Point { at, in_view } => format!(
                "centre of rotation of mode {k} (the point that does not move, ⊕): ({}, {}) mm in Σb{}",
                fixed(at.x * 1e3, decimals),
                fixed(at.y * 1e3, decimals),
                if in_view { "" } else { ", outside the view" }
            ),
            Centre::Translation { direction } => format!(
                "mode {k} is a translation along {} in Σb: no centre of rotation",
                degrees(direction)
            ),
        }]);
    }
    if let Some((s, weight, contacts)) = force_scale {
        shown.push(format!(
            "arrows: {}, 1 mm = {}",
            match (contacts, weight) {
                (true, true) => {
                    "forces on the object (at the contacts, and the weight at the centre of gravity)"
                }
                (true, false) => "forces on the object at the contacts",
                (false, _) => "the weight at the centre of gravity (no contact forces at this status)",
            },
            with_unit(s * 1e-3, "N")
        ));
    }
    if !shown.is_empty() {
        lines.push(shown);
    }
    lines.into_iter().map(|l| l.join(" · ")).collect()
}

/// A number with 4 significant digits: plain between 1e-3 and 1e4, scientific otherwise;
/// "not finite" for NaN and ±∞ (no SVG holds a non-finite number).
pub fn sci(x: f64) -> String {
    if !x.is_finite() {
        "not finite".to_owned()
    } else if x == 0.0 {
        "0".to_owned()
    } else if (1e-3..1e4).contains(&x.abs()) {
        let e = x.abs().log10().floor() as i32;
        let decimals = (3 - e).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// Three decimals, without a "-0.000".
fn fixed3(x: f64) -> String {
    if !x.is_finite() {
        return "not finite".to_owned();
    }
    let s = format!("{x:.3}");
    if s == "-0.000" {
        "0.000".to_owned()
    } else {
        s
    }
}

/// An angle (rad) in degrees with one decimal, without a "-0.0".
fn degrees(a: f64) -> String {
    format!("{}°", fixed(a.to_degrees(), 1))
}

fn with_unit(x: f64, unit: &str) -> String {
    format!("{} {unit}", sci(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::geometry::Angle;
    use crate::model::{Contact, Object};

    #[test]
    fn mode_index_is_one_to_three() {
        assert!(ModeIndex::new(0).is_err());
        assert!(ModeIndex::new(4).is_err());
        assert_eq!(ModeIndex::new(3).unwrap().get(), 3);
        assert_eq!(ModeIndex::WEAKEST.get(), 1);
        assert_eq!(
            ModeIndex::new(7).unwrap_err().to_string(),
            "--mode 7 is outside 1..3 (1 is the eigenvector of the smallest eigenvalue)"
        );
    }

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(sci(0.953_14), "0.9531");
        assert_eq!(sci(-431.04), "-431.0");
        assert_eq!(sci(3.853_833e-4), "3.854e-4");
        assert_eq!(sci(0.0), "0");
        assert_eq!(fixed3(-1e-5), "0.000");
    }

    fn one_contact(kappa_o: f64) -> Grasp {
        let chain = crate::mechanics::chain::Chain::shorthand(
            &[0.03, 0.03],
            &[0.7, 1.2],
            &[JointType::Revolute, JointType::Revolute],
        )
        .unwrap();
        Grasp {
            object: Object {
                pose: Pose::new(0.1, -0.2, 0.4),
                mass: 0.0,
                com: Vec2::zeros(),
                gravity: Vec2::new(0.0, -9.81),
            },
            fingers: vec![Finger {
                body: crate::model::Body::Chain {
                    chain,
                    base: BasePlacement::Derived { angle: Angle::ZERO },
                },
                tip_radius: 0.005,
                stiffness: crate::model::Stiffness::Joint(nalgebra::DMatrix::identity(2, 2)),
                force: Vec2::new(1.0, 0.0),
                contact: Contact {
                    point: Vec2::new(0.02, 0.01),
                    normal: Angle::new(0.3),
                    kappa_o,
                    mode: ContactMode::Rolling,
                    friction: Some(0.5),
                    bounds: Default::default(),
                },
            }],
        }
    }

    #[test]
    fn contact_arcs_have_the_local_curvature() {
        for kappa in [100.0, -50.0] {
            let grasp = one_contact(kappa);
            let outline = object_outline(&grasp, 0.08);
            let c = &grasp.fingers[0].contact;
            // The centre of curvature is 1/κ inside along the outward normal (Eq. 13).
            let centre = c.point - c.normal.unit() / kappa;
            let arc = &outline.pieces[0];
            assert!(arc.iter().any(|p| (p - c.point).norm() < 1e-15));
            for p in arc {
                assert!(((p - centre).norm() - 1.0 / kappa.abs()).abs() < 1e-12);
            }
        }
        let flat = object_outline(&one_contact(0.0), 0.08);
        let c = one_contact(0.0).fingers[0].contact;
        for p in &flat.pieces[0] {
            assert!(
                (p - c.point).dot(&c.normal.unit()).abs() < 1e-15,
                "a flat contact is a segment"
            );
        }
    }

    #[test]
    fn the_displaced_pose_follows_eq_10() {
        let object = Pose::new(0.1, -0.2, 0.4);
        let eps = Vec3::new(0.003, -0.001, 0.2);
        let moved = displaced_pose(&object, eps);
        let q = Vec2::new(0.02, 0.01);
        let expected =
            object.apply(Vec2::new(eps.x, eps.y) + crate::math::geometry::rot(eps.z) * q);
        assert!((moved.apply(q) - expected).norm() < 1e-15);
    }

    #[test]
    fn the_grasp_size_is_the_diameter_of_its_points() {
        let grasp = one_contact(100.0);
        let g = finger_geometry(&grasp.fingers[0], &grasp.object.pose).unwrap();
        let size = grasp_size(&grasp, &[Some(g.clone())]);
        // At least the base–tip distance plus the tip radius, at most the whole chain's reach.
        assert!(size >= (g.links[0] - g.tip_centre).norm());
        assert!(size <= (g.links[0] - grasp.object.pose.p).norm() + 0.06 + 0.01);
    }
}
