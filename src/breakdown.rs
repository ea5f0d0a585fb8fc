//! Where a lockstep exchange's time goes (issue #16, item 1): every stage a node runs for one exchange,
//! timed in this process on the scenario's own plant, wind field, aerodynamics and controller, plus the
//! recorder's write of the exchange's four messages. `hmc bench lockstep` prints it beside the run's own
//! figures; what the stages do not explain (the exchange period minus the critical path and the bare
//! transport) is the wake-ups and the contention of four processes for the machine's cores.
//!
//! The stages are the same calls the nodes make, in the same order, on states of a real run: the plant is
//! stepped with the loads and commands these stages produce (the in-process co-simulation), after a warm-up.

use std::time::{Duration, Instant};

use anyhow::{anyhow, Result};
use hmc_messages::scenario::Scenario;
use hmc_messages::{decode, encode, Command, PlantState, WindLoads, SCHEMA_VERSION};

/// Mean cost of each stage of one exchange \[µs\].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Breakdown {
    /// Exchanges timed (after the warm-up).
    pub exchanges: usize,
    /// sim-server: the plant's step over one exchange interval (`run.substeps()` plant steps).
    pub plant_step: f64,
    /// sim-server: observe the state and serialise it (JSON).
    pub state_encode: f64,
    /// Size of the serialised state \[bytes\].
    pub state_bytes: usize,
    /// A node: deserialise and validate the state (both nodes do it).
    pub state_decode: f64,
    /// wind-node: the wind field at the blade's sections and the strip-theory loads.
    pub wind_compute: f64,
    /// wind-node: serialise `wind/loads` and `wind/hub`.
    pub wind_encode: f64,
    /// controller-node: the controller's update.
    pub controller_compute: f64,
    /// controller-node: serialise the command.
    pub command_encode: f64,
    /// sim-server: deserialise and validate the two answers.
    pub answers_decode: f64,
    /// The recorder: write the exchange's four messages (state, loads, hub wind, command) to an MCAP file.
    pub recorder_write: f64,
}

impl Breakdown {
    /// The compute on the critical path of one exchange: the server's step and state, the slower of the two
    /// node legs (they run in parallel), and the server's decoding of the answers \[µs\]. The recorder is off
    /// the path (its subscriber is not waited for); the transport is not included.
    pub fn critical_compute(&self) -> f64 {
        let wind = self.state_decode + self.wind_compute + self.wind_encode;
        let controller = self.state_decode + self.controller_compute + self.command_encode;
        self.plant_step + self.state_encode + wind.max(controller) + self.answers_decode
    }

    /// CPU time of one exchange summed over every process (what two cores share) \[µs\], transport excluded.
    pub fn total_compute(&self) -> f64 {
        self.plant_step
            + self.state_encode
            + 2.0 * self.state_decode
            + self.wind_compute
            + self.wind_encode
            + self.controller_compute
            + self.command_encode
            + self.answers_decode
            + self.recorder_write
    }
}

/// Time every stage over `exchanges` exchanges of the scenario after `warm_up` exchanges.
pub fn measure(scenario: &Scenario, warm_up: usize, exchanges: usize) -> Result<Breakdown> {
    let model = hmc_plant::PlantModel::new(scenario).map_err(|e| anyhow!("plant: {e}"))?;
    let field = hmc_wind::WindField::from_scenario(scenario).map_err(|e| anyhow!("wind field: {e}"))?;
    let aero = hmc_wind::Aero::from_scenario(scenario).map_err(|e| anyhow!("aerodynamics: {e}"))?;
    let mut controller =
        hmc_controller_node::hmc_control::from_scenario(scenario).map_err(|e| anyhow!("controller: {e}"))?;
    let dir = std::env::temp_dir().join(format!("hmc-breakdown-{}", std::process::id()));
    let topics = hmc_messages::Topics::for_run("bench");
    let info = hmc_recordings::sink::RunInfo {
        run_id: "bench".into(),
        prefix: topics.prefix().to_string(),
        seed: scenario.run.seed,
        pacing: "lockstep".into(),
        scenario_toml: String::new(),
        scenario_source: "args".into(),
        extra: Default::default(),
    };
    let mut sink =
        hmc_recordings::McapSink::create(&dir.join("breakdown.mcap"), &topics, &info, Duration::from_secs(1))?;
    let mut sum = Breakdown::default();
    let mut state = model.initial_state();
    let time = |acc: &mut f64, t: Instant, on: bool| {
        if on {
            *acc += t.elapsed().as_secs_f64() * 1e6;
        }
    };
    for k in 0..warm_up + exchanges {
        let on = k >= warm_up;
        // sim-server: observe and publish state k.
        let t = Instant::now();
        let mut msg = model.observe(&state);
        msg.schema_version = SCHEMA_VERSION;
        let bytes = encode(&msg);
        time(&mut sum.state_encode, t, on);
        sum.state_bytes = bytes.len();
        // wind-node.
        let t = Instant::now();
        let st: PlantState = decode(&bytes).map_err(|e| anyhow!("state {k}: {e}"))?;
        time(&mut sum.state_decode, t, on);
        let t = Instant::now();
        let loads = aero.loads(&field, &st);
        time(&mut sum.wind_compute, t, on);
        let t = Instant::now();
        let hub = hmc_wind_node::hub_wind(k as u64, st.step, st.sim_time, loads.hub_wind);
        let loads_bytes = encode(&loads);
        let hub_bytes = encode(&hub);
        time(&mut sum.wind_encode, t, on);
        // controller-node: its own decode of the same bytes (`state_decode` is the mean of both).
        let t = Instant::now();
        let st2: PlantState = decode(&bytes).map_err(|e| anyhow!("state {k}: {e}"))?;
        time(&mut sum.state_decode, t, on);
        let t = Instant::now();
        let command = controller.update(&st2, Some(&loads));
        time(&mut sum.controller_compute, t, on);
        let t = Instant::now();
        let command_bytes = command.as_ref().map(encode);
        time(&mut sum.command_encode, t, on);
        // sim-server: the answers.
        let t = Instant::now();
        let wind: WindLoads = decode(&loads_bytes).map_err(|e| anyhow!("loads {k}: {e}"))?;
        let command: Option<Command> = match &command_bytes {
            Some(b) => Some(decode(b).map_err(|e| anyhow!("command {k}: {e}"))?),
            None => None,
        };
        time(&mut sum.answers_decode, t, on);
        // The recorder.
        let t = Instant::now();
        let now = hmc_recordings::sink::wall_ns();
        sink.write(&topics.plant_state(), &bytes, now)?;
        sink.write(&topics.wind_loads(), &loads_bytes, now)?;
        sink.write(&topics.hub_wind(), &hub_bytes, now)?;
        if let Some(b) = &command_bytes {
            sink.write(&topics.command(), b, now)?;
        }
        sink.maybe_flush()?;
        time(&mut sum.recorder_write, t, on);
        // sim-server: step with them.
        let t = Instant::now();
        model
            .step_exchange(&mut state, &hmc_plant::Inputs { wind, command })
            .map_err(|e| anyhow!("plant at exchange {k}: {e}"))?;
        time(&mut sum.plant_step, t, on);
    }
    let _ = sink.finish();
    let _ = std::fs::remove_dir_all(&dir);
    let n = exchanges.max(1) as f64;
    Ok(Breakdown {
        exchanges,
        plant_step: sum.plant_step / n,
        state_encode: sum.state_encode / n,
        state_bytes: sum.state_bytes,
        state_decode: sum.state_decode / (2.0 * n),
        wind_compute: sum.wind_compute / n,
        wind_encode: sum.wind_encode / n,
        controller_compute: sum.controller_compute / n,
        command_encode: sum.command_encode / n,
        answers_decode: sum.answers_decode / n,
        recorder_write: sum.recorder_write / n,
    })
}

/// Print the breakdown against the run's exchange period and the bare round trip (µs, when measured).
pub fn print(b: &Breakdown, exchange_period_us: f64, bare_p50_us: Option<f64>) {
    println!("per-exchange breakdown (mean of {} in-process exchanges of the scenario; µs):", b.exchanges);
    let row = |what: &str, us: f64| println!("  {what:<54} {us:>8.1}");
    row("sim-server: plant step (one exchange interval)", b.plant_step);
    row(&format!("sim-server: observe + serialise the state ({} B JSON)", b.state_bytes), b.state_encode);
    row("wind-node, controller-node: deserialise + validate it (each)", b.state_decode);
    row("wind-node: wind field + strip-theory loads", b.wind_compute);
    row("wind-node: serialise wind/loads + wind/hub", b.wind_encode);
    row("controller-node: controller update", b.controller_compute);
    row("controller-node: serialise the command", b.command_encode);
    row("sim-server: deserialise + validate the two answers", b.answers_decode);
    row("recorder: write the four messages to MCAP (off the path)", b.recorder_write);
    row("critical path, compute only (server + slower node leg)", b.critical_compute());
    row("CPU of one exchange, every process (transport excluded)", b.total_compute());
    if let Some(bare) = bare_p50_us {
        row("transport: bare Zenoh round trip p50", bare);
        row("exchange period of the run (1 / exchanges per second)", exchange_period_us);
        row(
            "left: wake-ups, routing to 3 subscribers, 4 processes on the cores",
            exchange_period_us - b.critical_compute() - bare,
        );
    } else {
        row("exchange period of the run (1 / exchanges per second)", exchange_period_us);
    }
}
