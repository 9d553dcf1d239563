//! # Frames: the packing after a step, for pictures, movies and VTK files
//!
//! A [`Frame`] copies what a viewer needs from a [`World`] after a step: the discs (centre,
//! velocity, angular velocity, radius), the box (or the walls) and **every contact of the last
//! step** with its mean force over the step (impulse / h, the same forces the observables use,
//! [`crate::engine::observables`]):
//!
//! - normal force `f_n = r_n / h` with the physical `r_n = r̃_n − c` (compressive positive,
//!   negative under cohesive pull), tangential force `f_t = r_t / h` along `t = (−n_y, n_x)`,
//!   rolling torque `m = m_r / h`;
//! - the gap `g` and the normal `n` (from disc i to its partner) at the start of the step, where
//!   the step's CCP was assembled;
//! - the contact's [`ContactState`].
//!
//! ## Contact states
//! Decided from the solved impulses and the law, in this order (the first that applies).
//! *Holds* is [`crate::engine::observables::holding`]: `r̃_n > 0` and the contact closed at the
//! end of the step (an open candidate of a Newton or interior-point solve carries a tiny
//! positive `r̃_n`, and does not hold).
//!
//! | code | state | condition |
//! |---|---|---|
//! | 0 | `open` | no force: does not hold, and no cohesion (`c = 0`) |
//! | 2 | `slide` | `μ > 0`, holds, and `|r_t| ≥ (1 − 10⁻⁶) μ r̃_n` (on the Coulomb cone) |
//! | 3 | `roll` | `μ_R > 0`, holds, and `|m_r| ≥ (1 − 10⁻⁶) μ_R r̃_n` (on the rolling cone) |
//! | 4 | `cohesive-tension` | `r_n < 0` (the cohesion pulls; includes an open bond in range, pulled with the full `c`) |
//! | 1 | `stick` | otherwise: compressed, strictly inside both cones |
//!
//! The 10⁻⁶ margin absorbs rounding of solutions that the local solver put exactly on the cone
//! (NSGS); an interior-point solution (Clarabel) reaches the cone only to its tolerance, so some
//! of its sliding contacts may show as `stick`.
//!
//! ## Per-disc quantities
//! - coordination: force-carrying disc–disc contacts (that hold) of the disc; the mean over
//!   the discs is the coordination number `z` of [`crate::engine::observables::coordination`];
//! - stress contribution `s_p / A`, with `s_p = Σ_c f_c ⊗ ℓ_{c,p}` over the disc's contacts:
//!   `f_c` the force on the contact's side j and `ℓ_{c,p}` the part of the branch vector
//!   `ℓ_c = (R_i + R_j + g) n` on the disc's side of the contact point (`(R_i + g/2) n` for disc i,
//!   `(R_j + g/2) n` for disc j; a wall contact gives its whole `(R_i + g) n` to the disc). The
//!   two halves add up to `ℓ_c`, so `Σ_p s_p / A` **is** the Love–Weber stress of
//!   [`crate::engine::observables::love_weber_stress`] (compressive positive; tested).
//!
//! ## `contacts.csv`
//! Beside a saved `state.csv`, one row per contact: `i,j,wall,nx,ny,gap,fn,ft,torque,fn_raw,
//! ft_raw,torque_raw,holds,state,fc` — `j` the partner disc (empty for a wall contact), `wall`
//! the wall index (empty for a disc contact), forces in units of F_c (torque in F_c r; these
//! three columns are empty without cohesion, and are `raw / fc`) and raw, `holds` 1 when
//! the contact holds (above), `state` the name above, `fc` the cohesion F_c of the step (the same in every row,
//! so that the file is self-contained). Numbers are written in shortest round-trip form, so a
//! frame read back has the same bits.

use crate::engine::contacts::{Contact, Partner};
use crate::engine::observables::holding;
use crate::engine::world::World;
use crate::knead::state::{DiscState, StateError, read_table};
use crate::prepare::Rect;
use ccp_solvers::{N, R, T};
use std::path::Path;

/// Relative margin of the cone tests (see the module docs).
pub const CONE_MARGIN: f64 = 1e-6;

/// What a contact does in the step (see the module docs for the rules).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ContactState {
    /// No force.
    Open,
    /// Compressed, inside both cones.
    Stick,
    /// On the Coulomb cone.
    Slide,
    /// On the rolling-resistance cone.
    Roll,
    /// Pulled by the cohesion (negative normal force).
    CohesiveTension,
}

impl ContactState {
    /// All states, by code.
    pub const ALL: [ContactState; 5] = [
        ContactState::Open,
        ContactState::Stick,
        ContactState::Slide,
        ContactState::Roll,
        ContactState::CohesiveTension,
    ];

    /// Integer code (VTK `state` array).
    pub fn code(self) -> i32 {
        match self {
            ContactState::Open => 0,
            ContactState::Stick => 1,
            ContactState::Slide => 2,
            ContactState::Roll => 3,
            ContactState::CohesiveTension => 4,
        }
    }

    /// Name (`contacts.csv`).
    pub fn as_str(self) -> &'static str {
        match self {
            ContactState::Open => "open",
            ContactState::Stick => "stick",
            ContactState::Slide => "slide",
            ContactState::Roll => "roll",
            ContactState::CohesiveTension => "cohesive-tension",
        }
    }

    /// The state of a solved contact.
    pub fn of(c: &Contact, holds: bool) -> ContactState {
        let (rn, law) = (c.impulse[N], &c.law);
        let phys = c.physical_impulse();
        if !holds && law.cohesion == 0.0 {
            ContactState::Open
        } else if law.mu > 0.0 && holds && c.impulse[T].abs() >= (1.0 - CONE_MARGIN) * law.mu * rn {
            ContactState::Slide
        } else if law.mu_r > 0.0
            && holds
            && c.impulse[R].abs() >= (1.0 - CONE_MARGIN) * law.mu_r * rn
        {
            ContactState::Roll
        } else if phys[N] < 0.0 {
            ContactState::CohesiveTension
        } else {
            ContactState::Stick
        }
    }
}

impl std::str::FromStr for ContactState {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ContactState::ALL
            .into_iter()
            .find(|c| c.as_str() == s)
            .ok_or_else(|| format!("unknown contact state '{s}'"))
    }
}

/// One contact of a frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactView {
    /// Disc on side i.
    pub i: u32,
    /// Side j.
    pub partner: Partner,
    /// Unit normal from i to j (start of the step).
    pub normal: [f64; 2],
    /// Gap at the start of the step (negative = overlap).
    pub gap: f64,
    /// Physical normal force (compressive positive), raw units.
    pub f_n: f64,
    /// Tangential force along `t = (−n_y, n_x)`, raw units.
    pub f_t: f64,
    /// Rolling torque, raw units.
    pub torque: f64,
    /// Carries an impulse (`r̃_n > 0`; counts for the coordination).
    pub holds: bool,
    /// State.
    pub state: ContactState,
}

/// The walls of a frame.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FrameWalls {
    /// The world's box.
    Box(Rect),
    /// Half-planes (point on the wall, inward normal), for worlds without a box.
    Planes(Vec<([f64; 2], [f64; 2])>),
}

/// The packing after a step (see the module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Frame {
    /// Time at the end of the step.
    pub time: f64,
    /// Discs in id order (end of the step).
    pub discs: Vec<DiscState>,
    /// Walls.
    pub walls: FrameWalls,
    /// Contacts of the step.
    pub contacts: Vec<ContactView>,
    /// Cohesion F_c of the disc material (0: none; forces are then reported raw only).
    pub fc: f64,
}

impl Frame {
    /// The frame of a world after a step (its last step's contacts).
    pub fn of_world(w: &World) -> Frame {
        let discs = DiscState::all_of(&w.discs);
        let walls = match w.box_extent() {
            Some((xmin, xmax, ymin, ymax)) => FrameWalls::Box(Rect {
                xmin,
                xmax,
                ymin,
                ymax,
            }),
            None => FrameWalls::Planes(w.walls.iter().map(|p| (p.point, p.normal)).collect()),
        };
        let h = w.dt;
        let contacts = w
            .contacts
            .iter()
            .zip(holding(w))
            .map(|(c, holds)| {
                let p = c.physical_impulse();
                ContactView {
                    i: c.i,
                    partner: c.partner,
                    normal: c.normal,
                    gap: c.gap,
                    f_n: p[N] / h,
                    f_t: p[T] / h,
                    torque: p[R] / h,
                    holds,
                    state: ContactState::of(c, holds),
                }
            })
            .collect();
        Frame {
            time: w.time,
            discs,
            walls,
            contacts,
            fc: w.material.cohesion,
        }
    }

    /// The box, if the frame has one.
    pub fn bbox(&self) -> Option<Rect> {
        match &self.walls {
            FrameWalls::Box(r) => Some(*r),
            FrameWalls::Planes(_) => None,
        }
    }

    /// The far end of a contact's line: the partner's centre, or for a wall contact the contact
    /// point on the wall, `x_i + (R_i + g) n`.
    pub fn contact_end(&self, c: &ContactView) -> [f64; 2] {
        match c.partner {
            Partner::Disc(j) => {
                let d = &self.discs[j as usize];
                [d.x, d.y]
            }
            Partner::Wall(_) => {
                let d = &self.discs[c.i as usize];
                let l = d.r + c.gap;
                [d.x + l * c.normal[0], d.y + l * c.normal[1]]
            }
        }
    }

    /// Force-carrying disc–disc contacts per disc.
    pub fn coordination(&self) -> Vec<u32> {
        let mut z = vec![0u32; self.discs.len()];
        for c in self.contacts.iter().filter(|c| c.holds) {
            if let Partner::Disc(j) = c.partner {
                z[c.i as usize] += 1;
                z[j as usize] += 1;
            }
        }
        z
    }

    /// Per-disc moments `s_p = Σ_c f_c ⊗ ℓ_{c,p}` (force × length, `[xx, xy, yx, yy]` with
    /// `s[a][b] = Σ f_a ℓ_b`); `Σ_p s_p / A` is the Love–Weber stress (module docs).
    pub fn stress_moments(&self) -> Vec<[f64; 4]> {
        let mut s = vec![[0.0; 4]; self.discs.len()];
        let mut add = |p: usize, f: [f64; 2], len: f64, n: [f64; 2]| {
            let l = [len * n[0], len * n[1]];
            let m = &mut s[p];
            m[0] += f[0] * l[0];
            m[1] += f[0] * l[1];
            m[2] += f[1] * l[0];
            m[3] += f[1] * l[1];
        };
        for c in &self.contacts {
            let t = [-c.normal[1], c.normal[0]];
            // Force on side j.
            let f = [
                c.f_n * c.normal[0] + c.f_t * t[0],
                c.f_n * c.normal[1] + c.f_t * t[1],
            ];
            let ri = self.discs[c.i as usize].r;
            match c.partner {
                Partner::Disc(j) => {
                    let rj = self.discs[j as usize].r;
                    add(c.i as usize, f, ri + 0.5 * c.gap, c.normal);
                    add(j as usize, f, rj + 0.5 * c.gap, c.normal);
                }
                Partner::Wall(_) => add(c.i as usize, f, ri + c.gap, c.normal),
            }
        }
        s
    }

    /// `contacts.csv` text (module docs).
    pub fn contacts_csv(&self) -> String {
        let mut s = String::from(
            "i,j,wall,nx,ny,gap,fn,ft,torque,fn_raw,ft_raw,torque_raw,holds,state,fc\n",
        );
        let red = |x: f64| {
            if self.fc > 0.0 {
                format!("{}", x / self.fc)
            } else {
                String::new()
            }
        };
        for c in &self.contacts {
            let (j, w) = match c.partner {
                Partner::Disc(j) => (j.to_string(), String::new()),
                Partner::Wall(w) => (String::new(), w.to_string()),
            };
            s.push_str(&format!(
                "{},{j},{w},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                c.i,
                c.normal[0],
                c.normal[1],
                c.gap,
                red(c.f_n),
                red(c.f_t),
                red(c.torque),
                c.f_n,
                c.f_t,
                c.torque,
                u8::from(c.holds),
                c.state.as_str(),
                self.fc
            ));
        }
        s
    }

    /// Write `contacts.csv` into `dir` (atomically).
    pub fn write_contacts(&self, dir: &Path) -> Result<(), crate::output::OutputError> {
        crate::output::write_atomic(&dir.join("contacts.csv"), self.contacts_csv().as_bytes())
    }

    /// The frame of a saved state: `state.csv`, `box.csv` and, if present, `contacts.csv` (a
    /// state saved before any step has no contacts). The time is not saved and is given.
    pub fn read(dir: &Path, time: f64) -> Result<Frame, StateError> {
        let st = crate::knead::State::read(dir)?;
        let mut f = Frame {
            time,
            discs: st.discs,
            walls: FrameWalls::Box(st.bbox),
            contacts: Vec::new(),
            fc: 0.0,
        };
        let p = dir.join("contacts.csv");
        if p.is_file() {
            read_contacts(&p, &mut f)?;
        }
        Ok(f)
    }
}

fn read_contacts(p: &Path, f: &mut Frame) -> Result<(), StateError> {
    let bad = |what: String| StateError::Content {
        path: p.to_path_buf(),
        what,
    };
    // Numeric columns via the shared reader (it refuses empty cells); the partner columns and
    // the state are parsed here. The reduced columns are `raw / fc` and not read.
    let num = read_table(
        p,
        &[
            "i",
            "nx",
            "ny",
            "gap",
            "fn_raw",
            "ft_raw",
            "torque_raw",
            "holds",
            "fc",
        ],
    )?;
    let text = std::fs::read_to_string(p).map_err(|source| StateError::Io {
        path: p.to_path_buf(),
        source,
    })?;
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let h = rdr.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| {
        h.iter()
            .position(|c| c == name)
            .ok_or_else(|| bad(format!("missing column '{name}'")))
    };
    let (cj, cw, cs) = (col("j")?, col("wall")?, col("state")?);
    let nd = f.discs.len();
    for (k, (rec, v)) in rdr.records().zip(&num).enumerate() {
        let rec = rec.map_err(|e| bad(format!("row {}: {e}", k + 1)))?;
        let i = v[0] as usize;
        if v[0] != i as f64 || i >= nd {
            return Err(bad(format!("row {}: disc {} out of range", k + 1, v[0])));
        }
        let partner = match (rec.get(cj).unwrap_or(""), rec.get(cw).unwrap_or("")) {
            (j, "") => match j.parse::<u32>() {
                Ok(j) if (j as usize) < nd && j as usize != i => Partner::Disc(j),
                _ => return Err(bad(format!("row {}: bad partner disc '{j}'", k + 1))),
            },
            // A saved state's walls are its box: left, right, bottom, top.
            ("", w) => match w.parse::<u32>() {
                Ok(w) if w < 4 => Partner::Wall(w),
                _ => return Err(bad(format!("row {}: bad box wall '{w}' (0..3)", k + 1))),
            },
            _ => return Err(bad(format!("row {}: both j and wall given", k + 1))),
        };
        let state = rec
            .get(cs)
            .unwrap_or("")
            .parse::<ContactState>()
            .map_err(|e| bad(format!("row {}: {e}", k + 1)))?;
        if k == 0 {
            f.fc = v[8];
        } else if v[8] != f.fc {
            return Err(bad(format!(
                "row {}: fc {} differs from row 1",
                k + 1,
                v[8]
            )));
        }
        if !(f.fc >= 0.0) {
            return Err(bad(format!("fc {} must be >= 0", f.fc)));
        }
        f.contacts.push(ContactView {
            i: i as u32,
            partner,
            normal: [v[1], v[2]],
            gap: v[3],
            f_n: v[4],
            f_t: v[5],
            torque: v[6],
            holds: v[7] != 0.0,
            state,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::material::Material;
    use crate::engine::observables::{coordination, love_weber_stress};
    use crate::engine::particles::DiscSpec;
    use crate::engine::walls::BoxSpeeds;
    use ccp_solvers::nsgs::{Nsgs, NsgsSettings};

    /// A cohesive, frictional box being compacted: contacts of every kind.
    fn world() -> World {
        let mut w = World::new(2e-3);
        w.material = Material {
            mu: 0.3,
            mu_roll: 0.05,
            cohesion: 2.0,
            cohesion_range: 1e-3,
        };
        w.wall_material = Material {
            cohesion: 2.0,
            cohesion_range: 1e-3,
            ..Material::FRICTIONLESS
        };
        w.add_box(
            0.0,
            10.0,
            0.0,
            10.0,
            BoxSpeeds {
                top: 2.0,
                right: 2.0,
                ..Default::default()
            },
        );
        // Discs 0.85..0.95 on a 1.9 grid moving towards the centre: they touch within steps.
        for iy in 0..5 {
            for ix in 0..5 {
                let r = 0.85 + 0.025 * ((ix * 7 + iy * 3) % 5) as f64;
                w.add_disc(DiscSpec {
                    vx: -0.6 * (ix as f64 - 2.0),
                    vy: -0.5 * (iy as f64 - 2.0),
                    omega: 0.5 * ((ix + iy) % 3) as f64 - 0.5,
                    ..DiscSpec::at(1.0 + 1.9 * ix as f64, 1.0 + 1.9 * iy as f64, r)
                });
            }
        }
        let mut s = Nsgs::new(NsgsSettings {
            tol: 1e-9,
            max_iter: 100_000,
            ..NsgsSettings::default()
        });
        for _ in 0..100 {
            w.step(&mut s).unwrap();
        }
        w
    }

    #[test]
    fn per_disc_sums_are_the_packing_observables() {
        let w = world();
        let f = Frame::of_world(&w);
        assert!(f.contacts.len() > 20, "{} contacts", f.contacts.len());
        let area = f.bbox().unwrap().area();
        let lw = love_weber_stress(&w, area);
        let mut sum = [0.0; 4];
        for m in f.stress_moments() {
            for k in 0..4 {
                sum[k] += m[k] / area;
            }
        }
        let scale = lw.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(scale > 0.0);
        for (k, (a, b)) in [(0, 0), (0, 1), (1, 0), (1, 1)].into_iter().enumerate() {
            assert!(
                (sum[k] - lw[a][b]).abs() <= 1e-12 * scale,
                "component {k}: {} vs {}",
                sum[k],
                lw[a][b]
            );
        }
        let z = f.coordination();
        let mean = z.iter().map(|&c| c as f64).sum::<f64>() / z.len() as f64;
        assert_eq!(mean, coordination(&w).z);
    }

    #[test]
    fn states_follow_the_law() {
        let w = world();
        let f = Frame::of_world(&w);
        let mut seen = std::collections::HashSet::new();
        for (c, v) in w.contacts.iter().zip(&f.contacts) {
            let p = c.physical_impulse();
            seen.insert(v.state);
            match v.state {
                ContactState::Open => assert!(c.impulse[N] == 0.0 && c.law.cohesion == 0.0),
                ContactState::Slide => assert!(
                    (c.impulse[T].abs() - c.law.mu * c.impulse[N]).abs()
                        <= 1e-6 * c.law.mu * c.impulse[N]
                ),
                ContactState::Roll => assert!(
                    (c.impulse[R].abs() - c.law.mu_r * c.impulse[N]).abs()
                        <= 1e-6 * c.law.mu_r * c.impulse[N]
                ),
                ContactState::CohesiveTension => assert!(p[N] < 0.0),
                ContactState::Stick => assert!(
                    p[N] >= 0.0
                        && (c.law.mu == 0.0 || c.impulse[T].abs() < c.law.mu * c.impulse[N])
                        && (c.law.mu_r == 0.0 || c.impulse[R].abs() < c.law.mu_r * c.impulse[N])
                ),
            }
            assert_eq!(v.f_n, p[N] / w.dt);
        }
        eprintln!("states seen: {seen:?}");
        assert!(seen.len() >= 3, "states seen: {seen:?}");
    }

    #[test]
    fn contacts_csv_round_trips_bit_for_bit() {
        let w = world();
        let f = Frame::of_world(&w);
        let dir = std::env::temp_dir().join(format!("kneader-frame-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        crate::knead::State::of_world(&w)
            .unwrap()
            .write(&dir)
            .unwrap();
        f.write_contacts(&dir).unwrap();
        let back = Frame::read(&dir, f.time).unwrap();
        assert_eq!(back, f);
        std::fs::write(
            dir.join("contacts.csv"),
            f.contacts_csv().replacen(",stick,", ",stuck,", 1),
        )
        .unwrap();
        let e = Frame::read(&dir, 0.0).unwrap_err().to_string();
        assert!(e.contains("stuck"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
