//! # hmc-live-bridge — watch a run live in Foxglove
//!
//! Serves a run over the Foxglove WebSocket protocol (Foxglove SDK; subprotocol `foxglove.sdk.v1`, or its
//! older name `foxglove.websocket.v1` for `@foxglove/ws-protocol` clients and Lichtblick, see [`front`]) on
//! `127.0.0.1:<port>` (default 8765, never another address), in one of two ways sharing the same core
//! ([`view::LiveView`]):
//!
//! - **inside the recorder** ([`mod@recorder`], `hmc recorder --live`, what `hmc run --live` starts): the recorder
//!   already receives every topic, so the live view costs no extra Zenoh subscriber, and the scene is written
//!   straight into the MCAP (no Zenoh round trip). This is the way that does not slow a lockstep run
//!   (docs/BENCHMARKS.md, "Live view");
//! - as **its own process** ([`run`], `hmc bridge` / `live-bridge`): subscribes to `<prefix>/**` and publishes
//!   the scene on Zenoh (`<prefix>/viz/tf`, `<prefix>/viz/scene`) so a recorder records it. One more
//!   subscriber of every plant state: it costs a lockstep run on a small machine about a quarter of its speed.
//!
//! Either way:
//! - one Foxglove channel per Zenoh key, **named like the recorder's MCAP channels** (the full key, e.g.
//!   `hmc/reference/plant/state`), message encoding `json`, schema encoding `jsonschema` with the same schemas
//!   (`hmc_messages::schema_json`), so one Foxglove layout works live and on a recording;
//! - the 3D scene of the lift ([`scene`]): `foxglove.FrameTransforms` on `<prefix>/viz/tf` and
//!   `foxglove.SceneUpdate` on `<prefix>/viz/scene`, to the viewers at most 30 times per wall second, and
//!   recorded (or published) on a fixed sim-time grid (by default every 0.1 s of sim time in the recorder,
//!   0.05 s in the stand-alone bridge);
//! - time: every message is logged with log time = its `sim_time` (messages without one: the latest sim time
//!   seen), and the server broadcasts the sim time (Foxglove `Time` capability), so plots follow the
//!   simulation clock, not the wall clock, also when a lockstep run goes faster than real time;
//! - a viewer that is absent costs nothing but a lookup per message; a slow viewer never blocks: the SDK
//!   queues at most [`VIEWER_BACKLOG`] messages for it and drops the oldest.

pub mod client;
pub mod front;
pub mod recorder;
pub mod scene;
pub mod view;

/// The JSON-Schema validator of the tests (the scene's and the view's unit tests, and tests/bridge_e2e.rs).
#[cfg(test)]
#[path = "../tests/support/foxglove_schema.rs"]
mod foxglove_schema;

pub use recorder::{record_with_live, recorder, LiveArgs};
pub use view::{
    LiveView, LiveViewOptions, DEFAULT_RECORDED_VIZ_INTERVAL, DEFAULT_SCENE_RATE, DEFAULT_VIZ_INTERVAL, VIEWER_BACKLOG,
};

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::scene::SceneGeometry;
use anyhow::{anyhow, Context as _, Result};
use foxglove::Context;
use hmc_bus::{CommonArgs, Mode, NodeHandle};
use hmc_messages::{RunState, Status, Topics};

/// Name of the bridge on the bus (liveliness token, heartbeat, status).
pub const NODE_NAME: &str = "live-bridge";
/// Default WebSocket port (Foxglove's default for live connections).
pub const DEFAULT_PORT: u16 = 8765;
/// Samples the Zenoh callback may queue for the bridge before it drops (≈ 10 s of a run's topics at
/// 100 Hz exchanges with ~8 topics per exchange).
pub const QUEUE_CAPACITY: usize = 8192;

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
    /// Simulation-time interval between two 3D scenes (transforms + scene entities) \[s\]: a scene is built
    /// for the first plant state at or after each multiple. 0: every plant state. The default 0.05 s (20 Hz
    /// of sim time, every 5th exchange at 100 Hz) is smooth in Foxglove and keeps the bridge's CPU share small
    /// (see docs/BENCHMARKS.md, "Live view").
    #[arg(long, default_value_t = DEFAULT_VIZ_INTERVAL)]
    pub viz_interval: f64,
    /// Maximum rate of scenes and time messages sent to the viewers [Hz of wall time] (0: no limit).
    #[arg(long, default_value_t = DEFAULT_SCENE_RATE)]
    pub scene_rate: f64,
    /// Maximum rate of the messages of one topic forwarded to the viewers [Hz of wall time] (0: every one).
    #[arg(long, default_value_t = DEFAULT_SCENE_RATE)]
    pub forward_rate: f64,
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

/// Start a bridge: open the Zenoh session, bind the WebSocket server, subscribe, and serve in a task.
pub async fn start(args: BridgeArgs) -> Result<RunningBridge> {
    let own = args.common.scenario()?;
    let topics = args.common.topics(&own);
    let session = hmc_bus::open_session(&args.common.zenoh, Mode::Client).await?;

    if !(args.viz_interval >= 0.0 && args.viz_interval.is_finite()) {
        return Err(anyhow!("--viz-interval must be a number of seconds >= 0, not {}", args.viz_interval));
    }
    let ctx = Context::new();
    let live = view::start_server(&ctx, args.port, "hmc-cosim live bridge").await?;
    let port = live.port;
    if let Some(f) = &args.port_file {
        std::fs::write(f, format!("{port}\n")).with_context(|| format!("cannot write port file {}", f.display()))?;
    }
    tracing::info!(
        prefix = topics.prefix(),
        "Foxglove live view on ws://127.0.0.1:{port} (open it in Foxglove: Open connection → Foxglove WebSocket)"
    );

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

    let explicit = args.common.scenario_args.is_given();
    let scenario = if explicit {
        own
    } else {
        match hmc_bus::scenario_from_server(
            &session,
            &topics,
            Duration::from_secs_f64(args.scenario_timeout.max(0.0)),
            "bridge",
        )
        .await
        {
            Some(s) => s,
            None => {
                tracing::info!(
                    "no scenario from sim-server (not up yet?); drawing the scene with the bridge's scenario"
                );
                own
            }
        }
    };
    let geometry = SceneGeometry::from_scenario(&scenario).context("the 3D scene needs the plant of the scenario")?;

    let options = LiveViewOptions {
        viz_interval: (!args.no_viz_on_bus).then_some(args.viz_interval),
        scene_rate: args.scene_rate,
        forward_rate: args.forward_rate,
        // The bridge publishes its scenes on the bus for the recorder: they cannot wait for the end.
        defer_recorded: 0,
    };
    let view = LiveView::new(ctx, live.handle.clone(), &topics, geometry, options, counters.clone())?;

    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let task = {
        let state = Serve {
            session,
            topics: topics.clone(),
            view,
            live,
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
    view: LiveView,
    exit_with_run: bool,
    drain: Duration,
    node: NodeHandle,
    live: view::LiveServer,
}

impl Serve {
    async fn serve(
        mut self,
        mut rx: tokio::sync::mpsc::Receiver<(String, Vec<u8>)>,
        mut stop: tokio::sync::watch::Receiver<bool>,
    ) -> Result<BridgeSummary> {
        let status_key = self.topics.status();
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
            if let Some(scene) = self.view.on_message(&key, &bytes, std::time::Instant::now()) {
                for (k, payload) in scene {
                    let rel = self.topics.relative(&k).unwrap_or(&k).to_string();
                    match self.session.put(k.as_str(), payload).await {
                        Ok(()) => self.node.count_published(&rel),
                        Err(e) => tracing::warn!("cannot publish {k}: {e}"),
                    }
                }
            }
            if self.exit_with_run && end_at.is_none() && key == status_key {
                if let Ok(st) = hmc_messages::decode::<Status>(&bytes) {
                    if matches!(st.state, RunState::Finished | RunState::Stopped | RunState::Failed) {
                        tracing::info!(state = ?st.state, "run ended; the bridge exits after the drain");
                        end_at = Some(tokio::time::Instant::now() + self.drain);
                    }
                }
            }
        };
        self.node.set_state("finished", None);
        let summary = self.view.counters().summary();
        self.node.close().await;
        drop(self.view);
        self.live.stop().await;
        let _ = self.session.close().await;
        result.map(|_| summary)
    }
}
