//! A controller that reads the wind loads (the scheduled HMC with its wind-moment feed-forward,
//! `scenarios/hmc-scheduled.toml`) gives the same plant states in the full co-simulation — every node its own
//! process over Zenoh, lockstep — as in the in-process runner the studies use (loads k, then state k, to the
//! controller). Before the controller node waited for `wind/loads` k, it answered state k with the loads of
//! k − 1 whenever they raced, and the co-simulation's max radial error was 110 mm against 91 mm in-process.

use crate::common;

use std::path::Path;
use std::time::Duration;

use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;

#[test]
fn the_feed_forward_controller_gives_the_same_states_over_zenoh_as_in_process() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = repo.join("scenarios/hmc-scheduled.toml");
    let overrides = vec!["run.duration=8".to_string()];
    let dir = repo.join("target/test-recordings/controller-cosim");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("scheduled.mcap");
    let mut args = vec!["run".to_string(), "--scenario".into(), file.display().to_string(), "--no-progress".into()];
    args.extend(["-o".to_string(), mcap.display().to_string()]);
    for o in &overrides {
        args.extend(["--set".to_string(), o.clone()]);
    }
    let mut p = common::Proc::spawn("hmc-run-scheduled", &args);
    let status = p.wait_exit(Duration::from_secs(240)).expect("hmc run finishes");
    assert!(status.success(), "{}", p.log());
    let recorded = hmc_recordings::Recording::open(&mcap).unwrap().plant_states().unwrap();

    // The same scenario in-process.
    let s = Scenario::load(Some(&file), &overrides).unwrap();
    assert!(
        s.controller.scheduling.enabled && s.controller.scheduling.feedforward,
        "the file selects the feed-forward"
    );
    let model = hmc_plant::PlantModel::new(&s).unwrap();
    let field = hmc_wind::WindField::from_scenario(&s).unwrap();
    let aero = hmc_wind::Aero::from_scenario(&s).unwrap();
    let mut controller = hmc_control::from_scenario(&s).unwrap();
    assert!(controller.uses_wind_loads());
    let mut states: Vec<PlantState> = Vec::new();
    hmc_plant::runner::run_closed_loop(
        &model,
        |_, _| None,
        |st| aero.loads(&field, st),
        |st, l| controller.update(st, Some(l)),
        |x| states.push(x.state.clone()),
    )
    .unwrap();

    assert_eq!(recorded.len(), states.len(), "one recorded state per step");
    // Exact: same libraries, same inputs, same order of operations; JSON round-trips f64 exactly.
    for (r, i) in recorded.iter().zip(&states) {
        assert_eq!(r.step, i.step);
        assert_eq!(r.blade_root.position, i.blade_root.position, "step {}: root position differs", r.step);
        assert_eq!(r.actuators.gyroscope.rate, i.actuators.gyroscope.rate, "step {}: gyro rate differs", r.step);
    }
}

/// `hmc run --wind in-process --controller in-process` (issue #16, item 4): the wind node's and the
/// controller's libraries answer inside sim-server, and the recording is the one the separate processes
/// make — every plant state, wind load and command payload byte for byte, the moving hub's samples
/// included (feed-forward controller, tower hub, so every coupling of the exchange is exercised).
#[test]
fn in_process_nodes_record_the_same_bytes_as_separate_processes() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = repo.join("scenarios/hmc-scheduled.toml");
    let dir = repo.join("target/test-recordings/in-process-nodes");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let record = |name: &str, extra: &[&str]| {
        let mcap = dir.join(format!("{name}.mcap"));
        let mut args = vec!["run".to_string(), "--scenario".into(), file.display().to_string(), "--no-progress".into()];
        args.extend(["-o".to_string(), mcap.display().to_string()]);
        for o in ["run.duration=5", "hub.source=\"tower\""] {
            args.extend(["--set".to_string(), o.to_string()]);
        }
        args.extend(extra.iter().map(|s| s.to_string()));
        let mut p = common::Proc::spawn(&format!("hmc-run-{name}"), &args);
        let status = p.wait_exit(Duration::from_secs(240)).expect("hmc run finishes");
        assert!(status.success(), "{}", p.log());
        (hmc_recordings::Recording::open(&mcap).unwrap(), p.log())
    };
    let (bus, _) = record("processes", &[]);
    let (local, log) = record("in-process", &["--wind", "in-process", "--controller", "in-process"]);
    // No wind-node or controller-node joined the run: sim-server's summary names the nodes alive at its end.
    let alive =
        log.lines().find(|l| l.contains("nodes alive at the end")).unwrap_or_else(|| panic!("no summary: {log}"));
    assert!(!alive.contains("wind-node") && !alive.contains("controller-node"), "{alive}");
    for topic in ["plant/state", "wind/loads", "wind/hub", "hub/motion", "controller/command"] {
        let a = bus.payloads(topic);
        let b = local.payloads(topic);
        assert!(a.len() >= 500, "{topic}: {} messages in the co-simulation", a.len());
        assert_eq!(a.len(), b.len(), "{topic}: as many messages in process as over the bus");
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(
                x.data == y.data,
                "{topic} message {i} differs:\n{}\n{}",
                String::from_utf8_lossy(&x.data),
                String::from_utf8_lossy(&y.data)
            );
        }
    }
}
