"""What ask/tell from Python costs, measured in one run against the same loop in C++ and against Debian's
python3-cmaes (CyberAgentAILab's CMA-ES), and evaluations to 1e-8 against python3-cmaes.

    PYTHONPATH=build/python /usr/bin/python3 python/bench_ask_tell.py [--repetitions 5] [--seeds 11]

1. Per generation, CMA-ES without restarts on the sphere at n = 10 and 100, the same population size
   (4 + floor(3 ln n)) on every side, every stop criterion off: compctl from C++ (the loop inside the module,
   the sphere computed in C++), compctl from Python (ask, numpy sphere, tell), python3-cmaes (its ask one
   candidate at a time, its tell of the list). Each figure is the fastest of --repetitions runs of
   --generations generations: on a shared machine the least disturbed one.
2. Evaluations until the best fitness is <= 1e-8 on sphere, ellipsoid (condition 1e6) and Rosenbrock at
   n = 10, --seeds seeds, budget 100000 evaluations; start uniform in [-4, 4]^n, sigma0 = 2 on every side
   (compctl's default for that region). The objectives are the same numpy functions for both libraries.
"""
import argparse
import math
import os
import sys
import time

import numpy as np

# This file sits beside the package's sources (python/compctl, without the extension): import the built
# module from PYTHONPATH, not them.
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]
import compctl  # noqa: E402
from cmaes import CMA

NO_STOP = {"tolfun": 0.0, "tolx": 0.0, "tolflatfitness": 1_000_000_000, "tolstagnation": 1_000_000_000,
           "tolconditioncov": 1e300}


def popsize(n):
    return 4 + int(3 * math.log(n))


def sphere(X):
    return np.einsum("ij,ij->i", X, X)


def ellipsoid(X):
    n = X.shape[1]
    return (X * X) @ (1e6 ** (np.arange(n) / (n - 1)))


def rosenbrock(X):
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


def per_generation_cpp(n, generations, seed):
    return compctl._compctl.time_ask_tell("cma-es-plain", n, generations, compctl._settings_text(NO_STOP), seed)


def per_generation_compctl(n, generations, seed):
    opt = compctl.Optimizer("cma-es-plain", lower=-np.inf, upper=np.inf, init_lower=-4.0, init_upper=4.0,
                            dimension=n, seed=seed, **NO_STOP)
    start = time.perf_counter()
    for _ in range(generations):
        X = opt.ask()
        opt.tell(X, sphere(X))
    elapsed = time.perf_counter() - start
    assert opt.stop_reason == "none", opt.stop_reason
    return elapsed / generations


def per_generation_cmaes(n, generations, seed):
    rng = np.random.default_rng(seed)
    opt = CMA(mean=rng.uniform(-4, 4, n), sigma=2.0, seed=seed, population_size=popsize(n))
    start = time.perf_counter()
    for _ in range(generations):
        solutions = []
        for _ in range(opt.population_size):
            x = opt.ask()
            solutions.append((x, float(x @ x)))
        opt.tell(solutions)
    return (time.perf_counter() - start) / generations


def evaluations_compctl(name, f, n, seed, budget, target):
    opt = compctl.Optimizer(name, lower=-np.inf, upper=np.inf, init_lower=-4.0, init_upper=4.0, dimension=n,
                            seed=seed)
    while opt.stop_reason == "none" and opt.evaluations < budget:
        X = opt.ask()
        opt.tell(X, f(X))
        if opt.best.fitness <= target:
            return opt.evaluations
    return None


def evaluations_cmaes(f, n, seed, budget, target):
    rng = np.random.default_rng(seed)
    opt = CMA(mean=rng.uniform(-4, 4, n), sigma=2.0, seed=seed)
    evaluations = 0
    while not opt.should_stop() and evaluations < budget:
        X = np.array([opt.ask() for _ in range(opt.population_size)])
        fitness = f(X)
        opt.tell(list(zip(X, fitness)))
        evaluations += len(X)
        if fitness.min() <= target:
            return evaluations
    return None


def summary(counts):
    reached = sorted(c for c in counts if c is not None)
    if not reached:
        return f"0/{len(counts)}", "-"
    q = np.percentile(reached, [25, 50, 75])
    return f"{len(reached)}/{len(counts)}", f"{q[1]:.0f} [{q[0]:.0f}, {q[2]:.0f}]"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--generations", type=int, default=200)
    parser.add_argument("--seeds", type=int, default=11)
    parser.add_argument("--budget", type=int, default=100_000)
    args = parser.parse_args()

    print(f"1. CMA-ES per generation (sphere, no restarts, fastest of {args.repetitions} runs of "
          f"{args.generations} generations)")
    print(f"{'n':>4} {'lambda':>6} {'C++ us':>9} {'Python us':>10} {'Py/C++':>7} {'cmaes us':>10} {'cmaes/Py':>9}")
    for n in (10, 100):
        cpp = min(per_generation_cpp(n, args.generations, 1 + r) for r in range(args.repetitions))
        py = min(per_generation_compctl(n, args.generations, 1 + r) for r in range(args.repetitions))
        ca = min(per_generation_cmaes(n, args.generations, 1 + r) for r in range(args.repetitions))
        print(f"{n:>4} {popsize(n):>6} {cpp * 1e6:9.1f} {py * 1e6:10.1f} {py / cpp:7.2f} {ca * 1e6:10.1f} "
              f"{ca / py:9.2f}")

    print(f"\n2. Evaluations to f <= 1e-8 at n = 10, {args.seeds} seeds, budget {args.budget}: "
          "reached, median [quartiles] of those reached")
    print(f"{'function':<11} {'compctl cma-es-plain':<28} {'compctl cma-es (IPOP)':<28} {'python3-cmaes':<28}")
    for label, f in (("sphere", sphere), ("ellipsoid", ellipsoid), ("rosenbrock", rosenbrock)):
        seeds = range(1, args.seeds + 1)
        plain = [evaluations_compctl("cma-es-plain", f, 10, s, args.budget, 1e-8) for s in seeds]
        ipop = [evaluations_compctl("cma-es", f, 10, s, args.budget, 1e-8) for s in seeds]
        theirs = [evaluations_cmaes(f, 10, s, args.budget, 1e-8) for s in seeds]
        cells = ["{:<5} {:<22}".format(*summary(c)) for c in (plain, ipop, theirs)]
        print(f"{label:<11} " + " ".join(cells))


if __name__ == "__main__":
    main()
