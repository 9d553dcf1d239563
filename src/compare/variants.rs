//! Solver variants by name, through the registry ([`ccp_solvers::registry`]): a variant name
//! is a solver name followed by `-`-separated modifiers (`nsgs-cold-random-w1.3`,
//! `clarabel-relaxed-dual`); `--variants all` expands each plain name into the variants its
//! registry entry lists.

use super::error::{CompareError, Result};
use ccp_solvers::{SolverSpec, registry};

/// Parse a variant name into a validated spec with tolerance `tol`.
pub fn parse_variant(name: &str, tol: f64) -> Result<SolverSpec> {
    let spec = name.parse::<SolverSpec>()?.with_tol(tol);
    spec.validate().map_err(|reason| CompareError::Variant {
        name: name.trim().to_string(),
        reason,
    })?;
    Ok(spec)
}

/// Expand a comma list of names: with `all`, a plain name becomes its registry entry's
/// variants; names with modifiers are kept. Duplicates are dropped (first occurrence kept).
pub fn expand(list: &str, all: bool) -> Result<Vec<String>> {
    let mut out: Vec<String> = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        name.parse::<SolverSpec>()?;
        let names: Vec<String> = match registry::entry(name) {
            Some(e) if all => e.variants.iter().map(|s| s.to_string()).collect(),
            _ => vec![name.to_string()],
        };
        for n in names {
            if !out.contains(&n) {
                out.push(n);
            }
        }
    }
    if out.is_empty() {
        return Err(CompareError::EmptyList);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(expand("nsgs,gauss", true).is_err());
    }

    #[test]
    fn a_variant_carries_its_tolerance() {
        assert_eq!(parse_variant("nsgs-cold", 1e-3).unwrap().tol(), 1e-3);
        let e = parse_variant("nsgs", -1.0).unwrap_err().to_string();
        assert!(e.starts_with("solver variant 'nsgs': "), "{e}");
    }
}
