//! Every file in `scenarios/` parses and validates; the committed paper curves in `results/`
//! are what the shipped sweeps produce.

mod common;

use assert_cmd::Command;

#[test]
fn every_shipped_scenario_parses() {
    let mut n = 0;
    for entry in std::fs::read_dir("scenarios").unwrap() {
        let path = entry.unwrap().path();
        assert_eq!(
            path.extension().and_then(|e| e.to_str()),
            Some("toml"),
            "only scenarios in scenarios/: {}",
            path.display()
        );
        let text = std::fs::read_to_string(&path).unwrap();
        let s = graspopt::scenario::Scenario::from_toml(&text)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            Some(s.name.as_str()),
            path.file_stem().and_then(|x| x.to_str()),
            "name matches the file"
        );
        assert!(
            s.warnings.is_empty(),
            "{}: {:?}",
            path.display(),
            s.warnings
        );
        n += 1;
    }
    assert!(n >= 9);
}

#[test]
fn compiled_instantiation_equals_the_general_path() {
    let mut texts: Vec<String> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
        .collect();
    // Every kind of swept field at once: finger 1's contact point, normal and radius, both
    // fingers' tip radius and stiffness, the object's pose, mass and centre of mass.
    let text = common::example1(
        "rolling",
        3.0,
        100.0,
        "[[\"1 + s\", \"0.1*s\"], [\"0.1*s\", 2]]",
    );
    let text = common::edit(
        &text,
        "point = [0.02, 0]\nnormal = 0\ncurvature = 1e2\n",
        "point = [\"0.02 + 0.001*s\", \"0.001*s\"]\nnormal = \"0.1*s\"\nradius = \"0.01 + 0.001*s\"\n",
    );
    let text = common::edit_n(
        &text,
        "tip_radius = 0.005\nstiffness = [[\"1",
        "tip_radius = \"0.005 + 0.0001*s\"\nstiffness = [[\"1",
        2,
    );
    texts.push(
        text + "[object]\npose = [\"0.001*s\", 0, \"0.01*s\"]\nmass = \"0.1*s\"\ncom = [\"0.001*s\", 0]\n[sweep]\ns = { from = 0, to = 1, steps = 5 }\n",
    );
    for text in &texts {
        let s = common::scenario(text);
        let program = s.compile();
        let mut fast = program.grasp();
        let mut slow = s.empty_grasp();
        let mut vars = vec![0.0; s.grid.vars.len()];
        let n = s.len();
        let mut instantiated = 0;
        for index in [0, n / 3, n / 2, n - 1] {
            s.grid.point(index, &mut vars);
            let ok = program.instantiate(&s, &vars, &mut fast).is_ok();
            assert_eq!(ok, s.instantiate(Some(&vars), &mut slow).is_ok());
            assert_eq!(fast, slow, "{} point {index}", s.name);
            instantiated += usize::from(ok);
        }
        // Grasps that were both left unfinished by an error would compare equal vacuously.
        assert!(instantiated > 0, "{}: no point instantiates", s.name);
    }
}

#[test]
fn the_grid_cursor_walks_the_grid_like_the_index_formula() {
    let text = common::example1("rolling", 3.0, 100.0, "[1, 1]")
        + "[sweep]\na = { from = 0.1, to = 0.3, steps = 3 }\nm = { values = [\"sliding\", \"rolling\"] }\nb = { values = [1, 2, 5, 7] }\nc = { from = -1, to = 1, steps = 1 }\n";
    let s = common::scenario(&text);
    let mut cursor = graspopt::scenario::GridCursor::default();
    let (mut a, mut b) = (vec![0.0; 4], vec![0.0; 4]);
    // In order, with jumps, and backwards.
    let order: Vec<u64> = (0..s.len())
        .chain([5, 6, 7, 0, 23, 22, 21, 11, 12])
        .collect();
    for i in order {
        cursor.seek(&s.grid, i, &mut a);
        s.grid.point(i, &mut b);
        assert_eq!(a, b, "index {i}");
    }
    s.grid.point(s.len() - 1, &mut b);
    assert_eq!(b[0], 0.3, "the last value is exactly `to`");
}

/// Every committed output in `results/` (a full CSV, or a best list alone) is what the shipped
/// scenario of that name gives now, byte for byte: a scenario whose results were not rerun
/// after a change fails here, whichever issue added it.
#[test]
fn every_committed_result_is_reproduced() {
    let mut checked = 0;
    for entry in std::fs::read_dir("results").unwrap() {
        let path = entry.unwrap().path();
        let file = path.file_name().unwrap().to_str().unwrap().to_owned();
        let Some(stem) = file.strip_suffix(".csv") else {
            continue;
        };
        let (name, best_only) = match stem.strip_suffix(".best") {
            Some(name) => (name.to_owned(), true),
            None => (stem.to_owned(), false),
        };
        if std::path::Path::new(&format!("benches/{name}.toml")).exists() {
            // A benchmark's output (ignored by git), not a committed result.
            continue;
        }
        let scenario = format!("scenarios/{name}.toml");
        assert!(
            std::path::Path::new(&scenario).exists(),
            "results/{file} has no scenario {scenario}"
        );
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(format!("{name}.csv"));
        let mut args = vec!["sweep", &scenario, "--quiet", "-o", out.to_str().unwrap()];
        if best_only {
            args.push("--no-csv");
        }
        Command::cargo_bin("graspopt")
            .unwrap()
            .args(&args)
            .assert()
            .success();
        let fresh = std::fs::read(dir.path().join(&file)).unwrap();
        let committed = std::fs::read(&path).unwrap();
        assert!(
            fresh == committed,
            "results/{file} is stale: rerun `graspopt sweep {scenario}`"
        );
        // results/ keeps small canonical outputs only.
        assert!(
            committed.iter().filter(|&&b| b == b'\n').count() <= 2001,
            "results/{file}: at most 2,000 rows"
        );
        checked += 1;
    }
    assert!(checked >= 17, "only {checked} committed results");
}

/// Every column of every shipped scenario's table and best list that is not a sweep variable
/// is one that `is_output_column` knows, with `[output] detail` and `robust` too: so a sweep
/// variable can never share a column's name (it is a scenario error), and a table never has
/// two columns of one name.
#[test]
fn output_column_names_are_known_to_the_sweep_name_check() {
    use graspopt::scenario::{names::is_output_column, Scenario};
    for entry in std::fs::read_dir("scenarios").unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        for text in [text.clone(), text.clone() + "\n[output]\ndetail = true\n"] {
            let Ok(s) = Scenario::from_toml(&text) else {
                continue; // [output] given twice
            };
            let fingers: Vec<&str> = s.fingers.iter().map(|f| f.name.as_str()).collect();
            let mut header = graspopt::run::row::header(&s);
            if s.select.is_some() {
                let best = String::from_utf8(graspopt::run::select::best_header(&s)).unwrap();
                header.extend(best.trim_end().split(',').map(str::to_owned));
            }
            for col in header {
                if s.grid.vars.iter().any(|v| v.name == col) {
                    continue;
                }
                assert!(
                    is_output_column(&col, &fingers),
                    "{}: column `{col}` is unknown to the check",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn a_sweep_variable_named_like_an_output_column_is_a_scenario_error() {
    let text = common::read("scenarios/paper_fig14_17_force.toml");
    let var = text
        .lines()
        .find_map(|l| l.split_once(" = { from"))
        .map(|(name, _)| name.trim().to_owned())
        .unwrap();
    for name in ["status", "index", "lambda_min", "f1_q1", "f2_tau2", "f1_fx"] {
        let renamed = text
            .replace(&format!("{var} = {{"), &format!("{name} = {{"))
            .replace(&format!("\"{var}\""), &format!("\"{name}\""))
            .replace(&format!("-{var}"), &format!("-{name}"));
        let e = graspopt::scenario::Scenario::from_toml(&renamed)
            .expect_err(name)
            .to_string();
        assert!(
            e.contains(&format!("sweep.{name}")) && e.contains("output column"),
            "{name}: {e}"
        );
    }
    // A name that only begins like a finger's columns is a name of its own.
    let renamed = text
        .replace(&format!("{var} = {{"), "f1_push = {")
        .replace(&format!("\"{var}\""), "\"f1_push\"")
        .replace(&format!("-{var}"), "-f1_push");
    graspopt::scenario::Scenario::from_toml(&renamed).unwrap();
}
