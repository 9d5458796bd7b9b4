// compctl.compare: the comparison study (bench/studies/compare.hpp) from Python, run with the GIL released and
// its files written by the same library call as `compctl compare --out`.
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/studies/compare.hpp>
#include <compctl/studies/output.hpp>
#include <compctl/tasks/task_family.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "module.hpp"

namespace py = pybind11;

namespace compctl::python {
namespace {

/// The family of a registered name (as `compctl compare --task`), or of a Task object, the same for every seed.
std::shared_ptr<const TaskFamily> family_of(const py::object& task, const nlohmann::json& task_settings) {
  if (py::isinstance<py::str>(task)) return make_task_family(task.cast<std::string>(), task_settings);
  const auto& handle = task.cast<const TaskHandle&>();
  if (!task_settings.empty()) throw ConfigError("task_settings", task_settings.dump(), "only for a task given by name");
  return std::make_shared<PlainTaskFamily>(handle.task->clone());
}

/// compare.json's content as JSON text; with out, the files of `compctl compare --out` too.
std::string compare_study(const py::object& task, const std::string& task_settings,
                          const std::vector<std::string>& optimizers, const std::string& optimizer_parameters,
                          int trials, std::uint64_t seed, std::optional<double> target, std::uint64_t max_evaluations,
                          std::uint64_t max_generations, double max_seconds, int threads, const std::string& out,
                          const py::object& progress) {
  if (threads < 1) throw ConfigError("threads", std::to_string(threads), "must be >= 1");
  CompareSpec spec;
  spec.family = family_of(task, nlohmann::json::parse(task_settings));
  spec.optimizers = optimizers;
  spec.optimizer_parameters = nlohmann::json::parse(optimizer_parameters);
  spec.trials = trials;
  spec.first_seed = seed;
  spec.target = target;
  if (max_evaluations || max_generations || max_seconds != 0.0)  // as the program: limits only when given
    spec.limits = Budget{max_evaluations, max_generations, target, max_seconds};
  std::unique_ptr<Evaluator> evaluator = py::isinstance<TaskHandle>(task)
                                             ? make_task_evaluator(task.cast<const TaskHandle&>(), threads)
                                             : make_evaluator("openmp", threads);
  plan_compare(spec);  // bad input fails before the output folder is made
  if (!out.empty()) prepare_output_folder(out, "out");

  CompareCallbacks callbacks;
  if (!progress.is_none()) {
    callbacks.progress = callbacks.line = [&progress](const std::string& text) {
      py::gil_scoped_acquire gil;
      progress(text);
    };
  }
  if (!out.empty())
    callbacks.basis = [&out](std::uint64_t s, const nlohmann::json& basis) { write_compare_basis(out, s, basis); };
  CompareResult result;
  {
    py::gil_scoped_release released;
    result = compare(spec, *evaluator, callbacks);
    if (!out.empty()) write_compare_files(out, result);
  }
  nlohmann::json report = result.to_json();
  report["build"] = build_info();
  return report.dump();
}

}  // namespace

void bind_compare(py::module_& m) {
  m.def("compare", &compare_study, py::arg("task"), py::arg("task_settings"), py::arg("optimizers"),
        py::arg("optimizer_parameters"), py::arg("trials"), py::arg("seed"), py::arg("target"),
        py::arg("max_evaluations"), py::arg("max_generations"), py::arg("max_seconds"), py::arg("threads"),
        py::arg("out"), py::arg("progress"));
}

}  // namespace compctl::python
