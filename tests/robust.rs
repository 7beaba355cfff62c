//! `[select] robust` (issue 21): the Halton perturbations, every perturbed point against a
//! one-point scenario with its values as constants, the measures against a brute-force sort,
//! −∞ where a perturbation is not `ok`, the ranking, the CSV columns for any `--threads` and
//! `--shard` + `merge`, and bad `robust` tables (exit 2, the field named).

mod common;

use common::{edit, read, rejects, run_ok, scenario};
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::run::robust::radical_inverse;
use graspopt::scenario::{Measure, Scenario};

const CASE: &str = "tests/data/robust_plate.toml";

#[test]
fn radical_inverse_is_the_closed_form() {
    let base2 = [
        1. / 2.,
        1. / 4.,
        3. / 4.,
        1. / 8.,
        5. / 8.,
        3. / 8.,
        7. / 8.,
        1. / 16.,
    ];
    let base3 = [
        1. / 3.,
        2. / 3.,
        1. / 9.,
        4. / 9.,
        7. / 9.,
        2. / 9.,
        5. / 9.,
        8. / 9.,
    ];
    for j in 1..=8u64 {
        assert_eq!(radical_inverse(j, 2), base2[j as usize - 1], "φ({j}, 2)");
        assert_eq!(radical_inverse(j, 3), base3[j as usize - 1], "φ({j}, 3)");
    }
    assert_eq!(radical_inverse(0, 5), 0.0);
}

/// The scenario text with `s1` and `s2` written as the constants `v1`, `v2` (one point).
fn constant_point(text: &str, v1: f64, v2: f64) -> Scenario {
    let t = edit(text, "at = \"s1\"", &format!("at = {v1:?}"));
    let t = edit(&t, "at = \"s2\"", &format!("at = {v2:?}"));
    let t = edit(&t, "s1 = { from = 0.6, to = 0.9, steps = 4 }", "");
    let t = edit(&t, "s2 = { from = 0.38, to = 0.5, steps = 3 }", "");
    // Without the sweep variables the robust table has nothing to vary: drop it.
    let t: String = t
        .lines()
        .filter(|l| !l.starts_with("robust = "))
        .map(|l| format!("{l}\n"))
        .collect();
    scenario(&t)
}

/// o_j of a one-point evaluation: the objective where `ok`, else −∞; and (status, stable).
fn one_point(s: &Scenario) -> (f64, Status, bool) {
    let mut ev = PointEvaluator::new(s);
    let a = ev.evaluate(0);
    let o = match (a.status, a.weighted_lambda_min) {
        (Status::Ok, Some(w)) if w.is_finite() => w,
        _ => f64::NEG_INFINITY,
    };
    (o, a.status, a.stable)
}

/// Brute force: every perturbation of every grid point as its own one-point scenario, the
/// measures by a full sort, against the sweep's evaluator.
fn check_measures(text: &str, expect_measure: Measure) -> usize {
    let s = scenario(text);
    let spec = s.robust().expect("robust").clone();
    assert_eq!(spec.measure, expect_measure);
    // Declaration order: s1 (prime 2) before s2 (prime 3), whatever the order in `vary`.
    assert_eq!((spec.vary[0].var, spec.vary[0].prime), (0, 2));
    assert_eq!((spec.vary[1].var, spec.vary[1].prime), (1, 3));
    let mut ev = PointEvaluator::new(&s);
    let mut points_with_minus_infinity = 0;
    for index in 0..s.len() {
        ev.evaluate(index);
        let nominal = ev.vars().to_vec();
        let r = ev.analysis().robust.expect("robust outcome");
        let mut o = Vec::new();
        let mut stable = 0;
        let mut statuses = Vec::new();
        for j in 0..=spec.samples {
            let mut v = nominal.clone();
            for var in &spec.vary {
                let phi = if j == 0 {
                    0.5
                } else {
                    radical_inverse(j as u64, var.prime)
                };
                v[var.var] = nominal[var.var] + var.tolerance * (2.0 * phi - 1.0);
            }
            let (oj, status, st) = one_point(&constant_point(text, v[0], v[1]));
            // The sweep's own evaluation of that perturbation is the one-point scenario's.
            let (pv, pa) = ev.perturbation(j).unwrap();
            assert_eq!(pv, &v[..], "values of perturbation {j} of point {index}");
            assert_eq!(
                pa.status, status,
                "status of perturbation {j} of point {index}"
            );
            assert_eq!(pa.stable, st);
            let po = if pa.status == Status::Ok {
                pa.weighted_lambda_min.unwrap_or(f64::NEG_INFINITY)
            } else {
                f64::NEG_INFINITY
            };
            assert_eq!(po.to_bits(), oj.to_bits(), "o_{j} of point {index}");
            o.push(oj);
            statuses.push(status);
            stable += usize::from(status == Status::Ok && st);
        }
        let mut sorted = o.clone();
        sorted.sort_by(f64::total_cmp);
        let n = o.len();
        let expected = match spec.measure {
            Measure::Worst => sorted[0],
            Measure::Quantile(q) => {
                let k = ((q * n as f64 - 1e-9).ceil() as usize).max(1);
                sorted[k - 1]
            }
        };
        assert_eq!(
            r.objective.to_bits(),
            expected.to_bits(),
            "measure at {index}"
        );
        let worst = o.iter().position(|&x| x == sorted[0]).unwrap();
        assert_eq!(r.worst, worst, "first minimum at {index}");
        assert_eq!(r.worst_status, statuses[worst]);
        assert_eq!(r.ok_stable, stable);
        assert_eq!(r.ok_fraction, stable as f64 / n as f64);
        if sorted[0] == f64::NEG_INFINITY {
            points_with_minus_infinity += 1;
            if spec.measure == Measure::Worst {
                assert_eq!(r.objective, f64::NEG_INFINITY);
            }
        }
    }
    points_with_minus_infinity
}

#[test]
fn every_perturbation_is_the_one_point_scenario_and_worst_is_the_minimum() {
    let text = read(CASE);
    let minus = check_measures(&text, Measure::Worst);
    assert!(minus > 0, "the case has perturbations that are not ok");
}

#[test]
fn the_quantile_is_the_kth_smallest() {
    let text = edit(&read(CASE), "measure = \"worst\"", "measure = \"0.3\"");
    check_measures(&text, Measure::Quantile(0.3));
    let text = edit(&read(CASE), "measure = \"worst\"", "measure = 0.75");
    check_measures(&text, Measure::Quantile(0.75));
}

/// Sweeps scenario file `t` as shards 0/n … n−1/n into `dir/part<k>.csv`; their paths.
fn sweep_shards(t: &str, dir: &std::path::Path, n: usize) -> Vec<std::path::PathBuf> {
    (0..n)
        .map(|k| {
            let p = dir.join(format!("part{k}.csv"));
            let shard = format!("{k}/{n}");
            run_ok(&[
                "sweep",
                t,
                "--quiet",
                "--shard",
                &shard,
                "-o",
                p.to_str().unwrap(),
            ]);
            p
        })
        .collect()
}

fn csv_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

#[test]
fn columns_ranking_threads_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("r.toml");
    std::fs::write(&toml, read(CASE)).unwrap();
    let t = toml.to_str().unwrap();
    let out = |name: &str| dir.path().join(name);
    let p1 = out("t1.csv");
    let p2 = out("t2.csv");
    run_ok(&[
        "sweep",
        t,
        "--quiet",
        "--threads",
        "1",
        "-o",
        p1.to_str().unwrap(),
    ]);
    run_ok(&[
        "sweep",
        t,
        "--quiet",
        "--threads",
        "2",
        "-o",
        p2.to_str().unwrap(),
    ]);
    let a = std::fs::read(&p1).unwrap();
    assert_eq!(a, std::fs::read(&p2).unwrap(), "--threads 1 and 2");
    assert_eq!(
        std::fs::read(out("t1.best.csv")).unwrap(),
        std::fs::read(out("t2.best.csv")).unwrap()
    );
    // Shards and merge give the same bytes.
    let parts: Vec<String> = sweep_shards(t, dir.path(), 2)
        .iter()
        .map(|p| p.to_str().unwrap().to_owned())
        .collect();
    let merged = out("merged.csv");
    let mut args = vec!["merge", "--scenario", t, merged.to_str().unwrap()];
    args.extend(parts.iter().map(String::as_str));
    run_ok(&args);
    assert_eq!(std::fs::read(&merged).unwrap(), a, "shards merged");
    assert_eq!(
        std::fs::read(out("merged.best.csv")).unwrap(),
        std::fs::read(out("t1.best.csv")).unwrap()
    );

    // The columns, right after weighted_lambda_min; −∞ is an empty field.
    let rows = csv_rows(&p1);
    let head = &rows[0];
    let w = head
        .iter()
        .position(|c| c == "weighted_lambda_min")
        .unwrap();
    assert_eq!(head[w + 1], "robust_objective");
    assert_eq!(head[w + 2], "robust_ok_fraction");
    let s = scenario(&read(CASE));
    let mut ev = PointEvaluator::new(&s);
    let mut ranked: Vec<(f64, u64)> = Vec::new();
    for row in &rows[1..] {
        let index: u64 = row[0].parse().unwrap();
        let r = ev.evaluate(index).robust.unwrap();
        if r.objective.is_finite() {
            assert_eq!(row[w + 1].parse::<f64>().unwrap(), r.objective);
        } else {
            assert_eq!(row[w + 1], "", "−∞ is empty at {index}");
        }
        assert_eq!(row[w + 2].parse::<f64>().unwrap(), r.ok_fraction);
        if row[head.iter().position(|c| c == "status").unwrap()] == "ok" && r.objective.is_finite()
        {
            ranked.push((r.objective, index));
        }
    }
    // The best list: by robust_objective, best first, ties by index; only ranked points.
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let best = csv_rows(&out("t1.best.csv"));
    let idx = best[0].iter().position(|c| c == "index").unwrap();
    let listed: Vec<u64> = best[1..].iter().map(|r| r[idx].parse().unwrap()).collect();
    let expected: Vec<u64> = ranked.iter().take(3).map(|r| r.1).collect();
    assert!(!expected.is_empty());
    assert_eq!(listed, expected);
}

#[test]
fn analyze_reports_robust() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("r.toml");
    std::fs::write(&toml, read(CASE)).unwrap();
    let t = toml.to_str().unwrap();
    let s = scenario(&read(CASE));
    let mut ev = PointEvaluator::new(&s);
    for index in 0..s.len() {
        let r = ev.evaluate(index).robust.unwrap();
        let i = index.to_string();
        let j = common::run_json(&["analyze", t, "--index", &i, "--format", "json"]);
        let jr = &j["robust"];
        match r.objective.is_finite() {
            true => assert_eq!(jr["objective"].as_f64().unwrap(), r.objective),
            false => assert!(jr["objective"].is_null()),
        }
        assert_eq!(jr["ok_fraction"].as_f64().unwrap(), r.ok_fraction);
        assert_eq!(
            jr["worst"]["perturbation"].as_u64().unwrap(),
            r.worst as u64
        );
        assert_eq!(jr["worst"]["status"], r.worst_status.as_str());
        let (v, _) = ev.perturbation(r.worst).unwrap();
        assert_eq!(jr["worst"]["values"]["s1"].as_f64().unwrap(), v[0]);
        assert_eq!(jr["worst"]["values"]["s2"].as_f64().unwrap(), v[1]);
        let text = common::run_text(&["analyze", t, "--index", &i]);
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with("robust ("))
            .unwrap();
        assert!(
            line.contains("worst of 9 within s1 ± 0.04, s2 ± 0.03"),
            "{line}"
        );
        assert!(
            line.contains(&format!("stable at {}/9", r.ok_stable)),
            "{line}"
        );
        assert!(
            line.contains(&format!("worst at perturbation {}", r.worst)),
            "{line}"
        );
        assert!(
            !(line.contains("status ok") && line.contains("−∞")) || r.worst_status == Status::Ok
        );
    }
}

#[test]
fn bad_robust_tables_exit_2_naming_the_field() {
    let text = read(CASE);
    let with = |r: &str| {
        edit(
            &text,
            "robust = { vary = { s2 = 0.03, s1 = 0.04 }, samples = 8, measure = \"worst\" }",
            &format!("robust = {r}"),
        )
    };
    rejects(
        "r.toml",
        &with("{ vary = { s9 = 0.01 } }"),
        &["select.robust.vary.s9", "not a sweep variable"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = 0 } }"),
        &["select.robust.vary.s1", "must be > 0"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = -0.1 } }"),
        &["select.robust.vary.s1", "-0.1"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = \"s2\" } }"),
        &["select.robust.vary.s1"],
    );
    rejects("r.toml", &with("{ vary = {} }"), &["select.robust.vary"]);
    rejects("r.toml", &with("{ samples = 4 }"), &["select.robust.vary"]);
    rejects(
        "r.toml",
        &with("{ vary = { s1 = 0.01 }, samples = 0 }"),
        &["select.robust.samples", "1..=4096"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = 0.01 }, samples = 4097 }"),
        &["select.robust.samples"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = 0.01 }, measure = 1 }"),
        &["select.robust.measure", "0 < q < 1"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = 0.01 }, measure = 0 }"),
        &["select.robust.measure"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = 0.01 }, measure = \"wrost\" }"),
        &["select.robust.measure", "worst"],
    );
    rejects(
        "r.toml",
        &with("{ vary = { s1 = 0.01 }, spread = 2 }"),
        &["spread"],
    );
}

/// A column of a CSV header.
fn col(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}

#[test]
fn refine_maximises_the_robust_objective() {
    let text = edit(&read(CASE), "top = 3", "top = 3\nrefine = true");
    let (_dir, csv) = common::sweep_text(&text);
    let best = csv_rows(&csv.with_file_name("s.best.csv"));
    let head = &best[0];
    let (i1, i2, iro, irf, iidx) = (
        col(head, "s1"),
        col(head, "s2"),
        col(head, "robust_objective"),
        col(head, "refined"),
        col(head, "index"),
    );
    let s = scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    let mut previous = f64::INFINITY;
    let mut moved = 0;
    for row in &best[1..] {
        let vars = [row[i1].parse().unwrap(), row[i2].parse().unwrap()];
        let r = ev.evaluate_values(&vars).robust.unwrap();
        let listed: f64 = row[iro].parse().unwrap();
        // The robust columns are those of the refined point itself.
        assert_eq!(listed, r.objective, "robust_objective at {vars:?}");
        assert!(listed <= previous, "ranked by robust_objective");
        previous = listed;
        // Never worse than the grid point it started from.
        let start: u64 = row[iidx].parse().unwrap();
        let r0 = ev.evaluate(start).robust.unwrap();
        assert!(listed >= r0.objective, "refined from {start}");
        moved += usize::from(row[irf] == "true");
    }
    assert!(moved > 0, "refinement moved a point");
}

#[test]
fn analyze_verify_and_rank_work_with_robust() {
    let text = edit(&read(CASE), "top = 3", "top = 3\nrefine = true");
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("r.toml");
    std::fs::write(&toml, &text).unwrap();
    let t = toml.to_str().unwrap();
    // The exact-energy check is of the nominal point; the robust block is there beside it.
    let j = common::run_json(&["analyze", t, "--best", "--verify", "--format", "json"]);
    assert!(
        j["verify"]["max_rel_diff"].as_f64().unwrap() < 1e-9,
        "{}",
        j["verify"]
    );
    assert!(j["robust"]["objective"].as_f64().is_some());
    // --rank 1 is the refined best point: its robust objective is the best list's first.
    let (_d, csv) = common::sweep_text(&text);
    let best = csv_rows(&csv.with_file_name("s.best.csv"));
    let listed: f64 = best[1][col(&best[0], "robust_objective")].parse().unwrap();
    let j = common::run_json(&["analyze", t, "--rank", "1", "--format", "json"]);
    assert_eq!(j["robust"]["objective"].as_f64().unwrap(), listed);
}

#[test]
fn draw_marks_tolerances_and_the_worst_perturbation() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("r.toml");
    std::fs::write(&toml, read(CASE)).unwrap();
    let t = toml.to_str().unwrap();
    let s = scenario(&read(CASE));
    let index = 5u64;
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(index);
    // `at = s1` and `at = s2`: the stretches are exactly s ± t (the corners of the box).
    let marks = graspopt::present::draw::tolerance_marks(&s, &ev);
    assert_eq!(marks.iter().map(|m| m.finger).collect::<Vec<_>>(), [0, 1]);
    for (m, (v, tol)) in marks
        .iter()
        .zip([(ev.vars()[0], 0.04), (ev.vars()[1], 0.03)])
    {
        assert!((m.from - (v - tol)).abs() < 1e-12, "{m:?}");
        assert!((m.to - (v + tol)).abs() < 1e-12, "{m:?}");
        assert!(m.points.len() > 2);
    }
    let svg_path = dir.path().join("r.svg");
    let i = index.to_string();
    run_ok(&["draw", t, "--index", &i, "-o", svg_path.to_str().unwrap()]);
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert_eq!(svg.matches("stroke=\"#17becf\"").count(), 2, "two marks");
    let sci = graspopt::present::draw::picture::sci;
    let caption = format!(
        "tolerance (broad teal) within s1 ± {}, s2 ± {}: loc1 s {}–{}, loc2 s {}–{}<",
        sci(0.04),
        sci(0.03),
        sci(marks[0].from),
        sci(marks[0].to),
        sci(marks[1].from),
        sci(marks[1].to)
    );
    assert!(svg.contains(&caption), "{caption}");

    // Beside its worst perturbation.
    let worst = ev.analysis().robust.unwrap().worst;
    let pair = dir.path().join("pair.svg");
    let stdout = run_ok(&[
        "draw",
        t,
        "--index",
        &i,
        "--robust-worst",
        "-o",
        pair.to_str().unwrap(),
    ]);
    assert!(String::from_utf8(stdout)
        .unwrap()
        .contains("beside its worst perturbation"));
    let svg = std::fs::read_to_string(&pair).unwrap();
    assert_eq!(
        svg.matches("<svg ").count(),
        3,
        "one document, two pictures"
    );
    assert!(svg.contains("<svg x=\"0\" y=\"0\" "));
    assert!(svg.contains(&format!("worst perturbation {worst} of grid point {index}")));
    assert_eq!(
        svg.matches("stroke=\"#17becf\"").count(),
        4,
        "marks on both"
    );
    // The worst picture is the perturbed grasp's own picture.
    let inner = ev.perturbed_evaluator(worst).unwrap();
    let v = inner.vars().to_vec();
    let lone = dir.path().join("lone.svg");
    let set1 = format!("s1={:?}", v[0]);
    let set2 = format!("s2={:?}", v[1]);
    run_ok(&[
        "draw",
        t,
        "--set",
        &set1,
        "--set",
        &set2,
        "-o",
        lone.to_str().unwrap(),
    ]);
    let lone = std::fs::read_to_string(&lone).unwrap();
    // Its items (everything before the caption rule) are those of the pair's right half.
    let items = |doc: &str| -> String {
        doc.lines()
            .filter(|l| l.starts_with("<path") || l.starts_with("<circle"))
            .filter(|l| !l.contains("#17becf"))
            .map(|l| format!("{l}\n"))
            .collect()
    };
    let right = svg.split("<svg x=\"").nth(2).unwrap();
    assert_eq!(items(right), items(&lone), "the worst grasp drawn");

    // Without robust, --robust-worst is a usage error (exit 2).
    let plain = dir.path().join("plain.toml");
    std::fs::write(
        &plain,
        read(CASE)
            .lines()
            .filter(|l| !l.starts_with("robust = "))
            .map(|l| format!("{l}\n"))
            .collect::<String>(),
    )
    .unwrap();
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .args(["draw", plain.to_str().unwrap(), "--robust-worst"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--robust-worst"));
}

/// The shipped study (README, "Robust planning"): the nominal optimum is grid point 204, all
/// three locators on corner fillets and a perturbation within ±1 mm not `ok`; the robust
/// optimum is another point, and the committed pictures are what `draw` writes.
#[test]
fn the_bracket_study_moves_the_optimum() {
    let name = "robust_fixture_bracket";
    let path = format!("scenarios/{name}.toml");
    let s = scenario(&read(&path));
    let mut ev = PointEvaluator::new(&s);
    let (mut nominal, mut robust) = ((f64::NEG_INFINITY, 0), (f64::NEG_INFINITY, 0));
    for index in 0..s.len() {
        let a = ev.evaluate(index);
        if a.status != Status::Ok {
            continue;
        }
        let w = a.weighted_lambda_min.unwrap();
        let r = a.robust.unwrap().objective;
        if w > nominal.0 {
            nominal = (w, index);
        }
        if r > robust.0 {
            robust = (r, index);
        }
    }
    assert_eq!(
        nominal.1, 204,
        "the nominal optimum the README and the picture show"
    );
    let r204 = ev.evaluate(204).robust.unwrap();
    assert_eq!(r204.objective, f64::NEG_INFINITY);
    assert_ne!(robust.1, 204);
    // The nominal optimum's locators lie on the fillets (pieces 11, 1 and 9 of the outline).
    let outline = ev.outline().unwrap();
    let piece = |s: f64| {
        outline
            .pieces()
            .iter()
            .position(|p| p.s[0] <= s && s < p.s[1])
    };
    let v = ev.vars().to_vec();
    assert_eq!(
        [piece(v[0]), piece(v[1]), piece(v[2])],
        [Some(11), Some(1), Some(9)]
    );
    // The best list's first row is the robust optimum.
    let best = csv_rows(std::path::Path::new(&format!("results/{name}.best.csv")));
    assert_eq!(best[1][col(&best[0], "index")], robust.1.to_string());

    let dir = tempfile::tempdir().unwrap();
    for (file, args) in [
        (format!("{name}.svg"), vec!["--best"]),
        (
            format!("{name}.nominal.svg"),
            vec!["--index", "204", "--robust-worst"],
        ),
    ] {
        let out = dir.path().join(&file);
        let mut all = vec!["draw", path.as_str(), "-o", out.to_str().unwrap()];
        all.extend(args);
        run_ok(&all);
        assert!(
            std::fs::read(&out).unwrap() == std::fs::read(format!("results/{file}")).unwrap(),
            "results/{file} is not what `graspopt draw` writes: scripts/regenerate_results.sh"
        );
    }
}

/// `--resume` of a robust sweep cut at several bytes gives the uninterrupted table and best
/// list (the best list is ranked again by `robust_objective` from the rows kept).
#[test]
fn a_cut_robust_sweep_resumes_to_the_same_table_and_best_list() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("r.toml");
    std::fs::write(&toml, read(CASE)).unwrap();
    let t = toml.to_str().unwrap();
    let full = dir.path().join("full.csv");
    run_ok(&["sweep", t, "--quiet", "-o", full.to_str().unwrap()]);
    let bytes = std::fs::read(&full).unwrap();
    let best = std::fs::read(dir.path().join("full.best.csv")).unwrap();
    let header = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    for cut in [header, header + 7, bytes.len() / 2, bytes.len() - 3] {
        let out = dir.path().join("cut.csv");
        let _ = std::fs::remove_file(&out);
        std::fs::write(dir.path().join("cut.csv.partial"), &bytes[..cut]).unwrap();
        run_ok(&[
            "sweep",
            t,
            "--quiet",
            "--resume",
            "--threads",
            "2",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(std::fs::read(&out).unwrap() == bytes, "table, cut at {cut}");
        assert!(
            std::fs::read(dir.path().join("cut.best.csv")).unwrap() == best,
            "best list, cut at {cut}"
        );
    }
}

#[test]
fn merge_best_ranks_robust_lists_by_robust_objective_without_the_scenario() {
    // Locators and a clamp on a plate, ranked by the worst case over `u ± 0.05`: the shards'
    // lists merged without `--scenario` are the unsharded list (they were once ranked by
    // `weighted_lambda_min`, the default column, and rows 9 and 10 came out swapped).
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("m.toml");
    std::fs::write(&toml, read("tests/data/merge_best_robust_order.toml")).unwrap();
    let t = toml.to_str().unwrap();
    let out = |name: &str| dir.path().join(name);
    let whole = out("whole.csv");
    run_ok(&["sweep", t, "--quiet", "-o", whole.to_str().unwrap()]);
    let lists: Vec<std::path::PathBuf> = sweep_shards(t, dir.path(), 2)
        .iter()
        .map(|p| p.with_extension("best.csv"))
        .collect();
    let merged = out("merged.best.csv");
    let mut args = vec!["merge-best", "-o", merged.to_str().unwrap()];
    args.extend(lists.iter().map(|p| p.to_str().unwrap()));
    run_ok(&args);
    let expected = std::fs::read(out("whole.best.csv")).unwrap();
    let rows = csv_rows(&out("whole.best.csv"));
    assert_eq!(rows.len(), 11, "ten points listed");
    let w = col(&rows[0], "weighted_lambda_min");
    let r = col(&rows[0], "robust_objective");
    let by = |c: usize| -> Vec<f64> { rows[1..].iter().map(|x| x[c].parse().unwrap()).collect() };
    assert!(
        by(w).windows(2).any(|p| p[1] > p[0]),
        "the robust order is not the weighted one"
    );
    assert!(by(r).windows(2).all(|p| p[1] <= p[0]));
    assert_eq!(std::fs::read(&merged).unwrap(), expected);
    // Another column than the lists' own: each point is still listed once.
    let by_rank = out("by_rank.best.csv");
    let mut args = vec![
        "merge-best",
        "-o",
        by_rank.to_str().unwrap(),
        "--by",
        "rank",
    ];
    let both = [
        lists[0].to_str().unwrap(),
        lists[1].to_str().unwrap(),
        merged.to_str().unwrap(),
    ];
    args.extend(both);
    run_ok(&args);
    let listed = csv_rows(&by_rank);
    let i = col(&listed[0], "index");
    let mut seen = std::collections::HashSet::new();
    for row in &listed[1..] {
        assert!(seen.insert(row[i].clone()), "index {} listed twice", row[i]);
    }
}

/// Says "stop" from its `after`-th question on, and counts the questions.
struct StopAfter {
    after: usize,
    asked: std::sync::atomic::AtomicUsize,
}

impl graspopt::run::sweep::Progress for StopAfter {
    fn advance(&self, _n: u64) {}
    fn stop_requested(&self) -> bool {
        self.asked
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            + 1
            >= self.after
    }
}

#[test]
fn a_stop_is_heard_between_the_perturbations_of_one_point() {
    // One grid point with 4096 perturbations (seconds with `max_stability`): an interrupted
    // caller (Ctrl-C in Python) is answered within a perturbation, not after the point. The
    // sweep, the evaluation of indices and the refined best list each return "stopped".
    use graspopt::run::sweep::{run, Shard, SweepError, SweepOptions};
    let text = edit(&read(CASE), "samples = 8", "samples = 4096");
    let text = edit(
        &text,
        "s1 = { from = 0.6, to = 0.9, steps = 4 }",
        "s1 = { values = [0.7] }",
    );
    let text = edit(
        &text,
        "s2 = { from = 0.38, to = 0.5, steps = 3 }",
        "s2 = { values = [0.44] }",
    );
    let s = scenario(&text);
    assert_eq!(s.len(), 1);
    let opts = SweepOptions {
        threads: Some(std::num::NonZeroUsize::new(1).unwrap()),
        shard: Shard::ALL,
        skip: 0,
        csv: false,
        top: 3,
        rows: true,
    };
    let stop = StopAfter {
        after: 10,
        asked: Default::default(),
    };
    let r = run(&s, &opts, &mut std::io::sink(), &stop);
    assert!(
        matches!(r, Err(SweepError::Stopped)),
        "{:?}",
        r.map(|s| s.points)
    );
    let asked = stop.asked.load(std::sync::atomic::Ordering::Relaxed);
    assert!(
        asked < 4096,
        "stopped within the first point: asked {asked} times"
    );
    let stop_now = || true;
    let e = graspopt::run::columns::evaluate_indices_until(&s, &[0, 0], 16, &stop_now);
    assert!(matches!(
        e,
        Err(graspopt::run::columns::EvaluateError::Stopped)
    ));
    // Refinement asks too: the list of a scenario with `refine` is not made.
    let refined = scenario(&edit(&text, "top = 3", "top = 3\nrefine = true"));
    let mut ev = PointEvaluator::new(&refined);
    ev.evaluate(0);
    let candidates = [graspopt::run::sweep::Ranked {
        index: 0,
        score: 1.0,
        lambda_min: 1.0,
        row: Vec::new(),
    }];
    let list = graspopt::run::select::best_list_until(
        &refined,
        &candidates,
        graspopt::run::select::ListKind::Final,
        &stop_now,
    );
    assert!(list.is_none());
}
