//! Composing a picture from an analysed grasp: the object and its outline, the fingers
//! (or what was left out of them), the mode's displaced outline and centre of rotation, the
//! force arrows and cones, and the labels, in Σb (metres).

use super::*;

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
    let (lo, hi) = crate::present::draw::svg::drawing_box(&items, size);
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
    let view = crate::present::draw::svg::View::fit_items(&items, size);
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
pub(super) struct LeftOut {
    count: usize,
    roles: Vec<&'static str>,
}

impl LeftOut {
    /// Whether `item` is kept (every number finite); counts it otherwise.
    pub(super) fn keep(&mut self, item: &Item) -> bool {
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
    pub(super) fn line(&self) -> Option<String> {
        (self.count > 0).then(|| {
            format!(
                "left out: {} item(s) whose coordinates are not finite numbers ({})",
                self.count,
                self.roles.join(", ")
            )
        })
    }
}

/// The rotation arc (about the displaced origin, in the sense of ζ) and the translation arrow
/// of the object origin.
pub(super) fn motion_arrows(
    items: &mut Vec<Item>,
    object: &Pose,
    moved: &Pose,
    d: &Displacement,
    size: f64,
) {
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
