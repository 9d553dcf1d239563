//! VTK output, read back with the real VTK library (Debian's python3-vtk9, installed by
//! `.ci/run`; `tests/vtk/check_vtk.py`): counts of points and cells, field names, positions,
//! radii and normal forces equal to kneader's own CSV to the bit, `.pvd` times on the steps;
//! `kneader vtk --state`; bad input; an interrupted experiment leaves nothing a resumed one
//! trusts; the movie is an animated PNG of the period after the transient.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn kneader(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) {
    let o = kneader(args);
    assert!(
        o.status.success(),
        "kneader {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A run whose results are written: exit 0, or 7 (a disc overlap above the budget: written, but
/// not to be trusted; the small coarse-step runs here are about the files, not the physics).
fn written(args: &[&str]) {
    let o = kneader(args);
    assert!(
        matches!(o.status.code(), Some(0) | Some(7)),
        "kneader {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A one-line error (exit 1) containing `needle`.
fn one_line_error(args: &[&str], needle: &str) {
    let o = kneader(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "kneader {args:?}: {err}");
    let last = err.trim().lines().last().unwrap_or("");
    assert!(last.starts_with("kneader: error: "), "{args:?}: {err}");
    assert!(last.contains(needle), "{args:?}: '{last}' lacks '{needle}'");
    assert!(!err.contains("panicked"), "{err}");
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneader-vtk-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Is VTK for Python installed? Prints why not.
fn have_vtk() -> bool {
    let ok = Command::new("/usr/bin/python3")
        .args(["-c", "import vtk"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        eprintln!(
            "SKIPPED: /usr/bin/python3 cannot import vtk (install python3-vtk9; .ci/run does)"
        );
    }
    ok
}

/// Run the checker; panics with its output on failure.
fn check(pvd: &Path, state: &str, extra: &[&str]) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/vtk/check_vtk.py");
    let o = Command::new("/usr/bin/python3")
        .arg(&script)
        .arg(pvd)
        .arg(state)
        .args(extra)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success() && out.contains("PASS"),
        "check_vtk {pvd:?} {state}: {out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    eprint!("{out}");
    out
}

/// A small prepared sample (coarse steps: seconds).
fn prepare(dir: &Path, kind: &str) -> PathBuf {
    let p = dir.join(format!("prep-{kind}"));
    ok(&[
        "prepare",
        "--kind",
        kind,
        "--n",
        "30",
        "--r-min",
        "0.9",
        "--r-max",
        "1.1",
        "--dt",
        "2e-3",
        "--tol",
        "1e-3",
        "--quiet",
        "--out",
        s(&p),
    ]);
    p
}

#[test]
fn knead_frames_read_back_in_vtk_equal_the_csv() {
    if !have_vtk() {
        return;
    }
    let d = scratch("knead");
    for kind in ["ballistic", "dla"] {
        let p = prepare(&d, kind);
        let k = d.join(format!("knead-{kind}"));
        written(&[
            "knead",
            "--init",
            s(&p),
            "--periods",
            "1",
            "--dt",
            "2e-3",
            "--tol",
            "1e-3",
            "--vtk-every",
            "7",
            "--quiet",
            "--out",
            s(&k),
        ]);
        // Writing VTK does not change the run: the same bits without it.
        let plain = d.join(format!("plain-{kind}"));
        written(&[
            "knead",
            "--init",
            s(&p),
            "--periods",
            "1",
            "--dt",
            "2e-3",
            "--tol",
            "1e-3",
            "--quiet",
            "--out",
            s(&plain),
        ]);
        for f in [
            "series.csv",
            "state.csv",
            "contacts.csv",
            "cycle1/contacts.csv",
        ] {
            assert_eq!(
                std::fs::read(k.join(f)).unwrap(),
                std::fs::read(plain.join(f)).unwrap(),
                "{kind}: {f} differs with --vtk-every"
            );
        }
        // The last frame is the final state (state.csv, box.csv, contacts.csv).
        let out = check(
            &k.join("vtk/packing.pvd"),
            s(&k),
            &["--every", "7", "--grid", "1"],
        );
        assert!(out.contains("normal force (raw and in F_c)"), "{out}");
        // A saved state through `kneader vtk`.
        let v = d.join(format!("vtk-{kind}"));
        ok(&[
            "vtk",
            "--state",
            s(&k.join("cycle1")),
            "--out",
            s(&v),
            "--time",
            "1.44",
        ]);
        check(&v.join("packing.pvd"), s(&k.join("cycle1")), &[]);
        // The prepared (compacted) state has its forces too; the raw sample has none.
        let v = d.join(format!("vtk-prep-{kind}"));
        ok(&["vtk", "--state", s(&p), "--out", s(&v)]);
        check(&v.join("packing.pvd"), s(&p), &[]);
        let v = d.join(format!("vtk-raw-{kind}"));
        ok(&["vtk", "--state", s(&p.join("initial")), "--out", s(&v)]);
        let out = check(&v.join("packing.pvd"), s(&p.join("initial")), &[]);
        assert!(out.contains("contacts: 0 line cells"), "{out}");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// A scene with walls but no box: gravity, cohesion, friction, rolling resistance.
const SCENE: &str = r#"
gravity = [0.0, -1.0]
[time]
dt = 1e-2
steps = 40
[material]
mu = 0.4
mu_roll = 0.05
cohesion = 0.5
cohesion_range = 1e-3
[wall_material]
mu = 0.3
[[wall]]
point = [0.0, 0.0]
normal = [0.0, 1.0]
[[wall]]
point = [0.0, 0.0]
normal = [1.0, 0.0]
[[wall]]
point = [9.0, 0.0]
normal = [-1.0, 0.2]
[solver]
tol = 1e-8
"#;

#[test]
fn run_frames_have_the_series_times() {
    if !have_vtk() {
        return;
    }
    let d = scratch("run");
    let mut scene = SCENE.to_string();
    for k in 0..12 {
        let (x, y) = (1.0 + 2.05 * (k % 4) as f64, 1.0 + 2.1 * (k / 4) as f64);
        scene.push_str(&format!(
            "[[disc]]\nx = {x}\ny = {y}\nr = {}\nvx = {}\n",
            0.9 + 0.02 * (k % 5) as f64,
            0.1 * (k % 3) as f64 - 0.1
        ));
    }
    let f = d.join("scene.toml");
    std::fs::write(&f, scene).unwrap();
    let out = d.join("out");
    ok(&[
        "run",
        "--scene",
        s(&f),
        "--vtk-every",
        "3",
        "--quiet",
        "--out",
        s(&out),
    ]);
    let o = check(
        &out.join("vtk/packing.pvd"),
        s(&out),
        &["--every", "3", "--series", s(&out.join("series.csv"))],
    );
    assert!(
        o.contains("equal series.csv t at every written step"),
        "{o}"
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn bad_input_is_a_one_line_error_before_any_step() {
    let d = scratch("bad");
    let p = prepare(&d, "ballistic");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/column20.toml");
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("out");
    let o = d.join("o");
    let nothing = d.join("nothing");
    let knead = [
        "knead",
        "--init",
        s(&p),
        "--periods",
        "1",
        "--dt",
        "2e-3",
        "--quiet",
    ];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            [&knead[..], &["--vtk-every", "0", "--out", s(&o)]].concat(),
            "--vtk-every must be at least 1",
        ),
        (
            vec![
                "run",
                "--scene",
                s(&scene),
                "--vtk-every",
                "0",
                "--out",
                s(&o),
            ],
            "--vtk-every must be at least 1",
        ),
        (
            vec![
                "experiment",
                "--preset",
                "tiny",
                "--vtk-every",
                "0",
                "--out",
                s(&o),
            ],
            "--vtk-every must be at least 1",
        ),
        (
            vec![
                "experiment",
                "--preset",
                "limit",
                "--vtk-every",
                "5",
                "--out",
                s(&o),
            ],
            "--vtk-every",
        ),
        (
            vec![
                "experiment",
                "--preset",
                "tiny",
                "--movie",
                "--slurm",
                s(&o),
                "--out",
                s(&o),
            ],
            "not passed on to Slurm",
        ),
        (
            [&knead[..], &["--vtk-every", "5", "--out", s(&under_file)]].concat(),
            "cannot create",
        ),
        (
            vec![
                "run",
                "--scene",
                s(&scene),
                "--vtk-every",
                "5",
                "--out",
                s(&under_file),
            ],
            "cannot create",
        ),
        (
            vec!["vtk", "--state", s(&p), "--out", s(&under_file)],
            "cannot create",
        ),
        (
            vec!["vtk", "--state", s(&nothing), "--out", s(&o)],
            "state.csv",
        ),
        (
            [&knead[..], &["--movie", "--out", s(&o)]].concat(),
            "--movie",
        ),
    ];
    let t = Instant::now();
    for (args, needle) in &cases {
        one_line_error(args, needle);
    }
    assert!(!o.exists(), "a failed command left {o:?}");
    // All refused before stepping: the knead cases would take seconds each otherwise.
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    std::fs::remove_dir_all(&d).ok();
}

/// The `.partial` directories of unfinished runs.
fn partial_runs(runs: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(runs)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .unwrap()
                        .to_string_lossy()
                        .contains(".partial-")
                })
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn interrupted_experiment_leaves_nothing_a_resumed_one_trusts() {
    let d = scratch("interrupt");
    let out = d.join("exp");
    let args = [
        "experiment",
        "--preset",
        "tiny",
        "--threads",
        "1",
        "--vtk-every",
        "25",
        "--movie",
        "--quiet",
        "--out",
        s(&out),
    ];
    let mut child = Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it while the first run is writing VTK frames into its partial directory.
    let t = Instant::now();
    let runs = out.join("runs");
    let killed_in = loop {
        let frames = partial_runs(&runs)
            .iter()
            .filter_map(|p| std::fs::read_dir(p.join("vtk")).ok())
            .map(|rd| rd.count())
            .sum::<usize>();
        if frames >= 6 {
            child.kill().unwrap();
            child.wait().unwrap();
            break partial_runs(&runs);
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the experiment finished before it could be interrupted"
        );
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no VTK frames appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(killed_in.len(), 1, "{killed_in:?}");
    let name = killed_in[0]
        .file_name()
        .unwrap()
        .to_string_lossy()
        .to_string();
    let id = name
        .trim_start_matches('.')
        .split(".partial-")
        .next()
        .unwrap()
        .to_string();
    assert!(
        !runs.join(&id).exists(),
        "the interrupted run {id} has a final directory"
    );
    // Resume: the interrupted run is computed again from scratch (its partial directory is
    // not read but removed, its writer being dead), every run gets a complete VTK series.
    ok(&args);
    for e in std::fs::read_dir(&runs).unwrap() {
        let p = e.unwrap().path();
        let n = p.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            !n.starts_with('.'),
            "{n} is left in runs/ (the killed run's partial directory was {name})"
        );
        assert!(p.join("run.toml").is_file(), "{p:?}");
        assert!(p.join("vtk/packing.pvd").is_file(), "{p:?}");
        assert!(p.join("cycle1/contacts.csv").is_file(), "{p:?}");
        if have_vtk() {
            check(
                &p.join("vtk/packing.pvd"),
                "-",
                &["--every", "25", "--grid", "1"],
            );
        }
        // The movie only for run 0 of each preparation.
        assert_eq!(p.join("movie.png").is_file(), n.ends_with("-r000"), "{n}");
    }
    for prep in ["ballistic", "dla"] {
        let m = out.join(format!("figures/movie_{prep}_nu0.42.png"));
        assert!(m.is_file(), "{m:?}");
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn movie_is_an_animated_png_of_the_second_period() {
    let d = scratch("movie");
    let p = prepare(&d, "ballistic");
    let k = d.join("k");
    written(&[
        "knead",
        "--init",
        s(&p),
        "--periods",
        "2",
        "--dt",
        "2e-3",
        "--tol",
        "1e-3",
        "--movie",
        "--quiet",
        "--out",
        s(&k),
    ]);
    let file = std::fs::File::open(k.join("movie.png")).unwrap();
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut r = dec.read_info().unwrap();
    let info = r.info();
    let actl = info.animation_control().expect("an APNG");
    // T = 1.44 at dt 2e-3: S = 720 steps per period, a frame every 720 / 100 = 7 steps of
    // [T, 2T]: steps 720, 727, ..., 1434 → 103 frames.
    assert_eq!(actl.num_frames, 103);
    assert_eq!(actl.num_plays, 0, "loops");
    let (w, h) = (info.width as usize, info.height as usize);
    let mut buf = vec![0u8; r.output_buffer_size()];
    let mut reds = Vec::new();
    for _ in 0..actl.num_frames {
        let f = r.next_frame(&mut buf).unwrap();
        assert_eq!((f.width as usize, f.height as usize), (w, h));
        // Compressive contacts are drawn red: count clearly red pixels of the frame.
        reds.push(
            buf[..f.buffer_size()]
                .chunks_exact(3)
                .filter(|p| p[0] > 150 && p[1] < 80 && p[2] < 90)
                .count(),
        );
    }
    assert!(
        reds.iter().any(|&n| n > 50),
        "no force chains drawn: {reds:?}"
    );
    std::fs::remove_dir_all(&d).ok();
}
