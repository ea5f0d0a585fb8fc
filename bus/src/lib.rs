//! # hmc-bus — what every hmc-cosim node shares on Zenoh
//!
//! - [`CommonArgs`]: the command-line arguments every node flattens in (Zenoh endpoint/config, run prefix,
//!   scenario and `--set` overrides, log level), like the shared arguments of Zenoh's own examples.
//! - [`open_session`]: a Zenoh session that stays on this machine unless a config file says otherwise:
//!   multicast scouting **off**, explicit `tcp/127.0.0.1:PORT` endpoints.
//! - [`InputStats`]: per-topic counters of received / accepted / rejected input, with one log line per kind
//!   of rejection (rate-limited), reported in status messages.
//! - [`NodeHandle`]: liveliness token, heartbeat and a status publisher for a node.
//! - [`shutdown_signal`]: Ctrl-C or SIGTERM.
//! - [`realtime`]: SCHED_FIFO for a node's threads, the sleep-then-spin wait and the busy-poll option.
//!
//! ## Topology
//! sim-server opens its session as a Zenoh **router** listening on the endpoint (default
//! `tcp/127.0.0.1:7447`); every other node is a **client** connecting to it. (Measured with zenoh 1.10: a
//! peer acting as hub does not forward between two peers connected only to it; a router hub does.) For
//! several hosts, give every node `--zenoh-config FILE.json5` (see `configs/`).

pub mod realtime;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use hmc_messages::scenario::Scenario;
use hmc_messages::{InputCounters, Rejection, Topics};

/// Default hub endpoint.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// Role of a node's Zenoh session when no config file is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Router: listens on the endpoint and forwards between its clients (sim-server's default).
    Router,
    /// Peer: listens on `tcp/127.0.0.1:0` and connects to the endpoint.
    Peer,
    /// Client: connects to the endpoint (every other node's default).
    Client,
}

/// Zenoh and run-prefix arguments shared by every node.
#[derive(Debug, Clone, clap::Args)]
pub struct ZenohArgs {
    /// Zenoh endpoint of the hub: the router listens on it, the others connect to it.
    #[arg(long, env = "HMC_ENDPOINT", default_value = DEFAULT_ENDPOINT)]
    pub endpoint: String,
    /// Session mode (default: router for sim-server, client for the others).
    #[arg(long, value_enum)]
    pub mode: Option<Mode>,
    /// Zenoh JSON5 config file (multi-host, TLS, access control). Multicast scouting is forced off.
    #[arg(long, value_name = "FILE.json5")]
    pub zenoh_config: Option<PathBuf>,
    /// Run name: topics live under `hmc/<run>/`.
    #[arg(long, env = "HMC_RUN")]
    pub run: Option<String>,
    /// Full topic prefix instead of `hmc/<run>` (e.g. `lab/rig2`).
    #[arg(long)]
    pub prefix: Option<String>,
}

/// `--scenario` / `--set`, declared once (in `hmc-messages`, feature `cli`, so Zenoh-free commands use it too).
pub use hmc_messages::scenario::ScenarioArgs;

/// Arguments every node flattens in.
#[derive(Debug, Clone, clap::Args)]
pub struct CommonArgs {
    /// Zenoh and topic arguments.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// `--scenario` and `--set` (the one declaration, shared with the Zenoh-free commands).
    #[command(flatten)]
    pub scenario_args: ScenarioArgs,
    /// Log filter (tracing EnvFilter syntax), e.g. `info` or `hmc=debug`.
    #[arg(long, env = "HMC_LOG", default_value = "info")]
    pub log: String,
}

impl CommonArgs {
    /// Load the scenario (file or embedded default) with the overrides applied.
    pub fn scenario(&self) -> Result<Scenario> {
        self.scenario_args.load().map_err(|e| anyhow!("{e}"))
    }

    /// The same arguments as a node's command line: what the launcher passes to every node it starts.
    pub fn to_argv(&self) -> Vec<String> {
        let mut argv = self.zenoh.to_argv();
        argv.extend(self.scenario_args.to_argv());
        argv.extend(["--log".to_string(), self.log.clone()]);
        argv
    }
    /// Topic keys of the run: `--prefix`, else `hmc/<--run>`, else `hmc/<scenario run.name>`.
    pub fn topics(&self, scenario: &Scenario) -> Topics {
        self.zenoh.topics(&scenario.run.name)
    }
}

impl ZenohArgs {
    /// The same arguments as a node's command line (`--endpoint` is left out when a config file is given:
    /// the file names the endpoints).
    pub fn to_argv(&self) -> Vec<String> {
        let mut argv = Vec::new();
        match &self.zenoh_config {
            Some(cfg) => argv.extend(["--zenoh-config".to_string(), cfg.display().to_string()]),
            None => argv.extend(["--endpoint".to_string(), self.endpoint.clone()]),
        }
        if let Some(m) = self.mode {
            argv.extend([
                "--mode".to_string(),
                clap::ValueEnum::to_possible_value(&m).map(|v| v.get_name().to_string()).unwrap_or_default(),
            ]);
        }
        for (flag, v) in [("--run", &self.run), ("--prefix", &self.prefix)] {
            if let Some(v) = v {
                argv.extend([flag.to_string(), v.clone()]);
            }
        }
        argv
    }

    /// Topic keys: `--prefix`, else `hmc/<--run>`, else `hmc/<default_run>`.
    pub fn topics(&self, default_run: &str) -> Topics {
        match (&self.prefix, &self.run) {
            (Some(p), _) => Topics::with_prefix(p),
            (None, Some(r)) => Topics::for_run(r),
            (None, None) => Topics::for_run(default_run),
        }
    }
}

/// Set up `tracing` with the given filter, logging to stderr.
pub fn init_tracing(filter: &str) {
    let filter =
        tracing_subscriber::EnvFilter::try_new(filter).unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ =
        tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_target(false).try_init();
}

/// True when `endpoint` stays on this machine (loopback TCP/TLS or a unix socket).
pub fn is_local_endpoint(endpoint: &str) -> bool {
    let ep = endpoint.split('#').next().unwrap_or(endpoint);
    if ep.starts_with("unixsock-stream/") {
        return true;
    }
    let Some((_, addr)) = ep.split_once('/') else { return false };
    addr.starts_with("127.") || addr.starts_with("[::1]") || addr.starts_with("localhost:")
}

/// Build the Zenoh config of a node. `default_mode` applies when `--mode` is not given.
pub fn zenoh_config(args: &ZenohArgs, default_mode: Mode) -> Result<zenoh::Config> {
    let mut config = match &args.zenoh_config {
        Some(path) => {
            zenoh::Config::from_file(path).map_err(|e| anyhow!("cannot load Zenoh config {}: {e}", path.display()))?
        }
        None => {
            if !is_local_endpoint(&args.endpoint) {
                return Err(anyhow!(
                    "endpoint {} is not on this machine; use a tcp/127.0.0.1:PORT endpoint, or give a \
                     --zenoh-config file for a multi-host setup (see docs/security.md)",
                    args.endpoint
                ));
            }
            let mode = args.mode.unwrap_or(default_mode);
            let mut c = zenoh::Config::default();
            let ep = serde_json::to_string(&args.endpoint)?;
            let set = |c: &mut zenoh::Config, k: &str, v: &str| {
                c.insert_json5(k, v).map_err(|e| anyhow!("zenoh config {k} = {v}: {e}"))
            };
            match mode {
                Mode::Router => {
                    set(&mut c, "mode", "\"router\"")?;
                    set(&mut c, "listen/endpoints", &format!("[{ep}]"))?;
                }
                Mode::Peer => {
                    set(&mut c, "mode", "\"peer\"")?;
                    set(&mut c, "listen/endpoints", "[\"tcp/127.0.0.1:0\"]")?;
                    set(&mut c, "connect/endpoints", &format!("[{ep}]"))?;
                }
                Mode::Client => {
                    set(&mut c, "mode", "\"client\"")?;
                    set(&mut c, "connect/endpoints", &format!("[{ep}]"))?;
                    // Wait for the hub instead of failing when it is not up yet; retry quickly.
                    set(&mut c, "connect/timeout_ms", "{ router: -1, peer: -1, client: 30000 }")?;
                }
            }
            set(&mut c, "connect/retry", "{ period_init_ms: 50, period_max_ms: 500, period_increase_factor: 2 }")?;
            set(&mut c, "scouting/gossip/enabled", "false")?;
            // A node that dies is noticed by its closed socket; a hung one within the lease.
            set(&mut c, "transport/link/tx/lease", "3000")?;
            c
        }
    };
    // Never scout by multicast: it sends packets off this machine.
    config.insert_json5("scouting/multicast/enabled", "false").map_err(|e| anyhow!("zenoh config: {e}"))?;
    Ok(config)
}

/// Open a Zenoh session for a node.
pub async fn open_session(args: &ZenohArgs, default_mode: Mode) -> Result<zenoh::Session> {
    let config = zenoh_config(args, default_mode)?;
    zenoh::open(config)
        .await
        .map_err(|e| anyhow!("cannot open Zenoh session on {}: {e} (is sim-server running?)", args.endpoint))
}

/// Resolve when the process gets Ctrl-C or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

// ------------------------------------------------------------------------------------------------
// Input counters with rate-limited rejection logs
// ------------------------------------------------------------------------------------------------

/// How often a repeated kind of rejection is logged again (with its count since the last line).
pub const REJECTION_LOG_INTERVAL: Duration = Duration::from_secs(10);

#[derive(Debug, Default)]
struct TopicStats {
    counters: InputCounters,
    last_logged: BTreeMap<String, (Instant, u64)>,
}

/// Per-topic input counters of a node. Cheap to clone (shared).
#[derive(Debug, Clone, Default)]
pub struct InputStats {
    inner: Arc<Mutex<BTreeMap<String, TopicStats>>>,
}

impl InputStats {
    /// Empty counters.
    pub fn new() -> Self {
        Self::default()
    }

    fn with<R>(&self, topic: &str, f: impl FnOnce(&mut TopicStats) -> R) -> R {
        let mut map = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        let entry = map.entry(topic.to_string()).or_insert_with(|| TopicStats {
            counters: InputCounters { topic: topic.to_string(), ..Default::default() },
            ..Default::default()
        });
        f(entry)
    }

    /// Count a received message.
    pub fn received(&self, topic: &str) {
        self.with(topic, |t| t.counters.received += 1);
    }
    /// Count an accepted message.
    pub fn accepted(&self, topic: &str) {
        self.with(topic, |t| t.counters.accepted += 1);
    }
    /// Count a late message.
    pub fn late(&self, topic: &str) {
        self.with(topic, |t| t.counters.late += 1);
    }
    /// Count an exchange without a fresh message.
    pub fn missing(&self, topic: &str) {
        self.with(topic, |t| t.counters.missing += 1);
    }
    /// Count a stale message.
    pub fn stale(&self, topic: &str) {
        self.with(topic, |t| t.counters.stale += 1);
    }

    /// Count one received message that was used (`late`: it answered an older step than expected), in one
    /// update with `received`, so that every snapshot keeps `received = accepted + Σ rejected + stale`.
    pub fn received_accepted(&self, topic: &str, late: bool) {
        self.with(topic, |t| {
            t.counters.received += 1;
            t.counters.accepted += 1;
            if late {
                t.counters.late += 1;
            }
        });
    }
    /// Count one received message that was valid but not used (a past step, a repeated answer, or one that
    /// arrived while the run was not stepping), in one update with `received`.
    pub fn received_stale(&self, topic: &str) {
        self.with(topic, |t| {
            t.counters.received += 1;
            t.counters.stale += 1;
        });
    }
    /// Count one received message and its rejection in one update (see [`InputStats::rejected`]).
    pub fn received_rejected(&self, topic: &str, rejection: &Rejection) {
        self.reject(topic, rejection, true);
    }

    /// Count a rejection and log it: the first of each (topic, reason) at once, then at most once per
    /// [`REJECTION_LOG_INTERVAL`] with the number suppressed meanwhile.
    pub fn rejected(&self, topic: &str, rejection: &Rejection) {
        self.reject(topic, rejection, false);
    }

    fn reject(&self, topic: &str, rejection: &Rejection, received: bool) {
        let tag = rejection.reason.as_str().to_string();
        let log = self.with(topic, |t| {
            if received {
                t.counters.received += 1;
            }
            *t.counters.rejected.entry(tag.clone()).or_insert(0) += 1;
            let now = Instant::now();
            match t.last_logged.get_mut(&tag) {
                None => {
                    t.last_logged.insert(tag.clone(), (now, 0));
                    Some(0)
                }
                Some((at, suppressed)) if now.duration_since(*at) >= REJECTION_LOG_INTERVAL => {
                    let n = *suppressed;
                    *at = now;
                    *suppressed = 0;
                    Some(n)
                }
                Some((_, suppressed)) => {
                    *suppressed += 1;
                    None
                }
            }
        });
        if let Some(suppressed) = log {
            tracing::warn!(
                topic,
                reason = tag.as_str(),
                suppressed,
                "rejected input: {rejection}. Check the publisher against docs/schemas/ (further rejections of this kind are counted in status, logged every {}s)",
                REJECTION_LOG_INTERVAL.as_secs()
            );
        }
    }

    /// Total rejections over all topics and reasons.
    pub fn total_rejected(&self) -> u64 {
        let map = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        map.values().map(|t| t.counters.rejected.values().sum::<u64>()).sum()
    }

    /// Snapshot of all counters, sorted by topic.
    pub fn snapshot(&self) -> Vec<InputCounters> {
        let map = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        map.values().map(|t| t.counters.clone()).collect()
    }
}

/// Decode a payload received on `topic` for a node that classifies what it decoded itself (sim-server:
/// a valid command may still answer the wrong step): a rejected payload is counted at once (`received` and
/// `rejected`), a valid one not at all — the caller counts it with [`InputStats::received_accepted`] or
/// [`InputStats::received_stale`] (or rejects it with [`InputStats::received_rejected`]) once it knows.
pub fn decode_unclassified<T>(stats: &InputStats, topic: &str, bytes: &[u8]) -> Option<T>
where
    T: serde::de::DeserializeOwned + hmc_messages::Validate,
{
    match hmc_messages::decode::<T>(bytes) {
        Ok(m) => Some(m),
        Err(r) => {
            stats.received_rejected(topic, &r);
            None
        }
    }
}

/// A subscriber that queues its samples (Zenoh's default FIFO channel).
pub type QueuedSubscriber = zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// The next sample of an optional queued subscriber; without one it never resolves, so a `tokio::select!`
/// branch on it is simply off (a node that answers in the subscriber callback instead, or does not read
/// that topic).
pub async fn next_sample(sub: Option<&QueuedSubscriber>) -> zenoh::Result<zenoh::sample::Sample> {
    match sub {
        Some(s) => s.recv_async().await,
        None => std::future::pending().await,
    }
}

/// Decode a payload received on `topic`, counting it in `stats` (every valid payload counts as accepted).
pub fn decode_counted<T>(stats: &InputStats, topic: &str, bytes: &[u8]) -> Option<T>
where
    T: serde::de::DeserializeOwned + hmc_messages::Validate,
{
    stats.received(topic);
    match hmc_messages::decode::<T>(bytes) {
        Ok(m) => {
            stats.accepted(topic);
            Some(m)
        }
        Err(r) => {
            stats.rejected(topic, &r);
            None
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Node presence and status
// ------------------------------------------------------------------------------------------------

/// A running node's presence on the bus: liveliness token `alive/<name>`, heartbeat at 10 Hz and status at
/// 1 Hz (`node/<name>/status`). Dropping it (or [`NodeHandle::close`]) withdraws the token.
pub struct NodeHandle {
    name: String,
    topics: Topics,
    session: zenoh::Session,
    _token: zenoh::liveliness::LivelinessToken,
    /// Input counters reported in this node's status.
    pub stats: InputStats,
    counters: NodeCounters,
    state: Arc<Mutex<(String, Option<String>)>>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
}

/// What a node counts for its status (inputs, publications, faults), shared: a clone counts into the same
/// status. [`NodeHandle::counters`] hands one to code that runs outside the node's task, e.g. a Zenoh
/// subscriber callback that answers on the receiving thread (issue #16).
#[derive(Debug, Clone, Default)]
pub struct NodeCounters {
    /// Input counters (the node's [`NodeHandle::stats`]).
    pub stats: InputStats,
    published: Arc<Mutex<BTreeMap<String, u64>>>,
    faults: Arc<Mutex<BTreeMap<String, u64>>>,
}

impl NodeCounters {
    /// Count one message published on `topic` (relative key) for the status.
    pub fn count_published(&self, topic: &str) {
        if let Ok(mut p) = self.published.lock() {
            *p.entry(topic.to_string()).or_insert(0) += 1;
        }
    }

    /// Count one fault named `name` for the status (`NodeStatus.faults`); returns the count so far.
    pub fn count_fault(&self, name: &str) -> u64 {
        match self.faults.lock() {
            Ok(mut f) => {
                let n = f.entry(name.to_string()).or_insert(0);
                *n += 1;
                *n
            }
            Err(_) => 0,
        }
    }
}

impl NodeHandle {
    /// Declare the node on the bus and start its heartbeat and status tasks.
    pub async fn declare(session: &zenoh::Session, topics: &Topics, name: &str) -> Result<Self> {
        let token = session
            .liveliness()
            .declare_token(topics.alive(name))
            .await
            .map_err(|e| anyhow!("cannot declare liveliness token for {name}: {e}"))?;
        let stats = InputStats::new();
        let state = Arc::new(Mutex::new(("running".to_string(), None)));
        let mut tasks = Vec::new();
        {
            let session = session.clone();
            let key = topics.heartbeat(name);
            let node = name.to_string();
            tasks.push(tokio::spawn(async move {
                let start = Instant::now();
                let mut seq = 0u64;
                let mut tick = tokio::time::interval(Duration::from_millis(100));
                loop {
                    tick.tick().await;
                    let hb = hmc_messages::Heartbeat {
                        schema_version: hmc_messages::SCHEMA_VERSION,
                        seq,
                        node: node.clone(),
                        uptime: start.elapsed().as_secs_f64(),
                    };
                    seq += 1;
                    if session.put(&key, hmc_messages::encode(&hb)).await.is_err() {
                        break;
                    }
                }
            }));
        }
        let handle = Self {
            name: name.to_string(),
            topics: topics.clone(),
            session: session.clone(),
            _token: token,
            counters: NodeCounters { stats: stats.clone(), ..Default::default() },
            stats,
            state,
            tasks,
        };
        let status_task = {
            let session = session.clone();
            let key = topics.node_status(name);
            let snapshot = handle.status_source();
            tokio::spawn(async move {
                let mut seq = 0u64;
                let mut tick = tokio::time::interval(Duration::from_secs(1));
                loop {
                    tick.tick().await;
                    let st = snapshot(seq);
                    seq += 1;
                    if session.put(&key, hmc_messages::encode(&st)).await.is_err() {
                        break;
                    }
                }
            })
        };
        let mut handle = handle;
        handle.tasks.push(status_task);
        Ok(handle)
    }

    fn status_source(&self) -> impl Fn(u64) -> hmc_messages::NodeStatus + Send + 'static {
        let name = self.name.clone();
        let stats = self.stats.clone();
        let published = self.counters.published.clone();
        let faults = self.counters.faults.clone();
        let state = self.state.clone();
        move |seq| {
            let (st, err) = state.lock().map(|s| s.clone()).unwrap_or_default();
            hmc_messages::NodeStatus {
                schema_version: hmc_messages::SCHEMA_VERSION,
                seq,
                node: name.clone(),
                published: published.lock().map(|p| p.clone()).unwrap_or_default(),
                inputs: stats.snapshot(),
                state: st,
                error: err,
                faults: faults.lock().map(|f| f.clone()).unwrap_or_default(),
            }
        }
    }

    /// Count one message published on `topic` (relative key) for the status.
    pub fn count_published(&self, topic: &str) {
        self.counters.count_published(topic);
    }

    /// Count one fault named `name` for the status (`NodeStatus.faults`); returns the count so far.
    pub fn count_fault(&self, name: &str) -> u64 {
        self.counters.count_fault(name)
    }

    /// The node's counters, to count from another thread (a subscriber callback) into the same status.
    pub fn counters(&self) -> NodeCounters {
        self.counters.clone()
    }

    /// Set the free-form state and error reported in the status.
    pub fn set_state(&self, state: &str, error: Option<String>) {
        if let Ok(mut s) = self.state.lock() {
            *s = (state.to_string(), error);
        }
    }

    /// The node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Publish a final status (`seq` = [`FINAL_STATUS_SEQ`]), stop the tasks and withdraw the liveliness token.
    pub async fn close(self) {
        let st = (self.status_source())(FINAL_STATUS_SEQ);
        // Express (no batching) and blocking, then a short grace: the session is closed right after this,
        // and a client's `close` does not flush what is still queued (the recorder lost every client's
        // final status that way).
        let _ = self
            .session
            .put(self.topics.node_status(&self.name), hmc_messages::encode(&st))
            .express(true)
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .await;
        tokio::time::sleep(Duration::from_millis(FINAL_STATUS_GRACE_MS)).await;
        for t in &self.tasks {
            t.abort();
        }
    }
}

/// `NodeStatus.seq` of the status a node publishes as it closes (defined with the contract).
pub use hmc_messages::FINAL_STATUS_SEQ;

/// Time a closing node leaves its final status to leave the machine before the session closes \[ms\].
pub const FINAL_STATUS_GRACE_MS: u64 = 100;

/// Name of sim-server's liveliness token (`alive/sim-server`), whose departure confirms the end of a run.
pub const SIM_SERVER_NODE: &str = "sim-server";

/// A terminal `sim/status` is believed once sim-server's liveliness token is gone within this time (the
/// server leaves the bus about 0.3 s after its final status) \[ms\].
pub const RUN_END_CONFIRM_MS: u64 = 3000;

/// Why a terminal status contradicts itself: a "finished" before the run's duration.
pub fn contradiction(st: &hmc_messages::Status) -> Option<String> {
    let tolerance = 1e-6 * st.duration.abs().max(1.0);
    (st.state == hmc_messages::RunState::Finished && !(st.sim_time >= st.duration - tolerance))
        .then(|| format!("\"finished\" at t = {:.3} s (step {}) of a {:.3} s run", st.sim_time, st.step, st.duration))
}

/// How often [`scenario_from_server`] asks again while nobody answers \[ms\].
pub const SCENARIO_RETRY_MS: u64 = 100;

/// Ask sim-server for the scenario in force (`sim/control` `get_scenario`); `None` when nobody answers within
/// `timeout`. A query that no queryable matches ends at once (sim-server not up yet, as when the launcher
/// starts every node together), so it is asked again every [`SCENARIO_RETRY_MS`] until the timeout. A reply
/// whose scenario does not parse is warned about once, naming `who`, and `None` is returned (`who` then
/// uses its own arguments). Used by the recorder and the live bridge.
pub async fn scenario_from_server(
    session: &zenoh::Session,
    topics: &Topics,
    timeout: Duration,
    who: &str,
) -> Option<Scenario> {
    let request = hmc_messages::encode(&hmc_messages::ControlRequest::GetScenario);
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        let replies = session.get(topics.control()).payload(request.clone()).timeout(left).await.ok()?;
        while let Ok(Ok(reply)) = tokio::time::timeout_at(deadline, replies.recv_async()).await {
            let Ok(sample) = reply.result() else { continue };
            let Ok(r) = hmc_messages::decode::<hmc_messages::ControlReply>(&sample.payload().to_bytes()) else {
                continue;
            };
            if let Some(v) = r.scenario {
                match serde_json::from_value::<Scenario>(v) {
                    Ok(s) => return Some(s),
                    Err(e) => {
                        tracing::warn!("sim-server's scenario does not parse ({e}); using the {who}'s arguments");
                        return None;
                    }
                }
            }
        }
        let retry = tokio::time::Instant::now() + Duration::from_millis(SCENARIO_RETRY_MS);
        if retry >= deadline {
            return None;
        }
        tokio::time::sleep_until(retry).await;
    }
}

/// Wait until the run ends, or until `shutdown_signal`. Nodes use it to exit with the run.
///
/// The end of a run is a terminal state (finished, stopped, failed) on `sim/status` **confirmed** by the
/// departure of sim-server's liveliness token within [`RUN_END_CONFIRM_MS`] (the server leaves the bus right
/// after its final status), or the departure of that token by itself (sim-server gone without a final
/// status, and not back within [`RUN_END_CONFIRM_MS`]: a link that drops and reconnects, as the TLS link of
/// zenoh 1.10 does under load, must not end a node). A terminal status while sim-server stays on the bus is
/// logged as suspect and ignored: on a bus
/// without access control any client can publish `sim/status` (docs/security.md). When no sim-server token
/// was ever seen (a node on a hub without one), a terminal status is taken as it is.
pub async fn wait_for_run_end(session: &zenoh::Session, topics: &Topics) -> Result<()> {
    use zenoh::sample::SampleKind;
    let sub =
        session.declare_subscriber(topics.status()).await.map_err(|e| anyhow!("subscribe {}: {e}", topics.status()))?;
    let server_key = topics.alive(SIM_SERVER_NODE);
    let server = session
        .liveliness()
        .declare_subscriber(&server_key)
        .history(true)
        .await
        .map_err(|e| anyhow!("liveliness subscriber {server_key}: {e}"))?;
    let mut server_seen = false;
    let mut pending: Option<(hmc_messages::Status, tokio::time::Instant)> = None;
    // sim-server's token went away without a final status: the run ends unless it is back by then.
    let mut server_gone: Option<tokio::time::Instant> = None;
    let mut suspects = 0u64;
    loop {
        let deadline = pending.as_ref().map(|p| p.1);
        tokio::select! {
            _ = shutdown_signal() => return Ok(()),
            _ = async { if let Some(d) = server_gone { tokio::time::sleep_until(d).await } }, if server_gone.is_some() => {
                tracing::warn!(
                    "sim-server left the bus without a final status and is not back after {:.1} s: the run is over",
                    RUN_END_CONFIRM_MS as f64 / 1e3
                );
                return Ok(());
            }
            _ = async { if let Some(d) = deadline { tokio::time::sleep_until(d).await } }, if deadline.is_some() => {
                if let Some((st, _)) = pending.take() {
                    suspects += 1;
                    tracing::warn!(
                        suspects,
                        "suspect sim/status ignored: {:?} at step {} (run {}), but sim-server is still on the bus {:.1} s \
                         later; the run goes on (any client of a bus without access control can publish sim/status: \
                         docs/security.md)",
                        st.state, st.step, st.run_id, RUN_END_CONFIRM_MS as f64 / 1e3
                    );
                }
            }
            l = server.recv_async() => {
                let sample = l.map_err(|e| anyhow!("liveliness subscriber closed: {e}"))?;
                match sample.kind() {
                    SampleKind::Put => {
                        server_seen = true;
                        if server_gone.take().is_some() {
                            tracing::info!("sim-server is back on the bus (its link reconnected): the run goes on");
                        }
                    }
                    SampleKind::Delete => match &pending {
                        Some((st, _)) => {
                            tracing::debug!("run ended: {:?} at step {}, sim-server left", st.state, st.step);
                            return Ok(());
                        }
                        None => {
                            tracing::info!(
                                "sim-server's liveliness token left the bus without a final status; the run ends unless it is back within {:.1} s",
                                RUN_END_CONFIRM_MS as f64 / 1e3
                            );
                            server_gone.get_or_insert(tokio::time::Instant::now() + Duration::from_millis(RUN_END_CONFIRM_MS));
                        }
                    },
                }
            }
            s = sub.recv_async() => {
                let sample = s.map_err(|e| anyhow!("status subscriber closed: {e}"))?;
                if let Ok(st) = hmc_messages::decode::<hmc_messages::Status>(&sample.payload().to_bytes()) {
                    use hmc_messages::RunState::*;
                    if matches!(st.state, Finished | Stopped | Failed) {
                        if !server_seen {
                            return Ok(());
                        }
                        if server_gone.is_some() {
                            // The token left first (liveliness and pub/sub are separate channels, so the
                            // departure can overtake the final status): both are here, the run is over.
                            tracing::debug!("run ended: {:?} at step {}, sim-server already left", st.state, st.step);
                            return Ok(());
                        }
                        if let Some(why) = contradiction(&st) {
                            tracing::warn!("suspect sim/status: {why}; waiting for sim-server to confirm by leaving the bus");
                        }
                        if pending.is_none() {
                            pending = Some((st, tokio::time::Instant::now() + Duration::from_millis(RUN_END_CONFIRM_MS)));
                        }
                    }
                }
            }
        }
    }
}

/// Convert a Zenoh error (a boxed error) into `anyhow` with context.
/// Congestion control of a node's data topics (`plant/state`, `wind/loads`, `controller/command`): in lockstep
/// `Block`, so that a slow subscriber (the recorder) never loses a message — the run waits instead; in real
/// time `Drop`, so that no node ever blocks on a peer and the wall clock holds.
pub fn data_congestion(pacing: hmc_messages::Pacing) -> zenoh::qos::CongestionControl {
    match pacing {
        hmc_messages::Pacing::Lockstep => zenoh::qos::CongestionControl::Block,
        hmc_messages::Pacing::RealTime => zenoh::qos::CongestionControl::Drop,
    }
}

pub fn zerr<E: std::fmt::Display>(context: &str) -> impl FnOnce(E) -> anyhow::Error + '_ {
    move |e| anyhow!("{context}: {e}")
}

/// Read a file with a clear error naming it.
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_and_unix_sockets_are_local() {
        assert!(is_local_endpoint("tcp/127.0.0.1:7447"));
        assert!(is_local_endpoint("tls/127.0.0.1:7448"));
        assert!(is_local_endpoint("tcp/[::1]:7447"));
        assert!(is_local_endpoint("unixsock-stream//tmp/hmc.sock"));
        assert!(!is_local_endpoint("tcp/0.0.0.0:7447"));
        assert!(!is_local_endpoint("tcp/192.168.1.4:7447"));
        assert!(!is_local_endpoint("tcp/[::]:7447"));
    }

    #[test]
    fn generated_configs_disable_multicast_and_refuse_remote_endpoints() {
        let args =
            ZenohArgs { endpoint: DEFAULT_ENDPOINT.into(), mode: None, zenoh_config: None, run: None, prefix: None };
        for mode in [Mode::Router, Mode::Peer, Mode::Client] {
            let c = zenoh_config(&args, mode).expect("config");
            let text = format!("{c}");
            assert!(text.contains("127.0.0.1:7447"), "{text}");
            let v: serde_json::Value = serde_json::from_str(&text).expect("config prints as JSON");
            assert_eq!(v["scouting"]["multicast"]["enabled"], serde_json::json!(false));
        }
        let remote = ZenohArgs { endpoint: "tcp/10.0.0.1:7447".into(), ..args };
        assert!(zenoh_config(&remote, Mode::Client).is_err());
    }

    #[test]
    fn rejections_are_counted_per_topic_and_reason() {
        let s = InputStats::new();
        assert!(decode_counted::<hmc_messages::Command>(&s, "controller/command", b"nope").is_none());
        assert!(decode_counted::<hmc_messages::Command>(&s, "controller/command", b"{}").is_none());
        assert!(decode_counted::<hmc_messages::Command>(&s, "controller/command", b"nope").is_none());
        let snap = s.snapshot();
        assert_eq!(snap[0].received, 3);
        assert_eq!(snap[0].rejected.get("malformed"), Some(&2));
        assert_eq!(snap[0].rejected.get("wrong_schema"), Some(&1));
        assert_eq!(s.total_rejected(), 3);
    }
}
