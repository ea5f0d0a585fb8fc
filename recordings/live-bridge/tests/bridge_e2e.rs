//! End to end with the real nodes: sim-server (plant), wind-node, controller-node and the recorder run as
//! tasks of this test process, talking over a loopback Zenoh router exactly as the separate processes do;
//! the live bridge serves the run, a Foxglove WebSocket client connects during the run, subscribes to the
//! plant state and must get exactly the payloads sim-server published (compared with the recording).

use std::collections::BTreeMap;
use std::time::Duration;

use hmc_live_bridge::client::{FoxgloveClient, ServerEvent};
use hmc_live_bridge::scene as viz;
use hmc_live_bridge::{start, BridgeArgs};
use hmc_messages::foxglove::{FRAME_TRANSFORMS_SCHEMA, SCENE_UPDATE_SCHEMA};

use crate::foxglove_schema;
use hmc_messages::{PlantState, Topics};

fn parse<T: clap::Args>(argv: &[String]) -> T {
    #[derive(clap::Parser)]
    struct P<A: clap::Args> {
        #[command(flatten)]
        a: A,
    }
    <P<T> as clap::Parser>::parse_from(std::iter::once("node".to_string()).chain(argv.iter().cloned())).a
}

use hmc_test_kit::free_port;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_viewer_during_a_real_run_gets_what_sim_server_published() {
    let zport = free_port();
    let run = format!("e2e{zport}");
    let topics = Topics::for_run(&run);
    // 3 s of sim time in lockstep: 300 exchanges, a second or two of wall time.
    let common: Vec<String> = ["--endpoint", &format!("tcp/127.0.0.1:{zport}"), "--run", &run, "--log", "warn"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let with = |extra: &[&str]| common.iter().cloned().chain(extra.iter().map(|s| s.to_string())).collect::<Vec<_>>();
    let dir = std::env::temp_dir().join(format!("hmc-live-e2e-{}", std::process::id()));
    let out = dir.join("e2e.mcap");

    // The server waits for the recorder and the bridge before stepping.
    let server_args: hmc_sim_server::SimServerArgs =
        parse(&with(&["--set", "run.duration=3", "--require", "recorder", "--require", "live-bridge", "--wait-start"]));
    let server = tokio::spawn(hmc_sim_server::run(server_args));
    tokio::time::sleep(Duration::from_millis(300)).await;
    let wind = tokio::spawn(hmc_wind_node::run(parse(&with(&[]))));
    let ctl = tokio::spawn(hmc_controller_node::run(parse(&with(&[]))));
    let mut rec_args: hmc_recordings::RecordArgs = parse(&with(&["--drain", "0.5"]));
    rec_args.output = Some(out.clone());
    let recorder = tokio::spawn(hmc_recordings::record_run(rec_args));

    let mut bargs: BridgeArgs = parse(&with(&["--port", "0", "--exit-with-run"]));
    bargs.port = 0;
    bargs.forward_rate = 0.0; // every plant state to the viewer (the default is a 30 Hz display rate)
    let bridge = start(bargs).await.expect("bridge starts");
    let mut viewer = FoxgloveClient::connect(bridge.port).await.expect("viewer connects");
    let state_ch =
        viewer.wait_for_channel(&topics.plant_state(), Duration::from_secs(30)).await.expect("state channel");
    assert_eq!(state_ch.schema_name, "PlantState");
    assert_eq!(Some(state_ch.schema.clone()), hmc_messages::schema_json("PlantState"));
    viewer.subscribe(1, state_ch.id).await.expect("subscribe");
    tokio::time::sleep(Duration::from_millis(200)).await;
    // Now start the run (sim-server was started with --wait-start).
    let session = hmc_bus::open_session(&parse::<hmc_bus::CommonArgs>(&common).zenoh, hmc_bus::Mode::Client)
        .await
        .expect("session");
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    loop {
        let replies = session
            .get(topics.control())
            .payload(hmc_messages::encode(&hmc_messages::ControlRequest::Start))
            .timeout(Duration::from_secs(2))
            .await
            .expect("query");
        let ok = match replies.recv_async().await {
            Ok(r) => r
                .result()
                .ok()
                .and_then(|s| hmc_messages::decode::<hmc_messages::ControlReply>(&s.payload().to_bytes()).ok())
                .is_some_and(|r| r.ok),
            Err(_) => false,
        };
        if ok {
            break;
        }
        assert!(tokio::time::Instant::now() < deadline, "sim-server did not accept start");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    let mut got: BTreeMap<u64, (u64, Vec<u8>)> = BTreeMap::new();
    let mut advertised_viz = false;
    loop {
        match viewer.next_event(Duration::from_secs(20)).await {
            Ok(ServerEvent::Message { subscription: 1, log_time, payload }) => {
                let s: PlantState = hmc_messages::decode(&payload).expect("state decodes");
                got.insert(s.step, (log_time, payload));
            }
            Ok(_) => {}
            Err(_) => break, // the bridge exited with the run and closed the connection
        }
        if !advertised_viz {
            advertised_viz = [FRAME_TRANSFORMS_SCHEMA, SCENE_UPDATE_SCHEMA]
                .iter()
                .all(|n| viewer.channels.values().any(|c| c.schema_name == *n));
        }
    }
    let summary = tokio::time::timeout(Duration::from_secs(30), bridge.wait()).await.expect("bridge ends").expect("ok");
    tokio::time::timeout(Duration::from_secs(30), server).await.expect("server ends").expect("join").expect("run ok");
    let _ = tokio::time::timeout(Duration::from_secs(10), wind).await;
    let _ = tokio::time::timeout(Duration::from_secs(10), ctl).await;
    let rec = tokio::time::timeout(Duration::from_secs(30), recorder)
        .await
        .expect("recorder ends")
        .expect("join")
        .expect("ok");
    assert!(rec.messages > 0);
    assert!(advertised_viz, "scene channels advertised with their Foxglove schemas");
    assert_eq!(summary.dropped, 0, "{summary:?}");

    // What sim-server published, as recorded: every state the viewer got is byte-identical to it, stamped
    // with its simulation time.
    let bytes = std::fs::read(&out).expect("read mcap");
    let mut published: BTreeMap<u64, Vec<u8>> = BTreeMap::new();
    let (mut tf, mut scene) = (0, 0);
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        if m.channel.topic == topics.plant_state() {
            let s: PlantState = hmc_messages::decode(&m.data).expect("recorded state");
            published.insert(s.step, m.data.to_vec());
        } else if m.channel.topic == topics.viz("tf") || m.channel.topic == topics.viz("scene") {
            let kind = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
            let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
            foxglove_schema::validate_foxglove(&kind, &v).unwrap_or_else(|e| panic!("{kind}: {e}"));
            if kind == FRAME_TRANSFORMS_SCHEMA {
                tf += 1
            } else {
                scene += 1
            }
        }
    }
    assert_eq!(published.len(), 301, "steps 0..=300 recorded");
    // Loopback, a viewer that reads at once, a backlog of thousands: nothing is dropped.
    assert_eq!(got.len(), 301, "the viewer got {} of 301 states", got.len());
    for (step, (log_time, payload)) in &got {
        assert_eq!(Some(payload), published.get(step), "step {step} differs from what sim-server published");
        let s: PlantState = hmc_messages::decode(payload).expect("decodes");
        assert_eq!(*log_time, viz::sim_time_nanos(s.sim_time));
    }
    // A scene every 0.05 s of sim time over 0..=3 s: 61 of each, all recorded with their Foxglove schemas.
    assert_eq!((tf, scene), (61, 61));
    let _ = std::fs::remove_dir_all(&dir);
}
