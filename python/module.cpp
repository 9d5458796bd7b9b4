// _compctl: the C++ half of the Python module compctl (pybind11). A thin layer over the library: settings
// cross as JSON text (the Python half dumps and loads it), candidates as 2-D float64 arrays (one row each).
// The Python half (compctl/__init__.py) gives it keyword arguments, result objects and docstrings.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/registry.hpp>
#include <memory>
#include <string>
#include <vector>

#include "module.hpp"

namespace py = pybind11;

namespace compctl::python {

Matrix population_to_array(const Population& population, Eigen::Index dimension) {
  Matrix X({static_cast<py::ssize_t>(population.size()), static_cast<py::ssize_t>(dimension)});
  auto out = X.mutable_unchecked<2>();
  for (std::size_t i = 0; i < population.size(); ++i)
    for (Eigen::Index j = 0; j < dimension; ++j) out(static_cast<py::ssize_t>(i), j) = population[i][j];
  return X;
}

Population array_to_population(const Matrix& X, Eigen::Index dimension, const char* what) {
  if (X.ndim() != 2 || X.shape(1) != dimension)
    throw py::value_error(std::string(what) + " must be a 2-D array with " + std::to_string(dimension) +
                          " columns (one row per candidate)");
  auto in = X.unchecked<2>();
  Population population(static_cast<std::size_t>(X.shape(0)), Genotype(dimension));
  for (py::ssize_t i = 0; i < X.shape(0); ++i)
    for (Eigen::Index j = 0; j < dimension; ++j) population[static_cast<std::size_t>(i)][j] = in(i, j);
  return population;
}

Vector to_array(const Eigen::VectorXd& v) { return Vector(v.size(), v.data()); }

Eigen::VectorXd to_vector(const Vector& v) {
  if (v.ndim() != 1) throw py::value_error("expected a 1-D array");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), v.shape(0));
}

namespace {

nlohmann::json parse(const std::string& text) { return nlohmann::json::parse(text); }

/// An optimiser and what it was built from, so that save_state() can be loaded without the caller's help.
struct PyOptimizer {
  std::unique_ptr<Optimizer> optimizer;

  static PyOptimizer make(const std::string& name, const Vector& lower, const Vector& upper, const Vector& init_lower,
                          const Vector& init_upper, const std::string& parameters, std::uint64_t seed) {
    const SearchSpace space{to_vector(lower), to_vector(upper), to_vector(init_lower), to_vector(init_upper)};
    return {make_optimizer(name, space, parse(parameters), seed)};
  }

  Matrix ask() { return population_to_array(optimizer->ask(), optimizer->space().dimension()); }

  void tell(const Matrix& X, const Vector& fitness) {
    if (fitness.ndim() != 1) throw py::value_error("f must be a 1-D array (one fitness per row of X)");
    const Population candidates = array_to_population(X, optimizer->space().dimension(), "X");
    optimizer->tell(candidates, std::vector<double>(fitness.data(), fitness.data() + fitness.shape(0)));
  }

  /// {"format", "optimizer", "parameters", "space", "seed", "state"}: everything load() needs.
  std::string save() const {
    return nlohmann::json{{"format", "compctl.python.optimizer"},      {"optimizer", optimizer->name()},
                          {"parameters", optimizer->parameters()},     {"space", optimizer->space().to_json()},
                          {"seed", std::to_string(optimizer->seed())}, {"state", optimizer->save_state()}}
        .dump();
  }

  static PyOptimizer load(const std::string& text) {
    const auto j = parse(text);
    if (!j.is_object() || j.value("format", "") != "compctl.python.optimizer")
      throw StateError("not a state written by compctl.Optimizer.save_state()");
    try {
      PyOptimizer loaded{make_optimizer(j.at("optimizer").get<std::string>(), SearchSpace::from_json(j.at("space")),
                                        j.at("parameters"), std::stoull(j.at("seed").get<std::string>()))};
      loaded.optimizer->load_state(j.at("state"));
      return loaded;
    } catch (const nlohmann::json::exception& e) {
      throw StateError(std::string("the saved optimiser is malformed: ") + e.what());
    }
  }
};

/// The run loop's budget and options from Python's keyword arguments (zero: no limit).
RunOptions run_options(std::uint64_t max_evaluations, std::uint64_t max_generations, std::optional<double> target,
                       double max_seconds, bool record_history) {
  RunOptions options;
  options.budget = {max_evaluations, max_generations, target, max_seconds};
  options.record_history = record_history;
  return options;
}

py::dict result_to_dict(const RunResult& r) {
  const auto n = static_cast<py::ssize_t>(r.history.size());
  py::array_t<std::uint64_t> generation(n), evaluations(n), non_finite(n);
  Vector best(n), generation_best(n), generation_median(n), seconds(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& h = r.history[static_cast<std::size_t>(i)];
    generation.mutable_at(i) = h.generation;
    evaluations.mutable_at(i) = h.evaluations;
    non_finite.mutable_at(i) = h.non_finite;
    best.mutable_at(i) = h.best_fitness;
    generation_best.mutable_at(i) = h.generation_best;
    generation_median.mutable_at(i) = h.generation_median;
    seconds.mutable_at(i) = h.seconds;
  }
  py::dict history;
  history["generation"] = generation;
  history["evaluations"] = evaluations;
  history["best_fitness"] = best;
  history["generation_best"] = generation_best;
  history["generation_median"] = generation_median;
  history["non_finite"] = non_finite;
  history["seconds"] = seconds;
  py::dict d;
  d["best_x"] = r.best.x.size() ? py::object(to_array(r.best.x)) : py::object(py::none());
  d["best_fitness"] = r.best.fitness;
  d["evaluations"] = r.evaluations;
  d["generations"] = r.generations;
  d["evaluations_to_target"] = r.evaluations_to_target;
  d["non_finite"] = r.non_finite;
  d["stop_reason"] = std::string(stop_name(r.stop_reason));
  d["stop_message"] = std::string(stop_message(r.stop_reason));
  d["seconds"] = r.seconds;
  d["history"] = history;
  d["json"] = r.to_json(false).dump();
  return d;
}

/// Runs the C++ run loop with the GIL released; Python tasks and the callback take it back while they run.
py::dict run_loop(PyOptimizer& optimizer, const TaskHandle& task, std::uint64_t max_evaluations,
                  std::uint64_t max_generations, std::optional<double> target, double max_seconds, int threads,
                  const py::object& callback, bool record_history) {
  RunOptions options = run_options(max_evaluations, max_generations, target, max_seconds, record_history);
  if (!callback.is_none()) {
    options.callbacks.push_back([&callback](const GenerationRecord& g, const Optimizer&) {
      py::gil_scoped_acquire gil;
      const py::object answer =
          callback(py::dict(py::arg("generation") = g.generation, py::arg("evaluations") = g.evaluations,
                            py::arg("best_fitness") = g.best_fitness, py::arg("generation_best") = g.generation_best,
                            py::arg("generation_median") = g.generation_median, py::arg("non_finite") = g.non_finite,
                            py::arg("seconds") = g.seconds));
      return answer.is_none() || answer.cast<bool>();  // None (no return statement) means go on
    });
  }
  const std::unique_ptr<Evaluator> evaluator = make_task_evaluator(task, threads);
  RunResult result;
  {
    py::gil_scoped_release released;
    result = compctl::run(*optimizer.optimizer, *task.task, *evaluator, options);
  }
  return result_to_dict(result);
}

/// Seconds per generation of ask + tell with the sphere computed in C++: the baseline of the Python overhead.
double time_ask_tell(const std::string& name, Eigen::Index n, std::uint64_t generations, const std::string& parameters,
                     std::uint64_t seed) {
  py::gil_scoped_release released;
  auto optimizer = make_optimizer(name, SearchSpace::unbounded(n, -4.0, 4.0), parse(parameters), seed);
  std::vector<double> f;
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t g = 0; g < generations && optimizer->stop_reason() == StopReason::none; ++g) {
    const Population population = optimizer->ask();
    f.resize(population.size());
    for (std::size_t k = 0; k < population.size(); ++k) f[k] = population[k].squaredNorm();
    optimizer->tell(population, f);
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  return elapsed.count() / static_cast<double>(generations);
}

}  // namespace
}  // namespace compctl::python

PYBIND11_MODULE(_compctl, m) {
  using namespace compctl;
  using namespace compctl::python;
  m.doc() = "compctl's C++ core; use the package compctl, which wraps it.";
  register_builtin_optimizers();

  // ConfigError and std::invalid_argument already become ValueError (pybind11's default); so do bad states.
  static const py::handle evaluation_error =
      py::exception<EvaluationError>(m, "EvaluationError", PyExc_RuntimeError).release();
  py::register_exception_translator([](std::exception_ptr error) {
    try {
      if (error) std::rethrow_exception(error);
    } catch (const EvaluationError& e) {
      py::object instance = py::reinterpret_borrow<py::object>(evaluation_error)(e.what());
      instance.attr("index") = e.index();
      instance.attr("original_message") = e.original_message();
      PyErr_SetObject(evaluation_error.ptr(), instance.ptr());
    } catch (const StateError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const nlohmann::json::exception& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  m.def("optimizer_infos", [] {
    std::vector<std::pair<std::string, std::string>> all;
    for (const auto& info : registered_optimizers()) all.emplace_back(info.name, info.summary);
    return all;
  });
  m.def("default_parameters", [](const std::string& name) {
    return make_optimizer(name, SearchSpace::box(2, -1.0, 1.0), nlohmann::json::object(), 1)->parameters().dump();
  });

  py::class_<PyOptimizer>(m, "Optimizer")
      .def(py::init(&PyOptimizer::make), py::arg("name"), py::arg("lower"), py::arg("upper"), py::arg("init_lower"),
           py::arg("init_upper"), py::arg("parameters"), py::arg("seed"))
      .def("ask", &PyOptimizer::ask)
      .def("tell", &PyOptimizer::tell, py::arg("X"), py::arg("f"))
      .def("save_state", &PyOptimizer::save)
      .def_static("load_state", &PyOptimizer::load, py::arg("state"))
      .def_property_readonly("name", [](const PyOptimizer& o) { return o.optimizer->name(); })
      .def_property_readonly("parameters", [](const PyOptimizer& o) { return o.optimizer->parameters().dump(); })
      .def_property_readonly("dimension", [](const PyOptimizer& o) { return o.optimizer->space().dimension(); })
      .def_property_readonly("seed", [](const PyOptimizer& o) { return o.optimizer->seed(); })
      .def_property_readonly("best_x",
                             [](const PyOptimizer& o) -> py::object {
                               if (o.optimizer->best().x.size() == 0) return py::none();
                               return to_array(o.optimizer->best().x);
                             })
      .def_property_readonly("best_fitness", [](const PyOptimizer& o) { return o.optimizer->best().fitness; })
      .def_property_readonly("evaluations", [](const PyOptimizer& o) { return o.optimizer->evaluations(); })
      .def_property_readonly("non_finite", [](const PyOptimizer& o) { return o.optimizer->non_finite_count(); })
      .def_property_readonly("stop_reason",
                             [](const PyOptimizer& o) { return std::string(stop_name(o.optimizer->stop_reason())); })
      .def_property_readonly(
          "stop_message", [](const PyOptimizer& o) { return std::string(stop_message(o.optimizer->stop_reason())); });

  bind_tasks(m);
  bind_controllers(m);
  bind_compare(m);

  m.def("run", &run_loop, py::arg("optimizer"), py::arg("task"), py::arg("max_evaluations"), py::arg("max_generations"),
        py::arg("target"), py::arg("max_seconds"), py::arg("threads"), py::arg("callback"), py::arg("record_history"));
  m.def("time_ask_tell", &time_ask_tell, py::arg("name"), py::arg("n"), py::arg("generations"), py::arg("parameters"),
        py::arg("seed"));
}
