//! Output paths that are not regular files: a device, a FIFO or a symbolic link
//! such as `/dev/stdout` is written to directly, never through `PATH.partial` and a rename
//! (which replaced `/dev/full` by a regular file), and a write error there is exit 1. Every
//! writer: the sweep CSV and best list, `merge`, `merge-best`, `draw`.
//!
//! The device nodes are made by the test in its own folder (`mknod`, as root): a writer that
//! renamed over one replaces only that copy. Without the rights to make one, the system's
//! `/dev/full` and `/dev/null` are used (a correct writer leaves them as they are, and the
//! tests check that).

use assert_cmd::Command;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

/// Example 1 with a short force sweep and a `[select]` (so that a sweep writes a best list).
const SWEPT: &str = r#"name = "paths"
[sweep]
fx = { from = 1, to = 3, steps = 5 }
[select]
top = 2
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
curvature = 100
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
curvature = 100
mode = "rolling"
"#;

/// A character device `name` in `dir` with the numbers of `/dev/<name>` (1,7 full; 1,3
/// null), or the system's own node when none can be made here.
fn device(dir: &Path, name: &str) -> PathBuf {
    let minor = match name {
        "full" => "7",
        _ => "3",
    };
    let path = dir.join(name);
    let made = std::process::Command::new("mknod")
        .arg(&path)
        .args(["c", "1", minor])
        .status()
        .is_ok_and(|s| s.success());
    if made {
        path
    } else {
        PathBuf::from("/dev").join(name)
    }
}

fn is_char_device(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_char_device())
}

fn partial(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

fn setup() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, SWEPT).unwrap();
    (dir, toml)
}

#[test]
fn a_full_device_is_a_write_error_and_stays_a_device() {
    let (dir, toml) = setup();
    let full = device(dir.path(), "full");
    assert!(is_char_device(&full));
    // The sweep CSV.
    let out = graspopt()
        .args(["sweep", toml.to_str().unwrap(), "--quiet", "-o"])
        .arg(&full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("No space left on device"), "{stderr}");
    assert!(stderr.contains(full.to_str().unwrap()), "{stderr}");
    assert!(is_char_device(&full), "the device was replaced");
    assert!(!partial(&full).exists());
    // The picture.
    let out = graspopt()
        .args(["draw", toml.to_str().unwrap(), "-o"])
        .arg(&full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(is_char_device(&full) && !partial(&full).exists());
    // `merge` and `merge-best` of a real sweep's shards.
    let parts: Vec<PathBuf> = (0..2)
        .map(|k| {
            let csv = dir.path().join(format!("part{k}.csv"));
            graspopt()
                .args(["sweep", toml.to_str().unwrap(), "--quiet", "--shard"])
                .arg(format!("{k}/2"))
                .arg("-o")
                .arg(&csv)
                .assert()
                .success();
            csv
        })
        .collect();
    let out = graspopt()
        .arg("merge")
        .arg(&full)
        .args(&parts)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(is_char_device(&full) && !partial(&full).exists());
    let bests: Vec<PathBuf> = (0..2)
        .map(|k| dir.path().join(format!("part{k}.best.csv")))
        .collect();
    let out = graspopt()
        .arg("merge-best")
        .args(&bests)
        .arg("-o")
        .arg(&full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(is_char_device(&full) && !partial(&full).exists());
}

#[test]
fn a_null_device_takes_the_rows_and_stays_a_device() {
    let (dir, toml) = setup();
    let null = device(dir.path(), "null");
    graspopt()
        .args(["merge-best"])
        .arg(dir.path().join("none.best.csv"))
        .arg("-o")
        .arg(&null)
        .assert()
        .code(1);
    let out = graspopt()
        .args(["draw", toml.to_str().unwrap(), "-o"])
        .arg(&null)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    assert!(is_char_device(&null) && !partial(&null).exists());
    // A resumed run needs a partial, which a device does not have.
    let out = graspopt()
        .args(["sweep", toml.to_str().unwrap(), "--quiet", "--resume", "-o"])
        .arg(&null)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("not a regular file"), "{stderr}");
}

/// Sweeps the scenario `toml` into a FIFO `name` made in `dir`, and returns what a reader of
/// the FIFO received and the bytes of the same sweep into the regular file `plain` there; the
/// FIFO must still be one, with no partial beside it.
fn sweep_through_fifo(dir: &Path, toml: &Path, name: &str, plain: &str) -> (Vec<u8>, Vec<u8>) {
    let fifo = dir.join(name);
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    // The reader: everything that comes through the FIFO.
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let out = graspopt()
        .args(["sweep", toml.to_str().unwrap(), "--quiet", "-o"])
        .arg(&fifo)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let received = reader.join().unwrap();
    let plain = dir.join(plain);
    graspopt()
        .args(["sweep", toml.to_str().unwrap(), "--quiet", "-o"])
        .arg(&plain)
        .assert()
        .success();
    let meta = std::fs::symlink_metadata(&fifo).unwrap();
    assert!(meta.file_type().is_fifo(), "the FIFO was replaced");
    assert!(!partial(&fifo).exists());
    (received, std::fs::read(&plain).unwrap())
}

#[test]
fn a_fifo_receives_the_csv_directly() {
    let (dir, toml) = setup();
    // The same bytes as a sweep into a regular file.
    let (received, plain) = sweep_through_fifo(dir.path(), &toml, "rows", "plain.csv");
    assert_eq!(received, plain);
    // The best list beside it is a regular file, written as always.
    assert_eq!(
        std::fs::read(dir.path().join("rows.best.csv")).unwrap(),
        std::fs::read(dir.path().join("plain.best.csv")).unwrap()
    );
}

#[test]
fn a_fifo_receives_the_parquet_table_directly() {
    let (dir, toml) = setup();
    // The writer only appends, so a stream takes the file as a regular file does.
    let (received, plain) = sweep_through_fifo(dir.path(), &toml, "rows.parquet", "plain.parquet");
    assert_eq!(received, plain);
}

#[test]
fn an_output_on_standard_output_is_the_whole_stream_and_the_summary_goes_to_stderr() {
    // Without `[select]`: a best list would go beside the table, as `/dev/stdout.best.csv`.
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, SWEPT.replace("[select]\ntop = 2\n", "")).unwrap();
    for (name, format) in [("plain.csv", "csv"), ("plain.parquet", "parquet")] {
        let out = graspopt()
            .args([
                "sweep",
                toml.to_str().unwrap(),
                "--quiet",
                "--format",
                format,
            ])
            .args(["-o", "/dev/stdout"])
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        let plain = dir.path().join(name);
        graspopt()
            .args(["sweep", toml.to_str().unwrap(), "--quiet", "-o"])
            .arg(&plain)
            .assert()
            .success();
        assert_eq!(out.stdout, std::fs::read(&plain).unwrap(), "{format}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("sweep paths: 5 points") && stderr.contains("/dev/stdout"),
            "{format}: {stderr}"
        );
    }
    // A table written elsewhere leaves the summary on stdout.
    let out = graspopt()
        .args(["sweep", toml.to_str().unwrap(), "--quiet", "-o"])
        .arg(dir.path().join("t.parquet"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("sweep paths: 5 points"));
    // `merge` and `draw` do the same.
    // (A merge's format is its output's extension: CSV to `/dev/stdout`.)
    let mut parts = Vec::new();
    for k in 0..2 {
        let part = dir.path().join(format!("p{k}.csv"));
        graspopt()
            .args(["sweep", toml.to_str().unwrap(), "--quiet", "--shard"])
            .arg(format!("{k}/2"))
            .arg("-o")
            .arg(&part)
            .assert()
            .success();
        parts.push(part);
    }
    let merged = dir.path().join("merged.csv");
    for output in [merged.as_path(), Path::new("/dev/stdout")] {
        let out = graspopt()
            .arg("merge")
            .arg(output)
            .args(&parts)
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        if output == merged {
            assert!(String::from_utf8_lossy(&out.stdout).contains("merge: 5 rows"));
        } else {
            assert_eq!(out.stdout, std::fs::read(&merged).unwrap());
            assert!(String::from_utf8_lossy(&out.stderr).contains("merge: 5 rows"));
        }
    }
    let svg = dir.path().join("plain.svg");
    graspopt()
        .args(["draw", toml.to_str().unwrap(), "-o"])
        .arg(&svg)
        .assert()
        .success();
    let out = graspopt()
        .args(["draw", toml.to_str().unwrap(), "-o", "/dev/stdout"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    assert_eq!(out.stdout, std::fs::read(&svg).unwrap());
    assert!(String::from_utf8_lossy(&out.stderr).contains("draw paths"));
}

#[test]
fn a_symbolic_link_is_written_through_not_replaced() {
    let (dir, toml) = setup();
    let target = dir.path().join("target.svg");
    std::fs::write(&target, "old").unwrap();
    let link = dir.path().join("link.svg");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    graspopt()
        .args(["draw", toml.to_str().unwrap(), "-o"])
        .arg(&link)
        .assert()
        .success();
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let svg = std::fs::read_to_string(&target).unwrap();
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{svg}");
    // A regular file is still replaced through its partial (none is left behind).
    let plain = dir.path().join("plain.svg");
    std::fs::write(&plain, "old").unwrap();
    graspopt()
        .args(["draw", toml.to_str().unwrap(), "-o"])
        .arg(&plain)
        .assert()
        .success();
    assert_ne!(std::fs::read_to_string(&plain).unwrap(), "old");
    assert!(!partial(&plain).exists());
}

#[test]
fn no_output_is_written_over_the_scenario_file() {
    // `sweep F.toml -o F.toml` replaced the scenario with its table and said nothing.
    let (dir, toml) = setup();
    let t = toml.to_str().unwrap();
    // The table, its best list (`s.best.csv` beside `s.csv` when the scenario is named so),
    // and the picture.
    let best_named = dir.path().join("s.best.csv");
    std::fs::write(&best_named, SWEPT).unwrap();
    let table = dir.path().join("s.csv");
    for (args, what, file) in [
        (vec!["sweep", t, "--quiet", "-o", t], "output", &toml),
        (
            vec!["sweep", best_named.to_str().unwrap(), "--quiet", "-o"],
            "best list",
            &best_named,
        ),
        (vec!["draw", t, "-o", t], "picture", &toml),
    ] {
        let mut args = args;
        if args.last() == Some(&"-o") {
            args.push(table.to_str().unwrap());
        }
        let o = graspopt().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(&format!("the {what}")) && stderr.contains("is the scenario file"),
            "{stderr}"
        );
        assert_eq!(std::fs::read_to_string(file).unwrap(), SWEPT, "{args:?}");
    }
}

#[test]
fn a_partial_another_run_is_writing_is_left_to_it() {
    // Two runs on one output shared its partial: the second emptied what the first was
    // writing, and the run that exited 0 left rows of both and a run of NUL bytes. A run now
    // holds the partial's lock while it writes; here the test holds it.
    let (dir, toml) = setup();
    for ext in ["csv", "parquet"] {
        let out = dir.path().join(format!("busy.{ext}"));
        let held = std::fs::File::create(partial(&out)).unwrap();
        std::fs::write(partial(&out), b"another run's rows\n").unwrap();
        held.lock().unwrap();
        for extra in [&[][..], &["--resume"][..]] {
            let o = graspopt()
                .arg("sweep")
                .arg(&toml)
                .arg("-o")
                .arg(&out)
                .arg("--quiet")
                .args(extra)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{ext} {extra:?}: {stderr}");
            assert!(
                stderr.contains("is being written by another graspopt run"),
                "{stderr}"
            );
            assert_eq!(
                std::fs::read(partial(&out)).unwrap(),
                b"another run's rows\n"
            );
            assert!(!out.exists());
        }
        // Once that run is gone the partial is this one's.
        drop(held);
        graspopt()
            .arg("sweep")
            .arg(&toml)
            .arg("-o")
            .arg(&out)
            .arg("--quiet")
            .assert()
            .success();
        assert!(out.exists() && !partial(&out).exists());
    }
}
