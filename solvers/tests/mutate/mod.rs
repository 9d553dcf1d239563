//! Mutations of valid input files for the property tests of the readers (issue 18), shared by
//! `solvers/tests/fuzz_problem_files.rs` and `tests/fuzz_inputs.rs` (included by `#[path]`).
//!
//! A case is a valid file (written by the project's own writers or shipped as an example) and
//! 1–4 [`Mutation`]s applied in order: truncation anywhere, flipped or replaced bytes, a number
//! replaced by NaN/inf/huge/negative/garbage, an integer shifted by a few (inconsistent
//! sizes and indices), lines duplicated, dropped, swapped or inserted. Positions are
//! [`Index`]es, resolved against the current length, so every mutation applies to every file.
//!
//! The runners are seeded ([`runner`]): the same cases on every run and machine, no
//! persistence files. `FUZZ_CASES` multiplies the case count (the `#[ignore]`d long runs use
//! 100×).
#![allow(dead_code)]

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Replacements for a number: non-finite, huge, negative, tiny, overflowing integers, garbage.
pub const SPECIALS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "1e308",
    "1e309",
    "-1e308",
    "1e999",
    "-1",
    "-0",
    "0",
    "0.0",
    "1",
    "2",
    "3",
    "1e-320",
    "-1e-300",
    "99999999999",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "0x10",
    "1_000",
    "",
    "x",
    "1e",
    "--1",
];

/// Lines inserted somewhere: blank, comment, garbage, a TOML table header, a CSV row.
pub const LINES: &[&str] = &[
    "",
    "# comment",
    "garbage",
    "[time]",
    "[[disc]]",
    "x = 1.0",
    "0,0,0,0",
    "end",
    "1 2 3",
    "\u{feff}",
    "\u{0}",
    "é ü",
];

/// One edit of a file.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// Keep only the first bytes.
    Truncate(Index),
    /// XOR one byte with a non-zero mask.
    FlipByte(Index, u8),
    /// Replace the k-th number token by a special value.
    Number(Index, &'static str),
    /// Add a small delta to the k-th integer token.
    IntDelta(Index, i64),
    /// Repeat a line.
    DuplicateLine(Index),
    /// Remove a line.
    DropLine(Index),
    /// Exchange two lines.
    SwapLines(Index, Index),
    /// Insert a line before line k.
    InsertLine(Index, &'static str),
}

/// One mutation, drawn with weights that favour the structural ones.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => any::<Index>().prop_map(Mutation::Truncate),
        2 => (any::<Index>(), 1u8..=255).prop_map(|(i, m)| Mutation::FlipByte(i, m)),
        4 => (any::<Index>(), prop::sample::select(SPECIALS)).prop_map(|(i, s)| Mutation::Number(i, s)),
        3 => (any::<Index>(), prop_oneof![Just(-1i64), Just(1), Just(-2), Just(2), Just(1000), Just(-1000)])
            .prop_map(|(i, d)| Mutation::IntDelta(i, d)),
        2 => any::<Index>().prop_map(Mutation::DuplicateLine),
        2 => any::<Index>().prop_map(Mutation::DropLine),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        1 => (any::<Index>(), prop::sample::select(LINES)).prop_map(|(i, l)| Mutation::InsertLine(i, l)),
    ]
}

/// 1–4 mutations.
pub fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..=4)
}

/// Byte ranges of number-like tokens: maximal runs of `[0-9A-Za-z+-._]` that contain a digit
/// and start with a digit, a sign or a dot (so `NT`, `meta` are not numbers, `1e-3` is).
pub fn number_tokens(b: &[u8]) -> Vec<(usize, usize)> {
    let is_tok = |c: u8| c.is_ascii_alphanumeric() || matches!(c, b'+' | b'-' | b'.' | b'_');
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if is_tok(b[i]) {
            let s = i;
            while i < b.len() && is_tok(b[i]) {
                i += 1;
            }
            let t = &b[s..i];
            let starts = t[0].is_ascii_digit() || matches!(t[0], b'+' | b'-' | b'.');
            if starts && t.iter().any(|c| c.is_ascii_digit()) {
                out.push((s, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

fn lines(b: &[u8]) -> Vec<Vec<u8>> {
    b.split(|&c| c == b'\n').map(|l| l.to_vec()).collect()
}

fn join(ls: &[Vec<u8>]) -> Vec<u8> {
    ls.join(&b'\n')
}

/// Apply one mutation.
pub fn apply_one(b: &[u8], m: &Mutation) -> Vec<u8> {
    match m {
        Mutation::Truncate(i) => b[..i.index(b.len() + 1)].to_vec(),
        Mutation::FlipByte(i, x) => {
            let mut v = b.to_vec();
            if !v.is_empty() {
                let k = i.index(v.len());
                v[k] ^= x;
            }
            v
        }
        Mutation::Number(i, s) => {
            let toks = number_tokens(b);
            if toks.is_empty() {
                return b.to_vec();
            }
            let (s0, s1) = toks[i.index(toks.len())];
            [&b[..s0], s.as_bytes(), &b[s1..]].concat()
        }
        Mutation::IntDelta(i, d) => {
            let toks: Vec<(usize, usize, i64)> = number_tokens(b)
                .into_iter()
                .filter_map(|(s0, s1)| {
                    std::str::from_utf8(&b[s0..s1])
                        .ok()?
                        .parse::<i64>()
                        .ok()
                        .map(|v| (s0, s1, v))
                })
                .collect();
            if toks.is_empty() {
                return b.to_vec();
            }
            let (s0, s1, v) = toks[i.index(toks.len())];
            let nv = v.saturating_add(*d).to_string();
            [&b[..s0], nv.as_bytes(), &b[s1..]].concat()
        }
        Mutation::DuplicateLine(i) => {
            let mut ls = lines(b);
            let k = i.index(ls.len());
            let l = ls[k].clone();
            ls.insert(k, l);
            join(&ls)
        }
        Mutation::DropLine(i) => {
            let mut ls = lines(b);
            if ls.len() > 1 {
                ls.remove(i.index(ls.len()));
            }
            join(&ls)
        }
        Mutation::SwapLines(i, j) => {
            let mut ls = lines(b);
            let (a, c) = (i.index(ls.len()), j.index(ls.len()));
            ls.swap(a, c);
            join(&ls)
        }
        Mutation::InsertLine(i, s) => {
            let mut ls = lines(b);
            let k = i.index(ls.len() + 1);
            ls.insert(k, s.as_bytes().to_vec());
            join(&ls)
        }
    }
}

/// Apply mutations in order.
pub fn apply(b: &[u8], ms: &[Mutation]) -> Vec<u8> {
    ms.iter().fold(b.to_vec(), |acc, m| apply_one(&acc, m))
}

/// Case multiplier from `FUZZ_CASES` (default 1).
pub fn scale() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

/// A runner with `cases` cases (times [`scale`]) and a fixed ChaCha seed derived from `seed`:
/// the same cases on every run; no persistence file (failures found are kept as regression
/// tests with their bytes instead).
pub fn runner(cases: u32, seed: u64) -> TestRunner {
    let config = Config {
        cases: cases.saturating_mul(scale()),
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    s[8..16].copy_from_slice(&0x6b6e_6561_6465_7231u64.to_le_bytes());
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &s))
}

/// Run `check` on `cases` mutants of each of `valid` (a strategy choosing the base file and
/// the mutations); panics with the shrunk failing bytes (escaped) when a case fails.
pub fn fuzz(
    name: &str,
    valid: &[Vec<u8>],
    cases: u32,
    seed: u64,
    check: impl Fn(&[u8]) -> Result<(), String>,
) {
    assert!(!valid.is_empty());
    let strat = (0..valid.len(), mutations());
    let mut r = runner(cases, seed);
    let res = r.run(&strat, |(k, ms)| {
        let bytes = apply(&valid[k], &ms);
        // A panic is caught here (not only by proptest) so that its bytes are printed too.
        let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(&bytes)))
            .unwrap_or_else(|e| {
                let msg = e
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| e.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                Err(format!("panicked: {msg}"))
            });
        res.map_err(|e| TestCaseError::fail(format!("{e}\n  bytes: \"{}\"", bytes.escape_ascii())))
    });
    if let Err(e) = res {
        panic!("{name}: {e}");
    }
}

/// Common property of an error message: non-empty, one line, naming `file`.
pub fn one_line_naming(msg: &str, file: &str) -> Result<(), String> {
    if msg.trim().is_empty() {
        return Err("empty error message".into());
    }
    if msg.contains('\n') {
        return Err(format!("error message has several lines: {msg:?}"));
    }
    if !msg.contains(file) {
        return Err(format!("error message does not name {file}: {msg:?}"));
    }
    Ok(())
}
