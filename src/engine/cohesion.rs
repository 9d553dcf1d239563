//! The cohesion law at finite time steps: how much of the attraction F_c acts in a step.
//!
//! The paper's law: within the range `g ≤ d` an attraction F_c acts, so a closed contact opens
//! only under a pull above F_c (the **force barrier**) and separating past d costs F_c·d (the
//! **energy barrier**). In the CCP the attraction is the shift `c_α` of the normal impulse
//! (`r̃_n = r_n + c_α`, `notes/formulation.md` §3): a closed contact carries any tension up to
//! c_α, an open one in range is pulled with exactly c_α. Which c_α a step uses is the
//! discretisation of the law, chosen by [`CohesionRule`]:
//!
//! - [`CohesionRule::StartOfStep`] (the first version): `c = F_c h` in every step that starts
//!   with `g ≤ d`. A contact that opens pays F_c times the distance it moves in those steps, so
//!   the energy barrier is ≈ `F_c max(d, v h)`: 2 F_c d at `v h/d ≥ 10`, where a pair with twice
//!   the barrier's energy never separates.
//! - [`CohesionRule::Energy`] (the default): the cohesive work of the step equals F_c times the
//!   distance the contact moves inside the range in that step, exactly, for the θ = 1 scheme.
//!
//! ## The energy-consistent rule
//! Moreau–Jean (θ = 1) moves positions with the end-of-step velocity, so over one step the gap
//! advances by `h u⁺` (u the physical relative normal velocity, `g⁺ = g + h u⁺`), while the
//! kinetic energy changes by the impulses times the **mid-step** velocity: for any impulses P,
//! `ΔKE = Σ P·(v⁻ + v⁺)/2`, so the cohesive impulse c does the work `−c ū`, `ū = (u⁻ + u⁺)/2`.
//! A constant `c = F_c h` therefore pays `F_c h ū`, not `F_c h u⁺`, and over a partial step in
//! range it pays for the whole step. The rule sets, for a contact that starts in range
//! (`g ≤ d`) and ends the step open and separating (`u⁺ > 0`, `ū > 0`),
//!
//! ```text
//!   c = min( F_c h,  F_c Δ / ū ),     Δ = min(g⁺, d) − g = min(h u⁺, d − g),
//! ```
//!
//! so that `c ū = F_c Δ`: the work equals F_c times the distance moved in range, whatever h.
//! Summed over the steps of a separation this is F_c (d − g_0) exactly. Every other contact in
//! range (closed at the end, approaching, or accelerating apart so that `F_c Δ/ū ≥ F_c h`) keeps
//! `c = F_c h`. In particular a closed contact always resists tension up to F_c: the force
//! barrier is F_c at every h (a pull of 0.9 F_c holds, 1.1 F_c breaks). The cap `c ≤ F_c h` is
//! also what keeps the step solvable: the attraction never exceeds the force barrier.
//!
//! **Fixed point and branch.** The law depends on the solution (u⁺), so it is solved as a fixed
//! point around the CCP: solve with `c = F_c h`, update the shifts, re-solve, repeat. Each
//! contact's new shift comes from its scalar equation `c = T(u(c))` with the local model
//! `u(c) = u_k − w (c − c_k)` (u_k, c_k of the last solve): `w` is the contact's own compliance
//! `W_nn` at the first update and the secant `−Δu/Δc` of its last two solves (clamped to
//! `[0, W_nn]`) afterwards, which captures how the rest of the packing responds. The equation can
//! have several roots; the one taken is
//! - the **exit root** if there is one and the pair can leave in continuous time under the full
//!   attraction (its pull exceeds F_c, or it is separating and its kinetic energy pays the net
//!   work over the rest of the range): a shift with which the contact leaves the range within
//!   the step paying exactly F_c (d − g). For an isolated pair (`w = 1/m`, no other force) it
//!   exists iff `½ m u⁻² ≥ F_c (d − g)` and gives the exact exit velocity
//!   `u⁺ = √(u⁻² − 2 F_c (d − g)/m)`, at any h;
//! - otherwise the largest root in `[0, F_c h]` (continuation from the full shift): a pair that
//!   cannot leave decelerates paying F_c per unit distance, and turns back (full shift) as soon
//!   as the full attraction stops it within the step, `u⁻ < F_c h/m`.
//!
//! For an isolated pair one update gives the exact answer.
//!
//! In a packing three things keep the choice a property of the step rather than of the solver
//! or the iteration's path (`notes/decisions/0002-cohesion-barrier.md`, "The fixed point in a
//! packing"):
//! - **open or closed** is read alike from every solver's solution (`is_open`): an
//!   interior-point solution carries a tiny positive impulse on an open contact where NSGS has
//!   exactly zero, so the impulse is compared with the contact's velocity (`r̃_n W_nn < u_n`);
//! - a pair escaping by inertia has its **root bracketed** by actual solves: `f(c) = c − T(u(c))`
//!   is ≤ 0 at c = 0 and > 0 just below the shift at which the contact closes (it then moves no
//!   distance, so the rule asks for no attraction), so a closed solve is an upper end of the
//!   bracket; the local model's root is taken inside the bracket, regula falsi or bisection
//!   otherwise;
//! - such a pair's exit is **refuted** only if it stays closed with almost no attraction
//!   (`c ≤ 1e-3 F_c h`: the packing holds it); it then keeps the full shift.
//!
//! **Stopping.** The fixed point stops when no contact's local model asks for a relative change
//! of its shift above `tol` (`|c_new − c| ≤ tol · max(c_new, c)`: the error of the cohesive work
//! is then at most `tol` of it), or after `max_iter` updates; then the step is taken with the
//! last solution and reported ([`CohesionReport`]). Every re-solve is a full solve
//! (warm-started for solvers that can) and is counted in the step's iterations.
//!
//! [`CohesionRule::TimeInRange`] is the geometric alternative kept for comparison: the full
//! attraction for the fraction of the step the discrete path spends in range,
//! `c = F_c h min(1, (d − g)/(h u⁺))` for `u⁺ > 0`. It gives the right impulse for a contact
//! opening at a constant speed, but not the right energy when the velocity changes within the
//! step (measured in `notes/decisions/0002-cohesion-barrier.md`).

use crate::engine::contacts::Contact;
use ccp_solvers::{Ccp, DOF, N, Operator, SolveError, SolveInfo, Solver};
use std::fmt;
use std::str::FromStr;

/// Which discretisation of the cohesion barrier a step uses (module docs).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum CohesionRule {
    /// `c = F_c h` in every step that starts with `g ≤ d` (energy barrier ≈ F_c max(d, v h)).
    StartOfStep,
    /// Full attraction for the fraction of the step spent in range (geometric, fixed point).
    TimeInRange,
    /// Cohesive work = F_c × distance moved in range, exactly (fixed point; the default).
    #[default]
    Energy,
}

impl CohesionRule {
    /// All rules, in a stable order.
    pub const ALL: [CohesionRule; 3] = [
        CohesionRule::StartOfStep,
        CohesionRule::TimeInRange,
        CohesionRule::Energy,
    ];

    /// Stable name (CLI, scene files, CSV).
    pub fn as_str(self) -> &'static str {
        match self {
            CohesionRule::StartOfStep => "start-of-step",
            CohesionRule::TimeInRange => "time-in-range",
            CohesionRule::Energy => "energy",
        }
    }
}

impl fmt::Display for CohesionRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for CohesionRule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        CohesionRule::ALL
            .into_iter()
            .find(|r| r.as_str() == s)
            .ok_or_else(|| {
                format!("unknown cohesion rule '{s}' (choose one of: start-of-step, time-in-range, energy)")
            })
    }
}

/// Settings of the cohesion law ([`CohesionRule`] and its fixed point).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CohesionSettings {
    /// The rule.
    pub rule: CohesionRule,
    /// Fixed-point tolerance on the relative change of a shift (dimensionless).
    pub tol: f64,
    /// Largest number of shift updates (each one a re-solve) per step.
    pub max_iter: usize,
}

/// Default fixed-point tolerance (relative to F_c h).
pub const DEFAULT_TOL: f64 = 1e-2;
/// Default cap on shift updates per step.
pub const DEFAULT_MAX_ITER: usize = 20;

impl Default for CohesionSettings {
    fn default() -> Self {
        CohesionSettings {
            rule: CohesionRule::default(),
            tol: DEFAULT_TOL,
            max_iter: DEFAULT_MAX_ITER,
        }
    }
}

impl CohesionSettings {
    /// The first invalid field, as a message naming it.
    pub fn invalid(&self) -> Option<String> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Some(format!(
                "cohesion fixed-point tolerance {} must be finite and > 0",
                self.tol
            ));
        }
        None
    }
}

/// What the fixed point of one step did (the default: nothing to do, converged).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohesionReport {
    /// Shift updates (= extra solves) done.
    pub updates: usize,
    /// Cohesive contacts whose shift is below F_c h at the end (opening in range).
    pub reduced: usize,
    /// Largest relative change `|c_new − c| / max(c_new, c)` the local models still asked for at
    /// the returned solution.
    pub residual: f64,
    /// Whether the residual met the tolerance (true when there was nothing to do).
    pub converged: bool,
}

impl Default for CohesionReport {
    fn default() -> Self {
        CohesionReport {
            updates: 0,
            reduced: 0,
            residual: 0.0,
            converged: true,
        }
    }
}

/// One cohesive contact's data for the fixed point.
#[derive(Clone, Copy, Debug)]
struct Row {
    /// Contact index in the CCP.
    a: usize,
    /// Full shift F_c h.
    full: f64,
    /// Gap at the start of the step.
    g: f64,
    /// Range d.
    d: f64,
    /// Physical relative normal velocity at the start of the step.
    u0: f64,
    /// Own compliance W_nn.
    wnn: f64,
    /// Slope of the local model.
    w: f64,
    /// Shift and end velocity of the previous solve (for the secant), if updated.
    prev: Option<(f64, f64)>,
    /// How the rule applies to the contact in this step (see [`Mode`]).
    mode: Mode,
    /// Bracket of the root of `f(c) = c − T(u(c))` from actual solves: `(c, f, newest)` with
    /// `f ≤ 0` (lo) and `f > 0` (hi).
    lo: Option<(f64, f64, bool)>,
    /// See `lo`.
    hi: Option<(f64, f64, bool)>,
}

/// How the rule applies to a cohesive contact within one step's fixed point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// Full shift: the contact has not opened under the full attraction (force barrier).
    Held,
    /// The contact opened (open and separating at the end of a solve with the full shift, so
    /// its pull exceeds F_c): the rule applies while it is open, the full shift while it is
    /// closed.
    Opening,
    /// The pair escapes the range by its own inertia ([`Row::escapes_by_inertia`]): the rule
    /// applies whatever the solve with the full shift says.
    Inertial,
}

impl Row {
    /// Does the pair escape the range by its own inertia, as in continuous time under the full
    /// attraction alone: separating with `½ u0²/W_nn ≥ F_c (d − g)`? (Within the step the rest
    /// of the packing acts for a time `h`, the attraction only for the far shorter time in
    /// range, so the pair's own inertia `1/W_nn` is what it has.)
    fn escapes_by_inertia(&self, h: f64) -> bool {
        let room = (self.d - self.g).max(0.0);
        self.u0 > 0.0 && 0.5 * self.u0 * self.u0 >= self.wnn * self.full / h * room
    }
}

/// The target shift `T(u)` of the rule for end-of-step physical normal velocity `u`.
fn target(rule: CohesionRule, row: &Row, h: f64, u: f64) -> f64 {
    let full = row.full;
    if !(u > 0.0) {
        return full;
    }
    let room = (row.d - row.g).max(0.0);
    match rule {
        CohesionRule::StartOfStep => full,
        CohesionRule::TimeInRange => full * (room / (h * u)).min(1.0),
        CohesionRule::Energy => {
            let um = 0.5 * (row.u0 + u);
            if !(um > 0.0) {
                return full;
            }
            let delta = (h * u).min(room);
            (full * delta / (h * um)).min(full)
        }
    }
}

/// The exit root of the local model: the shift with which the contact leaves the range within
/// the step (`h u ≥ d − g`) and the rule holds, if there is one. On the exit piece the rule reads
/// `c · L(c) = K` with `L` linear in c (energy: `L = ū`, `K = F_c (d − g)`; time in range:
/// `L = h u`, `K = F_c h (d − g)`); of its two roots the one with the smaller shift (the larger
/// end velocity) is the continuation of the exact motion, `c = 2K / (α + √(α² − 4βK))` for
/// `L = α − β c` (stable for β → 0).
fn exit_root(rule: CohesionRule, row: &Row, h: f64, a0: f64) -> Option<f64> {
    let room = (row.d - row.g).max(0.0);
    let (alpha, beta, k) = match rule {
        CohesionRule::StartOfStep => return None,
        CohesionRule::Energy => (0.5 * (row.u0 + a0), 0.5 * row.w, row.full / h * room),
        CohesionRule::TimeInRange => (h * a0, h * row.w, row.full * room),
    };
    if !(alpha > 0.0) {
        return None;
    }
    let disc = alpha * alpha - 4.0 * beta * k;
    if !(disc >= 0.0) {
        return None;
    }
    let c = 2.0 * k / (alpha + disc.sqrt());
    let u = a0 - row.w * c;
    let valid = c >= 0.0
        && c <= row.full
        && u > 0.0
        && h * u >= room
        && (rule != CohesionRule::Energy || row.u0 + u > 0.0);
    valid.then_some(c)
}

/// The shift the local model `u(c) = a0 − w c` selects (`a0`: the contact's end velocity with
/// no normal impulse of its own, open and without attraction): the exit root if the contact
/// leaves the range with it ([`exit_root`]), otherwise the largest root of `c = T(u(c))` in
/// `[0, full]` (continuation from the full shift; `full` itself when it satisfies the rule).
fn local_root(rule: CohesionRule, row: &Row, h: f64, a0: f64) -> f64 {
    if let Some(c) = exit_root(rule, row, h, a0) {
        return c;
    }
    let f = |c: f64| c - target(rule, row, h, a0 - row.w * c);
    let full = row.full;
    if !(f(full) > 0.0) {
        return full;
    }
    // f(full) > 0 ≥ f(0) = −T(0): bracket the root nearest to `full` by scanning down, then
    // bisect.
    let (mut lo, mut hi) = (0.0, full);
    for k in 1..=16 {
        let c = full * (1.0 - k as f64 / 16.0);
        if !(f(c) > 0.0) {
            lo = c;
            break;
        }
        hi = c;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// An inertial pair closed at a shift below this fraction of the full shift is held by the
/// packing (its exit refuted; [`settle`]).
const EXIT_FLOOR: f64 = 1e-3;

/// Is a contact open at a solution: its shifted normal impulse `rt` exactly zero, or smaller
/// than its complementary normal velocity `un` (`u_n`, gap term included) in the same units
/// (`rt · W_nn`)? A solver-independent test: an interior-point solution is strictly inside the
/// cone, so an open contact carries a tiny positive `rt` there where NSGS has exactly zero, and
/// a closed one a tiny positive `un`. Testing `rt > 0` alone took every contact of an
/// interior-point solve for closed, and the cohesion rule then followed a different branch
/// from NSGS's on the same step. The observables count force-carrying contacts by the same
/// test ([`crate::engine::observables::holding`]).
pub fn is_open(rt: f64, wnn: f64, un: f64) -> bool {
    !(rt > 0.0) || rt * wnn < un
}

/// The next shift of a contact whose root is bracketed by `[lo_c, hi_c]` (`f` at the current
/// shift `c_k`): `c_k` if it is the root, the local model's root `model` if it lies inside the
/// bracket, else regula falsi between two ends with finite `f` (the row's `lo`, `hi`), else the
/// midpoint.
fn next_in_bracket(row: &Row, f: f64, c_k: f64, model: f64, lo_c: f64, hi_c: f64) -> f64 {
    if f == 0.0 {
        c_k
    } else if model > lo_c && model < hi_c {
        model
    } else if let (Some(lo), Some(hi)) = (row.lo, row.hi)
        && lo.0 < hi.0
        && hi.1.is_finite()
    {
        lo.0 - lo.1 * (hi.0 - lo.0) / (hi.1 - lo.1)
    } else {
        0.5 * (lo_c + hi_c)
    }
}

/// Physical normal velocities `u_n − b_n` at the end of the step for every contact, from the
/// shifted impulses `r` (Jacobian form).
fn end_velocities(ccp: &Ccp, r: &[[f64; 3]], out: &mut Vec<f64>) {
    let Operator::Jacobian(op) = &ccp.op else {
        panic!("the cohesion fixed point needs the Jacobian form")
    };
    let v = ccp.body_velocities(r).expect("jacobian form");
    out.clear();
    for a in 0..ccp.len() {
        let [bi, bj] = op.bodies[a];
        let (bi, bj) = (bi as usize, bj as usize);
        let mut s = 0.0;
        for k in 0..DOF {
            s += op.jac[a][N][k] * v[bi * DOF + k] + op.jac[a][N][DOF + k] * v[bj * DOF + k];
        }
        out.push(s);
    }
}

/// Change contact `a`'s shift to `c` in the CCP (free velocity and law) and in `contact`.
fn set_shift(ccp: &mut Ccp, contact: &mut Contact, a: usize, c: f64) {
    let Operator::Jacobian(op) = &mut ccp.op else {
        unreachable!()
    };
    let dc = c - ccp.laws[a].cohesion;
    if dc == 0.0 {
        return;
    }
    let [bi, bj] = op.bodies[a];
    let (bi, bj) = (bi as usize, bj as usize);
    for k in 0..DOF {
        op.v_free[bi * DOF + k] -= op.inv_mass[bi * DOF + k] * op.jac[a][N][k] * dc;
        op.v_free[bj * DOF + k] -= op.inv_mass[bj * DOF + k] * op.jac[a][N][DOF + k] * dc;
    }
    ccp.laws[a].cohesion = c;
    // A yielding wall's cap bounds the physical impulse: it moves with the shift.
    if ccp.laws[a].is_capped() {
        ccp.laws[a].cap += dc;
    }
    contact.law.cohesion = c;
}

/// Inputs of the fixed point that the step knows.
pub(crate) struct StepData<'a> {
    /// The rule and its fixed-point settings.
    pub settings: CohesionSettings,
    /// Time step.
    pub h: f64,
    /// Cohesive range of each contact (d of its material).
    pub range: &'a dyn Fn(&Contact) -> f64,
    /// Velocities per dof at the start of the step (discs; walls: their velocity in the step).
    pub v_start: &'a [f64],
}

/// Run the fixed point of the cohesion rule after the first solve (`info`, solution in `r`).
/// The CCP's shifts and the contacts' laws are updated in place; the returned info sums the
/// iterations of every solve.
pub(crate) fn settle(
    data: &StepData<'_>,
    ccp: &mut Ccp,
    contacts: &mut [Contact],
    r: &mut [[f64; 3]],
    solver: &mut dyn Solver,
    info: SolveInfo,
) -> Result<(SolveInfo, CohesionReport), SolveError> {
    let rule = data.settings.rule;
    let h = data.h;
    let mut total = info;
    if rule == CohesionRule::StartOfStep {
        return Ok((total, CohesionReport::default()));
    }
    let mut rows: Vec<Row> = Vec::new();
    {
        let Operator::Jacobian(op) = &ccp.op else {
            panic!("the cohesion fixed point needs the Jacobian form")
        };
        for (a, c) in contacts.iter().enumerate() {
            let full = ccp.laws[a].cohesion;
            if !(full > 0.0) {
                continue;
            }
            let [bi, bj] = op.bodies[a];
            let (bi, bj) = (bi as usize, bj as usize);
            let mut u0 = 0.0;
            for k in 0..DOF {
                u0 += op.jac[a][N][k] * data.v_start[bi * DOF + k]
                    + op.jac[a][N][DOF + k] * data.v_start[bj * DOF + k];
            }
            let wnn = ccp.diagonal_block(a)[N][N];
            rows.push(Row {
                a,
                full,
                g: c.gap,
                d: (data.range)(c),
                u0,
                wnn,
                w: wnn,
                prev: None,
                mode: Mode::Held,
                lo: None,
                hi: None,
            });
            let row = rows.last_mut().expect("pushed");
            if row.escapes_by_inertia(data.h) {
                row.mode = Mode::Inertial;
            }
        }
    }
    let mut report = CohesionReport::default();
    if rows.is_empty() {
        return Ok((total, report));
    }
    report.converged = false;
    let tol = data.settings.tol;
    let mut u = Vec::new();
    let gap_rate: Vec<f64> = match &ccp.op {
        Operator::Jacobian(op) => op.b.iter().map(|b| b[N]).collect(),
        Operator::Delassus(_) => unreachable!("checked above"),
    };
    loop {
        end_velocities(ccp, r, &mut u);
        // Secant slopes from the last two solves, then the shift each contact's local model
        // selects; the residual is the largest relative change it asks for.
        let mut res = 0.0f64;
        let mut next = Vec::with_capacity(rows.len());
        for row in rows.iter_mut() {
            let (c_k, u_k) = (ccp.laws[row.a].cohesion, u[row.a]);
            // The contact's own physical normal impulse r_n = r̃_n − c acts through W_nn; a
            // closed contact (r̃_n > 0) is modelled as opened (r̃_n = 0).
            let rt = r[row.a][N];
            let open = is_open(rt, row.wnn, u_k + gap_rate[row.a]);
            if !open {
                row.prev = None;
            }
            // Secant slope of the last two solves; only from a shift change well above the
            // solver's noise (a tiny Δc over noisy velocities gives any slope), else the last
            // slope is kept.
            if let Some((c_p, u_p)) = row.prev
                && (c_k - c_p).abs() > 0.1 * tol * c_k.max(c_p)
            {
                let slope = -(u_k - u_p) / (c_k - c_p);
                if slope.is_finite() && slope >= 0.0 {
                    row.w = slope.min(row.wnn);
                }
            }
            if !open {
                row.w = row.wnn;
            }
            if row.mode == Mode::Held && open && u_k > 0.0 {
                row.mode = Mode::Opening;
            }
            // The exit branch is the rule's choice for a pair that escapes by inertia, and the
            // bracket below looks for its root whatever the neighbours do meanwhile. Only a
            // contact that stays closed with (almost) no attraction at all is held by the packing
            // itself: its exit is refuted, and it keeps the full shift (a closed contact's rule
            // value; closed at that shift, it is closed at every larger one) for the rest of the
            // step. Refuting at the first closed solve at an exit root (tried first) made the
            // choice depend on the iteration's path: on the first kneading step the converged
            // solves refuted a wall contact while its neighbours' shifts were still moving, the
            // loose ones did not, and both ended at self-consistent but different answers.
            if row.mode == Mode::Inertial && !open && c_k <= EXIT_FLOOR * row.full {
                row.mode = Mode::Held;
                row.lo = None;
                row.hi = None;
            }
            let a0 = u_k - row.w * (rt - c_k);
            let c_new = match row.mode {
                Mode::Held => row.full,
                // A pair escaping by inertia: the root of f(c) = c − T(u(c)) on the open branch.
                // f(0) = −T ≤ 0, and f > 0 just below the shift at which the contact closes
                // (T → 0 there: it moves no distance), so a closed solve is an upper end of the
                // bracket like an open one with f > 0 (the rule's value jumps to the full shift
                // on closing, which is not the root sought). The model's root is taken inside
                // the bracket, else regula falsi between two open ends, else the midpoint.
                // Counting a closed solve as a lower end (f = c − full < 0) made a contact held
                // closed by its neighbours at one shift and leaving fast at a smaller one
                // alternate between the two until `max_iter`.
                Mode::Inertial => {
                    let f = if open {
                        c_k - target(rule, row, h, u_k)
                    } else {
                        f64::INFINITY
                    };
                    if f > 0.0 {
                        if row.hi.is_none_or(|x| c_k <= x.0) {
                            row.hi = Some((c_k, f, true));
                        }
                    } else if row.lo.is_none_or(|x| c_k >= x.0) {
                        row.lo = Some((c_k, f, true));
                    }
                    let hi_c = row.hi.map_or(row.full, |x| x.0);
                    let lo_c = row.lo.map_or(0.0, |l| l.0).min(hi_c);
                    next_in_bracket(row, f, c_k, local_root(rule, row, h, a0), lo_c, hi_c)
                }
                Mode::Opening => {
                    // The rule's value at the actual solution (full while closed) brackets the
                    // root of f(c) = c − T(u(c)); the local model's root is taken inside the
                    // bracket, regula falsi (Illinois) on the bracket otherwise.
                    let t = if open {
                        target(rule, row, h, u_k)
                    } else {
                        row.full
                    };
                    let f = c_k - t;
                    if f > 0.0 {
                        if matches!(row.hi, Some((_, _, true))) {
                            // Same side twice: halve the other end's weight (Illinois).
                            if let Some(lo) = row.lo.as_mut() {
                                lo.1 *= 0.5;
                            }
                        }
                        row.hi = Some((c_k, f, true));
                        if let Some(lo) = row.lo.as_mut() {
                            lo.2 = false;
                        }
                    } else {
                        if matches!(row.lo, Some((_, _, true)))
                            && let Some(hi) = row.hi.as_mut()
                        {
                            hi.1 *= 0.5;
                        }
                        row.lo = Some((c_k, f, true));
                        if let Some(hi) = row.hi.as_mut() {
                            hi.2 = false;
                        }
                    }
                    let (lo_c, hi_c) = (
                        row.lo.map_or(0.0, |l| l.0),
                        row.hi.map_or(row.full, |x| x.0),
                    );
                    // A lower end above the upper one comes from a closed solve (the jump of
                    // the rule's value on closing), not from the open branch: dropped.
                    let lo_c = if lo_c < hi_c { lo_c } else { 0.0 };
                    next_in_bracket(row, f, c_k, local_root(rule, row, h, a0), lo_c, hi_c)
                }
            };
            let scale = c_new.max(c_k).max(1e-9 * row.full);
            res = res.max((c_new - c_k).abs() / scale);
            next.push((c_k, u_k, c_new));
        }
        report.residual = res;
        if res <= tol {
            report.converged = true;
            break;
        }
        if report.updates >= data.settings.max_iter {
            break;
        }
        for (row, &(c_k, u_k, c_new)) in rows.iter_mut().zip(&next) {
            if is_open(r[row.a][N], row.wnn, u_k + gap_rate[row.a]) {
                row.prev = Some((c_k, u_k));
            }
            set_shift(ccp, &mut contacts[row.a], row.a, c_new);
        }
        let info = solver.solve(ccp, r)?;
        report.updates += 1;
        total.iterations += info.iterations;
        total.inner_iterations += info.inner_iterations;
        total.time_s += info.time_s;
        total.status = info.status;
        total.solver_residual = info.solver_residual;
        total.failed_contact = info.failed_contact;
        total.detail = info.detail;
    }
    report.reduced = rows
        .iter()
        .filter(|row| ccp.laws[row.a].cohesion < row.full)
        .count();
    if report.updates > 0 {
        total.detail = format!(
            "{}; cohesion: {} updates, residual {:.2e}{}",
            total.detail,
            report.updates,
            report.residual,
            if report.converged {
                ""
            } else {
                " (not converged)"
            }
        );
    }
    Ok((total, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(u0: f64, g: f64, d: f64, full: f64, w: f64) -> Row {
        Row {
            a: 0,
            full,
            g,
            d,
            u0,
            wnn: w,
            w,
            prev: None,
            mode: Mode::Inertial,
            lo: None,
            hi: None,
        }
    }

    #[test]
    fn open_and_closed_are_told_apart_alike_for_nsgs_and_interior_point_solutions() {
        let wnn = 2.0;
        // NSGS: exact zero impulse on an open contact, exact zero velocity on a closed one.
        assert!(is_open(0.0, wnn, 1e-3));
        assert!(!is_open(0.5, wnn, 0.0));
        // An interior point: both strictly positive, one tiny (complementarity ~1e-12).
        assert!(is_open(1e-9, wnn, 1e-3));
        assert!(!is_open(0.5, wnn, 2e-12));
    }

    #[test]
    fn energy_rule_pays_f_c_times_the_distance_in_range() {
        // A pair separating at u0 = 1 crossing the whole range in one step: the shift makes the
        // work c·ū equal to F_c (d − g).
        let (h, fc, d, m) = (1.0, 1.0, 0.1, 1.0);
        let r = row(1.0, 0.0, d, fc * h, 1.0 / m);
        // With c = 0 the pair would move at u = 1.
        let c = local_root(CohesionRule::Energy, &r, h, 1.0);
        let u = 1.0 - c / m;
        let work = c * 0.5 * (1.0 + u);
        assert!((work - fc * d).abs() < 1e-12 * fc * d, "work {work}");
        assert!(h * u > d, "it leaves the range");
    }

    #[test]
    fn a_closing_or_accelerating_contact_keeps_the_full_shift() {
        let r = row(0.0, 0.0, 0.1, 2.0, 1.0);
        // Closing at the end of the step.
        assert_eq!(target(CohesionRule::Energy, &r, 1.0, -0.5), 2.0);
        // Accelerating apart from rest within range: ū = u/2 < u, F_c Δ/ū = 2 F_c h > F_c h.
        assert_eq!(target(CohesionRule::Energy, &r, 1.0, 0.05), 2.0);
        // The time-in-range rule on a contact leaving the range: fraction (d − g)/(h u).
        let t = target(CohesionRule::TimeInRange, &r, 1.0, 0.4);
        assert!((t - 2.0 * 0.1 / 0.4).abs() < 1e-15);
    }

    #[test]
    fn rule_names_round_trip() {
        for r in CohesionRule::ALL {
            assert_eq!(r.as_str().parse::<CohesionRule>().unwrap(), r);
        }
        assert!("sticky".parse::<CohesionRule>().is_err());
    }
}
