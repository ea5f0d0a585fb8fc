//! The Python example controller (examples/python/hmc_pid_controller.py) against the Rust one.
//!
//! 1. `python_controller_matches_the_rust_controller_step_by_step`: both controllers get the same 3000
//!    synthetic plant states (stdin/stdout mode of the script, no Zenoh) and must give the same commands.
//! 2. `python_controller_holds_the_blade_in_lockstep`: the live co-simulation (`hmc sim-server`,
//!    `hmc wind-node` and either `hmc controller-node` or the Python script on Zenoh), 60 s of the
//!    reference scenario in lockstep; the Python controller's max radial root error must be within 2× the
//!    Rust controller's, and well below the baseline's. The test installs its Python dependency itself:
//!    `python3 -m venv target/pyenv && target/pyenv/bin/pip install eclipse-zenoh==1.10.2`, once, cached.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use hmc_controller_node::hmc_control::from_scenario;
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn script() -> PathBuf {
    repo().join("examples/python/hmc_pid_controller.py")
}

/// A state sequence that exercises every loop: root errors in x, y, z that vary at 0.05–0.7 Hz, blade yaw,
/// a precessing gyroscope (through the guard), actuator positions for the bumpless start, a skipped step
/// and a repeated one.
fn synthetic_states(n: u64) -> Vec<PlantState> {
    let hub = [41.87, -28.62, 150.0];
    let mut out = Vec::new();
    let mut k = 0u64;
    while out.len() < n as usize {
        let t = k as f64 * 0.01;
        let mut s = PlantState { schema_version: 1, step: k, sim_time: t, ..Default::default() };
        s.blade_root.target = hub;
        s.measurement.root_position = [
            hub[0] + 0.3 * (0.3 * t).sin() + 0.05 * (4.0 * t).sin(),
            hub[1] - 0.1 * (0.7 * t).cos(),
            hub[2] + 0.2 * (0.5 * t).sin(),
        ];
        s.measurement.blade_yaw = 0.02 * (0.2 * t).sin();
        s.measurement.gyro_angle = 1.6 * (0.05 * t).sin();
        s.measurement.xy_strokes = [0.1, -0.05];
        s.measurement.gyro_rate = 0.01;
        s.measurement.cog_shift_stroke = 0.3;
        out.push(s.clone());
        if k == 500 {
            out.push(s); // re-delivered state
        }
        k += if k == 1000 { 3 } else { 1 }; // two skipped steps
    }
    out
}

#[test]
fn python_controller_matches_the_rust_controller_step_by_step() -> Result<()> {
    let scenario = Scenario::default();
    let states = synthetic_states(3000);
    let mut rust = from_scenario(&scenario)?;
    let expected: Vec<_> = states.iter().map(|s| rust.update(s, None).expect("the hmc controller answers")).collect();
    // The script takes the very [controller] section the Rust controller used.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("pyctl-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let section = dir.join("controller.json");
    std::fs::write(&section, serde_json::to_vec(&scenario.controller)?)?;
    let mut child = Command::new("python3")
        .arg(script())
        .args(["--stdio", "--id", "hmc-pid", "--controller-json"])
        .arg(&section)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .context("python3 must be on PATH")?;
    // Feed stdin from another thread: the script answers line by line, and a full stdout pipe would
    // otherwise block it while we block on a full stdin pipe.
    let mut stdin = child.stdin.take().ok_or_else(|| anyhow!("no stdin"))?;
    let mut text = String::new();
    for s in &states {
        text.push_str(&serde_json::to_string(s)?);
        text.push('\n');
    }
    let feeder = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let out = child.wait_with_output()?;
    feeder.join().map_err(|_| anyhow!("stdin feeder panicked"))??;
    assert!(out.status.success(), "python controller failed: {:?}", out.status);
    let lines: Vec<&str> = std::str::from_utf8(&out.stdout)?.lines().collect();
    assert_eq!(lines.len(), expected.len());
    let mut worst = 0.0f64;
    for (line, want) in lines.iter().zip(&expected) {
        // Every line must be a valid Command for the contract (same decoder as the plant's).
        let got: hmc_messages::Command = hmc_messages::decode(line.as_bytes()).map_err(|e| anyhow!("{e}: {line}"))?;
        assert_eq!(got.step, want.step);
        assert_eq!(got.controller_id, want.controller_id);
        for (a, b) in [
            (got.xy_table[0], want.xy_table[0]),
            (got.xy_table[1], want.xy_table[1]),
            (got.gyro_rate, want.gyro_rate),
            (got.cog_shift, want.cog_shift),
        ] {
            worst = worst.max((a - b).abs());
        }
    }
    // Same recursion in IEEE doubles on both sides; the only differences are libm's sin/cos/sqrt and the
    // order of a few additions: 1e-9 (m, rad/s) is 6 orders below anything physical.
    assert!(worst < 1e-9, "largest difference between Python and Rust commands: {worst:e}");
    Ok(())
}

// ------------------------------------------------------------------------------------------------
// Live: the Python controller on Zenoh against the plant
// ------------------------------------------------------------------------------------------------

/// The venv with eclipse-zenoh (hmc-test-kit, created once under the target directory).
fn python_with_zenoh() -> Result<PathBuf> {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    hmc_test_kit::python::venv(tmp.parent().unwrap_or(&tmp), &hmc_test_kit::python::ZENOH).map_err(|e| anyhow!(e))
}

enum Ctl {
    Rust,
    Python(PathBuf),
    Off,
}

/// One live lockstep run of `duration` s; returns the max radial root error seen on `plant/state` [m].
fn live_run(ctl: Ctl, duration: f64, run: &str) -> Result<(f64, u64)> {
    let hmc = env!("CARGO_BIN_EXE_hmc");
    let port = hmc_test_kit::free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let kind = match ctl {
        Ctl::Rust => "hmc",
        Ctl::Python(_) => "external",
        Ctl::Off => "off",
    };
    let mut sets =
        vec![format!("run.duration={duration}"), format!("controller.kind=\"{kind}\""), format!("run.name=\"{run}\"")];
    if let Ctl::Off = ctl {
        sets.push("plant.configuration=\"baseline\"".into());
    }
    let common = |c: &mut Command| {
        c.arg("--endpoint").arg(&endpoint).arg("--run").arg(run).arg("--log").arg("warn");
        for s in &sets {
            c.arg("--set").arg(s);
        }
    };
    let mut procs = hmc_test_kit::process::Guard(Vec::new());
    let mut server = Command::new(hmc);
    server.arg("sim-server");
    common(&mut server);
    server.args(["--require", "kpi-probe"]);
    if let Ctl::Python(_) = ctl {
        server.args(["--require", "python-controller"]);
    }
    procs.0.push(server.stdout(Stdio::null()).spawn().context("start hmc sim-server")?);
    std::thread::sleep(Duration::from_millis(300));
    let mut wind = Command::new(hmc);
    wind.arg("wind-node");
    common(&mut wind);
    procs.0.push(wind.stdout(Stdio::null()).spawn().context("start hmc wind-node")?);
    match &ctl {
        Ctl::Rust => {
            let mut c = Command::new(hmc);
            c.arg("controller-node");
            common(&mut c);
            procs.0.push(c.stdout(Stdio::null()).spawn().context("start hmc controller-node")?);
        }
        Ctl::Python(py) => {
            let mut c = Command::new(py);
            c.arg(script()).args(["--endpoint", &endpoint, "--prefix", &format!("hmc/{run}"), "--idle-timeout", "60"]);
            procs.0.push(c.stdout(Stdio::null()).spawn().context("start the python controller")?);
        }
        Ctl::Off => {}
    }
    // The probe: a Zenoh client that records the max radial error and waits for the end of the run.
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
    let result = rt.block_on(async {
        let mut config = zenoh::Config::default();
        let set = |c: &mut zenoh::Config, k: &str, v: &str| c.insert_json5(k, v).map_err(|e| anyhow!("{k}: {e}"));
        set(&mut config, "mode", "\"client\"")?;
        set(&mut config, "connect/endpoints", &format!("[\"{endpoint}\"]"))?;
        set(&mut config, "scouting/multicast/enabled", "false")?;
        let t0 = Instant::now();
        let session = loop {
            match zenoh::open(config.clone()).await {
                Ok(s) => break s,
                Err(e) if t0.elapsed() > Duration::from_secs(20) => bail!("probe cannot connect: {e}"),
                Err(_) => tokio::time::sleep(Duration::from_millis(200)).await,
            }
        };
        let max = Arc::new(Mutex::new((0.0f64, 0u64)));
        let m2 = max.clone();
        let _sub = session
            .declare_subscriber(format!("hmc/{run}/plant/state"))
            .callback(move |s| {
                if let Ok(st) = hmc_messages::decode::<PlantState>(&s.payload().to_bytes()) {
                    if let Ok(mut m) = m2.lock() {
                        m.0 = m.0.max(st.blade_root.radial_error);
                        m.1 = m.1.max(st.step);
                    }
                }
            })
            .await
            .map_err(|e| anyhow!("{e}"))?;
        let status = session.declare_subscriber(format!("hmc/{run}/sim/status")).await.map_err(|e| anyhow!("{e}"))?;
        let _token = session
            .liveliness()
            .declare_token(format!("hmc/{run}/alive/kpi-probe"))
            .await
            .map_err(|e| anyhow!("{e}"))?;
        let deadline = Instant::now() + Duration::from_secs(240);
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            if remaining.is_zero() {
                bail!("run {run} did not finish within 240 s");
            }
            let Ok(Ok(sample)) = tokio::time::timeout(remaining, status.recv_async()).await else { continue };
            if let Ok(st) = hmc_messages::decode::<hmc_messages::Status>(&sample.payload().to_bytes()) {
                use hmc_messages::RunState::*;
                match st.state {
                    Finished => break,
                    Stopped | Failed => bail!("run {run} ended {:?}: {:?}", st.state, st.error),
                    _ => {}
                }
            }
        }
        let m = *max.lock().map_err(|_| anyhow!("poisoned"))?;
        let _ = session.close().await;
        Ok(m)
    });
    drop(procs);
    result
}

#[test]
fn python_controller_holds_the_blade_in_lockstep() -> Result<()> {
    let py = python_with_zenoh()?;
    let duration = 60.0;
    let id = std::process::id();
    let (baseline, _) = live_run(Ctl::Off, duration, &format!("pyt-off-{id}"))?;
    let (rust, steps_r) = live_run(Ctl::Rust, duration, &format!("pyt-rust-{id}"))?;
    let (python, steps_p) = live_run(Ctl::Python(py), duration, &format!("pyt-py-{id}"))?;
    println!(
        "max radial root error over {duration} s: baseline {:.1} mm, Rust controller {:.1} mm, Python controller {:.1} mm",
        baseline * 1e3,
        rust * 1e3,
        python * 1e3
    );
    let exchanges = (duration / 0.01).round() as u64;
    assert!(steps_r >= exchanges && steps_p >= exchanges, "runs incomplete: {steps_r}, {steps_p} of {exchanges}");
    // The acceptance: within 2× the Rust controller's (they are the same law, so in practice ≈ 1×), and a
    // controller that holds the blade at all: below the baseline on the same wind.
    assert!(python <= 2.0 * rust, "python {python} m vs rust {rust} m");
    assert!(python < baseline, "python {python} m vs baseline {baseline} m");
    Ok(())
}
