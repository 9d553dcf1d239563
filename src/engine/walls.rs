//! Walls: half-planes with infinite mass and a prescribed velocity.
//!
//! A wall is the line through `point` with unit normal `normal` pointing into the domain; the
//! domain is `{ x : normal·(x − point) ≥ 0 }`. The gap of a disc (centre `x`, radius `R`) to the
//! wall is `g = normal·(x − point) − R`. A wall translates rigidly with its `velocity` (it does
//! not rotate): `point += h·velocity` every step. Its velocity can be changed between steps
//! (kinematic driving, e.g. the kneading protocol).
//!
//! In the CCP a wall is an ordinary body with inverse mass 0 whose free velocity is its
//! prescribed velocity; no solver needs a special branch.

/// One half-plane wall.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    /// A point on the wall line (length).
    pub point: [f64; 2],
    /// Unit normal pointing into the domain.
    pub normal: [f64; 2],
    /// Prescribed translation velocity (length/time).
    pub velocity: [f64; 2],
}

impl Wall {
    /// A wall through `point` with inward normal `normal` (normalised here; must be non-zero
    /// and finite — checked by callers that read user input), at rest.
    pub fn new(point: [f64; 2], normal: [f64; 2]) -> Self {
        let l = (normal[0] * normal[0] + normal[1] * normal[1]).sqrt();
        Wall {
            point,
            normal: [normal[0] / l, normal[1] / l],
            velocity: [0.0, 0.0],
        }
    }

    /// The same wall moving with `velocity`.
    pub fn with_velocity(mut self, velocity: [f64; 2]) -> Self {
        self.velocity = velocity;
        self
    }

    /// Signed distance of point `(x, y)` from the wall line (positive inside the domain).
    #[inline]
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        self.normal[0] * (x - self.point[0]) + self.normal[1] * (y - self.point[1])
    }

    /// Gap of a disc of radius `r` centred at `(x, y)`: `normal·(x − point) − r`.
    #[inline]
    pub fn gap(&self, x: f64, y: f64, r: f64) -> f64 {
        self.distance(x, y) - r
    }
}

/// Indices (into the world's wall list) of the four walls of an axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BoxWalls {
    /// Wall at x = xmin, normal +x.
    pub left: usize,
    /// Wall at x = xmax, normal −x.
    pub right: usize,
    /// Wall at y = ymin, normal +y.
    pub bottom: usize,
    /// Wall at y = ymax, normal −y.
    pub top: usize,
}

/// Normal speeds of the four box walls (positive = moving into the box, i.e. compressing).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoxSpeeds {
    /// Speed of the left wall along +x.
    pub left: f64,
    /// Speed of the right wall along −x.
    pub right: f64,
    /// Speed of the bottom wall along +y.
    pub bottom: f64,
    /// Speed of the top wall along −y.
    pub top: f64,
}

/// The four walls of the box `[xmin, xmax] × [ymin, ymax]` in the order left, right, bottom,
/// top, each moving along its inward normal with the given speed.
pub fn box_walls(xmin: f64, xmax: f64, ymin: f64, ymax: f64, speeds: BoxSpeeds) -> [Wall; 4] {
    [
        Wall::new([xmin, 0.0], [1.0, 0.0]).with_velocity([speeds.left, 0.0]),
        Wall::new([xmax, 0.0], [-1.0, 0.0]).with_velocity([-speeds.right, 0.0]),
        Wall::new([0.0, ymin], [0.0, 1.0]).with_velocity([0.0, speeds.bottom]),
        Wall::new([0.0, ymax], [0.0, -1.0]).with_velocity([0.0, -speeds.top]),
    ]
}
