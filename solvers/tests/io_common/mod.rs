//! Shared helpers of the `io_*` tests: deterministic random problems and paths.
#![allow(dead_code)]

use std::path::PathBuf;

use ccp_solvers::{Ccp, ContactLaw, JacobianOp, Operator, Rows};

/// Small deterministic generator (SplitMix64), so that the tests need no RNG crate API.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Which row structures the random problem draws from.
#[derive(Clone, Copy, Debug)]
pub enum Mix {
    /// Only N and NT contacts (exports to fc2d, d = 2).
    Planar,
    /// N, NT, NR and NTR contacts (exports to rolling fc2d, d = 3).
    Rolling,
    /// Every contact NT (d = 2, nothing padded).
    AllNT,
    /// Every contact NTR (d = 3, nothing padded).
    AllNTR,
}

/// A random Jacobian-form problem: body 0 is a wall (inverse mass 0, prescribed velocity), bodies
/// 1.. are discs of radius R ∈ [0.4, 0.6] (m = πR², I = mR²/2) with a free velocity that pushes
/// them into each other. Contacts join random distinct bodies with a random unit normal and the
/// kinematics of the crate's conventions; `cohesion` switches on a positive shift on half the
/// contacts. With more dofs than rows, W is positive definite and the solution unique for small μ.
pub fn random_problem(seed: u64, bodies: usize, contacts: usize, mix: Mix, cohesion: bool) -> Ccp {
    let mut g = Rng(seed);
    let mut j = JacobianOp::default();
    let mut radius = vec![0.0; bodies];
    for b in 0..bodies {
        if b == 0 {
            j.inv_mass.extend([0.0; 3]);
            j.v_free.extend([0.1, 0.0, 0.0]);
        } else {
            let r = g.range(0.4, 0.6);
            radius[b] = r;
            let m = std::f64::consts::PI * r * r;
            let i = 0.5 * m * r * r;
            j.inv_mass.extend([1.0 / m, 1.0 / m, 1.0 / i]);
            j.v_free
                .extend([g.range(-0.2, 0.2), g.range(-0.3, 0.1), g.range(-0.5, 0.5)]);
        }
    }
    let mut laws = Vec::new();
    for a in 0..contacts {
        let bi = g.below(bodies);
        let mut bj = g.below(bodies - 1);
        if bj >= bi {
            bj += 1;
        }
        if bi == 0 && bj == 0 {
            unreachable!();
        }
        let th = g.range(0.0, std::f64::consts::TAU);
        let (nx, ny) = (th.cos(), th.sin());
        let (tx, ty) = (-ny, nx);
        let (ri, rj) = (radius[bi], radius[bj]);
        let rows = match mix {
            Mix::Planar => [Rows::N, Rows::NT][g.below(2)],
            Mix::Rolling => [Rows::N, Rows::NT, Rows::NR, Rows::NTR][g.below(4)],
            Mix::AllNT => Rows::NT,
            Mix::AllNTR => Rows::NTR,
        };
        let mu = if rows.has_t() { g.range(0.1, 0.5) } else { 0.0 };
        let mu_r = if rows.has_r() {
            g.range(0.01, 0.1)
        } else {
            0.0
        };
        let c = if cohesion && a % 2 == 0 {
            g.range(0.0, 0.05)
        } else {
            0.0
        };
        laws.push(ContactLaw {
            rows,
            mu,
            mu_r,
            cohesion: c,
            cap: f64::INFINITY,
        });
        let mut h = [[0.0; 6]; 3];
        h[0] = [-nx, -ny, 0.0, nx, ny, 0.0];
        if rows.has_t() {
            h[1] = [-tx, -ty, -ri, tx, ty, -rj];
        }
        if rows.has_r() {
            h[2] = [0.0, 0.0, -1.0, 0.0, 0.0, 1.0];
        }
        j.bodies.push([bi as u32, bj as u32]);
        j.jac.push(h);
        j.b.push([g.range(-0.05, 0.05), 0.0, 0.0]);
    }
    let p = Ccp {
        laws,
        op: Operator::Jacobian(j),
    };
    p.validate().expect("random problem is valid");
    p
}

/// Dense `W` (absent rows zero) computed from the Jacobian form by the plain triple sum
/// `Σ_dof H_a,row M⁻¹ H_b,col`: an independent check of the exporter's block assembly.
pub fn dense_w(p: &Ccp) -> Vec<Vec<[[f64; 3]; 3]>> {
    let Operator::Jacobian(j) = &p.op else {
        panic!("jacobian form")
    };
    let nc = p.len();
    let nd = j.inv_mass.len();
    let full = |a: usize| {
        let mut v = vec![[0.0; 3]; nd];
        let [bi, bj] = j.bodies[a];
        let m = p.laws[a].rows.mask();
        for row in 0..3 {
            for k in 0..3 {
                v[bi as usize * 3 + k][row] += j.jac[a][row][k] * m[row];
                v[bj as usize * 3 + k][row] += j.jac[a][row][3 + k] * m[row];
            }
        }
        v
    };
    let hs: Vec<_> = (0..nc).map(full).collect();
    let mut w = vec![vec![[[0.0; 3]; 3]; nc]; nc];
    for a in 0..nc {
        for b in 0..nc {
            for r in 0..3 {
                for c in 0..3 {
                    w[a][b][r][c] = (0..nd)
                        .map(|d| hs[a][d][r] * j.inv_mass[d] * hs[b][d][c])
                        .sum();
                }
            }
        }
    }
    w
}

/// A Siconos example file shipped with the tests (`tests/data/siconos/`).
pub fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/siconos")
        .join(name)
}

/// A fresh scratch directory under the target directory, unique per test name.
pub fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("io-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}
