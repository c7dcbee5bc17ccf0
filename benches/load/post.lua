-- Writers: each connection submits a small ev-cornering job about twice a second.
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = '{"model":"ev-cornering","plan":{"samples":5,"iterations":100,"seed":7},"surrogate":{"starts":1},"ratios":[{"handling":0.8,"comfort":0.2}]}'
function delay()
  return 500
end
