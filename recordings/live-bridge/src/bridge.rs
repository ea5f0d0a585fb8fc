//! The bridge as its own process (`hmc bridge`): subscribes to `<prefix>/**`, serves it to Foxglove and
//! publishes the 3D scene on Zenoh for a recorder to record (the crate's documentation says when to prefer
//! the live view inside the recorder).

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use crate::scene::SceneGeometry;
use crate::view::{self, LiveView, LiveViewOptions, DEFAULT_SCENE_RATE, DEFAULT_VIZ_INTERVAL};
use crate::{BridgeCounters, BridgeSummary, DEFAULT_PORT, NODE_NAME, QUEUE_CAPACITY};
use anyhow::{anyhow, Context as _, Result};
use foxglove::Context;
use hmc_bus::{CommonArgs, Mode, NodeHandle};
use hmc_messages::{RunState, Status, Topics};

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
