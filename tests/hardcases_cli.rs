//! `kneader hardcases`: outputs, columns, bad input.

use std::process::Command;

fn kneader() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kneader"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn writes_csv_and_markdown_with_the_documented_columns() {
    let out = std::env::temp_dir().join(format!("kneader-hardcases-cli-{}", std::process::id()));
    let o = kneader()
        .args([
            "hardcases",
            "--size",
            "small",
            "--solvers",
            "nsgs",
            "--only",
            "chain_hold,far_roll",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("hardcases.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "case,solver,passed,check_value,check_target,check_tol,steps,iterations_mean,iterations_max,residual_max,max_penetration,energy_drift,time_s,converged,max_iter,numerical_failure,infeasible,stalled"
    ));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4, "{csv}"); // chain_hold + far_roll/{1e6,1e9,1e12}
    assert!(rows[0].starts_with("chain_hold,nsgs,true,"));
    assert!(
        rows.iter()
            .any(|r| r.starts_with("far_roll/1e12,nsgs,false,"))
    );
    let md = std::fs::read_to_string(out.join("hardcases.md")).unwrap();
    assert!(md.contains("| far_roll/1e12 | nsgs | **FAIL** |"), "{md}");
    assert!(md.contains("3 of 4 runs passed"));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_input_is_one_line_and_non_zero() {
    let out = std::env::temp_dir().join(format!("kneader-hardcases-bad-{}", std::process::id()));
    let o = kneader()
        .args(["hardcases", "--solvers", "gauss", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("unknown solver 'gauss'"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    let o = kneader()
        .args(["hardcases", "--cases", "no/such/dir", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/dir"));
    assert!(!out.exists());
}
