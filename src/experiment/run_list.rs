//! The run list: the preparations, every run of an experiment with its seed ([`list`], as
//! [`super::Config::run_list`]), which runs are finished, and `--runs` subsets of the list.

use super::error::{ExperimentError, Result};
use std::fmt;
use std::path::Path;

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

/// The global run list of an experiment with volume fractions `nus`, `runs` repetitions and
/// master seed `seed`, in a fixed order: for each ν, for each preparation, k = 0..R. A run's
/// seed depends on its preparation, ν and index alone.
pub fn list(nus: &[f64], runs: usize, seed: u64) -> Vec<RunSpec> {
    let mut v = Vec::new();
    for (inu, &nu) in nus.iter().enumerate() {
        for (ip, &prep) in Prep::ALL.iter().enumerate() {
            for k in 0..runs {
                let seed = splitmix64(
                    seed ^ splitmix64(((inu as u64) << 40) ^ ((ip as u64) << 32) ^ k as u64),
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
