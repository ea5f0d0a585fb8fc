//! # hmc-controller-node — an hmc-control controller on the bus
//!
//! [`run`] subscribes `plant/state`, answers every accepted state with one `controller/command` for the same
//! step, declares liveliness `alive/controller-node`, publishes `node/controller-node/status` at 1 Hz, answers
//! `<prefix>/controller/control` queries (`{"request":"reset"}`), and exits on Ctrl-C/SIGTERM or when
//! `sim/status` reports finished/stopped/failed. docs/controller-contract.md is the contract it follows.
//!
//! With `controller.kind = "fmu"` the controller is an FMI 2.0 or 3.0 co-simulation FMU ([`fmu`], docs/fmi.md), stepped
//! on a thread of its own with a time bound; its counted faults appear in the node status (`faults`).
//!
//! (`hmc design`, the linear design toolkit on the command line, is `hmc_studies::design_command`: offline
//! tooling with plots, not part of the real-time node.)

pub mod fmu;

/// The controller library, re-exported for the root package's integration tests and for users.
pub use hmc_control;

use anyhow::{anyhow, Result};
use hmc_bus::{decode_counted, CommonArgs, Mode, NodeHandle};
use hmc_control::{from_scenario, ControlError};
use hmc_messages::{ControlReply, ControlRequest, Pacing, PlantState, SCHEMA_VERSION};
use zenoh::Wait;

/// Node name: liveliness `alive/<NODE_NAME>`, status `node/<NODE_NAME>/status`.
pub const NODE_NAME: &str = "controller-node";

/// Key (under the run prefix) of the controller node's control queryable.
pub const CONTROL_KEY: &str = "controller/control";

/// Arguments of the controller node.
#[derive(Debug, Clone, clap::Args)]
pub struct ControllerNodeArgs {
    /// Zenoh, run prefix, scenario and log arguments shared by every node.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Run the controller node until the run ends or the process is signalled.
pub async fn run(args: ControllerNodeArgs) -> Result<()> {
    let scenario = args.common.scenario()?;
    let topics = args.common.topics(&scenario);
    let mut controller = match from_scenario(&scenario) {
        Ok(c) => NodeController::Lib(c, None),
        Err(ControlError::Fmu) => NodeController::Fmu(
            fmu::FmuWorker::start(&scenario)
                .await
                .map_err(|e| anyhow!("cannot run controller.fmu = \"{}\": {e}", scenario.controller.fmu))?,
        ),
        Err(ControlError::External) => {
            return Err(anyhow!(
                "scenario has controller.kind = \"external\": the built-in controller-node does not run; \
                 start your own controller (docs/controller-contract.md) or set controller.kind = \"hmc\""
            ))
        }
        Err(e) => return Err(anyhow!("cannot build the controller: {e}")),
    };
    let session = hmc_bus::open_session(&args.common.zenoh, Mode::Client).await?;
    let node = NodeHandle::declare(&session, &topics, NODE_NAME).await?;
    let state_key = topics.plant_state();
    // Feed-forward controllers (hmc_control::FeedForwardController) read the wind loads. The others do not
    // subscribe: one message less routed to this process and one wake-up less per exchange (issue #16).
    let loads_sub = if controller.uses_wind_loads() {
        Some(session.declare_subscriber(topics.wind_loads()).await.map_err(hmc_bus::zerr("subscribe wind/loads"))?)
    } else {
        None
    };
    let publisher = session
        .declare_publisher(topics.command())
        .congestion_control(hmc_bus::data_congestion(scenario.run.pacing))
        .await
        .map_err(hmc_bus::zerr("declare controller/command"))?;
    let publisher = std::sync::Arc::new(publisher);
    // Lockstep with a library controller that reads only the state: each state is answered inside the Zenoh
    // subscriber callback, on the thread that received it, so the command leaves without waking this task
    // (one thread wake-up less per exchange, issue #16). An FMU (stepped on its own thread, with a time
    // bound), a controller that waits for the wind loads, and real time answer on this task.
    let (sub, answering) = match controller {
        NodeController::Lib(c, _) if scenario.run.pacing == Pacing::Lockstep && !c.uses_wind_loads() => {
            let answerer = std::sync::Arc::new(std::sync::Mutex::new(CallbackAnswerer {
                controller: c,
                publisher: publisher.clone(),
                counters: node.counters(),
                seq: 0,
            }));
            controller = NodeController::OnCallback(answerer.clone());
            let sub = session
                .declare_subscriber(&state_key)
                .callback(move |sample| {
                    answerer.lock().unwrap_or_else(|p| p.into_inner()).answer(&sample.payload().to_bytes())
                })
                .await
                .map_err(hmc_bus::zerr("subscribe plant/state"))?;
            (None, Some(sub))
        }
        other => {
            controller = other;
            (Some(session.declare_subscriber(&state_key).await.map_err(hmc_bus::zerr("subscribe plant/state"))?), None)
        }
    };
    let control_key = format!("{}/{CONTROL_KEY}", topics.prefix());
    let queryable =
        session.declare_queryable(&control_key).await.map_err(hmc_bus::zerr("declare controller/control"))?;
    // Real time: this process's threads under SCHED_FIFO, busy-poll if asked (run.realtime_priority, run.busy_poll).
    let _realtime = hmc_bus::realtime::prepare(&scenario.run, NODE_NAME);
    tracing::info!(
        id = controller.id(),
        kind = ?scenario.controller.kind,
        prefix = topics.prefix(),
        "controller-node running"
    );
    let run_end = hmc_bus::wait_for_run_end(&session, &topics);
    tokio::pin!(run_end);
    let mut seq = 0u64;
    let mut result = Ok(());
    let timing =
        StepTiming { real_time: scenario.run.pacing != Pacing::Lockstep, interval: scenario.run.exchange_interval };
    // Lockstep with a controller that reads the wind loads: state k waits here until `wind/loads` k has
    // arrived (the wind node answers state k in parallel), so the co-simulation is as deterministic as the
    // in-process runners. After `load_wait` without them the state is answered anyway, once reported.
    let wait_for_loads = controller.uses_wind_loads() && scenario.run.pacing == Pacing::Lockstep;
    let load_wait = std::time::Duration::from_secs_f64(0.5 * scenario.run.lockstep_timeout);
    let mut pending: Option<(PlantState, tokio::time::Instant)> = None;
    let mut loads_step: Option<u64> = None;
    let mut late_loads_reported = false;
    loop {
        let deadline = pending.as_ref().map(|p| p.1);
        let ready = pending.as_ref().is_some_and(|(st, _)| loads_step.is_some_and(|k| k >= st.step));
        if ready {
            if let Some((state, _)) = pending.take() {
                if let Err(e) = answer(&mut controller, &state, &publisher, &node, &mut seq, &timing).await {
                    result = Err(e);
                    break;
                }
            }
            continue;
        }
        tokio::select! {
            _ = async { if let Some(d) = deadline { tokio::time::sleep_until(d).await } }, if deadline.is_some() => {
                if let Some((state, _)) = pending.take() {
                    if !late_loads_reported {
                        tracing::warn!(
                            step = state.step,
                            "no wind/loads for this step after {:.2} s: answering with the last loads received \
                             (is the wind node running? the run stays lockstep but this step is not reproducible)",
                            load_wait.as_secs_f64()
                        );
                        late_loads_reported = true;
                    }
                    if let Err(e) = answer(&mut controller, &state, &publisher, &node, &mut seq, &timing).await {
                        result = Err(e);
                        break;
                    }
                }
            }
            r = &mut run_end => {
                if let Err(e) = r {
                    tracing::warn!("status watch ended: {e}");
                }
                break;
            }
            s = hmc_bus::next_sample(sub.as_ref()) => {
                let Ok(sample) = s else {
                    result = Err(anyhow!("plant/state subscriber closed"));
                    break;
                };
                let bytes = sample.payload().to_bytes();
                let Some(state) = decode_counted::<PlantState>(&node.stats, "plant/state", &bytes) else { continue };
                if wait_for_loads && loads_step.is_none_or(|k| k < state.step) {
                    // A newer state replaces an unanswered one (the plant was reset or moved on).
                    pending = Some((state, tokio::time::Instant::now() + load_wait));
                } else if let Err(e) = answer(&mut controller, &state, &publisher, &node, &mut seq, &timing).await {
                    result = Err(e);
                    break;
                }
            }
            l = hmc_bus::next_sample(loads_sub.as_ref()) => {
                let Ok(sample) = l else { continue };
                let bytes = sample.payload().to_bytes();
                if let Some(loads) = decode_counted::<hmc_messages::WindLoads>(&node.stats, "wind/loads", &bytes) {
                    // A plant reset starts the steps again: loads of an earlier step are the new ones.
                    loads_step = Some(loads.step);
                    controller.on_wind_loads(&loads);
                }
            }
            q = queryable.recv_async() => {
                let Ok(query) = q else { continue };
                let bytes = query.payload().map(|p| p.to_bytes().to_vec()).unwrap_or_default();
                let (ok, message) = match hmc_messages::decode::<ControlRequest>(&bytes) {
                    Ok(ControlRequest::Reset) => match controller.reset().await {
                        Ok(()) => {
                            tracing::info!("controller reset on request");
                            (true, "controller reset: integrators and filters cleared, next command bumpless".to_string())
                        }
                        Err(e) => {
                            tracing::error!("controller reset failed: {e}");
                            (false, format!("controller reset failed: {e}"))
                        }
                    },
                    Ok(other) => (false, format!("controller-node only accepts reset, not {other:?}")),
                    Err(e) => (false, format!("bad request: {e}")),
                };
                let reply = ControlReply { schema_version: SCHEMA_VERSION, ok, message, status: None, scenario: None };
                if let Err(e) = query.reply(query.key_expr().clone(), hmc_messages::encode(&reply)).await {
                    tracing::warn!("reply on {control_key}: {e}");
                }
            }
        }
    }
    drop(answering);
    if let NodeController::OnCallback(a) = &controller {
        seq = a.lock().unwrap_or_else(|p| p.into_inner()).seq;
    }
    node.set_state(if result.is_ok() { "finished" } else { "failed" }, result.as_ref().err().map(|e| e.to_string()));
    node.close().await;
    let _ = session.close().await;
    tracing::info!(commands = seq, "controller-node stopped");
    result
}

/// How the node is paced, for the FMU's overrun count.
struct StepTiming {
    real_time: bool,
    interval: f64,
}

/// The controller the node runs: a library controller, or an FMU on its own thread.
enum NodeController {
    /// A library controller and the `wind/loads` received since its last update (passed with the next state).
    Lib(Box<dyn hmc_control::Controller>, Option<hmc_messages::WindLoads>),
    Fmu(fmu::FmuWorker),
    /// A library controller answering in the subscriber callback (lockstep).
    OnCallback(std::sync::Arc<std::sync::Mutex<CallbackAnswerer>>),
}

/// A library controller and the command publisher, answering each `plant/state` payload on the thread
/// that received it.
struct CallbackAnswerer {
    controller: Box<dyn hmc_control::Controller>,
    publisher: std::sync::Arc<zenoh::pubsub::Publisher<'static>>,
    counters: hmc_bus::NodeCounters,
    /// Commands published (the next command's `seq`).
    seq: u64,
}

impl CallbackAnswerer {
    fn answer(&mut self, bytes: &[u8]) {
        let Some(state) = decode_counted::<PlantState>(&self.counters.stats, "plant/state", bytes) else { return };
        let Some(mut cmd) = self.controller.update(&state, None) else { return };
        cmd.seq = self.seq;
        self.seq += 1;
        match self.publisher.put(hmc_messages::encode(&cmd)).wait() {
            Ok(()) => self.counters.count_published("controller/command"),
            Err(e) => tracing::warn!("publish controller/command for step {}: {e}", state.step),
        }
    }
}

impl NodeController {
    fn id(&self) -> String {
        match self {
            NodeController::Lib(c, _) => c.id().to_string(),
            NodeController::Fmu(f) => f.id().to_string(),
            NodeController::OnCallback(a) => a.lock().unwrap_or_else(|p| p.into_inner()).controller.id().to_string(),
        }
    }

    fn uses_wind_loads(&self) -> bool {
        matches!(self, NodeController::Lib(c, _) if c.uses_wind_loads())
    }

    fn on_wind_loads(&mut self, loads: &hmc_messages::WindLoads) {
        if let NodeController::Lib(_, fresh) = self {
            *fresh = Some(loads.clone());
        }
    }

    async fn reset(&mut self) -> Result<(), fmu::FmuError> {
        match self {
            NodeController::Lib(c, fresh) => {
                c.reset();
                *fresh = None;
                Ok(())
            }
            NodeController::Fmu(f) => f.reset().await,
            NodeController::OnCallback(a) => {
                a.lock().unwrap_or_else(|p| p.into_inner()).controller.reset();
                Ok(())
            }
        }
    }
}

/// Compute and publish the command answering `state`. An error is fatal (the FMU failed or hung): the node
/// stops and the plant's watchdog takes over.
async fn answer(
    controller: &mut NodeController,
    state: &PlantState,
    publisher: &zenoh::pubsub::Publisher<'_>,
    node: &NodeHandle,
    seq: &mut u64,
    timing: &StepTiming,
) -> Result<()> {
    let command = match controller {
        NodeController::Lib(c, fresh) => c.update(state, fresh.take().as_ref()),
        // Answered in the subscriber callback; the task never receives a state.
        NodeController::OnCallback(_) => None,
        NodeController::Fmu(f) => match f.update(state).await {
            Ok(a) => {
                if timing.real_time && a.elapsed.as_secs_f64() > timing.interval {
                    let n = node.count_fault("fmu_overrun");
                    if n == 1 || n % 100 == 0 {
                        tracing::warn!(
                            step = state.step,
                            overruns = n,
                            "the FMU took {:.1} ms for a {:.1} ms exchange interval: the command is late (counted as fmu_overrun)",
                            a.elapsed.as_secs_f64() * 1e3,
                            timing.interval * 1e3
                        );
                    }
                }
                a.command
            }
            Err(e) if e.is_step_fault() => {
                let name = if matches!(e, fmu::FmuError::Discard(_)) { "fmu_step_discarded" } else { "fmu_bad_output" };
                let n = node.count_fault(name);
                if n == 1 || n % 100 == 0 {
                    tracing::warn!(step = state.step, count = n, "{e}: no command for this step (counted as {name})");
                }
                None
            }
            Err(e) => {
                return Err(anyhow!(
                    "FMU controller at step {}: {e}; the controller-node stops (the plant's watchdog holds and then parks the actuators)",
                    state.step
                ))
            }
        },
    };
    if let Some(mut cmd) = command {
        cmd.seq = *seq;
        *seq += 1;
        if let Err(e) = publisher.put(hmc_messages::encode(&cmd)).await {
            tracing::warn!("publish controller/command for step {}: {e}", state.step);
        } else {
            node.count_published("controller/command");
        }
    }
    Ok(())
}
