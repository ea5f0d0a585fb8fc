//! `hmc run --live`: the launcher starts every node as a separate process and the recorder with its live view;
//! a Foxglove WebSocket client (subprotocol `foxglove.sdk.v1`) connects during the run, sees the advertised
//! channels (plant state and the 3D scene, with their schemas), subscribes, and gets plant states that are
//! byte for byte what the recording holds, stamped with their simulation time. The recorded scene and
//! transforms validate against Foxglove's schemas.
//!
//! Real-time pacing, 3 s of sim time, so the client has the whole run to connect (≈ 5–8 s of wall time).

use std::collections::BTreeMap;
use std::io::Read;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use hmc_live_bridge::client::{FoxgloveClient, ServerEvent};
use hmc_live_bridge::scene as viz;
use hmc_messages::foxglove::{FRAME_TRANSFORMS_SCHEMA, SCENE_UPDATE_SCHEMA};

#[path = "../recordings/live-bridge/tests/support/foxglove_schema.rs"]
mod foxglove_schema;
use hmc_messages::{PlantState, Topics};

use hmc_test_kit::free_port;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hmc_run_live_serves_the_run_to_a_foxglove_client() {
    let live_port = free_port();
    let run = format!("liverun{live_port}");
    let topics = Topics::for_run(&run);
    let dir = std::env::temp_dir().join(format!("hmc-live-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let out = dir.join("live.mcap");
    let sim_duration = 3.0;
    let mut child = Command::new(env!("CARGO_BIN_EXE_hmc"))
        .args(["run", "--live", "--live-port", &live_port.to_string(), "--run-id", &run, "--no-progress", "-o"])
        .arg(&out)
        .args(["--set", &format!("run.duration={sim_duration}"), "--set", "run.pacing=\"real_time\""])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start hmc run --live");
    let stderr = Arc::new(Mutex::new(String::new()));
    let reader = {
        let mut pipe = child.stderr.take().expect("stderr");
        let stderr = stderr.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = pipe.read(&mut buf) {
                if n == 0 {
                    break;
                }
                if let Ok(mut s) = stderr.lock() {
                    s.push_str(&String::from_utf8_lossy(&buf[..n]));
                }
            }
        })
    };
    let mut guard = hmc_test_kit::process::Guard(vec![child]);

    // Connect as soon as the recorder's server listens (it binds before the run starts).
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    let mut viewer = loop {
        match FoxgloveClient::connect(live_port).await {
            Ok(c) => break c,
            Err(e) => {
                assert!(tokio::time::Instant::now() < deadline, "no live view on port {live_port}: {e:#}");
                assert!(
                    matches!(guard.0[0].try_wait(), Ok(None)),
                    "hmc run exited early: {}",
                    stderr.lock().map(|s| s.clone()).unwrap_or_default()
                );
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
    };
    assert_eq!(viewer.subprotocol.as_deref(), Some("foxglove.sdk.v1"));
    let state_ch =
        viewer.wait_for_channel(&topics.plant_state(), Duration::from_secs(10)).await.expect("state channel");
    assert_eq!(state_ch.schema_name, "PlantState");
    assert_eq!(state_ch.schema_encoding, "jsonschema");
    assert_eq!(Some(state_ch.schema.clone()), hmc_messages::schema_json("PlantState"), "same schema as the recording");
    let scene_ch = viewer.wait_for_channel(&topics.viz("scene"), Duration::from_secs(10)).await.expect("scene channel");
    assert_eq!(scene_ch.schema_name, SCENE_UPDATE_SCHEMA);
    let tf_ch = viewer.wait_for_channel(&topics.viz("tf"), Duration::from_secs(10)).await.expect("tf channel");
    assert_eq!(tf_ch.schema_name, FRAME_TRANSFORMS_SCHEMA);
    viewer.subscribe(1, state_ch.id).await.expect("subscribe state");
    viewer.subscribe(2, scene_ch.id).await.expect("subscribe scene");

    let mut got: BTreeMap<u64, (u64, Vec<u8>)> = BTreeMap::new();
    let mut scenes = 0u64;
    let mut times = 0u64;
    let end = tokio::time::Instant::now() + Duration::from_secs(60);
    while tokio::time::Instant::now() < end {
        match viewer.next_event(Duration::from_secs(15)).await {
            Ok(ServerEvent::Message { subscription: 1, log_time, payload }) => {
                let s: PlantState = hmc_messages::decode(&payload).expect("state decodes");
                got.insert(s.step, (log_time, payload));
            }
            Ok(ServerEvent::Message { subscription: 2, payload, .. }) => {
                let v: serde_json::Value = serde_json::from_slice(&payload).expect("scene JSON");
                foxglove_schema::validate_foxglove(SCENE_UPDATE_SCHEMA, &v).expect("live scene valid");
                scenes += 1;
            }
            Ok(ServerEvent::Time(_)) => times += 1,
            Ok(_) => {}
            Err(_) => break, // the recorder closed the server at the end of the run
        }
    }
    let status = tokio::task::spawn_blocking(move || {
        let s = guard.0[0].wait();
        (s, guard)
    })
    .await
    .expect("join");
    let _ = reader.join();
    let err = stderr.lock().map(|s| s.clone()).unwrap_or_default();
    assert!(status.0.as_ref().is_ok_and(|s| s.success()), "hmc run --live failed: {:?}\n{err}", status.0);
    assert!(err.contains(&format!("ws://127.0.0.1:{live_port}")), "the launcher prints the address to open:\n{err}");

    // What sim-server published, as recorded.
    let bytes = std::fs::read(&out).expect("read the recording");
    let mut recorded: BTreeMap<u64, Vec<u8>> = BTreeMap::new();
    let (mut tf, mut scene) = (0u64, 0u64);
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        if m.channel.topic == topics.plant_state() {
            let s: PlantState = hmc_messages::decode(&m.data).expect("recorded state");
            recorded.insert(s.step, m.data.to_vec());
        } else if m.channel.topic == topics.viz("tf") || m.channel.topic == topics.viz("scene") {
            let kind = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
            let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
            foxglove_schema::validate_foxglove(&kind, &v).unwrap_or_else(|e| panic!("recorded {kind} invalid: {e}"));
            if kind == FRAME_TRANSFORMS_SCHEMA {
                tf += 1
            } else {
                scene += 1
            }
        }
    }
    // 100 Hz exchanges over 3 s: steps 0..=300.
    assert_eq!(recorded.len(), 301, "steps 0..=300 recorded");
    // The viewer gets the plant states at the display rate (30 Hz of wall time per topic, the default of
    // --live-rate) of the 100 Hz run: ≈ 90 over the 3 s if it subscribed before the run started (real-time
    // pacing, the nodes take a moment to start). At least 1 s of them; at most 30 Hz × 5 s (the wall
    // duration of the run has a margin for a loaded machine; the throttle never exceeds its rate on average).
    assert!((30..=150).contains(&got.len()), "the viewer got {} states", got.len());
    for (step, (log_time, payload)) in &got {
        assert_eq!(Some(payload), recorded.get(step), "step {step} differs from the recording");
        let s: PlantState = hmc_messages::decode(payload).expect("decodes");
        assert_eq!(*log_time, viz::sim_time_nanos(s.sim_time), "logged at sim time");
    }
    assert!(scenes > 0, "the viewer got the 3D scene");
    assert!(times > 0, "the server broadcasts the sim time");
    // The recorded scene is on the recorder's sim-time grid of 0.1 s: t = 0, 0.1, …, 3.0 → 31 of each.
    assert_eq!(hmc_live_bridge::DEFAULT_RECORDED_VIZ_INTERVAL, 0.1);
    assert_eq!((tf, scene), (31, 31), "recorded transforms and scenes");
    let _ = std::fs::remove_dir_all(&dir);
}
