//! A series of VTK frames in one folder with its `.pvd` collection.
//!
//! [`VtkSeries::after_step`] writes the frame of steps whose index is a multiple of `every`
//! (`n mod K = 0` on the run's own step grid, so kneading runs of both preparations are written
//! at the same phases); [`VtkSeries::finish`] adds the last step if it was not written and
//! writes `packing.pvd`, listing every file with its time (`timestep`), `part` (0 discs,
//! 1 contacts, 2 walls) and `name`. The collection is written last: a folder without it is from
//! an interrupted run (and the callers write the folder inside an atomically committed
//! directory, so an interrupted run leaves only a `.partial` directory that nothing reads).

use super::{VtkError, write_file, write_frame};
use crate::engine::world::World;
use crate::knead::frame::Frame;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Name of the collection file.
pub const PVD_NAME: &str = "packing.pvd";

/// Frames written every K steps into a folder (module docs).
#[derive(Debug)]
pub struct VtkSeries {
    dir: PathBuf,
    every: i64,
    /// (time, step, file names) of the frames written.
    written: Vec<Written>,
}

/// A frame written: its time, its step and the names of its three files (discs, contacts,
/// walls).
pub type Written = (f64, i64, [String; 3]);

impl VtkSeries {
    /// A series in `dir` (created) writing every `every` steps; `every` = 0 is an error.
    pub fn create(dir: &Path, every: usize) -> Result<VtkSeries, VtkError> {
        if every == 0 {
            return Err(VtkError::Settings(
                "--vtk-every must be at least 1 (steps between VTK frames)".into(),
            ));
        }
        std::fs::create_dir_all(dir).map_err(|e| VtkError::Write {
            path: dir.to_path_buf(),
            what: e.to_string(),
        })?;
        Ok(VtkSeries {
            dir: dir.to_path_buf(),
            every: every as i64,
            written: Vec::new(),
        })
    }

    /// A series continued in `dir`, whose frames `written` exist (the state a checkpoint saved:
    /// [`VtkSeries::written`]); files of later frames left there by the interrupted run are
    /// overwritten as the run writes its frames again.
    pub fn resume(dir: &Path, every: usize, written: Vec<Written>) -> Result<VtkSeries, VtkError> {
        let mut s = VtkSeries::create(dir, every)?;
        for (_, _, names) in &written {
            for name in names {
                if !dir.join(name).is_file() {
                    return Err(VtkError::Settings(format!(
                        "VTK frame {} of the interrupted run is missing",
                        dir.join(name).display()
                    )));
                }
            }
        }
        s.written = written;
        Ok(s)
    }

    /// Steps between two frames.
    pub fn every(&self) -> usize {
        self.every as usize
    }

    /// The frames written so far, in order.
    pub fn written(&self) -> &[Written] {
        &self.written
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Frames written so far.
    pub fn len(&self) -> usize {
        self.written.len()
    }

    /// No frame written yet.
    pub fn is_empty(&self) -> bool {
        self.written.is_empty()
    }

    /// After step `n` (the world at the end of it): write its frame if `n` is a multiple of
    /// `every`.
    pub fn after_step(&mut self, w: &World, n: i64) -> Result<(), VtkError> {
        if n.rem_euclid(self.every) == 0 {
            self.write(&Frame::of_world(w), n)?;
        }
        Ok(())
    }

    /// Write a frame for step `n` unconditionally (steps must increase).
    pub fn write(&mut self, f: &Frame, n: i64) -> Result<(), VtkError> {
        if let Some((_, last, _)) = self.written.last()
            && n <= *last
        {
            return Err(VtkError::Settings(format!(
                "VTK frame of step {n} after step {last}: steps must increase"
            )));
        }
        let names = write_frame(&self.dir, self.written.len(), f)?;
        self.written.push((f.time, n, names));
        Ok(())
    }

    /// End of the run at step `n` (the world at its end): write it if not yet written, then the
    /// collection. Returns the path of the `.pvd`.
    pub fn finish(mut self, w: &World, n: i64) -> Result<PathBuf, VtkError> {
        if self.written.last().map(|(_, s, _)| *s) != Some(n) {
            self.write(&Frame::of_world(w), n)?;
        }
        self.finish_written()
    }

    /// Write the collection of the frames written so far.
    pub fn finish_written(self) -> Result<PathBuf, VtkError> {
        let p = self.dir.join(PVD_NAME);
        write_file(&p, pvd_text(&self.written).as_bytes())?;
        Ok(p)
    }
}

/// The `.pvd` text of frames `(time, step, names)`.
fn pvd_text(frames: &[Written]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, n, names) in frames {
        for (part, (name, label)) in names.iter().zip(["discs", "contacts", "walls"]).enumerate() {
            // Shortest round-trip time; the step is kept in a comment-free attribute ParaView
            // ignores.
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t}\" part=\"{part}\" name=\"{label}\" step=\"{n}\" file=\"{name}\"/>"
            );
        }
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}
