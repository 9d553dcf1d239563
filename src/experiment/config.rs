//! The experiment's configuration (`experiment.toml`): presets, the paper's parameters, and
//! what a run's kneading and compaction are made of.

use super::error::{ExperimentError, Result};
use super::run_list::{self, Prep, RunSpec};
use crate::knead::physics::KneadPhysics;
use crate::knead::{KneadSettings, KneadSignal, StrainMeasure, steps_per_period};
use crate::prepare::Radii;
use ccp_solvers::SolverSpec;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Default polydispersity: radii uniform in [0.9, 1.1]. Monodisperse discs resting on a flat
/// wall are exactly collinear; compressed along the wall such a row is a strut the rigid
/// contact law cannot shorten (the step's CCP becomes infeasible and the solver lets discs
/// interpenetrate; measured in `notes/kneading.md`). A ±10 % spread kinks every such row so that
/// it can buckle off the wall.
pub const DEFAULT_RADIUS_SPREAD: f64 = 0.1;

/// The named configurations of [`Config::preset`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// A smoke test of the machinery (seconds), not physics: coarse step and tolerance.
    Tiny,
    /// The main job: N = 100, ν = 0.42 and 0.63 (so that verdict (d) is computed), 4 runs,
    /// 4 periods (three in the pattern, so that (b) has a pattern to test against), walls
    /// yielding at 30 F_c; a few minutes on 2 cores (`notes/kneading.md` §6). With rigid walls
    /// 2 of 3 ballistic runs at ν = 0.42 leave a disc overlap above the overlap budget (1.23e-3
    /// and 2.21e-3 r); the walls of the dt study (`notes/decisions/0004-yielding-walls.md`) keep
    /// them within it. At ν = 0.63 rigid walls keep every run valid too, and one wall setting
    /// serves both ν.
    Quick,
    /// The paper's statistics: N = 1000, ν = 0.42 and 0.63, 20 runs, 10 periods, walls yielding
    /// at 30 F_c.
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
    /// Kneading time step when it differs from the compaction's `dt` (units 1/|ε̇|; absent: `dt`).
    /// A numerical-error study kneads the *same* compacted states (prepared and compacted with
    /// `dt`, `solver`, `tol`) with a finer step; the sample blocks keep their duration, so
    /// `every · dt / knead_dt` must be a whole number of steps ([`Config::knead_every`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knead_dt: Option<f64>,
    /// Kneading solver when it differs from the compaction's `solver` (absent: `solver`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub knead_solver: String,
    /// Kneading tolerance when it differs from the compaction's `tol` (absent: `tol`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knead_tol: Option<f64>,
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

/// Yield force of the quick and paper presets' walls (units F_c per contact). With rigid walls,
/// 2 of the old quick preset's 3 ballistic runs left disc overlaps above the budget (issue 39).
/// A yielding wall changes a run only where a wall contact carries more than this, a strut: the
/// first paper run (N = 1000) peaked at 9.9 F_c, so its walls never gave way
/// (`notes/paper-preset.md`).
pub const PRESET_WALL_YIELD: f64 = 30.0;
/// Kneading step of the paper preset (units 1/|ε̇|; its compaction keeps
/// [`crate::knead::DEFAULT_DT`]). At N = 1000 the default step 4e-4 leaves the period-averaged
/// pressure 23–48 % low (ν = 0.63, dt ÷ 4 on 4 pairs per preparation), and 1e-4 is within
/// −8 … +1.4 % of 2.5e-5 (2 pairs; `notes/decisions/0006-paper-knead-step.md`). The compacted
/// states stay those of the default step, so a run's first periods equal the committed dt ÷ 4
/// references.
pub const PAPER_KNEAD_DT: f64 = 1e-4;
/// Runs per preparation and ν of the quick preset: the jackknife of the verdicts needs 3
/// ([`crate::experiment::analysis::MIN_RUNS`]), one more leaves room for an invalid run; more
/// would not fit the main job's 5 minutes on 2 cores.
pub const QUICK_RUNS: usize = 4;
/// Kneading periods of the quick preset: the first (the transient) and three in the pattern,
/// so that verdict (b) compares periods 2..4 with a pattern that is not just two of them.
pub const QUICK_PERIODS: usize = 4;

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
            knead_dt: None,
            knead_solver: String::new(),
            knead_tol: None,
        };
        match preset {
            Preset::Tiny => Config {
                dt: 2e-3,
                every: 5,
                tol: 1e-3,
                guard_levels: 0,
                ..base(30, vec![0.42], 2, 2)
            },
            Preset::Quick => Config {
                wall_yield: PRESET_WALL_YIELD,
                ..base(100, vec![0.42, 0.63], QUICK_RUNS, QUICK_PERIODS)
            },
            Preset::Paper => Config {
                wall_yield: PRESET_WALL_YIELD,
                knead_dt: Some(PAPER_KNEAD_DT),
                ..base(1000, vec![0.42, 0.63], 20, 10)
            },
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
        self.knead_solver_spec()?;
        self.knead_every()?;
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
        self.spec_of(self.solver.clone(), self.tol)
    }

    /// The kneading solver spec: `knead_solver` (or `solver`) at `knead_tol` (or `tol`), with the
    /// same cap and focus as [`Config::solver_spec`].
    pub fn knead_solver_spec(&self) -> Result<SolverSpec> {
        let solver = if self.knead_solver.is_empty() {
            self.solver.clone()
        } else {
            self.knead_solver
                .parse::<SolverSpec>()
                .map_err(|e| ExperimentError::KneadSolver {
                    name: self.knead_solver.clone(),
                    reason: e.to_string(),
                })?
        };
        self.spec_of(solver, self.knead_tol.unwrap_or(self.tol))
    }

    /// Whether the kneading differs from the compaction in step, solver or tolerance (a
    /// numerical-error reference, `kneader numerics`, or the paper preset's finer kneading
    /// step, [`PAPER_KNEAD_DT`]).
    pub fn kneads_differently(&self) -> bool {
        self.knead_dt.is_some() || !self.knead_solver.is_empty() || self.knead_tol.is_some()
    }

    /// The kneading time step requested (`knead_dt`, or `dt`).
    pub fn knead_dt_requested(&self) -> f64 {
        self.knead_dt.unwrap_or(self.dt)
    }

    /// Steps per sample row of the kneading: `every`, scaled by `dt / knead_dt` so that a sample
    /// block lasts as long as with `dt` (an error unless that is a whole number of steps).
    pub fn knead_every(&self) -> Result<usize> {
        let Some(kdt) = self.knead_dt else {
            return Ok(self.every);
        };
        let ratio = self.dt / kdt;
        let k = (self.every as f64 * ratio).round();
        if !(kdt.is_finite() && kdt > 0.0 && kdt <= self.dt)
            || k < 1.0
            || (k - self.every as f64 * ratio).abs() > 1e-9 * k
        {
            return Err(ExperimentError::KneadDt {
                knead_dt: kdt,
                dt: self.dt,
                every: self.every,
            });
        }
        Ok(k as usize)
    }

    fn spec_of(&self, solver: SolverSpec, tol: f64) -> Result<SolverSpec> {
        let mut c = solver.with_tol(tol);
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
        let every = self.knead_every()?;
        Ok(KneadSettings {
            signal,
            periods: self.periods,
            steps_per_period: steps_per_period(signal.period(), self.knead_dt_requested(), every)
                .map_err(ExperimentError::StepsPerPeriod)?,
            every,
            solver: self.knead_solver_spec()?,
            physics: self.physics(),
            snapshot_periods: vec![1],
            guard: (self.guard_levels > 0).then_some(crate::knead::GuardSettings {
                budget: self.overlap_budget,
                levels: self.guard_levels,
                fallback: self.guard_fallback()?,
            }),
        })
    }

    /// The global run list, in a fixed order: for each ν, for each preparation, k = 0..R
    /// ([`run_list::list`]).
    pub fn run_list(&self) -> Vec<RunSpec> {
        run_list::list(&self.nus, self.runs, self.seed)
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
