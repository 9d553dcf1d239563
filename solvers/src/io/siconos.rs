//! Siconos numerics 4.4 `.dat` text files: `FrictionContactProblem` of dimension 2 (fc2d, rows
//! n, t) and `RollingFrictionContactProblem` of dimension 3 (rolling fc2d, rows n, t, r).
//!
//! Layout (whitespace-separated; written like Siconos's `%32.24e`, 25 significant digits, so
//! every f64 round-trips), as `frictionContact_printInFile` / `rollingFrictionContact_printInFile`
//! with `NM_write_in_file` / `SBM_write_in_file`:
//!
//! ```text
//! d                      2 or 3
//! nc                     contacts; n = d·nc
//! 0 n n "n<TAB>n"        dense storage: then n·n entries of W, COLUMN-MAJOR (one column a line)
//! 1 n n nb nc nc         sparse-block storage: nb stored blocks, nc×nc block grid, then
//!   d 2d ... nc·d          cumulative block-row sizes, the same for columns,
//!   nc+1 nb                lengths of the two index arrays,
//!   row pointers (nc+1), block-column indices (nb),
//!   per block k: k and its d·d entries column-major
//! q                      n values
//! mu                     nc values
//! mu_r                   nc values (d = 3 only)
//! ```
//!
//! Storage type 2 (CSparse) is refused: Siconos writes it with 6 significant digits and its
//! fc2d driver refuses it.
//!
//! **Export.** `d = 3` if any contact carries a rolling row, else 2. `W` is the Delassus
//! operator (assembled from the Jacobian form when needed). A contact lacking row k ∈ {t, r} is
//! padded with a *decoupled* row: `W_kk = W_nn` of that contact, zero coupling to every other
//! row, `q_k = 0`, and the coefficient of that row (μ or μ_R) 0. Its solution is `r_k = u_k = 0`,
//! so the solution of the other rows, `‖r‖`, `‖u‖`, `‖q‖` and the error are those of the
//! unpadded problem.
//!
//! **Import.** Every contact gets all `d` rows ([`Rows::NT`] for d = 2, [`Rows::NTR`] for
//! d = 3) even where μ = 0, so that Siconos's norms are reproduced; the problem is in Delassus
//! form with zero cohesion (Siconos's `q` already contains it). `W` must be symmetric
//! (see [`super::check_symmetric`]), every diagonal block present, μ, μ_R ≥ 0 and finite.

// Index loops mirror the matrix layout (row i, column j of a block).
#![allow(clippy::needless_range_loop)]

use std::io::{BufRead, Write};

use super::{IoError, check_symmetric, parse_f64, parse_usize};
// Siconos's row order n, t, r is the crate's N = 0, T = 1, R = 2: row k of a contact is slot k.
use crate::problem::{Ccp, ContactLaw, DelassusOp, N, Operator, Rows};

/// Matrix storage of a Siconos file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Storage {
    /// Storage type 0: dense, column-major. Grows as n²: small problems only.
    Dense,
    /// Storage type 1: sparse block (SBM) with d×d contact blocks.
    SparseBlock,
}

/// Largest contact count for which [`Storage::for_contacts`] picks dense storage.
pub const DENSE_MAX_CONTACTS: usize = 50;

impl Storage {
    /// Dense for at most [`DENSE_MAX_CONTACTS`] contacts, sparse block beyond.
    pub fn for_contacts(nc: usize) -> Storage {
        if nc <= DENSE_MAX_CONTACTS {
            Storage::Dense
        } else {
            Storage::SparseBlock
        }
    }
    /// Siconos's storage type number.
    pub fn code(self) -> usize {
        match self {
            Storage::Dense => 0,
            Storage::SparseBlock => 1,
        }
    }
}

/// What a Siconos file declared besides the problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SiconosHeader {
    /// 2 (fc2d) or 3 (rolling fc2d).
    pub dimension: usize,
    /// Matrix storage of the file.
    pub storage: Storage,
}

/// Dimension of the Siconos problem `p` exports to: 3 if any contact has a rolling row, else 2.
pub fn siconos_dimension(p: &Ccp) -> usize {
    if p.laws.iter().any(|l| l.rows.has_r()) {
        3
    } else {
        2
    }
}

/// `x` like C's `%32.24e` (25 significant digits, exponent with sign and ≥ 2 digits). Rust's
/// precision formatting rounds exactly, so this round-trips every f64.
fn c_exp(x: f64) -> String {
    let s = format!("{x:.24e}");
    // Non-finite values are refused before writing (`write_siconos`); never panic here.
    let Some((mant, exp)) = s.split_once('e') else {
        return format!("{s:>32}");
    };
    let e: i32 = exp.parse().unwrap_or(0);
    let sign = if e < 0 { '-' } else { '+' };
    format!("{:>32}", format!("{mant}e{sign}{:02}", e.abs()))
}

fn line_of(xs: impl Iterator<Item = f64>) -> String {
    let mut s: String = xs.map(|x| c_exp(x) + " ").collect();
    s.push('\n');
    s
}

/// Write `p` as a Siconos problem (see the module docs for dimension and padding); returns the
/// dimension written. The problem is validated first.
pub fn write_siconos(mut w: impl Write, p: &Ccp, storage: Storage) -> Result<usize, IoError> {
    p.validate()?;
    if let Some(a) = p.laws.iter().position(|l| l.is_capped()) {
        return Err(IoError::Unsupported(format!(
            "contact {a} has a normal-impulse cap (a yielding wall), which Siconos's fc2d/rolling \
             problems cannot express"
        )));
    }
    let d = siconos_dimension(p);
    let nc = p.len();
    let n = d * nc;
    // W and q (assembled from the Jacobian form when needed, see `Ccp::to_delassus`).
    let Operator::Delassus(del) = p.to_delassus().op else {
        return Err(IoError::Unsupported(
            "internal: to_delassus returned no Delassus operator".into(),
        ));
    };
    // A valid Jacobian-form problem can still overflow in `H M⁻¹ Hᵀ` (entries near 1e308):
    // such a W cannot be written (nor read back), so it is refused by name.
    for a in 0..nc {
        let finite = del.blocks[del.row_ptr[a]..del.row_ptr[a + 1]]
            .iter()
            .flatten()
            .flatten()
            .chain(&del.q[a])
            .all(|x| x.is_finite());
        if !finite {
            return Err(IoError::Problem(crate::error::ProblemError::NonFinite {
                what: "W or q assembled from the Jacobian form (overflow)",
                contact: a,
            }));
        }
    }
    let wnn: Vec<f64> = (0..nc).map(|a| p.diagonal_block(a)[N][N]).collect();
    // The d×d block written for stored block k = (a, b): present rows copied, padding rows
    // decoupled with W_nn on the diagonal.
    let block = |a: usize, k: usize| -> [[f64; 3]; 3] {
        let b = del.cols[k] as usize;
        let (ma, mb) = (p.laws[a].rows, p.laws[b].rows);
        let mut out = [[0.0; 3]; 3];
        for i in 0..d {
            for j in 0..d {
                out[i][j] = if ma.has(i) && mb.has(j) {
                    del.blocks[k][i][j]
                } else if a == b && i == j {
                    wnn[a]
                } else {
                    0.0
                };
            }
        }
        out
    };
    write!(w, "{d}\n{nc}\n")?;
    match storage {
        Storage::Dense => {
            let mut m = vec![0.0; n * n]; // column-major
            for a in 0..nc {
                for k in del.row_ptr[a]..del.row_ptr[a + 1] {
                    let b = del.cols[k] as usize;
                    let blk = block(a, k);
                    for i in 0..d {
                        for j in 0..d {
                            m[(b * d + j) * n + a * d + i] = blk[i][j];
                        }
                    }
                }
            }
            write!(w, "0\n{n}\n{n}\n{n}\t{n}\n")?;
            for col in 0..n {
                w.write_all(line_of(m[col * n..(col + 1) * n].iter().copied()).as_bytes())?;
            }
        }
        Storage::SparseBlock => {
            let nb = del.cols.len();
            write!(w, "1\n{n}\n{n}\n{nb}\n{nc}\n{nc}\n")?;
            let cum: String = (0..nc).map(|a| format!("{}\t", d * (a + 1))).collect();
            write!(w, "{cum}\n{cum}\n")?;
            write!(w, "{}\n{nb}\n", nc + 1)?;
            let rp: String = del.row_ptr.iter().map(|x| format!("{x}\t")).collect();
            let ci: String = del.cols.iter().map(|x| format!("{x}\t")).collect();
            write!(w, "{rp}\n{ci}\n")?;
            for a in 0..nc {
                for k in del.row_ptr[a]..del.row_ptr[a + 1] {
                    let blk = block(a, k);
                    let mut s = format!("{k}\n");
                    for j in 0..d {
                        for row in blk.iter().take(d) {
                            s.push_str(&c_exp(row[j]));
                            s.push('\n');
                        }
                    }
                    w.write_all(s.as_bytes())?;
                }
            }
        }
    }
    let q = line_of((0..nc).flat_map(|a| {
        let rows = p.laws[a].rows;
        let qa = del.q[a];
        (0..d).map(move |i| if rows.has(i) { qa[i] } else { 0.0 })
    }));
    w.write_all(q.as_bytes())?;
    let mu = line_of(
        p.laws
            .iter()
            .map(|l| if l.rows.has_t() { l.mu } else { 0.0 }),
    );
    w.write_all(mu.as_bytes())?;
    if d == 3 {
        let mu_r = line_of(
            p.laws
                .iter()
                .map(|l| if l.rows.has_r() { l.mu_r } else { 0.0 }),
        );
        w.write_all(mu_r.as_bytes())?;
    }
    Ok(d)
}

/// Whitespace-separated tokens with their line numbers.
struct Tokens<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    cur: std::str::SplitWhitespace<'a>,
    line: usize,
    peeked: Option<(usize, &'a str)>,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        Tokens {
            lines: text.lines().enumerate(),
            cur: "".split_whitespace(),
            line: 0,
            peeked: None,
        }
    }

    fn next_tok(&mut self) -> Option<(usize, &'a str)> {
        if let Some(t) = self.peeked.take() {
            return Some(t);
        }
        loop {
            if let Some(t) = self.cur.next() {
                return Some((self.line, t));
            }
            let (i, l) = self.lines.next()?;
            self.line = i + 1;
            self.cur = l.split_whitespace();
        }
    }

    fn at_end(&mut self) -> bool {
        if self.peeked.is_none() {
            self.peeked = self.next_tok();
        }
        self.peeked.is_none()
    }

    fn tok(&mut self, what: &dyn std::fmt::Display) -> Result<(usize, &'a str), IoError> {
        self.next_tok()
            .ok_or_else(|| IoError::truncated(what.to_string()))
    }

    fn int(&mut self, what: &dyn std::fmt::Display) -> Result<(usize, usize), IoError> {
        let (line, t) = self.tok(what)?;
        Ok((line, parse_usize(t, line, what)?))
    }

    /// An integer that must equal `expected`.
    fn int_eq(&mut self, expected: usize, what: &dyn std::fmt::Display) -> Result<(), IoError> {
        let (line, v) = self.int(what)?;
        if v != expected {
            return Err(IoError::syntax(
                line,
                format!("{what} is {v}, expected {expected}"),
            ));
        }
        Ok(())
    }

    fn float(&mut self, what: &dyn std::fmt::Display) -> Result<f64, IoError> {
        let (line, t) = self.tok(what)?;
        parse_f64(t, line, what)
    }
}

/// Read a Siconos fc2d (d = 2) or rolling fc2d (d = 3) problem (see the module docs).
pub fn read_siconos(mut r: impl BufRead) -> Result<(Ccp, SiconosHeader), IoError> {
    let mut text = String::new();
    r.read_to_string(&mut text)?;
    let mut tk = Tokens::new(&text);
    let (line, d) = tk.int(&"the dimension d")?;
    if d != 2 && d != 3 {
        return Err(IoError::syntax(
            line,
            format!("dimension {d}: expected 2 (fc2d) or 3 (rolling fc2d)"),
        ));
    }
    let (_, nc) = tk.int(&"the number of contacts")?;
    // Every announced value takes at least 2 bytes (digit + separator): sizes beyond what the
    // file can hold are refused before anything is allocated.
    let room = text.len() / 2;
    let n = d.checked_mul(nc).filter(|&n| n <= room).ok_or_else(|| {
        IoError::truncated(format!(
            "q and mu of {nc} contacts (the file has only {} bytes)",
            text.len()
        ))
    })?;
    let (line, st) = tk.int(&"the storage type")?;
    let storage = match st {
        0 => Storage::Dense,
        1 => Storage::SparseBlock,
        2 => {
            return Err(IoError::Unsupported(format!(
                "line {line}: storage type 2 (CSparse) holds only 6 significant digits and Siconos's fc2d driver \
                 refuses it; write dense (0) or sparse-block (1) storage"
            )));
        }
        _ => {
            return Err(IoError::syntax(
                line,
                format!("unknown storage type {st} (0 dense, 1 sparse block)"),
            ));
        }
    };
    tk.int_eq(n, &"the matrix row count (d·nc)")?;
    tk.int_eq(n, &"the matrix column count (d·nc)")?;

    // (block row, block column) → d×d block as 3×3, in CSR order.
    let mut del = DelassusOp {
        row_ptr: vec![0],
        ..DelassusOp::default()
    };
    match storage {
        Storage::Dense => {
            tk.int_eq(n, &"the dense row count")?;
            tk.int_eq(n, &"the dense column count")?;
            if n * n > room {
                let len = text.len();
                return Err(IoError::truncated(format!(
                    "{n}×{n} dense matrix entries (the file has only {len} bytes)"
                )));
            }
            let mut m = vec![0.0; n * n]; // column-major
            for (k, x) in m.iter_mut().enumerate() {
                *x = tk.float(&format_args!(
                    "W entry (row {}, column {}) of the dense matrix",
                    k % n,
                    k / n
                ))?;
            }
            for a in 0..nc {
                for b in 0..nc {
                    let mut blk = [[0.0; 3]; 3];
                    for i in 0..d {
                        for j in 0..d {
                            blk[i][j] = m[(b * d + j) * n + a * d + i];
                        }
                    }
                    if a == b || blk.iter().flatten().any(|&x| x != 0.0) {
                        del.cols.push(b as u32);
                        del.blocks.push(blk);
                    }
                }
                del.row_ptr.push(del.cols.len());
            }
        }
        Storage::SparseBlock => {
            let (line, nb) = tk.int(&"the number of stored blocks")?;
            if nb > room {
                return Err(IoError::syntax(
                    line,
                    format!("{nb} blocks cannot fit in a file of {} bytes", text.len()),
                ));
            }
            tk.int_eq(nc, &"the number of block rows")?;
            tk.int_eq(nc, &"the number of block columns")?;
            for what in ["row", "column"] {
                for a in 0..nc {
                    tk.int_eq(
                        d * (a + 1),
                        &format_args!("cumulative block-{what} size {a} (blocks are d×d)"),
                    )?;
                }
            }
            tk.int_eq(nc + 1, &"the row-pointer count (nc+1)")?;
            tk.int_eq(nb, &"the block-column index count (number of blocks)")?;
            let mut row_ptr = Vec::with_capacity(nc + 1);
            for a in 0..=nc {
                let (line, p) = tk.int(&format_args!("block row pointer {a}"))?;
                let prev = row_ptr.last().copied().unwrap_or(0);
                if (a == 0 && p != 0) || p < prev || p > nb || (a == nc && p != nb) {
                    return Err(IoError::syntax(
                        line,
                        format!(
                            "block row pointer {a} = {p} is inconsistent (must rise from 0 to {nb})"
                        ),
                    ));
                }
                row_ptr.push(p);
            }
            let mut cols = Vec::with_capacity(nb);
            for a in 0..nc {
                for k in row_ptr[a]..row_ptr[a + 1] {
                    let (line, c) = tk.int(&format_args!("block-column index {k}"))?;
                    if c >= nc || (k > row_ptr[a] && c as u32 <= cols[k - 1]) {
                        return Err(IoError::syntax(
                            line,
                            format!(
                                "block-column index {k} = {c} (block row {a}) out of range or not increasing"
                            ),
                        ));
                    }
                    cols.push(c as u32);
                }
            }
            for a in 0..nc {
                for k in row_ptr[a]..row_ptr[a + 1] {
                    tk.int_eq(k, &format_args!("the number of block {k}"))?;
                    let mut blk = [[0.0; 3]; 3];
                    for j in 0..d {
                        for row in blk.iter_mut().take(d) {
                            row[j] = tk
                                .float(&format_args!("an entry of block {k} ({a}, {})", cols[k]))?;
                        }
                    }
                    del.blocks.push(blk);
                }
            }
            del.row_ptr = row_ptr;
            del.cols = cols;
            for a in 0..nc {
                let row = &del.cols[del.row_ptr[a]..del.row_ptr[a + 1]];
                if row.binary_search(&(a as u32)).is_err() {
                    return Err(IoError::Problem(
                        crate::error::ProblemError::MissingDiagonal { contact: a },
                    ));
                }
            }
        }
    }
    for a in 0..nc {
        let mut qa = [0.0; 3];
        for (i, x) in qa.iter_mut().take(d).enumerate() {
            *x = tk.float(&format_args!("q[{}] (contact {a})", a * d + i))?;
        }
        del.q.push(qa);
    }
    let coeff = |tk: &mut Tokens, name: &str, a: usize| -> Result<f64, IoError> {
        let what = format!("{name}[{a}]");
        let (line, t) = tk.tok(&what)?;
        let x = parse_f64(t, line, &what)?;
        if x < 0.0 {
            return Err(IoError::syntax(
                line,
                format!("{name}[{a}] = {x} is negative (contact {a})"),
            ));
        }
        Ok(x)
    };
    let mut laws = Vec::with_capacity(nc);
    for a in 0..nc {
        let mu = coeff(&mut tk, "mu", a)?;
        laws.push(ContactLaw {
            rows: if d == 2 { Rows::NT } else { Rows::NTR },
            mu,
            mu_r: 0.0,
            cohesion: 0.0,
            cap: f64::INFINITY,
        });
    }
    if d == 3 {
        for (a, l) in laws.iter_mut().enumerate() {
            if a == 0 && tk.at_end() {
                return Err(IoError::truncated(
                    "mu_r (rolling coefficients): a dimension-3 file without them is a 3D friction-contact problem, \
                     which kneader does not handle",
                ));
            }
            l.mu_r = coeff(&mut tk, "mu_r", a)?;
        }
    }
    if let Some((line, t)) = tk.next_tok() {
        return Err(IoError::syntax(
            line,
            format!("unexpected '{t}' after the last coefficient"),
        ));
    }
    let p = Ccp {
        laws,
        op: Operator::Delassus(del),
    };
    p.validate()?;
    if let Operator::Delassus(del) = &p.op {
        check_symmetric(&p.laws, del)?;
    }
    Ok((
        p,
        SiconosHeader {
            dimension: d,
            storage,
        },
    ))
}
