//! Reading and writing a prepared state: `state.csv` (one row per disc,
//! `id,x,y,theta,vx,vy,omega,r`) and `box.csv` (one row, `xmin,xmax,ymin,ymax`), the files
//! `kneader prepare` writes (issue 4) and `kneader knead` reads and writes.
//!
//! Numbers are written with Rust's shortest round-trip formatting, so a state read back has the
//! same bits as the one written (resume and aggregation rely on that).

use crate::engine::material::Material;
use crate::engine::particles::{DiscSpec, Discs};
use crate::engine::walls::BoxSpeeds;
use crate::engine::world::World;
use crate::prepare::{DiscInit, Rect, Sample};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A state file that cannot be used.
#[derive(Debug, Error)]
pub enum StateError {
    /// A file is missing or unreadable.
    #[error("{path}: cannot read")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Bad CSV content.
    #[error("{path}: {what}")]
    Content {
        /// The file.
        path: PathBuf,
        /// What is wrong (row, column).
        what: String,
    },
}

/// One disc of a state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DiscState {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Angle.
    pub theta: f64,
    /// Velocity x.
    pub vx: f64,
    /// Velocity y.
    pub vy: f64,
    /// Angular velocity.
    pub omega: f64,
    /// Radius.
    pub r: f64,
}

/// A prepared state: discs and the box.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Discs in id order.
    pub discs: Vec<DiscState>,
    /// The box.
    pub bbox: Rect,
}

impl DiscState {
    /// The states of all discs, in their order.
    pub fn all_of(d: &Discs) -> Vec<DiscState> {
        (0..d.len())
            .map(|i| DiscState {
                x: d.x[i],
                y: d.y[i],
                theta: d.theta[i],
                vx: d.vx[i],
                vy: d.vy[i],
                omega: d.omega[i],
                r: d.r[i],
            })
            .collect()
    }
}

impl State {
    /// The state of a world's discs and box (`None` without a box).
    pub fn of_world(w: &World) -> Option<State> {
        let (xmin, xmax, ymin, ymax) = w.box_extent()?;
        let discs = DiscState::all_of(&w.discs);
        Some(State {
            discs,
            bbox: Rect {
                xmin,
                xmax,
                ymin,
                ymax,
            },
        })
    }

    /// Disc centres and radii (for pictures).
    pub fn disc_inits(&self) -> Vec<DiscInit> {
        self.discs
            .iter()
            .map(|d| DiscInit {
                x: d.x,
                y: d.y,
                r: d.r,
            })
            .collect()
    }

    /// A prepared sample at rest (angles and velocities zero).
    pub fn at_rest(sample: &Sample) -> State {
        State {
            discs: sample
                .discs
                .iter()
                .map(|d| DiscState {
                    x: d.x,
                    y: d.y,
                    theta: 0.0,
                    vx: 0.0,
                    vy: 0.0,
                    omega: 0.0,
                    r: d.r,
                })
                .collect(),
            bbox: sample.bbox,
        }
    }

    /// Volume fraction Σ π r² / (L_x L_y).
    pub fn volume_fraction(&self) -> f64 {
        self.discs
            .iter()
            .map(|d| std::f64::consts::PI * d.r * d.r)
            .sum::<f64>()
            / self.bbox.area()
    }

    /// A world with these discs inside the four box walls (at rest), time step `dt` and the
    /// given materials; validated (radii, finite numbers, overlaps).
    pub fn to_world(
        &self,
        dt: f64,
        material: Material,
        wall_material: Material,
    ) -> Result<World, crate::engine::world::WorldError> {
        let w = self.unvalidated_world(dt, material, wall_material);
        w.validate()?;
        Ok(w)
    }

    /// The world of [`State::to_world`] without any check: the discs with their velocities
    /// inside the four box walls (at rest). For callers that validate in their own way.
    pub fn unvalidated_world(&self, dt: f64, material: Material, wall_material: Material) -> World {
        let mut w = World::new(dt);
        w.material = material;
        w.wall_material = wall_material;
        for d in &self.discs {
            w.add_disc(DiscSpec {
                x: d.x,
                y: d.y,
                r: d.r,
                theta: d.theta,
                vx: d.vx,
                vy: d.vy,
                omega: d.omega,
                ..Default::default()
            });
        }
        let b = self.bbox;
        w.add_box(b.xmin, b.xmax, b.ymin, b.ymax, BoxSpeeds::default());
        w
    }

    /// Like [`State::to_world`], but accepting disc–disc overlaps and wall protrusions up to
    /// `max_overlap` (a length): a state written after contact-dynamics steps (compaction,
    /// kneading) carries the small overlaps the solver tolerance leaves (typically 1e-5 r),
    /// which the 1e-9 start tolerance of [`World::validate`] would refuse. Radii and numbers
    /// are checked by [`State::read`]; materials and dt here.
    pub fn to_world_tolerant(
        &self,
        dt: f64,
        material: Material,
        wall_material: Material,
        max_overlap: f64,
    ) -> Result<World, crate::engine::world::WorldError> {
        use crate::engine::world::WorldError;
        let discs = self.disc_inits();
        let ov = crate::prepare::max_overlap(&discs);
        let b = self.bbox;
        let wall = discs.iter().fold(0.0_f64, |m, d| {
            m.max(b.xmin - (d.x - d.r))
                .max(d.x + d.r - b.xmax)
                .max(b.ymin - (d.y - d.r))
                .max(d.y + d.r - b.ymax)
        });
        if ov > max_overlap || wall > max_overlap {
            return Err(WorldError::Parameter {
                name: "state",
                what: format!(
                    "deepest disc overlap {ov:.3e} / wall protrusion {wall:.3e} exceeds the accepted {max_overlap:e} (length units r)"
                ),
            });
        }
        let mut copy = self.clone();
        // Validate everything but the overlaps on a copy with slightly shrunk radii; the world
        // itself keeps the true radii.
        let shrink = 1.0
            - 2.0
                * (ov.max(wall) / discs.iter().map(|d| d.r).fold(f64::INFINITY, f64::min)).max(0.0);
        for d in &mut copy.discs {
            d.r *= shrink;
        }
        copy.to_world(dt, material, wall_material)?;
        Ok(self.unvalidated_world(dt, material, wall_material))
    }

    /// `state.csv` text.
    pub fn state_csv(&self) -> String {
        let mut s = String::from("id,x,y,theta,vx,vy,omega,r\n");
        for (i, d) in self.discs.iter().enumerate() {
            s.push_str(&format!(
                "{i},{},{},{},{},{},{},{}\n",
                d.x, d.y, d.theta, d.vx, d.vy, d.omega, d.r
            ));
        }
        s
    }

    /// `box.csv` text.
    pub fn box_csv(&self) -> String {
        let b = self.bbox;
        format!(
            "xmin,xmax,ymin,ymax\n{},{},{},{}\n",
            b.xmin, b.xmax, b.ymin, b.ymax
        )
    }

    /// Write `state.csv` and `box.csv` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), crate::output::OutputError> {
        crate::output::write_atomic(&dir.join("state.csv"), self.state_csv().as_bytes())?;
        crate::output::write_atomic(&dir.join("box.csv"), self.box_csv().as_bytes())?;
        Ok(())
    }

    /// Read `dir/state.csv` and `dir/box.csv`.
    pub fn read(dir: &Path) -> Result<State, StateError> {
        let sp = dir.join("state.csv");
        let bp = dir.join("box.csv");
        let rows = read_table(&sp, &["id", "x", "y", "theta", "vx", "vy", "omega", "r"])?;
        let brows = read_table(&bp, &["xmin", "xmax", "ymin", "ymax"])?;
        let bad = |p: &Path, what: String| StateError::Content {
            path: p.to_path_buf(),
            what,
        };
        if brows.len() != 1 {
            return Err(bad(
                &bp,
                format!("expected one box row, found {}", brows.len()),
            ));
        }
        let b = &brows[0];
        let bbox = Rect {
            xmin: b[0],
            xmax: b[1],
            ymin: b[2],
            ymax: b[3],
        };
        if !(bbox.width() > 0.0 && bbox.height() > 0.0) {
            return Err(bad(&bp, format!("box {bbox:?} has no positive size")));
        }
        if rows.len() < 2 {
            return Err(bad(
                &sp,
                format!("need at least 2 discs, found {}", rows.len()),
            ));
        }
        let mut discs = Vec::with_capacity(rows.len());
        for (k, r) in rows.iter().enumerate() {
            if r[0] != k as f64 {
                return Err(bad(
                    &sp,
                    format!("row {}: id {} out of order (expected {k})", k + 1, r[0]),
                ));
            }
            if !(r[7] > 0.0) {
                return Err(bad(
                    &sp,
                    format!("row {}: radius {} must be positive", k + 1, r[7]),
                ));
            }
            discs.push(DiscState {
                x: r[1],
                y: r[2],
                theta: r[3],
                vx: r[4],
                vy: r[5],
                omega: r[6],
                r: r[7],
            });
        }
        Ok(State { discs, bbox })
    }
}

/// Read a CSV file whose header starts with `cols` (extra columns are ignored); every value
/// must be a finite number.
pub(crate) fn read_table(path: &Path, cols: &[&str]) -> Result<Vec<Vec<f64>>, StateError> {
    let text = std::fs::read_to_string(path).map_err(|source| StateError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |what: String| StateError::Content {
        path: path.to_path_buf(),
        what,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = rdr
        .headers()
        .map_err(|e| bad(format!("bad header: {e}")))?
        .clone();
    let mut idx = Vec::with_capacity(cols.len());
    for c in cols {
        let k = header
            .iter()
            .position(|h| h.trim() == *c)
            .ok_or_else(|| bad(format!("missing column '{c}'")))?;
        idx.push(k);
    }
    let mut out = Vec::new();
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| bad(format!("row {}: {e}", line + 1)))?;
        let mut row = Vec::with_capacity(cols.len());
        for (c, &k) in cols.iter().zip(&idx) {
            let s = rec.get(k).unwrap_or("").trim();
            let v: f64 = s.parse().map_err(|_| {
                bad(format!(
                    "row {}: column '{c}': '{s}' is not a number",
                    line + 1
                ))
            })?;
            if !v.is_finite() {
                return Err(bad(format!(
                    "row {}: column '{c}': {v} is not finite",
                    line + 1
                )));
            }
            row.push(v);
        }
        out.push(row);
    }
    Ok(out)
}
