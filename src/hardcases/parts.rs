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

use super::report::{self, ReportError};
use super::runner::{CaseResult, case_solver};
use super::{CaseError, Size, load_dir};
use crate::output::{AtomicDir, OutputError, write_atomic};
use ccp_solvers::{SolverSpec, UnknownSolver};
use serde::{Deserialize, Serialize};
use std::io;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What is wrong with a part's record or with a merge of parts.
#[derive(Debug, Error)]
pub enum PartsError {
    /// The record names a size that does not exist.
    #[error("unknown size '{0}'")]
    UnknownSize(String),
    /// The record names a solver that does not exist (the message includes the solver's
    /// error, which is therefore not repeated as a source).
    #[error("solver: {0}")]
    Solver(UnknownSolver),
    /// The record could not be serialized.
    #[error("hardcases.toml: cannot serialize the results")]
    Serialize(#[source] toml::ser::Error),
    /// The record could not be read.
    #[error("{}: cannot read", .path.display())]
    Read {
        /// `hardcases.toml`.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// The record could not be parsed.
    #[error("{}: not a hard-case record", .path.display())]
    Parse {
        /// `hardcases.toml`.
        path: PathBuf,
        /// The parser's reason.
        #[source]
        source: toml::de::Error,
    },
    /// [`merge`] was given no folder.
    #[error("no hard-case folder given")]
    NoParts,
    /// Two parts are of different suites.
    #[error(
        "{} and {} are different suites (size, solvers, cases or budget differ)",
        .first.display(),
        .other.display()
    )]
    DifferentSuites {
        /// The first folder.
        first: PathBuf,
        /// The folder whose suite differs.
        other: PathBuf,
    },
    /// A part's range does not fit its suite.
    #[error(
        "{}: runs {start}..{end} with {results} results do not fit a suite of {runs} runs",
        .dir.display()
    )]
    BadRange {
        /// The folder.
        dir: PathBuf,
        /// First run of the part.
        start: usize,
        /// One past its last run.
        end: usize,
        /// Its number of results.
        results: usize,
        /// Runs of the suite.
        runs: usize,
    },
    /// Runs `start..end` are in no part.
    #[error(
        "runs {start}..{end} of the suite are in none of the folders; compute them with --runs"
    )]
    Missing {
        /// First missing run.
        start: usize,
        /// One past the last missing run.
        end: usize,
    },
    /// A part overlaps runs already merged.
    #[error(
        "{}: runs {start}..{end} overlap runs merged from another folder",
        .dir.display()
    )]
    Overlap {
        /// The folder.
        dir: PathBuf,
        /// First overlapping run.
        start: usize,
        /// One past the last overlapping run.
        end: usize,
    },
    /// The cases folder now gives a different number of runs.
    #[error(
        "{}: the cases now give {now} runs, the parts were computed for {runs}",
        .cases.display()
    )]
    CasesChanged {
        /// The cases folder.
        cases: PathBuf,
        /// Runs the cases give now.
        now: usize,
        /// Runs of the suite.
        runs: usize,
    },
    /// Run `index` of the parts is not the same case and solver as the cases give now.
    #[error(
        "run {} is {} with {} in the parts, {} with {} in {}",
        .0.index,
        .0.case,
        .0.solver,
        .0.case_now,
        .0.solver_now,
        .0.cases.display()
    )]
    RunChanged(Box<RunChange>),
    /// The cases could not be loaded.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// `hardcases.csv` could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// `hardcases.md` could not be written.
    #[error("cannot write hardcases.md")]
    Markdown {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// Writing the output folder or `hardcases.toml` failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

type Result<T> = std::result::Result<T, PartsError>;

/// A run of the parts that is not the run the cases give now ([`PartsError::RunChanged`]).
#[derive(Debug)]
pub struct RunChange {
    /// The run.
    pub index: usize,
    /// Its case in the parts.
    pub case: String,
    /// Its solver in the parts.
    pub solver: String,
    /// Its case now.
    pub case_now: String,
    /// Its solver now.
    pub solver_now: String,
    /// The cases folder.
    pub cases: PathBuf,
}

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
            s => Err(PartsError::UnknownSize(s.to_string())),
        }
    }

    /// The solvers.
    pub fn kinds(&self) -> Result<Vec<SolverSpec>> {
        self.solvers
            .iter()
            .map(|s| s.parse().map_err(PartsError::Solver))
            .collect()
    }
}

/// Does `dir` hold a part of a suite?
pub fn is_part(dir: &Path) -> bool {
    dir.join(FILE).is_file()
}

/// Write `dir/hardcases.toml`.
pub fn write(dir: &Path, part: &Part) -> Result<()> {
    let text = toml::to_string(part).map_err(PartsError::Serialize)?;
    write_atomic(&dir.join(FILE), text.as_bytes())?;
    Ok(())
}

/// Read `dir/hardcases.toml`.
pub fn read(dir: &Path) -> Result<Part> {
    let p = dir.join(FILE);
    let s = match std::fs::read_to_string(&p) {
        Ok(s) => s,
        Err(source) => return Err(PartsError::Read { path: p, source }),
    };
    toml::from_str(&s).map_err(|source| PartsError::Parse { path: p, source })
}

/// Merge parts of one suite into `out` (replaced): the whole suite's `hardcases.csv`,
/// `hardcases.md` and `hardcases.toml`. Returns the summary line.
pub fn merge(sources: &[PathBuf], out: &Path) -> Result<String> {
    let mut parts = Vec::new();
    for s in sources {
        parts.push((s, read(s)?));
    }
    let Some((first, p0)) = parts.first() else {
        return Err(PartsError::NoParts);
    };
    let suite = p0.suite.clone();
    for (s, p) in &parts {
        if p.suite != suite {
            return Err(PartsError::DifferentSuites {
                first: first.to_path_buf(),
                other: s.to_path_buf(),
            });
        }
        if p.start > p.end || p.end > suite.runs || p.results.len() != p.end - p.start {
            return Err(PartsError::BadRange {
                dir: s.to_path_buf(),
                start: p.start,
                end: p.end,
                results: p.results.len(),
                runs: suite.runs,
            });
        }
    }
    parts.sort_by_key(|(_, p)| p.start);
    let mut next = 0;
    let mut results = Vec::with_capacity(suite.runs);
    for (s, p) in &parts {
        if p.start > next {
            return Err(PartsError::Missing {
                start: next,
                end: p.start,
            });
        }
        if p.start < next {
            return Err(PartsError::Overlap {
                dir: s.to_path_buf(),
                start: p.start,
                end: next.min(p.end),
            });
        }
        results.extend(p.results.iter().cloned());
        next = p.end;
    }
    if next < suite.runs {
        return Err(PartsError::Missing {
            start: next,
            end: suite.runs,
        });
    }
    // The cases, for the report's descriptions; they must still give the same run list.
    let kinds = suite.kinds()?;
    let cases = load_dir(&suite.cases, suite.size()?, &suite.only)?;
    if cases.len() * kinds.len() != suite.runs {
        return Err(PartsError::CasesChanged {
            cases: suite.cases.clone(),
            now: cases.len() * kinds.len(),
            runs: suite.runs,
        });
    }
    for (i, r) in results.iter().enumerate() {
        let (c, k) = (&cases[i / kinds.len()], &kinds[i % kinds.len()]);
        let label = case_solver(c, k).label();
        if r.case != c.name || r.solver != label {
            return Err(PartsError::RunChanged(Box::new(RunChange {
                index: i,
                case: r.case.clone(),
                solver: r.solver.clone(),
                case_now: c.name.clone(),
                solver_now: label,
                cases: suite.cases.clone(),
            })));
        }
    }
    let dir = AtomicDir::create(out)?;
    report::write_csv(&dir.file("hardcases.csv"), &results)?;
    let md = dir.file("hardcases.md");
    std::fs::write(&md, report::markdown(&results, &cases, &suite.header))
        .map_err(|source| PartsError::Markdown { path: md, source })?;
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
