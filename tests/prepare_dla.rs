//! Off-lattice DLA: fractal dimension, contacts, box, determinism, bad input.

use kneader::prepare::dla::{self, DlaParams};
use kneader::prepare::{PrepareError, Radii};

/// Mass–radius relation N ∝ R_g^D over the growth history (R_g(k) of the first k discs,
/// k ∈ [N/10, N]), averaged over 40 seeds at N = 4000: the literature value for off-lattice DLA
/// is D = 1.71 (Tolman & Meakin 1989: 1.715). At this size the estimate is 1.720 ± 0.011 (standard error)
/// (notes/preparation.md has the finite-size drift of this and of the seed-centred N(ρ)).
#[test]
fn fractal_dimension_is_dla() {
    let n = 4000;
    let ds: Vec<f64> = (1..=40)
        .map(|seed| {
            let s = dla::grow(&DlaParams::new(n), seed).unwrap();
            dla::gyration_dimension(&s.discs, n / 10, n, 10)
        })
        .collect();
    let d = ds.iter().sum::<f64>() / ds.len() as f64;
    println!("D = {d:.4}");
    assert!((d - 1.71).abs() <= 0.05, "D = {d} from {ds:?}");
}

/// Every disc but the seed touches (|x_i − x_j| = r_i + r_j within 1e-9) a disc that stuck
/// before it, no pair overlaps deeper than 1e-9, and all discs lie in the square box with the
/// cluster's bounding box centred in it.
#[test]
fn contacts_overlaps_and_box() {
    for radii in [Radii::Mono(1.0), Radii::Uniform { min: 0.7, max: 1.3 }] {
        let p = DlaParams {
            radii,
            ..DlaParams::new(1500)
        };
        let s = dla::grow(&p, 3).unwrap();
        assert_eq!(s.discs.len(), 1500);
        assert!(s.max_overlap() <= 1e-9, "overlap {}", s.max_overlap());
        for (k, d) in s.discs.iter().enumerate().skip(1) {
            let touches = s.discs[..k].iter().any(|e| {
                (((d.x - e.x).powi(2) + (d.y - e.y).powi(2)).sqrt() - d.r - e.r).abs() < 1e-9
            });
            assert!(touches, "disc {k} touches no earlier disc");
            assert!(d.r >= radii.min() && d.r <= radii.max());
        }
        let b = s.bbox;
        assert_eq!(b.width(), b.height());
        assert!(s.max_wall_protrusion() <= 1e-9);
        let lo_x = s
            .discs
            .iter()
            .map(|d| d.x - d.r)
            .fold(f64::INFINITY, f64::min)
            - b.xmin;
        let hi_x = b.xmax
            - s.discs
                .iter()
                .map(|d| d.x + d.r)
                .fold(f64::NEG_INFINITY, f64::max);
        let lo_y = s
            .discs
            .iter()
            .map(|d| d.y - d.r)
            .fold(f64::INFINITY, f64::min)
            - b.ymin;
        let hi_y = b.ymax
            - s.discs
                .iter()
                .map(|d| d.y + d.r)
                .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (lo_x - hi_x).abs() < 1e-9 && (lo_y - hi_y).abs() < 1e-9,
            "not centred: {lo_x} {hi_x} {lo_y} {hi_y}"
        );
        assert!(
            lo_x.min(lo_y).abs() < 1e-9,
            "square not the smallest: margins {lo_x} {lo_y}"
        );
        let nu = s.volume_fraction();
        assert!(nu > 0.02 && nu < 0.2, "nu = {nu}");
    }
}

#[test]
fn same_seed_same_bits() {
    let p = DlaParams {
        radii: Radii::Uniform { min: 0.8, max: 1.2 },
        ..DlaParams::new(800)
    };
    let a = dla::grow(&p, 11).unwrap();
    let b = dla::grow(&p, 11).unwrap();
    let c = dla::grow(&p, 12).unwrap();
    let bits = |s: &kneader::prepare::Sample| -> Vec<u64> {
        s.discs
            .iter()
            .flat_map(|d| [d.x.to_bits(), d.y.to_bits(), d.r.to_bits()])
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.bbox, b.bbox);
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn bad_input_is_an_error() {
    assert_eq!(
        dla::grow(&DlaParams::new(1), 1),
        Err(PrepareError::TooFewDiscs(1))
    );
    assert_eq!(
        dla::grow(&DlaParams::new(0), 1),
        Err(PrepareError::TooFewDiscs(0))
    );
    for radii in [
        Radii::Mono(0.0),
        Radii::Mono(-1.0),
        Radii::Mono(f64::NAN),
        Radii::Uniform { min: 1.2, max: 0.8 },
        Radii::Uniform { min: 0.0, max: 1.0 },
        Radii::Uniform {
            min: 1.0,
            max: f64::INFINITY,
        },
    ] {
        let p = DlaParams {
            radii,
            ..DlaParams::new(10)
        };
        assert!(
            matches!(dla::grow(&p, 1), Err(PrepareError::InvalidRadii(_))),
            "{radii:?}"
        );
    }
    for step in [0.0, -0.1, 1.5, f64::NAN] {
        let p = DlaParams {
            min_step: step,
            ..DlaParams::new(10)
        };
        assert!(matches!(
            dla::grow(&p, 1),
            Err(PrepareError::InvalidParameter {
                name: "min_step",
                ..
            })
        ));
    }
}
