//! Driving a world through the kneading signal.
//!
//! **Time grid.** The time step is `h = T / S` with `S` (steps per period) a multiple of
//! `4K` (K = steps per sample), so the switching points `t = kT/4` and the sample blocks fall on
//! the grid for every preparation: step `n` runs from `t_n = n h` to `t_{n+1}`, and times are
//! computed as `n h` (never accumulated), so both preparations sample at identical phases.
//!
//! **Start.** The initial box (from the preparation) defines the centre `(c_x, c_y)`, the
//! square side `L_0 = √(L_x L_y)` and the initial strain `ε_0 = ½ ln(L_x/L_y)`, which must lie in
//! `[−A, A]`. Kneading starts on the rising branch where `ε_x(t) = ε_0`, `t_0 = ε_0 − A`, rounded
//! to the grid: a compacted ballistic rectangle (`ε_0 = A`) starts at `t_0 = 0`, a square DLA
//! sample (`ε_0 = 0`) at `t_0 = −T/4` (paper, Fig. 3). The run ends at `t = P·T`.
//!
//! **Walls** move symmetrically about the fixed centre. Before step n the velocities are set to
//! `v = (p(t_{n+1}) − p_current) / h` for every wall (left/right at `∓L̇_x/2`, bottom/top at
//! `∓L̇_y/2`; the mean velocity of the step along the exact exponential), and after the step
//! the positions are set exactly to `p(t_{n+1})` from the analytic `L_x(t) = L_0 e^{ε_x(t)}`,
//! `L_y = L_0 e^{−ε_x(t)}`. So positions never accumulate round-off and the area is `L_0²` to a
//! few ulps at every step (checked in `area_rel_err` and in `tests/knead_protocol.rs`).

use super::drive::{BoxDrive, StepCounts};
use super::guard::Guarded;
use super::observe::{Accumulator, SampleRow};
use super::physics::{KneadPhysics, PhysicsError};
use super::signal::KneadSignal;
use super::state::State;
use super::strut;
use crate::engine::world::{StepError, World, WorldError};
use crate::prepare::Sample;
use ccp_solvers::{SettingsError, Solver, SolverSpec};
use std::time::Instant;
use thiserror::Error;

/// A kneading run that could not be done.
#[derive(Debug, Error)]
pub enum KneadError {
    /// The world has no box.
    #[error("the initial state has no box")]
    NoBox,
    /// The initial box is not a kneading rectangle of this amplitude.
    #[error(
        "initial box {lx} x {ly} has strain eps_0 = ln(Lx/Ly)/2 = {eps0:.6}, outside the kneading range +-{amplitude} \
         (natural strain); use a larger amplitude or a box prepared for this one"
    )]
    BoxOutOfRange {
        /// Box width.
        lx: f64,
        /// Box height.
        ly: f64,
        /// Its strain.
        eps0: f64,
        /// Natural amplitude.
        amplitude: f64,
    },
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// Bad physics parameters.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// Bad solver settings.
    // The wrapped error is the source; the binary prints the chain joined with ": ", so the
    // message must not repeat it.
    #[error("solver")]
    Solver(#[from] SettingsError),
    /// The prepared sample is not a valid world.
    #[error("prepared sample")]
    World(#[from] WorldError),
    /// A step failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The step observer (VTK output, movie frames) failed; its error, unchanged.
    #[error(transparent)]
    Observer(Box<dyn std::error::Error + Send + Sync>),
    /// Saving the run's checkpoint failed; its error, unchanged.
    #[error(transparent)]
    Checkpoint(Box<dyn std::error::Error + Send + Sync>),
}

/// Settings of one kneading run.
#[derive(Clone, Debug, PartialEq)]
pub struct KneadSettings {
    /// The strain signal.
    pub signal: KneadSignal,
    /// Periods after t = 0 (the run ends at P·T).
    pub periods: usize,
    /// Steps per period S (a multiple of 4·every; see [`steps_per_period`]).
    pub steps_per_period: usize,
    /// Steps per sample row K.
    pub every: usize,
    /// Solver.
    pub solver: SolverSpec,
    /// Material and rate number.
    pub physics: KneadPhysics,
    /// Record the state at t = k·T for these k.
    pub snapshot_periods: Vec<usize>,
    /// Overlap guard ([`crate::knead::guard`]); `None`: the bare solver.
    pub guard: Option<GuardSettings>,
}

/// Settings of the overlap guard ([`crate::knead::guard`]).
#[derive(Clone, Debug, PartialEq)]
pub struct GuardSettings {
    /// Overlap budget per step (units of r).
    pub budget: f64,
    /// Ten-fold tightenings allowed.
    pub levels: usize,
    /// Solver (at its tolerance) tried when every level is over budget.
    pub fallback: Option<SolverSpec>,
}

impl Default for GuardSettings {
    fn default() -> Self {
        GuardSettings {
            budget: super::guard::DEFAULT_OVERLAP_BUDGET,
            levels: super::guard::DEFAULT_LEVELS,
            fallback: None,
        }
    }
}

/// The solver of a run: `spec`'s, guarded if asked.
pub fn build_solver(
    spec: &SolverSpec,
    guard: Option<GuardSettings>,
    h: f64,
) -> Result<Box<dyn Solver + Send>, KneadError> {
    match guard {
        None => Ok(spec.build()?),
        Some(g) => {
            if !(g.budget.is_finite() && g.budget > 0.0) {
                return Err(KneadError::Settings(format!(
                    "overlap budget {} must be finite and > 0",
                    g.budget
                )));
            }
            let guarded = Guarded::new(spec.build()?, g.levels, h, g.budget);
            Ok(Box::new(match &g.fallback {
                Some(f) => guarded.with_fallback(f.build()?),
                None => guarded,
            }))
        }
    }
}

/// A time step or sampling interval that gives no kneading grid.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum StepsPerPeriodError {
    /// dt not finite or not positive.
    #[error("time step dt = {0} must be finite and > 0 (units 1/|eps_dot|)")]
    Dt(f64),
    /// `every` = 0.
    #[error("sampling interval --every must be at least 1 step")]
    Every,
    /// A dt so small that a period has more than 10⁹ steps.
    #[error("time step dt = {0} gives more than 1e9 steps per period")]
    TooMany(f64),
}

/// Steps per period for a requested time step: the smallest multiple of `4·every` with
/// `T/S ≤ dt`.
pub fn steps_per_period(period: f64, dt: f64, every: usize) -> Result<usize, StepsPerPeriodError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepsPerPeriodError::Dt(dt));
    }
    if every == 0 {
        return Err(StepsPerPeriodError::Every);
    }
    let q = 4 * every;
    let s = (period / dt / q as f64).ceil().max(1.0);
    if s > 1e9 {
        return Err(StepsPerPeriodError::TooMany(dt));
    }
    Ok(s as usize * q)
}

/// Relative change of the time step above which its rounding to the kneading grid is said
/// (stderr and `summary.md`).
pub const DT_ROUNDING_NOTE: f64 = 0.01;

/// The note on a time step `requested` rounded to `used` (the grid of [`steps_per_period`]),
/// when the rounding changed it by more than [`DT_ROUNDING_NOTE`].
pub fn dt_rounding(requested: f64, used: f64) -> Option<String> {
    let change = (used - requested) / requested;
    (change.abs() > DT_ROUNDING_NOTE).then(|| {
        format!(
            "dt {requested:e} rounded to {used:.6e} ({:+.1} %) so that a period is a whole number of sample blocks",
            100.0 * change
        )
    })
}

impl KneadSettings {
    /// Time step h = T / S.
    pub fn dt(&self) -> f64 {
        self.signal.period() / self.steps_per_period as f64
    }

    /// Check the settings.
    pub fn validate(&self) -> Result<(), KneadError> {
        let bad = |s: String| Err(KneadError::Settings(s));
        if self.every == 0 {
            return bad("sampling interval every must be at least 1 step".into());
        }
        if self.steps_per_period == 0 || !self.steps_per_period.is_multiple_of(4 * self.every) {
            return bad(format!(
                "steps per period {} must be a positive multiple of 4 x every = {}",
                self.steps_per_period,
                4 * self.every
            ));
        }
        if self.periods == 0 {
            return bad("periods must be at least 1".into());
        }
        // The sample rows are kept in memory: refuse a run whose rows cannot fit.
        let rows = (self.periods as u128 * self.steps_per_period as u128) / self.every as u128 + 2;
        crate::limits::check_items::<SampleRow>(
            "periods x steps per period / every (sample rows)",
            rows,
        )
        .map_err(|e| KneadError::Settings(e.to_string()))?;
        self.physics.validate()?;
        self.solver.validate()?;
        if let Some(g) = &self.guard {
            // The tightest level's tolerance tol/10^levels must still be a positive number.
            let tightest = self.solver.tol() / 10f64.powi(g.levels.min(400) as i32);
            if !(tightest >= f64::MIN_POSITIVE) {
                return bad(format!(
                    "guard levels {}: tol {:e} / 10^{} is not a usable tolerance",
                    g.levels,
                    self.solver.tol(),
                    g.levels
                ));
            }
        }
        Ok(())
    }
}

/// What a kneading run produced.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct KneadOutput {
    /// Sample rows in time order.
    pub rows: Vec<SampleRow>,
    /// States at t = k·T (k, state).
    pub snapshots: Vec<(usize, State)>,
    /// The same instants with the contacts and forces of their last step (k, frame).
    pub snapshot_frames: Vec<(usize, crate::knead::frame::Frame)>,
    /// Start time t_0.
    pub t_start: f64,
    /// Initial strain ε_0.
    pub eps0: f64,
    /// Square side L_0.
    pub l0: f64,
    /// Steps and solver counters.
    pub counts: StepCounts,
    /// Wall time (s).
    pub wall_s: f64,
}

/// Where the box walls have to be at time t: the square of side `l0` about `(cx, cy)`
/// strained by the signal.
#[derive(Clone, Copy, Debug)]
pub struct BoxPath {
    /// Centre x.
    pub cx: f64,
    /// Centre y.
    pub cy: f64,
    /// Side of the square of the same area, `L_0`.
    pub l0: f64,
    /// The strain signal.
    pub signal: KneadSignal,
}

impl BoxPath {
    /// The path of the box `(x0, x1, y0, y1)` for `signal`.
    pub fn of_box((x0, x1, y0, y1): (f64, f64, f64, f64), signal: KneadSignal) -> BoxPath {
        BoxPath {
            cx: 0.5 * (x0 + x1),
            cy: 0.5 * (y0 + y1),
            l0: ((x1 - x0) * (y1 - y0)).sqrt(),
            signal,
        }
    }

    /// (left, right, bottom, top) at t.
    pub fn walls_at(&self, t: f64) -> [f64; 4] {
        let (lx, ly) = self.signal.lengths(self.l0, t);
        [
            self.cx - 0.5 * lx,
            self.cx + 0.5 * lx,
            self.cy - 0.5 * ly,
            self.cy + 0.5 * ly,
        ]
    }
}

/// The start step `n_0` (t_0 = n_0 h) and ε_0 of a box for a signal.
pub fn start_step(
    lx: f64,
    ly: f64,
    signal: &KneadSignal,
    h: f64,
) -> Result<(i64, f64), KneadError> {
    let a = signal.amplitude;
    let eps0 = 0.5 * (lx / ly).ln();
    // Compaction stops within a step of its target: allow 1e-3 relative slack on the range.
    if !(eps0.abs() <= a * (1.0 + 1e-3)) {
        return Err(KneadError::BoxOutOfRange {
            lx,
            ly,
            eps0,
            amplitude: a,
        });
    }
    let t0 = eps0.min(a) - a;
    Ok(((t0 / h).round() as i64, eps0))
}

/// Knead `world` (discs in a box, materials set) with `settings`, calling `progress(steps)`
/// after every sample block. The world's dt is set to the settings' h.
pub fn knead(
    world: &mut World,
    settings: &KneadSettings,
    progress: impl FnMut(u64),
) -> Result<KneadOutput, KneadError> {
    knead_observed(world, settings, progress, |_, _| {
        Ok::<(), std::convert::Infallible>(())
    })
}

/// [`knead`], calling `observe(world, n)` after every step with the world at `t = n h` (step
/// indices on the run's grid: `n0 + 1 ..= P S`); an observer error stops the run
/// ([`KneadError::Observer`]).
pub fn knead_observed<E>(
    world: &mut World,
    settings: &KneadSettings,
    progress: impl FnMut(u64),
    observe: impl FnMut(&World, i64) -> Result<(), E>,
) -> Result<KneadOutput, KneadError>
where
    E: std::error::Error + Send + Sync + 'static,
{
    knead_resumable(world, settings, None, progress, observe, |_, _| {
        Ok::<(), std::convert::Infallible>(())
    })
}

/// Where a kneading run stands between two steps: with the world, everything
/// [`knead_resumable`] needs to continue it bit for bit. The solvers keep no state between
/// solves that changes their result ([`crate::knead::guard`]) and a step rebuilds its problem
/// from the world, so this and the world are the whole state of a run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct KneadProgress {
    /// The box when kneading started (xmin, xmax, ymin, ymax): the strain path is built on it.
    extent0: (f64, f64, f64, f64),
    /// The next step: steps `n0 + 1 ..= next` are done (the world is at `t = next h`).
    pub next: i64,
    /// First step of the sample block under way.
    block_start: i64,
    /// The block's sums and the strut window (which runs across blocks).
    acc: Accumulator,
    /// The output so far; its `wall_s` is the kneading's wall time so far (s).
    pub out: KneadOutput,
}

/// [`knead_observed`], continued from `resume` (with the world it was taken with) when given,
/// calling `checkpoint(world, progress)` before the first step and after every sample block
/// (the world between two steps): saving both there and passing them back later continues the
/// run with the same bits as if it had not stopped. A checkpoint error stops the run
/// ([`KneadError::Checkpoint`]).
pub fn knead_resumable<E, C>(
    world: &mut World,
    settings: &KneadSettings,
    resume: Option<KneadProgress>,
    mut progress: impl FnMut(u64),
    mut observe: impl FnMut(&World, i64) -> Result<(), E>,
    mut checkpoint: impl FnMut(&World, &KneadProgress) -> Result<(), C>,
) -> Result<KneadOutput, KneadError>
where
    E: std::error::Error + Send + Sync + 'static,
    C: std::error::Error + Send + Sync + 'static,
{
    settings.validate()?;
    let start = Instant::now();
    let h = settings.dt();
    let drive = BoxDrive::new(world, h).ok_or(KneadError::NoBox)?;
    let extent = match &resume {
        Some(p) => p.extent0,
        None => world.box_extent().ok_or(KneadError::NoBox)?,
    };
    let (lx, ly) = (extent.1 - extent.0, extent.3 - extent.2);
    let sig = settings.signal;
    let period = sig.period();
    let s = settings.steps_per_period as i64;
    let (n0, eps0) = start_step(lx, ly, &sig, h)?;
    let path = BoxPath::of_box(extent, sig);
    let area0 = path.l0 * path.l0;
    let fc = settings.physics.cohesion();
    let n_end = settings.periods as i64 * s;
    let k = settings.every as i64;
    let mut st = match resume {
        Some(p) => {
            if !(n0..=n_end).contains(&p.next) || (world.dt - h).abs() > 1e-12 * h {
                return Err(KneadError::Settings(format!(
                    "the saved run is at step {} with dt = {:e}, outside these settings (steps {n0}..{n_end}, dt = {h:e})",
                    p.next, world.dt
                )));
            }
            p
        }
        None => {
            world.dt = h;
            world.time = n0 as f64 * h;
            settings.physics.configure(world);
            KneadProgress {
                extent0: extent,
                next: n0,
                block_start: n0,
                acc: Accumulator::new(settings.physics.strut_force(), strut::window_steps(h)),
                out: KneadOutput {
                    rows: Vec::with_capacity(((n_end - n0) / k + 1) as usize),
                    snapshots: Vec::new(),
                    snapshot_frames: Vec::new(),
                    t_start: n0 as f64 * h,
                    eps0,
                    l0: path.l0,
                    counts: StepCounts::default(),
                    wall_s: 0.0,
                },
            }
        }
    };
    let wall_before = st.out.wall_s;
    let mut solver = build_solver(&settings.solver, settings.guard.clone(), h)?;
    let mut save = |world: &World, st: &mut KneadProgress| {
        st.out.wall_s = wall_before + start.elapsed().as_secs_f64();
        checkpoint(world, st).map_err(|e| KneadError::Checkpoint(Box::new(e)))
    };
    save(world, &mut st)?;
    for n in st.next..n_end {
        let t1 = (n + 1) as f64 * h;
        let target = path.walls_at(t1);
        let rep = drive.step(world, solver.as_mut(), target)?;
        world.time = t1;
        st.next = n + 1;
        st.out.counts.add(&rep);
        st.acc.add(world, &rep, Some(area0));
        observe(world, n + 1).map_err(|e| KneadError::Observer(Box::new(e)))?;
        let block_end = (n + 1).rem_euclid(k) == 0 || n + 1 == n_end;
        if block_end {
            let tc = 0.5 * (st.block_start + n + 1) as f64 * h;
            let (lxe, lye) = (target[1] - target[0], target[3] - target[2]);
            st.out
                .rows
                .push(st.acc.take(tc, tc / period, sig.eps_x(tc), lxe, lye, fc));
            st.block_start = n + 1;
            progress(st.out.counts.steps);
        }
        if (n + 1) > 0 && (n + 1) % s == 0 {
            let kp = ((n + 1) / s) as usize;
            if settings.snapshot_periods.contains(&kp) {
                st.out
                    .snapshots
                    .push((kp, State::of_world(world).expect("box")));
                st.out
                    .snapshot_frames
                    .push((kp, crate::knead::frame::Frame::of_world(world)));
            }
        }
        if block_end && n + 1 < n_end {
            save(world, &mut st)?;
        }
    }
    let mut out = st.out;
    out.wall_s = wall_before + start.elapsed().as_secs_f64();
    Ok(out)
}

/// How a sample is precompacted (issue 4; the left part of the paper's Fig. 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compaction {
    /// The top wall moves down, `L_y(t) = L_y(0) e^{−t}` (ε̇_y = −1), floor and sides fixed.
    Uniaxial,
    /// The square shrinks symmetrically about its centre, `L(t) = L(0) e^{−t}` (ε̇_x = ε̇_y = −1).
    Biaxial,
}

/// Result of a compaction.
#[derive(Clone, Debug)]
pub struct CompactionOutput {
    /// Sample rows; `t` runs from `−t_c` to 0 (0 = end of compaction), `t_over_t` is `t/T` of
    /// the kneading period passed in, `eps_x` is `½ ln(L_x/L_y)`.
    pub rows: Vec<SampleRow>,
    /// Duration t_c (units 1/|ε̇|).
    pub duration: f64,
    /// Steps and solver counters.
    pub counts: StepCounts,
    /// Wall time (s).
    pub wall_s: f64,
}

/// Settings of a compaction ([`compact`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CompactionSettings {
    /// How the box shrinks.
    pub mode: Compaction,
    /// Target volume fraction.
    pub nu: f64,
    /// Requested time step (rounded down so that the last step ends on the target).
    pub dt: f64,
    /// Steps per sample row.
    pub every: usize,
    /// Solver (guarded with the default [`GuardSettings`]).
    pub solver: SolverSpec,
    /// Material and rate number.
    pub physics: KneadPhysics,
    /// Kneading period T: only labels the rows (`t/T`).
    pub period: f64,
}

/// A raw sample compacted by [`compact_sample`].
#[derive(Clone, Debug)]
pub struct Compacted {
    /// The raw sample at rest in its box, before compaction.
    pub initial: State,
    /// The world after compaction (walls at rest), ready to knead.
    pub world: World,
    /// The compaction's rows and counters.
    pub output: CompactionOutput,
}

/// The one prepare-and-compact of `kneader prepare` and the experiment: the raw `sample` at
/// rest in its box (the materials of `settings.physics`), compacted with `settings`.
pub fn compact_sample(
    sample: &Sample,
    settings: &CompactionSettings,
    progress: impl FnMut(u64),
) -> Result<Compacted, KneadError> {
    let initial = State::at_rest(sample);
    let p = &settings.physics;
    let mut world = initial.to_world(settings.dt, p.disc_material(), p.wall_material())?;
    let output = compact(&mut world, settings, progress)?;
    Ok(Compacted {
        initial,
        world,
        output,
    })
}

/// Compact the world's box at logarithmic strain rate 1 until its area is `disc_area / nu`.
///
/// The duration is `t_c = ln(A_0/A_1)` (uniaxial) or `½ ln(A_0/A_1)` (biaxial); the step is
/// `h = t_c / ⌈t_c / dt⌉` so that the last step ends exactly on the target box (walls set
/// exactly as in [`knead`]). Afterwards the walls are at rest. Errors if the box is already
/// denser than the target. The solver is guarded with the default [`GuardSettings`].
pub fn compact(
    world: &mut World,
    settings: &CompactionSettings,
    mut progress: impl FnMut(u64),
) -> Result<CompactionOutput, KneadError> {
    let CompactionSettings {
        mode,
        nu,
        dt,
        every,
        ref solver,
        ref physics,
        period,
    } = *settings;
    let start = Instant::now();
    let (x0, x1, y0, y1) = world.box_extent().ok_or(KneadError::NoBox)?;
    let disc_area: f64 = (0..world.discs.len()).map(|i| world.discs.mass(i)).sum();
    let (a0, a1) = ((x1 - x0) * (y1 - y0), disc_area / nu);
    if !(nu.is_finite() && nu > 0.0 && nu < 1.0) {
        return Err(KneadError::Settings(format!(
            "target volume fraction {nu} must be in (0, 1)"
        )));
    }
    if !(a1 < a0) {
        return Err(KneadError::Settings(format!(
            "the sample (nu = {:.4}) is already at or above the target volume fraction {nu}",
            disc_area / a0
        )));
    }
    if !(dt.is_finite() && dt > 0.0) || every == 0 {
        return Err(KneadError::Settings(format!(
            "compaction: dt = {dt} must be > 0 and every = {every} >= 1"
        )));
    }
    let duration = match mode {
        Compaction::Uniaxial => (a0 / a1).ln(),
        Compaction::Biaxial => 0.5 * (a0 / a1).ln(),
    };
    let n_steps = (duration / dt).ceil().max(1.0) as i64;
    let h = duration / n_steps as f64;
    let (cx, cy, lx0, ly0) = (0.5 * (x0 + x1), 0.5 * (y0 + y1), x1 - x0, y1 - y0);
    // Wall positions after step n (n = n_steps exactly on the target).
    let walls_at = |n: i64| -> [f64; 4] {
        let f = if n == n_steps {
            None
        } else {
            Some((-(n as f64) * h).exp())
        };
        match mode {
            Compaction::Uniaxial => [x0, x1, y0, y0 + f.map_or(a1 / lx0, |f| ly0 * f)],
            Compaction::Biaxial => {
                let (lx, ly) = f.map_or_else(
                    || ((a1 * lx0 / ly0).sqrt(), (a1 * ly0 / lx0).sqrt()),
                    |f| (lx0 * f, ly0 * f),
                );
                [cx - 0.5 * lx, cx + 0.5 * lx, cy - 0.5 * ly, cy + 0.5 * ly]
            }
        }
    };
    world.dt = h;
    let drive = BoxDrive::new(world, h).ok_or(KneadError::NoBox)?;
    let mut s = build_solver(solver, Some(GuardSettings::default()), h)?;
    let fc = physics.cohesion();
    physics.configure(world);
    let mut acc = Accumulator::new(physics.strut_force(), strut::window_steps(h));
    let mut out = CompactionOutput {
        rows: Vec::new(),
        duration,
        counts: StepCounts::default(),
        wall_s: 0.0,
    };
    let k = every as i64;
    let mut block_start = 0;
    for n in 0..n_steps {
        let target = walls_at(n + 1);
        let rep = drive.step(world, s.as_mut(), target)?;
        out.counts.add(&rep);
        acc.add(world, &rep, None);
        // Blocks are counted back from the end so that the last block ends on the target.
        if (n_steps - n - 1) % k == 0 {
            let tc = 0.5 * (block_start + n + 1) as f64 * h - duration;
            let (lx, ly) = (target[1] - target[0], target[3] - target[2]);
            out.rows
                .push(acc.take(tc, tc / period, 0.5 * (lx / ly).ln(), lx, ly, fc));
            block_start = n + 1;
            progress(out.counts.steps);
        }
    }
    drive.stop(world);
    out.wall_s = start.elapsed().as_secs_f64();
    Ok(out)
}
