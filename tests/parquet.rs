//! Parquet output (`sweep -o PATH.parquet`, `--format`): the table equals the CSV field by
//! field (names, types, nulls where the CSV is empty, every double bit-equal to the value its
//! CSV text parses to), on every shipped scenario and on random grids; metadata, compression
//! and row groups as the contract says; `--resume` of a cut partial, `--shard` and `merge`.
//! Files are read back with the parquet crate.

mod common;

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::DataType;
use assert_cmd::Command;
use graspopt::run::parquet_out::{metadata_value, read_all, KEY_SCENARIO, KEY_SHARD, KEY_VERSION};
use parquet::file::metadata::{ParquetMetaData, ParquetMetaDataReader};
use proptest::prelude::*;
use std::fs::File;
use std::path::{Path, PathBuf};

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

fn run(args: &[&str]) -> std::process::Output {
    graspopt().args(args).output().unwrap()
}

fn run_ok(args: &[&str]) {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn footer(path: &Path) -> ParquetMetaData {
    ParquetMetaDataReader::new()
        .parse_and_finish(&File::open(path).unwrap())
        .unwrap()
}

/// The metadata of the Arrow schema stored in the file (`ARROW:schema`), which Arrow readers
/// (pyarrow's `read_table(f).schema.metadata`) give a table.
fn arrow_metadata(path: &Path) -> std::collections::HashMap<String, String> {
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(
        File::open(path).unwrap(),
    )
    .unwrap()
    .schema()
    .metadata()
    .clone()
    .into()
}

fn table(path: &Path) -> Vec<RecordBatch> {
    read_all(&File::open(path).unwrap()).unwrap()
}

/// Every row of `csv` (header first) equals the Parquet table field by field
/// ([`common::table_differs_from_csv`]).
fn assert_table_equals_csv(parquet: &[RecordBatch], csv: &str, what: &str) {
    if let Err(e) = common::table_differs_from_csv(parquet, csv, what) {
        panic!("{e}");
    }
}

/// The scenario in `dir` under `name.toml`.
fn write_scenario(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn every_shipped_sweep_as_parquet_equals_its_csv() {
    let dir = tempfile::tempdir().unwrap();
    let mut n = 0;
    let mut paths: Vec<PathBuf> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    for path in paths {
        let text = std::fs::read_to_string(&path).unwrap();
        let stem = path.file_stem().unwrap().to_str().unwrap().to_owned();
        let csv = dir.path().join(format!("{stem}.csv"));
        let pq = dir.path().join(format!("{stem}.parquet"));
        let scenario_arg = path.to_str().unwrap();
        run_ok(&[
            "sweep",
            scenario_arg,
            "--quiet",
            "-o",
            csv.to_str().unwrap(),
        ]);
        let csv_best = std::fs::read(dir.path().join(format!("{stem}.best.csv"))).ok();
        run_ok(&["sweep", scenario_arg, "--quiet", "-o", pq.to_str().unwrap()]);
        // The best list stays CSV, beside the table, and is the same.
        let pq_best = std::fs::read(dir.path().join(format!("{stem}.best.csv"))).ok();
        assert_eq!(pq_best, csv_best, "{stem}: best list");
        assert!(!Path::new(&format!("{}.partial", pq.display())).exists());
        let csv_text = std::fs::read_to_string(&csv).unwrap();
        assert_table_equals_csv(&table(&pq), &csv_text, &stem);

        let md = footer(&pq);
        assert_eq!(
            metadata_value(&md, KEY_VERSION),
            Some(env!("CARGO_PKG_VERSION"))
        );
        assert_eq!(metadata_value(&md, KEY_SCENARIO), Some(text.as_str()));
        assert_eq!(metadata_value(&md, KEY_SHARD), None, "{stem}: not a shard");
        assert!(metadata_value(&md, "ARROW:schema").is_some());
        // The Arrow schema carries the same keys.
        let arrow = arrow_metadata(&pq);
        assert_eq!(arrow.len(), 2, "{stem}: {:?}", arrow.keys());
        assert_eq!(arrow[KEY_SCENARIO], text, "{stem}");
        assert_eq!(arrow[KEY_VERSION], env!("CARGO_PKG_VERSION"), "{stem}");
        let rows = md.file_metadata().num_rows() as u64;
        let group = graspopt::run::parquet_out::row_group_rows(rows) as i64;
        let groups = md.row_groups();
        for (k, g) in groups.iter().enumerate() {
            assert!(g.num_rows() <= 1 << 20);
            if k + 1 < groups.len() {
                assert_eq!(g.num_rows(), group, "{stem}: row group {k}");
            } else {
                assert!(
                    g.num_rows() <= group && g.num_rows() > 0,
                    "{stem}: the last row group"
                );
            }
            for c in g.columns() {
                assert!(
                    matches!(c.compression(), parquet::basic::Compression::ZSTD(_)),
                    "{stem}: {:?}",
                    c.compression()
                );
            }
        }
        n += 1;
    }
    assert!(n >= 9, "{n} scenarios");
}

/// Example 1 with a random sweep: numeric ranges and lists (zeros, negative values and
/// forces whose sign flips, so that −0.0 and empty fields occur), a string mode variable.
fn random_grid(
    fx: (f64, f64, u64),
    kappa: Vec<f64>,
    modes: Vec<&'static str>,
    theta: (f64, f64, u64),
) -> String {
    let text = common::example1("mode", 1.0, 100.0, "[2, 1]");
    let text = common::edit_n(&text, "mode = \"mode\"", "mode = \"m\"", 2);
    let text = common::edit(&text, "force = [1e0, 0]", "force = [\"fx\", 0]");
    let text = common::edit(&text, "force = [-1e0, 0]", "force = [\"-fx\", 0]");
    let text = common::edit_n(&text, "curvature = 1e2", "curvature = \"k\"", 2);
    let text = common::edit(
        &text,
        "angles = [\"pi/4\", \"pi/2\"]",
        "angles = [\"t\", \"pi/2\"]",
    );
    let kappa: Vec<String> = kappa.iter().map(|k| format!("{k:e}")).collect();
    let modes: Vec<String> = modes.iter().map(|m| format!("\"{m}\"")).collect();
    format!(
        "{text}\n[sweep]\nm = {{ values = [{}] }}\nfx = {{ from = {:e}, to = {:e}, steps = {} }}\nk = {{ values = [{}] }}\nt = {{ from = {:e}, to = {:e}, steps = {} }}\n",
        modes.join(", "),
        fx.0,
        fx.1,
        fx.2,
        kappa.join(", "),
        theta.0,
        theta.1,
        theta.2
    )
}

/// The in-memory table and the Parquet file of `text`'s sweep equal its CSV; returns the
/// in-memory batches.
fn tables_agree(text: &str) -> Vec<RecordBatch> {
    use graspopt::run::sweep::{run, run_table, SweepOptions};
    use graspopt::scenario::Scenario;
    let scenario = Scenario::from_toml(text).unwrap();
    let opts = SweepOptions {
        threads: std::num::NonZeroUsize::new(2),
        shard: graspopt::run::sweep::Shard::ALL,
        skip: 0,
        csv: true,
        top: 0,
        rows: true,
    };
    let mut csv = graspopt::run::row::header_line(&scenario, false);
    run(&scenario, &opts, &mut csv, &()).unwrap();
    let mut batches: Vec<RecordBatch> = Vec::new();
    run_table(&scenario, &opts, &mut batches, &()).unwrap();
    assert_eq!(
        *batches[0].schema(),
        *graspopt::run::columns::schema(&scenario)
    );
    // Through a file too.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.parquet");
    let mut w = graspopt::run::parquet_out::TableWriter::create(
        File::create(&path).unwrap(),
        graspopt::run::columns::schema(&scenario),
        graspopt::run::parquet_out::metadata_pairs(text, None),
        graspopt::run::parquet_out::row_group_rows(scenario.len()),
    )
    .unwrap();
    for b in &batches {
        w.write(b).unwrap();
    }
    w.finish().unwrap();
    let csv = String::from_utf8(csv).unwrap();
    assert_table_equals_csv(&batches, &csv, "in memory");
    assert_table_equals_csv(&table(&path), &csv, "file");
    batches
}

/// An in-memory table's batches of at least `PACK_MIN_BYTES` of doubles (here 16384 rows of
/// some forty DOUBLE columns, over 5 MB) hold their first DOUBLE columns of values of their
/// own one after the other in one allocation of whole huge pages (`ColumnBuilder::packed`: 16
/// columns of 16384 rows per 2 MiB), with the values and nulls of the CSV; smaller batches
/// (the last one's 832 rows) keep a buffer per column. A column with the same values as an
/// earlier one (`lambda_1` and `lambda_min`) shares its buffer, and a column that holds the
/// same one value in two full batches of one worker shares the first batch's buffer.
#[test]
fn large_in_memory_batches_pack_their_doubles_and_equal_the_csv() {
    use arrow_array::Float64Array;
    // 2 modes × 35 forces × 3 curvatures × 160 angles = 33600 points: two full batches and a
    // short one.
    let text = random_grid(
        (-2.0, 3.0, 35),
        vec![0.0, -300.0, 150.0],
        vec!["rolling", "sliding"],
        (0.3, 0.9, 160),
    );
    let batches = tables_agree(&text);
    let rows: Vec<usize> = batches.iter().map(RecordBatch::num_rows).collect();
    assert_eq!(rows, [16384, 16384, 832], "{rows:?}");
    let doubles = |b: &RecordBatch| -> Vec<(String, Float64Array)> {
        b.schema()
            .fields()
            .iter()
            .zip(b.columns())
            .filter_map(|(f, c)| {
                let a = c.as_any().downcast_ref::<Float64Array>()?;
                Some((f.name().clone(), a.clone()))
            })
            .collect()
    };
    let start = |a: &Float64Array| a.values().inner().as_ptr() as usize;
    // The distinct buffers of a batch's DOUBLE columns, in column order.
    let starts = |b: &RecordBatch| -> Vec<usize> {
        let mut seen = Vec::new();
        for (_, a) in doubles(b) {
            if !seen.contains(&start(&a)) {
                seen.push(start(&a));
            }
        }
        seen
    };
    let column = |b: &RecordBatch, name: &str| {
        doubles(b)
            .into_iter()
            .find(|(n, _)| n == name)
            .map(|(_, a)| a)
            .unwrap()
    };
    for b in &batches {
        assert_eq!(
            start(&column(b, "lambda_1")),
            start(&column(b, "lambda_min"))
        );
        assert_ne!(
            start(&column(b, "lambda_2")),
            start(&column(b, "lambda_min"))
        );
    }
    // Constant in both batches, with the same value: where one worker made both batches, the
    // second shares the first's buffer (each worker's builder keeps its own).
    let one_worker = {
        use graspopt::run::sweep::{run_table, SweepOptions};
        let scenario = graspopt::scenario::Scenario::from_toml(&text).unwrap();
        let opts = SweepOptions {
            threads: std::num::NonZeroUsize::new(1),
            shard: graspopt::run::sweep::Shard::ALL,
            skip: 0,
            csv: true,
            top: 0,
            rows: true,
        };
        let mut b: Vec<RecordBatch> = Vec::new();
        run_table(&scenario, &opts, &mut b, &()).unwrap();
        b
    };
    assert_eq!(one_worker, batches);
    let constant = |a: &Float64Array| {
        let bits = a.values()[0].to_bits();
        // (A null is NaN in the values: an all-null column is constant too.)
        a.values()
            .iter()
            .all(|x| x.to_bits() == bits)
            .then_some(bits)
    };
    let mut shared = 0;
    for ((name, a), (_, b)) in doubles(&one_worker[0]).iter().zip(doubles(&one_worker[1])) {
        match (constant(a), constant(&b)) {
            (Some(x), Some(y)) if x == y => {
                assert_eq!(start(a), start(&b), "{name}");
                shared += 1;
            }
            _ => assert_ne!(start(a), start(&b), "{name}"),
        }
    }
    assert!(shared > 0, "no column is constant in both batches");
    let full = starts(&batches[0]);
    assert!(full.len() * 16384 * 8 >= graspopt::run::columns::PACK_MIN_BYTES);
    let packed = full.len() / 16 * 16;
    assert!(
        packed >= 16 && packed < full.len(),
        "{} distinct DOUBLE columns",
        full.len()
    );
    for (k, w) in full[..packed].windows(2).enumerate() {
        assert_eq!(
            w[1] - w[0],
            16384 * 8,
            "distinct DOUBLE columns {k} and {} of the full batch",
            k + 1
        );
    }
    // One allocation: every column's buffer is a slice of the same bytes.
    assert_eq!(full[0] % 4096, 0, "a mapping starts a page");
    // The columns past the whole pages keep buffers of their own.
    let rest = &full[packed - 1..];
    assert!(
        rest.windows(2).any(|w| w[1].abs_diff(w[0]) != 16384 * 8),
        "the columns past the huge pages were packed too"
    );
    let short = starts(&batches[2]);
    assert!(
        short.windows(2).any(|w| w[1].abs_diff(w[0]) != 832 * 8),
        "the short batch was packed too"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    #[test]
    fn random_grids_as_parquet_equal_their_csv(
        lo in -5.0f64..0.0,
        hi in 0.0f64..5.0,
        steps in 1u64..7,
        kappa in proptest::collection::vec(prop_oneof![Just(0.0), Just(-300.0), -400.0f64..1000.0], 1..4),
        sliding in any::<bool>(),
        t0 in 0.3f64..1.0,
        tsteps in 1u64..5,
    ) {
        let modes = if sliding { vec!["rolling", "sliding"] } else { vec!["rolling"] };
        tables_agree(&random_grid((lo, hi, steps), kappa, modes, (t0, t0 + 0.4, tsteps)));
    }
}

#[test]
fn negative_zero_is_written_as_zero_in_both_tables() {
    use graspopt::run::row::{RowSink, RowWriter};
    let mut buf = Vec::new();
    let mut w = RowWriter::new(&mut buf);
    RowSink::float(&mut w, -0.0);
    RowSink::float(&mut w, f64::NAN);
    RowSink::float(&mut w, f64::NEG_INFINITY);
    RowSink::float(&mut w, -1.5);
    w.end();
    assert_eq!(String::from_utf8(buf).unwrap(), "0.0,,,-1.5\n");
    let schema = std::sync::Arc::new(arrow_schema::Schema::new(vec![
        arrow_schema::Field::new("a", DataType::Float64, true),
        arrow_schema::Field::new("b", DataType::Float64, true),
        arrow_schema::Field::new("c", DataType::Float64, true),
        arrow_schema::Field::new("d", DataType::Float64, true),
    ]));
    let mut b = graspopt::run::columns::ColumnBuilder::with_schema(schema, 1);
    b.float(-0.0);
    b.float(f64::NAN);
    b.float(f64::NEG_INFINITY);
    b.float(-1.5);
    b.end_row();
    let batch = b.finish().unwrap();
    let col = |i: usize| {
        batch
            .column(i)
            .as_any()
            .downcast_ref::<Float64Array>()
            .unwrap()
            .clone()
    };
    assert_eq!(col(0).value(0).to_bits(), 0.0f64.to_bits());
    assert!(col(1).is_null(0) && col(2).is_null(0));
    assert_eq!(col(3).value(0), -1.5);
}

#[test]
fn a_field_of_the_wrong_type_is_an_error_not_a_panic() {
    use graspopt::run::row::RowSink;
    let schema = std::sync::Arc::new(arrow_schema::Schema::new(vec![
        arrow_schema::Field::new("index", DataType::Int64, true),
        arrow_schema::Field::new("stable", DataType::Boolean, true),
    ]));
    let mut b = graspopt::run::columns::ColumnBuilder::with_schema(schema.clone(), 1);
    b.int(0);
    b.float(1.0);
    b.end_row();
    let e = b.finish().unwrap_err();
    assert_eq!(
        e.to_string(),
        "column 1 (`stable`) is Boolean, but the row gave it a float field"
    );
    let mut b = graspopt::run::columns::ColumnBuilder::with_schema(schema, 1);
    b.int(0);
    b.end_row();
    assert!(b.finish().unwrap_err().to_string().contains("1 fields"));
}

#[test]
fn evaluate_gives_the_rows_of_any_indices_in_their_order() {
    let text = std::fs::read_to_string("scenarios/paper_fig14_17_force.toml").unwrap();
    let scenario = graspopt::scenario::Scenario::from_toml(&text).unwrap();
    let batches = graspopt::run::columns::evaluate_indices(&scenario, &[5, 3, 5, 400], 2).unwrap();
    let idx = index_column(&batches);
    assert_eq!(idx, vec![5, 3, 5, 400]);
    assert_eq!(batches.len(), 2);
    let empty = graspopt::run::columns::evaluate_indices(&scenario, &[], 8).unwrap();
    assert_eq!(empty.len(), 1);
    assert_eq!(empty[0].num_rows(), 0);
    assert_eq!(
        *empty[0].schema(),
        *graspopt::run::columns::schema(&scenario)
    );
    let e = graspopt::run::columns::evaluate_indices(&scenario, &[3, 802], 8).unwrap_err();
    assert_eq!(
        e.to_string(),
        "index 802 is outside the grid, which has 802 point(s): indices 0..=801"
    );
}

#[test]
fn recycled_column_buffers_give_the_same_batches() {
    // The sweep's writer hands written batches back to the workers' builders (`ColumnPool`):
    // a builder that fills recycled buffers gives the rows a fresh one gives, and does reuse
    // them (from the third batch on, the values live in buffers given back: the buffers of
    // batch k + 1 are taken when batch k is finished, before it is given back).
    use graspopt::run::columns::{evaluate_indices, ColumnBuilder, ColumnPool};
    use std::collections::HashSet;
    let text = std::fs::read_to_string("scenarios/paper_fig14_17_force.toml").unwrap();
    let scenario = graspopt::scenario::Scenario::from_toml(&text).unwrap();
    let pool = std::sync::Arc::new(ColumnPool::default());
    let mut builder = ColumnBuilder::new(&scenario, 64).with_pool(pool.clone());
    let mut ev = graspopt::PointEvaluator::new(&scenario);
    let indices: Vec<u64> = (0..scenario.len()).collect();
    let mut given: HashSet<usize> = HashSet::new();
    for (k, chunk) in indices.chunks(64).enumerate() {
        for &i in chunk {
            ev.evaluate(i);
            builder.push(&ev, i);
        }
        let got = builder.finish().unwrap();
        let want = evaluate_indices(&scenario, chunk, 64).unwrap();
        assert_eq!(got.columns(), want[0].columns(), "batch {k}");
        let doubles: Vec<usize> = got
            .columns()
            .iter()
            .filter_map(|c| c.as_any().downcast_ref::<Float64Array>())
            .map(|a| a.values().as_ptr() as usize)
            .collect();
        if k >= 2 {
            assert!(
                doubles.iter().all(|p| given.contains(p)),
                "batch {k}: fresh buffers"
            );
        }
        given.extend(doubles);
        pool.give(got);
    }
}

#[test]
fn format_follows_the_extension_and_a_contradiction_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let s = "scenarios/paper_fig14_17_force.toml";
    let csv = dir.path().join("a.csv");
    let out = run(&[
        "sweep",
        s,
        "--quiet",
        "--format",
        "parquet",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--format parquet contradicts the extension of -o") && err.contains("a.csv"),
        "{err}"
    );
    assert!(!csv.exists());
    let pq = dir.path().join("a.parquet");
    let out = run(&[
        "sweep",
        s,
        "--quiet",
        "--format",
        "csv",
        "-o",
        pq.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    // Another extension follows --format (CSV by default).
    let dat = dir.path().join("b.dat");
    run_ok(&[
        "sweep",
        s,
        "--quiet",
        "--format",
        "parquet",
        "-o",
        dat.to_str().unwrap(),
    ]);
    assert_eq!(&std::fs::read(&dat).unwrap()[..4], b"PAR1");
    run_ok(&["sweep", s, "--quiet", "-o", dat.to_str().unwrap()]);
    assert!(std::fs::read_to_string(&dat).unwrap().starts_with("index,"));
    // --format parquet without -o: results/<name>.parquet; --no-csv writes no table.
    graspopt()
        .current_dir(dir.path())
        .args([
            "sweep",
            &std::fs::canonicalize(s).unwrap().to_string_lossy(),
            "--quiet",
            "--format",
            "parquet",
        ])
        .assert()
        .success();
    assert!(dir
        .path()
        .join("results/paper_fig14_17_force.parquet")
        .exists());
    let none = dir.path().join("none.parquet");
    run_ok(&[
        "sweep",
        s,
        "--quiet",
        "--no-csv",
        "-o",
        none.to_str().unwrap(),
    ]);
    assert!(!none.exists());
}

/// The rows in row groups of 2^16 (of a shard of fewer than 2^20 + 1 rows).
const GROUP: u64 = 1 << 16;

/// A scenario of 3·2^16 + 1000 cheap points: four row groups, the last of 1000 rows.
fn four_group_scenario(dir: &Path) -> PathBuf {
    let text = common::example1("rolling", 3.0, 100.0, "[2, 1]");
    let text = common::edit(&text, "force = [3e0, 0]", "force = [\"fx\", 0]");
    let text = common::edit(&text, "force = [-3e0, 0]", "force = [\"-fx\", 0]");
    let text = format!(
        "{text}\n[sweep]\nfx = {{ from = 1, to = 5, steps = {} }}\n",
        3 * GROUP + 1000
    );
    write_scenario(dir, "ex1", &text)
}

/// The `index` column (the first) of a table's batches, in order.
fn index_column(batches: &[RecordBatch]) -> Vec<i64> {
    batches
        .iter()
        .flat_map(|b| {
            b.column(0)
                .as_any()
                .downcast_ref::<Int64Array>()
                .unwrap()
                .values()
                .to_vec()
        })
        .collect()
}

fn tables_equal(a: &[RecordBatch], b: &[RecordBatch]) -> bool {
    common::table_text(a) == common::table_text(b)
}

#[test]
fn a_cut_partial_resumes_to_the_same_table() {
    let dir = tempfile::tempdir().unwrap();
    let s = four_group_scenario(dir.path());
    let s = s.to_str().unwrap();
    let full = dir.path().join("full.parquet");
    run_ok(&[
        "sweep",
        s,
        "--quiet",
        "--threads",
        "2",
        "-o",
        full.to_str().unwrap(),
    ]);
    let md = footer(&full);
    let groups: Vec<i64> = md.row_groups().iter().map(|g| g.num_rows()).collect();
    assert_eq!(
        graspopt::run::parquet_out::row_group_rows(3 * GROUP + 1000),
        GROUP
    );
    let g = GROUP as i64;
    assert_eq!(groups, vec![g, g, g, 1000], "row groups of 2^16 rows");
    let bytes = std::fs::read(&full).unwrap();
    let reference = table(&full);
    // The file only grows while it is written: any prefix is what a killed run leaves. Cut
    // inside the first row group (only F0 is complete), just after F1, inside the second row
    // group, just after F3 and inside the final footer.
    let start = |g: usize| md.row_groups()[g].columns()[0].byte_range().0 as usize;
    let (g1, g3) = (start(1), start(3));
    let cuts = [g1 / 4, g1, g1 + 100, g3, bytes.len() - 10];
    let kept_rows = [0u64, GROUP, GROUP, 3 * GROUP, 3 * GROUP];
    for (&cut, &kept) in cuts.iter().zip(&kept_rows) {
        let out = dir.path().join("cut.parquet");
        let partial = dir.path().join("cut.parquet.partial");
        std::fs::write(&partial, &bytes[..cut]).unwrap();
        let o = run(&[
            "sweep",
            s,
            "--quiet",
            "--resume",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "cut {cut}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains(&format!("resumed: {kept} rows kept")),
            "cut {cut}: {stdout}"
        );
        assert!(!partial.exists());
        assert!(tables_equal(&table(&out), &reference), "cut {cut}");
        std::fs::remove_file(&out).unwrap();
    }
}

/// Runs `sweep SCENARIO --quiet --resume EXTRA… -o OUT` on a partial that must be refused:
/// exit 2, the partial's bytes untouched. Returns the message.
fn refused_resume(scenario: &str, out: &Path, extra: &[&str]) -> String {
    let partial = PathBuf::from(format!("{}.partial", out.display()));
    let before = std::fs::read(&partial).unwrap();
    let mut args = vec!["sweep", scenario, "--quiet", "--resume"];
    args.extend_from_slice(extra);
    args.extend(["-o", out.to_str().unwrap()]);
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(
        std::fs::read(&partial).unwrap(),
        before,
        "the partial is untouched"
    );
    err
}

#[test]
fn a_partial_of_other_row_groups_is_exit_2_and_untouched() {
    use graspopt::run::parquet_out::{metadata_pairs, row_group_rows, TableWriter};
    let dir = tempfile::tempdir().unwrap();
    let a = "scenarios/paper_fig14_17_force.toml";
    let text = std::fs::read_to_string(a).unwrap();
    let pq = dir.path().join("t.parquet");
    run_ok(&["sweep", a, "--quiet", "-o", pq.to_str().unwrap()]);
    let batches = table(&pq);
    let rows: usize = batches.iter().map(RecordBatch::num_rows).sum();
    assert!(rows >= 3, "{rows}");
    assert_eq!(footer(&pq).num_row_groups(), 1);
    assert_eq!(row_group_rows(rows as u64), 1 << 16);
    // The same rows and metadata in row groups of a third of them: not what this run writes.
    let partial = dir.path().join("t.parquet.partial");
    let mut w = TableWriter::create(
        File::create(&partial).unwrap(),
        batches[0].schema(),
        metadata_pairs(&text, None),
        (rows / 3) as u64,
    )
    .unwrap();
    for b in &batches {
        w.write(b).unwrap();
    }
    w.finish().unwrap();
    assert!(footer(&partial).num_row_groups() >= 3);
    let err = refused_resume(a, &pq, &[]);
    assert!(
        err.contains(&format!(
            "row group 0 holds {} rows where this run writes {rows}",
            rows / 3
        )),
        "{err}"
    );
}

#[test]
fn a_partial_of_another_run_is_exit_2_and_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let a = "scenarios/paper_fig14_17_force.toml";
    let pq = dir.path().join("t.parquet");
    let partial = dir.path().join("t.parquet.partial");
    run_ok(&["sweep", a, "--quiet", "-o", pq.to_str().unwrap()]);
    // Another scenario's table (other columns).
    std::fs::rename(&pq, &partial).unwrap();
    let before = std::fs::read(&partial).unwrap();
    let b = "scenarios/paper_fig19_20_curvature.toml";
    let err = refused_resume(b, &pq, &[]);
    assert!(
        err.contains("cannot resume") && err.contains("columns differ"),
        "{err}"
    );
    // The same columns, another scenario text: the metadata says so.
    let text = std::fs::read_to_string(a).unwrap() + "\n# edited\n";
    let edited = write_scenario(dir.path(), "edited", &text);
    let err = refused_resume(edited.to_str().unwrap(), &pq, &[]);
    assert!(err.contains("`graspopt.scenario`"), "{err}");
    let line = text.lines().count() - 1;
    assert!(
        err.contains(&format!(
            "differs from this run's at line {line}: the text's end where this run has ``"
        )),
        "the first line that differs: {err}"
    );
    // The same scenario as another shard.
    let err = refused_resume(a, &pq, &["--shard", "1/2"]);
    assert!(
        err.contains("`graspopt.shard`") && err.contains("`1/2`"),
        "{err}"
    );
    // Not Parquet at all.
    std::fs::write(&partial, b"index,fx\n0,1\n").unwrap();
    let err = refused_resume(a, &pq, &[]);
    assert!(err.contains("no complete Parquet footer"), "{err}");
    // The same run's (finished) partial resumes with nothing to add.
    std::fs::write(&partial, &before).unwrap();
    run_ok(&[
        "sweep",
        a,
        "--quiet",
        "--resume",
        "-o",
        pq.to_str().unwrap(),
    ]);
    let kept = dir.path().join("before.parquet");
    std::fs::write(&kept, &before).unwrap();
    assert!(tables_equal(&table(&pq), &table(&kept)));
    assert!(!partial.exists());
}

#[test]
fn shards_merge_into_the_full_table_by_copying_row_groups() {
    let dir = tempfile::tempdir().unwrap();
    let s = "scenarios/paper_fig19_20_curvature.toml";
    let full = dir.path().join("full.parquet");
    run_ok(&["sweep", s, "--quiet", "-o", full.to_str().unwrap()]);
    let parts: Vec<PathBuf> = (0..3)
        .map(|k| {
            let p = dir.path().join(format!("part{k}.parquet"));
            run_ok(&[
                "sweep",
                s,
                "--quiet",
                "--shard",
                &format!("{k}/3"),
                "-o",
                p.to_str().unwrap(),
            ]);
            assert_eq!(
                metadata_value(&footer(&p), KEY_SHARD),
                Some(format!("{k}/3").as_str())
            );
            assert_eq!(arrow_metadata(&p)[KEY_SHARD], format!("{k}/3"));
            p
        })
        .collect();
    let merged = dir.path().join("merged.parquet");
    // Parts in any order, without --scenario.
    run_ok(&[
        "merge",
        merged.to_str().unwrap(),
        parts[2].to_str().unwrap(),
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
    ]);
    assert!(tables_equal(&table(&merged), &table(&full)));
    let md = footer(&merged);
    assert_eq!(metadata_value(&md, KEY_SHARD), None);
    // The merged file's Arrow schema holds its own metadata, not the first part's shard.
    let arrow = arrow_metadata(&merged);
    assert!(!arrow.contains_key(KEY_SHARD), "{:?}", arrow.keys());
    assert_eq!(
        arrow.get(KEY_VERSION).map(String::as_str),
        Some(env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(
        metadata_value(&md, KEY_SCENARIO),
        Some(std::fs::read_to_string(s).unwrap().as_str())
    );
    // The column chunks are the parts' bytes.
    let merged_bytes = std::fs::read(&merged).unwrap();
    for (g, part) in md.row_groups().iter().zip(&parts) {
        let part_bytes = std::fs::read(part).unwrap();
        let pmd = footer(part);
        for (c, pc) in g.columns().iter().zip(pmd.row_groups()[0].columns()) {
            let (s0, l0) = c.byte_range();
            let (s1, l1) = pc.byte_range();
            assert_eq!(
                merged_bytes[s0 as usize..(s0 + l0) as usize],
                part_bytes[s1 as usize..(s1 + l1) as usize]
            );
        }
    }
    // A gap, and a missing last part (seen without --scenario).
    let o = run(&[
        "merge",
        merged.to_str().unwrap(),
        parts[0].to_str().unwrap(),
        parts[2].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("gap: indices 384..=767 are missing before")
    );
    let o = run(&[
        "merge",
        merged.to_str().unwrap(),
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("gap: indices 768..=1151 are missing at the end"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Parts of another scenario.
    let other = dir.path().join("other.parquet");
    run_ok(&[
        "sweep",
        "scenarios/paper_fig14_17_force.toml",
        "--quiet",
        "-o",
        other.to_str().unwrap(),
    ]);
    let o = run(&[
        "merge",
        merged.to_str().unwrap(),
        parts[0].to_str().unwrap(),
        other.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    // CSV and Parquet mixed.
    let csv = dir.path().join("p.csv");
    run_ok(&[
        "sweep",
        s,
        "--quiet",
        "--shard",
        "1/3",
        "-o",
        csv.to_str().unwrap(),
    ]);
    let o = run(&[
        "merge",
        merged.to_str().unwrap(),
        parts[0].to_str().unwrap(),
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("all CSV or all Parquet"));
    // With --scenario: the best lists beside the parts are merged too.
    run_ok(&[
        "merge",
        "--scenario",
        s,
        merged.to_str().unwrap(),
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
        parts[2].to_str().unwrap(),
    ]);
    assert!(tables_equal(&table(&merged), &table(&full)));
    // A --scenario whose text is not the one the parts were swept from (a comment added) is
    // refused: its [select] would rank rows it did not write.
    let edited = dir.path().join("edited.toml");
    std::fs::write(
        &edited,
        std::fs::read_to_string(s).unwrap() + "# edited after the sweep\n",
    )
    .unwrap();
    let o = run(&[
        "merge",
        "--scenario",
        edited.to_str().unwrap(),
        merged.to_str().unwrap(),
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
        parts[2].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`graspopt.scenario` differs from that of --scenario")
            && err.contains("edited.toml"),
        "{err}"
    );
}

/// The column chunk statistics that the writer computes from its pages (min, max, nulls) are
/// those of the values read back, for every column of a table with nulls, booleans and strings.
#[test]
fn column_chunk_statistics_are_those_of_the_values() {
    use parquet::file::statistics::Statistics;
    let dir = tempfile::tempdir().unwrap();
    let pq = dir.path().join("t.parquet");
    run_ok(&[
        "sweep",
        "scenarios/fixture_bracket.toml",
        "--quiet",
        "-o",
        pq.to_str().unwrap(),
    ]);
    let md = footer(&pq);
    let batches = table(&pq);
    assert_eq!(md.num_row_groups(), 1);
    let rows = md.row_groups()[0].num_rows() as usize;
    let (mut checked, mut mixed) = (0, 0);
    for (c, meta) in md.row_groups()[0].columns().iter().enumerate() {
        let stats = meta.statistics().expect("statistics per column chunk");
        let col: Vec<&dyn Array> = batches.iter().map(|b| b.column(c).as_ref()).collect();
        let nulls: usize = col.iter().map(|a| a.null_count()).sum();
        assert_eq!(stats.null_count_opt(), Some(nulls as u64), "column {c}");
        mixed += usize::from(nulls > 0 && nulls < rows);
        match stats {
            Statistics::Double(s) => {
                let v: Vec<f64> = col
                    .iter()
                    .flat_map(|a| {
                        let a = a.as_any().downcast_ref::<Float64Array>().unwrap();
                        a.iter().flatten().collect::<Vec<_>>()
                    })
                    .collect();
                let lo = v.iter().copied().reduce(f64::min);
                let hi = v.iter().copied().reduce(f64::max);
                assert_eq!(s.min_opt().copied(), lo, "column {c} min");
                assert_eq!(s.max_opt().copied(), hi, "column {c} max");
                assert_eq!(
                    s.nan_count_opt(),
                    Some(0),
                    "column {c}: no NaN, and said so"
                );
                assert!(
                    meta.encodings()
                        .any(|e| e == parquet::basic::Encoding::BYTE_STREAM_SPLIT),
                    "column {c}: DOUBLE values byte-stream split"
                );
            }
            Statistics::Int64(s) => {
                let v: Vec<i64> = col
                    .iter()
                    .flat_map(|a| {
                        let a = a.as_any().downcast_ref::<Int64Array>().unwrap();
                        a.iter().flatten().collect::<Vec<_>>()
                    })
                    .collect();
                assert_eq!(s.min_opt(), v.iter().min(), "column {c} min");
                assert_eq!(s.max_opt(), v.iter().max(), "column {c} max");
            }
            Statistics::Boolean(s) => {
                let v: Vec<bool> = col
                    .iter()
                    .flat_map(|a| {
                        let a = a.as_any().downcast_ref::<BooleanArray>().unwrap();
                        a.iter().flatten().collect::<Vec<_>>()
                    })
                    .collect();
                assert_eq!(s.min_opt(), v.iter().min(), "column {c} min");
                assert_eq!(s.max_opt(), v.iter().max(), "column {c} max");
            }
            Statistics::ByteArray(s) => {
                let v: Vec<&str> = col
                    .iter()
                    .flat_map(|a| {
                        let a = a.as_any().downcast_ref::<StringArray>().unwrap();
                        a.iter().flatten().collect::<Vec<_>>()
                    })
                    .collect();
                let bytes = |b: Option<&parquet::data_type::ByteArray>| {
                    b.map(|b| std::str::from_utf8(b.data()).unwrap().to_owned())
                };
                let own = |s: Option<&&str>| s.map(|s| (*s).to_owned());
                assert_eq!(bytes(s.min_opt()), own(v.iter().min()), "column {c} min");
                assert_eq!(bytes(s.max_opt()), own(v.iter().max()), "column {c} max");
            }
            other => panic!("column {c}: statistics of another type: {other:?}"),
        }
        checked += 1;
    }
    assert!(checked > 40, "{checked} columns");
    assert!(
        mixed > 0,
        "some column has nulls and values (bit-packed levels)"
    );
}

#[test]
fn a_writer_dropped_unfinished_leaves_its_finished_row_groups_behind_their_footer() {
    use arrow_schema::{Field, Schema};
    use graspopt::run::parquet_out::{find_last_footer, TableWriter, MAX_ROW_GROUP_ROWS};
    use std::sync::Arc;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.parquet");
    let schema = Arc::new(Schema::new(vec![
        Field::new("index", DataType::Int64, true),
        Field::new("x", DataType::Float64, true),
    ]));
    let batch = |from: u64, n: u64| {
        RecordBatch::try_new(
            schema.clone(),
            vec![
                Arc::new(Int64Array::from_iter_values(
                    (from..from + n).map(|i| i as i64),
                )),
                Arc::new(Float64Array::from_iter_values(
                    (from..from + n).map(|i| (i as f64).sqrt()),
                )),
            ],
        )
        .unwrap()
    };
    let rows = MAX_ROW_GROUP_ROWS + 1000;
    let write = |finish: bool| {
        let file = File::create(&path).unwrap();
        let mut w =
            TableWriter::create(file, schema.clone(), Vec::new(), MAX_ROW_GROUP_ROWS).unwrap();
        w.write(&batch(0, MAX_ROW_GROUP_ROWS / 2)).unwrap();
        w.write(&batch(MAX_ROW_GROUP_ROWS / 2, MAX_ROW_GROUP_ROWS / 2))
            .unwrap();
        // The first row group is complete and being written on the writer's own thread.
        if finish {
            w.write(&batch(MAX_ROW_GROUP_ROWS, 1000)).unwrap();
            assert_eq!(w.finish().unwrap(), rows);
        }
    };
    // Dropped right away (a run that failed or was stopped): the row group in flight is
    // written out, and its footer is the file's end.
    write(false);
    let (md, end) = find_last_footer(&mut File::open(&path).unwrap())
        .unwrap()
        .expect("a complete footer");
    assert_eq!(end, std::fs::metadata(&path).unwrap().len());
    assert_eq!(md.num_row_groups(), 1);
    assert_eq!(md.file_metadata().num_rows(), MAX_ROW_GROUP_ROWS as i64);
    let index = index_column(&table(&path));
    assert_eq!(index, (0..MAX_ROW_GROUP_ROWS as i64).collect::<Vec<_>>());
    // Finished: both row groups, every row.
    write(true);
    let md = footer(&path);
    assert_eq!(md.num_row_groups(), 2);
    assert_eq!(md.file_metadata().num_rows(), rows as i64);
    assert!(tables_equal(
        &table(&path),
        &[
            batch(0, MAX_ROW_GROUP_ROWS),
            batch(MAX_ROW_GROUP_ROWS, 1000)
        ]
    ));
}
