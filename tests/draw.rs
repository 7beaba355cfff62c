//! `graspopt draw` and `analyze --index/--best`: the pictures parse and render with a real
//! renderer (resvg), the drawn geometry sits at the pixels the public model→picture transform
//! predicts, the displaced outline follows the eigenvector's sign, a grasp moved rigidly gives
//! the same picture moved, the shipped pictures are what `draw` writes, and bad input is exit 2.

use assert_cmd::Command;
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::math::geometry::{perp, Angle, Pose, Vec2, Vec3};
use graspopt::mechanics::chain::JointType;
use graspopt::model::{BasePlacement, Grasp};
use graspopt::present::draw::picture::{finger_geometry, FingerGeometry};
use graspopt::present::draw::svg::{rgb, View, MARGIN, WIDTH};
use graspopt::present::draw::{draw_point, to_svg, Centre, ModeIndex, Picture, Role, Shape};
use graspopt::run::point::PointEvaluator;
use resvg::tiny_skia::{Pixmap, Transform};
use std::path::Path;

/// The scenarios whose pictures are checked at pixels.
const SCENARIOS: [&str; 5] = [
    "paper_ex1_rolling",
    "paper_ex1_sliding",
    "paper_ex2_mixed",
    "gravity_held_from_below",
    "paper_fig22_23_joint_angle",
];

/// Reads and validates a scenario file (the library has no file I/O of its own).
fn load(path: &Path) -> Result<graspopt::scenario::Scenario, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    graspopt::scenario::Scenario::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn scenario_path(name: &str) -> String {
    format!("scenarios/{name}.toml")
}

fn render(svg: &str) -> Pixmap {
    let tree =
        resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default()).expect("the SVG parses");
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height()).expect("a pixmap");
    resvg::render(&tree, Transform::identity(), &mut pixmap.as_mut());
    pixmap
}

/// The colour at picture point `p` (px), from the pixel that contains it.
fn colour_at(pixmap: &Pixmap, p: Vec2) -> [u8; 3] {
    let (x, y) = (p.x.floor() as u32, p.y.floor() as u32);
    let c = pixmap
        .pixel(x, y)
        .unwrap_or_else(|| {
            panic!(
                "({x}, {y}) is outside the {}×{} picture",
                pixmap.width(),
                pixmap.height()
            )
        })
        .demultiply();
    assert_eq!(c.alpha(), 255, "the background is opaque");
    [c.red(), c.green(), c.blue()]
}

/// Whether picture point `p` lies under the ink of what is drawn over the fingers and the
/// forces: the displaced outline, its motion arrows and the centre of rotation (within 4 px).
fn under_the_mode(picture: &Picture, view: &View, p: Vec2) -> bool {
    picture
        .items
        .iter()
        .filter(|i| matches!(i.role, Role::Displaced | Role::Motion | Role::Centre))
        .any(|i| {
            let d = match &i.shape {
                // An outline is a stroke, not a filled area.
                Shape::Polyline { points, .. } => {
                    let q: Vec<Vec2> = points.iter().map(|x| view.to_px(*x)).collect();
                    (0..q.len())
                        .map(|k| to_segment(p, q[k], q[(k + 1) % q.len()]))
                        .fold(f64::INFINITY, f64::min)
                }
                other => distance_to_ink(view, p, other),
            };
            d < 4.0
        })
}

fn assert_inked(pixmap: &Pixmap, p: Vec2, role: Role, what: &str) {
    let got = colour_at(pixmap, p);
    let want = rgb(role);
    let close = got
        .iter()
        .zip(want)
        .all(|(&g, w)| (g as i32 - w as i32).abs() <= 24);
    assert!(
        close,
        "{what} at ({:.1}, {:.1}) px: colour {got:?}, expected {role:?} {want:?}",
        p.x, p.y
    );
}

fn evaluated(name: &str, index: u64) -> (graspopt::scenario::Scenario, Grasp, Analysis) {
    let scenario = load(Path::new(&scenario_path(name))).unwrap();
    let (grasp, analysis) = {
        let mut ev = PointEvaluator::new(&scenario);
        ev.evaluate(index);
        (ev.grasp().clone(), ev.analysis().clone())
    };
    (scenario, grasp, analysis)
}

fn geometry(grasp: &Grasp) -> Vec<FingerGeometry> {
    grasp
        .fingers
        .iter()
        .map(|f| finger_geometry(f, &grasp.object.pose).expect("the finger is placed"))
        .collect()
}

#[test]
fn drawn_geometry_sits_at_the_predicted_pixels() {
    for name in SCENARIOS {
        let scenario = load(Path::new(&scenario_path(name))).unwrap();
        let picture = draw_point(&scenario, 0, ModeIndex::WEAKEST);
        let svg = to_svg(&picture, name);
        let pixmap = render(&svg);
        let view = View::fit(&picture);
        assert_eq!(pixmap.width() as f64, WIDTH);
        let (_, grasp, _) = evaluated(name, 0);
        let fingers = geometry(&grasp);
        let mut checked = 0;
        // The displaced outline and its arrows are drawn over the fingers: a point under them
        // is not checked.
        let visible = |p: Vec2| !under_the_mode(&picture, &view, p);
        for (i, g) in fingers.iter().enumerate() {
            assert_inked(
                &pixmap,
                view.to_px(g.contact),
                Role::Contact,
                &format!("{name}: contact {i}"),
            );
            for (j, (kind, frame)) in g.joints.iter().enumerate() {
                let role = match kind {
                    JointType::Revolute => Role::Joint,
                    JointType::Prismatic => Role::Slider,
                };
                // A prismatic joint's sleeve is centred on its frame; in the paper's prismatic
                // model that frame sits on the contact, which the contact dot covers.
                if (frame.p - g.contact).norm() > 0.02 * picture.size
                    && visible(view.to_px(frame.p))
                {
                    assert_inked(
                        &pixmap,
                        view.to_px(frame.p),
                        role,
                        &format!("{name}: finger {i} joint {j}"),
                    );
                    checked += 1;
                }
            }
            // The tip ring, on its centre line, square to the contact normal.
            for side in [1.0, -1.0] {
                let on_ring = g.tip_centre + perp(g.normal) * (side * g.tip_radius);
                if !visible(view.to_px(on_ring)) {
                    continue;
                }
                assert_inked(
                    &pixmap,
                    view.to_px(on_ring),
                    Role::Tip,
                    &format!("{name}: finger {i} tip ring"),
                );
            }
        }
        assert!(
            checked >= 2 * fingers.len(),
            "{name}: every joint was checked"
        );
        // Well outside everything: the corners of the margin, and a point beyond the box of
        // every primitive.
        let h = pixmap.height() as f64;
        for p in [
            Vec2::new(2.0, 2.0),
            Vec2::new(WIDTH - 3.0, 2.0),
            Vec2::new(2.0, 0.5 * view.drawing_height),
            Vec2::new(WIDTH - 3.0, 0.5 * view.drawing_height),
            Vec2::new(WIDTH - 3.0, h - 3.0),
        ] {
            assert_eq!(
                colour_at(&pixmap, p),
                [255, 255, 255],
                "{name}: blank at {p:?}"
            );
        }
        let ext = picture.extent();
        let top = ext
            .iter()
            .map(|p| view.to_px(*p).y)
            .fold(f64::INFINITY, f64::min);
        assert!(top > 0.5 * MARGIN, "{name}: the drawing keeps its margin");
        let above = Vec2::new(0.5 * WIDTH, 0.5 * top.max(4.0));
        assert_eq!(
            colour_at(&pixmap, above),
            [255, 255, 255],
            "{name}: blank above the drawing"
        );
    }
}

/// Distance (px) from picture point `p` to a segment.
fn to_segment(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let d = b - a;
    let t = if d.norm_squared() > 0.0 {
        ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// Whether `p` lies inside the polygon `poly` (even–odd rule).
fn inside(p: Vec2, poly: &[Vec2]) -> bool {
    let mut c = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            c = !c;
        }
    }
    c
}

/// Distance (px) from picture point `p` to the ink of a primitive: strokes as their centre
/// lines, circles and closed polylines as filled, a text as its anchor.
fn distance_to_ink(view: &View, p: Vec2, shape: &Shape) -> f64 {
    let px = |v: &[Vec2]| v.iter().map(|q| view.to_px(*q)).collect::<Vec<_>>();
    match shape {
        Shape::Polyline { points, closed } => {
            let q = px(points);
            if *closed && inside(p, &q) {
                return 0.0;
            }
            let n = q.len();
            let segments = if *closed { n } else { n - 1 };
            (0..segments)
                .map(|i| to_segment(p, q[i], q[(i + 1) % n]))
                .fold(f64::INFINITY, f64::min)
        }
        Shape::Arrow { points, .. } => {
            let q = px(points);
            q.windows(2)
                .map(|w| to_segment(p, w[0], w[1]))
                .fold(f64::INFINITY, f64::min)
        }
        Shape::Circle { centre, radius } => {
            ((p - view.to_px(*centre)).norm() - view.len_px(*radius)).max(0.0)
        }
        Shape::Text { at, .. } => (p - view.to_px(*at)).norm(),
    }
}

#[test]
fn nothing_is_inked_far_from_every_primitive() {
    for name in SCENARIOS {
        let scenario = load(Path::new(&scenario_path(name))).unwrap();
        let picture = draw_point(&scenario, 0, ModeIndex::WEAKEST);
        let pixmap = render(&to_svg(&picture, name));
        let view = View::fit(&picture);
        let (mut blank, mut near) = (0, 0);
        let mut y = 5.0;
        while y < view.drawing_height {
            let mut x = 5.0;
            while x < WIDTH {
                let p = Vec2::new(x, y);
                let d = picture
                    .items
                    .iter()
                    .map(|i| match i.shape {
                        // A label reaches some 45 px from its anchor.
                        Shape::Text { .. } => distance_to_ink(&view, p, &i.shape) - 45.0,
                        _ => distance_to_ink(&view, p, &i.shape),
                    })
                    .fold(f64::INFINITY, f64::min);
                // Strokes are at most 6 px wide and arrow heads about 25 px long.
                if d > 30.0 {
                    assert_eq!(
                        colour_at(&pixmap, p),
                        [255, 255, 255],
                        "{name}: ({x}, {y}) is {d:.0} px from every primitive but inked"
                    );
                    blank += 1;
                } else if d == 0.0 {
                    near += 1;
                }
                x += 9.0;
            }
            y += 9.0;
        }
        assert!(
            blank > 1000 && near > 50,
            "{name}: {blank} blank, {near} on ink"
        );
    }
}

#[test]
fn draw_writes_to_results_by_default_and_names_the_point_in_its_caption() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = std::fs::canonicalize(scenario_path("paper_fig22_23_joint_angle")).unwrap();
    let out = graspopt()
        .current_dir(dir.path())
        .args([
            "draw",
            scenario.to_str().unwrap(),
            "--index",
            "400",
            "--mode",
            "2",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let svg =
        std::fs::read_to_string(dir.path().join("results/paper_fig22_23_joint_angle.svg")).unwrap();
    let s = load(&scenario).unwrap();
    let mut vars = vec![0.0; s.grid.vars.len()];
    s.grid.point(400, &mut vars);
    let picture = draw_point(&s, 400, ModeIndex::new(2).unwrap());
    assert!(picture.caption[0].contains("grid point 400: mode = "));
    assert!(picture.caption[0].contains(&format!(
        "theta = {}",
        graspopt::present::draw::picture::sci(vars[1])
    )));
    assert!(picture.caption[1].contains("weighted λ_min = "));
    assert!(picture.caption[2].contains("eigenvector 2"));
    for line in &picture.caption {
        let escaped = line
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        assert!(
            svg.contains(&escaped),
            "the SVG holds the caption line {line}"
        );
    }
}

/// The displaced outline and its nominal counterpart, point by point.
fn outline_pairs(picture: &Picture) -> Vec<(Vec2, Vec2)> {
    let pts = |role| -> Vec<Vec2> {
        picture
            .of_role(role)
            .flat_map(|i| match &i.shape {
                Shape::Polyline { points, .. } => points.clone(),
                other => panic!("an outline is a polyline, not {other:?}"),
            })
            .collect()
    };
    let (nominal, displaced) = (pts(Role::Object), pts(Role::Displaced));
    assert_eq!(nominal.len(), displaced.len());
    assert!(!nominal.is_empty());
    nominal.into_iter().zip(displaced).collect()
}

#[test]
fn displaced_outline_moves_with_the_eigenvector_sign() {
    for name in [
        "paper_ex1_rolling",
        "paper_ex1_sliding",
        "gravity_held_from_below",
    ] {
        let (scenario, grasp, analysis) = evaluated(name, 0);
        let info = graspopt::present::draw::point_info(&scenario, 0, &[]);
        for k in 1..=3u64 {
            let mode = ModeIndex::new(k).unwrap();
            let v = analysis.eigen.unwrap().vector(k as usize - 1);
            let mut flipped = analysis.clone();
            if let Some(e) = flipped.eigen.as_mut() {
                let c = -e.vectors.column(k as usize - 1);
                e.vectors.set_column(k as usize - 1, &c);
            }
            for (a, sign) in [(&analysis, 1.0), (&flipped, -1.0)] {
                let picture = graspopt::present::draw::picture(&grasp, a, &info, mode);
                let d = picture.displacement.expect("H has eigenvectors");
                assert_eq!(d.vector, v * sign);
                let object = grasp.object.pose;
                let inv = object.inverse();
                for (nominal, displaced) in outline_pairs(&picture) {
                    // First order: a point q of Σo moves by R_o (v_xy + v_ζ Ω q) per unit of ε.
                    let q = inv.apply(nominal);
                    let dir = object.apply_dir(Vec2::new(v.x, v.y) + perp(q) * v.z) * sign;
                    let moved = displaced - nominal;
                    assert!(
                        moved.dot(&dir) > 0.5 * moved.norm() * dir.norm(),
                        "{name} mode {k} sign {sign}: the point {q:?} moved by {moved:?}, not along {dir:?}"
                    );
                }
            }
        }
    }
}

/// `grasp` moved rigidly by `t`: the object pose, the finger bases, the forces and gravity.
fn moved_grasp(grasp: &Grasp, t: &Pose) -> Grasp {
    let mut g = grasp.clone();
    g.object.pose = t.compose(&grasp.object.pose);
    g.object.gravity = t.apply_dir(grasp.object.gravity);
    for f in &mut g.fingers {
        f.force = t.apply_dir(f.force);
        if let graspopt::model::Body::Chain { base, .. } = &mut f.body {
            *base = match *base {
                BasePlacement::Derived { angle } => BasePlacement::Derived {
                    angle: Angle::new(angle.rad() + t.theta()),
                },
                BasePlacement::Fixed(p) => BasePlacement::Fixed(t.compose(&p)),
            };
        }
    }
    g
}

fn assert_points_close(a: &[Vec2], b: &[Vec2], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (p, q) in a.iter().zip(b) {
        assert!((p - q).norm() <= tol, "{what}: {p:?} vs {q:?}");
    }
}

#[test]
fn a_grasp_moved_rigidly_gives_the_picture_moved() {
    for name in ["gravity_held_from_below", "paper_ex2_mixed"] {
        let (scenario, grasp, analysis) = evaluated(name, 0);
        let info = graspopt::present::draw::point_info(&scenario, 0, &[]);
        let first = graspopt::present::draw::picture(&grasp, &analysis, &info, ModeIndex::WEAKEST);
        let t = Pose::new(0.013, -0.007, 0.6);
        let moved = moved_grasp(&grasp, &t);
        let mut a2 = Analysis::with_capacity(moved.fingers.len());
        analyze_into(&moved, &Vec3::new(1.0, 1.0, 1.0), &mut a2);
        assert_eq!(a2.status, analysis.status);
        let second = graspopt::present::draw::picture(&moved, &a2, &info, ModeIndex::WEAKEST);
        let tol = 1e-9 * first.size;
        assert!((first.size - second.size).abs() <= tol);
        // Labels are placed in picture axes (text stays upright, `draw::labels`) and the centre
        // of rotation is marked only inside the axis-aligned view: both are compared apart.
        let texts = |p: &Picture| -> Vec<String> {
            p.of_role(Role::Label)
                .map(|i| match &i.shape {
                    Shape::Text { text, .. } => text.clone(),
                    other => panic!("a label is a text, not {other:?}"),
                })
                .collect()
        };
        assert_eq!(texts(&first), texts(&second), "{name}");
        let rigid = |p: &Picture| -> Vec<graspopt::present::draw::Item> {
            p.items
                .iter()
                .filter(|i| !matches!(i.role, Role::Label | Role::Centre))
                .cloned()
                .collect()
        };
        let (a_items, b_items) = (rigid(&first), rigid(&second));
        assert_eq!(a_items.len(), b_items.len(), "{name}");
        for (a, b) in a_items.iter().zip(&b_items) {
            let a = a.transformed(&t);
            assert_eq!(a.role, b.role);
            match (&a.shape, &b.shape) {
                (
                    Shape::Polyline {
                        points: p,
                        closed: c,
                    },
                    Shape::Polyline {
                        points: q,
                        closed: d,
                    },
                ) => {
                    assert_eq!(c, d);
                    assert_points_close(p, q, tol, name);
                }
                (Shape::Arrow { points: p, head: h }, Shape::Arrow { points: q, head: k }) => {
                    assert!((h - k).abs() <= tol);
                    assert_points_close(p, q, tol, name);
                }
                (
                    Shape::Circle {
                        centre: p,
                        radius: r,
                    },
                    Shape::Circle {
                        centre: q,
                        radius: s,
                    },
                ) => {
                    assert!((r - s).abs() <= tol);
                    assert_points_close(&[*p], &[*q], tol, name);
                }
                (Shape::Text { at: p, text: s }, Shape::Text { at: q, text: u }) => {
                    assert_eq!(s, u);
                    assert_points_close(&[*p], &[*q], tol, name);
                }
                (x, y) => panic!("{name}: {x:?} became {y:?}"),
            }
        }
        // The caption and the table say the same, but for the coordinates in Σb.
        let words = |p: &Picture| -> Vec<String> {
            p.caption
                .iter()
                .filter(|l| !l.starts_with("centre of rotation"))
                .cloned()
                .collect()
        };
        assert_eq!(words(&first), words(&second), "{name}");
        let cells = |p: &Picture| -> Vec<Vec<String>> {
            p.table
                .rows
                .iter()
                .map(|r| [0, 1, 4, 5].map(|k| r.cells[k].clone()).to_vec())
                .collect()
        };
        assert_eq!(cells(&first), cells(&second), "{name}");
        // The centre of rotation moves with the grasp.
        match (first.centre, second.centre) {
            (Some(Centre::Point { at: p, .. }), Some(Centre::Point { at: q, .. })) => {
                assert!((t.apply(p) - q).norm() <= 1e-6 * first.size, "{name}")
            }
            (
                Some(Centre::Translation { direction: a }),
                Some(Centre::Translation { direction: b }),
            ) => {
                assert!(graspopt::math::geometry::wrap_angle(a + t.theta() - b).abs() < 1e-9)
            }
            (a, b) => assert_eq!(a.is_none(), b.is_none(), "{name}: {a:?} and {b:?}"),
        }
    }
}

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

#[test]
fn shipped_pictures_are_what_draw_writes() {
    for name in ["paper_ex1_sliding", "paper_ex1_rolling", "paper_ex2_mixed"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(format!("{name}.svg"));
        graspopt()
            .args(["draw", &scenario_path(name), "-o", out.to_str().unwrap()])
            .assert()
            .success();
        let fresh = std::fs::read(&out).unwrap();
        let committed = std::fs::read(format!("results/{name}.svg")).unwrap();
        assert!(
            fresh == committed,
            "results/{name}.svg is not what `graspopt draw` writes: regenerate it"
        );
        // And the library gives the same document.
        let scenario = load(Path::new(&scenario_path(name))).unwrap();
        let picture = draw_point(&scenario, 0, ModeIndex::WEAKEST);
        assert_eq!(
            to_svg(&picture, &format!("{name}, grid point 0")).into_bytes(),
            fresh
        );
    }
}

#[test]
fn rolling_example_shows_the_rotation_of_table_2() {
    let scenario = load(Path::new(&scenario_path("paper_ex1_rolling"))).unwrap();
    let picture = draw_point(&scenario, 0, ModeIndex::WEAKEST);
    let d = picture.displacement.unwrap();
    assert!(
        d.vector.z.abs() > 0.99,
        "the weakest mode is mainly a rotation: {:?}",
        d.vector
    );
    let rotation_arcs = picture
        .of_role(Role::Motion)
        .filter(|i| matches!(&i.shape, Shape::Arrow { points, .. } if points.len() > 2))
        .count();
    assert_eq!(rotation_arcs, 1, "the rotation has its arrow");
}

fn grid_row(csv: &str, index: usize) -> std::collections::HashMap<String, String> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let header = r.headers().unwrap().clone();
    let row = r.records().nth(index).unwrap().unwrap();
    header
        .iter()
        .map(String::from)
        .zip(row.iter().map(String::from))
        .collect()
}

#[test]
fn analyze_index_reports_that_grid_point() {
    let name = "paper_fig22_23_joint_angle";
    for index in [0usize, 5, 400] {
        let out = graspopt()
            .args([
                "analyze",
                &scenario_path(name),
                "--format",
                "json",
                "--index",
            ])
            .arg(index.to_string())
            .output()
            .unwrap();
        assert!(out.status.success());
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let row = grid_row(&format!("results/{name}.csv"), index);
        assert_eq!(json["index"], serde_json::json!(index));
        assert_eq!(json["point"]["mode"].as_str().unwrap(), row["mode"]);
        assert_eq!(
            json["point"]["theta"].as_f64().unwrap(),
            row["theta"].parse::<f64>().unwrap()
        );
        assert_eq!(
            json["lambda_min"].as_f64().unwrap(),
            row["lambda_min"].parse::<f64>().unwrap()
        );
    }
}

#[test]
fn best_is_the_top_of_the_sweeps_best_list() {
    let name = "paper_fig22_23_joint_angle";
    let best = grid_row(&format!("results/{name}.best.csv"), 0);
    let index: u64 = best["index"].parse().unwrap();
    let out = graspopt()
        .args([
            "analyze",
            &scenario_path(name),
            "--format",
            "json",
            "--best",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("in process") && stderr.contains("no CSV"),
        "{stderr}"
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["index"], serde_json::json!(index));

    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("best.svg"), dir.path().join("index.svg"));
    graspopt()
        .args([
            "draw",
            &scenario_path(name),
            "--best",
            "-o",
            a.to_str().unwrap(),
        ])
        .assert()
        .success();
    graspopt()
        .args([
            "draw",
            &scenario_path(name),
            "--index",
            &index.to_string(),
            "-o",
        ])
        .arg(&b)
        .assert()
        .success();
    assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}

#[test]
fn mode_chooses_the_eigenvector() {
    let scenario = load(Path::new(&scenario_path("paper_ex1_rolling"))).unwrap();
    let (_, _, analysis) = evaluated("paper_ex1_rolling", 0);
    let e = analysis.eigen.unwrap();
    for k in 1..=3 {
        let d = draw_point(&scenario, 0, ModeIndex::new(k as u64).unwrap())
            .displacement
            .unwrap();
        assert_eq!(d.vector, e.vector(k - 1));
        assert_eq!(d.eigenvalue, e.values[k - 1]);
    }
}

#[test]
fn bad_input_is_exit_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.svg");
    let out = out.to_str().unwrap();
    let ex1 = scenario_path("paper_ex1_rolling");
    let cases: [(&[&str], &str); 7] = [
        (
            &["draw", &ex1, "--index", "1", "-o", out],
            "--index 1 is outside the grid",
        ),
        (
            &["draw", &ex1, "--mode", "0", "-o", out],
            "--mode 0 is outside 1..3",
        ),
        (
            &["draw", &ex1, "--mode", "4", "-o", out],
            "--mode 4 is outside 1..3",
        ),
        (
            &["draw", &ex1, "--best", "-o", out],
            "--best needs a [select] table",
        ),
        (
            &["analyze", &ex1, "--index", "3"],
            "--index 3 is outside the grid",
        ),
        (
            &["analyze", &ex1, "--best"],
            "--best needs a [select] table",
        ),
        (
            &[
                "draw",
                "scenarios/paper_fig22_23_joint_angle.toml",
                "--index",
                "722",
                "-o",
                out,
            ],
            "--index 722 is outside the grid, which has 722 point(s)",
        ),
    ];
    for (args, message) in cases {
        let r = graspopt().args(args).output().unwrap();
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8(r.stderr).unwrap();
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert!(
        !Path::new(out).exists(),
        "no picture is written on bad input"
    );
}
