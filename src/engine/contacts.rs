//! Narrow phase (disc–disc and disc–wall contacts with their gaps) and contact persistence.
//!
//! ## Geometry and sign conventions
//! Every contact joins two CCP bodies `i < j` with unit normal `n` from `i` to `j` and tangent
//! `t = (−n_y, n_x)`; `i` is always a disc.
//! - disc–disc (`i < j` discs): `n = (x_j − x_i)/|x_j − x_i|`, `g = |x_j − x_i| − R_i − R_j`,
//!   lever arms `R_i`, `R_j`;
//! - disc–wall (disc `i`, wall `w`): the wall is body `j`, `n = −n_w` (from the disc towards the
//!   wall, `n_w` the wall's inward normal), `g = n_w·(x_i − p_w) − R_i`, lever arms `R_i` and 0.
//!
//! ## Candidates: the alert distance
//! A pair becomes a contact when `g ≤ alert` (the alert distance, chosen by the stepper, see
//! [`crate::engine::world::step`]); a contact with `g > 0` is in the CCP only through its non-penetration
//! condition `g + h u_n ≥ 0` and carries no impulse unless it closes within the step.
//!
//! ## Persistence
//! Contacts are sorted by [`Contact::key`] (disc `i`, then disc partners by index, then walls by
//! index). The impulses of the previous step are carried over to the contact with the same key
//! as the warm start of the solver; as the cohesion shift may switch on or off, the physical
//! normal impulse `r_n = r̃_n − c_old` is carried and re-shifted, `r̃_n ← max(0, r_n + c_new)`.
//! Kinematic–kinematic pairs (a fixed disc with a wall or with another fixed disc) are skipped:
//! no impulse can act on them.

use crate::engine::grid::CellGrid;
use crate::engine::material::Material;
use crate::engine::particles::Discs;
use crate::engine::walls::Wall;
use ccp_solvers::{ContactLaw, N, R, T};

/// The other side of a contact.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum Partner {
    /// A disc with a larger index.
    Disc(u32),
    /// A wall (index into the world's wall list).
    Wall(u32),
}

/// One contact of the current step.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Contact {
    /// The disc on side i.
    pub i: u32,
    /// Side j.
    pub partner: Partner,
    /// Unit normal from i to j.
    pub normal: [f64; 2],
    /// Gap at the start of the step (negative = overlap), length.
    pub gap: f64,
    /// Lever arm of side i (its radius).
    pub arm_i: f64,
    /// Lever arm of side j (radius of a disc, 0 for a wall).
    pub arm_j: f64,
    /// The law (rows, μ, μ_R, cohesion shift c = F_c h).
    pub law: ContactLaw,
    /// Shifted impulses `r̃ = (r̃_n, r_t, m_r)`: the warm start before the solve, the solution
    /// after it (impulses over the step: force × time).
    pub impulse: [f64; 3],
    /// Plastic indentation of a yielding wall under this contact (length, ≥ 0; 0 for disc–disc
    /// contacts and walls that do not yield): the wall has given way by `dent` beneath the
    /// disc, and `gap` is measured from the indented surface
    /// (`notes/decisions/0004-yielding-walls.md`).
    pub dent: f64,
}

impl Contact {
    /// Sort and persistence key: disc i, then disc partners, then walls.
    #[inline]
    pub fn key(&self) -> u64 {
        let p = match self.partner {
            Partner::Disc(j) => j as u64,
            Partner::Wall(w) => (1u64 << 31) | w as u64,
        };
        ((self.i as u64) << 32) | p
    }

    /// Tangent `t = (−n_y, n_x)`.
    #[inline]
    pub fn tangent(&self) -> [f64; 2] {
        [-self.normal[1], self.normal[0]]
    }

    /// Physical impulses `(r_n, r_t, m_r)` with `r_n = r̃_n − c` (negative under cohesive pull).
    #[inline]
    pub fn physical_impulse(&self) -> [f64; 3] {
        [
            self.impulse[N] - self.law.cohesion,
            self.impulse[T],
            self.impulse[R],
        ]
    }

    /// Impulse vector (linear part) acting on side j; side i receives its opposite.
    #[inline]
    pub fn impulse_on_j(&self) -> [f64; 2] {
        let p = self.physical_impulse();
        let t = self.tangent();
        [
            p[N] * self.normal[0] + p[T] * t[0],
            p[N] * self.normal[1] + p[T] * t[1],
        ]
    }

    /// Is it a disc–wall contact?
    #[inline]
    pub fn is_wall(&self) -> bool {
        matches!(self.partner, Partner::Wall(_))
    }
}

/// Inputs of the narrow phase.
pub struct Detection<'a> {
    /// The discs.
    pub discs: &'a Discs,
    /// The walls.
    pub walls: &'a [Wall],
    /// Disc–disc material.
    pub material: &'a Material,
    /// Disc–wall material.
    pub wall_material: &'a Material,
    /// Alert distance for disc–disc pairs (length).
    pub alert_disc: f64,
    /// Alert distance for disc–wall pairs (length).
    pub alert_wall: f64,
    /// Time step (for the cohesion shift c = F_c h).
    pub h: f64,
}

/// Find all contacts with `g ≤ alert`, sorted by key, into `out`; warm-start their impulses
/// from `prev` (sorted by key, the previous step's solution).
pub fn detect(
    d: &Detection<'_>,
    grid: &mut CellGrid,
    pairs: &mut Vec<(u32, u32)>,
    prev: &[Contact],
    out: &mut Vec<Contact>,
) {
    out.clear();
    let discs = d.discs;
    grid.candidate_pairs(&discs.x, &discs.y, &discs.r, d.alert_disc, pairs);
    for &(i, j) in pairs.iter() {
        let (iu, ju) = (i as usize, j as usize);
        if discs.fixed[iu] && discs.fixed[ju] {
            continue;
        }
        let (dx, dy) = (discs.x[ju] - discs.x[iu], discs.y[ju] - discs.y[iu]);
        let dist = (dx * dx + dy * dy).sqrt();
        let gap = dist - discs.r[iu] - discs.r[ju];
        if gap > d.alert_disc {
            continue;
        }
        // Coincident centres: any direction is a valid normal; take +x for determinism.
        let normal = if dist > 0.0 {
            [dx / dist, dy / dist]
        } else {
            [1.0, 0.0]
        };
        out.push(Contact {
            i,
            partner: Partner::Disc(j),
            normal,
            gap,
            arm_i: discs.r[iu],
            arm_j: discs.r[ju],
            law: d.material.law(gap, d.h),
            impulse: [0.0; 3],
            dent: 0.0,
        });
    }
    for i in 0..discs.len() {
        if discs.fixed[i] {
            continue;
        }
        for (w, wall) in d.walls.iter().enumerate() {
            let gap = wall.gap(discs.x[i], discs.y[i], discs.r[i]);
            if gap > d.alert_wall {
                continue;
            }
            out.push(Contact {
                i: i as u32,
                partner: Partner::Wall(w as u32),
                normal: [-wall.normal[0], -wall.normal[1]],
                gap,
                arm_i: discs.r[i],
                arm_j: 0.0,
                law: d.wall_material.law(gap, d.h),
                impulse: [0.0; 3],
                dent: 0.0,
            });
        }
    }
    out.sort_unstable_by_key(Contact::key);
    if prev.iter().any(|c| c.dent > 0.0) {
        carry_dents(prev, out, d);
    }
    warm_start(prev, out);
}

/// Carry the wall dents of `prev` to the contacts of `cur` with the same key (both sorted by
/// key): the gap is measured from the indented surface, and the wall law (cohesion within
/// range) is that of the new gap. A dent is forgotten with its contact, i.e. once the disc is
/// beyond the alert distance of the wall's original surface: the wall heals.
fn carry_dents(prev: &[Contact], cur: &mut [Contact], d: &Detection<'_>) {
    let mut k = 0;
    for c in cur.iter_mut().filter(|c| c.is_wall()) {
        let key = c.key();
        while k < prev.len() && prev[k].key() < key {
            k += 1;
        }
        if k < prev.len() && prev[k].key() == key && prev[k].dent > 0.0 {
            c.dent = prev[k].dent;
            c.gap += c.dent;
            c.law = d.wall_material.law(c.gap, d.h);
        }
    }
}

/// Copy impulses of `prev` to the contacts of `cur` with the same key (both sorted by key).
pub fn warm_start(prev: &[Contact], cur: &mut [Contact]) {
    let mut k = 0;
    for c in cur.iter_mut() {
        let key = c.key();
        while k < prev.len() && prev[k].key() < key {
            k += 1;
        }
        if k < prev.len() && prev[k].key() == key {
            let p = prev[k].physical_impulse();
            let m = c.law.rows.mask();
            c.impulse = [(p[N] + c.law.cohesion).max(0.0), p[T] * m[T], p[R] * m[R]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::particles::DiscSpec;

    #[test]
    fn detects_sorted_contacts_with_gaps_and_normals() {
        let mut discs = Discs::new();
        discs.push(DiscSpec::at(1.0, 1.0, 1.0)); // touches floor (g = 0) and disc 1
        discs.push(DiscSpec::at(3.0, 1.0, 1.0)); // touches disc 0, 0.5 away from disc 2
        discs.push(DiscSpec::at(5.5, 1.2, 1.0));
        let walls = [Wall::new([0.0, 0.0], [0.0, 1.0])];
        let mat = Material {
            mu: 0.3,
            ..Material::FRICTIONLESS
        };
        let wmat = Material {
            cohesion: 2.0,
            cohesion_range: 0.1,
            ..Material::FRICTIONLESS
        };
        let det = Detection {
            discs: &discs,
            walls: &walls,
            material: &mat,
            wall_material: &wmat,
            alert_disc: 0.1,
            alert_wall: 0.1,
            h: 0.01,
        };
        let mut out = Vec::new();
        detect(&det, &mut CellGrid::new(), &mut Vec::new(), &[], &mut out);
        let keys: Vec<(u32, Partner)> = out.iter().map(|c| (c.i, c.partner)).collect();
        assert_eq!(
            keys,
            vec![
                (0, Partner::Disc(1)),
                (0, Partner::Wall(0)),
                (1, Partner::Wall(0))
            ]
        );
        assert_eq!(out[0].normal, [1.0, 0.0]);
        assert_eq!(out[0].gap, 0.0);
        assert_eq!(out[1].normal, [0.0, -1.0]);
        assert_eq!(out[1].law.rows, ccp_solvers::Rows::N);
        assert!((out[1].law.cohesion - 0.02).abs() < 1e-15);
        assert_eq!(out[0].law.rows, ccp_solvers::Rows::NT);
    }

    #[test]
    fn warm_start_reshifts_the_physical_impulse() {
        let law = |c| ContactLaw::new(0.5, 0.0, c);
        let mk = |i, c, imp| Contact {
            i,
            partner: Partner::Disc(i + 1),
            normal: [1.0, 0.0],
            gap: 0.0,
            arm_i: 1.0,
            arm_j: 1.0,
            law: law(c),
            impulse: imp,
            dent: 0.0,
        };
        let prev = [mk(0, 1.0, [3.0, 0.5, 0.0]), mk(2, 1.0, [0.5, 0.1, 0.0])];
        let mut cur = [
            mk(0, 0.0, [0.0; 3]),
            mk(1, 0.0, [0.0; 3]),
            mk(2, 0.0, [0.0; 3]),
        ];
        warm_start(&prev, &mut cur);
        assert_eq!(cur[0].impulse, [2.0, 0.5, 0.0]);
        assert_eq!(cur[1].impulse, [0.0; 3]);
        assert_eq!(cur[2].impulse, [0.0, 0.1, 0.0]); // r_n = −0.5 (tension) → clamp at 0
    }
}
