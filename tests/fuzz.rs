//! A seeded mutation fuzzer over the shipped scenarios: every `scenarios/*.toml` is parsed as
//! TOML, mutated (numbers pushed to extremes, expressions that fail, keys removed or added,
//! arrays lengthened or cut, strings swapped), written back and run through the command line
//! (`check`, `analyze --format json`, `analyze` text, `draw`, and `sweep` on small grids, to
//! CSV and to Parquet, and its second shard of two on two threads).
//!
//! Each run must end with exit 0 or 2 (1 is an I/O or internal failure, and no I/O fails here),
//! never by a signal, a panic or a hang, and no output may report `ok` next to a non-finite
//! number or write `NaN`/`inf` where a number belongs. A file that `check` accepts must also be
//! accepted by `analyze`, `draw` and `sweep` (a rule that only breaks later is a hole in the
//! validation), the Parquet table of a sweep must equal its CSV field by field (names,
//! types, nulls where the CSV is empty, doubles bit-equal to the text), and the shard's rows
//! must be the full sweep's, byte for byte.
//!
//! The mutants are a pure function of the seed, so a failure is reproduced by running again;
//! the failing file is printed in the message and kept under `target/fuzz-findings/`. The
//! default budget (`GRASPOPT_FUZZ_CASES`, default 5,000 mutants; `GRASPOPT_FUZZ_SEED`, default
//! 17) keeps the run near a minute on two cores in the release build; raise it locally to
//! search longer.

mod common;

use serde_json::Value as Json;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use toml::Value;

/// A run that takes longer than this is a hang (every shipped scenario's `check`, `analyze`
/// and `draw` takes well under a second; small sweeps a few seconds at most).
const HANG: Duration = Duration::from_secs(30);

/// Sweeps are run only on grids up to this size, so that the budget goes to many mutants.
const SWEEP_POINTS: u64 = 400;

/// SplitMix64: a small, fully determined pseudo-random generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
}

/// Numbers that break things: zeros, subnormals, huge and tiny magnitudes, near-integers.
const EXTREMES: &[f64] = &[
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e-320,
    1e-200,
    1e-12,
    1e-9,
    -1e-9,
    1e-6,
    1e6,
    1e9,
    1e12,
    1e18,
    1e160,
    -1e160,
    1e200,
    1e300,
    1e308,
    -1e308,
    9_007_199_254_740_993.0,
    std::f64::consts::PI,
    std::f64::consts::TAU,
];

/// Expressions that are not numbers, or numbers only by a hair.
const BAD_EXPRESSIONS: &[&str] = &[
    "1/0",
    "0/0",
    "sqrt(-1)",
    "ln(0)",
    "1e308*10",
    "exp(1000)",
    "nosuchname",
    "(",
    "1 +",
    "2^1024",
    "-2^0.5",
    "acos(2)",
    "pi*1e300",
    "1e-320",
    "",
];

/// Strings that stand for modes, types and choices, right and wrong.
const STRINGS: &[&str] = &[
    "rolling",
    "sliding",
    "revolute",
    "prismatic",
    "high",
    "low",
    "circle",
    "ellipse",
    "rectangle",
    "polygon",
    "path",
    "min_norm",
    "min_max",
    "max_margin",
    "max_stability",
    "given",
    "lambda_min",
    "natural_freq",
    "worst",
    "M 0 0 L 1 0 L 0 1 Z",
    "M 0 0 L 0.02 0 L 0.02 0.02 L 0 0.02 L 0.02 0 Z",
    "M 0 0 C 1e300 0 0 1e300 0 0 Z",
    "x",
    "",
    "ünïcödé",
];

/// The keys that some shipped scenario uses somewhere, and the values they take there.
fn vocabulary(corpus: &[Value]) -> Vec<(String, Value)> {
    fn walk(v: &Value, out: &mut Vec<(String, Value)>) {
        match v {
            Value::Table(t) => {
                for (k, v) in t {
                    out.push((k.clone(), v.clone()));
                    walk(v, out);
                }
            }
            Value::Array(a) => a.iter().for_each(|v| walk(v, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    corpus.iter().for_each(|v| walk(v, &mut out));
    out
}

/// A path to one node of a TOML tree.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    At(usize),
}

fn paths(v: &Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match v {
        Value::Table(t) => {
            for (k, v) in t {
                here.push(Step::Key(k.clone()));
                paths(v, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                here.push(Step::At(i));
                paths(v, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn node<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let mut v = v;
    for step in path {
        v = match (step, v) {
            (Step::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Step::At(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

fn number(rng: &mut Rng, old: Option<f64>) -> Value {
    match (rng.below(6), old) {
        // A plausible change (the grasp stays physical, so the analysis runs deep).
        (3 | 4, Some(x)) => {
            let r = (rng.below(2001) as f64 - 1000.0) / 1000.0;
            Value::Float(x * (1.0 + 0.5 * r) + if x == 0.0 { 0.01 * r } else { 0.0 })
        }
        (0, Some(x)) if x != 0.0 => {
            let k = rng.below(601) as i32 - 300;
            Value::Float(x * 10f64.powi(k))
        }
        (1, Some(x)) => Value::Float(x * (1.0 + 1e-9) + f64::EPSILON),
        (2, _) => Value::Integer(*rng.pick(&[0i64, 1, -1, 2, 3, 7, 1 << 40, i64::MAX, i64::MIN])),
        _ => Value::Float(*rng.pick(EXTREMES)),
    }
}

/// One mutation of `v` in place.
fn mutate(v: &mut Value, rng: &mut Rng, vocabulary: &[(String, Value)]) {
    let mut all = Vec::new();
    paths(v, &mut Vec::new(), &mut all);
    let path = rng.pick(&all).clone();
    let Some(target) = node(v, &path) else { return };
    match rng.below(10) {
        // Numbers to extremes, and strings to other strings (wherever they are).
        0..=3 => match target {
            Value::Float(x) => *target = number(rng, Some(*x)),
            Value::Integer(i) => *target = number(rng, Some(*i as f64)),
            Value::String(_) => {
                *target = if rng.chance(50) {
                    Value::String(rng.pick(STRINGS).to_string())
                } else {
                    Value::String(rng.pick(BAD_EXPRESSIONS).to_string())
                }
            }
            Value::Boolean(b) => *target = Value::Boolean(!*b),
            _ => *target = number(rng, None),
        },
        // A number becomes an expression (that fails, or that names a sweep variable).
        4 => *target = Value::String(rng.pick(BAD_EXPRESSIONS).to_string()),
        // Arrays get longer or shorter.
        5 => {
            if let Value::Array(a) = target {
                if !a.is_empty() && rng.chance(50) {
                    let i = rng.below(a.len());
                    a.remove(i);
                } else if let Some(first) = a.first().cloned() {
                    let copies = if rng.chance(10) { 2000 } else { 1 };
                    for _ in 0..copies {
                        a.push(first.clone());
                    }
                } else {
                    a.push(number(rng, None));
                }
            } else {
                *target = Value::Array(vec![target.clone(), number(rng, None)]);
            }
        }
        // A key is removed.
        6 => {
            if let Value::Table(t) = target {
                let keys: Vec<String> = t.keys().cloned().collect();
                if !keys.is_empty() {
                    t.remove(rng.pick(&keys));
                }
            }
        }
        // A key that exists elsewhere (with a value it takes elsewhere) is added here.
        7 => {
            if let Value::Table(t) = target {
                let (k, val) = rng.pick(vocabulary).clone();
                t.insert(k, val);
            }
        }
        // A whole subtree is replaced by another key's value.
        8 => *target = rng.pick(vocabulary).1.clone(),
        // Type confusion.
        _ => {
            *target = match rng.below(4) {
                0 => Value::Boolean(true),
                1 => Value::Array(Vec::new()),
                2 => Value::Table(toml::map::Map::new()),
                _ => Value::String("1e400".into()),
            }
        }
    }
}

/// The number of grid points the `[sweep]` table asks for, where it is readable.
fn grid_size(v: &Value) -> Option<u64> {
    let Some(sweep) = v.get("sweep") else {
        return Some(1);
    };
    let mut n: u64 = 1;
    for var in sweep.as_table()?.values() {
        let count = if let Some(values) = var.get("values") {
            values.as_array()?.len() as u64
        } else {
            match var.get("steps")? {
                Value::Integer(i) if *i >= 1 => *i as u64,
                _ => return None,
            }
        };
        n = n.checked_mul(count)?;
    }
    Some(n)
}

/// What a finished run left.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs the binary with `args`, killing it after [`HANG`].
fn run(args: &[&str], dir: &Path) -> Result<Run, String> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_graspopt"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn: {e}"))?;
    let mut out = child.stdout.take().expect("piped stdout");
    let mut err = child.stderr.take().expect("piped stderr");
    let reader = std::thread::spawn(move || {
        let (mut o, mut e) = (Vec::new(), Vec::new());
        let _ = out.read_to_end(&mut o);
        let _ = err.read_to_end(&mut e);
        (o, e)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            break status;
        }
        if start.elapsed() > HANG {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("{args:?} did not finish within {HANG:?}"));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let (o, e) = reader.join().map_err(|_| "reader thread".to_string())?;
    Ok(Run {
        code: status.code(),
        stdout: String::from_utf8_lossy(&o).into_owned(),
        stderr: String::from_utf8_lossy(&e).into_owned(),
    })
}

/// Exit 0 or 2, no panic text.
fn clean(run: &Run, what: &str) -> Result<(), String> {
    if run.stderr.contains("panicked") || run.stderr.contains("RUST_BACKTRACE") {
        return Err(format!("{what} panicked:\n{}", run.stderr));
    }
    match run.code {
        Some(0) | Some(2) => Ok(()),
        code => Err(format!("{what} ended with {code:?}:\n{}", run.stderr)),
    }
}

/// Every number under `v` (nulls are fine: they mean "undefined here").
fn non_finite_keys(v: &Json, path: &str, out: &mut Vec<String>) {
    match v {
        Json::Number(n) if !n.as_f64().is_some_and(f64::is_finite) => out.push(path.into()),
        Json::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                non_finite_keys(v, &format!("{path}[{i}]"), out);
            }
        }
        Json::Object(o) => {
            for (k, v) in o {
                non_finite_keys(v, &format!("{path}.{k}"), out);
            }
        }
        _ => {}
    }
}

/// Words that a number must never be printed as.
fn has_non_finite_text(text: &str) -> bool {
    ["NaN", "nan", "inf", "Infinity"].iter().any(|w| {
        text.match_indices(w).any(|(at, _)| {
            // Whole words only ("info", "infeasible" and "infinite" are words, not numbers).
            let before = text[..at].chars().next_back();
            let after = text[at + w.len()..].chars().next();
            !before.is_some_and(char::is_alphanumeric) && !after.is_some_and(char::is_alphabetic)
        })
    })
}

/// Runs one mutant through every command and checks the invariants; `Ok(true)` when `check`
/// accepted it (so that it went through every command).
fn exercise(text: &str, value: &Value, dir: &Path) -> Result<bool, String> {
    let file = dir.join("case.toml");
    std::fs::write(&file, text).map_err(|e| e.to_string())?;
    let f = "case.toml";
    let check = run(&["check", f], dir)?;
    clean(&check, "check")?;
    let accepted = check.code == Some(0);
    if !accepted {
        if check.stderr.trim().is_empty() {
            return Err("check refused the file without a message".into());
        }
        return Ok(false);
    }

    let json = run(&["analyze", f, "--format", "json"], dir)?;
    clean(&json, "analyze --format json")?;
    if json.code != Some(0) {
        return Err(format!(
            "check accepted the file but analyze refused it:\n{}",
            json.stderr
        ));
    }
    let report: Json = serde_json::from_str(&json.stdout)
        .map_err(|e| format!("analyze JSON does not parse ({e}):\n{}", json.stdout))?;
    let mut bad = Vec::new();
    non_finite_keys(&report, "", &mut bad);
    if !bad.is_empty() {
        return Err(format!("analyze JSON has non-finite numbers at {bad:?}"));
    }
    if report["status"] == "ok" {
        for key in ["H", "eigenvalues", "eigenvectors", "lambda_min", "G"] {
            let v = &report[key];
            if v.is_null() || v.to_string().contains("null") {
                return Err(format!("status ok but {key} is (partly) null: {v}"));
            }
        }
    }
    if report["stable"] == true && report["status"] != "ok" {
        return Err("stable without status ok".into());
    }

    let text = run(&["analyze", f], dir)?;
    clean(&text, "analyze")?;
    if text.code != Some(0) {
        return Err(format!(
            "analyze (text) refused what analyze --format json took:\n{}",
            text.stderr
        ));
    }
    if report["status"] == "ok" && has_non_finite_text(&text.stdout) {
        return Err(format!(
            "analyze text prints a non-finite number at an ok point:\n{}",
            text.stdout
        ));
    }

    let svg = dir.join("case.svg");
    let draw = run(&["draw", f, "-o", "case.svg"], dir)?;
    clean(&draw, "draw")?;
    if draw.code != Some(0) {
        return Err(format!(
            "check accepted the file but draw refused it:\n{}",
            draw.stderr
        ));
    }
    let picture = std::fs::read_to_string(&svg).map_err(|e| format!("draw wrote no SVG: {e}"))?;
    if has_non_finite_text(&picture) {
        return Err("the SVG holds a non-finite coordinate".into());
    }

    if grid_size(value).is_some_and(|n| n <= SWEEP_POINTS) {
        let sweep = run(
            &["sweep", f, "-o", "case.csv", "--quiet", "--threads", "1"],
            dir,
        )?;
        clean(&sweep, "sweep")?;
        if sweep.code != Some(0) {
            return Err(format!(
                "check accepted the file but sweep refused it:\n{}",
                sweep.stderr
            ));
        }
        let csv = std::fs::read_to_string(dir.join("case.csv"))
            .map_err(|e| format!("sweep wrote no CSV: {e}"))?;
        if has_non_finite_text(&csv) {
            return Err("the CSV holds a non-finite number".into());
        }
        // The same sweep as Parquet: the same exit, and the table the CSV's field by field.
        let parquet = run(
            &[
                "sweep",
                f,
                "-o",
                "case.parquet",
                "--quiet",
                "--threads",
                "1",
            ],
            dir,
        )?;
        clean(&parquet, "sweep -o case.parquet")?;
        if parquet.code != Some(0) {
            return Err(format!(
                "the CSV sweep ran but the Parquet one did not:\n{}",
                parquet.stderr
            ));
        }
        let table = std::fs::File::open(dir.join("case.parquet"))
            .map_err(|e| e.to_string())
            .and_then(|f| graspopt::run::parquet_out::read_all(&f).map_err(|e| e.to_string()))
            .map_err(|e| format!("the Parquet sweep's file does not read back: {e}"))?;
        common::table_differs_from_csv(&table, &csv, "sweep -o case.parquet")?;
        // A point's row is a function of that point alone: the second shard of two, on two
        // threads, is the second half of the one-thread run, line for line (the forces'
        // remembered active sets, say, must not change what a point gets).
        let half = run(
            &[
                "sweep",
                f,
                "-o",
                "case_half.csv",
                "--quiet",
                "--threads",
                "2",
                "--shard",
                "1/2",
            ],
            dir,
        )?;
        clean(&half, "sweep --shard 1/2")?;
        if half.code != Some(0) {
            return Err(format!(
                "the sweep ran but its shard 1/2 did not:\n{}",
                half.stderr
            ));
        }
        let half_csv = std::fs::read_to_string(dir.join("case_half.csv"))
            .map_err(|e| format!("sweep --shard 1/2 wrote no CSV: {e}"))?;
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        let expected = &rows[rows.len() / 2..];
        let got: Vec<&str> = half_csv.lines().skip(1).collect();
        if let Some(k) = (0..expected.len().max(got.len())).find(|&k| expected.get(k) != got.get(k))
        {
            return Err(format!(
                "row {} of shard 1/2 differs from the full sweep's:\n  full:  {}\n  shard: {}",
                rows.len() / 2 + k,
                expected.get(k).unwrap_or(&"(none)"),
                got.get(k).unwrap_or(&"(none)")
            ));
        }
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let status = header.iter().position(|h| *h == "status");
        let lambda = header.iter().position(|h| *h == "lambda_min");
        if let (Some(status), Some(lambda)) = (status, lambda) {
            for line in lines {
                let fields: Vec<&str> = line.split(',').collect();
                if fields.get(status) == Some(&"ok")
                    && fields.get(lambda).is_some_and(|v| v.is_empty())
                {
                    return Err(format!(
                        "a CSV row says ok with an empty lambda_min: {line}"
                    ));
                }
            }
        }
    }
    Ok(true)
}

fn corpus() -> Vec<(PathBuf, Value)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir("scenarios")
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("scenario text");
            let value: Value = toml::from_str(&text).expect("shipped scenario is TOML");
            (p, value)
        })
        .collect()
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn mutated_shipped_scenarios_never_panic_hang_or_report_ok_beside_non_finite_numbers() {
    let cases = env_u64("GRASPOPT_FUZZ_CASES", 5000);
    let seed = env_u64("GRASPOPT_FUZZ_SEED", 17);
    let corpus = corpus();
    let values: Vec<Value> = corpus.iter().map(|(_, v)| v.clone()).collect();
    let vocabulary = vocabulary(&values);
    let findings = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-findings");
    std::fs::create_dir_all(&findings).expect("findings folder");

    // Two workers over disjoint halves of the case list; each case is a function of
    // (seed, case number) only, so the split does not change what is tested.
    let (failures, accepted): (Vec<Vec<String>>, Vec<u64>) = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2u64)
            .map(|w| {
                let (corpus, vocabulary, findings) = (&corpus, &vocabulary, &findings);
                scope.spawn(move || {
                    let dir = tempfile::tempdir().expect("temporary folder");
                    let (mut failures, mut accepted) = (Vec::new(), 0u64);
                    for case in (w..cases).step_by(2) {
                        let mut rng = Rng(seed ^ case.wrapping_mul(0xD6E8_FEB8_6659_FD93));
                        let (origin, base) = &corpus[rng.below(corpus.len())];
                        let mut value = base.clone();
                        for _ in 0..1 + rng.below(3) {
                            mutate(&mut value, &mut rng, vocabulary);
                        }
                        let Ok(text) = toml::to_string(&value) else {
                            continue;
                        };
                        match exercise(&text, &value, dir.path()) {
                            Ok(ran) => accepted += u64::from(ran),
                            Err(why) => {
                                let kept = findings.join(format!("seed{seed}_case{case}.toml"));
                                let _ = std::fs::write(&kept, &text);
                                failures.push(format!(
                                "case {case} (from {}), kept as {}: {why}\n--- mutant ---\n{text}",
                                origin.display(),
                                kept.display()
                            ));
                                if failures.len() >= 40 {
                                    break;
                                }
                            }
                        }
                    }
                    (failures, accepted)
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().expect("worker"))
            .unzip()
    });
    let failures: Vec<String> = failures.into_iter().flatten().collect();
    let accepted: u64 = accepted.iter().sum();
    println!(
        "{cases} mutants (seed {seed}): {accepted} accepted by check and run through every command"
    );
    assert!(
        failures.is_empty(),
        "{} mutant(s) broke an invariant:\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
    // A mutator whose mutants are nearly all refused would test only the parser.
    assert!(
        accepted * 10 >= cases,
        "only {accepted} of {cases} mutants were accepted"
    );
}
