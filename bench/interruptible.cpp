#include "interruptible.hpp"

#include <compctl/core/stop.hpp>
#include <compctl/studies/output.hpp>

namespace compctl::cli {

void run_interruptible(const std::string& command, const std::string& out, const CheckpointSession& session,
                       const std::function<void()>& work) {
  run_interruptible(command, out, session, {}, work);
}

void run_interruptible(const std::string& command, const std::string& out, const CheckpointSession& session,
                       const std::function<void()>& write_partial, const std::function<void()>& work) {
  try {
    work();
  } catch (const Interrupted& e) {
    const bool partial = write_partial && !out.empty();
    if (partial) write_partial();
    if (!out.empty()) end_results(out, command, "interrupted");
    std::string what = std::string(e.what()) + "; ";
    if (partial) what += "the finished runs' results are in " + out + "/" + kPartialFile + "; ";
    if (session.active())
      what += "checkpoint " + session.describe() + " written, resume with: compctl " + command + " --resume " +
              session.folder();
    else
      what += "no checkpoint (--checkpoint DIR was not given): nothing to resume from, a new run starts over";
    if (!out.empty()) what += "; " + out + "/" + kStatusFile + " says \"interrupted\"";
    throw Interrupted(what);
  }
}

}  // namespace compctl::cli
