//! Issue #13: the 1-DOF design models against the study's chapter 3 and appendix C.
//!
//! 1. Transfer functions evaluated independently: the equations of motion (eq. 3.32–3.37 for the XY table,
//!    eq. 3.80–3.89 for COG shifting) eliminated by hand in the frequency domain, with table C.1's numbers
//!    typed in again, against the toolkit's state-space G(jω).
//! 2. The study's pole tables reproduced by the `*_t3x` variants.
//! 3. Each of tables 3.5, 3.8, 3.11, 3.14, 3.17: the toolkit's margins for the study's gains under each
//!    reading, pinned to the figures docs/controller-design.md quotes, and compared with the study's within
//!    ±2 dB / ±5° / ±5 % crossover.

use hmc_control::design::audit::{self, Evaluation};
use hmc_control::design::models::{LinearParams, ModelKind};
use nalgebra::Complex;

type C64 = Complex<f64>;
const TAU_VALVE: f64 = 1.0 / (2.0 * std::f64::consts::PI * 5.0); // eq. 3.17, 5 Hz
const FREQS_HZ: [f64; 7] = [0.003, 0.05, 0.2, 0.9, 1.8, 3.67, 12.0];

fn s_of(f_hz: f64) -> C64 {
    C64::new(0.0, 2.0 * std::f64::consts::PI * f_hz)
}

/// XY table, d_ref → x_b, from eq. 3.32–3.37 with d₂ = −d₁ = d (eq. C.3) eliminated by hand:
/// blade P_b x_b = z_h x_lb + k_h d, counterweight P_cw x_cw = z_h x_lb − k_h d, crane P_c x_c = (z_l + z_t) x_lb,
/// lower block P_lb x_lb = z_h (x_b + x_cw) + (φ z_t + z_l) x_c (the two cylinder strokes cancel on it).
fn xy_hand(s: C64) -> C64 {
    let (mc, mb, mlb, mcw) = (286e3, 114e3, 234e3, 125e3); // table C.1, XY column
    let (kc, kl, kt, kh) = (19.5e6, 1.37e5, 4.74e5, 1.51e7);
    let (cc, cl, ct, ch) = (2.67e5, 1.02e4, 1.89e4, 3.93e5);
    let phi = (168.34 - 32.5 - 33.89) / (168.34 - 32.5); // eq. 3.29–3.31
    let z = |k: f64, c: f64| C64::new(k, 0.0) + s * c;
    let (zh, zt, zl, zc) = (z(kh, ch), z(kt, ct), z(kl, cl), z(kc, cc));
    let s2 = s * s;
    let pb = s2 * mb + zh;
    let pcw = s2 * mcw + zh;
    let pc = s2 * mc + zc + zl + zt * phi;
    let plb = s2 * mlb + zh * 2.0 + zt + zl;
    let lhs = plb - zh * zh / pb - zh * zh / pcw - (zt * phi + zl) * (zl + zt) / pc;
    let x_lb = zh * kh * (C64::new(1.0, 0.0) / pb - C64::new(1.0, 0.0) / pcw) / lhs;
    let x_b = (zh * x_lb + kh) / pb;
    x_b / (s * TAU_VALVE + 1.0)
}

/// COG shifting (coupling eq. 3.81 only, the toolkit's reading), d_ref → x_b, eliminated by hand:
/// blade P_h x_h = z_h x_lb + k_h d, lower block P_lb x_lb = z_h x_h − k_h d + z_p x_bm, boom P_m x_bm = z_p x_lb;
/// m_cog = W (x_h − x_lb) + L_cog M_b s² x_h with W = −M_b g (eq. 3.80–3.81); rotation
/// (I s² + z_l + k_g) x_b = z_l x_c − m_cog, crane (I_c s² + z_c + z_l) x_c = z_l x_b.
fn cog_hand(s: C64) -> C64 {
    let (ic, irot, mbm, mb, mlb) = (1.06e9, 4.94e7, 286e3, 114e3, 191e3); // table C.1, COG column
    let (kc, kl, kg, kh, kbm, kp) = (1.01e10, 4.02e8, 1.06e7, 1.51e7, 2.72e6, 8.81e4);
    let (cc, cl, ch, cbm, cp) = (1.31e8, 1.41e7, 3.93e5, 3.53e4, 6.55e3);
    let (l, w) = (9.45, -114e3 * 9.81);
    let z = |k: f64, c: f64| C64::new(k, 0.0) + s * c;
    let (zh, zp, zbm, zl, zc) = (z(kh, ch), z(kp, cp), z(kbm, cbm), z(kl, cl), z(kc, cc));
    let s2 = s * s;
    let ph = s2 * mb + zh;
    let pm = s2 * mbm + zbm + zp;
    let plb = s2 * mlb + zh + zp;
    let x_lb = (zh * kh / ph - kh) / (plb - zh * zh / ph - zp * zp / pm);
    let x_h = (zh * x_lb + kh) / ph;
    let m_cog = (x_h - x_lb) * w + s2 * x_h * (l * mb);
    let pcr = s2 * ic + zc + zl;
    let x_b = -m_cog / (s2 * irot + zl + kg - zl * zl / pcr);
    x_b / (s * TAU_VALVE + 1.0)
}

fn assert_same_response(model: ModelKind, hand: fn(C64) -> C64) {
    let ss = model.build(&LinearParams::default());
    for f in FREQS_HZ {
        let toolkit = ss.response(0, 0, 2.0 * std::f64::consts::PI * f).unwrap();
        let exact = hand(s_of(f));
        // Two different computations (LU of jωI − A against scalar elimination): rounding, 1e-9 relative.
        assert!(
            (toolkit - exact).norm() <= 1e-9 * exact.norm(),
            "{} at {f} Hz: toolkit {toolkit}, hand-derived {exact}",
            model.name()
        );
    }
}

#[test]
fn xy_table_transfer_function_equals_the_hand_eliminated_equations_of_motion() {
    assert_same_response(ModelKind::XyTable, xy_hand);
    // The comparison can fail: a 10 % different cylinder stiffness moves G by far more than the tolerance
    // near the 1.8 Hz cylinder mode.
    let mut p = LinearParams::default();
    p.xy_stiffness[3] *= 1.1;
    let g = ModelKind::XyTable.build(&p).response(0, 0, 2.0 * std::f64::consts::PI * 1.8).unwrap();
    assert!((g - xy_hand(s_of(1.8))).norm() > 1e-3 * g.norm());
}

#[test]
fn cog_shifting_transfer_function_equals_the_hand_eliminated_equations_of_motion() {
    assert_same_response(ModelKind::CogShifting, cog_hand);
    // DC gain, by hand: F_h = 0 ⇒ x_h − x_lb = d, so x_b = M_b g d / (k_g + k_l k_c/(k_l + k_c)).
    let ss = ModelKind::CogShifting.build(&LinearParams::default());
    let g0 = ss.response(0, 0, 1e-7).unwrap();
    let (kl, kc, kg) = (4.02e8, 1.01e10, 1.06e7);
    let dc = 114e3 * 9.81 / (kg + kl * kc / (kl + kc));
    assert!((g0.re - dc).abs() < 1e-6 * dc && g0.im.abs() < 1e-6 * dc, "G(0) = {g0}, expected {dc}");
}

/// Nearest toolkit pole (upper half plane) to a study pole.
fn nearest(model: ModelKind, re: f64, im: f64) -> C64 {
    let ss = model.build(&LinearParams::default());
    let target = C64::new(re, im);
    ss.poles()
        .into_iter()
        .map(|p| p.value)
        .min_by(|a, b| (a - target).norm().partial_cmp(&(b - target).norm()).unwrap())
        .unwrap()
}

#[test]
fn xy_table_t34_reproduces_the_poles_and_modes_of_tables_3_3_and_3_4() {
    // Pendulum and crane modes to the printed digits (±0.005 on two-decimal numbers); the cylinder modes
    // within 1 % (the study's 15.60 is itself 2 % off its own T_n = 0.39 s).
    for (re, im, tol) in [(-0.05, 1.47, 0.006), (-0.42, 7.46, 0.006)] {
        let p = nearest(ModelKind::XyTableT34, re, im);
        assert!((p.re - re).abs() < tol && (p.im - im).abs() < tol, "{p} vs {re}{im:+}i");
    }
    for (re, im) in [(-1.64, 11.10), (-3.38, 15.60), (-31.4, 0.0)] {
        let p = nearest(ModelKind::XyTableT34, re, im);
        assert!((p - C64::new(re, im)).norm() < 0.01 * C64::new(re, im).norm(), "{p} vs {re}{im:+}i");
    }
    // C.1 as printed misses the pendulum (1.12 rad/s) and crane (8.35 rad/s) modes by 24 % and 12 %.
    assert!((nearest(ModelKind::XyTable, -0.05, 1.47).im - 1.47).abs() > 0.3);
    // Mode amplitudes of table 3.3 (x_b, x_cw, x_lb, x_c), modes 1–4, within 0.015 (two printed decimals).
    let study = [[1.0, 1.0, 0.98, 0.05], [0.04, 0.05, 0.02, 1.0], [1.0, 1.0, 0.05, 0.0], [1.0, 0.83, 0.95, 0.02]];
    let ss = ModelKind::XyTableT34.build(&LinearParams::default());
    let modes = ss.eigenmodes(&["x_b", "x_cw", "x_lb", "x_c"]).unwrap();
    let osc: Vec<_> = modes.iter().filter(|m| m.pole.value.im > 0.0).collect();
    assert_eq!(osc.len(), 4);
    for (m, s) in osc.iter().zip(study) {
        for ((name, a), b) in m.amplitudes.iter().zip(s) {
            assert!((a - b).abs() < 0.015, "mode {} {name}: {a:.3} vs table 3.3 {b}", m.pole.value);
        }
    }
}

#[test]
fn wind_vanes_t310_reproduces_the_vane_gearbox_pole_of_table_3_10() {
    let p = nearest(ModelKind::WindVanesT310, -1.14, 22.80);
    assert!((p.re + 1.14).abs() < 0.006 && (p.im - 22.80).abs() < 0.05, "{p}");
    // C.6 as printed (J_gb + M_v on k_gb): 27.8 rad/s, 22 % off.
    assert!((nearest(ModelKind::WindVanes, -1.14, 22.80).im - 22.8).abs() > 4.0);
}

#[test]
fn gyroscopes_t313_reproduces_the_roll_poles_of_table_3_13() {
    for (re, im) in [(-0.19, 2.46), (-0.13, 3.21)] {
        let p = nearest(ModelKind::GyroscopesT313, re, im);
        assert!((p.re - re).abs() < 0.006 && (p.im - im).abs() < 0.006, "{p} vs {re}{im:+}i");
        // With C.1's c_l the damping is about half.
        let q = nearest(ModelKind::GyroscopesEq377, re, im);
        assert!(q.re > 0.75 * re, "{q}");
    }
    let g = nearest(ModelKind::GyroscopesT313, -1.35, 27.0);
    assert!((g.re + 1.35).abs() < 0.03 && (g.norm() - 27.0).abs() < 0.015 * 27.0, "{g}");
}

fn table(base: ModelKind) -> Vec<Evaluation> {
    audit::readings(base).iter().map(|r| audit::evaluate(r).unwrap()).collect()
}

fn get<'a>(e: &'a [Evaluation], id: &str) -> &'a Evaluation {
    e.iter().find(|x| x.reading.id == id).unwrap_or_else(|| panic!("no reading {id}"))
}

/// Pins a reading's figures to what docs/controller-design.md quotes: GM ±0.15 dB (None = ∞), PM ±0.15°,
/// crossover ±0.5 % (rounding of the one-decimal figures in the doc; the grid is 500/decade).
fn pin(e: &Evaluation, gm: Option<f64>, pm: Option<f64>, fc: Option<f64>) {
    let a = &e.analysis;
    match (a.gain_margin_db, gm) {
        (None, None) => {}
        (Some(x), Some(y)) => assert!((x - y).abs() < 0.15, "{}: GM {x} vs doc {y}", e.reading.id),
        (x, y) => panic!("{}: GM {x:?} vs doc {y:?}", e.reading.id),
    }
    match (a.phase_margin_deg, pm) {
        (None, None) => {}
        (Some(x), Some(y)) => assert!((x - y).abs() < 0.15, "{}: PM {x} vs doc {y}", e.reading.id),
        (x, y) => panic!("{}: PM {x:?} vs doc {y:?}", e.reading.id),
    }
    match (a.gain_crossover_hz, fc) {
        (None, None) => {}
        (Some(x), Some(y)) => assert!((x - y).abs() < 0.005 * y, "{}: fc {x} vs doc {y}", e.reading.id),
        (x, y) => panic!("{}: fc {x:?} vs doc {y:?}", e.reading.id),
    }
}

#[test]
fn table_3_5_xy_matches_only_with_the_cylinder_damper_on_the_piston_rate() {
    let e = table(ModelKind::XyTable);
    // Only reading h matches all three figures (GM ∞, PM 59.6° vs 60°, crossover 3.84 vs 3.67 Hz, +4.6 %).
    for x in &e {
        assert_eq!(x.matches(), x.reading.id == "3.5 h", "{}: update the doc", x.reading.id);
    }
    // The study's own controller (ideal derivative, eq. 3.90) on C.1/C.3: GM ∞ as in the study, PM 50.2° vs
    // 60°, crossover 3.45 vs 3.67 Hz.
    pin(get(&e, "3.5 a"), None, Some(50.2), Some(3.452));
    assert!(get(&e, "3.5 a").gm_ok && !get(&e, "3.5 a").pm_ok);
    pin(get(&e, "3.5 b"), Some(11.2), Some(31.5), Some(3.535));
    // Pendulum and crane as in table 3.4: the phase margin does not move (they sit a decade below crossover).
    pin(get(&e, "3.5 c"), None, Some(50.2), Some(3.452));
    let (a, c) = (get(&e, "3.5 a"), get(&e, "3.5 c"));
    assert!((a.analysis.phase_margin_deg.unwrap() - c.analysis.phase_margin_deg.unwrap()).abs() < 0.1);
    // The valve lag is the element that matters (−36° at 3.67 Hz): without it 84.5° (ideal D) / 64.2° (N = 10).
    pin(get(&e, "3.5 d"), None, Some(84.5), Some(3.914));
    pin(get(&e, "3.5 e"), None, Some(64.2), Some(4.000));
    assert!(get(&e, "3.5 e").pm_ok && !get(&e, "3.5 e").crossover_ok);
    // Driving the blade cylinder alone destabilises the pendulum: not the study's loop.
    assert!(!get(&e, "3.5 f").analysis.stable);
    // The damper of the oil column acting on the piston rate as well (c_h ḋ; eq. 3.37/4.45 carry d in the
    // spring only): +31° of lead from the input at 3.67 Hz (atan(c_h ω/k_h)), the poles unchanged.
    pin(get(&e, "3.5 g"), None, Some(79.2), Some(3.751));
    pin(get(&e, "3.5 h"), None, Some(59.6), Some(3.839));
    pin(get(&e, "3.5 i"), None, Some(65.8), Some(3.843));
    let (a, g) = (
        ModelKind::XyTable.build(&get(&e, "3.5 a").reading.params),
        (get(&e, "3.5 g").reading.modify.unwrap())(&get(&e, "3.5 g").reading.params),
    );
    let (mut pa, mut pg): (Vec<f64>, Vec<f64>) =
        (a.poles().iter().map(|p| p.value.im).collect(), g.poles().iter().map(|p| p.value.im).collect());
    pa.sort_by(f64::total_cmp);
    pg.sort_by(f64::total_cmp);
    assert!(pa.iter().zip(&pg).all(|(x, y)| (x - y).abs() < 1e-9), "{pa:?} vs {pg:?}");
    for id in ["3.5 a", "3.5 b", "3.5 c", "3.5 d", "3.5 e", "3.5 g", "3.5 h", "3.5 i"] {
        assert!(get(&e, id).analysis.stable, "{id}");
    }
}

#[test]
fn table_3_8_power_swivel_margins_match_the_study() {
    let e = table(ModelKind::PowerSwivel);
    for id in ["3.8 a", "3.8 b"] {
        let x = get(&e, id);
        assert!(x.matches() && x.analysis.stable, "{id}: {:?}", x.analysis.gain_margin_db);
    }
    pin(get(&e, "3.8 a"), Some(7.4), Some(60.8), Some(0.00430));
    pin(get(&e, "3.8 b"), Some(6.7), Some(60.8), Some(0.00430));
    // The parallel-form reading of §3.5 (K_i = 1/T_i) misses the study's PM by 17°: the study used eq. 3.90.
    assert!(!get(&e, "3.8 c").pm_ok);
    pin(get(&e, "3.8 c"), Some(8.2), Some(43.5), Some(0.0068));
}

#[test]
fn table_3_11_wind_vanes_match_with_the_table_3_10_drive_at_9_m_s() {
    let e = table(ModelKind::WindVanes);
    let f = get(&e, "3.11 f");
    assert!(f.matches() && f.analysis.stable);
    // Study: 55.5 dB, 62°, 0.102 Hz.
    pin(f, Some(55.5), Some(61.6), Some(0.1022));
    for id in ["3.11 a", "3.11 b", "3.11 c", "3.11 d", "3.11 e"] {
        assert!(!get(&e, id).matches(), "{id}");
    }
    pin(get(&e, "3.11 a"), Some(50.8), Some(49.9), Some(0.1185));
    pin(get(&e, "3.11 d"), Some(46.6), Some(49.8), Some(0.1185));
    // C.6's own drive at 9 m/s: PM and crossover fit, GM 4 dB high.
    let x = get(&e, "3.11 e");
    assert!(x.pm_ok && x.crossover_ok && !x.gm_ok);
    // With N = 10 the derivative filter (1 rad/s) sits at crossover: unstable.
    assert!(!get(&e, "3.11 b").analysis.stable);
    // The MATLAB convention skips the crossover where ∠L ≈ +22° (PM −158°, far from −1): it is in the list.
    let a = &get(&e, "3.11 a").analysis;
    assert!(a.phase_margins.iter().any(|c| c.margin < -150.0) && a.phase_margin_deg.unwrap() > 0.0);
}

#[test]
fn table_3_14_gyroscopes_match_with_table_3_13_damping_and_simulinks_derivative_filter() {
    let e = table(ModelKind::Gyroscopes);
    // C.8 as printed has no gain crossover at all (a zero at s = 0): not the study's model.
    let a = get(&e, "3.14 a");
    assert!(a.analysis.gain_crossover_hz.is_none());
    pin(get(&e, "3.14 b"), Some(17.6), Some(55.7), Some(0.4670));
    pin(get(&e, "3.14 c"), Some(18.4), Some(42.5), Some(0.4728));
    // Table 3.13's damping: PM and crossover as the study's, GM 4 dB short with the ideal derivative …
    let d = get(&e, "3.14 d");
    assert!(d.pm_ok && d.crossover_ok && !d.gm_ok);
    pin(d, Some(18.2), Some(61.8), Some(0.4647));
    // … and all three within tolerance with Simulink's default derivative filter.
    let x = get(&e, "3.14 e");
    assert!(x.matches());
    pin(x, Some(20.9), Some(59.8), Some(0.4658));
    // Marginal, not unstable: the precession angle is a neutral state x_b does not see.
    for id in ["3.14 b", "3.14 c", "3.14 d", "3.14 e"] {
        let an = &get(&e, id).analysis;
        assert!(an.marginal && !an.stable, "{id}");
    }
}

#[test]
fn table_3_17_cog_shifting_pi_is_unstable_under_every_reading() {
    let e = table(ModelKind::CogShifting);
    for x in &e {
        assert!(!x.analysis.stable && !x.analysis.marginal, "{}: now stable, update the doc", x.reading.id);
        assert!(!x.matches(), "{}", x.reading.id);
    }
    pin(get(&e, "3.17 a"), Some(-3.9), Some(-7.8), Some(0.0860));
    pin(get(&e, "3.17 b"), Some(-5.3), Some(56.8), Some(0.3977));
    pin(get(&e, "3.17 c"), Some(-25.3), Some(-77.2), Some(0.5077));
    pin(get(&e, "3.17 e"), Some(-20.2), Some(81.2), Some(0.1530));
    // The damper on the piston rate, which reproduces table 3.5, does not rescue this loop.
    pin(get(&e, "3.17 h"), Some(-1.9), Some(-6.9), Some(0.0860));
}

#[test]
fn the_audit_report_lists_every_reading_with_its_command() {
    let all = audit::evaluate_all().unwrap();
    let text = audit::report(&all);
    for x in &all {
        assert!(text.contains(&x.reading.id) && text.contains(&x.reading.command));
    }
    for t in ["3.5", "3.8", "3.11", "3.14", "3.17"] {
        assert!(text.contains(&format!("table {t} ")), "{t}");
    }
}
