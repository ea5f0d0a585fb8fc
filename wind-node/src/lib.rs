//! # hmc-wind-node — the wind field and the aerodynamic loads on the bus
//!
//! [`run`] builds the scenario's [`WindField`] (Kaimal box, TurbSim file, steady or step flow) and [`Aero`]
//! model, declares liveliness `alive/wind-node` once they are ready, subscribes `plant/state` and answers each
//! accepted state with `wind/loads` for the same step (lockstep) and `wind/hub`. It publishes
//! `node/wind-node/status` at 1 Hz and exits on Ctrl-C/SIGTERM or when `sim/status` reports
//! finished/stopped/failed.
//!
//! The moving hub (issue #20): with `[hub] source = "tower"` or `"file"` the node also runs the hub-motion
//! source of `hmc-hub` and, answering plant state k, publishes `hub/motion` for step k + 1 *before*
//! `wind/loads` k, so sim-server has the hub of the state it is about to compute. Why here and not in a node
//! of its own: the tower's wind drag needs the same turbulent field that loads the blade (a gust that pushes
//! the blade also pushes the tower); a separate node would rebuild the field (seconds, megabytes) or lag a
//! step behind `wind/hub`, and it would be one more process to start, watch and wait for in lockstep. A HIL
//! rig or your own source replaces it by publishing `hub/motion` itself with this node's `[hub] source =
//! "none"` — sim-server only needs the samples (docs/messages.md).
//!
//! Real-time pacing: the plant never waits for this node; when states queue up (the node fell behind), only
//! the newest is answered and the skipped ones are counted as `stale` in the status, so the answer is always
//! for the latest step.

use anyhow::{anyhow, Context, Result};
use hmc_bus::{decode_counted, CommonArgs, Mode, NodeHandle};
use hmc_messages::{HubWind, Pacing, PlantState, Validate, SCHEMA_VERSION};
use hmc_wind::{Aero, WindField};

/// Node name: liveliness `alive/<NODE_NAME>`, status `node/<NODE_NAME>/status`.
pub const NODE_NAME: &str = "wind-node";

/// Arguments of the wind node.
#[derive(Debug, Clone, clap::Args)]
pub struct WindNodeArgs {
    /// Zenoh, run prefix, scenario and log arguments shared by every node.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// The hub-wind message for `state`'s step, from the loads' hub wind.
pub fn hub_wind(seq: u64, step: u64, sim_time: f64, velocity: [f64; 3]) -> HubWind {
    HubWind { schema_version: SCHEMA_VERSION, seq, step, sim_time, velocity, speed: velocity[0].hypot(velocity[1]) }
}

/// The hub-motion source of the scenario (`None` for the fixed hub), reading `hub.file` for source `file`.
pub fn hub_source(scenario: &hmc_messages::scenario::Scenario) -> Result<Option<hmc_hub::HubMotionSource>> {
    let text = match scenario.hub.source {
        hmc_messages::scenario::HubSource::File => {
            let path = std::path::Path::new(&scenario.hub.file);
            Some(hmc_messages::read_text_bounded(path, hmc_messages::MAX_TEXT_FILE_BYTES).with_context(|| {
                format!("cannot read the hub trajectory `{}` (scenario key hub.file)", path.display())
            })?)
        }
        _ => None,
    };
    hmc_hub::HubMotionSource::from_scenario(scenario, text.as_deref())
        .map_err(|e| anyhow!("{e} (scenario section [hub], docs/scenario.md)"))
}

/// The moving hub while the node runs: the source, the step its state is at, and the payload sequence.
struct HubRunner {
    source: hmc_hub::HubMotionSource,
    scenario: hmc_messages::scenario::Scenario,
    nominal: [f64; 3],
    at_step: u64,
    seq: u64,
    warned_end: bool,
}

impl HubRunner {
    /// The sample of step `k` (≥ the source's step; a step back — a reset — restarts the source), advanced
    /// with the hub wind `wind`.
    fn sample(&mut self, k: u64, wind: [f64; 3]) -> Result<hmc_messages::HubMotion> {
        let dt = self.scenario.run.exchange_interval;
        if k < self.at_step {
            self.source = hub_source(&self.scenario)?.ok_or_else(|| anyhow!("hub source vanished"))?;
            self.at_step = 0;
        }
        let mut kin = self.source.initial();
        while self.at_step < k {
            self.at_step += 1;
            kin = self.source.advance(self.at_step as f64 * dt, dt, wind);
        }
        let t = k as f64 * dt;
        if !self.warned_end && self.source.ended(t) {
            self.warned_end = true;
            tracing::warn!(
                t,
                file = self.scenario.hub.file,
                "the hub trajectory ended: the hub holds its last sample from here"
            );
        }
        let msg = hmc_hub::message(self.seq, k, t, self.source.name(), self.nominal, &kin);
        self.seq += 1;
        Ok(msg)
    }
}

/// What the wind node answers to one plant state, in the order it publishes them.
#[derive(Debug, Clone)]
pub struct WindAnswer {
    /// `hub/motion` for step k + 1 (published first: sim-server needs it before it steps on these loads);
    /// `None` for the fixed hub.
    pub hub_motion: Option<hmc_messages::HubMotion>,
    /// `wind/loads` for step k.
    pub loads: hmc_messages::WindLoads,
    /// `wind/hub` for step k.
    pub hub_wind: HubWind,
}

/// The wind node without the bus: the scenario's wind field, aerodynamics and moving hub, answering plant
/// states. [`run`] puts it on Zenoh; sim-server can also run it in its own process (`hmc run --wind
/// in-process`, issue #16).
pub struct WindNode {
    field: WindField,
    aero: Aero,
    hub: Option<HubRunner>,
    seq: u64,
    unusable: u64,
}

impl WindNode {
    /// Build the field (seconds for a turbulent box), the aerodynamic model and the hub source.
    pub fn from_scenario(scenario: &hmc_messages::scenario::Scenario) -> Result<Self> {
        let started = std::time::Instant::now();
        let field = WindField::from_scenario(scenario).context("cannot build the wind field")?;
        let aero = Aero::from_scenario(scenario).context("cannot build the aerodynamic model")?;
        tracing::info!(
            model = ?scenario.wind.model,
            mean_speed = field.mean_speed(),
            sections = aero.sections(),
            build_s = started.elapsed().as_secs_f64(),
            "wind field ready"
        );
        let hub = match hub_source(scenario)? {
            Some(source) => {
                if let hmc_hub::HubMotionSource::Tower(t) = &source {
                    let [fa, ss] = t.modes();
                    tracing::info!(
                        fore_aft_hz = fa.frequency_hz(),
                        side_side_hz = ss.frequency_hz(),
                        hs = scenario.hub.significant_wave_height,
                        tp = scenario.hub.peak_period,
                        "hub tower model ready"
                    );
                }
                Some(HubRunner {
                    nominal: hmc_hub::nominal_hub(scenario),
                    source,
                    scenario: scenario.clone(),
                    at_step: 0,
                    seq: 0,
                    warned_end: false,
                })
            }
            None => None,
        };
        Ok(Self { field, aero, hub, seq: 0, unusable: 0 })
    }

    /// Whether the node publishes `hub/motion` (the scenario's hub moves).
    pub fn moves_hub(&self) -> bool {
        self.hub.is_some()
    }

    /// Answer plant state `state`: `Ok(None)` when its loads are not publishable (a finite but absurd state
    /// can overflow them: never send what the plant would reject; said once); an error when the hub source
    /// fails (the node stops).
    pub fn answer(&mut self, state: &PlantState) -> Result<Option<WindAnswer>> {
        let mut loads = self.aero.loads(&self.field, state);
        if let Err(e) = loads.check() {
            self.unusable += 1;
            if self.unusable == 1 {
                tracing::warn!(
                    step = state.step,
                    "loads for this plant state are not publishable ({e}); skipping such states"
                );
            }
            return Ok(None);
        }
        loads.seq = self.seq;
        let hub_motion = match self.hub.as_mut() {
            Some(h) => Some(h.sample(state.step + 1, loads.hub_wind)?),
            None => None,
        };
        let hub_wind = hub_wind(self.seq, state.step, state.sim_time, loads.hub_wind);
        self.seq += 1;
        Ok(Some(WindAnswer { hub_motion, loads, hub_wind }))
    }

    /// States answered.
    pub fn answered(&self) -> u64 {
        self.seq
    }

    /// States whose loads were not publishable.
    pub fn unusable(&self) -> u64 {
        self.unusable
    }
}

/// Run the wind node until the run ends or the process is signalled.
pub async fn run(args: WindNodeArgs) -> Result<()> {
    let scenario = args.common.scenario()?;
    let topics = args.common.topics(&scenario);
    let mut wind = WindNode::from_scenario(&scenario)?;
    let real_time = scenario.run.pacing == Pacing::RealTime;
    let session = hmc_bus::open_session(&args.common.zenoh, Mode::Client).await?;
    let node = NodeHandle::declare(&session, &topics, NODE_NAME).await?;
    let sub = session.declare_subscriber(topics.plant_state()).await.map_err(hmc_bus::zerr("subscribe plant/state"))?;
    let cc = hmc_bus::data_congestion(scenario.run.pacing);
    let loads_pub = session
        .declare_publisher(topics.wind_loads())
        .congestion_control(cc)
        .await
        .map_err(hmc_bus::zerr("declare wind/loads"))?;
    let hub_pub = session
        .declare_publisher(topics.hub_wind())
        .congestion_control(cc)
        .await
        .map_err(hmc_bus::zerr("declare wind/hub"))?;
    let hub_motion_pub = if wind.moves_hub() {
        Some(
            session
                .declare_publisher(topics.hub_motion())
                .congestion_control(cc)
                .await
                .map_err(hmc_bus::zerr("declare hub/motion"))?,
        )
    } else {
        None
    };
    // Real time: this process's threads under SCHED_FIFO, busy-poll if asked (run.realtime_priority, run.busy_poll).
    let _realtime = hmc_bus::realtime::prepare(&scenario.run, NODE_NAME);
    tracing::info!(prefix = topics.prefix(), real_time, "wind-node running");
    let run_end = hmc_bus::wait_for_run_end(&session, &topics);
    tokio::pin!(run_end);
    let mut result = Ok(());
    loop {
        tokio::select! {
            r = &mut run_end => {
                if let Err(e) = r {
                    tracing::warn!("status watch ended: {e}");
                }
                break;
            }
            s = sub.recv_async() => {
                let Ok(mut sample) = s else {
                    result = Err(anyhow!("plant/state subscriber closed"));
                    break;
                };
                if real_time {
                    // Answer only the newest state; the skipped ones are stale.
                    while let Ok(Some(newer)) = sub.try_recv() {
                        node.stats.received("plant/state");
                        node.stats.stale("plant/state");
                        sample = newer;
                    }
                }
                let bytes = sample.payload().to_bytes();
                let Some(state) = decode_counted::<PlantState>(&node.stats, "plant/state", &bytes) else { continue };
                let answer = match wind.answer(&state) {
                    Ok(Some(a)) => a,
                    Ok(None) => continue,
                    Err(e) => {
                        result = Err(e);
                        break;
                    }
                };
                // The hub of the next state first (sim-server needs it before it steps on these loads).
                if let (Some(m), Some(p)) = (&answer.hub_motion, hub_motion_pub.as_ref()) {
                    match p.put(hmc_messages::encode(m)).await {
                        Ok(()) => node.count_published("hub/motion"),
                        Err(e) => tracing::warn!("publish hub/motion for step {}: {e}", state.step + 1),
                    }
                }
                match loads_pub.put(hmc_messages::encode(&answer.loads)).await {
                    Ok(()) => node.count_published("wind/loads"),
                    Err(e) => tracing::warn!("publish wind/loads for step {}: {e}", state.step),
                }
                match hub_pub.put(hmc_messages::encode(&answer.hub_wind)).await {
                    Ok(()) => node.count_published("wind/hub"),
                    Err(e) => tracing::warn!("publish wind/hub for step {}: {e}", state.step),
                }
            }
        }
    }
    node.set_state(if result.is_ok() { "finished" } else { "failed" }, result.as_ref().err().map(|e| e.to_string()));
    node.close().await;
    let _ = session.close().await;
    tracing::info!(answered = wind.answered(), unusable = wind.unusable(), "wind-node stopped");
    result
}
