//! `kneader solve`: solve one problem file (native `kneader-ccp` or Siconos `.dat`) with one
//! solver and print one CSV header line and one data line.
//!
//! Columns: `solver,tol,status,iterations,residual_exact,residual_relaxed,siconos_error,time_s,
//! inner_iterations,contacts,rows,max_penetration_velocity,warm_start,detail`. The residuals are
//! [`ccp_solvers::residuals`] of the returned impulses, computed outside the solver, so every
//! solver is judged alike; `siconos_error` is Siconos's own error formula for the problem class
//! (fc2d: `÷ max(‖r‖, ‖u‖, ‖q‖)`, rolling fc2d: `÷ ‖q‖`; checked against Siconos 4.4, see
//! `notes/problem-files.md`). A solve that does not converge is reported by its `status` and by
//! the exit code of that status ([`super::exit`]: 3 `max_iter`, 4 `stalled`, 5
//! `numerical_failure`, 6 `infeasible`), the line still printed; unreadable input or invalid
//! settings are a one-line error and exit code 1.
//!
//! Names mean what they mean in `kneader compare`: `nsgs` starts from the recorded warm start
//! (the `meta warm_start FILE` sidecar that `kneader record` writes beside each problem),
//! `nsgs-cold` from zero. `--warm-start zero|FILE` overrides the start; the `warm_start`
//! column says which was used (`recorded`, `zero`, `file`).
//!
//! `--solution FILE` writes `contact,row,r,u` with one line per row the contact carries (row
//! 0 = n, 1 = t, 2 = r; for Siconos files the row index is Siconos's), `r` the shifted impulse
//! r̃ and `u = W r̃ + q`, at full precision (shortest round-trip form).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use ccp_solvers::clarabel::{Form, LinearSolver};
use ccp_solvers::io::{Format, Meta, read_problem_file, read_warm};
use ccp_solvers::{Ccp, SolverSpec, residuals};

/// Problem file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// Native `kneader-ccp` text format.
    Native,
    /// Siconos `.dat` (FrictionContactProblem d = 2, RollingFrictionContactProblem d = 3).
    Siconos,
}

/// Arguments of `kneader solve`.
#[derive(clap::Args, Debug)]
#[command(after_help = super::exit::HELP)]
pub struct Args {
    /// Problem file (native `kneader-ccp` or Siconos `.dat`).
    #[arg(long)]
    pub problem: PathBuf,
    /// File format; default: guessed from the content (native magic line or a leading number).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Solver: a registry name or a variant of one (help text: [`super::solver_help::solver`]).
    #[arg(
        long,
        default_value = "nsgs",
        help = super::solver_help::solver("nsgs-sym, clarabel-dual-faer, newton-face, ...")
    )]
    pub solver: SolverSpec,
    /// Tolerance (dimensionless): NSGS max-norm exact residual, Clarabel exact-law residual target.
    #[arg(long, default_value_t = 1e-8, allow_negative_numbers = true)]
    pub tol: f64,
    /// Iteration cap (NSGS sweeps, or Clarabel interior-point iterations per QP; count); default: the solver's.
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// Starting impulses: `recorded` (the problem's warm-start sidecar, as `kneader compare`
    /// uses it; zero if the problem names none), `zero`, or a warm-start CSV FILE
    /// (`contact,r_n,r_t,r_r`). Solvers that start cold (nsgs-cold, clarabel) ignore it.
    #[arg(long, value_name = "recorded|zero|FILE", default_value = "recorded")]
    pub warm_start: String,
    /// Clarabel QP form: auto (primal for Jacobian-form problems, dual for Siconos/Delassus), primal, dual; default: the variant's (auto).
    #[arg(long)]
    pub form: Option<Form>,
    /// Clarabel sparse LDLᵀ backend: qdldl or faer; default: the variant's (qdldl).
    #[arg(long)]
    pub linear_solver: Option<LinearSolver>,
    /// Also write the solution as CSV `contact,row,r,u` (present rows only, full precision).
    #[arg(long)]
    pub solution: Option<PathBuf>,
}

/// Header of the output line.
pub const HEADER: &str = "solver,tol,status,iterations,residual_exact,residual_relaxed,siconos_error,time_s,\
inner_iterations,contacts,rows,max_penetration_velocity,warm_start,detail";

/// Run `kneader solve`.
pub fn run(args: Args) -> Result<()> {
    let format = args.format.map(|f| match f {
        FormatArg::Native => Format::Native,
        FormatArg::Siconos => Format::Siconos,
    });
    if let Some(s) = &args.solution {
        super::apart::check(
            "--solution",
            s,
            &[super::apart::Input::new("--problem", &args.problem)],
        )?;
    }
    let is_clarabel = matches!(args.solver, SolverSpec::Clarabel(_));
    for (flag, given) in [
        ("--form", args.form.is_some()),
        ("--linear-solver", args.linear_solver.is_some()),
    ] {
        if given && !is_clarabel {
            anyhow::bail!(
                "{flag} applies to clarabel and clarabel-relaxed only, not to --solver {}",
                args.solver.label()
            );
        }
    }
    let (p, meta, _format) = read_problem_file(&args.problem, format)?;
    let mut cfg = args.solver.clone().with_tol(args.tol);
    if let Some(m) = args.max_iter {
        cfg = cfg.with_max_iter(m);
    }
    if let SolverSpec::Clarabel(c) = &mut cfg {
        c.form = args.form.unwrap_or(c.form);
        c.linear_solver = args.linear_solver.unwrap_or(c.linear_solver);
    }
    let mut solver = cfg.build().context("invalid solver settings")?;
    let (mut r, warm) = start_impulses(&args, &meta, p.len())?;
    let info = solver
        .solve(&p, &mut r)
        .with_context(|| format!("{} cannot solve {}", cfg.label(), args.problem.display()))?;
    let res = residuals(&p, &r);
    if let Some(path) = &args.solution {
        write_solution(path, &p, &r)?;
    }
    let detail = info.detail.replace([',', '\n'], ";");
    let line = format!(
        "{},{:e},{},{},{:e},{:e},{:e},{:e},{},{},{},{:e},{},{}",
        cfg.label(),
        args.tol,
        info.status,
        info.iterations,
        res.exact,
        res.relaxed,
        res.siconos,
        info.time_s,
        info.inner_iterations,
        p.len(),
        p.row_count(),
        res.max_penetration_velocity,
        warm,
        detail
    );
    let mut out = std::io::stdout().lock();
    writeln!(out, "{HEADER}\n{line}")?;
    drop(out);
    match super::exit::of_status(info.status) {
        0 => Ok(()),
        code => Err(super::exit::Untrusted {
            code,
            message: format!(
                "solve: {} ended {} at residual {:.3e} (tol {:e}; exit code {code})",
                cfg.label(),
                info.status,
                res.exact,
                args.tol
            ),
        }
        .into()),
    }
}

/// The starting impulses of `--warm-start` and the `warm_start` column's word for them.
fn start_impulses(args: &Args, meta: &Meta, n: usize) -> Result<(Vec<[f64; 3]>, &'static str)> {
    let zero = || vec![[0.0; 3]; n];
    match args.warm_start.as_str() {
        "zero" => Ok((zero(), "zero")),
        "recorded" => {
            let warm = crate::compare::record::recorded_warm(&args.problem, meta, n).with_context(
                || {
                    format!(
                        "--problem {}: its recorded warm start",
                        args.problem.display()
                    )
                },
            )?;
            Ok(match warm {
                Some(r) => (r, "recorded"),
                None => (zero(), "zero"),
            })
        }
        file => {
            let r = read_warm(std::path::Path::new(file), n)
                .with_context(|| format!("--warm-start {file}"))?;
            Ok((r, "file"))
        }
    }
}

/// Write `contact,row,r,u` for every present row.
fn write_solution(path: &std::path::Path, p: &Ccp, r: &[[f64; 3]]) -> Result<()> {
    let u = p.velocities(r);
    let mut s = String::from("contact,row,r,u\n");
    for (a, law) in p.laws.iter().enumerate() {
        for k in 0..3 {
            if law.rows.has(k) {
                s.push_str(&format!("{a},{k},{:e},{:e}\n", r[a][k], u[a][k]));
            }
        }
    }
    crate::output::write_atomic(path, s.as_bytes())?;
    Ok(())
}
