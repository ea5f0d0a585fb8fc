//! Decoding with validation: every consumer of a topic goes through [`decode`].

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::types::*;
use crate::SCHEMA_VERSION;

/// Largest payload any node accepts \[bytes\]. A plant state is ~4 KB; 1 MiB leaves room for growth while a
/// 10 MB garbage payload is rejected before parsing.
pub const MAX_PAYLOAD_BYTES: usize = 1 << 20;

/// Why a payload was rejected. [`RejectReason::as_str`] is the stable tag counted in status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RejectReason {
    /// Larger than [`MAX_PAYLOAD_BYTES`].
    TooLarge,
    /// Not UTF-8 or not JSON at all.
    Malformed,
    /// Valid JSON, but not this payload type (missing, extra or mistyped fields).
    WrongSchema,
    /// `schema_version` differs from [`SCHEMA_VERSION`].
    WrongVersion,
    /// A number is NaN or infinite.
    NonFinite,
    /// A number is outside its physical range.
    OutOfRange,
    /// A step number that does not fit the exchange (from the past or the future).
    WrongStep,
    /// A command from another `controller_id` than the one the run locked onto (sim-server takes the first
    /// controller whose command it used and refuses every other for the rest of the run).
    OtherController,
}

impl RejectReason {
    /// Stable short tag.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::TooLarge => "too_large",
            Self::Malformed => "malformed",
            Self::WrongSchema => "wrong_schema",
            Self::WrongVersion => "wrong_version",
            Self::NonFinite => "non_finite",
            Self::OutOfRange => "out_of_range",
            Self::WrongStep => "wrong_step",
            Self::OtherController => "other_controller",
        }
    }
}

/// A rejected payload: the reason tag and a human-readable detail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{} payload rejected ({}): {detail}", .type_name, .reason.as_str())]
pub struct Rejection {
    /// Reason tag.
    pub reason: RejectReason,
    /// Payload type that was expected.
    pub type_name: &'static str,
    /// What was wrong, naming the field where known.
    pub detail: String,
}

impl Rejection {
    /// A rejection of `type_name` for `reason`.
    pub fn new(type_name: &'static str, reason: RejectReason, detail: impl Into<String>) -> Self {
        Self { reason, type_name, detail: detail.into() }
    }
}

/// Checks beyond the JSON shape: schema version, finiteness, physical ranges. `Serialize` so that
/// [`decode`] can compare the input's shape with the message's own encoding.
pub trait Validate: Serialize {
    /// Type name used in rejections.
    const NAME: &'static str;
    /// The `schema_version` field.
    fn schema_version(&self) -> u32;
    /// Check finiteness and ranges; the default checks nothing beyond the version.
    fn check(&self) -> Result<(), Rejection> {
        Ok(())
    }
}

/// A JSON value parsed strictly: an object with a repeated key is an error (RFC 8259 §4 leaves duplicate
/// names to the implementation; serde_json keeps the last one, which would let a payload mean two things).
struct StrictJson(serde_json::Value);

impl<'de> serde::Deserialize<'de> for StrictJson {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(StrictJson)
    }
}

struct StrictVisitor;

impl<'de> serde::de::Visitor<'de> for StrictVisitor {
    type Value = serde_json::Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_i64<E>(self, v: i64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_u64<E>(self, v: u64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_f64<E>(self, v: f64) -> Result<Self::Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number))
    }
    fn visit_str<E>(self, v: &str) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_string<E>(self, v: String) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_none<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::new();
        while let Some(StrictJson(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(serde_json::Value::Array(out))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(serde::de::Error::custom(format!("duplicate key `{key}`")));
            }
            let StrictJson(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(serde_json::Value::Object(out))
    }
}

/// What kind of JSON value `v` is, for error messages ("a number", "an object", "null", …).
pub fn json_kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}

/// The first path where `input` has an array and the message's own encoding `canonical` an object.
fn array_for_object(input: &serde_json::Value, canonical: &serde_json::Value, path: &str) -> Option<String> {
    use serde_json::Value::{Array, Object};
    match (input, canonical) {
        (Array(_), Object(_)) => Some(if path.is_empty() { "(top level)".into() } else { path.to_string() }),
        (Object(a), Object(b)) => b.iter().find_map(|(k, vb)| {
            let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
            a.get(k).and_then(|va| array_for_object(va, vb, &p))
        }),
        (Array(a), Array(b)) => {
            a.iter().zip(b).enumerate().find_map(|(i, (va, vb))| array_for_object(va, vb, &format!("{path}[{i}]")))
        }
        _ => None,
    }
}

/// Decode and validate a payload of type `T`.
pub fn decode<T: DeserializeOwned + Validate>(bytes: &[u8]) -> Result<T, Rejection> {
    if bytes.len() > MAX_PAYLOAD_BYTES {
        return Err(Rejection::new(
            T::NAME,
            RejectReason::TooLarge,
            format!("{} bytes > limit {MAX_PAYLOAD_BYTES}", bytes.len()),
        ));
    }
    // Fast path: a payload that is exactly the canonical encoding of the message it parses to (what every
    // node built on this crate sends) has no repeated key, no array in place of an object and no unknown
    // field, so the strict checks below would pass it: one typed parse and one encoding instead of four
    // passes (issue #16: 81 → ≈ 35 µs for a plant state). Anything else takes the strict path, which
    // decides alone what is accepted and why not.
    if let Ok(msg) = serde_json::from_slice::<T>(bytes) {
        if encode(&msg) == bytes {
            return versioned_and_checked(msg);
        }
    }
    decode_strict(bytes)
}

/// [`decode`] without its fast path: every check on every payload.
fn decode_strict<T: DeserializeOwned + Validate>(bytes: &[u8]) -> Result<T, Rejection> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| Rejection::new(T::NAME, RejectReason::Malformed, format!("not UTF-8: {e}")))?;
    // First parse as untyped JSON to tell garbage apart from the wrong schema. Strict: a repeated key is
    // malformed (serde_json alone keeps the last one, so two readers could see two different messages).
    let value: serde_json::Value = serde_json::from_str::<StrictJson>(text)
        .map_err(|e| Rejection::new(T::NAME, RejectReason::Malformed, format!("not strict JSON: {e}")))?
        .0;
    if !value.is_object() {
        return Err(Rejection::new(
            T::NAME,
            RejectReason::WrongSchema,
            format!("expected a JSON object, found {}", json_kind(&value)),
        ));
    }
    let msg: T =
        T::deserialize(&value).map_err(|e| Rejection::new(T::NAME, RejectReason::WrongSchema, e.to_string()))?;
    // serde's derived structs also accept a JSON array (fields by position): refuse an array wherever the
    // message's own encoding has an object.
    let canonical = serde_json::to_value(&msg)
        .map_err(|e| Rejection::new(T::NAME, RejectReason::WrongSchema, format!("cannot re-encode: {e}")))?;
    if let Some(path) = array_for_object(&value, &canonical, "") {
        return Err(Rejection::new(
            T::NAME,
            RejectReason::WrongSchema,
            format!("`{path}` is a JSON array where an object is expected"),
        ));
    }
    versioned_and_checked(msg)
}

/// The schema version and the message's own checks (finiteness, ranges), after it was decoded.
fn versioned_and_checked<T: Validate>(msg: T) -> Result<T, Rejection> {
    if msg.schema_version() != SCHEMA_VERSION {
        return Err(Rejection::new(
            T::NAME,
            RejectReason::WrongVersion,
            format!("schema_version {} (this build speaks {SCHEMA_VERSION})", msg.schema_version()),
        ));
    }
    msg.check()?;
    Ok(msg)
}

/// Encode a payload as JSON bytes.
pub fn encode<T: Serialize>(msg: &T) -> Vec<u8> {
    // Serialising plain structs of numbers, strings and maps with string keys cannot fail.
    serde_json::to_vec(msg).unwrap_or_default()
}

fn finite(name: &'static str, field: &str, values: &[f64]) -> Result<(), Rejection> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Rejection::new(name, RejectReason::NonFinite, format!("{field}[{i}] = {}", values[i]))),
        None => Ok(()),
    }
}

fn bounded(name: &'static str, field: &str, values: &[f64], limit: f64) -> Result<(), Rejection> {
    finite(name, field, values)?;
    match values.iter().position(|v| v.abs() > limit) {
        Some(i) => {
            Err(Rejection::new(name, RejectReason::OutOfRange, format!("{field}[{i}] = {} beyond ±{limit}", values[i])))
        }
        None => Ok(()),
    }
}

/// Plausibility bounds for incoming numbers. They reject garbage (1e300 N), not control decisions: a
/// command inside these bounds but outside the actuator limits is clamped by the plant and flagged.
pub mod bounds {
    /// |force| on the blade \[N\]: 100× the largest load expected from a 50 m/s gust on the blade.
    pub const MAX_FORCE: f64 = 1.0e8;
    /// |moment| about the blade COG [N m].
    pub const MAX_MOMENT: f64 = 1.0e10;
    /// |wind speed| component [m/s].
    pub const MAX_WIND: f64 = 200.0;
    /// |stroke reference| \[m\].
    pub const MAX_STROKE_REF: f64 = 100.0;
    /// |rate reference| [rad/s].
    pub const MAX_RATE_REF: f64 = 100.0;
    /// |angle reference| \[rad\].
    pub const MAX_ANGLE_REF: f64 = 100.0;
    /// |hub displacement| component \[m\]: a tower-top sway of metres is already a storm; 50 m is garbage.
    pub const MAX_HUB_DISPLACEMENT: f64 = 50.0;
    /// |hub velocity| component [m/s].
    pub const MAX_HUB_VELOCITY: f64 = 50.0;
    /// |hub acceleration| component [m/s²] (≈ 10 g).
    pub const MAX_HUB_ACCELERATION: f64 = 100.0;
}

impl Validate for HubMotion {
    const NAME: &'static str = "HubMotion";
    fn schema_version(&self) -> u32 {
        self.schema_version
    }
    fn check(&self) -> Result<(), Rejection> {
        finite(Self::NAME, "sim_time", &[self.sim_time])?;
        finite(Self::NAME, "position", &self.position)?;
        bounded(Self::NAME, "displacement", &self.displacement, bounds::MAX_HUB_DISPLACEMENT)?;
        bounded(Self::NAME, "velocity", &self.velocity, bounds::MAX_HUB_VELOCITY)?;
        bounded(Self::NAME, "acceleration", &self.acceleration, bounds::MAX_HUB_ACCELERATION)?;
        if self.source.is_empty() || self.source.len() > 128 {
            return Err(Rejection::new(Self::NAME, RejectReason::OutOfRange, "source must be 1..=128 characters"));
        }
        Ok(())
    }
}

impl Validate for WindLoads {
    const NAME: &'static str = "WindLoads";
    fn schema_version(&self) -> u32 {
        self.schema_version
    }
    fn check(&self) -> Result<(), Rejection> {
        finite(Self::NAME, "sim_time", &[self.sim_time])?;
        bounded(Self::NAME, "force", &self.force, bounds::MAX_FORCE)?;
        bounded(Self::NAME, "moment", &self.moment, bounds::MAX_MOMENT)?;
        bounded(Self::NAME, "hub_wind", &self.hub_wind, bounds::MAX_WIND)?;
        if let Some(v) = &self.vanes {
            bounded(Self::NAME, "vanes.force", &v.force, bounds::MAX_FORCE)?;
            bounded(Self::NAME, "vanes.moment", &v.moment, bounds::MAX_MOMENT)?;
        }
        Ok(())
    }
}

impl Validate for Command {
    const NAME: &'static str = "Command";
    fn schema_version(&self) -> u32 {
        self.schema_version
    }
    fn check(&self) -> Result<(), Rejection> {
        bounded(Self::NAME, "xy_table", &self.xy_table, bounds::MAX_STROKE_REF)?;
        bounded(Self::NAME, "cog_shift", &[self.cog_shift], bounds::MAX_STROKE_REF)?;
        bounded(Self::NAME, "gyro_rate", &[self.gyro_rate], bounds::MAX_RATE_REF)?;
        bounded(Self::NAME, "power_swivel_rate", &[self.power_swivel_rate], bounds::MAX_RATE_REF)?;
        bounded(Self::NAME, "wind_vane_angle", &[self.wind_vane_angle], bounds::MAX_ANGLE_REF)?;
        bounded(Self::NAME, "power_swivel_angle", &[self.power_swivel_angle], bounds::MAX_ANGLE_REF)?;
        if self.controller_id.is_empty() || self.controller_id.len() > 128 {
            return Err(Rejection::new(
                Self::NAME,
                RejectReason::OutOfRange,
                "controller_id must be 1..=128 characters",
            ));
        }
        Ok(())
    }
}

fn body_finite(name: &'static str, field: &str, b: &BodyState) -> Result<(), Rejection> {
    finite(name, &format!("{field}.position"), &b.position)?;
    finite(name, &format!("{field}.euler"), &b.euler)?;
    finite(name, &format!("{field}.quaternion"), &b.quaternion)?;
    finite(name, &format!("{field}.velocity"), &b.velocity)?;
    finite(name, &format!("{field}.angular_velocity"), &b.angular_velocity)
}

impl Validate for PlantState {
    const NAME: &'static str = "PlantState";
    fn schema_version(&self) -> u32 {
        self.schema_version
    }
    fn check(&self) -> Result<(), Rejection> {
        finite(Self::NAME, "sim_time", &[self.sim_time])?;
        let b = &self.bodies;
        body_finite(Self::NAME, "bodies.crane_tip", &b.crane_tip)?;
        body_finite(Self::NAME, "bodies.lower_block", &b.lower_block)?;
        body_finite(Self::NAME, "bodies.blade", &b.blade)?;
        body_finite(Self::NAME, "bodies.xy_counterweight", &b.xy_counterweight)?;
        body_finite(Self::NAME, "bodies.cog_counterweight", &b.cog_counterweight)?;
        let m = &self.measurement;
        finite(Self::NAME, "measurement.root_position", &m.root_position)?;
        finite(Self::NAME, "measurement.root_velocity", &m.root_velocity)?;
        finite(Self::NAME, "measurement.xy_strokes", &m.xy_strokes)?;
        finite(
            Self::NAME,
            "measurement",
            &[m.cog_shift_stroke, m.gyro_angle, m.gyro_rate, m.blade_yaw, m.blade_yaw_rate],
        )?;
        finite(Self::NAME, "blade_root.position", &self.blade_root.position)?;
        finite(Self::NAME, "blade_root.velocity", &self.blade_root.velocity)
    }
}

macro_rules! versioned {
    ($($t:ty),*) => {$(
        impl Validate for $t {
            const NAME: &'static str = stringify!($t);
            fn schema_version(&self) -> u32 { self.schema_version }
        }
    )*};
}
versioned!(HubWind, Status, Clock, Heartbeat, NodeStatus, ControlReply);

impl Validate for ControlRequest {
    const NAME: &'static str = "ControlRequest";
    fn schema_version(&self) -> u32 {
        SCHEMA_VERSION
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command() -> Command {
        Command { schema_version: SCHEMA_VERSION, controller_id: "test".into(), ..Default::default() }
    }

    #[test]
    fn a_valid_command_round_trips_exactly() {
        let mut c = command();
        c.xy_table = [0.1 + 0.2, -1.0 / 3.0];
        let back: Command = decode(&encode(&c)).expect("valid");
        assert_eq!(back, c);
    }

    #[test]
    fn garbage_wrong_schema_and_nan_are_told_apart() {
        let r = decode::<Command>(b"\xff\x00{{").unwrap_err();
        assert_eq!(r.reason, RejectReason::Malformed);
        let r = decode::<Command>(br#"{"hello": 1}"#).unwrap_err();
        assert_eq!(r.reason, RejectReason::WrongSchema);
        // JSON has no NaN literal: a NaN written by a sloppy encoder is malformed JSON.
        let mut v = serde_json::to_value(command()).unwrap();
        v["xy_table"] = serde_json::json!([1e300, 0.0]);
        let r = decode::<Command>(v.to_string().as_bytes()).unwrap_err();
        assert_eq!(r.reason, RejectReason::OutOfRange);
        let text = serde_json::to_string(&command()).unwrap().replace("\"gyro_rate\":0.0", "\"gyro_rate\":NaN");
        assert_eq!(decode::<Command>(text.as_bytes()).unwrap_err().reason, RejectReason::Malformed);
        let mut v = serde_json::to_value(command()).unwrap();
        v["extra"] = serde_json::json!(1);
        assert_eq!(decode::<Command>(v.to_string().as_bytes()).unwrap_err().reason, RejectReason::WrongSchema);
        let mut v = serde_json::to_value(command()).unwrap();
        v["schema_version"] = serde_json::json!(99);
        assert_eq!(decode::<Command>(v.to_string().as_bytes()).unwrap_err().reason, RejectReason::WrongVersion);
        let big = vec![b' '; MAX_PAYLOAD_BYTES + 1];
        assert_eq!(decode::<Command>(&big).unwrap_err().reason, RejectReason::TooLarge);
    }

    #[test]
    fn a_repeated_key_is_malformed_not_last_wins() {
        // Two `controller_id` keys: serde_json alone would keep the second one.
        let text = serde_json::to_string(&command()).unwrap().replacen(
            "\"controller_id\":\"test\"",
            "\"controller_id\":\"test\",\"controller_id\":\"impostor\"",
            1,
        );
        assert!(text.contains("impostor"), "{text}");
        let r = decode::<Command>(text.as_bytes()).unwrap_err();
        assert_eq!(r.reason, RejectReason::Malformed, "{r}");
        assert!(r.detail.contains("duplicate key `controller_id`"), "{r}");
        // Also inside a nested object.
        let text = br#"{"request":"pause","request":"stop"}"#;
        assert_eq!(decode::<ControlRequest>(text).unwrap_err().reason, RejectReason::Malformed);
    }

    /// The values of a JSON object's text as an array, in the text's order (serde_json's `Map` sorts keys).
    fn fields_in_order(object: &str) -> serde_json::Value {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Vec<serde_json::Value>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((_, v)) = m.next_entry::<String, serde_json::Value>()? {
                    out.push(v);
                }
                Ok(out)
            }
        }
        use serde::Deserializer as _;
        serde_json::Value::Array(serde_json::Deserializer::from_str(object).deserialize_map(V).unwrap())
    }

    #[test]
    fn a_json_array_is_refused_where_an_object_is_expected() {
        // serde's derive reads a struct from an array of its fields in order: the whole message as an array …
        let as_array = fields_in_order(&serde_json::to_string(&command()).unwrap()).to_string();
        let back: Command = serde_json::from_str(&as_array).expect("serde alone reads the array by position");
        assert_eq!(back, command());
        let r = decode::<Command>(as_array.as_bytes()).unwrap_err();
        assert_eq!(r.reason, RejectReason::WrongSchema, "{r}");
        assert!(r.detail.contains("expected a JSON object, found an array"), "{r}");
        for t in ["[]", "1", "\"x\"", "null"] {
            assert_eq!(decode::<Command>(t.as_bytes()).unwrap_err().reason, RejectReason::WrongSchema, "{t}");
        }
        // … and a nested struct (the plant state's `blade_root`) given as an array.
        let s = PlantState { schema_version: SCHEMA_VERSION, ..Default::default() };
        let mut v = serde_json::to_value(&s).unwrap();
        assert!(decode::<PlantState>(v.to_string().as_bytes()).is_ok(), "the valid state decodes");
        v["blade_root"] = fields_in_order(&serde_json::to_string(&s.blade_root).unwrap());
        let r = decode::<PlantState>(v.to_string().as_bytes()).unwrap_err();
        assert_eq!(r.reason, RejectReason::WrongSchema, "{r}");
        assert!(r.detail.contains("`blade_root` is a JSON array"), "{r}");
    }

    #[test]
    fn the_fast_path_accepts_and_refuses_exactly_what_the_strict_path_does() {
        let mut c = command();
        c.xy_table = [0.1 + 0.2, -1.0 / 3.0];
        let canonical = String::from_utf8(encode(&c)).unwrap();
        let state =
            String::from_utf8(encode(&PlantState { schema_version: SCHEMA_VERSION, ..Default::default() })).unwrap();
        let payloads = [
            canonical.clone(),
            canonical.replace(',', ", "),
            canonical.replacen('{', "{\"seq\":7,", 1),
            canonical.replacen('{', "{\"extra\":1,", 1),
            canonical.replace(&format!("\"schema_version\":{SCHEMA_VERSION}"), "\"schema_version\":99"),
            canonical.replace("0.30000000000000004", "NaN"),
            canonical.replace("0.30000000000000004", "1e400"),
            fields_in_order(&canonical).to_string(),
            "[]".into(),
            "{".into(),
        ];
        for p in &payloads {
            let fast = decode::<Command>(p.as_bytes());
            let strict = decode_strict::<Command>(p.as_bytes());
            assert_eq!(fast.as_ref().ok(), strict.as_ref().ok(), "{p}");
            assert_eq!(fast.err().map(|r| r.reason), strict.err().map(|r| r.reason), "{p}");
        }
        for p in [state.clone(), state.replacen('{', "{\"step\":3,", 1)] {
            let fast = decode::<PlantState>(p.as_bytes());
            let strict = decode_strict::<PlantState>(p.as_bytes());
            assert_eq!(fast.as_ref().ok(), strict.as_ref().ok(), "{p}");
            assert_eq!(fast.err().map(|r| r.reason), strict.err().map(|r| r.reason), "{p}");
        }
    }

    #[test]
    fn control_requests_are_tagged() {
        let r: ControlRequest = decode(br#"{"request":"pause"}"#).unwrap();
        assert_eq!(r, ControlRequest::Pause);
        assert!(decode::<ControlRequest>(br#"{"request":"explode"}"#).is_err());
        // An extra field next to a valid verb is the wrong schema, not that verb.
        let r = decode::<ControlRequest>(br#"{"request":"stop","now":true}"#).unwrap_err();
        assert_eq!(r.reason, RejectReason::WrongSchema);
        for verb in ["start", "pause", "resume", "stop", "reset", "get_scenario", "get_status"] {
            let text = format!("{{\"request\":\"{verb}\"}}");
            let r: ControlRequest = decode(text.as_bytes()).expect(verb);
            assert_eq!(String::from_utf8(encode(&r)).unwrap(), text);
        }
    }
}
