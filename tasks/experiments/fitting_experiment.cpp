#include "fitting_experiment.hpp"

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <compctl/tasks/fitting_reading.hpp>

namespace compctl {
namespace {

std::vector<std::string> read_names(const nlohmann::json& j, const char* field) {
  const std::string where = std::string("fitting.") + field;
  if (!j.is_array()) throw ConfigError(where, j.dump(), "must be an array of target names");
  std::vector<std::string> names;
  for (const auto& e : j) {
    if (!e.is_string()) throw ConfigError(where, e.dump(), "must be a target name");
    names.push_back(e.get<std::string>());
  }
  return names;
}

// "reading": a named reading's samples, or "custom" beside samples of no reading; beside "samples", it must
// name them (to_json() writes both).
void read_reading(const nlohmann::json& j, bool samples_given, FittingSamples& samples) {
  if (!j.is_string()) throw ConfigError("fitting.reading", j.dump(), "must be a reading's name");
  const std::string name = j.get<std::string>();
  if (!samples_given) {
    if (name == "custom") throw ConfigError("fitting.reading", "'custom'", "needs fitting.samples");
    samples = fitting_reading(name, "fitting.reading");
    return;
  }
  const std::string named = reading_name(samples).value_or("custom");
  if (name != named)
    throw ConfigError("fitting.reading", "'" + name + "'",
                      "fitting.samples are those of reading '" + named + "': give one of the two");
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// FittingExperiment

// The experiment's own scalar fields; the nested objects and name lists are read by their own readers.
template <typename V>
void visit(FittingExperiment& e, V&& v) {
  v("tau", e.tau, non_negative());
  v("scratch_basis", e.scratch_basis);
}

void FittingExperiment::validate() const {
  learner.validate("fitting.learner");
  network.validate("fitting.network");
  if (network.inputs != 1)
    throw ConfigError("fitting.network.inputs", std::to_string(network.inputs),
                      "the cosine is the one input: must be 1");
  samples.validate();
  check_fields(*this, "fitting");
  if (basis.empty() && targets.empty()) throw ConfigError("fitting.targets", "[]", "no function to learn");
  for (const auto& name : basis) fitting_target(name);
  for (const auto& name : targets) fitting_target(name);
}

nlohmann::json FittingExperiment::to_json() const {
  return {{"learner", learner.to_json()},
          {"network", network.to_json()},
          {"network_parameters", network.parameter_count()},
          {"reading", reading_name(samples).value_or("custom")},
          {"samples", samples.to_json()},
          {"tau", double_to_json(tau)},
          {"basis", basis},
          {"targets", targets},
          {"scratch_basis", scratch_basis},
          {"epoch", "one generation of the optimiser"},
          {"task_seed", "IncrementalLearner::task_seed(trial seed, index in basis + targets)"}};
}

FittingExperiment FittingExperiment::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("fitting", j.dump(), "must be a JSON object");
  FittingExperiment e;
  // network_parameters, epoch and task_seed are what to_json() adds for a reader: accepted back, not read.
  read_fields(
      j, "fitting", e,
      {"learner", "network", "network_parameters", "reading", "samples", "basis", "targets", "epoch", "task_seed"});
  if (j.contains("learner")) e.learner = LearnerSettings::from_json(j["learner"], "fitting.learner");
  if (j.contains("network")) e.network = RecurrentNetworkSettings::from_json(j["network"], "fitting.network");
  if (j.contains("samples")) e.samples = FittingSamples::from_json(j["samples"]);
  if (j.contains("reading")) read_reading(j["reading"], j.contains("samples"), e.samples);
  if (j.contains("basis")) e.basis = read_names(j["basis"], "basis");
  if (j.contains("targets")) e.targets = read_names(j["targets"], "targets");
  e.validate();
  return e;
}

FunctionFitting FittingExperiment::objective() const {
  std::vector<std::string> all = basis;
  all.insert(all.end(), targets.begin(), targets.end());
  return FunctionFitting(all, samples);
}

}  // namespace compctl
