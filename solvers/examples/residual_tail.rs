//! Where the NSGS residual sits as the sweeps go on: for one recorded problem and its warm start,
//! sweep 10, 20, 50, ... 3200 times and print, each time, the max-norm residual, how many
//! contacts are above 1e-4 of the scale, and the four worst contacts (impulse, velocity, law).
//! This is how the soft local mode behind the focus sweeps was found (`notes/nsgs.md` §7).
//!
//! ```text
//! cargo run --release -p ccp-solvers --example residual_tail -- REC/step_00000550.ccp REC/step_00000550.warm.csv
//! ```
//!
//! (`REC` from `kneader record --init ... --every K --out REC`.) A diagnostic, not a tool:
//! malformed input panics with the reason.

use ccp_solvers::Solver;
use ccp_solvers::cone::natural_map;
use ccp_solvers::io::read_native_file;
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    assert!(a.len() == 3, "usage: residual_tail PROBLEM.ccp WARM.csv");
    let (p, _m) = read_native_file(&a[1]).expect("problem file");
    let mut r = ccp_solvers::io::read_warm(std::path::Path::new(&a[2]), p.len())
        .unwrap_or_else(|e| panic!("{e}"));
    let q = p.q();
    let mut total = 0;
    for &k in &[10usize, 20, 50, 100, 200, 400, 800, 1600, 3200] {
        let mut s = Nsgs::new(NsgsSettings {
            tol: 1e-14,
            max_iter: k - total,
            ..Default::default()
        });
        s.solve(&p, &mut r).unwrap();
        total = k;
        let u = p.velocities(&r);
        let mut es: Vec<(f64, usize)> = (0..p.len())
            .map(|i| {
                let e = natural_map(&p.laws[i], r[i], u[i], true);
                ((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt(), i)
            })
            .collect();
        es.sort_by(|x, y| y.0.partial_cmp(&x.0).unwrap());
        let scale = r
            .iter()
            .chain(u.iter())
            .chain(q.iter())
            .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
            .fold(0.0, f64::max);
        let n_above = es.iter().filter(|e| e.0 > 1e-4 * scale).count();
        print!(
            "sweeps {k:5} emax/scale {:.2e} scale {:.1} n>1e-4: {n_above} top:",
            es[0].0 / scale,
            scale
        );
        for &(e, i) in es.iter().take(4) {
            let l = &p.laws[i];
            print!(
                " [c{i} e={:.2e} r=({:.1},{:.2},{:.2}) u=({:.2e},{:.2e},{:.2e}) mu={} mur={} rows={:?}]",
                e, r[i][0], r[i][1], r[i][2], u[i][0], u[i][1], u[i][2], l.mu, l.mu_r, l.rows
            );
        }
        println!();
    }
}
