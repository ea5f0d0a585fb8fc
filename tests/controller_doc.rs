//! The controllers of docs/controller-contract.md against the plant, written only from the contract:
//!
//! - the page's Python blocks, extracted from the Markdown in order and run as one script (so the page
//!   cannot drift from what works), in lockstep and in real time, through `hmc run --external-controller
//!   --require NAME` and the `HMC_ENDPOINT`/`HMC_RUN` lines it prints;
//! - `examples/rust_controller.rs`, the same law in Rust on the contract types, in lockstep;
//! - the page's HIL rehearsal (section 14) on loopback: the shipped `configs/hil-tls/` configs with
//!   certificates made here, mutual TLS and the access-control list, the page's Python as `controller-node`.
//!
//! In lockstep, 60 s of the reference scenario (wind, seed 1): each must hold the blade like the built-in
//! controller (max radial root error within 2× of it, the acceptance of the Python example in
//! tests/python_controller.rs) and well below the baseline on the same wind; the Rust example and the
//! page's Python must give the same run (the same law: lockstep is deterministic). In real time, 20 s with
//! the controller started 3 s after the launcher: no safe state, every exchange answered, the blade held.
//!
//! Python: a venv under the target directory with eclipse-zenoh from PyPI (shared with
//! tests/python_controller.rs). The Rust example is built with `cargo build --release --example`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use hmc_messages::{RunState, Status};

/// Simulated seconds of the lockstep comparisons (as tests/python_controller.rs).
const LOCKSTEP_DURATION: f64 = 60.0;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("ctldoc-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// One run at a time: each takes the machine's cores, and the real-time one measures the wall clock.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// The ```python blocks of docs/controller-contract.md, in order, as one script.
fn contract_script() -> Result<String> {
    let path = repo().join("docs/controller-contract.md");
    let text = std::fs::read_to_string(&path).with_context(|| format!("read {}", path.display()))?;
    let mut blocks = Vec::new();
    let mut current: Option<Vec<&str>> = None;
    for line in text.lines() {
        match (&mut current, line.trim_start()) {
            (None, l) if l.starts_with("```python") => current = Some(Vec::new()),
            (Some(_), l) if l.starts_with("```") => {
                blocks.push(current.take().map(|b| b.join("\n")).unwrap_or_default())
            }
            (Some(b), _) => b.push(line),
            (None, _) => {}
        }
    }
    if blocks.len() < 4 {
        bail!("docs/controller-contract.md has {} Python blocks; the controller needs its 4 parts", blocks.len());
    }
    Ok(blocks.join("\n\n") + "\n")
}

/// The venv with eclipse-zenoh (hmc-test-kit, created once under the target directory).
fn python_with_zenoh() -> Result<PathBuf> {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    hmc_test_kit::python::venv(tmp.parent().unwrap_or(&tmp), &hmc_test_kit::python::ZENOH).map_err(|e| anyhow!(e))
}

/// examples/rust_controller.rs, built by cargo into this target directory (once per test run).
fn rust_example() -> Result<PathBuf> {
    static BUILT: OnceLock<std::result::Result<PathBuf, String>> = OnceLock::new();
    BUILT
        .get_or_init(|| {
            let mut cargo = Command::new(env!("CARGO"));
            // Without the variables `cargo test` sets for a test process: with them the inner build sees
            // another environment than a build from the shell, and recompiles a good part of the graph.
            for (k, _) in std::env::vars() {
                if (k.starts_with("CARGO_") && k != "CARGO_HOME" && k != "CARGO_TARGET_DIR")
                    || ["LD_LIBRARY_PATH", "RUSTUP_TOOLCHAIN_SOURCE", "RUST_RECURSION_COUNT"].contains(&k.as_str())
                {
                    cargo.env_remove(k);
                }
            }
            let st = cargo
                // `--workspace`, as the build that made the binaries under test: with `-p hmc-cosim` the features
                // of the workspace's crates unify differently and cargo rebuilds some of them (≈ 1 min).
                .args(["build", "--release", "--quiet", "--workspace", "--example", "rust_controller"])
                .current_dir(repo())
                .status()
                .map_err(|e| format!("cargo build --example rust_controller: {e}"))?;
            if !st.success() {
                return Err("cargo build --example rust_controller failed".into());
            }
            // target/release/examples/, next to the hmc binary under test (target/release/hmc).
            let hmc = PathBuf::from(env!("CARGO_BIN_EXE_hmc"));
            let exe = hmc.parent().map(|d| d.join("examples/rust_controller")).ok_or("no target dir")?;
            if exe.exists() {
                Ok(exe)
            } else {
                Err(format!("{} not built", exe.display()))
            }
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// A child process killed on drop (SIGTERM, then SIGKILL), output into `log`.
struct Proc {
    child: Child,
    log: PathBuf,
    out: Option<PathBuf>,
}

impl Proc {
    fn start(mut cmd: Command, log: PathBuf, stdout: Option<PathBuf>) -> Result<Self> {
        let err = std::fs::File::create(&log)?;
        let out = match &stdout {
            Some(p) => std::fs::File::create(p)?,
            None => err.try_clone()?,
        };
        let child =
            cmd.stdin(Stdio::null()).stdout(out).stderr(err).spawn().with_context(|| format!("start {cmd:?}"))?;
        Ok(Self { child, log, out: stdout })
    }
    fn text(&self) -> String {
        let mut t = std::fs::read_to_string(&self.log).unwrap_or_default();
        if let Some(o) = &self.out {
            t = format!("{}\n{t}", std::fs::read_to_string(o).unwrap_or_default());
        }
        t
    }
    fn wait(&mut self, timeout: Duration) -> Result<std::process::ExitStatus> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(s) = self.child.try_wait()? {
                return Ok(s);
            }
            if Instant::now() > end {
                bail!("still running after {timeout:?}:\n{}", self.text());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        hmc_test_kit::process::terminate(&mut self.child, Duration::from_secs(5));
    }
}

/// The external controller of a run.
enum Ctl {
    /// The built-in controller-node (`hmc run`).
    BuiltIn,
    /// No control, baseline configuration.
    Baseline,
    /// The contract page's Python blocks.
    Doc(PathBuf),
    /// examples/rust_controller.rs.
    Rust(PathBuf),
}

/// What one run gave.
struct Outcome {
    max_radial: f64,
    final_status: Status,
    safe_states: u64,
    first_step_seen: Option<u64>,
    log: String,
}

/// `hmc run` with `sets`; an external controller is started `delay` after the launcher printed its
/// `HMC_` lines, with those in its environment and `HMC_NODE` = the name given to `--require`.
fn run(tag: &str, ctl: &Ctl, sets: &[String], delay: Duration) -> Result<Outcome> {
    let dir = scratch(tag);
    let mcap = dir.join(format!("{tag}.mcap"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hmc"));
    cmd.args(["run", "--no-progress", "-o"]).arg(&mcap).env("NO_COLOR", "1");
    for s in sets {
        cmd.args(["--set", s]);
    }
    let node = format!("{tag}-controller");
    match ctl {
        Ctl::BuiltIn => {}
        Ctl::Baseline => {
            cmd.args(["--set", "controller.kind=\"off\"", "--set", "plant.configuration=\"baseline\""]);
        }
        Ctl::Doc(_) | Ctl::Rust(_) => {
            cmd.args(["--external-controller", "--require", &node]);
        }
    }
    let stdout = dir.join("launcher.out");
    let mut launcher = Proc::start(cmd, dir.join("launcher.err"), Some(stdout.clone()))?;
    let mut controller = None;
    if let Ctl::Doc(_) | Ctl::Rust(_) = ctl {
        let t0 = Instant::now();
        let vars: BTreeMap<String, String> = loop {
            let text = std::fs::read_to_string(&stdout).unwrap_or_default();
            if text.contains("HMC_PREFIX=") {
                break text
                    .lines()
                    .filter_map(|l| l.split_once('='))
                    .filter(|(k, _)| k.starts_with("HMC_"))
                    .map(|(k, v)| (k.into(), v.into()))
                    .collect();
            }
            if t0.elapsed() > Duration::from_secs(30) {
                bail!("no HMC_ lines on the launcher's stdout:\n{}", launcher.text());
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        std::thread::sleep(delay);
        let mut c = match ctl {
            Ctl::Doc(script) => {
                let mut c = Command::new(python_with_zenoh()?);
                c.arg(script);
                c
            }
            Ctl::Rust(exe) => Command::new(exe),
            _ => unreachable!(),
        };
        for (k, v) in &vars {
            c.env(k, v);
        }
        c.env("HMC_NODE", &node).args(if let Ctl::Rust(_) = ctl { vec!["--node", node.as_str()] } else { vec![] });
        controller = Some(Proc::start(c, dir.join("controller.log"), None)?);
    }
    let st = launcher.wait(Duration::from_secs(400))?;
    let mut log = launcher.text();
    if let Some(mut c) = controller {
        let cst = c.wait(Duration::from_secs(20))?;
        log = format!("{log}\n--- controller\n{}", c.text());
        if !cst.success() {
            bail!("the controller exited with {cst}:\n{log}");
        }
    }
    if !st.success() {
        bail!("hmc run failed ({st}):\n{log}");
    }
    let rec = hmc_recordings::read::Recording::open(&mcap)?;
    let states = rec.plant_states()?;
    let max_radial = states.iter().map(|s| s.blade_root.radial_error).fold(0.0, f64::max);
    let safe_states = states.iter().filter(|s| s.flags.safe_state).count() as u64;
    let final_status = rec
        .payloads("sim/status")
        .iter()
        .filter_map(|m| hmc_messages::decode::<Status>(&m.data).ok())
        .next_back()
        .ok_or_else(|| anyhow!("no sim/status recorded"))?;
    if final_status.state != RunState::Finished {
        bail!("run ended {:?}: {:?}\n{log}", final_status.state, final_status.error);
    }
    let first_step_seen = states.first().map(|s| s.step);
    Ok(Outcome { max_radial, final_status, safe_states, first_step_seen, log })
}

fn lockstep_sets() -> Vec<String> {
    vec![format!("run.duration={LOCKSTEP_DURATION}")]
}

fn command_counters(o: &Outcome) -> hmc_messages::InputCounters {
    o.final_status.inputs.iter().find(|c| c.topic == "controller/command").cloned().unwrap_or_default()
}

/// The baseline and the built-in controller's max radial error over the lockstep run [m], once.
fn references() -> (f64, f64) {
    static REF: OnceLock<(f64, f64)> = OnceLock::new();
    *REF.get_or_init(|| {
        let b = run("baseline", &Ctl::Baseline, &lockstep_sets(), Duration::ZERO).expect("baseline run");
        let h = run("builtin", &Ctl::BuiltIn, &lockstep_sets(), Duration::ZERO).expect("built-in run");
        (b.max_radial, h.max_radial)
    })
}

#[test]
fn the_contracts_python_and_the_rust_example_hold_the_blade_in_lockstep() -> Result<()> {
    let _serial = serial();
    let script = scratch("script").join("my_controller.py");
    std::fs::write(&script, contract_script()?)?;
    let (baseline, builtin) = references();
    let doc = run("doc-lockstep", &Ctl::Doc(script), &lockstep_sets(), Duration::from_secs(2))?;
    let rust = run("rust-lockstep", &Ctl::Rust(rust_example()?), &lockstep_sets(), Duration::from_secs(2))?;
    println!(
        "max radial root error over {LOCKSTEP_DURATION} s (lockstep): baseline {:.1} mm, built-in {:.1} mm, \
         contract's Python {:.1} mm, Rust example {:.1} mm",
        baseline * 1e3,
        builtin * 1e3,
        doc.max_radial * 1e3,
        rust.max_radial * 1e3
    );
    let exchanges = (LOCKSTEP_DURATION / 0.01).round() as u64;
    for (name, o) in [("contract's Python", &doc), ("Rust example", &rust)] {
        assert_eq!(o.final_status.step, exchanges, "{name}: whole run");
        let c = command_counters(o);
        assert_eq!(
            (c.accepted, c.rejected.values().sum::<u64>()),
            (exchanges + 1, 0),
            "{name}: every state answered once, nothing rejected: {c:?}"
        );
        assert!(o.max_radial <= 2.0 * builtin, "{name}: {:.4} m vs built-in {builtin:.4} m", o.max_radial);
        // A 60 s run is mostly the start-up (full wind on the no-wind equilibrium), where the counterweight is
        // still travelling: measured on the 5 m turbulence grid (docs/plant.md, decision 8) the built-in HMC and
        // the contract's law both keep 0.58 of the baseline's maximum (0.5 held on the 10 m grid, whose
        // baseline was larger). 0.7 still fails a law that does not compensate or has a wrong sign.
        assert!(o.max_radial < 0.7 * baseline, "{name}: {:.4} m vs baseline {baseline:.4} m", o.max_radial);
        assert_eq!(o.first_step_seen, Some(0), "{name}");
    }
    // Same law, same states: the two runs agree (to the last bit when both use the same libm).
    let d = (doc.max_radial - rust.max_radial).abs();
    assert!(
        d <= 1e-9 * baseline.max(1.0),
        "Python {} m vs Rust {} m: not the same law",
        doc.max_radial,
        rust.max_radial
    );
    Ok(())
}

#[test]
fn the_contracts_python_controls_in_real_time_started_late() -> Result<()> {
    let _serial = serial();
    let script = scratch("script-rt").join("my_controller.py");
    std::fs::write(&script, contract_script()?)?;
    let (baseline, _) = references();
    let duration = 20.0;
    let sets = vec![format!("run.duration={duration}"), "run.pacing=\"real_time\"".to_string()];
    let rt = run("doc-realtime", &Ctl::Doc(script), &sets, Duration::from_secs(3))?;
    let c = command_counters(&rt);
    let exchanges = (duration / 0.01_f64).round() as u64;
    println!(
        "real time {duration} s, controller started 3 s late: max radial error {:.1} mm (lockstep baseline over 60 s {:.1} mm); \
         commands {c:?}; round trip p50 {:.0} µs p99 {:.0} µs",
        rt.max_radial * 1e3,
        baseline * 1e3,
        rt.final_status.timing.command_latency_p50_us,
        rt.final_status.timing.command_latency_p99_us
    );
    assert_eq!(rt.first_step_seen, Some(0), "the recording starts at state 0");
    assert_eq!(
        rt.safe_states, 0,
        "the plant never went to the safe state: the run waited for the controller\n{}",
        rt.log
    );
    assert_eq!(rt.final_status.step, exchanges);
    assert_eq!(c.rejected.values().sum::<u64>(), 0, "{c:?}");
    // Every exchange answered in time, but for a few on a loaded 2-core machine.
    assert!(c.accepted >= exchanges * 95 / 100, "{c:?}\n{}", rt.log);
    assert!(rt.max_radial < 0.5 * baseline, "{:.4} m vs baseline {baseline:.4} m", rt.max_radial);
    Ok(())
}

#[test]
fn the_contract_page_has_the_whole_controller_and_no_other_python() -> Result<()> {
    let script = contract_script()?;
    // The page's guard is the scenario's default (it was left at 80° once when the default became 20°).
    let guard = hmc_messages::scenario::Scenario::default().controller.gyro_angle_guard;
    let guard = format!("math.radians({:.1})", guard.to_degrees());
    for needle in ["import zenoh", "class Pid", "def control(st)", "declare_token", "express=True", guard.as_str()] {
        assert!(script.contains(needle), "the contract's Python lacks `{needle}`");
    }
    // Python parses it (no Zenoh needed for that).
    let dir = scratch("syntax");
    let path = dir.join("my_controller.py");
    std::fs::write(&path, &script)?;
    let out =
        Command::new("python3").args(["-m", "py_compile"]).arg(&path).output().context("python3 -m py_compile")?;
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    Ok(())
}

// ------------------------------------------------------------------------------------------------
// The HIL rehearsal of the contract page (section 14), on loopback
// ------------------------------------------------------------------------------------------------

/// The rig's certificates, named as configs/hil-tls/gen-certs.sh names them (ECDSA P-256, made with rcgen
/// in hmc-test-kit, as tests/security_acl.rs makes them, so the test needs no openssl).
fn rig_certificates(dir: &Path) -> Result<()> {
    hmc_test_kit::tls::rig(dir).map(|_| ()).map_err(|e| anyhow!(e))
}

/// The shipped configs/hil-tls/<file> with only the certificate directory and the port replaced (what
/// step 1 of the rehearsal edits on a rig: the certificate path stays, the address changes).
fn rig_config(file: &str, certs: &Path, port: u16, out: &Path) -> Result<PathBuf> {
    let text = std::fs::read_to_string(repo().join("configs/hil-tls").join(file))?;
    anyhow::ensure!(text.contains("/etc/hmc-cosim/certs/") && text.contains("127.0.0.1:7447"), "{file} layout changed");
    let text = text
        .replace("/etc/hmc-cosim/certs", &certs.display().to_string())
        .replace("127.0.0.1:7447", &format!("127.0.0.1:{port}"));
    let path = out.join(file);
    std::fs::write(&path, text)?;
    Ok(path)
}

/// Steps 2–4 and 7 of the rehearsal: sim-server, wind-node and recorder with their TLS configs, real time,
/// and the page's Python controller, unchanged, on the controller certificate with the node name the
/// access-control list allows (`controller-node`).
#[test]
fn the_hil_rehearsal_runs_the_contracts_python_over_mutual_tls() -> Result<()> {
    let _serial = serial();
    let dir = scratch("hil");
    let certs = dir.join("certs");
    rig_certificates(&certs)?;
    // The HIL configs listen on QUIC (UDP): a free UDP port.
    let port = std::net::UdpSocket::bind("127.0.0.1:0")?.local_addr()?.port();
    let cfg = |f: &str| rig_config(f, &certs, port, &dir);
    let script = dir.join("my_controller.py");
    std::fs::write(&script, contract_script()?)?;
    let summary = dir.join("status.json");
    let mcap = dir.join("rig1.mcap");
    let duration = 10.0;
    let sets = [
        "--run".to_string(),
        "rig1".into(),
        "--set".into(),
        "controller.kind=\"external\"".into(),
        "--set".into(),
        "run.pacing=\"real_time\"".into(),
        "--set".into(),
        format!("run.duration={duration}"),
        "--log".into(),
        "info".into(),
    ];
    let hmc = |sub: &str, config: PathBuf| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_hmc"));
        c.arg(sub).arg("--zenoh-config").arg(config).args(&sets).env("NO_COLOR", "1");
        c
    };
    let mut server = hmc("sim-server", cfg("sim-server.json5")?);
    server.args(["--require", "controller-node", "--require", "recorder", "--summary-json"]).arg(&summary);
    let mut server = Proc::start(server, dir.join("sim-server.log"), None)?;
    let _wind = Proc::start(hmc("wind-node", cfg("wind-node.json5")?), dir.join("wind-node.log"), None)?;
    let mut recorder = hmc("recorder", cfg("recorder.json5")?);
    recorder.arg("--output").arg(&mcap);
    let mut recorder = Proc::start(recorder, dir.join("recorder.log"), None)?;
    let mut ctl = Command::new(python_with_zenoh()?);
    ctl.arg(&script)
        .env("HMC_ZENOH_CONFIG", cfg("controller-node.json5")?)
        .env("HMC_RUN", "rig1")
        .env("HMC_NODE", "controller-node");
    let mut ctl = Proc::start(ctl, dir.join("controller.log"), None)?;
    let st = server.wait(Duration::from_secs(120))?;
    let cst = ctl.wait(Duration::from_secs(20))?;
    let logs = || format!("--- sim-server\n{}\n--- controller\n{}", server.text(), ctl.text());
    assert!(st.success(), "{}", logs());
    assert!(cst.success(), "{}", logs());
    recorder.wait(Duration::from_secs(20))?;
    let fin: Status = serde_json::from_slice(&std::fs::read(&summary)?)?;
    let c = fin.inputs.iter().find(|c| c.topic == "controller/command").cloned().unwrap_or_default();
    let exchanges = (duration / 0.01_f64).round() as u64;
    println!(
        "HIL rehearsal over mutual TLS, real time {duration} s: {c:?}, round trip p99 {:.0} µs",
        fin.timing.command_latency_p99_us
    );
    assert_eq!((fin.state, fin.step), (RunState::Finished, exchanges), "{}", logs());
    assert!(fin.nodes_alive.iter().any(|n| n == "controller-node"), "{:?}", fin.nodes_alive);
    assert_eq!(c.rejected.values().sum::<u64>(), 0, "{c:?}");
    assert!(c.accepted >= exchanges * 95 / 100, "{c:?}\n{}", logs());
    let rec = hmc_recordings::read::Recording::open(&mcap)?;
    let states = rec.plant_states()?;
    assert_eq!(states.first().map(|s| s.step), Some(0));
    assert_eq!(states.iter().filter(|s| s.flags.safe_state).count(), 0, "no safe state\n{}", logs());
    Ok(())
}
