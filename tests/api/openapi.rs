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

/// The schemas of the typed bodies (`sprung::runner::bodies`) are derived from the types, doc
/// comments included; openapi.yaml's schemas of those names must equal them, compared parsed
/// (so formatting and key order do not matter). `UPDATE_OPENAPI=1` rewrites those schemas in
/// the file (in the manner of rust-analyzer's `ensure_file_contents`), leaving the rest of it
/// as written.
#[test]
fn openapi_yaml_holds_the_schemas_derived_from_the_body_types() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml");
    let text = std::fs::read_to_string(path).expect("read openapi.yaml");
    let doc: Value = serde_yaml_ng::from_str(&text).expect("openapi.yaml parses");
    let generated = sprung::runner::bodies::component_schemas();
    assert!(generated.len() >= 5, "{:?}", generated.keys());
    let stale: Vec<&str> = generated
        .iter()
        .filter(|(name, schema)| doc["components"]["schemas"].get(name.as_str()) != Some(schema))
        .map(|(name, _)| name.as_str())
        .collect();
    if stale.is_empty() {
        return;
    }
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        let stale = generated
            .iter()
            .filter(|(name, _)| stale.contains(&name.as_str()))
            .map(|(n, s)| (n.clone(), s.clone()))
            .collect();
        std::fs::write(path, with_schemas(&text, &stale)).expect("write openapi.yaml");
    }
    panic!(
        "openapi.yaml's schemas {stale:?} differ from those derived from sprung::runner::bodies: \
         run `UPDATE_OPENAPI=1 cargo test --test api openapi_yaml` and commit openapi.yaml"
    );
}

/// Every JSON body that openapi.yaml's paths document (each operation's responses, shared
/// responses resolved) is a `$ref` to a schema derived from `sprung::runner::bodies`, so no
/// response body is described by hand: the test above then holds each to its type.
#[test]
fn every_json_response_of_the_paths_is_a_schema_derived_from_a_body_type() {
    let doc: Value = serde_yaml_ng::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
            .expect("read openapi.yaml"),
    )
    .expect("openapi.yaml parses");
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

/// `text` (openapi.yaml) with each of `schemas` written in place of the schema of its name in
/// `components/schemas` (or appended to them): the lines from `    Name:` to the next line
/// indented four spaces or less, trailing blank lines kept.
fn with_schemas(text: &str, schemas: &serde_json::Map<String, Value>) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let start = lines
        .iter()
        .position(|l| l == "  schemas:")
        .expect("components/schemas");
    for (name, schema) in schemas {
        let mut block = vec![format!("    {name}:")];
        yaml_lines(schema, 6, &mut block);
        let indent = |l: &str| l.len() - l.trim_start().len();
        let end_of_schemas = (start + 1..lines.len())
            .find(|&i| !lines[i].trim().is_empty() && indent(&lines[i]) < 4)
            .unwrap_or(lines.len());
        match (start + 1..end_of_schemas).find(|&i| lines[i] == format!("    {name}:")) {
            Some(at) => {
                let mut end = (at + 1..lines.len())
                    .find(|&i| !lines[i].trim().is_empty() && indent(&lines[i]) <= 4)
                    .unwrap_or(lines.len());
                while end > at + 1 && lines[end - 1].trim().is_empty() {
                    end -= 1;
                }
                lines.splice(at..end, block);
            }
            None => {
                block.insert(0, String::new());
                lines.splice(end_of_schemas..end_of_schemas, block);
            }
        }
    }
    lines.join("\n") + "\n"
}

/// Where a schema keyword goes among its siblings when written: the usual reading order of
/// openapi.yaml's hand-written schemas; others after these, sorted.
const KEY_ORDER: [&str; 24] = [
    "$ref",
    "type",
    "format",
    "title",
    "minimum",
    "maximum",
    "exclusiveMinimum",
    "exclusiveMaximum",
    "minItems",
    "maxItems",
    "default",
    "example",
    "description",
    "enum",
    "const",
    "required",
    "items",
    "properties",
    "additionalProperties",
    "if",
    "then",
    "else",
    "anyOf",
    "oneOf",
];

/// Appends a JSON value as block YAML at `indent` spaces (an object's keys in [`KEY_ORDER`],
/// `properties` in the order of `required` (the fields' order), then the others sorted; arrays
/// of scalars in flow style, each scalar as serde_yaml_ng writes it).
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
                .map_or(&[][..], Vec::as_slice);
            for k in keys {
                let key = yaml_scalar(&Value::String(k.clone()));
                match &map[k] {
                    v @ Value::Object(m) if !m.is_empty() => {
                        out.push(format!("{pad}{key}:"));
                        let order = if k == "properties" { required } else { &[] };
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
                yaml_lines(item, indent + 2, &mut inner);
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
