//! `kneader vtk --state DIR --out DIR2`: a saved state as VTK files for ParaView.
//!
//! Reads `state.csv` and `box.csv` and, if present, `contacts.csv` (written beside every state
//! saved after contact-dynamics steps: `kneader prepare`, `knead`, the experiment's runs) and
//! writes one frame ([`crate::vtk`]) and its `packing.pvd` into `DIR2` (replaced atomically).
//! A state without `contacts.csv` gives a contacts file with no cells: a state alone carries no
//! forces.

use crate::knead::frame::Frame;
use crate::output::AtomicDir;
use crate::vtk::VtkSeries;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Arguments of `kneader vtk`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Directory with state.csv and box.csv (and contacts.csv), e.g. a `knead` output or its
    /// cycle1/.
    #[arg(long)]
    pub state: PathBuf,
    /// Output directory (replaced atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Time of the state written into the collection (units of the run; states do not store it).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f64,
}

/// Run `kneader vtk`.
pub fn run(a: Args) -> Result<()> {
    super::apart::check(
        "--out",
        &a.out,
        &[super::apart::Input::new("--state", &a.state)],
    )?;
    if !a.time.is_finite() {
        anyhow::bail!("--time {} must be finite", a.time);
    }
    let frame =
        Frame::read(&a.state, a.time).with_context(|| format!("--state {}", a.state.display()))?;
    let dir = AtomicDir::create(&a.out)?;
    let mut s = VtkSeries::create(dir.path(), 1)?;
    s.write(&frame, 0)?;
    s.finish_written()?;
    let out = dir.commit()?;
    eprintln!(
        "kneader vtk: {} discs, {} contacts -> {}",
        frame.discs.len(),
        frame.contacts.len(),
        out.join(crate::vtk::PVD_NAME).display()
    );
    Ok(())
}
