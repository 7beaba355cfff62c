//! The library calls behind the Python package (python/): a sweep or an evaluation that its
//! caller stops (`Progress::stop_requested`, `rows::evaluate_indices_until`), the best list as
//! a table (`rows::best_table` of `select::best_csv`), and `report::analyze_report`.

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::DataType;
use graspopt::run::columns::{best_table, evaluate_indices, evaluate_indices_until, EvaluateError};
use graspopt::run::sweep::{run, run_table, Progress, Shard, SweepError, SweepOptions};
use graspopt::Scenario;
use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicU64, Ordering};

fn load(name: &str) -> Scenario {
    let text = std::fs::read_to_string(format!("scenarios/{name}.toml")).unwrap();
    Scenario::from_toml(&text).unwrap()
}

fn opts(threads: usize, top: usize) -> SweepOptions {
    SweepOptions {
        threads: NonZeroUsize::new(threads),
        shard: Shard::ALL,
        skip: 0,
        csv: false,
        top,
        rows: true,
    }
}

/// Asks to stop once `after` points have been asked about.
struct StopAfter {
    asked: AtomicU64,
    after: u64,
}

impl Progress for StopAfter {
    fn advance(&self, _n: u64) {}
    fn stop_requested(&self) -> bool {
        self.asked.fetch_add(1, Ordering::Relaxed) >= self.after
    }
}

#[test]
fn a_stopped_sweep_ends_with_stopped_within_a_point_per_worker() {
    let s = load("paper_fig19_20_curvature");
    for threads in [1, 2] {
        let stop = StopAfter {
            asked: AtomicU64::new(0),
            after: 100,
        };
        let mut batches: Vec<RecordBatch> = Vec::new();
        let r = run_table(&s, &opts(threads, 0), &mut batches, &stop);
        assert!(matches!(r, Err(SweepError::Stopped)), "{r:?}");
        let rows: usize = batches.iter().map(RecordBatch::num_rows).sum();
        assert!(rows < s.len() as usize, "{rows} rows of {}", s.len());
        // Every worker asks once more after the stop, then ends.
        let asked = stop.asked.load(Ordering::Relaxed);
        assert!(asked <= 100 + 2 * threads as u64, "asked {asked} times");
        let r = run(&s, &opts(threads, 3), &mut std::io::sink(), &stop);
        assert!(matches!(r, Err(SweepError::Stopped)), "{r:?}");
    }
    // Never stopping is the whole run.
    let mut batches: Vec<RecordBatch> = Vec::new();
    let summary = run_table(&s, &opts(2, 0), &mut batches, &()).unwrap();
    assert_eq!(summary.points, s.len());
    assert_eq!(
        batches.iter().map(RecordBatch::num_rows).sum::<usize>() as u64,
        s.len()
    );
}

#[test]
fn a_stopped_evaluation_ends_with_stopped() {
    let s = load("paper_fig19_20_curvature");
    let asked = AtomicU64::new(0);
    let stop = || asked.fetch_add(1, Ordering::Relaxed) >= 10;
    let indices: Vec<u64> = (0..50).collect();
    let r = evaluate_indices_until(&s, &indices, 16, &stop);
    assert!(matches!(r, Err(EvaluateError::Stopped)), "{r:?}");
    assert_eq!(asked.load(Ordering::Relaxed), 11);
    let all = evaluate_indices_until(&s, &indices, 16, &|| false).unwrap();
    assert_eq!(all, evaluate_indices(&s, &indices, 16).unwrap());
}

/// The best list as `sweep` writes it, read back as a table: the committed best lists.
#[test]
fn best_table_reads_the_best_list_with_its_types() {
    for name in [
        "paper_fig22_23_joint_angle",
        "paper_fig22_23_refined",
        "plan_fixture_plate",
    ] {
        let s = load(name);
        let list = graspopt::run::select::best_list_of_grid(&s, NonZeroUsize::new(2), &()).unwrap();
        let csv = graspopt::run::select::best_csv(&s, &list);
        let committed = std::fs::read(format!("results/{name}.best.csv")).unwrap();
        assert_eq!(
            String::from_utf8_lossy(&csv),
            String::from_utf8_lossy(&committed),
            "{name}: best_csv is the committed best list"
        );
        let t = best_table(&s, &csv).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let mut reader = csv::ReaderBuilder::new().from_reader(text.as_bytes());
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        let names: Vec<String> = t
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(names, header, "{name}");
        let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(t.num_rows(), records.len(), "{name}");
        assert!(t.num_rows() > 0, "{name}");
        for (c, field) in t.schema().fields().iter().enumerate() {
            assert!(field.is_nullable());
            let col = t.column(c);
            let n = field.name().as_str();
            for (r, rec) in records.iter().enumerate() {
                let text = &rec[c];
                assert_eq!(col.is_null(r), text.is_empty(), "{name} {n} row {r}");
                if text.is_empty() {
                    continue;
                }
                match col.data_type() {
                    DataType::Int64 => {
                        assert!(n == "rank" || n == "index", "{n}");
                        let v = col.as_any().downcast_ref::<Int64Array>().unwrap().value(r);
                        assert_eq!(v.to_string(), text, "{name} {n}");
                    }
                    DataType::Float64 => {
                        let v = col
                            .as_any()
                            .downcast_ref::<Float64Array>()
                            .unwrap()
                            .value(r);
                        let want: f64 = text.parse().unwrap();
                        assert_eq!(v.to_bits(), want.to_bits(), "{name} {n} row {r}");
                    }
                    DataType::Boolean => {
                        let v = col
                            .as_any()
                            .downcast_ref::<BooleanArray>()
                            .unwrap()
                            .value(r);
                        assert_eq!(v.to_string(), text, "{name} {n}");
                    }
                    DataType::Utf8 => {
                        assert!(["status", "mode", "on_border"].contains(&n), "{name} {n}");
                        let v = col.as_any().downcast_ref::<StringArray>().unwrap().value(r);
                        assert_eq!(v, text, "{name} {n}");
                    }
                    t => panic!("{name} {n}: {t:?}"),
                }
            }
            if n == "rank" {
                let ranks = col.as_any().downcast_ref::<Int64Array>().unwrap();
                let want: Vec<i64> = (1..=t.num_rows() as i64).collect();
                assert_eq!(ranks.values().to_vec(), want);
            }
        }
        assert_eq!(
            t.schema().field_with_name("refined").is_ok(),
            s.select.as_ref().unwrap().refine,
            "{name}"
        );
    }
}

#[test]
fn best_table_of_text_that_is_not_a_best_list_is_an_error() {
    let s = load("paper_fig22_23_joint_angle");
    let e = best_table(&s, b"rank,index\n1,x\n").unwrap_err();
    assert!(e.to_string().contains("`index`"), "{e}");
}

#[test]
fn analyze_report_is_the_cli_json() {
    let path = "scenarios/paper_fig22_23_joint_angle.toml";
    let s = load("paper_fig22_23_joint_angle");
    let report = graspopt::present::report::analyze_report(&s, 400, true, true, None);
    let lib = serde_json::to_value(&report).unwrap();
    let out = assert_cmd::Command::cargo_bin("graspopt")
        .unwrap()
        .args([
            "analyze", path, "--format", "json", "--index", "400", "--verify", "--detail",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(lib, cli);
    assert_eq!(lib["index"], 400);
    assert!(lib["verify"]["max_rel_diff"].as_f64().unwrap() < 1e-9);
}
