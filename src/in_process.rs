//! The nodes sim-server can answer in its own process (`hmc run --wind in-process --controller
//! in-process`, `hmc sim-server --in-process wind --in-process controller`; issue #16, item 4): the wind
//! node's library ([`hmc_wind_node::WindNode`]) and the scenario's library controller, called on the
//! stepping thread with the state as published. Their answers are published on the bus as the nodes'
//! would be (sim-server's [`hmc_sim_server::local`]), so the recording is the same; the parts left out run
//! as processes on the bus.

use anyhow::{anyhow, bail, Result};
use hmc_controller_node::hmc_control::{self, Controller};
use hmc_messages::scenario::controller::ControllerKind;
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;
use hmc_sim_server::local::{LocalAnswers, LocalNodes, LocalPart};
use hmc_wind_node::WindNode;

/// The wind node and/or the controller, in process.
pub struct InProcessNodes {
    wind: Option<WindNode>,
    controller: Option<Box<dyn Controller>>,
    seq: u64,
}

impl InProcessNodes {
    /// Build the parts `parts` names for `scenario`.
    pub fn new(scenario: &Scenario, parts: &[LocalPart]) -> Result<Self> {
        let wind = if parts.contains(&LocalPart::Wind) { Some(WindNode::from_scenario(scenario)?) } else { None };
        let controller = if parts.contains(&LocalPart::Controller) && scenario.controller.kind != ControllerKind::Off {
            let c = hmc_control::from_scenario(scenario).map_err(|e| match e {
                hmc_control::ControlError::Fmu | hmc_control::ControlError::External => anyhow!(
                    "--controller in-process runs a library controller (hmc, power_swivel, wind_vanes), not \
                     controller.kind = {:?}: leave the controller on the bus",
                    scenario.controller.kind
                ),
                e => anyhow!("cannot build the controller: {e}"),
            })?;
            if c.uses_wind_loads() && wind.is_none() {
                bail!(
                    "the in-process controller `{}` reads the wind loads: run the wind in process too \
                     (--wind in-process) or the controller on the bus",
                    c.id()
                );
            }
            Some(c)
        } else {
            None
        };
        Ok(Self { wind, controller, seq: 0 })
    }
}

impl LocalNodes for InProcessNodes {
    fn wind(&self) -> bool {
        self.wind.is_some()
    }

    fn controller(&self) -> bool {
        self.controller.is_some()
    }

    fn answer(&mut self, state: &PlantState) -> Result<LocalAnswers, String> {
        let mut out = LocalAnswers::default();
        if let Some(w) = self.wind.as_mut() {
            if let Some(a) = w.answer(state).map_err(|e| format!("{e:#}"))? {
                out.wind = Some((a.hub_motion, a.loads, a.hub_wind));
            }
        }
        // As controller-node: the loads of step k with the state k.
        let loads = out.wind.as_ref().map(|(_, l, _)| l);
        if let Some(c) = self.controller.as_mut() {
            out.command = c.update(state, loads).map(|mut cmd| {
                cmd.seq = self.seq;
                self.seq += 1;
                cmd
            });
        }
        Ok(out)
    }
}

/// `hmc sim-server` with its `--in-process` parts built here.
pub async fn sim_server(args: hmc_sim_server::SimServerArgs) -> Result<()> {
    hmc_sim_server::run_with_local(args, |scenario, parts| {
        Ok(Some(Box::new(InProcessNodes::new(scenario, parts)?) as Box<dyn LocalNodes>))
    })
    .await
}
