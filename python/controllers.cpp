// Compositional controllers from Python: load a controller.json, step a task in a loop, respond to whole
// input sequences, and learn new tasks from Python targets with the incremental learner.
// Sequences cross as numpy arrays with one row per time step (T x signals): the transpose of the C++ side's
// signals x T matrices.

#include <compctl/core/error.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/sub_controller_registry.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>
#include <string>
#include <vector>

#include "module.hpp"

namespace py = pybind11;

namespace compctl::python {
namespace {

Eigen::MatrixXd rows_to_signals(const Matrix& sequence, Eigen::Index signals, const char* what) {
  if (sequence.ndim() != 2 || sequence.shape(1) != signals)
    throw py::value_error(std::string(what) + " must be a 2-D array with one row per time step and " +
                          std::to_string(signals) + " columns");
  Eigen::MatrixXd m(signals, sequence.shape(0));
  auto in = sequence.unchecked<2>();
  for (py::ssize_t t = 0; t < sequence.shape(0); ++t)
    for (Eigen::Index s = 0; s < signals; ++s) m(s, t) = in(t, s);
  return m;
}

Matrix signals_to_rows(const Eigen::MatrixXd& m) {
  Matrix rows({m.cols(), m.rows()});
  auto out = rows.mutable_unchecked<2>();
  for (Eigen::Index t = 0; t < m.cols(); ++t)
    for (Eigen::Index s = 0; s < m.rows(); ++s) out(t, s) = m(s, t);
  return rows;
}

/// A controller and the closed-loop state of the task being stepped.
struct PyController {
  CompositionalController controller;
  CompositionalController::StepState state;

  void reset(std::size_t task) { state = controller.start(task); }

  Vector step(const Vector& input) {
    if (state.weights.size() == 0) reset(0);
    Eigen::VectorXd output(controller.output_size());
    controller.step(state, to_vector(input), output);
    return to_array(output);
  }

  /// inputs: T x input_size (for a controller without inputs, steps gives T).
  Matrix respond(std::size_t task, const py::object& inputs, std::size_t steps) const {
    if (inputs.is_none() && controller.input_size() != 0)
      throw py::value_error("this controller has " + std::to_string(controller.input_size()) + " inputs: give inputs");
    const Eigen::MatrixXd signals = inputs.is_none()
                                        ? Eigen::MatrixXd(0, static_cast<Eigen::Index>(steps))
                                        : rows_to_signals(inputs.cast<Matrix>(), controller.input_size(), "inputs");
    return signals_to_rows(controller.response(task, signals));
  }
};

/// The user's targets: task j feeds inputs[j] and scores the sum of squared differences to targets[j].
class TargetObjective final : public OpenLoopObjective {
 public:
  TargetObjective(std::vector<Eigen::MatrixXd> inputs, std::vector<Eigen::MatrixXd> targets,
                  std::vector<std::string> names)
      : inputs_(std::move(inputs)), targets_(std::move(targets)), names_(std::move(names)) {}

  std::size_t task_count() const override { return targets_.size(); }
  std::string task_name(std::size_t task) const override { return names_[task]; }
  const Eigen::MatrixXd& inputs(std::size_t task) const override { return inputs_[task]; }
  double output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const override {
    return (outputs - targets_[task]).squaredNorm();
  }
  std::unique_ptr<ControllerObjective> clone() const override { return std::make_unique<TargetObjective>(*this); }
  nlohmann::json describe() const override { return {{"name", "python-targets"}, {"tasks", names_}}; }

 private:
  std::vector<Eigen::MatrixXd> inputs_;
  std::vector<Eigen::MatrixXd> targets_;
  std::vector<std::string> names_;
};

py::dict task_result_to_dict(const TaskResult& r) {
  py::dict d;
  d["name"] = r.name;
  d["row"] = r.row;
  d["seed"] = r.seed;
  d["epochs"] = r.epochs;
  d["evaluations"] = r.evaluations;
  d["error"] = r.error;
  d["reached_threshold"] = r.reached_threshold;
  d["stop_reason"] = std::string(stop_name(r.stop_reason));
  d["gating_weights"] = to_array(r.gating_weights);
  d["outputs"] = signals_to_rows(r.outputs);
  d["seconds"] = r.seconds;
  return d;
}

/// Learns each (inputs, targets) pair as a new task of controller, with a new sub-controller of the given
/// kind and settings. The C++ objective runs with the GIL released, in parallel on `threads` threads.
std::vector<py::dict> learn(PyController& c, const std::vector<Matrix>& inputs, const std::vector<Matrix>& targets,
                            const std::vector<std::string>& names, const std::string& kind,
                            const std::string& sub_settings, const std::string& learner_settings, int threads,
                            std::uint64_t trial_seed) {
  if (inputs.size() != targets.size() || names.size() != targets.size())
    throw py::value_error("inputs, targets and names must have one entry per task");
  const auto prototype = make_sub_controller(kind, nlohmann::json::parse(sub_settings));
  std::vector<Eigen::MatrixXd> in, out;
  for (std::size_t j = 0; j < targets.size(); ++j) {
    in.push_back(rows_to_signals(inputs[j], prototype->input_size(), "inputs"));
    out.push_back(rows_to_signals(targets[j], prototype->output_size(), "targets"));
    if (in.back().cols() != out.back().cols())
      throw py::value_error("task " + names[j] + ": inputs and targets must have the same number of rows");
  }
  const TargetObjective objective(std::move(in), std::move(out), names);
  OpenMpEvaluator evaluator(threads);
  IncrementalLearner learner(LearnerSettings::from_json(nlohmann::json::parse(learner_settings)), evaluator);
  std::vector<TaskResult> results;
  {
    py::gil_scoped_release released;
    results = learner.learn_tasks(c.controller, objective, *prototype, trial_seed);
  }
  c.state = {};
  std::vector<py::dict> dicts;
  for (const auto& r : results) dicts.push_back(task_result_to_dict(r));
  return dicts;
}

}  // namespace

void bind_controllers(py::module_& m) {
  py::class_<PyController>(m, "Controller")
      .def(py::init([](double tau) {
             return PyController{CompositionalController(tau), {}};
           }),
           py::arg("tau"))
      .def_static("load",
                  [](const std::string& path) {
                    return PyController{CompositionalController::load(path), {}};
                  })
      .def_static("from_json",
                  [](const std::string& text) {
                    return PyController{CompositionalController::from_json(nlohmann::json::parse(text)), {}};
                  })
      .def("save", [](const PyController& c, const std::string& path) { c.controller.save(path); })
      .def("to_json", [](const PyController& c) { return c.controller.to_json().dump(); })
      .def_property_readonly("tau", [](const PyController& c) { return c.controller.tau(); })
      .def_property_readonly("task_count", [](const PyController& c) { return c.controller.task_count(); })
      .def_property_readonly("input_size", [](const PyController& c) { return c.controller.input_size(); })
      .def_property_readonly("output_size", [](const PyController& c) { return c.controller.output_size(); })
      .def_property_readonly("task_names",
                             [](const PyController& c) {
                               std::vector<std::string> names;
                               for (std::size_t k = 0; k < c.controller.task_count(); ++k)
                                 names.push_back(c.controller.task_name(k));
                               return names;
                             })
      .def_property_readonly("gating_table",
                             [](const PyController& c) {
                               const Eigen::MatrixXd t = c.controller.gating_table();
                               return signals_to_rows(t.transpose());
                             })
      .def_property_readonly("task", [](const PyController& c) { return c.state.task; })
      .def("reset", &PyController::reset, py::arg("task"))
      .def("step", &PyController::step, py::arg("x"))
      .def("respond", &PyController::respond, py::arg("task"), py::arg("inputs"), py::arg("steps"));
  m.def("learn", &learn, py::arg("controller"), py::arg("inputs"), py::arg("targets"), py::arg("names"),
        py::arg("kind"), py::arg("sub_settings"), py::arg("learner_settings"), py::arg("threads"),
        py::arg("trial_seed"));
}

}  // namespace compctl::python
