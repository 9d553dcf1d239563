//! # Beyond one machine: a command as a Slurm job array and a merge job
//!
//! The runs of an experiment, of the limit study (every variant's runs, one global list) and of
//! the hard-case suite (every case with every solver) are independent, and each command can
//! compute a subset of its list (`--runs a..b`) into a folder of its own that `kneader
//! aggregate` merges. With `--slurm DIR` a command writes, instead of computing, a **job set**
//! that does exactly that on a Slurm cluster:
//!
//! - `job.sh`, an array job of K tasks: task k runs the same command with `--runs` set to its
//!   share of the list ([`Plan`]: `--runs-per-task N` consecutive runs, the last task fewer) and
//!   `--out DIR/tasks/task-kkk`; `#SBATCH` lines give the time limit (estimated, [`estimate`]),
//!   CPUs (= the command's worker threads), memory, the log paths and any `--slurm-opt`;
//! - `merge.sh`, one job that runs `kneader aggregate` on the K task folders into the final
//!   `--out` (merge, then the report: `summary.md`, curves and figures; `limit.md`;
//!   `hardcases.md`). It is submitted with `--dependency=afterok:<array id>` and
//!   `--kill-on-invalid-dep=yes`: it starts when every task succeeded, and Slurm removes it
//!   when a task fails, times out or is cancelled;
//! - `submit.sh [TASKS]`, which submits the array and then the merge job depending on it, and
//!   appends both job ids to `DIR/submitted`. With a list of task indices (`./submit.sh 3,7-9`)
//!   it resubmits only those tasks and a new merge job: finished runs are skipped (the
//!   commands resume), so a task killed mid-run continues where it stopped and the final result
//!   is the same bits as an uninterrupted run;
//! - `README`, one line saying this.
//!
//! Every path in the scripts is absolute (the jobs may start in another directory), and the
//! task command spells out every setting of the configuration, so the tasks compute the
//! configuration the job set was written for even if the defaults of the program change.

pub mod estimate;
pub mod plan;
pub mod render;

pub use plan::{Minutes, Plan, check_mem};

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a job set cannot be written.
#[derive(Debug, Error)]
pub enum SlurmError {
    /// A scheduler option that cannot be honoured.
    #[error("{0}")]
    Option(String),
    /// The folder cannot be used or written.
    #[error("--slurm {path}: {what}")]
    Folder {
        /// The folder.
        path: String,
        /// What is wrong.
        what: String,
    },
}

/// Scheduler resources of the array's tasks (the merge job: one CPU, the same memory and
/// extra options, [`estimate::MERGE_MIN`] minutes).
#[derive(Clone, Debug, PartialEq)]
pub struct Resources {
    /// Time limit of one task.
    pub time: Minutes,
    /// CPUs per task: the worker threads of the command.
    pub cpus: usize,
    /// Memory per task, sbatch `--mem` syntax.
    pub mem: String,
    /// Extra `#SBATCH` options for both jobs (partition, account, ...), checked by
    /// [`check_extra`].
    pub extra: Vec<String>,
    /// Folder of the log files (absolute).
    pub logs: PathBuf,
}

impl Resources {
    /// Check what sbatch will read: the memory, the extra options, and a log folder that an
    /// `#SBATCH --output=` line can name (no white space, no `%`, which starts a Slurm
    /// file-name pattern).
    pub fn check(&self) -> Result<(), SlurmError> {
        check_mem(&self.mem)?;
        check_extra(&self.extra)?;
        let logs = self.logs.to_string_lossy();
        if logs.contains(|c: char| c.is_whitespace() || c == '%' || c == '"' || c == '\'') {
            return Err(SlurmError::Option(format!(
                "log folder '{logs}': an #SBATCH --output line cannot name a path with white space, quotes or %; give --slurm-logs"
            )));
        }
        if self.cpus == 0 {
            return Err(SlurmError::Option(
                "--threads 0: a task needs at least 1 CPU".into(),
            ));
        }
        Ok(())
    }
}

/// Default memory per task. A run at N = 100 peaks at 14–17 MB resident; the figure leaves
/// room for N = 1000 and for the merge job's figures.
pub const DEFAULT_MEM: &str = "1G";

/// A job set: what the tasks run and with which resources.
#[derive(Clone, Debug, PartialEq)]
pub struct JobSet {
    /// Job name (`#SBATCH --job-name`; the merge job adds `-merge`).
    pub name: String,
    /// What the job set computes, for the scripts' comments and the README (the command
    /// without `--runs` and `--out`).
    pub what: String,
    /// The job set's folder (absolute).
    pub dir: PathBuf,
    /// The final output folder (absolute).
    pub out: PathBuf,
    /// The program (absolute path of `kneader`).
    pub program: PathBuf,
    /// Arguments of every task, to which `--runs a..b --out DIR/tasks/task-kkk` are added.
    pub task_args: Vec<String>,
    /// Which runs each task computes.
    pub plan: Plan,
    /// Resources of a task.
    pub resources: Resources,
}

/// The options kneader sets itself, with the option that sets them (long and short forms).
const OWN_OPTIONS: [(&str, &str, &str); 12] = [
    ("--array", "-a", "the job array (use --runs-per-task)"),
    ("--dependency", "-d", "submit.sh (it wires the merge job)"),
    ("--output", "-o", "--slurm-logs"),
    ("--error", "-e", "--slurm-logs"),
    ("--time", "-t", "--time"),
    ("--cpus-per-task", "-c", "--threads"),
    ("--mem", "", "--mem"),
    ("--mem-per-cpu", "", "--mem"),
    ("--job-name", "-J", "the job set (named after the command)"),
    ("--kill-on-invalid-dep", "", "the merge job"),
    ("--wrap", "", "the job scripts"),
    ("--parsable", "", "submit.sh"),
];

/// Check extra sbatch options (`--slurm-opt`): each must be one option (`--name[=value]` or
/// `-x[value]`) on one line, and not one that the job set sets itself (the error names the
/// option to use instead).
pub fn check_extra(opts: &[String]) -> Result<(), SlurmError> {
    for o in opts {
        if !(o.starts_with('-') && o.len() > 1) || o.contains(['\n', '\r']) {
            return Err(SlurmError::Option(format!(
                "--slurm-opt '{}': expected one sbatch option such as --partition=x or --account=y",
                o.escape_debug()
            )));
        }
        let name = o.split(['=', ' ']).next().unwrap_or(o);
        for (long, short, by) in OWN_OPTIONS {
            let is_short = !short.is_empty() && !o.starts_with("--") && o.starts_with(short);
            if name == long || is_short {
                return Err(SlurmError::Option(format!(
                    "--slurm-opt '{o}': {long} is set by {by}"
                )));
            }
        }
    }
    Ok(())
}

/// Name of task k's output folder.
pub fn task_dir_name(k: usize) -> String {
    format!("task-{k:03}")
}

/// Refuse a folder that exists and is not an empty directory (a job set is written once:
/// its task folders hold runs, and a second job set over them would mix two plans).
pub fn check_new_folder(dir: &Path) -> Result<(), SlurmError> {
    let folder = |what: &str| SlurmError::Folder {
        path: dir.display().to_string(),
        what: what.into(),
    };
    match std::fs::read_dir(dir) {
        Ok(mut it) => {
            if it.next().is_some() {
                return Err(folder(
                    "exists and is not empty; give a new folder for the job set",
                ));
            }
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(_) if dir.exists() => Err(folder("exists and is not a folder")),
        Err(e) => Err(folder(&e.to_string())),
    }
}

/// Write the job set into its folder (which must be new or empty): `job.sh`, `merge.sh`,
/// `submit.sh` (executable), `README`, and the folders `tasks/` and the logs folder. The files
/// are written to a temporary sibling folder moved into place at the end.
pub fn write(js: &JobSet) -> Result<(), SlurmError> {
    js.resources.check()?;
    check_new_folder(&js.dir)?;
    let err = |e: &dyn std::fmt::Display| SlurmError::Folder {
        path: js.dir.display().to_string(),
        what: format!("cannot write: {e:#}"),
    };
    let tmp = crate::output::AtomicDir::create(&js.dir).map_err(|e| err(&e))?;
    std::fs::create_dir_all(tmp.file("tasks")).map_err(|e| err(&e))?;
    for (name, text, exec) in [
        ("job.sh", render::job_script(js), true),
        ("merge.sh", render::merge_script(js), true),
        ("submit.sh", render::submit_script(js), true),
        ("README", render::readme(js), false),
    ] {
        let p = tmp.file(name);
        std::fs::write(&p, text).map_err(|e| err(&e))?;
        if exec {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755))
                .map_err(|e| err(&e))?;
        }
    }
    tmp.commit().map_err(|e| err(&e))?;
    std::fs::create_dir_all(&js.resources.logs).map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extra_options_that_kneader_sets_are_refused_by_name() {
        check_extra(&["--partition=short".into(), "-A".into(), "--qos=x".into()]).unwrap();
        for (bad, says) in [
            ("--time=5", "--time is set by --time"),
            ("-t5", "--time is set by --time"),
            ("--array=0-3", "--runs-per-task"),
            ("--cpus-per-task=4", "--threads"),
            ("-c4", "--threads"),
            ("--output=x.log", "--slurm-logs"),
            ("--dependency=afterok:1", "submit.sh"),
            ("partition=x", "expected one sbatch option"),
            (
                "--partition=x\n#SBATCH --time=1",
                "expected one sbatch option",
            ),
        ] {
            let e = check_extra(&[bad.to_string()]).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
            assert_eq!(e.lines().count(), 1, "{e}");
        }
    }

    #[test]
    fn a_job_set_folder_must_be_new_or_empty() {
        let d = std::env::temp_dir().join(format!("kneader-slurm-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        check_new_folder(&d).unwrap();
        std::fs::create_dir_all(&d).unwrap();
        check_new_folder(&d).unwrap();
        std::fs::write(d.join("x"), "").unwrap();
        let e = check_new_folder(&d).unwrap_err().to_string();
        assert!(e.contains("exists and is not empty"), "{e}");
        let e = check_new_folder(&d.join("x")).unwrap_err().to_string();
        assert!(e.contains("not a folder"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }
}
