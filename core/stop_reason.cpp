#include "stop_reason.hpp"

#include <array>
#include <string>
#include <utility>

#include "error.hpp"

namespace compctl {
namespace {

struct Entry {
  StopReason reason;
  std::string_view name;
  std::string_view message;
};

constexpr std::array<Entry, 14> kEntries{{
    {StopReason::none, "none", "not stopped"},
    {StopReason::max_evaluations, "max_evaluations", "the evaluation budget is used up"},
    {StopReason::max_generations, "max_generations", "the generation budget is used up"},
    {StopReason::target_reached, "target_reached", "the target fitness was reached"},
    {StopReason::wall_time, "wall_time", "the wall-time budget is used up"},
    {StopReason::callback, "callback", "a generation callback asked to stop"},
    {StopReason::tolfun, "tolfun", "the range of recent fitness values fell below tolfun"},
    {StopReason::tolx, "tolx", "the search distribution became narrower than tolx"},
    {StopReason::condition, "condition", "the condition number of the covariance exceeded its limit"},
    {StopReason::stagnation, "stagnation", "the median fitness stopped improving"},
    {StopReason::no_effect, "no_effect", "steps no longer changed the search distribution"},
    {StopReason::converged, "converged", "the optimiser converged by its own criterion"},
    {StopReason::optimizer_failed, "optimizer_failed", "the optimiser reported a failure"},
    {StopReason::interrupted, "interrupted", "a stop was requested (a signal) at this generation boundary"},
}};

const Entry& entry(StopReason reason) {
  for (const auto& e : kEntries)
    if (e.reason == reason) return e;
  return kEntries[0];
}

}  // namespace

std::string_view stop_message(StopReason reason) { return entry(reason).message; }
std::string_view stop_name(StopReason reason) { return entry(reason).name; }

StopReason stop_from_name(std::string_view name) {
  for (const auto& e : kEntries)
    if (e.name == name) return e.reason;
  throw StateError("unknown stop reason '" + std::string(name) + "'");
}

}  // namespace compctl
