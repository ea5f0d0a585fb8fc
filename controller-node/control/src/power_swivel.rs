//! The study's power-swivel controller (AM2, §3.4.3 / §3.5.2, table 3.8): θ_m^ref = PID(e_γ), the UQC swivel
//! motor angle reference [rad] (eq. 3.23: the drive follows it with τ = 39.6 s, table B.3).
//!
//! Sign: a positive motor angle turns the yoke positively about z^h relative to the lower block
//! (docs/plant.md), which moves the root along +x^h; e_γ > 0 asks for exactly that, so the loop gain is +1
//! (the C.4 model's G(0) > 0 with the study's K_p = +0.45).

use hmc_messages::scenario::plant::{Configuration, DriveLoop};
use hmc_messages::scenario::Scenario;

use crate::yaw_loop::{yaw_loop_controller, YawActuator, YawLoop, YawMeasure};
use crate::ControlError;

/// Single-loop power-swivel controller (`controller.kind = "power_swivel"`).
#[derive(Debug, Clone)]
pub struct PowerSwivelController {
    lp: YawLoop,
}

impl PowerSwivelController {
    /// From a scenario: `[controller.power_swivel]` with its output limit clipped to the plant's
    /// `plant.power_swivel.reference_limit`. Refuses a plant without the swivel or with its speed-loop reading
    /// (the study's controller commands an angle), naming the key.
    pub fn new(s: &Scenario) -> Result<Self, ControlError> {
        if s.plant.configuration != Configuration::PowerSwivel {
            return Err(ControlError::Parameter(format!(
                "controller.kind = \"power_swivel\" needs plant.configuration = \"power_swivel\" (got \"{}\")",
                s.plant.configuration.name()
            )));
        }
        if s.plant.power_swivel.inner_loop != DriveLoop::Position {
            return Err(ControlError::Parameter(
                "controller.kind = \"power_swivel\" commands an angle: set plant.power_swivel.inner_loop = \"position\"".into(),
            ));
        }
        let mut p = s.controller.power_swivel.clone();
        p.output_limit = p.output_limit.min(s.plant.power_swivel.reference_limit);
        let lp = YawLoop::new(
            &s.controller.id,
            &p,
            s.run.exchange_interval,
            s.controller.root_lever_arm,
            (f64::NEG_INFINITY, f64::INFINITY),
            1.0,
            (YawMeasure::RootX, YawActuator::PowerSwivel),
        )
        .map_err(|e| ControlError::Parameter(format!("controller.power_swivel: {e}")))?;
        Ok(Self { lp })
    }
}

yaw_loop_controller!(PowerSwivelController);
