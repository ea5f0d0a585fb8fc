//! Linearisation around a state (normally the equilibrium) for the controller-design work: numerical
//! Jacobians (central differences) of the continuous-time plant ẋ = f(x, u), y = g(x, u) → A, B, C, D,
//! and the eigenfrequencies, damping ratios and mode shapes of the mechanical part.
//!
//! State x: the 30 generalised displacements (crane: G position / Euler angles; rigid bodies: body-axes
//! displacement and rotation vector, as in the integrator), the 30 generalised velocities, then the
//! actuator states of the configuration (see `LinearModel::ss`'s `states`). Inputs u: the actuator references of the
//! configuration, then the wind force and moment on the blade COG (G). Outputs y: root position and
//! velocity (G), blade yaw and yaw rate, then actuator strokes / gyroscope angle of the configuration.

use hmc_linear::StateSpace;
use nalgebra::{DMatrix, DVector, Vector3};

use crate::bodies::{matrix_to_euler, VecN, BLADE, NBODY, NDOF};
use crate::couplings::tugger::TuggerLaw;
use crate::integrator::{forces, retract, Environment, PlantState};
use crate::PlantModel;

/// The plant linearised: ẋ = A x + B u, y = C x + D u in deviations from the linearisation point (the one
/// state-space type of the project, [`StateSpace`], so the design toolkit analyses it as it is), with the
/// mechanical DOF that [`modes`] takes.
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// A, B, C, D with the state, input and output names (units in brackets).
    pub ss: StateSpace,
    /// Mechanical DOF that are active (inactive bodies are excluded from [`modes`]).
    pub active: Vec<bool>,
}

/// One mode of the mechanical part (actuators held at their references).
#[derive(Debug, Clone)]
pub struct Mode {
    /// Natural frequency |λ|/2π \[Hz\].
    pub freq_hz: f64,
    /// Damping ratio −Re λ/|λ| [-].
    pub damping: f64,
    /// Mode shape over the 30 mechanical DOF (names = `ss.states[0..30]`), largest entry 1.
    pub shape: Vec<f64>,
}

const BODY: [&str; NBODY] = ["crane", "lower_block", "blade", "xy_cw", "cog_cw"];
const AX: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

fn act_names(model: &PlantModel) -> (Vec<&'static str>, Vec<&'static str>) {
    let mut s = Vec::new();
    let mut u = Vec::new();
    if model.xy_cylinder.is_some() {
        s.extend(["xy_x.stroke [m]", "xy_y.stroke [m]"]);
        u.extend(["xy_table[0] ref [m]", "xy_table[1] ref [m]"]);
    }
    if model.cog_cylinder.is_some() {
        s.push("cog.stroke [m]");
        u.push("cog_shift ref [m]");
    }
    if model.gyroscope.is_some() {
        s.extend(["gyro.angle [rad]", "gyro.rate [rad/s]", "gyro.motor_angle [rad]", "gyro.motor_rate [rad/s]"]);
        u.push("gyro_rate ref [rad/s]");
    }
    match &model.swivel {
        Some(d) if d.position_loop => {
            s.push("swivel.motor_angle [rad]");
            u.push("power_swivel_angle ref [rad]");
        }
        Some(_) => {
            s.extend(["swivel.motor_angle [rad]", "swivel.motor_rate [rad/s]"]);
            u.push("power_swivel_rate ref [rad/s]");
        }
        None => {}
    }
    if model.vanes.is_some() {
        s.extend(["vane.motor_angle [rad]", "vane.angle [rad]", "vane.rate [rad/s]"]);
        u.push("wind_vane_angle ref [rad]");
    }
    (s, u)
}

/// The external loads as a function of the published state (the wind node's `Aero::loads`), or none.
type Loads<'a> = Option<&'a dyn Fn(&hmc_messages::PlantState) -> hmc_messages::WindLoads>;

/// Continuous-time derivative and outputs at state vector `x`, inputs `u`, around `base`; with `loads`, the
/// external loads of the perturbed state are added to the wind inputs.
fn eval(
    model: &PlantModel,
    base: &PlantState,
    x: &DVector<f64>,
    u: &DVector<f64>,
    loads: Loads,
) -> (DVector<f64>, DVector<f64>) {
    let n_act = x.len() - 2 * NDOF;
    let mut s = base.clone();
    let dq = VecN::from_iterator(x.rows(0, NDOF).iter().copied());
    retract(model, &mut s.mech, &dq);
    s.mech.velocity = base.mech.velocity + VecN::from_iterator(x.rows(NDOF, NDOF).iter().copied());
    let mut i = 2 * NDOF;
    let mut k = 0;
    let mut refs = Vec::new();
    let a = &mut s.act;
    let next = |i: &mut usize| {
        let v = x[*i];
        *i += 1;
        v
    };
    // The piston rates are the servo lag's ḋ = (d_ref − d)/τ (eq. 3.17), seen by `piston_rate_damping`.
    if let Some(c) = &model.xy_cylinder {
        for q in 0..2 {
            a.xy[q].stroke += next(&mut i);
            refs.push(a.xy[q].reference + u[k + q]);
            a.xy[q].velocity = (refs[refs.len() - 1] - a.xy[q].stroke) / c.time_constant;
        }
        k += 2;
    }
    if let Some(c) = &model.cog_cylinder {
        a.cog.stroke += next(&mut i);
        refs.push(a.cog.reference + u[k]);
        a.cog.velocity = (refs[refs.len() - 1] - a.cog.stroke) / c.time_constant;
        k += 1;
    }
    if model.gyroscope.is_some() {
        a.gyro.angle += next(&mut i);
        a.gyro.rate += next(&mut i);
        a.gyro.motor_angle += next(&mut i);
        a.gyro.motor_rate += next(&mut i);
        refs.push(a.gyro.reference + u[k]);
        k += 1;
    }
    if let Some(d) = &model.swivel {
        a.swivel.motor_angle += next(&mut i);
        if d.position_loop {
            // θ̇_m = (θ_ref − θ_m)/τ, algebraic (eq. 3.23).
            a.swivel.motor_rate = (a.swivel.reference + u[k] - a.swivel.motor_angle) / d.time_constant;
        } else {
            a.swivel.motor_rate += next(&mut i);
        }
        refs.push(a.swivel.reference + u[k]);
        k += 1;
    }
    if model.vanes.is_some() {
        a.vane.motor_angle += next(&mut i);
        a.vane.angle += next(&mut i);
        a.vane.rate += next(&mut i);
        refs.push(a.vane.reference + u[k]);
        k += 1;
    }
    if let Some(v) = &model.vanes {
        a.vane.torque = v.torque(
            a.vane.motor_angle,
            (refs[refs.len() - 1] - a.vane.motor_angle) / v.time_constant,
            a.vane.angle,
            a.vane.rate,
        );
    }
    let mut env = match loads {
        Some(f) => Environment::from_wind(&f(&model.observe(&s))),
        None => Environment::default(),
    };
    env.wind_force += Vector3::new(u[k], u[k + 1], u[k + 2]);
    env.wind_moment += Vector3::new(u[k + 3], u[k + 4], u[k + 5]);
    let mut gen = VecN::zeros();
    forces(model, &s.mech, &s.act, &env, TuggerLaw::Elastic, &s.faults, &mut gen);
    let mut dx = DVector::zeros(x.len());
    for j in 0..NDOF {
        dx[j] = s.mech.velocity[j];
        dx[NDOF + j] = if j >= 6 && !model.bodies.active[j / 6] { 0.0 } else { gen[j] / model.mass_diagonal[j] };
    }
    let a = &s.act;
    let mut i = 2 * NDOF;
    let mut r = refs.into_iter();
    if let Some(c) = &model.xy_cylinder {
        for q in 0..2 {
            dx[i] = (r.next().unwrap_or(0.0) - a.xy[q].stroke) / c.time_constant;
            i += 1;
        }
    }
    if let Some(c) = &model.cog_cylinder {
        dx[i] = (r.next().unwrap_or(0.0) - a.cog.stroke) / c.time_constant;
        i += 1;
    }
    if let Some(g) = &model.gyroscope {
        let rr = r.next().unwrap_or(0.0);
        let gs = &a.gyro;
        let torque = g.stiffness * (gs.motor_angle - gs.angle) + g.damping * (gs.motor_rate - gs.rate);
        let reaction = -gs.spin_momentum * s.mech.velocity[6 * crate::bodies::LB + 3] * gs.angle.cos();
        dx[i] = gs.rate;
        dx[i + 1] = (torque + reaction) / g.precession_inertia;
        dx[i + 2] = gs.motor_rate;
        dx[i + 3] = (rr - gs.motor_rate) / g.time_constant;
        i += 4;
    }
    if let Some(d) = &model.swivel {
        let rr = r.next().unwrap_or(0.0);
        if d.position_loop {
            dx[i] = (rr - a.swivel.motor_angle) / d.time_constant;
            i += 1;
        } else {
            dx[i] = a.swivel.motor_rate;
            dx[i + 1] = (rr - a.swivel.motor_rate) / d.time_constant;
            i += 2;
        }
    }
    if let Some(d) = &model.vanes {
        let rr = r.next().unwrap_or(0.0);
        dx[i] = (rr - a.vane.motor_angle) / d.time_constant;
        dx[i + 1] = a.vane.rate;
        dx[i + 2] = a.vane.torque / d.inertia;
        i += 3;
    }
    debug_assert_eq!(i, 2 * NDOF + n_act);
    // Outputs.
    let (p, v) = crate::observe::root(model, &s);
    let rb = s.mech.rotation(BLADE);
    let mut y = vec![p.x, p.y, p.z, v.x, v.y, v.z, matrix_to_euler(&rb)[2], (rb * s.mech.ang(BLADE)).z];
    if model.xy_cylinder.is_some() {
        y.extend([a.xy[0].stroke, a.xy[1].stroke]);
    }
    if model.cog_cylinder.is_some() {
        y.push(a.cog.stroke);
    }
    if model.gyroscope.is_some() {
        y.push(a.gyro.angle);
    }
    (dx, DVector::from_vec(y))
}

/// Linearise `model` around `state` (its actuator references are the input operating point).
pub fn linearise(model: &PlantModel, state: &PlantState) -> LinearModel {
    linearise_inner(model, state, None)
}

/// Like [`linearise`], with the external loads `loads` of the state in the loop: `loads` maps the published
/// state to the wind node's loads (in-process `|s| aero.loads(&field, s)` with a steady field), so that their
/// dependence on the bodies' pose and velocity (aerodynamic stiffness and damping) and on the vane angle
/// (the wind vanes' control path, which only the wind node computes) is part of A. The wind inputs of B
/// stay additive perturbations on top.
pub fn linearise_with_loads(
    model: &PlantModel,
    state: &PlantState,
    loads: &dyn Fn(&hmc_messages::PlantState) -> hmc_messages::WindLoads,
) -> LinearModel {
    linearise_inner(model, state, Some(loads))
}

fn linearise_inner(model: &PlantModel, state: &PlantState, loads: Loads) -> LinearModel {
    let (an, un) = act_names(model);
    let mut state_names: Vec<String> = Vec::new();
    for b in 0..NBODY {
        for a in AX {
            state_names.push(format!("{}.d{} [{}]", BODY[b], a, if a.starts_with('r') { "rad" } else { "m" }));
        }
    }
    for b in 0..NBODY {
        for a in AX {
            state_names.push(format!("{}.v{} [{}]", BODY[b], a, if a.starts_with('r') { "rad/s" } else { "m/s" }));
        }
    }
    state_names.extend(an.iter().map(|s| s.to_string()));
    let mut input_names: Vec<String> = un.iter().map(|s| s.to_string()).collect();
    input_names.extend(
        [
            "wind force x [N]",
            "wind force y [N]",
            "wind force z [N]",
            "wind moment x [N m]",
            "wind moment y [N m]",
            "wind moment z [N m]",
        ]
        .map(String::from),
    );
    let mut output_names: Vec<String> = [
        "root x [m]",
        "root y [m]",
        "root z [m]",
        "root vx [m/s]",
        "root vy [m/s]",
        "root vz [m/s]",
        "blade yaw [rad]",
        "blade yaw rate [rad/s]",
    ]
    .map(String::from)
    .to_vec();
    if model.xy_cylinder.is_some() {
        output_names.extend(["xy_x.stroke [m]", "xy_y.stroke [m]"].map(String::from));
    }
    if model.cog_cylinder.is_some() {
        output_names.push("cog.stroke [m]".into());
    }
    if model.gyroscope.is_some() {
        output_names.push("gyro.angle [rad]".into());
    }
    let nx = state_names.len();
    let nu = input_names.len();
    let x0 = DVector::zeros(nx);
    let u0 = DVector::zeros(nu);
    let (_, y0) = eval(model, state, &x0, &u0, loads);
    let ny = y0.len();
    let mut a = DMatrix::zeros(nx, nx);
    let mut c = DMatrix::zeros(ny, nx);
    for j in 0..nx {
        let eps = 1e-7;
        let mut xp = x0.clone();
        xp[j] = eps;
        let mut xm = x0.clone();
        xm[j] = -eps;
        let (fp, yp) = eval(model, state, &xp, &u0, loads);
        let (fm, ym) = eval(model, state, &xm, &u0, loads);
        a.set_column(j, &((fp - fm) / (2.0 * eps)));
        c.set_column(j, &((yp - ym) / (2.0 * eps)));
    }
    let mut b = DMatrix::zeros(nx, nu);
    let mut d = DMatrix::zeros(ny, nu);
    for j in 0..nu {
        // References: 1e-6 m or rad/s; wind: 1 N (the plant is linear in them).
        let eps = if j + 6 >= nu { 1.0 } else { 1e-6 };
        let mut up = u0.clone();
        up[j] = eps;
        let mut um = u0.clone();
        um[j] = -eps;
        let (fp, yp) = eval(model, state, &x0, &up, loads);
        let (fm, ym) = eval(model, state, &x0, &um, loads);
        b.set_column(j, &((fp - fm) / (2.0 * eps)));
        d.set_column(j, &((yp - ym) / (2.0 * eps)));
    }
    let active = (0..NDOF).map(|j| j < 6 || model.bodies.active[j / 6]).collect();
    LinearModel {
        ss: StateSpace { a, b, c, d, states: state_names, inputs: input_names, outputs: output_names },
        active,
    }
}

/// Modes of the mechanical part, actuators held: the oscillatory eigenpairs of the mechanical block of A (the
/// active DOF's displacements and velocities; the actuator states left out, i.e. frozen). For each complex
/// eigenvalue λ (Im λ > 0): natural frequency |λ|/2π, damping ratio −Re λ/|λ|, and the shape from its
/// eigenvector ([`hmc_linear::eigenvector`]), the displacement part divided by its largest entry, real part (the signed
/// shape of a lightly damped mode). Sorted by frequency; real (overdamped or rigid-body) poles are left out, and
/// so is a pair with Im λ < 10⁻³·|λ| (ζ > 0.9999995: a double real pole split by round-off).
///
/// Until session 21 this took the undamped modes of the symmetrised K = −M·∂v̇/∂x and ζ = φᵀCφ/(2ω). That
/// damping was wrong wherever the damping is not proportional: it counts the stiff joints' dampers, which the
/// joints' rigidity keeps from working (the HMC's 0.35 Hz pitch mode: 0.053 against 0.0165), gave the HMC's
/// y–roll mode 1.49, and the XY-plane wind-vane model's −0.10 where the eigenvalue gives +0.14 (test
/// `modes_take_the_damping_of_the_eigenvalue`).
pub fn modes(lin: &LinearModel) -> Vec<Mode> {
    use nalgebra::Complex;
    let dof: Vec<usize> = (0..NDOF).filter(|&j| lin.active[j]).collect();
    let n = dof.len();
    let rows: Vec<usize> = dof.iter().copied().chain(dof.iter().map(|&j| NDOF + j)).collect();
    let am = DMatrix::from_fn(2 * n, 2 * n, |r, q| lin.ss.a[(rows[r], rows[q])]);
    let ac: DMatrix<Complex<f64>> = am.map(|v| Complex::new(v, 0.0));
    let mut out = Vec::new();
    for lambda in am.complex_eigenvalues().iter().copied() {
        let w = lambda.norm();
        // Real poles, and pairs that round-off split from a double real pole (Im λ ≈ 1e-4 |λ|): not modes.
        if lambda.im <= 1e-3 * w {
            continue;
        }
        let Ok(v) = hmc_linear::eigenvector(&ac, lambda) else {
            continue;
        };
        let big = (0..n).map(|r| v[r]).fold(Complex::new(0.0, 0.0), |a, c| if c.norm() > a.norm() { c } else { a });
        if big.norm() == 0.0 {
            continue;
        }
        let mut shape = vec![0.0; NDOF];
        for (r, &i) in dof.iter().enumerate() {
            shape[i] = (v[r] / big).re;
        }
        out.push(Mode { freq_hz: w / (2.0 * std::f64::consts::PI), damping: -lambda.re / w, shape });
    }
    out.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    out
}
