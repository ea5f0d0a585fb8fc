//! A scenario run in-process as the co-simulation runs it — its built-in controller and the wind node's
//! loads, one exchange after the other (`hmc_plant::runner::run`) — the reference that tests compare a
//! co-simulated, FMU or FMU-controlled run against.

use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState};

/// Every published plant state (state 0 first) and every command that answered one.
pub struct ClosedLoop {
    /// The plant states the controller saw, in step order.
    pub states: Vec<PlantState>,
    /// The controller's answer to each of them.
    pub commands: Vec<Command>,
}

/// Run `s` for `run.duration`. Panics (a test helper) if the scenario does not build or a state is left
/// unanswered.
pub fn run(s: &Scenario) -> ClosedLoop {
    let model = hmc_plant::PlantModel::new(s).expect("plant model");
    let field = hmc_wind::WindField::from_scenario(s).expect("wind field");
    let aero = hmc_wind::Aero::from_scenario(s).expect("aerodynamics");
    let mut controller = hmc_control::from_scenario(s).expect("controller");
    let mut states = Vec::new();
    let mut commands = Vec::new();
    hmc_plant::runner::run(
        &model,
        |st| aero.loads(&field, st),
        |st| {
            let c = controller.update(st, None);
            commands.push(c.clone().expect("the built-in controller answers every state"));
            c
        },
        |st| states.push(st.clone()),
    )
    .expect("in-process run");
    ClosedLoop { states, commands }
}
