//! The HMC controller against the 6-DOF plant (hmc-plant) and the wind (hmc-wind), in-process, lockstep.
//! Short runs, and the 600 s, three-seed acceptance run (in-process it takes about a second per run;
//! `examples/closed_loop.rs` prints the same table into docs/RESULTS.md, `hmc run` gives it over Zenoh).

use hmc_messages::scenario::controller::ControllerKind;
use hmc_messages::scenario::plant::Configuration;
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;

struct Run {
    max_radial: f64,
    max_axial: f64,
    max_gyro: f64,
    max_xy_stroke: f64,
    max_cog_stroke: f64,
    clamped: u64,
}

fn run(s: &Scenario, skip: f64) -> Run {
    let model = hmc_plant::PlantModel::new(s).expect("plant");
    let field = hmc_wind::WindField::from_scenario(s).expect("wind field");
    let aero = hmc_wind::Aero::from_scenario(s).expect("aero");
    let mut controller = hmc_control::from_scenario(s).expect("controller");
    let mut r = Run { max_radial: 0.0, max_axial: 0.0, max_gyro: 0.0, max_xy_stroke: 0.0, max_cog_stroke: 0.0, clamped: 0 };
    let mut on_state = |st: &PlantState| {
        if st.sim_time >= skip {
            r.max_radial = r.max_radial.max(st.blade_root.radial_error);
            r.max_axial = r.max_axial.max(st.blade_root.axial_error);
            r.max_cog_stroke = r.max_cog_stroke.max(st.actuators.cog_shift.stroke.abs());
            r.clamped += st.flags.command_clamped as u64;
            r.max_gyro = r.max_gyro.max(st.actuators.gyroscope.angle.abs());
            for c in &st.actuators.xy_table {
                r.max_xy_stroke = r.max_xy_stroke.max(c.stroke.abs());
            }
        }
    };
    hmc_plant::runner::run(&model, |st| aero.loads(&field, st), |st| controller.update(st), &mut on_state).expect("run");
    r
}

fn pair(mut s: Scenario, skip: f64) -> (Run, Run) {
    let mut b = s.clone();
    b.plant.configuration = Configuration::Baseline;
    b.controller.kind = ControllerKind::Off;
    s.plant.configuration = Configuration::Hmc;
    s.controller.kind = ControllerKind::Hmc;
    (run(&b, skip), run(&s, skip))
}

#[test]
fn hmc_cuts_the_radial_root_error_in_turbulence() {
    // 120 s of the reference case (U = 15 m/s, TI = 0.18), seed 1. Measured: baseline 778 mm, HMC 138 mm
    // (82 %, the start-up included). The bound, two thirds, leaves room for plant/wind model changes while still failing a
    // controller that does not compensate (or one with a wrong sign, which makes things worse than baseline).
    let mut s = Scenario::default();
    s.run.duration = 120.0;
    s.run.seed = 1;
    let (base, hmc) = pair(s.clone(), 0.0);
    let reduction = 1.0 - hmc.max_radial / base.max_radial;
    println!("baseline {:.3} m, HMC {:.3} m: {:.1} %", base.max_radial, hmc.max_radial, reduction * 100.0);
    assert!(reduction > 2.0 / 3.0, "radial reduction {reduction}");
    // The angle guard keeps the gyroscopes out of saturation (85° acceptance, 90° physical).
    assert!(hmc.max_gyro < 85f64.to_radians(), "gyro {}°", hmc.max_gyro.to_degrees());
    // The controller never asks beyond the plant's stroke limit (the plant clamps anything beyond).
    assert!(hmc.max_xy_stroke <= s.plant.xy_table.stroke_limit + 1e-9);
}

#[test]
fn hmc_settles_in_steady_wind_without_a_limit_cycle() {
    // Steady 15 m/s: after the start transient (100 s) the root must stay within the 60 mm pin accuracy
    // (MODEL.md §7). Measured 8.3 mm over 100–300 s; with the study's T_i = 0.2 s in the XY loop this case
    // grows a yaw/x oscillation of metres (docs/controller-design.md §4), which this test guards against.
    let mut s = Scenario::default();
    s.run.duration = 300.0;
    s.wind.model = hmc_messages::scenario::wind::WindModel::Steady;
    let (_, hmc) = pair(s, 100.0);
    assert!(hmc.max_radial < 0.06, "max radial error after settling {:.3} m", hmc.max_radial);
    // The y loop tracks the load's ~11 s sway; with too little integral gain (session 1: K_p 2, T_i 2 s)
    // steady wind left a ±11 mm limit cycle in y. Measured now: well under 1 mm; bound 3 mm.
    assert!(hmc.max_axial < 0.003, "max axial error after settling {:.4} m", hmc.max_axial);
}

/// Issue 5's acceptance, in-process: 600 s of the reference case (U = 15 m/s, TI = 0.18), lockstep, seeds
/// 1–3, the study's window (the last 200 s, table 5.2): the HMC cuts the maximum radial root error by ≥ 80 %
/// and the maximum axial error by ≥ 90 % against the baseline on the same wind, the gyroscopes stay below
/// 85°, and the commands stay within the actuator limits the scenario declares (no clamping). Measured
/// (docs/RESULTS.md): 84.1 / 81.2 / 85.3 % radial, 93.1 / 93.7 / 92.2 % axial, gyro ≤ 81.6°. The bounds are the
/// issue's, not ours: this test fails if a change to plant, wind or controller loses the result.
#[test]
fn hmc_meets_the_reference_acceptance_on_three_seeds() {
    for seed in 1..=3 {
        let mut s = Scenario::default();
        s.run.seed = seed;
        let (base, hmc) = pair(s.clone(), 400.0);
        let radial = 1.0 - hmc.max_radial / base.max_radial;
        let axial = 1.0 - hmc.max_axial / base.max_axial;
        println!(
            "seed {seed}: radial {:.1} → {:.1} mm ({:.1} %), axial {:.1} → {:.1} mm ({:.1} %), gyro {:.1}°",
            base.max_radial * 1e3,
            hmc.max_radial * 1e3,
            radial * 100.0,
            base.max_axial * 1e3,
            hmc.max_axial * 1e3,
            axial * 100.0,
            hmc.max_gyro.to_degrees()
        );
        assert!(radial >= 0.80, "seed {seed}: radial reduction {:.1} %", radial * 100.0);
        assert!(axial >= 0.90, "seed {seed}: axial reduction {:.1} %", axial * 100.0);
        assert!(hmc.max_gyro < 85f64.to_radians(), "seed {seed}: gyro {:.1}°", hmc.max_gyro.to_degrees());
        assert!(hmc.max_xy_stroke <= s.plant.xy_table.stroke_limit + 1e-9);
        assert!(hmc.max_cog_stroke <= s.plant.cog_shift.stroke_limit + 1e-9);
        assert_eq!(hmc.clamped, 0, "seed {seed}: commands beyond the actuator limits");
    }
}
