//! The module import graph of src/ has no circle and nothing outside src/cli/ and main.rs uses
//! `crate::cli` (issue 12), checked by `notes/scripts/module_graph.py`.

use std::process::Command;

#[test]
fn no_module_circle_and_cli_only_used_by_main() {
    let root = env!("CARGO_MANIFEST_DIR");
    let o = match Command::new("python3")
        .arg(format!("{root}/notes/scripts/module_graph.py"))
        .arg(format!("{root}/src"))
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            println!("skipped: python3 cannot be run here ({e})");
            return;
        }
    };
    let out = String::from_utf8_lossy(&o.stdout);
    println!("{out}");
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("module circles (file level): none"), "{out}");
    assert!(out.contains("top-level module circles: none"), "{out}");
}
