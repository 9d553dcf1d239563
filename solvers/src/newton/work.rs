//! The iterate of either phase ([`Point`]) and what one solve needs besides it ([`Work`]):
//! the KKT system, the face diagonals `ρ_f` and constants `c0_f`, the Alart–Curnier row weights,
//! and the counters and residual history of the attempt.

use std::time::Instant;

use super::faces::{self, shift};
use super::kkt::{self, Kkt};
use super::{Phase, TracePoint};
use crate::problem::{Ccp, R, T};

/// The iterate of either phase.
#[derive(Clone)]
pub(super) struct Point {
    /// Movable velocities (body form; empty in the face form).
    pub(super) v: Vec<f64>,
    /// Face multipliers.
    pub(super) lambda: Vec<f64>,
    /// Face slacks.
    pub(super) g: Vec<f64>,
}

/// Everything one solve needs besides the iterate.
pub(super) struct Work<'a> {
    pub(super) p: &'a Ccp,
    pub(super) kkt: Kkt,
    /// `ρ_f`: inverse of the face diagonal of `A M⁻¹ Aᵀ` (= `P_ff`).
    pub(super) rho: Vec<f64>,
    /// Face of contact α → contact (per face).
    pub(super) contact_of: Vec<usize>,
    /// Row weights `κ/W_kk` per contact (Alart–Curnier classification and merit; κ =
    /// [`NewtonSettings::ac_weight`]).
    pub(super) wrow: Vec<[f64; 3]>,
    /// Constant term of the face slacks without the shift (`ρ_f·b'_α` or `ρ_f·q_α`).
    pub(super) c0: Vec<f64>,
    /// The face form's constant term `q` of `u = W r + q` (`p.q()`, for [`velocity_change`]).
    pub(super) q: Vec<[f64; 3]>,
    pub(super) factorizations: usize,
    pub(super) solves: usize,
    pub(super) t_factor: f64,
    /// The residual history, when the solver records one.
    pub(super) trace: Option<Vec<TracePoint>>,
    pub(super) attempt: usize,
}

impl<'a> Work<'a> {
    /// The workspace of a solve of `p` with the KKT system `kkt`: face diagonals and constants,
    /// and the Alart–Curnier row weights `κ/W_kk` (`κ` = `ac_weight`).
    pub(super) fn new(
        p: &'a Ccp,
        kkt: Kkt,
        ac_weight: f64,
        trace: Option<Vec<TracePoint>>,
        attempt: usize,
    ) -> Work<'a> {
        let nc = p.len();
        let nf = kkt.nf;
        let mut contact_of = vec![0; nf];
        for a in 0..nc {
            for f in kkt.face_ptr[a]..kkt.face_ptr[a + 1] {
                contact_of[f] = a;
            }
        }
        // Face diagonals and constants.
        let q = p.q();
        let mut rho = vec![0.0; nf];
        let mut c0 = vec![0.0; nf];
        let u_zero = if kkt.is_body() {
            // b' = velocities at v = v_free restricted... the constant part is u at v = 0 on
            // movable dofs: u0 = b + H_kin v_kin.
            let mut u = vec![[0.0; 3]; nc];
            kkt.contact_velocities(p, &vec![0.0; kkt.nm], &mut u);
            u
        } else {
            q.clone()
        };
        for a in 0..nc {
            let w = p.diagonal_block(a);
            for f in kkt.face_ptr[a]..kkt.face_ptr[a + 1] {
                let ray = kkt.rays[a].rays[f - kkt.face_ptr[a]];
                let mut d = 0.0;
                for k in 0..3 {
                    for l in 0..3 {
                        d += ray[k] * w[k][l] * ray[l];
                    }
                }
                rho[f] = 1.0 / d;
                c0[f] = kkt.rays[a].slack(f - kkt.face_ptr[a], u_zero[a]);
            }
        }
        let wrow: Vec<[f64; 3]> = (0..nc)
            .map(|a| {
                let d = p.diagonal_block(a);
                let wn = 1.0 / d[0][0];
                let k = ac_weight;
                [
                    k * wn,
                    k * if d[1][1] > 0.0 { 1.0 / d[1][1] } else { wn },
                    k * if d[2][2] > 0.0 { 1.0 / d[2][2] } else { wn },
                ]
            })
            .collect();
        Work {
            p,
            kkt,
            rho,
            contact_of,
            wrow,
            c0,
            q,
            factorizations: 0,
            solves: 0,
            t_factor: 0.0,
            trace,
            attempt,
        }
    }

    /// Append an iterate to the residual history (if one is recorded).
    pub(super) fn record(&mut self, phase: Phase, residual: f64) {
        let (attempt, factorizations) = (self.attempt, self.factorizations);
        if let Some(t) = self.trace.as_mut() {
            t.push(TracePoint {
                attempt,
                factorizations,
                phase,
                residual,
            });
        }
    }

    pub(super) fn impulses(&self, lambda: &[f64]) -> Vec<[f64; 3]> {
        (0..self.p.len())
            .map(|a| {
                let (lo, hi) = (self.kkt.face_ptr[a], self.kkt.face_ptr[a + 1]);
                self.kkt.rays[a].impulse(&lambda[lo..hi])
            })
            .collect()
    }

    /// Contact velocities of an iterate.
    pub(super) fn velocities(&self, x: &Point) -> Vec<[f64; 3]> {
        if self.kkt.is_body() {
            let mut u = vec![[0.0; 3]; self.p.len()];
            self.kkt.contact_velocities(self.p, &x.v, &mut u);
            u
        } else {
            self.p.velocities(&self.impulses(&x.lambda))
        }
    }

    /// Face constants `c_f(s)` with the shift of velocities `u`.
    pub(super) fn constants(&self, u: &[[f64; 3]], c: &mut [f64]) {
        for f in 0..self.kkt.nf {
            let a = self.contact_of[f];
            c[f] = self.c0[f] + shift(&self.p.laws[a], u[a]);
        }
    }

    /// The shift of every contact at velocities `u`.
    pub(super) fn shifts(&self, u: &[[f64; 3]]) -> Vec<f64> {
        (0..self.p.len())
            .map(|a| shift(&self.p.laws[a], u[a]))
            .collect()
    }

    /// The Alart–Curnier piece at impulses `r`, velocities `u` as active faces (into
    /// `active`), and the De Saxcé shift restricted to the slipping rows of closed contacts
    /// (the full shift on open ones): a stuck row's velocity is zero on the piece, so its term is
    /// zero at the solution, and a lagged nonzero value would make the over-determined
    /// velocity rows of a hyperstatic packing inconsistent.
    pub(super) fn classify(&self, r: &[[f64; 3]], u: &[[f64; 3]], active: &mut [bool]) -> Vec<f64> {
        (0..self.p.len())
            .map(|a| {
                let law = &self.p.laws[a];
                let (lo, hi) = (self.kkt.face_ptr[a], self.kkt.face_ptr[a + 1]);
                let (closed, slip) = faces::active_faces(
                    law,
                    &self.kkt.rays[a],
                    self.wrow[a],
                    r[a],
                    u[a],
                    &mut active[lo..hi],
                );
                let full = shift(law, u[a]);
                if !closed {
                    return full;
                }
                let mut sh = 0.0;
                if slip[0] {
                    sh += law.mu * u[a][T].abs();
                }
                if slip[1] {
                    sh += law.mu_r * u[a][R].abs();
                }
                sh
            })
            .collect()
    }

    /// Face constants `c_f` for given shifts.
    pub(super) fn constants_of(&self, sh: &[f64], c: &mut [f64]) {
        for f in 0..self.kkt.nf {
            c[f] = self.c0[f] + sh[self.contact_of[f]];
        }
    }

    pub(super) fn factor(
        &mut self,
        dinv: &[f64],
        active: Option<&[bool]>,
    ) -> Result<(), kkt::LinearError> {
        let t = Instant::now();
        let out = self.kkt.factor(dinv, active);
        self.t_factor += t.elapsed().as_secs_f64();
        self.factorizations += 1;
        out
    }

    pub(super) fn solve(&mut self, x: &mut [f64]) -> Result<(), kkt::LinearError> {
        self.solves += 1;
        self.kkt.solve(x)
    }
}

/// The change of the contact velocities caused by a step: `H dv` in the body form, `W R dλ` in
/// the face form (`q` the face form's constant term, subtracted from `W r + q`). Absent rows 0.
pub(super) fn velocity_change(
    kkt: &Kkt,
    p: &Ccp,
    q: &[[f64; 3]],
    dv: &[f64],
    dlam: &[f64],
) -> Vec<[f64; 3]> {
    if kkt.is_body() {
        let mut ud = vec![[0.0; 3]; p.len()];
        kkt.contact_velocities_linear(p, dv, &mut ud);
        return ud;
    }
    let imp: Vec<[f64; 3]> = (0..p.len())
        .map(|a| kkt.rays[a].impulse(&dlam[kkt.face_ptr[a]..kkt.face_ptr[a + 1]]))
        .collect();
    let mut ud = p.velocities(&imp);
    for (x, q0) in ud.iter_mut().zip(q) {
        for k in 0..3 {
            x[k] -= q0[k];
        }
    }
    ud
}

/// The merit `½ Σ |Φ_AC|²` of impulses `r` and velocities `u`.
pub(super) fn ac_merit(w: &Work, r: &[[f64; 3]], u: &[[f64; 3]]) -> f64 {
    let mut th = 0.0;
    for a in 0..w.p.len() {
        let phi = faces::ac_value(&w.p.laws[a], w.wrow[a], r[a], u[a]);
        th += phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2];
    }
    0.5 * th
}
