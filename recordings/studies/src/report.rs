//! What a study leaves behind: KPIs per run, mean and spread over seeds per case, the checks of the study
//! file, a Markdown table, and bar charts laid out like the study's figures 5.10–5.15 and 5.18.
//!
//! Files in the output directory:
//! - `kpis.csv`: one row per (case, seed), every KPI in SI units (column headers carry the unit);
//! - `summary.csv`: one row per case: number of seeds, failures, then `<kpi>_mean` and `<kpi>_std` (sample
//!   standard deviation over the seeds; 0 for a single seed);
//! - `summary.md`: the headline KPIs per case in the study's display units (mm, kW, kN, kN m, deg);
//! - `checks.csv`: every expectation of the study file, its value and whether it holds;
//! - `<name>.svg`: four panels — root errors (max and RMS, radial and axial), mean HMC power, minimum tugger
//!   tension, maximum UQC moment about z with the slip limit — with the seed spread (±1 σ) as error bars.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

use crate::engine::RunResult;
use crate::spec::{Expectation, Plan, StudyValue};
use hmc_mcap::kpi::KpiRow;

/// Mean and spread over seeds of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseSummary {
    /// Case index.
    pub index: usize,
    /// Case label.
    pub label: String,
    /// Seeds that finished without error.
    pub seeds: usize,
    /// Runs that failed.
    pub failed: usize,
    /// Mean over the finished seeds, in [`KpiRow::NAMES`] order (NaN when none finished).
    pub mean: Vec<f64>,
    /// Sample standard deviation over the seeds [same unit] (0 for one seed).
    pub std: Vec<f64>,
}

impl CaseSummary {
    /// Mean of KPI `name`.
    pub fn mean_of(&self, name: &str) -> f64 {
        KpiRow::NAMES.iter().position(|n| *n == name).map(|i| self.mean[i]).unwrap_or(f64::NAN)
    }
    /// Spread of KPI `name`.
    pub fn std_of(&self, name: &str) -> f64 {
        KpiRow::NAMES.iter().position(|n| *n == name).map(|i| self.std[i]).unwrap_or(f64::NAN)
    }
}

/// Mean and spread per case, in plan order.
pub fn summarise(plan: &Plan, results: &[RunResult]) -> Vec<CaseSummary> {
    plan.cases
        .iter()
        .map(|c| {
            let mine: Vec<&RunResult> = results.iter().filter(|r| r.case_index == c.index).collect();
            let ok: Vec<[f64; KpiRow::N]> =
                mine.iter().filter(|r| r.error.is_none()).map(|r| r.kpis.values()).collect();
            let n = ok.len();
            let mut mean = vec![f64::NAN; KpiRow::NAMES.len()];
            let mut std = vec![f64::NAN; KpiRow::NAMES.len()];
            if n > 0 {
                for j in 0..KpiRow::NAMES.len() {
                    let m = ok.iter().map(|v| v[j]).sum::<f64>() / n as f64;
                    mean[j] = m;
                    std[j] = if n > 1 {
                        (ok.iter().map(|v| (v[j] - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
                    } else {
                        0.0
                    };
                }
            }
            CaseSummary { index: c.index, label: c.label.clone(), seeds: n, failed: mine.len() - n, mean, std }
        })
        .collect()
}

/// The outcome of one expectation.
#[derive(Debug, Clone, Serialize)]
pub struct CheckOutcome {
    /// Human-readable statement of the check.
    pub what: String,
    /// The value found (ratio, reduction, or the KPI) [-] or SI.
    pub value: f64,
    /// True when the expectation holds.
    pub passed: bool,
}

fn find<'a>(s: &'a [CaseSummary], label: &str) -> Option<&'a CaseSummary> {
    s.iter().find(|c| c.label == label)
}

fn selected<'a>(s: &'a [CaseSummary], labels: &[String]) -> Vec<&'a CaseSummary> {
    if labels.is_empty() {
        s.iter().collect()
    } else {
        labels.iter().filter_map(|l| find(s, l)).collect()
    }
}

/// Evaluate the study's expectations on the summaries (cases missing from a reduced run are skipped).
pub fn check(expect: &[Expectation], s: &[CaseSummary]) -> Vec<CheckOutcome> {
    let mut out = Vec::new();
    for e in expect {
        match e {
            Expectation::Increasing { kpi, cases, tolerance } => {
                let sel = selected(s, cases);
                if sel.len() < 2 {
                    continue;
                }
                let vals: Vec<f64> = sel.iter().map(|c| c.mean_of(kpi)).collect();
                let mut worst = f64::INFINITY;
                let mut ok = vals.iter().all(|v| v.is_finite());
                for w in vals.windows(2) {
                    let ratio = w[1] / w[0];
                    worst = worst.min(ratio);
                    ok &= w[1] >= w[0] * (1.0 - tolerance);
                }
                let labels: Vec<&str> = sel.iter().map(|c| c.label.as_str()).collect();
                out.push(CheckOutcome {
                    what: format!(
                        "{kpi} rises over {} (smallest neighbour ratio, tolerance {tolerance})",
                        labels.join(" → ")
                    ),
                    value: worst,
                    passed: ok,
                });
            }
            Expectation::Reduction { kpi, from, to, at_least } => {
                let (Some(a), Some(b)) = (find(s, from), find(s, to)) else { continue };
                let red = 1.0 - b.mean_of(kpi) / a.mean_of(kpi);
                out.push(CheckOutcome {
                    what: format!("{kpi}: {to} reduces {from} by ≥ {:.1} %", at_least * 100.0),
                    value: red,
                    passed: red.is_finite() && red >= *at_least,
                });
            }
            Expectation::Spread { kpi, cases, at_least } => {
                let sel = selected(s, cases);
                if sel.len() < 2 {
                    continue;
                }
                let vals: Vec<f64> = sel.iter().map(|c| c.mean_of(kpi)).collect();
                let max = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let min = vals.iter().cloned().fold(f64::INFINITY, f64::min);
                let ratio = max / min;
                out.push(CheckOutcome {
                    what: format!("{kpi}: max/min over the cases ≥ {at_least}"),
                    value: ratio,
                    passed: ratio.is_finite() && ratio >= *at_least,
                });
            }
            Expectation::AtMost { kpi, case, value } => {
                let Some(c) = find(s, case) else { continue };
                let v = c.mean_of(kpi);
                out.push(CheckOutcome {
                    what: format!("{kpi} of {case} ≤ {value} {}", KpiRow::unit(kpi)),
                    value: v,
                    passed: v.is_finite() && v <= *value,
                });
            }
        }
    }
    out
}

/// A CSV field, quoted when it holds a comma or a quote.
pub fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn header_name(name: &str) -> String {
    let unit = KpiRow::unit(name).replace(' ', "").replace('/', "_per_");
    if unit == "-" {
        name.to_string()
    } else {
        format!("{name}_{unit}")
    }
}

/// `kpis.csv` text.
pub fn kpis_csv(results: &[RunResult]) -> String {
    let mut s = String::from("case_index,label,seed,error");
    for n in KpiRow::NAMES {
        let _ = write!(s, ",{}", header_name(n));
    }
    s.push('\n');
    for r in results {
        let _ = write!(
            s,
            "{},{},{},{}",
            r.case_index,
            csv_field(&r.label),
            r.seed,
            csv_field(r.error.as_deref().unwrap_or(""))
        );
        for v in r.kpis.values() {
            let _ = write!(s, ",{v:.6e}");
        }
        s.push('\n');
    }
    s
}

/// `summary.csv` text.
pub fn summary_csv(sum: &[CaseSummary]) -> String {
    let mut s = String::from("case_index,label,seeds,failed");
    for n in KpiRow::NAMES {
        let h = header_name(n);
        let _ = write!(s, ",{h}_mean,{h}_std");
    }
    s.push('\n');
    for c in sum {
        let _ = write!(s, "{},{},{},{}", c.index, csv_field(&c.label), c.seeds, c.failed);
        for j in 0..KpiRow::NAMES.len() {
            let _ = write!(s, ",{:.6e},{:.6e}", c.mean[j], c.std[j]);
        }
        s.push('\n');
    }
    s
}

/// Display scale and unit of an SI unit (m → mm, W → kW, N → kN, N m → kN m, rad → deg).
pub fn display(unit: &str) -> (f64, &'static str) {
    match unit {
        "m" => (1e3, "mm"),
        "m/s" => (1.0, "m/s"),
        "W" => (1e-3, "kW"),
        "N" => (1e-3, "kN"),
        "N m" => (1e-3, "kN m"),
        "rad" => (180.0 / std::f64::consts::PI, "deg"),
        _ => (1.0, "-"),
    }
}

/// The headline columns of `summary.md` after the accuracy KPIs (the first [`ACCURACY_KPIS`] of
/// `KpiRow::NAMES`: radial, axial, root speed, blade angle).
const HEADLINE_KPIS: [&str; 13] = [
    "mean_power_total",
    "stroke_xy_x",
    "stroke_xy_y",
    "stroke_cog",
    "max_gyro_angle",
    "max_force_xy",
    "max_force_cog",
    "max_torque_gyro",
    "max_torque_drive",
    "min_tugger_tension",
    "max_uqc_moment_z",
    "mean_wind_roll_moment",
    "mean_wind_yaw_moment",
];

/// How many of `KpiRow::NAMES` are the accuracy KPIs that open `summary.md`.
const ACCURACY_KPIS: usize = 6;

/// The columns of `summary.md`, in order: the accuracy KPIs, then the headline ones.
pub fn table_kpis() -> impl Iterator<Item = &'static str> {
    KpiRow::NAMES[..ACCURACY_KPIS].iter().copied().chain(HEADLINE_KPIS)
}

/// `summary.md` text: mean ± std per case in display units.
pub fn summary_md(title: &str, sum: &[CaseSummary], study: &[StudyValue]) -> String {
    let mut s = format!("### {title}\n\n| KPI |");
    for c in sum {
        let _ = write!(s, " {} |", c.label);
    }
    s.push_str("\n|---|");
    for _ in sum {
        s.push_str("---|");
    }
    s.push('\n');
    for k in table_kpis() {
        let (scale, unit) = display(KpiRow::unit(k));
        let _ = write!(s, "| {k} [{unit}] |");
        for c in sum {
            let m = c.mean_of(k) * scale;
            let d = c.std_of(k) * scale;
            let quoted = study
                .iter()
                .find(|v| v.applies_to(&c.label) && v.kpi == k)
                .map(|v| format!(" (study {})", fmt_sig(v.value * scale)))
                .unwrap_or_default();
            if c.seeds > 1 {
                let _ = write!(s, " {} ± {}{quoted} |", fmt_sig(m), fmt_sig(d));
            } else {
                let _ = write!(s, " {}{quoted} |", fmt_sig(m));
            }
        }
        s.push('\n');
    }
    let _ = write!(s, "| seeds (failed) |");
    for c in sum {
        let _ = write!(s, " {} ({}) |", c.seeds, c.failed);
    }
    s.push('\n');
    s
}

/// Three significant digits, no exponent for the magnitudes of the tables (0.0123, 1.23, 123, 1230);
/// magnitudes below 1e-6 of the table's unit (1 µm, 1 mW, 1 mN: round-off, e.g. the 1.8e-321 kW of a
/// gyroscope pair that never moved) print as 0, above 1e9 in exponent form.
pub fn fmt_sig(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() < 1e-6 {
        return "0".into();
    }
    if v.abs() >= 1e9 {
        return format!("{v:.2e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

/// `checks.csv` text.
pub fn checks_csv(checks: &[CheckOutcome]) -> String {
    let mut s = String::from("check,value,passed\n");
    for c in checks {
        let _ = writeln!(s, "{},{:.6},{}", csv_field(&c.what), c.value, c.passed);
    }
    s
}

/// One panel of a study's figure: its caption and axis, its bars (KPI name, legend; coloured in the order of
/// [`PALETTE`]), and a limit drawn as a line (the KPI holding it, its legend).
struct Panel {
    caption: &'static str,
    y_desc: &'static str,
    series: &'static [(&'static str, &'static str)],
    limit: Option<(&'static str, &'static str)>,
}

/// The bars' colours, in series order: blue, light blue, orange, light orange.
const PALETTE: [plotters::style::RGBColor; 4] = [
    plotters::style::RGBColor(31, 119, 180),
    plotters::style::RGBColor(158, 202, 225),
    plotters::style::RGBColor(255, 127, 14),
    plotters::style::RGBColor(253, 208, 162),
];

/// The four panels of every study's figure, left to right, top to bottom.
const PANELS: [Panel; 4] = [
    Panel {
        caption: "Blade root error (mean over seeds, ±1σ)",
        y_desc: "error [mm]",
        series: &[
            ("max_radial_error", "max radial"),
            ("rms_radial_error", "RMS radial"),
            ("max_axial_error", "max axial"),
            ("rms_axial_error", "RMS axial"),
        ],
        limit: None,
    },
    Panel {
        caption: "Mean actuator power |F v|, |T ω|",
        y_desc: "power [kW]",
        series: &[
            ("mean_power_total", "total"),
            ("mean_power_xy", "XY table"),
            ("mean_power_cog", "COG shift"),
            ("mean_power_gyro", "gyroscopes"),
        ],
        limit: None,
    },
    Panel {
        caption: "Minimum tugger tension",
        y_desc: "tension [kN]",
        series: &[("min_tugger_tension", "min tension")],
        limit: None,
    },
    Panel {
        caption: "Maximum UQC moment about z",
        y_desc: "moment [kN m]",
        series: &[("max_uqc_moment_z", "max |M_z|")],
        limit: Some(("uqc_slip_limit", "slip limit (eq. 2.4)")),
    },
];

/// Draw one panel of grouped bars with ±σ whiskers.
fn panel<DB: plotters::prelude::DrawingBackend>(
    area: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
    sum: &[CaseSummary],
    study: &[StudyValue],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    let Panel { caption, y_desc, series, limit } = *p;
    let n = sum.len().max(1);
    let g = series.len().max(1) as f64;
    let width = 0.8 / g;
    let (scale, _) = display(KpiRow::unit(series[0].0));
    let mut ymax: f64 = 0.0;
    for c in sum {
        for &(kpi, _) in series {
            let v = (c.mean_of(kpi) + c.std_of(kpi)) * scale;
            if v.is_finite() {
                ymax = ymax.max(v);
            }
        }
        for v in study.iter().filter(|v| v.applies_to(&c.label) && series.iter().any(|&(kpi, _)| kpi == v.kpi)) {
            ymax = ymax.max(v.value * scale);
        }
        if let Some((k, _)) = limit {
            let v = c.mean_of(k) * scale;
            if v.is_finite() {
                ymax = ymax.max(v);
            }
        }
    }
    if ymax <= 0.0 {
        ymax = 1.0;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(8)
        .margin_bottom(40)
        .x_label_area_size(10)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..ymax * 1.4)
        .map_err(|e| anyhow::anyhow!("chart: {e}"))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .x_labels(0)
        .y_desc(y_desc)
        .draw()
        .map_err(|e| anyhow::anyhow!("chart mesh: {e}"))?;
    for (j, &(kpi, legend)) in series.iter().enumerate() {
        let off = -0.4 + width * (j as f64 + 0.5);
        let color = PALETTE[j % PALETTE.len()];
        let bars: Vec<(f64, f64, f64)> = sum
            .iter()
            .enumerate()
            .map(|(i, c)| (i as f64 + off, c.mean_of(kpi) * scale, c.std_of(kpi) * scale))
            .filter(|(_, m, _)| m.is_finite())
            .collect();
        chart
            .draw_series(
                bars.iter()
                    .map(|&(x, m, _)| Rectangle::new([(x - width / 2.0, 0.0), (x + width / 2.0, m)], color.filled())),
            )
            .map_err(|e| anyhow::anyhow!("chart bars: {e}"))?
            .label(legend)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], color.filled()));
        chart
            .draw_series(
                bars.iter()
                    .filter(|(_, _, d)| *d > 0.0)
                    .map(|&(x, m, d)| ErrorBar::new_vertical(x, (m - d).max(0.0), m, m + d, BLACK.stroke_width(1), 6)),
            )
            .map_err(|e| anyhow::anyhow!("chart whiskers: {e}"))?;
    }
    let marks: Vec<(f64, f64)> = series
        .iter()
        .enumerate()
        .flat_map(|(j, &(kpi, _))| {
            let off = -0.4 + width * (j as f64 + 0.5);
            sum.iter().enumerate().filter_map(move |(i, c)| {
                study.iter().find(|v| v.applies_to(&c.label) && v.kpi == kpi).map(|v| (i as f64 + off, v.value * scale))
            })
        })
        .collect();
    if !marks.is_empty() {
        chart
            .draw_series(marks.iter().map(|&p| TriangleMarker::new(p, 7, BLACK.filled())))
            .map_err(|e| anyhow::anyhow!("chart study marks: {e}"))?
            .label("study (van der Bend 2023)")
            .legend(|(x, y)| TriangleMarker::new((x + 5, y), 5, BLACK.filled()));
    }
    if let Some((k, legend)) = limit {
        let pts: Vec<(f64, f64)> =
            sum.iter().enumerate().map(|(i, c)| (i as f64, c.mean_of(k) * scale)).filter(|p| p.1.is_finite()).collect();
        chart
            .draw_series(
                pts.iter().map(|&(x, y)| PathElement::new(vec![(x - 0.45, y), (x + 0.45, y)], RED.stroke_width(2))),
            )
            .map_err(|e| anyhow::anyhow!("chart limit: {e}"))?
            .label(legend)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 12, y)], RED.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| anyhow::anyhow!("chart legend: {e}"))?;
    // Case labels under each group, drawn on the whole figure at the group's pixel position.
    for (i, c) in sum.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64, 0.0));
        let style = TextStyle::from(("sans-serif", 12).into_font()).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ));
        root.draw(&Text::new(c.label.clone(), (px, py + 6), style))
            .map_err(|e| anyhow::anyhow!("chart labels: {e}"))?;
    }
    Ok(())
}

/// Draw the four-panel figure of a study as SVG at `path`.
pub fn chart(path: &Path, title: &str, sum: &[CaseSummary], study: &[StudyValue]) -> Result<()> {
    use plotters::prelude::*;
    let root = SVGBackend::new(path, (1400, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("chart: {e}"))?;
    let (top, body) = root.split_vertically(36);
    top.titled(title, ("sans-serif", 22)).map_err(|e| anyhow::anyhow!("chart title: {e}"))?;
    for (area, p) in body.split_evenly((2, 2)).iter().zip(&PANELS) {
        panel(area, &root, p, sum, study)?;
    }
    root.present().map_err(|e| anyhow::anyhow!("cannot write chart {}: {e}", path.display()))?;
    Ok(())
}

/// Everything [`write_all`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The summaries.
    pub summary: Vec<CaseSummary>,
    /// The checks.
    pub checks: Vec<CheckOutcome>,
    /// The chart file.
    pub chart: PathBuf,
}

/// Write every output file of a finished study into `out`.
pub fn write_all(plan: &Plan, results: &[RunResult], out: &Path) -> Result<Written> {
    let summary = summarise(plan, results);
    let checks = check(&plan.spec.expect, &summary);
    let w = |name: &str, text: String| -> Result<()> {
        let p = out.join(name);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))
    };
    w("kpis.csv", kpis_csv(results))?;
    w("summary.csv", summary_csv(&summary))?;
    let title = if plan.spec.title.is_empty() {
        plan.spec.name.clone()
    } else {
        format!("{}: {}", plan.spec.name, plan.spec.title)
    };
    let title = if plan.quick { format!("{title} (quick)") } else { title };
    w("summary.md", summary_md(&title, &summary, &plan.spec.study_values))?;
    w("checks.csv", checks_csv(&checks))?;
    let chart_path = out.join(format!("{}.svg", plan.spec.name));
    if let Some(wk) = crate::workability::summarise(plan, results) {
        // A grid of tens of cells is read from the workability tables and figures, not from bar charts.
        wk.write(out)?;
    } else {
        chart(&chart_path, &title, &summary, &plan.spec.study_values)?;
    }
    Ok(Written { summary, checks, chart: chart_path })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{PlanOptions, StudySpec};

    #[test]
    fn numbers_get_three_significant_digits_and_round_off_stays_short() {
        assert_eq!(fmt_sig(0.0123456), "0.0123");
        assert_eq!(fmt_sig(1.23456), "1.23");
        assert_eq!(fmt_sig(1234.5), "1234"); // an integer above 100
        assert_eq!(fmt_sig(0.0), "0");
        // A gyroscope power of 2.2e-300 kW or a denormal 1.81e-321 kW (round-off of a pair that never moved) is
        // neither 300 zeros nor an exponent: 0, as is anything below 1e-6 of the display unit.
        assert_eq!(fmt_sig(2.22e-300), "0");
        assert_eq!(fmt_sig(1.81e-321), "0");
        assert_eq!(fmt_sig(-4e-7), "0");
        assert_eq!(fmt_sig(2e-6), "0.00000200");
        assert_eq!(fmt_sig(3.2e9), "3.20e9");
    }

    fn result(case: usize, label: &str, seed: u64, e: f64) -> RunResult {
        RunResult {
            case_index: case,
            label: label.into(),
            seed,
            kpis: KpiRow { max_radial_error: e, ..Default::default() },
            fingerprint: String::new(),
            runner: "test".into(),
            wall_time: 0.0,
            sim_time: 0.0,
            error: None,
        }
    }

    fn plan() -> Plan {
        StudySpec::parse("name=\"t\"\nseeds=[1,2]\nwarmup=0.0\n[sweep]\nkey=\"wind.mean_speed\"\nvalues=[9.0,12.0]\n")
            .unwrap()
            .plan(None, &PlanOptions::default())
            .unwrap()
    }

    #[test]
    fn mean_and_sample_spread_over_seeds() {
        let p = plan();
        let r = vec![result(0, "9", 1, 0.1), result(0, "9", 2, 0.3), result(1, "12", 1, 0.5), result(1, "12", 2, 0.5)];
        let s = summarise(&p, &r);
        // mean (0.1+0.3)/2 = 0.2, sample std √(((−0.1)²+0.1²)/1) = 0.1414…
        assert!((s[0].mean_of("max_radial_error") - 0.2).abs() < 1e-12);
        assert!((s[0].std_of("max_radial_error") - 0.02f64.sqrt()).abs() < 1e-12);
        assert_eq!(s[1].std_of("max_radial_error"), 0.0);
        let checks = check(
            &[
                Expectation::Increasing { kpi: "max_radial_error".into(), cases: vec![], tolerance: 0.0 },
                Expectation::Reduction {
                    kpi: "max_radial_error".into(),
                    from: "12".into(),
                    to: "9".into(),
                    at_least: 0.5,
                },
                Expectation::Spread { kpi: "max_radial_error".into(), cases: vec![], at_least: 3.0 },
                Expectation::AtMost { kpi: "max_radial_error".into(), case: "9".into(), value: 0.06 },
            ],
            &s,
        );
        assert!(checks[0].passed, "{checks:?}");
        assert!(checks[1].passed && (checks[1].value - 0.6).abs() < 1e-12, "{checks:?}");
        assert!(!checks[2].passed && (checks[2].value - 2.5).abs() < 1e-12, "{checks:?}");
        assert!(!checks[3].passed);
        let csv = summary_csv(&s);
        assert!(csv.lines().next().unwrap().contains("max_radial_error_m_mean"));
        assert_eq!(csv.lines().count(), 3);
        let sv = [study_value_for_case_9()];
        let md = summary_md("t", &s, &sv);
        assert!(md.contains("| max_radial_error [mm] | 200 ± 141 (study 60.0) | 500 ± 0 |"), "{md}");
        // `also`: the same figure beside another case too.
        let sv = [StudyValue { also: vec!["12".into()], ..sv[0].clone() }];
        let md = summary_md("t", &s, &sv);
        assert!(md.contains("| max_radial_error [mm] | 200 ± 141 (study 60.0) | 500 ± 0 (study 60.0) |"), "{md}");
    }

    /// The study's 60 mm max radial error beside case "9".
    fn study_value_for_case_9() -> StudyValue {
        StudyValue {
            case: "9".into(),
            kpi: "max_radial_error".into(),
            value: 0.06,
            source: String::new(),
            also: Vec::new(),
        }
    }

    #[test]
    fn the_chart_is_an_svg_with_every_case_label() {
        let p = plan();
        let r = vec![result(0, "9", 1, 0.1), result(0, "9", 2, 0.3), result(1, "12", 1, 0.5), result(1, "12", 2, 0.4)];
        let s = summarise(&p, &r);
        let dir = std::env::temp_dir().join(format!("hmc-studies-chart-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.svg");
        let sv = [study_value_for_case_9()];
        chart(&path, "test", &s, &sv).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        // plotters writes each text's content on its own line.
        let texts: Vec<&str> = svg.lines().map(str::trim).collect();
        assert!(svg.starts_with("<svg") && texts.contains(&"9") && texts.contains(&"12"), "labels missing");
        assert!(svg.contains("Blade root error"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
