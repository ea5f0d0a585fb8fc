//! # hmc-live-bridge — watch a run live in Foxglove
//!
//! A process of its own (`hmc bridge`, or `hmc run --live`) that subscribes to every topic of a run
//! (`<prefix>/**`) and serves them over the Foxglove WebSocket protocol (Foxglove SDK, subprotocol
//! `foxglove.sdk.v1`) on `127.0.0.1:<port>` (default 8765, never another address):
//!
//! - one Foxglove channel per Zenoh key, **named like the recorder's MCAP channels** (the full key, e.g.
//!   `hmc/reference/plant/state`), message encoding `json`, schema encoding `jsonschema` with the same schemas
//!   (`hmc_messages::schema_json`), so one Foxglove layout works live and on a recording;
//! - for every plant state, the 3D scene of the lift ([`hmc_messages::viz`]): `foxglove.FrameTransforms` on
//!   `<prefix>/viz/tf` and `foxglove.SceneUpdate` on `<prefix>/viz/scene`, served to Foxglove **and** published
//!   on Zenoh (JSON), so the recorder records them with their Foxglove schemas;
//! - time: every message is logged with log time = its `sim_time` (messages without one: the latest sim time
//!   seen), and the server broadcasts the sim time (Foxglove `Time` capability), so plots follow the
//!   simulation clock, not the wall clock, also when a lockstep run goes faster than real time.
//!
//! The bridge never slows the co-simulation: the Zenoh callback only copies the sample into a bounded queue
//! (`try_send`; when the bridge falls behind, samples are dropped and counted, never waited for), and the
//! Foxglove server queues at most a backlog per viewer and drops the oldest for a slow viewer.

pub mod client;

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Context as _, Result};
use foxglove::websocket::Capability;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use hmc_bus::{CommonArgs, Mode, NodeHandle};
use hmc_messages::scenario::Scenario;
use hmc_messages::viz::{self, SceneGeometry};
use hmc_messages::{ControlReply, ControlRequest, PlantState, RunState, Status, Topics};

/// Name of the bridge on the bus (liveliness token, heartbeat, status).
pub const NODE_NAME: &str = "live-bridge";
/// Default simulation-time interval between two scenes [s] (see [`BridgeArgs::viz_interval`]).
pub const DEFAULT_VIZ_INTERVAL: f64 = 0.05;
/// Default WebSocket port (Foxglove's default for live connections).
pub const DEFAULT_PORT: u16 = 8765;
/// Samples the Zenoh callback may queue for the bridge before it drops (≈ 10 s of a run's topics at
/// 100 Hz exchanges with ~8 topics per exchange).
pub const QUEUE_CAPACITY: usize = 8192;
/// Messages the Foxglove server buffers per viewer before it drops the oldest (≈ 5 s of a run).
pub const VIEWER_BACKLOG: usize = 4096;

/// Arguments of `hmc bridge`.
#[derive(Debug, Clone, clap::Args)]
pub struct BridgeArgs {
    /// Zenoh, run prefix, scenario and log arguments shared by every node. The scenario is only used for the
    /// scene geometry when sim-server does not answer `get_scenario`, or when `--scenario`/`--set` is given.
    #[command(flatten)]
    pub common: CommonArgs,
    /// WebSocket port on 127.0.0.1 (0: any free port, printed at start).
    #[arg(long, env = "HMC_BRIDGE_PORT", default_value_t = DEFAULT_PORT)]
    pub port: u16,
    /// Simulation-time interval between two 3D scenes (transforms + scene entities) [s]: a scene is built
    /// for the first plant state at or after each multiple. 0: every plant state. The default 0.05 s (20 Hz
    /// of sim time, every 5th exchange at 100 Hz) is smooth in Foxglove and keeps the bridge's CPU share small
    /// (see docs/BENCHMARKS.md, "Live view").
    #[arg(long, default_value_t = DEFAULT_VIZ_INTERVAL)]
    pub viz_interval: f64,
    /// Do not publish the scene on Zenoh (it is still served to Foxglove); the recording then has no scene.
    #[arg(long)]
    pub no_viz_on_bus: bool,
    /// Exit when sim-server reports the end of the run (finished, stopped, failed), after `--drain`.
    #[arg(long)]
    pub exit_with_run: bool,
    /// Seconds to keep serving after the run ended (with `--exit-with-run`).
    #[arg(long, default_value_t = 0.5)]
    pub drain: f64,
    /// Seconds to wait for sim-server's scenario (`sim/control` `get_scenario`) before using the arguments'.
    #[arg(long, default_value_t = 2.0)]
    pub scenario_timeout: f64,
    /// Write the bound port to this file once the server listens (for scripts and tests using `--port 0`).
    #[arg(long, value_name = "FILE")]
    pub port_file: Option<PathBuf>,
    /// Key expressions to serve, relative to the run prefix (repeatable; default `**`, every topic). Each
    /// subscribed key costs the hub one more copy per message: `--topics plant/state --topics 'sim/*'` serves
    /// the scene and the plant plots at the least cost to a lockstep run (docs/BENCHMARKS.md, "Live view").
    #[arg(long = "topics", value_name = "KEYEXPR")]
    pub topics: Vec<String>,
}

impl BridgeArgs {
    /// Arguments for a bridge on `endpoint` and run `run`, with the other options at their defaults.
    pub fn new(endpoint: &str, run: &str, port: u16) -> Self {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct P {
            #[command(flatten)]
            a: BridgeArgs,
        }
        let mut a = P::parse_from(["bridge"]).a;
        a.common.zenoh.endpoint = endpoint.to_string();
        a.common.zenoh.run = Some(run.to_string());
        a.port = port;
        a
    }
}

/// Counters of a bridge, readable while it runs.
#[derive(Debug, Default)]
pub struct BridgeCounters {
    /// Samples received from Zenoh.
    pub received: AtomicU64,
    /// Samples dropped because the bridge's queue was full (the bridge fell behind).
    pub dropped: AtomicU64,
    /// Messages logged to the Foxglove channels (bus topics and scene).
    pub logged: AtomicU64,
    /// Plant states turned into a scene.
    pub scenes: AtomicU64,
    /// Plant states that did not decode (counted, not served as scene).
    pub rejected: AtomicU64,
}

/// A snapshot of [`BridgeCounters`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BridgeSummary {
    /// Samples received from Zenoh.
    pub received: u64,
    /// Samples dropped (queue full).
    pub dropped: u64,
    /// Messages logged to Foxglove channels.
    pub logged: u64,
    /// Scenes built.
    pub scenes: u64,
    /// Plant states rejected.
    pub rejected: u64,
}

impl BridgeCounters {
    /// Snapshot.
    pub fn summary(&self) -> BridgeSummary {
        BridgeSummary {
            received: self.received.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            logged: self.logged.load(Ordering::Relaxed),
            scenes: self.scenes.load(Ordering::Relaxed),
            rejected: self.rejected.load(Ordering::Relaxed),
        }
    }
}

/// A bridge running in this process.
pub struct RunningBridge {
    /// The WebSocket port it listens on (127.0.0.1).
    pub port: u16,
    /// Live counters.
    pub counters: Arc<BridgeCounters>,
    stop: tokio::sync::watch::Sender<bool>,
    task: tokio::task::JoinHandle<Result<BridgeSummary>>,
}

impl RunningBridge {
    /// Ask the bridge to stop and wait for it.
    pub async fn stop(self) -> Result<BridgeSummary> {
        let _ = self.stop.send(true);
        self.wait().await
    }
    /// Wait until the bridge ends by itself (`--exit-with-run`, Ctrl-C, SIGTERM).
    pub async fn wait(self) -> Result<BridgeSummary> {
        self.task.await.map_err(|e| anyhow!("bridge task failed: {e}"))?
    }
}

/// `hmc bridge`: serve the run until Ctrl-C / SIGTERM (or the end of the run with `--exit-with-run`).
pub async fn run(args: BridgeArgs) -> Result<()> {
    hmc_bus::init_tracing(&args.common.log);
    let bridge = start(args).await?;
    let stop = bridge.stop.clone();
    let signal = tokio::spawn(async move {
        hmc_bus::shutdown_signal().await;
        let _ = stop.send(true);
    });
    let summary = bridge.wait().await;
    signal.abort();
    let s = summary?;
    tracing::info!(
        received = s.received,
        dropped = s.dropped,
        logged = s.logged,
        scenes = s.scenes,
        rejected = s.rejected,
        "live bridge stopped"
    );
    Ok(())
}

/// Ask sim-server for the scenario in force (`sim/control` `get_scenario`); `None` when nobody answers.
async fn scenario_from_server(session: &zenoh::Session, topics: &Topics, timeout: Duration) -> Option<Scenario> {
    let request = hmc_messages::encode(&ControlRequest::GetScenario);
    let replies = session.get(topics.control()).payload(request).timeout(timeout).await.ok()?;
    let deadline = tokio::time::Instant::now() + timeout;
    while let Ok(Ok(reply)) = tokio::time::timeout_at(deadline, replies.recv_async()).await {
        let Ok(sample) = reply.result() else { continue };
        let Ok(r) = hmc_messages::decode::<ControlReply>(&sample.payload().to_bytes()) else { continue };
        if let Some(v) = r.scenario {
            match serde_json::from_value::<Scenario>(v) {
                Ok(s) => return Some(s),
                Err(e) => tracing::warn!("sim-server's scenario does not parse ({e}); using the bridge's arguments"),
            }
        }
    }
    None
}

/// The `sim_time` of a payload, if it has one (parsed without building the whole message).
fn payload_sim_time(bytes: &[u8]) -> Option<f64> {
    #[derive(serde::Deserialize)]
    struct Head {
        sim_time: Option<f64>,
    }
    serde_json::from_slice::<Head>(bytes).ok().and_then(|h| h.sim_time).filter(|t| t.is_finite())
}

/// Foxglove channels, one per key, created when a key is first seen.
struct Channels {
    ctx: Arc<Context>,
    topics: Topics,
    by_key: std::collections::HashMap<String, Arc<RawChannel>>,
}

impl Channels {
    fn get(&mut self, key: &str) -> Result<&Arc<RawChannel>> {
        if !self.by_key.contains_key(key) {
            let mut b = ChannelBuilder::new(key).message_encoding("json").context(&self.ctx);
            if let Some(name) = self.topics.payload_type(key) {
                if let Some(schema) = hmc_messages::schema_json(name) {
                    b = b.schema(Schema::new(name, "jsonschema", schema.into_bytes()));
                }
            }
            let ch = b.build_raw().map_err(|e| anyhow!("cannot create Foxglove channel {key}: {e}"))?;
            tracing::debug!(topic = key, "advertised channel");
            self.by_key.insert(key.to_string(), ch);
        }
        self.by_key.get(key).ok_or_else(|| anyhow!("channel {key} vanished"))
    }
}

/// Start a bridge: open the Zenoh session, bind the WebSocket server, subscribe, and serve in a task.
pub async fn start(args: BridgeArgs) -> Result<RunningBridge> {
    let own = args.common.scenario()?;
    let topics = args.common.topics(&own);
    let session = hmc_bus::open_session(&args.common.zenoh, Mode::Client).await?;

    let ctx = Context::new();
    let server = WebSocketServer::new()
        .name("hmc-cosim live bridge")
        .bind("127.0.0.1", args.port)
        .capabilities([Capability::Time])
        .message_backlog_size(VIEWER_BACKLOG)
        .tokio_runtime(&tokio::runtime::Handle::current())
        .context(&ctx)
        .start()
        .await
        .map_err(|e| anyhow!("cannot start the Foxglove WebSocket server on 127.0.0.1:{}: {e}", args.port))?;
    let port = server.port();
    if let Some(f) = &args.port_file {
        std::fs::write(f, format!("{port}\n")).with_context(|| format!("cannot write port file {}", f.display()))?;
    }
    tracing::info!(prefix = topics.prefix(), "Foxglove live view on ws://127.0.0.1:{port} (open it in Foxglove: Open connection → Foxglove WebSocket)");

    let counters = Arc::new(BridgeCounters::default());
    let (tx, rx) = tokio::sync::mpsc::channel::<(String, Vec<u8>)>(QUEUE_CAPACITY);
    let keys: Vec<String> = if args.topics.is_empty() {
        vec![topics.all()]
    } else {
        args.topics.iter().map(|k| format!("{}/{}", topics.prefix(), k.trim_start_matches('/'))).collect()
    };
    let mut subscribers = Vec::with_capacity(keys.len());
    for key in &keys {
        let counters = counters.clone();
        let tx = tx.clone();
        let sub = session
            .declare_subscriber(key.as_str())
            .callback(move |sample| {
                counters.received.fetch_add(1, Ordering::Relaxed);
                let item = (sample.key_expr().as_str().to_string(), sample.payload().to_bytes().into_owned());
                if tx.try_send(item).is_err() {
                    counters.dropped.fetch_add(1, Ordering::Relaxed);
                }
            })
            .await
            .map_err(|e| anyhow!("cannot subscribe to {key}: {e}"))?;
        subscribers.push(sub);
    }
    drop(tx);
    let subscriber = subscribers;
    let node = NodeHandle::declare(&session, &topics, NODE_NAME).await?;

    let explicit = args.common.scenario.is_some() || !args.common.overrides.is_empty();
    let scenario = if explicit {
        own
    } else {
        match scenario_from_server(&session, &topics, Duration::from_secs_f64(args.scenario_timeout.max(0.0))).await {
            Some(s) => s,
            None => {
                tracing::info!("no scenario from sim-server (not up yet?); drawing the scene with the bridge's scenario");
                own
            }
        }
    };
    let geometry = SceneGeometry::from_scenario(&scenario);

    // Advertise the run's main topics at once, so a viewer can subscribe before the run starts.
    let mut channels = Channels { ctx, topics: topics.clone(), by_key: Default::default() };
    for key in [
        topics.plant_state(),
        topics.wind_loads(),
        topics.hub_wind(),
        topics.command(),
        topics.status(),
        topics.clock(),
        topics.viz("tf"),
        topics.viz("scene"),
    ] {
        channels.get(&key)?;
    }

    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let task = {
        let counters = counters.clone();
        let state = Serve {
            session,
            topics: topics.clone(),
            channels,
            server,
            geometry,
            counters,
            viz_interval: args.viz_interval,
            viz_on_bus: !args.no_viz_on_bus,
            exit_with_run: args.exit_with_run,
            drain: Duration::from_secs_f64(args.drain.max(0.0)),
            node,
        };
        tokio::spawn(async move {
            let r = state.serve(rx, stop_rx).await;
            drop(subscriber);
            r
        })
    };
    Ok(RunningBridge { port, counters, stop: stop_tx, task })
}

struct Serve {
    session: zenoh::Session,
    topics: Topics,
    channels: Channels,
    geometry: SceneGeometry,
    counters: Arc<BridgeCounters>,
    viz_interval: f64,
    viz_on_bus: bool,
    exit_with_run: bool,
    drain: Duration,
    node: NodeHandle,
    server: foxglove::WebSocketServerHandle,
}

impl Serve {
    async fn serve(
        mut self,
        mut rx: tokio::sync::mpsc::Receiver<(String, Vec<u8>)>,
        mut stop: tokio::sync::watch::Receiver<bool>,
    ) -> Result<BridgeSummary> {
        let tf_key = self.topics.viz("tf");
        let scene_key = self.topics.viz("scene");
        let mut last_ns = 0u64;
        let mut next_scene: Option<f64> = None;
        let mut end_at: Option<tokio::time::Instant> = None;
        let result: Result<()> = loop {
            let deadline = end_at.unwrap_or_else(|| tokio::time::Instant::now() + Duration::from_secs(3600));
            let (key, bytes) = tokio::select! {
                _ = stop.changed() => break Ok(()),
                _ = tokio::time::sleep_until(deadline) => break Ok(()),
                m = rx.recv() => match m {
                    Some(m) => m,
                    None => break Ok(()),
                },
            };
            let Some(rel) = self.topics.relative(&key) else { continue };
            if rel.starts_with("viz/") {
                continue; // our own scene, already served
            }
            // Without a viewer the channel has no sink: only advertise it, do not even parse the time.
            let viewer = match self.channels.get(&key) {
                Ok(ch) => ch.has_sinks().then(|| ch.clone()),
                Err(e) => {
                    tracing::warn!("{e:#}");
                    None
                }
            };
            let sim_time = if viewer.is_some() || rel == "plant/state" { payload_sim_time(&bytes) } else { None };
            let t = sim_time.map(viz::sim_time_nanos).unwrap_or(last_ns);
            last_ns = last_ns.max(t);
            if let Some(ch) = viewer {
                ch.log_with_meta(&bytes, PartialMetadata { log_time: Some(t) });
                self.counters.logged.fetch_add(1, Ordering::Relaxed);
            }
            match rel {
                "plant/state" => {
                    // Foxglove's playback clock follows the simulation (Time capability).
                    self.server.broadcast_time(t);
                    let due = next_scene.is_none_or(|next| sim_time.is_none_or(|st| st >= next - 1e-9));
                    if !due {
                        continue;
                    }
                    self.node.stats.received(rel);
                    let state = match hmc_messages::decode::<PlantState>(&bytes) {
                        Ok(s) => s,
                        Err(r) => {
                            self.node.stats.rejected(rel, &r);
                            self.counters.rejected.fetch_add(1, Ordering::Relaxed);
                            continue;
                        }
                    };
                    self.node.stats.accepted(rel);
                    self.publish_scene(&state, t, &tf_key, &scene_key).await;
                    next_scene = Some(if self.viz_interval > 0.0 {
                        ((state.sim_time / self.viz_interval + 1e-9).floor() + 1.0) * self.viz_interval
                    } else {
                        f64::NEG_INFINITY
                    });
                }
                "sim/status" if self.exit_with_run && end_at.is_none() => {
                    if let Ok(st) = hmc_messages::decode::<Status>(&bytes) {
                        if matches!(st.state, RunState::Finished | RunState::Stopped | RunState::Failed) {
                            tracing::info!(state = ?st.state, "run ended; the bridge exits after the drain");
                            end_at = Some(tokio::time::Instant::now() + self.drain);
                        }
                    }
                }
                _ => {}
            }
        };
        self.node.set_state("finished", None);
        let summary = self.counters.summary();
        self.node.close().await;
        self.server.stop().wait().await;
        let _ = self.session.close().await;
        result.map(|_| summary)
    }

    async fn publish_scene(&mut self, state: &PlantState, t: u64, tf_key: &str, scene_key: &str) {
        let tf = viz::frame_transforms(state);
        let scene = viz::scene_update(state, &self.geometry);
        for (key, rel, msg) in [(tf_key, "viz/tf", tf), (scene_key, "viz/scene", scene)] {
            let bytes = match serde_json::to_vec(&msg) {
                Ok(b) => b,
                Err(e) => {
                    tracing::warn!("cannot encode {rel}: {e}");
                    continue;
                }
            };
            match self.channels.get(key) {
                Ok(ch) => {
                    ch.log_with_meta(&bytes, PartialMetadata { log_time: Some(t) });
                    self.counters.logged.fetch_add(1, Ordering::Relaxed);
                }
                Err(e) => tracing::warn!("{e:#}"),
            }
            if self.viz_on_bus {
                match self.session.put(key, bytes).await {
                    Ok(()) => self.node.count_published(rel),
                    Err(e) => tracing::warn!("cannot publish {key}: {e}"),
                }
            }
        }
        self.counters.scenes.fetch_add(1, Ordering::Relaxed);
    }
}
