//! The contact cone `K = { r̃_n ≥ 0, |r_t| ≤ μ r̃_n, |m_r| ≤ μ_R r̃_n }`, its Euclidean
//! projection, the modified (De Saxcé) velocity and the natural map.
//!
//! In 2D the cone is polyhedral. For the projection of `x = (a, b, c)` we minimise over the
//! normal component `s ≥ 0`: for fixed `s` the tangential and rolling parts are clamped
//! independently, so the squared distance is the convex piecewise quadratic
//!
//! ```text
//!   f(s) = (s − a)² + (|b| − μ s)₊² + (|c| − μ_R s)₊²,
//!   f'(s)/2 = s − a − μ (|b| − μ s)₊ − μ_R (|c| − μ_R s)₊,
//! ```
//!
//! whose root is found exactly by walking the (at most two) breakpoints `|b|/μ`, `|c|/μ_R`.
//! If `a + μ|b| + μ_R|c| ≤ 0` the point lies in the polar cone and projects to the apex.
//! Absent rows are treated as zero coefficients and projected to zero.
//!
//! A contact whose normal impulse is bounded ([`ContactLaw::cap`]) has the truncated set
//! `C = K ∩ {s ≤ cap}`. `f` is convex, so its minimiser over `[0, cap]` is the root above
//! clamped to `cap`; the tangential and rolling parts are then clamped at `μ cap`, `μ_R cap`.
//! At the bound the law lets the normal velocity be negative (`e_n` is in the normal cone of
//! `C` there), which is how a capped (yielding) contact penetrates.

use crate::problem::{ContactLaw, N, R, T};

/// Euclidean projection of `x` onto the contact's cone `K` (absent rows → 0).
pub fn project(law: &ContactLaw, x: [f64; 3]) -> [f64; 3] {
    let rows = law.rows;
    let a = x[N];
    let b = if rows.has_t() { x[T] } else { 0.0 };
    let c = if rows.has_r() { x[R] } else { 0.0 };
    let mu = if rows.has_t() { law.mu } else { 0.0 };
    let mr = if rows.has_r() { law.mu_r } else { 0.0 };
    let (ab, ac) = (b.abs(), c.abs());
    if a + mu * ab + mr * ac <= 0.0 {
        return [0.0; 3];
    }
    // Active terms: (coefficient k, |component|, breakpoint |component|/k), sorted by breakpoint.
    let mut terms: [(f64, f64, f64); 2] = [(mu, ab, f64::INFINITY), (mr, ac, f64::INFINITY)];
    let mut nterms = 0;
    for (k, v) in [(mu, ab), (mr, ac)] {
        if k > 0.0 && v > 0.0 {
            terms[nterms] = (k, v, v / k);
            nterms += 1;
        }
    }
    if nterms == 2 && terms[1].2 < terms[0].2 {
        terms.swap(0, 1);
    }
    // Walk the intervals from the largest active set (all terms) to the smallest.
    let mut s = a.max(0.0);
    for first in 0..=nterms {
        let (mut num, mut den) = (a, 1.0);
        for &(k, v, _) in &terms[first..nterms] {
            num += k * v;
            den += k * k;
        }
        s = num / den;
        // Valid if s does not pass the smallest breakpoint of the active set.
        if first == nterms || s <= terms[first].2 {
            break;
        }
    }
    let s = s.max(0.0).min(law.cap);
    let t = if rows.has_t() {
        clamp_abs(b, mu * s)
    } else {
        0.0
    };
    let r = if rows.has_r() {
        clamp_abs(c, mr * s)
    } else {
        0.0
    };
    [s, t, r]
}

/// [`project`] with a shortcut for points strictly inside the cone, which are returned as they
/// are. The first-order solvers ([`crate::apgd`], [`crate::admm`]) project every contact every
/// iteration, most of them sticking, and the walk was 40 % of APGD's time. Mathematically the
/// same map; near the boundary the walk can round `s` by an ulp where this returns `a`, so it
/// is kept apart from [`project`], whose bits the other solvers' trajectories depend on.
#[inline]
pub fn project_fast(law: &ContactLaw, x: [f64; 3]) -> [f64; 3] {
    let rows = law.rows;
    let a = x[N];
    if a > 0.0
        && a < law.cap
        && (!rows.has_t() || x[T].abs() < law.mu * a)
        && (!rows.has_r() || x[R].abs() < law.mu_r * a)
    {
        let m = rows.mask();
        return [a, x[T] * m[T], x[R] * m[R]];
    }
    project(law, x)
}

/// `x` clamped to `[−bound, bound]` (`bound ≥ 0`), NaN when `bound` is NaN. `f64::clamp`
/// panics on a NaN bound, which overflowing data (`0 · ∞`) produces; a NaN instead flows into
/// the residual, where the solvers report it as a numerical failure.
#[inline]
pub(crate) fn clamp_abs(x: f64, bound: f64) -> f64 {
    if bound >= 0.0 {
        x.clamp(-bound, bound)
    } else {
        f64::NAN
    }
}

/// De Saxcé's modified velocity `û = u + (μ|u_t| + μ_R|u_r|) e_n` (exact Coulomb law).
#[inline]
pub fn modified_velocity(law: &ContactLaw, u: [f64; 3]) -> [f64; 3] {
    let mut s = 0.0;
    if law.rows.has_t() {
        s += law.mu * u[T].abs();
    }
    if law.rows.has_r() {
        s += law.mu_r * u[R].abs();
    }
    [u[N] + s, u[T], u[R]]
}

/// Natural map `e = r − Π_K(r − û)` of one contact; `exact` selects the De Saxcé velocity
/// (exact law) over the associated one (`û = u`). Absent rows give zero.
#[inline]
pub fn natural_map(law: &ContactLaw, r: [f64; 3], u: [f64; 3], exact: bool) -> [f64; 3] {
    natural_map_by(project, law, r, u, exact)
}

/// [`natural_map`] through [`project_fast`] (the first-order solvers' stopping measure).
#[inline]
pub fn natural_map_fast(law: &ContactLaw, r: [f64; 3], u: [f64; 3], exact: bool) -> [f64; 3] {
    natural_map_by(project_fast, law, r, u, exact)
}

#[inline]
fn natural_map_by(
    proj: fn(&ContactLaw, [f64; 3]) -> [f64; 3],
    law: &ContactLaw,
    r: [f64; 3],
    u: [f64; 3],
    exact: bool,
) -> [f64; 3] {
    let uh = if exact { modified_velocity(law, u) } else { u };
    let m = law.rows.mask();
    let x = [r[N] - uh[N], (r[T] - uh[T]) * m[T], (r[R] - uh[R]) * m[R]];
    let p = proj(law, x);
    [r[N] - p[N], (r[T] - p[T]) * m[T], (r[R] - p[R]) * m[R]]
}

/// Largest violation of the cone by `r`: `max(−r̃_n, |r_t| − μ r̃_n, |m_r| − μ_R r̃_n, 0)`
/// (and `r̃_n − cap` where the normal impulse is bounded).
#[inline]
pub fn cone_violation(law: &ContactLaw, r: [f64; 3]) -> f64 {
    let mut v = (-r[N]).max(r[N] - law.cap).max(0.0);
    if law.rows.has_t() {
        v = v.max(r[T].abs() - law.mu * r[N]);
    }
    if law.rows.has_r() {
        v = v.max(r[R].abs() - law.mu_r * r[N]);
    }
    v.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Rows;

    fn law3() -> ContactLaw {
        ContactLaw {
            rows: Rows::NTR,
            mu: 0.3,
            mu_r: 0.2,
            cohesion: 0.0,
            cap: f64::INFINITY,
        }
    }

    fn brute_force(law: &ContactLaw, x: [f64; 3]) -> [f64; 3] {
        // Dense search over s, then clamp: checks the breakpoint walk.
        let mut best = (f64::INFINITY, [0.0; 3]);
        for i in 0..=200_000 {
            let s = (i as f64 * 1e-4).min(law.cap);
            let t = x[T].clamp(-law.mu * s, law.mu * s);
            let r = x[R].clamp(-law.mu_r * s, law.mu_r * s);
            let d = (s - x[N]).powi(2) + (t - x[T]).powi(2) + (r - x[R]).powi(2);
            if d < best.0 {
                best = (d, [s, t, r]);
            }
        }
        best.1
    }

    #[test]
    fn projection_matches_brute_force() {
        let law = law3();
        let pts = [
            [1.0, 0.1, 0.05],
            [1.0, 2.0, 0.05],
            [1.0, 2.0, 3.0],
            [-0.5, 2.0, 0.1],
            [0.2, -5.0, 4.0],
            [-3.0, 0.1, 0.1],
        ];
        for x in pts {
            let p = project(&law, x);
            let q = brute_force(&law, x);
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() < 2e-4, "x={x:?} p={p:?} brute={q:?}");
            }
        }
    }

    #[test]
    fn projection_onto_the_truncated_cone_matches_brute_force() {
        let law = ContactLaw { cap: 0.4, ..law3() };
        for x in [
            [1.0, 0.1, 0.05],
            [1.0, 2.0, 0.05],
            [0.3, 0.05, 0.01],
            [5.0, -4.0, 3.0],
            [-0.5, 2.0, 0.1],
        ] {
            let p = project(&law, x);
            let q = brute_force(&law, x);
            assert!(p[N] <= law.cap);
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() < 2e-4, "x={x:?} p={p:?} brute={q:?}");
            }
        }
        // A capped contact pushing in (u_n < 0) at the cap has a zero natural map.
        let e = natural_map(&law, [0.4, 0.0, 0.0], [-2.0, 0.0, 0.0], true);
        assert!(e.iter().all(|x| x.abs() < 1e-15), "{e:?}");
        assert_eq!(cone_violation(&law, [0.5, 0.0, 0.0]), 0.09999999999999998);
    }

    #[test]
    fn projection_is_idempotent_and_identity_inside() {
        let law = law3();
        let inside = [1.0, 0.2, -0.1];
        assert_eq!(project(&law, inside), inside);
        let x = [0.3, 4.0, -2.0];
        let p = project(&law, x);
        let pp = project(&law, p);
        for k in 0..3 {
            assert!((p[k] - pp[k]).abs() < 1e-14);
        }
        assert!(cone_violation(&law, p) < 1e-14);
    }

    #[test]
    fn absent_rows_project_to_zero() {
        let law = ContactLaw {
            rows: Rows::N,
            mu: 0.0,
            mu_r: 0.0,
            cohesion: 0.0,
            cap: f64::INFINITY,
        };
        assert_eq!(project(&law, [2.0, 1.0, 1.0]), [2.0, 0.0, 0.0]);
        assert_eq!(project(&law, [-2.0, 1.0, 1.0]), [0.0, 0.0, 0.0]);
    }

    #[test]
    fn natural_map_vanishes_at_sliding_solution() {
        // Sliding: r on the cone boundary opposing u_t, u_n = 0 (exact law).
        let law = ContactLaw {
            rows: Rows::NT,
            mu: 0.5,
            mu_r: 0.0,
            cohesion: 0.0,
            cap: f64::INFINITY,
        };
        let e = natural_map(&law, [2.0, -1.0, 0.0], [0.0, 3.0, 0.0], true);
        assert!(e.iter().all(|x| x.abs() < 1e-14), "{e:?}");
        // Relaxed law: the same pair violates complementarity unless u_n = μ|u_t|.
        let e = natural_map(&law, [2.0, -1.0, 0.0], [1.5, 3.0, 0.0], false);
        assert!(e.iter().all(|x| x.abs() < 1e-14), "{e:?}");
    }
}
