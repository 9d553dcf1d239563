//! The native `kneader-ccp` problem format, version 1.
//!
//! A line-oriented text file; every record is one line `keyword [index] values...`, blank lines
//! and lines starting with `#` are ignored. Floats are written with Rust's shortest round-trip
//! formatting (`{:e}`), so reading a written file gives back the same bits.
//!
//! ```text
//! kneader-ccp 1                        magic + version (first line)
//! meta step 120                        optional metadata: step, t, dt, source, any key
//! meta dt 1e-3
//! contacts 2                           number of contacts
//! law 0 NT 3e-1 0e0 0e0                law a ROWS mu mu_r cohesion   (ROWS: N NT NR NTR)
//! law 1 NTR 3e-1 1e-2 5e-4
//! law 2 N 0e0 0e0 5e-4 2e-2           optional 5th value: cap, bound of the shifted normal
//!                                      impulse (a yielding wall contact; none if absent)
//! operator jacobian                    'jacobian' or 'delassus'
//! bodies 3                             jacobian form:
//! body 0 im_x im_y im_θ vf_x vf_y vf_θ   inverse mass and free velocity per dof
//! contact 0 0 1                        contact a i j (normal from body i to body j)
//! jac 0 N h_ix h_iy h_iθ h_jx h_jy h_jθ   the three Jacobian rows N, T, R (absent rows too)
//! jac 0 T ...
//! jac 0 R ...
//! b 0 b_n b_t b_r                      constant term (gap term g/h on the normal row)
//! ...
//! end
//! ```
//!
//! The Delassus form replaces the bodies/contacts part by `blocks NNZ`, then NNZ lines
//! `block a b w00 w01 w02 w10 w11 w12 w20 w21 w22` (3×3 block `W_ab`, row-major, block rows in
//! order and columns sorted within a row, every diagonal block present), then one
//! `q a q_n q_t q_r` per contact. The file ends with `end`. Reading validates the problem
//! ([`Ccp::validate`]) and, for the Delassus form, the symmetry of `W`.

use std::io::{BufRead, Write};

use super::{IoError, Meta, check_symmetric, fmt_f64, parse_f64, parse_usize};
use crate::problem::{Ccp, ContactLaw, DOF, DelassusOp, JacobianOp, Operator, Rows};

/// First word of a native file.
pub const MAGIC: &str = "kneader-ccp";
/// Format version written (and the only one read).
pub const VERSION: u32 = 1;

fn rows_name(r: Rows) -> &'static str {
    match r {
        Rows::N => "N",
        Rows::NT => "NT",
        Rows::NR => "NR",
        Rows::NTR => "NTR",
    }
}

fn rows_parse(s: &str) -> Option<Rows> {
    Some(match s {
        "N" => Rows::N,
        "NT" => Rows::NT,
        "NR" => Rows::NR,
        "NTR" => Rows::NTR,
        _ => return None,
    })
}

const ROW_NAMES: [&str; 3] = ["N", "T", "R"];

fn join(xs: &[f64]) -> String {
    xs.iter().map(|&x| fmt_f64(x)).collect::<Vec<_>>().join(" ")
}

fn check_meta_value(key: &str, v: &str) -> Result<(), IoError> {
    if v.contains(['\n', '\r']) || v.trim() != v {
        return Err(IoError::Unsupported(format!(
            "meta {key}: value must be one line without leading or trailing whitespace"
        )));
    }
    Ok(())
}

/// Write `p` and `meta` in the native format. The problem is validated first, so that every
/// written file reads back.
pub fn write_native(mut w: impl Write, p: &Ccp, meta: &Meta) -> Result<(), IoError> {
    p.validate()?;
    writeln!(w, "{MAGIC} {VERSION}")?;
    writeln!(
        w,
        "# kneader cone complementarity problem; format: notes/problem-files.md"
    )?;
    if let Some(s) = meta.step {
        writeln!(w, "meta step {s}")?;
    }
    if let Some(t) = meta.t {
        writeln!(w, "meta t {}", fmt_f64(t))?;
    }
    if let Some(dt) = meta.dt {
        writeln!(w, "meta dt {}", fmt_f64(dt))?;
    }
    if let Some(src) = &meta.source {
        check_meta_value("source", src)?;
        writeln!(w, "meta source {src}")?;
    }
    for (k, v) in &meta.extra {
        if k.is_empty()
            || k.contains(char::is_whitespace)
            || ["step", "t", "dt", "source"].contains(&k.as_str())
        {
            return Err(IoError::Unsupported(format!(
                "meta key '{k}' is empty, has whitespace or is reserved"
            )));
        }
        check_meta_value(k, v)?;
        writeln!(w, "meta {k} {v}")?;
    }
    writeln!(w, "contacts {}", p.len())?;
    for (a, l) in p.laws.iter().enumerate() {
        // The cap only where there is one, so files without caps are as before.
        let mut values = vec![l.mu, l.mu_r, l.cohesion];
        if l.is_capped() {
            values.push(l.cap);
        }
        writeln!(w, "law {a} {} {}", rows_name(l.rows), join(&values))?;
    }
    match &p.op {
        Operator::Jacobian(j) => {
            writeln!(w, "operator jacobian")?;
            let nb = j.inv_mass.len() / DOF;
            writeln!(w, "bodies {nb}")?;
            for b in 0..nb {
                let s = b * DOF..(b + 1) * DOF;
                writeln!(
                    w,
                    "body {b} {} {}",
                    join(&j.inv_mass[s.clone()]),
                    join(&j.v_free[s])
                )?;
            }
            for a in 0..p.len() {
                let [bi, bj] = j.bodies[a];
                writeln!(w, "contact {a} {bi} {bj}")?;
                for (row, name) in ROW_NAMES.iter().enumerate() {
                    writeln!(w, "jac {a} {name} {}", join(&j.jac[a][row]))?;
                }
                writeln!(w, "b {a} {}", join(&j.b[a]))?;
            }
        }
        Operator::Delassus(d) => {
            writeln!(w, "operator delassus")?;
            writeln!(w, "blocks {}", d.cols.len())?;
            for a in 0..p.len() {
                for k in d.row_ptr[a]..d.row_ptr[a + 1] {
                    let flat: Vec<f64> = d.blocks[k].iter().flatten().copied().collect();
                    writeln!(w, "block {a} {} {}", d.cols[k], join(&flat))?;
                }
            }
            for a in 0..p.len() {
                writeln!(w, "q {a} {}", join(&d.q[a]))?;
            }
        }
    }
    writeln!(w, "end")?;
    Ok(())
}

/// Significant lines of a file: (1-based line number, trimmed text), comments and blanks skipped.
struct Lines<'a> {
    it: std::iter::Enumerate<std::str::Lines<'a>>,
}

impl<'a> Lines<'a> {
    fn next_line(&mut self) -> Option<(usize, &'a str)> {
        for (i, l) in self.it.by_ref() {
            let l = l.trim();
            if !l.is_empty() && !l.starts_with('#') {
                return Some((i + 1, l));
            }
        }
        None
    }

    /// The next record, which must start with `key`, carry `index` (when given) and have
    /// `nvalues` values after them. Returns the line number and the values.
    fn record(
        &mut self,
        key: &str,
        index: Option<usize>,
        nvalues: usize,
        layout: &str,
    ) -> Result<(usize, Vec<&'a str>), IoError> {
        self.record_between(key, index, nvalues, nvalues, layout)
    }

    /// [`Self::record`] with between `min` and `max` values (trailing optional values).
    fn record_between(
        &mut self,
        key: &str,
        index: Option<usize>,
        min: usize,
        max: usize,
        layout: &str,
    ) -> Result<(usize, Vec<&'a str>), IoError> {
        let what = match index {
            Some(i) => format!("'{key} {i} ...' ({layout})"),
            None => format!("'{key} ...' ({layout})"),
        };
        let (line, text) = self
            .next_line()
            .ok_or_else(|| IoError::truncated(what.clone()))?;
        let toks: Vec<&str> = text.split_whitespace().collect();
        if toks[0] != key {
            return Err(IoError::syntax(
                line,
                format!("expected {what}, found '{}'", toks[0]),
            ));
        }
        let mut rest = &toks[1..];
        if let Some(i) = index {
            let found = rest
                .first()
                .map(|t| parse_usize(t, line, &format!("the {key} index")))
                .transpose()?;
            if found != Some(i) {
                return Err(IoError::syntax(
                    line,
                    format!("expected {what}, found '{text}'"),
                ));
            }
            rest = &rest[1..];
        }
        if rest.len() < min || rest.len() > max {
            let n = if min == max {
                format!("{min}")
            } else {
                format!("{min} to {max}")
            };
            return Err(IoError::syntax(
                line,
                format!(
                    "{key}: expected {n} values ({layout}), found {}",
                    rest.len()
                ),
            ));
        }
        Ok((line, rest.to_vec()))
    }
}

fn floats<const K: usize>(toks: &[&str], line: usize, what: &str) -> Result<[f64; K], IoError> {
    let mut out = [0.0; K];
    for (k, t) in toks.iter().enumerate() {
        out[k] = parse_f64(t, line, &format_args!("{what} (value {})", k + 1))?;
    }
    Ok(out)
}

/// Read a native problem file. The problem is validated ([`Ccp::validate`]; Delassus form: `W`
/// symmetric) before it is returned.
pub fn read_native(mut r: impl BufRead) -> Result<(Ccp, Meta), IoError> {
    let mut text = String::new();
    r.read_to_string(&mut text)?;
    let mut lines = Lines {
        it: text.lines().enumerate(),
    };

    // Magic and version.
    let first = text.lines().next().unwrap_or("");
    let mut head = first.split_whitespace();
    if head.next() != Some(MAGIC) {
        let shown: String = first.chars().take(40).collect();
        return Err(IoError::UnknownFormat(format!(
            "line 1 is '{shown}', expected '{MAGIC} {VERSION}'"
        )));
    }
    lines.it.next();
    match head.next().map(|v| v.parse::<u32>()) {
        Some(Ok(VERSION)) if head.next().is_none() => {}
        Some(Ok(v)) if head.next().is_none() => {
            return Err(IoError::Unsupported(format!(
                "native format version {v}; this build reads version {VERSION}"
            )));
        }
        _ => {
            return Err(IoError::syntax(
                1,
                format!("expected '{MAGIC} {VERSION}', found '{}'", first.trim()),
            ));
        }
    }

    // Metadata, then the contact count.
    let mut meta = Meta::default();
    let (line, text_c) = loop {
        let (line, l) = lines
            .next_line()
            .ok_or_else(|| IoError::truncated("'contacts N'"))?;
        let Some(rest) = l.strip_prefix("meta") else {
            break (line, l);
        };
        if !rest.starts_with(char::is_whitespace) {
            break (line, l);
        }
        let rest = rest.trim_start();
        let (key, value) = match rest.split_once(char::is_whitespace) {
            Some((k, v)) => (k, v.trim()),
            None => (rest, ""),
        };
        if key.is_empty() {
            return Err(IoError::syntax(line, "meta line without a key"));
        }
        let dup = |set: bool| {
            if set {
                Err(IoError::syntax(line, format!("meta {key} given twice")))
            } else {
                Ok(())
            }
        };
        match key {
            "step" => {
                dup(meta.step.is_some())?;
                meta.step = Some(value.parse().map_err(|_| {
                    IoError::syntax(
                        line,
                        format!("meta step: expected a non-negative integer, found '{value}'"),
                    )
                })?);
            }
            "t" => {
                dup(meta.t.is_some())?;
                meta.t = Some(parse_f64(value, line, &"meta t")?);
            }
            "dt" => {
                dup(meta.dt.is_some())?;
                meta.dt = Some(parse_f64(value, line, &"meta dt")?);
            }
            "source" => {
                dup(meta.source.is_some())?;
                meta.source = Some(value.to_string());
            }
            _ => meta.extra.push((key.to_string(), value.to_string())),
        }
    };
    let toks: Vec<&str> = text_c.split_whitespace().collect();
    if toks[0] != "contacts" || toks.len() != 2 {
        return Err(IoError::syntax(
            line,
            format!("expected 'contacts N', found '{text_c}'"),
        ));
    }
    let nc = parse_usize(toks[1], line, &"the contact count")?;

    // Laws.
    let mut laws = Vec::with_capacity(nc.min(1 << 20));
    for a in 0..nc {
        let (line, v) =
            lines.record_between("law", Some(a), 4, 5, "ROWS mu mu_r cohesion [cap]")?;
        let rows = rows_parse(v[0]).ok_or_else(|| {
            IoError::syntax(
                line,
                format!("law {a}: rows '{}' is not one of N, NT, NR, NTR", v[0]),
            )
        })?;
        let [mu, mu_r, cohesion] = floats::<3>(&v[1..4], line, &format!("law {a}"))?;
        let cap = match v.get(4) {
            Some(t) => parse_f64(t, line, &format_args!("law {a} (cap)"))?,
            None => f64::INFINITY,
        };
        laws.push(ContactLaw {
            rows,
            mu,
            mu_r,
            cohesion,
            cap,
        });
    }

    // Operator.
    let (line, v) = lines.record("operator", None, 1, "jacobian or delassus")?;
    let op = match v[0] {
        "jacobian" => {
            let (line, v) = lines.record("bodies", None, 1, "number of bodies")?;
            let nb = parse_usize(v[0], line, &"the body count")?;
            let mut j = JacobianOp::default();
            for b in 0..nb {
                let (line, v) = lines.record(
                    "body",
                    Some(b),
                    2 * DOF,
                    "3 inverse masses, 3 free velocities",
                )?;
                let x = floats::<6>(&v, line, &format!("body {b}"))?;
                j.inv_mass.extend_from_slice(&x[..DOF]);
                j.v_free.extend_from_slice(&x[DOF..]);
            }
            for a in 0..nc {
                let (line, v) = lines.record("contact", Some(a), 2, "body i, body j")?;
                let bi = parse_usize(v[0], line, &format!("contact {a} body i"))?;
                let bj = parse_usize(v[1], line, &format!("contact {a} body j"))?;
                if bi >= nb || bj >= nb {
                    return Err(IoError::syntax(
                        line,
                        format!("contact {a}: body index out of range ({nb} bodies)"),
                    ));
                }
                j.bodies.push([bi as u32, bj as u32]);
                let mut jac = [[0.0; 6]; 3];
                for (row, name) in ROW_NAMES.iter().enumerate() {
                    let (line, v) = lines.record("jac", Some(a), 7, "row name N/T/R, 6 entries")?;
                    if v[0] != *name {
                        return Err(IoError::syntax(
                            line,
                            format!("jac {a}: expected row {name}, found '{}'", v[0]),
                        ));
                    }
                    jac[row] = floats::<6>(&v[1..], line, &format!("jac {a} {name}"))?;
                }
                j.jac.push(jac);
                let (line, v) = lines.record("b", Some(a), 3, "b_n b_t b_r")?;
                j.b.push(floats::<3>(&v, line, &format!("b {a}"))?);
            }
            Operator::Jacobian(j)
        }
        "delassus" => {
            let (line, v) = lines.record("blocks", None, 1, "number of stored blocks")?;
            let nnz = parse_usize(v[0], line, &"the block count")?;
            let mut d = DelassusOp {
                row_ptr: vec![0; nc + 1],
                ..DelassusOp::default()
            };
            let mut last: Option<(usize, usize)> = None;
            for k in 0..nnz {
                let (line, v) = lines.record("block", None, 11, "a b and 9 entries row-major")?;
                let a = parse_usize(v[0], line, &format!("block {k} row"))?;
                let b = parse_usize(v[1], line, &format!("block {k} column"))?;
                if a >= nc || b >= nc {
                    return Err(IoError::syntax(
                        line,
                        format!("block ({a}, {b}) out of range ({nc} contacts)"),
                    ));
                }
                if last.is_some_and(|l| (a, b) <= l) {
                    return Err(IoError::syntax(
                        line,
                        format!("block ({a}, {b}) out of order or repeated"),
                    ));
                }
                last = Some((a, b));
                let x = floats::<9>(&v[2..], line, &format!("block ({a}, {b})"))?;
                d.row_ptr[a + 1] += 1;
                d.cols.push(b as u32);
                d.blocks
                    .push([[x[0], x[1], x[2]], [x[3], x[4], x[5]], [x[6], x[7], x[8]]]);
            }
            for a in 0..nc {
                d.row_ptr[a + 1] += d.row_ptr[a];
            }
            for a in 0..nc {
                let (line, v) = lines.record("q", Some(a), 3, "q_n q_t q_r")?;
                d.q.push(floats::<3>(&v, line, &format!("q {a}"))?);
            }
            Operator::Delassus(d)
        }
        other => {
            return Err(IoError::syntax(
                line,
                format!("operator '{other}' is neither 'jacobian' nor 'delassus'"),
            ));
        }
    };
    let (line, _) = lines.record("end", None, 0, "end of problem")?;
    if let Some((l, _)) = lines.next_line() {
        return Err(IoError::syntax(
            l,
            format!("data after 'end' (line {line})"),
        ));
    }
    let p = Ccp { laws, op };
    p.validate()?;
    if let Operator::Delassus(d) = &p.op {
        check_symmetric(&p.laws, d)?;
    }
    Ok((p, meta))
}
