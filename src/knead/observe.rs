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
use crate::engine::observables::{box_stress, coordination, love_weber_stress};
use crate::engine::world::StepReport;
use crate::engine::world::World;
use crate::knead::strut::{StrutWindow, max_wall_force};
use ccp_solvers::{N, Status};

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

/// Fabric of the last step's disc–disc contacts with `r̃_n > 0` (zero tensor without contacts).
pub fn fabric(w: &World) -> Fabric {
    let mut f = Fabric::default();
    for c in &w.contacts {
        if matches!(c.partner, Partner::Disc(_)) && c.impulse[N] > 0.0 {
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
pub const COLUMNS: [&str; 33] = [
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
];

/// Columns of `series.csv` before the contact-law columns existed (still read; the missing
/// columns read as 0).
const COLUMNS_V1: usize = 28;

/// One sample: block means (see the module docs). Stresses `sigma_*`, `lw_*` are reduced
/// (σ·r/F_c); `*_raw` are force per length.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleRow {
    /// Block-centre time (units 1/|ε̇|).
    pub t: f64,
    /// t / T.
    pub t_over_t: f64,
    /// Natural strain ε_x = ln(L_x/L_0) at `t`.
    pub eps_x: f64,
    /// Box width at the block end.
    pub lx: f64,
    /// Box height at the block end.
    pub ly: f64,
    /// Largest `|L_x L_y − L_0²| / L_0²` over the block (constant-volume check).
    pub area_rel_err: f64,
    /// σ_x r / F_c.
    pub sigma_x: f64,
    /// σ_y r / F_c.
    pub sigma_y: f64,
    /// Love–Weber σ_xx r / F_c.
    pub lw_xx: f64,
    /// Love–Weber σ_yy r / F_c.
    pub lw_yy: f64,
    /// Love–Weber σ_xy r / F_c.
    pub lw_xy: f64,
    /// Love–Weber σ_yx r / F_c.
    pub lw_yx: f64,
    /// σ_x (force/length).
    pub sigma_x_raw: f64,
    /// σ_y (force/length).
    pub sigma_y_raw: f64,
    /// Coordination number.
    pub z: f64,
    /// Force-carrying wall contacts per disc.
    pub z_wall: f64,
    /// Fabric anisotropy a.
    pub fabric: f64,
    /// 2(φ_xx − φ_yy).
    pub fabric_dev: f64,
    /// φ_xy.
    pub fabric_xy: f64,
    /// Mean solver iterations per step.
    pub iterations: f64,
    /// Largest iteration count of the block.
    pub iterations_max: f64,
    /// Largest exact-law max-norm residual of the block (`Residuals::exact_max`).
    pub residual: f64,
    /// Worst status of the block.
    pub status: String,
    /// Steps of the block whose solve did not converge.
    pub nonconverged: u64,
    /// Mean number of contacts in the CCP.
    pub contacts: f64,
    /// Largest overlap at the start of a step (length).
    pub max_penetration: f64,
    /// Mean kinetic energy.
    pub kinetic: f64,
    /// Steps in the block.
    pub steps: u64,
    /// Mean cohesion shift updates (extra solves) per step.
    pub cohesion_updates: f64,
    /// Steps of the block whose cohesion fixed point did not converge.
    pub cohesion_unconverged: u64,
    /// Largest disc–disc overlap at the start of a step (length).
    pub disc_overlap: f64,
    /// Largest wall-contact normal force of the block (units F_c).
    pub wall_force_max: f64,
    /// Strut steps of the block (a wall-contact force above the strut force).
    pub strut_steps: u64,
}

impl SampleRow {
    /// The CSV record (shortest round-trip formatting).
    pub fn record(&self) -> Vec<String> {
        let f = |x: f64| format!("{x}");
        vec![
            f(self.t),
            f(self.t_over_t),
            f(self.eps_x),
            f(self.lx),
            f(self.ly),
            f(self.area_rel_err),
            f(self.sigma_x),
            f(self.sigma_y),
            f(self.lw_xx),
            f(self.lw_yy),
            f(self.lw_xy),
            f(self.lw_yx),
            f(self.sigma_x_raw),
            f(self.sigma_y_raw),
            f(self.z),
            f(self.z_wall),
            f(self.fabric),
            f(self.fabric_dev),
            f(self.fabric_xy),
            f(self.iterations),
            f(self.iterations_max),
            f(self.residual),
            self.status.clone(),
            self.nonconverged.to_string(),
            f(self.contacts),
            f(self.max_penetration),
            f(self.kinetic),
            self.steps.to_string(),
            f(self.cohesion_updates),
            self.cohesion_unconverged.to_string(),
            f(self.disc_overlap),
            f(self.wall_force_max),
            self.strut_steps.to_string(),
        ]
    }

    /// Parse a record written by [`SampleRow::record`] (`None` on a malformed record).
    pub fn from_record(r: &csv::StringRecord) -> Option<SampleRow> {
        if r.len() != COLUMNS.len() && r.len() != COLUMNS_V1 {
            return None;
        }
        let g = |k: usize| r.get(k)?.parse::<f64>().ok();
        let v2 = r.len() == COLUMNS.len();
        let gf = |k: usize| if v2 { g(k) } else { Some(0.0) };
        let gu = |k: usize| {
            if v2 {
                r.get(k)?.parse::<u64>().ok()
            } else {
                Some(0)
            }
        };
        Some(SampleRow {
            t: g(0)?,
            t_over_t: g(1)?,
            eps_x: g(2)?,
            lx: g(3)?,
            ly: g(4)?,
            area_rel_err: g(5)?,
            sigma_x: g(6)?,
            sigma_y: g(7)?,
            lw_xx: g(8)?,
            lw_yy: g(9)?,
            lw_xy: g(10)?,
            lw_yx: g(11)?,
            sigma_x_raw: g(12)?,
            sigma_y_raw: g(13)?,
            z: g(14)?,
            z_wall: g(15)?,
            fabric: g(16)?,
            fabric_dev: g(17)?,
            fabric_xy: g(18)?,
            iterations: g(19)?,
            iterations_max: g(20)?,
            residual: g(21)?,
            status: r.get(22)?.to_string(),
            nonconverged: r.get(23)?.parse().ok()?,
            contacts: g(24)?,
            max_penetration: g(25)?,
            kinetic: g(26)?,
            steps: r.get(27)?.parse().ok()?,
            cohesion_updates: gf(28)?,
            cohesion_unconverged: gu(29)?,
            disc_overlap: gf(30)?,
            wall_force_max: gf(31)?,
            strut_steps: gu(32)?,
        })
    }
}

/// CSV text of a series.
pub fn series_csv(rows: &[SampleRow]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(COLUMNS).expect("in-memory CSV");
    for r in rows {
        w.write_record(r.record()).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("CSV is UTF-8")
}

/// Parse `series.csv` text; the error names the row.
pub fn parse_series(text: &str) -> Result<Vec<SampleRow>, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let h = rdr.headers().map_err(|e| format!("bad header: {e}"))?;
    let h: Vec<&str> = h.iter().collect();
    if h != COLUMNS && h[..] != COLUMNS[..COLUMNS_V1] {
        return Err("header differs from the series.csv columns of this version".into());
    }
    let mut out = Vec::new();
    for (k, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("row {}: {e}", k + 1))?;
        out.push(SampleRow::from_record(&rec).ok_or_else(|| format!("row {}: malformed", k + 1))?);
    }
    Ok(out)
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
#[derive(Clone, Debug, Default)]
pub struct Accumulator {
    /// The strut rule's window of wall forces (kept by `take`: the window runs across blocks;
    /// build with [`Accumulator::new`]).
    struts_window: StrutWindow,
    coh_updates: f64,
    coh_unconv: u64,
    disc_overlap: f64,
    wall_force: f64,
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
        let co = coordination(w);
        let fb = fabric(w);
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
        for c in w.contacts.iter().filter(|c| !c.is_wall()) {
            self.disc_overlap = self.disc_overlap.max(-c.gap);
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
        };
        *self = Accumulator {
            struts_window: std::mem::take(&mut self.struts_window),
            ..Default::default()
        };
        row
    }
}
