//! `hmc report FILE.mcap [--baseline OTHER.mcap]`: the study's KPI table and figures, and a Markdown
//! report linking them.
//!
//! Figures (SVG and PNG, plotters), after the skipped transient, with the baseline drawn in grey when given:
//! - `root_xz`: blade-root error in the XZ plane with the 60 mm pin-accuracy circle (study fig. 5.6);
//! - `root_error`: radial and axial root error over time (fig. 5.5a);
//! - `strokes`: XY-table and COG-shift cylinder strokes (fig. 5.8a);
//! - `power`: actuator power |P| per group and total (fig. 5.8b);
//! - `tuggers`: tugger-line tensions (fig. 5.5b, 5.7);
//! - `uqc`: |UQC moment about z| against the slip limit (fig. 5.5b, 5.7);
//! - `gyro`: gyroscope precession angle (fig. 5.8a).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use hmc_messages::PlantState;
use plotters::coord::Shift;
use plotters::prelude::*;

use hmc_mcap::kpi::{Kpis, PIN_ACCURACY};
use hmc_mcap::read::Recording;

/// `hmc report`: KPIs, figures and a Markdown report of a recording.
#[derive(Debug, Clone, clap::Args)]
pub struct ReportArgs {
    /// The recording.
    pub file: PathBuf,
    /// A baseline recording (e.g. the same wind without compensation): adds the % reduction.
    #[arg(long, value_name = "OTHER.mcap")]
    pub baseline: Option<PathBuf>,
    /// Output folder (default: `<file without .mcap>-report/` next to the recording).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Transient to skip \[s\] (default: the study's 400 s for runs longer than that, else 0).
    #[arg(long, value_name = "SECONDS")]
    pub skip_before: Option<f64>,
    /// Use the messages recovered from truncated files.
    #[arg(long)]
    pub allow_truncated: bool,
    /// Do not draw figures (KPI table and Markdown only).
    #[arg(long)]
    pub no_figures: bool,
}

/// What `report` wrote.
#[derive(Debug, Clone)]
pub struct ReportOutput {
    /// The Markdown report.
    pub markdown: PathBuf,
    /// Figure files written (SVG and PNG).
    pub figures: Vec<PathBuf>,
    /// KPIs of the run.
    pub kpis: Kpis,
    /// KPIs of the baseline, when given.
    pub baseline: Option<Kpis>,
}

struct Run {
    name: String,
    curves: Curves,
    kpis: Kpis,
    recording: Recording,
    skipped: hmc_mcap::read::Skipped,
}

/// Points kept by min/max decimation to ~2·`buckets` points, computed while streaming `total` points:
/// the same points as [`decimate`] of the whole series (per bucket of ⌈total/buckets⌉ points, its first
/// minimum and last maximum, in time order), with O(buckets) memory.
struct Decimator {
    /// Points per bucket; 0 keeps every point.
    per: usize,
    out: Vec<(f64, f64)>,
    in_bucket: usize,
    lo: (usize, (f64, f64)),
    hi: (usize, (f64, f64)),
}

impl Decimator {
    fn new(total: u64, buckets: usize) -> Self {
        let total = total as usize;
        let per = if total <= 2 * buckets || buckets == 0 { 0 } else { total.div_ceil(buckets) };
        Self { per, out: Vec::new(), in_bucket: 0, lo: (0, (0.0, 0.0)), hi: (0, (0.0, 0.0)) }
    }
    fn push(&mut self, p: (f64, f64)) {
        if self.per == 0 {
            self.out.push(p);
            return;
        }
        let i = self.in_bucket;
        if i == 0 || p.1.total_cmp(&self.lo.1 .1).is_lt() {
            self.lo = (i, p);
        }
        if i == 0 || !p.1.total_cmp(&self.hi.1 .1).is_lt() {
            self.hi = (i, p);
        }
        self.in_bucket += 1;
        if self.in_bucket == self.per {
            self.flush();
        }
    }
    fn flush(&mut self) {
        if self.in_bucket == 0 {
            return;
        }
        let (a, b) = if self.lo.0 <= self.hi.0 { (self.lo, self.hi) } else { (self.hi, self.lo) };
        self.out.push(a.1);
        if b.0 != a.0 {
            self.out.push(b.1);
        }
        self.in_bucket = 0;
    }
    fn finish(mut self) -> Vec<(f64, f64)> {
        self.flush();
        self.out
    }
}

/// Signals drawn, by name; each as (t, value) after the skipped transient.
const SIGNALS: [&str; 14] = [
    "radial", "axial", "xy_x", "xy_y", "cog", "p_xy", "p_cog", "p_gyro", "p_total", "tug0", "tug1", "tug_min", "uqc",
    "gyro",
];

fn signal(name: &str, s: &PlantState) -> f64 {
    let deg = 180.0 / std::f64::consts::PI;
    let a = &s.actuators;
    match name {
        "radial" => s.blade_root.radial_error * 1e3,
        "axial" => s.blade_root.axial_error * 1e3,
        "xy_x" => a.xy_table[0].stroke,
        "xy_y" => a.xy_table[1].stroke,
        "cog" => a.cog_shift.stroke,
        "p_xy" => (a.xy_table[0].drawn_power() + a.xy_table[1].drawn_power()) / 1e3,
        "p_cog" => a.cog_shift.power.abs() / 1e3,
        "p_gyro" => a.gyroscope.power.abs() / 1e3,
        "p_total" => a.total_power / 1e3,
        "tug0" => s.lines.tuggers[0] / 1e3,
        "tug1" => s.lines.tuggers[1] / 1e3,
        "tug_min" => s.lines.tuggers[0].min(s.lines.tuggers[1]) / 1e3,
        "uqc" => s.uqc.moment[2].abs() / 1e3,
        "gyro" => a.gyroscope.angle * deg,
        _ => f64::NAN,
    }
}

/// The decimated curves of one run (second streaming pass).
struct Curves {
    /// Root position relative to the hub in the XZ plane [mm], every ⌈n/20000⌉-th state.
    xz: Vec<(f64, f64)>,
    series: std::collections::BTreeMap<&'static str, Vec<(f64, f64)>>,
}

impl Curves {
    fn get(&self, name: &str) -> Vec<(f64, f64)> {
        self.series.get(name).cloned().unwrap_or_default()
    }
}

fn curves(rec: &Recording, skip: f64, samples: u64, first: &hmc_mcap::read::Skipped) -> Curves {
    let names: Vec<&'static str> = SIGNALS.to_vec();
    let mut dec: Vec<Decimator> = names.iter().map(|_| Decimator::new(samples, 2500)).collect();
    let stride = (samples as usize).div_ceil(20_000).max(1);
    let mut xz = Vec::new();
    let mut i = 0usize;
    for s in rec.decoded_again::<PlantState>("plant/state", first) {
        if s.sim_time < skip {
            continue;
        }
        if i % stride == 0 {
            xz.push((
                (s.blade_root.position[0] - s.blade_root.target[0]) * 1e3,
                (s.blade_root.position[2] - s.blade_root.target[2]) * 1e3,
            ));
        }
        i += 1;
        for (d, n) in dec.iter_mut().zip(&names) {
            d.push((s.sim_time, signal(n, &s)));
        }
    }
    Curves { xz, series: names.into_iter().zip(dec.into_iter().map(Decimator::finish)).collect() }
}

fn load(path: &Path, skip: Option<f64>, allow_truncated: bool, figures: bool) -> Result<Run> {
    let recording = Recording::open(path)?;
    recording.require_complete(allow_truncated)?;
    // Pass 1: the KPIs (and the number of states drawn); pass 2: the curves. Both stream the file.
    let (kpis, skipped) = hmc_mcap::kpi::kpis_of_recording(&recording, skip)?;
    let curves = if figures {
        curves(&recording, kpis.skip_before, kpis.samples, &skipped)
    } else {
        Curves { xz: Vec::new(), series: Default::default() }
    };
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into());
    Ok(Run { name, curves, kpis, recording, skipped })
}

type Series = (String, Vec<(f64, f64)>, RGBColor);

/// Keep at most ~2·`buckets` points: for each bucket the min and the max (in time order), so peaks survive.
#[cfg(test)]
fn decimate(points: Vec<(f64, f64)>, buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets || buckets == 0 {
        return points;
    }
    let n = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for chunk in points.chunks(n) {
        let lo = chunk.iter().enumerate().min_by(|a, b| a.1 .1.total_cmp(&b.1 .1)).map(|x| x.0).unwrap_or(0);
        let hi = chunk.iter().enumerate().max_by(|a, b| a.1 .1.total_cmp(&b.1 .1)).map(|x| x.0).unwrap_or(0);
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];
const GREY: RGBColor = RGBColor(150, 150, 150);

fn bounds(series: &[Series], hlines: &[(String, f64)]) -> (f64, f64, f64, f64) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts, _) in series {
        for &(a, b) in pts {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    for (_, v) in hlines {
        if v.is_finite() {
            y = (y.0.min(*v), y.1.max(*v));
        }
    }
    if !x.0.is_finite() {
        x = (0.0, 1.0);
        y = (0.0, 1.0);
    }
    if x.1 <= x.0 {
        x.1 = x.0 + 1.0;
    }
    let pad = ((y.1 - y.0) * 0.05).max(1e-9);
    (x.0, x.1, y.0 - pad, y.1 + pad)
}

fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    hlines: &[(String, f64)],
    equal_axes_circle: Option<f64>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing {title}: {e}");
    root.fill(&WHITE).map_err(e)?;
    let (mut x0, mut x1, mut y0, mut y1) = bounds(series, hlines);
    if let Some(r) = equal_axes_circle {
        // Square axes that contain the trajectory and the circle.
        let m = [x0.abs(), x1.abs(), y0.abs(), y1.abs(), r * 1.2].into_iter().fold(0.0, f64::max);
        (x0, x1, y0, y1) = (-m, m, -m, m);
    }
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart.configure_mesh().x_desc(x_desc).y_desc(y_desc).draw().map_err(e)?;
    for (name, pts, color) in series {
        let c = *color;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))
            .map_err(e)?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    for (i, (name, v)) in hlines.iter().enumerate() {
        let c = PALETTE[(i + 3) % PALETTE.len()];
        chart
            .draw_series(DashedLineSeries::new(vec![(x0, *v), (x1, *v)], 8, 4, c.stroke_width(2)))
            .map_err(e)?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    if let Some(r) = equal_axes_circle {
        let circle: Vec<(f64, f64)> = (0..=360)
            .map(|d| {
                let a = (d as f64).to_radians();
                (r * a.cos(), r * a.sin())
            })
            .collect();
        chart
            .draw_series(LineSeries::new(circle, BLACK.stroke_width(2)))
            .map_err(e)?
            .label(format!("pin accuracy {:.0} mm", r))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Draw one figure as `<dir>/<name>.svg` and `<dir>/<name>.png`.
#[allow(clippy::too_many_arguments)] // one call per figure, every argument a part of its description
fn figure(
    dir: &Path,
    name: &str,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    hlines: &[(String, f64)],
    circle: Option<f64>,
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let size = if circle.is_some() { (800, 800) } else { (1100, 500) };
    let svg = dir.join(format!("{name}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw_lines(&root, title, x_desc, y_desc, series, hlines, circle)?;
    }
    written.push(svg);
    let png = dir.join(format!("{name}.png"));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw_lines(&root, title, x_desc, y_desc, series, hlines, circle)?;
    }
    written.push(png);
    Ok(())
}

fn draw_all(dir: &Path, run: &Run, base: Option<&Run>) -> Result<Vec<PathBuf>> {
    let mut w = Vec::new();
    let c = &run.curves;
    let with_base = |mut s: Vec<Series>, name: &str, label: &str| {
        if let Some(b) = base {
            s.insert(0, (format!("{label} ({})", b.name), b.curves.get(name), GREY));
        }
        s
    };

    // Root motion in the XZ plane, relative to the hub (fig. 5.6).
    let mut s: Vec<Series> = vec![(run.name.clone(), c.xz.clone(), PALETTE[0])];
    if let Some(b) = base {
        s.insert(0, (b.name.clone(), b.curves.xz.clone(), GREY));
    }
    figure(
        dir,
        "root_xz",
        "Blade-root motion in the XZ plane (fig. 5.6)",
        "x − x_hub [mm]",
        "z − z_hub [mm]",
        &s,
        &[],
        Some(PIN_ACCURACY * 1e3),
        &mut w,
    )?;

    let s = with_base(
        vec![("radial error".into(), c.get("radial"), PALETTE[0]), ("axial error".into(), c.get("axial"), PALETTE[1])],
        "radial",
        "radial error",
    );
    figure(
        dir,
        "root_error",
        "Blade-root error",
        "t [s]",
        "error [mm]",
        &s,
        &[("pin accuracy 60 mm".into(), PIN_ACCURACY * 1e3)],
        None,
        &mut w,
    )?;

    let s = vec![
        ("XY table x".into(), c.get("xy_x"), PALETTE[0]),
        ("XY table y".into(), c.get("xy_y"), PALETTE[1]),
        ("COG shift".into(), c.get("cog"), PALETTE[2]),
    ];
    figure(dir, "strokes", "Actuator strokes (fig. 5.8a)", "t [s]", "stroke [m]", &s, &[], None, &mut w)?;

    let s = vec![
        ("XY table".into(), c.get("p_xy"), PALETTE[0]),
        ("COG shift".into(), c.get("p_cog"), PALETTE[1]),
        ("gyroscopes".into(), c.get("p_gyro"), PALETTE[2]),
        ("total".into(), c.get("p_total"), PALETTE[4]),
    ];
    figure(dir, "power", "Actuator power |P| (fig. 5.8b)", "t [s]", "power [kW]", &s, &[], None, &mut w)?;

    let s = with_base(
        vec![("tugger +y".into(), c.get("tug0"), PALETTE[0]), ("tugger −y".into(), c.get("tug1"), PALETTE[1])],
        "tug_min",
        "min tugger",
    );
    figure(dir, "tuggers", "Tugger-line tensions", "t [s]", "tension [kN]", &s, &[], None, &mut w)?;

    let s = with_base(vec![("|m_z| UQC".into(), c.get("uqc"), PALETTE[0])], "uqc", "|m_z| UQC");
    let mut h = vec![("slip limit".to_string(), run.kpis.uqc_slip_limit.min / 1e3)];
    if let Some(b) = base {
        h.push((format!("slip limit ({})", b.name), b.kpis.uqc_slip_limit.min / 1e3));
    }
    figure(
        dir,
        "uqc",
        "UQC moment about z against the slip limit (eq. 2.4)",
        "t [s]",
        "moment [kNm]",
        &s,
        &h,
        None,
        &mut w,
    )?;

    let s = vec![("precession angle".into(), c.get("gyro"), PALETTE[0])];
    figure(dir, "gyro", "Gyroscope precession angle (fig. 5.8a)", "t [s]", "angle [deg]", &s, &[], None, &mut w)?;
    Ok(w)
}

/// `hmc report`: compute, draw and write; prints the KPI table.
pub fn report(args: ReportArgs) -> Result<ReportOutput> {
    let run = load(&args.file, args.skip_before, args.allow_truncated, !args.no_figures)?;
    let base = match &args.baseline {
        Some(p) => Some(
            load(p, Some(run.kpis.skip_before), args.allow_truncated, !args.no_figures)
                .with_context(|| format!("baseline {}", p.display()))?,
        ),
        None => None,
    };
    let dir = args.out.clone().unwrap_or_else(|| {
        let stem = args.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into());
        args.file.with_file_name(format!("{stem}-report"))
    });
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create report folder {}", dir.display()))?;
    let figures = if args.no_figures { Vec::new() } else { draw_all(&dir, &run, base.as_ref())? };

    let table = run.kpis.table(base.as_ref().map(|b| &b.kpis));
    let mut md = String::new();
    let _ = writeln!(md, "# Run report: {}\n", run.name);
    let _ = writeln!(md, "- recording: `{}`", args.file.display());
    for (k, label) in [("run_id", "run id"), ("seed", "seed"), ("pacing", "pacing"), ("version", "hmc-cosim version")] {
        if let Some(v) = run.recording.meta(hmc_mcap::read::meta::RUN, k) {
            let _ = writeln!(md, "- {label}: {v}");
        }
    }
    if let Some(b) = &base {
        let _ = writeln!(md, "- baseline: `{}` ({})", b.recording.path.display(), b.kpis.configuration);
    }
    let _ = writeln!(md, "- configuration: {}", run.kpis.configuration);
    for r in std::iter::once(&run).chain(base.as_ref()) {
        if r.skipped.skipped > 0 {
            let _ = writeln!(
                md,
                "- undecodable messages skipped in `{}`: {}",
                r.recording.path.display(),
                r.skipped.line("plant/state")
            );
        }
        if !r.recording.complete {
            let _ = writeln!(md, "- `{}` is incomplete: {}", r.recording.path.display(), r.recording.defect());
        }
    }
    let _ = writeln!(md, "\n## KPIs (MODEL.md §7, study table 5.2)\n\n{table}");
    if !figures.is_empty() {
        let _ = writeln!(md, "## Figures\n");
        for f in figures.iter().filter(|f| f.extension().is_some_and(|e| e == "svg")) {
            let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let png = name.replace(".svg", ".png");
            let _ = writeln!(md, "![{name}]({name})\n\n[PNG]({png})\n");
        }
    }
    let markdown = dir.join("report.md");
    std::fs::write(&markdown, md).with_context(|| format!("cannot write {}", markdown.display()))?;
    println!("{table}");
    println!("report: {}", markdown.display());
    Ok(ReportOutput { markdown, figures, kpis: run.kpis, baseline: base.map(|b| b.kpis) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_peaks() {
        // A single spike among 100 000 samples must survive min/max decimation to ~5000 points.
        let mut pts: Vec<(f64, f64)> = (0..100_000).map(|i| (i as f64, 0.0)).collect();
        pts[54_321].1 = 7.0;
        pts[12_345].1 = -3.0;
        let d = decimate(pts, 2500);
        assert!(d.len() <= 5002);
        assert!(d.iter().any(|p| p.1 == 7.0) && d.iter().any(|p| p.1 == -3.0));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "time order kept");
    }

    #[test]
    fn streaming_decimation_keeps_the_same_points_as_the_whole_series() {
        // Ties included (a square wave): first minimum and last maximum of each bucket, like min_by/max_by.
        for n in [10usize, 5000, 5001, 12_345, 100_000] {
            let pts: Vec<(f64, f64)> =
                (0..n).map(|i| (i as f64, ((i / 7) % 3) as f64 + if i == n / 3 { 9.0 } else { 0.0 })).collect();
            let mut d = Decimator::new(n as u64, 2500);
            for p in &pts {
                d.push(*p);
            }
            assert_eq!(d.finish(), decimate(pts, 2500), "n = {n}");
        }
    }
}
