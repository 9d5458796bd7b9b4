"""compctl.run: the C++ run loop from Python, and the same bits as a Python ask/tell loop."""
import json

import numpy as np
import pytest

import compctl
from conftest import FAMILIES


def python_loop(optimizer, task, generations):
    """The run loop written in Python with ask/tell: what compctl.run does, generation by generation."""
    for generation in range(1, generations + 1):
        if optimizer.stop_reason != "none":
            break
        X = optimizer.ask()
        optimizer.tell(X, task.evaluate_batch(X, seed=optimizer.seed, generation=generation))
    return optimizer


@pytest.mark.parametrize("name", FAMILIES)
def test_the_run_loop_and_a_python_ask_tell_loop_give_the_same_bits(name, rosenbrock10):
    in_cpp = compctl.Optimizer(name, space=rosenbrock10, seed=11)
    result = compctl.run(in_cpp, rosenbrock10, max_generations=40, threads=2)
    in_python = python_loop(compctl.Optimizer(name, space=rosenbrock10, seed=11), rosenbrock10, 40)
    assert result.evaluations == in_python.evaluations == in_cpp.evaluations
    assert result.best.fitness == in_python.best.fitness
    assert np.array_equal(result.best.x, in_python.best.x)
    assert result.generations == len(result.history["generation"])


def test_results_are_the_same_bits_on_one_and_two_threads(rosenbrock10):
    results = [compctl.run(compctl.Optimizer("cma-es", space=rosenbrock10, seed=5), rosenbrock10, budget=3000,
                           threads=t).json for t in (1, 2)]
    assert results[0] == results[1]
    assert json.loads(results[0])["evaluations"] >= 3000


def test_history_columns_are_numpy_arrays(rosenbrock10):
    r = compctl.run(compctl.Optimizer("cma-es", space=rosenbrock10, seed=5), rosenbrock10, max_generations=30)
    assert r.stop_reason == "max_generations" and r.generations == 30
    for column in ("generation", "evaluations", "best_fitness", "generation_best", "generation_median"):
        assert len(r.history[column]) == 30
    assert np.all(np.diff(r.history["best_fitness"]) <= 0)
    assert r.history["evaluations"][-1] == r.evaluations
    assert r.best.fitness == r.history["best_fitness"][-1]


def test_the_target_stops_the_run():
    task = compctl.Task("sphere", dimension=10)
    r = compctl.run(compctl.Optimizer("cma-es", space=task, seed=1), task, budget=100000, target=1e-8)
    assert r.stop_reason == "target_reached" and r.best.fitness <= 1e-8
    assert r.evaluations_to_target == r.evaluations


def test_the_callback_sees_every_generation_and_can_stop_the_run(rosenbrock10):
    seen = []

    def callback(record):
        seen.append(record["generation"])
        return record["generation"] < 7

    r = compctl.run(compctl.Optimizer("cma-es", space=rosenbrock10, seed=2), rosenbrock10, budget=10**6,
                    callback=callback)
    assert seen == list(range(1, 8)) and r.stop_reason == "callback"


def test_a_python_task_in_the_run_loop_counts_nan_and_names_a_failing_candidate():
    calls = []

    def nan_on_every_third(x):
        calls.append(1)
        return np.nan if len(calls) % 3 == 0 else float(np.sum(x ** 2))

    task = compctl.Task(nan_on_every_third, lower=-1.0, upper=1.0, dimension=3)
    r = compctl.run(compctl.Optimizer("cma-es", space=task, seed=3, popsize=6), task, max_generations=10, threads=2)
    assert r.evaluations == 60 and r.non_finite == 20 and np.isfinite(r.best.fitness)

    def fails_in_generation_3(x):
        calls.append(1)
        if len(calls) == 60 + 2 * 6 + 4:
            raise KeyError("oops")
        return float(np.sum(x ** 2))  # not constant: a flat fitness would make CMA-ES restart with a larger population

    task = compctl.Task(fails_in_generation_3, lower=-1.0, upper=1.0, dimension=3)
    with pytest.raises(compctl.EvaluationError) as error:
        compctl.run(compctl.Optimizer("cma-es", space=task, seed=3, popsize=6), task, max_generations=10)
    assert error.value.index == 3 and error.value.original_message == "KeyError: 'oops'"


def test_a_vectorised_python_task_gives_the_bits_of_a_per_candidate_one():
    per_candidate = compctl.Task(lambda x: float(np.sum(np.abs(x))), lower=-1.0, upper=1.0, dimension=4)
    vectorised = compctl.Task(lambda X: np.sum(np.abs(X), axis=1), lower=-1.0, upper=1.0, dimension=4,
                              vectorised=True)
    a, b = (compctl.run(compctl.Optimizer("cma-es", space=t, seed=9), t, budget=500).json
            for t in (per_candidate, vectorised))
    assert a == b


def test_an_exception_in_a_vectorised_task_or_a_callback_propagates_as_it_is(rosenbrock10):
    def broken(X):
        raise ArithmeticError("batch failed")

    task = compctl.Task(broken, lower=-1.0, upper=1.0, dimension=2, vectorised=True)
    with pytest.raises(ArithmeticError, match="batch failed"):
        compctl.run(compctl.Optimizer("cma-es", space=task), task, budget=100)

    def callback(record):
        raise LookupError("callback failed")

    with pytest.raises(LookupError, match="callback failed"):
        compctl.run(compctl.Optimizer("cma-es", space=rosenbrock10), rosenbrock10, budget=100, callback=callback)
