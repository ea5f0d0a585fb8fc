//! Render the live view offline into a PNG: the 3D scene the bridge publishes (computed with the same
//! `hmc_live_bridge::scene` functions from a recorded plant state) and the layout's five plots (root error,
//! actuator strokes, tugger tensions, gyro angle, UQC moment vs slip limit) against sim time. This stands
//! in for a Foxglove screenshot where Foxglove's web app cannot be reached (see docs/live-view.md).
//!
//! `cargo run --release -p hmc-live-bridge --example render_scene -- RUN.mcap docs/img/live-view.png [AT_S]`

use anyhow::{anyhow, Context, Result};
use hmc_live_bridge::scene::{self as viz, SceneGeometry};
use hmc_messages::{PlantState, Vec3};
use plotters::prelude::*;
use serde_json::Value;

fn xyz(v: &Value) -> Vec3 {
    [v["x"].as_f64().unwrap_or(0.0), v["y"].as_f64().unwrap_or(0.0), v["z"].as_f64().unwrap_or(0.0)]
}

/// Frame poses (translation, quaternion [w,x,y,z]) from a FrameTransforms message.
fn frames(tf: &Value) -> std::collections::HashMap<String, (Vec3, [f64; 4])> {
    tf["transforms"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|t| {
            let r = &t["rotation"];
            let q = [
                r["w"].as_f64().unwrap_or(1.0),
                r["x"].as_f64().unwrap_or(0.0),
                r["y"].as_f64().unwrap_or(0.0),
                r["z"].as_f64().unwrap_or(0.0),
            ];
            (t["child_frame_id"].as_str().unwrap_or_default().to_string(), (xyz(&t["translation"]), q))
        })
        .collect()
}

fn to_world(f: Option<&(Vec3, [f64; 4])>, p: Vec3) -> Vec3 {
    match f {
        Some((t, q)) => {
            let r = viz::rotate(*q, p);
            [t[0] + r[0], t[1] + r[1], t[2] + r[2]]
        }
        None => p,
    }
}

/// The 12 edges of a box (centre c, size s), as point pairs.
fn box_edges(c: Vec3, s: Vec3) -> Vec<(Vec3, Vec3)> {
    let h = [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0];
    let corner = |i: usize| {
        [
            c[0] + if i & 1 == 0 { -h[0] } else { h[0] },
            c[1] + if i & 2 == 0 { -h[1] } else { h[1] },
            c[2] + if i & 4 == 0 { -h[2] } else { h[2] },
        ]
    };
    let mut e = Vec::new();
    for i in 0..8usize {
        for bit in [1usize, 2, 4] {
            if i & bit == 0 {
                e.push((corner(i), corner(i | bit)));
            }
        }
    }
    e
}

fn rgb(c: &Value) -> RGBColor {
    let f = |k: &str| (c[k].as_f64().unwrap_or(0.5).clamp(0.0, 1.0) * 255.0) as u8;
    RGBColor(f("r"), f("g"), f("b"))
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (input, output) = match (args.get(1), args.get(2)) {
        (Some(i), Some(o)) => (i.clone(), o.clone()),
        _ => return Err(anyhow!("usage: render_scene RUN.mcap OUT.png [AT_SIM_TIME_S]")),
    };
    let rec = hmc_recordings::Recording::open(std::path::Path::new(&input))?;
    let states: Vec<PlantState> = rec.plant_states()?;
    let scenario = rec.scenario().unwrap_or_default();
    let geo = SceneGeometry::from_scenario(&scenario)?;
    let at: f64 = match args.get(3) {
        Some(s) => s.parse().with_context(|| format!("AT_SIM_TIME_S {s} is not a number"))?,
        None => states.last().map(|s| s.sim_time).unwrap_or(0.0),
    };
    let state = states
        .iter()
        .min_by(|a, b| (a.sim_time - at).abs().total_cmp(&(b.sim_time - at).abs()))
        .ok_or_else(|| anyhow!("no plant states"))?;
    let tf = viz::frame_transforms(state);
    let scene = viz::scene_update(state, &geo);
    let fr = frames(&tf);

    // Every scene primitive as world-frame segments with a colour.
    let mut segs: Vec<(Vec3, Vec3, RGBColor)> = Vec::new();
    for e in scene["entities"].as_array().into_iter().flatten() {
        let frame = e["frame_id"].as_str().unwrap_or("world");
        let f = fr.get(frame);
        for l in e["lines"].as_array().into_iter().flatten() {
            let pts: Vec<Vec3> = l["points"].as_array().into_iter().flatten().map(|p| to_world(f, xyz(p))).collect();
            let colors: Vec<RGBColor> = l["colors"].as_array().into_iter().flatten().map(rgb).collect();
            let base = rgb(&l["color"]);
            let pairs: Vec<(usize, usize)> = match l["type"].as_u64() {
                Some(2) => (0..pts.len() / 2).map(|i| (2 * i, 2 * i + 1)).collect(),
                Some(1) => (0..pts.len()).map(|i| (i, (i + 1) % pts.len())).collect(),
                _ => (1..pts.len()).map(|i| (i - 1, i)).collect(),
            };
            for (a, b) in pairs {
                segs.push((pts[a], pts[b], colors.get(a).copied().unwrap_or(base)));
            }
        }
        for c in e["cubes"].as_array().into_iter().flatten() {
            let col = rgb(&c["color"]);
            for (a, b) in box_edges(xyz(&c["pose"]["position"]), xyz(&c["size"])) {
                segs.push((to_world(f, a), to_world(f, b), col));
            }
        }
    }

    if let Some(dir) = std::path::Path::new(&output).parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let root = BitMapBackend::new(&output, (1600, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let (left, right) = root.split_horizontally(720);
    {
        let mut chart = ChartBuilder::on(&left)
            .caption(format!("3D scene at t = {:.2} s (viz/tf + viz/scene)", state.sim_time), ("sans-serif", 22))
            .margin(10)
            .build_cartesian_3d(0.0..80.0, 120.0..200.0, -40.0..100.0)
            .map_err(|e| anyhow!("{e}"))?;
        chart.with_projection(|mut p| {
            p.pitch = 0.25;
            p.yaw = 0.9;
            p.scale = 0.95;
            p.into_matrix()
        });
        chart.configure_axes().draw().map_err(|e| anyhow!("{e}"))?;
        // plotters' 3D y axis is vertical: plot (x_G, z_G, y_G).
        for (a, b, c) in &segs {
            chart
                .draw_series(LineSeries::new([(a[0], a[2], a[1]), (b[0], b[2], b[1])], c.stroke_width(2)))
                .map_err(|e| anyhow!("{e}"))?;
        }
        let r = state.blade_root.position;
        chart
            .draw_series([Circle::new((r[0], r[2], r[1]), 5, RGBColor(230, 80, 25).filled())])
            .map_err(|e| anyhow!("{e}"))?;
    }
    let panels = right.split_evenly((3, 2));
    let t: Vec<f64> = states.iter().map(|s| s.sim_time).collect();
    let t_max = t.last().copied().unwrap_or(1.0).max(1e-3);
    type Series = Vec<(String, Vec<f64>, RGBColor)>;
    let mut plots: Vec<(&str, Series)> = vec![
        (
            "blade-root radial error [m] (limit 0.060)",
            vec![
                ("e_rad".into(), states.iter().map(|s| s.blade_root.radial_error).collect(), BLUE),
                ("0.060 m".into(), vec![hmc_recordings::kpi::PIN_ACCURACY; states.len()], RED),
            ],
        ),
        (
            "actuator strokes [m]",
            vec![
                ("XY x^h".into(), states.iter().map(|s| s.actuators.xy_table[0].stroke).collect(), BLUE),
                ("XY y^h".into(), states.iter().map(|s| s.actuators.xy_table[1].stroke).collect(), GREEN),
                ("COG shift".into(), states.iter().map(|s| s.actuators.cog_shift.stroke).collect(), MAGENTA),
            ],
        ),
        (
            "tugger tensions [kN]",
            vec![
                ("+y".into(), states.iter().map(|s| s.lines.tuggers[0] / 1e3).collect(), BLUE),
                ("-y".into(), states.iter().map(|s| s.lines.tuggers[1] / 1e3).collect(), GREEN),
            ],
        ),
        (
            "gyroscope precession angle [deg]",
            vec![("θ_gy".into(), states.iter().map(|s| s.actuators.gyroscope.angle.to_degrees()).collect(), BLUE)],
        ),
        (
            "UQC moment about z^h vs slip limit [kN m]",
            vec![
                ("m_z".into(), states.iter().map(|s| s.uqc.moment[2] / 1e3).collect(), BLUE),
                ("slip limit".into(), states.iter().map(|s| s.uqc.slip_limit / 1e3).collect(), RED),
            ],
        ),
    ];
    for (area, (title, series)) in panels.iter().zip(plots.drain(..)) {
        let (lo, hi) = series
            .iter()
            .flat_map(|(_, v, _)| v.iter().copied())
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
        } else {
            (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
        };
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("sim time [s]")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for (name, v, c) in series {
            chart
                .draw_series(LineSeries::new(t.iter().copied().zip(v), c.stroke_width(1)))
                .map_err(|e| anyhow!("{e}"))?
                .label(name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], c));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .draw_series([PathElement::new([(state.sim_time, lo), (state.sim_time, hi)], BLACK.mix(0.4))])
            .map_err(|e| anyhow!("{e}"))?;
    }
    root.present().map_err(|e| anyhow!("cannot write {output}: {e}"))?;
    println!("wrote {output} (scene at t = {:.2} s, {} states)", state.sim_time, states.len());
    Ok(())
}
