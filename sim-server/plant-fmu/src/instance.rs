//! One plant FMU instance as plain Rust (no FFI): the plant and the wind model stepping exactly as the
//! lockstep co-simulation does.
//!
//! In the co-simulation the sim-server publishes state k, the wind node answers with the loads computed from
//! state k (`Aero::loads`), the controller with command k, and the plant advances one exchange interval with
//! both held (`PlantModel::step_exchange`). Here the master's inputs at the start of a step are command k; the
//! loads come from the same wind model on the same state (`hmc_plant::runner` does the same in-process). So an
//! FMU stepped with the co-simulation's command sequence gives the co-simulation's plant states, bit for bit.

use std::path::Path;

use hmc_messages::scenario::wind::WindModel;
use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState, WindLoads, SCHEMA_VERSION};

use crate::variables::{by_vr, Role};

/// Relative tolerance on the communication points and step sizes, in units of the exchange interval: a
/// master that sums its step sizes in floating point is still on the grid.
pub const GRID_TOLERANCE: f64 = 1e-6;

/// What goes wrong in an instance; each message says what to do.
#[derive(Debug, Clone, thiserror::Error)]
pub enum InstanceError {
    /// The embedded scenario cannot be read or is invalid.
    #[error("scenario: {0}")]
    Scenario(String),
    /// The plant or the wind model cannot be built from the scenario.
    #[error("model: {0}")]
    Model(String),
    /// A value reference that does not exist or has the wrong causality for the call.
    #[error("variable: {0}")]
    Variable(String),
    /// An input value the plant cannot take.
    #[error("input: {0}")]
    Input(String),
    /// A step the plant cannot make (off the exchange grid).
    #[error("step: {0}")]
    Step(String),
    /// The plant diverged or its numerics failed; the instance cannot go on (reset it).
    #[error("plant: {0}")]
    Plant(String),
}

/// Everything that changes, as one value: what `fmi3GetFMUState` saves.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The plant's internal state.
    state: hmc_plant::PlantState,
    /// The published view of it (`plant/state`).
    observed: PlantState,
    /// The wind loads on `observed` (applied over the next exchange).
    loads: WindLoads,
    /// The inputs as set.
    command: Command,
    /// Exchanges done since the start.
    k: u64,
}

/// The plant with its wind model, stepped on the exchange grid.
pub struct PlantInstance {
    model: hmc_plant::PlantModel,
    field: hmc_wind::WindField,
    aero: hmc_wind::Aero,
    /// Exchange interval h [s].
    h: f64,
    /// FMU time of exchange 0 [s] (the master's start time; the plant's own clock starts at 0).
    start_time: f64,
    now: Snapshot,
}

impl PlantInstance {
    /// Build the plant (static equilibrium) and the wind field of `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Self, InstanceError> {
        let model = hmc_plant::PlantModel::new(scenario).map_err(|e| InstanceError::Model(format!("plant: {e}")))?;
        let field = hmc_wind::WindField::from_scenario(scenario)
            .map_err(|e| InstanceError::Model(format!("wind field: {e}")))?;
        let aero =
            hmc_wind::Aero::from_scenario(scenario).map_err(|e| InstanceError::Model(format!("aerodynamics: {e}")))?;
        let h = scenario.run.exchange_interval;
        let now = initial(&model, &field, &aero);
        Ok(Self { model, field, aero, h, start_time: 0.0, now })
    }

    /// The instance of the scenario packed in the FMU's `resources/` folder ([`crate::SCENARIO_RESOURCE`];
    /// a relative `wind.bts_file` is taken relative to that folder, where `hmc export-fmu` puts it).
    pub fn from_resources(dir: &Path) -> Result<Self, InstanceError> {
        let file = dir.join(crate::SCENARIO_RESOURCE);
        let mut s = Scenario::load(Some(&file), &[]).map_err(|e| {
            InstanceError::Scenario(format!(
                "{} ({e}): the FMU's resources must hold the scenario `hmc export-fmu` packed; export the FMU again",
                file.display()
            ))
        })?;
        if s.wind.model == WindModel::Bts && Path::new(&s.wind.bts_file).is_relative() {
            s.wind.bts_file = dir.join(&s.wind.bts_file).display().to_string();
        }
        Self::new(&s)
    }

    /// The scenario the instance was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.model.scenario
    }

    /// Exchange interval h \[s\]: every step is a whole number of these.
    pub fn exchange_interval(&self) -> f64 {
        self.h
    }

    /// Set the FMU time of exchange 0 (`fmi3EnterInitializationMode`'s start time).
    pub fn set_start_time(&mut self, t: f64) -> Result<(), InstanceError> {
        if !t.is_finite() {
            return Err(InstanceError::Step(format!("start time {t} is not finite")));
        }
        self.start_time = t;
        Ok(())
    }

    /// Current FMU time \[s\].
    pub fn time(&self) -> f64 {
        self.start_time + self.now.k as f64 * self.h
    }

    /// Exchanges done since the start.
    pub fn exchanges(&self) -> u64 {
        self.now.k
    }

    /// The plant state after the last step (what the sim-server would publish).
    pub fn observed(&self) -> &PlantState {
        &self.now.observed
    }

    /// The wind loads on the current state.
    pub fn loads(&self) -> &WindLoads {
        &self.now.loads
    }

    /// Back to the initial state (the equilibrium, exchange 0, inputs 0); keeps the start time.
    pub fn reset(&mut self) {
        self.now = initial(&self.model, &self.field, &self.aero);
    }

    /// Save everything that changes.
    pub fn snapshot(&self) -> Snapshot {
        self.now.clone()
    }

    /// Go back to a saved snapshot (of this instance's scenario).
    pub fn restore(&mut self, s: &Snapshot) {
        self.now = s.clone();
    }

    /// The value of variable `vr`: time, an input as set, or an output of the current state.
    pub fn get(&self, vr: u32) -> Result<f64, InstanceError> {
        let v = by_vr(vr).ok_or_else(|| unknown(vr))?;
        Ok(match v.role {
            Role::Independent => self.time(),
            Role::Input(f) => {
                let mut c = self.now.command.clone();
                *f(&mut c)
            }
            Role::Output(f) => f(&self.now.observed, &self.now.loads),
        })
    }

    /// Set input `vr` (held over the next step). A non-finite value is refused, as the sim-server refuses a
    /// command with one (docs/messages.md); out-of-range values are clamped by the plant and flagged.
    pub fn set(&mut self, vr: u32, value: f64) -> Result<(), InstanceError> {
        let v = by_vr(vr).ok_or_else(|| unknown(vr))?;
        let Role::Input(f) = v.role else {
            return Err(InstanceError::Variable(format!(
                "{} (value reference {vr}) is not an input; only inputs can be set",
                v.name
            )));
        };
        if !value.is_finite() {
            return Err(InstanceError::Input(format!(
                "{} = {value}: not finite; the plant takes finite references only (the previous value {} is kept)",
                v.name,
                *f(&mut self.now.command.clone())
            )));
        }
        *f(&mut self.now.command) = value;
        Ok(())
    }

    /// `fmi3DoStep(t, dt)`: `t` must be the current time and `dt` a whole number n ≥ 1 of exchange intervals;
    /// the inputs are held over the n exchanges. Returns n.
    pub fn do_step(&mut self, t: f64, dt: f64) -> Result<u64, InstanceError> {
        let h = self.h;
        let now = self.time();
        if !t.is_finite() || (t - now).abs() > GRID_TOLERANCE * h {
            return Err(InstanceError::Step(format!(
                "doStep at t = {t} s, but the plant is at t = {now} s (exchange {}): steps follow each other; to go \
                 back use fmi3Reset or fmi3SetFMUState",
                self.now.k
            )));
        }
        let n = (dt / h).round();
        if !dt.is_finite() || n < 1.0 || (dt - n * h).abs() > GRID_TOLERANCE * h {
            return Err(InstanceError::Step(format!(
                "communication step size {dt} s is not a whole multiple of the plant's exchange interval h = {h} s \
                 (run.exchange_interval of the packed scenario): step by h or a multiple of it, or export the FMU \
                 with --set run.exchange_interval=..."
            )));
        }
        let n = n as u64;
        let mut next = self.now.clone();
        for _ in 0..n {
            let k = next.k;
            let command = Command {
                schema_version: SCHEMA_VERSION,
                seq: k,
                step: k,
                controller_id: crate::MASTER_ID.to_string(),
                ..next.command.clone()
            };
            let inputs = hmc_plant::Inputs { wind: next.loads.clone(), command: Some(command) };
            self.model.step_exchange(&mut next.state, &inputs).map_err(|e| {
                InstanceError::Plant(format!("{e}; the instance is at its last good state, reset it (fmi3Reset)"))
            })?;
            next.k += 1;
            next.observed = self.model.observe(&next.state);
            next.loads = self.aero.loads(&self.field, &next.observed);
        }
        self.now = next;
        Ok(n)
    }
}

fn unknown(vr: u32) -> InstanceError {
    InstanceError::Variable(format!(
        "no variable with value reference {vr} (0..{}; see modelDescription.xml)",
        crate::variables::variables().len() - 1
    ))
}

fn initial(model: &hmc_plant::PlantModel, field: &hmc_wind::WindField, aero: &hmc_wind::Aero) -> Snapshot {
    let state = model.initial_state();
    let observed = model.observe(&state);
    let loads = aero.loads(field, &observed);
    let command =
        Command { schema_version: SCHEMA_VERSION, controller_id: crate::MASTER_ID.into(), ..Default::default() };
    Snapshot { state, observed, loads, command, k: 0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::{by_name, outputs};

    fn scenario(duration: f64) -> Scenario {
        Scenario::load(None, &[format!("run.duration={duration}")]).unwrap()
    }

    /// The instance stepped with the built-in controller's commands gives the in-process runner's states
    /// (the runner's lockstep semantics, which the co-simulation reproduces bit for bit, see
    /// tests/controller_cosim_matches_in_process.rs): exact.
    #[test]
    fn stepped_with_the_built_in_commands_it_gives_the_in_process_states_exactly() {
        let s = scenario(5.0);
        let hmc_test_kit::closed_loop::ClosedLoop { states, commands } = hmc_test_kit::closed_loop::run(&s);
        let mut fmu = PlantInstance::new(&s).unwrap();
        let vr = |n: &str| by_name(n).unwrap().vr;
        assert_eq!(fmu.observed(), &states[0]);
        for (k, c) in commands.iter().enumerate() {
            for (name, x) in [
                ("xy_table_x_ref", c.xy_table[0]),
                ("xy_table_y_ref", c.xy_table[1]),
                ("gyro_rate_ref", c.gyro_rate),
                ("cog_shift_ref", c.cog_shift),
                ("power_swivel_angle_ref", c.power_swivel_angle),
                ("power_swivel_rate_ref", c.power_swivel_rate),
                ("wind_vane_angle_ref", c.wind_vane_angle),
            ] {
                fmu.set(vr(name), x).unwrap();
            }
            assert_eq!(fmu.do_step(k as f64 * 0.01, 0.01).unwrap(), 1);
            assert_eq!(fmu.observed(), &states[k + 1], "state {}", k + 1);
        }
        let moved = states.iter().map(|s| s.actuators.xy_table[0].stroke.abs()).fold(0.0, f64::max);
        assert!(moved > 1e-3, "the controller moved the XY table ({moved} m)");
        assert_eq!(fmu.get(0).unwrap(), 5.0);
        assert_eq!(fmu.get(vr("root_position_x")).unwrap(), states.last().unwrap().blade_root.position[0]);
    }

    #[test]
    fn a_step_of_n_intervals_holds_the_inputs_and_snapshots_restore() {
        let s = scenario(2.0);
        let mut a = PlantInstance::new(&s).unwrap();
        let mut b = PlantInstance::new(&s).unwrap();
        let x = by_name("xy_table_x_ref").unwrap().vr;
        a.set(x, 0.05).unwrap();
        b.set(x, 0.05).unwrap();
        let saved = a.snapshot();
        assert_eq!(a.do_step(0.0, 0.1).unwrap(), 10);
        for k in 0..10 {
            b.do_step(k as f64 * 0.01, 0.01).unwrap();
        }
        for v in outputs() {
            assert_eq!(a.get(v.vr).unwrap(), b.get(v.vr).unwrap(), "{}", v.name);
        }
        assert!(a.observed().actuators.xy_table[0].stroke > 1e-3, "the held reference moves the table");
        a.restore(&saved);
        assert_eq!(a.exchanges(), 0);
        assert_eq!(a.do_step(0.0, 0.1).unwrap(), 10);
        assert_eq!(a.observed(), b.observed());
        a.reset();
        assert_eq!(a.time(), 0.0);
        assert_eq!(a.get(x).unwrap(), 0.0);
    }

    #[test]
    fn off_grid_steps_unknown_variables_and_non_finite_inputs_are_errors() {
        let mut a = PlantInstance::new(&scenario(1.0)).unwrap();
        let e = a.do_step(0.0, 0.015).unwrap_err().to_string();
        assert!(e.contains("not a whole multiple") && e.contains("run.exchange_interval"), "{e}");
        let e = a.do_step(0.5, 0.01).unwrap_err().to_string();
        assert!(e.contains("the plant is at t = 0"), "{e}");
        let e = a.get(9999).unwrap_err().to_string();
        assert!(e.contains("no variable with value reference 9999"), "{e}");
        let out = by_name("radial_error").unwrap().vr;
        let e = a.set(out, 1.0).unwrap_err().to_string();
        assert!(e.contains("radial_error") && e.contains("not an input"), "{e}");
        let x = by_name("gyro_rate_ref").unwrap().vr;
        let e = a.set(x, f64::NAN).unwrap_err().to_string();
        assert!(e.contains("gyro_rate_ref = NaN") && e.contains("not finite"), "{e}");
        assert_eq!(a.get(x).unwrap(), 0.0, "a refused value is not kept");
        assert_eq!(a.exchanges(), 0, "failed steps do not advance");
    }

    #[test]
    fn a_missing_scenario_resource_says_what_to_do() {
        let dir = std::env::temp_dir().join(format!("hmc-plant-fmu-missing-{}", std::process::id()));
        let e = PlantInstance::from_resources(&dir).err().expect("no scenario").to_string();
        assert!(e.contains("scenario.toml") && e.contains("export the FMU again"), "{e}");
    }
}
