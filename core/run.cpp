#include "run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "error.hpp"
#include "json.hpp"
#include "stop.hpp"

namespace compctl {
namespace {

double median_of(std::vector<double> values) {
  if (values.empty()) return kWorstFitness;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double m = values[mid];
  if (values.size() % 2 == 0)
    m = 0.5 * (m + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid)));
  return m;
}

}  // namespace

void Budget::validate() const {
  if (max_evaluations == 0 && max_generations == 0 && !target && max_seconds == 0.0)
    throw ConfigError("budget", "none", "set at least one of max_evaluations, max_generations, target, max_seconds");
  if (!(max_seconds >= 0.0)) throw ConfigError("budget.max_seconds", std::to_string(max_seconds), "must be >= 0");
  if (target && std::isnan(*target)) throw ConfigError("budget.target", "nan", "must be a number");
}

nlohmann::json Budget::to_json() const {
  return {{"max_evaluations", max_evaluations},
          {"max_generations", max_generations},
          {"target", target ? double_to_json(*target) : nlohmann::json()},
          {"max_seconds", max_seconds}};
}

nlohmann::json GenerationRecord::to_json(bool with_timings) const {
  nlohmann::json j = {{"generation", generation},
                      {"evaluations", evaluations},
                      {"best_fitness", double_to_json(best_fitness)},
                      {"generation_best", double_to_json(generation_best)},
                      {"generation_median", double_to_json(generation_median)},
                      {"non_finite", non_finite}};
  if (with_timings) j["seconds"] = seconds;
  return j;
}

GenerationRecord GenerationRecord::from_json(const nlohmann::json& j) {
  GenerationRecord r;
  r.generation = j.at("generation").get<std::uint64_t>();
  r.evaluations = j.at("evaluations").get<std::uint64_t>();
  r.best_fitness = double_from_json(j.at("best_fitness"), "best_fitness");
  r.generation_best = double_from_json(j.at("generation_best"), "generation_best");
  r.generation_median = double_from_json(j.at("generation_median"), "generation_median");
  r.non_finite = j.at("non_finite").get<std::uint64_t>();
  r.seconds = j.value("seconds", 0.0);
  return r;
}

nlohmann::json RunResult::to_json(bool with_timings) const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : history) rows.push_back(r.to_json(with_timings));
  nlohmann::json j = {
      {"best", {{"fitness", double_to_json(best.fitness)}, {"genotype", vector_to_json(best.x)}}},
      {"evaluations", evaluations},
      {"generations", generations},
      {"evaluations_to_target", evaluations_to_target ? nlohmann::json(*evaluations_to_target) : nlohmann::json()},
      {"non_finite", non_finite},
      {"stop_reason", stop_name(stop_reason)},
      {"stop_message", stop_message(stop_reason)},
      {"history", rows}};
  if (with_timings) j["seconds"] = seconds;
  return j;
}

RunResult RunResult::from_json(const nlohmann::json& j) {
  RunResult r;
  r.best = {vector_from_json(j.at("best").at("genotype"), "best.genotype"),
            double_from_json(j.at("best").at("fitness"), "best.fitness")};
  r.evaluations = j.at("evaluations").get<std::uint64_t>();
  r.generations = j.at("generations").get<std::uint64_t>();
  if (!j.at("evaluations_to_target").is_null())
    r.evaluations_to_target = j["evaluations_to_target"].get<std::uint64_t>();
  r.non_finite = j.at("non_finite").get<std::uint64_t>();
  r.stop_reason = stop_from_name(j.at("stop_reason").get<std::string>());
  r.seconds = j.value("seconds", 0.0);
  for (const auto& row : j.at("history")) r.history.push_back(GenerationRecord::from_json(row));
  return r;
}

RunResult run(Optimizer& optimizer, const Task& task, Evaluator& evaluator, const RunOptions& options) {
  const Budget& budget = options.budget;
  budget.validate();
  if (task.dimension() != optimizer.space().dimension())
    throw ConfigError("dimension", std::to_string(optimizer.space().dimension()),
                      "the optimiser's dimension differs from the task's (" + std::to_string(task.dimension()) + ")");

  RunResult result = options.resume.value_or(RunResult{});
  result.stop_reason = StopReason::none;
  const double earlier_seconds = result.seconds;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return earlier_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  auto reached = [&] { return budget.target && result.best.fitness <= *budget.target; };

  while (true) {
    if (reached())
      result.stop_reason = StopReason::target_reached;
    else if (optimizer.stop_reason() != StopReason::none)
      result.stop_reason = optimizer.stop_reason();
    else if (budget.max_evaluations && result.evaluations >= budget.max_evaluations)
      result.stop_reason = StopReason::max_evaluations;
    else if (budget.max_generations && result.generations >= budget.max_generations)
      result.stop_reason = StopReason::max_generations;
    else if (budget.max_seconds > 0.0 && elapsed() >= budget.max_seconds)
      result.stop_reason = StopReason::wall_time;
    if (result.stop_reason != StopReason::none) break;

    const Population candidates = optimizer.ask();
    // Generations are numbered from 1 in records; the evaluation context uses the 0-based count so the
    // first generation's noise streams are (seed, 0, i), the seed being the optimiser's.
    const std::vector<double> fitness = evaluator.evaluate(task, candidates, optimizer.seed(), result.generations);
    optimizer.tell(candidates, fitness);

    result.generations += 1;
    result.evaluations += candidates.size();
    result.non_finite = optimizer.non_finite_count();
    if (optimizer.best().fitness < result.best.fitness) result.best = optimizer.best();
    if (reached() && !result.evaluations_to_target) result.evaluations_to_target = result.evaluations;

    GenerationRecord record;
    record.generation = result.generations;
    record.evaluations = result.evaluations;
    record.best_fitness = result.best.fitness;
    std::vector<double> finite;
    for (double f : fitness)
      if (std::isfinite(f)) finite.push_back(f);
    record.generation_best = finite.empty() ? kWorstFitness : *std::min_element(finite.begin(), finite.end());
    record.generation_median = median_of(finite);
    record.non_finite = result.non_finite;
    record.seconds = elapsed();
    result.seconds = record.seconds;
    if (options.record_history) result.history.push_back(record);
    // Read once, so that the state callbacks and the throw agree on the generation the run stops after.
    const bool stopping = stop_requested();
    if (stopping) result.stop_reason = StopReason::interrupted;
    for (const auto& callback : options.state_callbacks) callback(result, optimizer);
    if (stopping) throw Interrupted("stopped on request after generation " + std::to_string(result.generations));

    bool go_on = true;
    for (const auto& callback : options.callbacks) go_on = callback(record, optimizer) && go_on;
    if (!go_on) {
      result.stop_reason = StopReason::callback;
      break;
    }
  }
  result.seconds = elapsed();
  return result;
}

}  // namespace compctl
