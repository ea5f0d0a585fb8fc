//! The twist sign of the strip theory (issue #13, item 3; docs/wind.md "Twist sign (issue #13, item 3)"):
//! what each `wind.twist_convention` means geometrically, and the study's load figures reproduced with the
//! default (`hawc2`) reading, against the `aerodyn` reading where the figure tells them apart.
//!
//! All loads here: blade fixed at rest (identity orientation, B = G axes), uniform steady wind along +x,
//! moments about the blade+yoke COG, as in the study's figure 5.17 ("a single blade is placed in the wind
//! model ... fixed in position and subjected to a uniform airflow").

use hmc_messages::scenario::wind::TwistConvention;
use hmc_messages::scenario::WindParams;
use hmc_messages::BodyState;
use hmc_wind::{Aero, BodyLoads, WindField};

const COG: [f64; 3] = [41.87, 0.0, 150.0];
/// The reference case's mean wind speed (study table 5.2) [m/s].
const U_REF: f64 = 15.0;
/// The wind speed of the study's pitch sweep, figure 5.17 [m/s].
const U_SWEEP: f64 = 12.0;
/// Gravity (study eq. 4.66–4.68) [m/s²].
const G: f64 = 9.81;

fn blade_at_rest() -> BodyState {
    BodyState { position: COG, quaternion: [1.0, 0.0, 0.0, 0.0], ..Default::default() }
}

fn aero(convention: TwistConvention, beta0_deg: f64) -> Aero {
    let w = WindParams { static_pitch: beta0_deg.to_radians(), twist_convention: convention, ..Default::default() };
    Aero::new(&w).expect("aero model")
}

fn loads(convention: TwistConvention, beta0_deg: f64, speed: f64) -> BodyLoads {
    aero(convention, beta0_deg).blade_loads(&WindField::steady(speed, 0.0), 0.0, &blade_at_rest())
}

/// β₀ [deg] in [lo, hi] where load component `f` changes sign (bisection to 0.001°; the bracket must hold
/// exactly one sign change).
fn zero_of(convention: TwistConvention, lo: f64, hi: f64, f: impl Fn(&BodyLoads) -> f64) -> f64 {
    let g = |b: f64| f(&loads(convention, b, U_SWEEP));
    let (mut a, mut b) = (lo, hi);
    assert!(g(a) * g(b) < 0.0, "{convention:?}: no sign change in [{lo}, {hi}]");
    while b - a > 1e-3 {
        let m = 0.5 * (a + b);
        if g(a) * g(m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b)
}

fn print_loads(tag: &str, l: &BodyLoads) {
    println!(
        "{tag}: F = [{:8.2} {:6.2} {:8.2}] kN, M = [{:8.4} {:8.4} {:8.4}] MN m",
        l.force[0] / 1e3,
        l.force[1] / 1e3,
        l.force[2] / 1e3,
        l.moment[0] / 1e6,
        l.moment[1] / 1e6,
        l.moment[2] / 1e6
    );
}

#[test]
fn hawc2_twist_turns_the_root_nose_down_towards_feather_like_the_real_blade() {
    // At β₀ = 0 the section pitch is θ_z itself. HAWC2's c2_def (IEA_15MW_RWT_WTG_bodies_noFPM.htc) gives
    // −15.59° at the root and +1.24° at the tip, rising through +2.17° at 85 % span; the AeroDyn file gives
    // the same numbers with the opposite sign. The first and last of the 50 strips sit at 1 % and 99 % span,
    // where the table (linear in span) gives −15.59° and +1.37°: 0.2° tolerance at the root, and the signs
    // and the overall turn elsewhere.
    let h: Vec<f64> = aero(TwistConvention::Hawc2, 0.0).section_pitches().map(f64::to_degrees).collect();
    let a: Vec<f64> = aero(TwistConvention::Aerodyn, 0.0).section_pitches().map(f64::to_degrees).collect();
    println!(
        "hawc2: root {:.2}°, tip {:.2}°; aerodyn: root {:.2}°, tip {:.2}°",
        h[0],
        h[h.len() - 1],
        a[0],
        a[a.len() - 1]
    );
    assert!((h[0] + 15.59).abs() < 0.2, "hawc2 root pitch {}", h[0]);
    assert!((a[0] - 15.59).abs() < 0.2, "aerodyn root pitch {}", a[0]);
    // Root nose-down (towards feather), outer blade slightly nose-up: the root is turned ~16° towards
    // feather from the tip, as the turbine needs for its steeper root inflow.
    assert!(h[h.len() - 1] > 0.5 && h[h.len() - 1] - h[0] > 15.0, "{:?}", h);
    // The two readings are mirror images in twist: φ_hawc2(0) = −φ_aerodyn(0) strip by strip.
    assert!(h.iter().zip(&a).all(|(x, y)| (x + y).abs() < 1e-12));
    // β₀ adds to every strip (eq. 4.55): at β₀ = 7° each pitch is 7° more, in both readings.
    let h7: Vec<f64> = aero(TwistConvention::Hawc2, 7.0).section_pitches().map(f64::to_degrees).collect();
    assert!(h7.iter().zip(&h).all(|(x, y)| (x - y - 7.0).abs() < 1e-9));
}

#[test]
fn zero_roll_moment_pitch_is_minus_3_6_degrees_with_the_hawc2_twist() {
    // The pitch where the outboard lift stops rolling the blade: the thin outer profiles (θ_z ≈ +0.5…+2°)
    // reach zero lift at α ≈ −3.5…−4°, so β₀ ≈ −3.6°; the nose-down root carries a little downward lift
    // there, which the outer blade's lever arm outweighs. Zero lift (F_z = 0) needs more pitch, +0.5°,
    // because the root's downward lift must then be balanced too. Tolerance 0.1°: bisection to 0.001°,
    // the rest for the strip count (50, 100, 200 strips agree within 0.005°) and the 0.5° polar grid.
    let mx0 = zero_of(TwistConvention::Hawc2, -10.0, 0.0, |l| l.moment[0]);
    let fz0 = zero_of(TwistConvention::Hawc2, -3.0, 5.0, |l| l.force[2]);
    println!("hawc2: M_x = 0 at β₀ = {mx0:.3}°, F_z = 0 at β₀ = {fz0:.3}°");
    assert!((mx0 + 3.61).abs() < 0.1, "{mx0}");
    assert!((fz0 - 0.54).abs() < 0.1, "{fz0}");
    assert!(fz0 > mx0, "the nose-down root needs more pitch for zero lift than for zero roll moment");
}

#[test]
fn zero_roll_moment_pitch_is_minus_1_9_degrees_with_the_aerodyn_twist() {
    // The mirror-twisted blade: outer profiles at θ_z ≈ −0.5…−2° need β₀ ≈ −1.9° for zero roll moment;
    // its nose-up root lifts, so zero lift needs less pitch (−6.7°) than zero roll moment — the order is the
    // reverse of the hawc2 reading's, which is what pins the sign. Tolerance as above.
    let mx0 = zero_of(TwistConvention::Aerodyn, -10.0, 0.0, |l| l.moment[0]);
    let fz0 = zero_of(TwistConvention::Aerodyn, -10.0, -3.0, |l| l.force[2]);
    println!("aerodyn: M_x = 0 at β₀ = {mx0:.3}°, F_z = 0 at β₀ = {fz0:.3}°");
    assert!((mx0 + 1.90).abs() < 0.1, "{mx0}");
    assert!((fz0 + 6.74).abs() < 0.1, "{fz0}");
    assert!(fz0 < mx0);
}

#[test]
fn reference_case_steady_loads_at_15_m_s_and_7_degrees() {
    // The steady loads the plant sees in the reference case's mean wind (U = 15 m/s, β₀ = 7°), both readings
    // (docs/wind.md, table "steady loads"). 0.5 % tolerance: these pin the numbers quoted in the docs and the
    // issue (lift 47 vs 88 kN, roll moment 2.00 vs 1.72 MN m).
    let h = loads(TwistConvention::Hawc2, 7.0, U_REF);
    let a = loads(TwistConvention::Aerodyn, 7.0, U_REF);
    print_loads("hawc2   15 m/s 7°", &h);
    print_loads("aerodyn 15 m/s 7°", &a);
    let near = |x: f64, want: f64| (x / want - 1.0).abs() < 0.005;
    assert!(near(h.force[0], 4.09e3) && near(h.force[2], 46.59e3), "{h:?}");
    assert!(near(h.moment[0], 2.0015e6) && near(h.moment[2], 51.8e3), "{h:?}");
    assert!(near(a.force[0], 4.96e3) && near(a.force[2], 87.94e3), "{a:?}");
    assert!(near(a.moment[0], 1.7235e6) && near(a.moment[2], 60.7e3), "{a:?}");
    // Loads scale with U² in uniform flow (study S1: "the aerodynamic load increases quadratically").
    let h12 = loads(TwistConvention::Hawc2, 7.0, U_SWEEP);
    for (x, y) in h.force.iter().zip(&h12.force).chain(h.moment.iter().zip(&h12.moment)) {
        assert!((x - y * (U_REF / U_SWEEP).powi(2)).abs() <= 1e-9 * (1.0 + x.abs()), "{x} vs {y}");
    }
}

#[test]
fn figure_5_17_minus_5_and_minus_180_degrees_are_low_load_angles_only_with_the_hawc2_twist() {
    // Section 5.5.7 on figure 5.17 (12 m/s): "A large blade pitch region that results in a low moment around
    // the z-axis is observed around 0 and −180 degrees. The angles of −180 and −5 degrees are particularly
    // interesting, as the load in both x- and z-directions is low for these angles."
    // "Low" is read against the reference case (β₀ = 7°), the case the study compares S7 with: |M_x| and
    // |M_z| at −5° and −180° below a quarter of the reference roll moment |M_x(7°)|, and the roll moment's
    // zero nearer −5° than 0°. The hawc2 reading: 14 % and 3 % at −5°, zero at −3.6°. The aerodyn reading
    // puts 35 % at −5° and its zero at −1.9°, nearer 0° than −5°: it misses the statement.
    for (conv, low_at_minus_5) in [(TwistConvention::Hawc2, true), (TwistConvention::Aerodyn, false)] {
        let reference = loads(conv, 7.0, U_SWEEP).moment[0].abs();
        let m5 = loads(conv, -5.0, U_SWEEP).moment;
        let m180 = loads(conv, -180.0, U_SWEEP).moment;
        let zero = zero_of(conv, -10.0, 0.0, |l| l.moment[0]);
        println!(
            "{conv:?}: |M_x(7°)| = {:.0} kN m; at −5°: |M_x| {:.0} % |M_z| {:.0} % of it; at −180°: {:.0} %, {:.0} %; M_x = 0 at {zero:.2}°",
            reference / 1e3,
            100.0 * m5[0].abs() / reference,
            100.0 * m5[2].abs() / reference,
            100.0 * m180[0].abs() / reference,
            100.0 * m180[2].abs() / reference
        );
        // −180° (trailing edge into the wind) is low in both readings: the flat back of the profiles.
        assert!(m180[0].abs() < 0.25 * reference && m180[2].abs() < 0.25 * reference, "{conv:?} at −180°");
        assert!(m5[2].abs() < 0.25 * reference, "{conv:?}: M_z at −5°");
        let low = m5[0].abs() < 0.25 * reference && (zero + 5.0).abs() < zero.abs();
        assert_eq!(low, low_at_minus_5, "{conv:?}: M_x at −5° = {:.0} N m, zero at {zero:.2}°", m5[0]);
    }
}

#[test]
fn s7_yaw_moment_grows_steeply_from_20_to_25_degrees_in_both_readings() {
    // Section 5.5.7 on figure 5.18: "For the relatively small increase in pitch angle from 20 to 25 degrees,
    // there is a significant increase in blade root error ... loss of tugger pretension due to the large
    // moment around z". The outer profiles stall between 20° and 25° and their drag (outboard of the COG)
    // swings M_z negative. Steady 15 m/s: hawc2 −112 → −273 kN m, aerodyn −72 → −214 kN m, against +52 /
    // +61 kN m at 7°. Both readings: |M_z(25°)| more than twice |M_z(20°)| and more than three times the
    // reference's. (The tugger loss itself needs the plant and the turbulence: the lead's runs.)
    for conv in [TwistConvention::Hawc2, TwistConvention::Aerodyn] {
        let mz = |b: f64| loads(conv, b, U_REF).moment[2];
        let (m7, m20, m25) = (mz(7.0), mz(20.0), mz(25.0));
        println!("{conv:?}: M_z at 7°, 20°, 25° = {:.0}, {:.0}, {:.0} kN m", m7 / 1e3, m20 / 1e3, m25 / 1e3);
        assert!(m20 < 0.0 && m25 < 0.0 && m7 > 0.0, "{conv:?}");
        assert!(m25.abs() > 2.0 * m20.abs() && m25.abs() > 3.0 * m7.abs(), "{conv:?}");
    }
}

#[test]
fn the_steady_roll_moment_fits_the_cog_shift_strokes_the_study_needed() {
    // Where the thesis's actuator strokes bound the steady roll moment M_x (15 m/s, β₀ = 7°):
    // - HMC, COG shifting with the 100 t counterweight (table E.2) needed a 3.43 m stroke (table 5.2): the
    //   counterweight carries the steady moment at s = M_x / (M_cw2 g), so s must lie inside the stroke
    //   (the rest is the turbulence's slow part).
    // - AM5, the 114 t blade moved under the block (table 4.6): stroke 2.3 m; s = M_x / (M_b g − F_z) (the lift
    //   unloads the shifted blade).
    // hawc2: 2.04 m and 1.87 m; aerodyn 1.76 m and 1.67 m. Both fit; the check fails for a reading with
    // M_x above 3.4 MN m or with a steady moment too small to need a metre of stroke (below 1 MN m).
    const M_CW2: f64 = 100e3; // kg, table E.2 (HMC column)
    const STROKE_HMC: f64 = 3.43; // m, table 5.2
    const M_BLADE: f64 = 114e3; // kg, blade + yoke, table E.2
    const STROKE_AM5: f64 = 2.3; // m, table 4.6
    for conv in [TwistConvention::Hawc2, TwistConvention::Aerodyn] {
        let l = loads(conv, 7.0, U_REF);
        let s_hmc = l.moment[0] / (M_CW2 * G);
        let s_am5 = l.moment[0] / (M_BLADE * G - l.force[2]);
        println!("{conv:?}: steady offsets {s_hmc:.2} m (HMC counterweight), {s_am5:.2} m (AM5 blade)");
        assert!(s_hmc > 1.0 && s_hmc < STROKE_HMC, "{conv:?}: {s_hmc}");
        assert!(s_am5 > 1.0 && s_am5 < STROKE_AM5, "{conv:?}: {s_am5}");
    }
}

#[test]
fn the_vanes_can_outweigh_the_blades_steady_yaw_moment_at_the_reference_case() {
    // Section 4.4.3: the 6 × 7 m vanes are "necessary to ensure that a greater moment can always be exerted
    // with the vanes than the wind delivers on the blade". Both vanes at 90° (flat plates, C_d = 2, eq. 4.61)
    // at r_v = 20 m: 2 · ½ρU²·2·42 m² · 20 m = 463 kN m at 15 m/s, about the blade COG. The blade's steady
    // |M_z| at 7°: 52 kN m (hawc2), 61 kN m (aerodyn): the vanes must exceed it with room for the turbulence,
    // here a factor 4.
    let w = WindParams { twist_convention: TwistConvention::Hawc2, ..Default::default() };
    let vane_aero = Aero::new(&w).expect("aero");
    let field = WindField::steady(U_REF, 0.0);
    let vanes = vane_aero.vane_loads(&field, 0.0, &blade_at_rest(), COG, std::f64::consts::FRAC_PI_2).expect("vanes");
    let plate = 2.0 * 0.5 * w.air_density * U_REF * U_REF * 2.0 * w.vane_width * w.vane_height * w.vane_center[1].abs();
    println!("vanes at 90°: M_z = {:.0} kN m (flat plates {:.0} kN m)", vanes.moment[2] / 1e3, plate / 1e3);
    assert!((vanes.moment[2].abs() / plate - 1.0).abs() < 1e-9);
    for conv in [TwistConvention::Hawc2, TwistConvention::Aerodyn] {
        let mz = loads(conv, 7.0, U_REF).moment[2].abs();
        assert!(vanes.moment[2].abs() > 4.0 * mz, "{conv:?}: {mz}");
    }
}

#[test]
fn s2_loads_follow_the_cosine_of_the_wind_direction_squared() {
    // Section 5.5.2: "The effective incoming wind speed at the blade is determined by the cosine of the relative
    // angle between the blade and wind direction" (cross flow): in uniform wind at θ_w from +x, every load is
    // cos²θ_w times the load at 0 (the along-blade part carries none), in both readings. 1e-9 relative:
    // round-off of cos(θ_w).
    for conv in [TwistConvention::Hawc2, TwistConvention::Aerodyn] {
        let a = aero(conv, 7.0);
        let at = |deg: f64| a.blade_loads(&WindField::steady(U_REF, f64::to_radians(deg)), 0.0, &blade_at_rest());
        let l0 = at(0.0);
        for deg in [30.0, 60.0, -60.0] {
            let c2 = f64::to_radians(deg).cos().powi(2);
            let l = at(deg);
            for (x, y) in l.force.iter().zip(&l0.force).chain(l.moment.iter().zip(&l0.moment)) {
                assert!((x - c2 * y).abs() <= 1e-9 * (1.0 + y.abs()), "{conv:?} at {deg}°: {x} vs {}", c2 * y);
            }
        }
    }
}
