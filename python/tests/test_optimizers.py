"""Optimisers through ask/tell: arrays, seeds, states, errors."""
import json

import numpy as np
import pytest

import compctl
from conftest import FAMILIES, sphere


def make(name, seed=7, n=5, **params):
    return compctl.Optimizer(name, lower=-5.0, upper=5.0, init_lower=-2.0, init_upper=3.0, dimension=n, seed=seed,
                             **params)


def test_optimizers_lists_every_family_with_default_parameters():
    listed = compctl.optimizers()
    for name in FAMILIES + ["sep-cma-es", "nlopt:LN_BOBYQA"]:
        assert name in listed
        assert isinstance(listed[name]["parameters"], dict)
        assert listed[name]["summary"]
    assert listed["cma-es"]["parameters"]["popsize"] is None or listed["cma-es"]["parameters"]["popsize"] > 0


@pytest.mark.parametrize("name", FAMILIES)
def test_ask_gives_a_float64_row_per_candidate_inside_the_initial_region(name):
    X = make(name).ask()
    assert X.dtype == np.float64 and X.ndim == 2 and X.shape[1] == 5 and X.shape[0] >= 1
    assert X.flags.c_contiguous
    assert np.all(X >= -5.0) and np.all(X <= 5.0)


@pytest.mark.parametrize("name", FAMILIES)
def test_same_seed_same_bits_other_seed_other_candidates(name):
    a, b, c = make(name, seed=3), make(name, seed=3), make(name, seed=4)
    for _ in range(5):
        Xa, Xb, Xc = a.ask(), b.ask(), c.ask()
        assert np.array_equal(Xa, Xb)
        a.tell(Xa, sphere(Xa))
        b.tell(Xb, sphere(Xb))
        c.tell(Xc, sphere(Xc))
    assert a.best.fitness == b.best.fitness and np.array_equal(a.best.x, b.best.x)
    assert not np.array_equal(a.best.x, c.best.x)


@pytest.mark.parametrize("name", FAMILIES)
def test_saved_state_continues_bit_for_bit(name):
    original = make(name, popsize=8) if name == "cma-es" else make(name)
    for _ in range(4):
        X = original.ask()
        original.tell(X, sphere(X))
    state = original.save_state()
    json.loads(state)  # JSON text
    loaded = compctl.Optimizer.load_state(state)
    assert loaded.name == original.name and loaded.parameters == original.parameters
    assert loaded.evaluations == original.evaluations
    for _ in range(6):
        X, Y = original.ask(), loaded.ask()
        assert np.array_equal(X, Y)
        original.tell(X, sphere(X))
        loaded.tell(Y, sphere(Y))
    assert loaded.best.fitness == original.best.fitness and np.array_equal(loaded.best.x, original.best.x)


def test_a_malformed_state_raises_value_error():
    with pytest.raises(ValueError, match="compctl.Optimizer.save_state"):
        compctl.Optimizer.load_state('{"format": "something else"}')
    state = json.loads(make("cma-es").save_state())
    state["state"]["state"] = {}
    with pytest.raises(ValueError, match="malformed"):
        compctl.Optimizer.load_state(json.dumps(state))


def test_bad_parameters_raise_value_error_naming_the_field():
    with pytest.raises(ValueError, match="popsize") as error:
        make("cma-es", popsize=1)
    assert "1" in str(error.value)
    with pytest.raises(ValueError, match="no-such-optimizer"):
        make("no-such-optimizer")
    with pytest.raises(ValueError, match="init_lower|init_upper"):
        compctl.Optimizer("cma-es", lower=[0.0, 0.0], upper=[1.0, 1.0], init_lower=[2.0, 2.0], init_upper=[3.0, 3.0])


def test_nan_and_infinite_fitness_are_counted_and_never_best():
    opt = make("cma-es", popsize=6)
    X = opt.ask()
    f = sphere(X)
    f[0], f[3] = np.nan, np.inf
    opt.tell(X, f)
    assert opt.non_finite == 2 and opt.evaluations == 6
    assert opt.best.fitness == np.min(np.delete(f, [0, 3]))


def test_tell_checks_shapes():
    opt = make("cma-es")
    X = opt.ask()
    with pytest.raises(ValueError):
        opt.tell(X, sphere(X)[:-1])
    with pytest.raises(ValueError, match="columns"):
        opt.tell(X[:, :-1], sphere(X))


def test_best_is_none_before_the_first_tell():
    opt = make("cma-es")
    assert opt.best.x is None and opt.best.fitness == np.inf and opt.stop_reason == "none"
