#!/usr/bin/env python3
"""Benchmarks of samples evaluated by `sprung worker` processes over NATS JetStream (issue 13),
on this machine, loopback only. python3 standard library; nats-server from Debian's packages.

  scaling   64 samples of a simulator command that sleeps 2 s, on 1, 2, 4 and 8 workers (one
            slot each): wall time from the job's submission to its last stored sample, speed-up
            against one worker and against linear (128 s / N). Reference: the same job
            in-process (no NATS) with the simulator's concurrency at 8.
  overhead  a trivial model (built-in ev-cornering, 0.15 ms a run) on loopback: publish to
            stored per task, minus the model's own time, from GET /v1/workers'
            publish_to_stored (the server's clock at both ends). Jobs of 5 samples one after
            the other on one worker with 5 slots, so no task waits in the queue.
  drain     ten jobs of 1000 samples of ev-cornering submitted at once, two workers of two
            slots: GET /v1/jobs/{id} and GET /v1/jobs?limit=20 latencies while they drain
            (--drain-readers clients, each paced at --drain-rate requests per second, as pages
            polling would be), p50/p99/max; then the same for 20 s on the idle server (same
            database) as the baseline.

Usage: python3 benches/nats/run.py [--bin target/release/sprung] [--only scaling,overhead,drain]
       [--workers 1,2,4,8] [--overhead-jobs 100] [--drain-jobs 10] [--drain-samples 1000]
       [--drain-readers 2] [--drain-rate 20]
Build first: cargo build --release --bin sprung.
"""

import argparse
import json
import os
import platform
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

SIMULATOR = r"""
import json, sys, time
d = json.load(sys.stdin)
time.sleep(2.0)
x, y = d["parameters"]["x"], d["parameters"]["y"]
print(json.dumps({"responses": {"a": (x - 0.3) ** 2 + y, "b": (y - 0.6) ** 2 + x}}))
"""

CONFIG = """
[nats]
ack_wait_s = 30

[[simulator]]
name = "sleep2"
command = ["python3", "{sim}"]
timeout_s = 60
concurrency = 8
parameters = [
  {{ name = "x", unit = "1", low = 0, high = 1 }},
  {{ name = "y", unit = "1", low = 0, high = 1 }},
]
responses = [{{ name = "a", unit = "1" }}, {{ name = "b", unit = "1" }}]
default_objectives = {{ handling = [{{ response = "a", weight = 1, sense = "minimize" }}], comfort = [{{ response = "b", weight = 1, sense = "minimize" }}] }}
"""


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def http(method, url, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method=method,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read() or b"null")


class Bench:
    def __init__(self, binary, tmp):
        self.bin = binary
        self.tmp = tmp
        self.procs = []
        self.nats_url = None
        self.sim = os.path.join(tmp, "sleep2.py")
        with open(self.sim, "w") as f:
            f.write(SIMULATOR)
        self.config = os.path.join(tmp, "bench.toml")
        with open(self.config, "w") as f:
            f.write(CONFIG.format(sim=self.sim))

    def spawn(self, args, log):
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL,
                             stderr=open(os.path.join(self.tmp, log), "ab"),
                             env=dict(os.environ, RUST_LOG="warn"), start_new_session=True)
        self.procs.append(p)
        return p

    def stop(self, p, sig=signal.SIGTERM):
        if p.poll() is None:
            os.killpg(p.pid, sig)
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        if p in self.procs:
            self.procs.remove(p)

    def stop_all(self):
        for p in list(self.procs):
            self.stop(p, signal.SIGKILL)

    def start_nats(self, name):
        port = free_port()
        store = os.path.join(self.tmp, name + "-js")
        p = self.spawn([shutil.which("nats-server") or "/usr/sbin/nats-server", "-js", "-sd", store,
                        "-p", str(port), "-a", "127.0.0.1"], name + "-nats.log")
        for _ in range(200):
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                break
            except OSError:
                time.sleep(0.05)
        self.nats_url = "nats://127.0.0.1:%d" % port
        return p

    def start_server(self, name, nats=True, extra=()):
        port = free_port()
        args = [self.bin, "serve", "--addr", "127.0.0.1:%d" % port,
                "--db", os.path.join(self.tmp, name + ".db"), "--config", self.config,
                "--rate-limit-per-s", "1000000", "--max-queued-jobs", "1000", *extra]
        if nats:
            args += ["--nats", self.nats_url]
        p = self.spawn(args, name + "-server.log")
        base = "http://127.0.0.1:%d" % port
        for _ in range(400):
            try:
                http("GET", base + "/healthz")
                return p, base
            except Exception:
                if p.poll() is not None:
                    sys.exit("sprung serve exited; see %s" % os.path.join(self.tmp, name + "-server.log"))
                time.sleep(0.05)
        sys.exit("sprung serve did not start")

    def start_workers(self, base, n, concurrency, models, name):
        ws = [self.spawn([self.bin, "worker", "--nats", self.nats_url, "--config", self.config,
                          "--name", "%s-%d" % (name, i), "--concurrency", str(concurrency),
                          "--models", models], "%s-worker-%d.log" % (name, i))
              for i in range(n)]
        t = time.time()
        while True:
            ids = {w["id"] for w in http("GET", base + "/v1/workers")["workers"]}
            if all("%s-%d" % (name, i) in ids for i in range(n)):
                return ws
            if time.time() - t > 30:
                sys.exit("workers did not connect: %s" % ids)
            time.sleep(0.1)


def wait_job(base, jid, pred, timeout_s, poll_s=0.05):
    t = time.time()
    while True:
        j = http("GET", "%s/v1/jobs/%d" % (base, jid))
        if pred(j):
            return j
        if j["status"] in ("failed", "cancelled"):
            sys.exit("job %d ended %s: %s" % (jid, j["status"], j))
        if time.time() - t > timeout_s:
            sys.exit("job %d: timeout: %s" % (jid, j))
        time.sleep(poll_s)


def all_done(j):
    return j["progress"]["samples_done"] + j["progress"].get("samples_failed", 0) >= j["progress"]["samples_total"]


def scaling(b, counts):
    job = {"model": "sleep2", "plan": {"samples": 64, "seed": 7, "iterations": 100},
           "surrogate": {"starts": 2}}
    rows = []
    for n in counts:
        # A fresh nats-server each time: a new database's job 1 has the same task ids as the
        # last one, which JetStream's duplicate window (2 min) would drop.
        nats = b.start_nats("scaling-%d" % n)
        server, base = b.start_server("scaling-%d" % n)
        workers = b.start_workers(base, n, 1, "sleep2", "s%d" % n)
        t0 = time.time()
        jid = http("POST", base + "/v1/jobs", job)["id"]
        j = wait_job(base, jid, all_done, 64 * 2 * 2 + 60)
        wall = time.time() - t0
        assert j["progress"]["samples_done"] == 64, j
        rows.append((n, wall))
        print("scaling: %d workers: %.2f s" % (n, wall), flush=True)
        wait_job(base, jid, lambda j: j["status"] == "done", 120)
        for w in workers:
            b.stop(w)
        b.stop(server)
        b.stop(nats)
    # Reference: in-process, the simulator's 8 process slots, no NATS.
    server, base = b.start_server("scaling-inprocess", nats=False, extra=["--workers", "8"])
    t0 = time.time()
    jid = http("POST", base + "/v1/jobs", job)["id"]
    wait_job(base, jid, all_done, 200)
    inproc = time.time() - t0
    b.stop(server)
    print("scaling: in-process, 8 slots: %.2f s" % inproc, flush=True)
    one = rows[0][1] if rows[0][0] == 1 else None
    print("\n| workers | wall (s) | linear (s) | speed-up vs 1 worker | fraction of linear |")
    print("|---:|---:|---:|---:|---:|")
    for n, wall in rows:
        linear = 128.0 / n
        sp = "%.2f" % (one / wall) if one else "-"
        print("| %d | %.2f | %.1f | %s | %.3f |" % (n, wall, linear, sp, linear / wall))
    print("| in-process, 8 slots (no NATS) | %.2f | 16.0 | | %.3f |" % (inproc, 16.0 / inproc))


def overhead(b, jobs):
    b.start_nats("overhead")
    server, base = b.start_server("overhead")
    workers = b.start_workers(base, 1, 5, "ev-cornering", "o")
    job = {"model": "ev-cornering", "plan": {"samples": 5, "seed": 3, "iterations": 10},
           "surrogate": {"starts": 1}}
    for i in range(jobs):
        jid = http("POST", base + "/v1/jobs", job)["id"]
        wait_job(base, jid, lambda j: j["status"] == "done", 60, poll_s=0.01)
    w = http("GET", base + "/v1/workers")
    lat = w["publish_to_stored"]
    print("\noverhead: %d tasks (%d jobs of 5): publish to stored p50 %.2f ms, p99 %.2f ms; "
          "minus the model's time: p50 %.2f ms, p99 %.2f ms" % (
              lat["results"], jobs, lat["p50_ms"], lat["p99_ms"], lat["overhead_p50_ms"],
              lat["overhead_p99_ms"]), flush=True)
    for x in workers:
        b.stop(x)
    b.stop(server)


def drain(b, njobs, samples, nreaders, rate):
    b.start_nats("drain")
    server, base = b.start_server("drain", extra=["--max-samples", str(samples)])
    workers = b.start_workers(base, 2, 2, "ev-cornering", "d")
    job = {"model": "ev-cornering", "plan": {"samples": samples, "seed": 5, "iterations": 100}}
    t0 = time.time()
    ids = [None] * njobs

    def submit(i):
        ids[i] = http("POST", base + "/v1/jobs", dict(job, plan=dict(job["plan"], seed=5 + i)))["id"]

    ts = [threading.Thread(target=submit, args=(i,)) for i in range(njobs)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    submitted = time.time() - t0
    def read_while(stop, lat):
        def reader(k):
            i = k
            next_t = time.perf_counter()
            while not stop.is_set():
                path, kind = (("/v1/jobs/%d" % ids[i % njobs], "job") if i % 2 == 0
                              else ("/v1/jobs?limit=20", "list"))
                t = time.perf_counter()
                http("GET", base + path)
                lat[kind].append((time.perf_counter() - t) * 1e3)
                i += 1
                next_t += 1.0 / rate
                time.sleep(max(0.0, next_t - time.perf_counter()))

        readers = [threading.Thread(target=reader, args=(k,)) for k in range(nreaders)]
        for r in readers:
            r.start()
        return readers

    lat = {"job": [], "list": []}
    stop = threading.Event()
    load0 = open("/proc/loadavg").read().split()[0]
    readers = read_while(stop, lat)
    for jid in ids:
        wait_job(base, jid, lambda j: j["status"] == "done", 3600, poll_s=0.5)
    wall = time.time() - t0
    stop.set()
    for r in readers:
        r.join()
    load1 = open("/proc/loadavg").read().split()[0]
    w = http("GET", base + "/v1/workers")
    idle = {"job": [], "list": []}
    stop2 = threading.Event()
    readers = read_while(stop2, idle)
    time.sleep(20)
    stop2.set()
    for r in readers:
        r.join()

    def q(v, p):
        v = sorted(v)
        return v[min(len(v) - 1, round((len(v) - 1) * p))]

    print("\ndrain: %d jobs of %d samples submitted in %.2f s, all done after %.1f s "
          "(%d results stored, %d duplicates dropped); %d readers at %g requests/s each; "
          "load average %s at the start, %s at the end" % (
              njobs, samples, submitted, wall, w["results_stored"], w["duplicates_dropped"],
              nreaders, rate, load0, load1))
    print("| GET | while draining: requests | p50 (ms) | p99 (ms) | max (ms) | idle: requests | p50 (ms) | p99 (ms) | max (ms) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for kind, label in (("job", "/v1/jobs/{id}"), ("list", "/v1/jobs?limit=20"), (None, "both")):
        v = lat[kind] if kind else lat["job"] + lat["list"]
        u = idle[kind] if kind else idle["job"] + idle["list"]
        print("| %s | %d | %.2f | %.2f | %.2f | %d | %.2f | %.2f | %.2f |" % (
            label, len(v), q(v, 0.5), q(v, 0.99), max(v), len(u), q(u, 0.5), q(u, 0.99), max(u)))
    sys.stdout.flush()
    for x in workers:
        b.stop(x)
    b.stop(server)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/sprung")
    ap.add_argument("--only", default="scaling,overhead,drain")
    ap.add_argument("--workers", default="1,2,4,8")
    ap.add_argument("--overhead-jobs", type=int, default=100)
    ap.add_argument("--drain-jobs", type=int, default=10)
    ap.add_argument("--drain-samples", type=int, default=1000)
    ap.add_argument("--drain-readers", type=int, default=2)
    ap.add_argument("--drain-rate", type=float, default=20.0)
    a = ap.parse_args()
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    binary = os.path.abspath(a.bin)
    nats = shutil.which("nats-server") or "/usr/sbin/nats-server"
    out = subprocess.run([nats, "--version"], capture_output=True, text=True).stdout.strip()
    print("# %s UTC, %s, %d CPUs, %s, %s" % (
        time.strftime("%Y-%m-%d %H:%M", time.gmtime()), platform.node(), os.cpu_count(),
        platform.platform(), out), flush=True)
    tmp = tempfile.mkdtemp(prefix="sprung-nats-bench-")
    b = Bench(binary, tmp)
    try:
        only = a.only.split(",")
        if "scaling" in only:
            scaling(b, [int(x) for x in a.workers.split(",")])
        if "overhead" in only:
            overhead(b, a.overhead_jobs)
        if "drain" in only:
            drain(b, a.drain_jobs, a.drain_samples, a.drain_readers, a.drain_rate)
    finally:
        b.stop_all()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
