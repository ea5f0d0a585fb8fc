//! The single actuation methods respond as modelled, and the signs the controller engineer needs
//! (documented in docs/plant.md) hold.

use crate::common;
use common::*;
use hmc_messages::scenario::plant::{Configuration, DriveLoop};
use hmc_messages::{Command, VaneLoads};
use hmc_plant::{runner, PlantModel};

/// Static response of the root to a held command: root position change after `t` seconds (G) [m].
fn root_shift(c: Configuration, t: f64, cmd: Command) -> [f64; 3] {
    let model = PlantModel::new(&scenario(c, t)).unwrap();
    let p0 = model.observe(&model.initial_state()).blade_root.position;
    let last = runner::run(&model, |_| Default::default(), |_| Some(cmd.clone()), |_| {}).unwrap();
    let p = model.observe(&last).blade_root.position;
    [p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]]
}

#[test]
fn command_signs_move_the_root_as_documented() {
    // XY table: +x stroke moves the yoke (and root) towards +x^h ≈ +x; +y stroke towards +y (0.5 s, during
    // the 5 Hz servo response, before the pendulum reacts). Amplitudes: at least half the stroke.
    let d = root_shift(Configuration::XyTable, 0.5, Command { xy_table: [0.05, 0.0], ..command() });
    assert!(d[0] > 0.025, "{d:?}");
    let d = root_shift(Configuration::XyTable, 0.5, Command { xy_table: [0.0, 0.05], ..command() });
    assert!(d[1] > 0.025, "{d:?}");
    // Gyroscopes: a positive precession rate gives a positive moment about x^h, which rolls the load so the
    // root (at −y^b) goes down: after 1 s of 0.01 rad/s the root has dropped (> 1 mm).
    let d = root_shift(Configuration::Gyroscopes, 1.0, Command { gyro_rate: 0.01, ..command() });
    assert!(d[2] < -1e-3, "{d:?}");
    // COG shifting with counterweight: +y^h moves the suspended COG to +y, the load rolls negatively to bring
    // it under the hook and the root rises (after 20 s, quasi-static).
    let d = root_shift(Configuration::CogShiftCounterweight, 20.0, Command { cog_shift: 0.5, ..command() });
    assert!(d[2] > 1e-3, "{d:?}");
}

#[test]
fn power_swivel_turns_the_yoke_with_the_motor_through_the_gearbox() {
    // Speed-loop reading (`plant.power_swivel.inner_loop = "speed"`), τ = 39.6 s: θ_m(t) = r·(t − τ(1 −
    // e^(−t/τ))) for a rate step r. Integrated with the exact lag per step and explicit angle: tolerance 1e-3
    // relative (O(h/τ)). The yoke follows the motor relative to the block within 10 % of θ_m (gearbox windup
    // k_gb = 1.63e7 N m/rad against the hoist's and tuggers' restoring yaw moment on the block).
    let r = 0.01;
    let t = 60.0;
    let mut sc = scenario(Configuration::PowerSwivel, t);
    sc.plant.power_swivel.inner_loop = DriveLoop::Speed;
    sc.plant.power_swivel.reference_limit = 0.1;
    let model = PlantModel::new(&sc).unwrap();
    let last =
        runner::run(&model, |_| Default::default(), |_| Some(Command { power_swivel_rate: r, ..command() }), |_| {})
            .unwrap();
    let o = model.observe(&last);
    let tau = 39.6;
    let expect = r * (t - tau * (1.0 - (-t / tau).exp()));
    let sw = &o.actuators.power_swivel;
    assert!((sw.angle / expect - 1.0).abs() < 1e-3, "{} vs {expect}", sw.angle);
    let rel = o.bodies.blade.euler[2] - o.bodies.lower_block.euler[2];
    assert!((rel / sw.angle - 1.0).abs() < 0.1, "yoke {rel} vs motor {}", sw.angle);
    assert!(o.flags.uqc_slip_exceeded == (o.uqc.moment[2].abs() > o.uqc.slip_limit));
}

#[test]
fn power_swivel_position_loop_follows_eq_3_23() {
    // The default reading: θ_m/θ_m^ref = 1/(τ s + 1), τ = 39.6 s (eq. 3.23, table B.3). A 0.05 rad step held
    // 60 s: θ_m = 0.05 (1 − e^(−60/39.6)) = 0.0390 rad, exact per step (1e-9). The yoke turns with the motor
    // (within 10 %, as above) and the reported reference is the angle.
    let r = 0.05;
    let t = 60.0;
    let model = PlantModel::new(&scenario(Configuration::PowerSwivel, t)).unwrap();
    let last = runner::run(
        &model,
        |_| Default::default(),
        |_| Some(Command { power_swivel_angle: r, power_swivel_rate: 1.0, ..command() }),
        |_| {},
    )
    .unwrap();
    let o = model.observe(&last);
    let expect = r * (1.0 - (-t / 39.6f64).exp());
    let sw = &o.actuators.power_swivel;
    assert!((sw.angle / expect - 1.0).abs() < 1e-6, "{} vs {expect}", sw.angle);
    assert!((sw.rate - r / 39.6 * (-t / 39.6f64).exp()).abs() < 1e-6, "rate {}", sw.rate);
    assert_eq!(sw.reference, r);
    let rel = o.bodies.blade.euler[2] - o.bodies.lower_block.euler[2];
    assert!((rel / sw.angle - 1.0).abs() < 0.1, "yoke {rel} vs motor {}", sw.angle);
}

#[test]
fn wind_vanes_follow_their_angle_reference_and_their_loads_act_on_the_block() {
    // Position loop τ = 0.896 s (table B.3) then the vane inertia on the gearbox (37 rad/s): after 8 s
    // (9 τ) the vane angle equals the reference within 1e-3 rad.
    let model = PlantModel::new(&scenario(Configuration::WindVanes, 8.0)).unwrap();
    let last =
        runner::run(&model, |_| Default::default(), |_| Some(Command { wind_vane_angle: 0.3, ..command() }), |_| {})
            .unwrap();
    let o = model.observe(&last);
    assert!((o.actuators.wind_vanes.angle - 0.3).abs() < 1e-3, "{}", o.actuators.wind_vanes.angle);
    // A vane yaw moment (from the wind node, about the LB COG, G axes) turns the load the same way.
    let model = PlantModel::new(&scenario(Configuration::WindVanes, 10.0)).unwrap();
    let last = runner::run(
        &model,
        |_| {
            let mut w = force([0.0; 3], [0.0; 3]);
            w.vanes = Some(VaneLoads { force: [0.0; 3], moment: [0.0, 0.0, 1e5] });
            w
        },
        |_| None,
        |_| {},
    )
    .unwrap();
    assert!(model.observe(&last).bodies.blade.euler[2] > 1e-4);
}

#[test]
fn every_configuration_starts_at_rest_and_reports_its_masses() {
    // Table E.2 suspended masses (LB + yoke + counterweights) per configuration [t]; 60 s without wind and
    // control stays within 1 mm (as the 600 s HMC/baseline test, shorter here to keep the suite fast).
    let expect = [
        (Configuration::Baseline, 261.0),
        (Configuration::XyTable, 473.0),
        (Configuration::PowerSwivel, 261.0),
        (Configuration::WindVanes, 296.0),
        (Configuration::Gyroscopes, 350.0),
        (Configuration::CogShift, 305.0),
        (Configuration::CogShiftCounterweight, 473.0),
        (Configuration::Hmc, 662.0),
    ];
    for (c, t) in expect {
        let model = PlantModel::new(&scenario(c, 60.0)).unwrap();
        assert!((model.suspended_mass() - t * 1e3).abs() < 1.0, "{c:?}: {}", model.suspended_mass());
        let s0 = model.observe(&model.initial_state());
        assert_eq!(s0.configuration, c.name());
        let (_, worst) = drift_without_loads(&model);
        assert!(worst < 1e-3, "{c:?}: {worst}");
    }
}

#[test]
fn hmc_with_a_proportional_stand_in_controller_and_the_documented_signs_beats_the_baseline() {
    // Closed-loop check of the whole chain (measurement → command semantics → actuators → bodies) with a
    // naive PD stand-in (not the study's controller, that is hmc-control's): XY stroke = e_x,y − 0.3·v,
    // gyro rate = −3·e_z + v_z (negative gain: +rate lowers the root), COG shift integrating −θ_gy (unloads
    // the gyros: +θ_gy needs the counterweight towards −y). Gusty 50 kN drag + yaw moment, 300 s, maxima
    // after 100 s. Expect clear compensation (max e_rad and e_ax both below 60 % of the baseline) and the
    // gyros far from saturation (< 30°): a wrong sign anywhere makes one of these fail.
    let wind = |s: &hmc_messages::PlantState| {
        let t = s.sim_time;
        force(
            [50e3 + 20e3 * (0.31 * t).sin() + 8e3 * (1.3 * t).sin(), 3e3 * (0.5 * t).sin(), 4e3],
            [2e4 * (0.4 * t).sin(), 0.0, 3e4 + 2e4 * (0.23 * t).sin()],
        )
    };
    let ctrl = |s: &hmc_messages::PlantState| {
        let m = &s.measurement;
        let e: Vec<f64> = (0..3).map(|i| s.blade_root.target[i] - m.root_position[i]).collect();
        Some(Command {
            xy_table: [e[0] - 0.3 * m.root_velocity[0], e[1] - 0.3 * m.root_velocity[1]],
            gyro_rate: -3.0 * e[2] + m.root_velocity[2],
            cog_shift: m.cog_shift_stroke - 0.002 * m.gyro_angle,
            ..command()
        })
    };
    let run = |c: Configuration| {
        let model = PlantModel::new(&scenario(c, 300.0)).unwrap();
        let (mut erad, mut eax, mut gy) = (0.0f64, 0.0f64, 0.0f64);
        runner::run(&model, wind, ctrl, |s| {
            if s.sim_time > 100.0 {
                erad = erad.max(s.blade_root.radial_error);
                eax = eax.max(s.blade_root.axial_error);
                gy = gy.max(s.actuators.gyroscope.angle.abs());
            }
        })
        .unwrap();
        (erad, eax, gy)
    };
    let (b_rad, b_ax, _) = run(Configuration::Baseline);
    let (h_rad, h_ax, gy) = run(Configuration::Hmc);
    eprintln!(
        "baseline e_rad {b_rad:.3} e_ax {b_ax:.3}; hmc e_rad {h_rad:.3} e_ax {h_ax:.3}, gyro {:.1}°",
        gy.to_degrees()
    );
    assert!(h_rad < 0.6 * b_rad && h_ax < 0.6 * b_ax, "no compensation");
    assert!(gy < 30f64.to_radians());
}

/// The locked UQC / XY-table joint is a rotational spring of K_uqc = 5e8 N m/rad (eq. 4.37, 4.45): a steady
/// roll couple M on the blade passes through it to the lower block and rolls the blade *relative to* the
/// lower block by M/K_uqc (2 mrad per MN m, 57 mm at the root 28.62 m from the COG). This is why, in the HMC,
/// the COG counterweight has to over-tilt the lower block and needs ≈ 1 + K_lb/K_uqc ≈ 1.8× the rigid-body
/// travel M/(M_cw2 g) (docs/plant.md). Static check after 200 s (the joint's own time constant is
/// D/K = 1 s, the roll pendulum's decay a few tens of seconds): relative roll within 2 % of M/K_uqc; the
/// 2 % covers the residual swing and the small-angle vector of the joint.
#[test]
fn a_roll_couple_on_the_blade_rolls_it_relative_to_the_lower_block_by_m_over_k_uqc() {
    let sc = scenario(Configuration::Hmc, 200.0);
    let k_uqc = sc.plant.uqc.stiffness;
    let model = PlantModel::new(&sc).unwrap();
    let m_x = 1.0e6;
    let base = runner::run(&model, |_| force([0.0; 3], [0.0; 3]), |_| Some(command()), |_| {}).unwrap();
    let loaded = runner::run(&model, |_| force([0.0; 3], [m_x, 0.0, 0.0]), |_| Some(command()), |_| {}).unwrap();
    let roll = |s: &hmc_plant::PlantState| {
        let b = model.observe(s).bodies;
        (b.blade.euler[0], b.lower_block.euler[0])
    };
    let (b0, l0) = roll(&base);
    let (b1, l1) = roll(&loaded);
    let relative = (b1 - b0) - (l1 - l0);
    let want = m_x / k_uqc;
    assert!((relative - want).abs() < 0.02 * want, "relative roll {relative:e} rad vs M/K_uqc = {want:e} rad");
    // The lower block rolls too (hoist bundles 10 m apart: bifilar roll stiffness of the order of 1e8–1e9).
    let k_lb = m_x / (l1 - l0);
    assert!(k_lb > 1e8 && k_lb < 1e9, "lower-block roll stiffness {k_lb:e} N m/rad");
}
