//! One Moreau–Jean time step (θ = 1) of contact dynamics.
//!
//! Stages, in order (each is a few lines of [`World::step`]):
//! 1. **free velocities** `v_free = v + h M⁻¹ f_ext` (gravity, constant loads; walls and fixed
//!    discs keep their prescribed velocity);
//! 2. **detect**: alert distance ([`crate::engine::world::DetectionSettings`]), cell-grid broad phase,
//!    narrow phase, contacts sorted by key, warm start from the previous step's impulses;
//! 3. **assemble** the CCP: Jacobian rows, gap terms `b_n = g/h`, and the cohesion shift
//!    `v_free −= M⁻¹ H_nᵀ c_α`, `c_α = F_c h` on contacts with `g ≤ d`;
//! 4. **solve** the CCP with the given solver (any [`ccp_solvers::Solver`]);
//! 5. **measure** the solution with [`ccp_solvers::residuals`] (the one error measure);
//! 6. **integrate**: `v⁺ = v_free + M⁻¹ Hᵀ r̃`, `x += h v⁺`, `θ += h ω⁺`, walls
//!    `p += h v_wall`, `t += h`.
//!
//! A solver that does not converge is reported through the status and the residual; the step
//! is still taken with the impulses it returned. A solver error (invalid problem or settings) is
//! an `Err` and leaves the world unchanged. A non-finite state after the step is an `Err` naming
//! the disc.

use super::{Scratch, World};
use crate::engine::assembly::{apply_impulses, assemble, free_velocities};
use crate::engine::cohesion::{self, CohesionReport};
use crate::engine::contacts::Contact;
use crate::engine::contacts::{Detection, detect};
use ccp_solvers::{Ccp, DOF, Residuals, SolveError, SolveInfo, Solver, Status, residuals};
use std::time::Instant;
use thiserror::Error;

/// What one step did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// Index of the step (1 for the first step).
    pub step: u64,
    /// Time at the end of the step.
    pub t: f64,
    /// Number of contacts in the CCP.
    pub contacts: usize,
    /// Kinetic energy at the end of the step.
    pub kinetic_energy: f64,
    /// The solver's report (status, iterations, own residual, time).
    pub info: SolveInfo,
    /// Residuals of the solution, computed outside the solver.
    pub residuals: Residuals,
    /// Largest overlap `max(0, −g)` at the start of the step (length).
    pub max_penetration: f64,
    /// Alert distance used for disc–disc pairs (length).
    pub alert: f64,
    /// Wall time of the whole step (seconds).
    pub time_s: f64,
    /// The cohesion law's fixed point ([`crate::engine::cohesion`]).
    pub cohesion: CohesionReport,
}

/// A step that could not be taken.
#[derive(Debug, Error)]
pub enum StepError {
    /// The solver rejected the problem or its settings.
    #[error("step {step}: solver {solver}: {source}")]
    Solve {
        /// Step index.
        step: u64,
        /// Solver name.
        solver: String,
        /// Cause.
        source: SolveError,
    },
    /// The state became NaN/Inf.
    #[error("step {step}: disc {disc}: state is not finite (solver status {status})")]
    NonFinite {
        /// Step index.
        step: u64,
        /// First disc with a non-finite state.
        disc: usize,
        /// Status of the solve of that step.
        status: Status,
    },
}

/// Plastic flow of yielding walls: a wall contact at its normal-impulse cap
/// ([`ccp_solvers::ContactLaw::at_cap`]) keeps the penetration the law let it make, `h·max(0, −u_n)` (`u_n` includes the gap term and the membrane's elastic
/// indentation), as its dent ([`crate::engine::assembly`]).
fn yield_walls(ccp: &Ccp, contacts: &mut [Contact], r: &[[f64; 3]], h: f64) {
    let u = ccp.velocities(r);
    for (a, c) in contacts.iter_mut().enumerate() {
        if c.is_wall() && ccp.laws[a].at_cap(r[a][0]) {
            c.dent += h * (-u[a][0]).max(0.0);
        }
    }
}

fn empty_info() -> SolveInfo {
    SolveInfo {
        solver_residual: 0.0,
        detail: "no contacts".into(),
        ..SolveInfo::new(Status::Converged)
    }
}

impl World {
    /// Advance the world by one step of length `self.dt`, solving the step's CCP with `solver`.
    pub fn step(&mut self, solver: &mut dyn Solver) -> Result<StepReport, StepError> {
        let start = Instant::now();
        let h = self.dt;
        let step = self.steps_done + 1;
        let nd = self.discs.len();
        let mut s = std::mem::take(&mut self.scratch);

        // Velocities at the start of the step (walls: their velocity in the step), for the
        // cohesion law's mid-step velocity.
        s.v_start.clear();
        for i in 0..nd {
            s.v_start
                .extend([self.discs.vx[i], self.discs.vy[i], self.discs.omega[i]]);
        }
        for w in &self.walls {
            s.v_start.extend([w.velocity[0], w.velocity[1], 0.0]);
        }
        let (alert_disc, max_penetration) = self.prepare(&mut s);
        // Membrane elements of compliant walls start with their wall's velocity.
        if self.wall_stiffness > 0.0 {
            for c in &s.contacts {
                if let crate::engine::contacts::Partner::Wall(w) = c.partner {
                    let v = self.walls[w as usize].velocity;
                    s.v_start.extend([v[0], v[1], 0.0]);
                }
            }
        }

        // ---- 4. solve ----
        s.r.clear();
        s.r.extend(s.contacts.iter().map(|c| c.impulse));
        let solved = if s.contacts.is_empty() {
            Ok((empty_info(), CohesionReport::default()))
        } else {
            solver.solve(&self.ccp, &mut s.r).and_then(|info| {
                // ---- 4b. the cohesion law's fixed point (crate::engine::cohesion) ----
                let (dm, dw) = (
                    self.material.cohesion_range,
                    self.wall_material.cohesion_range,
                );
                let range = move |c: &Contact| if c.is_wall() { dw } else { dm };
                let data = cohesion::StepData {
                    settings: self.cohesion,
                    h,
                    range: &range,
                    v_start: &s.v_start,
                };
                cohesion::settle(
                    &data,
                    &mut self.ccp,
                    &mut s.contacts,
                    &mut s.r,
                    solver,
                    info,
                )
            })
        };
        let (info, cohesion) = match solved {
            Ok(x) => x,
            Err(source) => {
                self.scratch = s;
                return Err(StepError::Solve {
                    step,
                    solver: solver.name(),
                    source,
                });
            }
        };

        // ---- 5. measure ----
        let res = if s.contacts.is_empty() {
            Residuals::default()
        } else {
            residuals(&self.ccp, &s.r)
        };

        // ---- 6. integrate ----
        apply_impulses(&self.ccp, &s.r, &mut s.v);
        let d = &mut self.discs;
        for i in 0..nd {
            d.vx[i] = s.v[i * DOF];
            d.vy[i] = s.v[i * DOF + 1];
            d.omega[i] = s.v[i * DOF + 2];
            d.x[i] += h * d.vx[i];
            d.y[i] += h * d.vy[i];
            d.theta[i] += h * d.omega[i];
        }
        for w in &mut self.walls {
            w.point[0] += h * w.velocity[0];
            w.point[1] += h * w.velocity[1];
        }
        for (c, r) in s.contacts.iter_mut().zip(&s.r) {
            c.impulse = *r;
        }
        if self.wall_yield > 0.0 {
            yield_walls(&self.ccp, &mut s.contacts, &s.r, h);
        }
        std::mem::swap(&mut self.contacts, &mut s.contacts);
        // Restart the clock when h changed or the time was set from outside.
        let (t0, n0, h0) = self.clock;
        if h0 != h || n0 > self.steps_done || self.time != t0 + (self.steps_done - n0) as f64 * h0 {
            self.clock = (self.time, self.steps_done, h);
        }
        self.time = self.clock.0 + (step - self.clock.1) as f64 * h;
        self.steps_done = step;
        self.scratch = s;

        if let Some(disc) = self.discs.first_non_finite() {
            return Err(StepError::NonFinite {
                step,
                disc,
                status: info.status,
            });
        }
        Ok(StepReport {
            step,
            t: self.time,
            contacts: self.contacts.len(),
            kinetic_energy: self.kinetic_energy(),
            info,
            residuals: res,
            max_penetration,
            alert: alert_disc,
            time_s: start.elapsed().as_secs_f64(),
            cohesion,
        })
    }

    /// Stages 1–3 (free velocities, detection with warm start, assembly into `self.ccp`);
    /// the contacts go to `s.contacts`. Returns (disc alert distance, max overlap).
    fn prepare(&mut self, s: &mut Scratch) -> (f64, f64) {
        let h = self.dt;
        let nd = self.discs.len();
        // ---- 1. free velocities ----
        free_velocities(&self.discs, &self.walls, self.gravity, h, &mut s.v_free0);

        // ---- 2. detect ----
        let mut vmax = 0.0f64;
        for i in 0..nd {
            let (vx, vy) = (s.v_free0[i * DOF], s.v_free0[i * DOF + 1]);
            vmax = vmax.max((vx * vx + vy * vy).sqrt());
        }
        let wmax = self
            .walls
            .iter()
            .map(|w| w.velocity[0].hypot(w.velocity[1]))
            .fold(0.0, f64::max);
        let ds = self.detection;
        let alert_disc = (ds.alert_factor * h * 2.0 * vmax)
            .max(self.material.cohesion_range)
            .max(ds.alert_min);
        let alert_wall = (ds.alert_factor * h * (vmax + wmax))
            .max(self.wall_material.cohesion_range)
            .max(ds.alert_min);
        let det = Detection {
            discs: &self.discs,
            walls: &self.walls,
            material: &self.material,
            wall_material: &self.wall_material,
            alert_disc,
            alert_wall,
            h,
        };
        detect(
            &det,
            &mut s.grid,
            &mut s.pairs,
            &self.contacts,
            &mut s.contacts,
        );
        let max_penetration = s.contacts.iter().map(|c| -c.gap).fold(0.0, f64::max);

        // ---- 3. assemble ----
        assemble(
            &self.discs,
            &self.walls,
            &s.contacts,
            &s.v_free0,
            h,
            self.wall_stiffness,
            self.wall_yield,
            &mut self.ccp,
        );
        (alert_disc, max_penetration)
    }

    /// The CCP the next step would solve from the current state, with its contacts (impulses
    /// = the warm start), without advancing the world: for benches and for recording problems.
    pub fn next_problem(&self) -> (Ccp, Vec<Contact>) {
        let mut w = self.clone();
        let mut s = std::mem::take(&mut w.scratch);
        w.prepare(&mut s);
        (w.ccp, s.contacts)
    }
}
