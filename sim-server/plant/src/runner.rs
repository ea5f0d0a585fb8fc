//! In-process runner: plant + wind + controller as plain functions, with the co-simulation's lockstep
//! semantics (observe state k → wind(k), controller(k) → step → k + 1). For tests, studies, benchmarks.

use crate::{Inputs, PlantError, PlantModel, PlantState};

/// Run `scenario.run.exchanges()` exchanges from the equilibrium; `on_state` sees every observed state
/// k = 0..=N. Returns the final state.
pub fn run(
    model: &PlantModel,
    wind: impl FnMut(&hmc_messages::PlantState) -> hmc_messages::WindLoads,
    controller: impl FnMut(&hmc_messages::PlantState) -> Option<hmc_messages::Command>,
    on_state: impl FnMut(&hmc_messages::PlantState),
) -> Result<PlantState, PlantError> {
    run_from(model, model.initial_state(), model.scenario.run.exchanges(), wind, controller, on_state)
}

/// Like [`run`] from a given state for `exchanges` exchanges.
pub fn run_from(
    model: &PlantModel,
    mut state: PlantState,
    exchanges: u64,
    mut wind: impl FnMut(&hmc_messages::PlantState) -> hmc_messages::WindLoads,
    mut controller: impl FnMut(&hmc_messages::PlantState) -> Option<hmc_messages::Command>,
    mut on_state: impl FnMut(&hmc_messages::PlantState),
) -> Result<PlantState, PlantError> {
    let mut inputs = Inputs::default();
    for _ in 0..exchanges {
        let obs = model.observe(&state);
        on_state(&obs);
        inputs.wind = wind(&obs);
        inputs.command = controller(&obs);
        model.step_exchange(&mut state, &inputs)?;
    }
    on_state(&model.observe(&state));
    Ok(state)
}

/// Like [`run`] with a moving hub: `hub(k)` gives the `hub/motion` sample of step k (k = 1..=N), or `None` to
/// keep the last one. State 0 is at the nominal hub, as on the bus (sim-server never uses a sample of step 0,
/// docs/scenario.md `[hub]`): `hub(0)` is never asked for. Before stepping from k the model takes sample
/// k + 1 ([`PlantModel::set_hub`]).
pub fn run_with_hub(
    model: &PlantModel,
    mut hub: impl FnMut(u64) -> Option<hmc_messages::HubMotion>,
    mut wind: impl FnMut(&hmc_messages::PlantState) -> hmc_messages::WindLoads,
    mut controller: impl FnMut(&hmc_messages::PlantState) -> Option<hmc_messages::Command>,
    mut on_state: impl FnMut(&hmc_messages::PlantState),
) -> Result<PlantState, PlantError> {
    // State 0 at the nominal hub (at rest), as sim-server starts it (docs/scenario.md `[hub]`, "Pacing").
    let mut state = model.initial_state();
    let mut inputs = Inputs::default();
    for k in 0..model.scenario.run.exchanges() {
        let obs = model.observe(&state);
        on_state(&obs);
        inputs.wind = wind(&obs);
        inputs.command = controller(&obs);
        if let Some(h) = hub(k + 1) {
            model.set_hub(&mut state, &h);
        }
        model.step_exchange(&mut state, &inputs)?;
    }
    on_state(&model.observe(&state));
    Ok(state)
}
