//! The simulated world: discs, walls, materials, gravity, time step, and the contacts (with
//! their impulses) of the last step. [`World::step`] (in [`step`]) advances it by
//! one Moreau–Jean step.
//!
//! Bodies of the CCP are the discs (indices `0..N`) followed by the walls (`N..N+W`). The
//! world keeps the last assembled CCP ([`World::last_problem`]) so that step problems can be
//! recorded or re-solved by another solver without re-running the physics.

use crate::engine::cohesion::CohesionSettings;
use crate::engine::contacts::{Contact, Partner};
use crate::engine::grid::CellGrid;
use crate::engine::material::Material;
use crate::engine::particles::{DiscSpec, Discs};
use crate::engine::walls::{BoxSpeeds, BoxWalls, Wall, box_walls};
use ccp_solvers::{Ccp, JacobianOp, Operator};
use thiserror::Error;

pub mod step;

pub use step::{StepError, StepReport};

/// Relative overlap tolerated at the start of a run: discs `i, j` may overlap by at most
/// `OVERLAP_TOL · min(R_i, R_j)` (a disc and a wall by `OVERLAP_TOL · R`). Large enough for
/// round-off in coordinates written in decimal (a touching pair at `x = 0.1·k`), small enough
/// that any overlap a person typed is caught.
pub const OVERLAP_TOL: f64 = 1e-9;

/// How the alert distance (the largest gap at which a pair becomes a contact) is chosen.
///
/// `alert_disc = max(d, alert_min, factor · h · 2 v_max)`,
/// `alert_wall = max(d_wall, alert_min, factor · h · (v_max + w_max))`, with `v_max` the largest
/// free-velocity speed of a disc (velocity plus one step of gravity and loads), `w_max` the
/// largest wall speed and d, d_wall the cohesive ranges. `2 v_max` (resp. `v_max + w_max`)
/// bounds the closing speed of a pair, so with `factor ≥ 1` no pair can close a gap larger than
/// the alert distance within one step at free-flight speeds; `factor = 2` leaves a margin for
/// speeds gained from impulses during the step. A contact missed anyway shows up as overlap at
/// the start of the next step (reported as `max_penetration`) and is pushed out by the gap term.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DetectionSettings {
    /// Safety factor on the distance a pair can close in one step (dimensionless, default 2).
    pub alert_factor: f64,
    /// Absolute lower bound of the alert distance (length, default 0).
    pub alert_min: f64,
}

impl Default for DetectionSettings {
    fn default() -> Self {
        DetectionSettings {
            alert_factor: 2.0,
            alert_min: 0.0,
        }
    }
}

/// An invalid world (bad input). Messages name the disc, wall or parameter.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum WorldError {
    /// A disc parameter is bad.
    #[error("disc {disc}: {what}")]
    Disc {
        /// Disc index.
        disc: usize,
        /// What is wrong.
        what: String,
    },
    /// A wall parameter is bad.
    #[error("wall {wall}: {what}")]
    Wall {
        /// Wall index.
        wall: usize,
        /// What is wrong.
        what: String,
    },
    /// A global parameter is bad.
    #[error("{name}: {what}")]
    Parameter {
        /// Parameter name (as in the scene file).
        name: &'static str,
        /// What is wrong.
        what: String,
    },
    /// Two discs overlap at the start.
    #[error("discs {i} and {j} overlap by {overlap:e} (tolerance {tol:e})")]
    DiscOverlap {
        /// First disc.
        i: usize,
        /// Second disc.
        j: usize,
        /// Overlap (length).
        overlap: f64,
        /// Tolerance (length).
        tol: f64,
    },
    /// A disc overlaps a wall at the start.
    #[error("disc {disc} overlaps wall {wall} by {overlap:e} (tolerance {tol:e})")]
    WallOverlap {
        /// Disc.
        disc: usize,
        /// Wall.
        wall: usize,
        /// Overlap (length).
        overlap: f64,
        /// Tolerance (length).
        tol: f64,
    },
}

/// The world.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct World {
    /// The discs.
    pub discs: Discs,
    /// The walls (half-planes).
    pub walls: Vec<Wall>,
    /// Indices of the walls of the box, if the world has one.
    pub box_walls: Option<BoxWalls>,
    /// Disc–disc contact material.
    pub material: Material,
    /// Disc–wall contact material.
    pub wall_material: Material,
    /// Gravity (acceleration, length/time²).
    pub gravity: [f64; 2],
    /// Time step h (time).
    pub dt: f64,
    /// Current time.
    pub time: f64,
    /// Number of steps done.
    pub steps_done: u64,
    /// Alert-distance rule.
    pub detection: DetectionSettings,
    /// Discretisation of the cohesion barrier ([`crate::engine::cohesion`]).
    pub cohesion: CohesionSettings,
    /// Membrane stiffness k_w of compliant walls (force/length; 0 = rigid walls, the default;
    /// [`crate::engine::assembly`]).
    pub wall_stiffness: f64,
    /// Yield force F_y of the walls (force; 0 = walls do not yield, the default): a wall
    /// contact carries at most F_y and the wall gives way plastically beyond it
    /// ([`crate::engine::assembly`], `notes/decisions/0004-yielding-walls.md`).
    pub wall_yield: f64,
    /// Contacts of the last step with their solved impulses, sorted by [`Contact::key`].
    pub contacts: Vec<Contact>,
    /// Time origin of the current run of equal steps: `(t0, n0, h)`, so that
    /// `time = t0 + (steps_done − n0)·h` carries no accumulated round-off.
    pub(crate) clock: (f64, u64, f64),
    // The step's problem and buffers are rebuilt by every step (nothing in them carries over),
    // so a saved world (a run's checkpoint) leaves them out.
    #[serde(skip, default = "empty_ccp")]
    pub(crate) ccp: Ccp,
    #[serde(skip)]
    pub(crate) scratch: Scratch,
}

/// The problem of a world that has not stepped.
fn empty_ccp() -> Ccp {
    Ccp {
        laws: Vec::new(),
        op: Operator::Jacobian(JacobianOp::default()),
    }
}

/// Reusable buffers of the stepper.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    pub grid: CellGrid,
    pub pairs: Vec<(u32, u32)>,
    pub contacts: Vec<Contact>,
    pub v_free0: Vec<f64>,
    pub v_start: Vec<f64>,
    pub v: Vec<f64>,
    pub r: Vec<[f64; 3]>,
}

impl World {
    /// An empty world with time step `dt`, no gravity, frictionless non-cohesive materials.
    pub fn new(dt: f64) -> Self {
        World {
            discs: Discs::new(),
            walls: Vec::new(),
            box_walls: None,
            material: Material::FRICTIONLESS,
            wall_material: Material::FRICTIONLESS,
            gravity: [0.0, 0.0],
            dt,
            time: 0.0,
            steps_done: 0,
            detection: DetectionSettings::default(),
            cohesion: CohesionSettings::default(),
            wall_stiffness: 0.0,
            wall_yield: 0.0,
            contacts: Vec::new(),
            clock: (0.0, 0, dt),
            ccp: empty_ccp(),
            scratch: Scratch::default(),
        }
    }

    /// Add a disc; returns its index.
    pub fn add_disc(&mut self, d: DiscSpec) -> usize {
        self.discs.push(d)
    }

    /// Add a wall; returns its index.
    pub fn add_wall(&mut self, w: Wall) -> usize {
        self.walls.push(w);
        self.walls.len() - 1
    }

    /// Add the four walls of the box `[xmin, xmax] × [ymin, ymax]` (inward normal speeds
    /// `speeds`) and remember them as the world's box.
    pub fn add_box(
        &mut self,
        xmin: f64,
        xmax: f64,
        ymin: f64,
        ymax: f64,
        speeds: BoxSpeeds,
    ) -> BoxWalls {
        let [l, r, b, t] = box_walls(xmin, xmax, ymin, ymax, speeds);
        let bw = BoxWalls {
            left: self.add_wall(l),
            right: self.add_wall(r),
            bottom: self.add_wall(b),
            top: self.add_wall(t),
        };
        self.box_walls = Some(bw);
        bw
    }

    /// Current box extents `(xmin, xmax, ymin, ymax)` from the box walls' positions.
    pub fn box_extent(&self) -> Option<(f64, f64, f64, f64)> {
        let b = self.box_walls?;
        Some((
            self.walls[b.left].point[0],
            self.walls[b.right].point[0],
            self.walls[b.bottom].point[1],
            self.walls[b.top].point[1],
        ))
    }

    /// Set the inward normal speeds of the box walls (for kinematic driving between steps).
    pub fn set_box_speeds(&mut self, s: BoxSpeeds) {
        if let Some(b) = self.box_walls {
            self.walls[b.left].velocity = [s.left, 0.0];
            self.walls[b.right].velocity = [-s.right, 0.0];
            self.walls[b.bottom].velocity = [0.0, s.bottom];
            self.walls[b.top].velocity = [0.0, -s.top];
        }
    }

    /// Number of CCP bodies (discs + walls).
    pub fn body_count(&self) -> usize {
        self.discs.len() + self.walls.len()
    }

    /// The CCP assembled in the last step (impulses of its solution are in [`World::contacts`]).
    pub fn last_problem(&self) -> &Ccp {
        &self.ccp
    }

    /// Solved (shifted) impulses of the last step, in CCP contact order.
    pub fn last_impulses(&self) -> Vec<[f64; 3]> {
        self.contacts.iter().map(|c| c.impulse).collect()
    }

    /// Force exerted by the discs on each wall during the last step (impulse / h), linear part.
    pub fn wall_forces(&self) -> Vec<[f64; 2]> {
        let mut f = vec![[0.0; 2]; self.walls.len()];
        for c in &self.contacts {
            if let Partner::Wall(w) = c.partner {
                let p = c.impulse_on_j();
                f[w as usize][0] += p[0] / self.dt;
                f[w as usize][1] += p[1] / self.dt;
            }
        }
        f
    }

    /// Kinetic energy `Σ ½ m |v|² + ½ I ω²` of the free (non-fixed) discs.
    pub fn kinetic_energy(&self) -> f64 {
        let d = &self.discs;
        (0..d.len())
            .filter(|&i| !d.fixed[i])
            .map(|i| {
                0.5 * d.mass(i) * (d.vx[i] * d.vx[i] + d.vy[i] * d.vy[i])
                    + 0.5 * d.inertia(i) * d.omega[i] * d.omega[i]
            })
            .sum()
    }

    /// Check the world for bad input: `dt`, gravity, materials, disc and wall data, and overlaps
    /// beyond [`OVERLAP_TOL`] (disc pairs found with the cell grid, O(N)).
    pub fn validate(&self) -> Result<(), WorldError> {
        let par = |name: &'static str, what: String| Err(WorldError::Parameter { name, what });
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return par(
                "time.dt",
                format!("{} must be positive and finite", self.dt),
            );
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return par("gravity", format!("{:?} must be finite", self.gravity));
        }
        if !(self.wall_stiffness.is_finite() && self.wall_stiffness >= 0.0) {
            return par(
                "wall_stiffness",
                format!("{} must be finite and >= 0", self.wall_stiffness),
            );
        }
        if !(self.wall_yield.is_finite() && self.wall_yield >= 0.0) {
            return par(
                "wall_yield",
                format!("{} must be finite and >= 0", self.wall_yield),
            );
        }
        if let Some(e) = self.cohesion.invalid() {
            return par("cohesion_rule", e);
        }
        for (name, m) in [
            ("material", &self.material),
            ("wall_material", &self.wall_material),
        ] {
            if let Some((k, v)) = m.invalid_field() {
                return par(name, format!("{k} = {v} must be finite and >= 0"));
            }
        }
        let d = &self.discs;
        for i in 0..d.len() {
            let bad = |what: String| Err(WorldError::Disc { disc: i, what });
            if !(d.r[i].is_finite() && d.r[i] > 0.0) {
                return bad(format!("radius {} must be positive and finite", d.r[i]));
            }
            for (k, v) in [
                ("x", d.x[i]),
                ("y", d.y[i]),
                ("theta", d.theta[i]),
                ("vx", d.vx[i]),
                ("vy", d.vy[i]),
                ("omega", d.omega[i]),
                ("fx", d.fx[i]),
                ("fy", d.fy[i]),
                ("torque", d.torque[i]),
            ] {
                if !v.is_finite() {
                    return bad(format!("{k} = {v} must be finite"));
                }
            }
        }
        for (w, wall) in self.walls.iter().enumerate() {
            let bad = |what: String| Err(WorldError::Wall { wall: w, what });
            if !wall
                .point
                .iter()
                .chain(&wall.velocity)
                .all(|v| v.is_finite())
            {
                return bad("point and velocity must be finite".into());
            }
            let l = (wall.normal[0].powi(2) + wall.normal[1].powi(2)).sqrt();
            if !l.is_finite() || (l - 1.0).abs() >= 1e-12 {
                return bad(format!("normal {:?} must be a unit vector", wall.normal));
            }
        }
        // ---- overlaps ----
        let mut grid = CellGrid::new();
        let mut pairs = Vec::new();
        grid.candidate_pairs(&d.x, &d.y, &d.r, 0.0, &mut pairs);
        for (i, j) in pairs {
            let (i, j) = (i as usize, j as usize);
            let dist = ((d.x[j] - d.x[i]).powi(2) + (d.y[j] - d.y[i]).powi(2)).sqrt();
            let overlap = d.r[i] + d.r[j] - dist;
            let tol = OVERLAP_TOL * d.r[i].min(d.r[j]);
            if overlap > tol {
                return Err(WorldError::DiscOverlap { i, j, overlap, tol });
            }
        }
        for i in 0..d.len() {
            for (w, wall) in self.walls.iter().enumerate() {
                let overlap = -wall.gap(d.x[i], d.y[i], d.r[i]);
                let tol = OVERLAP_TOL * d.r[i];
                if overlap > tol {
                    return Err(WorldError::WallOverlap {
                        disc: i,
                        wall: w,
                        overlap,
                        tol,
                    });
                }
            }
        }
        Ok(())
    }
}
