//! Print poles, Hautus tests and margins of the study's 1-DOF models with the study's PIDs (N = 10 and the
//! ideal derivative N = ∞ of eq. 3.90), then the audit against the study's tables 3.5–3.17 (issue #13),
//! without plots: `cargo run --release -p hmc-control --example design_report`. The full CLI with CSV/PNG
//! output is `hmc design` (`hmc design --audit` prints the audit alone).

use hmc_control::design::models::{LinearParams, ModelKind};
use hmc_control::design::PidGains;

fn main() {
    let p = LinearParams::default();
    println!(
        "phi_t = {:.4}, valve tau = {:.4} s, K_v = {:.4e} N m/rad, K_gy = {:.4e} N m s/rad",
        p.phi_t(),
        p.valve_tau(),
        p.vane_gain(),
        p.gyro_gain()
    );
    for m in ModelKind::ALL {
        let ss = m.build(&p);
        println!("== {} ==", m.name());
        for pole in ss.poles().iter().filter(|p| p.value.im >= 0.0) {
            println!(
                "  pole {:>9.3} {:>+9.3}i  zeta {:.3}  f {:.3} Hz",
                pole.value.re, pole.value.im, pole.damping, pole.frequency_hz
            );
        }
        if let Ok(modes) = ss.eigenmodes(m.coordinates()) {
            for mode in modes {
                let a: Vec<String> = mode.amplitudes.iter().map(|(n, a)| format!("{n}={a:.2}")).collect();
                println!("  mode T = {:.3} s: {}", mode.period, a.join(" "));
            }
        }
        let h = ss.hautus(&[0]);
        println!("  Hautus: controllable {} stabilisable {}", h.controllable, h.stabilisable);
        for n in [10.0, f64::INFINITY] {
            let pid = PidGains { n, ..m.study_pid() };
            match ss.analyse_loop(0, 0, &pid, 1e-4, 50.0, 500) {
                Ok(a) => println!(
                    "  PID {:?}: stable {} marginal {} GM {:?} dB @ {:?} Hz, PM {:?} deg @ {:?} Hz, BW {:?} Hz",
                    pid,
                    a.stable,
                    a.marginal,
                    a.gain_margin_db,
                    a.phase_crossover_hz,
                    a.phase_margin_deg,
                    a.gain_crossover_hz,
                    a.bandwidth_hz
                ),
                Err(e) => println!("  PID {pid:?}: {e}"),
            }
        }
        let sc = hmc_messages::scenario::Scenario::default().controller;
        let ours = match m {
            ModelKind::XyTable => Some(&sc.xy_table),
            ModelKind::Gyroscopes | ModelKind::GyroscopesEq377 => Some(&sc.gyroscope),
            _ => None,
        };
        if let Some(g) = ours {
            let pid = PidGains { kp: g.kp, ti: g.ti, td: g.td, n: g.derivative_filter };
            if let Ok(a) = ss.analyse_loop(0, 0, &pid, 1e-4, 50.0, 500) {
                println!(
                    "  scenario default {:?}: stable {} marginal {} GM {:?} dB @ {:?} Hz, PM {:?} deg @ {:?} Hz, BW {:?} Hz",
                    pid, a.stable, a.marginal, a.gain_margin_db, a.phase_crossover_hz, a.phase_margin_deg, a.gain_crossover_hz, a.bandwidth_hz
                );
            }
        }
        println!("  study: poles {:?} margins {:?}", m.study_poles(), m.study_margins());
    }
    match hmc_control::design::audit::evaluate_all() {
        Ok(e) => println!("\n{}", hmc_control::design::audit::report(&e)),
        Err(e) => println!("audit failed: {e}"),
    }
}
