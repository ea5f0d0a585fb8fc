//! Acceptance: static equilibrium is real; VC1 pendulum periods (appendix D); VC2 static wind balance.

use crate::common;
use common::*;
use hmc_messages::scenario::plant::Configuration;
use hmc_plant::{runner, PlantModel};
use nalgebra::DMatrix;

#[test]
fn no_wind_no_control_600_s_every_body_stays_within_1_mm_of_its_start() {
    // The requirement is 1 mm; an exact equilibrium keeps the drift at rounding level, so any real residual
    // force (≥ 1 N on a 2e5 N/m pendulum ⇒ ≥ 5 µm oscillation) would already show.
    for c in [Configuration::Hmc, Configuration::Baseline] {
        let model = PlantModel::new(&scenario(c, 600.0)).unwrap();
        let (last, worst) = drift_without_loads(&model);
        assert_eq!(last.step, 60_000);
        assert!(worst < 1e-3, "{c:?}: a body moved {worst:.3e} m");
        // The blade starts at its table-E.3 position, root at the hub.
        let s0 = model.observe(&model.initial_state());
        assert!(dist(s0.blade_root.position, s0.blade_root.target) < 1e-3, "{:?}", s0.blade_root);
        // Tuggers carry their pretension exactly at the start (40 kN, rounding only).
        assert!((s0.lines.tuggers[0] - 40e3).abs() < 1e-3 && (s0.lines.tuggers[1] - 40e3).abs() < 1e-3);
    }
}

/// Analytic linear models of appendix D's hoist pendulum, from the equilibrium geometry of `model`:
/// returns (x-period, y-period, static x-displacement of the blade COG under a force `fx` at it).
///
/// - y: the two bundles form a parallelogram (both 10 m apart at tip and block), so the load translates:
///   a simple pendulum of cable length ℓ in series with the crane tip (m_cy, k_cy). Tuggers add the
///   lateral string stiffness 2F_pre/L_t of the two taut lines at the LB COG (their boom end moving with
///   φ_t times the tip).
/// - x: the load hangs from a hinge line (the two mountings) 2 m above the LB COG: a double pendulum
///   (cable angle φ₁, body angle φ₂) on the compliant crane tip (m_cx, k_cx). Tuggers add 2k_t at the LB
///   COG, against φ_t times the tip displacement.
fn analytic(model: &PlantModel, tuggers: bool, fx: f64) -> (f64, f64, f64) {
    let sc = &model.scenario.plant;
    let s0 = model.observe(&model.initial_state());
    let g = sc.gravity;
    let m_tot = model.suspended_mass();
    let tip = s0.bodies.crane_tip.position;
    let lb = s0.bodies.lower_block.position;
    let hm = sc.geometry.hoist_mount_height;
    let ell = tip[2] - (lb[2] + hm);
    // composite COG and inertia about the hinge line (y axis through the mountings)
    let hinge_z = lb[2] + hm;
    let mut zc = 0.0;
    let mut i_h = 0.0;
    for b in 1..5 {
        if !model.bodies.active[b] {
            continue;
        }
        let z = s0.bodies.lower_block.position[2] + model.body_offsets[b][2];
        let d = hinge_z - z;
        zc += model.bodies.mass[b] * d;
        i_h += model.bodies.inertia[b][1] + model.bodies.mass[b] * d * d;
    }
    let l_c = zc / m_tot;
    let i_cog = i_h - m_tot * l_c * l_c;
    let l_blade = hinge_z - s0.bodies.blade.position[2];
    let (mcx, mcy) = (sc.crane.mass[0], sc.crane.mass[1]);
    let (kcx, kcy) = (sc.crane.stiffness[0], sc.crane.stiffness[1]);
    let phi = model.tuggers.phi;
    let l_t = lb[0] - model.tuggers.crane_centre[0];
    let (kt_x, kt_y) = if tuggers { (2.0 * sc.tugger.stiffness, 2.0 * sc.tugger.pretension / l_t) } else { (0.0, 0.0) };

    // x: q = (x_c, φ1, φ2); COG x = x_c + ℓφ1 + l_c φ2, LB COG x = x_c + ℓφ1 + hm φ2.
    let j = [1.0, ell, l_c];
    let jt = [1.0 - phi, ell, hm]; // tugger elongation direction (LB point minus boom point)
    let mut mx = DMatrix::zeros(3, 3);
    let mut kx = DMatrix::zeros(3, 3);
    for r in 0..3 {
        for c in 0..3 {
            mx[(r, c)] = m_tot * j[r] * j[c];
            kx[(r, c)] = kt_x * jt[r] * jt[c];
        }
    }
    mx[(0, 0)] += mcx;
    mx[(2, 2)] += i_cog;
    kx[(0, 0)] += kcx;
    kx[(1, 1)] += m_tot * g * ell;
    kx[(2, 2)] += m_tot * g * l_c;
    let tx = lowest_period(&mx, &kx);
    // static: K q = Jbᵀ F with the force at the blade COG, x_b = x_c + ℓφ1 + l_blade φ2
    let jb = nalgebra::DVector::from_vec(vec![1.0, ell, l_blade]);
    let q = kx.clone().lu().solve(&(&jb * fx)).unwrap();
    let xb = jb.dot(&q);

    // y: q = (y_c, φ); load y = y_c + ℓφ; tugger lateral: (1 − φ_t) y_c + ℓφ
    let mut my = DMatrix::zeros(2, 2);
    let mut ky = DMatrix::zeros(2, 2);
    let j = [1.0, ell];
    let jt = [1.0 - phi, ell];
    for r in 0..2 {
        for c in 0..2 {
            my[(r, c)] = m_tot * j[r] * j[c];
            ky[(r, c)] = kt_y * jt[r] * jt[c];
        }
    }
    my[(0, 0)] += mcy;
    ky[(0, 0)] += kcy;
    ky[(1, 1)] += m_tot * g * ell;
    (tx, lowest_period(&my, &ky), xb)
}

/// VC1 (appendix D): 1 m/s² on the blade COG for 2.5 s (scaled by `a`), then free swing.
#[allow(clippy::type_complexity)]
fn vc1(model: &PlantModel, axis: usize, a: f64) -> (f64, Vec<(f64, f64)>, f64, f64, Vec<(f64, f64)>) {
    let mb = model.bodies.mass[2];
    let s0 = model.observe(&model.initial_state());
    let b0 = s0.bodies.blade.position;
    let c0 = s0.bodies.crane_tip.position;
    let mut samples = Vec::new();
    let mut energy = Vec::new();
    let e0 = hmc_plant::observe::mechanical_energy(model, &model.initial_state());
    let mut state = model.initial_state();
    let (mut max_tip, mut max_load) = (0.0f64, 0.0f64);
    for k in 0..model.scenario.run.exchanges() {
        let s = model.observe(&state);
        if s.sim_time > 20.0 {
            samples.push((s.sim_time, s.bodies.blade.position[axis]));
            if k % 100 == 0 {
                energy.push((s.sim_time, hmc_plant::observe::mechanical_energy(model, &state) - e0));
            }
        }
        max_tip = max_tip.max((s.bodies.crane_tip.position[axis] - c0[axis]).abs());
        max_load = max_load.max((s.bodies.blade.position[axis] - b0[axis]).abs());
        let mut f = [0.0; 3];
        if (10.0..12.5).contains(&s.sim_time) {
            f[axis] = mb * a;
        }
        let inputs = hmc_plant::Inputs { wind: force(f, [0.0; 3]), command: None };
        model.step_exchange(&mut state, &inputs).unwrap();
    }
    (period(&samples), samples, max_tip, max_load, energy)
}

#[test]
fn vc1_pendulum_periods_match_the_hoist_pendulum_without_and_with_tuggers() {
    // Tolerance 3 % (the issue's): the analytic models neglect the crane's rotational compliance, the
    // cable stretch and the x–yaw coupling of the 6-DOF model, each well below 1 %.
    for tuggers in [false, true] {
        let mut sc = scenario(Configuration::Baseline, 300.0);
        sc.plant.tugger.enabled = tuggers;
        // With tuggers the excitation is small enough that both lines stay taut (F_pre/k_t = 8 cm of stretch).
        let a = if tuggers { 0.02 } else { 1.0 };
        let model = PlantModel::new(&sc).unwrap();
        let (tx_a, ty_a, _) = analytic(&model, tuggers, 0.0);
        let (ty, _sy, tip_y, load_y, ey) = vc1(&model, 1, a);
        let (tx, _sx, tip_x, load_x, ex) = vc1(&model, 0, a);
        eprintln!("tuggers {tuggers}: T_x {tx:.3} s (analytic {tx_a:.3}), T_y {ty:.3} s (analytic {ty_a:.3}); tip/load {:.4} {:.4}", tip_x / load_x, tip_y / load_y);
        assert!((ty / ty_a - 1.0).abs() < 0.03, "y: {ty} vs {ty_a}");
        assert!((tx / tx_a - 1.0).abs() < 0.03, "x: {tx} vs {tx_a}");
        // The motion decays: the mechanical energy above the equilibrium (kinetic + potential, see
        // `mechanical_energy`), averaged over 40 s windows (≥ 3 periods), never grows after the excitation
        // and has dropped by the end. Windowed because symplectic Euler's energy error oscillates with
        // relative amplitude ≈ ω·h/2 ≈ 5e-4 at twice the swing frequency (its modified energy is exact);
        // 1e-4 relative slack per window. (The swing amplitude alone is not monotonic: the tuggers couple
        // the y swing to yaw and the energy beats between those modes.)
        for e in [&ex, &ey] {
            let means: Vec<f64> =
                e.chunks(40).filter(|c| c.len() == 40).map(|c| c.iter().map(|p| p.1).sum::<f64>() / 40.0).collect();
            for w in means.windows(2) {
                assert!(w[1] <= w[0] * (1.0 + 1e-4), "energy grew {} → {} J", w[0], w[1]);
            }
            let (first, last) = (means[0], means[means.len() - 1]);
            eprintln!("energy {first:.3} J → {last:.3} J");
            assert!(last < first && first > 0.0, "no decay: {first} → {last}");
        }
        // The crane tip moves far less than the load (< 10 %; the tip is 2 orders stiffer than the pendulum).
        assert!(tip_x < 0.1 * load_x && tip_y < 0.1 * load_y, "tip {tip_x} {tip_y} load {load_x} {load_y}");
    }
}

#[test]
fn vc2_constant_wind_force_settles_where_hoist_and_tugger_restoring_forces_balance_it() {
    // A uniform 15 m/s flow from t = 50 s, replaced by its constant drag on the blade (the wind library is
    // another crate): 60 kN along +x (order of the blade drag at 15 m/s), ramped over 100 s so the load
    // arrives at rest, then held 100 s. Compared with the static solution of the analytic model (tolerance
    // 5 %, the issue's: the analytic model neglects the load tilt's effect on the tugger geometry and the
    // crane rotations).
    let fx = 60e3;
    for tuggers in [true, false] {
        let mut sc = scenario(Configuration::Baseline, 300.0);
        sc.plant.tugger.enabled = tuggers;
        let model = PlantModel::new(&sc).unwrap();
        let (_, _, xb) = analytic(&model, tuggers, fx);
        let x0 = model.observe(&model.initial_state()).bodies.blade.position[0];
        let mut x = 0.0;
        runner::run(
            &model,
            |s| {
                let ramp = ((s.sim_time - 50.0) / 100.0).clamp(0.0, 1.0);
                let r = ramp * ramp * (3.0 - 2.0 * ramp); // smooth step
                force([fx * r, 0.0, 0.0], [0.0; 3])
            },
            |_| None,
            |s| x = s.bodies.blade.position[0] - x0,
        )
        .unwrap();
        eprintln!("tuggers {tuggers}: static x {x:.4} m, analytic {xb:.4} m");
        assert!((x / xb - 1.0).abs() < 0.05, "{x} vs {xb}");
    }
}
