//! Transport security and access control of the shipped HIL configs (`configs/hil-tls/`, issue 7).
//!
//! Certificates are made at test time (rcgen): the rig's CA, sim-server's certificate (SAN 127.0.0.1), one
//! client certificate per identity, an intruder signed by the same CA with a CN the ACL does not know, and
//! a "controller" signed by another CA. The shipped config files are used as they are, with only the
//! certificate directory and the port replaced, so this tests what `docs/security.md` tells people to
//! deploy. Everything stays on loopback (`quic/127.0.0.1:PORT`, QUIC with TLS 1.3 inside); every wait is bounded in time.
//!
//! - `tls_peers_interoperate_and_only_the_controller_commands`: plain Zenoh sessions, in process; the
//!   router with the ACL stands for sim-server (it is what `hmc sim-server --zenoh-config` opens). Shows
//!   that QUIC/TLS clients exchange data through the router, that commands of any identity but the
//!   controller's never reach the plant, that nobody but the server puts plant state, that an unknown
//!   identity can neither publish nor listen, and that sessions without a CA-signed certificate cannot
//!   connect at all.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use hmc_messages::{Command, PlantState, WindLoads, SCHEMA_VERSION};

use crate::common;
use crate::faults;

/// What a run's prefix is in this test.
const RUN: &str = "hmc/sec";

// ------------------------------------------------------------------------------------------------
// Certificates
// ------------------------------------------------------------------------------------------------

struct Pki {
    dir: PathBuf,
}

impl Pki {
    /// The rig's certificates in a fresh directory, named as `configs/hil-tls/gen-certs.sh` names them,
    /// plus `intruder` (same CA, unknown CN) and `rogue` (CN hmc-controller, another CA).
    fn generate(dir: PathBuf) -> Result<Self> {
        let rig = hmc_test_kit::tls::rig(&dir).map_err(|e| anyhow!(e))?;
        for (name, cn) in [("operator", "hmc-operator"), ("intruder", "hmc-intruder")] {
            rig.write_leaf(&dir, name, cn, &[cn]).map_err(|e| anyhow!(e))?;
        }
        let other = hmc_test_kit::tls::Ca::new("someone else's CA").map_err(|e| anyhow!(e))?;
        other.write_leaf(&dir, "rogue", "hmc-controller", &["hmc-controller"]).map_err(|e| anyhow!(e))?;
        Ok(Self { dir })
    }
}

// ------------------------------------------------------------------------------------------------
// Shipped configs, patched for the test
// ------------------------------------------------------------------------------------------------

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shipped `configs/hil-tls/<file>` with the certificate directory and the port replaced, and the
/// client certificate pair `pair` (e.g. `intruder`) instead of the file's own when given.
fn shipped_config(pki: &Pki, file: &str, port: u16, pair: Option<&str>) -> Result<zenoh::Config> {
    let out = shipped_config_file(pki, file, port, pair)?;
    let mut c = zenoh::Config::from_file(&out).map_err(|e| anyhow!("{file}: {e}"))?;
    // Fail fast in the test instead of the 30 s a node waits for its server.
    c.insert_json5("connect/timeout_ms", "{ router: -1, peer: -1, client: 3000 }").map_err(|e| anyhow!("{e}"))?;
    Ok(c)
}

/// [`shipped_config`] as a file, for `--zenoh-config` of the real binaries.
fn shipped_config_file(pki: &Pki, file: &str, port: u16, pair: Option<&str>) -> Result<PathBuf> {
    let path = repo().join("configs/hil-tls").join(file);
    let mut text = std::fs::read_to_string(&path).with_context(|| format!("read {}", path.display()))?;
    assert!(text.contains("/etc/hmc-cosim/certs/") && text.contains("127.0.0.1:7447"), "{file} layout changed");
    text = text.replace("/etc/hmc-cosim/certs", &pki.dir.display().to_string());
    text = text.replace("127.0.0.1:7447", &format!("127.0.0.1:{port}"));
    if let Some(pair) = pair {
        let own = ["controller", "wind", "recorder", "live-bridge", "operator"]
            .into_iter()
            .find(|n| text.contains(&format!("/{n}.key")))
            .ok_or_else(|| anyhow!("{file} names no client pair"))?;
        text = text.replace(&format!("/{own}.key"), &format!("/{pair}.key"));
        text = text.replace(&format!("/{own}.pem"), &format!("/{pair}.pem"));
    }
    let out = pki.dir.join(format!("{}-{}", pair.unwrap_or("own"), file));
    std::fs::write(&out, text)?;
    Ok(out)
}

async fn open(c: zenoh::Config, who: &str) -> Result<zenoh::Session> {
    zenoh::open(c).await.map_err(|e| anyhow!("{who}: cannot open session: {e}"))
}

fn command(controller_id: &str, seq: u64) -> Command {
    Command {
        schema_version: SCHEMA_VERSION,
        seq,
        step: seq,
        controller_id: controller_id.into(),
        xy_table: [0.01, -0.01],
        ..Default::default()
    }
}

/// A payload type decoded with validation (serde is not a dependency of this package's tests).
trait Decodable: Sized {
    fn from_bytes(b: &[u8]) -> Option<Self>;
}
macro_rules! decodable {
    ($($t:ty),*) => {$(impl Decodable for $t {
        fn from_bytes(b: &[u8]) -> Option<Self> {
            hmc_messages::decode::<$t>(b).ok()
        }
    })*};
}
decodable!(Command, PlantState, WindLoads);

/// Drain `sub` until `until` returns true or `limit` passes; returns what arrived.
async fn collect<T: Decodable>(
    sub: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    limit: Duration,
    mut until: impl FnMut(&[T]) -> bool,
) -> Vec<T> {
    let deadline = tokio::time::Instant::now() + limit;
    let mut got = Vec::new();
    while !until(&got) {
        match tokio::time::timeout_at(deadline, sub.recv_async()).await {
            Ok(Ok(s)) => {
                if let Some(m) = T::from_bytes(&s.payload().to_bytes()) {
                    got.push(m);
                }
            }
            _ => break,
        }
    }
    got
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_peers_interoperate_and_only_the_controller_commands() -> Result<()> {
    let started = Instant::now();
    let dir = faults::scratch_dir("security-acl")?;
    let pki = Pki::generate(dir.clone())?;
    let port = faults::free_udp_port();
    let n = 20u64;

    // The hub: what sim-server opens with `--zenoh-config configs/hil-tls/sim-server.json5`.
    let router = open(shipped_config(&pki, "sim-server.json5", port, None)?, "router").await?;
    let plant_commands =
        router.declare_subscriber(format!("{RUN}/controller/command")).await.map_err(|e| anyhow!("{e}"))?;
    let plant_wind = router.declare_subscriber(format!("{RUN}/wind/loads")).await.map_err(|e| anyhow!("{e}"))?;
    let control = router.declare_queryable(format!("{RUN}/sim/control")).await.map_err(|e| anyhow!("{e}"))?;
    let control_task = tokio::spawn(async move {
        let mut askers = Vec::new();
        while let Ok(q) = control.recv_async().await {
            askers.push(q.key_expr().to_string());
            let _ = q.reply(q.key_expr().clone(), "ok").await;
        }
        askers
    });

    // Sessions that must not connect at all: no client certificate, and a certificate of another CA.
    let mut no_cert = shipped_config(&pki, "controller-node.json5", port, None)?;
    no_cert.insert_json5("transport/link/tls/enable_mtls", "false").map_err(|e| anyhow!("{e}"))?;
    let no_cert_result = zenoh::open(no_cert).await;
    assert!(no_cert_result.is_err(), "a session without a client certificate connected to the mTLS router");
    let rogue_result = zenoh::open(shipped_config(&pki, "controller-node.json5", port, Some("rogue"))?).await;
    assert!(rogue_result.is_err(), "a certificate from another CA was accepted");

    // Authenticated sessions: the controller, the wind node (a known identity, wrong role for commands),
    // the operator and an intruder whose certificate the rig's CA signed but whose CN the ACL ignores.
    let controller = open(shipped_config(&pki, "controller-node.json5", port, None)?, "controller").await?;
    let wind = open(shipped_config(&pki, "wind-node.json5", port, None)?, "wind").await?;
    let operator = open(shipped_config(&pki, "operator.json5", port, None)?, "operator").await?;
    let intruder = open(shipped_config(&pki, "controller-node.json5", port, Some("intruder"))?, "intruder").await?;

    // Plant-state readers that publish none themselves (a session's own puts reach its own subscribers
    // locally, without the router): the operator and the server.
    let ctrl_state = operator.declare_subscriber(format!("{RUN}/plant/state")).await.map_err(|e| anyhow!("{e}"))?;
    let server_state = router.declare_subscriber(format!("{RUN}/plant/state")).await.map_err(|e| anyhow!("{e}"))?;
    let ctrl_wind = controller.declare_subscriber(format!("{RUN}/wind/loads")).await.map_err(|e| anyhow!("{e}"))?;
    let intruder_state = intruder.declare_subscriber(format!("{RUN}/plant/state")).await.map_err(|e| anyhow!("{e}"))?;
    // Let the declarations propagate through the router (bounded; a fixed settle time, not a timing test).
    tokio::time::sleep(Duration::from_millis(500)).await;

    // Forbidden publications first, then the allowed ones: when the allowed ones have all arrived, the
    // forbidden ones had every chance to.
    for k in 0..n {
        intruder
            .put(format!("{RUN}/controller/command"), hmc_messages::encode(&command("intruder", k)))
            .await
            .map_err(|e| anyhow!("{e}"))?;
        wind.put(format!("{RUN}/controller/command"), hmc_messages::encode(&command("wind-node", k)))
            .await
            .map_err(|e| anyhow!("{e}"))?;
        let fake = PlantState {
            schema_version: SCHEMA_VERSION,
            seq: k,
            step: 1_000_000 + k,
            configuration: "fake".into(),
            ..Default::default()
        };
        intruder.put(format!("{RUN}/plant/state"), hmc_messages::encode(&fake)).await.map_err(|e| anyhow!("{e}"))?;
        wind.put(format!("{RUN}/plant/state"), hmc_messages::encode(&fake)).await.map_err(|e| anyhow!("{e}"))?;
        controller.put(format!("{RUN}/plant/state"), hmc_messages::encode(&fake)).await.map_err(|e| anyhow!("{e}"))?;
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    for k in 0..n {
        controller
            .put(format!("{RUN}/controller/command"), hmc_messages::encode(&command("hmc-pid", k)))
            .await
            .map_err(|e| anyhow!("{e}"))?;
        let loads = WindLoads { schema_version: SCHEMA_VERSION, seq: k, step: k, ..Default::default() };
        wind.put(format!("{RUN}/wind/loads"), hmc_messages::encode(&loads)).await.map_err(|e| anyhow!("{e}"))?;
        let state = PlantState {
            schema_version: SCHEMA_VERSION,
            seq: k,
            step: k,
            configuration: "hmc".into(),
            ..Default::default()
        };
        router.put(format!("{RUN}/plant/state"), hmc_messages::encode(&state)).await.map_err(|e| anyhow!("{e}"))?;
    }

    let limit = Duration::from_secs(5);
    let commands: Vec<Command> = collect(&plant_commands, limit, |g: &[Command]| {
        g.iter().filter(|c| c.controller_id == "hmc-pid").count() as u64 >= n
    })
    .await;
    let server_wind: Vec<WindLoads> = collect(&plant_wind, limit, |g: &[WindLoads]| g.len() as u64 >= n).await;
    let states: Vec<PlantState> = collect(&ctrl_state, limit, |g: &[PlantState]| {
        g.iter().filter(|s| s.configuration == "hmc").count() as u64 >= n
    })
    .await;
    let peer_wind: Vec<WindLoads> = collect(&ctrl_wind, limit, |g: &[WindLoads]| g.len() as u64 >= n).await;
    // Anything late from the forbidden publishers would show up now.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let commands: Vec<Command> = commands
        .into_iter()
        .chain(collect(&plant_commands, Duration::from_millis(200), |_: &[Command]| false).await)
        .collect();
    let states: Vec<PlantState> = states
        .into_iter()
        .chain(collect(&ctrl_state, Duration::from_millis(200), |_: &[PlantState]| false).await)
        .collect();
    let server_states: Vec<PlantState> =
        collect(&server_state, Duration::from_millis(200), |_: &[PlantState]| false).await;
    let intruder_saw: Vec<PlantState> =
        collect(&intruder_state, Duration::from_millis(200), |_: &[PlantState]| false).await;

    let mut by_sender: BTreeMap<String, u64> = BTreeMap::new();
    for c in &commands {
        *by_sender.entry(c.controller_id.clone()).or_default() += 1;
    }
    // TLS interoperation: server → client, client → server and client → client through the router.
    assert_eq!(by_sender.get("hmc-pid"), Some(&n), "controller commands reaching the plant: {by_sender:?}");
    assert_eq!(server_wind.len() as u64, n, "wind loads reaching the server");
    assert_eq!(peer_wind.len() as u64, n, "wind loads reaching the controller (client to client)");
    assert_eq!(
        states.iter().filter(|s| s.configuration == "hmc").count() as u64,
        n,
        "server plant state reaching a client"
    );
    // The ACL: nobody but the controller commands; nobody but the server puts plant state.
    assert_eq!(by_sender.get("intruder"), None, "intruder commands reached the plant");
    assert_eq!(by_sender.get("wind-node"), None, "wind-node commands reached the plant");
    let fakes = states.iter().filter(|s| s.configuration != "hmc").count();
    assert_eq!(fakes, 0, "fake plant states from clients reached another client");
    let fakes_at_server = server_states.iter().filter(|s| s.configuration != "hmc").count();
    assert_eq!(fakes_at_server, 0, "fake plant states from clients reached the server");
    assert_eq!(server_states.len() as u64, n, "the server's own plant states (local delivery)");
    // An unknown identity cannot even listen.
    // (Its own fakes reach its own subscriber locally; the server's states must not reach it.)
    let leaked = intruder_saw.iter().filter(|s| s.configuration == "hmc").count();
    assert_eq!(leaked, 0, "the intruder received {leaked} of the server's plant states");
    assert_eq!(intruder_saw.len() as u64, n, "the intruder's own fakes, delivered locally (the session works)");

    // sim/control: the operator is answered, the controller, the wind node and the intruder are not.
    let ask = |s: zenoh::Session| async move {
        let replies = s
            .get(format!("{RUN}/sim/control"))
            .timeout(Duration::from_millis(1500))
            .await
            .map_err(|e| anyhow!("{e}"))?;
        let mut ok = 0;
        while let Ok(r) = replies.recv_async().await {
            if r.result().is_ok() {
                ok += 1;
            }
        }
        Ok::<_, anyhow::Error>(ok)
    };
    assert_eq!(ask(operator.clone()).await?, 1, "the operator's sim/control query was not answered");
    assert_eq!(ask(intruder.clone()).await?, 0, "the intruder reached sim/control");
    assert_eq!(ask(wind.clone()).await?, 0, "the wind node reached sim/control");
    assert_eq!(ask(controller.clone()).await?, 0, "the controller reached sim/control");

    // Liveliness: the controller's token is seen, an intruder's spoofed token is not.
    let _ctrl_token = controller
        .liveliness()
        .declare_token(format!("{RUN}/alive/controller-node"))
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let _spoof =
        intruder.liveliness().declare_token(format!("{RUN}/alive/wind-node")).await.map_err(|e| anyhow!("{e}"))?;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let tokens = router
        .liveliness()
        .get(format!("{RUN}/alive/*"))
        .timeout(Duration::from_millis(1000))
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let mut alive = Vec::new();
    while let Ok(r) = tokens.recv_async().await {
        if let Ok(s) = r.result() {
            alive.push(s.key_expr().to_string());
        }
    }
    assert_eq!(alive, vec![format!("{RUN}/alive/controller-node")], "liveliness tokens seen by the server");

    for s in [controller, wind, operator, intruder] {
        let _ = s.close().await;
    }
    let _ = router.close().await;
    let askers = control_task.await.unwrap_or_default();
    assert_eq!(askers.len(), 1, "only the operator's query reached the queryable: {askers:?}");
    let _ = std::fs::remove_dir_all(&dir);
    faults::report(
        "security_acl",
        &[
            ("unauthorised command publications", 2 * n),
            ("unauthorised commands that reached the plant", 0),
            ("unauthorised plant-state publications", 3 * n),
            ("fake plant states that reached another node", 0),
            ("sessions without a valid certificate that connected", 0),
        ],
        started.elapsed(),
    );
    Ok(())
}

// ------------------------------------------------------------------------------------------------
// The real binaries on the HIL configs
// ------------------------------------------------------------------------------------------------

/// `hmc <node> --zenoh-config <shipped config> --run <run> <extra>` as a child process.
fn hil_node(pki: &Pki, port: u16, node: &str, file: &str, run: &str, extra: &[&str]) -> Result<common::Proc> {
    let cfg = shipped_config_file(pki, file, port, None)?;
    let mut args =
        vec![node.to_string(), "--zenoh-config".into(), cfg.display().to_string(), "--run".into(), run.into()];
    args.extend(extra.iter().map(|s| s.to_string()));
    Ok(common::Proc::spawn(&format!("{run}-{node}"), &args))
}

/// The issue-14 failure of the TLS rig: in lockstep every run lost a plant state or a command between
/// step 38 and 1327 (zenoh 1.10's TLS link, eclipse-zenoh/zenoh#2557). On the shipped configs (QUIC with
/// mutual TLS and the ACL), sim-server, wind-node, controller-node and the recorder as separate processes
/// run 6,000 lockstep exchanges to the end: every step answered by both nodes, every state recorded.
#[test]
fn the_hil_configs_run_a_lockstep_run_to_the_end() -> Result<()> {
    let dir = faults::scratch_dir("hil-lockstep")?;
    let pki = Pki::generate(dir.clone())?;
    let port = faults::free_udp_port();
    let run = "hil-ls";
    let duration = 60.0;
    let summary = dir.join("status.json");
    let mcap = dir.join("hil-ls.mcap");
    let sets =
        ["--set".to_string(), "run.pacing=\"lockstep\"".into(), "--set".into(), format!("run.duration={duration}")];
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let summary_s = summary.display().to_string();
    let mut server_args = sets.clone();
    server_args.extend([
        "--require",
        "controller-node",
        "--require",
        "wind-node",
        "--require",
        "recorder",
        "--summary-json",
        &summary_s,
    ]);
    let mut server = hil_node(&pki, port, "sim-server", "sim-server.json5", run, &server_args)?;
    let mut wind = hil_node(&pki, port, "wind-node", "wind-node.json5", run, &sets)?;
    let mut controller = hil_node(&pki, port, "controller-node", "controller-node.json5", run, &sets)?;
    let mcap_s = mcap.display().to_string();
    let mut rec_args = sets.clone();
    rec_args.extend(["--output", &mcap_s]);
    let mut recorder = hil_node(&pki, port, "recorder", "recorder.json5", run, &rec_args)?;
    let logs =
        |procs: &[&common::Proc]| procs.iter().map(|p| format!("--- {}\n{}", p.name, p.log())).collect::<String>();
    let st = server.wait_exit(Duration::from_secs(300));
    let wst = wind.wait_exit(Duration::from_secs(20));
    let cst = controller.wait_exit(Duration::from_secs(20));
    let rst = recorder.wait_exit(Duration::from_secs(20));
    let all = logs(&[&server, &wind, &controller, &recorder]);
    assert!(st.is_some_and(|s| s.success()), "sim-server: {st:?}\n{all}");
    for (name, s) in [("wind-node", wst), ("controller-node", cst), ("recorder", rst)] {
        assert!(s.is_some_and(|s| s.success()), "{name} did not exit cleanly with the run: {s:?}\n{all}");
    }
    let fin: hmc_messages::Status = serde_json::from_slice(&std::fs::read(&summary)?)?;
    let exchanges = (duration / 0.01_f64).round() as u64;
    assert_eq!((fin.state, fin.step), (hmc_messages::RunState::Finished, exchanges), "{all}");
    for topic in ["controller/command", "wind/loads"] {
        let c = fin.inputs.iter().find(|c| c.topic == topic).cloned().unwrap_or_default();
        assert_eq!(c.rejected.values().sum::<u64>(), 0, "{topic}: {c:?}");
        assert!(c.accepted >= exchanges, "{topic}: every step answered: {c:?}");
    }
    let rec = hmc_recordings::read::Recording::open(&mcap)?;
    let steps: Vec<u64> = rec.plant_states()?.iter().map(|s| s.step).collect();
    assert_eq!(steps, (0..=exchanges).collect::<Vec<_>>(), "every plant state recorded once, in order");
    println!(
        "HIL configs over QUIC + mTLS + ACL: lockstep {exchanges} exchanges, round trip p99 {:.0} µs",
        fin.timing.command_latency_p99_us
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// Issue 14: "after the router died, the clients never exited". sim-server (the router) is killed with
/// SIGKILL in the middle of a real-time run on the HIL configs: wind-node and controller-node notice
/// that it is gone (link closed, or its lease of 3 s), wait `RUN_END_CONFIRM_MS` for it to come back, and
/// exit on their own, saying why.
#[test]
fn hil_clients_exit_when_the_router_dies() -> Result<()> {
    let dir = faults::scratch_dir("hil-router-death")?;
    let pki = Pki::generate(dir.clone())?;
    let port = faults::free_udp_port();
    let run = "hil-rd";
    let sets = ["--set", "run.pacing=\"real_time\"", "--set", "run.duration=600"];
    let mut server_args = sets.to_vec();
    server_args.extend(["--require", "controller-node", "--require", "wind-node"]);
    let mut server = hil_node(&pki, port, "sim-server", "sim-server.json5", run, &server_args)?;
    let mut wind = hil_node(&pki, port, "wind-node", "wind-node.json5", run, &sets)?;
    let mut controller = hil_node(&pki, port, "controller-node", "controller-node.json5", run, &sets)?;
    // Running: both clients have connected and the server is stepping (it logs its start).
    common::wait_until(Duration::from_secs(60), "the run to start", || server.log().contains("nodes alive"));
    std::thread::sleep(Duration::from_secs(2));
    assert!(wind.running() && controller.running(), "{}\n{}", wind.log(), controller.log());
    server.kill();
    let lease = Duration::from_millis(3000);
    let confirm = Duration::from_millis(hmc_bus::RUN_END_CONFIRM_MS);
    let bound = lease + confirm + Duration::from_secs(10);
    let wst = wind.wait_exit(bound);
    let cst = controller.wait_exit(bound);
    let logs = format!("--- wind-node\n{}\n--- controller-node\n{}", wind.log(), controller.log());
    assert!(wst.is_some(), "wind-node still runs {bound:?} after the router died\n{logs}");
    assert!(cst.is_some(), "controller-node still runs {bound:?} after the router died\n{logs}");
    for (name, log) in [("wind-node", wind.log()), ("controller-node", controller.log())] {
        assert!(log.contains("sim-server left the bus"), "{name} does not say why it stopped:\n{log}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
