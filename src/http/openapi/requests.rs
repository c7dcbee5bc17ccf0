//! The schemas of the request bodies that are not derived from a type, written by hand: the
//! one part of the document not yet derived from the types. The result posts and extensions
//! are read field by field from a `serde_json::Value`, so they have no type to derive from
//! yet. The enum lists of their options are held to the name tables by
//! `runner::spec::names`'s test.

use serde_json::{Map, Value, json};

use crate::runner::spec::MAX_SEED;

/// The hand-written schemas, by name.
pub(super) fn schemas() -> Map<String, Value> {
    [
        ("SampleResponsesRequest", sample_responses_request()),
        ("ResultsBatchRequest", results_batch_request()),
        ("FailSampleRequest", fail_sample_request()),
        ("ExtendRequest", extend_request()),
    ]
    .into_iter()
    .map(|(name, schema)| (name.to_string(), schema))
    .collect()
}

/// `SampleResponsesRequest`.
fn sample_responses_request() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["responses"],
        "properties": {
            "responses": {
                "type": "object",
                "description": "One finite value per declared response, by name, in the declared unit.",
                "additionalProperties": {"type": "number"},
            },
        },
        "example": {"responses": {"lap_time_s": 12.31, "body_accel_rms": 0.82}},
    })
}

/// `ResultsBatchRequest`.
fn results_batch_request() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["results"],
        "properties": {
            "results": {
                "type": "array",
                "minItems": 1,
                "items": {
                    "type": "object",
                    "additionalProperties": false,
                    "required": ["sample_index", "responses"],
                    "properties": {
                        "sample_index": {"type": "integer", "minimum": 0},
                        "responses": {"type": "object", "additionalProperties": {"type": "number"}},
                    },
                },
            },
        },
    })
}

/// `FailSampleRequest`.
fn fail_sample_request() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["reason"],
        "properties": {"reason": {"type": "string", "minLength": 1, "maxLength": 1000}},
        "example": {"reason": "test aborted: red flag"},
    })
}

/// `ExtendRequest`.
fn extend_request() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["samples", "method"],
        "properties": {
            "samples": {
                "type": "integer",
                "minimum": 1,
                "description": "How many samples to add; with the job's existing samples at most the \
                    samples-per-job limit (default 200).",
            },
            "method": {
                "type": "string",
                "enum": ["space_filling", "max_variance", "expected_improvement"],
            },
            "ratio": {
                "description": "Required with (and only with) expected_improvement. Both weights strictly \
                    between 0 and 1, summing to 1.",
                "oneOf": [
                    {
                        "type": "string",
                        "pattern": "^\\s*[0-9.eE+-]+\\s*:\\s*[0-9.eE+-]+\\s*$",
                        "example": "0.8:0.2",
                    },
                    {"$ref": "#/components/schemas/Ratio"},
                ],
            },
            "seed": {
                "type": "integer",
                "minimum": 0,
                "maximum": MAX_SEED,
                "description": "Seed of the candidates and the pairing (default derived from the job's seed and \
                    the round).",
            },
        },
    })
}
