//! What the linear probes (`loop_probe`, `vane_probe`) share: the scenario with the user's `--set`
//! overrides, run in closed loop in-process until it settles, and the operating point it reaches.

#![allow(dead_code)] // each probe uses a part of it

use hmc_messages::scenario::Scenario;

/// The settled operating point and what produced it.
pub struct OperatingPoint {
    /// The scenario (embedded reference + overrides, `run.duration` = the settling time).
    pub scenario: Scenario,
    /// The plant model.
    pub model: hmc_plant::PlantModel,
    /// The wind field (steady unless the overrides say otherwise).
    pub field: hmc_wind::WindField,
    /// The strip-theory loads.
    pub aero: hmc_wind::Aero,
    /// The plant's state at the end of the settling run.
    pub state: hmc_plant::PlantState,
    /// That state as the controller sees it (`PlantModel::observe`).
    pub observed: hmc_messages::PlantState,
}

/// Run the embedded reference scenario with `overrides` for `settle` seconds with its own controller and
/// the wind node's loads, in-process (`hmc_plant::runner::run`).
pub fn settle(overrides: &[String], settle: f64) -> anyhow::Result<OperatingPoint> {
    let mut scenario = Scenario::from_toml_with("", overrides).map_err(|e| anyhow::anyhow!("{e}"))?;
    scenario.run.duration = settle;
    let model = hmc_plant::PlantModel::new(&scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
    let field = hmc_wind::WindField::from_scenario(&scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
    let aero = hmc_wind::Aero::from_scenario(&scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut controller = hmc_control::from_scenario(&scenario)?;
    let state = hmc_plant::runner::run(&model, |st| aero.loads(&field, st), |st| controller.update(st, None), |_| {})
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let observed = model.observe(&state);
    Ok(OperatingPoint { scenario, model, field, aero, state, observed })
}

/// A comma-separated list of numbers (`0,20,40`), as the probes' list options take them.
pub fn numbers(v: &str) -> anyhow::Result<Vec<f64>> {
    Ok(v.split(',').map(|x| x.trim().parse()).collect::<Result<_, _>>()?)
}
