//! # The kneading experiment (paper §3, Figs. 2–5)
//!
//! An experiment is a list of independent **runs**: for every volume fraction ν of the
//! configuration, both preparations (type 1: ballistic deposit + uniaxial compaction; type 2:
//! DLA cluster + biaxial compaction), `R` repetitions each with their own seed. One run =
//! prepare (seeded) → compact to ν (recorded) → knead `P` periods at constant volume.
//!
//! **Layout** of an experiment directory `DIR`:
//! - `experiment.toml` — the configuration ([`Config`]); a rerun or an aggregation must match it;
//! - `runs/<prep>-nu<ν>-r<k>/` — one finished run, written atomically (it exists complete or not
//!   at all): `run.toml` (identity, seed, counters), `compaction.csv`, `series.csv` (columns
//!   [`crate::knead::COLUMNS`]), `compacted/` and `cycle1/` (state, `contacts.csv` and the
//!   force-chain picture `snapshot.{svg,png}`), with `--vtk-every` `vtk/` and with `--movie`
//!   (run 0 of each preparation) `movie.png` ([`crate::views`]);
//! - after the analysis ([`analysis`]): `curves/*.csv`, `figures/*.{svg,png}`, `summary.md`
//!   (deterministic: computed only from the run files) and `timing.md` (wall times).
//!
//! **Resume and distribution.** Finished runs are skipped, and a run in progress saves a
//! checkpoint every ten minutes from which the next attempt continues it ([`checkpoint`]), so
//! rerunning an interrupted command continues where it stopped; `--runs a..b` computes a
//! subset of the global run list (see [`Config::run_list`]) into the same layout, and [`aggregate`] merges directories. The
//! analysis reads only the run files, whose numbers are written in shortest round-trip form, so
//! a resumed, a distributed and a single-machine experiment give bit-identical results.

pub mod analysis;
pub mod batch;
pub mod checkpoint;
pub mod error;
pub mod limit;

use crate::engine::world::World;
use crate::knead::frame::Frame;
use crate::knead::physics::KneadPhysics;
use crate::knead::run::KneadError;
use crate::knead::{
    Compacted, Compaction, CompactionSettings, KneadProgress, KneadSettings, KneadSignal,
    StrainMeasure, compact_sample, knead_resumable, observe, steps_per_period,
};
use crate::output::{AtomicDir, write_atomic};
use crate::prepare::ballistic::{BallisticParams, DepositWidth, deposit};
use crate::prepare::dla::{DlaParams, grow};
use crate::prepare::{Radii, Sample};
use crate::views::{RunViews, ViewRequest, save_state};
use batch::{BatchOptions, Jobs, Outcome};
use ccp_solvers::SolverSpec;
pub use checkpoint::CheckpointPolicy;
use checkpoint::{Prepared, RunCheckpoint};
pub use error::ExperimentError;
use error::Result;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Default polydispersity: radii uniform in [0.9, 1.1]. Monodisperse discs resting on a flat
/// wall are exactly collinear; compressed along the wall such a row is a strut the rigid
/// contact law cannot shorten (the step's CCP becomes infeasible and the solver lets discs
/// interpenetrate; measured in `notes/kneading.md`). A ±10 % spread kinks every such row so that
/// it can buckle off the wall.
pub const DEFAULT_RADIUS_SPREAD: f64 = 0.1;

/// The two preparations of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Prep {
    /// Type 1: ballistic deposit, compacted uniaxially in the deposition direction.
    Ballistic,
    /// Type 2: off-lattice DLA cluster in a square box, compacted biaxially.
    Dla,
}

impl Prep {
    /// Both, in the order of the run list.
    pub const ALL: [Prep; 2] = [Prep::Ballistic, Prep::Dla];

    /// Stable name (directory names, CSV files).
    pub fn as_str(self) -> &'static str {
        match self {
            Prep::Ballistic => "ballistic",
            Prep::Dla => "dla",
        }
    }

    /// Label in figures.
    pub fn label(self) -> &'static str {
        match self {
            Prep::Ballistic => "type 1 (ballistic, uniaxial)",
            Prep::Dla => "type 2 (DLA, biaxial)",
        }
    }
}

impl fmt::Display for Prep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The named configurations of [`Config::preset`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// A smoke test of the machinery (seconds), not physics: coarse step and tolerance.
    Tiny,
    /// N = 100, ν = 0.42, 3 runs, 3 periods (minutes).
    Quick,
    /// The paper's statistics: N = 1000, ν = 0.42 and 0.63, 20 runs, 10 periods.
    Paper,
    /// The quasi-static limit study ([`limit`]): its base configuration (the quick preset at
    /// N = 60), varied by the study.
    Limit,
}

impl Preset {
    /// All presets, in the order of help texts.
    pub const ALL: [Preset; 4] = [Preset::Tiny, Preset::Quick, Preset::Paper, Preset::Limit];

    /// Stable name.
    pub fn as_str(self) -> &'static str {
        match self {
            Preset::Tiny => "tiny",
            Preset::Quick => "quick",
            Preset::Paper => "paper",
            Preset::Limit => "limit",
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A preset name that does not exist.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown preset '{0}' (choose one of: tiny, quick, paper, limit)")]
pub struct UnknownPreset(pub String);

impl std::str::FromStr for Preset {
    type Err = UnknownPreset;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL
            .into_iter()
            .find(|p| p.as_str() == s)
            .ok_or_else(|| UnknownPreset(s.to_string()))
    }
}

/// Everything that defines an experiment's results (saved as `experiment.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Preset it came from.
    pub preset: Preset,
    /// Discs per sample.
    pub n: usize,
    /// Volume fractions.
    pub nus: Vec<f64>,
    /// Repetitions per (ν, preparation).
    pub runs: usize,
    /// Kneading periods after t = 0.
    pub periods: usize,
    /// Time step (units 1/|ε̇|).
    pub dt: f64,
    /// Steps per sample row.
    pub every: usize,
    /// Solver (a registry name or variant, written as its label: `nsgs`, `clarabel`, ...).
    #[serde(with = "crate::scene::solver_name")]
    pub solver: SolverSpec,
    /// Solver tolerance.
    pub tol: f64,
    /// Solver iteration cap (0 = the solver's default).
    pub max_iter: usize,
    /// Rate number I_c.
    pub ic: f64,
    /// Amplitude measure (natural, engineering).
    pub strain: StrainMeasure,
    /// Base seed.
    pub seed: u64,
    /// Overlap budget of the solver guard per step (units of r).
    pub overlap_budget: f64,
    /// Ten-fold tolerance tightenings of the guard (0 = no guard).
    pub guard_levels: usize,
    /// Polydispersity: radii uniform in [1 − s, 1 + s] (0 = monodisperse, radius 1).
    pub radius_spread: f64,
    /// NSGS focus sweeps per full sweep (0 = plain sweeps; absent in experiments written
    /// before the option existed, which ran plain sweeps).
    #[serde(default)]
    pub focus: usize,
    /// Discretisation of the cohesion barrier (`crate::engine::cohesion`: start-of-step, time-in-range,
    /// energy; absent in experiments written before the option existed, which ran
    /// start-of-step).
    #[serde(default = "legacy_cohesion_rule")]
    pub cohesion_rule: String,
    /// Membrane stiffness of the walls (units F_c/r; 0 = rigid walls, as in experiments written
    /// before the field existed).
    #[serde(default)]
    pub wall_stiffness: f64,
    /// Yield force of the walls (units F_c; 0 = walls do not yield, and absent from the file
    /// then, as in experiments written before the field existed).
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub wall_yield: f64,
    /// Fallback solver of the overlap guard, `VARIANT:TOL` (`crate::knead::guard`); empty for
    /// none (and absent from the file then, as in experiments written before the field existed).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub guard_fallback: String,
}

fn is_zero(x: &u64) -> bool {
    *x == 0
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

/// The cohesion rule of experiments written before the field existed.
fn legacy_cohesion_rule() -> String {
    crate::engine::cohesion::CohesionRule::StartOfStep
        .as_str()
        .into()
}

impl Config {
    /// The configuration of a preset (see [`Preset`]).
    pub fn preset(preset: Preset) -> Config {
        let base = |n, nus: Vec<f64>, runs, periods| Config {
            preset,
            n,
            nus,
            runs,
            periods,
            dt: crate::knead::DEFAULT_DT,
            every: crate::knead::DEFAULT_EVERY,
            solver: SolverSpec::named("nsgs").expect("nsgs is registered"),
            tol: crate::knead::DEFAULT_TOL,
            max_iter: 0,
            ic: crate::knead::DEFAULT_IC,
            strain: StrainMeasure::Natural,
            seed: 1,
            overlap_budget: crate::knead::guard::DEFAULT_OVERLAP_BUDGET,
            guard_levels: crate::knead::guard::DEFAULT_LEVELS,
            radius_spread: DEFAULT_RADIUS_SPREAD,
            focus: crate::knead::DEFAULT_FOCUS,
            cohesion_rule: crate::engine::cohesion::CohesionRule::default()
                .as_str()
                .into(),
            wall_stiffness: crate::knead::physics::DEFAULT_WALL_STIFFNESS,
            wall_yield: 0.0,
            guard_fallback: String::new(),
        };
        match preset {
            Preset::Tiny => Config {
                dt: 2e-3,
                every: 5,
                tol: 1e-3,
                guard_levels: 0,
                ..base(30, vec![0.42], 2, 2)
            },
            Preset::Quick => base(100, vec![0.42], 3, 3),
            Preset::Paper => base(1000, vec![0.42, 0.63], 20, 10),
            Preset::Limit => base(60, vec![0.42], 3, 3),
        }
    }

    /// Check the configuration (one-line errors naming the field).
    pub fn validate(&self) -> Result<()> {
        if self.n < 2 {
            return Err(ExperimentError::TooFewDiscs { n: self.n });
        }
        if self.nus.is_empty() {
            return Err(ExperimentError::NoVolumeFraction);
        }
        for &nu in &self.nus {
            if !(nu > 0.0 && nu < 0.9) {
                return Err(ExperimentError::VolumeFraction { nu });
            }
            self.amplitude(nu)?;
        }
        if !(self.radius_spread >= 0.0 && self.radius_spread < 0.5) {
            return Err(ExperimentError::RadiusSpread {
                spread: self.radius_spread,
            });
        }
        crate::limits::check_discs("n (discs per sample)", self.n)?;
        crate::limits::check_items::<RunSpec>(
            "runs x preparations x volume fractions (run list)",
            self.runs as u128 * (Prep::ALL.len() * self.nus.len()) as u128,
        )?;
        if self.runs == 0 || self.periods < 2 {
            return Err(ExperimentError::RunsPeriods {
                runs: self.runs,
                periods: self.periods,
            });
        }
        self.solver_spec()?;
        self.guard_fallback()?;
        self.cohesion_rule()?;
        self.physics()
            .validate()
            .map_err(ExperimentError::Physics)?;
        for &nu in &self.nus {
            steps_per_period(self.signal(nu)?.period(), self.dt, self.every)
                .map_err(ExperimentError::StepsPerPeriod)?;
            self.knead_settings(nu)?.validate()?;
        }
        Ok(())
    }

    /// The paper's amplitude for ν (0.36 at 0.42, 0.16 at 0.63); others are refused.
    pub fn amplitude(&self, nu: f64) -> Result<f64> {
        crate::knead::paper_amplitude_near(nu).ok_or(ExperimentError::NoAmplitude { nu })
    }

    /// The signal for ν.
    pub fn signal(&self, nu: f64) -> Result<KneadSignal> {
        Ok(KneadSignal::new(self.amplitude(nu)?, self.strain)?)
    }

    /// The solver spec: `solver` at `tol`, capped at `max_iter` (if > 0), with `focus` focus
    /// sweeps if it is NSGS.
    pub fn solver_spec(&self) -> Result<SolverSpec> {
        let mut c = self.solver.clone().with_tol(self.tol);
        if self.max_iter > 0 {
            c = c.with_max_iter(self.max_iter);
        }
        if let SolverSpec::Nsgs(s) = &mut c {
            s.focus = self.focus;
        }
        c.validate().map_err(ExperimentError::Solver)?;
        Ok(c)
    }

    /// The guard's fallback solver (`None` without one).
    pub fn guard_fallback(&self) -> Result<Option<SolverSpec>> {
        if self.guard_fallback.is_empty() {
            return Ok(None);
        }
        if self.guard_levels == 0 {
            return Err(ExperimentError::FallbackWithoutGuard);
        }
        crate::knead::guard::parse_fallback(&self.guard_fallback)
            .map(Some)
            .map_err(ExperimentError::Fallback)
    }

    /// The cohesion rule.
    pub fn cohesion_rule(&self) -> Result<crate::engine::cohesion::CohesionRule> {
        self.cohesion_rule
            .parse()
            .map_err(ExperimentError::CohesionRule)
    }

    /// Physics (paper material at rate number `ic`, the configured cohesion rule).
    pub fn physics(&self) -> KneadPhysics {
        KneadPhysics {
            ic: self.ic,
            cohesion_rule: self.cohesion_rule().unwrap_or_default(),
            wall_stiffness: self.wall_stiffness,
            wall_yield: self.wall_yield,
            ..Default::default()
        }
    }

    /// Kneading settings for ν.
    pub fn knead_settings(&self, nu: f64) -> Result<KneadSettings> {
        let signal = self.signal(nu)?;
        Ok(KneadSettings {
            signal,
            periods: self.periods,
            steps_per_period: steps_per_period(signal.period(), self.dt, self.every)
                .map_err(ExperimentError::StepsPerPeriod)?,
            every: self.every,
            solver: self.solver_spec()?,
            physics: self.physics(),
            snapshot_periods: vec![1],
            guard: (self.guard_levels > 0).then_some(crate::knead::GuardSettings {
                budget: self.overlap_budget,
                levels: self.guard_levels,
                fallback: self.guard_fallback()?,
            }),
        })
    }

    /// The global run list, in a fixed order: for each ν, for each preparation, k = 0..R.
    pub fn run_list(&self) -> Vec<RunSpec> {
        let mut v = Vec::new();
        for (inu, &nu) in self.nus.iter().enumerate() {
            for (ip, &prep) in Prep::ALL.iter().enumerate() {
                for k in 0..self.runs {
                    let seed = splitmix64(
                        self.seed
                            ^ splitmix64(((inu as u64) << 40) ^ ((ip as u64) << 32) ^ k as u64),
                    );
                    v.push(RunSpec {
                        index: v.len(),
                        prep,
                        nu,
                        k,
                        seed,
                    });
                }
            }
        }
        v
    }

    /// Kneading steps of one run (for progress bars).
    pub fn knead_steps(&self, spec: &RunSpec) -> u64 {
        let Ok(s) = self.knead_settings(spec.nu) else {
            return 0;
        };
        let spp = s.steps_per_period as u64;
        self.periods as u64 * spp + if spec.prep == Prep::Dla { spp / 4 } else { 0 }
    }

    /// Differences from another configuration, as `field: a vs b` (empty when equal).
    pub fn differences(&self, o: &Config) -> Vec<String> {
        let a = toml::Table::try_from(self).unwrap_or_default();
        let b = toml::Table::try_from(o).unwrap_or_default();
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
        keys.sort();
        keys.dedup();
        keys.into_iter()
            .filter(|k| a.get(*k) != b.get(*k))
            .map(|k| {
                format!(
                    "{k}: {} vs {}",
                    a.get(k).map_or("-".into(), |v| v.to_string()),
                    b.get(k).map_or("-".into(), |v| v.to_string())
                )
            })
            .collect()
    }

    /// TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serializes")
    }

    /// Read `dir/experiment.toml`.
    pub fn read(dir: &Path) -> Result<Config> {
        let p = dir.join("experiment.toml");
        let s = std::fs::read_to_string(&p).map_err(|source| ExperimentError::Read {
            path: p.clone(),
            source,
        })?;
        let c: Config = toml::from_str(&s).map_err(|e| ExperimentError::ConfigParse {
            path: p.clone(),
            reason: crate::scene::toml_error_line(&s, &e),
        })?;
        c.validate().map_err(|e| ExperimentError::InvalidConfig {
            path: p.clone(),
            source: Box::new(e),
        })?;
        Ok(c)
    }
}

/// SplitMix64 finaliser (seed derivation).
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One run of the list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSpec {
    /// Position in the global run list.
    pub index: usize,
    /// Preparation.
    pub prep: Prep,
    /// Volume fraction.
    pub nu: f64,
    /// Repetition.
    pub k: usize,
    /// Seed of the preparation.
    pub seed: u64,
}

impl RunSpec {
    /// Directory name `<prep>-nu<ν>-r<k>`.
    pub fn id(&self) -> String {
        format!("{}-nu{:.2}-r{:03}", self.prep, self.nu, self.k)
    }
}

/// Counters of a finished run (`run.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run id.
    pub id: String,
    /// Position in the run list.
    pub index: usize,
    /// Preparation name.
    pub prep: String,
    /// Volume fraction.
    pub nu: f64,
    /// Repetition.
    pub k: usize,
    /// Seed.
    pub seed: u64,
    /// Volume fraction of the raw deposit / cluster in its box.
    pub nu_initial: f64,
    /// Compaction duration (1/|ε̇|).
    pub compaction_time: f64,
    /// Compaction steps.
    pub compaction_steps: u64,
    /// Kneading start time t_0.
    pub t_start: f64,
    /// Kneading steps.
    pub knead_steps: u64,
    /// Solver iterations over all steps.
    pub iterations: u64,
    /// Steps whose solve did not converge.
    pub nonconverged: u64,
    /// Steps whose impulses came from the guard's fallback solver (absent when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub guard_fallback_steps: u64,
    /// Wall time of preparation + compaction (s).
    pub prepare_s: f64,
    /// Wall time of kneading (s).
    pub knead_s: f64,
}

impl Config {
    /// The radius distribution: uniform in [1 − s, 1 + s], or monodisperse (s = 0).
    pub fn radii(&self) -> Radii {
        if self.radius_spread > 0.0 {
            Radii::Uniform {
                min: 1.0 - self.radius_spread,
                max: 1.0 + self.radius_spread,
            }
        } else {
            Radii::Mono(1.0)
        }
    }
}

/// Prepare the raw sample of a run (no compaction).
pub fn raw_sample(cfg: &Config, spec: &RunSpec) -> Result<Sample> {
    let amp = cfg.signal(spec.nu)?.amplitude;
    Ok(match spec.prep {
        Prep::Ballistic => {
            // Deposit width such that the compacted box is the kneading rectangle at full
            // amplitude (natural amplitude; see prepare::kneading_rectangle).
            let p = BallisticParams {
                n: cfg.n,
                radii: cfg.radii(),
                width: DepositWidth::Kneading {
                    nu: spec.nu,
                    amplitude: amp,
                },
            };
            deposit(&p, spec.seed)?
        }
        Prep::Dla => grow(
            &DlaParams {
                radii: cfg.radii(),
                ..DlaParams::new(cfg.n)
            },
            spec.seed,
        )?,
    })
}

/// Compute one run and write it atomically to `dir/runs/<id>/`. `progress(steps)` is called
/// with the number of steps done since the last call. The run saves checkpoints with the
/// default [`CheckpointPolicy`] and continues from one it finds ([`checkpoint`]).
pub fn compute_run(
    cfg: &Config,
    spec: &RunSpec,
    dir: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RunRecord> {
    compute_run_with(
        cfg,
        spec,
        dir,
        progress,
        ViewRequest::default(),
        CheckpointPolicy::default(),
    )
}

/// [`compute_run`] with the per-step outputs of [`crate::views`] (VTK frames for every run,
/// the movie for run 0 of each preparation: `runs/<id>/vtk/`, `runs/<id>/movie.png`) and the
/// checkpoint policy `ckpt` (with views too: [`checkpoint`], "Views").
pub fn compute_run_with(
    cfg: &Config,
    spec: &RunSpec,
    dir: &Path,
    progress: &(dyn Fn(u64) + Sync),
    views: ViewRequest,
    ckpt: CheckpointPolicy,
) -> Result<RunRecord> {
    let t0 = std::time::Instant::now();
    let physics = cfg.physics();
    let settings = cfg.knead_settings(spec.nu)?;
    // The run directory first: VTK frames stream into it (an unwritable folder fails here).
    let run_dir = AtomicDir::create(&dir.join("runs").join(spec.id()))?;
    let req = ViewRequest {
        movie: views.movie && spec.k == 0,
        ..views
    };
    let ckpt_every = ckpt.every_s;
    let id = spec.id();
    let ckpt_path = checkpoint::path(dir, &id);
    let config_text = cfg.to_toml();
    let saved = match ckpt_every {
        Some(_) => checkpoint::read(&ckpt_path, &config_text, &id)?,
        None => None,
    };
    // A checkpointed run's VTK frames live beside its checkpoint until the run is written; a
    // run started afresh clears what an earlier attempt left there before its first checkpoint.
    let vtk_dir = match ckpt_every {
        Some(_) if req.vtk_every.is_some() => checkpoint::vtk_dir(dir, &id),
        _ => run_dir.path().join("vtk"),
    };
    if saved.is_none() && ckpt_every.is_some() && vtk_dir.exists() {
        std::fs::remove_dir_all(&vtk_dir).map_err(|e| ExperimentError::Checkpoint {
            path: vtk_dir.clone(),
            reason: format!("cannot clear the frames of an earlier attempt: {e}"),
        })?;
    }
    let mut views = RunViews::new_in(
        run_dir.path(),
        &vtk_dir,
        req,
        settings.periods,
        settings.steps_per_period,
    )?;
    let (mut world, prepared, resume) = match saved {
        Some(ck) => {
            let knead = ck.knead.into_owned();
            let prepared = ck.prepared.into_owned();
            views
                .resume(ck.views.into_owned())
                .map_err(|e| ExperimentError::Checkpoint {
                    path: ckpt_path.clone(),
                    reason: format!("{e}; delete it to compute the run from the start"),
                })?;
            eprintln!(
                "kneader experiment: run {id} continues from its checkpoint ({} of its kneading steps done)",
                knead.out.counts.steps
            );
            progress(prepared.compaction_counts.steps + knead.out.counts.steps);
            (ck.world.into_owned(), prepared, Some(knead))
        }
        None => {
            let (world, prepared) = prepare_run(cfg, spec, &settings, physics, progress)?;
            (world, prepared, None)
        }
    };
    // The observer writes the views, a checkpoint reads what they recorded.
    let views = std::cell::RefCell::new(views);
    // Checkpoints: every `every` seconds since the run (or this process's part of it) started.
    let mut last_save = t0;
    let mut saves = 0usize;
    let mut last = resume.as_ref().map_or(0, |k| k.out.counts.steps);
    let out = knead_resumable(
        &mut world,
        &settings,
        resume,
        |s| {
            progress(s - last);
            last = s;
        },
        |w, n| views.borrow_mut().after_step(w, n),
        |w: &World, k: &KneadProgress| -> Result<()> {
            let Some(every) = ckpt_every else {
                return Ok(());
            };
            if last_save.elapsed().as_secs_f64() < every {
                return Ok(());
            }
            let ck = RunCheckpoint {
                format: checkpoint::FORMAT,
                version: env!("CARGO_PKG_VERSION").into(),
                config: config_text.as_str().into(),
                id: id.as_str().into(),
                prepared: std::borrow::Cow::Borrowed(&prepared),
                world: std::borrow::Cow::Borrowed(w),
                knead: std::borrow::Cow::Borrowed(k),
                views: std::borrow::Cow::Owned(views.borrow().progress()),
            };
            checkpoint::write(&ckpt_path, &ck)?;
            last_save = std::time::Instant::now();
            saves += 1;
            if ckpt.interrupt_after.is_some_and(|m| saves >= m) {
                return Err(ExperimentError::Interrupted {
                    id: id.clone(),
                    count: saves,
                });
            }
            Ok(())
        },
    )
    .map_err(|source| match source {
        // The checkpoint's own errors, unwrapped (they name the file).
        KneadError::Checkpoint(e) => match e.downcast::<ExperimentError>() {
            Ok(e) => *e,
            Err(e) => ExperimentError::Kneading {
                id: spec.id(),
                source: KneadError::Checkpoint(e),
            },
        },
        source => ExperimentError::Kneading {
            id: spec.id(),
            source,
        },
    })?;
    let Prepared {
        nu_initial,
        compaction_rows,
        compaction_time,
        compaction_counts,
        compacted,
        prepare_s,
    } = prepared;
    views
        .into_inner()
        .finish(
            &world,
            (settings.periods * settings.steps_per_period) as i64,
            &out.rows,
            settings.signal.period(),
            &format!("{}, nu = {}", spec.prep.label(), spec.nu),
        )
        .map_err(|source| ExperimentError::RunViews {
            id: spec.id(),
            source,
        })?;

    write_atomic(
        &run_dir.file("compaction.csv"),
        observe::series_csv(&compaction_rows).as_bytes(),
    )?;
    write_atomic(
        &run_dir.file("series.csv"),
        observe::series_csv(&out.rows).as_bytes(),
    )?;
    let cycle1 = out
        .snapshot_frames
        .iter()
        .find(|(k, _)| *k == 1)
        .map(|(_, f)| f)
        .expect("t = T recorded");
    for (name, frame, title) in [
        (
            "compacted",
            &compacted,
            format!("{}, compacted to nu = {}", spec.prep.label(), spec.nu),
        ),
        (
            "cycle1",
            cycle1,
            format!("{}, after one cycle", spec.prep.label()),
        ),
    ] {
        save_state(&run_dir.file(name), frame, &title)?;
    }
    let rec = RunRecord {
        id: spec.id(),
        index: spec.index,
        prep: spec.prep.as_str().into(),
        nu: spec.nu,
        k: spec.k,
        seed: spec.seed,
        nu_initial,
        compaction_time,
        compaction_steps: compaction_counts.steps,
        t_start: out.t_start,
        knead_steps: out.counts.steps,
        iterations: compaction_counts.iterations + out.counts.iterations,
        nonconverged: compaction_counts.nonconverged + out.counts.nonconverged,
        guard_fallback_steps: compaction_counts.fallback + out.counts.fallback,
        prepare_s,
        knead_s: out.wall_s,
    };
    write_atomic(
        &run_dir.file("run.toml"),
        toml::to_string(&rec).expect("record serializes").as_bytes(),
    )?;
    run_dir.commit()?;
    checkpoint::remove(&ckpt_path)?;
    Ok(rec)
}

/// Prepare the sample of run `spec` and compact it (the part of a run before kneading).
fn prepare_run(
    cfg: &Config,
    spec: &RunSpec,
    settings: &KneadSettings,
    physics: KneadPhysics,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(World, Prepared)> {
    let t0 = std::time::Instant::now();
    let sample = raw_sample(cfg, spec).map_err(|e| ExperimentError::Preparation {
        id: spec.id(),
        source: Box::new(e),
    })?;
    let compaction = CompactionSettings {
        mode: match spec.prep {
            Prep::Ballistic => Compaction::Uniaxial,
            Prep::Dla => Compaction::Biaxial,
        },
        nu: spec.nu,
        dt: cfg.dt,
        every: cfg.every,
        solver: settings.solver.clone(),
        physics,
        period: settings.signal.period(),
    };
    let mut last = 0u64;
    let Compacted { world, output, .. } = compact_sample(&sample, &compaction, |s| {
        progress(s - last);
        last = s;
    })
    .map_err(|source| ExperimentError::Compaction {
        id: spec.id(),
        source,
    })?;
    let prepared = Prepared {
        nu_initial: sample.volume_fraction(),
        compaction_rows: output.rows,
        compaction_time: output.duration,
        compaction_counts: output.counts,
        compacted: Frame::of_world(&world),
        prepare_s: t0.elapsed().as_secs_f64(),
    };
    Ok((world, prepared))
}

/// Compute the runs `runs` (default: all) of `cfg`'s run list into `dir` (started or resumed
/// with [`open_dir`]; finished runs skipped) with the batch driver ([`batch`]).
pub fn compute_runs(
    cfg: &Config,
    dir: &Path,
    runs: Option<&str>,
    opts: &BatchOptions,
) -> Result<Outcome<RunRecord>> {
    compute_runs_with(
        cfg,
        dir,
        runs,
        opts,
        ViewRequest::default(),
        CheckpointPolicy::default(),
    )
}

/// [`compute_runs`] with the per-step outputs of [`crate::views`] and a checkpoint policy
/// ([`compute_run_with`]).
pub fn compute_runs_with(
    cfg: &Config,
    dir: &Path,
    runs: Option<&str>,
    opts: &BatchOptions,
    views: ViewRequest,
    ckpt: CheckpointPolicy,
) -> Result<Outcome<RunRecord>> {
    open_dir(cfg, dir)?;
    let list = cfg.run_list();
    let range = match runs {
        Some(s) => parse_runs(s, list.len())?,
        None => 0..list.len(),
    };
    let done = |s: &RunSpec| run_done(dir, s);
    let todo = list[range.clone()].iter().filter(|s| !done(s)).count();
    eprintln!(
        "kneader experiment: preset {}, {} runs in the list, computing {} of runs {}..{} ({} already done) with I_c = {:e}, dt = {:e}, tol = {:e}",
        cfg.preset,
        list.len(),
        todo,
        range.start,
        range.end,
        range.len() - todo,
        cfg.ic,
        cfg.dt,
        cfg.tol
    );
    let jobs = Jobs {
        list: &list,
        range,
        done: &done,
        name: &RunSpec::id,
        units: &|s| cfg.knead_steps(s),
        unit_name: "steps",
    };
    Ok(batch::run(&jobs, opts, |spec, p| {
        // The whole cause chain, as the binary prints it.
        compute_run_with(cfg, spec, dir, &|k| p.advance(k), views, ckpt)
            .map_err(|e| error::chain(&e))
    })?)
}

/// Is the run finished in `dir`?
pub fn run_done(dir: &Path, spec: &RunSpec) -> bool {
    dir.join("runs").join(spec.id()).join("run.toml").is_file()
}

/// Parse `a..b` (half-open) or `k` into a range of run indices, checked against `total`.
pub fn parse_runs(s: &str, total: usize) -> Result<std::ops::Range<usize>> {
    let bad = || ExperimentError::Runs {
        given: s.to_string(),
        total,
    };
    let r = match s.split_once("..") {
        Some((a, b)) => {
            a.trim().parse::<usize>().map_err(|_| bad())?
                ..b.trim().parse::<usize>().map_err(|_| bad())?
        }
        None => {
            let k = s.trim().parse::<usize>().map_err(|_| bad())?;
            k..k + 1
        }
    };
    if r.start >= r.end || r.end > total {
        return Err(bad());
    }
    Ok(r)
}

/// Start or resume an experiment in `dir`: write or check `experiment.toml`. An experiment
/// that differs only in having more repetitions (`runs`) extends the one in `dir`: a run's seed
/// depends on its preparation, ν and index alone ([`Config::run_list`]), so the finished runs
/// are runs of the larger experiment too and are kept.
pub fn open_dir(cfg: &Config, dir: &Path) -> Result<()> {
    cfg.validate()?;
    let p = dir.join("experiment.toml");
    if p.exists() {
        let old = Config::read(dir)?;
        let d = old.differences(cfg);
        let extends = cfg.runs > old.runs
            && Config {
                runs: old.runs,
                ..cfg.clone()
            }
            .differences(&old)
            .is_empty();
        if extends {
            eprintln!(
                "kneader experiment: {}: extending from {} to {} repetitions (finished runs kept)",
                dir.display(),
                old.runs,
                cfg.runs
            );
            write_atomic(&p, cfg.to_toml().as_bytes())?;
        } else if !d.is_empty() {
            return Err(ExperimentError::OtherSettings {
                dir: dir.to_path_buf(),
                differences: d.join("; "),
            });
        }
    } else {
        std::fs::create_dir_all(dir).map_err(|source| ExperimentError::CreateDir {
            path: dir.to_path_buf(),
            source,
        })?;
        write_atomic(&p, cfg.to_toml().as_bytes())?;
    }
    Ok(())
}

/// Merge the runs of several experiment directories into `out` (which may be one of them).
/// All must hold the same configuration; a run present in several must have identical
/// `series.csv` and `compaction.csv`. Returns the configuration.
pub fn aggregate(sources: &[PathBuf], out: &Path) -> Result<Config> {
    if sources.is_empty() {
        return Err(ExperimentError::NoExperiment);
    }
    let cfg = Config::read(&sources[0])?;
    for s in &sources[1..] {
        let c = Config::read(s)?;
        let d = cfg.differences(&c);
        if !d.is_empty() {
            return Err(ExperimentError::DifferentExperiments {
                first: sources[0].clone(),
                other: s.clone(),
                differences: d.join("; "),
            });
        }
    }
    open_dir(&cfg, out)?;
    let out_canon = out.canonicalize().ok();
    for s in sources {
        if s.canonicalize().ok() == out_canon {
            continue;
        }
        for spec in cfg.run_list() {
            if !run_done(s, &spec) {
                continue;
            }
            let src = s.join("runs").join(spec.id());
            let dst = out.join("runs").join(spec.id());
            if run_done(out, &spec) {
                for f in ["series.csv", "compaction.csv"] {
                    let (a, b) = (std::fs::read(src.join(f))?, std::fs::read(dst.join(f))?);
                    if a != b {
                        return Err(ExperimentError::RunDiffers {
                            id: spec.id(),
                            source_dir: s.clone(),
                            out: out.to_path_buf(),
                            file: f,
                        });
                    }
                }
                continue;
            }
            let tmp = AtomicDir::create(&dst)?;
            copy_tree(&src, tmp.path())?;
            tmp.commit()?;
        }
    }
    Ok(cfg)
}

fn copy_tree(src: &Path, dst: &Path) -> Result<()> {
    let mut entries: Vec<_> = std::fs::read_dir(src)
        .map_err(|source| ExperimentError::ReadDir {
            path: src.to_path_buf(),
            source,
        })?
        .collect::<std::result::Result<_, _>>()?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let to = dst.join(e.file_name());
        if e.file_type()?.is_dir() {
            std::fs::create_dir_all(&to)?;
            copy_tree(&e.path(), &to)?;
        } else {
            std::fs::copy(e.path(), &to).map_err(|source| ExperimentError::Copy {
                path: e.path(),
                source,
            })?;
        }
    }
    Ok(())
}
