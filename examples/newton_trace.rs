//! Residual against factorisations of Newton solves: the figure of `notes/newton.md`, "Residual
//! histories".
//!
//! `cargo run --release --example newton_trace -- OUT_STEM [--tol T] [--hybrid] [--flat K] FILE.ccp ...`
//!
//! Each problem file is solved once by `newton` (default settings, or `newton-hybrid`'s with
//! `--hybrid`; tolerance `T`, default 1e-10; `--flat K` sets `flat_window`) from the warm start named in its `meta warm_start` line (zero without one), with
//! the solver's residual history recorded (`Newton::traced`). Writes `OUT_STEM.csv` (problem, final
//! status, attempt, factorisations counted over the attempts, phase, residual) and `OUT_STEM.svg` /
//! `.png`: the shared residual `max(exact, exact_max)` of every iterate against the
//! factorisations spent so far, one curve per problem, the active-set iterates as dots and the
//! pivots as crosses; each fallback attempt continues its curve from where the last ended.

use ccp_solvers::Solver;
use ccp_solvers::io::read_problem_file;
use ccp_solvers::newton::{Newton, NewtonSettings, Phase, TracePoint};
use kneader::compare::record::read_warm;
use kneader::plot::stress::PALETTE;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One solved problem: its name, final status and the history with cumulative factorisations.
struct Curve {
    name: String,
    status: String,
    /// (attempt, factorisations over all attempts, phase, residual) per iterate.
    points: Vec<(usize, usize, Phase, f64)>,
}

fn cumulative(trace: &[TracePoint]) -> Vec<(usize, usize, Phase, f64)> {
    let (mut offset, mut attempt, mut last) = (0, 0, 0);
    trace
        .iter()
        .map(|p| {
            if p.attempt != attempt {
                offset += last;
                attempt = p.attempt;
            }
            last = p.factorizations;
            (
                p.attempt,
                offset + p.factorizations,
                p.phase,
                p.residual.max(FLOOR),
            )
        })
        .collect()
}

const FLOOR: f64 = 1e-17;

fn solve(path: &Path, settings: &NewtonSettings) -> Result<Curve, String> {
    let (p, meta, _) = read_problem_file(path, None).map_err(|e| e.to_string())?;
    let mut r = match meta.extra.iter().find(|(k, _)| k == "warm_start") {
        Some((_, f)) => read_warm(&path.with_file_name(f), p.len()).map_err(|e| e.to_string())?,
        None => vec![[0.0; 3]; p.len()],
    };
    let mut newton = Newton::traced(settings.clone());
    let info = newton.solve(&p, &mut r).map_err(|e| e.to_string())?;
    let name = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let parent = path
        .parent()
        .and_then(|d| d.file_name())
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    Ok(Curve {
        name: format!("{parent}/{name}"),
        status: info.status.as_str().to_string(),
        points: cumulative(newton.trace.as_deref().unwrap_or(&[])),
    })
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    curves: &[Curve],
    tol: f64,
) -> Result<(), kneader::plot::DrawError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let xmax = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let ymax = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.3))
        .fold(tol, f64::max)
        * 3.0;
    let ymin = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.3))
        .fold(tol, f64::min)
        / 3.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "newton: shared residual of every iterate",
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..xmax * 1.02, (ymin..ymax).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("numeric factorisations (all attempts)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_desc("max(exact, exact_max)")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    let grey = ShapeStyle {
        color: BLACK.mix(0.5),
        filled: false,
        stroke_width: 1,
    };
    chart.draw_series(DashedLineSeries::new(
        vec![(0.0, tol), (xmax * 1.02, tol)],
        6,
        4,
        grey,
    ))?;
    for (k, c) in curves.iter().enumerate() {
        let p = PALETTE[k % PALETTE.len()];
        let col = RGBColor(p.0, p.1, p.2);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: true,
            stroke_width: 2,
        };
        chart
            .draw_series(LineSeries::new(
                c.points.iter().map(|q| (q.1 as f64, q.3)),
                style,
            ))?
            .label(format!("{} ({})", c.name, c.status))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        chart.draw_series(
            c.points
                .iter()
                .filter(|q| q.2 == Phase::ActiveSet)
                .map(|q| Circle::new((q.1 as f64, q.3), 3, style)),
        )?;
        chart.draw_series(
            c.points
                .iter()
                .filter(|q| q.2 == Phase::Pivot)
                .map(|q| Cross::new((q.1 as f64, q.3), 5, style)),
        )?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()?;
    Ok(root.present()?)
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: newton_trace OUT_STEM [--tol T] [--hybrid] [--flat K] FILE.ccp ...";
    if args.is_empty() {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let stem = PathBuf::from(args.remove(0));
    let mut settings = NewtonSettings::default();
    let fail = |msg: &str| -> ! {
        eprintln!("newton_trace: {msg}");
        std::process::exit(2);
    };
    while args.first().is_some_and(|a| a.starts_with("--")) {
        let opt = args.remove(0);
        match opt.as_str() {
            "--hybrid" => {
                settings.presolve_tol = ccp_solvers::newton::HYBRID_PRESOLVE_TOL;
                settings.start_polish = ccp_solvers::newton::HYBRID_START_POLISH;
            }
            "--tol" => {
                settings.tol = match args.first().and_then(|t| t.parse::<f64>().ok()) {
                    Some(t) if t > 0.0 && t.is_finite() => t,
                    _ => fail("--tol needs a finite number > 0"),
                };
                args.remove(0);
            }
            "--flat" => {
                settings.flat_window = match args.first().and_then(|t| t.parse::<usize>().ok()) {
                    Some(k) => k,
                    None => fail("--flat needs a whole number of factorisations (0: off)"),
                };
                args.remove(0);
            }
            _ => fail(&format!("unknown option {opt}; {usage}")),
        }
    }
    if let Err(e) = settings.validate() {
        fail(&e.to_string());
    }
    let tol = settings.tol;
    if args.is_empty() {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let mut curves = Vec::new();
    for f in &args {
        match solve(Path::new(f), &settings) {
            Ok(c) => curves.push(c),
            Err(e) => {
                eprintln!("newton_trace: {f}: {e}");
                std::process::exit(1);
            }
        }
    }
    let mut csv = String::from("problem,status,attempt,factorizations,phase,residual\n");
    for c in &curves {
        for q in &c.points {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{:e}",
                c.name,
                c.status,
                q.0,
                q.1,
                q.2.as_str(),
                q.3
            );
        }
    }
    let out = |ext: &str| stem.with_extension(ext);
    let written = std::fs::write(out("csv"), csv)
        .map_err(|e| e.to_string())
        .and_then(|()| {
            draw(
                SVGBackend::new(&out("svg"), (1000, 640)).into_drawing_area(),
                &curves,
                tol,
            )
            .map_err(|e| e.to_string())
        })
        .and_then(|()| {
            draw(
                BitMapBackend::new(&out("png"), (1000, 640)).into_drawing_area(),
                &curves,
                tol,
            )
            .map_err(|e| e.to_string())
        });
    if let Err(e) = written {
        eprintln!("newton_trace: writing {}: {e}", stem.display());
        std::process::exit(1);
    }
    for c in &curves {
        let last = c.points.last().map_or(f64::NAN, |q| q.3);
        println!(
            "{}: {} after {} factorisations, last iterate {:.2e}",
            c.name,
            c.status,
            c.points.last().map_or(0, |q| q.1),
            last
        );
    }
}
