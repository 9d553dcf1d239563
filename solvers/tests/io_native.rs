//! Native `kneader-ccp` format: bit-identical round trips and refusal of malformed files.

mod io_common;

use ccp_solvers::io::{
    Format, IoError, Meta, read_native, read_native_file, read_problem_file, write_native,
    write_native_file,
};
use ccp_solvers::{Ccp, ContactLaw, DelassusOp, Operator, Rows};
use io_common::{Mix, random_problem, scratch};

fn write(p: &Ccp, m: &Meta) -> String {
    let mut buf = Vec::new();
    write_native(&mut buf, p, m).expect("write");
    String::from_utf8(buf).expect("utf8")
}

fn read(s: &str) -> Result<(Ccp, Meta), IoError> {
    read_native(s.as_bytes())
}

/// Every f64 of a problem, in a fixed order, as bits (PartialEq alone would let −0 = +0 pass).
fn bits(p: &Ccp) -> Vec<u64> {
    let mut v: Vec<f64> = p
        .laws
        .iter()
        .flat_map(|l| [l.mu, l.mu_r, l.cohesion])
        .collect();
    match &p.op {
        Operator::Jacobian(j) => {
            v.extend(&j.inv_mass);
            v.extend(&j.v_free);
            v.extend(j.jac.iter().flatten().flatten());
            v.extend(j.b.iter().flatten());
        }
        Operator::Delassus(d) => {
            v.extend(d.blocks.iter().flatten().flatten());
            v.extend(d.q.iter().flatten());
        }
    }
    v.into_iter().map(f64::to_bits).collect()
}

fn meta() -> Meta {
    Meta {
        step: Some(120),
        t: Some(0.1 + 0.2),
        dt: Some(1e-3),
        source: Some("scenes/knead small.toml".into()),
        extra: vec![
            ("seed".into(), "42".into()),
            ("solver".into(), "nsgs tol=1e-10".into()),
        ],
    }
}

/// Awkward values: shortest round-trip formatting must keep every bit.
fn awkward(p: &mut Ccp) {
    let Operator::Jacobian(j) = &mut p.op else {
        panic!()
    };
    j.v_free[3] = -0.0;
    j.v_free[4] = 5e-324; // smallest subnormal
    j.v_free[5] = 1.7976931348623157e308;
    j.b[0][0] = 0.1 + 0.2;
    j.b[1][0] = -1.0 / 3.0;
}

#[test]
fn jacobian_form_round_trips_bit_for_bit() {
    for (seed, mix, coh) in [
        (1, Mix::Planar, false),
        (2, Mix::Rolling, true),
        (3, Mix::AllNTR, true),
    ] {
        let mut p = random_problem(seed, 9, 14, mix, coh);
        awkward(&mut p);
        let m = meta();
        let text = write(&p, &m);
        let (q, mq) = read(&text).expect("read back");
        assert_eq!(q, p);
        assert_eq!(bits(&q), bits(&p));
        assert_eq!(mq, m);
        assert_eq!(write(&q, &mq), text, "rewrite is byte-identical");
    }
}

#[test]
fn packings_and_their_delassus_form_round_trip() {
    use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
    let p = random_ccp(
        9,
        RandomCcpOptions {
            mixed_rows: true,
            cohesion: 0.03,
            ..RandomCcpOptions::packing(6, 5)
        },
    );
    for q in [p.clone(), p.to_delassus()] {
        let text = write(&q, &Meta::default());
        let (back, _) = read(&text).expect("read back");
        assert_eq!(bits(&back), bits(&q));
        assert_eq!(back, q);
    }
}

fn delassus_problem() -> Ccp {
    // Three contacts, rows N / NR / NTR, a symmetric W with one coupling pair, cohesion on one.
    let laws = vec![
        ContactLaw {
            rows: Rows::N,
            mu: 0.0,
            mu_r: 0.0,
            cohesion: 0.25,
            cap: f64::INFINITY,
        },
        ContactLaw {
            rows: Rows::NR,
            mu: 0.0,
            mu_r: 0.05,
            cohesion: 0.0,
            cap: f64::INFINITY,
        },
        ContactLaw {
            rows: Rows::NTR,
            mu: 0.3,
            mu_r: 0.02,
            cohesion: 0.0,
            cap: f64::INFINITY,
        },
    ];
    let c = [[0.1, -0.2, 0.03], [0.0, 1.0 / 3.0, -0.0], [0.7, 0.0, 1e-17]];
    let ct = [
        [c[0][0], c[1][0], c[2][0]],
        [c[0][1], c[1][1], c[2][1]],
        [c[0][2], c[1][2], c[2][2]],
    ];
    let d = DelassusOp {
        row_ptr: vec![0, 1, 3, 5],
        cols: vec![0, 1, 2, 1, 2],
        blocks: vec![
            [[2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            [[1.5, 0.1, 0.2], [0.1, 4.0, 0.3], [0.2, 0.3, 9.0]],
            c,
            ct,
            [[2.5, 0.4, -0.6], [0.4, 7.0, 0.5], [-0.6, 0.5, 11.0]],
        ],
        q: vec![[-0.1, 0.0, 0.0], [0.2, 0.0, -0.3], [-0.05, 0.01, 0.02]],
    };
    let p = Ccp {
        laws,
        op: Operator::Delassus(d),
    };
    p.validate().expect("valid");
    p
}

#[test]
fn delassus_form_round_trips_bit_for_bit() {
    let p = delassus_problem();
    let text = write(&p, &Meta::default());
    assert!(text.starts_with("kneader-ccp 1\n"), "{text}");
    assert!(
        text.contains("\noperator delassus\n") && text.contains("\nblock 1 2 "),
        "greppable records"
    );
    let (q, m) = read(&text).expect("read back");
    assert_eq!(q, p);
    assert_eq!(bits(&q), bits(&p));
    assert_eq!(m, Meta::default());
    assert_eq!(write(&q, &m), text);
}

#[test]
fn path_helpers_and_format_detection() {
    let dir = scratch("native-path");
    let path = dir.join("step.ccp");
    let p = random_problem(7, 5, 6, Mix::Rolling, true);
    write_native_file(&path, &p, &meta()).expect("write file");
    let (q, m) = read_native_file(&path).expect("read file");
    assert_eq!((q.clone(), m.clone()), (p.clone(), meta()));
    let (q2, m2, f) = read_problem_file(&path, None).expect("detect");
    assert_eq!((q2, m2, f), (q, m, Format::Native));
    let e = read_native_file(dir.join("missing.ccp"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.ccp"), "{e}");
}

/// Replace the first occurrence of `from` by `to` (which must occur).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "test edit: '{from}' not in file");
    text.replacen(from, to, 1)
}

#[test]
fn malformed_native_files_are_refused_with_a_named_reason() {
    let good = write(&delassus_problem(), &meta());
    let jac = write(
        &random_problem(5, 4, 3, Mix::Planar, false),
        &Meta::default(),
    );
    let law1 = good
        .lines()
        .find(|l| l.starts_with("law 1 "))
        .unwrap()
        .to_string();
    let q1 = good
        .lines()
        .find(|l| l.starts_with("q 1 "))
        .unwrap()
        .to_string();
    let blk12 = good
        .lines()
        .find(|l| l.starts_with("block 1 2 "))
        .unwrap()
        .to_string();
    let cases: Vec<(String, String, &[&str])> = vec![
        (
            "magic".into(),
            edit(&good, "kneader-ccp 1", "kneader-cpp 1"),
            &["unknown problem file format", "kneader-ccp"],
        ),
        (
            "version".into(),
            edit(&good, "kneader-ccp 1", "kneader-ccp 2"),
            &["version 2"],
        ),
        (
            "truncated".into(),
            good[..good[..good.len() / 2].rfind('\n').unwrap() + 1].to_string(),
            &["unexpected end of file"],
        ),
        (
            "cut mid-line".into(),
            good[..good.len() / 2].to_string(),
            &["line"],
        ),
        (
            "no end".into(),
            edit(&good, "end\n", ""),
            &["unexpected end of file", "end"],
        ),
        (
            "count".into(),
            edit(&good, "contacts 3", "contacts 4"),
            &["line", "expected 'law 3"],
        ),
        (
            "nan".into(),
            edit(&good, &q1, "q 1 2e-1 NaN -3e-1"),
            &["line", "NaN", "not a finite number"],
        ),
        (
            "token".into(),
            edit(&good, &q1, "q 1 2e-1 zero -3e-1"),
            &["line", "expected a number", "zero"],
        ),
        (
            "fields".into(),
            edit(&good, &q1, "q 1 2e-1 0e0"),
            &["line", "expected 3 values"],
        ),
        (
            "rows".into(),
            edit(&good, &law1, "law 1 NX 0e0 5e-2 0e0"),
            &["line", "NX"],
        ),
        (
            "negative mu".into(),
            edit(&good, &law1, "law 1 NR 0e0 -5e-2 0e0"),
            &["mu_r", "negative"],
        ),
        (
            "missing row".into(),
            edit(&good, &law1, "law 1 N 0e0 5e-2 0e0"),
            &["mu_r", "no rolling row"],
        ),
        (
            "symmetry".into(),
            edit(&good, &blk12, &blk12.replacen(" 1e-1 ", " 1.1e-1 ", 1)),
            &["not symmetric", "(1, 2)"],
        ),
        (
            "order".into(),
            edit(&good, "block 1 1 ", "block 2 1 "),
            &["line", "out of order"],
        ),
        (
            "after end".into(),
            format!("{good}law 9\n"),
            &["line", "after 'end'"],
        ),
        (
            "operator".into(),
            edit(&good, "operator delassus", "operator dense"),
            &["line", "dense"],
        ),
        (
            "body index".into(),
            edit(&jac, "contact 0 ", "contact 0 99 "),
            &["line"],
        ),
        (
            "jac row".into(),
            edit(&jac, "jac 0 T", "jac 0 R"),
            &["line", "expected row T"],
        ),
    ];
    for (name, text, needles) in cases {
        let err = read(&text).map(|_| ()).expect_err(&name).to_string();
        assert!(!err.contains('\n'), "{name}: one line: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: '{err}' lacks '{n}'");
        }
    }
}

#[test]
fn missing_diagonal_block_is_refused() {
    let mut p = delassus_problem();
    let Operator::Delassus(d) = &mut p.op else {
        panic!()
    };
    // Drop block (2, 2): write by hand (the writer validates and would refuse).
    let mut text = write(&delassus_problem(), &Meta::default());
    let line = text
        .lines()
        .find(|l| l.starts_with("block 2 2 "))
        .unwrap()
        .to_string()
        + "\n";
    text = text
        .replacen(&line, "", 1)
        .replacen("blocks 5", "blocks 4", 1);
    let err = read(&text).unwrap_err().to_string();
    assert!(
        err.contains("contact 2") && err.contains("diagonal block missing"),
        "{err}"
    );
    // The writer refuses an invalid problem instead of writing an unreadable file.
    d.cols.truncate(4);
    d.blocks.truncate(4);
    d.row_ptr[3] = 4;
    let err = write_native(Vec::new(), &p, &Meta::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("diagonal block missing"), "{err}");
}
