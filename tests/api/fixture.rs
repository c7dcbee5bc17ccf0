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
