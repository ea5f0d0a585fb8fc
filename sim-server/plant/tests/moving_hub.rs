//! The moving hub (issue #20): the hub is a target, so with the HMC off a hub motion moves the root-to-hub
//! error by exactly the hub's motion, and the relative measurement carries the sensor model's delay.

use crate::common;

use common::{command, force, scenario};
use hmc_messages::scenario::plant::Configuration;
use hmc_messages::scenario::HubSource;
use hmc_messages::{HubMotion, PlantState, SCHEMA_VERSION};
use hmc_plant::PlantModel;

/// A sinusoidal hub motion (amplitude [m] per G axis, period [s]) as `hub/motion` samples.
fn sine(step: u64, dt: f64, amp: [f64; 3], period: f64) -> HubMotion {
    let t = step as f64 * dt;
    let w = 2.0 * std::f64::consts::PI / period;
    let d = amp.map(|a| a * (w * t).sin());
    let v = amp.map(|a| a * w * (w * t).cos());
    HubMotion {
        schema_version: SCHEMA_VERSION,
        seq: step,
        step,
        sim_time: t,
        source: "sine".into(),
        position: d,
        displacement: d,
        velocity: v,
        acceleration: [0.0; 3],
    }
}

fn run(sc: &hmc_messages::scenario::Scenario, hub: bool, amp: [f64; 3]) -> Vec<PlantState> {
    let model = PlantModel::new(sc).unwrap();
    let dt = sc.run.exchange_interval;
    let mut out = Vec::new();
    hmc_plant::runner::run_with_hub(
        &model,
        |k| hub.then(|| sine(k, dt, amp, 5.0)),
        |_| force([2.0e4, 1.0e4, 0.0], [0.0, 0.0, 1.0e5]),
        |_| Some(command()), // HMC off: zero references
        |s| out.push(s.clone()),
    )
    .unwrap();
    out
}

#[test]
fn with_the_hmc_off_a_sinusoidal_hub_moves_the_error_by_exactly_the_hub_motion() {
    for cfg in [Configuration::Baseline, Configuration::Hmc] {
        let mut fixed = scenario(cfg, 10.0);
        fixed.hub.source = HubSource::None;
        let mut moving = fixed.clone();
        // The plant reads only whether a hub moves; the samples come from the test's sine.
        moving.hub.source = HubSource::File;
        moving.hub.file = "sine".into();
        let amp = [0.3, 0.1, 0.05];
        let a = run(&fixed, false, amp);
        let b = run(&moving, true, amp);
        assert_eq!(a.len(), b.len());
        let dt = fixed.run.exchange_interval;
        let mut max_shift = 0.0f64;
        for (k, (sa, sb)) in a.iter().zip(&b).enumerate() {
            // The plant itself is untouched (bit for bit): the hub is a target, not a load.
            assert_eq!(sa.bodies, sb.bodies, "{cfg:?} step {k}: the hub moved the bodies");
            assert_eq!(sa.blade_root.position, sb.blade_root.position);
            // State 0 is at the nominal hub, at rest (as on the bus); state k ≥ 1 at sample k.
            let mut h = sine(k as u64, dt, amp, 5.0);
            if k == 0 {
                h.velocity = [0.0; 3];
            }
            for i in 0..3 {
                let shift = sb.blade_root.error[i] - sa.blade_root.error[i];
                assert!(
                    (shift - h.displacement[i]).abs() < 1e-12,
                    "{cfg:?} step {k} axis {i}: {shift} vs {}",
                    h.displacement[i]
                );
                assert!((sb.blade_root.target[i] - sa.blade_root.target[i] - h.displacement[i]).abs() < 1e-12);
                max_shift = max_shift.max(shift.abs());
            }
            // Radial/axial errors (eq. 2.8–2.9) are those of the shifted error vector.
            let e = sb.blade_root.error;
            assert!((sb.blade_root.radial_error - (e[0] * e[0] + e[2] * e[2]).sqrt()).abs() < 1e-12);
            assert!((sb.blade_root.axial_error - e[1].abs()).abs() < 1e-12);
            assert_eq!(sb.blade_root.target_velocity, Some(h.velocity));
            // The measured relative error (sensor model off) is the true one.
            assert_eq!(sb.measurement.hub_error, Some(sb.blade_root.error));
            assert_eq!(sb.measurement.hub_velocity, Some(h.velocity));
            // The fixed hub publishes none of the new fields.
            assert!(sa.measurement.hub_error.is_none() && sa.blade_root.target_velocity.is_none());
        }
        assert!(max_shift > 0.29, "the sine reached its amplitude: {max_shift}");
    }
}

#[test]
fn a_fixed_hub_state_encodes_exactly_as_before() {
    // No new key appears in a fixed-hub plant state (recordings and other clients see the same JSON).
    let sc = scenario(Configuration::Hmc, 0.1);
    let model = PlantModel::new(&sc).unwrap();
    let json = String::from_utf8(hmc_messages::encode(&model.observe(&model.initial_state()))).unwrap();
    for key in ["target_velocity", "target_displacement", "hub_error", "hub_velocity"] {
        assert!(!json.contains(key), "{key} in a fixed-hub state");
    }
}

#[test]
fn the_relative_measurement_gets_the_sensor_delay_and_noise() {
    let mut sc = scenario(Configuration::Hmc, 4.0);
    sc.hub.source = HubSource::File;
    sc.hub.file = "sine".into();
    sc.sensors.enabled = true;
    sc.sensors.delay = 0.05; // 5 exchanges
    sc.sensors.root_position_noise = 0.0;
    sc.sensors.root_velocity_noise = 0.0;
    let states = run(&sc, true, [0.3, 0.1, 0.05]);
    let lag = 5;
    for k in lag + 1..states.len() {
        assert_eq!(states[k].measurement.hub_error, Some(states[k - lag].blade_root.error), "step {k}");
        assert_eq!(states[k].measurement.hub_velocity, states[k - lag].blade_root.target_velocity);
    }
    // With noise, the measured error scatters about the delayed truth by the root-position σ.
    sc.sensors.root_position_noise = 0.005;
    let noisy = run(&sc, true, [0.3, 0.1, 0.05]);
    let n = noisy.len() - lag - 1;
    let var: f64 = (lag + 1..noisy.len())
        .map(|k| {
            let (m, t) = (noisy[k].measurement.hub_error.unwrap(), noisy[k - lag].blade_root.error);
            (m[0] - t[0]).powi(2)
        })
        .sum::<f64>()
        / n as f64;
    assert!((var.sqrt() / 0.005 - 1.0).abs() < 0.15, "σ = {}", var.sqrt());
}
