//! A JSON-Schema check of the scene messages against the vendored Foxglove schemas, for tests only
//! (included with `#[path]` by the live bridge's unit and integration tests and the launcher's live-view
//! test).

#![allow(dead_code)]

use hmc_messages::foxglove::foxglove_schema_json;
use serde_json::Value;

/// Check `value` against a JSON Schema that uses only the keywords of the Foxglove schemas: `type`
/// (object, array, string, number, integer, boolean), `properties`, `required`, `items`, `minimum`,
/// `maximum`, `oneOf`, `const` (annotations such as `title`, `description`, `contentEncoding` are ignored).
/// Any other keyword is an error, so a schema this cannot fully check is never silently accepted.
/// Returns the first violation with its JSON path.
pub fn validate_json_schema(schema: &Value, value: &Value) -> Result<(), String> {
    check(schema, value, "$")
}

fn check(schema: &Value, v: &Value, path: &str) -> Result<(), String> {
    let Some(s) = schema.as_object() else { return Err(format!("{path}: schema is not an object")) };
    for k in s.keys() {
        if !matches!(
            k.as_str(),
            "type"
                | "properties"
                | "required"
                | "items"
                | "minimum"
                | "maximum"
                | "oneOf"
                | "const"
                | "title"
                | "description"
                | "$comment"
                | "$schema"
                | "contentEncoding"
        ) {
            return Err(format!("{path}: schema keyword `{k}` is not supported by this validator"));
        }
    }
    if let Some(t) = s.get("type").and_then(Value::as_str) {
        let ok = match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "boolean" => v.is_boolean(),
            "number" => v.is_number(),
            "integer" => v.is_i64() || v.is_u64() || v.as_f64().is_some_and(|f| f.fract() == 0.0),
            other => return Err(format!("{path}: unsupported type `{other}`")),
        };
        if !ok {
            return Err(format!("{path}: expected {t}, got {v}"));
        }
    }
    if let Some(c) = s.get("const") {
        let eq = match (c.as_f64(), v.as_f64()) {
            (Some(a), Some(b)) => a == b,
            _ => c == v,
        };
        if !eq {
            return Err(format!("{path}: expected constant {c}, got {v}"));
        }
    }
    if let (Some(n), Some(x)) = (v.as_f64(), s.get("minimum").and_then(Value::as_f64)) {
        if n < x {
            return Err(format!("{path}: {n} is below the minimum {x}"));
        }
    }
    if let (Some(n), Some(x)) = (v.as_f64(), s.get("maximum").and_then(Value::as_f64)) {
        if n > x {
            return Err(format!("{path}: {n} is above the maximum {x}"));
        }
    }
    if let Some(alts) = s.get("oneOf").and_then(Value::as_array) {
        let n = alts.iter().filter(|a| check(a, v, path).is_ok()).count();
        if n != 1 {
            return Err(format!("{path}: {v} matches {n} of the oneOf alternatives (must be exactly 1)"));
        }
    }
    if let Some(obj) = v.as_object() {
        if let Some(req) = s.get("required").and_then(Value::as_array) {
            for r in req.iter().filter_map(Value::as_str) {
                if !obj.contains_key(r) {
                    return Err(format!("{path}: missing required field `{r}`"));
                }
            }
        }
        if let Some(props) = s.get("properties").and_then(Value::as_object) {
            for (k, sub) in props {
                if let Some(x) = obj.get(k) {
                    check(sub, x, &format!("{path}.{k}"))?;
                }
            }
        }
    }
    if let (Some(arr), Some(items)) = (v.as_array(), s.get("items")) {
        for (i, x) in arr.iter().enumerate() {
            check(items, x, &format!("{path}[{i}]"))?;
        }
    }
    Ok(())
}

/// Validate a message of Foxglove schema `schema_name` against the vendored schema.
pub fn validate_foxglove(schema_name: &str, value: &Value) -> Result<(), String> {
    let text = foxglove_schema_json(schema_name).ok_or_else(|| format!("no vendored schema `{schema_name}`"))?;
    let schema: Value = serde_json::from_str(text).map_err(|e| format!("vendored schema {schema_name}: {e}"))?;
    validate_json_schema(&schema, value)
}
