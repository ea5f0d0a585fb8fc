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
    wind: impl FnMut(&hmc_messages::PlantState) -> hmc_messages::WindLoads,
    mut controller: impl FnMut(&hmc_messages::PlantState) -> Option<hmc_messages::Command>,
    mut on_state: impl FnMut(&hmc_messages::PlantState),
) -> Result<PlantState, PlantError> {
    run_closed_loop(model, |k, _| hub(k), wind, |s, _| controller(s), |x| on_state(x.state))
}

/// What one exchange of [`run_closed_loop`] computed, shown to its observer once the exchange's answers are in.
#[derive(Debug, Clone, Copy)]
pub struct Exchange<'a> {
    /// Plant state k as sim-server publishes it.
    pub state: &'a hmc_messages::PlantState,
    /// The wind loads answering state k (`None` for the final state, which nothing answers).
    pub loads: Option<&'a hmc_messages::WindLoads>,
    /// The controller's command answering state k (`None`: controller off, or the final state).
    pub command: Option<&'a hmc_messages::Command>,
    /// The hub-motion sample k + 1 the plant takes before stepping from k, when the hub moves.
    pub hub: Option<&'a hmc_messages::HubMotion>,
}

/// The closed loop in one thread, with the co-simulation's lockstep semantics: for k = 0..N, observe state k,
/// `wind(k)` → loads k, `controller(k, loads k)` → command k (what a co-simulation controller that waits for
/// `wind/loads` k receives), `hub(k + 1, loads k)` → the next hub sample (the wind node advances the hub with
/// the hub wind of k), step to k + 1; `observe` sees each exchange once its answers are in, then the final
/// state. The one in-process runner of the studies, the examples and the tests; [`run`] and
/// [`run_with_hub`] are it without loads for the controller. Returns the final state.
pub fn run_closed_loop(
    model: &PlantModel,
    mut hub: impl FnMut(u64, &hmc_messages::WindLoads) -> Option<hmc_messages::HubMotion>,
    mut wind: impl FnMut(&hmc_messages::PlantState) -> hmc_messages::WindLoads,
    mut controller: impl FnMut(&hmc_messages::PlantState, &hmc_messages::WindLoads) -> Option<hmc_messages::Command>,
    mut observe: impl FnMut(Exchange<'_>),
) -> Result<PlantState, PlantError> {
    // State 0 at the nominal hub (at rest), as sim-server starts it (docs/scenario.md `[hub]`, "Pacing").
    let mut state = model.initial_state();
    let mut inputs = Inputs::default();
    for k in 0..model.scenario.run.exchanges() {
        let obs = model.observe(&state);
        inputs.wind = wind(&obs);
        inputs.command = controller(&obs, &inputs.wind);
        let next_hub = hub(k + 1, &inputs.wind);
        observe(Exchange {
            state: &obs,
            loads: Some(&inputs.wind),
            command: inputs.command.as_ref(),
            hub: next_hub.as_ref(),
        });
        if let Some(h) = &next_hub {
            model.set_hub(&mut state, h);
        }
        model.step_exchange(&mut state, &inputs)?;
    }
    let fin = model.observe(&state);
    observe(Exchange { state: &fin, loads: None, command: None, hub: None });
    Ok(state)
}
