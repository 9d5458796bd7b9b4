"""A user's own numpy objective optimised by three compctl optimisers through ask/tell.

The objective: recover the four parameters of a damped oscillation a * exp(-d t) * sin(w t + p) from 200
samples of it (least squares, optimum 0 at the true parameters). Run with the module on PYTHONPATH:
    PYTHONPATH=build/python /usr/bin/python3 examples/python/ask_tell.py
"""
import sys

import numpy as np

import compctl

t = np.linspace(0.0, 10.0, 200)
truth = np.array([1.5, 0.3, 2.0, 0.5])  # a, d, w, p


def oscillation(P):
    """One curve per row of P (candidates x 4)."""
    a, d, w, p = (P[:, i, None] for i in range(4))
    return a * np.exp(-d * t) * np.sin(w * t + p)


samples = oscillation(truth[None, :])[0]


def squared_error(X):
    """Vectorised: one fitness per candidate."""
    return np.sum((oscillation(X) - samples) ** 2, axis=1)


lower, upper = np.array([0.0, 0.0, 0.5, -np.pi]), np.array([3.0, 2.0, 3.0, np.pi])
print(f"{'optimizer':<16} {'best error':>12} {'evaluations':>12}  stop     parameters found")
errors = {}
for name in ["cma-es", "nlopt:LN_SBPLX", "rbm-es"]:
    opt = compctl.Optimizer(name, lower=lower, upper=upper, seed=7)
    while opt.stop_reason == "none" and opt.evaluations < 20000 and opt.best.fitness > 1e-12:
        X = opt.ask()
        opt.tell(X, squared_error(X))
    errors[name] = opt.best.fitness
    print(f"{name:<16} {opt.best.fitness:12.3g} {opt.evaluations:12d}  {opt.stop_reason:<8} {np.round(opt.best.x, 4)}")
print(f"true parameters {truth}")
# CMA-ES (with restarts) finds the true parameters; the others are shown for comparison.
sys.exit(0 if errors["cma-es"] < 1e-8 else 1)
