-- Readers: poll a job, the job list, a job's samples and the model catalogue in turn.
local paths = { "/v1/jobs/1", "/v1/jobs?limit=20", "/v1/jobs/1/samples", "/v1/models" }
local i = 0
function request()
  i = i % #paths + 1
  return wrk.format("GET", paths[i])
end
