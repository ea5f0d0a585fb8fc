//! The Foxglove well-known schemas of the `viz/**` topics (the 3D scene the live bridge publishes and the
//! recorder records): their names and the JSON Schemas vendored in `messages/schemas/foxglove/` (from the npm
//! package `@foxglove/schemas` 2.1.0, MIT, see the README there). The scene itself is built by the live
//! bridge (`hmc_live_bridge::scene`) from the plant model's geometry.

/// Foxglove schema name of the transform topic `viz/tf`.
pub const FRAME_TRANSFORMS_SCHEMA: &str = "foxglove.FrameTransforms";
/// Foxglove schema name of the scene topic `viz/scene`.
pub const SCENE_UPDATE_SCHEMA: &str = "foxglove.SceneUpdate";

/// JSON Schema of `foxglove.FrameTransforms`, vendored from `@foxglove/schemas` 2.1.0 (MIT).
pub const FRAME_TRANSFORMS_JSON_SCHEMA: &str = include_str!("../schemas/foxglove/FrameTransforms.json");
/// JSON Schema of `foxglove.SceneUpdate`, vendored from `@foxglove/schemas` 2.1.0 (MIT).
pub const SCENE_UPDATE_JSON_SCHEMA: &str = include_str!("../schemas/foxglove/SceneUpdate.json");

/// The vendored Foxglove JSON Schema of `name` (`foxglove.FrameTransforms` or `foxglove.SceneUpdate`).
pub fn foxglove_schema_json(name: &str) -> Option<&'static str> {
    match name {
        FRAME_TRANSFORMS_SCHEMA => Some(FRAME_TRANSFORMS_JSON_SCHEMA),
        SCENE_UPDATE_SCHEMA => Some(SCENE_UPDATE_JSON_SCHEMA),
        _ => None,
    }
}
