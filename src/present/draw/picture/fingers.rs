//! The fingers of a picture: which failed and why (planning statuses, missing joint
//! values), their chains and tip circles, and the base and target of a finger left unbuilt.

use super::*;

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
pub(super) fn draw_chain(
    items: &mut Vec<Item>,
    g: &FingerGeometry,
    failed: bool,
    size: f64,
) -> (Vec2, Vec2) {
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
    items.push(tip_circle(g));
    (g.tip_centre, label_at)
}

/// Draws a finger without a chain (see [`Failure::built`]) in the warning colour: its base
/// where it is fixed, the contact point it was to touch, and where the contact has a normal
/// the fingertip circle it was asked to reach (dashed), joined to the base by a dashed line.
/// Returns its label's (named point, preferred anchor).
pub(super) fn draw_unbuilt(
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
