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
use zenoh::Wait;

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

/// The wind node's publishers, counting what they publish in the node's status.
struct WindPublishers {
    loads: zenoh::pubsub::Publisher<'static>,
    hub_wind: zenoh::pubsub::Publisher<'static>,
    hub_motion: Option<zenoh::pubsub::Publisher<'static>>,
    counters: hmc_bus::NodeCounters,
}

impl WindPublishers {
    /// Publish the answer to plant state `step`: the hub of the next state first (sim-server needs it before
    /// it steps on these loads), then `wind/loads` and `wind/hub`.
    fn publish(&self, step: u64, answer: &WindAnswer) {
        if let (Some(m), Some(p)) = (&answer.hub_motion, self.hub_motion.as_ref()) {
            match p.put(hmc_messages::encode(m)).wait() {
                Ok(()) => self.counters.count_published("hub/motion"),
                Err(e) => tracing::warn!("publish hub/motion for step {}: {e}", step + 1),
            }
        }
        match self.loads.put(hmc_messages::encode(&answer.loads)).wait() {
            Ok(()) => self.counters.count_published("wind/loads"),
            Err(e) => tracing::warn!("publish wind/loads for step {step}: {e}"),
        }
        match self.hub_wind.put(hmc_messages::encode(&answer.hub_wind)).wait() {
            Ok(()) => self.counters.count_published("wind/hub"),
            Err(e) => tracing::warn!("publish wind/hub for step {step}: {e}"),
        }
    }

    /// Decode one `plant/state` payload and publish the answer to it; an error stops the node.
    fn answer(&self, wind: &mut WindNode, bytes: &[u8]) -> Result<()> {
        let Some(state) = decode_counted::<PlantState>(&self.counters.stats, "plant/state", bytes) else {
            return Ok(());
        };
        if let Some(a) = wind.answer(&state)? {
            self.publish(state.step, &a);
        }
        Ok(())
    }
}

/// Run the wind node until the run ends or the process is signalled.
///
/// Lockstep: each state is answered inside the Zenoh subscriber callback, on the thread that received it,
/// so the answer leaves without waking this task (one thread wake-up less per exchange, issue #16). Real
/// time: the callback queues the states and this task answers only the newest (the skipped ones count as
/// `stale`), so a node that falls behind catches up instead of answering old steps.
pub async fn run(args: WindNodeArgs) -> Result<()> {
    let scenario = args.common.scenario()?;
    let topics = args.common.topics(&scenario);
    let wind = WindNode::from_scenario(&scenario)?;
    let real_time = scenario.run.pacing == Pacing::RealTime;
    let session = hmc_bus::open_session(&args.common.zenoh, Mode::Client).await?;
    let node = NodeHandle::declare(&session, &topics, NODE_NAME).await?;
    let cc = hmc_bus::data_congestion(scenario.run.pacing);
    let declare = |key: String, what: &'static str| {
        session.declare_publisher(key).congestion_control(cc).wait().map_err(hmc_bus::zerr(what))
    };
    let pubs = WindPublishers {
        loads: declare(topics.wind_loads(), "declare wind/loads")?,
        hub_wind: declare(topics.hub_wind(), "declare wind/hub")?,
        hub_motion: if wind.moves_hub() { Some(declare(topics.hub_motion(), "declare hub/motion")?) } else { None },
        counters: node.counters(),
    };
    let wind = std::sync::Arc::new(std::sync::Mutex::new(wind));
    // A failure on the callback's thread (the hub source) reaches the loop here, once.
    let (fail_tx, mut fail_rx) = tokio::sync::mpsc::unbounded_channel::<anyhow::Error>();
    let pubs = std::sync::Arc::new(pubs);
    let (queued, answering) = if real_time {
        let sub =
            session.declare_subscriber(topics.plant_state()).await.map_err(hmc_bus::zerr("subscribe plant/state"))?;
        (Some(sub), None)
    } else {
        let (wind, pubs) = (wind.clone(), pubs.clone());
        let failed = std::sync::atomic::AtomicBool::new(false);
        let sub = session
            .declare_subscriber(topics.plant_state())
            .callback(move |sample| {
                if failed.load(std::sync::atomic::Ordering::Relaxed) {
                    return;
                }
                let mut wind = wind.lock().unwrap_or_else(|p| p.into_inner());
                if let Err(e) = pubs.answer(&mut wind, &sample.payload().to_bytes()) {
                    failed.store(true, std::sync::atomic::Ordering::Relaxed);
                    let _ = fail_tx.send(e);
                }
            })
            .await
            .map_err(hmc_bus::zerr("subscribe plant/state"))?;
        (None, Some(sub))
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
            Some(e) = fail_rx.recv() => {
                result = Err(e);
                break;
            }
            s = hmc_bus::next_sample(queued.as_ref()) => {
                let (Ok(mut sample), Some(sub)) = (s, queued.as_ref()) else {
                    result = Err(anyhow!("plant/state subscriber closed"));
                    break;
                };
                // Answer only the newest state; the skipped ones are stale.
                while let Ok(Some(newer)) = sub.try_recv() {
                    node.stats.received("plant/state");
                    node.stats.stale("plant/state");
                    sample = newer;
                }
                let mut wind = wind.lock().unwrap_or_else(|p| p.into_inner());
                if let Err(e) = pubs.answer(&mut wind, &sample.payload().to_bytes()) {
                    result = Err(e);
                    break;
                }
            }
        }
    }
    drop(answering);
    node.set_state(if result.is_ok() { "finished" } else { "failed" }, result.as_ref().err().map(|e| e.to_string()));
    node.close().await;
    let _ = session.close().await;
    let wind = wind.lock().unwrap_or_else(|p| p.into_inner());
    tracing::info!(answered = wind.answered(), unusable = wind.unusable(), "wind-node stopped");
    result
}
