//! The shape reproductions of the fuzzing session (`tests/data/fuzz/`, copies of the fuzzing session's
//! files; the two big ones, a 100,000-vertex polygon and a 10,000-segment SVG path, are generated
//! here) run through the command line: each ends with exit 0 or 2, an error names the field
//! (`object.shape.size[0]`, `object.shape.svg`, …) and the value, and no output, SVG pictures
//! included, holds a non-finite number (so none says `ok` beside one). Former hangs simply run
//! to completion here (CI would time out); their times are measured by hand, not asserted.

mod common;

use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new("tests/data/fuzz").join(format!("{name}.toml"))
}

/// `graspopt ARGS`: exit code, stdout, stderr (never a panic).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "graspopt {args:?} panicked: {stderr}"
    );
    (out.status.code().unwrap(), stdout, stderr)
}

/// `text` holds no non-finite number: no `NaN`, `inf` or `infinity` (any case) standing
/// alone, i.e. not inside a word such as `infeasible` or a file name such as `draw_nan_svg`
/// (`M-inf -inf` counts).
fn assert_finite(text: &str, what: &str) {
    let lower = text.to_ascii_lowercase();
    let b = lower.as_bytes();
    let word = |i: usize| b[i].is_ascii_alphanumeric() || b[i] == b'_';
    for token in ["nan", "inf", "infinity"] {
        for (i, _) in lower.match_indices(token) {
            let end = i + token.len();
            let alone = (i == 0 || !word(i - 1)) && (end == b.len() || !word(end));
            assert!(
                !alone,
                "{what} holds a non-finite number at byte {i}:\n{}",
                &text[i.saturating_sub(200)..(end + 200).min(text.len())]
            );
        }
    }
}

/// `check`, `analyze` and `draw` of `file` are all exit 2 with one message naming the file, the
/// field and every fragment, and nothing non-finite.
fn refused(file: &Path, field: &str, fragments: &[&str]) {
    let out = tempfile::tempdir().unwrap();
    let svg = out.path().join("x.svg");
    let f = file.to_str().unwrap();
    for args in [
        vec!["check", f],
        vec!["analyze", f],
        vec!["analyze", f, "--format", "json"],
        vec!["draw", f, "-o", svg.to_str().unwrap()],
    ] {
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}: {stdout}");
        assert_eq!(stderr.lines().count(), 1, "one message: {stderr}");
        let name = file.file_name().unwrap().to_str().unwrap();
        assert!(stderr.contains(name), "names the file: {stderr}");
        assert!(
            stderr.contains(&format!(": {field}: ")),
            "names {field}: {stderr}"
        );
        for frag in fragments {
            assert!(stderr.contains(frag), "{stderr:?} lacks {frag:?}");
        }
        assert_finite(&stderr, "the message");
    }
    assert!(!svg.exists(), "no picture of a refused scenario");
}

/// `check`, `analyze` (text and JSON) and `draw` of `file` all succeed, with finite outputs;
/// returns the JSON.
fn accepted(file: &Path) -> serde_json::Value {
    let out = tempfile::tempdir().unwrap();
    let svg = out.path().join("x.svg");
    let f = file.to_str().unwrap();
    let (code, stdout, stderr) = run(&["check", f]);
    assert_eq!((code, stdout.as_str(), stderr.as_str()), (0, "", ""));
    let (code, text, stderr) = run(&["analyze", f]);
    assert_eq!(code, 0, "{stderr}");
    assert_finite(&text, "analyze");
    let (code, json, stderr) = run(&["analyze", f, "--format", "json"]);
    assert_eq!(code, 0, "{stderr}");
    assert_finite(&json, "analyze --format json");
    let (code, _, stderr) = run(&["draw", f, "-o", svg.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert_finite(&std::fs::read_to_string(&svg).unwrap(), "the SVG");
    serde_json::from_str(&json).unwrap()
}

#[test]
fn tiny_polygon_coordinates_are_refused_not_a_panic() {
    refused(
        &data("panic_polygon_tiny_coordinates"),
        "object.shape.vertices[0]",
        &["edge 0", "1.414213562373095e-200 m", "at least 1e-30 m"],
    );
}

#[test]
fn huge_rectangles_are_refused_at_validation() {
    // Past √f64::MAX every number of a scenario is refused, whatever field it is in.
    for (name, value) in [
        ("draw_panic_huge_rectangle", "(got 1e308)"),
        ("draw_nan_svg_huge_rectangle", "(got 1e308)"),
        ("huge_shape_nan_H_status_ok", "(got 1e160)"),
    ] {
        refused(
            &data(name),
            "object.shape.size[0]",
            &[value, "square overflows"],
        );
    }
    // Below it, an outline length past 1e30 m is refused by the rule of outlines.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("huge_shape_1e100.toml");
    let text = common::edit(
        &common::read("tests/data/fuzz/huge_shape_nan_H_status_ok.toml"),
        "size = [1e160, 1e160]",
        "size = [1e100, 1e100]",
    );
    std::fs::write(&file, text).unwrap();
    refused(
        &file,
        "object.shape.size[0]",
        &["1e100 m", "1e-30 to 1e30 m", "polar moment"],
    );
}

#[test]
fn a_subnormal_corner_radius_is_refused() {
    let text = common::edit(
        &common::read("tests/data/fuzz/draw_nan_svg_huge_rectangle.toml"),
        "size = [1e308, 1e308]",
        "size = [0.1, 0.1]",
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("subnormal_fillet.toml");
    std::fs::write(&file, text).unwrap();
    refused(
        &file,
        "object.shape.corner_radius",
        &["1e-320 m", "or 0 for sharp corners"],
    );
}

#[test]
fn ellipses_of_extreme_size_are_refused_with_the_key() {
    refused(
        &data("ellipse_huge_axes_hang"),
        "object.shape.semi_axes[0]",
        &["(got 1e200)", "square overflows"],
    );
    // Formerly `κo = NaN` in the message.
    refused(
        &data("ellipse_tiny_axes_nan_curvature_message"),
        "object.shape.semi_axes[0]",
        &["1e-200 m"],
    );
}

#[test]
fn a_slender_ellipse_is_valid_and_exact() {
    // Aspect ratio 1e7 (formerly a hang): a valid ellipse, tabulated with graded panels.
    let json = accepted(&data("ellipse_extreme_aspect_hang"));
    let c = &json["fingers"][0]["contact"];
    let (a, b) = (0.02, 2e-9);
    // At s = 0 the contact is (a, 0) with curvature a/b².
    assert_eq!(c["point"][0].as_f64(), Some(a));
    let k = c["curvature"].as_f64().unwrap();
    assert!((k - a / (b * b)).abs() <= 1e-12 * a / (b * b), "{k}");
    let o =
        graspopt::mechanics::shape::Outline::new(&graspopt::mechanics::shape::ShapeSpec::Ellipse {
            semi_axes: [a, b],
        })
        .unwrap();
    // At s = 1/4 the end of the minor axis, curvature b/a².
    let graspopt::mechanics::shape::Location::Smooth(q) = o.at(0.25) else {
        panic!("no corner on an ellipse")
    };
    assert!(
        (q.point - graspopt::math::geometry::Vec2::new(0.0, b)).norm() <= 1e-12 * o.perimeter()
    );
    assert!((q.curvature - b / (a * a)).abs() <= 1e-9 * b / (a * a));
}

#[test]
fn svg_coordinates_beyond_the_range_are_refused() {
    refused(
        &data("svg_cubic_huge_coordinates_hang"),
        "object.shape.svg",
        &["segment 0", "5e153 m", "within ±1e30 m"],
    );
}

#[test]
fn self_intersecting_and_retraced_paths_are_refused() {
    // A figure eight whose lobes meet at (0, 0): segment 0 leaves it, segment 3 returns.
    refused(
        &data("svg_self_intersecting_accepted_signed_area_mass"),
        "object.shape.svg",
        &["not simple", "at (0, 0)", "segment 0 meets segment 3"],
    );
    // A square traced twice touches itself at its corners.
    refused(
        &data("svg_traced_twice_double_mass"),
        "object.shape.svg",
        &["not simple", "(-0.02, -0.02)"],
    );
}

/// The fingers of the two big reproductions (a circle of radius 0.02 held at s ≈ 0 and 0.5).
const FINGERS: &str = r#"
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [3, 0]
[finger.contact]
at = 0.000001
mode = "rolling"
friction = 0.5

[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-3, 0]
[finger.contact]
at = 0.500001
mode = "rolling"
friction = 0.5
"#;

#[test]
fn a_polygon_of_100k_vertices_validates_and_is_analysed() {
    // polygon_100k_vertices_check_hang.toml: 100,000 vertices of the circle of radius 0.02,
    // 12 decimals (formerly O(n²) in `check`, which hung).
    let n = 100_000;
    let vertices: Vec<String> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            format!("[{:.12}, {:.12}]", 0.02 * a.cos(), 0.02 * a.sin())
        })
        .collect();
    let text = format!(
        "name = \"polygon_100k\"\n\n[object.shape]\ntype = \"polygon\"\nvertices = [{}]\n{FINGERS}",
        vertices.join(", ")
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("polygon_100k_vertices_check_hang.toml");
    std::fs::write(&file, &text).unwrap();
    let json = accepted(&file);
    assert_eq!(json["status"], "not_in_equilibrium", "{json}");
    // The same polygon with one vertex pushed across the circle is not simple.
    let bad = text.replacen(
        &vertices[50_000],
        &format!("[{:.12}, {:.12}]", 0.03, 0.0),
        1,
    );
    std::fs::write(&file, bad).unwrap();
    let (code, _, stderr) = run(&["check", file.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("object.shape.vertices: the polygon is not simple: edge"),
        "{stderr}"
    );
}

#[test]
fn an_svg_syntax_error_names_one_position_in_linear_time() {
    // svg_syntax_error_quadratic_time_10k_segments.toml: 10,000 segments of the circle of radius
    // 0.02 with `L x` in the middle (formerly 38 s: each prefix was parsed again).
    let n = 10_000;
    let mut d = String::new();
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        let cmd = if k == 0 { "M" } else { "L" };
        if k == n / 2 {
            d.push_str(&format!("L x {:.9} {:.9} ", 0.02 * a.cos(), 0.02 * a.sin()));
        } else {
            d.push_str(&format!(
                "{cmd} {:.9} {:.9} ",
                0.02 * a.cos(),
                0.02 * a.sin()
            ));
        }
    }
    d.push('Z');
    let position = d.find("L x").unwrap() + 2;
    let text = format!(
        "name = \"svg_syntax_error_slow\"\n\n[object.shape]\ntype = \"path\"\nsvg = \"{d}\"\n{FINGERS}"
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir
        .path()
        .join("svg_syntax_error_quadratic_time_10k_segments.toml");
    std::fs::write(&file, &text).unwrap();
    let (code, _, stderr) = run(&["check", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains(&format!(
            "object.shape.svg: syntax error at character {position} (counted from 0; the text there: \"x -0.0200000\")"
        )),
        "{stderr}"
    );
    // One position only: no second number of the tokenizer's own.
    assert!(!stderr.contains("position"), "{stderr}");
    // The same path without the error is a valid 10,000-segment outline.
    let fine = text.replace("L x ", "L ");
    std::fs::write(&file, fine).unwrap();
    accepted(&file);
}

#[test]
fn a_swept_shape_out_of_range_is_that_points_invalid_input() {
    let text = common::edit(
        &common::read("tests/data/fuzz/huge_shape_nan_H_status_ok.toml"),
        "size = [1e160, 1e160]",
        "size = [\"w\", \"w\"]",
    ) + "[sweep]\nw = { values = [1e29, 1e100, 0.04] }\n";
    let (_dir, csv) = common::sweep_text(&text);
    let csv = std::fs::read_to_string(csv).unwrap();
    assert_finite(&csv, "the CSV");
    let status: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap())
        .collect();
    // 1e29 m: a representable square around the fingers, which are inside it.
    // 0.04 m: the square whose edges the contacts are on, from outside.
    assert_eq!(status, ["collision", "invalid_input", "ok"], "{csv}");
}

#[test]
fn a_picture_leaves_out_what_is_not_finite_and_says_so() {
    use graspopt::analysis::{analyze_into, Analysis};
    use graspopt::present::draw::{picture, to_svg, ModeIndex};
    let s = common::scenario(&common::read("scenarios/paper_ex1_rolling.toml"));
    let mut ev = graspopt::run::point::PointEvaluator::new(&s);
    ev.evaluate(0);
    let mut grasp = ev.grasp().clone();
    // A centre of gravity that is not a number (what an overflow upstream would leave).
    grasp.object.com = graspopt::math::geometry::Vec2::new(f64::NAN, 0.0);
    let mut analysis = Analysis::with_capacity(grasp.fingers.len());
    analyze_into(
        &grasp,
        &graspopt::math::geometry::Vec3::new(1.0, 1.0, 1.0),
        &mut analysis,
    );
    let info = graspopt::present::draw::point_info(&s, 0, &[]);
    let pic = picture(&grasp, &analysis, &info, ModeIndex::WEAKEST);
    assert!(pic.items.iter().all(|i| i.is_finite()));
    let last = pic.caption.last().unwrap();
    assert!(
        last.starts_with("left out: ") && last.contains("centre of gravity"),
        "{:?}",
        pic.caption
    );
    assert_finite(&to_svg(&pic, "picture"), "the SVG");
}

/// A seeded fuzz target for outlines: random shapes with magnitudes from 1e-320 to 1e308,
/// random polygons and random SVG path data (every command, extreme numbers, crossings).
/// `Outline::new` never panics or hangs; where it accepts a shape, its perimeter and mass
/// properties are finite and positive and every point, normal, curvature and signed distance
/// it gives is finite.
mod random_outlines {
    use graspopt::math::geometry::Vec2;
    use graspopt::mechanics::shape::{Location, Outline, ShapeSpec};
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    /// A magnitude 10^e, e in −320…308, with a random sign where `signed`.
    fn magnitude(signed: bool) -> impl Strategy<Value = f64> {
        (-320i32..=308, 1.0f64..10.0, any::<bool>()).prop_map(move |(e, m, neg)| {
            let v = m * 10f64.powi(e);
            if signed && neg {
                -v
            } else {
                v
            }
        })
    }

    /// Mostly ordinary lengths (1e-3…1), sometimes extreme ones.
    fn length() -> impl Strategy<Value = f64> {
        prop_oneof![4 => 1e-3f64..1.0, 1 => magnitude(false), 1 => Just(0.0)]
    }

    fn coordinate() -> impl Strategy<Value = f64> {
        prop_oneof![6 => -0.05f64..0.05, 1 => magnitude(true)]
    }

    fn svg() -> impl Strategy<Value = String> {
        let command = (0usize..12, prop::collection::vec(coordinate(), 7)).prop_map(|(k, v)| {
            let f = |x: f64| format!("{x}");
            match k {
                0 | 1 => format!("L {} {}", f(v[0]), f(v[1])),
                2 => format!("l {} {}", f(v[0]), f(v[1])),
                3 => format!("H {}", f(v[0])),
                4 => format!("v {}", f(v[1])),
                5 | 6 => format!(
                    "C {} {} {} {} {} {}",
                    f(v[0]),
                    f(v[1]),
                    f(v[2]),
                    f(v[3]),
                    f(v[4]),
                    f(v[5])
                ),
                7 => format!("S {} {} {} {}", f(v[0]), f(v[1]), f(v[2]), f(v[3])),
                8 => format!("Q {} {} {} {}", f(v[0]), f(v[1]), f(v[2]), f(v[3])),
                9 => format!("T {} {}", f(v[0]), f(v[1])),
                10 => format!(
                    "A {} {} {} {} {} {} {}",
                    f(v[0].abs()),
                    f(v[1].abs()),
                    f(v[2] * 3000.0),
                    u8::from(v[3] > 0.0),
                    u8::from(v[4] > 0.0),
                    f(v[5]),
                    f(v[6])
                ),
                _ => "x".to_owned(),
            }
        });
        (
            coordinate(),
            coordinate(),
            prop::collection::vec(command, 1..8),
            any::<bool>(),
        )
            .prop_map(|(x, y, cmds, z)| {
                format!("M {x} {y} {}{}", cmds.join(" "), if z { " Z" } else { "" })
            })
    }

    /// A star-shaped loop of `n` points (angles in order, random radii) at a random scale:
    /// mostly simple, sometimes extreme in size.
    fn star() -> impl Strategy<Value = Vec<[f64; 2]>> {
        (
            prop::collection::vec((0.0f64..1.0, 0.3f64..1.0), 3..24),
            prop_oneof![6 => Just(0.03), 1 => magnitude(false)],
        )
            .prop_map(|(pts, scale)| {
                let n = pts.len() as f64;
                pts.iter()
                    .enumerate()
                    .map(|(k, (jitter, r))| {
                        let a = std::f64::consts::TAU * (k as f64 + 0.8 * jitter) / n;
                        [scale * r * a.cos(), scale * r * a.sin()]
                    })
                    .collect()
            })
    }

    /// SVG data through the points of a star: each step a line, a cubic or a quadratic with
    /// control points off the chord, or an arc (either flag), closed by `Z`.
    fn star_svg() -> impl Strategy<Value = String> {
        (
            star(),
            prop::collection::vec((0usize..5, -0.6f64..0.6, -0.6f64..0.6), 24),
        )
            .prop_map(|(pts, kinds)| {
                let mut d = format!("M {} {}", pts[0][0], pts[0][1]);
                let n = pts.len();
                for k in 1..=n {
                    let (a, b) = (pts[k - 1], pts[k % n]);
                    let (kind, u, w) = kinds[k % kinds.len()];
                    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                    // A control point beside the chord.
                    let c = |t: f64, off: f64| (a[0] + t * dx - off * dy, a[1] + t * dy + off * dx);
                    let (c1, c2) = (c(0.3, u), c(0.7, w));
                    d.push_str(&match kind {
                        0 => format!(" L {} {}", b[0], b[1]),
                        1 => format!(" C {} {} {} {} {} {}", c1.0, c1.1, c2.0, c2.1, b[0], b[1]),
                        2 => format!(" Q {} {} {} {}", c1.0, c1.1, b[0], b[1]),
                        _ => {
                            let chord = dx.hypot(dy);
                            format!(
                                " A {} {} {} 0 {} {} {}",
                                chord * (0.5 + u.abs()),
                                chord * (0.5 + w.abs() * 3.0),
                                u * 180.0,
                                u8::from(w > 0.0),
                                b[0],
                                b[1]
                            )
                        }
                    });
                }
                d + " Z"
            })
    }

    fn spec() -> impl Strategy<Value = ShapeSpec> {
        prop_oneof![
            length().prop_map(|radius| ShapeSpec::Circle { radius }),
            (length(), length()).prop_map(|(a, b)| ShapeSpec::Ellipse { semi_axes: [a, b] }),
            (length(), length(), prop_oneof![Just(0.0), length()]).prop_map(|(w, h, r)| {
                ShapeSpec::Rectangle {
                    size: [w, h],
                    corner_radius: r * 0.1,
                }
            }),
            (
                prop_oneof![
                    3 => star(),
                    1 => prop::collection::vec((coordinate(), coordinate()), 3..24)
                        .prop_map(|v| v.into_iter().map(|(x, y)| [x, y]).collect())
                ],
                prop_oneof![3 => Just(0.0), 1 => 0.0f64..0.003, 1 => length()]
            )
                .prop_map(|(vertices, corner_radius)| ShapeSpec::Polygon {
                    vertices,
                    corner_radius,
                }),
            prop_oneof![2 => star_svg(), 1 => svg()].prop_map(|svg| ShapeSpec::Path { svg }),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 3000,
            rng_seed: RngSeed::Fixed(0x6675_7a7a_5f73_6870),
            ..ProptestConfig::default()
        })]
        #[test]
        fn outlines_are_refused_or_finite(spec in spec()) {
            let Ok(o) = Outline::new(&spec) else {
                return Ok(());
            };
            let m = o.mass_properties();
            prop_assert!(o.perimeter().is_finite() && o.perimeter() > 0.0);
            prop_assert!(m.area.is_finite() && m.area > 0.0, "{:?}", m);
            prop_assert!(m.polar_inertia.is_finite() && m.polar_inertia > 0.0, "{:?}", m);
            prop_assert!(m.centroid.x.is_finite() && m.centroid.y.is_finite());
            let (lo, hi) = o.bounds();
            for k in 0..64 {
                let s = (k as f64 + 0.37) / 64.0;
                match o.at(s) {
                    Location::Smooth(c) => {
                        prop_assert!(c.point.x.is_finite() && c.point.y.is_finite());
                        prop_assert!(c.normal.is_finite() && c.curvature.is_finite(), "{:?}", c);
                        prop_assert!((c.n.norm() - 1.0).abs() < 1e-12);
                    }
                    Location::Corner { point } => {
                        prop_assert!(point.x.is_finite() && point.y.is_finite());
                    }
                }
                let p = lo + (hi - lo).component_mul(&Vec2::new(
                    (k as f64 * 0.618_034) % 1.0 * 1.4 - 0.2,
                    (k as f64 * 0.414_214) % 1.0 * 1.4 - 0.2,
                ));
                prop_assert!(o.signed_distance(p).is_finite(), "{p:?}");
            }
        }
    }
}
