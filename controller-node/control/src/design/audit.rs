//! Audit of the 1-DOF design models against the study's tables 3.5, 3.8, 3.11, 3.14 and 3.17 (issue #13):
//! for each table, the study's PID on a list of *readings* of the model (appendix C as printed, the variants
//! under which the study's pole tables come out, and the other plausible readings), with the toolkit's gain
//! margin, phase margin and gain crossover beside the study's. docs/controller-design.md ("Audit against
//! appendix C") discusses every reading; `hmc design --audit` and `cargo run --release -p hmc-control
//! --example design_report` print this table.
//!
//! Margins follow MATLAB's `margin` (see [`LoopAnalysis`]); the study's "BW" is compared with the gain
//! crossover frequency (the only definition that fits tables 3.8 and 3.14; the closed-loop −3 dB bandwidth
//! of the XY loop is 0.5 Hz, not 3.67).

use std::fmt::Write as _;

use super::models::{LinearParams, ModelKind};
use super::{LoopAnalysis, PidGains, StateSpace};
use crate::ControlError;

/// Gain-margin tolerance of the comparison \[dB\] (issue #13).
pub const GM_TOLERANCE_DB: f64 = 2.0;
/// Phase-margin tolerance of the comparison \[deg\] (issue #13).
pub const PM_TOLERANCE_DEG: f64 = 5.0;
/// Relative tolerance on the crossover frequency [-]: the study prints two or three digits, and 5 % is the
/// spread the XY table's own text has (3.67 Hz in table 3.5, "3.76 Hz" in §3.5.1).
pub const CROSSOVER_TOLERANCE: f64 = 0.05;
/// Bode grid of the audit: 1e-4 … 50 Hz, 500 points per decade (the `hmc design` defaults).
pub const GRID: (f64, f64, usize) = (1e-4, 50.0, 500);

/// Simulink's PID Controller block default derivative filter coefficient, 100 rad/s (its derivative term is
/// D·N/(1 + N/s)); as a ratio N = 100 rad/s · T_d.
pub const SIMULINK_DEFAULT_FILTER_RAD_S: f64 = 100.0;

/// Mean wind speed [m/s] at which the vane gain K_v (eq. 3.60) reproduces table 3.11: 9 m/s, one of the mean
/// wind speeds of the study's TurbSim boxes (6, 9, 12, 15, 18 m/s, §4.1.4). §3.4.4 does not state the speed
/// the vane controller was designed at ("the controller might have to be tuned to various wind speeds").
pub const VANE_DESIGN_WIND_T311: f64 = 9.0;

/// One reading of a model for one of the study's tables.
#[derive(Debug, Clone)]
pub struct Reading {
    /// Table and letter, e.g. "3.5 a".
    pub id: String,
    /// What this reading changes, with its source.
    pub description: &'static str,
    /// The model.
    pub model: ModelKind,
    /// Its parameters.
    pub params: LinearParams,
    /// The PID analysed (the study's gains unless the reading says otherwise).
    pub pid: PidGains,
    /// Command line that prints the same figures (`hmc design …`), or the example for readings that need a
    /// change the CLI does not offer.
    pub command: String,
    /// A modification of the built system (readings that are not a model variant or a parameter).
    pub modify: Option<fn(&LinearParams) -> StateSpace>,
}

/// The toolkit's figures for one reading and how they compare with the study's.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The reading.
    pub reading: Reading,
    /// Loop analysis (MATLAB margin convention).
    pub analysis: LoopAnalysis,
    /// The study's (GM \[dB\] or None = ∞, PM \[deg\], BW \[Hz\]).
    pub study: (Option<f64>, f64, f64),
    /// GM within ±2 dB (or both ∞).
    pub gm_ok: bool,
    /// PM within ±5°.
    pub pm_ok: bool,
    /// Gain crossover within ±5 % of the study's BW.
    pub crossover_ok: bool,
}

impl Evaluation {
    /// All three within tolerance.
    pub fn matches(&self) -> bool {
        self.gm_ok && self.pm_ok && self.crossover_ok
    }
}

fn ideal(m: ModelKind) -> PidGains {
    m.study_pid()
}

fn with_n(m: ModelKind, n: f64) -> PidGains {
    PidGains { n, ..m.study_pid() }
}

fn cmd(model: ModelKind, extra: &str) -> String {
    format!("hmc design --model {}{}{}", model.name(), if extra.is_empty() { "" } else { " " }, extra)
}

const EXAMPLE: &str = "cargo run --release -p hmc-control --example design_report";

/// XY table with only the blade cylinder driven (C.1's d₁ column, d₂ = 0) and the valve in series.
fn xy_blade_cylinder_only(p: &LinearParams) -> StateSpace {
    let bare = LinearParams { actuator_lag: false, ..p.clone() };
    let mut ss = ModelKind::XyTable.build(&bare);
    let [_, _, mlb, _] = p.xy_masses;
    let kh = p.xy_stiffness[3];
    ss.b[(3, 0)] = 0.0;
    ss.b[(5, 0)] = -kh / mlb;
    ss.with_input_lag(0, p.valve_tau(), "valve", "d_ref [m]")
}

/// The cylinder's damper acting on the piston rate as well as the spring on the piston position:
/// F = k_h(x_lb − x + d) + c_h(ẋ_lb − ẋ + ḋ), the oil column's spring and damper in parallel behind the
/// piston (eq. 3.36–3.37, C.1/C.3 and the 6-DOF eq. 4.45 carry d in the spring term only). With the valve
/// lag as the last state (d = its output, ḋ = (d_ref − d)/τ), every row that d drives through k_h gets
/// c_h/k_h of it on ḋ. The poles do not change (the valve row is decoupled), only the zeros.
fn damper_on_piston_rate(mut ss: StateSpace, ratio: f64, tau: f64) -> StateSpace {
    let v = ss.a.nrows() - 1;
    for i in 0..v {
        let b0 = ss.a[(i, v)];
        ss.a[(i, v)] -= b0 * ratio / tau;
        ss.b[(i, 0)] += b0 * ratio / tau;
    }
    ss
}

/// XY table (C.1/C.3) with the cylinders' damper on the piston rate.
fn xy_damper_on_piston_rate(p: &LinearParams) -> StateSpace {
    let q = LinearParams { actuator_lag: true, ..p.clone() };
    damper_on_piston_rate(ModelKind::XyTable.build(&q), p.xy_damping[3] / p.xy_stiffness[3], p.valve_tau())
}

/// COG shifting (reading a) with the cylinder's damper on the piston rate.
fn cog_damper_on_piston_rate(p: &LinearParams) -> StateSpace {
    let q = LinearParams { actuator_lag: true, ..p.clone() };
    damper_on_piston_rate(ModelKind::CogShifting.build(&q), p.cog_damping[2] / p.cog_stiffness[3], p.valve_tau())
}

/// COG shifting with the hoist roll damping doubled (the factor table 3.13 needs for the gyroscope model).
fn cog_double_hoist_damping(p: &LinearParams) -> StateSpace {
    let mut q = p.clone();
    q.cog_damping[1] *= 2.0;
    ModelKind::CogShifting.build(&q)
}

/// COG shifting, both couplings, with the hoist roll damping doubled.
fn cog_both_double_hoist_damping(p: &LinearParams) -> StateSpace {
    let mut q = p.clone();
    q.cog_damping[1] *= 2.0;
    ModelKind::CogShiftingBoth.build(&q)
}

/// The PID in the parallel form C = K_p + K_i/s + K_d s with K_i = 1/T_i and K_d = T_d (§3.5: "the integral
/// gain constant (K_i = 1/T_i)"), as the equivalent standard-form gains.
fn parallel_form(g: PidGains) -> PidGains {
    PidGains { kp: g.kp, ti: if g.ti > 0.0 { g.kp * g.ti } else { 0.0 }, td: g.td / g.kp, n: g.n }
}

/// The readings for the table of `base` (one of the five appendix-C models).
pub fn readings(base: ModelKind) -> Vec<Reading> {
    let p = LinearParams::default();
    let t = base.study_table();
    let r = |letter: &str, description, model: ModelKind, params: LinearParams, pid, command: String| Reading {
        id: format!("{t} {letter}"),
        description,
        model,
        params,
        pid,
        command,
        modify: None,
    };
    // Readings a and b of a model: its appendix-C equations as printed, with the ideal derivative of eq. 3.90
    // and with the controller's derivative filter N = 10.
    let printed = |m: ModelKind, ideal_text, filtered_text| {
        vec![
            r("a", ideal_text, m, p.clone(), ideal(m), cmd(m, "--n inf")),
            r("b", filtered_text, m, p.clone(), with_n(m, 10.0), cmd(m, "")),
        ]
    };
    let no_lag = LinearParams { actuator_lag: false, ..p.clone() };
    let u9 = LinearParams { mean_wind: VANE_DESIGN_WIND_T311, ..p.clone() };
    match base.base() {
        ModelKind::XyTable => {
            let m = ModelKind::XyTable;
            let mut v = printed(
                m,
                "C.1/C.3 as printed, ideal derivative (eq. 3.90)",
                "C.1/C.3, derivative filter N = 10 (the controller's)",
            );
            v.extend([
                r(
                    "c",
                    "two tugger lines and M_c,x = 3.65e5 (reproduces tables 3.3/3.4), ideal D",
                    ModelKind::XyTableT34,
                    p.clone(),
                    ideal(m),
                    cmd(ModelKind::XyTableT34, "--n inf"),
                ),
                r(
                    "d",
                    "valve lag left out (loop closed on d), ideal D",
                    m,
                    no_lag.clone(),
                    ideal(m),
                    cmd(m, "--n inf --no-actuator-lag"),
                ),
                r("e", "valve lag left out, N = 10", m, no_lag, with_n(m, 10.0), cmd(m, "--no-actuator-lag")),
                Reading {
                    modify: Some(xy_blade_cylinder_only),
                    ..r(
                        "f",
                        "only the blade cylinder driven (C.1's d1 column, d2 = 0), ideal D",
                        m,
                        p.clone(),
                        ideal(m),
                        EXAMPLE.to_string(),
                    )
                },
                Reading {
                    modify: Some(xy_damper_on_piston_rate),
                    ..r(
                        "g",
                        "cylinder damper on the piston rate too, c_h(... + d_dot), ideal D",
                        m,
                        p.clone(),
                        ideal(m),
                        EXAMPLE.to_string(),
                    )
                },
                Reading {
                    modify: Some(xy_damper_on_piston_rate),
                    ..r("h", "as g, N = 10", m, p.clone(), with_n(m, 10.0), EXAMPLE.to_string())
                },
                Reading {
                    modify: Some(xy_damper_on_piston_rate),
                    ..r(
                        "i",
                        "as g, Simulink's default derivative filter 100 rad/s (N = 15)",
                        m,
                        p.clone(),
                        with_n(m, SIMULINK_DEFAULT_FILTER_RAD_S * m.study_pid().td),
                        EXAMPLE.to_string(),
                    )
                },
            ]);
            v
        }
        ModelKind::PowerSwivel => {
            let m = ModelKind::PowerSwivel;
            let mut v = printed(m, "C.4 as printed, ideal derivative", "C.4, N = 10");
            v.push(r(
                "c",
                "PID in parallel form, K_i = 1/T_i, K_d = T_d (§3.5's wording), ideal D",
                m,
                p.clone(),
                parallel_form(ideal(m)),
                cmd(m, "--n inf --kp 0.45 --ti 5.31 --td 4.444"),
            ));
            v
        }
        ModelKind::WindVanes => {
            let m = ModelKind::WindVanes;
            let v = ModelKind::WindVanesT310;
            let mut rows = printed(m, "C.6 as printed, U = 15 m/s, ideal derivative", "C.6, N = 10");
            rows.extend([
                r(
                    "c",
                    "T_d = 20 s (§3.5.3's text) instead of table 3.11's 10 s, ideal D",
                    m,
                    p.clone(),
                    PidGains { td: 20.0, ..ideal(m) },
                    cmd(m, "--n inf --td 20"),
                ),
                r(
                    "d",
                    "vane drive of table 3.10 (M_v alone, k_gb/2), ideal D",
                    v,
                    p.clone(),
                    ideal(m),
                    cmd(v, "--n inf"),
                ),
                r(
                    "e",
                    "vane gain K_v at U = 9 m/s (one of the study's wind boxes, §4.1.4), ideal D",
                    m,
                    u9.clone(),
                    ideal(m),
                    cmd(m, "--n inf --vane-wind-speed 9"),
                ),
                r(
                    "f",
                    "vane drive of table 3.10 and U = 9 m/s, ideal D",
                    v,
                    u9,
                    ideal(m),
                    cmd(v, "--n inf --vane-wind-speed 9"),
                ),
            ]);
            rows
        }
        ModelKind::Gyroscopes => {
            let m = ModelKind::Gyroscopes;
            let e = ModelKind::GyroscopesEq377;
            let s = ModelKind::GyroscopesT313;
            let n_simulink = SIMULINK_DEFAULT_FILTER_RAD_S * m.study_pid().td;
            vec![
                r("a", "C.8 as printed (no k_gb θ_m), ideal derivative", m, p.clone(), ideal(m), cmd(m, "--n inf")),
                r("b", "eq. 3.77 in full (θ_m a state), ideal D", e, p.clone(), ideal(m), cmd(e, "--n inf")),
                r("c", "eq. 3.77, N = 10", e, p.clone(), with_n(m, 10.0), cmd(e, "")),
                r(
                    "d",
                    "eq. 3.77 with table 3.13's damping (c_l = 2 x C.1, c_gb of eq. 3.27), ideal D",
                    s,
                    p.clone(),
                    ideal(m),
                    cmd(s, "--n inf"),
                ),
                r(
                    "e",
                    "as d, with Simulink's default derivative filter 100 rad/s (N = 80)",
                    s,
                    p.clone(),
                    with_n(m, n_simulink),
                    cmd(s, "--n 80"),
                ),
            ]
        }
        _ => {
            let m = ModelKind::CogShifting;
            vec![
                r("a", "eq. 3.83-3.89, coupling eq. 3.81 only (the toolkit's), PI", m, p.clone(), ideal(m), cmd(m, "")),
                r(
                    "b",
                    "coupling eq. 3.82 only (F_cog)",
                    ModelKind::CogShiftingFcog,
                    p.clone(),
                    ideal(m),
                    cmd(ModelKind::CogShiftingFcog, ""),
                ),
                r(
                    "c",
                    "both couplings, each with the other's uncoupled acceleration",
                    ModelKind::CogShiftingBoth,
                    p.clone(),
                    ideal(m),
                    cmd(ModelKind::CogShiftingBoth, ""),
                ),
                Reading {
                    modify: Some(cog_double_hoist_damping),
                    ..r(
                        "d",
                        "as a, hoist roll damping c_l x 2 (the factor of table 3.13)",
                        m,
                        p.clone(),
                        ideal(m),
                        EXAMPLE.to_string(),
                    )
                },
                Reading {
                    modify: Some(cog_both_double_hoist_damping),
                    ..r("e", "as c, c_l x 2", m, p.clone(), ideal(m), EXAMPLE.to_string())
                },
                r("f", "as a, valve lag left out", m, no_lag, ideal(m), cmd(m, "--no-actuator-lag")),
                r(
                    "g",
                    "as a, PI in parallel form (K_i = 1/T_i = 50)",
                    m,
                    p.clone(),
                    parallel_form(ideal(m)),
                    cmd(m, "--ti 0.06"),
                ),
                Reading {
                    modify: Some(cog_damper_on_piston_rate),
                    ..r(
                        "h",
                        "as a, cylinder damper on the piston rate too (as 3.5 g)",
                        m,
                        p.clone(),
                        ideal(m),
                        EXAMPLE.to_string(),
                    )
                },
            ]
        }
    }
}

/// The five appendix-C models whose tables are audited, in the study's order.
pub const TABLE_MODELS: [ModelKind; 5] =
    [ModelKind::XyTable, ModelKind::PowerSwivel, ModelKind::WindVanes, ModelKind::Gyroscopes, ModelKind::CogShifting];

/// Evaluate one reading.
pub fn evaluate(reading: &Reading) -> Result<Evaluation, ControlError> {
    let ss = match reading.modify {
        Some(f) => f(&reading.params),
        None => reading.model.build(&reading.params),
    };
    let (f0, f1, ppd) = GRID;
    let analysis = ss.analyse_loop(0, 0, &reading.pid, f0, f1, ppd)?;
    let study = reading.model.study_margins();
    let gm_ok = match (analysis.gain_margin_db, study.0) {
        (None, None) => true,
        (Some(a), Some(b)) => (a - b).abs() <= GM_TOLERANCE_DB,
        _ => false,
    };
    let pm_ok = analysis.phase_margin_deg.is_some_and(|a| (a - study.1).abs() <= PM_TOLERANCE_DEG);
    let crossover_ok = analysis.gain_crossover_hz.is_some_and(|f| (f - study.2).abs() <= CROSSOVER_TOLERANCE * study.2);
    Ok(Evaluation { reading: reading.clone(), analysis, study, gm_ok, pm_ok, crossover_ok })
}

/// Evaluate every reading of every table.
pub fn evaluate_all() -> Result<Vec<Evaluation>, ControlError> {
    let mut out = Vec::new();
    for m in TABLE_MODELS {
        for r in readings(m) {
            out.push(evaluate(&r)?);
        }
    }
    Ok(out)
}

fn mark(ok: bool) -> &'static str {
    if ok {
        "ok"
    } else {
        "--"
    }
}

/// The audit as a printable table.
pub fn report(evaluations: &[Evaluation]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Audit against the study's tables (GM ±{GM_TOLERANCE_DB} dB, PM ±{PM_TOLERANCE_DEG}°, crossover ±{:.0} %; MATLAB margin convention)",
        CROSSOVER_TOLERANCE * 100.0
    );
    let _ = writeln!(
        t,
        "{:<7} {:>14} {:>14} {:>11}  {:<9} description | command",
        "reading", "GM [dB]", "PM [deg]", "fc [Hz]", "closed"
    );
    let fmt = |v: Option<f64>, d: usize| v.map(|x| format!("{x:.d$}")).unwrap_or_else(|| "inf".into());
    let mut last_table = "";
    for e in evaluations {
        let table = e.reading.model.study_table();
        if table != last_table {
            let (gm, pm, bw) = e.study;
            let _ = writeln!(
                t,
                "table {table} ({}), PID {:?}: study GM {} dB, PM {pm} deg, BW {bw} Hz",
                e.reading.model.base().name(),
                e.reading.model.study_pid(),
                gm.map(|g| g.to_string()).unwrap_or_else(|| "inf".into())
            );
            last_table = table;
        }
        let a = &e.analysis;
        let _ = writeln!(
            t,
            "{:<7} {:>11} {} {:>11} {} {:>8} {}  {:<9} {} | {}",
            e.reading.id,
            fmt(a.gain_margin_db, 1),
            mark(e.gm_ok),
            fmt(a.phase_margin_deg, 1),
            mark(e.pm_ok),
            a.gain_crossover_hz.map(|f| format!("{f:.4}")).unwrap_or_else(|| "none".into()),
            mark(e.crossover_ok),
            if a.stable {
                "stable"
            } else if a.marginal {
                "marginal"
            } else {
                "UNSTABLE"
            },
            e.reading.description,
            e.reading.command
        );
    }
    t
}
