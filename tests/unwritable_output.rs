//! Disk full and read-only output (issue 18): `kneader record` and `kneader prepare` writing
//! into a small tmpfs that fills up, or that is remounted read-only, must fail with a one-line
//! error (exit 1, not a panic or an abort), leave no output directory that looks finished,
//! and leave the earlier results in the same folder byte for byte.
//!
//! The test mounts its own tmpfs (`mount -t tmpfs -o size=...`; root with CAP_SYS_ADMIN, as
//! on the development machine and in CI). Where mounting is not permitted it says so and
//! skips: as root a chmod-read-only folder is still writable, so there is no fallback.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A tmpfs mounted for the test, unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(name: &str, size: &str) -> Option<Tmpfs> {
        let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("tmpfs-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let st = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&d)
            .output();
        match st {
            Ok(o) if o.status.success() => Some(Tmpfs(d)),
            Ok(o) => {
                eprintln!(
                    "SKIP: cannot mount a tmpfs ({}): {}",
                    o.status,
                    String::from_utf8_lossy(&o.stderr).trim()
                );
                None
            }
            Err(e) => {
                eprintln!("SKIP: cannot run mount: {e}");
                None
            }
        }
    }

    fn remount_read_only(&self) {
        let st = Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(&self.0)
            .status()
            .unwrap();
        assert!(st.success(), "remount read-only");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir(&self.0);
    }
}

fn kneader(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(args)
        .output()
        .expect("spawn kneader")
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// The failure is one line from `kneader: error:` naming the cause, with exit status 1.
fn assert_one_line_failure(o: &std::process::Output, cause: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "exit status {} ({err})", o.status);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("kneader: error:"))
        .collect();
    assert_eq!(lines.len(), 1, "stderr: {err}");
    assert!(
        lines[0].contains(cause),
        "error does not say '{cause}': {}",
        lines[0]
    );
    assert!(!err.contains("panicked"), "{err}");
}

fn record_args<'a>(scene: &'a str, every: &'a str, out: &'a str) -> Vec<&'a str> {
    vec!["record", "--scene", scene, "--every", every, "--out", out]
}

#[test]
fn full_disk_gives_one_line_and_keeps_earlier_results() {
    let Some(fs) = Tmpfs::mount("full", "1m") else {
        return;
    };
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/box_compaction.toml");
    let first = fs.0.join("first");
    let first_s = first.display().to_string();
    // An earlier result that fits (~19 problem files, ~0.5 MB).
    let o = kneader(&record_args(scene, "250", &first_s));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = snapshot(&first);

    // A new result that does not fit (every step: ~4.7 MB), into another folder...
    let second = fs.0.join("second");
    let o = kneader(&record_args(scene, "2", &second.display().to_string()));
    assert_one_line_failure(&o, "No space left on device");
    assert!(
        !second.exists(),
        "a failed record left {}",
        second.display()
    );
    assert_eq!(snapshot(&first), before, "earlier result changed");
    // ...and replacing the earlier result in place: it stays as it was.
    let o = kneader(&record_args(scene, "2", &first_s));
    assert_one_line_failure(&o, "No space left on device");
    assert_eq!(
        snapshot(&first),
        before,
        "earlier result changed by a failed replace"
    );
    // The partial directories were removed, so the space is free again.
    let left: Vec<_> = std::fs::read_dir(&fs.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("first")], "{left:?}");
}

#[test]
fn read_only_folder_gives_one_line_and_keeps_earlier_results() {
    let Some(fs) = Tmpfs::mount("ro", "8m") else {
        return;
    };
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/column20.toml");
    let first = fs.0.join("first");
    let o = kneader(&record_args(scene, "100", &first.display().to_string()));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = snapshot(&first);
    fs.remount_read_only();
    let o = kneader(&record_args(scene, "50", &first.display().to_string()));
    assert_one_line_failure(&o, "Read-only file system");
    let o = kneader(&[
        "prepare",
        "--kind",
        "ballistic",
        "--n",
        "20",
        "--out",
        &fs.0.join("prep").display().to_string(),
    ]);
    assert_one_line_failure(&o, "Read-only file system");
    assert_eq!(snapshot(&first), before, "earlier result changed");
}
