//! A fixed kneading segment: a prepared state kneaded at constant volume for a given number of
//! steps, with a hook before every step (for recording problems) and the per-step observables
//! (σ_x, σ_y, area, penetration) needed to compare solvers on the kneading benchmark itself.
//!
//! The wall kinematics are those of [`crate::knead::run`] (same grid, same start step): time
//! step `h = T/S` with `S = steps_per_period(T, dt, DEFAULT_EVERY)`, start step `n_0` from
//! [`start_step`], and before step n every wall gets the velocity `(p(t_{n+1}) − p)/h` towards
//! its analytic position `p(t)` on `L_x = L_0 e^{ε_x(t)}`, `L_y = L_0 e^{−ε_x(t)}` about the fixed
//! centre, and is put exactly there after the step (the one wall-driven step,
//! [`crate::knead::drive`]). The segment starts at `n_0 + skip`.

use super::error::{CompareError, Result};
use crate::engine::observables::box_stress;
use crate::engine::world::StepReport;
use crate::engine::world::World;
use crate::knead::drive::BoxDrive;
use crate::knead::run::{BoxPath, start_step};
use crate::knead::{
    DEFAULT_EVERY, KneadPhysics, KneadSignal, State, StrainMeasure, paper_amplitude_near,
    steps_per_period,
};
use ccp_solvers::Solver;
use std::time::Instant;

/// What defines a kneading segment (everything but the solver).
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// Natural strain amplitude A.
    pub amplitude: f64,
    /// Requested time step (rounded down to the kneading grid).
    pub dt: f64,
    /// Material and rate number.
    pub physics: KneadPhysics,
    /// Steps kneaded before the segment (not measured, not recorded).
    pub skip: u64,
    /// Steps of the segment.
    pub steps: u64,
}

impl Segment {
    /// A segment with the paper's amplitude for the state's volume fraction unless given.
    pub fn for_state(
        state: &State,
        amplitude: Option<f64>,
        dt: f64,
        ic: Option<f64>,
        skip: u64,
        steps: u64,
    ) -> Result<Segment> {
        let nu = state.volume_fraction();
        let amplitude = match amplitude {
            Some(a) => a,
            None => paper_amplitude_near(nu).ok_or(CompareError::NoAmplitude { nu })?,
        };
        let mut physics = KneadPhysics::default();
        if let Some(ic) = ic {
            physics.ic = ic;
        }
        physics.validate().map_err(CompareError::Ic)?;
        if steps == 0 {
            return Err(CompareError::Steps);
        }
        // Every measured step is kept in memory (its report and observables).
        crate::limits::check_items::<SegmentStep>("--steps (measured steps)", steps as u128)?;
        Ok(Segment {
            amplitude,
            dt,
            physics,
            skip,
            steps,
        })
    }

    /// The signal.
    pub fn signal(&self) -> Result<KneadSignal> {
        KneadSignal::new(self.amplitude, StrainMeasure::Natural).map_err(CompareError::Amplitude)
    }

    /// The grid time step h.
    pub fn h(&self) -> Result<f64> {
        let sig = self.signal()?;
        let spp =
            steps_per_period(sig.period(), self.dt, DEFAULT_EVERY).map_err(CompareError::Dt)?;
        Ok(sig.period() / spp as f64)
    }

    /// The world of a state for this segment: the state's discs inside its box walls.
    ///
    /// Not [`State::to_world`]: that validates with the 1e-9 start-overlap tolerance meant for
    /// typed scenes, while a compacted state carries the overlaps of its compaction run
    /// (`kneader prepare` accepts up to 1e-3 r); the gap term removes them. Every other check
    /// of [`World::validate`] holds for a state read by [`State::read`] (finite numbers,
    /// positive radii), and the materials come from [`KneadPhysics`].
    pub fn world(&self, state: &State) -> Result<World> {
        let mut w = state.unvalidated_world(
            self.h()?,
            self.physics.disc_material(),
            self.physics.wall_material(),
        );
        self.physics.configure(&mut w);
        Ok(w)
    }
}

/// One step of a segment, measured.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentStep {
    /// Time at the end of the step.
    pub t: f64,
    /// Wall stress σ_x (reduced: σ r / F_c).
    pub sigma_x: f64,
    /// Wall stress σ_y (reduced).
    pub sigma_y: f64,
    /// Relative area error |L_x L_y − L_0²| / L_0².
    pub area_rel_err: f64,
    /// Largest overlap at the start of the step.
    pub max_penetration: f64,
    /// The step's report.
    pub report: StepReport,
}

/// Knead `world` through the segment with `solver`, calling `before(world)` before every step of
/// the segment (not during `skip`) and returning the measured steps and the wall time (s) of the
/// segment's steps (hooks excluded).
pub fn run_segment(
    world: &mut World,
    seg: &Segment,
    solver: &mut dyn Solver,
    mut before: impl FnMut(&World) -> Result<()>,
) -> Result<(Vec<SegmentStep>, f64)> {
    let sig = seg.signal()?;
    let h = seg.h()?;
    let drive = BoxDrive::new(world, h).ok_or(CompareError::StateNoBox)?;
    let extent = world.box_extent().ok_or(CompareError::StateNoBox)?;
    let (n0, _eps0) = start_step(extent.1 - extent.0, extent.3 - extent.2, &sig, h)?;
    let path = BoxPath::of_box(extent, sig);
    let l0 = path.l0;
    let fc = seg.physics.cohesion();
    world.dt = h;
    world.time = n0 as f64 * h;
    crate::limits::check_items::<SegmentStep>("--steps (measured steps)", seg.steps as u128)?;
    let end = i64::try_from(seg.skip as u128 + seg.steps as u128)
        .ok()
        .and_then(|len| n0.checked_add(len))
        .ok_or(CompareError::TooManySteps {
            skip: seg.skip,
            steps: seg.steps,
        })?;
    let mut out = Vec::with_capacity(seg.steps as usize);
    let mut wall = 0.0;
    for n in n0..end {
        let t1 = (n + 1) as f64 * h;
        let target = path.walls_at(t1);
        let measured = n >= n0 + seg.skip as i64;
        if measured {
            // The hook sees the world about to step (walls moving), as the step will.
            drive.aim(world, target);
            before(world)?;
        }
        let start = Instant::now();
        let rep = drive.step(world, solver, target)?;
        world.time = t1;
        if measured {
            wall += start.elapsed().as_secs_f64();
            let s = box_stress(world).ok_or(CompareError::BoxStress)?;
            out.push(SegmentStep {
                t: t1,
                sigma_x: s.sigma_x / fc,
                sigma_y: s.sigma_y / fc,
                area_rel_err: ((s.lx * s.ly) - l0 * l0).abs() / (l0 * l0),
                max_penetration: rep.max_penetration,
                report: rep,
            });
        }
    }
    Ok((out, wall))
}
