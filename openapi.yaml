# Generated from the code (sprung::http::openapi::document) by
# `UPDATE_OPENAPI=1 cargo test --test api openapi_yaml`: edit the code, not this file.
openapi: 3.1.0

info:
  title: sprung
  version: 0.1.0
  description: |
    REST service for suspension design-of-experiments jobs: a job plans a Latin-hypercube
    design over chosen suspension parameters, simulates every sample with a built-in vehicle
    model, fits one Gaussian-process surrogate per objective (handling, comfort), and
    recommends settings for handling:comfort weight ratios together with a Pareto front.

    Units: every parameter, vehicle datum and raw response is in SI units, named in the
    `unit` field next to it (e.g. `N/m`, `N s/m`, `kg`, `rad`, `m/s^2`). Handling, comfort and
    total scores are dimensionless: weighted sums of responses min-max normalised over the
    job's evaluated samples (for weights summing to 1, 1 means the best sample on every term;
    verified or predicted points may score outside [0, 1]).

    Authentication: every path except `/healthz` and `/readyz` needs
    `Authorization: Bearer <key>` (scheme `bearerAuth`); keys belong to teams and are created
    with `sprung team add NAME`. A missing, malformed, unknown or revoked key answers 401 with
    `WWW-Authenticate: Bearer realm="sprung"`. A server with no team defined that listens on
    a loopback address (or was started with `--insecure`) runs open: requests without an
    `Authorization` header are served (a header that is sent is still checked). Each team
    sees only its own jobs; another team's job answers 404 exactly like a missing one.

    Limits: requests are rate limited per key (per server in open mode; `--rate-limit-per-s`,
    default 100 per second with bursts of twice that) and a team may have at most
    `--max-queued-jobs` (default 20) queued, running or fitting jobs; both answer 429 with a
    `Retry-After` header in seconds. A job may plan at most `--max-samples` samples (default
    200, at most 1000) and vary at most `--max-parameters` parameters (default 16); more
    answer 422.

    Errors are RFC 9457 `application/problem+json` bodies (schema `Problem`) naming the
    offending field where there is one. Every request is limited to 60 s (answered 408 with
    an empty body) and request bodies to `--max-body-bytes` (default 262144 bytes; 413).
    Unknown query parameters are rejected with 400. A path that is not routed answers 404
    and a method that is not routed on a known path answers 405, both as problem+json.
    A request that must write while the database cannot be written (read-only, I/O error,
    locked) answers 503 with `Retry-After`, and one that would grow a full database (disk or
    `--max-db-bytes`) answers 507; nothing is stored in either case.

    Every response carries the security headers `X-Content-Type-Options: nosniff`,
    `X-Frame-Options: DENY`, `Referrer-Policy: no-referrer`,
    `Content-Security-Policy: default-src 'none'; frame-ancestors 'none'`,
    `Cross-Origin-Resource-Policy: same-origin` and `Cache-Control: no-store` (see
    `components.headers`). CORS is off unless origins are allowed with `--cors-origin`.
  license:
    name: MIT OR Apache-2.0

servers:
- url: http://127.0.0.1:8080

security:
- bearerAuth: []
- {}

tags:
- name: health
  description: Liveness and readiness (public, no key needed).
- name: models
  description: The built-in simulation models.
- name: jobs
  description: Submit, list, inspect, cancel and delete jobs.
- name: results
  description: Samples, surrogates, recommendations and the Pareto front of a job.
- name: workers
  description: Workers evaluating samples over NATS (`sprung serve --nats`, docs/SCALING.md).

paths:
  /healthz:
    get:
      tags: [health]
      operationId: healthz
      summary: Liveness probe
      description: Answers 200 whenever the HTTP server is up. Public; no key needed and not rate limited.
      security: []
      responses:
        '200':
          description: The server is alive.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '408':
          $ref: '#/components/responses/Timeout'

  /readyz:
    get:
      tags: [health]
      operationId: readyz
      summary: Readiness probe
      description: |
        200 when the database answers and the job runner thread is alive, 503 otherwise.
        Public; no key needed and not rate limited.
      security: []
      responses:
        '200':
          description: Ready.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
        '408':
          $ref: '#/components/responses/Timeout'
        '503':
          description: Not ready; the body says which part is down.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'

  /v1/models:
    get:
      tags: [models]
      operationId: listModels
      summary: List the models (built in, and simulator commands of the configuration file)
      responses:
        '200':
          description: Every built-in model, then every simulator command of the server's configuration file (`kind`), with its parameters, vehicle data, responses and default objectives.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ModelList'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '408':
          $ref: '#/components/responses/Timeout'
        '429':
          $ref: '#/components/responses/TooManyRequests'

  /v1/models/{name}:
    get:
      tags: [models]
      operationId: getModel
      summary: One model (built in or a configured simulator command)
      parameters:
      - name: name
        in: path
        required: true
        description: Model name, e.g. `ev-cornering`.
        schema:
          type: string
        example: ev-cornering
      responses:
        '200':
          description: The model.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Model'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '429':
          $ref: '#/components/responses/TooManyRequests'

  /v1/models/{name}/simulate:
    post:
      tags: [models]
      operationId: simulateModel
      summary: One run of a built-in model
      description: |
        Runs the model once at the given parameters (the others at their nominal values) in a
        scenario, and returns its responses in their units and, with `"traces": true`, its
        curves for plots (e.g. a strut's force-displacement loop). Nothing is stored. A
        simulator command of the server's configuration answers 404 saying so: it runs inside
        jobs only (a run may take its whole timeout and holds one of the jobs' process slots).
      parameters:
      - name: name
        in: path
        required: true
        schema:
          type: string
        example: ev-cornering
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SimulateRequest'
            example:
              parameters:
                front_spring_stiffness_n_per_m: 30000
      responses:
        '200':
          description: The run's responses.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulateResult'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'

  /v1/jobs:
    get:
      tags: [jobs]
      operationId: listJobs
      summary: List jobs, newest first
      description: Only the calling team's jobs (in open mode, the jobs submitted without a key).
      parameters:
      - name: status
        in: query
        required: false
        description: Only jobs in this state.
        schema:
          $ref: '#/components/schemas/JobStatus'
      - name: limit
        in: query
        required: false
        description: Page size.
        schema:
          type: integer
          minimum: 1
          maximum: 100
          default: 20
      - name: offset
        in: query
        required: false
        description: Number of jobs to skip.
        schema:
          type: integer
          minimum: 0
          maximum: 4611686018427387903
          default: 0
      responses:
        '200':
          description: A page of jobs and the total count matching the filter.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '408':
          $ref: '#/components/responses/Timeout'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
    post:
      tags: [jobs]
      operationId: createJob
      summary: Submit a job
      description: |
        Validates the request against the model catalogue, fills every default, stores the
        job as `queued` for the calling team and queues it for the runner. The stored, fully
        defaulted form is returned as the job's `request` (schema `JobSpec`). The body is
        parsed as JSON whatever the Content-Type header says. Malformed JSON answers 400; a
        body that is JSON but has the wrong shape (unknown field, wrong type, an array where an
        object belongs, missing `model`) or values out of range answers 422, with `field`
        naming the offending field (e.g. `parameters[1].low`, `plan.samples`, `ratios[3]`).
        Whole numbers may also be written as floats (`20.0`).

        With an `Idempotency-Key` header, a retry with the same key and the same body (byte
        for byte) creates nothing and answers 202 with the job the first request created and
        `idempotent-replayed: true`; the same key with a different body answers 422 with
        `field` `Idempotency-Key`. Keys are scoped to the team.

        A team with `--max-queued-jobs` (default 20) jobs queued, running or fitting is
        refused with 429 until some finish.

        A job of model `external` may be created from data the team already has (`data`: CSV
        text or JSON rows of parameters and responses, no plan): its rows are stored as done
        samples in the creating transaction and the job is fitted at once. Once done it takes
        results again only for the samples an extension adds (`POST /v1/jobs/{id}/extend`).
      parameters:
      - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/JobRequest'
            examples:
              ev-cornering:
                summary: The paper's study (examples/ev-cornering.json)
                value:
                  parameters:
                  - name: front_spring_stiffness_n_per_m
                    high: 35000
                    low: 18000
                  - name: rear_spring_stiffness_n_per_m
                    high: 35000
                    low: 18000
                  - name: front_damping_n_s_per_m
                    high: 2500
                    low: 1500
                  - name: rear_damping_n_s_per_m
                    high: 2500
                    low: 1500
                  model: ev-cornering
                  plan:
                    criterion: maximin
                    iterations: 10000
                    samples: 20
                    seed: 2025
                  ratios:
                  - comfort: 0.9
                    handling: 0.1
                  - comfort: 0.8
                    handling: 0.2
                  - comfort: 0.7
                    handling: 0.3
                  - comfort: 0.6
                    handling: 0.4
                  - comfort: 0.5
                    handling: 0.5
                  - comfort: 0.4
                    handling: 0.6
                  - comfort: 0.3
                    handling: 0.7
                  - comfort: 0.2
                    handling: 0.8
                  - comfort: 0.1
                    handling: 0.9
                  surrogate:
                    kernel: matern52
                    starts: 8
      responses:
        '202':
          description: |
            Accepted and queued; or, for a replay of an earlier request with the same
            `Idempotency-Key` and body, the job that request created (in its current state).
          headers:
            Location:
              required: true
              description: Path of the job, `/v1/jobs/{id}`.
              schema:
                type: string
                format: uri-reference
            idempotent-replayed:
              required: false
              description: '`true` when this answers a replay of an earlier request with the same `Idempotency-Key` and body (nothing new was created); absent otherwise.'
              schema:
                type: string
                enum: ["true"]
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '400':
          description: |
            Malformed request: the body is not valid JSON (syntax error or trailing data), or
            the `Idempotency-Key` header is not 1 to 255 visible ASCII characters (`field`
            `Idempotency-Key`).
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '408':
          $ref: '#/components/responses/Timeout'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          description: |
            Too many requests for this key (rate limit, `--rate-limit-per-s`), or the team
            already has `--max-queued-jobs` unfinished (queued, running or fitting) jobs.
            `Retry-After` says when to try again.
          headers:
            Retry-After:
              $ref: '#/components/headers/RetryAfter'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/jobs/{id}:
    delete:
      tags: [jobs]
      operationId: deleteJob
      summary: Delete a job and everything stored for it
      description: Refused with 409 while the job is `running` or `fitting`; cancel it first.
      parameters:
      - $ref: '#/components/parameters/JobId'
      responses:
        '204':
          description: Deleted (no body).
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
    get:
      tags: [jobs]
      operationId: getJob
      summary: One job with its progress
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/IfNoneMatch'
      responses:
        '200':
          description: The job.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '304':
          $ref: '#/components/responses/NotModified'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /v1/jobs/{id}/cancel:
    post:
      tags: [jobs]
      operationId: cancelJob
      summary: Cancel a job
      description: |
        A queued job is cancelled at once; a running or fitting one gets `cancel_requested`
        and stops at the next sample boundary. Any request body is ignored. A job already in a
        final state (done, failed, cancelled) answers 409.
      parameters:
      - $ref: '#/components/parameters/JobId'
      responses:
        '202':
          description: Cancel recorded; the job after the change.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/jobs/{id}/extend:
    post:
      tags: [jobs]
      operationId: extendJob
      summary: Add samples to a job (sequential sampling)
      description: |
        Appends `samples` new samples with the next indices, placed by `method`:
        `space_filling` (new points in the free strata of the finer Latin-hypercube grid around
        the existing design, pairing optimised for maximin; needs no surrogate),
        `max_variance` (largest posterior variance of the surrogates, summed over the processes
        relative to each one's process variance) or `expected_improvement` (largest expected
        improvement of the weighted total `handling * w_h + comfort * w_c` for `ratio` over the
        best sample's). The two model-based methods choose a batch one point at a time by the
        kriging believer rule (each chosen point is believed at its predicted mean before the
        next is chosen), from the stored surrogates' hyperparameters on the done samples; every
        point is a value each parameter can take (levels, integers) and lies at least 0.01
        (unit box) from every existing sample. A built-in job must be `done` (409 while it is
        queued, running or fitting, or when failed or cancelled); it is queued again, the new
        samples are simulated, and surrogates, recommendations and the front are refitted (their
        `n_samples` counts the new samples). An external job must be `running` (waiting for
        results) or `done`; it then waits `running` with `awaiting_results` for the new
        samples' results. `max_variance` and `expected_improvement` answer 409 (field `method`)
        while a job has no fitted surrogates. `samples` beyond the samples-per-job limit
        (`--max-samples`, counting the job's existing samples) answers 422 naming `samples`,
        as does a discrete space with fewer untried settings than asked for. The seed defaults
        to one derived from the job's seed and the round, and is returned. Queuing a built-in
        job again counts as a new job against `--max-queued-jobs`: 429 when the team already
        has that many unfinished built-in jobs.
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/ResultsIdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ExtendRequest'
            example:
              method: expected_improvement
              ratio: 0.8:0.2
              samples: 4
      responses:
        '202':
          description: Stored; the extension and the job after the change. A replay under the same `Idempotency-Key` answers the first extension with `idempotent-replayed` true.
          headers:
            Location:
              description: The job.
              schema:
                type: string
            idempotent-replayed:
              description: '`true` when the answer is a replay of an earlier extension with the same key and body.'
              schema:
                type: string
                enum: ["true"]
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ExtensionCreated'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/jobs/{id}/extensions:
    get:
      tags: [jobs]
      operationId: listExtensions
      summary: The job's extensions so far (sequential sampling rounds)
      description: |
        Every extension of the job, oldest first, each as `POST /v1/jobs/{id}/extend` answered
        it. `samples_planned_first` is the size of the job's first plan (or of its data), so
        that `samples_planned_first + sum(extensions[].samples)` is the job's sample count.
      parameters:
      - $ref: '#/components/parameters/JobId'
      responses:
        '200':
          description: The extensions (empty for a job never extended).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ExtensionList'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /v1/jobs/{id}/samples:
    get:
      tags: [results]
      operationId: listSamples
      summary: The job's planned samples and their raw responses
      description: Available in every job state; samples are planned when the job starts running.
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/IfNoneMatch'
      - name: status
        in: query
        required: false
        description: Only samples in this state.
        schema:
          $ref: '#/components/schemas/SampleStatus'
      - name: format
        in: query
        required: false
        description: '`json` (default) or `csv`. Without it, an `Accept` header naming `text/csv` and not `application/json` asks for CSV.'
        schema:
          type: string
          enum: [json, csv]
      responses:
        '200':
          description: Samples by plan index.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SampleList'
            text/csv:
              schema:
                type: string
                description: A header row `sample_index,status,<parameter> [unit],...,<response> [unit],...,repeats,error,warnings`, then one row per sample; empty cells where a value does not exist yet (responses of pending samples, repeats of built-in jobs). `warnings` names the sample's state warnings, `;` between them. Cells with commas or quotes are quoted (RFC 4180).
              example: |
                sample_index,status,front_spring_stiffness_n_per_m [N/m],roll_angle_rms [rad],repeats,error,warnings
                0,done,26500,0.0123,,,
        '304':
          $ref: '#/components/responses/NotModified'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /v1/jobs/{id}/samples/{idx}/responses:
    post:
      tags: [results]
      operationId: postSampleResponses
      summary: Post one measurement of one sample (external jobs)
      description: |
        Only for jobs of model `external` that are `running` (waiting for results): any other
        job answers 409, as does a job that is done, failed, cancelled or being cancelled.
        Every declared response needs a finite value, and no other name is accepted (422 naming
        the field). Posting again to a done sample stores a repeated measurement; the fit uses
        the mean of the repeats and the sample's `repeats` counts them. A sample marked failed
        answers 409. Nothing is stored unless everything is valid. Surrogates, recommendations
        and the front are (re)computed in the background once enough samples are done.
        An unknown sample index answers 404.
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/SampleIndex'
      - $ref: '#/components/parameters/ResultsIdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SampleResponsesRequest'
      responses:
        '200':
          description: Stored; the stored rows and the job after the change (a replay under the same `Idempotency-Key` answers the first answer with `idempotent-replayed` true).
          headers:
            idempotent-replayed:
              description: '`true` when the answer is a replay of an earlier post with the same key and body.'
              schema:
                type: string
                enum: ["true"]
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ResultsRecorded'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/jobs/{id}/samples/{idx}/fail:
    post:
      tags: [results]
      operationId: failSample
      summary: Mark a pending sample failed (external jobs)
      description: |
        The test of the sample was aborted: the sample is kept with its reason and left out of
        fits. Only a pending sample of a `running` external job can be marked failed (409
        otherwise: a done or already failed sample, another model, a finished job); an unknown
        sample answers 404. When no sample is pending any more the job ends.
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/SampleIndex'
      - $ref: '#/components/parameters/ResultsIdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FailSampleRequest'
      responses:
        '200':
          description: Stored; the stored rows and the job after the change (a replay under the same `Idempotency-Key` answers the first answer with `idempotent-replayed` true).
          headers:
            idempotent-replayed:
              description: '`true` when the answer is a replay of an earlier post with the same key and body.'
              schema:
                type: string
                enum: ["true"]
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SampleFailed'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/jobs/{id}/responses:
    post:
      tags: [results]
      operationId: postResponses
      summary: Post measurements of many samples, as JSON or CSV (external jobs)
      description: |
        Only for jobs of model `external` that are `running` (waiting for results): any other
        job answers 409, as does a job that is done, failed, cancelled or being cancelled.
        Every declared response needs a finite value, and no other name is accepted (422 naming
        the field). Posting again to a done sample stores a repeated measurement; the fit uses
        the mean of the repeats and the sample's `repeats` counts them. A sample marked failed
        answers 409. Nothing is stored unless everything is valid. Surrogates, recommendations
        and the front are (re)computed in the background once enough samples are done.
        A row naming a sample the plan does not have answers 422 with `field`
        `results[i].sample_index` (CSV: `line[n].sample_index`, n the 1-based line of the file);
        a row naming a failed sample answers 409 with that field. The same sample may appear in
        several rows (each is a repeat). CSV: a header row `sample_index,<response names>`
        (columns in any order; a name may carry its unit as `name [unit]`, which must match the
        declared unit; errors name `header[k]`), then one row per measurement, comma-separated,
        no quoting needed. Other content types answer 415.
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/ResultsIdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ResultsBatchRequest'
          text/csv:
            schema:
              type: string
              example: |
                sample_index,lap_time_s [s],body_accel_rms [m/s^2]
                0,12.31,0.82
                3,12.05,0.91
      responses:
        '200':
          description: Stored; the stored rows and the job after the change (a replay under the same `Idempotency-Key` answers the first answer with `idempotent-replayed` true).
          headers:
            idempotent-replayed:
              description: '`true` when the answer is a replay of an earlier post with the same key and body.'
              schema:
                type: string
                enum: ["true"]
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ResultsRecorded'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/jobs/{id}/surrogates:
    get:
      tags: [results]
      operationId: listSurrogates
      summary: The fitted Gaussian-process surrogates (handling and comfort)
      description: 409 unless the job is `done`, or is an external job waiting for results whose first fit is stored (refitted as results arrive; `n_samples` says how many samples a fit used).
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/IfNoneMatch'
      - name: format
        in: query
        required: false
        description: '`json` (default) or `csv`. Without it, an `Accept` header naming `text/csv` and not `application/json` asks for CSV.'
        schema:
          type: string
          enum: [json, csv]
      responses:
        '200':
          description: One surrogate per objective.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SurrogateList'
            text/csv:
              schema:
                type: string
                description: 'One row per process: `objective,target,kernel,mean_function,noise,output_unit,n_samples`, `length_scale_<parameter> [1]` per parameter (unit box), `nugget [1]`, `process_variance [output_unit^2]`, `noise_variance [output_unit^2]`, `mean_constant [output_unit]`, `loo_q2 [1]`, `loo_rmse [output_unit]`, `loo_max_abs_error [output_unit]`, `loo_coverage_95 [1]`, `variance_adequacy [1]`, `log_marginal_likelihood [1]`, `supported`, `warnings` (joined by `; `), then per parameter `sobol_first_order_<parameter> [1]`, `sobol_first_order_sd_<parameter> [1]`, `sobol_total_<parameter> [1]`, `sobol_total_sd_<parameter> [1]` (empty for fits stored before sensitivity existed), and last `variance_factor [1]`, what the variance calibration multiplied the likelihood''s process variance by (empty when the job named both kernel and mean, and for fits stored before the calibration existed). `output_unit` names the row''s unit (scores are dimensionless, a per-response process is in its response''s unit). The per-sample leave-one-out table is JSON only.'
        '304':
          $ref: '#/components/responses/NotModified'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /v1/jobs/{id}/recommendations:
    get:
      tags: [results]
      operationId: listRecommendations
      summary: Recommended settings per handling:comfort ratio
      description: |
        409 unless the job is `done`. Without `ratios`, every stored recommendation (the job's
        ratios and any added by earlier queries), ordered by handling weight. With `ratios`,
        recommendations for exactly those ratios, in the order given, computed from the stored
        surrogates' hyperparameters; they are stored, and a ratio already stored keeps its
        first answer. Because a query with `ratios` writes, it can answer 503 or 507 when the
        database cannot be written or is full.
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/IfNoneMatch'
      - name: ratios
        in: query
        required: false
        description: |
          Comma-separated `handling:comfort` pairs, e.g. `0.8:0.2,0.5:0.5`: between 1 and
          101 pairs, each weight in [0, 1] and each pair summing to 1 (tolerance 1e-9).
          Errors answer 400 with `field` like `ratios[0]` or `ratios[0].handling`.
        schema:
          type: string
        example: 0.8:0.2,0.5:0.5
      - name: format
        in: query
        required: false
        description: '`json` (default) or `csv`. Without it, an `Accept` header naming `text/csv` and not `application/json` asks for CSV.'
        schema:
          type: string
          enum: [json, csv]
      responses:
        '200':
          description: Recommendations.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RecommendationList'
            text/csv:
              schema:
                type: string
                description: 'One row per ratio, in the JSON''s order: `ratio_handling [1],ratio_comfort [1],method,surrogate_mode`, each varied parameter as `name [unit]`, `predicted_<score> [1]` and `predicted_<score>_sd [1]` for handling, comfort and total, `best_sample_index` and `best_sample_<score> [1]`, `verified_<score> [1]` (the simulator''s verification run), `baseline_<score> [1]`, `improvement_predicted_total [%]`, `improvement_verified_total [%]`, `probability_better_than_baseline [1]`, `n_samples` (of the fit). Scores are dimensionless (`[1]`). Empty cells where the JSON has null (no verification or baseline for external jobs). Numbers are written in their shortest round-trip form, so they parse back to the JSON values exactly.'
              example: |
                ratio_handling [1],ratio_comfort [1],method,surrogate_mode,front_spring_stiffness_n_per_m [N/m],...,n_samples
                0.8,0.2,weighted_sum,per_score,35000,...,20
        '304':
          $ref: '#/components/responses/NotModified'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/jobs/{id}/pareto:
    get:
      tags: [results]
      operationId: getPareto
      summary: The handling/comfort Pareto front
      description: 409 unless the job is `done`, or is an external job waiting for results whose first fit is stored (refitted as results arrive; `n_samples` says how many samples a fit used).
      parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/IfNoneMatch'
      - name: format
        in: query
        required: false
        description: '`json` (default) or `csv`. Without it, an `Accept` header naming `text/csv` and not `application/json` asks for CSV.'
        schema:
          type: string
          enum: [json, csv]
      responses:
        '200':
          description: Non-dominated evaluated samples and non-dominated surrogate optima of a 51-ratio sweep.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ParetoFront'
            text/csv:
              schema:
                type: string
                description: 'One row per point: `source,sample_index,ratio_handling [1],method`, each varied parameter as `name [unit]`, `handling [1],comfort [1],n_samples` (of the fit, on every row). Empty cells where the JSON has null. The weighted-sum gaps are JSON only.'
              example: |
                source,sample_index,ratio_handling [1],method,front_spring_stiffness_n_per_m [N/m],...,handling [1],comfort [1],n_samples
                evaluated,4,,,33725,...,0.91,0.35,20
        '304':
          $ref: '#/components/responses/NotModified'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/Timeout'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /v1/workers:
    get:
      tags: [workers]
      operationId: listWorkers
      summary: Connected workers and the task queue
      description: With `--nats`, the `sprung worker` processes heard from in the last 7 s (each sends a heartbeat every 2 s), the tasks queued and in flight per model, and the publish-to-stored latency of the last 10 000 results. Without it, `nats` is false and nothing is queued (samples are evaluated in the server).
      responses:
        '200':
          description: Workers and queue.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Workers'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '408':
          $ref: '#/components/responses/Timeout'
        '429':
          $ref: '#/components/responses/TooManyRequests'

components:
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: |
        A team's API key, sent as `Authorization: Bearer <key>`. Keys are created with
        `sprung team add NAME` (shown only once; `sprung team rotate NAME` replaces one,
        `sprung team revoke NAME` disables it). A server with no team defined and bound to a
        loopback address runs open and needs no key.
  parameters:
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      description: |
        Client-chosen key (1 to 255 visible ASCII characters, e.g. a UUID) making the
        submission safe to retry: a retry with the same key and body answers 202 with the job
        the first request created (header `idempotent-replayed: true`) instead of creating
        another; the same key with a different body answers 422. An invalid key answers 400.
      schema:
        type: string
        minLength: 1
        maxLength: 255
        pattern: ^[!-~]+$
      example: 3f1c2a9e-7b4d-4e0a-9c51-2d8e6f0b1a77
    IfNoneMatch:
      name: If-None-Match
      in: header
      required: false
      description: |
        Entity tags the client holds (from `ETag`), or `*`. When one matches the current body
        (weak comparison, RFC 9110 §13.1.2) the answer is 304 with no body. Any other value,
        of any length, is a tag that does not match: the body is served.
      schema:
        type: string
    JobId:
      name: id
      in: path
      required: true
      description: |
        Job id, a positive integer. Anything else, an id with no job, or another team's job
        answers 404.
      schema:
        type: integer
        format: int64
        minimum: 1
      example: 1
    ResultsIdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      description: |
        Client-chosen key (1 to 255 visible ASCII characters) making a result post safe to
        retry: a retry with the same key, path, content type and body stores nothing and
        answers the first answer (header `idempotent-replayed: true`), so a retried
        measurement is never counted as a repeat; the same key with anything else answers 422.
      schema:
        type: string
        minLength: 1
        maxLength: 255
        pattern: ^[!-~]+$
    SampleIndex:
      name: idx
      in: path
      required: true
      description: Index of the sample in the plan (0-based). An index the plan does not have answers 404.
      schema:
        type: integer
        minimum: 0
      example: 0
  headers:
    CacheControl:
      required: false
      description: |
        On every response. `no-store` (never cached), except on bodies with an `ETag` (a job,
        its samples and its results): `private, no-cache`, stored by the client only and
        revalidated with `If-None-Match` before each use.
      schema:
        type: string
        example: no-store
    ContentSecurityPolicy:
      required: false
      description: Security header on every response.
      schema:
        type: string
        example: default-src 'none'; frame-ancestors 'none'
    CrossOriginResourcePolicy:
      required: false
      description: Security header on every response.
      schema:
        type: string
        example: same-origin
    ETag:
      required: true
      description: |
        Weak entity tag of the JSON body (the first 128 bits of its SHA-256): it changes exactly
        when the body does. Weak because a compressed body (gzip or brotli, when `Accept-Encoding` asks) carries the same tag. Send it
        back in `If-None-Match` to get 304 while the body is unchanged.
      schema:
        type: string
        pattern: ^W/"[0-9a-f]{32}"$
      example: W/"3f1c9a0e2b7d4c5a8e6f0b1d2c3a4b5c"
    ReferrerPolicy:
      required: false
      description: Security header on every response.
      schema:
        type: string
        example: no-referrer
    RetryAfter:
      required: true
      description: Seconds to wait before retrying.
      schema:
        type: integer
        minimum: 1
      example: 1
    WWWAuthenticate:
      required: true
      description: The authentication scheme the server expects.
      schema:
        type: string
      example: Bearer realm="sprung"
    XContentTypeOptions:
      required: false
      description: Security header on every response.
      schema:
        type: string
        example: nosniff
    XFrameOptions:
      required: false
      description: Security header on every response.
      schema:
        type: string
        example: DENY
  responses:
    BadRequest:
      description: Malformed request (bad JSON syntax, unknown or invalid query parameter).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Conflict:
      description: The job is not in a state that allows this.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    InsufficientStorage:
      description: The database is full (disk or `--max-db-bytes`); nothing was stored.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    InternalError:
      description: The server could not complete the request (details are only logged).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    NotFound:
      description: No such job or model (another team's job answers exactly like a missing one).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    NotModified:
      description: The body the client holds (named by `If-None-Match`) is still current; no body.
      headers:
        ETag:
          $ref: '#/components/headers/ETag'
    PayloadTooLarge:
      description: The request body exceeds the server's limit (`--max-body-bytes`, default 262144 bytes).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Timeout:
      description: The request took longer than 60 s. The body is empty.
    TooManyRequests:
      description: |
        More requests for this key than the server's rate limit allows (`--rate-limit-per-s`
        per second, bursts of twice that). `Retry-After` says when to try again.
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unauthorized:
      description: |
        Missing, malformed (not `Bearer <key>`), unknown or revoked API key. A server in open
        mode answers requests without an `Authorization` header, but still checks one that is
        sent.
      headers:
        WWW-Authenticate:
          $ref: '#/components/headers/WWWAuthenticate'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unavailable:
      description: |
        The database cannot be written at the moment (read-only, I/O error, locked); nothing
        was stored. Retry after `Retry-After` seconds.
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unprocessable:
      description: |
        Well-formed JSON whose shape or values are invalid (`field` names the offending field,
        e.g. `parameters[1].low`, `plan.samples`), or an `Idempotency-Key` already used with a
        different request body (`field` is `Idempotency-Key`).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    UnsupportedMediaType:
      description: A body in a content type the route does not read (`field` is `Content-Type`).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
  schemas:
    Baseline:
      required: [parameters, handling, comfort, total]
      type: object
      description: The centre of the design box (the paper's baseline), simulated, with its scores (dimensionless).
      properties:
        parameters:
          type: array
          items:
            $ref: '#/components/schemas/ParameterValue'
        handling:
          type: number
        comfort:
          type: number
        total:
          type: number
    BestSample:
      required: [sample_index, handling, comfort, total]
      type: object
      description: The best evaluated sample for this ratio, with its scores (dimensionless).
      properties:
        sample_index:
          type: integer
          minimum: 0
        handling:
          type: number
        comfort:
          type: number
        total:
          type: number
    ConstraintSpec:
      required: [response]
      type: object
      description: A bound on a response that recommendations must respect, as sent and stored.
      properties:
        response:
          type: string
          description: Response name.
        confidence:
          type: [number, "null"]
          minimum: 0.5
          maximum: 0.999
          description: |-
            Posterior probability with which recommendations and predicted front points must
            meet the bounds (default 0.5, the surrogate mean meets them; 0.95 keeps the mean
            1.645 sd inside). Outside [0.5, 0.999] answers 422 naming
            `constraints[i].confidence`.
        max:
          type: [number, "null"]
          minimum: -1000000000000.0
          maximum: 1000000000000.0
          description: Largest allowed value, in the response's unit.
        min:
          type: [number, "null"]
          minimum: -1000000000000.0
          maximum: 1000000000000.0
          description: Smallest allowed value, in the response's unit.
      additionalProperties: false
    Curve:
      required: [x, y]
      type: object
      description: A curve y(x) for a `series` setting (a road profile, a steering-angle time series), linear between points and held at its end values outside them; units as the setting lists.
      properties:
        x:
          type: array
          description: Abscissae, strictly increasing.
          items:
            type: number
        y:
          type: array
          description: One value per abscissa.
          items:
            type: number
      additionalProperties: false
    CurveAxis:
      required: [name, unit, min_allowed, max_allowed]
      type: object
      description: 'An axis of a `series` setting: its name, unit and accepted range.'
      properties:
        name:
          type: string
          example: distance
        unit:
          type: string
          example: m
        min_allowed:
          type: number
        max_allowed:
          type: number
    DataSummary:
      required: [format, rows, samples, repeated_rows, inferred_bounds]
      type: object
      description: What a job's data held, as stored with the job.
      properties:
        format:
          type: string
          description: '`csv` or `rows`.'
          enum: [csv, rows]
        rows:
          type: integer
          minimum: 1
          description: Rows given.
        samples:
          type: integer
          minimum: 1
          description: Distinct parameter settings, the job's samples.
        repeated_rows:
          type: integer
          minimum: 0
          description: Rows that repeat an earlier row's parameter values, stored as repeated measurements.
        inferred_bounds:
          type: array
          description: |-
            Parameters that declared no bounds and took the smallest and largest value of the
            data.
          items:
            type: string
    Diagnostics:
      required: [loo_q2, loo_rmse, loo_max_abs_error, loo_coverage_95, variance_adequacy, log_marginal_likelihood, loo]
      type: object
      description: How well a surrogate predicts its own training samples.
      properties:
        loo_q2:
          type: [number, "null"]
          description: Leave-one-out coefficient of determination; null when the training scores do not vary.
        loo_rmse:
          type: number
          description: Leave-one-out root mean square error, in `output_unit`.
        loo_max_abs_error:
          type: number
          description: Largest absolute leave-one-out error, in `output_unit`.
        loo_coverage_95:
          type: number
          minimum: 0
          maximum: 1
          description: Fraction of samples inside their leave-one-out 95 % interval.
        variance_adequacy:
          type: number
          minimum: 0
          description: Mean squared standardised leave-one-out residual; about 1 when the predicted variances are calibrated.
        log_marginal_likelihood:
          type: number
          description: Concentrated log marginal likelihood of the standardised outputs.
        loo:
          type: array
          items:
            $ref: '#/components/schemas/LooPoint'
        supported:
          type: boolean
          description: Whether the data support the fit (no `warnings`).
        warnings:
          type: array
          description: 'Why the data may not support the fit: fewer than 2 samples per parameter + 1, training values that barely vary (relative spread below 1e-6), or LOO Q2 below 0.5.'
          items:
            type: string
    ExtendRequest:
      required: [samples, method]
      type: object
      properties:
        samples:
          type: integer
          minimum: 1
          description: |-
            How many samples to add; with the job's existing samples at most the samples-per-job
            limit (default 200).
        method:
          type: string
          enum: [space_filling, max_variance, expected_improvement]
        ratio:
          description: |-
            Required with (and only with) expected_improvement. Both weights strictly between 0 and
            1, summing to 1.
          oneOf:
          - type: string
            pattern: ^\s*[0-9.eE+-]+\s*:\s*[0-9.eE+-]+\s*$
            example: 0.8:0.2
          - $ref: '#/components/schemas/RatioSpec'
        seed:
          type: integer
          minimum: 0
          maximum: 9007199254740991
          description: |-
            Seed of the candidates and the pairing (default derived from the job's seed and the
            round).
      additionalProperties: false
    Extension:
      required: [round, method, ratio, samples, seed, sample_indices, created_at]
      type: object
      description: One extension of a job, as its `POST .../extend` answered it and `GET .../extensions` lists it.
      properties:
        round:
          type: integer
          minimum: 1
          description: 1 for the job's first extension, 2 for the next, ...
        method:
          type: string
          enum: [space_filling, max_variance, expected_improvement]
        ratio:
          anyOf:
          - $ref: '#/components/schemas/Ratio'
          - type: 'null'
        samples:
          type: integer
          minimum: 1
        seed:
          type: integer
          minimum: 0
        sample_indices:
          type: array
          items:
            type: integer
            minimum: 0
        created_at:
          type: string
          format: date-time
    ExtensionCreated:
      required: [job_id, extension, job]
      type: object
      description: '`POST /v1/jobs/{id}/extend` (202): the extension and the job it re-queued.'
      properties:
        job_id:
          type: integer
        extension:
          $ref: '#/components/schemas/Extension'
        job:
          $ref: '#/components/schemas/Job'
    ExtensionList:
      required: [job_id, samples_planned_first, extensions]
      type: object
      description: '`GET /v1/jobs/{id}/extensions`: the job''s extensions, oldest first.'
      properties:
        job_id:
          type: integer
        samples_planned_first:
          type: integer
          minimum: 0
          description: Samples of the job before its first extension.
        extensions:
          type: array
          items:
            $ref: '#/components/schemas/Extension'
    ExternalModel:
      required: [parameters, responses]
      type: object
      description: The declaration of an external model, as sent.
      example:
        parameters:
        - name: compression_knob
          high: 12
          low: 1
          scale: integer
          unit: '1'
        - name: rebound_knob
          high: 22
          low: 1
          scale: integer
          unit: '1'
        - name: spring_index
          levels: [1, 2, 3]
          unit: '1'
        responses:
        - name: lap_time_s
          unit: s
        - name: body_accel_rms
          unit: m/s^2
      properties:
        parameters:
          type: array
          minItems: 1
          description: At most `--max-parameters` (default 16), each name once.
          items:
            $ref: '#/components/schemas/ExternalParameter'
        responses:
          type: array
          minItems: 1
          maxItems: 32
          description: Responses the team measures.
          items:
            $ref: '#/components/schemas/ExternalResponse'
      additionalProperties: false
    ExternalParameter:
      required: [name, unit]
      type: object
      description: |-
        Either `low` and `high` (with an optional `scale`) or `levels`; bounds and levels within
        ±1e12. In a job created from `data`, missing bounds are the data's smallest and largest
        value.
      properties:
        name:
          type: string
          pattern: ^[A-Za-z0-9_.-]{1,64}$
          description: Name (letters, digits, `_`, `-`, `.`).
        unit:
          type: string
          minLength: 1
          maxLength: 32
          description: |-
            Unit symbol; `1` for a dimensionless index such as a knob position. No commas,
            brackets or quotes.
        high:
          type: [number, "null"]
          minimum: -1000000000000.0
          maximum: 1000000000000.0
          description: Upper bound.
        levels:
          type: [array, "null"]
          minItems: 2
          maxItems: 10000
          description: The allowed values, strictly increasing.
          items:
            type: number
        low:
          type: [number, "null"]
          minimum: -1000000000000.0
          maximum: 1000000000000.0
          description: Lower bound.
        scale:
          type: [string, "null"]
          description: As for built-in parameters; `integer` plans whole numbers only (knob positions).
          enum: [linear, log, integer, levels, null]
      additionalProperties: false
    ExternalResponse:
      required: [name, unit]
      type: object
      description: A response of an external model, as sent.
      properties:
        name:
          type: string
          pattern: ^[A-Za-z0-9_.-]{1,64}$
          description: Any name but `sample_index`, each once.
        unit:
          type: string
          minLength: 1
          maxLength: 32
          description: |-
            Unit symbol (no commas, brackets or quotes); results in CSV may repeat it in the
            header as `name [unit]`.
      additionalProperties: false
    ExternalSpec:
      required: [responses]
      type: object
      description: What an external job stores beyond its parameters.
      properties:
        responses:
          type: array
          description: The declared responses, in order.
          items:
            $ref: '#/components/schemas/ResponseSpec'
    FailSampleRequest:
      required: [reason]
      type: object
      example:
        reason: 'test aborted: red flag'
      properties:
        reason:
          type: string
          minLength: 1
          maxLength: 1000
      additionalProperties: false
    FrontPoint:
      required: [source, sample_index, ratio_handling, parameters, handling, comfort]
      type: object
      description: 'A point of the front: an evaluated sample or a surrogate optimum of the ratio sweep.'
      properties:
        source:
          type: string
          description: '`evaluated`: a simulated sample; `predicted`: a surrogate optimum of the ratio sweep.'
          enum: [evaluated, predicted]
        sample_index:
          type: [integer, "null"]
          minimum: 0
          description: Plan index of an evaluated point; null for predicted points.
        ratio_handling:
          type: [number, "null"]
          minimum: 0
          maximum: 1
          description: Handling weight whose optimum a predicted point is; null for evaluated points.
        parameters:
          type: array
          description: Varied parameters, each in its unit.
          items:
            $ref: '#/components/schemas/ParameterValue'
        handling:
          type: number
          description: Handling score (dimensionless; predicted mean for predicted points).
        comfort:
          type: number
          description: Comfort score (dimensionless; predicted mean for predicted points).
        method:
          type: [string, "null"]
          description: Scalarisation that found a predicted point; null for evaluated points.
          enum: [weighted_sum, tchebycheff, null]
    Health:
      required: [status]
      type: object
      description: '`GET /healthz`: the process answers.'
      properties:
        status:
          type: string
          const: ok
    Improvement:
      required: [predicted_total_percent, verified_total_percent, verified_handling_percent, verified_comfort_percent]
      type: object
      description: Percent change over the baseline, `100 * (new - baseline) / |baseline|`; null when the baseline score is 0 or the recommendation could not be verified.
      properties:
        predicted_total_percent:
          type: [number, "null"]
        verified_total_percent:
          type: [number, "null"]
        verified_handling_percent:
          type: [number, "null"]
        verified_comfort_percent:
          type: [number, "null"]
    Job:
      required: [id, status, model, progress, seed, request, request_error, sprung_version, error, cancel_requested, created_at, started_at, finished_at, updated_at, links]
      type: object
      description: |-
        A job: its state, progress, stored request and links (`GET /v1/jobs/{id}`, and the job
        in the answers of `POST /v1/jobs`, cancel, extend and result posts).
      properties:
        id:
          type: integer
          minimum: 1
        status:
          $ref: '#/components/schemas/JobStatus'
        model:
          type: string
        progress:
          $ref: '#/components/schemas/Progress'
        seed:
          type: integer
          minimum: 0
          maximum: 9007199254740991
          description: Seed actually used (also `request.seed`).
        request:
          type: object
          description: The stored, fully defaulted request (schema `JobSpec`); a job stored by a sprung whose options this one does not know (see `request_error`) is served as stored.
        request_error:
          type: [string, "null"]
          description: Null when this sprung reads the stored `request`. Otherwise why not, naming the job and the field (e.g. a kernel or noise name of another version), as the 409 of the job's extensions and extra ratios says; such a job is still served with its samples and stored results, and a queued one fails with this reason.
        sprung_version:
          type: string
          description: Version of sprung that created the job.
        error:
          type: [string, "null"]
          description: Why the job failed; null otherwise.
        cancel_requested:
          type: boolean
        created_at:
          type: string
          format: date-time
          description: RFC 3339, UTC.
        started_at:
          type: [string, "null"]
          format: date-time
          description: When evaluation started; null while queued.
        finished_at:
          type: [string, "null"]
          format: date-time
          description: When the job reached a final state; null before.
        updated_at:
          type: string
          format: date-time
        links:
          $ref: '#/components/schemas/JobLinks'
        awaiting_results:
          type: boolean
          description: An external job that is running, i.e. waiting for results to be posted.
      if:
        required: [request_error]
        properties:
          request_error:
            type: string
      then:
        properties:
          request:
            type: object
            description: The request as stored by the sprung that created the job.
      else:
        properties:
          request:
            $ref: '#/components/schemas/JobSpec'
    JobLinks:
      required: [self, samples, surrogates, recommendations, pareto]
      type: object
      description: Where a job's parts are.
      properties:
        self:
          type: string
          format: uri-reference
          example: /v1/jobs/1
        samples:
          type: string
          format: uri-reference
        surrogates:
          type: string
          format: uri-reference
        recommendations:
          type: string
          format: uri-reference
        pareto:
          type: string
          format: uri-reference
        responses:
          type: string
          format: uri-reference
          description: External jobs only; where to post results.
        pending_samples:
          type: string
          format: uri-reference
          description: External jobs only; the samples to run next.
    JobList:
      required: [jobs, total, limit, offset]
      type: object
      description: A page of the caller's jobs (`GET /v1/jobs`).
      properties:
        jobs:
          type: array
          description: Newest first.
          items:
            $ref: '#/components/schemas/Job'
        total:
          type: integer
          minimum: 0
          description: Number of jobs matching the filter.
        limit:
          type: integer
          minimum: 1
          maximum: 100
        offset:
          type: integer
          minimum: 0
    JobRequest:
      required: [model]
      type: object
      description: |-
        Body of `POST /v1/jobs`. Only `model` is required; every other field may be left out
        (or be null) to take the model's or the service's default. Unknown fields, and arrays
        or other values where an object belongs, are rejected (422). Integer fields also
        accept whole numbers written as floats (e.g. `20.0`).
      properties:
        model:
          type: string
          description: |-
            Model name, as listed by `GET /v1/models`: a built-in model (`ev-cornering`), a
            simulator command of the server's configuration file (its `name`, kind `command`;
            none unless the operator registered one), or `external` for a model the team runs
            itself (a car on a track, its own simulator), declared in `external`. An unknown
            name is refused (422) with the known ones listed.
          examples: [ev-cornering, external]
        parameters:
          type: [array, "null"]
          minItems: 1
          description: |-
            Parameters to vary (at least one, each at most once, and at most the server's
            `--max-parameters`, default 16; more answer 422). Default: all of the model's
            parameters with their default bounds. Parameters not listed are held at their
            nominal value (returned as the job's `request.fixed`).
          items:
            $ref: '#/components/schemas/ParamRequest'
        constraints:
          type: [array, "null"]
          maxItems: 8
          description: |-
            Bounds on responses that recommendations and the front must respect (paper 000
            minimises vibration subject to a maximum roll angle). Each constrained response gets
            its own surrogate unless the objectives already model it. 422 names an unknown
            response, an entry with neither max nor min, min >= max, a response listed twice, or
            more than 8 entries.
          items:
            $ref: '#/components/schemas/ConstraintSpec'
        data:
          description: |-
            Data the team already has, for model `external` only (422 `data` with any other
            model): the job is created from it instead of a plan. Either CSV text with a
            header row naming each declared parameter and response once (as `name` or `name
            [unit]`; a unit must match the declared one; columns in any order), then one row
            per measurement; or an array of objects with a number for each declared parameter
            and response. Rows with the same parameter values are repeats of one sample (the
            fit uses their mean). Every value must be finite, within its parameter's bounds, a
            whole number for scale `integer` and one of the levels for `levels`. A parameter
            that declares neither `low` nor `high` (nor levels) takes its bounds from the
            data's smallest and largest value (listed in the job's `request.data.inferred_bounds`).
            Errors answer 422 naming the cell: `data.line[n].<column>` (n the 1-based line of
            the text), `data.header[k]` (unknown, repeated or wrong-unit column), `data.header`
            (missing column), `data[i].<name>` for JSON rows, or `data` (no rows, more distinct
            settings than `--max-samples`, fewer than max(3, parameters + 1)). A body above
            `--max-body-bytes` answers 413. Such a job takes no `plan` beyond `plan.seed`
            (`plan.samples` absent or 0): it is stored `running` with its samples done in the
            creating transaction, fitted at once, and `done` after the fit. It takes no later
            results (409): a new job from all of the data gives the answer for more rows.
          anyOf:
          - type: string
            example: |
              compression_knob [1],spring_index [1],roll_angle_rms [rad],heave_acceleration_rms [m/s^2]
              3,1,0.0121,0.84
              3,1,0.0125,0.86
              9,2,0.0102,0.93
          - type: array
            minItems: 1
            items:
              type: object
              additionalProperties:
                type: number
          - type: 'null'
        external:
          description: |-
            Required with model `external` (422 with any other model): the parameters the team
            sets and the responses it measures. An external job takes no `parameters` or
            `vehicle` and needs `objectives` over its declared responses; its plan needs at
            least max(3, parameters + 1) samples. Its plan is stored at once and the job is
            `running` while it waits for results (it does not count against
            `--max-queued-jobs`).
          anyOf:
          - $ref: '#/components/schemas/ExternalModel'
          - type: 'null'
        objectives:
          description: Handling and comfort objectives. Default is the model's (the paper's).
          anyOf:
          - $ref: '#/components/schemas/ObjectivesSpec'
          - type: 'null'
        plan:
          description: Plan settings.
          anyOf:
          - $ref: '#/components/schemas/PlanRequest'
          - type: 'null'
        ratios:
          type: [array, "null"]
          minItems: 1
          maxItems: 101
          description: |-
            Handling:comfort ratios to recommend for: between 1 and 101, each summing to 1
            (tolerance 1e-9). Default: the nine ratios 0.1:0.9, 0.2:0.8, ..., 0.9:0.1.
          items:
            $ref: '#/components/schemas/RatioSpec'
        recommendation_method:
          type: [string, "null"]
          default: weighted_sum
          description: |-
            `weighted_sum` (the paper's: maximise w_h handling + w_c comfort), `tchebycheff`
            (augmented Tchebycheff distance to the utopia point, which also reaches concave
            stretches of the front) or `achievement` (augmented achievement scalarisation from
            the aspiration `reference_point`: an attainable aspiration gives a point that
            dominates it).
          enum: [weighted_sum, tchebycheff, achievement, null]
        reference_point:
          description: |-
            Aspiration scores for `recommendation_method` `achievement` (422 with any other
            method). Default is the nominal point's predicted scores.
          anyOf:
          - $ref: '#/components/schemas/ScoresSpec'
          - type: 'null'
        scenario:
          type: [string, "null"]
          maxLength: 64
          description: |-
            The built-in model's scenario (see `scenarios` of GET /v1/models/{name}); default its
            first. 422 for an unknown one or with model `external`.
        scenario_settings:
          type: [object, "null"]
          description: |-
            The scenario's settings by name, each a number in the setting's range, the name of one
            of its options, or for a `series` setting a curve `{"x": [...], "y": [...]}` (x
            strictly increasing; both within the setting's allowed ranges; 2 to `max_points`
            points); the others take their defaults. 422 names an unknown setting, a value of the
            wrong kind or out of range, and for a curve the point
            (`scenario_settings.road_profile.x[3]`).
          additionalProperties:
            oneOf:
            - type: number
            - type: string
              maxLength: 64
            - $ref: '#/components/schemas/Curve'
        surrogate:
          description: Surrogate settings.
          anyOf:
          - $ref: '#/components/schemas/SurrogateRequest'
          - type: 'null'
        vehicle:
          type: [object, "null"]
          description: |-
            Vehicle and scenario data overrides by name (see the model's `vehicle` list), each
            in that datum's unit and within its `min_allowed`..`max_allowed`.
          example:
            sprung_mass_kg: 250
          additionalProperties:
            type: number
      additionalProperties: false
    JobSpec:
      required: [model, parameters, fixed, vehicle, samples, criterion, iterations, seed, objectives, ratios, kernel, starts]
      type: object
      description: The validated, fully defaulted job request, as stored and executed.
      properties:
        model:
          type: string
          description: Model name.
        parameters:
          type: array
          description: Varied parameters, in plan-dimension order.
          items:
            $ref: '#/components/schemas/ParamSpec'
        fixed:
          type: object
          description: |-
            Parameters not varied, held at the value given in the request or else at their
            nominal value, by name, each in its unit.
          additionalProperties:
            type: number
        vehicle:
          type: object
          description: Full vehicle and scenario data (defaults with overrides), by name, each in its unit.
          additionalProperties:
            type: number
        samples:
          type: integer
          minimum: 3
          maximum: 1000
          description: Number of samples.
        criterion:
          type: string
          description: The plan criterion; `data` for a job created from data (no plan, `iterations` 0).
          enum: [maximin, correlation, discrepancy, random, centered, data]
        iterations:
          type: integer
          minimum: 0
          maximum: 1000000
          description: Plan optimiser swaps.
        seed:
          type: integer
          minimum: 0
          maximum: 9007199254740991
          description: Seed actually used.
        objectives:
          $ref: '#/components/schemas/ObjectivesSpec'
          description: Objectives.
        ratios:
          type: array
          description: Ratios.
          items:
            $ref: '#/components/schemas/RatioSpec'
        kernel:
          type: string
          description: |-
            Correlation; `auto`: chosen per process (see the surrogates' `model_selection`); the
            `_product` kernels are products over inputs of one-dimensional Matérn correlations.
            Jobs stored before `auto` existed keep the kernel they name.
          enum: [auto, matern52, matern32, se, matern52_product, matern32_product]
        starts:
          type: integer
          minimum: 1
          maximum: 64
          description: GP optimiser starts.
        constraints:
          type: array
          description: The job's constraints on responses (absent when none).
          items:
            $ref: '#/components/schemas/ConstraintSpec'
        data:
          description: What the data of a job created from data held (absent for planned jobs).
          anyOf:
          - $ref: '#/components/schemas/DataSummary'
          - type: 'null'
        external:
          description: |-
            The declared responses of an external job (absent for built-in models); its
            parameters are in `parameters`.
          anyOf:
          - $ref: '#/components/schemas/ExternalSpec'
          - type: 'null'
        mean_function:
          type: string
          default: constant
          description: '`auto`, `constant` or `linear` (absent in jobs stored before it existed).'
          enum: [auto, constant, linear]
        noise:
          type: string
          default: fixed
          description: '`fixed` or `estimated` (absent in jobs stored before it existed).'
          enum: [fixed, estimated]
        recommendation_method:
          type: string
          default: weighted_sum
          description: |-
            Scalarisation used for recommendations (absent in jobs stored by older versions,
            meaning weighted_sum).
          enum: [weighted_sum, tchebycheff, achievement]
        reference_point:
          description: Aspiration scores of the achievement method, when given.
          anyOf:
          - $ref: '#/components/schemas/ScoresSpec'
          - type: 'null'
        scenario:
          type: [string, "null"]
          description: |-
            The built-in model's scenario (absent when the job took the default, the model's
            first).
        scenario_settings:
          type: object
          description: Every setting of the scenario, defaults filled in (absent when it has none).
          additionalProperties:
            oneOf:
            - type: number
            - type: string
              maxLength: 64
            - $ref: '#/components/schemas/Curve'
        simulator:
          description: |-
            Jobs on a simulator command of the server's configuration file (absent otherwise).
            The command line is never stored with the job nor shown.
          anyOf:
          - $ref: '#/components/schemas/SimulatorSpec'
          - type: 'null'
        surrogate_mode:
          type: string
          default: per_score
          description: |-
            What the processes are fitted to (absent in jobs stored by older versions, meaning
            per_score).
          enum: [per_score, per_response]
    JobStatus:
      type: string
      description: |
        `queued` waiting for the runner; `running` samples being simulated, or for an
        external job, waiting for results to be posted (`awaiting_results`; its provisional
        surrogates, recommendations and front are served once enough samples are done); `fitting`
        surrogates, recommendations and front being computed; `done` results available;
        `failed` stopped by an error (see `error`); `cancelled` by a client.
      enum: [queued, running, fitting, done, failed, cancelled]
    LooPoint:
      required: [sample_index, observed, predicted, sd, standardised_residual]
      type: object
      description: Leave-one-out prediction of one training sample, in the surrogate's `output_unit`.
      properties:
        sample_index:
          type: integer
          minimum: 0
        observed:
          type: number
        predicted:
          type: number
        sd:
          type: number
        standardised_residual:
          type: number
    MainEffect:
      required: [input, unit, x, x_unit_box, mean, lo, hi]
      type: object
      description: One curve of a main effect.
      properties:
        input:
          type: string
        unit:
          type: string
          description: The parameter's unit, that of `x`.
        x:
          type: array
          description: Grid of the parameter's values (21 evenly spaced unit-box points, or each level of a discrete parameter), in `unit`.
          items:
            type: number
        x_unit_box:
          type: array
          items:
            type: number
        mean:
          type: array
          description: Posterior mean of the surrogate averaged over the other parameters with this one at `x`, in `output_unit`.
          items:
            type: [number, "null"]
        lo:
          type: array
          description: '`mean` - 1.96 posterior sd of that average.'
          items:
            type: [number, "null"]
        hi:
          type: array
          description: '`mean` + 1.96 posterior sd of that average.'
          items:
            type: [number, "null"]
    Model:
      required: [name, kind, title, source, parameters, vehicle, scenarios, responses, default_objectives, default_ratios]
      type: object
      description: 'A model: its parameters, vehicle data, scenarios, responses and defaults.'
      properties:
        name:
          type: string
          example: ev-cornering
        kind:
          $ref: '#/components/schemas/ModelKind'
          description: '`builtin`: compiled into sprung. `command`: a simulator command registered by the operator in the server''s configuration file (`[[simulator]]`), run once per sample with the parameters as JSON on stdin and the responses read as JSON from stdout; its command line is never shown. A command''s sample fails, with the reason in the sample''s `error`, on a non-zero exit ("the simulator exited with status N; stderr: ..."), a timeout ("timed out after T s: the simulator was killed"), or unreadable output ("unreadable simulator output: ..."); such a model has no vehicle data, its parameters'' allowed range is the configured one, and its `default_objectives` are null when the configuration gives none (jobs must then give objectives).'
        title:
          type: string
        source:
          type: string
          description: The paper the model comes from.
        parameters:
          type: array
          items:
            $ref: '#/components/schemas/ModelParameter'
        vehicle:
          type: array
          items:
            $ref: '#/components/schemas/VehicleDatum'
        scenarios:
          type: array
          description: The model's scenarios (manoeuvres, road inputs), the first being the default; each has its own settings, responses and default objectives.
          items:
            $ref: '#/components/schemas/Scenario'
        responses:
          type: array
          description: The default scenario's responses.
          items:
            $ref: '#/components/schemas/ModelResponse'
        default_objectives:
          anyOf:
          - $ref: '#/components/schemas/Objectives'
          - type: 'null'
        default_ratios:
          type: array
          items:
            $ref: '#/components/schemas/Ratio'
        concurrency:
          type: integer
          minimum: 1
          description: Commands only; most runs at once across all jobs.
        studies:
          type: array
          description: 'Built-in models: the papers'' studies as `POST /v1/jobs` bodies (the files of `examples/`), the model''s main one first. The browser''s study form starts from the first, so that submitting it unchanged runs the paper''s study.'
          items:
            required: [name, title, job]
            type: object
            description: A paper's study as a job body.
            properties:
              name:
                type: string
                description: The example's name, e.g. `004-quarter-car-hp`.
              title:
                type: string
                description: What the study reproduces.
              job:
                type: object
                description: The job body.
        timeout_s:
          type: number
          description: Commands only; seconds one run may take before it is killed.
    ModelCandidate:
      required: [kernel, mean_function, loo_log_predictive_density, log_marginal_likelihood]
      type: object
      description: A model the automatic choice tried, with its criterion values.
      properties:
        kernel:
          type: string
          enum: [matern52, matern32, se, matern52_product, matern32_product]
        mean_function:
          type: string
          enum: [constant, linear]
        loo_log_predictive_density:
          type: [number, "null"]
          description: Mean leave-one-out log predictive density per training point, of the standardised outputs (the criterion; higher is better); null when the candidate could not be fitted.
        log_marginal_likelihood:
          type: [number, "null"]
          description: The candidate's concentrated log marginal likelihood, for comparison (not the criterion).
        cv_gain_over_reference:
          type: [number, "null"]
          description: 'This candidate''s gain over the reference in the guard''s refitted cross-validation (`guard.cv_folds` folds, both models refitted without each fold): the mean over training points of the paired differences of held-out log density. Null when the guard did not need it (the reference, a riskier candidate that failed the first test, or one ranked below the chosen model). Absent in fits stored before the cross-validation existed.'
        cv_gain_standard_error:
          type: [number, "null"]
          description: Standard error of that mean.
        cv_standardised_rms:
          type: [number, "null"]
          description: 'The rms of this candidate''s standardised residuals (y - mean) / sd on the held-out points of that cross-validation: 1 for calibrated intervals. Null when it was not run.'
        gain_over_reference:
          type: [number, "null"]
          description: Mean over training points of the paired differences of LOO log density between this candidate and the reference (the first candidate, Matérn 5/2 with a constant mean); null for the reference itself and for candidates that could not be fitted. Absent in fits stored before the guard existed.
        gain_standard_error:
          type: [number, "null"]
          description: Standard error of that mean (sample sd of the differences over √n).
    ModelKind:
      type: string
      description: Built-in models are compiled in; `command` models are run as configured processes.
      enum: [builtin, command]
    ModelList:
      required: [models]
      type: object
      description: '`GET /v1/models`: the built-in models, then the configured simulator commands.'
      properties:
        models:
          type: array
          items:
            $ref: '#/components/schemas/Model'
    ModelParameter:
      required: [name, unit, description, default_low, default_high, nominal, min_allowed, max_allowed]
      type: object
      description: A parameter a job may vary.
      properties:
        name:
          type: string
          example: front_spring_stiffness_n_per_m
        unit:
          type: string
          description: SI unit symbol of every value below.
          example: N/m
        description:
          type: string
        default_low:
          type: number
          description: Default lower bound, in `unit`.
        default_high:
          type: number
          description: Default upper bound, in `unit`.
        nominal:
          type: number
          description: Value used when the parameter is not varied, in `unit`.
        min_allowed:
          type: number
          description: Smallest accepted bound, in `unit`.
        max_allowed:
          type: number
          description: Largest accepted bound, in `unit`.
        levels:
          type: array
          description: Simulator commands with scale `levels` only; the configured levels.
          items:
            type: number
        scale:
          type: string
          description: Simulator commands only; the configured scale, used when a job does not give one.
          enum: [linear, log, integer, levels]
    ModelResponse:
      required: [name, unit, description]
      type: object
      description: A raw response the model returns.
      properties:
        name:
          type: string
          example: roll_angle_rms
        unit:
          type: string
          example: rad
        description:
          type: string
    ModelSelection:
      required: [criterion, chosen, runner_up, candidates]
      type: object
      description: The automatic model choice of a process.
      properties:
        criterion:
          type: string
          enum: [loo_log_predictive_density]
        chosen:
          $ref: '#/components/schemas/ModelCandidate'
        runner_up:
          anyOf:
          - $ref: '#/components/schemas/ModelCandidate'
          - type: 'null'
        candidates:
          type: array
          description: Every candidate, in the order tried.
          items:
            $ref: '#/components/schemas/ModelCandidate'
        criterion_description:
          type: string
        guard:
          required: [rule, threshold_standard_errors, reference, best_by_criterion, gain, standard_error, decided, kept_reference, refitted_loo]
          type: object
          description: 'How the guard against over-confident models decided (absent in fits stored before it existed): a candidate riskier than the reference (a smoother kernel, a product form of another smoothness where the reference is isotropic, or more mean terms) replaces it only when its gain exceeds `threshold_standard_errors` standard errors (a one-sided paired t test at 5 %) and it passes that test on the held-out log densities of a refitted `cv_folds`-fold cross-validation too, with held-out standardised residuals of rms at most `cv_rms_limit` (or the reference''s, if larger); a rougher kernel (Matérn 3/2) needs only a positive gain in that cross-validation, and the other form of the reference''s kernel (the product Matérn 5/2 beside Matérn 5/2) a gain there of more than one standard error; the chosen model is the highest criterion value that clears the guard. Fits stored before 2026-12-17 guarded only smoother kernels and linear means, without the cross-validation; fits stored before 2026-12-18 guarded the product Matérn 5/2 as riskier than Matérn 5/2.'
          properties:
            rule:
              type: string
              enum: [paired_t_test_one_sided_5_percent]
            threshold_standard_errors:
              type: number
              description: The 0.95 quantile of Student's t with n - 1 degrees of freedom.
            reference:
              anyOf:
              - $ref: '#/components/schemas/ModelCandidate'
              - type: 'null'
            best_by_criterion:
              $ref: '#/components/schemas/ModelCandidate'
            gain:
              type: [number, "null"]
              description: The best candidate's gain over the reference (null when it is the reference).
            standard_error:
              type: [number, "null"]
            decided:
              type: boolean
              description: Whether the guard passed over the best candidate by the criterion.
            kept_reference:
              type: boolean
              description: Whether the chosen model is the reference although another had a higher criterion value.
            refitted_loo:
              type: boolean
              description: Whether the LOO densities were computed with the hyperparameters re-estimated without each point (up to 40 points) rather than in closed form.
            description:
              type: string
            cv_folds:
              type: integer
              minimum: 2
              description: Folds of that cross-validation (a seeded random partition of the training points).
            cv_rms_limit:
              type: number
              description: 'The largest held-out rms a riskier candidate may have (or the reference''s, if larger): 1.96 / 1.645 = 1.19, the rms at which Gaussian errors fall within ±1.96 sd 90 % of the time.'
            refitted_cv:
              type: boolean
              description: Whether the guard ran its refitted cross-validation for at least one candidate (absent in fits stored before it existed).
        selected_on_samples:
          type: [integer, "null"]
          minimum: 1
          description: With more than 300 samples the candidates are compared on a seeded random subset of 300 (their criterion values are then of that subset) and only the chosen model is fitted to every sample, from the subset's optimum; null when they were compared on all the samples.
    Objectives:
      required: [handling, comfort]
      type: object
      description: A score's terms.
      properties:
        handling:
          type: array
          items:
            $ref: '#/components/schemas/Term'
        comfort:
          type: array
          items:
            $ref: '#/components/schemas/Term'
    ObjectivesSpec:
      required: [handling, comfort]
      type: object
      description: |-
        Handling and comfort scores, each a weighted sum of min-max normalised responses
        (dimensionless). A `minimize` term contributes `weight * (1 - normalised)`.
      properties:
        handling:
          type: array
          minItems: 1
          description: Handling terms.
          items:
            $ref: '#/components/schemas/TermSpec'
        comfort:
          type: array
          minItems: 1
          description: Comfort terms.
          items:
            $ref: '#/components/schemas/TermSpec'
      additionalProperties: false
    ParamRequest:
      required: [name]
      type: object
      description: |-
        A model parameter to vary, or to hold at a `value`. Bounds are in the parameter's unit
        (see the model's `parameters[].unit`), must lie within its `min_allowed`..`max_allowed`,
        and `low` must be below `high`. A `levels` parameter takes one of the listed values
        (strictly increasing, 2 to 10000 of them; give no `low`/`high`); an `integer` one any
        whole number from `low` to `high`. The plan puts each discrete parameter's samples on
        its levels as evenly as the sample count allows (distinct levels when there are at
        least as many levels as samples), and recommendations are rounded to levels.
      properties:
        name:
          type: string
          description: Model parameter name, e.g. `front_spring_stiffness_n_per_m`.
          example: front_spring_stiffness_n_per_m
        value:
          type: [number, "null"]
          description: |-
            Holds the parameter at this value (in its unit) instead of varying it; then give
            no low, high, scale or levels. Returned in the job's `request.fixed`.
        high:
          type: [number, "null"]
          description: Upper bound in the parameter's unit. Default is the model's `default_high`.
        levels:
          type: [array, "null"]
          minItems: 2
          maxItems: 10000
          description: Allowed values in the parameter's unit, strictly increasing.
          example: [20000, 25000, 30000]
          items:
            type: number
        low:
          type: [number, "null"]
          description: Lower bound in the parameter's unit. Default is the model's `default_low`.
        scale:
          type: [string, "null"]
          default: linear
          description: |-
            `linear` (uniform between the bounds), `log` (uniform in the logarithm, for a
            quantity spanning decades; needs low > 0), `integer` (whole numbers low..high;
            whole-number bounds), `levels` (the values in `levels`; implied when `levels` is
            given).
          enum: [linear, log, integer, levels, null]
      additionalProperties: false
    ParamSpec:
      required: [name, unit, low, high]
      type: object
      description: A varied parameter with its bounds in `unit`.
      properties:
        name:
          type: string
          description: Name.
        unit:
          type: string
          description: SI unit symbol of the bounds.
        low:
          type: number
          description: Lower bound in `unit`.
        high:
          type: number
          description: Upper bound in `unit`.
        levels:
          type: [array, "null"]
          description: The allowed values of a `levels` parameter, in `unit`.
          items:
            type: number
        scale:
          type: string
          default: linear
          description: |-
            How the plan's unit interval maps to the parameter (absent in jobs stored by older
            versions, meaning linear).
          enum: [linear, log, integer, levels]
    ParameterValue:
      required: [name, value, unit]
      type: object
      description: A varied parameter's value in its unit.
      properties:
        name:
          type: string
        value:
          type: number
          description: Value in `unit`.
        unit:
          type: string
          description: SI unit symbol, e.g. `N/m`.
    ParetoFront:
      required: [job_id, score_unit, sweep_ratios, points]
      type: object
      description: |-
        `GET /v1/jobs/{id}/pareto`: the stored front with its job's id (the schema of what
        `http` writes: `"job_id"` put before the stored front's keys).
      properties:
        job_id:
          type: integer
        score_unit:
          type: string
        sweep_ratios:
          type: integer
          minimum: 0
          description: Number of handling weights in the sweep (0, 0.02, ..., 1).
          example: 51
        points:
          type: array
          items:
            $ref: '#/components/schemas/FrontPoint'
        n_samples:
          type: integer
          minimum: 3
          description: Samples the surrogates behind the front were fitted to.
        weighted_sum_gaps:
          type: array
          description: Stretches between two adjacent sweep ratios that the weighted sum jumps over, where Tchebycheff finds non-dominated points below the chord joining the two weighted-sum optima (unreachable by any weighted sum).
          items:
            required: [ratio_handling_from, ratio_handling_to, from, to, unsupported_points]
            type: object
            description: A stretch between two adjacent sweep ratios that the weighted sum jumps over.
            properties:
              ratio_handling_from:
                type: number
              ratio_handling_to:
                type: number
              from:
                required: [handling, comfort]
                type: object
                description: A handling and a comfort score (dimensionless).
                properties:
                  handling:
                    type: number
                  comfort:
                    type: number
              to:
                required: [handling, comfort]
                type: object
                description: A handling and a comfort score (dimensionless).
                properties:
                  handling:
                    type: number
                  comfort:
                    type: number
              unsupported_points:
                type: integer
                minimum: 1
              detail:
                type: string
    PlanRequest:
      type: object
      description: Latin-hypercube plan settings.
      properties:
        criterion:
          type: [string, "null"]
          default: maximin
          description: |-
            `maximin` optimises the design for its smallest inter-point distance
            (Morris-Mitchell φ_p), `correlation` for the smallest sum of squared column
            correlations, `discrepancy` for the smallest centred L2 discrepancy, each by the
            enhanced stochastic evolutionary algorithm (Jin, Chen and Sudjianto 2005); `random`
            keeps the first draw (a random point in each stratum); `centered` puts every point
            at the centre of its strata. Every design has one point per stratum in every
            dimension.
          enum: [maximin, correlation, discrepancy, random, centered, null]
        iterations:
          type: [integer, "null"]
          minimum: 0
          maximum: 1000000
          default: 10000
          description: Candidate exchanges the plan optimiser evaluates (its budget).
        samples:
          type: [integer, "null"]
          minimum: 0
          maximum: 1000
          default: 20
          description: |-
            Number of samples to plan and simulate, at least 3. The server's maximum is configurable
            (`--max-samples`, default 200, never above 1000); more answer 422. A job created
            from `data` has no plan: leave it out or give 0.
        seed:
          type: [integer, "null"]
          minimum: 0
          maximum: 9007199254740991
          description: |-
            Random seed (at most 2^53 - 1). Default is a fresh seed, which is stored and
            returned so the job stays reproducible.
      additionalProperties: false
    PredictedScores:
      required: [handling, comfort, total]
      type: object
      properties:
        handling:
          $ref: '#/components/schemas/Prediction'
        comfort:
          $ref: '#/components/schemas/Prediction'
        total:
          $ref: '#/components/schemas/Prediction'
    Prediction:
      required: [mean, sd]
      type: object
      description: Surrogate posterior mean and standard deviation of a score (dimensionless).
      properties:
        mean:
          type: number
        sd:
          type: number
          minimum: 0
    Problem:
      required: [type, title, status, detail]
      type: object
      description: RFC 9457 problem details.
      properties:
        type:
          type: string
          description: Always `about:blank`.
          example: about:blank
        title:
          type: string
          description: Short summary of the status, e.g. `Invalid request`.
        status:
          type: integer
          minimum: 0
          maximum: 65535
          description: The HTTP status code.
        detail:
          type: string
          description: What is wrong and what is allowed.
        field:
          type: string
          description: Path of the offending field or query parameter, e.g. `parameters[1].low`, `ratios[0]`, `limit`. Absent when the error concerns no single field.
    Progress:
      required: [samples_pending, samples_done, samples_failed, samples_total, fraction]
      type: object
      description: How far a job's samples are.
      properties:
        samples_pending:
          type: integer
          minimum: 0
          description: Samples not evaluated (simulated or measured) yet.
        samples_done:
          type: integer
          minimum: 0
          description: Samples simulated successfully.
        samples_failed:
          type: integer
          minimum: 0
          description: Samples whose simulation failed.
        samples_total:
          type: integer
          minimum: 0
          description: Samples planned.
        fraction:
          type: number
          minimum: 0
          maximum: 1
          description: (done + failed) / total; 0 when nothing is planned.
        samples_in_flight:
          type: integer
          minimum: 0
          description: 'With `--nats`, in `GET /v1/jobs/{id}` only: pending samples a worker is evaluating now.'
    Ratio:
      required: [handling, comfort]
      type: object
      description: A handling:comfort weight pair summing to 1.
      properties:
        handling:
          type: number
          minimum: 0
          maximum: 1
        comfort:
          type: number
          minimum: 0
          maximum: 1
    RatioSpec:
      required: [handling, comfort]
      type: object
      description: A handling:comfort weight pair; the two weights must sum to 1 (tolerance 1e-9).
      properties:
        handling:
          type: number
          minimum: 0
          maximum: 1
          description: Handling weight.
        comfort:
          type: number
          minimum: 0
          maximum: 1
          description: Comfort weight.
      additionalProperties: false
    Readiness:
      required: [database, runner]
      type: object
      description: '`GET /readyz` (200 when both are true, 503 otherwise).'
      properties:
        database:
          type: boolean
          description: Whether the database answers.
        runner:
          type: boolean
          description: Whether the job runner thread is alive.
    Recommendation:
      required: [ratio, method, surrogate_mode, parameters, predicted, best_sample, verification, baseline, improvement_over_baseline, score_unit]
      type: object
      description: The recommended setting for one ratio, as stored at the fit and served.
      properties:
        ratio:
          $ref: '#/components/schemas/Ratio'
        method:
          type: string
          description: Scalarisation that chose the point (the job's recommendation_method).
          enum: [weighted_sum, tchebycheff, achievement]
        surrogate_mode:
          type: string
          enum: [per_score, per_response]
        parameters:
          type: array
          description: Recommended values of the varied parameters, each in its unit.
          items:
            $ref: '#/components/schemas/ParameterValue'
        predicted:
          $ref: '#/components/schemas/PredictedScores'
        best_sample:
          $ref: '#/components/schemas/BestSample'
        verification:
          description: Scores of a simulation at the recommended point (with the samples' normalisation); null when that simulation failed.
          anyOf:
          - $ref: '#/components/schemas/Scores'
          - type: 'null'
        baseline:
          description: Null when the baseline simulation failed.
          anyOf:
          - $ref: '#/components/schemas/Baseline'
          - type: 'null'
        improvement_over_baseline:
          description: Null when there is no baseline.
          anyOf:
          - $ref: '#/components/schemas/Improvement'
          - type: 'null'
        score_unit:
          type: string
          description: What every score is measured in (dimensionless, min-max normalised).
        constraints:
          type: array
          description: The job's constraints at the recommended point (empty without constraints). The point meets each with the constraint's confidence on the surrogate (a quadratic-penalty continuation on mean + Φ⁻¹(confidence)·sd); with the default 0.5 a point on a bound holds it with probability about 0.5, so read `probability_satisfied` and `verified_violated`, or ask for a higher `confidence`.
          items:
            required: [response, unit, bound, value, predicted, predicted_margin, probability_satisfied, confidence, margin_at_confidence, verified_value, verified_violated]
            type: object
            description: A constraint of the job at a recommended point.
            properties:
              response:
                type: string
              unit:
                type: string
              bound:
                type: string
                enum: [max, min]
              value:
                type: number
                description: The bound, in the response's unit.
              predicted:
                $ref: '#/components/schemas/Prediction'
              predicted_margin:
                type: number
                description: bound - mean (max) or mean - bound (min), in the response's unit; positive when it holds.
              probability_satisfied:
                type: number
                minimum: 0
                maximum: 1
              confidence:
                type: number
                minimum: 0.5
                maximum: 1
                description: The constraint's required probability (0.5 unless the job set it).
              margin_at_confidence:
                type: number
                description: predicted_margin - Φ⁻¹(confidence)·sd, in the response's unit; the point meets the constraint on the surrogate when it is not negative (within 1e-4 of the response's span over the samples).
              verified_value:
                type: [number, "null"]
                description: The verification run's value (null for external models).
              verified_violated:
                type: [boolean, "null"]
                description: True when the verification run broke the constraint.
        feasible_on_surrogate:
          type: boolean
          description: False when no point of the space meets the constraints on the surrogate; the point is then the least infeasible found.
        method_description:
          type: string
        n_samples:
          type: integer
          minimum: 3
          description: Samples the surrogates behind this recommendation were fitted to.
        probability_better_than_baseline:
          type: number
          minimum: 0
          maximum: 1
          description: Probability under the surrogates that the weighted total at the recommended point exceeds the nominal point's, from each process's posterior covariance between the two points (handling and comfort processes taken as independent).
        reference_point:
          description: The utopia point (tchebycheff) or aspiration point (achievement) the scalarisation measured from; null for the weighted sum.
          anyOf:
          - $ref: '#/components/schemas/ScoresSpec'
          - type: 'null'
        surrogate_mode_description:
          type: string
        verification_note:
          type: [string, "null"]
          description: External jobs and jobs on a simulator command; why there is no verification, baseline or improvement (sprung cannot run an external model, and does not run a command at recommended settings).
    RecommendationList:
      required: [job_id, recommendations]
      type: object
      description: |-
        `GET /v1/jobs/{id}/recommendations`: the stored recommendations (as their sprung stored
        them), or those of the asked `ratios`.
      properties:
        job_id:
          type: integer
        recommendations:
          type: array
          items:
            $ref: '#/components/schemas/Recommendation'
    ResponseSpec:
      required: [name, unit]
      type: object
      description: A declared response with its unit, as stored.
      properties:
        name:
          type: string
          description: Name.
        unit:
          type: string
          description: Unit.
    ResponseValue:
      required: [name, value, unit]
      type: object
      description: One raw response value.
      properties:
        name:
          type: string
          description: Response name.
        value:
          type: number
          description: Value in `unit`.
        unit:
          type: string
          description: SI unit symbol.
    ResultsBatchRequest:
      required: [results]
      type: object
      properties:
        results:
          type: array
          minItems: 1
          items:
            required: [sample_index, responses]
            type: object
            properties:
              sample_index:
                type: integer
                minimum: 0
              responses:
                type: object
                additionalProperties:
                  type: number
            additionalProperties: false
      additionalProperties: false
    ResultsRecorded:
      required: [job_id, recorded, job]
      type: object
      description: The answer of results posted for samples (`POST .../responses`).
      properties:
        job_id:
          type: integer
        recorded:
          type: array
          description: One entry per stored row, in order.
          items:
            required: [sample_index, repeat]
            type: object
            description: |-
              One stored measurement of a result post, as answered (`recorded`, one per stored row, in
              order) and replayed for its Idempotency-Key.
            properties:
              sample_index:
                type: integer
                minimum: 0
              repeat:
                type: integer
                minimum: 1
                description: 1 for a sample's first measurement, 2 for its first repeat, ...
        job:
          $ref: '#/components/schemas/Job'
    Sample:
      required: [index, status, params, parameters, unit, responses, error, evaluated_at]
      type: object
      description: A planned sample and, once evaluated, its responses.
      properties:
        index:
          type: integer
          minimum: 0
          description: Index in the plan.
        status:
          $ref: '#/components/schemas/SampleStatus'
        params:
          type: object
          description: Varied parameters by name, each in its unit (see `parameter_units`).
          additionalProperties:
            type: number
        parameters:
          type: array
          description: 'The same setting as `params`, as a list of `{name, unit, value}` in the job''s parameter order: the shape recommendations and the front use.'
          items:
            $ref: '#/components/schemas/ParameterValue'
        unit:
          type: array
          description: Unit-box coordinates as planned (dimensionless, one per varied parameter).
          items:
            type: number
        responses:
          type: array
          description: Raw responses; empty until the sample is done.
          items:
            $ref: '#/components/schemas/ResponseValue'
        error:
          type: [string, "null"]
          description: Why the simulation failed; null otherwise.
        evaluated_at:
          type: [string, "null"]
          format: date-time
          description: When the sample was evaluated; null while pending.
        feasible:
          type: [boolean, "null"]
          description: Whether a done sample's responses meet every constraint of the job (true when it has none); null when `scores` is.
        repeats:
          type: integer
          minimum: 1
          description: External jobs, once measured; how many measurements were posted. `responses` are their means.
        scores:
          required: [handling, comfort]
          type: [object, "null"]
          description: 'A done sample''s handling and comfort scores under the job''s objectives (dimensionless: weighted sums of responses min-max normalised over the job''s done samples, 1 = best sample on every term); the scores the fit is trained on. Null for pending and failed samples, and when the list is filtered by a status other than `done` (the normalisation needs every done sample).'
          properties:
            handling:
              type: number
            comfort:
              type: number
        warnings:
          type: array
          description: 'States of a done sample''s run outside the range where the built-in model''s physics hold, read from its responses (so samples stored before this field get them too): `cavitation` when his-full-car''s oil cavitated: a line or chamber stood at the 1 kPa floor holding vapour (or, with its `oil` setting `tension` and in samples stored before the floor, went below it); `tyre_lift_off` when a wheel''s load fell to 0 (quarter-car-hp''s road profile, three-axle-ihp''s lane changes); `strut_at_stop` when quarter-car-hp''s strut went past its stroke or below full extension onto its (assumed) end stops. Empty for most samples, and for simulator-command and external jobs. The samples CSV lists their names in its `warnings` column, `;` between them.'
          items:
            required: [name, message]
            type: object
            description: A state of the sample's run outside the model's valid range.
            properties:
              name:
                type: string
                description: What left its range, e.g. `cavitation`.
              message:
                type: string
                description: What happened, with the value and the limit.
    SampleFailed:
      required: [job_id, recorded, job]
      type: object
      description: The answer of `POST .../samples/{idx}/fail`.
      properties:
        job_id:
          type: integer
        recorded:
          required: [sample_index, status, error]
          type: object
          description: A sample marked failed, as answered and replayed.
          properties:
            sample_index:
              type: integer
              minimum: 0
            status:
              type: string
              enum: [failed]
            error:
              type: string
        job:
          $ref: '#/components/schemas/Job'
    SampleList:
      required: [job_id, parameter_units, samples]
      type: object
      description: '`GET /v1/jobs/{id}/samples`.'
      properties:
        job_id:
          type: integer
        parameter_units:
          type: [object, "null"]
          description: Unit symbol of each varied parameter, by name.
          additionalProperties:
            type: string
        samples:
          type: array
          description: By plan index.
          items:
            $ref: '#/components/schemas/Sample'
    SampleResponsesRequest:
      required: [responses]
      type: object
      example:
        responses:
          body_accel_rms: 0.82
          lap_time_s: 12.31
      properties:
        responses:
          type: object
          description: One finite value per declared response, by name, in the declared unit.
          additionalProperties:
            type: number
      additionalProperties: false
    SampleStatus:
      type: string
      enum: [pending, done, failed]
    Scenario:
      required: [name, description, settings, responses, default_objectives]
      type: object
      description: A scenario of a built-in model (a manoeuvre, a road input).
      properties:
        name:
          type: string
          example: road-step
        description:
          type: string
        settings:
          type: array
          items:
            description: A scenario setting a job may give (`scenario_settings`), by its kind.
            oneOf:
            - required: [kind, name, unit, description, default, min_allowed, max_allowed]
              type: object
              description: A number in `unit`.
              properties:
                kind:
                  type: string
                  const: number
                name:
                  type: string
                unit:
                  type: string
                description:
                  type: string
                default:
                  type: number
                min_allowed:
                  type: number
                max_allowed:
                  type: number
            - required: [kind, name, description, options, default]
              type: object
              description: One of `options`.
              properties:
                kind:
                  type: string
                  const: choice
                name:
                  type: string
                description:
                  type: string
                options:
                  type: array
                  items:
                    type: string
                default:
                  type: string
            - required: [kind, name, description, x, y, max_points, default]
              type: object
              description: A curve y(x) (see `Curve`).
              properties:
                kind:
                  type: string
                  const: series
                name:
                  type: string
                description:
                  type: string
                x:
                  $ref: '#/components/schemas/CurveAxis'
                y:
                  $ref: '#/components/schemas/CurveAxis'
                max_points:
                  type: integer
                  minimum: 2
                default:
                  $ref: '#/components/schemas/Curve'
        responses:
          type: array
          items:
            $ref: '#/components/schemas/ModelResponse'
        default_objectives:
          $ref: '#/components/schemas/Objectives'
    Scores:
      required: [handling, comfort, total]
      type: object
      description: Scores (dimensionless); `total` is the ratio-weighted sum.
      properties:
        handling:
          type: number
        comfort:
          type: number
        total:
          type: number
    ScoresSpec:
      required: [handling, comfort]
      type: object
      description: |-
        Handling and comfort scores (dimensionless, min-max normalised over the samples; 1 = best
        sample on every term).
      properties:
        handling:
          type: number
          minimum: -1000.0
          maximum: 1000.0
          description: Handling score.
        comfort:
          type: number
          minimum: -1000.0
          maximum: 1000.0
          description: Comfort score.
      additionalProperties: false
    Sensitivity:
      required: [method, inputs, first_order, first_order_sd, total, total_sd, variance, base_rows, main_effects]
      type: object
      description: Variance-based sensitivity of the surrogate's posterior mean over the job's parameter box, each parameter uniform on its unit-box coordinate (over its levels when discrete) and independent (`method` says how it is estimated). Absent in fits stored before it existed.
      properties:
        method:
          type: string
        inputs:
          type: array
          description: Parameter names, the order of every array below.
          items:
            type: string
        first_order:
          type: array
          description: 'First-order Sobol index S_i of each parameter: the share of the output variance its main effect explains (dimensionless, 0 to 1 up to estimation error).'
          items:
            type: [number, "null"]
        first_order_sd:
          type: array
          description: 'Standard deviation of each S_i: the surrogate''s uncertainty (posterior sample paths) and the Monte Carlo error (bootstrap) combined.'
          items:
            type: [number, "null"]
        total:
          type: array
          description: 'Total Sobol index ST_i: the share of the variance that involves the parameter, interactions included (dimensionless).'
          items:
            type: [number, "null"]
        total_sd:
          type: array
          items:
            type: [number, "null"]
        variance:
          type: [number, "null"]
          description: Variance of the posterior mean over the box, in `output_unit` squared.
        base_rows:
          type: integer
          minimum: 0
          description: Base rows of the pick-freeze estimates.
        main_effects:
          type: array
          description: One curve per parameter, in `inputs` order.
          items:
            $ref: '#/components/schemas/MainEffect'
    SimulateRequest:
      type: object
      description: '`POST /v1/models/{name}/simulate` body: one run of a built-in model.'
      properties:
        parameters:
          type: [object, "null"]
          description: Parameter values by name, each within the parameter's allowed range.
          additionalProperties:
            type: number
        scenario:
          type: [string, "null"]
          maxLength: 64
          description: The scenario (see `scenarios` of GET /v1/models/{name}); default its first.
        scenario_settings:
          type: [object, "null"]
          description: 'The scenario''s settings by name: a number, an option''s name, or a curve.'
          additionalProperties:
            oneOf:
            - type: number
            - type: string
              maxLength: 64
            - $ref: '#/components/schemas/Curve'
        traces:
          type: [boolean, "null"]
          description: Whether to return the model's traces (curves for plots).
        vehicle:
          type: [object, "null"]
          description: Vehicle-data overrides by name.
          additionalProperties:
            type: number
      additionalProperties: false
    SimulateResult:
      required: [model, scenario, parameters, responses, traces, elapsed_ms]
      type: object
      description: '`POST /v1/models/{name}/simulate`: one run''s parameters and responses in their units, its traces when asked, and the time it took.'
      properties:
        model:
          type: string
        scenario:
          type: string
        parameters:
          type: array
          items:
            $ref: '#/components/schemas/ResponseValue'
        responses:
          type: array
          items:
            $ref: '#/components/schemas/ResponseValue'
        traces:
          type: array
          items:
            required: [name, x_label, y_label, x, y]
            type: object
            description: A time or distance history of a run.
            properties:
              name:
                type: string
              x_label:
                type: string
              y_label:
                type: string
              x:
                type: array
                items:
                  type: number
              y:
                type: array
                items:
                  type: number
        elapsed_ms:
          type: number
    SimulatorSpec:
      required: [kind, responses]
      type: object
      description: |-
        What a job on a configured simulator command stores beyond its parameters: the command's
        responses (never the command line, which stays in the configuration file).
      properties:
        kind:
          type: string
          description: Always `command`.
          enum: [command]
        responses:
          type: array
          description: The responses, in the configured order.
          items:
            $ref: '#/components/schemas/ResponseSpec'
    Surrogate:
      required: [objective, kernel, mean_function, n_samples, inputs, length_scales_unit_box, nugget, process_variance, mean_constant, output_unit, diagnostics]
      type: object
      description: 'A fitted Gaussian process: its settings, hyperparameters, sensitivity and diagnostics, as stored at the fit and served.'
      properties:
        objective:
          type: string
          description: '`handling` or `comfort` for a score''s process, or the response''s name in `per_response` mode.'
        kernel:
          type: string
          description: Correlation; the `_product` kernels are products over inputs of one-dimensional Matérn correlations.
          enum: [matern52, matern32, se, matern52_product, matern32_product]
        mean_function:
          type: string
          enum: [constant, linear]
        n_samples:
          type: integer
          minimum: 0
          description: Training samples (successfully evaluated).
        inputs:
          type: array
          description: Varied parameter names, in the order of `length_scales_unit_box`.
          items:
            type: string
        length_scales_unit_box:
          type: array
          description: Length scales in unit-box coordinates (dimensionless).
          items:
            type: number
        nugget:
          type: number
          description: Nugget relative to the process variance.
        process_variance:
          type: number
          description: Process variance, in `output_unit` squared.
        mean_constant:
          type: number
          description: The mean's constant term β0, in `output_unit`.
        output_unit:
          type: string
          description: What the surrogate's output (a score, or a response in per_response mode) is measured in.
        diagnostics:
          $ref: '#/components/schemas/Diagnostics'
        mean_coefficients:
          type: array
          description: '`[β0]` for a constant mean, `[β0, β1..βd]` (per unit-box input) for a linear one, in `output_unit`.'
          items:
            type: number
        mean_function_description:
          type: string
        model_selection:
          description: The automatic model choice (kernel `auto` or mean `auto`); null when the job named both.
          anyOf:
          - $ref: '#/components/schemas/ModelSelection'
          - type: 'null'
        noise:
          type: string
          description: '`fixed`: the nugget is a jitter for deterministic simulations; `estimated`: the nugget is the noise-to-signal variance ratio estimated by maximum likelihood.'
          enum: [fixed, estimated]
        noise_variance:
          type: number
          minimum: 0
          description: Nugget times the process variance, in `noise_variance_unit`; with estimated noise, the variance of the measurement noise.
        noise_variance_unit:
          type: string
        nugget_raised_from:
          type: [number, "null"]
          description: The jitter the fit started from (the requested one, or n·2.2e-16 on n samples if larger) when the Cholesky factorisation failed with it and the fit raised it (×100 at a time) to `nugget`; null when it was not raised or the noise was estimated.
        sensitivity:
          $ref: '#/components/schemas/Sensitivity'
        surrogate_mode:
          type: string
          enum: [per_score, per_response]
        target:
          type: string
          enum: [score, response]
        variance_calibration:
          required: [method, cv_folds, cv_standardised_rms, variance_factor]
          type: [object, "null"]
          description: 'How the automatically chosen model''s variance was calibrated: it is refitted without each fold of a `cv_folds`-fold cross-validation, and when the rms of its held-out standardised residuals is above 1 its whole covariance is multiplied by that rms squared (a cross-validation estimate of the variance, Bachoc 2013, on refitted folds; the mean is unchanged). Null (or absent, in fits stored before 2026-12-17) when the job named both kernel and mean: the variance is then the likelihood''s.'
          properties:
            method:
              type: string
              description: '`refitted_cross_validation`.'
            cv_folds:
              type: integer
              minimum: 2
            cv_standardised_rms:
              type: [number, "null"]
              minimum: 0
              description: The rms of the held-out standardised residuals `(y - mean) / sd` before calibration (1 for calibrated intervals); null when no fold could be refitted.
            variance_factor:
              type: number
              minimum: 1
              description: What the likelihood's process variance was multiplied by, `max(1, cv_standardised_rms²)`; `process_variance`, `noise_variance` and every served sd include it.
    SurrogateList:
      required: [job_id, surrogates]
      type: object
      description: '`GET /v1/jobs/{id}/surrogates`: the stored surrogates, as their sprung stored them.'
      properties:
        job_id:
          type: integer
        surrogates:
          type: array
          items:
            $ref: '#/components/schemas/Surrogate'
    SurrogateRequest:
      type: object
      description: Gaussian-process surrogate settings.
      properties:
        kernel:
          type: [string, "null"]
          default: auto
          description: |-
            `auto` (the default): each process fits every kernel below and keeps the one of
            highest leave-one-out log predictive density (the surrogate's `model_selection`
            names it and the runner-up); `matern52` (Matérn 5/2), `matern32` (Matérn 3/2) or
            `se` (squared exponential) of the length-scaled Euclidean distance;
            `matern52_product` / `matern32_product`: product over inputs of one-dimensional
            Matérn correlations (as in SMT and egobox).
          enum: [auto, matern52, matern32, se, matern52_product, matern32_product, null]
        mean:
          type: [string, "null"]
          description: |-
            The processes' mean function, estimated by generalised least squares; `auto` chooses
            it with the kernel. Default: `auto` when the kernel is `auto`, else `constant`.
          enum: [auto, constant, linear, null]
        mode:
          type: [string, "null"]
          default: per_score
          description: |-
            `per_score` fits one process to each score (the paper's way); `per_response` fits
            one process per raw response the objectives use and computes the scores from the
            predicted responses with the samples' normalisation.
          enum: [per_score, per_response, null]
        noise:
          type: [string, "null"]
          default: fixed
          description: |-
            `fixed` (a jitter of 2.2e-14 of the process variance, or n·2.2e-16 on n samples if
            larger; raised ×100 only if the factorisation fails, the raise recorded in the
            surrogate's `nugget_raised_from`: built-in simulations are deterministic) or
            `estimated` (a noise variance by maximum likelihood, for measured data). Default:
            `fixed` for built-in models, `estimated` for external ones.
          enum: [fixed, estimated, null]
        starts:
          type: [integer, "null"]
          minimum: 1
          maximum: 64
          default: 8
          description: Likelihood optimiser starts.
      additionalProperties: false
    Term:
      required: [response, weight, sense]
      type: object
      description: A weighted response of a score.
      properties:
        response:
          type: string
          description: Response name.
        weight:
          type: number
          minimum: 0
          description: Weight (dimensionless).
        sense:
          type: string
          enum: [maximize, minimize]
    TermSpec:
      required: [response, weight, sense]
      type: object
      description: One weighted response term, as sent and stored.
      properties:
        response:
          type: string
          description: Name of one of the model's responses, e.g. `roll_angle_rms`.
          example: roll_angle_rms
        weight:
          type: number
          minimum: 0
          maximum: 1000000.0
          description: Weight of the term (dimensionless).
        sense:
          type: string
          description: '`maximize` or `minimize`.'
          enum: [maximize, minimize]
      additionalProperties: false
    VehicleDatum:
      required: [name, unit, description, default, min_allowed, max_allowed]
      type: object
      description: A vehicle datum a job may override.
      properties:
        name:
          type: string
          example: sprung_mass_kg
        unit:
          type: string
          example: kg
        description:
          type: string
        default:
          type: number
          description: Default value, in `unit`.
        min_allowed:
          type: number
          description: Smallest accepted override, in `unit`.
        max_allowed:
          type: number
          description: Largest accepted override, in `unit`.
    Workers:
      required: [nats, workers, queue, results_stored, duplicates_dropped, publish_to_stored]
      type: object
      description: '`GET /v1/workers`: the workers connected over NATS, the queue of tasks and recent latency.'
      properties:
        nats:
          type: boolean
          description: Whether samples are sent to workers over NATS.
        workers:
          type: array
          items:
            required: [id, host, pid, version, models, concurrency, running, tasks_done, uptime_s, last_seen_s]
            type: object
            description: A connected worker, from its last heartbeat.
            properties:
              id:
                type: string
                description: '`--name`, default HOST:PID.'
              host:
                type: string
              pid:
                type: integer
                minimum: 0
              version:
                type: string
                description: sprung version of the worker.
              models:
                type: array
                description: Models it takes tasks of.
                items:
                  type: string
              concurrency:
                type: integer
                minimum: 0
                description: Tasks of each model it runs at once.
              running:
                type: array
                items:
                  required: [job, sample, model, running_s]
                  type: object
                  description: A task a worker is running.
                  properties:
                    job:
                      type: integer
                    sample:
                      type: integer
                    model:
                      type: string
                    running_s:
                      type: number
              tasks_done:
                type: integer
                minimum: 0
                description: Tasks it reported (responses or failure) since it started.
              uptime_s:
                type: number
              last_seen_s:
                type: number
                description: Seconds since its last heartbeat.
        queue:
          required: [pending, in_flight, by_model]
          type: object
          description: The tasks queued in JetStream.
          properties:
            pending:
              type: integer
              minimum: 0
              description: Tasks not yet delivered to a worker.
            in_flight:
              type: integer
              minimum: 0
              description: Tasks delivered and not yet acknowledged.
            by_model:
              type: array
              items:
                required: [model, pending, in_flight, redelivered, waiting_pulls]
                type: object
                description: One model's task consumer.
                properties:
                  model:
                    type: string
                  pending:
                    type: integer
                    minimum: 0
                  in_flight:
                    type: integer
                    minimum: 0
                  redelivered:
                    type: integer
                    minimum: 0
                    description: In-flight tasks delivered more than once.
                  waiting_pulls:
                    type: integer
                    minimum: 0
                    description: Workers' pull requests waiting for a task.
        results_stored:
          type: integer
          minimum: 0
          description: Results stored since the server started.
        duplicates_dropped:
          type: integer
          minimum: 0
          description: Results dropped since the server started (a duplicate of a stored sample, a cancelled or deleted job).
        publish_to_stored:
          required: [results, p50_ms, p99_ms, overhead_p50_ms, overhead_p99_ms]
          type: object
          description: Time from publishing a task to storing its result, over the last 10 000 results; `overhead` excludes the worker's evaluation time. Null without results.
          properties:
            results:
              type: integer
              minimum: 0
            p50_ms:
              type: [number, "null"]
            p99_ms:
              type: [number, "null"]
            overhead_p50_ms:
              type: [number, "null"]
            overhead_p99_ms:
              type: [number, "null"]
