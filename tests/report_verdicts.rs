//! The verdicts of `summary.md` and how they are decided (issue 39 item 4, issue 37 items 3 and
//! 5).
//!
//! On `kneader experiment --preset tiny`, the report prints no verdict for data it shows to be
//! invalid or empty. A run whose largest disc–disc overlap exceeds the overlap budget is left
//! out of the verdicts (and counted); with fewer than three valid runs a verdict reads `not
//! computable: run invalid: ...`; one period after the transient makes (b) `not computable: one
//! period after the transient`; with two periods in the pattern the table says that periods 2
//! and 3 are equal by construction; `NaN` appears nowhere; the numerical error reads `not
//! measured`, and the report says the decisions rest on the statistical error alone. The tiny
//! preset runs without the overlap guard, so the budget does not change the runs (only their
//! validity): the same runs are judged against several budgets.
//!
//! On constructed ensembles (patterns and noise chosen, `verdicts_of`), each kind of verdict:
//! resolved and holding, resolved and not holding, and not resolved with the runs that would
//! resolve it, that number recomputed here from the statistic's definition
//! (`src/experiment/analysis/decision.rs`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "kneader-report-verdicts-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `kneader experiment --preset tiny --out OUT EXTRA...`; returns `summary.md` and stderr. The
/// exit status is not asserted (a run over the overlap budget may end with a distinct code);
/// the summary must be written and nothing may panic.
fn tiny(out: &Path, extra: &[&str]) -> (String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args([
            "experiment",
            "--preset",
            "tiny",
            "--out",
            out.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!err.contains("panicked"), "{err}");
    let summary = std::fs::read_to_string(out.join("summary.md"))
        .unwrap_or_else(|e| panic!("no summary.md ({e}): {err}"));
    (summary, err)
}

/// Largest `disc_overlap` of each run (compaction and kneading samples), read from the run
/// files independently of the report: `(id, prep, overlap)`.
fn overlaps(out: &Path) -> Vec<(String, String, f64)> {
    let mut v = Vec::new();
    let mut dirs: Vec<_> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dirs.sort();
    for d in dirs {
        let mut worst: f64 = 0.0;
        for f in ["compaction.csv", "series.csv"] {
            let s = std::fs::read_to_string(d.join(f)).unwrap();
            let mut lines = s.lines();
            let head: Vec<&str> = lines.next().unwrap().split(',').collect();
            let col = head.iter().position(|&c| c == "disc_overlap").unwrap();
            for l in lines {
                let x: f64 = l.split(',').nth(col).unwrap().parse().unwrap();
                worst = worst.max(x);
            }
        }
        let id = d.file_name().unwrap().to_string_lossy().to_string();
        let prep = id.split('-').next().unwrap().to_string();
        v.push((id, prep, worst));
    }
    v
}

/// The verdict rows of the main table: `(claim, statistic, numerical error, verdict)`.
fn verdict_rows(summary: &str) -> Vec<[String; 4]> {
    let table = summary
        .split("| claim | statistic | numerical error | verdict |")
        .nth(1)
        .expect("verdict table");
    table
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            assert_eq!(c.len(), 4, "{l}");
            [c[0], c[1], c[2], c[3]].map(String::from)
        })
        .collect()
}

fn row<'a>(rows: &'a [[String; 4]], claim: &str) -> &'a [String; 4] {
    rows.iter()
        .find(|r| r[0].starts_with(claim))
        .unwrap_or_else(|| panic!("no row {claim}: {rows:?}"))
}

#[test]
fn tiny_preset_prints_no_verdict_beside_invalid_runs() {
    let out = tmp("default");
    let (summary, err) = tiny(&out, &[]);
    assert!(!summary.contains("NaN"), "{summary}");
    assert!(!err.contains("NaN"), "{err}");
    // The validity table agrees with the run files: every run over 1e-3 r is listed invalid.
    let ov = overlaps(&out);
    for prep in ["ballistic", "dla"] {
        let valid = ov.iter().filter(|r| r.1 == prep && r.2 <= 1e-3).count();
        let line = format!("| 0.42 | {prep} | {valid} of 2 |");
        assert!(summary.contains(&line), "{line} missing:\n{summary}");
    }
    for (id, _, o) in ov.iter().filter(|r| r.2 > 1e-3) {
        assert!(
            summary.contains(&format!("{id} (")),
            "{id} ({o}) not listed invalid"
        );
    }
    let rows = verdict_rows(&summary);
    let few = ["ballistic", "dla"]
        .iter()
        .any(|p| ov.iter().filter(|r| r.1 == *p && r.2 <= 1e-3).count() < 2);
    // This is the case the issue saw (every tiny run overlaps by 0.2-1.9 r); if the physics
    // ever keeps two runs per preparation valid, the test says so instead of passing vacuously.
    assert!(few, "tiny runs are valid now: {ov:?}");
    for claim in ["(a)", "(b)", "(c)"] {
        let r = row(&rows, claim);
        assert!(
            r[3].starts_with("not computable: run invalid: overlap up to ")
                && r[3].contains("> budget 1e-3 r"),
            "{r:?}"
        );
        assert!(!r[3].contains("**"), "{r:?}");
        assert_eq!(r[2], "not measured", "{r:?}");
    }
    assert_eq!(
        row(&rows, "(d)")[3],
        "not computable: not run in this preset (needs nu = 0.42 and 0.63)"
    );
    // The report says how verdicts are decided and that the numerical error is not measured.
    for s in [
        "R_needed = ceil(R (k SE / effect)^2)",
        "Numerical error: not measured for any verdict",
        "the decisions below rest on the statistical error alone",
    ] {
        assert!(summary.contains(s), "{s} missing:\n{summary}");
    }
    // The strut section's second table and the numbers table: no number stands for nothing.
    assert!(
        summary.contains("not computable (no valid run)"),
        "{summary}"
    );
    // The command line prints the same reasons.
    assert!(
        err.contains("-> not computable: run invalid: overlap up to "),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn invalid_runs_are_left_out_and_counted() {
    let out = tmp("four");
    tiny(&out, &["--repetitions", "4"]);
    let mut ov: Vec<f64> = overlaps(&out).iter().map(|r| r.2).collect();
    ov.sort_by(f64::total_cmp);
    let (worst, second) = (ov[7], ov[6]);
    assert!(worst > second, "{ov:?}");
    // A budget between the two largest overlaps leaves exactly the worst run out: 3 of 4
    // valid, as many as a verdict needs.
    let budget = format!("{}", 0.5 * (worst + second));
    let out2 = tmp("four-budget");
    let (summary, err) = tiny(&out2, &["--repetitions", "4", "--overlap-budget", &budget]);
    assert!(!summary.contains("NaN"), "{summary}");
    let rows = verdict_rows(&summary);
    for claim in ["(a)", "(c)"] {
        let r = row(&rows, claim);
        assert!(
            r[3] == "**holds**"
                || r[3] == "**does not hold**"
                || r[3].starts_with("**not resolved at N = 30, R = 3 runs: about "),
            "{r:?}"
        );
        assert!(
            r[1].contains("1 of 4 ") && r[1].contains(" runs left out as invalid (overlap up to "),
            "{r:?}"
        );
    }
    // Two periods are run: (b) is not computable for that reason, not for the runs.
    let b = row(&rows, "(b)");
    assert!(
        b[3].starts_with("not computable: one period after the transient"),
        "{b:?}"
    );
    // The command line prints the numerical-error term beside each computed verdict.
    assert!(err.contains("; numerical error: not measured"), "{err}");
    for d in [out, out2] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn two_periods_in_the_pattern_are_said_to_be_equal_by_construction() {
    let out = tmp("periods3");
    let (summary, err) = tiny(
        &out,
        &[
            "--overlap-budget",
            "10",
            "--periods",
            "3",
            "--repetitions",
            "3",
        ],
    );
    assert!(!summary.contains("NaN"), "{summary}");
    assert!(
        summary.contains("| 0.42 | ballistic | 3 of 3 | none |"),
        "{summary}"
    );
    // Every period-2 and period-3 row says it; the two excesses are the same number.
    let table: Vec<&str> = summary
        .lines()
        .filter(|l| l.starts_with("| ballistic | sigma_") || l.starts_with("| dla | sigma_"))
        .collect();
    assert_eq!(table.len(), 12, "{summary}");
    for pair in table.chunks(3) {
        let excess = |l: &str| l.split(" | ").nth(4).unwrap().to_string();
        assert!(!excess(pair[0]).contains("construction"), "{pair:?}");
        assert_eq!(
            excess(pair[1]).replace("(= period 3, by construction)", ""),
            excess(pair[2]).replace("(= period 2, by construction)", ""),
            "{pair:?}"
        );
        assert!(
            excess(pair[1]).ends_with("(= period 3, by construction)"),
            "{pair:?}"
        );
        assert!(pair[0].ends_with("| transient, not tested |"), "{pair:?}");
    }
    let rows = verdict_rows(&summary);
    let b = row(&rows, "(b)");
    assert!(b[3].starts_with("**"), "{b:?}");
    assert!(b[1].contains("equal by construction"), "{b:?}");
    assert!(err.contains("equal by construction"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

// ---- Constructed ensembles: each kind of verdict ----

use kneader::experiment::analysis::{Group, RunData, Verdict, verdicts_of};
use kneader::experiment::{Config, Prep, Preset, RunRecord};
use kneader::knead::observe::{COLUMNS, SampleRow, parse_series};

/// Blocks per period and periods of the constructed runs.
const M: usize = 20;
const PERIODS: usize = 4;

/// Uniform noise in [−1, 1] from (case, run, sample, component): splitmix64.
fn noise(case: u64, run: usize, i: usize, comp: usize) -> f64 {
    let mut z = case
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((run as u64) << 40 ^ (i as u64) << 8 ^ comp as u64);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// A pattern of σ_x over one period: the stress of the compressed direction rising through the
/// first half-cycle and dropping at the switch (`late`: rising only in its second half).
fn pattern(amp: f64, late: bool) -> Vec<f64> {
    (0..M)
        .map(|m| {
            let f = m as f64 / (M / 2) as f64;
            match (m < M / 2, late) {
                (false, _) => 0.0,
                (true, false) => amp * f,
                (true, true) => amp * (2.0 * f - 1.0).max(0.0),
            }
        })
        .collect()
}

/// A group of `runs` runs whose σ_x is `p(phase) + s·noise` and σ_y its half-period shift (plus
/// its own noise), over [`PERIODS`] periods, unsmoothed.
fn group(nu: f64, prep: Prep, p: &[f64], s: f64, runs: usize, case: u64) -> Group {
    group_biased(nu, prep, p, s, runs, case, 0.0)
}

/// [`group`] with `bias` added to every σ_x sample (a planted numerical error).
fn group_biased(
    nu: f64,
    prep: Prep,
    p: &[f64],
    s: f64,
    runs: usize,
    case: u64,
    bias: f64,
) -> Group {
    let mut csv = COLUMNS.join(",") + "\n";
    let mut row: Vec<String> = COLUMNS.iter().map(|_| "0".to_string()).collect();
    row[COLUMNS.iter().position(|&c| c == "status").unwrap()] = "converged".into();
    csv += &(row.join(",") + "\n");
    let template: SampleRow = parse_series(&csv).unwrap().remove(0);
    let runs = (0..runs)
        .map(|r| {
            let rows = (0..M * PERIODS)
                .map(|i| {
                    let m = i % M;
                    let mut x = template.clone();
                    x.sigma_x = p[m] + s * noise(case, r, i, 0) + bias;
                    x.sigma_y = p[(m + M / 2) % M] + s * noise(case, r, i, 1);
                    x
                })
                .collect();
            let record: RunRecord = toml::from_str(&format!(
                "id = '{prep}-r{r}'\nindex = {r}\nprep = '{prep}'\nnu = {nu}\nk = {r}\nseed = 1\n\
                 nu_initial = 0.4\ncompaction_time = 0.0\ncompaction_steps = 0\nt_start = 0.0\n\
                 knead_steps = 0\niterations = 0\nnonconverged = 0\nprepare_s = 0.0\nknead_s = 0.0\n"
            ))
            .unwrap();
            RunData {
                record,
                rows,
                compaction: vec![],
                j0: 0,
            }
        })
        .collect();
    Group {
        nu,
        prep,
        runs,
        m: M,
        period: 1.0,
        block: 1.0 / M as f64,
        window: 1,
    }
}

/// The four groups (ballistic and DLA at 0.42, then at 0.63) with the given σ_x patterns,
/// noise `s` and `runs` runs each; the verdicts over them.
fn verdicts(p: [&[f64]; 4], s: f64, runs: usize, case: u64) -> Vec<Verdict> {
    let cfg = Config {
        n: 100,
        nus: vec![0.42, 0.63],
        ..Config::preset(Preset::Quick)
    };
    let groups: Vec<Group> = [
        (0.42, Prep::Ballistic),
        (0.42, Prep::Dla),
        (0.63, Prep::Ballistic),
        (0.63, Prep::Dla),
    ]
    .into_iter()
    .zip(p)
    .enumerate()
    .map(|(k, ((nu, prep), p))| group(nu, prep, p, s, runs, case * 10 + k as u64))
    .collect();
    verdicts_of(&cfg, &groups)
}

fn verdict<'a>(v: &'a [Verdict], claim: &str) -> &'a Verdict {
    v.iter()
        .find(|x| x.claim.starts_with(claim))
        .unwrap_or_else(|| panic!("no verdict {claim}: {v:?}"))
}

#[test]
fn resolved_effects_hold_or_do_not_hold() {
    let (p42, p63) = (pattern(0.1, false), pattern(0.3, true));
    // Both preparations the same pattern, 0.63 three times larger and later: every claim holds.
    let v = verdicts([&p42, &p42, &p63, &p63], 0.002, 4, 1);
    for claim in [
        "(a) nu = 0.42",
        "(b) nu = 0.42",
        "(c) nu = 0.42",
        "(a) nu = 0.63",
        "(b) nu = 0.63",
        "(c) nu = 0.63",
        "(d)",
    ] {
        let x = verdict(&v, claim);
        assert_eq!(x.outcome(), "holds", "{x:?}");
        assert_eq!(x.numerical_error(), "not measured", "{x:?}");
    }
    // A DLA pattern with a bump of the full amplitude over 4 of 20 phases: (a) at 0.42 is
    // resolved against its claim.
    let mut bump = p42.clone();
    for x in &mut bump[2..6] {
        *x += 0.1;
    }
    let v = verdicts([&p42, &bump, &p42, &p42], 0.002, 4, 2);
    assert_eq!(verdict(&v, "(a) nu = 0.42").outcome(), "does not hold");
    assert_eq!(verdict(&v, "(a) nu = 0.63").outcome(), "holds");
    // 0.63 the same as 0.42: (d) is resolved against its claim.
    let v = verdicts([&p42, &p42, &p42, &p42], 0.002, 4, 3);
    let d = verdict(&v, "(d)");
    assert_eq!(d.outcome(), "does not hold", "{d:?}");
    assert!(d.statistic.contains("a_63/a_42 - 1 = "), "{d:?}");
}

/// Verdict (a)'s statistic recomputed from its definition: the mean over phases (σ_x and σ_y
/// patterns concatenated) of `(ā − b̄)² − SE_a² − SE_b²`, over the squared amplitude of
/// `(ā + b̄)/2`; per run the pattern is the mean of periods 2..4.
fn statistic_a(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let ms = |g: &[Vec<f64>], i: usize| {
        let n = g.len() as f64;
        let m = g.iter().map(|r| r[i]).sum::<f64>() / n;
        let v = g.iter().map(|r| (r[i] - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, v / n)
    };
    let len = a[0].len();
    let (mut q, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..len {
        let ((ma, va), (mb, vb)) = (ms(a, i), ms(b, i));
        q += (ma - mb).powi(2) - va - vb;
        let avg = 0.5 * (ma + mb);
        lo = lo.min(avg);
        hi = hi.max(avg);
    }
    q / len as f64 / (hi - lo).powi(2)
}

/// Per-run patterns of a constructed group (σ_x then σ_y), from the run rows.
fn run_patterns(g: &Group) -> Vec<Vec<f64>> {
    g.runs
        .iter()
        .map(|r| {
            let mut p = vec![0.0; 2 * M];
            for (i, x) in r.rows.iter().enumerate().skip(M) {
                p[i % M] += x.sigma_x / (PERIODS - 1) as f64;
                p[M + i % M] += x.sigma_y / (PERIODS - 1) as f64;
            }
            p
        })
        .collect()
}

#[test]
fn an_unresolved_effect_gives_the_runs_that_would_resolve_it() {
    let p = pattern(0.1, false);
    // Noise of the amplitude per sample, 4 runs: the patterns' difference is not resolved.
    let (runs, s, case) = (4, 0.1, 3);
    let v = verdicts([&p, &p, &p, &p], s, runs, case);
    let a = verdict(&v, "(a) nu = 0.42");
    // The same number from the definitions: delete-one jackknife SE of the statistic, the
    // effect its distance to the squared margin, R_needed = ceil(R (2 SE / effect)^2).
    let b = run_patterns(&group(0.42, Prep::Ballistic, &p, s, runs, case * 10));
    let d = run_patterns(&group(0.42, Prep::Dla, &p, s, runs, case * 10 + 1));
    let x = statistic_a(&b, &d);
    let mut var = 0.0;
    for g in 0..2 {
        let theta: Vec<f64> = (0..runs)
            .map(|i| {
                let mut gs = [b.clone(), d.clone()];
                gs[g].remove(i);
                statistic_a(&gs[0], &gs[1])
            })
            .collect();
        let m = theta.iter().sum::<f64>() / runs as f64;
        var +=
            (runs as f64 - 1.0) / runs as f64 * theta.iter().map(|t| (t - m).powi(2)).sum::<f64>();
    }
    let se = var.sqrt();
    let margin: f64 = 0.1;
    let effect = if x.max(0.0).sqrt() <= margin {
        margin * margin - x
    } else {
        x - margin * margin
    };
    assert!(
        2.0 * se >= effect,
        "this case must be unresolved: x {x} se {se}"
    );
    let needed = ((runs as f64 * (2.0 * se / effect).powi(2)).ceil() as u64).max(runs as u64 + 1);
    assert_eq!(
        a.outcome(),
        format!(
            "not resolved at N = 100, R = 4 runs: about {needed} runs per preparation would resolve it"
        ),
        "{a:?}"
    );
    // ... and at that many runs the same noise is resolved (the estimate is one, so allow a
    // few runs' slack on either side only in the number, not in the kind of answer).
    let v = verdicts([&p, &p, &p, &p], s, needed as usize + 2, case);
    assert_eq!(verdict(&v, "(a) nu = 0.42").outcome(), "holds");
}

// ---- The numerical error (`kneader numerics`) on constructed pairs ----

/// The four groups with noise `s`, the ballistic runs at 0.42 shifted by `bias` in σ_x.
fn planted(s: f64, bias: f64) -> Vec<Group> {
    let p = pattern(1.0, false);
    [
        (0.42, Prep::Ballistic, bias),
        (0.42, Prep::Dla, 0.0),
        (0.63, Prep::Ballistic, 0.0),
        (0.63, Prep::Dla, 0.0),
    ]
    .into_iter()
    .enumerate()
    .map(|(k, (nu, prep, b))| group_biased(nu, prep, &p, s, 4, 70 + k as u64, b))
    .collect()
}

#[test]
fn numerics_measures_a_planted_bias_and_the_verdicts_use_it() {
    use kneader::experiment::analysis::{Decision, NumericalErrors, errors_between, verdicts_with};
    let cfg = Config {
        n: 100,
        nus: vec![0.42, 0.63],
        ..Config::preset(Preset::Quick)
    };
    // Noise-free runs: every run is the pattern, so the change of each compared curve is the
    // planted bias exactly and its standard error is zero.
    let (base, refg) = (planted(0.0, 0.0), planted(0.0, 0.18));
    let (e, table) = errors_between(&cfg, &base, &refg, "planted").unwrap();
    assert!(table.contains("| 0.42 | ballistic | 1 | 4 |"), "{table}");
    let a = 0.9; // amplitude of the pattern (its largest phase value, 0.9; the smallest 0)
    let e42 = e.at(0.42).unwrap();
    let e63 = e.at(0.63).unwrap();
    // (a): the σ_x half of the concatenated curve moves by 0.18: RMS 0.18/sqrt(2).
    assert!(
        (e42.a.unwrap() - 0.18 / 2f64.sqrt() / a).abs() < 1e-12,
        "{e:?}"
    );
    // (c): sigma_y(m) - sigma_x(m + M/2) moves by -0.18 at every phase.
    assert!((e42.c.unwrap() - 0.18 / a).abs() < 1e-12, "{e:?}");
    // (b): a constant bias leaves every period's deviation from the pattern unchanged.
    assert!(e42.b.unwrap() < 1e-12, "{e:?}");
    for x in [e63.a, e63.b, e63.c] {
        assert_eq!(x, Some(0.0), "{e:?}");
    }
    // (d): a constant shift changes neither an amplitude nor a shape.
    assert!(
        e.d_amplitude.unwrap() < 1e-12 && e.d_shape.unwrap() < 1e-6,
        "{e:?}"
    );
    assert_eq!(e.pairs, 4);
    // Two references add.
    let two = NumericalErrors::sum(&[e.clone(), e.clone()]);
    assert!((two.at(0.42).unwrap().c.unwrap() - 2.0 * 0.18 / a).abs() < 1e-12);
    // The verdicts: (c) at 0.42 is exact in the base (distance 0), but its numerical error
    // (20 % of the amplitude) exceeds the 10 % margin: more runs cannot resolve it.
    let v = verdicts_with(&cfg, &base, &e);
    let c = verdict(&v, "(c) nu = 0.42");
    assert_eq!(c.numerical, e42.c);
    assert_eq!(
        c.decision,
        Decision::NotResolved {
            runs: 4,
            runs_needed: None,
            against: false,
        },
        "{c:?}"
    );
    assert!(
        c.outcome().contains("more runs cannot resolve it"),
        "{}",
        c.outcome()
    );
    // Without the error the same exact statistic holds.
    let c0 = verdict(&verdicts_of(&cfg, &base), "(c) nu = 0.42").clone();
    assert_eq!(c0.decision, Decision::Holds, "{c0:?}");
    assert_eq!(c0.numerical_error(), "not measured");
    // At 0.63 the measured error is zero: the verdict is the one without it.
    let c63 = verdict(&v, "(c) nu = 0.63");
    assert_eq!(c63.numerical_error(), "0.0 % of the amplitude");
    assert_eq!(c63.decision, Decision::Holds);
}

#[test]
fn numerics_refuses_pairs_that_do_not_share_a_compacted_state() {
    use kneader::experiment::analysis::errors_between;
    let cfg = Config {
        n: 100,
        nus: vec![0.42, 0.63],
        ..Config::preset(Preset::Quick)
    };
    let base = planted(0.01, 0.0);
    let mut refg = planted(0.01, 0.0);
    let extra = refg[1].runs[2].rows[0].clone();
    refg[1].runs[2].compaction.push(extra);
    let err = errors_between(&cfg, &base, &refg, "x")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("run dla-r2: the reference's compaction differs"),
        "{err}"
    );
    // Identical runs: every error is zero (the same bits give the same curves).
    let (e, _) = errors_between(&cfg, &base, &planted(0.01, 0.0), "same").unwrap();
    for c in &e.nu {
        for x in [c.a, c.b, c.c] {
            assert_eq!(x, Some(0.0), "{e:?}");
        }
    }
}
