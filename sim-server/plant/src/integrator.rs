//! Fixed-step, deterministic integrator: linearly implicit (Baraff–Witkin) Euler for the stiff joints,
//! symplectic (semi-implicit) Euler for everything else.
//!
//! # Why this scheme
//! The UQC (and the non-cylinder axes of the XY table and counterweight rails) is a 5e8 N/m, 5e8 N s/m
//! spring-damper (eq. 4.37). Acting 9.45 m below the lower-block COG, it gives the LB rotation an
//! effective damping c·L²/I ≈ 3·10⁵ s⁻¹: an explicit scheme would need steps of ~10⁻⁵ s, 600 s would take
//! 6·10⁷ steps. A rigid joint would remove the stiffness but change the model (no UQC moment from the
//! joint's deflection, no slip, reduced coordinates per configuration). Instead the stiff joint axes are
//! integrated implicitly, linearised:
//!
//! (M + h·D_s + h²·K_s)·Δu = h·(f(x, u) − h·K_s·u),  x ← x ⊕ h·u⁺
//!
//! with f the *full* nonlinear generalised force, K_s = −∂f_s/∂x, D_s = −∂f_s/∂u the Jacobians of the stiff
//! joint axes only. For the non-stiff rest this is exactly symplectic Euler (no numerical damping of the
//! 0.08 Hz pendulum); the stiff axes are L-stable (their ≈10⁴ s⁻¹ modes are damped, as the physical
//! 5e8 N s/m damper does anyway). Velocities are in body axes, so M is constant and K_s, D_s depend only on
//! the *relative* pose of the lower block and the bodies hanging from it: the operator
//! A = h·W⁻¹, B = −h²·W⁻¹·K_s is computed once (numerical Jacobian at the equilibrium) and rebuilt only
//! when a relative rotation has moved more than `refresh_angle` since (power swivel, slip), which keeps
//! the per-step cost at two 30×30 matrix–vector products and no allocation.
//!
//! Actuator states (servo lags, motors, gyroscope precession, vanes) are advanced after the mechanics in
//! each step (Gauss–Seidel), the first-order lags exactly (exponential), the rest symplectic Euler.

use hmc_messages::scenario::RunParams;
use hmc_messages::Measurement;
use nalgebra::{UnitQuaternion, Vector3};

use crate::actuators::ActuatorState;
use crate::bodies::{MatN, Mechanics, VecN, BLADE, CRANE, CW_COG, CW_XY, LB, NBODY, NDOF};
use crate::couplings::bushing::{BushingOut, Rest};
use crate::couplings::tugger::TuggerLaw;
use crate::couplings::{add_block, gravity, Kinematics};
use crate::faults::FaultState;
use crate::sensors::SensorState;
use crate::{Inputs, PlantError, PlantModel};

/// Every numerical setting of the step, with its default explained (Rapier's `IntegrationParameters`).
#[derive(Debug, Clone, PartialEq)]
pub struct StepParameters {
    /// Plant step h \[s\] (`run.plant_step`, default 0.002 s: the fastest non-stiff modes — gearbox–gyroscope
    /// 31 rad/s, vane drive 37 rad/s, hoist 8 rad/s — are resolved with ω·h ≤ 0.08).
    pub plant_step: f64,
    /// Plant steps per exchange (`run.substeps()`).
    pub substeps: u32,
    /// Exchange interval \[s\] (`run.exchange_interval`).
    pub exchange_interval: f64,
    /// Rebuild the implicit operator when a joint's relative rotation moved more than this since it was
    /// built \[rad\] (default 2°: the frozen Jacobian is then within 3.5 % of the true one, far inside the
    /// scheme's stability margin, which only needs it within 100 %).
    pub refresh_angle: f64,
    /// Rebuild the implicit operator when a joint's relative position (XY-table or COG-shift stroke) moved
    /// more than this since it was built \[m\] (default 5 cm: the lever of the stiff joint loads changes by
    /// 0.5 % of L_cog; a 0.5 m stroke on an operator frozen at 0 was found to destabilise the pitch axis).
    pub refresh_offset: f64,
    /// Divergence: any body faster than this [m/s] is an error (default 50 m/s; the blade never exceeds 1).
    pub max_speed: f64,
    /// Divergence: any body rotating faster than this [rad/s] (default 10 rad/s).
    pub max_rate: f64,
    /// Divergence: any body further than this from its start \[m\] (default 500 m).
    pub max_excursion: f64,
}

impl StepParameters {
    /// From the `[run]` section.
    pub fn from_run(run: &RunParams) -> Self {
        Self {
            plant_step: run.plant_step,
            substeps: run.substeps(),
            exchange_interval: run.exchange_interval,
            refresh_angle: 2f64.to_radians(),
            refresh_offset: 0.05,
            max_speed: 50.0,
            max_rate: 10.0,
            max_excursion: 500.0,
        }
    }
}

/// The factorised implicit operator (see module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct ImplicitOperator {
    /// h·W⁻¹ (block-diagonal: the crane block is h/M, the suspended bodies' block dense).
    pub a: MatN,
    /// K_s, the stiff-axes stiffness (non-zero only among the suspended bodies).
    pub k: MatN,
    /// The suspended bodies' DOF are `6..hi` (inactive bodies inside the range have identity rows).
    pub hi: usize,
    /// Relative rotations (LB⁻¹·body) at which it was built.
    pub reference: [UnitQuaternion<f64>; NBODY],
    /// Relative positions (body COG − LB COG in H) at which it was built \[m\].
    pub reference_offset: [Vector3<f64>; NBODY],
    /// Number of rebuilds since the start (a counter for the status).
    pub rebuilds: u64,
}

/// Loads and tensions of the last plant step (for the published state).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// Hoist tensions `[+y, −y]` \[N\].
    pub hoist: [f64; 2],
    /// Tugger tensions `[+y, −y]` \[N\].
    pub tugger: [f64; 2],
    /// LB ↔ yoke joint.
    pub blade: BushingOut,
    /// LB ↔ XY counterweight joint.
    pub xy_cw: BushingOut,
    /// LB ↔ COG counterweight joint.
    pub cog_cw: BushingOut,
    /// Gyroscopic moment on the carrying body about its x axis (eq. 4.65) [N m].
    pub gyro_moment: f64,
    /// The whole moment of the pair on the carrying body, body axes (eq. 4.65 and −ω × h) [N m].
    pub gyro_moment_body: Vector3<f64>,
}

/// Flags accumulated over one exchange.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExchangeFlags {
    /// A cylinder hit its stroke limit.
    pub stroke_limit: bool,
    /// A cylinder hit its force limit.
    pub force_limit: bool,
    /// The UQC slipped.
    pub uqc_slipping: bool,
    /// A reference was clamped.
    pub command_clamped: bool,
    /// No command: safe state.
    pub safe_state: bool,
}

/// Everything that changes (MuJoCo's mjData). `Clone + PartialEq`: two runs with the same inputs give
/// equal states, bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantState {
    /// Exchange index k.
    pub step: u64,
    /// Plant steps taken.
    pub substep: u64,
    /// Simulation time \[s\].
    pub time: f64,
    /// Bodies.
    pub mech: Mechanics,
    /// Actuators.
    pub act: ActuatorState,
    /// Loads of the last plant step.
    pub report: Report,
    /// Flags of the last exchange.
    pub flags: ExchangeFlags,
    /// Fault state.
    pub faults: FaultState,
    /// Sensor model (RNG, delay buffer).
    pub sensors: SensorState,
    /// The measurement the controller sees for this state.
    pub measurement: Measurement,
    /// Implicit operator in use.
    pub implicit: ImplicitOperator,
    /// The hub's motion about its nominal position when it moves (`[hub] source` ≠ `none`, issue #20); `None`
    /// for the study's fixed hub. Set by [`crate::PlantModel::set_hub`]; it moves the target, not the plant.
    pub hub: Option<HubState>,
}

/// Hub displacement and velocity about the nominal target, in G.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HubState {
    /// p_hub − p_hub,0 \[m\].
    pub displacement: Vector3<f64>,
    /// ṗ_hub [m/s].
    pub velocity: Vector3<f64>,
}

impl HubState {
    /// From a `hub/motion` payload.
    pub fn from_message(m: &hmc_messages::HubMotion) -> Self {
        Self { displacement: v3(&m.displacement), velocity: v3(&m.velocity) }
    }
}

/// External loads of one exchange, in G.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Environment {
    /// Wind force on the blade COG \[N\].
    pub wind_force: Vector3<f64>,
    /// Wind moment about the blade COG [N m].
    pub wind_moment: Vector3<f64>,
    /// Vane force at the LB COG \[N\].
    pub vane_force: Vector3<f64>,
    /// Vane moment about the LB COG [N m].
    pub vane_moment: Vector3<f64>,
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl Environment {
    /// From a wind message.
    pub fn from_wind(w: &hmc_messages::WindLoads) -> Self {
        let (vf, vm) = match &w.vanes {
            Some(v) => (v3(&v.force), v3(&v.moment)),
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        Self { wind_force: v3(&w.force), wind_moment: v3(&w.moment), vane_force: vf, vane_moment: vm }
    }
}

/// Rest poses of the three joints from the actuator state.
pub fn rests(model: &PlantModel, act: &ActuatorState) -> (Rest, Rest, Rest) {
    let mut blade = Rest { angle_z: act.slip_angle, ..Default::default() };
    let mut xy_cw = Rest::default();
    let mut cog_cw = Rest::default();
    let stop = |d: f64, lim: f64| {
        if d >= lim * (1.0 - 1e-9) {
            1.0
        } else if d <= -lim * (1.0 - 1e-9) {
            -1.0
        } else {
            0.0
        }
    };
    if let Some(c) = &model.xy_cylinder {
        let u = Vector3::new(act.xy[0].stroke, act.xy[1].stroke, 0.0);
        blade.offset += u; // eq. 4.45: δ₀ + u_h
        xy_cw.offset -= u; // eq. 4.48: δ₀ − u_h
        let ud = Vector3::new(c.damper_piston_rate(act.xy[0].velocity), c.damper_piston_rate(act.xy[1].velocity), 0.0);
        blade.offset_rate += ud;
        xy_cw.offset_rate -= ud;
        for i in 0..2 {
            blade.end_stop[i] = stop(act.xy[i].stroke, c.stroke_limit);
            xy_cw.end_stop[i] = -blade.end_stop[i];
        }
    }
    if let Some(c) = &model.cog_cylinder {
        let st = stop(act.cog.stroke, c.stroke_limit);
        let rate = c.damper_piston_rate(act.cog.velocity);
        if model.cog_moves_blade {
            blade.offset.y += act.cog.stroke;
            blade.offset_rate.y += rate;
            blade.end_stop[1] = st;
        } else {
            cog_cw.offset.y += act.cog.stroke;
            cog_cw.offset_rate.y += rate;
            cog_cw.end_stop[1] = st;
        }
    }
    if model.swivel.is_some() {
        blade.angle_z += act.swivel.motor_angle; // eq. 4.42: u_qc = (0, 0, θ_m)
        blade.rate_z = act.swivel.motor_rate;
    }
    (blade, xy_cw, cog_cw)
}

/// The full generalised force f(x, u) including the velocity-product terms of the body-axes equations
/// (−m ω×v, −ω×Iω), for the tugger law `law` and fault state `faults`.
pub fn forces(
    model: &PlantModel,
    m: &Mechanics,
    act: &ActuatorState,
    env: &Environment,
    law: TuggerLaw,
    faults: &FaultState,
    gen: &mut VecN,
) -> Report {
    gen.fill(0.0);
    let kin = Kinematics::new(m);
    let mut rep = Report::default();
    // Crane tip equivalent spring (eq. 4.15) about its nominal pose, carrying its static preload.
    let dx = m.position[CRANE] - model.crane_nominal;
    for k in 0..6 {
        let x = if k < 3 { dx[k] } else { m.crane_angles[k - 3] };
        gen[k] = model.crane_preload[k] - model.crane_stiffness[k] * x - model.crane_damping[k] * m.velocity[k];
    }
    rep.hoist = model.hoist.apply(m, &kin, gen);
    rep.tugger = model.tuggers.apply(m, &kin, law, faults.tugger_cut, gen);
    gravity::apply(&model.bodies, model.gravity, &kin, gen);
    let (rb, rxy, rcog) = rests(model, act);
    rep.blade = model.joint_blade.apply(m, &kin, &rb, false, gen);
    if let Some(j) = &model.joint_xy_cw {
        rep.xy_cw = j.apply(m, &kin, &rxy, false, gen);
    }
    if let Some(j) = &model.joint_cog_cw {
        rep.cog_cw = j.apply(m, &kin, &rcog, false, gen);
    }
    let carrier = model.actuator_body; // LB frame (HMC) or yoke (AM3, AM4): issue #13 item 5
    if let Some(g) = &model.gyroscope {
        // eq. 4.65 about x, and −ω × h of the precessed pair (issue #13 item 6)
        rep.gyro_moment_body = g.body_moment(&act.gyro, &m.ang(carrier));
        rep.gyro_moment = rep.gyro_moment_body.x;
        add_block(gen, 6 * carrier + 3, &rep.gyro_moment_body);
    }
    if model.vanes.is_some() {
        gen[6 * carrier + 5] -= act.vane.torque; // gearbox reaction on the yoke (the vane turns against it)
                                                 // The wind node gives the vane wrench about the LB COG (`VaneLoads`): move it to the carrier's COG.
        let lever = m.position[LB] - m.position[carrier];
        let rt = kin.rot[carrier].transpose();
        add_block(gen, 6 * carrier, &(rt * env.vane_force));
        add_block(gen, 6 * carrier + 3, &(rt * (env.vane_moment + lever.cross(&env.vane_force))));
    }
    let rt = kin.rot[BLADE].transpose();
    add_block(gen, 6 * BLADE, &(rt * env.wind_force));
    add_block(gen, 6 * BLADE + 3, &(rt * env.wind_moment));
    for b in 1..NBODY {
        if !model.bodies.active[b] {
            for k in 0..6 {
                gen[6 * b + k] = 0.0;
            }
            continue;
        }
        let v = m.lin(b);
        let w = m.ang(b);
        let iw = model.bodies.inertia[b].component_mul(&w);
        add_block(gen, 6 * b, &(-(w.cross(&v)) * model.bodies.mass[b]));
        add_block(gen, 6 * b + 3, &(-(w.cross(&iw))));
    }
    rep
}

/// Only the stiff joint axes (for the implicit operator's Jacobian).
pub fn stiff_forces(model: &PlantModel, m: &Mechanics, gen: &mut VecN) {
    gen.fill(0.0);
    let kin = Kinematics::new(m);
    let r = Rest::default();
    model.joint_blade.apply(m, &kin, &r, true, gen);
    if let Some(j) = &model.joint_xy_cw {
        j.apply(m, &kin, &r, true, gen);
    }
    if let Some(j) = &model.joint_cog_cw {
        j.apply(m, &kin, &r, true, gen);
    }
}

/// x ← x ⊕ dx: crane position/angles += dx; rigid bodies p += R·dx_lin, q ← q·exp(dx_ang) (body axes).
pub fn retract(model: &PlantModel, m: &mut Mechanics, dx: &VecN) {
    for k in 0..3 {
        m.position[CRANE][k] += dx[k];
        m.crane_angles[k] += dx[3 + k];
    }
    for b in 1..NBODY {
        if !model.bodies.active[b] {
            continue;
        }
        let dl = Vector3::new(dx[6 * b], dx[6 * b + 1], dx[6 * b + 2]);
        let da = Vector3::new(dx[6 * b + 3], dx[6 * b + 4], dx[6 * b + 5]);
        m.attitude[b] =
            UnitQuaternion::new_normalize((m.attitude[b] * UnitQuaternion::from_scaled_axis(da)).into_inner());
        m.position[b] += m.attitude[b] * dl;
    }
}

fn relative_offsets(m: &Mechanics) -> [Vector3<f64>; NBODY] {
    std::array::from_fn(|b| m.attitude[LB].inverse() * (m.position[b] - m.position[LB]))
}

fn relative_rotations(m: &Mechanics) -> [UnitQuaternion<f64>; NBODY] {
    std::array::from_fn(
        |b| if b == CRANE { UnitQuaternion::identity() } else { m.attitude[LB].inverse() * m.attitude[b] },
    )
}

/// Build the implicit operator at pose `m` (numerical Jacobian of the stiff axes, central differences).
pub fn build_implicit(model: &PlantModel, m: &Mechanics, rebuilds: u64) -> Result<ImplicitOperator, PlantError> {
    let h = model.step.plant_step;
    let mut k = MatN::zeros();
    let mut d = MatN::zeros();
    let mut fp = VecN::zeros();
    let mut fm = VecN::zeros();
    let eps = 1e-6;
    let mut base = m.clone();
    base.velocity = VecN::zeros();
    for j in 0..NDOF {
        let mut dx = VecN::zeros();
        dx[j] = eps;
        let mut mp = base.clone();
        retract(model, &mut mp, &dx);
        stiff_forces(model, &mp, &mut fp);
        let mut mm = base.clone();
        retract(model, &mut mm, &(-dx));
        stiff_forces(model, &mm, &mut fm);
        k.set_column(j, &(-(fp - fm) / (2.0 * eps)));
        // velocity Jacobian: the joint loads are linear in the velocities.
        let mut vp = base.clone();
        vp.velocity[j] = 1e-3;
        stiff_forces(model, &vp, &mut fp);
        let mut vm = base.clone();
        vm.velocity[j] = -1e-3;
        stiff_forces(model, &vm, &mut fm);
        d.set_column(j, &(-(fp - fm) / 2e-3));
    }
    let mut w = MatN::from_diagonal(&model.mass_diagonal) + d * h + k * (h * h);
    // Inactive bodies and the DOFs the planar restriction locks leave the system (identity rows/columns):
    // the free DOFs solve the reduced system, the locked ones are held at rest after the update.
    for i in 6..NDOF {
        if !model.bodies.active[i / 6] || model.locked[i] {
            w.row_mut(i).fill(0.0);
            w.column_mut(i).fill(0.0);
            w[(i, i)] = 1.0;
        }
    }
    let winv =
        w.try_inverse().ok_or_else(|| PlantError::Numerics("implicit operator M + hD + h²K is singular".into()))?;
    let hi = (1..NBODY).filter(|&b| model.bodies.active[b]).map(|b| 6 * b + 6).max().unwrap_or(12);
    Ok(ImplicitOperator {
        a: winv * h,
        k,
        hi,
        reference: relative_rotations(m),
        reference_offset: relative_offsets(m),
        rebuilds,
    })
}

/// Initial state at the equilibrium pose `mech`.
pub fn initial_state(model: &PlantModel, mech: Mechanics) -> Result<PlantState, PlantError> {
    let implicit = build_implicit(model, &mech, 0)?;
    let mut act = ActuatorState::default();
    if let Some(g) = &model.gyroscope {
        act.gyro.spin_momentum = g.spin_momentum;
    }
    let faults = FaultState::default();
    let mut gen = VecN::zeros();
    let report = forces(model, &mech, &act, &Environment::default(), TuggerLaw::Elastic, &faults, &mut gen);
    let mut s = PlantState {
        step: 0,
        substep: 0,
        time: 0.0,
        mech,
        act,
        report,
        flags: ExchangeFlags { safe_state: false, ..Default::default() },
        faults,
        sensors: SensorState::new(&model.scenario),
        measurement: Measurement::default(),
        implicit,
        // A moving hub starts at its nominal position, at rest (state 0, as on the bus: docs/scenario.md
        // `[hub]`); `PlantModel::initial_state_with_hub` starts it elsewhere (old in-process recordings).
        hub: (model.scenario.hub.source != hmc_messages::scenario::HubSource::None).then(HubState::default),
    };
    crate::sensors::update(model, &mut s);
    Ok(s)
}

/// Set the held references of this exchange from the command (clamped) or the safe state.
fn set_references(model: &PlantModel, s: &mut PlantState, cmd: Option<&hmc_messages::Command>) {
    let mut clamped = false;
    let a = &mut s.act;
    match cmd {
        Some(c) => {
            if let Some(cy) = &model.xy_cylinder {
                for i in 0..2 {
                    let (r, k) = cy.clamp_reference(c.xy_table[i]);
                    a.xy[i].reference = r;
                    clamped |= k;
                }
            }
            if let Some(cy) = &model.cog_cylinder {
                let (r, k) = cy.clamp_reference(c.cog_shift);
                a.cog.reference = r;
                clamped |= k;
            }
            if let Some(g) = &model.gyroscope {
                let (r, k) = g.clamp_reference(c.gyro_rate);
                a.gyro.reference = r;
                clamped |= k;
            }
            if let Some(d) = &model.swivel {
                let (r, k) =
                    d.clamp_reference(if d.position_loop { c.power_swivel_angle } else { c.power_swivel_rate });
                a.swivel.reference = r;
                clamped |= k;
            }
            if let Some(d) = &model.vanes {
                let (r, k) = d.clamp_reference(c.wind_vane_angle);
                a.vane.reference = r;
                clamped |= k;
            }
            s.flags.safe_state = false;
        }
        None => {
            // Watchdog safe state: hold strokes and angles, stop the rotary drives (a position-loop swivel
            // holds its angle).
            for i in 0..2 {
                a.xy[i].reference = a.xy[i].stroke;
            }
            a.cog.reference = a.cog.stroke;
            a.gyro.reference = 0.0;
            a.swivel.reference = if model.swivel.is_some_and(|d| d.position_loop) { a.swivel.motor_angle } else { 0.0 };
            a.vane.reference = a.vane.motor_angle;
            s.flags.safe_state = true;
        }
    }
    s.flags.command_clamped = clamped;
}

/// u ← u + A·(f − h·K_s·u), exploiting the block structure (crane block diagonal, stiff coupling only
/// among the suspended bodies `6..hi`): about half the work of two dense 30×30 products, no allocation.
fn apply_implicit(op: &ImplicitOperator, mass: &VecN, h: f64, f: &mut VecN, u: &mut VecN) {
    let (lo, hi) = (6, op.hi);
    let ks = op.k.as_slice();
    let as_ = op.a.as_slice();
    for j in lo..hi {
        let uj = h * u[j];
        if uj != 0.0 {
            let col = &ks[j * NDOF + lo..j * NDOF + hi];
            for (fi, kij) in f.as_mut_slice()[lo..hi].iter_mut().zip(col) {
                *fi -= kij * uj;
            }
        }
    }
    for k in 0..6 {
        u[k] += h * f[k] / mass[k];
    }
    let mut du = [0.0; NDOF];
    for j in lo..hi {
        let gj = f[j];
        let col = &as_[j * NDOF + lo..j * NDOF + hi];
        for (d, aij) in du[lo..hi].iter_mut().zip(col) {
            *d += aij * gj;
        }
    }
    for i in lo..hi {
        u[i] += du[i];
    }
}

fn substep(model: &PlantModel, s: &mut PlantState, env: &Environment, gen: &mut VecN) {
    let h = model.step.plant_step;
    let rep = forces(model, &s.mech, &s.act, env, TuggerLaw::Elastic, &s.faults, gen);
    apply_implicit(&s.implicit, &model.mass_diagonal, h, gen, &mut s.mech.velocity);
    if model.planar {
        // The planar (3-DOF) models of chapter 4: out-of-plane velocities stay 0 (section 4.1.2).
        for (v, &l) in s.mech.velocity.iter_mut().zip(model.locked.iter()) {
            if l {
                *v = 0.0;
            }
        }
    }
    let dx = s.mech.velocity * h;
    retract(model, &mut s.mech, &dx);
    // Actuators (after the mechanics: Gauss–Seidel). Powers: this step's share of the exchange mean.
    let a = &mut s.act;
    let share = 1.0 / model.step.substeps as f64;
    if let Some(cy) = &model.xy_cylinder {
        for i in 0..2 {
            cy.advance(&mut a.xy[i], h);
            a.xy[i].force = rep.blade.force[i];
            a.xy[i].counterweight_force = rep.xy_cw.force[i];
            // Eq. 2.13 per cylinder: the blade side moves +u, the counterweight side −u (eq. 4.45, 4.48).
            a.power.xy[i] += share * rep.blade.force[i] * a.xy[i].velocity;
            a.power.xy_counterweight[i] -= share * rep.xy_cw.force[i] * a.xy[i].velocity;
            let lim = rep.blade.limited[i] || rep.xy_cw.limited[i];
            if rep.blade.limited[i] && !a.xy[i].stuck {
                // Relief valve: the piston yields to where the load equals the limit.
                let rate = rep.blade.rate[i] - cy.damper_piston_rate(a.xy[i].velocity);
                a.xy[i].stroke = cy.yield_stroke(rep.blade.deflection[i], rate, rep.blade.unclamped[i].signum());
            }
            let at_stroke = a.xy[i].stroke.abs() >= cy.stroke_limit * (1.0 - 1e-9);
            s.flags.force_limit |= lim;
            s.flags.stroke_limit |= at_stroke;
            a.xy[i].limited |= lim || at_stroke;
        }
    }
    if let Some(cy) = &model.cog_cylinder {
        cy.advance(&mut a.cog, h);
        let j = if model.cog_moves_blade { &rep.blade } else { &rep.cog_cw };
        a.cog.force = j.force[1];
        a.power.cog += share * j.force[1] * a.cog.velocity;
        if j.limited[1] && !a.cog.stuck {
            let rate = j.rate[1] - cy.damper_piston_rate(a.cog.velocity);
            a.cog.stroke = cy.yield_stroke(j.deflection[1], rate, j.unclamped[1].signum());
        }
        let at_stroke = a.cog.stroke.abs() >= cy.stroke_limit * (1.0 - 1e-9);
        s.flags.force_limit |= j.limited[1];
        s.flags.stroke_limit |= at_stroke;
        a.cog.limited |= j.limited[1] || at_stroke;
    }
    if let Some(g) = &model.gyroscope {
        if s.faults.spin_failed {
            a.gyro.spin_momentum *= (-h / model.scenario.faults.gyro_spin_down_time_constant).exp();
        }
        g.advance(&mut a.gyro, s.mech.velocity[6 * model.actuator_body + 3], h);
        a.power.gyro += share * g.power(&a.gyro);
    }
    if let Some(d) = &model.swivel {
        d.advance_drive(&mut a.swivel, h);
        a.swivel.torque = rep.blade.moment[2];
        a.power.swivel += share * a.swivel.torque * a.swivel.motor_rate;
    }
    if let Some(d) = &model.vanes {
        d.advance_vane(&mut a.vane, h);
        a.power.vanes += share * a.vane.torque * a.vane.motor_rate;
    }
    if model.slip_enabled && rep.blade.limited[5] {
        // Elastic–perfectly-plastic slip: move the rest angle so the joint moment equals ±m_slip.
        let j = &model.joint_blade;
        let sign = rep.blade.unclamped[5].signum();
        let rate = rep.blade.yaw_rate - if model.swivel.is_some() { a.swivel.motor_rate } else { 0.0 };
        let e_target = (-sign * model.slip_limit - j.damping[5] * rate) / j.stiffness[5];
        let rest_other = if model.swivel.is_some() { a.swivel.motor_angle } else { 0.0 };
        a.slip_angle = rep.blade.yaw - e_target - rest_other;
        s.flags.uqc_slipping = true;
    }
    s.report = rep;
    s.substep += 1;
}

/// Advance one exchange.
pub fn step_exchange(model: &PlantModel, s: &mut PlantState, inputs: &Inputs) -> Result<(), PlantError> {
    set_references(model, s, inputs.command.as_ref());
    s.flags.stroke_limit = false;
    s.flags.force_limit = false;
    s.flags.uqc_slipping = false;
    for c in s.act.xy.iter_mut() {
        c.limited = false;
    }
    s.act.cog.limited = false;
    s.act.power = Default::default();
    crate::faults::update(model, s);
    let env = Environment::from_wind(&inputs.wind);
    let mut gen = VecN::zeros();
    for _ in 0..model.step.substeps {
        substep(model, s, &env, &mut gen);
    }
    s.step += 1;
    s.time = s.step as f64 * model.step.exchange_interval;
    check_divergence(model, s)?;
    // Rebuild the implicit operator when a joint's relative rotation has drifted.
    let rel = relative_rotations(&s.mech);
    let drift = (2..NBODY)
        .filter(|&b| model.bodies.active[b])
        .map(|b| rel[b].angle_to(&s.implicit.reference[b]))
        .fold(0.0, f64::max);
    let off = relative_offsets(&s.mech);
    let shift = (2..NBODY)
        .filter(|&b| model.bodies.active[b])
        .map(|b| (off[b] - s.implicit.reference_offset[b]).norm())
        .fold(0.0, f64::max);
    if drift > model.step.refresh_angle || shift > model.step.refresh_offset {
        s.implicit = build_implicit(model, &s.mech, s.implicit.rebuilds + 1)?;
    }
    crate::sensors::update(model, s);
    Ok(())
}

fn check_divergence(model: &PlantModel, s: &PlantState) -> Result<(), PlantError> {
    let err = |detail: String| Err(PlantError::Diverged { step: s.step, time: s.time, detail });
    if let Some(i) = s.mech.velocity.iter().position(|v| !v.is_finite()) {
        return err(format!("velocity DOF {i} is not finite"));
    }
    let names = ["crane tip", "lower block", "blade", "XY counterweight", "COG counterweight"];
    let start = model.initial.as_ref().map(|i| i.mech.position);
    for b in 0..NBODY {
        let v = s.mech.lin(b).norm();
        let w = s.mech.ang(b).norm();
        if !s.mech.position[b].iter().all(|x| x.is_finite()) {
            return err(format!("{} position is not finite", names[b]));
        }
        if v > model.step.max_speed {
            return err(format!("{} speed {v:.3e} m/s > {} m/s (energy blow-up)", names[b], model.step.max_speed));
        }
        if w > model.step.max_rate {
            return err(format!("{} rotation rate {w:.3e} rad/s > {} rad/s", names[b], model.step.max_rate));
        }
        if let Some(p0) = start {
            let d = (s.mech.position[b] - p0[b]).norm();
            if d > model.step.max_excursion {
                return err(format!("{} moved {d:.1} m from its start", names[b]));
            }
        }
    }
    let a = &s.act;
    for (n, x) in [
        ("gyroscope angle", a.gyro.angle),
        ("gyroscope rate", a.gyro.rate),
        ("vane angle", a.vane.angle),
        ("xy stroke", a.xy[0].stroke + a.xy[1].stroke),
        ("cog stroke", a.cog.stroke),
    ] {
        if !x.is_finite() {
            return err(format!("{n} is not finite"));
        }
    }
    let _ = (CW_XY, CW_COG);
    Ok(())
}
