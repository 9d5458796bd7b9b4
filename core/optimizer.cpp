#include "optimizer.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "error.hpp"
#include "json.hpp"

namespace compctl {

Optimizer::Optimizer(SearchSpace space, std::uint64_t seed) : space_(std::move(space)), seed_(seed), rng_(seed) {
  space_.validate();
}

Population Optimizer::ask() {
  if (stop_reason_ != StopReason::none)
    throw std::logic_error(name() + ": ask() after the optimiser stopped (" + std::string(stop_message(stop_reason_)) +
                           ")");
  return do_ask();
}

void Optimizer::tell(const Population& candidates, const std::vector<double>& fitness) {
  if (candidates.size() != fitness.size())
    throw std::invalid_argument(name() + ": tell() got " + std::to_string(candidates.size()) + " candidates and " +
                                std::to_string(fitness.size()) + " fitnesses");
  std::vector<double> sane(fitness);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (candidates[i].size() != space_.dimension())
      throw std::invalid_argument(name() + ": candidate " + std::to_string(i) + " has dimension " +
                                  std::to_string(candidates[i].size()) + ", expected " +
                                  std::to_string(space_.dimension()));
    if (!std::isfinite(sane[i])) {
      sane[i] = kWorstFitness;
      ++non_finite_;
    } else if (sane[i] < best_.fitness) {
      best_ = {candidates[i], sane[i]};
    }
  }
  evaluations_ += candidates.size();
  do_tell(candidates, sane);
}

Genotype Optimizer::sample_initial_region() {
  Genotype x(space_.dimension());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng_.uniform(space_.init_lower[i], space_.init_upper[i]);
  return x;
}

nlohmann::json Optimizer::save_state() const {
  return {{"optimizer", name()},
          {"dimension", space_.dimension()},
          {"seed", std::to_string(seed_)},
          {"rng", rng_.to_json()},
          {"best", {{"fitness", double_to_json(best_.fitness)}, {"x", vector_to_json(best_.x)}}},
          {"evaluations", evaluations_},
          {"non_finite", non_finite_},
          {"stop_reason", stop_name(stop_reason_)},
          {"state", do_save_state()}};
}

void Optimizer::load_state(const nlohmann::json& state) {
  try {
    const auto saved = state.at("optimizer").get<std::string>();
    if (saved != name()) throw StateError("the state is of optimiser '" + saved + "', not '" + name() + "'");
    const auto dim = state.at("dimension").get<Eigen::Index>();
    if (dim != space_.dimension())
      throw StateError("the state has dimension " + std::to_string(dim) + ", the problem " +
                       std::to_string(space_.dimension()));
    Rng rng = Rng::from_json(state.at("rng"));
    Best best = {vector_from_json(state.at("best").at("x"), "best.x"),
                 double_from_json(state.at("best").at("fitness"), "best.fitness")};
    const std::uint64_t evaluations = count_from_json(state.at("evaluations"), "evaluations");
    const std::uint64_t non_finite = count_from_json(state.at("non_finite"), "non_finite");
    // tell() keeps these: no best before a fitness (+inf, no x), then a finite one (kWorstFitness at most)
    // with its point; non-finite evaluations are among the evaluations.
    const bool no_best = best.x.size() == 0 && best.fitness == std::numeric_limits<double>::infinity();
    const bool a_best = best.x.size() == dim && best.fitness <= kWorstFitness && best.fitness >= -kWorstFitness;
    if (!no_best && !a_best)
      throw StateError(name() + ": saved 'best' (fitness " + value_text(best.fitness) + ", x of size " +
                       std::to_string(best.x.size()) + ") is neither empty (+inf, no x) nor a finite fitness with " +
                       std::to_string(dim) + " coordinates");
    if (non_finite > evaluations)
      throw StateError(name() + ": saved 'non_finite' = " + std::to_string(non_finite) +
                       " exceeds 'evaluations' = " + std::to_string(evaluations));
    if (no_best != (evaluations == non_finite))
      throw StateError(name() + ": saved 'best' is " + (no_best ? "empty" : "set") + " after " +
                       std::to_string(evaluations - non_finite) + " finite evaluations");
    const StopReason stop_reason = stop_from_name(state.at("stop_reason").get<std::string>());
    rng_ = rng;
    best_ = std::move(best);
    evaluations_ = evaluations;
    non_finite_ = non_finite;
    stop_reason_ = stop_reason;
    do_load_state(state.at("state"));
  } catch (const StateError&) {
    throw;
  } catch (const std::exception& e) {
    throw StateError(name() + ": the saved state is malformed: " + e.what());
  }
}

}  // namespace compctl
