//! `kneader compare`: every solver variant at every tolerance on every recorded problem
//! (see [`crate::compare`]), optionally beside Siconos.
//!
//! ```text
//! kneader compare --problems DIR [--solvers nsgs,clarabel,clarabel-relaxed] [--variants none|all]
//!                 [--tols 1e-2,1e-4,1e-6,1e-8,1e-10] [--repeats 3] [--siconos] --out DIR2
//! ```
//!
//! ```text
//! kneader compare --kneading STATE --periods K --solvers V1,V2 --tols T1,T2 --out DIR2
//! ```
//!
//! measures whole kneading periods instead ([`crate::compare::periods`]: `periods.csv`,
//! `summary.md`, `periods_work_precision.{svg,png}`; the directory keeps finished runs).
//!
//! Output directory (atomic): `results.csv` (columns [`crate::compare::COLUMNS`]),
//! `summary.md` (medians per variant and tolerance), `work_precision.{svg,png}` (time vs
//! residual_exact), and with `--siconos`: Siconos's rows in `results.csv`, `siconos.csv`
//! (Siconos vs kneader's cold NSGS tuned to the same error, with the speed-up), the exported
//! `.dat` files under `siconos/`, and `work_precision_siconos.{svg,png}` (time vs siconos_error).

use crate::compare::record::load_dir;
use crate::compare::siconos::{self, DEFAULT_PYTHON, Siconos};
use crate::compare::{Row, median, plot, rows_csv, summary_table, variants, work_precision};
use crate::experiment::batch::{self, BatchOptions, Jobs};
use crate::output::AtomicDir;
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `kneader compare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Directory of recorded problems (index.csv from `kneader record`, or *.ccp / *.dat files).
    #[arg(long, required_unless_present_any = ["scaling", "scaling_one", "kneading"])]
    pub problems: Option<PathBuf>,
    /// Scaling study instead: comma-separated prepared state directories (e.g. N = 250 ... 16000
    /// at nu = 0.42), each measured in a child process (peak RSS per N).
    #[arg(long, conflicts_with = "problems")]
    pub scaling: Option<String>,
    /// Speed against error on a kneading segment of this prepared state instead (variants as
    /// given in --solvers, --variants ignored; see `crate::compare::kneading`); with --periods,
    /// whole kneading periods per variant and tolerance (`crate::compare::periods`).
    #[arg(long, conflicts_with_all = ["problems", "scaling"])]
    pub kneading: Option<PathBuf>,
    /// --kneading: steps of the segment (count).
    #[arg(long, default_value_t = 400)]
    pub steps: u64,
    /// --kneading: steps kneaded (with each solver) before the measured segment (count).
    #[arg(long, default_value_t = 0)]
    pub skip: u64,
    /// --kneading: reference run VARIANT:TOL (the tightest exact-law setting).
    #[arg(long, default_value = "clarabel:1e-9")]
    pub reference: String,
    /// --kneading: membrane stiffness of the walls (units F_c/r; 0 = rigid walls); default:
    /// knead's (1e6).
    #[arg(long, allow_negative_numbers = true)]
    pub wall_stiffness: Option<f64>,
    /// --kneading: discretisation of the cohesion barrier (energy, time-in-range,
    /// start-of-step); default: knead's (energy).
    #[arg(long)]
    pub cohesion_rule: Option<crate::engine::cohesion::CohesionRule>,
    /// --kneading: whole kneading periods per run instead of a segment against a reference
    /// (count; each variant x tolerance kneads the state this many periods, one run after the
    /// other; see `crate::compare::periods`). Needs --solvers and --tols.
    #[arg(long)]
    pub periods: Option<usize>,
    /// --kneading --periods: time step (units 1/|eps_dot|), rounded down to the kneading grid;
    /// default: knead's.
    #[arg(long, default_value_t = crate::knead::DEFAULT_DT, allow_negative_numbers = true)]
    pub dt: f64,
    /// --kneading --periods: iteration cap of every variant (count; NSGS sweeps, Newton
    /// iterations); default: each solver's.
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// --kneading --periods: yield force of the walls (units F_c; 0 = walls do not yield), as
    /// in `kneader knead --wall-yield`.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub wall_yield: f64,
    /// --kneading --periods: ten-fold tolerance tightenings of knead's overlap guard per step
    /// (count; 0 = the bare solver).
    #[arg(long, default_value_t = crate::knead::guard::DEFAULT_LEVELS)]
    pub guard_levels: usize,
    /// --kneading --periods: overlap budget per step (units of r), of the guard and of the
    /// verdict on the largest overlap.
    #[arg(long, default_value_t = crate::knead::guard::DEFAULT_OVERLAP_BUDGET, allow_negative_numbers = true)]
    pub overlap_budget: f64,
    /// Kneading steps before the scaling measurement (their median step time is reported).
    #[arg(long, default_value_t = 20)]
    pub scaling_skip: u64,
    /// --scaling: solver variants with their tolerances, VARIANT:TOL comma separated (e.g.
    /// newton:1e-10,nsgs-f3:1e-4).
    #[arg(long, default_value = crate::compare::scaling::DEFAULT_SOLVERS)]
    pub scaling_solvers: String,
    /// Internal: measure one state and print CSV lines (used by --scaling).
    #[arg(long, hide = true)]
    pub scaling_one: Option<PathBuf>,
    /// Solver variants, comma separated (registry names, or names with modifiers).
    #[arg(long, default_value = "nsgs,clarabel,clarabel-relaxed", help = format!(
        "Solver variants, comma separated (kinds: {}; or kinds with modifiers: nsgs-cold, nsgs-random, nsgs-w1.3, clarabel-dual, clarabel-primal-faer, clarabel-relaxed-dual, newton-hybrid, ...)",
        super::solver_help::names()
    ))]
    pub solvers: String,
    /// none (default): the variants exactly as given in --solvers; all: each plain kind in
    /// --solvers stands for its registry variant set (e.g. nsgs: nsgs, nsgs-cold, nsgs-random,
    /// nsgs-w1.3).
    #[arg(long, default_value = "none", value_parser = ["all", "none"])]
    pub variants: String,
    /// Tolerances, comma separated (dimensionless).
    #[arg(
        long,
        default_value = "1e-2,1e-4,1e-6,1e-8,1e-10",
        allow_negative_numbers = true
    )]
    pub tols: String,
    /// Timed repeats per solve (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Also run Siconos's NSGS on the same problems (skipped with a message if not installed).
    #[arg(long)]
    pub siconos: bool,
    /// Python interpreter with python3-siconos.
    #[arg(long, default_value = DEFAULT_PYTHON)]
    pub siconos_python: PathBuf,
    /// siconos_solve.py; default: the repository's copy.
    #[arg(long)]
    pub siconos_script: Option<PathBuf>,
    /// Iteration cap of the NSGS runs compared with Siconos (both sides; count).
    #[arg(long, default_value_t = 10_000)]
    pub siconos_max_iter: usize,
    /// Output directory (replaced atomically).
    #[arg(long, required_unless_present = "scaling_one")]
    pub out: Option<PathBuf>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Parse a comma list of positive tolerances.
pub fn parse_tols(s: &str) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    for t in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => v.push(x),
            _ => bail!("--tols: '{t}' is not a positive number"),
        }
    }
    if v.is_empty() {
        bail!("--tols: empty list");
    }
    Ok(v)
}

/// `--scaling`: one child process per state (one after the other: they are timed), then the
/// fitted exponents.
fn run_scaling(a: &Args, list: &str) -> Result<()> {
    use crate::compare::scaling::{COLUMNS, ScalingRow, loglog_slope, parse_solvers};
    let out = a.out.clone().context("--out is required")?;
    // Checked here, before any child runs, so a bad list is one error and not one per state.
    let solvers = parse_solvers(&a.scaling_solvers)?;
    let exe = std::env::current_exe().context("cannot find the kneader executable")?;
    let states: Vec<&str> = list
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    let jobs = Jobs {
        list: &states,
        range: 0..states.len(),
        done: &|_| false,
        name: &|d| format!("scaling {d}"),
        units: &|_| 1,
        unit_name: "states",
    };
    let opts = BatchOptions {
        threads: Some(1),
        quiet: a.quiet,
    };
    let outcome = batch::run(&jobs, &opts, |d, p| -> Result<Vec<ScalingRow>> {
        if !a.quiet {
            p.println(&format!("kneader compare --scaling: {d}"));
        }
        let o = std::process::Command::new(&exe)
            .args([
                "compare",
                "--scaling-one",
                d,
                "--scaling-skip",
                &a.scaling_skip.to_string(),
                "--scaling-solvers",
                &a.scaling_solvers,
            ])
            .output()
            .context("cannot run the child process")?;
        if !o.status.success() {
            bail!("{}", String::from_utf8_lossy(&o.stderr).trim());
        }
        p.advance(1);
        Ok(ScalingRow::parse(&String::from_utf8_lossy(&o.stdout))?)
    })?;
    if !outcome.failed.is_empty() {
        bail!("{}", outcome.failures());
    }
    let rows: Vec<ScalingRow> = outcome.finished.into_iter().flat_map(|(_, r)| r).collect();
    let mut md = String::from(
        "# kneader compare --scaling\n\n| quantity | exponent (time ~ N^p, least squares over N) |\n|---|---|\n",
    );
    // The first row of each state carries its step and sweep times and (so far) its RSS.
    let mut firsts: Vec<&ScalingRow> = Vec::new();
    for r in &rows {
        if !firsts.iter().any(|x| x.discs == r.discs) {
            firsts.push(r);
        }
    }
    let slope = |rs: &[&ScalingRow], y: fn(&ScalingRow) -> f64| {
        let n: Vec<f64> = rs.iter().map(|r| r.discs as f64).collect();
        loglog_slope(&n, &rs.iter().map(|r| y(r)).collect::<Vec<_>>())
    };
    let _ = writeln!(
        md,
        "| time per step (NSGS, kneading tol) | {:.3} |",
        slope(&firsts, |r| r.step_s)
    );
    let _ = writeln!(
        md,
        "| NSGS time per sweep | {:.3} |",
        slope(&firsts, |r| r.sweep_s)
    );
    for (s, tol) in &solvers {
        let label = crate::compare::variants::parse_variant(s, *tol)?.label();
        let g: Vec<&ScalingRow> = rows
            .iter()
            .filter(|r| r.solver == label && r.tol == *tol)
            .collect();
        let _ = writeln!(
            md,
            "| {s} solve at {tol:e} | {:.3} |",
            slope(&g, |r| r.time_s)
        );
    }
    let _ = writeln!(
        md,
        "| peak RSS | {:.3} |",
        slope(&firsts, |r| r.peak_rss_mb)
    );
    let lines: Vec<String> = rows.iter().map(ScalingRow::line).collect();
    let dir = AtomicDir::create(&out)?;
    crate::output::write_atomic(
        &dir.file("scaling.csv"),
        format!("{COLUMNS}\n{}\n", lines.join("\n")).as_bytes(),
    )?;
    crate::output::write_atomic(&dir.file("scaling.md"), md.as_bytes())?;
    let fin = dir.commit()?;
    eprintln!(
        "kneader compare --scaling: {} lines -> {}",
        lines.len(),
        fin.display()
    );
    Ok(())
}

/// Refuse the options that do not apply to the mode chosen (--problems, --kneading, --scaling).
fn check_mode_options(a: &Args, m: &clap::ArgMatches) -> Result<()> {
    use super::refuse_given;
    const KNEADING: &[&str] = &[
        "steps",
        "skip",
        "reference",
        "wall_stiffness",
        "cohesion_rule",
    ];
    // Options of the whole-period study only, and those of the segment study only.
    const PERIODS: &[&str] = &[
        "periods",
        "dt",
        "max_iter",
        "wall_yield",
        "guard_levels",
        "overlap_budget",
    ];
    const SEGMENT: &[&str] = &["steps", "skip", "reference"];
    const SCALING: &[&str] = &["scaling_skip", "scaling_solvers"];
    const PROBLEMS: &[&str] = &["variants", "repeats", "siconos"];
    const SICONOS: &[&str] = &["siconos_python", "siconos_script", "siconos_max_iter"];
    if a.scaling_one.is_some() {
        return Ok(());
    }
    if a.scaling.is_some() {
        refuse_given(m, KNEADING, "--kneading only")?;
        refuse_given(m, &PERIODS[..1], "--kneading only")?;
        refuse_given(m, &PERIODS[1..], "--kneading --periods only")?;
        refuse_given(m, PROBLEMS, "--problems only")?;
        refuse_given(m, SICONOS, "--problems with --siconos only")?;
        refuse_given(
            m,
            &["solvers", "tols"],
            "--problems and --kneading; --scaling takes --scaling-solvers VARIANT:TOL,...",
        )?;
    } else if a.kneading.is_some() {
        refuse_given(m, SCALING, "--scaling only")?;
        refuse_given(
            m,
            PROBLEMS,
            "--problems only (--kneading runs the variants as given)",
        )?;
        refuse_given(m, SICONOS, "--problems with --siconos only")?;
        if a.periods.is_some() {
            refuse_given(
                m,
                SEGMENT,
                "--kneading without --periods (a segment against a reference run; whole chaotic periods have no step-wise reference)",
            )?;
            // Whole periods are dear: no default grid of three solvers at five tolerances.
            for (id, flag) in [("solvers", "--solvers"), ("tols", "--tols")] {
                if m.value_source(id) != Some(clap::parser::ValueSource::CommandLine) {
                    bail!(
                        "--kneading --periods needs {flag} (each variant x tolerance kneads whole periods: no default list)"
                    );
                }
            }
        } else {
            refuse_given(m, &PERIODS[1..], "--kneading --periods only")?;
        }
    } else {
        refuse_given(m, KNEADING, "--kneading only")?;
        refuse_given(m, &PERIODS[..1], "--kneading only")?;
        refuse_given(m, &PERIODS[1..], "--kneading --periods only")?;
        refuse_given(m, SCALING, "--scaling only")?;
        if !a.siconos {
            refuse_given(m, SICONOS, "--siconos only")?;
        }
    }
    Ok(())
}

/// Run `kneader compare`.
pub fn run(a: Args, m: &clap::ArgMatches) -> Result<()> {
    check_mode_options(&a, m)?;
    if let Some(d) = &a.scaling_one {
        let solvers = crate::compare::scaling::parse_solvers(&a.scaling_solvers)?;
        let rows = crate::compare::scaling::measure(d, a.scaling_skip, &solvers)?;
        for r in rows {
            println!("{}", r.line());
        }
        return Ok(());
    }
    if let Some(out) = &a.out {
        let states: Vec<PathBuf> = a
            .scaling
            .iter()
            .flat_map(|l| l.split(',').map(str::trim).filter(|s| !s.is_empty()))
            .map(PathBuf::from)
            .collect();
        let mut inputs: Vec<super::apart::Input> = states
            .iter()
            .map(|s| super::apart::Input::new("--scaling", s))
            .collect();
        for (flag, p) in [
            ("--problems", &a.problems),
            ("--kneading", &a.kneading),
            ("--siconos-script", &a.siconos_script),
        ] {
            if let Some(p) = p {
                inputs.push(super::apart::Input::new(flag, p));
            }
        }
        super::apart::check("--out", out, &inputs)?;
    }
    if let Some(list) = &a.scaling {
        return run_scaling(&a, list);
    }
    if let (Some(d), Some(periods)) = (&a.kneading, a.periods) {
        let out = a.out.clone().context("--out is required")?;
        let o = crate::compare::periods::Options {
            init: d.clone(),
            solvers: variants::expand(&a.solvers, false).context("--solvers")?,
            tols: parse_tols(&a.tols)?,
            periods,
            dt: a.dt,
            max_iter: a.max_iter,
            wall_stiffness: a.wall_stiffness,
            wall_yield: a.wall_yield,
            cohesion_rule: a.cohesion_rule,
            guard_levels: a.guard_levels,
            overlap_budget: a.overlap_budget,
            quiet: a.quiet,
        };
        return Ok(crate::compare::periods::run_cli(&o, &out)?);
    }
    if let Some(d) = &a.kneading {
        let out = a.out.clone().context("--out is required")?;
        let k = crate::compare::kneading::Options {
            init: d.clone(),
            solvers: a.solvers.clone(),
            tols: parse_tols(&a.tols)?,
            steps: a.steps,
            skip: a.skip,
            reference: a.reference.clone(),
            wall_stiffness: a.wall_stiffness,
            cohesion_rule: a.cohesion_rule,
            quiet: a.quiet,
        };
        return Ok(crate::compare::kneading::run_cli(&k, &out)?);
    }
    let problems_dir = a.problems.clone().context("--problems is required")?;
    let out = a.out.clone().context("--out is required")?;
    let tols = parse_tols(&a.tols)?;
    let names = variants::expand(&a.solvers, a.variants == "all").context("--solvers")?;
    if a.repeats == 0 {
        bail!("--repeats must be at least 1");
    }
    let problems = load_dir(&problems_dir)?;
    let sic = Siconos {
        python: a.siconos_python.clone(),
        script: a
            .siconos_script
            .clone()
            .unwrap_or_else(siconos::default_script),
    };
    let sic_ok = if a.siconos {
        match sic.check() {
            Ok(()) => true,
            Err(why) => {
                eprintln!("kneader compare: Siconos SKIPPED: {why}");
                false
            }
        }
    } else {
        false
    };
    let dir = AtomicDir::create(&out)?;
    let quiet = a.quiet;
    let mut rows = work_precision(&problems, &names, &tols, a.repeats, |k, n, r| {
        if !quiet {
            eprintln!(
                "[{k}/{n}] {} {} tol {:e}: {} it {} res {:.2e} {:.3e} s",
                r.problem, r.solver, r.tol, r.status, r.iterations, r.residual_exact, r.time_s
            );
        }
    })?;

    let mut md = String::new();
    let _ = writeln!(md, "# kneader compare\n");
    let _ = writeln!(
        md,
        "- problems: `{}` ({} problems, {}..{} contacts)",
        problems_dir.display(),
        problems.len(),
        problems.iter().map(|p| p.ccp.len()).min().unwrap_or(0),
        problems.iter().map(|p| p.ccp.len()).max().unwrap_or(0)
    );
    let _ = writeln!(
        md,
        "- variants: {}; tolerances: {}; {} timed repeats (median)",
        names.join(", "),
        a.tols,
        a.repeats
    );

    if sic_ok {
        let sdir = dir.file("siconos");
        std::fs::create_dir_all(&sdir)?;
        let mut table = String::from(
            "problem,contacts,dimension,tol,siconos_solver,siconos_status,siconos_iterations,siconos_error,siconos_own_error,siconos_time_s,\
             kneader_tol,kneader_iterations,kneader_siconos_error,kneader_time_s,speedup,per_sweep_speedup\n",
        );
        let mut speedups: Vec<(f64, f64)> = Vec::new();
        for p in &problems {
            let (file, d) = siconos::export(p, &sdir)?;
            for &t in &tols {
                let run = siconos::run(
                    &sic,
                    &file,
                    d,
                    p.ccp.len(),
                    t,
                    a.siconos_max_iter,
                    a.repeats,
                )?;
                let srow = siconos::row_of(p, t, &run, a.repeats);
                let m =
                    siconos::matched_nsgs(p, t, srow.siconos_error, a.siconos_max_iter, a.repeats);
                let (kt, ki, ke, ktime, sp, sps) = match &m {
                    Some((k, ktol)) => {
                        let sp = srow.time_s / k.time_s;
                        let sps = (srow.time_s / srow.iterations.max(1) as f64)
                            / (k.time_s / k.iterations.max(1) as f64);
                        speedups.push((sp, t));
                        (
                            format!("{ktol:e}"),
                            k.iterations.to_string(),
                            format!("{:e}", k.siconos_error),
                            format!("{:e}", k.time_s),
                            format!("{sp:.3}"),
                            format!("{sps:.3}"),
                        )
                    }
                    None => Default::default(),
                };
                if !quiet {
                    eprintln!(
                        "siconos {} tol {t:e}: {} it, error {:.2e}, {:.3e} s; kneader {} s -> speed-up {}",
                        p.name, srow.iterations, srow.siconos_error, srow.time_s, ktime, sp
                    );
                }
                let _ = writeln!(
                    table,
                    "{},{},{d},{t:e},{},{},{},{:e},{:e},{:e},{kt},{ki},{ke},{ktime},{sp},{sps}",
                    p.name,
                    p.ccp.len(),
                    run.solver,
                    srow.status,
                    srow.iterations,
                    srow.siconos_error,
                    run.error,
                    srow.time_s
                );
                rows.push(srow);
                if let Some((k, _)) = m {
                    rows.push(k);
                }
            }
        }
        crate::output::write_atomic(&dir.file("siconos.csv"), table.as_bytes())?;
        let sp: Vec<f64> = speedups.iter().map(|s| s.0).collect();
        let _ = writeln!(
            md,
            "- Siconos: kneader cold NSGS to the same siconos_error is {:.2}x faster (median over {} problem x tol; min {:.2}, max {:.2}); see siconos.csv",
            median(&sp),
            sp.len(),
            sp.iter().copied().fold(f64::NAN, f64::min),
            sp.iter().copied().fold(f64::NAN, f64::max)
        );
        let sc = plot::curves(
            &rows
                .iter()
                .filter(|r| {
                    r.solver.starts_with("siconos")
                        || r.solver == "nsgs-cold@siconos-error"
                        || r.solver == "nsgs-cold"
                })
                .cloned()
                .collect::<Vec<Row>>(),
            |r| r.siconos_error,
        );
        plot::write(
            &dir.file("work_precision_siconos"),
            "kneader vs Siconos NSGS (median, IQR over problems)",
            "siconos_error",
            "time per solve (s)",
            &sc,
        )?;
    } else if a.siconos {
        let _ = writeln!(md, "- Siconos: SKIPPED (not installed)");
    }
    let statuses = {
        let mut s: Vec<String> = rows.iter().map(|r| r.status.clone()).collect();
        s.sort();
        s.dedup();
        s
    };
    let _ = writeln!(md, "- statuses seen: {}\n", statuses.join(", "));
    md.push_str(&variants::legend(&names));
    md.push_str(&summary_table(&rows));
    crate::output::write_atomic(&dir.file("results.csv"), rows_csv(&rows).as_bytes())?;
    crate::output::write_atomic(&dir.file("summary.md"), md.as_bytes())?;
    let wp: Vec<Row> = rows
        .iter()
        .filter(|r| !r.solver.contains('@'))
        .cloned()
        .collect();
    plot::write(
        &dir.file("work_precision"),
        "work-precision (median, IQR over problems)",
        "residual_exact",
        "time per solve (s)",
        &plot::curves(&wp, |r| r.residual_exact),
    )?;
    let fin = dir.commit()?;
    eprintln!(
        "kneader compare: {} solves -> {}",
        rows.len(),
        fin.display()
    );
    Ok(())
}
