"""Baseline for docs/BENCHMARKS.md: scikit-learn's Gaussian-process fit on the same data as the
criterion bench `gp_fit_matern52_20x4_8_starts` (paper 003's 20-point plan, seed 2025, roll-angle
RMS response), with the same model: constant x Matern 5/2 with one length scale per input, a 1e-8
nugget, standardised outputs and 8 optimiser starts (1 + 7 restarts).

Usage: python3 benches/peers/gp_fit_sklearn.py DATA.json   (DATA: {"x": [[...]], "y": [...]})
Prints the median fit time over 30 runs and the fitted log marginal likelihood.
"""
import json
import statistics
import sys
import time
import warnings

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

warnings.filterwarnings("ignore")
data = json.load(open(sys.argv[1]))
x = np.array(data["x"])
y = np.array(data["y"])


def fit(seed):
    kernel = ConstantKernel(1.0, (1e-3, 1e3)) * Matern(length_scale=[1.0] * x.shape[1], length_scale_bounds=(1e-2, 1e2), nu=2.5)
    gp = GaussianProcessRegressor(kernel=kernel, alpha=1e-8, normalize_y=True, n_restarts_optimizer=7, random_state=seed)
    return gp.fit(x, y)


times = []
for seed in range(30):
    t0 = time.perf_counter()
    gp = fit(seed)
    times.append(time.perf_counter() - t0)
print(json.dumps({"median_s": statistics.median(times), "log_marginal_likelihood": gp.log_marginal_likelihood_value_, "kernel": str(gp.kernel_)}))
