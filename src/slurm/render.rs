//! The text of the job set's files (see the module docs of [`crate::slurm`]).

use super::estimate::MERGE_MIN;
use super::{JobSet, Minutes, task_dir_name};
use std::fmt::Write as _;
use std::path::Path;

/// `s` as one word of a POSIX shell command: as is when it holds only characters the shell
/// leaves alone, else in single quotes (a `'` inside written `'\''`).
pub fn sh_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_./=:,+-@%".contains(&b));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn path(p: &Path) -> String {
    sh_quote(&p.to_string_lossy())
}

/// The command a task runs, without `--runs` and `--out`, as one line of shell words.
pub fn command_line(js: &JobSet) -> String {
    std::iter::once(path(&js.program))
        .chain(js.task_args.iter().map(|a| sh_quote(a)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn last_task(js: &JobSet) -> usize {
    js.plan.tasks() - 1
}

fn sbatch_lines(s: &mut String, js: &JobSet, name: &str, time: Minutes, cpus: usize, log: &str) {
    let r = &js.resources;
    let _ = writeln!(s, "#SBATCH --job-name={}", sh_quote(name));
    let _ = writeln!(s, "#SBATCH --time={time}");
    let _ = writeln!(s, "#SBATCH --cpus-per-task={cpus}");
    let _ = writeln!(s, "#SBATCH --mem={}", r.mem);
    let _ = writeln!(s, "#SBATCH --output={}", r.logs.join(log).display());
    for o in &r.extra {
        let _ = writeln!(s, "#SBATCH {o}");
    }
}

/// `job.sh`: the array job.
pub fn job_script(js: &JobSet) -> String {
    let p = &js.plan;
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# Array job of `{}`, written by kneader --slurm.\n\
         # Task k computes runs RUNS[k] of the {} in the global list into {}/tasks/task-kkk\n\
         # (finished runs are skipped, so a resubmitted task continues). Submit with submit.sh.",
        js.what,
        p.total(),
        js.dir.display()
    );
    let _ = writeln!(s, "#SBATCH --array=0-{}", last_task(js));
    sbatch_lines(
        &mut s,
        js,
        &js.name,
        js.resources.time,
        js.resources.cpus,
        &format!("{}-%A_%a.out", js.name),
    );
    s.push_str("set -euo pipefail\nRUNS=(");
    for (k, r) in p.ranges().enumerate() {
        if k % 10 == 0 {
            s.push_str("\n ");
        }
        let _ = write!(s, " {}..{}", r.start, r.end);
    }
    s.push_str("\n)\n");
    let _ = writeln!(
        s,
        "k=${{SLURM_ARRAY_TASK_ID:?job.sh runs as a task of a Slurm job array: submit it with submit.sh}}\n\
         if [ \"$k\" -ge ${{#RUNS[@]}} ]; then\n  \
           echo \"job.sh: there is no task $k (tasks 0-{})\" >&2\n  exit 2\nfi\n\
         exec {} --runs \"${{RUNS[$k]}}\" --out {}/\"$(printf 'task-%03d' \"$k\")\"",
        last_task(js),
        command_line(js),
        path(&js.dir.join("tasks"))
    );
    s
}

/// `merge.sh`: the merge job (aggregate the task folders into `--out`, then the report).
pub fn merge_script(js: &JobSet) -> String {
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# Merge job of `{}`, written by kneader --slurm: merges the {} task folders into\n\
         # {} and writes the report. submit.sh submits it to run after the array succeeded.",
        js.what,
        js.plan.tasks(),
        js.out.display()
    );
    sbatch_lines(
        &mut s,
        js,
        &format!("{}-merge", js.name),
        Minutes(MERGE_MIN),
        1,
        &format!("{}-merge-%j.out", js.name),
    );
    s.push_str("#SBATCH --kill-on-invalid-dep=yes\nset -euo pipefail\n");
    let _ = writeln!(s, "exec {} aggregate \\", path(&js.program));
    for k in 0..js.plan.tasks() {
        let _ = writeln!(
            s,
            "  {} \\",
            path(&js.dir.join("tasks").join(task_dir_name(k)))
        );
    }
    let _ = writeln!(s, "  --out {}", path(&js.out));
    s
}

/// `submit.sh [TASKS]`: submit the array (or some of its tasks) and the merge job after it.
pub fn submit_script(js: &JobSet) -> String {
    let all = format!("0-{}", last_task(js));
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# Submit the job array of `{what}`, then the merge job, which runs when every task\n\
         # succeeded (--dependency=afterok) and is removed by Slurm when one fails.\n\
         #   ./submit.sh          all tasks ({all})\n\
         #   ./submit.sh 3,7-9    these tasks again, and a new merge job: a failed, timed-out or\n\
         #                        cancelled task continues where it stopped (finished runs are kept)\n\
         # The job ids are appended to submitted (array merge tasks).\n\
         set -euo pipefail\n\
         here={dir}\n\
         tasks=${{1:-{all}}}\n\
         case $tasks in\n  \
           ''|*[!0-9,-]*)\n    \
             echo \"submit.sh: '$tasks' is not a list of task indices such as 3,7-9 (tasks {all})\" >&2\n    \
             exit 2 ;;\n\
         esac\n\
         mkdir -p {logs}\n\
         array=$(sbatch --parsable --array=\"$tasks\" \"$here/job.sh\")\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" \"$here/merge.sh\")\n\
         merge=${{merge%%;*}}\n\
         echo \"$array $merge $tasks\" >> \"$here/submitted\"\n\
         echo \"submit.sh: array job $array (tasks $tasks), then merge job $merge into {out}\"",
        what = js.what,
        dir = path(&js.dir),
        logs = path(&js.resources.logs),
        out = js.out.display(),
    );
    s
}

/// `README`: one line.
pub fn readme(js: &JobSet) -> String {
    let p = &js.plan;
    format!(
        "Slurm job set for `{} --out {}`: {} runs in {} array tasks of up to {} ({} each, {} CPUs, {} memory); \
         ./submit.sh computes and merges them into {}, ./submit.sh 3,7-9 resubmits failed or cancelled tasks (finished runs are kept); logs in {}.\n",
        js.what,
        js.out.display(),
        p.total(),
        p.tasks(),
        p.per_task(),
        js.resources.time,
        js.resources.cpus,
        js.resources.mem,
        js.out.display(),
        js.resources.logs.display()
    )
}

#[cfg(test)]
mod tests {
    use super::super::{Plan, Resources};
    use super::*;
    use std::path::PathBuf;

    fn job_set(total: usize, per: usize) -> JobSet {
        JobSet {
            name: "kneader-quick".into(),
            what: "kneader experiment --preset quick".into(),
            dir: PathBuf::from("/scratch/my jobs"),
            out: PathBuf::from("/scratch/out"),
            program: PathBuf::from("/home/u/kneader"),
            task_args: vec![
                "experiment".into(),
                "--preset".into(),
                "quick".into(),
                "--nu".into(),
                "0.42,0.63".into(),
            ],
            plan: Plan::new(total, per).unwrap(),
            resources: Resources {
                time: Minutes(75),
                cpus: 2,
                mem: "1G".into(),
                extra: vec!["--partition=short".into()],
                logs: PathBuf::from("/scratch/logs"),
            },
        }
    }

    #[test]
    fn quoting_keeps_plain_words_and_protects_the_rest() {
        assert_eq!(sh_quote("--nu"), "--nu");
        assert_eq!(sh_quote("0.42,0.63"), "0.42,0.63");
        assert_eq!(sh_quote("my jobs"), "'my jobs'");
        assert_eq!(sh_quote("it's"), r"'it'\''s'");
        assert_eq!(sh_quote("$HOME"), "'$HOME'");
        assert_eq!(sh_quote(""), "''");
    }

    #[test]
    fn the_array_script_lists_each_tasks_runs_and_the_resources() {
        let s = job_script(&job_set(7, 3));
        assert!(s.starts_with("#!/bin/bash\n"));
        for line in [
            "#SBATCH --array=0-2",
            "#SBATCH --time=0-01:15:00",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --mem=1G",
            "#SBATCH --output=/scratch/logs/kneader-quick-%A_%a.out",
            "#SBATCH --partition=short",
            "  0..3 3..6 6..7",
            "exec /home/u/kneader experiment --preset quick --nu 0.42,0.63 --runs \"${RUNS[$k]}\" --out '/scratch/my jobs/tasks'/\"$(printf 'task-%03d' \"$k\")\"",
        ] {
            assert!(s.lines().any(|l| l == line), "missing {line:?} in\n{s}");
        }
        // #SBATCH lines must come before the first command, or sbatch ignores them.
        let first_cmd = s.lines().position(|l| l.starts_with("set ")).unwrap();
        assert!(s.lines().skip(first_cmd).all(|l| !l.starts_with("#SBATCH")));
    }

    #[test]
    fn the_merge_script_aggregates_every_task_folder_after_the_array() {
        let s = merge_script(&job_set(7, 3));
        for line in [
            "#SBATCH --job-name=kneader-quick-merge",
            "#SBATCH --kill-on-invalid-dep=yes",
            "#SBATCH --cpus-per-task=1",
            "#SBATCH --partition=short",
            "exec /home/u/kneader aggregate \\",
            "  '/scratch/my jobs/tasks/task-000' \\",
            "  '/scratch/my jobs/tasks/task-002' \\",
            "  --out /scratch/out",
        ] {
            assert!(s.lines().any(|l| l == line), "missing {line:?} in\n{s}");
        }
        assert!(!s.contains("task-003"));
        let sub = submit_script(&job_set(7, 3));
        for line in [
            "here='/scratch/my jobs'",
            "tasks=${1:-0-2}",
            "merge=$(sbatch --parsable --dependency=afterok:\"$array\" \"$here/merge.sh\")",
        ] {
            assert!(sub.lines().any(|l| l == line), "missing {line:?} in\n{sub}");
        }
        assert_eq!(readme(&job_set(7, 3)).lines().count(), 1);
    }
}
