//! `[faults]`: injected physical faults (issue 7). Every fault is off unless its time is given; once active
//! the plant raises `flags.fault_active`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};

/// Which cylinder a stuck-cylinder fault affects.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CylinderId {
    /// XY-table cylinder along x^h.
    #[default]
    XyX,
    /// XY-table cylinder along y^h.
    XyY,
    /// COG-shifting cylinder.
    CogShift,
}

/// `[faults]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FaultParams {
    /// Time at which a tugger line is cut (tension 0 from then on) \[s\]; absent = never.
    pub tugger_cut_time: Option<f64>,
    /// Which tugger is cut: 0 = +y line, 1 = −y line [-].
    pub tugger_cut_line: u8,
    /// UQC slip model on: when |moment about z^h| exceeds m_slip (eq. 2.4) the joint slips about z^h with
    /// Coulomb friction m_slip instead of staying locked. Off = locked (the study's model; only flagged).
    pub uqc_slip: bool,
    /// Time at which a cylinder sticks at its current stroke \[s\]; absent = never.
    pub cylinder_stuck_time: Option<f64>,
    /// Which cylinder sticks.
    pub cylinder_stuck: CylinderId,
    /// Time at which the gyroscope spin motors fail \[s\]; absent = never.
    pub gyro_spin_failure_time: Option<f64>,
    /// Spin run-down time constant after a spin-motor failure \[s\] (choice: bearing/air friction, 120 s).
    pub gyro_spin_down_time_constant: f64,
}

impl Default for FaultParams {
    fn default() -> Self {
        Self {
            tugger_cut_time: None,
            tugger_cut_line: 0,
            uqc_slip: false,
            cylinder_stuck_time: None,
            cylinder_stuck: CylinderId::XyX,
            gyro_spin_failure_time: None,
            gyro_spin_down_time_constant: 120.0,
        }
    }
}

impl FaultParams {
    /// Check ranges; errors name the key (`faults.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if let Some(t) = self.tugger_cut_time {
            check_range("faults.tugger_cut_time", t, 0.0, 1e6)?;
        }
        if self.tugger_cut_line > 1 {
            return Err(ScenarioError::range(
                "faults.tugger_cut_line",
                self.tugger_cut_line,
                "must be 0 (+y line) or 1 (−y line)",
            ));
        }
        if let Some(t) = self.cylinder_stuck_time {
            check_range("faults.cylinder_stuck_time", t, 0.0, 1e6)?;
        }
        if let Some(t) = self.gyro_spin_failure_time {
            check_range("faults.gyro_spin_failure_time", t, 0.0, 1e6)?;
        }
        check_range("faults.gyro_spin_down_time_constant", self.gyro_spin_down_time_constant, 0.01, 1e6)?;
        Ok(())
    }
}
