//! # What a run writes for people to look at
//!
//! - [`save_state`]: a state saved after contact-dynamics steps — `state.csv`, `box.csv`,
//!   `contacts.csv` (the forces of its last step, [`crate::knead::frame`]) and the force-chain picture
//!   `snapshot.{svg,png}` ([`crate::plot::network`]);
//! - [`RunViews`]: the per-step outputs of one kneading run, asked for on the command line:
//!   VTK frames every K steps into `vtk/` with `vtk/packing.pvd` ([`crate::vtk`]) and the movie
//!   of one period after the transient, `movie.png` ([`crate::plot::movie`]).
//!
//! Both write into the run's output directory, which the callers create atomically
//! ([`crate::output::AtomicDir`]) before the run starts and commit when it is complete: an
//! interrupted run leaves only a `.partial` directory, which no command reads or resumes from.

use crate::engine::world::World;
use crate::knead::SampleRow;
use crate::knead::frame::Frame;
use crate::output::OutputError;
use crate::plot::PlotError;
use crate::plot::movie::{MovieCurves, MovieRecorder, write_apng};
use crate::vtk::{VtkError, VtkSeries};
use std::io;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Name of the movie file in a run directory.
pub const MOVIE_NAME: &str = "movie.png";

/// A view output that could not be written.
#[derive(Debug, Error)]
pub enum ViewError {
    /// VTK files (its message names the file or the option).
    #[error(transparent)]
    Vtk(#[from] VtkError),
    /// Pictures.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A bad request.
    #[error("{0}")]
    Settings(String),
    /// A VTK frame during the run (the message includes the VTK error, which is therefore not
    /// repeated as a source).
    #[error("VTK output: {0}")]
    Frame(VtkError),
    /// The directory of a saved state could not be created (the message is the operating
    /// system's reason alone).
    #[error("{err}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The reason.
        err: io::Error,
    },
    /// A saved state needs a box.
    #[error("a saved state needs a box")]
    NoBox,
    /// Writing `state.csv`, `box.csv` or `contacts.csv` failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Save a state with its forces and picture into `dir` (created): `state.csv`, `box.csv`,
/// `contacts.csv`, `snapshot.{svg,png}`.
pub fn save_state(dir: &Path, frame: &Frame, title: &str) -> Result<(), ViewError> {
    std::fs::create_dir_all(dir).map_err(|err| ViewError::CreateDir {
        path: dir.to_path_buf(),
        err,
    })?;
    let bbox = frame.bbox().ok_or(ViewError::NoBox)?;
    crate::knead::State {
        discs: frame.discs.clone(),
        bbox,
    }
    .write(dir)?;
    frame.write_contacts(dir)?;
    crate::plot::snapshot::write_force_chains(&dir.join("snapshot"), frame, title, 700)?;
    Ok(())
}

/// What a kneading run should write per step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ViewRequest {
    /// VTK frames every K steps (`Some(0)` is refused).
    pub vtk_every: Option<usize>,
    /// The movie of the period after the transient (t ∈ [T, 2T]).
    pub movie: bool,
}

impl ViewRequest {
    /// Whether anything is written per step.
    pub fn any(&self) -> bool {
        self.vtk_every.is_some() || self.movie
    }
}

/// The per-step outputs of one kneading run (module docs).
#[derive(Debug)]
pub struct RunViews {
    vtk: Option<VtkSeries>,
    movie: Option<MovieRecorder>,
    dir: PathBuf,
}

impl RunViews {
    /// Outputs into the run directory `dir` for a run of `periods` periods of
    /// `steps_per_period` steps. Checks the request before any step is taken.
    pub fn new(
        dir: &Path,
        req: ViewRequest,
        periods: usize,
        steps_per_period: usize,
    ) -> Result<RunViews, ViewError> {
        let vtk = match req.vtk_every {
            Some(k) => Some(VtkSeries::create(&dir.join("vtk"), k)?),
            None => None,
        };
        let movie = if req.movie {
            if periods < 2 {
                return Err(ViewError::Settings(format!(
                    "--movie shows the second period (the first is the transient): needs at least 2 periods, got {periods}"
                )));
            }
            Some(MovieRecorder::period(1, steps_per_period))
        } else {
            None
        };
        Ok(RunViews {
            vtk,
            movie,
            dir: dir.to_path_buf(),
        })
    }

    /// Nothing asked for.
    pub fn is_empty(&self) -> bool {
        self.vtk.is_none() && self.movie.is_none()
    }

    /// After step `n` (the observer of [`crate::knead::knead_observed`]).
    pub fn after_step(&mut self, w: &World, n: i64) -> Result<(), ViewError> {
        if let Some(v) = &mut self.vtk {
            v.after_step(w, n).map_err(ViewError::Frame)?;
        }
        if let Some(m) = &mut self.movie {
            m.after_step(w, n);
        }
        Ok(())
    }

    /// End of the run (the world after its last step `n`): the last VTK frame and the
    /// collection, the movie from the recorded frames and the run's sample rows.
    pub fn finish(
        self,
        w: &World,
        n: i64,
        rows: &[SampleRow],
        period: f64,
        title: &str,
    ) -> Result<(), ViewError> {
        if let Some(v) = self.vtk {
            v.finish(w, n)?;
        }
        if let Some(m) = self.movie {
            let (t0, t1) = (
                m.frames.first().map_or(0.0, |f| f.time / period),
                m.frames.last().map_or(0.0, |f| f.time / period),
            );
            let rows: Vec<&SampleRow> = rows
                .iter()
                .filter(|r| r.t_over_t >= t0 && r.t_over_t <= t1)
                .collect();
            let curves = MovieCurves {
                t_over_t: rows.iter().map(|r| r.t_over_t).collect(),
                eps_x: rows.iter().map(|r| r.eps_x).collect(),
                sigma_x: rows.iter().map(|r| r.sigma_x).collect(),
                sigma_y: rows.iter().map(|r| r.sigma_y).collect(),
            };
            write_apng(
                &self.dir.join(MOVIE_NAME),
                &m.frames,
                &curves,
                period,
                title,
            )?;
        }
        Ok(())
    }
}
