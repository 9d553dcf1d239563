//! The solver registry: the one place where solver names (`nsgs`, `clarabel`,
//! `clarabel-relaxed`) and variant names (`nsgs-f3`, `nsgs-cold-random-w1.3`, `clarabel-dual`,
//! `clarabel-relaxed-dual`, `clarabel-dual-faer`, ...) become typed solver specifications, shared
//! by scene files, every `--solver` option, `compare --solvers`, hard cases, benches and
//! studies.
//!
//! - Each solver owns its settings type (`NsgsSettings`, `ClarabelSettings`) with `Default`
//!   and `validate`, and implements [`SolverSettings`] for it: tolerance and iteration-cap
//!   overrides, building the solver, and the *modifiers* of its variant names.
//! - A [`SolverSpec`] is an enum of those settings: a complete, typed description of one
//!   solver. [`SolverSpec::build`] makes the solver, [`SolverSpec::label`] names the variant
//!   in CSV files (the solver's name plus whatever differs from its defaults), and
//!   `label().parse::<SolverSpec>()` gives the spec back (tolerance aside).
//! - [`SOLVERS`] is the table: one [`Entry`] per solver name, with its default spec and the
//!   variants `compare --variants all` expands the plain name into.
//!
//! A variant name is a solver name followed by `-`-separated modifiers, each applied by the
//! solver's [`SolverSettings::apply_modifier`]: NSGS `cold` (no warm start), `random` (random
//! order, seed [`RANDOM_ORDER_SEED`]), `sym` (symmetric: alternately forward and backward),
//! `fK` (K focus sweeps per full sweep), `wX` (relaxation ω = X), `aaM` (Anderson acceleration
//! of depth M), `cK` (a truncated coarse correction every K sweeps), `pX` (its proximal
//! weight); Clarabel `primal` / `dual` /
//! `auto` (QP form) and `faer` / `qdldl` (LDLᵀ backend); APGD `cold`, `norestart` (no gradient
//! restart), `nodiag` (no per-contact scaling), `rows` (per-row
//! scaling 1/W_kk); ADMM `cold`, `fixed` (no penalty
//! rebalancing), `rX` (initial penalty). The longest matching solver name wins
//! (`clarabel-relaxed-dual` is `clarabel-relaxed` with `dual`).
//!
//! # Adding a solver
//!
//! 1. Write the solver in its own module (`src/newton/mod.rs`): a settings struct
//!    (`NewtonSettings { tol, max_iter, .. }`) with `Default` and
//!    `validate(&self) -> Result<(), SettingsError>`, and the solver (`Newton`) implementing
//!    [`crate::Solver`] (`name`, `solve`, `tol`, `set_tol`).
//! 2. Implement [`SolverSettings`] (of the leaf module [`crate::settings`], which the solvers
//!    use without knowing the registry) for the settings type (next to it): `settings_basics!(Newton)`
//!    writes `tol`/`set_tol`, `validate` and `build` (`Box::new(Newton::new(self.clone()))`);
//!    by hand are `name` (the registry name, e.g. `"newton"`), `set_max_iter`, and
//!    `apply_modifier`/`modifiers` for its variant names (`Err(unknown_modifier(..))` for every
//!    modifier, and no modifiers, if it has none).
//! 3. Register it here: a variant `SolverSpec::Newton(NewtonSettings)`, its two arms in
//!    [`SolverSpec::settings`] and [`SolverSpec::settings_mut`] (the compiler points at them),
//!    and one [`Entry`] in [`SOLVERS`]. Nothing else: scenes, the CLI, `compare`, hard cases
//!    and the overlap guard find it through the table. (`registry_claim` in this module's tests
//!    does exactly this for a stub solver.)

use crate::admm::AdmmSettings;
use crate::apgd::ApgdSettings;
use crate::clarabel::ClarabelSettings;
use crate::newton::NewtonSettings;
use crate::nsgs::NsgsSettings;
pub use crate::settings::{RANDOM_ORDER_SEED, SolverSettings, unknown_modifier};
use crate::{SettingsError, Solver};
use std::fmt;
use std::str::FromStr;

/// A typed solver specification: one solver's complete settings.
#[derive(Clone, Debug, PartialEq)]
pub enum SolverSpec {
    /// Nonsmooth Gauss–Seidel ([`crate::nsgs`]).
    Nsgs(NsgsSettings),
    /// Clarabel, exact law by the fixed point or the relaxed QP ([`crate::clarabel`]).
    Clarabel(ClarabelSettings),
    /// Newton on the exact law: interior-point phase and active-set polish ([`crate::newton`]).
    Newton(NewtonSettings),
    /// Accelerated projected gradient with restart on the exact law ([`crate::apgd`]).
    Apgd(ApgdSettings),
    /// ADMM with an adaptive penalty on the exact law ([`crate::admm`]).
    Admm(AdmmSettings),
    /// The stub of the registry test (`registry_claim`).
    #[cfg(test)]
    Stub(stub::StubSettings),
}

impl SolverSpec {
    /// The settings behind the registry's interface.
    pub fn settings(&self) -> &dyn SolverSettings {
        match self {
            SolverSpec::Nsgs(s) => s,
            SolverSpec::Clarabel(s) => s,
            SolverSpec::Newton(s) => s,
            SolverSpec::Apgd(s) => s,
            SolverSpec::Admm(s) => s,
            #[cfg(test)]
            SolverSpec::Stub(s) => s,
        }
    }

    /// The settings behind the registry's interface, mutably.
    pub fn settings_mut(&mut self) -> &mut dyn SolverSettings {
        match self {
            SolverSpec::Nsgs(s) => s,
            SolverSpec::Clarabel(s) => s,
            SolverSpec::Newton(s) => s,
            SolverSpec::Apgd(s) => s,
            SolverSpec::Admm(s) => s,
            #[cfg(test)]
            SolverSpec::Stub(s) => s,
        }
    }

    /// The default spec of the solver called `name` (a plain name of [`SOLVERS`]).
    pub fn named(name: &str) -> Option<SolverSpec> {
        entry(name).map(|e| (e.spec)())
    }

    /// The registry name of the solver (`"clarabel-relaxed"`).
    pub fn name(&self) -> &'static str {
        self.settings().name()
    }

    /// The tolerance.
    pub fn tol(&self) -> f64 {
        self.settings().tol()
    }

    /// This spec with tolerance `tol`.
    pub fn with_tol(mut self, tol: f64) -> SolverSpec {
        self.settings_mut().set_tol(tol);
        self
    }

    /// This spec with iteration cap `max_iter` (see [`SolverSettings::set_max_iter`]).
    pub fn with_max_iter(mut self, max_iter: usize) -> SolverSpec {
        self.settings_mut().set_max_iter(max_iter);
        self
    }

    /// Check the settings.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.settings().validate()
    }

    /// Build the solver (settings validated).
    pub fn build(&self) -> Result<Box<dyn Solver + Send>, SettingsError> {
        self.validate()?;
        Ok(self.settings().build())
    }

    /// Variant name for tables: the solver's name, plus whatever differs from its defaults
    /// (`nsgs`, `nsgs-cold-random-w1.3`, `clarabel-dual-faer`).
    pub fn label(&self) -> String {
        let mut s = self.name().to_string();
        for m in self.settings().modifiers() {
            s.push('-');
            s.push_str(&m);
        }
        s
    }
}

impl fmt::Display for SolverSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.label())
    }
}

/// One solver of the registry.
pub struct Entry {
    /// The solver's default spec (its settings' `Default`).
    pub spec: fn() -> SolverSpec,
    /// What it is (one line, for help texts).
    pub about: &'static str,
    /// The variants `compare --variants all` compares for the plain name.
    pub variants: &'static [&'static str],
}

impl Entry {
    /// The registry name.
    pub fn name(&self) -> &'static str {
        (self.spec)().name()
    }
}

/// The registry table, in a stable order (help texts, error messages).
pub const SOLVERS: &[Entry] = &[
    Entry {
        spec: || SolverSpec::Nsgs(NsgsSettings::default()),
        about: "nonsmooth Gauss-Seidel, exact Coulomb law",
        variants: &["nsgs", "nsgs-cold", "nsgs-random", "nsgs-w1.3"],
    },
    Entry {
        spec: || SolverSpec::Clarabel(ClarabelSettings::default()),
        about: "Clarabel, exact Coulomb law by the fixed point",
        variants: &["clarabel-primal", "clarabel-dual", "clarabel-primal-faer"],
    },
    Entry {
        spec: || {
            SolverSpec::Clarabel(ClarabelSettings {
                exact: false,
                ..ClarabelSettings::default()
            })
        },
        about: "Clarabel, one relaxed (associated) QP",
        variants: &["clarabel-relaxed-primal", "clarabel-relaxed-dual"],
    },
    Entry {
        spec: || SolverSpec::Newton(NewtonSettings::default()),
        about: "Newton on the exact law (interior point, then active-set Newton; sparse LDLt)",
        variants: &[
            "newton",
            "newton-cold",
            "newton-face",
            "newton-nofallback",
            "newton-nopivot",
            "newton-noflat",
            "newton-hybrid",
            "newton-pretol",
        ],
    },
    Entry {
        spec: || SolverSpec::Apgd(ApgdSettings::default()),
        about: "accelerated projected gradient with restart (Chrono's APGD), exact law",
        variants: &[
            "apgd",
            "apgd-cold",
            "apgd-norestart",
            "apgd-nodiag",
            "apgd-rows",
            "apgd-c50",
        ],
    },
    Entry {
        spec: || SolverSpec::Admm(AdmmSettings::default()),
        about: "ADMM with an adaptive penalty, exact law (sparse LDLt of W + rho)",
        variants: &["admm", "admm-cold", "admm-fixed", "admm-r1", "admm-r100"],
    },
    #[cfg(test)]
    Entry {
        spec: || SolverSpec::Stub(stub::StubSettings::default()),
        about: "the registry test's stub: zero impulses",
        variants: &["stub", "stub-loud"],
    },
];

/// The entry of a plain solver name.
pub fn entry(name: &str) -> Option<&'static Entry> {
    SOLVERS.iter().find(|e| e.name() == name)
}

/// The registry names, comma separated (for messages and help texts).
pub fn names() -> String {
    SOLVERS
        .iter()
        .map(Entry::name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A name the registry does not know, or a bad modifier of a known solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnknownSolver {
    /// No solver name matches.
    #[error(
        "unknown solver '{0}' (choose one of: {names}; variants add modifiers, e.g. nsgs-cold, nsgs-sym, nsgs-f3, nsgs-w1.3, clarabel-dual, clarabel-relaxed-dual-faer)",
        names = names()
    )]
    Name(String),
    /// A modifier the solver does not have.
    #[error("solver variant '{name}': {why}")]
    Modifier {
        /// The variant name given.
        name: String,
        /// What was wrong with which modifier.
        why: String,
    },
    /// The variant's settings are invalid.
    #[error("solver variant '{name}': {source}")]
    Settings {
        /// The variant name given.
        name: String,
        /// The invalid setting.
        source: SettingsError,
    },
}

impl FromStr for SolverSpec {
    type Err = UnknownSolver;

    /// A plain name or a variant name (see the module docs); the tolerance and caps are the
    /// solver's defaults.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim();
        // Longest name first: "clarabel-relaxed-dual" is clarabel-relaxed with "dual".
        let (e, rest) = SOLVERS
            .iter()
            .filter_map(|e| {
                let n = e.name();
                if name == n {
                    Some((e, ""))
                } else {
                    name.strip_prefix(n)
                        .and_then(|r| r.strip_prefix('-'))
                        .map(|r| (e, r))
                }
            })
            .max_by_key(|(e, _)| e.name().len())
            .ok_or_else(|| UnknownSolver::Name(name.to_string()))?;
        let mut spec = (e.spec)();
        for m in rest.split('-').filter(|m| !m.is_empty()) {
            spec.settings_mut()
                .apply_modifier(m)
                .map_err(|why| UnknownSolver::Modifier {
                    name: name.to_string(),
                    why,
                })?;
        }
        spec.validate().map_err(|source| UnknownSolver::Settings {
            name: name.to_string(),
            source,
        })?;
        Ok(spec)
    }
}

/// A trivial solver registered the way the module docs say (its module, its `SolverSpec`
/// variant with the two arms, its entry), used only through the registry by `registry_claim`.
#[cfg(test)]
mod stub {
    use crate::settings::{SolverSettings, unknown_modifier};
    use crate::{Ccp, SettingsError, SolveError, SolveInfo, Solver, Status};

    /// Settings: a tolerance, an iteration cap and one modifier (`loud`).
    #[derive(Clone, Debug, PartialEq)]
    pub struct StubSettings {
        pub tol: f64,
        pub max_iter: usize,
        pub loud: bool,
    }

    impl Default for StubSettings {
        fn default() -> Self {
            StubSettings {
                tol: 1e-6,
                max_iter: 1,
                loud: false,
            }
        }
    }

    impl StubSettings {
        fn validate(&self) -> Result<(), SettingsError> {
            if !(self.tol > 0.0) {
                return Err(SettingsError::OutOfRange {
                    name: "tol",
                    value: self.tol.to_string(),
                    why: "must be > 0",
                });
            }
            Ok(())
        }
    }

    /// Returns zero impulses and reports one iteration.
    pub struct Stub(pub StubSettings);

    impl Stub {
        fn new(s: StubSettings) -> Self {
            Stub(s)
        }
    }

    impl Solver for Stub {
        fn name(&self) -> String {
            "stub".into()
        }
        fn solve(&mut self, p: &Ccp, r: &mut [[f64; 3]]) -> Result<SolveInfo, SolveError> {
            p.validate()?;
            r.fill([0.0; 3]);
            Ok(SolveInfo {
                status: Status::Converged,
                iterations: 1,
                inner_iterations: 1,
                solver_residual: 0.0,
                time_s: 0.0,
                failed_contact: None,
                tightened_to: None,
                fallback: false,
                detail: format!("stub at tol {:e}", self.0.tol),
            })
        }
        fn tol(&self) -> f64 {
            self.0.tol
        }
        fn set_tol(&mut self, tol: f64) {
            self.0.tol = tol;
        }
    }

    impl SolverSettings for StubSettings {
        crate::settings::settings_basics!(Stub);
        fn name(&self) -> &'static str {
            "stub"
        }
        fn set_max_iter(&mut self, max_iter: usize) {
            self.max_iter = max_iter;
        }
        fn apply_modifier(&mut self, m: &str) -> Result<(), String> {
            match m {
                "loud" => self.loud = true,
                _ => return Err(unknown_modifier(m, "stub", "loud")),
            }
            Ok(())
        }
        fn modifiers(&self) -> Vec<String> {
            if self.loud {
                vec!["loud".into()]
            } else {
                vec![]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clarabel::{Form, LinearSolver};
    use crate::nsgs::Order;

    /// The registry claim: the stub above is registered in one place (its module, its
    /// `SolverSpec` variant and entry) and everything else reaches it through the registry.
    #[test]
    fn registry_claim() {
        use crate::testing::{RandomCcpOptions, random_ccp};
        assert!(names().ends_with(", stub"), "{}", names());
        let e = "stub-quiet".parse::<SolverSpec>().unwrap_err().to_string();
        assert!(e.contains("unknown modifier 'quiet' for stub"), "{e}");
        let spec: SolverSpec = "stub-loud".parse().unwrap();
        assert_eq!(spec.label(), "stub-loud");
        let spec = spec.with_tol(1e-3).with_max_iter(5);
        assert_eq!(
            spec,
            SolverSpec::Stub(stub::StubSettings {
                tol: 1e-3,
                max_iter: 5,
                loud: true
            })
        );
        assert!(spec.clone().with_tol(0.0).build().is_err());
        let mut solver = spec.build().unwrap();
        assert_eq!((solver.name(), solver.tol()), ("stub".to_string(), 1e-3));
        solver.set_tol(1e-5);
        let p = random_ccp(7, RandomCcpOptions::packing(3, 3));
        let mut r = vec![[1.0; 3]; p.len()];
        let info = solver.solve(&p, &mut r).unwrap();
        assert_eq!(info.detail, "stub at tol 1e-5");
        assert!(r.iter().all(|x| *x == [0.0; 3]));
    }

    #[test]
    fn labels_round_trip() {
        for name in [
            "nsgs",
            "nsgs-cold",
            "nsgs-random",
            "nsgs-sym",
            "nsgs-f3",
            "nsgs-w1.3",
            "nsgs-cold-random-w1.3",
            "nsgs-aa5",
            "nsgs-c5",
            "nsgs-f3-c10",
            "nsgs-c5-p0.1",
            "clarabel",
            "clarabel-dual",
            "clarabel-relaxed",
            "clarabel-dual-faer",
            "clarabel-relaxed-dual",
            "clarabel-primal-faer",
            "newton-pretol",
            "newton-hybrid-pretol",
        ] {
            let s: SolverSpec = name.parse().unwrap();
            assert_eq!(s.label(), name, "{name}");
            assert_eq!(s.label().parse::<SolverSpec>().unwrap(), s, "{name}");
        }
        let SolverSpec::Clarabel(c) = "clarabel-primal".parse().unwrap() else {
            panic!("clarabel-primal is not Clarabel")
        };
        assert_eq!(c.form, Form::Primal);
        let SolverSpec::Nsgs(n) = "nsgs-cold-random-w1.3".parse().unwrap() else {
            panic!("not NSGS")
        };
        assert!(!n.warm_start && n.relaxation == 1.3);
        assert_eq!(
            n.order,
            Order::Random {
                seed: RANDOM_ORDER_SEED
            }
        );
        let SolverSpec::Clarabel(c) = "clarabel-relaxed-dual-faer".parse().unwrap() else {
            panic!("not Clarabel")
        };
        assert!(!c.exact && c.form == Form::Dual && c.linear_solver == LinearSolver::Faer);
    }

    #[test]
    fn every_entry_is_found_by_its_name_and_its_variants_parse() {
        for e in SOLVERS {
            assert_eq!(entry(e.name()).unwrap().name(), e.name());
            assert_eq!(SolverSpec::named(e.name()).unwrap(), (e.spec)());
            for v in e.variants {
                assert_eq!(v.parse::<SolverSpec>().unwrap().name(), e.name(), "{v}");
            }
        }
    }

    #[test]
    fn bad_names_are_one_line_errors() {
        let e = "gauss".parse::<SolverSpec>().unwrap_err().to_string();
        assert!(
            e.starts_with(
                "unknown solver 'gauss' (choose one of: nsgs, clarabel, clarabel-relaxed"
            ),
            "{e}"
        );
        for bad in [
            "gauss",
            "nsgs-dual",
            "nsgs-wx",
            "nsgs-w2.5",
            "nsgs-fx",
            "clarabel-cold",
            "clarabelx",
        ] {
            let e = bad.parse::<SolverSpec>().unwrap_err().to_string();
            assert!(
                !e.contains('\n') && e.contains(bad.split('-').next().unwrap()),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn numeric_suffix_errors_name_the_expected_form() {
        for (bad, form) in [
            ("nsgs-wx", "relaxation 'wx' is not wNUMBER"),
            ("nsgs-f2.5", "focus 'f2.5' is not fCOUNT"),
            ("nsgs-aax", "anderson depth 'aax' is not aaDEPTH"),
            ("nsgs-c-3", "unknown modifier 'c'"),
            (
                "nsgs-i1e",
                "inexact coarse solve 'i1e' is not iCG_ITERATIONS",
            ),
            ("apgd-cx", "coarse period 'cx' is not cSTEPS"),
            ("apgd-pq", "proximal weight 'pq' is not pNUMBER"),
            ("admm-rz", "penalty 'rz' is not rNUMBER"),
        ] {
            let e = bad.parse::<SolverSpec>().unwrap_err().to_string();
            assert!(e.contains(form), "{bad}: {e}");
        }
        let SolverSpec::Nsgs(n) = "nsgs-aa4-c25-p0.5-i30-f2-w1.2".parse().unwrap() else {
            panic!()
        };
        assert_eq!(
            (n.anderson, n.coarse, n.coarse_prox, n.coarse_pcg, n.focus),
            (4, 25, 0.5, 30, 2)
        );
        assert_eq!(n.relaxation, 1.2);
    }

    #[test]
    fn overrides_and_invalid_settings() {
        let s = SolverSpec::named("nsgs")
            .unwrap()
            .with_tol(1e-4)
            .with_max_iter(7);
        let SolverSpec::Nsgs(n) = &s else { panic!() };
        assert_eq!((n.tol, n.max_iter), (1e-4, 7));
        assert_eq!(s.label(), "nsgs");
        let c = SolverSpec::named("clarabel")
            .unwrap()
            .with_max_iter(usize::MAX);
        let SolverSpec::Clarabel(cs) = &c else {
            panic!()
        };
        assert_eq!(cs.max_iter, u32::MAX);
        assert!(
            SolverSpec::named("nsgs")
                .unwrap()
                .with_tol(-1.0)
                .build()
                .is_err()
        );
        assert!(
            SolverSpec::named("clarabel")
                .unwrap()
                .with_tol(-1.0)
                .build()
                .is_err()
        );
    }
}
