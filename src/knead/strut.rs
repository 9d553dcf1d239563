//! Detecting strut steps with a rule that does not depend on the time step
//! (`notes/decisions/0003-strut-steps.md`, "An h-independent rule").
//!
//! A strut step is a step whose answer is set by the walls' membrane compliance rather than by
//! the rigid discs: a wall contact indented by more than `STRUT_INDENT · d`, i.e. carrying more
//! than `F_s = STRUT_INDENT · k_w d` ([`crate::knead::physics::KneadPhysics::strut_force`]).
//!
//! The first rule compared the force of a **single step** with `F_s`. That counts impulsive
//! events too: a rigid-body collapse or impact transfers a momentum `J` within a step or a few,
//! so its force is `≈ J/h` and crosses any fixed threshold once h is small enough (measured:
//! dt ÷ 10 gave 15× more "strut steps" per step, nearly all isolated steps of 10–25 F_c;
//! `notes/decisions/0003`). A strut is the opposite: a force that persists while the walls keep
//! moving. So the rule is applied to the force **averaged over a fixed physical time**
//! `τ_s = STRUT_WINDOW` (the trailing window of `round(τ_s/h)` steps, at least one):
//!
//! `strut step n  ⇔  (1/m) Σ_{k=n−m+1..n} F_k > F_s`, `m = round(τ_s / h)` (at least 1),
//!
//! with `F_k` the largest wall-contact force of step k and `F_k = 0` before the run's first
//! step: the mean is the wall impulse of the last τ_s over τ_s. An impulse J then counts only if
//! `J > F_s τ_s`, at every h; a force sustained over τ_s counts at every h (within the first τ_s
//! of a run only once its impulse since the start exceeds `F_s τ_s`).

use crate::engine::world::World;
use ccp_solvers::N;
use std::collections::VecDeque;

/// Duration of the window the strut rule averages the wall force over (units 1/|ε̇|): ten steps
/// of the default time step 4e-4, 1/160 of the kneading period at ν = 0.63.
pub const STRUT_WINDOW: f64 = 4e-3;

/// Steps in the strut window at time step `h` (at least one).
pub fn window_steps(h: f64) -> usize {
    let m = (STRUT_WINDOW / h).round();
    if m.is_finite() && m >= 1.0 {
        m as usize
    } else {
        1
    }
}

/// Largest normal force of a disc–wall contact in the state after a step (force).
pub fn max_wall_force(w: &World) -> f64 {
    w.contacts
        .iter()
        .filter(|c| c.is_wall())
        .map(|c| c.physical_impulse()[N] / w.dt)
        .fold(0.0, f64::max)
}

/// The trailing window of per-step wall forces and the strut test on its mean.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct StrutWindow {
    threshold: f64,
    len: usize,
    forces: VecDeque<f64>,
}

impl StrutWindow {
    /// A window of `len` steps (at least one) flagging a mean force above `threshold`.
    pub fn new(threshold: f64, len: usize) -> Self {
        let len = len.max(1);
        StrutWindow {
            threshold,
            len,
            forces: VecDeque::with_capacity(len),
        }
    }

    /// Add one step's largest wall force; true when the window's mean is above the threshold.
    pub fn push(&mut self, force: f64) -> bool {
        if self.forces.len() == self.len {
            self.forces.pop_front();
        }
        self.forces.push_back(force);
        // Summed afresh (at most a few hundred terms, nothing next to a solve) rather than
        // kept as a running sum, whose rounding would depend on the whole history.
        let sum: f64 = self.forces.iter().sum();
        sum / self.len as f64 > self.threshold
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_isolated_spike_is_not_a_strut_and_a_sustained_force_is() {
        let mut w = StrutWindow::new(10.0, 10);
        let spike: Vec<bool> = [3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 60.0, 3.0]
            .iter()
            .map(|&f| w.push(f))
            .collect();
        // Mean with the spike: (9 * 3 + 60) / 10 = 8.7 < 10.
        assert!(spike.iter().all(|&s| !s), "{spike:?}");
        let mut w = StrutWindow::new(10.0, 10);
        let sustained: Vec<bool> = (0..20).map(|_| w.push(12.0)).collect();
        // Before the start the force counts as 0: 12 * 9/10 > 10 from the ninth step on.
        assert!(sustained[..8].iter().all(|&s| !s), "{sustained:?}");
        assert!(sustained[8..].iter().all(|&s| s), "{sustained:?}");
        // A spike of impulse above F_s * window counts: (9 * 3 + 80) / 10 = 10.7.
        let mut w = StrutWindow::new(10.0, 10);
        let big: Vec<bool> = [3.0; 9].iter().chain(&[80.0]).map(|&f| w.push(f)).collect();
        assert!(big[9] && !big[8]);
    }

    #[test]
    fn the_window_is_a_fixed_duration() {
        assert_eq!(window_steps(4e-4), 10);
        assert_eq!(window_steps(4e-5), 100);
        assert_eq!(window_steps(1.0), 1);
        assert_eq!(window_steps(f64::NAN), 1);
        // One step of window: the single-step rule.
        let mut w = StrutWindow::new(10.0, 0);
        assert!(!w.push(9.0));
        assert!(w.push(11.0));
        assert!(!w.push(9.0));
    }
}
