//! `[mating]`: when the blade root can be mated with the hub — the tolerances, the length of the window and
//! the probability a workability study asks for. Read by the KPIs only (no node acts on it).
//!
//! - `radial_tolerance`: the study's pin accuracy, 60 mm (van der Bend 2023 §1 and §5.5, "radial errors
//!   meeting the required accuracy of 60 mm"; MODEL.md §2).
//! - `axial_tolerance`: the study states no separate figure along the blade axis (y^h, the insertion
//!   direction); the same 60 mm pin accuracy is taken (a guide pin entering its bushing tolerates the same
//!   clearance in every direction of the flange plane it is approaching). Change it when a bolt/guide-pin
//!   design gives another value.
//! - `window`: the time both errors must stay inside for the bolts to be inserted and the first nuts run on;
//!   10 s is a common offshore rule of thumb for a guided insertion, not a figure of the study.
//! - `target_probability`: the probability of a window per run a planner accepts, 90 %.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};

/// `[mating]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MatingParams {
    /// Continuous time with both errors within tolerance that makes a mating window \[s\].
    pub window: f64,
    /// Radial root error e_rad allowed during the window \[m\] (the study's pin accuracy, 60 mm).
    pub radial_tolerance: f64,
    /// Axial root error e_ax allowed during the window \[m\] (no figure in the study: the pin accuracy).
    pub axial_tolerance: f64,
    /// Window probability per run at which a wind speed still counts as workable [-] (limiting wind speed).
    pub target_probability: f64,
}

impl Default for MatingParams {
    fn default() -> Self {
        Self { window: 10.0, radial_tolerance: 0.060, axial_tolerance: 0.060, target_probability: 0.9 }
    }
}

impl MatingParams {
    /// Check ranges; errors name the key (`mating.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("mating.window", self.window, 0.0, 86_400.0)?;
        check_range("mating.radial_tolerance", self.radial_tolerance, 0.0, 100.0)?;
        check_range("mating.axial_tolerance", self.axial_tolerance, 0.0, 100.0)?;
        check_range("mating.target_probability", self.target_probability, 0.0, 1.0)?;
        Ok(())
    }
}
