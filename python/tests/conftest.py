"""The module under test is the one built into build/python (ctest sets PYTHONPATH to it)."""
import numpy as np
import pytest


def sphere(X):
    return np.sum(np.asarray(X) ** 2, axis=-1)


@pytest.fixture
def rosenbrock10():
    import compctl
    return compctl.Task("rosenbrock", dimension=10)


# One optimiser of each family: CMA-ES (and its separable and restart variants share its code), NLopt's
# derivative-free algorithms, RBM-ES, random search.
FAMILIES = ["cma-es", "nlopt:LN_SBPLX", "rbm-es", "random-search"]
