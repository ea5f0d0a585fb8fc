//! A second controller and a forged `sim/status` on an unauthenticated bus (issue #14, item 7), with real
//! processes over real Zenoh on loopback: sim-server locks onto the first controller whose command it used,
//! refuses and counts every other (`rejected.other_controller`), and no node stops on a "finished" that
//! sim-server did not send (it stays on the bus): the run goes on to its end and every node exits with it.
//! Commands for a future step from such a client are refused (`wrong_step`) and never timed as round trips.

use crate::common;

use std::time::{Duration, Instant};

use common::{wait_until, Net};
use hmc_messages::{encode, Command, PlantState, RunState, Status};

/// A real-time run of `duration` s on its own loopback port: sim-server (writing its final status to the
/// returned summary path), null-node as wind, and `controller` (`hmc` arguments) as the controller.
struct RealTimeRun {
    net: Net,
    dir: std::path::PathBuf,
    summary: std::path::PathBuf,
    server: common::Proc,
    wind: common::Proc,
    ctrl: common::Proc,
}

impl RealTimeRun {
    fn start(tag: &str, duration: &str, controller: &[&str]) -> Self {
        let net = Net::new(tag);
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{tag}-{}", net.port));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let summary = dir.join("summary.json");
        let _ = std::fs::remove_file(&summary);
        let summary_arg = summary.display().to_string();
        let run_duration = format!("run.duration={duration}");
        // Every node at normal priority (run.realtime_priority = 0): the tests need the two controllers to
        // race. With the default, controller-node's threads are SCHED_FIFO and a null-node impostor's are
        // not, so the real answer always comes first and the impostor's are all merely stale.
        let sets =
            ["--set", "run.pacing=\"real_time\"", "--set", run_duration.as_str(), "--set", "run.realtime_priority=0"];
        fn with<'a>(args: &[&'a str], sets: &[&'a str]) -> Vec<&'a str> {
            args.iter().chain(sets).copied().collect()
        }
        let server = net.spawn("sim-server", &with(&["sim-server", "--summary-json", summary_arg.as_str()], &sets));
        let wind = net.spawn("wind", &with(&["null-node", "--role", "wind"], &sets));
        let ctrl = net.spawn(controller[0], &with(controller, &sets));
        Self { net, dir, summary, server, wind, ctrl }
    }

    /// sim-server's final status, once it has exited.
    fn summary(&self) -> Status {
        serde_json::from_slice(&std::fs::read(&self.summary).expect("summary written")).expect("summary is a Status")
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_impostor_controller_is_refused_and_a_forged_finished_stops_nobody() {
    // Real time, 4 s at 100 Hz: the wall clock sets the run's length, so the impostor and the forged status
    // land in the middle of it whatever the machine's speed.
    let sets = ["--set", "run.pacing=\"real_time\"", "--set", "run.duration=4", "--set", "run.realtime_priority=0"];
    let RealTimeRun { net, dir, summary, mut server, mut wind, mut ctrl } =
        RealTimeRun::start("impostor", "4", &["controller-node"]);
    let session = net.session().await;
    let topics = net.topics();
    let status_sub = session.declare_subscriber(topics.status()).await.expect("subscribe status");
    // Wait until the run is stepping under controller-node's commands.
    let real = tokio::time::timeout(Duration::from_secs(40), async {
        loop {
            let s = status_sub.recv_async().await.expect("status");
            if let Ok(st) = hmc_messages::decode::<Status>(&s.payload().to_bytes()) {
                if st.state == RunState::Running && st.step > 30 {
                    break st;
                }
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("never stepping:\n{}", server.log()));
    // A second controller (null-node answers every state with controller_id "null-node").
    let mut impostor_args = vec!["null-node", "--role", "controller"];
    impostor_args.extend(sets);
    let mut impostor = net.spawn("impostor", &impostor_args);
    wait_until(Duration::from_secs(10), "the impostor answering", || impostor.log().contains("null-node standing in"));
    tokio::time::sleep(Duration::from_millis(500)).await;
    // A forged "finished" long before the run's 4 s, from a client that is not sim-server: a real status
    // with its state, step and time changed (valid in every field, so the nodes decode it).
    let forged = Status { state: RunState::Finished, step: 10, sim_time: 0.1, seq: real.seq + 1, ..real };
    session.put(topics.status(), encode(&forged)).await.expect("publish the forged status");
    let forged_at = Instant::now();
    let status = server
        .wait_exit(Duration::from_secs(30))
        .unwrap_or_else(|| panic!("sim-server did not finish:\n{}", server.log()));
    assert!(
        forged_at.elapsed() > Duration::from_millis(500),
        "the run went on after the forged status (it ended {:?} after it)",
        forged_at.elapsed()
    );
    let log = server.log();
    assert!(status.success(), "the run must finish despite the impostor ({status}):\n{log}");
    let st: Status =
        serde_json::from_slice(&std::fs::read(&summary).expect("summary written")).expect("summary is a Status");
    assert_eq!(st.state, RunState::Finished, "{log}");
    assert_eq!(st.step, 400, "every step of the run: {log}");
    let cmd = st.inputs.iter().find(|c| c.topic == "controller/command").expect("command counters");
    let refused = cmd.rejected.get("other_controller").copied().unwrap_or(0);
    eprintln!(
        "impostor: other_controller {refused}, command {:?}, run went on {:.2} s after the forged status",
        cmd,
        forged_at.elapsed().as_secs_f64()
    );
    assert!(refused > 50, "the impostor's commands refused and counted (other_controller {refused}): {cmd:?}\n{log}");
    assert!(log.contains("controller_id `null-node`") && log.contains("refused"), "the impostor named once:\n{log}");
    assert_eq!(log.matches("controller_id `null-node` at step").count(), 1, "named once, then counted:\n{log}");
    // The nodes stayed until the real end (they answered to the last step) and exit with the run.
    for p in [&mut ctrl, &mut wind, &mut impostor] {
        let s = p
            .wait_exit(Duration::from_secs(10))
            .unwrap_or_else(|| panic!("{} still running after the run:\n{}", p.name, p.log()));
        assert!(s.success(), "{} exit status {s}:\n{}", p.name, p.log());
    }
    let clog = ctrl.log();
    assert!(clog.contains("suspect sim/status"), "controller-node reports the forged status as suspect:\n{clog}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue #14, item 8: in real time, commands for a future step (`wrong_step`) used to be timed against an old
/// publication of their ring slot, so a client sending them made the state→command round trip read
/// ≈ 2.5 s (p50 2,559,582 µs in the issue). A test client answers every plant state k with three commands
/// for step k + 5 under the run's own controller id (so they pass the controller lock and reach the
/// step check); sim-server refuses and counts them, and the round trip it reports stays the real one.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commands_for_a_future_step_are_refused_and_do_not_spoil_the_round_trip_figure() {
    // Real time, 6 s at 100 Hz: more than the 256 exchanges of sim-server's publication ring (2.56 s), so
    // every slot a future step maps to holds an old publication.
    let mut run = RealTimeRun::start("wrongstep", "6", &["null-node", "--role", "controller"]);
    let (net, server) = (&run.net, &mut run.server);
    let session = net.session().await;
    let topics = net.topics();
    // The controller's own commands: the template the test client sends again with a future step.
    let last_cmd = std::sync::Arc::new(std::sync::Mutex::new(None::<Command>));
    let sink = last_cmd.clone();
    let _cmd_sub = session
        .declare_subscriber(topics.command())
        .callback(move |s| {
            if let Ok(c) = hmc_messages::decode::<Command>(&s.payload().to_bytes()) {
                if c.seq < FOREIGN_SEQ {
                    *sink.lock().unwrap() = Some(c);
                }
            }
        })
        .await
        .expect("subscribe controller/command");
    let states = session.declare_subscriber(topics.plant_state()).await.expect("subscribe plant/state");
    let publisher = session.declare_publisher(topics.command()).await.expect("declare command publisher");
    let mut sent = 0u64;
    let mut seq = FOREIGN_SEQ;
    let _ = tokio::time::timeout(Duration::from_secs(40), async {
        while let Ok(s) = states.recv_async().await {
            let Ok(p) = hmc_messages::decode::<PlantState>(&s.payload().to_bytes()) else { continue };
            let template = last_cmd.lock().unwrap().clone();
            let Some(mut c) = template else { continue };
            for _ in 0..3 {
                c.step = p.step + 5;
                c.seq = seq;
                seq += 1;
                if publisher.put(encode(&c)).await.is_ok() {
                    sent += 1;
                }
            }
            if p.step >= 590 {
                break;
            }
        }
    })
    .await;
    let status = server
        .wait_exit(Duration::from_secs(30))
        .unwrap_or_else(|| panic!("sim-server did not finish:\n{}", server.log()));
    let log = server.log();
    assert!(status.success(), "the run finishes ({status}):\n{log}");
    let st = run.summary();
    assert_eq!(st.state, RunState::Finished, "{log}");
    let cmd = st.inputs.iter().find(|c| c.topic == "controller/command").expect("command counters");
    let wrong = cmd.rejected.get("wrong_step").copied().unwrap_or(0);
    let t = &st.timing;
    eprintln!(
        "wrong-step flood: sent {sent}, wrong_step {wrong}, round trip p50 {:.0} µs p99 {:.0} µs max {:.0} µs",
        t.command_latency_p50_us, t.command_latency_p99_us, t.command_latency_max_us
    );
    assert!(sent > 600, "the test client sent its future-step commands ({sent}):\n{log}");
    assert!(wrong > 300, "the future-step commands refused and counted (wrong_step {wrong}): {cmd:?}\n{log}");
    assert!(cmd.accepted > 300, "the controller's own answers still used: {cmd:?}\n{log}");
    // A real answer takes well under a second even on a loaded machine; one timed against its slot's
    // publication 251 exchanges earlier reads ≈ 2.5 s, and the foreign commands outnumber the real ones 3:1.
    assert!(
        t.command_latency_p50_us > 0.0 && t.command_latency_p50_us < 250_000.0,
        "round trip p50 {} µs: only answers to a published state are timed:\n{log}",
        t.command_latency_p50_us
    );
    assert!(
        t.command_latency_p99_us < 1_000_000.0,
        "round trip p99 {} µs: only answers to a published state are timed:\n{log}",
        t.command_latency_p99_us
    );
    for p in [&mut run.ctrl, &mut run.wind] {
        let s = p
            .wait_exit(Duration::from_secs(10))
            .unwrap_or_else(|| panic!("{} still running after the run:\n{}", p.name, p.log()));
        assert!(s.success(), "{} exit status {s}:\n{}", p.name, p.log());
    }
    let _ = std::fs::remove_dir_all(&run.dir);
}

/// `seq` of the test client's commands (far above the controller's own, which count from 0).
const FOREIGN_SEQ: u64 = 1 << 40;
