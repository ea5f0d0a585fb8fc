//! `hmc design`: the linear design toolkit (`hmc_control::design`, on `hmc_linear`) on the command line.
//!
//! For each of the study's 1-DOF models (or the one named with `--model`): poles (beside the study's),
//! eigenmodes, Hautus tests, and the loop with a PID (the study's gains by default, or `--kp/--ti/--td`, or
//! the scenario's `[controller]` gains with `--scenario`/`--set` for the XY-table and gyroscope models):
//! gain margin, phase margin, crossover, bandwidth, closed-loop stability. With `--out DIR` it also writes
//! `DIR/<model>_bode.csv`, `DIR/<model>_bode.png` and `DIR/summary.csv`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use hmc_control::design::models::{LinearParams, ModelKind};
use hmc_control::design::{LoopAnalysis, PidGains, StateSpace};

/// Arguments of `hmc design`.
#[derive(Debug, Clone, clap::Args)]
pub struct DesignArgs {
    /// Model: xy_table, power_swivel, wind_vanes, gyroscopes, cog_shifting, a variant (xy_table_t34,
    /// wind_vanes_t310, gyroscopes_eq377, gyroscopes_t313, cog_shifting_fcog, cog_shifting_both), or all.
    #[arg(long, default_value = "all")]
    pub model: String,
    /// Proportional gain K_p (overrides the default gains of the model).
    #[arg(long)]
    pub kp: Option<f64>,
    /// Integral time T_i \[s\] (0 = none).
    #[arg(long)]
    pub ti: Option<f64>,
    /// Derivative time T_d \[s\] (0 = none).
    #[arg(long)]
    pub td: Option<f64>,
    /// Derivative filter ratio N [-] (10 is the controller's default; `inf` is the study's ideal derivative of
    /// eq. 3.90, which the study's tables were computed with).
    #[arg(long, default_value_t = 10.0)]
    pub n: f64,
    /// Mean wind speed U [m/s] for the wind-vane gain K_v (eq. 3.60; default 15 m/s, the reference case).
    #[arg(long, value_name = "M_PER_S")]
    pub vane_wind_speed: Option<f64>,
    /// Leave the actuator inner loops (valve, motor drives) out: the loop closes on the actuator position.
    #[arg(long)]
    pub no_actuator_lag: bool,
    /// Print the audit against the study's tables 3.5, 3.8, 3.11, 3.14, 3.17 (issue #13) instead.
    #[arg(long)]
    pub audit: bool,
    /// `--scenario FILE.toml` / `--set KEY=VALUE`: when either is given, the XY-table and gyroscope gains come
    /// from that scenario's `[controller]` section (and its plant), not from the study's tables.
    #[command(flatten)]
    pub scenario: hmc_messages::scenario::ScenarioArgs,
    /// Lowest frequency of the Bode grid \[Hz\].
    #[arg(long, default_value_t = 1e-4)]
    pub f_min: f64,
    /// Highest frequency of the Bode grid \[Hz\].
    #[arg(long, default_value_t = 50.0)]
    pub f_max: f64,
    /// Grid points per decade.
    #[arg(long, default_value_t = 500)]
    pub points_per_decade: usize,
    /// Directory for CSV and PNG output (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// One model's complete analysis.
pub struct ModelReport {
    /// Which model.
    pub model: ModelKind,
    /// The state-space model.
    pub system: StateSpace,
    /// The PID analysed.
    pub pid: PidGains,
    /// Loop analysis.
    pub analysis: LoopAnalysis,
    /// The printable text.
    pub text: String,
}

/// Run `hmc design`: print the tables, write CSV/PNG when `--out` is given.
pub fn run_design(args: &DesignArgs) -> Result<()> {
    if args.audit {
        let evaluations = hmc_control::design::audit::evaluate_all().map_err(|e| anyhow!("audit: {e}"))?;
        println!("{}", hmc_control::design::audit::report(&evaluations));
        return Ok(());
    }
    let reports = analyse(args)?;
    for r in &reports {
        println!("{}", r.text);
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let mut summary = String::from(
            "model,kp,ti,td,n,stable,gain_margin_db,phase_margin_deg,gain_crossover_hz,bandwidth_hz,study_gm_db,study_pm_deg,study_bw_hz\n",
        );
        for r in &reports {
            write_bode_csv(&dir.join(format!("{}_bode.csv", r.model.name())), &r.analysis)?;
            let png = dir.join(format!("{}_bode.png", r.model.name()));
            if let Err(e) = plot_bode(&png, r) {
                // Plotting needs a font; a missing font must not lose the numbers.
                tracing::warn!("cannot draw {}: {e}", png.display());
                eprintln!("warning: cannot draw {}: {e}", png.display());
            }
            let (sgm, spm, sbw) = r.model.study_margins();
            let a = &r.analysis;
            let _ = writeln!(
                summary,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.model.name(),
                r.pid.kp,
                r.pid.ti,
                r.pid.td,
                r.pid.n,
                a.stable,
                opt(a.gain_margin_db),
                opt(a.phase_margin_deg),
                opt(a.gain_crossover_hz),
                opt(a.bandwidth_hz),
                opt(sgm),
                spm,
                sbw
            );
        }
        let path = dir.join("summary.csv");
        std::fs::write(&path, summary).with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote CSV and PNG files to {}", dir.display());
    }
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.6}")).unwrap_or_else(|| "inf".into())
}

/// Analyse the models the arguments select.
pub fn analyse(args: &DesignArgs) -> Result<Vec<ModelReport>> {
    let models: Vec<ModelKind> = if args.model == "all" {
        ModelKind::ALL.to_vec()
    } else {
        vec![ModelKind::from_name(&args.model).ok_or_else(|| {
            anyhow!("unknown model {:?}: use one of all, {}", args.model, ModelKind::ALL.map(|m| m.name()).join(", "))
        })?]
    };
    let scenario =
        if args.scenario.is_given() { Some(args.scenario.load().map_err(|e| anyhow!("{e}"))?) } else { None };
    if !(args.n >= 1.0) {
        return Err(anyhow!("--n = {} must be ≥ 1 (or inf)", args.n));
    }
    let mut params = LinearParams::default();
    if let Some(u) = args.vane_wind_speed {
        if !(u.is_finite() && u > 0.0) {
            return Err(anyhow!("--vane-wind-speed = {u} must be a positive speed"));
        }
        params.mean_wind = u;
    }
    params.actuator_lag = !args.no_actuator_lag;
    let mut out = Vec::new();
    for m in models {
        let mut pid = PidGains { n: args.n, ..m.study_pid() };
        if let Some(s) = &scenario {
            let p = match m {
                ModelKind::XyTable => Some(&s.controller.xy_table),
                ModelKind::Gyroscopes => Some(&s.controller.gyroscope),
                _ => None,
            };
            if let Some(p) = p {
                pid = PidGains { kp: p.kp, ti: p.ti, td: p.td, n: p.derivative_filter };
            }
        }
        if let Some(v) = args.kp {
            pid.kp = v;
        }
        if let Some(v) = args.ti {
            pid.ti = v;
        }
        if let Some(v) = args.td {
            pid.td = v;
        }
        for (name, v) in [("kp", pid.kp), ("ti", pid.ti), ("td", pid.td)] {
            if !v.is_finite() || (name != "kp" && v < 0.0) {
                return Err(anyhow!("--{name} = {v} is invalid"));
            }
        }
        out.push(report(m, &params, pid, args)?);
    }
    Ok(out)
}

fn report(m: ModelKind, params: &LinearParams, pid: PidGains, args: &DesignArgs) -> Result<ModelReport> {
    let ss = m.build(params);
    let analysis = ss
        .analyse_loop(0, 0, &pid, args.f_min, args.f_max, args.points_per_decade)
        .map_err(|e| anyhow!("{}: {e}", m.name()))?;
    let mut t = String::new();
    let _ = writeln!(t, "== {} ({} states; input {}, output {}) ==", m.name(), ss.order(), ss.inputs[0], ss.outputs[0]);
    let _ =
        writeln!(t, "poles (upper half plane)            zeta     f [Hz]   | study: pole              zeta    f [Hz]");
    let poles: Vec<_> = ss.poles().into_iter().filter(|p| p.value.im >= 0.0).collect();
    let study = m.study_poles();
    for i in 0..poles.len().max(study.len()) {
        let left = poles
            .get(i)
            .map(|p| format!("{:>9.3} {:>+9.3}i   {:>8.3} {:>9.3}", p.value.re, p.value.im, p.damping, p.frequency_hz))
            .unwrap_or_else(|| " ".repeat(42));
        let right = study
            .get(i)
            .map(|&(re, im)| {
                let r = (re * re + im * im).sqrt();
                format!("{re:>8.2} {im:>+7.2}i   {:>7.3} {:>8.3}", -re / r, r / (2.0 * std::f64::consts::PI))
            })
            .unwrap_or_default();
        let _ = writeln!(t, "  {left}  | {right}");
    }
    match ss.eigenmodes(m.coordinates()) {
        Ok(modes) => {
            let _ = write!(t, "eigenmodes: period [s] |");
            for c in m.coordinates() {
                let _ = write!(t, " {c:>8}");
            }
            let _ = writeln!(t);
            for mode in modes {
                let _ = write!(t, "  {:>10.3}           |", mode.period);
                for (_, a) in &mode.amplitudes {
                    let _ = write!(t, " {a:>8.2}");
                }
                let _ = writeln!(t);
            }
        }
        Err(e) => {
            let _ = writeln!(t, "eigenmodes: {e}");
        }
    }
    let h = ss.hautus(&[0]);
    let _ = writeln!(
        t,
        "Hautus (control input only): controllable = {}, stabilisable = {} (ranks {:?} of n = {})",
        h.controllable,
        h.stabilisable,
        h.ranks.iter().map(|(_, r)| *r).collect::<Vec<_>>(),
        h.n
    );
    let (sgm, spm, sbw) = m.study_margins();
    let a = &analysis;
    let _ = writeln!(
        t,
        "PID Kp = {} Ti = {} s Td = {} s N = {}: {}",
        pid.kp,
        pid.ti,
        pid.td,
        pid.n,
        if a.stable {
            "closed loop STABLE"
        } else if a.marginal {
            "closed loop MARGINAL (a pole on the imaginary axis, e.g. a neutral state x_b does not see)"
        } else {
            "closed loop UNSTABLE"
        }
    );
    let list = |v: &[hmc_control::design::Crossover], unit: &str| {
        v.iter().map(|c| format!("{:.1} {unit} @ {:.4} Hz", c.margin, c.frequency_hz)).collect::<Vec<_>>().join(", ")
    };
    let _ = writeln!(t, "  all phase crossovers (GM): [{}]", list(&a.gain_margins, "dB"));
    let _ = writeln!(t, "  all gain crossovers (PM): [{}]", list(&a.phase_margins, "deg"));
    let gm = a.gain_margin_db.map(|g| format!("{g:.2} dB at {:.4} Hz", a.phase_crossover_hz.unwrap_or(f64::NAN)));
    let pm = a.phase_margin_deg.map(|p| format!("{p:.1} deg at {:.4} Hz", a.gain_crossover_hz.unwrap_or(f64::NAN)));
    let _ = writeln!(
        t,
        "  GM {} | PM {} | closed-loop -3 dB {} (margins nearest 0 dB / 0 deg, as MATLAB's margin)",
        gm.unwrap_or_else(|| "inf (no phase crossover)".into()),
        pm.unwrap_or_else(|| "none (no gain crossover)".into()),
        a.bandwidth_hz.map(|b| format!("{b:.4} Hz")).unwrap_or_else(|| "n/a".into())
    );
    let _ = writeln!(
        t,
        "  study (table {}): GM {} | PM {spm} deg | BW {sbw} Hz (compare with the crossover)",
        m.study_table(),
        sgm.map(|g| format!("{g} dB")).unwrap_or_else(|| "inf".into())
    );
    let unstable: Vec<_> = a.closed_loop_poles.iter().filter(|p| p.value.re >= 0.0).collect();
    if !unstable.is_empty() {
        let _ = writeln!(t, "  unstable closed-loop poles: {:?}", unstable.iter().map(|p| p.value).collect::<Vec<_>>());
    }
    Ok(ModelReport { model: m, system: ss, pid, analysis, text: t })
}

fn write_bode_csv(path: &Path, a: &LoopAnalysis) -> Result<()> {
    let mut s = String::from("frequency_hz,plant_db,plant_deg,loop_db,loop_deg,closed_db\n");
    for p in &a.bode {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            p.frequency_hz, p.plant_db, p.plant_deg, p.loop_db, p.loop_deg, p.closed_db
        );
    }
    std::fs::write(path, s).with_context(|| format!("cannot write {}", path.display()))
}

fn plot_bode(path: &Path, r: &ModelReport) -> Result<()> {
    use plotters::prelude::*;
    let bode = &r.analysis.bode;
    let (f0, f1) = (bode[0].frequency_hz, bode[bode.len() - 1].frequency_hz);
    let root = BitMapBackend::new(path, (1000, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let (upper, lower) = root.split_vertically(400);
    let range = |f: &dyn Fn(&hmc_control::design::BodePoint) -> f64| {
        let (lo, hi) = bode.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let pad = (hi - lo).abs().max(1.0) * 0.05;
        (lo - pad)..(hi + pad)
    };
    let mag = {
        let a = range(&|p| p.plant_db);
        let b = range(&|p| p.loop_db);
        a.start.min(b.start).max(-300.0)..a.end.max(b.end).min(300.0)
    };
    let phase = {
        let a = range(&|p| p.plant_deg);
        let b = range(&|p| p.loop_deg);
        a.start.min(b.start)..a.end.max(b.end)
    };
    let mut chart = ChartBuilder::on(&upper)
        .caption(format!("{}: Bode (plant and plant x PID)", r.model.name()), ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d((f0..f1).log_scale(), mag)
        .map_err(|e| anyhow!("{e}"))?;
    chart.configure_mesh().y_desc("magnitude [dB]").draw().map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series(LineSeries::new(bode.iter().map(|p| (p.frequency_hz, p.plant_db)), &BLUE))
        .map_err(|e| anyhow!("{e}"))?
        .label("plant G")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(LineSeries::new(bode.iter().map(|p| (p.frequency_hz, p.loop_db)), &RED))
        .map_err(|e| anyhow!("{e}"))?
        .label("loop C G")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    chart.draw_series(LineSeries::new([(f0, 0.0), (f1, 0.0)], &BLACK)).map_err(|e| anyhow!("{e}"))?;
    chart.configure_series_labels().border_style(BLACK).draw().map_err(|e| anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(&lower)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((f0..f1).log_scale(), phase)
        .map_err(|e| anyhow!("{e}"))?;
    chart.configure_mesh().x_desc("frequency [Hz]").y_desc("phase [deg]").draw().map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series(LineSeries::new(bode.iter().map(|p| (p.frequency_hz, p.plant_deg)), &BLUE))
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series(LineSeries::new(bode.iter().map(|p| (p.frequency_hz, p.loop_deg)), &RED))
        .map_err(|e| anyhow!("{e}"))?;
    for k in [-3.0, -1.0, 1.0] {
        chart
            .draw_series(LineSeries::new([(f0, 180.0 * k), (f1, 180.0 * k)], &BLACK.mix(0.3)))
            .map_err(|e| anyhow!("{e}"))?;
    }
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        d: DesignArgs,
    }

    fn args(v: &[&str]) -> DesignArgs {
        Cli::parse_from(std::iter::once("design").chain(v.iter().copied())).d
    }

    #[test]
    fn xy_table_margins_are_reported_and_a_hot_gain_is_unstable() {
        let r = analyse(&args(&["--model", "xy_table", "--points-per-decade", "200"])).unwrap();
        assert_eq!(r.len(), 1);
        assert!(r[0].analysis.stable);
        assert!(r[0].text.contains("PM") && r[0].text.contains("STABLE"));
        let r = analyse(&args(&["--model", "xy_table", "--kp", "30", "--points-per-decade", "200"])).unwrap();
        assert!(!r[0].analysis.stable);
        assert!(r[0].text.contains("UNSTABLE"));
    }

    #[test]
    fn bad_arguments_are_errors_not_panics() {
        assert!(analyse(&args(&["--model", "nope"])).is_err());
        assert!(analyse(&args(&["--model", "xy_table", "--ti=-1"])).is_err());
        assert!(analyse(&args(&["--model", "xy_table", "--set", "controller.nonsense=1"])).is_err());
    }

    #[test]
    fn csv_and_png_are_written() {
        let dir = std::env::temp_dir().join(format!("hmc-design-test-{}", std::process::id()));
        let a = DesignArgs { out: Some(dir.clone()), ..args(&["--model", "gyroscopes", "--points-per-decade", "100"]) };
        run_design(&a).unwrap();
        let csv = std::fs::read_to_string(dir.join("gyroscopes_bode.csv")).unwrap();
        assert!(csv.lines().count() > 100);
        assert!(std::fs::read_to_string(dir.join("summary.csv")).unwrap().contains("gyroscopes"));
        assert!(dir.join("gyroscopes_bode.png").exists());
        let _ = std::fs::remove_dir_all(dir);
    }
}
