//! Helpers of the fault-injection and security suites (`tests/faults_*.rs`, `tests/security_*.rs`).
//!
//! - [`scratch_dir`], [`free_udp_port`]: per-test files and a loopback UDP port (TCP: `common::free_port`).
//! - [`report`]: print a test's fault/bad-input tallies and keep them in
//!   `$CARGO_TARGET_TMPDIR/reliability/<test>.json`, from which `docs/RELIABILITY.md` is filled
//!   (`cat target/tmp/reliability/*.json`).

use std::path::PathBuf;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};

/// A fresh, empty directory under the cargo target's scratch space, named after `what`.
pub fn scratch_dir(what: &str) -> Result<PathBuf> {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.subsec_nanos()).unwrap_or(0);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{what}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    Ok(dir)
}

pub use hmc_test_kit::free_udp_port;

/// Print the tallies of one test (`name: value` lines) and keep them as JSON for docs/RELIABILITY.md.
pub fn report(test: &str, tallies: &[(&str, u64)], wall: Duration) {
    let mut map = serde_json::Map::new();
    for (k, v) in tallies {
        map.insert((*k).to_string(), serde_json::json!(v));
    }
    map.insert("wall_time_s".into(), serde_json::json!((wall.as_secs_f64() * 10.0).round() / 10.0));
    let doc = serde_json::json!({ "test": test, "tallies": map });
    println!("RELIABILITY {}", doc);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reliability");
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join(format!("{test}.json")), format!("{doc}\n"));
    }
}

// ------------------------------------------------------------------------------------------------
// Watching a run from the test
// ------------------------------------------------------------------------------------------------

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use hmc_messages::{NodeStatus, PlantState, Status, Topics};

/// One plant state seen by the test.
#[derive(Debug, Clone, Copy)]
pub struct Seen {
    /// Arrival at the test.
    pub at: Instant,
    /// Exchange index.
    pub step: u64,
    /// Publisher sequence number.
    pub seq: u64,
    /// Watchdog safe state flag.
    pub safe: bool,
}

/// Everything a test watches: plant states (validated: an invalid or non-finite one is counted in
/// `invalid`), the latest sim/status, the latest status of every node.
pub struct Watch {
    /// Valid plant states of the server, in arrival order (states of other publishers are skipped: they
    /// are told apart by `configuration == "fuzz"`).
    pub states: Arc<Mutex<Vec<Seen>>>,
    /// Plant states that did not decode or validate (non-finite numbers included).
    pub invalid: Arc<AtomicU64>,
    /// Latest server status.
    pub status: Arc<Mutex<Option<Status>>>,
    /// Latest status per node.
    pub nodes: Arc<Mutex<std::collections::BTreeMap<String, NodeStatus>>>,
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Watch {
    /// Subscribe to the run's plant state, status and node statuses.
    pub async fn new(session: &zenoh::Session, topics: &Topics) -> Self {
        let states: Arc<Mutex<Vec<Seen>>> = Arc::default();
        let invalid: Arc<AtomicU64> = Arc::default();
        let status: Arc<Mutex<Option<Status>>> = Arc::default();
        let nodes: Arc<Mutex<std::collections::BTreeMap<String, NodeStatus>>> = Arc::default();
        let mut subs = Vec::new();
        {
            let (states, invalid) = (states.clone(), invalid.clone());
            subs.push(
                session
                    .declare_subscriber(topics.plant_state())
                    .callback(move |s| {
                        let at = Instant::now();
                        match hmc_messages::decode::<PlantState>(&s.payload().to_bytes()) {
                            Ok(p) if p.configuration == "fuzz" => {}
                            Ok(p) => {
                                if let Ok(mut g) = states.lock() {
                                    g.push(Seen { at, step: p.step, seq: p.seq, safe: p.flags.safe_state });
                                }
                            }
                            // Garbage the fuzzing test itself publishes is large or not JSON objects
                            // with a configuration; the server's states always decode.
                            Err(_) => {
                                invalid.fetch_add(1, Ordering::Relaxed);
                            }
                        }
                    })
                    .await
                    .expect("subscribe plant/state"),
            );
        }
        {
            let status = status.clone();
            subs.push(
                session
                    .declare_subscriber(topics.status())
                    .callback(move |s| {
                        if let Ok(st) = hmc_messages::decode::<Status>(&s.payload().to_bytes()) {
                            if let Ok(mut g) = status.lock() {
                                *g = Some(st);
                            }
                        }
                    })
                    .await
                    .expect("subscribe sim/status"),
            );
        }
        {
            let nodes = nodes.clone();
            subs.push(
                session
                    .declare_subscriber(format!("{}/node/*/status", topics.prefix()))
                    .callback(move |s| {
                        if let Ok(st) = hmc_messages::decode::<NodeStatus>(&s.payload().to_bytes()) {
                            if let Ok(mut g) = nodes.lock() {
                                g.insert(st.node.clone(), st);
                            }
                        }
                    })
                    .await
                    .expect("subscribe node status"),
            );
        }
        Self { states, invalid, status, nodes, _subs: subs }
    }

    /// Number of server plant states seen.
    pub fn count(&self) -> usize {
        self.states.lock().map(|g| g.len()).unwrap_or(0)
    }
    /// Last server plant state seen.
    pub fn last(&self) -> Option<Seen> {
        self.states.lock().ok().and_then(|g| g.last().copied())
    }
    /// First state after `t` with the safe flag equal to `safe`.
    pub fn first_after(&self, t: Instant, safe: bool) -> Option<Seen> {
        self.states.lock().ok().and_then(|g| g.iter().find(|s| s.at > t && s.safe == safe).copied())
    }
    /// Latest server status.
    pub fn status(&self) -> Option<Status> {
        self.status.lock().ok().and_then(|g| g.clone())
    }
    /// Latest status of node `name`.
    pub fn node(&self, name: &str) -> Option<NodeStatus> {
        self.nodes.lock().ok().and_then(|g| g.get(name).cloned())
    }
    /// Input counters of `topic` in the latest server status.
    pub fn input(&self, topic: &str) -> Option<hmc_messages::InputCounters> {
        self.status().and_then(|s| s.inputs.into_iter().find(|i| i.topic == topic))
    }
}

/// Poll `f` every 10 ms until true or `timeout`; false on timeout (for the caller to assert with context).
pub fn poll(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    loop {
        if f() {
            return true;
        }
        if Instant::now() >= end {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The server's plant states in a recording (`configuration != "fuzz"`), as (seq, step), in file order,
/// plus whether the file was closed properly.
pub fn recorded_states(path: &std::path::Path, topics: &Topics) -> Result<(Vec<(u64, u64)>, bool)> {
    let rec = hmc_recordings::Recording::open(path)?;
    let key = topics.plant_state();
    let ids: Vec<u16> = rec.channels.values().filter(|c| c.topic == key).map(|c| c.id).collect();
    let mut out = Vec::new();
    for m in rec.messages() {
        if !ids.contains(&m.channel) {
            continue;
        }
        if let Ok(p) = hmc_messages::decode::<PlantState>(&m.data) {
            if p.configuration != "fuzz" {
                out.push((p.seq, p.step));
            }
        }
    }
    Ok((out, rec.complete))
}

/// Messages lost in a sequence of publisher sequence numbers that should be contiguous from its first:
/// the count of numbers missing between the first and the last.
pub fn seq_lost(seqs: &[(u64, u64)]) -> u64 {
    let mut s: Vec<u64> = seqs.iter().map(|x| x.0).collect();
    s.sort_unstable();
    s.dedup();
    match (s.first(), s.last()) {
        (Some(a), Some(b)) => (b - a + 1) - s.len() as u64,
        _ => 0,
    }
}

// ------------------------------------------------------------------------------------------------
// A whole run of real processes
// ------------------------------------------------------------------------------------------------

use crate::common::{Net, Proc};

/// Scenario overrides given to every node of a run.
pub fn sets(pacing: &str, duration: f64, extra: &[&str]) -> Vec<String> {
    let mut v = vec![
        "--set".to_string(),
        format!("run.pacing=\"{pacing}\""),
        "--set".to_string(),
        format!("run.duration={duration}"),
    ];
    for e in extra {
        v.push("--set".into());
        v.push((*e).to_string());
    }
    v
}

pub fn spawn(net: &Net, name: &str, sub: &str, sets: &[String], more: &[String]) -> Proc {
    let mut args: Vec<String> = vec![sub.to_string()];
    args.extend(sets.iter().cloned());
    args.extend(more.iter().cloned());
    args.extend(net.args());
    Proc::spawn(name, &args)
}

/// A whole run: sim-server (requiring the recorder), wind-node, controller-node, recorder into `mcap`.
pub struct Run {
    pub net: Net,
    pub sets: Vec<String>,
    pub server: Proc,
    pub wind: Proc,
    pub controller: Proc,
    pub recorder: Proc,
    pub mcap: PathBuf,
    pub dir: PathBuf,
}

impl Run {
    pub fn start(tag: &str, sets: Vec<String>) -> Self {
        let net = Net::new(tag);
        let dir = scratch_dir(tag).expect("scratch dir");
        let mcap = dir.join("run.mcap");
        let server = spawn(&net, "sim-server", "sim-server", &sets, &["--require".into(), "recorder".into()]);
        let recorder = spawn(&net, "recorder", "recorder", &sets, &["-o".into(), mcap.display().to_string()]);
        let wind = spawn(&net, "wind-node", "wind-node", &sets, &[]);
        let controller = spawn(&net, "controller-node", "controller-node", &sets, &[]);
        Self { net, sets, server, wind, controller, recorder, mcap, dir }
    }
    pub fn respawn(&self, name: &str) -> Proc {
        match name {
            "recorder" => spawn(
                &self.net,
                "recorder-2",
                "recorder",
                &self.sets,
                &["-o".into(), self.dir.join("run-2.mcap").display().to_string()],
            ),
            n => spawn(&self.net, &format!("{n}-2"), n, &self.sets, &[]),
        }
    }
    /// A session on the run and a watch of its states, once the controller has the blade (over 100 states
    /// seen, the last one out of the safe state; up to 40 s, else the test fails with the nodes' logs).
    pub async fn under_control(&self) -> (zenoh::Session, Watch) {
        let session = self.net.session().await;
        let w = Watch::new(&session, &self.net.topics()).await;
        assert!(
            poll(Duration::from_secs(40), || w.count() > 100 && w.last().is_some_and(|s| !s.safe)),
            "normal control\n{}",
            self.logs()
        );
        (session, w)
    }

    pub fn logs(&self) -> String {
        format!(
            "--- sim-server\n{}\n--- wind-node\n{}\n--- controller-node\n{}\n--- recorder\n{}",
            tail(&self.server.log()),
            tail(&self.wind.log()),
            tail(&self.controller.log()),
            tail(&self.recorder.log())
        )
    }
}

pub fn tail(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(25)..].join("\n")
}

pub fn stop(p: &Proc) {
    p.signal(libc::SIGSTOP);
}
pub fn cont(p: &Proc) {
    p.signal(libc::SIGCONT);
}

/// Wait until the server has stepped `n` more states than now (bounded).
pub fn advances(w: &Watch, n: usize, timeout: Duration) -> bool {
    let c0 = w.count();
    poll(timeout, || w.count() >= c0 + n)
}
