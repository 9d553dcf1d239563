//! `kneader hardcases [--solvers ...] [--size small|full] --out DIR`: the numerical-stability
//! suite (see [`crate::hardcases`] and `hardcases/README.md`).
//!
//! Writes `DIR/hardcases.csv`, `DIR/hardcases.md` and `DIR/hardcases.toml` (into a temporary
//! sibling directory moved into place at the end). Failing cases are results, not errors: the
//! exit status is 0 whenever the suite ran; bad input (an unknown solver, a malformed case
//! file) exits 1 with one line. `--runs a..b` computes part of the run list (every case with
//! every solver, cases outer); `kneader aggregate` merges parts ([`crate::hardcases::parts`]);
//! `--slurm DIR` writes a job array doing both.

use crate::compare::record::Recorder;
use crate::experiment::batch::{self, BatchOptions, Jobs};
use crate::hardcases::{self, CaseResult, Size, parts, report};
use crate::output::AtomicDir;
use anyhow::{Context, Result, bail};
use ccp_solvers::SolverSpec;
use std::path::PathBuf;

/// Arguments of `kneader hardcases`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Solvers, comma separated (registry names or variants of them).
    #[arg(
        long,
        help = format!(
            "Solvers, comma separated ({}, or variants of them)",
            super::solver_help::names()
        ),
        value_delimiter = ',',
        default_value = "nsgs,clarabel,clarabel-relaxed"
    )]
    pub solvers: Vec<String>,
    /// Problem sizes: `small` (the tests' versions, seconds) or `full` (minutes).
    #[arg(long, value_enum, default_value = "full")]
    pub size: Size,
    /// Folder of case files (TOML); default: the cases shipped in the checkout kneader was
    /// built from (its `hardcases/`), wherever kneader is run.
    #[arg(long, value_name = "DIR")]
    pub cases: Option<PathBuf>,
    /// Run only these cases (comma separated names; a name without `/variant` selects all its
    /// variants).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Wall-time budget of one run of one case with one solver, in seconds (a run over budget
    /// stops and fails, reported as such).
    #[arg(long)]
    pub time_budget: Option<f64>,
    /// Output directory (replaced if it exists, once the suite has finished).
    #[arg(long)]
    pub out: PathBuf,
    /// Compute only these runs of the run list (every case with every solver, cases outer):
    /// a..b (half-open) or k; merge the parts with `kneader aggregate`.
    #[arg(long)]
    pub runs: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Write the problem of every step a solver does not converge (its first solve, with the
    /// engine's warm start) into DIR/CASE__SOLVER/ (step_N.ccp, step_N.warm.csv, index.csv),
    /// to be re-solved with `kneader compare --problems DIR/CASE__SOLVER`.
    #[arg(long, value_name = "DIR")]
    pub record_unconverged: Option<PathBuf>,
    /// Scheduler options (`--slurm DIR` writes a job array instead of computing).
    #[command(flatten)]
    pub slurm: super::slurm_args::SlurmArgs,
}

/// The shipped hard cases: `hardcases/` of the checkout this binary was built from.
pub fn shipped_cases() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("hardcases")
}

/// The folder of `--cases`, or the shipped one; an error that says `--cases DIR` when the
/// shipped folder is gone (a binary copied away from its checkout).
pub fn cases_dir(args: &Args) -> Result<PathBuf> {
    match &args.cases {
        Some(d) => Ok(d.clone()),
        None => {
            let d = shipped_cases();
            if !d.is_dir() {
                bail!(
                    "the shipped hard cases are not at {} (kneader was moved from the checkout it was built in); give --cases DIR",
                    d.display()
                );
            }
            Ok(d)
        }
    }
}

/// The cases of `dir` selected by `--only`: every name in `--only` must select at least one
/// case (an unknown name is an error listing the valid ones).
pub fn select_cases(
    dir: &std::path::Path,
    size: Size,
    only: &[String],
) -> Result<Vec<hardcases::CaseInstance>> {
    let all = hardcases::load_dir(dir, size, &[])?;
    if all.is_empty() {
        bail!("{}: no case files (*.toml) in this folder", dir.display());
    }
    for o in only {
        if !all
            .iter()
            .any(|c| hardcases::selects(std::slice::from_ref(o), &c.name))
        {
            let mut names: Vec<&str> = all
                .iter()
                .map(|c| c.name.split('/').next().unwrap_or(&c.name))
                .collect();
            names.dedup();
            bail!(
                "--only: no case '{o}' in {} (cases: {}; a name/variant selects one variant)",
                dir.display(),
                names.join(", ")
            );
        }
    }
    Ok(all
        .into_iter()
        .filter(|c| hardcases::selects(only, &c.name))
        .collect())
}

/// The solvers of `--solvers`, without repetitions.
pub fn kinds(args: &Args) -> Result<Vec<SolverSpec>> {
    let mut kinds = Vec::new();
    for s in &args.solvers {
        let k: SolverSpec = s.trim().parse().with_context(|| "--solvers")?;
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    }
    if kinds.is_empty() {
        bail!("--solvers: no solver given");
    }
    Ok(kinds)
}

/// Run `i` of the run list like [`hardcases::run_one`], recording its unconverged steps into
/// `root/CASE__SOLVER/` (`--record-unconverged`).
fn run_recording(
    root: &std::path::Path,
    cases: &[hardcases::case::CaseInstance],
    kinds: &[SolverSpec],
    budget: Option<f64>,
    i: usize,
) -> Result<CaseResult> {
    let (case, solver) = (&cases[i / kinds.len()], &kinds[i % kinds.len()]);
    let label = hardcases::runner::case_solver(case, solver).label();
    let safe = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    let dir = root.join(format!("{}__{}", safe(&case.name), safe(&label)));
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("--record-unconverged: cannot create {}", dir.display()))?;
    let source = format!("kneader hardcases: case {} with {label}", case.name);
    let mut rec = Recorder::new(&dir, 1, &source)?;
    let r = hardcases::run_case_recording(case, solver, budget, Some(&mut rec));
    rec.finish()?;
    Ok(r)
}

/// Run the suite (with `--slurm DIR` the dispatcher calls [`super::slurm::hardcases`] instead).
pub fn run(args: Args) -> Result<()> {
    args.slurm.refuse_without_slurm()?;
    let kinds = kinds(&args)?;
    if let Some(b) = args.time_budget
        && !(b.is_finite() && b > 0.0)
    {
        bail!("--time-budget: {b} must be a positive number of seconds");
    }
    let cases_dir = cases_dir(&args)?;
    let mut inputs = vec![super::apart::Input::new("--cases", &cases_dir)];
    if let Some(r) = &args.record_unconverged {
        super::apart::check(
            "--record-unconverged",
            r,
            &[super::apart::Input::new("--cases", &cases_dir)],
        )?;
        inputs.push(super::apart::Input::new("--record-unconverged", r));
    }
    super::apart::check("--out", &args.out, &inputs)?;
    let cases = select_cases(&cases_dir, args.size, &args.only)?;
    let total = cases.len() * kinds.len();
    let range = match &args.runs {
        Some(s) => crate::experiment::parse_runs(s, total)?,
        None => 0..total,
    };
    let solvers: Vec<String> = kinds.iter().map(SolverSpec::label).collect();
    let budget = args
        .time_budget
        .map_or("none".to_string(), |b| format!("{b} s per run"));
    let header = format!(
        "Command: `kneader hardcases --size {} --solvers {}{}` (cases from `{}`, time budget {budget}).",
        args.size.key(),
        solvers.join(","),
        args.time_budget
            .map_or(String::new(), |b| format!(" --time-budget {b}")),
        cases_dir.display()
    );
    let suite = parts::Suite {
        size: args.size.key().into(),
        solvers: solvers.clone(),
        only: args.only.clone(),
        cases: cases_dir.clone(),
        time_budget: args.time_budget,
        runs: total,
        header: header.clone(),
    };
    let dir = AtomicDir::create(&args.out)?;
    // Rows are appended (and flushed) as runs finish, so an interrupted suite leaves the rows
    // done so far in the partial directory.
    let csv_path = dir.file("hardcases.csv");
    let mut csv = csv::Writer::from_path(&csv_path)
        .with_context(|| format!("cannot create {}", csv_path.display()))?;
    csv.write_record(report::CSV_COLUMNS)?;
    csv.flush()?;
    let csv = std::sync::Mutex::new(csv);
    let list: Vec<usize> = (0..total).collect();
    let jobs = Jobs {
        list: &list,
        range: range.clone(),
        done: &|_| false,
        name: &|i| i.to_string(),
        units: &|_| 1,
        unit_name: "runs",
    };
    // One run at a time: the runs are timed against their budgets.
    let opts = BatchOptions {
        threads: Some(1),
        quiet: args.quiet,
    };
    let outcome = batch::run(&jobs, &opts, |&i, p| -> Result<CaseResult> {
        let r = match &args.record_unconverged {
            None => hardcases::run_one(&cases, &kinds, args.time_budget, i),
            Some(root) => run_recording(root, &cases, &kinds, args.time_budget, i)?,
        };
        let verdict = if r.passed { "pass" } else { "FAIL" };
        if !args.quiet {
            p.println(&format!(
                "{} {} {verdict} ({:.1} s)",
                r.case, r.solver, r.stats.time_s
            ));
        }
        p.advance(1);
        let mut csv = csv.lock().expect("no panic while writing");
        csv.write_record(report::csv_row(&r))
            .and_then(|_| csv.flush().map_err(csv::Error::from))
            .context("cannot write hardcases.csv")?;
        Ok(r)
    })?;
    if !outcome.failed.is_empty() {
        bail!("{}", outcome.failures());
    }
    drop(csv);
    let results: Vec<CaseResult> = outcome.finished.into_iter().map(|(_, r)| r).collect();
    let md_header = if range.len() == total {
        header
    } else {
        format!(
            "{header} Runs {}..{} of the {total} of the suite (merge the parts with `kneader aggregate`).",
            range.start, range.end
        )
    };
    std::fs::write(
        dir.file("hardcases.md"),
        report::markdown(&results, &cases, &md_header),
    )
    .context("cannot write hardcases.md")?;
    let passed = results.iter().filter(|r| r.passed).count();
    let n = results.len();
    parts::write(
        dir.path(),
        &parts::Part {
            suite,
            start: range.start,
            end: range.end,
            results,
        },
    )?;
    let out = dir.commit()?;
    println!(
        "{passed} of {n} runs passed; wrote {}/hardcases.csv and hardcases.md",
        out.display()
    );
    Ok(())
}
