//! Shared helpers of the hmc-recordings tests: loopback ports, Zenoh sessions, synthetic runs, the Python
//! reference reader.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::Duration;

use hmc_bus::{Mode, ZenohArgs};
use hmc_messages::*;

pub use hmc_test_kit::free_port;

/// Zenoh arguments for endpoint `tcp/127.0.0.1:port` and run `run`.
pub fn zargs(port: u16, run: &str, mode: Option<Mode>) -> ZenohArgs {
    ZenohArgs {
        endpoint: format!("tcp/127.0.0.1:{port}"),
        mode,
        zenoh_config: None,
        run: Some(run.into()),
        prefix: None,
    }
}

/// Common node arguments for endpoint `port` and run `run`, with scenario overrides.
pub fn common(port: u16, run: &str, overrides: &[&str]) -> hmc_bus::CommonArgs {
    hmc_bus::CommonArgs {
        zenoh: zargs(port, run, None),
        scenario_args: hmc_bus::ScenarioArgs {
            file: None,
            overrides: overrides.iter().map(|s| s.to_string()).collect(),
        },
        log: "warn".into(),
    }
}

/// Open a router session on `port` (plays sim-server's hub role).
pub async fn router(port: u16) -> zenoh::Session {
    hmc_bus::open_session(&zargs(port, "x", Some(Mode::Router)), Mode::Router).await.expect("router session")
}

/// A scratch folder under the target dir, emptied.
pub fn scratch(name: &str) -> PathBuf {
    let dir = target_dir().join("test-recordings").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// The workspace's target folder.
pub fn target_dir() -> PathBuf {
    if let Ok(t) = std::env::var("CARGO_TARGET_DIR") {
        return PathBuf::from(t);
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("target")
}

/// Run the Python reference reader on `file`, returning its JSON report.
pub fn python_check(file: &Path, allow_truncated: bool) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools").join("check_mcap.py");
    let out = hmc_test_kit::python::check_mcap(&target_dir(), &script, file, allow_truncated);
    serde_json::from_slice(&out).expect("check_mcap.py prints JSON")
}

/// A plant-state payload with only the header fields set (the recorder does not care about the physics).
pub fn state(seq: u64, dt: f64) -> PlantState {
    PlantState {
        schema_version: SCHEMA_VERSION,
        seq,
        step: seq,
        sim_time: seq as f64 * dt,
        configuration: "hmc".into(),
        ..Default::default()
    }
}

/// Wind loads answering step `k`.
pub fn wind(k: u64, dt: f64) -> WindLoads {
    let t = k as f64 * dt;
    WindLoads {
        schema_version: SCHEMA_VERSION,
        seq: k,
        step: k,
        sim_time: t,
        force: [2.0e4 + 3.0e3 * (0.7 * t).sin(), 5.0e2 * (1.3 * t).cos(), -3.0e2],
        moment: [1.0e3 * (0.4 * t).sin(), 2.0e3, 5.0e4 + 1.0e4 * (0.9 * t).sin()],
        vanes: None,
        hub_wind: [15.0, 0.0, 0.0],
    }
}

/// A status of run `run` in `state` at step `k`.
pub fn status(seq: u64, k: u64, dt: f64, state: RunState) -> Status {
    Status {
        schema_version: SCHEMA_VERSION,
        seq,
        run_id: "t".into(),
        state,
        step: k,
        sim_time: k as f64 * dt,
        ..Default::default()
    }
}

/// Write a lockstep recording the way sim-server, wind-node and a controller produce one, with the plant
/// in-process: state k (stamped like sim-server's `publish_state`), wind loads k, command k, step. With
/// `corrupt_wind_at = Some(j)`, the wind message recorded for step j is altered (+1 kN on x) after the plant
/// was stepped with the original one — a recording that no longer matches its own inputs.
pub fn write_lockstep(path: &Path, duration: f64, corrupt_wind_at: Option<u64>) -> hmc_messages::scenario::Scenario {
    write_lockstep_with(path, duration, corrupt_wind_at, None, &|_| Vec::new())
}

/// Extra messages written after the state of step k: (topic relative to the run prefix, payload).
pub type Inject<'a> = &'a dyn Fn(u64) -> Vec<(&'static str, Vec<u8>)>;

/// [`write_lockstep`], finishing a chunk every `chunk_every` steps when given (a file of many chunks), and
/// writing the messages `inject(k)` returns after the state of step k (hostile messages on the bus).
pub fn write_lockstep_with(
    path: &Path,
    duration: f64,
    corrupt_wind_at: Option<u64>,
    chunk_every: Option<u64>,
    inject: Inject,
) -> hmc_messages::scenario::Scenario {
    use hmc_recordings::sink::{wall_ns, McapSink, RunInfo};
    let run = "lock";
    let mut sc = hmc_messages::scenario::Scenario::default();
    sc.run.duration = duration;
    sc.run.name = run.into();
    let topics = Topics::for_run(run);
    let info = RunInfo {
        run_id: run.into(),
        prefix: topics.prefix().into(),
        seed: sc.run.seed,
        pacing: "lockstep".into(),
        scenario_toml: sc.to_toml(),
        scenario_source: "args".into(),
        extra: Default::default(),
    };
    let mut sink = McapSink::create(path, &topics, &info, Duration::from_millis(500)).expect("create recording");
    let model = hmc_plant::PlantModel::new(&sc).expect("plant");
    let mut st = model.initial_state();
    let dt = sc.run.exchange_interval;
    let n = sc.run.exchanges();
    for k in 0..=n {
        let mut msg = model.observe(&st);
        msg.schema_version = SCHEMA_VERSION;
        msg.seq = k;
        msg.step = k;
        msg.sim_time = k as f64 * dt;
        msg.flags.safe_state = false;
        sink.write(&topics.plant_state(), &encode(&msg), wall_ns()).unwrap();
        for (rel, bytes) in inject(k) {
            sink.write(&format!("{}/{rel}", topics.prefix()), &bytes, wall_ns()).unwrap();
        }
        if chunk_every.is_some_and(|c| k % c == c - 1) {
            sink.flush().unwrap();
        }
        if k == n {
            break;
        }
        let w = wind(k, dt);
        let mut recorded = w.clone();
        if corrupt_wind_at == Some(k) {
            recorded.force[0] += 1.0e3;
        }
        sink.write(&topics.wind_loads(), &encode(&recorded), wall_ns()).unwrap();
        let t = k as f64 * dt;
        let c = Command {
            schema_version: SCHEMA_VERSION,
            seq: k,
            step: k,
            controller_id: "test".into(),
            xy_table: [0.01 * (0.5 * t).sin(), -0.005 * (0.3 * t).sin()],
            gyro_rate: 0.01 * (0.7 * t).sin(),
            cog_shift: 0.02 * t,
            power_swivel_rate: 0.0,
            wind_vane_angle: 0.0,
            power_swivel_angle: 0.0,
        };
        sink.write(&topics.command(), &encode(&c), wall_ns()).unwrap();
        model.step_exchange(&mut st, &hmc_plant::Inputs { wind: w, command: Some(c) }).expect("plant step");
    }
    let mut s = status(0, n, dt, RunState::Finished);
    s.sim_time = n as f64 * dt;
    sink.write(&topics.status(), &encode(&s), wall_ns()).unwrap();
    sink.finish().expect("finish recording");
    sc
}
