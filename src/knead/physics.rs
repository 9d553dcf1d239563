//! The paper's material and the quasi-static scale (`notes/kneading.md` §2).
//!
//! Units: length r (disc radius 1), mass ρ r³ (a disc has m = π), time 1/|ε̇| (ε̇ = 1 during
//! kneading). The only force scale of a rigid, cohesive, gravity-free packing is the cohesion
//! F_c, so in the quasi-static limit the reduced stress σ·r/F_c depends on the rate only through
//! the **rate number**
//!
//! ```text
//!   I_c = ε̇ √(m r / F_c)     ⇔     F_c = m r ε̇² / I_c² = π / I_c²   (paper units)
//! ```
//!
//! and tends to a limit as I_c → 0. The paper's F_c = 1e22 ρ r⁴ ε̇² is I_c ≈ 1.8e-11: the impulse
//! F_c h of one step is then ~1e20 times the momentum of a moving disc, and no double-precision
//! solver can resolve the disc velocities against it (kneading.md §2). We therefore simulate at a
//! finite rate number ([`DEFAULT_IC`]) and report σ·r/F_c. Whether that is the quasi-static
//! limit is what `kneader experiment --preset limit` measures. At ν = 0.42 (N = 200), and at the
//! matched solver accuracy (tol ∝ I_c²), the period averages fall 25× and 2.5× per decade from
//! I_c = 1e-1 to 1e-3. From 1e-3 to 1e-4 they change by −14 % ± 38 %, which is unresolved. At ν = 0.63
//! a ten-fold finer dt or tol moves them by 10–33 %, so the defaults are a discretisation, not
//! the quasi-static limit (`notes/kneading.md` §2).
//!
//! **Mapping of a requested F_c** ([`map_cohesion`]): I_c(F_c) = √(π/F_c). If it is below
//! [`IC_FLOOR`] (the smallest rate number this code resolves reliably with the default solver
//! tolerance) it is *clamped* to [`DEFAULT_IC`] and the mapping is printed, with the caveat that
//! σ r/F_c was not found rate-independent there. A requested I_c at or above the floor is simulated as
//! asked (above the plateau the results are rate dependent; the CLI warns).

use crate::engine::cohesion::CohesionRule;
use crate::engine::material::Material;
use std::f64::consts::PI;

/// Default rate number of the experiment (a cost compromise: not shown to be in a quasi-static
/// plateau, `notes/kneading.md` §2).
pub const DEFAULT_IC: f64 = 1e-3;
/// Smallest rate number simulated as asked; smaller requests are clamped to [`DEFAULT_IC`].
pub const IC_FLOOR: f64 = 1e-5;
/// Largest rate number considered quasi-static (above it the CLI warns).
pub const IC_PLATEAU_MAX: f64 = 3e-3;

/// Material of the kneading scenes: the paper's contact law with cohesion set by the rate
/// number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KneadPhysics {
    /// Rate number I_c = ε̇ √(m r / F_c) (dimensionless).
    pub ic: f64,
    /// Disc–disc Coulomb coefficient μ (paper: 0.3).
    pub mu: f64,
    /// Rolling resistance μ_R in units of r (paper: 0.2).
    pub mu_roll: f64,
    /// Cohesive range d in units of r (paper: 1e-4).
    pub range: f64,
    /// Discretisation of the cohesion barrier ([`crate::engine::cohesion`]).
    pub cohesion_rule: CohesionRule,
    /// Membrane stiffness of the walls in units of F_c/r (0 = rigid walls;
    /// [`crate::engine::assembly`], `notes/decisions/0003-strut-steps.md`).
    pub wall_stiffness: f64,
    /// Yield force of the walls in units of F_c (0 = walls do not yield; [`crate::engine::assembly`],
    /// `notes/decisions/0004-yielding-walls.md`).
    pub wall_yield: f64,
}

/// Default membrane stiffness of the walls (units F_c/r): a wall contact carrying F_c is indented
/// by 1e-6 r, a hundredth of the cohesive range (`notes/decisions/0003-strut-steps.md`).
pub const DEFAULT_WALL_STIFFNESS: f64 = 1e6;

/// A step is a **strut step** when a wall contact is indented by more than this fraction of the
/// cohesive range d, i.e. carries a force above `STRUT_INDENT · k_w d` (10 F_c at the default
/// stiffness), averaged over a fixed time window ([`crate::knead::strut`]): the step's answer is
/// then set by the membrane's compliance, not by the rigid discs
/// (`notes/decisions/0003-strut-steps.md`).
pub const STRUT_INDENT: f64 = 0.1;

impl Default for KneadPhysics {
    fn default() -> Self {
        KneadPhysics {
            ic: DEFAULT_IC,
            mu: 0.3,
            mu_roll: 0.2,
            range: 1e-4,
            cohesion_rule: CohesionRule::default(),
            wall_stiffness: DEFAULT_WALL_STIFFNESS,
            wall_yield: 0.0,
        }
    }
}

impl KneadPhysics {
    /// Cohesive force F_c = π / I_c² (units ρ r⁴ ε̇²; a disc of radius 1 has m = π).
    pub fn cohesion(&self) -> f64 {
        cohesion_of_ic(self.ic)
    }

    /// Disc–disc material: μ, μ_R, F_c within d.
    pub fn disc_material(&self) -> Material {
        Material {
            mu: self.mu,
            mu_roll: self.mu_roll,
            cohesion: self.cohesion(),
            cohesion_range: self.range,
        }
    }

    /// Disc–wall material: cohesive but frictionless (paper), so wall contacts have a normal
    /// row only and the walls carry no shear.
    pub fn wall_material(&self) -> Material {
        Material {
            mu: 0.0,
            mu_roll: 0.0,
            cohesion: self.cohesion(),
            cohesion_range: self.range,
        }
    }

    /// Membrane stiffness k_w of the walls (force/length; 0 = rigid).
    pub fn wall_stiffness_abs(&self) -> f64 {
        self.wall_stiffness * self.cohesion()
    }

    /// Wall-contact force above which a step is a strut step (`STRUT_INDENT · k_w d`; infinite
    /// with rigid walls, where strut steps are not detected).
    pub fn strut_force(&self) -> f64 {
        if self.wall_stiffness > 0.0 {
            STRUT_INDENT * self.wall_stiffness_abs() * self.range
        } else {
            f64::INFINITY
        }
    }

    /// Set the contact law's numerical parts on a world: the cohesion rule and the walls'
    /// membrane stiffness and yield force.
    pub fn configure(&self, world: &mut crate::engine::world::World) {
        world.cohesion.rule = self.cohesion_rule;
        world.wall_stiffness = self.wall_stiffness_abs();
        world.wall_yield = self.wall_yield * self.cohesion();
    }

    /// Check the parameters (bad input → message naming the parameter).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        if !(self.ic.is_finite() && self.ic > 0.0) {
            return Err(PhysicsError::RateNumber(self.ic));
        }
        for (k, v) in [
            ("mu", self.mu),
            ("mu_roll", self.mu_roll),
            ("cohesion range", self.range),
            ("wall stiffness", self.wall_stiffness),
            ("wall yield force", self.wall_yield),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PhysicsError::Negative { name: k, value: v });
            }
        }
        Ok(())
    }
}

/// A physics parameter out of its range (the message names it).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PhysicsError {
    /// I_c not finite or not positive.
    #[error("rate number I_c = {0} must be finite and > 0")]
    RateNumber(f64),
    /// A parameter that must be finite and ≥ 0 (μ, μ_R, cohesion range, wall stiffness).
    #[error("{name} = {value} must be finite and >= 0")]
    Negative {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A requested F_c that is not finite or not positive.
    #[error("cohesion F_c = {0} must be finite and > 0 (units rho r^4 eps_dot^2)")]
    Cohesion(f64),
}

/// F_c = π / I_c².
pub fn cohesion_of_ic(ic: f64) -> f64 {
    PI / (ic * ic)
}

/// I_c = √(π / F_c).
pub fn ic_of_cohesion(fc: f64) -> f64 {
    (PI / fc).sqrt()
}

/// How a requested cohesion became the simulated rate number.
#[derive(Clone, Debug, PartialEq)]
pub struct CohesionMapping {
    /// Requested F_c (ρ r⁴ ε̇²).
    pub requested_fc: f64,
    /// Its rate number.
    pub requested_ic: f64,
    /// Simulated rate number.
    pub ic: f64,
    /// Whether the request was clamped.
    pub clamped: bool,
}

impl CohesionMapping {
    /// One line for the terminal and summary.md.
    pub fn describe(&self) -> String {
        if self.clamped {
            format!(
                "F_c = {:e} rho r^4 eps_dot^2 means I_c = eps_dot sqrt(m r/F_c) = {:.2e}, below the resolvable floor {:e} \
                 (double precision cannot resolve disc momenta against F_c h); simulating at I_c = {:e} (F_c = {:.4e}) and \
                 reporting sigma r/F_c at that rate (not shown rate-independent: notes/kneading.md section 2)",
                self.requested_fc,
                self.requested_ic,
                IC_FLOOR,
                self.ic,
                cohesion_of_ic(self.ic)
            )
        } else {
            format!(
                "F_c = {:e} rho r^4 eps_dot^2 simulated as asked: I_c = {:.3e}",
                self.requested_fc, self.ic
            )
        }
    }
}

/// Map a requested cohesion F_c (paper units) to the simulated rate number (see the module
/// docs). Errors on a non-finite or non-positive F_c.
pub fn map_cohesion(fc: f64) -> Result<CohesionMapping, PhysicsError> {
    if !(fc.is_finite() && fc > 0.0) {
        return Err(PhysicsError::Cohesion(fc));
    }
    let ic = ic_of_cohesion(fc);
    let clamped = ic < IC_FLOOR;
    Ok(CohesionMapping {
        requested_fc: fc,
        requested_ic: ic,
        ic: if clamped { DEFAULT_IC } else { ic },
        clamped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_cohesion_is_clamped_into_the_plateau() {
        let m = map_cohesion(1e22).unwrap();
        assert!((m.requested_ic - 1.772e-11).abs() < 1e-14);
        assert!(m.clamped);
        assert_eq!(m.ic, DEFAULT_IC);
        let m = map_cohesion(cohesion_of_ic(1e-4)).unwrap();
        assert!(!m.clamped);
        assert!((m.ic - 1e-4).abs() < 1e-16);
        assert!(map_cohesion(-1.0).is_err());
        assert!(map_cohesion(f64::NAN).is_err());
    }
}
