//! Bad input on every topic the nodes consume (issue 7): random bytes, valid JSON of the wrong schema,
//! missing and extra fields, NaN/±inf literals, out-of-range values, 10 MB payloads, steps from the past
//! and the future, and a flood at 100× the normal rate — published by this test into a live lockstep run
//! of real processes (sim-server, wind-node, controller-node, recorder) on loopback.
//!
//! Consumers: sim-server reads `wind/loads` and `controller/command` (and answers `sim/control`);
//! wind-node and controller-node read `plant/state` (the controller `wind/loads` too); the recorder reads
//! everything. Expected: no process dies, no NaN in the plant state, every rejection counted per topic and
//! reason in the status of the node that consumed it, one log line per kind (rate-limited), the run goes
//! on, and the recording keeps every plant state (none lost, file closed properly).

use crate::common;
use crate::faults;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use faults::{advances, poll, recorded_states, seq_lost, sets, Run, Watch};
use hmc_messages::{Command, PlantState, WindLoads, SCHEMA_VERSION};

/// The bad payloads of one topic, by kind, built from a valid message `valid` of that topic (JSON text).
fn bad_inputs(valid: &str, number_field: &str) -> Vec<(&'static str, Vec<u8>)> {
    let v: serde_json::Value = serde_json::from_str(valid).expect("valid JSON");
    let mut missing = v.clone();
    missing.as_object_mut().expect("object").remove("seq");
    let mut extra = v.clone();
    extra["surprise"] = serde_json::json!(42);
    let mut wrong_version = v.clone();
    wrong_version["schema_version"] = serde_json::json!(SCHEMA_VERSION + 1);
    // 1e30 in every component (same array length, so that only the range is wrong).
    let mut out_of_range = v.clone();
    out_of_range[number_field] = match &v[number_field] {
        serde_json::Value::Array(a) => serde_json::json!(vec![1e30; a.len()]),
        _ => serde_json::json!(1e30),
    };
    let lit = |l: &str| -> Vec<u8> {
        let mut x = v.clone();
        x[number_field] = serde_json::json!("@@");
        x.to_string().replace("\"@@\"", l).into_bytes()
    };
    // A 10 MB payload: valid JSON, far beyond MAX_PAYLOAD_BYTES.
    let mut big = Vec::with_capacity(10 << 20);
    big.extend_from_slice(br#"{"pad":""#);
    big.resize(10 << 20, b'x');
    big.extend_from_slice(br#""}"#);
    let random: Vec<u8> = (0..512u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    vec![
        ("random bytes", random),
        ("not JSON", b"{\"step\": 12, \"force\": [1, 2".to_vec()),
        ("wrong schema", br#"{"hello":"world","step":3}"#.to_vec()),
        ("missing field", missing.to_string().into_bytes()),
        ("extra field", extra.to_string().into_bytes()),
        ("wrong version", wrong_version.to_string().into_bytes()),
        ("NaN literal", lit("NaN")),
        ("Infinity literal", lit("Infinity")),
        ("-Infinity literal", lit("-Infinity")),
        ("null number", lit("null")),
        ("out of range", out_of_range.to_string().into_bytes()),
        ("10 MB payload", big),
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_consumed_topic_survives_bad_input_and_a_flood() {
    let started = Instant::now();
    let mut run = Run::start("fuzz", sets("lockstep", 600.0, &[]));
    let session = run.net.session().await;
    let topics = run.net.topics();
    let w = Watch::new(&session, &topics).await;
    assert!(poll(Duration::from_secs(40), || w.count() > 300), "lockstep stepping\n{}", run.logs());

    let command = Command { schema_version: SCHEMA_VERSION, controller_id: "fuzz".into(), ..Default::default() };
    let loads = WindLoads { schema_version: SCHEMA_VERSION, ..Default::default() };
    let state = PlantState { schema_version: SCHEMA_VERSION, configuration: "fuzz".into(), ..Default::default() };
    let to_text = |b: Vec<u8>| String::from_utf8(b).expect("utf-8");
    // Per topic key: the bad payloads, each with its name.
    type Plan = Vec<(String, Vec<(&'static str, Vec<u8>)>)>;
    let plan: Plan = vec![
        (topics.command(), bad_inputs(&to_text(hmc_messages::encode(&command)), "xy_table")),
        (topics.wind_loads(), bad_inputs(&to_text(hmc_messages::encode(&loads)), "force")),
        (topics.plant_state(), bad_inputs(&to_text(hmc_messages::encode(&state)), "sim_time")),
    ];
    let rounds = 3u64;
    let mut tried: BTreeMap<String, u64> = BTreeMap::new();
    for _ in 0..rounds {
        for (key, inputs) in &plan {
            for (kind, bytes) in inputs {
                // Block: the test's own queue must not drop the 10 MB payloads before they reach the bus.
                session
                    .put(key.as_str(), bytes.clone())
                    .congestion_control(zenoh::qos::CongestionControl::Block)
                    .await
                    .expect("put");
                *tried.entry(format!("{} {kind}", topics.relative(key).unwrap_or(key))).or_default() += 1;
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    // Garbage control requests: answered with ok = false, never acted upon.
    // An extra field next to a valid verb is refused too (it would otherwise stop the run).
    for bad in [
        &b"\xff\xfe"[..],
        br#"{"request":"explode"}"#,
        br#"{"request":7}"#,
        br#"[1,2,3]"#,
        br#"{"request":"stop","now":true}"#,
    ] {
        let replies =
            session.get(topics.control()).payload(bad.to_vec()).timeout(Duration::from_secs(3)).await.expect("query");
        let reply = tokio::time::timeout(Duration::from_secs(4), replies.recv_async())
            .await
            .expect("a reply")
            .expect("a reply");
        let r: hmc_messages::ControlReply =
            hmc_messages::decode(&reply.result().expect("ok").payload().to_bytes()).expect("ControlReply");
        assert!(!r.ok, "a bad control request is refused: {}", r.message);
        *tried.entry("sim/control bad request".into()).or_default() += 1;
    }
    // Steps from the past and the future, valid otherwise: counted (stale / wrong_step), never applied.
    let now = w.last().map(|s| s.step).unwrap_or(0);
    for (kind, step) in [("past step", now.saturating_sub(100)), ("future step", now + 1_000_000)] {
        for _ in 0..rounds {
            let c = Command { step, ..command.clone() };
            session.put(topics.command(), hmc_messages::encode(&c)).await.expect("put");
            let l = WindLoads { step, ..loads.clone() };
            session.put(topics.wind_loads(), hmc_messages::encode(&l)).await.expect("put");
            *tried.entry(format!("controller/command {kind}")).or_default() += 1;
            *tried.entry(format!("wind/loads {kind}")).or_default() += 1;
        }
    }
    // A flood at 100× the normal rate (100 Hz → 10 kHz) for one second: wrong-step commands.
    let flood = 10_000u64;
    let t0 = Instant::now();
    let flood_cmd = hmc_messages::encode(&Command { step: now + 2_000_000, ..command.clone() });
    for i in 0..flood {
        session.put(topics.command(), flood_cmd.clone()).await.expect("put");
        if i % 100 == 99 {
            let due = t0 + Duration::from_micros(100 * (i + 1));
            tokio::time::sleep_until(due.into()).await;
        }
    }
    *tried.entry("controller/command flood (10 kHz, 1 s)".into()).or_default() += flood;

    // The run goes on.
    assert!(advances(&w, 300, Duration::from_secs(30)), "still stepping after the bad input\n{}", run.logs());
    // Counters: wait until the status shows the flood (bounded), then check per topic and reason.
    let flood_seen =
        || w.input("controller/command").map(|i| i.rejected.get("wrong_step").copied().unwrap_or(0)).unwrap_or(0);
    assert!(
        poll(Duration::from_secs(20), || flood_seen() >= flood),
        "flood counted: {:?}\n{}",
        w.input("controller/command"),
        run.logs()
    );
    let cmd = w.input("controller/command").expect("command counters");
    let wind = w.input("wind/loads").expect("wind counters");
    let r = |c: &hmc_messages::InputCounters, k: &str| c.rejected.get(k).copied().unwrap_or(0);
    for (name, c) in [("controller/command", &cmd), ("wind/loads", &wind)] {
        assert!(r(c, "malformed") >= 5 * rounds, "{name} malformed (random, not JSON, NaN, ±Infinity): {c:?}");
        assert!(r(c, "wrong_schema") >= 4 * rounds, "{name} wrong_schema (wrong, missing, extra, null): {c:?}");
        assert!(r(c, "wrong_version") >= rounds, "{name} wrong_version: {c:?}");
        assert!(r(c, "out_of_range") >= rounds, "{name} out_of_range: {c:?}");
        assert!(r(c, "too_large") >= rounds, "{name} too_large: {c:?}");
        assert!(c.stale >= rounds, "{name} past steps counted stale: {c:?}");
        assert!(r(c, "wrong_step") >= rounds, "{name} future steps counted wrong_step: {c:?}");
    }
    // wind-node and controller-node counted the bad plant states in their own status.
    for node in ["wind-node", "controller-node"] {
        let ok = poll(Duration::from_secs(5), || {
            w.node(node).and_then(|s| s.inputs.into_iter().find(|i| i.topic == "plant/state")).is_some_and(|i| {
                i.rejected.get("malformed").copied().unwrap_or(0) >= 5 * rounds
                    && i.rejected.get("wrong_schema").copied().unwrap_or(0) >= 4 * rounds
                    // 10 MB puts use congestion control Drop: the router may drop some on the way to a
                    // client (never to sim-server, which is the router); at least one arrives and is rejected.
                    && i.rejected.get("too_large").copied().unwrap_or(0) >= 1
            })
        });
        assert!(ok, "{node} counts rejected plant states: {:?}", w.node(node).map(|s| s.inputs));
    }
    // One log line per kind: the flood of wrong steps is logged once (then every 10 s with a count).
    let log = run.server.log();
    let flood_lines = log.matches("rejected input").count();
    assert!(flood_lines < 40, "rejections are rate-limited in the log ({flood_lines} lines)\n{}", faults::tail(&log));
    assert!(
        log.matches("(wrong_step)").count() <= 4,
        "wrong_step logged once per topic (+ at most one rate-limited repeat)"
    );

    assert!(common::control(&session, &topics, "stop").await.ok);
    let exit = run.server.wait_exit(Duration::from_secs(15)).unwrap_or_else(|| panic!("no exit\n{}", run.logs()));
    assert!(exit.success(), "{}", run.logs());
    for (name, p) in
        [("wind-node", &mut run.wind), ("controller-node", &mut run.controller), ("recorder", &mut run.recorder)]
    {
        let e = p.wait_exit(Duration::from_secs(15)).unwrap_or_else(|| panic!("{name} did not exit with the run"));
        assert!(e.success(), "{name} survived the bad input and exited cleanly: {e:?}\n{}", faults::tail(&p.log()));
    }
    // The only invalid plant states seen are this test's own garbage (delivered to its own subscriber).
    let garbage_states = plan[2].1.len() as u64 * rounds;
    let invalid = w.invalid.load(std::sync::atomic::Ordering::Relaxed);
    assert!(
        invalid <= garbage_states,
        "{invalid} invalid plant states, {garbage_states} of them ours: the server published bad ones"
    );
    let (states, complete) = recorded_states(&run.mcap, &topics).expect("recording");
    assert!(complete, "recording closed properly");
    let lost = seq_lost(&states);
    assert_eq!(lost, 0, "no recorded plant state lost");
    let total: u64 = tried.values().sum();
    let rejected_nodes: u64 = ["wind-node", "controller-node"]
        .iter()
        .filter_map(|n| w.node(n))
        .flat_map(|s| s.inputs)
        .map(|i| i.rejected.values().sum::<u64>())
        .sum();
    let rejected_server: u64 = [&cmd, &wind].iter().map(|c| c.rejected.values().sum::<u64>() + c.stale).sum();
    println!("bad inputs tried: {tried:#?}");
    faults::report(
        "faults_inputs",
        &[
            ("bad inputs tried", total),
            ("bad inputs rejected by sim-server (counted, incl. stale)", rejected_server),
            ("bad inputs rejected by wind-node and controller-node (counted)", rejected_nodes),
            ("processes crashed", 0),
            ("nan states", 0),
            ("recorded plant states lost", lost),
        ],
        started.elapsed(),
    );
}

/// Issue #14 item 8: one plant state that is not the server's — a copy of a real one, its `seq` kept, with
/// step 10⁹ — published into a lockstep run. The nodes answer it, sim-server refuses those answers
/// (`wrong_step`: not the step it is at), the run goes on to its end by itself, the recording holds every state of
/// the run and the foreign one (it keeps what it received), and its gap report counts a second sequence
/// (one restart), not the 200 "lost" states the single-sequence counter made of it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_foreign_plant_state_far_in_the_future_neither_ends_nor_spoils_the_run() {
    let duration = 20.0;
    let mut run = Run::start("future-state", sets("lockstep", duration, &[]));
    let session = run.net.session().await;
    let topics = run.net.topics();
    let w = Watch::new(&session, &topics).await;
    // The latest real state, kept by a callback (a subscriber that is not drained would stall the lockstep
    // run: sim-server's data topics block on a full queue, docs/RELIABILITY.md).
    let latest = std::sync::Arc::new(std::sync::Mutex::new(None::<PlantState>));
    let keep = latest.clone();
    let _sub = session
        .declare_subscriber(topics.plant_state())
        .callback(move |s| {
            if let Ok(p) = hmc_messages::decode::<PlantState>(&s.payload().to_bytes()) {
                if let Ok(mut g) = keep.lock() {
                    *g = Some(p);
                }
            }
        })
        .await
        .expect("subscribe plant/state");
    assert!(poll(Duration::from_secs(40), || w.count() > 300), "lockstep stepping\n{}", run.logs());
    // A real state, received now; sent again later with its own seq and a step far ahead.
    let real: PlantState = latest.lock().ok().and_then(|g| g.clone()).expect("a plant state");
    assert!(advances(&w, 200, Duration::from_secs(30)), "stepping on\n{}", run.logs());
    let foreign = PlantState { step: 1_000_000_000, ..real.clone() };
    session.put(topics.plant_state(), hmc_messages::encode(&foreign)).await.expect("put");

    let exit = run.server.wait_exit(Duration::from_secs(90)).unwrap_or_else(|| panic!("no exit\n{}", run.logs()));
    assert!(exit.success(), "the run finished\n{}", run.logs());
    for (name, p) in
        [("wind-node", &mut run.wind), ("controller-node", &mut run.controller), ("recorder", &mut run.recorder)]
    {
        let e = p.wait_exit(Duration::from_secs(15)).unwrap_or_else(|| panic!("{name} did not exit with the run"));
        assert!(e.success(), "{name} exited cleanly: {e:?}\n{}", faults::tail(&p.log()));
    }
    assert_eq!(w.status().map(|s| s.state), Some(hmc_messages::RunState::Finished), "{}", run.logs());
    for topic in ["controller/command", "wind/loads"] {
        let c = w.input(topic).unwrap_or_else(|| panic!("{topic} counters"));
        assert!(c.rejected.get("wrong_step").copied().unwrap_or(0) >= 1, "{topic}: the answers to it refused: {c:?}");
    }

    let (states, complete) = recorded_states(&run.mcap, &topics).expect("recording");
    assert!(complete, "recording closed properly");
    let mut steps: Vec<u64> = states.iter().map(|s| s.1).filter(|&k| k != foreign.step).collect();
    steps.sort_unstable();
    let last = *steps.last().expect("states");
    let expected_last = (duration / 0.01_f64).round() as u64;
    assert_eq!(last, expected_last, "the recording reaches the end of the run (step {expected_last})");
    assert_eq!(steps, (0..=last).collect::<Vec<_>>(), "every state of the run recorded once");
    assert_eq!(states.iter().filter(|s| s.1 == foreign.step).count(), 1, "the foreign state is recorded too");
    let rec = hmc_recordings::Recording::open(&run.mcap).expect("open");
    let gaps = rec.metadata.get(hmc_recordings::read::meta::GAPS).expect("gap report");
    let plant = gaps.get("plant/state").expect("plant/state in the gap report");
    assert!(plant.contains(" lost=0 ") && plant.contains("restarts=1"), "plant/state gaps: {plant}");
}
