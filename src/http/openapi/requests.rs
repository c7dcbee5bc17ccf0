//! The schemas of the request bodies that are not derived from a type (and of the stored
//! request, `JobSpec`, which a job serves as its `request`), written by hand: the one part of
//! the document not yet derived from the types. `JobRequest` and its other parts could derive
//! theirs from `runner::spec`'s wire structs, as its plan, surrogate, ratios and scores do;
//! the result posts and extensions are read field by field from a `serde_json::Value`, so
//! they have no type to derive from yet. The enum lists of their options are held to the name
//! tables by `runner::spec::names`'s test.

use serde_json::{Map, Value, json};

use crate::runner::spec::MAX_SEED;

/// The hand-written schemas, by name.
pub(super) fn schemas() -> Map<String, Value> {
    [
        ("JobRequest", job_request()),
        ("ExternalModel", external_model()),
        ("ExternalParameter", external_parameter()),
        ("ExternalResponse", external_response()),
        ("SampleResponsesRequest", sample_responses_request()),
        ("ResultsBatchRequest", results_batch_request()),
        ("FailSampleRequest", fail_sample_request()),
        ("ExtendRequest", extend_request()),
        ("ParamRequest", param_request()),
        ("ParamSpec", param_spec()),
        ("JobSpec", job_spec()),
    ]
    .into_iter()
    .map(|(name, schema)| (name.to_string(), schema))
    .collect()
}

/// `JobRequest`.
fn job_request() -> Value {
    json!({
        "type": "object",
        "description": "Body of `POST /v1/jobs`. Only `model` is required; every other field may be left out\n\
        (or be null) to take the model's or the service's default. Unknown fields, and arrays\n\
        or other values where an object belongs, are rejected (422). Integer fields also\n\
        accept whole numbers written as floats (e.g. `20.0`).\n",
        "additionalProperties": false,
        "required": ["model"],
        "properties": {
            "model": {
                "type": "string",
                "description": "Model name, as listed by `GET /v1/models`: a built-in model (`ev-cornering`), a\n\
                simulator command of the server's configuration file (its `name`, kind `command`;\n\
                none unless the operator registered one), or `external` for a model the team runs\n\
                itself (a car on a track, its own simulator), declared in `external`. An unknown\n\
                name is refused (422) with the known ones listed.\n",
                "examples": ["ev-cornering", "external"],
            },
            "parameters": {
                "description": "Parameters to vary (at least one, each at most once, and at most the server's\n\
                `--max-parameters`, default 16; more answer 422). Default: all of the model's\n\
                parameters with their default bounds. Parameters not listed are held at their\n\
                nominal value (returned as the job's `request.fixed`).\n",
                "anyOf": [
                    {
                        "type": "array",
                        "minItems": 1,
                        "items": {"$ref": "#/components/schemas/ParamRequest"},
                    },
                    {"type": "null"},
                ],
            },
            "vehicle": {
                "description": "Vehicle and scenario data overrides by name (see the model's `vehicle` list), each\n\
                in that datum's unit and within its `min_allowed`..`max_allowed`.\n",
                "anyOf": [
                    {"type": "object", "additionalProperties": {"type": "number"}},
                    {"type": "null"},
                ],
                "example": {"sprung_mass_kg": 250},
            },
            "plan": {"anyOf": [{"$ref": "#/components/schemas/PlanRequest"}, {"type": "null"}]},
            "objectives": {
                "description": "Handling and comfort objectives. Default is the model's (the paper's).",
                "anyOf": [{"$ref": "#/components/schemas/ObjectivesSpec"}, {"type": "null"}],
            },
            "ratios": {
                "description": "Handling:comfort ratios to recommend for: between 1 and 101, each summing to 1\n\
                (tolerance 1e-9). Default: the nine ratios 0.1:0.9, 0.2:0.8, ..., 0.9:0.1.\n",
                "anyOf": [
                    {
                        "type": "array",
                        "minItems": 1,
                        "maxItems": 101,
                        "items": {"$ref": "#/components/schemas/RatioSpec"},
                    },
                    {"type": "null"},
                ],
            },
            "surrogate": {
                "anyOf": [{"$ref": "#/components/schemas/SurrogateRequest"}, {"type": "null"}],
            },
            "recommendation_method": {
                "type": ["string", "null"],
                "enum": ["weighted_sum", "tchebycheff", "achievement", null],
                "default": "weighted_sum",
                "description": "`weighted_sum` (the paper's: maximise w_h handling + w_c comfort), `tchebycheff` \
                    (augmented Tchebycheff distance to the utopia point, which also reaches concave \
                    stretches of the front) or `achievement` (augmented achievement scalarisation \
                    from the aspiration `reference_point`: an attainable aspiration gives a point \
                    that dominates it).",
            },
            "reference_point": {
                "description": "Aspiration scores for `recommendation_method` `achievement` (422 with any other \
                    method). Default is the nominal point's predicted scores.",
                "anyOf": [{"$ref": "#/components/schemas/ScoresSpec"}, {"type": "null"}],
            },
            "external": {
                "description": "Required with model `external` (422 with any other model): the parameters the team\n\
                sets and the responses it measures. An external job takes no `parameters` or\n\
                `vehicle` and needs `objectives` over its declared responses; its plan needs at\n\
                least max(3, parameters + 1) samples. Its plan is stored at once and the job is\n\
                `running` while it waits for results (it does not count against\n\
                `--max-queued-jobs`).\n",
                "anyOf": [{"$ref": "#/components/schemas/ExternalModel"}, {"type": "null"}],
            },
            "scenario": {
                "description": "The built-in model's scenario (see `scenarios` of GET /v1/models/{name}); \
                    default its first. 422 for an unknown one or with model `external`.",
                "type": ["string", "null"],
                "maxLength": 64,
            },
            "constraints": {
                "description": "Bounds on responses that recommendations and the front must respect (paper 000 \
                    minimises vibration subject to a maximum roll angle). Each constrained response \
                    gets its own surrogate unless the objectives already model it. 422 names an \
                    unknown response, an entry with neither max nor min, min >= max, a response \
                    listed twice, or more than 8 entries.",
                "type": ["array", "null"],
                "maxItems": 8,
                "items": {
                    "type": "object",
                    "additionalProperties": false,
                    "required": ["response"],
                    "properties": {
                        "response": {"type": "string"},
                        "max": {
                            "type": "number",
                            "description": "Largest allowed value, in the response's unit.",
                        },
                        "min": {
                            "type": "number",
                            "description": "Smallest allowed value, in the response's unit.",
                        },
                        "confidence": {
                            "type": "number",
                            "minimum": 0.5,
                            "maximum": 0.999,
                            "description": "Posterior probability with which recommendations and predicted front points must \
                                meet the bounds (default 0.5, the surrogate mean meets them; 0.95 keeps the mean \
                                1.645 sd inside). Outside [0.5, 0.999] answers 422 naming \
                                `constraints[i].confidence`.",
                        },
                    },
                },
            },
            "scenario_settings": {
                "description": "The scenario's settings by name, each a number in the setting's range, the name of one of\n\
                its options, or for a `series` setting a curve `{\"x\": [...], \"y\": [...]}` (x strictly\n\
                increasing; both within the setting's allowed ranges; 2 to `max_points` points); the\n\
                others take their defaults. 422 names an unknown setting, a value of the wrong kind or out\n\
                of range, and for a curve the point (`scenario_settings.road_profile.x[3]`).\n",
                "type": ["object", "null"],
                "additionalProperties": {
                    "oneOf": [
                        {"type": "number"},
                        {"type": "string", "maxLength": 64},
                        {"$ref": "#/components/schemas/Curve"},
                    ],
                },
            },
            "data": {
                "description": "Data the team already has, for model `external` only (422 `data` with any other\n\
                model): the job is created from it instead of a plan. Either CSV text with a\n\
                header row naming each declared parameter and response once (as `name` or `name\n\
                [unit]`; a unit must match the declared one; columns in any order), then one row\n\
                per measurement; or an array of objects with a number for each declared parameter\n\
                and response. Rows with the same parameter values are repeats of one sample (the\n\
                fit uses their mean). Every value must be finite, within its parameter's bounds, a\n\
                whole number for scale `integer` and one of the levels for `levels`. A parameter\n\
                that declares neither `low` nor `high` (nor levels) takes its bounds from the\n\
                data's smallest and largest value (listed in the job's `request.data.inferred_bounds`).\n\
                Errors answer 422 naming the cell: `data.line[n].<column>` (n the 1-based line of\n\
                the text), `data.header[k]` (unknown, repeated or wrong-unit column), `data.header`\n\
                (missing column), `data[i].<name>` for JSON rows, or `data` (no rows, more distinct\n\
                settings than `--max-samples`, fewer than max(3, parameters + 1)). A body above\n\
                `--max-body-bytes` answers 413. Such a job takes no `plan` beyond `plan.seed`\n\
                (`plan.samples` absent or 0): it is stored `running` with its samples done in the\n\
                creating transaction, fitted at once, and `done` after the fit. It takes no later\n\
                results (409): a new job from all of the data gives the answer for more rows.\n",
                "anyOf": [
                    {
                        "type": "string",
                        "example": "compression_knob [1],spring_index [1],roll_angle_rms [rad],heave_acceleration_rms [m/s^2]\n\
                        3,1,0.0121,0.84\n\
                        3,1,0.0125,0.86\n\
                        9,2,0.0102,0.93\n",
                    },
                    {
                        "type": "array",
                        "minItems": 1,
                        "items": {"type": "object", "additionalProperties": {"type": "number"}},
                    },
                    {"type": "null"},
                ],
            },
        },
    })
}

/// `ExternalModel`.
fn external_model() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["parameters", "responses"],
        "properties": {
            "parameters": {
                "type": "array",
                "minItems": 1,
                "description": "At most `--max-parameters` (default 16), each name once.",
                "items": {"$ref": "#/components/schemas/ExternalParameter"},
            },
            "responses": {
                "type": "array",
                "minItems": 1,
                "maxItems": 32,
                "items": {"$ref": "#/components/schemas/ExternalResponse"},
            },
        },
        "example": {
            "parameters": [
                {
                    "name": "compression_knob",
                    "unit": "1",
                    "scale": "integer",
                    "low": 1,
                    "high": 12,
                },
                {
                    "name": "rebound_knob",
                    "unit": "1",
                    "scale": "integer",
                    "low": 1,
                    "high": 22,
                },
                {"name": "spring_index", "unit": "1", "levels": [1, 2, 3]},
            ],
            "responses": [
                {"name": "lap_time_s", "unit": "s"},
                {"name": "body_accel_rms", "unit": "m/s^2"},
            ],
        },
    })
}

/// `ExternalParameter`.
fn external_parameter() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["name", "unit"],
        "description": "Either `low` and `high` (with an optional `scale`) or `levels`; bounds and \
            levels within ±1e12. In a job created from `data`, missing bounds are the data's \
            smallest and largest value.",
        "properties": {
            "name": {"type": "string", "pattern": "^[A-Za-z0-9_.-]{1,64}$"},
            "unit": {
                "type": "string",
                "minLength": 1,
                "maxLength": 32,
                "description": "Unit symbol; `1` for a dimensionless index such as a knob position. No commas, \
                    brackets or quotes.",
            },
            "low": {"type": ["number", "null"]},
            "high": {"type": ["number", "null"]},
            "scale": {
                "type": ["string", "null"],
                "enum": ["linear", "log", "integer", "levels", null],
                "description": "As for built-in parameters; `integer` plans whole numbers only (knob positions).",
            },
            "levels": {
                "type": ["array", "null"],
                "minItems": 2,
                "items": {"type": "number"},
                "description": "The allowed values, strictly increasing.",
            },
        },
    })
}

/// `ExternalResponse`.
fn external_response() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["name", "unit"],
        "properties": {
            "name": {
                "type": "string",
                "pattern": "^[A-Za-z0-9_.-]{1,64}$",
                "description": "Any name but `sample_index`, each once.",
            },
            "unit": {
                "type": "string",
                "minLength": 1,
                "maxLength": 32,
                "description": "Unit symbol (no commas, brackets or quotes); results in CSV may repeat it in the \
                    header as `name [unit]`.",
            },
        },
    })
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

/// `ParamRequest`.
fn param_request() -> Value {
    json!({
        "type": "object",
        "description": "A model parameter to vary, or to hold at a `value`. Bounds are in the parameter's unit\n\
        (see the model's `parameters[].unit`), must lie within its `min_allowed`..`max_allowed`,\n\
        and `low` must be below `high`. A `levels` parameter takes one of the listed values\n\
        (strictly increasing, 2 to 10000 of them; give no `low`/`high`); an `integer` one any\n\
        whole number from `low` to `high`. The plan puts each discrete parameter's samples on\n\
        its levels as evenly as the sample count allows (distinct levels when there are at\n\
        least as many levels as samples), and recommendations are rounded to levels.\n",
        "additionalProperties": false,
        "required": ["name"],
        "properties": {
            "name": {
                "type": "string",
                "description": "Model parameter name, e.g. `front_spring_stiffness_n_per_m`.",
                "example": "front_spring_stiffness_n_per_m",
            },
            "low": {
                "type": ["number", "null"],
                "description": "Lower bound in the parameter's unit. Default is the model's `default_low`.",
            },
            "high": {
                "type": ["number", "null"],
                "description": "Upper bound in the parameter's unit. Default is the model's `default_high`.",
            },
            "scale": {
                "type": ["string", "null"],
                "enum": ["linear", "log", "integer", "levels", null],
                "default": "linear",
                "description": "`linear` (uniform between the bounds), `log` (uniform in the logarithm, for a \
                    quantity spanning decades; needs low > 0), `integer` (whole numbers low..high; \
                    whole-number bounds), `levels` (the values in `levels`; implied when `levels` is \
                    given).",
            },
            "levels": {
                "description": "Allowed values in the parameter's unit, strictly increasing.",
                "anyOf": [
                    {
                        "type": "array",
                        "minItems": 2,
                        "maxItems": 10000,
                        "items": {"type": "number"},
                    },
                    {"type": "null"},
                ],
                "example": [20000, 25000, 30000],
            },
            "value": {
                "type": ["number", "null"],
                "description": "Holds the parameter at this value (in its unit) instead of varying it; then give \
                    no low, high, scale or levels. Returned in the job's `request.fixed`.",
            },
        },
    })
}

/// `ParamSpec`.
fn param_spec() -> Value {
    json!({
        "type": "object",
        "description": "A varied parameter with its bounds in `unit`.",
        "required": ["name", "unit", "low", "high"],
        "properties": {
            "scale": {
                "type": "string",
                "enum": ["linear", "log", "integer", "levels"],
                "description": "How the plan's unit interval maps to the parameter (absent in jobs stored by \
                    older versions, meaning linear).",
            },
            "levels": {
                "type": "array",
                "items": {"type": "number"},
                "description": "The allowed values of a `levels` parameter, in `unit`.",
            },
            "name": {"type": "string"},
            "unit": {"type": "string", "description": "SI unit symbol of the bounds."},
            "low": {"type": "number", "description": "Lower bound in `unit`."},
            "high": {"type": "number", "description": "Upper bound in `unit`."},
        },
    })
}

/// `JobSpec`.
fn job_spec() -> Value {
    let mut schema = json!({
        "type": "object",
        "description": "The validated, fully defaulted job request, as stored and executed.",
        "required": [
            "model",
            "parameters",
            "fixed",
            "vehicle",
            "samples",
            "criterion",
            "iterations",
            "seed",
            "objectives",
            "ratios",
            "kernel",
            "starts",
        ],
    });
    // In two parts: one `json!` of it all is deeper than the macro's recursion limit.
    let mut properties = json!({
        "recommendation_method": {
            "type": "string",
            "enum": ["weighted_sum", "tchebycheff", "achievement"],
            "description": "Scalarisation used for recommendations (absent in jobs stored by older versions, \
                meaning weighted_sum).",
        },
        "reference_point": {"$ref": "#/components/schemas/ScoresSpec"},
        "surrogate_mode": {
            "type": "string",
            "enum": ["per_score", "per_response"],
            "description": "What the processes are fitted to (absent in jobs stored by older versions, \
                meaning per_score).",
        },
        "noise": {"type": "string", "enum": ["fixed", "estimated"]},
        "mean_function": {"type": "string", "enum": ["auto", "constant", "linear"]},
        "model": {"type": "string"},
        "parameters": {
            "type": "array",
            "description": "Varied parameters, in plan-dimension order.",
            "items": {"$ref": "#/components/schemas/ParamSpec"},
        },
        "fixed": {
            "type": "object",
            "description": "Parameters not varied, held at the value given in the request or else at their \
                nominal value, by name, each in its unit.",
            "additionalProperties": {"type": "number"},
        },
        "vehicle": {
            "type": "object",
            "description": "Full vehicle and scenario data (defaults with overrides), by name, each in its \
                unit.",
            "additionalProperties": {"type": "number"},
        },
        "samples": {"type": "integer", "minimum": 3, "maximum": 1000},
        "criterion": {
            "type": "string",
            "enum": ["maximin", "correlation", "discrepancy", "random", "centered", "data"],
            "description": "The plan criterion; `data` for a job created from data (no plan, `iterations` \
                0).",
        },
    });
    let Value::Object(more) = json!({
        "iterations": {"type": "integer", "minimum": 0, "maximum": 1000000},
        "seed": {
            "type": "integer",
            "minimum": 0,
            "maximum": MAX_SEED,
            "description": "Seed actually used.",
        },
        "objectives": {"$ref": "#/components/schemas/Objectives"},
        "ratios": {"type": "array", "items": {"$ref": "#/components/schemas/Ratio"}},
        "kernel": {
            "type": "string",
            "enum": [
                "auto",
                "matern52",
                "matern32",
                "se",
                "matern52_product",
                "matern32_product",
            ],
            "description": "Correlation; `auto`: chosen per process (see the surrogates' `model_selection`); \
                the `_product` kernels are products over inputs of one-dimensional Matérn \
                correlations. Jobs stored before `auto` existed keep the kernel they name.",
        },
        "starts": {"type": "integer", "minimum": 1, "maximum": 64},
        "scenario": {
            "type": "string",
            "description": "The built-in model's scenario (absent when the job took the default, the model's \
                first).",
        },
        "constraints": {
            "type": "array",
            "description": "The job's constraints on responses (absent when none).",
            "items": {
                "type": "object",
                "required": ["response"],
                "properties": {
                    "response": {"type": "string"},
                    "max": {"type": "number"},
                    "min": {"type": "number"},
                    "confidence": {"type": "number"},
                },
            },
        },
        "scenario_settings": {
            "type": "object",
            "description": "Every setting of the scenario, defaults filled in (absent when it has none).",
            "additionalProperties": {
                "oneOf": [
                    {"type": "number"},
                    {"type": "string"},
                    {"$ref": "#/components/schemas/Curve"},
                ],
            },
        },
        "data": {
            "type": "object",
            "description": "What the data of a job created from data held (absent for planned jobs).",
            "required": ["format", "rows", "samples", "repeated_rows", "inferred_bounds"],
            "properties": {
                "format": {"type": "string", "enum": ["csv", "rows"]},
                "rows": {"type": "integer", "minimum": 1},
                "samples": {
                    "type": "integer",
                    "minimum": 1,
                    "description": "Distinct parameter settings, the job's samples.",
                },
                "repeated_rows": {
                    "type": "integer",
                    "minimum": 0,
                    "description": "Rows that repeat an earlier row's parameter values, stored as repeated \
                        measurements.",
                },
                "inferred_bounds": {
                    "type": "array",
                    "description": "Parameters that declared no bounds and took the smallest and largest value of \
                        the data.",
                    "items": {"type": "string"},
                },
            },
        },
        "external": {
            "type": "object",
            "description": "The declared responses of an external job (absent for built-in models); its \
                parameters are in `parameters`.",
            "required": ["responses"],
            "properties": {
                "responses": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "required": ["name", "unit"],
                        "properties": {"name": {"type": "string"}, "unit": {"type": "string"}},
                    },
                },
            },
        },
        "simulator": {
            "type": "object",
            "description": "Jobs on a simulator command of the server's configuration file (absent \
                otherwise). The command line is never stored with the job nor shown.",
            "required": ["kind", "responses"],
            "properties": {
                "kind": {"type": "string", "enum": ["command"]},
                "responses": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "required": ["name", "unit"],
                        "properties": {"name": {"type": "string"}, "unit": {"type": "string"}},
                    },
                },
            },
        },
    }) else {
        unreachable!()
    };
    properties.as_object_mut().expect("an object").extend(more);
    schema["properties"] = properties;
    schema
}
