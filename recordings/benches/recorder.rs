//! Recorder throughput and file size, printed as figures (`cargo bench -p hmc-recordings --bench recorder`).
//!
//! Writes the message mix of the reference run (per exchange: plant state, wind loads, hub wind, command;
//! at 10 Hz: status, clock, three heartbeats; at 1 Hz: three node statuses) through the recorder's
//! [`McapSink`] — JSON payloads, zstd chunks, a chunk flushed every 0.5 s — and reports messages/s, MB/s of
//! payload and the file size per simulated minute. The plant states are real `hmc-plant` states (the plant
//! stepped with a varying synthetic wind load), so the compression ratio is representative.

use std::time::{Duration, Instant};

use hmc_messages::scenario::Scenario;
use hmc_messages::*;
use hmc_recordings::sink::{McapSink, RunInfo};

fn main() -> anyhow::Result<()> {
    let minutes: f64 = std::env::var("HMC_BENCH_MINUTES").ok().and_then(|v| v.parse().ok()).unwrap_or(1.0);
    let mut scenario = Scenario::default();
    scenario.run.duration = minutes * 60.0;
    let topics = Topics::for_run("bench");
    let model = hmc_plant::PlantModel::new(&scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
    let exchanges = scenario.run.exchanges();
    let dt = scenario.run.exchange_interval;

    // Pre-compute the payloads (the plant is not what is measured).
    let t_plant = Instant::now();
    let mut state = model.initial_state();
    let mut payloads: Vec<(String, Vec<u8>)> = Vec::new();
    for k in 0..exchanges {
        let t = k as f64 * dt;
        let mut s = model.observe(&state);
        s.schema_version = SCHEMA_VERSION;
        s.seq = k;
        s.step = k;
        s.sim_time = t;
        payloads.push((topics.plant_state(), encode(&s)));
        let gust = 1.0 + 0.3 * (0.7 * t).sin() + 0.1 * (3.1 * t).sin();
        let w = WindLoads {
            schema_version: SCHEMA_VERSION,
            seq: k,
            step: k,
            sim_time: t,
            force: [2.0e4 * gust, 1.0e3 * gust, -5.0e2 * gust],
            moment: [0.0, 1.0e4 * gust, 5.0e4 * gust],
            vanes: None,
            hub_wind: [15.0 * gust, 0.0, 0.0],
        };
        payloads.push((topics.wind_loads(), encode(&w)));
        let h = HubWind {
            schema_version: SCHEMA_VERSION,
            seq: k,
            step: k,
            sim_time: t,
            velocity: w.hub_wind,
            speed: w.hub_wind[0],
        };
        payloads.push((topics.hub_wind(), encode(&h)));
        let c = Command {
            schema_version: SCHEMA_VERSION,
            seq: k,
            step: k,
            controller_id: "hmc-pid".into(),
            xy_table: [0.01 * gust, -0.002 * gust],
            gyro_rate: 0.01 * (0.3 * t).sin(),
            cog_shift: 0.1 * (0.05 * t).sin(),
            power_swivel_rate: 0.0,
            wind_vane_angle: 0.0,
            power_swivel_angle: 0.0,
        };
        payloads.push((topics.command(), encode(&c)));
        if k % 10 == 0 {
            let st = Status {
                schema_version: SCHEMA_VERSION,
                seq: k / 10,
                run_id: "bench".into(),
                step: k,
                sim_time: t,
                duration: scenario.run.duration,
                state: RunState::Running,
                ..Default::default()
            };
            payloads.push((topics.status(), encode(&st)));
            let cl = Clock {
                schema_version: SCHEMA_VERSION,
                seq: k / 10,
                step: k,
                sim_time: t,
                wall_time: t / 20.0,
                real_time_factor: 20.0,
            };
            payloads.push((topics.clock(), encode(&cl)));
            for n in ["wind-node", "controller-node", "recorder"] {
                let hb = Heartbeat { schema_version: SCHEMA_VERSION, seq: k / 10, node: n.into(), uptime: t / 20.0 };
                payloads.push((topics.heartbeat(n), encode(&hb)));
            }
        }
        if k % 100 == 0 {
            for n in ["wind-node", "controller-node", "recorder"] {
                let ns = NodeStatus {
                    schema_version: SCHEMA_VERSION,
                    seq: k / 100,
                    node: n.into(),
                    state: "running".into(),
                    ..Default::default()
                };
                payloads.push((topics.node_status(n), encode(&ns)));
            }
        }
        model
            .step_exchange(&mut state, &hmc_plant::Inputs { wind: w, command: Some(c) })
            .map_err(|e| anyhow::anyhow!("plant: {e}"))?;
    }
    let plant_s = t_plant.elapsed().as_secs_f64();

    let path = std::env::temp_dir().join(format!("hmc-bench-recorder-{}.mcap", std::process::id()));
    let run = RunInfo {
        run_id: "bench".into(),
        prefix: topics.prefix().into(),
        seed: scenario.run.seed,
        pacing: "lockstep".into(),
        scenario_toml: scenario.to_toml(),
        scenario_source: "args".into(),
        extra: Default::default(),
    };
    let bytes: u64 = payloads.iter().map(|(_, p)| p.len() as u64).sum();
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        let mut sink = McapSink::create(&path, &topics, &run, Duration::from_millis(500))?;
        for (key, p) in &payloads {
            sink.write(key, p, hmc_recordings::sink::wall_ns())?;
        }
        sink.finish()?;
        best = best.min(t0.elapsed().as_secs_f64());
    }
    let file = std::fs::metadata(&path)?.len();
    let _ = std::fs::remove_file(&path);
    let n = payloads.len() as f64;
    println!("recorder bench: {} simulated minute(s), {} messages, {:.1} MB payload (plant states computed in {plant_s:.1} s, not timed)", minutes, payloads.len(), bytes as f64 / 1e6);
    println!("  write time (best of 3): {best:.3} s");
    println!("  throughput: {:.0} messages/s, {:.1} MB/s of JSON payload", n / best, bytes as f64 / 1e6 / best);
    println!(
        "  reference-rate need: {:.0} messages/s; margin {:.0}x",
        n / (minutes * 60.0),
        (n / best) / (n / (minutes * 60.0))
    );
    println!(
        "  file size: {:.2} MB per simulated minute (compression ratio {:.1})",
        file as f64 / 1e6 / minutes,
        bytes as f64 / file as f64
    );
    Ok(())
}
