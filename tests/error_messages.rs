//! Errors name what was wrong on one line and give their cause once (a thiserror message that
//! also printed its `source` showed the cause twice under the CLI's error chain).

mod common;

use common::kneader_err as stderr_of;

#[test]
fn a_missing_file_is_one_line_with_its_cause_once() {
    let missing = std::env::temp_dir().join(format!("kneader_missing_{}", std::process::id()));
    let m = missing.to_str().unwrap();
    let out = std::env::temp_dir().join(format!("kneader_missing_out_{}", std::process::id()));
    let o = out.to_str().unwrap();
    for args in [
        vec!["knead", "--init", m, "--out", o],
        vec!["hardcases", "--cases", m, "--out", o],
        vec!["run", "--scene", m, "--out", o],
    ] {
        let e = stderr_of(&args);
        assert_eq!(e.trim().lines().count(), 1, "{args:?}: {e}");
        assert!(e.contains(m), "{args:?} names the path: {e}");
        assert_eq!(
            e.matches("No such file or directory").count(),
            1,
            "{args:?}: the cause once: {e}"
        );
    }
}
