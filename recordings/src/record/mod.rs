//! The recorder node: subscribes to `<prefix>/**` and writes everything to one MCAP file per run.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Result};
use hmc_bus::{CommonArgs, Mode, NodeHandle};
use hmc_messages::scenario::Scenario;
use hmc_messages::Topics;

use crate::sink::{format_gaps, Existing, GapReport, McapSink, RunInfo};

mod writer;

/// Default folder of the recordings (git-ignored).
pub const DEFAULT_DIR: &str = "runs";

/// Name of the recorder node (liveliness `alive/recorder`, status `node/recorder/status`).
pub const NODE_NAME: &str = "recorder";

/// `hmc recorder`: record every topic of a run into an MCAP file.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// Zenoh, run prefix and scenario arguments shared by every node.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Output file (default: `<dir>/<run id>.mcap`). An existing file is refused unless --overwrite.
    #[arg(long, short = 'o', value_name = "FILE.mcap")]
    pub output: Option<PathBuf>,
    /// Replace an existing output file (never one another recorder is writing: the file is locked).
    #[arg(long)]
    pub overwrite: bool,
    /// Folder of the recordings when no --output is given.
    #[arg(long, default_value = DEFAULT_DIR, value_name = "DIR")]
    pub dir: PathBuf,
    /// Finish and flush a chunk at least this often \[s\]: a killed recorder loses at most this much.
    #[arg(long, default_value_t = 0.5, value_name = "SECONDS")]
    pub flush_interval: f64,
    /// After sim/status reports a terminal state, keep recording this long for the nodes' final status \[s\].
    #[arg(long, default_value_t = 1.0, value_name = "SECONDS")]
    pub drain: f64,
    /// How long to wait for sim-server's `get_scenario` answer before using our own scenario arguments \[s\].
    #[arg(long, default_value_t = 2.0, value_name = "SECONDS")]
    pub scenario_timeout: f64,
    /// Receive queue length \[messages\]. Zenoh blocks (never drops) when it is full.
    #[arg(long, default_value_t = 65536)]
    pub queue: usize,
    /// Do not stop at the end of the run (only on Ctrl-C / SIGTERM).
    #[arg(long)]
    pub no_stop_at_end: bool,
}

/// Something that sees every message the recorder writes, in the recorder's writer thread, and may add
/// messages of its own to the recording (the live view: `hmc recorder --live` in `hmc-live-bridge` serves
/// the run to Foxglove from the recorder and records the 3D scene it builds).
///
/// The writer thread calls it inline, so an implementation must be cheap and must never block (a slow tap
/// would slow the recorder and, through the recorder's receive queue, the run).
pub trait RecordTap: Send {
    /// Called once before the first message, with the scenario the recording carries.
    fn begin(&mut self, _scenario: &Scenario) {}
    /// Called for every received message (full key, payload) after it is written. Messages pushed onto
    /// `extra` (full key, payload) are written to the recording right after it, with the same log time.
    fn message(&mut self, key: &str, payload: &[u8], extra: &mut Vec<(String, Vec<u8>)>);
    /// Called once after the last message, before the file is closed (also after the run, so work done here
    /// does not slow it). Messages pushed onto `extra` (full key, payload, log time \[ns\]) are written.
    fn finish(&mut self, _extra: &mut Vec<(String, Vec<u8>, u64)>) {}
}

/// What a recording session produced.
#[derive(Debug, Clone)]
pub struct RecordSummary {
    /// File written.
    pub path: PathBuf,
    /// Messages written.
    pub messages: u64,
    /// Payload bytes written (before compression).
    pub payload_bytes: u64,
    /// Size of the file \[bytes\].
    pub file_bytes: u64,
    /// Gap report per relative topic.
    pub gaps: GapReport,
    /// Wall time recorded \[s\].
    pub wall_time: f64,
}

impl RecordSummary {
    /// Print the one-line summary and the per-topic gaps, as `hmc recorder` does at the end.
    pub fn print(&self) {
        println!(
            "recorded {} messages ({:.1} MB of payload) in {:.1} s to {} ({:.1} MB); lost {}",
            self.messages,
            self.payload_bytes as f64 / 1e6,
            self.wall_time,
            self.path.display(),
            self.file_bytes as f64 / 1e6,
            self.lost()
        );
        print!("{}", format_gaps(&self.gaps));
    }

    /// Messages lost over all topics.
    pub fn lost(&self) -> u64 {
        self.gaps.values().map(|g| g.lost).sum()
    }
}

/// The run id of a prefix: the part after `hmc/`, with `/` replaced by `_` (a file name).
pub fn run_id(topics: &Topics) -> String {
    let p = topics.prefix();
    let id = p.strip_prefix(&format!("{}/", hmc_messages::topics::ROOT)).unwrap_or(p);
    id.replace('/', "_")
}

/// `hmc recorder`: record until Ctrl-C / SIGTERM, or until sim/status reports a terminal state (then after
/// `--drain`). Always closes the file properly (summary and footer) on these paths.
pub async fn record(args: RecordArgs) -> Result<()> {
    record_with(args, None).await
}

/// [`record`] with a [`RecordTap`] (tracing must already be set up): records, then prints the summary.
pub async fn record_with(args: RecordArgs, tap: Option<Box<dyn RecordTap>>) -> Result<()> {
    record_run_with(args, tap).await?.print();
    Ok(())
}

/// The recorder as a library call (what [`record`] runs), returning the summary.
pub async fn record_run(args: RecordArgs) -> Result<RecordSummary> {
    record_run_with(args, None).await
}

/// [`record_run`] with a [`RecordTap`] that sees every message in the writer thread.
pub async fn record_run_with(args: RecordArgs, tap: Option<Box<dyn RecordTap>>) -> Result<RecordSummary> {
    if !(args.flush_interval > 0.0 && args.flush_interval.is_finite()) {
        return Err(anyhow!("--flush-interval must be a positive number of seconds"));
    }
    let own_scenario = args.common.scenario()?;
    let topics = args.common.topics(&own_scenario);
    let session = hmc_bus::open_session(&args.common.zenoh, Mode::Client).await?;
    // Subscribe first: everything published from here on is queued while we ask for the scenario.
    let subscriber = session
        .declare_subscriber(topics.all())
        .with(zenoh::handlers::FifoChannel::new(args.queue.max(16)))
        .await
        .map_err(|e| anyhow!("cannot subscribe to {}: {e}", topics.all()))?;
    let node = NodeHandle::declare(&session, &topics, NODE_NAME).await?;
    let (scenario, source) = match hmc_bus::scenario_from_server(
        &session,
        &topics,
        Duration::from_secs_f64(args.scenario_timeout.max(0.0)),
        "recorder",
    )
    .await
    {
        Some(s) => (s, "sim-server"),
        None => {
            tracing::info!(
                "no scenario from sim-server within {} s; recording the recorder's own scenario arguments",
                args.scenario_timeout
            );
            (own_scenario, "args")
        }
    };
    let id = run_id(&topics);
    let path = args.output.clone().unwrap_or_else(|| args.dir.join(format!("{id}.mcap")));
    let existing = if args.overwrite { Existing::Replace } else { Existing::Refuse };
    if args.overwrite && path.exists() {
        tracing::warn!("replacing existing recording {} (--overwrite)", path.display());
    }
    let run = RunInfo {
        run_id: id,
        prefix: topics.prefix().to_string(),
        seed: scenario.run.seed,
        pacing: serde_json::to_value(scenario.run.pacing)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default(),
        scenario_toml: scenario.to_toml(),
        scenario_source: source.to_string(),
        extra: Default::default(),
    };
    let sink = McapSink::open(&path, &topics, &run, Duration::from_secs_f64(args.flush_interval), existing)?;
    tracing::info!(file = %path.display(), prefix = topics.prefix(), "recording");

    // sim-server's liveliness token: a terminal status is believed once the server leaves the bus (or when no
    // server token was ever seen), as the nodes do (hmc_bus::wait_for_run_end); a "finished" from another
    // client while sim-server goes on is logged as suspect and recording continues.
    let server_seen = Arc::new(AtomicBool::new(false));
    let server_gone = Arc::new(AtomicBool::new(false));
    let _server_token = {
        let (seen, gone) = (server_seen.clone(), server_gone.clone());
        session
            .liveliness()
            .declare_subscriber(topics.alive(hmc_bus::SIM_SERVER_NODE))
            .history(true)
            .callback(move |sample| match sample.kind() {
                zenoh::sample::SampleKind::Put => {
                    seen.store(true, Ordering::SeqCst);
                    // Back after a link drop and reconnect (the TLS link of zenoh 1.10 does it under load).
                    gone.store(false, Ordering::SeqCst);
                }
                zenoh::sample::SampleKind::Delete => gone.store(true, Ordering::SeqCst),
            })
            .await
            .map_err(|e| anyhow!("liveliness subscriber alive/{}: {e}", hmc_bus::SIM_SERVER_NODE))?
    };
    let stop = Arc::new(AtomicBool::new(false));
    let writer = writer::spawn(writer::Writer {
        subscriber,
        sink,
        tap,
        scenario,
        topics: topics.clone(),
        stats: node.stats.clone(),
        server: writer::ServerPresence { seen: server_seen, gone: server_gone },
        stop: stop.clone(),
        drain: Duration::from_secs_f64(args.drain.max(0.0)),
        stop_at_end: !args.no_stop_at_end,
        flush_interval: Duration::from_secs_f64(args.flush_interval),
    })?;

    // Wait for a signal or for the writer to stop by itself (end of run, error).
    let writer = Arc::new(std::sync::Mutex::new(Some(writer)));
    let finished = {
        let writer = writer.clone();
        async move {
            loop {
                let done = writer.lock().map(|w| w.as_ref().map(|h| h.is_finished()).unwrap_or(true)).unwrap_or(true);
                if done {
                    return;
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
    };
    tokio::select! {
        _ = hmc_bus::shutdown_signal() => tracing::info!("signal: closing the recording"),
        _ = finished => {},
    }
    stop.store(true, Ordering::Relaxed);
    let handle =
        writer.lock().map_err(|_| anyhow!("writer lock poisoned"))?.take().ok_or_else(|| anyhow!("writer gone"))?;
    let joined = tokio::task::spawn_blocking(move || handle.join()).await.map_err(|e| anyhow!("join writer: {e}"))?;
    let result = joined.map_err(|_| anyhow!("the MCAP writer thread panicked"))?;
    match result {
        Ok((summary, _ended)) => {
            for (topic, g) in &summary.gaps {
                for _ in 0..g.lost {
                    node.stats.missing(topic);
                }
                if g.lost > 0 {
                    tracing::warn!(topic, lost = g.lost, gaps = g.gaps, "sequence gaps");
                }
                // Neither is a loss: a documented re-send (state 0 until answered), a restarted publisher.
                if g.repeated > 0 || g.restarts > 0 {
                    tracing::info!(
                        topic,
                        repeated = g.repeated,
                        restarts = g.restarts,
                        "repeated messages / publisher restarts"
                    );
                }
            }
            node.set_state("finished", None);
            node.close().await;
            let _ = session.close().await;
            Ok(summary)
        }
        Err(e) => {
            node.set_state("failed", Some(e.to_string()));
            node.close().await;
            let _ = session.close().await;
            Err(e)
        }
    }
}
