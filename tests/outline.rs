//! Outlines: where things are on them (`docs/scenario.md`, "Where things are: `graspopt outline`"):
//! `graspopt outline` on every kind of shape, contacts `at = { piece | edge, t }` against the
//! equivalent `at = s`, SVG `scale`/`flip_y`, `corner_angle`, and the errors of each.

mod common;

use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;
use serde_json::Value;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `graspopt outline FILE --format json ARGS` on `text` (which must succeed).
fn outline_json(text: &str, args: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let mut all = vec!["outline", path.to_str().unwrap(), "--format", "json"];
    all.extend_from_slice(args);
    common::run_json(&all)
}

/// `graspopt outline FILE` (text) on `text`.
fn outline_text(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    common::run_text(&["outline", path.to_str().unwrap()])
}

/// Runs `graspopt ARGS… FILE` on `text` and returns the exit code and stderr.
fn fails(text: &str, command: &str, args: &[&str]) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .arg(command)
        .arg(&path)
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (out.status.code().unwrap(), stderr)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn pt(v: &Value) -> [f64; 2] {
    [f(&v[0]), f(&v[1])]
}

/// The pieces tile the boundary: each starts where the one before ends (in `s` and in
/// space), their lengths add up to the perimeter, and each range of `s` spans its length.
fn assert_tiles(o: &Value) {
    let p = f(&o["perimeter"]);
    let pieces = o["pieces"].as_array().unwrap();
    let total: f64 = pieces.iter().map(|q| f(&q["length"])).sum();
    assert!((total - p).abs() <= 1e-12 * p, "Σ length {total} vs {p}");
    for (k, q) in pieces.iter().enumerate() {
        assert_eq!(q["index"], k);
        let next = &pieces[(k + 1) % pieces.len()];
        let [s0, s1] = [f(&q["s"][0]), f(&q["s"][1])];
        let span = if s1 >= s0 { s1 - s0 } else { s1 + 1.0 - s0 };
        assert!(
            (span * p - f(&q["length"])).abs() <= 1e-12 * p,
            "piece {k}: {q}"
        );
        let s_next = f(&next["s"][0]);
        assert!(
            (s1 - s_next).abs() <= 1e-12 || (s1 - 1.0 - s_next).abs() <= 1e-12,
            "piece {k} ends at s = {s1}, the next starts at {s_next}"
        );
        let (e, b) = (pt(&q["end"]), pt(&next["start"]));
        assert!(
            (e[0] - b[0]).hypot(e[1] - b[1]) <= 1e-12 * p,
            "piece {k} ends at {e:?}, the next starts at {b:?}"
        );
    }
    // Piece 0 contains s = 0.
    let [s0, s1] = [f(&pieces[0]["s"][0]), f(&pieces[0]["s"][1])];
    assert!(s0 == 0.0 || s0 > s1, "piece 0 contains s = 0: {s0}, {s1}");
}

fn kinds(o: &Value) -> Vec<String> {
    o["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| q["kind"].as_str().unwrap().to_owned())
        .collect()
}

const RECT: &str = "type = \"rectangle\"\nsize = [0.04, 0.02]";
const RECT_FILLETS: &str = "type = \"rectangle\"\nsize = [0.04, 0.02]\ncorner_radius = 0.005";

#[test]
fn circle_and_ellipse_are_one_piece_without_corners() {
    let o = outline_json(
        &common::one_finger_on("type = \"circle\"\nradius = 0.02", "", "0", ""),
        &[],
    );
    assert_eq!(kinds(&o), ["arc"]);
    assert_tiles(&o);
    assert_eq!(f(&o["perimeter"]), 2.0 * PI * 0.02);
    assert_eq!(f(&o["area"]), PI * 0.02 * 0.02);
    assert_eq!(pt(&o["pieces"][0]["start"]), [0.02, 0.0]);
    assert_eq!(o["corners"].as_array().unwrap().len(), 0);
    // No mass given: the polar moment per unit mass, r²/2, and it says so.
    assert_eq!(o["mass"], Value::Null);
    assert_eq!(o["inertia_per_unit_mass"], true);
    assert!(common::rel(f(&o["inertia"]), 0.5 * 0.02 * 0.02) <= 1e-15);
    let text = outline_text(&common::one_finger_on(
        "type = \"circle\"\nradius = 0.02",
        "",
        "0",
        "",
    ));
    assert!(text.contains("per unit mass"), "{text}");
    assert!(text.contains("mass       none"), "{text}");

    let e = common::one_finger_on(
        "type = \"ellipse\"\nsemi_axes = [0.03, 0.01]",
        "mass = 2",
        "0",
        "",
    );
    let o = outline_json(&e, &[]);
    assert_eq!(kinds(&o), ["ellipse"]);
    assert_tiles(&o);
    assert_eq!(f(&o["mass"]), 2.0);
    assert_eq!(o["inertia_per_unit_mass"], false);
    // A uniform elliptical disc: I = m (a² + b²)/4.
    let expect = 2.0 * (0.03f64.powi(2) + 0.01f64.powi(2)) / 4.0;
    assert!(common::rel(f(&o["inertia"]), expect) <= 1e-14);
}

#[test]
fn a_sharp_rectangle_has_four_edges_four_corners_and_edge_0_wraps() {
    let o = outline_json(&common::one_finger_on(RECT, "density = 1000", "0", ""), &[]);
    assert_eq!(kinds(&o), ["line"; 4]);
    assert_tiles(&o);
    // Perimeter 0.12: edge 0 (right) from s = 0.9583… through 0 to 0.0416….
    let p0 = &o["pieces"][0];
    assert!(f(&p0["s"][0]) > f(&p0["s"][1]));
    assert!((f(&p0["s"][1]) - 0.01 / 0.12).abs() <= 1e-15);
    assert_eq!(pt(&p0["start"]), [0.02, -0.01]);
    assert_eq!(pt(&p0["end"]), [0.02, 0.01]);
    let corners = o["corners"].as_array().unwrap();
    assert_eq!(corners.len(), 4);
    for (c, s) in corners.iter().zip([0.01, 0.05, 0.07, 0.11]) {
        assert!((f(&c["s"]) - s / 0.12).abs() <= 1e-15, "{c}");
        assert!((f(&c["turn"]) - FRAC_PI_2).abs() <= 1e-15, "{c}");
    }
    assert_eq!(o["edges"], serde_json::json!([0, 1, 2, 3]));
    // Mass and inertia of a 0.04 × 0.02 plate of 1000 kg/m²: m (w² + h²)/12.
    let m = 1000.0 * 0.04 * 0.02;
    assert!(common::rel(f(&o["mass"]), m) <= 1e-15);
    assert!(
        common::rel(
            f(&o["inertia"]),
            m * (0.04f64.powi(2) + 0.02f64.powi(2)) / 12.0
        ) <= 1e-13
    );
    let text = outline_text(&common::one_finger_on(RECT, "density = 1000", "0", ""));
    for needle in [
        "perimeter  0.12 m",
        "kg·m² about the centroid",
        "Corners (",
        "turn = 1.57079632679 rad",
        // s = 0 is the middle of edge 0 (which wraps through it), not that piece's start.
        "from s = 0 at [0.02, 0];",
    ] {
        assert!(text.contains(needle), "{needle:?} in\n{text}");
    }
}

#[test]
fn a_filleted_rectangle_alternates_lines_and_fillets_without_corners() {
    let o = outline_json(&common::one_finger_on(RECT_FILLETS, "", "0", ""), &[]);
    assert_eq!(
        kinds(&o),
        ["line", "fillet", "line", "fillet", "line", "fillet", "line", "fillet"]
    );
    assert_tiles(&o);
    assert_eq!(o["corners"].as_array().unwrap().len(), 0);
    assert_eq!(o["edges"], serde_json::json!([0, 2, 4, 6]));
    // The right edge between its fillets: 0.02 − 2·0.005.
    assert!((f(&o["pieces"][0]["length"]) - 0.01).abs() <= 1e-17);
    assert!((f(&o["pieces"][1]["length"]) - 0.005 * FRAC_PI_2).abs() <= 1e-17);
}

const CCW: &str = "type = \"polygon\"\nvertices = [[0, 0], [0.04, 0], [0.04, 0.03], [0.01, 0.03]]";
const CW: &str = "type = \"polygon\"\nvertices = [[0, 0], [0.01, 0.03], [0.04, 0.03], [0.04, 0]]";

#[test]
fn polygon_edges_follow_the_vertices_whatever_the_orientation() {
    for (shape, edge_of_piece) in [(CCW, [0, 1, 2, 3]), (CW, [0, 3, 2, 1])] {
        let o = outline_json(&common::one_finger_on(shape, "", "0", ""), &[]);
        assert_tiles(&o);
        assert_eq!(kinds(&o), ["line"; 4]);
        let edges: Vec<usize> = o["edges"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        // Edge K of the data is the piece that runs between vertices[K] and vertices[K+1].
        let v: Vec<[f64; 2]> = match shape {
            s if s == CCW => vec![[0.0, 0.0], [0.04, 0.0], [0.04, 0.03], [0.01, 0.03]],
            _ => vec![[0.0, 0.0], [0.01, 0.03], [0.04, 0.03], [0.04, 0.0]],
        };
        for k in 0..4 {
            let q = &o["pieces"][edges[k]];
            let (a, b) = (v[k], v[(k + 1) % 4]);
            let ends = [pt(&q["start"]), pt(&q["end"])];
            let forward = ends == [a, b];
            let backward = ends == [b, a];
            assert!(forward || backward, "edge {k}: {q}");
            // u runs counter-clockwise: backwards along a clockwise list.
            assert_eq!(backward, shape == CW, "edge {k}");
            assert_eq!(edge_of_piece[edges[k]], k);
        }
    }
}

#[test]
fn svg_pieces_are_its_segments_with_their_kinds() {
    // A line, a quadratic, a circular arc (split into quarter turns inside: one piece), an
    // elliptical arc, a cubic and the closing line.
    let svg = "type = \"path\"\nsvg = \"M 0 0 L 0.04 0 Q 0.05 0.005 0.05 0.01 A 0.01 0.01 0 0 1 0.04 0.02 \
               A 0.01 0.005 0 0 1 0.03 0.02 C 0.02 0.03 0.01 0.03 0 0.02 Z\"";
    let o = outline_json(&common::one_finger_on(svg, "density = 1", "0.1", ""), &[]);
    assert_eq!(
        kinds(&o),
        ["line", "quadratic", "arc", "ellipse", "cubic", "line"]
    );
    assert_tiles(&o);
    assert_eq!(pt(&o["pieces"][0]["start"]), [0.0, 0.0]);
    // Corners: the start (line → closing line) and the junctions that turn.
    let corners = o["corners"].as_array().unwrap();
    assert_eq!(f(&corners[0]["s"]), 0.0, "the junction at s = 0 is listed");
    assert!(common::rel(f(&corners[0]["turn"]), FRAC_PI_2) <= 1e-12);
    // The same data clockwise is traversed counter-clockwise from the same first point.
    let cw = "type = \"path\"\nsvg = \"M 0 0 L 0 0.02 C 0.01 0.03 0.02 0.03 0.03 0.02 \
              A 0.01 0.005 0 0 0 0.04 0.02 A 0.01 0.01 0 0 0 0.05 0.01 Q 0.05 0.005 0.04 0 Z\"";
    let r = outline_json(&common::one_finger_on(cw, "density = 1", "0.1", ""), &[]);
    assert_eq!(
        kinds(&r),
        ["line", "quadratic", "arc", "ellipse", "cubic", "line"]
    );
    assert_tiles(&r);
    assert!(common::rel(f(&r["area"]), f(&o["area"])) <= 1e-12);
    for (a, b) in o["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .zip(r["pieces"].as_array().unwrap())
    {
        for key in ["start", "end"] {
            let (p, q) = (pt(&a[key]), pt(&b[key]));
            assert!((p[0] - q[0]).hypot(p[1] - q[1]) <= 1e-12, "{a} {b}");
        }
    }
}

/// The contact of finger 0 at grid point `index`: point, normal and curvature, and the status.
fn contact(text: &str, index: u64) -> ([f64; 2], f64, f64, Status) {
    let s = common::scenario(text);
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(index);
    let c = &ev.grasp().fingers[0].contact;
    (
        [c.point.x, c.point.y],
        c.normal.rad(),
        c.kappa_o,
        ev.analysis().status,
    )
}

/// `at = { piece | edge, t }` is `at = s` at the `s` the listing gives for it.
#[test]
fn a_path_s_last_piece_ends_at_1_and_does_not_wrap() {
    // A half disc, drawn from its `M` point: the line, then the arc back to the start. The
    // arc's summed length rounds past the perimeter, and its end was listed at s = 1.3e-16
    // (start > end: the mark of the piece that wraps through s = 0, which a path has none of).
    let text = r#"
name = "half"
[object]
density = 2
[object.shape]
type = "path"
svg = "M 0 0 L 20 0 A 10 10 0 0 1 0 0 Z"
scale = 0.001
[[finger]]
name = "a"
locator = true
tip_radius = 0.001
stiffness = { prismatic = [1000, 1000] }
force = [1, 0]
[finger.contact]
at = 0.3
mode = "rolling"
friction = 0.5
"#;
    let o = outline_json(text, &[]);
    assert_tiles(&o);
    let pieces = o["pieces"].as_array().unwrap();
    assert_eq!(kinds(&o), ["line", "arc"]);
    let p = 0.02 + PI * 0.01;
    assert!((f(&o["perimeter"]) - p).abs() <= 1e-15 * p);
    assert_eq!(pt(&pieces[0]["s"]), [0.0, f(&pieces[1]["s"][0])]);
    assert!((f(&pieces[1]["s"][0]) - 0.02 / p).abs() <= 1e-15);
    assert_eq!(f(&pieces[1]["s"][1]), 1.0, "{}", pieces[1]);
    // The text's `s to` and `to (m)` columns: 1 and the perimeter, not ~1e-16 and ~1e-18.
    let t = outline_text(text);
    let arc = t
        .lines()
        .find(|l| l.trim_start().starts_with("1  arc"))
        .unwrap();
    let cols: Vec<&str> = arc.split_whitespace().collect();
    assert_eq!((cols[3], cols[5]), ("1", "0.0514159265359"), "{t}");
}

#[test]
fn at_by_piece_or_edge_is_at_s_on_the_listed_range() {
    for shape in [
        RECT,
        RECT_FILLETS,
        CCW,
        CW,
        "type = \"ellipse\"\nsemi_axes = [0.03, 0.01]",
    ] {
        let o = outline_json(&common::one_finger_on(shape, "", "0", ""), &[]);
        let p = f(&o["perimeter"]);
        let pieces = o["pieces"].as_array().unwrap();
        let mut refs: Vec<(String, usize)> = (0..pieces.len())
            .map(|k| (format!("piece = {k}"), k))
            .collect();
        for (k, e) in o["edges"].as_array().unwrap().iter().enumerate() {
            refs.push((format!("edge = {k}"), e.as_u64().unwrap() as usize));
        }
        for (name, k) in refs {
            let q = &pieces[k];
            for u in [0.1, 0.5, 0.9] {
                let [s0, s1] = [f(&q["s"][0]), f(&q["s"][1])];
                let span = if s1 >= s0 { s1 - s0 } else { s1 + 1.0 - s0 };
                let s = (s0 + u * span).rem_euclid(1.0);
                let by_piece = contact(
                    &common::one_finger_on(shape, "", &format!("{{ {name}, t = {u} }}"), ""),
                    0,
                );
                let by_s = contact(&common::one_finger_on(shape, "", &format!("{s:?}"), ""), 0);
                let d = (by_piece.0[0] - by_s.0[0]).hypot(by_piece.0[1] - by_s.0[1]);
                assert!(d <= 1e-12 * p, "{shape} {name} t = {u}: {d:e}");
                assert!((by_piece.1 - by_s.1).sin().abs() <= 1e-12, "{name} {u}");
                assert_eq!(by_piece.2, by_s.2, "{name} {u}");
                assert_eq!(by_piece.3, by_s.3);
            }
        }
    }
}

#[test]
fn the_middle_of_a_right_angle_fillet_has_the_normal_pi_over_4() {
    // Piece 1 is the top-right fillet of the rectangle: from the right edge to the top one.
    let (p, normal, kappa, _) = contact(
        &common::one_finger_on(RECT_FILLETS, "", "{ piece = 1, t = 0.5 }", ""),
        0,
    );
    assert!((normal - FRAC_PI_4).abs() <= f64::EPSILON, "{normal}");
    assert_eq!(kappa, 200.0);
    let c = [
        0.015 + 0.005 * FRAC_PI_4.cos(),
        0.005 + 0.005 * FRAC_PI_4.sin(),
    ];
    assert!((p[0] - c[0]).hypot(p[1] - c[1]) <= 1e-17, "{p:?}");
    // The same fillet of a polygon turning by 90°, written clockwise: its fillet at
    // vertices[1] = (0.04, 0.03) is between the edges that meet there.
    let poly = "type = \"polygon\"\nvertices = [[0, 0], [0, 0.03], [0.04, 0.03], [0.04, 0]]\ncorner_radius = 0.005";
    let o = outline_json(&common::one_finger_on(poly, "", "0", ""), &[]);
    let k = o["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .position(|q| q["kind"] == "fillet" && f(&q["start"][0]) == 0.04)
        .unwrap();
    let (_, normal, _, _) = contact(
        &common::one_finger_on(poly, "", &format!("{{ piece = {k}, t = 0.5 }}"), ""),
        0,
    );
    // Through s and the fillet's own start angle: a few rounding units (the contract: 1e-12).
    assert!((normal - FRAC_PI_4).abs() <= 1e-14, "{normal}");
}

#[test]
fn edges_run_between_the_fillets_and_end_at_the_tangent_points() {
    // Edge 1 of the filleted rectangle is the top: from (0.015, 0.01) to (−0.015, 0.01).
    let (a, na, ka, sa) = contact(
        &common::one_finger_on(RECT_FILLETS, "", "{ edge = 1, t = 0 }", ""),
        0,
    );
    let (b, _, _, sb) = contact(
        &common::one_finger_on(RECT_FILLETS, "", "{ edge = 1, t = 1 }", ""),
        0,
    );
    assert!(sa != Status::Corner && sb != Status::Corner, "{sa} {sb}");
    assert!(
        (a[0] - 0.015).abs() <= 1e-17 && (a[1] - 0.01).abs() <= 1e-17,
        "{a:?}"
    );
    assert!(
        (b[0] + 0.015).abs() <= 1e-17 && (b[1] - 0.01).abs() <= 1e-17,
        "{b:?}"
    );
    assert!((na - FRAC_PI_2).abs() <= 1e-15);
    assert_eq!(ka, 0.0);
    // On a sharp polygon the ends of an edge are its corners.
    let (_, _, _, s) = contact(
        &common::one_finger_on(CCW, "", "{ edge = 2, t = 1 }", ""),
        0,
    );
    assert_eq!(s, Status::Corner);
}

#[test]
fn a_swept_t_outside_0_1_is_invalid_input_there_and_tables_agree() {
    let text = common::one_finger_on(
        RECT_FILLETS,
        "",
        "{ edge = 2, t = \"u\" }",
        "[sweep]\nu = { from = -0.5, to = 1.5, steps = 9 }\n",
    );
    let s = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    let mut vars = vec![0.0];
    for index in 0..9 {
        ev.evaluate(index);
        s.grid.point(index, &mut vars);
        let inside = (0.0..=1.0).contains(&vars[0]);
        assert_eq!(
            ev.analysis().status == Status::InvalidInput,
            !inside,
            "u = {}",
            vars[0]
        );
        if !inside {
            let reason = ev.invalid_reason().unwrap();
            assert!(reason.contains("finger[0].contact.at.t"), "{reason}");
            assert!(reason.contains("[0, 1]"), "{reason}");
        }
    }
    // The per-value tables give the untabled result bit for bit.
    let program = s.compile();
    let (mut warm, mut memo) = (program.grasp(), program.memo());
    let mut cold = program.grasp();
    for index in (0..9).chain((0..9).rev()) {
        s.grid.point(index, &mut vars);
        let a = program.instantiate_memo(&s, &vars, &mut warm, &mut memo);
        let b = program.instantiate(&s, &vars, &mut cold);
        assert_eq!(a, b);
        assert_eq!(format!("{warm:?}"), format!("{cold:?}"));
        let mut general = s.empty_grasp();
        assert_eq!(s.instantiate(Some(&vars), &mut general), b);
    }
}

#[test]
fn at_by_piece_errors_name_the_field_and_the_value() {
    // An edge on a circle.
    common::rejects(
        "edge_on_circle.toml",
        &common::one_finger_on(
            "type = \"circle\"\nradius = 0.02",
            "",
            "{ edge = 0, t = 0.5 }",
            "",
        ),
        &[
            "finger[0].contact.at.edge",
            "circle",
            "only a rectangle or a polygon has edges",
        ],
    );
    // K out of range.
    common::rejects(
        "piece_9.toml",
        &common::one_finger_on(RECT, "", "{ piece = 9, t = 0.5 }", ""),
        &["finger[0].contact.at.piece", "9", "4 pieces, 0 to 3"],
    );
    common::rejects(
        "edge_4.toml",
        &common::one_finger_on(CCW, "", "{ edge = 4, t = 0.5 }", ""),
        &["finger[0].contact.at.edge", "4 edges, 0 to 3"],
    );
    // A constant t outside [0, 1], a K that is not a constant integer, both keys, neither.
    common::rejects(
        "t_outside.toml",
        &common::one_finger_on(RECT, "", "{ edge = 1, t = 1.25 }", ""),
        &["finger[0].contact.at.t", "1.25", "[0, 1]"],
    );
    common::rejects(
        "k_fraction.toml",
        &common::one_finger_on(RECT, "", "{ piece = 1.5, t = 0.5 }", ""),
        &["finger[0].contact.at.piece", "1.5", "integer"],
    );
    common::rejects(
        "k_swept.toml",
        &common::one_finger_on(
            RECT,
            "",
            "{ piece = \"k\", t = 0.5 }",
            "[sweep]\nk = { values = [0, 1] }\n",
        ),
        &["finger[0].contact.at.piece", "constant"],
    );
    common::rejects(
        "both.toml",
        &common::one_finger_on(RECT, "", "{ piece = 1, edge = 1, t = 0.5 }", ""),
        &["finger[0].contact.at", "not both"],
    );
    common::rejects(
        "neither.toml",
        &common::one_finger_on(RECT, "", "{ t = 0.5 }", ""),
        &["finger[0].contact.at", "piece"],
    );
    common::rejects(
        "typo.toml",
        &common::one_finger_on(RECT, "", "{ piece = 1, u = 0.5 }", ""),
        &["finger[0].contact.at", "unknown"],
    );
}

#[test]
fn svg_scale_and_flip_y_read_millimetres_in_a_viewers_y_down_convention() {
    // An L bracket with a circular fillet, in mm with y down (as drawn in an SVG viewer) …
    let mm = "type = \"path\"\nsvg = \"M 0 0 L 60 0 L 60 10 L 20 10 A 10 10 0 0 0 10 20 L 10 40 L 0 40 Z\"\nscale = 0.001\nflip_y = true";
    // … and the same outline in metres, y up (y negated, the sweep flag reversed).
    let m = "type = \"path\"\nsvg = \"M 0 0 L 0.06 0 L 0.06 -0.01 L 0.02 -0.01 A 0.01 0.01 0 0 1 0.01 -0.02 L 0.01 -0.04 L 0 -0.04 Z\"";
    let a = outline_json(&common::one_finger_on(mm, "density = 7850", "0.3", ""), &[]);
    let b = outline_json(&common::one_finger_on(m, "density = 7850", "0.3", ""), &[]);
    assert_tiles(&a);
    assert_eq!(kinds(&a), kinds(&b));
    assert_eq!(kinds(&a)[3], "arc");
    for key in ["perimeter", "area", "mass", "inertia"] {
        assert!(
            common::rel(f(&a[key]), f(&b[key])) <= 1e-12,
            "{key}: {} {}",
            a[key],
            b[key]
        );
    }
    // 60 × 10 + 10 × 30 mm² less the fillet's corner (10² − π·10²/4): in m², and 7850 kg/m².
    let area = (600.0 + 300.0 + 100.0 - 25.0 * PI) * 1e-6;
    assert!(common::rel(f(&a["area"]), area) <= 1e-12, "{}", a["area"]);
    assert!(common::rel(f(&a["mass"]), 7850.0 * area) <= 1e-12);
    for (p, q) in a["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .zip(b["pieces"].as_array().unwrap())
    {
        for key in ["start", "end"] {
            let (u, v) = (pt(&p[key]), pt(&q[key]));
            assert!((u[0] - v[0]).hypot(u[1] - v[1]) <= 1e-15, "{p} {q}");
        }
    }
    let (ca, cb) = (pt(&a["centroid"]), pt(&b["centroid"]));
    assert!((ca[0] - cb[0]).hypot(ca[1] - cb[1]) <= 1e-15);
    assert!(ca[1] < 0.0, "mirrored: the bracket hangs below y = 0");
    // Read literally, the same data is 1000 times larger (and its mass 10⁶ times).
    let raw = mm.replace("\nscale = 0.001\nflip_y = true", "");
    let c = outline_json(
        &common::one_finger_on(&raw, "density = 7850", "0.3", ""),
        &[],
    );
    assert!(common::rel(f(&c["area"]), area * 1e6) <= 1e-12);
}

#[test]
fn corner_angle_sets_which_junctions_are_corners() {
    // A kink of 1e-5 rad in the top edge: a corner by default (1e-6), smooth with 1e-4.
    let kink = "type = \"path\"\nsvg = \"M 0 0 L 0.04 0 L 0.04 0.02 L 0.02 0.0200002 L 0 0.02 Z\"";
    let corners = |extra: &str| {
        let o = outline_json(
            &common::one_finger_on(&format!("{kink}{extra}"), "", "0.1", ""),
            &[],
        );
        o["corners"].as_array().unwrap().len()
    };
    assert_eq!(corners(""), 5);
    assert_eq!(corners("\ncorner_angle = 1e-4"), 4);
    // A contact at the kink is a corner by default and smooth with the larger corner_angle.
    let o = outline_json(&common::one_finger_on(kink, "", "0.1", ""), &[]);
    let k = &o["corners"][3];
    let s = f(&k["s"]);
    assert!(common::rel(f(&k["turn"]).abs(), 2e-5) <= 1e-3, "{k}");
    assert_eq!(
        contact(&common::one_finger_on(kink, "", &format!("{s:?}"), ""), 0).3,
        Status::Corner
    );
    let smooth = common::one_finger_on(
        &format!("{kink}\ncorner_angle = 1e-4"),
        "",
        &format!("{s:?}"),
        "",
    );
    assert_ne!(contact(&smooth, 0).3, Status::Corner);
}

#[test]
fn bad_shape_options_are_scenario_errors_naming_the_field() {
    let path = "type = \"path\"\nsvg = \"M 0 0 L 1 0 L 0 1 Z\"";
    for (extra, fragments) in [
        ("\nscale = 0", vec!["object.shape.scale", "0", "> 0"]),
        ("\nscale = -1", vec!["object.shape.scale", "-1", "> 0"]),
        (
            "\ncorner_angle = 0",
            vec!["object.shape.corner_angle", "> 0"],
        ),
        (
            "\ncorner_angle = \"x\"",
            vec!["object.shape.corner_angle", "constant"],
        ),
        ("\nflip_y = 1", vec!["object.shape.flip_y"]),
    ] {
        let text = common::one_finger_on(
            &format!("{path}{extra}"),
            "",
            "0.1",
            "[sweep]\nx = { values = [1e-3, 2e-3] }\n",
        );
        common::rejects("bad_option.toml", &text, &fragments);
    }
    common::rejects(
        "scale_on_rect.toml",
        &common::one_finger_on(&format!("{RECT}\nscale = 0.001"), "", "0.1", ""),
        &["object.shape.scale", "path"],
    );
    common::rejects(
        "flip_on_circle.toml",
        &common::one_finger_on(
            "type = \"circle\"\nradius = 1\nflip_y = true",
            "",
            "0.1",
            "",
        ),
        &["object.shape.flip_y", "path"],
    );
}

#[test]
fn a_swept_corner_radius_keeps_its_zero_length_fillets_as_pieces() {
    let shape = "type = \"polygon\"\nvertices = [[0, 0], [0.04, 0], [0.04, 0.03], [0, 0.03]]\ncorner_radius = \"r\"";
    let text = common::one_finger_on(
        shape,
        "com = [0.02, 0.015]",
        "{ edge = 1, t = 0.5 }",
        "[sweep]\nr = { values = [0, 0.005, 0.02] }\n",
    );
    let at0 = outline_json(&text, &[]);
    let at1 = outline_json(&text, &["--index", "1"]);
    assert_eq!(kinds(&at0), kinds(&at1));
    assert_eq!(kinds(&at0).len(), 8);
    assert_tiles(&at0);
    assert_tiles(&at1);
    assert_eq!(f(&at0["pieces"][1]["length"]), 0.0, "a fillet of radius 0");
    assert_eq!(at0["corners"].as_array().unwrap().len(), 4);
    assert_eq!(at0["edges"], serde_json::json!([0, 2, 4, 6]));
    // The contact on edge 1 (the right side, x = 0.04) at every valid point.
    let (p, n, _, _) = contact(&text, 0);
    assert!(
        (p[0] - 0.04).abs() <= 1e-17 && (p[1] - 0.015).abs() <= 1e-17,
        "{p:?}"
    );
    assert_eq!(n, 0.0);
    let (p, _, _, _) = contact(&text, 1);
    assert!(
        (p[0] - 0.04).abs() <= 1e-17 && (p[1] - 0.015).abs() <= 1e-17,
        "{p:?}"
    );
    // r = 0.02 is too large for the 0.03 m edge: invalid_input there, and exit 2 for outline.
    assert_eq!(contact(&text, 2).3, Status::InvalidInput);
    let (code, stderr) = fails(&text, "outline", &["--index", "2"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--index 2"), "{stderr}");
    assert!(stderr.contains("object.shape.corner_radius"), "{stderr}");
    assert!(stderr.contains("too large"), "{stderr}");
    let (code, stderr) = fails(&text, "outline", &["--index", "3"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("outside the grid"), "{stderr}");
}

#[test]
fn outline_without_a_shape_is_exit_2() {
    let text = common::read("scenarios/paper_ex1_rolling.toml");
    let (code, stderr) = fails(&text, "outline", &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("no [object.shape]"), "{stderr}");
}

#[test]
fn a_self_crossing_path_names_the_shape_and_the_crossing() {
    // A bow-tie whose two loops differ (so that it encloses a signed area): its first and
    // third segments cross at (0.024, 0.012).
    let bow = "type = \"path\"\nsvg = \"M 0 0 L 0.04 0.02 L 0.04 0 L 0 0.03 Z\"";
    let (code, stderr) = common::check("bow.toml", &common::one_finger_on(bow, "", "0.1", ""));
    assert_eq!(code, 2, "{stderr}");
    for needle in [
        "object.shape.svg",
        "the path is not simple",
        "segment 0 meets segment 2",
    ] {
        assert!(stderr.contains(needle), "{needle:?} in {stderr}");
    }
    let at = stderr.split("itself at (").nth(1).unwrap();
    let xy: Vec<f64> = at
        .split(')')
        .next()
        .unwrap()
        .split(", ")
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (xy[0] - 0.024).abs() <= 1e-15 && (xy[1] - 0.012).abs() <= 1e-15,
        "{xy:?}"
    );
}

#[test]
fn analyze_reports_the_mass_properties_it_used_where_a_shape_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(
        &path,
        common::one_finger_on(RECT, "density = 1000", "{ edge = 0, t = 0.5 }", ""),
    )
    .unwrap();
    let a = common::run_json(&["analyze", path.to_str().unwrap(), "--format", "json"]);
    let o = &a["object"];
    let m = 1000.0 * 0.04 * 0.02;
    assert!(common::rel(f(&o["mass"]), m) <= 1e-15, "{o}");
    assert!(
        common::rel(
            f(&o["inertia"]),
            m * (0.04f64.powi(2) + 0.02f64.powi(2)) / 12.0
        ) <= 1e-13
    );
    assert!(
        pt(&o["com"])[0].abs() <= 1e-18 && pt(&o["centroid"])[1].abs() <= 1e-18,
        "{o}"
    );
    assert!(common::rel(f(&o["area"]), 0.04 * 0.02) <= 1e-15);
    assert!(common::rel(f(&o["perimeter"]), 0.12) <= 1e-15);
    let text = common::run_text(&["analyze", path.to_str().unwrap()]);
    assert!(text.contains("Object: mass 0.8 kg"), "{text}");
    // Without a shape there is no object block (the output is as before).
    let plain = common::run_json(&[
        "analyze",
        "scenarios/paper_ex1_rolling.toml",
        "--format",
        "json",
    ]);
    assert!(plain.get("object").is_none());
    let shipped = Scenario::from_toml(&common::read("scenarios/plan_fixture_plate.toml")).unwrap();
    assert!(shipped.object.shape.is_some());
}

/// Text output writes a coordinate that is rounding residue (below 1e-12 of the outline's
/// perimeter) as 0: the plate is symmetric about the x axis, so its centroid's y is 0 in the
/// text (its exact value, about 1e-19, stays in the JSON).
#[test]
fn rounding_residue_of_a_symmetric_outline_reads_as_zero() {
    let toml = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/plan_fixture_plate.toml"
    );
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .args(["outline", toml])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("centroid   [0.00479561326656, 0] m"),
        "{text}"
    );
    assert!(!text.contains("e-19"), "{text}");
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .args(["outline", toml, "--format", "json"])
        .output()
        .unwrap();
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let y = v["centroid"][1].as_f64().unwrap();
    assert!(
        y != 0.0 && y.abs() < 1e-15,
        "the JSON keeps the exact value: {y}"
    );
}

/// `edge = "bottom"`: edges are numbered, and the message says so (not "unknown name").
#[test]
fn an_edge_by_a_word_is_told_that_edges_are_numbered() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/fixture_bracket.toml"
    ))
    .unwrap();
    let bad = text.replacen("at = { edge = 0,", "at = { edge = \"bottom\",", 1);
    assert_ne!(bad, text);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.toml");
    std::fs::write(&path, bad).unwrap();
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .args(["check", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("finger[0].contact.at.edge: must be a constant integer ≥ 0: edges are numbered, not named"),
        "{err}"
    );
    assert!(err.contains("(got \"bottom\")"), "{err}");
}
