//! Study files: a base scenario, the cases (explicit or swept), the seeds, and what the study should show.
//!
//! ```toml
//! name = "S1"
//! title = "Mean wind speed (study table 5.3, figure 5.10)"
//! seeds = [1, 2, 3, 4, 5]
//! warmup = 400.0                      # s dropped from the KPIs (study §5.4.2: the first 400 s)
//! set = ["wind.turbulence_class=\"A\""] # overrides of the base scenario for every case
//!
//! [sweep]                              # one case per value ...
//! key = "wind.mean_speed"
//! values = [9.0, 12.0, 15.0, 18.0]
//! unit = "m/s"
//!
//! [[case]]                             # ... and/or explicit cases with their own overrides
//! label = "baseline"
//! set = ["plant.configuration=\"baseline\"", "controller.kind=\"off\""]
//!
//! [quick]                              # the reduced form run in CI (`--quick`)
//! duration = 150.0
//! warmup = 50.0
//! seeds = [1]
//! cases = ["9 m/s", "18 m/s"]
//!
//! [[expect]]                           # what the study should show (evaluated on the means over seeds)
//! check = "increasing"
//! kpi = "max_radial_error"
//! ```
//!
//! Sweep values are applied with `mode = "set"` (the key takes the value; `scale_deg = true` converts degrees
//! to the scenario's radians) or `mode = "scale"` (every listed key — number or array of numbers — is
//! multiplied by the value, e.g. the damping factors of S4).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use hmc_messages::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// A study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Short name (file names, chart titles): letters, digits, `-`, `_`.
    pub name: String,
    /// One-line title for charts and tables.
    #[serde(default)]
    pub title: String,
    /// Longer description (where the cases come from in the study).
    #[serde(default)]
    pub description: String,
    /// Base scenario file, relative to the study file (empty: the embedded reference scenario).
    #[serde(default)]
    pub base: String,
    /// Overrides (`key=value`, TOML values) applied to the base scenario for every case.
    #[serde(default)]
    pub set: Vec<String>,
    /// Turbulence seeds (`run.seed`); every case runs once per seed.
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    /// Time dropped at the start of every run before the KPIs are taken \[s\] (study §5.4.2: 400 s of 600 s).
    #[serde(default = "default_warmup")]
    pub warmup: f64,
    /// Explicit cases (run before the sweep's cases).
    #[serde(default, rename = "case")]
    pub cases: Vec<CaseDef>,
    /// A one-parameter sweep: one case per value.
    #[serde(default)]
    pub sweep: Option<Sweep>,
    /// A grid over several keys (`[[grid]]`, one axis each): one case per point of the product, for every
    /// explicit case (`[[case]]`, e.g. the controllers) — a workability study. Not with `[sweep]`.
    #[serde(default)]
    pub grid: Vec<Axis>,
    /// The reduced form for CI (`--quick`).
    #[serde(default)]
    pub quick: Option<Quick>,
    /// What the study should show.
    #[serde(default)]
    pub expect: Vec<Expectation>,
    /// The study's own figures for comparison (drawn as markers on the charts, quoted in `summary.md`).
    #[serde(default, rename = "study")]
    pub study_values: Vec<StudyValue>,
}

/// A figure the study reports, to show beside ours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyValue {
    /// Case label.
    pub case: String,
    /// KPI name.
    pub kpi: String,
    /// The study's value, in the KPI's SI unit.
    pub value: f64,
    /// Where it comes from (e.g. "table 5.2").
    #[serde(default)]
    pub source: String,
    /// Further cases the same figure is shown beside (another reading of the same study run).
    #[serde(default)]
    pub also: Vec<String>,
}

impl StudyValue {
    /// Whether the figure is shown beside case `label`.
    pub fn applies_to(&self, label: &str) -> bool {
        self.case == label || self.also.iter().any(|a| a == label)
    }
}

fn default_seeds() -> Vec<u64> {
    vec![1, 2, 3, 4, 5]
}
fn default_warmup() -> f64 {
    400.0
}

/// One explicit case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseDef {
    /// Label shown in tables and charts (unique within the study).
    pub label: String,
    /// Overrides of this case (after the study's `set`).
    #[serde(default)]
    pub set: Vec<String>,
}

/// How a sweep value is applied.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepMode {
    /// `key = value`.
    #[default]
    Set,
    /// Every key in `keys` (a number or an array of numbers in the base scenario) is multiplied by the value.
    Scale,
}

/// A one-parameter sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// Scenario key (dotted path) for `mode = "set"`.
    #[serde(default)]
    pub key: String,
    /// Scenario keys scaled together for `mode = "scale"`.
    #[serde(default)]
    pub keys: Vec<String>,
    /// Set or scale.
    #[serde(default)]
    pub mode: SweepMode,
    /// The values (in `unit`).
    pub values: Vec<f64>,
    /// Unit of the values, for labels (`deg` converts to radians when `mode = "set"`).
    #[serde(default)]
    pub unit: String,
    /// Labels of the cases (default: value and unit).
    #[serde(default)]
    pub labels: Vec<String>,
    /// Overrides added to every swept case (e.g. which controller).
    #[serde(default)]
    pub set: Vec<String>,
}

/// One axis of a `[[grid]]`: a scenario key and its values (`mode = "set"`; `unit = "deg"` converts to radians).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Scenario key (dotted path).
    pub key: String,
    /// The values (in `unit`).
    pub values: Vec<f64>,
    /// Unit of the values, for labels (`deg` converts to radians).
    #[serde(default)]
    pub unit: String,
    /// Short name of the axis for tables and charts (default: the key).
    #[serde(default)]
    pub name: String,
    /// The values of the reduced form (`--quick`; empty: the same values).
    #[serde(default)]
    pub quick: Vec<f64>,
}

impl Axis {
    /// The axis' name (its `name`, or the key).
    pub fn title(&self) -> &str {
        if self.name.is_empty() {
            &self.key
        } else {
            &self.name
        }
    }
}

/// The reduced form of a study (CI, `--quick`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quick {
    /// Run duration \[s\].
    pub duration: f64,
    /// Warm-up dropped from the KPIs \[s\].
    pub warmup: f64,
    /// Seeds.
    #[serde(default = "one_seed")]
    pub seeds: Vec<u64>,
    /// Labels of the cases kept (empty: all).
    #[serde(default)]
    pub cases: Vec<String>,
    /// Extra overrides for the quick form (e.g. a coarser turbulence grid).
    #[serde(default)]
    pub set: Vec<String>,
}

fn one_seed() -> Vec<u64> {
    vec![1]
}

/// A property the study's results should have, evaluated on the mean over seeds of each case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "check", rename_all = "snake_case", deny_unknown_fields)]
pub enum Expectation {
    /// The KPI rises with the case order (over `cases`, default all): each mean ≥ the previous one ×
    /// (1 − `tolerance`).
    Increasing {
        /// KPI name (see [`hmc_mcap::kpi::KpiRow::NAMES`]).
        kpi: String,
        /// Case labels in order (default: every case, in study order).
        #[serde(default)]
        cases: Vec<String>,
        /// Relative slack allowed between neighbours [-].
        #[serde(default)]
        tolerance: f64,
    },
    /// 1 − kpi(to)/kpi(from) ≥ `at_least`.
    Reduction {
        /// KPI name.
        kpi: String,
        /// Case label of the reference (e.g. the baseline).
        from: String,
        /// Case label of the improved case.
        to: String,
        /// Minimum relative reduction [-] (0.85 = 85 %).
        at_least: f64,
    },
    /// max/min of the KPI over the cases ≥ `at_least` (a sensitivity exists).
    Spread {
        /// KPI name.
        kpi: String,
        /// Case labels (default: all).
        #[serde(default)]
        cases: Vec<String>,
        /// Minimum ratio max/min [-].
        at_least: f64,
    },
    /// kpi(case) ≤ `value`.
    AtMost {
        /// KPI name.
        kpi: String,
        /// Case label.
        case: String,
        /// Upper bound in the KPI's SI unit.
        value: f64,
    },
}

impl Expectation {
    /// The KPI the check is about.
    pub fn kpi(&self) -> &str {
        match self {
            Self::Increasing { kpi, .. }
            | Self::Reduction { kpi, .. }
            | Self::Spread { kpi, .. }
            | Self::AtMost { kpi, .. } => kpi,
        }
    }
}

/// One case of an expanded study: its label and its complete list of overrides (without the seed).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Index in the study (stable: file names use it).
    pub index: usize,
    /// Label.
    pub label: String,
    /// The explicit case this grid point belongs to (its label; e.g. the controller), or the label itself.
    pub group: String,
    /// The grid values of this case, one per `[[grid]]` axis, in the axes' units (empty without a grid).
    pub coords: Vec<f64>,
    /// Every override, in order: study `set`, quick `set`, case/sweep overrides, duration.
    pub overrides: Vec<String>,
}

/// One run: a case with a seed, and the scenario it runs.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// The case.
    pub case: Case,
    /// Turbulence seed (`run.seed`).
    pub seed: u64,
    /// The complete, validated scenario.
    pub scenario: Scenario,
    /// Warm-up dropped from the KPIs \[s\].
    pub warmup: f64,
}

impl RunSpec {
    /// File stem of this run's result and recording: `c03_seed2`.
    pub fn stem(&self) -> String {
        format!("c{:02}_seed{}", self.case.index, self.seed)
    }
}

/// A study ready to run: its spec, base scenario text, and every run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The spec as read.
    pub spec: StudySpec,
    /// The cases, in order.
    pub cases: Vec<Case>,
    /// Every (case, seed) run, case-major.
    pub runs: Vec<RunSpec>,
    /// True for the reduced form.
    pub quick: bool,
}

/// Options applied while expanding a study.
#[derive(Debug, Clone, Default)]
pub struct PlanOptions {
    /// Use the `[quick]` form.
    pub quick: bool,
    /// Replace the seeds.
    pub seeds: Option<Vec<u64>>,
    /// Replace the duration \[s\].
    pub duration: Option<f64>,
    /// Replace the warm-up \[s\].
    pub warmup: Option<f64>,
    /// Extra overrides for every case (after everything else).
    pub set: Vec<String>,
    /// Keep only the cases with these labels (empty: all).
    pub cases: Vec<String>,
}

impl StudySpec {
    /// Parse a study file's text.
    pub fn parse(text: &str) -> Result<Self> {
        let spec: StudySpec = toml::from_str(text).context("study file is not a valid study (TOML)")?;
        spec.check()?;
        Ok(spec)
    }

    fn check(&self) -> Result<()> {
        if self.name.is_empty() || !self.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            bail!("study name `{}` must be non-empty ASCII letters, digits, '-' or '_'", self.name);
        }
        if self.seeds.is_empty() {
            bail!("study {}: `seeds` is empty", self.name);
        }
        if !(self.warmup.is_finite() && self.warmup >= 0.0) {
            bail!("study {}: `warmup` = {} must be ≥ 0", self.name, self.warmup);
        }
        if let Some(sw) = &self.sweep {
            if sw.values.is_empty() {
                bail!("study {}: sweep has no values", self.name);
            }
            if !sw.labels.is_empty() && sw.labels.len() != sw.values.len() {
                bail!("study {}: sweep has {} labels for {} values", self.name, sw.labels.len(), sw.values.len());
            }
            match sw.mode {
                SweepMode::Set if sw.key.is_empty() => bail!("study {}: sweep mode `set` needs `key`", self.name),
                SweepMode::Scale if sw.keys.is_empty() => bail!("study {}: sweep mode `scale` needs `keys`", self.name),
                _ => {}
            }
            if let Some(v) = sw.values.iter().find(|v| !v.is_finite()) {
                bail!("study {}: sweep value {v} is not finite", self.name);
            }
        }
        if !self.grid.is_empty() && self.sweep.is_some() {
            bail!(
                "study {}: `[[grid]]` and `[sweep]` cannot be combined (put the sweep's key into the grid)",
                self.name
            );
        }
        for a in &self.grid {
            if a.key.is_empty() || a.values.is_empty() {
                bail!("study {}: grid axis `{}` needs a `key` and at least one value", self.name, a.key);
            }
            if let Some(v) = a.values.iter().chain(a.quick.iter()).find(|v| !v.is_finite()) {
                bail!("study {}: grid axis `{}` value {v} is not finite", self.name, a.key);
            }
        }
        if self.cases.is_empty() && self.sweep.is_none() && self.grid.is_empty() {
            bail!("study {}: no `[[case]]` and no `[sweep]`", self.name);
        }
        if let Some(q) = &self.quick {
            if !(q.duration.is_finite() && q.duration > 0.0 && q.warmup >= 0.0 && q.warmup < q.duration) {
                bail!("study {}: quick needs 0 ≤ warmup < duration (got {} / {})", self.name, q.warmup, q.duration);
            }
            if q.seeds.is_empty() {
                bail!("study {}: quick.seeds is empty", self.name);
            }
        }
        Ok(())
    }

    /// Labels, groups, grid coordinates and overrides of every case, before seeds.
    fn case_defs(&self, base: &toml::Value, quick: bool) -> Result<Vec<CaseDefExpanded>> {
        if !self.grid.is_empty() {
            return self.grid_defs(quick);
        }
        let mut out: Vec<(String, Vec<String>)> = self.cases.iter().map(|c| (c.label.clone(), c.set.clone())).collect();
        if let Some(sw) = &self.sweep {
            for (i, v) in sw.values.iter().enumerate() {
                let label = sw.labels.get(i).cloned().unwrap_or_else(|| {
                    if sw.unit.is_empty() {
                        format_value(*v)
                    } else if sw.unit == "%" {
                        format!("{}{}", format_value(*v), sw.unit)
                    } else {
                        format!("{} {}", format_value(*v), sw.unit)
                    }
                });
                let mut set = sw.set.clone();
                match sw.mode {
                    SweepMode::Set => {
                        let value = if sw.unit == "deg" { v.to_radians() } else { *v };
                        set.push(format!("{}={}", sw.key, toml_float(value)));
                    }
                    SweepMode::Scale => {
                        for key in &sw.keys {
                            let current =
                                lookup(base, key).with_context(|| format!("study {}: sweep key `{key}`", self.name))?;
                            set.push(format!(
                                "{key}={}",
                                scaled(current, *v)
                                    .with_context(|| format!("study {}: sweep key `{key}`", self.name))?
                            ));
                        }
                    }
                }
                out.push((label, set));
            }
        }
        let out: Vec<CaseDefExpanded> = out
            .into_iter()
            .map(|(label, set)| CaseDefExpanded { group: label.clone(), label, coords: Vec::new(), set })
            .collect();
        self.unique(out)
    }

    fn unique(&self, out: Vec<CaseDefExpanded>) -> Result<Vec<CaseDefExpanded>> {
        let mut seen = std::collections::BTreeSet::new();
        for c in &out {
            if !seen.insert(c.label.clone()) {
                bail!("study {}: case label `{}` appears twice", self.name, c.label);
            }
        }
        Ok(out)
    }

    /// Every explicit case (or one unnamed) × every point of the grid, the first axis varying slowest.
    fn grid_defs(&self, quick: bool) -> Result<Vec<CaseDefExpanded>> {
        let groups: Vec<(String, Vec<String>)> = if self.cases.is_empty() {
            vec![(String::new(), Vec::new())]
        } else {
            self.cases.iter().map(|c| (c.label.clone(), c.set.clone())).collect()
        };
        let axes: Vec<&[f64]> =
            self.grid.iter().map(|a| if quick && !a.quick.is_empty() { &a.quick[..] } else { &a.values[..] }).collect();
        let mut points: Vec<Vec<f64>> = vec![Vec::new()];
        for vals in &axes {
            points = points.iter().flat_map(|p| vals.iter().map(move |v| [p.clone(), vec![*v]].concat())).collect();
        }
        let mut out = Vec::new();
        for (group, gset) in &groups {
            for p in &points {
                let mut label = group.clone();
                let mut set = gset.clone();
                for (a, v) in self.grid.iter().zip(p) {
                    let part =
                        if a.unit.is_empty() { format_value(*v) } else { format!("{} {}", format_value(*v), a.unit) };
                    if !label.is_empty() {
                        label.push(' ');
                    }
                    label.push_str(&part);
                    let value = if a.unit == "deg" { v.to_radians() } else { *v };
                    set.push(format!("{}={}", a.key, toml_float(value)));
                }
                out.push(CaseDefExpanded { label, group: group.clone(), coords: p.clone(), set });
            }
        }
        self.unique(out)
    }

    /// Expand into runs. `base_dir` resolves `base` (the study file's directory).
    pub fn plan(&self, base_dir: Option<&Path>, opts: &PlanOptions) -> Result<Plan> {
        let base_text = if self.base.is_empty() {
            String::new()
        } else {
            let p: PathBuf = base_dir.map(|d| d.join(&self.base)).unwrap_or_else(|| PathBuf::from(&self.base));
            hmc_messages::read_text_bounded(&p, hmc_messages::MAX_TEXT_FILE_BYTES)
                .with_context(|| format!("study {}: cannot read base scenario {}", self.name, p.display()))?
        };
        // The base scenario with the study's overrides: the values `scale` multiplies.
        let base = Scenario::from_toml_with(&base_text, &self.set)
            .with_context(|| format!("study {}: base scenario", self.name))?;
        let base_value: toml::Value = toml::Value::try_from(&base).context("base scenario as TOML")?;

        let quick = if opts.quick {
            Some(self.quick.clone().with_context(|| format!("study {} has no [quick] form", self.name))?)
        } else {
            None
        };
        let mut seeds = quick.as_ref().map(|q| q.seeds.clone()).unwrap_or_else(|| self.seeds.clone());
        if let Some(s) = &opts.seeds {
            seeds = s.clone();
        }
        let mut warmup = quick.as_ref().map(|q| q.warmup).unwrap_or(self.warmup);
        if let Some(w) = opts.warmup {
            warmup = w;
        }
        let duration = opts.duration.or(quick.as_ref().map(|q| q.duration));

        let mut keep: Vec<String> = quick.as_ref().map(|q| q.cases.clone()).unwrap_or_default();
        if !opts.cases.is_empty() {
            keep = opts.cases.clone();
        }
        let defs = self.case_defs(&base_value, opts.quick)?;
        for k in &keep {
            if !defs.iter().any(|d| &d.label == k) {
                let labels: Vec<&str> = defs.iter().map(|d| d.label.as_str()).collect();
                bail!("study {}: no case labelled `{k}` (cases: {})", self.name, labels.join(", "));
            }
        }
        let mut cases = Vec::new();
        for (index, CaseDefExpanded { label, group, coords, set }) in defs.into_iter().enumerate() {
            if !keep.is_empty() && !keep.contains(&label) {
                continue;
            }
            let mut overrides = self.set.clone();
            if let Some(q) = &quick {
                overrides.extend(q.set.iter().cloned());
            }
            overrides.extend(set);
            if let Some(d) = duration {
                overrides.push(format!("run.duration={}", toml_float(d)));
            }
            overrides.extend(opts.set.iter().cloned());
            cases.push(Case { index, label, group, coords, overrides });
        }
        let mut runs = Vec::new();
        for case in &cases {
            for &seed in &seeds {
                let mut ov = case.overrides.clone();
                ov.push(format!("run.seed={seed}"));
                let scenario = Scenario::from_toml_with(&base_text, &ov)
                    .with_context(|| format!("study {}, case `{}`, seed {seed}", self.name, case.label))?;
                if warmup >= scenario.run.duration {
                    bail!(
                        "study {}, case `{}`: warm-up {warmup} s leaves nothing of a {} s run",
                        self.name,
                        case.label,
                        scenario.run.duration
                    );
                }
                runs.push(RunSpec { case: case.clone(), seed, scenario, warmup });
            }
        }
        for e in &self.expect {
            if !hmc_mcap::kpi::KpiRow::NAMES.contains(&e.kpi()) {
                bail!(
                    "study {}: expectation on unknown KPI `{}` (known: {})",
                    self.name,
                    e.kpi(),
                    hmc_mcap::kpi::KpiRow::NAMES.join(", ")
                );
            }
        }
        for v in &self.study_values {
            if !hmc_mcap::kpi::KpiRow::NAMES.contains(&v.kpi.as_str()) {
                bail!("study {}: study value of unknown KPI `{}`", self.name, v.kpi);
            }
        }
        Ok(Plan { spec: self.clone(), cases, runs, quick: opts.quick })
    }
}

/// A case before its study-wide overrides.
struct CaseDefExpanded {
    label: String,
    group: String,
    coords: Vec<f64>,
    set: Vec<String>,
}

/// `12` → "12", `0.5` → "0.5".
fn format_value(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// A float as a TOML float literal (always with a decimal point or exponent).
fn toml_float(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn lookup<'a>(root: &'a toml::Value, key: &str) -> Result<&'a toml::Value> {
    let mut node = root;
    for part in key.split('.') {
        node = node.get(part).with_context(|| format!("no key `{part}` in the scenario"))?;
    }
    Ok(node)
}

fn scaled(v: &toml::Value, factor: f64) -> Result<String> {
    match v {
        toml::Value::Float(x) => Ok(toml_float(x * factor)),
        toml::Value::Integer(x) => Ok(toml_float(*x as f64 * factor)),
        toml::Value::Array(a) => {
            let parts: Result<Vec<String>> = a.iter().map(|x| scaled(x, factor)).collect();
            Ok(format!("[{}]", parts?.join(", ")))
        }
        other => bail!("cannot scale a {}", other.type_str()),
    }
}

/// Read a study file from disk.
pub fn read_study(path: &Path) -> Result<StudySpec> {
    let text = hmc_messages::read_text_bounded(path, hmc_messages::MAX_TEXT_FILE_BYTES)
        .with_context(|| format!("cannot read study file {}", path.display()))?;
    StudySpec::parse(&text).with_context(|| format!("study file {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"
name = "t"
seeds = [1, 2]
warmup = 10.0
set = ["run.duration=60.0"]
[[case]]
label = "base"
set = ["plant.configuration=\"baseline\""]
[sweep]
mode = "scale"
keys = ["plant.hoist.damping", "plant.crane.damping"]
values = [0.5, 2.0]
unit = "x"
[quick]
duration = 30.0
warmup = 5.0
cases = ["2 x"]
"#;

    #[test]
    fn a_sweep_expands_into_one_case_per_value_and_seed() {
        let spec = StudySpec::parse(SPEC).unwrap();
        let plan = spec.plan(None, &PlanOptions::default()).unwrap();
        assert_eq!(plan.cases.len(), 3);
        assert_eq!(plan.runs.len(), 6);
        assert_eq!(plan.cases[1].label, "0.5 x");
        // Scaling multiplies the base value exactly (factor 2 of 2.23e5 N s/m, table E.1) in every element.
        let r = &plan.runs[4];
        assert_eq!(r.case.label, "2 x");
        assert_eq!(r.scenario.plant.hoist.damping, 2.0 * 2.23e5);
        assert_eq!(r.scenario.plant.crane.damping[0], 2.0 * 2.70e5);
        assert_eq!(r.scenario.run.seed, 1);
        assert_eq!(plan.runs[5].scenario.run.seed, 2);
        assert_eq!(r.scenario.run.duration, 60.0);
        assert_eq!(plan.runs[0].scenario.plant.configuration, hmc_messages::scenario::plant::Configuration::Baseline);
    }

    #[test]
    fn the_quick_form_keeps_its_cases_seed_and_duration() {
        let spec = StudySpec::parse(SPEC).unwrap();
        let plan = spec.plan(None, &PlanOptions { quick: true, ..Default::default() }).unwrap();
        assert_eq!(plan.runs.len(), 1);
        assert_eq!(plan.runs[0].scenario.run.duration, 30.0);
        assert_eq!(plan.runs[0].warmup, 5.0);
        // The index stays the one of the full study, so result files do not collide.
        assert_eq!(plan.runs[0].case.index, 2);
    }

    #[test]
    fn degrees_are_converted_and_bad_studies_are_refused_with_context() {
        let spec = StudySpec::parse(
            "name = \"p\"\nseeds=[3]\nwarmup=1.0\n[sweep]\nkey = \"wind.static_pitch\"\nvalues = [-180.0, 7.0]\nunit = \"deg\"\n",
        )
        .unwrap();
        let plan = spec.plan(None, &PlanOptions::default()).unwrap();
        assert!((plan.runs[1].scenario.wind.static_pitch - 7f64.to_radians()).abs() < 1e-15);
        assert_eq!(plan.cases[0].label, "-180 deg");

        let e = StudySpec::parse("name = \"p\"\n[sweep]\nkey=\"wind.nonsense\"\nvalues=[1.0]\n")
            .unwrap()
            .plan(None, &PlanOptions::default());
        assert!(format!("{:#}", e.unwrap_err()).contains("nonsense"));
        assert!(StudySpec::parse("name = \"p q\"\n[[case]]\nlabel=\"a\"\n").is_err());
        assert!(StudySpec::parse("name = \"p\"\n").is_err(), "no cases");
        let e =
            StudySpec::parse("name = \"p\"\n[[case]]\nlabel=\"a\"\n[[expect]]\ncheck=\"increasing\"\nkpi=\"nope\"\n")
                .unwrap()
                .plan(None, &PlanOptions::default())
                .unwrap_err();
        assert!(e.to_string().contains("nope"), "{e}");
        let e = StudySpec::parse(SPEC)
            .unwrap()
            .plan(None, &PlanOptions { cases: vec!["zz".into()], ..Default::default() })
            .unwrap_err();
        assert!(e.to_string().contains("zz"), "{e}");
    }
}
