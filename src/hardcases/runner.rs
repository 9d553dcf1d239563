//! Running one case with one solver, and judging its checks.
//!
//! A run builds the world (scene keys → generator → offset → validation), then takes the
//! scene's steps with the solver. After every step (and once before the first) each check
//! records one *sample* of its quantity; at the end the samples of the last `window` steps are
//! reduced (mean, max, last or a finite difference, depending on the quantity) to the check's
//! value, compared with its target.
//!
//! Nothing a solver does can crash a run: a step `Err` (solver error or non-finite state), a
//! non-finite or exploding kinetic energy, an exhausted time budget, even a panic inside the
//! solver, end the run early and become its `failure` (with the step); the case then fails.
//! A step whose solve did not converge is counted by status, and the first such step is
//! recorded with its contact (`failed_contact`) when the solver named one.
//!
//! **Energy drift.** With constant body forces (gravity g, loads f) the mechanical energy is
//! `E = K − Σ_i (m_i g + f_i)·(x_i − x_i(0))`; moving walls deliver the work
//! `W(t) = Σ_steps h Σ_w (−f_w)·v_w` (f_w the force of the discs on wall w). Rigid, perfectly
//! inelastic contacts only dissipate, so `energy_drift = max_t [E(t) − E(0) − W(t)] / E_ref`,
//! `E_ref = K(0) + Σ_i (m_i |g| + |f_i|) R_i` (absolute when `E_ref = 0`), is energy the scheme
//! created. Exceptions that are physics, not error: cohesion does work `≤ F_c d` per closing
//! contact, and the gap term pushes initial overlaps apart (overlap recovery).

use super::case::{CaseInstance, CheckSpec, Op, Quantity, Select, Target};
use super::generators::{Marks, generate};
use super::setup::SetupError;
use crate::compare::record::{Recorder, capture};
use crate::engine::contacts::Partner;
use crate::engine::observables::box_stress;
use crate::engine::particles::DiscSpec;
use crate::engine::world::StepReport;
use crate::engine::world::{World, WorldError};
use crate::scene::{Scene, SceneFile};
use ccp_solvers::{SolverSpec, Status};
use std::collections::BTreeMap;
use std::time::Instant;

/// Statuses in the order of the CSV columns.
pub const STATUSES: [Status; 5] = [
    Status::Converged,
    Status::MaxIterations,
    Status::NumericalFailure,
    Status::Infeasible,
    Status::Stalled,
];

/// Per-run statistics over the steps taken.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunStats {
    /// Steps taken (successfully).
    pub steps: u64,
    /// Steps requested.
    pub steps_requested: u64,
    /// Σ solver iterations (NSGS sweeps, Clarabel outer iterations).
    pub iterations_sum: u64,
    /// Largest iterations of one step.
    pub iterations_max: u64,
    /// Σ inner iterations (Clarabel interior-point iterations; NSGS sweeps).
    pub inner_sum: u64,
    /// Largest exact-law residual.
    pub residual_max: f64,
    /// Largest overlap at the start of a step (length).
    pub max_penetration: f64,
    /// Energy drift (see the module docs).
    pub energy_drift: f64,
    /// Wall time of the run (seconds), world building excluded.
    pub time_s: f64,
    /// Steps per status, in the order of [`STATUSES`].
    pub status_counts: [u64; 5],
    /// First step whose solve did not converge: what and where.
    pub first_unconverged: Option<String>,
}

impl RunStats {
    /// Mean iterations per step.
    pub fn iterations_mean(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.iterations_sum as f64 / self.steps as f64
        }
    }
    /// Mean inner iterations per step.
    pub fn inner_mean(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.inner_sum as f64 / self.steps as f64
        }
    }
}

/// Verdict of one check.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckResult {
    /// Label.
    pub name: String,
    /// Comparison.
    pub op: Op,
    /// Measured value (NaN when it could not be measured).
    pub value: f64,
    /// Target (NaN when unknown).
    pub target: f64,
    /// Absolute tolerance.
    pub tol: f64,
    /// Passed.
    pub passed: bool,
    /// Why it could not be measured, if so.
    pub note: String,
}

impl CheckResult {
    /// Distance to failure in tolerances (`> 1` fails); used to pick the worst check.
    pub fn severity(&self) -> f64 {
        if !self.value.is_finite() || !self.target.is_finite() {
            return f64::INFINITY;
        }
        let d = match self.op {
            Op::Eq => (self.value - self.target).abs(),
            Op::Le => self.value - self.target,
            Op::Ge => self.target - self.value,
        };
        if self.tol > 0.0 {
            d / self.tol
        } else if d > 0.0 {
            f64::INFINITY
        } else {
            d
        }
    }
}

/// The result of one case with one solver (serialized in `hardcases.toml`, [`super::parts`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CaseResult {
    /// Case name.
    pub case: String,
    /// Solver label.
    pub solver: String,
    /// All checks passed and the run completed.
    pub passed: bool,
    /// Checks.
    pub checks: Vec<CheckResult>,
    /// Statistics.
    pub stats: RunStats,
    /// Why the run ended early (or could not start), with the step.
    pub failure: Option<String>,
    /// Numbers worth reporting (generator info, regime, σ/F_c, ...).
    pub metrics: BTreeMap<String, String>,
}

impl CaseResult {
    /// The check to show in the one-line summary: the worst one.
    pub fn worst(&self) -> Option<&CheckResult> {
        self.checks
            .iter()
            .max_by(|a, b| a.severity().total_cmp(&b.severity()))
    }
}

/// Build the world of a case: scene keys, then the generator, then the offset; validated
/// (overlaps allowed when the case or its generator says so).
pub fn build_world(case: &CaseInstance) -> Result<(World, Marks), SetupError> {
    let mut file: SceneFile = case.scene.clone();
    let discs = std::mem::take(&mut file.discs);
    let scene = Scene::from_file(&file).map_err(SetupError::Scene)?;
    let mut w = scene.world;
    for d in &discs {
        w.add_disc(DiscSpec::from(d));
    }
    let (mut marks, mut overlaps) = (Marks::default(), case.allow_overlaps);
    if let Some(g) = &case.generator {
        let (m, o) = generate(g, &mut w).map_err(SetupError::Generator)?;
        marks = m;
        overlaps |= o;
    }
    let [ox, oy] = case.offset;
    if ox != 0.0 || oy != 0.0 {
        for i in 0..w.discs.len() {
            w.discs.x[i] += ox;
            w.discs.y[i] += oy;
        }
        for wall in &mut w.walls {
            wall.point[0] += ox;
            wall.point[1] += oy;
        }
    }
    match w.validate() {
        Ok(()) => {}
        Err(WorldError::DiscOverlap { .. } | WorldError::WallOverlap { .. }) if overlaps => {}
        Err(e) => return Err(SetupError::World(e)),
    }
    if w.discs.is_empty() {
        return Err(SetupError::NoDiscs);
    }
    Ok((w, marks))
}

/// The solver of a case: `solver` at the case's `[solver] tol`, and for NSGS the case's
/// `max_iter` (the case files' caps count NSGS sweeps; other solvers keep their own caps, e.g.
/// Clarabel's interior-point cap).
pub fn case_solver(case: &CaseInstance, solver: &SolverSpec) -> SolverSpec {
    let mut c = solver.clone().with_tol(case.scene.solver.tol);
    if let (SolverSpec::Nsgs(s), Some(m)) = (&mut c, case.scene.solver.max_iter) {
        s.max_iter = m;
    }
    c
}

fn select(
    sel: &Select,
    marks: &std::collections::BTreeMap<String, Vec<usize>>,
    n: usize,
    what: &'static str,
) -> Result<Vec<usize>, SetupError> {
    let v = match sel {
        Select::Mark(s) if s == "all" => (0..n).collect(),
        Select::Mark(s) => marks.get(s).cloned().ok_or_else(|| {
            let known: Vec<&str> = marks.keys().map(|k| k.as_str()).collect();
            SetupError::NoMark {
                what,
                name: s.clone(),
                known: known.join(", "),
            }
        })?,
        Select::Indices(v) => v.clone(),
    };
    if let Some(&bad) = v.iter().find(|&&k| k >= n) {
        return Err(SetupError::NoSuch {
            what,
            index: bad,
            n,
        });
    }
    Ok(v)
}

/// A check being sampled.
struct Probe {
    spec: CheckSpec,
    discs: Vec<usize>,
    walls: Vec<usize>,
    samples: Vec<f64>,
    /// Fixed numbers of the quantity (bound, normalisation, initial positions).
    scale: f64,
    x0: Vec<[f64; 2]>,
}

fn gravity_dir(w: &World) -> Option<[f64; 2]> {
    let g = w.gravity[0].hypot(w.gravity[1]);
    (g > 0.0).then(|| [w.gravity[0] / g, w.gravity[1] / g])
}

/// Σ over free discs of `m g + f`.
fn external_force(w: &World) -> [f64; 2] {
    let d = &w.discs;
    let mut f = [0.0; 2];
    for i in (0..d.len()).filter(|&i| !d.fixed[i]) {
        f[0] += d.mass(i) * w.gravity[0] + d.fx[i];
        f[1] += d.mass(i) * w.gravity[1] + d.fy[i];
    }
    f
}

/// Force of all contacts on disc `k` during the last step.
fn contact_force_on(w: &World, k: usize) -> [f64; 2] {
    let mut f = [0.0; 2];
    for c in &w.contacts {
        let p = c.impulse_on_j();
        if c.i as usize == k {
            f[0] -= p[0] / w.dt;
            f[1] -= p[1] / w.dt;
        }
        if c.partner == Partner::Disc(k as u32) {
            f[0] += p[0] / w.dt;
            f[1] += p[1] / w.dt;
        }
    }
    f
}

/// Upper bound of the kinetic energy that pushing the initial overlaps apart may create: the
/// energy of the homogeneous expansion about the centroid x_c that clears every overlap in one
/// step, `v_i = (x_i − x_c) s / h` with `s = max_ij δ_ij / d_ij` (δ the overlap, d the centre
/// distance): `E = Σ_i ½ m_i |x_i − x_c|² (s/h)²`. This field satisfies every linearised
/// condition of the first step (`g + h u_n = g + s d ≥ 0`, no slip, no spin), and for the
/// associated law the step solution is the M-projection of `v_free` on the feasible set, so at
/// rest and without body forces its kinetic energy is at most E; later steps project again on
/// sets containing 0 and cannot raise it. (For the exact law there is no such minimum principle;
/// the bound is then the natural yardstick, not a theorem.) Requirements, checked: no gravity or
/// loads, discs at rest, no overlap with a wall, and the expansion must not run into a wall
/// within the step.
fn push_out_bound(w: &World) -> Result<f64, SetupError> {
    let d = &w.discs;
    let free: Vec<usize> = (0..d.len()).filter(|&i| !d.fixed[i]).collect();
    if w.gravity != [0.0, 0.0]
        || free
            .iter()
            .any(|&i| d.fx[i] != 0.0 || d.fy[i] != 0.0 || d.torque[i] != 0.0)
    {
        return Err(SetupError::Needs {
            quantity: Quantity::KineticEnergyOverBound.as_str(),
            what: "no gravity and no loads",
        });
    }
    if free
        .iter()
        .any(|&i| d.vx[i] != 0.0 || d.vy[i] != 0.0 || d.omega[i] != 0.0)
    {
        return Err(SetupError::Needs {
            quantity: Quantity::KineticEnergyOverBound.as_str(),
            what: "discs at rest",
        });
    }
    let mut pairs = Vec::new();
    crate::engine::grid::CellGrid::new().candidate_pairs(&d.x, &d.y, &d.r, 0.0, &mut pairs);
    let mut s = 0.0f64;
    for (i, j) in pairs {
        let (i, j) = (i as usize, j as usize);
        let dist = (d.x[j] - d.x[i]).hypot(d.y[j] - d.y[i]);
        let ov = d.r[i] + d.r[j] - dist;
        if ov > 0.0 {
            s = s.max(ov / dist);
        }
    }
    let m: f64 = free.iter().map(|&i| d.mass(i)).sum();
    let xc = [
        free.iter().map(|&i| d.mass(i) * d.x[i]).sum::<f64>() / m,
        free.iter().map(|&i| d.mass(i) * d.y[i]).sum::<f64>() / m,
    ];
    for &i in &free {
        for (k, wall) in w.walls.iter().enumerate() {
            let gap = wall.gap(d.x[i], d.y[i], d.r[i]);
            // Approach speed × h of the expansion towards the wall.
            let approach =
                -((d.x[i] - xc[0]) * wall.normal[0] + (d.y[i] - xc[1]) * wall.normal[1]) * s;
            if gap < 0.0 || approach > gap {
                return Err(SetupError::ExpansionHitsWall { disc: i, wall: k });
            }
        }
    }
    Ok(free
        .iter()
        .map(|&i| {
            0.5 * d.mass(i)
                * ((d.x[i] - xc[0]).powi(2) + (d.y[i] - xc[1]).powi(2))
                * (s / w.dt).powi(2)
        })
        .sum())
}

impl Probe {
    fn new(spec: &CheckSpec, w: &World, marks: &Marks) -> Result<Probe, SetupError> {
        let discs = select(&spec.discs, &marks.discs, w.discs.len(), "disc")?;
        let walls = select(&spec.walls, &marks.walls, w.walls.len(), "wall")?;
        let q = spec.quantity;
        let one = |v: &Vec<usize>, what: &'static str| {
            if v.len() == 1 {
                Ok(())
            } else {
                Err(SetupError::NotOne {
                    quantity: q.as_str(),
                    what,
                    n: v.len(),
                })
            }
        };
        let needs = |what: &'static str| {
            Err(SetupError::Needs {
                quantity: q.as_str(),
                what,
            })
        };
        let mut scale = 1.0;
        match q {
            Quantity::WallForce | Quantity::SupportForce => {
                if gravity_dir(w).is_none() {
                    return needs("gravity");
                }
                if q == Quantity::SupportForce {
                    one(&discs, "disc")?;
                }
            }
            Quantity::WallForceBalance => {
                let f = external_force(w);
                scale = f[0].hypot(f[1]);
                if scale == 0.0 {
                    return needs("a non-zero external force");
                }
            }
            Quantity::Acceleration => {
                one(&discs, "disc")?;
                one(&walls, "wall")?;
            }
            Quantity::GapOverRange => {
                if discs.len() != 2 {
                    return needs("exactly two discs");
                }
                scale = w.material.cohesion_range;
                if scale <= 0.0 {
                    return needs("material.cohesion_range > 0");
                }
            }
            Quantity::KineticEnergyOverBound => {
                scale = push_out_bound(w)?;
                if scale <= 0.0 {
                    return needs("initial overlaps");
                }
            }
            Quantity::StressOverCohesion => {
                if w.box_walls.is_none() || w.material.cohesion <= 0.0 {
                    return needs("a box and material.cohesion > 0");
                }
                scale = w.material.cohesion;
            }
            _ => {}
        }
        let x0 = (0..w.discs.len())
            .map(|i| [w.discs.x[i], w.discs.y[i]])
            .collect();
        Ok(Probe {
            spec: spec.clone(),
            discs,
            walls,
            samples: Vec::new(),
            scale,
            x0,
        })
    }

    fn sample(&mut self, w: &World, rep: Option<&StepReport>) {
        let d = &w.discs;
        let v = match self.spec.quantity {
            Quantity::WallForce => {
                let g = gravity_dir(w).unwrap_or([0.0, 0.0]);
                let f = w.wall_forces();
                self.walls
                    .iter()
                    .map(|&k| f[k][0] * g[0] + f[k][1] * g[1])
                    .sum()
            }
            Quantity::SupportForce => {
                let g = gravity_dir(w).unwrap_or([0.0, 0.0]);
                let f = contact_force_on(w, self.discs[0]);
                -(f[0] * g[0] + f[1] * g[1])
            }
            Quantity::WallForceBalance => {
                let f = w.wall_forces();
                let e = external_force(w);
                let s = f.iter().fold([0.0, 0.0], |a, b| [a[0] + b[0], a[1] + b[1]]);
                (s[0] - e[0]).hypot(s[1] - e[1]) / self.scale
            }
            Quantity::MaxSpeed => self
                .discs
                .iter()
                .map(|&i| d.vx[i].hypot(d.vy[i]) + d.omega[i].abs() * d.r[i])
                .fold(0.0, f64::max),
            Quantity::MaxPenetration => rep.map_or(0.0, |r| r.max_penetration),
            Quantity::ResidualMax => rep.map_or(0.0, |r| r.residuals.exact),
            Quantity::MaxDisplacement => self
                .discs
                .iter()
                .map(|&i| (d.x[i] - self.x0[i][0]).hypot(d.y[i] - self.x0[i][1]))
                .fold(0.0, f64::max),
            Quantity::Acceleration => {
                let i = self.discs[0];
                d.vx[i] * self.spec.direction[0] + d.vy[i] * self.spec.direction[1]
            }
            Quantity::GapOverRange => {
                let (i, j) = (self.discs[0], self.discs[1]);
                ((d.x[j] - d.x[i]).hypot(d.y[j] - d.y[i]) - d.r[i] - d.r[j]) / self.scale
            }
            Quantity::KineticEnergyOverBound => w.kinetic_energy() / self.scale,
            Quantity::StressOverCohesion => {
                box_stress(w).map_or(f64::NAN, |s| 0.5 * (s.sigma_x + s.sigma_y) / self.scale)
            }
            Quantity::DeviationFromReference => 0.0,
        };
        self.samples.push(v);
    }

    /// Reduce the samples (index 0 = before the first step) to the value.
    fn value(&self, h: f64) -> f64 {
        let s = &self.samples;
        let steps = s.len().saturating_sub(1);
        if steps == 0 {
            return f64::NAN;
        }
        let q = self.spec.quantity;
        let run_long = matches!(
            q,
            Quantity::MaxDisplacement | Quantity::KineticEnergyOverBound
        );
        let win = match self.spec.window {
            Some(k) => (k as usize).min(steps),
            None if run_long => steps,
            None => 1,
        };
        let tail = &s[s.len() - win..];
        match q {
            Quantity::WallForce
            | Quantity::SupportForce
            | Quantity::WallForceBalance
            | Quantity::StressOverCohesion => tail.iter().sum::<f64>() / win as f64,
            Quantity::Acceleration => (s[s.len() - 1] - s[s.len() - 1 - win]) / (win as f64 * h),
            Quantity::GapOverRange | Quantity::DeviationFromReference => s[s.len() - 1],
            _ => tail.iter().copied().fold(f64::NEG_INFINITY, |a, b| {
                if b.is_nan() || a.is_nan() {
                    f64::NAN
                } else {
                    a.max(b)
                }
            }),
        }
    }
}

/// The analytic target of a quantity on world `w` (initial state), or why there is none.
fn analytic(
    p: &Probe,
    w: &World,
    metrics: &mut BTreeMap<String, String>,
) -> Result<f64, SetupError> {
    let d = &w.discs;
    match p.spec.quantity {
        Quantity::WallForce => {
            let g = gravity_dir(w).unwrap_or([0.0, 0.0]);
            let f = external_force(w);
            Ok(f[0] * g[0] + f[1] * g[1])
        }
        Quantity::SupportForce => {
            let g = gravity_dir(w).unwrap_or([0.0, 0.0]);
            let i = p.discs[0];
            Ok((d.mass(i) * w.gravity[0] + d.fx[i]) * g[0]
                + (d.mass(i) * w.gravity[1] + d.fy[i]) * g[1])
        }
        Quantity::Acceleration => {
            let (i, wall) = (p.discs[0], &w.walls[p.walls[0]]);
            let n = wall.normal;
            let gv = w.gravity;
            let gn = -(gv[0] * n[0] + gv[1] * n[1]);
            if gn <= 0.0 {
                return Err(SetupError::NotPressed);
            }
            let gt = [gv[0] + gn * n[0], gv[1] + gn * n[1]];
            let gtn = gt[0].hypot(gt[1]);
            let (mu, k) = (w.wall_material.mu, w.wall_material.mu_roll / d.r[i]);
            let tan = gtn / gn;
            let (regime, a) = if tan <= mu && tan <= k {
                ("rest", 0.0)
            } else if tan > k && tan <= 3.0 * mu - 2.0 * k {
                ("roll", 2.0 / 3.0 * (gtn - k * gn))
            } else {
                ("slide", gtn - mu * gn)
            };
            metrics.insert("regime".into(), regime.into());
            metrics.insert("tan_theta".into(), format!("{tan:.6}"));
            let dir = p.spec.direction;
            Ok(if gtn > 0.0 {
                a * (gt[0] * dir[0] + gt[1] * dir[1]) / gtn
            } else {
                0.0
            })
        }
        q => Err(SetupError::NoAnalytic(q.as_str())),
    }
}

/// Everything a finished run leaves behind for its checks.
struct Finished {
    world0: World,
    world: World,
    probes: Vec<Probe>,
    stats: RunStats,
    failure: Option<String>,
    marks: Marks,
}

fn contact_name(w: &World, a: usize) -> String {
    match w.contacts.get(a) {
        Some(c) => match c.partner {
            Partner::Disc(j) => format!("contact {a} (disc {} - disc {j})", c.i),
            Partner::Wall(k) => format!("contact {a} (disc {} - wall {k})", c.i),
        },
        None => format!("contact {a}"),
    }
}

fn simulate(
    case: &CaseInstance,
    solver: &SolverSpec,
    budget: Option<f64>,
    mut record: Option<&mut Recorder>,
) -> Result<Finished, SetupError> {
    let (world0, marks) = build_world(case)?;
    let mut probes = case
        .checks
        .iter()
        .map(|c| Probe::new(c, &world0, &marks))
        .collect::<Result<Vec<_>, _>>()?;
    let mut solver = case_solver(case, solver)
        .build()
        .map_err(SetupError::Solver)?;
    let mut w = world0.clone();
    let steps = case.scene.time.steps;
    let budget = match (budget, case.time_budget_s) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    let mut st = RunStats {
        steps_requested: steps,
        ..Default::default()
    };
    for p in &mut probes {
        p.sample(&w, None);
    }
    // Energy bookkeeping (module docs).
    let d0 = &world0.discs;
    let fext: Vec<[f64; 2]> = (0..d0.len())
        .map(|i| {
            if d0.fixed[i] {
                [0.0; 2]
            } else {
                [
                    d0.mass(i) * w.gravity[0] + d0.fx[i],
                    d0.mass(i) * w.gravity[1] + d0.fy[i],
                ]
            }
        })
        .collect();
    let gnorm = w.gravity[0].hypot(w.gravity[1]);
    let e_ref = world0.kinetic_energy()
        + (0..d0.len())
            .filter(|&i| !d0.fixed[i])
            .map(|i| (d0.mass(i) * gnorm + d0.fx[i].hypot(d0.fy[i])) * d0.r[i])
            .sum::<f64>();
    let e_of = |w: &World| {
        let d = &w.discs;
        w.kinetic_energy()
            - (0..d.len())
                .map(|i| fext[i][0] * (d.x[i] - d0.x[i]) + fext[i][1] * (d.y[i] - d0.y[i]))
                .sum::<f64>()
    };
    let e0 = e_of(&w);
    let mut work = 0.0;
    let mut drift = 0.0f64;
    let start = Instant::now();
    let mut failure = None;
    for k in 1..=steps {
        // The step's first problem, kept until the step says whether it converged.
        let captured = record.as_ref().and_then(|_| capture(&w));
        let res =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| w.step(solver.as_mut())));
        let rep = match res {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => {
                failure = Some(format!("step {k}: {e}"));
                break;
            }
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                failure = Some(format!("step {k}: panic in the solver or engine: {msg}"));
                break;
            }
        };
        st.steps = k;
        let it = rep.info.iterations as u64;
        st.iterations_sum += it;
        st.iterations_max = st.iterations_max.max(it);
        st.inner_sum += rep.info.inner_iterations as u64;
        st.residual_max = if rep.residuals.exact.is_nan() {
            f64::NAN
        } else {
            st.residual_max.max(rep.residuals.exact)
        };
        st.max_penetration = st.max_penetration.max(rep.max_penetration);
        let si = STATUSES
            .iter()
            .position(|&s| s == rep.info.status)
            .unwrap_or(2);
        st.status_counts[si] += 1;
        if let (Some(rec), Some(c)) = (record.as_deref_mut(), captured)
            && !rep.info.status.is_converged()
            && let Err(e) = rec.write(c)
        {
            failure = Some(format!("step {k}: cannot record its problem: {e}"));
            break;
        }
        if !rep.info.status.is_converged() && st.first_unconverged.is_none() {
            let at = rep
                .info
                .failed_contact
                .map(|a| format!(" at {}", contact_name(&w, a)))
                .unwrap_or_default();
            let detail = if rep.info.detail.is_empty() {
                String::new()
            } else {
                format!(" ({})", rep.info.detail)
            };
            st.first_unconverged = Some(format!(
                "step {k}: {}{at}, residual {:.3e}{detail}",
                rep.info.status, rep.residuals.exact
            ));
        }
        let fw = w.wall_forces();
        work += w.dt
            * w.walls
                .iter()
                .zip(&fw)
                .map(|(wl, f)| -(f[0] * wl.velocity[0] + f[1] * wl.velocity[1]))
                .sum::<f64>();
        drift = drift.max(e_of(&w) - e0 - work);
        for p in &mut probes {
            p.sample(&w, Some(&rep));
        }
        let ke = rep.kinetic_energy;
        if !ke.is_finite() || ke > 1e250 {
            failure = Some(format!(
                "step {k}: diverged (kinetic energy {ke:e}, solver status {})",
                rep.info.status
            ));
            break;
        }
        if let Some(b) = budget
            && start.elapsed().as_secs_f64() > b
            && k < steps
        {
            failure = Some(format!(
                "time budget of {b} s exhausted after step {k} of {steps}"
            ));
            break;
        }
    }
    st.time_s = start.elapsed().as_secs_f64();
    st.energy_drift = if e_ref > 0.0 { drift / e_ref } else { drift };
    Ok(Finished {
        world0,
        world: w,
        probes,
        stats: st,
        failure,
        marks,
    })
}

fn judge(spec: &CheckSpec, value: f64, target: f64, note: String) -> CheckResult {
    let tol = if spec.relative {
        spec.tol * target.abs()
    } else {
        spec.tol
    };
    let passed = value.is_finite()
        && target.is_finite()
        && match spec.op {
            Op::Eq => (value - target).abs() <= tol,
            Op::Le => value <= target + tol,
            Op::Ge => value >= target - tol,
        };
    CheckResult {
        name: spec.name.clone(),
        op: spec.op,
        value,
        target,
        tol,
        passed,
        note,
    }
}

fn fmt_metric(x: f64) -> String {
    format!("{x:.6e}")
}

/// Run `case` with `solver` (wall-time budget `budget` seconds per run, also applied to
/// each reference run) and judge its checks. Never panics on solver trouble.
pub fn run_case(case: &CaseInstance, solver: &SolverSpec, budget: Option<f64>) -> CaseResult {
    run_case_recording(case, solver, budget, None)
}

/// [`run_case`], writing the first problem of every step the solver does not converge (with
/// its warm start) through `record` (the main run only, not the reference runs), for
/// `kneader compare --problems`.
pub fn run_case_recording(
    case: &CaseInstance,
    solver: &SolverSpec,
    budget: Option<f64>,
    record: Option<&mut Recorder>,
) -> CaseResult {
    let label = case_solver(case, solver).label();
    let mut metrics = BTreeMap::new();
    let fin = match simulate(case, solver, budget, record) {
        Ok(f) => f,
        Err(e) => {
            return CaseResult {
                case: case.name.clone(),
                solver: label,
                passed: false,
                checks: Vec::new(),
                stats: RunStats::default(),
                failure: Some(format!("cannot start: {e}")),
                metrics,
            };
        }
    };
    for (k, v) in &fin.marks.info {
        metrics.insert(k.clone(), fmt_metric(*v));
    }
    let completed = fin.failure.is_none();
    // Reference runs, one per distinct override table.
    let mut refs: BTreeMap<String, Result<Finished, SetupError>> = BTreeMap::new();
    let mut checks = Vec::new();
    for p in &fin.probes {
        let spec = &p.spec;
        let mut value = p.value(fin.world.dt);
        let mut note = String::new();
        let needs_ref =
            spec.target == Target::Reference || spec.quantity == Quantity::DeviationFromReference;
        let mut reference: Option<&Finished> = None;
        if needs_ref {
            let over = spec.reference.clone().unwrap_or_default();
            let key = over.to_string();
            let entry = refs.entry(key).or_insert_with(|| {
                let r = case.reference(&over).map_err(SetupError::Reference)?;
                let f = simulate(&r, solver, budget, None)?;
                match &f.failure {
                    Some(e) => Err(SetupError::ReferenceFailed(e.clone())),
                    None => Ok(f),
                }
            });
            match entry {
                Ok(f) => {
                    let bad: u64 = f.stats.status_counts[1..].iter().sum();
                    metrics.insert(
                        "reference_unconverged_steps".into(),
                        format!("{bad} of {}", f.stats.steps),
                    );
                    reference = Some(f)
                }
                Err(e) => note = e.to_string(),
            }
        }
        if spec.quantity == Quantity::DeviationFromReference {
            value = match reference {
                Some(r) if r.world.discs.len() == fin.world.discs.len() => {
                    let (a, b) = (&fin.world.discs, &r.world.discs);
                    let (a0, b0) = (
                        [fin.world0.discs.x[0], fin.world0.discs.y[0]],
                        [r.world0.discs.x[0], r.world0.discs.y[0]],
                    );
                    (0..a.len())
                        .map(|i| {
                            ((a.x[i] - a0[0]) - (b.x[i] - b0[0]))
                                .hypot((a.y[i] - a0[1]) - (b.y[i] - b0[1]))
                        })
                        .fold(0.0, f64::max)
                }
                Some(_) => {
                    note = "reference has a different number of discs".into();
                    f64::NAN
                }
                None => f64::NAN,
            };
        }
        let target = match &spec.target {
            Target::Value(x) => *x,
            Target::Analytic => match analytic(p, &fin.world0, &mut metrics) {
                Ok(t) => t,
                Err(e) => {
                    note = e.to_string();
                    f64::NAN
                }
            },
            Target::Reference => match reference {
                Some(r) => r
                    .probes
                    .iter()
                    .find(|q| q.spec == *spec)
                    .map_or(f64::NAN, |q| q.value(r.world.dt)),
                None => f64::NAN,
            },
        };
        if !completed && note.is_empty() {
            note = "run did not complete".into();
        }
        if spec.quantity == Quantity::StressOverCohesion {
            metrics.insert("stress_over_cohesion".into(), fmt_metric(value));
        }
        checks.push(judge(spec, value, target, note));
    }
    let passed = completed && checks.iter().all(|c| c.passed);
    CaseResult {
        case: case.name.clone(),
        solver: label,
        passed,
        checks,
        stats: fin.stats,
        failure: fin.failure,
        metrics,
    }
}
