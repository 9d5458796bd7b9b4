#pragma once
/// compctl compare's checkpoints: the finished runs and the run under way, written as the study goes (the flags and
/// session: bench/checkpointing.hpp). Usage: docs/checkpoints.md.
#include <compctl/studies/compare.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "checkpointing.hpp"

namespace compctl::cli {

/// The checkpoint's state: the finished runs, in order ("done"), and the run under way ("current").
struct CompareCheckpoint {
  nlohmann::json done = nlohmann::json::array();
  nlohmann::json current;
  std::uint64_t resumed_generation = 0;
};

/// Reads a resumed checkpoint into spec.finished and state. Throws StateError when it does not fit plan.
void restore_compare(CheckpointSession& session, const ComparePlan& plan, CompareSpec& spec, CompareCheckpoint& state);

/// Checkpoint writes after the generations that are due (and at a stop request) and after every run; the resume of
/// the run under way. state.done also gathers the finished runs without a checkpoint (an interruption's partial.json).
void add_compare_checkpoint_callbacks(CheckpointSession& session, CompareCheckpoint& state,
                                      CompareCallbacks& callbacks);

}  // namespace compctl::cli
