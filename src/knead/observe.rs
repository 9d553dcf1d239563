//! Observables sampled during kneading: one [`SampleRow`] per block of K steps.
//!
//! Every per-step quantity is **averaged over the block** (the mean force over the block is the
//! block's total impulse / its duration, so the block mean is the natural estimator and is far
//! less noisy than the force of a single rigid-body step); the row's time is the block centre.
//! Iterations are averaged (and the maximum kept), the residual and penetration are maxima, the
//! status is the worst status of the block with the number of non-converged steps.
//!
//! - σ_x, σ_y: wall stresses ([`crate::engine::observables::box_stress`]), force per wall length,
//!   compressive positive; reported raw (force/length) and reduced, `σ·r/F_c`.
//! - Love–Weber stress `σ = (1/A) Σ_c f_c ⊗ ℓ_c` (all four components, reduced).
//! - Coordination `z = 2 N_c / N` (disc–disc contacts with `r̃_n > 0`).
//! - Fabric tensor of the disc–disc force-carrying contacts `φ = (1/N_c) Σ n ⊗ n`
//!   (trace 1). With its principal values `λ_1 ≥ λ_2` the anisotropy is `a = 2(λ_1 − λ_2)`
//!   (Rothenburg–Bathurst: the contact-direction density is `(1/2π)(1 + a cos 2(θ − θ_a))`);
//!   `fabric_dev = 2(φ_xx − φ_yy)` keeps the sign (> 0: contacts preferentially along x).
//! - The contact law's numerics: shift updates of the cohesion fixed point per step
//!   ([`crate::engine::cohesion`]) and steps where it did not converge; the largest disc–disc overlap
//!   and the largest wall-contact force (in F_c; the wall's membrane indentation is that force
//!   over k_w); the number of **strut steps** (the largest wall-contact force, averaged over a
//!   fixed time window, above [`crate::knead::physics::KneadPhysics::strut_force`]:
//!   [`crate::knead::strut`]).

use crate::engine::contacts::Partner;
use crate::engine::observables::{box_stress, coordination_of, holding, love_weber_stress};
use crate::engine::world::StepReport;
use crate::engine::world::World;
use crate::knead::strut::{StrutWindow, max_wall_force};
use ccp_solvers::Status;
use serde::{Deserialize, Serialize};

/// Fabric tensor of force-carrying disc–disc contacts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fabric {
    /// φ_xx.
    pub xx: f64,
    /// φ_yy.
    pub yy: f64,
    /// φ_xy.
    pub xy: f64,
    /// Number of contacts counted.
    pub contacts: usize,
}

impl Fabric {
    /// Anisotropy `a = 2(λ_1 − λ_2) = 2 √((φ_xx − φ_yy)² + 4 φ_xy²)`.
    pub fn anisotropy(&self) -> f64 {
        2.0 * ((self.xx - self.yy).powi(2) + 4.0 * self.xy * self.xy).sqrt()
    }
}

/// Fabric of the last step's disc–disc contacts that hold (`holds`: the [`holding`] flags of
/// `w`, one per contact; zero tensor without contacts).
pub fn fabric(w: &World, holds: &[bool]) -> Fabric {
    let mut f = Fabric::default();
    for (c, &holds) in w.contacts.iter().zip(holds) {
        if matches!(c.partner, Partner::Disc(_)) && holds {
            f.xx += c.normal[0] * c.normal[0];
            f.yy += c.normal[1] * c.normal[1];
            f.xy += c.normal[0] * c.normal[1];
            f.contacts += 1;
        }
    }
    if f.contacts > 0 {
        let n = f.contacts as f64;
        f.xx /= n;
        f.yy /= n;
        f.xy /= n;
    }
    f
}

/// Column names of `series.csv`, in order.
pub const COLUMNS: [&str; 34] = [
    "t",
    "t_over_T",
    "eps_x",
    "lx",
    "ly",
    "area_rel_err",
    "sigma_x",
    "sigma_y",
    "lw_xx",
    "lw_yy",
    "lw_xy",
    "lw_yx",
    "sigma_x_raw",
    "sigma_y_raw",
    "z",
    "z_wall",
    "fabric",
    "fabric_dev",
    "fabric_xy",
    "iterations",
    "iterations_max",
    "residual",
    "status",
    "nonconverged",
    "contacts",
    "max_penetration",
    "kinetic",
    "steps",
    "cohesion_updates",
    "cohesion_unconverged",
    "disc_overlap",
    "wall_force_max",
    "strut_steps",
    "wall_dent_max",
];

/// Columns of `series.csv` before the contact-law columns existed (still read; the missing
/// columns read as 0, the fields' `serde(default)`).
const COLUMNS_V1: usize = 28;

/// Columns of `series.csv` before yielding walls existed (still read; `wall_dent_max` reads as 0).
const COLUMNS_V2: usize = 33;

/// One sample: block means (see the module docs). Stresses `sigma_*`, `lw_*` are reduced
/// (σ·r/F_c); `*_raw` are force per length.
///
/// A row of `series.csv` by column name ([`COLUMNS`]; a test checks the serde names against it).
/// Floats are written with `Display` (`display_f64`), not the csv crate's own float format
/// (ryu: `1.0`, `1e-10`), so that the files stay byte-identical to those written before.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleRow {
    /// Block-centre time (units 1/|ε̇|).
    #[serde(serialize_with = "display_f64")]
    pub t: f64,
    /// t / T.
    #[serde(rename = "t_over_T", serialize_with = "display_f64")]
    pub t_over_t: f64,
    /// Natural strain ε_x = ln(L_x/L_0) at `t`.
    #[serde(serialize_with = "display_f64")]
    pub eps_x: f64,
    /// Box width at the block end.
    #[serde(serialize_with = "display_f64")]
    pub lx: f64,
    /// Box height at the block end.
    #[serde(serialize_with = "display_f64")]
    pub ly: f64,
    /// Largest `|L_x L_y − L_0²| / L_0²` over the block (constant-volume check).
    #[serde(serialize_with = "display_f64")]
    pub area_rel_err: f64,
    /// σ_x r / F_c.
    #[serde(serialize_with = "display_f64")]
    pub sigma_x: f64,
    /// σ_y r / F_c.
    #[serde(serialize_with = "display_f64")]
    pub sigma_y: f64,
    /// Love–Weber σ_xx r / F_c.
    #[serde(serialize_with = "display_f64")]
    pub lw_xx: f64,
    /// Love–Weber σ_yy r / F_c.
    #[serde(serialize_with = "display_f64")]
    pub lw_yy: f64,
    /// Love–Weber σ_xy r / F_c.
    #[serde(serialize_with = "display_f64")]
    pub lw_xy: f64,
    /// Love–Weber σ_yx r / F_c.
    #[serde(serialize_with = "display_f64")]
    pub lw_yx: f64,
    /// σ_x (force/length).
    #[serde(serialize_with = "display_f64")]
    pub sigma_x_raw: f64,
    /// σ_y (force/length).
    #[serde(serialize_with = "display_f64")]
    pub sigma_y_raw: f64,
    /// Coordination number.
    #[serde(serialize_with = "display_f64")]
    pub z: f64,
    /// Force-carrying wall contacts per disc.
    #[serde(serialize_with = "display_f64")]
    pub z_wall: f64,
    /// Fabric anisotropy a.
    #[serde(serialize_with = "display_f64")]
    pub fabric: f64,
    /// 2(φ_xx − φ_yy).
    #[serde(serialize_with = "display_f64")]
    pub fabric_dev: f64,
    /// φ_xy.
    #[serde(serialize_with = "display_f64")]
    pub fabric_xy: f64,
    /// Mean solver iterations per step.
    #[serde(serialize_with = "display_f64")]
    pub iterations: f64,
    /// Largest iteration count of the block.
    #[serde(serialize_with = "display_f64")]
    pub iterations_max: f64,
    /// Largest exact-law max-norm residual of the block (`Residuals::exact_max`).
    #[serde(serialize_with = "display_f64")]
    pub residual: f64,
    /// Worst status of the block.
    pub status: String,
    /// Steps of the block whose solve did not converge.
    pub nonconverged: u64,
    /// Mean number of contacts in the CCP.
    #[serde(serialize_with = "display_f64")]
    pub contacts: f64,
    /// Largest overlap at the start of a step (length).
    #[serde(serialize_with = "display_f64")]
    pub max_penetration: f64,
    /// Mean kinetic energy.
    #[serde(serialize_with = "display_f64")]
    pub kinetic: f64,
    /// Steps in the block.
    pub steps: u64,
    /// Mean cohesion shift updates (extra solves) per step.
    #[serde(default, serialize_with = "display_f64")]
    pub cohesion_updates: f64,
    /// Steps of the block whose cohesion fixed point did not converge.
    #[serde(default)]
    pub cohesion_unconverged: u64,
    /// Largest disc–disc overlap at the start of a step (length).
    #[serde(default, serialize_with = "display_f64")]
    pub disc_overlap: f64,
    /// Largest wall-contact normal force of the block (units F_c).
    #[serde(default, serialize_with = "display_f64")]
    pub wall_force_max: f64,
    /// Strut steps of the block (a wall-contact force above the strut force).
    #[serde(default)]
    pub strut_steps: u64,
    /// Largest plastic dent of a yielding wall under a disc at the end of a step (length; 0
    /// when the walls do not yield, `notes/decisions/0004-yielding-walls.md`).
    #[serde(default, serialize_with = "display_f64")]
    pub wall_dent_max: f64,
}

/// Write `x` as `format!("{x}")` (shortest round trip, no exponent), the format of the files.
fn display_f64<S: serde::Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    // Binary formats (a run's checkpoint, CBOR) keep the float itself.
    if s.is_human_readable() {
        s.collect_str(x)
    } else {
        s.serialize_f64(*x)
    }
}

/// CSV text of a series (the header is written even without rows).
pub fn series_csv(rows: &[SampleRow]) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(COLUMNS).expect("in-memory CSV");
    for r in rows {
        w.serialize(r).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("CSV is UTF-8")
}

/// Why `series.csv` text does not parse (one line, naming the row where there is one).
#[derive(Debug, thiserror::Error)]
pub enum SeriesError {
    /// The header line cannot be read.
    #[error("bad header: {0}")]
    Header(csv::Error),
    /// The header is neither [`COLUMNS`] nor the older variant.
    #[error("header differs from the series.csv columns of this version")]
    Columns,
    /// A row cannot be read as CSV (e.g. a different number of fields).
    #[error("row {row}: {error}")]
    Row {
        /// 1-based data row.
        row: usize,
        /// The csv crate's error.
        error: csv::Error,
    },
    /// A field that does not parse as its column's type.
    #[error("row {row}: malformed: {error}")]
    Malformed {
        /// 1-based data row.
        row: usize,
        /// Which field and why.
        error: csv::DeserializeError,
    },
}

/// Parse `series.csv` text (by column name; the older header variant reads its missing
/// columns as 0).
pub fn parse_series(text: &str) -> Result<Vec<SampleRow>, SeriesError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let h = rdr.headers().map_err(SeriesError::Header)?;
    let h: Vec<&str> = h.iter().collect();
    if h != COLUMNS && h[..] != COLUMNS[..COLUMNS_V1] && h[..] != COLUMNS[..COLUMNS_V2] {
        return Err(SeriesError::Columns);
    }
    rdr.deserialize()
        .enumerate()
        .map(|(k, rec)| {
            rec.map_err(|error| {
                let row = k + 1;
                match error.kind() {
                    csv::ErrorKind::Deserialize { err, .. } => SeriesError::Malformed {
                        row,
                        error: err.clone(),
                    },
                    _ => SeriesError::Row { row, error },
                }
            })
        })
        .collect()
}

/// Ranking of statuses for "worst of the block" (converged is best).
fn severity(s: Status) -> u8 {
    match s {
        Status::Converged => 0,
        Status::Stalled => 1,
        Status::MaxIterations => 2,
        Status::Infeasible => 3,
        Status::NumericalFailure => 4,
    }
}

/// Accumulates per-step observables into block means.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Accumulator {
    /// The strut rule's window of wall forces (kept by `take`: the window runs across blocks;
    /// build with [`Accumulator::new`]).
    struts_window: StrutWindow,
    coh_updates: f64,
    coh_unconv: u64,
    disc_overlap: f64,
    wall_force: f64,
    wall_dent: f64,
    struts: u64,
    n: u64,
    sx: f64,
    sy: f64,
    lw: [f64; 4],
    z: f64,
    zw: f64,
    fab: f64,
    fab_dev: f64,
    fab_xy: f64,
    it: f64,
    it_max: f64,
    res: f64,
    worst: Option<Status>,
    nonconv: u64,
    contacts: f64,
    pen: f64,
    ke: f64,
    area_err: f64,
}

impl Accumulator {
    /// An empty accumulator counting strut steps: the wall force averaged over `window` steps
    /// above `strut_force` (force; [`crate::knead::strut`]).
    pub fn new(strut_force: f64, window: usize) -> Self {
        Accumulator {
            struts_window: StrutWindow::new(strut_force, window),
            ..Default::default()
        }
    }

    /// Add the state after one step (`area0 = L_0²`, the area the box must keep, if any).
    pub fn add(&mut self, w: &World, rep: &StepReport, area0: Option<f64>) {
        let bs = box_stress(w).expect("kneading world has a box");
        let area = bs.lx * bs.ly;
        let lw = love_weber_stress(w, area);
        // Which contacts hold needs the step's contact velocities: computed once for both.
        let holds = holding(w);
        let co = coordination_of(w, &holds);
        let fb = fabric(w, &holds);
        self.n += 1;
        self.sx += bs.sigma_x;
        self.sy += bs.sigma_y;
        self.lw[0] += lw[0][0];
        self.lw[1] += lw[1][1];
        self.lw[2] += lw[0][1];
        self.lw[3] += lw[1][0];
        let nd = w.discs.len().max(1) as f64;
        self.z += co.z;
        self.zw += co.wall_contacts as f64 / nd;
        self.fab += fb.anisotropy();
        self.fab_dev += 2.0 * (fb.xx - fb.yy);
        self.fab_xy += fb.xy;
        let it = rep.info.iterations as f64;
        self.it += it;
        self.it_max = self.it_max.max(it);
        self.res = self.res.max(rep.residuals.exact_max);
        let s = rep.info.status;
        if !s.is_converged() {
            self.nonconv += 1;
        }
        if self.worst.is_none_or(|b| severity(s) > severity(b)) {
            self.worst = Some(s);
        }
        self.contacts += rep.contacts as f64;
        self.pen = self.pen.max(rep.max_penetration);
        self.ke += rep.kinetic_energy;
        if let Some(a0) = area0 {
            self.area_err = self.area_err.max((area - a0).abs() / a0);
        }
        self.coh_updates += rep.cohesion.updates as f64;
        if !rep.cohesion.converged {
            self.coh_unconv += 1;
        }
        for c in &w.contacts {
            if c.is_wall() {
                self.wall_dent = self.wall_dent.max(c.dent);
            } else {
                self.disc_overlap = self.disc_overlap.max(-c.gap);
            }
        }
        let wf = max_wall_force(w);
        self.wall_force = self.wall_force.max(wf);
        if self.struts_window.push(wf) {
            self.struts += 1;
        }
    }

    /// Steps accumulated so far.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// True when nothing was accumulated.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The block's row (t = block centre, ε_x there, box at the block end, stresses reduced by
    /// `fc`), and reset.
    pub fn take(
        &mut self,
        t: f64,
        t_over_t: f64,
        eps_x: f64,
        lx: f64,
        ly: f64,
        fc: f64,
    ) -> SampleRow {
        let n = self.n.max(1) as f64;
        let row = SampleRow {
            t,
            t_over_t,
            eps_x,
            lx,
            ly,
            area_rel_err: self.area_err,
            sigma_x: self.sx / n / fc,
            sigma_y: self.sy / n / fc,
            lw_xx: self.lw[0] / n / fc,
            lw_yy: self.lw[1] / n / fc,
            lw_xy: self.lw[2] / n / fc,
            lw_yx: self.lw[3] / n / fc,
            sigma_x_raw: self.sx / n,
            sigma_y_raw: self.sy / n,
            z: self.z / n,
            z_wall: self.zw / n,
            fabric: self.fab / n,
            fabric_dev: self.fab_dev / n,
            fabric_xy: self.fab_xy / n,
            iterations: self.it / n,
            iterations_max: self.it_max,
            residual: self.res,
            status: self.worst.unwrap_or(Status::Converged).as_str().to_string(),
            nonconverged: self.nonconv,
            contacts: self.contacts / n,
            max_penetration: self.pen,
            kinetic: self.ke / n,
            steps: self.n,
            cohesion_updates: self.coh_updates / n,
            cohesion_unconverged: self.coh_unconv,
            disc_overlap: self.disc_overlap,
            wall_force_max: self.wall_force / fc,
            strut_steps: self.struts,
            wall_dent_max: self.wall_dent,
        };
        *self = Accumulator {
            struts_window: std::mem::take(&mut self.struts_window),
            ..Default::default()
        };
        row
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row whose fields are all different, with floats that `Display` and ryu write
    /// differently (`0`, `1e-10`, `3`).
    fn row() -> SampleRow {
        SampleRow {
            t: 0.0,
            t_over_t: 1e-10,
            eps_x: -0.25,
            lx: 3.0,
            ly: 1.0 / 3.0,
            area_rel_err: 1e-17,
            sigma_x: 2.5,
            sigma_y: -1.5,
            lw_xx: 4.0,
            lw_yy: 5.0,
            lw_xy: 6.0,
            lw_yx: 7.0,
            sigma_x_raw: 8.0,
            sigma_y_raw: 9.0,
            z: 3.25,
            z_wall: 0.125,
            fabric: 0.5,
            fabric_dev: -0.0625,
            fabric_xy: 1e20,
            iterations: 12.5,
            iterations_max: 40.0,
            residual: 1.25e-9,
            status: "max_iterations".into(),
            nonconverged: 2,
            contacts: 17.0,
            max_penetration: 1e-6,
            kinetic: 0.75,
            steps: 10,
            cohesion_updates: 1.5,
            cohesion_unconverged: 1,
            disc_overlap: 2e-7,
            wall_force_max: 11.0,
            strut_steps: 3,
            wall_dent_max: 2.5e-3,
        }
    }

    #[test]
    fn the_serde_names_are_the_columns() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row()).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next().unwrap(), COLUMNS.join(","));
    }

    #[test]
    fn floats_are_written_with_display() {
        let text = series_csv(&[row()]);
        let fields: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(
            &fields[..6],
            [
                "0",
                "0.0000000001",
                "-0.25",
                "3",
                "0.3333333333333333",
                "0.00000000000000001"
            ]
        );
        assert_eq!(fields[18], "100000000000000000000");
        assert_eq!(fields[22], "max_iterations");
    }

    #[test]
    fn a_series_reads_back_as_written() {
        let rows = vec![row(), SampleRow { t: 1.0, ..row() }];
        assert_eq!(parse_series(&series_csv(&rows)).unwrap(), rows);
        assert_eq!(parse_series(&series_csv(&[])).unwrap(), []);
    }

    #[test]
    fn the_older_header_reads_the_missing_columns_as_zero() {
        let full = series_csv(&[row()]);
        let v1: String = full
            .lines()
            .map(|l| l.split(',').take(COLUMNS_V1).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        let r = parse_series(&v1).unwrap();
        let want = SampleRow {
            cohesion_updates: 0.0,
            cohesion_unconverged: 0,
            disc_overlap: 0.0,
            wall_force_max: 0.0,
            strut_steps: 0,
            wall_dent_max: 0.0,
            ..row()
        };
        assert_eq!(r, [want]);
        // Files written before yielding walls existed lack only the dent.
        let v2: String = full
            .lines()
            .map(|l| l.split(',').take(COLUMNS_V2).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        let r = parse_series(&v2).unwrap();
        assert_eq!(
            r,
            [SampleRow {
                wall_dent_max: 0.0,
                ..row()
            }]
        );
    }

    #[test]
    fn bad_input_is_refused_with_the_row() {
        let full = series_csv(&[row(), row()]);
        let other = full.replacen("t_over_T", "t_over_t", 1);
        assert!(matches!(parse_series(&other), Err(SeriesError::Columns)));
        let bad = full.replacen("max_iterations,2,", "max_iterations,two,", 2);
        let bad = bad.replacen("max_iterations,two,", "max_iterations,2,", 1);
        let e = parse_series(&bad).unwrap_err();
        assert!(
            e.to_string().starts_with("row 2: malformed: field 23:"),
            "{e}"
        );
        let short = full + "1,2\n";
        let e = parse_series(&short).unwrap_err();
        assert!(matches!(e, SeriesError::Row { row: 3, .. }), "{e}");
    }
}
