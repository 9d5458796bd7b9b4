"""compctl.compare: the comparison study from Python gives what `compctl compare` gives, and writes its files."""
import json
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

import compctl

PROGRAM = pathlib.Path(os.environ.get("COMPCTL_BUILD_DIR", "build")) / "compctl"
needs_program = pytest.mark.skipif(not PROGRAM.exists(), reason=f"{PROGRAM} not built (target compctl_cli)")

# A small case: sphere in 5 dimensions, two optimisers, 3 trials, 600 evaluations each.
SMALL = dict(task="sphere", dimension=5, optimizers=["cma-es", "random-search"], trials=3, seed=3, budget=600)
SMALL_FLAGS = ["--task", "sphere", "--dim", "5", "--optimizers", "cma-es,random-search", "--trials", "3", "--seed",
               "3", "--max-evals", "600"]


def without_timings(report):
    """compare.json without the wall times, which differ from run to run."""
    if isinstance(report, dict):
        return {k: without_timings(v) for k, v in report.items() if k not in ("seconds", "seconds_median")}
    if isinstance(report, list):
        return [without_timings(v) for v in report]
    return report


def run_program(*flags):
    return subprocess.run([str(PROGRAM), "compare", "--quiet", *flags], capture_output=True, text=True, timeout=300)


@needs_program
def test_the_same_seed_gives_the_numbers_of_the_program(tmp_path):
    done = run_program(*SMALL_FLAGS, "--out", str(tmp_path / "program"))
    assert done.returncode == 0, done.stderr
    from_program = json.loads((tmp_path / "program" / "compare.json").read_text())
    report = compctl.compare(**SMALL, out=tmp_path / "python")
    assert len(report["runs"]) == 6 and [s["optimizer"] for s in report["summary"]] == SMALL["optimizers"]
    assert without_timings(report) == without_timings(from_program)
    # The files are written by the program's own writer: the same compare.json, CSVs and figure data.
    written = json.loads((tmp_path / "python" / "compare.json").read_text())
    assert without_timings(written) == without_timings(report)
    for name in ("compare.csv", "trials.csv", "compare_trials.dat", "compare.gp"):
        assert (tmp_path / "python" / name).exists(), name
    assert (tmp_path / "python" / "compare_trials.dat").read_text() == \
        (tmp_path / "program" / "compare_trials.dat").read_text()


def test_one_and_two_threads_give_the_same_runs():
    runs = [without_timings(compctl.compare(**SMALL, threads=t)["runs"]) for t in (1, 2)]
    assert runs[0] == runs[1]
    assert all(run["evaluations"] >= 600 for run in runs[0])


def test_a_python_task_is_compared_like_the_registered_one():
    # Random search's candidates do not depend on the fitnesses, so a numpy sphere on the registered sphere's
    # search space gives the same best candidates (its sums may differ in the last bit).
    sphere = compctl.Task("sphere", dimension=4)
    mine = compctl.Task(lambda X: np.sum(X**2, axis=1), sphere.lower, sphere.upper, sphere.init_lower,
                        sphere.init_upper, vectorised=True, name="numpy-sphere")
    lines = []
    settings = dict(optimizers=["random-search"], trials=2, seed=5, budget=300)
    in_python = compctl.compare(mine, **settings, progress=lines.append)
    in_cpp = compctl.compare("sphere", dimension=4, **settings)
    for a, b in zip(in_python["runs"], in_cpp["runs"], strict=True):
        assert a["best_genotype"] == b["best_genotype"]
        assert a["best_fitness"] == pytest.approx(b["best_fitness"], rel=1e-12)
    assert lines[-1] == "compare: 2 runs done"


def test_the_comparison_releases_the_gil():
    # While one Python thread waits in compare, another keeps running Python code: some of its loop's turns fall
    # well inside the comparison (between 10 % and 80 % of it). With the GIL held, none could.
    span, finished, turns = [], threading.Event(), []

    def study():
        start = time.perf_counter()
        compctl.compare("rosenbrock", dimension=20000, optimizers=["random-search"], trials=1, budget=600, threads=1)
        span.extend([start, time.perf_counter()])
        finished.set()

    worker = threading.Thread(target=study)
    worker.start()
    while not finished.is_set():
        turns.append(time.perf_counter())
    worker.join()
    start, end = span
    inside = [t for t in turns if start + 0.1 * (end - start) < t < start + 0.8 * (end - start)]
    print(f"compare in {(end - start) * 1e3:.0f} ms; the other thread ran {len(inside)} turns inside it")
    assert len(inside) > 0


@needs_program
@pytest.mark.parametrize("python_arguments, flags", [
    (dict(optimizer_parameters={"cma-es": {"popsize": -3}}), ["--optimizer-params", '{"cma-es":{"popsize":-3}}']),
    (dict(optimizers=["cma-es", "no-such-optimizer"]), ["--optimizers", "cma-es,no-such-optimizer"]),
    (dict(task_settings={"dimension": 0}), ["--task-settings", '{"dimension":0}']),
])
def test_bad_input_raises_value_error_with_the_programs_message(python_arguments, flags, tmp_path):
    arguments = dict(task="sphere", trials=2, budget=100, out=tmp_path / "never")
    arguments.update(python_arguments)
    with pytest.raises(ValueError) as error:
        compctl.compare(**arguments)
    done = run_program("--task", "sphere", "--trials", "2", "--max-evals", "100", *flags)
    assert done.returncode == 2
    assert done.stderr.strip() == f"compctl: error: {error.value}"
    assert not (tmp_path / "never").exists()  # refused before any work


def test_bad_arguments_of_python_name_the_field(tmp_path):
    with pytest.raises(ValueError, match="threads"):
        compctl.compare(threads=0)
    with pytest.raises(ValueError, match="trials"):
        compctl.compare(trials=0)
    with pytest.raises(ValueError, match="task_settings"):
        compctl.compare(compctl.Task("sphere", dimension=3), task_settings={"dimension": 4})
    (tmp_path / "a-file").write_text("")
    with pytest.raises(ValueError, match="out"):
        compctl.compare(trials=1, budget=50, out=tmp_path / "a-file")
