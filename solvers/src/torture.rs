//! Solver torture: random CCPs with **planted solutions**, by problem class, and a runner that
//! judges every solver on them the same way (issue 18; table in `notes/reliability.md`).
//!
//! # Planting a solution
//!
//! Bodies, masses and Jacobian rows are drawn first (the crate's conventions, as in
//! [`crate::testing`]). Then every contact gets a **state** and a pair `(r̃_α, u_α)` that
//! satisfies the exact law `K ∋ r̃ ⊥ û ∈ K*` in that state:
//!
//! - open: `r̃ = 0`, `u_n > 0`, `u_t`, `u_r` arbitrary;
//! - closed: `u_n = 0`, `r̃_n > 0` (or `= 0`: grazing), and per tangential / rolling row with
//!   coefficient `μ_k`: stick `u_k = 0`, `|r_k| < μ_k r̃_n`; slide ± `u_k ≷ 0`, `r_k = ∓μ_k r̃_n`
//!   (with `μ_k = 0`: `r_k = 0`, `u_k` arbitrary).
//!
//! With free velocities `v_free` drawn at random, `v = v_free + M⁻¹ Hᵀ r̃` and the gap term
//! `b = u − H v`, the problem's `q = H v_free + b = u − W r̃`: `r̃` solves it exactly (up to
//! the round-off of `q`; its residual is reported as the planted level). The Delassus form is
//! the same problem assembled by [`Ccp::to_delassus`].
//!
//! # Classes
//!
//! [`Class`]: well-scaled mixtures (all states, rolling, cohesion), only open/stick contacts
//! (where the relaxed law has the same solution), only sliding, badly scaled (mass ratios up
//! to 1e6; per-contact row scaling `10^±4`, which spans W entries over 1e-8 … 1e8 and keeps the
//! cones, since `K` and `K*` are invariant under a positive scaling of a contact's rows), and
//! degenerate (μ = 0, zero Jacobian rows, duplicated contacts, hyperstatic = singular W,
//! grazing contacts with `r̃_n = u_n = 0`).
//!
//! # Judging
//!
//! [`run_one`] calls a solver inside `catch_unwind` and classifies the outcome ([`Outcome`]):
//! `Converged` is only a pass if the external residual the solver claims to meet
//! ([`Claim`]) is below its tolerance; any other status is an honest non-convergence if the
//! impulses are finite; a panic, an `Err` on a valid problem, NaN impulses, or a false
//! `Converged` are violations. Adding a solver to the runs is one line in [`solvers`].

use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::admm::{Admm, AdmmSettings};
use crate::apgd::{Apgd, ApgdSettings};
use crate::clarabel::{Clarabel, ClarabelSettings};
use crate::newton::{Newton, NewtonSettings};
use crate::nsgs::{Nsgs, NsgsSettings};
use crate::problem::{Ccp, ContactLaw, DOF, JacobianOp, N, Operator, R, Rows, T};
use crate::rng::SplitMix64;
use crate::{Solver, Status, residuals};

/// A problem class of the torture runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Class {
    /// Every state, rows N/NT/NR/NTR, cohesion on half the contacts; well scaled.
    Mixed,
    /// Only open and sticking contacts (the relaxed law has the same solution).
    StickOpen,
    /// Every closed contact slides (and rolls, where it has a rolling row).
    Sliding,
    /// Every contact NTR, rolling rows in every state.
    Rolling,
    /// Inverse masses spanning 1e-3 … 1e3 (mass ratios up to 1e6).
    MassRatio,
    /// Rows of each contact scaled by 10^U(−4, 4): W entries over 1e-8 … 1e8.
    Scaled,
    /// μ = μ_R = 0 on every contact (rows still present on half of them).
    Frictionless,
    /// A third of the contacts have a zero tangential and/or rolling Jacobian row.
    ZeroRows,
    /// Every other contact is an exact copy of the previous one (singular W).
    Duplicates,
    /// Three movable bodies, many contacts: more rows than degrees of freedom (singular W).
    Hyperstatic,
    /// Closed contacts at the boundary: `r̃_n = 0` and `u_n = 0`.
    Grazing,
}

impl Class {
    /// Every class, in table order.
    pub const ALL: [Class; 11] = [
        Class::Mixed,
        Class::StickOpen,
        Class::Sliding,
        Class::Rolling,
        Class::MassRatio,
        Class::Scaled,
        Class::Frictionless,
        Class::ZeroRows,
        Class::Duplicates,
        Class::Hyperstatic,
        Class::Grazing,
    ];

    /// Stable name (table rows).
    pub fn as_str(self) -> &'static str {
        match self {
            Class::Mixed => "mixed",
            Class::StickOpen => "stick-open",
            Class::Sliding => "sliding",
            Class::Rolling => "rolling",
            Class::MassRatio => "mass-ratio-1e6",
            Class::Scaled => "scaled-1e-8..1e8",
            Class::Frictionless => "mu=0",
            Class::ZeroRows => "zero-rows",
            Class::Duplicates => "duplicates",
            Class::Hyperstatic => "hyperstatic",
            Class::Grazing => "grazing",
        }
    }
}

/// A problem with its planted solution.
#[derive(Clone, Debug)]
pub struct Planted {
    /// The problem (Jacobian form).
    pub ccp: Ccp,
    /// The planted impulses r̃.
    pub r: Vec<[f64; 3]>,
    /// Exact-law residual of the planted impulses (round-off level).
    pub residual: f64,
}

fn uniform(g: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * g.unit()
}

fn sign(g: &mut SplitMix64) -> f64 {
    if g.below(2) == 0 { -1.0 } else { 1.0 }
}

/// Contact state of one row: 0 stick, 1 slide +, 2 slide −.
fn row_state(g: &mut SplitMix64, class: Class) -> u8 {
    match class {
        Class::StickOpen => 0,
        Class::Sliding => 1 + g.below(2) as u8,
        _ => g.below(3) as u8,
    }
}

/// Generate a problem of `class` with a planted solution, deterministic in `seed`.
pub fn generate(class: Class, seed: u64) -> Planted {
    let mut g = SplitMix64(seed ^ 0x7047_5552_4500 ^ ((class as u64) << 48));
    let (nbodies, ncontacts) = match class {
        Class::Hyperstatic => (4, 6 + g.below(10)),
        _ => (4 + g.below(9), 3 + g.below(18)),
    };
    // Body 0 is kinematic (a wall); the others movable discs.
    let mut j = JacobianOp::default();
    let mut radius = vec![0.0; nbodies];
    for b in 0..nbodies {
        if b == 0 {
            j.inv_mass.extend([0.0; 3]);
        } else {
            let r = uniform(&mut g, 0.5, 1.5);
            radius[b] = r;
            let m = std::f64::consts::PI * r * r;
            let s = if class == Class::MassRatio {
                10f64.powf(uniform(&mut g, -3.0, 3.0))
            } else {
                1.0
            };
            j.inv_mass.extend([s / m, s / m, s / (0.5 * m * r * r)]);
        }
        for _ in 0..DOF {
            j.v_free.push(uniform(&mut g, -1.0, 1.0));
        }
    }
    let mut laws = Vec::with_capacity(ncontacts);
    let mut r_planted = Vec::with_capacity(ncontacts);
    let mut u_planted = Vec::with_capacity(ncontacts);
    for a in 0..ncontacts {
        if class == Class::Duplicates && a % 2 == 1 {
            // An exact copy of the previous contact: same rows, same u; its own r̃ consistent
            // with the shared state.
            let (law, h, bodies, u) =
                (laws[a - 1], j.jac[a - 1], j.bodies[a - 1], u_planted[a - 1]);
            let prev: [f64; 3] = r_planted[a - 1];
            let split = uniform(&mut g, 0.2, 0.8);
            laws.push(law);
            j.jac.push(h);
            j.bodies.push(bodies);
            j.b.push([0.0; 3]);
            u_planted.push(u);
            // Split the previous impulse between the two copies: both stay in the cone and in
            // their state (a cone is closed under positive scaling), the sum acts as before.
            let r_prev = prev.map(|x| x * split);
            r_planted[a - 1] = r_prev;
            r_planted.push(prev.map(|x| x * (1.0 - split)));
            continue;
        }
        let bi = g.below(nbodies);
        let mut bj = g.below(nbodies - 1);
        if bj >= bi {
            bj += 1;
        }
        let rows = match class {
            Class::Rolling => Rows::NTR,
            Class::StickOpen | Class::Sliding => [Rows::NT, Rows::NTR][g.below(2)],
            Class::Frictionless => [Rows::N, Rows::NT, Rows::NR, Rows::NTR][g.below(4)],
            _ => [Rows::N, Rows::NT, Rows::NR, Rows::NTR][g.below(4)],
        };
        let (mu, mu_r) = if class == Class::Frictionless {
            (0.0, 0.0)
        } else {
            (
                if rows.has_t() {
                    uniform(&mut g, 0.1, 0.8)
                } else {
                    0.0
                },
                if rows.has_r() {
                    uniform(&mut g, 0.02, 0.3)
                } else {
                    0.0
                },
            )
        };
        let cohesion = if class == Class::Mixed && a % 2 == 0 {
            uniform(&mut g, 0.0, 0.5)
        } else {
            0.0
        };
        laws.push(ContactLaw {
            rows,
            mu,
            mu_r,
            cohesion,
            cap: f64::INFINITY,
        });
        let th = uniform(&mut g, 0.0, std::f64::consts::TAU);
        let (nx, ny) = (th.cos(), th.sin());
        let (tx, ty) = (-ny, nx);
        let (ri, rj) = (radius[bi], radius[bj]);
        let mut h = [[0.0; 6]; 3];
        h[N] = [-nx, -ny, 0.0, nx, ny, 0.0];
        if rows.has_t() {
            h[T] = [-tx, -ty, -ri, tx, ty, -rj];
        }
        if rows.has_r() {
            h[R] = [0.0, 0.0, -1.0, 0.0, 0.0, 1.0];
        }
        if class == Class::ZeroRows && a % 3 == 0 {
            h[T] = [0.0; 6];
            if g.below(2) == 0 {
                h[R] = [0.0; 6];
            }
        }
        // The planted state.
        let open = class != Class::Sliding && class != Class::Grazing && g.below(4) == 0;
        let (r, u) = if open {
            (
                [0.0; 3],
                [
                    uniform(&mut g, 0.1, 1.0),
                    uniform(&mut g, -1.0, 1.0) * rows.mask()[T],
                    uniform(&mut g, -1.0, 1.0) * rows.mask()[R],
                ],
            )
        } else {
            let rn = if class == Class::Grazing && g.below(2) == 0 {
                0.0
            } else {
                uniform(&mut g, 0.1, 1.0)
            };
            let mut r = [rn, 0.0, 0.0];
            let mut u = [0.0; 3];
            for (k, muk) in [(T, mu), (R, mu_r)] {
                if !rows.has(k) {
                    continue;
                }
                if muk == 0.0 {
                    u[k] = uniform(&mut g, -1.0, 1.0);
                    continue;
                }
                match row_state(&mut g, class) {
                    0 => r[k] = sign(&mut g) * muk * rn * uniform(&mut g, 0.0, 0.9),
                    1 => {
                        r[k] = -muk * rn;
                        u[k] = uniform(&mut g, 0.1, 1.0);
                    }
                    _ => {
                        r[k] = muk * rn;
                        u[k] = -uniform(&mut g, 0.1, 1.0);
                    }
                }
                if rn == 0.0 {
                    // Grazing: a sliding velocity with zero impulse is still consistent.
                    r[k] = 0.0;
                }
            }
            (r, u)
        };
        j.bodies.push([bi as u32, bj as u32]);
        j.jac.push(h);
        j.b.push([0.0; 3]);
        r_planted.push(r);
        u_planted.push(u);
    }
    // Badly scaled: every row of contact a times d_a (cone-preserving), r̃ / d_a, u · d_a.
    if class == Class::Scaled {
        for a in 0..ncontacts {
            let d = 10f64.powf(uniform(&mut g, -4.0, 4.0));
            for row in &mut j.jac[a] {
                for x in row.iter_mut() {
                    *x *= d;
                }
            }
            r_planted[a] = r_planted[a].map(|x| x / d);
            u_planted[a] = u_planted[a].map(|x| x * d);
        }
    }
    let mut p = Ccp {
        laws,
        op: Operator::Jacobian(j),
    };
    // b = u − H v with v = v_free + M⁻¹ Hᵀ r̃: then q = u − W r̃.
    let v = p.body_velocities(&r_planted).expect("jacobian form");
    let Operator::Jacobian(j) = &mut p.op else {
        unreachable!()
    };
    for a in 0..ncontacts {
        let [bi, bj] = j.bodies[a];
        for row in 0..3 {
            let mut hv = 0.0;
            for k in 0..DOF {
                hv += j.jac[a][row][k] * v[bi as usize * DOF + k];
                hv += j.jac[a][row][DOF + k] * v[bj as usize * DOF + k];
            }
            j.b[a][row] = if p.laws[a].rows.has(row) {
                u_planted[a][row] - hv
            } else {
                0.0
            };
        }
    }
    let residual = residuals(&p, &r_planted).exact;
    Planted {
        ccp: p,
        r: r_planted,
        residual,
    }
}

/// What a solver claims when it reports `Converged`, checked outside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Claim {
    /// Max-norm (and RMS) exact-law residual ≤ tol (NSGS, Newton).
    ExactMax,
    /// Exact-law residual ≤ tol (Clarabel fixed point).
    Exact,
    /// Relaxed-law residual ≤ tol (one relaxed QP).
    Relaxed,
}

/// A solver of the torture runs: name, what its `Converged` claims, and a constructor.
pub struct Entry {
    /// Table name.
    pub name: &'static str,
    /// The claim checked on `Converged`.
    pub claim: Claim,
    /// A fresh solver at tolerance `tol`.
    pub make: fn(tol: f64) -> Box<dyn Solver>,
}

/// The solvers of the torture runs. Adding a solver is one line here.
pub fn solvers() -> Vec<Entry> {
    vec![
        Entry {
            name: "nsgs",
            claim: Claim::ExactMax,
            make: |tol| {
                Box::new(Nsgs::new(NsgsSettings {
                    tol,
                    max_iter: 20_000,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "nsgs-aa5",
            claim: Claim::ExactMax,
            make: |tol| {
                Box::new(Nsgs::new(NsgsSettings {
                    tol,
                    max_iter: 20_000,
                    anderson: 5,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "nsgs-c5",
            claim: Claim::ExactMax,
            make: |tol| {
                Box::new(Nsgs::new(NsgsSettings {
                    tol,
                    max_iter: 20_000,
                    coarse: 5,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "apgd",
            claim: Claim::ExactMax,
            make: |tol| {
                Box::new(Apgd::new(ApgdSettings {
                    tol,
                    max_iter: 20_000,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "apgd-c10",
            claim: Claim::ExactMax,
            make: |tol| {
                Box::new(Apgd::new(ApgdSettings {
                    tol,
                    max_iter: 20_000,
                    coarse: 10,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "admm",
            claim: Claim::ExactMax,
            make: |tol| {
                Box::new(Admm::new(AdmmSettings {
                    tol,
                    max_iter: 20_000,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "clarabel",
            claim: Claim::Exact,
            make: |tol| {
                Box::new(Clarabel::new(ClarabelSettings {
                    tol,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "clarabel-relaxed",
            claim: Claim::Relaxed,
            make: |tol| {
                Box::new(Clarabel::new(ClarabelSettings {
                    tol,
                    exact: false,
                    ..Default::default()
                }))
            },
        },
        Entry {
            name: "newton",
            claim: Claim::ExactMax,
            make: |tol| {
                Box::new(Newton::new(NewtonSettings {
                    tol,
                    ..Default::default()
                }))
            },
        },
    ]
}

/// The outcome of one solve.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// `Converged`, and the claimed residual is below the tolerance.
    Converged,
    /// Another status, finite impulses.
    NotConverged(Status),
    /// A bug: panic, error on a valid problem, NaN impulses, or `Converged` above tolerance.
    Violation(String),
}

/// Solve `p` with a fresh solver of `e` (zero initial impulses) and judge the outcome.
/// Returns the verdict and the exact-law residual of the returned impulses.
pub fn run_one(e: &Entry, p: &Ccp, tol: f64) -> (Outcome, f64) {
    let mut r = vec![[0.0; 3]; p.len()];
    let mut s = (e.make)(tol);
    let out = catch_unwind(AssertUnwindSafe(|| s.solve(p, &mut r)));
    let info = match out {
        Err(x) => {
            let msg = x
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| x.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            return (Outcome::Violation(format!("panic: {msg}")), f64::NAN);
        }
        Ok(Err(err)) => {
            return (
                Outcome::Violation(format!("error on a valid problem: {err}")),
                f64::NAN,
            );
        }
        Ok(Ok(i)) => i,
    };
    if !r.iter().flatten().all(|x| x.is_finite()) {
        return (
            Outcome::Violation(format!("non-finite impulses, status {}", info.status)),
            f64::NAN,
        );
    }
    let res = residuals(p, &r);
    if info.status != Status::Converged {
        return (Outcome::NotConverged(info.status), res.exact);
    }
    let claimed = match e.claim {
        Claim::ExactMax => res.exact_max,
        Claim::Exact => res.exact,
        Claim::Relaxed => res.relaxed,
    };
    // A little slack for the solver's own evaluation order (same formula, other summation).
    if claimed <= tol * (1.0 + 1e-6) {
        (Outcome::Converged, res.exact)
    } else {
        (
            Outcome::Violation(format!(
                "Converged but the {:?} residual is {claimed:e} > tol {tol:e}",
                e.claim
            )),
            res.exact,
        )
    }
}

/// Tally of one (solver, class, form) cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Problems solved.
    pub cases: usize,
    /// Verified `Converged`.
    pub converged: usize,
    /// Honest non-convergence.
    pub not_converged: usize,
    /// Violations, with the first few messages.
    pub violations: Vec<String>,
    /// Largest exact residual of a verified converged solve whose claim is the exact law.
    pub worst_exact: f64,
    /// Largest planted residual (round-off level of the problems).
    pub planted: f64,
    /// Non-converged statuses and their counts.
    pub statuses: std::collections::BTreeMap<&'static str, usize>,
}

/// Run `cases` problems of `class` (seeds `0..cases`) in the Jacobian form or the Delassus
/// form with solver `e` at `tol`.
pub fn tally(e: &Entry, class: Class, delassus: bool, cases: u64, tol: f64) -> Tally {
    let mut t = Tally::default();
    for seed in 0..cases {
        let pl = generate(class, seed);
        let p = if delassus {
            pl.ccp.to_delassus()
        } else {
            pl.ccp.clone()
        };
        t.cases += 1;
        t.planted = t.planted.max(residuals(&p, &pl.r).exact);
        let (v, res) = run_one(e, &p, tol);
        match v {
            Outcome::Converged => {
                t.converged += 1;
                if e.claim != Claim::Relaxed {
                    t.worst_exact = t.worst_exact.max(res);
                }
            }
            Outcome::NotConverged(st) => {
                t.not_converged += 1;
                *t.statuses.entry(st.as_str()).or_default() += 1;
            }
            Outcome::Violation(m) => t
                .violations
                .push(format!("{} seed {seed}: {m}", class.as_str())),
        }
    }
    t
}

/// Markdown table of [`tally`] for every solver × class × form with `cases` problems each;
/// returns the table and every violation found.
pub fn table(cases: u64, tol: f64) -> (String, Vec<String>) {
    use std::fmt::Write as _;
    let mut md = String::from(
        "| class | form | solver | cases | converged | not converged (statuses) | violations | worst exact residual (converged) | planted residual |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut all = Vec::new();
    for class in Class::ALL {
        for delassus in [false, true] {
            for e in solvers() {
                let t = tally(&e, class, delassus, cases, tol);
                let statuses: Vec<String> =
                    t.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect();
                let worst = if e.claim == Claim::Relaxed || t.converged == 0 {
                    "-".to_string()
                } else {
                    format!("{:.1e}", t.worst_exact)
                };
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {}{} | {} | {worst} | {:.1e} |",
                    class.as_str(),
                    if delassus { "delassus" } else { "jacobian" },
                    e.name,
                    t.cases,
                    t.converged,
                    t.not_converged,
                    if statuses.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", statuses.join(", "))
                    },
                    t.violations.len(),
                    t.planted
                );
                all.extend(t.violations.into_iter().map(|v| {
                    format!(
                        "{} {}: {v}",
                        e.name,
                        if delassus { "delassus" } else { "jacobian" }
                    )
                }));
            }
        }
    }
    (md, all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planted_solutions_solve_their_problems_in_both_forms() {
        for class in Class::ALL {
            for seed in 0..20 {
                let pl = generate(class, seed);
                pl.ccp.validate().expect("valid");
                let d = pl.ccp.to_delassus();
                let (rj, rd) = (residuals(&pl.ccp, &pl.r), residuals(&d, &pl.r));
                assert!(
                    rj.exact < 1e-12 && rd.exact < 1e-12,
                    "{} seed {seed}: planted residual {:e} / {:e}",
                    class.as_str(),
                    rj.exact,
                    rd.exact
                );
            }
        }
    }
}
