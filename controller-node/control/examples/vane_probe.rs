//! Linear probe of the wind-vane loop (AM3, table 3.11) on the 6-DOF plant with the wind node's vane and
//! blade loads in the loop (issue #13: the vanes' loop is stable on the 1-DOF model and unstable in 6 DOF).
//!
//! `cargo run --release -p hmc-control --example vane_probe -- [--settle 300] [--freqs 0.05,0.1,...]
//!  [--measure root|yaw] [--variants full,moment_z,no_force,frozen_blade] [--set key=value ...]`
//!
//! 1. Runs the scenario (default: `plant.configuration = "wind_vanes"`, the vane controller, *steady* 15 m/s
//!    wind) for `--settle` seconds in-process: the operating point (vanes open to carry the blade's yaw
//!    moment).
//! 2. Linearises plant + loads there (`hmc_plant::linearise::linearise_with_loads` with the steady field's
//!    `Aero::loads`), so the vane angle → vane wrench path and the aerodynamic stiffness/damping are in A.
//! 3. For each variant of the vane wrench (`full`: as the wind node computes it; `moment_z`: only its moment
//!    about z at the blade COG, the 1-DOF model's K_v x_v; `no_force`: its moment about the blade COG without
//!    the force; `frozen_blade`: full vanes, blade loads held at the operating point) prints the plant
//!    G(jω) from the vane reference to the loop's measured variable (`root`: σ·(root − hub)_x^h/ℓ, what
//!    `WindVanesController` feeds its PID; `yaw`: σ·γ, the 1-DOF model's x_b), the loop margins with the
//!    scenario's PID (table 3.11, its derivative filter) and the closed-loop eigenvalues with the least
//!    damping — beside the 1-DOF design model (`wind_vanes_t310`, C.6 with table 3.10's drive) at the same
//!    wind speed.

use hmc_control::design::models::{wind_vanes_t310, LinearParams};
use hmc_control::design::{PidGains, StateSpace};
use hmc_messages::{PlantState, WindLoads};
use nalgebra::DMatrix;

mod probe;

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The vane wrench of `w` reduced according to `variant` (moments about the LB COG, as `VaneLoads` carries them).
fn variant_loads(variant: &str, w: &mut WindLoads, s: &PlantState, frozen: &WindLoads) {
    if variant == "frozen_blade" {
        w.force = frozen.force;
        w.moment = frozen.moment;
    }
    let Some(v) = w.vanes.as_mut() else { return };
    // Moment about the blade COG: m_b = M_lb − (p_b − p_lb) × F.
    let lever = sub(s.bodies.blade.position, s.bodies.lower_block.position);
    let t = cross(lever, v.force);
    let mb = sub(v.moment, t);
    match variant {
        "moment_z" => {
            v.force = [0.0; 3];
            v.moment = [0.0, 0.0, mb[2]];
        }
        "no_force" => {
            v.force = [0.0; 3];
            v.moment = mb;
        }
        _ => {}
    }
}

fn main() -> anyhow::Result<()> {
    let mut settle = 300.0;
    let mut freqs = vec![0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 4.4];
    let mut measure = "root".to_string();
    let mut variants: Vec<String> = ["full", "moment_z", "no_force", "frozen_blade"].map(String::from).to_vec();
    let mut overrides: Vec<String> = [
        "wind.model=\"steady\"",
        "plant.configuration=\"wind_vanes\"",
        "controller.kind=\"wind_vanes\"",
        "controller.id=\"wind-vanes\"",
    ]
    .map(String::from)
    .to_vec();
    let mut args = std::env::args().skip(1);
    let list = |v: String| probe::numbers(&v);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| anyhow::anyhow!("{a} needs a value"));
        match a.as_str() {
            "--settle" => settle = val()?.parse()?,
            "--freqs" => freqs = list(val()?)?,
            "--measure" => measure = val()?,
            "--variants" => variants = val()?.split(',').map(|s| s.trim().to_string()).collect(),
            "--set" => overrides.push(val()?),
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    anyhow::ensure!(measure == "root" || measure == "yaw", "--measure root|yaw");
    let probe::OperatingPoint { scenario: s, model, field, aero, state: op, observed: obs } =
        probe::settle(&overrides, settle)?;
    let frozen = aero.loads(&field, &obs);
    let sigma = hmc_control::WindVanesController::moment_sign(&s).unwrap_or(1.0);
    println!(
        "operating point after {settle} s: vane {:.2}°, blade yaw {:.3}°, root error x {:+.1} mm, blade M_z {:.1} kN m, vane M_z (LB) {:.1} kN m, σ = {sigma}",
        obs.actuators.wind_vanes.angle.to_degrees(),
        obs.measurement.blade_yaw.to_degrees(),
        (obs.blade_root.target[0] - obs.blade_root.position[0]) * 1e3,
        frozen.moment[2] / 1e3,
        frozen.vanes.as_ref().map(|v| v.moment[2]).unwrap_or(0.0) / 1e3,
    );
    let c = &s.controller.wind_vanes;
    let pid = PidGains { kp: c.kp, ti: c.ti, td: c.td, n: c.derivative_filter };
    println!("PID: K_p {} T_i {} s T_d {} s N {} (measure: {measure})", pid.kp, pid.ti, pid.td, pid.n);
    let ell = s.controller.root_lever_arm;

    let mut systems: Vec<(String, StateSpace)> = Vec::new();
    for v in &variants {
        let loads = |st: &PlantState| {
            let mut w = aero.loads(&field, st);
            variant_loads(v, &mut w, st, &frozen);
            w
        };
        let lin = hmc_plant::linearise::linearise_with_loads(&model, &op, &loads);
        let row = |key: &str| lin.ss.output_row(key);
        let (sg, cg) = obs.measurement.blade_yaw.sin_cos();
        // y such that the PID's input is e = −y: σ·(root − hub)_x^h/ℓ, or σ·γ.
        let y = if measure == "root" {
            (&row("root x")? * cg + &row("root y")? * sg) * (sigma / ell)
        } else {
            row("blade yaw [")? * sigma
        };
        let input = lin.ss.input_index("wind_vane_angle")?;
        let n = lin.ss.a.nrows();
        let ss = StateSpace {
            a: lin.ss.a.clone(),
            b: DMatrix::from_column_slice(n, 1, lin.ss.b.column(input).as_slice()),
            c: DMatrix::from_row_slice(1, n, y.as_slice()),
            d: DMatrix::zeros(1, 1),
            states: lin.ss.states.clone(),
            inputs: vec!["wind_vane_angle ref [rad]".into()],
            outputs: vec![format!("{measure} [rad]")],
        };
        // Open-loop poles of plant + loads (the operating point's stability without the PID).
        let unstable_ol: Vec<String> = ss
            .poles()
            .iter()
            .filter(|p| p.value.re > 1e-6 && p.value.im >= 0.0)
            .map(|p| format!("{:+.4}{:+.3}i", p.value.re, p.value.im))
            .collect();
        println!("variant {v}: open-loop plant+loads unstable poles: {unstable_ol:?}");
        systems.push((v.clone(), ss));
    }
    let mut p1 = LinearParams { mean_wind: s.wind.mean_speed, ..Default::default() };
    p1.actuator_lag = true;
    systems.push(("1-DOF C.6 (table 3.10 drive)".into(), wind_vanes_t310(&p1)));

    for (name, ss) in &systems {
        let g0 = ss.response(0, 0, 2.0 * std::f64::consts::PI * 1e-4)?;
        let mut line = format!("{name}: G(0) {:.3e}", g0.re);
        for f in &freqs {
            let g = ss.response(0, 0, 2.0 * std::f64::consts::PI * f)?;
            line += &format!(" | {f} Hz {:.2e}∠{:.0}°", g.norm(), g.arg().to_degrees());
        }
        println!("{line}");
        let an = ss.analyse_loop(0, 0, &pid, 0.001, 20.0, 200)?;
        let gms: Vec<String> =
            an.gain_margins.iter().map(|c| format!("{:.1} dB @ {:.3} Hz", c.margin, c.frequency_hz)).collect();
        let pms: Vec<String> =
            an.phase_margins.iter().map(|c| format!("{:.1}° @ {:.3} Hz", c.margin, c.frequency_hz)).collect();
        println!(
            "    closed loop {}: GMs [{}], PMs [{}]",
            if an.stable {
                "stable"
            } else if an.marginal {
                "marginal"
            } else {
                "UNSTABLE"
            },
            gms.join(", "),
            pms.join(", ")
        );
        let mut poles: Vec<_> =
            an.closed_loop_poles.iter().filter(|p| p.value.im >= 0.0 && p.value.norm() > 1e-4).collect();
        poles.sort_by(|a, b| a.damping.total_cmp(&b.damping));
        let least: Vec<String> = poles
            .iter()
            .take(4)
            .map(|p| format!("σ {:+.4} 1/s f {:.3} Hz ζ {:+.3}", p.value.re, p.frequency_hz, p.damping))
            .collect();
        println!("    least damped: {}", least.join("; "));
    }
    Ok(())
}
