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

/// The inputs, one line per field of [`Command`]: `field, "unit", "what";` gives the input `<field>_ref`,
/// `field[axis index, …], "unit", "what";` one input `<field>_<axis>_ref` per component.
macro_rules! inputs {
    ($t:ident, $c:ident { $($field:ident $([$($axis:ident $k:literal),+])?, $unit:literal, $what:literal;)+ }) => {
        $(inputs!(@line $t, $c, $field, [$($($axis $k),+)?], $unit, $what);)+
    };
    (@line $t:ident, $c:ident, $field:ident, [], $unit:literal, $what:literal) => {
        $t.push((
            concat!(stringify!($field), "_ref"),
            $unit,
            concat!("Command.", stringify!($field), ": ", $what),
            Role::Input(|$c: &mut Command| &mut $c.$field),
        ));
    };
    (@line $t:ident, $c:ident, $field:ident, [$($axis:ident $k:literal),+], $unit:literal, $what:literal) => {
        $($t.push((
            concat!(stringify!($field), "_", stringify!($axis), "_ref"),
            $unit,
            concat!("Command.", stringify!($field), "[", $k, "]: ", $what),
            Role::Input(|$c: &mut Command| &mut $c.$field[$k]),
        ));)+
    };
}

/// The outputs read from one payload: `state s => "PlantState"` reads the plant state, `wind l => "WindLoads"`
/// the wind loads. One line per field, by its path in the payload: `"name" = a.b, "unit", "what";` for a
/// scalar; `"prefix" = a.b[axis index, …], "unit", "what";` for the components of a vector, and
/// `"prefix" = a.b[axis index, …].c, …` for a field of each element of an array, the output
/// `<prefix>_<axis>` for each component. The description is the path, then what it is.
macro_rules! outputs {
    ($t:ident, $src:ident $s:ident => $payload:literal {
        $($name:literal = $($field:ident).+ $([$($axis:ident $k:literal),+] $(.$sub:ident)*)?,
            $unit:literal, $what:literal;)+
    }) => {
        $(outputs!(@line $t, $src $s, $payload, $name, ($($field).+), [$($($axis $k),+)?], ($($($sub)*)?), $unit, $what);)+
    };
    (@line $t:ident, $src:ident $s:ident, $payload:literal, $name:literal, ($($field:ident).+), [], (),
        $unit:literal, $what:literal) => {
        $t.push((
            $name,
            $unit,
            concat!($payload, $(".", stringify!($field),)+ ": ", $what),
            Role::Output(outputs!(@read $src $s => $s$(.$field)+)),
        ));
    };
    (@line $t:ident, $src:ident $s:ident, $payload:literal, $name:literal, $path:tt, [$($axis:ident $k:literal),+],
        $sub:tt, $unit:literal, $what:literal) => {
        $($t.push((
            concat!($name, "_", stringify!($axis)),
            $unit,
            outputs!(@describe $payload, $path, $k, $sub, $what),
            Role::Output(outputs!(@component $src $s, $path, $k, $sub)),
        ));)+
    };
    (@describe $payload:literal, ($($field:ident).+), $k:literal, ($($sub:ident)*), $what:literal) => {
        concat!($payload, $(".", stringify!($field),)+ "[", $k, "]", $(".", stringify!($sub),)* ": ", $what)
    };
    (@component $src:ident $s:ident, ($($field:ident).+), $k:literal, ($($sub:ident)*)) => {
        outputs!(@read $src $s => $s$(.$field)+[$k]$(.$sub)*)
    };
    (@read state $s:ident => $value:expr) => {
        |state: &PlantState, _: &WindLoads| {
            let $s = state;
            $value
        }
    };
    (@read wind $s:ident => $value:expr) => {
        |_: &PlantState, loads: &WindLoads| {
            let $s = loads;
            $value
        }
    };
}

type Entry = (&'static str, &'static str, &'static str, Role);

fn table() -> Vec<Entry> {
    let mut t: Vec<Entry> =
        vec![("time", "s", "simulation time t = start time + k * run.exchange_interval", Role::Independent)];
    inputs!(t, c {
        xy_table[x 0, y 1], "m", "XY-table cylinder stroke reference along x^h (0), y^h (1)";
        gyro_rate, "rad/s", "gyroscope precession-rate reference";
        cog_shift, "m", "COG-shifting counterweight position reference along y^h";
        power_swivel_angle, "rad", "power-swivel motor angle reference about z^h (plant.power_swivel.inner_loop = position)";
        power_swivel_rate, "rad/s", "power-swivel rate reference about z^h (plant.power_swivel.inner_loop = speed)";
        wind_vane_angle, "rad", "wind-vane angle reference about z^h";
    });
    // Outputs: plant/state, the truth; then what the sensors report (what a controller should read).
    outputs!(t, state s => "PlantState" {
        "root_position" = blade_root.position[x 0, y 1, z 2], "m", "blade-root position in G";
        "root_velocity" = blade_root.velocity[x 0, y 1, z 2], "m/s", "blade-root velocity in G";
        "target" = blade_root.target[x 0, y 1, z 2], "m", "hub (target) position in G";
        "root_error" = blade_root.error[x 0, y 1, z 2], "m", "e1 = p_hub - p_root in G";
        "radial_error" = blade_root.radial_error, "m", "e_rad (eq. 2.8)";
        "axial_error" = blade_root.axial_error, "m", "e_ax (eq. 2.9)";
        "angle_error" = blade_root.angle_error, "rad", "blade angle error (eq. 2.11-2.12)";
        "blade" = bodies.blade.position[x 0, y 1, z 2], "m", "blade+yoke COG in G";
        "blade" = bodies.blade.euler[roll 0, pitch 1, yaw 2], "rad", "blade roll, pitch, yaw (eq. 5.5)";
        "xy_stroke" = actuators.xy_table[x 0, y 1].stroke, "m", "XY-table stroke along x^h (0), y^h (1)";
        "xy_force" = actuators.xy_table[x 0, y 1].force, "N", "XY-table cylinder force along x^h (0), y^h (1)";
        "cog_shift_stroke" = actuators.cog_shift.stroke, "m", "COG-shifting counterweight position along y^h";
        "cog_shift_force" = actuators.cog_shift.force, "N", "COG-shifting drive force";
        "gyro_angle" = actuators.gyroscope.angle, "rad", "precession angle";
        "gyro_rate" = actuators.gyroscope.rate, "rad/s", "precession rate";
        "gyro_moment" = actuators.gyroscope.moment, "N.m", "gyroscopic moment about x^h";
        "gyro_motor_torque" = actuators.gyroscope.motor_torque, "N.m", "precession motor torque";
        "power_swivel_angle" = actuators.power_swivel.angle, "rad", "power-swivel angle about z^h";
        "power_swivel_torque" = actuators.power_swivel.torque, "N.m", "power-swivel gearbox torque";
        "wind_vane_angle" = actuators.wind_vanes.angle, "rad", "wind-vane angle about z^h";
        "total_power" = actuators.total_power, "W", "sum of |power| over all actuators";
        "hoist_tension" = lines.main_hoist[pos_y 0, neg_y 1], "N", "main-hoist bundle tension, +y side (0), -y side (1)";
        "tugger_tension" = lines.tuggers[pos_y 0, neg_y 1], "N", "tugger line tension, +y side (0), -y side (1)";
        "uqc_moment" = uqc.moment[x 0, y 1, z 2], "N.m", "UQC moment about x^h, y^h, z^h";
        "uqc_slip_limit" = uqc.slip_limit, "N.m", "slip limit (eq. 2.4)";
        "measured_root_position" = measurement.root_position[x 0, y 1, z 2], "m", "measured blade-root position in G";
        "measured_root_velocity" = measurement.root_velocity[x 0, y 1, z 2], "m/s", "measured blade-root velocity in G";
        "measured_xy_stroke" = measurement.xy_strokes[x 0, y 1], "m", "measured XY-table strokes";
        "measured_cog_shift_stroke" = measurement.cog_shift_stroke, "m", "measured COG-shifting stroke";
        "measured_gyro_angle" = measurement.gyro_angle, "rad", "measured precession angle";
        "measured_gyro_rate" = measurement.gyro_rate, "rad/s", "measured precession rate";
        "measured_blade_yaw" = measurement.blade_yaw, "rad", "measured blade yaw";
        "measured_blade_yaw_rate" = measurement.blade_yaw_rate, "rad/s", "measured blade yaw rate";
    });
    // Outputs: wind/loads on the current state (applied over the next step).
    outputs!(t, wind l => "WindLoads" {
        "hub_wind" = hub_wind[x 0, y 1, z 2], "m/s", "undisturbed wind at the blade COG in G";
        "aero_force" = force[x 0, y 1, z 2], "N", "aerodynamic force on the blade in G";
        "aero_moment" = moment[x 0, y 1, z 2], "N.m", "aerodynamic moment about the blade+yoke COG in G";
    });
    t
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
    use serde::de::DeserializeOwned;
    use serde::Serialize;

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

    /// The JSON pointer of the payload field a description names: `PlantState.a.b[1].c: …` → `/a/b/1/c`.
    fn pointer(description: &str) -> String {
        let path = description.split(':').next().unwrap_or_default();
        let (_, fields) = path.split_once('.').unwrap_or_default();
        format!("/{}", fields.replace(['.', '['], "/").replace(']', ""))
    }

    /// The payload `T` with the field at `pointer` set to `value` and every other at its default.
    fn with_field<T: Default + Serialize + DeserializeOwned>(pointer: &str, value: f64) -> T {
        let mut json = serde_json::to_value(T::default()).unwrap();
        let field = json.pointer_mut(pointer).unwrap_or_else(|| panic!("no field {pointer}"));
        assert!(field.is_number(), "{pointer} is not a number");
        *field = value.into();
        serde_json::from_value(json).unwrap()
    }

    #[test]
    fn every_output_reads_the_field_its_description_names() {
        for v in outputs() {
            let Role::Output(read) = v.role else { unreachable!() };
            let value = 1.0 + f64::from(v.vr);
            let p = pointer(v.description);
            let got = if v.description.starts_with("WindLoads.") {
                read(&PlantState::default(), &with_field(&p, value))
            } else {
                assert!(v.description.starts_with("PlantState."), "{}: {}", v.name, v.description);
                read(&with_field(&p, value), &WindLoads::default())
            };
            assert_eq!(got, value, "{} reads {p}", v.name);
        }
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
