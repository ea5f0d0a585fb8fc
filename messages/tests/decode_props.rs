//! Property-based harness for the decoders of every topic payload (issue 7, "input fuzzing").
//!
//! Every node decodes its input through [`hmc_messages::decode`]; these properties drive it with
//! generated input for every payload type and check that it
//! - never panics, whatever the bytes (random bytes, truncated and bit-flipped valid messages);
//! - accepts a valid message and returns it unchanged (JSON round trip, floats included);
//! - rejects with the right reason tag: a missing required field, an extra field or a mistyped value at any
//!   depth → `wrong_schema`; another `schema_version` → `wrong_version`; a number beyond its plausibility
//!   bound → `out_of_range`; NaN/±inf → `non_finite` (from the validator — JSON itself cannot carry them,
//!   see `a_nan_literal_is_malformed_json`); more than `MAX_PAYLOAD_BYTES` → `too_large`;
//! - never hands out a message with a non-finite number.
//!
//! Which fields are required is read from the JSON Schema generated from the same types (the one exported
//! to `docs/schemas/`), so this also checks that the published schema and the decoder agree.
//!
//! Run: `cargo test --release --workspace --test decode_props` (256 cases per property, ~seconds).

use hmc_messages::{
    decode, encode, schemas, Clock, Command, ControlReply, ControlRequest, Heartbeat, HubWind, NodeStatus, PlantState,
    RejectReason, Rejection, Status, Validate, VaneLoads, WindLoads, MAX_PAYLOAD_BYTES, SCHEMA_VERSION,
};
use proptest::prelude::*;
use schemars::schema::{RootSchema, Schema, SchemaObject, SingleOrVec};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;

// ------------------------------------------------------------------------------------------------
// Valid base messages and JSON helpers
// ------------------------------------------------------------------------------------------------

/// A valid message of every type with every field present, so that every key of the schema appears in its
/// JSON (optional fields are filled where the default would leave them `null`).
trait Base: Serialize + DeserializeOwned + Validate + PartialEq + std::fmt::Debug + Sized {
    /// Schema name in [`hmc_messages::schemas`].
    const SCHEMA: &'static str;
    fn base() -> Self;
}

impl Base for PlantState {
    const SCHEMA: &'static str = "PlantState";
    fn base() -> Self {
        let mut s = PlantState { schema_version: SCHEMA_VERSION, configuration: "hmc".into(), ..Default::default() };
        s.bodies.blade.quaternion = [1.0, 0.0, 0.0, 0.0];
        s.blade_root.target = [41.87, -28.62, 150.0];
        s
    }
}
impl Base for WindLoads {
    const SCHEMA: &'static str = "WindLoads";
    fn base() -> Self {
        WindLoads {
            schema_version: SCHEMA_VERSION,
            force: [1.2e4, 0.0, -3.0e2],
            vanes: Some(VaneLoads { force: [1.0, 2.0, 3.0], moment: [4.0, 5.0, 6.0] }),
            hub_wind: [15.0, 0.0, 0.0],
            ..Default::default()
        }
    }
}
impl Base for HubWind {
    const SCHEMA: &'static str = "HubWind";
    fn base() -> Self {
        HubWind { schema_version: SCHEMA_VERSION, velocity: [15.0, 0.0, 0.0], speed: 15.0, ..Default::default() }
    }
}
impl Base for Command {
    const SCHEMA: &'static str = "Command";
    fn base() -> Self {
        Command { schema_version: SCHEMA_VERSION, controller_id: "hmc-pid".into(), ..Default::default() }
    }
}
impl Base for Status {
    const SCHEMA: &'static str = "Status";
    fn base() -> Self {
        Status {
            schema_version: SCHEMA_VERSION,
            run_id: "r".into(),
            nodes_alive: vec!["wind-node".into()],
            inputs: vec![hmc_messages::InputCounters { topic: "wind/loads".into(), ..Default::default() }],
            error: Some("none".into()),
            ..Default::default()
        }
    }
}
impl Base for Clock {
    const SCHEMA: &'static str = "Clock";
    fn base() -> Self {
        Clock { schema_version: SCHEMA_VERSION, ..Default::default() }
    }
}
impl Base for Heartbeat {
    const SCHEMA: &'static str = "Heartbeat";
    fn base() -> Self {
        Heartbeat { schema_version: SCHEMA_VERSION, node: "wind-node".into(), ..Default::default() }
    }
}
impl Base for NodeStatus {
    const SCHEMA: &'static str = "NodeStatus";
    fn base() -> Self {
        let mut published = std::collections::BTreeMap::new();
        published.insert("wind/loads".to_string(), 3);
        NodeStatus {
            schema_version: SCHEMA_VERSION,
            node: "wind-node".into(),
            published,
            state: "running".into(),
            error: Some("e".into()),
            ..Default::default()
        }
    }
}
impl Base for ControlReply {
    const SCHEMA: &'static str = "ControlReply";
    fn base() -> Self {
        ControlReply {
            schema_version: SCHEMA_VERSION,
            ok: true,
            message: "ok".into(),
            status: Some(Status::base()),
            scenario: Some(serde_json::json!({"run": {"duration": 10.0}})),
        }
    }
}

fn value_of<T: Serialize>(m: &T) -> Value {
    serde_json::to_value(m).expect("payload types serialise")
}

/// Paths (object keys / array indices) to every node of a JSON value, the root excluded.
#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn all_paths(v: &Value) -> Vec<Vec<Seg>> {
    fn walk(v: &Value, here: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
        match v {
            Value::Object(m) => {
                for (k, c) in m {
                    here.push(Seg::Key(k.clone()));
                    out.push(here.clone());
                    walk(c, here, out);
                    here.pop();
                }
            }
            Value::Array(a) => {
                for (i, c) in a.iter().enumerate() {
                    here.push(Seg::Index(i));
                    out.push(here.clone());
                    walk(c, here, out);
                    here.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, &mut Vec::new(), &mut out);
    out
}

fn get_mut<'a>(v: &'a mut Value, path: &[Seg]) -> &'a mut Value {
    path.iter().fold(v, |v, s| match s {
        Seg::Key(k) => &mut v[k.as_str()],
        Seg::Index(i) => &mut v[*i],
    })
}

fn get<'a>(v: &'a Value, path: &[Seg]) -> &'a Value {
    path.iter().fold(v, |v, s| match s {
        Seg::Key(k) => &v[k.as_str()],
        Seg::Index(i) => &v[*i],
    })
}

fn bytes(v: &Value) -> Vec<u8> {
    serde_json::to_vec(v).expect("JSON value serialises")
}

fn reason<T: Base>(b: &[u8]) -> Option<RejectReason> {
    decode::<T>(b).err().map(|r: Rejection| r.reason)
}

// ------------------------------------------------------------------------------------------------
// Schema lookup: is a field required, following $ref/allOf/anyOf of the schemars output
// ------------------------------------------------------------------------------------------------

fn root_schema(name: &str) -> RootSchema {
    schemas().into_iter().find(|(n, _)| *n == name).map(|(_, s)| s).expect("schema of every payload type")
}

/// Follow references and single-subschema wrappers to the object/array schema describing a value.
/// `Option<T>` is `anyOf [T, null]`: take the non-null branch.
fn resolve<'a>(root: &'a RootSchema, s: &'a SchemaObject) -> &'a SchemaObject {
    if let Some(r) = &s.reference {
        let name = r.trim_start_matches("#/definitions/");
        if let Some(Schema::Object(o)) = root.definitions.get(name) {
            return resolve(root, o);
        }
    }
    if let Some(sub) = &s.subschemas {
        for list in [&sub.all_of, &sub.any_of, &sub.one_of].into_iter().flatten() {
            for branch in list {
                if let Schema::Object(o) = branch {
                    let is_null = matches!(&o.instance_type, Some(SingleOrVec::Single(t)) if **t == schemars::schema::InstanceType::Null);
                    if !is_null {
                        return resolve(root, o);
                    }
                }
            }
        }
    }
    s
}

/// The (resolved) schema of the value at `path`, if the schema describes it.
fn schema_at<'a>(root: &'a RootSchema, path: &[Seg]) -> Option<&'a SchemaObject> {
    let mut s = resolve(root, &root.schema);
    for seg in path {
        let next = match seg {
            Seg::Key(k) => s.object.as_ref().and_then(|o| o.properties.get(k).or(o.additional_properties.as_deref())),
            Seg::Index(idx) => s.array.as_ref().and_then(|a| match &a.items {
                Some(SingleOrVec::Single(b)) => Some(b.as_ref()),
                Some(SingleOrVec::Vec(v)) => v.get(*idx),
                None => None,
            }),
        };
        match next {
            Some(Schema::Object(o)) => s = resolve(root, o),
            _ => return None,
        }
    }
    Some(s)
}

/// Is the last key of `path` a required property of its parent struct (per the generated schema)?
fn is_required(root: &RootSchema, path: &[Seg]) -> bool {
    match (path.last(), schema_at(root, &path[..path.len().saturating_sub(1)])) {
        (Some(Seg::Key(k)), Some(parent)) => parent.object.as_ref().is_some_and(|o| o.required.contains(k)),
        _ => false,
    }
}

/// Does `path` point at a struct (an object schema with fixed properties, no free-form keys)? Maps such
/// as `NodeStatus.published` are not: their keys are data.
fn is_struct(root: &RootSchema, path: &[Seg]) -> bool {
    schema_at(root, path).and_then(|s| s.object.as_ref()).is_some_and(|o| {
        !o.properties.is_empty() && !matches!(o.additional_properties.as_deref(), Some(Schema::Object(_)))
    })
}

/// Does the schema at `path` accept any JSON value (a `serde_json::Value` field such as
/// `ControlReply.scenario`)? No value there can be "mistyped".
fn accepts_anything(root: &RootSchema, path: &[Seg]) -> bool {
    fn any(s: &SchemaObject) -> bool {
        s.instance_type.is_none()
            && s.reference.is_none()
            && s.subschemas.is_none()
            && s.object.is_none()
            && s.array.is_none()
            && s.enum_values.is_none()
            && s.const_value.is_none()
    }
    // Walk with the raw (unresolved) schemas too: `Option<Value>` resolves to its non-null branch.
    match schema_at(root, path) {
        Some(s) => any(s),
        None => true,
    }
}

/// Key paths whose parent is a struct.
fn struct_key_paths(root: &RootSchema, v: &Value) -> Vec<Vec<Seg>> {
    all_paths(v)
        .into_iter()
        .filter(|p| matches!(p.last(), Some(Seg::Key(_))))
        .filter(|p| is_struct(root, &p[..p.len() - 1]))
        .collect()
}

// ------------------------------------------------------------------------------------------------
// Generic properties, instantiated for every payload type
// ------------------------------------------------------------------------------------------------

/// A value of a different JSON type than `v` (so it can never deserialise in `v`'s place).
fn mistyped(v: &Value, pick: u8) -> Value {
    match v {
        Value::Number(_) => {
            [Value::String("7".into()), Value::Bool(true), Value::Array(vec![]), Value::Null][pick as usize % 4].clone()
        }
        Value::String(_) => {
            [serde_json::json!(1), Value::Bool(false), serde_json::json!({})][pick as usize % 3].clone()
        }
        Value::Bool(_) => [serde_json::json!(0), Value::String("true".into())][pick as usize % 2].clone(),
        Value::Array(_) => [Value::String("[]".into()), serde_json::json!(3.5)][pick as usize % 2].clone(),
        Value::Object(_) => [Value::String("{}".into()), serde_json::json!([1, 2])][pick as usize % 2].clone(),
        Value::Null => [serde_json::json!(12), serde_json::json!([true])][pick as usize % 2].clone(),
    }
}

fn check_accepted_is_sane<T: Base>(b: &[u8]) -> Result<(), TestCaseError> {
    if let Ok(m) = decode::<T>(b) {
        // Whatever got through is valid and survives a second trip unchanged.
        prop_assert!(m.check().is_ok());
        prop_assert_eq!(m.schema_version(), SCHEMA_VERSION);
        let again: T = decode(&encode(&m)).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(again, m);
    }
    Ok(())
}

fn random_bytes_never_panic<T: Base>(b: &[u8]) -> Result<(), TestCaseError> {
    let r = decode::<T>(b);
    // Random bytes are essentially never a valid message; either way nothing panicked.
    if let Err(e) = &r {
        prop_assert!(!e.detail.is_empty() || e.reason == RejectReason::WrongVersion);
    }
    check_accepted_is_sane::<T>(b)
}

fn mutated_bytes_never_panic<T: Base>(cut: usize, flips: &[(usize, u8)]) -> Result<(), TestCaseError> {
    let mut b = encode(&T::base());
    for (at, x) in flips {
        let i = at % b.len();
        b[i] ^= x | 1;
    }
    b.truncate(cut % (b.len() + 1));
    check_accepted_is_sane::<T>(&b)
}

fn removed_field<T: Base>(pick: usize) -> Result<(), TestCaseError> {
    let root = root_schema(T::SCHEMA);
    let v = value_of(&T::base());
    let paths = struct_key_paths(&root, &v);
    let path = &paths[pick % paths.len()];
    let mut m = v.clone();
    let (Seg::Key(k), parent) = (path.last().cloned().expect("non-empty"), &path[..path.len() - 1]) else {
        unreachable!("key paths end in a key")
    };
    get_mut(&mut m, parent).as_object_mut().expect("parent is an object").remove(&k);
    let r = reason::<T>(&bytes(&m));
    if is_required(&root, path) {
        prop_assert_eq!(r, Some(RejectReason::WrongSchema), "missing required {:?} must be wrong_schema", path);
    } else {
        // Optional fields (Option<_>, #[serde(default)]) may be absent: the message is still valid.
        prop_assert_eq!(r, None, "optional {:?} absent must be accepted", path);
    }
    Ok(())
}

fn extra_field<T: Base>(pick: usize, name: &str, extra: &Value) -> Result<(), TestCaseError> {
    let root = root_schema(T::SCHEMA);
    let v = value_of(&T::base());
    // Objects that are structs: the root and every struct-valued node.
    let mut parents: Vec<Vec<Seg>> = vec![vec![]];
    parents.extend(all_paths(&v).into_iter().filter(|p| get(&v, p).is_object() && is_struct(&root, p)));
    let parent = &parents[pick % parents.len()];
    let mut m = v.clone();
    let obj = get_mut(&mut m, parent).as_object_mut().expect("struct is an object");
    let key = format!("x_{name}");
    prop_assume!(!obj.contains_key(&key));
    obj.insert(key, extra.clone());
    prop_assert_eq!(reason::<T>(&bytes(&m)), Some(RejectReason::WrongSchema), "extra field under {:?}", parent);
    Ok(())
}

fn mistyped_value<T: Base>(pick: usize, kind: u8) -> Result<(), TestCaseError> {
    let root = root_schema(T::SCHEMA);
    let v = value_of(&T::base());
    let paths: Vec<_> = all_paths(&v).into_iter().filter(|p| !accepts_anything(&root, p)).collect();
    let path = &paths[pick % paths.len()];
    let mut m = v.clone();
    let target = get_mut(&mut m, path);
    let replacement = mistyped(target, kind);
    // `null` in place of an optional field is the absent value, which is valid; skip that case.
    let optional = matches!(path.last(), Some(Seg::Key(_))) && !is_required(&root, path);
    prop_assume!(!(optional && replacement.is_null()));
    *target = replacement;
    prop_assert_eq!(reason::<T>(&bytes(&m)), Some(RejectReason::WrongSchema), "mistyped {:?}", path);
    Ok(())
}

fn wrong_version<T: Base>(version: u32) -> Result<(), TestCaseError> {
    prop_assume!(version != SCHEMA_VERSION);
    let mut v = value_of(&T::base());
    v["schema_version"] = serde_json::json!(version);
    prop_assert_eq!(reason::<T>(&bytes(&v)), Some(RejectReason::WrongVersion));
    Ok(())
}

fn round_trip<T: Base>(m: &T) -> Result<(), TestCaseError> {
    let back: T = decode(&encode(m)).map_err(|e| TestCaseError::fail(format!("valid message rejected: {e}")))?;
    prop_assert_eq!(&back, m);
    Ok(())
}

/// Numeric leaves of a message's JSON but the `schema_version`s (the only u32; floats print as `0.0`, counts as integers).
fn numeric_paths(v: &Value) -> Vec<Vec<Seg>> {
    all_paths(v)
        .into_iter()
        .filter(|p| get(v, p).is_number() && p.last() != Some(&Seg::Key("schema_version".into())))
        .collect()
}

macro_rules! generic_properties {
    ($($m:ident: $t:ty),* $(,)?) => {$(
        mod $m {
            use super::*;
            proptest! {
                #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

                #[test]
                fn random_bytes_are_rejected_without_panic(b in proptest::collection::vec(any::<u8>(), 0..2048)) {
                    random_bytes_never_panic::<$t>(&b)?;
                }

                #[test]
                fn random_json_text_is_rejected_without_panic(s in "[\\[\\]{}\":,0-9a-z_ .eE+-]{0,400}") {
                    random_bytes_never_panic::<$t>(s.as_bytes())?;
                }

                #[test]
                fn truncated_and_flipped_messages_never_panic(
                    cut in any::<usize>(),
                    flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..4),
                ) {
                    mutated_bytes_never_panic::<$t>(cut, &flips)?;
                }

                #[test]
                fn a_missing_required_field_is_wrong_schema(pick in any::<usize>()) {
                    removed_field::<$t>(pick)?;
                }

                #[test]
                fn an_extra_field_at_any_depth_is_wrong_schema(
                    pick in any::<usize>(),
                    name in "[a-z_]{1,12}",
                    extra in prop_oneof![Just(serde_json::json!(1)), Just(serde_json::json!("s")), Just(Value::Null), Just(serde_json::json!({"a": [1]}))],
                ) {
                    extra_field::<$t>(pick, &name, &extra)?;
                }

                #[test]
                fn a_mistyped_value_at_any_depth_is_wrong_schema(pick in any::<usize>(), kind in any::<u8>()) {
                    mistyped_value::<$t>(pick, kind)?;
                }

                #[test]
                fn another_schema_version_is_wrong_version(version in any::<u32>()) {
                    wrong_version::<$t>(version)?;
                }

                #[test]
                fn any_in_range_number_in_a_numeric_field_round_trips(
                    pick in any::<usize>(),
                    // Inside every plausibility bound (the tightest, ±100 for command references).
                    x in -99.0f64..99.0,
                    n in any::<u64>(),
                ) {
                    let mut v = value_of(&<$t as Base>::base());
                    let leaves = numeric_paths(&v);
                    let path = &leaves[pick % leaves.len()];
                    let is_float = get(&v, path).is_f64();
                    *get_mut(&mut v, path) = if is_float { serde_json::json!(x) } else { serde_json::json!(n) };
                    let m: $t = serde_json::from_value(v).map_err(|e| TestCaseError::fail(e.to_string()))?;
                    round_trip(&m)?;
                }

                #[test]
                fn oversized_payloads_are_too_large(extra in 1usize..4096, fill in any::<u8>()) {
                    let b = vec![fill; MAX_PAYLOAD_BYTES + extra];
                    prop_assert_eq!(reason::<$t>(&b), Some(RejectReason::TooLarge));
                }
            }

            #[test]
            fn the_base_message_is_valid() {
                let m = <$t as Base>::base();
                assert_eq!(decode::<$t>(&encode(&m)).expect("base message is valid"), m);
                // The generators above have something to work on.
                let v = value_of(&m);
                let root = root_schema(<$t as Base>::SCHEMA);
                assert!(!struct_key_paths(&root, &v).is_empty());
                // Every node of the message is described by the schema (so no path is skipped silently),
                // except inside a free-form JSON value (ControlReply.scenario).
                for p in all_paths(&v) {
                    let free = (1..p.len()).any(|i| accepts_anything(&root, &p[..i]));
                    assert!(free || schema_at(&root, &p).is_some(), "no schema for {p:?}");
                }
            }
        }
    )*};
}

generic_properties!(
    plant_state: PlantState,
    wind_loads: WindLoads,
    hub_wind: HubWind,
    command: Command,
    status: Status,
    clock: Clock,
    heartbeat: Heartbeat,
    node_status: NodeStatus,
    control_reply: ControlReply,
);

// ------------------------------------------------------------------------------------------------
// Physical plausibility and non-finite values (the validators)
// ------------------------------------------------------------------------------------------------

/// The plausibility bounds of the decoders (`hmc_messages::bounds`).
use hmc_messages::bounds;

/// The command fields, in a fixed order, for picking one.
fn command_field(c: &mut Command, i: usize) -> (&'static str, &mut f64, f64) {
    use bounds as b;
    match i % 6 {
        0 => ("xy_table", &mut c.xy_table[0], b::MAX_STROKE_REF),
        1 => ("xy_table", &mut c.xy_table[1], b::MAX_STROKE_REF),
        2 => ("gyro_rate", &mut c.gyro_rate, b::MAX_RATE_REF),
        3 => ("cog_shift", &mut c.cog_shift, b::MAX_STROKE_REF),
        4 => ("power_swivel_rate", &mut c.power_swivel_rate, b::MAX_RATE_REF),
        _ => ("wind_vane_angle", &mut c.wind_vane_angle, b::MAX_ANGLE_REF),
    }
}

fn wind_field(w: &mut WindLoads, i: usize) -> (&'static str, &mut f64, f64) {
    use bounds as b;
    match i % 15 {
        0..=2 => ("vanes.force", &mut w.vanes.get_or_insert_with(VaneLoads::default).force[i % 3], b::MAX_FORCE),
        3..=5 => ("vanes.moment", &mut w.vanes.get_or_insert_with(VaneLoads::default).moment[i % 3], b::MAX_MOMENT),
        6..=8 => ("force", &mut w.force[i % 3], b::MAX_FORCE),
        9..=11 => ("moment", &mut w.moment[i % 3], b::MAX_MOMENT),
        _ => ("hub_wind", &mut w.hub_wind[i % 3], b::MAX_WIND),
    }
}

fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn commands_within_the_bounds_are_accepted_beyond_them_out_of_range(
        i in 0usize..6, frac in 0.0f64..1.0, over in 1.000001f64..1e6, neg in any::<bool>(),
    ) {
        let sign = if neg { -1.0 } else { 1.0 };
        let mut c = Command::base();
        let (_, f, bound) = command_field(&mut c, i);
        *f = sign * frac * bound;
        round_trip(&c)?;
        let (name, f, bound) = command_field(&mut c, i);
        *f = sign * bound * over;
        let r = decode::<Command>(&encode(&c)).expect_err("beyond the bound");
        prop_assert_eq!(r.reason, RejectReason::OutOfRange);
        prop_assert!(r.detail.contains(name), "{} names the field {}", r.detail, name);
    }

    #[test]
    fn wind_loads_within_the_bounds_are_accepted_beyond_them_out_of_range(
        i in 0usize..15, frac in 0.0f64..1.0, over in 1.000001f64..1e6, neg in any::<bool>(),
    ) {
        let sign = if neg { -1.0 } else { 1.0 };
        let mut w = WindLoads::base();
        let (_, f, bound) = wind_field(&mut w, i);
        *f = sign * frac * bound;
        round_trip(&w)?;
        let (name, f, bound) = wind_field(&mut w, i);
        *f = sign * bound * over;
        let r = decode::<WindLoads>(&encode(&w)).expect_err("beyond the bound");
        prop_assert_eq!(r.reason, RejectReason::OutOfRange);
        prop_assert!(r.detail.contains(name), "{} names the field {}", r.detail, name);
    }

    #[test]
    fn a_non_finite_command_value_is_non_finite(i in 0usize..6, x in non_finite()) {
        let mut c = Command::base();
        let (name, f, _) = command_field(&mut c, i);
        *f = x;
        let r = c.check().expect_err("non-finite");
        prop_assert_eq!(r.reason, RejectReason::NonFinite);
        prop_assert!(r.detail.contains(name));
    }

    #[test]
    fn a_non_finite_wind_load_is_non_finite(i in 0usize..15, x in non_finite()) {
        let mut w = WindLoads::base();
        let (name, f, _) = wind_field(&mut w, i);
        *f = x;
        let r = w.check().expect_err("non-finite");
        prop_assert_eq!(r.reason, RejectReason::NonFinite);
        prop_assert!(r.detail.contains(name));
    }

    #[test]
    fn a_non_finite_plant_state_value_is_non_finite(body in 0usize..5, vec in 0usize..5, comp in 0usize..3, x in non_finite()) {
        let mut s = PlantState::base();
        let b = &mut s.bodies;
        let body_state = [&mut b.crane_tip, &mut b.lower_block, &mut b.blade, &mut b.xy_counterweight, &mut b.cog_counterweight]
            .into_iter()
            .nth(body)
            .expect("five bodies");
        match vec {
            0 => body_state.position[comp] = x,
            1 => body_state.euler[comp] = x,
            2 => body_state.quaternion[comp] = x,
            3 => body_state.velocity[comp] = x,
            _ => body_state.angular_velocity[comp] = x,
        }
        let r = s.check().expect_err("non-finite");
        prop_assert_eq!(r.reason, RejectReason::NonFinite);
        prop_assert!(r.detail.starts_with("bodies."), "{}", r.detail);
    }

    #[test]
    fn a_json_number_too_large_for_f64_is_rejected(i in 0usize..6, exp in 309u32..2000) {
        // 1e309 overflows f64: serde_json refuses it rather than producing inf.
        let mut c = Command::base();
        let (_, f, _) = command_field(&mut c, i);
        *f = 12345.678;
        let text = String::from_utf8(encode(&c)).expect("utf-8").replace("12345.678", &format!("1e{exp}"));
        let r = decode::<Command>(text.as_bytes()).expect_err("overflow");
        prop_assert_eq!(r.reason, RejectReason::Malformed);
    }

    #[test]
    fn unknown_control_requests_are_rejected(name in "[a-z_]{1,16}") {
        let known = ["start", "pause", "resume", "stop", "reset", "get_scenario", "get_status"];
        let text = format!(r#"{{"request":"{name}"}}"#);
        let r = decode::<ControlRequest>(text.as_bytes());
        prop_assert_eq!(r.is_ok(), known.contains(&name.as_str()));
    }

    #[test]
    fn negative_step_and_seq_are_wrong_schema(neg in i64::MIN..0, seq in any::<bool>()) {
        let mut v = value_of(&Command::base());
        v[if seq { "seq" } else { "step" }] = serde_json::json!(neg);
        prop_assert_eq!(reason::<Command>(&bytes(&v)), Some(RejectReason::WrongSchema));
    }
}

#[test]
fn a_nan_literal_is_malformed_json() {
    let text = String::from_utf8(encode(&Command::base())).expect("utf-8");
    for lit in ["NaN", "Infinity", "-Infinity", "inf"] {
        let t = text.replace("\"gyro_rate\":0.0", &format!("\"gyro_rate\":{lit}"));
        assert_ne!(t, text, "the replacement applied");
        assert_eq!(reason::<Command>(t.as_bytes()), Some(RejectReason::Malformed), "{lit}");
    }
}

#[test]
fn a_ten_megabyte_payload_is_rejected_before_parsing() {
    // The issue's "10 MB payload": a valid-looking JSON array of 10 MB.
    let mut b = Vec::with_capacity(10 << 20);
    b.push(b'[');
    while b.len() < (10 << 20) {
        b.extend_from_slice(b"1.0,");
    }
    b.extend_from_slice(b"1.0]");
    assert_eq!(reason::<PlantState>(&b), Some(RejectReason::TooLarge));
    assert_eq!(reason::<Command>(&b), Some(RejectReason::TooLarge));
    assert_eq!(reason::<WindLoads>(&b), Some(RejectReason::TooLarge));
}

#[test]
fn deeply_nested_json_is_rejected_without_stack_overflow() {
    // serde_json limits recursion to 128 levels: a 100 KB bracket bomb is malformed, not a crash.
    let b = vec![b'['; 100_000];
    assert_eq!(reason::<PlantState>(&b), Some(RejectReason::Malformed));
    let mut nested = String::new();
    for _ in 0..10_000 {
        nested.push_str("{\"a\":");
    }
    assert_eq!(reason::<Command>(nested.as_bytes()), Some(RejectReason::Malformed));
}

// ------------------------------------------------------------------------------------------------
// The published schemas (docs/schemas/) are the generated ones
// ------------------------------------------------------------------------------------------------

#[test]
fn the_published_schemas_are_the_generated_ones() {
    // docs/schemas/*.json is what `hmc schemas` writes from these types; a type whose doc comment or field
    // changed without the files being rewritten leaves a client reading a stale contract (it happened once:
    // session 16 found them a session behind). Descriptions read plainly: no rustdoc escapes or link brackets.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/schemas");
    for (name, schema) in schemas() {
        let path = dir.join(format!("{name}.json"));
        let published = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let generated = serde_json::to_string_pretty(&schema).unwrap() + "\n";
        assert!(published == generated, "{} is stale: run `cargo run --release -- schemas`", path.display());
        assert!(!generated.contains("\\\\[") && !generated.contains("[`"), "{name}: rustdoc markup in a description");
    }
}
