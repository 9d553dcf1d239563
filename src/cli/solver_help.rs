//! Help texts that name the solvers, generated from the registry's table
//! ([`ccp_solvers::registry::SOLVERS`]): a solver registered there appears in every `--solver`
//! help and in the top-level one, with no list to keep in step by hand (issue 38).

use ccp_solvers::registry::{self, SOLVERS};

/// The registry's solver names, comma separated (`nsgs, clarabel, clarabel-relaxed, newton`).
pub fn names() -> String {
    registry::names()
}

/// Every registry solver with what it is: `nsgs (nonsmooth Gauss-Seidel, ...), ...`.
pub fn described() -> String {
    SOLVERS
        .iter()
        .map(|e| format!("{} ({})", e.name(), e.about))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The solver families: the registry names up to their first `-`, each once (`nsgs, clarabel,
/// newton`).
pub fn families() -> String {
    let mut out: Vec<&str> = Vec::new();
    for e in SOLVERS {
        let f = e.name().split('-').next().unwrap_or_default();
        if !out.contains(&f) {
            out.push(f);
        }
    }
    out.join(", ")
}

/// The help of a `--solver` option: every solver with what it is, or a variant of one
/// (`examples`: variant names, e.g. `nsgs-sym, clarabel-dual, ...`).
pub fn solver(examples: &str) -> String {
    format!("Solver: {}, or a variant of one ({examples})", described())
}

/// The top-level `about` of `kneader`.
pub fn about() -> String {
    format!(
        "Contact dynamics of cohesive powders on the kneading benchmark, with the solvers {}",
        families()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every registry name is in the lists (the help texts cannot drift from the table).
    #[test]
    fn every_registry_solver_is_named() {
        for e in SOLVERS {
            assert!(names().split(", ").any(|n| n == e.name()), "{}", names());
            assert!(described().contains(&format!("{} (", e.name())));
            let family = e.name().split('-').next().unwrap();
            assert!(
                families().split(", ").any(|f| f == family),
                "{}",
                families()
            );
        }
        assert!(about().contains("newton"), "{}", about());
    }
}
