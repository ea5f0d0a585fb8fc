//! Lockstep runtime, end to end: sim-server, wind-node and controller-node as separate processes.

use crate::common;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::{wait_until, Net};
use hmc_messages::PlantState;

/// Every plant-state payload of one lockstep run, in step order (a re-sent state counted once).
async fn lockstep_states(tag: &str, duration: f64, seed: u64) -> Vec<Vec<u8>> {
    lockstep_states_paused(tag, duration, seed, &[], None).await
}

/// As [`lockstep_states`]; with `pause = Some((step, hold))`, the run is paused over `sim/control` once the
/// observer has seen state `step`, held paused for `hold` (checked: the step does not move), then resumed.
async fn lockstep_states_paused(
    tag: &str,
    duration: f64,
    seed: u64,
    extra: &[&str],
    pause: Option<(u64, Duration)>,
) -> Vec<Vec<u8>> {
    let net = Net::new(tag);
    let mut set = vec![format!("run.duration={duration}"), format!("run.seed={seed}")];
    set.extend(extra.iter().map(|s| s.to_string()));
    let mut scenario: Vec<&str> = Vec::new();
    for s in &set {
        scenario.extend(["--set", s.as_str()]);
    }
    let mut server_args = vec!["sim-server", "--require", "observer"];
    server_args.extend(&scenario);
    let mut server = net.spawn("sim-server", &server_args);
    let session = net.session().await;
    // (step, payload) of every state received.
    type Received = Arc<Mutex<Vec<(u64, Vec<u8>)>>>;
    let got: Received = Arc::default();
    let sink = got.clone();
    let _sub = session
        .declare_subscriber(net.topics().plant_state())
        .callback(move |s| {
            let bytes = s.payload().to_bytes().to_vec();
            let seq = hmc_messages::decode::<PlantState>(&bytes).map(|m| m.seq).unwrap_or(u64::MAX);
            sink.lock().unwrap().push((seq, bytes));
        })
        .await
        .expect("subscribe plant/state");
    // The server waits for this token (--require observer) before state 0: nothing is missed.
    let _token = session.liveliness().declare_token(net.topics().alive("observer")).await.expect("token");
    let mut wind_args = vec!["wind-node"];
    wind_args.extend(&scenario);
    let _wind = net.spawn("wind-node", &wind_args);
    let mut ctrl_args = vec!["controller-node"];
    ctrl_args.extend(&scenario);
    let _ctrl = net.spawn("controller-node", &ctrl_args);
    if let Some((at, hold)) = pause {
        let seen = |k: u64| {
            got.lock().unwrap().iter().any(|(_, b)| hmc_messages::decode::<PlantState>(b).is_ok_and(|m| m.step >= k))
        };
        let t0 = std::time::Instant::now();
        while !seen(at) {
            assert!(t0.elapsed() < Duration::from_secs(60), "never reached step {at}:\n{}", server.log());
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
        let reply = common::control(&session, &net.topics(), "pause").await;
        assert!(reply.ok, "pause refused: {}", reply.message);
        // Let the stepping thread see the flag (it checks it after each publication).
        tokio::time::sleep(Duration::from_millis(100)).await;
        let a = common::control(&session, &net.topics(), "get_status").await.status.expect("status");
        tokio::time::sleep(hold).await;
        let b = common::control(&session, &net.topics(), "get_status").await.status.expect("status");
        assert_eq!(a.state, hmc_messages::RunState::Paused, "paused after the request");
        assert_eq!(a.step, b.step, "no step while paused");
        assert!(a.step < (duration / 0.01) as u64, "paused before the end");
        let reply = common::control(&session, &net.topics(), "resume").await;
        assert!(reply.ok, "resume refused: {}", reply.message);
    }
    let status = server
        .wait_exit(Duration::from_secs(90))
        .unwrap_or_else(|| panic!("sim-server did not finish:\n{}", server.log()));
    assert!(status.success(), "sim-server failed ({status}):\n{}", server.log());
    // The final states may still be in flight to this subscriber.
    let n = (duration / 0.01).round() as usize + 1;
    wait_until(Duration::from_secs(5), "every plant state at the observer", || got.lock().unwrap().len() >= n);
    let mut v = got.lock().unwrap().clone();
    v.sort_by_key(|(seq, _)| *seq);
    v.dedup_by_key(|(seq, _)| *seq);
    v.into_iter().map(|(_, b)| b).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn same_scenario_and_seed_give_byte_identical_plant_states() {
    // 20 s at 100 Hz = 2000 exchanges: states 0..=2000.
    let a = lockstep_states("det-a", 20.0, 7).await;
    let b = lockstep_states("det-b", 20.0, 7).await;
    assert_eq!(a.len(), 2001, "run a: every state from 0 to 2000 once");
    assert_eq!(b.len(), 2001, "run b: every state from 0 to 2000 once");
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(x == y, "plant state {k} differs between two runs with the same seed");
    }
    // Not trivially equal: the blade moves under the turbulent wind, and steps are consecutive.
    let first: PlantState = hmc_messages::decode(&a[0]).expect("valid state");
    let last: PlantState = hmc_messages::decode(&a[2000]).expect("valid state");
    assert_eq!((first.step, last.step), (0, 2000));
    assert_ne!(first.blade_root.position, last.blade_root.position, "the blade root moved");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_paused_then_resumed_run_finishes_with_the_states_of_an_unpaused_one() {
    // 5 s at 100 Hz, paused at step 200 for 1.5 s: longer than run.lockstep_timeout (1 s here), which must
    // not count the pause. Issue #14: the answers to the state published before the pause were dropped, and
    // the run failed one timeout after the resume.
    let timeout = ["run.lockstep_timeout=1"];
    let plain = lockstep_states_paused("pause-ref", 5.0, 11, &timeout, None).await;
    let paused = lockstep_states_paused("pause", 5.0, 11, &timeout, Some((200, Duration::from_millis(1500)))).await;
    assert_eq!(plain.len(), 501, "unpaused run: every state from 0 to 500 once");
    assert_eq!(paused.len(), 501, "paused run: every state from 0 to 500 once");
    for (k, (x, y)) in plain.iter().zip(&paused).enumerate() {
        assert!(x == y, "plant state {k} differs between the paused and the unpaused run (same seed)");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_node_that_stops_answering_fails_the_run_naming_it_and_the_step() {
    let net = Net::new("loss");
    let set = ["--set", "run.lockstep_timeout=0.5", "--set", "run.duration=600"];
    let mut args = vec!["sim-server"];
    args.extend(set);
    let mut server = net.spawn("sim-server", &args);
    let _wind = net.spawn("wind", &["null-node", "--role", "wind", "--set", "run.duration=600"]);
    let mut ctrl = net.spawn("controller", &["null-node", "--role", "controller", "--set", "run.duration=600"]);
    let session = net.session().await;
    let sub = session.declare_subscriber(net.topics().status()).await.expect("subscribe status");
    // Wait until it is stepping, then kill the controller.
    tokio::time::timeout(Duration::from_secs(30), async {
        loop {
            let s = sub.recv_async().await.expect("status");
            let st: hmc_messages::Status = hmc_messages::decode(&s.payload().to_bytes()).expect("status");
            if st.step > 100 {
                break;
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("never stepping:\n{}", server.log()));
    ctrl.kill();
    let status =
        server.wait_exit(Duration::from_secs(10)).unwrap_or_else(|| panic!("server still running:\n{}", server.log()));
    assert!(!status.success(), "a lost node must give a non-zero exit");
    let log = server.log();
    assert!(log.contains("controller-node did not answer plant state step"), "{log}");
    assert!(log.contains("Failed"), "{log}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_missing_node_at_startup_is_named() {
    let net = Net::new("startup");
    let mut server = net.spawn("sim-server", &["sim-server", "--set", "run.startup_timeout=1"]);
    let _wind = net.spawn("wind", &["null-node", "--role", "wind"]);
    let status =
        server.wait_exit(Duration::from_secs(20)).unwrap_or_else(|| panic!("server still running:\n{}", server.log()));
    assert!(!status.success());
    let log = server.log();
    assert!(log.contains("startup: controller-node not alive"), "{log}");
}
