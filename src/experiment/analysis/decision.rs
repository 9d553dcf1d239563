//! How a verdict is decided: a statistic, its error and a margin, read three ways — *holds*,
//! *does not hold*, or *not resolved* with the number of runs that would resolve it.
//!
//! **The rule** (issue 37). Every claim of the paper is put as a statistic `x` of the valid runs
//! and a **band**, the values at which the compared curves count as the same (for the claims of
//! sameness (a)–(c): `x` at most the margin; for the claim of a difference (d): `x` outside it).
//! The statistic's error is `k·SE + ε`: `SE` its standard error from the spread across runs
//! (delete-one jackknife, [`jackknife`]), `k` = [`K_SE`] = 2, and `ε` the numerical error of the
//! statistic when it has been measured (`None` today: then the decision rests on the statistical
//! error alone, and the report says so). The **effect** is the distance from `x` to the band's
//! nearest edge. The claim is *decided* when its error is smaller than the effect:
//!
//! - **holds**: decided, and `x` is on the claim's side of the edge;
//! - **does not hold**: decided, and `x` is on the other side (the effect is resolved and
//!   contradicts the claim);
//! - **not resolved at N = n, R = r runs** otherwise, with the runs that would resolve it:
//!   `R_needed = ⌈R · (k·SE / e)²⌉`, `e` the effect less the numerical error. The SE of a mean
//!   over independent runs falls as `1/√R`, so at `R' = R (k·SE/e)²` runs `k·SE'` equals `e`: an
//!   estimate (it assumes the statistic and the SE stay what they are), and none when the
//!   numerical error alone is not smaller than the effect (more runs cannot help then).
//!
//! **Squared statistics.** Most claims compare curves, and the distance of two noisy curves is
//! biased by their noise: the RMS of `p̄₁ − p̄₂` is about `√(D² + SE²)` when the true difference is
//! `D`, so a noisy pair of identical curves would look different. The statistic is therefore
//! the *mean squared difference less its noise* ([`msd_paired`], [`msd_two`]), an unbiased
//! estimate of `D²` (negative when the difference is all noise); it is shown as the RMS
//! `√max(0, x)` and the interval `√max(0, x ∓ k·SE)`, in units of the pattern's amplitude, and
//! its margin `δ` (in those units) is `δ²` on the squared scale. With a numerical error `ε` the
//! interval widens to `√max(0, x − k·SE) − ε … √max(0, x + k·SE) + ε` (a bias of the curves of
//! at most ε shifts their RMS distance by at most ε), so the effect on the squared scale is
//! `(δ − ε)² − x` below the margin and `x − (δ + ε)²` above it.
//!
//! **Combining.** A claim made of several tests (both preparations, every period, amplitude and
//! shape) holds when every test holds, does not hold when one is resolved against it, and is
//! otherwise not resolved ([`all_of`]). Its `R_needed`: one test resolved against the claim
//! decides it, so where some unresolved tests lean against the claim (their estimate on the
//! other side of the edge) it is the smallest `R_needed` among those; otherwise every test
//! must be resolved, and it is the largest.
//!
//! **Many tests against one claim.** A claim of sameness made of `m` tests (claim (b): every
//! period after the first, both components, both preparations: 36 tests at 10 periods) does
//! not hold as soon as one test is resolved against it. At `k = 2` each test has a chance of
//! about 2.3 % to be "resolved above the margin" by noise alone when its true value sits on
//! the margin, so among 36 such tests about one false "does not hold" is expected. A test that
//! leans against a claim of `m` tests is therefore resolved only at [`k_against`]`(m)`
//! standard errors, the Šidák level at which a false "does not hold" among the `m` is as rare
//! as for a single test at `k` (2.27 for 2 tests, 3.22 for 36). A test that leans for its
//! claim keeps `k`: the claim holds only when all of them hold (an intersection of tests, whose
//! false "holds" rate is at most that of one test). The intervals the reports print are the
//! `k`-SE ones; the runs needed follow the level of the side the test leans to.
//!
//! **The margin** [`SAME_MARGIN`] = 10 % of the pattern's amplitude: two period patterns whose RMS
//! distance is below a tenth of their peak-to-peak stress are the same for this study, above it
//! they differ. It is a choice (the paper says "within the statistical errors", which gets
//! stricter with every run added, so that a large enough ensemble would reject any claim of
//! sameness); the quasi-static limit study makes the same kind of choice with its 2 %.

/// Standard errors an effect must exceed to be resolved.
pub const K_SE: f64 = 2.0;
/// Standard errors a test that leans against its claim must exceed when the claim is made of
/// `family` tests (module docs): `k_m = √2 erfc⁻¹(α_m)` with `α_m = 1 − (1 − α₁)^(1/m)` and
/// `α₁ = erfc(K_SE/√2)`, the two-sided level of one test at [`K_SE`]; `K_SE` for one test.
pub fn k_against(family: usize) -> f64 {
    if family <= 1 {
        return K_SE;
    }
    let a1 = libm::erfc(K_SE / std::f64::consts::SQRT_2);
    let am = -libm::expm1(libm::log1p(-a1) / family as f64);
    // erfc(k/√2) falls monotonically in k: bisect on [K_SE, 40] (erfc(40/√2) ≈ 1e-350 < any α_m).
    let (mut lo, mut hi) = (K_SE, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if libm::erfc(mid / std::f64::consts::SQRT_2) > am {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Margin of sameness: RMS distance of two patterns as a fraction of the pattern amplitude (the
/// claims of sameness need less, the claim of a difference (d) more).
pub const SAME_MARGIN: f64 = 0.1;

/// Which side of the band the claim puts the statistic on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Claim {
    /// The curves are the same: the statistic is inside the band.
    Same,
    /// The curves differ: the statistic is outside the band.
    Differ,
}

/// How the statistic relates to the units the margin is given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// The statistic is in the margin's units.
    Linear,
    /// The statistic is a mean square whose root is in the margin's units (module docs); the
    /// band is then `(−∞, δ]` with `δ ≥ 0`.
    Squared,
}

/// One statistic with its error and the band of sameness.
#[derive(Clone, Debug, PartialEq)]
pub struct Test {
    /// The statistic.
    pub x: f64,
    /// Its standard error.
    pub se: f64,
    /// Its scale.
    pub scale: Scale,
    /// The band of sameness `[lo, hi]`, in the margin's units (`lo` may be −∞).
    pub band: (f64, f64),
    /// The claim.
    pub claim: Claim,
    /// Runs per preparation the SE comes from (the fewest, if they differ).
    pub runs: usize,
    /// Numerical error of the statistic in the margin's units; `None`: not measured.
    pub numerical: Option<f64>,
    /// Tests of the claim this test is one of (1: the claim is this test), module docs.
    pub family: usize,
}

/// The outcome of a test or of a verdict.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Decided for the claim.
    Holds,
    /// Decided against the claim.
    DoesNotHold,
    /// The error is not smaller than the effect.
    NotResolved {
        /// Runs per preparation the statistic comes from.
        runs: usize,
        /// Runs per preparation that would resolve it; `None` when more runs cannot.
        runs_needed: Option<u64>,
        /// The estimate lies on the side that contradicts the claim (so the test, once
        /// resolved, would not hold).
        against: bool,
    },
    /// No statistic or no error (why).
    NotComputable(String),
}

impl Test {
    /// A statistic in the margin's units, band `[−δ, δ]`.
    pub fn linear(x: f64, se: f64, margin: f64, claim: Claim, runs: usize) -> Test {
        Test {
            x,
            se,
            scale: Scale::Linear,
            band: (-margin, margin),
            claim,
            runs,
            numerical: None,
            family: 1,
        }
    }

    /// A mean square less its noise, band `(−∞, δ]` in root units.
    pub fn squared(x: f64, se: f64, margin: f64, claim: Claim, runs: usize) -> Test {
        Test {
            x,
            se,
            scale: Scale::Squared,
            band: (f64::NEG_INFINITY, margin),
            claim,
            runs,
            numerical: None,
            family: 1,
        }
    }

    /// As one of `family` tests of its claim (module docs).
    pub fn with_family(mut self, family: usize) -> Test {
        self.family = family.max(1);
        self
    }

    /// Whether the estimate lies on the side that contradicts the claim.
    fn leans_against(&self) -> bool {
        self.inside() != (self.claim == Claim::Same)
    }

    /// The standard errors the effect must exceed: [`K_SE`], or [`k_against`] of the family
    /// when the test leans against its claim.
    pub fn k(&self) -> f64 {
        if self.leans_against() {
            k_against(self.family)
        } else {
            K_SE
        }
    }

    /// With the numerical error `eps` (margin's units), `None` for not measured.
    pub fn with_numerical(mut self, eps: Option<f64>) -> Test {
        self.numerical = eps;
        self
    }

    /// The statistic in the margin's units (the root of a squared one, 0 if it is negative).
    pub fn value(&self) -> f64 {
        match self.scale {
            Scale::Linear => self.x,
            Scale::Squared => self.x.max(0.0).sqrt(),
        }
    }

    /// The statistical interval `x ± k·SE` in the margin's units.
    pub fn interval(&self) -> (f64, f64) {
        let (a, b) = (self.x - K_SE * self.se, self.x + K_SE * self.se);
        match self.scale {
            Scale::Linear => (a, b),
            Scale::Squared => (a.max(0.0).sqrt(), b.max(0.0).sqrt()),
        }
    }

    /// Whether the statistic is inside the band of sameness.
    fn inside(&self) -> bool {
        let v = self.value();
        self.band.0 <= v && v <= self.band.1
    }

    /// The effect less the numerical error, on the statistic's own scale: the room `k·SE` must
    /// fit in (module docs). Not positive when the numerical error alone is too large.
    pub fn effect(&self) -> f64 {
        let eps = self.numerical.unwrap_or(0.0);
        let inside = self.inside();
        [self.band.0, self.band.1]
            .into_iter()
            .filter(|b| b.is_finite())
            .map(|b| match self.scale {
                Scale::Linear => (self.x - b).abs() - eps,
                Scale::Squared if inside => {
                    let m = b - eps;
                    if m <= 0.0 {
                        f64::NEG_INFINITY
                    } else {
                        m * m - self.x
                    }
                }
                Scale::Squared => self.x - (b + eps) * (b + eps),
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Runs per preparation that would resolve the test: `⌈R (k SE / e)²⌉`, at least R + 1;
    /// `None` when the effect is not larger than the numerical error.
    pub fn runs_needed(&self) -> Option<u64> {
        let e = self.effect();
        if !(e > 0.0) {
            return None;
        }
        let r = self.runs as f64 * (self.k() * self.se / e).powi(2);
        // Saturates for absurd counts (an SE much larger than the effect); still a number.
        Some((r.ceil().min(u64::MAX as f64) as u64).max(self.runs as u64 + 1))
    }

    /// The decision (module docs).
    pub fn decide(&self) -> Decision {
        if !self.x.is_finite() {
            return Decision::NotComputable("the statistic is undefined".into());
        }
        if !self.se.is_finite() {
            return Decision::NotComputable("the statistic has no standard error".into());
        }
        if self.k() * self.se < self.effect() {
            if self.leans_against() {
                Decision::DoesNotHold
            } else {
                Decision::Holds
            }
        } else {
            Decision::NotResolved {
                runs: self.runs,
                runs_needed: self.runs_needed(),
                against: self.leans_against(),
            }
        }
    }
}

/// A claim made of several decisions (module docs): not computable if one is (the reasons
/// joined), does not hold if one is decided against it, holds if all hold, else not resolved
/// with the largest number of runs needed (none if one of them cannot be resolved by runs).
pub fn all_of(ds: &[Decision]) -> Decision {
    let why: Vec<&str> = ds
        .iter()
        .filter_map(|d| match d {
            Decision::NotComputable(w) => Some(w.as_str()),
            _ => None,
        })
        .collect();
    if !why.is_empty() {
        let mut w: Vec<&str> = Vec::new();
        for x in why {
            if !w.contains(&x) {
                w.push(x);
            }
        }
        return Decision::NotComputable(w.join("; "));
    }
    if ds.contains(&Decision::DoesNotHold) {
        return Decision::DoesNotHold;
    }
    let open: Vec<(usize, Option<u64>, bool)> = ds
        .iter()
        .filter_map(|d| match d {
            Decision::NotResolved {
                runs,
                runs_needed,
                against,
            } => Some((*runs, *runs_needed, *against)),
            _ => None,
        })
        .collect();
    if open.is_empty() {
        return if ds.is_empty() {
            Decision::NotComputable("no test".into())
        } else {
            Decision::Holds
        };
    }
    let runs = open.iter().map(|o| o.0).min().unwrap_or(0);
    let leaning: Vec<Option<u64>> = open.iter().filter(|o| o.2).map(|o| o.1).collect();
    let runs_needed = if leaning.is_empty() {
        // Every test must be resolved for the claim: the largest count (none if one cannot).
        open.iter()
            .map(|o| o.1)
            .try_fold(0u64, |m, n| n.map(|n| m.max(n)))
    } else {
        // One test resolved against the claim decides it: the smallest count among those.
        leaning.iter().flatten().copied().min()
    };
    Decision::NotResolved {
        runs,
        runs_needed,
        against: !leaning.is_empty(),
    }
}

/// Delete-one jackknife standard error of `stat` over groups of runs: in each group, the
/// statistic is recomputed with each run left out, `SE_g² = (n−1)/n Σ (θ_i − θ̄)²`; the groups are
/// independent, so their variances add. NaN if a group has fewer than two runs or a
/// recomputed statistic is undefined.
pub fn jackknife<T: Clone>(groups: &[Vec<T>], stat: impl Fn(&[Vec<T>]) -> f64) -> f64 {
    let mut var = 0.0;
    for g in 0..groups.len() {
        let n = groups[g].len();
        if n < 2 {
            return f64::NAN;
        }
        let theta: Vec<f64> = (0..n)
            .map(|i| {
                let mut gs = groups.to_vec();
                gs[g].remove(i);
                stat(&gs)
            })
            .collect();
        if theta.iter().any(|t| !t.is_finite()) {
            return f64::NAN;
        }
        let m = theta.iter().sum::<f64>() / n as f64;
        var += (n as f64 - 1.0) / n as f64 * theta.iter().map(|t| (t - m) * (t - m)).sum::<f64>();
    }
    var.sqrt()
}

/// Mean over phases of the squared ensemble mean of per-run curves `d[run][phase]`, less its
/// noise: at each phase with n ≥ 2 values present, `(Σd)² − Σd²` over `n(n−1)` (the mean of
/// `d_r d_s` over pairs of different runs, an unbiased estimate of the squared true mean;
/// equal to `d̄² − SE²`). Returns the mean over those phases and their number (NaN, 0 if none).
pub fn msd_paired(d: &[Vec<f64>]) -> (f64, usize) {
    let m = d.first().map_or(0, |c| c.len());
    let (mut sum, mut used) = (0.0, 0usize);
    for ph in 0..m {
        let (mut s, mut s2, mut n) = (0.0, 0.0, 0usize);
        for c in d {
            let v = c[ph];
            if !v.is_nan() {
                s += v;
                s2 += v * v;
                n += 1;
            }
        }
        if n >= 2 {
            sum += (s * s - s2) / (n * (n - 1)) as f64;
            used += 1;
        }
    }
    if used == 0 {
        (f64::NAN, 0)
    } else {
        (sum / used as f64, used)
    }
}

/// Mean over phases of `(ā − b̄)² − SE_a² − SE_b²` for two independent sets of per-run curves
/// (an unbiased estimate of the squared difference of their true means), over the phases where
/// both have a standard error; returns it and their number (NaN, 0 if none).
pub fn msd_two(a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, usize) {
    let (ma, sa) = super::Group::ensemble(a);
    let (mb, sb) = super::Group::ensemble(b);
    let (mut sum, mut used) = (0.0, 0usize);
    for i in 0..ma.len().min(mb.len()) {
        let q = (ma[i] - mb[i]).powi(2) - sa[i] * sa[i] - sb[i] * sb[i];
        if q.is_finite() {
            sum += q;
            used += 1;
        }
    }
    if used == 0 {
        (f64::NAN, 0)
    } else {
        (sum / used as f64, used)
    }
}

/// Peak-to-peak range of the finite values (NaN if none).
pub fn amplitude(v: &[f64]) -> f64 {
    let (lo, hi) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if lo <= hi { hi - lo } else { f64::NAN }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_family_level_is_the_sidak_level_of_one_test_at_k_se() {
        assert_eq!(k_against(1), K_SE);
        assert_eq!(k_against(0), K_SE);
        // Reference values: the normal quantile of 1 - a_m/2, a_m = 1 - (1 - a_1)^(1/m).
        for (m, k) in [
            (2, 2.273185951560801),
            (4, 2.524858979938579),
            (36, 3.2175917277588093),
        ] {
            assert!((k_against(m) - k).abs() < 1e-9, "{m}: {}", k_against(m));
        }
    }

    #[test]
    fn a_test_against_a_claim_of_many_tests_needs_the_family_level() {
        // Root statistic 0.2 against the margin 0.1: x = 0.04, effect 0.03 on the squared scale.
        let against = |se: f64, family: usize| {
            Test::squared(0.04, se, 0.1, Claim::Same, 5)
                .with_family(family)
                .decide()
        };
        // 0.03 = 2.5 SE: resolved for one test, not for one of 36 (3.22 SE).
        assert_eq!(against(0.012, 1), Decision::DoesNotHold);
        match against(0.012, 36) {
            Decision::NotResolved {
                against: true,
                runs_needed: Some(n),
                ..
            } => assert_eq!(
                n,
                (5.0f64 * (3.2175917277588093f64 * 0.012 / 0.03).powi(2)).ceil() as u64
            ),
            d => panic!("{d:?}"),
        }
        // A test leaning for its claim keeps K_SE: 0.03 = 2.5 SE holds in a family of 36.
        let for_it = Test::squared(0.0001, 0.0039, 0.1, Claim::Same, 5).with_family(36);
        assert!(for_it.effect() > 2.5 * 0.0039 - 1e-12);
        assert_eq!(for_it.decide(), Decision::Holds);
    }

    fn same(x: f64, se: f64) -> Decision {
        Test::squared(x, se, 0.1, Claim::Same, 4).decide()
    }

    #[test]
    fn a_resolved_effect_decides_either_way() {
        // RMS 0.03 ± (interval up to √(0.0009 + 0.002) = 0.054) < 0.1: holds.
        assert_eq!(same(0.0009, 0.001), Decision::Holds);
        // RMS 0.2, interval down to √(0.04 − 0.01) = 0.17 > 0.1: does not hold.
        assert_eq!(same(0.04, 0.005), Decision::DoesNotHold);
        // A difference claim, resolved both ways.
        let d = |x, se| Test::linear(x, se, 0.1, Claim::Differ, 4).decide();
        assert_eq!(d(2.0, 0.3), Decision::Holds);
        assert_eq!(d(-0.01, 0.02), Decision::DoesNotHold);
    }

    #[test]
    fn an_unresolved_effect_says_how_many_runs_would_resolve_it() {
        // Effect δ² − x = 0.01 − 0.0064 = 0.0036; k SE = 0.006: R' = 4 (0.006/0.0036)² = 11.1.
        let t = Test::squared(0.0064, 0.003, 0.1, Claim::Same, 4);
        assert!((t.effect() - 0.0036).abs() < 1e-15);
        assert_eq!(
            t.decide(),
            Decision::NotResolved {
                runs: 4,
                runs_needed: Some(12),
                against: false,
            }
        );
        // At R' runs the SE would be SE √(R/R'), and the test decided.
        let at = Test {
            se: 0.003 * (4.0f64 / 12.0).sqrt(),
            runs: 12,
            ..t.clone()
        };
        assert_eq!(at.decide(), Decision::Holds);
        // Pure noise (x < 0) far from the margin is decided, close to it not.
        assert_eq!(same(-0.001, 0.004), Decision::Holds);
        assert!(matches!(same(-0.001, 0.006), Decision::NotResolved { .. }));
    }

    #[test]
    fn a_numerical_error_widens_the_interval_and_can_block_the_decision() {
        let t = Test::squared(0.0009, 0.001, 0.1, Claim::Same, 4);
        assert_eq!(
            t.clone().with_numerical(Some(0.02)).decide(),
            Decision::Holds
        );
        // 0.054 + 0.05 > 0.1: the numerical error makes it unresolved.
        let n = t.clone().with_numerical(Some(0.05));
        assert!(matches!(
            n.decide(),
            Decision::NotResolved {
                runs_needed: Some(_),
                ..
            }
        ));
        // ε ≥ the distance to the margin: no number of runs resolves it.
        let n = t.with_numerical(Some(0.08));
        assert_eq!(
            n.decide(),
            Decision::NotResolved {
                runs: 4,
                runs_needed: None,
                against: false,
            }
        );
    }

    #[test]
    fn a_claim_of_several_tests() {
        let nr = |n| Decision::NotResolved {
            runs: 3,
            runs_needed: Some(n),
            against: false,
        };
        let against = |n| Decision::NotResolved {
            runs: 3,
            runs_needed: Some(n),
            against: true,
        };
        assert_eq!(all_of(&[Decision::Holds, Decision::Holds]), Decision::Holds);
        assert_eq!(
            all_of(&[nr(5), Decision::DoesNotHold]),
            Decision::DoesNotHold
        );
        assert_eq!(all_of(&[nr(5), Decision::Holds, nr(9)]), nr(9));
        // A test leaning against the claim decides it alone: its count, not the largest.
        assert_eq!(all_of(&[nr(150_000), against(7), against(12)]), against(7));
        // ... and a test that more runs cannot resolve does not block the others then.
        let never = Decision::NotResolved {
            runs: 3,
            runs_needed: None,
            against: false,
        };
        assert_eq!(all_of(&[never.clone(), against(7)]), against(7));
        assert_eq!(
            all_of(&[never, nr(4)]),
            Decision::NotResolved {
                runs: 3,
                runs_needed: None,
                against: false
            }
        );
        assert!(matches!(
            all_of(&[nr(5), Decision::NotComputable("x".into())]),
            Decision::NotComputable(_)
        ));
    }

    #[test]
    fn the_noise_is_taken_out_of_the_squared_difference() {
        // Two runs: d = (1, 3) at one phase: mean 2, d̄² − SE² = 4 − 1 = 3 = 1·3.
        assert_eq!(msd_paired(&[vec![1.0], vec![3.0]]), (3.0, 1));
        assert_eq!(msd_paired(&[vec![1.0, f64::NAN], vec![3.0, 2.0]]), (3.0, 1));
        // Identical means: (ā − b̄)² = 0, less both SE².
        let (q, n) = msd_two(&[vec![0.0], vec![2.0]], &[vec![1.0], vec![1.0]]);
        assert_eq!((q, n), (-1.0, 1));
        // Jackknife of the mean is the usual SE s/√n.
        let runs = vec![vec![1.0], vec![2.0], vec![4.0]];
        let se = jackknife(std::slice::from_ref(&runs), |g| {
            g[0].iter().map(|r| r[0]).sum::<f64>() / g[0].len() as f64
        });
        let (_, se0) = super::super::mean_se(&[1.0, 2.0, 4.0]);
        assert!((se - se0).abs() < 1e-12, "{se} {se0}");
        assert_eq!(amplitude(&[1.0, f64::NAN, -2.0]), 3.0);
    }
}
