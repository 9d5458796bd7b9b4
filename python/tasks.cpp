// Tasks from Python: every registered C++ task by name, and Python callables as tasks. C++ tasks evaluate
// batches with the GIL released (in parallel with threads > 1); Python callables hold the GIL while they run.
#include <compctl/core/error.hpp>
#include <compctl/tasks/registry.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "module.hpp"

namespace py = pybind11;

namespace compctl::python {
namespace {

/// A Python callable f(x) -> float (or, vectorised, f(X) -> array of fitnesses) as a compctl Task.
class PythonTask final : public Task {
 public:
  PythonTask(py::object function, bool vectorised, SearchSpace space, std::string name)
      : function_(std::move(function)), vectorised_(vectorised), space_(std::move(space)), name_(std::move(name)) {
    space_.validate();
  }
  ~PythonTask() override {
    py::gil_scoped_acquire gil;
    function_ = py::object();
  }

  std::string name() const override { return name_; }
  SearchSpace search_space() const override { return space_; }
  /// Python runs one candidate at a time, whatever the evaluator's thread count.
  ThreadSafety thread_safety() const override { return ThreadSafety::none; }

  double evaluate(const Genotype& x, const EvalContext&) const override {
    py::gil_scoped_acquire gil;
    try {
      if (vectorised_) return fitness_of_batch(population_to_array({x}, x.size()), 1)[0];
      return function_(to_array(x)).cast<double>();
    } catch (py::error_already_set& e) {
      // Turned into a C++ exception here, while the GIL is held; the evaluator adds the candidate's index.
      // "KeyError: 'x'" without the traceback pybind11 appends to what().
      throw std::runtime_error(py::str(e.type().attr("__name__")).cast<std::string>() + ": " +
                               py::str(e.value()).cast<std::string>());
    } catch (const py::cast_error&) {
      throw std::runtime_error(name_ + " returned something that is not a number");
    }
  }

  /// f(X) as a vector of n fitnesses. The GIL must be held.
  std::vector<double> fitness_of_batch(const Matrix& X, std::size_t n) const {
    const Vector f = function_(X);
    if (f.ndim() != 1 || static_cast<std::size_t>(f.shape(0)) != n)
      throw py::value_error(name_ + " (vectorised) must return one fitness per row: " + std::to_string(n) +
                            " expected");
    return std::vector<double>(f.data(), f.data() + n);
  }

  std::unique_ptr<Task> clone() const override {
    py::gil_scoped_acquire gil;
    return std::make_unique<PythonTask>(function_, vectorised_, space_, name_);
  }
  nlohmann::json describe() const override { return {{"name", name_}, {"vectorised", vectorised_}}; }

 private:
  py::object function_;
  bool vectorised_;
  SearchSpace space_;
  std::string name_;
};

/// Evaluates a vectorised Python task with one call per generation. A Python exception propagates as it is.
class PythonBatchEvaluator final : public Evaluator {
 public:
  std::string name() const override { return "python-vectorised"; }
  std::vector<double> evaluate(const Task& task, const Population& candidates, std::uint64_t, std::uint64_t) override {
    const auto& python_task = dynamic_cast<const PythonTask&>(task);
    py::gil_scoped_acquire gil;
    return python_task.fitness_of_batch(population_to_array(candidates, task.dimension()), candidates.size());
  }
};

TaskHandle make_registered(const std::string& name, const std::string& settings) {
  return {std::shared_ptr<const Task>(make_task(name, nlohmann::json::parse(settings))), py::none()};
}

TaskHandle make_python(py::object function, bool vectorised, const Vector& lower, const Vector& upper,
                       const Vector& init_lower, const Vector& init_upper, const std::string& name) {
  SearchSpace space{to_vector(lower), to_vector(upper), to_vector(init_lower), to_vector(init_upper)};
  auto task = std::make_shared<const PythonTask>(function, vectorised, std::move(space), name);
  return {task, vectorised ? function : py::none()};
}

Vector evaluate_batch(const TaskHandle& handle, const Matrix& X, int threads, std::uint64_t seed,
                      std::uint64_t generation) {
  const Population candidates = array_to_population(X, handle.task->dimension(), "X");
  const std::unique_ptr<Evaluator> evaluator = make_task_evaluator(handle, threads);
  std::vector<double> f;
  if (handle.batch_function.is_none()) {
    py::gil_scoped_release released;
    f = evaluator->evaluate(*handle.task, candidates, seed, generation);
  } else {
    f = evaluator->evaluate(*handle.task, candidates, seed, generation);
  }
  return Vector(static_cast<py::ssize_t>(f.size()), f.data());
}

}  // namespace

std::unique_ptr<Evaluator> make_task_evaluator(const TaskHandle& task, int threads) {
  if (!task.batch_function.is_none()) return std::make_unique<PythonBatchEvaluator>();
  if (threads == 1) return std::make_unique<SerialEvaluator>();
  return std::make_unique<OpenMpEvaluator>(threads);
}

void bind_tasks(py::module_& m) {
  m.def("task_infos", [] {
    std::vector<std::pair<std::string, std::string>> all;
    for (const auto& info : registered_tasks()) all.emplace_back(info.name, info.summary);
    return all;
  });
  py::class_<TaskHandle>(m, "Task")
      .def_static("registered", &make_registered, py::arg("name"), py::arg("settings"))
      .def_static("python", &make_python, py::arg("function"), py::arg("vectorised"), py::arg("lower"),
                  py::arg("upper"), py::arg("init_lower"), py::arg("init_upper"), py::arg("name"))
      .def_property_readonly("name", [](const TaskHandle& t) { return t.task->name(); })
      .def_property_readonly("dimension", [](const TaskHandle& t) { return t.task->dimension(); })
      .def_property_readonly("lower", [](const TaskHandle& t) { return to_array(t.task->search_space().lower); })
      .def_property_readonly("upper", [](const TaskHandle& t) { return to_array(t.task->search_space().upper); })
      .def_property_readonly("init_lower",
                             [](const TaskHandle& t) { return to_array(t.task->search_space().init_lower); })
      .def_property_readonly("init_upper",
                             [](const TaskHandle& t) { return to_array(t.task->search_space().init_upper); })
      .def_property_readonly("known_optimum", [](const TaskHandle& t) { return t.task->known_optimum(); })
      .def("describe", [](const TaskHandle& t) { return t.task->describe().dump(); })
      .def(
          "evaluate",
          [](const TaskHandle& t, const Vector& x, std::uint64_t seed, std::uint64_t generation, std::uint64_t index) {
            const Eigen::VectorXd genotype = to_vector(x);
            if (genotype.size() != t.task->dimension())
              throw py::value_error("x has " + std::to_string(genotype.size()) + " entries, the task's dimension is " +
                                    std::to_string(t.task->dimension()));
            return t.task->evaluate(genotype, {seed, generation, index});
          },
          py::arg("x"), py::arg("seed"), py::arg("generation"), py::arg("index"))
      .def("evaluate_batch", &evaluate_batch, py::arg("X"), py::arg("threads"), py::arg("seed"), py::arg("generation"));
}

}  // namespace compctl::python
