//! The planar restriction (`plant.planar`): the study's 3-DOF models of chapter 4 (section 4.1.2) as the
//! 6-DOF plant with the out-of-plane DOFs of every body held at rest (issue #13).

use crate::common;

use common::{force, period, scenario};
use hmc_messages::scenario::plant::{Configuration, PlanarModel};
use hmc_plant::bodies::{CRANE, NBODY};
use hmc_plant::PlantModel;

#[test]
fn out_of_plane_dofs_stay_exactly_at_rest_under_a_wind_load_in_every_direction() {
    // A load with all six components: in the XY plane z, roll and pitch of every body never move (exact:
    // their velocities are held at 0), in the YZ plane x, pitch and yaw; the in-plane DOFs do move.
    for (planar, locked, free) in
        [(PlanarModel::XyPlane, [2usize, 3, 4], [0usize, 1, 5]), (PlanarModel::YzPlane, [0, 4, 5], [1, 2, 3])]
    {
        let mut sc = scenario(Configuration::Baseline, 20.0);
        sc.plant.planar = planar;
        let model = PlantModel::new(&sc).unwrap();
        let mut state = model.initial_state();
        let inputs = hmc_plant::Inputs { wind: force([5e4, 3e4, 2e4], [2e5, 1e5, 5e4]), command: None };
        let mut moved = [0.0f64; 6];
        for _ in 0..sc.run.exchanges() {
            model.step_exchange(&mut state, &inputs).unwrap();
            for b in 0..NBODY {
                for k in 0..6 {
                    let v = state.mech.velocity[6 * b + k];
                    if locked.contains(&k) {
                        assert_eq!(v, 0.0, "{planar:?}: body {b} DOF {k} moves");
                    }
                    if b != CRANE {
                        moved[k] = moved[k].max(v.abs());
                    }
                }
            }
        }
        for k in free {
            assert!(moved[k] > 1e-4, "{planar:?}: in-plane DOF {k} never moved ({})", moved[k]);
        }
    }
}

#[test]
fn xy_plane_baseline_swings_as_the_hoist_pendulum_of_table_e2() {
    // In the XY plane the LB and the blade only translate and yaw: without tuggers the x swing is the
    // pendulum of the suspended mass on the rope, L = L_mh − 2 m (table E.2's L_mh = 38.34 m, the planar
    // models' geometry; the hoist mounts 2 m above the LB COG, table E.3) in series with the crane tip's
    // spring, T = 2π·√(M_tot·(1/k_l + 1/k_c,x)), k_l = M_tot·g/L (eq. 3.16). Tolerance 0.5 %: the crane tip's
    // own mass (its mode is 15× faster) and the cable stretch.
    let mut sc = scenario(Configuration::Baseline, 200.0);
    sc.plant.planar = PlanarModel::XyPlane;
    sc.plant.tugger.enabled = false;
    let model = PlantModel::new(&sc).unwrap();
    let m_tot = model.suspended_mass();
    let l = sc.plant.hoist_length();
    assert!((l - 38.34).abs() < 1e-9, "planar models take table E.2's L_mh: {l}");
    let k_l = m_tot * sc.plant.gravity / (l - sc.plant.geometry.hoist_mount_height);
    let want = 2.0 * std::f64::consts::PI * (m_tot * (1.0 / k_l + 1.0 / sc.plant.crane.stiffness[0])).sqrt();
    let mut state = model.initial_state();
    let mut samples = Vec::new();
    for k in 0..sc.run.exchanges() {
        let t = state.time;
        let f = if (5.0..7.5).contains(&t) { 2e4 } else { 0.0 };
        model
            .step_exchange(&mut state, &hmc_plant::Inputs { wind: force([f, 0.0, 0.0], [0.0; 3]), command: None })
            .unwrap();
        if t > 20.0 && k % 5 == 0 {
            samples.push((state.time, state.mech.position[2][0]));
        }
    }
    let got = period(&samples);
    assert!((got / want - 1.0).abs() < 0.005, "T_x {got:.3} s vs {want:.3} s");
}

#[test]
fn without_saturation_the_gyroscope_moment_is_independent_of_the_precession_angle() {
    // Section 4.4.4, eq. 4.72: the study's idealised run "neglecting the saturation dynamics": M = n·H_s·θ̇ at
    // any angle (exact), against n·H_s·θ̇·cos θ with saturation (eq. 4.71).
    let mut sc = scenario(Configuration::Gyroscopes, 1.0);
    sc.plant.gyroscope.saturation = false;
    let model = PlantModel::new(&sc).unwrap();
    let g = model.gyroscope.unwrap();
    let mut s = model.initial_state().act.gyro;
    s.angle = 80f64.to_radians();
    s.rate = 0.02;
    assert_eq!(g.moment(&s), g.count * g.spin_momentum * 0.02);
    let sat = PlantModel::new(&scenario(Configuration::Gyroscopes, 1.0)).unwrap().gyroscope.unwrap();
    assert!((sat.moment(&s) - g.count * g.spin_momentum * 0.02 * 80f64.to_radians().cos()).abs() < 1e-9);
}
