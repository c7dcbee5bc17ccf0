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
