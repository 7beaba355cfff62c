//! `sweep --resume`: a sweep cut anywhere (a partial truncated at any byte, or a process
//! killed with SIGKILL while it writes) and resumed gives the bytes of the uninterrupted run,
//! best list included, for any thread count and for shards; a partial that does not belong to
//! the scenario or shard is refused (exit 2) and left as it was.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The joint-angle study of Sec. 9.5 with the grid ordered so that the best poses (rolling,
/// large θ) come first: the best list must then be rebuilt from the kept rows.
const SELECT: &str = r#"name = "resume_select"
[sweep]
mode = { values = ["rolling", "sliding"] }
theta = { from = "5*pi/12", to = "pi/12", steps = 361 }

[select]
scale = [0.001, 0.001, "pi/180"]
top = 40

[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["theta", "pi - 2*theta"]
tip_radius = 0.005
stiffness = [1, 1]
force = [FORCE, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = -50
mode = "mode"

[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["pi - theta", "2*theta - pi"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-FORCE, 0]
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = -50
mode = "mode"
"#;

/// Example 1 rolling over a force × curvature grid large enough to be killed while it runs,
/// with a best list.
const BIG: &str = r#"name = "resume_big"
[sweep]
fx = { from = 0.5, to = 30, steps = 1000 }
kappa = { from = -100, to = 1000, steps = 400 }

[select]
top = 10

[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = ["fx", 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = "kappa"
mode = "rolling"

[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = ["-fx", 0]
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = "kappa"
mode = "rolling"
"#;

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").expect("the binary")
}

fn select_scenario(dir: &Path, force: &str) -> PathBuf {
    let path = dir.join(format!("select_{force}.toml"));
    std::fs::write(&path, SELECT.replace("FORCE", force)).expect("write scenario");
    path
}

fn partial(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

fn best(csv: &Path) -> PathBuf {
    csv.with_extension("best.csv")
}

/// `sweep FILE -o OUT` plus `extra`, which must succeed.
fn sweep(file: &Path, out: &Path, extra: &[&str]) -> String {
    let o = graspopt()
        .arg("sweep")
        .arg(file)
        .arg("-o")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .expect("run");
    assert!(
        o.status.success(),
        "sweep {extra:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("utf-8")
}

/// The byte offsets to cut a file of `len` bytes with a header of `header` bytes at: its
/// start, around the end of the header, spread over the rows (also inside rows) and at the
/// very end.
fn cuts(len: usize, header: usize) -> Vec<usize> {
    let mut v = vec![0, 1, header - 1, header, header + 1];
    v.extend((1..24).map(|i| header + (len - header) * i / 24 + i * 7 % 13));
    v.extend([len - 2, len - 1, len]);
    v.sort_unstable();
    v.dedup();
    v
}

fn check_cuts(file: &Path, dir: &Path, shard: Option<&str>) {
    let shard_args: Vec<&str> = shard.map_or(vec![], |s| vec!["--shard", s]);
    let full = dir.join("full.csv");
    sweep(file, &full, &shard_args);
    let bytes = std::fs::read(&full).expect("full");
    let best_bytes = std::fs::read(best(&full)).expect("full best");
    let header = bytes.iter().position(|&b| b == b'\n').expect("header") + 1;
    let out = dir.join("resumed.csv");
    for (i, cut) in cuts(bytes.len(), header).into_iter().enumerate() {
        std::fs::write(partial(&out), &bytes[..cut]).expect("write partial");
        let _ = std::fs::remove_file(&out);
        let _ = std::fs::remove_file(best(&out));
        let threads = if i % 2 == 0 { "1" } else { "2" };
        let mut args = vec!["--resume", "--threads", threads];
        args.extend(&shard_args);
        let stdout = sweep(file, &out, &args);
        assert!(stdout.contains("resumed: "), "{stdout}");
        assert!(
            std::fs::read(&out).expect("resumed") == bytes,
            "cut at byte {cut} of {}: the resumed CSV differs",
            bytes.len()
        );
        assert!(
            std::fs::read(best(&out)).expect("resumed best") == best_bytes,
            "cut at byte {cut}: the resumed best list differs"
        );
        assert!(!partial(&out).exists(), "the partial was renamed");
    }
}

#[test]
fn a_partial_cut_at_any_byte_resumes_to_the_uninterrupted_run() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = select_scenario(dir.path(), "3");
    check_cuts(&file, dir.path(), None);
    // The best list does come from the kept rows: its first entries are at the grid's start.
    let best_list = std::fs::read_to_string(best(&dir.path().join("full.csv"))).expect("best");
    let first_index: u64 = best_list
        .lines()
        .nth(1)
        .expect("a best point")
        .split(',')
        .nth(1)
        .expect("index")
        .parse()
        .expect("integer");
    assert!(first_index < 10, "{best_list}");
}

#[test]
fn a_shard_partial_cut_at_any_byte_resumes_to_the_uninterrupted_shard() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = select_scenario(dir.path(), "3");
    check_cuts(&file, dir.path(), Some("1/3"));
}

/// Starts `sweep --threads 1`, kills it with SIGKILL once its partial has `at` bytes, and
/// returns whether it was killed (false: it finished first).
fn kill_at(file: &Path, out: &Path, shard: &[&str], at: u64) -> bool {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_graspopt"))
        .arg("sweep")
        .arg(file)
        .arg("-o")
        .arg(out)
        .args(["--quiet", "--threads", "1"])
        .args(shard)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let p = partial(out);
    let until = Instant::now() + Duration::from_secs(120);
    loop {
        if std::fs::metadata(&p).is_ok_and(|m| m.len() >= at) {
            child.kill().expect("SIGKILL");
            child.wait().expect("reap");
            return true;
        }
        if child.try_wait().expect("wait").is_some() {
            return false;
        }
        assert!(
            Instant::now() < until,
            "the sweep did not get to {at} bytes"
        );
        std::thread::sleep(Duration::from_micros(200));
    }
}

fn check_kills(shard: &[&str]) {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("big.toml");
    std::fs::write(&file, BIG).expect("write");
    let full = dir.path().join("full.csv");
    sweep(&file, &full, shard);
    let bytes = std::fs::read(&full).expect("full");
    let best_bytes = std::fs::read(best(&full)).expect("best");
    let len = bytes.len() as u64;
    // Early, in the middle and near the end.
    for (k, at) in [len / 50, len / 2, len * 9 / 10].into_iter().enumerate() {
        let out = dir.path().join(format!("killed{k}.csv"));
        assert!(
            kill_at(&file, &out, shard, at),
            "the sweep finished before it could be killed at {at} of {len} bytes"
        );
        assert!(!out.exists(), "a killed run leaves no final file");
        let kept = std::fs::metadata(partial(&out)).expect("partial").len();
        assert!(kept < len, "killed at {kept} of {len} bytes");
        let mut args = vec!["--resume", "--threads", "2"];
        args.extend(shard);
        let stdout = sweep(&file, &out, &args);
        assert!(stdout.contains("resumed: "), "{stdout}");
        assert!(
            std::fs::read(&out).expect("resumed") == bytes,
            "killed at {kept} of {len} bytes: the resumed CSV differs"
        );
        assert!(
            std::fs::read(best(&out)).expect("best") == best_bytes,
            "killed at {kept} bytes: the best list differs"
        );
    }
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_run() {
    check_kills(&[]);
}

#[test]
fn a_killed_shard_resumes_to_the_uninterrupted_shard() {
    check_kills(&["--shard", "1/2"]);
}

/// `sweep FILE -o OUT --quiet --resume` plus `extra`, which must end with exit 2 and a
/// message of one line: that line.
fn resume_refused(file: &Path, out: &Path, extra: &[&str]) -> String {
    let o = graspopt()
        .arg("sweep")
        .arg(file)
        .arg("-o")
        .arg(out)
        .args(["--quiet", "--resume"])
        .args(extra)
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    stderr
}

/// `sweep --resume` that must fail with exit 2, mentioning `needle`, with the partial
/// untouched and no final file written.
fn refused(file: &Path, out: &Path, extra: &[&str], needle: &str) {
    let before = std::fs::read(partial(out)).expect("partial");
    let stderr = resume_refused(file, out, extra);
    assert!(stderr.contains(needle), "expected `{needle}` in: {stderr}");
    assert!(
        stderr.contains(&partial(out).display().to_string()),
        "the message names the partial: {stderr}"
    );
    assert!(
        std::fs::read(partial(out)).expect("partial") == before,
        "the partial was left untouched"
    );
    assert!(!out.exists());
}

#[test]
fn a_partial_that_does_not_belong_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let three = select_scenario(d, "3");
    let full = d.join("full.csv");
    sweep(&three, &full, &[]);
    let bytes = std::fs::read(&full).expect("full");
    let half = &bytes[..bytes.len() / 2];
    let out = d.join("r.csv");

    // Another header: the BIG scenario's columns.
    let big = d.join("big.toml");
    std::fs::write(&big, BIG).expect("write");
    std::fs::write(partial(&out), half).expect("write");
    refused(&big, &out, &[], "header differs");

    // One column renamed, one missing: one line that names the column.
    let text = String::from_utf8(half.to_vec()).expect("utf-8");
    let (header, rows) = text.split_once('\n').expect("a header line");
    let mut cols: Vec<&str> = header.split(',').collect();
    let fifth = cols[4].to_owned();
    cols[4] = "renamed";
    std::fs::write(partial(&out), format!("{}\n{rows}", cols.join(","))).expect("write");
    let needle = format!("column 5 is `renamed` where the scenario has `{fifth}`");
    refused(&three, &out, &[], &needle);
    let shorter = &header[..header.rfind(',').expect("columns")];
    std::fs::write(partial(&out), format!("{shorter}\n{rows}")).expect("write");
    refused(&three, &out, &[], "it ends after column");
    // CRLF line endings (an editor's or a transfer's), and a binary file.
    std::fs::write(partial(&out), text.replace('\n', "\r\n")).expect("write");
    refused(
        &three,
        &out,
        &[],
        "its lines end in CRLF (\\r\\n) where graspopt writes LF",
    );
    std::fs::write(partial(&out), b"PAR1\x15\x04\x15\x80\x01\xff\n\x00").expect("write");
    refused(&three, &out, &[], "it is not CSV text");
    // A control character in a name shows escaped.
    cols[4] = "ren\tamed";
    std::fs::write(partial(&out), format!("{}\n{rows}", cols.join(","))).expect("write");
    refused(&three, &out, &[], "column 5 is `ren\\tamed` where");
    std::fs::write(partial(&out), half).expect("write");

    // The same columns, another scenario (another force).
    let four = select_scenario(d, "4");
    refused(&four, &out, &[], "another scenario");

    // The rows of the whole grid resumed as a shard.
    refused(&three, &out, &["--shard", "1/3"], "was expected");

    // A row missing in the middle.
    let text = String::from_utf8(half.to_vec()).expect("utf-8");
    let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
    lines.remove(50);
    std::fs::write(partial(&out), lines.concat()).expect("write");
    refused(&three, &out, &[], "index 50 where 49 was expected");
}

#[test]
fn resuming_a_finished_run_says_so_and_changes_nothing() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = select_scenario(dir.path(), "3");
    let out = dir.path().join("done.csv");
    sweep(&file, &out, &[]);
    let (csv, list) = (
        std::fs::read(&out).expect("csv"),
        std::fs::read(best(&out)).expect("best"),
    );
    let mtime = std::fs::metadata(&out)
        .and_then(|m| m.modified())
        .expect("mtime");
    let stdout = sweep(&file, &out, &["--resume"]);
    assert!(
        stdout.contains("is complete") && stdout.contains("nothing to do"),
        "{stdout}"
    );
    assert!(std::fs::read(&out).expect("csv") == csv);
    assert!(std::fs::read(best(&out)).expect("best") == list);
    assert_eq!(
        std::fs::metadata(&out)
            .and_then(|m| m.modified())
            .expect("mtime"),
        mtime
    );
    assert!(!partial(&out).exists());
}

/// `--resume` beside a finished `out` (no partial) that is not this run's table: exit 2, one
/// line naming the file and `needle`, the file untouched and no partial made.
fn finished_refused(file: &Path, out: &Path, extra: &[&str], needle: &str) {
    let before = std::fs::read(out).expect("finished table");
    let stderr = resume_refused(file, out, extra);
    assert!(
        stderr.contains(&format!(
            "{}: --resume found this finished table, but it is not this run's",
            out.display()
        )) && stderr.contains(needle),
        "expected `{needle}` in: {stderr}"
    );
    assert!(
        std::fs::read(out).expect("table") == before,
        "left untouched"
    );
    assert!(!partial(out).exists());
}

#[test]
fn a_finished_table_of_another_run_is_not_taken_for_this_runs() {
    // It was reported complete ("nothing to do", exit 0) whatever it held.
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (three, four) = (select_scenario(d, "3"), select_scenario(d, "4"));
    for ext in ["csv", "parquet"] {
        let out = d.join(format!("done.{ext}"));
        sweep(&three, &out, &[]);
        // Another scenario with the same columns (another force).
        let another = if ext == "csv" {
            "another scenario"
        } else {
            "its metadata `graspopt.scenario` differs"
        };
        finished_refused(&four, &out, &[], another);
        // Resumed as a shard of the same scenario.
        let shard = if ext == "csv" {
            "was expected"
        } else {
            "its metadata `graspopt.shard`"
        };
        finished_refused(&three, &out, &["--shard", "2/3"], shard);
        // The right run still finds it complete.
        let stdout = sweep(&three, &out, &["--resume"]);
        assert!(stdout.contains("nothing to do"), "{stdout}");
    }
    // A CSV cut after complete rows, and a file that is no table.
    let out = d.join("done.csv");
    let bytes = std::fs::read(&out).expect("csv");
    let cut = bytes[..bytes.len() / 2]
        .iter()
        .rposition(|&b| b == b'\n')
        .expect("a line");
    let rows = bytes[..=cut].iter().filter(|&&b| b == b'\n').count() - 1;
    std::fs::write(&out, &bytes[..=cut]).expect("write");
    finished_refused(
        &three,
        &out,
        &[],
        &format!("it holds {rows} complete rows where the shard has"),
    );
    std::fs::write(&out, "garbage\n").expect("write");
    finished_refused(&three, &out, &[], "header differs");
    let out = d.join("done.parquet");
    std::fs::write(&out, "garbage\n").expect("write");
    finished_refused(&three, &out, &[], "no complete Parquet footer");
}

#[test]
fn resume_without_a_partial_runs_the_sweep() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = select_scenario(dir.path(), "3");
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    sweep(&file, &a, &[]);
    sweep(&file, &b, &["--resume"]);
    assert!(std::fs::read(&a).expect("a") == std::fs::read(&b).expect("b"));
    assert!(std::fs::read(best(&a)).expect("a") == std::fs::read(best(&b)).expect("b"));
}

#[test]
fn resume_with_no_csv_is_a_usage_error() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = select_scenario(dir.path(), "3");
    let o = graspopt()
        .arg("sweep")
        .arg(&file)
        .args(["--resume", "--no-csv", "--quiet", "-o"])
        .arg(dir.path().join("x.csv"))
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("--resume") && stderr.contains("--no-csv"),
        "{stderr}"
    );
    assert!(!dir.path().join("x.best.csv").exists(), "nothing was run");
}

#[test]
fn a_row_missing_deep_in_a_large_partial_is_found_and_named() {
    // Large enough to be scanned in several pieces in parallel.
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("big.toml");
    std::fs::write(&file, BIG).expect("write");
    let full = dir.path().join("full.csv");
    sweep(&file, &full, &[]);
    let text = std::fs::read_to_string(&full).expect("full");
    let out = dir.path().join("r.csv");
    let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
    let gone = 300_000; // grid index 300000 is on line 300002
    lines.remove(gone + 1);
    std::fs::write(partial(&out), lines.concat()).expect("write");
    refused(
        &file,
        &out,
        &["--threads", "2"],
        &format!(
            "line {}: index {} where {gone} was expected",
            gone + 2,
            gone + 1
        ),
    );
}
