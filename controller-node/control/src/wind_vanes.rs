//! The study's wind-vane controller (AM3, §3.4.4 / §3.5.3, table 3.11): θ_v^ref = PID(σ e_γ), the vane angle
//! reference [rad], kept in 0 ≤ θ_v ≤ π/2 (§3.4.4: "The servo angle is limited to 0 ≤ θ_v ≤ π/2"; the vanes
//! only make drag, C_D = 4θ_v/π, eq. 3.53).
//!
//! Sign σ: the drag of the vanes pushes along the wind, so the sign of their moment about z follows from
//! where they sit: with the axis at p_v = (x_v, y_v) in B and the wind towards θ_w, M_z = F (x_v sin θ_w −
//! y_v cos θ_w) (eq. 4.63, r × F). σ is the sign of that bracket: the C.6 model's +K_v is the study's
//! convention for a vane whose moment is positive; with the default vanes on the tip side (y_v = +20 m) and
//! the wind along +x, σ = −1, and the loop is the study's loop.
//!
//! Measured variable: the blade yaw γ (e_γ = −γ), the 1-DOF model's output x_b (eq. C.7; §3.4.4: "the vane
//! is used to control the rotation of the blade (yoke) around the z^h-axis"), not the root's x error: in 6 DOF
//! the vanes' drag also swings the assembly in pitch and moves the root along x, and the loop closed on that
//! grows (docs/controller-design.md §8).

use hmc_messages::scenario::plant::Configuration;
use hmc_messages::scenario::Scenario;

use crate::yaw_loop::{yaw_loop_controller, YawActuator, YawLoop, YawMeasure};
use crate::ControlError;

/// Single-loop wind-vane controller (`controller.kind = "wind_vanes"`).
#[derive(Debug, Clone)]
pub struct WindVanesController {
    lp: YawLoop,
    sign: f64,
}

impl WindVanesController {
    /// From a scenario: `[controller.wind_vanes]`, output in [0, min(π/2, `plant.wind_vanes.reference_limit`)],
    /// sign from `wind.vane_center` and `wind.direction`. Refuses a plant without vanes and vanes whose drag
    /// has no moment about z (axis on the wind's line through the COG), naming the keys.
    pub fn new(s: &Scenario) -> Result<Self, ControlError> {
        if s.plant.configuration != Configuration::WindVanes {
            return Err(ControlError::Parameter(format!(
                "controller.kind = \"wind_vanes\" needs plant.configuration = \"wind_vanes\" (got \"{}\")",
                s.plant.configuration.name()
            )));
        }
        let sign = Self::moment_sign(s).ok_or_else(|| {
            ControlError::Parameter(format!(
                "wind.vane_center = {:?} with wind.direction = {} rad: the vanes' drag has no moment about z, nothing to control with",
                s.wind.vane_center, s.wind.direction
            ))
        })?;
        let mut p = s.controller.wind_vanes.clone();
        let hi = p.output_limit.min(s.plant.wind_vanes.reference_limit).min(std::f64::consts::FRAC_PI_2);
        p.output_limit = hi;
        let lp = YawLoop::new(
            &s.controller.id,
            &p,
            s.run.exchange_interval,
            s.controller.root_lever_arm,
            (0.0, hi),
            sign,
            (YawMeasure::BladeYaw, YawActuator::WindVanes),
        )
        .map_err(|e| ControlError::Parameter(format!("controller.wind_vanes: {e}")))?;
        Ok(Self { lp, sign })
    }

    /// σ = sign(x_v sin θ_w − y_v cos θ_w): the sign of the vanes' moment about z per unit drag; `None` when
    /// it is (nearly) zero (|bracket| < 1 mm).
    pub fn moment_sign(s: &Scenario) -> Option<f64> {
        let [xv, yv, _] = s.wind.vane_center;
        let (sw, cw) = s.wind.direction.sin_cos();
        let arm = xv * sw - yv * cw;
        (arm.abs() >= 1e-3).then(|| arm.signum())
    }

    /// σ of this controller.
    pub fn sign(&self) -> f64 {
        self.sign
    }
}

yaw_loop_controller!(WindVanesController);
