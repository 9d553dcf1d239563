//! Measurements for notes/preparation.md (ignored by default; they print numbers):
//!
//! cargo test --release --test prepare_measure -- --ignored --nocapture --test-threads=1

use kneader::prepare::ballistic::{self, BallisticParams, DepositWidth};
use kneader::prepare::dla::{self, DlaParams};
use kneader::prepare::{Radii, Sample};
use std::time::Instant;

fn dim(s: &Sample) -> (f64, f64) {
    let rg = dla::radius_of_gyration(&s.discs);
    (
        dla::gyration_dimension(&s.discs, s.discs.len() / 10, s.discs.len(), 10),
        rg,
    )
}

#[test]
#[ignore]
fn measure_dla_growth() {
    for &n in &dla_sizes() {
        let t = Instant::now();
        let (s, st) = dla::grow_with_stats(&DlaParams::new(n), 1).unwrap();
        let el = t.elapsed().as_secs_f64();
        let (d, rg) = dim(&s);
        println!(
            "DLA n={n}: {el:.3} s, steps={} ({:.0}/disc), returns={}, rebuilds={}, L={:.1}, nu={:.4}, Rg={rg:.1}, D_Rg={d:.3}, overlap={:.2e}",
            st.steps,
            st.steps as f64 / n as f64,
            st.returns,
            st.rebuilds,
            s.bbox.width(),
            s.volume_fraction(),
            s.max_overlap()
        );
    }
}

#[test]
#[ignore]
fn measure_dla_dimension() {
    for &step in &[0.1, 0.25, 1.0] {
        for &n in &[4_000usize, 20_000] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for seed in 1..=8 {
                let p = DlaParams {
                    min_step: step,
                    ..DlaParams::new(n)
                };
                let s = dla::grow(&p, seed).unwrap();
                a.push(dla::gyration_dimension(&s.discs, n / 10, n, 10));
                let rg = dla::radius_of_gyration(&s.discs);
                b.push(dla::mass_radius_dimension(&s.discs, 10.0, 0.5 * rg, 12));
            }
            let (ma, ea) = mean_se(&a);
            let (mb, eb) = mean_se(&b);
            println!(
                "DLA min_step={step} n={n} (8 seeds): D_Rg = {ma:.3} ± {ea:.3}, D_N(rho) = {mb:.3} ± {eb:.3}"
            );
        }
    }
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
    (m, sd / (v.len() as f64).sqrt())
}

#[test]
#[ignore]
fn measure_ballistic_density() {
    for &(n, w) in &[
        (1_000usize, None),
        (20_000, Some(100.0)),
        (20_000, Some(400.0)),
        (100_000, Some(1000.0)),
    ] {
        let mut p = BallisticParams::new(n);
        if let Some(w) = w {
            p.width = DepositWidth::Fixed(w);
        }
        let t = Instant::now();
        let s = ballistic::deposit(&p, 1).unwrap();
        let el = t.elapsed().as_secs_f64();
        let h = ballistic::mean_surface_height(&s);
        println!(
            "ballistic n={n} W={:.1}: {el:.3} s, H={h:.1}, ymax={:.1}, nu_box={:.4}, nu_bulk={:.4}, overlap={:.2e}",
            s.bbox.width(),
            s.bbox.ymax,
            s.volume_fraction(),
            ballistic::bulk_density(&s),
            s.max_overlap()
        );
        let prof: Vec<String> = (0..10)
            .map(|k| {
                format!(
                    "{:.3}",
                    ballistic::strip_density(&s, k as f64 * 0.1 * h, (k + 1) as f64 * 0.1 * h)
                )
            })
            .collect();
        println!("   profile in tenths of H: {}", prof.join(" "));
    }
    let cases = [
        (Radii::Mono(1.0), 100_000usize, 1000.0, 16u64),
        (Radii::Mono(1.0), 20_000, 200.0, 16),
        (Radii::Mono(1.0), 20_000, 50.0, 16),
        (Radii::Uniform { min: 0.8, max: 1.2 }, 20_000, 200.0, 16),
        (Radii::Uniform { min: 0.5, max: 1.5 }, 20_000, 200.0, 16),
    ];
    for (radii, n, w, seeds) in cases {
        let p = BallisticParams {
            radii,
            width: DepositWidth::Fixed(w),
            n,
        };
        let v: Vec<f64> = (1..=seeds)
            .map(|seed| ballistic::bulk_density(&ballistic::deposit(&p, seed).unwrap()))
            .collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        println!(
            "ballistic {radii:?} n={n} W={w}: nu_bulk = {m:.4} ± {:.4} (sd {sd:.4}, {seeds} seeds)",
            sd / (seeds as f64).sqrt()
        );
    }
}

/// Sizes for `measure_dla_growth`: env KNEADER_DLA_SIZES="1000,10000" (default 1e3, 1e4, 1e5).
fn dla_sizes() -> Vec<usize> {
    std::env::var("KNEADER_DLA_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![1_000, 10_000, 100_000])
}

#[test]
#[ignore]
fn measure_dla_slopes() {
    let n: usize = std::env::var("KNEADER_DLA_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let s = dla::grow(&DlaParams::new(n), 1).unwrap();
    let rg = dla::radius_of_gyration(&s.discs);
    let (cx, cy) = (s.discs[0].x, s.discs[0].y);
    let rhos: Vec<f64> = (0..30)
        .map(|k| 2.0 * (2.0 * rg / 2.0_f64).powf(k as f64 / 29.0))
        .collect();
    let ns = dla::mass_radius(&s.discs, cx, cy, &rhos);
    for k in 1..rhos.len() {
        let sl = ((ns[k] as f64).ln() - (ns[k - 1] as f64).ln()) / (rhos[k] / rhos[k - 1]).ln();
        println!(
            "rho={:8.2} (rho/Rg={:.3}) N={:7} local slope={sl:.3}",
            rhos[k],
            rhos[k] / rg,
            ns[k]
        );
    }
    // Gyration radius of the first k discs (the cluster when it had k discs).
    let ks: Vec<usize> = (0..12)
        .map(|i| (100.0 * (n as f64 / 100.0).powf(i as f64 / 11.0)).round() as usize)
        .collect();
    let pts: Vec<(f64, f64)> = ks
        .iter()
        .map(|&k| {
            (
                (dla::radius_of_gyration(&s.discs[..k])).ln(),
                (k as f64).ln(),
            )
        })
        .collect();
    for w in pts.windows(2) {
        println!(
            "Rg method: k={:.0} local D={:.3}",
            w[1].1.exp(),
            (w[1].1 - w[0].1) / (w[1].0 - w[0].0)
        );
    }
}

#[test]
#[ignore]
fn measure_dla_ensemble_slopes() {
    let n: usize = std::env::var("KNEADER_DLA_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let seeds: u64 = std::env::var("KNEADER_DLA_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let rhos: Vec<f64> = (0..16)
        .map(|k| 2.0 * 2.0_f64.powf(k as f64 / 2.0))
        .collect();
    let mut seed_ln = vec![0.0; rhos.len()];
    let mut box_ln = vec![0.0; rhos.len()];
    let mut rgs = 0.0;
    for seed in 1..=seeds {
        let s = dla::grow(&DlaParams::new(n), seed).unwrap();
        let rg = dla::radius_of_gyration(&s.discs);
        rgs += rg / seeds as f64;
        let (cx, cy) = (s.discs[0].x, s.discs[0].y);
        let ns = dla::mass_radius(&s.discs, cx, cy, &rhos);
        for k in 0..rhos.len() {
            seed_ln[k] += (ns[k].max(1) as f64).ln() / seeds as f64;
        }
        // Sandbox: average N around every disc within 0.25 Rg of the seed.
        let centres: Vec<_> = s
            .discs
            .iter()
            .filter(|d| ((d.x - cx).powi(2) + (d.y - cy).powi(2)).sqrt() < 0.25 * rg)
            .collect();
        let mut acc = vec![0.0; rhos.len()];
        for c in &centres {
            let ns = dla::mass_radius(&s.discs, c.x, c.y, &rhos);
            for k in 0..rhos.len() {
                acc[k] += ns[k] as f64 / centres.len() as f64;
            }
        }
        for k in 0..rhos.len() {
            box_ln[k] += acc[k].ln() / seeds as f64;
        }
    }
    println!("n={n}, seeds={seeds}, mean Rg={rgs:.1}");
    for k in 1..rhos.len() {
        let dl = (rhos[k] / rhos[k - 1]).ln();
        println!(
            "rho={:7.2} rho/Rg={:.3}  seed-centred slope={:.3}  sandbox slope={:.3}",
            rhos[k],
            rhos[k] / rgs,
            (seed_ln[k] - seed_ln[k - 1]) / dl,
            (box_ln[k] - box_ln[k - 1]) / dl
        );
    }
}

#[test]
#[ignore]
fn measure_dla_gyration_dimension() {
    let n: usize = std::env::var("KNEADER_DLA_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let seeds: u64 = std::env::var("KNEADER_DLA_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let step: f64 = std::env::var("KNEADER_DLA_STEP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.25);
    let mut all = Vec::new();
    let mut mr = Vec::new();
    for seed in 1..=seeds {
        let s = dla::grow(
            &DlaParams {
                min_step: step,
                ..DlaParams::new(n)
            },
            seed,
        )
        .unwrap();
        all.push(dla::gyration_dimension(&s.discs, n / 10, n, 10));
        let rg = dla::radius_of_gyration(&s.discs);
        mr.push(dla::mass_radius_dimension(&s.discs, 10.0, 0.5 * rg, 12));
    }
    let stat = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        (m, sd / (v.len() as f64).sqrt())
    };
    let (a, ea) = stat(&all);
    let (b, eb) = stat(&mr);
    println!(
        "min_step={step} n={n} seeds={seeds}: D(Rg(k), k in [n/10, n]) = {a:.3} ± {ea:.3};  D(N(rho) from seed, rho in [10, Rg/2]) = {b:.3} ± {eb:.3}"
    );
}

/// Pictures for notes/preparation.md (written to notes/figures/, PNGs to target/figures/).
#[test]
#[ignore]
fn measure_figures() {
    use kneader::plot::snapshot::{SnapshotOptions, write_png, write_svg};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let figs = root.join("notes/figures");
    let pngs = root.join("target/figures");
    std::fs::create_dir_all(&figs).unwrap();
    std::fs::create_dir_all(&pngs).unwrap();
    let b = ballistic::deposit(&BallisticParams::new(1000), 1).unwrap();
    let opts = SnapshotOptions {
        title: format!(
            "ballistic deposit, N = 1000, nu = {:.3}",
            b.volume_fraction()
        ),
        ..Default::default()
    };
    write_svg(&figs.join("ballistic_1000.svg"), &b.discs, &b.bbox, &opts).unwrap();
    write_png(&pngs.join("ballistic_1000.png"), &b.discs, &b.bbox, &opts).unwrap();
    let d = dla::grow(&DlaParams::new(1000), 1).unwrap();
    let opts = SnapshotOptions {
        title: format!("DLA cluster, N = 1000, nu = {:.3}", d.volume_fraction()),
        ..Default::default()
    };
    write_svg(&figs.join("dla_1000.svg"), &d.discs, &d.bbox, &opts).unwrap();
    write_png(&pngs.join("dla_1000.png"), &d.discs, &d.bbox, &opts).unwrap();
    // Coloured by sticking order (a per-disc value), to show the growth history.
    let d = dla::grow(&DlaParams::new(20_000), 1).unwrap();
    let order: Vec<f64> = (0..d.discs.len()).map(|k| k as f64).collect();
    let opts = SnapshotOptions {
        title: "DLA cluster, N = 20000, coloured by sticking order".into(),
        values: Some(order),
        value_label: "order".into(),
        size_px: 1000,
        ..Default::default()
    };
    write_png(&pngs.join("dla_20000_order.png"), &d.discs, &d.bbox, &opts).unwrap();
    write_svg(&pngs.join("dla_20000_order.svg"), &d.discs, &d.bbox, &opts).unwrap();
}
