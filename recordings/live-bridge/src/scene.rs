//! The 3D scene of a lift, as Foxglove well-known messages (`foxglove.FrameTransforms`,
//! `foxglove.SceneUpdate`), built from a [`PlantState`] by pure functions.
//!
//! The live bridge publishes them on `<prefix>/viz/tf` and `<prefix>/viz/scene` (JSON, one message per
//! exchange), so the recorder writes them into the MCAP with the Foxglove JSON Schemas of
//! [`hmc_messages::foxglove`], and the same Foxglove layout works live and on a file. Every mounting point
//! is the plant model's own ([`SceneGeometry::from_model`]): the lines are drawn between the points the
//! plant's forces act between.
//!
//! ## Frames (all Foxglove frame ids)
//! | frame id | parent | origin | axes |
//! |---|---|---|---|
//! | `world` | — | G: mean sea level on the crane slew axis | G (z up) |
//! | `crane_tip` | `world` | crane tip (C) | C |
//! | `lower_block` | `world` | lower-block COG (H) | H |
//! | `blade` | `world` | blade+yoke COG (B) | B (y^b along the blade, root at −y^b) |
//! | `xy_counterweight` | `world` | XY-table counterweight COG | W |
//! | `cog_counterweight` | `world` | COG-shifting counterweight COG | W |
//! | `hub_target` | `world` | root target p_hub | G |
//!
//! Every transform carries the body pose of the state (position and quaternion `[w, x, y, z]` body → G,
//! re-ordered to Foxglove's `{x, y, z, w}`), stamped with the simulation time.
//!
//! ## Entities (ids)
//! - `blade` (frame `blade`, frame-locked): a box along y^b from root to tip, the blade axis as a line, the
//!   root (guide pin) as a sphere with a label.
//! - `lower_block`, `xy_counterweight`, `cog_counterweight` (their frames): boxes; counterweights sized as
//!   steel cubes of their mass (as the plant models their inertia), absent when the configuration has none.
//! - `hoist` (frame `world`): the two main-hoist bundles between the plant's crane-tip and lower-block
//!   mountings ((0, ±W/2, 0)^c → (0, ±W/2, h_mount)^h, docs/MODEL.md §3), red when slack.
//! - `tuggers` (frame `world`): the two tugger lines, the plant's crane-side mounting
//!   (`hmc_plant::couplings::tugger::Tuggers::crane_mount`, eq. 4.29–4.32) → lower block (0, ±W/2, 0)^h, red
//!   when slack; absent when the scenario has none.
//! - `hub_target` (frame `world`): the target as a sphere, the 60 mm accuracy circle in the x–z plane (the
//!   plane of the radial error, eq. 2.8) and the error vector root → target.

use serde_json::{json, Value};

use hmc_messages::scenario::Scenario;
use hmc_messages::{PlantState, Vec3};
use hmc_plant::{PlantError, PlantModel};
use hmc_recordings::kpi::PIN_ACCURACY;
use nalgebra::Vector3;

/// Frame id of the global frame G.
pub const WORLD_FRAME: &str = "world";

/// Display sizes of the scene. These are drawing choices only; the physics never reads them.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneStyle {
    /// Blade box chord (x^b) \[m\]: 5.77 m, the IEA 15 MW maximum chord (reference/iea15mw).
    pub blade_chord: f64,
    /// Blade box thickness (z^b) \[m\]: a display choice, about the root diameter's half.
    pub blade_thickness: f64,
    /// Lower block box size along x^h, z^h \[m\] (its y^h size is the hoist width W_lb).
    pub lower_block_size: [f64; 2],
    /// Diameter of the root and target spheres \[m\].
    pub marker_diameter: f64,
    /// Line thickness of cables and the circle \[m\] (world units, not scale invariant).
    pub line_thickness: f64,
    /// Number of vertices of the accuracy circle [-].
    pub circle_segments: usize,
}

impl Default for SceneStyle {
    fn default() -> Self {
        Self {
            blade_chord: 5.77,
            blade_thickness: 2.6,
            lower_block_size: [3.0, 2.0],
            marker_diameter: 0.3,
            line_thickness: 0.15,
            circle_segments: 48,
        }
    }
}

/// The geometry the scene needs, taken from the plant model (configuration in force): the same mounting
/// points the plant's forces act between.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneGeometry {
    /// Blade root (guide pin) in B \[m\].
    pub blade_root: Vec3,
    /// Blade tip in B \[m\].
    pub blade_tip: Vec3,
    /// Main-hoist mountings `[+y, −y]` on the crane tip, C axes \[m\].
    pub hoist_crane_points: [Vec3; 2],
    /// Main-hoist mountings `[+y, −y]` on the lower block, H axes \[m\].
    pub hoist_block_points: [Vec3; 2],
    /// The tugger lines as the plant has them; `None` when the scenario has none.
    pub tuggers: Option<hmc_plant::couplings::tugger::Tuggers>,
    /// Lower block width W_lb along y^h (the distance between the hoist mountings) \[m\].
    pub lower_block_width: f64,
    /// Side of the XY counterweight cube \[m\] (0: none): a steel cube of its mass, as the plant models its
    /// inertia.
    pub xy_counterweight_side: f64,
    /// Side of the COG counterweight cube \[m\] (0: none).
    pub cog_counterweight_side: f64,
    /// Display sizes.
    pub style: SceneStyle,
}

impl SceneGeometry {
    /// The scene geometry of a plant model.
    pub fn from_model(model: &PlantModel) -> Self {
        use hmc_plant::bodies::{CW_COG, CW_XY};
        let g = &model.scenario.plant.geometry;
        let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
        let cube = |mass: f64| if mass > 0.0 { (mass / g.counterweight_density).cbrt() } else { 0.0 };
        let hoist = &model.hoist;
        Self {
            blade_root: g.blade_root,
            blade_tip: g.blade_tip,
            hoist_crane_points: hoist.crane_points.each_ref().map(arr),
            hoist_block_points: hoist.block_points.each_ref().map(arr),
            tuggers: model.tuggers.enabled.then(|| model.tuggers.clone()),
            lower_block_width: (hoist.block_points[0] - hoist.block_points[1]).norm(),
            xy_counterweight_side: if model.joint_xy_cw.is_some() { cube(model.bodies.mass[CW_XY]) } else { 0.0 },
            cog_counterweight_side: if model.joint_cog_cw.is_some() { cube(model.bodies.mass[CW_COG]) } else { 0.0 },
            style: SceneStyle::default(),
        }
    }

    /// The scene geometry of `scenario`'s plant (builds the plant model).
    pub fn from_scenario(scenario: &Scenario) -> Result<Self, PlantError> {
        Ok(Self::from_model(&PlantModel::new(scenario)?))
    }
}

/// Foxglove `time` of a simulation time \[s\]: `{sec, nsec}`, clamped to ≥ 0 (non-finite → 0).
pub fn foxglove_time(sim_time: f64) -> Value {
    let ns = sim_time_nanos(sim_time);
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

/// Simulation time \[s\] in integer nanoseconds, rounded, clamped to ≥ 0 (non-finite → 0). This is the
/// log time the bridge and the recorder stamp messages with.
pub fn sim_time_nanos(sim_time: f64) -> u64 {
    if sim_time.is_finite() && sim_time > 0.0 {
        (sim_time * 1e9).round().min(u64::MAX as f64) as u64
    } else {
        0
    }
}

/// Rotate `v` by the unit quaternion `q = [w, x, y, z]`.
pub fn rotate(q: [f64; 4], v: Vec3) -> Vec3 {
    let [w, x, y, z] = q;
    let u = [x, y, z];
    let c1 = cross(u, v);
    let c2 = cross(u, c1);
    [v[0] + 2.0 * (w * c1[0] + c2[0]), v[1] + 2.0 * (w * c1[1] + c2[1]), v[2] + 2.0 * (w * c1[2] + c2[2])]
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// A point `p` given in a body's frame, expressed in G.
fn to_world(position: Vec3, q: [f64; 4], p: Vec3) -> Vec3 {
    add(position, rotate(normalized(q), p))
}

/// The quaternion normalised; identity when it is degenerate (a default-constructed state).
fn normalized(q: [f64; 4]) -> [f64; 4] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n.is_finite() && n > 1e-12 {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        [1.0, 0.0, 0.0, 0.0]
    }
}

fn vec3(v: Vec3) -> Value {
    json!({ "x": v[0], "y": v[1], "z": v[2] })
}

/// Foxglove quaternion `{x, y, z, w}` of `[w, x, y, z]`.
fn quat(q: [f64; 4]) -> Value {
    let q = normalized(q);
    json!({ "x": q[1], "y": q[2], "z": q[3], "w": q[0] })
}

fn identity_pose() -> Value {
    json!({ "position": vec3([0.0; 3]), "orientation": quat([1.0, 0.0, 0.0, 0.0]) })
}

fn pose_at(p: Vec3) -> Value {
    json!({ "position": vec3(p), "orientation": quat([1.0, 0.0, 0.0, 0.0]) })
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({ "r": r, "g": g, "b": b, "a": a })
}

const BLADE_COLOR: [f64; 4] = [0.85, 0.85, 0.9, 0.9];
const STEEL_COLOR: [f64; 4] = [0.35, 0.4, 0.45, 1.0];
const CABLE_COLOR: [f64; 4] = [0.95, 0.75, 0.1, 1.0];
const SLACK_COLOR: [f64; 4] = [0.9, 0.1, 0.1, 1.0];
const TARGET_COLOR: [f64; 4] = [0.1, 0.8, 0.2, 1.0];
const ROOT_COLOR: [f64; 4] = [0.9, 0.3, 0.1, 1.0];

fn c(rgba: [f64; 4]) -> Value {
    color(rgba[0], rgba[1], rgba[2], rgba[3])
}

/// Foxglove `LinePrimitive` type codes (schema `foxglove.LineType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineType {
    /// Connected segments 0-1, 1-2, …
    LineStrip = 0,
    /// Closed polygon.
    LineLoop = 1,
    /// Independent segments 0-1, 2-3, …
    LineList = 2,
}

fn line(kind: LineType, points: &[Vec3], thickness: f64, rgba: [f64; 4], colors: Option<Vec<[f64; 4]>>) -> Value {
    json!({
        "type": kind as u8,
        "pose": identity_pose(),
        "thickness": thickness,
        "scale_invariant": false,
        "points": points.iter().map(|p| vec3(*p)).collect::<Vec<_>>(),
        "color": c(rgba),
        "colors": colors.unwrap_or_default().into_iter().map(c).collect::<Vec<_>>(),
        "indices": [],
    })
}

fn cube(center: Vec3, size: Vec3, rgba: [f64; 4]) -> Value {
    json!({ "pose": pose_at(center), "size": vec3(size), "color": c(rgba) })
}

fn sphere(center: Vec3, d: f64, rgba: [f64; 4]) -> Value {
    json!({ "pose": pose_at(center), "size": vec3([d, d, d]), "color": c(rgba) })
}

fn text(at: Vec3, s: &str, rgba: [f64; 4]) -> Value {
    json!({ "pose": pose_at(at), "billboard": true, "font_size": 14.0, "scale_invariant": true,
            "color": c(rgba), "text": s })
}

/// A `foxglove.SceneEntity` with every required field; the primitive lists given are filled in.
fn entity(stamp: &Value, frame: &str, id: &str, frame_locked: bool, prims: &[(&str, Vec<Value>)]) -> Value {
    let mut e = json!({
        "timestamp": stamp,
        "frame_id": frame,
        "id": id,
        "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": frame_locked,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [], "triangles": [],
        "texts": [], "models": [],
    });
    for (k, v) in prims {
        e[*k] = Value::Array(v.clone());
    }
    e
}

/// The frame ids published by [`frame_transforms`], children of [`WORLD_FRAME`].
pub const FRAMES: [&str; 6] =
    ["crane_tip", "lower_block", "blade", "xy_counterweight", "cog_counterweight", "hub_target"];

/// `foxglove.FrameTransforms` of a plant state: every body's pose in `world` (G), and the hub target.
pub fn frame_transforms(state: &PlantState) -> Value {
    let stamp = foxglove_time(state.sim_time);
    let b = &state.bodies;
    let tf = |child: &str, p: Vec3, q: [f64; 4]| {
        json!({
            "timestamp": stamp,
            "parent_frame_id": WORLD_FRAME,
            "child_frame_id": child,
            "translation": vec3(p),
            "rotation": quat(q),
        })
    };
    json!({ "transforms": [
        tf(FRAMES[0], b.crane_tip.position, b.crane_tip.quaternion),
        tf(FRAMES[1], b.lower_block.position, b.lower_block.quaternion),
        tf(FRAMES[2], b.blade.position, b.blade.quaternion),
        tf(FRAMES[3], b.xy_counterweight.position, b.xy_counterweight.quaternion),
        tf(FRAMES[4], b.cog_counterweight.position, b.cog_counterweight.quaternion),
        tf(FRAMES[5], state.blade_root.target, [1.0, 0.0, 0.0, 0.0]),
    ]})
}

/// End points in G of the two main-hoist bundles `[+y, −y]`: (crane side, lower-block side).
pub fn hoist_points(state: &PlantState, geo: &SceneGeometry) -> [(Vec3, Vec3); 2] {
    let ct = &state.bodies.crane_tip;
    let lb = &state.bodies.lower_block;
    [0, 1].map(|i| {
        (
            to_world(ct.position, ct.quaternion, geo.hoist_crane_points[i]),
            to_world(lb.position, lb.quaternion, geo.hoist_block_points[i]),
        )
    })
}

/// End points in G of the two tugger lines `[+y, −y]`: (crane side, lower-block side), eq. 4.29–4.32: the
/// plant's crane-side mounting for the state's crane tip (it follows the tip by φ_t) and the lower-block
/// mounting. Both at the nominal mountings when the scenario has no tuggers.
pub fn tugger_points(state: &PlantState, geo: &SceneGeometry) -> [(Vec3, Vec3); 2] {
    let ct = &state.bodies.crane_tip;
    let lb = &state.bodies.lower_block;
    let v = |a: Vec3| Vector3::new(a[0], a[1], a[2]);
    [0, 1].map(|i| match &geo.tuggers {
        Some(t) => {
            let p = t.crane_mount(&v(ct.position), &v(ct.euler), i);
            let b = t.block_points[i];
            ([p.x, p.y, p.z], to_world(lb.position, lb.quaternion, [b.x, b.y, b.z]))
        }
        None => (lb.position, lb.position),
    })
}

/// The accuracy circle: `n` points at [`PIN_ACCURACY`] around `target` in the x–z plane of G.
pub fn accuracy_circle(target: Vec3, n: usize) -> Vec<Vec3> {
    let n = n.max(3);
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            [target[0] + PIN_ACCURACY * a.cos(), target[1], target[2] + PIN_ACCURACY * a.sin()]
        })
        .collect()
}

/// `foxglove.SceneUpdate` of a plant state: blade, lower block, counterweights, cables, tuggers and target.
pub fn scene_update(state: &PlantState, geo: &SceneGeometry) -> Value {
    let stamp = foxglove_time(state.sim_time);
    let st = &geo.style;
    let mut entities = Vec::with_capacity(7);

    // Blade: a box from root to tip along y^b, the axis, the root marked.
    let (r, t) = (geo.blade_root, geo.blade_tip);
    let mid = [(r[0] + t[0]) / 2.0, (r[1] + t[1]) / 2.0, (r[2] + t[2]) / 2.0];
    let len = ((t[0] - r[0]).powi(2) + (t[1] - r[1]).powi(2) + (t[2] - r[2]).powi(2)).sqrt();
    entities.push(entity(
        &stamp,
        "blade",
        "blade",
        true,
        &[
            ("cubes", vec![cube(mid, [st.blade_chord, len, st.blade_thickness], BLADE_COLOR)]),
            ("lines", vec![line(LineType::LineStrip, &[r, t], st.line_thickness, ROOT_COLOR, None)]),
            ("spheres", vec![sphere(r, st.marker_diameter * 2.0, ROOT_COLOR)]),
            ("texts", vec![text(r, "root", ROOT_COLOR)]),
        ],
    ));

    let [lx, lz] = st.lower_block_size;
    entities.push(entity(
        &stamp,
        "lower_block",
        "lower_block",
        true,
        &[("cubes", vec![cube([0.0; 3], [lx, geo.lower_block_width, lz], STEEL_COLOR)])],
    ));
    for (id, side) in
        [("xy_counterweight", geo.xy_counterweight_side), ("cog_counterweight", geo.cog_counterweight_side)]
    {
        if side > 0.0 {
            entities.push(entity(&stamp, id, id, true, &[("cubes", vec![cube([0.0; 3], [side; 3], STEEL_COLOR)])]));
        }
    }

    let segs = |pairs: &[(Vec3, Vec3); 2]| pairs.iter().flat_map(|(a, b)| [*a, *b]).collect::<Vec<_>>();
    let seg_colors = |slack: [bool; 2]| {
        slack
            .iter()
            .flat_map(|s| {
                let k = if *s { SLACK_COLOR } else { CABLE_COLOR };
                [k, k]
            })
            .collect::<Vec<_>>()
    };
    let hoist = hoist_points(state, geo);
    let hs = state.flags.hoist_slack;
    entities.push(entity(
        &stamp,
        WORLD_FRAME,
        "hoist",
        false,
        &[(
            "lines",
            vec![line(LineType::LineList, &segs(&hoist), st.line_thickness, CABLE_COLOR, Some(seg_colors([hs, hs])))],
        )],
    ));
    if geo.tuggers.is_some() {
        let tug = tugger_points(state, geo);
        entities.push(entity(
            &stamp,
            WORLD_FRAME,
            "tuggers",
            false,
            &[(
                "lines",
                vec![line(
                    LineType::LineList,
                    &segs(&tug),
                    st.line_thickness,
                    CABLE_COLOR,
                    Some(seg_colors(state.flags.tugger_slack)),
                )],
            )],
        ));
    }

    let target = state.blade_root.target;
    let within = state.blade_root.radial_error <= PIN_ACCURACY;
    entities.push(entity(
        &stamp,
        WORLD_FRAME,
        "hub_target",
        false,
        &[
            ("spheres", vec![sphere(target, st.marker_diameter, TARGET_COLOR)]),
            (
                "lines",
                vec![
                    line(
                        LineType::LineLoop,
                        &accuracy_circle(target, st.circle_segments),
                        st.line_thickness / 10.0,
                        TARGET_COLOR,
                        None,
                    ),
                    line(
                        LineType::LineStrip,
                        &[state.blade_root.position, target],
                        st.line_thickness / 10.0,
                        if within { TARGET_COLOR } else { SLACK_COLOR },
                        None,
                    ),
                ],
            ),
            (
                "texts",
                vec![text(
                    add(target, [0.0, 0.0, 0.5]),
                    &format!("radial error {:.0} mm", state.blade_root.radial_error * 1e3),
                    TARGET_COLOR,
                )],
            ),
        ],
    ));

    if let Some(e) = hub_entity(state, &stamp) {
        entities.push(e);
    }
    json!({ "deletions": [], "entities": entities })
}

const HUB_COLOR: [f64; 4] = [0.6, 0.62, 0.66, 0.85];
const NOMINAL_COLOR: [f64; 4] = [0.1, 0.8, 0.2, 0.3];

/// The moving hub (issue #20), when the state has one: the hub as a sphere of the IEA 15 MW hub's size
/// around its centre (the root target lies one hub radius from it along the blade, +y), the tower from its
/// fixed base at the mudline to the swaying tower top, a faint sphere at the nominal target, the sway as text.
pub fn hub_entity(state: &PlantState, stamp: &Value) -> Option<Value> {
    use hmc_hub::params::{HUB_OFFSET, HUB_RADIUS, TOWER_TOP_HEIGHT, WATER_DEPTH};
    let d = state.blade_root.target_displacement?;
    let t = state.blade_root.target;
    let centre = [t[0], t[1] - HUB_RADIUS, t[2]];
    let nominal = [t[0] - d[0], t[1] - d[1], t[2] - d[2]];
    // The rotor apex sits `HUB_OFFSET` = (−12.03 along the rotor axis, +5.61 up) from the tower top.
    let top = [centre[0] - HUB_OFFSET[0], centre[1], TOWER_TOP_HEIGHT + d[2]];
    let base = [nominal[0] - HUB_OFFSET[0], nominal[1] - HUB_RADIUS, -WATER_DEPTH];
    Some(entity(
        stamp,
        WORLD_FRAME,
        "hub",
        false,
        &[
            ("spheres", vec![sphere(centre, 2.0 * HUB_RADIUS, HUB_COLOR), sphere(nominal, 0.3, NOMINAL_COLOR)]),
            ("lines", vec![line(LineType::LineStrip, &[base, top, centre], 1.0, HUB_COLOR, None)]),
            (
                "texts",
                vec![text(
                    add(centre, [0.0, 0.0, HUB_RADIUS + 1.0]),
                    &format!("hub sway x {:+.0} mm, y {:+.0} mm", d[0] * 1e3, d[1] * 1e3),
                    HUB_COLOR,
                )],
            ),
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foxglove_schema::validate_foxglove;
    use hmc_messages::foxglove::{FRAME_TRANSFORMS_SCHEMA, SCENE_UPDATE_SCHEMA};
    use hmc_messages::BodyState;

    fn default_geometry() -> SceneGeometry {
        SceneGeometry::from_scenario(&Scenario::default()).expect("the default plant builds")
    }

    /// Geometric checks compare f64 results of a few additions/multiplications of O(100 m) values:
    /// 1e-9 m is ~1e4 ulp at that magnitude, far above rounding and far below any visible error.
    const TOL: f64 = 1e-9;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < TOL)
    }

    fn body(p: Vec3, q: [f64; 4]) -> BodyState {
        BodyState { position: p, quaternion: q, ..Default::default() }
    }

    /// The plant at its nominal initial pose (table E.3): every body upright at its table position.
    fn initial_state() -> PlantState {
        let id = [1.0, 0.0, 0.0, 0.0];
        let mut s = PlantState { sim_time: 12.345, ..Default::default() };
        s.bodies.crane_tip = body([41.87, 0.0, 193.34], id);
        s.bodies.lower_block = body([41.87, 0.0, 159.45], id);
        s.bodies.blade = body([41.87, 0.0, 150.0], id);
        s.bodies.xy_counterweight = body([41.87, 0.0, 154.73], id);
        s.bodies.cog_counterweight = body([41.87, 0.0, 157.09], id);
        s.blade_root.position = [41.87, -28.62, 150.0];
        s.blade_root.target = [41.87, -28.62, 150.0];
        s
    }

    fn xyz(v: &Value) -> Vec3 {
        [v["x"].as_f64().unwrap_or(f64::NAN), v["y"].as_f64().unwrap_or(f64::NAN), v["z"].as_f64().unwrap_or(f64::NAN)]
    }

    #[test]
    fn the_moving_hub_is_drawn_where_the_state_puts_it_and_only_then() {
        let geo = default_geometry();
        let mut s = initial_state();
        let ids = |v: &Value| -> Vec<String> {
            v["entities"].as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap().to_string()).collect()
        };
        assert!(!ids(&scene_update(&s, &geo)).contains(&"hub".to_string()), "no hub entity for the fixed hub");
        s.blade_root.target_displacement = Some([0.25, -0.1, 0.03]);
        s.blade_root.target = [41.87 + 0.25, -28.62 - 0.1, 150.03];
        let v = scene_update(&s, &geo);
        validate_foxglove(SCENE_UPDATE_SCHEMA, &v).unwrap();
        let hub = v["entities"].as_array().unwrap().iter().find(|e| e["id"] == "hub").expect("hub entity");
        let c = xyz(&hub["spheres"][0]["pose"]["position"]);
        assert!(close(c, [42.12, -28.72 - hmc_hub::params::HUB_RADIUS, 150.03]), "{c:?}");
        let nominal = xyz(&hub["spheres"][1]["pose"]["position"]);
        assert!(close(nominal, [41.87, -28.62, 150.0]), "{nominal:?}");
        // The tower's base stays at the mudline under the nominal hub; its top moves with the hub.
        let pts = hub["lines"][0]["points"].as_array().unwrap();
        let (base, top) = (xyz(&pts[0]), xyz(&pts[1]));
        assert!((base[2] + hmc_hub::params::WATER_DEPTH).abs() < 1e-9 && (top[0] - base[0] - 0.25).abs() < 1e-9);
    }

    #[test]
    fn rotation_by_quaternion_matches_the_analytic_quarter_turn() {
        // 90° about z: x → y, y → −x, z unchanged.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = [h, 0.0, 0.0, h];
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        assert!(close(rotate(q, [0.0, 2.0, 0.0]), [-2.0, 0.0, 0.0]));
        assert!(close(rotate(q, [0.0, 0.0, 3.0]), [0.0, 0.0, 3.0]));
    }

    #[test]
    fn transforms_carry_each_body_pose_in_foxglove_order_stamped_with_sim_time() {
        let mut s = initial_state();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        s.bodies.blade.quaternion = [h, 0.0, 0.0, h];
        let tf = frame_transforms(&s);
        let list = tf["transforms"].as_array().expect("array");
        assert_eq!(list.len(), FRAMES.len());
        let blade = list.iter().find(|t| t["child_frame_id"] == "blade").expect("blade frame");
        assert_eq!(blade["parent_frame_id"], WORLD_FRAME);
        assert!(close(xyz(&blade["translation"]), [41.87, 0.0, 150.0]));
        let r = &blade["rotation"];
        assert!((r["w"].as_f64().unwrap_or(0.0) - h).abs() < TOL && (r["z"].as_f64().unwrap_or(0.0) - h).abs() < TOL);
        // 12.345 s = 12 s + 345 000 000 ns exactly (rounded to the nanosecond).
        assert_eq!(blade["timestamp"], json!({"sec": 12, "nsec": 345_000_000}));
        let target = list.iter().find(|t| t["child_frame_id"] == "hub_target").expect("target frame");
        assert!(close(xyz(&target["translation"]), [41.87, -28.62, 150.0]));
    }

    #[test]
    fn hoist_lines_run_between_the_table_e3_mountings() {
        let s = initial_state();
        let geo = default_geometry();
        let [p, m] = hoist_points(&s, &geo);
        // MODEL.md §3: crane tip (0, ±5, 0)^c, lower block (0, ±5, 2)^h, both bodies upright.
        assert!(close(p.0, [41.87, 5.0, 193.34]) && close(p.1, [41.87, 5.0, 161.45]), "{p:?}");
        assert!(close(m.0, [41.87, -5.0, 193.34]) && close(m.1, [41.87, -5.0, 161.45]), "{m:?}");
        // A yawed lower block (90° about z) moves its mountings to (∓5, 0) around its COG.
        let mut s2 = s.clone();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        s2.bodies.lower_block.quaternion = [h, 0.0, 0.0, h];
        let [p2, _] = hoist_points(&s2, &geo);
        assert!(close(p2.1, [41.87 - 5.0, 0.0, 161.45]), "{p2:?}");
    }

    /// The plant's crane-side tugger mountings, and a state whose crane tip sits at the plant's nominal pose.
    fn tugger_case(sc: &Scenario) -> (PlantModel, SceneGeometry, PlantState) {
        let model = PlantModel::new(sc).expect("plant");
        let geo = SceneGeometry::from_model(&model);
        let mut s = initial_state();
        let n = model.tuggers.crane_tip_nominal;
        s.bodies.crane_tip.position = [n.x, n.y, n.z];
        (model, geo, s)
    }

    #[test]
    fn tugger_crane_points_follow_the_tip_by_phi_t() {
        let (model, geo, mut s) = tugger_case(&Scenario::default());
        let c = model.tuggers.crane_centre;
        // docs/MODEL.md §3: crane side (33.42, ±5, 159.45) at table E.3's pose; the plant's equilibrium moves
        // the whole lift (crane tip and boom points with it) so that the root sits at p_hub.
        let shift = model.crane_nominal - Vector3::from(Scenario::default().plant.geometry.crane_tip);
        assert!((c.x - shift.x - 33.42).abs() < TOL && (c.z - shift.z - 159.45).abs() < TOL, "{c:?} {shift:?}");
        let [p, m] = tugger_points(&s, &geo);
        assert!(close(p.0, [c.x, c.y + 5.0, c.z]) && close(m.0, [c.x, c.y - 5.0, c.z]), "{p:?} {m:?}");
        // eq. 4.29 with H_c = 168.34, H_pd = 32.5, L_mh = 33.89 (table E.3).
        let phi = (168.34 - 32.5 - 33.89) / (168.34 - 32.5);
        assert!((geo.tuggers.as_ref().expect("tuggers").phi - phi).abs() < 1e-12);
        // eq. 4.30: the crane-side points follow the tip's displacement by φ_t (the lower block's height
        // does not move them).
        s.bodies.crane_tip.position[0] += 1.0;
        s.bodies.crane_tip.position[1] -= 0.5;
        s.bodies.crane_tip.position[2] -= 0.2;
        s.bodies.lower_block.position[2] = 159.0;
        let [p, _] = tugger_points(&s, &geo);
        assert!(close(p.0, [c.x + phi, c.y + 5.0 - 0.5 * phi, c.z - 0.2 * phi]), "{p:?}");
        // The line's LB end is the plant's LB mounting (0, +5, 0)^h.
        assert!(close(p.1, [s.bodies.lower_block.position[0], 5.0, 159.0]), "{p:?}");
    }

    #[test]
    fn tugger_crane_points_are_the_plants_in_every_geometry() {
        // The power swivel's XY-plane model takes table E.2's 38.34 m hoist: the boom point moves down the boom
        // line to x = 32.31 m (docs/plant.md, decision 5), where a scene built from the scenario keys alone
        // drew it at 33.42 m.
        let mut sc = Scenario::default();
        sc.plant.planar = hmc_messages::scenario::plant::PlanarModel::XyPlane;
        sc.plant.configuration = hmc_messages::scenario::plant::Configuration::PowerSwivel;
        let (model, geo, s) = tugger_case(&sc);
        let shift = model.crane_nominal - Vector3::from(sc.plant.geometry.crane_tip);
        let c = model.tuggers.crane_centre;
        assert!((c.x - shift.x - 32.31).abs() < 0.01, "boom point {c:?} (shift {shift:?})");
        let [p, m] = tugger_points(&s, &geo);
        assert!(close(p.0, [c.x, c.y + 5.0, c.z]) && close(m.0, [c.x, c.y - 5.0, c.z]), "{p:?} {m:?}");
    }

    #[test]
    fn accuracy_circle_lies_at_60_mm_in_the_xz_plane() {
        let t = [41.87, -28.62, 150.0];
        let pts = accuracy_circle(t, 48);
        assert_eq!(pts.len(), 48);
        for p in pts {
            let r = ((p[0] - t[0]).powi(2) + (p[2] - t[2]).powi(2)).sqrt();
            assert!((r - 0.060).abs() < 1e-12 && p[1] == t[1], "{p:?}");
        }
    }

    #[test]
    fn scene_marks_the_root_and_draws_every_part() {
        let s = initial_state();
        let scene = scene_update(&s, &default_geometry());
        let ents = scene["entities"].as_array().expect("entities");
        let ids: Vec<&str> = ents.iter().filter_map(|e| e["id"].as_str()).collect();
        for id in ["blade", "lower_block", "xy_counterweight", "cog_counterweight", "hoist", "tuggers", "hub_target"] {
            assert!(ids.contains(&id), "missing entity {id}: {ids:?}");
        }
        let blade = ents.iter().find(|e| e["id"] == "blade").expect("blade");
        assert_eq!(blade["frame_id"], "blade");
        assert!(close(xyz(&blade["spheres"][0]["pose"]["position"]), [0.0, -28.62, 0.0]));
        // Box from root (−28.62) to tip (+88.56): centre 29.97, length 117.18 (the blade length).
        assert!(close(xyz(&blade["cubes"][0]["pose"]["position"]), [0.0, 29.97, 0.0]));
        assert!((blade["cubes"][0]["size"]["y"].as_f64().unwrap_or(0.0) - 117.18).abs() < TOL);
        // 125 t of steel (7850 kg/m³) is a cube of side ∛(125000/7850) m.
        let cw = ents.iter().find(|e| e["id"] == "xy_counterweight").expect("cw");
        let side = (125_000.0f64 / 7850.0).cbrt();
        assert!((cw["cubes"][0]["size"]["x"].as_f64().unwrap_or(0.0) - side).abs() < TOL);
    }

    #[test]
    fn scene_without_tuggers_or_counterweights_omits_them() {
        let mut sc = Scenario::default();
        sc.plant.tugger.enabled = false;
        sc.plant.configuration = hmc_messages::scenario::plant::Configuration::Baseline;
        let geo = SceneGeometry::from_scenario(&sc).expect("baseline plant");
        let scene = scene_update(&initial_state(), &geo);
        let ids: Vec<&str> =
            scene["entities"].as_array().expect("entities").iter().filter_map(|e| e["id"].as_str()).collect();
        assert!(!ids.contains(&"tuggers") && !ids.contains(&"xy_counterweight"), "{ids:?}");
    }

    #[test]
    fn scene_and_transforms_validate_against_the_foxglove_schemas() {
        let mut s = initial_state();
        s.flags.tugger_slack = [true, false];
        s.blade_root.radial_error = 0.1;
        let geo = default_geometry();
        validate_foxglove(FRAME_TRANSFORMS_SCHEMA, &frame_transforms(&s)).expect("transforms valid");
        validate_foxglove(SCENE_UPDATE_SCHEMA, &scene_update(&s, &geo)).expect("scene valid");
        // A default state (zero quaternions, t = 0) still gives valid messages.
        let d = PlantState::default();
        validate_foxglove(FRAME_TRANSFORMS_SCHEMA, &frame_transforms(&d)).expect("default transforms valid");
        validate_foxglove(SCENE_UPDATE_SCHEMA, &scene_update(&d, &geo)).expect("default scene valid");
    }

    #[test]
    fn validator_rejects_what_the_schemas_forbid() {
        let s = initial_state();
        let good = frame_transforms(&s);
        let mut missing = good.clone();
        missing["transforms"][0].as_object_mut().map(|o| o.remove("rotation"));
        assert!(validate_foxglove(FRAME_TRANSFORMS_SCHEMA, &missing).unwrap_err().contains("rotation"));
        let mut nsec = good.clone();
        nsec["transforms"][0]["timestamp"]["nsec"] = json!(1_000_000_000u64);
        assert!(validate_foxglove(FRAME_TRANSFORMS_SCHEMA, &nsec).unwrap_err().contains("maximum"));
        let mut ty = good;
        ty["transforms"][1]["translation"]["x"] = json!("41.87");
        assert!(validate_foxglove(FRAME_TRANSFORMS_SCHEMA, &ty).unwrap_err().contains("expected number"));
        let mut scene = scene_update(&s, &default_geometry());
        scene["entities"][0]["lines"][0]["type"] = json!(7);
        assert!(validate_foxglove(SCENE_UPDATE_SCHEMA, &scene).unwrap_err().contains("oneOf"));
    }

    #[test]
    fn negative_or_non_finite_times_clamp_to_zero() {
        assert_eq!(foxglove_time(-1.0), json!({"sec": 0, "nsec": 0}));
        assert_eq!(foxglove_time(f64::NAN), json!({"sec": 0, "nsec": 0}));
        assert_eq!(sim_time_nanos(600.01), 600_010_000_000);
    }
}
