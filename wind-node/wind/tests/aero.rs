//! Strip-theory loads on the IEA 15 MW blade and the wind vanes (study section 4.1.4, figure 5.17).

use hmc_messages::scenario::{wind::WindModel, Scenario, WindParams};
use hmc_messages::{BodyState, PlantState};
use hmc_wind::{Aero, BodyLoads, WindField};

const COG: [f64; 3] = [41.87, 0.0, 150.0];

fn blade_at_rest() -> BodyState {
    BodyState { position: COG, quaternion: [1.0, 0.0, 0.0, 0.0], ..Default::default() }
}

fn aero_with_pitch(beta0_deg: f64) -> Aero {
    let w = WindParams { static_pitch: beta0_deg.to_radians(), ..Default::default() };
    Aero::new(&w).expect("aero model")
}

fn loads_at(beta0_deg: f64, field: &WindField, body: &BodyState) -> BodyLoads {
    aero_with_pitch(beta0_deg).blade_loads(field, 0.0, body)
}

/// Moments about the COG for β₀ = −180° … 180° in 1° steps, uniform 12 m/s along +x (figure 5.17).
fn sweep() -> Vec<(f64, BodyLoads)> {
    let field = WindField::steady(12.0, 0.0);
    (-180..=180).map(|d| (d as f64, loads_at(d as f64, &field, &blade_at_rest()))).collect()
}

#[test]
fn pitch_sweep_moments_are_continuous_change_sign_and_mz_is_small_near_0_and_minus_180() {
    let s = sweep();
    for (b, l) in s.iter().step_by(15) {
        println!(
            "β₀ = {b:6.0}°: F = [{:9.0} {:9.0} {:9.0}] N, M = [{:10.0} {:10.0} {:10.0}] N m",
            l.force[0], l.force[1], l.force[2], l.moment[0], l.moment[1], l.moment[2]
        );
    }
    for c in 0..3 {
        let m: Vec<f64> = s.iter().map(|(_, l)| l.moment[c]).collect();
        let range =
            m.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - m.iter().cloned().fold(f64::INFINITY, f64::min);
        // Continuity: a 1° step never changes a moment by more than 10 % of its full range (the polars are
        // continuous; the steepest part is the stall break, ~3 % per degree here).
        let max_jump = m.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
        println!("M[{c}]: range {range:.0} N m, largest 1° jump {max_jump:.0} N m");
        assert!(max_jump < 0.1 * range, "M[{c}] jumps by {max_jump} of {range}");
        // Sign change over the sweep (M_z is mostly negative — drag on the tip side — and turns positive where
        // the cylinder-like root's drag dominates, near 0° and ±180°: only ~3 % of its range, so 1 %).
        assert!(m.iter().any(|v| *v > 0.01 * range) && m.iter().any(|v| *v < -0.01 * range), "M[{c}] keeps its sign");
        // −180° and +180° are the same blade orientation.
        assert!((m[0] - m[m.len() - 1]).abs() < 1e-6 * range.max(1.0));
    }
    // |M_z| small near β₀ ≈ −180° and near 0° compared with its peak (figure 5.17 and section 5.5.7:
    // "a large region that results in a low moment around the z-axis is observed around 0 and −180 degrees").
    let mz = |deg: f64| s.iter().find(|(b, _)| *b == deg).map(|(_, l)| l.moment[2].abs()).expect("in sweep");
    let peak = s.iter().map(|(_, l)| l.moment[2].abs()).fold(0.0, f64::max);
    let near = |centre: f64| (-5..=5).map(|d| mz(centre + d as f64)).fold(f64::INFINITY, f64::min);
    println!("|M_z| peak {peak:.0}, min near 0°: {:.0}, min near −180°: {:.0}", near(0.0), near(-175.0));
    assert!(near(0.0) < 0.05 * peak, "M_z near 0°");
    assert!(near(-175.0) < 0.05 * peak, "M_z near −180°");
}

#[test]
fn drag_at_90_degrees_is_the_flat_plate_order_of_magnitude() {
    // β₀ = 90°: the chord faces the wind. A flat plate normal to the flow has C_d = 2 sin² 90° = 2 (eq. 4.61),
    // ½ρU²·C_d·area; real profiles have 1.3–2 there, the cylinder-like root 0.35–0.6 — so the drag must be
    // within a factor 2 below and at most the flat-plate value (+10 % for the twist spreading the angles).
    let aero = aero_with_pitch(90.0);
    let field = WindField::steady(12.0, 0.0);
    let l = aero.blade_loads(&field, 0.0, &blade_at_rest());
    let plate = 0.5 * 1.225 * 12.0f64.powi(2) * 2.0 * aero.blade_area();
    println!("drag {:.0} N, flat plate {plate:.0} N (area {:.1} m²)", l.force[0], aero.blade_area());
    assert!(l.force[0] > 0.5 * plate && l.force[0] < 1.1 * plate, "{} vs {plate}", l.force[0]);
    // Area Σ c·Δs (midpoint rule over the sections) against the trapezoid rule over the 50 table stations
    // scaled to 117.18 m: the two quadratures agree within 1 % (the chord varies smoothly except at the tip).
    let table = hmc_wind::aero::parse_blade(hmc_wind::aero::BLADE_CSV).expect("table");
    let trapezoid: f64 = table
        .windows(2)
        .map(|w| 0.5 * (w[0].chord + w[1].chord) * (w[1].span_fraction - w[0].span_fraction))
        .sum::<f64>()
        * 117.18;
    assert!((aero.blade_area() / trapezoid - 1.0).abs() < 0.01, "{} vs {trapezoid}", aero.blade_area());
    // Centre of pressure of the drag, −M_z/F_x, lies on the blade and on the tip side (most area outboard).
    let cop = -l.moment[2] / l.force[0];
    assert!(cop > 0.0 && cop < 88.56, "{cop}");
}

#[test]
fn a_blade_moving_into_the_wind_sees_more_drag_than_one_moving_away() {
    // Relative inflow = wind − section velocity (eq. 4.55): at β₀ = 90° (drag dominated) the force scales as
    // (U − v)²; with U = 12 m/s and v = ±1 m/s the ratio is (13/12)² / (11/12)² = 1.397 (2 % for the polars
    // varying over the small change of inflow angle — here none: the flow stays along x).
    let field = WindField::steady(12.0, 0.0);
    for beta in [90.0, 7.0] {
        let aero = aero_with_pitch(beta);
        let into = aero.blade_loads(&field, 0.0, &BodyState { velocity: [-1.0, 0.0, 0.0], ..blade_at_rest() });
        let away = aero.blade_loads(&field, 0.0, &BodyState { velocity: [1.0, 0.0, 0.0], ..blade_at_rest() });
        println!("β₀ = {beta}°: F_x into {:.0} N, away {:.0} N", into.force[0], away.force[0]);
        assert!(into.force[0] > away.force[0]);
        if beta == 90.0 {
            let ratio = into.force[0] / away.force[0];
            assert!((ratio / (13.0f64 / 11.0).powi(2) - 1.0).abs() < 0.02, "{ratio}");
        }
    }
    // A blade rising into still air sees a downward force (heave damping): z velocity +1 m/s in zero wind.
    let calm = WindField::steady(0.0, 0.0);
    let up = aero_with_pitch(7.0).blade_loads(&calm, 0.0, &BodyState { velocity: [0.0, 0.0, 1.0], ..blade_at_rest() });
    assert!(up.force[2] < 0.0, "{:?}", up.force);
}

#[test]
fn cross_flow_wind_along_the_blade_gives_no_load() {
    // Wind along +y (the blade axis, study S2 at 90°): cross-flow principle ⇒ no load (study section 5.5.2).
    let field = WindField::steady(15.0, std::f64::consts::FRAC_PI_2);
    let l = loads_at(7.0, &field, &blade_at_rest());
    // cos(π/2) ≈ 6e-17 leaves a residual inflow of 1e-15 m/s: loads below 1e-6 N are zero.
    assert!(l.force.iter().chain(&l.moment).all(|v| v.abs() < 1e-6), "{l:?}");
}

#[test]
fn loads_rotate_with_the_blade_and_the_moment_is_about_the_cog() {
    // Yawing the whole set-up (blade and wind) by 30° about z rotates force and moment by 30° (5e-9 relative:
    // round-off of the rotation).
    let yaw = 30f64.to_radians();
    let q = [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()];
    let aero = aero_with_pitch(7.0);
    let a = aero.blade_loads(&WindField::steady(12.0, 0.0), 0.0, &blade_at_rest());
    let b = aero.blade_loads(&WindField::steady(12.0, yaw), 0.0, &BodyState { quaternion: q, ..blade_at_rest() });
    let rot = |v: [f64; 3]| [v[0] * yaw.cos() - v[1] * yaw.sin(), v[0] * yaw.sin() + v[1] * yaw.cos(), v[2]];
    for (x, y) in rot(a.force).iter().zip(&b.force).chain(rot(a.moment).iter().zip(&b.moment)) {
        assert!((x - y).abs() <= 5e-9 * (1.0 + x.abs()), "{x} vs {y}");
    }
    // Moving the blade in uniform flow changes nothing: loads do not depend on where the COG is (1e-9).
    let moved = aero.blade_loads(
        &WindField::steady(12.0, 0.0),
        0.0,
        &BodyState { position: [0.0, 5.0, 120.0], ..blade_at_rest() },
    );
    for (x, y) in a.force.iter().zip(&moved.force).chain(a.moment.iter().zip(&moved.moment)) {
        assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "{x} vs {y}");
    }
    // Lift at β₀ = 7° is upward and mostly outboard: positive F_z and M_x = y·F_z > 0 about the COG.
    assert!(a.force[2] > 0.0 && a.moment[0] > 0.0, "{a:?}");
}

#[test]
fn vanes_load_only_in_a_vane_configuration_and_drag_grows_with_the_vane_angle() {
    let mut s = Scenario::default();
    s.wind.model = WindModel::Steady;
    let field = WindField::from_scenario(&s).expect("field");
    let aero = Aero::from_scenario(&s).expect("aero");
    let mut state = PlantState::default();
    state.bodies.blade = blade_at_rest();
    state.bodies.lower_block =
        BodyState { position: [41.87, 0.0, 159.45], quaternion: [1.0, 0.0, 0.0, 0.0], ..Default::default() };
    state.configuration = "hmc".into();
    assert!(aero.loads(&field, &state).vanes.is_none());
    state.configuration = "wind_vanes".into();
    state.actuators.wind_vanes.angle = 0.0;
    let edge_on = aero.loads(&field, &state).vanes.expect("vanes");
    state.actuators.wind_vanes.angle = std::f64::consts::FRAC_PI_2;
    let full = aero.loads(&field, &state).vanes.expect("vanes");
    // Edge-on plates (α = 0) carry nothing; at 90° both carry the flat-plate drag ½ρU²·2·A each
    // (eq. 4.61, 2 × 7 × 6 m² at 15 m/s = 23 152.5 N): exact up to round-off (1e-9 relative).
    assert!(edge_on.force.iter().all(|f| f.abs() < 1e-9));
    let want = 2.0 * 0.5 * 1.225 * 225.0 * 2.0 * 42.0;
    assert!((full.force[0] / want - 1.0).abs() < 1e-9, "{:?} vs {want}", full.force);
    // Lift of the ±θ pair cancels; drag at r_v = 20 m on the tip side gives −M_z = −20 m · F about the LB COG
    // (plus the pitch moment from 9.45 m below: M_y = −9.45 · F).
    assert!(full.force[1].abs() < 1e-6 * want);
    assert!((full.moment[2] / (-20.0 * want) - 1.0).abs() < 1e-9, "{:?}", full.moment);
    assert!((full.moment[1] / (-9.45 * want) - 1.0).abs() < 1e-9, "{:?}", full.moment);
}

#[test]
fn vanes_follow_eq_4_59_to_4_63_and_oppose_the_blades_yaw_moment() {
    // Independent evaluation of eq. 4.59–4.63 for the pair in uniform wind U along +x, blade (and yoke) at rest:
    // inflow angle atan2(v, u) = 0, so vane k sees α = ±θ_v (eq. 4.59; the sign of θ_v in α is the vane's
    // turning direction, and the pair turns oppositely). Per vane q = ½ρU²·W·H (25 sections summed):
    // D = q·2 sin²θ (4.61) along +x, L = ±q·2 sin θ cos θ (4.60) along ±y, cancelling, M_pitch = ∓q·W·sin θ/4
    // (4.62), cancelling. Eq. 4.63 about the blade COG with the axis at p_v = (0, r_v, 0): M_z = −r_v·F_x.
    let s = Scenario::default();
    let w = &s.wind;
    let (u, rv) = (15.0, w.vane_center[1]);
    let field = WindField::steady(u, 0.0);
    let aero = Aero::new(w).expect("aero");
    let blade = blade_at_rest();
    let q = 0.5 * w.air_density * u * u * w.vane_width * w.vane_height;
    for deg in [5.0f64, 19.5, 45.0, 80.0] {
        let th = deg.to_radians();
        // Moments about the blade COG: pass the COG as the reference point.
        let v = aero.vane_loads(&field, 0.0, &blade, blade.position, th).expect("vanes");
        let fx = w.vane_count as f64 * q * 2.0 * th.sin().powi(2);
        assert!((v.force[0] / fx - 1.0).abs() < 1e-9, "{deg}°: F_x {} vs {fx}", v.force[0]);
        assert!(v.force[1].abs() < 1e-9 * fx && v.force[2].abs() < 1e-9 * fx, "{deg}°: {:?}", v.force);
        assert!((v.moment[2] / (-rv * fx) - 1.0).abs() < 1e-9, "{deg}°: M_z {} vs {}", v.moment[2], -rv * fx);
    }
    // Section 2.4.3: the vanes are there "to counteract" the blade's wind moment about z. At the reference
    // case (15 m/s, β₀ = 7°) that moment is positive (+52 kN m: the root's drag dominates), so the default
    // vanes at +y^b, whose drag gives −M_z, oppose it, and balance it at θ_v ≈ 20° (well inside 0…90°).
    let mz_blade = aero.blade_loads(&field, 0.0, &blade).moment[2];
    let mz_vanes = aero.vane_loads(&field, 0.0, &blade, blade.position, 20f64.to_radians()).expect("vanes").moment[2];
    println!("blade M_z = {:.1} kN m, vanes at 20°: {:.1} kN m", mz_blade / 1e3, mz_vanes / 1e3);
    assert!(mz_blade > 0.0 && mz_vanes < 0.0, "the vanes add to the wind moment: {mz_blade} {mz_vanes}");
    let balance = (mz_blade / (rv * w.vane_count as f64 * q * 2.0)).sqrt().asin().to_degrees();
    assert!((10.0..30.0).contains(&balance), "balance at {balance}°");
}

#[test]
fn the_vane_pair_in_oblique_inflow_follows_eq_4_59_to_4_61_and_damps_a_lateral_motion() {
    // Eq. 4.59–4.61 for the pair at ±θ_v in an inflow at angle γ = atan2(v, u) (blade frame), V² = u² + v²,
    // q = ½ρV²·W·H per vane: α = γ ∓ θ_v, drag 2 sin²α along the inflow (cos γ, sin γ), lift 2 sin α cos α
    // along z^b × inflow (−sin γ, cos γ). Summed over the two vanes, with sin²(γ−θ) + sin²(γ+θ) = 1 − cos 2γ cos 2θ
    // and sin 2(γ−θ) + sin 2(γ+θ) = 2 sin 2γ cos 2θ:
    //   F_x = 4q·sin²θ_v·cos γ,  F_y = 4q·cos²θ_v·sin γ.
    // So a lateral gust v (or the yoke moving at ẏ, v = −ẏ) loads the pair along y with F_y = 2ρ·U·W·H·cos²θ_v·v
    // to first order: the force that drives the wind-vane case's axial sway and, with the opposite sign for the
    // motion, the aerodynamic damping of that sway (docs/STUDY.md, "Single methods").
    let s = Scenario::default();
    let w = &s.wind;
    assert_eq!(w.vane_count, 2, "the derivation is for the study's pair");
    let aero = Aero::new(w).expect("aero");
    let area = w.vane_width * w.vane_height;
    for (speed, gamma_deg) in [(15.0f64, 5.0f64), (15.0, -8.0), (12.0, 14.0)] {
        let gamma = gamma_deg.to_radians();
        let field = WindField::steady(speed, gamma);
        let blade = blade_at_rest();
        let q = 0.5 * w.air_density * speed * speed * area;
        for deg in [10.0f64, 29.4, 60.0] {
            let th = deg.to_radians();
            let v = aero.vane_loads(&field, 0.0, &blade, blade.position, th).expect("vanes");
            let want = [4.0 * q * th.sin().powi(2) * gamma.cos(), 4.0 * q * th.cos().powi(2) * gamma.sin()];
            for i in 0..2 {
                assert!(
                    (v.force[i] - want[i]).abs() < 1e-9 * q,
                    "U {speed}, γ {gamma_deg}°, θ {deg}°: F[{i}] = {} against {}",
                    v.force[i],
                    want[i]
                );
            }
        }
    }
    // The same law seen from the structure: the yoke moving along +y at ẏ in a steady wind U along +x sees
    // v = −ẏ, so F_y = −c·ẏ with c = 2ρ·U·W·H·cos²θ_v to first order in ẏ/U: positive damping.
    let (u, ydot, th) = (15.0f64, 0.05f64, 29.4f64.to_radians());
    let field = WindField::steady(u, 0.0);
    let moving = BodyState { velocity: [0.0, ydot, 0.0], ..blade_at_rest() };
    let f_y = aero.vane_loads(&field, 0.0, &moving, moving.position, th).expect("vanes").force[1];
    let c = 2.0 * w.air_density * u * area * th.cos().powi(2);
    println!("c = {c:.0} N s/m at θ_v = 29.4°, F_y = {f_y:.2} N at ẏ = {ydot} m/s");
    assert!((f_y / (-c * ydot) - 1.0).abs() < 1e-3, "F_y {f_y} against −c·ẏ = {}", -c * ydot);
}

#[test]
fn loads_copy_the_step_and_report_the_hub_wind() {
    let mut s = Scenario::default();
    s.wind.model = WindModel::Steady;
    let field = WindField::from_scenario(&s).expect("field");
    let aero = Aero::from_scenario(&s).expect("aero");
    let mut state = PlantState { step: 17, seq: 17, sim_time: 0.17, ..Default::default() };
    state.bodies.blade = blade_at_rest();
    let l = aero.loads(&field, &state);
    assert_eq!((l.step, l.seq, l.sim_time, l.schema_version), (17, 17, 0.17, hmc_messages::SCHEMA_VERSION));
    assert_eq!(l.hub_wind, [15.0, 0.0, 0.0]);
    assert!(aero.sections() >= 30);
}

#[test]
fn a_blade_that_differs_from_the_plant_blade_is_refused() {
    // The aero strips and the plant's blade must be the same blade: a root moved in one place only is an error
    // naming the key.
    let mut s = Scenario::default();
    s.wind.blade_root_y = -30.0;
    let e = Aero::from_scenario(&s).unwrap_err().to_string();
    assert!(e.contains("wind.blade_root_y") && e.contains("plant.geometry"), "{e}");
    let mut s = Scenario::default();
    s.plant.geometry.blade_tip[1] = 90.0;
    let e = Aero::from_scenario(&s).unwrap_err().to_string();
    assert!(e.contains("wind.blade_length"), "{e}");
}
