//! Scenarios: every parameter of a run, in one TOML file.
//!
//! The embedded default ([`Scenario::default`]) is the study's reference case: U = 15 m/s, TI = 0.18,
//! β₀ = 7°, HMC on, 600 s (MODEL.md §5–6). A file given with `--scenario FILE` only needs the keys it
//! changes; `--set key=value` overrides single keys (dotted path, value in TOML syntax, e.g.
//! `--set wind.mean_speed=12` or `--set run.pacing="real_time"`). Unknown keys and out-of-range values are
//! rejected with the key named. `scenarios/reference.toml` lists every key with its default.
//!
//! One file per section: [`run`], [`plant`], [`wind`], [`controller`], [`sensors`], [`faults`], [`mating`], [`hub`].

#[cfg(feature = "cli")]
mod args;
pub mod controller;
pub mod faults;
pub mod hub;
pub mod mating;
pub mod plant;
pub mod run;
pub mod sensors;
pub mod wind;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[cfg(feature = "cli")]
pub use args::ScenarioArgs;
pub use controller::ControllerParams;
pub use faults::FaultParams;
pub use hub::{HubParams, HubSource};
pub use mating::MatingParams;
pub use plant::{Configuration, PlantParams};
pub use run::RunParams;
pub use sensors::SensorParams;
pub use wind::WindParams;

/// A whole scenario.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Run control: duration, steps, pacing, timeouts, seed.
    pub run: RunParams,
    /// Plant: configuration, bodies, couplings, actuators.
    pub plant: PlantParams,
    /// Wind field and aerodynamics.
    pub wind: WindParams,
    /// Controller selection and gains.
    pub controller: ControllerParams,
    /// Sensor model seen by the controller.
    pub sensors: SensorParams,
    /// Injected physical faults.
    pub faults: FaultParams,
    /// Mating window: tolerances, window length, target probability (KPIs and workability studies).
    pub mating: MatingParams,
    /// The turbine hub: fixed (the study) or moving (tower model, recorded file), issue #20.
    pub hub: HubParams,
}

/// A scenario that could not be read or is invalid. The message names the key.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// TOML syntax error.
    #[error("scenario is not valid TOML: {0}")]
    Syntax(String),
    /// Unknown key or wrong type.
    #[error("scenario key `{key}`: {message}")]
    Key {
        /// Dotted key path.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Value outside its range.
    #[error("scenario key `{key}` = {value}: {message}")]
    Range {
        /// Dotted key path.
        key: String,
        /// Offending value.
        value: String,
        /// Allowed range.
        message: String,
    },
    /// A `--set` argument that is not `key=value`.
    #[error("override `{0}` is not of the form key=value")]
    Override(String),
}

/// Check `lo <= v <= hi` (and finiteness) for key `key`.
pub fn check_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ScenarioError::range(key, v, format!("must be in [{lo}, {hi}]")))
    }
}

impl ScenarioError {
    /// [`ScenarioError::Range`]: `key` = `value` is refused, and `message` says what is allowed.
    pub fn range(key: impl Into<String>, value: impl ToString, message: impl Into<String>) -> Self {
        Self::Range { key: key.into(), value: value.to_string(), message: message.into() }
    }
}

impl Scenario {
    /// The study's reference case (same as `Default`).
    pub fn reference() -> Self {
        Self::default()
    }

    /// Parse a TOML document (keys absent from it keep their defaults), then apply `overrides`
    /// (`key=value` strings), then validate.
    pub fn from_toml_with(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let doc: toml::Value =
            text.parse::<toml::Table>().map(toml::Value::Table).map_err(|e| ScenarioError::Syntax(e.to_string()))?;
        // Start from the embedded default and lay the document over it, key by key, so a file or a
        // `--set` that names one key of a section (`plant.cog_shift.stroke_limit=5`) keeps the section's
        // other keys at their defaults.
        let mut value = toml::Value::try_from(Scenario::default()).map_err(|e| ScenarioError::Syntax(e.to_string()))?;
        merge(&mut value, doc);
        for o in overrides {
            apply_override(&mut value, o)?;
        }
        let scenario: Scenario = serde_path_to_error::deserialize(value)
            .map_err(|e| ScenarioError::Key { key: e.path().to_string(), message: e.inner().to_string() })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Parse a TOML document and validate it.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_with(text, &[])
    }

    /// Read `path` (or the embedded default when `None`), apply overrides, validate.
    pub fn load(path: Option<&std::path::Path>, overrides: &[String]) -> Result<Self, ScenarioError> {
        let text = match path {
            Some(p) => crate::read_text_bounded(p, crate::MAX_TEXT_FILE_BYTES)
                .map_err(|source| ScenarioError::Io { path: p.display().to_string(), source })?,
            None => String::new(),
        };
        Self::from_toml_with(&text, overrides)
    }

    /// The scenario as TOML (every key).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Validate every section; the first error names its key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.run.validate()?;
        self.plant.validate()?;
        self.wind.validate()?;
        self.controller.validate()?;
        self.sensors.validate()?;
        self.faults.validate()?;
        self.mating.validate()?;
        self.hub.validate()?;
        Ok(())
    }
}

/// Lay `over` onto `base`: tables merge key by key, every other value replaces.
fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

fn apply_override(root: &mut toml::Value, o: &str) -> Result<(), ScenarioError> {
    let (key, raw) = o.split_once('=').ok_or_else(|| ScenarioError::Override(o.into()))?;
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() {
        return Err(ScenarioError::Override(o.into()));
    }
    // Parse the value as TOML; a bare word that is not TOML (e.g. `hmc`) is taken as a string.
    let value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let mut node = root;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let table = node
            .as_table_mut()
            .ok_or_else(|| ScenarioError::Key { key: parts[..i].join("."), message: "is not a table".into() })?;
        if i + 1 == parts.len() {
            table.insert((*part).to_string(), value);
            return Ok(());
        }
        node = table.entry((*part).to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_valid_and_round_trips_through_toml() {
        let s = Scenario::default();
        s.validate().expect("default scenario is valid");
        let back = Scenario::from_toml(&s.to_toml()).expect("dump parses");
        assert_eq!(back, s);
    }

    #[test]
    fn unknown_keys_are_named() {
        let e = Scenario::from_toml("[run]\nduraton = 3.0\n").unwrap_err().to_string();
        assert!(e.contains("run") && e.contains("duraton"), "{e}");
        let e = Scenario::from_toml_with("", &["wind.nonsense=1".into()]).unwrap_err().to_string();
        assert!(e.contains("nonsense"), "{e}");
    }

    #[test]
    fn overrides_apply_and_ranges_are_checked() {
        let s = Scenario::from_toml_with("", &["run.duration=12.5".into()]).unwrap();
        assert_eq!(s.run.duration, 12.5);
        let e = Scenario::from_toml_with("", &["run.duration=-1".into()]).unwrap_err().to_string();
        assert!(e.contains("run.duration"), "{e}");
        assert!(matches!(Scenario::from_toml_with("", &["nokey".into()]), Err(ScenarioError::Override(_))));
    }

    #[test]
    fn one_key_of_a_section_keeps_the_others_at_their_defaults() {
        // From a `--set` and from a file that names a single key of a section without defaults of its own.
        let d = Scenario::default();
        let s = Scenario::from_toml_with("", &["plant.cog_shift.stroke_limit=5".into()]).unwrap();
        assert_eq!(s.plant.cog_shift.stroke_limit, 5.0);
        assert_eq!(s.plant.cog_shift.stiffness, d.plant.cog_shift.stiffness);
        let s = Scenario::from_toml("[plant.tugger]\npretension = 0.0\n[plant.masses.hmc]\nblade_mass = 120000.0\n")
            .unwrap();
        assert_eq!(s.plant.tugger.pretension, 0.0);
        assert_eq!(s.plant.tugger.stiffness, d.plant.tugger.stiffness);
        assert_eq!(s.plant.masses.hmc.blade_mass, 120000.0);
        assert_eq!(s.plant.masses.hmc.hoist_length, d.plant.masses.hmc.hoist_length);
        // Arrays replace, they do not merge element-wise.
        let s = Scenario::from_toml("[plant.geometry]\ncrane_tip = [40.0, 0.0, 190.0]\n").unwrap();
        assert_eq!(s.plant.geometry.crane_tip, [40.0, 0.0, 190.0]);
    }
}
