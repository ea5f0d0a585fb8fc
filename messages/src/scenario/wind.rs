//! `[wind]` section. (Owner fills in every parameter, each with unit and source in its doc comment.)

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::ScenarioError;

/// `[wind]` section.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WindParams {}

impl WindParams {
    /// Check ranges; errors name the key (`wind.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        Ok(())
    }
}
