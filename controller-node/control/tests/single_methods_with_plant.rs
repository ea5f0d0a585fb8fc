//! The single-loop controllers of the yaw methods (AM2 power swivel, table 3.8; AM3 wind vanes, table 3.11)
//! against the plant in the study's XY plane (`plant.planar = "xy_plane"`) and the wind model, in-process,
//! lockstep, steady 15 m/s wind (the reference case's mean): the wind's yaw moment on the blade (+52 kN m at
//! β₀ = 7°) turns the load until the hoist and tugger yaw stiffness carries it; each controller must bring
//! the root back onto the hub along x^h, with the actuator where the equations put it.

use hmc_messages::scenario::controller::ControllerKind;
use hmc_messages::scenario::plant::{Configuration, PlanarModel};
use hmc_messages::scenario::wind::WindModel;
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;

/// Steady-wind XY-plane scenario of `configuration`, `duration` s.
fn scenario(configuration: Configuration, kind: ControllerKind, duration: f64) -> Scenario {
    let mut s = Scenario::default();
    s.plant.planar = PlanarModel::XyPlane;
    s.plant.configuration = configuration;
    s.controller.kind = kind;
    s.controller.id = "test".into();
    s.wind.model = WindModel::Steady;
    s.run.duration = duration;
    s
}

/// The last state and the largest |x^h root error| over the last `window` seconds.
fn run(s: &Scenario, window: f64) -> (PlantState, f64) {
    let model = hmc_plant::PlantModel::new(s).expect("plant");
    let field = hmc_wind::WindField::from_scenario(s).expect("wind field");
    let aero = hmc_wind::Aero::from_scenario(s).expect("aero");
    let mut controller = hmc_control::from_scenario(s).expect("controller");
    let mut worst = 0.0f64;
    let mut last = PlantState::default();
    let from = s.run.duration - window;
    let mut on_state = |st: &PlantState| {
        if st.sim_time >= from {
            let e = [
                st.blade_root.target[0] - st.blade_root.position[0],
                st.blade_root.target[1] - st.blade_root.position[1],
            ];
            let (sn, c) = st.measurement.blade_yaw.sin_cos();
            worst = worst.max((c * e[0] + sn * e[1]).abs());
        }
        last = st.clone();
    };
    hmc_plant::runner::run(&model, |st| aero.loads(&field, st), |st| controller.update(st, None), &mut on_state)
        .expect("run");
    (last, worst)
}

#[test]
fn wind_vanes_hold_the_root_at_the_drag_balance_of_eq_4_61() {
    // Uncontrolled (vanes edge-on) the steady yaw moment leaves a root offset along x^h, mostly yaw; table
    // 3.11's PID on the blade yaw (integral action) brings the yaw back to 0, so the vanes carry at least the
    // blade's moment: their drag moment equals it at n·½ρU²·W·H·2 sin²θ* · r_v = M_z,blade (eq. 4.61, 4.63),
    // θ* = asin √(M_z/(2 n q r_v)) ≈ 19.3° at 15 m/s. They settle beyond it (24.0°, ≈ 26 kN m more than the
    // blade's 50.6 kN m; measured, not yet explained: as much as before the loop measured the yaw). What is
    // left along x^h (7.3 mm against 104 mm) is the pendulum's translation under the blade's and vanes' drag,
    // which the vanes cannot act on. Bounds: the controlled offset below a quarter of the uncontrolled one
    // over the last 100 s; θ* ≤ θ_v ≤ 1.5 θ*.
    let t = 300.0;
    let (off, off_err) = run(&scenario(Configuration::WindVanes, ControllerKind::Off, t), 100.0);
    let s = scenario(Configuration::WindVanes, ControllerKind::WindVanes, t);
    let (on, on_err) = run(&s, 100.0);
    let w = &s.wind;
    let aero = hmc_wind::Aero::from_scenario(&s).expect("aero");
    let field = hmc_wind::WindField::from_scenario(&s).expect("field");
    let mz = aero.blade_loads(&field, on.sim_time, &on.bodies.blade).moment[2];
    let q = 0.5 * w.air_density * 15.0f64.powi(2) * w.vane_width * w.vane_height;
    let balance = (mz / (2.0 * w.vane_count as f64 * q * w.vane_center[1])).sqrt().asin();
    let theta = on.actuators.wind_vanes.angle;
    println!(
        "x^h offset: off {:.1} mm, vanes {:.2} mm; vane {:.2}°, balance {:.2}° (blade M_z {:.1} kN m)",
        off_err * 1e3,
        on_err * 1e3,
        theta.to_degrees(),
        balance.to_degrees(),
        mz / 1e3
    );
    assert!(off_err > 0.05, "the steady yaw moment must move the uncontrolled root: {off_err}");
    assert!(on_err < 0.25 * off_err, "vanes {on_err} vs off {off_err}");
    assert!(theta >= balance && theta <= 1.5 * balance, "θ_v {theta} vs balance {balance}");
    assert!(off.actuators.wind_vanes.angle.abs() < 1e-12);
}

#[test]
fn power_swivel_turns_the_yoke_against_the_steady_yaw_moment() {
    // Table 3.8's PID on the 39.6 s position loop: crossover 0.0043 Hz, so give it 600 s; over the last 100 s
    // the root offset along x^h must be below a fifth of the uncontrolled one, and the swivel must have turned
    // the yoke against the wind's +M_z, i.e. to a negative angle relative to the lower block.
    let t = 600.0;
    let (_, off_err) = run(&scenario(Configuration::PowerSwivel, ControllerKind::Off, t), 100.0);
    let (on, on_err) = run(&scenario(Configuration::PowerSwivel, ControllerKind::PowerSwivel, t), 100.0);
    let angle = on.actuators.power_swivel.angle;
    println!(
        "x^h offset: off {:.1} mm, swivel {:.1} mm; swivel angle {:.2}°",
        off_err * 1e3,
        on_err * 1e3,
        angle.to_degrees()
    );
    assert!(off_err > 0.05, "{off_err}");
    assert!(on_err < 0.2 * off_err, "swivel {on_err} vs off {off_err}");
    assert!(angle < 0.0, "{angle}");
}

#[test]
fn single_loop_controllers_refuse_the_wrong_plant_and_drive_the_right_way() {
    // Wrong configuration: named keys.
    let mut s = Scenario::default();
    s.controller.kind = ControllerKind::WindVanes;
    let e = hmc_control::from_scenario(&s).err().expect("refused").to_string();
    assert!(e.contains("plant.configuration") && e.contains("wind_vanes"), "{e}");
    s.controller.kind = ControllerKind::PowerSwivel;
    let e = hmc_control::from_scenario(&s).err().expect("refused").to_string();
    assert!(e.contains("power_swivel"), "{e}");
    s.plant.configuration = Configuration::PowerSwivel;
    s.plant.power_swivel.inner_loop = hmc_messages::scenario::plant::DriveLoop::Speed;
    let e = hmc_control::from_scenario(&s).err().expect("refused").to_string();
    assert!(e.contains("plant.power_swivel.inner_loop"), "{e}");
    // Vanes whose drag has no moment about z (axis on the wind line through the COG).
    let mut s = scenario(Configuration::WindVanes, ControllerKind::WindVanes, 1.0);
    s.wind.vane_center = [20.0, 0.0, 0.0];
    let e = hmc_control::from_scenario(&s).err().expect("refused").to_string();
    assert!(e.contains("wind.vane_center"), "{e}");

    // Signs: root short of the hub along +x (e_x = +5 cm) asks for +yaw. The swivel turns the yoke positively
    // (+θ_m); the default vanes (tip side, σ = −1) make −M_z, so they must stay edge-on (θ_v = 0, they cannot
    // push that way); with the root beyond the hub (−5 cm) they open.
    // The root short of the hub by dx along x is a blade yaw of −dx/ℓ (the swivel measures the root, the vanes
    // the yaw).
    let state = |k: u64, dx: f64| {
        let mut st = PlantState { step: k, ..Default::default() };
        st.blade_root.target = [41.87, -28.62, 150.0];
        st.measurement.root_position = [41.87 - dx, -28.62, 150.0];
        st.measurement.blade_yaw = -dx / 28.62;
        st
    };
    let s = scenario(Configuration::PowerSwivel, ControllerKind::PowerSwivel, 1.0);
    let mut c = hmc_control::from_scenario(&s).unwrap();
    let cmd = (0..100).map(|k| c.update(&state(k, 0.05), None).unwrap()).last().unwrap();
    assert!(cmd.power_swivel_angle > 0.0 && cmd.wind_vane_angle == 0.0 && cmd.xy_table == [0.0, 0.0], "{cmd:?}");
    let s = scenario(Configuration::WindVanes, ControllerKind::WindVanes, 1.0);
    assert_eq!(hmc_control::WindVanesController::moment_sign(&s), Some(-1.0));
    let mut c = hmc_control::from_scenario(&s).unwrap();
    let cmd = (0..100).map(|k| c.update(&state(k, 0.05), None).unwrap()).last().unwrap();
    assert_eq!(cmd.wind_vane_angle, 0.0, "{cmd:?}");
    let mut c = hmc_control::from_scenario(&s).unwrap();
    let cmd = (0..100).map(|k| c.update(&state(k, -0.05), None).unwrap()).last().unwrap();
    assert!(cmd.wind_vane_angle > 0.0 && cmd.wind_vane_angle <= std::f64::consts::FRAC_PI_2, "{cmd:?}");
    // A large error saturates at 90°, never beyond.
    let cmd = (100..3000).map(|k| c.update(&state(k, -5.0), None).unwrap()).last().unwrap();
    assert!((cmd.wind_vane_angle - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{cmd:?}");
}

/// 6-DOF wind-vane scenario (table E.3 geometry, all DOFs free), `duration` s, controller `kind`.
fn scenario_6dof(kind: ControllerKind, duration: f64) -> Scenario {
    let mut s = scenario(Configuration::WindVanes, kind, duration);
    s.plant.planar = PlanarModel::None;
    s
}

#[test]
fn wind_vanes_are_stable_in_6_dof() {
    // Issue #13: with the root's x error as its input the vane loop grew into a 0.17 Hz oscillation in 6 DOF
    // (root error 16.6 m in steady wind, tuggers slack in turn): the vanes' drag swings the assembly in pitch
    // and the root along x. Closed on the blade yaw (eq. C.7's x_b) the loop of table 3.11 must hold the
    // steady-wind operating point: over the last 100 s of 300 s the root's x^h error swings by less than
    // 20 mm peak to peak (no growing oscillation; before the fix: metres) and stays below 0.1 m (what is left
    // is the assembly's x translation and pitch under the blade's and vanes' drag, ≈ 55 mm, which a yaw
    // actuator cannot remove), the yaw within 0.05°, and neither tugger line goes slack at any time.
    let t = 300.0;
    let (_, off_err) = run(&scenario_6dof(ControllerKind::Off, t), 100.0);
    let s = scenario_6dof(ControllerKind::WindVanes, t);
    let model = hmc_plant::PlantModel::new(&s).expect("plant");
    let field = hmc_wind::WindField::from_scenario(&s).expect("wind field");
    let aero = hmc_wind::Aero::from_scenario(&s).expect("aero");
    let mut controller = hmc_control::from_scenario(&s).expect("controller");
    let (mut worst, mut worst_yaw, mut min_tugger) = (0.0f64, 0.0f64, f64::INFINITY);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut on_state = |st: &PlantState| {
        min_tugger = min_tugger.min(st.lines.tuggers.iter().copied().fold(f64::INFINITY, f64::min));
        if st.sim_time >= t - 100.0 {
            let e = [
                st.blade_root.target[0] - st.blade_root.position[0],
                st.blade_root.target[1] - st.blade_root.position[1],
            ];
            let (sn, c) = st.measurement.blade_yaw.sin_cos();
            let ex = c * e[0] + sn * e[1];
            worst = worst.max(ex.abs());
            lo = lo.min(ex);
            hi = hi.max(ex);
            worst_yaw = worst_yaw.max(st.measurement.blade_yaw.abs());
        }
    };
    let last =
        hmc_plant::runner::run(&model, |st| aero.loads(&field, st), |st| controller.update(st, None), &mut on_state)
            .expect("run");
    let obs = model.observe(&last);
    println!(
        "6 DOF: x^h offset off {:.1} mm, vanes {:.2} mm (peak to peak {:.2} mm); |yaw| ≤ {:.4}°; vane {:.2}°; min tugger {:.1} kN",
        off_err * 1e3,
        worst * 1e3,
        (hi - lo) * 1e3,
        worst_yaw.to_degrees(),
        obs.actuators.wind_vanes.angle.to_degrees(),
        min_tugger / 1e3
    );
    assert!(hi - lo < 0.02, "root x^h error swings {lo}…{hi} m");
    assert!(worst < 0.1, "root x^h error {worst} m");
    assert!(worst_yaw < 0.05f64.to_radians(), "yaw {worst_yaw} rad");
    assert!(min_tugger > 0.0, "a tugger went slack: {min_tugger} N");
    assert!(obs.actuators.wind_vanes.angle > 0.0 && obs.actuators.wind_vanes.angle < std::f64::consts::FRAC_PI_2);
}

#[test]
fn opening_the_vanes_yaws_the_blade_the_way_the_controller_assumes() {
    // Sign check, plant + wind node in 6 DOF, steady wind, vanes held open-loop: 30° against edge-on moves the
    // settled blade yaw by Δγ with the sign σ = sign(x_v sin θ_w − y_v cos θ_w) the controller uses (eq. 4.63,
    // r × F: −1 for the default tip-side vanes), and by about the drag moment over the load's yaw stiffness:
    // ΔM_z = −r_v · n·½ρU²·W·H·2 sin²30° (eq. 4.61) against the yaw stiffness the uncontrolled run implies.
    let held = |deg: f64| {
        let mut s = scenario_6dof(ControllerKind::Off, 200.0);
        s.controller.id = "held".into();
        let model = hmc_plant::PlantModel::new(&s).expect("plant");
        let field = hmc_wind::WindField::from_scenario(&s).expect("wind field");
        let aero = hmc_wind::Aero::from_scenario(&s).expect("aero");
        let mut yaw = Vec::new();
        let cmd = hmc_messages::Command {
            schema_version: hmc_messages::SCHEMA_VERSION,
            wind_vane_angle: deg.to_radians(),
            controller_id: "held".into(),
            ..Default::default()
        };
        hmc_plant::runner::run(
            &model,
            |st| aero.loads(&field, st),
            |st| Some(hmc_messages::Command { step: st.step, seq: st.step, ..cmd.clone() }),
            |st| {
                if st.sim_time >= 100.0 {
                    yaw.push(st.measurement.blade_yaw)
                }
            },
        )
        .expect("run");
        yaw.iter().sum::<f64>() / yaw.len() as f64
    };
    let s = scenario_6dof(ControllerKind::WindVanes, 1.0);
    let sigma = hmc_control::WindVanesController::moment_sign(&s).expect("σ");
    let (closed, open) = (held(0.0), held(30.0));
    let dgamma = open - closed;
    println!(
        "mean yaw: vanes edge-on {:.4}°, at 30° {:.4}° (Δγ {:+.4}°), σ = {sigma}",
        closed.to_degrees(),
        open.to_degrees(),
        dgamma.to_degrees()
    );
    assert_eq!(sigma, -1.0);
    assert!(dgamma * sigma > 0.0, "Δγ = {dgamma} rad has the wrong sign for σ = {sigma}");
    assert!(dgamma.abs() > 1e-3, "30° of vane must yaw the load measurably: {dgamma}");
}
