//! The browser interface as HTTP sees it: every page route answers the shell with its own CSP,
//! assets are versioned, cached, gzip-compressed and revalidated, and none needs a key.

use crate::helpers::spawn_app;

#[tokio::test]
async fn pages_and_assets_are_served_without_a_key_with_their_csp_caching_and_gzip() {
    let (app, _dir) = spawn_app().await;
    let c = reqwest::Client::new();
    // A team exists: the API needs a key, the pages do not (they ask for one on a 401).
    let (ok, _, _) = crate::helpers::run_cli(&[
        "team",
        "--db",
        app.db_path.to_str().unwrap(),
        "add",
        "alpha",
    ]);
    assert!(ok);
    assert_eq!(
        c.get(app.url("/v1/jobs")).send().await.unwrap().status(),
        401
    );
    let mut asset = String::new();
    for path in [
        "/",
        "/models",
        "/models/ev-cornering",
        "/new?model=ev-cornering",
        "/jobs/7",
    ] {
        let r = c.get(app.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
        let h = r.headers().clone();
        assert!(h["content-type"].to_str().unwrap().starts_with("text/html"));
        let csp = h["content-security-policy"].to_str().unwrap();
        assert!(csp.contains("script-src 'self';"), "{csp}");
        assert!(!csp.contains("unsafe-eval"));
        assert_eq!(h["cache-control"], "no-cache");
        let body = r.text().await.unwrap();
        let start = body.find("/assets/").unwrap();
        let end = start + body[start..].find('"').unwrap();
        asset = body[start..end].to_string();
        assert!(asset.ends_with(".svg") || asset.ends_with(".css") || asset.ends_with(".js"));
    }
    let base = &asset[..asset.rfind('/').unwrap()];
    let js = format!("{base}/js/main.js");
    // Identity, then gzip; each with its own strong tag, immutable for a year.
    let plain = c
        .get(app.url(&js))
        .header("accept-encoding", "identity")
        .send()
        .await
        .unwrap();
    assert_eq!(plain.status(), 200);
    assert!(plain.headers().get("content-encoding").is_none());
    assert_eq!(
        plain.headers()["cache-control"],
        "public, max-age=31536000, immutable"
    );
    let tag = plain.headers()["etag"].to_str().unwrap().to_string();
    let text = plain.text().await.unwrap();
    assert!(text.contains("import"));
    let gz = c
        .get(app.url(&js))
        .header("accept-encoding", "gzip")
        .send()
        .await
        .unwrap();
    assert_eq!(gz.headers()["content-encoding"], "gzip");
    assert_ne!(gz.headers()["etag"].to_str().unwrap(), tag);
    assert!(gz.bytes().await.unwrap().len() < text.len());
    let again = c
        .get(app.url(&js))
        .header("accept-encoding", "identity")
        .header("if-none-match", &tag)
        .send()
        .await
        .unwrap();
    assert_eq!(again.status(), 304);
    // An unknown asset is a problem+json 404; an old version is served but not kept.
    let missing = c
        .get(app.url(&format!("{base}/nope.js")))
        .send()
        .await
        .unwrap();
    assert_eq!(missing.status(), 404);
    assert_eq!(
        missing.headers()["content-type"],
        "application/problem+json"
    );
    let old = c
        .get(app.url("/assets/0000000000000000/js/main.js"))
        .send()
        .await
        .unwrap();
    assert_eq!(old.status(), 200);
    assert_eq!(old.headers()["cache-control"], "no-cache");
    app.stop().await;
}
