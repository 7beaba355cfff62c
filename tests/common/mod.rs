//! Shared helpers of the integration tests: scenario text for the paper's Example 1, checked
//! edits of scenario text, a one-call analysis through the library, and the paper's closed
//! forms that more than one test file needs, the `check`-must-reject helpers of the
//! bad-input tests, and the run-and-read-its-output helpers of the CLI tests.
#![allow(dead_code)]

pub mod force_space;
pub mod paper;
pub mod random;

use graspopt::analysis::Analysis;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

/// Example 1 (Sec. 9) as TOML: two 2R fingers, `fx` on finger 1, `-fx` on finger 2,
/// object curvature `kappa_o`, `stiffness` a TOML value for both fingers.
pub fn example1(mode: &str, fx: f64, kappa_o: f64, stiffness: &str) -> String {
    example1_with(
        mode,
        fx,
        kappa_o,
        stiffness,
        stiffness,
        ("pi/4", "pi/2"),
        ("3*pi/4", "-pi/2"),
    )
}

/// Example 1 with each finger's stiffness and joint angles given.
pub fn example1_with(
    mode: &str,
    fx: f64,
    kappa_o: f64,
    s1: &str,
    s2: &str,
    q1: (&str, &str),
    q2: (&str, &str),
) -> String {
    format!(
        r#"name = "ex1"
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["{}", "{}"]
tip_radius = 0.005
stiffness = {s1}
force = [{fx:e}, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = {kappa_o:e}
mode = "{mode}"

[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["{}", "{}"]
tip_radius = 0.005
stiffness = {s2}
force = [{:e}, 0]
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = {kappa_o:e}
mode = "{mode}"
"#,
        q1.0, q1.1, q2.0, q2.1, -fx
    )
}

/// The prismatic model of Example 1 (Fig. 16): `S = diag(sx, sy)` at the contact.
pub fn example1_prismatic(mode: &str, fx: f64, sx: f64, sy: f64) -> String {
    let finger = |name: &str, base_angle: &str, x: f64, normal: &str, f: f64| {
        format!(
            r#"
[[finger]]
name = "{name}"
base_angle = "{base_angle}"
joints = [ {{ type = "prismatic", q = 0 }}, {{ type = "prismatic", offset = [0, 0, "pi/2"], q = 0 }} ]
tip = [0, -0.005]
tip_radius = 0.005
stiffness = [{sx:e}, {sy:e}]
force = [{f:e}, 0]
[finger.contact]
point = [{x:e}, 0]
normal = "{normal}"
curvature = 100
mode = "{mode}"
"#
        )
    };
    format!(
        "name = \"ex1p\"\n{}{}",
        finger("f1", "0", 0.02, "0", fx),
        finger("f2", "pi", -0.02, "pi", -fx)
    )
}

/// Parses scenario text (panics with the message on error).
pub fn scenario(text: &str) -> Scenario {
    Scenario::from_toml(text).unwrap_or_else(|e| panic!("scenario does not parse: {e}\n{text}"))
}

/// Analyses grid point 0 of scenario text.
pub fn analyze(text: &str) -> Analysis {
    let s = scenario(text);
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(0);
    ev.analysis().clone()
}

/// Relative difference of two numbers, scaled by the larger magnitude (or 1e-300).
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// `text` with each of the `count` occurrences of `from` replaced by `to`. Panics unless
/// `from` occurs exactly `count` times, so that an edit of a shipped scenario (or of generated
/// text) cannot silently stop applying when that text changes.
pub fn edit_n(text: &str, from: &str, to: &str, count: usize) -> String {
    let found = text.matches(from).count();
    assert_eq!(
        found, count,
        "{from:?} occurs {found} times, the edit expects {count}, in:\n{text}"
    );
    text.replace(from, to)
}

/// `text` with its one occurrence of `from` replaced by `to` (panics unless there is exactly
/// one): [`edit_n`] with a count of 1.
pub fn edit(text: &str, from: &str, to: &str) -> String {
    edit_n(text, from, to, 1)
}

/// The text of a shipped file (a path relative to the crate root), or a panic naming it.
pub fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Writes `text` to a temporary file named `name` and runs `graspopt check` on it.
pub fn check(name: &str, text: &str) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let path: std::path::PathBuf = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .arg("check")
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(out.stdout.is_empty(), "check prints nothing on stdout");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "no panic: {stderr}"
    );
    (out.status.code().unwrap(), stderr)
}

/// Asserts exit code 2 and one error line containing the file name and every fragment.
pub fn rejects(name: &str, text: &str, fragments: &[&str]) {
    let (code, stderr) = check(name, text);
    assert_eq!(code, 2, "exit code for {name}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "one message: {stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(stderr.contains(name), "names the file: {stderr}");
    for f in fragments {
        assert!(stderr.contains(f), "message {stderr:?} lacks {f:?}");
    }
}

/// Runs `graspopt ARGS`, which must succeed (else its stderr is the panic message), and returns
/// its standard output.
pub fn run_ok(args: &[&str]) -> Vec<u8> {
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "graspopt {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// [`run_ok`] for a command that prints JSON (`analyze --format json`), parsed.
pub fn run_json(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&run_ok(args)).unwrap()
}

/// [`run_ok`] for a command that prints text.
pub fn run_text(args: &[&str]) -> String {
    String::from_utf8(run_ok(args)).unwrap()
}

/// Writes `text` to `s.toml` in a new temporary folder and runs `graspopt sweep` on it with
/// `-o s.csv`, which must succeed. The folder (keep it alive while reading) and the CSV path;
/// a best list, where `[select]` asks for one, is `s.best.csv` beside it.
pub fn sweep_text(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, text).unwrap();
    let out = dir.path().join("s.csv");
    run_ok(&[
        "sweep",
        toml.to_str().unwrap(),
        "--quiet",
        "-o",
        out.to_str().unwrap(),
    ]);
    (dir, out)
}

/// The columns of a table (all its batches) as text, for comparing two tables of one schema
/// exactly whatever their batch boundaries: doubles by their bits, nulls as `∅`.
pub fn table_text(t: &[arrow_array::RecordBatch]) -> Vec<Vec<String>> {
    use arrow_array::Array;
    let Some(first) = t.first() else {
        return Vec::new();
    };
    (0..first.num_columns())
        .map(|c| {
            let mut v = Vec::new();
            for b in t {
                let col = b.column(c);
                for i in 0..b.num_rows() {
                    if col.is_null(i) {
                        v.push("∅".to_owned());
                        continue;
                    }
                    v.push(match col.data_type() {
                        arrow_schema::DataType::Float64 => col
                            .as_any()
                            .downcast_ref::<arrow_array::Float64Array>()
                            .unwrap()
                            .value(i)
                            .to_bits()
                            .to_string(),
                        arrow_schema::DataType::Int64 => col
                            .as_any()
                            .downcast_ref::<arrow_array::Int64Array>()
                            .unwrap()
                            .value(i)
                            .to_string(),
                        arrow_schema::DataType::Boolean => col
                            .as_any()
                            .downcast_ref::<arrow_array::BooleanArray>()
                            .unwrap()
                            .value(i)
                            .to_string(),
                        _ => col
                            .as_any()
                            .downcast_ref::<arrow_array::StringArray>()
                            .unwrap()
                            .value(i)
                            .to_owned(),
                    });
                }
            }
            v
        })
        .collect()
}

/// [`table_text`] of a Parquet file.
pub fn parquet_text(path: &std::path::Path) -> Vec<Vec<String>> {
    let f = std::fs::File::open(path).unwrap();
    table_text(&graspopt::run::parquet_out::read_all(&f).unwrap())
}

/// Two locators and a clamp (a two-joint finger) on a 0.1 m × 0.06 m block of 0.5 kg, with
/// `[forces] assign`, `grip = 1` and the line `limit`, and the line `clamp` in the clamp's
/// contact (`push = 20`, say).
pub fn clamp_fixture(assign: &str, limit: &str, clamp: &str) -> String {
    format!(
        r#"name = "fixture"
[object]
mass = 0.5
[forces]
assign = "{assign}"
grip = 1
{limit}
[[finger]]
name = "left"
locator = true
tip_radius = 0.005
stiffness = {{ prismatic = [1e5, 1e5] }}
[finger.contact]
point = [-0.05, 0]
normal = "pi"
curvature = 0
mode = "rolling"
friction = 0.5
[[finger]]
name = "bottom"
locator = true
tip_radius = 0.005
stiffness = {{ prismatic = [1e5, 1e5] }}
[finger.contact]
point = [0, -0.03]
normal = "-pi/2"
curvature = 0
mode = "rolling"
friction = 0.5
[[finger]]
name = "clamp"
links = [0.05, 0.05]
angles = ["pi/2", "pi/2"]
tip_radius = 0.005
stiffness = [10, 10]
[finger.contact]
point = [0.05, 0]
normal = 0
curvature = 0
mode = "rolling"
friction = 0.5
{clamp}
"#
    )
}

/// One sliding two-joint finger (links 0.03 m, angles π/4 and π/2, 1 N along x) with its
/// contact `at = {at}` on the object `shape` (the lines of `[object.shape]`), `object` extra
/// lines of `[object]` and `tail` after the finger (a `[sweep]`, say).
pub fn one_finger_on(shape: &str, object: &str, at: &str, tail: &str) -> String {
    format!(
        r#"name = "one_finger"
[object]
{object}
[object.shape]
{shape}
[[finger]]
name = "f"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [1, 0]
[finger.contact]
at = {at}
mode = "sliding"
{tail}"#
    )
}

/// [`one_finger_on`] a 0.04 m square centred on Σo (perimeter 0.16 m, s = 0 at the middle
/// of its right edge): its top-right corner is at s = 0.125.
pub fn on_square(at: &str, tail: &str) -> String {
    one_finger_on("type = \"rectangle\"\nsize = [0.04, 0.04]", "", at, tail)
}

/// Whether the Parquet table `parquet` equals the CSV text `csv` (header first) field by field,
/// as the contract says: the same names in the same order, every field nullable, `index`
/// INT64, a sweep variable DOUBLE or STRING, `status` STRING, `stable`, `refined`, `*_ok` and
/// `*_internal_stable` BOOLEAN, every other column DOUBLE, a null exactly where the CSV is empty, and every double bit-equal to the
/// value its text parses to, finite and never −0.0. `Err` says where it first differs
/// (`what` names the run).
pub fn table_differs_from_csv(
    parquet: &[arrow_array::RecordBatch],
    csv: &str,
    what: &str,
) -> Result<(), String> {
    use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray};
    use arrow_schema::DataType;
    let mut r = csv::ReaderBuilder::new().from_reader(csv.as_bytes());
    let header: Vec<String> = r
        .headers()
        .map_err(|e| format!("{what}: the CSV header does not parse: {e}"))?
        .iter()
        .map(String::from)
        .collect();
    let schema = parquet
        .first()
        .ok_or_else(|| format!("{what}: the Parquet file has no batch"))?
        .schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    if names != header {
        return Err(format!(
            "{what}: column names and order: Parquet {names:?}, CSV {header:?}"
        ));
    }
    // The sweep variables sit between `index` and `status`.
    let status = names
        .iter()
        .position(|n| *n == "status")
        .unwrap_or(names.len());
    for (position, f) in schema.fields().iter().enumerate() {
        let n = f.name().as_str();
        if !f.is_nullable() {
            return Err(format!("{what}: {n} is not nullable"));
        }
        let want: &[DataType] = if position == 0 {
            &[DataType::Int64]
        } else if position < status {
            &[DataType::Float64, DataType::Utf8]
        } else if n == "status" {
            &[DataType::Utf8]
        } else if n == "stable"
            || n == "refined"
            || n.ends_with("_ok")
            || n.ends_with("_internal_stable")
        {
            &[DataType::Boolean]
        } else {
            &[DataType::Float64]
        };
        if !want.contains(f.data_type()) {
            return Err(format!("{what}: {n} is {:?}", f.data_type()));
        }
    }
    let rows: Vec<csv::StringRecord> = r
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{what}: a CSV row does not parse: {e}"))?;
    let total: usize = parquet.iter().map(arrow_array::RecordBatch::num_rows).sum();
    if total != rows.len() {
        return Err(format!(
            "{what}: {total} Parquet rows, {} CSV rows",
            rows.len()
        ));
    }
    let mut row = 0;
    for b in parquet {
        for i in 0..b.num_rows() {
            let rec = &rows[row];
            if rec.len() != header.len() {
                return Err(format!(
                    "{what}: CSV row {row} has {} fields for {} columns",
                    rec.len(),
                    header.len()
                ));
            }
            for (c, field) in rec.iter().enumerate() {
                let col = b.column(c);
                let at = format!("{what}: row {row}, column {}", header[c]);
                if field.is_empty() {
                    if !col.is_null(i) {
                        return Err(format!("{at}: the CSV is empty, Parquet is not null"));
                    }
                    continue;
                }
                if !col.is_valid(i) {
                    return Err(format!("{at}: `{field}` in the CSV, null in Parquet"));
                }
                let same = match col.data_type() {
                    DataType::Int64 => {
                        let v = col.as_any().downcast_ref::<Int64Array>().unwrap().value(i);
                        v.to_string() == field
                    }
                    DataType::Float64 => {
                        let v = col
                            .as_any()
                            .downcast_ref::<Float64Array>()
                            .unwrap()
                            .value(i);
                        let parsed: f64 = field
                            .parse()
                            .map_err(|e| format!("{at}: `{field}` is not a number: {e}"))?;
                        if !v.is_finite() || (v == 0.0 && v.is_sign_negative()) {
                            return Err(format!("{at}: Parquet holds {v:?}"));
                        }
                        v.to_bits() == parsed.to_bits()
                    }
                    DataType::Boolean => {
                        let v = col
                            .as_any()
                            .downcast_ref::<BooleanArray>()
                            .unwrap()
                            .value(i);
                        v.to_string() == field
                    }
                    DataType::Utf8 => {
                        let v = col.as_any().downcast_ref::<StringArray>().unwrap().value(i);
                        v == field
                    }
                    t => return Err(format!("{at}: type {t:?}")),
                };
                if !same {
                    return Err(format!(
                        "{at}: `{field}` in the CSV, another value in Parquet"
                    ));
                }
            }
            row += 1;
        }
    }
    Ok(())
}
