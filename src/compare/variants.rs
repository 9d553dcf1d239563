//! Solver variants by name, through the registry ([`ccp_solvers::registry`]): a variant name
//! is a solver name followed by `-`-separated modifiers (`nsgs-cold-random-w1.3`,
//! `clarabel-relaxed-dual`); `--variants all` expands each plain name into the variants its
//! registry entry lists (only when asked: the default `--variants none` compares the names
//! as given). [`describe`] says in one line what a variant is, for `summary.md`.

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

/// What modifier `m` of solver `solver` does (the registry's modifier docs,
/// `ccp_solvers::registry`, and the settings fields they set).
fn modifier_meaning(solver: &str, m: &str) -> String {
    let nsgs = solver == "nsgs";
    let newton = solver == "newton";
    match m {
        "cold" => "`cold`: starts from zero impulses, not from the recorded warm start".into(),
        "random" if nsgs => format!(
            "`random`: visits the contacts in a fresh random order every sweep (seed {})",
            ccp_solvers::registry::RANDOM_ORDER_SEED
        ),
        "sym" if nsgs => "`sym`: symmetric sweeps, alternately forward and backward".into(),
        f if nsgs && f.starts_with('f') => format!(
            "`{f}`: {} focus sweeps after each full sweep, over the contacts still above the tolerance and two rings of neighbours",
            &f[1..]
        ),
        w if nsgs && w.starts_with('w') => format!(
            "`{w}`: relaxation omega = {} (r <- (1 - omega) r_old + omega r_local)",
            &w[1..]
        ),
        "primal" => "`primal`: the velocity-form QP (unknowns the body velocities, P = M)".into(),
        "dual" => "`dual`: the impulse-form QP (unknowns the contact impulses, P = W)".into(),
        "auto" => "`auto`: primal form when the problem has a Jacobian, dual otherwise".into(),
        "faer" => "`faer`: faer's sparse LDLt factorisation instead of QDLDL".into(),
        "qdldl" => "`qdldl`: the QDLDL factorisation (Clarabel's default)".into(),
        "face" if newton => {
            "`face`: solves in the Delassus (face-space) form instead of the body-space one".into()
        }
        "nofallback" if newton => {
            "`nofallback`: no fallback attempts when the configured solve fails".into()
        }
        "nopivot" if newton => "`nopivot`: no pivots in the active-set phase".into(),
        "noflat" if newton => "`noflat`: a flat exact-shift phase is not cut short".into(),
        "hybrid" if newton => format!(
            "`hybrid`: NSGS presolve (nsgs-f3) to {:e}, then {} active-set iterations from that start before the interior point",
            ccp_solvers::newton::HYBRID_PRESOLVE_TOL,
            ccp_solvers::newton::HYBRID_START_POLISH
        ),
        "norestart" if solver == "apgd" => {
            "`norestart`: no gradient restart of the momentum (plain FISTA)".into()
        }
        "nodiag" if solver == "apgd" => {
            "`nodiag`: one step size for every contact, no 1/tr(W_aa) scaling".into()
        }
        "rows" if solver == "apgd" => {
            "`rows`: a step size per row, 1/W_kk, with the projection in that metric".into()
        }
        "cr" if solver == "apgd" => {
            "`cr`: the momentum restarts after each taken coarse correction".into()
        }
        c if solver == "apgd" && c.starts_with('c') => format!(
            "`{c}`: a truncated coarse correction (one sparse LDLt on the smooth subspace of the iterate's cases) every {} steps",
            &c[1..]
        ),
        p if solver == "apgd" && p.starts_with('p') => format!(
            "`{p}`: proximal weight {} of the coarse correction, relative to each unknown's diagonal",
            &p[1..]
        ),
        "fixed" if solver == "admm" => {
            "`fixed`: the penalty stays at its initial value (no residual balancing)".into()
        }
        r if solver == "admm" && r.starts_with('r') => format!(
            "`{r}`: initial penalty rho = {} times each contact's mean diagonal of W",
            &r[1..]
        ),
        "pretol" if newton => format!(
            "`pretol`: NSGS presolve to the solve's own tolerance (from {:e} up, at most {} sweeps)",
            ccp_solvers::newton::PRETOL_FLOOR,
            ccp_solvers::newton::PRETOL_SWEEPS
        ),
        other => format!("`{other}`"),
    }
}

/// The settings a plain solver name stands for (what its variants' modifiers change).
fn defaults(solver: &str) -> &'static str {
    match solver {
        "nsgs" => {
            "warm start from the recorded impulses, contacts in index order, relaxation 1, no focus sweeps"
        }
        "clarabel" | "clarabel-relaxed" => {
            "QP form auto (primal with a Jacobian, dual otherwise), QDLDL factorisation"
        }
        "newton" => {
            "warm start from the recorded impulses, body-space form, fallback attempts, pivots, no presolve"
        }
        "apgd" => {
            "warm start from the recorded impulses, gradient restart, step scaled by 1/tr(W_aa) per contact"
        }
        _ => "its registry defaults",
    }
}

/// One line saying what variant `name` is: the solver, then what each modifier changes (or the
/// defaults, for a plain name). E.g. `nsgs-cold`: "nonsmooth Gauss-Seidel, exact Coulomb law;
/// `cold`: starts from zero impulses, not from the recorded warm start".
pub fn describe(name: &str) -> String {
    let Ok(spec) = name.parse::<SolverSpec>() else {
        return format!("`{name}`");
    };
    let solver = spec.name();
    let about = registry::entry(solver).map_or("", |e| e.about);
    let mods = spec.settings().modifiers();
    if mods.is_empty() {
        format!("{about}; defaults: {}", defaults(solver))
    } else {
        let m: Vec<String> = mods.iter().map(|m| modifier_meaning(solver, m)).collect();
        format!("{about}; {}", m.join("; "))
    }
}

/// The `## Variants` section of `summary.md`: one line per variant.
pub fn legend(names: &[String]) -> String {
    let mut s = String::from("## Variants\n\n");
    for n in names {
        s.push_str(&format!("- `{n}`: {}\n", describe(n)));
    }
    s.push('\n');
    s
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
    fn every_default_variant_is_described() {
        // Every modifier of every registry variant has its own words (none falls through to
        // the bare name).
        for e in registry::SOLVERS {
            for v in e.variants {
                let d = describe(v);
                assert!(d.starts_with(e.about), "{v}: {d}");
                let spec: SolverSpec = v.parse().unwrap();
                for m in spec.settings().modifiers() {
                    assert!(d.contains(&format!("`{m}`: ")), "{v}: {d}");
                }
            }
        }
        assert!(describe("nsgs-cold-w1.3").contains("relaxation omega = 1.3"));
        assert!(describe("nsgs").contains("defaults: warm start"));
        assert!(legend(&["nsgs".into(), "newton".into()]).lines().count() == 5);
    }

    #[test]
    fn a_variant_carries_its_tolerance() {
        assert_eq!(parse_variant("nsgs-cold", 1e-3).unwrap().tol(), 1e-3);
        let e = parse_variant("nsgs", -1.0).unwrap_err().to_string();
        assert!(e.starts_with("solver variant 'nsgs': "), "{e}");
    }
}
