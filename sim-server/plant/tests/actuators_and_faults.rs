//! Acceptance: tension-only lines and the yaw swing, gyroscope moment (eq. 4.65), hydraulic servo (5 Hz),
//! determinism, sensors, faults, divergence, linearisation.

use crate::common;
use common::*;
use hmc_messages::scenario::faults::CylinderId;
use hmc_messages::scenario::plant::Configuration;
use hmc_plant::{linearise, runner, Inputs, PlantError, PlantModel};

fn ramp(t: f64, t0: f64, dur: f64) -> f64 {
    let r = ((t - t0) / dur).clamp(0.0, 1.0);
    r * r * (3.0 - 2.0 * r)
}

#[test]
fn a_slack_tugger_carries_zero_force_never_compression() {
    // Pull the load 200 kN towards the crane: 8.4 cm of pretension stretch is used up, both lines go slack.
    let model = PlantModel::new(&scenario(Configuration::Baseline, 120.0)).unwrap();
    let mut min_t = f64::INFINITY;
    let mut slack_seen = false;
    let last = runner::run(
        &model,
        |s| force([-200e3 * ramp(s.sim_time, 0.0, 60.0), 0.0, 0.0], [0.0; 3]),
        |_| None,
        |s| {
            min_t = min_t.min(s.lines.tuggers[0].min(s.lines.tuggers[1]));
            if s.flags.tugger_slack == [true, true] {
                slack_seen = true;
                assert_eq!(s.lines.tuggers, [0.0, 0.0]); // exactly zero, not a small negative number
            }
        },
    )
    .unwrap();
    assert!(min_t >= 0.0, "a line pushed: {min_t}");
    assert!(slack_seen);
    assert_eq!(model.observe(&last).lines.tuggers, [0.0, 0.0]);
}

#[test]
fn losing_tugger_pretension_gives_the_large_yaw_swing_of_the_study() {
    // Section 5.4 / appendix D: with both tuggers under pretension the yaw is held by their lever (2·k_t·5²
    // = 2.4e7 N m/rad on top of the hoist's bifilar stiffness); when one line loses its tension the load
    // swings about the remaining line and the COG moves towards the crane. A 150 kN m wind yaw moment on the
    // blade, once with both lines, once with line +y cut at t = 20 s. The load then turns about the
    // remaining line's mounting (appendix D, fig. D.4a): that mounting moves less than half as much as the
    // cut one. The ×3 yaw threshold is loose on purpose:
    // the bifilar hoist alone (M g W²/(4 L) = 1.7e7 N m/rad) still restrains the yaw, so the ratio of the
    // static yaws is ≈ (2.4e7 + 1.7e7)/1.7e7 ≈ 2.4 plus the dynamic overshoot of a sudden loss.
    let mz = 150e3;
    let run = |cut: bool| {
        let mut sc = scenario(Configuration::Baseline, 120.0);
        if cut {
            sc.faults.tugger_cut_time = Some(20.0);
        }
        let model = PlantModel::new(&sc).unwrap();
        let mounts = |s: &hmc_messages::PlantState| {
            let b = &s.bodies.lower_block;
            let q = attitude(b);
            let p = nalgebra::Vector3::from(b.position);
            [p + q * nalgebra::Vector3::new(0.0, 5.0, 0.0), p + q * nalgebra::Vector3::new(0.0, -5.0, 0.0)]
        };
        let m0 = mounts(&model.observe(&model.initial_state()));
        let (mut max_yaw, mut moved, mut fault) = (0.0f64, [0.0f64; 2], false);
        runner::run(
            &model,
            |s| force([0.0; 3], [0.0, 0.0, mz * ramp(s.sim_time, 0.0, 10.0)]),
            |_| None,
            |s| {
                if s.sim_time > 20.0 {
                    let yaw = s.bodies.blade.euler[2].abs();
                    if yaw > max_yaw {
                        max_yaw = yaw;
                        let m = mounts(s);
                        moved = [(m[0] - m0[0]).norm(), (m[1] - m0[1]).norm()];
                    }
                    fault |= s.flags.fault_active && s.flags.tugger_slack[0];
                }
            },
        )
        .unwrap();
        (max_yaw, moved, fault)
    };
    let (yaw_a, _, f_a) = run(false);
    let (yaw_b, moved, f_b) = run(true);
    eprintln!(
        "yaw intact {:.3}°, cut {:.3}°; mounting displacement cut side {:.3} m, held side {:.3} m",
        yaw_a.to_degrees(),
        yaw_b.to_degrees(),
        moved[0],
        moved[1]
    );
    assert!(!f_a && f_b, "fault flag");
    assert!(yaw_b > 3.0 * yaw_a, "yaw {yaw_a} → {yaw_b}");
    assert!(moved[1] < 0.5 * moved[0], "not turning about the held line: {moved:?}");
}

#[test]
fn gyroscope_moment_follows_eq_4_65_and_falls_to_zero_at_90_degrees() {
    // Constant precession-rate reference ω = 0.02 rad/s: after the speed loop (τ = 0.098 s) and the gearbox
    // (31 rad/s, lightly damped) have settled the moment is n·H_s·ω·cos θ. Tolerance 5 % of n·H_s·ω: the
    // gimbal rate is the motor rate plus the gearbox's response to the block's roll reaction H_s·ω_x·cos θ
    // (the 2.4e5 N m moment rolls the suspended load, ω_x ≈ 0.01 rad/s, reaction 6e4 N m on a 1.6e7 N m/rad
    // gearbox), which the study's eq. 4.64 leaves out; measured deviation ≤ 2.1 %.
    let mut sc = scenario(Configuration::Gyroscopes, 100.0);
    sc.run.duration = 100.0;
    let model = PlantModel::new(&sc).unwrap();
    let w = 0.02;
    let g = &model.scenario.plant.gyroscope;
    let nh = g.count as f64 * g.spin_inertia * g.spin_speed;
    let mut checked = 0;
    let mut near_90 = (f64::INFINITY, 0.0);
    let mut roll_sign = 0.0;
    runner::run(
        &model,
        |_| Default::default(),
        |_| Some(hmc_messages::Command { gyro_rate: w, ..command() }),
        |s| {
            let gy = &s.actuators.gyroscope;
            if s.sim_time > 2.0 && gy.angle < 85f64.to_radians() {
                let expect = nh * w * gy.angle.cos();
                assert!(
                    (gy.moment - expect).abs() < 0.05 * nh * w,
                    "t {} θ {}: {} vs {}",
                    s.sim_time,
                    gy.angle,
                    gy.moment,
                    expect
                );
                checked += 1;
            }
            let d90 = (gy.angle - std::f64::consts::FRAC_PI_2).abs();
            if d90 < near_90.0 {
                near_90 = (d90, gy.moment);
            }
            if (s.sim_time - 1.0).abs() < 1e-9 {
                roll_sign = s.bodies.lower_block.euler[0].signum();
            }
            assert_eq!(s.flags.gyro_saturated, gy.angle.abs() > g.saturation_angle);
        },
    )
    .unwrap();
    assert!(checked > 5000);
    // At 90° (within one exchange of precession: 2e-4 rad) the moment is gone: < 1 % of the peak.
    assert!(near_90.0 < 1e-3 && near_90.1.abs() < 0.01 * nh * w, "{near_90:?}");
    // A positive moment about x^h rolls the block positively.
    assert_eq!(roll_sign, 1.0);
}

#[test]
fn the_gimbal_holds_the_carrying_body_s_roll_reaction_unless_eq_4_64_is_read_as_printed() {
    // Constant precession rate ω = 0.02 rad/s on the yoke (AM4), no wind: the pair's moment rolls the load,
    // and each gimbal feels the gyroscopic reaction −H_s·ω_x·cos θ of that roll rate, which the gearbox holds.
    // With the precession steady ((I_gy + J_gb)·θ̈ ≈ 0), the pair's gearbox torque is n·H_s·ω_x·cos θ.
    // Tolerance: 5 % of the largest reaction, 8.4 kN m (the gimbal's inertia and damper and the 31 rad/s
    // gearbox mode; measured 266 N m, 3.2 %). With `gimbal_reaction = false` (eq. 4.64 as printed) only those
    // load the gearbox: below 5 % of the reaction it would carry (measured 243 N m, 2.8 %). This is what separates table 5.2's 1.41 kN m
    // "max. effort gyroscopes" from the reaction-carrying gearbox (docs/plant.md, "Actuator effort").
    let run = |reaction: bool| {
        let mut sc = scenario(Configuration::Gyroscopes, 30.0);
        sc.plant.gyroscope.gimbal_reaction = reaction;
        let model = PlantModel::new(&sc).unwrap();
        let g = &model.scenario.plant.gyroscope;
        let nh = g.count as f64 * g.spin_inertia * g.spin_speed;
        let (mut worst, mut peak_reaction, mut peak_torque) = (0.0f64, 0.0f64, 0.0f64);
        runner::run(
            &model,
            |_| Default::default(),
            |_| Some(hmc_messages::Command { gyro_rate: 0.02, ..command() }),
            |s| {
                if s.sim_time > 2.0 {
                    let gy = &s.actuators.gyroscope;
                    // The yoke's roll rate about its own x (G and yoke axes differ by < 1e-3 rad here).
                    let want = nh * s.bodies.blade.angular_velocity[0] * gy.angle.cos();
                    worst = worst.max((gy.motor_torque - want).abs());
                    peak_reaction = peak_reaction.max(want.abs());
                    peak_torque = peak_torque.max(gy.motor_torque.abs());
                }
            },
        )
        .unwrap();
        (worst, peak_reaction, peak_torque)
    };
    let (worst, reaction, _) = run(true);
    let (_, reaction_off, torque_off) = run(false);
    eprintln!(
        "with the reaction: largest deviation {worst:.0} N m of a {reaction:.0} N m reaction; without: torque \
         {torque_off:.0} N m (roll reaction it would carry {reaction_off:.0} N m)"
    );
    assert!(reaction > 5e3, "the test needs a roll rate: {reaction}");
    assert!(worst < 0.05 * reaction, "{worst} vs {reaction}");
    assert!(torque_off < 0.05 * reaction_off, "{torque_off} vs {reaction_off}");
}

/// Calls `f` with every recorded sample from `t0` on (but the first and last) and the acceleration of its body
/// by central differences of the reported velocity, (v_{k+1} − v_{k−1})/(t_{k+1} − t_{k−1}): the Newton tests'
/// left-hand side. `at` gives a sample's time and body.
fn for_each_acceleration<T>(
    samples: &[T],
    at: impl Fn(&T) -> (f64, &hmc_messages::BodyState),
    t0: f64,
    mut f: impl FnMut(&T, nalgebra::Vector3<f64>),
) {
    for k in 1..samples.len().saturating_sub(1) {
        let (t, _) = at(&samples[k]);
        if t < t0 {
            continue;
        }
        let ((t_prev, prev), (t_next, next)) = (at(&samples[k - 1]), at(&samples[k + 1]));
        let a = (nalgebra::Vector3::from(next.velocity) - nalgebra::Vector3::from(prev.velocity)) / (t_next - t_prev);
        f(&samples[k], a);
    }
}

#[test]
fn the_counterweight_cylinders_force_is_newton_s_second_law_on_the_counterweight() {
    // AM1, no wind, force limits lifted, a sinusoidal x stroke (0.2 m at 0.1 Hz). Along the cylinder axis x of
    // the counterweight's own frame the only force on the XY counterweight is its CWH cylinder's (eq. 4.48:
    // the joint's other directions are k_uqc, orthogonal to x) plus gravity, so
    // M_cw a·x̂ = F_cw + M_cw g·x̂ at every exchange (a by central differences of the reported velocity,
    // Δt = 10 ms). Tolerance: 1 % of the peak force (the finite difference; measured: 16 N of 21.7 kN, 0.07 %). Before
    // `counterweight_force` the counterweight side was not reported at all.
    // Its power (eq. 2.13, `counterweight_power`, the mean over the exchange) is that force times the
    // counterweight's velocity relative to the frame point it sits on, v_cw − (v_lb + ω_lb × (p_cw − p_lb)),
    // along x̂, from the bodies' reported motion rather than the piston rate. They differ by the oil column's
    // compression rate Ḟ/k_h and by the sampling (measured: 41 W of a 1.74 kW peak, 2.4 %); tolerance 3 % of
    // the peak power. The power of the exchange's last plant step instead reads 12 % low (229 W off): the
    // piston moves fastest just after its reference steps.
    let mut sc = scenario(Configuration::XyTable, 40.0);
    sc.plant.xy_table.force_limit = 1e9;
    let m_cw = sc.plant.masses.xy_table.xy_counterweight_mass;
    let model = PlantModel::new(&sc).unwrap();
    let (amp, w) = (0.2, 2.0 * std::f64::consts::PI * 0.1);
    let mut states = Vec::new();
    runner::run(
        &model,
        |_| Default::default(),
        |s| Some(hmc_messages::Command { xy_table: [amp * (w * s.sim_time).sin(), 0.0], ..command() }),
        |s| {
            let c = &s.actuators.xy_table[0];
            let power = (c.counterweight_power, c.power, c.drawn_power());
            states.push((
                s.sim_time,
                s.bodies.xy_counterweight.clone(),
                c.counterweight_force,
                s.bodies.lower_block.clone(),
                power,
            ))
        },
    )
    .unwrap();
    let g = nalgebra::Vector3::new(0.0, 0.0, -sc.plant.gravity);
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    let (mut worst_power, mut peak_power) = (0.0f64, 0.0f64);
    let v = |b: &hmc_messages::BodyState| nalgebra::Vector3::from(b.velocity);
    let p = |b: &hmc_messages::BodyState| nalgebra::Vector3::from(b.position);
    for_each_acceleration(
        &states,
        |s| (s.0, &s.1),
        10.0,
        |(_, body, force, block, (p_cw, p_blade, drawn)), a| {
            let x = attitude(body) * nalgebra::Vector3::x();
            let newton = m_cw * (a - g).dot(&x);
            worst = worst.max((newton - force).abs());
            peak = peak.max(force.abs());
            let frame = v(block) + nalgebra::Vector3::from(block.angular_velocity).cross(&(p(body) - p(block)));
            let power = force * (v(body) - frame).dot(&x);
            worst_power = worst_power.max((power - p_cw).abs());
            peak_power = peak_power.max(p_cw.abs());
            assert_eq!(*drawn, p_blade.abs() + p_cw.abs(), "the axis draws both sides' |P|");
        },
    );
    println!("peak counterweight-side power {peak_power:.0} W, largest |F v_rel − P| {worst_power:.0} W");
    assert!(peak_power > 100.0, "the counterweight side does work: peak {peak_power} W");
    assert!(worst_power < 0.03 * peak_power, "P = F v on the counterweight side: {worst_power} W of {peak_power} W");
    println!("peak counterweight-side force {peak:.0} N, largest |M a·x − M g·x − F| {worst:.0} N");
    assert!(peak > 5e3, "the counterweight side carries its inertia: peak {peak} N");
    assert!(worst < 0.01 * peak, "Newton's second law along x: residual {worst} N of {peak} N");
}

#[test]
fn hydraulic_step_reference_gives_the_first_order_5_hz_response_on_a_stiff_load() {
    // Force limit lifted so the servo is the only dynamics: the stroke is d_ref·(1 − e^(−t/τ)),
    // τ = 1/(2π·5 Hz), integrated exactly (tolerance 1e-12 m, rounding). The load follows: averaged over
    // 1.5–2 s the yoke has moved with the piston within 3 % (the oil-column mode k_h = 1.5e7 N/m against the
    // yoke, ζ ≈ 0.17 at 13 rad/s, has rung down to e^(−3.3) ≈ 4 % by then and averages out).
    let mut sc = scenario(Configuration::XyTable, 2.0);
    sc.plant.xy_table.force_limit = 1e9;
    let model = PlantModel::new(&sc).unwrap();
    let tau = 1.0 / (2.0 * std::f64::consts::PI * 5.0);
    let d = 0.05;
    // Yoke position relative to the LB COG in H (the table tilts the block a little: measure in H).
    let rel_h = |s: &hmc_messages::PlantState| {
        let b = &s.bodies.lower_block;
        let q = attitude(b);
        (q.inverse() * (nalgebra::Vector3::from(s.bodies.blade.position) - nalgebra::Vector3::from(b.position))).x
    };
    let rel0 = rel_h(&model.observe(&model.initial_state()));
    let mut rel = Vec::new();
    runner::run(
        &model,
        |_| Default::default(),
        |_| Some(hmc_messages::Command { xy_table: [d, 0.0], ..command() }),
        |s| {
            let expect = d * (1.0 - (-s.sim_time / tau).exp());
            assert!(
                (s.actuators.xy_table[0].stroke - expect).abs() < 1e-12,
                "t {}: {} vs {expect}",
                s.sim_time,
                s.actuators.xy_table[0].stroke
            );
            if s.sim_time >= 1.5 {
                rel.push(rel_h(s) - rel0);
            }
        },
    )
    .unwrap();
    let rel_mean = rel.iter().sum::<f64>() / rel.len() as f64;
    assert!((rel_mean / d - 1.0).abs() < 0.03, "yoke moved {rel_mean} for a {d} m stroke");

    // With the concept's 100 kN limit a 0.2 m step saturates: the load never exceeds it (rounding 1 N),
    // the flag is raised and the piston yields.
    let model = PlantModel::new(&scenario(Configuration::XyTable, 2.0)).unwrap();
    let mut limited = false;
    runner::run(
        &model,
        |_| Default::default(),
        |_| Some(hmc_messages::Command { xy_table: [0.2, 0.0], ..command() }),
        |s| {
            let c = &s.actuators.xy_table[0];
            assert!(c.force.abs() <= 100e3 + 1.0, "{}", c.force);
            limited |= s.flags.force_limit && c.limited;
            if (0.05..0.2).contains(&s.sim_time) {
                // 100 kN accelerates the 114 t yoke at < 1 m/s²: the piston lags the free 5 Hz response.
                assert!(
                    c.stroke < 0.2 * (1.0 - (-s.sim_time / tau).exp()) - 1e-2,
                    "t {} stroke {}",
                    s.sim_time,
                    c.stroke
                );
            }
        },
    )
    .unwrap();
    assert!(limited);
    // Stroke limit: a 0.8 m reference is clamped to 0.5 m and flagged.
    let model = PlantModel::new(&scenario(Configuration::XyTable, 0.1)).unwrap();
    let last = runner::run(
        &model,
        |_| Default::default(),
        |_| Some(hmc_messages::Command { xy_table: [0.8, 0.0], ..command() }),
        |_| {},
    )
    .unwrap();
    let o = model.observe(&last);
    assert!(o.flags.command_clamped && o.actuators.xy_table[0].reference == 0.5);
}

fn wind(s: &hmc_messages::PlantState) -> hmc_messages::WindLoads {
    let t = s.sim_time;
    force(
        [40e3 + 15e3 * (0.3 * t).sin(), 5e3 * (0.7 * t).cos(), 2e3],
        [1e4 * (0.2 * t).sin(), 2e5 * (0.13 * t).sin(), 5e4],
    )
}

fn p_controller(s: &hmc_messages::PlantState) -> Option<hmc_messages::Command> {
    let m = &s.measurement;
    let e = [
        s.blade_root.target[0] - m.root_position[0],
        s.blade_root.target[1] - m.root_position[1],
        s.blade_root.target[2] - m.root_position[2],
    ];
    Some(hmc_messages::Command {
        xy_table: [m.xy_strokes[0] + 0.5 * e[0], m.xy_strokes[1] + 0.5 * e[1]],
        gyro_rate: 2.0 * e[2],
        cog_shift: -0.5 * m.gyro_angle,
        ..command()
    })
}

#[test]
fn two_runs_give_bit_identical_state_histories() {
    // Exact equality (==) of every published message (as JSON text) and of the final internal state.
    let mut sc = scenario(Configuration::Hmc, 30.0);
    sc.sensors.enabled = true;
    let model = PlantModel::new(&sc).unwrap();
    let run = || {
        let mut h = Vec::new();
        let last = runner::run(&model, wind, p_controller, |s| h.push(serde_json::to_string(s).unwrap())).unwrap();
        (h, last)
    };
    let (h1, s1) = run();
    let (h2, s2) = run();
    assert_eq!(h1.len(), 3001);
    assert!(h1 == h2, "histories differ");
    assert!(s1 == s2);
    // And the runs did something (not a trivially constant history).
    assert_ne!(h1[0], h1[3000]);
}

#[test]
fn sensor_model_is_off_by_default_and_seeded_delayed_and_noisy_when_on() {
    let model = PlantModel::new(&scenario(Configuration::Hmc, 1.0)).unwrap();
    let s = model.observe(&model.initial_state());
    assert_eq!(s.measurement.root_position, s.blade_root.position);

    // Delay only (noise 0): measurement(k) = truth(k − 5) for a 0.05 s delay.
    let mut sc = scenario(Configuration::Hmc, 5.0);
    sc.sensors = hmc_messages::scenario::SensorParams {
        enabled: true,
        delay: 0.05,
        root_position_noise: 0.0,
        root_velocity_noise: 0.0,
        stroke_noise: 0.0,
        gyro_angle_noise: 0.0,
        gyro_rate_noise: 0.0,
        yaw_noise: 0.0,
        yaw_rate_noise: 0.0,
        ..Default::default()
    };
    let model = PlantModel::new(&sc).unwrap();
    let mut truth = Vec::new();
    let mut meas = Vec::new();
    runner::run(
        &model,
        wind,
        |_| None,
        |s| {
            truth.push(s.blade_root.position);
            meas.push(s.measurement.root_position);
        },
    )
    .unwrap();
    for k in 5..truth.len() {
        assert_eq!(meas[k], truth[k - 5], "k = {k}");
    }
    // Noise: at rest the deviation is the noise; its standard deviation matches σ = 5 mm within 10 %
    // (2000 samples: standard error of the estimate 1.6 %); the same seed repeats, another seed differs.
    let noisy = |seed: u64| {
        let mut sc = scenario(Configuration::Baseline, 20.0);
        sc.sensors.enabled = true;
        sc.run.seed = seed;
        let model = PlantModel::new(&sc).unwrap();
        let mut d = Vec::new();
        runner::run(
            &model,
            |_| Default::default(),
            |_| None,
            |s| d.push(s.measurement.root_position[0] - s.blade_root.position[0]),
        )
        .unwrap();
        d
    };
    let a = noisy(1);
    assert_eq!(a, noisy(1));
    assert_ne!(a, noisy(2));
    let sd = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
    assert!((sd / 0.005 - 1.0).abs() < 0.1, "σ = {sd}");
}

#[test]
fn stuck_cylinder_holds_its_stroke_and_is_flagged() {
    let mut sc = scenario(Configuration::XyTable, 3.0);
    sc.faults.cylinder_stuck_time = Some(1.0);
    sc.faults.cylinder_stuck = CylinderId::XyX;
    let model = PlantModel::new(&sc).unwrap();
    let mut held = None;
    runner::run(
        &model,
        |_| Default::default(),
        |s| Some(hmc_messages::Command { xy_table: [0.02 * s.sim_time, 0.0], ..command() }),
        |s| {
            if s.sim_time > 1.0 + 1e-9 {
                assert!(s.flags.fault_active);
                let d = s.actuators.xy_table[0].stroke;
                assert_eq!(*held.get_or_insert(d), d); // exactly frozen
            } else {
                assert!(!s.flags.fault_active);
            }
        },
    )
    .unwrap();
    assert!(held.unwrap() > 0.01);
}

#[test]
fn gyroscope_spin_motor_failure_runs_the_spin_down_and_the_moment_with_it() {
    // H_s(t) = H_s,0·e^(−(t − t_f)/τ_f), integrated exactly per step (tolerance 1e-9 relative).
    let mut sc = scenario(Configuration::Gyroscopes, 20.0);
    sc.faults.gyro_spin_failure_time = Some(5.0);
    sc.faults.gyro_spin_down_time_constant = 10.0;
    let model = PlantModel::new(&sc).unwrap();
    let h0 = sc.plant.gyroscope.spin_inertia * sc.plant.gyroscope.spin_speed;
    let last = runner::run(
        &model,
        |_| Default::default(),
        |_| Some(hmc_messages::Command { gyro_rate: 0.01, ..command() }),
        |_| {},
    )
    .unwrap();
    let o = model.observe(&last);
    let expect = h0 * (-(20.0 - 5.0) / 10.0f64).exp();
    assert!(
        (o.actuators.gyroscope.spin_momentum / expect - 1.0).abs() < 1e-9,
        "{} vs {expect}",
        o.actuators.gyroscope.spin_momentum
    );
    assert!(o.flags.fault_active);
    let nh = 2.0 * expect * o.actuators.gyroscope.rate * o.actuators.gyroscope.angle.cos();
    assert!((o.actuators.gyroscope.moment - nh).abs() < 1e-6 * nh.abs().max(1.0));
}

#[test]
fn uqc_slips_when_its_moment_exceeds_the_slip_limit_only_with_the_slip_model_on() {
    // A yaw moment of 2 × m_slip (m_slip = 116 kN m at 261 t, eq. 2.4) on the blade for 5 s. Locked (the
    // study): the limit is exceeded and flagged, no slip. Slip model on: the joint moment stays at the limit
    // (tolerance 1 %: the damper part of the last step), the yoke turns relative to the block, flagged.
    for slip in [false, true] {
        let mut sc = scenario(Configuration::Baseline, 10.0);
        sc.faults.uqc_slip = slip;
        let model = PlantModel::new(&sc).unwrap();
        let lim = model.slip_limit;
        let (mut exceeded, mut slipping, mut max_m) = (false, false, 0.0f64);
        let last = runner::run(
            &model,
            |s| {
                force([0.0; 3], [0.0, 0.0, if s.sim_time < 5.0 { 2.0 * lim * ramp(s.sim_time, 0.0, 1.0) } else { 0.0 }])
            },
            |_| None,
            |s| {
                exceeded |= s.flags.uqc_slip_exceeded;
                slipping |= s.flags.uqc_slipping && s.flags.fault_active;
                max_m = max_m.max(s.uqc.moment[2].abs());
            },
        )
        .unwrap();
        let slip_angle = model.observe(&last).uqc.slip_angle;
        eprintln!("slip {slip}: max moment {max_m:.0} (limit {lim:.0}), slip angle {slip_angle:.4}");
        if slip {
            assert!(slipping && max_m <= lim * 1.01 && slip_angle.abs() > 1e-3);
        } else {
            assert!(exceeded && !slipping && slip_angle == 0.0 && max_m > 1.5 * lim);
        }
    }
}

#[test]
fn divergence_is_an_error_with_the_step_never_nan_states() {
    let model = PlantModel::new(&scenario(Configuration::Baseline, 10.0)).unwrap();
    let r = runner::run(
        &model,
        |_| force([1e8, 0.0, 0.0], [0.0; 3]),
        |_| None,
        |s| {
            assert!(s.bodies.blade.position.iter().all(|x| x.is_finite()));
        },
    );
    match r {
        Err(PlantError::Diverged { step, .. }) => assert!(step > 0),
        other => panic!("expected divergence, got {other:?}"),
    }
    // A command the plant cannot take is an error of the caller's making only if non-finite; the decoder
    // rejects those before the plant, so here a huge but finite reference is just clamped.
    let model = PlantModel::new(&scenario(Configuration::Hmc, 0.1)).unwrap();
    let mut st = model.initial_state();
    let c = hmc_messages::Command { xy_table: [50.0, -50.0], gyro_rate: 50.0, cog_shift: 50.0, ..command() };
    model.step_exchange(&mut st, &Inputs { wind: Default::default(), command: Some(c) }).unwrap();
    assert!(model.observe(&st).flags.command_clamped);
}

#[test]
fn bad_scenarios_are_config_errors_naming_the_key() {
    let mut sc = scenario(Configuration::Hmc, 1.0);
    sc.plant.tugger.pretension = -5.0;
    let e = PlantModel::new(&sc).unwrap_err().to_string();
    assert!(e.contains("plant.tugger.pretension"), "{e}");
    let mut sc = scenario(Configuration::Baseline, 1.0);
    sc.faults.uqc_slip = true;
    sc.run.plant_step = 0.01;
    sc.run.exchange_interval = 0.01;
    let e = PlantModel::new(&sc).unwrap_err().to_string();
    assert!(e.contains("faults.uqc_slip"), "{e}");
}

#[test]
fn linearised_modes_contain_the_pendulum_frequencies() {
    // Baseline without tuggers: the two lowest pendulum modes of the linearisation equal the periods the
    // time simulation gives (VC1 test at table E.3's geometry, L_mh = 33.89 m, L_cog = 9.45 m: 12.51 s in x and
    // 11.53 s in y, within 0.4 % of the analytic models): tolerance 1 % (central differences around the exact
    // equilibrium).
    let mut sc = scenario(Configuration::Baseline, 1.0);
    sc.plant.tugger.enabled = false;
    let model = PlantModel::new(&sc).unwrap();
    let lin = linearise::linearise(&model, &model.initial_state());
    assert_eq!(lin.ss.a.nrows(), lin.ss.states.len());
    assert_eq!(lin.ss.b.ncols(), lin.ss.inputs.len());
    assert_eq!(lin.ss.c.nrows(), lin.ss.outputs.len());
    let modes = linearise::modes(&lin);
    let periods: Vec<f64> = modes.iter().map(|m| 1.0 / m.freq_hz).filter(|p| *p > 5.0).collect();
    eprintln!(
        "periods > 5 s: {periods:?}; first modes {:?}",
        modes.iter().take(6).map(|m| (m.freq_hz, m.damping)).collect::<Vec<_>>()
    );
    for target in [12.510, 11.530] {
        assert!(periods.iter().any(|p| (p / target - 1.0).abs() < 0.01), "{target} not in {periods:?}");
    }
    // B: a wind force along x accelerates the blade's body-axes x velocity by 1/m_b (relative 1e-6: central
    // difference of a linear map).
    let fx = lin.ss.inputs.iter().position(|n| n == "wind force x [N]").unwrap();
    let row = lin.ss.states.iter().position(|n| n == "blade.vx [m/s]").unwrap();
    assert!((lin.ss.b[(row, fx)] * model.bodies.mass[2] - 1.0).abs() < 1e-6, "{}", lin.ss.b[(row, fx)]);
}

#[test]
fn a_sensor_dropout_holds_the_last_measurement_and_is_flagged() {
    // Dropout from 1.0 s for 0.5 s: the measurement must equal the last sample before 1.0 s throughout the
    // interval (exactly: a held value), the flag must be set exactly in [1.0, 1.5), and the measurement must
    // follow the truth again afterwards (sensor model otherwise off ⇒ measurement = truth).
    let mut sc = scenario(Configuration::Hmc, 3.0);
    sc.sensors.dropout_start = 1.0;
    sc.sensors.dropout_duration = 0.5;
    let model = PlantModel::new(&sc).unwrap();
    let mut states = Vec::new();
    runner::run(&model, wind, |_| None, |s| states.push(s.clone())).unwrap();
    let held = states.iter().rev().find(|s| s.sim_time < 1.0 - 1e-9).unwrap().measurement.clone();
    let mut in_dropout = 0;
    for s in &states {
        let inside = s.sim_time >= 1.0 - 1e-9 && s.sim_time < 1.5 - 1e-9;
        assert_eq!(s.flags.sensor_dropout, inside, "t = {}", s.sim_time);
        if inside {
            in_dropout += 1;
            assert_eq!(s.measurement, held, "t = {}", s.sim_time);
            assert!(s.flags.fault_active);
        } else {
            assert_eq!(s.measurement.root_position, s.blade_root.position, "t = {}", s.sim_time);
        }
    }
    assert_eq!(in_dropout, 50, "0.5 s at 100 Hz");
    // The truth kept moving under the held measurement (the wind is not zero).
    let first = states.iter().find(|s| s.flags.sensor_dropout).unwrap();
    let last = states.iter().rev().find(|s| s.flags.sensor_dropout).unwrap();
    assert_ne!(first.blade_root.position, last.blade_root.position);
}

/// The eigenvalues of the mechanical block of A (the active DOF's displacements and velocities, actuator
/// states left out), solved here on their own, independently of `linearise::modes`.
fn mechanical_block_eigenvalues(lin: &linearise::LinearModel) -> nalgebra::DVector<nalgebra::Complex<f64>> {
    let dof: Vec<usize> = (0..hmc_plant::bodies::NDOF).filter(|&j| lin.active[j]).collect();
    let rows: Vec<usize> = dof.iter().copied().chain(dof.iter().map(|&j| hmc_plant::bodies::NDOF + j)).collect();
    let am = nalgebra::DMatrix::from_fn(rows.len(), rows.len(), |r, q| lin.ss.a[(rows[r], rows[q])]);
    am.schur().complex_eigenvalues()
}

#[test]
fn modes_take_the_damping_of_the_eigenvalue() {
    // Without wind and with the actuators held the plant is passive: springs, dampers, gravity and the
    // gyroscopic −ω × h, which does no work. So no mode may have a negative damping ratio (to 1e-6, the
    // central differences' round-off), in any configuration. The undamped-mode estimate φᵀCφ/(2ω) used before
    // session 21 broke this (−0.10 for the y–roll mode of the XY-plane wind-vane model, 1.49 for the HMC's), and
    // so would a sign error in the eigenvalue's conversion. And each mode's frequency and damping must give
    // back an eigenvalue of the mechanical block, λ = ω(−ζ + i√(1−ζ²)), within 1e-6·ω.
    for cfg in [Configuration::Baseline, Configuration::Hmc, Configuration::WindVanes, Configuration::Gyroscopes] {
        let sc = scenario(cfg, 1.0);
        let model = PlantModel::new(&sc).unwrap();
        let lin = linearise::linearise(&model, &model.initial_state());
        let modes = linearise::modes(&lin);
        assert!(modes.len() >= 10, "{cfg:?}: {} modes", modes.len());
        for m in &modes {
            assert!(m.damping > -1e-6 && m.damping < 1.0, "{cfg:?}: {:.4} Hz has ζ = {}", m.freq_hz, m.damping);
            let big = m.shape.iter().cloned().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!((big - 1.0).abs() < 1e-12, "{cfg:?}: shape normalised to its largest entry ({big})");
        }
        // The pendulum along y and the yaw mode: lightly but positively damped.
        assert!(
            modes[0].freq_hz > 0.08 && modes[0].freq_hz < 0.1 && modes[0].damping > 0.0,
            "{cfg:?}: {:?}",
            modes[0].freq_hz
        );
    }
    // The HMC's mechanical block (the active DOF's displacements and velocities) solved here on its own.
    let sc = scenario(Configuration::Hmc, 1.0);
    let model = PlantModel::new(&sc).unwrap();
    let lin = linearise::linearise(&model, &model.initial_state());
    let eig = mechanical_block_eigenvalues(&lin);
    for m in linearise::modes(&lin) {
        let w = 2.0 * std::f64::consts::PI * m.freq_hz;
        let want = nalgebra::Complex::new(-m.damping * w, w * (1.0 - m.damping * m.damping).sqrt());
        let d = eig.iter().map(|e| (e - want).norm()).fold(f64::INFINITY, f64::min);
        assert!(d < 1e-6 * w, "{:.4} Hz ζ {:.5}: nearest eigenvalue {d:e} away", m.freq_hz, m.damping);
    }
}

#[test]
fn the_stiff_joints_leave_a_slow_real_pole_at_minus_k_over_c() {
    // The locked UQC, the XY table's frame and the COG rail hold their non-driven DOF with K = D = 5e8
    // (eq. 4.37, 4.41, 4.45; MODEL.md: K_qc = D_qc). A joint DOF of effective inertia m is then overdamped
    // (D² > 4mK for m < 1.25e8) and its two real roots are ≈ −D/m (fast) and −K/D·(1 + mK/D²) (slow): a cluster
    // at −K/D = −1 1/s, shifted by mK/D² ≈ 2e-4 for the lower block's 1.5e5 kg. That cluster is the "double
    // real pole at −1 1/s" every configuration showed (sessions 20–21). Checked: real eigenvalues of the
    // mechanical block within 1 % of −K/D, at least 4 (baseline: the UQC's DOF the 1.3e8 kg m² blade does not
    // make underdamped) and 10 (HMC: UQC, XY frame, COG rail); with D = 1e9 none is left near −1 and at least
    // as many sit within 1 % of −0.5.
    let real_poles_near = |cfg: Configuration, damping: Option<f64>, at: f64| {
        let mut sc = scenario(cfg, 1.0);
        if let Some(d) = damping {
            sc.plant.uqc.damping = d;
        }
        let model = PlantModel::new(&sc).unwrap();
        let eig = mechanical_block_eigenvalues(&linearise::linearise(&model, &model.initial_state()));
        let k_over_d = sc.plant.uqc.stiffness / sc.plant.uqc.damping;
        let n = eig.iter().filter(|e| e.im.abs() < 1e-3 && (e.re / (at * k_over_d) - 1.0).abs() < 0.01).count();
        (n, k_over_d)
    };
    for (cfg, least) in [(Configuration::Baseline, 4), (Configuration::Hmc, 10)] {
        let (n0, k_over_d) = real_poles_near(cfg, None, -1.0);
        assert!((k_over_d - 1.0).abs() < 1e-12, "the study's K = D: {k_over_d}");
        assert!(n0 >= least, "{cfg:?}: {n0} real poles within 1 % of −K/D");
        let (n_at_one, _) = real_poles_near(cfg, Some(1e9), -2.0);
        assert_eq!(n_at_one, 0, "{cfg:?}: with D = 1e9 the cluster must leave −1 1/s");
        let (n1, k_over_d) = real_poles_near(cfg, Some(1e9), -1.0);
        assert!((k_over_d - 0.5).abs() < 1e-12);
        assert!(n1 >= n0, "{cfg:?}: {n1} real poles within 1 % of −0.5 1/s with D = 1e9, {n0} at −1 with 5e8");
    }
}

#[test]
fn the_assemblys_pitch_mode_is_damped_by_the_tugger_lines_alone() {
    // The HMC assembly's pitch mode (≈ 0.35 Hz; the mode table 3.5's XY gains destabilise, docs/controller-
    // design.md §7.3) turns about a point h below the lower-block COG. The tugger lines sit on the LB at that
    // height, so each line sees the rate h·θ̇ and together they give the damping moment 2·c_t·h²·θ̇. With the
    // inertia about the pivot summed by hand from the bodies, I_p = Σ (I_y + m (z − z_p)²), the damping ratio
    // is ζ = 2 c_t h² / (2 I_p ω). Hoist (vertical cables through the pitch axis), joints (rigid rotation) and
    // crane add next to nothing: ζ within 10 % of the estimate (the mode is not a pure rotation: the
    // pendulum translation of the whole load adds modal mass the estimate leaves out; measured 8 % below it),
    // and < 0.1 % with c_t = 0.
    let pitch_mode = |c_t: f64| {
        let mut sc = scenario(Configuration::Hmc, 1.0);
        sc.plant.tugger.damping = c_t;
        let model = PlantModel::new(&sc).unwrap();
        let lin = linearise::linearise(&model, &model.initial_state());
        let lb = hmc_plant::bodies::LB;
        let mode = linearise::modes(&lin)
            .into_iter()
            .filter(|m| m.freq_hz > 0.25 && m.freq_hz < 0.5)
            .max_by(|a, b| a.shape[6 * lb + 4].abs().total_cmp(&b.shape[6 * lb + 4].abs()))
            .expect("a pitch mode between 0.25 and 0.5 Hz");
        // The damping ratio of the complex eigenvalue (`modes` since session 21; the real mode's φᵀCφ/2ω it
        // gave before counted the stiff joints' 5e8 N m s/rad dampers, which the joints' rigidity keeps from
        // working).
        let zeta = mode.damping;
        (model, mode, zeta)
    };
    let (model, mode, zeta) = pitch_mode(2.22e4);
    let lb = hmc_plant::bodies::LB;
    // Rotation about y: a point at height r_z above the pivot moves dx = θ·r_z.
    let h = mode.shape[6 * lb] / mode.shape[6 * lb + 4];
    let m0 = model.nominal_mechanics();
    let z_p = m0.position[lb].z - h;
    let inertia: f64 = (1..hmc_plant::bodies::NBODY)
        .filter(|&b| model.bodies.active[b])
        .map(|b| model.bodies.inertia[b][1] + model.bodies.mass[b] * (m0.position[b].z - z_p).powi(2))
        .sum();
    let omega = 2.0 * std::f64::consts::PI * mode.freq_hz;
    let c_t = model.scenario.plant.tugger.damping;
    let zeta_hand = 2.0 * c_t * h * h / (2.0 * inertia * omega);
    eprintln!(
        "pitch mode {:.3} Hz, pivot {h:.2} m below the LB COG, I_p {inertia:.3e} kg m², ζ {zeta:.4} (hand {zeta_hand:.4})",
        mode.freq_hz
    );
    assert!(h > 2.0 && h < 8.0, "pivot between the LB and the blade: {h}");
    assert!((zeta / zeta_hand - 1.0).abs() < 0.10, "ζ {zeta} vs tugger-only {zeta_hand}");
    let (_, _, undamped) = pitch_mode(0.0);
    assert!(undamped < 1e-3, "without tugger damping ζ = {undamped}");
}

#[test]
fn the_cog_shift_cylinders_force_is_newton_s_second_law_on_its_counterweight() {
    // AM5.B (the COG-shifting counterweight moved along y^h), force limit lifted, a sinusoidal stroke (0.5 m at
    // 0.1 Hz) and a steady roll moment of 1.5 MN m that tilts the lower block, so that gravity has a part along
    // the rail. Along y of the counterweight's own frame the only forces on it are its cylinder's and gravity's
    // (the joint's other directions are k_uqc, orthogonal to y), so M_cw a·ŷ = F_cog + M_cw g·ŷ at every
    // exchange (a by central differences of the reported velocity, Δt = 10 ms). This is what table 4.6's
    // "max. actuator effort" of COG shifting measures here: the counterweight's inertia as the load sways plus
    // gravity on the tilted rail (docs/plant.md, "Actuator effort"). Tolerance: 1 % of the peak force (the
    // finite difference; measured: 50 N of 24.6 kN, of which gravity along the rail up to 8.9 kN).
    let mut sc = scenario(Configuration::CogShiftCounterweight, 40.0);
    sc.plant.cog_shift.force_limit = 1e9;
    let m_cw = sc.plant.masses.cog_shift_counterweight.cog_counterweight_mass;
    let model = PlantModel::new(&sc).unwrap();
    let (amp, w) = (0.5, 2.0 * std::f64::consts::PI * 0.1);
    let mut states = Vec::new();
    runner::run(
        &model,
        |_| force([0.0; 3], [1.5e6, 0.0, 0.0]),
        |s| Some(hmc_messages::Command { cog_shift: amp * (w * s.sim_time).sin(), ..command() }),
        |s| states.push((s.sim_time, s.bodies.cog_counterweight.clone(), s.actuators.cog_shift.force)),
    )
    .unwrap();
    let g = nalgebra::Vector3::new(0.0, 0.0, -sc.plant.gravity);
    let (mut worst, mut peak, mut peak_gravity) = (0.0f64, 0.0f64, 0.0f64);
    for_each_acceleration(
        &states,
        |s| (s.0, &s.1),
        10.0,
        |(_, body, force), a| {
            let y = attitude(body) * nalgebra::Vector3::y();
            let newton = m_cw * (a - g).dot(&y);
            worst = worst.max((newton - force).abs());
            peak = peak.max(force.abs());
            peak_gravity = peak_gravity.max((m_cw * g.dot(&y)).abs());
        },
    );
    println!(
        "peak COG-cylinder force {peak:.0} N (gravity along the rail up to {peak_gravity:.0} N), largest \
         |M a·y − M g·y − F| {worst:.0} N"
    );
    assert!(peak > 5e3, "the cylinder carries the counterweight's inertia: peak {peak} N");
    assert!(peak_gravity > 100.0, "the roll moment tilts the rail: gravity along it {peak_gravity} N");
    assert!(worst < 0.01 * peak, "Newton's second law along y: residual {worst} N of {peak} N");
}
