//! `--slurm DIR` on a real Slurm: a one-node cluster on this machine (munged, slurmctld, slurmd
//! from Debian's `munge` and `slurm-wlm`, installed by `.ci/run`), started and stopped by this
//! test, by pid, also when it fails. Through `submit.sh`:
//!
//! 1. the tiny experiment (4 runs in 2 tasks, then the merge job);
//! 2. a reduced quick experiment (N = 60, 1 run per preparation, 2 periods: 2 runs in 2 tasks),
//!    whose task 1 is cancelled mid-run (`scancel <array>_1`): Slurm then removes the waiting
//!    merge job (`--kill-on-invalid-dep`), and `submit.sh 1` resubmits the task and a merge job;
//!
//! each merged `summary.md` and `curves/` must be byte-identical to the single-machine run of
//! the same command. Skipped, with the reason printed, only where the cluster cannot be set up
//! at all: not root (the daemons run as root here) or Slurm/MUNGE not installed.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const TOOLS: [&str; 9] = [
    "munged",
    "mungekey",
    "slurmctld",
    "slurmd",
    "sbatch",
    "squeue",
    "scontrol",
    "scancel",
    "sinfo",
];

fn kneader() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kneader"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn ok(o: Output, what: &str) -> Output {
    assert!(
        o.status.success(),
        "{what}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn find(tool: &str) -> Option<PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .chain(["/usr/sbin", "/sbin"])
        .map(|d| Path::new(d).join(tool))
        .find(|p| p.is_file())
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The daemons of a one-node cluster; dropping it cancels the cluster's jobs and stops the
/// daemons by pid (SIGTERM, then SIGKILL after 10 s), slurmd first.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let _ = std::fs::remove_dir_all(dir);
        for d in ["munge", "state", "spool", "log"] {
            std::fs::create_dir_all(dir.join(d)).unwrap();
        }
        let tool = |t: &str| find(t).unwrap();
        let mut c = Cluster {
            dir: dir.to_path_buf(),
            conf: dir.join("slurm.conf"),
            daemons: Vec::new(),
        };
        // MUNGE: a fresh key; munged refuses a key or socket folder others can write to.
        let key = dir.join("munge/munge.key");
        ok(
            Command::new(tool("mungekey"))
                .args(["--create", "--keyfile"])
                .arg(&key)
                .output()
                .unwrap(),
            "mungekey",
        );
        let socket = dir.join("munge/munge.socket");
        let m = |name: &str| dir.join("munge").join(name);
        c.spawn(
            "munged",
            Command::new(tool("munged"))
                .args(["--foreground", "--force"])
                .arg(format!("--key-file={}", key.display()))
                .arg(format!("--socket={}", socket.display()))
                .arg(format!("--pid-file={}", m("munged.pid").display()))
                .arg(format!("--log-file={}", m("munged.log").display()))
                .arg(format!("--seed-file={}", m("munged.seed").display())),
        );
        c.wait_for("the MUNGE socket", || socket.exists());

        let host = String::from_utf8(Command::new("hostname").arg("-s").output().unwrap().stdout)
            .unwrap()
            .trim()
            .to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mem_mb = std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("MemTotal:"))?
                    .split_whitespace()
                    .nth(1)?
                    .parse::<u64>()
                    .ok()
            })
            .map_or(1000, |kb| kb / 1024 / 2);
        let p = |name: &str| dir.join(name).display().to_string();
        let conf = format!(
            "ClusterName=kneadertest\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={}\nSlurmdPort={}\n\
             SlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={}\n\
             StateSaveLocation={}\nSlurmdSpoolDir={}\n\
             SlurmctldPidFile={}\nSlurmdPidFile={}\n\
             SlurmctldLogFile={}\nSlurmdLogFile={}\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\nMpiDefault=none\nSwitchType=switch/none\nMailProg=/bin/true\n\
             SchedulerType=sched/backfill\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n\
             ReturnToService=2\nKillWait=5\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={mem_mb} State=UNKNOWN\n\
             PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            free_port(),
            free_port(),
            socket.display(),
            p("state"),
            p("spool"),
            p("slurmctld.pid"),
            p("slurmd.pid"),
            p("log/slurmctld.log"),
            p("log/slurmd.log"),
        );
        std::fs::write(&c.conf, conf).unwrap();
        let conf_path = c.conf.clone();
        c.spawn(
            "slurmctld",
            Command::new(tool("slurmctld"))
                .arg("-D")
                .arg("-f")
                .arg(&conf_path),
        );
        c.spawn(
            "slurmd",
            Command::new(tool("slurmd"))
                .arg("-D")
                .arg("-f")
                .arg(&conf_path)
                .args(["-N", &host]),
        );
        c.wait_for("the node to be idle", || {
            c.cmd("sinfo")
                .args(["-h", "-o", "%T"])
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        });
        c
    }

    fn spawn(&mut self, name: &'static str, cmd: &mut Command) {
        let log = std::fs::File::create(self.dir.join(format!("log/{name}.out"))).unwrap();
        let child = cmd
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        self.daemons.push((name, child));
    }

    /// A Slurm client command of this cluster.
    fn cmd(&self, tool: &str) -> Command {
        let mut c = Command::new(find(tool).unwrap());
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Wait (at most 120 s) until `f` holds; on time-out, fail with the daemons' logs.
    fn wait_for(&self, what: &str, mut f: impl FnMut() -> bool) {
        let t0 = Instant::now();
        while !f() {
            if t0.elapsed() > Duration::from_secs(120) {
                panic!("timed out waiting for {what}\n{}", self.logs());
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    fn logs(&self) -> String {
        let mut s = String::new();
        for f in ["log/slurmctld.log", "log/slurmd.log", "munge/munged.log"] {
            let text = std::fs::read_to_string(self.dir.join(f)).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            s += &format!("--- {f} (last lines)\n");
            for l in tail.into_iter().rev() {
                s += l;
                s.push('\n');
            }
        }
        s
    }

    /// `JobState` of a job (`12`, `12_1`), while Slurm remembers it.
    fn state(&self, job: &str) -> String {
        let o = self
            .cmd("scontrol")
            .args(["-o", "show", "job", job])
            .output()
            .unwrap();
        let s = String::from_utf8_lossy(&o.stdout);
        s.split_whitespace()
            .find_map(|w| w.strip_prefix("JobState="))
            .unwrap_or("")
            .to_string()
    }

    /// Job ids in the queue (pending or running).
    fn queued(&self) -> Vec<String> {
        let o = self
            .cmd("squeue")
            .args(["-h", "-o", "%i"])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout)
            .split_whitespace()
            .map(String::from)
            .collect()
    }

    /// Run a job set's `submit.sh` (with `args`); returns (array id, merge id).
    fn submit(&self, jobs: &Path, args: &[&str]) -> (String, String) {
        let o = ok(
            self.cmd("bash")
                .arg(jobs.join("submit.sh"))
                .args(args)
                .output()
                .unwrap(),
            "submit.sh",
        );
        assert!(String::from_utf8_lossy(&o.stdout).contains("then merge job"));
        let ids = std::fs::read_to_string(jobs.join("submitted")).unwrap();
        let last: Vec<&str> = ids.lines().last().unwrap().split(' ').collect();
        (last[0].to_string(), last[1].to_string())
    }

    /// Wait until the queue is empty; the merge job must have completed.
    fn finish(&self, merge: &str, jobs: &Path) {
        self.wait_for("the jobs to finish", || self.queued().is_empty());
        let state = self.state(merge);
        if state != "COMPLETED" {
            let mut logs = String::new();
            for e in std::fs::read_dir(jobs.join("logs")).unwrap() {
                let p = e.unwrap().path();
                logs += &format!(
                    "--- {}\n{}",
                    p.display(),
                    std::fs::read_to_string(&p).unwrap_or_default()
                );
            }
            panic!("merge job {merge}: {state}\n{logs}\n{}", self.logs());
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Our private cluster holds only this test's jobs.
        let ids = self.queued();
        if !ids.is_empty() {
            let _ = self.cmd("scancel").args(&ids).status();
        }
        for (name, child) in self.daemons.iter_mut().rev() {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
            let t0 = Instant::now();
            while child.try_wait().ok().flatten().is_none() {
                if t0.elapsed() > Duration::from_secs(10) {
                    eprintln!("{name} did not stop on SIGTERM: killed");
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        if std::thread::panicking() {
            eprintln!("cluster files kept in {}", self.dir.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

fn same_result(a: &Path, b: &Path) {
    assert_eq!(
        std::fs::read(a.join("summary.md")).unwrap(),
        std::fs::read(b.join("summary.md")).unwrap(),
        "summary.md of {} and {}",
        a.display(),
        b.display()
    );
    let mut names: Vec<_> = std::fs::read_dir(b.join("curves"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    let mut got: Vec<_> = std::fs::read_dir(a.join("curves"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    got.sort();
    assert_eq!(got, names);
    assert!(!names.is_empty());
    for n in names {
        assert_eq!(
            std::fs::read(a.join("curves").join(&n)).unwrap(),
            std::fs::read(b.join("curves").join(&n)).unwrap(),
            "curves/{n:?}"
        );
    }
}

/// The skip reason, if the cluster cannot be set up here.
fn cannot_run() -> Option<String> {
    let uid = Command::new("id").arg("-u").output().ok()?;
    if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
        return Some("not root: the test runs the Slurm daemons as root".into());
    }
    let missing: Vec<&str> = TOOLS.into_iter().filter(|t| find(t).is_none()).collect();
    (!missing.is_empty()).then(|| {
        format!(
            "{} not installed (`.ci/run` installs the Debian packages slurm-wlm and munge)",
            missing.join(", ")
        )
    })
}

#[test]
fn job_sets_on_a_one_node_slurm_equal_the_single_machine_runs() {
    if let Some(why) = cannot_run() {
        eprintln!("skipped: {why}");
        return;
    }
    let root = std::env::temp_dir().join(format!("kneader-slurm-cluster-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let t0 = Instant::now();
    let phase = |what: &str| {
        eprintln!(
            "slurm_cluster: {:5.1} s  {what}",
            t0.elapsed().as_secs_f64()
        )
    };
    let tiny = ["experiment", "--preset", "tiny", "--quiet"];
    let quick = [
        "experiment",
        "--preset",
        "quick",
        "--nu",
        "0.42",
        "--n",
        "60",
        "--repetitions",
        "1",
        "--periods",
        "2",
        "--quiet",
    ];
    // The single-machine runs, first (the tasks must not compete with them for the cores).
    for (name, args) in [("tiny", &tiny[..]), ("quick", &quick[..])] {
        ok(
            kneader()
                .args(args)
                .arg("--out")
                .arg(root.join(format!("{name}-single")))
                .output()
                .unwrap(),
            name,
        );
    }
    let job_set = |name: &str, args: &[&str], per_task: &str| -> PathBuf {
        let jobs = root.join(format!("{name}-jobs"));
        ok(
            kneader()
                .args(args)
                .arg("--out")
                .arg(root.join(format!("{name}-merged")))
                .arg("--slurm")
                .arg(&jobs)
                .args(["--runs-per-task", per_task, "--mem", "200M"])
                .output()
                .unwrap(),
            name,
        );
        jobs
    };
    let tiny_jobs = job_set("tiny", &tiny, "3");
    let quick_jobs = job_set("quick", &quick, "1");

    phase("single-machine runs and job sets written");
    let cluster = Cluster::start(&root.join("cluster"));
    phase("cluster up");

    // 1. The tiny experiment: 2 tasks, then the merge.
    let (_, merge) = cluster.submit(&tiny_jobs, &[]);
    cluster.finish(&merge, &tiny_jobs);
    same_result(&root.join("tiny-merged"), &root.join("tiny-single"));
    phase("tiny merged, identical");

    // 2. The reduced quick experiment, task 1 (the DLA run) cancelled while it computes.
    let (array, merge) = cluster.submit(&quick_jobs, &[]);
    let task1 = format!("{array}_1");
    cluster.wait_for("task 1 to run", || cluster.state(&task1) == "RUNNING");
    std::thread::sleep(Duration::from_secs(1));
    let done = quick_jobs.join("tasks/task-001/runs/dla-nu0.42-r000/run.toml");
    assert!(
        !done.exists(),
        "task 1 finished before it could be cancelled"
    );
    ok(
        cluster.cmd("scancel").arg(&task1).output().unwrap(),
        "scancel",
    );
    phase("task 1 cancelled");
    cluster.wait_for(
        "the cancelled task and its merge job to leave the queue",
        || cluster.queued().is_empty(),
    );
    assert_eq!(cluster.state(&task1), "CANCELLED");
    assert!(!done.exists(), "the cancelled run was finished");
    // The merge job could never start: Slurm removed it (--kill-on-invalid-dep).
    assert_eq!(cluster.state(&merge), "CANCELLED");
    assert!(!root.join("quick-merged/summary.md").exists());
    phase("queue empty, merge job removed by Slurm");
    // Resubmitting the cancelled task computes its run again; then the merge.
    let (_, merge) = cluster.submit(&quick_jobs, &["1"]);
    cluster.finish(&merge, &quick_jobs);
    same_result(&root.join("quick-merged"), &root.join("quick-single"));
    phase("quick resubmitted and merged, identical");
    drop(cluster);
    phase("daemons stopped");
    let _ = std::fs::remove_dir_all(&root);
}
