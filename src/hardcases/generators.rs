//! Scene generators of the hard cases: large or computed scenes that a list of `[[disc]]`s
//! cannot express (a column of n discs, a pyramid, a confined packing, a DLA arm, ...).
//!
//! A generator adds discs and walls to the world built from the case's scene keys (walls,
//! materials, gravity and time step of the file come first) and returns *marks*: named disc
//! and wall index sets that checks refer to (`walls = "floor"`, `disc = "heavy"`). Some
//! generators set a scene value they compute (the tilted gravity of `ramp_disc`, the cohesion of
//! `hanging_chain`, the tip load of `dla_arm`); each says so below and in `hardcases/README.md`.
//! All are deterministic (the random ones take a `seed`).
//!
//! ## The DLA arm: a statically determinate tree
//! `dla_arm` grows an off-lattice DLA cluster ([`crate::prepare::dla`]), builds its contact graph
//! (pairs with gap ≤ max(d, 1e-9)), and keeps the shortest path (breadth-first) from the seed to
//! the disc farthest from it. A shortest path has no chords, so the arm is a chain: disc k
//! touches only k − 1 and k + 1. The seed is fixed; a constant force F = s e is applied at the
//! tip's centre, e ⊥ (tip − seed). Without gravity each contact k then carries exactly the tip
//! load (a chain with 3 rows per contact is statically determinate): on the tip side, with n
//! the normal towards the tip, t = (−n_y, n_x), p_c the contact point,
//!
//! ```text
//!   f_n = −s e·n,   f_t = −s e·t,   m = −s (x_tip − p_c) × e,
//! ```
//!
//! and the contact holds iff `f_n + F_c ≥ 0`, `|f_t| ≤ μ (f_n + F_c)`, `|m| ≤ μ_R (f_n + F_c)`.
//! Each is linear in s, so the largest admissible load `s_lim` is a minimum over contacts of
//! closed-form bounds; the generator applies `s = load_factor · s_lim`. Below 1 the arm must
//! stay still; above 1 it must move.

use crate::engine::grid::CellGrid;
use crate::engine::material::Material;
use crate::engine::particles::DiscSpec;
use crate::engine::walls::{BoxSpeeds, Wall};
use crate::engine::world::World;
use crate::prepare::dla::{DlaParams, grow};
use crate::scene::dense_packing;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use thiserror::Error;
use toml::{Table, Value};

/// A bad generator section.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("generator.{key}: {what}")]
pub struct GeneratorError {
    /// The key.
    pub key: String,
    /// What is wrong.
    pub what: String,
}

fn gerr(key: &str, what: impl Into<String>) -> GeneratorError {
    GeneratorError {
        key: key.to_string(),
        what: what.into(),
    }
}

/// Named index sets of discs and walls, and numbers the generator computed (for the report).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Marks {
    /// Disc sets.
    pub discs: BTreeMap<String, Vec<usize>>,
    /// Wall sets.
    pub walls: BTreeMap<String, Vec<usize>>,
    /// Computed numbers (e.g. `load_limit`), reported as metrics.
    pub info: BTreeMap<String, f64>,
}

impl Marks {
    fn disc(&mut self, k: &str, v: Vec<usize>) {
        self.discs.insert(k.into(), v);
    }
    fn wall(&mut self, k: &str, v: Vec<usize>) {
        self.walls.insert(k.into(), v);
    }
}

fn one() -> f64 {
    1.0
}
fn one_usize() -> usize {
    1
}
fn yes() -> bool {
    true
}

/// `kind = "column"`: n discs of radius `radius` stacked on a floor at y = 0 (added), centres
/// at x = `x`, touching. Marks: `floor`, `bottom`, `top`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Column {
    n: usize,
    #[serde(default = "one")]
    radius: f64,
    #[serde(default)]
    x: f64,
}

/// `kind = "pyramid"`: a triangular (hexagonal-packed) pyramid of `rows` rows on a floor at
/// y = 0, bottom row of `rows` touching discs spanning [0, 2 r rows]; with `side_walls` two
/// walls touch the bottom row's ends. Marks: `floor`, `sides`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Pyramid {
    rows: usize,
    #[serde(default = "one")]
    radius: f64,
    #[serde(default = "yes")]
    side_walls: bool,
}

/// `kind = "heavy_on_bed"`: a bed of `bed_rows` hexagonal rows of light discs (radius
/// `radius`, even rows `bed_width` discs spanning the box [0, 2 r bed_width] exactly, odd rows
/// one fewer, in the hollows) on a floor between two side walls, and one disc `mass_ratio`
/// times heavier (radius r √mass_ratio) resting on the two top-row discs nearest the centre.
/// Marks: `floor`, `sides`, `heavy`, `bed`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HeavyOnBed {
    bed_width: usize,
    #[serde(default = "one_usize")]
    bed_rows: usize,
    #[serde(default = "one")]
    radius: f64,
    mass_ratio: f64,
}

/// `kind = "packing"`: the gravity-deposited random dense packing of [`dense_packing`]
/// (`n` discs, radii in [0.7, 1], `seed`), put in a box `[0, W] × [0, top]` with `top` the
/// highest disc top plus `headroom` (a closed box: four walls, the world's box). The lid
/// moves down at `lid_speed + lid_rate · top` (`lid_rate` a strain rate, 1/time), the side
/// walls inwards at `side_speed`. Materials and gravity
/// come from the scene. Marks: `floor`, `lid`, `sides`, `box`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Packing {
    n: usize,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    headroom: f64,
    #[serde(default)]
    lid_speed: f64,
    #[serde(default)]
    lid_rate: f64,
    #[serde(default)]
    side_speed: f64,
}

/// `kind = "ramp_disc"`: one disc of radius `radius` at rest on a floor at y = 0 (added),
/// under gravity of magnitude `g` tilted by θ, tan θ = `tan_theta`: the world's gravity is
/// SET to `g (sin θ, −cos θ)` (the scene's `gravity` is ignored). Marks: `floor`, `disc`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RampDisc {
    #[serde(default = "one")]
    radius: f64,
    tan_theta: f64,
    #[serde(default = "one")]
    g: f64,
}

/// `kind = "hanging_chain"`: a fixed anchor disc at the origin and `n` discs hanging below it,
/// touching, held only by cohesion. The disc–disc cohesion is SET to
/// `F_c = n m |g| / pull_ratio` (the load of the top contact over F_c is `pull_ratio`); the
/// scene must give gravity and `material.cohesion_range > 0`. Marks: `anchor`, `first`,
/// `bottom`, `chain`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HangingChain {
    n: usize,
    #[serde(default = "one")]
    radius: f64,
    pull_ratio: f64,
}

/// `kind = "dla_arm"`: see the module docs. `cluster` discs of radius 1 grown with `seed`;
/// the arm is the path from the seed to the farthest disc. The tip's load is SET to
/// `load_factor · s_lim` perpendicular to the arm's chord. The scene must have no gravity.
/// Marks: `root`, `tip`, `arm`; info: `arm_discs`, `load_limit`, `tip_load`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DlaArm {
    cluster: usize,
    #[serde(default)]
    seed: u64,
    load_factor: f64,
}

/// `kind = "overlapping"`: an `nx × ny` square lattice of discs (radius `radius`) with
/// spacing `2 r − overlap·r`, so that neighbours overlap by `overlap·r`, each jittered by up to
/// `jitter·r` (uniform, `seed`), in a closed box leaving `room` (a fraction of the lattice
/// size) free on each side. Sets `allow_overlaps`. Marks: `box`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Overlapping {
    nx: usize,
    ny: usize,
    #[serde(default = "one")]
    radius: f64,
    overlap: f64,
    #[serde(default)]
    jitter: f64,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    room: f64,
}

/// `kind = "lattice"`: an `nx × ny` square lattice of touching discs (radius `radius`,
/// centres at `(r + 2 r i, r + 2 r j)`, exactly representable for r = 1), at rest; with `box`
/// a closed box touching the outer discs. Without a box and gravity a cohesive lattice carries
/// no self-stress (along each row and column the end disc has one neighbour), so the exact
/// step solution at rest is unique: every physical impulse zero, nothing moves. Marks: `box`
/// (with a box), `corner` (disc 0).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Lattice {
    nx: usize,
    ny: usize,
    #[serde(default = "one")]
    radius: f64,
    #[serde(default, rename = "box")]
    with_box: bool,
}

fn parse<T: for<'de> Deserialize<'de>>(t: &Table) -> Result<T, GeneratorError> {
    let mut t = t.clone();
    t.remove("kind");
    Value::Table(t)
        .try_into()
        .map_err(|e: toml::de::Error| gerr("", e.message().replace('\n', " ")))
}

fn positive(key: &str, v: f64) -> Result<(), GeneratorError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(gerr(key, format!("{v} must be positive and finite")))
    }
}

/// A count of discs (or of rows of discs): at least `min`, and within what the memory can
/// simulate ([`crate::limits`]), checked before any disc is added.
fn at_least(key: &str, v: usize, min: usize) -> Result<(), GeneratorError> {
    if v < min {
        return Err(gerr(key, format!("{v} must be at least {min}")));
    }
    crate::limits::check_discs("discs", v).map_err(|e| gerr(key, e.to_string()))
}

/// Generator names, for messages.
pub const KINDS: &str = "column, pyramid, heavy_on_bed, packing, lattice, ramp_disc, hanging_chain, dla_arm, overlapping";

/// Run the generator `t` on `w`. Returns the marks and whether overlaps are intended.
pub fn generate(t: &Table, w: &mut World) -> Result<(Marks, bool), GeneratorError> {
    let kind = match t.get("kind") {
        Some(Value::String(s)) => s.as_str(),
        _ => return Err(gerr("kind", format!("missing (one of: {KINDS})"))),
    };
    let mut m = Marks::default();
    let mut overlaps = false;
    match kind {
        "column" => {
            let g: Column = parse(t)?;
            at_least("n", g.n, 1)?;
            positive("radius", g.radius)?;
            m.wall("floor", vec![w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]))]);
            let first = w.discs.len();
            for k in 0..g.n {
                w.add_disc(DiscSpec::at(
                    g.x,
                    g.radius * (1.0 + 2.0 * k as f64),
                    g.radius,
                ));
            }
            m.disc("bottom", vec![first]);
            m.disc("top", vec![first + g.n - 1]);
        }
        "pyramid" => {
            let g: Pyramid = parse(t)?;
            at_least("rows", g.rows, 1)?;
            positive("radius", g.radius)?;
            let r = g.radius;
            m.wall("floor", vec![w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]))]);
            if g.side_walls {
                let a = w.add_wall(Wall::new([0.0, 0.0], [1.0, 0.0]));
                let b = w.add_wall(Wall::new([2.0 * r * g.rows as f64, 0.0], [-1.0, 0.0]));
                m.wall("sides", vec![a, b]);
            }
            for k in 0..g.rows {
                for i in 0..g.rows - k {
                    let x = r * (1.0 + k as f64 + 2.0 * i as f64);
                    let y = r * (1.0 + k as f64 * 3f64.sqrt());
                    w.add_disc(DiscSpec::at(x, y, r));
                }
            }
        }
        "heavy_on_bed" => {
            let g: HeavyOnBed = parse(t)?;
            at_least("bed_width", g.bed_width, 2)?;
            positive("radius", g.radius)?;
            positive("mass_ratio", g.mass_ratio)?;
            at_least("bed_rows", g.bed_rows, 1)?;
            let rows = g.bed_rows;
            let r = g.radius;
            let width = 2.0 * r * g.bed_width as f64;
            let big = r * g.mass_ratio.sqrt();
            if 2.0 * big >= width {
                return Err(gerr(
                    "bed_width",
                    format!("the heavy disc (radius {big}) does not fit on a bed {width} wide"),
                ));
            }
            m.wall("floor", vec![w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]))]);
            let a = w.add_wall(Wall::new([0.0, 0.0], [1.0, 0.0]));
            let b = w.add_wall(Wall::new([width, 0.0], [-1.0, 0.0]));
            m.wall("sides", vec![a, b]);
            let mut bed = Vec::new();
            let mut top: Vec<(f64, f64)> = Vec::new();
            for k in 0..rows {
                let (count, x0) = if k % 2 == 0 {
                    (g.bed_width, r)
                } else {
                    (g.bed_width - 1, 2.0 * r)
                };
                let y = r * (1.0 + k as f64 * 3f64.sqrt());
                top.clear();
                for i in 0..count {
                    let x = x0 + 2.0 * r * i as f64;
                    bed.push(w.add_disc(DiscSpec::at(x, y, r)));
                    top.push((x, y));
                }
            }
            // The adjacent top-row pair whose midpoint is nearest the centre.
            let c = 0.5 * width;
            let j = (0..top.len() - 1)
                .min_by(|&a, &b| {
                    let da = (0.5 * (top[a].0 + top[a + 1].0) - c).abs();
                    let db = (0.5 * (top[b].0 + top[b + 1].0) - c).abs();
                    da.total_cmp(&db)
                })
                .expect("at least two top-row discs");
            let xm = 0.5 * (top[j].0 + top[j + 1].0);
            let half = 0.5 * (top[j + 1].0 - top[j].0);
            let y = top[j].1 + ((big + r).powi(2) - half * half).sqrt();
            m.disc("heavy", vec![w.add_disc(DiscSpec::at(xm, y, big))]);
            m.disc("bed", bed);
        }
        "packing" => {
            let g: Packing = parse(t)?;
            at_least("n", g.n, 1)?;
            if !(g.headroom.is_finite() && g.headroom >= 0.0) {
                return Err(gerr("headroom", "must be finite and >= 0"));
            }
            if !(g.lid_speed.is_finite() && g.lid_rate.is_finite() && g.side_speed.is_finite()) {
                return Err(gerr("lid_speed", "speeds must be finite"));
            }
            let p = dense_packing(g.n, g.seed);
            let width = p.walls[2].point[0];
            let d = &p.discs;
            let top = (0..d.len()).map(|i| d.y[i] + d.r[i]).fold(0.0, f64::max) + g.headroom;
            for i in 0..d.len() {
                w.add_disc(DiscSpec::at(d.x[i], d.y[i], d.r[i]));
            }
            let lid = g.lid_speed + g.lid_rate * top;
            let speeds = BoxSpeeds {
                left: g.side_speed,
                right: g.side_speed,
                bottom: 0.0,
                top: lid,
            };
            let b = w.add_box(0.0, width, 0.0, top, speeds);
            m.wall("floor", vec![b.bottom]);
            m.wall("lid", vec![b.top]);
            m.wall("sides", vec![b.left, b.right]);
            m.wall("box", vec![b.left, b.right, b.bottom, b.top]);
            m.info.insert("lid_speed".into(), lid);
            m.info.insert("box_width".into(), width);
            m.info.insert("box_height".into(), top);
        }
        "ramp_disc" => {
            let g: RampDisc = parse(t)?;
            positive("radius", g.radius)?;
            positive("g", g.g)?;
            if !(g.tan_theta.is_finite() && g.tan_theta >= 0.0) {
                return Err(gerr("tan_theta", "must be finite and >= 0"));
            }
            let th = g.tan_theta.atan();
            w.gravity = [g.g * th.sin(), -g.g * th.cos()];
            m.wall("floor", vec![w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]))]);
            m.disc(
                "disc",
                vec![w.add_disc(DiscSpec::at(0.0, g.radius, g.radius))],
            );
        }
        "hanging_chain" => {
            let g: HangingChain = parse(t)?;
            at_least("n", g.n, 1)?;
            positive("radius", g.radius)?;
            positive("pull_ratio", g.pull_ratio)?;
            let gn = w.gravity[0].hypot(w.gravity[1]);
            if gn == 0.0 {
                return Err(gerr("kind", "hanging_chain needs gravity"));
            }
            if w.material.cohesion_range <= 0.0 {
                return Err(gerr(
                    "kind",
                    "hanging_chain needs material.cohesion_range > 0",
                ));
            }
            let r = g.radius;
            let ghat = [w.gravity[0] / gn, w.gravity[1] / gn];
            let anchor = w.add_disc(DiscSpec {
                fixed: true,
                ..DiscSpec::at(0.0, 0.0, r)
            });
            let mut chain = Vec::new();
            for k in 1..=g.n {
                let s = 2.0 * r * k as f64;
                chain.push(w.add_disc(DiscSpec::at(s * ghat[0], s * ghat[1], r)));
            }
            let weight = g.n as f64 * PI * r * r * gn;
            w.material.cohesion = weight / g.pull_ratio;
            m.disc("anchor", vec![anchor]);
            m.disc("first", vec![chain[0]]);
            m.disc("bottom", vec![*chain.last().unwrap()]);
            m.disc("top_contact", vec![anchor, chain[0]]);
            m.disc("chain", chain);
            m.info.insert("cohesion".into(), w.material.cohesion);
            m.info.insert("top_contact_load".into(), weight);
        }
        "dla_arm" => {
            let g: DlaArm = parse(t)?;
            at_least("cluster", g.cluster, 2)?;
            positive("load_factor", g.load_factor)?;
            if w.gravity != [0.0, 0.0] {
                return Err(gerr(
                    "kind",
                    "dla_arm needs gravity = [0, 0] (the tip load is the only load)",
                ));
            }
            let s = grow(&DlaParams::new(g.cluster), g.seed)
                .map_err(|e| gerr("cluster", e.to_string()))?;
            let path = arm_path(
                &s.discs.iter().map(|d| [d.x, d.y, d.r]).collect::<Vec<_>>(),
                w.material.cohesion_range.max(1e-9),
            );
            if path.len() < 2 {
                return Err(gerr("cluster", "the cluster has no arm"));
            }
            let pts: Vec<[f64; 3]> = path
                .iter()
                .map(|&k| [s.discs[k].x, s.discs[k].y, s.discs[k].r])
                .collect();
            let (tip, root) = (pts[pts.len() - 1], pts[0]);
            let chord = [tip[0] - root[0], tip[1] - root[1]];
            let l = chord[0].hypot(chord[1]);
            let e = [-chord[1] / l, chord[0] / l];
            let lim = arm_load_limit(&pts, e, &w.material);
            let load = g.load_factor * lim;
            let first = w.discs.len();
            for (k, p) in pts.iter().enumerate() {
                let mut d = DiscSpec::at(p[0], p[1], p[2]);
                d.fixed = k == 0;
                if k == pts.len() - 1 {
                    d.fx = load * e[0];
                    d.fy = load * e[1];
                }
                w.add_disc(d);
            }
            m.disc("root", vec![first]);
            m.disc("tip", vec![first + pts.len() - 1]);
            m.disc("arm", (first..first + pts.len()).collect());
            m.info.insert("arm_discs".into(), pts.len() as f64);
            m.info.insert("load_limit".into(), lim);
            m.info.insert("tip_load".into(), load);
        }
        "overlapping" => {
            let g: Overlapping = parse(t)?;
            at_least("nx", g.nx, 1)?;
            at_least("ny", g.ny, 1)?;
            positive("radius", g.radius)?;
            if !(g.overlap.is_finite() && g.overlap >= 0.0 && g.overlap < 1.0) {
                return Err(gerr(
                    "overlap",
                    "must be in [0, 1) (a fraction of the radius)",
                ));
            }
            if !(g.jitter.is_finite() && g.jitter >= 0.0 && g.jitter < 0.5) {
                return Err(gerr(
                    "jitter",
                    "must be in [0, 0.5) (a fraction of the radius)",
                ));
            }
            if !(g.room.is_finite() && g.room >= 0.0) {
                return Err(gerr("room", "must be finite and >= 0"));
            }
            use rand::rngs::Xoshiro256PlusPlus;
            use rand::{RngExt, SeedableRng};
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(g.seed);
            let r = g.radius;
            let s = 2.0 * r - g.overlap * r;
            let (lx, ly) = (
                s * (g.nx - 1) as f64 + 2.0 * r,
                s * (g.ny - 1) as f64 + 2.0 * r,
            );
            let (mx, my) = (g.room * lx + g.jitter * r, g.room * ly + g.jitter * r);
            for j in 0..g.ny {
                for i in 0..g.nx {
                    let (jx, jy) = if g.jitter > 0.0 {
                        (
                            rng.random_range(-g.jitter..g.jitter) * r,
                            rng.random_range(-g.jitter..g.jitter) * r,
                        )
                    } else {
                        (0.0, 0.0)
                    };
                    w.add_disc(DiscSpec::at(
                        mx + r + s * i as f64 + jx,
                        my + r + s * j as f64 + jy,
                        r,
                    ));
                }
            }
            let b = w.add_box(0.0, lx + 2.0 * mx, 0.0, ly + 2.0 * my, BoxSpeeds::default());
            m.wall("box", vec![b.left, b.right, b.bottom, b.top]);
            m.wall("floor", vec![b.bottom]);
            overlaps = true;
        }
        "lattice" => {
            let g: Lattice = parse(t)?;
            at_least("nx", g.nx, 1)?;
            at_least("ny", g.ny, 1)?;
            positive("radius", g.radius)?;
            let r = g.radius;
            let first = w.discs.len();
            for j in 0..g.ny {
                for i in 0..g.nx {
                    w.add_disc(DiscSpec::at(
                        r + 2.0 * r * i as f64,
                        r + 2.0 * r * j as f64,
                        r,
                    ));
                }
            }
            m.disc("corner", vec![first]);
            if g.with_box {
                let b = w.add_box(
                    0.0,
                    2.0 * r * g.nx as f64,
                    0.0,
                    2.0 * r * g.ny as f64,
                    BoxSpeeds::default(),
                );
                m.wall("box", vec![b.left, b.right, b.bottom, b.top]);
                m.wall("floor", vec![b.bottom]);
            }
        }
        other => {
            return Err(gerr(
                "kind",
                format!("unknown generator '{other}' (one of: {KINDS})"),
            ));
        }
    }
    Ok((m, overlaps))
}

/// Shortest contact path (breadth-first, ties by index) from disc 0 to the disc farthest from
/// it among those reachable; contacts are pairs with gap ≤ `range`.
pub fn arm_path(d: &[[f64; 3]], range: f64) -> Vec<usize> {
    let n = d.len();
    let (x, y, r): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        d.iter().map(|p| p[0]).collect(),
        d.iter().map(|p| p[1]).collect(),
        d.iter().map(|p| p[2]).collect(),
    );
    let mut pairs = Vec::new();
    CellGrid::new().candidate_pairs(&x, &y, &r, range, &mut pairs);
    let mut adj = vec![Vec::new(); n];
    for (i, j) in pairs {
        let (i, j) = (i as usize, j as usize);
        if (x[j] - x[i]).hypot(y[j] - y[i]) - r[i] - r[j] <= range {
            adj[i].push(j);
            adj[j].push(i);
        }
    }
    for a in &mut adj {
        a.sort_unstable();
    }
    let mut parent = vec![usize::MAX; n];
    let mut seen = vec![false; n];
    let mut queue = std::collections::VecDeque::from([0usize]);
    seen[0] = true;
    let mut far = (0.0f64, 0usize);
    while let Some(i) = queue.pop_front() {
        let dist = (x[i] - x[0]).hypot(y[i] - y[0]);
        if dist > far.0 {
            far = (dist, i);
        }
        for &j in &adj[i] {
            if !seen[j] {
                seen[j] = true;
                parent[j] = i;
                queue.push_back(j);
            }
        }
    }
    let mut path = vec![far.1];
    while *path.last().unwrap() != 0 {
        path.push(parent[*path.last().unwrap()]);
    }
    path.reverse();
    path
}

/// Largest tip load s (direction `e`, at the last disc's centre) the chain `pts` (disc 0 fixed)
/// carries statically with `mat` (see the module docs). `f64::INFINITY` if no contact limits it.
pub fn arm_load_limit(pts: &[[f64; 3]], e: [f64; 2], mat: &Material) -> f64 {
    let tip = pts[pts.len() - 1];
    let fc = mat.cohesion;
    let mut lim = f64::INFINITY;
    // s·a ≤ b with b ≥ 0: only a > 0 limits s.
    let mut bound = |a: f64, b: f64| {
        if a > 0.0 {
            lim = lim.min(b / a);
        }
    };
    for k in 0..pts.len() - 1 {
        let (p, q) = (pts[k], pts[k + 1]);
        let l = (q[0] - p[0]).hypot(q[1] - p[1]);
        let n = [(q[0] - p[0]) / l, (q[1] - p[1]) / l];
        let t = [-n[1], n[0]];
        let pc = [p[0] + p[2] * n[0], p[1] + p[2] * n[1]];
        let beta = -(e[0] * n[0] + e[1] * n[1]);
        let alpha_t = -(e[0] * t[0] + e[1] * t[1]);
        let arm = [tip[0] - pc[0], tip[1] - pc[1]];
        let alpha_m = -(arm[0] * e[1] - arm[1] * e[0]);
        bound(-beta, fc);
        bound(alpha_t.abs() - mat.mu * beta, mat.mu * fc);
        bound(alpha_m.abs() - mat.mu_roll * beta, mat.mu_roll * fc);
    }
    lim
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_arm_limit_is_the_rolling_limit_at_the_root() {
        // Three discs in a row along x, load along +y at the tip: the root contact has the
        // longest lever arm (tip centre at 4 − 1 = 3 from the contact point), no normal load,
        // so s_lim = min(μ_R F_c / 3, μ F_c).
        let pts = [[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [4.0, 0.0, 1.0]];
        let mat = Material {
            mu: 0.3,
            mu_roll: 0.2,
            cohesion: 1.0,
            cohesion_range: 1e-4,
        };
        let lim = arm_load_limit(&pts, [0.0, 1.0], &mat);
        assert!((lim - 0.2 / 3.0).abs() < 1e-15, "{lim}");
        // Pulling along the arm: cohesion limits.
        assert!((arm_load_limit(&pts, [1.0, 0.0], &mat) - 1.0).abs() < 1e-15);
        // Pushing along the arm: nothing limits.
        assert_eq!(arm_load_limit(&pts, [-1.0, 0.0], &mat), f64::INFINITY);
    }

    #[test]
    fn arm_path_is_a_chordless_chain() {
        let s = grow(&DlaParams::new(200), 3).unwrap();
        let d: Vec<[f64; 3]> = s.discs.iter().map(|d| [d.x, d.y, d.r]).collect();
        let p = arm_path(&d, 1e-4);
        assert!(p.len() >= 5, "{}", p.len());
        assert_eq!(p[0], 0);
        for a in 0..p.len() {
            for b in a + 1..p.len() {
                let (u, v) = (d[p[a]], d[p[b]]);
                let gap = (u[0] - v[0]).hypot(u[1] - v[1]) - u[2] - v[2];
                if b == a + 1 {
                    assert!(gap <= 1e-4);
                } else {
                    assert!(gap > 1e-4, "chord {a}-{b}");
                }
            }
        }
    }

    #[test]
    fn unknown_kind_and_bad_keys_are_errors() {
        let mut w = World::new(1e-3);
        let t: Table = "kind = \"spiral\"".parse().unwrap();
        assert!(
            generate(&t, &mut w)
                .unwrap_err()
                .to_string()
                .contains("unknown generator 'spiral'")
        );
        let t: Table = "kind = \"column\"\nn = 3\nradus = 1.0".parse().unwrap();
        assert!(
            generate(&t, &mut w)
                .unwrap_err()
                .to_string()
                .contains("radus")
        );
        let t: Table = "kind = \"column\"\nn = 0".parse().unwrap();
        assert!(
            generate(&t, &mut w)
                .unwrap_err()
                .to_string()
                .contains("generator.n")
        );
    }
}
