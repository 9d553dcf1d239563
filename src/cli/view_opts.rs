//! Options of the outputs meant for looking at a run (`knead`, `experiment`; see
//! [`crate::views`]).

use crate::views::ViewRequest;

/// VTK and movie options.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ViewOpts {
    /// Write VTK files for ParaView every K steps (count >= 1) into vtk/ of the run's folder,
    /// collected in vtk/packing.pvd (see notes/paraview.md).
    #[arg(long, value_name = "K")]
    pub vtk_every: Option<usize>,
    /// Write movie.png, an animated PNG of the period after the transient (t/T from 1 to 2):
    /// discs, force network, strain and stresses so far (experiment: run 0 of each
    /// preparation, copied to figures/; always written by `experiment --preset paper`).
    #[arg(long)]
    pub movie: bool,
}

impl ViewOpts {
    /// The request.
    pub fn request(&self) -> ViewRequest {
        ViewRequest {
            vtk_every: self.vtk_every,
            movie: self.movie,
        }
    }
}
