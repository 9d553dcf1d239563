//! `kneader prepare`: grow a sample (ballistic deposit or off-lattice DLA cluster, see
//! [`crate::prepare`]) and precompact it with the contact-dynamics engine to a target volume
//! fraction ([`crate::knead::compact`]: uniaxial for deposits — the top wall moves down —,
//! biaxial for DLA clusters — the square shrinks symmetrically —, at logarithmic strain rate 1,
//! paper material, cohesive frictionless walls, no gravity).
//!
//! Output directory (written atomically: it appears complete or not at all):
//! - `state.csv` (`id,x,y,theta,vx,vy,omega,r`) and `box.csv` (`xmin,xmax,ymin,ymax`): the
//!   compacted sample, the input of `kneader knead`; `contacts.csv`: the contacts and forces of
//!   its last compaction step ([`crate::knead::frame`]);
//! - `initial/state.csv`, `initial/box.csv`: the raw sample before compaction;
//! - `compaction.csv`: one row per block of `--every` steps (block means), columns
//!   [`COMPACTION_COLUMNS`]; `t` runs from −t_c to 0 (0 = end of compaction), stresses are
//!   reduced `σ r / F_c` (compressive positive), `*_raw` in force per length;
//! - `before.{svg,png}` (the raw sample with its touching pairs; it carries no forces yet),
//!   `after.{svg,png}` (the compacted sample with its force network) (the paper's Fig. 2 a–d),
//!   `compaction.{svg,png}`
//!   (σ_xx, σ_yy against t, the left part of the paper's Fig. 3), `summary.md`.

use crate::cli::knead::SimOpts;
use crate::experiment::batch::progress_bar;
use crate::knead::frame::Frame;
use crate::knead::{
    Compacted, Compaction, CompactionSettings, SampleRow, State, compact_sample,
    paper_amplitude_near,
};
use crate::output::{AtomicDir, write_atomic};
use crate::plot::network::Network;
use crate::plot::snapshot::write_force_chains;
use crate::plot::snapshot::{SnapshotOptions, write_png, write_svg};
use crate::plot::stress::{Curve, PALETTE, Panel, write_figure};
use crate::prepare::ballistic::{self, BallisticParams, DepositWidth};
use crate::prepare::dla::{self, DlaParams};
use crate::prepare::{DiscInit, Radii, Sample, max_overlap};
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Largest target volume fraction accepted: random close packing of discs (≈ 0.84). Rigid
/// discs compacted from a random loose sample jam below it; walls driven further would have to
/// push discs through each other.
pub const NU_MAX: f64 = 0.84;

/// Columns of `compaction.csv`.
pub const COMPACTION_COLUMNS: [&str; 19] = [
    "t",
    "nu",
    "lx",
    "ly",
    "sigma_xx",
    "sigma_yy",
    "sigma_xx_raw",
    "sigma_yy_raw",
    "lw_xx",
    "lw_yy",
    "lw_xy",
    "z",
    "z_wall",
    "iterations",
    "iterations_max",
    "residual",
    "nonconverged",
    "max_penetration",
    "kinetic",
];

/// Which preparation.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Ballistic deposit, compacted uniaxially in the deposition direction (y).
    Ballistic,
    /// Off-lattice DLA cluster in its square box, compacted biaxially.
    Dla,
}

/// Arguments of `kneader prepare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Preparation: ballistic (deposit + uniaxial compaction) or dla (cluster + biaxial).
    #[arg(long)]
    pub kind: Kind,
    /// Number of discs (count, >= 2).
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    /// Target volume fraction after compaction (dimensionless, below 0.84).
    #[arg(long, default_value_t = 0.42, allow_negative_numbers = true)]
    pub nu: f64,
    /// Random seed (integer); the same seed gives the same sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (replaced atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Ballistic only: kneading amplitude A (natural strain) that sets the deposit width so that
    /// the compacted box has L_x/L_y = e^{2A}; default: the paper's for --nu (0.36 at 0.42,
    /// 0.16 at 0.63).
    #[arg(long, allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// Ballistic only: deposit width (units of r) instead of the kneading-rectangle width.
    #[arg(long, conflicts_with = "amplitude", allow_negative_numbers = true)]
    pub width: Option<f64>,
    /// Smallest disc radius (units of r); radii are uniform in [r_min, r_max].
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub r_min: f64,
    /// Largest disc radius (units of r); equal to --r-min: monodisperse.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub r_max: f64,
    /// DLA only: minimum walk step (fraction of the smallest radius, in (0, 1]).
    #[arg(long, default_value_t = 0.25, allow_negative_numbers = true)]
    pub min_step: f64,
    /// Largest disc-disc overlap or wall protrusion accepted in the compacted state (units of
    /// r); beyond it the command fails (the outputs are still written, for inspection).
    #[arg(long, default_value_t = 1e-3)]
    pub max_overlap: f64,
    /// Simulation options (solver, tolerance, time step, rate number).
    #[command(flatten)]
    pub sim: SimOpts,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Grow the raw sample described by the arguments.
pub fn raw_sample(a: &Args) -> Result<Sample> {
    let radii = if a.r_min == a.r_max {
        Radii::Mono(a.r_min)
    } else {
        Radii::Uniform {
            min: a.r_min,
            max: a.r_max,
        }
    };
    match a.kind {
        Kind::Ballistic => {
            let width = match (a.width, a.amplitude) {
                (Some(w), _) => DepositWidth::Fixed(w),
                (None, amp) => {
                    let amplitude = match amp.or_else(|| paper_amplitude_near(a.nu)) {
                        Some(x) => x,
                        None => bail!(
                            "no paper amplitude for --nu {} (paper: 0.42 -> 0.36, 0.63 -> 0.16); give --amplitude or --width",
                            a.nu
                        ),
                    };
                    DepositWidth::Kneading {
                        nu: a.nu,
                        amplitude,
                    }
                }
            };
            Ok(ballistic::deposit(
                &BallisticParams {
                    n: a.n,
                    radii,
                    width,
                },
                a.seed,
            )?)
        }
        Kind::Dla => {
            if a.width.is_some() || a.amplitude.is_some() {
                bail!("--width and --amplitude apply to --kind ballistic only");
            }
            Ok(dla::grow(
                &DlaParams {
                    n: a.n,
                    radii,
                    min_step: a.min_step,
                },
                a.seed,
            )?)
        }
    }
}

/// `compaction.csv` text. ν at the row's time t (block centre) from the prescribed box:
/// A(t) = A_1 e^{−t} (uniaxial) or A_1 e^{−2t} (biaxial), A_1 = disc area / ν_target, t ≤ 0.
pub fn compaction_csv(rows: &[SampleRow], mode: Compaction, disc_area: f64, nu: f64) -> String {
    let a1 = disc_area / nu;
    let k = match mode {
        Compaction::Uniaxial => 1.0,
        Compaction::Biaxial => 2.0,
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(COMPACTION_COLUMNS).expect("in-memory CSV");
    for r in rows {
        let nu_t = disc_area / (a1 * (-k * r.t).exp());
        let rec = [
            r.t,
            nu_t,
            r.lx,
            r.ly,
            r.sigma_x,
            r.sigma_y,
            r.sigma_x_raw,
            r.sigma_y_raw,
            r.lw_xx,
            r.lw_yy,
            r.lw_xy,
            r.z,
            r.z_wall,
            r.iterations,
            r.iterations_max,
            r.residual,
            r.nonconverged as f64,
            r.max_penetration,
            r.kinetic,
        ];
        w.write_record(rec.iter().map(|v| v.to_string()))
            .expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("CSV is UTF-8")
}

/// The raw sample: discs and the pairs that touch (within 1e-9 r), drawn thin grey — it has
/// never been stepped, so it has no forces.
fn snapshot_before(stem: &Path, discs: &[DiscInit], sample: &State, title: String) -> Result<()> {
    let opts = SnapshotOptions::force_chains(title, 700, Network::touching(discs, 1e-9));
    write_svg(&stem.with_extension("svg"), discs, &sample.bbox, &opts)?;
    write_png(&stem.with_extension("png"), discs, &sample.bbox, &opts)?;
    Ok(())
}

/// Run `kneader prepare`.
pub fn run(a: Args) -> Result<()> {
    if !(a.nu.is_finite() && a.nu > 0.0 && a.nu < NU_MAX) {
        bail!(
            "--nu {}: the target volume fraction must be in (0, {NU_MAX}) (random close packing of discs; rigid discs cannot be compacted beyond it)",
            a.nu
        );
    }
    if !(a.max_overlap.is_finite() && a.max_overlap >= 0.0) {
        bail!(
            "--max-overlap {} must be finite and >= 0 (units of r)",
            a.max_overlap
        );
    }
    let (physics, mapping) = a.sim.physics()?;
    let solver = a.sim.solver_spec()?;
    if !(a.sim.dt.is_finite() && a.sim.dt > 0.0) || a.sim.every == 0 {
        bail!(
            "--dt {} must be > 0 and --every {} >= 1",
            a.sim.dt,
            a.sim.every
        );
    }
    let rate = a.sim.report_physics(&physics, &mapping);
    if !a.quiet {
        eprintln!("kneader prepare: {rate}");
    }

    let t0 = Instant::now();
    let sample = raw_sample(&a).context("preparation")?;
    let prepare_s = t0.elapsed().as_secs_f64();
    let nu0 = sample.volume_fraction();
    if nu0 >= a.nu {
        bail!(
            "--nu {}: the raw sample already has nu = {nu0:.4}; nothing to compact",
            a.nu
        );
    }
    let mode = match a.kind {
        Kind::Ballistic => Compaction::Uniaxial,
        Kind::Dla => Compaction::Biaxial,
    };
    let duration = match mode {
        Compaction::Uniaxial => (a.nu / nu0).ln(),
        Compaction::Biaxial => 0.5 * (a.nu / nu0).ln(),
    };
    let pb = progress_bar((duration / a.sim.dt).ceil() as u64, a.quiet);
    pb.set_message("steps");
    let t1 = Instant::now();
    let settings = CompactionSettings {
        mode,
        nu: a.nu,
        dt: a.sim.dt,
        every: a.sim.every,
        solver: solver.clone(),
        physics,
        // The period only labels rows (t/T); compaction does not depend on it.
        period: 1.0,
    };
    let Compacted {
        initial,
        world,
        output: comp,
    } = compact_sample(&sample, &settings, |s| pb.set_position(s)).context("compaction")?;
    pb.finish_and_clear();
    let compact_s = t1.elapsed().as_secs_f64();
    let fin = State::of_world(&world).expect("the world has a box");
    let fin_discs = fin.disc_inits();
    let fin_sample = Sample {
        discs: fin_discs.clone(),
        bbox: fin.bbox,
    };
    let nu1 = fin_sample.volume_fraction();
    let overlap = max_overlap(&fin_discs);
    let protrusion = fin_sample.max_wall_protrusion();

    let dir = AtomicDir::create(&a.out)?;
    fin.write(dir.path())?;
    let sub = dir.file("initial");
    std::fs::create_dir_all(&sub)?;
    initial.write(&sub)?;
    write_atomic(
        &dir.file("compaction.csv"),
        compaction_csv(&comp.rows, mode, sample.disc_area(), a.nu).as_bytes(),
    )?;
    let kind = match a.kind {
        Kind::Ballistic => "ballistic deposit",
        Kind::Dla => "DLA cluster",
    };
    snapshot_before(
        &dir.file("before"),
        &sample.discs,
        &initial,
        format!("{kind}, N = {}, nu = {nu0:.3}", a.n),
    )?;
    let how = match mode {
        Compaction::Uniaxial => "uniaxially",
        Compaction::Biaxial => "biaxially",
    };
    let fin_frame = Frame::of_world(&world);
    fin_frame.write_contacts(dir.path())?;
    write_force_chains(
        &dir.file("after"),
        &fin_frame,
        &format!("{kind}, compacted {how} to nu = {nu1:.3}"),
        700,
    )?;
    let curve = |label: &str, y: Vec<f64>, c: usize| Curve {
        label: label.into(),
        x: comp.rows.iter().map(|r| r.t).collect(),
        y,
        band: None,
        color: PALETTE[c],
        dashed: false,
    };
    let panel = Panel {
        title: format!(
            "{} compaction of a {kind}, nu {nu0:.3} -> {:.3}",
            how.trim_end_matches("ly"),
            a.nu
        ),
        x_label: "t (1/|eps_dot|), 0 = end of compaction".into(),
        y_label: "sigma r / F_c".into(),
        curves: vec![
            curve("sigma_xx", comp.rows.iter().map(|r| r.sigma_x).collect(), 0),
            curve("sigma_yy", comp.rows.iter().map(|r| r.sigma_y).collect(), 1),
        ],
        vlines: vec![],
    };
    write_figure(&dir.file("compaction"), &[panel], (900, 420))?;

    let radii = if a.r_min == a.r_max {
        format!("{}", a.r_min)
    } else {
        format!("uniform in [{}, {}]", a.r_min, a.r_max)
    };
    let mut md = String::new();
    let _ = writeln!(md, "# kneader prepare\n");
    let _ = writeln!(
        md,
        "- kind: {kind}, N = {}, radii {radii}, seed {}",
        a.n, a.seed
    );
    let _ = writeln!(
        md,
        "- raw sample: box {:.6} x {:.6}, nu = {nu0:.6} ({prepare_s:.3} s)",
        initial.bbox.width(),
        initial.bbox.height()
    );
    let _ = writeln!(
        md,
        "- compaction: {how}, strain rate 1, duration t_c = {:.6}, {} steps (dt = {:.6e}), every {} steps",
        comp.duration, comp.counts.steps, world.dt, a.sim.every
    );
    let _ = writeln!(md, "- rate: {rate}");
    let _ = writeln!(
        md,
        "- solver {} tol {:e}: {:.1} iterations/step, {} steps not converged, {compact_s:.2} s",
        a.sim.describe_solver(&solver),
        solver.tol(),
        comp.counts.iterations as f64 / comp.counts.steps.max(1) as f64,
        comp.counts.nonconverged
    );
    let _ = writeln!(
        md,
        "- compacted: box {:.6} x {:.6} (L_x/L_y = {:.6}, ln/2 = {:.6}), nu = {nu1:.6} (target {}, relative error {:.2e})",
        fin.bbox.width(),
        fin.bbox.height(),
        fin.bbox.width() / fin.bbox.height(),
        0.5 * (fin.bbox.width() / fin.bbox.height()).ln(),
        a.nu,
        (nu1 - a.nu).abs() / a.nu
    );
    let _ = writeln!(
        md,
        "- deepest disc-disc overlap {overlap:.3e}, deepest wall protrusion {protrusion:.3e} (tolerance {:e})",
        a.max_overlap
    );
    if let Some(r) = comp.rows.last() {
        let _ = writeln!(
            md,
            "- last block: sigma_xx r/F_c = {:.6e}, sigma_yy r/F_c = {:.6e}, z = {:.3}",
            r.sigma_x, r.sigma_y, r.z
        );
    }
    write_atomic(&dir.file("summary.md"), md.as_bytes())?;
    dir.commit()?;
    if !a.quiet {
        eprint!("{md}");
    }
    if overlap.max(protrusion) > a.max_overlap {
        bail!(
            "compacted state has an overlap of {:.3e} r, above --max-overlap {:e} (written to {} for inspection)",
            overlap.max(protrusion),
            a.max_overlap,
            a.out.display()
        );
    }
    Ok(())
}
