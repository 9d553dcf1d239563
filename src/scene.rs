//! Scenes: TOML scene files (`kneader run --scene FILE.toml`) and built-in scene generators.
//!
//! The file format is documented key by key in `scenes/README.md`. Parsing uses serde with
//! `deny_unknown_fields` everywhere, so a misspelt key is an error; after parsing, the world is
//! validated ([`World::validate`]: positive radii and dt, finite numbers, unit normals after
//! normalisation, no overlap beyond [`crate::engine::world::OVERLAP_TOL`]). Every error is one line
//! naming the key (with its line in the file) or the disc (0-based, as `id` in `final.csv`).
//!
//! Generators: [`dense_packing`] builds a random, gravity-deposited dense packing by the
//! Visscher–Bolsterli rule (used by the NSGS benchmark and the convergence test).

use crate::engine::material::Material;
use crate::engine::particles::DiscSpec;
use crate::engine::walls::{BoxSpeeds, Wall};
use crate::engine::world::{World, WorldError};
use ccp_solvers::{SettingsError, Solver, SolverSpec};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;

/// A scene that could not be read.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read")]
    Io(#[from] std::io::Error),
    /// TOML syntax or schema error (unknown key, missing key, wrong type).
    #[error("line {line} (`{text}`): {message}")]
    Parse {
        /// 1-based line of the offending key.
        line: usize,
        /// The line's text, trimmed.
        text: String,
        /// What is wrong.
        message: String,
    },
    /// A value out of range or an inconsistent world.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A bad key that is not about the world.
    #[error("{key}: {what}")]
    Key {
        /// The key, e.g. `time.steps`.
        key: &'static str,
        /// What is wrong.
        what: String,
    },
    /// Bad solver settings.
    #[error("[solver]")]
    Solver(#[from] SettingsError),
}

/// The whole file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Gravity acceleration (default `[0, 0]`).
    #[serde(default)]
    pub gravity: [f64; 2],
    /// Time stepping.
    pub time: TimeSection,
    /// Disc–disc material (default frictionless, non-cohesive).
    #[serde(default)]
    pub material: MaterialSection,
    /// Disc–wall material (default frictionless, non-cohesive).
    #[serde(default)]
    pub wall_material: MaterialSection,
    /// Half-plane walls.
    #[serde(default, rename = "wall")]
    pub walls: Vec<WallSection>,
    /// Optional box (four walls).
    #[serde(default, rename = "box")]
    pub box_: Option<BoxSection>,
    /// Discs.
    #[serde(default, rename = "disc")]
    pub discs: Vec<DiscSection>,
    /// Solver.
    #[serde(default)]
    pub solver: SolverSection,
}

/// `[time]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeSection {
    /// Time step h (> 0).
    pub dt: f64,
    /// Number of steps (≥ 1).
    pub steps: u64,
}

/// `[material]` / `[wall_material]`: every key optional, default 0.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    /// μ.
    #[serde(default)]
    pub mu: f64,
    /// μ_R (a length).
    #[serde(default)]
    pub mu_roll: f64,
    /// F_c (a force).
    #[serde(default)]
    pub cohesion: f64,
    /// d (a length).
    #[serde(default)]
    pub cohesion_range: f64,
}

impl MaterialSection {
    /// As an engine material.
    pub fn material(&self) -> Material {
        Material {
            mu: self.mu,
            mu_roll: self.mu_roll,
            cohesion: self.cohesion,
            cohesion_range: self.cohesion_range,
        }
    }
}

/// `[[wall]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallSection {
    /// A point on the wall.
    pub point: [f64; 2],
    /// Normal into the domain (normalised on reading).
    pub normal: [f64; 2],
    /// Prescribed velocity (default 0).
    #[serde(default)]
    pub velocity: [f64; 2],
}

/// `[box]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSection {
    /// Left wall position.
    pub xmin: f64,
    /// Right wall position.
    pub xmax: f64,
    /// Bottom wall position.
    pub ymin: f64,
    /// Top wall position.
    pub ymax: f64,
    /// Inward speed of the left wall.
    #[serde(default)]
    pub left: f64,
    /// Inward speed of the right wall.
    #[serde(default)]
    pub right: f64,
    /// Inward speed of the bottom wall.
    #[serde(default)]
    pub bottom: f64,
    /// Inward speed of the top wall.
    #[serde(default)]
    pub top: f64,
}

/// `[[disc]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DiscSection {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub r: f64,
    /// Initial angle (default 0).
    #[serde(default)]
    pub theta: f64,
    /// Initial velocity x.
    #[serde(default)]
    pub vx: f64,
    /// Initial velocity y.
    #[serde(default)]
    pub vy: f64,
    /// Initial angular velocity.
    #[serde(default)]
    pub omega: f64,
    /// Constant force x.
    #[serde(default)]
    pub fx: f64,
    /// Constant force y.
    #[serde(default)]
    pub fy: f64,
    /// Constant torque.
    #[serde(default)]
    pub torque: f64,
    /// Kinematic disc.
    #[serde(default)]
    pub fixed: bool,
}

impl From<&DiscSection> for DiscSpec {
    fn from(d: &DiscSection) -> DiscSpec {
        DiscSpec {
            x: d.x,
            y: d.y,
            r: d.r,
            theta: d.theta,
            vx: d.vx,
            vy: d.vy,
            omega: d.omega,
            fx: d.fx,
            fy: d.fy,
            torque: d.torque,
            fixed: d.fixed,
        }
    }
}

/// Solver names in files (`[solver] kind` of scenes, `solver` of `experiment.toml`): a
/// registry name or variant name ([`ccp_solvers::registry`]), written as the spec's label. The
/// tolerance and caps are separate keys.
pub mod solver_name {
    use ccp_solvers::SolverSpec;
    use serde::{Deserialize, Deserializer, Serializer};

    /// Write the spec's label.
    pub fn serialize<S: Serializer>(spec: &SolverSpec, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&spec.label())
    }

    /// Read a name through the registry.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<SolverSpec, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

/// `[solver]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// Solver (a registry name or variant, default `nsgs`); its tolerance and cap are the keys
    /// below.
    #[serde(default = "default_solver", with = "solver_name")]
    pub kind: SolverSpec,
    /// Tolerance on the solver's residual (default 1e-10).
    #[serde(default = "default_tol")]
    pub tol: f64,
    /// Iteration cap (NSGS sweeps / Clarabel interior-point iterations per QP; default: the
    /// solver's own default).
    #[serde(default)]
    pub max_iter: Option<usize>,
}

fn default_tol() -> f64 {
    1e-10
}

fn default_solver() -> SolverSpec {
    SolverSpec::named("nsgs").expect("nsgs is registered")
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            kind: default_solver(),
            tol: default_tol(),
            max_iter: None,
        }
    }
}

impl SolverSection {
    /// The solver spec: `kind` at tolerance `tol`, capped at `max_iter` if given.
    pub fn spec(&self) -> SolverSpec {
        let s = self.kind.clone().with_tol(self.tol);
        match self.max_iter {
            Some(m) => s.with_max_iter(m),
            None => s,
        }
    }

    /// Build the solver (settings validated).
    pub fn build(&self) -> Result<Box<dyn Solver + Send>, SettingsError> {
        self.spec().build()
    }
}

/// A TOML error as (1-based line, that line's text trimmed, one-line message).
pub fn toml_error_parts(text: &str, e: &toml::de::Error) -> (usize, String, String) {
    let mut start = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let line = text[..start].matches('\n').count() + 1;
    let line_text = text.lines().nth(line - 1).unwrap_or("").trim().to_string();
    (line, line_text, e.message().replace(['\n', '\r'], " "))
}

/// A TOML error on one line: `line L (`text`): message`.
pub fn toml_error_line(text: &str, e: &toml::de::Error) -> String {
    let (line, t, m) = toml_error_parts(text, e);
    format!("line {line} (`{t}`): {m}")
}

/// A loaded, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The world at t = 0.
    pub world: World,
    /// Number of steps to run.
    pub steps: u64,
    /// Solver settings.
    pub solver: SolverSection,
}

impl Scene {
    /// Read and validate a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)?;
        Scene::from_toml(&text)
    }

    /// Parse and validate scene text.
    pub fn from_toml(text: &str) -> Result<Scene, SceneError> {
        let file: SceneFile = toml::from_str(text).map_err(|e| {
            let (line, text, message) = toml_error_parts(text, &e);
            SceneError::Parse {
                line,
                text,
                message,
            }
        })?;
        Scene::from_file(&file)
    }

    /// Build and validate the world of a parsed file.
    pub fn from_file(f: &SceneFile) -> Result<Scene, SceneError> {
        if f.time.steps < 1 {
            return Err(SceneError::Key {
                key: "time.steps",
                what: "must be at least 1".into(),
            });
        }
        let mut w = World::new(f.time.dt);
        w.gravity = f.gravity;
        w.material = f.material.material();
        w.wall_material = f.wall_material.material();
        for (k, s) in f.walls.iter().enumerate() {
            let l = s.normal[0].hypot(s.normal[1]);
            if !(l.is_finite() && l > 0.0) {
                return Err(WorldError::Wall {
                    wall: k,
                    what: format!("normal {:?} must be non-zero and finite", s.normal),
                }
                .into());
            }
            w.add_wall(Wall::new(s.point, s.normal).with_velocity(s.velocity));
        }
        if let Some(b) = &f.box_ {
            let v = [
                b.xmin, b.xmax, b.ymin, b.ymax, b.left, b.right, b.bottom, b.top,
            ];
            if !v.iter().all(|x| x.is_finite()) {
                return Err(SceneError::Key {
                    key: "box",
                    what: "all values must be finite".into(),
                });
            }
            if !(b.xmin < b.xmax && b.ymin < b.ymax) {
                return Err(SceneError::Key {
                    key: "box",
                    what: "needs xmin < xmax and ymin < ymax".into(),
                });
            }
            let speeds = BoxSpeeds {
                left: b.left,
                right: b.right,
                bottom: b.bottom,
                top: b.top,
            };
            w.add_box(b.xmin, b.xmax, b.ymin, b.ymax, speeds);
        }
        for d in &f.discs {
            w.add_disc(DiscSpec::from(d));
        }
        w.validate()?;
        f.solver.build()?;
        Ok(Scene {
            world: w,
            steps: f.time.steps,
            solver: f.solver.clone(),
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Generators
// ---------------------------------------------------------------------------------------------

/// A random dense packing of `n` discs deposited under gravity, Visscher–Bolsterli style.
///
/// Radii are uniform in [0.7, 1.0]. The container is a floor at y = 0 and side walls at x = 0
/// and x = W, with W chosen so that the packing is roughly square. Discs are placed one at a
/// time: each falls vertically from a random x until it touches the floor or a disc, then rolls
/// down over its support until it touches a second support; it stays when the two supports can
/// hold it against gravity without friction (the upward vertical lies between the two contact
/// normals), otherwise it keeps rolling over the new support, or falls when it passes a
/// support's equator. After 64 pivots a disc stays where it is (rare; the packing is still
/// overlap-free). Every disc thus touches at least one support: about 2 contacts per disc.
///
/// The world has gravity (0, −1), h = 1e-3, the paper's contact law scaled to gravity (μ = 0.3,
/// μ_R = 0.2, F_c = 1, d = 1e-4 between discs; frictionless, non-cohesive walls), all discs at
/// rest. Deterministic in `seed` (xoshiro256++). Cost O(n²) (brute-force neighbour search;
/// fine for the few thousand discs of tests and benches).
pub fn dense_packing(n: usize, seed: u64) -> World {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let radii: Vec<f64> = (0..n).map(|_| rng.random_range(0.7..1.0)).collect();
    let area: f64 = radii.iter().map(|r| std::f64::consts::PI * r * r).sum();
    let width = (area / 0.8).sqrt().max(2.0);
    let mut placed: Vec<[f64; 3]> = Vec::with_capacity(n);
    for &r in &radii {
        let x = rng.random_range(r..(width - r).max(r + 1e-9));
        let p = deposit(&placed, r, x, width, rng.random::<bool>());
        placed.push([p[0], p[1], r]);
    }
    let mut w = World::new(1e-3);
    w.gravity = [0.0, -1.0];
    w.material = Material {
        mu: 0.3,
        mu_roll: 0.2,
        cohesion: 1.0,
        cohesion_range: 1e-4,
    };
    w.wall_material = Material::FRICTIONLESS;
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    w.add_wall(Wall::new([0.0, 0.0], [1.0, 0.0]));
    w.add_wall(Wall::new([width, 0.0], [-1.0, 0.0]));
    for p in placed {
        w.add_disc(DiscSpec::at(p[0], p[1], p[2]));
    }
    w
}

/// Obstacles met while rolling/falling.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hit {
    Disc(usize),
    Floor,
    Wall,
    None,
}

/// Highest landing point of a disc of radius `r` falling at abscissa `x` from height `y_from`.
fn drop_at(placed: &[[f64; 3]], r: f64, x: f64, y_from: f64) -> (f64, Hit) {
    let mut best = (r, Hit::Floor);
    for (k, p) in placed.iter().enumerate() {
        let s = r + p[2];
        let dx = x - p[0];
        if dx.abs() >= s {
            continue;
        }
        let y = p[1] + (s * s - dx * dx).sqrt();
        if y <= y_from + 1e-12 && y > best.0 {
            best = (y, Hit::Disc(k));
        }
    }
    best
}

/// Place one disc (radius `r`, released at abscissa `x0`); `tie_right` breaks exact ties.
fn deposit(placed: &[[f64; 3]], r: f64, x0: f64, width: f64, tie_right: bool) -> [f64; 2] {
    let (mut y, mut hit) = drop_at(placed, r, x0, f64::INFINITY);
    let mut x = x0;
    let mut prev: Option<usize> = None;
    for _ in 0..64 {
        let Hit::Disc(s) = hit else { return [x, y] };
        let c = placed[s];
        let rho = r + c[2];
        let phi0 = ((x - c[0]) / rho).clamp(-1.0, 1.0).asin();
        if y < c[1] {
            return [x, y]; // below the support's equator: wedged, stay
        }
        let dir = if phi0 > 0.0 || (phi0 == 0.0 && tie_right) {
            1.0
        } else {
            -1.0
        };
        let phi_end = dir * std::f64::consts::FRAC_PI_2;
        let at = |phi: f64| [c[0] + rho * phi.sin(), c[1] + rho * phi.cos()];
        // Earliest obstacle on the arc phi0 → phi_end.
        let mut first = (phi_end, Hit::None);
        let consider = |phi: f64, h: Hit, first: &mut (f64, Hit)| {
            if dir * (phi - phi0) >= -1e-12 && dir * (first.0 - phi) > 0.0 {
                *first = (phi, h);
            }
        };
        for (k, p) in placed.iter().enumerate() {
            if k == s {
                continue;
            }
            let dk = r + p[2];
            let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
            let dist = dx.hypot(dy);
            if dist >= rho + dk || dist <= (rho - dk).abs() || dist == 0.0 {
                continue;
            }
            // Circle (c, rho) ∩ circle (p, dk): angle offset from the direction c → p.
            let cos_a = ((rho * rho + dist * dist - dk * dk) / (2.0 * rho * dist)).clamp(-1.0, 1.0);
            let a = cos_a.acos();
            let base = dx.atan2(dy); // angle from vertical, same convention as phi
            for cand in [base - a, base + a] {
                let mut phi = cand;
                while phi - phi0 > std::f64::consts::PI {
                    phi -= 2.0 * std::f64::consts::PI;
                }
                while phi - phi0 < -std::f64::consts::PI {
                    phi += 2.0 * std::f64::consts::PI;
                }
                if Some(k) == prev && (phi - phi0).abs() < 1e-9 {
                    // The contact we are leaving: only an obstacle if we move into it.
                    let q = at(phi0 + dir * 1e-7);
                    if (q[0] - p[0]).hypot(q[1] - p[1]) >= dk {
                        continue;
                    }
                }
                consider(phi, Hit::Disc(k), &mut first);
            }
        }
        // Floor y = r.
        let cf = (r - c[1]) / rho;
        if cf.abs() <= 1.0 {
            consider(dir * cf.acos(), Hit::Floor, &mut first);
        }
        // Side walls x = r and x = width − r.
        for xw in [r, width - r] {
            let sf = (xw - c[0]) / rho;
            if sf.abs() <= 1.0 {
                consider(sf.asin(), Hit::Wall, &mut first);
            }
        }
        let p = at(first.0);
        (x, y) = (p[0], p[1]);
        match first.1 {
            Hit::Floor | Hit::Wall => return [x, y],
            Hit::None => {
                // Passed the equator: fall from here.
                prev = None;
                (y, hit) = drop_at(placed, r, x, y - 1e-12);
                if hit == Hit::Floor {
                    return [x, y];
                }
            }
            Hit::Disc(k) => {
                // Stable if the vertical lies in the cone of the two contact normals.
                let ns = [(x - c[0]) / rho, (y - c[1]) / rho];
                let q = placed[k];
                let dk = r + q[2];
                let nk = [(x - q[0]) / dk, (y - q[1]) / dk];
                let opposite = ns[0] * nk[0] < 0.0;
                let up = opposite
                    && ns[1] / ns[0].abs().max(1e-300) + nk[1] / nk[0].abs().max(1e-300) > 0.0;
                if up {
                    return [x, y];
                }
                prev = Some(s);
                hit = Hit::Disc(k);
            }
        }
    }
    [x, y]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_packing_is_overlap_free_and_dense() {
        let w = dense_packing(300, 1);
        w.validate().expect("no overlaps");
        let d = &w.discs;
        let height = (0..d.len()).map(|i| d.y[i] + d.r[i]).fold(0.0, f64::max);
        let width = w.walls[2].point[0];
        let area: f64 = (0..d.len()).map(|i| d.mass(i)).sum();
        let nu = area / (width * height);
        assert!(nu > 0.7, "packing fraction {nu}");
        // Every disc touches something (a support).
        let mut w2 = w.clone();
        let mut solver = ccp_solvers::nsgs::Nsgs::default();
        w2.step(&mut solver).unwrap();
        assert!(
            w2.contacts.len() >= 2 * 300 - 50,
            "{} contacts",
            w2.contacts.len()
        );
    }

    #[test]
    fn scene_errors_name_the_key_or_disc() {
        let base = "[time]\ndt = 1e-3\nsteps = 10\n";
        let err = |s: &str| Scene::from_toml(s).unwrap_err().to_string();
        assert!(err("[time]\ndt = 1e-3\n").contains("missing field `steps`"));
        assert!(
            err(&format!("{base}[[disc]]\nx = 0.0\ny = 0.0\nr = -1.0\n"))
                .contains("disc 0: radius -1")
        );
        assert!(err(&format!("{base}foo = 1\n")).contains("line 4"));
        assert!(
            err(&format!("{base}[[disc]]\nx = nan\ny = 0.0\nr = 1.0\n"))
                .contains("disc 0: x = NaN")
        );
        let e = err(&format!(
            "{base}[[disc]]\nx = 0.0\ny = 0.0\nr = 1.0\n[[disc]]\nx = 1.0\ny = 0.0\nr = 1.0\n"
        ));
        assert!(e.contains("discs 0 and 1 overlap"), "{e}");
        assert!(err("[time]\ndt = 0.0\nsteps = 3\n").contains("time.dt"));
        assert!(
            err(&format!("{base}[solver]\nkind = \"magic\"\n")).contains("unknown solver 'magic'")
        );
    }
}
