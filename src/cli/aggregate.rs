//! `kneader aggregate`: merge folders computed separately (e.g. with `--runs a..b` as the tasks
//! of a batch job array, see `--slurm`) and write the report. The folders are experiments,
//! limit studies (`--preset limit`) or hard-case suites, told apart by their contents.

use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `kneader aggregate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folders holding subsets of the same experiment, limit study or hard-case suite.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to merge them (default: the first folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Experiments: merge only each run's record (run.toml, the series gzip-compressed, and the
    /// fig. 2 snapshots of run 0), not the run trees: the small folder a long study commits and
    /// rebuilds its report from.
    #[arg(long)]
    pub records: bool,
    /// Experiments: write the report over the runs finished so far (at least one per nu and
    /// preparation) instead of refusing while runs are missing; summary.md lists them.
    #[arg(long)]
    pub partial: bool,
}

/// Run `kneader aggregate`.
pub fn run(a: Args) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.dirs[0].clone());
    // Merging into one of the folders is what aggregate is for; writing inside or above one is not.
    let inputs: Vec<super::apart::Input> = a
        .dirs
        .iter()
        .map(|d| super::apart::Input {
            flag: "folder",
            path: d,
            allow: super::apart::Allow::Same,
        })
        .collect();
    super::apart::check("--out", &out, &inputs)?;
    for d in &a.dirs {
        if d.is_dir()
            && !crate::hardcases::parts::is_part(d)
            && !crate::experiment::limit::is_study(d)
            && !d.join("experiment.toml").exists()
        {
            anyhow::bail!(
                "{}: not an experiment, limit-study or hard-case folder (no experiment.toml or hardcases.toml); aggregate merges the --runs parts of those",
                d.display()
            );
        }
    }
    let experiment = a.dirs[0].join("experiment.toml").is_file();
    if (a.records || a.partial) && !experiment {
        anyhow::bail!(
            "--records and --partial apply to experiment folders only ({} has no experiment.toml)",
            a.dirs[0].display()
        );
    }
    if crate::hardcases::parts::is_part(&a.dirs[0]) {
        let s = crate::hardcases::parts::merge(&a.dirs, &out)?;
        println!("{s}");
        return Ok(());
    }
    if crate::experiment::limit::is_study(&a.dirs[0]) {
        return Ok(crate::experiment::limit::aggregate(&a.dirs, &out)?);
    }
    let cfg = crate::experiment::aggregate_with(&a.dirs, &out, a.records)?;
    let list = cfg.run_list();
    let missing: Vec<String> = list
        .iter()
        .filter(|s| !crate::experiment::run_done(&out, s))
        .map(|s| s.id())
        .collect();
    let done = list.len() - missing.len();
    if a.partial || (a.records && !missing.is_empty()) {
        // Merging records is the point of --records; a report needs a run of every group.
        let empty: Vec<String> = cfg
            .nus
            .iter()
            .flat_map(|&nu| crate::experiment::Prep::ALL.map(move |p| (nu, p)))
            .filter(|&(nu, p)| {
                !list
                    .iter()
                    .any(|s| s.nu == nu && s.prep == p && crate::experiment::run_done(&out, s))
            })
            .map(|(nu, p)| format!("nu = {nu}, {p}"))
            .collect();
        eprintln!(
            "kneader aggregate: {done} of {} runs finished in {}",
            list.len(),
            out.display()
        );
        if !a.partial {
            eprintln!(
                "kneader aggregate: no report while runs are missing (--partial writes one over the finished runs)"
            );
            return Ok(());
        }
        if !empty.is_empty() {
            eprintln!(
                "kneader aggregate: no partial report yet: no finished run of {} (a partial report needs one of each)",
                empty.join("; ")
            );
            return Ok(());
        }
        return super::experiment::finish_with(&cfg, &out, true);
    }
    if !missing.is_empty() {
        anyhow::bail!(
            "{} of {} runs still missing after merging (first: {}); compute them with --runs",
            missing.len(),
            list.len(),
            missing[0]
        );
    }
    super::experiment::finish(&cfg, &out)
}
