//! Solver variants by name: the inverse of [`SolverConfig::label`].
//!
//! A variant name is a solver kind (`nsgs`, `clarabel`, `clarabel-relaxed`) followed by
//! `-`-separated modifiers: NSGS `cold` (no warm start), `random` (random order, seed 1), `sym` (symmetric: alternately forward and backward), `fK` (K focus sweeps per full sweep),
//! `wX` (relaxation ω = X); Clarabel `primal` / `dual` (QP form) and `faer` / `qdldl` (LDLᵀ
//! backend). `--variants all` expands each plain kind into the variants worth comparing.

use anyhow::{Result, bail};
use ccp_solvers::clarabel::{Form, LinearSolver};
use ccp_solvers::nsgs::Order;
use ccp_solvers::{SolverConfig, SolverKind};

/// Seed of the random NSGS order (fixed: runs are reproducible).
pub const RANDOM_ORDER_SEED: u64 = 1;

/// Parse a variant name into a configuration with tolerance `tol`.
pub fn parse_variant(name: &str, tol: f64) -> Result<SolverConfig> {
    let name = name.trim();
    // Longest kind first: "clarabel-relaxed" before "clarabel".
    let kinds = [
        SolverKind::ClarabelRelaxed,
        SolverKind::Clarabel,
        SolverKind::Nsgs,
    ];
    let Some((kind, rest)) = kinds.iter().find_map(|k| {
        let s = k.as_str();
        if name == s {
            Some((*k, ""))
        } else {
            name.strip_prefix(s)
                .and_then(|r| r.strip_prefix('-'))
                .map(|r| (*k, r))
        }
    }) else {
        bail!(
            "unknown solver variant '{name}' (a kind nsgs, clarabel or clarabel-relaxed, then modifiers like -cold, -random, -sym, -w1.3, -dual, -faer)"
        );
    };
    let mut c = SolverConfig::new(kind, tol);
    for m in rest.split('-').filter(|m| !m.is_empty()) {
        match (kind, m) {
            (SolverKind::Nsgs, "cold") => c.warm_start = false,
            (SolverKind::Nsgs, "sym") => c.order = Order::Symmetric,
            (SolverKind::Nsgs, "random") => {
                c.order = Order::Random {
                    seed: RANDOM_ORDER_SEED,
                }
            }
            (SolverKind::Nsgs, f) if f.starts_with('f') && f.len() > 1 => {
                c.focus = f[1..].parse().map_err(|_| {
                    anyhow::anyhow!("solver variant '{name}': focus '{f}' is not fCOUNT")
                })?
            }
            (SolverKind::Nsgs, w) if w.starts_with('w') => {
                c.relaxation = w[1..].parse().map_err(|_| {
                    anyhow::anyhow!("solver variant '{name}': relaxation '{w}' is not wNUMBER")
                })?
            }
            (SolverKind::Clarabel | SolverKind::ClarabelRelaxed, "primal") => c.form = Form::Primal,
            (SolverKind::Clarabel | SolverKind::ClarabelRelaxed, "dual") => c.form = Form::Dual,
            (SolverKind::Clarabel | SolverKind::ClarabelRelaxed, "auto") => c.form = Form::Auto,
            (SolverKind::Clarabel | SolverKind::ClarabelRelaxed, "faer") => {
                c.linear_solver = LinearSolver::Faer
            }
            (SolverKind::Clarabel | SolverKind::ClarabelRelaxed, "qdldl") => {
                c.linear_solver = LinearSolver::Qdldl
            }
            _ => bail!("solver variant '{name}': unknown modifier '{m}' for {kind}"),
        }
    }
    c.validate()
        .map_err(|e| anyhow::anyhow!("solver variant '{name}': {e}"))?;
    Ok(c)
}

/// The variants compared by default for a plain kind.
pub fn default_variants(kind: SolverKind) -> &'static [&'static str] {
    match kind {
        SolverKind::Nsgs => &["nsgs", "nsgs-cold", "nsgs-random", "nsgs-w1.3"],
        SolverKind::Clarabel => &["clarabel-primal", "clarabel-dual", "clarabel-primal-faer"],
        SolverKind::ClarabelRelaxed => &["clarabel-relaxed-primal", "clarabel-relaxed-dual"],
    }
}

/// Expand a comma list of names: with `all`, a plain kind becomes its default variants; names
/// with modifiers are kept. Duplicates are dropped (first occurrence kept).
pub fn expand(list: &str, all: bool) -> Result<Vec<String>> {
    let mut out: Vec<String> = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let c = parse_variant(name, 1e-6)?;
        let plain = name == c.kind.as_str();
        let names: Vec<String> = if all && plain {
            default_variants(c.kind)
                .iter()
                .map(|s| s.to_string())
                .collect()
        } else {
            vec![name.to_string()]
        };
        for n in names {
            if !out.contains(&n) {
                out.push(n);
            }
        }
    }
    if out.is_empty() {
        bail!("--solvers: empty list");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_round_trip() {
        for name in [
            "nsgs",
            "nsgs-cold",
            "nsgs-random",
            "nsgs-w1.3",
            "nsgs-cold-random-w1.3",
            "clarabel",
            "clarabel-dual-faer",
            "clarabel-relaxed-dual",
        ] {
            let c = parse_variant(name, 1e-6).unwrap();
            assert_eq!(c.label(), name, "{name}");
        }
        assert_eq!(
            parse_variant("clarabel-primal", 1e-6).unwrap().form,
            Form::Primal
        );
    }

    #[test]
    fn bad_names_are_one_line_errors() {
        for bad in [
            "gauss",
            "nsgs-dual",
            "nsgs-wx",
            "nsgs-w2.5",
            "clarabel-cold",
            "clarabelx",
        ] {
            let e = parse_variant(bad, 1e-6).unwrap_err().to_string();
            assert!(
                !e.contains('\n') && e.contains(bad.split('-').next().unwrap()),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn expansion() {
        let v = expand("nsgs,clarabel-dual,nsgs-cold", true).unwrap();
        assert_eq!(
            v,
            [
                "nsgs",
                "nsgs-cold",
                "nsgs-random",
                "nsgs-w1.3",
                "clarabel-dual"
            ]
        );
        assert_eq!(expand("nsgs", false).unwrap(), ["nsgs"]);
    }
}
