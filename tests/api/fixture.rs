//! A database written by the release before issue 16 opens with the current code and serves
//! the same bodies (additions allowed). The fixture and its bodies are described in
//! `tests/fixtures/v0-sprung/README.md`.

use std::path::Path;

use serde_json::Value;

use crate::helpers::spawn_on;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");

/// Every part of `old` is in `new` with the same value: objects may gain keys, arrays keep
/// their length and order. Returns the first difference as a JSON pointer and why.
fn contains(old: &Value, new: &Value, at: &str) -> Result<(), String> {
    match (old, new) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                let here = format!("{at}/{k}");
                let Some(w) = b.get(k) else {
                    return Err(format!("{here}: missing"));
                };
                contains(v, w, &here)?;
            }
            Ok(())
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Err(format!("{at}: {} items, was {}", b.len(), a.len()));
            }
            for (i, (v, w)) in a.iter().zip(b).enumerate() {
                contains(v, w, &format!("{at}/{i}"))?;
            }
            Ok(())
        }
        (a, b) if a == b => Ok(()),
        (a, b) => Err(format!("{at}: {b}, was {a}")),
    }
}

/// Every column of the old CSV is in the new one, with the same cells.
fn csv_contains(old: &str, new: &str) -> Result<(), String> {
    // The fixture's cells hold no quoted commas (names, numbers and a short reason).
    let table = |s: &str| -> Vec<Vec<String>> {
        s.lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let (a, b) = (table(old), table(new));
    if a.len() != b.len() {
        return Err(format!("{} lines, was {}", b.len(), a.len()));
    }
    for (i, h) in a[0].iter().enumerate() {
        let j = b[0]
            .iter()
            .position(|x| x == h)
            .ok_or(format!("column {h} missing"))?;
        for (k, (ra, rb)) in a.iter().zip(&b).enumerate().skip(1) {
            if ra.get(i) != rb.get(j) {
                return Err(format!(
                    "line {k}, column {h}: {:?}, was {:?}",
                    rb.get(j),
                    ra.get(i)
                ));
            }
        }
    }
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_database_of_the_previous_release_serves_the_same_bodies() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("v0.db");
    std::fs::copy(Path::new(FIXTURES).join("v0-sprung.db"), &db).unwrap();
    let app = spawn_on(db.clone()).await;
    let bodies = Path::new(FIXTURES).join("v0-sprung");
    let mut checked = 0;
    let mut files: Vec<_> = std::fs::read_dir(&bodies)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    files.sort();
    for name in files {
        // job-2-samples.csv -> /v1/jobs/2/samples?format=csv; jobs.json -> /v1/jobs
        let (stem, csv) = match (name.strip_suffix(".json"), name.strip_suffix(".csv")) {
            (Some(s), _) => (s, false),
            (_, Some(s)) => (s, true),
            _ => continue,
        };
        let mut path = match stem.strip_prefix("job-") {
            Some(rest) => format!("/v1/jobs/{}", rest.replacen('-', "/", 1)),
            None => "/v1/jobs".to_string(),
        };
        if csv {
            path.push_str("?format=csv");
        }
        let r = app.client.get(app.url(&path)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 200, "{path}");
        let new = r.text().await.unwrap();
        let old = std::fs::read_to_string(bodies.join(&name)).unwrap();
        if csv {
            csv_contains(&old, &new).unwrap_or_else(|e| panic!("{path}: {e}"));
        } else {
            let old: Value = serde_json::from_str(&old).unwrap();
            let new: Value = serde_json::from_str(&new).unwrap();
            contains(&old, &new, "").unwrap_or_else(|e| panic!("{path}: {e}"));
        }
        checked += 1;
    }
    assert_eq!(checked, 29, "bodies checked");
    app.stop().await;
    // Opening it changed nothing sprung's own check would notice.
    let report = sprung::store::Db::open(&db).unwrap().check().unwrap();
    assert!(report.is_clean(), "{report:?}");
    assert_eq!(report.counts, (4, 52, 262));
}

#[test]
fn the_containment_check_refuses_a_changed_or_missing_value() {
    let old = serde_json::json!({"a": [1, {"b": 2}], "c": "x"});
    assert!(
        contains(
            &old,
            &serde_json::json!({"a": [1, {"b": 2, "n": 0}], "c": "x", "d": 1}),
            ""
        )
        .is_ok()
    );
    assert_eq!(
        contains(&old, &serde_json::json!({"a": [1, {"b": 3}], "c": "x"}), ""),
        Err("/a/1/b: 3, was 2".into())
    );
    assert!(contains(&old, &serde_json::json!({"a": [1], "c": "x"}), "").is_err());
    assert!(contains(&old, &serde_json::json!({"a": [1, {"b": 2}]}), "").is_err());
    assert!(csv_contains("h,k\n1,2\n", "h,n,k\n1,9,2\n").is_ok());
    assert!(csv_contains("h,k\n1,2\n", "h,k\n1,3\n").is_err());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stored_results_are_served_as_stored_with_a_weak_etag_and_304_when_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("v0.db");
    std::fs::copy(Path::new(FIXTURES).join("v0-sprung.db"), &db).unwrap();
    let app = spawn_on(db.clone()).await;
    for part in ["pareto", "recommendations", "surrogates", "samples"] {
        let path = format!("/v1/jobs/1/{part}");
        let r = app.client.get(app.url(&path)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 200, "{path}");
        let tag = r.headers()["etag"].to_str().unwrap().to_string();
        assert!(tag.starts_with("W/\"") && tag.len() == 36, "{path}: {tag}");
        assert_eq!(r.headers()["cache-control"], "private, no-cache");
        let body = r.bytes().await.unwrap();
        if part != "samples" {
            // The stored text itself, not a parse and re-serialisation of it (which is not
            // always exact: the previous release served 0.9871672623267717 for a stored
            // 0.9871672623267715, serde_json's default float parsing being off by one ulp).
            let conn = rusqlite::Connection::open(&db).unwrap();
            let (table, order) = match part {
                "pareto" => ("fronts", "id"),
                "recommendations" => ("recommendations", "ratio_handling, id"),
                _ => ("surrogates", "id"),
            };
            let rows: Vec<String> = conn
                .prepare(&format!(
                    "SELECT body_json FROM {table} WHERE job_id = 1 ORDER BY {order}"
                ))
                .unwrap()
                .query_map([], |r| r.get(0))
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap();
            let expected = if part == "pareto" {
                format!("{{\"job_id\":1,{}", &rows[0][1..])
            } else {
                format!("{{\"job_id\":1,\"{part}\":[{}]}}", rows.join(","))
            };
            assert!(
                body[..] == *expected.as_bytes(),
                "{path} is not the stored text"
            );
        }
        for (inm, status) in [
            (tag.clone(), 304),
            (tag.trim_start_matches("W/").to_string(), 304),
            (format!("\"other\", {tag}"), 304),
            ("W/\"other\"".to_string(), 200),
        ] {
            let r = app
                .client
                .get(app.url(&path))
                .header("if-none-match", &inm)
                .send()
                .await
                .unwrap();
            assert_eq!(r.status().as_u16(), status, "{path} If-None-Match: {inm}");
            assert_eq!(r.headers()["etag"].to_str().unwrap(), tag);
            let b = r.bytes().await.unwrap();
            assert_eq!(b.is_empty(), status == 304, "{path}");
        }
    }
    // Compressed when asked, under the same (weak) tag.
    let plain = app
        .client
        .get(app.url("/v1/jobs/1/pareto"))
        .send()
        .await
        .unwrap();
    let gz = app
        .client
        .get(app.url("/v1/jobs/1/pareto"))
        .header("accept-encoding", "gzip")
        .send()
        .await
        .unwrap();
    assert_eq!(gz.headers()["content-encoding"], "gzip");
    assert_eq!(gz.headers()["etag"], plain.headers()["etag"]);
    let br = app
        .client
        .get(app.url("/v1/jobs/1/pareto"))
        .header("accept-encoding", "br")
        .send()
        .await
        .unwrap();
    assert_eq!(br.headers()["content-encoding"], "br");
    assert_eq!(br.headers()["etag"], plain.headers()["etag"]);
    let (plain_len, gz_len) = (
        plain.bytes().await.unwrap().len(),
        gz.bytes().await.unwrap().len(),
    );
    assert!(gz_len * 3 < plain_len, "gzip {gz_len} of {plain_len} bytes");
    // Another job's result has another tag.
    let a = app
        .client
        .get(app.url("/v1/jobs/1/pareto"))
        .send()
        .await
        .unwrap();
    let b = app
        .client
        .get(app.url("/v1/jobs/2/pareto"))
        .send()
        .await
        .unwrap();
    assert_ne!(a.headers()["etag"], b.headers()["etag"]);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_served_result_changes_as_soon_as_the_store_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("v0.db");
    std::fs::copy(Path::new(FIXTURES).join("v0-sprung.db"), &db).unwrap();
    let app = spawn_on(db).await;
    let path = "/v1/jobs/1/recommendations";
    let get = || async {
        let r = app.client.get(app.url(path)).send().await.unwrap();
        let tag = r.headers()["etag"].to_str().unwrap().to_string();
        let v: Value = r.json().await.unwrap();
        (tag, v["recommendations"].as_array().unwrap().len())
    };
    let (first, n) = get().await;
    assert_eq!(n, 9);
    assert_eq!(
        get().await,
        (first.clone(), 9),
        "unchanged while nothing is written"
    );
    // A new ratio is computed and stored: the next plain read must include it.
    let r = app
        .client
        .get(app.url(&format!("{path}?ratios=0.55:0.45")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    let (second, n) = get().await;
    assert_eq!(n, 10);
    assert_ne!(second, first);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn samples_list_their_setting_in_the_shape_of_recommendations() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("v0.db");
    std::fs::copy(Path::new(FIXTURES).join("v0-sprung.db"), &db).unwrap();
    let app = spawn_on(db).await;
    for job in 1..=4 {
        let (_, samples) = app.get(&format!("/v1/jobs/{job}/samples")).await;
        let (_, recs) = app.get(&format!("/v1/jobs/{job}/recommendations")).await;
        let names = |list: &Value| -> Vec<(String, String)> {
            list.as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    (
                        p["name"].as_str().unwrap().into(),
                        p["unit"].as_str().unwrap().into(),
                    )
                })
                .collect()
        };
        let rec_names = names(&recs["recommendations"][0]["parameters"]);
        for s in samples["samples"].as_array().unwrap() {
            let list = &s["parameters"];
            assert_eq!(
                names(list),
                rec_names,
                "job {job}: names and units in the same order"
            );
            for p in list.as_array().unwrap() {
                assert_eq!(
                    p["value"],
                    s["params"][p["name"].as_str().unwrap()],
                    "job {job}"
                );
            }
            assert_eq!(
                list.as_array().unwrap().len(),
                s["params"].as_object().unwrap().len()
            );
        }
    }
    app.stop().await;
}

/// A stored job whose request no longer reads (here: an option this sprung does not know,
/// written into the fixture's rows) is never run or served with other settings: the requests
/// that need its settings get a 409 naming the job and the field, the runner fails a queued
/// one with that reason, and everything stored stays served.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stored_job_that_does_not_read_fails_naming_the_job_and_the_field_and_keeps_its_data() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("v0.db");
    std::fs::copy(Path::new(FIXTURES).join("v0-sprung.db"), &db).unwrap();
    {
        let conn = rusqlite::Connection::open(&db).unwrap();
        conn.execute(
            "UPDATE jobs SET request_json = json_set(request_json, '$.noise', 'white') WHERE id = 3",
            [],
        )
        .unwrap();
        // Job 4 waits in the queue, so the runner takes it up at start-up.
        conn.execute(
            "UPDATE jobs SET request_json = json_set(request_json, '$.kernel', 'cubic'), status = 'queued' WHERE id = 4",
            [],
        )
        .unwrap();
    }
    let app = spawn_on(db.clone()).await;
    let stored_samples = |job: i64| -> usize {
        let text = std::fs::read_to_string(
            Path::new(FIXTURES).join(format!("v0-sprung/job-{job}-samples.json")),
        )
        .unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        v["samples"].as_array().unwrap().len()
    };
    let reason = "job 3's stored request cannot be read by this sprung: noise: 'white' is not one of: fixed, estimated";
    let (s, v) = app.get("/v1/jobs/3/recommendations?ratios=0.3:0.7").await;
    assert_eq!((s, v["detail"].as_str()), (409, Some(reason)), "{v}");
    let (s, v) = app
        .post_json(
            "/v1/jobs/3/extend",
            &serde_json::json!({"samples": 1, "method": "space_filling"}),
        )
        .await;
    assert_eq!((s, v["detail"].as_str()), (409, Some(reason)), "{v}");
    // What is stored is still served: the job as stored, its samples and its results.
    let (s, job) = app.get("/v1/jobs/3").await;
    assert_eq!((s, job["request"]["noise"].as_str()), (200, Some("white")));
    assert_eq!(job["request_error"], reason, "{job}");
    // Its samples CSV keeps the response columns: those its JSON samples carry.
    let r = app
        .client
        .get(app.url("/v1/jobs/3/samples?format=csv"))
        .send()
        .await
        .unwrap();
    let csv = r.text().await.unwrap();
    let (_, samples_json) = app.get("/v1/jobs/3/samples").await;
    let done = samples_json["samples"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["status"] == "done")
        .unwrap();
    for resp in done["responses"].as_array().unwrap() {
        let column = format!(
            "{} [{}]",
            resp["name"].as_str().unwrap(),
            resp["unit"].as_str().unwrap()
        );
        assert!(
            csv.lines().next().unwrap().split(',').any(|c| c == column),
            "{column}: {csv}"
        );
    }
    assert_eq!(job["status"], "done");
    let (s, samples) = app.get("/v1/jobs/3/samples").await;
    assert_eq!(s, 200);
    assert_eq!(
        samples["samples"].as_array().map(Vec::len),
        Some(stored_samples(3))
    );
    assert_eq!(app.get("/v1/jobs/3/recommendations").await.0, 200);

    let job = app.wait_done(4, std::time::Duration::from_secs(30)).await;
    assert_eq!(job["status"], "failed", "{job}");
    assert_eq!(
        job["error"],
        "job 4's stored request cannot be read by this sprung: kernel: 'cubic' is not one of: auto, matern52, matern32, se, matern52_product, matern32_product"
    );
    let (s, samples) = app.get("/v1/jobs/4/samples").await;
    assert_eq!(s, 200);
    assert_eq!(
        samples["samples"].as_array().map(Vec::len),
        Some(stored_samples(4)),
        "{samples}"
    );
    app.stop().await;
}
