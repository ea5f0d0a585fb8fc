//! `hmc wind-node` as a process on a loopback Zenoh hub opened by the test: it answers a plant state with
//! `wind/loads` for the same step and `wind/hub`, counts garbage input, and exits when the run finishes; a
//! missing TurbSim file is a clear error. (These were also the tests of a stand-alone `wind-node` binary,
//! which `hmc wind-node` replaces.)

use crate::common;

use std::process::Command;
use std::time::Duration;

use hmc_messages::{HubWind, NodeStatus, PlantState, RunState, Status, WindLoads, SCHEMA_VERSION};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hmc_wind_node_answers_plant_states_with_loads_for_the_same_step() {
    let net = common::Net::new("wind-node");
    let args = hmc_bus::ZenohArgs {
        endpoint: net.endpoint.clone(),
        mode: Some(hmc_bus::Mode::Router),
        zenoh_config: None,
        run: None,
        prefix: None,
    };
    let hub = zenoh::open(hmc_bus::zenoh_config(&args, hmc_bus::Mode::Router).expect("config")).await.expect("hub");
    let topics = net.topics();
    let loads_sub = hub.declare_subscriber(topics.wind_loads()).await.expect("sub");
    let hub_sub = hub.declare_subscriber(topics.hub_wind()).await.expect("sub");
    let status_sub = hub.declare_subscriber(topics.node_status("wind-node")).await.expect("sub");
    let alive = hub.liveliness().declare_subscriber(topics.alive("wind-node")).await.expect("liveliness");

    let a = |s: &str| s.to_string();
    let mut node = common::Proc::spawn(
        "wind-node",
        &[
            a("wind-node"),
            a("--endpoint"),
            net.endpoint.clone(),
            a("--run"),
            net.run.clone(),
            a("--set"),
            a("wind.model=\"steady\""),
        ],
    );
    tokio::time::timeout(Duration::from_secs(30), alive.recv_async())
        .await
        .unwrap_or_else(|_| panic!("wind-node alive within 30 s; log:\n{}", node.log()))
        .expect("token");
    tokio::time::sleep(Duration::from_millis(300)).await;

    let mut state = PlantState {
        schema_version: SCHEMA_VERSION,
        step: 7,
        seq: 7,
        sim_time: 0.07,
        configuration: "hmc".into(),
        ..Default::default()
    };
    state.bodies.blade.position = [41.87, 0.0, 150.0];
    for b in [
        &mut state.bodies.crane_tip,
        &mut state.bodies.lower_block,
        &mut state.bodies.blade,
        &mut state.bodies.xy_counterweight,
        &mut state.bodies.cog_counterweight,
    ] {
        b.quaternion = [1.0, 0.0, 0.0, 0.0];
    }
    hub.put(topics.plant_state(), b"{not json".to_vec()).await.expect("put");
    hub.put(topics.plant_state(), hmc_messages::encode(&state)).await.expect("put");

    let sample = tokio::time::timeout(Duration::from_secs(10), loads_sub.recv_async())
        .await
        .unwrap_or_else(|_| panic!("wind/loads within 10 s; log:\n{}", node.log()))
        .expect("sample");
    let loads: WindLoads = hmc_messages::decode(&sample.payload().to_bytes()).expect("valid WindLoads");
    assert_eq!((loads.step, loads.seq, loads.hub_wind), (7, 0, [15.0, 0.0, 0.0]), "the node's own seq starts at 0");
    // Steady 15 m/s on the blade at β₀ = 7°: downwind drag and upward lift (see the hmc-wind aero tests).
    assert!(loads.force[0] > 0.0 && loads.force[2] > 0.0, "downwind drag, upward lift: {:?}", loads.force);
    assert!(loads.vanes.is_none());
    let h = tokio::time::timeout(Duration::from_secs(10), hub_sub.recv_async())
        .await
        .expect("wind/hub in 10 s")
        .expect("sample");
    let h: HubWind = hmc_messages::decode(&h.payload().to_bytes()).expect("valid HubWind");
    assert_eq!((h.step, h.speed), (7, 15.0));

    let finished = Status { schema_version: SCHEMA_VERSION, state: RunState::Finished, ..Default::default() };
    let mut exit = None;
    for _ in 0..20 {
        hub.put(topics.status(), hmc_messages::encode(&finished)).await.expect("put status");
        exit = node.wait_exit(Duration::from_millis(500));
        if exit.is_some() {
            break;
        }
    }
    let exit = exit.unwrap_or_else(|| panic!("wind-node did not exit after a finished status; log:\n{}", node.log()));
    assert!(exit.success(), "exit {exit}; log:\n{}", node.log());
    let mut last = None;
    while let Ok(Some(s)) = status_sub.try_recv() {
        last = hmc_messages::decode::<NodeStatus>(&s.payload().to_bytes()).ok();
    }
    // The final status counts the rejected garbage and the answered state.
    let last = last.expect("a node status");
    let input = last.inputs.iter().find(|i| i.topic == "plant/state").expect("plant/state counters");
    assert_eq!((input.received, input.accepted, input.rejected.get("malformed").copied()), (2, 1, Some(1)));
    assert_eq!(last.published.get("wind/loads"), Some(&1));
    let _ = hub.close().await;
}

#[test]
fn a_missing_bts_file_is_a_clear_error_and_a_non_zero_exit() {
    let out = Command::new(common::hmc())
        .args([
            "wind-node",
            "--endpoint",
            "tcp/127.0.0.1:9",
            "--set",
            "wind.model=\"bts\"",
            "--set",
            "wind.bts_file=\"/nonexistent/box.bts\"",
        ])
        .output()
        .expect("run hmc wind-node");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/box.bts") && err.contains("wind field"), "{err}");
}
