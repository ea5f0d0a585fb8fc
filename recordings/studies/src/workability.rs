//! Workability of a grid study (issue #18): per cell (controller × wind speed × direction) the probability of
//! a mating window over the seeds, the fraction of time within tolerance and the max/RMS errors of table 5.2,
//! each with a 95 % confidence interval over the seeds, and the limiting wind speed per controller and
//! direction.
//!
//! - Window probability p̂ = k/n (k runs of n with a window, [`hmc_mcap::kpi::KpiRow::mating_window`]); its interval
//!   is **Wilson's score interval** (z = 1.96), which stays inside [0, 1] and is not degenerate at k = 0 or
//!   k = n, unlike the normal approximation.
//! - Fraction within tolerance and the errors: mean over the seeds ± t₀.₉₇₅,ₙ₋₁ · s/√n (Student t; the
//!   seeds are independent turbulence realisations), clipped to [0, 1] for the fraction.
//! - Limiting wind speed of a controller and direction: the highest grid speed U such that the window
//!   probability is ≥ `mating.target_probability` at U and at every lower grid speed. Given three ways: from
//!   p̂ (the estimate), from Wilson's lower bound (conservative: workable with 95 % confidence) and from its
//!   upper bound (optimistic: not shown unworkable). Below the lowest speed it is `< U₀`; when every speed
//!   passes, `≥ U_max` (the grid ends there).
//!
//! Files: `workability.csv` (one row per cell), `workability-limits.csv` (one row per controller and
//! direction), `workability.md`, `workability.svg` (window probability vs wind speed, one curve per controller,
//! a panel per direction) and `workability-heatmap.svg` (speed × direction, a panel per controller).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{anyhow, Context, Result};

use crate::engine::RunResult;
use crate::spec::Plan;

/// The scenario key of the wind-speed axis.
pub const SPEED_KEY: &str = "wind.mean_speed";
/// z of the two-sided 95 % normal quantile (Wilson interval).
pub const Z95: f64 = 1.959_963_984_540_054;

/// Wilson score interval of k successes in n trials at normal quantile z: (low, high); (0, 1) for n = 0.
pub fn wilson(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let den = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / den;
    let half = z / den * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    // Exactly 0 / 1 at the ends (the closed form gives them up to round-off).
    let lo = if k == 0 { 0.0 } else { (centre - half).max(0.0) };
    let hi = if k == n { 1.0 } else { (centre + half).min(1.0) };
    (lo, hi)
}

/// Two-sided 95 % Student t quantile t₀.₉₇₅ for `df` degrees of freedom (table for 1–30, then 1.96).
pub fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        d if d <= 30 => T[d - 1],
        _ => Z95,
    }
}

/// Mean and 95 % half-width (Student t) of `v`; half-width 0 for one value, NaN for none.
pub fn mean_ci(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (m, 0.0);
    }
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    (m, t975(n - 1) * s / (n as f64).sqrt())
}

/// The KPIs summarised per cell, besides the window probability: (KPI name, display scale, display unit).
pub const CELL_KPIS: [(&str, f64, &str); 5] = [
    ("within_tolerance_fraction", 1.0, "-"),
    ("max_radial_error", 1e3, "mm"),
    ("rms_radial_error", 1e3, "mm"),
    ("max_axial_error", 1e3, "mm"),
    ("rms_axial_error", 1e3, "mm"),
];

/// One cell: a controller (case group) at one wind speed and one direction (the other grid coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Case index.
    pub case_index: usize,
    /// Controller (the case's group).
    pub controller: String,
    /// Mean wind speed [m/s].
    pub speed: f64,
    /// The other grid coordinates, as a label ("30 deg"; "-" when there are none).
    pub direction: String,
    /// Runs finished without error.
    pub seeds: usize,
    /// Runs that failed.
    pub failed: usize,
    /// Runs with a mating window.
    pub windows: usize,
    /// Window probability k/n.
    pub p: f64,
    /// Wilson 95 % interval of p.
    pub p_ci: (f64, f64),
    /// Mean and 95 % half-width of each of [`CELL_KPIS`] (SI units).
    pub kpis: Vec<(f64, f64)>,
    /// The target probability of the cell's scenario.
    pub target: f64,
}

/// A limiting wind speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// Not workable even at the lowest grid speed (given).
    Below(f64),
    /// Workable up to this speed, not at the next grid speed.
    At(f64),
    /// Workable at every grid speed, the highest given.
    AtLeast(f64),
}

impl Limit {
    /// As text: `< 6`, `12`, `≥ 20` [m/s].
    pub fn text(&self) -> String {
        match self {
            Limit::Below(u) => format!("< {}", fmt_u(*u)),
            Limit::At(u) => fmt_u(*u),
            Limit::AtLeast(u) => format!("≥ {}", fmt_u(*u)),
        }
    }
    /// As CSV fields: kind and speed.
    fn csv(&self) -> String {
        match self {
            Limit::Below(u) => format!("below,{}", fmt_u(*u)),
            Limit::At(u) => format!("at,{}", fmt_u(*u)),
            Limit::AtLeast(u) => format!("at_least,{}", fmt_u(*u)),
        }
    }
}

fn fmt_u(u: f64) -> String {
    if u == u.trunc() {
        format!("{}", u as i64)
    } else {
        format!("{u}")
    }
}

/// The limiting speed of cells sorted by speed, with `ok(cell)` saying whether a cell is workable.
pub fn limit(cells: &[&Cell], ok: impl Fn(&Cell) -> bool) -> Option<Limit> {
    let first = cells.first()?;
    let mut last_ok = None;
    for c in cells {
        if ok(c) {
            last_ok = Some(c.speed);
        } else {
            return Some(match last_ok {
                None => Limit::Below(first.speed),
                Some(u) => Limit::At(u),
            });
        }
    }
    last_ok.map(Limit::AtLeast)
}

/// Limiting speeds of one controller in one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Controller.
    pub controller: String,
    /// Direction label.
    pub direction: String,
    /// The target probability.
    pub target: f64,
    /// From p̂.
    pub estimate: Limit,
    /// From Wilson's lower bound.
    pub conservative: Limit,
    /// From Wilson's upper bound.
    pub optimistic: Limit,
}

/// The workability tables of a finished grid study.
#[derive(Debug, Clone)]
pub struct Workability {
    /// The study's name and title.
    pub title: String,
    /// Every cell, in plan order.
    pub cells: Vec<Cell>,
    /// Per controller and direction.
    pub limits: Vec<Limits>,
    /// Controllers in study order.
    pub controllers: Vec<String>,
    /// Directions in grid order.
    pub directions: Vec<String>,
    /// Speeds in grid order.
    pub speeds: Vec<f64>,
}

/// Whether `plan` is a workability study (a grid with a wind-speed axis).
pub fn applies(plan: &Plan) -> bool {
    plan.spec.grid.iter().any(|a| a.key == SPEED_KEY)
}

/// Summarise a grid study; `None` when it has no wind-speed axis.
pub fn summarise(plan: &Plan, results: &[RunResult]) -> Option<Workability> {
    let si = plan.spec.grid.iter().position(|a| a.key == SPEED_KEY)?;
    let mut cells = Vec::new();
    let mut controllers: Vec<String> = Vec::new();
    let mut directions: Vec<String> = Vec::new();
    let mut speeds: Vec<f64> = Vec::new();
    for case in &plan.cases {
        let speed = case.coords[si];
        let others: Vec<String> = plan
            .spec
            .grid
            .iter()
            .zip(&case.coords)
            .enumerate()
            .filter(|(i, _)| *i != si)
            .map(|(_, (a, v))| if a.unit.is_empty() { fmt_u(*v) } else { format!("{} {}", fmt_u(*v), a.unit) })
            .collect();
        let direction = if others.is_empty() { "-".to_string() } else { others.join(", ") };
        let controller = if case.group.is_empty() { "-".to_string() } else { case.group.clone() };
        if !controllers.contains(&controller) {
            controllers.push(controller.clone());
        }
        if !directions.contains(&direction) {
            directions.push(direction.clone());
        }
        if !speeds.contains(&speed) {
            speeds.push(speed);
        }
        let mine: Vec<&RunResult> = results.iter().filter(|r| r.case_index == case.index).collect();
        let ok: Vec<&RunResult> = mine.iter().copied().filter(|r| r.error.is_none()).collect();
        let n = ok.len();
        let k = ok.iter().filter(|r| r.kpis.mating_window >= 0.5).count();
        let kpis = CELL_KPIS
            .iter()
            .map(|(name, _, _)| {
                let v: Vec<f64> = ok.iter().filter_map(|r| r.kpis.get(name)).collect();
                mean_ci(&v)
            })
            .collect();
        let target = plan
            .runs
            .iter()
            .find(|r| r.case.index == case.index)
            .map(|r| r.scenario.mating.target_probability)
            .unwrap_or(f64::NAN);
        cells.push(Cell {
            case_index: case.index,
            controller,
            speed,
            direction,
            seeds: n,
            failed: mine.len() - n,
            windows: k,
            p: if n > 0 { k as f64 / n as f64 } else { f64::NAN },
            p_ci: wilson(k, n, Z95),
            kpis,
            target,
        });
    }
    let mut limits = Vec::new();
    for c in &controllers {
        for d in &directions {
            let mut row: Vec<&Cell> = cells.iter().filter(|x| &x.controller == c && &x.direction == d).collect();
            row.sort_by(|a, b| a.speed.total_cmp(&b.speed));
            let Some(target) = row.first().map(|x| x.target) else { continue };
            let (Some(estimate), Some(conservative), Some(optimistic)) = (
                limit(&row, |x| x.seeds > 0 && x.p >= target),
                limit(&row, |x| x.seeds > 0 && x.p_ci.0 >= target),
                limit(&row, |x| x.seeds > 0 && x.p_ci.1 >= target),
            ) else {
                continue;
            };
            limits.push(Limits {
                controller: c.clone(),
                direction: d.clone(),
                target,
                estimate,
                conservative,
                optimistic,
            });
        }
    }
    let title = if plan.spec.title.is_empty() {
        plan.spec.name.clone()
    } else {
        format!("{}: {}", plan.spec.name, plan.spec.title)
    };
    let title = if plan.quick { format!("{title} (quick)") } else { title };
    Some(Workability { title, cells, limits, controllers, directions, speeds })
}

impl Workability {
    /// `workability.csv`: one row per cell, SI units.
    pub fn cells_csv(&self) -> String {
        let mut s = String::from("case,controller,speed_m_per_s,direction,seeds,failed,windows,window_probability,window_probability_lo95,window_probability_hi95,target_probability");
        for (k, _, _) in CELL_KPIS {
            let unit = hmc_mcap::kpi::KpiRow::unit(k);
            let _ = write!(s, ",{k}_{u}_mean,{k}_{u}_ci95", u = unit.replace('-', "1").replace(' ', "_"));
        }
        s.push('\n');
        for c in &self.cells {
            let _ = write!(
                s,
                "{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{:.6}",
                c.case_index,
                crate::report::csv_field(&c.controller),
                fmt_u(c.speed),
                crate::report::csv_field(&c.direction),
                c.seeds,
                c.failed,
                c.windows,
                c.p,
                c.p_ci.0,
                c.p_ci.1,
                c.target
            );
            for (m, h) in &c.kpis {
                let _ = write!(s, ",{m:.6},{h:.6}");
            }
            s.push('\n');
        }
        s
    }

    /// `workability-limits.csv`: one row per controller and direction.
    pub fn limits_csv(&self) -> String {
        let mut s = String::from(
            "controller,direction,target_probability,estimate,estimate_m_per_s,conservative,conservative_m_per_s,optimistic,optimistic_m_per_s\n",
        );
        for l in &self.limits {
            let _ = writeln!(
                s,
                "{},{},{:.6},{},{},{}",
                crate::report::csv_field(&l.controller),
                crate::report::csv_field(&l.direction),
                l.target,
                l.estimate.csv(),
                l.conservative.csv(),
                l.optimistic.csv()
            );
        }
        s
    }

    fn cell(&self, controller: &str, direction: &str, speed: f64) -> Option<&Cell> {
        self.cells.iter().find(|c| c.controller == controller && c.direction == direction && c.speed == speed)
    }

    /// A Markdown table of the grid: a row per controller and direction, a column per speed, `text` in each
    /// cell that ran ("–" where none did).
    fn grid(&self, s: &mut String, text: impl Fn(&Cell) -> String) {
        let _ = write!(s, "| controller | direction |");
        for u in &self.speeds {
            let _ = write!(s, " {} m/s |", fmt_u(*u));
        }
        let _ = writeln!(s, "\n|---|---|{}", "---|".repeat(self.speeds.len()));
        for c in &self.controllers {
            for d in &self.directions {
                let _ = write!(s, "| {c} | {d} |");
                for u in &self.speeds {
                    match self.cell(c, d, *u) {
                        Some(x) => {
                            let _ = write!(s, " {} |", text(x));
                        }
                        None => s.push_str(" – |"),
                    }
                }
                s.push('\n');
            }
        }
    }

    /// `workability.md`: the limits, then the window probability per cell, then the errors.
    pub fn markdown(&self) -> String {
        let mut s = format!("### {}\n\n", self.title);
        let target = self.limits.first().map(|l| l.target).unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "**Limiting mean wind speed [m/s]** (highest U with window probability ≥ {:.0} % there and at every lower U; \
             conservative: Wilson 95 % lower bound ≥ target, optimistic: upper bound ≥ target)\n",
            target * 100.0
        );
        s.push_str("| controller | direction | estimate | conservative | optimistic |\n|---|---|---|---|---|\n");
        for l in &self.limits {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                l.controller,
                l.direction,
                l.estimate.text(),
                l.conservative.text(),
                l.optimistic.text()
            );
        }
        let _ = writeln!(s, "\n**Window probability** k/n [Wilson 95 % interval]\n");
        self.grid(&mut s, |x| format!("{}/{} [{:.2}, {:.2}]", x.windows, x.seeds, x.p_ci.0, x.p_ci.1));
        for (j, (k, scale, unit)) in CELL_KPIS.iter().enumerate() {
            let _ = writeln!(s, "\n**{k}** [{unit}], mean ± 95 % half-width (Student t) over the seeds\n");
            self.grid(&mut s, |x| {
                let (m, h) = x.kpis[j];
                format!("{} ± {}", crate::report::fmt_sig(m * scale), crate::report::fmt_sig(h * scale))
            });
        }
        let failed: usize = self.cells.iter().map(|c| c.failed).sum();
        let runs: usize = self.cells.iter().map(|c| c.seeds + c.failed).sum();
        let _ = writeln!(s, "\n{runs} runs in {} cells, {failed} failed.", self.cells.len());
        s
    }

    /// Write the CSVs, the Markdown and both figures into `out`.
    pub fn write(&self, out: &Path) -> Result<()> {
        let w = |name: &str, text: String| -> Result<()> {
            let p = out.join(name);
            std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))
        };
        w("workability.csv", self.cells_csv())?;
        w("workability-limits.csv", self.limits_csv())?;
        w("workability.md", self.markdown())?;
        self.curves_svg(&out.join("workability.svg"))?;
        self.heatmap_svg(&out.join("workability-heatmap.svg"))?;
        Ok(())
    }

    /// Window probability vs wind speed, one curve per controller (Wilson intervals as whiskers), one panel per
    /// direction, with the target probability as a dashed line.
    pub fn curves_svg(&self, path: &Path) -> Result<()> {
        use plotters::prelude::*;
        let e = |e: &dyn std::fmt::Display| anyhow!("workability chart {}: {e}", path.display());
        let nd = self.directions.len().max(1);
        let root = SVGBackend::new(path, (560 * nd as u32, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (top, body) = root.split_vertically(36);
        top.titled(&self.title, ("sans-serif", 18)).map_err(|x| e(&x))?;
        let panels = body.split_evenly((1, nd));
        let (umin, umax) =
            self.speeds.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), u| (a.min(*u), b.max(*u)));
        let pad = if umax > umin { 0.05 * (umax - umin) } else { 1.0 };
        let target = self.limits.first().map(|l| l.target).unwrap_or(0.9);
        for (panel, d) in panels.iter().zip(&self.directions) {
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("direction {d}"), ("sans-serif", 15))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(50)
                .build_cartesian_2d((umin - pad)..(umax + pad), -0.02f64..1.05)
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_desc("mean wind speed U [m/s]")
                .y_desc("P(mating window)")
                .draw()
                .map_err(|x| e(&x))?;
            let tl = vec![(umin - pad, target), (umax + pad, target)];
            chart
                .draw_series(DashedLineSeries::new(tl, 6, 4, BLACK.stroke_width(1)))
                .map_err(|x| e(&x))?
                .label(format!("target {:.0} %", target * 100.0))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(1)));
            for (i, c) in self.controllers.iter().enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let mut pts: Vec<&Cell> =
                    self.cells.iter().filter(|x| &x.controller == c && &x.direction == d && x.seeds > 0).collect();
                pts.sort_by(|a, b| a.speed.total_cmp(&b.speed));
                // Offset the controllers a little so their whiskers do not hide each other.
                let off = (i as f64 - (self.controllers.len() as f64 - 1.0) / 2.0) * pad * 0.25;
                chart
                    .draw_series(LineSeries::new(pts.iter().map(|x| (x.speed + off, x.p)), color.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(c.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color.stroke_width(2)));
                chart
                    .draw_series(pts.iter().map(|x| {
                        ErrorBar::new_vertical(x.speed + off, x.p_ci.0, x.p, x.p_ci.1, color.stroke_width(1), 6)
                    }))
                    .map_err(|x| e(&x))?;
                chart
                    .draw_series(pts.iter().map(|x| Circle::new((x.speed + off, x.p), 3, color.filled())))
                    .map_err(|x| e(&x))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerLeft)
                .draw()
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
        Ok(())
    }

    /// Speed × direction heat map of the window probability, one panel per controller (value printed in each
    /// cell; a black frame around the cells that reach the target).
    pub fn heatmap_svg(&self, path: &Path) -> Result<()> {
        use plotters::prelude::*;
        let e = |e: &dyn std::fmt::Display| anyhow!("workability heat map {}: {e}", path.display());
        let nc = self.controllers.len().max(1);
        let root = SVGBackend::new(path, (480 * nc as u32, 90 + 60 * self.directions.len().max(1) as u32 + 60))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (top, body) = root.split_vertically(36);
        top.titled(&format!("{} — P(mating window)", self.title), ("sans-serif", 16)).map_err(|x| e(&x))?;
        let panels = body.split_evenly((1, nc));
        let ns = self.speeds.len();
        let nd = self.directions.len();
        for (panel, c) in panels.iter().zip(&self.controllers) {
            let mut chart = ChartBuilder::on(panel)
                .caption(c.as_str(), ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(70)
                .build_cartesian_2d(-0.5f64..(ns as f64 - 0.5), -0.5f64..(nd as f64 - 0.5))
                .map_err(|x| e(&x))?;
            let speeds = self.speeds.clone();
            let dirs = self.directions.clone();
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(ns)
                .y_labels(nd)
                .x_label_formatter(&move |v| at_index(*v, &speeds).map(|u| fmt_u(*u)).unwrap_or_default())
                .y_label_formatter(&move |v| at_index(*v, &dirs).cloned().unwrap_or_default())
                .x_desc("U [m/s]")
                .draw()
                .map_err(|x| e(&x))?;
            for (i, u) in self.speeds.iter().enumerate() {
                for (j, d) in self.directions.iter().enumerate() {
                    let Some(x) = self.cell(c, d, *u) else { continue };
                    let p = if x.p.is_finite() { x.p } else { 0.0 };
                    // Red (0) → yellow (0.5) → green (1).
                    let color = if p < 0.5 {
                        RGBColor(215, (48.0 + 2.0 * p * (200.0 - 48.0)) as u8, 39)
                    } else {
                        RGBColor(
                            (215.0 - 2.0 * (p - 0.5) * (215.0 - 26.0)) as u8,
                            (200.0 - 2.0 * (p - 0.5) * (200.0 - 152.0)) as u8,
                            (39.0 + 2.0 * (p - 0.5) * (80.0 - 39.0)) as u8,
                        )
                    };
                    let (x0, y0, x1, y1) = (i as f64 - 0.5, j as f64 - 0.5, i as f64 + 0.5, j as f64 + 0.5);
                    chart
                        .draw_series(std::iter::once(Rectangle::new([(x0, y0), (x1, y1)], color.filled())))
                        .map_err(|x| e(&x))?;
                    if x.p >= x.target {
                        chart
                            .draw_series(std::iter::once(Rectangle::new(
                                [(x0 + 0.04, y0 + 0.04), (x1 - 0.04, y1 - 0.04)],
                                BLACK.stroke_width(2),
                            )))
                            .map_err(|x| e(&x))?;
                    }
                    let style =
                        TextStyle::from(("sans-serif", 12).into_font()).pos(plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Center,
                        ));
                    chart
                        .draw_series(std::iter::once(Text::new(format!("{:.2}", x.p), (x0 + 0.5, y0 + 0.5), style)))
                        .map_err(|x| e(&x))?;
                }
            }
        }
        root.present().map_err(|x| e(&x))?;
        Ok(())
    }
}

/// The element of `v` at tick position `x` when `x` is a whole index (cells are centred on whole numbers).
fn at_index<T>(x: f64, v: &[T]) -> Option<&T> {
    let i = x.round();
    ((x - i).abs() < 1e-6 && i >= 0.0).then(|| v.get(i as usize)).flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_closed_form_values() {
        // Wilson (1927) 95 %: 0/10 → [0, 0.2775], 10/10 → [0.7225, 1], 5/10 → [0.2366, 0.7634].
        let (lo, hi) = wilson(0, 10, Z95);
        assert!(lo == 0.0 && (hi - 0.277_53).abs() < 1e-4, "{lo} {hi}");
        let (lo, hi) = wilson(10, 10, Z95);
        assert!((lo - 0.722_47).abs() < 1e-4 && hi == 1.0, "{lo} {hi}");
        let (lo, hi) = wilson(5, 10, Z95);
        assert!((lo - 0.236_59).abs() < 1e-4 && (hi - 0.763_41).abs() < 1e-4, "{lo} {hi}");
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn mean_and_student_interval() {
        // 1, 2, 3: mean 2, s = 1, t(2) = 4.303 → half-width 4.303/√3.
        let (m, h) = mean_ci(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12 && (h - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean_ci(&[5.0]), (5.0, 0.0));
        assert_eq!(t975(100), Z95);
    }

    fn cell(speed: f64, p: f64) -> Cell {
        Cell {
            case_index: 0,
            controller: "c".into(),
            speed,
            direction: "0 deg".into(),
            seeds: 10,
            failed: 0,
            windows: (p * 10.0) as usize,
            p,
            p_ci: wilson((p * 10.0) as usize, 10, Z95),
            kpis: Vec::new(),
            target: 0.9,
        }
    }

    #[test]
    fn the_limit_is_the_last_speed_before_the_first_failing_one() {
        let cells = [cell(6.0, 1.0), cell(8.0, 0.9), cell(10.0, 0.5), cell(12.0, 1.0)];
        let refs: Vec<&Cell> = cells.iter().collect();
        // 12 m/s passes again but 10 m/s failed: the limit stays at 8 m/s ("stays ≥ target").
        assert_eq!(limit(&refs, |c| c.p >= 0.9), Some(Limit::At(8.0)));
        // Wilson's lower bound of 9/10 is 0.596 < 0.9, of 10/10 0.72: conservatively below 6 m/s.
        assert_eq!(limit(&refs, |c| c.p_ci.0 >= 0.9), Some(Limit::Below(6.0)));
        assert_eq!(limit(&refs, |c| c.p_ci.1 >= 0.5), Some(Limit::AtLeast(12.0)));
        assert_eq!(Limit::AtLeast(12.0).text(), "≥ 12");
    }
}
