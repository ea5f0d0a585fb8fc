//! In-process closed loop: plant (hmc-plant) + wind (hmc-wind) + the HMC controller (hmc-control), with the
//! co-simulation's lockstep semantics, against the baseline on the same wind.
//!
//! `cargo run --release -p hmc-control --example closed_loop -- [--duration 600] [--seeds 1,2,3]
//!  [--skip 0] [--results docs/RESULTS.md] [--set key=value ...]`
//!
//! For every seed: a baseline run (plant.configuration = baseline, controller off) and an HMC run
//! (configuration hmc, controller hmc) on the same turbulence; prints max radial/axial root error and the
//! reductions, the gyroscope's largest precession angle, stroke ranges and peak cylinder forces against the
//! limits the scenario declares, and writes the table to `--results` when given (replacing the head of that file
//! up to its verdict line and keeping what follows).

use std::fmt::Write as _;

use hmc_mcap::kpi::Kpis;
use hmc_messages::scenario::controller::ControllerKind;
use hmc_messages::scenario::plant::Configuration;
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;

/// One run: the study's KPIs (`hmc_mcap::kpi`, the implementation behind `hmc report` and the studies) and
/// the diagnostics this example prints beside them.
struct Kpi {
    kpis: Kpis,
    diag: Diagnostics,
    wall_s: f64,
}

/// What the KPIs do not hold: the radial error's two components, when its maximum happened, the blade yaw
/// and the peak force of each XY cylinder.
#[derive(Debug, Default, Clone)]
struct Diagnostics {
    /// Largest |e_x| and |e_z| [m] and the time of the largest radial error [s].
    max_ex: f64,
    max_ez: f64,
    max_radial: f64,
    t_max_radial: f64,
    /// Largest |blade yaw| [rad].
    max_yaw: f64,
    /// Peak |F| of the x and y cylinders [N].
    max_force_xy: [f64; 2],
}

impl Diagnostics {
    fn add(&mut self, s: &PlantState, skip: f64) {
        if std::env::var_os("HMC_TRACE").is_some()
            && s.step % std::env::var("HMC_TRACE_EVERY").ok().and_then(|v| v.parse().ok()).unwrap_or(100u64) == 0
        {
            let a = &s.actuators;
            eprintln!(
                "t {:6.1} yaw {:+.2}° err [{:+.3} {:+.3} {:+.3}] xy [{:+.3} {:+.3}] gyro θ {:+6.1}° θ̇ {:+.3} cog {:+.3} F_cog {:+.0} flags {}{}{}",
                s.sim_time,
                s.bodies.blade.euler[2].to_degrees(),
                s.blade_root.error[0],
                s.blade_root.error[1],
                s.blade_root.error[2],
                a.xy_table[0].stroke,
                a.xy_table[1].stroke,
                a.gyroscope.angle.to_degrees(),
                a.gyroscope.rate,
                a.cog_shift.stroke,
                a.cog_shift.force,
                if s.flags.force_limit { "F" } else { "" },
                if s.flags.stroke_limit { "S" } else { "" },
                if s.flags.command_clamped { "C" } else { "" },
            );
        }
        // The same window as the KPIs' (hmc_mcap::kpi: sim_time + 1e-9 ≥ skip).
        if s.sim_time + 1e-9 < skip {
            return;
        }
        let r = &s.blade_root;
        if r.radial_error > self.max_radial {
            self.max_radial = r.radial_error;
            self.t_max_radial = s.sim_time;
        }
        self.max_ex = self.max_ex.max(r.error[0].abs());
        self.max_ez = self.max_ez.max(r.error[2].abs());
        self.max_yaw = self.max_yaw.max(s.bodies.blade.euler[2].abs());
        for i in 0..2 {
            self.max_force_xy[i] = self.max_force_xy[i].max(s.actuators.xy_table[i].force.abs());
        }
    }
}

fn run(s: &Scenario, skip: f64) -> anyhow::Result<Kpi> {
    let model = hmc_plant::PlantModel::new(s).map_err(|e| anyhow::anyhow!("{e}"))?;
    let field = hmc_wind::WindField::from_scenario(s).map_err(|e| anyhow::anyhow!("{e}"))?;
    let aero = hmc_wind::Aero::from_scenario(s).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut controller = hmc_control::from_scenario(s)?;
    let mut kpis = Kpis::new(skip);
    let mut diag = Diagnostics::default();
    let t0 = std::time::Instant::now();
    let trace = std::env::var_os("HMC_TRACE").is_some();
    let wind = |st: &PlantState| {
        let l = aero.loads(&field, st);
        if trace && st.step % 100 == 0 {
            eprintln!(
                "wind t {:6.1} F [{:+.0} {:+.0} {:+.0}] M [{:+.0} {:+.0} {:+.0}]",
                st.sim_time, l.force[0], l.force[1], l.force[2], l.moment[0], l.moment[1], l.moment[2]
            );
        }
        l
    };
    // The wind loads of step k reach the controller with plant state k, as in lockstep.
    hmc_plant::runner::run_closed_loop(
        &model,
        |_, _| None,
        wind,
        |st, l| controller.update(st, Some(l)),
        |x| {
            kpis.push(x.state, x.loads);
            diag.add(x.state, skip);
        },
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(Kpi { kpis: kpis.finish(), diag, wall_s: t0.elapsed().as_secs_f64() })
}

fn main() -> anyhow::Result<()> {
    let mut duration = 600.0;
    let mut seeds = vec![1u64, 2, 3];
    let mut skip = 0.0;
    let mut results: Option<String> = None;
    let mut overrides = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| anyhow::anyhow!("{a} needs a value"));
        match a.as_str() {
            "--duration" => duration = val()?.parse()?,
            "--seeds" => seeds = val()?.split(',').map(|x| x.trim().parse()).collect::<Result<_, _>>()?,
            "--skip" => skip = val()?.parse()?,
            "--results" => results = Some(val()?),
            "--set" => overrides.push(val()?),
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    let mut base = Scenario::from_toml_with("", &overrides).map_err(|e| anyhow::anyhow!("{e}"))?;
    base.run.duration = duration;
    let mut table = String::new();
    let _ = writeln!(
        table,
        "| seed | baseline max e_rad [mm] | HMC max e_rad [mm] | reduction | baseline max e_ax [mm] | HMC max e_ax [mm] | reduction | gyro max [deg] | stroke x / y / COG range [m] | peak force x / y / COG [kN] | clamped / stroke-limited / force-limited exchanges | HMC mean power [kW] |"
    );
    let _ = writeln!(table, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    let (mut worst_rad, mut worst_ax, mut worst_gyro) = (f64::INFINITY, f64::INFINITY, 0.0f64);
    for seed in &seeds {
        let mut b = base.clone();
        b.run.seed = *seed;
        b.plant.configuration = Configuration::Baseline;
        b.controller.kind = ControllerKind::Off;
        let kb = run(&b, skip)?;
        let mut h = base.clone();
        h.run.seed = *seed;
        if std::env::var_os("KEEP_CFG").is_none() {
            h.plant.configuration = Configuration::Hmc;
        }
        h.controller.kind = ControllerKind::Hmc;
        let kh = run(&h, skip)?;
        let red_rad = 100.0 * (1.0 - kh.kpis.radial_error.max / kb.kpis.radial_error.max);
        let red_ax = 100.0 * (1.0 - kh.kpis.axial_error.max / kb.kpis.axial_error.max);
        worst_rad = worst_rad.min(red_rad);
        worst_ax = worst_ax.min(red_ax);
        worst_gyro = worst_gyro.max(kh.kpis.gyro_angle.max.to_degrees());
        let stroke = [&kh.kpis.xy_stroke[0], &kh.kpis.xy_stroke[1], &kh.kpis.cog_stroke];
        let range = |i: usize| stroke[i].range();
        let _ = writeln!(
            table,
            "| {seed} | {:.1} | {:.1} | {red_rad:.1} % | {:.1} | {:.1} | {red_ax:.1} % | {:.1} | {:.3} / {:.3} / {:.3} | {:.1} / {:.1} / {:.1} | {} / {} / {} | {:.2} |",
            kb.kpis.radial_error.max * 1e3,
            kh.kpis.radial_error.max * 1e3,
            kb.kpis.axial_error.max * 1e3,
            kh.kpis.axial_error.max * 1e3,
            kh.kpis.gyro_angle.max.to_degrees(),
            range(0),
            range(1),
            range(2),
            kh.diag.max_force_xy[0] / 1e3,
            kh.diag.max_force_xy[1] / 1e3,
            kh.kpis.cog_effort.max / 1e3,
            kh.kpis.flags.command_clamped,
            kh.kpis.flags.stroke_limit,
            kh.kpis.flags.force_limit,
            kh.kpis.total_power.mean / 1e3,
        );
        eprintln!(
            "seed {seed}: max |e_x| / |e_z| baseline {:.1} / {:.1} mm, HMC {:.1} / {:.1} mm (largest e_rad at t = {:.1} s); min tugger baseline {:.2} kN, HMC {:.2} kN; max |yaw| baseline {:.2}°, HMC {:.2}°",
            kb.diag.max_ex * 1e3,
            kb.diag.max_ez * 1e3,
            kh.diag.max_ex * 1e3,
            kh.diag.max_ez * 1e3,
            kh.diag.t_max_radial,
            kb.kpis.tugger_tension.min / 1e3,
            kh.kpis.tugger_tension.min / 1e3,
            kb.diag.max_yaw.to_degrees(),
            kh.diag.max_yaw.to_degrees()
        );
        eprintln!(
            "seed {seed}: baseline {:.1} s wall, HMC {:.1} s wall for {duration} s simulated; strokes x [{:.3}, {:.3}] y [{:.3}, {:.3}] cog [{:.3}, {:.3}] m",
            kb.wall_s, kh.wall_s, stroke[0].min, stroke[0].max, stroke[1].min, stroke[1].max, stroke[2].min, stroke[2].max
        );
    }
    let limits = format!(
        "Limits declared by the scenario: XY stroke ±{} m, force ±{} kN; COG stroke ±{} m, force ±{} kN; gyro rate ±{} rad/s. Acceptance: e_rad reduction ≥ 80 %, e_ax ≥ 90 %, gyro < 85°.",
        base.plant.xy_table.stroke_limit,
        base.plant.xy_table.force_limit / 1e3,
        base.plant.cog_shift.stroke_limit,
        base.plant.cog_shift.force_limit / 1e3,
        base.plant.gyroscope.rate_limit
    );
    let verdict = format!(
        "Worst over seeds {seeds:?}: radial reduction {worst_rad:.1} %, axial reduction {worst_ax:.1} %, gyro max {worst_gyro:.1}° ⇒ {}",
        if worst_rad >= 80.0 && worst_ax >= 90.0 && worst_gyro < 85.0 { "PASS" } else { "FAIL" }
    );
    println!("{table}\n{limits}\n{verdict}");
    if let Some(path) = results {
        let text = format!(
            "# Closed-loop results: HMC against baseline\n\nGenerated by `cargo run --release -p hmc-control --example closed_loop -- --duration {duration} --seeds {} --skip {skip} --results {path}` (in-process lockstep: plant, wind and controller as libraries; same turbulence seed for baseline and HMC). Study, table 5.2: 85.5 % radial, 96.2 % axial, gyro max 77.6°.\n\n{table}\n{limits}\n\n{verdict}\n",
            seeds.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(","),
        );
        // The file's hand-written sections after the verdict line are kept: only the generated head is replaced.
        let rest = std::fs::read_to_string(&path)
            .ok()
            .and_then(|old| {
                let at = old.find("\nWorst over seeds")? + 1;
                let end = at + old[at..].find('\n')? + 1;
                Some(old[end..].to_string())
            })
            .unwrap_or_default();
        std::fs::write(&path, text + &rest)?;
        eprintln!("wrote {path}");
    }
    Ok(())
}
