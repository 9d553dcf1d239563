//! Rigid discs, stored as a structure of arrays (SoA).
//!
//! A disc of radius `R` has unit areal density (2D), so its mass is `m = π R²` and its moment of
//! inertia about the centre is `I = ½ m R²` (units: length = particle radius r, mass = ρ r³).
//! Each disc may carry a constant external load (force `fx, fy`, torque) applied every step on
//! top of gravity. A `fixed` disc is kinematic: its inverse mass is zero, it ignores gravity and
//! loads, and it moves with its prescribed velocity (like a wall).

use std::f64::consts::PI;

/// All discs of a world, one entry per disc in every vector.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Discs {
    /// Centre x coordinate (length).
    pub x: Vec<f64>,
    /// Centre y coordinate (length).
    pub y: Vec<f64>,
    /// Rotation angle θ (radians, counter-clockwise).
    pub theta: Vec<f64>,
    /// Velocity, x component (length/time).
    pub vx: Vec<f64>,
    /// Velocity, y component (length/time).
    pub vy: Vec<f64>,
    /// Angular velocity ω (1/time, counter-clockwise).
    pub omega: Vec<f64>,
    /// Radius (length, > 0).
    pub r: Vec<f64>,
    /// Constant external force, x component (force), applied every step.
    pub fx: Vec<f64>,
    /// Constant external force, y component (force).
    pub fy: Vec<f64>,
    /// Constant external torque (force × length).
    pub torque: Vec<f64>,
    /// Kinematic disc (infinite mass, moves with its own velocity).
    pub fixed: Vec<bool>,
}

/// Everything needed to add one disc; unset fields are zero / not fixed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscSpec {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius (> 0).
    pub r: f64,
    /// Initial angle.
    pub theta: f64,
    /// Initial velocity x.
    pub vx: f64,
    /// Initial velocity y.
    pub vy: f64,
    /// Initial angular velocity.
    pub omega: f64,
    /// Constant force x.
    pub fx: f64,
    /// Constant force y.
    pub fy: f64,
    /// Constant torque.
    pub torque: f64,
    /// Kinematic disc.
    pub fixed: bool,
}

impl DiscSpec {
    /// A disc at rest at `(x, y)` with radius `r`.
    pub fn at(x: f64, y: f64, r: f64) -> Self {
        DiscSpec {
            x,
            y,
            r,
            ..Default::default()
        }
    }
}

impl Discs {
    /// No discs.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of discs.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no discs.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Append a disc and return its index.
    pub fn push(&mut self, d: DiscSpec) -> usize {
        self.x.push(d.x);
        self.y.push(d.y);
        self.theta.push(d.theta);
        self.vx.push(d.vx);
        self.vy.push(d.vy);
        self.omega.push(d.omega);
        self.r.push(d.r);
        self.fx.push(d.fx);
        self.fy.push(d.fy);
        self.torque.push(d.torque);
        self.fixed.push(d.fixed);
        self.len() - 1
    }

    /// Mass `π R²` of disc `i` (unit density), whether fixed or not.
    #[inline]
    pub fn mass(&self, i: usize) -> f64 {
        PI * self.r[i] * self.r[i]
    }

    /// Moment of inertia `½ m R²` of disc `i`.
    #[inline]
    pub fn inertia(&self, i: usize) -> f64 {
        0.5 * self.mass(i) * self.r[i] * self.r[i]
    }

    /// Inverse mass (0 for a fixed disc).
    #[inline]
    pub fn inv_mass(&self, i: usize) -> f64 {
        if self.fixed[i] {
            0.0
        } else {
            1.0 / self.mass(i)
        }
    }

    /// Inverse moment of inertia (0 for a fixed disc).
    #[inline]
    pub fn inv_inertia(&self, i: usize) -> f64 {
        if self.fixed[i] {
            0.0
        } else {
            1.0 / self.inertia(i)
        }
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.r.iter().copied().fold(0.0, f64::max)
    }

    /// Index of the first disc with a non-finite state, if any.
    pub fn first_non_finite(&self) -> Option<usize> {
        (0..self.len()).find(|&i| {
            ![
                self.x[i],
                self.y[i],
                self.theta[i],
                self.vx[i],
                self.vy[i],
                self.omega[i],
            ]
            .iter()
            .all(|v| v.is_finite())
        })
    }
}
