//! Every response the API tests receive is held to openapi.yaml. `helpers::spawn_with` wraps
//! the router in [`layer`], which checks each response: its status is documented for the
//! route (an unknown `/v1` path must answer 404 and an unrouted method 405, as problem+json),
//! required headers are present, its content type is one the document lists for that status
//! (and a response documented without content has an empty body), a JSON body is valid
//! against its schema (JSON Schema 2020-12, by `boon`, with `$ref`s resolved in the whole document), and a
//! CSV header line starts (and, where the description's pattern says, ends) with the
//! columns the description's first code span names. A violation is printed at once and fails
//! the test that caused it when its `TestApp` drops. Schemas are compiled once per
//! (route, status, content type) for the whole test binary.
//!
//! Not covered: servers the tests start as separate processes (crash.rs, nats.rs, cli.rs),
//! OPTIONS and HEAD requests, and the bodies of brotli-compressed responses (their status,
//! headers and content type are still checked; gzip bodies are decompressed and checked).

use std::collections::{BTreeSet, HashMap};
use std::io::Read;
use std::sync::{Arc, LazyLock, Mutex};

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{HeaderMap, header};
use axum::middleware::Next;
use axum::response::Response;
use serde_json::Value;

/// The URI the document is registered under, so that `$ref`s resolve in it.
const BASE: &str = "urn:sprung:openapi.yaml";

/// Contract violations seen by one server.
pub type Violations = Arc<Mutex<Vec<String>>>;

/// The (method, route, status) of responses to documented routes (method lower-case, route
/// as openapi.yaml's path).
pub type Routes = BTreeSet<(String, String, u16)>;

/// What one server answered, for `statuses::check`.
pub type Answered = Arc<Mutex<Routes>>;

static DOC: LazyLock<Value> = LazyLock::new(|| {
    serde_yaml_ng::from_str(include_str!("../../openapi.yaml")).expect("openapi.yaml parses")
});

/// Every response schema of the document, compiled once for the whole test binary, by its
/// location (`#/...`).
struct Compiled {
    schemas: boon::Schemas,
    index: HashMap<String, boon::SchemaIndex>,
}

static COMPILED: LazyLock<Compiled> = LazyLock::new(|| {
    let mut compiler = boon::Compiler::new();
    compiler.set_default_draft(boon::Draft::V2020_12);
    compiler
        .add_resource(BASE, DOC.clone())
        .expect("openapi.yaml registers");
    let mut pointers = vec!["#/components/schemas/Problem".to_string()];
    for (route, item) in DOC["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            for (status, _) in op["responses"].as_object().into_iter().flatten() {
                let op_ptr = format!("/paths/{}/{method}", escape(route));
                let (resp_ptr, response) = response_at(&op_ptr, status);
                for (ct, media) in response["content"].as_object().into_iter().flatten() {
                    if media.get("schema").is_some() {
                        pointers.push(format!("#{resp_ptr}/content/{}/schema", escape(ct)));
                    }
                }
            }
        }
    }
    let mut schemas = boon::Schemas::new();
    let mut index = HashMap::new();
    for pointer in pointers {
        // A URI fragment: the path templates' braces are percent-encoded.
        let loc = format!("{BASE}{}", pointer.replace('{', "%7B").replace('}', "%7D"));
        let i = compiler.compile(&loc, &mut schemas).unwrap_or_else(|e| {
            panic!("openapi.yaml: the schema at {pointer} does not compile: {e:#}")
        });
        index.insert(pointer, i);
    }
    Compiled { schemas, index }
});

/// The response object documented for `status` of the operation at `op_ptr`, and its
/// pointer (`$ref`s to `#/components/responses` followed).
fn response_at(op_ptr: &str, status: &str) -> (String, &'static Value) {
    let ptr = format!("{op_ptr}/responses/{status}");
    let response = DOC.pointer(&ptr).unwrap_or(&Value::Null);
    match response["$ref"].as_str() {
        Some(r) => {
            let ptr = r.trim_start_matches('#').to_string();
            let target = DOC.pointer(&ptr).unwrap_or_else(|| {
                panic!("openapi.yaml: {op_ptr} refers to {r}, which is not there")
            });
            (ptr, target)
        }
        None => (ptr, response),
    }
}

/// Wraps `router` so that each response is checked, violations landing in `seen` and what
/// was answered in `answered`.
pub fn layer(router: axum::Router, seen: Violations, answered: Answered) -> axum::Router {
    router.layer(axum::middleware::from_fn_with_state(
        (seen, answered),
        record,
    ))
}

async fn record(
    State((seen, answered)): State<(Violations, Answered)>,
    req: Request,
    next: Next,
) -> Response {
    let method = req.method().as_str().to_ascii_lowercase();
    let path = req.uri().path().to_string();
    let (parts, body) = next.run(req).await.into_parts();
    if let Some(route) = route_of(&path) {
        answered
            .lock()
            .unwrap()
            .insert((method.clone(), route.to_string(), parts.status.as_u16()));
    }
    let bytes = match axum::body::to_bytes(body, usize::MAX).await {
        Ok(b) => b,
        Err(e) => {
            let msg = format!("{method} {path}: the body could not be read: {e}");
            eprintln!("openapi contract: {msg}");
            seen.lock().unwrap().push(msg);
            Default::default()
        }
    };
    if let Err(msg) = check(
        &method,
        &path,
        parts.status.as_u16(),
        &parts.headers,
        &bytes,
    ) {
        eprintln!("openapi contract: {msg}");
        seen.lock().unwrap().push(msg);
    }
    Response::from_parts(parts, Body::from(bytes))
}

/// Checks one response against the document; the error names method, path, route, status
/// and what is wrong.
pub fn check(
    method: &str,
    path: &str,
    status: u16,
    headers: &HeaderMap,
    body: &[u8],
) -> Result<(), String> {
    if method == "options" || method == "head" {
        return Ok(());
    }
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        });
    let at = |route: &str| {
        format!(
            "{} {path} (route {route}) answered {status}",
            method.to_uppercase()
        )
    };
    let problem = || -> Result<(), String> {
        if content_type.as_deref() != Some("application/problem+json") {
            return Err(format!(
                "content type {content_type:?}, not application/problem+json"
            ));
        }
        let v = json_body(headers, body)?;
        match v {
            Some(v) => validate("#/components/schemas/Problem", &v),
            None => Ok(()),
        }
    };
    let Some(route) = route_of(path) else {
        // The browser pages and their assets are not part of the API; an unrouted API path
        // answers the router's 404.
        if path.starts_with("/v1") {
            if status != 404 {
                return Err(format!("{}: an unrouted path must answer 404", at("none")));
            }
            return problem().map_err(|e| format!("{}: {e}", at("none")));
        }
        return Ok(());
    };
    let Some(op) = DOC["paths"][route].get(method) else {
        if status != 405 {
            return Err(format!(
                "{}: {method} is not documented on {route}, so it must answer 405",
                at(route)
            ));
        }
        return problem().map_err(|e| format!("{}: {e}", at(route)));
    };
    let op_ptr = format!("/paths/{}/{method}", escape(route));
    if op["responses"].get(status.to_string()).is_none() {
        let documented: Vec<&String> = op["responses"].as_object().unwrap().keys().collect();
        return Err(format!(
            "{}: status {status} is not documented for this route (documented: {documented:?}); body: {}",
            at(route),
            String::from_utf8_lossy(&body[..body.len().min(300)])
        ));
    };
    let (resp_ptr, response) = response_at(&op_ptr, &status.to_string());
    let fail = |e: String| format!("{}: {e}", at(route));
    if let Some(hs) = response["headers"].as_object() {
        for (name, h) in hs {
            let h = match h["$ref"].as_str() {
                Some(r) => DOC.pointer(r.trim_start_matches('#')).unwrap_or(h),
                None => h,
            };
            if h["required"] == Value::Bool(true) && !headers.contains_key(name.as_str()) {
                return Err(fail(format!("the required header {name} is missing")));
            }
        }
    }
    let Some(content) = response["content"].as_object() else {
        if !body.is_empty() {
            return Err(fail(format!(
                "documented without a body, but {} bytes came",
                body.len()
            )));
        }
        return Ok(());
    };
    let Some(ct) = content_type.as_deref() else {
        return Err(fail(format!(
            "no content type; documented: {:?}",
            content.keys().collect::<Vec<_>>()
        )));
    };
    let Some(media) = content.get(ct) else {
        return Err(fail(format!(
            "content type {ct} is not documented; documented: {:?}",
            content.keys().collect::<Vec<_>>()
        )));
    };
    if ct.ends_with("json") {
        let Some(v) = json_body(headers, body).map_err(fail)? else {
            return Ok(());
        };
        let schema_ptr = format!("#{resp_ptr}/content/{}/schema", escape(ct));
        return validate(&schema_ptr, &v).map_err(fail);
    }
    if ct == "text/csv" {
        let Some(text) = decoded(headers, body).map_err(fail)? else {
            return Ok(());
        };
        let text = String::from_utf8(text).map_err(|e| fail(format!("CSV is not UTF-8: {e}")))?;
        if let Some(pattern) = media["schema"]["description"]
            .as_str()
            .and_then(first_code_span)
        {
            return csv_header_matches(pattern, text.lines().next().unwrap_or(""))
                .map_err(|e| fail(format!("CSV header: {e}")));
        }
    }
    Ok(())
}

/// The route template of openapi.yaml matching `path` (a literal segment beats a parameter).
fn route_of(path: &str) -> Option<&'static str> {
    let segs: Vec<&str> = path.split('/').collect();
    DOC["paths"]
        .as_object()
        .unwrap()
        .keys()
        .filter_map(|t| {
            let ts: Vec<&str> = t.split('/').collect();
            if ts.len() != segs.len() {
                return None;
            }
            let mut params = 0;
            for (a, b) in ts.iter().zip(&segs) {
                if a.starts_with('{') && a.ends_with('}') && !b.is_empty() {
                    params += 1;
                } else if a != b {
                    return None;
                }
            }
            Some((params, t.as_str()))
        })
        .min()
        .map(|(_, t)| t)
}

/// A JSON pointer token.
fn escape(s: &str) -> String {
    s.replace('~', "~0").replace('/', "~1")
}

/// The body, decompressed if gzip; `None` for a brotli body (not checked).
fn decoded(headers: &HeaderMap, body: &[u8]) -> Result<Option<Vec<u8>>, String> {
    match headers
        .get(header::CONTENT_ENCODING)
        .and_then(|v| v.to_str().ok())
    {
        None | Some("identity") => Ok(Some(body.to_vec())),
        Some("gzip") => {
            let mut out = Vec::new();
            flate2::read::GzDecoder::new(body)
                .read_to_end(&mut out)
                .map_err(|e| format!("gzip body does not decode: {e}"))?;
            Ok(Some(out))
        }
        Some("br") => Ok(None),
        Some(other) => Err(format!("unexpected content encoding {other}")),
    }
}

fn json_body(headers: &HeaderMap, body: &[u8]) -> Result<Option<Value>, String> {
    let Some(bytes) = decoded(headers, body)? else {
        return Ok(None);
    };
    serde_json::from_slice(&bytes)
        .map(Some)
        .map_err(|e| format!("the body is not JSON: {e}"))
}

/// Validates `instance` against the schema at `pointer` (`#/...`) of the document.
pub fn validate(pointer: &str, instance: &Value) -> Result<(), String> {
    let c = &*COMPILED;
    let idx = c
        .index
        .get(pointer)
        .ok_or_else(|| format!("openapi.yaml has no response schema at {pointer}"))?;
    let Err(e) = c.schemas.validate(instance, *idx) else {
        return Ok(());
    };
    let text: String = instance.to_string().chars().take(400).collect();
    Err(format!(
        "the body does not match {pointer}: {e}; body: {text}"
    ))
}

fn first_code_span(text: &str) -> Option<&str> {
    let start = text.find('`')? + 1;
    let len = text[start..].find('`')?;
    Some(&text[start..start + len])
}

/// Checks a CSV header line against a description's column pattern: literal columns, with
/// `<name> ...` (one or more columns) and `...` (any number) for the variable ones. The
/// literal columns before the first variable one must open the header; those after the last
/// one, when there is one, must close it. A pattern without variable columns names the
/// header's first columns.
pub fn csv_header_matches(pattern: &str, header: &str) -> Result<(), String> {
    let tokens: Vec<&str> = pattern.split(',').collect();
    let columns: Vec<&str> = header.split(',').collect();
    let variable = |t: &&str| t.contains('<') || *t == "...";
    let first = tokens.iter().position(variable).unwrap_or(tokens.len());
    let prefix = &tokens[..first];
    let suffix: &[&str] = match tokens.iter().rposition(variable) {
        Some(last) => &tokens[last + 1..],
        None => &[],
    };
    let short = columns.len() < prefix.len() + suffix.len();
    if short
        || columns[..prefix.len()] != *prefix
        || columns[columns.len() - suffix.len()..] != *suffix
    {
        return Err(format!(
            "`{header}` is not `{pattern}` (must start with {prefix:?} and end with {suffix:?})"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json_headers() -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::CONTENT_TYPE, "application/json".parse().unwrap());
        h
    }

    #[test]
    fn a_body_against_its_schema_passes_and_a_wrong_one_fails_naming_the_field() {
        let h = json_headers();
        assert_eq!(
            check("get", "/healthz", 200, &h, br#"{"status":"ok"}"#),
            Ok(())
        );
        let e = check("get", "/healthz", 200, &h, br#"{"status":"down"}"#).unwrap_err();
        assert!(e.contains("GET /healthz") && e.contains("/status"), "{e}");
        // A Problem body needs its fields, with their types; found through two `$ref`s.
        let mut p = HeaderMap::new();
        p.insert(
            header::CONTENT_TYPE,
            "application/problem+json".parse().unwrap(),
        );
        let e = check(
            "get",
            "/v1/jobs/7",
            404,
            &p,
            br#"{"type":"about:blank","title":"Not found","status":"404"}"#,
        )
        .unwrap_err();
        assert!(e.contains("/status") && e.contains("detail"), "{e}");
        // A nested schema: a job's id is an integer.
        let e = check("get", "/v1/jobs/7", 200, &h, br#"{"id":"seven"}"#).unwrap_err();
        assert!(e.contains("/v1/jobs/{id}"), "{e}");
    }

    #[test]
    fn an_undocumented_status_content_type_or_method_fails() {
        let h = json_headers();
        let e = check("get", "/healthz", 418, &h, b"{}").unwrap_err();
        assert!(e.contains("418 is not documented"), "{e}");
        let mut t = HeaderMap::new();
        t.insert(header::CONTENT_TYPE, "text/plain".parse().unwrap());
        let e = check("get", "/healthz", 200, &t, b"ok").unwrap_err();
        assert!(e.contains("text/plain is not documented"), "{e}");
        let e = check("put", "/v1/jobs", 200, &h, b"{}").unwrap_err();
        assert!(e.contains("must answer 405"), "{e}");
        let e = check("get", "/v1/nothing", 200, &h, b"{}").unwrap_err();
        assert!(e.contains("must answer 404"), "{e}");
        // 304 is documented without a body.
        let mut etag = HeaderMap::new();
        etag.insert(
            header::ETAG,
            "W/\"0123456789abcdef0123456789abcdef\"".parse().unwrap(),
        );
        let e = check("get", "/v1/jobs/1/samples", 304, &etag, b"x").unwrap_err();
        assert!(e.contains("without a body"), "{e}");
    }

    #[test]
    fn a_csv_header_is_held_to_the_described_columns() {
        let p = "sample_index,status,<parameter> [unit],...,<response> [unit],...,repeats,error";
        assert_eq!(
            csv_header_matches(p, "sample_index,status,k [N/m],a [m/s^2],repeats,error"),
            Ok(())
        );
        assert!(csv_header_matches(p, "sample_index,k [N/m],repeats,error").is_err());
        assert!(csv_header_matches(p, "sample_index,status,k [N/m],error,repeats").is_err());
        assert!(csv_header_matches(p, "sample_index,status").is_err());
        // Only literal columns: they open the header.
        assert_eq!(csv_header_matches("a,b", "a,b,c"), Ok(()));
        assert!(csv_header_matches("a,b", "b,a,c").is_err());
    }
}
