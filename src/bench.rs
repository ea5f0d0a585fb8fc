//! `hmc bench lockstep|realtime`: runtime figures with all four processes (docs/BENCHMARKS.md, "Runtime").
//!
//! A benchmark, not a test: it launches a real run ([`crate::launcher::launch`]) and prints what sim-server
//! measured (its final `Status.timing`), beside the limit the transport sets in the same session: a bare
//! Zenoh ping-pong with the runtime's topology (this process as the router, like sim-server; one client
//! process echoing, like a node), a plant state's payload size and the same express, blocking publishers
//! (issue #16, item 1). `hmc bench bare` runs the ping-pong alone. `hmc bench lockstep` then prints where an
//! exchange's time goes ([`crate::breakdown`]).

use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context as _, Result};
use hmc_bus::{Mode, ZenohArgs};
use hmc_messages::Status;

use crate::launcher::{free_port, launch, NodeImpl, RunArgs};

/// Which benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchKind {
    /// Lockstep exchanges per second (plant, wind, controller, recorder as separate processes).
    Lockstep,
    /// Real time at 1 kHz plant / 100 Hz exchange: step-start jitter, overruns, state→command round trip.
    Realtime,
    /// The bare Zenoh round trip alone (router ↔ client echo, a plant state's payload, express).
    Bare,
}

/// Arguments of `hmc bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Which benchmark.
    #[arg(value_enum)]
    pub kind: BenchKind,
    /// Simulated duration \[s\] (default: 60 s).
    #[arg(long, default_value_t = 60.0)]
    pub duration: f64,
    /// Node implementations: `real` (wind field, aerodynamics, HMC controller) or `null` (zero loads and
    /// neutral commands: the transport and plant cost alone).
    #[arg(long, value_enum, default_value_t = NodeImpl::Real)]
    pub nodes: NodeImpl,
    /// Run without the recorder.
    #[arg(long)]
    pub no_recorder: bool,
    /// The scenario (`--scenario`, `--set`): laid over the reference, then the benchmark's own keys (duration,
    /// pacing), then the `--set`s again so that they win.
    #[command(flatten)]
    pub scenario: hmc_messages::scenario::ScenarioArgs,
    /// Wall time of the bare Zenoh ping-pong measured before the run \[s\] (0: skip it).
    #[arg(long, default_value_t = 10.0)]
    pub bare_seconds: f64,
}

/// The breakdown's warm-up (exchanges run before timing: the controller and the sway settle) and length.
const BREAKDOWN_WARM_UP: usize = 500;
/// See [`BREAKDOWN_WARM_UP`].
const BREAKDOWN_EXCHANGES: usize = 3000;

/// The bare transport's round trip, measured on the runtime's topology.
#[derive(Debug, Clone, PartialEq)]
pub struct BareRoundTrip {
    /// Payload size \[bytes\] (a plant state's JSON).
    pub payload: usize,
    /// Round trips measured.
    pub round_trips: usize,
    /// Round trips per second of wall time.
    pub per_s: f64,
    /// Round-trip percentiles \[µs\].
    pub p50_us: f64,
    /// 99th percentile \[µs\].
    pub p99_us: f64,
    /// Largest \[µs\].
    pub max_us: f64,
}

/// Size of a plant-state payload of the scenario as sent mid-run (after the breakdown's warm-up of the
/// in-process co-simulation: the initial state at rest, with its many zeros, encodes ≈ 40 % shorter).
fn plant_state_payload(args: &hmc_messages::scenario::ScenarioArgs) -> Result<usize> {
    let scenario = args.load().map_err(|e| anyhow!("{e}"))?;
    Ok(crate::breakdown::measure(&scenario, BREAKDOWN_WARM_UP, 1)?.state_bytes)
}

/// The percentile `q` (0–1) of sorted values (nearest rank).
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// Ping-pong for `duration` of wall time: this process is the router (sim-server's role) and publishes a
/// `payload`-byte ping; `hmc null-node --role pong` (a client process, a node's role) echoes it. Each ping
/// carries its sequence number in its first 8 bytes, so a late echo of the warm-up is never counted.
pub async fn bare_round_trip(payload: usize, duration: Duration) -> Result<BareRoundTrip> {
    let port = free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let prefix = format!("hmc/bench-bare-{}", std::process::id());
    let zargs = ZenohArgs {
        endpoint: endpoint.clone(),
        mode: Some(Mode::Router),
        zenoh_config: None,
        run: None,
        prefix: Some(prefix.clone()),
    };
    let session = hmc_bus::open_session(&zargs, Mode::Router).await?;
    let (ping_key, pong_key) = crate::null_node::bare_keys(&prefix);
    let sub = session.declare_subscriber(pong_key).await.map_err(hmc_bus::zerr("subscribe bare/pong"))?;
    let publisher = session
        .declare_publisher(ping_key)
        .express(true)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .await
        .map_err(hmc_bus::zerr("declare bare/ping"))?;
    let exe = std::env::current_exe().context("cannot find the hmc executable for the echo process")?;
    let _echo = tokio::process::Command::new(exe)
        .args(["null-node", "--role", "pong", "--endpoint", &endpoint, "--prefix", &prefix, "--log", "warn"])
        .stdin(std::process::Stdio::null())
        .kill_on_drop(true)
        .spawn()
        .context("cannot start the echo process (hmc null-node --role pong)")?;
    let mut buf = vec![b' '; payload.max(8)];
    let mut seq = 0u64;
    let ping = |seq: u64, buf: &mut Vec<u8>| {
        buf[..8].copy_from_slice(&seq.to_le_bytes());
        buf.clone()
    };
    let answered = |bytes: &[u8], seq: u64| bytes.len() >= 8 && bytes[..8] == seq.to_le_bytes();
    // Warm-up: ping until the echo answers (it connects and subscribes first), then 100 round trips.
    let ready_by = Instant::now() + Duration::from_secs(20);
    'ready: loop {
        seq += 1;
        publisher.put(ping(seq, &mut buf)).await.map_err(hmc_bus::zerr("put bare/ping"))?;
        let wait_until = Instant::now() + Duration::from_millis(100);
        while let Ok(Ok(s)) = tokio::time::timeout_at(wait_until.into(), sub.recv_async()).await {
            if answered(&s.payload().to_bytes(), seq) {
                break 'ready;
            }
        }
        if Instant::now() > ready_by {
            bail!("the echo process did not answer within 20 s on {endpoint}");
        }
    }
    let mut rtt_us = Vec::new();
    let start = Instant::now();
    let mut warm = 100;
    while start.elapsed() < duration || warm > 0 {
        seq += 1;
        let t0 = Instant::now();
        publisher.put(ping(seq, &mut buf)).await.map_err(hmc_bus::zerr("put bare/ping"))?;
        loop {
            let s = tokio::time::timeout(Duration::from_secs(5), sub.recv_async())
                .await
                .map_err(|_| anyhow!("no echo of ping {seq} within 5 s"))?
                .map_err(hmc_bus::zerr("bare/pong"))?;
            if answered(&s.payload().to_bytes(), seq) {
                break;
            }
        }
        if warm > 0 {
            warm -= 1;
            if warm == 0 {
                rtt_us.clear();
            }
            continue;
        }
        rtt_us.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    let wall: f64 = rtt_us.iter().sum::<f64>() * 1e-6;
    let _ = session.close().await;
    rtt_us.sort_by(f64::total_cmp);
    Ok(BareRoundTrip {
        payload: buf.len(),
        round_trips: rtt_us.len(),
        per_s: rtt_us.len() as f64 / wall.max(f64::MIN_POSITIVE),
        p50_us: percentile(&rtt_us, 0.5),
        p99_us: percentile(&rtt_us, 0.99),
        max_us: rtt_us.last().copied().unwrap_or(f64::NAN),
    })
}

fn print_bare(b: &BareRoundTrip) {
    println!(
        "bare Zenoh round trip (router ↔ client echo, {} B payload, express): {} round trips, {:.0}/s, p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
        b.payload, b.round_trips, b.per_s, b.p50_us, b.p99_us, b.max_us
    );
}

/// Run the benchmark and print its figures.
pub async fn run(args: BenchArgs) -> Result<()> {
    // The lockstep breakdown's in-process exchanges also give the mid-run state's size for the bare ping.
    let breakdown = if args.kind == BenchKind::Lockstep && args.nodes == NodeImpl::Real {
        let scenario = args.scenario.load().map_err(|e| anyhow!("{e}"))?;
        Some(crate::breakdown::measure(&scenario, BREAKDOWN_WARM_UP, BREAKDOWN_EXCHANGES)?)
    } else {
        None
    };
    let bare = if args.bare_seconds > 0.0 || args.kind == BenchKind::Bare {
        let payload = match &breakdown {
            Some(b) => b.state_bytes,
            None => plant_state_payload(&args.scenario)?,
        };
        let b = bare_round_trip(payload, Duration::from_secs_f64(args.bare_seconds.max(1.0))).await?;
        print_bare(&b);
        Some(b)
    } else {
        None
    };
    if args.kind == BenchKind::Bare {
        return Ok(());
    }
    let mut overrides = vec![format!("run.duration={}", args.duration)];
    if args.kind == BenchKind::Realtime {
        overrides.extend([
            "run.pacing=\"real_time\"".into(),
            "run.plant_step=0.001".into(),
            "run.exchange_interval=0.01".into(),
        ]);
    }
    overrides.extend(args.scenario.overrides.iter().cloned());
    let dir = std::env::temp_dir().join(format!("hmc-bench-{}", std::process::id()));
    let run = RunArgs {
        scenario: hmc_messages::scenario::ScenarioArgs { file: args.scenario.file.clone(), overrides },
        external_controller: false,
        require: Vec::new(),
        no_recorder: args.no_recorder,
        output: Some(dir.join("bench.mcap")),
        overwrite: true,
        run_id: Some(format!("bench-{}", std::process::id())),
        port: None,
        zenoh_config: None,
        no_progress: true,
        log: "warn".into(),
        wind: args.nodes,
        controller: args.nodes,
        live: false,
        live_port: 0,
    };
    let out = launch(&run).await?;
    let _ = std::fs::remove_dir_all(&dir);
    let Some(s) = &out.status else { bail!("sim-server wrote no final status") };
    print_figures(args.kind, args.nodes, s, bare.as_ref());
    if let Some(b) = breakdown.as_ref().filter(|_| s.timing.exchanges_per_s > 0.0) {
        crate::breakdown::print(b, 1e6 / s.timing.exchanges_per_s, bare.as_ref().map(|b| b.p50_us));
    }
    if !out.success() {
        bail!("the benchmark run did not finish cleanly (failed nodes: {:?})", out.failed);
    }
    Ok(())
}

fn print_figures(kind: BenchKind, nodes: NodeImpl, s: &Status, bare: Option<&BareRoundTrip>) {
    let t = &s.timing;
    let ratio = |x: f64, limit: Option<f64>| {
        limit.map(|l| format!("   ({:.2}× the bare round trip)", x / l)).unwrap_or_default()
    };
    println!(
        "bench {kind:?} ({nodes:?} nodes): {:?} after {} exchanges, {:.1} s simulated",
        s.state, s.step, s.sim_time
    );
    println!(
        "  exchanges per second        {:>10.0}{}",
        t.exchanges_per_s,
        ratio(t.exchanges_per_s, bare.map(|b| b.per_s))
    );
    println!("  plant step per exchange     {:>10.1} µs", t.plant_step_us);
    if kind == BenchKind::Realtime {
        println!("  step-start jitter p50       {:>10.0} µs", t.jitter_p50_us);
        println!("  step-start jitter p99       {:>10.0} µs", t.jitter_p99_us);
        println!("  step-start jitter max       {:>10.0} µs", t.jitter_max_us);
        println!("  overruns                    {:>10}", t.overruns);
        println!("  real-time lag max           {:>10.6} s", t.lag_max_s);
    }
    println!(
        "  state→command round trip p50 {:>9.0} µs{}",
        t.command_latency_p50_us,
        ratio(t.command_latency_p50_us, bare.map(|b| b.p50_us))
    );
    println!(
        "  state→command round trip p99 {:>9.0} µs{}",
        t.command_latency_p99_us,
        ratio(t.command_latency_p99_us, bare.map(|b| b.p99_us))
    );
    println!("  state→command round trip max {:>9.0} µs", t.command_latency_max_us);
    for i in &s.inputs {
        println!(
            "  {}: accepted {}, rejected {}, late {}, missing {}, stale {}",
            i.topic,
            i.accepted,
            i.rejected.values().sum::<u64>(),
            i.late,
            i.missing,
            i.stale
        );
    }
}
