//! The published `hmc_messages::PlantState`: bodies in G, blade root and its errors (eq. 2.8–2.12),
//! actuators with power, line tensions, UQC moment against the slip limit (eq. 2.4), flags, measurement.

use hmc_messages::{
    Actuators, BladeRoot, Bodies, BodyState, CylinderState, GyroscopeState as GyroMsg, Lines, Measurement, PlantFlags,
    RotaryDriveState, Uqc, SCHEMA_VERSION,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::actuators::CylinderServo;
use crate::bodies::{matrix_to_euler, BLADE, CRANE, CW_COG, CW_XY, LB};
use crate::integrator::PlantState;
use crate::PlantModel;

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn body(model: &PlantModel, s: &PlantState, b: usize) -> BodyState {
    let m = &s.mech;
    if b == CRANE {
        let e = &m.crane_angles; // R = R3(γ)·R1(α)·R2(β) (eq. 5.5)
        let q = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), e[2])
            * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), e[0])
            * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), e[1]);
        return BodyState {
            position: arr(&m.position[CRANE]),
            euler: arr(&m.crane_angles),
            quaternion: [q.w, q.i, q.j, q.k],
            velocity: arr(&m.lin(CRANE)),
            angular_velocity: arr(&m.ang(CRANE)),
        };
    }
    // Inactive bodies ride with the lower block.
    let (src, offset) = if model.bodies.active[b] { (b, Vector3::zeros()) } else { (LB, model.body_offsets[b]) };
    let r: Matrix3<f64> = m.rotation(src);
    let q = m.attitude[src];
    let w = r * m.ang(src);
    let v = r * m.lin(src) + w.cross(&(r * offset));
    BodyState {
        position: arr(&(m.position[src] + r * offset)),
        euler: arr(&matrix_to_euler(&r)),
        quaternion: [q.w, q.i, q.j, q.k],
        velocity: arr(&v),
        angular_velocity: arr(&w),
    }
}

/// Root position and velocity in G.
pub fn root(model: &PlantModel, s: &PlantState) -> (Vector3<f64>, Vector3<f64>) {
    let m = &s.mech;
    let r = m.rotation(BLADE);
    let p = m.position[BLADE] + r * model.root_in_blade;
    let v = r * (m.lin(BLADE) + m.ang(BLADE).cross(&model.root_in_blade));
    (p, v)
}

/// The truth the sensors measure.
pub fn truth_measurement(model: &PlantModel, s: &PlantState) -> Measurement {
    let (p, v) = root(model, s);
    let r = s.mech.rotation(BLADE);
    let w = r * s.mech.ang(BLADE);
    let hub_error = s.hub.map(|h| arr(&(model.root_target + h.displacement - p)));
    let hub_velocity = s.hub.map(|h| arr(&h.velocity));
    Measurement {
        root_position: arr(&p),
        root_velocity: arr(&v),
        xy_strokes: [s.act.xy[0].stroke, s.act.xy[1].stroke],
        cog_shift_stroke: s.act.cog.stroke,
        gyro_angle: s.act.gyro.angle,
        gyro_rate: s.act.gyro.rate,
        blade_yaw: matrix_to_euler(&r)[2],
        blade_yaw_rate: w.z,
        hub_error,
        hub_velocity,
    }
}

fn cylinder(c: &CylinderServo, power: f64, counterweight_power: f64) -> CylinderState {
    CylinderState {
        stroke: c.stroke,
        reference: c.reference,
        velocity: c.velocity,
        force: c.force,
        counterweight_force: c.counterweight_force,
        power,
        counterweight_power,
        limited: c.limited,
    }
}

/// Build the message.
pub fn observe(model: &PlantModel, s: &PlantState) -> hmc_messages::PlantState {
    let (p, v) = root(model, s);
    // The hub (the root's target) moves when a hub source drives it (issue #20); the errors are against it.
    let target = model.root_target + s.hub.map_or_else(Vector3::zeros, |h| h.displacement);
    let e = target - p;
    let d = p - s.mech.position[BLADE];
    let angle_error = (-d.y / d.norm()).clamp(-1.0, 1.0).acos(); // eq. 2.11–2.12
    let a = &s.act;
    let gyro = match &model.gyroscope {
        Some(g) => GyroMsg {
            angle: a.gyro.angle,
            rate: a.gyro.rate,
            rate_reference: a.gyro.reference,
            moment: g.moment(&a.gyro),
            motor_torque: g.count * a.gyro.torque,
            power: a.power.gyro,
            spin_momentum: a.gyro.spin_momentum,
        },
        None => GyroMsg::default(),
    };
    // A drive's output angle and rate, its reference and torque; power: torque × motor rate, the exchange's mean.
    let drive = |present: bool, (angle, rate): (f64, f64), reference: f64, torque: f64, power: f64| {
        if present {
            RotaryDriveState { angle, rate, reference, torque, power }
        } else {
            RotaryDriveState::default()
        }
    };
    let sw = &a.swivel;
    let swivel =
        drive(model.swivel.is_some(), (sw.motor_angle, sw.motor_rate), sw.reference, sw.torque, a.power.swivel);
    let vn = &a.vane;
    let vanes = drive(model.vanes.is_some(), (vn.angle, vn.rate), vn.reference, vn.torque, a.power.vanes);
    let pw = &a.power;
    let xy = if model.xy_cylinder.is_some() {
        [0, 1].map(|i| cylinder(&a.xy[i], pw.xy[i], pw.xy_counterweight[i]))
    } else {
        Default::default()
    };
    let cog = if model.cog_cylinder.is_some() { cylinder(&a.cog, pw.cog, 0.0) } else { Default::default() };
    let total_power = xy[0].drawn_power()
        + xy[1].drawn_power()
        + cog.drawn_power()
        + gyro.power.abs()
        + swivel.power.abs()
        + vanes.power.abs();
    let uqc_moment = s.report.blade.moment;
    let tug = s.report.tugger;
    let tug_on = model.tuggers.enabled;
    let flags = PlantFlags {
        tugger_slack: [tug_on && tug[0] <= 0.0, tug_on && tug[1] <= 0.0],
        hoist_slack: s.report.hoist.iter().any(|t| *t <= 0.0),
        uqc_slip_exceeded: uqc_moment.z.abs() > model.slip_limit,
        uqc_slipping: s.flags.uqc_slipping,
        stroke_limit: s.flags.stroke_limit,
        force_limit: s.flags.force_limit,
        gyro_saturated: model.gyroscope.as_ref().is_some_and(|g| a.gyro.angle.abs() > g.saturation_angle),
        command_clamped: s.flags.command_clamped,
        safe_state: s.flags.safe_state,
        fault_active: s.faults.any() || s.flags.uqc_slipping || s.sensors.dropout,
        sensor_dropout: s.sensors.dropout,
    };
    hmc_messages::PlantState {
        schema_version: SCHEMA_VERSION,
        seq: s.step,
        step: s.step,
        sim_time: s.time,
        configuration: model.configuration.name().to_string(),
        bodies: Bodies {
            crane_tip: body(model, s, CRANE),
            lower_block: body(model, s, LB),
            blade: body(model, s, BLADE),
            xy_counterweight: body(model, s, CW_XY),
            cog_counterweight: body(model, s, CW_COG),
        },
        blade_root: BladeRoot {
            position: arr(&p),
            velocity: arr(&v),
            target: arr(&target),
            error: arr(&e),
            radial_error: (e.x * e.x + e.z * e.z).sqrt(), // eq. 2.8
            axial_error: e.y.abs(),                       // eq. 2.9
            angle_error,
            target_velocity: s.hub.map(|h| arr(&h.velocity)),
            target_displacement: s.hub.map(|h| arr(&h.displacement)),
        },
        actuators: Actuators {
            xy_table: xy,
            cog_shift: cog,
            gyroscope: gyro,
            power_swivel: swivel,
            wind_vanes: vanes,
            total_power,
        },
        lines: Lines { main_hoist: s.report.hoist, tuggers: tug },
        uqc: Uqc {
            moment: arr(&uqc_moment),
            slip_limit: model.slip_limit,
            slip_limit_suspended: model.slip_limit_suspended,
            slip_angle: a.slip_angle,
        },
        flags,
        measurement: s.measurement.clone(),
    }
}

/// Mechanical energy of the plant \[J\]: kinetic energy of all bodies, gravity, crane spring (with its
/// preload's potential), line stretch, joint deflections (½kx² per axis) and the gearbox/precession energy
/// of the drives. Without wind and actuator work it can only decrease (dissipation); used by tests and as a
/// divergence diagnostic. Absolute level is arbitrary (includes m·g·z): compare differences.
pub fn mechanical_energy(model: &PlantModel, s: &PlantState) -> f64 {
    use crate::couplings::Kinematics;
    let m = &s.mech;
    let kin = Kinematics::new(m);
    let mut e = 0.0;
    for k in 0..6 {
        e += 0.5 * model.mass_diagonal[k] * m.velocity[k] * m.velocity[k];
        let x = if k < 3 { m.position[CRANE][k] - model.crane_nominal[k] } else { m.crane_angles[k - 3] };
        e += 0.5 * model.crane_stiffness[k] * x * x - model.crane_preload[k] * x;
    }
    for b in 1..crate::bodies::NBODY {
        if !model.bodies.active[b] {
            continue;
        }
        let v = m.lin(b);
        let w = m.ang(b);
        e += 0.5 * model.bodies.mass[b] * v.norm_squared() + 0.5 * w.dot(&model.bodies.inertia[b].component_mul(&w));
        e += model.bodies.mass[b] * model.gravity * m.position[b].z;
    }
    for i in 0..2 {
        let d = model.hoist.length(m, &kin, i) - model.hoist.rest_length[i];
        if d > 0.0 {
            e += 0.5 * model.hoist.stiffness * d * d;
        }
        if model.tuggers.enabled && !s.faults.tugger_cut[i] {
            let d = model.tuggers.length(m, &kin, i) - model.tuggers.rest_length[i];
            if d > 0.0 {
                e += 0.5 * model.tuggers.stiffness * d * d;
            }
        }
    }
    let (rb, rxy, rcog) = crate::integrator::rests(model, &s.act);
    let joints =
        [(Some(&model.joint_blade), rb), (model.joint_xy_cw.as_ref(), rxy), (model.joint_cog_cw.as_ref(), rcog)];
    for (j, rest) in joints {
        let Some(j) = j else { continue };
        let ra = kin.rot[j.a].transpose();
        let d = ra * (m.position[j.b] - m.position[j.a]) - j.offset - rest.offset;
        let rr = crate::bodies::rot_z(rest.angle_z).transpose() * ra * kin.rot[j.b];
        let th = crate::bodies::small_rotation(&rr);
        for i in 0..3 {
            e += 0.5 * j.stiffness[i] * d[i] * d[i] + 0.5 * j.stiffness[3 + i] * th[i] * th[i];
        }
    }
    if let Some(g) = &model.gyroscope {
        let a = &s.act.gyro;
        e += g.count
            * (0.5 * g.precession_inertia * a.rate * a.rate + 0.5 * g.stiffness * (a.motor_angle - a.angle).powi(2));
    }
    if let Some(v) = &model.vanes {
        let a = &s.act.vane;
        e += 0.5 * v.inertia * a.rate * a.rate + 0.5 * v.stiffness * (a.motor_angle - a.angle).powi(2);
    }
    e
}
