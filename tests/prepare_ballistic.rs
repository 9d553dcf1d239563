//! Ballistic deposit: bulk density, support, box, kneading width, determinism, bad input.

use kneader::prepare::ballistic::{self, BallisticParams, DepositWidth};
use kneader::prepare::{PrepareError, Radii, Sample, kneading_rectangle};
use std::f64::consts::PI;

/// Bulk volume fraction in the window [0.2 H̄, 0.7 H̄] of monodisperse deposits 200 r wide,
/// 20 000 discs (H̄ ≈ 900 r), averaged over 4 seeds. Measured (notes/preparation.md, 16 seeds of
/// 1e5 discs on W = 1000): ν = 0.361; the literature value for sticking discs is ≈ 0.36.
/// The band ±0.01 is ≈ 2.6 standard errors of a 4-seed mean at this size (sd 0.0076 per seed).
#[test]
fn bulk_density() {
    let p = BallisticParams {
        width: DepositWidth::Fixed(200.0),
        ..BallisticParams::new(20_000)
    };
    let nus: Vec<f64> = (1..=4)
        .map(|seed| ballistic::bulk_density(&ballistic::deposit(&p, seed).unwrap()))
        .collect();
    let nu = nus.iter().sum::<f64>() / 4.0;
    assert!((nu - 0.361).abs() < 0.01, "nu = {nu} from {nus:?}");
}

/// Each disc rests on the floor (y = r) or touches a disc deposited before it that is not above
/// it; no overlaps beyond 1e-9; every disc inside the box; the top wall touches the highest disc.
fn check_deposit(s: &Sample, n: usize) {
    assert_eq!(s.discs.len(), n);
    assert!(s.max_overlap() <= 1e-9, "overlap {}", s.max_overlap());
    assert!(s.max_wall_protrusion() <= 1e-12);
    let top = s
        .discs
        .iter()
        .map(|d| d.y + d.r)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(top, s.bbox.ymax);
    for (k, d) in s.discs.iter().enumerate() {
        let on_floor = d.y == d.r;
        let supported = s.discs[..k].iter().any(|e| {
            e.y <= d.y
                && (((d.x - e.x).powi(2) + (d.y - e.y).powi(2)).sqrt() - d.r - e.r).abs() < 1e-9
        });
        assert!(
            on_floor || supported,
            "disc {k} at ({}, {}) is not supported",
            d.x,
            d.y
        );
    }
}

#[test]
fn support_overlaps_and_box() {
    let s = ballistic::deposit(
        &BallisticParams {
            width: DepositWidth::Fixed(40.0),
            ..BallisticParams::new(3000)
        },
        5,
    )
    .unwrap();
    check_deposit(&s, 3000);
    let p = BallisticParams {
        radii: Radii::Uniform { min: 0.5, max: 1.5 },
        ..BallisticParams::new(3000)
    };
    let s = ballistic::deposit(&p, 6).unwrap();
    check_deposit(&s, 3000);
}

/// Default width: after uniaxial compaction in y to ν = 0.42 the box is the kneading rectangle
/// L_x/L_y = e^{2·0.36}.
#[test]
fn kneading_width() {
    let (lx, ly) = kneading_rectangle(1000.0 * PI, 0.42, 0.36).unwrap();
    assert!((lx / ly - (0.72_f64).exp()).abs() < 1e-12);
    assert!((lx * ly - 1000.0 * PI / 0.42).abs() < 1e-9);
    let s = ballistic::deposit(&BallisticParams::new(1000), 1).unwrap();
    assert!((s.bbox.width() - lx).abs() < 1e-12 * lx);
    let p = BallisticParams {
        radii: Radii::Uniform { min: 0.8, max: 1.2 },
        width: DepositWidth::Kneading {
            nu: 0.63,
            amplitude: 0.16,
        },
        n: 500,
    };
    let s = ballistic::deposit(&p, 2).unwrap();
    let (lx, ly) = kneading_rectangle(s.disc_area(), 0.63, 0.16).unwrap();
    assert!((s.bbox.width() - lx).abs() < 1e-9 * lx);
    assert!(ly < s.bbox.height(), "compaction must reduce the height");
}

#[test]
fn same_seed_same_bits() {
    let p = BallisticParams {
        radii: Radii::Uniform { min: 0.8, max: 1.2 },
        ..BallisticParams::new(2000)
    };
    let bits = |s: &Sample| -> Vec<u64> {
        s.discs
            .iter()
            .flat_map(|d| [d.x.to_bits(), d.y.to_bits(), d.r.to_bits()])
            .collect()
    };
    let a = ballistic::deposit(&p, 9).unwrap();
    let b = ballistic::deposit(&p, 9).unwrap();
    let c = ballistic::deposit(&p, 10).unwrap();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.bbox, b.bbox);
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn bad_input_is_an_error() {
    assert_eq!(
        ballistic::deposit(&BallisticParams::new(1), 1),
        Err(PrepareError::TooFewDiscs(1))
    );
    let bad_r = BallisticParams {
        radii: Radii::Mono(-1.0),
        ..BallisticParams::new(10)
    };
    assert!(matches!(
        ballistic::deposit(&bad_r, 1),
        Err(PrepareError::InvalidRadii(_))
    ));
    let bad_r = BallisticParams {
        radii: Radii::Uniform { min: 2.0, max: 1.0 },
        ..BallisticParams::new(10)
    };
    assert!(matches!(
        ballistic::deposit(&bad_r, 1),
        Err(PrepareError::InvalidRadii(_))
    ));
    for w in [1.5, 0.0, -3.0, f64::NAN, f64::INFINITY] {
        let p = BallisticParams {
            width: DepositWidth::Fixed(w),
            ..BallisticParams::new(10)
        };
        assert!(
            matches!(
                ballistic::deposit(&p, 1),
                Err(PrepareError::InvalidWidth { .. })
            ),
            "width {w}"
        );
    }
    for nu in [0.0, 1.0, 1.2, -0.1, f64::NAN] {
        let p = BallisticParams {
            width: DepositWidth::Kneading {
                nu,
                amplitude: 0.36,
            },
            ..BallisticParams::new(10)
        };
        assert!(
            matches!(
                ballistic::deposit(&p, 1),
                Err(PrepareError::InvalidVolumeFraction(_))
            ),
            "nu {nu}"
        );
    }
    let p = BallisticParams {
        width: DepositWidth::Kneading {
            nu: 0.42,
            amplitude: -0.1,
        },
        ..BallisticParams::new(10)
    };
    assert!(matches!(
        ballistic::deposit(&p, 1),
        Err(PrepareError::InvalidAmplitude(_))
    ));
}

/// The strip-area integral: a disc fully inside a strip counts π r², half a disc π r²/2.
#[test]
fn strip_area() {
    use kneader::prepare::disc_strip_area;
    assert!((disc_strip_area(0.0, 2.0, -5.0, 5.0) - 4.0 * PI).abs() < 1e-12);
    assert!((disc_strip_area(0.0, 2.0, 0.0, 5.0) - 2.0 * PI).abs() < 1e-12);
    assert!(
        (disc_strip_area(0.0, 2.0, -1.0, 1.0) + 2.0 * disc_strip_area(0.0, 2.0, 1.0, 3.0)
            - 4.0 * PI)
            .abs()
            < 1e-12
    );
    assert_eq!(disc_strip_area(0.0, 1.0, 2.0, 3.0), 0.0);
}
