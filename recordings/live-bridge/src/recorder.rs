//! The live view as an option of the recorder: `hmc recorder --live [--live-port 8765]` (what `hmc run --live`
//! starts). The recorder already receives every topic of the run; its writer thread hands each message to a
//! [`LiveView`] ([`hmc_recordings::RecordTap`]), which forwards it to the viewers subscribed to its channel
//! and builds the 3D scene: for the viewers at most [`LiveArgs::live_scene_rate`] times per wall second, for
//! the recording on the sim-time grid [`LiveArgs::live_viz_interval`], written straight into the MCAP.
//! No viewer: a lookup per message, and the recorded scene (10 Hz of sim time by default).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use crate::scene::SceneGeometry;
use anyhow::{anyhow, Context as _, Result};
use foxglove::Context;
use hmc_messages::scenario::Scenario;
use hmc_recordings::{RecordArgs, RecordSummary, RecordTap};

use crate::view::{self, LiveView, LiveViewOptions, DEFAULT_RECORDED_VIZ_INTERVAL, DEFAULT_SCENE_RATE};
use crate::{BridgeCounters, DEFAULT_PORT};

/// The recorder's live-view options (`hmc recorder --live ...`).
#[derive(Debug, Clone, clap::Args)]
pub struct LiveArgs {
    /// Serve the run live to Foxglove (WebSocket on 127.0.0.1:--live-port) from the recorder, and record the
    /// 3D scene (`viz/tf`, `viz/scene`) in the MCAP.
    #[arg(long)]
    pub live: bool,
    /// WebSocket port of the live view on 127.0.0.1 (0: any free port, see --live-port-file).
    #[arg(long, env = "HMC_LIVE_PORT", default_value_t = DEFAULT_PORT)]
    pub live_port: u16,
    /// Maximum rate of 3D scenes and time messages sent to the viewers [Hz of wall time] (0: no limit).
    #[arg(long, default_value_t = DEFAULT_SCENE_RATE)]
    pub live_scene_rate: f64,
    /// Maximum rate of the messages of one topic forwarded to the viewers [Hz of wall time] (0: every one).
    #[arg(long, default_value_t = DEFAULT_SCENE_RATE)]
    pub live_rate: f64,
    /// Simulation-time interval between two recorded 3D scenes \[s\] (0: every plant state). The default 0.1 s
    /// (10 Hz of sim time) keeps the recorder's extra work at a few per cent of a lockstep run.
    #[arg(long, default_value_t = DEFAULT_RECORDED_VIZ_INTERVAL)]
    pub live_viz_interval: f64,
    /// Do not record the 3D scene (it is still served to the viewers).
    #[arg(long)]
    pub live_no_record_viz: bool,
    /// Write the bound WebSocket port to this file once the server listens.
    #[arg(long, value_name = "FILE")]
    pub live_port_file: Option<PathBuf>,
}

impl Default for LiveArgs {
    fn default() -> Self {
        Self {
            live: false,
            live_port: DEFAULT_PORT,
            live_scene_rate: DEFAULT_SCENE_RATE,
            live_rate: DEFAULT_SCENE_RATE,
            live_viz_interval: DEFAULT_RECORDED_VIZ_INTERVAL,
            live_no_record_viz: false,
            live_port_file: None,
        }
    }
}

/// The recorder's tap: a [`LiveView`] fed by the writer thread.
struct Tap {
    view: LiveView,
}

impl RecordTap for Tap {
    fn begin(&mut self, scenario: &Scenario) {
        // The scenario in force built a plant in sim-server already; if it does not build here the scene
        // keeps the geometry of our own arguments.
        match SceneGeometry::from_scenario(scenario) {
            Ok(geometry) => self.view.set_geometry(geometry),
            Err(e) => tracing::warn!(
                "the 3D scene keeps the recorder's own geometry: the run's scenario gives no plant here: {e}"
            ),
        }
    }

    fn message(&mut self, key: &str, payload: &[u8], extra: &mut Vec<(String, Vec<u8>)>) {
        if let Some(scene) = self.view.on_message(key, payload, Instant::now()) {
            extra.extend(scene);
        }
    }

    fn finish(&mut self, extra: &mut Vec<(String, Vec<u8>, u64)>) {
        extra.extend(self.view.finish());
    }
}

/// The recorder with the live view when `live.live` is set (else the plain recorder): binds the WebSocket
/// server first (so it listens before the recorder announces itself and a lockstep run starts), records the
/// run, then stops the server. Returns the recording's summary; the live counters are logged.
pub async fn record_with_live(args: RecordArgs, live: LiveArgs) -> Result<RecordSummary> {
    if !live.live {
        return hmc_recordings::record_run(args).await;
    }
    if !(live.live_viz_interval >= 0.0 && live.live_viz_interval.is_finite()) {
        return Err(anyhow!("--live-viz-interval must be a number of seconds >= 0, not {}", live.live_viz_interval));
    }
    let own = args.common.scenario()?;
    let topics = args.common.topics(&own);
    let ctx = Context::new();
    let server = view::start_server(&ctx, live.live_port, "hmc-cosim recorder (live view)").await?;
    let port = server.port;
    if let Some(f) = &live.live_port_file {
        std::fs::write(f, format!("{port}\n")).with_context(|| format!("cannot write port file {}", f.display()))?;
    }
    tracing::info!(
        prefix = topics.prefix(),
        "Foxglove live view on ws://127.0.0.1:{port} (Foxglove: Open connection → Foxglove WebSocket)"
    );
    let counters = Arc::new(BridgeCounters::default());
    let options = LiveViewOptions {
        viz_interval: (!live.live_no_record_viz).then_some(live.live_viz_interval),
        scene_rate: live.live_scene_rate,
        forward_rate: live.live_rate,
        // Scenes for the file are built after the run (the run does not wait for them).
        defer_recorded: crate::view::DEFAULT_DEFER_RECORDED,
    };
    // Geometry from our own arguments until the recorder knows the scenario in force (RecordTap::begin).
    let view = LiveView::new(
        ctx,
        server.handle.clone(),
        &topics,
        SceneGeometry::from_scenario(&own).context("the 3D scene needs the plant of the scenario")?,
        options,
        counters.clone(),
    )?;
    let result = hmc_recordings::record_run_with(args, Some(Box::new(Tap { view }))).await;
    let s = counters.summary();
    tracing::info!(logged = s.logged, scenes = s.scenes, rejected = s.rejected, "live view stopped");
    // The tap (and its clone of the handle) went with the writer thread.
    server.stop().await;
    result
}

/// `hmc recorder [--live ...]`: record (tracing must be set up), then print the summary like `hmc recorder`.
pub async fn recorder(args: RecordArgs, live: LiveArgs) -> Result<()> {
    record_with_live(args, live).await?.print();
    Ok(())
}
