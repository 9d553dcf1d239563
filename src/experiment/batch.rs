//! The one batch driver of the studies: the experiment's runs, the limit study's runs, the hard
//! cases and `compare --scaling`'s child processes all go through [`run`].
//!
//! A batch is a list of independent jobs of which a range is selected (`--runs a..b`); jobs
//! already done (finished by an earlier, interrupted or distributed invocation) are skipped, the
//! others run in parallel on `threads` workers (rayon; default: all cores) with one progress
//! bar. A failing job never stops the others: its error is kept, and the [`Outcome`] lists what
//! finished and what failed, in list order, and counts what is still missing from the whole
//! list. With one worker the jobs run one after the other, in list order.
//!
//! [`progress_bar`] is the one progress bar, also used by the single-run commands.

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::fmt::Display;
use std::ops::Range;

/// How a batch runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BatchOptions {
    /// Worker threads; `None`: all cores.
    pub threads: Option<usize>,
    /// No progress bar (lines printed through [`Progress::println`] still appear).
    pub quiet: bool,
}

/// The progress bar: `len` units, the unit named in the message; hidden with `quiet` (and
/// drawn only on a terminal).
pub fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    let pb = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len)
    };
    pb.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg} ({eta} left)")
            .expect("template"),
    );
    pb
}

/// What a job sees of the batch's progress bar.
pub struct Progress<'a> {
    bar: &'a ProgressBar,
}

impl Progress<'_> {
    /// Advance the bar by `n` units (steps, or one job).
    pub fn advance(&self, n: u64) {
        self.bar.inc(n);
    }

    /// Print a line above the bar.
    pub fn println(&self, line: &str) {
        self.bar.suspend(|| eprintln!("{line}"));
    }
}

/// One job that failed: its name and its error (the whole chain, on one line).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Failure {
    /// The job's name.
    pub job: String,
    /// The error.
    pub error: String,
}

/// What a batch did.
#[derive(Debug)]
pub struct Outcome<T> {
    /// Jobs of the range that were already done and skipped.
    pub skipped: usize,
    /// Jobs that ran and finished: (index in the list, result), in list order.
    pub finished: Vec<(usize, T)>,
    /// Jobs that ran and failed, in list order.
    pub failed: Vec<Failure>,
    /// Jobs of the whole list neither done before nor finished now (outside the range, or
    /// failed).
    pub missing: usize,
}

/// The batch could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// The worker pool could not be built.
    #[error("cannot start {threads} worker threads: {source}")]
    Pool {
        /// Threads asked for.
        threads: usize,
        /// Why.
        source: rayon::ThreadPoolBuildError,
    },
}

/// A list of jobs for [`run`].
pub struct Jobs<'a, J> {
    /// The whole list.
    pub list: &'a [J],
    /// The selected range of it.
    pub range: Range<usize>,
    /// Is a job done already (its result on disk)? Skipped if so.
    pub done: &'a (dyn Fn(&J) -> bool + Sync),
    /// The job's name (in failures).
    pub name: &'a (dyn Fn(&J) -> String + Sync),
    /// Progress units of a job (steps; 1 to count jobs).
    pub units: &'a (dyn Fn(&J) -> u64 + Sync),
    /// What the units are, for the bar ("steps", "runs").
    pub unit_name: &'a str,
}

/// Run the jobs of `jobs.range` that are not done with `work`, in parallel (see the module
/// docs). `work` gets the job and the progress bar, and advances the bar by the job's units.
pub fn run<J, T, E>(
    jobs: &Jobs<'_, J>,
    opts: &BatchOptions,
    work: impl Fn(&J, &Progress) -> Result<T, E> + Sync,
) -> Result<Outcome<T>, BatchError>
where
    J: Sync,
    T: Send,
    E: Display,
{
    let todo: Vec<usize> = jobs
        .range
        .clone()
        .filter(|&i| !(jobs.done)(&jobs.list[i]))
        .collect();
    let total: u64 = todo.iter().map(|&i| (jobs.units)(&jobs.list[i])).sum();
    let bar = progress_bar(total, opts.quiet);
    bar.set_message(jobs.unit_name.to_string());
    let progress = Progress { bar: &bar };
    let go = || -> Vec<(usize, Result<T, String>)> {
        todo.par_iter()
            .map(|&i| {
                let r = work(&jobs.list[i], &progress).map_err(|e| format!("{e:#}"));
                (i, r)
            })
            .collect()
    };
    let results = match opts.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t.max(1))
            .build()
            .map_err(|source| BatchError::Pool { threads: t, source })?
            .install(go),
        None => go(),
    };
    bar.finish_and_clear();
    let mut out = Outcome {
        skipped: jobs.range.len() - todo.len(),
        finished: Vec::new(),
        failed: Vec::new(),
        missing: 0,
    };
    for (i, r) in results {
        match r {
            Ok(t) => out.finished.push((i, t)),
            Err(error) => out.failed.push(Failure {
                job: (jobs.name)(&jobs.list[i]),
                error,
            }),
        }
    }
    let finished: Vec<usize> = out.finished.iter().map(|(i, _)| *i).collect();
    out.missing = (0..jobs.list.len())
        .filter(|i| finished.binary_search(i).is_err() && !(jobs.done)(&jobs.list[*i]))
        .count();
    Ok(out)
}

impl<T> Outcome<T> {
    /// The failures on one line, `job: error | job: error`.
    pub fn failures(&self) -> String {
        self.failed
            .iter()
            .map(|f| format!("{}: {}", f.job, f.error))
            .collect::<Vec<_>>()
            .join(" | ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skips_done_keeps_failures_and_counts_missing() {
        let list: Vec<u32> = (0..10).collect();
        let done = |j: &u32| *j == 3;
        let name = |j: &u32| format!("job{j}");
        let units = |_: &u32| 1;
        let jobs = Jobs {
            list: &list,
            range: 2..8,
            done: &done,
            name: &name,
            units: &units,
            unit_name: "jobs",
        };
        let opts = BatchOptions {
            threads: Some(2),
            quiet: true,
        };
        let out = run(&jobs, &opts, |j, p| {
            p.advance(1);
            if *j == 5 {
                Err(format!("{j} is odd"))
            } else {
                Ok(j * 10)
            }
        })
        .unwrap();
        assert_eq!(out.skipped, 1);
        assert_eq!(out.finished, [(2, 20), (4, 40), (6, 60), (7, 70)]);
        assert_eq!(
            out.failed,
            [Failure {
                job: "job5".into(),
                error: "5 is odd".into()
            }]
        );
        assert_eq!(out.failures(), "job5: 5 is odd");
        // 0, 1, 8, 9 outside the range and 5 failed; 3 was done.
        assert_eq!(out.missing, 5);
    }

    #[test]
    fn one_worker_runs_in_list_order() {
        let list: Vec<usize> = (0..20).collect();
        let seen = std::sync::Mutex::new(Vec::new());
        let jobs = Jobs {
            list: &list,
            range: 0..20,
            done: &|_| false,
            name: &|j| j.to_string(),
            units: &|_| 1,
            unit_name: "jobs",
        };
        let opts = BatchOptions {
            threads: Some(1),
            quiet: true,
        };
        run(&jobs, &opts, |j, _| {
            seen.lock().unwrap().push(*j);
            Ok::<_, String>(())
        })
        .unwrap();
        assert_eq!(*seen.lock().unwrap(), list);
    }
}
