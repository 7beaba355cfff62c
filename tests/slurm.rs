//! The Slurm recipe on a real Slurm: `scripts/slurm/sweep.sh` with 4 shards on a one-node
//! cluster that this test starts in a temporary folder, compared byte for byte with a
//! one-machine run.
//!
//! The cluster: munged with its own key and socket, slurmctld and slurmd on unused ports,
//! `ProctrackType=proctrack/linuxproc` and `TaskPlugin=task/none` (no cgroups needed), state,
//! spool and logs in the temporary folder. Every daemon started is stopped by its pid file
//! when the test ends, also when it fails (a drop guard).
//!
//! The test needs Debian's `slurm-wlm` and `munge` (`.ci/run` installs them). Where they are
//! missing it fails and says so; a developer without them may set `GRASPOPT_SKIP_SLURM=1`
//! to turn that into a loud skip (CI does not set it).

mod common;

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const SCENARIO: &str = "scenarios/paper_fig22_23_joint_angle.toml";

/// A program on PATH or in the sbin folders (where Debian puts the daemons).
fn tool(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/usr/local/sbin", "/sbin"].map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// Stops the daemons by their pid files when dropped.
struct Daemons {
    pid_files: Vec<(&'static str, PathBuf)>,
    logs: PathBuf,
}

impl Daemons {
    fn alive(pid: &str) -> bool {
        Path::new("/proc").join(pid).exists()
    }
}

impl Drop for Daemons {
    fn drop(&mut self) {
        // The last started first: slurmd, slurmctld, then munged.
        for (name, file) in self.pid_files.iter().rev() {
            let Ok(pid) = std::fs::read_to_string(file) else {
                continue;
            };
            let pid = pid.trim().to_owned();
            if pid.is_empty() || !Self::alive(&pid) {
                continue;
            }
            let _ = Command::new("kill").args(["-TERM", &pid]).status();
            let until = Instant::now() + Duration::from_secs(10);
            while Self::alive(&pid) && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(50));
            }
            if Self::alive(&pid) {
                eprintln!("{name} (pid {pid}) ignored SIGTERM: SIGKILL");
                let _ = Command::new("kill").args(["-KILL", &pid]).status();
            }
        }
        if std::thread::panicking() {
            for log in ["slurmctld.log", "slurmd.log", "munged.log"] {
                let text = std::fs::read_to_string(self.logs.join(log)).unwrap_or_default();
                let tail: Vec<&str> = text.lines().rev().take(15).collect();
                eprintln!("--- last lines of {log} ---");
                for l in tail.iter().rev() {
                    eprintln!("{l}");
                }
            }
        }
    }
}

fn run(cmd: &mut Command, what: &str) -> Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: could not start: {e}"));
    assert!(
        out.status.success(),
        "{what} failed ({}):\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Two distinct unused TCP ports on the loopback.
fn free_ports() -> (u16, u16) {
    let a = TcpListener::bind("127.0.0.1:0").expect("bind");
    let b = TcpListener::bind("127.0.0.1:0").expect("bind");
    let ports = (
        a.local_addr().expect("addr").port(),
        b.local_addr().expect("addr").port(),
    );
    drop((a, b));
    ports
}

#[test]
fn the_slurm_recipe_equals_a_one_machine_run() {
    let names = [
        "munged",
        "mungekey",
        "slurmctld",
        "slurmd",
        "sbatch",
        "sinfo",
    ];
    let missing: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| tool(n).is_none())
        .collect();
    if !missing.is_empty() {
        let why = format!(
            "the Slurm test needs Debian's slurm-wlm and munge, but {} not found \
             (.ci/run installs them: apt-get install -y --no-install-recommends slurm-wlm munge)",
            missing.join(", ")
        );
        if std::env::var_os("GRASPOPT_SKIP_SLURM").is_some_and(|v| v == "1") {
            eprintln!("\n*** SKIPPED (GRASPOPT_SKIP_SLURM=1): {why} ***\n");
            return;
        }
        panic!("{why}; set GRASPOPT_SKIP_SLURM=1 to skip it on a developer machine");
    }
    let exe = |n: &str| tool(n).expect("checked above");
    let user = String::from_utf8(run(Command::new("id").arg("-un"), "id -un").stdout)
        .expect("utf-8")
        .trim()
        .to_owned();
    let host = String::from_utf8(run(Command::new("hostname").arg("-s"), "hostname -s").stdout)
        .expect("utf-8")
        .trim()
        .to_owned();

    let tmp = tempfile::tempdir().expect("temp dir");
    let d = tmp.path();
    for sub in ["state", "spool", "log", "work"] {
        std::fs::create_dir_all(d.join(sub)).expect("mkdir");
    }
    let logs = d.join("log");
    let mut daemons = Daemons {
        pid_files: Vec::new(),
        logs: logs.clone(),
    };

    // munged with its own key and socket.
    let key = d.join("munge.key");
    let socket = d.join("munge.sock");
    run(
        Command::new(exe("mungekey"))
            .arg("--create")
            .arg(format!("--keyfile={}", key.display())),
        "mungekey --create",
    );
    daemons.pid_files.push(("munged", d.join("munged.pid")));
    run(
        Command::new(exe("munged"))
            .arg(format!("--socket={}", socket.display()))
            .arg(format!("--key-file={}", key.display()))
            .arg(format!("--pid-file={}", d.join("munged.pid").display()))
            .arg(format!("--log-file={}", logs.join("munged.log").display()))
            .arg(format!("--seed-file={}", d.join("munge.seed").display()))
            .arg("--force"),
        "munged",
    );

    // slurmctld and slurmd on unused ports.
    let (ctld_port, slurmd_port) = free_ports();
    let conf = d.join("slurm.conf");
    let p = |s: &str| d.join(s).display().to_string();
    std::fs::write(
        &conf,
        format!(
            "ClusterName=graspopt-test
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser={user}
SlurmdUser={user}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={socket}
StateSaveLocation={state}
SlurmdSpoolDir={spool}
SlurmctldPidFile={ctld_pid}
SlurmdPidFile={slurmd_pid}
SlurmctldLogFile={ctld_log}
SlurmdLogFile={slurmd_log}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
ReturnToService=2
NodeName=graspnode NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
",
            socket = socket.display(),
            state = p("state"),
            spool = p("spool"),
            ctld_pid = p("slurmctld.pid"),
            slurmd_pid = p("slurmd.pid"),
            ctld_log = logs.join("slurmctld.log").display(),
            slurmd_log = logs.join("slurmd.log").display(),
        ),
    )
    .expect("write slurm.conf");
    daemons
        .pid_files
        .push(("slurmctld", d.join("slurmctld.pid")));
    run(
        Command::new(exe("slurmctld"))
            .arg("-i")
            .env("SLURM_CONF", &conf),
        "slurmctld",
    );
    daemons.pid_files.push(("slurmd", d.join("slurmd.pid")));
    run(
        Command::new(exe("slurmd"))
            .args(["-N", "graspnode"])
            .env("SLURM_CONF", &conf),
        "slurmd",
    );
    let until = Instant::now() + Duration::from_secs(60);
    loop {
        let out = Command::new(exe("sinfo"))
            .args(["-h", "-o", "%T"])
            .env("SLURM_CONF", &conf)
            .output()
            .expect("sinfo");
        let state = String::from_utf8_lossy(&out.stdout).trim().to_owned();
        if state == "idle" {
            break;
        }
        assert!(
            Instant::now() < until,
            "the node did not come up within 60 s (sinfo: `{state}`, {})",
            String::from_utf8_lossy(&out.stderr)
        );
        std::thread::sleep(Duration::from_millis(250));
    }

    // The one-machine run, and shard 1 as a task that was killed half-way: its requeued task
    // must continue from the partial.
    let bin = env!("CARGO_BIN_EXE_graspopt");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = root.join(SCENARIO);
    let work = d.join("work");
    run(
        Command::new(bin)
            .arg("sweep")
            .arg(&scenario)
            .args(["--quiet", "-o"])
            .arg(work.join("one.csv")),
        "one-machine sweep",
    );
    let parts = work.join("grid.parts");
    std::fs::create_dir_all(&parts).expect("mkdir");
    run(
        Command::new(bin)
            .arg("sweep")
            .arg(&scenario)
            .args(["--quiet", "--shard", "1/4", "-o"])
            .arg(work.join("shard1.csv")),
        "shard 1/4",
    );
    let shard1 = std::fs::read(work.join("shard1.csv")).expect("shard 1");
    std::fs::write(
        parts.join("part.00001.csv.partial"),
        &shard1[..shard1.len() / 2],
    )
    .expect("write the killed task's partial");

    // The recipe, from another current folder, through $GRASPOPT.
    let started = Instant::now();
    let out = run(
        Command::new(root.join("scripts/slurm/sweep.sh"))
            .arg(&scenario)
            .arg("4")
            .arg("grid.csv")
            .args(["--time=5", "--requeue"])
            .current_dir(&work)
            .env("SLURM_CONF", &conf)
            .env("GRASPOPT", bin),
        "scripts/slurm/sweep.sh",
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!(
        "{stdout}(the recipe took {:.1} s)",
        started.elapsed().as_secs_f64()
    );
    assert!(stdout.contains("merge: 722 rows from 4 parts"), "{stdout}");

    let one = std::fs::read(work.join("one.csv")).expect("one-machine CSV");
    let merged = std::fs::read(work.join("grid.csv")).expect("merged CSV");
    assert!(
        merged == one,
        "the merged CSV differs from the one-machine run"
    );
    let one_best = std::fs::read(work.join("one.best.csv")).expect("best list");
    let merged_best = std::fs::read(work.join("grid.best.csv")).expect("merged best list");
    assert!(merged_best == one_best, "the merged best list differs");
    // Every shard ran as an array task of Slurm, and task 1 continued its partial.
    let logs: Vec<String> = std::fs::read_dir(&parts)
        .expect("parts")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("slurm-") && n.ends_with(".out") && n.contains('_'))
        .collect();
    assert_eq!(logs.len(), 4, "one log per array task: {logs:?}");
    let task1 = logs
        .iter()
        .find(|n| n.ends_with("_1.out"))
        .expect("task 1's log");
    let task1 = std::fs::read_to_string(parts.join(task1)).expect("log");
    assert!(
        task1.contains("resumed:") && task1.contains("rows kept"),
        "task 1 should have resumed its partial:\n{task1}"
    );

    // The same with OUT.parquet: Parquet shards, merged by copying their row groups.
    run(
        Command::new(bin)
            .arg("sweep")
            .arg(&scenario)
            .args(["--quiet", "-o"])
            .arg(work.join("one.parquet")),
        "one-machine Parquet sweep",
    );
    let out = run(
        Command::new(root.join("scripts/slurm/sweep.sh"))
            .arg(&scenario)
            .arg("3")
            .arg("grid.parquet")
            .args(["--time=5", "--requeue"])
            .current_dir(&work)
            .env("SLURM_CONF", &conf)
            .env("GRASPOPT", bin),
        "scripts/slurm/sweep.sh with OUT.parquet",
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("merge: 722 rows from 3 parts"), "{stdout}");
    assert!(
        common::parquet_text(&work.join("grid.parquet"))
            == common::parquet_text(&work.join("one.parquet")),
        "the merged Parquet table differs from the one-machine run"
    );
    let merged_best = std::fs::read(work.join("grid.best.csv")).expect("merged best list");
    assert!(
        merged_best == one_best,
        "the merged best list (Parquet run) differs"
    );

    // A task that fails for good: the merge is cancelled and the recipe exits non-zero.
    let wrapper = work.join("failing-graspopt");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/sh\ncase \"$*\" in *\"--shard 2/4\"*) echo 'task 2 fails' >&2; exit 3;; esac\nexec '{bin}' \"$@\"\n"
        ),
    )
    .expect("write the wrapper");
    run(Command::new("chmod").arg("+x").arg(&wrapper), "chmod");
    let failed = Command::new(root.join("scripts/slurm/sweep.sh"))
        .arg(&scenario)
        .arg("4")
        .arg("failed.csv")
        .arg("--time=5")
        .current_dir(&work)
        .env("SLURM_CONF", &conf)
        .env("GRASPOPT", &wrapper)
        .output()
        .expect("run the recipe");
    assert!(
        !failed.status.success(),
        "the recipe must fail when a task fails:\n{}",
        String::from_utf8_lossy(&failed.stdout)
    );
    assert!(
        !work.join("failed.csv").exists(),
        "no merged CSV after a failed task"
    );
    drop(daemons);
}

/// The recipe's message for a `GRASPOPT` that is not on `PATH` names it (it printed `''`).
/// Needs no Slurm: a stand-in `sbatch` is enough to get past that check.
#[test]
fn a_graspopt_not_on_path_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let sbatch = dir.path().join("sbatch");
    std::fs::write(&sbatch, "#!/bin/sh\nexit 0\n").unwrap();
    std::fs::set_permissions(&sbatch, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let path = format!("{}:/usr/bin:/bin", dir.path().display());
    let out = Command::new("bash")
        .arg("scripts/slurm/sweep.sh")
        .args(["scenarios/paper_ex1_rolling.toml", "2"])
        .arg(dir.path().join("out.csv"))
        .env("PATH", path)
        .env("GRASPOPT", "no_such_graspopt_binary")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("'no_such_graspopt_binary' is not on PATH"),
        "{err}"
    );
}
