//! The live bridge against a loopback Zenoh router this test owns, with plant states published by the
//! test itself (the same JSON sim-server publishes) — and, in the second test, the real recorder.

use std::time::Duration;

use hmc_bus::{Mode, ZenohArgs};
use hmc_live_bridge::client::{FoxgloveClient, ServerEvent};
use hmc_live_bridge::scene as viz;
use hmc_live_bridge::{start, BridgeArgs};
use hmc_messages::foxglove::{foxglove_schema_json, FRAME_TRANSFORMS_SCHEMA, SCENE_UPDATE_SCHEMA};

use crate::foxglove_schema;
use hmc_messages::{BodyState, PlantState, RunState, Status, Topics, SCHEMA_VERSION};

use hmc_test_kit::free_port;

async fn router(port: u16) -> zenoh::Session {
    let args = ZenohArgs {
        endpoint: format!("tcp/127.0.0.1:{port}"),
        mode: None,
        zenoh_config: None,
        run: None,
        prefix: None,
    };
    hmc_bus::open_session(&args, Mode::Router).await.expect("router session")
}

/// A plant state of step k (exchange interval 0.01 s), the blade swinging a little about z.
fn state(k: u64) -> PlantState {
    let t = k as f64 * 0.01;
    let yaw = 0.02 * (0.5 * t).sin();
    let q = [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()];
    let body = |p: [f64; 3], q: [f64; 4]| BodyState {
        position: p,
        quaternion: q,
        euler: [0.0, 0.0, 0.0],
        ..Default::default()
    };
    let mut s = PlantState {
        schema_version: SCHEMA_VERSION,
        seq: k,
        step: k,
        sim_time: t,
        configuration: "hmc".into(),
        ..Default::default()
    };
    let id = [1.0, 0.0, 0.0, 0.0];
    s.bodies.crane_tip = body([41.87, 0.0, 193.34], id);
    s.bodies.lower_block = body([41.87, 0.0, 159.45], id);
    s.bodies.blade = body([41.87 + 0.01 * t, 0.0, 150.0], q);
    s.bodies.xy_counterweight = body([41.87, 0.0, 154.73], id);
    s.bodies.cog_counterweight = body([41.87, 0.0, 157.09], id);
    s.bodies.blade.euler = [0.0, 0.0, yaw];
    s.blade_root.position = [41.87 + 28.62 * yaw.sin(), -28.62 * yaw.cos(), 150.0];
    s.blade_root.target = [41.87, -28.62, 150.0];
    s.blade_root.radial_error = (28.62 * yaw.sin()).abs();
    s.lines.tuggers = [40e3, 40e3];
    s
}

fn bridge_args(zport: u16, run: &str) -> BridgeArgs {
    let mut a = BridgeArgs::new(&format!("tcp/127.0.0.1:{zport}"), run, 0);
    a.scenario_timeout = 0.2; // nobody answers get_scenario here: use the default scenario quickly
    a
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_viewer_gets_the_channels_with_their_schemas_and_the_published_states() {
    let zport = free_port();
    let hub = router(zport).await;
    let topics = Topics::for_run("live1");
    let mut args = bridge_args(zport, "live1");
    args.viz_interval = 0.0; // a scene for every state
    args.scene_rate = 0.0; // and every one of them to the viewer (no display-rate limit)
    args.forward_rate = 0.0; // every state to the viewer
    let bridge = start(args).await.expect("bridge starts");

    // Publish until the bridge has advertised the state and scene channels to a connected viewer.
    let mut viewer = FoxgloveClient::connect(bridge.port).await.expect("viewer connects");
    assert_eq!(viewer.subprotocol.as_deref(), Some("foxglove.sdk.v1"));
    let state_key = topics.plant_state();
    let mut k = 0u64;
    let mut published = std::collections::BTreeMap::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
    while !(viewer.channels.values().any(|c| c.topic == state_key)
        && viewer.channels.values().any(|c| c.topic == topics.viz("scene")))
    {
        assert!(tokio::time::Instant::now() < deadline, "channels not advertised; saw {:?}", viewer.channels);
        let s = state(k);
        let bytes = hmc_messages::encode(&s);
        hub.put(&state_key, bytes.clone()).await.expect("put");
        published.insert(k, bytes);
        k += 1;
        while let Ok(_ev) = viewer.next_event(Duration::from_millis(20)).await {}
    }
    let ch = viewer.wait_for_channel(&state_key, Duration::from_secs(1)).await.expect("state channel");
    assert_eq!(ch.encoding, "json");
    assert_eq!(ch.schema_name, "PlantState");
    assert_eq!(ch.schema_encoding, "jsonschema");
    assert_eq!(Some(ch.schema.clone()), hmc_messages::schema_json("PlantState"), "same schema as the recordings");
    for (key, name) in [(topics.viz("tf"), FRAME_TRANSFORMS_SCHEMA), (topics.viz("scene"), SCENE_UPDATE_SCHEMA)] {
        let c = viewer.wait_for_channel(&key, Duration::from_secs(5)).await.expect("viz channel");
        assert_eq!(c.schema_name, name);
        assert_eq!(Some(c.schema.as_str()), foxglove_schema_json(name));
    }
    let scene_ch = viewer.wait_for_channel(&topics.viz("scene"), Duration::from_secs(1)).await.expect("scene");

    viewer.subscribe(1, ch.id).await.expect("subscribe state");
    viewer.subscribe(2, scene_ch.id).await.expect("subscribe scene");
    // Give the subscription a moment to reach the server, then publish fresh states.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let first_new = k;
    for _ in 0..50 {
        let bytes = hmc_messages::encode(&state(k));
        hub.put(&state_key, bytes.clone()).await.expect("put");
        published.insert(k, bytes);
        k += 1;
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    let (mut states, mut scenes, mut times) = (0, 0, 0);
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    while states < 50 || scenes < 10 {
        assert!(tokio::time::Instant::now() < deadline, "got {states} states, {scenes} scenes");
        match viewer.next_event(Duration::from_secs(5)).await.expect("event") {
            ServerEvent::Message { subscription: 1, log_time, payload } => {
                let got: PlantState = hmc_messages::decode(&payload).expect("state decodes");
                // Byte for byte what was published on Zenoh.
                assert_eq!(Some(&payload), published.get(&got.step), "step {}", got.step);
                // Logged at the simulation time, not the wall time.
                assert_eq!(log_time, viz::sim_time_nanos(got.sim_time));
                if got.step >= first_new {
                    states += 1;
                }
            }
            ServerEvent::Message { subscription: 2, payload, log_time } => {
                let v: serde_json::Value = serde_json::from_slice(&payload).expect("scene JSON");
                foxglove_schema::validate_foxglove(SCENE_UPDATE_SCHEMA, &v).expect("scene valid");
                assert!(log_time < 1_000_000_000_000, "sim time (s since 0), not wall time: {log_time}");
                scenes += 1;
            }
            ServerEvent::Time(_) => times += 1,
            _ => {}
        }
    }
    assert!(times > 0, "the server broadcasts the simulation time");
    viewer.close().await;
    let summary = bridge.stop().await.expect("bridge stops cleanly");
    assert_eq!(summary.dropped, 0);
    assert!(summary.scenes >= k - 1, "{summary:?}");
    hub.close().await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn recorded_scene_and_transforms_validate_against_the_foxglove_schemas() {
    let zport = free_port();
    let hub = router(zport).await;
    let run = "live2";
    let topics = Topics::for_run(run);
    let dir = std::env::temp_dir().join(format!("hmc-live-bridge-test-{}", std::process::id()));
    let out = dir.join("live2.mcap");

    // The real recorder, in this process.
    let rec_args = {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct P {
            #[command(flatten)]
            a: hmc_recordings::RecordArgs,
        }
        let mut a = P::parse_from(["recorder", "--run", run, "--scenario-timeout", "0.2", "--drain", "0.5"]).a;
        a.common.zenoh.endpoint = format!("tcp/127.0.0.1:{zport}");
        a.output = Some(out.clone());
        a
    };
    let recorder = tokio::spawn(hmc_recordings::record_run(rec_args));
    let mut bargs = bridge_args(zport, run);
    bargs.exit_with_run = true;
    let bridge = start(bargs).await.expect("bridge starts");
    // Let both subscriptions propagate through the router.
    tokio::time::sleep(Duration::from_millis(800)).await;

    let n = 100u64;
    for k in 0..n {
        hub.put(topics.plant_state(), hmc_messages::encode(&state(k))).await.expect("put");
        tokio::time::sleep(Duration::from_millis(3)).await;
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let status = Status {
        schema_version: SCHEMA_VERSION,
        state: RunState::Finished,
        step: n,
        sim_time: n as f64 * 0.01,
        ..Default::default()
    };
    hub.put(topics.status(), hmc_messages::encode(&status)).await.expect("put status");

    let summary = tokio::time::timeout(Duration::from_secs(20), bridge.wait())
        .await
        .expect("bridge exits with the run")
        .expect("ok");
    // Default scene interval 0.05 s of sim time: states at k·0.01 s give a scene at k = 0, 5, …, 95.
    assert_eq!(hmc_live_bridge::DEFAULT_VIZ_INTERVAL, 0.05);
    let scenes = n / 5;
    assert_eq!(summary.scenes, scenes);
    let rec = tokio::time::timeout(Duration::from_secs(20), recorder)
        .await
        .expect("recorder ends")
        .expect("join")
        .expect("recorded");
    assert!(rec.messages > 0);

    // Read the MCAP directly: the viz channels carry the vendored Foxglove schemas, every message validates.
    let bytes = std::fs::read(&out).expect("read mcap");
    let (mut tf, mut scene) = (0u64, 0u64);
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        let (kind, count) = if m.channel.topic == topics.viz("tf") {
            (FRAME_TRANSFORMS_SCHEMA, &mut tf)
        } else if m.channel.topic == topics.viz("scene") {
            (SCENE_UPDATE_SCHEMA, &mut scene)
        } else {
            continue;
        };
        let schema = m.channel.schema.as_ref().expect("viz channel has a schema");
        assert_eq!(schema.name, kind);
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(std::str::from_utf8(&schema.data).ok(), foxglove_schema_json(kind));
        assert_eq!(m.channel.message_encoding, "json");
        let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
        foxglove_schema::validate_foxglove(kind, &v).unwrap_or_else(|e| panic!("{kind} invalid: {e}"));
        *count += 1;
    }
    // Every scene is one transform and one scene message, all recorded (loopback, no loss expected).
    assert_eq!((tf, scene), (scenes, scenes));
    let _ = std::fs::remove_dir_all(&dir);
    hub.close().await.expect("close");
}

/// Both names of the Foxglove WebSocket subprotocol are accepted: `foxglove.sdk.v1` (the Foxglove SDK and
/// app) and `foxglove.websocket.v1` (`@foxglove/ws-protocol` 0.8, Lichtblick ≤ 1.21). Each viewer gets its
/// own offer back, the server info, the advertised channels and the published states; an unknown offer is
/// still refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_viewer_offering_either_subprotocol_name_is_served() {
    let zport = free_port();
    let hub = router(zport).await;
    let topics = Topics::for_run("live-subprotocols");
    let mut args = bridge_args(zport, "live-subprotocols");
    args.forward_rate = 0.0; // every state to the viewers
    let bridge = start(args).await.expect("bridge starts");
    let state_key = topics.plant_state();
    for (i, offer) in hmc_live_bridge::front::ACCEPTED_SUBPROTOCOLS.into_iter().enumerate() {
        let mut viewer =
            FoxgloveClient::connect_with(bridge.port, offer).await.unwrap_or_else(|e| panic!("{offer}: {e:#}"));
        assert_eq!(viewer.subprotocol.as_deref(), Some(offer), "the server selects the client's own offer");
        let info = viewer.next_event(Duration::from_secs(5)).await.expect("first message");
        match &info {
            ServerEvent::Json(v) => assert_eq!(v["op"], "serverInfo", "{offer}: {v}"),
            other => panic!("{offer}: expected serverInfo, got {other:?}"),
        }
        let ch = viewer.wait_for_channel(&state_key, Duration::from_secs(5)).await.expect("state channel advertised");
        assert_eq!(ch.schema_name, "PlantState");
        viewer.subscribe(1, ch.id).await.expect("subscribe");
        tokio::time::sleep(Duration::from_millis(200)).await;
        let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
        let mut got = None;
        let mut k = 1000 * (i as u64 + 1);
        while got.is_none() {
            assert!(tokio::time::Instant::now() < deadline, "{offer}: no plant state served");
            hub.put(&state_key, hmc_messages::encode(&state(k))).await.expect("put");
            k += 1;
            while let Ok(ev) = viewer.next_event(Duration::from_millis(50)).await {
                if let ServerEvent::Message { subscription: 1, payload, .. } = ev {
                    got = Some(hmc_messages::decode::<PlantState>(&payload).expect("state decodes"));
                    break;
                }
            }
        }
        assert!(got.is_some_and(|s| s.step >= 1000 * (i as u64 + 1)), "{offer}");
        viewer.close().await;
    }
    let refused = FoxgloveClient::connect_with(bridge.port, "some.other.protocol").await;
    assert!(refused.is_err(), "an unknown subprotocol is refused");
    bridge.stop().await.expect("bridge stops cleanly");
    hub.close().await.expect("close");
}
