"""Side-by-side comparison of sprung with the Python design-of-experiments and Gaussian-process
libraries (scipy, scikit-learn, SMT, pyDOE3, egobox, pymoo).

Usage:  bash benches/peers/run.sh [--quick] [options]      (or: python3 benches/peers/compare.py ...)
        python3 benches/peers/compare.py --help

What it does:
  1. makes target/peers-venv (CPython venv) and installs benches/peers/requirements.txt there, one
     package at a time, then checks each one imports; a library that fails shows "not available"
     in the tables. It then re-runs itself with the venv's python.
  2. builds `cargo build --release` (target/release/sprung) unless --sprung PATH is given.
  3. designs: Latin hypercubes at (N, D) = (20, 4), (100, 6), (1000, 10), seeds 0..4; metrics on
     the unit cube, one shared implementation for every method (min_distance, max_abs_corr, cl2
     below); wall time. Peers are timed in-process around the one library call (in a worker
     process per library, so that a call can be killed at its timeout); sprung is timed as the
     whole `sprung design` process, so its times include process start (also reported alone).
  4. surrogates: Branin (2-D), Hartmann 6-D, Borehole (8-D), OTL circuit (6-D), piston (7-D)
     at n = 20, 50, 200, 1000 training
     points of one scipy Latin hypercube (fixed seed, the same points for every method) and 2000
     uniform random test points (fixed seed). Every method sees the inputs scaled to the unit
     cube. NRMSE (RMSE / sd of the test targets), Q2, coverage of the 95 % interval
     (|y - mean| <= 1.96 sd), time of fit plus prediction of mean and sd at the 2000 test points
     (sprung: the whole `sprung fit` process, CSV in and out included).
  5. writes a markdown report and a JSON of the raw numbers (full run: docs/peers/latest.md and
     .json, and the section between <!-- peers:begin --> and <!-- peers:end --> in
     docs/BENCHMARKS.md; --quick: target/peers/quick.md and .json only).

A method that cannot run (library not installed, sprung subcommand or criterion missing) gets a
"not available: <reason>" cell; a call past its timeout a "timeout" cell, and the remaining seeds
of that method at that size (designs), or the larger n of that method on that function
(surrogates), are skipped and shown as timeouts too.
"""
import argparse
import hashlib
import json
import os
import platform
import select
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
REQUIREMENTS = os.path.join(HERE, "requirements.txt")
DEFAULT_VENV = os.path.join(REPO, "target", "peers-venv")

# import name of each pinned distribution
IMPORT_NAME = {
    "numpy": "numpy",
    "scipy": "scipy",
    "scikit-learn": "sklearn",
    "smt": "smt",
    "pyDOE3": "pyDOE3",
    "egobox": "egobox",
    "pymoo": "pymoo",
}


# ---------------------------------------------------------------------------------------------
# 1. the virtual environment
# ---------------------------------------------------------------------------------------------


def read_requirements():
    pins = []
    for line in open(REQUIREMENTS):
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            pins.append((name.strip(), version.strip()))
    return pins


def ensure_venv(venv):
    """Creates the venv and installs the pins one by one; returns the status file's path.
    Skipped when the venv already holds a status for the current requirements.txt."""
    status_path = os.path.join(venv, "peers-status.json")
    digest = hashlib.sha256(open(REQUIREMENTS, "rb").read()).hexdigest()
    py = os.path.join(venv, "bin", "python")
    if os.path.exists(status_path) and os.path.exists(py):
        if json.load(open(status_path)).get("requirements_sha256") == digest:
            return status_path
    print(f"[peers] creating {venv} and installing {REQUIREMENTS}", file=sys.stderr)
    if not os.path.exists(py):
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
        subprocess.run([py, "-m", "pip", "install", "-q", "--upgrade", "pip"], check=False)
    packages = {}
    for name, version in read_requirements():
        r = subprocess.run([py, "-m", "pip", "install", "-q", f"{name}=={version}"], capture_output=True, text=True)
        entry = {"pinned": version, "installed": r.returncode == 0}
        if r.returncode != 0:
            entry["error"] = "pip install failed: " + last_line(r.stderr)
        else:
            mod = IMPORT_NAME.get(name, name)
            r = subprocess.run([py, "-c", f"import {mod}"], capture_output=True, text=True)
            entry["imports"] = r.returncode == 0
            if r.returncode != 0:
                entry["error"] = "import failed: " + last_line(r.stderr)
        print(f"[peers]   {name}=={version}: {entry.get('error', 'ok')}", file=sys.stderr)
        packages[name] = entry
    json.dump({"requirements_sha256": digest, "packages": packages}, open(status_path, "w"), indent=1)
    return status_path


def last_line(text):
    lines = [l.strip() for l in (text or "").strip().splitlines() if l.strip()]
    return lines[-1][:160] if lines else "(no message)"


def error_line(text):
    """The line of a failed command's stderr that says why: the first that mentions an error
    (clap ends with a "For more information" line), else the first line."""
    lines = [l.strip() for l in (text or "").strip().splitlines() if l.strip()]
    for l in lines:
        if "error" in l.lower():
            return l[:160]
    return lines[0][:160] if lines else None


# ---------------------------------------------------------------------------------------------
# worker process: one per library, imports it once, serves JSON lines on its own stdout copy
# ---------------------------------------------------------------------------------------------


def worker_main(lib):
    out = os.fdopen(os.dup(1), "w")  # the protocol channel
    os.dup2(2, 1)  # whatever the libraries print goes to stderr
    sys.stdout = sys.stderr
    warnings.filterwarnings("ignore")
    try:
        impl = WORKER_LIBS[lib]()
        out.write(json.dumps({"ok": True, "ready": True}) + "\n")
    except Exception as e:  # noqa: BLE001 (any import failure makes the library unavailable)
        out.write(json.dumps({"ok": False, "error": f"import failed: {type(e).__name__}: {e}"[:200]}) + "\n")
        out.flush()
        return
    out.flush()
    import numpy as np

    warmed = set()
    for line in sys.stdin:
        job = json.loads(line)
        try:
            if (job["op"], job["method"]) not in warmed:
                # one tiny untimed call first, so that lazy imports and first-call set-up are not timed
                warmed.add((job["op"], job["method"]))
                if job["op"] == "design":
                    impl.design(job["method"], 6, 2, 0)
                else:
                    u = np.random.default_rng(0).random((10, 2))
                    impl.fit(job["method"], u, np.sin(3 * u).sum(axis=1), u[:3])
            if job["op"] == "design":
                t0 = time.perf_counter()
                x = impl.design(job["method"], job["n"], job["d"], job["seed"])
                t = time.perf_counter() - t0
                reply = {"ok": True, "t": t, "x": np.asarray(x, dtype=float).tolist()}
            else:
                xt, yt, xs = (np.asarray(job[k], dtype=float) for k in ("x_train", "y_train", "x_test"))
                t0 = time.perf_counter()
                mean, sd, note = impl.fit(job["method"], xt, yt, xs)
                t = time.perf_counter() - t0
                reply = {"ok": True, "t": t, "mean": np.ravel(mean).tolist(), "sd": np.ravel(sd).tolist(), "note": note}
        except Exception as e:  # noqa: BLE001
            reply = {"ok": False, "error": f"{type(e).__name__}: {e}"[:200]}
        out.write(json.dumps(reply) + "\n")
        out.flush()


class ScipyLib:
    def __init__(self):
        from scipy.stats import qmc

        self.qmc = qmc

    def design(self, method, n, d, seed):
        opt = {"plain": None, "random-cd": "random-cd"}[method]
        return self.qmc.LatinHypercube(d=d, optimization=opt, rng=seed).random(n)


class PyDOE3Lib:
    def __init__(self):
        import pyDOE3

        self.lhs = pyDOE3.lhs

    def design(self, method, n, d, seed):
        # iterations left at its default (5 random designs, the best by maximin kept)
        return self.lhs(d, samples=n, criterion="maximin", seed=seed)


class PymooLib:
    def __init__(self):
        from pymoo.operators.sampling.lhs import criterion_maxmin, sampling_lhs
        import numpy as np

        self.f, self.crit, self.np = sampling_lhs, criterion_maxmin, np

    def design(self, method, n, d, seed):
        # n_iter left at its default (50 random designs, the best by maximin kept)
        return self.f(n, d, criterion=self.crit, random_state=self.np.random.default_rng(seed))


class SmtLib:
    def __init__(self):
        import numpy as np
        from smt.sampling_methods import LHS
        from smt.surrogate_models import KRG

        self.np, self.LHS, self.KRG = np, LHS, KRG

    def design(self, method, n, d, seed):
        return self.LHS(xlimits=self.np.array([[0.0, 1.0]] * d), criterion="ese", seed=seed)(n)

    def fit(self, method, x, y, xs):
        opts = dict(corr="matern52", poly="constant", print_global=False)
        sm = self.KRG(**opts)
        declared = sm.options._declared_entries
        note = ""
        if "n_start" in declared:
            sm.options["n_start"] = 5
        else:
            note = "n_start not in this SMT version: default starts"
        if "seed" in declared:
            sm.options["seed"] = 0
        sm.set_training_values(x, y)
        sm.train()
        mean = sm.predict_values(xs).ravel()
        var = sm.predict_variances(xs).ravel()
        return mean, self.np.sqrt(self.np.maximum(var, 0.0)), note


class EgoboxLib:
    def __init__(self):
        import egobox
        import numpy as np

        self.eg, self.np = egobox, np

    def design(self, method, n, d, seed):
        # egobox 1.0 has no Lhs class / LhsKind any more: egobox.lhs is "optimized LHS",
        # the same as sampling(..., method=Sampling.LHS), i.e. the ESE-optimised design.
        return self.eg.lhs([[0.0, 1.0]] * d, n, seed=seed)

    def fit(self, method, x, y, xs):
        eg = self.eg
        gp = eg.Gpx.builder(
            regr_spec=eg.RegressionSpec.CONSTANT, corr_spec=eg.CorrelationSpec.MATERN52, theta_n_start=5, seed=0
        ).fit(x, y.reshape(-1, 1))
        mean = gp.predict(xs)
        var = gp.predict_var(xs)
        return mean, self.np.sqrt(self.np.maximum(self.np.ravel(var), 0.0)), ""


class SklearnLib:
    def __init__(self):
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

        self.GPR, self.C, self.M, self.W = GaussianProcessRegressor, ConstantKernel, Matern, WhiteKernel

    def fit(self, method, x, y, xs):
        d = x.shape[1]
        kernel = self.C(1.0, (1e-3, 1e3)) * self.M(
            length_scale=[1.0] * d, length_scale_bounds=(1e-2, 1e2), nu=2.5
        ) + self.W(1e-6, (1e-10, 1e0))
        gp = self.GPR(kernel=kernel, normalize_y=True, n_restarts_optimizer=4, random_state=0)
        gp.fit(x, y)
        mean, sd = gp.predict(xs, return_std=True)
        return mean, sd, ""


WORKER_LIBS = {
    "scipy": ScipyLib,
    "pyDOE3": PyDOE3Lib,
    "pymoo": PymooLib,
    "smt": SmtLib,
    "egobox": EgoboxLib,
    "scikit-learn": SklearnLib,
}


class Worker:
    """A persistent `compare.py --worker LIB` child; killed and restarted after a timeout."""

    def __init__(self, lib, unavailable):
        self.lib, self.proc, self.unavailable = lib, None, unavailable

    def log_path(self):
        d = os.path.join(REPO, "target", "peers")
        os.makedirs(d, exist_ok=True)
        return os.path.join(d, f"worker-{self.lib}.log")

    def start(self):
        self.proc = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__), "--worker", self.lib],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=open(self.log_path(), "a"),
            text=True,
            bufsize=1,
        )
        hello = self.read(120)
        if hello is None or not hello.get("ok"):
            self.unavailable = (hello or {}).get("error", "worker did not start")
            self.stop()

    def read(self, timeout):
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([self.proc.stdout], [], [], left)
            if ready:
                line = self.proc.stdout.readline()
                if not line:
                    return {"ok": False, "error": f"worker exited with {self.proc.wait()}"}
                return json.loads(line)

    def stop(self):
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.proc = None

    def call(self, job, timeout):
        """Returns ("ok", reply) | ("timeout", None) | ("na", reason) | ("error", reason)."""
        if self.unavailable:
            return "na", self.unavailable
        if self.proc is None:
            self.start()
            if self.unavailable:
                return "na", self.unavailable
        self.proc.stdin.write(json.dumps(job) + "\n")
        self.proc.stdin.flush()
        reply = self.read(timeout)
        if reply is None:
            self.stop()
            return "timeout", None
        if not reply.get("ok"):
            if self.proc.poll() is not None:
                self.proc = None
            return "error", reply.get("error")
        return "ok", reply


# ---------------------------------------------------------------------------------------------
# the shared metrics (every method's points go through these, on the unit cube)
# ---------------------------------------------------------------------------------------------


def min_distance(x):
    from scipy.spatial.distance import pdist

    return float(pdist(x).min())


def max_abs_corr(x):
    import numpy as np

    c = np.corrcoef(x, rowvar=False)
    return float(np.abs(c[~np.eye(c.shape[0], dtype=bool)]).max())


def cl2(x):
    from scipy.stats import qmc

    return float(qmc.discrepancy(x, method="CD"))


# ---------------------------------------------------------------------------------------------
# test functions (Surjanovic & Bingham, Virtual Library of Simulation Experiments)
# ---------------------------------------------------------------------------------------------


def branin(x):
    """Branin-Hoo, x1 in [-5, 10], x2 in [0, 15]; a=1, b=5.1/(4 pi^2), c=5/pi, r=6, s=10,
    t=1/(8 pi). Source: https://www.sfu.ca/~ssurjano/branin.html"""
    import numpy as np

    x1, x2 = x[:, 0], x[:, 1]
    b, c, t = 5.1 / (4 * np.pi**2), 5 / np.pi, 1 / (8 * np.pi)
    return (x2 - b * x1**2 + c * x1 - 6) ** 2 + 10 * (1 - t) * np.cos(x1) + 10


def hartmann6(x):
    """Hartmann 6-D on [0, 1]^6, f = -sum_i alpha_i exp(-sum_j A_ij (x_j - P_ij)^2).
    Source: https://www.sfu.ca/~ssurjano/hart6.html"""
    import numpy as np

    alpha = np.array([1.0, 1.2, 3.0, 3.2])
    a = np.array(
        [[10, 3, 17, 3.5, 1.7, 8], [0.05, 10, 17, 0.1, 8, 14], [3, 3.5, 1.7, 10, 17, 8], [17, 8, 0.05, 10, 0.1, 14]]
    )
    p = 1e-4 * np.array(
        [
            [1312, 1696, 5569, 124, 8283, 5886],
            [2329, 4135, 8307, 3736, 1004, 9991],
            [2348, 1451, 3522, 2883, 3047, 6650],
            [4047, 8828, 8732, 5743, 1091, 381],
        ]
    )
    inner = ((x[:, None, :] - p[None, :, :]) ** 2 * a[None, :, :]).sum(axis=2)
    return -(alpha[None, :] * np.exp(-inner)).sum(axis=1)


def borehole(x):
    """Borehole water flow, f = 2 pi Tu (Hu - Hl) / (ln(r/rw) (1 + 2 L Tu / (ln(r/rw) rw^2 Kw)
    + Tu/Tl)), inputs (rw, r, Tu, Hu, Tl, Hl, L, Kw) in the ranges of BOREHOLE_DOMAIN.
    Source: https://www.sfu.ca/~ssurjano/borehole.html"""
    import numpy as np

    rw, r, tu, hu, tl, hl, length, kw = x.T
    lnr = np.log(r / rw)
    return 2 * np.pi * tu * (hu - hl) / (lnr * (1 + 2 * length * tu / (lnr * rw**2 * kw) + tu / tl))


BOREHOLE_DOMAIN = [
    (0.05, 0.15),  # rw, radius of borehole (m)
    (100, 50000),  # r, radius of influence (m)
    (63070, 115600),  # Tu, transmissivity of upper aquifer (m^2/yr)
    (990, 1110),  # Hu, potentiometric head of upper aquifer (m)
    (63.1, 116),  # Tl, transmissivity of lower aquifer (m^2/yr)
    (700, 820),  # Hl, potentiometric head of lower aquifer (m)
    (1120, 1680),  # L, length of borehole (m)
    (9855, 12045),  # Kw, hydraulic conductivity of borehole (m/yr)
]

def otl_circuit(x):
    """OTL circuit midpoint voltage (V), Vb1 = 12 Rb2 / (Rb1 + Rb2), Vm = (Vb1 + 0.74) b (Rc2 + 9)
    / (b (Rc2 + 9) + Rf) + 11.35 Rf / (b (Rc2 + 9) + Rf) + 0.74 Rf b (Rc2 + 9) / ((b (Rc2 + 9) +
    Rf) Rc1), inputs (Rb1, Rb2, Rf, Rc1, Rc2, b) in the ranges of OTL_DOMAIN.
    Source: https://www.sfu.ca/~ssurjano/otlcircuit.html"""
    rb1, rb2, rf, rc1, rc2, beta = x.T
    vb1 = 12 * rb2 / (rb1 + rb2)
    g = beta * (rc2 + 9)
    return (vb1 + 0.74) * g / (g + rf) + 11.35 * rf / (g + rf) + 0.74 * rf * g / ((g + rf) * rc1)


OTL_DOMAIN = [
    (50, 150),  # Rb1, resistance b1 (kOhm)
    (25, 70),  # Rb2, resistance b2 (kOhm)
    (0.5, 3),  # Rf, resistance f (kOhm)
    (1.2, 2.5),  # Rc1, resistance c1 (kOhm)
    (0.25, 1.2),  # Rc2, resistance c2 (kOhm)
    (50, 300),  # beta, current gain (A/A)
]


def piston(x):
    """Piston cycle time (s), A = P0 S + 19.62 M - k V0 / S, V = S / (2 k) (sqrt(A^2 + 4 k P0 V0 Ta
    / T0) - A), C = 2 pi sqrt(M / (k + S^2 P0 V0 Ta / (T0 V^2))), inputs (M, S, V0, k, P0, Ta, T0)
    in the ranges of PISTON_DOMAIN. Source: https://www.sfu.ca/~ssurjano/piston.html"""
    import numpy as np

    m, s, v0, k, p0, ta, t0 = x.T
    a = p0 * s + 19.62 * m - k * v0 / s
    v = s / (2 * k) * (np.sqrt(a**2 + 4 * k * p0 * v0 * ta / t0) - a)
    return 2 * np.pi * np.sqrt(m / (k + s**2 * p0 * v0 * ta / (t0 * v**2)))


PISTON_DOMAIN = [
    (30, 60),  # M, piston weight (kg)
    (0.005, 0.020),  # S, piston surface area (m^2)
    (0.002, 0.010),  # V0, initial gas volume (m^3)
    (1000, 5000),  # k, spring coefficient (N/m)
    (90000, 110000),  # P0, atmospheric pressure (N/m^2)
    (290, 296),  # Ta, ambient temperature (K)
    (340, 360),  # T0, filling gas temperature (K)
]

FUNCTIONS = {
    "branin": (branin, [(-5.0, 10.0), (0.0, 15.0)]),
    "hartmann6": (hartmann6, [(0.0, 1.0)] * 6),
    "borehole": (borehole, BOREHOLE_DOMAIN),
    "otl": (otl_circuit, OTL_DOMAIN),
    "piston": (piston, PISTON_DOMAIN),
}


# ---------------------------------------------------------------------------------------------
# sprung through its CLI
# ---------------------------------------------------------------------------------------------


def run_process(cmd, timeout):
    """Runs cmd; returns (status, seconds, stdout, reason) with status ok | timeout | na."""
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, "", None
    t = time.perf_counter() - t0
    if r.returncode != 0:
        return "na", t, "", error_line(r.stderr) or f"exit {r.returncode}"
    return "ok", t, r.stdout, None


def parse_csv(text, want=None):
    import numpy as np

    lines = [l for l in text.strip().splitlines() if l.strip()]
    header = [h.strip() for h in lines[0].split(",")]
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]], dtype=float)
    if want is None:
        return header, rows
    return np.column_stack([rows[:, header.index(w)] for w in want])


def write_csv(path, header, rows):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for row in rows:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


# ---------------------------------------------------------------------------------------------
# 3. designs
# ---------------------------------------------------------------------------------------------

DESIGN_METHODS = [
    # (label, library, method argument)
    ("scipy LatinHypercube", "scipy", "plain"),
    ("scipy LatinHypercube random-cd", "scipy", "random-cd"),
    ("pyDOE3 lhs maximin", "pyDOE3", "maximin"),
    ("pymoo sampling_lhs maxmin", "pymoo", "maxmin"),
    ("SMT LHS ese", "smt", "ese"),
    ("egobox lhs (optimized)", "egobox", "optimized"),
]
SPRUNG_CRITERIA = ["maximin", "correlation", "discrepancy", "random", "centered"]


def run_designs(args, workers, sprung):
    results = []
    for n, d in args.design_sizes:
        methods = [(lbl, lib, m) for lbl, lib, m in DESIGN_METHODS] + [
            (f"sprung {c}", "sprung", c) for c in SPRUNG_CRITERIA
        ]
        for label, lib, method in methods:
            row = {"n": n, "d": d, "method": label, "library": lib, "seeds": [], "status": "ok"}
            for seed in args.seeds:
                if lib == "sprung":
                    if sprung["error"]:
                        status, t, reply = "na", None, sprung["error"]
                    else:
                        cmd = [sprung["path"], "design", "--samples", str(n), "--dims", str(d), "--criterion", method, "--seed", str(seed)]
                        status, t, out, reason = run_process(cmd, args.design_timeout)
                        reply = reason
                        if status == "ok":
                            try:
                                x = parse_csv(out, [f"x{i + 1}" for i in range(d)])
                            except (ValueError, IndexError) as e:
                                status, reply = "na", f"unreadable CSV: {e}"
                else:
                    status, reply = workers[lib].call({"op": "design", "method": method, "n": n, "d": d, "seed": seed}, args.design_timeout)
                    if status == "ok":
                        import numpy as np

                        x, t = np.asarray(reply["x"]), reply["t"]
                if status != "ok":
                    row["status"] = status
                    row["reason"] = reply if status != "timeout" else f"> {args.design_timeout:g} s"
                    break
                if x.shape != (n, d) or x.min() < 0 or x.max() > 1:
                    row["status"], row["reason"] = "na", f"shape {x.shape} or points outside [0, 1]"
                    break
                row["seeds"].append({"seed": seed, "min_distance": min_distance(x), "max_abs_corr": max_abs_corr(x), "cl2": cl2(x), "seconds": t})
            if row["status"] == "ok":
                s = row["seeds"]
                row["min_distance"] = statistics.mean(v["min_distance"] for v in s)
                row["max_abs_corr"] = statistics.mean(v["max_abs_corr"] for v in s)
                row["cl2"] = statistics.mean(v["cl2"] for v in s)
                row["median_seconds"] = statistics.median(v["seconds"] for v in s)
            log(f"design {n}x{d} {label}: " + describe(row, "min_distance"))
            results.append(row)
        mark_design_targets([r for r in results if (r["n"], r["d"]) == (n, d)])
    return results


def mark_design_targets(rows):
    """sprung's min distance at least the best peer's, in at most a tenth of the time of the
    fastest peer that reaches that (the best peer's) min distance."""
    peers = [r for r in rows if r["library"] != "sprung" and r["status"] == "ok"]
    for r in rows:
        if r["library"] != "sprung":
            continue
        if r["status"] != "ok":
            r["target"] = "n/a"
            continue
        if not peers:
            r["target"] = "no peer"
            continue
        best = max(p["min_distance"] for p in peers)
        ref = min((p for p in peers if p["min_distance"] >= best), key=lambda p: p["median_seconds"])
        fails = []
        if r["min_distance"] < best:
            fails.append(f"min dist {r['min_distance'] / best:.2f}x best peer")
        if r["median_seconds"] > 0.1 * ref["median_seconds"]:
            fails.append(f"time {r['median_seconds'] / ref['median_seconds']:.3g}x {ref['method']}")
        r["target"] = "yes" if not fails else "no: " + "; ".join(fails)


# ---------------------------------------------------------------------------------------------
# 4. surrogates
# ---------------------------------------------------------------------------------------------

FIT_METHODS = [
    ("scikit-learn GPR", "scikit-learn", "gpr"),
    ("SMT KRG", "smt", "krg"),
    ("egobox Gpx", "egobox", "gpx"),
    # The default: the kernel (Matern 5/2, 3/2, squared exponential; isotropic-ARD or product)
    # and the mean (constant or linear) chosen by LOO log predictive density.
    ("sprung fit, auto (default)", "sprung", "fixed:auto"),
    ("sprung fit, auto, noise estimated", "sprung", "estimated:auto"),
    # The model of the peers' rows (and sprung's default before issue 14).
    ("sprung fit, matern52", "sprung", "fixed:matern52"),
]


def surrogate_data(name, n, args):
    import numpy as np
    from scipy.stats import qmc

    f, domain = FUNCTIONS[name]
    d = len(domain)
    lo, hi = np.array(domain).T
    u_train = qmc.LatinHypercube(d=d, rng=args.train_seed).random(n)
    u_test = np.random.default_rng(args.test_seed).random((args.test_points, d))
    return u_train, f(lo + u_train * (hi - lo)), u_test, f(lo + u_test * (hi - lo))


def run_surrogates(args, workers, sprung):
    import numpy as np

    results = []
    timed_out = {}  # (function, method) -> the n at which it timed out
    tmp = tempfile.mkdtemp(prefix="peers-")
    try:
        for name in args.functions:
            for n in args.train_sizes:
                xt, yt, xs, ys = surrogate_data(name, n, args)
                d = xt.shape[1]
                train_csv, test_csv = os.path.join(tmp, "train.csv"), os.path.join(tmp, "test.csv")
                write_csv(train_csv, [f"x{i + 1}" for i in range(d)] + ["y"], np.column_stack([xt, yt]))
                write_csv(test_csv, [f"x{i + 1}" for i in range(d)], xs)
                rows = []
                for label, lib, method in FIT_METHODS:
                    row = {"function": name, "n": n, "d": d, "method": label, "library": lib, "status": "ok"}
                    timeout = args.lib_timeout.get(lib, args.fit_timeout)
                    if (name, label) in timed_out:
                        # a larger n only takes longer: not tried again
                        row.update(status="timeout", reason=f"skipped: > {timeout:g} s at n = {timed_out[(name, label)]}", timeout_seconds=timeout)
                        log(f"fit {name} n={n} {label}: " + describe(row, "nrmse"))
                        rows.append(row)
                        continue
                    if lib == "sprung":
                        if sprung["error"]:
                            status, reply = "na", sprung["error"]
                        else:
                            noise, _, kernel = method.partition(":")
                            cmd = [sprung["path"], "fit", "--train", train_csv, "--target", "y", "--test", test_csv,
                                   "--kernel", kernel or "auto", "--restarts", "4", "--noise", noise, "--seed", "0",
                                   # The peers compute no Sobol indices: time the fit and prediction alone.
                                   "--no-sensitivity"]
                            status, t, out, reply = run_process(cmd, timeout)
                            if status == "ok":
                                try:
                                    ms = parse_csv(out, ["mean", "sd"])
                                    if ms.shape[0] != len(ys):
                                        raise ValueError(f"{ms.shape[0]} rows for {len(ys)} test points")
                                    mean, sd = ms[:, 0], ms[:, 1]
                                except (ValueError, IndexError) as e:
                                    status, reply = "na", f"unreadable output: {e}"
                    else:
                        job = {"op": "fit", "method": method, "x_train": xt.tolist(), "y_train": yt.tolist(), "x_test": xs.tolist()}
                        status, reply = workers[lib].call(job, timeout)
                        if status == "ok":
                            mean, sd, t = np.asarray(reply["mean"]), np.asarray(reply["sd"]), reply["t"]
                            if reply.get("note"):
                                row["note"] = reply["note"]
                    if status == "ok":
                        rmse = float(np.sqrt(np.mean((ys - mean) ** 2)))
                        row.update(
                            nrmse=rmse / float(np.std(ys)),
                            q2=float(1 - np.sum((ys - mean) ** 2) / np.sum((ys - ys.mean()) ** 2)),
                            coverage=float(np.mean(np.abs(ys - mean) <= 1.96 * sd)),
                            seconds=t,
                        )
                    else:
                        row["status"] = status
                        row["reason"] = reply if status != "timeout" else f"> {timeout:g} s"
                        row["timeout_seconds"] = timeout
                        if status == "timeout":
                            timed_out[(name, label)] = n
                    log(f"fit {name} n={n} {label}: " + describe(row, "nrmse"))
                    rows.append(row)
                mark_fit_targets(rows)
                results.extend(rows)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return results


def mark_fit_targets(rows):
    """NRMSE at most the best peer's (issue 14), coverage in [0.90, 0.99], time at
    most a tenth of scikit-learn's and at most half of egobox's."""
    peers = [r for r in rows if r["library"] != "sprung" and r["status"] == "ok"]
    by_lib = {r["library"]: r for r in rows if r["library"] != "sprung"}
    for r in rows:
        if r["library"] != "sprung":
            continue
        if r["status"] != "ok":
            r["target"] = "n/a"
            continue
        fails = []
        if peers:
            best = min(p["nrmse"] for p in peers)
            if r["nrmse"] > best:
                fails.append(f"NRMSE {r['nrmse'] / best:.2f}x best peer")
        if not 0.90 <= r["coverage"] <= 0.99:
            fails.append(f"coverage {r['coverage']:.3f}")
        for lib, factor in (("scikit-learn", 0.1), ("egobox", 0.5)):
            p = by_lib.get(lib)
            if p is None or p["status"] in ("na", "error"):
                continue  # nothing to compare with; the row says why
            ref = p["seconds"] if p["status"] == "ok" else p["timeout_seconds"]  # a timeout is a lower bound
            if r["seconds"] > factor * ref:
                fails.append(f"time {r['seconds'] / ref:.3g}x {lib}")
        r["target"] = "yes" if not fails else "no: " + "; ".join(fails)


# ---------------------------------------------------------------------------------------------
# 5. the report
# ---------------------------------------------------------------------------------------------


def log(msg):
    print(f"[peers {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def describe(row, key):
    if row["status"] == "ok":
        t = row.get("median_seconds", row.get("seconds"))
        return f"{key} {row[key]:.4g}, {fmt_time(t)}"
    return f"{row['status']}: {row.get('reason')}"


def fmt_time(s):
    if s is None:
        return ""
    if s < 1e-3:
        return f"{s * 1e6:.0f} µs"
    if s < 1:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def cell(row):
    """The text of a row that has no numbers."""
    reason = str(row.get("reason") or "").replace("|", "/").replace("\n", " ")
    if row["status"] == "timeout":
        return f"timeout ({reason})"
    if row["status"] == "na":
        return f"not available: {reason}"
    return f"failed: {reason}"


def machine():
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    except OSError:
        nproc = str(os.cpu_count())
    mem = ""
    try:
        kb = int(next(l for l in open("/proc/meminfo") if l.startswith("MemTotal")).split()[1])
        mem = f"{kb / 2**20:.0f} GiB"
    except (OSError, StopIteration, ValueError):
        pass
    return {"nproc": nproc, "cpu": cpu, "memory": mem, "kernel": platform.release(), "python": platform.python_version()}


def versions(status):
    from importlib import metadata

    out = {}
    for name, pinned in read_requirements():
        entry = status["packages"].get(name, {})
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not available: " + entry.get("error", "not installed")
        if entry.get("error"):
            out[name] = f"not available: {entry['error']}"
    return out


def render(report):
    a = report["settings"]
    m = report["machine"]
    L = []
    L.append(f"Run of {report['date']} ({'QUICK run: fewer seeds, sizes and short timeouts; not for comparison' if a['quick'] else 'full run'}), "
             f"`{report['command']}`, {report['duration_s'] / 60:.1f} min in all.")
    L.append("")
    L.append(f"Machine: {m['nproc']} CPUs (`nproc`), {m['cpu']}, {m['memory']} RAM, Linux {m['kernel']}, CPython {m['python']}; "
             "shared with other work, so times are indicative. Every library with its default threading.")
    L.append("")
    L.append("Versions: " + ", ".join(f"{k} {v}" for k, v in report["versions"].items()) + f"; sprung {report['sprung']['version']} "
             f"(`{report['sprung']['source']}`).")
    L.append("")
    if report.get("designs") is not None:
        L.append(f"### Designs (seeds {a['seeds'][0]}..{a['seeds'][-1]}, timeout {a['design_timeout']:g} s a call)")
        L.append("")
        L.append("All metrics on the unit cube, computed by the same code for every method: min distance = smallest "
                 "pairwise Euclidean distance (`scipy.spatial.distance.pdist`, higher is better), max |corr| = largest "
                 "absolute correlation between two columns (`numpy.corrcoef`), CL2 = centered L2 discrepancy "
                 "(`scipy.stats.qmc.discrepancy(method='CD')`, lower is better); means over the seeds; time = median over "
                 "the seeds. Peers are timed around the library call alone; sprung as the whole `sprung design` process "
                 f"(it includes process start: `sprung design --samples 3 --dims 1` takes {fmt_time(report['sprung'].get('startup_s')) or 'n/a'}). "
                 "Target (sprung rows): min distance at least the best peer's, in at most a tenth of the time of the fastest "
                 "peer that reaches the best peer's min distance (meant for `maximin`; shown for every criterion). "
                 "Settings: scipy `LatinHypercube(d, optimization=None|'random-cd', rng=seed)`; pyDOE3 `lhs(D, samples=N, "
                 "criterion='maximin', seed=seed)` with `iterations` at its default (5); pymoo `sampling_lhs(N, D, "
                 "criterion=criterion_maxmin)` with `n_iter` at its default (50); SMT `LHS(criterion='ese', seed=seed)`; "
                 "egobox `lhs(xspecs, N, seed=seed)` (egobox 1.0 has no `Lhs(kind=LhsKind.Optimized)` any more; `lhs` is "
                 "its optimised, ESE, design); `sprung design --samples N --dims D --criterion C --seed S` (default "
                 "10 000 maximin swaps).")
        L.append("")
        for n, d in a["design_sizes"]:
            L.append(f"**N = {n}, D = {d}**")
            L.append("")
            L.append("| method | min distance | max abs corr | CL2 | median time | target |")
            L.append("|---|---|---|---|---|---|")
            for r in report["designs"]:
                if (r["n"], r["d"]) != (n, d):
                    continue
                tgt = r.get("target", "")
                if r["status"] == "ok":
                    L.append(f"| {r['method']} | {r['min_distance']:.4f} | {r['max_abs_corr']:.4f} | {r['cl2']:.3e} | {fmt_time(r['median_seconds'])} | {tgt} |")
                else:
                    L.append(f"| {r['method']} | {cell(r)} | | | | {tgt} |")
            L.append("")
    if report.get("surrogates") is not None:
        extra = "".join(f", {k} {v:g} s" for k, v in a["lib_timeout"].items())
        L.append(f"### Surrogates (timeout {a['fit_timeout']:g} s a fit{extra}; after a timeout the larger n of that method are skipped)")
        L.append("")
        L.append(f"Training points: one scipy `LatinHypercube` (plain, seed {a['train_seed']}) per n, the same for every method; "
                 f"{a['test_points']} uniform random test points (numpy `default_rng({a['test_seed']})`); inputs scaled to the unit "
                 "cube for every method, test functions evaluated on their domains (Branin [-5, 10] x [0, 15], Hartmann 6-D "
                 "[0, 1]^6, Borehole, OTL circuit and piston on the ranges of the Virtual Library of Simulation Experiments). NRMSE = RMSE / sd of the "
                 "test targets; Q2 = 1 - SSE / SST on the test set; coverage = fraction of test points with |y - mean| <= "
                 "1.96 sd. Time = fit plus prediction of mean and sd at every test point; for sprung the whole `sprung fit` "
                 "process (CSV reading and writing included). Models: scikit-learn `GaussianProcessRegressor` with "
                 "ConstantKernel x Matern(nu=2.5, one length scale per input) + WhiteKernel, `normalize_y=True`, "
                 "`n_restarts_optimizer=4` (5 starts); SMT `KRG(corr='matern52', poly='constant', n_start=5)`; egobox "
                 "`Gpx.builder(regr_spec=CONSTANT, corr_spec=MATERN52, theta_n_start=5)` (SMT and egobox with their default "
                 "nugget, no noise estimated); sprung `fit --kernel auto --restarts 4 --noise fixed|estimated --seed 0 --no-sensitivity` (auto: the default, "
                 "every kernel and mean compared by leave-one-out log predictive density), and `--kernel matern52 --noise fixed`, the peers' model. "
                 "Target (sprung rows): NRMSE at most the best peer's, coverage in [0.90, 0.99], time at most a tenth "
                 "of scikit-learn's and at most half of egobox's (a peer's timeout counts as its time, a lower bound).")
        L.append("")
        for name in a["functions"]:
            for n in a["train_sizes"]:
                rows = [r for r in report["surrogates"] if r["function"] == name and r["n"] == n]
                if not rows:
                    continue
                L.append(f"**{name} (D = {rows[0]['d']}), n = {n}**")
                L.append("")
                L.append("| method | NRMSE | Q2 | coverage 95 % | fit + predict | target |")
                L.append("|---|---|---|---|---|---|")
                for r in rows:
                    tgt = r.get("target", "")
                    label = r["method"] + (f" ({r['note']})" if r.get("note") else "")
                    if r["status"] == "ok":
                        L.append(f"| {label} | {r['nrmse']:.4f} | {r['q2']:.4f} | {r['coverage']:.3f} | {fmt_time(r['seconds'])} | {tgt} |")
                    else:
                        L.append(f"| {label} | {cell(r)} | | | | {tgt} |")
                L.append("")
    return "\n".join(L)


def replace_marked_section(path, body):
    text = open(path).read()
    begin, end = "<!-- peers:begin -->", "<!-- peers:end -->"
    if begin not in text or end not in text:
        log(f"no {begin} ... {end} markers in {path}; not updated")
        return
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    open(path, "w").write(f"{head}{begin}\n{body}\n{end}{tail}")
    log(f"updated the peers section of {path}")


# ---------------------------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------------------------


def parse_sizes(text):
    out = []
    for part in text.split(","):
        n, _, d = part.partition("x")
        out.append((int(n), int(d)))
    return out


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="seeds 0..1, n up to 200, short timeouts: a few minutes, for testing")
    p.add_argument("--sprung", help="a sprung binary to use (default: cargo build --release, target/release/sprung)")
    p.add_argument("--venv", default=DEFAULT_VENV, help="virtual environment to make and use (default target/peers-venv)")
    p.add_argument("--seeds", type=int, help="design seeds 0..SEEDS-1 (default 5, quick 2)")
    p.add_argument("--design-sizes", type=parse_sizes, help="NxD,NxD,... (default 20x4,100x6,1000x10)")
    p.add_argument("--design-timeout", type=float, help="seconds per design call (default 300, quick 20)")
    p.add_argument("--train-sizes", help="n,n,... (default 20,50,200,1000; quick 20,50,200)")
    p.add_argument("--fit-timeout", type=float, help="seconds per fit (default 300, quick 30)")
    p.add_argument("--lib-timeout", default="", help="per-library fit timeouts overriding --fit-timeout, e.g. scikit-learn=600,smt=120 (libraries: scikit-learn, smt, egobox, sprung)")
    p.add_argument("--functions", default="branin,hartmann6,borehole,otl,piston")
    p.add_argument("--test-points", type=int, default=2000)
    p.add_argument("--train-seed", type=int, default=2026)
    p.add_argument("--test-seed", type=int, default=7)
    p.add_argument("--skip-designs", action="store_true")
    p.add_argument("--skip-surrogates", action="store_true")
    p.add_argument("--out", help="markdown output (default docs/peers/latest.md, quick target/peers/quick.md); the JSON goes next to it")
    p.add_argument("--no-benchmarks-md", action="store_true", help="do not replace the peers section of docs/BENCHMARKS.md")
    p.add_argument("--worker", help=argparse.SUPPRESS)
    a = p.parse_args()
    q = a.quick
    a.seeds = list(range(a.seeds if a.seeds is not None else (2 if q else 5)))
    a.design_sizes = a.design_sizes or [(20, 4), (100, 6), (1000, 10)]
    a.design_timeout = a.design_timeout if a.design_timeout is not None else (20.0 if q else 300.0)
    a.train_sizes = [int(v) for v in (a.train_sizes or ("20,50,200" if q else "20,50,200,1000")).split(",")]
    a.fit_timeout = a.fit_timeout if a.fit_timeout is not None else (30.0 if q else 300.0)
    a.lib_timeout = {k.strip(): float(v) for k, _, v in (part.partition("=") for part in a.lib_timeout.split(",") if part)}
    a.functions = [f for f in a.functions.split(",") if f]
    for f in a.functions:
        if f not in FUNCTIONS:
            p.error(f"unknown function {f} (one of {', '.join(FUNCTIONS)})")
    if a.out is None:
        a.out = os.path.join(REPO, "target", "peers", "quick.md") if q else os.path.join(REPO, "docs", "peers", "latest.md")
    return a


def get_sprung(args):
    info = {"error": None, "path": None, "source": None, "version": "?"}
    if args.sprung:
        info["path"], info["source"] = os.path.abspath(args.sprung), args.sprung
    else:
        log("cargo build --release")
        r = subprocess.run(["cargo", "build", "--release"], cwd=REPO, capture_output=True, text=True)
        if r.returncode != 0:
            info["error"] = "cargo build --release failed: " + last_line(r.stderr)
            return info
        info["path"], info["source"] = os.path.join(REPO, "target", "release", "sprung"), "cargo build --release"
    if not os.access(info["path"], os.X_OK):
        info["error"] = f"no executable at {info['path']}"
        return info
    r = subprocess.run([info["path"], "--version"], capture_output=True, text=True)
    info["version"] = r.stdout.strip().split()[-1] if r.returncode == 0 and r.stdout.strip() else "?"
    try:
        info["commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True).stdout.strip()
        info["version"] += f" at {info['commit']}"
    except OSError:
        pass
    times = []
    for _ in range(5):
        status, t, _, _ = run_process([info["path"], "design", "--samples", "3", "--dims", "1", "--criterion", "random"], 30)
        if status == "ok":
            times.append(t)
    info["startup_s"] = statistics.median(times) if times else None
    return info


def main():
    if "--worker" in sys.argv:
        worker_main(sys.argv[sys.argv.index("--worker") + 1])
        return
    args = parse_args()
    venv = os.path.abspath(args.venv)
    if os.path.realpath(sys.prefix) != os.path.realpath(venv):
        ensure_venv(venv)
        py = os.path.join(venv, "bin", "python")
        os.execv(py, [py, os.path.abspath(__file__), *sys.argv[1:]])
    status = json.load(open(os.path.join(venv, "peers-status.json")))
    started = time.time()
    sprung = get_sprung(args)
    log(f"sprung: {sprung['path']} {sprung['error'] or ''}")
    workers = {}
    for lib in WORKER_LIBS:
        entry = status["packages"].get(lib, {})
        workers[lib] = Worker(lib, entry.get("error"))
    report = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(started)),
        "command": " ".join(["benches/peers/compare.py", *sys.argv[1:]]),
        "machine": machine(),
        "versions": versions(status),
        "sprung": {k: v for k, v in sprung.items() if k != "error"} | {"error": sprung["error"]},
        "settings": {k: v for k, v in vars(args).items() if k not in ("worker", "out", "venv", "sprung")},
    }
    try:
        report["designs"] = None if args.skip_designs else run_designs(args, workers, sprung)
        report["surrogates"] = None if args.skip_surrogates else run_surrogates(args, workers, sprung)
    finally:
        for w in workers.values():
            w.stop()
    report["duration_s"] = time.time() - started
    md = render(report)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    open(args.out, "w").write(md + "\n")
    json_path = os.path.splitext(args.out)[0] + ".json"
    json.dump(report, open(json_path, "w"), indent=1)
    log(f"wrote {args.out} and {json_path} ({report['duration_s'] / 60:.1f} min)")
    if not args.quick and not args.no_benchmarks_md:
        replace_marked_section(os.path.join(REPO, "docs", "BENCHMARKS.md"), md)


if __name__ == "__main__":
    main()
