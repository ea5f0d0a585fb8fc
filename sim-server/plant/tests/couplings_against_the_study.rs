//! Issue #13: each coupling, load and actuator evaluated at a known pose and load, against the study's
//! equation evaluated independently here (items 1–7; decisions in docs/plant.md "Decisions of issue #13").

use crate::common;

use common::{command, force, scenario};
use hmc_messages::scenario::plant::{Configuration, DeflectionFrame, GeometryReading, PlanarModel, SlipMass};
use hmc_plant::bodies::{Mechanics, VecN, BLADE, CW_COG, LB};
use hmc_plant::couplings::bushing::Rest;
use hmc_plant::couplings::Kinematics;
use hmc_plant::{runner, PlantModel};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// The baseline for `duration` s with the joints' deflection formed in `frame`, and its model.
fn baseline_in(frame: DeflectionFrame, duration: f64) -> (hmc_messages::scenario::Scenario, PlantModel) {
    let mut sc = scenario(Configuration::Baseline, duration);
    sc.plant.uqc.deflection_frame = frame;
    let model = PlantModel::new(&sc).unwrap();
    (sc, model)
}

/// The generalised force of the LB ↔ yoke joint alone at pose `m`.
fn joint_load(model: &PlantModel, m: &Mechanics) -> VecN {
    let mut gen = VecN::zeros();
    model.joint_blade.apply(m, &Kinematics::new(m), &Rest::default(), false, &mut gen);
    gen
}

#[test]
fn uqc_relative_position_is_formed_in_the_blade_frame_as_eq_4_39_prints_it() {
    // A pose: lower block level at its nominal position, the blade rolled by φ = 2 mrad about x and its COG
    // moved by (1, 2, −3) mm from the nominal offset. Eq. 4.39: δ^b = R(θ_b)ᵀ(o_b − o_h); eq. 4.41 (at rest):
    // f^b = K_qc(δ₀ − δ^b), in B's axes, at B's COG; eq. 4.43: on the LB −R(θ_bh) f^b at B's COG.
    // Evaluated here with rotation matrices, independently of the code's quaternions: relative 1e-9.
    for frame in [DeflectionFrame::Body, DeflectionFrame::Hook] {
        let (sc, model) = baseline_in(frame, 1.0);
        let k = sc.plant.uqc.stiffness;
        let mut m = model.nominal_mechanics();
        let phi = 2e-3;
        m.attitude[BLADE] = UnitQuaternion::from_euler_angles(phi, 0.0, 0.0);
        let d0 = model.body_offsets[BLADE];
        m.position[BLADE] = m.position[LB] + d0 + Vector3::new(1e-3, 2e-3, -3e-3);
        let gen = joint_load(&model, &m);
        let rb = rot_x(phi);
        let rel = m.position[BLADE] - m.position[LB];
        let (f_b, label) = match frame {
            DeflectionFrame::Body => (k * (d0 - rb.transpose() * rel), "eq. 4.39 (blade frame)"),
            DeflectionFrame::Hook => (rb.transpose() * (k * (d0 - rel)), "hook frame"),
        };
        let got_b = Vector3::new(gen[6 * BLADE], gen[6 * BLADE + 1], gen[6 * BLADE + 2]);
        assert!((got_b - f_b).norm() < 1e-9 * f_b.norm(), "{label}: force on the blade {got_b:?} vs {f_b:?}");
        // The rotational part: m^b = −k φ about x (small-angle vector of R_hᵀR_b), B axes ≈ H axes.
        let m_b = Vector3::new(gen[6 * BLADE + 3], gen[6 * BLADE + 4], gen[6 * BLADE + 5]);
        assert!((m_b.x + k * phi).abs() < 1e-6 * k * phi, "{label}: roll moment {m_b:?}");
        // Reaction (eq. 4.43): −R f^b on the LB and the moment of that force about the LB COG.
        let f_h = rb * f_b;
        let got_h = Vector3::new(gen[6 * LB], gen[6 * LB + 1], gen[6 * LB + 2]);
        assert!((got_h + f_h).norm() < 1e-9 * f_h.norm(), "{label}: reaction {got_h:?}");
        let m_h = Vector3::new(gen[6 * LB + 3], gen[6 * LB + 4], gen[6 * LB + 5]);
        let want = -(rb * m_b) + rel.cross(&(-f_h));
        assert!((m_h - want).norm() < 1e-6 * want.norm(), "{label}: reaction moment {m_h:?} vs {want:?}");
    }
}

#[test]
fn a_roll_couple_swings_the_blade_cog_about_the_lower_block_by_l_cog_m_over_k() {
    // Item 1's consequence: a roll couple M on the blade rolls it relative to the LB by M/K_uqc (both frames);
    // with eq. 4.39's blade frame the rest offset turns with the blade, so its COG moves along y relative to
    // the LB by L_cog·M/K_uqc (9.45 m · 1e6 / 5e8 = 18.9 mm); with the hook frame by nothing (< 1 % of that).
    // Tolerance 3 %: the hoist, tuggers and crane also respond to the couple.
    for frame in [DeflectionFrame::Body, DeflectionFrame::Hook] {
        let (sc, model) = baseline_in(frame, 150.0);
        let l_cog = sc.plant.lower_block_to_blade();
        let m_x = 1.0e6;
        let y_rel = |moment: f64| {
            let s = runner::run(&model, |_| force([0.0; 3], [moment, 0.0, 0.0]), |_| None, |_| {}).unwrap();
            let b = model.observe(&s).bodies;
            let q = common::attitude(&b.lower_block);
            (q.inverse() * (Vector3::from(b.blade.position) - Vector3::from(b.lower_block.position))).y
        };
        let dy = y_rel(m_x) - y_rel(0.0);
        let want = l_cog * m_x / sc.plant.uqc.stiffness;
        match frame {
            // +M about x rolls the blade positively: R_x(φ)·(0, 0, −L) = (0, L sin φ, −L cos φ), towards +y.
            DeflectionFrame::Body => assert!((dy - want).abs() < 0.03 * want, "blade frame: Δy {dy:e} vs {want:e}"),
            DeflectionFrame::Hook => assert!(dy.abs() < 0.01 * want, "hook frame: Δy {dy:e} should be ≈ 0"),
        }
    }
}

#[test]
fn each_configuration_takes_its_geometry_from_the_table_the_reading_names() {
    // Item 2. Table E.3: LB at 159.45 m under the tip at 193.34 m ⇒ L_mh = 33.89 m, L_cog = 9.45 m (exact to the
    // table's 0.01 m). Table E.2: baseline L_mh = 38.34 m ⇒ L_cog = 193.34 − 38.34 − 150 = 5.00 m, which
    // table C.1's k_g = L_cog·M_b·g reproduces for AM4 (9.96e6 with 203 t: L_cog = 5.00 m, 0.2 %).
    let at = |c: Configuration, reading: GeometryReading, planar: PlanarModel| {
        let mut sc = scenario(c, 1.0);
        sc.plant.geometry.reading = reading;
        sc.plant.planar = planar;
        let model = PlantModel::new(&sc).unwrap();
        let s = model.observe(&model.initial_state());
        (s.bodies.lower_block.position[2], s.bodies.lower_block.position[2] - s.bodies.blade.position[2])
    };
    for c in Configuration::ALL {
        let (z, l) = at(c, GeometryReading::Study, PlanarModel::None);
        assert!(
            (z - 159.45).abs() < 0.01 && (l - 9.45).abs() < 0.01,
            "{}: 6 DOF uses table E.3: LB z {z}, L_cog {l}",
            c.name()
        );
        let (_, l) = at(c, GeometryReading::TableE3, PlanarModel::None);
        assert!((l - 9.45).abs() < 0.01);
    }
    let (z, l) = at(Configuration::Baseline, GeometryReading::TableE2, PlanarModel::None);
    assert!((z - 155.0).abs() < 0.01 && (l - 5.0).abs() < 0.01, "E.2 baseline: {z} {l}");
    let (_, l) = at(Configuration::Gyroscopes, GeometryReading::Study, PlanarModel::YzPlane);
    assert!((l - 5.0).abs() < 0.01, "planar models use table E.2: {l}");
    let k_g = l * 203e3 * 9.81;
    assert!((k_g / 9.96e6 - 1.0).abs() < 0.005, "table C.1 k_g {k_g:e}");
    let (_, l) = at(Configuration::XyTable, GeometryReading::Study, PlanarModel::XyPlane);
    assert!((l - 9.45).abs() < 0.01, "AM1's table E.2 column has 33.89 m: {l}");
}

#[test]
fn hoist_stiffness_scales_with_one_over_its_length_as_eq_3_62() {
    // Item 4. k_mh = N_falls·k_ax/L_mh (eq. 3.62): 8.05e6 N/m at 33.89 m ⇒ 7.116e6 N/m at 38.34 m. Table C.1's
    // rotational k_l = W_lb²·k_mh/2 (eq. 3.67): 4.02e8 (COG shifting, 33.89 m) and 3.56e8 (gyroscopes,
    // 38.34 m), 0.5 % (the table's three digits).
    for (reading, l, k_l) in [(GeometryReading::TableE3, 33.89, 4.02e8), (GeometryReading::TableE2, 38.34, 3.56e8)] {
        let mut sc = scenario(Configuration::Gyroscopes, 1.0);
        sc.plant.geometry.reading = reading;
        let model = PlantModel::new(&sc).unwrap();
        let k = model.hoist.stiffness;
        assert!((k - 8.05e6 * 33.89 / l).abs() < 1.0, "k_mh {k} at {l} m");
        let w = sc.plant.geometry.lower_block_width;
        assert!((w * w * k / 2.0 / k_l - 1.0).abs() < 0.005, "k_l {:e} vs table C.1 {k_l:e}", w * w * k / 2.0);
    }
}

#[test]
fn tugger_boom_point_moves_along_the_boom_with_the_hoist_length() {
    // Item 5 (tuggers). The boom runs from the hinge to the tip (41.87, 193.34); table E.3 puts the tugger
    // mounting at x = 33.42 m at φ_t = (168.34 − 32.5 − 33.89)/(168.34 − 32.5) = 0.7505 (eq. 4.29), so the hinge
    // is at x_h = (33.42 − 0.7505·41.87)/(1 − 0.7505) = 8.00 m; at L_mh = 38.34 m, φ_t = 0.7178 and the mounting
    // is at 8.00 + 0.7178·33.87 = 32.31 m. Rounding of the table: 5 mm.
    let mut sc = scenario(Configuration::Baseline, 1.0);
    assert!((sc.plant.tugger_mount_x() - 33.42).abs() < 1e-9);
    sc.plant.geometry.reading = GeometryReading::TableE2;
    let phi: f64 = (168.34 - 32.5 - 38.34) / (168.34 - 32.5);
    let phi_e3: f64 = (168.34 - 32.5 - 33.89) / (168.34 - 32.5);
    let hinge = (33.42 - phi_e3 * 41.87) / (1.0 - phi_e3);
    assert!((hinge - 8.0).abs() < 0.01, "hinge {hinge}");
    let want = hinge + phi * (41.87 - hinge);
    assert!((sc.plant.tugger_mount_x() - want).abs() < 1e-9 && (want - 32.31).abs() < 0.005, "{want}");
    let model = PlantModel::new(&sc).unwrap();
    // The equilibrium start translates the crane tip and the boom points together (docs/plant.md): compare
    // the mounting relative to the tip.
    assert!((model.tuggers.crane_centre.x - model.crane_nominal.x - (want - 41.87)).abs() < 1e-9);
    assert!((model.tuggers.phi - phi).abs() < 1e-12);
}

#[test]
fn am5b_counterweight_hangs_l_cog_over_two_below_the_block_and_the_hmc_one_where_table_e3_puts_it() {
    // Item 5 (counterweight). Appendix F.3: with a counterweight the relative z offset is L_cog/2; table E.3
    // puts the HMC's COG counterweight at 157.09 m, 2.36 m below the LB. Exact to the table's 0.01 m.
    let drop = |c: Configuration| {
        let model = PlantModel::new(&scenario(c, 1.0)).unwrap();
        let s = model.observe(&model.initial_state());
        s.bodies.lower_block.position[2] - s.bodies.cog_counterweight.position[2]
    };
    assert!((drop(Configuration::CogShiftCounterweight) - 9.45 / 2.0).abs() < 0.01);
    assert!((drop(Configuration::Hmc) - 2.36).abs() < 0.01);
    let model = PlantModel::new(&scenario(Configuration::Hmc, 1.0)).unwrap();
    assert!((model.body_offsets[CW_COG].z + 2.36).abs() < 1e-12);
}

#[test]
fn gyroscopes_act_on_the_yoke_in_am4_and_on_the_lower_block_frame_in_the_hmc() {
    // Item 5 (gyroscopes, vanes). Section 2.4.4: "Gyroscopes are attached to the blade yoke" (AM4, table E.2's
    // 203 t blade column); in the HMC they are part of the lower-block frame (323 t LB column). With a
    // precession rate θ̇ at θ = 0 the moment n·H_s·θ̇ (eq. 4.65) must appear on that body, about its x axis,
    // and on no other (relative 1e-12).
    for (c, body) in [(Configuration::Gyroscopes, BLADE), (Configuration::Hmc, LB)] {
        let model = PlantModel::new(&scenario(c, 1.0)).unwrap();
        assert_eq!(model.actuator_body, body, "{}", c.name());
        // The generalised force at the initial pose with the pair precessing at `rate` [rad/s].
        let forces_at = |rate: f64| {
            let mut s = model.initial_state();
            s.act.gyro.rate = rate;
            let mut gen = VecN::zeros();
            let env = hmc_plant::integrator::Environment::default();
            let law = hmc_plant::couplings::tugger::TuggerLaw::Elastic;
            hmc_plant::integrator::forces(&model, &s.mech, &s.act, &env, law, &s.faults, &mut gen);
            gen
        };
        let d = forces_at(0.01) - forces_at(0.0);
        let g = model.gyroscope.as_ref().unwrap();
        let want = g.count * g.spin_momentum * 0.01;
        assert!((d[6 * body + 3] - want).abs() < 1e-12 * want, "{}: {} vs {want}", c.name(), d[6 * body + 3]);
        assert!(d.norm() - d[6 * body + 3].abs() < 1e-9 * want, "{}: moment elsewhere {d:?}", c.name());
    }
    let vanes = PlantModel::new(&scenario(Configuration::WindVanes, 1.0)).unwrap();
    assert_eq!(vanes.actuator_body, BLADE, "section 4.1.4: the vanes are attached to the blade yoke");
}

#[test]
fn the_precessed_pair_adds_minus_omega_cross_h_which_does_no_work() {
    // Item 6. At θ = 78° the pair holds h = 2·5.92e6·sin 78° = 1.158e7 N m s along −x; a yaw rate of
    // 0.005 rad/s gives the pitch moment n·H_s·sin θ·ω_z = 57.9 kN m (exact formula, relative 1e-12), its power
    // with any ω is 0, and switched off (`body_rotation_moment = false`, the study's model) nothing but eq. 4.65.
    let model = PlantModel::new(&scenario(Configuration::Hmc, 1.0)).unwrap();
    let mut g = *model.gyroscope.as_ref().unwrap();
    let mut s = model.initial_state().act.gyro;
    s.angle = 78f64.to_radians();
    s.rate = 0.0;
    let m = g.body_moment(&s, &Vector3::new(0.0, 0.0, 0.005));
    let want = 2.0 * 5.92e6 * 78f64.to_radians().sin() * 0.005;
    assert!((m.y - want).abs() < 1e-12 * want && (want - 57.9e3).abs() < 0.1e3, "{m:?} vs {want}");
    let w = Vector3::new(0.003, -0.002, 0.004);
    s.rate = 0.02;
    let m = g.body_moment(&s, &w);
    let power_extra = (m - Vector3::new(g.moment(&s), 0.0, 0.0)).dot(&w);
    assert!(power_extra.abs() < 1e-9, "−ω × h does work: {power_extra}");
    g.body_rotation_moment = false;
    let m = g.body_moment(&s, &w);
    assert_eq!((m.y, m.z), (0.0, 0.0));
    assert!((m.x - g.moment(&s)).abs() == 0.0);
}

#[test]
fn the_slip_limit_counts_the_mass_below_the_pin_by_default_and_the_study_s_m_tot_on_request() {
    // Item 7. Eq. 2.4 with r_slip = 0.32 m, μ = 0.1: baseline 114 t below the pin ⇒ 50.6 kN m, the study's
    // 261 t ⇒ 116 kN m (table 5.2); HMC 516 t ⇒ 229 kN m, 663 t ⇒ 295 kN m. 1 % (table rounding).
    for (c, below, suspended) in [(Configuration::Baseline, 50.6e3, 116e3), (Configuration::Hmc, 229e3, 295e3)] {
        let mut sc = scenario(c, 1.0);
        let model = PlantModel::new(&sc).unwrap();
        assert!((model.slip_limit / below - 1.0).abs() < 0.01, "{}: {}", c.name(), model.slip_limit);
        assert!((model.slip_limit_suspended / suspended - 1.0).abs() < 0.01);
        let st = model.observe(&model.initial_state());
        assert_eq!((st.uqc.slip_limit, st.uqc.slip_limit_suspended), (model.slip_limit, model.slip_limit_suspended));
        sc.plant.uqc.slip_mass = SlipMass::Suspended;
        let model = PlantModel::new(&sc).unwrap();
        assert!((model.slip_limit / suspended - 1.0).abs() < 0.01);
    }
    // A run still completes with the stricter default: the flag counts, the joint does not slip (fault off).
    let model = PlantModel::new(&scenario(Configuration::Baseline, 5.0)).unwrap();
    runner::run(
        &model,
        |_| force([0.0; 3], [0.0, 0.0, 2e5]),
        |_| Some(command()),
        |s| assert!(s.flags.uqc_slip_exceeded || s.sim_time < 1.0),
    )
    .unwrap();
}

#[test]
fn the_xy_cylinder_damper_sees_the_piston_rate_only_in_the_piston_rate_reading() {
    // The blade and the XY counterweight follow their pistons exactly: relative rate δ̇ = ±u̇ along x^h, no
    // spring deflection. Eq. 4.45 as printed, F = k_h(δ₀ + u − δ) − c_h δ̇: the damper resists the commanded
    // motion, F = −c_h u̇ on the blade and +c_h u̇ on the counterweight. With the damper behind the piston
    // (`piston_rate_damping`, docs/controller-design.md §6.2 reading h), F = −c_h(δ̇ − u̇) = 0.
    let rate = 0.2; // u̇ [m/s]
    for reading in [false, true] {
        let mut sc = scenario(Configuration::Hmc, 1.0);
        sc.plant.xy_table.piston_rate_damping = reading;
        let c_h = sc.plant.xy_table.damping;
        let model = PlantModel::new(&sc).unwrap();
        let mut m = model.nominal_mechanics();
        m.velocity[6 * BLADE] = rate; // body axes = G axes at the nominal pose
        m.velocity[6 * hmc_plant::bodies::CW_XY] = -rate;
        let mut act = hmc_plant::actuators::ActuatorState::default();
        act.xy[0].velocity = rate;
        let (rb, rxy, _) = hmc_plant::integrator::rests(&model, &act);
        let kin = Kinematics::new(&m);
        let mut gen = VecN::zeros();
        let blade = model.joint_blade.apply(&m, &kin, &rb, false, &mut gen);
        let cw = model.joint_xy_cw.as_ref().unwrap().apply(&m, &kin, &rxy, false, &mut gen);
        let want = if reading { 0.0 } else { -c_h * rate };
        assert!((blade.force.x - want).abs() < 1e-6 * c_h * rate, "reading {reading}: blade {:?}", blade.force);
        assert!((cw.force.x + want).abs() < 1e-6 * c_h * rate, "reading {reading}: counterweight {:?}", cw.force);
    }
}

#[test]
fn the_xy_table_pitches_the_lower_block_by_its_cylinder_force_times_the_height_between_blade_and_counterweight() {
    // Both XY cylinder sets push along x^h, +F on the blade (L_cog below the LB COG) and −F on the XY
    // counterweight (d_cw below it). Eq. 4.43 + 4.49: the reactions on the lower block cancel as forces and
    // leave the couple F·(L_cog − d_cw) about y^h (table E.3: 9.45 − 4.72 = 4.73 m): the pitch moment that
    // excites the assembly's 0.35 Hz pitch mode (docs/controller-design.md §7.3). Relative 1e-6.
    let sc = scenario(Configuration::Hmc, 1.0);
    let model = PlantModel::new(&sc).unwrap();
    let k = sc.plant.xy_table.stiffness;
    let eps = 1e-3; // [m]: F = k_h·ε
    let mut m = model.nominal_mechanics();
    m.position[BLADE].x -= eps;
    m.position[hmc_plant::bodies::CW_XY].x += eps;
    let kin = Kinematics::new(&m);
    let act = hmc_plant::actuators::ActuatorState::default();
    let (rb, rxy, _) = hmc_plant::integrator::rests(&model, &act);
    let mut gen = VecN::zeros();
    model.joint_blade.apply(&m, &kin, &rb, false, &mut gen);
    model.joint_xy_cw.as_ref().unwrap().apply(&m, &kin, &rxy, false, &mut gen);
    let f = k * eps;
    assert!((gen[6 * BLADE] - f).abs() < 1e-6 * f, "blade {}", gen[6 * BLADE]);
    assert!((gen[6 * hmc_plant::bodies::CW_XY] + f).abs() < 1e-6 * f);
    let lb_force = Vector3::new(gen[6 * LB], gen[6 * LB + 1], gen[6 * LB + 2]);
    assert!(lb_force.norm() < 1e-6 * f, "the reactions cancel as forces: {lb_force:?}");
    let l_cog = m.position[LB].z - m.position[BLADE].z;
    let d_cw = m.position[LB].z - m.position[hmc_plant::bodies::CW_XY].z;
    assert!((l_cog - 9.45).abs() < 1e-9 && (d_cw - 4.72).abs() < 1e-9, "table E.3: {l_cog} {d_cw}");
    let want = f * (l_cog - d_cw);
    let pitch = gen[6 * LB + 4];
    assert!((pitch - want).abs() < 1e-6 * want, "pitch moment {pitch} N m vs F·(L_cog − d_cw) = {want}");
}
