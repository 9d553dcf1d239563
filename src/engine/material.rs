//! Contact materials: Coulomb friction μ, rolling resistance μ_R, cohesion F_c within range d.
//!
//! Law at a contact with gap g (see `notes/formulation.md`): for `g ≤ d` a constant attraction
//! `F_c` acts (a contact opens only under a pull larger than `F_c`), `|F_t| ≤ μ (F_n + F_c)`,
//! `|T_r| ≤ μ_R (F_n + F_c)`. In a step of length h the cohesion becomes the impulse shift
//! `c = F_c h` and the law is the unshifted cone in `r̃_n = r_n + c`.

use ccp_solvers::ContactLaw;

/// One contact material.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// Coulomb coefficient μ (dimensionless, ≥ 0).
    pub mu: f64,
    /// Rolling-resistance coefficient μ_R (a length, ≥ 0).
    pub mu_roll: f64,
    /// Cohesive force F_c (a force, ≥ 0).
    pub cohesion: f64,
    /// Cohesive range d (a length, ≥ 0): cohesion acts on contacts with gap g ≤ d.
    pub cohesion_range: f64,
}

impl Material {
    /// Frictionless, non-cohesive.
    pub const FRICTIONLESS: Material = Material {
        mu: 0.0,
        mu_roll: 0.0,
        cohesion: 0.0,
        cohesion_range: 0.0,
    };

    /// Is cohesion active at gap `g`? (F_c > 0 and g ≤ d.)
    #[inline]
    pub fn cohesive_at(&self, g: f64) -> bool {
        self.cohesion > 0.0 && g <= self.cohesion_range
    }

    /// The CCP law of a contact at gap `g` in a step of length `h`: exactly the rows μ and μ_R
    /// need, and the shift `c = F_c h` when cohesion acts.
    #[inline]
    pub fn law(&self, g: f64, h: f64) -> ContactLaw {
        let c = if self.cohesive_at(g) {
            self.cohesion * h
        } else {
            0.0
        };
        ContactLaw::new(self.mu, self.mu_roll, c)
    }

    /// The first invalid field (name, value), if any: all fields must be finite and ≥ 0.
    pub fn invalid_field(&self) -> Option<(&'static str, f64)> {
        [
            ("mu", self.mu),
            ("mu_roll", self.mu_roll),
            ("cohesion", self.cohesion),
            ("cohesion_range", self.cohesion_range),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_finite() || *v < 0.0)
    }
}
