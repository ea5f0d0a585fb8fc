//! Real-time runtime, end to end: watchdog, controller restart, control queryable, input rejection.

use crate::common;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::{control, wait_until, Net};
use hmc_messages::{PlantState, RunState, Status};

/// Latest plant states seen by the test: (arrival, step, safe_state, controller present, finite).
#[derive(Default)]
struct Seen {
    states: Vec<(Instant, u64, bool)>,
    all_valid: bool,
    count: u64,
}

async fn watch_states(session: &zenoh::Session, net: &Net) -> (zenoh::pubsub::Subscriber<()>, Arc<Mutex<Seen>>) {
    let seen = Arc::new(Mutex::new(Seen { all_valid: true, ..Default::default() }));
    let sink = seen.clone();
    let sub = session
        .declare_subscriber(net.topics().plant_state())
        .callback(move |s| {
            let at = Instant::now();
            let mut g = sink.lock().unwrap();
            g.count += 1;
            // decode() validates: every number of the state must be finite.
            match hmc_messages::decode::<PlantState>(&s.payload().to_bytes()) {
                Ok(p) => g.states.push((at, p.step, p.flags.safe_state)),
                Err(_) => g.all_valid = false,
            }
        })
        .await
        .expect("subscribe plant/state");
    (sub, seen)
}

fn last_safe(seen: &Arc<Mutex<Seen>>) -> Option<bool> {
    seen.lock().unwrap().states.last().map(|s| s.2)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killing_the_controller_trips_the_watchdog_and_a_new_one_resumes_control() {
    let net = Net::new("watchdog");
    let set = ["--set", "run.pacing=\"real_time\"", "--set", "run.duration=600"];
    let mut args = vec!["sim-server"];
    args.extend(set);
    let mut server = net.spawn("sim-server", &args);
    let _wind = net.spawn("wind", &["null-node", "--role", "wind"]);
    let ctrl_args = ["controller-node", "--set", "run.pacing=\"real_time\"", "--set", "run.duration=600"];
    let mut ctrl = net.spawn("controller-node", &ctrl_args);
    let session = net.session().await;
    let (_sub, seen) = watch_states(&session, &net).await;

    wait_until(Duration::from_secs(30), "normal control (safe_state false, stepping)", || {
        let g = seen.lock().unwrap();
        g.states.len() > 50 && g.states.last().is_some_and(|s| !s.2)
    });
    let killed = Instant::now();
    ctrl.kill();
    wait_until(Duration::from_secs(2), "the safe-state flag after killing the controller", || {
        last_safe(&seen) == Some(true)
    });
    let tripped = seen.lock().unwrap().states.iter().find(|s| s.0 > killed && s.2).map(|s| s.0).expect("a safe state");
    let delay = tripped - killed;
    // Watchdog 100 ms (run.watchdog_timeout) + at most one 10 ms exchange + delivery: the goal is 200 ms.
    assert!(delay <= Duration::from_millis(200), "safe state {delay:?} after the kill");

    let _ctrl2 = net.spawn("controller-node-2", &ctrl_args);
    wait_until(Duration::from_secs(20), "control resumed by a new controller-node", || last_safe(&seen) == Some(false));
    assert!(server.running(), "sim-server must never exit on a controller loss:\n{}", server.log());

    // Control queryable: status, scenario, pause/resume, stop.
    // The status lists the new controller-node (within sim-server's 0.5 s liveliness refresh).
    let mut st = Status::default();
    for _ in 0..30 {
        st = control(&session, &net.topics(), "get_status").await.status.expect("status");
        if st.nodes_alive.iter().any(|n| n == "controller-node") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(st.state, RunState::Running);
    assert!(st.nodes_alive.iter().any(|n| n == "controller-node"), "{:?}", st.nodes_alive);
    let r = control(&session, &net.topics(), "get_scenario").await;
    assert_eq!(r.scenario.expect("scenario")["run"]["pacing"], "real_time");
    assert!(control(&session, &net.topics(), "pause").await.ok);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let n0 = seen.lock().unwrap().states.len();
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(seen.lock().unwrap().states.len(), n0, "no state while paused");
    assert!(control(&session, &net.topics(), "resume").await.ok);
    wait_until(Duration::from_secs(5), "stepping after resume", || seen.lock().unwrap().states.len() > n0 + 10);
    assert!(control(&session, &net.topics(), "stop").await.ok);
    let status = server.wait_exit(Duration::from_secs(10)).expect("stopped");
    assert!(status.success(), "a stop request ends cleanly:\n{}", server.log());
    assert!(seen.lock().unwrap().all_valid, "every published state valid and finite");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_wrong_schema_and_nan_commands_are_rejected_counted_and_logged_once() {
    let net = Net::new("reject");
    // The test is the (external) controller.
    let set =
        ["--set", "run.pacing=\"real_time\"", "--set", "run.duration=600", "--set", "controller.kind=\"external\""];
    let mut args = vec!["sim-server"];
    args.extend(set);
    let mut server = net.spawn("sim-server", &args);
    let _wind = net.spawn("wind", &["null-node", "--role", "wind"]);
    let session = net.session().await;
    let (_sub, seen) = watch_states(&session, &net).await;
    let key = net.topics().command();
    let valid = hmc_messages::Command {
        schema_version: hmc_messages::SCHEMA_VERSION,
        controller_id: "test".into(),
        ..Default::default()
    };
    let valid_text = String::from_utf8(hmc_messages::encode(&valid)).unwrap();
    // The run starts once state 0 is answered (real time too): answer it once, then go silent (the
    // watchdog holds the plant in the safe state from then on).
    wait_until(Duration::from_secs(30), "state 0", || !seen.lock().unwrap().states.is_empty());
    session.put(key.as_str(), valid_text.clone()).await.expect("put");
    wait_until(Duration::from_secs(30), "stepping", || seen.lock().unwrap().states.len() > 20);
    // What a sloppy encoder writes for NaN (Python's json.dumps): not JSON, so "malformed".
    let nan = valid_text.replace("\"gyro_rate\":0.0", "\"gyro_rate\":NaN");
    // What JavaScript's JSON.stringify writes for NaN: null where a number belongs, so "wrong_schema".
    let null_number = valid_text.replace("\"gyro_rate\":0.0", "\"gyro_rate\":null");
    assert_ne!(nan, valid_text);
    for _ in 0..5 {
        for bad in [
            b"{not json".to_vec(),
            br#"{"hello":"world"}"#.to_vec(),
            nan.clone().into_bytes(),
            null_number.clone().into_bytes(),
        ] {
            session.put(key.as_str(), bad).await.expect("put");
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let topics = net.topics();
    let mut counted = None;
    for _ in 0..50 {
        let st: Status = control(&session, &topics, "get_status").await.status.expect("status");
        let c = st.inputs.iter().find(|i| i.topic == "controller/command").cloned();
        if c.as_ref().is_some_and(|c| c.received >= 21) {
            counted = c;
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let c = counted.expect("command counters in status");
    assert_eq!(c.received, 21);
    assert_eq!(c.accepted, 1, "the answer to state 0");
    assert_eq!(c.rejected.get("malformed"), Some(&10), "garbage + NaN: {:?}", c.rejected);
    assert_eq!(c.rejected.get("wrong_schema"), Some(&10), "wrong fields + null number: {:?}", c.rejected);
    let log = server.log();
    assert_eq!(log.matches("Command payload rejected (malformed)").count(), 1, "one log line per kind:\n{log}");
    assert_eq!(log.matches("Command payload rejected (wrong_schema)").count(), 1, "one log line per kind:\n{log}");
    let n = seen.lock().unwrap().states.len();
    wait_until(Duration::from_secs(5), "still stepping", || seen.lock().unwrap().states.len() > n + 10);
    assert!(seen.lock().unwrap().all_valid, "every plant state stays valid and finite");
    assert!(server.running());
}
