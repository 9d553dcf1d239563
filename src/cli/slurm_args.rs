//! The scheduler options of `kneader experiment` and `kneader hardcases` (`--slurm DIR` and
//! what goes with it). A leaf module, so that the commands can carry the options while
//! [`super::slurm`], which writes the job sets, uses the commands' arguments.

use crate::slurm::{self, Minutes, Resources};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The scheduler options shared by the commands.
#[derive(clap::Args, Debug, Default)]
pub struct SlurmArgs {
    /// Do not compute: write a Slurm job set into this new folder (job.sh: an array job, each
    /// task a --runs share; merge.sh: kneader aggregate into --out; submit.sh; README).
    #[arg(long, value_name = "DIR")]
    pub slurm: Option<PathBuf>,
    /// With --slurm: runs per array task (count; default 1).
    #[arg(long, value_name = "N")]
    pub runs_per_task: Option<usize>,
    /// With --slurm: time limit of a task (minutes, H:MM:SS or D-HH:MM:SS; default estimated
    /// from the configuration: experiments 3x the estimate + 5 min, hard cases from the budget).
    #[arg(long)]
    pub time: Option<String>,
    /// With --slurm: memory per task (sbatch --mem, e.g. 800M or 2G; default 1G).
    #[arg(long)]
    pub mem: Option<String>,
    /// With --slurm: an extra sbatch option for both jobs, e.g. --slurm-opt=--partition=short
    /// (repeatable).
    #[arg(long, value_name = "OPTION", allow_hyphen_values = true)]
    pub slurm_opt: Vec<String>,
    /// With --slurm: folder of the jobs' log files (default DIR/logs).
    #[arg(long, value_name = "DIR")]
    pub slurm_logs: Option<PathBuf>,
}

impl SlurmArgs {
    /// The scheduler options are errors without `--slurm` (they would be ignored).
    pub fn refuse_without_slurm(&self) -> Result<()> {
        let given = [
            ("--runs-per-task", self.runs_per_task.is_some()),
            ("--time", self.time.is_some()),
            ("--mem", self.mem.is_some()),
            ("--slurm-opt", !self.slurm_opt.is_empty()),
            ("--slurm-logs", self.slurm_logs.is_some()),
        ];
        if let Some((name, _)) = given.iter().find(|(_, g)| *g) {
            bail!("{name} is an option of the job set: give --slurm DIR with it, or leave it out");
        }
        Ok(())
    }

    /// Resources of the tasks: the given options, else `estimated` and the defaults.
    pub(super) fn resources(
        &self,
        dir: &Path,
        cpus: usize,
        estimated: Minutes,
    ) -> Result<Resources> {
        let time = match &self.time {
            Some(t) => t.parse()?,
            None => estimated,
        };
        let r = Resources {
            time,
            cpus,
            mem: self
                .mem
                .clone()
                .unwrap_or_else(|| slurm::DEFAULT_MEM.into()),
            extra: self.slurm_opt.clone(),
            logs: match &self.slurm_logs {
                Some(l) => absolute(l)?,
                None => dir.join("logs"),
            },
        };
        r.check()?;
        Ok(r)
    }
}

/// `p` made absolute (job scripts run in another working directory).
pub(super) fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p)
        .with_context(|| format!("{}: cannot make the path absolute", p.display()))
}
