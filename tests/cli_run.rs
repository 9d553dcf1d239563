//! `kneader run`: a good scene writes series.csv / final.csv with the contract's columns; bad
//! scenes give a one-line error naming the key or disc, a non-zero exit and no output dir.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneader-cli-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(scene: &Path, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(["run", "--quiet", "--scene"])
        .arg(scene)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

const GOOD: &str = r#"
gravity = [0.0, -1.0]
[time]
dt = 1e-3
steps = 50
[material]
mu = 0.3
mu_roll = 0.2
cohesion = 0.0
cohesion_range = 1e-4
[wall_material]
mu = 0.3
[[wall]]
point = [0.0, 0.0]
normal = [0.0, 1.0]
velocity = [0.0, 0.0]
[box]
xmin = -10.0
xmax = 10.0
ymin = 0.0
ymax = 10.0
[[disc]]
x = 0.0
y = 1.0
r = 1.0
[[disc]]
x = 0.0
y = 3.0
r = 1.0
vx = 0.1
[solver]
kind = "nsgs"
tol = 1e-10
max_iter = 10000
"#;

#[test]
fn good_scene_writes_series_and_final() {
    let d = tmp("good");
    let scene = d.join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let out = d.join("out");
    let o = run(&scene, &out);
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = series.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "step",
        "t",
        "kinetic_energy",
        "contacts",
        "iterations",
        "residual",
        "status",
    ] {
        assert!(header.contains(&col), "missing column {col}: {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 50);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    assert_eq!(rows[49][col("step")], "50");
    assert_eq!(rows[49][col("t")].parse::<f64>().unwrap(), 0.05);
    assert!(rows.iter().all(|r| r[col("status")] == "converged"));
    // Floor (2 contacts: the lower disc with the extra wall and the box bottom) + the pair.
    assert_eq!(rows[0][col("contacts")], "3");
    // σ_y of the box: the bottom wall shares the weight with the extra floor wall.
    let sy: f64 = rows[49][col("sigma_y")].parse().unwrap();
    assert!(sy > 0.0, "sigma_y {sy}");
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let mut fl = fin.lines();
    assert_eq!(fl.next().unwrap(), "id,x,y,theta,vx,vy,omega,r");
    let d0: Vec<f64> = fl
        .next()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(d0[0], 0.0);
    assert!(
        (d0[2] - 1.0).abs() < 1e-12,
        "disc 0 stays on the floor: y = {}",
        d0[2]
    );
    assert!(out.join("summary.md").exists() && out.join("scene.toml").exists());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn bad_scenes_fail_on_one_line_without_output() {
    let cases: &[(&str, String, &str)] = &[
        (
            "unknown-key",
            GOOD.replace("mu_roll = 0.2", "mu_rol = 0.2"),
            "unknown field `mu_rol`",
        ),
        (
            "missing-dt",
            GOOD.replace("dt = 1e-3\n", ""),
            "missing field `dt`",
        ),
        (
            "negative-radius",
            GOOD.replace("y = 3.0\nr = 1.0", "y = 3.0\nr = -1.0"),
            "disc 1: radius -1 must be positive",
        ),
        (
            "zero-dt",
            GOOD.replace("dt = 1e-3", "dt = 0.0"),
            "time.dt: 0 must be positive",
        ),
        (
            "nan",
            GOOD.replace("vx = 0.1", "vx = nan"),
            "disc 1: vx = NaN must be finite",
        ),
        (
            "overlap-disc",
            GOOD.replace("y = 3.0", "y = 2.5"),
            "discs 0 and 1 overlap",
        ),
        (
            "overlap-wall",
            GOOD.replace("y = 1.0\nr = 1.0", "y = 0.5\nr = 1.0"),
            "disc 0 overlaps wall 0",
        ),
        (
            "bad-solver",
            GOOD.replace("kind = \"nsgs\"", "kind = \"magic\""),
            "unknown solver 'magic'",
        ),
        ("bad-tol", GOOD.replace("tol = 1e-10", "tol = -1.0"), "tol"),
        (
            "bad-type",
            GOOD.replace("steps = 50", "steps = \"many\""),
            "steps",
        ),
    ];
    for (name, text, expect) in cases {
        let d = tmp(name);
        let scene = d.join("scene.toml");
        std::fs::write(&scene, text).unwrap();
        let out = d.join("out");
        let o = run(&scene, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: should fail");
        assert_eq!(o.status.code(), Some(1), "{name}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{name}: not one line: {err}"
        );
        assert!(err.contains(expect), "{name}: {err}");
        assert!(err.contains("scene.toml"), "{name}: names the file: {err}");
        assert!(!out.exists(), "{name}: output dir written");
        // No temporary sibling left behind either.
        let leftovers: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name() != "scene.toml")
            .collect();
        assert!(leftovers.is_empty(), "{name}: leftovers {leftovers:?}");
        std::fs::remove_dir_all(&d).ok();
    }
    // A missing scene file.
    let d = tmp("missing");
    let o = run(&d.join("nope.toml"), &d.join("out"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.toml"));
    assert!(!d.join("out").exists());
}

#[test]
fn example_scenes_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s =
                kneader::scene::Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(s.steps > 0 && !s.world.discs.is_empty(), "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 4, "{n} scenes");
}
