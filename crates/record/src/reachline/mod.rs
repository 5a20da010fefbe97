//! The project's own messages, JSON-encoded, each with a JSON Schema in `schemas/`.
//!
//! Foxglove shows them in its Raw Messages and Plot panels (`/latency.hops[0].send_ns`), and
//! any reader can decode them without this crate. They mirror the wire types in
//! `reachline-wire` field for field, with codes spelled out (`verdict: "reachable"`), so a
//! recording stays readable after a layout change. The recorder fills them from the samples it
//! receives; this crate does not depend on the shared-memory transport.

mod detections;
mod extrinsic;
mod latency;
mod observation;
mod points;
mod truth;
mod verdict;

pub use detections::{DetectionRecord, DetectionsRecord};
pub use extrinsic::ExtrinsicUpdate;
pub use latency::{HopRecord, LatencyRecord};
pub use observation::ObservationRecord;
pub use points::{PointRecord, PointsRecord};
pub use truth::{TruthPointRecord, TruthRecord};
pub use verdict::VerdictRecord;

/// A rigid transform `X_AB` as it appears in JSON: `p` (m) and `q` (unit `[x, y, z, w]`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseRecord {
    /// Position of B's origin in A, m.
    pub p: [f64; 3],
    /// Orientation of B in A, unit quaternion `[x, y, z, w]`.
    pub q: [f64; 4],
}

/// Implements [`crate::Encode`] for a serde message with its schema file.
macro_rules! json_message {
    ($ty:ty, $name:literal, $file:literal) => {
        impl $ty {
            /// The JSON Schema (draft 2020-12) of this message.
            pub const JSON_SCHEMA: &'static str = include_str!(concat!("schemas/", $file));
        }

        impl $crate::Encode for $ty {
            const SCHEMA_NAME: &'static str = $name;

            fn schema() -> $crate::Schema<'static> {
                $crate::Schema {
                    name: $name,
                    encoding: $crate::SchemaEncoding::JsonSchema,
                    data: <$ty>::JSON_SCHEMA.as_bytes(),
                }
            }

            fn encode(&self, buf: &mut Vec<u8>) -> Result<(), $crate::RecordError> {
                // serde_json writes NaN and infinities as `null`, which the schemas reject;
                // refuse them here instead of recording a message that fails validation.
                let value =
                    serde_json::to_value(self).map_err(|source| $crate::RecordError::Json { schema: $name, source })?;
                $crate::reachline::reject_null(&value, $name)?;
                serde_json::to_writer(buf, &value).map_err(|source| $crate::RecordError::Json { schema: $name, source })
            }
        }
    };
}
pub(crate) use json_message;

/// Fails if any value in the tree is `null` (what serde_json makes of a non-finite float).
pub(crate) fn reject_null(value: &serde_json::Value, schema: &'static str) -> Result<(), crate::RecordError> {
    use serde_json::Value;
    match value {
        Value::Null => Err(crate::RecordError::InvalidMessage {
            schema,
            reason: "a number is NaN or infinite (JSON has no such value)".into(),
        }),
        Value::Array(items) => items.iter().try_for_each(|v| reject_null(v, schema)),
        Value::Object(map) => map.values().try_for_each(|v| reject_null(v, schema)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use crate::Encode;
    use serde_json::Value;

    /// Every property a message serializes is declared in its schema, every required property
    /// is present, and nested objects agree too (a structural check; the Python script
    /// validates with a full JSON Schema implementation).
    fn check_against_schema(value: &Value, schema: &Value, root: &Value, path: &str) {
        let schema = match schema.get("$ref").and_then(Value::as_str) {
            Some(r) => {
                let name = r.strip_prefix("#/$defs/").expect("local $ref");
                &root["$defs"][name]
            }
            None => schema,
        };
        match value {
            Value::Object(map) => {
                assert_eq!(schema["type"], "object", "{path}");
                assert_eq!(schema["additionalProperties"], false, "{path}: schemas are closed");
                let props = schema["properties"].as_object().unwrap_or_else(|| panic!("{path}: no properties"));
                for key in map.keys() {
                    assert!(props.contains_key(key), "{path}.{key} is not in the schema");
                }
                for required in schema["required"].as_array().unwrap() {
                    assert!(map.contains_key(required.as_str().unwrap()), "{path}: {required} missing");
                }
                for key in props.keys() {
                    assert!(
                        schema["required"].as_array().unwrap().iter().any(|r| r == key),
                        "{path}.{key} is optional; every field is always written, so make it required"
                    );
                    assert!(props[key]["description"].is_string(), "{path}.{key} has no description");
                }
                for (key, v) in map {
                    check_against_schema(v, &props[key], root, &format!("{path}.{key}"));
                }
            }
            Value::Array(items) => {
                assert_eq!(schema["type"], "array", "{path}");
                for (i, v) in items.iter().enumerate() {
                    check_against_schema(v, &schema["items"], root, &format!("{path}[{i}]"));
                }
            }
            Value::String(_) => assert_eq!(schema["type"], "string", "{path}"),
            Value::Number(n) => {
                let t = schema["type"].as_str().unwrap();
                assert!(t == "number" || (t == "integer" && (n.is_i64() || n.is_u64())), "{path}: {t}");
            }
            Value::Bool(_) => assert_eq!(schema["type"], "boolean", "{path}"),
            Value::Null => panic!("{path} is null"),
        }
    }

    fn check<M: Encode>(message: &M) {
        let schema = M::schema();
        let root: Value = serde_json::from_slice(schema.data).expect("the schema is JSON");
        assert_eq!(root["$schema"], "https://json-schema.org/draft/2020-12/schema");
        assert_eq!(root["title"], M::SCHEMA_NAME);
        assert!(root["description"].is_string());
        let mut buf = Vec::new();
        message.encode(&mut buf).unwrap();
        let value: Value = serde_json::from_slice(&buf).unwrap();
        check_against_schema(&value, &root, &root, M::SCHEMA_NAME);
    }

    #[test]
    fn every_message_matches_its_schema() {
        check(&crate::testutil::latency());
        check(&crate::testutil::verdict());
        check(&crate::testutil::points());
        check(&crate::testutil::extrinsic());
        check(&crate::testutil::detections());
        check(&crate::testutil::truth());
        check(&crate::testutil::observation());
    }

    #[test]
    fn non_finite_numbers_are_refused() {
        let mut v = crate::testutil::verdict();
        v.margin_m = f64::NAN;
        let err = v.encode(&mut Vec::new()).unwrap_err();
        assert!(matches!(err, crate::RecordError::InvalidMessage { schema: "reachline.Verdict", .. }), "{err}");
    }

    fn read_back<M: Encode + PartialEq + std::fmt::Debug + serde::de::DeserializeOwned>(message: &M) {
        let mut buf = Vec::new();
        message.encode(&mut buf).unwrap();
        let back: M = serde_json::from_slice(&buf).unwrap();
        assert_eq!(&back, message, "{}", M::SCHEMA_NAME);
    }

    #[test]
    fn messages_read_back_into_their_types() {
        read_back(&crate::testutil::latency());
        read_back(&crate::testutil::verdict());
        read_back(&crate::testutil::points());
        read_back(&crate::testutil::extrinsic());
        read_back(&crate::testutil::detections());
        read_back(&crate::testutil::truth());
        read_back(&crate::testutil::observation());
    }
}
