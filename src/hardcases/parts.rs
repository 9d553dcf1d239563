//! A suite in parts: `hardcases.toml`, and the merge of parts into the whole suite's report.
//!
//! The suite's run list is every selected case with every solver, cases outer (the row order
//! of `hardcases.csv`); `kneader hardcases --runs a..b` computes part of it. Every output
//! folder of `kneader hardcases` holds `hardcases.toml` ([`Part`]): the suite (size, solvers,
//! case selection, cases folder, time budget, number of runs), the range computed and its
//! results. [`merge`] checks that the parts are the same suite and cover its run list exactly
//! once, reloads the cases (for their descriptions) and writes `hardcases.csv`, `hardcases.md`
//! and `hardcases.toml` of the whole suite. The merged files equal those of the suite run in
//! one piece except for the wall times (`time_s`), which are measurements of each run.

use super::report;
use super::runner::{CaseResult, case_solver};
use super::{Size, load_dir};
use crate::output::{AtomicDir, write_atomic};
use anyhow::{Context, Result, bail};
use ccp_solvers::SolverSpec;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// File name of a part's record.
pub const FILE: &str = "hardcases.toml";

/// What defines a suite's run list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suite {
    /// Problem size (`small`, `full`).
    pub size: String,
    /// Solver labels (registry names or variants), in run order.
    pub solvers: Vec<String>,
    /// Case selection (`--only`; empty = all).
    pub only: Vec<String>,
    /// Folder of the case files.
    pub cases: PathBuf,
    /// Time budget per run (s).
    pub time_budget: Option<f64>,
    /// Runs in the list (cases × solvers).
    pub runs: usize,
    /// Header line of the report (the command).
    pub header: String,
}

/// The results of runs `start..end` of a suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    /// The suite.
    pub suite: Suite,
    /// First run computed.
    pub start: usize,
    /// One past the last run computed.
    pub end: usize,
    /// Results of runs `start..end`, in order.
    pub results: Vec<CaseResult>,
}

impl Suite {
    /// The size.
    pub fn size(&self) -> Result<Size> {
        match self.size.as_str() {
            "small" => Ok(Size::Small),
            "full" => Ok(Size::Full),
            s => bail!("unknown size '{s}'"),
        }
    }

    /// The solvers.
    pub fn kinds(&self) -> Result<Vec<SolverSpec>> {
        self.solvers
            .iter()
            .map(|s| s.parse().map_err(|e| anyhow::anyhow!("solver: {e}")))
            .collect()
    }
}

/// Does `dir` hold a part of a suite?
pub fn is_part(dir: &Path) -> bool {
    dir.join(FILE).is_file()
}

/// Write `dir/hardcases.toml`.
pub fn write(dir: &Path, part: &Part) -> Result<()> {
    let text = toml::to_string(part).context("hardcases.toml: cannot serialize the results")?;
    write_atomic(&dir.join(FILE), text.as_bytes())?;
    Ok(())
}

/// Read `dir/hardcases.toml`.
pub fn read(dir: &Path) -> Result<Part> {
    let p = dir.join(FILE);
    let s = std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?;
    toml::from_str(&s).with_context(|| format!("{}: not a hard-case record", p.display()))
}

/// Merge parts of one suite into `out` (replaced): the whole suite's `hardcases.csv`,
/// `hardcases.md` and `hardcases.toml`. Returns the summary line.
pub fn merge(sources: &[PathBuf], out: &Path) -> Result<String> {
    let mut parts = Vec::new();
    for s in sources {
        parts.push((s, read(s)?));
    }
    let Some((first, p0)) = parts.first() else {
        bail!("no hard-case folder given");
    };
    let suite = p0.suite.clone();
    for (s, p) in &parts {
        if p.suite != suite {
            bail!(
                "{} and {} are different suites (size, solvers, cases or budget differ)",
                first.display(),
                s.display()
            );
        }
        if p.start > p.end || p.end > suite.runs || p.results.len() != p.end - p.start {
            bail!(
                "{}: runs {}..{} with {} results do not fit a suite of {} runs",
                s.display(),
                p.start,
                p.end,
                p.results.len(),
                suite.runs
            );
        }
    }
    parts.sort_by_key(|(_, p)| p.start);
    let mut next = 0;
    let mut results = Vec::with_capacity(suite.runs);
    for (s, p) in &parts {
        if p.start > next {
            bail!(
                "runs {next}..{} of the suite are in none of the folders; compute them with --runs",
                p.start
            );
        }
        if p.start < next {
            bail!(
                "{}: runs {}..{} overlap runs merged from another folder",
                s.display(),
                p.start,
                next.min(p.end)
            );
        }
        results.extend(p.results.iter().cloned());
        next = p.end;
    }
    if next < suite.runs {
        bail!(
            "runs {next}..{} of the suite are in none of the folders; compute them with --runs",
            suite.runs
        );
    }
    // The cases, for the report's descriptions; they must still give the same run list.
    let kinds = suite.kinds()?;
    let cases = load_dir(&suite.cases, suite.size()?, &suite.only)?;
    if cases.len() * kinds.len() != suite.runs {
        bail!(
            "{}: the cases now give {} runs, the parts were computed for {}",
            suite.cases.display(),
            cases.len() * kinds.len(),
            suite.runs
        );
    }
    for (i, r) in results.iter().enumerate() {
        let (c, k) = (&cases[i / kinds.len()], &kinds[i % kinds.len()]);
        let label = case_solver(c, k).label();
        if r.case != c.name || r.solver != label {
            bail!(
                "run {i} is {} with {} in the parts, {} with {label} in {}",
                r.case,
                r.solver,
                c.name,
                suite.cases.display()
            );
        }
    }
    let dir = AtomicDir::create(out)?;
    report::write_csv(&dir.file("hardcases.csv"), &results)?;
    std::fs::write(
        dir.file("hardcases.md"),
        report::markdown(&results, &cases, &suite.header),
    )
    .context("cannot write hardcases.md")?;
    let passed = results.iter().filter(|r| r.passed).count();
    let total = results.len();
    write(
        dir.path(),
        &Part {
            suite,
            start: 0,
            end: total,
            results,
        },
    )?;
    let out = dir.commit()?;
    Ok(format!(
        "{passed} of {total} runs passed; wrote {}/hardcases.csv and hardcases.md",
        out.display()
    ))
}
