//! In-process nodes (issue #16, item 4): the wind node and/or the controller answered inside sim-server's
//! process, on its stepping thread, for single-host runs that need no network round trip for the parts the
//! user does not replace.
//!
//! What they answer goes two ways: on the bus, on the same topics and with the same payloads as the nodes
//! would publish (the recorder, a viewer or a resimulation see the run as they would see it with separate
//! processes), and into the stepper's input channel, where it is classified and counted exactly as a
//! message from a subscriber would be. A part the user replaces (an external controller, a HIL rig) stays on
//! the bus and is waited for as usual: sim-server does not subscribe to a topic it answers itself, so a
//! stray node publishing there is not heard.
//!
//! The implementation of the nodes is the caller's ([`LocalNodes`]): `hmc run --wind in-process
//! --controller in-process` gives the wind node's and the controller's libraries; sim-server itself knows
//! neither.

use std::sync::mpsc::Sender;
use std::time::Instant;

use hmc_messages::{encode, Command, HubMotion, HubWind, PlantState, WindLoads};
use zenoh::Wait;

use crate::inputs::{Arrival, Input};

/// A node sim-server can answer in its own process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum LocalPart {
    /// The wind node: wind field, aerodynamic loads, the moving hub.
    Wind,
    /// The controller (a library one: `hmc`, `power_swivel`, `wind_vanes`; an FMU runs in controller-node).
    Controller,
}

/// What the in-process nodes answer to one plant state.
#[derive(Debug, Clone, Default)]
pub struct LocalAnswers {
    /// The wind node's answer: `hub/motion` for step k + 1 (moving hub only), `wind/loads` and `wind/hub`
    /// for step k. `None`: the wind node is not in process, or its loads for this state are not publishable.
    pub wind: Option<(Option<HubMotion>, WindLoads, HubWind)>,
    /// The controller's command for step k (`None`: not in process, or no command this step).
    pub command: Option<Command>,
}

/// Nodes answered in sim-server's process.
pub trait LocalNodes: Send {
    /// The wind node runs here (wind-node is not waited for; `wind/loads` is not subscribed).
    fn wind(&self) -> bool;
    /// The controller runs here (controller-node is not waited for; `controller/command` is not subscribed).
    fn controller(&self) -> bool;
    /// Answer the published plant state `state`. An error stops the run (as a node that fails would).
    fn answer(&mut self, state: &PlantState) -> Result<LocalAnswers, String>;
}

/// The in-process nodes with their publishers and the stepper's channels.
pub struct Local {
    nodes: Box<dyn LocalNodes>,
    inputs: Sender<Input>,
    hub: Option<Sender<HubMotion>>,
    loads_pub: Option<zenoh::pubsub::Publisher<'static>>,
    hub_wind_pub: Option<zenoh::pubsub::Publisher<'static>>,
    hub_motion_pub: Option<zenoh::pubsub::Publisher<'static>>,
    command_pub: Option<zenoh::pubsub::Publisher<'static>>,
}

impl Local {
    /// Declare the publishers of the parts that run here (congestion control as the nodes': blocking in
    /// lockstep so that the recorder loses nothing, dropping in real time).
    pub fn new(
        nodes: Box<dyn LocalNodes>,
        session: &zenoh::Session,
        topics: &hmc_messages::Topics,
        pacing: hmc_messages::Pacing,
        inputs: Sender<Input>,
        hub: Option<Sender<HubMotion>>,
    ) -> anyhow::Result<Self> {
        let cc = hmc_bus::data_congestion(pacing);
        let declare = |key: String| {
            session
                .declare_publisher(key.clone())
                .congestion_control(cc)
                .wait()
                .map_err(|e| anyhow::anyhow!("cannot declare publisher {key}: {e}"))
        };
        let (loads_pub, hub_wind_pub, hub_motion_pub) = if nodes.wind() {
            let motion = if hub.is_some() { Some(declare(topics.hub_motion())?) } else { None };
            (Some(declare(topics.wind_loads())?), Some(declare(topics.hub_wind())?), motion)
        } else {
            (None, None, None)
        };
        let command_pub = if nodes.controller() { Some(declare(topics.command())?) } else { None };
        Ok(Self { nodes, inputs, hub, loads_pub, hub_wind_pub, hub_motion_pub, command_pub })
    }

    /// Answer state `state` as the nodes would: publish, then hand the answers to the stepper (the hub
    /// sample first, as wind-node sends it first).
    pub fn answer(&mut self, state: &PlantState) -> Result<(), String> {
        let answers = self.nodes.answer(state)?;
        if let Some((motion, loads, hub_wind)) = answers.wind {
            if let (Some(m), Some(tx)) = (motion, self.hub.as_ref()) {
                put(self.hub_motion_pub.as_ref(), &m);
                let _ = tx.send(m);
            }
            put(self.loads_pub.as_ref(), &loads);
            put(self.hub_wind_pub.as_ref(), &hub_wind);
            let _ = self.inputs.send(Input::Wind(Arrival { msg: loads, at: Instant::now() }));
        }
        if let Some(c) = answers.command {
            put(self.command_pub.as_ref(), &c);
            let _ = self.inputs.send(Input::Command(Arrival { msg: c, at: Instant::now() }));
        }
        Ok(())
    }
}

fn put<T: serde::Serialize>(publisher: Option<&zenoh::pubsub::Publisher<'static>>, msg: &T) {
    if let Some(p) = publisher {
        if let Err(e) = p.put(encode(msg)).wait() {
            tracing::warn!("cannot publish {}: {e}", p.key_expr());
        }
    }
}
