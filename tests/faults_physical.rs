//! Physical fault scenarios of `[faults]` and `[sensors]` (issue 7), and numerical safety.
//!
//! The plant is stepped in process through sim-server's own [`Simulator`] interface (the code path of a
//! run, without the bus), so each fault is checked against a qualitative expectation in well under a
//! second. The divergence test then runs the real processes: a plant blow-up must stop the run with a
//! clear error naming the step, after the last good state, with the recording closed properly.
//!
//! What exists (sim-server/plant/src/faults.rs, sensors.rs): tugger cut at t, UQC slip model, stuck
//! cylinder at t, gyroscope spin-motor failure at t, sensor noise and delay. Not implemented (reported in
//! docs/RELIABILITY.md): sensor dropout (`flags.sensor_dropout` exists, no scenario key drives it) and a
//! tugger "slack" fault other than the cut (slack lines are modelled — tension-only — and flagged).

use crate::common;
use crate::faults;

use std::time::{Duration, Instant};

use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState, WindLoads, SCHEMA_VERSION};
use hmc_sim_server::simulator::{PlantSimulator, Simulator};

fn scenario(sets: &[&str]) -> Scenario {
    let o: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_with("", &o).expect("valid scenario")
}

fn still_air(s: &PlantState) -> WindLoads {
    WindLoads { schema_version: SCHEMA_VERSION, step: s.step, sim_time: s.sim_time, ..Default::default() }
}

fn command(xy: [f64; 2], gyro_rate: f64) -> Command {
    Command {
        schema_version: SCHEMA_VERSION,
        controller_id: "fault-test".into(),
        xy_table: xy,
        gyro_rate,
        ..Default::default()
    }
}

/// Step `seconds` of sim time (exchange 0.01 s) with still air and `cmd(t)`; returns every observed state.
fn simulate(
    sc: &Scenario,
    seconds: f64,
    mut cmd: impl FnMut(f64) -> Option<Command>,
    mut wind: impl FnMut(&PlantState) -> WindLoads,
) -> Vec<PlantState> {
    let mut sim = PlantSimulator::new(sc).expect("plant");
    let dt = sc.run.exchange_interval;
    let n = (seconds / dt).round() as u64;
    let mut out = Vec::with_capacity(n as usize + 1);
    let mut s = sim.observe();
    s.sim_time = 0.0;
    out.push(s.clone());
    for k in 0..n {
        let t = k as f64 * dt;
        let c = cmd(t);
        let w = wind(&s);
        sim.advance(&w, c.as_ref()).unwrap_or_else(|e| panic!("plant failed at t = {t}: {e}"));
        s = sim.observe();
        s.step = k + 1;
        s.sim_time = (k + 1) as f64 * dt;
        out.push(s.clone());
    }
    out
}

fn at(states: &[PlantState], t: f64) -> &PlantState {
    states.iter().find(|s| s.sim_time >= t - 1e-9).expect("time within the run")
}

#[test]
fn a_cut_tugger_line_carries_no_tension_and_raises_the_fault_flag() {
    let sc = scenario(&["faults.tugger_cut_time=0.5", "faults.tugger_cut_line=0"]);
    let s = simulate(&sc, 1.5, |_| Some(command([0.0, 0.0], 0.0)), still_air);
    let before = at(&s, 0.4);
    // The test is meaningful only if the line carried load before the cut (pretension).
    assert!(before.lines.tuggers[0] > 0.0, "tugger +y tension before the cut: {:?}", before.lines.tuggers);
    assert!(!before.flags.fault_active);
    for st in s.iter().filter(|x| x.sim_time >= 0.52) {
        assert_eq!(st.lines.tuggers[0], 0.0, "cut line tension at t = {}", st.sim_time);
        assert!(st.flags.fault_active && st.flags.tugger_slack[0], "flags at t = {}: {:?}", st.sim_time, st.flags);
        // The other line is still there.
        assert!(st.lines.tuggers[1] >= 0.0);
    }
    // Qualitative outcome: the blade, no longer held on one side, yaws away from its equilibrium more than
    // without the fault over the same second.
    let ref_run = simulate(&scenario(&[]), 1.5, |_| Some(command([0.0, 0.0], 0.0)), still_air);
    let yaw_dev = |v: &[PlantState]| {
        v.iter()
            .filter(|x| x.sim_time >= 0.5)
            .map(|x| (x.bodies.blade.euler[2] - v[0].bodies.blade.euler[2]).abs())
            .fold(0.0, f64::max)
    };
    let (with_cut, without) = (yaw_dev(&s[..]), yaw_dev(&ref_run[..]));
    assert!(with_cut > without, "yaw excursion with the cut {with_cut} vs without {without}");
}

#[test]
fn a_stuck_cylinder_holds_its_stroke_while_the_other_follows_its_command() {
    let sc = scenario(&["faults.cylinder_stuck_time=0.3", "faults.cylinder_stuck=\"xy_x\""]);
    // After the fault, command both XY cylinders to +20 mm.
    let s = simulate(&sc, 2.0, |t| Some(command(if t >= 0.5 { [0.02, 0.02] } else { [0.0, 0.0] }, 0.0)), still_air);
    let stuck = at(&s, 0.32).actuators.xy_table[0].stroke;
    for st in s.iter().filter(|x| x.sim_time >= 0.32) {
        // Tolerance 1e-12 m: "stuck" means the stroke does not change at all (roundoff only).
        assert!((st.actuators.xy_table[0].stroke - stuck).abs() < 1e-12, "x stroke moved at t = {}", st.sim_time);
        assert!(st.flags.fault_active);
    }
    let end = s.last().expect("states");
    // The healthy cylinder moves towards its reference (first-order servo, τ ≪ 1.5 s): at least half-way.
    assert!(end.actuators.xy_table[1].stroke > 0.01, "y stroke {} follows 0.02", end.actuators.xy_table[1].stroke);
}

#[test]
fn a_gyroscope_spin_motor_failure_runs_the_wheels_down() {
    let tau = 0.5;
    let tau_s = format!("faults.gyro_spin_down_time_constant={tau}");
    let sc = scenario(&["faults.gyro_spin_failure_time=0.2", &tau_s]);
    let s = simulate(&sc, 1.2, |_| Some(command([0.0, 0.0], 0.0)), still_air);
    let h0 = at(&s, 0.1).actuators.gyroscope.spin_momentum;
    assert!(h0 > 0.0, "the gyroscopes spin before the failure");
    assert!(!at(&s, 0.1).flags.fault_active);
    let h = |t: f64| at(&s, t).actuators.gyroscope.spin_momentum;
    // Run-down H(t) = H0·exp(−(t − t_f)/τ): monotone, and after 2τ about e⁻² ≈ 0.135 of H0. Tolerance ±0.05
    // absolute on the ratio: the failure is applied at the first exchange at or after t_f (≤ 0.01 s late,
    // 2 % of τ) and the integrator's own error is far smaller.
    assert!(h(0.5) < h(0.3) && h(0.3) < h0, "monotone run-down");
    let ratio = h(1.2) / h0;
    assert!((ratio - (-2.0f64).exp()).abs() < 0.05, "H(t_f + 2τ)/H0 = {ratio}");
    assert!(at(&s, 0.5).flags.fault_active);
}

#[test]
fn with_the_slip_model_a_large_yaw_moment_makes_the_uqc_slip() {
    // A yaw moment on the blade well above the slip limit m_slip (eq. 2.4), held for 1 s.
    let probe = simulate(&scenario(&[]), 0.02, |_| None, still_air);
    let m_slip = probe[0].uqc.slip_limit;
    assert!(m_slip > 0.0, "slip limit known");
    let push = move |s: &PlantState| WindLoads { moment: [0.0, 0.0, 3.0 * m_slip], ..still_air(s) };
    let locked = simulate(&scenario(&["plant.configuration=\"baseline\""]), 1.0, |_| None, push);
    let slipping =
        simulate(&scenario(&["plant.configuration=\"baseline\"", "faults.uqc_slip=true"]), 1.0, |_| None, push);
    let end_l = locked.last().expect("states");
    let end_s = slipping.last().expect("states");
    assert!(locked.iter().any(|s| s.flags.uqc_slip_exceeded), "the moment exceeds the slip limit (flagged)");
    assert_eq!(end_l.uqc.slip_angle, 0.0, "without the slip model the UQC stays locked");
    assert!(slipping.iter().any(|s| s.flags.uqc_slipping), "the slip model slips");
    assert!(end_s.uqc.slip_angle.abs() > 1e-3, "slip angle {} rad after 1 s", end_s.uqc.slip_angle);
}

#[test]
fn sensor_noise_has_the_configured_spread_and_delay_shifts_the_measurement() {
    // Noise: measurement − truth of the root position, at rest, std within 20 % of the configured 5 mm
    // (600 samples × 3 axes: the sample std of 1800 Gaussian draws is within ±5 % at 3σ; 20 % leaves room
    // for the truth moving slightly under a zero command).
    let sc = scenario(&["sensors.enabled=true", "sensors.root_position_noise=0.005"]);
    let s = simulate(&sc, 6.0, |_| Some(command([0.0, 0.0], 0.0)), still_air);
    let diffs: Vec<f64> = s
        .iter()
        .skip(1)
        .flat_map(|x| (0..3).map(move |i| x.measurement.root_position[i] - x.blade_root.position[i]))
        .collect();
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    let std = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!((std - 0.005).abs() < 0.001, "measured root-position noise std {std} m");
    assert!(mean.abs() < 0.001, "zero-mean noise: {mean}");
    // Delay: 0.05 s = 5 exchanges, no noise: the measurement at k is the truth at k − 5 (exactly).
    let sc = scenario(&[
        "sensors.enabled=true",
        "sensors.delay=0.05",
        "sensors.root_position_noise=0.0",
        "sensors.root_velocity_noise=0.0",
        "sensors.stroke_noise=0.0",
        "sensors.gyro_angle_noise=0.0",
        "sensors.gyro_rate_noise=0.0",
        "sensors.yaw_noise=0.0",
        "sensors.yaw_rate_noise=0.0",
    ]);
    // A moving truth: a step command on the XY table makes the root move.
    let s = simulate(&sc, 1.0, |t| Some(command(if t >= 0.1 { [0.03, 0.03] } else { [0.0, 0.0] }, 0.0)), still_air);
    let mut compared = 0;
    for k in 10..s.len() {
        let m = s[k].measurement.xy_strokes;
        let truth = [s[k - 5].actuators.xy_table[0].stroke, s[k - 5].actuators.xy_table[1].stroke];
        assert_eq!(m, truth, "delayed stroke measurement at step {k}");
        compared += 1;
    }
    assert!(compared > 50 && s.last().is_some_and(|x| x.actuators.xy_table[0].stroke > 0.005), "the truth moved");
}

#[test]
fn a_divergence_fails_in_process_with_the_step_and_the_last_good_state() {
    // Loads at the plausibility bound (1e8 N on a 114 t blade): the plant's divergence guard must stop it.
    let sc = scenario(&["plant.configuration=\"baseline\""]);
    let mut sim = PlantSimulator::new(&sc).expect("plant");
    let mut last_good = sim.observe();
    let mut failure = None;
    for k in 0..20_000u64 {
        let w = WindLoads { force: [9.9e7, 9.9e7, 0.0], moment: [9.9e9, 0.0, 9.9e9], ..still_air(&last_good) };
        match sim.advance(&w, None) {
            Ok(()) => {
                last_good = sim.observe();
                assert!(
                    hmc_messages::decode::<PlantState>(&hmc_messages::encode(&last_good)).is_ok(),
                    "a state the server would publish is finite (step {k})"
                );
            }
            Err(e) => {
                failure = Some((k, e));
                break;
            }
        }
    }
    let (k, e) = failure.expect("the guard stops a blow-up within 200 s of sim time");
    assert!(e.contains("diverged at step"), "clear error: {e}");
    assert!(k > 0, "at least one good step before the guard tripped");
    // Every state before the failure was finite (checked in the loop); the last good one names a step.
    assert!(last_good.sim_time.is_finite());
}

/// The same through the real processes: the test acts as the wind node and sends loads at the bound; the
/// server must fail the run with the step named, exit non-zero (not crash), and the recorder must close
/// its file with every state up to the failure.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_divergence_stops_the_run_cleanly_and_the_recording_is_closed() {
    let started = Instant::now();
    let net = common::Net::new("diverge");
    let dir = faults::scratch_dir("diverge").expect("dir");
    let mcap = dir.join("diverge.mcap");
    let sets = faults::sets("lockstep", 600.0, &["plant.configuration=\"baseline\"", "controller.kind=\"off\""]);
    let mut server = faults::spawn(&net, "sim-server", "sim-server", &sets, &["--require".into(), "recorder".into()]);
    let mut recorder = faults::spawn(&net, "recorder", "recorder", &sets, &["-o".into(), mcap.display().to_string()]);
    let session = net.session().await;
    let topics = net.topics();
    let w = faults::Watch::new(&session, &topics).await;
    // The test is the wind node: liveliness token and an answer to every state, at the plausibility bound.
    let _token = session.liveliness().declare_token(topics.alive("wind-node")).await.expect("token");
    let publisher = session.declare_publisher(topics.wind_loads()).await.expect("publisher");
    let states = session.declare_subscriber(topics.plant_state()).await.expect("subscriber");
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut answered = 0u64;
    while Instant::now() < deadline && server.running() {
        let Ok(Ok(s)) = tokio::time::timeout(Duration::from_millis(200), states.recv_async()).await else { continue };
        let Ok(p) = hmc_messages::decode::<PlantState>(&s.payload().to_bytes()) else { continue };
        let loads = WindLoads {
            step: p.step,
            sim_time: p.sim_time,
            force: [9.9e7, 9.9e7, 0.0],
            moment: [9.9e9, 0.0, 9.9e9],
            ..still_air(&p)
        };
        let _ = publisher.put(hmc_messages::encode(&loads)).await;
        answered += 1;
    }
    let exit = server
        .wait_exit(Duration::from_secs(10))
        .unwrap_or_else(|| panic!("the server did not stop on a divergence\n{}", faults::tail(&server.log())));
    let log = server.log();
    assert!(!exit.success() && exit.code().is_some(), "a divergence is a failed run, not a crash: {exit:?}\n{log}");
    let line = log
        .lines()
        .find(|l| l.contains("plant failed advancing step"))
        .unwrap_or_else(|| panic!("clear error:\n{log}"));
    assert!(line.contains("diverged") && line.contains("the last good state was published"), "{line}");
    let st = w.status().expect("final status");
    assert_eq!(st.state, hmc_messages::RunState::Failed);
    assert!(recorder.wait_exit(Duration::from_secs(10)).is_some(), "the recorder exits with the failed run");
    let (rec, complete) = faults::recorded_states(&mcap, &topics).expect("recording");
    assert!(complete, "recording closed properly after the divergence");
    assert_eq!(faults::seq_lost(&rec), 0, "every state up to the failure recorded");
    assert_eq!(
        rec.iter().map(|s| s.1).max(),
        Some(st.step),
        "the last recorded state is the last good one (step {})",
        st.step
    );
    assert_eq!(w.invalid.load(std::sync::atomic::Ordering::Relaxed), 0, "no NaN state ever published");
    faults::report(
        "faults_physical_divergence",
        &[
            ("divergences injected", 1),
            ("server crashes", 0),
            ("runs failed cleanly", 1),
            ("nan states", 0),
            ("recorded plant states lost", 0),
            ("exchanges before the guard", answered),
        ],
        started.elapsed(),
    );
}
