//! Entity tags and conditional GETs for JSON bodies (RFC 9110 §8.8.3 and §13.1.2).
//!
//! The tag is the first 128 bits of the body's SHA-256, computed as it is served (SHA-NI makes
//! that about 25 µs for the largest stored front, 45 KB), so it changes exactly when the bytes
//! do and needs no stored column. It is weak (`W/"…"`) because the compression layer sends
//! gzip bytes under the same tag, and a strong tag promises byte-identical representations.

use std::fmt::Write;

use axum::body::Bytes;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};

/// Clients may store these bodies and must revalidate them (If-None-Match) before each use;
/// `private` keeps shared caches out, since a body belongs to one team.
const REVALIDATE: &str = "private, no-cache";

/// The weak entity tag of a body.
pub fn etag_of(body: &[u8]) -> String {
    let digest = Sha256::digest(body);
    let mut tag = String::with_capacity(36);
    tag.push_str("W/\"");
    for b in &digest[..16] {
        write!(tag, "{b:02x}").expect("writing to a String");
    }
    tag.push('"');
    tag
}

/// Whether `If-None-Match` matches `tag` by the weak comparison (RFC 9110 §13.1.2: `*`, or any
/// listed tag with the same opaque part, weak or not).
pub fn none_match(headers: &HeaderMap, tag: &str) -> bool {
    let opaque = |t: &str| t.trim().trim_start_matches("W/").to_string();
    let ours = opaque(tag);
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|t| t.trim() == "*" || opaque(t) == ours)
}

/// A JSON body with its tag, or `304 Not Modified` when the client holds it already.
pub fn json_with_etag(headers: &HeaderMap, body: Vec<u8>) -> Response {
    tagged(headers, HeaderValue::from_static("application/json"), body)
}

/// A body of `content_type` with its tag, or `304 Not Modified` when the client holds it.
pub fn tagged(headers: &HeaderMap, content_type: HeaderValue, body: Vec<u8>) -> Response {
    let tag = HeaderValue::from_str(&etag_of(&body)).expect("hex in quotes");
    tagged_as(headers, content_type, tag, Bytes::from(body))
}

/// [`tagged`] with the tag computed already.
pub fn tagged_as(
    headers: &HeaderMap,
    content_type: HeaderValue,
    tag_value: HeaderValue,
    body: Bytes,
) -> Response {
    let tag = tag_value.to_str().expect("ascii tag");
    let cache = HeaderValue::from_static(REVALIDATE);
    if none_match(headers, tag) {
        return (
            StatusCode::NOT_MODIFIED,
            [(header::ETAG, tag_value), (header::CACHE_CONTROL, cache)],
        )
            .into_response();
    }
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::ETAG, tag_value),
            (header::CACHE_CONTROL, cache),
        ],
        body,
    )
        .into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inm(v: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::IF_NONE_MATCH, HeaderValue::from_str(v).unwrap());
        h
    }

    #[test]
    fn the_tag_is_weak_and_the_first_half_of_the_sha256() {
        // SHA-256("abc") = ba7816bf 8f01cfea 414140de 5dae2223 b00361a3 96177a9c b410ff61 f20015ad
        // (FIPS 180-2, appendix B.1).
        assert_eq!(etag_of(b"abc"), "W/\"ba7816bf8f01cfea414140de5dae2223\"");
    }

    #[test]
    fn if_none_match_compares_weakly_and_accepts_lists_and_a_star() {
        let tag = etag_of(b"{}");
        let opaque = tag.trim_start_matches("W/");
        assert!(none_match(&inm(&tag), &tag));
        assert!(
            none_match(&inm(opaque), &tag),
            "a strong tag matches weakly"
        );
        assert!(none_match(&inm(&format!("\"x\", {tag}")), &tag));
        assert!(none_match(&inm("*"), &tag));
        assert!(!none_match(&inm("W/\"x\""), &tag));
        assert!(!none_match(&HeaderMap::new(), &tag));
    }

    #[test]
    fn a_matching_tag_gets_304_without_a_body_and_another_gets_the_body() {
        let body = b"{\"a\":1}".to_vec();
        let tag = etag_of(&body);
        let r = json_with_etag(&inm(&tag), body.clone());
        assert_eq!(r.status(), StatusCode::NOT_MODIFIED);
        assert_eq!(r.headers()[header::ETAG], tag.as_str());
        let r = json_with_etag(&inm("W/\"old\""), body);
        assert_eq!(r.status(), StatusCode::OK);
        assert_eq!(r.headers()[header::CONTENT_TYPE], "application/json");
        assert_eq!(r.headers()[header::CACHE_CONTROL], REVALIDATE);
    }
}
