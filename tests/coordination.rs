//! Which contacts hold (`kneader::engine::observables::holding`): a contact transmits a force
//! when its shifted normal impulse is positive and it is closed at the end of the step, read
//! alike from every solver's solution. An open candidate (a pair within the alert distance that
//! does not close in the step) carries exactly zero with NSGS but a tiny positive impulse with
//! an interior-point or Newton solve; counting `r̃_n > 0` made the coordination depend on the
//! solver and, through the alert distance, on h (`notes/kneading.md` §2).

use ccp_solvers::N;
use ccp_solvers::registry::SolverSpec;
use kneader::engine::material::Material;
use kneader::engine::observables::{coordination, holding};
use kneader::engine::particles::DiscSpec;
use kneader::engine::walls::Wall;
use kneader::engine::world::World;

/// Two discs on a floor: disc 0 rests on it (closed, loaded by gravity), disc 1 falls towards
/// it from a height at which it is a contact candidate but does not reach the floor in the
/// step. Disc 2 rests on disc 0 (a loaded disc–disc contact); disc 3 hovers beside disc 2
/// within the alert distance, moving towards it too slowly to close (an open disc–disc
/// candidate).
fn scene() -> World {
    let mut w = World::new(1e-3);
    w.gravity = [0.0, -1.0];
    let m = Material {
        mu: 0.3,
        mu_roll: 0.0,
        cohesion: 0.0,
        cohesion_range: 0.0,
    };
    w.material = m;
    w.wall_material = m;
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    w.add_disc(DiscSpec::at(0.0, 1.0, 1.0));
    // Alert distances (h = 1e-3, v_max = 2): 8e-3 between discs, 4e-3 to the floor; the
    // falling disc moves 2e-3 in the step.
    let mut falling = DiscSpec::at(5.0, 1.0 + 3e-3, 1.0);
    falling.vy = -2.0;
    w.add_disc(falling);
    w.add_disc(DiscSpec::at(0.0, 3.0, 1.0));
    let mut beside = DiscSpec::at(2.0 + 5e-3, 3.0, 1.0);
    beside.vx = -1.0;
    w.add_disc(beside);
    w
}

#[test]
fn open_candidates_do_not_hold_and_loaded_contacts_do_for_every_solver() {
    for name in ["nsgs", "clarabel", "newton"] {
        let mut w = scene();
        let mut s = SolverSpec::named(name)
            .unwrap()
            .with_tol(1e-10)
            .build()
            .unwrap();
        w.step(&mut *s).unwrap();
        // The four candidates: 0–floor, 1–floor, 0–2, 2–3 (in key order: disc 0's partners,
        // then disc 1's, then disc 2's).
        let keys: Vec<_> = w.contacts.iter().map(|c| (c.i, c.partner)).collect();
        assert_eq!(w.contacts.len(), 4, "{name}: {keys:?}");
        let holds = holding(&w);
        let open: Vec<bool> = w.contacts.iter().map(|c| c.gap > 1e-3).collect();
        for (k, c) in w.contacts.iter().enumerate() {
            assert_eq!(
                holds[k],
                !open[k],
                "{name}: contact {:?} gap {} r_n {} holds {}",
                (c.i, c.partner),
                c.gap,
                c.impulse[N],
                holds[k]
            );
        }
        let co = coordination(&w);
        assert_eq!((co.disc_contacts, co.wall_contacts), (1, 1), "{name}");
        // A tiny positive impulse on an open candidate (what an interior point leaves there) is
        // not a force-carrying contact; on a closed one it is.
        for (k, c) in w.contacts.iter_mut().enumerate() {
            if open[k] {
                c.impulse[N] = 1e-12;
            }
        }
        let holds = holding(&w);
        assert_eq!(holds.iter().filter(|&&h| h).count(), 2, "{name}: {holds:?}");
    }
}
