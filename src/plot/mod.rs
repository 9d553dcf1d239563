//! # Pictures
//!
//! [`snapshot`]: configurations of discs in their box (the paper's Fig. 2), with the force
//! network of [`network`] drawn over them; [`movie`]: an animated PNG of one kneading period;
//! [`stress`]: line charts.

pub mod movie;
pub mod network;
pub mod snapshot;
pub mod stress;

use thiserror::Error;

/// Errors of the picture writers.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlotError {
    /// Input that cannot be drawn (empty box, wrong number of values, …).
    #[error("cannot draw: {0}")]
    Input(String),
    /// Writing or encoding the file failed.
    #[error("cannot write {0}: {1}")]
    Io(String, String),
}

/// A plotters drawing error, kept as its message: plotters' error type is generic over the
/// backend (one figure is drawn on both SVG and bitmap backends), and the writers report it in
/// [`PlotError::Io`] with the file's name. The `From` impls let the drawing code use `?`.
#[derive(Debug, Error)]
#[error("{0}")]
pub struct DrawError(String);

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for DrawError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

impl From<PlotError> for DrawError {
    fn from(e: PlotError) -> Self {
        DrawError(e.to_string())
    }
}

/// Viridis colour map (piecewise-linear through 9 samples of matplotlib's table), t in [0, 1]
/// (clamped).
pub fn colormap(t: f64) -> (u8, u8, u8) {
    const V: [(f64, f64, f64); 9] = [
        (68.0, 1.0, 84.0),
        (71.0, 44.0, 122.0),
        (59.0, 81.0, 139.0),
        (44.0, 113.0, 142.0),
        (33.0, 144.0, 141.0),
        (39.0, 173.0, 129.0),
        (92.0, 200.0, 99.0),
        (170.0, 220.0, 50.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (V.len() - 1) as f64;
    let k = (s.floor() as usize).min(V.len() - 2);
    let f = s - k as f64;
    let (a, b) = (V[k], V[k + 1]);
    let lerp = |x: f64, y: f64| (x + f * (y - x)).round() as u8;
    (lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}
