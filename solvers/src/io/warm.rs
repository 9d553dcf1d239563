//! Warm-start sidecars: the impulses a recorded step was solved from, one contact a line,
//! `contact,r_n,r_t,r_r` (impulses in the problem's units, contacts in order from 0).
//! `kneader record` writes one beside each problem file (`step_N.warm.csv`, named by the
//! problem's `meta warm_start` line); this module is the one reader of the format, shared by the
//! CLI, the examples and the tests.

use std::fmt::Write as _;
use std::path::Path;

use super::IoError;

/// The header line of a sidecar.
pub const WARM_HEADER: &str = "contact,r_n,r_t,r_r";

/// The text of a sidecar for the impulses `r` (shortest round-trip numbers, so that reading it
/// back gives the same bits).
pub fn format_warm(r: &[[f64; 3]]) -> String {
    let mut s = format!("{WARM_HEADER}\n");
    for (a, x) in r.iter().enumerate() {
        let _ = writeln!(s, "{a},{:e},{:e},{:e}", x[0], x[1], x[2]);
    }
    s
}

/// Parse a sidecar's text; `n` is the number of contacts of its problem. Every line after the
/// header must be `k,r_n,r_t,r_r` with `k` the next index and finite impulses, and there must be
/// exactly `n` of them.
pub fn parse_warm(text: &str, n: usize) -> Result<Vec<[f64; 3]>, IoError> {
    let mut lines = text.lines();
    if lines.next() != Some(WARM_HEADER) {
        return Err(IoError::syntax(1, format!("header is not '{WARM_HEADER}'")));
    }
    let mut r = Vec::with_capacity(n);
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 4 {
            return Err(IoError::syntax(
                k + 2,
                format!("expected 4 fields, found {}", f.len()),
            ));
        }
        if f[0].parse::<usize>().ok() != Some(k) {
            return Err(IoError::syntax(
                k + 2,
                format!("contact index '{}' out of order (expected {k})", f[0]),
            ));
        }
        let mut x = [0.0; 3];
        for (j, v) in f[1..].iter().enumerate() {
            x[j] = v
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| IoError::syntax(k + 2, format!("'{v}' is not a finite number")))?;
        }
        r.push(x);
    }
    if r.len() != n {
        return Err(IoError::Count {
            what: "contacts",
            found: r.len(),
            expected: n,
        });
    }
    Ok(r)
}

/// Read the sidecar at `path` for a problem of `n` contacts (errors name the file).
pub fn read_warm(path: &Path, n: usize) -> Result<Vec<[f64; 3]>, IoError> {
    std::fs::read_to_string(path)
        .map_err(IoError::from)
        .and_then(|text| parse_warm(&text, n))
        .map_err(|e| e.in_file(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sidecar_reads_back_bit_for_bit() {
        let r = vec![[0.1, -3e-17, 1e300], [0.0, -0.0, 5e-324]];
        let back = parse_warm(&format_warm(&r), 2).expect("round trip");
        assert!(
            back.iter()
                .flatten()
                .zip(r.iter().flatten())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }

    #[test]
    fn bad_sidecars_are_refused_with_the_line() {
        let cases = [
            ("contact,r_n\n", 0, "line 1: header"),
            (
                "contact,r_n,r_t,r_r\n0,1,2\n",
                1,
                "line 2: expected 4 fields, found 3",
            ),
            (
                "contact,r_n,r_t,r_r\n1,1,2,3\n",
                1,
                "line 2: contact index '1' out of order",
            ),
            (
                "contact,r_n,r_t,r_r\n0,1,NaN,3\n",
                1,
                "line 2: 'NaN' is not a finite number",
            ),
            (
                "contact,r_n,r_t,r_r\n0,1,2,3\n",
                2,
                "1 contacts, but the problem has 2",
            ),
        ];
        for (text, n, want) in cases {
            let e = parse_warm(text, n).expect_err(text).to_string();
            assert!(e.contains(want), "{text:?}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }
}
