//! The `kneader` command line: one subcommand per module.

use clap::parser::ValueSource;
use clap::{ArgMatches, CommandFactory, FromArgMatches, Parser, Subcommand};

pub mod aggregate;
pub mod apart;
pub mod compare;
pub mod exit;
pub mod experiment;
pub mod hardcases;
pub mod knead;
pub mod numerics;
pub mod prepare;
pub mod record;
pub mod run;
pub mod slurm;
pub mod slurm_args;
pub mod solve;
pub mod solver_help;
pub mod view_opts;
pub mod vtk;

/// Contact dynamics of cohesive powders on the kneading benchmark (the `about` names the
/// registry's solver families: [`solver_help::about`]).
#[derive(Parser, Debug)]
#[command(
    name = "kneader",
    version,
    about = solver_help::about(),
    long_about = None,
    propagate_version = true
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scene file (TOML) and write series.csv, final.csv and summary.md to a directory.
    Run(run::Args),
    /// Solve one problem file (native or Siconos) and print one CSV line of results.
    Solve(solve::Args),
    /// Grow a ballistic deposit or DLA cluster and precompact it to a volume fraction.
    Prepare(prepare::Args),
    /// Knead a prepared state at constant volume and write the stress time series.
    Knead(knead::Args),
    /// The kneading experiment: both preparations, R runs each, statistics, verdicts, figures.
    Experiment(Box<experiment::Args>),
    /// Merge folders computed separately (--runs subsets of an experiment, limit study or hard-case suite) and report.
    Aggregate(aggregate::Args),
    /// The numerical error of an experiment's verdicts: its runs against references that knead the same compacted states with tighter numerics.
    Numerics(numerics::Args),
    /// Run the numerical-stability suite (hard cases) with every solver; write hardcases.csv/.md.
    Hardcases(hardcases::Args),
    /// Run a scene or knead a prepared state and write every K-th step's problem to a directory.
    Record(record::Args),
    /// Compare solver variants and tolerances on recorded problems (optionally beside Siconos).
    Compare(compare::Args),
    /// Write a saved state (state.csv, box.csv, contacts.csv) as VTK files for ParaView.
    Vtk(vtk::Args),
}

/// Refuse the options among `ids` (clap ids, i.e. field names) that were given on the command
/// line although they do not apply: `what` says what they apply to (e.g. "--init only").
pub(crate) fn refuse_given(m: &ArgMatches, ids: &[&str], what: &str) -> anyhow::Result<()> {
    for id in ids {
        if m.value_source(id) == Some(ValueSource::CommandLine) {
            anyhow::bail!("--{} applies to {what}", id.replace('_', "-"));
        }
    }
    Ok(())
}

/// Parse the command line and run; errors are printed on one line by `main`.
pub fn main() -> anyhow::Result<()> {
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let sub = matches
        .subcommand()
        .map(|(_, m)| m.clone())
        .unwrap_or_default();
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Prepare(a) => prepare::run(a),
        Command::Knead(a) => knead::run(a),
        Command::Experiment(a) => match a.slurm.slurm.clone() {
            Some(dir) => slurm::experiment(&a, &dir),
            None => experiment::run(*a),
        },
        Command::Aggregate(a) => aggregate::run(a),
        Command::Numerics(a) => numerics::run(a),
        Command::Hardcases(a) => match a.slurm.slurm.clone() {
            Some(dir) => slurm::hardcases(&a, &dir),
            None => hardcases::run(a),
        },
        Command::Record(a) => record::run(a, &sub),
        Command::Compare(a) => compare::run(a, &sub),
        Command::Vtk(a) => vtk::run(a),
    }
}
