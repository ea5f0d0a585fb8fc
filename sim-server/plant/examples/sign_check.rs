//! Sanity check of the command signs in closed loop: baseline vs HMC with a proportional stand-in
//! controller under a gusty constant-direction wind force (not the study's controller; see hmc-control).
use hmc_messages::scenario::{plant::Configuration, Scenario};
use hmc_messages::*;
fn main() {
    for c in [Configuration::Baseline, Configuration::Hmc] {
        let mut sc = Scenario::default();
        sc.plant.configuration = c;
        sc.run.duration = 300.0;
        let model = hmc_plant::PlantModel::new(&sc).unwrap();
        let (mut erad, mut eax, mut gy, mut x, mut cog, mut pw, mut n) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0);
        hmc_plant::runner::run(
            &model,
            |s| {
                let t = s.sim_time;
                WindLoads {
                    schema_version: 1,
                    force: [50e3 + 20e3 * (0.31 * t).sin() + 8e3 * (1.3 * t).sin(), 3e3 * (0.5 * t).sin(), 4e3],
                    moment: [2e4 * (0.4 * t).sin(), 0.0, 3e4 + 2e4 * (0.23 * t).sin()],
                    ..Default::default()
                }
            },
            |s| {
                let m = &s.measurement;
                let e = [
                    s.blade_root.target[0] - m.root_position[0],
                    s.blade_root.target[1] - m.root_position[1],
                    s.blade_root.target[2] - m.root_position[2],
                ];
                Some(Command {
                    schema_version: 1,
                    controller_id: "p".into(),
                    xy_table: [1.0 * e[0] - 0.3 * m.root_velocity[0], 1.0 * e[1] - 0.3 * m.root_velocity[1]],
                    gyro_rate: -3.0 * e[2] + 1.0 * m.root_velocity[2],
                    cog_shift: m.cog_shift_stroke - 0.002 * m.gyro_angle,
                    ..Default::default()
                })
            },
            |s| {
                if s.sim_time > 100.0 {
                    erad = erad.max(s.blade_root.radial_error);
                    eax = eax.max(s.blade_root.axial_error);
                    gy = gy.max(s.actuators.gyroscope.angle.abs());
                    x = x.max(s.actuators.xy_table[0].stroke.abs());
                    cog = cog.max(s.actuators.cog_shift.stroke.abs());
                    pw += s.actuators.total_power;
                    n += 1.0;
                }
            },
        )
        .unwrap();
        println!("{c:?}: max e_rad {:.1} mm, e_ax {:.1} mm, gyro {:.1}°, |x stroke| {:.3} m, |cog| {:.3} m, mean power {:.1} kW", erad * 1e3, eax * 1e3, gy.to_degrees(), x, cog, pw / n / 1e3);
    }
}
