//! Running the `kneader` binary from integration tests.
#![allow(dead_code)] // each test file uses part of it

use std::process::{Command, Output};

/// Run `kneader ARGS` and return what it did.
pub fn kneader(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(args)
        .output()
        .expect("run kneader")
}

/// Run `kneader ARGS`, which must succeed (its stderr in the panic message otherwise).
pub fn kneader_ok(args: &[&str]) -> Output {
    let o = kneader(args);
    assert!(
        o.status.success(),
        "kneader {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Run `kneader ARGS`, which must fail; its stderr.
pub fn kneader_err(args: &[&str]) -> String {
    let o = kneader(args);
    assert!(!o.status.success(), "kneader {args:?} should fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh scratch directory `NAME-PID` under cargo's target tmpdir (emptied if it exists).
pub fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
