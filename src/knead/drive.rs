//! The one wall-driven step, shared by kneading ([`super::knead`]), compaction
//! ([`super::compact`]) and kneading segments ([`crate::compare::segment`]).
//!
//! The four box walls follow a prescribed path: before a step every wall gets the velocity
//! `v = (p_target − p_current) / h` along its axis (left/right along x, bottom/top along y),
//! the world steps, and the walls are then put exactly on their targets, so that positions
//! never accumulate round-off (the target comes from the analytic path, see [`super::run`]).

use crate::engine::world::{StepError, StepReport, World};
use ccp_solvers::Solver;

/// The box walls of a world and the time step they are driven with.
#[derive(Clone, Copy, Debug)]
pub struct BoxDrive {
    /// World indices of the left, right, bottom and top walls.
    walls: [usize; 4],
    /// Time step h.
    h: f64,
}

impl BoxDrive {
    /// The box of `world`, driven with time step `h`; `None` if the world has no box.
    pub fn new(world: &World, h: f64) -> Option<BoxDrive> {
        let b = world.box_walls?;
        Some(BoxDrive {
            walls: [b.left, b.right, b.bottom, b.top],
            h,
        })
    }

    /// Give every wall the velocity that takes it to `target` (left, right, bottom, top) in one
    /// step. [`BoxDrive::step`] does this itself; call it only to look at the world as it is
    /// about to step (recording its problem).
    pub fn aim(&self, world: &mut World, target: [f64; 4]) {
        for (q, &wi) in self.walls.iter().enumerate() {
            let axis = q / 2; // 0: x for left/right, 1: y for bottom/top
            let w = &mut world.walls[wi];
            w.velocity = [0.0, 0.0];
            w.velocity[axis] = (target[q] - w.point[axis]) / self.h;
        }
    }

    /// One step with the walls driven to `target`, where they are put exactly afterwards.
    pub fn step(
        &self,
        world: &mut World,
        solver: &mut dyn Solver,
        target: [f64; 4],
    ) -> Result<StepReport, StepError> {
        self.aim(world, target);
        let rep = world.step(solver)?;
        for (q, &wi) in self.walls.iter().enumerate() {
            world.walls[wi].point[q / 2] = target[q];
        }
        Ok(rep)
    }

    /// Stop the walls.
    pub fn stop(&self, world: &mut World) {
        for &wi in &self.walls {
            world.walls[wi].velocity = [0.0, 0.0];
        }
    }
}

/// Solver counters of a run of steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepCounts {
    /// Steps taken.
    pub steps: u64,
    /// Solver iterations, summed over steps.
    pub iterations: u64,
    /// The solvers' inner work (`SolveInfo::inner_iterations`: NSGS sweeps including focus
    /// visits in sweep equivalents, Clarabel IPM iterations), summed over steps. Absent from
    /// checkpoints written before it existed: read as 0 there.
    #[serde(default)]
    pub inner_iterations: u64,
    /// Steps whose solve did not converge.
    pub nonconverged: u64,
    /// Steps where the overlap guard had to tighten the tolerance.
    pub tightened: u64,
    /// Steps whose impulses came from the guard's fallback solver.
    pub fallback: u64,
    /// Wall time in the solver (s).
    pub solve_s: f64,
}

impl StepCounts {
    /// Count one step.
    pub fn add(&mut self, rep: &StepReport) {
        self.steps += 1;
        self.iterations += rep.info.iterations as u64;
        self.inner_iterations += rep.info.inner_iterations as u64;
        self.solve_s += rep.info.time_s;
        if !rep.info.status.is_converged() {
            self.nonconverged += 1;
        }
        if rep.info.tightened_to.is_some() {
            self.tightened += 1;
        }
        if rep.info.fallback {
            self.fallback += 1;
        }
    }
}
