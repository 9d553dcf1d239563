//! The one error measure every solver is judged by, computed outside the solvers.
//!
//! For impulses `r̃` the velocities `u = W r̃ + q` are recomputed from the problem, and per
//! contact the natural map `e_α = r̃_α − Π_K(r̃_α − û_α)` is formed (see [`crate::cone`]).
//!
//! - `exact`: `√Σ|e_α|² / max(‖r̃‖, ‖u‖, ‖q‖)` with the De Saxcé velocity (exact Coulomb law),
//!   Siconos's fc2d normalisation, used for every problem so numbers compare across problems.
//! - `relaxed`: the same with `û = u` (the associated, convex problem).
//! - `siconos`: Siconos's own error for the problem's class: fc2d's formula when no contact
//!   has a rolling row, rolling fc2d's (`÷ ‖q‖`) otherwise. Absent rows are padded in Siconos
//!   files with decoupled rows and `q = 0`, which leave every norm unchanged, so this equals
//!   the number Siconos computes on the exported file.
//! - `exact_max`: max-norm variant `max_α |e_α| / max_α max(|r̃_α|, |u_α|, |q_α|)`, the NSGS
//!   stopping measure (a mean norm would let a few unresolved contacts hide).
//! - physical errors: the largest penetration velocity `max(0, −u_n)` (u_n includes the gap
//!   term, so `h·max(0, −u_n)` is the predicted overlap at step end; contacts at their
//!   normal-impulse cap, which the law lets penetrate, are left out) and the largest cone
//!   violation of `r̃`.
//!
//! Rows are not rescaled: rolling rows carry torques (force × length). In the paper's units
//! (length = particle radius) force and torque rows are commensurate.

use crate::cone::{cone_violation, natural_map, natural_map_fast};
use crate::problem::{Ccp, N};

/// All residuals of one solution.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Residuals {
    /// Exact-law natural-map residual, fc2d normalisation.
    pub exact: f64,
    /// Relaxed-law (associated) natural-map residual, same normalisation.
    pub relaxed: f64,
    /// Siconos's error formula for this problem class.
    pub siconos: f64,
    /// Max-norm exact-law residual.
    pub exact_max: f64,
    /// Largest penetration velocity `max(0, −u_n)`.
    pub max_penetration_velocity: f64,
    /// Largest violation of the cone by the impulses.
    pub max_cone_violation: f64,
}

fn norm2(v: &[[f64; 3]]) -> f64 {
    v.iter().flatten().map(|x| x * x).sum::<f64>().sqrt()
}

fn norm_inf(v: &[[f64; 3]]) -> f64 {
    v.iter()
        .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .fold(0.0, f64::max)
}

fn divide(x: f64, scale: f64) -> f64 {
    if scale > f64::EPSILON { x / scale } else { x }
}

/// Compute every residual of impulses `r` for problem `p`.
pub fn residuals(p: &Ccp, r: &[[f64; 3]]) -> Residuals {
    assert_eq!(r.len(), p.len(), "one impulse per contact");
    let u = p.velocities(r);
    let q = p.q();
    let rm: Vec<[f64; 3]> = r
        .iter()
        .zip(&p.laws)
        .map(|(x, l)| {
            let m = l.rows.mask();
            [x[0] * m[0], x[1] * m[1], x[2] * m[2]]
        })
        .collect();
    let (mut se, mut sr, mut emax) = (0.0, 0.0, 0.0f64);
    let (mut pen, mut viol) = (0.0f64, 0.0f64);
    for a in 0..p.len() {
        let law = &p.laws[a];
        let e = natural_map(law, rm[a], u[a], true);
        let er = natural_map(law, rm[a], u[a], false);
        let e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        se += e2;
        sr += er[0] * er[0] + er[1] * er[1] + er[2] * er[2];
        emax = emax.max(e2.sqrt());
        // A contact at its normal-impulse cap may penetrate (it yields): not an error.
        if !law.at_cap(rm[a][N]) {
            pen = pen.max(-u[a][N]);
        }
        viol = viol.max(cone_violation(law, rm[a]));
    }
    let (nr, nu, nq) = (norm2(&rm), norm2(&u), norm2(&q));
    let scale = nr.max(nu).max(nq);
    let rolling = p.laws.iter().any(|l| l.rows.has_r());
    let scale_inf = norm_inf(&rm).max(norm_inf(&u)).max(norm_inf(&q));
    Residuals {
        exact: divide(se.sqrt(), scale),
        relaxed: divide(sr.sqrt(), scale),
        siconos: if rolling {
            divide(se.sqrt(), nq)
        } else {
            divide(se.sqrt(), scale)
        },
        exact_max: divide(emax, scale_inf),
        max_penetration_velocity: pen.max(0.0),
        max_cone_violation: viol,
    }
}

/// Decides `residuals(p, r).exact_max <= tol` for the solvers' stopping test, with the same
/// arithmetic as [`residuals`], so the same answer bit for bit, at less cost when the answer is
/// no.
///
/// Why it pays: near convergence an iterative solver's in-sweep measure often passes while the
/// impulses it returns do not (each contact was measured in the state of its visit), so the
/// test is rejected sweep after sweep. A rejection needs only one contact above the tolerance,
/// and it is usually the contact that failed last time, so the scan starts there.
///
/// Why the answer is the same: with `s` the scale `max_α max(|r̃_α|, |u_α|, |q_α|)` and
/// `d(x) = x / s` (or `x` when `s` is not above `f64::EPSILON`), the residual is `d(max_α |e_α|)`.
/// `max` is exact and `d` is monotone (division by a positive number is correctly rounded), so
/// `d(max_α |e_α|) > tol` exactly when `d(|e_α|) > tol` for some `α`. Every `|e_α|`, `|u_α|` and
/// `s` is formed by the expressions of [`residuals`]; `q` is kept per problem, since it does not
/// change between sweeps.
#[derive(Clone, Debug, Default)]
pub struct ExactMaxCheck {
    /// `q = W·0 + q` of the problem this check was begun for.
    q: Vec<[f64; 3]>,
    fresh: bool,
    /// Where the last rejection was found (the scan starts there).
    hint: usize,
}

impl ExactMaxCheck {
    /// Forget the previous problem (call at the start of every solve).
    pub fn begin(&mut self) {
        self.fresh = false;
    }

    /// `Ok(residuals(p, r).exact_max)` (the same bits) when it is at most `tol`; otherwise
    /// `Err(x)` with `x` in `(tol, exact_max]`: one contact's share, a lower bound.
    pub fn within(&mut self, p: &Ccp, r: &[[f64; 3]], tol: f64) -> Result<f64, f64> {
        assert_eq!(r.len(), p.len(), "one impulse per contact");
        if !self.fresh {
            self.q = p.q();
            self.fresh = true;
        }
        let u = p.velocities(r);
        let masked = |a: usize| {
            let (x, m) = (r[a], p.laws[a].rows.mask());
            [x[0] * m[0], x[1] * m[1], x[2] * m[2]]
        };
        let len = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        // max over r̃, then u, then q, as `residuals` takes it (max is exact: any order agrees).
        let mut scale = 0.0f64;
        for a in 0..p.len() {
            scale = scale.max(len(masked(a)));
        }
        scale = scale.max(norm_inf(&u)).max(norm_inf(&self.q));
        let n = p.len();
        let start = if self.hint < n { self.hint } else { 0 };
        let mut emax = 0.0f64;
        for a in (start..n).chain(0..start) {
            let e = natural_map(&p.laws[a], masked(a), u[a], true);
            let e = len(e);
            if divide(e, scale) > tol {
                self.hint = a;
                return Err(divide(e, scale));
            }
            emax = emax.max(e);
        }
        Ok(divide(emax, scale))
    }
}

/// Exact-law residual (see the module docs).
pub fn exact_residual(p: &Ccp, r: &[[f64; 3]]) -> f64 {
    residuals(p, r).exact
}

/// Relaxed-law residual (see the module docs).
pub fn relaxed_residual(p: &Ccp, r: &[[f64; 3]]) -> f64 {
    residuals(p, r).relaxed
}

/// Siconos's error for this problem class (see the module docs).
pub fn siconos_error(p: &Ccp, r: &[[f64; 3]]) -> f64 {
    residuals(p, r).siconos
}

/// [`Residuals::exact_max`] of impulses `r` whose velocities `u = W r + q` are already at hand
/// (iterative solvers that have just formed them), with `q` the velocities at zero impulse:
/// `max_α |e_α| / max_α max(|r̃_α|, |u_α|, |q_α|)`. `r` must be masked to the rows present.
/// Evaluated through [`crate::cone::project_fast`], so it can differ from `exact_max` in the
/// last bits: a solver that stops on it confirms with [`residuals`].
pub fn exact_max_with(p: &Ccp, r: &[[f64; 3]], u: &[[f64; 3]], q: &[[f64; 3]]) -> f64 {
    // Squared norms, one square root at the end: the square root is monotone and correctly
    // rounded, so the maxima are the same bits.
    let sq = |v: [f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let (mut emax, mut scale) = (0.0f64, 0.0f64);
    for a in 0..p.len() {
        let e = natural_map_fast(&p.laws[a], r[a], u[a], true);
        emax = emax.max(sq(e));
        scale = scale.max(sq(r[a]).max(sq(u[a])).max(sq(q[a])));
    }
    divide(emax.sqrt(), scale.sqrt())
}
