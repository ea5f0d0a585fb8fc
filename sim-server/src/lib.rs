//! # hmc-sim-server — the co-simulation server
//!
//! Steps the plant ([`simulator::Simulator`], by default the 6-DOF model of `hmc-plant`) and meets the other
//! nodes only on Zenoh:
//!
//! - publishes `plant/state` every exchange; subscribes to `wind/loads` and `controller/command`;
//! - publishes `sim/status` and `sim/clock` at 10 Hz and on every change of run state;
//! - answers `sim/control` queries (start, pause, resume, stop, reset, get scenario, get status);
//! - declares `alive/sim-server` and watches `alive/*` to know which nodes are up.
//!
//! Pacing (`run.pacing`):
//! - **lockstep**: publish state k, wait for the wind loads and the command answering k, advance. As fast as
//!   the slowest node allows; deterministic (same scenario and seed ⇒ byte-identical state payloads). A
//!   node that does not answer within `run.lockstep_timeout` stops the run with an error naming the node and
//!   the step (`run.on_node_loss = "fail"`), or is waited for (`"wait"`).
//! - **real time**: each exchange starts on the wall clock (scaled by `run.real_time_factor`) and uses the
//!   newest inputs (zero-order hold), never waiting for a peer. Late, missing and stale inputs, overruns,
//!   step-start jitter, lag and the state→command round trip are in the status and the final summary.
//!
//! Watchdog (real time): no valid command for `run.watchdog_timeout` (100 ms) ⇒ the plant is stepped with
//! `command = None`, the actuators' safe state, and `flags.safe_state` is set in the published state until
//! commands resume. Details in docs/runtime.md.

pub mod control;
pub mod histogram;
pub mod inputs;
pub mod local;
pub mod presence;
pub mod simulator;
pub mod stepper;
pub mod summary;

pub use summary::print_summary;

use std::path::PathBuf;
use std::sync::{mpsc, Arc};
use std::time::Duration;

use anyhow::{anyhow, Context, Result};
use hmc_bus::{decode_unclassified, CommonArgs, InputStats, Mode, NodeHandle};
use hmc_messages::scenario::Scenario;
use hmc_messages::{encode, Command, HubMotion, RunState, Status, WindLoads, SCHEMA_VERSION};
use zenoh::Wait;

use control::ControlShared;
use inputs::{Arrival, Input};
use simulator::{PlantSimulator, Simulator};
use stepper::{Expectations, Stepper, COMMAND_TOPIC, HUB_TOPIC, WIND_TOPIC};

/// Name of this node (liveliness token `alive/sim-server`).
pub const NODE_NAME: &str = "sim-server";

/// Time the server stays on the bus after the run ended, so that every node sees the final status \[ms\].
pub const LINGER_MS: u64 = 300;

/// Command-line arguments of `hmc sim-server`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimServerArgs {
    /// Shared node arguments (Zenoh, run prefix, scenario, overrides, log level).
    #[command(flatten)]
    pub common: CommonArgs,
    /// Wait for a `start` request on `sim/control` before stepping.
    #[arg(long)]
    pub wait_start: bool,
    /// Also wait for this node's liveliness token before stepping (repeatable), e.g. `--require recorder`.
    #[arg(long = "require", value_name = "NODE")]
    pub require: Vec<String>,
    /// Show a progress bar on stderr (lockstep).
    #[arg(long)]
    pub progress: bool,
    /// Run id reported in status (default: `--run`, else `--prefix`, else the scenario's `run.name`).
    #[arg(long)]
    pub run_id: Option<String>,
    /// Write the final status (JSON, the `Status` payload) to this file.
    #[arg(long, value_name = "FILE.json")]
    pub summary_json: Option<PathBuf>,
    /// Answer this node's part in this process instead of waiting for it on the bus (repeatable: `wind`,
    /// `controller`); its topics are still published for the recorder. `hmc run --wind in-process` sets it.
    #[arg(long = "in-process", value_enum, value_name = "NODE")]
    pub in_process: Vec<local::LocalPart>,
}

/// The run id reported in status: `--run-id`, else the run the topics are named after (`--run`, or the
/// `--prefix`), else the scenario's `run.name`.
pub fn run_id(args: &SimServerArgs, scenario: &Scenario) -> String {
    let z = &args.common.zenoh;
    args.run_id
        .clone()
        .or_else(|| z.run.clone())
        .or_else(|| z.prefix.clone())
        .unwrap_or_else(|| scenario.run.name.clone())
}

/// Run the server with the plant of `hmc-plant` until the run ends. Errors when the run failed.
pub async fn run(args: SimServerArgs) -> Result<()> {
    run_with_local(args, |_, _| Ok(None)).await
}

/// [`run`], with the nodes `--in-process` names built by `local` from the scenario (the `hmc` binary gives
/// the wind node's and the controller's libraries).
pub async fn run_with_local(
    args: SimServerArgs,
    local: impl FnOnce(&Scenario, &[local::LocalPart]) -> Result<Option<Box<dyn local::LocalNodes>>>,
) -> Result<()> {
    let scenario = args.common.scenario()?;
    let sim = PlantSimulator::new(&scenario)?;
    let nodes = if args.in_process.is_empty() { None } else { local(&scenario, &args.in_process)? };
    if !args.in_process.is_empty() && nodes.is_none() {
        return Err(anyhow!(
            "--in-process {:?}: this build has no in-process nodes; run `hmc sim-server`",
            args.in_process
        ));
    }
    let status = serve_with_local(&args, scenario, Box::new(sim), nodes).await?;
    match status.state {
        RunState::Failed => Err(anyhow!("run failed: {}", status.error.unwrap_or_default())),
        _ => Ok(()),
    }
}

/// Run the server with any [`Simulator`]; returns the final status (Finished, Stopped or Failed).
pub async fn serve(args: &SimServerArgs, scenario: Scenario, sim: Box<dyn Simulator>) -> Result<Status> {
    serve_with_local(args, scenario, sim, None).await
}

/// [`serve`], with some nodes answered in this process ([`local`]): their topics are published from here
/// and not subscribed, their liveliness tokens not waited for.
pub async fn serve_with_local(
    args: &SimServerArgs,
    scenario: Scenario,
    sim: Box<dyn Simulator>,
    local: Option<Box<dyn local::LocalNodes>>,
) -> Result<Status> {
    let local_wind = local.as_ref().is_some_and(|l| l.wind());
    let local_controller = local.as_ref().is_some_and(|l| l.controller());
    let topics = args.common.topics(&scenario);
    let run_id = run_id(args, &scenario);
    let session = hmc_bus::open_session(&args.common.zenoh, Mode::Router).await?;
    tracing::info!(
        "sim-server on {} (prefix {}), {:?}, {} s, exchange {} s, plant step {} s",
        args.common.zenoh.endpoint,
        topics.prefix(),
        scenario.run.pacing,
        scenario.run.duration,
        scenario.run.exchange_interval,
        scenario.run.plant_step
    );

    // Inputs: decode in the callback (counting the rejected), hand valid messages to the stepping thread,
    // which counts each as accepted, stale or wrong_step once it knows which exchange it answers.
    let node = NodeHandle::declare(&session, &topics, NODE_NAME).await?;
    let (tx, rx) = mpsc::channel::<Input>();
    let stats: InputStats = node.stats.clone();
    let _wind_sub = if local_wind {
        None
    } else {
        let tx = tx.clone();
        let stats = stats.clone();
        session
            .declare_subscriber(topics.wind_loads())
            .callback(move |sample| {
                let at = std::time::Instant::now();
                if let Some(msg) = decode_unclassified::<WindLoads>(&stats, WIND_TOPIC, &sample.payload().to_bytes()) {
                    let _ = tx.send(Input::Wind(Arrival { msg, at }));
                }
            })
            .await
            .map(Some)
            .map_err(|e| anyhow!("subscribe {}: {e}", topics.wind_loads()))?
    };
    let _cmd_sub = if local_controller {
        None
    } else {
        let tx = tx.clone();
        let stats = stats.clone();
        session
            .declare_subscriber(topics.command())
            .callback(move |sample| {
                let at = std::time::Instant::now();
                if let Some(msg) = decode_unclassified::<Command>(&stats, COMMAND_TOPIC, &sample.payload().to_bytes()) {
                    let _ = tx.send(Input::Command(Arrival { msg, at }));
                }
            })
            .await
            .map(Some)
            .map_err(|e| anyhow!("subscribe {}: {e}", topics.command()))?
    };
    // The moving hub (issue #20): its samples go to the stepper by step.
    let moving_hub = scenario.hub.source != hmc_messages::scenario::HubSource::None;
    let (hub_tx, hub_rx) = mpsc::channel::<HubMotion>();
    let local = match local {
        Some(nodes) => {
            let hub = (local_wind && moving_hub).then(|| hub_tx.clone());
            Some(local::Local::new(nodes, &session, &topics, scenario.run.pacing, tx.clone(), hub)?)
        }
        None => None,
    };
    drop(tx);
    let _hub_sub = if moving_hub && !local_wind {
        let stats = stats.clone();
        Some(
            session
                .declare_subscriber(topics.hub_motion())
                .callback(move |sample| {
                    if let Some(msg) = decode_unclassified::<HubMotion>(&stats, HUB_TOPIC, &sample.payload().to_bytes())
                    {
                        let _ = hub_tx.send(msg);
                    }
                })
                .await
                .map_err(|e| anyhow!("subscribe {}: {e}", topics.hub_motion()))?,
        )
    } else {
        drop(hub_tx);
        None
    };

    // Presence of the other nodes.
    let presence = presence::Presence::track(&session, &topics).await?;

    // Control queryable.
    let initial = Status {
        schema_version: SCHEMA_VERSION,
        run_id: run_id.clone(),
        pacing: scenario.run.pacing,
        duration: scenario.run.duration,
        real_time_factor: scenario.run.real_time_factor,
        ..Default::default()
    };
    let scenario_json = serde_json::to_value(&scenario).context("scenario as JSON")?;
    let control = Arc::new(ControlShared::new(args.wait_start, initial, scenario_json));
    let control_task = control::serve(&session, &topics, control.clone()).await?;

    // Real time: the receive path (Zenoh's I/O threads, the callbacks) under SCHED_FIFO below the stepping
    // thread, and the busy-poll option (run.realtime_priority, run.busy_poll); nothing in lockstep.
    let _realtime = hmc_bus::realtime::prepare(&scenario.run, NODE_NAME);

    // The stepping thread.
    let pubs = stepper::publishers(&session, &topics, scenario.run.pacing)?;
    let mut expect = Expectations::from_scenario(&scenario, &args.require);
    expect.alive.retain(|n| !(local_wind && n == "wind-node" || local_controller && n == "controller-node"));
    let stepper = Stepper::new(
        scenario,
        run_id,
        sim,
        Box::new(pubs),
        rx,
        stats.clone(),
        presence.alive(),
        control.clone(),
        expect,
        args.progress,
    );
    let stepper = if moving_hub { stepper.with_hub_input(hub_rx) } else { stepper };
    let stepper = match local {
        Some(l) => stepper.with_local(l),
        None => stepper,
    };
    let (done_tx, done_rx) = tokio::sync::oneshot::channel();
    std::thread::Builder::new()
        .name("hmc-stepper".into())
        .spawn(move || {
            let outcome = stepper.run();
            let _ = done_tx.send(outcome);
        })
        .context("cannot start the stepping thread")?;

    let mut done_rx = done_rx;
    let outcome = tokio::select! {
        o = &mut done_rx => o,
        _ = hmc_bus::shutdown_signal() => {
            tracing::info!("signal: stopping");
            control.request_stop();
            done_rx.await
        }
    }
    .map_err(|_| anyhow!("the stepping thread ended without an outcome"))?;
    let status = outcome.status;
    node.set_state(&format!("{:?}", status.state).to_lowercase(), status.error.clone());

    print_summary(&status);
    if let Some(path) = &args.summary_json {
        std::fs::write(path, serde_json::to_vec_pretty(&status)?)
            .with_context(|| format!("cannot write summary {}", path.display()))?;
    }
    // Let every node see the final status, then leave the bus.
    tokio::time::sleep(Duration::from_millis(LINGER_MS)).await;
    let _ =
        session.put(topics.status(), encode(&status)).congestion_control(zenoh::qos::CongestionControl::Block).wait();
    node.close().await;
    control_task.abort();
    drop(presence);
    presence::wait_for_nodes_to_leave(&session, &topics).await;
    let _ = session.close().await;
    Ok(status)
}
