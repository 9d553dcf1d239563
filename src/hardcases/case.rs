//! Case files: a scene (the keys of [`crate::scene`]) plus a generator, checks, sizes and
//! variants. The format is documented key by key in `hardcases/README.md`.
//!
//! Loading is a pure transformation of TOML tables, in this order:
//! 1. split the file into *case keys* (`name`, `description`, `offset`, `allow_overlaps`,
//!    `time_budget_s`, `generator`, `check`, `small`, `full`, `variant`) and *scene keys*
//!    (everything else, read exactly as a scene file);
//! 2. deep-merge the chosen size table (`[small]` or `[full]`) onto the file — a size may change
//!    the scene and the generator, never a check (a tolerance must not depend on the size);
//! 3. expand `[[variant]]`s: each variant is a named table deep-merged onto the result (dotted
//!    keys such as `"wall_material.mu" = 0.5` or `wall_material.mu = 0.5` address nested keys);
//!    a variant may not change a check either, so all variants of a case share their checks;
//! 4. a check may carry a `[check.reference]` table: the same deep-merge, applied to the
//!    instance, describes the reference run its target comes from.
//!
//! Deep merge: tables merge key by key, recursively; any other value (numbers, strings, arrays)
//! replaces the old one.

use crate::scene::SceneFile;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::{Table, Value};

/// Problem size of the suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Size {
    /// Small versions (the tests, seconds).
    Small,
    /// Full versions (the command, minutes).
    Full,
}

impl Size {
    /// Key of the size table in a case file.
    pub fn key(self) -> &'static str {
        match self {
            Size::Small => "small",
            Size::Full => "full",
        }
    }
}

/// A case file that cannot be used. Messages name the file and the key.
#[derive(Debug, Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("{file}: cannot read")]
    Io {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// TOML syntax error.
    #[error("{file}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// What is wrong (with the line).
        message: String,
    },
    /// A bad key or value.
    #[error("{file}: {key}: {what}")]
    Key {
        /// The file (and variant).
        file: String,
        /// The key.
        key: String,
        /// What is wrong.
        what: String,
    },
}

/// Comparison of a check.
#[derive(Clone, Copy, Debug, Default, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Op {
    /// `|value − target| ≤ tol`.
    #[default]
    Eq,
    /// `value ≤ target + tol`.
    Le,
    /// `value ≥ target − tol`.
    Ge,
}

impl Op {
    /// Symbol for tables.
    pub fn symbol(self) -> &'static str {
        match self {
            Op::Eq => "=",
            Op::Le => "<=",
            Op::Ge => ">=",
        }
    }
}

/// Where a check's target comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// A number written in the file.
    Value(f64),
    /// The analytic value the quantity knows (e.g. the total weight for a floor force).
    Analytic,
    /// The same quantity measured on a reference run (`[check.reference]`).
    Reference,
}

/// Disc or wall selection: a generator mark (`"tip"`, `"floor"`, ...), `"all"`, or indices.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Select {
    /// A mark name, or `"all"`.
    Mark(String),
    /// Explicit indices.
    Indices(Vec<usize>),
}

impl Default for Select {
    fn default() -> Self {
        Select::Mark("all".into())
    }
}

/// The quantities a check can measure (see `hardcases/README.md`).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Force the discs exert on the selected walls along gravity (force), window mean.
    /// Analytic: total weight of the free discs plus their loads along gravity.
    WallForce,
    /// Force of all contacts on one disc against gravity (force), window mean. Analytic: its
    /// weight plus its load against gravity.
    SupportForce,
    /// `|Σ_walls f_w − Σ_discs (m g + f)| / |Σ_discs (m g + f)|`, window mean (dimensionless).
    WallForceBalance,
    /// Largest `|v| + |ω| R` of the selected discs over the window (velocity).
    MaxSpeed,
    /// Largest overlap at the start of a step, over the window (length).
    MaxPenetration,
    /// Largest exact-law residual over the window.
    ResidualMax,
    /// Largest distance of a selected disc from its initial position over the run (length).
    MaxDisplacement,
    /// Acceleration of one disc along `direction` over the window (length/time²). Analytic:
    /// rest / rolling / sliding on the selected wall from μ, μ_R of the wall material.
    Acceleration,
    /// Gap between the two selected discs at the end, in units of the cohesion range d.
    GapOverRange,
    /// Largest kinetic energy over the run divided by the push-out bound of the initial
    /// overlaps: the energy `Σ_i ½ m_i |x_i − x_c|² (s/h)²` of the homogeneous expansion,
    /// `s = max δ_ij / d_ij`, that clears them in one step.
    KineticEnergyOverBound,
    /// Mean box stress `(σ_x + σ_y)/2` over the window divided by the disc–disc F_c.
    StressOverCohesion,
    /// Largest difference of disc positions relative to disc 0's start, against the reference
    /// run, at the end (length).
    DeviationFromReference,
}

impl Quantity {
    /// Stable name (as in the files).
    pub fn as_str(self) -> &'static str {
        match self {
            Quantity::WallForce => "wall_force",
            Quantity::SupportForce => "support_force",
            Quantity::WallForceBalance => "wall_force_balance",
            Quantity::MaxSpeed => "max_speed",
            Quantity::MaxPenetration => "max_penetration",
            Quantity::ResidualMax => "residual_max",
            Quantity::MaxDisplacement => "max_displacement",
            Quantity::Acceleration => "acceleration",
            Quantity::GapOverRange => "gap_over_range",
            Quantity::KineticEnergyOverBound => "kinetic_energy_over_bound",
            Quantity::StressOverCohesion => "stress_over_cohesion",
            Quantity::DeviationFromReference => "deviation_from_reference",
        }
    }
}

/// `[[check]]` as written.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct CheckFile {
    name: Option<String>,
    quantity: Quantity,
    #[serde(default)]
    op: Op,
    target: Value,
    tol: f64,
    #[serde(default)]
    relative: bool,
    #[serde(default)]
    window: Option<u64>,
    #[serde(default)]
    discs: Option<Select>,
    #[serde(default)]
    disc: Option<Select>,
    #[serde(default)]
    walls: Option<Select>,
    #[serde(default)]
    direction: Option<[f64; 2]>,
    #[serde(default)]
    reference: Option<Table>,
}

/// One physical check: `value op target` within `tol`.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckSpec {
    /// Label (default: the quantity name).
    pub name: String,
    /// What is measured.
    pub quantity: Quantity,
    /// Comparison.
    pub op: Op,
    /// Target.
    pub target: Target,
    /// Tolerance (absolute, or relative to |target| when `relative`).
    pub tol: f64,
    /// Tolerance relative to |target|.
    pub relative: bool,
    /// Number of final steps the quantity is measured over (default 1; whole run for the
    /// run-long quantities).
    pub window: Option<u64>,
    /// Disc selection (`discs` or `disc`).
    pub discs: Select,
    /// Wall selection.
    pub walls: Select,
    /// Direction for `acceleration` (default `[1, 0]`).
    pub direction: [f64; 2],
    /// Overrides of the reference run, for `target = "reference"` and
    /// `deviation_from_reference`.
    pub reference: Option<Table>,
}

/// A generator section, kept as its table; parsed by [`crate::hardcases::generators`].
pub type GeneratorTable = Table;

/// One runnable case: a scene, a generator and checks, after size and variant merges.
#[derive(Clone, Debug)]
pub struct CaseInstance {
    /// `file stem` or `name`, plus `/variant` for variants.
    pub name: String,
    /// The file it comes from.
    pub file: PathBuf,
    /// One-paragraph description.
    pub description: String,
    /// The merged document (case keys included), from which references are derived.
    pub doc: Table,
    /// Scene part.
    pub scene: SceneFile,
    /// Generator table (`kind` + parameters), if any.
    pub generator: Option<GeneratorTable>,
    /// Translation of the whole scene after generation.
    pub offset: [f64; 2],
    /// Discs may overlap at the start (overlap-recovery cases).
    pub allow_overlaps: bool,
    /// Wall-time budget of one run (seconds), if any.
    pub time_budget_s: Option<f64>,
    /// Checks.
    pub checks: Vec<CheckSpec>,
}

const CASE_KEYS: [&str; 10] = [
    "name",
    "description",
    "offset",
    "allow_overlaps",
    "time_budget_s",
    "generator",
    "check",
    "small",
    "full",
    "variant",
];

/// Deep merge `over` onto `base` (tables recursively, other values replace).
pub fn deep_merge(base: &mut Table, over: &Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => deep_merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

fn key_err(file: &str, key: &str, what: impl Into<String>) -> CaseError {
    CaseError::Key {
        file: file.to_string(),
        key: key.to_string(),
        what: what.into(),
    }
}

/// Parse TOML text into a table, with the line of a syntax error.
pub fn parse_table(file: &str, text: &str) -> Result<Table, CaseError> {
    text.parse::<Table>().map_err(|e| {
        let start = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
        let line = text[..start].matches('\n').count() + 1;
        CaseError::Syntax {
            file: file.to_string(),
            message: format!("line {line}: {}", e.message().replace('\n', " ")),
        }
    })
}

/// Read a case file and expand it for `size` into its instances (one, or one per variant).
pub fn load_case(path: &Path, size: Size) -> Result<Vec<CaseInstance>, CaseError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
        file: file.clone(),
        source,
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "case".into());
    expand(&file, &stem, path, &text, size)
}

/// [`load_case`] on text (`file` names it in errors, `stem` is the default case name).
pub fn expand(
    file: &str,
    stem: &str,
    path: &Path,
    text: &str,
    size: Size,
) -> Result<Vec<CaseInstance>, CaseError> {
    let mut doc = parse_table(file, text)?;
    for s in [Size::Small, Size::Full] {
        let Some(t) = doc.remove(s.key()) else {
            continue;
        };
        let Value::Table(t) = t else {
            return Err(key_err(file, s.key(), "must be a table"));
        };
        if t.contains_key("check") {
            return Err(key_err(
                file,
                &format!("{}.check", s.key()),
                "checks may not depend on the size",
            ));
        }
        if s == size {
            deep_merge(&mut doc, &t);
        }
    }
    let variants = match doc.remove("variant") {
        None => Vec::new(),
        Some(Value::Array(a)) => a,
        Some(_) => {
            return Err(key_err(
                file,
                "variant",
                "must be an array of tables ([[variant]])",
            ));
        }
    };
    let base_name = match doc.get("name") {
        None => stem.to_string(),
        Some(Value::String(s)) => s.clone(),
        Some(_) => return Err(key_err(file, "name", "must be a string")),
    };
    if variants.is_empty() {
        return Ok(vec![instance(file, path, base_name, doc)?]);
    }
    let mut out = Vec::new();
    for (k, v) in variants.into_iter().enumerate() {
        let Value::Table(mut v) = v else {
            return Err(key_err(file, &format!("variant[{k}]"), "must be a table"));
        };
        let vname = match v.remove("name") {
            Some(Value::String(s)) => s,
            _ => {
                return Err(key_err(
                    file,
                    &format!("variant[{k}].name"),
                    "missing (a string)",
                ));
            }
        };
        for forbidden in ["check", "name", "variant", "small", "full"] {
            if v.contains_key(forbidden) {
                return Err(key_err(
                    file,
                    &format!("variant[{k}].{forbidden}"),
                    "a variant may not change this key",
                ));
            }
        }
        let mut d = doc.clone();
        deep_merge(&mut d, &v);
        out.push(instance(
            &format!("{file} (variant {vname})"),
            path,
            format!("{base_name}/{vname}"),
            d,
        )?);
    }
    Ok(out)
}

fn get_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Build one instance from a merged document.
pub fn instance(
    file: &str,
    path: &Path,
    name: String,
    doc: Table,
) -> Result<CaseInstance, CaseError> {
    let mut scene_t = Table::new();
    for (k, v) in &doc {
        if !CASE_KEYS.contains(&k.as_str()) {
            scene_t.insert(k.clone(), v.clone());
        }
    }
    let scene: SceneFile = Value::Table(scene_t)
        .try_into()
        .map_err(|e: toml::de::Error| key_err(file, "scene", e.message().replace('\n', " ")))?;
    let description = match doc.get("description") {
        None => String::new(),
        Some(Value::String(s)) => s.trim().to_string(),
        Some(_) => return Err(key_err(file, "description", "must be a string")),
    };
    let offset = match doc.get("offset") {
        None => [0.0, 0.0],
        Some(Value::Array(a)) if a.len() == 2 => {
            let x: Vec<f64> = a.iter().filter_map(get_f64).collect();
            if x.len() != 2 || !x.iter().all(|v| v.is_finite()) {
                return Err(key_err(file, "offset", "must be two finite numbers"));
            }
            [x[0], x[1]]
        }
        Some(_) => return Err(key_err(file, "offset", "must be [x, y]")),
    };
    let allow_overlaps = match doc.get("allow_overlaps") {
        None => false,
        Some(Value::Boolean(b)) => *b,
        Some(_) => return Err(key_err(file, "allow_overlaps", "must be true or false")),
    };
    let time_budget_s = match doc.get("time_budget_s") {
        None => None,
        Some(v) => match get_f64(v) {
            Some(x) if x.is_finite() && x > 0.0 => Some(x),
            _ => {
                return Err(key_err(
                    file,
                    "time_budget_s",
                    "must be a positive number (seconds)",
                ));
            }
        },
    };
    let generator = match doc.get("generator") {
        None => None,
        Some(Value::Table(t)) => Some(t.clone()),
        Some(_) => return Err(key_err(file, "generator", "must be a table")),
    };
    let checks_v = match doc.get("check") {
        Some(Value::Array(a)) if !a.is_empty() => a.clone(),
        Some(Value::Table(t)) => vec![Value::Table(t.clone())],
        _ => {
            return Err(key_err(
                file,
                "check",
                "a case needs at least one [[check]]",
            ));
        }
    };
    let mut checks = Vec::new();
    for (k, c) in checks_v.into_iter().enumerate() {
        let key = format!("check[{k}]");
        let c: CheckFile = c
            .try_into()
            .map_err(|e: toml::de::Error| key_err(file, &key, e.message().replace('\n', " ")))?;
        let target = match &c.target {
            Value::String(s) if s == "analytic" => Target::Analytic,
            Value::String(s) if s == "reference" => Target::Reference,
            v => match get_f64(v) {
                Some(x) if x.is_finite() => Target::Value(x),
                _ => {
                    return Err(key_err(
                        file,
                        &format!("{key}.target"),
                        "must be a finite number, \"analytic\" or \"reference\"",
                    ));
                }
            },
        };
        if !(c.tol.is_finite() && c.tol >= 0.0) {
            return Err(key_err(
                file,
                &format!("{key}.tol"),
                format!("{} must be finite and >= 0", c.tol),
            ));
        }
        let needs_ref =
            target == Target::Reference || c.quantity == Quantity::DeviationFromReference;
        if needs_ref && c.reference.is_none() {
            return Err(key_err(
                file,
                &format!("{key}.reference"),
                "this check needs a [check.reference] table of overrides",
            ));
        }
        if c.window == Some(0) {
            return Err(key_err(
                file,
                &format!("{key}.window"),
                "must be at least 1",
            ));
        }
        if c.discs.is_some() && c.disc.is_some() {
            return Err(key_err(file, &key, "give `discs` or `disc`, not both"));
        }
        let direction = c.direction.unwrap_or([1.0, 0.0]);
        let l = direction[0].hypot(direction[1]);
        if !(l.is_finite() && l > 0.0) {
            return Err(key_err(
                file,
                &format!("{key}.direction"),
                "must be a non-zero vector",
            ));
        }
        checks.push(CheckSpec {
            name: c.name.unwrap_or_else(|| c.quantity.as_str().to_string()),
            quantity: c.quantity,
            op: c.op,
            target,
            tol: c.tol,
            relative: c.relative,
            window: c.window,
            discs: c.discs.or(c.disc).unwrap_or_default(),
            walls: c.walls.unwrap_or_default(),
            direction: [direction[0] / l, direction[1] / l],
            reference: c.reference,
        });
    }
    Ok(CaseInstance {
        name,
        file: path.to_path_buf(),
        description,
        doc,
        scene,
        generator,
        offset,
        allow_overlaps,
        time_budget_s,
        checks,
    })
}

impl CaseInstance {
    /// The reference instance of a check: this instance's document with `over` merged.
    pub fn reference(&self, over: &Table) -> Result<CaseInstance, CaseError> {
        let mut d = self.doc.clone();
        deep_merge(&mut d, over);
        let file = format!("{} (reference of {})", self.file.display(), self.name);
        instance(&file, &self.file, format!("{}#reference", self.name), d)
    }
}

/// All `*.toml` files of a folder except `README`s, sorted by name (deterministic order).
pub fn case_files(dir: &Path) -> Result<Vec<PathBuf>, CaseError> {
    let file = dir.display().to_string();
    let rd = std::fs::read_dir(dir).map_err(|source| CaseError::Io {
        file: file.clone(),
        source,
    })?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
description = "d"
gravity = [0.0, -1.0]
[time]
dt = 1e-3
steps = 100
[generator]
kind = "column"
n = 100
[small]
generator.n = 10
time.steps = 5
[[check]]
quantity = "wall_force"
target = "analytic"
tol = 1e-6
relative = true
walls = "floor"
"#;

    #[test]
    fn sizes_merge_and_checks_parse() {
        let p = Path::new("x.toml");
        let s = expand("x", "x", p, BASE, Size::Small).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].scene.time.steps, 5);
        assert_eq!(s[0].generator.as_ref().unwrap()["n"].as_integer(), Some(10));
        assert_eq!(s[0].checks[0].target, Target::Analytic);
        assert_eq!(s[0].checks[0].walls, Select::Mark("floor".into()));
        let f = expand("x", "x", p, BASE, Size::Full).unwrap();
        assert_eq!(f[0].scene.time.steps, 100);
        assert_eq!(
            f[0].generator.as_ref().unwrap()["n"].as_integer(),
            Some(100)
        );
    }

    #[test]
    fn variants_and_errors() {
        let p = Path::new("x.toml");
        let t = format!(
            "{BASE}\n[[variant]]\nname = \"a\"\nmaterial.mu = 0.5\n[[variant]]\nname = \"b\"\n\"material\".mu = 0.1\n"
        );
        let v = expand("x", "x", p, &t, Size::Full).unwrap();
        assert_eq!(
            v.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(),
            ["x/a", "x/b"]
        );
        assert_eq!(v[0].scene.material.mu, 0.5);
        assert_eq!(v[1].scene.material.mu, 0.1);
        let bad = format!("{BASE}\n[[variant]]\nname = \"a\"\ncheck = []\n");
        assert!(
            expand("x", "x", p, &bad, Size::Full)
                .unwrap_err()
                .to_string()
                .contains("may not change")
        );
        let bad = BASE.replace("[small]", "[small.check]\ntol = 1\n[small]");
        assert!(expand("x", "x", p, &bad, Size::Full).is_err());
        let bad = BASE.replace("tol = 1e-6", "tol = -1.0");
        assert!(
            expand("x", "x", p, &bad, Size::Full)
                .unwrap_err()
                .to_string()
                .contains("check[0].tol")
        );
        let bad = BASE.replace("gravity", "gravty");
        assert!(
            expand("x", "x", p, &bad, Size::Full)
                .unwrap_err()
                .to_string()
                .contains("gravty")
        );
        let bad = BASE.replace("\"analytic\"", "\"reference\"");
        assert!(
            expand("x", "x", p, &bad, Size::Full)
                .unwrap_err()
                .to_string()
                .contains("reference")
        );
    }
}
