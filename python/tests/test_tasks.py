"""Tasks by name and Python callables as tasks; batches in parallel with the GIL released."""
import os
import threading
import time

import numpy as np
import pytest

import compctl
from conftest import sphere


def test_rosenbrock_by_name(rosenbrock10):
    assert rosenbrock10.name == "rosenbrock" and rosenbrock10.dimension == 10
    assert rosenbrock10.evaluate(np.ones(10)) == 0.0
    assert rosenbrock10.evaluate(np.zeros(10)) == 9.0
    assert rosenbrock10.known_optimum == 0.0
    assert rosenbrock10.describe()["dimension"] == 10


def test_batches_give_the_bits_of_single_evaluations_on_any_thread_count(rosenbrock10):
    X = np.random.default_rng(1).uniform(-2, 2, size=(33, 10))
    one_by_one = np.array([rosenbrock10.evaluate(x, index=i) for i, x in enumerate(X)])
    assert np.array_equal(rosenbrock10.evaluate_batch(X), one_by_one)
    assert np.array_equal(rosenbrock10.evaluate_batch(X, threads=2), one_by_one)


def test_every_registered_task_builds_by_name_and_evaluates():
    names = compctl.tasks()
    assert {"rosenbrock", "sphere", "fit:T4", "snake-table:left"} <= set(names)
    for name in names:
        task = compctl.Task(name)
        centre = (task.init_lower + task.init_upper) / 2
        assert np.isfinite(task.evaluate(centre)), name


def test_bad_task_settings_raise_value_error_naming_the_field():
    with pytest.raises(ValueError, match="dimension"):
        compctl.Task("rosenbrock", dimension=0)
    with pytest.raises(ValueError, match="no-such-task"):
        compctl.Task("no-such-task")


def test_python_callables_per_candidate_and_vectorised_agree():
    per_candidate = compctl.Task(lambda x: float(np.sum(x ** 2)), lower=-1.0, upper=1.0, dimension=4)
    vectorised = compctl.Task(sphere, lower=-1.0, upper=1.0, dimension=4, vectorised=True)
    X = np.random.default_rng(2).uniform(-1, 1, size=(9, 4))
    assert np.array_equal(per_candidate.evaluate_batch(X), sphere(X))
    assert np.array_equal(vectorised.evaluate_batch(X), sphere(X))
    assert vectorised.evaluate(X[3]) == sphere(X[3])
    assert vectorised.name == "python:sphere"


def test_an_exception_in_a_python_task_names_the_candidate():
    def fails_on_negative_first(x):
        if x[0] < 0:
            raise ZeroDivisionError(f"negative {x[0]}")
        return 0.0

    task = compctl.Task(fails_on_negative_first, lower=-1.0, upper=1.0, dimension=2)
    X = np.array([[0.5, 0], [0.2, 0], [-0.3, 0], [-0.4, 0]])
    with pytest.raises(compctl.EvaluationError) as error:
        task.evaluate_batch(X)
    assert error.value.index == 2
    assert "ZeroDivisionError" in error.value.original_message and "negative -0.3" in error.value.original_message
    assert isinstance(error.value, RuntimeError)


def test_a_vectorised_task_returning_the_wrong_size_raises_value_error():
    task = compctl.Task(lambda X: np.zeros(1), lower=-1.0, upper=1.0, dimension=2, vectorised=True)
    with pytest.raises(ValueError, match="one fitness per row"):
        task.evaluate_batch(np.zeros((3, 2)))


def slow_task_and_batch():
    # bbob's Katsuura function (f23) in 40-D: about 20 us of work per candidate on 320 bytes of data, so the batch
    # is nearly all evaluation (the GIL released), not the copy of X into the candidates (the GIL held). Rosenbrock
    # in 20000-D, used before, spent most of its batch in that copy and failed on a machine with fast arithmetic.
    task = compctl.Task("bbob:f23", dimension=40)
    return task, np.random.default_rng(3).uniform(-4, 4, size=(4000, 40))


def test_a_cpp_batch_releases_the_gil():
    # While one Python thread waits in evaluate_batch, another keeps running Python code: it records the
    # times of its loop's turns, and some fall well inside the batch (between 10 % and 80 % of it). With the
    # GIL held through the batch, no Python code could run then at all.
    task, X = slow_task_and_batch()
    X = np.vstack([X, X])
    batch, finished, turns = [], threading.Event(), []

    def evaluate():
        start = time.perf_counter()
        task.evaluate_batch(X)
        batch.extend([start, time.perf_counter()])
        finished.set()

    worker = threading.Thread(target=evaluate)
    worker.start()
    while not finished.is_set():
        turns.append(time.perf_counter())
    worker.join()
    start, end = batch
    inside = [t for t in turns if start + 0.1 * (end - start) < t < start + 0.8 * (end - start)]
    print(f"batch of {len(X)} in {(end - start) * 1e3:.0f} ms; the other thread ran {len(inside)} turns inside it")
    assert len(inside) > 0


