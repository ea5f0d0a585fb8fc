//! The single-loop controllers of the two yaw actuation methods (AM2 power swivel, AM3 wind vanes; study
//! §3.4.3–3.4.4, tables 3.8 and 3.11): one PID on the blade's yaw error, output an actuator angle reference.
//!
//! The study's 1-DOF models (appendix C.4, C.6) are yaw models: x_b is the blade's rotation about z [rad],
//! and its output [y] is "the blade root position" (§3.4.3). Here the root error along x^h, e_h,x =
//! [R₃(γ)(p_hub − p_root)]_x, is converted into the yaw that brings the root onto the hub: the root sits at
//! −ℓ y^b from the COG, so a yaw γ moves it by ℓ sin γ along x^h and e_γ = e_h,x / ℓ (ℓ =
//! `controller.root_lever_arm`, 28.62 m) — the same conversion as the HMC's gyroscope loop uses for roll.
//! Units of the gains therefore are the study's (rad of actuator per rad of yaw).
//!
//! The wind vanes measure the yaw itself instead ([`YawMeasure::BladeYaw`], e_γ = −γ): their drag pushes the
//! load along x at the blade COG, 11.45 m below the hoist's attachment, and swings the whole assembly in
//! pitch (≈ 0.16 Hz); the root's x error carries that swing, which the 1-DOF model (one rigid body, a pure
//! moment K_v x_v, eq. C.6/C.7: y = x_b, the blade's rotation about z^h) does not have, and table 3.11's
//! derivative (K_p T_d = 100 s) turns it into a growing oscillation (docs/controller-design.md §8).

use hmc_messages::scenario::controller::PidParams;
use hmc_messages::{Command, PlantState, SCHEMA_VERSION};

use crate::step_guard::{Exchange, StepGuard};
use crate::{ControlError, Pid};

/// What the loop measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum YawMeasure {
    /// e_γ = e_h,x/ℓ: the root's error along x^h as a yaw (power swivel).
    RootX,
    /// e_γ = 0 − γ: the measured blade yaw (wind vanes; the 1-DOF model's output x_b, eq. C.7).
    BladeYaw,
}

/// The actuator the loop drives: where its present angle is read and which command field it sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum YawActuator {
    /// The UQC power swivel's motor angle (`Command::power_swivel_angle`).
    PowerSwivel,
    /// The wind vanes' angle (`Command::wind_vane_angle`).
    WindVanes,
}

impl YawActuator {
    /// The actuator's present angle in `state` [rad] (the bumpless start).
    fn angle(self, state: &PlantState) -> f64 {
        match self {
            Self::PowerSwivel => state.actuators.power_swivel.angle,
            Self::WindVanes => state.actuators.wind_vanes.angle,
        }
    }

    /// A command with this actuator at `u` [rad] and every other one neutral.
    fn command(self, id: &str, u: f64) -> Command {
        match self {
            Self::PowerSwivel => Command { power_swivel_angle: u, ..neutral(id) },
            Self::WindVanes => Command { wind_vane_angle: u, ..neutral(id) },
        }
    }
}

/// One PID on e_γ with the step bookkeeping every controller here shares ([`StepGuard`]: re-delivered states answered
/// with the same command, a step from the past restarts bumpless).
#[derive(Debug, Clone)]
pub(crate) struct YawLoop {
    pub(crate) id: String,
    lever_arm: f64,
    pid: Pid,
    /// Output bounds [lo, hi] on top of the PID's symmetric limit.
    bounds: (f64, f64),
    /// The sign from e_γ to the PID's input (+1: a positive output yaws the blade positively).
    sign: f64,
    measure: YawMeasure,
    actuator: YawActuator,
    steps: StepGuard,
    seq: u64,
}

impl YawLoop {
    pub(crate) fn new(
        id: &str,
        p: &PidParams,
        exchange_interval: f64,
        lever_arm: f64,
        bounds: (f64, f64),
        sign: f64,
        (measure, actuator): (YawMeasure, YawActuator),
    ) -> Result<Self, ControlError> {
        if id.is_empty() || id.len() > 128 {
            return Err(ControlError::Parameter("controller.id must be 1..=128 characters".into()));
        }
        if !(lever_arm.is_finite() && lever_arm > 0.0) {
            return Err(ControlError::Parameter(format!("controller.root_lever_arm = {lever_arm}")));
        }
        Ok(Self {
            id: id.to_string(),
            lever_arm,
            pid: Pid::new(p, exchange_interval)?,
            bounds,
            sign,
            measure,
            actuator,
            steps: StepGuard::new(exchange_interval),
            seq: 0,
        })
    }

    /// The yaw error e_γ [rad] of a state: e_h,x/ℓ (measured root, target, measured yaw) or −γ.
    pub(crate) fn error(&self, state: &PlantState) -> f64 {
        let m = &state.measurement;
        if self.measure == YawMeasure::BladeYaw {
            return -m.blade_yaw;
        }
        let t = &state.blade_root.target;
        let (s, c) = m.blade_yaw.sin_cos();
        let ex = c * (t[0] - m.root_position[0]) + s * (t[1] - m.root_position[1]);
        ex / self.lever_arm
    }

    pub(crate) fn reset(&mut self) {
        self.pid.reset();
        self.steps.reset();
    }

    /// One exchange: the command with the actuator at the PID's output (started bumpless from the
    /// actuator's present angle).
    pub(crate) fn update(&mut self, state: &PlantState) -> Option<Command> {
        // A re-delivered state: the same command; a step from the past (a plant reset): start again bumpless.
        let Exchange::Step { dt, first, restart } = self.steps.begin(state.step) else { return self.steps.repeat() };
        if restart {
            self.reset();
        }
        let e = self.sign * self.error(state);
        if first {
            self.pid.initialise(e, self.actuator.angle(state));
        }
        let u = self.pid.update_bounded(e, dt, self.bounds.0, self.bounds.1);
        let mut cmd = self.actuator.command(&self.id, u);
        cmd.seq = self.seq;
        cmd.step = state.step;
        self.seq += 1;
        self.steps.answered(state.step, &cmd);
        Some(cmd)
    }

    /// The PID, for inspection.
    pub(crate) fn pid(&self) -> &Pid {
        &self.pid
    }
}

/// The inspection methods and the [`crate::Controller`] impl of a single-loop yaw controller, a struct whose
/// field `lp` is its [`YawLoop`].
macro_rules! yaw_loop_controller {
    ($controller:ty) => {
        impl $controller {
            /// The yaw error e_γ \[rad\] this controller sees in `state` (before any sign).
            pub fn error(&self, state: &hmc_messages::PlantState) -> f64 {
                self.lp.error(state)
            }

            /// The loop's PID, for inspection.
            pub fn pid(&self) -> &crate::Pid {
                self.lp.pid()
            }
        }

        impl crate::Controller for $controller {
            fn id(&self) -> &str {
                &self.lp.id
            }
            fn reset(&mut self) {
                self.lp.reset();
            }
            fn update(
                &mut self,
                state: &hmc_messages::PlantState,
                _loads: Option<&hmc_messages::WindLoads>,
            ) -> Option<hmc_messages::Command> {
                self.lp.update(state)
            }
        }
    };
}
pub(crate) use yaw_loop_controller;

/// A command with every actuator neutral.
pub(crate) fn neutral(id: &str) -> Command {
    Command { schema_version: SCHEMA_VERSION, controller_id: id.to_string(), ..Default::default() }
}
