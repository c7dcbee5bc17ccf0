//! The browser interface: the pages and their assets (`ui/`), embedded in the binary.
//!
//! Every page route answers the same `index.html` (the script draws the page the URL names,
//! so a URL can be sent to a colleague); assets live under `/assets/{version}/`, where the
//! version is a digest of all of them, so they can be cached for a year and a new build is
//! fetched at once. Pages and assets need no key: the page asks for one when the API
//! answers 401. The pages read only the documented `/v1` API.

use std::io::Write;
use std::sync::OnceLock;

use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use sha2::{Digest, Sha256};

use super::{ApiError, AppState};

/// One embedded file of `ui/`.
struct Asset {
    path: &'static str,
    mime: &'static str,
    bytes: &'static [u8],
}

macro_rules! assets {
    ($($path:literal => $mime:expr),* $(,)?) => {
        &[$(Asset {
            path: $path,
            mime: $mime,
            bytes: include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/ui/", $path)),
        }),*]
    };
}

const JS: &str = "text/javascript; charset=utf-8";

/// Every served file of `ui/` (a test checks that none is missing from this list).
const ASSETS: &[Asset] = assets! {
    "app.css" => "text/css; charset=utf-8",
    "icon.svg" => "image/svg+xml",
    "js/main.js" => JS,
    "js/api.js" => JS,
    "js/dom.js" => JS,
    "js/format.js" => JS,
    "js/plots.js" => JS,
    "js/pages/jobs.js" => JS,
    "js/pages/models.js" => JS,
    "js/pages/new.js" => JS,
    "js/pages/job.js" => JS,
    "js/pages/external.js" => JS,
    "vendor/plotly-basic.min.js" => JS,
    "vendor/LICENSE-plotly.txt" => "text/plain; charset=utf-8",
};

const INDEX: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/ui/index.html"));

/// The pages' Content-Security-Policy: scripts only from this server (no inline script, no
/// `eval`), API calls only to it, images only its own or made in the page (plot downloads).
/// Styles may be inline: the plotting library injects its stylesheet from its script (a
/// style cannot run code; scripts stay locked to files of this server).
pub const UI_CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; \
    img-src 'self' data: blob:; connect-src 'self'; font-src 'self'; base-uri 'none'; \
    form-action 'none'; frame-ancestors 'none'";

/// An asset ready to serve: identity and gzip bodies with their tags.
struct Prepared {
    asset: &'static Asset,
    gzip: Vec<u8>,
    etag: String,
}

struct Bundle {
    version: String,
    index: String,
    index_etag: String,
    assets: Vec<Prepared>,
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(bytes).expect("writing to memory");
    e.finish().expect("writing to memory")
}

/// Built once, on the first request: the version digest and the compressed bodies.
fn bundle() -> &'static Bundle {
    static B: OnceLock<Bundle> = OnceLock::new();
    B.get_or_init(|| {
        let mut all = Sha256::new();
        let assets: Vec<Prepared> = ASSETS
            .iter()
            .map(|a| {
                let d = Sha256::digest(a.bytes);
                all.update(a.path.as_bytes());
                all.update(d);
                Prepared {
                    asset: a,
                    gzip: gzip(a.bytes),
                    etag: hex(&d[..12]),
                }
            })
            .collect();
        all.update(INDEX.as_bytes());
        let version = hex(&all.finalize()[..8]);
        let index = INDEX.replace("%BASE%", &format!("/assets/{version}"));
        let index_etag = hex(&Sha256::digest(index.as_bytes())[..12]);
        Bundle {
            version,
            index,
            index_etag,
            assets,
        }
    })
}

/// The current asset prefix, e.g. `/assets/0123abcd`.
pub fn asset_base() -> String {
    format!("/assets/{}", bundle().version)
}

/// The page routes and the assets. They are mounted outside authentication.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/", get(page))
        .route("/models", get(page))
        .route("/models/{name}", get(page))
        .route("/new", get(page))
        .route("/jobs/{id}", get(page))
        .route("/assets/{version}/{*path}", get(asset))
}

fn accepts_gzip(headers: &HeaderMap) -> bool {
    headers
        .get_all(header::ACCEPT_ENCODING)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|part| {
            let mut it = part.split(';');
            let coding = it.next().unwrap_or("").trim();
            let refused = it.any(|p| {
                p.trim()
                    .strip_prefix("q=")
                    .and_then(|q| q.trim().parse::<f64>().ok())
                    == Some(0.0)
            });
            (coding == "gzip" || coding == "*") && !refused
        })
}

fn matches(headers: &HeaderMap, etag: &str) -> bool {
    headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| {
            v.split(',').any(|t| {
                let t = t.trim();
                t == "*" || t.trim_start_matches("W/") == etag
            })
        })
}

fn common(h: &mut HeaderMap) {
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(UI_CSP),
    );
    h.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
}

/// Any page: the shell that draws the page its URL names.
async fn page(headers: HeaderMap) -> Response {
    let b = bundle();
    let etag = format!("\"{}\"", b.index_etag);
    let mut resp = if matches(&headers, &etag) {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        (
            [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
            b.index.clone(),
        )
            .into_response()
    };
    let h = resp.headers_mut();
    common(h);
    // The page names the current assets: always revalidated (cheap, by its tag).
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    if let Ok(v) = HeaderValue::from_str(&etag) {
        h.insert(header::ETAG, v);
    }
    resp
}

/// An asset: gzip when the browser takes it, cached for a year under the current version.
async fn asset(Path((version, path)): Path<(String, String)>, headers: HeaderMap) -> Response {
    let b = bundle();
    let Some(p) = b.assets.iter().find(|p| p.asset.path == path) else {
        return ApiError::NotFound(format!("no asset '{path}'")).into_response();
    };
    let gz = accepts_gzip(&headers);
    let etag = format!("\"{}{}\"", p.etag, if gz { "-gz" } else { "" });
    let mut resp = if matches(&headers, &etag) {
        StatusCode::NOT_MODIFIED.into_response()
    } else if gz {
        (
            [
                (header::CONTENT_TYPE, p.asset.mime),
                (header::CONTENT_ENCODING, "gzip"),
            ],
            p.gzip.clone(),
        )
            .into_response()
    } else {
        ([(header::CONTENT_TYPE, p.asset.mime)], p.asset.bytes).into_response()
    };
    let h = resp.headers_mut();
    common(h);
    // An old page asking for an old version gets today's file, not to be kept.
    h.insert(
        header::CACHE_CONTROL,
        HeaderValue::from_static(if version == b.version {
            "public, max-age=31536000, immutable"
        } else {
            "no-cache"
        }),
    );
    if let Ok(v) = HeaderValue::from_str(&etag) {
        h.insert(header::ETAG, v);
    }
    resp
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn files(dir: &std::path::Path, base: &std::path::Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p
                .strip_prefix(base)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            if p.is_dir() {
                // The vendored library's rebuild recipe is not served.
                if rel != "vendor-build" {
                    files(&p, base, out);
                }
            } else if rel != "index.html" {
                out.push(rel);
            }
        }
    }

    #[test]
    fn every_file_of_ui_is_embedded_and_every_embedded_file_exists() {
        let base = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/ui"));
        let mut found = Vec::new();
        files(base, base, &mut found);
        for f in &found {
            assert!(
                ASSETS.iter().any(|a| a.path == f),
                "ui/{f} is not in ASSETS (src/http/ui.rs)"
            );
        }
        assert_eq!(found.len(), ASSETS.len(), "{found:?}");
    }

    #[test]
    fn the_page_names_only_embedded_assets_under_the_current_version() {
        let b = bundle();
        let base = asset_base();
        let mut rest = b.index.as_str();
        let mut n = 0;
        let prefix = format!("{base}/");
        while let Some(i) = rest.find(&prefix) {
            let tail = &rest[i + prefix.len()..];
            let end = tail.find('"').unwrap();
            let path = &tail[..end];
            assert!(ASSETS.iter().any(|a| a.path == path), "{path}");
            rest = &tail[end..];
            n += 1;
        }
        assert!(n >= 3, "index.html names {n} assets");
        assert!(!b.index.contains("%BASE%"));
        // No inline script: every <script> has a src.
        assert_eq!(
            b.index.matches("<script").count(),
            b.index.matches("<script type=\"module\" src=").count()
                + b.index.matches("<script src=").count()
        );
    }

    #[test]
    fn gzip_bodies_decompress_to_the_files() {
        for p in &bundle().assets {
            let mut out = Vec::new();
            flate2::read::GzDecoder::new(&p.gzip[..])
                .read_to_end(&mut out)
                .unwrap();
            assert_eq!(out, p.asset.bytes, "{}", p.asset.path);
        }
    }

    #[test]
    fn gzip_is_taken_unless_refused() {
        let h = |v: &str| {
            let mut m = HeaderMap::new();
            m.insert(header::ACCEPT_ENCODING, HeaderValue::from_str(v).unwrap());
            m
        };
        assert!(accepts_gzip(&h("gzip, deflate, br")));
        assert!(accepts_gzip(&h("br;q=1.0, gzip;q=0.8")));
        assert!(!accepts_gzip(&h("gzip;q=0")));
        assert!(!accepts_gzip(&h("br")));
        assert!(!accepts_gzip(&HeaderMap::new()));
    }

    #[test]
    fn our_scripts_use_no_eval_and_write_no_html() {
        for a in ASSETS.iter().filter(|a| a.path.starts_with("js/")) {
            let s = std::str::from_utf8(a.bytes).unwrap();
            for bad in [
                "eval(",
                "new Function",
                "innerHTML",
                "outerHTML",
                "insertAdjacentHTML",
                "document.write",
            ] {
                assert!(!s.contains(bad), "ui/{} uses {bad}", a.path);
            }
        }
    }
}
