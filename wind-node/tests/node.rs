//! The `wind-node` binary on a loopback Zenoh router: answers a plant state with loads for the same step,
//! exits when the run finishes, and fails clearly on a missing TurbSim file.

use std::process::{Command, Stdio};
use std::time::Duration;

use hmc_bus::{Mode, ZenohArgs};
use hmc_messages::{HubWind, NodeStatus, PlantState, RunState, Status, Topics, WindLoads, SCHEMA_VERSION};

use hmc_test_kit::free_port;

fn wait_exit(child: &mut std::process::Child, timeout: Duration) -> Option<std::process::ExitStatus> {
    let start = std::time::Instant::now();
    while start.elapsed() < timeout {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn answers_a_plant_state_with_loads_for_the_same_step_and_exits_with_the_run() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let args =
        ZenohArgs { endpoint: endpoint.clone(), mode: Some(Mode::Router), zenoh_config: None, run: None, prefix: None };
    let router = zenoh::open(hmc_bus::zenoh_config(&args, Mode::Router).expect("config")).await.expect("router");
    let topics = Topics::for_run("windtest");
    let loads_sub = router.declare_subscriber(topics.wind_loads()).await.expect("sub");
    let hub_sub = router.declare_subscriber(topics.hub_wind()).await.expect("sub");
    let status_sub = router.declare_subscriber(topics.node_status("wind-node")).await.expect("sub");
    let alive = router.liveliness().declare_subscriber(topics.alive("wind-node")).await.expect("liveliness sub");

    let mut child = Command::new(env!("CARGO_BIN_EXE_wind-node"))
        .args(["--endpoint", &endpoint, "--run", "windtest", "--set", "wind.model=\"steady\"", "--log", "warn"])
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn wind-node");

    // Ready when its liveliness token appears (the field is built before it is declared).
    tokio::time::timeout(Duration::from_secs(30), alive.recv_async())
        .await
        .expect("wind-node alive in 30 s")
        .expect("token");
    // Let the node's subscription on plant/state propagate to the router.
    tokio::time::sleep(Duration::from_millis(300)).await;

    let mut state = PlantState {
        schema_version: SCHEMA_VERSION,
        step: 42,
        seq: 42,
        sim_time: 0.42,
        configuration: "hmc".into(),
        ..Default::default()
    };
    state.bodies.blade.position = [41.87, 0.0, 150.0];
    state.bodies.blade.quaternion = [1.0, 0.0, 0.0, 0.0];
    state.bodies.lower_block.quaternion = [1.0, 0.0, 0.0, 0.0];
    for q in [
        &mut state.bodies.crane_tip.quaternion,
        &mut state.bodies.xy_counterweight.quaternion,
        &mut state.bodies.cog_counterweight.quaternion,
    ] {
        *q = [1.0, 0.0, 0.0, 0.0];
    }
    router.put(topics.plant_state(), b"garbage".to_vec()).await.expect("put garbage");
    router.put(topics.plant_state(), hmc_messages::encode(&state)).await.expect("put state");

    let sample = tokio::time::timeout(Duration::from_secs(10), loads_sub.recv_async())
        .await
        .expect("loads in 10 s")
        .expect("sample");
    let loads: WindLoads = hmc_messages::decode(&sample.payload().to_bytes()).expect("valid WindLoads");
    assert_eq!(loads.step, 42);
    assert_eq!(loads.seq, 0, "the node's own sequence starts at 0");
    assert_eq!(loads.hub_wind, [15.0, 0.0, 0.0]);
    // Steady 15 m/s on the blade at β₀ = 7°: downwind drag and upward lift (see the hmc-wind aero tests).
    assert!(loads.force[0] > 0.0 && loads.force[2] > 0.0, "{:?}", loads.force);
    assert!(loads.vanes.is_none());
    let hub = tokio::time::timeout(Duration::from_secs(10), hub_sub.recv_async())
        .await
        .expect("hub in 10 s")
        .expect("sample");
    let hub: HubWind = hmc_messages::decode(&hub.payload().to_bytes()).expect("valid HubWind");
    assert_eq!((hub.step, hub.speed), (42, 15.0));

    // The run finishes: the node exits cleanly.
    let status = Status { schema_version: SCHEMA_VERSION, state: RunState::Finished, ..Default::default() };
    let mut exited = None;
    for _ in 0..20 {
        router.put(topics.status(), hmc_messages::encode(&status)).await.expect("put status");
        if let Some(s) = wait_exit(&mut child, Duration::from_millis(500)) {
            exited = Some(s);
            break;
        }
    }
    match exited {
        Some(s) => assert!(s.success(), "wind-node exit status {s}"),
        None => {
            let _ = child.kill();
            panic!("wind-node did not exit after a finished status");
        }
    }
    // The final status counts the rejected garbage and the answered state.
    let mut last = None;
    while let Ok(Some(sample)) = status_sub.try_recv() {
        last = hmc_messages::decode::<NodeStatus>(&sample.payload().to_bytes()).ok();
    }
    let last = last.expect("a node status was published");
    let input = last.inputs.iter().find(|i| i.topic == "plant/state").expect("plant/state counters");
    assert_eq!((input.received, input.accepted, input.rejected.get("malformed").copied()), (2, 1, Some(1)));
    assert_eq!(last.published.get("wind/loads"), Some(&1));
    let _ = router.close().await;
}

#[test]
fn a_missing_bts_file_is_a_clear_error_and_a_non_zero_exit() {
    let out = Command::new(env!("CARGO_BIN_EXE_wind-node"))
        .args([
            "--endpoint",
            "tcp/127.0.0.1:9",
            "--set",
            "wind.model=\"bts\"",
            "--set",
            "wind.bts_file=\"/nonexistent/box.bts\"",
        ])
        .output()
        .expect("run wind-node");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/box.bts") && err.contains("wind field"), "{err}");
}
