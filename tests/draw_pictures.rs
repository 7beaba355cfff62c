//! What `graspopt draw` shows a fixture designer: failed fingers with the
//! target they could not reach, the displaced outline over the object, the mode's centre of
//! rotation, the contact table, and labels that cover neither each other nor an arrow head —
//! checked on the picture model (the scene before SVG writing) through the writer's own
//! [`View`], and on resvg's rendering where a colour is the point.

mod common;

use graspopt::math::geometry::{perp, Vec2, Vec3};
use graspopt::present::draw::labels::{arrow_head, text_box, BoxPx};
use graspopt::present::draw::svg::{rgb, View, WIDTH};
use graspopt::present::draw::{
    draw_point, planning_failures, point_info, to_svg, Centre, Failure, ModeIndex, Picture, Role,
    Shape,
};
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;
use resvg::tiny_skia::{Pixmap, Transform};

fn load(name: &str) -> Scenario {
    common::scenario(&common::read(&format!("scenarios/{name}.toml")))
}

fn render(svg: &str) -> Pixmap {
    let tree = resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default()).unwrap();
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(&tree, Transform::identity(), &mut pixmap.as_mut());
    pixmap
}

fn colour_at(pixmap: &Pixmap, p: Vec2) -> [u8; 3] {
    let c = pixmap
        .pixel(p.x.floor() as u32, p.y.floor() as u32)
        .unwrap()
        .demultiply();
    [c.red(), c.green(), c.blue()]
}

fn near(a: [u8; 3], b: [u8; 3]) -> bool {
    a.iter()
        .zip(b)
        .all(|(&x, y)| (x as i32 - y as i32).abs() <= 24)
}

/// Whether segments ab and cd cross or touch.
fn segments_meet(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let cross = |o: Vec2, p: Vec2, q: Vec2| (p - o).perp(&(q - o));
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    (d1 * d2 <= 0.0) && (d3 * d4 <= 0.0)
}

fn in_box(p: Vec2, b: &BoxPx) -> bool {
    p.x >= b.lo.x && p.x <= b.hi.x && p.y >= b.lo.y && p.y <= b.hi.y
}

fn in_triangle(p: Vec2, t: &[Vec2; 3]) -> bool {
    let s: Vec<f64> = (0..3)
        .map(|k| (t[(k + 1) % 3] - t[k]).perp(&(p - t[k])))
        .collect();
    s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)
}

/// A box and a triangle meet (written apart from the library's separating-axis test): a
/// corner of one inside the other, or two edges that cross.
fn box_meets_triangle(b: &BoxPx, t: &[Vec2; 3]) -> bool {
    let corners = [
        b.lo,
        Vec2::new(b.hi.x, b.lo.y),
        b.hi,
        Vec2::new(b.lo.x, b.hi.y),
    ];
    t.iter().any(|p| in_box(*p, b))
        || corners.iter().any(|c| in_triangle(*c, t))
        || (0..4).any(|i| {
            (0..3).any(|k| segments_meet(corners[i], corners[(i + 1) % 4], t[k], t[(k + 1) % 3]))
        })
}

/// Every label's box (px) in `picture`, with its text.
fn label_boxes(picture: &Picture, view: &View) -> Vec<(String, BoxPx)> {
    picture
        .of_role(Role::Label)
        .map(|i| match &i.shape {
            Shape::Text { at, text } => (text.clone(), text_box(view.to_px(*at), text)),
            other => panic!("a label is a text, not {other:?}"),
        })
        .collect()
}

/// No two label boxes overlap, no label box meets an arrow head, and every label is inside
/// the drawing (above the caption, inside the picture's width).
fn assert_labels_clear(picture: &Picture, what: &str) {
    let view = View::fit(picture);
    let boxes = label_boxes(picture, &view);
    assert!(!boxes.is_empty(), "{what}: labels are drawn");
    for (i, (a, ba)) in boxes.iter().enumerate() {
        assert!(
            ba.lo.x >= 0.0 && ba.hi.x <= WIDTH && ba.lo.y >= 0.0,
            "{what}: {a} {ba:?} is outside the picture"
        );
        assert!(
            ba.hi.y <= view.drawing_height - 0.5 * graspopt::present::draw::svg::MARGIN,
            "{what}: {a} {ba:?} reaches into the caption"
        );
        for (b, bb) in &boxes[i + 1..] {
            let apart = ba.hi.x <= bb.lo.x
                || bb.hi.x <= ba.lo.x
                || ba.hi.y <= bb.lo.y
                || bb.hi.y <= ba.lo.y;
            assert!(
                apart,
                "{what}: the labels {a} {ba:?} and {b} {bb:?} overlap"
            );
        }
    }
    let mut heads = 0;
    for item in &picture.items {
        if let Shape::Arrow { points, head } = &item.shape {
            let Some(tri) = arrow_head(&view, points, *head) else {
                continue;
            };
            heads += 1;
            for (a, b) in &boxes {
                assert!(
                    !box_meets_triangle(b, &tri),
                    "{what}: the label {a} {b:?} covers the head of a {:?} arrow {tri:?}",
                    item.role
                );
            }
        }
    }
    assert!(heads > 0, "{what}: arrows are drawn");
}

/// The grid point a committed picture shows (from its title, "NAME, grid point N").
fn committed_index(name: &str) -> Option<u64> {
    let svg = std::fs::read_to_string(format!("results/{name}.svg")).ok()?;
    let title = svg.split("<title>").nth(1)?.split("</title>").next()?;
    title.rsplit("grid point ").next()?.trim().parse().ok()
}

#[test]
fn labels_cover_neither_each_other_nor_arrow_heads_on_every_shipped_scenario() {
    let mut pictures = 0;
    let mut names: Vec<String> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 20);
    for name in &names {
        let s = load(name);
        let n = s.grid.len();
        let mut indices = vec![0, n / 2, n - 1];
        indices.extend(committed_index(name));
        indices.dedup();
        for index in indices {
            for k in 1..=3 {
                let picture = draw_point(&s, index, ModeIndex::new(k).unwrap());
                assert_labels_clear(&picture, &format!("{name} point {index} mode {k}"));
                pictures += 1;
            }
        }
    }
    assert!(pictures >= 3 * names.len());
}

/// Ten fingers with long names around a 20 mm disc, each pushed along its normal: the labels
/// crowd the tips and the force arrows.
fn crowded(fingers: usize) -> String {
    let mut text = String::from(
        "name = \"crowded\"\n[object]\nmass = 0.1\ngravity = [0, -9.81]\n\
         [object.shape]\ntype = \"circle\"\nradius = 0.01\n",
    );
    for k in 0..fingers {
        let s = k as f64 / fingers as f64;
        let a = 2.0 * std::f64::consts::PI * s;
        text.push_str(&format!(
            "[[finger]]\nname = \"finger_number_{k}\"\nlinks = [0.02, 0.02]\nangles = [0.6, 0.9]\n\
             base_angle = {}\ntip_radius = 0.002\nstiffness = [1, 1]\nforce = [{}, {}]\n\
             [finger.contact]\nat = {s}\nmode = \"rolling\"\nfriction = 0.5\n",
            a + 0.3,
            a.cos(),
            a.sin()
        ));
    }
    text
}

#[test]
fn labels_cover_neither_each_other_nor_arrow_heads_in_a_crowded_picture() {
    for fingers in [6, 10, 14] {
        let s = common::scenario(&crowded(fingers));
        for k in 1..=3 {
            let picture = draw_point(&s, 0, ModeIndex::new(k).unwrap());
            assert_eq!(picture.of_role(Role::Label).count(), fingers + 2);
            assert_labels_clear(&picture, &format!("{fingers} fingers, mode {k}"));
        }
    }
}

#[test]
fn an_unreachable_finger_is_drawn_with_its_base_and_target() {
    // Grid point 0 of the three-finger ellipse: f2's fixed base cannot reach its contact.
    let s = load("plan_three_finger_ellipse");
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(0);
    assert_eq!(ev.analysis().status.as_str(), "unreachable");
    let failures = planning_failures(&ev);
    assert!(
        failures[0].is_none() && failures[2].is_none(),
        "{failures:?}"
    );
    let Some(Failure::Unreachable { distance }) = failures[1] else {
        panic!("f2 is unreachable: {failures:?}")
    };
    let f2 = &ev.grasp().fingers[1];
    let contact = f2.contact_frame(&ev.grasp().object.pose);
    let Some(graspopt::model::BasePlacement::Fixed(base)) = f2.base() else {
        panic!("f2 has a fixed base")
    };
    // Beyond the chain's reach (links 0.04 + 0.04).
    assert!(distance > 0.08 && (distance - (contact.p_kf() - base.p).norm()).abs() < 1e-12);

    let picture = draw_point(&s, 0, ModeIndex::WEAKEST);
    // Its target tip circle (dashed), its contact dot and its base, in the warning colour.
    let target = picture
        .of_role(Role::Target)
        .find_map(|i| match i.shape {
            Shape::Circle { centre, radius } => Some((centre, radius)),
            _ => None,
        })
        .expect("the target tip circle is drawn");
    assert!((target.0 - contact.p_kf()).norm() < 1e-12 && target.1 == f2.tip_radius);
    let failed: Vec<&Shape> = picture.of_role(Role::Failed).map(|i| &i.shape).collect();
    assert!(failed
        .iter()
        .any(|s| matches!(s, Shape::Circle { centre, .. } if (centre - contact.p).norm() < 1e-12)));
    assert!(failed
        .iter()
        .any(|s| matches!(s, Shape::Polyline { points, closed: true }
        if (points.iter().sum::<Vec2>() / 4.0 - base.p).norm() < 1e-12)));
    // The two other fingers are built: two link polylines, none for f2.
    assert_eq!(picture.of_role(Role::Link).count(), 2);
    assert!(picture
        .of_role(Role::Label)
        .any(|i| matches!(&i.shape, Shape::Text { text, .. } if text == "f2")));
    let line = picture
        .caption
        .iter()
        .find(|l| l.contains("f2: unreachable"))
        .unwrap_or_else(|| panic!("the caption names f2: {:?}", picture.caption));
    assert!(
        line.contains(&format!("{:.2} mm", distance * 1e3)),
        "{line}"
    );
    // The table row of f2 is marked, with no force (none was computed).
    let row = &picture.table.rows[1];
    assert!(row.failed);
    assert_eq!(row.cells[0], "f2");
    assert_eq!(row.cells[4], "–");
    assert_eq!(row.cells[5], "unreachable");
    assert!(!picture.table.rows[0].failed && !picture.table.rows[2].failed);
    // Rendered: the target ring and the base block carry the warning colour.
    let svg = to_svg(&picture, "unreachable");
    let pixmap = render(&svg);
    let view = View::fit(&picture);
    let on_ring = view.to_px(target.0) + Vec2::new(view.len_px(target.1), 0.0);
    let warning = rgb(Role::Failed);
    let ring_inked = (-2..=2).any(|dy| {
        (-2..=2).any(|dx| {
            near(
                colour_at(&pixmap, on_ring + Vec2::new(dx as f64, dy as f64)),
                warning,
            )
        })
    });
    assert!(ring_inked, "the target ring is drawn in the warning colour");
    assert!(near(colour_at(&pixmap, view.to_px(base.p)), warning));
    assert!(svg.contains("f2: unreachable"));
}

#[test]
fn colliding_fingers_are_drawn_with_their_links_in_the_warning_colour() {
    // Grid point 8 of the three-finger ellipse: the tip circles of f1 and f3 overlap.
    let s = load("plan_three_finger_ellipse");
    let picture = draw_point(&s, 8, ModeIndex::WEAKEST);
    assert!(picture.caption[1].starts_with("status collision"));
    // f1 and f3 have their links in the warning colour, f2 in grey.
    assert_eq!(
        picture.of_role(Role::Failed).count(),
        4,
        "two bases, two chains"
    );
    assert_eq!(picture.of_role(Role::Link).count(), 1);
    for name in ["f1", "f3"] {
        assert!(
            picture
                .caption
                .iter()
                .any(|l| l.contains(&format!("{name}: collision: the tip circles of f1 and f3"))),
            "{:?}",
            picture.caption
        );
    }
    let states: Vec<&str> = picture
        .table
        .rows
        .iter()
        .map(|r| r.cells[5].as_str())
        .collect();
    assert_eq!(states, ["collision", "ok", "collision"]);
}

#[test]
fn a_colliding_link_is_named_by_its_number() {
    // A two-link finger over the L bracket whose second link (joint 2 to the tip centre) runs
    // through the part: the caption said "link 3", counting the base's offset to joint 1.
    let s = common::scenario(
        r#"
name = "col1"
[object.shape]
type = "polygon"
vertices = [[0, 0], [0.06, 0], [0.06, 0.01], [0.01, 0.01], [0.01, 0.04], [0, 0.04]]
corner_radius = 0.002
[[finger]]
name = "f"
links = [0.025, 0.02]
base = [0.03, 0.03, 0]
branch = "low"
tip_radius = 0.0015
stiffness = [1, 1]
force = [0, 0]
[finger.contact]
at = 0
mode = "rolling"
friction = 0.5
"#,
    );
    let picture = draw_point(&s, 0, ModeIndex::WEAKEST);
    assert!(
        picture
            .caption
            .iter()
            .any(|l| l.contains("f: collision: its link 2 enters the object by 5.000 mm")),
        "{:?}",
        picture.caption
    );
}

#[test]
fn a_finger_outside_its_limits_and_a_contact_on_a_corner_are_named() {
    // Example 1 planned, with f1's second joint kept below its solved +π/2.
    let text = common::edit(
        &common::read("scenarios/paper_ex1_planned.toml"),
        "branch = \"high\"                    # q2 = +π/2",
        "branch = \"high\"\nlimits = [[-3, 3], [-1, 1]]",
    );
    let s = common::scenario(&text);
    let picture = draw_point(&s, 0, ModeIndex::WEAKEST);
    assert!(picture.caption[1].starts_with("status joint_limit"));
    assert!(
        picture
            .caption
            .iter()
            .any(|l| l.contains("f1: joint_limit")),
        "{:?}",
        picture.caption
    );
    assert_eq!(picture.table.rows[0].cells[5], "joint_limit");
    assert!(!picture.table.rows[1].failed);

    // The same hand on a rectangle, f1's contact on its top-right corner: f1 has no normal,
    // f2 (a fixed hand) is not solved because the point stops there.
    let text = common::edit(
        &common::read("scenarios/paper_ex1_planned.toml"),
        "type = \"ellipse\"\nsemi_axes = [0.02, \"0.01*sqrt(2)\"]",
        "type = \"rectangle\"\nsize = [0.04, 0.02]",
    );
    let text = common::edit(&text, "at = 0\n", "at = \"0.01/0.12\"\n");
    let s = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(0);
    assert_eq!(ev.analysis().status.as_str(), "corner");
    let picture = draw_point(&s, 0, ModeIndex::WEAKEST);
    let rows: Vec<(&str, &str)> = picture
        .table
        .rows
        .iter()
        .map(|r| (r.cells[0].as_str(), r.cells[5].as_str()))
        .collect();
    assert_eq!(rows, [("f1", "corner"), ("f2", "not built")]);
    assert!(picture
        .caption
        .iter()
        .any(|l| l.contains("f1: its contact is on a sharp corner")));
    // The corner is a contact dot at (20, 10) mm, with no target circle (there is no
    // normal); f2's target circle is drawn.
    let corner = Vec2::new(0.02, 0.01);
    assert!(picture.of_role(Role::Failed).any(
        |i| matches!(i.shape, Shape::Circle { centre, .. } if (centre - corner).norm() < 1e-12)
    ));
    assert_eq!(
        picture
            .of_role(Role::Target)
            .filter(|i| matches!(i.shape, Shape::Circle { .. }))
            .count(),
        1
    );
    let cell = |k: usize| picture.table.rows[0].cells[k].parse::<f64>().unwrap();
    assert!((cell(2) - 20.0).abs() < 1e-9 && (cell(3) - 10.0).abs() < 1e-9);
    assert_labels_clear(&picture, "corner");
}

#[test]
fn the_displaced_outline_is_drawn_over_the_object_and_the_fingers() {
    for (name, index) in [("plan_fixture_plate", 0), ("paper_ex1_rolling", 0)] {
        let s = load(name);
        let picture = draw_point(&s, index, ModeIndex::WEAKEST);
        let last = |roles: &[Role]| {
            picture
                .items
                .iter()
                .rposition(|i| roles.contains(&i.role))
                .unwrap()
        };
        let first_displaced = picture
            .items
            .iter()
            .position(|i| i.role == Role::Displaced)
            .expect("a displaced outline");
        assert!(
            first_displaced > last(&[Role::Object, Role::Link, Role::Tip, Role::Base, Role::Joint]),
            "{name}"
        );
        // In the SVG, the dashed path follows the object's filled outline.
        let svg = to_svg(&picture, name);
        let fill = svg.find("fill=\"#dedede\"");
        let dashed = svg.find("stroke-dasharray=\"7 5\"").unwrap();
        if name == "plan_fixture_plate" {
            assert!(fill.unwrap() < dashed, "{name}");
        }
    }
}

/// The first-order motion `[x, y] + ζ Ω q` (Σo) of the object point at `c` (Σb).
fn motion_at(object: &graspopt::math::geometry::Pose, v: Vec3, c: Vec2) -> Vec2 {
    let q = object.inverse().apply(c);
    Vec2::new(v.x, v.y) + perp(q) * v.z
}

#[test]
fn the_centre_of_rotation_is_the_point_that_does_not_move() {
    let (mut inside, mut outside, mut translations) = (0, 0, 0);
    for name in [
        "paper_ex1_rolling",
        "paper_ex2_mixed",
        "plan_fixture_plate",
        "gravity_held_from_below",
        "plan_svg_outline",
    ] {
        let s = load(name);
        for k in 1..=3 {
            let mut ev = PointEvaluator::new(&s);
            ev.evaluate(0);
            let picture = draw_point(&s, 0, ModeIndex::new(k).unwrap());
            let d = picture.displacement.expect("a mode");
            let object = ev.grasp().object.pose;
            match picture.centre.expect("a centre") {
                Centre::Point { at, in_view } => {
                    let m = motion_at(&object, d.vector, at);
                    assert!(
                        m.norm() < 1e-12 * (1.0 + at.norm()),
                        "{name} mode {k}: {m:?}"
                    );
                    // Under the drawn (finite) displacement it moves far less than the point
                    // that moves most.
                    let moved = graspopt::present::draw::picture::displaced_pose(
                        &object,
                        d.vector * d.amplitude,
                    );
                    let q = object.inverse().apply(at);
                    let shift = (moved.apply(q) - at).norm();
                    if at.norm() < 10.0 * picture.size {
                        assert!(shift < 0.5 * 0.07 * picture.size, "{name} mode {k}");
                    }
                    let markers: Vec<Vec2> = picture
                        .of_role(Role::Centre)
                        .map(|i| match i.shape {
                            Shape::Circle { centre, .. } => centre,
                            _ => panic!("the marker is a circle"),
                        })
                        .collect();
                    let line = picture
                        .caption
                        .iter()
                        .find(|l| l.starts_with(&format!("centre of rotation of mode {k}")))
                        .unwrap();
                    let (lo, hi) =
                        graspopt::present::draw::svg::drawing_box(&picture.items, picture.size);
                    let inside_box = at.x >= lo.x && at.x <= hi.x && at.y >= lo.y && at.y <= hi.y;
                    assert_eq!(in_view, inside_box, "{name} mode {k}");
                    if in_view {
                        assert_eq!(markers, [at], "{name} mode {k}");
                        assert!(!line.contains("outside the view"), "{line}");
                        inside += 1;
                    } else {
                        assert!(markers.is_empty());
                        assert!(line.ends_with("outside the view"), "{line}");
                        outside += 1;
                    }
                    assert!(line.contains(" mm in Σb"), "{line}");
                }
                Centre::Translation { direction } => {
                    // ζ is zero, or the centre is more than 10⁶ grasp sizes away.
                    let v = d.vector;
                    assert!(
                        v.z == 0.0 || Vec2::new(v.x, v.y).norm() > 1e6 * picture.size * v.z.abs(),
                        "{name} mode {k}: {v:?}"
                    );
                    let dir = object.apply_dir(Vec2::new(v.x, v.y));
                    assert!((direction - dir.y.atan2(dir.x)).abs() < 1e-12);
                    translations += 1;
                }
            }
        }
    }
    assert!(
        inside > 0 && outside > 0 && translations > 0,
        "{inside} inside, {outside} outside, {translations} translations"
    );
}

#[test]
fn a_pure_translation_has_no_centre_and_says_its_direction() {
    let s = load("paper_ex1_rolling");
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(0);
    let mut analysis = ev.analysis().clone();
    let e = analysis.eigen.as_mut().unwrap();
    // Mode 1 made a translation along y of Σo (= Σb here).
    e.vectors
        .set_column(0, &nalgebra::Vector3::new(0.0, 1.0, 0.0));
    let info = point_info(&s, 0, &[]);
    let picture =
        graspopt::present::draw::picture(ev.grasp(), &analysis, &info, ModeIndex::WEAKEST);
    let Some(Centre::Translation { direction }) = picture.centre else {
        panic!("{:?}", picture.centre)
    };
    assert!((direction - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert_eq!(picture.of_role(Role::Centre).count(), 0);
    assert!(
        picture
            .caption
            .iter()
            .any(|l| l == "mode 1 is a translation along 90.0° in Σb: no centre of rotation"),
        "{:?}",
        picture.caption
    );
}

#[test]
fn the_contact_table_gives_each_contact_its_s_point_and_normal_force() {
    let s = load("plan_fixture_plate");
    let index = committed_index("plan_fixture_plate").unwrap();
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(index);
    let picture = draw_point(&s, index, ModeIndex::WEAKEST);
    assert_eq!(
        picture.table.header,
        [
            "finger",
            "s",
            "contact x (mm)",
            "contact y (mm)",
            "normal force (N)",
            "state"
        ]
    );
    assert_eq!(picture.table.rows.len(), s.fingers.len());
    // s of each contact from the swept variables (`at = "s1"`, …) or its constant.
    let info = point_info(&s, index, ev.vars());
    for (i, row) in picture.table.rows.iter().enumerate() {
        let plan = &ev.analysis().plan()[i];
        let normal = plan.normal.unwrap();
        let f = ev.grasp().fingers[i].force;
        let push = f.x * normal.cos() + f.y * normal.sin();
        assert_eq!(row.cells[0], s.fingers[i].name);
        assert_eq!(row.cells[1], format!("{:.5}", info.s[i].unwrap()));
        let x: f64 = row.cells[2].parse().unwrap();
        let y: f64 = row.cells[3].parse().unwrap();
        assert!((x - plan.point.x * 1e3).abs() <= 0.005 + 1e-12, "{row:?}");
        assert!((y - plan.point.y * 1e3).abs() <= 0.005 + 1e-12, "{row:?}");
        let n: f64 = row.cells[4].parse().unwrap();
        assert!(
            (n - push).abs() <= 5e-4 * push.abs().max(1.0),
            "{row:?} vs {push}"
        );
        assert!(push > 0.0, "a contact pushes");
        assert_eq!(row.cells[5], "ok");
    }
    // The swept values of the grid point are the table's s.
    let vars: Vec<f64> = ev.vars().to_vec();
    assert_eq!(info.s[0], Some(vars[0].rem_euclid(1.0)));
    // And the SVG holds every cell.
    let svg = to_svg(&picture, "table");
    for row in &picture.table.rows {
        for cell in &row.cells {
            assert!(svg.contains(&format!(">{cell}</text>")), "{cell}");
        }
    }
    // Its contacts are locators and a clamp (`locator = true`): having no joint values is what
    // a locator is, not a failure to draw in the warning colour.
    assert!(ev.grasp().fingers.iter().all(|f| f.is_locator()));
    assert!(!svg.contains("warning colour"), "{svg}");
}

/// Contacts placed by edge or piece (`at = { edge = K, t = u }`, `at = { piece = K, t }`): the
/// table gives the perimeter fraction `s` they resolve to (not their `t`), so that the outline
/// at that `s` is the contact point (to the table's 5 decimals).
#[test]
fn the_contact_table_gives_the_s_of_contacts_placed_by_edge_or_piece() {
    let s = load("fixture_bracket");
    let index = committed_index("fixture_bracket").unwrap();
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(index);
    let picture = draw_point(&s, index, ModeIndex::WEAKEST);
    let outline = &s.object.shape.as_ref().unwrap().outline;
    let info = point_info(&s, index, ev.vars());
    for (i, row) in picture.table.rows.iter().enumerate() {
        let cell: f64 = row.cells[1].parse().unwrap_or_else(|_| panic!("{row:?}"));
        let plan = &ev.analysis().plan()[i];
        let at = outline.at(cell).point();
        // 5 decimals of s: at most 5e-6 of the perimeter (0.195 m) off.
        assert!(
            (at - plan.point).norm() <= 5e-6 * outline.perimeter() + 1e-12,
            "{row:?}: outline at s = {cell} is {at:?}, the contact {:?}",
            plan.point
        );
        assert_eq!(row.cells[1], format!("{:.5}", info.s[i].unwrap()));
    }
    // The clamp sits in the middle of the inner fillet (piece 5, t = 0.5), not at s = 0.5.
    assert_eq!(picture.table.rows[3].cells[1], "0.45088");
}

#[test]
fn every_shipped_picture_is_finite_and_renders() {
    for entry in std::fs::read_dir("results").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|x| x != "svg") {
            continue;
        }
        let svg = std::fs::read_to_string(&path).unwrap();
        for bad in ["NaN", "=\"inf", "-inf", "not finite"] {
            assert!(!svg.contains(bad), "{}: {bad}", path.display());
        }
        // A bare " inf" (not the start of a word such as "infeasible").
        let bare_inf = svg
            .match_indices(" inf")
            .any(|(i, _)| !svg[i + 4..].starts_with(|c: char| c.is_alphabetic()));
        assert!(!bare_inf, "{}:  inf", path.display());
        let pixmap = render(&svg);
        // One picture, or two side by side (`draw --robust-worst`).
        let pictures = if svg.contains("<svg x=\"") { 2.0 } else { 1.0 };
        assert!(
            pixmap.width() as f64 == pictures * WIDTH,
            "{}",
            path.display()
        );
    }
}
