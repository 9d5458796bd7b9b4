"""compctl from Python: every compctl optimiser behind one ask/tell on numpy arrays, explicitly seeded,
with checkpoints; compctl's tasks (C++ ones evaluated in parallel with the GIL released) and Python
callables as tasks; the run loop; the comparison study; compositional controllers.

    import numpy as np, compctl
    opt = compctl.Optimizer("cma-es", lower=-5.0, upper=5.0, dimension=10, seed=7)
    while opt.stop_reason == "none" and opt.evaluations < 20000:
        X = opt.ask()                       # one row per candidate
        opt.tell(X, np.sum(X**2, axis=1))
    print(opt.best.fitness)
"""

import json
from typing import Callable, NamedTuple, Optional

import numpy as np

from . import _compctl
from ._compctl import EvaluationError

__all__ = ["Best", "Controller", "EvaluationError", "Optimizer", "RunResult", "Task", "compare", "optimizers", "run",
           "tasks"]


def _settings_text(settings: dict) -> str:
    # allow_nan=False: JSON has no infinity; the C++ side would reject the text with a less clear message.
    return json.dumps(settings, allow_nan=False)


def _box(dimension, lower, upper, init_lower, init_upper):
    """The four bound arrays of a search space; scalars are broadcast to the dimension, the initial region
    defaults to the hard bounds."""
    init_lower = lower if init_lower is None else init_lower
    init_upper = upper if init_upper is None else init_upper
    given = [np.asarray(v, dtype=np.float64) for v in (lower, upper, init_lower, init_upper)]
    if dimension is None:
        sizes = {v.size for v in given if v.ndim == 1}
        if len(sizes) != 1:
            raise ValueError("give dimension=, or bounds as 1-D arrays of one size")
        dimension = sizes.pop()
    return [np.broadcast_to(v, (dimension,)).copy() for v in given]


def optimizers() -> dict:
    """Every registered optimiser: name -> {"summary": one line, "parameters": the defaults}."""
    return {name: {"summary": summary, "parameters": json.loads(_compctl.default_parameters(name))}
            for name, summary in _compctl.optimizer_infos()}


def tasks() -> dict:
    """Every registered task: name -> one-line summary."""
    return dict(_compctl.task_infos())


class Best(NamedTuple):
    x: Optional[np.ndarray]  # None before the first finite fitness
    fitness: float


class Optimizer:
    """A compctl optimiser driven by ask/tell.

    Optimizer(name, lower=, upper=, init_lower=, init_upper=, dimension=, seed=, **params): bounds are arrays
    or scalars (then give dimension=); the initial region defaults to the bounds. Or space=task to take a
    task's search space. params are the optimiser's parameters (see optimizers()); a bad one raises
    ValueError naming it.
    """

    def __init__(self, name: str, lower=None, upper=None, init_lower=None, init_upper=None, *, dimension=None,
                 seed: int = 1, space=None, **params):
        if space is not None:
            lower, upper, init_lower, init_upper = space.lower, space.upper, space.init_lower, space.init_upper
        if lower is None or upper is None:
            raise ValueError("give lower= and upper= (or space=task)")
        box = _box(dimension, lower, upper, init_lower, init_upper)
        self._impl = _compctl.Optimizer(name, *box, _settings_text(params), seed)

    @classmethod
    def load_state(cls, state: str) -> "Optimizer":
        """The optimiser save_state() wrote, going on bit for bit where it stopped."""
        optimizer = cls.__new__(cls)
        optimizer._impl = _compctl.Optimizer.load_state(state)
        return optimizer

    def save_state(self) -> str:
        """The whole state (parameters, search space, seed, internal state) as JSON text."""
        return self._impl.save_state()

    def ask(self) -> np.ndarray:
        """The next candidates, a 2-D float64 array with one row each."""
        return self._impl.ask()

    def tell(self, X, f) -> None:
        """The fitnesses f (to minimise) of the rows of X, in the order asked. NaN and infinities count as
        the worst fitness, and in non_finite."""
        self._impl.tell(X, np.asarray(f, dtype=np.float64))

    name = property(lambda self: self._impl.name)
    dimension = property(lambda self: self._impl.dimension)
    seed = property(lambda self: self._impl.seed)
    evaluations = property(lambda self: self._impl.evaluations)
    non_finite = property(lambda self: self._impl.non_finite)
    stop_reason = property(lambda self: self._impl.stop_reason, doc='"none" while it wants to go on')
    stop_message = property(lambda self: self._impl.stop_message)

    @property
    def parameters(self) -> dict:
        """The resolved parameters, defaults filled in."""
        return json.loads(self._impl.parameters)

    @property
    def best(self) -> Best:
        return Best(self._impl.best_x, self._impl.best_fitness)

    def __repr__(self):
        return f"compctl.Optimizer({self.name!r}, dimension={self.dimension}, seed={self.seed})"


class Task:
    """What is optimised, fitness to minimise.

    Task("rosenbrock", dimension=10), Task("fit:T4"), Task("snake-table:left", ...): a registered task
    by name, its settings as keywords (see tasks()). Evaluated in C++ with the GIL released.

    Task(f, lower=, upper=, init_lower=, init_upper=, dimension=, vectorised=False): a Python callable,
    f(x) -> float for a 1-D x, or vectorised f(X) -> 1-D array for a 2-D X (one row per candidate).
    """

    def __init__(self, name_or_function, lower=None, upper=None, init_lower=None, init_upper=None, *,
                 dimension=None, vectorised: bool = False, name: Optional[str] = None, **settings):
        if callable(name_or_function):
            if settings:
                raise ValueError(f"unknown keywords for a Python task: {sorted(settings)}")
            box = _box(dimension, lower, upper, init_lower, init_upper)
            label = "python:" + (name or getattr(name_or_function, "__name__", "function"))
            self._impl = _compctl.Task.python(name_or_function, vectorised, *box, label)
        else:
            given = dict(lower=lower, upper=upper, init_lower=init_lower, init_upper=init_upper, dimension=dimension)
            settings.update({k: v for k, v in given.items() if v is not None})
            settings = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in settings.items()}
            self._impl = _compctl.Task.registered(name_or_function, _settings_text(settings))

    name = property(lambda self: self._impl.name)
    dimension = property(lambda self: self._impl.dimension)
    lower = property(lambda self: self._impl.lower)
    upper = property(lambda self: self._impl.upper)
    init_lower = property(lambda self: self._impl.init_lower)
    init_upper = property(lambda self: self._impl.init_upper)
    known_optimum = property(lambda self: self._impl.known_optimum, doc="None when unknown")

    def describe(self) -> dict:
        return json.loads(self._impl.describe())

    def evaluate(self, x, *, seed: int = 0, generation: int = 0, index: int = 0) -> float:
        """The fitness of one candidate (a noisy task draws its noise from seed, generation and index)."""
        return self._impl.evaluate(x, seed, generation, index)

    def evaluate_batch(self, X, *, threads: int = 1, seed: int = 0, generation: int = 0) -> np.ndarray:
        """The fitnesses of the rows of X, row i with index i; C++ tasks on `threads` threads, the same bits
        for any count. A failing candidate raises EvaluationError with its index."""
        return self._impl.evaluate_batch(X, threads, seed, generation)

    def __repr__(self):
        return f"compctl.Task({self.name!r}, dimension={self.dimension})"


class RunResult(NamedTuple):
    best: Best
    evaluations: int
    generations: int
    evaluations_to_target: Optional[int]
    non_finite: int
    stop_reason: str
    stop_message: str
    seconds: float
    history: dict  # column name -> numpy array, one entry per generation
    json: str      # the C++ RunResult::to_json without timings, for bit-for-bit comparisons


def run(optimizer: Optimizer, task: Task, *, budget: Optional[int] = None, max_generations: int = 0,
        target: Optional[float] = None, max_seconds: float = 0.0, threads: int = 1,
        callback: Optional[Callable[[dict], Optional[bool]]] = None, record_history: bool = True) -> RunResult:
    """compctl's run loop: ask, evaluate, tell until the budget (evaluations), max_generations, the target,
    max_seconds or the optimiser stops it. C++ tasks run on `threads` threads with the GIL released.
    callback(record) is called after every generation with a dict (generation, evaluations, best_fitness,
    ...); returning False stops the run. Noisy tasks draw their noise from the optimiser's seed, as in C++."""
    r = _compctl.run(optimizer._impl, task._impl, budget or 0, max_generations, target, max_seconds, threads,
                     callback, record_history)
    return RunResult(Best(r["best_x"], r["best_fitness"]), r["evaluations"], r["generations"],
                     r["evaluations_to_target"], r["non_finite"], r["stop_reason"], r["stop_message"],
                     r["seconds"], r["history"], r["json"])


def compare(task="sphere", *, task_settings: Optional[dict] = None, dimension: Optional[int] = None,
            optimizers=("cma-es",), optimizer_parameters: Optional[dict] = None, trials: int = 11, seed: int = 1,
            target: Optional[float] = None, budget: Optional[int] = None, max_generations: int = 0,
            max_seconds: float = 0.0, threads: int = 2, out=None,
            progress: Optional[Callable[[str], None]] = None) -> dict:
    """The comparison study of `compctl compare`: each optimiser on the same trial seeds (seed .. seed + trials
    - 1) and budget, summarised per optimiser. Returns compare.json's content as a dict ("runs", "summary",
    ...); with out="folder", writes compare.json, compare.csv, trials.csv and the figure there, as the program.

    task: a registered name ("rosenbrock", "fit:T4", "snake:left"; its settings as task_settings, dimension= as
    --dim) or a Task. optimizer_parameters: keyed by optimiser name, e.g. {"cma-es": {"popsize": 20}}.
    budget (evaluations), max_generations, max_seconds: per run; none given, the task's own budget. target:
    the success threshold (default the task's). C++ tasks run on `threads` threads with the GIL released, the
    same bits for any count; progress(text) gets the status lines. A bad argument raises ValueError naming it."""
    task_settings = dict(task_settings or {})
    if dimension is not None:
        task_settings["dimension"] = dimension
    if isinstance(optimizers, str):
        optimizers = optimizers.split(",")
    report = _compctl.compare(task if isinstance(task, str) else task._impl, _settings_text(task_settings),
                              list(optimizers), _settings_text(optimizer_parameters or {}), trials, seed, target,
                              budget or 0, max_generations, max_seconds, threads, "" if out is None else str(out),
                              progress)
    return json.loads(report)


class Controller:
    """A compositional controller (Makukhin's): one sub-controller per task, mixed by a gating table whose
    row k weighs sub-controllers 0..k.

    Controller.load("controller.json") reads what `compctl fit` and `compctl snake` write; Controller(tau)
    starts an empty one for learn(). In a control loop: reset(task), then step(x) once per time step.
    respond(task, inputs) computes a whole sequence at once (one row per time step), the same bits.
    """

    def __init__(self, tau: float = 4.0):
        self._impl = _compctl.Controller(tau)

    @classmethod
    def _wrap(cls, impl):
        controller = cls.__new__(cls)
        controller._impl = impl
        return controller

    @classmethod
    def load(cls, path) -> "Controller":
        return cls._wrap(_compctl.Controller.load(str(path)))

    @classmethod
    def from_json(cls, text: str) -> "Controller":
        return cls._wrap(_compctl.Controller.from_json(text))

    def save(self, path) -> None:
        self._impl.save(str(path))

    def to_json(self) -> str:
        return self._impl.to_json()

    tau = property(lambda self: self._impl.tau)
    task_count = property(lambda self: self._impl.task_count)
    task_names = property(lambda self: self._impl.task_names)
    input_size = property(lambda self: self._impl.input_size)
    output_size = property(lambda self: self._impl.output_size)
    gating_table = property(lambda self: self._impl.gating_table, doc="task_count x task_count weights")
    task = property(lambda self: self._impl.task, doc="the task step() runs")

    def reset(self, task: int = 0) -> None:
        """Start task `task` from the zero state."""
        self._impl.reset(task)

    def step(self, x=()) -> np.ndarray:
        """One time step of the current task: input x (input_size values) -> output_size values."""
        return self._impl.step(np.asarray(x, dtype=np.float64))

    def respond(self, task: int, inputs=None, *, steps: int = 1) -> np.ndarray:
        """Task's outputs (T x output_size) for inputs (T x input_size), from the zero state. For a
        controller without inputs (the snake's tables), steps gives T."""
        return self._impl.respond(task, None if inputs is None else np.atleast_2d(inputs), steps)

    def learn(self, inputs, targets, *, names=None, kind: str = "rnn", sub_controller: Optional[dict] = None,
              seed: int = 1, threads: int = 2, **learner) -> list:
        """Learns each (inputs[j], targets[j]) pair (T x input_size, T x output_size arrays) as a new task,
        one after another, with the incremental learner: task j trains a new sub-controller (kind and its
        settings, e.g. {"neurons": 7, "inputs": 1, "outputs": 1}) and gating row, earlier ones frozen. The
        loss is the sum of squared differences to the targets. learner: LearnerSettings fields (optimizer,
        optimizer_parameters, threshold, max_epochs, max_evaluations, init_lower, ...). Returns one dict
        per task (name, error, epochs, evaluations, reached_threshold, gating_weights, outputs, ...)."""
        inputs = [np.asarray(i, dtype=np.float64).reshape(len(i), -1) for i in inputs]
        targets = [np.asarray(t, dtype=np.float64).reshape(len(t), -1) for t in targets]
        names = names or [f"task{self.task_count + j}" for j in range(len(targets))]
        if sub_controller is None:
            sub_controller = {"neurons": 7, "inputs": inputs[0].shape[1], "outputs": targets[0].shape[1]}
        return _compctl.learn(self._impl, inputs, targets, list(names), kind, _settings_text(sub_controller),
                              _settings_text(learner), threads, seed)

    def __repr__(self):
        return f"compctl.Controller(tasks={self.task_names}, tau={self.tau})"
