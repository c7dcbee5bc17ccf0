//! The OpenAPI document (the committed `openapi.yaml`), generated from the code: its paths
//! from the router's table (`api_routes!` names each route's [`Operation`], declared in
//! `openapi/operations.rs`), its response schemas derived from the body types
//! (`runner::bodies::component_schemas`), its request schemas derived from the types the
//! handlers deserialise and from the stored job ([`request_schemas`]), its shared problem
//! responses from one table
//! ([`SHARED_RESPONSES`]), and the prose (the API's description, tags, parameters and
//! headers) in `openapi/components.rs` and `openapi/info.md`. `tests/api/openapi.rs` fails
//! when the committed file differs from [`document`] (`UPDATE_OPENAPI=1` rewrites it).

mod components;
pub(super) mod operations;

use schemars::JsonSchema;
use schemars::generate::SchemaSettings;
use serde_json::{Map, Value, json};

use crate::runner::bodies;
use crate::runner::extend::ExtendBody;
use crate::runner::external::{FailSampleRequest, ResultsBatchRequest, SampleResponsesRequest};
use crate::runner::spec::{JobRequest, JobSpec, SimulateRequest};

pub use components::SHARED_RESPONSES;

/// The whole OpenAPI 3.1 document, as `openapi.yaml` holds it.
///
/// # Panics
/// When the declarations disagree with each other (a route without its operation, a path
/// parameter that its path lacks, a `$ref` to nothing): `tests/api/openapi.rs` calls this,
/// so such a mistake fails `cargo test`.
pub fn document() -> Value {
    let mut paths = Map::new();
    for (method, path, operation) in super::OPERATIONS {
        let op = operation().check(path);
        let item = paths
            .entry(path.to_string())
            .or_insert_with(|| Value::Object(Map::new()));
        item[*method] = op.into_value();
    }
    let mut schemas = bodies::component_schemas();
    for (name, schema) in request_schemas() {
        assert!(
            schemas.insert(name.clone(), schema).is_none(),
            "{name} is both a request's and a response's schema"
        );
    }
    let mut doc = json!({
        "openapi": "3.1.0",
        "info": {
            "title": "sprung",
            "version": env!("CARGO_PKG_VERSION"),
            "description": include_str!("openapi/info.md"),
            "license": {"name": "MIT OR Apache-2.0"},
        },
        "servers": [{"url": "http://127.0.0.1:8080"}],
        "security": [{"bearerAuth": []}, {}],
        "tags": components::TAGS
            .iter()
            .map(|(name, description)| json!({"name": name, "description": description}))
            .collect::<Vec<_>>(),
        "paths": paths,
        "components": {
            "securitySchemes": components::security_schemes(),
            "parameters": components::parameters(),
            "headers": components::headers(),
            "responses": components::responses(),
            "schemas": schemas,
        },
    });
    check_refs(&doc.clone(), &mut doc);
    doc
}

/// The schemas derived from the request types the handlers deserialise, and of the stored
/// request (`JobSpec`, which a job serves as its `request`), by name: as read, so an `Option`
/// field is not required, nor a stored field that older versions lack. The types they name
/// (`PlanRequest`, `ParamSpec`, ...) come with them.
fn request_schemas() -> Map<String, Value> {
    let mut generator = SchemaSettings::draft2020_12()
        .for_deserialize()
        .with(|s| s.definitions_path = "/components/schemas".into())
        .into_generator();
    generator.subschema_for::<SimulateRequest>();
    generator.subschema_for::<JobRequest>();
    generator.subschema_for::<JobSpec>();
    generator.subschema_for::<ExtendBody>();
    generator.subschema_for::<SampleResponsesRequest>();
    generator.subschema_for::<ResultsBatchRequest>();
    generator.subschema_for::<FailSampleRequest>();
    let mut schemas = generator.take_definitions(true);
    schemas.values_mut().for_each(bodies::drop_number_formats);
    schemas.values_mut().for_each(drop_null_defaults);
    schemas
}

/// Removes the `"default": null` that schemars gives a `#[serde(default)]` `Option` field:
/// an absent optional field says as much.
fn drop_null_defaults(schema: &mut Value) {
    match schema {
        Value::Object(map) => {
            if map.get("default") == Some(&Value::Null) {
                map.remove("default");
            }
            map.values_mut().for_each(drop_null_defaults);
        }
        Value::Array(items) => items.iter_mut().for_each(drop_null_defaults),
        _ => {}
    }
}

/// Each route's (method, path, operation id) and the statuses its handler answers itself, as
/// its operation lists them ([`Operation::problems`]; those that follow from what it takes
/// are left out): what `tests/api/statuses.rs` holds to the tests that answer them.
pub fn handler_statuses() -> Vec<(&'static str, &'static str, String, Vec<u16>)> {
    super::OPERATIONS
        .iter()
        .map(|(method, path, operation)| {
            let op = operation();
            (*method, *path, op.id().to_string(), op.listed.clone())
        })
        .collect()
}

/// A `$ref` to the schema derived from a body type.
pub fn schema<T: JsonSchema>() -> Value {
    json!({"$ref": format!("#/components/schemas/{}", T::schema_name())})
}

/// Fails on a `$ref` that names nothing in `doc`.
fn check_refs(doc: &Value, at: &mut Value) {
    match at {
        Value::Object(map) => {
            if let Some(Value::String(r)) = map.get("$ref") {
                let pointer = r.strip_prefix('#').unwrap_or(r);
                assert!(doc.pointer(pointer).is_some(), "$ref {r} names nothing");
            }
            map.values_mut().for_each(|v| check_refs(doc, v));
        }
        Value::Array(items) => items.iter_mut().for_each(|v| check_refs(doc, v)),
        _ => {}
    }
}

/// One operation (a method on a path): what the route takes and answers.
pub struct Operation {
    op: Map<String, Value>,
    parameters: Vec<Param>,
    responses: Map<String, Value>,
    /// The statuses given to [`Operation::problems`].
    listed: Vec<u16>,
}

impl Operation {
    /// An operation with its id, its one tag and its summary.
    pub fn new(id: &str, tag: &str, summary: &str) -> Self {
        let mut op = Map::new();
        op.insert("operationId".into(), id.into());
        op.insert("tags".into(), json!([tag]));
        op.insert("summary".into(), summary.into());
        Operation {
            op,
            parameters: Vec::new(),
            responses: Map::new(),
            listed: Vec::new(),
        }
    }

    /// Its description (prose, Markdown).
    pub fn describe(mut self, text: &str) -> Self {
        self.op.insert("description".into(), text.into());
        self
    }

    /// Needs no key (the probes).
    pub fn public(mut self) -> Self {
        self.op.insert("security".into(), json!([]));
        self
    }

    /// A parameter, in the order given.
    pub fn param(mut self, p: Param) -> Self {
        self.parameters.push(p);
        self
    }

    /// Its (required) request body.
    pub fn body(mut self, body: Body) -> Self {
        self.op.insert(
            "requestBody".into(),
            json!({"required": true, "content": body.0}),
        );
        self
    }

    /// A response of its own at `status`.
    pub fn answer(mut self, status: u16, response: Response) -> Self {
        self.responses
            .insert(status.to_string(), Value::Object(response.0));
        self
    }

    /// The shared responses ([`SHARED_RESPONSES`]) of these statuses: those the handler
    /// answers itself; the ones the router and the extractors answer are added by
    /// [`Operation::implied`].
    ///
    /// # Panics
    /// For a status that has no shared response.
    pub fn problems(mut self, statuses: &[u16]) -> Self {
        for status in statuses {
            self.listed.push(*status);
            self.shared(*status);
        }
        self
    }

    fn shared(&mut self, status: u16) {
        let problem = SHARED_RESPONSES
            .iter()
            .find(|p| p.status == status)
            .unwrap_or_else(|| panic!("no shared response for {status}"));
        self.responses.insert(
            status.to_string(),
            json!({"$ref": format!("#/components/responses/{}", problem.name)}),
        );
    }

    /// The statuses that the router's layers and the handlers' extractors answer, from what
    /// the operation takes: 408 for every route (`REQUEST_TIMEOUT`); 401 and 429 unless it is
    /// public (`guard::authenticate`); 400, 413 and 422 with a body (`RawBody`,
    /// `parse_value`, `from_value`); 400 with query parameters (`check_query`); 404 with path
    /// parameters (no such job, model or sample); 304 with `If-None-Match` (`etag`).
    fn implied(&self) -> Vec<u16> {
        let mut statuses = vec![408];
        if self.op.get("security").is_none() {
            statuses.extend([401, 429]);
        }
        if self.op.contains_key("requestBody") {
            statuses.extend([400, 413, 422]);
        }
        if !self.query_names().is_empty() {
            statuses.push(400);
        }
        if self.parameters.iter().any(|p| p.path_name().is_some()) {
            statuses.push(404);
        }
        if self
            .parameters
            .iter()
            .any(|p| p.0["$ref"] == "#/components/parameters/IfNoneMatch")
        {
            statuses.push(304);
        }
        statuses.sort_unstable();
        statuses.dedup();
        statuses
    }

    /// The operation's query parameters, by name.
    pub fn query_names(&self) -> Vec<&str> {
        self.parameters
            .iter()
            .filter(|p| p.0["in"] == "query")
            .filter_map(|p| p.0["name"].as_str())
            .collect()
    }

    /// The operation's id.
    pub fn id(&self) -> &str {
        self.op["operationId"].as_str().unwrap_or_default()
    }

    /// Checks the path parameters against `path`'s `{name}` segments, in order.
    fn check(self, path: &str) -> Self {
        let in_path: Vec<&str> = path
            .split('/')
            .filter_map(|s| s.strip_prefix('{')?.strip_suffix('}'))
            .collect();
        let declared: Vec<String> = self
            .parameters
            .iter()
            .filter_map(|p| p.path_name())
            .collect();
        assert_eq!(declared, in_path, "path parameters of {}", self.id());
        let implied = self.implied();
        for status in &self.listed {
            assert!(
                !implied.contains(status),
                "{}: {status} is implied by what the operation takes; leave it out",
                self.id()
            );
        }
        let mut op = self;
        for status in implied {
            if !op.responses.contains_key(&status.to_string()) {
                op.shared(status);
            }
        }
        op
    }

    fn into_value(mut self) -> Value {
        if !self.parameters.is_empty() {
            let ps = self.parameters.into_iter().map(|p| p.0).collect();
            self.op.insert("parameters".into(), Value::Array(ps));
        }
        self.op
            .insert("responses".into(), Value::Object(self.responses));
        Value::Object(self.op)
    }
}

/// A parameter of an operation: a shared one (`components/parameters`) or its own.
pub struct Param(Value);

impl Param {
    /// One of `components/parameters`.
    pub fn shared(name: &str) -> Self {
        Param(json!({"$ref": format!("#/components/parameters/{name}")}))
    }

    /// A path parameter (`{name}` in the path).
    pub fn path(name: &str, schema: Value) -> Self {
        Param(json!({"name": name, "in": "path", "required": true, "schema": schema}))
    }

    /// An optional query parameter.
    pub fn query(name: &str, schema: Value) -> Self {
        Param(json!({"name": name, "in": "query", "required": false, "schema": schema}))
    }

    /// Its description.
    pub fn describe(mut self, text: &str) -> Self {
        self.0["description"] = text.into();
        self
    }

    /// Its example value.
    pub fn example(mut self, value: Value) -> Self {
        self.0["example"] = value;
        self
    }

    /// The name of a path parameter (shared ones resolved).
    fn path_name(&self) -> Option<String> {
        let p = match self.0["$ref"].as_str() {
            Some(r) => components::parameters()
                .get(r.trim_start_matches("#/components/parameters/"))?
                .clone(),
            None => self.0.clone(),
        };
        (p["in"] == "path").then(|| p["name"].as_str().unwrap_or_default().to_string())
    }
}

/// A request body: its schema per media type.
#[derive(Default)]
pub struct Body(Map<String, Value>, String);

impl Body {
    /// A body with no media type yet.
    pub fn new() -> Self {
        Body::default()
    }

    /// An `application/json` body of `schema`.
    pub fn json(self, schema: Value) -> Self {
        self.content("application/json", schema)
    }

    /// A body of `media` with `schema`.
    pub fn content(mut self, media: &str, schema: Value) -> Self {
        self.0.insert(media.into(), json!({"schema": schema}));
        self.1 = media.into();
        self
    }

    /// An example of the media type given last.
    pub fn example(mut self, value: Value) -> Self {
        self.0[&self.1]["example"] = value;
        self
    }

    /// Named examples of the media type given last.
    pub fn examples(mut self, value: Value) -> Self {
        self.0[&self.1]["examples"] = value;
        self
    }
}

/// A response of an operation's own.
pub struct Response(Map<String, Value>, String);

impl Response {
    /// A response with its description.
    pub fn new(description: &str) -> Self {
        let mut r = Map::new();
        r.insert("description".into(), description.into());
        Response(r, String::new())
    }

    /// A header of the response.
    pub fn header(mut self, name: &str, header: Header) -> Self {
        let headers = self
            .0
            .entry("headers")
            .or_insert_with(|| Value::Object(Map::new()));
        headers[name] = header.0;
        self
    }

    /// An `application/json` body of `schema`.
    pub fn json(self, schema: Value) -> Self {
        self.content("application/json", schema)
    }

    /// A problem details body (`application/problem+json`, schema `Problem`).
    pub fn problem(self) -> Self {
        self.content("application/problem+json", schema::<bodies::Problem>())
    }

    /// A body of `media` with `schema`.
    pub fn content(mut self, media: &str, schema: Value) -> Self {
        let content = self
            .0
            .entry("content")
            .or_insert_with(|| Value::Object(Map::new()));
        content[media] = json!({"schema": schema});
        self.1 = media.into();
        self
    }

    /// An example of the media type given last.
    pub fn example(mut self, value: Value) -> Self {
        self.0["content"][&self.1]["example"] = value;
        self
    }
}

/// A response header: a shared one (`components/headers`) or its own.
pub struct Header(Value);

impl Header {
    /// One of `components/headers`.
    pub fn shared(name: &str) -> Self {
        Header(json!({"$ref": format!("#/components/headers/{name}")}))
    }

    /// A header object of its own.
    pub fn inline(header: Value) -> Self {
        Header(header)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{OPERATIONS, jobs};

    /// The query parameters each operation documents are exactly those its handler accepts
    /// (`check_query`'s lists; a handler without one accepts none).
    #[test]
    fn documented_query_parameters_are_those_the_handlers_accept() {
        let accepted: &[(&str, &[&str])] = &[
            ("listJobs", jobs::LIST_QUERY),
            ("listSamples", jobs::SAMPLES_QUERY),
            ("listRecommendations", jobs::RECOMMENDATIONS_QUERY),
            ("listSurrogates", jobs::FORMAT_QUERY),
            ("getPareto", jobs::FORMAT_QUERY),
        ];
        let mut with_queries = 0;
        for (method, path, operation) in OPERATIONS {
            let op = operation();
            let want = accepted
                .iter()
                .find(|(id, _)| *id == op.id())
                .map_or(&[][..], |(_, names)| *names);
            assert_eq!(op.query_names(), want, "{method} {path}");
            with_queries += usize::from(!want.is_empty());
        }
        assert_eq!(with_queries, accepted.len());
    }

    /// Every shared response is used, and each status has one.
    #[test]
    fn the_shared_responses_are_one_per_status() {
        let mut statuses: Vec<u16> = super::SHARED_RESPONSES.iter().map(|r| r.status).collect();
        statuses.sort_unstable();
        statuses.dedup();
        assert_eq!(statuses.len(), super::SHARED_RESPONSES.len());
        let doc = super::document().to_string();
        for r in super::SHARED_RESPONSES {
            let used = format!("\"#/components/responses/{}\"", r.name);
            assert!(doc.contains(&used), "{} is not used", r.name);
        }
    }
}
