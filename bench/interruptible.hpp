#pragma once
/// A command's work under a stop request (SIGINT, SIGTERM: core/stop.hpp): what is on disk afterwards, and how to
/// go on, said once for every command.
#include <functional>
#include <string>

#include "checkpointing.hpp"

namespace compctl::cli {

/// Runs work(): a command's evaluations and result files, after begin_results(out). On Interrupted (a stop
/// request, core/stop.hpp) calls write_partial (when given and out is not "": the results so far, in
/// OUT/partial.json), marks out "interrupted" and throws Interrupted saying what is on disk and how to go on.
void run_interruptible(const std::string& command, const std::string& out, const CheckpointSession& session,
                       const std::function<void()>& write_partial, const std::function<void()>& work);
/// run_interruptible() of a command without partial results.
void run_interruptible(const std::string& command, const std::string& out, const CheckpointSession& session,
                       const std::function<void()>& work);

}  // namespace compctl::cli
