//! `graspopt merge`: the shards of a sweep, in any order, join into the bytes of the full
//! run (and with `--scenario`, their best lists into the full run's best list); a missing,
//! doubled, torn or foreign part is exit 2 naming the indices or the file, and no output is
//! left behind. Also the clap parsing of `--shard` and `--threads`.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

const SCENARIO: &str = "scenarios/paper_fig22_23_joint_angle.toml";

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").expect("the binary")
}

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENARIO)
}

fn sweep(out: &Path, extra: &[&str]) {
    graspopt()
        .arg("sweep")
        .arg(scenario())
        .arg("-o")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .assert()
        .success();
}

/// The shards K/n of the scenario, as `part.K.csv` in `dir`.
fn shards(dir: &Path, n: u64) -> Vec<PathBuf> {
    (0..n)
        .map(|k| {
            let p = dir.join(format!("part.{k}.csv"));
            sweep(&p, &["--shard", &format!("{k}/{n}")]);
            p
        })
        .collect()
}

fn merge(out: &Path, parts: &[&PathBuf], with_scenario: bool) -> std::process::Output {
    let mut cmd = graspopt();
    cmd.arg("merge");
    if with_scenario {
        cmd.arg("--scenario").arg(scenario());
    }
    cmd.arg(out).args(parts).output().expect("run")
}

/// A merge that must fail with exit 2 mentioning `needle`, leaving no output.
fn refused(out: &Path, parts: &[&PathBuf], with_scenario: bool, needle: &str) {
    let o = merge(out, parts, with_scenario);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(needle), "expected `{needle}` in: {stderr}");
    assert!(!out.exists(), "no merged file");
    let mut p = out.as_os_str().to_owned();
    p.push(".partial");
    assert!(!Path::new(&p).exists(), "no partial left behind");
}

#[test]
fn merged_shards_equal_the_full_run() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let full = d.join("full.csv");
    sweep(&full, &[]);
    let full_bytes = std::fs::read(&full).expect("full");
    let full_best = std::fs::read(d.join("full.best.csv")).expect("full best");
    for n in [1, 3, 4] {
        let sub = d.join(format!("n{n}"));
        std::fs::create_dir_all(&sub).expect("mkdir");
        let parts = shards(&sub, n);
        // In reverse order: merge orders the parts by their indices.
        let given: Vec<&PathBuf> = parts.iter().rev().collect();
        let out = sub.join("merged.csv");
        let o = merge(&out, &given, true);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains(&format!("722 rows from {n} parts")),
            "{stdout}"
        );
        assert!(
            std::fs::read(&out).expect("merged") == full_bytes,
            "{n} shards"
        );
        assert!(
            std::fs::read(sub.join("merged.best.csv")).expect("merged best") == full_best,
            "{n} shards: best list"
        );
        // Without the scenario: the same CSV (completeness from the indices alone).
        let plain = sub.join("plain.csv");
        assert!(merge(&plain, &given, false).status.success());
        assert!(std::fs::read(&plain).expect("plain") == full_bytes);
        assert!(
            !sub.join("plain.best.csv").exists(),
            "best lists need --scenario"
        );
    }
}

#[test]
fn a_missing_doubled_torn_or_foreign_part_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let parts = shards(d, 4);
    let out = d.join("merged.csv");
    let range = |k: usize| {
        let text = std::fs::read_to_string(&parts[k]).expect("part");
        let idx: Vec<u64> = text
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .next()
                    .expect("index")
                    .parse()
                    .expect("integer")
            })
            .collect();
        (idx[0], *idx.last().expect("rows"))
    };
    let (first1, last1) = range(1);
    let (first3, last3) = range(3);

    // A missing shard in the middle: a gap naming the indices.
    refused(
        &out,
        &[&parts[0], &parts[2], &parts[3]],
        false,
        &format!("gap: indices {first1}..={last1} are missing"),
    );
    // The first shard missing.
    refused(
        &out,
        &[&parts[1], &parts[2], &parts[3]],
        false,
        "gap: indices 0..=",
    );
    // The last one missing: only the scenario knows.
    refused(
        &out,
        &[&parts[0], &parts[1], &parts[2]],
        true,
        &format!("gap: indices {first3}..={last3} are missing at the end"),
    );
    // A doubled shard.
    let copy = d.join("copy.csv");
    std::fs::copy(&parts[2], &copy).expect("copy");
    refused(
        &out,
        &[&parts[0], &parts[1], &parts[2], &copy, &parts[3]],
        false,
        "overlap: index",
    );
    // A torn part (a killed shard).
    let torn = d.join("torn.csv");
    let bytes = std::fs::read(&parts[3]).expect("part");
    std::fs::write(&torn, &bytes[..bytes.len() - 5]).expect("write");
    refused(
        &out,
        &[&parts[0], &parts[1], &parts[2], &torn],
        false,
        "torn",
    );
    // Another scenario's columns.
    let other = d.join("other.csv");
    graspopt()
        .arg("sweep")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_fig14_17_force.toml"))
        .arg("-o")
        .arg(&other)
        .arg("--quiet")
        .assert()
        .success();
    refused(
        &out,
        &[&parts[0], &parts[1], &parts[2], &other],
        false,
        "header differs",
    );
    refused(
        &out,
        &[&other],
        true,
        "header differs from the scenario's header",
    );
}

#[test]
fn shard_and_threads_are_parsed_by_clap_with_clear_messages() {
    for (args, needle) in [
        (&["--shard", "4/4"][..], "expected K/N with 0 ≤ K < N"),
        (&["--shard", "x"][..], "--shard x: expected K/N"),
        (&["--threads", "0"][..], "at least 1 thread"),
        (&["--threads", "two"][..], "whole number of threads"),
        (
            &["--threads", "100000"][..],
            "at most 1024 threads (got 100000)",
        ),
    ] {
        let o = graspopt()
            .arg("sweep")
            .arg(scenario())
            .args(args)
            .args(["--no-csv", "--quiet"])
            .output()
            .expect("run");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(stderr.contains(args[0]), "names the option: {stderr}");
    }
    // More threads than chunks of points: the extra ones are not started (a thousand threads
    // on a small grid took seconds); the output is the same.
    let dir = tempfile::tempdir().unwrap();
    let csv = |threads: &str| {
        let path = dir.path().join(format!("t{threads}.csv"));
        let o = graspopt()
            .arg("sweep")
            .arg(scenario())
            .args(["--threads", threads, "--quiet", "-o"])
            .arg(&path)
            .output()
            .expect("run");
        assert_eq!(o.status.code(), Some(0));
        std::fs::read(&path).unwrap()
    };
    assert_eq!(csv("1024"), csv("1"));
}

#[test]
fn an_output_that_is_a_part_or_the_scenario_under_another_name_is_refused_untouched() {
    // A link is written directly, and `out.csv -> part.0.csv` was truncated before it was
    // read (exit 2, the part lost); a link to the scenario was replaced by the merged table.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let parts = shards(d, 3);
    let refs: Vec<&PathBuf> = parts.iter().collect();
    let bytes = std::fs::read(&parts[0]).unwrap();
    let link = d.join("out.csv");
    std::os::unix::fs::symlink(&parts[0], &link).unwrap();
    for out in [link.clone(), d.join(".").join("part.0.csv")] {
        let o = merge(&out, &refs, false);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("is also one of the parts"), "{stderr}");
        assert_eq!(
            std::fs::read(&parts[0]).unwrap(),
            bytes,
            "the part is untouched"
        );
    }
    let copy = d.join("scenario.toml");
    std::fs::copy(scenario(), &copy).unwrap();
    let text = std::fs::read(&copy).unwrap();
    let to_scenario = d.join("merged.csv");
    std::os::unix::fs::symlink(&copy, &to_scenario).unwrap();
    let o = graspopt()
        .arg("merge")
        .arg("--scenario")
        .arg(&copy)
        .arg(&to_scenario)
        .args(&refs)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is the scenario file"), "{stderr}");
    assert_eq!(
        std::fs::read(&copy).unwrap(),
        text,
        "the scenario is untouched"
    );
}

/// A finger name with a comma and a double quote is quoted in the headers, and the best lists'
/// check against the scenario reads it as CSV: the headers were split at every comma, so
/// `merge --scenario` (and the Slurm recipe, which passes it) refused the shards' own lists.
#[test]
fn shards_with_a_quoted_finger_name_merge() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let text = std::fs::read_to_string(scenario()).expect("scenario");
    let text = text.replacen("name = \"f1\"", "name = 'f,\"1'", 1);
    assert!(text.contains("name = 'f,\"1'"));
    let file = d.join("quoted.toml");
    std::fs::write(&file, text).expect("write");
    let run = |out: &Path, extra: &[&str]| {
        graspopt()
            .arg("sweep")
            .arg(&file)
            .arg("-o")
            .arg(out)
            .arg("--quiet")
            .args(extra)
            .assert()
            .success();
    };
    let full = d.join("full.csv");
    run(&full, &[]);
    assert!(std::fs::read_to_string(&full)
        .expect("full")
        .contains(",\"f,\"\"1_fx\","));
    let parts: Vec<PathBuf> = (0..2)
        .map(|k| {
            let p = d.join(format!("part.{k}.csv"));
            run(&p, &["--shard", &format!("{k}/2")]);
            p
        })
        .collect();
    let out = d.join("merged.csv");
    let o = graspopt()
        .arg("merge")
        .arg("--scenario")
        .arg(&file)
        .arg(&out)
        .args(&parts)
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&full).unwrap());
    assert_eq!(
        std::fs::read(d.join("merged.best.csv")).unwrap(),
        std::fs::read(d.join("full.best.csv")).unwrap()
    );
}
