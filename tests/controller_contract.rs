//! What a new user of `hmc run --external-controller` hit (issue 17), end to end: the test is the external
//! controller (a Zenoh client answering plant states with neutral commands), the wind node is `hmc
//! null-node`, so the runs are short and light. The tests run one at a time ([`serial`]): several of them
//! measure wall time.
//!
//! - real time waits for a late external controller (with `hmc run --require NAME`, and without);
//! - `hmc run` prints `HMC_ENDPOINT=`, `HMC_RUN=`, `HMC_PREFIX=` on stdout;
//! - the input counters partition what was received (`received = accepted + Σ rejected + stale`);
//! - `exchanges_per_s` counts the stepping time only, not the wait for a late first command; the re-sent
//!   state 0 and a restarted controller are not "sequence gaps";
//! - `sim/status` says `idle` (not `running`) while state 0 waits for its answer, and names the `--run`;
//! - a controller whose every answer was refused is told what became of them, not "did not answer";
//! - a run that failed at step 0 prints no KPI table of zeros.

// `serial()` holds a std mutex for a whole test on purpose: the tests of this file share ports and the venv.
#![allow(clippy::await_holding_lock)]
use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use common::{control, hmc, wait_until, Net};
use hmc_messages::{Command, InputCounters, PlantState, RunState, Status, Topics, SCHEMA_VERSION};

/// One test at a time: the lockstep runs take a core each, the real-time ones measure the wall clock.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

fn scratch(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("contract-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// A valid neutral command answering `step`.
fn command(step: u64, seq: u64) -> Vec<u8> {
    hmc_messages::encode(&Command {
        schema_version: SCHEMA_VERSION,
        seq,
        step,
        controller_id: "contract-test".into(),
        ..Default::default()
    })
}

/// sim-server with `sets` (and `--summary-json summary` when given) and the null wind node, on `net`: the
/// test itself is the controller. Returns (sim-server, wind node).
fn server_without_controller(net: &Net, summary: Option<&Path>, sets: &[&str]) -> (common::Proc, common::Proc) {
    let summary = summary.map(|p| p.display().to_string());
    let mut args = vec!["sim-server"];
    if let Some(p) = &summary {
        args.extend(["--summary-json", p.as_str()]);
    }
    args.extend(sets);
    let server = net.spawn("sim-server", &args);
    let mut wind_args = vec!["null-node", "--role", "wind"];
    wind_args.extend(sets);
    (server, net.spawn("wind", &wind_args))
}

/// `hmc run …` with stdout and stderr in separate files (killed on drop).
struct Launcher {
    child: Child,
    out: PathBuf,
    err: PathBuf,
}

impl Launcher {
    fn start(tag: &str, args: &[&str]) -> Self {
        let dir = scratch(tag);
        let (out, err) = (dir.join("stdout.txt"), dir.join("stderr.txt"));
        let child = Process::new(hmc())
            .arg("run")
            .args(args)
            .env("NO_COLOR", "1")
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&out).expect("stdout file"))
            .stderr(std::fs::File::create(&err).expect("stderr file"))
            .spawn()
            .expect("start hmc run");
        Self { child, out, err }
    }
    /// `hmc run --external-controller --wind null --no-progress -o mcap --set SET…`: the test is the controller,
    /// the wind node answers with zero loads, and the run is recorded.
    fn external_recorded(tag: &str, mcap: &Path, sets: &[&str]) -> Self {
        let mcap = mcap.display().to_string();
        let mut args = vec!["--external-controller", "--wind", "null", "--no-progress", "-o", mcap.as_str()];
        for set in sets {
            args.extend(["--set", set]);
        }
        Self::start(tag, &args)
    }
    fn stdout(&self) -> String {
        std::fs::read_to_string(&self.out).unwrap_or_default()
    }
    fn stderr(&self) -> String {
        std::fs::read_to_string(&self.err).unwrap_or_default()
    }
    fn logs(&self) -> String {
        format!("--- stdout\n{}\n--- stderr\n{}", self.stdout(), self.stderr())
    }
    /// The `NAME=value` lines `hmc run` prints on stdout at start (waits for them).
    fn vars(&self) -> BTreeMap<String, String> {
        wait_until(Duration::from_secs(30), "HMC_ lines on stdout", || self.stdout().contains("HMC_PREFIX="));
        self.stdout()
            .lines()
            .filter(|l| l.starts_with("HMC_"))
            .filter_map(|l| l.split_once('=').map(|(k, v)| (k.to_string(), v.to_string())))
            .collect()
    }
    fn wait(&mut self, timeout: Duration) -> std::process::ExitStatus {
        let end = Instant::now() + timeout;
        loop {
            if let Ok(Some(s)) = self.child.try_wait() {
                return s;
            }
            assert!(Instant::now() < end, "hmc run did not exit within {timeout:?}\n{}", self.logs());
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Launcher {
    fn drop(&mut self) {
        // SIGTERM lets the launcher stop its children.
        hmc_test_kit::process::terminate(&mut self.child, Duration::from_secs(2));
    }
}

/// A Zenoh client of `endpoint` (loopback, multicast scouting off).
async fn client(endpoint: &str) -> zenoh::Session {
    let args =
        hmc_bus::ZenohArgs { endpoint: endpoint.into(), mode: None, zenoh_config: None, run: None, prefix: None };
    hmc_bus::open_session(&args, hmc_bus::Mode::Client).await.expect("zenoh client")
}

/// Every `sim/status` seen, in order (keep the subscriber alive).
async fn keep_statuses(
    session: &zenoh::Session,
    topics: &Topics,
) -> (Arc<Mutex<Vec<Status>>>, zenoh::pubsub::Subscriber<()>) {
    let seen: Arc<Mutex<Vec<Status>>> = Arc::default();
    let sink = seen.clone();
    let sub = session
        .declare_subscriber(topics.status())
        .callback(move |s| {
            if let Ok(st) = hmc_messages::decode::<Status>(&s.payload().to_bytes()) {
                sink.lock().unwrap().push(st);
            }
        })
        .await
        .expect("status subscriber");
    (seen, sub)
}

/// `k=v k=v …` of the recorder's gap report, as numbers.
fn gap_fields(text: &str) -> BTreeMap<String, u64> {
    text.split_whitespace()
        .filter_map(|kv| kv.split_once('='))
        .filter_map(|(k, v)| Some((k.to_string(), v.parse().ok()?)))
        .collect()
}

fn last_status(seen: &Arc<Mutex<Vec<Status>>>) -> Option<Status> {
    seen.lock().unwrap().last().cloned()
}

fn ended(seen: &Arc<Mutex<Vec<Status>>>) -> Option<Status> {
    last_status(seen).filter(|s| matches!(s.state, RunState::Finished | RunState::Stopped | RunState::Failed))
}

fn counters<'a>(st: &'a Status, topic: &str) -> &'a InputCounters {
    st.inputs.iter().find(|c| c.topic == topic).unwrap_or_else(|| panic!("no counters for {topic}: {:?}", st.inputs))
}

fn assert_partition(c: &InputCounters) {
    let rejected: u64 = c.rejected.values().sum();
    assert_eq!(c.received, c.accepted + rejected + c.stale, "received = accepted + Σ rejected + stale: {c:?}");
}

/// Answer every plant state until the run ends, as the contract says: subscriber and publisher first, then
/// the liveliness token `alive/<token>` if given. `first_answer_after`: do not answer before (a late first
/// command); `restart_seq_at`: start `seq` again from 0 at that step (a restarted controller). Commands go
/// out with `pacing`'s congestion control, as the nodes publish (`hmc_bus::data_congestion`: lockstep blocks,
/// so that no command is dropped on its way to the recorder under load; real time drops). Returns
/// ((step, safe state) of every state seen, in order; when the first answer went out).
async fn answer_until_end(
    session: &zenoh::Session,
    topics: &Topics,
    statuses: &Arc<Mutex<Vec<Status>>>,
    token: Option<&str>,
    first_answer_after: Instant,
    restart_seq_at: Option<u64>,
    pacing: hmc_messages::Pacing,
) -> (Vec<(u64, bool)>, Option<Instant>) {
    let sub = session.declare_subscriber(topics.plant_state()).await.expect("subscribe states");
    let publisher = session
        .declare_publisher(topics.command())
        .express(true)
        .congestion_control(hmc_bus::data_congestion(pacing))
        .await
        .expect("publisher");
    let _token = match token {
        Some(name) => Some(session.liveliness().declare_token(topics.alive(name)).await.expect("token")),
        None => None,
    };
    let mut seen = Vec::new();
    let mut first = None;
    let mut seq = 0u64;
    let deadline = Instant::now() + Duration::from_secs(90);
    while ended(statuses).is_none() {
        assert!(Instant::now() < deadline, "run did not end");
        let Ok(Ok(sample)) = tokio::time::timeout(Duration::from_millis(100), sub.recv_async()).await else { continue };
        let Ok(st) = hmc_messages::decode::<PlantState>(&sample.payload().to_bytes()) else { continue };
        seen.push((st.step, st.flags.safe_state));
        if Instant::now() < first_answer_after {
            continue;
        }
        if restart_seq_at == Some(st.step) {
            seq = 0; // a controller restarted: its seq starts again
        }
        publisher.put(command(st.step, seq)).await.expect("put");
        seq += 1;
        first.get_or_insert_with(Instant::now);
    }
    (seen, first)
}

// ------------------------------------------------------------------------------------------------
// Bug 1: real time waits for the external controller
// ------------------------------------------------------------------------------------------------

/// `hmc run --external-controller --require NAME` in real time: the controller comes up 3 s late and still
/// gets state 0, and the plant is never in the safe state. The launcher's stdout names the endpoint, the
/// run and the prefix.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hmc_run_in_real_time_waits_for_the_required_external_controller() {
    let _serial = serial();
    let mut run = Launcher::start(
        "rt-require",
        &[
            "--external-controller",
            "--require",
            "late-controller",
            "--wind",
            "null",
            "--no-recorder",
            "--no-progress",
            "--set",
            "run.pacing=\"real_time\"",
            "--set",
            "run.duration=3",
        ],
    );
    let vars = run.vars();
    let (endpoint, run_id) = (vars["HMC_ENDPOINT"].clone(), vars["HMC_RUN"].clone());
    assert!(endpoint.starts_with("tcp/127.0.0.1:"), "{vars:?}");
    assert_eq!(vars["HMC_PREFIX"], format!("hmc/{run_id}"));
    assert!(run_id.starts_with("reference-"), "{vars:?}");
    tokio::time::sleep(Duration::from_secs(3)).await; // started late
    let session = client(&endpoint).await;
    let topics = Topics::for_run(&run_id);
    let (statuses, _status_sub) = keep_statuses(&session, &topics).await;
    let (seen, _) = answer_until_end(
        &session,
        &topics,
        &statuses,
        Some("late-controller"),
        Instant::now(),
        None,
        hmc_messages::Pacing::RealTime,
    )
    .await;
    let st = run.wait(Duration::from_secs(60));
    assert!(st.success(), "{}", run.logs());
    let fin = ended(&statuses).expect("final status");
    assert_eq!(fin.state, RunState::Finished, "{fin:?}");
    assert_eq!(
        seen.first().map(|s| s.0),
        Some(0),
        "the late controller gets state 0 first: {:?}",
        &seen[..seen.len().min(5)]
    );
    let safe = seen.iter().filter(|s| s.1).count();
    assert_eq!(safe, 0, "no safe state: the plant waited for the controller\n{}", run.logs());
    assert!(run.stderr().contains("alive/late-controller"), "the launcher says whom it waits for\n{}", run.logs());
}

/// Without `--require`, real time waits for the first command like lockstep does: state 0 is re-sent
/// until answered, then the wall clock starts.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn real_time_waits_for_the_first_command_of_an_external_controller() {
    let _serial = serial();
    let net = Net::new("rt-first");
    let set = ["--set", "run.pacing=\"real_time\"", "--set", "run.duration=3", "--set", "controller.kind=\"external\""];
    let (mut server, _wind) = server_without_controller(&net, None, &set);
    wait_until(Duration::from_secs(30), "sim-server up", || server.log().contains("nodes alive"));
    tokio::time::sleep(Duration::from_secs(3)).await; // the controller is late
    let session = net.session().await;
    let (statuses, _status_sub) = keep_statuses(&session, &net.topics()).await;
    let (seen, _) = answer_until_end(
        &session,
        &net.topics(),
        &statuses,
        None,
        Instant::now(),
        None,
        hmc_messages::Pacing::RealTime,
    )
    .await;
    let exit = server.wait_exit(Duration::from_secs(30)).expect("sim-server exits");
    assert!(exit.success(), "{}", server.log());
    assert_eq!(
        seen.first().map(|s| s.0),
        Some(0),
        "state 0 waited for the controller: {:?}",
        &seen[..seen.len().min(5)]
    );
    assert_eq!(seen.iter().filter(|s| s.1).count(), 0, "never in the safe state\n{}", server.log());
    let fin = ended(&statuses).expect("final status");
    assert_eq!((fin.state, fin.step), (RunState::Finished, 300), "{fin:?}");
    let c = counters(&fin, "controller/command");
    assert_partition(c);
    assert!(c.accepted >= 290, "{c:?}");
}

// ------------------------------------------------------------------------------------------------
// Bug 2: the counters partition what was received
// ------------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn input_counters_partition_what_was_received() {
    let _serial = serial();
    let net = Net::new("partition");
    let dir = scratch("partition");
    let summary = dir.join("status.json");
    let set = ["--set", "run.duration=2", "--set", "controller.kind=\"external\""];
    let (mut server, _wind) = server_without_controller(&net, Some(&summary), &set);
    let session = net.session().await;
    let topics = net.topics();
    let states = session.declare_subscriber(topics.plant_state()).await.expect("states");
    let publisher = session.declare_publisher(topics.command()).await.expect("publisher");
    let (mut seq, mut sent) = (0u64, BTreeMap::<&str, u64>::new());
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut answered = std::collections::BTreeSet::new();
    while server.running() {
        assert!(Instant::now() < deadline, "run did not end\n{}", server.log());
        let Ok(Ok(sample)) = tokio::time::timeout(Duration::from_millis(100), states.recv_async()).await else {
            continue;
        };
        let Ok(st) = hmc_messages::decode::<PlantState>(&sample.payload().to_bytes()) else { continue };
        let k = st.step;
        if !answered.insert(k) {
            continue; // state 0 re-sent
        }
        if k % 50 == 25 {
            // Before the answer: a past step (stale), a future one (wrong_step), garbage (malformed).
            publisher.put(command(k - 1, seq)).await.expect("put");
            publisher.put(command(k + 5, seq + 1)).await.expect("put");
            publisher.put(b"{not json".to_vec()).await.expect("put");
            seq += 2;
            *sent.entry("stale").or_default() += 1;
            *sent.entry("wrong_step").or_default() += 1;
            *sent.entry("malformed").or_default() += 1;
        }
        publisher.put(command(k, seq)).await.expect("put");
        seq += 1;
        if k % 50 == 25 {
            // A second answer to k: arrives while the server waits for k + 1, stale.
            publisher.put(command(k, seq)).await.expect("put");
            seq += 1;
            *sent.entry("stale").or_default() += 1;
        }
    }
    assert!(server.wait_exit(Duration::from_secs(10)).expect("exited").success(), "{}", server.log());
    let fin: Status = serde_json::from_slice(&std::fs::read(&summary).expect("summary")).expect("Status");
    assert_eq!((fin.state, fin.step), (RunState::Finished, 200));
    let c = counters(&fin, "controller/command");
    assert_partition(c);
    // One answer to each of the states 0..=200, the others refused or ignored.
    assert_eq!(c.accepted, 201, "only the answers used are accepted: {c:?}");
    assert_eq!(c.stale, sent["stale"], "{c:?}");
    assert_eq!(c.rejected.get("wrong_step"), Some(&sent["wrong_step"]), "{c:?}");
    assert_eq!(c.rejected.get("malformed"), Some(&sent["malformed"]), "{c:?}");
    assert_partition(counters(&fin, "wind/loads"));
    let log = server.log();
    assert!(log.contains(&format!("controller/command: received {}, accepted 201", c.received)), "summary line\n{log}");
}

// ------------------------------------------------------------------------------------------------
// Bug 3 and the re-sent state 0: a late first command
// ------------------------------------------------------------------------------------------------

/// The first command comes 3 s late (state 0 is re-sent meanwhile), and the controller restarts its `seq`
/// half-way: `exchanges_per_s` is the stepping rate, and the recorder reports a repeat and a restart, not
/// sequence gaps.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_late_first_command_is_not_in_the_exchange_rate_and_re_sends_are_not_gaps() {
    let _serial = serial();
    let dir = scratch("late-first");
    let mcap = dir.join("late.mcap");
    let mut run = Launcher::external_recorded("late-first", &mcap, &["run.duration=5"]);
    let vars = run.vars();
    let session = client(&vars["HMC_ENDPOINT"]).await;
    let topics = Topics::for_run(&vars["HMC_RUN"]);
    let (statuses, _status_sub) = keep_statuses(&session, &topics).await;
    let late = Instant::now() + Duration::from_millis(3000);
    let (seen, first) =
        answer_until_end(&session, &topics, &statuses, None, late, Some(250), hmc_messages::Pacing::Lockstep).await;
    let stepping = first.expect("answered").elapsed();
    let st = run.wait(Duration::from_secs(60));
    assert!(st.success(), "{}", run.logs());
    let fin = ended(&statuses).expect("final status");
    assert_eq!((fin.state, fin.step), (RunState::Finished, 500));
    let rate = fin.timing.exchanges_per_s;
    // 500 exchanges in `stepping` (measured here, a little longer than the server's own): the reported
    // rate is at least 0.8 of 500/stepping; with the 3 s wait included it would be below 500/3.
    assert!(rate >= 0.8 * 500.0 / stepping.as_secs_f64(), "exchanges/s {rate:.0}, stepping took {stepping:?}");
    assert!(seen.iter().filter(|s| s.0 == 0).count() >= 2, "state 0 was re-sent while waiting");
    let logs = run.logs();
    // Heartbeats are published with congestion control drop: one lost under load is not this test's subject.
    let data_gaps = logs
        .lines()
        .filter(|l| l.contains("sequence gaps"))
        .filter(|l| l.contains("plant/state") || l.contains("controller/command"))
        .count();
    assert_eq!(data_gaps, 0, "a re-send and a restart are not gaps\n{logs}");
    let rec = hmc_recordings::read::Recording::open(&mcap).expect("recording");
    let gaps = |t: &str| gap_fields(rec.meta(hmc_recordings::read::meta::GAPS, t).unwrap_or_default());
    let (state, cmd) = (gaps("plant/state"), gaps("controller/command"));
    assert_eq!((state.get("lost"), state.get("restarts")), (Some(&0), Some(&0)), "{state:?}");
    assert!(state.get("repeated").is_some_and(|&n| n >= 1), "the re-sent state 0 is a repeat: {state:?}");
    assert_eq!((cmd.get("lost"), cmd.get("restarts")), (Some(&0), Some(&1)), "one controller restart: {cmd:?}");
}

// ------------------------------------------------------------------------------------------------
// Bug 4: status while waiting, run name, refused answers, KPIs of a failed start
// ------------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn status_is_idle_until_state_0_is_answered_and_names_the_run() {
    let _serial = serial();
    let net = Net::new("idle");
    let set = ["--set", "run.duration=600", "--set", "controller.kind=\"external\""];
    let (mut server, _wind) = server_without_controller(&net, None, &set);
    let session = net.session().await;
    let topics = net.topics();
    let states = session.declare_subscriber(topics.plant_state()).await.expect("states");
    let first =
        tokio::time::timeout(Duration::from_secs(30), states.recv_async()).await.expect("state 0").expect("sample");
    let st0: PlantState = hmc_messages::decode(&first.payload().to_bytes()).expect("state");
    assert_eq!(st0.step, 0);
    tokio::time::sleep(Duration::from_millis(500)).await;
    let st = control(&session, &topics, "get_status").await.status.expect("status");
    assert_eq!(st.state, RunState::Idle, "waiting for the answer to state 0 is not running: {st:?}");
    assert_eq!(st.run_id, net.run, "the run id is the --run name");
    let publisher = session.declare_publisher(topics.command()).await.expect("publisher");
    publisher.put(command(0, 0)).await.expect("put");
    // Answer a few states, then look again.
    let mut k = 0;
    while k < 10 {
        let s =
            tokio::time::timeout(Duration::from_secs(10), states.recv_async()).await.expect("state").expect("sample");
        let st: PlantState = hmc_messages::decode(&s.payload().to_bytes()).expect("state");
        if st.step > k {
            k = st.step;
            publisher.put(command(k, k)).await.expect("put");
        }
    }
    let st = control(&session, &topics, "get_status").await.status.expect("status");
    assert_eq!(st.state, RunState::Running, "{st:?}");
    assert!(control(&session, &topics, "stop").await.ok);
    assert!(server.wait_exit(Duration::from_secs(10)).expect("exit").success());
    assert!(server.log().contains(&format!("sim-server: run {} Stopped", net.run)), "{}", server.log());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_controller_whose_every_answer_is_refused_is_told_why() {
    let _serial = serial();
    let net = Net::new("refused");
    let dir = scratch("refused");
    let summary = dir.join("status.json");
    let set =
        ["--set", "controller.kind=\"external\"", "--set", "run.startup_timeout=2", "--set", "run.lockstep_timeout=2"];
    let (mut server, _wind) = server_without_controller(&net, Some(&summary), &set);
    let session = net.session().await;
    let topics = net.topics();
    let states = session.declare_subscriber(topics.plant_state()).await.expect("states");
    let publisher = session.declare_publisher(topics.command()).await.expect("publisher");
    tokio::time::timeout(Duration::from_secs(30), states.recv_async()).await.expect("state 0").expect("sample");
    // A controller that answers, but never right: the wrong step, NaN as Python writes it.
    let nan = String::from_utf8(command(0, 2)).unwrap().replace("\"gyro_rate\":0.0", "\"gyro_rate\":NaN");
    for i in 0..5u64 {
        publisher.put(command(7, i)).await.expect("put");
        publisher.put(nan.clone().into_bytes()).await.expect("put");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let exit = server.wait_exit(Duration::from_secs(20)).expect("the run fails after the timeout");
    assert!(!exit.success());
    let fin: Status = serde_json::from_slice(&std::fs::read(&summary).expect("summary")).expect("Status");
    assert_eq!((fin.state, fin.step), (RunState::Failed, 0));
    let err = fin.error.unwrap_or_default();
    assert!(!err.contains("did not answer"), "it did answer: {err}");
    assert!(err.contains("external controller sent 10 messages on controller/command, none a valid answer"), "{err}");
    assert!(err.contains("rejected malformed 5") && err.contains("rejected wrong_step 5"), "{err}");
}

#[test]
fn a_run_that_fails_at_step_0_prints_no_kpi_table() {
    let _serial = serial();
    let dir = scratch("no-kpis");
    let mcap = dir.join("failed.mcap");
    // Nobody answers: the run fails at step 0 after the (short) startup timeout.
    let mut run = Launcher::external_recorded("no-kpis", &mcap, &["run.startup_timeout=1", "run.lockstep_timeout=1"]);
    let st = run.wait(Duration::from_secs(60));
    assert!(!st.success(), "{}", run.logs());
    assert!(!run.stdout().contains("KPIs of"), "no table of zeros\n{}", run.logs());
    assert!(run.stderr().contains("no KPIs: the run ended failed at step 0"), "{}", run.logs());
    assert!(run.stderr().contains("external controller did not answer plant state step 0"), "{}", run.logs());
}
