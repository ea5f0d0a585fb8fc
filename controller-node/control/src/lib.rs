//! # hmc-control — the study's HMC controller, the controller contract in Rust, and a linear design toolkit
//!
//! No I/O, no async: the controller-node binary wires this library to Zenoh.
//!
//! - [`Controller`]: what every controller implements — one [`hmc_messages::Command`] per
//!   [`hmc_messages::PlantState`]. [`from_scenario`] builds the one the scenario names (`controller.kind`).
//! - [`Pid`]: discrete PID with filtered derivative, output and rate limits, anti-windup, bumpless start.
//! - [`HmcController`]: the study's HMC controller (MODEL.md §6, study §5.2): XY-table PIDs on e₁ₓ, e₁ᵧ,
//!   a gyroscope PID on e₁z, a slow COG-shift PI on the gyroscope angle.
//! - [`FeedForwardController`]: the HMC with wind-moment feed-forward (`[controller.feedforward]`).
//! - [`ScheduledHmcController`]: the HMC with gyroscope feed-forward, yaw compensation of the x^h loop, a soft
//!   gyroscope angle guard, parking and gain scheduling (`[controller.scheduling]`, docs/STUDY.md).
//! - [`PowerSwivelController`], [`WindVanesController`]: the study's single-loop controllers of the yaw
//!   actuation methods (tables 3.8, 3.11), `controller.kind = "power_swivel"` / `"wind_vanes"`.
//! - [`design`]: the study's 1-DOF linear models (chapter 3, appendix C), poles, eigenmodes, Hautus tests,
//!   Bode data of plant × PID, gain/phase margins and bandwidth.
//!
//! ```
//! use hmc_control::{from_scenario, Controller};
//! use hmc_messages::{scenario::Scenario, PlantState};
//! let scenario = Scenario::default();
//! let mut c = from_scenario(&scenario).unwrap();
//! let mut state = PlantState::default();
//! state.blade_root.target = [41.87, -28.62, 150.0];
//! state.measurement.root_position = [41.87, -28.62, 150.0];
//! let cmd = c.update(&state, None).expect("the default controller is on");
//! assert_eq!(cmd.controller_id, "hmc-pid");
//! assert_eq!(cmd.xy_table, [0.0, 0.0]); // no error, no stroke
//! ```

mod angle_guard;
pub mod design;
mod feedforward;
mod filters;
mod hmc;
mod hub_tracking;
mod pid;
mod power_swivel;
mod scheduled;
mod step_guard;
mod wind_vanes;
mod yaw_loop;

pub use angle_guard::AngleGuard;
pub use feedforward::FeedForwardController;
pub use hmc::HmcController;
pub use hub_tracking::HubTracking;
pub use pid::{pid_response, Pid, PidTerms};
pub use power_swivel::PowerSwivelController;
pub use scheduled::ScheduledHmcController;
pub use wind_vanes::WindVanesController;

use hmc_messages::scenario::controller::ControllerKind;
use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState, WindLoads};

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// A parameter is out of range (names it).
    #[error("controller parameter: {0}")]
    Parameter(String),
    /// The scenario asks for an external controller: nothing to build here.
    #[error("controller.kind = external: the built-in controller does not run; start your own (see docs/controller-contract.md)")]
    External,
    /// The scenario asks for an FMU controller: only the controller node (which loads FMUs) runs it.
    #[error("controller.kind = fmu: the FMU runs in the controller node (`hmc run`, `hmc controller-node`; docs/fmi.md), not in an in-process runner")]
    Fmu,
    /// A linear-algebra step failed (singular matrix, no convergence), with context.
    #[error("linear analysis: {0}")]
    Numeric(String),
}

impl From<hmc_linear::LinearError> for ControlError {
    fn from(e: hmc_linear::LinearError) -> Self {
        Self::Numeric(e.0)
    }
}

/// What every controller implements.
pub trait Controller: Send {
    /// Controller identity (goes into `Command.controller_id`).
    fn id(&self) -> &str;
    /// Forget all internal state (integrators, filters); the next update starts bumpless.
    fn reset(&mut self);
    /// Called once per exchange with the plant state k and, when known, the aerodynamic loads the wind model
    /// computed for it (topic `wind/loads`, same step); returns the command answering step k (None =
    /// controller off). Feed-forward controllers use the loads and keep the last ones given while `loads` is
    /// None; the others ignore them. In-process runners pass loads k with state k
    /// (`hmc_plant::runner::run_closed_loop`); a co-simulation controller node passes each accepted
    /// `wind/loads` message once, with the next state it answers.
    fn update(&mut self, state: &PlantState, loads: Option<&WindLoads>) -> Option<Command>;
    /// Whether [`Controller::update`] for state k reads the wind loads of step k. In lockstep the controller
    /// node then waits for `wind/loads` k before answering state k, so a co-simulation gives the same
    /// commands as the in-process runners (which pass loads k before state k).
    fn uses_wind_loads(&self) -> bool {
        false
    }
}

/// The controller of the baseline configuration: never commands anything.
#[derive(Debug, Clone)]
pub struct OffController {
    id: String,
}

impl OffController {
    /// An off controller with identity `id`.
    pub fn new(id: &str) -> Self {
        Self { id: id.to_string() }
    }
}

impl Controller for OffController {
    fn id(&self) -> &str {
        &self.id
    }
    fn reset(&mut self) {}
    fn update(&mut self, _state: &PlantState, _loads: Option<&WindLoads>) -> Option<Command> {
        None
    }
}

/// The controller the scenario names: `off` (or `plant.configuration = "baseline"`) ⇒ [`OffController`],
/// `hmc` ⇒ [`HmcController::from_scenario`] (output limits clipped to the plant's actuator limits), or with
/// `controller.scheduling.enabled` [`ScheduledHmcController`], else with `controller.feedforward.enabled`
/// [`FeedForwardController`]; `power_swivel` ⇒ [`PowerSwivelController`], `wind_vanes` ⇒
/// [`WindVanesController`]; `external` ⇒ [`ControlError::External`]; `fmu` ⇒ [`ControlError::Fmu`] (the
/// controller node's `fmu` module runs FMUs).
pub fn from_scenario(s: &Scenario) -> Result<Box<dyn Controller>, ControlError> {
    let c = &s.controller;
    // The baseline configuration has no actuators: whatever the kind, nothing to command.
    if s.plant.configuration == hmc_messages::scenario::plant::Configuration::Baseline {
        return Ok(Box::new(OffController::new(&c.id)));
    }
    match c.kind {
        ControllerKind::Off => Ok(Box::new(OffController::new(&c.id))),
        ControllerKind::Hmc if c.scheduling.enabled => Ok(Box::new(ScheduledHmcController::new(s)?)),
        ControllerKind::Hmc if c.feedforward.enabled => Ok(Box::new(FeedForwardController::new(s)?)),
        ControllerKind::Hmc => Ok(Box::new(HmcController::from_scenario(s)?)),
        ControllerKind::External => Err(ControlError::External),
        ControllerKind::Fmu => Err(ControlError::Fmu),
        ControllerKind::PowerSwivel => Ok(Box::new(PowerSwivelController::new(s)?)),
        ControllerKind::WindVanes => Ok(Box::new(WindVanesController::new(s)?)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_controller_commands_nothing_and_external_is_refused() {
        let mut s = Scenario::default();
        s.controller.kind = ControllerKind::Off;
        let mut c = from_scenario(&s).unwrap();
        assert!(c.update(&PlantState::default(), None).is_none());
        s.controller.kind = ControllerKind::External;
        assert!(matches!(from_scenario(&s), Err(ControlError::External)));
    }
}
