//! `kneader numerics`: the numerical error of an experiment's verdicts, measured on paired
//! ensembles ([`crate::experiment::analysis::measure`]): the base experiment against
//! references that knead its compacted states with tighter numerics.
//!
//! ```text
//! kneader experiment --preset quick --out BASE
//! kneader experiment --preset quick --knead-solver nsgs-f3-c10-p0.003 --knead-tol 1e-6 --out TOL
//! kneader experiment --preset quick --knead-dt 1e-4 --out DT
//! kneader numerics BASE --reference TOL --reference DT
//! ```
//!
//! An ensemble that accumulates across sittings (the paper preset) is measured with
//! `--partial` on the runs finished so far, against references that may knead fewer periods:
//!
//! ```text
//! kneader experiment --preset paper --periods 3 --knead-dt 1e-4 --runs 40..43 --out DT
//! kneader numerics notes/paper --reference DT --partial --out notes/numerics/paper
//! kneader aggregate notes/paper --out notes/paper --records --partial   # verdicts with the errors
//! ```

use anyhow::{Result, bail};
use std::path::PathBuf;

/// Arguments of `kneader numerics`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The base experiment (finished): the production settings whose error is measured.
    pub base: PathBuf,
    /// A finished reference experiment: the base's settings with --knead-dt, --knead-solver or
    /// --knead-tol tighter (repeat for several; their errors add).
    #[arg(long = "reference", required = true)]
    pub references: Vec<PathBuf>,
    /// Where to write numerics.toml, numerics.md and figures/numerics_nu*.{svg,png} (default:
    /// the base folder, whose summary.md is then rewritten with the errors).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Use the runs finished so far in the base and the references (at least one per nu and
    /// preparation), paired by run id; the base's summary.md is then not rewritten (`kneader
    /// aggregate --partial` reads the errors from numerics.toml).
    #[arg(long)]
    pub partial: bool,
}

/// Run `kneader numerics`.
pub fn run(a: Args) -> Result<()> {
    for d in std::iter::once(&a.base).chain(&a.references) {
        if !d.join("experiment.toml").is_file() {
            bail!(
                "{}: not an experiment folder (no experiment.toml)",
                d.display()
            );
        }
    }
    let out = a.out.clone().unwrap_or_else(|| a.base.clone());
    let refs: Vec<&std::path::Path> = a.references.iter().map(|p| p.as_path()).collect();
    let f = crate::experiment::analysis::measure(&a.base, &refs, &out, a.partial)?;
    let cfg = crate::experiment::Config::read(&a.base)?;
    let verdicts = if a.partial {
        let groups = crate::experiment::analysis::load_with(&cfg, &a.base, true)?;
        crate::experiment::analysis::verdicts_with(&cfg, &groups, &f.total)
    } else if out == a.base {
        // The base's own report, rewritten with the errors.
        crate::experiment::analysis::analyze(&cfg, &a.base)?
    } else {
        let groups = crate::experiment::analysis::load(&cfg, &a.base)?;
        crate::experiment::analysis::verdicts_with(&cfg, &groups, &f.total)
    };
    println!(
        "kneader numerics: {} ({}) -> {}",
        f.total.source,
        f.total.pairs_text(),
        out.join("numerics.md").display()
    );
    for v in &verdicts {
        println!(
            "  {}: numerical error {}; {}",
            v.claim,
            v.numerical_error(),
            v.outcome()
        );
    }
    Ok(())
}
