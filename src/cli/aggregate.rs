//! `kneader aggregate`: merge experiment directories computed separately (e.g. with
//! `kneader experiment --runs a..b` as batch-job-array tasks) and analyse the result.

use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `kneader aggregate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Experiment directories holding subsets of the same experiment.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to merge them (default: the first directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `kneader aggregate`.
pub fn run(a: Args) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.dirs[0].clone());
    let cfg = crate::experiment::aggregate(&a.dirs, &out)?;
    let list = cfg.run_list();
    let missing: Vec<String> = list
        .iter()
        .filter(|s| !crate::experiment::run_done(&out, s))
        .map(|s| s.id())
        .collect();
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
