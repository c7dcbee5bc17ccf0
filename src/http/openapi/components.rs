//! The prose and the shared parts of the OpenAPI document: tags, the security scheme, the
//! shared parameters and headers, and the shared responses (the problem details of each
//! status every route may answer).

use serde_json::{Map, Value, json};

/// The operations' tags and their descriptions, in the document's order.
pub(super) const TAGS: &[(&str, &str)] = &[
    ("health", "Liveness and readiness (public, no key needed)."),
    ("models", "The built-in simulation models."),
    ("jobs", "Submit, list, inspect, cancel and delete jobs."),
    (
        "results",
        "Samples, surrogates, recommendations and the Pareto front of a job.",
    ),
    (
        "workers",
        "Workers evaluating samples over NATS (`sprung serve --nats`, docs/SCALING.md).",
    ),
];

/// `components/securitySchemes`.
pub(super) fn security_schemes() -> Value {
    json!({
        "bearerAuth": {
            "type": "http",
            "scheme": "bearer",
            "description": "A team's API key, sent as `Authorization: Bearer <key>`. Keys are created with\n\
            `sprung team add NAME` (shown only once; `sprung team rotate NAME` replaces one,\n\
            `sprung team revoke NAME` disables it). A server with no team defined and bound to a\n\
            loopback address runs open and needs no key.\n",
        },
    })
}

/// `components/parameters`: the parameters several operations share.
pub(super) fn parameters() -> Map<String, Value> {
    let Value::Object(map) = json!({
        "IfNoneMatch": {
            "name": "If-None-Match",
            "in": "header",
            "required": false,
            "description": "Entity tags the client holds (from `ETag`), or `*`. When one matches the current body\n\
            (weak comparison, RFC 9110 §13.1.2) the answer is 304 with no body. Any other value,\n\
            of any length, is a tag that does not match: the body is served.\n",
            "schema": {"type": "string"},
        },
        "JobId": {
            "name": "id",
            "in": "path",
            "required": true,
            "description": "Job id, a positive integer. Anything else, an id with no job, or another team's job\n\
            answers 404.\n",
            "schema": {"type": "integer", "format": "int64", "minimum": 1},
            "example": 1,
        },
        "IdempotencyKey": {
            "name": "Idempotency-Key",
            "in": "header",
            "required": false,
            "description": "Client-chosen key (1 to 255 visible ASCII characters, e.g. a UUID) making the\n\
            submission safe to retry: a retry with the same key and body answers 202 with the job\n\
            the first request created (header `idempotent-replayed: true`) instead of creating\n\
            another; the same key with a different body answers 422. An invalid key answers 400.\n",
            "schema": {"type": "string", "minLength": 1, "maxLength": 255, "pattern": "^[!-~]+$"},
            "example": "3f1c2a9e-7b4d-4e0a-9c51-2d8e6f0b1a77",
        },
        "SampleIndex": {
            "name": "idx",
            "in": "path",
            "required": true,
            "description": "Index of the sample in the plan (0-based). An index the plan does not have \
                answers 404.",
            "schema": {"type": "integer", "minimum": 0},
            "example": 0,
        },
        "ResultsIdempotencyKey": {
            "name": "Idempotency-Key",
            "in": "header",
            "required": false,
            "description": "Client-chosen key (1 to 255 visible ASCII characters) making a result post safe to\n\
            retry: a retry with the same key, path, content type and body stores nothing and\n\
            answers the first answer (header `idempotent-replayed: true`), so a retried\n\
            measurement is never counted as a repeat; the same key with anything else answers 422.\n",
            "schema": {"type": "string", "minLength": 1, "maxLength": 255, "pattern": "^[!-~]+$"},
        },
    }) else {
        unreachable!()
    };
    map
}

/// `components/headers`: the response headers several operations share (the security
/// headers are on every response).
pub(super) fn headers() -> Value {
    json!({
        "ETag": {
            "description": "Weak entity tag of the JSON body (the first 128 bits of its SHA-256): it changes exactly\n\
            when the body does. Weak because a compressed body (gzip or brotli, when `Accept-Encoding` asks) carries the same tag. Send it\n\
            back in `If-None-Match` to get 304 while the body is unchanged.\n",
            "required": true,
            "schema": {"type": "string", "pattern": "^W/\"[0-9a-f]{32}\"$"},
            "example": "W/\"3f1c9a0e2b7d4c5a8e6f0b1d2c3a4b5c\"",
        },
        "RetryAfter": {
            "description": "Seconds to wait before retrying.",
            "required": true,
            "schema": {"type": "integer", "minimum": 1},
            "example": 1,
        },
        "WWWAuthenticate": {
            "description": "The authentication scheme the server expects.",
            "required": true,
            "schema": {"type": "string"},
            "example": "Bearer realm=\"sprung\"",
        },
        "XContentTypeOptions": {
            "description": "Security header on every response.",
            "required": false,
            "schema": {"type": "string", "example": "nosniff"},
        },
        "XFrameOptions": {
            "description": "Security header on every response.",
            "required": false,
            "schema": {"type": "string", "example": "DENY"},
        },
        "ReferrerPolicy": {
            "description": "Security header on every response.",
            "required": false,
            "schema": {"type": "string", "example": "no-referrer"},
        },
        "ContentSecurityPolicy": {
            "description": "Security header on every response.",
            "required": false,
            "schema": {"type": "string", "example": "default-src 'none'; frame-ancestors 'none'"},
        },
        "CrossOriginResourcePolicy": {
            "description": "Security header on every response.",
            "required": false,
            "schema": {"type": "string", "example": "same-origin"},
        },
        "CacheControl": {
            "description": "On every response. `no-store` (never cached), except on bodies with an `ETag` (a job,\n\
            its samples and its results): `private, no-cache`, stored by the client only and\n\
            revalidated with `If-None-Match` before each use.\n",
            "required": false,
            "schema": {"type": "string", "example": "no-store"},
        },
    })
}

/// A response several operations share (`components/responses`), by status.
pub struct SharedResponse {
    /// The status it answers.
    pub status: u16,
    /// Its name in `components/responses`.
    pub name: &'static str,
    /// Its description.
    pub description: &'static str,
    /// A header it carries: (header name, name in `components/headers`).
    pub header: Option<(&'static str, &'static str)>,
    /// Whether it has a problem details body (`application/problem+json`).
    pub problem: bool,
}

/// The shared responses: every status an operation lists with `Operation::problems`.
pub const SHARED_RESPONSES: &[SharedResponse] = &[
    SharedResponse {
        status: 304,
        name: "NotModified",
        description: "The body the client holds (named by `If-None-Match`) is still current; no body.",
        header: Some(("ETag", "ETag")),
        problem: false,
    },
    SharedResponse {
        status: 400,
        name: "BadRequest",
        description: "Malformed request (bad JSON syntax, unknown or invalid query parameter).",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 401,
        name: "Unauthorized",
        description: "Missing, malformed (not `Bearer <key>`), unknown or revoked API key. A server in open\n\
            mode answers requests without an `Authorization` header, but still checks one that is\n\
            sent.\n",
        header: Some(("WWW-Authenticate", "WWWAuthenticate")),
        problem: true,
    },
    SharedResponse {
        status: 404,
        name: "NotFound",
        description: "No such job or model (another team's job answers exactly like a missing one).",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 409,
        name: "Conflict",
        description: "The job is not in a state that allows this.",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 415,
        name: "UnsupportedMediaType",
        description: "A body in a content type the route does not read (`field` is `Content-Type`).",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 413,
        name: "PayloadTooLarge",
        description: "The request body exceeds the server's limit (`--max-body-bytes`, default 262144 \
            bytes).",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 422,
        name: "Unprocessable",
        description: "Well-formed JSON whose shape or values are invalid (`field` names the offending field,\n\
            e.g. `parameters[1].low`, `plan.samples`), or an `Idempotency-Key` already used with a\n\
            different request body (`field` is `Idempotency-Key`).\n",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 429,
        name: "TooManyRequests",
        description: "More requests for this key than the server's rate limit allows (`--rate-limit-per-s`\n\
            per second, bursts of twice that). `Retry-After` says when to try again.\n",
        header: Some(("Retry-After", "RetryAfter")),
        problem: true,
    },
    SharedResponse {
        status: 503,
        name: "Unavailable",
        description: "The database cannot be written at the moment (read-only, I/O error, locked); nothing\n\
            was stored. Retry after `Retry-After` seconds.\n",
        header: Some(("Retry-After", "RetryAfter")),
        problem: true,
    },
    SharedResponse {
        status: 507,
        name: "InsufficientStorage",
        description: "The database is full (disk or `--max-db-bytes`); nothing was stored.",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 500,
        name: "InternalError",
        description: "The server could not complete the request (details are only logged).",
        header: None,
        problem: true,
    },
    SharedResponse {
        status: 408,
        name: "Timeout",
        description: "The request took longer than 60 s. The body is empty.",
        header: None,
        problem: false,
    },
];

/// `components/responses`, from [`SHARED_RESPONSES`].
pub(super) fn responses() -> Map<String, Value> {
    SHARED_RESPONSES
        .iter()
        .map(|r| {
            let mut response = json!({"description": r.description});
            if let Some((header, shared)) = r.header {
                response["headers"][header] =
                    json!({"$ref": format!("#/components/headers/{shared}")});
            }
            if r.problem {
                response["content"]["application/problem+json"] =
                    json!({"schema": {"$ref": "#/components/schemas/Problem"}});
            }
            (r.name.to_string(), response)
        })
        .collect()
}
