//! Each route's operation: what it takes (parameters, body) and answers (statuses, bodies).
//! `api_routes!` (in `http/mod.rs`) names one of these beside each route.

use serde_json::json;

use super::super::jobs;
use super::{Body, Header, Operation, Param, Response, schema};
use crate::runner::bodies;
use crate::runner::extend::ExtendBody;
use crate::runner::external::{FailSampleRequest, ResultsBatchRequest, SampleResponsesRequest};
use crate::runner::spec::{JobRequest, SimulateRequest};
use crate::store::JobStatus;

/// `GET /healthz`.
pub(in crate::http) fn healthz() -> Operation {
    Operation::new("healthz", "health", "Liveness probe")
        .describe(
            "Answers 200 whenever the HTTP server is up. Public; no key needed and not rate \
            limited.",
        )
        .public()
        .answer(
            200,
            Response::new("The server is alive.").json(schema::<bodies::Health>()),
        )
}

/// `GET /readyz`.
pub(in crate::http) fn readyz() -> Operation {
    Operation::new("readyz", "health", "Readiness probe")
        .describe(
            "200 when the database answers and the job runner thread is alive, 503 otherwise.\n\
            Public; no key needed and not rate limited.\n",
        )
        .public()
        .answer(
            200,
            Response::new("Ready.").json(schema::<bodies::Readiness>()),
        )
        .answer(
            503,
            Response::new("Not ready; the body says which part is down.")
                .json(schema::<bodies::Readiness>()),
        )
}

/// `GET /v1/models`.
pub(in crate::http) fn list_models() -> Operation {
    Operation::new(
        "listModels",
        "models",
        "List the models (built in, and simulator commands of the configuration file)",
    )
    .answer(
        200,
        Response::new(
            "Every built-in model, then every simulator command of the server's configuration \
            file (`kind`), with its parameters, vehicle data, responses and default \
            objectives.",
        )
        .json(schema::<bodies::ModelList>()),
    )
}

/// `GET /v1/models/{name}`.
pub(in crate::http) fn get_model() -> Operation {
    Operation::new(
        "getModel",
        "models",
        "One model (built in or a configured simulator command)",
    )
    .param(
        Param::path("name", json!({"type": "string"}))
            .describe("Model name, e.g. `ev-cornering`.")
            .example(json!("ev-cornering")),
    )
    .answer(
        200,
        Response::new("The model.").json(schema::<bodies::Model>()),
    )
}

/// `POST /v1/models/{name}/simulate`.
pub(in crate::http) fn simulate_model() -> Operation {
    Operation::new("simulateModel", "models", "One run of a built-in model")
        .describe("Runs the model once at the given parameters (the others at their nominal values) in a\n\
            scenario, and returns its responses in their units and, with `\"traces\": true`, its\n\
            curves for plots (e.g. a strut's force-displacement loop). Nothing is stored. A\n\
            simulator command of the server's configuration answers 404 saying so: it runs inside\n\
            jobs only (a run may take its whole timeout and holds one of the jobs' process slots).\n")
        .param(Param::path("name", json!({"type": "string"}))
            .example(json!("ev-cornering")))
        .body(Body::new()
            .json(schema::<SimulateRequest>())
            .example(json!({"parameters": {"front_spring_stiffness_n_per_m": 30000}})))
        .answer(200, Response::new("The run's responses.")
            .json(schema::<bodies::SimulateResult>()))
}

/// `GET /v1/jobs`.
pub(in crate::http) fn list_jobs() -> Operation {
    Operation::new("listJobs", "jobs", "List jobs, newest first")
        .describe("Only the calling team's jobs (in open mode, the jobs submitted without a key).")
        .param(Param::query("status", schema::<JobStatus>())
            .describe("Only jobs in this state."))
        .param(Param::query("limit", json!({"type": "integer", "minimum": 1, "maximum": jobs::MAX_PAGE, "default": jobs::DEFAULT_PAGE}))
            .describe("Page size."))
        .param(Param::query("offset", json!({"type": "integer", "minimum": 0, "maximum": jobs::MAX_OFFSET, "default": 0}))
            .describe("Number of jobs to skip."))
        .answer(200, Response::new("A page of jobs and the total count matching the filter.")
            .json(schema::<bodies::JobList>()))
        .problems(&[500])
}

/// `POST /v1/jobs`.
pub(in crate::http) fn create_job() -> Operation {
    Operation::new("createJob", "jobs", "Submit a job")
        .describe("Validates the request against the model catalogue, fills every default, stores the\n\
            job as `queued` for the calling team and queues it for the runner. The stored, fully\n\
            defaulted form is returned as the job's `request` (schema `JobSpec`). The body is\n\
            parsed as JSON whatever the Content-Type header says. Malformed JSON answers 400; a\n\
            body that is JSON but has the wrong shape (unknown field, wrong type, an array where an\n\
            object belongs, missing `model`) or values out of range answers 422, with `field`\n\
            naming the offending field (e.g. `parameters[1].low`, `plan.samples`, `ratios[3]`).\n\
            Whole numbers may also be written as floats (`20.0`).\n\
            \n\
            With an `Idempotency-Key` header, a retry with the same key and the same body (byte\n\
            for byte) creates nothing and answers 202 with the job the first request created and\n\
            `idempotent-replayed: true`; the same key with a different body answers 422 with\n\
            `field` `Idempotency-Key`. Keys are scoped to the team.\n\
            \n\
            A team with `--max-queued-jobs` (default 20) jobs queued, running or fitting is\n\
            refused with 429 until some finish.\n\
            \n\
            A job of model `external` may be created from data the team already has (`data`: CSV\n\
            text or JSON rows of parameters and responses, no plan): its rows are stored as done\n\
            samples in the creating transaction and the job is fitted at once. Once done it takes\n\
            results again only for the samples an extension adds (`POST /v1/jobs/{id}/extend`).\n")
        .param(Param::shared("IdempotencyKey"))
        .body(Body::new()
            .json(schema::<JobRequest>())
            .examples(json!({
                "ev-cornering": {
                    "summary": "The paper's study (examples/ev-cornering.json)",
                    "value": example_job(),
                },
            })))
        .answer(202, Response::new("Accepted and queued; or, for a replay of an earlier request with the same\n\
            `Idempotency-Key` and body, the job that request created (in its current state).\n")
            .header("Location", Header::inline(json!({
                "description": "Path of the job, `/v1/jobs/{id}`.",
                "required": true,
                "schema": {"type": "string", "format": "uri-reference"},
            })))
            .header("idempotent-replayed", Header::inline(json!({
                "description": "`true` when this answers a replay of an earlier request with the same \
                    `Idempotency-Key` and body (nothing new was created); absent otherwise.",
                "required": false,
                "schema": {"type": "string", "enum": ["true"]},
            })))
            .json(schema::<bodies::Job>()))
        .answer(400, Response::new("Malformed request: the body is not valid JSON (syntax error or trailing data), or\n\
            the `Idempotency-Key` header is not 1 to 255 visible ASCII characters (`field`\n\
            `Idempotency-Key`).\n")
            .problem())
        .answer(429, Response::new("Too many requests for this key (rate limit, `--rate-limit-per-s`), or the team\n\
            already has `--max-queued-jobs` unfinished (queued, running or fitting) jobs.\n\
            `Retry-After` says when to try again.\n")
            .header("Retry-After", Header::shared("RetryAfter"))
            .problem())
        .problems(&[500, 503, 507])
}

/// `GET /v1/jobs/{id}`.
pub(in crate::http) fn get_job() -> Operation {
    Operation::new("getJob", "jobs", "One job with its progress")
        .param(Param::shared("JobId"))
        .param(Param::shared("IfNoneMatch"))
        .answer(
            200,
            Response::new("The job.")
                .header("ETag", Header::shared("ETag"))
                .json(schema::<bodies::Job>()),
        )
        .problems(&[500])
}

/// `DELETE /v1/jobs/{id}`.
pub(in crate::http) fn delete_job() -> Operation {
    Operation::new(
        "deleteJob",
        "jobs",
        "Delete a job and everything stored for it",
    )
    .describe("Refused with 409 while the job is `running` or `fitting`; cancel it first.")
    .param(Param::shared("JobId"))
    .answer(204, Response::new("Deleted (no body)."))
    .problems(&[409, 500, 503, 507])
}

/// `POST /v1/jobs/{id}/cancel`.
pub(in crate::http) fn cancel_job() -> Operation {
    Operation::new("cancelJob", "jobs", "Cancel a job")
        .describe("A queued job is cancelled at once; a running or fitting one gets `cancel_requested`\n\
            and stops at the next sample boundary. Any request body is ignored. A job already in a\n\
            final state (done, failed, cancelled) answers 409.\n")
        .param(Param::shared("JobId"))
        .answer(202, Response::new("Cancel recorded; the job after the change.")
            .json(schema::<bodies::Job>()))
        .problems(&[409, 500, 503, 507])
}

/// `POST /v1/jobs/{id}/extend`.
pub(in crate::http) fn extend_job() -> Operation {
    Operation::new("extendJob", "jobs", "Add samples to a job (sequential sampling)")
        .describe("Appends `samples` new samples with the next indices, placed by `method`:\n\
            `space_filling` (new points in the free strata of the finer Latin-hypercube grid around\n\
            the existing design, pairing optimised for maximin; needs no surrogate),\n\
            `max_variance` (largest posterior variance of the surrogates, summed over the processes\n\
            relative to each one's process variance) or `expected_improvement` (largest expected\n\
            improvement of the weighted total `handling * w_h + comfort * w_c` for `ratio` over the\n\
            best sample's). The two model-based methods choose a batch one point at a time by the\n\
            kriging believer rule (each chosen point is believed at its predicted mean before the\n\
            next is chosen), from the stored surrogates' hyperparameters on the done samples; every\n\
            point is a value each parameter can take (levels, integers) and lies at least 0.01\n\
            (unit box) from every existing sample. A built-in job must be `done` (409 while it is\n\
            queued, running or fitting, or when failed or cancelled); it is queued again, the new\n\
            samples are simulated, and surrogates, recommendations and the front are refitted (their\n\
            `n_samples` counts the new samples). An external job must be `running` (waiting for\n\
            results) or `done`; it then waits `running` with `awaiting_results` for the new\n\
            samples' results. `max_variance` and `expected_improvement` answer 409 (field `method`)\n\
            while a job has no fitted surrogates. `samples` beyond the samples-per-job limit\n\
            (`--max-samples`, counting the job's existing samples) answers 422 naming `samples`,\n\
            as does a discrete space with fewer untried settings than asked for. The seed defaults\n\
            to one derived from the job's seed and the round, and is returned. Queuing a built-in\n\
            job again counts as a new job against `--max-queued-jobs`: 429 when the team already\n\
            has that many unfinished built-in jobs.\n")
        .param(Param::shared("JobId"))
        .param(Param::shared("ResultsIdempotencyKey"))
        .body(Body::new()
            .json(schema::<ExtendBody>())
            .example(json!({"samples": 4, "method": "expected_improvement", "ratio": "0.8:0.2"})))
        .answer(202, Response::new("Stored; the extension and the job after the change. A replay under the same \
            `Idempotency-Key` answers the first extension with `idempotent-replayed` true.")
            .header("Location", Header::inline(json!({"description": "The job.", "schema": {"type": "string"}})))
            .header("idempotent-replayed", Header::inline(json!({
                "description": "`true` when the answer is a replay of an earlier extension with the same key and \
                    body.",
                "schema": {"type": "string", "enum": ["true"]},
            })))
            .json(schema::<bodies::ExtensionCreated>()))
        .problems(&[409, 500, 503, 507])
}

/// `GET /v1/jobs/{id}/extensions`.
pub(in crate::http) fn list_extensions() -> Operation {
    Operation::new(
        "listExtensions",
        "jobs",
        "The job's extensions so far (sequential sampling rounds)",
    )
    .describe(
        "Every extension of the job, oldest first, each as `POST /v1/jobs/{id}/extend` answered\n\
            it. `samples_planned_first` is the size of the job's first plan (or of its data), so\n\
            that `samples_planned_first + sum(extensions[].samples)` is the job's sample count.\n",
    )
    .param(Param::shared("JobId"))
    .answer(
        200,
        Response::new("The extensions (empty for a job never extended).")
            .json(schema::<bodies::ExtensionList>()),
    )
    .problems(&[500])
}

/// `GET /v1/jobs/{id}/samples`.
pub(in crate::http) fn list_samples() -> Operation {
    Operation::new("listSamples", "results", "The job's planned samples and their raw responses")
        .describe("Available in every job state; samples are planned when the job starts running.")
        .param(Param::shared("JobId"))
        .param(Param::shared("IfNoneMatch"))
        .param(Param::query("status", schema::<bodies::SampleStatus>())
            .describe("Only samples in this state."))
        .param(format_param())
        .answer(200, Response::new("Samples by plan index.")
            .header("ETag", Header::shared("ETag"))
            .json(schema::<bodies::SampleList>())
            .content("text/csv", json!({
                "type": "string",
                "description": "A header row `sample_index,status,<parameter> [unit],...,<response> \
                    [unit],...,repeats,error,warnings`, then one row per sample; empty cells where a \
                    value does not exist yet (responses of pending samples, repeats of built-in \
                    jobs). `warnings` names the sample's state warnings, `;` between them. Cells \
                    with commas or quotes are quoted (RFC 4180).",
            }))
            .example(json!("sample_index,status,front_spring_stiffness_n_per_m [N/m],roll_angle_rms [rad],repeats,error,warnings\n\
            0,done,26500,0.0123,,,\n")))
        .problems(&[500])
}

/// `POST /v1/jobs/{id}/samples/{idx}/responses`.
pub(in crate::http) fn post_sample_responses() -> Operation {
    Operation::new("postSampleResponses", "results", "Post one measurement of one sample (external jobs)")
        .describe("Only for jobs of model `external` that are `running` (waiting for results): any other\n\
            job answers 409, as does a job that is done, failed, cancelled or being cancelled.\n\
            Every declared response needs a finite value, and no other name is accepted (422 naming\n\
            the field). Posting again to a done sample stores a repeated measurement; the fit uses\n\
            the mean of the repeats and the sample's `repeats` counts them. A sample marked failed\n\
            answers 409. Nothing is stored unless everything is valid. Surrogates, recommendations\n\
            and the front are (re)computed in the background once enough samples are done.\n\
            An unknown sample index answers 404.\n")
        .param(Param::shared("JobId"))
        .param(Param::shared("SampleIndex"))
        .param(Param::shared("ResultsIdempotencyKey"))
        .body(Body::new()
            .json(schema::<SampleResponsesRequest>()))
        .answer(200, result_post_answer()
            .json(schema::<bodies::ResultsRecorded>()))
        .problems(RESULT_POST_PROBLEMS)
}

/// `POST /v1/jobs/{id}/samples/{idx}/fail`.
pub(in crate::http) fn fail_sample() -> Operation {
    Operation::new("failSample", "results", "Mark a pending sample failed (external jobs)")
        .describe("The test of the sample was aborted: the sample is kept with its reason and left out of\n\
            fits. Only a pending sample of a `running` external job can be marked failed (409\n\
            otherwise: a done or already failed sample, another model, a finished job); an unknown\n\
            sample answers 404. When no sample is pending any more the job ends.\n")
        .param(Param::shared("JobId"))
        .param(Param::shared("SampleIndex"))
        .param(Param::shared("ResultsIdempotencyKey"))
        .body(Body::new()
            .json(schema::<FailSampleRequest>()))
        .answer(200, result_post_answer()
            .json(schema::<bodies::SampleFailed>()))
        .problems(RESULT_POST_PROBLEMS)
}

/// `POST /v1/jobs/{id}/responses`.
pub(in crate::http) fn post_responses() -> Operation {
    Operation::new("postResponses", "results", "Post measurements of many samples, as JSON or CSV (external jobs)")
        .describe("Only for jobs of model `external` that are `running` (waiting for results): any other\n\
            job answers 409, as does a job that is done, failed, cancelled or being cancelled.\n\
            Every declared response needs a finite value, and no other name is accepted (422 naming\n\
            the field). Posting again to a done sample stores a repeated measurement; the fit uses\n\
            the mean of the repeats and the sample's `repeats` counts them. A sample marked failed\n\
            answers 409. Nothing is stored unless everything is valid. Surrogates, recommendations\n\
            and the front are (re)computed in the background once enough samples are done.\n\
            A row naming a sample the plan does not have answers 422 with `field`\n\
            `results[i].sample_index` (CSV: `line[n].sample_index`, n the 1-based line of the file);\n\
            a row naming a failed sample answers 409 with that field. The same sample may appear in\n\
            several rows (each is a repeat). CSV: a header row `sample_index,<response names>`\n\
            (columns in any order; a name may carry its unit as `name [unit]`, which must match the\n\
            declared unit; errors name `header[k]`), then one row per measurement, comma-separated,\n\
            no quoting needed. Other content types answer 415.\n")
        .param(Param::shared("JobId"))
        .param(Param::shared("ResultsIdempotencyKey"))
        .body(Body::new()
            .json(schema::<ResultsBatchRequest>())
            .content("text/csv", json!({
                "type": "string",
                "example": "sample_index,lap_time_s [s],body_accel_rms [m/s^2]\n\
                0,12.31,0.82\n\
                3,12.05,0.91\n",
            })))
        .answer(200, result_post_answer()
            .json(schema::<bodies::ResultsRecorded>()))
        .problems(RESULT_POST_PROBLEMS)
}

/// `GET /v1/jobs/{id}/surrogates`.
pub(in crate::http) fn list_surrogates() -> Operation {
    Operation::new("listSurrogates", "results", "The fitted Gaussian-process surrogates (handling and comfort)")
        .describe("409 unless the job is `done`, or is an external job waiting for results whose \
            first fit is stored (refitted as results arrive; `n_samples` says how many \
            samples a fit used).")
        .param(Param::shared("JobId"))
        .param(Param::shared("IfNoneMatch"))
        .param(format_param())
        .answer(200, Response::new("One surrogate per objective.")
            .header("ETag", Header::shared("ETag"))
            .json(schema::<bodies::SurrogateList>())
            .content("text/csv", json!({
                "type": "string",
                "description": "One row per process: \
                    `objective,target,kernel,mean_function,noise,output_unit,n_samples`, \
                    `length_scale_<parameter> [1]` per parameter (unit box), `nugget [1]`, \
                    `process_variance [output_unit^2]`, `noise_variance [output_unit^2]`, \
                    `mean_constant [output_unit]`, `loo_q2 [1]`, `loo_rmse [output_unit]`, \
                    `loo_max_abs_error [output_unit]`, `loo_coverage_95 [1]`, `variance_adequacy \
                    [1]`, `log_marginal_likelihood [1]`, `supported`, `warnings` (joined by `; `), \
                    then per parameter `sobol_first_order_<parameter> [1]`, \
                    `sobol_first_order_sd_<parameter> [1]`, `sobol_total_<parameter> [1]`, \
                    `sobol_total_sd_<parameter> [1]` (empty for fits stored before sensitivity \
                    existed), and last `variance_factor [1]`, what the variance calibration \
                    multiplied the likelihood's process variance by (empty when the job named both \
                    kernel and mean, and for fits stored before the calibration existed). \
                    `output_unit` names the row's unit (scores are dimensionless, a per-response \
                    process is in its response's unit). The per-sample leave-one-out table is JSON \
                    only.",
            })))
        .problems(&[409, 500])
}

/// `GET /v1/jobs/{id}/recommendations`.
pub(in crate::http) fn list_recommendations() -> Operation {
    Operation::new("listRecommendations", "results", "Recommended settings per handling:comfort ratio")
        .describe("409 unless the job is `done`. Without `ratios`, every stored recommendation (the job's\n\
            ratios and any added by earlier queries), ordered by handling weight. With `ratios`,\n\
            recommendations for exactly those ratios, in the order given, computed from the stored\n\
            surrogates' hyperparameters; they are stored, and a ratio already stored keeps its\n\
            first answer. Because a query with `ratios` writes, it can answer 503 or 507 when the\n\
            database cannot be written or is full.\n")
        .param(Param::shared("JobId"))
        .param(Param::shared("IfNoneMatch"))
        .param(Param::query("ratios", json!({"type": "string"}))
            .describe("Comma-separated `handling:comfort` pairs, e.g. `0.8:0.2,0.5:0.5`: between 1 and\n\
            101 pairs, each weight in [0, 1] and each pair summing to 1 (tolerance 1e-9).\n\
            Errors answer 400 with `field` like `ratios[0]` or `ratios[0].handling`.\n")
            .example(json!("0.8:0.2,0.5:0.5")))
        .param(format_param())
        .answer(200, Response::new("Recommendations.")
            .header("ETag", Header::shared("ETag"))
            .json(schema::<bodies::RecommendationList>())
            .content("text/csv", json!({
                "type": "string",
                "description": "One row per ratio, in the JSON's order: `ratio_handling [1],ratio_comfort \
                    [1],method,surrogate_mode`, each varied parameter as `name [unit]`, \
                    `predicted_<score> [1]` and `predicted_<score>_sd [1]` for handling, comfort and \
                    total, `best_sample_index` and `best_sample_<score> [1]`, `verified_<score> [1]` \
                    (the simulator's verification run), `baseline_<score> [1]`, \
                    `improvement_predicted_total [%]`, `improvement_verified_total [%]`, \
                    `probability_better_than_baseline [1]`, `n_samples` (of the fit). Scores are \
                    dimensionless (`[1]`). Empty cells where the JSON has null (no verification or \
                    baseline for external jobs). Numbers are written in their shortest round-trip \
                    form, so they parse back to the JSON values exactly.",
            }))
            .example(json!("ratio_handling [1],ratio_comfort [1],method,surrogate_mode,front_spring_stiffness_n_per_m [N/m],...,n_samples\n\
            0.8,0.2,weighted_sum,per_score,35000,...,20\n")))
        .problems(&[409, 500, 503, 507])
}

/// `GET /v1/jobs/{id}/pareto`.
pub(in crate::http) fn get_pareto() -> Operation {
    Operation::new("getPareto", "results", "The handling/comfort Pareto front")
        .describe("409 unless the job is `done`, or is an external job waiting for results whose \
            first fit is stored (refitted as results arrive; `n_samples` says how many \
            samples a fit used).")
        .param(Param::shared("JobId"))
        .param(Param::shared("IfNoneMatch"))
        .param(format_param())
        .answer(200, Response::new("Non-dominated evaluated samples and non-dominated surrogate optima of a 51-ratio \
            sweep.")
            .header("ETag", Header::shared("ETag"))
            .json(schema::<bodies::ParetoFront>())
            .content("text/csv", json!({
                "type": "string",
                "description": "One row per point: `source,sample_index,ratio_handling [1],method`, each varied \
                    parameter as `name [unit]`, `handling [1],comfort [1],n_samples` (of the fit, on \
                    every row). Empty cells where the JSON has null. The weighted-sum gaps are JSON \
                    only.",
            }))
            .example(json!("source,sample_index,ratio_handling [1],method,front_spring_stiffness_n_per_m [N/m],...,handling [1],comfort [1],n_samples\n\
            evaluated,4,,,33725,...,0.91,0.35,20\n")))
        .problems(&[409, 500])
}

/// `GET /v1/workers`.
pub(in crate::http) fn list_workers() -> Operation {
    Operation::new(
        "listWorkers",
        "workers",
        "Connected workers and the task queue",
    )
    .describe(
        "With `--nats`, the `sprung worker` processes heard from in the last 7 s (each \
            sends a heartbeat every 2 s), the tasks queued and in flight per model, and the \
            publish-to-stored latency of the last 10 000 results. Without it, `nats` is \
            false and nothing is queued (samples are evaluated in the server).",
    )
    .answer(
        200,
        Response::new("Workers and queue.").json(schema::<bodies::Workers>()),
    )
}

/// The paper's study, `examples/ev-cornering.json`, as the example job.
fn example_job() -> serde_json::Value {
    serde_json::from_str(include_str!("../../../examples/ev-cornering.json"))
        .expect("examples/ev-cornering.json is JSON")
}

/// The `format` query parameter of the routes that also answer CSV.
fn format_param() -> Param {
    Param::query("format", json!({"type": "string", "enum": ["json", "csv"]})).describe(
        "`json` (default) or `csv`. Without it, an `Accept` header naming `text/csv` and not \
         `application/json` asks for CSV.",
    )
}

/// The answer of a stored result post (one sample's responses, a failed sample, a batch).
fn result_post_answer() -> Response {
    Response::new(
        "Stored; the stored rows and the job after the change (a replay under the same \
         `Idempotency-Key` answers the first answer with `idempotent-replayed` true).",
    )
    .header(
        "idempotent-replayed",
        Header::inline(json!({
            "description": "`true` when the answer is a replay of an earlier post with the same key and \
                body.",
            "schema": {"type": "string", "enum": ["true"]},
        })),
    )
}

/// What a result post's handler may answer besides its own 200.
const RESULT_POST_PROBLEMS: &[u16] = &[409, 415, 500, 503, 507];
