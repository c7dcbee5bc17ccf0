//! Middleware in front of every route: authentication (Bearer API keys), per-key rate
//! limiting, and security headers on every response.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Instant;

use axum::extract::{Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::{ApiError, AppState, blocking};
use crate::auth::hash_key;

/// Who is calling: a team, or anyone in open mode (no team defined, loopback only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Caller {
    /// Open mode.
    Open,
    /// A team by id.
    Team(i64),
}

impl Caller {
    /// The owning team id stored with jobs (`None` in open mode).
    pub fn team(self) -> Option<i64> {
        match self {
            Caller::Open => None,
            Caller::Team(id) => Some(id),
        }
    }
}

/// Token buckets per caller: `rate` tokens per second, up to `2 * rate`.
pub struct RateLimiter {
    rate_per_s: f64,
    buckets: Mutex<HashMap<i64, (f64, Instant)>>,
}

impl RateLimiter {
    /// A limiter allowing `rate_per_s` requests per second per caller.
    pub fn new(rate_per_s: f64) -> Self {
        Self {
            rate_per_s: rate_per_s.max(0.001),
            buckets: Mutex::new(HashMap::new()),
        }
    }

    /// Takes a token; `Err(seconds until the next one)` when there is none.
    pub fn take(&self, key: i64) -> Result<(), u64> {
        let burst = 2.0 * self.rate_per_s;
        let now = Instant::now();
        let mut b = self.buckets.lock().unwrap_or_else(|e| e.into_inner());
        let (tokens, last) = b.entry(key).or_insert((burst, now));
        *tokens = (*tokens + now.duration_since(*last).as_secs_f64() * self.rate_per_s).min(burst);
        *last = now;
        if *tokens >= 1.0 {
            *tokens -= 1.0;
            Ok(())
        } else {
            Err(((1.0 - *tokens) / self.rate_per_s).ceil().max(1.0) as u64)
        }
    }
}

/// Paths answered without a key: liveness and readiness probes.
const PUBLIC: &[&str] = &["/healthz", "/readyz"];

/// Resolves the caller, applies the rate limit and passes the request on with a [`Caller`].
pub async fn authenticate(State(st): State<AppState>, mut req: Request, next: Next) -> Response {
    if PUBLIC.contains(&req.uri().path()) {
        return next.run(req).await;
    }
    let caller = match resolve(&st, req.headers().get(header::AUTHORIZATION).cloned()).await {
        Ok(c) => c,
        Err(e) => return e.into_response(),
    };
    let bucket = caller.team().unwrap_or(0);
    if let Err(wait) = st.rate.take(bucket) {
        return ApiError::TooManyRequests {
            detail: format!(
                "more than {} requests per second for this key",
                st.rate.rate_per_s
            ),
            retry_after_s: wait,
        }
        .into_response();
    }
    req.extensions_mut().insert(caller);
    next.run(req).await
}

async fn resolve(st: &AppState, auth: Option<HeaderValue>) -> Result<Caller, ApiError> {
    let db = st.db.clone();
    match auth {
        Some(value) => {
            let key = value
                .to_str()
                .ok()
                .and_then(|v| v.strip_prefix("Bearer "))
                .map(str::trim)
                .filter(|k| !k.is_empty())
                .ok_or_else(|| {
                    ApiError::Unauthorized("the Authorization header must be 'Bearer <key>'".into())
                })?
                .to_string();
            let hash = hash_key(&key);
            match blocking(move || Ok(db.team_by_key_hash(&hash)?)).await? {
                Some(id) => Ok(Caller::Team(id)),
                None => Err(ApiError::Unauthorized("unknown or revoked API key".into())),
            }
        }
        None => {
            let open = st.open_mode_allowed && blocking(move || Ok(db.active_teams()?)).await? == 0;
            if open {
                Ok(Caller::Open)
            } else {
                Err(ApiError::Unauthorized("this server requires 'Authorization: Bearer <key>'; ask its operator for a team key".into()))
            }
        }
    }
}

/// Adds the security headers to every response (API responses are never framed, sniffed,
/// cached or embedded).
pub async fn security_headers(req: Request, next: Next) -> Response {
    let mut resp = next.run(req).await;
    let h = resp.headers_mut();
    for (name, value) in [
        ("x-content-type-options", "nosniff"),
        ("x-frame-options", "DENY"),
        ("referrer-policy", "no-referrer"),
        (
            "content-security-policy",
            "default-src 'none'; frame-ancestors 'none'",
        ),
        ("cross-origin-resource-policy", "same-origin"),
        ("cache-control", "no-store"),
    ] {
        h.entry(name).or_insert(HeaderValue::from_static(value));
    }
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bucket_allows_a_burst_of_twice_the_rate_then_refuses() {
        let r = RateLimiter::new(5.0);
        for _ in 0..10 {
            assert!(r.take(1).is_ok());
        }
        assert!(r.take(1).is_err());
        // Another key has its own bucket.
        assert!(r.take(2).is_ok());
    }
}
