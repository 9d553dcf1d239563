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
//! A run that saves checkpoints ([`crate::experiment::checkpoint`]) writes its VTK frames
//! beside its checkpoint instead ([`RunViews::new_in`]), keeps what the views have recorded in
//! the checkpoint ([`RunViews::progress`]: the frames listed so far and the movie's frames) and,
//! continued, picks them up again ([`RunViews::resume`]); [`RunViews::finish`] moves the frames
//! into the run's directory.

use crate::engine::world::World;
use crate::knead::SampleRow;
use crate::knead::frame::Frame;
use crate::output::OutputError;
use crate::plot::PlotError;
use crate::plot::movie::{MovieCurves, MovieRecorder, write_apng};
use crate::vtk::{VtkError, VtkSeries, Written};
use serde::{Deserialize, Serialize};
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
    /// The VTK frames of a checkpointed run could not be moved into its directory.
    #[error("cannot move the VTK frames {} to {}: {err}", from.display(), to.display())]
    MoveFrames {
        /// Where they were written.
        from: PathBuf,
        /// The run's `vtk/`.
        to: PathBuf,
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

/// What the views of a run have recorded so far, as a checkpoint keeps it: the VTK frames
/// written (their files stay in the series' folder) and the movie's frames (in memory until the
/// run's end). Empty for a run without views.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ViewsProgress {
    /// [`VtkSeries::written`].
    pub vtk: Vec<Written>,
    /// [`MovieRecorder::frames`].
    pub movie: Vec<Frame>,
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
        RunViews::new_in(dir, &dir.join("vtk"), req, periods, steps_per_period)
    }

    /// [`RunViews::new`] with the VTK frames written into `vtk_dir` until the run's end, when
    /// [`RunViews::finish`] moves them to `dir/vtk` (a checkpointed run keeps them beside its
    /// checkpoint, out of the temporary run directory that an interrupted process leaves).
    pub fn new_in(
        dir: &Path,
        vtk_dir: &Path,
        req: ViewRequest,
        periods: usize,
        steps_per_period: usize,
    ) -> Result<RunViews, ViewError> {
        let vtk = match req.vtk_every {
            Some(k) => Some(VtkSeries::create(vtk_dir, k)?),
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

    /// What the views have recorded so far (for a checkpoint).
    pub fn progress(&self) -> ViewsProgress {
        ViewsProgress {
            vtk: self
                .vtk
                .as_ref()
                .map_or_else(Vec::new, |v| v.written().to_vec()),
            movie: self
                .movie
                .as_ref()
                .map_or_else(Vec::new, |m| m.frames.clone()),
        }
    }

    /// Continue from what a checkpoint saved ([`RunViews::progress`]); the VTK frames it lists
    /// must still be in the series' folder.
    pub fn resume(&mut self, p: ViewsProgress) -> Result<(), ViewError> {
        if let Some(v) = &self.vtk {
            let (dir, every) = (v.dir().to_path_buf(), v.every());
            self.vtk = Some(VtkSeries::resume(&dir, every, p.vtk)?);
        } else if !p.vtk.is_empty() {
            return Err(ViewError::Settings(
                "the checkpoint lists VTK frames but this run writes none".into(),
            ));
        }
        match &mut self.movie {
            Some(m) => m.frames = p.movie,
            None if !p.movie.is_empty() => {
                return Err(ViewError::Settings(
                    "the checkpoint holds movie frames but this run makes no movie".into(),
                ));
            }
            None => {}
        }
        Ok(())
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
            let from = v.dir().to_path_buf();
            v.finish(w, n)?;
            let to = self.dir.join("vtk");
            if from != to {
                std::fs::rename(&from, &to).map_err(|err| ViewError::MoveFrames {
                    from,
                    to,
                    err,
                })?;
            }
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
