//! # hmc-messages — the one contract of the hmc-cosim co-simulation
//!
//! Every payload that crosses Zenoh is one of the types in this crate, encoded as JSON (UTF-8,
//! `serde_json`). Any client, in any language, that reads and writes these JSON documents can take part in a
//! run: the JSON Schemas generated from these types are exported to `docs/schemas/` (`hmc schemas`).
//!
//! Conventions, for every type here:
//! - SI units: m, s, kg, N, N m, rad, rad/s, W. Angles are radians unless a field name says otherwise.
//! - Frames (MODEL.md §1): **G** global — origin at mean sea level on the crane slew axis, z up, y along the
//!   vessel heading, x along the boom's projection. **H** hook — origin at the lower-block COG, axes fixed to
//!   the lower block. **B** blade — origin at the blade+yoke COG, y^b along the blade axis (root at negative
//!   y^b), z^b up at t = 0.
//! - Euler angles `[roll α, pitch β, yaw γ]` with R = R3(γ)·R1(α)·R2(β) (study eq. 5.5).
//! - Vectors are `[x, y, z]` arrays.
//! - Every message carries [`SCHEMA_VERSION`] in `schema_version` and a per-publisher, per-topic sequence
//!   number `seq` that starts at 0 and increases by one per message (the recorder checks it for gaps).
//! - `step` is the exchange index k (sim time = k · exchange interval).
//!
//! Decoding goes through [`decode`], which rejects malformed JSON, wrong schemas, unknown fields, wrong schema
//! versions and non-finite or out-of-range numbers with a [`Rejection`] whose [`Rejection::reason`] is a
//! short stable tag, counted per topic in the server's status.

pub mod foxglove;
pub mod scenario;
pub mod topics;
mod types;
mod validate;

pub use topics::Topics;
pub use types::*;
pub use validate::{bounds, decode, encode, json_kind, RejectReason, Rejection, Validate, MAX_PAYLOAD_BYTES};

/// Version of the message contract. Bumped on every incompatible change of any payload type.
pub const SCHEMA_VERSION: u32 = 1;

/// Largest text file (scenario, study) read from a path a user gives \[bytes\]: the full reference scenario
/// is ≈ 20 KB; 16 MiB is far beyond any real one and keeps `/dev/zero` or a wrong, huge file from
/// exhausting memory.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;

/// Read a UTF-8 text file of at most `limit` bytes: a longer (or endless, like `/dev/zero`) input is an
/// error once `limit` + 1 bytes were read, never an unbounded read.
pub fn read_text_bounded(path: &std::path::Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read as _;
    let mut text = String::new();
    std::fs::File::open(path)?.take(limit + 1).read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than the limit of {limit} bytes"),
        ));
    }
    Ok(text)
}

/// Names of the payload types with their JSON Schemas, generated from the Rust types (never hand-written).
/// Used by `hmc schemas` (writes `docs/schemas/*.json`) and by the recorder (MCAP schema records).
/// Descriptions are the doc comments as a schema reader sees them: rustdoc's escaped brackets (`\[W\]`) and
/// intra-doc links (``[`Type`]``) are written plainly (`[W]`, `` `Type` ``).
pub fn schemas() -> Vec<(&'static str, schemars::schema::RootSchema)> {
    use schemars::schema_for;
    let all = vec![
        ("PlantState", schema_for!(PlantState)),
        ("WindLoads", schema_for!(WindLoads)),
        ("HubWind", schema_for!(HubWind)),
        ("HubMotion", schema_for!(HubMotion)),
        ("Command", schema_for!(Command)),
        ("Status", schema_for!(Status)),
        ("Clock", schema_for!(Clock)),
        ("Heartbeat", schema_for!(Heartbeat)),
        ("ControlRequest", schema_for!(ControlRequest)),
        ("ControlReply", schema_for!(ControlReply)),
        ("NodeStatus", schema_for!(NodeStatus)),
    ];
    all.into_iter().map(|(name, schema)| (name, plain_descriptions(schema))).collect()
}

/// `schema` with every `description` rewritten by [`plain_doc`].
fn plain_descriptions(schema: schemars::schema::RootSchema) -> schemars::schema::RootSchema {
    fn walk(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                for (key, value) in map.iter_mut() {
                    match value {
                        serde_json::Value::String(text) if key == "description" => *text = plain_doc(text),
                        _ => walk(value),
                    }
                }
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(walk),
            _ => {}
        }
    }
    let Ok(mut value) = serde_json::to_value(&schema) else { return schema };
    walk(&mut value);
    serde_json::from_value(value).unwrap_or(schema)
}

/// A doc comment as plain text: `\[` → `[`, `\]` → `]`, ``[`X`]`` → `` `X` ``.
fn plain_doc(text: &str) -> String {
    text.replace("\\[", "[").replace("\\]", "]").replace("[`", "`").replace("`]", "`")
}

/// The JSON Schema of the named payload type, as a JSON string (for MCAP schema records).
/// Also returns the vendored Foxglove schemas of the `viz/**` topics (`foxglove.FrameTransforms`,
/// `foxglove.SceneUpdate`, see [`foxglove`]).
pub fn schema_json(name: &str) -> Option<String> {
    if let Some(s) = foxglove::foxglove_schema_json(name) {
        return Some(s.to_string());
    }
    schemas().into_iter().find(|(n, _)| *n == name).and_then(|(_, s)| serde_json::to_string_pretty(&s).ok())
}
