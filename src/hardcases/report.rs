//! `hardcases.csv` and `hardcases.md`.
//!
//! CSV: one row per (case, solver), columns [`CSV_COLUMNS`]. `check_*` describe the worst check
//! of the case (the one closest to, or furthest beyond, failing); `checks` lists all of them;
//! the status columns count steps per solver status; `failure` says why a run ended early.

use super::case::CaseInstance;
use super::runner::{CaseResult, CheckResult};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// `hardcases.csv` could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The file could not be created.
    #[error("cannot create {}", .path.display())]
    Create {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: csv::Error,
    },
    /// A row could not be written (the CSV writer's message names the reason).
    #[error(transparent)]
    Write(#[from] csv::Error),
    /// The file could not be flushed (the operating system's reason).
    #[error(transparent)]
    Flush(#[from] std::io::Error),
}

/// CSV header.
pub const CSV_COLUMNS: [&str; 25] = [
    "case",
    "solver",
    "passed",
    "check_value",
    "check_target",
    "check_tol",
    "steps",
    "iterations_mean",
    "iterations_max",
    "residual_max",
    "max_penetration",
    "energy_drift",
    "time_s",
    "converged",
    "max_iter",
    "numerical_failure",
    "infeasible",
    "stalled",
    "check",
    "check_op",
    "checks",
    "inner_iterations_mean",
    "first_unconverged",
    "failure",
    "metrics",
];

/// Full-precision number (shortest round-trip form).
fn num(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else {
        format!("{x:e}")
    }
}

/// Short form for tables.
fn short(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.4}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{x:.3e}")
    }
}

fn check_text(c: &CheckResult) -> String {
    let verdict = if c.passed { "ok" } else { "FAIL" };
    let note = if c.note.is_empty() {
        String::new()
    } else {
        format!(" [{}]", c.note)
    };
    format!(
        "{}: {} {} {} ± {} {verdict}{note}",
        c.name,
        num(c.value),
        c.op.symbol(),
        num(c.target),
        num(c.tol)
    )
}

fn metrics_text(r: &CaseResult) -> String {
    r.metrics
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join("; ")
}

/// One CSV row.
pub fn csv_row(r: &CaseResult) -> Vec<String> {
    let s = &r.stats;
    let w = r.worst();
    let f = |g: fn(&CheckResult) -> f64| w.map_or("NaN".into(), |c| num(g(c)));
    let mut row = vec![
        r.case.clone(),
        r.solver.clone(),
        r.passed.to_string(),
        f(|c| c.value),
        f(|c| c.target),
        f(|c| c.tol),
        s.steps.to_string(),
        num(s.iterations_mean()),
        s.iterations_max.to_string(),
        num(s.residual_max),
        num(s.max_penetration),
        num(s.energy_drift),
        num(s.time_s),
    ];
    row.extend(s.status_counts.iter().map(|c| c.to_string()));
    row.push(w.map_or(String::new(), |c| c.name.clone()));
    row.push(w.map_or(String::new(), |c| c.op.symbol().to_string()));
    row.push(
        r.checks
            .iter()
            .map(check_text)
            .collect::<Vec<_>>()
            .join("; "),
    );
    row.push(num(s.inner_mean()));
    row.push(s.first_unconverged.clone().unwrap_or_default());
    row.push(r.failure.clone().unwrap_or_default());
    row.push(metrics_text(r));
    row
}

/// Write `hardcases.csv`.
pub fn write_csv(path: &Path, results: &[CaseResult]) -> Result<(), ReportError> {
    let mut w = csv::Writer::from_path(path).map_err(|source| ReportError::Create {
        path: path.to_path_buf(),
        source,
    })?;
    w.write_record(CSV_COLUMNS)?;
    for r in results {
        w.write_record(csv_row(r))?;
    }
    w.flush()?;
    Ok(())
}

/// Passed / total runs per case (variants grouped) and solver, naming the failing variants.
pub fn summary(results: &[CaseResult]) -> String {
    use std::collections::BTreeMap;
    let mut solvers: Vec<String> = Vec::new();
    let mut order: Vec<String> = Vec::new();
    let mut cells: BTreeMap<(String, String), (usize, usize, Vec<String>)> = BTreeMap::new();
    for r in results {
        let (base, variant) = match r.case.split_once('/') {
            Some((b, v)) => (b.to_string(), v.to_string()),
            None => (r.case.clone(), String::new()),
        };
        if !solvers.contains(&r.solver) {
            solvers.push(r.solver.clone());
        }
        if !order.contains(&base) {
            order.push(base.clone());
        }
        let e = cells.entry((base, r.solver.clone())).or_default();
        e.1 += 1;
        if r.passed {
            e.0 += 1;
        } else if !variant.is_empty() {
            e.2.push(variant);
        }
    }
    let mut s = format!(
        "| case | {} |\n|---|{}\n",
        solvers.join(" | "),
        "---|".repeat(solvers.len())
    );
    for b in &order {
        let row: Vec<String> = solvers
            .iter()
            .map(|k| match cells.get(&(b.clone(), k.clone())) {
                None => "—".into(),
                Some((p, n, f)) if f.is_empty() => format!("{p}/{n}"),
                Some((p, n, f)) => format!("{p}/{n} (fail: {})", f.join(", ")),
            })
            .collect();
        let _ = writeln!(s, "| {b} | {} |", row.join(" | "));
    }
    s
}

/// The markdown report: a summary, a table of all runs, then per-case notes.
pub fn markdown(results: &[CaseResult], cases: &[CaseInstance], header: &str) -> String {
    let mut s = String::new();
    let passed = results.iter().filter(|r| r.passed).count();
    let _ = writeln!(
        s,
        "# Hard cases\n\n{header}\n\n**{passed} of {} runs passed.**\n",
        results.len()
    );
    s.push_str(&summary(results));
    s.push_str("\n## All runs\n\n");
    s.push_str("| case | solver | verdict | worst check: value vs target ± tol | steps | iter mean / max | residual max | max penetration | energy drift | time s | statuses (conv/max_iter/fail/infeas/stalled) |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in results {
        let st = &r.stats;
        let verdict = if r.passed { "pass" } else { "**FAIL**" };
        let mut chk = r.worst().map_or("—".into(), |c| {
            format!(
                "{}: {} {} {} ± {}",
                c.name,
                short(c.value),
                c.op.symbol(),
                short(c.target),
                short(c.tol)
            )
        });
        if r.failure.is_some() {
            chk.push_str(" (run ended early, see notes)");
        }
        let counts = st
            .status_counts
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join("/");
        let steps = if st.steps < st.steps_requested {
            format!("{} of {}", st.steps, st.steps_requested)
        } else {
            st.steps.to_string()
        };
        let _ = writeln!(
            s,
            "| {} | {} | {verdict} | {chk} | {steps} | {} / {} | {} | {} | {} | {} | {counts} |",
            r.case,
            r.solver,
            short(st.iterations_mean()),
            st.iterations_max,
            short(st.residual_max),
            short(st.max_penetration),
            short(st.energy_drift),
            short(st.time_s),
        );
    }
    s.push_str("\n## Notes per case\n");
    let mut seen = std::collections::BTreeSet::new();
    for c in cases {
        let base = c.name.split('/').next().unwrap_or(&c.name).to_string();
        let rs: Vec<&CaseResult> = results.iter().filter(|r| r.case == c.name).collect();
        if rs.is_empty() {
            continue;
        }
        if seen.insert(base.clone()) {
            let _ = writeln!(
                s,
                "\n### {base}\n\n{}\n",
                if c.description.is_empty() {
                    "(no description)"
                } else {
                    &c.description
                }
            );
        }
        for r in rs {
            let _ = writeln!(
                s,
                "- `{}` with {}: {}",
                r.case,
                r.solver,
                if r.passed { "pass" } else { "FAIL" }
            );
            for ch in &r.checks {
                let _ = writeln!(s, "  - {}", check_text(ch));
            }
            if let Some(f) = &r.failure {
                let _ = writeln!(s, "  - run ended early: {f}");
            }
            if let Some(u) = &r.stats.first_unconverged {
                let _ = writeln!(s, "  - first unconverged step: {u}");
            }
            let m = metrics_text(r);
            if !m.is_empty() {
                let _ = writeln!(s, "  - {m}");
            }
        }
    }
    s
}
