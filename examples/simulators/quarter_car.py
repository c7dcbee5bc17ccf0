#!/usr/bin/env python3
"""Linear quarter car on a seeded ISO 8608 random road: an example simulator command for sprung.

Protocol (what sprung does for every sample; see README.md, "Simulator commands"):
  stdin   one JSON object, then end of file:
            {"job": 7, "sample": 3,
             "parameters": {"spring_stiffness_n_per_m": 24000.0, "damping_n_s_per_m": 1800.0},
             "units": {"spring_stiffness_n_per_m": "N/m", "damping_n_s_per_m": "N s/m"}}
  stdout  one JSON object: {"responses": {"sprung_acceleration_rms": 1.23, ...}}
          (every configured response, finite numbers; other keys are ignored)
  exit    0 on success. A non-zero exit fails the sample with the end of stderr as the reason;
          running past the configured timeout_s gets the process group killed and the sample
          failed; output that is not such JSON, or lacks a response, fails the sample too.

Model: two masses (sprung m_s, unsprung m_u), suspension spring k_s and damper c_s, tyre spring
k_t, no tyre damping, driven at speed v over a class C road (ISO 8608: Gd(n) = Gd(n0) (n/n0)^-2,
Gd(n0) = 256e-6 m^3 the class geometric mean, n0 = 0.1 cycles/m). The road is a sum of
harmonics z_r(t) = sum_k A_k cos(2 pi f_k t + phi_k) with phases from random.Random(seed) and
temporal frequencies f_k = m_k / T (integers m_k, T the averaging window), so the harmonics are
orthogonal over the window and the steady-state RMS equals the frequency-response sum
sqrt(sum_k |H(2 pi f_k)|^2 A_k^2 / 2), which the tests check. Integration: classical RK4 with
dt = 2 ms; the first SETTLE_S seconds (transient) are discarded, RMS over the next T seconds.

Responses: sprung_acceleration_rms [m/s^2] (comfort), suspension_travel_rms [m] (RMS of
z_s - z_u), tyre_load_rms [N] (RMS of the dynamic tyre force, road holding).

Hooks for testing the server (environment variables, e.g. set in the [[simulator]] env table):
  QUARTER_CAR_SLEEP_SAMPLES  comma-separated sample indices that hang (sleep an hour, after
                             starting a `sleep` child that must die with the process group)
  QUARTER_CAR_FAIL_SAMPLES   comma-separated sample indices that exit with status 3
  QUARTER_CAR_LOG_DIR        directory receiving one file per run: "sample start_s end_s"
                             (and "sample child_pid" files for the hanging runs)
  QUARTER_CAR_EXTRA_S        seconds to sleep in every run (to make runs overlap)
  QUARTER_CAR_ROAD_SEED      road phase seed (default 2025)
Run with --describe-road to print the road's lines ({"frequencies_hz", "amplitudes_m"}) as JSON.

Python 3 standard library only.
"""

import json
import math
import os
import random
import subprocess
import sys
import time

SPRUNG_MASS_KG = 300.0
UNSPRUNG_MASS_KG = 40.0
TYRE_STIFFNESS_N_PER_M = 200_000.0
SPEED_M_PER_S = 20.0
GD_N0_M3 = 256e-6  # ISO 8608 class C, geometric mean
N0_CYCLES_PER_M = 0.1
WINDOW_S = 10.0
SETTLE_S = 5.0
DT_S = 0.002
# Line frequencies m / WINDOW_S for 48 log-spaced integers m: 0.3 Hz to 30 Hz.
LINES = sorted({int(round(3 * 100 ** (i / 47))) for i in range(48)})


def road_lines(seed):
    """(frequency_hz, amplitude_m, phase_rad) of each harmonic of the road."""
    rng = random.Random(seed)
    freqs = [m / WINDOW_S for m in LINES]
    out = []
    for k, f in enumerate(freqs):
        lo = freqs[k - 1] if k > 0 else f * f / freqs[1]
        hi = freqs[k + 1] if k + 1 < len(freqs) else f * f / freqs[-2]
        band_hz = (hi - lo) / 2.0
        n = f / SPEED_M_PER_S  # spatial frequency, cycles/m
        gd_n = GD_N0_M3 * (n / N0_CYCLES_PER_M) ** -2.0  # m^3
        band_n = band_hz / SPEED_M_PER_S  # cycles/m
        out.append((f, math.sqrt(2.0 * gd_n * band_n), rng.uniform(0.0, 2.0 * math.pi)))
    return out


def simulate(ks, cs, lines):
    ms, mu, kt = SPRUNG_MASS_KG, UNSPRUNG_MASS_KG, TYRE_STIFFNESS_N_PER_M
    omegas = [(2.0 * math.pi * f, a, p) for f, a, p in lines]

    def road(t):
        return sum(a * math.cos(w * t + p) for w, a, p in omegas)

    def deriv(state, zr):
        zs, vs, zu, vu = state
        fs = ks * (zs - zu) + cs * (vs - vu)
        return (vs, -fs / ms, vu, (fs - kt * (zu - zr)) / mu)

    steps = int(round((SETTLE_S + WINDOW_S) / DT_S))
    settle = int(round(SETTLE_S / DT_S))
    state = (0.0, 0.0, 0.0, 0.0)
    acc2 = travel2 = tyre2 = 0.0
    count = 0
    zr0 = road(0.0)
    for i in range(steps):
        t = i * DT_S
        zr_half, zr1 = road(t + DT_S / 2), road(t + DT_S)
        k1 = deriv(state, zr0)
        k2 = deriv(tuple(s + DT_S / 2 * d for s, d in zip(state, k1)), zr_half)
        k3 = deriv(tuple(s + DT_S / 2 * d for s, d in zip(state, k2)), zr_half)
        k4 = deriv(tuple(s + DT_S * d for s, d in zip(state, k3)), zr1)
        state = tuple(
            s + DT_S / 6 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4)
        )
        zr0 = zr1
        if i + 1 > settle:
            zs, vs, zu, vu = state
            acc = deriv(state, zr1)[1]
            acc2 += acc * acc
            travel2 += (zs - zu) ** 2
            tyre2 += (kt * (zu - zr1)) ** 2
            count += 1
    return {
        "sprung_acceleration_rms": math.sqrt(acc2 / count),
        "suspension_travel_rms": math.sqrt(travel2 / count),
        "tyre_load_rms": math.sqrt(tyre2 / count),
    }


def indices(name):
    return {int(s) for s in os.environ.get(name, "").split(",") if s.strip()}


def main():
    seed = int(os.environ.get("QUARTER_CAR_ROAD_SEED", "2025"))
    if sys.argv[1:] == ["--describe-road"]:
        lines = road_lines(seed)
        print(json.dumps({"frequencies_hz": [f for f, _, _ in lines],
                          "amplitudes_m": [a for _, a, _ in lines]}))
        return 0
    start = time.time()
    request = json.load(sys.stdin)
    sample = request.get("sample")
    params = request["parameters"]
    log_dir = os.environ.get("QUARTER_CAR_LOG_DIR")
    if sample in indices("QUARTER_CAR_SLEEP_SAMPLES"):
        child = subprocess.Popen(["sleep", "3600"])
        if log_dir:
            with open(os.path.join(log_dir, f"child-{sample}"), "w") as f:
                f.write(f"{sample} {child.pid}\n")
            with open(os.path.join(log_dir, f"hang-{sample}-{os.getpid()}"), "w") as f:
                f.write(f"{sample} {start}\n")
        time.sleep(3600)
    if sample in indices("QUARTER_CAR_FAIL_SAMPLES"):
        print(f"quarter_car: deliberate failure for sample {sample} (QUARTER_CAR_FAIL_SAMPLES)",
              file=sys.stderr)
        return 3
    ks = float(params["spring_stiffness_n_per_m"])
    cs = float(params["damping_n_s_per_m"])
    if not (ks > 0 and cs > 0):
        print(f"quarter_car: stiffness and damping must be positive, got {ks}, {cs}",
              file=sys.stderr)
        return 2
    responses = simulate(ks, cs, road_lines(seed))
    time.sleep(float(os.environ.get("QUARTER_CAR_EXTRA_S", "0")))
    if log_dir:
        with open(os.path.join(log_dir, f"run-{sample}-{os.getpid()}"), "w") as f:
            f.write(f"{sample} {start} {time.time()}\n")
    print(json.dumps({"responses": responses}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
