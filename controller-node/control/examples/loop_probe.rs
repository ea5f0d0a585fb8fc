//! Linear probe of the HMC loops on the 6-DOF plant at a precessed gyroscope state (issue #13).
//!
//! `cargo run --release -p hmc-control --example loop_probe -- [--angles 0,20,40,60,80] [--open x]
//!  [--loops x,y,gyro,cog] [--set key=value ...] [--gain controller.key=value ...]`
//!
//! 1. Runs the scenario (default: the reference case in *steady* wind) with the HMC for `--settle` seconds
//!    in-process and keeps the plant state (the steady operating point: counterweight out, gyro near 0).
//! 2. For every precession angle θ₀ of `--angles` [deg]: sets the gyroscope pair to θ₀ (motor angle with it,
//!    so the gearbox torque is unchanged), linearises the plant there (`hmc_plant::linearise`), closes the
//!    loops of `--loops` with the continuous PIDs of the scenario (C(s) = K_p(1 + 1/(T_i s) + T_d s/(1 + T_d s/N)),
//!    the discrete controller's continuous law, the COG-shift loop's reference smoothing 1/(τs + 1)² of
//!    `controller.cog_shift_reference_corner` and the x loop's yaw decoupling, first-order or the notch of
//!    `controller.x_yaw_notch_frequency`, with it; limits and the 10 ms sampling left out) and prints the
//!    closed-loop eigenvalues with the least damping (unstable ones first), and for the loop named by
//!    `--open` the loop transfer L(jω) = −C(jω)·G(jω) with every other listed loop closed: gain crossover,
//!    phase margin, and |L|, ∠L at the frequencies of `--freqs` [Hz].

use hmc_messages::scenario::controller::PidParams;
use nalgebra::{Complex, DMatrix, DVector};

mod probe;

struct Loop {
    name: &'static str,
    /// e = row · x (plant states).
    row: DVector<f64>,
    /// Plant input index driven by the loop.
    input: usize,
    pid: PidParams,
    /// Notches (f [Hz], ζ_zero, ζ_pole) in front of the PID.
    notches: Vec<(f64, f64, f64)>,
    /// First-order high-pass s/(s + 2π f_c) in front, and a gain.
    hp: Option<(f64, f64)>,
    /// Critically damped low-pass 1/(τs + 1)², τ = 1/(2π f_s), on the output (the COG-shift reference's
    /// smoothing, `controller.cog_shift_reference_corner`; placed in front here, the same transfer for one loop).
    lp: Option<f64>,
}

impl Loop {
    /// A plain PID loop on e = row · x driving plant input `input`.
    fn new(name: &'static str, row: DVector<f64>, input: usize, pid: &PidParams) -> Self {
        Loop { name, row, input, pid: pid.clone(), notches: vec![], hp: None, lp: None }
    }

    fn with_low_pass(mut self, corner: f64) -> Self {
        self.lp = (corner > 0.0).then_some(corner);
        self
    }

    fn with_notches(mut self, notches: &[(f64, f64, f64)]) -> Self {
        self.notches = notches.to_vec();
        self
    }

    fn with_high_pass(mut self, corner: f64, gain: f64) -> Self {
        self.hp = Some((corner, gain));
        self
    }
}

/// The loop's controller (notches then PID) as a state-space block.
fn ctrl_ss(l: &Loop) -> (DMatrix<f64>, DVector<f64>, DVector<f64>, f64) {
    let (mut a, mut b, mut c, mut d) = pid_ss(&l.pid);
    for &(f, zz, zp) in &l.notches {
        // N(s) = (s² + 2ζ_z ω s + ω²)/(s² + 2ζ_p ω s + ω²) = 1 + (2(ζ_z − ζ_p) ω s)/(s² + 2ζ_p ω s + ω²).
        let w = 2.0 * std::f64::consts::PI * f;
        let an = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * zp * w]);
        let bn = DVector::from_vec(vec![0.0, 1.0]);
        let cn = DVector::from_vec(vec![0.0, 2.0 * (zz - zp) * w]);
        // Series: notch first, then the previous block: z_n' = an z_n + bn e; e_f = cn·z_n + e.
        let k = a.nrows();
        let mut a2 = DMatrix::zeros(k + 2, k + 2);
        a2.view_mut((0, 0), (2, 2)).copy_from(&an);
        a2.view_mut((2, 2), (k, k)).copy_from(&a);
        a2.view_mut((2, 0), (k, 2)).copy_from(&(&b * cn.transpose()));
        let mut b2 = DVector::zeros(k + 2);
        b2.rows_mut(0, 2).copy_from(&bn);
        b2.rows_mut(2, k).copy_from(&b);
        let mut c2 = DVector::zeros(k + 2);
        c2.rows_mut(0, 2).copy_from(&(&cn * d));
        c2.rows_mut(2, k).copy_from(&c);
        a = a2;
        b = b2;
        c = c2;
        d *= 1.0;
    }
    if let Some((fc, gain)) = l.hp {
        let wc = 2.0 * std::f64::consts::PI * fc;
        // e_f = gain·(e − wc z), z' = −wc z + e.
        let k = a.nrows();
        let mut a2 = DMatrix::zeros(k + 1, k + 1);
        a2[(0, 0)] = -wc;
        a2.view_mut((1, 1), (k, k)).copy_from(&a);
        a2.view_mut((1, 0), (k, 1)).copy_from(&(&b * (-wc * gain)));
        let mut b2 = DVector::zeros(k + 1);
        b2[0] = 1.0;
        b2.rows_mut(1, k).copy_from(&(&b * gain));
        let mut c2 = DVector::zeros(k + 1);
        c2[0] = -wc * gain * d;
        c2.rows_mut(1, k).copy_from(&c);
        a = a2;
        b = b2;
        c = c2;
        d *= gain;
    }
    if let Some(fs) = l.lp {
        let inv_tau = 2.0 * std::f64::consts::PI * fs;
        // z1' = (e − z1)/τ, z2' = (z1 − z2)/τ, then the previous block on e_f = z2.
        let k = a.nrows();
        let mut a2 = DMatrix::zeros(k + 2, k + 2);
        a2[(0, 0)] = -inv_tau;
        a2[(1, 0)] = inv_tau;
        a2[(1, 1)] = -inv_tau;
        a2.view_mut((2, 2), (k, k)).copy_from(&a);
        a2.view_mut((2, 1), (k, 1)).copy_from(&b);
        let mut b2 = DVector::zeros(k + 2);
        b2[0] = inv_tau;
        let mut c2 = DVector::zeros(k + 2);
        c2[1] = d;
        c2.rows_mut(2, k).copy_from(&c);
        a = a2;
        b = b2;
        c = c2;
        d = 0.0;
    }
    (a, b, c, d)
}

fn ctrl_response(l: &Loop, w: f64) -> Complex<f64> {
    let s = Complex::new(0.0, w);
    let mut r = pid_response(&l.pid, w);
    for &(f, zz, zp) in &l.notches {
        let wn = 2.0 * std::f64::consts::PI * f;
        r *= (s * s + s * (2.0 * zz * wn) + wn * wn) / (s * s + s * (2.0 * zp * wn) + wn * wn);
    }
    if let Some((fc, gain)) = l.hp {
        r *= s / (s + 2.0 * std::f64::consts::PI * fc) * gain;
    }
    if let Some(fs) = l.lp {
        let q = s / (2.0 * std::f64::consts::PI * fs) + 1.0;
        r /= q * q;
    }
    r
}

/// The PID as a state-space block (a_c, b_c, c_c, d_c): ż = a_c z + b_c e, u = c_c z + d_c e.
fn pid_ss(p: &PidParams) -> (DMatrix<f64>, DVector<f64>, DVector<f64>, f64) {
    let mut diag = Vec::new();
    let mut b = Vec::new();
    let mut c = Vec::new();
    let mut d = p.kp;
    if p.ti > 0.0 {
        diag.push(0.0);
        b.push(1.0);
        c.push(p.kp / p.ti);
    }
    if p.td > 0.0 {
        let tau = p.td / p.derivative_filter;
        diag.push(-1.0 / tau);
        b.push(1.0 / tau);
        c.push(-p.kp * p.td / tau);
        d += p.kp * p.td / tau;
    }
    (DMatrix::from_diagonal(&DVector::from_vec(diag)), DVector::from_vec(b), DVector::from_vec(c), d)
}

fn pid_response(p: &PidParams, w: f64) -> Complex<f64> {
    let s = Complex::new(0.0, w);
    let mut c = Complex::new(1.0, 0.0);
    if p.ti > 0.0 {
        c += 1.0 / (s * p.ti);
    }
    if p.td > 0.0 {
        c += s * p.td / (1.0 + s * p.td / p.derivative_filter);
    }
    c * p.kp
}

/// Closed-loop A of the plant with `loops` closed.
fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, loops: &[&Loop]) -> DMatrix<f64> {
    let n = a.nrows();
    let blocks: Vec<_> = loops.iter().map(|l| ctrl_ss(l)).collect();
    let m: usize = blocks.iter().map(|bl| bl.0.nrows()).sum();
    let mut acl = DMatrix::zeros(n + m, n + m);
    acl.view_mut((0, 0), (n, n)).copy_from(a);
    let mut off = n;
    for (l, (ac, bc, cc, dc)) in loops.iter().zip(&blocks) {
        let bu = b.column(l.input).into_owned();
        // x' += B_u (d_c row·x + c_c z)
        let k = ac.nrows();
        acl.view_mut((0, 0), (n, n)).add_assign(&(&bu * l.row.transpose() * *dc));
        if k > 0 {
            acl.view_mut((0, off), (n, k)).add_assign(&(&bu * cc.transpose()));
            acl.view_mut((off, off), (k, k)).copy_from(ac);
            acl.view_mut((off, 0), (k, n)).copy_from(&(bc * l.row.transpose()));
        }
        off += k;
    }
    acl
}

trait AddAssign {
    fn add_assign(&mut self, m: &DMatrix<f64>);
}
impl AddAssign for nalgebra::DMatrixViewMut<'_, f64> {
    fn add_assign(&mut self, m: &DMatrix<f64>) {
        for i in 0..m.nrows() {
            for j in 0..m.ncols() {
                self[(i, j)] += m[(i, j)];
            }
        }
    }
}

fn main() -> anyhow::Result<()> {
    let mut angles = vec![0.0, 20.0, 40.0, 60.0, 80.0];
    let mut open = "x".to_string();
    let mut loop_names = vec!["x".to_string(), "y".into(), "gyro".into(), "cog".into()];
    let mut freqs = vec![0.02, 0.05, 0.1, 0.2, 0.5, 1.0];
    let mut settle = 300.0;
    let mut shapes = false;
    let mut yawrate_gain = 0.0;
    let mut yaw_gain = 0.0;
    // `--state NAME,GAIN,INPUT`: a pure-gain loop u_INPUT += GAIN · state NAME (e.g. `lower_block.vry [rad/s],5,xy_table[0]`).
    let mut state_loops: Vec<(String, f64, String)> = Vec::new();
    // `--yawhp f,gain`; by default the scenario's own decoupling (`controller.x_yaw_decoupling_corner`).
    let mut yaw_hp: Option<(f64, f64)> = None;
    let mut yaw_notch: Vec<(f64, f64, f64)> = Vec::new();
    let mut notches: Vec<(f64, f64, f64)> = Vec::new();
    let mut overrides = vec!["wind.model=\"steady\"".to_string()];
    // `--gain KEY=VALUE`: controller overrides applied after the settle, so the operating point is the one the
    // scenario's own (stable) controller reaches and only the probed loops use these gains.
    let mut gains: Vec<String> = Vec::new();
    let mut args = std::env::args().skip(1);
    let list = |v: String| probe::numbers(&v);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| anyhow::anyhow!("{a} needs a value"));
        match a.as_str() {
            "--angles" => angles = list(val()?)?,
            "--freqs" => freqs = list(val()?)?,
            "--open" => open = val()?,
            "--loops" => loop_names = val()?.split(',').map(|s| s.trim().to_string()).collect(),
            "--shapes" => shapes = true,
            "--yawrate" => yawrate_gain = val()?.parse()?,
            "--yawnotch" => {
                let v = list(val()?)?;
                yaw_notch.push((v[0], v[1], v[2]));
            }
            "--yawhp" => {
                let v = list(val()?)?;
                yaw_hp = Some((v[0], v[1]));
            }
            "--yaw" => yaw_gain = val()?.parse()?,
            "--state" => {
                let v = val()?;
                let p: Vec<&str> = v.split(',').collect();
                anyhow::ensure!(p.len() == 3, "--state NAME,GAIN,INPUT");
                state_loops.push((p[0].to_string(), p[1].parse()?, p[2].to_string()));
            }
            "--notch" => {
                let v = list(val()?)?;
                anyhow::ensure!(v.len() == 3, "--notch f,zeta_zero,zeta_pole");
                notches.push((v[0], v[1], v[2]));
            }
            "--settle" => settle = val()?.parse()?,
            "--set" => overrides.push(val()?),
            "--gain" => gains.push(val()?),
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    let probe::OperatingPoint { scenario: s, model, state: op, observed: obs, .. } = probe::settle(&overrides, settle)?;
    println!(
        "operating point after {settle} s: cog {:.3} m, gyro {:.2}°, xy [{:.3}, {:.3}] m, blade yaw {:.3}°, body_rotation_moment {}",
        obs.actuators.cog_shift.stroke,
        obs.actuators.gyroscope.angle.to_degrees(),
        obs.actuators.xy_table[0].stroke,
        obs.actuators.xy_table[1].stroke,
        obs.measurement.blade_yaw.to_degrees(),
        s.plant.gyroscope.body_rotation_moment
    );
    let all_overrides: Vec<String> = overrides.iter().chain(&gains).cloned().collect();
    let probed =
        hmc_messages::scenario::Scenario::from_toml_with("", &all_overrides).map_err(|e| anyhow::anyhow!("{e}"))?;
    let c = &probed.controller;
    // The scenario's notch form of the decoupling (`controller.x_yaw_notch_frequency`), unless `--yawnotch`.
    if yaw_notch.is_empty() && c.x_yaw_notch_frequency > 0.0 {
        yaw_notch.push((c.x_yaw_notch_frequency, 0.0, c.x_yaw_notch_damping));
    }
    let yaw_hp = yaw_hp.unwrap_or(if c.x_yaw_decoupling_corner > 0.0 {
        (c.x_yaw_decoupling_corner, c.root_lever_arm)
    } else {
        (0.2, 0.0)
    });
    for th in &angles {
        let mut st = op.clone();
        let d = th.to_radians() - st.act.gyro.angle;
        st.act.gyro.angle += d;
        st.act.gyro.motor_angle += d;
        let lin = hmc_plant::linearise::linearise(&model, &st);
        let out = |key: &str| lin.ss.output_row(key);
        let (sg, cg) = obs.measurement.blade_yaw.sin_cos();
        let (rx, ry, rz, ga) = (out("root x")?, out("root y")?, out("root z")?, out("gyro.angle")?);
        let input = |name: &str| lin.ss.input_index(name);
        let x_input = input("xy_table[0]")?;
        let all = [
            Loop::new("x", -(&rx * cg + &ry * sg), x_input, &c.xy_table).with_notches(&notches),
            Loop::new("y", -(&ry * cg - &rx * sg), input("xy_table[1]")?, &c.xy_table_y),
            Loop::new("gyro", &rz / c.root_lever_arm, input("gyro_rate")?, &c.gyroscope),
            Loop::new("cog", -ga, input("cog_shift")?, &c.cog_shift).with_low_pass(c.cog_shift_reference_corner),
        ];
        let pure = |kp: f64| PidParams {
            kp,
            ti: 0.0,
            td: 0.0,
            derivative_filter: 10.0,
            output_limit: 1.0,
            rate_limit: 1.0,
            tracking_time: 0.0,
        };
        let yaw_row = out("blade yaw [")?;
        let extra = [
            Loop::new("yawrate", out("blade yaw rate")?, x_input, &pure(yawrate_gain)),
            Loop::new("yaw", yaw_row.clone(), x_input, &pure(yaw_gain)),
        ];
        let mut chosen: Vec<&Loop> = all.iter().filter(|l| loop_names.iter().any(|n| n == l.name)).collect();
        let mut sl = Vec::new();
        for (name, gain, inp) in &state_loops {
            let mut row = DVector::zeros(lin.ss.a.nrows());
            row[lin.ss.state_index(name)?] = 1.0;
            sl.push(Loop::new("state", row, input(inp)?, &pure(*gain)));
        }
        chosen.extend(sl.iter());
        if yawrate_gain != 0.0 {
            chosen.push(&extra[0]);
        }
        if yaw_gain != 0.0 {
            chosen.push(&extra[1]);
        }
        // The yaw part of the x error, high-passed: the x PID sees ℓ·HP(γ) added back (e_x + ℓγ_HP).
        let yawhp = Loop::new("yawhp", yaw_row.clone(), x_input, &c.xy_table)
            .with_notches(&notches)
            .with_high_pass(yaw_hp.0, yaw_hp.1);
        if yaw_hp.1 != 0.0 {
            chosen.push(&yawhp);
        }
        // With `--yawnotch`: the yaw part reaches the x PID through the notch only: e_x + ℓγ − ℓ N(s) γ.
        let yawn = Loop::new("yawnotch", yaw_row.clone(), x_input, &c.xy_table)
            .with_notches(&yaw_notch)
            .with_high_pass(1e-6, -c.root_lever_arm);
        let yawall = Loop::new("yawall", yaw_row, x_input, &c.xy_table).with_high_pass(1e-6, c.root_lever_arm);
        if !yaw_notch.is_empty() {
            chosen.push(&yawn);
            chosen.push(&yawall);
        }
        let acl = close(&lin.ss.a, &lin.ss.b, &chosen);
        let mut ev: Vec<Complex<f64>> = acl.complex_eigenvalues().iter().copied().filter(|e| e.im >= 0.0).collect();
        let zeta = |e: &Complex<f64>| if e.norm() > 0.0 { -e.re / e.norm() } else { 1.0 };
        ev.sort_by(|a, b| zeta(a).total_cmp(&zeta(b)));
        let unstable = ev.iter().filter(|e| e.re > 1e-6).count();
        println!("θ₀ = {th:5.1}°  loops {loop_names:?}: {unstable} unstable eigenvalue(s); least damped:");
        for (shown, e) in ev.iter().filter(|e| e.norm() > 1e-4).take(5).enumerate() {
            println!(
                "    σ = {:+.4} 1/s, f = {:.4} Hz, ζ = {:+.4}",
                e.re,
                e.im / (2.0 * std::f64::consts::PI),
                zeta(e)
            );
            if shapes && (e.re > 1e-6 || shown < 3) {
                // Mode shape by inverse iteration, displacements only, normalised to the largest.
                let n = acl.nrows();
                let shift = *e + Complex::new(1e-9, 0.0);
                let m = DMatrix::from_fn(n, n, |i, j| {
                    Complex::new(acl[(i, j)], 0.0) - if i == j { shift } else { Complex::new(0.0, 0.0) }
                });
                let lu = m.lu();
                let mut v = DVector::from_element(n, Complex::new(1.0, 0.0));
                for _ in 0..3 {
                    v = lu.solve(&v).unwrap_or(v.clone());
                    let nv = v.norm();
                    v /= Complex::new(nv, 0.0);
                }
                let nd = lin.ss.states.iter().take_while(|s| !s.contains(".v")).count();
                let big = (0..nd).map(|i| v[i].norm()).fold(0.0, f64::max);
                let mut idx: Vec<usize> = (0..nd).collect();
                idx.sort_by(|a, b| v[*b].norm().total_cmp(&v[*a].norm()));
                let line: Vec<String> = idx
                    .iter()
                    .take(14)
                    .map(|&i| format!("{} {:.2}∠{:.0}°", lin.ss.states[i], v[i].norm() / big, v[i].arg().to_degrees()))
                    .collect();
                println!("      shape: {}", line.join(", "));
                let na = lin.ss.states.len();
                let acts: Vec<String> =
                    (2 * nd..na).map(|i| format!("{} {:.2e}", lin.ss.states[i], v[i].norm() / big)).collect();
                println!("      actuators (per unit of the largest displacement): {}", acts.join(", "));
            }
        }
        // Open loop `open` with the others closed.
        if let Some(l) = all.iter().find(|l| l.name == open) {
            let others: Vec<&Loop> = chosen.iter().copied().filter(|o| o.name != open).collect();
            let ao = close(&lin.ss.a, &lin.ss.b, &others);
            let n = ao.nrows();
            let mut bo = DVector::zeros(n);
            bo.rows_mut(0, lin.ss.b.nrows()).copy_from(&lin.ss.b.column(l.input));
            let mut eo = DVector::zeros(n);
            eo.rows_mut(0, l.row.len()).copy_from(&l.row);
            let g = |w: f64| -> Complex<f64> {
                let m = DMatrix::from_fn(n, n, |i, j| {
                    Complex::new(0.0, if i == j { w } else { 0.0 }) - Complex::new(ao[(i, j)], 0.0)
                });
                let rhs = DVector::from_fn(n, |i, _| Complex::new(bo[i], 0.0));
                let x = m.lu().solve(&rhs).unwrap_or_else(|| DVector::zeros(n));
                (0..n).map(|i| x[i] * eo[i]).sum::<Complex<f64>>()
            };
            let lw = |w: f64| -ctrl_response(l, w) * g(w);
            let mut line = String::new();
            for f in &freqs {
                let v = lw(2.0 * std::f64::consts::PI * f);
                line += &format!("  {f} Hz: |L| {:.2}, ∠L {:.0}°;", v.norm(), v.arg().to_degrees());
            }
            println!("  open {open} loop:{line}");
            // Gain crossovers on a log grid 0.005–5 Hz.
            let mut prev: Option<(f64, f64)> = None;
            for k in 0..=600 {
                let f = 0.005 * 1000f64.powf(k as f64 / 600.0);
                let v = lw(2.0 * std::f64::consts::PI * f);
                if let Some((_, pm)) = prev {
                    if (pm - 1.0) * (v.norm() - 1.0) < 0.0 {
                        let pmarg = 180.0 + v.arg().to_degrees();
                        println!(
                            "    |L| = 1 at {f:.4} Hz: phase margin {:.0}°",
                            if pmarg > 180.0 { pmarg - 360.0 } else { pmarg }
                        );
                    }
                }
                prev = Some((f, v.norm()));
            }
        }
    }
    Ok(())
}
