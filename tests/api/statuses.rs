//! The statuses each handler answers itself (what its operation lists with `problems`: 409,
//! 415, 500, 503, 507; those that follow from what it takes are the generator's) are held to
//! tests that answer them. [`ANSWERED_BY`] names, for every listed (operation, status), the
//! integration test whose server answers that status on that operation, or says why no test
//! makes it. When a test named there stops its server, [`check`] fails it unless that server
//! answered each of its statuses on the operation's route (the contract layer records what
//! every server answers); [`every_listed_status_is_in_the_table`] fails when the table and
//! the operations disagree, or a named test does not exist.
//!
//! Why a table of evidence rather than a list read by the handlers: a handler's statuses come
//! from the errors of everything it calls (`ApiError::from` a store or runner error), which no
//! table the handler reads could bound; a test that makes the status is what shows that the
//! handler can answer it, and the contract layer already shows that it answers no other.

use std::collections::{BTreeSet, HashMap};
use std::sync::{LazyLock, Mutex};

use serde_json::json;

use crate::contract::{Answered, Routes};
use crate::helpers::{TestApp, spawn_with};

/// What shows that an operation's handler answers a status it lists.
pub enum Evidence {
    /// The integration test (`module::function`) whose server answers it.
    Test(&'static str),
    /// No test makes it; why, and what the status follows from.
    Untested(&'static str),
}

use Evidence::{Test, Untested};

const BAD_RESULTS: Evidence = Test("external::bad_results_get_a_clear_4xx_and_store_nothing");
const BROKEN_DB: Evidence =
    Test("statuses::a_database_without_its_jobs_table_answers_500_wherever_it_is_listed");
/// 503: `StoreError::is_storage` (read-only, I/O failure, busy or locked past the 10 s busy
/// timeout). The tests run as root, which a read-only file does not stop, and a lock held
/// past the timeout would cost CI 10 s per route.
const UNAVAILABLE: Evidence = Untested(
    "503 follows from a write failing for the storage's sake (StoreError::is_storage); no test \
     makes one: root ignores a read-only file and a lock takes the 10 s busy timeout per route",
);
/// 507 beyond job creation: writes that need a new page of a database at its size limit.
const FULL: Evidence = Untested(
    "507 follows from a write needing a page of a full database (StoreError::is_full); only \
     creating a job is tested (access.rs), the others' writes may fit in freed pages",
);

/// Every (operation id, status) that an operation lists, and its evidence.
pub const ANSWERED_BY: &[(&str, u16, Evidence)] = &[
    ("listJobs", 500, BROKEN_DB),
    ("createJob", 500, BROKEN_DB),
    ("createJob", 503, UNAVAILABLE),
    (
        "createJob",
        507,
        Test("access::a_full_database_gives_507_keeps_reads_working_and_recovers_cleanly"),
    ),
    ("getJob", 500, BROKEN_DB),
    ("deleteJob", 409, BAD_RESULTS),
    ("deleteJob", 500, BROKEN_DB),
    ("deleteJob", 503, UNAVAILABLE),
    ("deleteJob", 507, FULL),
    (
        "cancelJob",
        409,
        Test("errors::unknown_ids_are_404_and_unfinished_results_are_409"),
    ),
    ("cancelJob", 500, BROKEN_DB),
    ("cancelJob", 503, UNAVAILABLE),
    ("cancelJob", 507, FULL),
    (
        "extendJob",
        409,
        Test("extend::a_built_in_job_is_not_extended_while_it_is_evaluated_or_after_a_cancel"),
    ),
    ("extendJob", 500, BROKEN_DB),
    ("extendJob", 503, UNAVAILABLE),
    ("extendJob", 507, FULL),
    ("listExtensions", 500, BROKEN_DB),
    ("listSamples", 500, BROKEN_DB),
    ("postSampleResponses", 409, BAD_RESULTS),
    ("postSampleResponses", 415, BAD_RESULTS),
    ("postSampleResponses", 500, BROKEN_DB),
    ("postSampleResponses", 503, UNAVAILABLE),
    ("postSampleResponses", 507, FULL),
    ("failSample", 409, BAD_RESULTS),
    ("failSample", 415, BAD_RESULTS),
    ("failSample", 500, BROKEN_DB),
    ("failSample", 503, UNAVAILABLE),
    ("failSample", 507, FULL),
    ("postResponses", 409, BAD_RESULTS),
    ("postResponses", 415, BAD_RESULTS),
    ("postResponses", 500, BROKEN_DB),
    ("postResponses", 503, UNAVAILABLE),
    ("postResponses", 507, FULL),
    (
        "listSurrogates",
        409,
        Test("errors::unknown_ids_are_404_and_unfinished_results_are_409"),
    ),
    ("listSurrogates", 500, BROKEN_DB),
    (
        "listRecommendations",
        409,
        Test("errors::unknown_ids_are_404_and_unfinished_results_are_409"),
    ),
    ("listRecommendations", 500, BROKEN_DB),
    ("listRecommendations", 503, UNAVAILABLE),
    ("listRecommendations", 507, FULL),
    (
        "getPareto",
        409,
        Test("errors::unknown_ids_are_404_and_unfinished_results_are_409"),
    ),
    ("getPareto", 500, BROKEN_DB),
];

/// What the servers of each test answered so far, by test (the test thread's name).
static BY_TEST: LazyLock<Mutex<HashMap<String, Routes>>> = LazyLock::new(Default::default);

/// Fails (when a test named in [`ANSWERED_BY`] drops a server) unless its servers so far
/// answered each status the table gives the test, on the operation's route. Tests not in
/// the table are not checked.
pub fn check(server: &Answered) {
    let Some(test) = std::thread::current().name().map(str::to_string) else {
        return;
    };
    if !ANSWERED_BY
        .iter()
        .any(|(.., e)| matches!(e, Test(t) if *t == test))
    {
        return;
    }
    let routes = sprung::http::openapi::handler_statuses();
    let mut by_test = BY_TEST.lock().unwrap_or_else(|e| e.into_inner());
    let answered = by_test.entry(test.clone()).or_default();
    answered.extend(server.lock().unwrap().iter().cloned());
    let mut missing = Vec::new();
    for (id, status, evidence) in ANSWERED_BY {
        if !matches!(evidence, Test(t) if *t == test) {
            continue;
        }
        let (method, path, ..) = routes
            .iter()
            .find(|(.., op, _)| op == id)
            .unwrap_or_else(|| panic!("no operation {id}"));
        if !answered.contains(&(method.to_string(), path.to_string(), *status)) {
            missing.push(format!("{id} ({} {path}) {status}", method.to_uppercase()));
        }
    }
    assert!(
        missing.is_empty(),
        "{test} is named in statuses.rs as answering these, but its servers (so far) did not: {missing:?}"
    );
}

#[test]
fn every_listed_status_is_in_the_table() {
    let listed: BTreeSet<(String, u16)> = sprung::http::openapi::handler_statuses()
        .into_iter()
        .flat_map(|(.., id, statuses)| statuses.into_iter().map(move |s| (id.clone(), s)))
        .collect();
    let table: BTreeSet<(String, u16)> = ANSWERED_BY
        .iter()
        .map(|(id, s, _)| (id.to_string(), *s))
        .collect();
    assert_eq!(table.len(), ANSWERED_BY.len(), "a row is there twice");
    assert_eq!(
        table.difference(&listed).collect::<Vec<_>>(),
        Vec::<&(String, u16)>::new(),
        "in the table but not listed by the operation"
    );
    assert_eq!(
        listed.difference(&table).collect::<Vec<_>>(),
        Vec::<&(String, u16)>::new(),
        "listed by the operation but not in the table: name the test that answers it"
    );
    // Each named test exists: `async fn name` in `tests/api/<module>.rs`.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/api");
    for (id, status, evidence) in ANSWERED_BY {
        let test = match evidence {
            Test(test) => test,
            Untested(why) => {
                let status = status.to_string();
                assert!(why.starts_with(&status), "{id} {status}: say why: {why}");
                continue;
            }
        };
        let (module, name) = test.split_once("::").expect("module::function");
        let text = std::fs::read_to_string(dir.join(format!("{module}.rs")))
            .unwrap_or_else(|e| panic!("{id} {status}: {test}: {e}"));
        assert!(
            text.contains(&format!("async fn {name}()")),
            "{id} {status}: no test {test}"
        );
    }
}

/// Every operation that lists 500 answers it when its handler's store fails: here the jobs
/// table is gone (renamed underneath the server), so each read or write of a job is an SQL
/// error, which `ApiError` answers 500 (logged, never shown). Routes that read no job (the
/// models, the probes) keep answering.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_database_without_its_jobs_table_answers_500_wherever_it_is_listed() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("broken.db");
    let app: TestApp = spawn_with(db.clone(), |_| {}).await;
    let conn = rusqlite::Connection::open(&db).unwrap();
    conn.execute_batch("ALTER TABLE jobs RENAME TO jobs_elsewhere")
        .unwrap();
    let job = json!({"model": "ev-cornering", "plan": {"samples": 3, "iterations": 10}});
    let requests: &[(&str, &str, Option<serde_json::Value>)] = &[
        ("GET", "/v1/jobs", None),
        ("POST", "/v1/jobs", Some(job)),
        ("GET", "/v1/jobs/1", None),
        ("DELETE", "/v1/jobs/1", None),
        ("POST", "/v1/jobs/1/cancel", Some(json!({}))),
        (
            "POST",
            "/v1/jobs/1/extend",
            Some(json!({"samples": 2, "method": "space_filling"})),
        ),
        ("GET", "/v1/jobs/1/extensions", None),
        ("GET", "/v1/jobs/1/samples", None),
        (
            "POST",
            "/v1/jobs/1/samples/0/responses",
            Some(json!({"responses": {"y": 1.0}})),
        ),
        (
            "POST",
            "/v1/jobs/1/samples/0/fail",
            Some(json!({"reason": "aborted"})),
        ),
        (
            "POST",
            "/v1/jobs/1/responses",
            Some(json!({"results": [{"sample_index": 0, "responses": {"y": 1.0}}]})),
        ),
        ("GET", "/v1/jobs/1/surrogates", None),
        ("GET", "/v1/jobs/1/recommendations", None),
        ("GET", "/v1/jobs/1/pareto", None),
    ];
    for (method, path, body) in requests {
        let mut r = app.client.request(method.parse().unwrap(), app.url(path));
        if let Some(b) = body {
            r = r.json(b);
        }
        let r = r.send().await.unwrap();
        let status = r.status().as_u16();
        let text = r.text().await.unwrap();
        assert_eq!(status, 500, "{method} {path}: {text}");
        assert!(
            !text.contains("jobs_elsewhere") && !text.contains("no such table"),
            "{text}"
        );
    }
    let (s, _) = app.get("/v1/models").await;
    assert_eq!(s, 200);
    drop(app);
}
