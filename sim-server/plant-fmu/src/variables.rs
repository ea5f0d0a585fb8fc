//! The FMU's variables: value reference, name, unit, and where each one lives in the contract's payloads.
//!
//! Inputs write a field of `controller/command` ([`Command`]); outputs read a field of `plant/state`
//! ([`PlantState`]) or of the `wind/loads` computed from that state ([`WindLoads`]). Units and frames are the
//! contract's (docs/messages.md): SI, global frame G unless the description says H (hook frame).
//! The value reference of a variable is its index in [`variables`]; 0 is the independent variable `time`.

use std::sync::OnceLock;

use hmc_messages::{Command, PlantState, WindLoads};

/// How a variable is read or written.
#[derive(Clone, Copy)]
pub enum Role {
    /// The independent variable (simulation time) \[s\].
    Independent,
    /// An input: the command field it sets. Start value 0 (neutral), continuous, held over each exchange.
    Input(fn(&mut Command) -> &mut f64),
    /// An output: computed from the plant state after the last step and the wind loads on that state.
    Output(fn(&PlantState, &WindLoads) -> f64),
}

/// One FMU variable (FMI 3.0 `<Float64>`).
#[derive(Clone, Copy)]
pub struct Variable {
    /// Value reference (= index in [`variables`]).
    pub vr: u32,
    /// Variable name (flat naming).
    pub name: &'static str,
    /// Unit name (declared in `<UnitDefinitions>`, see [`UNITS`]).
    pub unit: &'static str,
    /// The payload field it maps to, for the description.
    pub description: &'static str,
    /// Input, output or time.
    pub role: Role,
}

/// Units used by the variables and their SI base-unit exponents `(kg, m, s, rad)`.
pub const UNITS: [(&str, [i32; 4]); 8] = [
    ("s", [0, 0, 1, 0]),
    ("m", [0, 1, 0, 0]),
    ("m/s", [0, 1, -1, 0]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("N", [1, 1, -2, 0]),
    ("N.m", [1, 2, -2, 0]),
    ("W", [1, 2, -3, 0]),
];

macro_rules! input {
    ($name:literal, $unit:literal, $desc:literal, $c:ident => $field:expr) => {
        ($name, $unit, $desc, Role::Input(|$c: &mut Command| &mut $field))
    };
}

macro_rules! output {
    ($name:literal, $unit:literal, $desc:literal, wind $l:ident => $value:expr) => {
        ($name, $unit, $desc, Role::Output(|_: &PlantState, $l: &WindLoads| $value))
    };
    ($name:literal, $unit:literal, $desc:literal, $s:ident => $value:expr) => {
        ($name, $unit, $desc, Role::Output(|$s: &PlantState, _: &WindLoads| $value))
    };
}

type Entry = (&'static str, &'static str, &'static str, Role);

fn table() -> Vec<Entry> {
    vec![
        ("time", "s", "simulation time t = start time + k * run.exchange_interval", Role::Independent),
        // Inputs: controller/command.
        input!("xy_table_x_ref", "m", "Command.xy_table[0]: XY-table cylinder stroke reference along x^h", c => c.xy_table[0]),
        input!("xy_table_y_ref", "m", "Command.xy_table[1]: XY-table cylinder stroke reference along y^h", c => c.xy_table[1]),
        input!("gyro_rate_ref", "rad/s", "Command.gyro_rate: gyroscope precession-rate reference", c => c.gyro_rate),
        input!("cog_shift_ref", "m", "Command.cog_shift: COG-shifting counterweight position reference along y^h", c => c.cog_shift),
        input!("power_swivel_angle_ref", "rad", "Command.power_swivel_angle: power-swivel motor angle reference about z^h (plant.power_swivel.inner_loop = position)", c => c.power_swivel_angle),
        input!("power_swivel_rate_ref", "rad/s", "Command.power_swivel_rate: power-swivel rate reference about z^h (plant.power_swivel.inner_loop = speed)", c => c.power_swivel_rate),
        input!("wind_vane_angle_ref", "rad", "Command.wind_vane_angle: wind-vane angle reference about z^h", c => c.wind_vane_angle),
        // Outputs: plant/state, the truth.
        output!("root_position_x", "m", "PlantState.blade_root.position[0]: blade-root position in G", s => s.blade_root.position[0]),
        output!("root_position_y", "m", "PlantState.blade_root.position[1]", s => s.blade_root.position[1]),
        output!("root_position_z", "m", "PlantState.blade_root.position[2]", s => s.blade_root.position[2]),
        output!("root_velocity_x", "m/s", "PlantState.blade_root.velocity[0]: blade-root velocity in G", s => s.blade_root.velocity[0]),
        output!("root_velocity_y", "m/s", "PlantState.blade_root.velocity[1]", s => s.blade_root.velocity[1]),
        output!("root_velocity_z", "m/s", "PlantState.blade_root.velocity[2]", s => s.blade_root.velocity[2]),
        output!("target_x", "m", "PlantState.blade_root.target[0]: hub (target) position in G", s => s.blade_root.target[0]),
        output!("target_y", "m", "PlantState.blade_root.target[1]", s => s.blade_root.target[1]),
        output!("target_z", "m", "PlantState.blade_root.target[2]", s => s.blade_root.target[2]),
        output!("root_error_x", "m", "PlantState.blade_root.error[0]: e1 = p_hub - p_root in G", s => s.blade_root.error[0]),
        output!("root_error_y", "m", "PlantState.blade_root.error[1]", s => s.blade_root.error[1]),
        output!("root_error_z", "m", "PlantState.blade_root.error[2]", s => s.blade_root.error[2]),
        output!("radial_error", "m", "PlantState.blade_root.radial_error: e_rad (eq. 2.8)", s => s.blade_root.radial_error),
        output!("axial_error", "m", "PlantState.blade_root.axial_error: e_ax (eq. 2.9)", s => s.blade_root.axial_error),
        output!("angle_error", "rad", "PlantState.blade_root.angle_error: blade angle error (eq. 2.11-2.12)", s => s.blade_root.angle_error),
        output!("blade_x", "m", "PlantState.bodies.blade.position[0]: blade+yoke COG in G", s => s.bodies.blade.position[0]),
        output!("blade_y", "m", "PlantState.bodies.blade.position[1]", s => s.bodies.blade.position[1]),
        output!("blade_z", "m", "PlantState.bodies.blade.position[2]", s => s.bodies.blade.position[2]),
        output!("blade_roll", "rad", "PlantState.bodies.blade.euler[0]: blade roll (eq. 5.5)", s => s.bodies.blade.euler[0]),
        output!("blade_pitch", "rad", "PlantState.bodies.blade.euler[1]: blade pitch", s => s.bodies.blade.euler[1]),
        output!("blade_yaw", "rad", "PlantState.bodies.blade.euler[2]: blade yaw", s => s.bodies.blade.euler[2]),
        output!("xy_stroke_x", "m", "PlantState.actuators.xy_table[0].stroke: XY-table stroke along x^h", s => s.actuators.xy_table[0].stroke),
        output!("xy_stroke_y", "m", "PlantState.actuators.xy_table[1].stroke: XY-table stroke along y^h", s => s.actuators.xy_table[1].stroke),
        output!("xy_force_x", "N", "PlantState.actuators.xy_table[0].force", s => s.actuators.xy_table[0].force),
        output!("xy_force_y", "N", "PlantState.actuators.xy_table[1].force", s => s.actuators.xy_table[1].force),
        output!("cog_shift_stroke", "m", "PlantState.actuators.cog_shift.stroke", s => s.actuators.cog_shift.stroke),
        output!("cog_shift_force", "N", "PlantState.actuators.cog_shift.force", s => s.actuators.cog_shift.force),
        output!("gyro_angle", "rad", "PlantState.actuators.gyroscope.angle: precession angle", s => s.actuators.gyroscope.angle),
        output!("gyro_rate", "rad/s", "PlantState.actuators.gyroscope.rate: precession rate", s => s.actuators.gyroscope.rate),
        output!("gyro_moment", "N.m", "PlantState.actuators.gyroscope.moment: gyroscopic moment about x^h", s => s.actuators.gyroscope.moment),
        output!("gyro_motor_torque", "N.m", "PlantState.actuators.gyroscope.motor_torque", s => s.actuators.gyroscope.motor_torque),
        output!("power_swivel_angle", "rad", "PlantState.actuators.power_swivel.angle", s => s.actuators.power_swivel.angle),
        output!("power_swivel_torque", "N.m", "PlantState.actuators.power_swivel.torque", s => s.actuators.power_swivel.torque),
        output!("wind_vane_angle", "rad", "PlantState.actuators.wind_vanes.angle", s => s.actuators.wind_vanes.angle),
        output!("total_power", "W", "PlantState.actuators.total_power: sum of |power| over all actuators", s => s.actuators.total_power),
        output!("hoist_tension_pos_y", "N", "PlantState.lines.main_hoist[0]: main-hoist bundle, +y side", s => s.lines.main_hoist[0]),
        output!("hoist_tension_neg_y", "N", "PlantState.lines.main_hoist[1]: main-hoist bundle, -y side", s => s.lines.main_hoist[1]),
        output!("tugger_tension_pos_y", "N", "PlantState.lines.tuggers[0]: tugger line, +y side", s => s.lines.tuggers[0]),
        output!("tugger_tension_neg_y", "N", "PlantState.lines.tuggers[1]: tugger line, -y side", s => s.lines.tuggers[1]),
        output!("uqc_moment_x", "N.m", "PlantState.uqc.moment[0]: UQC moment about x^h", s => s.uqc.moment[0]),
        output!("uqc_moment_y", "N.m", "PlantState.uqc.moment[1]: UQC moment about y^h", s => s.uqc.moment[1]),
        output!("uqc_moment_z", "N.m", "PlantState.uqc.moment[2]: UQC moment about z^h", s => s.uqc.moment[2]),
        output!("uqc_slip_limit", "N.m", "PlantState.uqc.slip_limit (eq. 2.4)", s => s.uqc.slip_limit),
        // Outputs: plant/state, what the sensors report (what a controller should read).
        output!("measured_root_position_x", "m", "PlantState.measurement.root_position[0]", s => s.measurement.root_position[0]),
        output!("measured_root_position_y", "m", "PlantState.measurement.root_position[1]", s => s.measurement.root_position[1]),
        output!("measured_root_position_z", "m", "PlantState.measurement.root_position[2]", s => s.measurement.root_position[2]),
        output!("measured_root_velocity_x", "m/s", "PlantState.measurement.root_velocity[0]", s => s.measurement.root_velocity[0]),
        output!("measured_root_velocity_y", "m/s", "PlantState.measurement.root_velocity[1]", s => s.measurement.root_velocity[1]),
        output!("measured_root_velocity_z", "m/s", "PlantState.measurement.root_velocity[2]", s => s.measurement.root_velocity[2]),
        output!("measured_xy_stroke_x", "m", "PlantState.measurement.xy_strokes[0]", s => s.measurement.xy_strokes[0]),
        output!("measured_xy_stroke_y", "m", "PlantState.measurement.xy_strokes[1]", s => s.measurement.xy_strokes[1]),
        output!("measured_cog_shift_stroke", "m", "PlantState.measurement.cog_shift_stroke", s => s.measurement.cog_shift_stroke),
        output!("measured_gyro_angle", "rad", "PlantState.measurement.gyro_angle", s => s.measurement.gyro_angle),
        output!("measured_gyro_rate", "rad/s", "PlantState.measurement.gyro_rate", s => s.measurement.gyro_rate),
        output!("measured_blade_yaw", "rad", "PlantState.measurement.blade_yaw", s => s.measurement.blade_yaw),
        output!("measured_blade_yaw_rate", "rad/s", "PlantState.measurement.blade_yaw_rate", s => s.measurement.blade_yaw_rate),
        // Outputs: wind/loads on the current state (applied over the next step).
        output!("hub_wind_x", "m/s", "WindLoads.hub_wind[0]: undisturbed wind at the blade COG in G", wind l => l.hub_wind[0]),
        output!("hub_wind_y", "m/s", "WindLoads.hub_wind[1]", wind l => l.hub_wind[1]),
        output!("hub_wind_z", "m/s", "WindLoads.hub_wind[2]", wind l => l.hub_wind[2]),
        output!("aero_force_x", "N", "WindLoads.force[0]: aerodynamic force on the blade in G", wind l => l.force[0]),
        output!("aero_force_y", "N", "WindLoads.force[1]", wind l => l.force[1]),
        output!("aero_force_z", "N", "WindLoads.force[2]", wind l => l.force[2]),
        output!("aero_moment_x", "N.m", "WindLoads.moment[0]: aerodynamic moment about the blade+yoke COG in G", wind l => l.moment[0]),
        output!("aero_moment_y", "N.m", "WindLoads.moment[1]", wind l => l.moment[1]),
        output!("aero_moment_z", "N.m", "WindLoads.moment[2]", wind l => l.moment[2]),
    ]
}

/// Every variable, value reference = index.
pub fn variables() -> &'static [Variable] {
    static VARS: OnceLock<Vec<Variable>> = OnceLock::new();
    VARS.get_or_init(|| {
        table()
            .into_iter()
            .enumerate()
            .map(|(i, (name, unit, description, role))| Variable { vr: i as u32, name, unit, description, role })
            .collect()
    })
}

/// The variable with value reference `vr`.
pub fn by_vr(vr: u32) -> Option<&'static Variable> {
    variables().get(vr as usize)
}

/// The variable named `name`.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    variables().iter().find(|v| v.name == name)
}

/// The inputs, in value-reference order.
pub fn inputs() -> impl Iterator<Item = &'static Variable> {
    variables().iter().filter(|v| matches!(v.role, Role::Input(_)))
}

/// The outputs, in value-reference order.
pub fn outputs() -> impl Iterator<Item = &'static Variable> {
    variables().iter().filter(|v| matches!(v.role, Role::Output(_)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_units_declared_and_time_is_vr_0() {
        let vars = variables();
        assert!(matches!(vars[0].role, Role::Independent));
        let mut names: Vec<_> = vars.iter().map(|v| v.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), vars.len(), "duplicate variable name");
        for v in vars {
            assert!(UNITS.iter().any(|(u, _)| *u == v.unit), "{}: unit {} not declared", v.name, v.unit);
            assert_eq!(by_vr(v.vr).map(|w| w.name), Some(v.name));
        }
        assert_eq!(inputs().count(), 7);
    }

    #[test]
    fn every_input_writes_its_own_command_field() {
        for (i, v) in inputs().enumerate() {
            let Role::Input(f) = v.role else { unreachable!() };
            let mut c = Command::default();
            *f(&mut c) = 1.0 + i as f64;
            let fields = [
                c.xy_table[0],
                c.xy_table[1],
                c.gyro_rate,
                c.cog_shift,
                c.power_swivel_angle,
                c.power_swivel_rate,
                c.wind_vane_angle,
            ];
            assert_eq!(fields.iter().filter(|x| **x != 0.0).count(), 1, "{}", v.name);
            assert_eq!(fields[i], 1.0 + i as f64, "{} writes the field its description names", v.name);
        }
    }
}
