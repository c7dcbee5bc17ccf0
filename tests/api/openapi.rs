//! openapi.yaml and the router agree.

use std::collections::BTreeSet;

use serde_json::Value;

use crate::helpers::spawn_app;

fn spec_routes() -> BTreeSet<(String, String)> {
    let doc: Value = serde_yaml_ng::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
            .expect("read openapi.yaml"),
    )
    .expect("openapi.yaml parses");
    assert!(
        doc["openapi"].as_str().unwrap().starts_with("3.1"),
        "OpenAPI 3.1"
    );
    let mut out = BTreeSet::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in item.as_object().unwrap().keys() {
            if ["get", "post", "put", "patch", "delete"].contains(&method.as_str()) {
                out.insert((method.clone(), path.clone()));
            }
        }
    }
    out
}

#[test]
fn openapi_lists_exactly_the_routed_paths() {
    let routed: BTreeSet<(String, String)> = sprung::http::ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    assert_eq!(spec_routes(), routed);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_documented_route_is_served_by_the_router() {
    let (app, _dir) = spawn_app().await;
    for (method, path) in spec_routes() {
        let url = app.url(
            &path
                .replace("{id}", "1")
                .replace("{idx}", "0")
                .replace("{name}", "ev-cornering"),
        );
        let req = match method.as_str() {
            "get" => app.client.get(&url),
            "post" => app
                .client
                .post(&url)
                .header("content-type", "application/json")
                .body("{}"),
            "delete" => app.client.delete(&url),
            m => panic!("unexpected method {m}"),
        };
        let r = req.send().await.unwrap();
        let status = r.status().as_u16();
        let body: Value = r.json().await.unwrap_or(Value::Null);
        // The router's fallbacks say "no such route" (404) or answer 405; a handler's own 404
        // names the job.
        assert_ne!(status, 405, "{method} {path}");
        assert!(
            !body["detail"]
                .as_str()
                .unwrap_or("")
                .contains("no such route"),
            "{method} {path} is not routed"
        );
    }
    app.stop().await;
}

/// The contract check of every test's responses can fail: a server whose bodies are replaced
/// behind the router's back is caught, naming the route, the status and the field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_response_breaking_openapi_yaml_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let app = crate::helpers::spawn_wrapped(
        dir.path().join("test.db"),
        |_| {},
        |r| {
            r.layer(axum::middleware::map_response(
                |mut res: axum::response::Response| async move {
                    *res.body_mut() = axum::body::Body::from(r#"{"status":"down"}"#);
                    res
                },
            ))
        },
    )
    .await;
    let (status, body) = app.get("/healthz").await;
    assert_eq!((status, body), (200, serde_json::json!({"status": "down"})));
    let seen = app.take_violations();
    assert_eq!(seen.len(), 1, "{seen:?}");
    assert!(
        seen[0].contains("GET /healthz (route /healthz) answered 200")
            && seen[0].contains("/status"),
        "{seen:?}"
    );
    app.stop().await;
}

/// openapi.yaml is the document generated from the code (`sprung::http::openapi::document`:
/// the router's operations, the schemas derived from the body types, the shared parts), as
/// [`write_yaml`] writes it (line endings aside); `UPDATE_OPENAPI=1` rewrites the file (in the
/// manner of rust-analyzer's `ensure_file_contents`). The failure names where the parsed
/// documents differ.
#[test]
fn openapi_yaml_is_the_document_generated_from_the_code() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml");
    let text = std::fs::read_to_string(path).expect("read openapi.yaml");
    let generated = sprung::http::openapi::document();
    let written = write_yaml(&generated);
    let reread: Value = serde_yaml_ng::from_str(&written).expect("the written YAML parses");
    assert_eq!(reread, generated, "the YAML writer loses something");
    if text.replace("\r\n", "\n") == written {
        return;
    }
    let mut differences = Vec::new();
    match serde_yaml_ng::from_str::<Value>(&text) {
        Ok(committed) => differ("", &committed, &generated, &mut differences),
        Err(e) => differences.push(format!("openapi.yaml does not parse: {e}")),
    }
    if differences.is_empty() {
        differences.push("formatting only".into());
    }
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(path, written).expect("write openapi.yaml");
    }
    panic!(
        "openapi.yaml differs from the document generated from the code at {:?}: run \
         `UPDATE_OPENAPI=1 cargo test --test api openapi_yaml` and commit openapi.yaml",
        &differences[..differences.len().min(20)]
    );
}

/// The JSON pointers where `a` and `b` differ (first differing level).
fn differ(at: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for k in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                let here = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => differ(&here, u, v, out),
                    (Some(_), None) => out.push(format!("{here} (only in the file)")),
                    _ => out.push(format!("{here} (only generated)")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differ(&format!("{at}/{i}"), u, v, out);
            }
        }
        (a, b) if a != b => out.push(at.to_string()),
        _ => {}
    }
}

/// Every JSON body that openapi.yaml's paths document (each operation's responses, shared
/// responses resolved) is a `$ref` to a schema derived from `sprung::runner::bodies`, so no
/// response body is described by hand: the test above then holds each to its type.
#[test]
fn every_json_response_of_the_paths_is_a_schema_derived_from_a_body_type() {
    let doc = sprung::http::openapi::document();
    let derived = sprung::runner::bodies::component_schemas();
    let mut checked = 0;
    let mut hand_written = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let Some(responses) = op["responses"].as_object() else {
                continue;
            };
            for (code, mut response) in responses {
                if let Some(r) = response["$ref"].as_str() {
                    let name = r.trim_start_matches("#/components/responses/");
                    response = &doc["components"]["responses"][name];
                }
                let Some(content) = response["content"].as_object() else {
                    continue;
                };
                for (media, body) in content.iter().filter(|(m, _)| m.contains("json")) {
                    let name = body["schema"]["$ref"]
                        .as_str()
                        .and_then(|r| r.strip_prefix("#/components/schemas/"));
                    match name {
                        Some(n) if derived.contains_key(n) => checked += 1,
                        _ => hand_written.push(format!("{method} {path} {code} {media}")),
                    }
                }
            }
        }
    }
    assert!(
        hand_written.is_empty(),
        "not a derived schema: {hand_written:?}"
    );
    // 20 routes, each with its problems: well over a hundred bodies.
    assert!(checked >= 100, "{checked}");
}

/// The document as block YAML: a header comment, then the top-level sections separated by
/// blank lines, the paths in the router's order, each object's keys in [`KEY_ORDER`].
fn write_yaml(doc: &Value) -> String {
    let mut lines = vec![
        "# Generated from the code (sprung::http::openapi::document) by".to_string(),
        "# `UPDATE_OPENAPI=1 cargo test --test api openapi_yaml`: edit the code, not this file."
            .to_string(),
    ];
    let top: Vec<Value> = TOP_ORDER.iter().map(|k| Value::from(*k)).collect();
    let mut body = Vec::new();
    yaml_lines_in(doc, &top, 0, &mut body);
    for line in body {
        let section = !line.starts_with(' ') && !line.starts_with('-') && lines.len() > 2;
        let path = line.starts_with("  /") && lines.last().is_some_and(|l| l != "paths:");
        if section || path {
            lines.push(String::new());
        }
        // Blank lines of block scalars carry no indentation.
        lines.push(line.trim_end().to_string());
    }
    lines.join("\n") + "\n"
}

/// The top-level sections in the order written.
const TOP_ORDER: &[&str] = &[
    "openapi",
    "info",
    "servers",
    "security",
    "tags",
    "paths",
    "components",
];

/// The sections of `components` in the order written.
const COMPONENTS_ORDER: &[&str] = &[
    "securitySchemes",
    "parameters",
    "headers",
    "responses",
    "schemas",
];

/// Where a key goes among its siblings when written: the usual reading order of an OpenAPI
/// document and of its schemas; others after these, sorted.
const KEY_ORDER: &[&str] = &[
    "tags",
    "name",
    "in",
    "required",
    "url",
    "operationId",
    "summary",
    "$ref",
    "type",
    "scheme",
    "format",
    "title",
    "version",
    "minimum",
    "maximum",
    "exclusiveMinimum",
    "exclusiveMaximum",
    "minLength",
    "maxLength",
    "pattern",
    "minItems",
    "maxItems",
    "default",
    "description",
    "security",
    "parameters",
    "requestBody",
    "headers",
    "content",
    "responses",
    "schema",
    "example",
    "examples",
    "enum",
    "const",
    "items",
    "properties",
    "additionalProperties",
    "if",
    "then",
    "else",
    "anyOf",
    "oneOf",
    "value",
    "license",
];

/// Appends a JSON value as block YAML at `indent` spaces (an object's keys in [`KEY_ORDER`],
/// `properties` in the order of `required` (the fields' order) and `paths` in the router's,
/// then the others sorted; arrays of scalars in flow style, each scalar as serde_yaml_ng
/// writes it).
fn yaml_lines(value: &Value, indent: usize, out: &mut Vec<String>) {
    yaml_lines_in(value, &[], indent, out)
}

fn yaml_lines_in(value: &Value, order: &[Value], indent: usize, out: &mut Vec<String>) {
    let pad = " ".repeat(indent);
    match value {
        Value::Object(map) => {
            let rank = |k: &str| {
                let first = order.iter().position(|o| o == k).unwrap_or(order.len());
                let keyword = KEY_ORDER
                    .iter()
                    .position(|o| *o == k)
                    .unwrap_or(KEY_ORDER.len());
                (first, keyword)
            };
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort_by(|a, b| rank(a).cmp(&rank(b)).then(a.cmp(b)));
            let required = map
                .get("required")
                .and_then(Value::as_array)
                .cloned()
                .unwrap_or_default();
            let routes: Vec<Value> = sprung::http::ROUTES
                .iter()
                .map(|(_, p)| Value::from(*p))
                .collect();
            let components: Vec<Value> = COMPONENTS_ORDER.iter().map(|k| Value::from(*k)).collect();
            for k in keys {
                let key = yaml_scalar(&Value::String(k.clone()));
                match &map[k] {
                    v @ Value::Object(m) if !m.is_empty() => {
                        out.push(format!("{pad}{key}:"));
                        let order: &[Value] = match k.as_str() {
                            "properties" => &required,
                            "paths" if indent == 0 => &routes,
                            "components" if indent == 0 => &components,
                            _ => &[],
                        };
                        yaml_lines_in(v, order, indent + 2, out);
                    }
                    Value::Array(a) if a.iter().any(|v| v.is_object() || v.is_array()) => {
                        out.push(format!("{pad}{key}:"));
                        yaml_lines(&map[k], indent, out);
                    }
                    v => {
                        let mut text = flow(v).lines().map(str::to_string).collect::<Vec<_>>();
                        out.push(format!("{pad}{key}: {}", text.remove(0)));
                        out.extend(text.into_iter().map(|l| format!("{pad}{l}")));
                    }
                }
            }
        }
        Value::Array(items) => {
            for item in items {
                let mut inner = Vec::new();
                match item {
                    Value::Object(m) if !m.is_empty() => yaml_lines(item, indent + 2, &mut inner),
                    Value::Array(a) if !a.is_empty() => yaml_lines(item, indent + 2, &mut inner),
                    v => inner.push(format!("{pad}  {}", flow(v))),
                }
                if let Some(first) = inner.first_mut() {
                    first.replace_range(indent..indent + 2, "- ");
                }
                out.extend(inner);
            }
        }
        v => out.push(format!("{pad}{}", flow(v))),
    }
}

/// A scalar, an empty container or an array of scalars on one line (multi-line strings as
/// serde_yaml_ng's block scalars, continued on the next lines).
fn flow(v: &Value) -> String {
    match v {
        Value::Array(a) => {
            let items: Vec<String> = a
                .iter()
                .map(|s| match s {
                    Value::String(t)
                        if t.chars()
                            .all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
                            && !["null", "true", "false", "yes", "no", "on", "off", "~", ""]
                                .contains(&t.to_lowercase().as_str())
                            && t.parse::<f64>().is_err() =>
                    {
                        t.clone()
                    }
                    s => s.to_string(),
                })
                .collect();
            format!("[{}]", items.join(", "))
        }
        Value::Object(_) => "{}".to_string(),
        v => yaml_scalar(v),
    }
}

fn yaml_scalar(v: &Value) -> String {
    serde_yaml_ng::to_string(v)
        .expect("scalar as YAML")
        .trim_end_matches('\n')
        .to_string()
}
