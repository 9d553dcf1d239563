//! Newton against NSGS on recorded problems, one line per (problem, solver): status, iterations,
//! shared residuals, the sum of the normal impulses (a quick check that two solvers found the
//! same answer), time. A development diagnostic for `notes/newton.md`.
//!
//! ```text
//! cargo run --release -p ccp-solvers --example newton_probe -- REC/step_*.ccp
//! ```
//!
//! A `step_N.warm.csv` beside each problem is used as the warm start when present. Environment:
//! `VERBOSE` (print Newton's detail), `MI=K` (Newton's factorisation budget), `TOL=T` (Newton's
//! tolerance, default 1e-10; the labels keep "1e-10"), `NOFB` (no fallback attempts), `FB_ABOVE=X` (`fallback_above`),
//! `EXACT_FROM`, `GMRES`, `POLISH_AFTER`, `SLIP_TOL`, `PROXIMAL`, `AC_WEIGHT`,
//! `PRESOLVE` (`presolve_tol`), `PRESOLVE_SWEEPS`, `PRETOL` (`presolve_to_tol`), `START_POLISH` (the settings of those names),
//! `REUSE` (one Newton for all files, in their order), `WORST` (print Newton's six contacts with the largest exact-law error), `NO_DELASSUS`
//! (skip the Delassus form), `FROM_NSGS=TOL` / `FROM_CLARABEL` (start from their solution). Malformed
//! input panics with the reason (a diagnostic, not a tool).

use ccp_solvers::io::read_problem_file;
use ccp_solvers::newton::{Newton, NewtonSettings};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Solver, residuals};

fn warm(path: &str, n: usize) -> Vec<[f64; 3]> {
    // Only native files have a warm start beside them (a Siconos file has none).
    let Some(stem) = path.strip_suffix(".ccp") else {
        return vec![[0.0; 3]; n];
    };
    let side = std::path::PathBuf::from(format!("{stem}.warm.csv"));
    if !side.exists() {
        return vec![[0.0; 3]; n];
    }
    ccp_solvers::io::read_warm(&side, n).unwrap_or_else(|e| panic!("{e}"))
}

fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    let verbose = std::env::var("VERBOSE").is_ok();
    let mut newton = NewtonSettings::default();
    if let Ok(m) = std::env::var("MI") {
        newton.max_iter = m.parse().expect("MI: a count");
    }
    if let Ok(m) = std::env::var("EXACT_FROM") {
        newton.exact_from = m.parse().expect("EXACT_FROM: a number");
    }
    if let Ok(m) = std::env::var("GMRES") {
        newton.gmres_iterations = m.parse().expect("GMRES: a count");
    }
    if let Ok(m) = std::env::var("POLISH_AFTER") {
        newton.polish_after = m.parse().expect("POLISH_AFTER: a number");
    }
    if let Ok(m) = std::env::var("FB_ABOVE") {
        newton.fallback_above = m.parse().expect("FB_ABOVE: a number");
    }
    if std::env::var("NOFB").is_ok() {
        newton.fallback = false;
    }
    if let Ok(m) = std::env::var("TOL") {
        newton.tol = m.parse().expect("TOL: a number");
    }
    if let Ok(m) = std::env::var("AC_WEIGHT") {
        newton.ac_weight = m.parse().expect("AC_WEIGHT: a number");
    }
    if let Ok(m) = std::env::var("PRESOLVE") {
        newton.presolve_tol = m.parse().expect("PRESOLVE: a number");
    }
    if let Ok(m) = std::env::var("PRESOLVE_SWEEPS") {
        newton.presolve_sweeps = m.parse().expect("PRESOLVE_SWEEPS: a count");
    }
    if std::env::var("PRETOL").is_ok() {
        newton.presolve_to_tol = true;
    }
    if let Ok(m) = std::env::var("START_POLISH") {
        newton.start_polish = m.parse().expect("START_POLISH: a count");
    }
    if let Ok(m) = std::env::var("PROXIMAL") {
        newton.proximal = m.parse().expect("PROXIMAL: a number");
    }
    if let Ok(m) = std::env::var("PIVOTS") {
        newton.pivots = m.parse().expect("PIVOTS: a count");
    }
    if std::env::var("COLD").is_ok() {
        newton.warm_start = false;
    }
    if let Ok(m) = std::env::var("SLIP_TOL") {
        newton.slip_tol = m.parse().expect("SLIP_TOL: a number");
    }
    // One Newton for all files in their order (`REUSE`): what it keeps between solves (the
    // symbolic analyses of its last KKT patterns) is then reused as in a time stepper.
    let reuse = std::env::var("REUSE").is_ok();
    let mut shared = Newton::new(newton.clone());
    for f in &files {
        let (p, _, _) = read_problem_file(f, None).expect("problem");
        let mut r0 = warm(f, p.len());
        if let Ok(t) = std::env::var("FROM_NSGS") {
            let mut c = Nsgs::new(NsgsSettings {
                tol: t.parse().unwrap(),
                focus: 3,
                max_iter: 100000,
                ..Default::default()
            });
            let i = c.solve(&p, &mut r0).unwrap();
            let res = residuals(&p, &r0);
            println!(
                "nsgs start: {} {} exact {:.2e} max {:.2e} t={:.4}",
                i.status, i.inner_iterations, res.exact, res.exact_max, i.time_s
            );
        }
        if std::env::var("FROM_CLARABEL").is_ok() {
            let mut c =
                ccp_solvers::clarabel::Clarabel::new(ccp_solvers::clarabel::ClarabelSettings {
                    tol: 1e-10,
                    ..Default::default()
                });
            let i = c.solve(&p, &mut r0).unwrap();
            let res = residuals(&p, &r0);
            println!(
                "clarabel start: {} exact {:.2e} max {:.2e}",
                i.status, res.exact, res.exact_max
            );
        }
        let mut fresh = Newton::new(newton.clone());
        let mut delassus = Newton::new(newton.clone());
        let own = if reuse { &mut shared } else { &mut fresh };
        let mut solvers: Vec<(String, Box<dyn Solver + '_>)> = vec![
            (
                "nsgs-f3@1e-4".into(),
                Box::new(Nsgs::new(NsgsSettings {
                    tol: 1e-4,
                    focus: 3,
                    ..Default::default()
                })),
            ),
            ("newton@1e-10".into(), Box::new(Form(own, false))),
            (
                "newton-delassus@1e-10".into(),
                Box::new(Form(&mut delassus, true)),
            ),
        ];
        if std::env::var("NO_DELASSUS").is_ok() {
            solvers.pop();
        }
        for (name, s) in solvers.iter_mut() {
            let mut r = r0.clone();
            let info = s.solve(&p, &mut r).expect("solve");
            let res = residuals(&p, &r);
            let sum_rn: f64 = r.iter().map(|x| x[0]).sum();
            let size = |v: &[[f64; 3]]| v.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            let (r0s, rs) = (size(&r0), size(&r));
            let r0res = residuals(&p, &r0);
            if std::env::var("WORST").is_ok() && name.starts_with("newton") {
                let u = p.velocities(&r);
                let mut e: Vec<(f64, usize)> = (0..p.len())
                    .map(|a| {
                        let m = ccp_solvers::cone::natural_map(&p.laws[a], r[a], u[a], true);
                        ((m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt(), a)
                    })
                    .collect();
                e.sort_by(|x, y| y.0.total_cmp(&x.0));
                for &(v, a) in e.iter().take(6) {
                    let l = &p.laws[a];
                    println!(
                        "  worst a={a} |e|={v:.2e} mu={} mu_r={} coh={:.2e} r={:?} u={:?}",
                        l.mu, l.mu_r, l.cohesion, r[a], u[a]
                    );
                }
            }
            println!(
                "{f} {name:18} nc={} {:10} it={:5} inner={:5} exact={:.2e} max={:.2e} sum_rn={sum_rn:.6e} t={:.4}s start={:.2e} max|r|={rs:.2e} start max|r|={r0s:.2e} pen_vel={:.2e} {}",
                p.len(),
                info.status.as_str(),
                info.iterations,
                info.inner_iterations,
                res.exact,
                res.exact_max,
                info.time_s,
                r0res.exact.max(r0res.exact_max),
                res.max_penetration_velocity,
                if verbose { info.detail.as_str() } else { "" }
            );
        }
    }
    if reuse {
        let (hits, misses) = shared.symbolic_reuse();
        println!("REUSE: symbolic analyses reused {hits}, computed {misses}");
    }
}

/// A Newton lent for one file's solve (the shared one with `REUSE`), on the problem as read
/// (`false`) or on its Delassus form (`true`, to exercise the face-space system).
struct Form<'a>(&'a mut Newton, bool);

impl Solver for Form<'_> {
    fn name(&self) -> String {
        self.0.name()
    }
    fn solve(
        &mut self,
        p: &ccp_solvers::Ccp,
        r: &mut [[f64; 3]],
    ) -> Result<ccp_solvers::SolveInfo, ccp_solvers::SolveError> {
        if self.1 {
            self.0.solve(&p.to_delassus(), r)
        } else {
            self.0.solve(p, r)
        }
    }
    fn tol(&self) -> f64 {
        self.0.tol()
    }
    fn set_tol(&mut self, tol: f64) {
        self.0.set_tol(tol)
    }
}
