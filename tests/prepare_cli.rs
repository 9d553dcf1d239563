//! `kneader prepare`: outputs, target ν, overlaps, determinism, bad input (exit non-zero with a
//! one-line message).

use std::path::{Path, PathBuf};
use std::process::Command;

fn kneader(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(args)
        .output()
        .expect("run kneader")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneader-prepare-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

/// Rows of a CSV file as numbers, with its header.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn check_run(kind: &str, n: usize, seed: &str) -> PathBuf {
    let out = tmp(&format!("{kind}-{seed}"));
    let o = kneader(&[
        "prepare",
        "--kind",
        kind,
        "--n",
        &n.to_string(),
        "--nu",
        "0.42",
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "state.csv",
        "box.csv",
        "compaction.csv",
        "before.svg",
        "before.png",
        "after.svg",
        "after.png",
        "compaction.svg",
        "summary.md",
        "initial/state.csv",
        "initial/box.csv",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let (h, discs) = table(&out.join("state.csv"));
    assert_eq!(h, ["id", "x", "y", "theta", "vx", "vy", "omega", "r"]);
    assert_eq!(discs.len(), n);
    let (h, b) = table(&out.join("box.csv"));
    assert_eq!(h, ["xmin", "xmax", "ymin", "ymax"]);
    let (lx, ly) = (b[0][1] - b[0][0], b[0][3] - b[0][2]);
    let area: f64 = discs
        .iter()
        .map(|d| std::f64::consts::PI * d[7] * d[7])
        .sum();
    let nu = area / (lx * ly);
    assert!((nu - 0.42).abs() <= 0.005 * 0.42, "nu = {nu}");
    if kind == "ballistic" {
        assert!(
            ((lx / ly).ln() - 0.72).abs() < 1e-9,
            "kneading rectangle: L_x/L_y = {}",
            lx / ly
        );
    } else {
        assert!((lx - ly).abs() < 1e-9 * lx, "square box");
    }
    // Overlaps within the documented tolerance (1e-3 r, --max-overlap default).
    let mut worst = 0.0_f64;
    for i in 0..n {
        let (x, y, r) = (discs[i][1], discs[i][2], discs[i][7]);
        worst = worst
            .max(b[0][0] - (x - r))
            .max(x + r - b[0][1])
            .max(b[0][2] - (y - r))
            .max(y + r - b[0][3]);
        for j in i + 1..n {
            let d = ((x - discs[j][1]).powi(2) + (y - discs[j][2]).powi(2)).sqrt();
            worst = worst.max(r + discs[j][7] - d);
        }
    }
    assert!(worst <= 1e-3, "overlap {worst}");
    let (h, rows) = table(&out.join("compaction.csv"));
    assert_eq!(&h[..6], ["t", "nu", "lx", "ly", "sigma_xx", "sigma_yy"]);
    assert!(rows.len() >= 3);
    assert!(
        rows.windows(2)
            .all(|w| w[1][0] > w[0][0] && w[1][1] > w[0][1]),
        "t and nu increase"
    );
    let last = rows.last().unwrap();
    assert!(
        last[0] < 0.0 && last[1] < 0.42 && last[1] > 0.41,
        "last row t = {}, nu = {}",
        last[0],
        last[1]
    );
    out
}

#[test]
fn ballistic_and_dla_runs() {
    let a = check_run("ballistic", 120, "3");
    let b = check_run("ballistic", 120, "3");
    for f in ["state.csv", "box.csv", "compaction.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between two runs with the same seed");
    }
    let d = check_run("dla", 120, "4");
    for p in [a, b, d] {
        std::fs::remove_dir_all(p).ok();
    }
}

#[test]
fn bad_input_fails_with_a_message() {
    let out = tmp("bad");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--kind", "ballistic", "--n", "1"], "at least 2"),
        (vec!["--kind", "dla", "--n", "0"], "at least 2"),
        (
            vec!["--kind", "sphere", "--n", "100"],
            "invalid value 'sphere'",
        ),
        (vec!["--kind", "ballistic", "--nu", "0.9"], "--nu 0.9"),
        (vec!["--kind", "dla", "--nu", "-0.1"], "--nu -0.1"),
        (
            vec!["--kind", "dla", "--nu", "0.05", "--n", "300"],
            "nothing to compact",
        ),
        (
            vec!["--kind", "ballistic", "--nu", "0.5"],
            "give --amplitude",
        ),
        (
            vec!["--kind", "ballistic", "--r-min", "-1", "--r-max", "1"],
            "invalid radii",
        ),
        (vec!["--kind", "dla", "--width", "50"], "ballistic only"),
    ] {
        let mut full = vec!["prepare", "--out", o, "--quiet"];
        full.extend(args.iter().copied());
        let r = kneader(&full);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{args:?} succeeded");
        assert!(
            err.contains(needle),
            "{args:?}: stderr '{err}' lacks '{needle}'"
        );
        assert!(!out.exists(), "{args:?} wrote output");
    }
}
