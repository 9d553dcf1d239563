//! The module import graphs of src/ and of the solver crate's solvers/src/ have no circle, and
//! nothing outside src/cli/ and main.rs uses `crate::cli` (issues 12 and 38), checked by
//! `notes/scripts/module_graph.py`.

use std::process::Command;

/// The script's report on the crate at `src` (relative to the repository), asserted circle-free;
/// `None` when python3 cannot be run here.
fn check(src: &str) -> Option<String> {
    let root = env!("CARGO_MANIFEST_DIR");
    let o = match Command::new("python3")
        .arg(format!("{root}/notes/scripts/module_graph.py"))
        .arg(format!("{root}/{src}"))
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            println!("skipped: python3 cannot be run here ({e})");
            return None;
        }
    };
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    println!("{src}: {out}");
    assert!(
        o.status.success(),
        "{src}: {out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("module circles (file level): none"), "{out}");
    assert!(out.contains("top-level module circles: none"), "{out}");
    Some(out)
}

#[test]
fn no_module_circle_and_cli_only_used_by_main() {
    check("src");
}

#[test]
fn no_module_circle_in_the_solver_crate() {
    if let Some(out) = check("solvers/src") {
        // The graph really covers the solver crate (its modules, not an empty directory).
        let modules: usize = out
            .split_whitespace()
            .next()
            .and_then(|n| n.parse().ok())
            .unwrap_or(0);
        assert!(modules >= 20, "{out}");
    }
}
