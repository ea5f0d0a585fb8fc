//! The Foxglove layout in the repo (docs/foxglove-layout.json) only refers to fields that exist: every
//! plot path resolves to a number in a serialized `PlantState`, and the 3D panel shows the scene topic.

use serde_json::Value;

const LAYOUT: &str = include_str!("../docs/foxglove-layout.json");
const PREFIX: &str = "hmc/reference/";

/// Resolve a Foxglove message path like `blade_root.error[0]` in a JSON value.
fn resolve<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    let mut cur = v;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => (n, Some(rest.trim_end_matches(']').parse::<usize>().ok()?)),
            None => (part, None),
        };
        cur = cur.get(name)?;
        if let Some(i) = index {
            cur = cur.get(i)?;
        }
    }
    Some(cur)
}

#[test]
fn every_plot_path_is_a_number_of_the_plant_state() {
    let layout: Value = serde_json::from_str(LAYOUT).expect("layout is JSON");
    let state = serde_json::to_value(hmc_messages::PlantState::default()).expect("state serialises");
    let configs = layout["configById"].as_object().expect("configById");
    let mut plots = 0;
    for (id, cfg) in configs.iter().filter(|(id, _)| id.starts_with("Plot!")) {
        plots += 1;
        let mut paths: Vec<&str> =
            cfg["paths"].as_array().expect("paths").iter().filter_map(|p| p["value"].as_str()).collect();
        paths.extend(cfg["xAxisPath"]["value"].as_str());
        assert!(!paths.is_empty(), "{id} has no series");
        for p in paths {
            let rest = p.strip_prefix(PREFIX).unwrap_or_else(|| panic!("{id}: {p} is not under {PREFIX}"));
            let field =
                rest.strip_prefix("plant/state.").unwrap_or_else(|| panic!("{id}: {p} is not a plant-state path"));
            let v = resolve(&state, field).unwrap_or_else(|| panic!("{id}: {field} is not a PlantState field"));
            assert!(v.is_number(), "{id}: {field} is {v}, not a number");
        }
    }
    // Root error, strokes, tugger tensions, gyro angle, UQC moment vs slip limit (issue 9).
    assert_eq!(plots, 5);
}

#[test]
fn the_3d_panel_shows_the_scene_topic_and_the_mosaic_names_every_panel() {
    let layout: Value = serde_json::from_str(LAYOUT).expect("layout is JSON");
    let three_d = &layout["configById"]["3D!hmc-scene"];
    let scene_topic = format!("{PREFIX}viz/scene");
    assert_eq!(three_d["topics"][&scene_topic]["visible"], Value::Bool(true));
    fn leaves(v: &Value, out: &mut Vec<String>) {
        match v {
            Value::String(s) => out.push(s.clone()),
            Value::Object(o) => {
                for k in ["first", "second"] {
                    if let Some(x) = o.get(k) {
                        leaves(x, out);
                    }
                }
            }
            _ => {}
        }
    }
    let mut ids = Vec::new();
    leaves(&layout["layout"], &mut ids);
    let mut configured: Vec<String> = layout["configById"].as_object().expect("configById").keys().cloned().collect();
    ids.sort();
    configured.sort();
    assert_eq!(ids, configured);
}
